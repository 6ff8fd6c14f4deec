/* tests/colour/test-noise.c — the sensor-noise estimate (colorservo/noise.h) on
 * synth scenes (textured background, ball, distractors: edges and texture that must
 * not count as noise) with known noise: synth's own constant σ, and Gaussian noise
 * of a known constant or level-dependent σ(x) = σ128 · (x/128)^(−p) added to a
 * noise-free rendering. Tolerances: σ128 within 10 %, p within ±0.15 (the brief
 * asked for 15 % and ±0.2; seen: ≤ 4 % and ≤ 0.05). The expectation includes the
 * 8-bit rounding's variance 1/12; what is left is the scene's own rounding (an added-
 * noise frame is rounded twice) and texture curvature, ~0.4 count in quadrature
 * (test_noise_free), so the estimate errs high by a few per cent at small σ.
 * Also: too little data → CS_ERR_NODATA, black / white / saturated frames finite,
 * pixel formats, bad arguments, and the cost on a 640×480 frame. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/model.h"
#include "colorservo/noise.h"
#include "synth.h"

#define W 320
#define H 240

/* light intensities of the frames of one test: together the background and the
 * ball cover codes ~30..240 */
static const double intensities[] = { 0.15, 0.4, 1.0, 2.0 };
#define N_INT ((int) (sizeof intensities / sizeof intensities[0]))

/* the renderer's own generator (synth.h) */
typedef synth_rng rng_t;

/* Adds N(0, σ(x)²), σ(x) = s128 · (max(x, 8)/128)^(−p) at the clean code x, rounds
 * and clamps. */
static void
add_noise (uint8_t *rgb, size_t n, double s128, double p, uint64_t seed)
{
  rng_t r = { seed * 0x2545F4914F6CDD1DULL + 5 };
  for (size_t i = 0; i < n; i++) {
    double x = rgb[i], sx = s128 * pow (fmax (x, 8.0) / 128.0, -p);
    double v = floor (x + sx * synth_rng_gauss (&r) + 0.5);
    rgb[i] = (uint8_t) (v < 0 ? 0 : v > 255 ? 255 : v);
  }
}

static void
print_result (const char *what, cs_status st, const cs_noise_result *r)
{
  printf ("%s: %s: sigma128 %.3f exponent %.3f (se %.3f, rms log residual %.3f) "
      "from %ld samples in %d bins, %ld frames\n", what, cs_strerror (st), r->sigma128,
      r->exponent, r->exponent_se, r->rms_log_residual, r->n_samples, r->n_bins,
      r->n_frames);
  for (int b = 0; b < r->n_level_bins; b++)
    if (r->bin[b].count > 0)
      printf ("  bin %2d level %6.1f count %8ld sigma %.3f%s\n", b, r->bin[b].level,
          r->bin[b].count, r->bin[b].sigma, r->bin[b].used ? " *" : "");
}

static void
check_finite (const cs_noise_result *r)
{
  ck_assert (isfinite (r->sigma128) && isfinite (r->exponent));
  ck_assert (isfinite (r->exponent_se) && isfinite (r->rms_log_residual));
  for (int b = 0; b < r->n_level_bins; b++)
    ck_assert (isfinite (r->bin[b].level) && isfinite (r->bin[b].sigma));
}

/* Renders the test's frames (synth noise `synth_sigma`, then `add_noise` with
 * s128/p when s128 > 0) into the estimator. */
static void
feed_scenes (cs_noise_est *e, double synth_sigma, double s128, double p, unsigned seed)
{
  uint8_t *rgb = malloc ((size_t) W * H * 3);
  ck_assert_ptr_nonnull (rgb);
  for (int i = 0; i < N_INT; i++) {
    synth_scene sc;
    synth_scene_default (&sc, W, H);
    sc.light = synth_light_neutral (intensities[i]);
    sc.noise_sigma = synth_sigma;
    sc.seed = seed + (unsigned) i;
    sc.shadow = i & 1;
    ck_assert_int_eq (synth_render (&sc, rgb, 3 * W, NULL, 0), 0);
    if (s128 > 0)
      add_noise (rgb, (size_t) W * H * 3, s128, p, seed * 31u + (unsigned) i);
    cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
    ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_OK);
  }
  free (rgb);
}

