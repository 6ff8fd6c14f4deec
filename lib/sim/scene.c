/* colorservo — scene renderer of the simulated pan-tilt camera; see colorservo/scene.h.
 *
 * Per frame: the lighting schedule gives the lamp and ambient spectra and intensities;
 * every material's white-balanced camera response to each light is computed once
 * (eq. 1 body term, Σ_λ e·r·f_c); then each pixel casts one ray. Background pixels hit
 * the room box (three divisions), look their material up in a procedural tile
 * pattern, get the face's Lambertian factor and the sphere's cast shadow; pixels
 * inside the sphere's bounding box also test the sphere and, when it is hit, shade it
 * with body + highlight. Noise (table of normal deviates indexed by a counter-based
 * generator), gamma and quantisation go through look-up tables.
 */
#include "colorservo/scene.h"
#include "colorservo/spectra.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* Materials: 0 is the target, then the room's palette, then the distractors. */
enum {
  MAT_TARGET = 0,
  MAT_NEUTRAL8,
  MAT_NEUTRAL65,
  MAT_WHITE,
  MAT_NEUTRAL5,
  MAT_FOLIAGE,
  MAT_BLUESKY,
  MAT_YELLOWGREEN,
  MAT_NEUTRAL35,
  MAT_WOOD,
  MAT_PURPLISH,
  MAT_DISTRACT0,  /* CS_SCENE_MAX_DISTRACTORS of them */
  MAT_N = MAT_DISTRACT0 + CS_SCENE_MAX_DISTRACTORS
};

static const char *const room_palette[MAT_DISTRACT0] = {
  [MAT_TARGET] = NULL,
  [MAT_NEUTRAL8] = "cc:neutral 8 (.23 D)",
  [MAT_NEUTRAL65] = "cc:neutral 6.5 (.44 D)",
  [MAT_WHITE] = "cc:white 9.5 (.05 D)",
  [MAT_NEUTRAL5] = "cc:neutral 5 (.70 D)",
  [MAT_FOLIAGE] = "cc:foliage",
  [MAT_BLUESKY] = "cc:blue sky",
  [MAT_YELLOWGREEN] = "cc:yellow green",
  [MAT_NEUTRAL35] = "cc:neutral 3.5 (1.05 D)",
  [MAT_WOOD] = "cc:dark skin",
  [MAT_PURPLISH] = "cc:purplish blue",
};

/* Hue-alike distractors, taken in order, skipping the target's own reflectance. */
static const char *const distractor_names[] = {
  "pmc:Caucasian", "cc:orange", "cc:light skin", "pmc:Carrot", "cc:moderate red",
  "pmc:Oriental", "cc:orange yellow", "cc:red",
};

/* Distractor patches on the far wall: x0, x1, y0, y1 (m). */
static const float distractor_rects[CS_SCENE_MAX_DISTRACTORS][4] = {
  {-1.60f, -1.15f, -0.35f, 0.20f},
  {1.05f, 1.40f, 0.10f, 0.45f},
  {-0.75f, -0.45f, 0.55f, 0.90f},
  {0.45f, 0.80f, -0.75f, -0.40f},
  {-2.45f, -2.00f, 0.35f, 0.75f},
  {2.00f, 2.40f, -0.55f, -0.20f},
};

enum { FACE_FRONT, FACE_BACK, FACE_LEFT, FACE_RIGHT, FACE_FLOOR, FACE_CEIL, N_FACES };

#define NOISE_TABLE 65536
#define GAMMA_LUT 16384
#define SIGMA_LUT 1024

struct cs_scene {
  cs_scene_config cfg;
  double refl[MAT_N][CS_SPECTRA_N];
  double lamp_spd[CS_SPECTRA_N], amb_spd[CS_SPECTRA_N], win_spd[CS_SPECTRA_N];
  double wb[3];
  double ccm[9];              /* colour-correction matrix (identity when off) */
  double light[3];            /* normalised world direction towards the lamp */
  double sun[3];              /* normalised world direction towards the window's sun */
  double radius;              /* m */
  float *noise;               /* NOISE_TABLE standard normal deviates */
  uint8_t gamma[GAMMA_LUT];
  float sigma[SIGMA_LUT];     /* noise deviation for a linear value */
};

/* ---------------------------------------------------------------- helpers */

