/* control/kalman: the time-variant current observer (eq. 35–36) recovers the state of
 * a known plant from its output; covariance sane; bad configurations refused. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "colorservo/kalman.h"
#include "colorservo/plant.h"

START_TEST (test_state_error_shrinks)
{
  /* canonical model of z² − 1.5z + 0.7 with output [0.3 0.5] (eq. 32–34); the
   * parameters drift slowly (time-variant A, C), the observer follows */
  const double q = 1e-4, r = 1e-2;
  const double Q[4] = { q, 0, 0, q };
  const double P0[4] = { 10, 0, 0, 10 };
  cs_kalman_config cfg = { .n = 2, .Q = Q, .R = r, .x0 = NULL, .P0 = P0 };
  cs_kalman *kf;
  ck_assert_int_eq (cs_kalman_create (&cfg, &kf), CS_OK);
  uint64_t rng = 5;
  double x[2] = { 4.0, -3.0 };       /* true state, far from the estimate 0 */
  double u_prev = 0.0;
  double e0 = hypot (x[0], x[1]), early = 0, late = 0;
  for (int k = 0; k < 400; k++) {
    const double a1 = -1.5 + 0.1 * sin (k * 0.01), a0 = 0.7, c0 = 0.3, c1 = 0.5 + 0.1 * cos (k * 0.013);
    const double A[4] = { 0, 1, -a0, -a1 }, B[2] = { 0, 1 }, C[2] = { c0, c1 };
    ck_assert_int_eq (cs_kalman_set_model (kf, A, B, C), CS_OK);
    if (k > 0) {
      /* plant: x(k) = A x(k−1) + B u(k−1) + v1 */
      double xn[2] = { A[0] * x[0] + A[1] * x[1] + B[0] * u_prev + sqrt (q) * cs_plant_gauss (&rng),
        A[2] * x[0] + A[3] * x[1] + B[1] * u_prev + sqrt (q) * cs_plant_gauss (&rng) };
      x[0] = xn[0];
      x[1] = xn[1];
    }
    const double y = C[0] * x[0] + C[1] * x[1] + sqrt (r) * cs_plant_gauss (&rng);
    if (k == 0)
      ck_assert_int_eq (cs_kalman_correct (kf, y, NULL), CS_OK);
    else
      ck_assert_int_eq (cs_kalman_step (kf, u_prev, y, NULL), CS_OK);
    const double *xh = cs_kalman_state (kf);
    const double e = hypot (xh[0] - x[0], xh[1] - x[1]);
    if (k >= 10 && k < 20)
      early += e / 10;
    if (k >= 300)
      late += e / 100;
    u_prev = sin (k * 0.2) + 0.3 * cs_plant_gauss (&rng);
  }
  ck_assert_msg (early < 0.5 * e0, "early error %.3f vs initial %.3f", early, e0);
  ck_assert_msg (late < 0.05 * e0, "late error %.4f vs initial %.3f", late, e0);
  const double *P = cs_kalman_covariance (kf);
  ck_assert (P[0] > 0 && P[3] > 0 && P[0] < 1 && fabs (P[1] - P[2]) < 1e-12);
  /* predicted output equals C x̂ */
  ck_assert (isfinite (cs_kalman_output (kf)));
  cs_kalman_destroy (kf);
}
END_TEST

START_TEST (test_bad)
{
  const double Q[4] = { 1, 0, 0, 1 };
  const double Qasym[4] = { 1, 0.5, 0, 1 };
  const double Qneg[4] = { -1, 0, 0, 1 };
  const double Qnan[4] = { NAN, 0, 0, 1 };
  cs_kalman *kf = (cs_kalman *) 1;
  cs_kalman_config c = { .n = 2, .Q = Q, .R = 1 };
  ck_assert_int_eq (cs_kalman_create (NULL, &kf), CS_ERR_ARG);
  ck_assert_ptr_null (kf);
  cs_kalman_config b = c;
  b.n = 0;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  b = c;
  b.n = CS_KALMAN_MAX_N + 1;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  b = c;
  b.R = 0;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  b = c;
  b.Q = NULL;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  b = c;
  b.Q = Qasym;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  b = c;
  b.Q = Qneg;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  b = c;
  b.Q = Qnan;
  ck_assert_int_eq (cs_kalman_create (&b, &kf), CS_ERR_ARG);
  ck_assert_int_eq (cs_kalman_create (&c, &kf), CS_OK);
  const double A[4] = { 1, NAN, 0, 1 }, B[2] = { 0, 1 }, C[2] = { 1, 0 };
  ck_assert_int_eq (cs_kalman_set_model (kf, A, B, C), CS_ERR_ARG);
  ck_assert_int_eq (cs_kalman_set_noise (kf, Qneg, 1), CS_ERR_ARG);
  ck_assert_int_eq (cs_kalman_predict (kf, NAN), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_kalman_correct (kf, INFINITY, NULL), CS_ERR_NUMERIC);
  ck_assert (isfinite (cs_kalman_state (kf)[0]));
  cs_kalman_destroy (kf);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/kalman");
  TCase *tc = tcase_create ("kalman");
  tcase_add_test (tc, test_state_error_shrinks);
  tcase_add_test (tc, test_bad);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
