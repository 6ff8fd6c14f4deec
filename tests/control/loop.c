/* control/loop: the servo closed around the head-model family (bench/loop's
 * simulation, library level). Asserts what holds today; the goal (every cell
 * ≤ 2 % of the width, phase 2 no worse than PI alone everywhere) is written beside. */
#include <check.h>
#include <math.h>
#include <stdio.h>

#include "loopsim.h"

static cs_loopsim_result
run_opt (const char *cell, int fps, bool pi_only, bool no_guard, bool no_gain)
{
  const cs_loopsim_cell *c = cs_loopsim_cell_find (cell);
  ck_assert_ptr_nonnull (c);
  cs_loopsim_options o;
  cs_loopsim_options_default (&o);
  o.fps = fps;
  o.pi_only = pi_only;
  o.no_guard = no_guard;
  o.no_gain = no_gain;
  cs_loopsim_result r;
  ck_assert_int_eq (cs_loopsim_run (c, &o, &r), 0);
  return r;
}

static cs_loopsim_result
run (const char *cell, int fps, bool pi_only, bool no_guard)
{
  return run_opt (cell, fps, pi_only, no_guard, false);
}

/* The Pelco speed table learned (servo.h "Speed-table gain"): within the goal at 15 to
 * 60 fps, and better than without (measured, phase 1 in delivered rates, 1.34 / 1.06 /
 * 0.96 % against 2.71 / 2.94 / 2.73 %). */
START_TEST (test_speed_table_gain)
{
  static const int fps[3] = { 15, 30, 60 };
  for (int f = 0; f < 3; f++) {
    cs_loopsim_result on = run_opt ("pelco-int", fps[f], false, false, false);
    cs_loopsim_result off = run_opt ("pelco-int", fps[f], false, false, true);
    printf ("pelco-int %2d fps: gain learned %.2f %%, not %.2f %%\n", fps[f], on.rms_pct,
        off.rms_pct);
    ck_assert_int_eq (on.out_of_view, 0);
    ck_assert_msg (on.rms_pct <= 2.0, "%d fps: %.2f %%", fps[f], on.rms_pct);
    ck_assert_msg (on.rms_pct * 1.3 < off.rms_pct, "%d fps: %.2f vs %.2f %%", fps[f],
        on.rms_pct, off.rms_pct);
  }
}
END_TEST

/* Every cell but the blind ones at 5, 10, 15, 30 and 60 fps, what bench_loop asserts
 * (loopsim.h): never out of view, RMS (from 2 s on) ≤ cs_loopsim_bound — the goal,
 * 2 % of the width, except the cells not there yet (loopsim.c short_of_goal: pelco-int,
 * so-z0.5-q0.1 and abs-so-z1 at 5 fps, pelco-2hz at 5 and 10 fps) —
 * and phase 2 within CS_LOOPSIM_PI_MARGIN (0.15 %) of PI alone (goal: no worse;
 * measured up to 0.11 % worse, so-z0.3 at 10 fps). */
START_TEST (test_matrix)
{
  static const int fps[5] = { 5, 10, 15, 30, 60 };
  for (int i = 0; i < cs_loopsim_n_cells (); i++) {
    const cs_loopsim_cell *c = cs_loopsim_cell_get (i);
    if (c->blind)
      continue;
    for (int f = 0; f < 5; f++) {
      cs_loopsim_result full = run (c->name, fps[f], false, false);
      cs_loopsim_result pi = run (c->name, fps[f], true, false);
      const double bound = cs_loopsim_bound (c, fps[f]);
      printf ("%-12s %2d fps: RMS %.2f %% (PI %.2f %%, asserted <= %.2f), out %d, "
          "phase 2 %d frames\n", c->name, fps[f], full.rms_pct, pi.rms_pct, bound,
          full.out_of_view, full.phase2_frames);
      ck_assert_int_eq (full.out_of_view, 0);
      ck_assert_msg (full.rms_pct <= bound, "%s %d fps: %.2f %%", c->name, fps[f],
          full.rms_pct);
      ck_assert_msg (full.rms_pct <= pi.rms_pct + CS_LOOPSIM_PI_MARGIN, "%s %d fps: "
          "phase 2 %.2f %% vs PI %.2f %%", c->name, fps[f], full.rms_pct, pi.rms_pct);
    }
  }
}
END_TEST