static uint64_t
splitmix64 (uint64_t *x)
{
  uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

static double
clampd (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

static bool
finite3 (const double v[3])
{
  return isfinite (v[0]) && isfinite (v[1]) && isfinite (v[2]);
}

static bool
name_ok (const char *buf, cs_spectra_kind kind)
{
  double tmp[CS_SPECTRA_N];
  if (memchr (buf, '\0', CS_SCENE_NAME_LEN) == NULL)
    return false;
  return cs_spectra_get (kind, buf, tmp) == CS_OK;
}

static void
set_name (char *dst, const char *src)
{
  snprintf (dst, CS_SCENE_NAME_LEN, "%s", src);
}

const char *
cs_trajectory_name (cs_trajectory t)
{
  static const char *const n[CS_TRAJ_N] = {"static", "pass-by", "approach", "figure-eight"};
  return ((int) t >= 0 && t < CS_TRAJ_N) ? n[t] : NULL;
}

const char *
cs_lighting_name (cs_lighting l)
{
  static const char *const n[CS_LIGHT_N] = {"steady", "lights-off", "temperature-sweep",
    "flicker"};
  return ((int) l >= 0 && l < CS_LIGHT_N) ? n[l] : NULL;
}

/* ---------------------------------------------------------------- config */

void
cs_scene_config_default (cs_scene_config *cfg)
{
  if (!cfg)
    return;
  memset (cfg, 0, sizeof *cfg);
  cs_scene_config_set_camera (cfg, 640, 480, 60.0);
  cfg->target_diameter = 0.2;
  set_name (cfg->target_reflectance, "cc:red");
  cfg->trajectory = CS_TRAJ_PASS_BY;
  cfg->center[0] = 0.0;
  cfg->center[1] = 0.0;
  cfg->center[2] = 3.0;
  cfg->amplitude = 1.0;
  cfg->period = 8.0;
  cfg->room_half_width = 3.0;
  cfg->room_front = 6.0;
  cfg->room_back = 1.5;
  cfg->floor_y = -1.3;
  cfg->ceiling_y = 1.5;
  cfg->n_distractors = 4;
  set_name (cfg->lamp, "FL2");
  set_name (cfg->ambient, "D65");
  set_name (cfg->white_ref, "D65");
  cfg->light_dir[0] = -0.45;
  cfg->light_dir[1] = 0.75;
  cfg->light_dir[2] = -0.5;
  cfg->lamp_intensity = 0.75;
  cfg->ambient_intensity = 0.35;
  cfg->specular = 0.6;
  cfg->shininess = 60.0;
  cfg->lighting = CS_LIGHT_STEADY;
  cfg->event_time = 4.0;
  cfg->off_duration = 0.0;
  cfg->off_level = 0.0;
  cfg->off_ambient = 1.0;
  set_name (cfg->window, "D50");
  cfg->window_intensity = 0.0;
  cfg->window_dir[0] = -0.7;
  cfg->window_dir[1] = 0.6;
  cfg->window_dir[2] = -0.3;
  cfg->window_rect[0] = 4.0;
  cfg->window_rect[1] = 5.8;
  cfg->window_rect[2] = 0.3;
  cfg->window_rect[3] = 1.4;
  cfg->cct_start = 3000.0;
  cfg->cct_end = 7500.0;
  cfg->sweep_duration = 8.0;
  cfg->flicker_hz = 100.0;
  cfg->flicker_depth = 0.3;
  cfg->exposure_time = 1.0 / 120.0;
  cfg->colour_correction = true;
  cfg->exposure = 1.0;
  cfg->noise_shot = 1.0 / 3000.0;
  cfg->noise_read = 0.003;
  cfg->seed = 1;
}

cs_status
cs_scene_config_set_camera (cs_scene_config *cfg, int width, int height, double hfov)
{
  if (!cfg || width < 8 || width > 8192 || height < 8 || height > 8192 ||
      !(hfov > 1.0 && hfov < 170.0))
    return CS_ERR_ARG;
  cfg->width = width;
  cfg->height = height;
  cfg->fx = cfg->fy = (width / 2.0) / tan (hfov * DEG / 2.0);
  cfg->cx = (width - 1) / 2.0;
  cfg->cy = (height - 1) / 2.0;
  return CS_OK;
}

/* The box the target's centre stays in: lo[3], hi[3] (world m). */
static void
trajectory_extent (const cs_scene_config *c, double lo[3], double hi[3])
{
  double a = c->amplitude, ex[3] = {0, 0, 0};
  switch (c->trajectory) {
    case CS_TRAJ_PASS_BY: ex[0] = a; break;
    case CS_TRAJ_APPROACH: ex[0] = 0.25 * a; ex[2] = a; break;
    case CS_TRAJ_FIGURE_EIGHT: ex[0] = a; ex[1] = 0.5 * a; break;
    default: break;
  }
  for (int i = 0; i < 3; i++) {
    lo[i] = c->center[i] - ex[i];
    hi[i] = c->center[i] + ex[i];
  }
}

cs_status
cs_scene_config_validate (const cs_scene_config *c)
{
  if (!c)
    return CS_ERR_ARG;
  if (c->width < 8 || c->width > 8192 || c->height < 8 || c->height > 8192)
    return CS_ERR_ARG;
  if (!(c->fx > 0.0 && c->fy > 0.0 && isfinite (c->fx) && isfinite (c->fy)) ||
      !isfinite (c->cx) || !isfinite (c->cy))
    return CS_ERR_ARG;
  if (!(c->target_diameter >= 0.01 && c->target_diameter <= 2.0))
    return CS_ERR_ARG;
  if ((int) c->trajectory < 0 || c->trajectory >= CS_TRAJ_N ||
      (int) c->lighting < 0 || c->lighting >= CS_LIGHT_N)
    return CS_ERR_ARG;
  if (!finite3 (c->center) || !(c->amplitude >= 0.0 && c->amplitude <= 5.0) ||
      !(c->period > 0.0 && c->period < 1e6))
    return CS_ERR_ARG;
  if (!(c->room_half_width > 0.5 && c->room_half_width < 100.0) ||
      !(c->room_front > 0.5 && c->room_front < 100.0) ||
      !(c->room_back > 0.2 && c->room_back < 100.0) ||
      !(c->floor_y < -0.2 && c->floor_y > -100.0) ||
      !(c->ceiling_y > 0.2 && c->ceiling_y < 100.0))
    return CS_ERR_ARG;
  /* the target stays inside the room and well in front of the camera */
  double lo[3], hi[3], r = c->target_diameter / 2.0;
  trajectory_extent (c, lo, hi);
  if (lo[0] - r <= -c->room_half_width || hi[0] + r >= c->room_half_width ||
      lo[1] - r <= c->floor_y || hi[1] + r >= c->ceiling_y ||
      hi[2] + r >= c->room_front || lo[2] - r < 0.3)
    return CS_ERR_ARG;
  if (c->n_distractors < 0 || c->n_distractors > CS_SCENE_MAX_DISTRACTORS)
    return CS_ERR_ARG;
  if (!name_ok (c->target_reflectance, CS_SPECTRA_REFLECTANCE) ||
      !name_ok (c->lamp, CS_SPECTRA_ILLUMINANT) ||
      !name_ok (c->ambient, CS_SPECTRA_ILLUMINANT) ||
      !name_ok (c->white_ref, CS_SPECTRA_ILLUMINANT))
    return CS_ERR_ARG;
  double l = sqrt (c->light_dir[0] * c->light_dir[0] + c->light_dir[1] * c->light_dir[1] +
      c->light_dir[2] * c->light_dir[2]);
  if (!finite3 (c->light_dir) || !(l > 1e-6))
    return CS_ERR_ARG;
  if (!(c->lamp_intensity >= 0.0 && c->lamp_intensity <= 100.0) ||
      !(c->ambient_intensity >= 0.0 && c->ambient_intensity <= 100.0) ||
      !(c->specular >= 0.0 && c->specular <= 10.0) ||
      !(c->shininess >= 1.0 && c->shininess <= 10000.0))
    return CS_ERR_ARG;
  if (!(c->event_time >= 0.0 && c->event_time < 1e6) ||
      !(c->off_duration >= 0.0 && c->off_duration < 1e6) ||
      !(c->off_level >= 0.0 && c->off_level <= 1.0) ||
      !(c->off_ambient >= 0.0 && c->off_ambient <= 1.0) ||
      !(c->cct_start >= 1000.0 && c->cct_start <= 25000.0) ||
      !(c->cct_end >= 1000.0 && c->cct_end <= 25000.0) ||
      !(c->sweep_duration > 0.0 && c->sweep_duration < 1e6) ||
      !(c->flicker_hz > 0.0 && c->flicker_hz < 1e5) ||
      !(c->flicker_depth >= 0.0 && c->flicker_depth <= 1.0) ||
      !(c->exposure_time > 0.0 && c->exposure_time <= 1.0))
    return CS_ERR_ARG;
  if (!name_ok (c->window, CS_SPECTRA_ILLUMINANT) ||
      !(c->window_intensity >= 0.0 && c->window_intensity <= 100.0))
    return CS_ERR_ARG;
  double wl = sqrt (c->window_dir[0] * c->window_dir[0] +
      c->window_dir[1] * c->window_dir[1] + c->window_dir[2] * c->window_dir[2]);
  const double *wr = c->window_rect;
  if (!finite3 (c->window_dir) || !(wl > 1e-6) || !(c->window_dir[0] < -1e-3 * wl) ||
      !(wr[0] > -c->room_back && wr[0] < wr[1] && wr[1] < c->room_front) ||
      !(wr[2] > c->floor_y && wr[2] < wr[3] && wr[3] < c->ceiling_y))
    return CS_ERR_ARG;
  if (!(c->exposure > 0.0 && c->exposure <= 100.0) ||
      !(c->noise_shot >= 0.0 && c->noise_shot <= 0.1) ||
      !(c->noise_read >= 0.0 && c->noise_read <= 0.2))
    return CS_ERR_ARG;
  return CS_OK;
}

/* ---------------------------------------------------------------- create */

cs_status
cs_scene_create (const cs_scene_config *cfg, cs_scene **out)
{
  if (!out || cs_scene_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_scene *s = calloc (1, sizeof *s);
  if (!s)
    return CS_ERR_NOMEM;
  s->noise = malloc (NOISE_TABLE * sizeof (float));
  if (!s->noise) {
    free (s);
    return CS_ERR_NOMEM;
  }
  s->cfg = *cfg;
  s->radius = cfg->target_diameter / 2.0;

  cs_spectra_get (CS_SPECTRA_REFLECTANCE, cfg->target_reflectance, s->refl[MAT_TARGET]);
  for (int m = 1; m < MAT_DISTRACT0; m++)
    cs_spectra_get (CS_SPECTRA_REFLECTANCE, room_palette[m], s->refl[m]);
  int k = 0;
  for (size_t i = 0; i < sizeof distractor_names / sizeof distractor_names[0] &&
      k < CS_SCENE_MAX_DISTRACTORS; i++) {
    if (strcmp (distractor_names[i], cfg->target_reflectance) == 0)
      continue;
    cs_spectra_get (CS_SPECTRA_REFLECTANCE, distractor_names[i], s->refl[MAT_DISTRACT0 + k]);
    k++;
  }

  double ref[CS_SPECTRA_N];
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, cfg->white_ref, ref);
  if (cs_spectra_white_balance (ref, s->wb) != CS_OK) {
    cs_scene_destroy (s);
    return CS_ERR_ARG;
  }
  for (int i = 0; i < 9; i++)
    s->ccm[i] = (i % 4 == 0) ? 1.0 : 0.0;
  if (cfg->colour_correction && cs_spectra_colour_matrix (ref, s->ccm) != CS_OK) {
    cs_scene_destroy (s);
    return CS_ERR_ARG;
  }
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, cfg->lamp, s->lamp_spd);
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, cfg->ambient, s->amb_spd);
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, cfg->window, s->win_spd);

  double l = sqrt (cfg->light_dir[0] * cfg->light_dir[0] +
      cfg->light_dir[1] * cfg->light_dir[1] + cfg->light_dir[2] * cfg->light_dir[2]);
  for (int i = 0; i < 3; i++)
    s->light[i] = cfg->light_dir[i] / l;
  double wn = sqrt (cfg->window_dir[0] * cfg->window_dir[0] +
      cfg->window_dir[1] * cfg->window_dir[1] + cfg->window_dir[2] * cfg->window_dir[2]);
  for (int i = 0; i < 3; i++)
    s->sun[i] = cfg->window_dir[i] / wn;

  /* Normal deviates (Box-Muller) from a generator seeded by the scene seed. */
  uint64_t st = cfg->seed ^ 0x5CE4E5B9D1B54A32ull;
  for (int i = 0; i < NOISE_TABLE; i += 2) {
    double u1 = ((splitmix64 (&st) >> 11) + 1.0) / 9007199254740993.0;
    double u2 = (splitmix64 (&st) >> 11) / 9007199254740992.0;
    double rr = sqrt (-2.0 * log (u1));
    s->noise[i] = (float) (rr * cos (2.0 * M_PI * u2));
    s->noise[i + 1] = (float) (rr * sin (2.0 * M_PI * u2));
  }
  for (int i = 0; i < GAMMA_LUT; i++)
    s->gamma[i] = cs_spectra_encode ((double) i / (GAMMA_LUT - 1));
  for (int i = 0; i < SIGMA_LUT; i++) {
    double v = (double) i / (SIGMA_LUT - 1) * 2.0;   /* 0 .. 2 */
    s->sigma[i] = (float) sqrt (cfg->noise_shot * v + cfg->noise_read * cfg->noise_read);
  }
  *out = s;
  return CS_OK;
}

