/* control/pose: the head pose of one axis from timestamped reports (pose.h), against
 * simulated heads (head.h) polled with batched, jittered and sparse replies: the error
 * of the estimate at each frame's time must stay below top speed × one frame period. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "colorservo/head.h"
#include "colorservo/pose.h"
#include "simhead.h"

typedef struct {
  const char *head;     /* cs_head_config_parse spec */
  double query_rate;    /* Hz */
  int batch;            /* replies delivered together (one arrival time) */
  double fps;
} scenario;

/* Drives the head with a swinging velocity command (changed every frame), polls it,
 * feeds the estimate and returns the largest |estimate − true pose| at the frames. */
static double
run (const scenario *sc, double *rms)
{
  cs_head_config hc;
  cs_head *h = sim_head (sc->head, &hc);
  cs_pose_config pc;
  cs_pose_config_default (&pc);
  pc.max_rate = hc.pan.max_rate;
  cs_pose *p;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_OK);
  const double T = 1.0 / sc->fps, dq = 1.0 / sc->query_rate;
  double t = 0, next_q = 0, worst = 0, s2 = 0;
  double held[16];
  int nheld = 0, n = 0;
  for (int k = 0; k < (int) (12.0 * sc->fps); k++) {
    const double tk = k * T;
    while (t < tk - 1e-9) {
      const double step = fmin (0.001, tk - t);
      cs_head_step (h, step);
      t += step;
      if (t >= next_q - 1e-9) {
        next_q += dq;
        held[nheld++] = cs_head_get_report (h).pan;
        if (nheld >= sc->batch) {
          for (int i = 0; i < nheld; i++)
            ck_assert_int_eq (cs_pose_report (p, t + 0.005, held[i]), CS_OK);
          nheld = 0;
        }
      }
    }
    cs_pose_estimate e;
    ck_assert_int_eq (cs_pose_get (p, tk, &e), CS_OK);
    if (tk > 1.0) {
      ck_assert (e.valid);
      const double d = fabs (e.angle - cs_head_get_pose (h).pan);
      worst = fmax (worst, d);
      s2 += d * d;
      n++;
    }
    /* a swinging command: 0.6 of the top speed, period 3 s, plus a step every 2 s */
    const double rate = 0.6 * hc.pan.max_rate * sin (2 * M_PI * tk / 3.0) +
        ((k / (int) (2 * sc->fps)) % 2 ? 0.2 : -0.2) * hc.pan.max_rate;
    cs_head_move (h, rate, 0);
    cs_pose_command_rate (p, tk, rate);
  }
  *rms = sqrt (s2 / n);
  cs_pose_destroy (p);
  cs_head_destroy (h);
  return worst;
}

static const scenario cases[] = {
  /* every frame, exact */
  { "", 30, 1, 30 },
  /* the Pelco head: integrator, no accel limit, 90 deg/s, Pelco table */
  { "dynamics=integrator,pan-rate=90,accel=off,table=pelco,quantum=0.01", 15, 1, 10 },
  /* batched: 3 replies per read */
  { "dynamics=first-order,tau=0.08,latency=0.03", 30, 3, 15 },
  /* jittered replies 0–50 ms, quantised 0.1° */
  { "wn=10,zeta=0.5,quantum=0.1,jitter=0.05", 20, 1, 10 },
  /* sparse: 2 Hz polls */
  { "dynamics=integrator,rate=60,accel=200,latency=0.05", 2, 1, 10 },
  /* sparse and jittered at 5 fps */
  { "dynamics=first-order,tau=0.05,jitter=0.03", 3, 1, 5 },
};

START_TEST (test_error_below_rate_times_period)
{
  const scenario *sc = &cases[_i];
  double rms;
  const double worst = run (sc, &rms);
  cs_head_config hc;
  cs_head_config_default (&hc);
  cs_head_config_parse (&hc, sc->head, NULL, 0);
  const double bound = hc.pan.max_rate / sc->fps;
  printf ("pose case %d (%s, %.0f Hz, batch %d, %.0f fps): max error %.3f deg, RMS %.3f, "
      "bound %.2f\n", _i, sc->head, sc->query_rate, sc->batch, sc->fps, worst, rms, bound);
  ck_assert_msg (worst < bound, "case %d: %.3f ≥ %.3f", _i, worst, bound);
}
END_TEST

