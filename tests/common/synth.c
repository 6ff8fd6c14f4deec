/* tests/common/synth.c — deterministic dichromatic test scenes (see synth.h). */
#include "synth.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

/* ---- small deterministic RNG (splitmix64; synth.h) -------------------------- */

typedef synth_rng rng_t;

static uint64_t
rng_next (rng_t *r)
{
  uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double
synth_rng_uniform (synth_rng *r)
{
  return (double) (rng_next (r) >> 11) * (1.0 / 9007199254740992.0);
}

double
synth_rng_gauss (synth_rng *r)
{
  double u1 = synth_rng_uniform (r), u2 = synth_rng_uniform (r);
  if (u1 < 1e-300)
    u1 = 1e-300;
  return sqrt (-2.0 * log (u1)) * cos (6.283185307179586 * u2);
}

/* Hash-based lattice value in [0,1) for value noise. */
static double
lattice (unsigned seed, int ix, int iy, int ch)
{
  rng_t r = { ((uint64_t) seed << 32) ^ ((uint64_t) (uint32_t) ix * 73856093u)
      ^ ((uint64_t) (uint32_t) iy * 19349663u) ^ ((uint64_t) ch * 83492791u) };
  rng_next (&r);
  return synth_rng_uniform (&r);
}

static double
value_noise (unsigned seed, double x, double y, int ch)
{
  int ix = (int) floor (x), iy = (int) floor (y);
  double fx = x - ix, fy = y - iy;
  fx = fx * fx * (3 - 2 * fx);
  fy = fy * fy * (3 - 2 * fy);
  double a = lattice (seed, ix, iy, ch), b = lattice (seed, ix + 1, iy, ch);
  double c = lattice (seed, ix, iy + 1, ch), d = lattice (seed, ix + 1, iy + 1, ch);
  return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
}

/* ---- lights ------------------------------------------------------------------ */

synth_light
synth_light_rgb (double r, double g, double b, double intensity)
{
  synth_light l = { { r, g, b }, intensity };
  return l;
}

synth_light
synth_light_kelvin (double kelvin, double intensity)
{
  double t = kelvin / 100.0, r, g, b;
  if (t < 10) t = 10;
  if (t > 400) t = 400;
  if (t <= 66) {
    r = 255;
    g = 99.4708025861 * log (t) - 161.1195681661;
    b = t <= 19 ? 0 : 138.5177312231 * log (t - 10) - 305.0447927307;
  } else {
    r = 329.698727446 * pow (t - 60, -0.1332047592);
    g = 288.1221695283 * pow (t - 60, -0.0755148492);
    b = 255;
  }
  r = r < 0 ? 0 : r > 255 ? 255 : r;
  g = g < 0 ? 0 : g > 255 ? 255 : g;
  b = b < 0 ? 0 : b > 255 ? 255 : b;
  double m = fmax (r, fmax (g, b));
  return synth_light_rgb (r / m, g / m, b / m, intensity);
}

synth_light
synth_light_neutral (double intensity)
{
  return synth_light_rgb (1, 1, 1, intensity);
}

synth_light
synth_light_warm (double intensity)
{
  return synth_light_kelvin (3000, intensity);
}

synth_light
synth_light_cool (double intensity)
{
  return synth_light_kelvin (7500, intensity);
}

/* ---- shading ----------------------------------------------------------------- */

void
synth_dichromatic (const double body[3], const synth_light *light, double shade,
    double spec, double out[3])
{
  for (int c = 0; c < 3; c++)
    out[c] = light->intensity * light->gain[c] * (body[c] * shade + spec);
}

uint8_t
synth_encode (double linear, double gamma)
{
  if (!(linear > 0))
    return 0;
  if (linear >= 1)
    return 255;
  double v = 255.0 * pow (linear, 1.0 / gamma) + 0.5;
  return (uint8_t) (v > 255 ? 255 : v);
}

static uint8_t
quantise (double linear, double gamma, double noise)
{
  double v = linear > 0 ? 255.0 * pow (linear > 1 ? 1 : linear, 1.0 / gamma) : 0;
  v += noise + 0.5;
  if (v < 0) return 0;
  if (v > 255) return 255;
  return (uint8_t) v;
}

static void
norm3 (const double in[3], double out[3])
{
  double n = sqrt (in[0] * in[0] + in[1] * in[1] + in[2] * in[2]);
  if (n < 1e-12) {
    out[0] = 0; out[1] = 0; out[2] = 1;
    return;
  }
  for (int i = 0; i < 3; i++)
    out[i] = in[i] / n;
}

/* Linear colour of the ball at pixel (x, y); returns 0 outside the disc. */
static int
ball_colour (const synth_scene *s, const double L[3], double x, double y, double out[3])
{
  double nx = (x - s->cx) / s->radius, ny = (y - s->cy) / s->radius;
  double rr = nx * nx + ny * ny;
  if (rr > 1.0)
    return 0;
  double nz = sqrt (1.0 - rr);
  /* image y points down, the light direction's y points up */
  double ndl = nx * L[0] - ny * L[1] + nz * L[2];
  double lambert = ndl > 0 ? ndl : 0;
  double shade = s->ambient + (1.0 - s->ambient) * lambert;
  /* Phong: r = 2 (n·L) n − L, v = (0, 0, 1) → r·v = 2 (n·L) nz − Lz */
  double rv = 2.0 * ndl * nz - L[2];
  double spec = (ndl > 0 && rv > 0) ? s->specular * pow (rv, s->shininess) : 0;
  synth_dichromatic (s->body, &s->light, shade, spec, out);
  return 1;
}

void
synth_scene_default (synth_scene *s, int width, int height)
{
  memset (s, 0, sizeof *s);
  s->width = width;
  s->height = height;
  s->cx = width / 2.0;
  s->cy = height / 2.0;
  s->radius = (width < height ? width : height) / 6.0;
  s->body[0] = 0.85; s->body[1] = 0.30; s->body[2] = 0.06;
  s->specular = 0.5;
  s->shininess = 30;
  s->light_dir[0] = -0.4; s->light_dir[1] = 0.5; s->light_dir[2] = 0.77;
  s->ambient = 0.25;
  s->light = synth_light_neutral (1.0);
  s->shadow = 0;
  s->shadow_dx = s->radius * 0.8;
  s->shadow_dy = s->radius * 0.9;
  s->shadow_depth = 0.6;
  s->n_distractors = 4;
  s->distractor_body[0] = 0.70; s->distractor_body[1] = 0.50; s->distractor_body[2] = 0.38;
  s->distractor_jitter = 0.15;
  s->distractor_radius = s->radius * 0.7;
  s->textured = 1;
  s->bg_level = 0.35;
  s->noise_sigma = 2.0;
  s->gamma = 2.2;
  s->seed = 1;
}

static int
scene_ok (const synth_scene *s)
{
  return s && s->width > 0 && s->height > 0 && s->radius > 0 && s->gamma > 0
      && s->n_distractors >= 0 && s->n_distractors <= 64;
}

int
synth_render (const synth_scene *s, uint8_t *rgb, int stride, uint8_t *mask,
    int mask_stride)
{
  if (!scene_ok (s) || !rgb || stride < 3 * s->width
      || (mask && mask_stride < s->width))
    return -1;

  double L[3];
  norm3 (s->light_dir, L);

  /* distractor discs, placed away from the ball and inside the frame */
  double dx[64], dy[64], dbody[64][3];
  int nd = 0;
  rng_t pr = { (uint64_t) s->seed * 0x2545F4914F6CDD1DULL + 17 };
  for (int k = 0; k < s->n_distractors; k++) {
    for (int tries = 0; tries < 200; tries++) {
      double x = s->distractor_radius
          + synth_rng_uniform (&pr) * (s->width - 2 * s->distractor_radius);
      double y = s->distractor_radius
          + synth_rng_uniform (&pr) * (s->height - 2 * s->distractor_radius);
      double ddx = x - s->cx, ddy = y - s->cy;
      double minsep = s->radius + s->distractor_radius + 2;
      if (ddx * ddx + ddy * ddy < minsep * minsep)
        continue;
      dx[nd] = x; dy[nd] = y;
      for (int c = 0; c < 3; c++) {
        double j = 1.0 + s->distractor_jitter * (2 * synth_rng_uniform (&pr) - 1);
        double v = s->distractor_body[c] * j;
        dbody[nd][c] = v > 1 ? 1 : v;
      }
      nd++;
      break;
    }
  }

  rng_t nr = { (uint64_t) (s->noise_seed ? s->noise_seed : s->seed)
      * 0x9E3779B97F4A7C15ULL + 0x1234567ULL };
  const double tex_scale = 1.0 / 24.0;
  double lit_bg = (L[2] > 0 ? L[2] : 0);  /* flat background facing the camera */
  double bg_shade = s->ambient + (1.0 - s->ambient) * lit_bg;

  for (int y = 0; y < s->height; y++) {
    uint8_t *row = rgb + (size_t) y * stride;
    uint8_t *mrow = mask ? mask + (size_t) y * mask_stride : NULL;
    for (int x = 0; x < s->width; x++) {
      double px = x + 0.5, py = y + 0.5, lin[3];
      int on_ball = ball_colour (s, L, px, py, lin);
      if (!on_ball) {
        double body[3];
        int in_d = 0;
        for (int k = 0; k < nd && !in_d; k++) {
          double ex = px - dx[k], ey = py - dy[k];
          if (ex * ex + ey * ey <= s->distractor_radius * s->distractor_radius) {
            /* mild shading across the disc so it is not a single colour */
            double f = 0.8 + 0.2 * (1.0 - (ex * ex + ey * ey)
                / (s->distractor_radius * s->distractor_radius));
            for (int c = 0; c < 3; c++)
              body[c] = dbody[k][c] * f;
            in_d = 1;
          }
        }
        if (!in_d) {
          if (s->textured) {
            /* value noise: luminance + a green/blue-biased tint (never orange) */
            double lum = value_noise (s->seed, px * tex_scale, py * tex_scale, 0);
            double fine = value_noise (s->seed + 7, px * tex_scale * 4,
                py * tex_scale * 4, 0);
            double tint = value_noise (s->seed + 3, px * tex_scale * 0.5,
                py * tex_scale * 0.5, 1);
            double base = s->bg_level * (0.5 + 0.8 * lum + 0.3 * (fine - 0.5));
            if (tint < 0.33) {        /* grey */
              body[0] = body[1] = body[2] = base;
            } else if (tint < 0.66) { /* greenish */
              body[0] = base * 0.6; body[1] = base * 1.1; body[2] = base * 0.7;
            } else {                  /* bluish */
              body[0] = base * 0.6; body[1] = base * 0.8; body[2] = base * 1.2;
            }
          } else {
            body[0] = body[1] = body[2] = s->bg_level;
          }
        }
        double shade = bg_shade;
        if (s->shadow) {
          double ex = px - (s->cx + s->shadow_dx), ey = py - (s->cy + s->shadow_dy);
          double rx = s->radius * 1.1, ry = s->radius * 0.7;
          if ((ex * ex) / (rx * rx) + (ey * ey) / (ry * ry) <= 1.0)
            shade = s->ambient + (1.0 - s->ambient) * lit_bg * (1.0 - s->shadow_depth);
        }
        synth_dichromatic (body, &s->light, shade, 0.0, lin);
      }
      for (int c = 0; c < 3; c++)
        row[3 * x + c] = quantise (lin[c], s->gamma,
            s->noise_sigma > 0 ? s->noise_sigma * synth_rng_gauss (&nr) : 0);
      if (mrow)
        mrow[x] = on_ball ? 255 : 0;
    }
  }
  return 0;
}

int
synth_patch (const synth_scene *s, int n, unsigned seed, uint8_t *rgb)
{
  if (!scene_ok (s) || n <= 0 || !rgb)
    return -1;
  double L[3];
  norm3 (s->light_dir, L);
  rng_t r = { (uint64_t) seed * 0xD1B54A32D192ED03ULL + 99 };
  for (int i = 0; i < n; i++) {
    double lin[3];
    for (;;) {
      double u = 2 * synth_rng_uniform (&r) - 1, v = 2 * synth_rng_uniform (&r) - 1;
      if (u * u + v * v > 1.0)
        continue;
      ball_colour (s, L, s->cx + u * s->radius, s->cy + v * s->radius, lin);
      break;
    }
    for (int c = 0; c < 3; c++)
      rgb[3 * i + c] = quantise (lin[c], s->gamma,
          s->noise_sigma > 0 ? s->noise_sigma * synth_rng_gauss (&r) : 0);
  }
  return 0;
}

double
synth_f1 (const uint8_t *mask, int mask_stride, const uint8_t *truth, int truth_stride,
    int width, int height, int rx, int ry, int rw, int rh, double *precision,
    double *recall)
{
  if (rw <= 0 || rh <= 0) {
    rx = 0; ry = 0; rw = width; rh = height;
  }
  long tp = 0, fp = 0, fn = 0;
  for (int y = ry; y < ry + rh && y < height; y++) {
    if (y < 0) continue;
    for (int x = rx; x < rx + rw && x < width; x++) {
      if (x < 0) continue;
      int m = mask[(size_t) y * mask_stride + x] != 0;
      int t = truth[(size_t) y * truth_stride + x] != 0;
      tp += m && t;
      fp += m && !t;
      fn += !m && t;
    }
  }
  double p = tp + fp > 0 ? (double) tp / (tp + fp) : 0.0;
  double rc = tp + fn > 0 ? (double) tp / (tp + fn) : 0.0;
  if (precision) *precision = p;
  if (recall) *recall = rc;
  return p + rc > 0 ? 2 * p * rc / (p + rc) : 0.0;
}
