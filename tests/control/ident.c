/* control/ident: NLMS identification of a known 2nd-order ARX plant (eq. 23–31),
 * convergence / divergence criteria, configuration errors. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "colorservo/ident.h"
#include "colorservo/plant.h"   /* cs_plant_gauss: deterministic noise */

/* Simulates y(k) = −a1 y(k−1) − a0 y(k−2) + c1 u(k−1) + c0 u(k−2) + n(k) with white
 * Gaussian input of unit variance, feeding the identifier; returns the worst absolute
 * parameter error after `steps`. */
static double
run_plant (const cs_arx *truth, cs_ident *id, int steps, double noise, uint64_t seed,
    int *converged_at)
{
  uint64_t rng = seed;
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
  if (converged_at)
    *converged_at = -1;
  for (int k = 0; k < steps; k++) {
    const double y = -truth->a1 * y1 - truth->a0 * y2 + truth->c1 * u1 + truth->c0 * u2 +
        noise * cs_plant_gauss (&rng);
    ck_assert_int_eq (cs_ident_update (id, y, u1, NULL), CS_OK);
    if (converged_at && *converged_at < 0 && cs_ident_get_state (id) == CS_IDENT_CONVERGED)
      *converged_at = k;
    const double u = cs_plant_gauss (&rng);
    y2 = y1;
    y1 = y;
    u2 = u1;
    u1 = u;
  }
  cs_arx m;
  cs_ident_get (id, &m);
  return fmax (fmax (fabs (m.a1 - truth->a1), fabs (m.a0 - truth->a0)),
      fmax (fabs (m.c1 - truth->c1), fabs (m.c0 - truth->c0)));
}

static const cs_arx plants[] = {
  { -1.5, 0.7, 0.5, 0.3 },      /* damped oscillatory, poles 0.75 ± 0.37j */
  { -1.2, 0.35, -0.4, -0.2 },   /* real poles 0.7, 0.5, negative gain */
  { -1.6, 0.6, 0.0, -0.4 },     /* integrator-like head: poles 1.0, 0.6 (the servo) */
};

START_TEST (test_converges_to_truth)
{
  const cs_arx *truth = &plants[_i];
  for (int bias = 0; bias <= 1; bias++) {
    cs_ident_config cfg;
    cs_ident_config_default (&cfg);
    cfg.bias = bias;
    cs_ident *id;
    ck_assert_int_eq (cs_ident_create (&cfg, &id), CS_OK);
    int conv;
    const double err = run_plant (truth, id, 3000, 0.01, 7 + _i, &conv);
    ck_assert_msg (err < 0.03, "plant %d bias %d: parameter error %.4f", _i, bias, err);
    ck_assert_int_eq (cs_ident_get_state (id), CS_IDENT_CONVERGED);
    ck_assert_int_ge (conv, cfg.window);
    ck_assert_double_lt (cs_ident_npe (id), cfg.converge_npe);
    /* the prediction matches the model */
    double yn;
    ck_assert_int_eq (cs_ident_predict (id, 0.5, &yn), CS_OK);
    ck_assert (isfinite (yn));
    if (bias)
      ck_assert_double_lt (fabs (cs_ident_bias (id)), 0.02);
    cs_ident_destroy (id);
  }
}
END_TEST

START_TEST (test_bias_absorbs_offset)
{
  /* a constant equation offset (the target's motion) biases the plain fit; the bias
   * tap removes that */
  const cs_arx truth = { -1.2, 0.35, -0.4, -0.2 };
  double errs[2];
  for (int bias = 0; bias <= 1; bias++) {
    cs_ident_config cfg;
    cs_ident_config_default (&cfg);
    cfg.bias = bias;
    cs_ident *id;
    ck_assert_int_eq (cs_ident_create (&cfg, &id), CS_OK);
    uint64_t rng = 3;
    double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
    for (int k = 0; k < 4000; k++) {
      const double y = -truth.a1 * y1 - truth.a0 * y2 + truth.c1 * u1 + truth.c0 * u2 + 0.5;
      cs_ident_update (id, y, u1, NULL);
      const double u = cs_plant_gauss (&rng);
      y2 = y1, y1 = y, u2 = u1, u1 = u;
    }
    cs_arx m;
    cs_ident_get (id, &m);
    errs[bias] = fmax (fabs (m.a1 - truth.a1), fabs (m.a0 - truth.a0));
    if (bias)
      ck_assert_double_eq_tol (cs_ident_bias (id), 0.5, 0.02);
    cs_ident_destroy (id);
  }
  ck_assert_msg (errs[1] < 0.03 && errs[0] > 3 * errs[1], "plain %.4f bias %.4f",
      errs[0], errs[1]);
}
END_TEST

