/* colorservo-learn — learn a target's colour model under varying light from a video,
 * an image sequence or a set of labelled images (paper section 2.2.1), and write
 * it as a .csm model file (lib/model/FORMAT.md).
 *
 * C++ only for OpenCV's VideoCapture/imread/glob; the learning is libcolorservo's
 * C API (colorservo/model.h). It also estimates the camera's sensor noise from the
 * same frames (colorservo/noise.h) and stores it in the model, where colorclassify's
 * default noise-sigma and noise-exponent take it (unless a labelled calibration sets
 * the noise instead, or the estimate fits badly).
 */
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <chrono>
#include <string>
#include <vector>

#include "colorservo/model.h"
#include "colorservo/noise.h"
#include "labels.h"
#include "validate.h"
#include "colorservo/classify.h"

namespace {

const char *prog = "colorservo-learn";

void
usage (FILE *out)
{
  fprintf (out,
      "Usage: %s [OPTIONS] -o MODEL INPUT\n"
      "       %s --info MODEL [--validate DIR]\n"
      "\n"
      "Learns the colour model of a target seen under varying light (H = Q.S by SVD,\n"
      "EM over the illuminant coefficients, eq. 7-9 of the paper) and writes MODEL\n"
      "(.csm text file, see lib/model/FORMAT.md).\n"
      "\n"
      "INPUT is a video file, an image pattern such as frames/%%05d.png, a single\n"
      "image, a directory of images or a glob such as 'shots/*.jpg' (quote it).\n"
      "\n"
      "Where the target is (one of):\n"
      "  --region X,Y,W,H   the same rectangle in every frame (pixels, full frame;\n"
      "                     clipped to the frame, must overlap it)\n"
      "  --labels DIR       per-image YOLO label files DIR/<image name>.txt with lines\n"
      "                     'class cx cy w h' (relative; blank and '#' lines skipped);\n"
      "                     the largest box of the class is used; an image without a\n"
      "                     label file or such a box is skipped, a malformed label\n"
      "                     file is an error; image inputs only\n"
      "  --class C          the label class of the target (default 0)\n"
      "  --min-box PX       skip label boxes whose shorter side is below PX pixels\n"
      "                     (default 16: a smaller target's box holds mostly its blurred\n"
      "                     rim and the background, which would teach the model the\n"
      "                     background's colour)\n"
      "  --shrink F         use the central fraction F of each label box (0 < F <= 1,\n"
      "                     default 0.6: inside a ball's circle, off the background)\n"
      "\n"
      "Learning:\n"
      "  --frames N         use at most N frames (default: all)\n"
      "  --step N           use every N-th frame read (default 1)\n"
      "  --conditions N     most lighting conditions EM may find (1..%d, default 10)\n"
      "  --basis N          N_e, illuminant basis functions (1..%d, default 10)\n"
      "  --gain G           stop adding EM components when the log-likelihood gain\n"
      "                     per frame falls below G nats (default 0.05)\n"
      "  --separation D     ...or when two conditions' colours are closer than D\n"
      "                     (Mahalanobis^2, default 1; 0 disables)\n"
      "  --patch N          pixels sampled per frame (default 64)\n"
      "  --min-frames N     frames needed before learning (default 30)\n"
      "  --min-chroma C     skip pixels less saturated than C (0..2, default 0.05)\n"
      "  --seed S           sampling/EM seed (default 1)\n"
      "  --name TEXT        description stored in the model\n"
      "  --noise-frames N   estimate the camera noise sigma(x) = s * (x/128)^-p from\n"
      "                     the flat areas of the first N frames (after --step, whole\n"
      "                     frames, labelled or not; default 50, 0 = off); stored\n"
      "                     in the model for colorclassify's default noise-sigma\n"
      "                     and noise-exponent when the power law fits (rms <= 20 %%)\n"
      "                     and no labelled calibration runs\n"
      "\n"
      "Output:\n"
      "  -o, --output MODEL the model file to write\n"
      "  -v, --verbose      also print every accepted/skipped frame\n"
      "  -q, --quiet        print only errors\n"
      "  --info MODEL       load MODEL, check it and print what it holds\n"
      "  --no-calibrate     with --labels: keep the default colour noise instead of\n"
      "                     calibrating it on the labelled learning images (each\n"
      "                     noise-sigma of a grid tried, the one whose single target\n"
      "                     scores best stored in the model for colorclassify)\n"
      "  --validate DIR     after learning (or with --info), run the model as\n"
      "                     colorclassify does over the labelled images of DIR (and\n"
      "                     of its sub-folders; YOLO label files beside the images,\n"
      "                     --class) and print boxes found, false detections per\n"
      "                     image and the single target's recall and precision\n"
      "  -h, --help         this text\n"
      "\n"
      "After learning, warnings name what makes a model weak: a near-grey target, a\n"
      "condition too narrow to hold under other light, a region on the background, a\n"
      "noise calibration whose choice is chance (too few labelled images), a pale\n"
      "target (over a quarter of the labelled target's core pixels below the\n"
      "saturation floor the calibrated noise sets: never detected).\n"
      "\n"
      "Exit status: 0 success, 1 learning failed (too few usable frames, numeric\n"
      "failure, cannot write), 2 bad command line or unreadable input.\n",
      prog, prog, CS_MODEL_MAX_CONDITIONS, CS_MODEL_MAX_NE);
}

int verbosity = 1;

/* The power law's fit residual (log units) up to which the estimate is stored in the
 * model: beyond it the frames hide their noise (compression, denoising). */
#define NOISE_STORE_MAX_RMS 0.2

/* Whether an estimate (cs_noise_estimate's status st, result r) may be stored in the
 * model: a fit within NOISE_STORE_MAX_RMS, σ and p in the model's ranges. */
bool
noise_storable (cs_status st, const cs_noise_result &r)
{
  return st == CS_OK && r.rms_log_residual <= NOISE_STORE_MAX_RMS && r.sigma128 > 0
      && r.sigma128 <= CS_MODEL_MAX_NOISE_SIGMA && r.exponent >= 0
      && r.exponent <= CS_MODEL_MAX_NOISE_EXPONENT;
}

/* The estimate and the classifier settings it gives (stdout); `stored`: they are in
 * the model. */
void
print_noise (cs_status st, const cs_noise_result &r, bool stored)
{
  if (st == CS_OK) {
    printf ("noise: sigma %.2f at code 128, exponent %.2f +- %.2f (from %ld px in %d bins "
        "of %ld frames, fit rms %.0f %%); %s colorclassify noise-sigma=%.2f "
        "noise-exponent=%.2f\n", r.sigma128, r.exponent, r.exponent_se,
        r.n_samples, r.n_bins, r.n_frames, 100 * r.rms_log_residual,
        stored ? "stored in the model, as" : "use", r.sigma128, r.exponent);
    if (r.rms_log_residual > NOISE_STORE_MAX_RMS)
      printf ("noise: warning: the power law fits poorly (fit rms %.0f %% > 20 %%); "
          "compressed or denoised frames (JPEG, camera noise reduction) hide part of "
          "the noise: take it as a rough, low figure\n", 100 * r.rms_log_residual);
  } else {
    printf ("noise: not estimated (%s: %d level bins of %ld frames with enough flat, "
        "unclipped area; need 3 spanning a factor 2 in level)\n", cs_strerror (st),
        r.n_bins, r.n_frames);
  }
  if (verbosity >= 2)
    for (int b = 0; b < r.n_level_bins; b++)
      if (r.bin[b].count > 0)
        printf ("  noise bin level %6.1f: sigma %.3f from %ld px%s\n", r.bin[b].level,
            r.bin[b].sigma, r.bin[b].count, r.bin[b].used ? "" : " (not fitted)");
}

void
log_cb (cs_log_level lvl, const char *msg, void *)
{
  if (lvl == CS_LOG_DEBUG && verbosity < 2)
    return;
  if (lvl >= CS_LOG_INFO && verbosity < 1)
    return;
  fprintf (stderr, "%s\n", msg);
}

bool
parse_int (const char *s, long lo, long hi, int *out)
{
  char *end;
  errno = 0;
  long v = strtol (s, &end, 10);
  if (!*s || *end || errno || v < lo || v > hi)
    return false;
  *out = (int) v;
  return true;
}

bool
parse_double (const char *s, double *out)
{
  char *end;
  errno = 0;
  double v = strtod (s, &end);
  if (!*s || *end || errno || !std::isfinite (v))
    return false;
  *out = v;
  return true;
}

bool
exists (const std::string &p)
{
  struct stat st;
  return stat (p.c_str (), &st) == 0;
}

std::string
stem_of (const std::string &p)
{
  size_t s = p.find_last_of ('/');
  std::string b = s == std::string::npos ? p : p.substr (s + 1);
  size_t d = b.find_last_of ('.');
  return d == std::string::npos ? b : b.substr (0, d);
}

/* --validate: the model over the labelled images of dir (validate.h). */
int
run_validation (const cs_model *m, const std::string &dir, int cls)
{
  std::vector<std::string> images;
  std::string err;
  cs_validation v;
  if (!cs_validation_list (dir, &images, &err)
      || !cs_validate (m, images, cls, verbosity >= 1, &v, &err)) {
    fprintf (stderr, "%s: --validate: %s\n", prog, err.c_str ());
    return 2;
  }
  auto ratio = [] (long a, long b) { return b > 0 ? (double) a / b : 0.0; };
  printf ("validate: %ld images of %s, %ld with class %d (%ld boxes): boxes found %.3f "
      "(IoU >= 0.5), false detections %.2f per image; single target: recall %.3f, "
      "precision %.3f\n", v.images, dir.c_str (), v.with_target, cls, v.boxes,
      ratio (v.found, v.boxes), ratio (v.false_det, v.images), cs_validation_recall (v),
      cs_validation_precision (v));
  if (v.core_pixels > 0)
    printf ("validate: the boxes' core pixels (%ld): %.3f detected, %.3f achromatic to "
        "the classifier at noise-sigma %.1f (never target)\n", v.core_pixels,
        ratio (v.core_detected, v.core_pixels), ratio (v.core_pale, v.core_pixels),
        m->noise_sigma);
  if (v.with_target == 0)
    printf ("validate: warning: no image of %s has a class %d box: nothing to find\n",
        dir.c_str (), cls);
  const std::string pale = cs_pale_warning (v, m->noise_sigma);
  if (!pale.empty ())
    printf ("validate: warning: %s\n", pale.c_str ());
  return 0;
}

void
print_warnings (const cs_model *m, double claimed)
{
  for (const std::string &w : cs_model_warnings (m, claimed))
    printf ("warning: %s\n", w.c_str ());
}

int
info (const char *path, const std::string &validate, int cls)
{
  cs_model m;
  char *err = NULL;
  cs_status st = cs_model_load (path, &m, &err);
  if (st != CS_OK) {
    fprintf (stderr, "%s: %s\n", prog, err ? err : cs_strerror (st));
    free (err);
    return st == CS_ERR_IO ? 2 : 1;
  }
  printf ("%s: colorservo model, format version %d, \"%s\"\n", path, m.version, m.name);
  printf ("learned from %d frames of %d pixels, N_e = %d\n", m.n_frames, m.n_pixels, m.n_e);
  printf ("%d lighting condition%s\n", m.n_conditions, m.n_conditions == 1 ? "" : "s");
  if (m.illum[0] > 0)
    printf ("learning light (grey-edge, for colorclassify constancy=true): %.4f %.4f %.4f\n",
        m.illum[0], m.illum[1], m.illum[2]);
  else
    printf ("learning light unknown (colorclassify constancy=true has no effect)\n");
  if (m.noise_sigma > 0)
    printf ("colour noise (calibrated on labelled images or measured on the learning "
        "frames): sigma %.2f at code 128, exponent %.2f (colorclassify's defaults "
        "noise-sigma=-1 noise-exponent=-1 use them)\n", m.noise_sigma, m.noise_exponent);
  else
    printf ("colour noise neither calibrated nor measured (colorclassify's defaults take "
        "sigma %.1f, exponent %.1f)\n", CS_CLASSIFY_NOISE_SIGMA_DEFAULT,
        CS_CLASSIFY_NOISE_EXPONENT_DEFAULT);
  for (int i = 0; i < m.n_loglik; i++)
    printf ("  EM %2d component%s: log-likelihood %.4f per frame%s\n", i + 1,
        i ? "s" : " ", m.loglik[i], i + 1 == m.n_conditions ? "  <- chosen" : "");
  for (int n = 0; n < m.n_conditions; n++) {
    const cs_condition *c = &m.cond[n];
    printf ("  condition %d: h_n = (%.4f, %.4f, %.4f)  sd(l1, l3) = (%.4f, %.4f)  chroma %.3f"
        "  weight %.3f  %s\n", n, c->h_n[0], c->h_n[1], c->h_n[2], sqrt (c->cov[0][0]),
        sqrt (c->cov[1][1]), c->chroma_mean, c->weight, c->learned ? "learned" : "update");
  }
  print_warnings (&m, -1);
  return validate.empty () ? 0 : run_validation (&m, validate, cls);
}

/* A source of frames: a list of image files, or a VideoCapture. */
struct source {
  std::vector<std::string> files;
  size_t next_file = 0;
  cv::VideoCapture cap;
  bool video = false;
  std::string current;

