/* control/servo: the two-phase servo closed around the simulated head (plant.h):
 * centring error vs PI alone on a pass-by, limits, NaN safety, lost-target fallback,
 * configuration errors; issue 3's pan runaway (noisy pose feedback, pose-source
 * dropout, an actuator whose sign flips in phase 2). */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/plant.h"
#include "colorservo/servo.h"
#include "simhead.h"

#define T (1.0 / 30.0)

typedef struct {
  double err2[400];   /* true squared centring error per frame, deg² */
  int switch_frame;   /* first frame in phase 2, −1 never */
  int frames;
  double max_abs_pan;
} run_result;

static void
plant_passby (cs_plant_config *pc)
{
  cs_plant_config_default (pc);
  pc->traj.type = CS_TRAJ_LINEAR;
  pc->traj.p0[0] = -4.5;
  pc->traj.p0[1] = 0.4;
  pc->traj.p0[2] = 3.0;
  pc->traj.v[0] = 1.5;      /* passes 3 m in front at 1.5 m/s: up to 29 deg/s */
  pc->initial_pan = atan2 (-4.5, 3.0) * 180 / M_PI + 5.0;  /* target 5° off-centre */
  pc->seed = 11;
}

/* A frontal circle (1 m at 4 m, omega rad/s), the target in view from the start. */
static void
plant_circle (cs_plant_config *pc, double omega)
{
  cs_plant_config_default (pc);
  pc->traj.type = CS_TRAJ_CIRCLE;
  pc->traj.p0[0] = 0.0;
  pc->traj.p0[2] = 4.0;
  pc->traj.amp = 1.0;
  pc->traj.omega = omega;
  pc->initial_pan = atan2 (1.0, 4.0) * 180 / M_PI;
}

/* A plant and a pan servo on it, reset to the head's pose. */
static void
pan_start (const cs_plant_config *pc, const cs_servo_config *sc, cs_plant **pl,
    cs_servo_axis **pan)
{
  ck_assert_int_eq (cs_plant_create (pc, pl), CS_OK);
  ck_assert_int_eq (cs_servo_axis_create (sc, pan), CS_OK);
  cs_servo_axis_reset (*pan, cs_head_get_pose (cs_plant_head (*pl)).pan);
}

/* One frame of a pan servo on the plant: observe, the target's angle, a servo step
 * with the true pose fed back; *tr the truth of the frame. */
static cs_servo_output
pan_step (cs_plant *pl, const cs_plant_config *pc, cs_servo_axis *pan, cs_plant_truth *tr)
{
  cs_target m;
  ck_assert_int_eq (cs_plant_observe (pl, &m, tr), CS_OK);
  double a = 0, b = 0;
  if (!m.lost)
    ck_assert_int_eq (cs_camera_pixel_to_angles (&pc->camera, m.cx, m.cy, &a, &b), CS_OK);
  cs_servo_input ip = { a, !m.lost, tr->pose.pan, true, T };
  cs_servo_output op;
  ck_assert_int_eq (cs_servo_axis_step (pan, &ip, &op), CS_OK);
  return op;
}

/* Runs pan and tilt servos on the plant for n frames, velocity commands, head pose
 * fed back (as pantiltsink reports it). */
static void
run_loop_fb (const cs_plant_config *pc, const cs_servo_config *sc, int n, bool feedback,
    run_result *r)
{
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (pc, &pl), CS_OK);
  cs_servo_config tc = *sc;
  tc.min_angle = -60;
  tc.max_angle = 60;
  cs_servo_axis *pan, *tilt;
  ck_assert_int_eq (cs_servo_axis_create (sc, &pan), CS_OK);
  ck_assert_int_eq (cs_servo_axis_create (&tc, &tilt), CS_OK);
  cs_head_pose hp = cs_head_get_pose (cs_plant_head (pl));
  cs_servo_axis_reset (pan, hp.pan);
  cs_servo_axis_reset (tilt, hp.tilt);
  r->switch_frame = -1;
  r->frames = n;
  r->max_abs_pan = 0;
  for (int k = 0; k < n; k++) {
    cs_target m;
    cs_plant_truth tr;
    ck_assert_int_eq (cs_plant_observe (pl, &m, &tr), CS_OK);
    double a = 0, b = 0;
    if (!m.lost)
      ck_assert_int_eq (cs_camera_pixel_to_angles (&pc->camera, m.cx, m.cy, &a, &b), CS_OK);
    cs_servo_input ip = { a, !m.lost, tr.pose.pan, feedback, T };
    cs_servo_input it = { b, !m.lost, tr.pose.tilt, feedback, T };
    cs_servo_output op, ot;
    ck_assert_int_eq (cs_servo_axis_step (pan, &ip, &op), CS_OK);
    ck_assert_int_eq (cs_servo_axis_step (tilt, &it, &ot), CS_OK);
    ck_assert (isfinite (op.rate) && isfinite (ot.rate));
    cs_head_move (cs_plant_head (pl), op.rate, ot.rate);
    r->err2[k] = tr.visible ? tr.alpha * tr.alpha + tr.beta * tr.beta : 30.0 * 30.0;
    if (op.phase == CS_SERVO_PHASE_FEEDBACK && r->switch_frame < 0)
      r->switch_frame = k;
    r->max_abs_pan = fmax (r->max_abs_pan, fabs (tr.pose.pan));
    ck_assert_int_eq (cs_plant_step (pl, T), CS_OK);
  }
  cs_servo_axis_destroy (pan);
  cs_servo_axis_destroy (tilt);
  cs_plant_destroy (pl);
}

static void
run_loop (const cs_plant_config *pc, const cs_servo_config *sc, int n, run_result *r)
{
  run_loop_fb (pc, sc, n, true, r);
}

static double
rms_from (const run_result *r, int from)
{
  double s = 0;
  int n = 0;
  for (int k = from; k < r->frames; k++, n++)
    s += r->err2[k];
  return n ? sqrt (s / n) : INFINITY;
}

START_TEST (test_passby_beats_pi)
{
  cs_plant_config pc;
  plant_passby (&pc);
  cs_servo_config two, pi;
  cs_servo_config_default (&two);
  pi = two;
  pi.init_frames = 100000;          /* never leaves phase 1: PI alone */
  run_result rt, rp;
  run_loop (&pc, &two, 180, &rt);
  run_loop (&pc, &pi, 180, &rp);
  ck_assert_msg (rt.switch_frame >= two.init_frames && rt.switch_frame < 130,
      "switched to phase 2 at frame %d", rt.switch_frame);
  ck_assert_int_eq (rp.switch_frame, -1);
  /* identical up to the switch (same plant, same noise, same PI) */
  for (int k = 0; k < rt.switch_frame; k++)
    ck_assert_double_eq_tol (rt.err2[k], rp.err2[k], 1e-9);
  const double e_two = rms_from (&rt, rt.switch_frame), e_pi = rms_from (&rp, rt.switch_frame);
  printf ("pass-by, frames %d..179: RMS centring error two-phase %.3f deg, PI alone %.3f deg"
      " (%.0f%% lower); whole run %.3f vs %.3f deg\n", rt.switch_frame, e_two, e_pi,
      100 * (1 - e_two / e_pi), rms_from (&rt, 0), rms_from (&rp, 0));
  ck_assert_msg (e_two <= 0.7 * e_pi, "two-phase %.3f vs PI %.3f", e_two, e_pi);
  ck_assert_double_lt (rms_from (&rt, 0), rms_from (&rp, 0));
}
END_TEST

