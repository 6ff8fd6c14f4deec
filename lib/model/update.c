/* lib/model/update.c — model validation and the online update (section 2.2.3, eq. 13). */
#include <math.h>
#include <string.h>

#include "model-internal.h"

static bool
finite_nonneg (double v)
{
  return isfinite (v) && v >= 0.0;
}

/* A 2×2 symmetric positive-definite test with a relative symmetry tolerance. */
static bool
spd2 (const double c[2][2])
{
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++)
      if (!isfinite (c[i][j]))
        return false;
  double scale = fabs (c[0][0]) + fabs (c[1][1]);
  if (fabs (c[0][1] - c[1][0]) > 1e-9 * scale)
    return false;
  if (!(c[0][0] > 0.0) || !(c[1][1] > 0.0))
    return false;
  return c[0][0] * c[1][1] - c[0][1] * c[1][0] > 0.0;
}

static bool
colour_ok (const double h[3])
{
  for (int c = 0; c < 3; c++)
    if (!isfinite (h[c]) || h[c] < -1e-9 || h[c] > 1.0 + 1e-9)
      return false;
  return fabs (h[0] + h[1] + h[2] - 1.0) <= 1e-6;
}

cs_status
cs_model_validate (const cs_model *m)
{
  if (!m)
    return CS_ERR_ARG;
  if (m->version < 1 || m->version > CS_MODEL_VERSION)
    return CS_ERR_ARG;
  {
    const double *e = m->illum;
    bool zero = e[0] == 0 && e[1] == 0 && e[2] == 0;
    if (!zero && !(isfinite (e[0]) && isfinite (e[1]) && isfinite (e[2]) && e[0] > 0
            && e[1] > 0 && e[2] > 0))
      return CS_ERR_ARG;
  }
  if (!(m->noise_sigma >= 0 && m->noise_sigma <= CS_MODEL_MAX_NOISE_SIGMA))
    return CS_ERR_ARG;
  if (!(m->noise_exponent >= 0 && m->noise_exponent <= CS_MODEL_MAX_NOISE_EXPONENT))
    return CS_ERR_ARG;
  if (m->n_e < 1 || m->n_e > CS_MODEL_MAX_NE)
    return CS_ERR_ARG;
  if (m->n_conditions < 1 || m->n_conditions > CS_MODEL_MAX_CONDITIONS)
    return CS_ERR_ARG;
  if (m->n_loglik < 0 || m->n_loglik > CS_MODEL_MAX_CONDITIONS)
    return CS_ERR_ARG;
  if (m->n_frames < 0 || m->n_pixels < 0)
    return CS_ERR_ARG;
  double wsum = 0;
  for (int n = 0; n < m->n_conditions; n++) {
    const cs_condition *c = &m->cond[n];
    for (int e = 0; e < m->n_e; e++)
      if (!isfinite (c->q_e[e]))
        return CS_ERR_ARG;
    if (!colour_ok (c->h_n) || !spd2 (c->cov))
      return CS_ERR_ARG;
    if (!finite_nonneg (c->chroma_mean) || !finite_nonneg (c->chroma_var))
      return CS_ERR_ARG;
    if (!finite_nonneg (c->weight) || !finite_nonneg (c->usage))
      return CS_ERR_ARG;
    wsum += c->weight;
  }
  if (fabs (wsum - 1.0) > 1e-9)
    return CS_ERR_ARG;
  for (int e = 0; e < m->n_e; e++) {
    if (!finite_nonneg (m->singular_values[e]))
      return CS_ERR_ARG;
    for (int c = 0; c < 3; c++)
      if (!isfinite (m->r_inv[c][e]) || !isfinite (m->sigma_mean[e][c]))
        return CS_ERR_ARG;
  }
  for (int i = 0; i < m->n_loglik; i++)
    if (!isfinite (m->loglik[i]))
      return CS_ERR_ARG;
  if (!memchr (m->name, '\0', sizeof m->name))
    return CS_ERR_ARG;
  for (const char *p = m->name; *p; p++)
    if ((unsigned char) *p < 0x20 || *p == 0x7f)
      return CS_ERR_ARG;
  return CS_OK;
}

void
cs_update_config_default (cs_update_config *cfg)
{
  if (!cfg)
    return;
  memset (cfg, 0, sizeof *cfg);
  cfg->novelty_mahal = 9.0;
  cfg->plausibility = 0.08;
  cfg->cov_floor = 1e-4;
  cfg->max_shift = 0.35;
  cfg->min_chroma_ratio = 0.5;
  cfg->max_conditions = 10;
}

cs_status
cs_update_config_check (const cs_update_config *cfg)
{
  if (!cfg)
    return CS_ERR_ARG;
  if (!isfinite (cfg->novelty_mahal) || cfg->novelty_mahal <= 0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->plausibility) || cfg->plausibility <= 0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->cov_floor) || cfg->cov_floor < 0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->max_shift) || cfg->max_shift <= 0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->min_chroma_ratio) || cfg->min_chroma_ratio < 0
      || cfg->min_chroma_ratio > 1)
    return CS_ERR_ARG;
  if (cfg->max_conditions < 1 || cfg->max_conditions > CS_MODEL_MAX_CONDITIONS)
    return CS_ERR_ARG;
  return CS_OK;
}

