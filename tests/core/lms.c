/* NLMS/LMS filter: identification of known systems, stability, bad input. */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include "colorservo/lms.h"

/* Deterministic uniform noise in [-1, 1]. */
static double
urand (unsigned *s)
{
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffff) / 32767.5 - 1.0;
}

START_TEST (test_nlms_identifies_fir)
{
  const double truth[4] = { 0.8, -0.4, 0.25, 0.1 };
  cs_lms_config cfg;
  cs_lms *f;
  cs_lms_config_default (&cfg, 4);
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_OK);
  unsigned seed = 1;
  double x[4] = { 0 };
  for (int k = 0; k < 2000; k++) {
    for (int i = 3; i > 0; i--)
      x[i] = x[i - 1];
    x[0] = 50.0 * urand (&seed);          /* large scale: NLMS must not care */
    double d = 0;
    for (int i = 0; i < 4; i++)
      d += truth[i] * x[i];
    ck_assert_int_eq (cs_lms_update (f, x, d, NULL), CS_OK);
  }
  const double *w = cs_lms_weights (f);
  for (int i = 0; i < 4; i++)
    ck_assert_double_eq_tol (w[i], truth[i], 1e-6);
  cs_lms_destroy (f);
}
END_TEST

/* The paper's use (eq. 27-28): identify y(k) = -a1 y(k-1) - a0 y(k-2) + c1 u(k-1) + c0 u(k-2). */
START_TEST (test_nlms_identifies_arx_with_noise)
{
  const double a1 = -1.6, a0 = 0.68, c1 = 0.05, c0 = 0.04;  /* poles 0.8 ± 0.2j */
  cs_lms_config cfg;
  cs_lms *f;
  cs_lms_config_default (&cfg, 4);
  cfg.mu = 0.2;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_OK);
  unsigned seed = 7;
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
  for (int k = 0; k < 20000; k++) {
    double u = 5.0 * urand (&seed);
    double y = -a1 * y1 - a0 * y2 + c1 * u1 + c0 * u2 + 0.001 * urand (&seed);
    double reg[4] = { y1, y2, u1, u2 };
    cs_lms_update (f, reg, y, NULL);
    y2 = y1; y1 = y; u2 = u1; u1 = u;
  }
  const double *w = cs_lms_weights (f);
  ck_assert_double_eq_tol (w[0], -a1, 0.02);
  ck_assert_double_eq_tol (w[1], -a0, 0.02);
  ck_assert_double_eq_tol (w[2], c1, 0.005);
  ck_assert_double_eq_tol (w[3], c0, 0.005);
  cs_lms_destroy (f);
}
END_TEST

START_TEST (test_prediction_error_shrinks)
{
  cs_lms_config cfg;
  cs_lms *f;
  cs_lms_config_default (&cfg, 2);
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_OK);
  /* A ramp x(k) = k: predictor d(k) from [x(k-1), x(k-2)] must learn 2x1 - x2. */
  double early = 0, late = 0;
  for (int k = 2; k < 400; k++) {
    double u[2] = { k - 1.0, k - 2.0 }, e;
    cs_lms_update (f, u, (double) k, &e);
    if (k < 12) early += fabs (e);
    if (k >= 390) late += fabs (e);
  }
  ck_assert_msg (late < 0.05 * early, "late error %g not << early %g", late, early);
  cs_lms_destroy (f);
}
END_TEST

START_TEST (test_bad_config_and_input)
{
  cs_lms_config cfg;
  cs_lms *f = (cs_lms *) 0x1;
  cs_lms_config_default (&cfg, 0);
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  ck_assert_ptr_null (f);
  cs_lms_config_default (&cfg, 65);
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  cs_lms_config_default (&cfg, 2);
  cfg.mu = 2.0;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  cfg.mu = NAN;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  cfg.mu = 0.5; cfg.delta = 0;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  cfg.delta = 1e-6; cfg.leak = 1.0;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  cfg.leak = 0;
  double w0[2] = { 1, INFINITY };
  cfg.w0 = w0;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_ERR_ARG);
  ck_assert_int_eq (cs_lms_create (NULL, &f), CS_ERR_ARG);

  w0[1] = 2;
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_OK);
  double u[2] = { 1, NAN };
  ck_assert_int_eq (cs_lms_update (f, u, 1.0, NULL), CS_ERR_NUMERIC);
  u[1] = 1;
  ck_assert_int_eq (cs_lms_update (f, u, INFINITY, NULL), CS_ERR_NUMERIC);
  ck_assert_double_eq (cs_lms_weights (f)[0], 1.0);   /* untouched by bad input */
  ck_assert_double_eq (cs_lms_weights (f)[1], 2.0);
  cs_lms_update (f, u, 0.0, NULL);
  cs_lms_reset (f);
  ck_assert_double_eq (cs_lms_weights (f)[1], 2.0);   /* reset restores w0 */
  cs_lms_destroy (f);
  cs_lms_destroy (NULL);
}
END_TEST

START_TEST (test_plain_lms_divergence_is_contained)
{
  cs_lms_config cfg;
  cs_lms *f;
  cs_lms_config_default (&cfg, 1);
  cfg.normalized = false;
  cfg.mu = 10.0;                    /* far beyond 2/energy: diverges */
  ck_assert_int_eq (cs_lms_create (&cfg, &f), CS_OK);
  double u = 1e3;
  for (int k = 0; k < 200; k++) {
    cs_lms_update (f, &u, 1.0, NULL);
    ck_assert (isfinite (cs_lms_weights (f)[0]));
  }
  cs_lms_destroy (f);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("lms");
  TCase *tc = tcase_create ("lms");
  tcase_add_test (tc, test_nlms_identifies_fir);
  tcase_add_test (tc, test_nlms_identifies_arx_with_noise);
  tcase_add_test (tc, test_prediction_error_shrinks);
  tcase_add_test (tc, test_bad_config_and_input);
  tcase_add_test (tc, test_plain_lms_divergence_is_contained);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