START_TEST (test_requires_pose)
{
  /* without a measured pose the head's lag cannot be identified: the servo keeps the
   * PI (require_pose); forcing phase 2 anyway is measurably worse than the PI */
  cs_plant_config pc;
  plant_passby (&pc);
  cs_servo_config two, pi, forced;
  cs_servo_config_default (&two);
  pi = two;
  pi.init_frames = 100000;
  forced = two;
  forced.require_pose = false;
  run_result rt, rp, rf;
  run_loop_fb (&pc, &two, 180, false, &rt);
  run_loop_fb (&pc, &pi, 180, false, &rp);
  run_loop_fb (&pc, &forced, 180, false, &rf);
  ck_assert_int_eq (rt.switch_frame, -1);
  ck_assert_double_eq_tol (rms_from (&rt, 0), rms_from (&rp, 0), 1e-9);
  ck_assert_int_ge (rf.switch_frame, 0);
  printf ("pass-by without pose feedback: PI %.3f deg, forced phase 2 %.3f deg RMS from "
      "frame %d\n", rms_from (&rp, rf.switch_frame), rms_from (&rf, rf.switch_frame),
      rf.switch_frame);
  ck_assert_double_gt (rms_from (&rf, rf.switch_frame), rms_from (&rp, rf.switch_frame));
}
END_TEST

START_TEST (test_circle_tracks)
{
  /* a frontal circle exercises both axes; the target stays in view all along */
  cs_plant_config pc;
  plant_circle (&pc, 1.0);
  pc.dropout = 0.05;
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  run_result r;
  run_loop (&pc, &sc, 300, &r);
  ck_assert_int_ge (r.switch_frame, 0);
  const double e = rms_from (&r, r.switch_frame);
  printf ("circle (1 m at 4 m, 1 rad/s, 5%% dropouts): RMS %.3f deg after frame %d\n", e,
      r.switch_frame);
  ck_assert_double_lt (e, 1.0);
  for (int k = 0; k < r.frames; k++)
    ck_assert_msg (r.err2[k] < 20.0 * 20.0, "frame %d: error %.1f deg", k, sqrt (r.err2[k]));
}
END_TEST

START_TEST (test_limits_hold)
{
  /* servo limits narrower than the head: ±30°, 50 deg/s; target steps to 500° */
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  sc.min_angle = -30;
  sc.max_angle = 30;
  sc.max_rate = 50;
  cs_head_config hc;
  cs_head_config_default (&hc);
  cs_head *h;
  ck_assert_int_eq (cs_head_create (&hc, &h), CS_OK);
  for (int mode = 0; mode < 2; mode++) {          /* 0: velocity, 1: absolute */
    cs_servo_axis *ax;
    ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
    cs_head_reset (h);
    double worst_rate = 0, worst_sp = 0, worst_pose = 0;
    for (int k = 0; k < 300; k++) {
      cs_head_pose hp = cs_head_get_pose (h);
      const double target = k < 150 ? 500.0 : -500.0;
      cs_servo_input in = { target - hp.pan, true, hp.pan, true, T };
      cs_servo_output o;
      ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
      worst_rate = fmax (worst_rate, fabs (o.rate));
      worst_sp = fmax (worst_sp, fabs (o.setpoint));
      /* the next commanded angle stays inside, or (head already beyond after its
       * braking overshoot) the command points back inside */
      ck_assert (hp.pan + o.u <= 30.0 + 1e-9 || o.u < 0);
      ck_assert (hp.pan + o.u >= -30.0 - 1e-9 || o.u > 0);
      if (mode == 0)
        cs_head_move (h, o.rate, 0);
      else
        cs_head_goto (h, o.setpoint, 0);
      cs_head_step (h, T);
      worst_pose = fmax (worst_pose, fabs (cs_head_get_pose (h).pan));
    }
    ck_assert_double_le (worst_rate, 50.0 + 1e-9);
    ck_assert_double_le (worst_sp, 30.0 + 1e-9);
    /* the head itself overshoots the commanded limit by its braking lag (latency +
     * velocity loop ≈ 0.1 s at max_rate) */
    ck_assert_msg (worst_pose < 30.0 + 0.1 * sc.max_rate, "mode %d: head reached %.2f deg", mode, worst_pose);
    ck_assert_double_gt (worst_pose, 25.0);     /* and it did go there */
    cs_servo_axis_destroy (ax);
  }
  cs_head_destroy (h);
}
END_TEST

START_TEST (test_never_nan)
{
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  cs_servo_axis *ax;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  const double bad[] = { NAN, INFINITY, -INFINITY };
  int refused = 0;
  for (int k = 0; k < 600; k++) {
    cs_servo_input in = { 2.0 * sin (k * 0.05), true, 10.0 * sin (k * 0.01), true, T };
    const int kind = k % 7;
    if (kind == 3)
      in.y = bad[k % 3];
    else if (kind == 5)
      in.pose = bad[(k / 7) % 3];
    else if (kind == 6 && k % 2)
      in.dt = bad[(k / 5) % 3];
    cs_servo_output o;
    cs_status st = cs_servo_axis_step (ax, &in, &o);
    const bool is_bad = !isfinite (in.y) || !isfinite (in.pose) || !isfinite (in.dt);
    ck_assert_int_eq (st, is_bad ? CS_ERR_NUMERIC : CS_OK);
    if (is_bad) {
      refused++;
      ck_assert (o.held);
      ck_assert_double_eq (o.rate, 0.0);
    }
    ck_assert (isfinite (o.u) && isfinite (o.rate) && isfinite (o.setpoint) &&
        isfinite (o.target_angle) && isfinite (o.target_rate) && isfinite (o.pose));
  }
  ck_assert_int_gt (refused, 100);
  /* a lost frame with a NaN y is not an error (y is ignored) */
  cs_servo_input lost = { NAN, false, 0, true, T };
  cs_servo_output o;
  ck_assert_int_eq (cs_servo_axis_step (ax, &lost, &o), CS_OK);
  ck_assert_int_eq (cs_servo_axis_step (ax, NULL, &o), CS_ERR_ARG);
  cs_servo_axis_destroy (ax);
}
END_TEST

START_TEST (test_lost_fallback)
{
  cs_plant_config pc;
  cs_plant_config_default (&pc);
  pc.traj.type = CS_TRAJ_STATIC;
  pc.traj.p0[0] = 0.3;
  pc.traj.p0[2] = 3.0;
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  sc.excitation = 3.0;               /* a static target: probe so the model converges */
  cs_servo_axis *ax;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  int phase2_at = -1, back_at = -1;
  for (int k = 0; k < 400; k++) {
    cs_target m;
    cs_plant_truth tr;
    cs_plant_observe (pl, &m, &tr);
    double a = 0, b = 0;
    cs_camera_pixel_to_angles (&pc.camera, m.cx, m.cy, &a, &b);
    const bool hidden = k >= 250;    /* the target disappears for good */
    cs_servo_input in = { a, !m.lost && !hidden, tr.pose.pan, true, T };
    cs_servo_output o;
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
    if (phase2_at < 0 && o.phase == CS_SERVO_PHASE_FEEDBACK)
      phase2_at = k;
    if (hidden && back_at < 0 && o.phase == CS_SERVO_PHASE_PI)
      back_at = k;
    if (hidden && k > 250 + sc.coast_frames)
      ck_assert_double_eq (o.rate, 0.0);     /* stops after coasting */
    cs_head_move (cs_plant_head (pl), o.rate, 0);
    cs_plant_step (pl, T);
  }
  ck_assert_msg (phase2_at > 0 && phase2_at < 250, "phase 2 at %d", phase2_at);
  ck_assert_int_eq (back_at, 250 + sc.lost_frames);
  cs_servo_axis_destroy (ax);
  cs_plant_destroy (pl);
}
END_TEST

/* After a loss longer than lost_frames the PI starts from rest: its integrator,
 * wound up by a target far on one side with the head unable to follow (no plant:
 * the target never moves in the image), must not drive the head the wrong way when
 * the target is found again on the other side. */
