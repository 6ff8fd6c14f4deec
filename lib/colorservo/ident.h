/* colorservo — online plant identification per axis (paper section 3.3, eq. 23–34).
 *
 * Model (DESIGN.md reading of eq. 23–34): a 2nd-order ARX difference equation
 *
 *   y(k) = −a1·y(k−1) − a0·y(k−2) + c1·u(k−1) + c0·u(k−2)
 *
 * i.e. Y(z)/U(z) = (c1·z + c0) / (z² + a1·z + a0), whose controllable canonical form is
 *
 *   x(k+1) = [0 1; −a0 −a1]·x(k) + [0; 1]·u(k),   y(k) = [c0 c1]·x(k)   (eq. 23–24, 32–34)
 *
 * The parameters are the tap weights of a 4-tap normalised LMS filter (lms.h)
 *   w = [−a1, −a0, c1, c0]ᵀ                                            (eq. 27)
 * with regressor φ(k) = [y(k−1), y(k−2), u(k−1), u(k−2)]ᵀ and desired output y(k)
 * (eq. 28–31: predict ŷ = wᵀφ, e = y − ŷ, w ← w + μ/(δ+φᵀφ)·φ·e).
 *
 * Disturbance. In the servo, y is the target's angle off the optical axis and the
 * target's own motion adds a term to the equation that the ARX model does not contain
 * (the disturbance n of the paper's Fig. 11): for a target turning at ω_t it is about
 * (a1 + 2·a0)·ω_t·T per step, slowly varying. Two remedies, both options:
 *  - bias (default on): a 5th tap with constant regressor 1 (units of y) estimates
 *    that offset b̂ alongside â, ĉ, so it does not bias them:
 *      y(k) = −a1·y(k−1) − a0·y(k−2) + c1·u(k−1) + c0·u(k−2) + b;
 *  - differenced (default off): regress first differences Δy(k) on Δy, Δu (same
 *    parameters, the model being linear), which removes a constant offset; it
 *    amplifies noise and unmodelled delay, so it measured worse on the simulated head
 *    (NPE ≈ 0.15 vs 0.003 with the bias tap, open-loop PRBS, 0.3 px noise).
 * A known ARX plant without disturbance converges to the same parameters either way
 * (b̂ → 0).
 *
 * Convergence criterion. With λ = 1 − 1/window, exponentially windowed energies
 *   E_e ← λ·E_e + (1−λ)·e²,  E_d ← λ·E_d + (1−λ)·d²   (d = desired output, Δy or y)
 * give the normalised prediction error NPE = E_e / (E_d + noise_floor²). The model is
 * declared CONVERGED after at least `window` updates when, for `hold` consecutive
 * updates, NPE < converge_npe AND the relative parameter drift
 * ‖w − w̄‖ / (‖w̄‖ + 1e-9) < converge_drift (w̄ = the same exponential average of w)
 * AND the model is sane: finite, |a_i|, |c_i| ≤ param_bound, both poles inside
 * |z| ≤ pole_bound, and a usable gain |c1| + |c0| ≥ min_gain.
 *
 * Divergence criterion. A CONVERGED model becomes DIVERGED when NPE > diverge_npe for
 * `hold` consecutive updates, or at once when it stops being sane; a non-finite or
 * out-of-bound weight vector is reset to zero (re-identify from scratch). A DIVERGED
 * (or LEARNING) model becomes CONVERGED again under the convergence criterion.
 */
#ifndef COLORSERVO_IDENT_H
#define COLORSERVO_IDENT_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The identified ARX parameters (eq. 23–24 / 27). */
typedef struct {
  double a1, a0;   /* denominator z² + a1·z + a0 */
  double c1, c0;   /* numerator c1·z + c0 */
} cs_arx;

typedef enum {
  CS_IDENT_LEARNING = 0,   /* not (yet) converged */
  CS_IDENT_CONVERGED = 1,  /* convergence criterion met; model usable for control */
  CS_IDENT_DIVERGED = 2,   /* was converged, then failed the divergence criterion */
} cs_ident_state;

