/* Simulated pan-tilt head: step response, rate/angle limits, latency, velocity mode;
 * the model family (integrator, first-order lag, no acceleration limit, differing top
 * speeds, Pelco speed table, quantised and aged reports, position-only heads) and the
 * head-model strings. */
#include <check.h>
#include <math.h>
#include <string.h>
#include "colorservo/head.h"

static cs_head *
make (double latency)
{
  cs_head_config cfg;
  cs_head *h = NULL;
  cs_head_config_default (&cfg);
  cfg.latency = latency;
  ck_assert_int_eq (cs_head_create (&cfg, &h), CS_OK);
  return h;
}

START_TEST (test_step_settles_within_rate_limit)
{
  cs_head *h = make (0.0);
  const cs_head_config *cfg = cs_head_get_config (h);
  cs_head_goto (h, 30.0, -10.0);
  double prev = 0, max_rate = 0;
  for (int k = 0; k < 300; k++) {           /* 3 s at 10 ms */
    cs_head_step (h, 0.01);
    cs_head_pose p = cs_head_get_pose (h);
    max_rate = fmax (max_rate, fabs (p.pan - prev) / 0.01);
    prev = p.pan;
  }
  cs_head_pose p = cs_head_get_pose (h);
  ck_assert_double_eq_tol (p.pan, 30.0, 0.05);
  ck_assert_double_eq_tol (p.tilt, -10.0, 0.05);
  ck_assert_msg (max_rate <= cfg->pan.max_rate + 1e-6, "rate %g", max_rate);
  ck_assert_double_eq_tol (p.time, 3.0, 1e-9);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_latency_delays_motion)
{
  cs_head *h = make (0.1);
  cs_head_goto (h, 20.0, 0.0);
  cs_head_step (h, 0.09);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 0.0, 1e-12);
  cs_head_step (h, 0.05);
  ck_assert (cs_head_get_pose (h).pan > 0.0);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_limits_hold)
{
  cs_head *h = make (0.0);
  cs_head_goto (h, 1e6, -1e6);
  cs_head_step (h, 10.0);
  cs_head_pose p = cs_head_get_pose (h);
  ck_assert (p.pan <= 170.0 && p.pan >= 169.0);
  ck_assert (p.tilt >= -60.0 && p.tilt <= -59.0);
  cs_head_move (h, -1e9, 1e9);
  for (int k = 0; k < 100; k++) {
    cs_head_step (h, 0.1);
    p = cs_head_get_pose (h);
    ck_assert (p.pan >= -170.0 && p.pan <= 170.0);
    ck_assert (p.tilt >= -60.0 && p.tilt <= 60.0);
    ck_assert (fabs (p.pan_rate) <= 120.0 && fabs (p.tilt_rate) <= 120.0);
  }
  ck_assert_int_eq (cs_head_goto (h, NAN, 0), CS_ERR_ARG);
  ck_assert_int_eq (cs_head_move (h, 0, INFINITY), CS_ERR_ARG);
  ck_assert_int_eq (cs_head_step (h, 0), CS_ERR_ARG);
  ck_assert_int_eq (cs_head_step (h, NAN), CS_ERR_ARG);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_velocity_mode_and_stop)
{
  cs_head *h = make (0.0);
  cs_head_move (h, 10.0, -5.0);
  cs_head_step (h, 2.0);
  cs_head_pose p = cs_head_get_pose (h);
  ck_assert_double_eq_tol (p.pan_rate, 10.0, 0.01);
  ck_assert_double_eq_tol (p.tilt_rate, -5.0, 0.01);
  ck_assert (p.pan > 17.0 && p.pan < 20.0);
  cs_head_stop (h);
  cs_head_step (h, 1.0);
  p = cs_head_get_pose (h);
  ck_assert (!p.moving);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_goto_with_rate)
{
  cs_head *h = make (0.0);
  ck_assert_int_eq (cs_head_goto_rate (h, 40.0, 0.0, 10.0, 0.0), CS_OK);
  double max_rate = 0;
  for (int k = 0; k < 200; k++) {          /* 2 s: at 10 deg/s only ~20 deg */
    cs_head_step (h, 0.01);
    max_rate = fmax (max_rate, fabs (cs_head_get_pose (h).pan_rate));
  }
  ck_assert_double_le (max_rate, 10.0 + 1e-9);
  ck_assert (cs_head_get_pose (h).pan > 18.0 && cs_head_get_pose (h).pan < 21.0);
  cs_head_goto (h, 40.0, 0.0);             /* the next move is at full speed again */
  cs_head_step (h, 1.0);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 40.0, 0.1);
  ck_assert_int_eq (cs_head_goto_rate (h, 0, 0, -1, 0), CS_ERR_ARG);
  ck_assert_int_eq (cs_head_goto_rate (h, 0, 0, 0, NAN), CS_ERR_ARG);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_bounded_queue)
{
  cs_head *h = make (0.5);
  for (int k = 0; k < 10000; k++)       /* far more than the queue holds */
    cs_head_goto (h, k % 90, 0);
  cs_head_step (h, 3.0);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 9999 % 90, 0.1);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_head_config cfg;
  cs_head *h = NULL;
  cs_head_config_default (&cfg);
  cfg.pan.wn = 0;
  ck_assert_int_eq (cs_head_create (&cfg, &h), CS_ERR_ARG);
  cs_head_config_default (&cfg);
  cfg.tilt.max_angle = cfg.tilt.min_angle;
  ck_assert_int_eq (cs_head_create (&cfg, &h), CS_ERR_ARG);
  cs_head_config_default (&cfg);
  cfg.latency = -1;
  ck_assert_int_eq (cs_head_create (&cfg, &h), CS_ERR_ARG);
  cs_head_config_default (&cfg);
  cfg.pan.max_rate = NAN;
  ck_assert_int_eq (cs_head_create (&cfg, &h), CS_ERR_ARG);
  ck_assert_int_eq (cs_head_create (NULL, &h), CS_ERR_ARG);
  ck_assert_ptr_null (h);
}
END_TEST


