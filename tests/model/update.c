/* tests/model/update.c — online model update (paper 2.2.3, eq. 13).
 *
 * A model is learned (tests/common/synth, fixed seeds) from a semi-matte orange ball
 * under two lights (red-rich and green-rich); patches under a third, intermediate
 * light, under a known light, of a grey object and of a green object are then offered
 * to cs_model_update.
 */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/blob.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "synth.h"

#define W 48
#define H 48

static synth_scene
scene (const double gain[3], const double body[3], unsigned seed)
{
  synth_scene s;
  synth_scene_default (&s, W, H);
  s.radius = 20;
  s.cx = W / 2.0;
  s.cy = H / 2.0;
  s.n_distractors = 0;
  s.textured = 0;
  s.specular = 0.2;
  memcpy (s.body, body, sizeof s.body);
  s.light = synth_light_rgb (gain[0], gain[1], gain[2], 0.45 + 0.2 * ((seed * 37) % 11) / 10.0);
  s.seed = seed;
  return s;
}

static const double orange[3] = {0.85, 0.30, 0.06};
/* A green object: G > R > B puts |G−B| first (l3 = 1/2), off the orange ball's
 * l2 = 1/2 segment. (An azure object, B > G > R, would fall on the orange's own
 * segment: l1l2l3 drops the sign of the differences, so complementary hues share
 * nominal colours — no update rule in l1l2l3 alone can reject those.) */
static const double green[3] = {0.20, 0.70, 0.08};
static const double light_red[3] = {1.0, 0.26, 1.0};
static const double light_mid[3] = {0.72, 0.63, 0.9};
static const double light_green[3] = {0.45, 1.0, 0.8};
static const cs_rect region = {W / 2 - 7, H / 2 - 7, 14, 14};

static cs_model learned;

static void
learn_two (void)
{
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cs_learner *lr;
  ck_assert_int_eq (cs_learner_create (&cfg, &lr), CS_OK);
  static uint8_t rgb[W * H * 3];
  for (int k = 0; k < 2; k++)
    for (int f = 0; f < 25; f++) {
      synth_scene s = scene (k ? light_green : light_red, orange, 100u * k + f + 1);
      ck_assert_int_eq (synth_render (&s, rgb, 3 * W, NULL, 0), 0);
      cs_image img = {rgb, W, H, 3 * W, CS_PIX_RGB};
      ck_assert_int_eq (cs_learner_add_frame (lr, &img, region), CS_OK);
    }
  ck_assert_int_eq (cs_learner_finish (lr, &learned), CS_OK);
  cs_learner_destroy (lr);
  ck_assert_int_eq (learned.n_conditions, 2);
}

/* The nominal colour, (l1, l3) covariance and chroma statistics of a 200-pixel
 * patch of the ball — what the tracker measures inside the fitted target. */
static void
measure (const double gain[3], const double body[3], unsigned seed, double h[3],
    double cov[2][2], double *cm, double *cv)
{
  synth_scene s = scene (gain, body, seed);
  uint8_t px[200 * 3];
  s.radius = 12; /* sample the central part of the ball */
  ck_assert_int_eq (synth_patch (&s, 200, seed, px), 0);
  double a = 0, b = 0, aa = 0, ab = 0, bb = 0, l2 = 0, c = 0, cc = 0;
  int n = 0;
  for (int i = 0; i < 200; i++) {
    double r = px[3 * i], g = px[3 * i + 1], bl = px[3 * i + 2];
    double d = fabs (r - g) + fabs (r - bl) + fabs (g - bl);
    if (d < 12)
      continue;
    double x = fabs (r - g) / d, z = fabs (g - bl) / d, ch = d / (r + g + bl);
    a += x; b += z; aa += x * x; ab += x * z; bb += z * z;
    l2 += fabs (r - bl) / d;
    c += ch; cc += ch * ch;
    n++;
  }
  ck_assert_int_gt (n, 100);
  h[0] = a / n; h[2] = b / n; h[1] = 1.0 - h[0] - h[2];
  cov[0][0] = aa / n - h[0] * h[0] + 1e-6;
  cov[1][1] = bb / n - h[2] * h[2] + 1e-6;
  cov[0][1] = cov[1][0] = ab / n - h[0] * h[2];
  *cm = c / n;
  *cv = cc / n - *cm * *cm;
}

static void
setup (void)
{
  if (learned.n_conditions == 0)
    learn_two ();
}

