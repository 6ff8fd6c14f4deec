/* colorservo — online estimate of an axis' loop delay (dead time from a command to its
 * first measured effect on the pose), for the servo's phase 1 (servo.h).
 *
 * Why this method. The servo sees, per frame k, the commanded motion u(k) (deg over the
 * next frame) and the measured pose p(k). The delay that matters is the whole
 * command → measured-pose path as the servo sees it (link, queueing, the head's own
 * dead time), so it is estimated from those two histories, not from timestamps (the
 * servo has none, and timestamps would miss the head's dead time). A plain
 * cross-correlation of u with the pose increments peaks late by the head's lag and is
 * broad when u is smooth (closed loop: the PI follows the target). Instead, one short
 * FIR model per candidate dead time d is fitted by least squares:
 *
 *   Δp(k) = b0·u(k−1−d) + b1·u(k−2−d) + b2·u(k−3−d) + e_d(k),   Δp(k) = p(k) − p(k−1)
 *
 * for d = 0 … max_delay (u(k−1) is the command applied over frame k−1 → k, so d is the
 * dead time in whole frames beyond that one sample; for the simulated head (head.h),
 * its `latency` in frames). Three taps hold the head's lag (a velocity-mode head's
 * first-order rate response spreads one command over ~3 frames), so a late candidate
 * cannot pass the lag off as dead time. Only commands are regressors: noise in the
 * measured pose (report jitter) does not bias the fit, as it did an ARX variant with
 * Δp(k−1) as a regressor (tried: 0.1° pose noise read a 1.2-frame head as 3 frames).
 * Each candidate's fit uses exponentially weighted sums (forgetting λ = 1 − 1/window)
 * of its 3×3 normal equations; its mean residual energy
 *   J_d = (S_yy − θ_dᵀ·S_xy) / Σλ   (θ_d = S_xx⁻¹·S_xy)
 * is compared over d:
 *   estimate   d̂ = argmin_d J_d, refined to a fraction of a frame by the parabola
 *              through J at d̂ − 1, d̂, d̂ + 1 (at most ±0.5). Measured on the simulated
 *              head in closed loop it reads up to ~0.5 frame late (the lag); open
 *              loop within ±0.3 frame for velocity commands, but 0.9–2.1 frames late
 *              for position commands (the position servo's slow start looks like dead
 *              time to 3 taps; tests/control/delay.c);
 *   confidence c = 1 − J_d̂ / min_{|d − d̂| ≥ 2} J_d ∈ [0, 1]: how much better the best
 *              dead time explains the pose than any 2 or more frames away (0 until
 *              window/3 samples, or when the commands carry too little motion:
 *              Σλ·u² < min_motion²·Σλ). Smooth commands explain any lag about equally
 *              well: c is then small.
 * A gap (pose not measured, identification gap) restarts the history, not the sums.
 */
#ifndef COLORSERVO_DELAY_H
#define COLORSERVO_DELAY_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_DELAY_MAX 30   /* largest max_delay, frames */

typedef struct {
  int max_delay;        /* candidates d = 0 … max_delay frames, 1..CS_DELAY_MAX (12) */
  int window;           /* forgetting window, samples, 10..10000 (default 90 = 3 s) */
  double min_motion;    /* deg per frame, ≥ 0: RMS command needed for a confidence (0.02) */
} cs_delay_config;

typedef struct cs_delay cs_delay;

void cs_delay_config_default (cs_delay_config *cfg);
/* CS_OK or CS_ERR_ARG (NULL, out of range, non-finite). */
cs_status cs_delay_config_validate (const cs_delay_config *cfg);
/* *out owned by the caller (cs_delay_destroy). CS_ERR_ARG, CS_ERR_NOMEM. */
cs_status cs_delay_create (const cs_delay_config *cfg, cs_delay **out);
void cs_delay_destroy (cs_delay *d);
/* Forget everything (estimate 0, confidence 0). */
void cs_delay_reset (cs_delay *d);
/* One frame: u_prev = the motion commanded at the previous frame (deg), pose = the
 * pose measured now (deg). CS_ERR_NUMERIC (and a gap) for non-finite input; CS_ERR_ARG
 * for NULL. */
cs_status cs_delay_update (cs_delay *d, double u_prev, double pose);
/* A frame whose pose is not a fresh measurement (e.g. a stale head report moved on by
 * its rate): u_prev enters the command history, no regression sample is taken and the
 * pose increments restart at the next update (the command history survives, unlike a
 * gap). CS_ERR_NUMERIC (and a gap) for non-finite u_prev; CS_ERR_ARG for NULL. */
cs_status cs_delay_push (cs_delay *d, double u_prev);
/* A missing sample: the next update only refills the history. */
void cs_delay_gap (cs_delay *d);
/* Current estimate d̂, frames (fractional, 0 … max_delay), and its confidence
 * (may be NULL), see above. 0 and confidence 0 for NULL. */
double cs_delay_estimate (const cs_delay *d, double *confidence);

#ifdef __cplusplus
}
#endif
#endif
