// bench/classify — full-frame 1920×1080 classification with 10 lighting conditions
// (cs_classifier_run) against OpenCV cvtColor(RGB2HSV) + inRange on the same frame,
// one core (cv::setNumThreads(1); the classifier has no threads of its own).
// Prints ms/frame of thread CPU time (median and minimum of the repetitions, the two
// timed alternately so both see the same machine load) for both and their ratio.
// Then real frames, when $CS_SHARED_DATA holds robocup_ml (meson sets it; else one
// "skipped" line): a model learned (cs_learner, SVD + EM) from the ball boxes of De
// Locht (20190606), the stills of the two other venues played as one sequence each,
// the same per-frame comparison.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>
#include <time.h>

extern "C" {
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "synth.h"
}

// Thread CPU time: the machine may be shared, and preemption is not our cost.
static double
now_ms ()
{
  struct timespec ts;
  clock_gettime (CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// One condition of a hand-built model from synthetic ball pixels (as the tests do).
static void
fill_condition (cs_condition *cd, const synth_scene *scene, synth_light light,
    unsigned seed)
{
  synth_scene s = *scene;
  s.light = light;
  const int n = 600;
  std::vector<uint8_t> rgb (3 * n);
  synth_patch (&s, n, seed, rgb.data ());
  double m[3] = { 0, 0, 0 }, s11 = 0, s13 = 0, s33 = 0, c1 = 0, c2 = 0;
  int k = 0;
  for (int i = 0; i < n; i++) {
    double h[3], c;
    if (!cs_l1l2l3 (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], CS_ACHROMATIC_DEFAULT,
            h, &c))
      continue;
    for (int j = 0; j < 3; j++)
      m[j] += h[j];
    s11 += h[0] * h[0]; s13 += h[0] * h[2]; s33 += h[2] * h[2];
    c1 += c; c2 += c * c;
    k++;
  }
  std::memset (cd, 0, sizeof *cd);
  for (int j = 0; j < 3; j++)
    cd->h_n[j] = m[j] / k;
  cd->cov[0][0] = s11 / k - cd->h_n[0] * cd->h_n[0] + 1e-4;
  cd->cov[0][1] = cd->cov[1][0] = s13 / k - cd->h_n[0] * cd->h_n[2];
  cd->cov[1][1] = s33 / k - cd->h_n[2] * cd->h_n[2] + 1e-4;
  cd->chroma_mean = c1 / k;
  cd->chroma_var = c2 / k - cd->chroma_mean * cd->chroma_mean;
  cd->weight = 0.1;
  cd->learned = true;
}

// The stills of one date folder (all robots, in name order) as RGB, and their ball
// boxes (YOLO labels, class 0; {0,0,0,0} without a ball).
struct Still {
  cv::Mat rgb;
  cs_rect ball;
};

static std::vector<Still>
load_stills (const std::string &dir)
{
  namespace fs = std::filesystem;
  std::vector<std::string> names;
  std::error_code ec;
  for (const fs::directory_entry &r : fs::directory_iterator (dir, ec))
    if (r.is_directory ())
      for (const fs::directory_entry &f : fs::directory_iterator (r.path (), ec))
        if (f.path ().extension () == ".jpg")
          names.push_back (f.path ().string ());
  std::sort (names.begin (), names.end ());
  std::vector<Still> out;
  for (const std::string &n : names) {
    cv::Mat bgr = cv::imread (n, cv::IMREAD_COLOR);
    if (bgr.empty ())
      continue;
    Still st;
    cv::cvtColor (bgr, st.rgb, cv::COLOR_BGR2RGB);
    st.ball = cs_rect { 0, 0, 0, 0 };
    FILE *f = std::fopen ((n.substr (0, n.size () - 4) + ".txt").c_str (), "r");
    if (f) {
      int c;
      double cx, cy, w, h;
      while (std::fscanf (f, "%d %lf %lf %lf %lf", &c, &cx, &cy, &w, &h) == 5)
        if (c == 0 && st.ball.width == 0) {
          const int W = st.rgb.cols, H = st.rgb.rows;
          st.ball = cs_rect { (int) ((cx - w / 2) * W), (int) ((cy - h / 2) * H),
            (int) (w * W), (int) (h * H) };
        }
      std::fclose (f);
    }
    out.push_back (std::move (st));
  }
  return out;
}

// Real frames (see the header); returns 0, or 1 when the data is there but no model
// could be learned from it.
static int
real_frames (int passes)
{
  const char *root = std::getenv ("CS_SHARED_DATA");
  const std::string base = root ? std::string (root) + "/robocup_ml" : "";
  if (!root || !std::filesystem::is_directory (base + "/20190606")) {
    std::printf ("real frames: skipped (no robocup_ml under $CS_SHARED_DATA)\n");
    return 0;
  }
  // learn: the middle of each ball box (half its sides) of De Locht's stills
  cs_learn_config lc;
  cs_learn_config_default (&lc);
  cs_learner *ln = nullptr;
  if (cs_learner_create (&lc, &ln) != CS_OK)
    return 1;
  for (const Still &st : load_stills (base + "/20190606")) {
    const cs_rect b = st.ball;
    if (b.width < 8 || b.height < 8)
      continue;
    const cs_image img = { st.rgb.data, st.rgb.cols, st.rgb.rows, (int) st.rgb.step,
      CS_PIX_RGB };
    cs_learner_add_frame (ln, &img, cs_rect { b.x + b.width / 4, b.y + b.height / 4,
        b.width / 2, b.height / 2 });
  }
  cs_model model;
  const cs_status ls = cs_learner_finish (ln, &model);
  const int n_frames = cs_learner_frames (ln);
  cs_learner_destroy (ln);
  if (ls != CS_OK) {
    std::fprintf (stderr, "bench-classify: no model from the De Locht stills\n");
    return 1;
  }
  std::printf ("real frames (RoboCup stills, one core): model learned from %d ball boxes "
      "of De Locht, %d conditions; each venue's stills as one sequence, %d passes\n",
      n_frames, model.n_conditions, passes);
  const struct { const char *dir, *venue; } sets[] = {
    { "20220715", "Bangkok" }, { "20230709", "Bordeaux" },
  };
  for (const auto &set : sets) {
   const std::vector<Still> stills = load_stills (base + "/" + set.dir);
   if (stills.empty ())
     continue;
   // σ as learned (not calibrated: the default noise model), and 24, what
   // colorservo-learn's calibration on labelled images picks for De Locht
   for (const double sigma : { model.noise_sigma, 24.0 }) {
    cs_model ms = model;
    ms.noise_sigma = sigma;
    cs_classifier *cls = nullptr;
    if (cs_classifier_create (&ms, nullptr, &cls) != CS_OK)
      return 1;
    std::vector<double> ours, cvt;
    double share = 0;
    long n = 0;
    std::vector<uint8_t> prob, mask;
    std::vector<int8_t> light;
    for (int pass = 0; pass < passes; pass++)
      for (const Still &st : stills) {
        const int W = st.rgb.cols, H = st.rgb.rows;
        prob.resize ((size_t) W * H);
        mask.resize ((size_t) W * H);
        light.resize ((size_t) W * H);
        const cs_image img = { st.rgb.data, W, H, (int) st.rgb.step, CS_PIX_RGB };
        cs_classify_stats cst;
        cv::Mat hsv, cvmask;
        const bool cv_first = (n & 1) != 0;   // alternate who goes first
        double tc = 0, to = 0;
        for (int k = 0; k < 2; k++) {
          const double a = now_ms ();
          if ((k == 0) == cv_first) {
            cv::cvtColor (st.rgb, hsv, cv::COLOR_RGB2HSV);
            cv::inRange (hsv, cv::Scalar (5, 100, 60), cv::Scalar (25, 255, 255), cvmask);
            tc = now_ms () - a;
          } else {
            cs_classifier_run (cls, &img, cs_rect { 0, 0, W, H }, prob.data (), mask.data (),
                light.data (), W, &cst);
            to = now_ms () - a;
          }
        }
        ours.push_back (to);
        cvt.push_back (tc);
        share += (double) cst.n_candidates / (double) cst.n_pixels;
        n++;
      }
    cs_classifier_destroy (cls);
    std::sort (ours.begin (), ours.end ());
    std::sort (cvt.begin (), cvt.end ());
    const double mo = ours[ours.size () / 2], mc = cvt[cvt.size () / 2];
    // the goal of the element's (issue 14, bench/element): ≤ 1.0 × OpenCV
    std::printf ("  %-8s %s, %zu stills %dx%d, model σ %s: %.1f %% of the pixels "
        "candidates, cs_classifier_run %.3f ms, OpenCV HSV + inRange %.3f ms, ratio "
        "%.2f (%s)\n", set.venue, set.dir, stills.size (), stills[0].rgb.cols,
        stills[0].rgb.rows, sigma > 0 ? "24" : "as learned", 100.0 * share / (double) n,
        mo, mc, mo / mc, mo / mc <= 1.0 ? "ok, goal <= 1.00" : "SHORT OF GOAL <= 1.00");
   }
  }
  return 0;
}

int
main (int argc, char **argv)
{
  const int W = 1920, H = 1080;
  int reps = argc > 1 ? std::atoi (argv[1]) : 30;
  if (reps < 3)
    reps = 3;
  cv::setNumThreads (1);

  synth_scene s;
  synth_scene_default (&s, W, H);
  s.shadow = 1;
  s.n_distractors = 12;
  synth_light lights[10] = {
    synth_light_neutral (1.0), synth_light_neutral (0.2), synth_light_warm (1.0),
    synth_light_cool (1.0), synth_light_warm (0.2), synth_light_cool (0.2),
    synth_light_kelvin (4000, 1.0), synth_light_kelvin (5000, 0.5),
    synth_light_kelvin (10000, 0.6), synth_light_neutral (0.5),
  };
  cs_model model;
  std::memset (&model, 0, sizeof model);
  model.version = CS_MODEL_VERSION;
  model.n_e = 10;
  model.n_conditions = 10;
  for (int l = 0; l < 10; l++)
    fill_condition (&model.cond[l], &s, lights[l], 100u + l);

  cs_classifier *cls = nullptr;
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  double t0 = now_ms ();
  if (cs_classifier_create (&model, &cfg, &cls) != CS_OK) {
    std::fprintf (stderr, "classifier creation failed\n");
    return 1;
  }
  double t_build = now_ms () - t0;
  std::printf ("classify benchmark: %dx%d RGB, %d lighting conditions, %d reps, 1 core\n",
      W, H, model.n_conditions, reps);
  std::printf ("  table build (create): %.2f ms\n", t_build);

  struct scenario { const char *name; synth_light light; int distractors; };
  const scenario sc[] = {
    { "typical: neutral light, 4 skin-like distractors", synth_light_neutral (0.8), 4 },
    { "hard: warm light, 12 distractors that look like the ball", synth_light_warm (0.6), 12 },
  };
  std::vector<uint8_t> rgb ((size_t) W * H * 3), truth ((size_t) W * H);
  std::vector<uint8_t> prob ((size_t) W * H), mask ((size_t) W * H);
  std::vector<int8_t> light ((size_t) W * H);
  for (const scenario &c : sc) {
    s.light = c.light;
    s.n_distractors = c.distractors;
    synth_render (&s, rgb.data (), W * 3, truth.data (), W);
    cs_classifier_reset (cls);
    cs_image img = { rgb.data (), W, H, W * 3, CS_PIX_RGB };
    cs_rect full = { 0, 0, W, H };
    cs_classify_stats st;
    cv::Mat frame (H, W, CV_8UC3, rgb.data ()), hsv, cvmask;
    const cv::Scalar lo (5, 100, 60), hi (25, 255, 255);
    std::vector<double> ours, base;
    for (int i = 0; i < reps + 2; i++) {   // 2 warm-up rounds, interleaved timing
      double a = now_ms ();
      cs_classifier_run (cls, &img, full, prob.data (), mask.data (), light.data (), W,
          &st);
      double b = now_ms ();
      cv::cvtColor (frame, hsv, cv::COLOR_RGB2HSV);
      cv::inRange (hsv, lo, hi, cvmask);
      double e = now_ms ();
      if (i >= 2) {
        ours.push_back (b - a);
        base.push_back (e - b);
      }
    }
    std::sort (ours.begin (), ours.end ());
    std::sort (base.begin (), base.end ());
    double mo = ours[ours.size () / 2], mb = base[base.size () / 2];
    double f1 = synth_f1 (mask.data (), W, truth.data (), W, W, H, 0, 0, 0, 0, nullptr,
        nullptr);
    std::printf ("scene %s\n", c.name);
    std::printf ("  cs_classifier_run (full frame)  : %8.3f ms/frame (min %.3f)\n", mo,
        ours[0]);
    std::printf ("  cvtColor RGB2HSV + inRange      : %8.3f ms/frame (min %.3f)\n", mb,
        base[0]);
    std::printf ("  ratio ours / OpenCV             : %8.3f (min/min %.3f)\n", mo / mb,
        ours[0] / base[0]);
    std::printf ("  candidates %ld of %ld pixels (%.2f %%), target %ld, F1 vs truth %.3f\n",
        st.n_candidates, st.n_pixels, 100.0 * st.n_candidates / st.n_pixels,
        st.n_target, f1);
    // a search window of 1/9 of the frame, as windowcrop would hand it over
    cs_rect win = { W / 3, H / 3, W / 3, H / 3 };
    std::vector<double> wt;
    for (int i = 0; i < reps; i++) {
      double a = now_ms ();
      cs_classifier_run (cls, &img, win, prob.data (), mask.data (), light.data (), W,
          &st);
      wt.push_back (now_ms () - a);
    }
    std::sort (wt.begin (), wt.end ());
    std::printf ("  cs_classifier_run (640x360 ROI) : %8.3f ms/frame\n",
        wt[wt.size () / 2]);
  }
  cs_classifier_destroy (cls);
  return real_frames (3);
}
