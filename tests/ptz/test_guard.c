/* The soft-limit guard (colorservo/ptguard.h): every rewritten request stays inside the
 * limits whatever comes in, velocities become moves to the limit, the pose is
 * dead-reckoned at no more than the head's top speed, and an unanswered query stream
 * times out. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "colorservo/ptguard.h"

static cs_ptguard *
guard_new (double lo, double hi, double top, double timeout)
{
  cs_ptguard_config c;
  cs_ptguard_config_default (&c);
  c.pan_min = lo;
  c.pan_max = hi;
  c.tilt_min = -2.0;
  c.tilt_max = 3.0;
  c.pan_top_rate = c.tilt_top_rate = top;
  c.reply_timeout = timeout;
  cs_ptguard *g = NULL;
  ck_assert_int_eq (cs_ptguard_create (&c, &g), CS_OK);
  return g;
}

START_TEST (test_guard_config)
{
  cs_ptguard_config c;
  cs_ptguard *g = (cs_ptguard *) 1;
  cs_ptguard_config_default (&c);
  ck_assert_int_eq (cs_ptguard_create (&c, &g), CS_OK);
  cs_ptguard_config bad = c;
  bad.pan_min = 10;
  bad.pan_max = -10;
  ck_assert_int_eq (cs_ptguard_configure (g, &bad), CS_ERR_ARG);
  bad = c;
  bad.tilt_top_rate = 0;
  ck_assert_int_eq (cs_ptguard_configure (g, &bad), CS_ERR_ARG);
  bad = c;
  bad.reply_timeout = NAN;
  ck_assert_int_eq (cs_ptguard_configure (g, &bad), CS_ERR_ARG);
  cs_ptguard *g2 = (cs_ptguard *) 1;
  ck_assert_int_eq (cs_ptguard_create (&bad, &g2), CS_ERR_ARG);
  ck_assert_ptr_null (g2);
  cs_ptz_request r = {.type = CS_PTZ_REQ_GOTO,.pan = INFINITY };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.0, &r), CS_ERR_ARG);
  ck_assert (isinf (r.pan));
  r = (cs_ptz_request) {.type = (cs_ptz_req_type) 99 };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.0, &r), CS_ERR_ARG);
  ck_assert_int_eq (cs_ptguard_report (g, 0.0, NAN, 0.0), CS_ERR_ARG);
  cs_ptguard_destroy (g);
  cs_ptguard_destroy (NULL);
}
END_TEST

/* A head that never reports, driven by velocities: the requests are moves to the limit,
 * so the pose they command (integrated as the head would) never leaves the limits. */
