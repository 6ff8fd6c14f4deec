/* colorservo — a physically plausible scene seen by a simulated pan-tilt camera.
 *
 * The camera sits at the world origin on a pan-tilt head. World frame: x right, y up,
 * z forward (the view at pan = tilt = 0). Pan turns the camera towards +x (positive
 * pan = right), tilt towards +y (positive tilt = up); the camera's axes in the world
 * are forward f = (sin p·cos t, sin t, cos p·cos t), right r = (cos p, 0, −sin p),
 * up u = (−sin p·sin t, cos t, −cos p·sin t); a world point P has camera coordinates
 * (P·r, P·u, P·f) (camera frame: x right, y up, z forward). Pinhole projection:
 *
 *   u = cx + fx · x_c / z_c,   v = cy − fy · y_c / z_c
 *
 * with pixel centres at integer coordinates (pixel (0,0) covers [−0.5, 0.5]²), so an
 * image centred principal point is cx = (width − 1)/2, cy = (height − 1)/2. Turning
 * the head by Δpan moves a far object by ≈ −fx·tan(Δpan) px (left for a right turn).
 *
 * The scene: a room (a box around the camera) whose walls, floor and ceiling carry a
 * procedural tile pattern of several measured reflectances, distractor patches of a
 * hue close to the target's (skin, orange, brown — not the target's reflectance) on
 * the far wall, and the target: a sphere of known diameter moving on a scripted 3D
 * trajectory. Light follows the dichromatic model (paper eq. 1):
 *
 *   ρ_c = k_b · Σ e·r·f_c + k_s · Σ e·f_c
 *
 * with a directional lamp (Lambertian body term k_b = max(0, n·l), a Blinn-Phong
 * highlight k_s = specular·(n·h)^shininess on the sphere, a cast shadow of the sphere
 * on the room) plus an ambient light of its own spectrum (body term only), sky-like:
 * brighter from above, a surface of normal n receives ambient·(0.75 + 0.25·n·up)
 * (walls 0.75, floor 1, ceiling 0.5), so the ball stays shaded with the lamp off.
 * The camera white-balances at a fixed reference light (D65 by default), applies its
 * colour-correction matrix (raw → linear sRGB, fitted at that light), adds sensor
 * noise (shot noise of variance noise_shot·v plus read noise of deviation noise_read,
 * on the linear value v, 1.0 = full scale), applies gamma 1/2.2 and quantises to 8
 * bits. Noise is deterministic for a (seed, time) pair. The ball's silhouette is
 * anti-aliased: an edge pixel blends ball and background by the fraction of five rays
 * (centre and four sub-pixel) that hit the ball; the mask and ground truth count
 * the pixels whose centre ray hits it.
 *
 * Optional window (window_intensity > 0): direct daylight of its own spectrum (window,
 * D50 by default: sunlight is warmer than the skylight ambient) entering through an
 * opening in the left wall (x = −room_half_width; window_rect = z0, z1, y0, y1) as a
 * parallel beam from window_dir (world direction towards the sun, x < 0). A point P
 * of the room is in the beam when the ray P + s·window_dir (s > 0) leaves through the
 * opening and does not pass the ball (the ball's shadow in the beam, hard-edged); it
 * then receives window_intensity·max(0, n·window_dir) (body term only, no highlight;
 * the ball too, with the same test at its surface point). The patch stays lit through
 * a lights-off: the scene then holds a bright daylight patch on part of the room while
 * the rest — and the ball, which with the default geometry never enters the beam —
 * is left to the dim ambient, so the scene's mean colour and level no longer follow
 * the light on the ball (a real room, not a uniform change a global von Kries or
 * gray-world correction undoes exactly).
 *
 * Illumination schedules (lighting): steady; lights-off (the lamp drops to
 * off_level at event_time — the room is left to the dimmer, differently coloured
 * ambient light, the paper's Fig. 8/17 — and comes back after off_duration if > 0;
 * while off the ambient is scaled by off_ambient: in a real room much of the diffuse
 * light is the lamp's own light inter-reflected off walls and ceiling, which goes
 * with it, so what remains on the ball can be several times dimmer; 1 keeps the
 * ambient unchanged);
 * temperature sweep (the lamp's spectrum goes from cct_start to cct_end K between
 * event_time and event_time + sweep_duration, spectra from cs_spectra_cct_light);
 * flicker (lamp intensity · (1 + depth·sin 2π·flicker_hz·t) averaged over the
 * exposure time: 100 Hz mains flicker aliased to the frame rate).
 */
