/* control/delay: the loop-delay estimator (delay.h) on the simulated head driven open
 * loop by a pseudo-random rate command: the estimate within a frame of the head's
 * latency for 0–8 frames with velocity commands, with and without pose noise (and
 * 1–2 frames late with position commands, a known bias), stale frames, no confidence without motion, gaps, bad input and configuration. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "colorservo/delay.h"
#include "colorservo/head.h"
#include "colorservo/plant.h"

#define T (1.0 / 30.0)

/* n frames of a ±amp deg/s binary command held 1–4 frames (xorshift); the estimator
 * sees u(k−1) = rate·T and the pan pose (+ noise). Returns d̂, *conf. */
static double
run_head_stale (int latency, bool position, double noise, double amp, int n, int gap_at,
    int stale_every, double *conf)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  hc.latency = latency * T;
  cs_head *h;
  ck_assert_int_eq (cs_head_create (&hc, &h), CS_OK);
  cs_delay_config dc;
  cs_delay_config_default (&dc);
  cs_delay *d;
  ck_assert_int_eq (cs_delay_create (&dc, &d), CS_OK);
  uint32_t x = 12345u;
  uint64_t rng = 99;
  int hold = 0;
  double level = 0, u_prev = 0, sp = 0;
  for (int k = 0; k < n; k++) {
    const double pose = cs_head_get_pose (h).pan + noise * cs_plant_gauss (&rng);
    if (k == gap_at)
      cs_delay_gap (d);
    else if (stale_every > 0 && k % stale_every == 1)
      ck_assert_int_eq (cs_delay_push (d, u_prev), CS_OK);   /* no report this frame */
    else
      ck_assert_int_eq (cs_delay_update (d, u_prev, pose), CS_OK);
    if (hold-- <= 0) {
      x ^= x << 13;
      x ^= x >> 17;
      x ^= x << 5;
      level = (x & 1u) ? amp : -amp;
      hold = (int) ((x >> 1) & 3u);
    }
    /* keep the head near 0: lean the level against the pose */
    const double rate = level - 0.5 * sp;
    if (position) {
      sp += rate * T;
      cs_head_goto (h, sp, 0);
    } else {
      sp += rate * T;
      cs_head_move (h, rate, 0);
    }
    u_prev = rate * T;
    ck_assert_int_eq (cs_head_step (h, T), CS_OK);
  }
  const double est = cs_delay_estimate (d, conf);
  cs_delay_destroy (d);
  cs_head_destroy (h);
  return est;
}

static double
run_head (int latency, bool position, double noise, double amp, int n, int gap_at,
    double *conf)
{
  return run_head_stale (latency, position, noise, amp, n, gap_at, 0, conf);
}

START_TEST (test_latencies)
{
  for (int mode = 0; mode < 2; mode++) {
    for (int lat = 0; lat <= 8; lat++) {
      for (int nz = 0; nz < 2; nz++) {
        double conf;
        const double noise = nz ? 0.1 : 0.0;
        const double est = run_head (lat, mode == 1, noise, 10.0, 300, -1, &conf);
        printf ("%s command, latency %d frames, pose noise %.1f deg: d^ %.2f, "
            "confidence %.2f\n", mode ? "position" : "velocity", lat, noise, est, conf);
        if (mode == 0) {
          /* velocity commands (the main job's): within a frame (measured ±0.3) */
          ck_assert_msg (fabs (est - lat) <= 1.0, "latency %d: d^ %.2f", lat, est);
          ck_assert_msg (conf >= 0.3, "latency %d: confidence %.2f", lat, conf);
        } else {
          /* position commands: the head's position servo (ω_n 12 rad/s) answers a
           * setpoint step slowly at first, and 3 taps read part of it as dead time:
           * measured 0.9–2.1 frames late, never early (a known bias, delay.h) */
          ck_assert_msg (est - lat >= 0.5 && est - lat <= 2.5, "latency %d: d^ %.2f", lat,
              est);
          ck_assert_msg (conf >= 0.05, "latency %d: confidence %.2f", lat, conf);
        }
      }
    }
  }
}
END_TEST

