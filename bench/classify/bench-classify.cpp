// bench/classify — full-frame 1920×1080 classification with 10 lighting conditions
// (cs_classifier_run) against OpenCV cvtColor(RGB2HSV) + inRange on the same frame,
// one core (cv::setNumThreads(1); the classifier has no threads of its own).
// Prints ms/frame of thread CPU time (median and minimum of the repetitions, the two
// timed alternately so both see the same machine load) for both and their ratio.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>
#include <time.h>

extern "C" {
#include "colorservo/classify.h"
#include "colorservo/colour.h"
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
  return 0;
}