static void
expect (const char *what, double synth_sigma, double s128, double p, unsigned seed)
{
  cs_noise_est *e = NULL;
  ck_assert_int_eq (cs_noise_create (NULL, &e), CS_OK);
  feed_scenes (e, synth_sigma, s128, p, seed);
  cs_noise_result r;
  cs_status st = cs_noise_estimate (e, &r);
  print_result (what, st, &r);
  ck_assert_int_eq (st, CS_OK);
  check_finite (&r);
  /* the truth at code 128, with the rounding's 1/12 */
  double s_true = s128 > 0 ? s128 : synth_sigma;
  double expect128 = sqrt (s_true * s_true + 1.0 / 12.0);
  double p_true = s128 > 0 ? p : 0.0;
  printf ("  expected sigma128 %.3f (error %+.1f %%), exponent %.2f (error %+.3f)\n",
      expect128, 100 * (r.sigma128 / expect128 - 1), p_true, r.exponent - p_true);
  ck_assert_msg (fabs (r.sigma128 / expect128 - 1) < 0.10, "%s: sigma128 %.3f, true %.3f",
      what, r.sigma128, expect128);
  ck_assert_msg (fabs (r.exponent - p_true) < 0.15, "%s: exponent %.3f, true %.3f", what,
      r.exponent, p_true);
  ck_assert_int_ge (r.n_bins, 5);
  ck_assert_int_eq (r.n_frames, N_INT);
  cs_noise_destroy (e);
}

START_TEST (test_synth_noise)
{
  /* synth's own sensor noise: constant σ after gamma (exponent 0) */
  expect ("synth sigma 2", 2.0, 0, 0, 1);
  expect ("synth sigma 4", 4.0, 0, 0, 11);
}
END_TEST

START_TEST (test_added_noise)
{
  expect ("constant sigma 3", 0.0, 3.0, 0.0, 21);
  expect ("sigma128 2.4 exponent 0.7 (classify defaults)", 0.0, 2.4, 0.7, 31);
  expect ("sigma128 1.5 exponent 0.4", 0.0, 1.5, 0.4, 41);
  expect ("sigma128 3 exponent 1.0", 0.0, 3.0, 1.0, 51);
}
END_TEST

/* The estimate must see the noise, not the scene: without noise, σ is far below a
 * count (only the scene's rounding and its curvature are left). */
START_TEST (test_noise_free)
{
  cs_noise_est *e = NULL;
  ck_assert_int_eq (cs_noise_create (NULL, &e), CS_OK);
  feed_scenes (e, 0.0, 0, 0, 61);
  cs_noise_result r;
  cs_status st = cs_noise_estimate (e, &r);
  print_result ("noise-free", st, &r);
  check_finite (&r);
  for (int b = 0; b < r.n_level_bins; b++)
    if (r.bin[b].used)
      ck_assert_msg (r.bin[b].sigma < 0.6, "bin %d sigma %.3f", b, r.bin[b].sigma);
  cs_noise_destroy (e);
}
END_TEST

