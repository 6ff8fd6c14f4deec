/* tools/validate.cpp — colorservo-learn --validate: see validate.h. */
#include "validate.h"

#include "colorservo/noise.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include <dirent.h>
#include <sys/stat.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "labels.h"

namespace {

std::string
label_path (const std::string &img)
{
  return img.substr (0, img.find_last_of ('.')) + ".txt";
}

double
iou (const cv::Rect &a, const cv::Rect &b)
{
  const double in = (a & b).area ();
  const double u = (double) a.area () + b.area () - in;
  return u > 0 ? in / u : 0.0;
}

/* Appends the image files of dir, and those of its sub-folders when depth > 0. */
void
list_images (const std::string &dir, int depth, std::vector<std::string> *out)
{
  DIR *d = opendir (dir.c_str ());
  if (!d)
    return;
  while (struct dirent *e = readdir (d)) {
    if (e->d_name[0] == '.')
      continue;
    const std::string p = dir + "/" + e->d_name;
    if (cs_is_image_path (p))
      out->push_back (p);
    else if (depth > 0 && cs_is_dir (p))
      list_images (p, depth - 1, out);
  }
  closedir (d);
}

}  // namespace

bool
cs_is_image_path (const std::string &p)
{
  const size_t d = p.find_last_of ('.');
  std::string e = d == std::string::npos ? std::string () : p.substr (d);
  for (char &c : e)
    c = (char) tolower ((unsigned char) c);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".ppm"
      || e == ".pgm" || e == ".tif" || e == ".tiff" || e == ".webp";
}

bool
cs_is_dir (const std::string &p)
{
  struct stat st;
  return stat (p.c_str (), &st) == 0 && S_ISDIR (st.st_mode);
}

bool
cs_validation_list (const std::string &dir, std::vector<std::string> *images,
    std::string *err)
{
  images->clear ();
  list_images (dir, 1, images);
  std::sort (images->begin (), images->end ());
  if (images->empty ()) {
    *err = "no images in " + dir + " (nor in its sub-folders)";
    return false;
  }
  return true;
}

bool
cs_validate (const cs_model *m, const std::vector<std::string> &images, int cls,
    bool progress, cs_validation *v, std::string *err)
{
  std::vector<std::string> labels;
  for (const std::string &path : images)
    labels.push_back (label_path (path));
  return cs_validate_labelled (m, images, labels, cls, progress, true, v, err);
}