/* A report older than the newest is ignored; a batch keeps its last; no reports: not
 * valid; too old: not valid, the report itself. */
START_TEST (test_ordering_and_age)
{
  cs_pose_config pc;
  cs_pose_config_default (&pc);
  cs_pose *p;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_OK);
  cs_pose_estimate e;
  ck_assert_int_eq (cs_pose_get (p, 0.0, &e), CS_OK);
  ck_assert (!e.valid);
  ck_assert_int_eq (cs_pose_report (p, 1.0, 10.0), CS_OK);
  ck_assert_int_eq (cs_pose_report (p, 1.0, 11.0), CS_OK);    /* batch */
  ck_assert_int_eq (cs_pose_report (p, 0.5, 50.0), CS_ERR_STATE);
  ck_assert_int_eq (cs_pose_get (p, 1.0, &e), CS_OK);
  ck_assert (e.valid);
  ck_assert_int_eq (e.fresh, 2);
  ck_assert_double_eq_tol (e.angle, 11.0, 1e-12);
  ck_assert_int_eq (cs_pose_get (p, 1.0, &e), CS_OK);
  ck_assert_int_eq (e.fresh, 0);
  ck_assert_int_eq (cs_pose_get (p, 2.0, &e), CS_OK);
  ck_assert (!e.valid);
  ck_assert_double_eq_tol (e.angle, 11.0, 1e-12);
  ck_assert_int_eq (cs_pose_get (p, NAN, &e), CS_ERR_NUMERIC);
  ck_assert (!e.valid);
  ck_assert_int_eq (cs_pose_report (p, NAN, 0), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_pose_command_rate (p, 1, INFINITY), CS_ERR_NUMERIC);
  cs_pose_destroy (p);
}
END_TEST

/* The extrapolation never goes beyond what the commands could have done: reports say
 * +25 deg/s, the head was told −90 then 0: the estimate moves between those rates, not
 * on at +25 deg/s (issue 13: believed pan +55° against the head's −22°). Position
 * commands: never past the setpoint. */
START_TEST (test_bounded_by_commands)
{
  cs_pose_config pc;
  cs_pose_config_default (&pc);
  pc.max_rate = 90;
  cs_pose *p;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_OK);
  for (int i = 0; i <= 10; i++)
    cs_pose_report (p, i * 0.03, 25.0 * i * 0.03);
  cs_pose_command_rate (p, 0.0, -90);
  cs_pose_command_rate (p, 0.2, 0);
  cs_pose_estimate e;
  cs_pose_get (p, 0.3 + 0.4, &e);
  ck_assert (e.valid);
  ck_assert_msg (e.angle <= 7.5 + 1e-9 && e.angle >= 7.5 - 90 * 0.4, "%g", e.angle);
  ck_assert_double_le (e.rate, 0.0);
  cs_pose_reset (p);
  for (int i = 0; i <= 10; i++)
    cs_pose_report (p, i * 0.03, 60.0 * i * 0.03);    /* at 18°, running at 60 deg/s */
  cs_pose_command_position (p, 0.0, 20.0);
  cs_pose_get (p, 0.3 + 0.2, &e);
  ck_assert_double_le (e.angle, 20.0 + 1e-9);
  ck_assert_double_ge (e.angle, 18.0);
  /* top speed bounds the fit */
  cs_pose_reset (p);
  for (int i = 0; i <= 10; i++)
    cs_pose_report (p, i * 0.03, 500.0 * i * 0.03);
  cs_pose_get (p, 0.4, &e);
  ck_assert_double_le (e.rate, 90.0 + 1e-9);
  ck_assert_int_eq (cs_pose_set_max_rate (p, 30.0), CS_OK);   /* keeps the reports */
  cs_pose_get (p, 0.4, &e);
  ck_assert (e.valid);
  ck_assert_double_le (e.rate, 30.0 + 1e-9);
  ck_assert_int_eq (cs_pose_set_max_rate (p, 0.0), CS_ERR_ARG);
  ck_assert_int_eq (cs_pose_set_max_rate (p, NAN), CS_ERR_ARG);
  cs_pose_destroy (p);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_pose_config pc;
  cs_pose *p = (cs_pose *) 1;
  cs_pose_config_default (&pc);
  pc.max_rate = 0;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_ERR_ARG);
  ck_assert_ptr_null (p);
  cs_pose_config_default (&pc);
  pc.window = NAN;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_ERR_ARG);
  cs_pose_config_default (&pc);
  pc.max_age = 0;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_ERR_ARG);
  cs_pose_config_default (&pc);
  pc.min_dt = -1;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_ERR_ARG);
  cs_pose_config_default (&pc);
  pc.position_lag = NAN;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_pose_create (NULL, &p), CS_ERR_ARG);
  ck_assert_int_eq (cs_pose_create (&pc, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_pose_report (NULL, 0, 0), CS_ERR_ARG);
  cs_pose_estimate e;
  ck_assert_int_eq (cs_pose_get (NULL, 0, &e), CS_ERR_ARG);
}
END_TEST


