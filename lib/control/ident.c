/* colorservo — online ARX identification with NLMS; see colorservo/ident.h. */
#include "colorservo/ident.h"
#include "colorservo/control.h"
#include "colorservo/lms.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct cs_ident {
  cs_ident_config cfg;
  cs_arx initial;
  cs_lms *lms;
  /* history, newest first: y[0] = y(k−1), y[1] = y(k−2), …; u[0] = u(k−1), … */
  double y[3], u[3];
  int filled;            /* valid samples in the history */
  double ee, ed;         /* windowed energies */
  double wbar[5];        /* windowed mean of the weights */
  int good, bad;         /* consecutive updates meeting the criteria */
  long updates;
  cs_ident_state state;
};

void
cs_ident_config_default (cs_ident_config *cfg)
{
  memset (cfg, 0, sizeof *cfg);
  cfg->mu = 0.5;
  cfg->delta = 1e-4;
  cfg->differenced = false;
  cfg->bias = true;
  cfg->window = 30;
  cfg->hold = 15;
  cfg->converge_npe = 0.25;
  cfg->converge_drift = 0.1;
  cfg->diverge_npe = 1.0;
  cfg->noise_floor = 0.01;
  cfg->param_bound = 10.0;
  cfg->pole_bound = 1.05;
  cfg->min_gain = 1e-3;
  cfg->input_scale = 1.0;
  cfg->initial = NULL;
}

static bool
fin (double v)
{
  return isfinite (v);
}

cs_status
cs_ident_config_validate (const cs_ident_config *c)
{
  if (!c)
    return CS_ERR_ARG;
  if (!fin (c->mu) || c->mu <= 0 || c->mu >= 2 || !fin (c->delta) || c->delta <= 0)
    return CS_ERR_ARG;
  if (c->window < 2 || c->window > 10000 || c->hold < 1 || c->hold > 10000)
    return CS_ERR_ARG;
  if (!fin (c->converge_npe) || c->converge_npe <= 0 || c->converge_npe > 10 ||
      !fin (c->converge_drift) || c->converge_drift <= 0 || c->converge_drift > 10 ||
      !fin (c->diverge_npe) || c->diverge_npe <= c->converge_npe)
    return CS_ERR_ARG;
  if (!fin (c->noise_floor) || c->noise_floor < 0 || !fin (c->param_bound) ||
      c->param_bound <= 0 || !fin (c->pole_bound) || c->pole_bound <= 0 ||
      !fin (c->min_gain) || c->min_gain < 0)
    return CS_ERR_ARG;
  if (!fin (c->input_scale) || c->input_scale <= 0)
    return CS_ERR_ARG;
  if (c->initial && (!fin (c->initial->a1) || !fin (c->initial->a0) ||
          !fin (c->initial->c1) || !fin (c->initial->c0)))
    return CS_ERR_ARG;
  return CS_OK;
}

static void
weights_from_arx (const cs_arx *m, double s, double w[4])
{
  w[0] = -m->a1;              /* eq. 27: w = [−a1, −a0, c1, c0] (input taps over s) */
  w[1] = -m->a0;
  w[2] = m->c1 / s;
  w[3] = m->c0 / s;
}

cs_status
cs_ident_create (const cs_ident_config *cfg, cs_ident **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cs_ident_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_ident *id = calloc (1, sizeof *id);
  if (!id)
    return CS_ERR_NOMEM;
  id->cfg = *cfg;
  id->cfg.initial = NULL;
  if (cfg->initial)
    id->initial = *cfg->initial;
  double w0[5] = { 0, 0, 0, 0, 0 };
  weights_from_arx (&id->initial, cfg->input_scale, w0);
  cs_lms_config lc;
  cs_lms_config_default (&lc, cfg->bias ? 5 : 4);
  lc.mu = cfg->mu;
  lc.delta = cfg->delta;
  lc.normalized = true;
  lc.w0 = w0;
  cs_status st = cs_lms_create (&lc, &id->lms);
  if (st != CS_OK) {
    free (id);
    return st;
  }
  cs_ident_reset (id);
  *out = id;
  return CS_OK;
}

void
cs_ident_destroy (cs_ident *id)
{
  if (!id)
    return;
  cs_lms_destroy (id->lms);
  free (id);
}

void
cs_ident_reset (cs_ident *id)
{
  if (!id)
    return;
  cs_lms_reset (id->lms);
  memcpy (id->wbar, cs_lms_weights (id->lms), sizeof (double) * cs_lms_order (id->lms));
  memset (id->y, 0, sizeof id->y);
  memset (id->u, 0, sizeof id->u);
  id->filled = 0;
  id->ee = 0.0;
  id->ed = 0.0;
  id->good = id->bad = 0;
  id->updates = 0;
  id->state = CS_IDENT_LEARNING;
}

