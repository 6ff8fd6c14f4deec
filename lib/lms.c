/* colorservo — LMS / NLMS adaptive filter; see colorservo/lms.h for the equations. */
#include "colorservo/lms.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CS_LMS_MAX_ORDER 64

struct cs_lms {
  cs_lms_config cfg;
  double w[CS_LMS_MAX_ORDER];
  double w0[CS_LMS_MAX_ORDER];
};

void
cs_lms_config_default (cs_lms_config *cfg, int order)
{
  memset (cfg, 0, sizeof *cfg);
  cfg->order = order;
  cfg->mu = 0.5;
  cfg->normalized = true;
  cfg->delta = 1e-6;
  cfg->leak = 0.0;
  cfg->w0 = NULL;
}

cs_status
cs_lms_create (const cs_lms_config *cfg, cs_lms **out)
{
  if (!cfg || !out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cfg->order < 1 || cfg->order > CS_LMS_MAX_ORDER)
    return CS_ERR_ARG;
  if (!isfinite (cfg->mu) || cfg->mu <= 0.0)
    return CS_ERR_ARG;
  if (cfg->normalized && cfg->mu >= 2.0)
    return CS_ERR_ARG;
  if (cfg->normalized && (!isfinite (cfg->delta) || cfg->delta <= 0.0))
    return CS_ERR_ARG;
  if (!isfinite (cfg->leak) || cfg->leak < 0.0 || cfg->leak >= 1.0)
    return CS_ERR_ARG;
  if (cfg->w0)
    for (int i = 0; i < cfg->order; i++)
      if (!isfinite (cfg->w0[i]))
        return CS_ERR_ARG;

  cs_lms *f = calloc (1, sizeof *f);
  if (!f)
    return CS_ERR_NOMEM;
  f->cfg = *cfg;
  f->cfg.w0 = NULL;
  if (cfg->w0)
    memcpy (f->w0, cfg->w0, sizeof (double) * cfg->order);
  cs_lms_reset (f);
  *out = f;
  return CS_OK;
}

void
cs_lms_destroy (cs_lms *f)
{
  free (f);
}

void
cs_lms_reset (cs_lms *f)
{
  if (f)
    memcpy (f->w, f->w0, sizeof f->w);
}

int
cs_lms_order (const cs_lms *f)
{
  return f->cfg.order;
}

double
cs_lms_predict (const cs_lms *f, const double *u)
{
  double y = 0.0;
  for (int i = 0; i < f->cfg.order; i++)
    y += f->w[i] * u[i];
  return y;
}

cs_status
cs_lms_update (cs_lms *f, const double *u, double d, double *err)
{
  const int m = f->cfg.order;
  double energy = 0.0;

  if (!isfinite (d))
    return CS_ERR_NUMERIC;
  for (int i = 0; i < m; i++) {
    if (!isfinite (u[i]))
      return CS_ERR_NUMERIC;
    energy += u[i] * u[i];
  }

  const double e = d - cs_lms_predict (f, u);                  /* eq. 30 */
  const double step = f->cfg.normalized ? f->cfg.mu / (f->cfg.delta + energy)
                                        : f->cfg.mu;
  const double keep = 1.0 - f->cfg.leak;
  double next[CS_LMS_MAX_ORDER];
  for (int i = 0; i < m; i++) {
    next[i] = keep * f->w[i] + step * u[i] * e;                 /* eq. 31 */
    if (!isfinite (next[i]))
      return CS_ERR_NUMERIC;            /* plain LMS diverging: keep the old weights */
  }
  memcpy (f->w, next, sizeof (double) * m);
  if (err)
    *err = e;
  return CS_OK;
}

const double *
cs_lms_weights (const cs_lms *f)
{
  return f->w;
}

void
cs_lms_set_weights (cs_lms *f, const double *w)
{
  memcpy (f->w, w, sizeof (double) * f->cfg.order);
}