void
cs_scene_destroy (cs_scene *s)
{
  if (!s)
    return;
  free (s->noise);
  free (s);
}

const cs_scene_config *
cs_scene_get_config (const cs_scene *s)
{
  return s ? &s->cfg : NULL;
}

/* ---------------------------------------------------------------- motion, light */

static void
target_at (const cs_scene_config *c, double t, double p[3])
{
  double a = c->amplitude, w = 2.0 * M_PI / c->period;
  p[0] = c->center[0];
  p[1] = c->center[1];
  p[2] = c->center[2];
  switch (c->trajectory) {
    case CS_TRAJ_PASS_BY: {
      /* one way (−A → +A) per period at a steady pace, easing into each turn */
      double tau = t / (2.0 * c->period);
      double tri = 1.0 - 4.0 * fabs (tau + 0.25 - floor (tau + 0.25) - 0.5);
      p[0] += a * sin (0.5 * M_PI * tri);
      break;
    }
    case CS_TRAJ_APPROACH:
      p[2] -= a * sin (w * t);
      p[0] += 0.25 * a * sin (0.5 * w * t);
      break;
    case CS_TRAJ_FIGURE_EIGHT:
      p[0] += a * sin (w * t);
      p[1] += 0.5 * a * sin (2.0 * w * t);
      break;
    default:
      break;
  }
}