#ifndef COLORSERVO_SCENE_H
#define COLORSERVO_SCENE_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  CS_TRAJ_STATIC = 0,    /* the target rests at `center` */
  CS_TRAJ_PASS_BY,       /* back and forth along x: center.x ± amplitude, one way per period */
  CS_TRAJ_APPROACH,      /* towards and away from the camera: z = center.z ± amplitude
                            (sinusoid of the period), with a slight sideways drift */
  CS_TRAJ_FIGURE_EIGHT,  /* x = A·sin ωt, y = (A/2)·sin 2ωt around center, ω = 2π/period */
  CS_TRAJ_N
} cs_trajectory;

typedef enum {
  CS_LIGHT_STEADY = 0,
  CS_LIGHT_LIGHTS_OFF,
  CS_LIGHT_TEMPERATURE_SWEEP,
  CS_LIGHT_FLICKER,
  CS_LIGHT_N
} cs_lighting;

#define CS_SCENE_NAME_LEN 32
#define CS_SCENE_MAX_DISTRACTORS 6

typedef struct {
  /* camera */
  int width, height;          /* px, 8 .. 8192 */
  double fx, fy, cx, cy;      /* px; fx, fy > 0 */
  /* target */
  double target_diameter;     /* m, 0.01 .. 2 */
  char target_reflectance[CS_SCENE_NAME_LEN]; /* embedded reflectance name */
  cs_trajectory trajectory;
  double center[3];           /* world m, trajectory centre (z > 0.5) */
  double amplitude;           /* m, 0 .. 5 */
  double period;              /* s, > 0 */
  /* room: a box around the camera */
  double room_half_width;     /* m, side walls at x = ±room_half_width (> 0.5) */
  double room_front;          /* m, far wall at z = room_front (> center.z + amplitude) */
  double room_back;           /* m, wall behind the camera at z = −room_back (> 0.2) */
  double floor_y, ceiling_y;  /* m, floor_y < −0.2 < 0.2 < ceiling_y */
  int n_distractors;          /* 0 .. CS_SCENE_MAX_DISTRACTORS patches on the far wall */
  /* light */
  char lamp[CS_SCENE_NAME_LEN];    /* embedded illuminant name of the directional lamp */
  char ambient[CS_SCENE_NAME_LEN]; /* embedded illuminant name of the ambient light */
  char white_ref[CS_SCENE_NAME_LEN]; /* illuminant the camera's white balance is fixed at */
  double light_dir[3];        /* world direction towards the lamp (normalised inside) */
  double lamp_intensity;      /* ≥ 0: a white facing the lamp gives lamp_intensity·exposure */
  double ambient_intensity;   /* ≥ 0 */
  double specular;            /* k_s scale of the highlight, 0 .. 10 */
  double shininess;           /* Blinn-Phong exponent, 1 .. 10000 */
  cs_lighting lighting;
  double event_time;          /* s: lights-off instant / sweep start */
  double off_duration;        /* s, lights-off: 0 = stays off */
  double off_level;           /* lamp intensity factor while off, 0 .. 1 */
  double off_ambient;         /* ambient intensity factor while off, 0 .. 1 (1: unchanged) */
  /* window: a spatially limited daylight beam through the left wall (see above) */
  char window[CS_SCENE_NAME_LEN]; /* embedded illuminant name of the window's light */
  double window_intensity;    /* 0 .. 100; 0 = no window */
  double window_dir[3];       /* world direction towards the sun, x < 0 (normalised inside) */
  double window_rect[4];      /* z0, z1, y0, y1 (m) of the opening in the left wall, inside
                                 the wall (−room_back < z0 < z1 < room_front,
                                 floor_y < y0 < y1 < ceiling_y) */
  double cct_start, cct_end;  /* K, 1000 .. 25000 */
  double sweep_duration;      /* s, > 0 */
  double flicker_hz;          /* > 0 */
  double flicker_depth;       /* 0 .. 1 */
  double exposure_time;       /* s, > 0 (flicker averaging) */
  /* sensor */
  bool colour_correction;     /* apply the camera's colour matrix fitted at white_ref
                                 (cs_spectra_colour_matrix), as a camera's pipeline does */
  double exposure;            /* linear gain, > 0 */
  double noise_shot;          /* variance per unit linear signal, 0 .. 0.1 */
  double noise_read;          /* std dev, linear, 0 .. 0.2 */
  uint64_t seed;
} cs_scene_config;

/* The lighting in force at a time. */
typedef struct {
  double lamp_intensity;      /* effective lamp intensity (schedule applied) */
  double ambient_intensity;   /* effective (off_ambient applied while the lamp is off) */
  double window_intensity;    /* the window's (constant; 0 without a window) */
  double cct;                 /* K of the lamp in a temperature sweep, 0 otherwise */
  bool lamp_on;               /* FALSE while a lights-off event holds */
  char name[80];              /* e.g. "FL2+D65", "off:D65", "cct:4500K+D65" */
} cs_scene_light;