  /* frames the source holds, 0 unknown */
  long total () {
    if (!video)
      return (long) files.size ();
    double n = cap.get (cv::CAP_PROP_FRAME_COUNT);
    return n >= 1 && n < 1e9 ? (long) n : 0;
  }
  long video_read = 0;

  bool read (cv::Mat &frame, std::string *err) {
    if (video) {
      current.clear ();
      if (cap.read (frame) && !frame.empty ()) {
        video_read++;
        return true;
      }
      /* The end, or a decoding failure before it: a video that says how many frames
       * it has and stops well short of that is corrupt, not finished. */
      double n = cap.get (cv::CAP_PROP_FRAME_COUNT);
      if (std::isfinite (n) && n > 0 && video_read + 1 < (long) n)
        *err = "cannot decode frame " + std::to_string (video_read + 1) + " of " +
            std::to_string ((long) n) + " (corrupt or truncated video)";
      return false;
    }
    while (next_file < files.size ()) {
      current = files[next_file++];
      frame = cv::imread (current, cv::IMREAD_COLOR);
      if (!frame.empty ())
        return true;
      *err = "cannot read image " + current;
      return false;
    }
    return false;
  }
};

/* A printf-style numbered sequence ("shots/%05d.png"): exactly one %d conversion
 * (optionally 0-padded with a width), and an image extension. */
bool
is_sequence (const std::string &input)
{
  size_t pc = input.find ('%');
  if (pc == std::string::npos || !cs_is_image_path (input))
    return false;
  size_t i = pc + 1;
  while (i < input.size () && isdigit ((unsigned char) input[i]))
    i++;
  return i < input.size () && input[i] == 'd' && i - pc <= 4 &&
      input.find ('%', i) == std::string::npos;
}

/* The files of a sequence: from the first index in 0..999 that exists, on while they
 * exist (as OpenCV reads them), each then read and checked like any image. */
std::string
sequence_name (const std::string &input, long k)
{
  size_t pc = input.find ('%'), d = input.find ('d', pc);
  std::string spec = input.substr (pc + 1, d - pc - 1);
  size_t width = spec.empty () ? 0 : (size_t) atoi (spec.c_str ());
  char pad = !spec.empty () && spec[0] == '0' ? '0' : ' ';
  std::string num = std::to_string (k);
  if (num.size () < width)
    num.insert (0, width - num.size (), pad);
  return input.substr (0, pc) + num + input.substr (d + 1);
}

void
expand_sequence (const std::string &input, std::vector<std::string> &files)
{
  long first = -1;
  for (long k = 0; k < 1000 && first < 0; k++)
    if (exists (sequence_name (input, k)))
      first = k;
  for (long k = first; first >= 0 && k < INT_MAX; k++) {
    std::string f = sequence_name (input, k);
    if (!exists (f))
      break;
    files.push_back (f);
  }
}

bool
open_source (const std::string &input, source &src, std::string *err)
{
  std::vector<cv::String> found;
  if (is_sequence (input)) {
    expand_sequence (input, src.files);
    if (src.files.empty ()) {
      *err = "no file of the sequence " + input + " exists";
      return false;
    }
    return true;
  }
  if (cs_is_dir (input)) {
    cv::glob (input, found, false);
    for (const cv::String &f : found)
      if (cs_is_image_path (f))
        src.files.push_back (f);
    std::sort (src.files.begin (), src.files.end ());
    if (src.files.empty ()) {
      *err = "no images in directory " + input;
      return false;
    }
    return true;
  }
  if (input.find_first_of ("*?[") != std::string::npos) {
    try {
      cv::glob (input, found, false);
    } catch (const cv::Exception &) {
      found.clear ();
    }
    for (const cv::String &f : found)
      src.files.push_back (f);
    std::sort (src.files.begin (), src.files.end ());
    if (src.files.empty ()) {
      *err = "no file matches " + input;
      return false;
    }
    return true;
  }
  if (input.find ('%') == std::string::npos) {
    if (!exists (input)) {
      *err = input + ": " + strerror (ENOENT);
      return false;
    }
    if (cs_is_image_path (input)) {
      src.files.push_back (input);
      return true;
    }
  }
  src.video = true;
  if (!src.cap.open (input)) {
    *err = "cannot open " + input + " as a video or image sequence";
    return false;
  }
  return true;
}

} // namespace