cs_status
cs_scene_target_position (const cs_scene *s, double t, double world[3])
{
  if (!s || !world || !(t >= 0.0) || !isfinite (t))
    return CS_ERR_ARG;
  target_at (&s->cfg, t, world);
  return CS_OK;
}

static void
light_at (const cs_scene *s, double t, cs_scene_light *o)
{
  const cs_scene_config *c = &s->cfg;
  memset (o, 0, sizeof *o);
  o->lamp_intensity = c->lamp_intensity;
  o->ambient_intensity = c->ambient_intensity;
  o->window_intensity = c->window_intensity;
  o->lamp_on = true;
  switch (c->lighting) {
    case CS_LIGHT_LIGHTS_OFF:
      if (t >= c->event_time && (c->off_duration <= 0.0 ||
              t < c->event_time + c->off_duration)) {
        o->lamp_on = false;
        o->lamp_intensity = c->off_level * c->lamp_intensity;
        o->ambient_intensity = c->off_ambient * c->ambient_intensity;
      }
      break;
    case CS_LIGHT_TEMPERATURE_SWEEP: {
      double w = clampd ((t - c->event_time) / c->sweep_duration, 0.0, 1.0);
      o->cct = c->cct_start + w * (c->cct_end - c->cct_start);
      break;
    }
    case CS_LIGHT_FLICKER: {
      /* mean of 1 + d·sin(ωt) over the exposure [t, t + te] */
      double om = 2.0 * M_PI * c->flicker_hz, te = c->exposure_time;
      double m = (cos (om * t) - cos (om * (t + te))) / (om * te);
      o->lamp_intensity = c->lamp_intensity * (1.0 + c->flicker_depth * m);
      break;
    }
    default:
      break;
  }
  if (c->lighting == CS_LIGHT_TEMPERATURE_SWEEP)
    snprintf (o->name, sizeof o->name, "cct:%.0fK+%s", o->cct, c->ambient);
  else if (!o->lamp_on)
    snprintf (o->name, sizeof o->name, "off:%s", c->ambient);
  else if (c->lighting == CS_LIGHT_FLICKER)
    snprintf (o->name, sizeof o->name, "%s~%.0fHz+%s", c->lamp, c->flicker_hz, c->ambient);
  else
    snprintf (o->name, sizeof o->name, "%s+%s", c->lamp, c->ambient);
}

cs_status
cs_scene_light_at (const cs_scene *s, double t, cs_scene_light *out)
{
  if (!s || !out || !(t >= 0.0) || !isfinite (t))
    return CS_ERR_ARG;
  light_at (s, t, out);
  return CS_OK;
}

/* ---------------------------------------------------------------- geometry */

typedef struct {
  double r[3], u[3], f[3];   /* camera axes in the world */
} frame_axes;

static void
axes_for (double pan, double tilt, frame_axes *a)
{
  double sp = sin (pan * DEG), cp = cos (pan * DEG);
  double st = sin (tilt * DEG), ct = cos (tilt * DEG);
  a->f[0] = sp * ct; a->f[1] = st; a->f[2] = cp * ct;
  a->r[0] = cp; a->r[1] = 0.0; a->r[2] = -sp;
  a->u[0] = -sp * st; a->u[1] = ct; a->u[2] = -cp * st;
}

static double
dot3 (const double a[3], const double b[3])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void
to_cam (const frame_axes *a, const double w[3], double c[3])
{
  c[0] = dot3 (w, a->r);
  c[1] = dot3 (w, a->u);
  c[2] = dot3 (w, a->f);
}

cs_status
cs_scene_project (const cs_scene *s, double pan, double tilt, const double world[3],
    double cam[3], double *u, double *v)
{
  if (!s || !world || !isfinite (pan) || !isfinite (tilt) || !finite3 (world))
    return CS_ERR_ARG;
  frame_axes a;
  double c[3];
  axes_for (pan, tilt, &a);
  to_cam (&a, world, c);
  if (cam)
    memcpy (cam, c, sizeof c);
  double uu = NAN, vv = NAN;
  if (c[2] > 0.0) {
    uu = s->cfg.cx + s->cfg.fx * c[0] / c[2];
    vv = s->cfg.cy - s->cfg.fy * c[1] / c[2];
  }
  if (u)
    *u = uu;
  if (v)
    *v = vv;
  return CS_OK;
}

/* Conservative pixel box of the sphere (camera-frame centre c): the projection of the
 * enclosing cube's corners. Returns false when nothing can be in view. */
static bool
sphere_box (const cs_scene *s, const double c[3], int *x0, int *y0, int *x1, int *y1)
{
  const cs_scene_config *k = &s->cfg;
  double r = s->radius * 1.01;
  if (c[2] + r <= 1e-3)
    return false;
  if (c[2] - r <= 1e-3) {   /* straddles the image plane: whole frame */
    *x0 = 0; *y0 = 0; *x1 = k->width - 1; *y1 = k->height - 1;
    return true;
  }
  double umin = INFINITY, umax = -INFINITY, vmin = INFINITY, vmax = -INFINITY;
  for (int i = 0; i < 8; i++) {
    double x = c[0] + ((i & 1) ? r : -r);
    double y = c[1] + ((i & 2) ? r : -r);
    double z = c[2] + ((i & 4) ? r : -r);
    double uu = k->cx + k->fx * x / z, vv = k->cy - k->fy * y / z;
    umin = fmin (umin, uu); umax = fmax (umax, uu);
    vmin = fmin (vmin, vv); vmax = fmax (vmax, vv);
  }
  double a0 = floor (umin) - 1, a1 = ceil (umax) + 1, b0 = floor (vmin) - 1, b1 = ceil (vmax) + 1;
  if (a1 < 0 || b1 < 0 || a0 > k->width - 1 || b0 > k->height - 1)
    return false;
  *x0 = (int) fmax (a0, 0);
  *x1 = (int) fmin (a1, k->width - 1);
  *y0 = (int) fmax (b0, 0);
  *y1 = (int) fmin (b1, k->height - 1);
  return true;
}