START_TEST (test_guard_velocity_never_reported)
{
  cs_ptguard *g = guard_new (-5.0, 5.0, 60.0, 0.0);
  cs_ptguard_pose p;
  cs_ptguard_get_pose (g, 0.0, &p);
  ck_assert (!p.known);
  ck_assert (p.pan == 0.0 && p.tilt == 0.0);      /* anchor: home */
  cs_ptz_request r = {.type = CS_PTZ_REQ_MOVE,.pan_rate = 30.0,.tilt_rate = 0.0 };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.0, &r), CS_OK);
  ck_assert_int_eq (r.type, CS_PTZ_REQ_GOTO);
  ck_assert (r.pan == 5.0 && r.pan_rate == 30.0);
  ck_assert (r.tilt == 0.0);
  /* Dead reckoning at 30 deg/s: 3 deg after 0.1 s, the limit after 1/6 s and on. */
  cs_ptguard_get_pose (g, 0.1, &p);
  ck_assert_msg (fabs (p.pan - 3.0) < 1e-9, "pan %.6f", p.pan);
  cs_ptguard_get_pose (g, 10.0, &p);
  ck_assert (p.pan == 5.0);
  /* Faster than the head can: capped at its top speed; reverse goes to the minimum. */
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_MOVE,.pan_rate = -900.0,.tilt_rate = 1e6 };
  ck_assert_int_eq (cs_ptguard_filter (g, 10.0, &r), CS_OK);
  ck_assert (r.pan == -5.0 && r.pan_rate == 60.0 && r.tilt == 3.0 && r.tilt_rate == 60.0);
  cs_ptguard_get_pose (g, 10.1, &p);
  ck_assert_msg (fabs (p.pan - -1.0) < 1e-9, "pan %.6f", p.pan);
  /* Random request streams: every request out is inside the limits. */
  srand (7);
  double t = 11.0;
  for (int i = 0; i < 20000; i++) {
    cs_ptz_request q = {.type = (cs_ptz_req_type) (rand () % 6),
      .pan = (rand () % 2001 - 1000) * 0.5,.tilt = (rand () % 2001 - 1000) * 0.5,
      .pan_rate = (rand () % 2001 - 1000) * 1.0,.tilt_rate = (rand () % 2001 - 1000) * 1.0
    };
    t += (rand () % 100) * 1e-3;
    ck_assert_int_eq (cs_ptguard_filter (g, t, &q), CS_OK);
    ck_assert_msg (q.type != CS_PTZ_REQ_MOVE && q.type != CS_PTZ_REQ_REL &&
        q.type != CS_PTZ_REQ_HOME, "a velocity, relative move or home left the guard");
    if (q.type == CS_PTZ_REQ_GOTO || q.type == CS_PTZ_REQ_STOP) {
      ck_assert_msg (q.pan >= -5.0 && q.pan <= 5.0, "pan %.3f out", q.pan);
      ck_assert_msg (q.tilt >= -2.0 && q.tilt <= 3.0, "tilt %.3f out", q.tilt);
    }
    if (q.type == CS_PTZ_REQ_GOTO)
      ck_assert (q.pan_rate > 0 && q.pan_rate <= 60.0 && q.tilt_rate <= 60.0);
    cs_ptguard_get_pose (g, t, &p);
    ck_assert (p.pan >= -5.0 - 1e-9 && p.pan <= 5.0 + 1e-9);
  }
  cs_ptguard_destroy (g);
}
END_TEST

START_TEST (test_guard_rel_home_stop)
{
  cs_ptguard *g = guard_new (10.0, 40.0, 20.0, 0.0);
  cs_ptguard_pose p;
  cs_ptguard_get_pose (g, 0.0, &p);
  ck_assert (p.pan == 10.0);                       /* home clamped into the limits */
  /* HOME is a move to (0, 0), or the nearest pose inside the limits. */
  cs_ptz_request r = {.type = CS_PTZ_REQ_HOME };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.0, &r), CS_OK);
  ck_assert_int_eq (r.type, CS_PTZ_REQ_GOTO);
  ck_assert (r.pan == 10.0 && r.tilt == 0.0);
  /* REL accumulates on the commanded pose, clamped. */
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_REL,.pan = 20.0 };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.0, &r), CS_OK);
  ck_assert (r.type == CS_PTZ_REQ_GOTO && r.pan == 30.0 && r.pan_rate == 20.0);
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_REL,.pan = 20.0 };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.0, &r), CS_OK);
  ck_assert (r.pan == 40.0);
  /* STOP half-way: the target is where the head is reckoned to be (top speed 20). */
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_STOP };
  ck_assert_int_eq (cs_ptguard_filter (g, 0.5, &r), CS_OK);
  ck_assert_int_eq (r.type, CS_PTZ_REQ_STOP);
  ck_assert_msg (fabs (r.pan - 20.0) < 1e-9, "stop at %.6f", r.pan);
  cs_ptguard_get_pose (g, 5.0, &p);
  ck_assert (fabs (p.pan - 20.0) < 1e-9 && fabs (p.cmd_pan - 20.0) < 1e-9);
  /* A report replaces the reckoned pose; a STOP is then at the reported pose. */
  ck_assert_int_eq (cs_ptguard_report (g, 6.0, 33.0, 1.0), CS_OK);
  cs_ptguard_get_pose (g, 6.0, &p);
  ck_assert (p.known);
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_STOP };
  ck_assert_int_eq (cs_ptguard_filter (g, 6.0, &r), CS_OK);
  ck_assert (r.pan == 33.0 && r.tilt == 1.0);
  /* A reported pose outside the limits is clamped in a STOP. */
  ck_assert_int_eq (cs_ptguard_report (g, 7.0, 90.0, 1.0), CS_OK);
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_STOP };
  ck_assert_int_eq (cs_ptguard_filter (g, 7.0, &r), CS_OK);
  ck_assert (r.pan == 40.0);
  /* Relink: unknown again, the anchor kept. */
  cs_ptguard_relink (g, 8.0);
  cs_ptguard_get_pose (g, 8.0, &p);
  ck_assert (!p.known && p.cmd_pan == 40.0);
  /* Limits narrowed while running apply to the next request. */
  cs_ptguard_config c;
  cs_ptguard_config_default (&c);
  c.pan_min = 0;
  c.pan_max = 15;
  ck_assert_int_eq (cs_ptguard_configure (g, &c), CS_OK);
  r = (cs_ptz_request) {.type = CS_PTZ_REQ_GOTO,.pan = 35.0 };
  ck_assert_int_eq (cs_ptguard_filter (g, 8.0, &r), CS_OK);
  ck_assert (r.pan == 15.0 && r.pan_rate == 60.0);
  cs_ptguard_reset (g);
  cs_ptguard_get_pose (g, 0.0, &p);
  ck_assert (p.pan == 0.0 && !p.known);
  cs_ptguard_destroy (g);
}
END_TEST