START_TEST (test_lost_resets_integrator)
{
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  cs_servo_axis *ax;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  cs_servo_output o;
  int k = 0;
  for (; k < 120; k++) {            /* far right, the head "stuck": winds up */
    cs_servo_input in = { 20.0, true, 0.0, true, T };
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
  }
  ck_assert (o.rate > 0);
  for (int j = 0; j <= sc.lost_frames; j++, k++) {
    cs_servo_input in = { 0.0, false, 0.0, true, T };
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
  }
  /* found again, a little to the left: every command turns left */
  for (int j = 0; j < 10; j++, k++) {
    cs_servo_input in = { -3.0, true, 0.0, true, T };
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
    ck_assert_msg (o.rate < 0, "frame %d after the loss: rate %+.2f deg/s", j, o.rate);
  }
  /* a loss shorter than lost_frames keeps it (the target may reappear where it went) */
  for (int j = 0; j < 60; j++, k++) {
    cs_servo_input in = { 20.0, true, 0.0, true, T };
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
  }
  const double before = o.rate;
  for (int j = 0; j < sc.lost_frames - 1; j++, k++) {
    cs_servo_input in = { 0.0, false, 0.0, true, T };
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
  }
  cs_servo_input in = { 20.0, true, 0.0, true, T };
  ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
  ck_assert_msg (o.rate > 0.5 * before, "short loss: %+.2f, before %+.2f", o.rate, before);
  cs_servo_axis_destroy (ax);
}
END_TEST

START_TEST (test_static_axis_spike)
{
  /* An axis whose target hardly moves (tilt on a horizontal pass-by) gives the
   * identification almost no excitation: its model converges on noise. One bad
   * detection (an 8° spike for one frame) then drove that model's state feedback
   * into an oscillation, the divergence fall-back handed the oscillating command to
   * the PI and the PI kept swinging (the main job: ±40 deg/s, ±8° at t ≈ 13 s). Now
   * the axis stays on the PI without persistent excitation, and a fall-back does not
   * carry the oscillation over. */
  cs_plant_config pc;
  cs_plant_config_default (&pc);
  pc.traj.type = CS_TRAJ_STATIC;
  pc.traj.p0[0] = 0.0;
  pc.traj.p0[1] = 0.05;
  pc.traj.p0[2] = 3.0;
  pc.seed = 5;
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  sc.min_angle = -60;
  sc.max_angle = 60;
  cs_servo_axis *ax;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  cs_servo_axis_reset (ax, cs_head_get_pose (cs_plant_head (pl)).tilt);
  const int n = 450, spike = 300;
  int phase2 = 0;
  double max_rate = 0, pmin = 1e9, pmax = -1e9;
  for (int k = 0; k < n; k++) {
    cs_target m;
    cs_plant_truth tr;
    ck_assert_int_eq (cs_plant_observe (pl, &m, &tr), CS_OK);
    double a = 0, b = 0;
    if (!m.lost)
      cs_camera_pixel_to_angles (&pc.camera, m.cx, m.cy, &a, &b);
    if (k == spike)
      b += 8.0;                      /* one bad detection */
    cs_servo_input in = { b, !m.lost, tr.pose.tilt, true, T };
    cs_servo_output o;
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
    ck_assert (isfinite (o.rate));
    if (o.phase == CS_SERVO_PHASE_FEEDBACK)
      phase2++;
    if (k > spike)
      ck_assert_msg (tr.visible && !m.lost, "frame %d: the target left the view", k);
    if (k >= spike + 30) {           /* a second after the spike */
      max_rate = fmax (max_rate, fabs (o.rate));
      pmin = fmin (pmin, tr.pose.tilt);
      pmax = fmax (pmax, tr.pose.tilt);
    }
    cs_head_move (cs_plant_head (pl), 0, o.rate);
    ck_assert_int_eq (cs_plant_step (pl, T), CS_OK);
  }
  printf ("static axis + spike: %d frames in phase 2, from 1 s after the spike max |rate| "
      "%.2f deg/s, pose swing %.3f deg\n", phase2, max_rate, pmax - pmin);
  ck_assert_msg (max_rate < 5.0, "still moving at %.2f deg/s after the spike", max_rate);
  ck_assert_msg (pmax - pmin < 0.5, "pose swings %.3f deg after the spike", pmax - pmin);
  cs_servo_axis_destroy (ax);
  cs_plant_destroy (pl);
}
END_TEST

START_TEST (test_live_config)
{
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  cs_servo_axis *ax;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  cs_servo_input in = { 5.0, true, 0, true, T };
  cs_servo_output o;
  cs_servo_axis_step (ax, &in, &o);
  cs_servo_config c2 = sc;
  c2.max_rate = 10;
  c2.kp = 1;
  ck_assert_int_eq (cs_servo_axis_set_config (ax, &c2), CS_OK);
  cs_servo_axis_step (ax, &in, &o);
  ck_assert_double_le (fabs (o.rate), 10.0);
  c2.max_rate = -1;
  ck_assert_int_eq (cs_servo_axis_set_config (ax, &c2), CS_ERR_ARG);
  cs_servo_config got;
  cs_servo_axis_get_config (ax, &got);
  ck_assert_double_eq (got.max_rate, 10.0);
  cs_servo_axis_destroy (ax);

  /* on a converged axis, retuning gains/poles keeps the model; a new LMS step
   * restarts the identification (and so phase 1) */
  cs_plant_config pc;
  plant_passby (&pc);
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  cs_servo_axis_reset (ax, cs_head_get_pose (cs_plant_head (pl)).pan);
  int k = 0;
  for (; k < 200 && o.phase != CS_SERVO_PHASE_FEEDBACK; k++) {
    cs_target m;
    cs_plant_truth tr;
    cs_plant_observe (pl, &m, &tr);
    cs_servo_input ip = { tr.alpha, true, tr.pose.pan, true, T };
    cs_servo_axis_step (ax, &ip, &o);
    cs_head_move (cs_plant_head (pl), o.rate, 0);
    cs_plant_step (pl, T);
  }
  ck_assert_int_eq (o.phase, CS_SERVO_PHASE_FEEDBACK);
  cs_servo_config c3 = sc;
  c3.kp = 3;
  c3.wn = 5;
  ck_assert_int_eq (cs_servo_axis_set_config (ax, &c3), CS_OK);
  ck_assert_int_eq (cs_servo_axis_get_ident_state (ax), CS_IDENT_CONVERGED);
  c3.ident.mu = 0.2;
  ck_assert_int_eq (cs_servo_axis_set_config (ax, &c3), CS_OK);
  ck_assert_int_eq (cs_servo_axis_get_ident_state (ax), CS_IDENT_LEARNING);
  cs_servo_input ip = { 0.1, true, 0, true, T };
  cs_servo_axis_step (ax, &ip, &o);
  ck_assert_int_eq (o.phase, CS_SERVO_PHASE_PI);
  cs_servo_axis_destroy (ax);
  cs_plant_destroy (pl);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_servo_config ok;
  cs_servo_config_default (&ok);
  cs_servo_axis *ax = (cs_servo_axis *) 1;
  ck_assert_int_eq (cs_servo_axis_create (NULL, &ax), CS_ERR_ARG);
  ck_assert_ptr_null (ax);
  ck_assert_int_eq (cs_servo_axis_create (&ok, NULL), CS_ERR_ARG);
  for (int i = 0; i < 44; i++) {
    cs_servo_config c = ok;
    switch (i) {
      case 0: c.period = 0; break;
      case 1: c.period = 2; break;
      case 2: c.kp = -1; break;
      case 3: c.ki = NAN; break;
      case 4: c.wn = 0; break;
      case 5: c.zeta = -0.5; break;
      case 6: c.wn = 500; c.zeta = 0.1; break;          /* outside the primary strip */
      case 7: c.use_s_poles = true; c.s_re[0] = 1; break;
      case 8: c.use_s_poles = true; c.s_im[0] = 2; break; /* not a conjugate pair */
      case 9: c.ident.mu = 3; break;
      case 10: c.init_frames = 0; break;
      case 11: c.lost_frames = 0; break;
      case 12: c.coast_frames = -1; break;
      case 13: c.min_angle = 10; c.max_angle = 10; break;
      case 14: c.max_angle = INFINITY; break;
      case 15: c.max_rate = 0; break;
      case 16: c.obs_q = 0; break;
      case 17: c.obs_r = -1; break;
      case 18: c.target_q = NAN; break;
      case 19: c.target_r = 0; break;
      case 20: c.excitation = -1; break;
      case 21: c.seed = 0; break;
      case 22: c.min_excitation = -1; break;
      case 23: c.min_ramp_gain = 0; break;
      case 24: c.max_ramp_gain = c.min_ramp_gain; break;
      case 25: c.max_ramp_gain = NAN; break;
      case 26: c.diverge_frames = 0; break;
      case 27: c.diverge_min = -1; break;
      case 28: c.diverge_min = INFINITY; break;
      case 29: c.delay.max_delay = 0; break;
      case 30: c.delay.window = 5; break;
      case 31: c.delay_min_conf = 1.5; break;
      case 32: c.nominal_delay = -1; break;
      case 33: c.nominal_delay = c.delay.max_delay + 1; break;
      case 34: c.pi_phase_margin = 90; break;
      case 35: c.pi_phase_margin = NAN; break;
      case 36: c.max_phase2_delay = -1; break;
      case 37: c.max_phase2_delay = CS_SERVO_MAX_PHASE2_DELAY + 0.5; break;
      case 38: c.pi_ff_tau = -0.1; break;
      case 39: c.pi_ff_tau = NAN; break;
      case 40: c.pose_rate_sigma = -1; break;
      case 41: c.pose_rate_sigma = INFINITY; break;
      case 42: c.phase2_delay_time = -0.1; break;
      case 43: c.phase2_delay_time = NAN; break;
    }
    ck_assert_msg (cs_servo_config_validate (&c) == CS_ERR_ARG, "case %d accepted", i);
    ck_assert_msg (cs_servo_axis_create (&c, &ax) == CS_ERR_ARG, "case %d created", i);
  }
  /* the plant refuses bad configurations too */
  cs_plant_config pc;
  cs_plant *pl = (cs_plant *) 1;
  for (int i = 0; i < 8; i++) {
    cs_plant_config_default (&pc);
    switch (i) {
      case 0: pc.camera.fx = 0; break;
      case 1: pc.target_diameter = 0; break;
      case 2: pc.noise_px = -1; break;
      case 3: pc.dropout = 1.5; break;
      case 4: pc.traj.type = (cs_traj_type) 9; break;
      case 5: pc.traj.type = CS_TRAJ_APPROACH; pc.traj.v[0] = 0; break;
      case 6: pc.head.latency = 5; break;
      case 7: pc.traj.p0[1] = NAN; break;
    }
    ck_assert_msg (cs_plant_create (&pc, &pl) == CS_ERR_ARG, "plant case %d", i);
    ck_assert_ptr_null (pl);
  }
}
END_TEST