int
main (int argc, char **argv)
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cfg.log = log_cb;
  cs_rect region = {0, 0, 0, 0};
  bool have_region = false;
  std::string labels, output, input, name, validate, info_path;
  int cls = 0, max_frames = 0, step = 1, noise_frames = 50;
  bool calibrate = true;
  double shrink = 0.6;
  int min_box = 16;

  for (int i = 1; i < argc; i++) {
    std::string a = argv[i];
    auto need = [&] (const char *what) -> const char * {
      if (i + 1 >= argc) {
        fprintf (stderr, "%s: %s needs %s (see --help)\n", prog, a.c_str (), what);
        exit (2);
      }
      return argv[++i];
    };
    auto bad = [&] (const char *v) {
      fprintf (stderr, "%s: bad value '%s' for %s (see --help)\n", prog, v, a.c_str ());
      exit (2);
    };
    if (a == "-h" || a == "--help") {
      usage (stdout);
      return 0;
    } else if (a == "--info") {
      info_path = need ("a model file");
    } else if (a == "--no-calibrate") {
      calibrate = false;
    } else if (a == "--validate") {
      validate = need ("a directory");
      if (!cs_is_dir (validate)) {
        fprintf (stderr, "%s: --validate %s is not a directory\n", prog, validate.c_str ());
        return 2;
      }
    } else if (a == "--region") {
      const char *v = need ("X,Y,W,H");
      char tail;
      if (sscanf (v, "%d,%d,%d,%d%c", &region.x, &region.y, &region.width, &region.height,
              &tail) != 4 || region.width <= 0 || region.height <= 0)
        bad (v);
      have_region = true;
    } else if (a == "--labels") {
      labels = need ("a directory");
    } else if (a == "--class") {
      const char *v = need ("a class number");
      if (!parse_int (v, 0, 1000000, &cls)) bad (v);
    } else if (a == "--min-box") {
      const char *v = need ("pixels");
      if (!parse_int (v, 1, 100000, &min_box)) bad (v);
    } else if (a == "--shrink") {
      const char *v = need ("a fraction");
      if (!parse_double (v, &shrink) || shrink <= 0 || shrink > 1) bad (v);
    } else if (a == "--frames") {
      const char *v = need ("a count");
      if (!parse_int (v, 1, 100000000, &max_frames)) bad (v);
    } else if (a == "--noise-frames") {
      const char *v = need ("N");
      if (!parse_int (v, 0, 100000000, &noise_frames)) bad (v);
    } else if (a == "--step") {
      const char *v = need ("a count");
      if (!parse_int (v, 1, 100000, &step)) bad (v);
    } else if (a == "--conditions") {
      const char *v = need ("a count");
      if (!parse_int (v, 1, CS_MODEL_MAX_CONDITIONS, &cfg.max_conditions)) bad (v);
    } else if (a == "--basis") {
      const char *v = need ("a count");
      if (!parse_int (v, 1, CS_MODEL_MAX_NE, &cfg.n_e)) bad (v);
    } else if (a == "--gain") {
      const char *v = need ("nats");
      if (!parse_double (v, &cfg.loglik_gain) || cfg.loglik_gain <= 0) bad (v);
    } else if (a == "--separation") {
      const char *v = need ("a distance");
      if (!parse_double (v, &cfg.min_separation) || cfg.min_separation < 0) bad (v);
    } else if (a == "--patch") {
      const char *v = need ("a count");
      if (!parse_int (v, 1, CS_LEARN_MAX_PATCH, &cfg.patch_pixels)) bad (v);
    } else if (a == "--min-frames") {
      const char *v = need ("a count");
      if (!parse_int (v, 2, 100000000, &cfg.min_frames)) bad (v);
    } else if (a == "--min-chroma") {
      const char *v = need ("a value");
      if (!parse_double (v, &cfg.min_chroma)) bad (v);
    } else if (a == "--seed") {
      const char *v = need ("a number");
      int s;
      if (!parse_int (v, 0, 2147483647L, &s)) bad (v);
      cfg.seed = (unsigned) s;
    } else if (a == "--name") {
      name = need ("text");
      for (unsigned char c : name) {
        if (c < 0x20 || c == 0x7f) {
          fprintf (stderr, "%s: --name holds a control character (0x%02X: a tab, newline "
              "...), which the model file cannot store\n", prog, c);
          return 2;
        }
      }
      if (name.size () >= sizeof ((cs_model *) 0)->name) {
        fprintf (stderr, "%s: --name is longer than %zu characters\n", prog,
            sizeof ((cs_model *) 0)->name - 1);
        return 2;
      }
    } else if (a == "-o" || a == "--output") {
      output = need ("a file name");
    } else if (a == "-v" || a == "--verbose") {
      verbosity = 2;
    } else if (a == "-q" || a == "--quiet") {
      verbosity = 0;
    } else if (a.size () > 1 && a[0] == '-') {
      fprintf (stderr, "%s: unknown option %s (see --help)\n", prog, a.c_str ());
      return 2;
    } else if (input.empty ()) {
      input = a;
    } else {
      fprintf (stderr, "%s: more than one INPUT ('%s', '%s')\n", prog, input.c_str (), a.c_str ());
      return 2;
    }
  }
  if (!info_path.empty ())
    return info (info_path.c_str (), validate, cls);
  if (input.empty () || output.empty ()) {
    fprintf (stderr, "%s: need -o MODEL and an INPUT (see --help)\n", prog);
    return 2;
  }
  {
    /* the model file replaces a regular file only: never a device node, FIFO or link */
    struct stat ost;
    if (lstat (output.c_str (), &ost) == 0 && !S_ISREG (ost.st_mode)) {
      fprintf (stderr, "%s: -o %s exists and is not a regular file (%s); refused\n", prog,
          output.c_str (), S_ISLNK (ost.st_mode) ? "a symbolic link" :
          S_ISFIFO (ost.st_mode) ? "a FIFO" : S_ISDIR (ost.st_mode) ? "a folder" :
          "a device or socket");
      return 2;
    }
  }
  if (have_region == !labels.empty ()) {
    fprintf (stderr, "%s: give exactly one of --region and --labels\n", prog);
    return 2;
  }
  if (!labels.empty () && !cs_is_dir (labels)) {
    fprintf (stderr, "%s: --labels %s is not a directory\n", prog, labels.c_str ());
    return 2;
  }
  if (cs_learn_config_check (&cfg) != CS_OK) {
    fprintf (stderr, "%s: inconsistent learning options (n_e %d needs --patch >= %d and "
        "--min-frames >= %d; --min-chroma must be in [0, 2))\n", prog, cfg.n_e,
        (cfg.n_e + 2) / 3, cfg.n_e);
    return 2;
  }

  source src;
  std::string err;
  cv::setNumThreads (1);
  if (!open_source (input, src, &err)) {
    fprintf (stderr, "%s: %s\n", prog, err.c_str ());
    return 2;
  }
  if (!labels.empty () && src.video) {
    fprintf (stderr, "%s: --labels needs image files as INPUT (a directory, glob or image), "
        "not a video\n", prog);
    return 2;
  }

  cs_learner *lr = NULL;
  if (cs_learner_create (&cfg, &lr) != CS_OK) {
    fprintf (stderr, "%s: cannot create the learner\n", prog);
    return 1;
  }
  cs_noise_est *noise_raw = NULL;
  if (noise_frames > 0 && cs_noise_create (NULL, &noise_raw) != CS_OK) {
    fprintf (stderr, "%s: cannot create the noise estimator\n", prog);
    cs_learner_destroy (lr);
    return 1;
  }
  std::unique_ptr<cs_noise_est, void (*) (cs_noise_est *)> noise (noise_raw,
      cs_noise_destroy);
  long noise_fed = 0;
  long read = 0, used = 0, skipped = 0, unlabelled = 0, small = 0;
  std::vector<std::string> used_images, used_labels;  /* for the noise calibration */
  bool tty = isatty (STDERR_FILENO) && verbosity == 1;
  cv::Mat frame, first;
  cs_rect first_region = {0, 0, 0, 0};
  /* Progress on stderr: frames read of the source's total, the percentage, fps and the
   * time left at that rate (an upper bound when --frames stops earlier); on a terminal
   * rewritten in place 5 times a second, else one line a second and every 100 frames. */
  const long total = src.total ();
  const auto t0 = std::chrono::steady_clock::now ();
  double last_print = 0.0;
  auto progress = [&] (bool final) {
    const double t = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0)
        .count ();
    if (verbosity < 1 || (!final && t - last_print < (tty ? 0.2 : 1.0) &&
            (tty || read % 100 != 0)))
      return;
    last_print = t;
    const double fps = t > 0 ? read / t : 0.0;
    if (final) {
      fprintf (stderr, "%sframes read %ld, used %ld, grey/unusable %ld, unlabelled %ld, ",
          tty ? "\r" : "", read, used, skipped, unlabelled);
      if (small > 0)
        fprintf (stderr, "box below --min-box %ld, ", small);
      fprintf (stderr, "%.1f fps\n", fps);
      return;
    }
    fprintf (stderr, "%sprogress: read %ld", tty ? "\r" : "", read);
    if (total > 0)
      fprintf (stderr, " of %ld frames (%.0f %%)", total, 100.0 * read / total);
    else
      fputs (" frames", stderr);
    fprintf (stderr, ", used %ld, grey/unusable %ld, unlabelled %ld, %.1f fps", used, skipped,
        unlabelled, fps);
    if (total > 0 && fps > 0)
      fprintf (stderr, ", %.0f s left", std::max (total - read, 0L) / fps);
    fputs (tty ? "\033[K" : "\n", stderr);
  };
  while ((max_frames == 0 || used < max_frames) && src.read (frame, &err)) {
    read++;
    progress (false);
    if ((read - 1) % step)
      continue;
    if (frame.depth () != CV_8U || frame.channels () != 3) {
      fprintf (stderr, "%s: frame %ld is not 8-bit colour\n", prog, read);
      cs_learner_destroy (lr);
      return 2;
    }
    if (noise && noise_fed < noise_frames) {
      cs_image whole = {frame.data, frame.cols, frame.rows, (int) frame.step, CS_PIX_BGR};
      if (cs_noise_add_frame (noise.get (), &whole) == CS_OK)
        noise_fed++;
    }
    cs_rect r = region;
    std::string lf;
    if (!labels.empty ()) {
      /* no label file: an image without objects; a malformed one: bad input */
      lf = labels + "/" + stem_of (src.current) + ".txt";
      yolo_labels yl;
      char why[512];
      if (!exists (lf)) {
        unlabelled++;
        if (verbosity >= 2)
          fprintf (stderr, "skip %s: no label file %s\n", src.current.c_str (), lf.c_str ());
        continue;
      }
      if (yolo_labels_load (lf.c_str (), cls, &yl, why, sizeof why) != CS_OK) {
        fprintf (stderr, "%s%s: bad label file %s\n", tty ? "\n" : "", prog, why);
        cs_learner_destroy (lr);
        return 2;
      }
      if (yl.n_class == 0) {
        unlabelled++;
        if (verbosity >= 2)
          fprintf (stderr, "skip %s: no class %d box in %s\n", src.current.c_str (), cls,
              lf.c_str ());
        continue;
      }
      const cs_rect whole = yolo_box_rect (&yl.best, 1.0, frame.cols, frame.rows);
      if (std::min (whole.width, whole.height) < min_box) {
        small++;
        if (verbosity >= 2)
          fprintf (stderr, "skip %s: box %dx%d below --min-box %d\n", src.current.c_str (),
              whole.width, whole.height, min_box);
        continue;
      }
      r = yolo_box_rect (&yl.best, shrink, frame.cols, frame.rows);
    }
    cs_rect clip = cs_rect_clip (r, frame.cols, frame.rows);
    if (clip.width <= 0) {
      if (labels.empty ()) {
        fprintf (stderr, "%s: region %d,%d,%d,%d is outside the %dx%d frame\n", prog, r.x,
            r.y, r.width, r.height, frame.cols, frame.rows);
        cs_learner_destroy (lr);
        return 2;
      }
      unlabelled++;
      continue;
    }
    if (read == 1 && labels.empty () && (clip.width != r.width || clip.height != r.height)
        && verbosity >= 1)
      fprintf (stderr, "%s: warning: region clipped to %d,%d,%d,%d by the %dx%d frame\n",
          prog, clip.x, clip.y, clip.width, clip.height, frame.cols, frame.rows);
    cs_image img = {frame.data, frame.cols, frame.rows, (int) frame.step, CS_PIX_BGR};
    cs_status st = cs_learner_add_frame (lr, &img, r);
    if (st == CS_OK && used == 0) {
      first = frame.clone ();     /* for the "on the background" check */
      first_region = r;
    }
    if (st == CS_OK) {
      used++;
      if (!lf.empty ()) {
        used_images.push_back (src.current);
        used_labels.push_back (lf);
      }
    } else if (st == CS_ERR_NODATA)
      skipped++;
    else {
      fprintf (stderr, "%s: frame %ld: %s\n", prog, read, cs_strerror (st));
      cs_learner_destroy (lr);
      return 2;
    }
  }
  if (!err.empty ()) {
    fprintf (stderr, "%s%s: %s\n", tty ? "\n" : "", prog, err.c_str ());
    cs_learner_destroy (lr);
    return 2;
  }
  progress (true);
  if (read == 0) {
    fprintf (stderr, "%s: %s holds no frames\n", prog, input.c_str ());
    cs_learner_destroy (lr);
    return 2;
  }
  /* the measured noise goes into the model unless a labelled calibration sets σ (on
   * compressed images it is the better figure: noise.h "Calibration") */
  const bool will_calibrate = calibrate && !used_images.empty ();
  cs_noise_result nr;
  const cs_status nst = noise ? cs_noise_estimate (noise.get (), &nr) : CS_ERR_NODATA;
  const bool store_noise = noise && !will_calibrate && noise_storable (nst, nr);
  if (noise && verbosity >= 1)
    print_noise (nst, nr, store_noise);
  if (used < cfg.min_frames) {
    fprintf (stderr, "%s: too few usable frames: %ld of the %d needed (--min-frames); "
        "is the region on the target?\n", prog, used, cfg.min_frames);
    cs_learner_destroy (lr);
    return 1;
  }
  cs_model m;
  cs_status st = cs_learner_finish (lr, &m);
  cs_learner_destroy (lr);
  if (st != CS_OK) {
    fprintf (stderr, "%s: learning failed: %s\n", prog, cs_strerror (st));
    return 1;
  }
  snprintf (m.name, sizeof m.name, "%s", name.c_str ());
  if (store_noise) {
    m.noise_sigma = nr.sigma128;
    m.noise_exponent = nr.exponent;
  }
  std::string calibration_warning, pale_warning;
  if (will_calibrate) {
    /* the labelled learning images, at most CALIBRATE_MAX of them, evenly spread */
    const size_t CALIBRATE_MAX = 200;
    std::vector<std::string> ci, cl;
    const size_t n = used_images.size (), k = std::min (n, CALIBRATE_MAX);
    for (size_t i = 0; i < k; i++) {
      ci.push_back (used_images[i * n / k]);
      cl.push_back (used_labels[i * n / k]);
    }
    std::vector<cs_validation> trials;
    std::string cerr;
    if (!cs_calibrate_noise (&m, ci, cl, cls, verbosity >= 1, &trials, &cerr)) {
      fprintf (stderr, "%s: noise calibration: %s\n", prog, cerr.c_str ());
      return 1;
    }
    calibration_warning = cs_calibration_warning (trials, m.noise_sigma);
    for (int j = 0; j < CS_NOISE_CAL_N; j++)
      if (cs_noise_cal_sigma[j] == m.noise_sigma)
        pale_warning = cs_pale_warning (trials[j], m.noise_sigma);
    if (verbosity >= 1) {
      printf ("calibrated the colour noise on %zu labelled learning images (each a still; "
          "single target's F1):\n", k);
      for (int j = 0; j < CS_NOISE_CAL_N; j++) {
        const cs_validation &v = trials[j];
        printf ("  noise-sigma %4.1f: recall %.3f precision %.3f F1 %.3f, false detections "
            "per image %.1f%s\n", cs_noise_cal_sigma[j],
            cs_validation_recall (v), cs_validation_precision (v), cs_validation_f1 (v),
            v.images ? (double) v.false_det / v.images : 0.0,
            cs_noise_cal_sigma[j] == m.noise_sigma ? "  <- stored in the model" : "");
      }
    }
  }
  char *serr = NULL;
  st = cs_model_save (&m, output.c_str (), &serr);
  if (st != CS_OK) {
    fprintf (stderr, "%s: %s\n", prog, serr ? serr : cs_strerror (st));
    free (serr);
    return 1;
  }
  if (verbosity >= 1) {
    printf ("learned %d lighting condition%s from %d frames (%d pixels each, N_e = %d)\n",
        m.n_conditions, m.n_conditions == 1 ? "" : "s", m.n_frames, m.n_pixels, m.n_e);
    for (int i = 0; i < m.n_loglik; i++)
      printf ("  EM %2d component%s: log-likelihood %.4f per frame%s\n", i + 1,
          i ? "s" : " ", m.loglik[i], i + 1 == m.n_conditions ? "  <- chosen" : "");
    for (int n = 0; n < m.n_conditions; n++)
      printf ("  condition %d: nominal colour (l1, l2, l3) = (%.4f, %.4f, %.4f), weight %.3f\n",
          n, m.cond[n].h_n[0], m.cond[n].h_n[1], m.cond[n].h_n[2], m.cond[n].weight);
    printf ("wrote %s\n", output.c_str ());
  }
  /* how much of the first learning frame outside its region (grown by its size each
   * way: the region may be a patch inside the target) the model claims (validate.h
   * "on the background") */
  double claimed = -1;
  cs_classifier *c = NULL;
  if (!first.empty () && cs_classifier_create (&m, NULL, &c) == CS_OK) {
    cs_image img = {first.data, first.cols, first.rows, (int) first.step, CS_PIX_BGR};
    cv::Mat mask (first.rows, first.cols, CV_8UC1);
    if (cs_classifier_run (c, &img, (cs_rect) {0, 0, first.cols, first.rows}, NULL,
            mask.data, NULL, (int) mask.step, NULL) == CS_OK) {
      const cs_rect g = cs_rect_clip ((cs_rect) {first_region.x - first_region.width,
          first_region.y - first_region.height, 3 * first_region.width,
          3 * first_region.height}, first.cols, first.rows);
      long out = 0, hit = 0;
      for (int y = 0; y < first.rows; y++)
        for (int x = 0; x < first.cols; x++) {
          if (x >= g.x && x < g.x + g.width && y >= g.y && y < g.y + g.height)
            continue;
          out++;
          hit += mask.at<uint8_t> (y, x) != 0;
        }
      claimed = out > 0 ? (double) hit / (double) out : 0.0;
    }
    cs_classifier_destroy (c);
  }
  if (verbosity >= 1) {
    print_warnings (&m, claimed);
    if (!calibration_warning.empty ())
      printf ("warning: %s\n", calibration_warning.c_str ());
    if (!pale_warning.empty ())
      printf ("warning: %s\n", pale_warning.c_str ());
  }
  return validate.empty () ? 0 : run_validation (&m, validate, cls);
}
