/* tests/common/synth.h — a small deterministic RGB renderer for tests.
 *
 * Scene: a dichromatic ball (Shafer's model, paper eq. 1, with RGB gains standing in
 * for the spectral integrals):
 *
 *   linear_c = I · e_c · ( body_c · (ambient + (1 − ambient) · max(0, n·L))
 *                          + k_s · max(0, r·v)^shininess )
 *
 * (I = light intensity, e_c = illuminant RGB gain, n the sphere normal, L the light
 * direction, r the mirrored light direction, v = (0,0,1) the viewer), on a textured
 * background (low-frequency value noise over greys, greens and blues) with optional
 * distractor discs of a similar hue to the ball, an optional cast shadow of the ball
 * on the background, gamma 1/γ (γ = 2.2 by default), Gaussian sensor noise added in
 * 8-bit units after gamma, then rounded and clamped to 8 bits.
 *
 * Everything is deterministic: one seed in the scene gives one image. No global
 * state; functions are reentrant.
 */
#ifndef CS_TESTS_SYNTH_H
#define CS_TESTS_SYNTH_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* An illuminant: relative RGB gains (max gain 1) and an intensity multiplier. */
typedef struct {
  double gain[3];
  double intensity;
} synth_light;

/* Gains from explicit values (not normalised). */
synth_light synth_light_rgb (double r, double g, double b, double intensity);
/* Approximate black-body RGB gains of a colour temperature in kelvin
 * (1000..40000 K; Tanner Helland's fit), normalised so the largest gain is 1. */
synth_light synth_light_kelvin (double kelvin, double intensity);
synth_light synth_light_neutral (double intensity);  /* gains (1, 1, 1) */
synth_light synth_light_warm (double intensity);     /* ~3000 K, (1.00, 0.69, 0.43) */
synth_light synth_light_cool (double intensity);     /* ~7500 K, (0.92, 0.94, 1.00) */

typedef struct {
  int width, height;            /* image size in pixels (> 0) */
  double cx, cy, radius;        /* ball centre and radius in pixels */
  double body[3];               /* linear body reflectance of the ball, 0..1 */
  double specular;              /* k_s, white specular strength (0: matte) */
  double shininess;             /* Phong exponent of the highlight */
  double light_dir[3];          /* direction towards the light (normalised inside) */
  double ambient;               /* fraction of body light reaching unlit parts, 0..1 */
  synth_light light;            /* the illuminant of the whole scene */
  int shadow;                   /* non-zero: cast the ball's shadow on the background */
  double shadow_dx, shadow_dy;  /* shadow centre offset from the ball, pixels */
  double shadow_depth;          /* fraction of light removed inside the shadow, 0..1 */
  int n_distractors;            /* discs of a hue similar to the ball */
  double distractor_body[3];    /* their base linear reflectance */
  double distractor_jitter;     /* ± relative per-channel jitter of each disc */
  double distractor_radius;     /* their radius, pixels */
  int textured;                 /* non-zero: value-noise background; zero: flat grey */
  double bg_level;              /* mean linear background reflectance */
  double noise_sigma;           /* Gaussian sensor noise σ in 8-bit units (after gamma) */
  double gamma;                 /* display gamma γ; output is linear^(1/γ) */
  unsigned seed;                /* texture, distractor placement and noise seed */
  unsigned noise_seed;          /* if non-zero, the sensor-noise seed instead of seed,
                                   so a sequence can keep its scene and vary noise */
} synth_scene;

/* A 320×240-style default: orange ball (body 0.85, 0.30, 0.06) of radius
 * min(w,h)/6 at the centre, light from upper left, k_s 0.5, ambient 0.25, neutral
 * light of intensity 1, textured background, 4 distractors (skin/wood-like,
 * body 0.70, 0.50, 0.38 ± 15 %), no shadow, σ = 2, γ = 2.2, seed 1, noise_seed 0. */
void synth_scene_default (synth_scene *s, int width, int height);

/* Renders the scene. rgb: width×height packed RGB, `stride` bytes per row
 * (≥ 3·width). mask (may be NULL): 255 on the ball's visible disc, 0 elsewhere,
 * `mask_stride` bytes per row (≥ width). Returns 0, or −1 on a bad argument. */
int synth_render (const synth_scene *s, uint8_t *rgb, int stride,
    uint8_t *mask, int mask_stride);

/* n pixels (packed RGB, 3·n bytes) of the ball under the scene's light, sampled at
 * uniformly random points of its visible disc with `seed` (shading, highlight and
 * noise as in synth_render). Returns 0, or −1 on a bad argument. */
int synth_patch (const synth_scene *s, int n, unsigned seed, uint8_t *rgb);

/* Linear dichromatic colour of one surface point: I·e_c·(body_c·shade + spec).
 * out[3] is linear (not clamped, no gamma). */
void synth_dichromatic (const double body[3], const synth_light *light,
    double shade, double spec, double out[3]);

/* Linear 0..1 → 8-bit with gamma γ (clamped), no noise. */
uint8_t synth_encode (double linear, double gamma);

/* F1 score of a 0/255 mask against a 0/255 ground truth (w×h, the given strides);
 * *precision and *recall (may be NULL) receive the parts. Pixels outside `roi`
 * (x, y, w, h; w ≤ 0 means the whole frame) are ignored. */
double synth_f1 (const uint8_t *mask, int mask_stride, const uint8_t *truth,
    int truth_stride, int width, int height, int rx, int ry, int rw, int rh,
    double *precision, double *recall);

/* The renderer's deterministic generator (splitmix64), for tests that add noise of
 * their own: state s is the seed; uniform in [0, 1), standard normal (Box–Muller). */
typedef struct {
  uint64_t s;
} synth_rng;
double synth_rng_uniform (synth_rng *r);
double synth_rng_gauss (synth_rng *r);

#ifdef __cplusplus
}
#endif
#endif