/* Ray (camera frame, through pixel centre) vs sphere: distance t of the near hit, or
 * a negative value for a miss. */
static inline float
sphere_hit (float dx, float dy, const float c[3], float r2)
{
  float a = dx * dx + dy * dy + 1.0f;
  float b = dx * c[0] + dy * c[1] + c[2];
  float cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - r2;
  float disc = b * b - a * cc;
  if (disc < 0.0f || b <= 0.0f)
    return -1.0f;
  return (b - sqrtf (disc)) / a;
}

static void
fill_truth (const cs_scene *s, double t, double pan, double tilt, cs_scene_truth *o)
{
  const cs_scene_config *k = &s->cfg;
  frame_axes a;
  memset (o, 0, sizeof *o);
  o->time = t;
  o->pan = pan;
  o->tilt = tilt;
  target_at (k, t, o->world);
  axes_for (pan, tilt, &a);
  to_cam (&a, o->world, o->cam);
  if (o->cam[2] > 0.0) {
    o->u = k->cx + k->fx * o->cam[0] / o->cam[2];
    o->v = k->cy - k->fy * o->cam[1] / o->cam[2];
    o->radius = k->fx * s->radius / o->cam[2];
  } else {
    o->u = o->v = NAN;
  }
  light_at (s, t, &o->light);
}

/* Scans the sphere's box for pixels that see it: exact bbox and count. */
static void
scan_sphere (const cs_scene *s, cs_scene_truth *o)
{
  const cs_scene_config *k = &s->cfg;
  int x0, y0, x1, y1, n = 0;
  int bx0 = k->width, by0 = k->height, bx1 = -1, by1 = -1;
  float c[3] = {(float) o->cam[0], (float) o->cam[1], (float) o->cam[2]};
  float r2 = (float) (s->radius * s->radius);
  if (sphere_box (s, o->cam, &x0, &y0, &x1, &y1)) {
    for (int y = y0; y <= y1; y++) {
      float dy = (float) (-(y - k->cy) / k->fy);
      for (int x = x0; x <= x1; x++) {
        float dx = (float) ((x - k->cx) / k->fx);
        if (sphere_hit (dx, dy, c, r2) > 0.0f) {
          n++;
          if (x < bx0) bx0 = x;
          if (x > bx1) bx1 = x;
          if (y < by0) by0 = y;
          if (y > by1) by1 = y;
        }
      }
    }
  }
  o->pixels = n;
  o->visible = n > 0;
  if (n > 0) {
    o->bbox.x = bx0;
    o->bbox.y = by0;
    o->bbox.width = bx1 - bx0 + 1;
    o->bbox.height = by1 - by0 + 1;
  }
}

cs_status
cs_scene_truth_at (const cs_scene *s, double t, double pan, double tilt,
    cs_scene_truth *truth)
{
  if (!s || !truth || !(t >= 0.0) || !isfinite (t) || !isfinite (pan) || !isfinite (tilt))
    return CS_ERR_ARG;
  fill_truth (s, t, pan, tilt, truth);
  scan_sphere (s, truth);
  return CS_OK;
}

/* ---------------------------------------------------------------- texture */

static inline uint32_t
hash3 (int32_t i, int32_t j, int32_t f)
{
  uint32_t h = (uint32_t) i * 73856093u ^ (uint32_t) j * 19349663u ^ (uint32_t) f * 83492791u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}

#define TILE 0.5f
#define GROUT 0.015f

/* Material of a wall point with face coordinates (a, b) in metres. */
static inline int
wall_material (int face, float a, float b)
{
  float fa = a / TILE, fb = b / TILE;
  float ia = floorf (fa), ib = floorf (fb);
  float ra = (fa - ia) * TILE, rb = (fb - ib) * TILE;
  if (ra < GROUT || rb < GROUT)
    return face == FACE_FLOOR ? MAT_NEUTRAL35 : MAT_NEUTRAL5;
  uint32_t h = hash3 ((int32_t) ia, (int32_t) ib, face) % 100u;
  if (face == FACE_FLOOR)
    return h < 60 ? MAT_WOOD : (h < 85 ? MAT_NEUTRAL35 : MAT_NEUTRAL5);
  if (face == FACE_CEIL)
    return h < 85 ? MAT_WHITE : MAT_NEUTRAL8;
  if (h < 38) return MAT_NEUTRAL8;
  if (h < 58) return MAT_WHITE;
  if (h < 76) return MAT_NEUTRAL65;
  if (h < 81) return MAT_BLUESKY;
  if (h < 86) return MAT_FOLIAGE;
  if (h < 90) return MAT_YELLOWGREEN;
  if (h < 94) return MAT_PURPLISH;
  return MAT_NEUTRAL5;
}

/* ---------------------------------------------------------------- render */

/* Is the world point P in the window's beam? The ray P + s·D (D towards the sun,
 * D[0] < 0) must leave the room through the opening wr = z0, z1, y0, y1 in the left
 * wall x = −rw, and not pass the ball (centre S, radius R) on the way. */
static inline bool
in_window_beam (const float P[3], const float D[3], float rw, const float wr[4],
    const float S[3], float R)
{
  float sd = (-rw - P[0]) / D[0];
  if (!(sd > 0.0f))
    return false;
  float qz = P[2] + sd * D[2], qy = P[1] + sd * D[1];
  if (qz < wr[0] || qz > wr[1] || qy < wr[2] || qy > wr[3])
    return false;
  float w[3] = {S[0] - P[0], S[1] - P[1], S[2] - P[2]};
  float sl = w[0] * D[0] + w[1] * D[1] + w[2] * D[2];
  if (sl > 0.0f && sl < sd && w[0] * w[0] + w[1] * w[1] + w[2] * w[2] - sl * sl < R * R)
    return false;
  return true;
}

cs_status
cs_scene_render (cs_scene *s, double t, double pan, double tilt,
    uint8_t *out, int stride, cs_pixfmt format,
    uint8_t *mask, int mask_stride, cs_scene_truth *truth)
{
  return cs_scene_render_moving (s, t, pan, tilt, 0.0, 0.0, out, stride, format, mask,
      mask_stride, truth);
}

#define MAX_SUBPOSES 3   /* keeps a slewing frame under ~3x a still one */

