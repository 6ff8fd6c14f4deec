/* tests/model/learn.c — learning under varying light (paper 2.2.1, eq. 7–9, Fig. 1).
 *
 * Frames are rendered with tests/common/synth (dichromatic ball: body × light RGB ×
 * shading + white specular, gamma 2.2, sensor noise σ = 2 counts, fixed seeds): an
 * semi-matte orange ball (k_s = 0.2) under N distinct lights (30 frames each, intensity 0.40..0.68, below clipping and ±1 %
 * gain jitter per frame). The learner samples a 14×14 patch inside the ball.
 */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/model.h"
#include "synth.h"

#define W 48
#define H 48
#define FRAMES_PER_LIGHT 30

typedef struct {
  double gain[3];
} light_def;

/* N lights spread from red-rich to green-rich: the ball's nominal l1 runs from
 * about 0.47 to 0.09 (10 lights: ~0.04 apart). */
static light_def
light_of (int k, int n)
{
  double t = n > 1 ? (double) k / (n - 1) : 0.5;
  light_def l = {{1.0 - 0.55 * t, 0.26 + 0.74 * t, 1.0 - 0.20 * t}};
  return l;
}

static double
urand (unsigned *s)
{
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffffff) / 16777216.0;
}

/* Renders one frame of the ball under light k with per-frame jitter. */
static void
render (int k, int n, int frame, uint8_t *rgb, synth_light *used)
{
  synth_scene s;
  synth_scene_default (&s, W, H);
  s.radius = 20;
  s.cx = W / 2.0;
  s.cy = H / 2.0;
  s.n_distractors = 0;
  s.textured = 0;
  s.specular = 0.2; /* a semi-matte ball: a white highlight under a coloured light
                       spreads the pixel colours (σ_l1 ≈ 0.05 at k_s = 0.5) */
  unsigned st = 1000u * (unsigned) k + (unsigned) frame * 7919u + 17u;
  light_def l = light_of (k, n);
  double inten = 0.40 + 0.28 * urand (&st);
  s.light = synth_light_rgb (l.gain[0] * (1 + 0.02 * (urand (&st) - 0.5)),
      l.gain[1] * (1 + 0.02 * (urand (&st) - 0.5)),
      l.gain[2] * (1 + 0.02 * (urand (&st) - 0.5)), inten);
  s.seed = st;
  if (used)
    *used = s.light;
  ck_assert_int_eq (synth_render (&s, rgb, 3 * W, NULL, 0), 0);
}

static const cs_rect patch_region = {W / 2 - 7, H / 2 - 7, 14, 14};

static void
verbose_log (cs_log_level lvl, const char *msg, void *data)
{
  (void) data;
  if (lvl <= CS_LOG_INFO)
    printf ("  %s\n", msg);
}

/* Learns from n lights; fills truth[k] with the mean l1l2l3 of light k's frames. */
static cs_status
learn_lights_sep (int n, int max_conditions, double min_sep, cs_model *m, double truth[][3])
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cfg.max_conditions = max_conditions;
  if (min_sep >= 0)
    cfg.min_separation = min_sep;
  cfg.seed = 42;
  if (getenv ("CS_TEST_VERBOSE"))
    cfg.log = verbose_log;
  cs_learner *lr = NULL;
  ck_assert_int_eq (cs_learner_create (&cfg, &lr), CS_OK);
  static uint8_t rgb[W * H * 3];
  for (int k = 0; k < n; k++) {
    double acc[3] = {0, 0, 0};
    int cnt = 0;
    for (int f = 0; f < FRAMES_PER_LIGHT; f++) {
      render (k, n, f, rgb, NULL);
      cs_image img = {rgb, W, H, 3 * W, CS_PIX_RGB};
      ck_assert_int_eq (cs_learner_add_frame (lr, &img, patch_region), CS_OK);
      /* Ground truth: mean l1l2l3 over the region's chromatic pixels. */
      for (int y = patch_region.y; y < patch_region.y + patch_region.height; y++)
        for (int x = patch_region.x; x < patch_region.x + patch_region.width; x++) {
          const uint8_t *p = rgb + 3 * (y * W + x);
          double r = p[0], g = p[1], b = p[2];
          double d = fabs (r - g) + fabs (r - b) + fabs (g - b);
          if (d < 12)
            continue;
          acc[0] += fabs (r - g) / d;
          acc[1] += fabs (r - b) / d;
          acc[2] += fabs (g - b) / d;
          cnt++;
        }
    }
    for (int c = 0; c < 3; c++)
      truth[k][c] = acc[c] / cnt;
  }
  ck_assert_int_eq (cs_learner_frames (lr), n * FRAMES_PER_LIGHT);
  cs_status st = cs_learner_finish (lr, m);
  cs_learner_destroy (lr);
  return st;
}

