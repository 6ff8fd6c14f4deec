/* bench/loop: the servo closed around a family of simulated heads at 5–60 fps.
 *
 * Library level (no GStreamer): per frame the camera sees the target's angle off the
 * axis (true head pose at the capture time, centroid noise 0.3 px), the servo
 * (servo.h) computes a command a processing delay later, the head (head.h) takes it
 * after its dead time; the head is polled at a query rate and its replies (quantised,
 * aged by the reply delay and jitter) reach the pose estimate that gives the servo its
 * pose at the frame's capture time. The target swings across the room at 3 m (±34°
 * azimuth, period 10 s, up to 24 deg/s) and bobs ±4° in elevation (period 6 s), 20 s.
 *
 * Per (head, fps) cell it prints the RMS centring error (% of the image width, 320 px,
 * hfov 60°; from 2 s on: the acquisition from rest of a target already moving at
 * 24 deg/s is left out, as the e2e report scores from 2 s), the frames with the target
 * out of view (from the start), the frames with pan in phase 2,
 * and the same loop with phase 2 disabled (PI only); with --old, also the pose policy
 * targetservo used before (last report + finite-difference rate × age, a pose source
 * switched by reports per frame). Heads marked "held out" were not used for tuning.
 *
 * --seeds N runs every cell over seeds 1 … N (the plain run is seed 7: the centroid
 * noise, the reply jitter and the head's report timing) and prints, per cell and
 * frame rate, the mean RMS, the worst and how many seeds are at the goal: what one
 * seed's luck hides (a diagnostic, never asserted).
 * --true-pose gives the servo the true head pose (the floor the pose estimate is
 * measured against), --no-guard turns the limit-cycle guard off, --no-gain the
 * speed-table gain learning (servo.h), --plain-pose the pose estimate's head models
 * (pose.h: the fitted rate only), --blind runs the blind held-out cells (loopsim.c)
 * instead of the others; --trace FILE writes the run's frames (CSV), --trace-pi FILE
 * those of the same run with phase 2 disabled, to set the two side by side.
 * Usage: bench_loop [--old] [--true-pose] [--no-guard] [--no-gain] [--plain-pose]
 *                   [--blind] [--cell NAME] [--fps N] [--trace FILE] [--trace-pi FILE]
 *                   [--seeds N]
 * Exit status (plain runs, every cell and frame rate; not with --old, --true-pose,
 * --no-*, --blind or --fps, which are diagnostics): 1 when a cell breaks what is
 * asserted (loopsim.h: never out of view, RMS ≤ cs_loopsim_bound, phase 2 ≤ PI alone
 * + 0.15), else 0; a cell short of the goal is marked `<` (one beyond what is asserted
 * `!`) and listed with its goal below the table. tests/control/loop.c asserts the
 * same. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "loopsim.h"

/* --seeds: every cell (of the blind set or the others, or `only`) at every frame rate
 * over seeds 1 … n: mean RMS % of width (worst) and the seeds at the goal. */
static void
seed_sweep (bool blind, const char *only, int n)
{
  static const int fps[] = { 5, 10, 15, 30, 60 };
  printf ("over seeds 1-%d: mean RMS %% of width (worst) seeds at the goal\n", n);
  printf ("%-14s", "head");
  for (size_t f = 0; f < sizeof fps / sizeof fps[0]; f++)
    printf (" | %6d fps %8s", fps[f], "");
  printf ("\n");
  int runs = 0, at_goal = 0;
  for (int c = 0; c < cs_loopsim_n_cells (); c++) {
    const cs_loopsim_cell *cell = cs_loopsim_cell_get (c);
    if (only ? strcmp (only, cell->name) != 0 : cell->blind != blind)
      continue;
    printf ("%-14s", cell->name);
    for (size_t f = 0; f < sizeof fps / sizeof fps[0]; f++) {
      double sum = 0, worst = 0;
      int good = 0;
      for (int seed = 1; seed <= n; seed++) {
        cs_loopsim_options o;
        cs_loopsim_options_default (&o);
        o.fps = fps[f];
        o.seed = (unsigned) seed;
        cs_loopsim_result full, pi;
        cs_loopsim_run (cell, &o, &full);
        o.pi_only = true;
        cs_loopsim_run (cell, &o, &pi);
        sum += full.rms_pct;
        worst = fmax (worst, full.rms_pct);
        good += full.rms_pct <= CS_LOOPSIM_GOAL && full.out_of_view == 0 &&
            full.rms_pct <= pi.rms_pct + 0.005;
      }
      printf (" | %5.2f (%5.2f) %2d", sum / n, worst, good);
      runs += n;
      at_goal += good;
    }
    printf ("\n");
  }
  printf ("runs at the goal (RMS <= %.1f %%, no worse than PI alone, never out of view): "
      "%d of %d\n", CS_LOOPSIM_GOAL, at_goal, runs);
}

