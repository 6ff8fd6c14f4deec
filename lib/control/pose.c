/* colorservo — head pose of one axis from timestamped reports; see colorservo/pose.h. */
#include "colorservo/pose.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define POSE_MIN_FIT 3           /* reports in the window for a fitted rate */
#define LAG_N 12                 /* candidate lags LAG_MIN·LAG_STEP^i, 0.02 .. 0.81 s */
#define DEAD_N 7                 /* candidate dead times DEAD_STEP·j, 0 .. 0.24 s */
#define DEAD_STEP 0.04
#define TAUR_N 8                 /* candidate rate lags for rate commands, s */
static const double taur[TAUR_N] = { 0.0, 0.02, 0.04, 0.08, 0.12, 0.16, 0.24, 0.32 };
#define GAIN_N 7                 /* candidate rate gains (delivered / commanded) */
static const double gainr[GAIN_N] = { 0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0 };
#define GAIN_ONE 4               /* gainr[GAIN_ONE] = 1 */
#define LAG_MIN 0.02
#define LAG_STEP 1.4
#define LAG_FORGET 0.95
#define LAG_MIN_SAMPLES 5

typedef struct {
  double t, v;
  bool rate;             /* velocity command (else a setpoint) */
} command;

struct cs_pose {
  cs_pose_config cfg;
  double rt[CS_POSE_MAX_REPORTS], ra[CS_POSE_MAX_REPORTS];   /* ring, oldest first */
  int r_head, r_len;
  command cmd[CS_POSE_MAX_COMMANDS];
  int c_head, c_len;
  int fresh;
  double lag_err[DEAD_N][LAG_N]; /* exponentially weighted squared prediction error
                              per candidate dead time and lag (position commands) */
  int lag_n;               /* samples so far */
  double rate_err[DEAD_N][TAUR_N][GAIN_N]; /* the same for rate commands */
  double base_err;         /* ... and for the fitted-rate extrapolation */
  int rate_n;
};

static bool fit_rate_upto (const cs_pose *p, int last, double *rate);
static double clampd (double v, double lo, double hi);

void
cs_pose_config_default (cs_pose_config *cfg)
{
  memset (cfg, 0, sizeof *cfg);
  cfg->max_rate = 120.0;
  cfg->window = 0.5;
  cfg->max_age = 0.5;
  cfg->min_dt = 0.004;
  cfg->position_lag = 0.1;
  cfg->rate_model = true;
}