/* The blind heads (loopsim.c; not run while tuning), asserted as the others are —
 * never out of view, RMS ≤ cs_loopsim_bound, phase 2 within CS_LOOPSIM_PI_MARGIN of PI
 * alone — so that a change that breaks one fails here. Their figures are printed only
 * when an assertion fails: they stay out of the tuning loop's output
 * (bench_loop --blind prints them). */
START_TEST (test_blind)
{
  static const int fps[5] = { 5, 10, 15, 30, 60 };
  int n = 0;
  for (int i = 0; i < cs_loopsim_n_cells (); i++) {
    const cs_loopsim_cell *c = cs_loopsim_cell_get (i);
    if (!c->blind)
      continue;
    n++;
    for (int f = 0; f < 5; f++) {
      cs_loopsim_result full = run (c->name, fps[f], false, false);
      cs_loopsim_result pi = run (c->name, fps[f], true, false);
      const double bound = cs_loopsim_bound (c, fps[f]);
      ck_assert_msg (full.out_of_view == 0, "%s %d fps: %d frames out of view", c->name,
          fps[f], full.out_of_view);
      ck_assert_msg (full.rms_pct <= bound, "%s %d fps: %.2f %% > %.2f", c->name, fps[f],
          full.rms_pct, bound);
      ck_assert_msg (full.rms_pct <= pi.rms_pct + CS_LOOPSIM_PI_MARGIN, "%s %d fps: "
          "phase 2 %.2f %% vs PI %.2f %%", c->name, fps[f], full.rms_pct, pi.rms_pct);
    }
  }
  printf ("blind heads: %d, asserted at 5-60 fps (figures: bench_loop --blind)\n", n);
  ck_assert_int_ge (n, 8);
}
END_TEST

/* Phase 2 at 60 fps (the servo given the true head pose, so that the fresh-pose gate
 * lets it in): the same loop delay is twice the frames of 30 fps, so the gate is in
 * seconds (servo.h phase2_delay_time: 4/30 s, 8 frames at 60 fps) and the model's
 * dead time d_m carries three quarters of the delay (servo.h "Delay-aware phase 2").
 * With the frame gate and the 30 fps rule (d_m = 1 at d̂ ≈ 4) the identified model had
 * a pole at 1 and a spurious one at −0.3 in place of the lag, and phase 2 swung:
 * measured RMS % of width, before / now / PI alone: sim-default 0.82 / 0.22 / 0.28,
 * lag80 0.79 / 0.27 / 0.27, so-z0.3 1.35 / 0.34 / 0.31, abs-lag 0.93 / 0.30 / 0.33. */
START_TEST (test_phase2_60fps)
{
  static const char *cells[4] = { "sim-default", "lag80", "so-z0.3", "abs-lag" };
  for (int i = 0; i < 4; i++) {
    const cs_loopsim_cell *c = cs_loopsim_cell_find (cells[i]);
    ck_assert_ptr_nonnull (c);
    cs_loopsim_options o;
    cs_loopsim_options_default (&o);
    o.fps = 60;
    o.true_pose = true;
    cs_loopsim_result full, pi;
    ck_assert_int_eq (cs_loopsim_run (c, &o, &full), 0);
    o.pi_only = true;
    ck_assert_int_eq (cs_loopsim_run (c, &o, &pi), 0);
    printf ("%-12s 60 fps, true pose: RMS %.2f %% (PI %.2f %%), phase 2 %d frames\n",
        cells[i], full.rms_pct, pi.rms_pct, full.phase2_frames);
    ck_assert_int_eq (full.out_of_view, 0);
    ck_assert_int_gt (full.phase2_frames, 100);
    ck_assert_msg (full.rms_pct <= pi.rms_pct + 0.05, "%s: phase 2 %.2f %% vs PI %.2f %%",
        cells[i], full.rms_pct, pi.rms_pct);
  }
}
END_TEST