START_TEST (test_no_motion_no_confidence)
{
  double conf = -1;
  (void) run_head (3, false, 0.1, 0.0, 300, -1, &conf);   /* command 0 throughout */
  ck_assert_double_eq (conf, 0.0);
  /* too few samples: no confidence either */
  (void) run_head (3, false, 0.0, 20.0, 20, -1, &conf);
  ck_assert_double_eq (conf, 0.0);
}
END_TEST

START_TEST (test_gap_and_bad_input)
{
  double conf;
  const double est = run_head (4, false, 0.0, 20.0, 300, 150, &conf);
  ck_assert_msg (fabs (est - 4) <= 1.0 && conf >= 0.2, "after a gap: d^ %.2f (%.2f)", est,
      conf);
  cs_delay_config dc;
  cs_delay_config_default (&dc);
  cs_delay *d;
  ck_assert_int_eq (cs_delay_create (&dc, &d), CS_OK);
  ck_assert_int_eq (cs_delay_update (d, NAN, 0), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_delay_update (d, 0, INFINITY), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_delay_update (NULL, 0, 0), CS_ERR_ARG);
  ck_assert_double_eq (cs_delay_estimate (d, &conf), 0.0);
  ck_assert_double_eq (conf, 0.0);
  ck_assert_double_eq (cs_delay_estimate (NULL, &conf), 0.0);
  cs_delay_reset (d);
  cs_delay_gap (NULL);
  cs_delay_destroy (d);
  cs_delay_destroy (NULL);
}
END_TEST

START_TEST (test_stale_frames)
{
  /* every 3rd frame without a fresh pose (cs_delay_push): still within a frame */
  for (int lat = 1; lat <= 8; lat += 3) {
    double conf;
    const double est = run_head_stale (lat, false, 0.0, 10.0, 300, -1, 3, &conf);
    printf ("latency %d frames, every 3rd pose stale: d^ %.2f, confidence %.2f\n", lat,
        est, conf);
    ck_assert_msg (fabs (est - lat) <= 1.0 && conf >= 0.3, "latency %d: d^ %.2f (%.2f)",
        lat, est, conf);
  }
  cs_delay_config dc;
  cs_delay_config_default (&dc);
  cs_delay *d;
  ck_assert_int_eq (cs_delay_create (&dc, &d), CS_OK);
  ck_assert_int_eq (cs_delay_push (d, NAN), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_delay_push (NULL, 0), CS_ERR_ARG);
  cs_delay_destroy (d);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_delay_config ok;
  cs_delay_config_default (&ok);
  ck_assert_int_eq (cs_delay_config_validate (&ok), CS_OK);
  cs_delay *d = (cs_delay *) 1;
  ck_assert_int_eq (cs_delay_create (NULL, &d), CS_ERR_ARG);
  ck_assert_ptr_null (d);
  ck_assert_int_eq (cs_delay_create (&ok, NULL), CS_ERR_ARG);
  for (int i = 0; i < 6; i++) {
    cs_delay_config c = ok;
    switch (i) {
      case 0: c.max_delay = 0; break;
      case 1: c.max_delay = CS_DELAY_MAX + 1; break;
      case 2: c.window = 9; break;
      case 3: c.window = 10001; break;
      case 4: c.min_motion = -1; break;
      case 5: c.min_motion = NAN; break;
    }
    ck_assert_msg (cs_delay_config_validate (&c) == CS_ERR_ARG, "case %d accepted", i);
    ck_assert_msg (cs_delay_create (&c, &d) == CS_ERR_ARG, "case %d created", i);
  }
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/delay");
  TCase *tc = tcase_create ("delay");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_latencies);
  tcase_add_test (tc, test_no_motion_no_confidence);
  tcase_add_test (tc, test_gap_and_bad_input);
  tcase_add_test (tc, test_stale_frames);
  tcase_add_test (tc, test_bad_config);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
