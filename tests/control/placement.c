/* control/placement: pole placement lands the closed-loop poles (eigenvalues of
 * A − BK, eq. 38–45) where they were placed; PI anti-windup; bad configurations. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "colorservo/control.h"

static const cs_arx models[] = {
  { -1.5, 0.7, 0.5, 0.3 }, { -1.6, 0.6, 0.0, -0.4 }, { 0.3, -0.4, 1.0, 0.0 },
  { -2.1, 1.2, -0.2, 0.1 },   /* unstable open loop */
};

/* every desired pole is matched by one eigenvalue (pairs may come in either order) */
static double
pole_error (const cs_zpoles *p, const double re[2], const double im[2])
{
  double e1 = fmax (hypot (re[0] - p->z_re[0], im[0] - p->z_im[0]),
      hypot (re[1] - p->z_re[1], im[1] - p->z_im[1]));
  double e2 = fmax (hypot (re[0] - p->z_re[1], im[0] - p->z_im[1]),
      hypot (re[1] - p->z_re[0], im[1] - p->z_im[0]));
  return fmin (e1, e2);
}

START_TEST (test_poles_land)
{
  const double T = 1.0 / 30;
  const double specs[][2] = { { 7, 0.9 }, { 3, 0.4 }, { 12, 1.0 }, { 5, 2.0 }, { 40, 0.7 } };
  double worst = 0;
  for (size_t m = 0; m < sizeof models / sizeof models[0]; m++)
    for (size_t s = 0; s < sizeof specs / sizeof specs[0]; s++) {
      cs_zpoles p;
      ck_assert_int_eq (cs_zpoles_from_wn_zeta (specs[s][0], specs[s][1], T, &p), CS_OK);
      /* z = e^{sT}: |z| = e^{−ζ ω_n T} for an underdamped pair */
      if (specs[s][1] < 1)
        ck_assert_double_eq_tol (hypot (p.z_re[0], p.z_im[0]),
            exp (-specs[s][1] * specs[s][0] * T), 1e-12);
      double K[2], re[2], im[2];
      ck_assert_int_eq (cs_place_gain (&models[m], &p, K), CS_OK);
      ck_assert_double_eq_tol (K[0], p.alpha0 - models[m].a0, 1e-15);   /* eq. 45 */
      cs_closed_loop_poles (&models[m], K, re, im);
      worst = fmax (worst, pole_error (&p, re, im));
    }
  ck_assert_msg (worst < 1e-7, "worst pole error %.3g", worst);

  /* explicit s-plane poles, real and complex */
  const double sre[2] = { -4, -9 }, sim[2] = { 0, 0 };
  const double cre[2] = { -3, -3 }, cim[2] = { 5, -5 };
  cs_zpoles p;
  ck_assert_int_eq (cs_zpoles_from_s (sre, sim, T, &p), CS_OK);
  ck_assert_double_eq_tol (p.z_re[1], exp (-9 * T), 1e-12);
  double K[2], re[2], im[2];
  cs_place_gain (&models[0], &p, K);
  cs_closed_loop_poles (&models[0], K, re, im);
  ck_assert_double_lt (pole_error (&p, re, im), 1e-7);
  ck_assert_int_eq (cs_zpoles_from_s (cre, cim, T, &p), CS_OK);
  cs_place_gain (&models[3], &p, K);
  cs_closed_loop_poles (&models[3], K, re, im);
  ck_assert_double_lt (pole_error (&p, re, im), 1e-7);
  /* the closed loop actually settles: x(k+1) = (A − BK) x(k) from x = (1, 1) */
  double x0 = 1, x1 = 1;
  for (int k = 0; k < 200; k++) {
    const double n0 = x1, n1 = -(models[3].a0 + K[0]) * x0 - (models[3].a1 + K[1]) * x1;
    x0 = n0, x1 = n1;
  }
  ck_assert_double_lt (hypot (x0, x1), 1e-3);
}
END_TEST