START_TEST (test_too_little_data)
{
  cs_noise_est *e = NULL;
  ck_assert_int_eq (cs_noise_create (NULL, &e), CS_OK);
  cs_noise_result r;
  /* nothing added */
  ck_assert_int_eq (cs_noise_estimate (e, &r), CS_ERR_NODATA);
  check_finite (&r);
  ck_assert_int_eq (r.n_bins, 0);
  ck_assert (r.sigma128 == 0 && r.exponent == 0);

  /* a small frame: under min_bin_count samples in every bin */
  enum { SW = 24, SH = 18 };
  uint8_t small[SW * SH * 3];
  synth_scene sc;
  synth_scene_default (&sc, SW, SH);
  ck_assert_int_eq (synth_render (&sc, small, 3 * SW, NULL, 0), 0);
  cs_image img = { small, SW, SH, 3 * SW, CS_PIX_RGB };
  ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_OK);
  ck_assert_int_eq (cs_noise_estimate (e, &r), CS_ERR_NODATA);
  check_finite (&r);
  ck_assert_int_eq (r.n_frames, 1);

  /* frames of 1×1, 2×2 and 1×W add nothing */
  cs_image tiny = { small, 2, 2, 3 * SW, CS_PIX_RGB };
  ck_assert_int_eq (cs_noise_add_frame (e, &tiny), CS_OK);
  cs_image row = { small, SW, 1, 3 * SW, CS_PIX_RGB };
  ck_assert_int_eq (cs_noise_add_frame (e, &row), CS_OK);

  /* a large flat grey frame: plenty of samples but one level, the exponent is
   * undetermined */
  cs_noise_reset (e);
  uint8_t *rgb = malloc ((size_t) W * H * 3);
  ck_assert_ptr_nonnull (rgb);
  memset (rgb, 120, (size_t) W * H * 3);
  add_noise (rgb, (size_t) W * H * 3, 2.0, 0.0, 7);
  cs_image flat = { rgb, W, H, 3 * W, CS_PIX_RGB };
  ck_assert_int_eq (cs_noise_add_frame (e, &flat), CS_OK);
  cs_status st = cs_noise_estimate (e, &r);
  print_result ("flat grey 120", st, &r);
  ck_assert_int_eq (st, CS_ERR_NODATA);
  check_finite (&r);
  ck_assert_int_eq (r.n_frames, 1);
  /* its bin is measured all the same */
  int b120 = 120 / 16;
  ck_assert (r.bin[b120].used);
  ck_assert (fabs (r.bin[b120].sigma / sqrt (4.0 + 1.0 / 12) - 1) < 0.1);
  free (rgb);
  cs_noise_destroy (e);
}
END_TEST

/* Black, white, saturated, clipped-noise and alternating frames: no NaN, no crash;
 * fully clipped frames give no data. */
START_TEST (test_extremes)
{
  uint8_t *rgb = malloc ((size_t) W * H * 3);
  ck_assert_ptr_nonnull (rgb);
  for (int kind = 0; kind < 7; kind++) {
    cs_noise_est *e = NULL;
    ck_assert_int_eq (cs_noise_create (NULL, &e), CS_OK);
    for (int i = 0; i < W * H; i++) {
      uint8_t *p = rgb + 3 * i;
      int x = i % W, y = i / W;
      switch (kind) {
      case 0: p[0] = p[1] = p[2] = 0; break;                          /* black */
      case 1: p[0] = p[1] = p[2] = 255; break;                        /* white */
      case 2: p[0] = 255; p[1] = 0; p[2] = 0; break;                  /* red */
      case 3: p[0] = p[1] = p[2] = (x < W / 2) ? 0 : 255; break;      /* halves */
      case 4: p[0] = p[1] = p[2] = ((x + y) & 1) ? 255 : 0; break;    /* checkers */
      case 5: p[0] = p[1] = p[2] = 2; break;                          /* near black */
      default: p[0] = p[1] = p[2] = 252; break;                       /* near white */
      }
    }
    if (kind >= 5)
      add_noise (rgb, (size_t) W * H * 3, 3.0, 0.0, 100 + kind);
    cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
    ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_OK);
    cs_noise_result r;
    cs_status st = cs_noise_estimate (e, &r);
    ck_assert_int_eq (st, CS_ERR_NODATA);
    check_finite (&r);
    ck_assert_int_eq (r.n_bins, 0);
    cs_noise_destroy (e);
  }
  free (rgb);
}
END_TEST