/* Ground truth of one rendered frame. */
typedef struct {
  double time;                /* s */
  double pan, tilt;           /* deg, the pose rendered */
  double world[3];            /* target centre, world frame, m */
  double cam[3];              /* target centre, camera frame, m */
  double u, v;                /* px, projection of the centre (NaN when behind) */
  double radius;              /* px, fx · R / z_c (0 when behind) */
  cs_rect bbox;               /* px, bounding box of the disc, clipped (0×0 when unseen) */
  bool visible;               /* some of the target is in the image */
  int pixels;                 /* pixels whose centre sees the target */
  cs_scene_light light;
} cs_scene_truth;

typedef struct cs_scene cs_scene;

/* Defaults: 640×480, 60° horizontal field of view, a 0.2 m "cc:red" ball passing by
 * 3 m away (amplitude 1 m, 8 s per way), a 6 m deep room, 4 distractors, an FL2 lamp
 * above-left behind the camera with a D65 ambient at 0.35, white balance at D65,
 * steady light (event at 4 s), off_ambient 1, no window (window_intensity 0; when
 * enabled: "D50" through z 4.0..5.8 m, y 0.3..1.4 m, from (−0.7, 0.6, −0.3), which
 * lights a patch of the floor and the far wall's lower left, away from the ball's
 * paths), colour correction on, noise_shot 1/3000, noise_read 0.003, seed 1. */
void cs_scene_config_default (cs_scene_config *cfg);

/* Sets width, height and fx = fy = (width/2)/tan(hfov/2), cx = (width−1)/2,
 * cy = (height−1)/2. CS_ERR_ARG for NULL, sizes out of range or hfov ∉ (1, 170) deg. */
cs_status cs_scene_config_set_camera (cs_scene_config *cfg, int width, int height,
    double hfov_deg);

/* Checks a configuration: CS_ERR_ARG for any value out of its documented range or an
 * unknown spectrum name. */
cs_status cs_scene_config_validate (const cs_scene_config *cfg);

/* Creates a scene (copies cfg). Returns CS_ERR_ARG (invalid config, *out untouched),
 * CS_ERR_NOMEM. Destroy with cs_scene_destroy. */
cs_status cs_scene_create (const cs_scene_config *cfg, cs_scene **out);
void cs_scene_destroy (cs_scene *s);
const cs_scene_config *cs_scene_get_config (const cs_scene *s);

/* Target centre in the world frame at time t (s, ≥ 0). */
cs_status cs_scene_target_position (const cs_scene *s, double t, double world[3]);

/* The lighting schedule evaluated at time t. */
cs_status cs_scene_light_at (const cs_scene *s, double t, cs_scene_light *out);

/* World point → camera frame and pixel for a head pose (deg). Returns CS_ERR_ARG for
 * NULL; u, v are NaN when the point is behind the camera (z_c ≤ 0). */
cs_status cs_scene_project (const cs_scene *s, double pan, double tilt,
    const double world[3], double cam[3], double *u, double *v);

/* Ground truth at time t for a head pose without rendering the frame (bbox, pixels
 * and visible come from the same ray test the renderer uses). */
cs_status cs_scene_truth_at (const cs_scene *s, double t, double pan, double tilt,
    cs_scene_truth *truth);

/* Renders the frame at time t (s) for head pose pan, tilt (deg) into `out`
 * (width×height pixels of `format`, `stride` bytes per row; x/A bytes are set to
 * 255, row padding is left untouched). `mask` (optional, may be NULL) receives
 * 255 where the pixel centre sees the target and 0 elsewhere (`mask_stride` ≥ width).
 * `truth` (optional) receives the ground truth. The scene keeps caches between calls,
 * so calls on one scene must not run concurrently. Returns CS_ERR_ARG for NULL out,
 * a bad format, stride too small or a non-finite/negative t. */
cs_status cs_scene_render (cs_scene *s, double t, double pan, double tilt,
    uint8_t *out, int stride, cs_pixfmt format,
    uint8_t *mask, int mask_stride, cs_scene_truth *truth);

/* As cs_scene_render, for a head turning at pan_rate, tilt_rate (deg/s, |rate| ≤ 1e4)
 * during the exposure: the shutter is open over [t − exposure_time/2,
 * t + exposure_time/2] and the frame averages up to 3 sub-poses spread over it (motion
 * blur; one sub-pose when the blur is under a pixel). Mask and ground truth are those
 * of the pose (pan, tilt) at t. cs_scene_render is this with both rates 0. */
cs_status cs_scene_render_moving (cs_scene *s, double t, double pan, double tilt,
    double pan_rate, double tilt_rate, uint8_t *out, int stride, cs_pixfmt format,
    uint8_t *mask, int mask_stride, cs_scene_truth *truth);

/* Static names for enums ("pass-by", "lights-off", ...); NULL when out of range. */
const char *cs_trajectory_name (cs_trajectory t);
const char *cs_lighting_name (cs_lighting l);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_SCENE_H */