START_TEST (test_trajectories)
{
  cs_trajectory tr = { .type = CS_TRAJ_CIRCLE, .p0 = { 0, 1, 5 }, .amp = 2, .omega = 0.5 };
  double p[3];
  for (double t = 0; t < 20; t += 0.7) {
    ck_assert_int_eq (cs_trajectory_eval (&tr, t, p), CS_OK);
    ck_assert_double_eq_tol (hypot (p[0], p[1] - 1), 2.0, 1e-12);
    ck_assert_double_eq_tol (p[2], 5.0, 1e-12);
  }
  cs_trajectory ap = { .type = CS_TRAJ_APPROACH, .p0 = { 0, 0, 6 }, .v = { 0, 0, -3 },
    .amp = 4, .omega = 1 };
  double dmin = 1e9, dmax = 0;
  for (double t = 0; t < 10; t += 0.05) {
    cs_trajectory_eval (&ap, t, p);
    dmin = fmin (dmin, p[2]);
    dmax = fmax (dmax, p[2]);
  }
  ck_assert_double_eq_tol (dmin, 2.0, 1e-3);
  ck_assert_double_eq_tol (dmax, 10.0, 1e-3);
  ck_assert_int_eq (cs_trajectory_eval (&ap, NAN, p), CS_ERR_ARG);
}
END_TEST

/* Issue 3 (the main job's pan runaway). One pass-by of plant_passby with the head pose
 * fed back as the simulated loop sees it: pantiltsink's reports, extrapolated by their
 * rate over their age, jitter by about 0.1° (a few ms of timing at 20–30 deg/s), and
 * the pose source may drop out (reports sparser than one a frame). */
typedef struct {
  int lost;            /* frames the target was out of view / not detected */
  int phase2;          /* frames in phase 2 (pan) */
  int wrong_run;       /* longest run of pan commands at the rate limit pointing away
                          from the target (the runaway's signature) */
  double rms;          /* deg, true centring error over the run, 30° when out of view */
  double max_rate_err; /* deg/s, worst |ω̂_t − true target rate| from frame 45 on */
  int fallbacks;
} noisy_result;

static void
run_noisy (uint64_t seed, double pose_noise, int drop_from, int drop_to, int n,
    noisy_result *r)
{
  cs_plant_config pc;
  plant_passby (&pc);
  pc.seed = seed;
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
  cs_servo_config sc, tc;
  cs_servo_config_default (&sc);
  tc = sc;
  tc.min_angle = -60;
  tc.max_angle = 60;
  cs_servo_axis *pan, *tilt;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &pan), CS_OK);
  ck_assert_int_eq (cs_servo_axis_create (&tc, &tilt), CS_OK);
  cs_head_pose hp = cs_head_get_pose (cs_plant_head (pl));
  cs_servo_axis_reset (pan, hp.pan);
  cs_servo_axis_reset (tilt, hp.tilt);
  uint64_t rng = seed * 7 + 1;
  memset (r, 0, sizeof *r);
  double e2 = 0, az_prev = NAN;
  int wrong = 0;
  for (int k = 0; k < n; k++) {
    cs_target m;
    cs_plant_truth tr;
    ck_assert_int_eq (cs_plant_observe (pl, &m, &tr), CS_OK);
    double a = 0, b = 0;
    if (!m.lost)
      ck_assert_int_eq (cs_camera_pixel_to_angles (&pc.camera, m.cx, m.cy, &a, &b), CS_OK);
    const bool pv = k < drop_from || k >= drop_to;
    const double np = pose_noise * cs_plant_gauss (&rng), nt = pose_noise * cs_plant_gauss (&rng);
    cs_servo_input ip = { a, !m.lost, tr.pose.pan + np, pv, T };
    cs_servo_input it = { b, !m.lost, tr.pose.tilt + nt, pv, T };
    cs_servo_output op, ot;
    ck_assert_int_eq (cs_servo_axis_step (pan, &ip, &op), CS_OK);
    ck_assert_int_eq (cs_servo_axis_step (tilt, &it, &ot), CS_OK);
    ck_assert (isfinite (op.rate) && isfinite (ot.rate));
    cs_head_move (cs_plant_head (pl), op.rate, ot.rate);
    r->lost += m.lost;
    r->phase2 += op.phase == CS_SERVO_PHASE_FEEDBACK;
    const bool w = !m.lost && fabs (op.rate) >= 0.99 * sc.max_rate && op.rate * a < 0;
    wrong = w ? wrong + 1 : 0;
    if (wrong > r->wrong_run)
      r->wrong_run = wrong;
    e2 += tr.visible ? tr.alpha * tr.alpha : 30.0 * 30.0;
    if (k >= 45 && isfinite (az_prev) && !m.lost)
      r->max_rate_err = fmax (r->max_rate_err, fabs (op.target_rate - (tr.azimuth - az_prev) / T));
    az_prev = tr.azimuth;
    ck_assert_int_eq (cs_plant_step (pl, T), CS_OK);
  }
  r->rms = sqrt (e2 / n);
  r->fallbacks = cs_servo_axis_get_fallbacks (pan, NULL);
  cs_servo_axis_destroy (pan);
  cs_servo_axis_destroy (tilt);
  cs_plant_destroy (pl);
}