/* A position-only head (first-order 80 ms lag, 40 ms dead time) given a new setpoint
 * every frame at 10 fps and polled at 5 Hz: the learned model (pose.h "Position
 * heads") finds the lag and predicts the pose between the replies far better than the
 * fitted rate does. */
START_TEST (test_position_head_model)
{
  double worst[2];
  double tau = 0, dead = 0;
  for (int m = 0; m < 2; m++) {
    cs_head *h = sim_head ("dynamics=first-order,tau=0.08,latency=0.04,position-only=1",
        NULL);
    cs_pose_config pc;
    cs_pose_config_default (&pc);
    pc.position_lag = m == 0 ? 0.0 : 0.1;
    cs_pose *p;
    ck_assert_int_eq (cs_pose_create (&pc, &p), CS_OK);
    double t = 0, next_q = 0;
    worst[m] = 0;
    for (int k = 0; k < 100; k++) {
      const double tk = k * 0.1;
      while (t < tk - 1e-9) {
        cs_head_step (h, 0.001);
        t += 0.001;
        if (t >= next_q - 1e-9) {
          next_q += 0.2;
          cs_pose_report (p, t, cs_head_get_report (h).pan);
        }
      }
      cs_pose_estimate e;
      cs_pose_get (p, tk, &e);
      if (tk > 3.0)
        worst[m] = fmax (worst[m], fabs (e.angle - cs_head_get_pose (h).pan));
      const double sp = 20.0 * sin (2 * M_PI * tk / 4.0);
      cs_head_goto (h, sp, 0);
      cs_pose_command_position (p, tk, sp);
    }
    if (m == 1)
      cs_pose_get_lag (p, &dead, &tau);
    cs_pose_destroy (p);
    cs_head_destroy (h);
  }
  printf ("position head at 5 Hz polls: max error %.3f deg with the learned model "
      "(dead %.2f s, lag %.3f s), %.3f deg with the fitted rate\n", worst[1], dead, tau,
      worst[0]);
  ck_assert_double_le (worst[1], 0.5);
  ck_assert_double_le (worst[1] * 3, worst[0]);
  ck_assert (tau >= 0.05 && tau <= 0.12);
  ck_assert (dead <= 0.08);
}
END_TEST


/* One velocity-command run for the rate-model tests: the head `spec` (top speed
 * max_rate) moves at head_scale × each command r(k) = cmd(k, t_k) given every T s
 * (frames), is polled every `poll` s from `first` (replies arrive 10 ms later), and
 * the largest |estimate − true pose| from `from` s on is returned, with the rate
 * model on or off. */
typedef double (*rate_fn) (int k, double t);