void
cs_ident_shift (cs_ident *id, double dy)
{
  if (!id || !fin (dy))
    return;
  for (int i = 0; i < 3; i++)
    id->y[i] += dy;
  if (id->cfg.bias && !id->cfg.differenced) {
    /* ŷ + dy = w0·(y1 + dy) + w1·(y2 + dy) + … + b' with b' = b + dy·(1 − w0 − w1),
     * i.e. b + (1 + a1 + a0)·dy: the bias takes up what the shift does to the
     * equation (a differenced regression sees no shift at all) */
    const int n = cs_lms_order (id->lms);
    double w[5];
    memcpy (w, cs_lms_weights (id->lms), sizeof (double) * n);
    w[4] += dy * (1.0 - w[0] - w[1]);
    cs_lms_set_weights (id->lms, w);
    id->wbar[4] += dy * (1.0 - id->wbar[0] - id->wbar[1]);
  }
}

void
cs_ident_gap (cs_ident *id)
{
  if (id)
    id->filled = 0;
}

static int
needed (const cs_ident *id)
{
  return id->cfg.differenced ? 3 : 2;
}

/* Regressor φ (eq. 28), in plain or differenced form, from the history. */
static void
regressor (const cs_ident *id, double phi[5])
{
  phi[4] = 1.0;                       /* bias tap (used only when order is 5) */
  if (id->cfg.differenced) {
    phi[0] = id->y[0] - id->y[1];
    phi[1] = id->y[1] - id->y[2];
    phi[2] = id->u[0] - id->u[1];
    phi[3] = id->u[1] - id->u[2];
  } else {
    phi[0] = id->y[0];
    phi[1] = id->y[1];
    phi[2] = id->u[0];
    phi[3] = id->u[1];
  }
  phi[2] *= id->cfg.input_scale;
  phi[3] *= id->cfg.input_scale;
}

static void
push (cs_ident *id, double y, double u_prev)
{
  /* after this, y[0] = y(k) becomes y(k−1) for the next step; u_prev is u(k−1) and
   * is stored so that at the next step u[0] = u(k) … is filled by the next u_prev. */
  id->y[2] = id->y[1];
  id->y[1] = id->y[0];
  id->y[0] = y;
  if (id->filled < 3)
    id->filled++;
  (void) u_prev;
}

static void
push_u (cs_ident *id, double u_prev)
{
  id->u[2] = id->u[1];
  id->u[1] = id->u[0];
  id->u[0] = u_prev;
}

bool
cs_arx_sane (const cs_arx *m, double param_bound, double pole_bound, double min_gain)
{
  if (!m || !fin (m->a1) || !fin (m->a0) || !fin (m->c1) || !fin (m->c0))
    return false;
  if (fabs (m->a1) > param_bound || fabs (m->a0) > param_bound ||
      fabs (m->c1) > param_bound || fabs (m->c0) > param_bound)
    return false;
  if (fabs (m->c1) + fabs (m->c0) < min_gain)
    return false;
  double re[2], im[2];
  cs_poly2_roots (m->a1, m->a0, re, im);
  for (int i = 0; i < 2; i++)
    if (hypot (re[i], im[i]) > pole_bound)
      return false;
  return true;
}

double
cs_arx_ramp_gain (const cs_arx *m, int horizon)
{
  if (!m || horizon < 1 || !fin (m->a1) || !fin (m->a0) || !fin (m->c1) || !fin (m->c0))
    return NAN;
  /* y(k) = −a1·y(k−1) − a0·y(k−2) + c1·u(k−1) + c0·u(k−2), u(k) = 1 for k ≥ 0 */
  double y1 = 0.0, y2 = 0.0;
  for (int k = 1; k <= horizon; k++) {
    const double yk = -m->a1 * y1 - m->a0 * y2 + m->c1 + (k >= 2 ? m->c0 : 0.0);
    y2 = y1;
    y1 = yk;
    if (!fin (yk))
      return NAN;
  }
  return y1 / horizon;
}