START_TEST (test_noisy_pose_no_runaway)
{
  /* Before the fix, 4 of these 20 seeds ran away — about the main job's 1 run in 4
   * (seeds 7, 15, 16, 19: the pan command at ±120 deg/s pointing away from the ball
   * for 3 / 2 / 2 / 6 frames in a row, then the ball out of view for 121 / 40 / 73 / 15
   * frames, RMS 16.7 / 11.5 / 13.3 / 6.1 deg; 4 more seeds had RMS 1.5–2.8 deg): the
   * NLMS taps jumped to a model with a tiny or inverted input gain, and the state
   * feedback, whose model is frozen at the rate limit (clamped samples are
   * identification gaps), did not fall back until the ball had been lost for
   * lost_frames. Now (measured): never lost, never at the limit the wrong way, RMS
   * 0.97–1.16 deg on every seed, ≥ 139 frames in phase 2. With the PI's target-rate
   * feed-forward (servo.h, "Ramp and acceleration following"): RMS mean 0.78, worst
   * 0.94 deg, ≥ 44 frames in phase 2 (seed 17: 1 fall-back, then the PI, which now
   * follows about as well), so the floor on phase-2 frames is 40 (it was 50). */
  double worst = 0, sum = 0;
  int min_ph2 = 1 << 30, falls = 0;
  for (uint64_t seed = 1; seed <= 20; seed++) {
    noisy_result r;
    run_noisy (seed, 0.1, -1, -1, 400, &r);
    ck_assert_msg (r.lost == 0, "seed %d: target lost %d frames (RMS %.2f deg, runaway "
        "run %d)", (int) seed, r.lost, r.rms, r.wrong_run);
    ck_assert_msg (r.wrong_run == 0, "seed %d: %d frames at the rate limit away from "
        "the target", (int) seed, r.wrong_run);
    ck_assert_msg (r.rms <= 1.5, "seed %d: RMS %.2f deg", (int) seed, r.rms);
    ck_assert_msg (r.phase2 >= 40, "seed %d: only %d frames in phase 2", (int) seed,
        r.phase2);
    worst = fmax (worst, r.rms);
    sum += r.rms;
    min_ph2 = r.phase2 < min_ph2 ? r.phase2 : min_ph2;
    falls += r.fallbacks;
  }
  printf ("pass-by, pose noise 0.1 deg, 20 seeds: RMS mean %.2f worst %.2f deg, never "
      "lost, >= %d frames in phase 2, %d fall-backs in all\n", sum / 20, worst, min_ph2,
      falls);
}
END_TEST

START_TEST (test_pose_dropout_no_kick)
{
  /* The pose source drops out for 1 s mid-pass (frames 100–129: integrated command
   * instead) and comes back: the two sources differ by the head's lag, and before the
   * fix that jump was read as a target rate (a 73–75 deg/s error of ω̂_t, fed forward),
   * RMS 2.83–2.94 deg on these seeds (measured). Now the target estimator is re-referenced: RMS ≤ 1.5 deg
   * and ω̂_t within 30 deg/s of the truth throughout (the ball turns at ≤ 29 deg/s). */
  for (uint64_t seed = 1; seed <= 5; seed++) {
    noisy_result r;
    run_noisy (seed, 0.0, 100, 130, 400, &r);
    printf ("pose dropout frames 100-129, seed %d: RMS %.2f deg, worst target-rate "
        "error %.1f deg/s, %d frames in phase 2\n", (int) seed, r.rms, r.max_rate_err,
        r.phase2);
    ck_assert_int_eq (r.lost, 0);
    ck_assert_msg (r.rms <= 1.5, "seed %d: RMS %.2f deg", (int) seed, r.rms);
    ck_assert_msg (r.max_rate_err <= 30.0, "seed %d: target-rate error %.1f deg/s",
        (int) seed, r.max_rate_err);
    ck_assert_int_ge (r.phase2, 50);
  }
}
END_TEST

START_TEST (test_runaway_falls_back)
{
  /* The actuator's sign flips in phase 2 (a remounted head, a wiring fault): the
   * identified model is now wrong and the state feedback drives the error up at the
   * rate limit — the main job's failure, forced. Phase 2 must end within a few frames
   * (the model re-validation or the runaway check); before the fix it ran on for 79
   * frames (back to PI at frame 229 with the error at −23 deg; measured). */
  cs_plant_config pc;
  plant_passby (&pc);
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  cs_plant *pl;
  cs_servo_axis *pan;
  pan_start (&pc, &sc, &pl, &pan);
  int flip_at = -1, back_at = -1;
  double err_at_back = 0;
  for (int k = 0; k < 400 && back_at < 0; k++) {
    cs_plant_truth tr;
    const cs_servo_output op = pan_step (pl, &pc, pan, &tr);
    if (flip_at < 0 && op.phase == CS_SERVO_PHASE_FEEDBACK && k >= 150)
      flip_at = k;
    if (flip_at >= 0 && k > flip_at && op.phase == CS_SERVO_PHASE_PI) {
      back_at = k;
      err_at_back = tr.alpha;
    }
    cs_head_move (cs_plant_head (pl), flip_at >= 0 ? -op.rate : op.rate, 0.0);
    ck_assert_int_eq (cs_plant_step (pl, T), CS_OK);
  }
  cs_servo_fallback why;
  const int falls = cs_servo_axis_get_fallbacks (pan, &why);
  printf ("actuator sign flipped at frame %d: back to PI at frame %d (%s), error then "
      "%.2f deg\n", flip_at, back_at, cs_servo_fallback_name (why), err_at_back);
  ck_assert_int_ge (flip_at, 150);
  ck_assert_int_ge (back_at, 0);
  ck_assert_msg (back_at - flip_at <= 10, "phase 2 ran on %d frames", back_at - flip_at);
  ck_assert_double_lt (fabs (err_at_back), 5.0);
  ck_assert_int_ge (falls, 1);
  ck_assert (why == CS_SERVO_FALLBACK_RUNAWAY || why == CS_SERVO_FALLBACK_IMPLAUSIBLE);
  cs_servo_axis_destroy (pan);
  cs_plant_destroy (pl);
}
END_TEST