/* The simulator's own head at 10–30 fps: within the goal (2 % of the width). */
START_TEST (test_default_head)
{
  for (int fps = 10; fps <= 30; fps += 5) {
    cs_loopsim_result r = run ("sim-default", fps, false, false);
    ck_assert_msg (r.rms_pct <= 1.0 && r.out_of_view == 0, "%d fps: %.2f %%", fps,
        r.rms_pct);
  }
  /* at 5 fps too, with the nominal delay capped at 0.1 s (servo.h nominal_delay_time;
   * measured 0.98 %, 2.33 % with a whole frame) */
  static const char *slow[3] = { "sim-default", "so-z0.3", "lag80" };
  for (int i = 0; i < 3; i++) {
    cs_loopsim_result q = run (slow[i], 5, false, false);
    printf ("%-12s  5 fps: RMS %.2f %%, out %d\n", slow[i], q.rms_pct, q.out_of_view);
    ck_assert_msg (q.rms_pct <= 2.0 && q.out_of_view == 0, "%s 5 fps: %.2f %%", slow[i],
        q.rms_pct);
  }
  cs_loopsim_result r = run ("sim-default", 30, false, false);
  ck_assert_int_gt (r.phase2_frames, 300);       /* phase 2 reached */
}
END_TEST

/* Issue 13's failure, the limit cycle: with a pose estimate that cannot follow the
 * head (the fitted rate alone, pose.h without its head models: what this servo had
 * before them), a Pelco-table integrator without acceleration limit, a head slower
 * than head-max-rate, an 80 ms lag or 150 ms of dead time at 10 fps hold the loop in
 * a limit cycle; the guard detects it and the loop settles at a smaller error
 * (measured, RMS % of width, guard on / off: pelco-int 2.00 / 2.90, rate+50 0.58 /
 * 6.54, lag80 0.77 / 2.98, dead150 4.09 / 7.28). With the head models no cell of the
 * bench limit-cycles any more; the guard is the safety net. */
START_TEST (test_limit_cycle_guard)
{
  static const char *cells[4] = { "pelco-int", "rate+50", "lag80", "dead150" };
  static const double gain[4] = { 1.3, 1.5, 1.5, 1.5 };
  for (int i = 0; i < 4; i++) {
    const cs_loopsim_cell *c = cs_loopsim_cell_find (cells[i]);
    cs_loopsim_options o;
    cs_loopsim_options_default (&o);
    o.fps = 10;
    o.plain_pose = true;
    cs_loopsim_result on, off;
    ck_assert_int_eq (cs_loopsim_run (c, &o, &on), 0);
    o.no_guard = true;
    ck_assert_int_eq (cs_loopsim_run (c, &o, &off), 0);
    printf ("%-10s 10 fps, plain pose: guard on RMS %.2f %% (%d events, %d out of view), "
        "off %.2f %% (%d)\n", cells[i], on.rms_pct, on.guard_events, on.out_of_view,
        off.rms_pct, off.out_of_view);
    ck_assert_int_ge (on.guard_events, 1);
    ck_assert_int_eq (on.out_of_view, 0);
    ck_assert_msg (on.rms_pct * gain[i] < off.rms_pct, "%s: %.2f vs %.2f", cells[i],
        on.rms_pct, off.rms_pct);
  }
  /* and it stays quiet on a head the servo models well */
  ck_assert_int_eq (run ("sim-default", 30, false, false).guard_events, 0);
  ck_assert_int_eq (run ("rate+50", 30, false, false).guard_events, 0);
}
END_TEST

