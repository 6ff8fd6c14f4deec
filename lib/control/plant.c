/* colorservo — head + camera + moving target plant; see colorservo/plant.h. */
#include "colorservo/plant.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (180.0 / M_PI)

struct cs_plant {
  cs_plant_config cfg;
  cs_head *head;
  double t;
  uint64_t rng;
};

void
cs_plant_config_default (cs_plant_config *c)
{
  memset (c, 0, sizeof *c);
  cs_head_config_default (&c->head);
  c->camera.fx = c->camera.fy = 800.0;
  c->camera.cx = 319.5;
  c->camera.cy = 239.5;
  c->camera.width = 640;
  c->camera.height = 480;
  c->traj.type = CS_TRAJ_LINEAR;
  c->traj.p0[0] = -1.5;
  c->traj.p0[2] = 3.0;
  c->traj.v[0] = 1.5;
  c->target_diameter = 0.2;
  c->noise_px = 0.3;
  c->noise_radius = 0.2;
  c->dropout = 0.0;
  c->seed = 1;
}

static uint64_t
splitmix (uint64_t *s)
{
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

static double
uniform01 (uint64_t *s)
{
  return ((splitmix (s) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double
cs_plant_gauss (uint64_t *s)
{
  const double u1 = uniform01 (s), u2 = uniform01 (s);
  return sqrt (-2.0 * log (u1)) * cos (2.0 * M_PI * u2);
}

static bool
vec_fin (const double *v)
{
  return isfinite (v[0]) && isfinite (v[1]) && isfinite (v[2]);
}

static cs_status
traj_validate (const cs_trajectory *tr)
{
  if ((int) tr->type < CS_TRAJ_STATIC || tr->type > CS_TRAJ_CIRCLE || !vec_fin (tr->p0) ||
      !vec_fin (tr->v) || !isfinite (tr->amp) || tr->amp < 0 || !isfinite (tr->omega))
    return CS_ERR_ARG;
  if (tr->type == CS_TRAJ_APPROACH && hypot (hypot (tr->v[0], tr->v[1]), tr->v[2]) == 0.0)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_trajectory_eval (const cs_trajectory *tr, double t, double pos[3])
{
  if (!tr || !pos || !isfinite (t) || traj_validate (tr) != CS_OK)
    return CS_ERR_ARG;
  memcpy (pos, tr->p0, sizeof (double) * 3);
  switch (tr->type) {
    case CS_TRAJ_STATIC:
      break;
    case CS_TRAJ_LINEAR:
      for (int i = 0; i < 3; i++)
        pos[i] += tr->v[i] * t;
      break;
    case CS_TRAJ_APPROACH: {
      const double n = hypot (hypot (tr->v[0], tr->v[1]), tr->v[2]);
      const double s = tr->amp * sin (tr->omega * t);
      for (int i = 0; i < 3; i++)
        pos[i] += tr->v[i] / n * s;
      break;
    }
    case CS_TRAJ_CIRCLE:
      pos[0] += tr->amp * cos (tr->omega * t);
      pos[1] += tr->amp * sin (tr->omega * t);
      break;
  }
  return CS_OK;
}

cs_status
cs_plant_create (const cs_plant_config *cfg, cs_plant **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!cfg || cs_camera_validate (&cfg->camera) != CS_OK || traj_validate (&cfg->traj) != CS_OK ||
      !isfinite (cfg->target_diameter) || cfg->target_diameter <= 0 ||
      !isfinite (cfg->noise_px) || cfg->noise_px < 0 || !isfinite (cfg->noise_radius) ||
      cfg->noise_radius < 0 || !isfinite (cfg->dropout) || cfg->dropout < 0 ||
      cfg->dropout > 1 || !isfinite (cfg->initial_pan) || !isfinite (cfg->initial_tilt))
    return CS_ERR_ARG;
  cs_plant *p = calloc (1, sizeof *p);
  if (!p)
    return CS_ERR_NOMEM;
  p->cfg = *cfg;
  cs_status st = cs_head_create (&cfg->head, &p->head);
  if (st != CS_OK) {
    free (p);
    return st;
  }
  cs_plant_reset (p);
  *out = p;
  return CS_OK;
}

void
cs_plant_destroy (cs_plant *p)
{
  if (!p)
    return;
  cs_head_destroy (p->head);
  free (p);
}

void
cs_plant_reset (cs_plant *p)
{
  if (!p)
    return;
  cs_head_reset (p->head);
  /* bring the head to the initial pose and let it settle (at most 10 s; not before
   * the command's latency has passed: with a latency over 0.1 s the head had not
   * started when this loop saw it at rest, and a run began at pan 0) */
  if (p->cfg.initial_pan != 0.0 || p->cfg.initial_tilt != 0.0) {
    cs_head_goto (p->head, p->cfg.initial_pan, p->cfg.initial_tilt);
    for (int i = 0; i < 1000; i++) {
      cs_head_step (p->head, 0.01);
      cs_head_pose hp = cs_head_get_pose (p->head);
      if (i > 10 && (i - 10) * 0.01 > p->cfg.head.latency && !hp.moving)
        break;
    }
  }
  p->t = 0.0;
  p->rng = p->cfg.seed;
}

cs_head *
cs_plant_head (cs_plant *p)
{
  return p ? p->head : NULL;
}

double
cs_plant_time (const cs_plant *p)
{
  return p->t;
}

cs_status
cs_plant_step (cs_plant *p, double dt)
{
  if (!p)
    return CS_ERR_ARG;
  cs_status st = cs_head_step (p->head, dt);
  if (st == CS_OK)
    p->t += dt;
  return st;
}

cs_status
cs_plant_observe (cs_plant *p, cs_target *meas, cs_plant_truth *truth)
{
  if (!p || !meas)
    return CS_ERR_ARG;
  cs_plant_truth tr;
  memset (&tr, 0, sizeof tr);
  tr.t = p->t;
  tr.pose = cs_head_get_pose (p->head);
  cs_trajectory_eval (&p->cfg.traj, p->t, tr.pos);
  const double *P = tr.pos;
  tr.distance = sqrt (P[0] * P[0] + P[1] * P[1] + P[2] * P[2]);
  tr.azimuth = atan2 (P[0], P[2]) * DEG;
  tr.elevation = atan2 (P[1], hypot (P[0], P[2])) * DEG;

  const double pa = tr.pose.pan / DEG, ti = tr.pose.tilt / DEG;
  const double f[3] = { cos (ti) * sin (pa), sin (ti), cos (ti) * cos (pa) };
  const double r[3] = { cos (pa), 0.0, -sin (pa) };
  const double up[3] = { -sin (ti) * sin (pa), cos (ti), -sin (ti) * cos (pa) };
  double xc = 0, yc = 0, zc = 0;
  for (int i = 0; i < 3; i++) {
    xc += r[i] * P[i];
    yc += up[i] * P[i];
    zc += f[i] * P[i];
  }
  const cs_camera *cam = &p->cfg.camera;
  const double R = 0.5 * p->cfg.target_diameter;
  /* the noise sequence advances the same way every frame, visible or not */
  const double n1 = cs_plant_gauss (&p->rng), n2 = cs_plant_gauss (&p->rng);
  const double n3 = cs_plant_gauss (&p->rng);
  const double drop = uniform01 (&p->rng);
  if (zc > R && tr.distance > R) {
    tr.u = cam->cx + cam->fx * xc / zc;
    tr.v = cam->cy - cam->fy * yc / zc;
    tr.radius = cam->fx * R / sqrt (tr.distance * tr.distance - R * R);
    tr.alpha = atan (xc / zc) * DEG;
    tr.beta = atan (yc / zc) * DEG;
    tr.visible = tr.u >= 0 && tr.u <= cam->width - 1 && tr.v >= 0 && tr.v <= cam->height - 1;
  }
  if (truth)
    *truth = tr;
  if (!tr.visible || drop < p->cfg.dropout) {
    *meas = cs_target_lost ();
    return CS_OK;
  }
  cs_target m = cs_target_lost ();
  m.lost = false;
  m.cx = tr.u + p->cfg.noise_px * n1;
  m.cy = tr.v + p->cfg.noise_px * n2;
  m.radius = fmax (0.5, tr.radius + p->cfg.noise_radius * n3);
  m.major = m.minor = m.radius;
  m.angle = 0.0;
  m.area = M_PI * m.radius * m.radius;
  m.sigma_x = m.sigma_y = 0.5 * m.radius;
  m.bbox.x = (int) floor (m.cx - m.radius);
  m.bbox.y = (int) floor (m.cy - m.radius);
  m.bbox.width = m.bbox.height = (int) ceil (2.0 * m.radius) + 1;
  m.bbox = cs_rect_clip (m.bbox, cam->width, cam->height);
  m.confidence = 1.0;
  m.p_o = 0.5;
  m.lighting = 0;
  *meas = m;
  return CS_OK;
}
