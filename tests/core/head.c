/* Simulated pan-tilt head: step response, rate/angle limits, latency, velocity mode. */
#include <check.h>
#include <math.h>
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
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
