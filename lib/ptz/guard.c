/* colorservo — soft-limit guard of a pan-tilt command stream; see colorservo/ptguard.h. */
#include "colorservo/ptguard.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  double pos0, t0;     /* p̂ at the last request or report */
  double cmd;          /* commanded target c */
  double rate;         /* r ≤ v_top */
} axis_est;

struct cs_ptguard {
  cs_ptguard_config cfg;
  axis_est ax[2];      /* pan, tilt */
  bool known;
  bool outstanding;
  double query_since;
};

void
cs_ptguard_config_default (cs_ptguard_config *cfg)
{
  if (!cfg)
    return;
  memset (cfg, 0, sizeof *cfg);
  cfg->pan_min = -170.0;
  cfg->pan_max = 170.0;
  cfg->tilt_min = -60.0;
  cfg->tilt_max = 60.0;
  cfg->pan_top_rate = cfg->tilt_top_rate = 60.0;
  cfg->reply_timeout = 3.0;
}

static bool
config_ok (const cs_ptguard_config *c)
{
  return c && isfinite (c->pan_min) && isfinite (c->pan_max) && c->pan_min <= c->pan_max &&
      isfinite (c->tilt_min) && isfinite (c->tilt_max) && c->tilt_min <= c->tilt_max &&
      isfinite (c->pan_top_rate) && c->pan_top_rate > 0 && isfinite (c->tilt_top_rate) &&
      c->tilt_top_rate > 0 && isfinite (c->reply_timeout) && c->reply_timeout >= 0;
}

static double
clampd (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

static double
lo_of (const cs_ptguard *g, int i)
{
  return i == 0 ? g->cfg.pan_min : g->cfg.tilt_min;
}

static double
hi_of (const cs_ptguard *g, int i)
{
  return i == 0 ? g->cfg.pan_max : g->cfg.tilt_max;
}

static double
top_of (const cs_ptguard *g, int i)
{
  return i == 0 ? g->cfg.pan_top_rate : g->cfg.tilt_top_rate;
}

/* p̂(t) = p̂(t₀) + clamp(c − p̂(t₀), ±r·(t − t₀)) */
static double
est_at (const axis_est *a, double t)
{
  double dt = t > a->t0 ? t - a->t0 : 0.0;
  double step = a->rate * dt;
  return a->pos0 + clampd (a->cmd - a->pos0, -step, step);
}

cs_status
cs_ptguard_create (const cs_ptguard_config *cfg, cs_ptguard **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!config_ok (cfg))
    return CS_ERR_ARG;
  cs_ptguard *g = calloc (1, sizeof *g);
  if (!g)
    return CS_ERR_NOMEM;
  g->cfg = *cfg;
  cs_ptguard_reset (g);
  *out = g;
  return CS_OK;
}

void
cs_ptguard_destroy (cs_ptguard *g)
{
  free (g);
}

void
cs_ptguard_reset (cs_ptguard *g)
{
  if (!g)
    return;
  for (int i = 0; i < 2; i++) {
    double home = clampd (0.0, lo_of (g, i), hi_of (g, i));
    g->ax[i] = (axis_est) {.pos0 = home,.t0 = 0.0,.cmd = home,.rate = top_of (g, i) };
  }
  g->known = false;
  g->outstanding = false;
  g->query_since = 0.0;
}

cs_status
cs_ptguard_configure (cs_ptguard *g, const cs_ptguard_config *cfg)
{
  if (!g || !config_ok (cfg))
    return CS_ERR_ARG;
  g->cfg = *cfg;
  for (int i = 0; i < 2; i++)
    if (g->ax[i].rate > top_of (g, i))
      g->ax[i].rate = top_of (g, i);
  return CS_OK;
}

/* Starts the dead-reckoned move of axis i at t towards cmd at rate. */
static void
command_axis (cs_ptguard *g, int i, double t, double cmd, double rate)
{
  axis_est *a = &g->ax[i];
  a->pos0 = est_at (a, t);
  a->t0 = t;
  a->cmd = cmd;
  a->rate = rate;
}

/* min(|r|, v_top), 0 → v_top */
static double
cap_rate (const cs_ptguard *g, int i, double r)
{
  r = fabs (r);
  return r <= 0.0 || r > top_of (g, i) ? top_of (g, i) : r;
}