cs_status
cs_scene_render_moving (cs_scene *s, double t, double pan, double tilt,
    double pan_rate, double tilt_rate, uint8_t *out, int stride, cs_pixfmt format,
    uint8_t *mask, int mask_stride, cs_scene_truth *truth)
{
  cs_pixlayout lay;
  if (!s || !out || cs_pixfmt_layout (format, &lay) != CS_OK)
    return CS_ERR_ARG;
  const cs_scene_config *k = &s->cfg;
  const int W = k->width, H = k->height;
  if (stride < W * lay.bpp || (mask && mask_stride < W))
    return CS_ERR_ARG;
  if (!(t >= 0.0) || !isfinite (t) || !isfinite (pan) || !isfinite (tilt) ||
      !(fabs (pan_rate) <= 1e4) || !(fabs (tilt_rate) <= 1e4))
    return CS_ERR_ARG;

  cs_scene_truth gt;
  fill_truth (s, t, pan, tilt, &gt);

  /* Per-material colours under the lights in force (eq. 1 body term, white-balanced,
   * lights normalised so that a white under either at intensity 1 has G = 1). */
  double lamp[CS_SPECTRA_N];
  if (k->lighting == CS_LIGHT_TEMPERATURE_SWEEP)
    cs_spectra_cct_light (gt.light.cct, lamp);
  else
    memcpy (lamp, s->lamp_spd, sizeof lamp);
  double wl[3], wa[3], ww[3];
  cs_spectra_camera_raw (NULL, lamp, wl);
  cs_spectra_camera_raw (NULL, s->amb_spd, wa);
  cs_spectra_camera_raw (NULL, s->win_spd, ww);
  const double *M = s->ccm;
  /* output G of a white under each light at intensity 1 (after balance and matrix) */
  double gl = M[3] * s->wb[0] * wl[0] + M[4] * s->wb[1] * wl[1] + M[5] * s->wb[2] * wl[2];
  double ga = M[3] * s->wb[0] * wa[0] + M[4] * s->wb[1] * wa[1] + M[5] * s->wb[2] * wa[2];
  double gw = M[3] * s->wb[0] * ww[0] + M[4] * s->wb[1] * ww[1] + M[5] * s->wb[2] * ww[2];
  double kl = gl > 0.0 ? k->exposure * gt.light.lamp_intensity / gl : 0.0;
  double ka = ga > 0.0 ? k->exposure * gt.light.ambient_intensity / ga : 0.0;
  double kw = gw > 0.0 ? k->exposure * gt.light.window_intensity / gw : 0.0;
  const bool win = kw > 0.0;
  float body_l[MAT_N][3], body_a[MAT_N][3], body_w[MAT_N][3], spec[3];
  for (int m = 0; m < MAT_N; m++) {
    double rl[3], ra[3], rw[3] = {0, 0, 0};
    cs_spectra_camera_raw (s->refl[m], lamp, rl);
    cs_spectra_camera_raw (s->refl[m], s->amb_spd, ra);
    if (win)
      cs_spectra_camera_raw (s->refl[m], s->win_spd, rw);
    for (int c = 0; c < 3; c++) {
      rl[c] *= s->wb[c];
      ra[c] *= s->wb[c];
      rw[c] *= s->wb[c];
    }
    for (int c = 0; c < 3; c++) {
      body_l[m][c] = (float) (kl * (M[3 * c] * rl[0] + M[3 * c + 1] * rl[1] + M[3 * c + 2] * rl[2]));
      body_a[m][c] = (float) (ka * (M[3 * c] * ra[0] + M[3 * c + 1] * ra[1] + M[3 * c + 2] * ra[2]));
      body_w[m][c] = (float) (kw * (M[3 * c] * rw[0] + M[3 * c + 1] * rw[1] + M[3 * c + 2] * rw[2]));
    }
  }
  for (int c = 0; c < 3; c++) {
    double w0 = s->wb[0] * wl[0], w1 = s->wb[1] * wl[1], w2 = s->wb[2] * wl[2];
    spec[c] = (float) (kl * k->specular * (M[3 * c] * w0 + M[3 * c + 1] * w1 + M[3 * c + 2] * w2));
  }

  /* Motion blur: the shutter is open over [t − te/2, t + te/2] while the head turns
   * at (pan_rate, tilt_rate); np sub-poses spread over the exposure are averaged
   * (one when the blur is under a pixel). The ground truth and mask are the pose at t. */
  const double te = k->exposure_time;
  double blur_px = (fabs (pan_rate) * k->fx + fabs (tilt_rate) * k->fy) * te * DEG;
  const int np = blur_px < 1.0 ? 1 : (blur_px < 4.0 ? 2 : MAX_SUBPOSES);
  frame_axes axs[MAX_SUBPOSES];
  float Lcs[MAX_SUBPOSES][3], Cs[MAX_SUBPOSES][3], Ucs[MAX_SUBPOSES][3], Wcs[MAX_SUBPOSES][3];
  int sbox[MAX_SUBPOSES][4];
  bool sphk[MAX_SUBPOSES];
  for (int kp = 0; kp < np; kp++) {
    double f = np == 1 ? 0.0 : (double) kp / (np - 1) - 0.5;
    double cam[3], lc[3], uc[3], wc[3];
    const double up[3] = {0.0, 1.0, 0.0};
    axes_for (pan + pan_rate * te * f, tilt + tilt_rate * te * f, &axs[kp]);
    to_cam (&axs[kp], s->light, lc);
    to_cam (&axs[kp], gt.world, cam);
    to_cam (&axs[kp], up, uc);
    to_cam (&axs[kp], s->sun, wc);
    for (int i = 0; i < 3; i++) {
      Wcs[kp][i] = (float) wc[i];
      Lcs[kp][i] = (float) lc[i];
      Cs[kp][i] = (float) cam[i];
      Ucs[kp][i] = (float) uc[i];
    }
    sphk[kp] = sphere_box (s, cam, &sbox[kp][0], &sbox[kp][1], &sbox[kp][2], &sbox[kp][3]);
  }
  const float L[3] = {(float) s->light[0], (float) s->light[1], (float) s->light[2]};
  /* Lambertian factor of each room face (inward normals). */
  float face_k[N_FACES];
  face_k[FACE_FRONT] = fmaxf (0.0f, -L[2]);
  face_k[FACE_BACK] = fmaxf (0.0f, L[2]);
  face_k[FACE_LEFT] = fmaxf (0.0f, L[0]);
  face_k[FACE_RIGHT] = fmaxf (0.0f, -L[0]);
  face_k[FACE_FLOOR] = fmaxf (0.0f, L[1]);
  face_k[FACE_CEIL] = fmaxf (0.0f, -L[1]);
  /* hemispherical ambient, brighter from above: 0.75 + 0.25·(n·up) */
  float face_a[N_FACES] = {0.75f, 0.75f, 0.75f, 0.75f, 1.0f, 0.5f};
  /* the window's beam: Lambertian factor per face (the left wall, which holds the
   * opening, faces away from it) */
  const float D[3] = {(float) s->sun[0], (float) s->sun[1], (float) s->sun[2]};
  const float WR[4] = {(float) k->window_rect[0], (float) k->window_rect[1],
    (float) k->window_rect[2], (float) k->window_rect[3]};
  float face_w[N_FACES];
  face_w[FACE_FRONT] = fmaxf (0.0f, -D[2]);
  face_w[FACE_BACK] = fmaxf (0.0f, D[2]);
  face_w[FACE_LEFT] = fmaxf (0.0f, D[0]);
  face_w[FACE_RIGHT] = fmaxf (0.0f, -D[0]);
  face_w[FACE_FLOOR] = fmaxf (0.0f, D[1]);
  face_w[FACE_CEIL] = fmaxf (0.0f, -D[1]);
  const float RW = (float) k->room_half_width, RF = (float) k->room_front;
  const float RB = (float) k->room_back, FY = (float) k->floor_y, CY = (float) k->ceiling_y;
  const float S[3] = {(float) gt.world[0], (float) gt.world[1], (float) gt.world[2]};
  const float R = (float) s->radius, R2 = R * R;
  const float C0[3] = {(float) gt.cam[0], (float) gt.cam[1], (float) gt.cam[2]};
  const bool lit = gt.light.lamp_intensity > 0.0;
  const int nd = k->n_distractors;

  int bx0 = 0, by0 = 0, bx1 = -1, by1 = -1;
  bool sph = sphere_box (s, gt.cam, &bx0, &by0, &bx1, &by1);
  for (int kp = 0; kp < np; kp++) {
    if (!sphk[kp])
      continue;
    if (!sph) {
      bx0 = sbox[kp][0]; by0 = sbox[kp][1]; bx1 = sbox[kp][2]; by1 = sbox[kp][3];
      sph = true;
      continue;
    }
    bx0 = sbox[kp][0] < bx0 ? sbox[kp][0] : bx0;
    by0 = sbox[kp][1] < by0 ? sbox[kp][1] : by0;
    bx1 = sbox[kp][2] > bx1 ? sbox[kp][2] : bx1;
    by1 = sbox[kp][3] > by1 ? sbox[kp][3] : by1;
  }
  int hx0 = W, hy0 = H, hx1 = -1, hy1 = -1, npix = 0;

  /* Noise: a counter-based stream per (seed, time). */
  uint64_t tb;
  memcpy (&tb, &t, sizeof tb);
  uint64_t ns = k->seed * 0x9E3779B97F4A7C15ull ^ tb;
  splitmix64 (&ns);
  const float *noise = s->noise;
  const float *sig = s->sigma;
  const uint8_t *gam = s->gamma;
  const float half_shin = (float) k->shininess;
  const float penumbra = 0.012f;   /* lamp's angular size, rad */

  const float ifx = (float) (1.0 / k->fx), ify = (float) (1.0 / k->fy);
  for (int y = 0; y < H; y++) {
    uint8_t *row = out + (size_t) y * stride;
    uint8_t *mrow = mask ? mask + (size_t) y * mask_stride : NULL;
    const float dyc = -((float) y - (float) k->cy) * ify;
    /* world ray at x: d = dxc·r + dyc·u + f, linear in x (per sub-pose) */
    float d0s[MAX_SUBPOSES][3], dds[MAX_SUBPOSES][3];
    bool sph_rows[MAX_SUBPOSES];
    for (int kp = 0; kp < np; kp++) {
      const frame_axes *ax = &axs[kp];
      for (int i = 0; i < 3; i++) {
        d0s[kp][i] = (float) (-k->cx * ifx * ax->r[i] + dyc * ax->u[i] + ax->f[i]);
        dds[kp][i] = (float) (ifx * ax->r[i]);
      }
      sph_rows[kp] = sphk[kp] && y >= sbox[kp][1] && y <= sbox[kp][3];
    }
    const bool sph_row = sph && y >= by0 && y <= by1;
    uint64_t rnd = 0;
    int rnd_left = 0;
    for (int x = 0; x < W; x++) {
      float col[3] = {0, 0, 0};
      bool hit = false;
      if (sph_row && x >= bx0 && x <= bx1 &&
          sphere_hit (((float) x - (float) k->cx) * ifx, dyc, C0, R2) > 0.0f) {
        hit = true;   /* the centre ray at the pose of t sees the ball: mask, truth */
        npix++;
        if (x < hx0) hx0 = x;
        if (x > hx1) hx1 = x;
        if (y < hy0) hy0 = y;
        if (y > hy1) hy1 = y;
      }
      for (int kp = 0; kp < np; kp++) {
      const float *C = Cs[kp], *Lc = Lcs[kp], *Uc = Ucs[kp], *d0 = d0s[kp], *dd = dds[kp];
      const float *Wc = Wcs[kp];
      float cov = 0.0f, scol[3] = {0, 0, 0}, pc[3];
      if (sph_rows[kp] && x >= sbox[kp][0] && x <= sbox[kp][2]) {
        /* centre ray decides the mask; the centre plus four sub-pixel rays give the
         * coverage that blends the silhouette with the background (anti-aliasing) */
        float dxc = ((float) x - (float) k->cx) * ifx;
        float th = sphere_hit (dxc, dyc, C, R2);
        float hx = dxc, hy = dyc, ht = th;
        int nsub = th > 0.0f;
        for (int q = 0; q < 4; q++) {
          float sx = dxc + ((q & 1) ? 0.25f : -0.25f) * ifx;
          float sy = dyc + ((q & 2) ? 0.25f : -0.25f) * ify;
          float t2 = sphere_hit (sx, sy, C, R2);
          if (t2 > 0.0f) {
            nsub++;
            if (ht <= 0.0f) {
              hx = sx;
              hy = sy;
              ht = t2;
            }
          }
        }
        if (ht > 0.0f) {
          cov = nsub / 5.0f;
          float p[3] = {ht * hx, ht * hy, ht};
          float n[3] = {(p[0] - C[0]) / R, (p[1] - C[1]) / R, (p[2] - C[2]) / R};
          float ndl = n[0] * Lc[0] + n[1] * Lc[1] + n[2] * Lc[2];
          float kb = ndl > 0.0f ? ndl : 0.0f, ks = 0.0f;
          float amb = 0.75f + 0.25f * (n[0] * Uc[0] + n[1] * Uc[1] + n[2] * Uc[2]);
          if (lit && ndl > 0.0f) {
            /* Blinn-Phong: h = normalise(l + v), v = −p/|p| */
            float pl = sqrtf (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            float h[3] = {Lc[0] - p[0] / pl, Lc[1] - p[1] / pl, Lc[2] - p[2] / pl};
            float hl = sqrtf (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
            float ndh = (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl;
            if (ndh > 0.0f)
              ks = powf (ndh, half_shin);
          }
          float kwb = 0.0f;
          if (win) {
            float ndw = n[0] * Wc[0] + n[1] * Wc[1] + n[2] * Wc[2];
            if (ndw > 0.0f) {
              const frame_axes *ax = &axs[kp];
              float P[3];
              for (int i = 0; i < 3; i++)
                P[i] = (float) (p[0] * ax->r[i] + p[1] * ax->u[i] + p[2] * ax->f[i]);
              if (in_window_beam (P, D, RW, WR, S, R))
                kwb = ndw;
            }
          }
          for (int c = 0; c < 3; c++)
            scol[c] = kb * body_l[MAT_TARGET][c] + amb * body_a[MAT_TARGET][c] + ks * spec[c]
                + kwb * body_w[MAT_TARGET][c];
        }
      }
      if (cov >= 1.0f) {
        pc[0] = scol[0];
        pc[1] = scol[1];
        pc[2] = scol[2];
      } else {
        float d[3] = {d0[0] + x * dd[0], d0[1] + x * dd[1], d0[2] + x * dd[2]};
        /* nearest room face along d */
        float tx = d[0] > 0.0f ? RW / d[0] : (d[0] < 0.0f ? -RW / d[0] : INFINITY);
        float ty = d[1] > 0.0f ? CY / d[1] : (d[1] < 0.0f ? FY / d[1] : INFINITY);
        float tz = d[2] > 0.0f ? RF / d[2] : (d[2] < 0.0f ? -RB / d[2] : INFINITY);
        int face;
        float th, a, b;
        if (tz <= tx && tz <= ty) {
          th = tz;
          face = d[2] > 0.0f ? FACE_FRONT : FACE_BACK;
          a = th * d[0];
          b = th * d[1];
        } else if (tx <= ty) {
          th = tx;
          face = d[0] > 0.0f ? FACE_RIGHT : FACE_LEFT;
          a = th * d[2];
          b = th * d[1];
        } else {
          th = ty;
          face = d[1] > 0.0f ? FACE_CEIL : FACE_FLOOR;
          a = th * d[0];
          b = th * d[2];
        }
        int m = -1;
        if (face == FACE_FRONT) {
          for (int i = 0; i < nd; i++) {
            const float *q = distractor_rects[i];
            if (a >= q[0] && a <= q[1] && b >= q[2] && b <= q[3]) {
              m = MAT_DISTRACT0 + i;
              break;
            }
          }
        }
        if (m < 0)
          m = wall_material (face, a, b);
        float kb = face_k[face], ka_f = face_a[face];
        if (kb > 0.0f && lit) {
          /* cast shadow: does the ray from P towards the lamp pass the sphere? */
          float w[3] = {S[0] - th * d[0], S[1] - th * d[1], S[2] - th * d[2]};
          float sl = w[0] * L[0] + w[1] * L[1] + w[2] * L[2];
          if (sl > 0.0f) {
            float d2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2] - sl * sl;
            float pw = penumbra * sl;
            float edge = R + pw;
            if (d2 < edge * edge) {
              float f = (sqrtf (d2) - (R - pw)) / (2.0f * pw);
              kb *= f < 0.0f ? 0.0f : (f > 1.0f ? 1.0f : f);
            }
          }
        }
        float kwf = 0.0f;
        if (win && face_w[face] > 0.0f) {
          const float P[3] = {th * d[0], th * d[1], th * d[2]};
          if (in_window_beam (P, D, RW, WR, S, R))
            kwf = face_w[face];
        }
        for (int c = 0; c < 3; c++)
          pc[c] = cov * scol[c] + (1.0f - cov) * (kb * body_l[m][c] + ka_f * body_a[m][c]
              + kwf * body_w[m][c]);
      }
      for (int c = 0; c < 3; c++)
        col[c] += pc[c];
      }   /* sub-poses */
      if (np > 1)
        for (int c = 0; c < 3; c++)
          col[c] *= 1.0f / np;
      if (mrow)
        mrow[x] = hit ? 255 : 0;
      /* sensor: shot + read noise on the linear value, gamma, 8 bits */
      uint8_t *px = row + x * lay.bpp;
      const int off[3] = {lay.r, lay.g, lay.b};
      for (int c = 0; c < 3; c++) {
        if (rnd_left == 0) {
          rnd = splitmix64 (&ns);
          rnd_left = 4;
        }
        float n = noise[rnd & 0xffff];
        rnd >>= 16;
        rnd_left--;
        float v = col[c];
        int si = (int) (v * (SIGMA_LUT - 1) * 0.5f);
        si = si < 0 ? 0 : (si >= SIGMA_LUT ? SIGMA_LUT - 1 : si);
        v += sig[si] * n;
        int gi = (int) (v * (GAMMA_LUT - 1) + 0.5f);
        gi = gi < 0 ? 0 : (gi >= GAMMA_LUT ? GAMMA_LUT - 1 : gi);
        px[off[c]] = gam[gi];
      }
      if (lay.bpp == 4)
        px[6 - lay.r - lay.g - lay.b] = 255;
    }
  }

  if (truth) {
    gt.pixels = npix;
    gt.visible = npix > 0;
    if (npix > 0) {
      gt.bbox.x = hx0;
      gt.bbox.y = hy0;
      gt.bbox.width = hx1 - hx0 + 1;
      gt.bbox.height = hy1 - hy0 + 1;
    }
    *truth = gt;
  }
  return CS_OK;
}
