/* colorservo — a closed-loop plant for servo tests and the simulator: the simulated
 * head (head.h) carrying a pinhole camera (camera.h) that looks at a spherical target
 * moving on a 3D trajectory; each frame it yields what the detection stage would
 * report (centre, radius; cs_target) with Gaussian pixel noise and random dropouts,
 * plus the ground truth.
 *
 * Frames and angles as in locate.h (x right, y up, z forward at pan = tilt = 0; pan
 * + right, tilt + up, degrees). The target's image: centre = projection of the
 * sphere centre; radius = f_x·R / √(d² − R²) (the silhouette of a sphere of radius R at
 * centre distance d, on-axis); not visible when behind the camera or the centre falls
 * outside the frame.
 *
 * Trajectories (t = seconds since reset):
 *   CS_TRAJ_STATIC  p(t) = p0
 *   CS_TRAJ_LINEAR  p(t) = p0 + v·t                          (pass-by)
 *   CS_TRAJ_APPROACH p(t) = p0 + v̂·amp·sin(ω·t)               (approach / recede along
 *                                                              the unit vector v̂)
 *   CS_TRAJ_CIRCLE  p(t) = p0 + amp·(cos ω·t, sin ω·t, 0)     (frontal circle)
 */
#ifndef COLORSERVO_PLANT_H
#define COLORSERVO_PLANT_H

#include "colorservo/common.h"
#include "colorservo/camera.h"
#include "colorservo/head.h"
#include "colorservo/target.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  CS_TRAJ_STATIC = 0,
  CS_TRAJ_LINEAR,
  CS_TRAJ_APPROACH,
  CS_TRAJ_CIRCLE,
} cs_traj_type;

typedef struct {
  cs_traj_type type;
  double p0[3];       /* m */
  double v[3];        /* m/s (LINEAR) or direction (APPROACH) */
  double amp;         /* m (APPROACH, CIRCLE), ≥ 0 */
  double omega;       /* rad/s (APPROACH, CIRCLE) */
} cs_trajectory;

typedef struct {
  cs_head_config head;
  cs_camera camera;
  cs_trajectory traj;
  double target_diameter;  /* m, > 0 */
  double noise_px;         /* σ of the measured centre, px, ≥ 0 */
  double noise_radius;     /* σ of the measured radius, px, ≥ 0 */
  double dropout;          /* probability a frame reports the target lost, [0, 1] */
  double initial_pan, initial_tilt;  /* deg: the head starts there, at rest */
  uint64_t seed;           /* noise / dropout seed */
} cs_plant_config;

/* Ground truth of one frame. */
typedef struct {
  double t;                /* s */
  double pos[3];           /* target centre, m, world */
  double distance;         /* m */
  double azimuth, elevation;  /* deg, true direction of the target */
  double u, v;             /* true image centre, px */
  double radius;           /* true image radius, px */
  double alpha, beta;      /* deg, true angles off the optical axis (eq. 16–17) */
  bool visible;
  cs_head_pose pose;       /* head pose at this frame */
} cs_plant_truth;

typedef struct cs_plant cs_plant;

/* Defaults: default head, 640×480 with f = 800 px, a 0.2 m ball passing by at 3 m at
 * 1.5 m/s (LINEAR from (−1.5, 0, 3)), noise 0.3 px / 0.2 px, no dropouts, seed 1. */
void cs_plant_config_default (cs_plant_config *cfg);
/* CS_ERR_ARG for a bad head/camera/trajectory/noise configuration. */
cs_status cs_plant_create (const cs_plant_config *cfg, cs_plant **out);
void cs_plant_destroy (cs_plant *p);
/* Time 0, head at the initial pose, noise sequence restarted from the seed. */
void cs_plant_reset (cs_plant *p);

/* The head, for commands (cs_head_goto / cs_head_move) — owned by the plant. */
cs_head *cs_plant_head (cs_plant *p);
/* Advances time, head and target by dt seconds (0 < dt ≤ 10). */
cs_status cs_plant_step (cs_plant *p, double dt);
/* What the camera sees now: *meas (noisy, lost on dropout or when not visible) and,
 * when truth is not NULL, the ground truth. */
cs_status cs_plant_observe (cs_plant *p, cs_target *meas, cs_plant_truth *truth);
/* Target position on the trajectory at time t (m). */
cs_status cs_trajectory_eval (const cs_trajectory *tr, double t, double pos[3]);
double cs_plant_time (const cs_plant *p);

/* Deterministic standard normal from a 64-bit state (splitmix64 + Box–Muller). */
double cs_plant_gauss (uint64_t *state);

#ifdef __cplusplus
}
#endif
#endif