/* A position head has no speed table (servo.h position_commands): the gain map is
 * neither learned nor used, so the loop is the one without gain learning, exactly.
 * Learned on abs-so-z1 (ζ 1, 80 ms dead time, 8 Hz replies) the head's lag read as a
 * gain of 0.5–0.7, and with the PI in delivered rates the loop swung (measured at
 * 60 fps: 2.87 % against 1.13 %; 13.41 % before the steady-state check of the gain
 * samples and the stale poses in the target estimator). */
START_TEST (test_position_head_no_gain_map)
{
  const cs_loopsim_cell *c = cs_loopsim_cell_find ("abs-so-z1");
  cs_loopsim_options o;
  cs_loopsim_options_default (&o);
  o.fps = 60;
  cs_loopsim_result on, off, learned;
  ck_assert_int_eq (cs_loopsim_run (c, &o, &on), 0);
  o.no_gain = true;
  ck_assert_int_eq (cs_loopsim_run (c, &o, &off), 0);
  o.no_gain = false;
  o.abs_gain = true;
  ck_assert_int_eq (cs_loopsim_run (c, &o, &learned), 0);
  printf ("abs-so-z1 60 fps: position_commands %.2f %%, no gain learning %.2f %%, gain "
      "map learned %.2f %%\n", on.rms_pct, off.rms_pct, learned.rms_pct);
  ck_assert (on.rms_pct == off.rms_pct);
  ck_assert_msg (2.0 * on.rms_pct < learned.rms_pct, "%.2f vs %.2f", on.rms_pct,
      learned.rms_pct);
}
END_TEST

/* Replies slower than frames (servo.h "Target estimator and pose age"): with the stale
 * poses in the target estimator, weighted by their age, pelco-2hz (2 Hz replies) and
 * abs-so-z1 (8 Hz) at 30 and 60 fps are within the goal and better than with the
 * target estimator corrected once per reply (by ≥ 5 %: since the pose model learns
 * the head's rate gain, pose.h "Velocity heads", pelco-2hz at 30 fps is 1.23 against
 * 1.34 %, where it was 1.2× better before). */
START_TEST (test_stale_pose_target)
{
  static const char *cells[2] = { "pelco-2hz", "abs-so-z1" };
  static const int fps[2] = { 30, 60 };
  for (int i = 0; i < 2; i++)
    for (int f = 0; f < 2; f++) {
      const cs_loopsim_cell *c = cs_loopsim_cell_find (cells[i]);
      cs_loopsim_options o;
      cs_loopsim_options_default (&o);
      o.fps = fps[f];
      cs_loopsim_result aged, fresh_only;
      ck_assert_int_eq (cs_loopsim_run (c, &o, &aged), 0);
      o.no_stale_target = true;
      ck_assert_int_eq (cs_loopsim_run (c, &o, &fresh_only), 0);
      printf ("%-10s %2d fps: stale poses by age %.2f %%, fresh poses only %.2f %%\n",
          cells[i], fps[f], aged.rms_pct, fresh_only.rms_pct);
      ck_assert_int_eq (aged.out_of_view, 0);
      ck_assert_msg (aged.rms_pct <= CS_LOOPSIM_GOAL, "%s %d fps: %.2f %%", cells[i],
          fps[f], aged.rms_pct);
      ck_assert_msg (aged.rms_pct * 1.05 < fresh_only.rms_pct, "%s %d fps: %.2f vs "
          "%.2f %%", cells[i], fps[f], aged.rms_pct, fresh_only.rms_pct);
    }
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("loop");
  TCase *tc = tcase_create ("core");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_matrix);
  tcase_add_test (tc, test_blind);
  tcase_add_test (tc, test_default_head);
  tcase_add_test (tc, test_phase2_60fps);
  tcase_add_test (tc, test_limit_cycle_guard);
  tcase_add_test (tc, test_speed_table_gain);
  tcase_add_test (tc, test_position_head_no_gain_map);
  tcase_add_test (tc, test_stale_pose_target);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int nf = srunner_ntests_failed (sr);
  srunner_free (sr);
  return nf ? 1 : 0;
}