START_TEST (test_runaway_backoff)
{
  /* A head on which phase 2 always runs away (the actuator inverts whenever the state
   * feedback is in use: a model that never fits). Each RUNAWAY or IMPLAUSIBLE
   * fall-back holds phase 2 off for init_frames × 2^(stints failed in a row), so
   * the PI gets ever longer spells ("Switch and fall-back"); before, every hold-off
   * was init_frames and phase 2 came back every 1.5 s. */
  cs_plant_config pc;
  plant_circle (&pc, 0.5);
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  cs_plant *pl;
  cs_servo_axis *pan;
  pan_start (&pc, &sc, &pl, &pan);
  int entries[16], exits[16], n_in = 0, n_out = 0;
  cs_servo_phase prev = CS_SERVO_PHASE_PI;
  for (int k = 0; k < 60 * 30; k++) {
    cs_plant_truth tr;
    const cs_servo_output op = pan_step (pl, &pc, pan, &tr);
    if (op.phase != prev && n_in < 16 && n_out < 16) {
      if (op.phase == CS_SERVO_PHASE_FEEDBACK)
        entries[n_in++] = k;
      else
        exits[n_out++] = k;
    }
    prev = op.phase;
    const bool inverted = op.phase == CS_SERVO_PHASE_FEEDBACK;
    cs_head_move (cs_plant_head (pl), inverted ? -op.rate : op.rate, 0.0);
    ck_assert_int_eq (cs_plant_step (pl, T), CS_OK);
  }
  cs_servo_fallback why;
  cs_servo_axis_get_fallbacks (pan, &why);
  printf ("phase 2 entered at frames");
  for (int i = 0; i < n_in; i++)
    printf (" %d", entries[i]);
  printf (", left at");
  for (int i = 0; i < n_out; i++)
    printf (" %d", exits[i]);
  printf (" (last: %s)\n", cs_servo_fallback_name (why));
  ck_assert (why == CS_SERVO_FALLBACK_RUNAWAY || why == CS_SERVO_FALLBACK_IMPLAUSIBLE);
  ck_assert_int_ge (n_in, 3);
  /* the k-th spell of PI after a failed stint lasts at least init_frames · 2^k */
  for (int i = 0; i + 1 < n_in && i < n_out && i < 4; i++)
    ck_assert_msg (entries[i + 1] - exits[i] >= (long) sc.init_frames << i,
        "PI spell %d: %d frames, hold-off %ld", i, entries[i + 1] - exits[i],
        (long) sc.init_frames << i);
  ck_assert_int_le (n_in, 6);       /* 1 min at 30 fps: 1.5 + 3 + 6 + 12 + 24 s of PI */
  cs_servo_axis_destroy (pan);
  cs_plant_destroy (pl);
}
END_TEST

/* Loop delay (servo.h "Loop delay"): the pass-by of plant_passby with the head's
 * command latency set to `delay` frames, PI only (phase 1), pose fed back. */
typedef struct {
  double rms, peak;     /* deg, true pan centring error (frames 30..n−1) */
  int crossings;        /* sign changes of the true pan error in the last 90 frames */
  double tail_amp;      /* deg, (max − min)/2 of the pan error in the last 90 frames */
  double est, conf;     /* the pan delay in use at the end, its confidence */
  double scale;         /* PI gain scale at the end */
  int lost;
  int switch_frame;     /* first frame of the pan axis in phase 2, −1 never */
  int phase2;           /* pan frames in phase 2 */
  int fallbacks;        /* pan phase 2 → 1 fall-backs */
  int model_delay;      /* pan d_m at the end */
  double err[240];      /* deg, true pan error per frame */
} delay_result;

static void
run_delay (int delay, const cs_servo_config *sc0, bool phase1_only, delay_result *r)
{
  cs_plant_config pc;
  plant_passby (&pc);
  pc.head.latency = delay * T;
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
  cs_servo_config sc = *sc0, tc;
  if (phase1_only)
    sc.init_frames = 100000;
  tc = sc;
  tc.min_angle = -60;
  tc.max_angle = 60;
  cs_servo_axis *pan, *tilt;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &pan), CS_OK);
  ck_assert_int_eq (cs_servo_axis_create (&tc, &tilt), CS_OK);
  cs_head_pose hp = cs_head_get_pose (cs_plant_head (pl));
  cs_servo_axis_reset (pan, hp.pan);
  cs_servo_axis_reset (tilt, hp.tilt);
  const int n = 240, tail = 90;
  double e2 = 0, emin = 1e9, emax = -1e9, prev = 0;
  memset (r, 0, sizeof *r);
  r->switch_frame = -1;
  int cnt = 0;
  for (int k = 0; k < n; k++) {
    cs_target m;
    cs_plant_truth tr;
    ck_assert_int_eq (cs_plant_observe (pl, &m, &tr), CS_OK);
    double a = 0, b = 0;
    if (!m.lost)
      ck_assert_int_eq (cs_camera_pixel_to_angles (&pc.camera, m.cx, m.cy, &a, &b), CS_OK);
    cs_servo_input ip = { a, !m.lost, tr.pose.pan, true, T };
    cs_servo_input it = { b, !m.lost, tr.pose.tilt, true, T };
    cs_servo_output op, ot;
    ck_assert_int_eq (cs_servo_axis_step (pan, &ip, &op), CS_OK);
    ck_assert_int_eq (cs_servo_axis_step (tilt, &it, &ot), CS_OK);
    cs_head_move (cs_plant_head (pl), op.rate, ot.rate);
    r->lost += m.lost;
    const double e = tr.visible ? tr.alpha : 30.0;
    r->err[k] = e;
    if (op.phase == CS_SERVO_PHASE_FEEDBACK) {
      r->phase2++;
      if (r->switch_frame < 0)
        r->switch_frame = k;
    }
    if (k >= 30) {
      e2 += e * e;
      cnt++;
      r->peak = fmax (r->peak, fabs (e));
    }
    if (k >= n - tail) {
      /* a swing: the error crosses from beyond +0.5° to beyond −0.5° or back */
      if (fabs (e) > 0.5) {
        if (prev != 0 && e * prev < 0)
          r->crossings++;
        prev = e;
      }
      emin = fmin (emin, e);
      emax = fmax (emax, e);
    }
    ck_assert_int_eq (cs_plant_step (pl, T), CS_OK);
  }
  r->rms = sqrt (e2 / cnt);
  r->tail_amp = (emax - emin) / 2;
  cs_servo_loop_info li;
  cs_servo_axis_get_loop (pan, &li);
  r->est = li.delay;
  r->conf = li.confidence;
  r->scale = li.pi_scale;
  r->model_delay = li.model_delay;
  r->fallbacks = cs_servo_axis_get_fallbacks (pan, NULL);
  cs_servo_axis_destroy (pan);
  cs_servo_axis_destroy (tilt);
  cs_plant_destroy (pl);
}

START_TEST (test_delay_passby)
{
  /* Phase 1 (PI) on the pass-by with the head's command latency at 1, 3, 6, 8 frames.
   * The old fixed-gain PI (delay_comp off, no schedule: the servo before this change)
   * swings at 6 frames and loses the ball at 8 (measured: RMS 5.24 deg, tail swing
   * ±7.8 deg with 5 crossings; 8 frames: out of view 153 frames). With the delay
   * estimate and the Smith-predictor error (measured): RMS 1.12 / 1.13 / 1.25 /
   * 1.64 deg, peak 1.97 / 1.66 / 3.03 / 7.26 deg, tail swing ≤ ±0.68 deg, never lost;
   * d^ 1.58 / 3.49 / 6.36 / 8.50 (within 0.6 frame, late by the head's lag). With the
   * PI's target-rate feed-forward (servo.h, "Ramp and acceleration following"): RMS
   * 0.35 / 0.33 / 0.67 / 1.26 deg. The fixed-gain arm is the old control law exactly
   * (no feed-forward; the estimator only observes). */
  cs_servo_config nw, old;
  cs_servo_config_default (&nw);
  old = nw;
  old.delay_comp = false;
  old.pi_phase_margin = 0;
  old.pi_feedforward = false;
  const int ds[] = { 1, 3, 6, 8 };
  const double rms_max[] = { 1.5, 1.5, 2.0, 2.5 }, peak_max[] = { 3.0, 3.0, 5.0, 10.0 };
  for (int i = 0; i < 4; i++) {
    delay_result a, b;
    run_delay (ds[i], &old, true, &a);
    run_delay (ds[i], &nw, true, &b);
    printf ("latency %d frames, PI: fixed gains RMS %.2f peak %.2f deg, tail %d swings "
        "±%.2f deg, lost %d | delay-aware RMS %.2f peak %.2f deg, tail %d swings ±%.2f "
        "deg, lost %d, d^ %.2f (confidence %.2f), gain scale %.2f\n", ds[i], a.rms,
        a.peak, a.crossings, a.tail_amp, a.lost, b.rms, b.peak, b.crossings, b.tail_amp,
        b.lost, b.est, b.conf, b.scale);
    ck_assert_int_eq (b.lost, 0);
    ck_assert_msg (b.rms <= rms_max[i], "latency %d: RMS %.2f deg", ds[i], b.rms);
    ck_assert_msg (b.peak <= peak_max[i], "latency %d: peak %.2f deg", ds[i], b.peak);
    ck_assert_msg (b.crossings <= 2 && b.tail_amp <= 1.0, "latency %d: the last 3 s "
        "swing ±%.2f deg, %d crossings", ds[i], b.tail_amp, b.crossings);
    ck_assert_msg (fabs (b.est - ds[i]) <= 1.0 && b.conf >= 0.3, "latency %d: d^ %.2f "
        "(confidence %.2f)", ds[i], b.est, b.conf);
    if (ds[i] == 1)   /* the unloaded case: not worse than the fixed gains by > 10 % */
      ck_assert_msg (b.rms <= 1.10 * a.rms, "latency 1: RMS %.3f vs %.3f", b.rms, a.rms);
    if (ds[i] >= 6)   /* the old PI fails the same bounds: it swings or loses the ball */
      ck_assert_msg (a.lost > 0 || (a.rms > rms_max[i] && a.tail_amp > 3.0),
          "latency %d: fixed gains did not fail (RMS %.2f, swing %.2f)", ds[i], a.rms,
          a.tail_amp);
  }
}
END_TEST

