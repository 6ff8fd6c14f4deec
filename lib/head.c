/* colorservo — simulated pan-tilt head; see colorservo/head.h for the model. */
#include "colorservo/head.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define HEAD_SUBSTEP 0.001
#define HEAD_QUEUE 64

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

struct cs_head {
  cs_head_config cfg;
  axis_state ax[2];
  double time;
  pending_cmd queue[HEAD_QUEUE];
  int q_head, q_len;
};

void
cs_head_config_default (cs_head_config *cfg)
{
  memset (cfg, 0, sizeof *cfg);
  cs_head_axis_config a = { .wn = 12.0, .zeta = 0.8, .max_rate = 120.0,
    .max_accel = 600.0, .min_angle = -170.0, .max_angle = 170.0 };
  cfg->pan = a;
  a.min_angle = -60.0;
  a.max_angle = 60.0;
  cfg->tilt = a;
  cfg->latency = 0.04;
}

static bool
axis_config_ok (const cs_head_axis_config *a)
{
  return isfinite (a->wn) && a->wn > 0 && isfinite (a->zeta) && a->zeta > 0 &&
      isfinite (a->max_rate) && a->max_rate > 0 && isfinite (a->max_accel) &&
      a->max_accel > 0 && isfinite (a->min_angle) && isfinite (a->max_angle) &&
      a->max_angle > a->min_angle;
}

cs_status
cs_head_create (const cs_head_config *cfg, cs_head **out)
{
  if (!cfg || !out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!axis_config_ok (&cfg->pan) || !axis_config_ok (&cfg->tilt) ||
      !isfinite (cfg->latency) || cfg->latency < 0 || cfg->latency > 1.0)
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

void
cs_head_reset (cs_head *h)
{
  memset (h->ax, 0, sizeof h->ax);
  for (int i = 0; i < 2; i++) {
    h->ax[i].mode = MODE_POSITION;
    h->ax[i].pos = clampd (0.0, axis_cfg (h, i)->min_angle, axis_cfg (h, i)->max_angle);
    h->ax[i].sp = h->ax[i].pos;
  }
  h->time = 0.0;
  h->q_head = h->q_len = 0;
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

cs_status
cs_head_move (cs_head *h, double pan_rate, double tilt_rate)
{
  if (!h || !isfinite (pan_rate) || !isfinite (tilt_rate))
    return CS_ERR_ARG;
  return enqueue (h, MODE_VELOCITY,
      clampd (pan_rate, -h->cfg.pan.max_rate, h->cfg.pan.max_rate),
      clampd (tilt_rate, -h->cfg.tilt.max_rate, h->cfg.tilt.max_rate), 0.0, 0.0);
}

cs_status
cs_head_stop (cs_head *h)
{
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

static void
axis_substep (axis_state *s, const cs_head_axis_config *a, double dt)
{
  double acc;
  if (s->mode == MODE_POSITION)
    acc = a->wn * a->wn * (s->sp - s->pos) - 2.0 * a->zeta * a->wn * s->vel;
  else
    acc = 2.0 * a->zeta * a->wn * (s->sp - s->vel);
  acc = clampd (acc, -a->max_accel, a->max_accel);
  double vmax = a->max_rate;
  if (s->mode == MODE_POSITION && s->rate_cap > 0.0 && s->rate_cap < vmax)
    vmax = s->rate_cap;
  s->vel = clampd (s->vel + acc * dt, -vmax, vmax);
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
      axis_substep (&h->ax[i], axis_cfg (h, i), sub);
    h->time += sub;
    remaining -= sub;
  }
  apply_due (h);
  return CS_OK;
}

cs_head_pose
cs_head_get_pose (const cs_head *h)
{
  cs_head_pose p = {0};
  p.pan = h->ax[CS_AXIS_PAN].pos;
  p.tilt = h->ax[CS_AXIS_TILT].pos;
  p.pan_rate = h->ax[CS_AXIS_PAN].vel;
  p.tilt_rate = h->ax[CS_AXIS_TILT].vel;
  p.time = h->time;
  p.moving = fabs (p.pan_rate) > 1e-3 || fabs (p.tilt_rate) > 1e-3;
  return p;
}

const cs_head_config *
cs_head_get_config (const cs_head *h)
{
  return &h->cfg;
}