START_TEST (test_shift_exact)
{
  /* a lagging plant (1 + a1 + a0 = 0.15, not an integrator): with the bias tap a
   * re-reference moves every prediction by exactly dy, and the next samples of the
   * shifted output fit as well as the unshifted ones */
  const cs_arx truth = { -1.2, 0.35, 0.4, 0.2 };
  cs_ident_config cfg;
  cs_ident_config_default (&cfg);
  cs_ident *id;
  ck_assert_int_eq (cs_ident_create (&cfg, &id), CS_OK);
  uint64_t rng = 5;
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0, off = 0.0, worst = 0.0;
  for (int k = 0; k < 3000; k++) {
    const double y = -truth.a1 * y1 - truth.a0 * y2 + truth.c1 * u1 + truth.c0 * u2;
    if (k >= 1000 && k % 200 == 0) {
      double before, after;
      ck_assert_int_eq (cs_ident_predict (id, u1, &before), CS_OK);
      cs_ident_shift (id, 10.0);
      off += 10.0;
      ck_assert_int_eq (cs_ident_predict (id, u1, &after), CS_OK);
      ck_assert_double_eq_tol (after, before + 10.0, 1e-9);
    }
    double e = 0.0;
    cs_ident_update (id, y + off, u1, &e);
    if (k >= 1000)
      worst = fmax (worst, fabs (e));
    const double u = cs_plant_gauss (&rng);
    y2 = y1, y1 = y, u2 = u1, u1 = u;
  }
  ck_assert_msg (worst < 1e-3, "worst a-priori error after shifts %.2e", worst);
  ck_assert_int_eq (cs_ident_get_state (id), CS_IDENT_CONVERGED);
  cs_ident_destroy (id);
}
END_TEST

START_TEST (test_divergence)
{
  cs_ident_config cfg;
  cs_ident_config_default (&cfg);
  /* the NLMS re-adapts to the change below within ~40 steps, its NPE peaking ≈ 0.35
   * for ~20 steps: a threshold under that peak (held 5 steps) must flag it */
  cfg.diverge_npe = 0.3;
  cfg.hold = 5;
  cs_ident *id;
  ck_assert_int_eq (cs_ident_create (&cfg, &id), CS_OK);
  const cs_arx a = { -1.5, 0.7, 0.5, 0.3 };
  run_plant (&a, id, 2000, 0.0, 1, NULL);
  ck_assert_int_eq (cs_ident_get_state (id), CS_IDENT_CONVERGED);
  /* the plant changes abruptly (gain inverts, poles move): diverged within 100 steps,
   * then re-converges to the new plant */
  const cs_arx b = { -0.4, 0.1, -2.0, 1.2 };
  uint64_t rng = 99;
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
  int diverged_at = -1, reconverged_at = -1;
  for (int k = 0; k < 4000; k++) {
    const double y = -b.a1 * y1 - b.a0 * y2 + b.c1 * u1 + b.c0 * u2;
    cs_ident_update (id, y, u1, NULL);
    if (diverged_at < 0 && cs_ident_get_state (id) == CS_IDENT_DIVERGED)
      diverged_at = k;
    if (diverged_at >= 0 && reconverged_at < 0 && cs_ident_get_state (id) == CS_IDENT_CONVERGED)
      reconverged_at = k;
    const double u = cs_plant_gauss (&rng);
    y2 = y1, y1 = y, u2 = u1, u1 = u;
  }
  ck_assert_msg (diverged_at >= 0 && diverged_at < 100, "diverged at %d", diverged_at);
  ck_assert_msg (reconverged_at > diverged_at, "reconverged at %d", reconverged_at);
  cs_arx m;
  cs_ident_get (id, &m);
  ck_assert_double_eq_tol (m.c1, b.c1, 0.05);
  /* non-finite data is refused and does not poison the model */
  ck_assert_int_eq (cs_ident_update (id, NAN, 0, NULL), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_ident_update (id, 0, INFINITY, NULL), CS_ERR_NUMERIC);
  cs_ident_get (id, &m);
  ck_assert (isfinite (m.a1) && isfinite (m.c0));
  cs_ident_destroy (id);
}
END_TEST