static cs_head *
make_spec (const char *spec)
{
  cs_head_config cfg;
  cs_head *h = NULL;
  cs_head_config_default (&cfg);
  char err[200];
  ck_assert_msg (cs_head_config_parse (&cfg, spec, err, sizeof err) == CS_OK, "%s: %s",
      spec, err);
  ck_assert_int_eq (cs_head_create (&cfg, &h), CS_OK);
  return h;
}

START_TEST (test_integrator_takes_rate_at_once)
{
  cs_head *h = make_spec ("dynamics=integrator,accel=off,latency=0,pan-rate=90,"
      "tilt-rate=60");
  cs_head_move (h, 50.0, 200.0);
  cs_head_step (h, 0.002);
  cs_head_pose p = cs_head_get_pose (h);
  ck_assert_double_eq_tol (p.pan_rate, 50.0, 1e-9);
  ck_assert_double_eq_tol (p.tilt_rate, 60.0, 1e-9);      /* tilt's own top speed */
  cs_head_step (h, 0.998);
  p = cs_head_get_pose (h);
  ck_assert_double_eq_tol (p.pan, 50.0, 1e-6);
  ck_assert_double_eq_tol (p.tilt, 60.0 - 0.0, 1e-6);
  /* position mode: first-order lag τ (default 0.08 s): 63 % after τ */
  cs_head_destroy (h);
  h = make_spec ("dynamics=integrator,accel=off,latency=0,tau=0.1,rate=1000");
  cs_head_goto (h, 10.0, 0.0);
  cs_head_step (h, 0.1);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 10.0 * (1 - exp (-1.0)), 0.05);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_first_order_lag)
{
  cs_head *h = make_spec ("dynamics=first-order,tau=0.08,accel=0,latency=0");
  cs_head_move (h, 40.0, 0.0);
  cs_head_step (h, 0.08);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan_rate, 40.0 * (1 - exp (-1.0)), 0.3);
  cs_head_step (h, 1.0);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan_rate, 40.0, 0.01);
  /* with an acceleration limit the rate ramps */
  cs_head_destroy (h);
  h = make_spec ("dynamics=first-order,tau=0.01,accel=100,latency=0");
  cs_head_move (h, 40.0, 0.0);
  cs_head_step (h, 0.1);
  ck_assert_double_le (cs_head_get_pose (h).pan_rate, 10.0 + 1e-9);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_second_order_damping)
{
  /* ζ 0.3 overshoots a position step, ζ 1 does not */
  double peak[2];
  const char *specs[2] = { "wn=15,zeta=0.3,accel=off,latency=0,rate=1000",
    "wn=15,zeta=1,accel=off,latency=0,rate=1000" };
  for (int i = 0; i < 2; i++) {
    cs_head *h = make_spec (specs[i]);
    cs_head_goto (h, 10.0, 0.0);
    peak[i] = 0;
    for (int k = 0; k < 1000; k++) {
      cs_head_step (h, 0.001);
      peak[i] = fmax (peak[i], cs_head_get_pose (h).pan);
    }
    cs_head_destroy (h);
  }
  /* overshoot exp(−ζπ/√(1−ζ²)): 37 % for ζ 0.3 */
  ck_assert_double_eq_tol (peak[0], 10.0 * (1 + exp (-0.3 * M_PI / sqrt (1 - 0.09))), 0.2);
  ck_assert_double_le (peak[1], 10.0 + 1e-6);
}
END_TEST