START_TEST (test_novel_replaces_least_used)
{
  cs_model m = learned;
  m.cond[0].usage = 5000;
  m.cond[1].usage = 100;   /* least used */
  cs_update_config cfg;
  cs_update_config_default (&cfg);
  cfg.max_conditions = 2;  /* full: replace, as eq. 13 */
  double h[3], cov[2][2], cm, cv;
  measure (light_mid, orange, 7, h, cov, &cm, &cv);
  int idx = 99;
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, cm, cv, &idx), CS_OK);
  printf ("model/update: intermediate light h = (%.3f %.3f %.3f) -> replaced %d\n",
      h[0], h[1], h[2], idx);
  fflush (stdout);
  ck_assert_int_eq (idx, 1);
  ck_assert_int_eq (m.n_conditions, 2);
  ck_assert (!m.cond[1].learned);
  ck_assert (m.cond[0].learned);
  /* Its weight is the mean of the others' (one other), renormalised. */
  ck_assert_double_eq_tol (m.cond[1].weight, 0.5, 1e-12);
  ck_assert_double_eq_tol (m.cond[0].weight + m.cond[1].weight, 1.0, 1e-12);
  ck_assert_double_eq_tol (m.cond[1].usage, 5000, 1e-9);
  for (int c = 0; c < 3; c++)
    ck_assert_double_eq_tol (m.cond[1].h_n[c], h[c], 1e-15);
  /* q_e = h_n · R⁻¹ (eq. 13). */
  for (int e = 0; e < m.n_e; e++) {
    double q = h[0] * m.r_inv[0][e] + h[1] * m.r_inv[1][e] + h[2] * m.r_inv[2][e];
    ck_assert_double_eq_tol (m.cond[1].q_e[e], q, 1e-12);
  }
  ck_assert_double_eq_tol (m.cond[1].cov[0][0], cov[0][0] + cfg.cov_floor, 1e-15);
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
  /* The untouched condition is bit-identical. */
  ck_assert_int_eq (memcmp (m.cond[0].q_e, learned.cond[0].q_e, sizeof m.cond[0].q_e), 0);
  /* Offered again, the new colour is now known: no further change. */
  cs_model before = m;
  double h2[3], cov2[2][2], cm2, cv2;
  measure (light_mid, orange, 8, h2, cov2, &cm2, &cv2);
  ck_assert_int_eq (cs_model_update (&m, &cfg, h2, cov2, cm2, cv2, &idx), CS_OK);
  ck_assert_int_eq (idx, -1);
  ck_assert_int_eq (memcmp (&m, &before, sizeof m), 0);
}
END_TEST

START_TEST (test_novel_appends_below_max)
{
  cs_model m = learned;
  cs_update_config cfg;
  cs_update_config_default (&cfg);
  double h[3], cov[2][2], cm, cv;
  measure (light_mid, orange, 9, h, cov, &cm, &cv);
  int idx;
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, cm, cv, &idx), CS_OK);
  ck_assert_int_eq (idx, 2);
  ck_assert_int_eq (m.n_conditions, 3);
  double w0 = learned.cond[0].weight, w1 = learned.cond[1].weight;
  double wn = 0.5 * (w0 + w1), s = w0 + w1 + wn;
  ck_assert_double_eq_tol (m.cond[2].weight, wn / s, 1e-12);
  ck_assert_double_eq_tol (m.cond[0].weight, w0 / s, 1e-12);
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
}
END_TEST

START_TEST (test_near_duplicate_ignored)
{
  cs_update_config cfg;
  cs_update_config_default (&cfg);
  for (int k = 0; k < 2; k++) {
    cs_model m = learned;
    double h[3], cov[2][2], cm, cv;
    measure (k ? light_green : light_red, orange, 50 + k, h, cov, &cm, &cv);
    int idx = 5;
    ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, cm, cv, &idx), CS_OK);
    ck_assert_int_eq (idx, -1);
    ck_assert_int_eq (memcmp (&m, &learned, sizeof m), 0);
  }
}
END_TEST