bool
cs_validate_labelled (const cs_model *m, const std::vector<std::string> &images,
    const std::vector<std::string> &label_files, int cls, bool progress, bool grow,
    cs_validation *v, std::string *err)
{
  *v = cs_validation ();
  cs_classifier *c = nullptr;
  cs_classifier_config cc;
  cs_classifier_config_default (&cc);
  if (!grow)
    cc.grow_ratio = 0;
  if (cs_classifier_create (m, &cc, &c) != CS_OK) {
    *err = "the classifier refuses the model";
    return false;
  }
  std::unique_ptr<cs_classifier, void (*) (cs_classifier *)> cls_own (c,
      cs_classifier_destroy);
  cs_blob_config bc;
  cs_blob_config_default (&bc);
  bc.min_area = 12;
  cs_blob *b = nullptr;
  if (cs_blob_create (&bc, &b) != CS_OK) {
    *err = "cannot create the blob stage";
    return false;
  }
  std::unique_ptr<cs_blob, void (*) (cs_blob *)> blob_own (b, cs_blob_destroy);
  auto t0 = std::chrono::steady_clock::now (), last = t0;
  cv::Mat prob, mask, opened, labels, stats, cent;
  for (size_t i = 0; i < images.size (); i++) {
    const std::string &path = images[i];
    cv::Mat img = cv::imread (path, cv::IMREAD_COLOR);
    if (img.empty ()) {
      *err = "cannot read image " + path;
      return false;
    }
    std::vector<cv::Rect> boxes, cores;
    struct stat st;
    const std::string &lp = label_files[i];
    if (stat (lp.c_str (), &st) == 0) {
      yolo_labels yl;
      char why[512];
      if (yolo_labels_load (lp.c_str (), cls, &yl, why, sizeof why) != CS_OK) {
        *err = std::string ("bad label file ") + why;
        return false;
      }
      for (int k = 0; k < std::min (yl.n_class, YOLO_LABELS_MAX_KEEP); k++) {
        const cs_rect u = yolo_box_rect (&yl.box[k], 1.0, img.cols, img.rows);
        const cs_rect r = cs_rect_clip (u, img.cols, img.rows);
        if (r.width > 0 && r.height > 0)
          boxes.emplace_back (r.x, r.y, r.width, r.height);
        /* the core: boxes wholly in the image (not clipped), both sides ≥ 8 px */
        if (u.width >= 8 && u.height >= 8 && u.x == r.x && u.y == r.y &&
            u.width == r.width && u.height == r.height)
          cores.emplace_back (r.x, r.y, r.width, r.height);
      }
    }
    prob.create (img.rows, img.cols, CV_8UC1);
    mask.create (img.rows, img.cols, CV_8UC1);
    cs_image ci = {img.data, img.cols, img.rows, (int) img.step, CS_PIX_BGR};
    cs_classifier_reset (c);
    if (cs_classifier_run (c, &ci, (cs_rect) {0, 0, img.cols, img.rows}, prob.data,
            mask.data, nullptr, (int) mask.step, nullptr) != CS_OK) {
      *err = "cannot classify " + path;
      return false;
    }
    for (const cv::Rect &g : cores) {
      const double cx = g.x + 0.5 * g.width, cy = g.y + 0.5 * g.height;
      const double ax = 0.35 * g.width, ay = 0.35 * g.height;
      for (int y = g.y; y < g.y + g.height; y++)
        for (int x = g.x; x < g.x + g.width; x++) {
          const double dx = (x + 0.5 - cx) / ax, dy = (y + 0.5 - cy) / ay;
          if (dx * dx + dy * dy > 1)
            continue;
          const uint8_t *px = img.ptr<uint8_t> (y) + 3 * x;   /* BGR */
          v->core_pixels++;
          v->core_detected += mask.at<uint8_t> (y, x) != 0;
          v->core_pale += cs_classifier_is_achromatic (c, px[2], px[1], px[0]);
        }
    }
    v->images++;
    v->with_target += !boxes.empty ();
    v->boxes += (long) boxes.size ();
    /* the single target (grown: mask and prob change where it grows) */
    const cs_rect full = {0, 0, img.cols, img.rows};
    cs_target t;
    if (cs_blob_find (b, mask.data, (int) mask.step, prob.data, full, img.cols, img.rows,
            nullptr, &t) != CS_OK)
      t = cs_target_lost ();
    if (grow && cs_blob_grow_target (b, c, &ci, 0, 0, mask.data, prob.data,
            (int) mask.step, full, full, img.cols, img.rows, &t) != CS_OK)
      t = cs_target_lost ();
    if (!t.lost) {
      v->reported++;
      for (const cv::Rect &g : boxes)
        if (g.contains (cv::Point2d (t.cx, t.cy))) {
          v->correct++;
          break;
        }
    }
    /* components as detections */
    cv::morphologyEx (mask, opened, cv::MORPH_OPEN, cv::Mat::ones (3, 3, CV_8U));
    int n = cv::connectedComponentsWithStats (opened, labels, stats, cent, 8, CV_32S);
    std::vector<bool> used (n, false);
    for (const cv::Rect &g : boxes) {
      bool hit = false;
      for (int l = 1; l < n; l++) {
        if (stats.at<int> (l, cv::CC_STAT_AREA) < 12)
          continue;
        cv::Rect d (stats.at<int> (l, cv::CC_STAT_LEFT), stats.at<int> (l, cv::CC_STAT_TOP),
            stats.at<int> (l, cv::CC_STAT_WIDTH), stats.at<int> (l, cv::CC_STAT_HEIGHT));
        if (iou (d, g) >= 0.5) {
          hit = true;
          used[l] = true;
        }
      }
      v->found += hit;
    }
    for (int l = 1; l < n; l++)
      v->false_det += stats.at<int> (l, cv::CC_STAT_AREA) >= 12 && !used[l];
    auto now = std::chrono::steady_clock::now ();
    if (progress && (now - last > std::chrono::seconds (1) || i + 1 == images.size ())) {
      const double s = std::chrono::duration<double> (now - t0).count ();
      fprintf (stderr, "validate: %zu of %zu images (%.0f %%), %.1f images/s\n", i + 1,
          images.size (), 100.0 * (i + 1) / images.size (), s > 0 ? (i + 1) / s : 0.0);
      last = now;
    }
  }
  return true;
}

double
cs_validation_recall (const cs_validation &v)
{
  return v.with_target > 0 ? (double) v.correct / v.with_target : 0.0;
}

double
cs_validation_precision (const cs_validation &v)
{
  return v.reported > 0 ? (double) v.correct / v.reported : 0.0;
}

double
cs_validation_f1 (const cs_validation &v)
{
  const double r = cs_validation_recall (v), p = cs_validation_precision (v);
  return r + p > 0 ? 2 * r * p / (r + p) : 0.0;
}