START_TEST (test_pelco_table)
{
  cs_head *h = make_spec ("dynamics=integrator,accel=off,latency=0,rate=63,table=pelco");
  /* 63 codes of 1 deg/s linear; the table gives f(1 + 3f)/4 of the top speed */
  const double cmd[4] = { 63.0, 31.5, 10.0, 1.0 };
  for (int i = 0; i < 4; i++) {
    cs_head_move (h, -cmd[i], 0.0);
    cs_head_step (h, 0.01);
    const double f = round (cmd[i]) / 63.0;
    ck_assert_double_eq_tol (cs_head_get_pose (h).pan_rate, -63.0 * f * (1 + 3 * f) / 4,
        1e-9);
  }
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_reports_quantised_and_aged)
{
  cs_head *h = make_spec ("dynamics=integrator,accel=off,latency=0,quantum=0.1,"
      "report-delay=0.1");
  cs_head_move (h, 33.0, 0.0);
  cs_head_step (h, 0.5);
  cs_head_pose r = cs_head_get_report (h), p = cs_head_get_pose (h);
  ck_assert_double_eq_tol (p.pan, 16.5, 1e-6);
  ck_assert_double_eq_tol (r.time, 0.4, 1e-6);
  ck_assert_double_eq_tol (r.pan, 13.2, 1e-9);             /* 13.2 = 33 · 0.4 */
  ck_assert_double_eq_tol (fmod (fabs (r.pan) + 1e-9, 0.1), 0.0, 1e-6);
  cs_head_destroy (h);
  /* jitter: ages spread over [0, jitter] */
  h = make_spec ("dynamics=integrator,accel=off,latency=0,jitter=0.05,seed=3");
  cs_head_move (h, 10.0, 0.0);
  cs_head_step (h, 1.0);
  double lo = 1, hi = 0;
  for (int k = 0; k < 200; k++) {
    const double age = 1.0 - cs_head_get_report (h).time;
    lo = fmin (lo, age);
    hi = fmax (hi, age);
  }
  ck_assert_double_le (lo, 0.01);
  ck_assert_double_ge (hi, 0.04);
  ck_assert_double_le (hi, 0.05 + 1e-9);
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_position_only)
{
  cs_head *h = make_spec ("position-only=1,latency=0");
  ck_assert_int_eq (cs_head_move (h, 10.0, 0.0), CS_ERR_STATE);
  ck_assert_int_eq (cs_head_goto (h, 5.0, 0.0), CS_OK);
  cs_head_step (h, 2.0);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 5.0, 0.01);
  ck_assert_int_eq (cs_head_stop (h), CS_OK);
  cs_head_destroy (h);
}
END_TEST

/* steps=20: the pose stands between ticks of 50 ms and jumps to the model's at each;
 * the model itself (an integrator at 30 deg/s) runs on. */
START_TEST (test_steps)
{
  cs_head *h = make_spec ("dynamics=integrator,accel=0,latency=0,steps=20");
  ck_assert_int_eq (cs_head_move (h, 30.0, 0.0), CS_OK);
  cs_head_step (h, 0.049);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 0.0, 1e-9);
  ck_assert_double_eq_tol (cs_head_get_report (h).pan, 0.0, 1e-9);
  cs_head_step (h, 0.002);                       /* t = 0.051: the 50 ms tick */
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 1.5, 0.031);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan_rate, 30.0, 0.7);
  cs_head_step (h, 0.040);                       /* t = 0.091: still the same step */
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 1.5, 0.031);
  cs_head_step (h, 0.960);                       /* t = 1.051: 21 ticks */
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 31.5, 0.031);
  cs_head_destroy (h);
  cs_head_config c;
  cs_head_config_default (&c);
  c.step_rate = -1;
  ck_assert_int_eq (cs_head_config_validate (&c), CS_ERR_ARG);
  c.step_rate = 2000;
  ck_assert_int_eq (cs_head_config_validate (&c), CS_ERR_ARG);
  /* steps-phase=0.5: the ticks at 75, 125, … ms (k ≥ 1) */
  h = make_spec ("dynamics=integrator,accel=0,latency=0,steps=20,steps-phase=0.5");
  ck_assert_int_eq (cs_head_move (h, 30.0, 0.0), CS_OK);
  cs_head_step (h, 0.074);
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 0.0, 1e-9);
  cs_head_step (h, 0.002);                       /* t = 0.076: past the 75 ms tick */
  ck_assert_double_eq_tol (cs_head_get_pose (h).pan, 2.25, 0.031);
  cs_head_destroy (h);
  cs_head_config_default (&c);
  c.step_phase = 1.0;
  ck_assert_int_eq (cs_head_config_validate (&c), CS_ERR_ARG);
}
END_TEST

