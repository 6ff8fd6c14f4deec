/* colorservo — target position estimation (paper section 3.6).
 *
 * World frame: origin at the camera's centre of rotation, the platform kept
 * horizontal; x right, y up, z forward at pan = tilt = 0 (camera.h frame). Pan turns
 * about y (+ right), tilt about the camera's x axis (+ up). The camera's forward,
 * right and up vectors at (pan p, tilt t) are
 *   f = (cos t·sin p, sin t, cos t·cos p), r = (cos p, 0, −sin p),
 *   u = (−sin t·sin p, cos t, −sin t·cos p).
 * The target's ray in the camera, ((u_px − c_x)/f_x, (c_y − v_px)/f_y, 1), rotated into
 * the world gives azimuth = atan2(X, Z) and elevation = atan2(Y, √(X² + Z²)); for tilt
 * = 0 the azimuth is exactly pan + α (eq. 16), and (azimuth, elevation) = (pan + α,
 * tilt + β) to first order otherwise — the paper's "pose of the camera and orientation
 * angles of the target image", done exactly.
 * Distance from the known target size (similar triangles):
 *   d = f·D / (2·r)        f = √(f_x·f_y) px, D target diameter m, r fitted radius px
 * low-pass filtered (first order, time constant tau): d̄ ← d̄ + (dt/(tau + dt))·(d − d̄).
 * The 3D point is d̄ along the ray.
 */
#ifndef COLORSERVO_LOCATE_H
#define COLORSERVO_LOCATE_H

#include "colorservo/common.h"
#include "colorservo/camera.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  cs_camera camera;         /* intrinsics (validated) */
  double target_diameter;   /* D, m, > 0 */
  double tau;               /* distance low-pass time constant, s, ≥ 0 (0 = none) */
  double min_radius;        /* radii below this (px) are not used for distance, > 0 */
} cs_locate_config;

typedef struct {
  bool valid;               /* false: no measurement yet (or lost with no history) */
  bool lost;                /* this frame had no target; values are the last ones */
  double azimuth, elevation;  /* deg */
  double alpha, beta;       /* deg, eq. 16–17 */
  double distance;          /* m, filtered */
  double distance_raw;      /* m, this frame's f·D/(2r) (0 when unavailable) */
  double x, y, z;           /* m, world frame */
} cs_location;

typedef struct cs_locate cs_locate;

/* Defaults: 640×480 camera with 60° hfov, D = 0.2 m, tau = 0.2 s, min_radius 1 px. */
void cs_locate_config_default (cs_locate_config *cfg);
cs_status cs_locate_create (const cs_locate_config *cfg, cs_locate **out);
void cs_locate_destroy (cs_locate *loc);
void cs_locate_reset (cs_locate *loc);
/* Changes the configuration (the filter state is kept); CS_ERR_ARG keeps the old. */
cs_status cs_locate_set_config (cs_locate *loc, const cs_locate_config *cfg);

/* One frame: head pose (deg), target centre (px), fitted radius (px), dt (s, > 0; the
 * first frame initialises the filter). lost = true: only the last location is
 * returned (flagged lost). CS_ERR_ARG for NULL / non-finite inputs when not lost. */
cs_status cs_locate_step (cs_locate *loc, double pan, double tilt, double u_px,
    double v_px, double radius_px, double dt, bool lost, cs_location *out);

/* The pure geometry, no filter: direction (azimuth, elevation, deg) of pixel (u, v)
 * seen from a head at (pan, tilt). */
cs_status cs_locate_direction (const cs_camera *cam, double pan, double tilt, double u,
    double v, double *azimuth, double *elevation);
/* World point at distance d along the direction (azimuth, elevation). */
void cs_locate_point (double azimuth, double elevation, double d, double xyz[3]);

#ifdef __cplusplus
}
#endif
#endif