cs_status
cs_ptguard_filter (cs_ptguard *g, double t, cs_ptz_request *req)
{
  if (!g || !req || !isfinite (t) || !isfinite (req->pan) || !isfinite (req->tilt) ||
      !isfinite (req->pan_rate) || !isfinite (req->tilt_rate))
    return CS_ERR_ARG;
  double p[2] = { req->pan, req->tilt }, r[2] = { req->pan_rate, req->tilt_rate };
  cs_ptz_request o = *req;
  switch (req->type) {
    case CS_PTZ_REQ_GOTO:
    case CS_PTZ_REQ_REL:
      for (int i = 0; i < 2; i++) {
        double c = req->type == CS_PTZ_REQ_REL ? g->ax[i].cmd + p[i] : p[i];
        p[i] = clampd (c, lo_of (g, i), hi_of (g, i));
        r[i] = req->type == CS_PTZ_REQ_REL ? top_of (g, i) : cap_rate (g, i, r[i]);
      }
      o.type = CS_PTZ_REQ_GOTO;
      break;
    case CS_PTZ_REQ_MOVE:
      for (int i = 0; i < 2; i++) {
        p[i] = r[i] > 0 ? hi_of (g, i) : r[i] < 0 ? lo_of (g, i) :
            clampd (est_at (&g->ax[i], t), lo_of (g, i), hi_of (g, i));
        r[i] = cap_rate (g, i, r[i]);
      }
      o.type = CS_PTZ_REQ_GOTO;
      break;
    case CS_PTZ_REQ_HOME:
      for (int i = 0; i < 2; i++) {
        p[i] = clampd (0.0, lo_of (g, i), hi_of (g, i));
        r[i] = top_of (g, i);
      }
      o.type = CS_PTZ_REQ_GOTO;
      break;
    case CS_PTZ_REQ_STOP:
      for (int i = 0; i < 2; i++) {
        p[i] = clampd (est_at (&g->ax[i], t), lo_of (g, i), hi_of (g, i));
        r[i] = top_of (g, i);
      }
      break;
    case CS_PTZ_REQ_QUERY:
      if (!g->outstanding) {
        g->outstanding = true;
        g->query_since = t;
      }
      return CS_OK;
    default:
      return CS_ERR_ARG;
  }
  for (int i = 0; i < 2; i++)
    command_axis (g, i, t, p[i], r[i]);
  o.pan = p[0];
  o.tilt = p[1];
  if (o.type == CS_PTZ_REQ_GOTO) {
    o.pan_rate = r[0];
    o.tilt_rate = r[1];
  } else {
    o.pan_rate = o.tilt_rate = 0.0;
  }
  *req = o;
  return CS_OK;
}

cs_status
cs_ptguard_report (cs_ptguard *g, double t, double pan, double tilt)
{
  if (!g || !isfinite (t) || !isfinite (pan) || !isfinite (tilt))
    return CS_ERR_ARG;
  const double v[2] = { pan, tilt };
  for (int i = 0; i < 2; i++) {
    g->ax[i].pos0 = v[i];
    g->ax[i].t0 = t;
  }
  g->known = true;
  g->outstanding = false;
  return CS_OK;
}

void
cs_ptguard_relink (cs_ptguard *g, double t)
{
  if (!g)
    return;
  for (int i = 0; i < 2; i++) {
    g->ax[i].pos0 = est_at (&g->ax[i], t);
    g->ax[i].t0 = t;
  }
  g->known = false;
  g->outstanding = false;
}

cs_status
cs_ptguard_check (const cs_ptguard *g, double t)
{
  if (!g)
    return CS_ERR_ARG;
  if (g->cfg.reply_timeout > 0 && g->outstanding && t - g->query_since > g->cfg.reply_timeout)
    return CS_ERR_TIMEOUT;
  return CS_OK;
}

void
cs_ptguard_get_pose (const cs_ptguard *g, double t, cs_ptguard_pose *out)
{
  if (!g || !out)
    return;
  out->pan = est_at (&g->ax[0], t);
  out->tilt = est_at (&g->ax[1], t);
  out->cmd_pan = g->ax[0].cmd;
  out->cmd_tilt = g->ax[1].cmd;
  out->known = g->known;
}