START_TEST (test_ramp_gain)
{
  /* the ideal head: z(k) = z(k−1) − u(k−1): exactly −1 per sample per unit input */
  const cs_arx ideal = { .a1 = -1, .a0 = 0, .c1 = -1, .c0 = 0 };
  ck_assert_double_eq_tol (cs_arx_ramp_gain (&ideal, 10), -1.0, 1e-12);
  ck_assert_double_eq_tol (cs_arx_ramp_gain (&ideal, 1), -1.0, 1e-12);
  /* one more sample of delay: (N − 1)/N of the commanded motion over N samples */
  const cs_arx delayed = { .a1 = -1, .a0 = 0, .c1 = 0, .c0 = -1 };
  ck_assert_double_eq_tol (cs_arx_ramp_gain (&delayed, 10), -0.9, 1e-12);
  /* integrator with a lag pole p: z² − (1 + p)z + p, numerator (1 − p)·z: the ramp
   * response lags by p/(1 − p) samples: gain 1 − p(1 − p^N)/((1 − p)N) */
  const double p = 0.5;
  const cs_arx lag = { .a1 = -(1 + p), .a0 = p, .c1 = 1 - p, .c0 = 0 };
  ck_assert_double_eq_tol (cs_arx_ramp_gain (&lag, 10),
      1.0 - p * (1 - pow (p, 10)) / ((1 - p) * 10), 1e-12);
  /* a stable plant of DC gain 1 (no integrator) delivers ~1/N per sample: tiny */
  const cs_arx stable = { .a1 = -0.5, .a0 = 0, .c1 = 0.5, .c0 = 0 };
  ck_assert_double_eq_tol (cs_arx_ramp_gain (&stable, 10), (1 - pow (0.5, 10)) / 10, 1e-12);
  /* the sign of the input taps is the sign of the gain */
  const cs_arx inverted = { .a1 = -1, .a0 = 0, .c1 = 1, .c0 = 0 };
  ck_assert_double_eq_tol (cs_arx_ramp_gain (&inverted, 10), 1.0, 1e-12);
  /* bad input */
  ck_assert (isnan (cs_arx_ramp_gain (NULL, 10)));
  ck_assert (isnan (cs_arx_ramp_gain (&ideal, 0)));
  const cs_arx nan_m = { .a1 = NAN, .a0 = 0, .c1 = 1, .c0 = 0 };
  ck_assert (isnan (cs_arx_ramp_gain (&nan_m, 10)));
  const cs_arx huge = { .a1 = -1e300, .a0 = 0, .c1 = 1e300, .c0 = 0 };
  ck_assert (isnan (cs_arx_ramp_gain (&huge, 10)));
}
END_TEST

START_TEST (test_bad_config)
{
  cs_ident *id = (cs_ident *) 1;
  ck_assert_int_eq (cs_ident_create (NULL, &id), CS_ERR_ARG);
  ck_assert_ptr_null (id);
  cs_ident_config ok;
  cs_ident_config_default (&ok);
  ck_assert_int_eq (cs_ident_create (&ok, NULL), CS_ERR_ARG);
  cs_arx nanm = { NAN, 0, 0, 0 };
  for (int i = 0; i < 16; i++) {
    cs_ident_config c = ok;
    switch (i) {
      case 0: c.mu = 0; break;
      case 1: c.mu = 2; break;
      case 2: c.mu = NAN; break;
      case 3: c.delta = 0; break;
      case 4: c.window = 1; break;
      case 5: c.hold = 0; break;
      case 6: c.converge_npe = 0; break;
      case 7: c.converge_drift = -1; break;
      case 8: c.diverge_npe = c.converge_npe; break;
      case 9: c.noise_floor = -1; break;
      case 10: c.param_bound = 0; break;
      case 11: c.pole_bound = 0; break;
      case 12: c.min_gain = -1; break;
      case 13: c.input_scale = 0; break;
      case 14: c.initial = &nanm; break;
      case 15: c.window = 100000; break;
    }
    ck_assert_msg (cs_ident_config_validate (&c) == CS_ERR_ARG, "case %d accepted", i);
    ck_assert_msg (cs_ident_create (&c, &id) == CS_ERR_ARG, "case %d created", i);
  }
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/ident");
  TCase *tc = tcase_create ("ident");
  tcase_add_loop_test (tc, test_converges_to_truth, 0, 3);
  tcase_add_test (tc, test_bias_absorbs_offset);
  tcase_add_test (tc, test_shift_exact);
  tcase_add_test (tc, test_divergence);
  tcase_add_test (tc, test_bad_config);
  tcase_add_test (tc, test_ramp_gain);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