int
main (int argc, char **argv)
{
  bool old = false, true_pose = false, no_guard = false, no_gain = false,
      plain_pose = false, blind = false;
  const char *only = NULL, *trace = NULL, *trace_pi = NULL;
  int only_fps = 0, seeds = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp (argv[i], "--old"))
      old = true;
    else if (!strcmp (argv[i], "--true-pose"))
      true_pose = true;
    else if (!strcmp (argv[i], "--no-guard"))
      no_guard = true;
    else if (!strcmp (argv[i], "--no-gain"))
      no_gain = true;
    else if (!strcmp (argv[i], "--plain-pose"))
      plain_pose = true;
    else if (!strcmp (argv[i], "--blind"))
      blind = true;
    else if (!strcmp (argv[i], "--cell") && i + 1 < argc)
      only = argv[++i];
    else if (!strcmp (argv[i], "--fps") && i + 1 < argc)
      only_fps = atoi (argv[++i]);
    else if (!strcmp (argv[i], "--trace") && i + 1 < argc)
      trace = argv[++i];
    else if (!strcmp (argv[i], "--trace-pi") && i + 1 < argc)
      trace_pi = argv[++i];
    else if (!strcmp (argv[i], "--seeds") && i + 1 < argc && atoi (argv[i + 1]) > 0)
      seeds = atoi (argv[++i]);
    else {
      fprintf (stderr, "usage: bench_loop [--old] [--true-pose] [--no-guard] [--no-gain] "
          "[--plain-pose] [--blind] [--cell NAME] [--fps N] [--trace FILE] "
          "[--trace-pi FILE] [--seeds N]\n");
      return 2;
    }
  }
  if (seeds > 0) {
    seed_sweep (blind, only, seeds);
    return 0;
  }
  static const int fps[] = { 5, 10, 15, 30, 60 };
  printf ("cell: RMS centring error from 2 s on, %% of width (PI only) / frames out of "
      "view / %% frames pan in phase 2%s\n", old ? " | old pose policy RMS % / out" : "");
  printf ("%-14s %-5s", "head", "set");
  for (size_t f = 0; f < sizeof fps / sizeof fps[0]; f++)
    printf (" | %6d fps %18s", fps[f], "");
  printf ("\n");
  const bool asserted = !old && !true_pose && !no_guard && !no_gain && !plain_pose &&
      !blind && !only_fps;
  char notes[4096] = "";
  size_t nl = 0;
  int failed = 0;
  double worst[2] = { 0, 0 };
  int worst_out[2] = { 0, 0 };
  int n_cells = 0, n_goal = 0, n_phase2 = 0;
  for (int c = 0; c < cs_loopsim_n_cells (); c++) {
    const cs_loopsim_cell *cell = cs_loopsim_cell_get (c);
    if (only && strcmp (only, cell->name))
      continue;
    if (!only && cell->blind != blind)
      continue;
    printf ("%-14s %-5s", cell->name, cell->held_out ? "held" : "tune");
    for (size_t f = 0; f < sizeof fps / sizeof fps[0]; f++) {
      if (only_fps && fps[f] != only_fps) {
        printf (" | %28s", "");
        continue;
      }
      cs_loopsim_result full, pi, po;
      cs_loopsim_options o;
      cs_loopsim_options_default (&o);
      o.fps = fps[f];
      o.trace = trace;
      o.true_pose = true_pose;
      o.no_guard = no_guard;
      o.no_gain = no_gain;
      o.plain_pose = plain_pose;
      cs_loopsim_run (cell, &o, &full);
      o.trace = trace_pi;
      o.pi_only = true;
      cs_loopsim_run (cell, &o, &pi);
      const double bound = cs_loopsim_bound (cell, fps[f]);
      const bool at_goal = full.rms_pct <= CS_LOOPSIM_GOAL && full.out_of_view == 0 &&
          full.rms_pct <= pi.rms_pct + 0.005;
      const bool holds = full.out_of_view == 0 && full.rms_pct <= bound &&
          full.rms_pct <= pi.rms_pct + CS_LOOPSIM_PI_MARGIN;
      printf (" | %5.2f (%5.2f) %4d %3.0f%%%s", full.rms_pct, pi.rms_pct,
          full.out_of_view, 100.0 * full.phase2_frames / full.frames,
          cell->blind ? " " : (!holds ? "!" : (!at_goal ? "<" : " ")));
      if (!cell->blind && (!at_goal || !holds) && nl < sizeof notes - 200)
        nl += snprintf (notes + nl, sizeof notes - nl, "  %s%-14s %2d fps: RMS %.2f %% "
            "(PI %.2f %%), %d out of view; goal <= %.1f %%, no worse than PI, 0 out; "
            "asserted <= %.2f %%, PI + %.2f, 0 out\n", !holds ? "FAILED " : "",
            cell->name, fps[f], full.rms_pct, pi.rms_pct, full.out_of_view,
            CS_LOOPSIM_GOAL, bound, CS_LOOPSIM_PI_MARGIN);
      if (!cell->blind && !holds)
        failed++;
      n_cells++;
      n_goal += at_goal;
      n_phase2 += full.phase2_frames > 0;
      if (old) {
        o.pi_only = false;
        o.old_pose = true;
        o.true_pose = false;
        cs_loopsim_run (cell, &o, &po);
        printf (" [%6.2f %4d]", po.rms_pct, po.out_of_view);
      }
      const int s = cell->held_out ? 1 : 0;
      worst[s] = fmax (worst[s], fmax (full.rms_pct, pi.rms_pct));
      worst_out[s] += full.out_of_view + pi.out_of_view;
    }
    printf ("\n");
  }
  if (blind)
    printf ("worst RMS: blind held-out heads %.2f %% (%d frames out of view)\n", worst[1],
        worst_out[1]);
  else
    printf ("worst RMS: tuning heads %.2f %% (%d frames out of view), held-out heads "
        "%.2f %% (%d)\n", worst[0], worst_out[0], worst[1], worst_out[1]);
  printf ("cells at the goal (RMS <= %.1f %%, no worse than PI alone, never out of view): "
      "%d of %d; phase 2 reached in %d of %d (goal: wherever the model applies)\n",
      CS_LOOPSIM_GOAL, n_goal, n_cells, n_phase2, n_cells);
  if (nl)
    printf ("short of the goal (<) or of what is asserted (!):\n%s", notes);
  if (asserted && failed) {
    printf ("%d cell(s) beyond what is asserted\n", failed);
    return 1;
  }
  return 0;
}