START_TEST (test_delay_schedule_only)
{
  /* Without the compensation the gain schedule alone keeps the phase margin: slower,
   * but no sustained swing at 3 and 6 frames (fixed gains at 6: ±7.8 deg; measured
   * with the schedule: RMS 2.22 / 4.02 deg, tail ±0.76 / ±0.92 deg, scale 0.65 / 0.42;
   * with the PI's target-rate feed-forward RMS 0.40 / 2.02 deg, tail ±0.12 / ±0.67
   * deg, scale 0.74 / 0.44; with the hold as half a frame 0.34 / 1.95 deg, tail
   * ±0.09 / ±0.56 deg, scale 0.83 / 0.47) */
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  sc.delay_comp = false;
  const int ds[] = { 1, 3, 6 };
  /* the schedule reckons the zero-order hold as half a frame of delay (θ = (d + ½)·T;
   * it took a whole frame before, scale 0.65 / 0.42) */
  const double smax[] = { 1.0, 0.95, 0.65 }, smin[] = { 0.99, 0.6, 0.35 };
  for (int i = 0; i < 3; i++) {
    delay_result r;
    run_delay (ds[i], &sc, true, &r);
    printf ("latency %d frames, schedule only: RMS %.2f peak %.2f deg, tail ±%.2f deg, "
        "d^ %.2f, gain scale %.2f\n", ds[i], r.rms, r.peak, r.tail_amp, r.est, r.scale);
    ck_assert_int_eq (r.lost, 0);
    ck_assert_msg (r.tail_amp <= 1.5 && r.crossings <= 2, "latency %d: swing ±%.2f deg",
        ds[i], r.tail_amp);
    ck_assert_msg (r.scale <= smax[i] && r.scale >= smin[i], "latency %d: scale %.2f",
        ds[i], r.scale);
    ck_assert_double_le (r.rms, 5.0);
  }
}
END_TEST

/* RMS of r->err over frames from..239 */
static double
delay_rms_from (const delay_result *r, int from)
{
  double s = 0;
  int n = 0;
  for (int k = from; k < 240; k++, n++)
    s += r->err[k] * r->err[k];
  return n ? sqrt (s / n) : INFINITY;
}

START_TEST (test_delay_phase2_gate)
{
  /* Delay-aware phase 2 (servo.h): the identified model and its observer carry the
   * dead time d_m and the state feedback acts on the state predicted over the
   * feedback commands in flight. On the pass-by at latency 1, 3, 6, 8 frames with the
   * gate opened (max_phase2_delay 9), from the first frame of phase 2 on, RMS pan
   * error (measured): delay-aware phase 2 0.06 / 0.14 / 0.29 / 0.33 deg (d_m 1 / 1 /
   * 2 / 3), the paper's one-frame model in phase 2 0.06 / 0.14 / 0.41 / 0.54, the
   * delay-compensated PI (with its target-rate feed-forward) alone 0.11 / 0.21 / 0.06
   * / 0.03 deg over the same frames (with the target filter's q 200, servo.h: latency 6
   * 0.27 against the one-frame model's 0.30 deg). So the dead time in the model helps phase 2 at 6 and 8 frames, but
   * the PI is better there: the default gate stays at 4 (phase 2 at 1 and 3 frames,
   * the PI at 6 and 8), which keeps d_m = 1, the paper's model, by default. */
  cs_servo_config def, sc, pi, one;
  cs_servo_config_default (&def);
  sc = def;
  sc.max_phase2_delay = 9.0;
  /* the delay model compared on its own: without the phase-2 integral (servo.h
   * p2_ki), which narrows the one-frame model's gap at 8 frames (0.54 → 0.34 deg), and
   * without the speed-table gain map (gain_learn; with both, at 6 frames: 0.244 vs
   * 0.239 deg, the delay model no longer makes a difference there) */
  sc.p2_ki = 0.0;
  sc.gain_learn = false;
  pi = sc;
  one = sc;
  one.phase2_delay_model = false;
  const int ds[] = { 1, 3, 6, 8 }, dm[] = { 1, 1, 2, 3 };
  for (int i = 0; i < 4; i++) {
    delay_result d, p, o, g;
    run_delay (ds[i], &sc, false, &d);
    run_delay (ds[i], &pi, true, &p);
    run_delay (ds[i], &one, false, &o);
    run_delay (ds[i], &def, false, &g);
    ck_assert_msg (d.switch_frame >= 0 && d.switch_frame < 200, "latency %d: phase 2 "
        "at %d", ds[i], d.switch_frame);
    const double e2 = delay_rms_from (&d, d.switch_frame);
    const double ep = delay_rms_from (&p, d.switch_frame);
    const double eo = delay_rms_from (&o, d.switch_frame);
    printf ("latency %d frames, gate 9: delay-aware phase 2 from frame %d (d_m %d, %d "
        "frames, %d fall-backs) RMS %.2f deg | one-frame model %.2f deg | compensated PI "
        "alone %.2f deg (same frames); whole run %.2f / %.2f / %.2f deg | default gate: "
        "phase 2 from %d, whole run %.2f deg\n", ds[i], d.switch_frame, d.model_delay,
        d.phase2, d.fallbacks, e2, eo, ep, d.rms, o.rms, p.rms, g.switch_frame, g.rms);
    ck_assert_int_eq (d.model_delay, dm[i]);
    ck_assert_int_eq (d.lost + g.lost, 0);
    ck_assert_double_le (d.tail_amp, 1.0);
    ck_assert_double_le (g.tail_amp, 1.0);
    if (ds[i] <= 3) {
      ck_assert_msg (e2 < 0.8 * ep, "latency %d: phase 2 %.3f vs PI %.3f deg", ds[i], e2,
          ep);
      ck_assert_msg (g.switch_frame >= 0 && g.switch_frame < 150, "latency %d: phase 2 "
          "at %d", ds[i], g.switch_frame);
    } else {
      ck_assert_msg (eo > 1.05 * e2, "latency %d: one-frame model %.3f vs %.3f deg",
          ds[i], eo, e2);
      ck_assert_msg (ep < e2, "latency %d: PI %.3f vs phase 2 %.3f deg", ds[i], ep, e2);
      ck_assert_int_eq (g.switch_frame, -1);
    }
  }
}
END_TEST

