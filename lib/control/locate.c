/* colorservo — target position estimation; see colorservo/locate.h. */
#include "colorservo/locate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (180.0 / M_PI)

struct cs_locate {
  cs_locate_config cfg;
  cs_location last;
  bool have_distance;
};

void
cs_locate_config_default (cs_locate_config *cfg)
{
  memset (cfg, 0, sizeof *cfg);
  cs_camera_from_hfov (640, 480, 60.0, &cfg->camera);
  cfg->target_diameter = 0.2;
  cfg->tau = 0.2;
  cfg->min_radius = 1.0;
}

static cs_status
validate (const cs_locate_config *c)
{
  if (!c || cs_camera_validate (&c->camera) != CS_OK || !isfinite (c->target_diameter) ||
      c->target_diameter <= 0 || !isfinite (c->tau) || c->tau < 0 ||
      !isfinite (c->min_radius) || c->min_radius <= 0)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_locate_create (const cs_locate_config *cfg, cs_locate **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_locate *l = calloc (1, sizeof *l);
  if (!l)
    return CS_ERR_NOMEM;
  l->cfg = *cfg;
  cs_locate_reset (l);
  *out = l;
  return CS_OK;
}

void
cs_locate_destroy (cs_locate *loc)
{
  free (loc);
}

void
cs_locate_reset (cs_locate *loc)
{
  if (!loc)
    return;
  memset (&loc->last, 0, sizeof loc->last);
  loc->last.lost = true;
  loc->have_distance = false;
}

cs_status
cs_locate_set_config (cs_locate *loc, const cs_locate_config *cfg)
{
  if (!loc || validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  loc->cfg = *cfg;
  return CS_OK;
}

cs_status
cs_locate_direction (const cs_camera *cam, double pan, double tilt, double u, double v,
    double *azimuth, double *elevation)
{
  if (!cam || !azimuth || !elevation || cs_camera_validate (cam) != CS_OK ||
      !isfinite (pan) || !isfinite (tilt) || !isfinite (u) || !isfinite (v))
    return CS_ERR_ARG;
  const double p = pan / DEG, t = tilt / DEG;
  const double xc = (u - cam->cx) / cam->fx, yc = (cam->cy - v) / cam->fy, zc = 1.0;
  const double f[3] = { cos (t) * sin (p), sin (t), cos (t) * cos (p) };
  const double r[3] = { cos (p), 0.0, -sin (p) };
  const double up[3] = { -sin (t) * sin (p), cos (t), -sin (t) * cos (p) };
  double w[3];
  for (int i = 0; i < 3; i++)
    w[i] = xc * r[i] + yc * up[i] + zc * f[i];
  *azimuth = atan2 (w[0], w[2]) * DEG;
  *elevation = atan2 (w[1], hypot (w[0], w[2])) * DEG;
  return CS_OK;
}

void
cs_locate_point (double azimuth, double elevation, double d, double xyz[3])
{
  const double a = azimuth / DEG, e = elevation / DEG;
  xyz[0] = d * cos (e) * sin (a);
  xyz[1] = d * sin (e);
  xyz[2] = d * cos (e) * cos (a);
}

cs_status
cs_locate_step (cs_locate *loc, double pan, double tilt, double u_px, double v_px,
    double radius_px, double dt, bool lost, cs_location *out)
{
  if (!loc || !out)
    return CS_ERR_ARG;
  if (lost) {
    loc->last.lost = true;
    loc->last.distance_raw = 0.0;
    *out = loc->last;
    return CS_OK;
  }
  if (!isfinite (radius_px) || !isfinite (dt))
    return CS_ERR_ARG;
  cs_location l = loc->last;
  const cs_camera *cam = &loc->cfg.camera;
  if (cs_locate_direction (cam, pan, tilt, u_px, v_px, &l.azimuth, &l.elevation) != CS_OK)
    return CS_ERR_ARG;
  cs_camera_pixel_to_angles (cam, u_px, v_px, &l.alpha, &l.beta);
  l.distance_raw = 0.0;
  if (radius_px >= loc->cfg.min_radius) {
    const double f = sqrt (cam->fx * cam->fy);
    const double d = f * loc->cfg.target_diameter / (2.0 * radius_px);   /* 3.6 */
    l.distance_raw = d;
    if (!loc->have_distance || loc->cfg.tau <= 0 || dt <= 0) {
      l.distance = d;
      loc->have_distance = true;
    } else {
      const double a = dt / (loc->cfg.tau + dt);                           /* low-pass */
      l.distance += a * (d - l.distance);
    }
  }
  l.valid = loc->have_distance;
  l.lost = false;
  double xyz[3] = { 0, 0, 0 };
  if (l.valid)
    cs_locate_point (l.azimuth, l.elevation, l.distance, xyz);
  l.x = xyz[0];
  l.y = xyz[1];
  l.z = xyz[2];
  loc->last = l;
  *out = l;
  return CS_OK;
}