cs_status
cs_pose_config_validate (const cs_pose_config *c)
{
  if (!c || !isfinite (c->max_rate) || c->max_rate <= 0 || !isfinite (c->window) ||
      c->window <= 0 || c->window > 5 || !isfinite (c->max_age) || c->max_age <= 0 ||
      c->max_age > 10 || !isfinite (c->min_dt) || c->min_dt < 0 || c->min_dt > 0.1 ||
      !isfinite (c->position_lag) || c->position_lag < 0 || c->position_lag > 10)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_pose_create (const cs_pose_config *cfg, cs_pose **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cs_pose_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_pose *p = calloc (1, sizeof *p);
  if (!p)
    return CS_ERR_NOMEM;
  p->cfg = *cfg;
  *out = p;
  return CS_OK;
}

void
cs_pose_destroy (cs_pose *p)
{
  free (p);
}

cs_status
cs_pose_set_max_rate (cs_pose *p, double max_rate)
{
  if (!p || !isfinite (max_rate) || max_rate <= 0)
    return CS_ERR_ARG;
  p->cfg.max_rate = max_rate;
  return CS_OK;
}

void
cs_pose_reset (cs_pose *p)
{
  if (!p)
    return;
  p->r_head = p->r_len = 0;
  p->c_head = p->c_len = 0;
  p->fresh = 0;
  memset (p->lag_err, 0, sizeof p->lag_err);
  p->lag_n = 0;
  memset (p->rate_err, 0, sizeof p->rate_err);
  p->base_err = 0.0;
  p->rate_n = 0;
}

static int
ridx (const cs_pose *p, int i)   /* i-th report, 0 = oldest */
{
  return (p->r_head + i) % CS_POSE_MAX_REPORTS;
}

static const command *
cmd_at (const cs_pose *p, int i)
{
  return &p->cmd[(p->c_head + i) % CS_POSE_MAX_COMMANDS];
}

/* The angle at t1 of a position head that was at a0 at t0 and closes on each setpoint
 * (in effect `dead` s after it was given) as a first-order lag tau, at most max_rate. */
static double
simulate_position (const cs_pose *p, double a0, double t0, double t1, double dead,
    double tau)
{
  int i = 0;
  double sp = NAN;
  while (i < p->c_len && cmd_at (p, i)->t + dead <= t0) {
    if (!cmd_at (p, i)->rate)
      sp = cmd_at (p, i)->v;
    i++;
  }
  double a = a0, t = t0;
  for (;; i++) {
    const double until = i < p->c_len && cmd_at (p, i)->t + dead < t1 ?
        cmd_at (p, i)->t + dead : t1;
    if (isfinite (sp) && until > t) {
      const double step = (sp - a) * (1.0 - exp (-(until - t) / tau));
      const double cap = p->cfg.max_rate * (until - t);
      a += step > cap ? cap : (step < -cap ? -cap : step);
    }
    t = until;
    if (until >= t1 || i >= p->c_len)
      break;
    if (!cmd_at (p, i)->rate)
      sp = cmd_at (p, i)->v;
  }
  return a;
}

static double
lag_candidate (int i)
{
  return LAG_MIN * pow (LAG_STEP, i);
}

/* The dead time and lag in use: the candidate pair that predicted the reports best,
 * or (0, position_lag) until LAG_MIN_SAMPLES reports were predicted. */
static void
lag_in_use (const cs_pose *p, double *dead, double *tau)
{
  *dead = 0.0;
  *tau = p->cfg.position_lag;
  if (p->lag_n < LAG_MIN_SAMPLES)
    return;
  int bj = 0, bi = 0;
  for (int j = 0; j < DEAD_N; j++)
    for (int i = 0; i < LAG_N; i++)
      if (p->lag_err[j][i] < p->lag_err[bj][bi]) {
        bj = j;
        bi = i;
      }
  *dead = DEAD_STEP * bj;
  *tau = lag_candidate (bi);
}

/* A new report (t2, a2) after (t1, a1) under position commands: score each lag. */
static void
lag_update (cs_pose *p, double t1, double a1, double t2, double a2)
{
  bool position = false;
  for (int i = p->c_len - 1; i >= 0; i--)
    if (cmd_at (p, i)->t <= t2) {
      position = !cmd_at (p, i)->rate;
      break;
    }
  if (!position)
    return;
  for (int j = 0; j < DEAD_N; j++)
    for (int i = 0; i < LAG_N; i++) {
      const double e = a2 - simulate_position (p, a1, t1, t2, DEAD_STEP * j,
          lag_candidate (i));
      p->lag_err[j][i] = LAG_FORGET * p->lag_err[j][i] + e * e;
    }
  p->lag_n++;
}

/* The angle at t1 of a velocity head that was at a0 moving at r0 at t0, whose rate
 * closes on gain × each rate command (in effect `dead` s after it was given, at most
 * max_rate) as a first-order lag tau (0: at once). */
static double
simulate_rate (const cs_pose *p, double a0, double r0, double t0, double t1, double dead,
    double tau, double gain)
{
  const double vmax = p->cfg.max_rate;
  int i = 0;
  double c = NAN;
  while (i < p->c_len && cmd_at (p, i)->t + dead <= t0) {
    if (cmd_at (p, i)->rate)
      c = clampd (gain * cmd_at (p, i)->v, -vmax, vmax);
    i++;
  }
  double a = a0, r = clampd (r0, -vmax, vmax), t = t0;
  for (;; i++) {
    const double until = i < p->c_len && cmd_at (p, i)->t + dead < t1 ?
        cmd_at (p, i)->t + dead : t1;
    const double dt = until - t;
    if (dt > 0) {
      const double cc = isfinite (c) ? c : r;
      if (tau <= 0) {
        a += cc * dt;
        r = cc;
      } else {
        const double e = exp (-dt / tau);
        a += cc * dt + (r - cc) * tau * (1.0 - e);
        r = cc + (r - cc) * e;
      }
    }
    t = until;
    if (until >= t1 || i >= p->c_len)
      break;
    if (cmd_at (p, i)->rate)
      c = clampd (gain * cmd_at (p, i)->v, -vmax, vmax);
  }
  return a;
}

/* The rate-head model in use (see "Velocity heads"): false while the fitted rate
 * predicts the reports at least as well as the best (dead, tau, gain) candidate. */
static bool
rate_model_in_use (const cs_pose *p, double *dead, double *tau, double *gain)
{
  *gain = 1.0;
  if (!p->cfg.rate_model || p->rate_n < LAG_MIN_SAMPLES)
    return false;
  int bj = 0, bi = 0, bg = GAIN_ONE;
  for (int j = 0; j < DEAD_N; j++)
    for (int i = 0; i < TAUR_N; i++)
      for (int g = 0; g < GAIN_N; g++)
        if (p->rate_err[j][i][g] < p->rate_err[bj][bi][bg]) {
          bj = j;
          bi = i;
          bg = g;
        }
  if (p->rate_err[bj][bi][bg] >= p->base_err)
    return false;
  *dead = DEAD_STEP * bj;
  *tau = taur[bi];
  *gain = gainr[bg];
  return true;
}

/* A new report (t2, a2) after the newest one under rate commands: score each model. */
static void
rate_update (cs_pose *p, double t2, double a2)
{
  const int last = p->r_len - 1;
  const double t1 = p->rt[ridx (p, last)], a1 = p->ra[ridx (p, last)];
  double r1;
  if (!fit_rate_upto (p, last, &r1)) {
    r1 = 0.0;
    for (int i = p->c_len - 1; i >= 0; i--)
      if (cmd_at (p, i)->t <= t1) {
        r1 = cmd_at (p, i)->v;
        break;
      }
  }
  r1 = clampd (r1, -p->cfg.max_rate, p->cfg.max_rate);
  const double eb = a2 - (a1 + r1 * (t2 - t1));
  p->base_err = LAG_FORGET * p->base_err + eb * eb;
  for (int j = 0; j < DEAD_N; j++)
    for (int i = 0; i < TAUR_N; i++)
      for (int g = 0; g < GAIN_N; g++) {
        const double e = a2 - simulate_rate (p, a1, r1, t1, t2, DEAD_STEP * j, taur[i],
            gainr[g]);
        p->rate_err[j][i][g] = LAG_FORGET * p->rate_err[j][i][g] + e * e;
      }
  p->rate_n++;
}

cs_status
cs_pose_report (cs_pose *p, double t, double angle)
{
  if (!p)
    return CS_ERR_ARG;
  if (!isfinite (t) || !isfinite (angle))
    return CS_ERR_NUMERIC;
  if (p->r_len > 0) {
    const int last = ridx (p, p->r_len - 1);
    if (t < p->rt[last])
      return CS_ERR_STATE;
    if (t == p->rt[last]) {           /* same arrival: a batch, the last is the newest */
      p->ra[last] = angle;
      p->fresh++;
      return CS_OK;
    }
  }
  if (p->r_len == CS_POSE_MAX_REPORTS) {
    p->r_head = (p->r_head + 1) % CS_POSE_MAX_REPORTS;
    p->r_len--;
  }
  if (p->r_len > 0) {
    const int last = ridx (p, p->r_len - 1);
    bool rate = false, any = false;
    for (int k = p->c_len - 1; k >= 0; k--)
      if (cmd_at (p, k)->t <= t) {
        rate = cmd_at (p, k)->rate;
        any = true;
        break;
      }
    if (any && !rate && p->cfg.position_lag > 0)
      lag_update (p, p->rt[last], p->ra[last], t, angle);
    else if (any && rate && p->cfg.rate_model)
      rate_update (p, t, angle);
  }
  const int i = ridx (p, p->r_len++);
  p->rt[i] = t;
  p->ra[i] = angle;
  p->fresh++;
  return CS_OK;
}

static cs_status
push_command (cs_pose *p, double t, double v, bool rate)
{
  if (!p)
    return CS_ERR_ARG;
  if (!isfinite (t) || !isfinite (v))
    return CS_ERR_NUMERIC;
  if (p->c_len > 0) {
    command *last = &p->cmd[(p->c_head + p->c_len - 1) % CS_POSE_MAX_COMMANDS];
    if (t < last->t)
      return CS_ERR_STATE;
  }
  if (p->c_len == CS_POSE_MAX_COMMANDS) {
    p->c_head = (p->c_head + 1) % CS_POSE_MAX_COMMANDS;
    p->c_len--;
  }
  command *c = &p->cmd[(p->c_head + p->c_len++) % CS_POSE_MAX_COMMANDS];
  c->t = t;
  c->v = v;
  c->rate = rate;
  return CS_OK;
}

cs_status
cs_pose_command_rate (cs_pose *p, double t, double rate)
{
  return push_command (p, t, rate, true);
}

cs_status
cs_pose_command_position (cs_pose *p, double t, double setpoint)
{
  return push_command (p, t, setpoint, false);
}

static int
cmp_double (const void *a, const void *b)
{
  const double x = *(const double *) a, y = *(const double *) b;
  return x < y ? -1 : x > y;
}

/* Theil–Sen slope of the reports in [t_last − window, t_last] (`last`: index of the
 * window's newest report); false with no usable pair or fewer than POSE_MIN_FIT
 * reports there. */
static bool
fit_rate_upto (const cs_pose *p, int last, double *rate)
{
  const double tr = p->rt[ridx (p, last)];
  int first = last;
  while (first > 0 && p->rt[ridx (p, first - 1)] >= tr - p->cfg.window)
    first--;
  static const int max_pairs = CS_POSE_MAX_REPORTS * (CS_POSE_MAX_REPORTS - 1) / 2;
  double slopes[CS_POSE_MAX_REPORTS * (CS_POSE_MAX_REPORTS - 1) / 2];
  int n = 0;
  for (int i = first; i <= last; i++)
    for (int j = i + 1; j <= last && n < max_pairs; j++) {
      const double dt = p->rt[ridx (p, j)] - p->rt[ridx (p, i)];
      if (dt < p->cfg.min_dt || dt <= 0)
        continue;
      slopes[n++] = (p->ra[ridx (p, j)] - p->ra[ridx (p, i)]) / dt;
    }
  /* fewer than three reports span too little of the window for a rate: the commands
   * say more (a sparse poll) */
  if (n == 0 || last + 1 - first < POSE_MIN_FIT)
    return false;
  qsort (slopes, n, sizeof slopes[0], cmp_double);
  *rate = n % 2 ? slopes[n / 2] : 0.5 * (slopes[n / 2 - 1] + slopes[n / 2]);
  return true;
}

static double
clampd (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

cs_status
cs_pose_get (cs_pose *p, double t, cs_pose_estimate *out)
{
  if (!p || !out)
    return CS_ERR_ARG;
  memset (out, 0, sizeof *out);
  out->fresh = p->fresh;
  p->fresh = 0;
  if (p->r_len == 0)
    return isfinite (t) ? CS_OK : CS_ERR_NUMERIC;
  const int last = ridx (p, p->r_len - 1);
  const double tr = p->rt[last], ar = p->ra[last];
  out->angle = out->report = ar;
  if (!isfinite (t))
    return CS_ERR_NUMERIC;
  out->age = t - tr;
  if (out->age > p->cfg.max_age)
    return CS_OK;                     /* too old: the report itself, not valid */
  out->valid = true;
  const double h = clampd (t - tr, 0.0, p->cfg.max_age);
  const double vmax = p->cfg.max_rate;

  /* commands in effect during [t_r − window, t]: the last one given at or before
   * t_r − window, and every later one up to t */
  const double from = tr - p->cfg.window;
  int c0 = 0;
  for (int i = p->c_len - 1; i >= 0; i--) {
    if (p->cmd[(p->c_head + i) % CS_POSE_MAX_COMMANDS].t <= from) {
      c0 = i;
      break;
    }
  }
  bool have_cmd = false, rate_mode = false;
  double r_lo = 0, r_hi = 0, d_lo = -vmax * h, d_hi = vmax * h, at_tr = 0;
  bool have_at_tr = false;
  if (p->c_len > 0) {
    /* the mode of the latest command given up to t decides the kind of bound */
    int latest = -1;
    for (int i = p->c_len - 1; i >= c0; i--)
      if (p->cmd[(p->c_head + i) % CS_POSE_MAX_COMMANDS].t <= t) {
        latest = i;
        break;
      }
    if (latest >= 0) {
      rate_mode = p->cmd[(p->c_head + latest) % CS_POSE_MAX_COMMANDS].rate;
      double s_lo = 0, s_hi = 0;
      for (int i = c0; i <= latest; i++) {
        const command *c = &p->cmd[(p->c_head + i) % CS_POSE_MAX_COMMANDS];
        if (c->rate != rate_mode)
          continue;
        if (c->t <= tr) {
          at_tr = c->v;
          have_at_tr = true;
        }
        const double v = rate_mode ? clampd (c->v, -vmax, vmax) : c->v - ar;
        if (!have_cmd) {
          r_lo = r_hi = v;
          s_lo = fmin (0.0, v);
          s_hi = fmax (0.0, v);
          have_cmd = true;
        } else {
          r_lo = fmin (r_lo, v);
          r_hi = fmax (r_hi, v);
          s_lo = fmin (s_lo, v);
          s_hi = fmax (s_hi, v);
        }
      }
      if (have_cmd) {
        if (rate_mode) {
          d_lo = r_lo * h;
          d_hi = r_hi * h;
        } else {
          d_lo = fmax (d_lo, s_lo);
          d_hi = fmin (d_hi, s_hi);
        }
      }
    }
  }
  double w;
  if (!fit_rate_upto (p, p->r_len - 1, &w))
    w = have_at_tr && rate_mode ? at_tr : 0.0;
  w = clampd (w, -vmax, vmax);
  double d = w * h;
  if (have_cmd && !rate_mode && p->cfg.position_lag > 0) {
    double dead, tau;
    lag_in_use (p, &dead, &tau);
    d = simulate_position (p, ar, tr, tr + h, dead, tau) - ar;
  } else if (have_cmd && rate_mode) {
    double dead, tau, gain;
    if (rate_model_in_use (p, &dead, &tau, &gain))
      d = simulate_rate (p, ar, w, tr, tr + h, dead, tau, gain) - ar;
  }
  d = clampd (d, d_lo, d_hi);
  out->angle = ar + d;
  out->rate = h > 0 ? d / h : (have_cmd && rate_mode ? clampd (w, r_lo, r_hi) : w);
  return CS_OK;
}

void
cs_pose_get_lag (const cs_pose *p, double *dead, double *tau)
{
  double d = 0.0, t = 0.0;
  if (p)
    lag_in_use (p, &d, &t);
  if (dead)
    *dead = d;
  if (tau)
    *tau = t;
}