/* One run of test_sparse_speed_table: mean |g − g_true| of the commands of 10 % of the
 * top speed or more, over the first (e[0]) and the last (e[1]) 10 s. */
static void
run_sparse_table (bool learn, double e[2])
{
  const double P = 0.1, max = 60.0;
  cs_head *h = sim_head ("dynamics=integrator,pan-rate=60,tilt-rate=40,accel=0,"
      "table=pelco,latency=0.05", NULL);
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  sc.period = P;
  sc.max_rate = max;
  sc.gain_learn = learn;
  cs_servo_axis *ax;
  ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
  cs_servo_axis_reset (ax, 0.0);
  double report = 0.0, t_report = 0.0, err[2] = { 0, 0 };
  int cnt[2] = { 0, 0 };
  for (int k = 0; k < 200; k++) {
    const double t = k * P;
    const double pan = cs_head_get_pose (h).pan;
    const bool fresh = k % 5 == 0;
    if (fresh) {
      report = pan;
      t_report = t;
    }
    const double target = 30.0 * sin (2.0 * M_PI * t / 10.0);
    cs_servo_input in = { target - pan, true, report, true, P, !fresh, t - t_report };
    cs_servo_output out;
    ck_assert_int_eq (cs_servo_axis_step (ax, &in, &out), CS_OK);
    ck_assert_int_eq (cs_head_move (h, out.rate, 0.0), CS_OK);
    if (fabs (out.rate) >= 0.1 * max) {
      const double f = round (63.0 * fabs (out.rate) / max) / 63.0;
      const double g_true = max * f * (1.0 + 3.0 * f) / 4.0 / fabs (out.rate);
      const double g = learn ? out.delivered / out.rate : 1.0;
      err[k >= 100] += fabs (g - g_true);
      cnt[k >= 100]++;
    }
    for (int i = 0; i < 10; i++)
      ck_assert_int_eq (cs_head_step (h, P / 10), CS_OK);
  }
  ck_assert_int_gt (cnt[0], 20);
  ck_assert_int_gt (cnt[1], 20);
  e[0] = err[0] / cnt[0];
  e[1] = err[1] / cnt[1];
  cs_servo_axis_destroy (ax);
  cs_head_destroy (h);
}

/* The speed-table map from sparse replies (servo.h, "Speed-table gain"): a Pelco
 * head (head.h: a quarter of the told rate near 0, the top speed at full command),
 * pan integrator 60 deg/s, 50 ms latency, polled at 2 Hz; the servo at 10 fps follows
 * a target swinging ±30° in 10 s (up to 19 deg/s), the pose between replies the last
 * reply (stale, aged). The rate the servo expects of each command (out.delivered)
 * against what the table delivers, mean |g − g_true| over the commands of 10 % of
 * the top speed or more in the last 10 s. Measured: 0.093 with the Kalman step,
 * 0.157 with the normalised LMS step it replaced, 0.458 for the map left at 1. */
START_TEST (test_sparse_speed_table)
{
  double learned[2], flat[2];
  run_sparse_table (true, learned);
  run_sparse_table (false, flat);
  printf ("sparse speed table (Pelco, 2 Hz replies, 10 fps): mean |g - g_true| %.3f / "
      "%.3f over the first / last 10 s; the map left at 1: %.3f / %.3f\n", learned[0],
      learned[1], flat[0], flat[1]);
  fflush (stdout);
  ck_assert_double_le (learned[1], 0.11);
  ck_assert_double_le (learned[1], 0.5 * flat[1]);
}
END_TEST

START_TEST (test_acceleration_offset)
{
  /* The main job's steady pan offset (about −5 px = −0.45 deg for seconds, the sign
   * following the side of the swing, not the direction of motion): its ball swings
   * sinusoidally in azimuth (±18.4 deg, 16 s), so near the ends it accelerates at
   * about A·ω² = 2.8 deg/s² towards the centre. The PI on an integrating head is a
   * type-2 loop: a ramp is followed without error, a constant acceleration θ̈ leaves
   * e = θ̈/ki (2.8/6 = 0.47 deg). Here the same swing on the simulated head with 4
   * frames of latency (the main job's d^), PI phase only: the mean error over the
   * second around the end of the swing is that 0.47 deg without the feed-forward,
   * and near zero with it (measured: 0.49 vs 0.07 deg). */
  const double A = 18.4, w = 2 * M_PI / 16.0;
  for (int ff = 0; ff < 2; ff++) {
    cs_head_config hc;
    cs_head_config_default (&hc);
    hc.latency = 4 * T;
    cs_head *h;
    ck_assert_int_eq (cs_head_create (&hc, &h), CS_OK);
    cs_servo_config sc;
    cs_servo_config_default (&sc);
    sc.init_frames = 100000;
    sc.pi_feedforward = ff;
    cs_servo_axis *ax;
    ck_assert_int_eq (cs_servo_axis_create (&sc, &ax), CS_OK);
    double sum = 0, expect = 0;
    int n = 0;
    for (int k = 0; k < 240; k++) {
      const double t = k * T;
      const double pan = cs_head_get_pose (h).pan;
      cs_servo_input in = { A * sin (w * t) - pan, true, pan, true, T };
      cs_servo_output o;
      ck_assert_int_eq (cs_servo_axis_step (ax, &in, &o), CS_OK);
      if (t >= 3.5 && t < 4.5) {       /* the end of the swing: θ̈ ≈ −A·ω² */
        sum += in.y;
        expect += -A * w * w * sin (w * t) / sc.ki;
        n++;
      }
      cs_head_move (h, o.rate, 0);
      cs_head_step (h, T);
    }
    const double mean = sum / n;
    printf ("sinusoidal swing, end of the swing, %s: mean error %.3f deg (θ̈/ki %.3f)\n",
        ff ? "PI + feed-forward" : "PI alone", mean, expect / n);
    if (ff)
      ck_assert_msg (fabs (mean) < 0.1, "feed-forward: mean error %.3f deg", mean);
    else
      ck_assert_msg (fabs (mean - expect / n) < 0.15, "PI: mean error %.3f vs %.3f deg",
          mean, expect / n);
    cs_servo_axis_destroy (ax);
    cs_head_destroy (h);
  }
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/servo");
  TCase *tc = tcase_create ("servo");
  tcase_set_timeout (tc, 100);
  tcase_add_test (tc, test_passby_beats_pi);
  tcase_add_test (tc, test_requires_pose);
  tcase_add_test (tc, test_circle_tracks);
  tcase_add_test (tc, test_limits_hold);
  tcase_add_test (tc, test_never_nan);
  tcase_add_test (tc, test_lost_fallback);
  tcase_add_test (tc, test_lost_resets_integrator);
  tcase_add_test (tc, test_static_axis_spike);
  tcase_add_test (tc, test_live_config);
  tcase_add_test (tc, test_bad_config);
  tcase_add_test (tc, test_trajectories);
  tcase_add_test (tc, test_noisy_pose_no_runaway);
  tcase_add_test (tc, test_pose_dropout_no_kick);
  tcase_add_test (tc, test_runaway_falls_back);
  tcase_add_test (tc, test_runaway_backoff);
  suite_add_tcase (s, tc);
  TCase *td = tcase_create ("delay");
  tcase_set_timeout (td, 100);
  tcase_add_test (td, test_delay_passby);
  tcase_add_test (td, test_delay_schedule_only);
  tcase_add_test (td, test_delay_phase2_gate);
  tcase_add_test (td, test_acceleration_offset);
  tcase_add_test (td, test_sparse_speed_table);
  suite_add_tcase (s, td);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