cs_status
cs_ident_update (cs_ident *id, double y, double u_prev, double *err)
{
  if (err)
    *err = 0.0;
  if (!id)
    return CS_ERR_ARG;
  if (!fin (y) || !fin (u_prev)) {
    id->filled = 0;
    return CS_ERR_NUMERIC;
  }
  /* u_prev = u(k−1) joins the input history before the regressor is formed:
   * u[0] = u(k−1), u[1] = u(k−2), u[2] = u(k−3). */
  push_u (id, u_prev);
  if (id->filled < needed (id)) {
    push (id, y, u_prev);
    return CS_OK;
  }
  double phi[5];
  regressor (id, phi);
  const double d = id->cfg.differenced ? y - id->y[0] : y;
  double e = 0.0;
  cs_status st = cs_lms_update (id->lms, phi, d, &e);           /* eq. 29–31 */
  push (id, y, u_prev);
  if (st != CS_OK)
    return st;
  if (err)
    *err = e;

  const cs_ident_config *c = &id->cfg;
  const double lam = 1.0 - 1.0 / c->window;
  id->ee = lam * id->ee + (1.0 - lam) * e * e;
  id->ed = lam * id->ed + (1.0 - lam) * d * d;
  const double *w = cs_lms_weights (id->lms);
  double dn = 0.0, wn = 0.0;
  for (int i = 0; i < 4; i++) {          /* drift of the model taps (not the bias) */
    id->wbar[i] = lam * id->wbar[i] + (1.0 - lam) * w[i];
    dn += (w[i] - id->wbar[i]) * (w[i] - id->wbar[i]);
    wn += id->wbar[i] * id->wbar[i];
  }
  const double drift = sqrt (dn) / (sqrt (wn) + 1e-9);
  id->updates++;

  cs_arx m;
  cs_ident_get (id, &m);
  bool finite_ok = fin (m.a1) && fin (m.a0) && fin (m.c1) && fin (m.c0) &&
      fabs (m.a1) <= 1e3 * c->param_bound && fabs (m.a0) <= 1e3 * c->param_bound &&
      fabs (m.c1) <= 1e3 * c->param_bound && fabs (m.c0) <= 1e3 * c->param_bound;
  if (!finite_ok) {                       /* blown up: start from scratch */
    cs_lms_reset (id->lms);
    memcpy (id->wbar, cs_lms_weights (id->lms), sizeof (double) * cs_lms_order (id->lms));
    id->ee = id->ed = 0.0;
    id->good = id->bad = 0;
    id->state = id->state == CS_IDENT_CONVERGED ? CS_IDENT_DIVERGED : id->state;
    return CS_OK;
  }
  const bool sane = cs_arx_sane (&m, c->param_bound, c->pole_bound, c->min_gain);
  const double npe = cs_ident_npe (id);

  if (id->state == CS_IDENT_CONVERGED) {
    id->bad = npe > c->diverge_npe ? id->bad + 1 : 0;
    if (!sane || id->bad >= c->hold) {
      id->state = CS_IDENT_DIVERGED;
      id->good = id->bad = 0;
    }
  } else {
    const bool ok = sane && npe < c->converge_npe && drift < c->converge_drift &&
        id->updates >= c->window;
    id->good = ok ? id->good + 1 : 0;
    if (id->good >= c->hold) {
      id->state = CS_IDENT_CONVERGED;
      id->good = id->bad = 0;
    }
  }
  return CS_OK;
}

cs_status
cs_ident_predict (const cs_ident *id, double u_now, double *y_next)
{
  if (!id || !y_next || !fin (u_now))
    return CS_ERR_ARG;
  if (id->filled < needed (id))
    return CS_ERR_NODATA;
  const double *w = cs_lms_weights (id->lms);
  if (id->cfg.differenced) {
    /* Δŷ(k+1) = w·[Δy(k), Δy(k−1), Δu(k), Δu(k−1)] */
    const double sc = id->cfg.input_scale;
    double phi[5] = { id->y[0] - id->y[1], id->y[1] - id->y[2], sc * (u_now - id->u[0]),
      sc * (id->u[0] - id->u[1]), 1.0 };
    double dy = 0.0;
    for (int i = 0; i < cs_lms_order (id->lms); i++)
      dy += w[i] * phi[i];
    *y_next = id->y[0] + dy;
  } else {
    const double sc = id->cfg.input_scale;
    double phi[5] = { id->y[0], id->y[1], sc * u_now, sc * id->u[0], 1.0 };
    double yn = 0.0;
    for (int i = 0; i < cs_lms_order (id->lms); i++)
      yn += w[i] * phi[i];
    *y_next = yn;
  }
  return CS_OK;
}

void
cs_ident_get (const cs_ident *id, cs_arx *out)
{
  const double *w = cs_lms_weights (id->lms);
  out->a1 = -w[0];
  out->a0 = -w[1];
  out->c1 = w[2] * id->cfg.input_scale;
  out->c0 = w[3] * id->cfg.input_scale;
}

cs_ident_state
cs_ident_get_state (const cs_ident *id)
{
  return id->state;
}

double
cs_ident_bias (const cs_ident *id)
{
  return cs_lms_order (id->lms) == 5 ? cs_lms_weights (id->lms)[4] : 0.0;
}

double
cs_ident_npe (const cs_ident *id)
{
  if (id->updates == 0)
    return 1.0;
  const double f = id->cfg.noise_floor;
  return id->ee / (id->ed + f * f + 1e-300);
}

long
cs_ident_updates (const cs_ident *id)
{
  return id->updates;
}
