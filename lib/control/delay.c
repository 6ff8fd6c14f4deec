/* colorservo — online loop-delay estimate; see colorservo/delay.h. */
#include "colorservo/delay.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NT 3
typedef struct {
  double sxx[NT][NT];
  double sxy[NT];
  double syy;         /* Σλ Δp(k)² */
  double w;           /* Σλ 1 */
} cand;

struct cs_delay {
  cs_delay_config cfg;
  double lam;
  double uh[CS_DELAY_MAX + NT];   /* uh[j] = u(k−1−j) */
  int nu;                        /* valid entries of uh since the last gap */
  double p_prev;
  bool have_p;
  double su, wu;                 /* Σλ u², Σλ 1 over the pushed commands */
  long samples;                  /* regression samples since reset */
  cand c[CS_DELAY_MAX + 1];
};

void
cs_delay_config_default (cs_delay_config *cfg)
{
  if (!cfg)
    return;
  cfg->max_delay = 12;
  cfg->window = 90;
  cfg->min_motion = 0.02;
}

cs_status
cs_delay_config_validate (const cs_delay_config *cfg)
{
  if (!cfg || cfg->max_delay < 1 || cfg->max_delay > CS_DELAY_MAX || cfg->window < 10 ||
      cfg->window > 10000 || !isfinite (cfg->min_motion) || cfg->min_motion < 0)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_delay_create (const cs_delay_config *cfg, cs_delay **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cs_delay_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_delay *d = calloc (1, sizeof *d);
  if (!d)
    return CS_ERR_NOMEM;
  d->cfg = *cfg;
  d->lam = 1.0 - 1.0 / cfg->window;
  cs_delay_reset (d);
  *out = d;
  return CS_OK;
}

void
cs_delay_destroy (cs_delay *d)
{
  free (d);
}

void
cs_delay_gap (cs_delay *d)
{
  if (!d)
    return;
  d->nu = 0;
  d->have_p = false;
}

void
cs_delay_reset (cs_delay *d)
{
  if (!d)
    return;
  const cs_delay_config cfg = d->cfg;
  const double lam = d->lam;
  memset (d, 0, sizeof *d);
  d->cfg = cfg;
  d->lam = lam;
}

/* Appends the command to the history and to the motion statistics (both calls). */
static void
push_command (cs_delay *d, double u_prev)
{
  const int D = d->cfg.max_delay;
  memmove (d->uh + 1, d->uh, (D + NT - 1) * sizeof d->uh[0]);
  d->uh[0] = u_prev;
  if (d->nu <= D + NT - 1)
    d->nu++;
  d->su = d->lam * d->su + u_prev * u_prev;
  d->wu = d->lam * d->wu + 1.0;
}

cs_status
cs_delay_update (cs_delay *d, double u_prev, double pose)
{
  if (!d)
    return CS_ERR_ARG;
  if (!isfinite (u_prev) || !isfinite (pose)) {
    cs_delay_gap (d);
    return CS_ERR_NUMERIC;
  }
  push_command (d, u_prev);
  if (d->have_p) {
    const double lam = d->lam, dp = pose - d->p_prev;
    bool any = false;
    for (int j = 0; j <= d->cfg.max_delay && j + NT - 1 < d->nu; j++) {
      cand *c = &d->c[j];
      for (int a = 0; a < NT; a++) {
        for (int b = 0; b < NT; b++)
          c->sxx[a][b] = lam * c->sxx[a][b] + d->uh[j + a] * d->uh[j + b];
        c->sxy[a] = lam * c->sxy[a] + d->uh[j + a] * dp;
      }
      c->syy = lam * c->syy + dp * dp;
      c->w = lam * c->w + 1.0;
      any = true;
    }
    if (any)
      d->samples++;
  }
  d->p_prev = pose;
  d->have_p = true;
  return CS_OK;
}

cs_status
cs_delay_push (cs_delay *d, double u_prev)
{
  if (!d)
    return CS_ERR_ARG;
  if (!isfinite (u_prev)) {
    cs_delay_gap (d);
    return CS_ERR_NUMERIC;
  }
  push_command (d, u_prev);
  d->have_p = false;
  return CS_OK;
}

/* Mean residual energy of candidate c (least squares, lightly regularised). */
static double
residual (const cand *c)
{
  if (c->w <= 0)
    return INFINITY;
  double A[NT][NT + 1];
  double tr = 0;
  for (int a = 0; a < NT; a++)
    tr += c->sxx[a][a];
  for (int a = 0; a < NT; a++) {
    for (int b = 0; b < NT; b++)
      A[a][b] = c->sxx[a][b] + (a == b ? 1e-6 * tr + 1e-12 * c->w : 0);
    A[a][NT] = c->sxy[a];
  }
  for (int a = 0; a < NT; a++) {
    if (!(A[a][a] > 0))
      return c->syy / c->w;
    for (int r = a + 1; r < NT; r++) {
      const double f = A[r][a] / A[a][a];
      for (int b = a; b <= NT; b++)
        A[r][b] -= f * A[a][b];
    }
  }
  double th[NT];
  for (int a = NT - 1; a >= 0; a--) {
    double v = A[a][NT];
    for (int b = a + 1; b < NT; b++)
      v -= A[a][b] * th[b];
    th[a] = v / A[a][a];
  }
  double j = c->syy;
  for (int a = 0; a < NT; a++)
    j -= th[a] * c->sxy[a];
  return fmax (j, 0.0) / c->w;
}

double
cs_delay_estimate (const cs_delay *d, double *confidence)
{
  if (confidence)
    *confidence = 0.0;
  if (!d)
    return 0.0;
  const int D = d->cfg.max_delay;
  double J[CS_DELAY_MAX + 1];
  int best = -1;
  for (int j = 0; j <= D; j++) {
    J[j] = d->c[j].w > 0 ? residual (&d->c[j]) : INFINITY;
    if (isfinite (J[j]) && (best < 0 || J[j] < J[best]))
      best = j;
  }
  if (best < 0)
    return 0.0;
  double est = best;
  if (best > 0 && best < D && isfinite (J[best - 1]) && isfinite (J[best + 1])) {
    const double den = J[best - 1] - 2 * J[best] + J[best + 1];
    if (den > 0)
      est += fmax (-0.5, fmin (0.5, 0.5 * (J[best - 1] - J[best + 1]) / den));
  }
  if (confidence && d->samples >= (d->cfg.window + 2) / 3 &&
      d->su >= d->cfg.min_motion * d->cfg.min_motion * d->wu) {
    double other = INFINITY;
    for (int j = 0; j <= D; j++)
      if (abs (j - best) >= 2 && J[j] < other)
        other = J[j];
    if (isfinite (other) && other > 0)
      *confidence = fmax (0.0, fmin (1.0, 1.0 - J[best] / other));
  }
  return est;
}
