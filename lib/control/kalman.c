/* colorservo — small time-variant Kalman current observer; see colorservo/kalman.h. */
#include "colorservo/kalman.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define N CS_KALMAN_MAX_N

struct cs_kalman {
  int n;
  double A[N * N], B[N], C[N], Q[N * N], R;
  double x[N], P[N * N];
  double x0[N], P0[N * N];
};

static bool
cov_ok (const double *M, int n)
{
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      const double v = M[i * n + j];
      if (!isfinite (v))
        return false;
      if (i == j && v < 0)
        return false;
      if (fabs (v - M[j * n + i]) > 1e-9 * (1.0 + fabs (v)))
        return false;
    }
  return true;
}

cs_status
cs_kalman_create (const cs_kalman_config *cfg, cs_kalman **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!cfg || cfg->n < 1 || cfg->n > N || !cfg->Q || !cov_ok (cfg->Q, cfg->n) ||
      !isfinite (cfg->R) || cfg->R <= 0 || (cfg->P0 && !cov_ok (cfg->P0, cfg->n)))
    return CS_ERR_ARG;
  const int n = cfg->n;
  if (cfg->x0)
    for (int i = 0; i < n; i++)
      if (!isfinite (cfg->x0[i]))
        return CS_ERR_ARG;
  cs_kalman *kf = calloc (1, sizeof *kf);
  if (!kf)
    return CS_ERR_NOMEM;
  kf->n = n;
  memcpy (kf->Q, cfg->Q, sizeof (double) * n * n);
  kf->R = cfg->R;
  if (cfg->x0)
    memcpy (kf->x0, cfg->x0, sizeof (double) * n);
  if (cfg->P0)
    memcpy (kf->P0, cfg->P0, sizeof (double) * n * n);
  else
    for (int i = 0; i < n; i++)
      kf->P0[i * n + i] = 1e3;
  for (int i = 0; i < n; i++)          /* identity model until set */
    kf->A[i * n + i] = 1.0;
  kf->C[0] = 1.0;
  cs_kalman_reset (kf);
  *out = kf;
  return CS_OK;
}

void
cs_kalman_destroy (cs_kalman *kf)
{
  free (kf);
}

void
cs_kalman_reset (cs_kalman *kf)
{
  if (!kf)
    return;
  memcpy (kf->x, kf->x0, sizeof kf->x);
  memcpy (kf->P, kf->P0, sizeof kf->P);
}

cs_status
cs_kalman_set_model (cs_kalman *kf, const double *A, const double *B, const double *C)
{
  if (!kf || !A || !B || !C)
    return CS_ERR_ARG;
  const int n = kf->n;
  for (int i = 0; i < n * n; i++)
    if (!isfinite (A[i]))
      return CS_ERR_ARG;
  for (int i = 0; i < n; i++)
    if (!isfinite (B[i]) || !isfinite (C[i]))
      return CS_ERR_ARG;
  memcpy (kf->A, A, sizeof (double) * n * n);
  memcpy (kf->B, B, sizeof (double) * n);
  memcpy (kf->C, C, sizeof (double) * n);
  return CS_OK;
}

cs_status
cs_kalman_set_noise (cs_kalman *kf, const double *Q, double R)
{
  if (!kf || !Q || !cov_ok (Q, kf->n) || !isfinite (R) || R <= 0)
    return CS_ERR_ARG;
  memcpy (kf->Q, Q, sizeof (double) * kf->n * kf->n);
  kf->R = R;
  return CS_OK;
}

static bool
all_finite (const double *v, int n)
{
  for (int i = 0; i < n; i++)
    if (!isfinite (v[i]))
      return false;
  return true;
}