START_TEST (test_implausible_rejected)
{
  cs_update_config cfg;
  cs_update_config_default (&cfg);
  cfg.max_conditions = 2;
  int idx;
  /* Grey / washed out: chroma far below the target's. */
  {
    cs_model m = learned;
    double h[3] = {0.30, 0.40, 0.30}, cov[2][2] = {{4e-3, 0}, {0, 4e-3}};
    ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, 0.04, 1e-4, &idx), CS_OK);
    ck_assert_int_eq (idx, -1);
    ck_assert_int_eq (memcmp (&m, &learned, sizeof m), 0);
  }
  /* Another hue: a green ball under the intermediate light. */
  double h[3], cov[2][2], cm, cv;
  measure (light_mid, green, 11, h, cov, &cm, &cv);
  printf ("model/update: green object h = (%.3f %.3f %.3f), chroma %.3f\n", h[0], h[1],
      h[2], cm);
  fflush (stdout);
  {
    cs_model m = learned;
    ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, cm, cv, &idx), CS_OK);
    ck_assert_int_eq (idx, -1);
    ck_assert_int_eq (memcmp (&m, &learned, sizeof m), 0);
  }
  /* Physical plausibility alone (eq. 13 then eq. 6): with two learned conditions,
   * q_e = h·R⁻¹ reproduces only colours on the line through their nominal colours;
   * the green one is off that line by more than cfg.plausibility. */
  {
    cs_model m = learned;
    cs_update_config loose = cfg;
    loose.max_shift = 10;
    loose.min_chroma_ratio = 0;
    double q[CS_MODEL_MAX_NE], err = 0;
    for (int e = 0; e < m.n_e; e++)
      q[e] = h[0] * m.r_inv[0][e] + h[1] * m.r_inv[1][e] + h[2] * m.r_inv[2][e];
    for (int c = 0; c < 3; c++) {
      double r = 0;
      for (int e = 0; e < m.n_e; e++)
        r += q[e] * m.sigma_mean[e][c];
      err += (r - h[c]) * (r - h[c]);
    }
    printf ("model/update: green object reconstruction error %.3f (limit %.3f)\n",
        sqrt (err), loose.plausibility);
    fflush (stdout);
    ck_assert_double_gt (sqrt (err), loose.plausibility);
    ck_assert_int_eq (cs_model_update (&m, &loose, h, cov, cm, cv, &idx), CS_OK);
    ck_assert_int_eq (idx, -1);
    /* …while the intermediate light's colour reconstructs well within it. */
    double hm[3], covm[2][2], cmm, cvm;
    measure (light_mid, orange, 12, hm, covm, &cmm, &cvm);
    err = 0;
    for (int e = 0; e < m.n_e; e++)
      q[e] = hm[0] * m.r_inv[0][e] + hm[1] * m.r_inv[1][e] + hm[2] * m.r_inv[2][e];
    for (int c = 0; c < 3; c++) {
      double r = 0;
      for (int e = 0; e < m.n_e; e++)
        r += q[e] * m.sigma_mean[e][c];
      err += (r - hm[c]) * (r - hm[c]);
    }
    printf ("model/update: intermediate light reconstruction error %.4f\n", sqrt (err));
    fflush (stdout);
    ck_assert_double_lt (sqrt (err), 0.02);
  }
}
END_TEST

/* The patch statistics of the update (cs_model_patch_colour): a uniform orange patch
 * gives its own l1l2l3 and chroma with the covariance floor only; through gains the
 * colour seen is the gained one; grey patches and bad arguments are refused. */