START_TEST (test_guard_reply_timeout)
{
  cs_ptguard *g = guard_new (-5.0, 5.0, 60.0, 2.0);
  ck_assert_int_eq (cs_ptguard_check (g, 100.0), CS_OK);   /* nothing asked */
  cs_ptz_request q = {.type = CS_PTZ_REQ_QUERY };
  ck_assert_int_eq (cs_ptguard_filter (g, 1.0, &q), CS_OK);
  ck_assert_int_eq (q.type, CS_PTZ_REQ_QUERY);
  /* Queries every 0.2 s, never answered: a fault 2 s after the first. */
  for (double t = 1.2; t < 3.0; t += 0.2) {
    ck_assert_int_eq (cs_ptguard_filter (g, t, &q), CS_OK);
    ck_assert_int_eq (cs_ptguard_check (g, t), CS_OK);
  }
  ck_assert_int_eq (cs_ptguard_check (g, 3.01), CS_ERR_TIMEOUT);
  /* A reply clears it; a relink too. */
  ck_assert_int_eq (cs_ptguard_report (g, 3.1, 0.0, 0.0), CS_OK);
  ck_assert_int_eq (cs_ptguard_check (g, 10.0), CS_OK);
  ck_assert_int_eq (cs_ptguard_filter (g, 10.0, &q), CS_OK);
  ck_assert_int_eq (cs_ptguard_check (g, 12.5), CS_ERR_TIMEOUT);
  cs_ptguard_relink (g, 12.5);
  ck_assert_int_eq (cs_ptguard_check (g, 20.0), CS_OK);
  /* reply_timeout = 0: never a fault. */
  cs_ptguard *g0 = guard_new (-5.0, 5.0, 60.0, 0.0);
  ck_assert_int_eq (cs_ptguard_filter (g0, 0.0, &q), CS_OK);
  ck_assert_int_eq (cs_ptguard_check (g0, 1e6), CS_OK);
  cs_ptguard_destroy (g0);
  cs_ptguard_destroy (g);
}
END_TEST

static Suite *
guard_suite (void)
{
  Suite *s = suite_create ("ptz-guard");
  TCase *tc = tcase_create ("guard");
  tcase_add_test (tc, test_guard_config);
  tcase_add_test (tc, test_guard_velocity_never_reported);
  tcase_add_test (tc, test_guard_rel_home_stop);
  tcase_add_test (tc, test_guard_reply_timeout);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (guard_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