cs_status
cs_kalman_predict (cs_kalman *kf, double u)
{
  if (!kf)
    return CS_ERR_ARG;
  if (!isfinite (u))
    return CS_ERR_NUMERIC;
  const int n = kf->n;
  double x[N] = {0}, AP[N * N] = {0}, P[N * N] = {0};
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++)
      x[i] += kf->A[i * n + j] * kf->x[j];
    x[i] += kf->B[i] * u;                               /* x̄ = A x̂ + B u  (eq. 35) */
  }
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      for (int l = 0; l < n; l++)
        AP[i * n + j] += kf->A[i * n + l] * kf->P[l * n + j];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      for (int l = 0; l < n; l++)
        P[i * n + j] += AP[i * n + l] * kf->A[j * n + l];
      P[i * n + j] += kf->Q[i * n + j];                 /* P̄ = A P Aᵀ + Q */
    }
  if (!all_finite (x, n) || !all_finite (P, n * n)) {
    cs_kalman_reset (kf);
    return CS_ERR_NUMERIC;
  }
  memcpy (kf->x, x, sizeof (double) * n);
  memcpy (kf->P, P, sizeof (double) * n * n);
  return CS_OK;
}

cs_status
cs_kalman_correct (cs_kalman *kf, double y, double *innovation)
{
  if (!kf)
    return CS_ERR_ARG;
  if (!isfinite (y))
    return CS_ERR_NUMERIC;
  const int n = kf->n;
  double PC[N] = {0}, S = kf->R, yhat = 0.0;
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++)
      PC[i] += kf->P[i * n + j] * kf->C[j];
    yhat += kf->C[i] * kf->x[i];
  }
  for (int i = 0; i < n; i++)
    S += kf->C[i] * PC[i];                              /* S = C P̄ Cᵀ + R (eq. 36) */
  if (!isfinite (S) || S <= 0)
    return CS_ERR_NUMERIC;
  const double nu = y - yhat;
  double L[N];
  for (int i = 0; i < n; i++) {
    L[i] = PC[i] / S;
    kf->x[i] += L[i] * nu;
  }
  /* Joseph form: P = (I − L C) P̄ (I − L C)ᵀ + L R Lᵀ */
  double IKC[N * N], T1[N * N] = {0}, P[N * N] = {0};
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      IKC[i * n + j] = (i == j ? 1.0 : 0.0) - L[i] * kf->C[j];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      for (int l = 0; l < n; l++)
        T1[i * n + j] += IKC[i * n + l] * kf->P[l * n + j];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      for (int l = 0; l < n; l++)
        P[i * n + j] += T1[i * n + l] * IKC[j * n + l];
      P[i * n + j] += L[i] * kf->R * L[j];
    }
  for (int i = 0; i < n; i++)           /* keep it exactly symmetric */
    for (int j = i + 1; j < n; j++)
      P[i * n + j] = P[j * n + i] = 0.5 * (P[i * n + j] + P[j * n + i]);
  if (!all_finite (kf->x, n) || !all_finite (P, n * n)) {
    cs_kalman_reset (kf);
    return CS_ERR_NUMERIC;
  }
  memcpy (kf->P, P, sizeof (double) * n * n);
  if (innovation)
    *innovation = nu;
  return CS_OK;
}

cs_status
cs_kalman_step (cs_kalman *kf, double u_prev, double y, double *innovation)
{
  cs_status st = cs_kalman_predict (kf, u_prev);
  if (st != CS_OK)
    return st;
  return cs_kalman_correct (kf, y, innovation);
}

void
cs_kalman_set_state (cs_kalman *kf, const double *x)
{
  if (kf && x && all_finite (x, kf->n))
    memcpy (kf->x, x, sizeof (double) * kf->n);
}

const double *
cs_kalman_state (const cs_kalman *kf)
{
  return kf->x;
}

const double *
cs_kalman_covariance (const cs_kalman *kf)
{
  return kf->P;
}

double
cs_kalman_output (const cs_kalman *kf)
{
  double y = 0.0;
  for (int i = 0; i < kf->n; i++)
    y += kf->C[i] * kf->x[i];
  return y;
}

int
cs_kalman_dim (const cs_kalman *kf)
{
  return kf->n;
}
