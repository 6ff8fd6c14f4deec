/* colorservo — LMS / normalised LMS adaptive FIR filter (paper eq. 25–31, 48–49).
 *
 * One filter of order M holds tap weights w(k) = [w_0 … w_{M-1}]^T (eq. 27/48).
 * Given an input (regressor) vector u(k) of length M:
 *
 *   y(k)   = w^T(k) · u(k)                         estimate      (eq. 29)
 *   e(k)   = d(k) − y(k)                           error         (eq. 25/30)
 *   w(k+1) = w(k) + μ · u(k) · e(k)                LMS update    (eq. 31)
 *   w(k+1) = w(k) + μ / (δ + u^T u) · u(k) · e(k)  normalised LMS (default)
 *
 * Used for plant identification (u = [d(k-1) d(k-2) u(k-1) u(k-2)], eq. 28) and for
 * the search-window predictor (u = tapped delay line of one signal, eq. 49).
 * The normalised step keeps the filter stable for any signal scale when 0 < μ < 2.
 */
#ifndef COLORSERVO_LMS_H
#define COLORSERVO_LMS_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int order;              /* M, number of taps, 1..64 */
  double mu;              /* step size μ; NLMS: 0 < μ < 2 */
  bool normalized;        /* true: NLMS (recommended), false: plain LMS */
  double delta;           /* NLMS regulariser δ > 0, avoids division by ~0 */
  double leak;            /* leakage 0 ≤ λ < 1: w ← (1−λ)·w before the update; 0 = none */
  const double *w0;       /* initial weights (order values) or NULL for zeros */
} cs_lms_config;

typedef struct cs_lms cs_lms;

/* Fills cfg with defaults for an order-M filter: NLMS, μ = 0.5, δ = 1e-6, no leak. */
void cs_lms_config_default (cs_lms_config *cfg, int order);

/* Creates a filter; CS_ERR_ARG on a bad order, μ ≤ 0, NaN, or NLMS μ ≥ 2. */
cs_status cs_lms_create (const cs_lms_config *cfg, cs_lms **out);
void cs_lms_destroy (cs_lms *f);
/* Weights back to w0 (or zeros). */
void cs_lms_reset (cs_lms *f);

int cs_lms_order (const cs_lms *f);

/* y = w^T u for an input vector u of cs_lms_order() values (eq. 29). */
double cs_lms_predict (const cs_lms *f, const double *u);

/* One adaptation step with input u and desired output d (eq. 30–31).
 * Returns the a-priori error e = d − w^T u through *err (may be NULL).
 * Non-finite u or d leave the weights unchanged and return CS_ERR_NUMERIC. */
cs_status cs_lms_update (cs_lms *f, const double *u, double d, double *err);

/* Current weights (cs_lms_order() values, owned by the filter). */
const double *cs_lms_weights (const cs_lms *f);
/* Overwrites the weights (order values). */
void cs_lms_set_weights (cs_lms *f, const double *w);

#ifdef __cplusplus
}
#endif
#endif