START_TEST (test_patch_colour)
{
  enum { PW = 20, PH = 10 };
  static uint8_t px[PW * PH * 3];
  for (int i = 0; i < PW * PH; i++) {
    px[3 * i] = 200;
    px[3 * i + 1] = 100;
    px[3 * i + 2] = 50;
  }
  cs_image img = { px, PW, PH, 3 * PW, CS_PIX_RGB };
  double h[3], cov[2][2], mc, vc, want[3], wc;
  ck_assert_int_eq (cs_model_patch_colour (&img, (cs_rect) { 2, 2, 8, 6 }, NULL, h, cov, &mc,
          &vc), CS_OK);
  cs_l1l2l3 (200, 100, 50, 1, want, &wc);
  for (int c = 0; c < 3; c++)
    ck_assert_double_eq_tol (h[c], want[c], 1e-12);
  ck_assert_double_eq_tol (mc, wc, 1e-12);
  ck_assert_double_eq_tol (vc, 0, 1e-12);
  ck_assert_double_eq_tol (cov[0][0], 1e-5, 1e-12);
  ck_assert_double_eq_tol (cov[0][1], 0, 1e-12);
  const double g[3] = { 0.5, 1.0, 2.0 };
  /* 200·0.5, 100, 50·2 is grey: achromatic, refused */
  ck_assert_int_eq (cs_model_patch_colour (&img, (cs_rect) { 0, 0, PW, PH }, g, h, cov, &mc,
          &vc), CS_ERR_NODATA);
  const double g2[3] = { 1.0, 1.0, 2.0 };
  ck_assert_int_eq (cs_model_patch_colour (&img, (cs_rect) { 0, 0, PW, PH }, g2, h, cov, &mc,
          &vc), CS_OK);
  cs_l1l2l3 (200, 100, 100, 1, want, &wc);
  ck_assert_double_eq_tol (h[0], want[0], 1e-12);
  const double bad[3] = { 1, 0, 1 };
  ck_assert_int_eq (cs_model_patch_colour (&img, (cs_rect) { 0, 0, PW, PH }, bad, h, cov,
          &mc, &vc), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_patch_colour (&img, (cs_rect) { 15, 0, 8, 4 }, NULL, h, cov,
          &mc, &vc), CS_ERR_ARG);                    /* outside the image */
  ck_assert_int_eq (cs_model_patch_colour (NULL, (cs_rect) { 0, 0, 4, 4 }, NULL, h, cov,
          &mc, &vc), CS_ERR_ARG);
}
END_TEST

/* The update from the target as colorclassify runs it (blob.h cs_target_update_model):
 * a ball under a light neither learned condition covers adds a condition, and the
 * classifier is given it; the same light again adds nothing; a lost target, a patch
 * off the image and bad arguments change nothing. */
