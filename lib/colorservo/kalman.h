/* colorservo — time-variant Kalman filter used as a current observer (paper section
 * 3.4, eq. 35–36, Fig. 14), for small state dimensions (1..8) and a scalar output; also
 * the servo's speed-table map (servo.h, "Speed-table gain": 8 bins, A = I, C per sample).
 *
 * Model, re-set every step from the identification (time-variant A, B, C):
 *   x(k+1) = A(k+1,k)·x(k) + B(k+1,k)·u(k) + v1(k),   v1 ~ N(0, Q)       (eq. 35)
 *   y(k)   = C(k+1,k)·x(k) + v2(k),                    v2 ~ N(0, R)       (eq. 36)
 * Current observer: the estimate of x(k) uses y(k) of the same instant.
 *   predict:  x̄ = A·x̂ + B·u(k−1);       P̄ = A·P·Aᵀ + Q
 *   correct:  ν = y(k) − C·x̄;  S = C·P̄·Cᵀ + R;  L = P̄·Cᵀ / S
 *             x̂ = x̄ + L·ν;  P = (I − L·C)·P̄·(I − L·C)ᵀ + L·R·Lᵀ   (Joseph form)
 * Matrices are row-major double arrays: A n×n, B n×1, C 1×n, Q n×n, P n×n.
 */
#ifndef COLORSERVO_KALMAN_H
#define COLORSERVO_KALMAN_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_KALMAN_MAX_N 8

typedef struct {
  int n;                 /* state dimension, 1..CS_KALMAN_MAX_N */
  const double *Q;       /* process noise covariance n×n, symmetric PSD (required) */
  double R;              /* measurement noise variance, > 0 */
  const double *x0;      /* initial state (n values) or NULL for zeros */
  const double *P0;      /* initial covariance n×n or NULL for 1e3·I */
} cs_kalman_config;

typedef struct cs_kalman cs_kalman;

/* CS_ERR_ARG: NULL, bad n, non-finite / negative-diagonal / asymmetric Q or P0, R ≤ 0. */
cs_status cs_kalman_create (const cs_kalman_config *cfg, cs_kalman **out);
void cs_kalman_destroy (cs_kalman *kf);
/* State and covariance back to x0 / P0. */
void cs_kalman_reset (cs_kalman *kf);

/* Sets the time-variant model A (n×n), B (n×1), C (1×n) used from now on (eq. 35–36).
 * CS_ERR_ARG for NULL or non-finite entries (the old model is kept). */
cs_status cs_kalman_set_model (cs_kalman *kf, const double *A, const double *B,
    const double *C);
/* Replaces Q (n×n) and R; CS_ERR_ARG as for create. */
cs_status cs_kalman_set_noise (cs_kalman *kf, const double *Q, double R);

/* Time update with the input u applied since the last step. CS_ERR_NUMERIC for a
 * non-finite u or a numerical blow-up (the filter is then reset). */
cs_status cs_kalman_predict (cs_kalman *kf, double u);
/* Measurement update with y. CS_ERR_NUMERIC for non-finite y (nothing changes) or a
 * non-positive innovation variance. *innovation (may be NULL) gets ν. */
cs_status cs_kalman_correct (cs_kalman *kf, double y, double *innovation);
/* predict(u_prev) then correct(y): one current-observer step. */
cs_status cs_kalman_step (cs_kalman *kf, double u_prev, double y, double *innovation);

/* Overwrites the state (n values); covariance unchanged. */
void cs_kalman_set_state (cs_kalman *kf, const double *x);
/* Current estimate x̂ (n values, owned by the filter) and covariance P (n×n). */
const double *cs_kalman_state (const cs_kalman *kf);
const double *cs_kalman_covariance (const cs_kalman *kf);
/* C·x̂: the estimated output. */
double cs_kalman_output (const cs_kalman *kf);
int cs_kalman_dim (const cs_kalman *kf);

#ifdef __cplusplus
}
#endif
#endif
