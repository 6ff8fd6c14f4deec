/* colorservo — simulated pan-tilt head; see colorservo/head.h for the models. */
#include "colorservo/head.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define HEAD_SUBSTEP 0.001
#define HEAD_QUEUE 64
#define HEAD_HISTORY 512          /* sub-steps of pose history: ≥ 0.5 s of reports */
#define MAX_REPORT_AGE 0.5

typedef enum { MODE_POSITION, MODE_VELOCITY } axis_mode;

typedef struct {
  axis_mode mode;
  double value[2];       /* setpoint (deg) or rate (deg/s) per axis */
  double rate_cap[2];    /* position mode: slew limit for this move, deg/s (0 = none) */
  double apply_at;       /* simulated time at which it takes effect */
} pending_cmd;

typedef struct {
  axis_mode mode;
  double sp;             /* position setpoint or rate command */
  double rate_cap;       /* slew limit of the current position move, 0 = max_rate */
  double pos, vel;
} axis_state;

typedef struct {
  double time, pos[2], vel[2];
} history_entry;

struct cs_head {
  cs_head_config cfg;
  axis_state ax[2];
  double time;
  pending_cmd queue[HEAD_QUEUE];
  int q_head, q_len;
  history_entry hist[HEAD_HISTORY];   /* ring of the poses at the end of each sub-step */
  double shown[2], shown_vel[2];      /* step_rate > 0: the pose at the last tick */
  long ticks;                         /* ticks taken since reset */
  int h_next, h_len;
  uint32_t rng;
};

void
cs_head_config_default (cs_head_config *cfg)
{
  memset (cfg, 0, sizeof *cfg);
  cs_head_axis_config a = { .wn = 12.0, .zeta = 0.8, .max_rate = 120.0,
    .max_accel = 600.0, .min_angle = -170.0, .max_angle = 170.0, .tau = 0.08 };
  cfg->pan = a;
  a.min_angle = -60.0;
  a.max_angle = 60.0;
  cfg->tilt = a;
  cfg->latency = 0.04;
  cfg->dynamics = CS_HEAD_SECOND_ORDER;
  cfg->speed_table = CS_HEAD_TABLE_LINEAR;
  cfg->seed = 1;
}

static bool
axis_config_ok (const cs_head_axis_config *a, cs_head_dynamics d)
{
  if (!(isfinite (a->wn) && a->wn > 0 && a->wn <= 1000 && isfinite (a->zeta) &&
          a->zeta > 0 && a->zeta <= 100 && isfinite (a->max_rate) && a->max_rate > 0 &&
          a->max_rate <= 1e4 && isfinite (a->max_accel) && a->max_accel >= 0 &&
          a->max_accel <= 1e7 && isfinite (a->min_angle) && isfinite (a->max_angle) &&
          a->min_angle >= -1e4 && a->max_angle <= 1e4 && a->max_angle > a->min_angle &&
          isfinite (a->tau) && a->tau >= 0 && a->tau <= 10.0))
    return false;
  return d != CS_HEAD_FIRST_ORDER || a->tau > 0;
}