typedef struct {
  double mu;              /* NLMS step, 0 < μ < 2 (default 0.5) */
  double delta;           /* NLMS regulariser > 0 (default 1e-4) */
  bool differenced;       /* identify on first differences (default false) */
  bool bias;              /* add a constant regressor (5th tap) absorbing a slowly
                             varying offset of the equation (default true) */
  int window;             /* NPE / drift window, updates, 2..10000 (default 30) */
  int hold;               /* consecutive updates for both criteria, 1..10000 (default 15) */
  double converge_npe;    /* (0, 10] (default 0.25) */
  double converge_drift;  /* (0, 10] (default 0.1) */
  double diverge_npe;     /* > converge_npe (default 1.0: worse than predicting 0) */
  double noise_floor;     /* ≥ 0, units of y (default 0.01) */
  double param_bound;     /* > 0 (default 10) */
  double pole_bound;      /* > 0 (default 1.05) */
  double min_gain;        /* ≥ 0 (default 1e-3) */
  double input_scale;     /* > 0: u enters the regressor as s·u and the taps hold c/s,
                             so the input taps adapt as fast as the output ones when u
                             is smaller than y (conditioning of the NLMS; default 1) */
  const cs_arx *initial;  /* NULL = start from zero (default) */
} cs_ident_config;

typedef struct cs_ident cs_ident;

void cs_ident_config_default (cs_ident_config *cfg);
/* CS_OK or CS_ERR_ARG (NULL cfg, any value out of the ranges above, non-finite). */
cs_status cs_ident_config_validate (const cs_ident_config *cfg);

/* Creates an identifier; *out owned by the caller. CS_ERR_ARG, CS_ERR_NOMEM. */
cs_status cs_ident_create (const cs_ident_config *cfg, cs_ident **out);
void cs_ident_destroy (cs_ident *id);
/* Parameters back to the initial ones, history and statistics cleared, LEARNING. */
void cs_ident_reset (cs_ident *id);

/* One sample: y = y(k), the plant output now; u_prev = u(k−1), the input applied
 * since the previous sample. The first 2 (3 when differenced) samples after create,
 * reset or a gap only fill the history. Non-finite y or u_prev → CS_ERR_NUMERIC and the
 * history is cleared (as cs_ident_gap). *err (may be NULL) receives the a-priori
 * prediction error of this update (0 while filling). */
cs_status cs_ident_update (cs_ident *id, double y, double u_prev, double *err);

/* Re-references the output: adds dy to the stored output history (the next samples
 * are expected dy higher too), to keep an unbounded output (e.g. an axis angle) near
 * zero. Exact with the bias tap (b̂ takes (1 + â1 + â0)·dy, so every prediction moves
 * by dy) and in the differenced form; without either only for an exactly integrating
 * estimate (1 + â1 + â0 = 0), the equation moving by (1 + â1 + â0)·dy otherwise.
 * (servo.c re-references with a gap instead: see servo.h, "Identification output
 * re-referencing".) */
void cs_ident_shift (cs_ident *id, double dy);

/* A missing sample (target lost): clears the history, keeps the parameters. */
void cs_ident_gap (cs_ident *id);

/* The bias tap b̂ (0 when the option is off). */
double cs_ident_bias (const cs_ident *id);

/* One-step-ahead prediction ŷ(k+1) from the current history given u(k) (y units);
 * CS_ERR_NODATA while the history is not full. */
cs_status cs_ident_predict (const cs_ident *id, double u_now, double *y_next);

void cs_ident_get (const cs_ident *id, cs_arx *out);
cs_ident_state cs_ident_get_state (const cs_ident *id);
/* Current windowed normalised prediction error (see above); 1 before any update. */
double cs_ident_npe (const cs_ident *id);
/* Updates performed since create/reset. */
long cs_ident_updates (const cs_ident *id);

/* Sanity of an ARX model as used by the criteria (finite, bounded, poles, gain). */
bool cs_arx_sane (const cs_arx *m, double param_bound, double pole_bound, double min_gain);

/* Ramp gain of model m over `horizon` samples: y(horizon)/horizon for the unit step
 * u(k) = 1 (k ≥ 0) from rest, i.e. the mean output change per sample per unit input
 * (eq. 23–24 run forward). For an integrating plant whose input is the commanded
 * motion per sample it is the share of the commanded motion the model delivers (1 for
 * an ideal actuator, less by the lag over the horizon); its sign is the actuator's.
 * Unlike the DC gain (c1 + c0)/(1 + a1 + a0) it is finite and keeps its sign for the
 * near-integrating estimates of a head (pole estimates just above or below 1).
 * NAN for NULL, horizon < 1, or non-finite parameters or response. */
double cs_arx_ramp_gain (const cs_arx *m, int horizon);

#ifdef __cplusplus
}
#endif
#endif
