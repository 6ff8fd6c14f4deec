/* colorservo — a simulated pan-tilt head: the plant the servo drives in tests, the
 * PTU simulator tool, the simulated camera and the loop benchmark (bench/loop).
 *
 * A family of head models, so a user can simulate a head like theirs. Per axis, with
 * θ the angle, θ̇ its rate, ω_cmd a velocity command and θ_sp a position setpoint:
 *
 *   CS_HEAD_SECOND_ORDER (default): a 2nd-order servo (natural frequency ω_n, ζ)
 *     θ̈ = ω_n² (θ_sp − θ) − 2 ζ ω_n θ̇            (position mode)
 *     θ̈ = 2 ζ ω_n (ω_cmd − θ̇)                     (velocity mode)
 *   CS_HEAD_FIRST_ORDER: a first-order lag τ (> 0)
 *     θ̇ → (θ_sp − θ)/τ                             (position mode)
 *     θ̈ = (ω_cmd − θ̇)/τ                            (velocity mode)
 *   CS_HEAD_INTEGRATOR: speed mode integrates the command at once, position mode is a
 *     first-order lag τ (≥ 0; 0 = slew at the top speed)
 *     θ̇ = ω_cmd                                     (velocity mode)
 *     θ̇ → (θ_sp − θ)/max(τ, 1 ms)                  (position mode)
 *
 * always with |θ̈| ≤ max_accel (max_accel = 0: no acceleration limit, the rate
 * changes within one sub-step), |θ̇| ≤ max_rate (per axis: pan and tilt top speeds
 * may differ) and min_angle ≤ θ ≤ max_angle, integrated with a fixed 1 ms sub-step.
 * Commands take effect `latency` seconds (the dead time) after they are given (a
 * bounded queue: when it is full the oldest pending command is dropped).
 *
 * Options of real heads:
 *   speed_table  CS_HEAD_TABLE_LINEAR: a velocity command is delivered as given;
 *                CS_HEAD_TABLE_PELCO: it is quantised to one of 64 speed codes
 *                c = round(63·|ω_cmd|/max_rate) and delivered as
 *                  ω = sign(ω_cmd)·max_rate·f·(1 + 3f)/4,   f = c/63
 *                (a non-linear table: a quarter of the linear gain near 0, 1.75× at
 *                full speed, the top speed unchanged).
 *   quantum      reported positions (cs_head_get_report) are multiples of quantum deg
 *                (an encoder's or stepper's resolution; 0 = exact).
 *   report_delay, report_jitter  a report is the pose of report_delay + U(0, jitter)
 *                seconds ago: the reply travels that long (seeded by `seed`).
 *   position_only  the head takes only absolute positions: velocity commands are
 *                refused (CS_ERR_STATE), as on servo-class heads (targetservo
 *                command=abs).
 *   step_rate    the pose moves in jumps, step_rate per second (0 = continuously):
 *                the model above runs as usual, and the pose the head shows and
 *                reports is its value at the last tick (k + step_phase)/step_rate,
 *                k ≥ 1: a velocity head emulated by setpoints (pantiltsink sends
 *                absolute positions at update-rate) on a head that jumps to each one
 *                (a digital PTZ such as ipycam's), or a stepper that moves once per
 *                control period.
 * Angles in degrees, rates deg/s, time in seconds.
 *
 * cs_head_config_parse reads all of this from one "key=value,key=value" string, the
 * format of colorservo-ptu-sim --head and pantiltsimsrc head-model (see there).
 */
#ifndef COLORSERVO_HEAD_H
#define COLORSERVO_HEAD_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  CS_HEAD_SECOND_ORDER = 0,
  CS_HEAD_FIRST_ORDER,
  CS_HEAD_INTEGRATOR,
} cs_head_dynamics;

typedef enum {
  CS_HEAD_TABLE_LINEAR = 0,
  CS_HEAD_TABLE_PELCO,
} cs_head_speed_table;

typedef struct {
  double wn;          /* natural frequency, rad/s (0 .. 1000; SECOND_ORDER) */
  double zeta;        /* damping ratio (0 .. 100; SECOND_ORDER) */
  double max_rate;    /* deg/s (0 .. 10⁴) */
  double max_accel;   /* deg/s² (0 .. 10⁷; 0 = no acceleration limit) */
  double min_angle;   /* deg (≥ −10⁴) */
  double max_angle;   /* deg (> min_angle, ≤ 10⁴) */
  double tau;         /* s, lag of FIRST_ORDER (> 0) and of INTEGRATOR's position mode
                         (≥ 0); 0 .. 10 */
} cs_head_axis_config;