cs_status
cs_head_config_validate (const cs_head_config *cfg)
{
  if (!cfg)
    return CS_ERR_ARG;
  if (cfg->dynamics != CS_HEAD_SECOND_ORDER && cfg->dynamics != CS_HEAD_FIRST_ORDER &&
      cfg->dynamics != CS_HEAD_INTEGRATOR)
    return CS_ERR_ARG;
  if (cfg->speed_table != CS_HEAD_TABLE_LINEAR && cfg->speed_table != CS_HEAD_TABLE_PELCO)
    return CS_ERR_ARG;
  if (!axis_config_ok (&cfg->pan, cfg->dynamics) ||
      !axis_config_ok (&cfg->tilt, cfg->dynamics) ||
      !isfinite (cfg->latency) || cfg->latency < 0 || cfg->latency > 1.0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->quantum) || cfg->quantum < 0 || cfg->quantum > 1.0 ||
      !isfinite (cfg->report_delay) || cfg->report_delay < 0 ||
      !isfinite (cfg->report_jitter) || cfg->report_jitter < 0 ||
      cfg->report_delay + cfg->report_jitter > MAX_REPORT_AGE)
    return CS_ERR_ARG;
  if (!isfinite (cfg->step_rate) || cfg->step_rate < 0 || cfg->step_rate > 1000 ||
      !isfinite (cfg->step_phase) || cfg->step_phase < 0 || cfg->step_phase >= 1)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_head_create (const cs_head_config *cfg, cs_head **out)
{
  if (!cfg || !out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cs_head_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_head *h = calloc (1, sizeof *h);
  if (!h)
    return CS_ERR_NOMEM;
  h->cfg = *cfg;
  cs_head_reset (h);
  *out = h;
  return CS_OK;
}

void
cs_head_destroy (cs_head *h)
{
  free (h);
}

static const cs_head_axis_config *
axis_cfg (const cs_head *h, int i)
{
  return i == CS_AXIS_PAN ? &h->cfg.pan : &h->cfg.tilt;
}

static double
clampd (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

/* step_rate > 0: at each tick (k + step_phase)/step_rate, k ≥ 1, the shown pose
 * jumps to the model's; its rate is the last jump over the tick period. */
static void
tick (cs_head *h)
{
  if (h->cfg.step_rate <= 0)
    return;
  const double period = 1.0 / h->cfg.step_rate, t0 = h->cfg.step_phase * period;
  if (h->time + 1e-9 < t0 + (double) (h->ticks + 1) * period)
    return;
  h->ticks = (long) floor ((h->time - t0 + 1e-9) / period);
  for (int i = 0; i < 2; i++) {
    h->shown_vel[i] = (h->ax[i].pos - h->shown[i]) / period;
    h->shown[i] = h->ax[i].pos;
  }
}

/* The pose the head shows: the model's, or with step_rate its value at the last tick. */
static double
shown_pos (const cs_head *h, int i)
{
  return h->cfg.step_rate > 0 ? h->shown[i] : h->ax[i].pos;
}

static double
shown_rate (const cs_head *h, int i)
{
  return h->cfg.step_rate > 0 ? h->shown_vel[i] : h->ax[i].vel;
}

static void
record (cs_head *h)
{
  history_entry *e = &h->hist[h->h_next];
  e->time = h->time;
  for (int i = 0; i < 2; i++) {
    e->pos[i] = shown_pos (h, i);
    e->vel[i] = shown_rate (h, i);
  }
  h->h_next = (h->h_next + 1) % HEAD_HISTORY;
  if (h->h_len < HEAD_HISTORY)
    h->h_len++;
}

void
cs_head_reset (cs_head *h)
{
  memset (h->ax, 0, sizeof h->ax);
  for (int i = 0; i < 2; i++) {
    h->ax[i].mode = MODE_POSITION;
    h->ax[i].pos = clampd (0.0, axis_cfg (h, i)->min_angle, axis_cfg (h, i)->max_angle);
    h->ax[i].sp = h->ax[i].pos;
    h->shown[i] = h->ax[i].pos;
    h->shown_vel[i] = 0.0;
  }
  h->ticks = 0;
  h->time = 0.0;
  h->q_head = h->q_len = 0;
  h->h_next = h->h_len = 0;
  h->rng = h->cfg.seed ? h->cfg.seed : 1u;
  record (h);
}

static cs_status
enqueue (cs_head *h, axis_mode mode, double a, double b, double cap_a, double cap_b)
{
  if (!h || !isfinite (a) || !isfinite (b))
    return CS_ERR_ARG;
  if (h->q_len == HEAD_QUEUE) {         /* full: drop the oldest pending command */
    h->q_head = (h->q_head + 1) % HEAD_QUEUE;
    h->q_len--;
  }
  pending_cmd *c = &h->queue[(h->q_head + h->q_len) % HEAD_QUEUE];
  c->mode = mode;
  c->value[0] = a;
  c->value[1] = b;
  c->rate_cap[0] = cap_a;
  c->rate_cap[1] = cap_b;
  c->apply_at = h->time + h->cfg.latency;
  h->q_len++;
  return CS_OK;
}

cs_status
cs_head_goto (cs_head *h, double pan, double tilt)
{
  return cs_head_goto_rate (h, pan, tilt, 0.0, 0.0);
}

cs_status
cs_head_goto_rate (cs_head *h, double pan, double tilt, double pan_rate, double tilt_rate)
{
  if (!h || !isfinite (pan) || !isfinite (tilt) || !isfinite (pan_rate) ||
      !isfinite (tilt_rate) || pan_rate < 0 || tilt_rate < 0)
    return CS_ERR_ARG;
  return enqueue (h, MODE_POSITION,
      clampd (pan, h->cfg.pan.min_angle, h->cfg.pan.max_angle),
      clampd (tilt, h->cfg.tilt.min_angle, h->cfg.tilt.max_angle), pan_rate, tilt_rate);
}

/* The rate the head delivers for a commanded rate (clamped to ±max): the speed table
 * of head.h. */
static double
table_rate (const cs_head *h, double r, double max)
{
  r = clampd (r, -max, max);
  if (h->cfg.speed_table != CS_HEAD_TABLE_PELCO)
    return r;
  const double f = round (63.0 * fabs (r) / max) / 63.0;
  return copysign (max * f * (1.0 + 3.0 * f) / 4.0, r);
}

cs_status
cs_head_move (cs_head *h, double pan_rate, double tilt_rate)
{
  if (!h || !isfinite (pan_rate) || !isfinite (tilt_rate))
    return CS_ERR_ARG;
  if (h->cfg.position_only)
    return CS_ERR_STATE;
  return enqueue (h, MODE_VELOCITY,
      table_rate (h, pan_rate, h->cfg.pan.max_rate),
      table_rate (h, tilt_rate, h->cfg.tilt.max_rate), 0.0, 0.0);
}

cs_status
cs_head_stop (cs_head *h)
{
  if (h && h->cfg.position_only)
    return cs_head_goto (h, h->ax[CS_AXIS_PAN].pos, h->ax[CS_AXIS_TILT].pos);
  return cs_head_move (h, 0.0, 0.0);
}

static void
apply_due (cs_head *h)
{
  while (h->q_len > 0 && h->queue[h->q_head].apply_at <= h->time + 1e-12) {
    const pending_cmd *c = &h->queue[h->q_head];
    for (int i = 0; i < 2; i++) {
      h->ax[i].mode = c->mode;
      h->ax[i].sp = c->value[i];
      h->ax[i].rate_cap = c->rate_cap[i];
    }
    h->q_head = (h->q_head + 1) % HEAD_QUEUE;
    h->q_len--;
  }
}

/* The rate the axis wants at the end of this sub-step, before the limits. */
static double
desired_vel (const axis_state *s, const cs_head_axis_config *a, cs_head_dynamics d,
    double dt)
{
  switch (d) {
    case CS_HEAD_FIRST_ORDER:
      if (s->mode == MODE_POSITION)
        return (s->sp - s->pos) / a->tau;
      return s->vel + (s->sp - s->vel) * fmin (1.0, dt / a->tau);
    case CS_HEAD_INTEGRATOR:
      if (s->mode == MODE_POSITION)
        return (s->sp - s->pos) / fmax (a->tau, dt);
      return s->sp;
    case CS_HEAD_SECOND_ORDER:
    default:{
      double acc;
      if (s->mode == MODE_POSITION)
        acc = a->wn * a->wn * (s->sp - s->pos) - 2.0 * a->zeta * a->wn * s->vel;
      else
        acc = 2.0 * a->zeta * a->wn * (s->sp - s->vel);
      return s->vel + acc * dt;
    }
  }
}

static void
axis_substep (axis_state *s, const cs_head_axis_config *a, cs_head_dynamics d, double dt)
{
  double v = desired_vel (s, a, d, dt);
  if (a->max_accel > 0)
    v = clampd (v, s->vel - a->max_accel * dt, s->vel + a->max_accel * dt);
  double vmax = a->max_rate;
  if (s->mode == MODE_POSITION && s->rate_cap > 0.0 && s->rate_cap < vmax)
    vmax = s->rate_cap;
  s->vel = clampd (v, -vmax, vmax);
  s->pos += s->vel * dt;
  if (s->pos <= a->min_angle || s->pos >= a->max_angle) {
    s->pos = clampd (s->pos, a->min_angle, a->max_angle);
    s->vel = 0.0;                      /* hard stop at the mechanical limit */
  }
}

cs_status
cs_head_step (cs_head *h, double dt)
{
  if (!h || !isfinite (dt) || dt <= 0.0 || dt > 10.0)
    return CS_ERR_ARG;
  double remaining = dt;
  while (remaining > 1e-12) {
    double sub = remaining < HEAD_SUBSTEP ? remaining : HEAD_SUBSTEP;
    apply_due (h);
    for (int i = 0; i < 2; i++)
      axis_substep (&h->ax[i], axis_cfg (h, i), h->cfg.dynamics, sub);
    h->time += sub;
    remaining -= sub;
    tick (h);
    record (h);
  }
  apply_due (h);
  return CS_OK;
}

cs_head_pose
cs_head_get_pose (const cs_head *h)
{
  cs_head_pose p = {0};
  p.pan = shown_pos (h, CS_AXIS_PAN);
  p.tilt = shown_pos (h, CS_AXIS_TILT);
  p.pan_rate = shown_rate (h, CS_AXIS_PAN);
  p.tilt_rate = shown_rate (h, CS_AXIS_TILT);
  p.time = h->time;
  p.moving = fabs (p.pan_rate) > 1e-3 || fabs (p.tilt_rate) > 1e-3;
  return p;
}

static double
quantise (double v, double q)
{
  return q > 0 ? q * round (v / q) : v;
}

cs_head_pose
cs_head_get_report (cs_head *h)
{
  double age = h->cfg.report_delay;
  if (h->cfg.report_jitter > 0) {
    uint32_t x = h->rng;              /* xorshift32 */
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    h->rng = x;
    age += h->cfg.report_jitter * (x / 4294967296.0);
  }
  cs_head_pose p = cs_head_get_pose (h);
  if (age > 0) {
    /* the newest recorded sub-step at or before time − age (or the oldest kept) */
    const double when = h->time - age;
    for (int n = 1; n <= h->h_len; n++) {
      const history_entry *e = &h->hist[(h->h_next - n + HEAD_HISTORY) % HEAD_HISTORY];
      if (e->time <= when + 1e-12 || n == h->h_len) {
        p.pan = e->pos[0];
        p.tilt = e->pos[1];
        p.pan_rate = e->vel[0];
        p.tilt_rate = e->vel[1];
        p.time = e->time;
        break;
      }
    }
  }
  p.pan = quantise (p.pan, h->cfg.quantum);
  p.tilt = quantise (p.tilt, h->cfg.quantum);
  p.moving = fabs (p.pan_rate) > 1e-3 || fabs (p.tilt_rate) > 1e-3;
  return p;
}

const cs_head_config *
cs_head_get_config (const cs_head *h)
{
  return &h->cfg;
}

/* ---- head-model strings ------------------------------------------------------------ */

static void
seterr (char *err, size_t len, const char *fmt, ...)
{
  if (!err || !len)
    return;
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (err, len, fmt, ap);
  va_end (ap);
}

static bool
parse_num (const char *v, double *out)
{
  char *end = NULL;
  errno = 0;
  double d = strtod (v, &end);
  if (end == v || *end || errno || !isfinite (d))
    return false;
  *out = d;
  return true;
}

/* Sets an axis field by name (wn, zeta, tau, rate, accel, min, max). */
static bool
set_axis (cs_head_axis_config *a, const char *name, double d)
{
  if (!strcmp (name, "wn"))
    a->wn = d;
  else if (!strcmp (name, "zeta"))
    a->zeta = d;
  else if (!strcmp (name, "tau"))
    a->tau = d;
  else if (!strcmp (name, "rate"))
    a->max_rate = d;
  else if (!strcmp (name, "accel"))
    a->max_accel = d;
  else if (!strcmp (name, "min"))
    a->min_angle = d;
  else if (!strcmp (name, "max"))
    a->max_angle = d;
  else
    return false;
  return true;
}

static char *
trim (char *s)
{
  while (isspace ((unsigned char) *s))
    s++;
  char *e = s + strlen (s);
  while (e > s && isspace ((unsigned char) e[-1]))
    *--e = '\0';
  return s;
}

/* One key=value pair onto *c; false with the reason in err. */
static bool
apply_pair (cs_head_config *c, char *key, char *val, char *err, size_t errlen)
{
  double d = 0;
  const bool num = parse_num (val, &d);
  if (!strcmp (key, "dynamics") || !strcmp (key, "model")) {
    if (!strcmp (val, "second-order"))
      c->dynamics = CS_HEAD_SECOND_ORDER;
    else if (!strcmp (val, "first-order"))
      c->dynamics = CS_HEAD_FIRST_ORDER;
    else if (!strcmp (val, "integrator"))
      c->dynamics = CS_HEAD_INTEGRATOR;
    else
      goto bad_value;
    return true;
  }
  if (!strcmp (key, "table")) {
    if (!strcmp (val, "linear"))
      c->speed_table = CS_HEAD_TABLE_LINEAR;
    else if (!strcmp (val, "pelco"))
      c->speed_table = CS_HEAD_TABLE_PELCO;
    else
      goto bad_value;
    return true;
  }
  if (!strcmp (key, "command")) {
    if (!strcmp (val, "abs"))
      c->position_only = true;
    else if (!strcmp (val, "vel"))
      c->position_only = false;
    else
      goto bad_value;
    return true;
  }
  if (!strcmp (key, "position-only")) {
    if (!strcmp (val, "1") || !strcmp (val, "true"))
      c->position_only = true;
    else if (!strcmp (val, "0") || !strcmp (val, "false"))
      c->position_only = false;
    else
      goto bad_value;
    return true;
  }
  const char *axis = NULL;
  if (!strncmp (key, "pan-", 4))
    axis = "pan";
  else if (!strncmp (key, "tilt-", 5))
    axis = "tilt";
  const char *field = axis ? key + strlen (axis) + 1 : key;
  if ((!strcmp (field, "accel")) && !strcmp (val, "off")) {
    d = 0;
  } else if (!num) {
    goto bad_value;
  }
  {
    cs_head_axis_config tmp = c->pan;
    if (set_axis (&tmp, field, d)) {
      if (!axis || !strcmp (axis, "pan"))
        set_axis (&c->pan, field, d);
      if (!axis || !strcmp (axis, "tilt"))
        set_axis (&c->tilt, field, d);
      return true;
    }
  }
  if (axis)
    goto bad_key;
  if (!strcmp (key, "latency") || !strcmp (key, "dead-time"))
    c->latency = d;
  else if (!strcmp (key, "quantum"))
    c->quantum = d;
  else if (!strcmp (key, "report-delay"))
    c->report_delay = d;
  else if (!strcmp (key, "steps"))
    c->step_rate = d;
  else if (!strcmp (key, "steps-phase"))
    c->step_phase = d;
  else if (!strcmp (key, "jitter"))
    c->report_jitter = d;
  else if (!strcmp (key, "seed")) {
    if (d < 0 || d > 4294967295.0 || d != floor (d))
      goto bad_value;
    c->seed = (uint32_t) d;
  } else
    goto bad_key;
  return true;

bad_key:
  seterr (err, errlen, "unknown head-model key '%s'", key);
  return false;
bad_value:
  seterr (err, errlen, "bad value '%s' for head-model key '%s'", val, key);
  return false;
}

cs_status
cs_head_config_parse (cs_head_config *cfg, const char *spec, char *err, size_t errlen)
{
  if (!cfg)
    return CS_ERR_ARG;
  if (err && errlen)
    err[0] = '\0';
  if (!spec)
    return CS_OK;
  char *buf = strdup (spec);
  if (!buf)
    return CS_ERR_NOMEM;
  cs_head_config c = *cfg;
  cs_status st = CS_OK;
  char *save = NULL;
  for (char *tok = strtok_r (buf, ",", &save); tok; tok = strtok_r (NULL, ",", &save)) {
    char *pair = trim (tok);
    if (!*pair)
      continue;
    char *eq = strchr (pair, '=');
    if (!eq) {
      seterr (err, errlen, "head-model pair '%s' is not key=value", pair);
      st = CS_ERR_FORMAT;
      break;
    }
    *eq = '\0';
    char *key = trim (pair), *val = trim (eq + 1);
    if (!apply_pair (&c, key, val, err, errlen)) {
      st = CS_ERR_FORMAT;
      break;
    }
  }
  free (buf);
  if (st == CS_OK && cs_head_config_validate (&c) != CS_OK) {
    seterr (err, errlen, "head model out of range (see colorservo/head.h): '%s'", spec);
    st = CS_ERR_FORMAT;
  }
  if (st == CS_OK)
    *cfg = c;
  return st;
}