static cs_status
learn_lights (int n, int max_conditions, cs_model *m, double truth[][3])
{
  return learn_lights_sep (n, max_conditions, -1, m, truth);
}

static const int light_counts[] = {1, 3, 5, 10};

START_TEST (test_em_count)
{
  const int n = light_counts[_i];
  cs_model m;
  double truth[16][3];
  const int max_c = 12;
  ck_assert_int_eq (learn_lights (n, max_c, &m, truth), CS_OK);
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
  printf ("model/learn: %2d lights -> %2d conditions; loglik per frame:", n, m.n_conditions);
  for (int i = 0; i < m.n_loglik; i++)
    printf (" %.3f", m.loglik[i]);
  printf ("\n");
  fflush (stdout);
  ck_assert_int_eq (m.n_conditions, n);
  /* Fig. 1: gains stay above the threshold up to the true count, then drop. */
  ck_assert_int_eq (m.n_loglik, n + 1);
  for (int k = 1; k < n; k++)
    ck_assert_msg (m.loglik[k] - m.loglik[k - 1] >= 0.05,
        "gain %d->%d = %g below threshold before the true count", k, k + 1,
        m.loglik[k] - m.loglik[k - 1]);
  if (n > 1) {
    ck_assert_msg (m.loglik[n] - m.loglik[n - 1] < 0.05, "gain after the true count %g",
        m.loglik[n] - m.loglik[n - 1]);
    /* The gain rule alone (colour-separation guard off) finds the same count. */
    cs_model m2;
    ck_assert_int_eq (learn_lights_sep (n, max_c, 0.0, &m2, truth), CS_OK);
    ck_assert_int_eq (m2.n_conditions, n);
  }
  /* n = 1: 30 frames in one EM dimension; the exposure spread of one light is not
   * Gaussian and a 2nd component gains ~0.1 nats, but the two halves have the same
   * colour (d² ≈ 0 < min_separation), so the guard keeps one condition. */

  /* Every light is matched by exactly one condition's nominal colour. */
  int used[CS_MODEL_MAX_CONDITIONS] = {0};
  double worst = 0;
  for (int k = 0; k < n; k++) {
    int best = -1;
    double bd = 1e9;
    for (int c = 0; c < m.n_conditions; c++) {
      double d = 0;
      for (int j = 0; j < 3; j++)
        d += (m.cond[c].h_n[j] - truth[k][j]) * (m.cond[c].h_n[j] - truth[k][j]);
      d = sqrt (d);
      if (d < bd) {
        bd = d;
        best = c;
      }
    }
    ck_assert_int_ge (best, 0);
    ck_assert_msg (!used[best], "light %d shares condition %d", k, best);
    used[best] = 1;
    if (bd > worst)
      worst = bd;
    ck_assert_msg (fabs (m.cond[best].weight - 1.0 / n) < 0.02, "weight %g for 1/%d",
        m.cond[best].weight, n);
  }
  printf ("model/learn: %2d lights: worst nominal-colour error %.5f\n", n, worst);
  ck_assert_double_lt (worst, 0.02); /* lights are ~0.04 apart */

  /* R⁻¹ (eq. 9) maps each nominal colour back near its q_e (eq. 13), and q_e σ̄
   * reproduces the nominal colour (eq. 6). */
  double worst_q = 0, worst_h = 0;
  for (int c = 0; c < m.n_conditions; c++) {
    double q[CS_MODEL_MAX_NE], num = 0, den = 0;
    for (int e = 0; e < m.n_e; e++) {
      q[e] = 0;
      for (int j = 0; j < 3; j++)
        q[e] += m.cond[c].h_n[j] * m.r_inv[j][e];
      num += (q[e] - m.cond[c].q_e[e]) * (q[e] - m.cond[c].q_e[e]);
      den += m.cond[c].q_e[e] * m.cond[c].q_e[e];
    }
    double rel = sqrt (num / den);
    if (rel > worst_q)
      worst_q = rel;
    double eh = 0;
    for (int j = 0; j < 3; j++) {
      double r = 0;
      for (int e = 0; e < m.n_e; e++)
        r += m.cond[c].q_e[e] * m.sigma_mean[e][j];
      eh += (r - m.cond[c].h_n[j]) * (r - m.cond[c].h_n[j]);
    }
    if (sqrt (eh) > worst_h)
      worst_h = sqrt (eh);
    /* Covariances: SPD and of the size the pixel spread implies (σ < 0.05). */
    ck_assert_double_gt (m.cond[c].cov[0][0], 0);
    ck_assert_double_lt (sqrt (m.cond[c].cov[0][0]), 0.05);
    ck_assert_double_gt (m.cond[c].chroma_mean, 0.3);
  }
  printf ("model/learn: %2d lights: R^-1 relative q_e error %.2e, q_e sigma h_n error %.2e\n",
      n, worst_q, worst_h);
  ck_assert_double_lt (worst_q, n <= 3 ? 1e-6 : 0.02);
  ck_assert_double_lt (worst_h, 1e-3);
  ck_assert_int_eq (m.n_frames, n * FRAMES_PER_LIGHT);
  ck_assert_int_eq (m.n_pixels, 64);
  ck_assert_int_eq (m.n_e, 10);
}
END_TEST