/* Every pixel format gives the same estimate (the channels are pooled). */
START_TEST (test_formats)
{
  uint8_t *rgb = malloc ((size_t) W * H * 3), *px = malloc ((size_t) W * H * 4);
  ck_assert_ptr_nonnull (rgb);
  ck_assert_ptr_nonnull (px);
  synth_scene sc;
  synth_scene_default (&sc, W, H);
  ck_assert_int_eq (synth_render (&sc, rgb, 3 * W, NULL, 0), 0);
  cs_noise_result ref = { 0 };
  for (int f = 0; f < CS_PIX_N_FORMATS; f++) {
    cs_pixlayout lay;
    ck_assert_int_eq (cs_pixfmt_layout ((cs_pixfmt) f, &lay), CS_OK);
    memset (px, 77, (size_t) W * H * 4);
    for (int i = 0; i < W * H; i++) {
      px[i * lay.bpp + lay.r] = rgb[3 * i];
      px[i * lay.bpp + lay.g] = rgb[3 * i + 1];
      px[i * lay.bpp + lay.b] = rgb[3 * i + 2];
    }
    cs_noise_est *e = NULL;
    ck_assert_int_eq (cs_noise_create (NULL, &e), CS_OK);
    cs_image img = { px, W, H, lay.bpp * W, (cs_pixfmt) f };
    ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_OK);
    cs_noise_result r;
    cs_noise_estimate (e, &r);
    if (f == 0)
      ref = r;
    for (int b = 0; b < r.n_level_bins; b++) {
      ck_assert_int_eq (r.bin[b].count, ref.bin[b].count);
      ck_assert (r.bin[b].sigma == ref.bin[b].sigma);
    }
    ck_assert_int_gt (r.n_bins, 0);
    cs_noise_destroy (e);
  }
  free (rgb);
  free (px);
}
END_TEST

START_TEST (test_bad_args)
{
  cs_noise_est *e = NULL;
  cs_noise_config c;
  cs_noise_config_default (&c);
  ck_assert_int_eq (cs_noise_create (&c, NULL), CS_ERR_ARG);
  cs_noise_config bad[9];
  for (int i = 0; i < 9; i++)
    bad[i] = c;
  bad[0].bin_width = 3;
  bad[1].bin_width = 65;
  bad[2].min_bin_count = 9;
  bad[3].min_bins = 2;
  bad[4].min_span = NAN;
  bad[5].flat_k = 0;
  bad[6].fit_lo = -1;
  bad[7].fit_hi = 256;
  bad[8].fit_lo = bad[8].fit_hi = 100;
  for (int i = 0; i < 9; i++) {
    ck_assert_int_eq (cs_noise_create (&bad[i], &e), CS_ERR_ARG);
    ck_assert_ptr_null (e);
  }
  c.bin_width = 4;   /* the smallest: CS_NOISE_MAX_BINS bins */
  ck_assert_int_eq (cs_noise_create (&c, &e), CS_OK);
  ck_assert_int_eq (cs_noise_add_frame (e, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_noise_add_frame (NULL, NULL), CS_ERR_ARG);
  uint8_t px[27] = { 0 };
  cs_image img = { px, 3, 3, 8, CS_PIX_RGB };   /* stride < row */
  ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_ERR_ARG);
  img.stride = 9;
  img.format = CS_PIX_N_FORMATS;
  ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_ERR_ARG);
  cs_noise_result r;
  ck_assert_int_eq (cs_noise_estimate (NULL, &r), CS_ERR_ARG);
  ck_assert_int_eq (cs_noise_estimate (e, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_noise_estimate (e, &r), CS_ERR_NODATA);
  ck_assert_int_eq (r.n_level_bins, CS_NOISE_MAX_BINS);
  cs_noise_destroy (e);
  cs_noise_destroy (NULL);
  cs_noise_reset (NULL);
}
END_TEST

/* The cost of one 640×480 frame (printed; bounded loosely, not under valgrind). */
/* The calibration grid and its rule (noise.h "Calibration"): ascending σ from the
 * default, the best F1, the smallest σ within CS_NOISE_CAL_TIE of it, bad scores 0. */