START_TEST (test_update_from_target)
{
  cs_model m = learned;
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  static uint8_t rgb[W * H * 3];
  synth_scene s = scene (light_mid, orange, 21);
  ck_assert_int_eq (synth_render (&s, rgb, 3 * W, NULL, 0), 0);
  const cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
  cs_target t;
  memset (&t, 0, sizeof t);
  t.cx = s.cx;
  t.cy = s.cy;
  t.major = t.minor = t.radius = 16;
  cs_target_update u;
  ck_assert_int_eq (cs_target_update_model (&t, 1, &img, 0, 0, cls, &m, NULL, &u), CS_OK);
  ck_assert_int_eq (u.replaced, 2);
  ck_assert_int_eq (m.n_conditions, 3);
  ck_assert_int_eq (u.patch.width, 8);          /* radius / 2 */
  ck_assert (u.novelty > 9.0);
  cs_classify_stats st;
  ck_assert_int_eq (cs_classifier_run (cls, &img, (cs_rect) { 0, 0, W, H }, NULL, NULL,
          NULL, W, &st), CS_OK);
  ck_assert_int_eq (st.n_conditions, 3);
  /* the same light again: not new */
  ck_assert_int_eq (cs_target_update_model (&t, 2, &img, 0, 0, cls, &m, NULL, &u), CS_OK);
  ck_assert_int_eq (u.replaced, -1);
  ck_assert (u.novelty < 9.0);
  ck_assert_int_eq (m.n_conditions, 3);
  /* a crop: the same pixels from (5, 7) on, the target in frame coordinates */
  cs_model m2 = learned;
  ck_assert_int_eq (cs_classifier_set_model (cls, &m2), CS_OK);
  cs_target tc = t;
  tc.cx += 5;
  tc.cy += 7;
  ck_assert_int_eq (cs_target_update_model (&tc, 1, &img, 5, 7, cls, &m2, NULL, &u), CS_OK);
  ck_assert_int_eq (u.replaced, 2);
  ck_assert_int_ge (u.patch.x, 5);
  /* nothing to do */
  cs_model before = m;
  cs_target lost = t;
  lost.lost = true;
  ck_assert_int_eq (cs_target_update_model (&lost, 1, &img, 0, 0, cls, &m, NULL, &u), CS_OK);
  ck_assert_int_eq (u.replaced, -1);
  ck_assert_int_eq (u.patch.width, 0);
  ck_assert (isnan (u.novelty));
  cs_target off = t;
  off.cx = -100;
  ck_assert_int_eq (cs_target_update_model (&off, 1, &img, 0, 0, cls, &m, NULL, &u), CS_OK);
  ck_assert_int_eq (u.replaced, -1);
  ck_assert_int_eq (memcmp (&m, &before, sizeof m), 0);
  /* bad arguments */
  cs_update_config bad;
  cs_update_config_default (&bad);
  bad.novelty_mahal = NAN;
  ck_assert_int_eq (cs_target_update_model (&t, 1, &img, 0, 0, cls, &m, &bad, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_target_update_model (NULL, 1, &img, 0, 0, cls, &m, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_target_update_model (&t, 1, NULL, 0, 0, cls, &m, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_target_update_model (&t, 1, &img, 0, 0, NULL, &m, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_target_update_model (&t, 1, &img, 0, 0, cls, NULL, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (memcmp (&m, &before, sizeof m), 0);
  cs_classifier_destroy (cls);
}
END_TEST

START_TEST (test_bad_args)
{
  cs_model m = learned;
  cs_update_config cfg, c;
  cs_update_config_default (&cfg);
  ck_assert_int_eq (cs_update_config_check (&cfg), CS_OK);
  ck_assert_int_eq (cs_update_config_check (NULL), CS_ERR_ARG);
  double h[3] = {0.4, 0.5, 0.1}, cov[2][2] = {{1e-3, 0}, {0, 1e-3}};
  int idx = 3;
  ck_assert_int_eq (cs_model_update (NULL, &cfg, h, cov, 0.7, 0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (idx, -1);
  ck_assert_int_eq (cs_model_update (&m, NULL, h, cov, 0.7, 0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_update (&m, &cfg, NULL, cov, 0.7, 0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, NULL, 0.7, 0.01, &idx), CS_ERR_ARG);
  double bad_h[][3] = {{0.5, 0.5, 0.5}, {-0.1, 0.6, 0.5}, {NAN, 0.5, 0.5}, {0.2, 0.3, 0.4}};
  for (int i = 0; i < 4; i++)
    ck_assert_int_eq (cs_model_update (&m, &cfg, bad_h[i], cov, 0.7, 0.01, &idx), CS_ERR_ARG);
  double bad_cov[][2][2] = {
    {{0, 0}, {0, 1e-3}}, {{1e-3, 2e-3}, {2e-3, 1e-3}}, {{1e-3, 1e-4}, {0, 1e-3}},
    {{NAN, 0}, {0, 1e-3}},
  };
  for (int i = 0; i < 4; i++)
    ck_assert_int_eq (cs_model_update (&m, &cfg, h, bad_cov[i], 0.7, 0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, -0.1, 0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, 0.7, -0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, INFINITY, 0.01, &idx), CS_ERR_ARG);
#define BAD(field, value)                                                    \
  do {                                                                       \
    c = cfg;                                                                 \
    c.field = value;                                                         \
    ck_assert_msg (cs_model_update (&m, &c, h, cov, 0.7, 0.01, &idx) == CS_ERR_ARG, \
        "%s = %s accepted", #field, #value);                                 \
  } while (0)
  BAD (novelty_mahal, 0.0);
  BAD (novelty_mahal, NAN);
  BAD (plausibility, -1.0);
  BAD (cov_floor, -1e-6);
  BAD (max_shift, 0.0);
  BAD (min_chroma_ratio, 1.5);
  BAD (min_chroma_ratio, -0.1);
  BAD (max_conditions, 0);
  BAD (max_conditions, CS_MODEL_MAX_CONDITIONS + 1);
#undef BAD
  /* An invalid model is refused. */
  cs_model b = learned;
  b.cond[0].weight = 2;
  ck_assert_int_eq (cs_model_update (&b, &cfg, h, cov, 0.7, 0.01, &idx), CS_ERR_ARG);
  ck_assert_int_eq (memcmp (&m, &learned, sizeof m), 0);
  /* NULL *replaced is allowed. */
  ck_assert_int_eq (cs_model_update (&m, &cfg, h, cov, 0.7, 0.01, NULL), CS_OK);
}
END_TEST

static Suite *
update_suite (void)
{
  Suite *s = suite_create ("model-update");
  TCase *tc = tcase_create ("update");
  tcase_add_unchecked_fixture (tc, setup, NULL);
  tcase_add_checked_fixture (tc, setup, NULL);
  tcase_add_test (tc, test_novel_replaces_least_used);
  tcase_add_test (tc, test_novel_appends_below_max);
  tcase_add_test (tc, test_near_duplicate_ignored);
  tcase_add_test (tc, test_implausible_rejected);
  tcase_add_test (tc, test_bad_args);
  tcase_add_test (tc, test_patch_colour);
  tcase_add_test (tc, test_update_from_target);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (update_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