START_TEST (test_parse)
{
  cs_head_config c;
  cs_head_config_default (&c);
  char err[200];
  ck_assert_int_eq (cs_head_config_parse (&c, " dynamics = first-order , tau=0.05,"
          "pan-rate=90, tilt-rate=60,accel=off,latency=0.15,table=pelco,quantum=0.05,"
          "jitter=0.05,report-delay=0.01,command=abs,seed=9,tilt-min=-30,steps=20", err,
          sizeof err),
      CS_OK);
  ck_assert_int_eq (c.dynamics, CS_HEAD_FIRST_ORDER);
  ck_assert_double_eq (c.pan.tau, 0.05);
  ck_assert_double_eq (c.pan.max_rate, 90);
  ck_assert_double_eq (c.tilt.max_rate, 60);
  ck_assert_double_eq (c.pan.max_accel, 0);
  ck_assert_double_eq (c.latency, 0.15);
  ck_assert_int_eq (c.speed_table, CS_HEAD_TABLE_PELCO);
  ck_assert_double_eq (c.quantum, 0.05);
  ck_assert_double_eq (c.report_jitter, 0.05);
  ck_assert (c.position_only);
  ck_assert_uint_eq (c.seed, 9);
  ck_assert_double_eq (c.step_rate, 20);
  ck_assert_double_eq (c.tilt.min_angle, -30);
  ck_assert_double_eq (c.pan.min_angle, -170);
  ck_assert_int_eq (cs_head_config_parse (&c, NULL, err, sizeof err), CS_OK);
  ck_assert_int_eq (cs_head_config_parse (&c, "", err, sizeof err), CS_OK);
  /* errors leave the config unchanged and say why */
  cs_head_config before;
  memcpy (&before, &c, sizeof c);
  const char *bad[] = { "bogus=1", "rate", "rate=fast", "rate=-1", "dynamics=third",
    "table=sony", "tau=0,dynamics=first-order", "latency=2", "jitter=0.4,report-delay=0.2",
    "quantum=5", "pan-bogus=1", "seed=-1", "position-only=maybe", "rate=1e999",
    "tilt-min=100", "steps=-5", "steps=5000", "steps-phase=1" };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    err[0] = '\0';
    ck_assert_msg (cs_head_config_parse (&c, bad[i], err, sizeof err) == CS_ERR_FORMAT,
        "%s accepted", bad[i]);
    ck_assert_msg (err[0] != '\0', "%s: no reason", bad[i]);
    ck_assert (memcmp (&before, &c, sizeof c) == 0);
  }
  ck_assert_int_eq (cs_head_config_parse (NULL, "", NULL, 0), CS_ERR_ARG);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("head");
  TCase *tc = tcase_create ("head");
  tcase_add_test (tc, test_step_settles_within_rate_limit);
  tcase_add_test (tc, test_latency_delays_motion);
  tcase_add_test (tc, test_limits_hold);
  tcase_add_test (tc, test_velocity_mode_and_stop);
  tcase_add_test (tc, test_goto_with_rate);
  tcase_add_test (tc, test_bounded_queue);
  tcase_add_test (tc, test_bad_config);
  tcase_add_test (tc, test_integrator_takes_rate_at_once);
  tcase_add_test (tc, test_first_order_lag);
  tcase_add_test (tc, test_second_order_damping);
  tcase_add_test (tc, test_pelco_table);
  tcase_add_test (tc, test_reports_quantised_and_aged);
  tcase_add_test (tc, test_position_only);
  tcase_add_test (tc, test_steps);
  tcase_add_test (tc, test_parse);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