START_TEST (test_calibration_pick)
{
  ck_assert (cs_noise_cal_sigma[0] == 2.4);
  for (int k = 1; k < CS_NOISE_CAL_N; k++)
    ck_assert (cs_noise_cal_sigma[k] > cs_noise_cal_sigma[k - 1]);
  ck_assert (cs_noise_cal_sigma[CS_NOISE_CAL_N - 1] <= CS_MODEL_MAX_NOISE_SIGMA);
  double f[CS_NOISE_CAL_N] = { 0.136, 0.186, 0.169, 0.153, 0.254, 0.424, 0.523, 0.185 };
  ck_assert_int_eq (cs_noise_cal_pick (f), 6);
  f[5] = 0.515;                       /* within the tie of the best: the smaller σ */
  ck_assert_int_eq (cs_noise_cal_pick (f), 5);
  for (int k = 0; k < CS_NOISE_CAL_N; k++)
    f[k] = 0.875;                     /* σ does not matter: the default */
  ck_assert_int_eq (cs_noise_cal_pick (f), 0);
  for (int k = 0; k < CS_NOISE_CAL_N; k++)
    f[k] = 0;
  f[0] = NAN;
  f[3] = 0.2;
  ck_assert_int_eq (cs_noise_cal_pick (f), 3);
  f[3] = INFINITY;                    /* not a score: counts as 0, like all of them */
  ck_assert_int_eq (cs_noise_cal_pick (f), 1);
}
END_TEST

START_TEST (test_cost)
{
  enum { BW = 640, BH = 480 };
  uint8_t *rgb = malloc ((size_t) BW * BH * 3);
  ck_assert_ptr_nonnull (rgb);
  synth_scene sc;
  synth_scene_default (&sc, BW, BH);
  ck_assert_int_eq (synth_render (&sc, rgb, 3 * BW, NULL, 0), 0);
  cs_noise_est *e = NULL;
  ck_assert_int_eq (cs_noise_create (NULL, &e), CS_OK);
  cs_image img = { rgb, BW, BH, 3 * BW, CS_PIX_RGB };
  int reps = getenv ("CS_UNDER_VALGRIND") ? 1 : 10;
  double best = INFINITY;
  for (int i = 0; i < reps; i++) {
    struct timespec t0, t1;
    clock_gettime (CLOCK_MONOTONIC, &t0);
    ck_assert_int_eq (cs_noise_add_frame (e, &img), CS_OK);
    clock_gettime (CLOCK_MONOTONIC, &t1);
    double ms = (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
    best = fmin (best, ms);
  }
  struct timespec t0, t1;
  cs_noise_result r;
  clock_gettime (CLOCK_MONOTONIC, &t0);
  cs_noise_estimate (e, &r);
  clock_gettime (CLOCK_MONOTONIC, &t1);
  double fit_ms = (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
  printf ("cost: cs_noise_add_frame on 640x480 RGB: %.2f ms (best of %d); "
      "cs_noise_estimate %.3f ms\n", best, reps, fit_ms);
  if (!getenv ("CS_UNDER_VALGRIND"))
    ck_assert_msg (best < 250, "%.1f ms per 640x480 frame", best);
  cs_noise_destroy (e);
  free (rgb);
}
END_TEST

static Suite *
noise_suite (void)
{
  Suite *s = suite_create ("colour/noise");
  TCase *tc = tcase_create ("noise");
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_synth_noise);
  tcase_add_test (tc, test_calibration_pick);
  tcase_add_test (tc, test_added_noise);
  tcase_add_test (tc, test_noise_free);
  tcase_add_test (tc, test_too_little_data);
  tcase_add_test (tc, test_extremes);
  tcase_add_test (tc, test_formats);
  tcase_add_test (tc, test_bad_args);
  tcase_add_test (tc, test_cost);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (noise_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
