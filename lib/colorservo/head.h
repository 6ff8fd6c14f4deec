/* colorservo — a simulated pan-tilt head: the plant the servo drives in tests, the
 * PTU simulator tool and the simulated camera.
 *
 * Each axis is a 2nd-order position servo (natural frequency ω_n, damping ζ),
 *
 *   θ̈ = ω_n² (θ_sp − θ) − 2 ζ ω_n θ̇            (position mode)
 *   θ̈ = 2 ζ ω_n (ω_cmd − θ̇)                     (velocity mode)
 *
 * with |θ̈| ≤ max_accel, |θ̇| ≤ max_rate and min_angle ≤ θ ≤ max_angle, integrated
 * with a fixed 1 ms sub-step. Commands take effect `latency` seconds after they are
 * given (a bounded queue: when it is full the oldest pending command is dropped).
 * Angles in degrees, rates deg/s, time in seconds.
 */
#ifndef COLORSERVO_HEAD_H
#define COLORSERVO_HEAD_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double wn;          /* natural frequency, rad/s (> 0) */
  double zeta;        /* damping ratio (> 0) */
  double max_rate;    /* deg/s (> 0) */
  double max_accel;   /* deg/s² (> 0) */
  double min_angle;   /* deg */
  double max_angle;   /* deg (> min_angle) */
} cs_head_axis_config;

typedef struct {
  cs_head_axis_config pan, tilt;
  double latency;     /* command latency, s (0 .. 1) */
} cs_head_config;

typedef enum { CS_AXIS_PAN = 0, CS_AXIS_TILT = 1 } cs_axis;

typedef struct {
  double pan, tilt;            /* current angles, deg */
  double pan_rate, tilt_rate;  /* current rates, deg/s */
  double time;                 /* simulated time, s */
  bool moving;                 /* true while either axis is still moving */
} cs_head_pose;

typedef struct cs_head cs_head;

/* Defaults: a hobby/PTU-class head: ω_n = 12 rad/s, ζ = 0.8, 120 deg/s, 600 deg/s²,
 * pan ±170°, tilt −60…+60°, 40 ms latency. */
void cs_head_config_default (cs_head_config *cfg);

cs_status cs_head_create (const cs_head_config *cfg, cs_head **out);
void cs_head_destroy (cs_head *h);
/* Back to pan = tilt = 0 at rest, time 0, no pending command. */
void cs_head_reset (cs_head *h);

/* Absolute position command (clamped to the limits). */
cs_status cs_head_goto (cs_head *h, double pan, double tilt);
/* Absolute position command with a slew limit for this move, deg/s per axis
 * (0 = the axis' max_rate; larger values are capped by max_rate). Negative or
 * non-finite rates: CS_ERR_ARG. */
cs_status cs_head_goto_rate (cs_head *h, double pan, double tilt, double pan_rate,
    double tilt_rate);
/* Velocity command, deg/s (clamped to max_rate). */
cs_status cs_head_move (cs_head *h, double pan_rate, double tilt_rate);
/* Stop: velocity 0 on both axes. */
cs_status cs_head_stop (cs_head *h);
/* Advance the simulation by dt seconds (0 < dt ≤ 10). */
cs_status cs_head_step (cs_head *h, double dt);
cs_head_pose cs_head_get_pose (const cs_head *h);
const cs_head_config *cs_head_get_config (const cs_head *h);

#ifdef __cplusplus
}
#endif
#endif