static double
rate_run (const char *spec, double max_rate, bool rate_model, double T, int frames,
    double poll, double first, double from, double head_scale, rate_fn cmd)
{
  cs_head *h = sim_head (spec, NULL);
  cs_pose_config pc;
  cs_pose_config_default (&pc);
  pc.max_rate = max_rate;
  pc.rate_model = rate_model;
  cs_pose *p;
  ck_assert_int_eq (cs_pose_create (&pc, &p), CS_OK);
  double t = 0, next_q = first, worst = 0;
  for (int k = 0; k < frames; k++) {
    const double tk = k * T;
    while (t < tk - 1e-9) {
      cs_head_step (h, 0.001);
      t += 0.001;
      if (t >= next_q - 1e-9) {
        next_q += poll;
        cs_pose_report (p, t + 0.01, cs_head_get_report (h).pan);
      }
    }
    cs_pose_estimate e;
    cs_pose_get (p, tk, &e);
    if (tk > from)
      worst = fmax (worst, fabs (e.angle - cs_head_get_pose (h).pan));
    const double r = cmd (k, tk);
    cs_head_move (h, head_scale * r, 0);
    cs_pose_command_rate (p, tk, r);
  }
  cs_pose_destroy (p);
  cs_head_destroy (h);
  return worst;
}

static double
reversing (int k, double t)
{
  return (k % 2 ? -50.0 : 50.0) + 5.0 * sin (t);
}

static double
swinging (int k, double t)
{
  (void) k;
  return 40.0 * sin (2 * M_PI * t / 4.0) + 10.0 * sin (2 * M_PI * t / 1.3);
}

/* A velocity head that follows its commands at once (integrator, no acceleration
 * limit, 60 deg/s, 30 ms dead time) driven by commands that reverse every 200 ms (a 5
 * fps loop in a limit cycle), polled at 7 Hz: the learned rate model (pose.h
 * "Velocity heads") follows the reversals the fitted rate of the last 0.5 s misses. */
START_TEST (test_rate_head_model)
{
  double worst[2];
  for (int m = 0; m < 2; m++)
    worst[m] = rate_run ("dynamics=integrator,rate=60,accel=off,latency=0.03", 60, m == 1,
        0.2, 60, 1.0 / 7, 0.013, 3.0, 1.0, reversing);
  printf ("velocity head reversing every 200 ms, 7 Hz polls: max error %.3f deg with "
      "the learned model, %.3f deg with the fitted rate\n", worst[1], worst[0]);
  ck_assert_double_le (worst[1], 1.0);
  ck_assert_double_le (worst[1] * 2, worst[0]);
}
END_TEST

/* A head that delivers half the rate it is told (a speed table, a wrong top speed),
 * polled at 2 Hz: the velocity-head model learns the gain (pose.h "Velocity heads"),
 * and the estimate stays below top speed × one frame period at 10 fps (measured: max
 * error 4.78°, 10.6° before the model had a gain, 11.9° with the fitted rate). */
START_TEST (test_rate_gain_sparse)
{
  double worst[2];
  for (int m = 0; m < 2; m++)
    worst[m] = rate_run ("dynamics=integrator,rate=90,accel=200,latency=0.05", 90, m == 1,
        0.1, 200, 0.5, 0.021, 5.0, 0.5, swinging);
  printf ("velocity head at half its told rate, 2 Hz polls, 10 fps: max error %.3f deg "
      "with the learned model, %.3f deg with the fitted rate (bound %.1f)\n", worst[1],
      worst[0], 90.0 / 10);
  ck_assert_double_lt (worst[1], 90.0 / 10);
  ck_assert_double_le (worst[1] * 2, worst[0]);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("pose");
  TCase *tc = tcase_create ("core");
  tcase_set_timeout (tc, 60);
  tcase_add_loop_test (tc, test_error_below_rate_times_period, 0,
      (int) (sizeof cases / sizeof cases[0]));
  tcase_add_test (tc, test_ordering_and_age);
  tcase_add_test (tc, test_bounded_by_commands);
  tcase_add_test (tc, test_position_head_model);
  tcase_add_test (tc, test_rate_head_model);
  tcase_add_test (tc, test_rate_gain_sparse);
  tcase_add_test (tc, test_bad_config);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int nf = srunner_ntests_failed (sr);
  srunner_free (sr);
  return nf ? 1 : 0;
}