START_TEST (test_bad_poles)
{
  cs_zpoles p;
  const double T = 1.0 / 30;
  ck_assert_int_eq (cs_zpoles_from_wn_zeta (0, 0.7, T, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_zpoles_from_wn_zeta (5, 0, T, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_zpoles_from_wn_zeta (5, 0.7, 0, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_zpoles_from_wn_zeta (NAN, 0.7, T, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_zpoles_from_wn_zeta (200, 0.1, T, &p), CS_ERR_ARG); /* outside strip */
  ck_assert_int_eq (cs_zpoles_from_wn_zeta (5, 0.7, T, NULL), CS_ERR_ARG);
  const double unstable[2] = { 1, -2 }, zero_im[2] = { 0, 0 };
  const double re_pair[2] = { -2, -3 }, not_conj[2] = { 1, 2 };
  ck_assert_int_eq (cs_zpoles_from_s (unstable, zero_im, T, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_zpoles_from_s (re_pair, not_conj, T, &p), CS_ERR_ARG);
  const cs_arx nanm = { NAN, 0, 0, 0 };
  double K[2];
  cs_zpoles_from_wn_zeta (5, 0.7, T, &p);
  ck_assert_int_eq (cs_place_gain (&nanm, &p, K), CS_ERR_ARG);
  ck_assert_int_eq (cs_place_gain (NULL, &p, K), CS_ERR_ARG);
}
END_TEST

START_TEST (test_pi_antiwindup)
{
  cs_pi pi;
  cs_pi_config c = { .kp = 2, .ki = 4, .out_min = -10, .out_max = 10 };
  ck_assert_int_eq (cs_pi_init (&pi, &c), CS_OK);
  /* integral action removes a constant error: out = kp e + ki ∫e */
  double out = cs_pi_step (&pi, 1.0, 0.1, -INFINITY, INFINITY);
  ck_assert_double_eq_tol (out, 2 + 0.4, 1e-12);
  /* a long saturation (10 s of error 100) must not wind the integrator up */
  for (int k = 0; k < 100; k++)
    out = cs_pi_step (&pi, 100.0, 0.1, -INFINITY, INFINITY);
  ck_assert_double_eq_tol (out, 10.0, 1e-12);
  ck_assert_double_le (pi.integ, 10.0);
  /* error reverses: the output leaves saturation at once (no unwinding delay) */
  out = cs_pi_step (&pi, -3.0, 0.1, -INFINITY, INFINITY);
  ck_assert_double_lt (out, 10.0);
  int k = 0;
  while (out > 0 && k < 100) {
    out = cs_pi_step (&pi, -3.0, 0.1, -INFINITY, INFINITY);
    k++;
  }
  ck_assert_msg (k < 30, "took %d steps to cross zero after saturation", k);
  /* dynamic limits clamp and also stop integration */
  cs_pi_reset (&pi);
  for (int i = 0; i < 50; i++)
    out = cs_pi_step (&pi, 5.0, 0.1, -1.0, 1.0);
  ck_assert_double_eq_tol (out, 1.0, 1e-12);
  ck_assert_double_le (pi.integ, 1.0 + 1e-12);
  /* bumpless preload */
  cs_pi_preload (&pi, 0.5, 7.0);
  ck_assert_double_eq_tol (cs_pi_step (&pi, 0.5, 1e-9, -INFINITY, INFINITY), 7.0, 1e-6);
  /* non-finite error: previous output, integrator untouched */
  const double integ = pi.integ;
  ck_assert (isfinite (cs_pi_step (&pi, NAN, 0.1, -10, 10)));
  ck_assert_double_eq (pi.integ, integ);
  /* bad configurations */
  cs_pi_config b = c;
  b.kp = -1;
  ck_assert_int_eq (cs_pi_init (&pi, &b), CS_ERR_ARG);
  b = c;
  b.ki = NAN;
  ck_assert_int_eq (cs_pi_init (&pi, &b), CS_ERR_ARG);
  b = c;
  b.out_min = 10;
  ck_assert_int_eq (cs_pi_init (&pi, &b), CS_ERR_ARG);
  ck_assert_int_eq (cs_pi_init (NULL, &c), CS_ERR_ARG);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/placement");
  TCase *tc = tcase_create ("placement");
  tcase_add_test (tc, test_poles_land);
  tcase_add_test (tc, test_bad_poles);
  tcase_add_test (tc, test_pi_antiwindup);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
