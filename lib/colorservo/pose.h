/* colorservo — the head pose of one axis from timestamped position reports, for the
 * servo (servo.h) and the localisation (locate.h).
 *
 * A head answers position queries at its own pace: replies come at 2–30 Hz, late by a
 * link delay, jittered, sometimes several in one read (batched, one arrival time),
 * quantised by the encoder. The servo needs the pose at the moment of a frame. Per
 * axis, with reports (t_i, a_i) (arrival time, angle) and the commands given:
 *
 *   newest report   (t_r, a_r): the latest arrival time; several reports with the same
 *                   arrival time are one batch and the last of them is the newest;
 *   rate            ω̂ = the Theil–Sen slope (median of the pairwise slopes
 *                   (a_j − a_i)/(t_j − t_i)) of the reports with t_i ∈ [t_r − window,
 *                   t_r], pairs closer than min_dt left out (a batch has no time
 *                   spread), |ω̂| ≤ max_rate (the head's top speed); robust to a
 *                   minority of late or batched reports. With fewer than three
 *                   reports in the window (or no usable pair) ω̂ = the rate commanded
 *                   at t_r (velocity commands), else 0;
 *   extrapolation   over h = min(t − t_r, max_age) (t < t_r: h = 0),
 *                     â(t) = a_r + clamp(ω̂·h, D_lo, D_hi)
 *                   where [D_lo, D_hi] is what the commands could have done:
 *                     velocity commands r_j in effect during [t_r − window, t]:
 *                       D ∈ [h·min_j r_j, h·max_j r_j] (the head moves between the
 *                       rates it was told, as a lagging or rate-limited head does);
 *                     position commands s_j: D between 0 and each s_j − a_r (the head
 *                       does not pass its setpoints), and |D| ≤ h·max_rate;
 *                     no command known: |D| ≤ h·max_rate.
 *   validity        valid while a report exists and t − t_r ≤ max_age; beyond that the
 *                   estimate is the newest report itself and valid = false.
 * Position heads (the latest command a setpoint, position_lag > 0): the extrapolation
 *   is a model of the head instead of the fitted rate: from a_r at t_r the head closes
 *   on each setpoint, in effect L seconds after it was given, as a first-order lag τ
 *   (at most max_rate), â(t) the model's angle at t (still clamped as above). (L, τ)
 *   is learned: every report predicted from the one before it under each candidate
 *   pair, L ∈ {0, 0.04, …, 0.24} s × τ ∈ 0.02·1.4^i s (i = 0 … 11, up to 0.81 s), the
 *   pair with the least exponentially weighted (0.95) squared error is used, after
 *   5 reports; before that (0, position_lag).
 * Velocity heads (the latest command a rate, rate_model): the same for the rate: from
 *   a_r moving at ω̂, the head's rate closes on g × each rate command (in effect L s
 *   after it was given, at most max_rate) as a first-order lag τ (τ = 0: at once),
 *   â(t) the integral. Candidates L ∈ {0, 0.04, …, 0.24} s × τ ∈ {0, 0.02, 0.04, 0.08,
 *   0.12, 0.16, 0.24, 0.32} s × g ∈ {0.25, 0.35, 0.5, 0.7, 1, 1.4, 2}, scored like the
 *   position model; g is what the commands' rates miss of the head's (a speed table
 *   or a top speed other than the caller's model: between 2 Hz replies a Pelco head
 *   at half the rate it was told was extrapolated at the told one). The fitted-rate
 *   extrapolation (ω̂·h) is scored too, and used while it predicts the reports at
 *   least as well as the best model (a head that does not follow its rate commands).
 * Errors bound: for a head that follows its commands within its top speed, |â − a| ≤
 * |a_r − a(t_r)| + h·(spread of the commanded rates) — with reports every frame and
 * a steady command, a few quantisation steps; the unit tests
 * (tests/control/pose.c) check it below max_rate × one frame period for batched,
 * jittered and sparse (2 Hz) replies.
 *
 * Times in seconds on any one monotonic clock (the same for reports, commands and
 * queries), angles degrees, rates deg/s.
 */
#ifndef COLORSERVO_POSE_H
#define COLORSERVO_POSE_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_POSE_MAX_REPORTS 64   /* reports kept (the fit uses those in the window) */
#define CS_POSE_MAX_COMMANDS 64  /* commands kept */

typedef struct {
  double max_rate;      /* deg/s, > 0: the axis' top speed (bounds ω̂ and D) */
  double window;        /* s, (0, 5]: span of the rate fit (default 0.5) */
  double max_age;       /* s, (0, 10]: a newest report older than this is no estimate
                           (default 0.5) */
  double min_dt;        /* s, [0, 0.1]: report pairs closer than this give no slope
                           (default 0.004) */
  double position_lag;  /* s, [0, 10]: with position commands, the lag assumed until one
                           is learned (see "Position heads"; default 0.1; 0 = no model:
                           the fitted rate, as for rate commands) */
  bool rate_model;      /* with rate commands, learn a head model too (see "Velocity
                           heads"; default true) */
} cs_pose_config;

typedef struct {
  double angle;         /* deg, â(t) */
  double rate;          /* deg/s, ω̂ (clamped as the extrapolation) */
  double age;           /* s, t − t_r (0 without reports) */
  double report;        /* deg, a_r */
  bool valid;           /* a report exists and age ≤ max_age */
  int fresh;            /* reports received since the previous cs_pose_get */
} cs_pose_estimate;

typedef struct cs_pose cs_pose;

/* Defaults above, max_rate 120. */
void cs_pose_config_default (cs_pose_config *cfg);
/* CS_OK or CS_ERR_ARG (NULL, out of range, non-finite). */
cs_status cs_pose_config_validate (const cs_pose_config *cfg);
/* *out owned by the caller (cs_pose_destroy). CS_ERR_ARG, CS_ERR_NOMEM. */
cs_status cs_pose_create (const cs_pose_config *cfg, cs_pose **out);
void cs_pose_destroy (cs_pose *p);
/* Replaces the top speed (> 0, finite; else CS_ERR_ARG and no change), keeping the
 * reports and commands. */
cs_status cs_pose_set_max_rate (cs_pose *p, double max_rate);
/* Forget every report and command. */
void cs_pose_reset (cs_pose *p);
/* A position report received at time t. A report earlier than the newest one is
 * ignored (CS_ERR_STATE); one at the same time replaces it (a batch). CS_ERR_NUMERIC
 * for non-finite input, CS_ERR_ARG for NULL. */
cs_status cs_pose_report (cs_pose *p, double t, double angle);
/* The velocity command (deg/s) given at time t, in effect from then on. */
cs_status cs_pose_command_rate (cs_pose *p, double t, double rate);
/* The position command (setpoint, deg) given at time t. */
cs_status cs_pose_command_position (cs_pose *p, double t, double setpoint);
/* The dead time and lag in use for position heads, s (see "Position heads"; either
 * pointer may be NULL; 0, 0 for NULL p). */
void cs_pose_get_lag (const cs_pose *p, double *dead, double *tau);
/* The estimate at time t into *out (see above; not NULL). CS_ERR_ARG for NULL,
 * CS_ERR_NUMERIC for a non-finite t (*out: the newest report, valid = false). */
cs_status cs_pose_get (cs_pose *p, double t, cs_pose_estimate *out);

#ifdef __cplusplus
}
#endif
#endif