bool
cs_calibrate_noise (cs_model *m, const std::vector<std::string> &images,
    const std::vector<std::string> &label_files, int cls, bool progress,
    std::vector<cs_validation> *trials, std::string *err)
{
  trials->assign (CS_NOISE_CAL_N, cs_validation ());
  double f1[CS_NOISE_CAL_N];
  cs_model t = *m;
  for (int k = 0; k < CS_NOISE_CAL_N; k++) {
    t.noise_sigma = cs_noise_cal_sigma[k];
    if (!cs_validate_labelled (&t, images, label_files, cls, false, false, &(*trials)[k],
            err))
      return false;
    f1[k] = cs_validation_f1 ((*trials)[k]);
    if (progress)
      fprintf (stderr, "calibrate: noise sigma %g: %d of %d\n", cs_noise_cal_sigma[k], k + 1,
          CS_NOISE_CAL_N);
  }
  m->noise_sigma = cs_noise_cal_sigma[cs_noise_cal_pick (f1)];
  return true;
}

std::string
cs_calibration_warning (const std::vector<cs_validation> &trials, double chosen_sigma)
{
  int k = -1;
  for (int j = 0; j < CS_NOISE_CAL_N && j < (int) trials.size (); j++)
    if (cs_noise_cal_sigma[j] == chosen_sigma)
      k = j;
  if (k < 0 || trials[k].with_target <= 0)
    return "";
  const double f = cs_validation_f1 (trials[k]);
  const double se = std::sqrt (f * (1 - f) / trials[k].with_target);
  int rival = -1;
  for (int j = 0; j < (int) trials.size () && j < CS_NOISE_CAL_N; j++)
    if (std::abs (j - k) >= 2 && cs_validation_f1 (trials[j]) >= f - se &&
        (rival < 0 || cs_validation_f1 (trials[j]) > cs_validation_f1 (trials[rival])))
      rival = j;
  if (rival < 0)
    return "";
  char line[512];
  snprintf (line, sizeof line, "uncertain noise calibration: noise-sigma %.1f (F1 %.3f) "
      "and %.1f (F1 %.3f) differ by less than one standard error (%.3f) over %ld images: "
      "which one is stored is chance; label more learning images, and compare the two "
      "with --validate on images held out", chosen_sigma, f, cs_noise_cal_sigma[rival],
      cs_validation_f1 (trials[rival]), se, trials[k].with_target);
  return line;
}

std::string
cs_pale_warning (const cs_validation &v, double sigma)
{
  if (v.core_pixels <= 0 || v.core_pale <= 0.25 * v.core_pixels)
    return "";
  char line[512];
  snprintf (line, sizeof line, "pale target: %.0f %% of the labelled target's core "
      "pixels are achromatic to the classifier at noise-sigma %.1f (below its "
      "saturation floor, never target) and %.0f %% are detected: a camera or light "
      "that shows the target paler loses it; label learning images where it looks pale "
      "(the calibration weighs them), or try a smaller colorclassify noise-sigma",
      100.0 * v.core_pale / v.core_pixels, sigma, 100.0 * v.core_detected / v.core_pixels);
  return line;
}

std::vector<std::string>
cs_model_warnings (const cs_model *m, double claimed)
{
  std::vector<std::string> w;
  char line[512];
  double cmax = 0, wmax = 0;
  for (int l = 0; l < m->n_conditions; l++) {
    cmax = std::max (cmax, m->cond[l].chroma_mean);
    wmax = std::max (wmax, m->cond[l].weight);
  }
  if (cmax < 0.15) {
    snprintf (line, sizeof line, "low chroma: the target is nearly grey (mean chroma at "
        "most %.3f < 0.15), where l1l2l3 is noise: expect false detections on grey and "
        "white surfaces", cmax);
    w.push_back (line);
  }
  for (int l = 0; l < m->n_conditions; l++) {
    const cs_condition *c = &m->cond[l];
    if (c->weight < 0.1 * wmax)
      continue;
    const double s1 = std::sqrt (c->cov[0][0]), s3 = std::sqrt (c->cov[1][1]);
    const double sc = std::sqrt (c->chroma_var);
    if ((s1 < 0.01 && s3 < 0.01) || sc < 0.03) {
      snprintf (line, sizeof line, "too narrow: condition %d spreads only sd(l1, l3) = "
          "(%.4f, %.4f), chroma sd %.3f: it will miss the target under other light, "
          "cameras or white balance; learn from more varied frames", l, s1, s3, sc);
      w.push_back (line);
    }
  }
  if (claimed > 0.1) {
    snprintf (line, sizeof line, "on the background? the model takes %.0f %% of a "
        "learning frame outside the target's region as target (> 10 %%): the region may "
        "be on the background, or the target's colour is all over the scene",
        100 * claimed);
    w.push_back (line);
  }
  return w;
}
