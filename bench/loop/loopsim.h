/* bench/loop: the closed loop of servo (servo.h) + pose estimate (pose.h) + simulated
 * head (head.h) at library level, shared by bench/loop and tests/control/loop.c.
 * Not part of libcolorservo. See bench_loop.c for the scene and the timeline. */
#ifndef CS_LOOPSIM_H
#define CS_LOOPSIM_H

#include <stdbool.h>
#include "colorservo/head.h"

typedef struct {
  const char *name;
  bool held_out;        /* not used to tune the servo */
  const char *head;     /* cs_head_config_parse spec on the defaults */
  double query_rate;    /* Hz, position polls */
  double told_rate;     /* deg/s, the max rate the servo is told (head-max-rate); 0 =
                           the head's pan top speed */
  bool abs;             /* position commands (command=abs) */
  bool blind;           /* held out blind: fixed before issue 13's second round of
                           tuning and not run while tuning (bench_loop --blind) */
} cs_loopsim_cell;

typedef struct {
  int fps;
  double duration;      /* s (default 20) */
  double score_from;    /* s: the RMS and max error count from here (default 2: the
                           acquisition is left out, as the e2e report does; frames out
                           of view count from the start) */
  bool pi_only;         /* phase 2 disabled */
  bool old_pose;        /* targetservo's former pose policy */
  bool true_pose;       /* the servo gets the true head pose (a floor to compare to) */
  bool no_guard;        /* the limit-cycle guard off */
  bool no_gain;         /* the speed-table gain learning off */
  bool plain_pose;      /* the pose estimate without its head models (fitted rate) */
  bool no_stale_target; /* pose_rate_sigma = 0: stale poses do not correct the servo's
                           target estimator (servo.h "Target estimator and pose age") */
  bool abs_gain;        /* position-command cells without servo position_commands (the
                           speed-table gain map learned on a position head) */
  unsigned seed;
  const char *trace;    /* CSV per frame, or NULL */
} cs_loopsim_options;

typedef struct {
  double rms_pct;       /* RMS centring error from score_from on, % of the width */
  double max_pct;
  int out_of_view;      /* frames with the target outside the image */
  int phase2_frames;    /* frames with pan in phase 2 */
  int frames;
  double pose_err_max;  /* deg, largest |pose used − true pose at capture| (pan) */
  int guard_events;     /* limit-cycle guard activations (both axes) */
} cs_loopsim_result;

/* The goal per cell: RMS ≤ CS_LOOPSIM_GOAL % of the width, never out of
 * view, phase 2 no worse than PI alone. What is asserted (bench_loop's exit status,
 * tests/control/loop.c): never out of view, RMS ≤ cs_loopsim_bound (the goal, or for a
 * cell not there yet the figure measured when the bound was set plus a margin) and
 * phase 2 ≤ PI alone + CS_LOOPSIM_PI_MARGIN. Blind cells are measured, not asserted. */
#define CS_LOOPSIM_GOAL 2.0
#define CS_LOOPSIM_PI_MARGIN 0.15
double cs_loopsim_bound (const cs_loopsim_cell *cell, int fps);

int cs_loopsim_n_cells (void);
const cs_loopsim_cell *cs_loopsim_cell_get (int i);
const cs_loopsim_cell *cs_loopsim_cell_find (const char *name);
void cs_loopsim_options_default (cs_loopsim_options *o);
/* 0 or −1 (bad cell spec: message on stderr). */
int cs_loopsim_run (const cs_loopsim_cell *cell, const cs_loopsim_options *o,
    cs_loopsim_result *r);

#endif