typedef struct {
  cs_head_axis_config pan, tilt;
  double latency;     /* command latency (dead time), s (0 .. 1) */
  cs_head_dynamics dynamics;
  cs_head_speed_table speed_table;
  double quantum;     /* deg, resolution of reported positions, 0 .. 1 (0 = exact) */
  double report_delay;   /* s, age of a report's pose, ≥ 0 */
  double report_jitter;  /* s, plus U(0, jitter); delay + jitter ≤ 0.5 */
  bool position_only; /* velocity commands refused */
  double step_rate;   /* Hz, 0 .. 1000: the pose jumps at this rate (0 = continuous) */
  double step_phase;  /* [0, 1): the ticks' offset, in periods */
  uint32_t seed;      /* jitter sequence (any value; 0 is taken as 1) */
} cs_head_config;

typedef enum { CS_AXIS_PAN = 0, CS_AXIS_TILT = 1 } cs_axis;

typedef struct {
  double pan, tilt;            /* current angles, deg */
  double pan_rate, tilt_rate;  /* current rates, deg/s */
  double time;                 /* simulated time, s */
  bool moving;                 /* true while either axis is still moving */
} cs_head_pose;

typedef struct cs_head cs_head;

/* Defaults: a hobby/PTU-class head: SECOND_ORDER, ω_n = 12 rad/s, ζ = 0.8, 120 deg/s,
 * 600 deg/s², τ = 0.08 s (unused by SECOND_ORDER), pan ±170°, tilt −60…+60°, 40 ms
 * latency, linear speeds, exact immediate reports, velocity commands taken. */
void cs_head_config_default (cs_head_config *cfg);
/* CS_OK or CS_ERR_ARG for any value out of the ranges above. */
cs_status cs_head_config_validate (const cs_head_config *cfg);

/* Applies a head-model description to *cfg (which keeps every value the string does
 * not set), then validates it. `spec`: comma-separated key=value pairs, spaces
 * allowed around them; NULL or "" changes nothing. Keys (rates deg/s, times s,
 * angles deg):
 *   dynamics=second-order|first-order|integrator   (also model=)
 *   wn=, zeta=, tau=, rate=, accel=, min=, max=     both axes
 *   pan-wn=, pan-zeta=, pan-tau=, pan-rate=, pan-accel=, pan-min=, pan-max=, and the
 *   same with tilt-                                  one axis
 *   latency= (also dead-time=), table=linear|pelco, quantum=, report-delay=,
 *   jitter=, position-only=0|1 (also command=abs|vel), steps= (step_rate, Hz),
 *   steps-phase=, seed=
 * accel=0 (or accel=off) removes the acceleration limit. Returns CS_OK, CS_ERR_ARG
 * for NULL cfg, CS_ERR_FORMAT for an unknown key, a malformed pair or value, or a
 * result out of range; *cfg is then unchanged and, when err is not NULL, err
 * (errlen bytes) receives a one-line reason naming the pair. */
cs_status cs_head_config_parse (cs_head_config *cfg, const char *spec, char *err,
    size_t errlen);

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
/* Velocity command, deg/s (clamped to max_rate; through the speed table).
 * CS_ERR_STATE on a position_only head (nothing queued). */
cs_status cs_head_move (cs_head *h, double pan_rate, double tilt_rate);
/* Stop: velocity 0 on both axes (on a position_only head: a goto to the current
 * pose). */
cs_status cs_head_stop (cs_head *h);
/* Advance the simulation by dt seconds (0 < dt ≤ 10). */
cs_status cs_head_step (cs_head *h, double dt);
/* The true pose now (what the camera sees). */
cs_head_pose cs_head_get_pose (const cs_head *h);
/* What a position reply says now: the pose of report_delay + U(0, report_jitter)
 * seconds ago (as far back as simulated), angles rounded to multiples of quantum;
 * rates are those of that moment, time the time of that moment. Draws the jitter. */
cs_head_pose cs_head_get_report (cs_head *h);
const cs_head_config *cs_head_get_config (const cs_head *h);

#ifdef __cplusplus
}
#endif
#endif