/* max_conditions caps the growth: 5 lights, at most 3 conditions. */
START_TEST (test_em_cap)
{
  cs_model m;
  double truth[16][3];
  ck_assert_int_eq (learn_lights (5, 3, &m, truth), CS_OK);
  ck_assert_int_eq (m.n_conditions, 3);
  ck_assert_int_eq (m.n_loglik, 3);
  ck_assert_double_gt (m.loglik[2] - m.loglik[1], 0.05);
}
END_TEST

/* Same input, same seed: same model, bit for bit. */
START_TEST (test_deterministic)
{
  cs_model a, b;
  double truth[16][3];
  ck_assert_int_eq (learn_lights (3, 10, &a, truth), CS_OK);
  ck_assert_int_eq (learn_lights (3, 10, &b, truth), CS_OK);
  ck_assert_int_eq (memcmp (&a, &b, sizeof a), 0);
}
END_TEST

static int log_lines, log_em_lines;

static void
count_log (cs_log_level lvl, const char *msg, void *data)
{
  (void) lvl;
  (void) data;
  log_lines++;
  if (strstr (msg, "log-likelihood"))
    log_em_lines++;
}

START_TEST (test_progress_log)
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cfg.log = count_log;
  cs_learner *lr;
  ck_assert_int_eq (cs_learner_create (&cfg, &lr), CS_OK);
  static uint8_t rgb[W * H * 3];
  for (int k = 0; k < 2; k++)
    for (int f = 0; f < 20; f++) {
      render (k, 2, f, rgb, NULL);
      cs_image img = {rgb, W, H, 3 * W, CS_PIX_RGB};
      ck_assert_int_eq (cs_learner_add_frame (lr, &img, patch_region), CS_OK);
    }
  cs_model m;
  log_lines = log_em_lines = 0;
  ck_assert_int_eq (cs_learner_finish (lr, &m), CS_OK);
  ck_assert_int_eq (m.n_conditions, 2);
  ck_assert_int_eq (log_em_lines, m.n_loglik);
  ck_assert_int_gt (log_lines, m.n_loglik + 2);
  cs_learner_destroy (lr);
}
END_TEST

/* Few frames (f = 12 < 2·max_conditions): EM runs in one dimension and still
 * separates two lights. */