/* d² = vᵀ A⁻¹ v for a 2×2 SPD A. */
static double
mahal2 (const double a[2][2], double v0, double v1)
{
  double det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
  return (a[1][1] * v0 * v0 - 2.0 * a[0][1] * v0 * v1 + a[0][0] * v1 * v1) / det;
}

cs_status
cs_model_update (cs_model *m, const cs_update_config *cfg, const double h_n[3],
    const double cov[2][2], double chroma_mean, double chroma_var, int *replaced)
{
  if (replaced)
    *replaced = -1;
  if (!m || !h_n || !cov || cs_model_validate (m) != CS_OK
      || cs_update_config_check (cfg) != CS_OK)
    return CS_ERR_ARG;
  if (!colour_ok (h_n) || !spd2 (cov) || !finite_nonneg (chroma_mean)
      || !finite_nonneg (chroma_var))
    return CS_ERR_ARG;

  const int N = m->n_conditions, ne = m->n_e;
  /* Novelty: Mahalanobis distance² to every known condition, (l1, l3) chart. */
  double dmin = INFINITY, shift = INFINITY, cmin = INFINITY;
  for (int n = 0; n < N; n++) {
    const cs_condition *c = &m->cond[n];
    double s[2][2] = {
      {c->cov[0][0] + cov[0][0], c->cov[0][1] + cov[0][1]},
      {c->cov[1][0] + cov[1][0], c->cov[1][1] + cov[1][1]},
    };
    double d0 = h_n[0] - c->h_n[0], d1 = h_n[2] - c->h_n[2];
    double d2 = mahal2 (s, d0, d1);
    if (d2 < dmin)
      dmin = d2;
    double e = sqrt (d0 * d0 + (h_n[1] - c->h_n[1]) * (h_n[1] - c->h_n[1]) + d1 * d1);
    if (e < shift)
      shift = e;
    if (c->chroma_mean < cmin)
      cmin = c->chroma_mean;
  }
  if (dmin <= cfg->novelty_mahal)
    return CS_OK; /* a known condition explains it: no update */

  /* Plausibility: eq. 13 gives q_e; it must reproduce h_n through σ̄ (eq. 6). */
  double q[CS_MODEL_MAX_NE];
  for (int e = 0; e < ne; e++)
    q[e] = h_n[0] * m->r_inv[0][e] + h_n[1] * m->r_inv[1][e] + h_n[2] * m->r_inv[2][e];
  double err2 = 0;
  for (int c = 0; c < 3; c++) {
    double r = 0;
    for (int e = 0; e < ne; e++)
      r += q[e] * m->sigma_mean[e][c];
    err2 += (r - h_n[c]) * (r - h_n[c]);
  }
  if (!(sqrt (err2) <= cfg->plausibility))
    return CS_OK;
  if (chroma_mean < cfg->min_chroma_ratio * cmin)
    return CS_OK; /* washed out / grey: not the target */
  if (shift > cfg->max_shift)
    return CS_OK; /* another material, not another light */

  /* Where: append while below max_conditions, else the least-used condition. */
  int idx;
  if (N < cfg->max_conditions && N < CS_MODEL_MAX_CONDITIONS) {
    idx = N;
  } else {
    idx = 0;
    for (int n = 1; n < N; n++) {
      const cs_condition *a = &m->cond[n], *b = &m->cond[idx];
      if (a->usage < b->usage || (a->usage == b->usage && a->weight < b->weight))
        idx = n;
    }
  }
  double wsum = 0, usum = 0;
  int others = 0;
  for (int n = 0; n < N; n++) {
    if (n == idx)
      continue;
    wsum += m->cond[n].weight;
    usum += m->cond[n].usage;
    others++;
  }
  cs_condition *c = &m->cond[idx];
  memset (c, 0, sizeof *c);
  for (int e = 0; e < ne; e++)
    c->q_e[e] = q[e];
  for (int k = 0; k < 3; k++)
    c->h_n[k] = h_n[k];
  c->cov[0][0] = cov[0][0] + cfg->cov_floor;
  c->cov[1][1] = cov[1][1] + cfg->cov_floor;
  c->cov[0][1] = c->cov[1][0] = 0.5 * (cov[0][1] + cov[1][0]);
  c->chroma_mean = chroma_mean;
  c->chroma_var = chroma_var;
  c->weight = others > 0 ? wsum / others : 1.0;
  c->usage = others > 0 ? usum / others : 0.0;
  c->learned = false;
  if (idx == N)
    m->n_conditions = N + 1;
  double s = 0;
  for (int n = 0; n < m->n_conditions; n++)
    s += m->cond[n].weight;
  if (!(s > 0))
    for (int n = 0; n < m->n_conditions; n++)
      m->cond[n].weight = 1.0 / m->n_conditions;
  else
    for (int n = 0; n < m->n_conditions; n++)
      m->cond[n].weight /= s;
  if (replaced)
    *replaced = idx;
  return CS_OK;
}