START_TEST (test_few_frames)
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cfg.min_frames = 10;
  cs_learner *lr;
  ck_assert_int_eq (cs_learner_create (&cfg, &lr), CS_OK);
  static uint8_t rgb[W * H * 3];
  for (int k = 0; k < 2; k++)
    for (int f = 0; f < 6; f++) {
      render (k, 2, f, rgb, NULL);
      cs_image img = {rgb, W, H, 3 * W, CS_PIX_RGB};
      ck_assert_int_eq (cs_learner_add_frame (lr, &img, patch_region), CS_OK);
    }
  cs_model m;
  ck_assert_int_eq (cs_learner_finish (lr, &m), CS_OK);
  ck_assert_int_eq (m.n_conditions, 2);
  ck_assert_double_lt (fabs (m.cond[0].weight - 0.5), 1e-6);
  cs_learner_destroy (lr);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_learner *lr = (cs_learner *) 0x1;
  cs_learn_config base, c;
  cs_learn_config_default (&base);
  ck_assert_int_eq (cs_learn_config_check (&base), CS_OK);
  ck_assert_int_eq (cs_learner_create (NULL, &lr), CS_ERR_ARG);
  ck_assert_ptr_null (lr);
  ck_assert_int_eq (cs_learner_create (&base, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_learn_config_check (NULL), CS_ERR_ARG);
#define BAD(field, value)                                                  \
  do {                                                                     \
    c = base;                                                              \
    c.field = value;                                                       \
    ck_assert_msg (cs_learner_create (&c, &lr) == CS_ERR_ARG,              \
        "%s = %s accepted", #field, #value);                               \
  } while (0)
  BAD (n_e, 0);
  BAD (n_e, -3);
  BAD (n_e, CS_MODEL_MAX_NE + 1);
  BAD (max_conditions, 0);
  BAD (max_conditions, CS_MODEL_MAX_CONDITIONS + 1);
  BAD (loglik_gain, 0.0);
  BAD (loglik_gain, -1.0);
  BAD (loglik_gain, NAN);
  BAD (loglik_gain, INFINITY);
  BAD (patch_pixels, 0);
  BAD (patch_pixels, CS_LEARN_MAX_PATCH + 1);
  BAD (patch_pixels, 3);      /* 3·p = 9 < n_e = 10 */
  BAD (min_frames, 1);
  BAD (min_frames, 9);        /* < n_e */
  BAD (min_chroma, -0.1);
  BAD (min_chroma, 2.0);
  BAD (min_chroma, NAN);
#undef BAD
  /* Calls on a valid learner with bad arguments. */
  ck_assert_int_eq (cs_learner_create (&base, &lr), CS_OK);
  static uint8_t rgb[W * H * 3];
  render (0, 1, 0, rgb, NULL);
  cs_image img = {rgb, W, H, 3 * W, CS_PIX_RGB};
  ck_assert_int_eq (cs_learner_add_frame (NULL, &img, patch_region), CS_ERR_ARG);
  ck_assert_int_eq (cs_learner_add_frame (lr, NULL, patch_region), CS_ERR_ARG);
  cs_image bad = img;
  bad.stride = 2;
  ck_assert_int_eq (cs_learner_add_frame (lr, &bad, patch_region), CS_ERR_ARG);
  bad = img;
  bad.format = CS_PIX_N_FORMATS;
  ck_assert_int_eq (cs_learner_add_frame (lr, &bad, patch_region), CS_ERR_ARG);
  cs_rect outside = {W + 5, 0, 10, 10}, empty = {5, 5, 0, 4};
  ck_assert_int_eq (cs_learner_add_frame (lr, &img, outside), CS_ERR_ARG);
  ck_assert_int_eq (cs_learner_add_frame (lr, &img, empty), CS_ERR_ARG);
  ck_assert_int_eq (cs_learner_add_pixels (lr, rgb, 10), CS_ERR_ARG);
  ck_assert_int_eq (cs_learner_add_pixels (lr, NULL, 100), CS_ERR_ARG);
  ck_assert_int_eq (cs_learner_frames (lr), 0);
  cs_model m;
  ck_assert_int_eq (cs_learner_finish (lr, &m), CS_ERR_NODATA);
  ck_assert_int_eq (cs_learner_finish (lr, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_learner_finish (NULL, &m), CS_ERR_ARG);
  /* A region partly outside is clipped, not an error. */
  cs_rect partial = {W / 2, H / 2 - 4, W, 8};
  ck_assert_int_eq (cs_learner_add_frame (lr, &img, partial), CS_OK);
  cs_learner_destroy (lr);
  cs_learner_destroy (NULL);
}
END_TEST

/* Grey pixels are skipped; a grey region gives CS_ERR_NODATA and no frame. */
START_TEST (test_grey_skipped)
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cs_learner *lr;
  ck_assert_int_eq (cs_learner_create (&cfg, &lr), CS_OK);
  uint8_t grey[32 * 32 * 3];
  for (int i = 0; i < 32 * 32; i++) {
    grey[3 * i] = (uint8_t) (120 + i % 3);
    grey[3 * i + 1] = 121;
    grey[3 * i + 2] = (uint8_t) (119 + i % 2);
  }
  cs_image img = {grey, 32, 32, 96, CS_PIX_RGB};
  cs_rect all = {0, 0, 32, 32};
  ck_assert_int_eq (cs_learner_add_frame (lr, &img, all), CS_ERR_NODATA);
  ck_assert_int_eq (cs_learner_add_pixels (lr, grey, 32 * 32), CS_ERR_NODATA);
  /* Half grey, half orange pixels: the patch takes only the orange ones. */
  uint8_t mix[200 * 3];
  for (int i = 0; i < 200; i++) {
    const uint8_t *src = (i % 2) ? (const uint8_t[]) {230, 120, 40} : grey;
    memcpy (mix + 3 * i, src, 3);
  }
  ck_assert_int_eq (cs_learner_add_pixels (lr, mix, 200), CS_OK);
  ck_assert_int_eq (cs_learner_frames (lr), 1);
  /* BGRX layout is read with its own byte order. */
  uint8_t bgrx[16 * 16 * 4];
  for (int i = 0; i < 256; i++) {
    bgrx[4 * i] = 40; bgrx[4 * i + 1] = 120; bgrx[4 * i + 2] = 230; bgrx[4 * i + 3] = 0;
  }
  cs_image bimg = {bgrx, 16, 16, 64, CS_PIX_BGRX};
  cs_rect b = {0, 0, 16, 16};
  ck_assert_int_eq (cs_learner_add_frame (lr, &bimg, b), CS_OK);
  ck_assert_int_eq (cs_learner_frames (lr), 2);
  cs_learner_reset (lr);
  ck_assert_int_eq (cs_learner_frames (lr), 0);
  cs_learner_destroy (lr);
}
END_TEST

/* Degenerate input: every frame the same patch (zero variance in Q). One condition,
 * finite numbers, a valid model. */
START_TEST (test_constant_input)
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cs_learner *lr;
  ck_assert_int_eq (cs_learner_create (&cfg, &lr), CS_OK);
  uint8_t px[64 * 3];
  for (int i = 0; i < 64; i++) {
    px[3 * i] = (uint8_t) (200 + i % 5);
    px[3 * i + 1] = (uint8_t) (100 + i % 7);
    px[3 * i + 2] = 40;
  }
  for (int f = 0; f < 30; f++)
    ck_assert_int_eq (cs_learner_add_pixels (lr, px, 64), CS_OK);
  cs_model m;
  ck_assert_int_eq (cs_learner_finish (lr, &m), CS_OK);
  ck_assert_int_eq (m.n_conditions, 1);
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
  ck_assert_double_eq_tol (m.cond[0].weight, 1.0, 1e-12);
  /* Finishing again (more frames may come) gives the same model. */
  cs_model m2;
  ck_assert_int_eq (cs_learner_finish (lr, &m2), CS_OK);
  ck_assert_int_eq (memcmp (&m, &m2, sizeof m), 0);
  cs_learner_destroy (lr);
}
END_TEST

static Suite *
learn_suite (void)
{
  Suite *s = suite_create ("model-learn");
  TCase *tc = tcase_create ("em");
  tcase_set_timeout (tc, 120);
  tcase_add_loop_test (tc, test_em_count, 0, 4);
  tcase_add_test (tc, test_em_cap);
  tcase_add_test (tc, test_deterministic);
  tcase_add_test (tc, test_progress_log);
  tcase_add_test (tc, test_few_frames);
  suite_add_tcase (s, tc);
  TCase *tb = tcase_create ("api");
  tcase_add_test (tb, test_bad_config);
  tcase_add_test (tb, test_grey_skipped);
  tcase_add_test (tb, test_constant_input);
  suite_add_tcase (s, tb);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (learn_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
