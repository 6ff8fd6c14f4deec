/* tests/blob — the blob stage (lib/blob, colorservo/blob.h) on synthetic masks.
 *
 * Figures are printed on stdout (meson's testlog) so the Fig. 16 comparison of the
 * ellipse and circle fits can be read off a run. All noise comes from fixed seeds. */
#include <check.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"

#define W 240
#define MIN(a, b) ((a) < (b) ? (a) : (b))
#define MAX(a, b) ((a) > (b) ? (a) : (b))
#define H 200

static uint32_t
lcg (uint32_t *s)
{
  *s = *s * 1664525u + 1013904223u;
  return *s >> 8;
}

/* Filled ellipse (semi-axes a, b, angle deg) of pixel centres, value 255. */
static void
draw_ellipse (uint8_t *m, int stride, int w, int h, double cx, double cy, double a,
    double b, double ang_deg)
{
  double t = ang_deg * M_PI / 180.0, ct = cos (t), st = sin (t);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      double dx = x - cx, dy = y - cy;
      double u = (dx * ct + dy * st) / a, v = (-dx * st + dy * ct) / b;
      if (u * u + v * v <= 1.0)
        m[y * stride + x] = 255;
    }
}

/* Flips a fraction `p` of all pixels (salt and pepper). */
static void
salt_pepper (uint8_t *m, int stride, int w, int h, double p, uint32_t seed)
{
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++)
      if ((lcg (&seed) & 0xffff) < p * 65536.0)
        m[y * stride + x] = m[y * stride + x] ? 0 : 255;
}

/* Occluder: clears every pixel right of x0 within rows y0..y1. */
static void
occlude (uint8_t *m, int stride, int w, int x0, int y0, int y1)
{
  for (int y = y0; y <= y1; y++)
    for (int x = x0; x < w; x++)
      m[y * stride + x] = 0;
}

static cs_blob *
make_blob (cs_blob_fit fit)
{
  cs_blob_config cfg;
  cs_blob_config_default (&cfg);
  cfg.fit = fit;
  cs_blob *b = NULL;
  ck_assert_int_eq (cs_blob_create (&cfg, &b), CS_OK);
  ck_assert_ptr_nonnull (b);
  return b;
}

/* A blob stage without morphology: the masks drawn are the components scored. */
static cs_blob *
make_blob_raw (void)
{
  cs_blob_config cfg;
  cs_blob_config_default (&cfg);
  cfg.open_radius = 0;
  cfg.close_radius = 0;
  cs_blob *b = NULL;
  ck_assert_int_eq (cs_blob_create (&cfg, &b), CS_OK);
  return b;
}

static const cs_rect full = {0, 0, W, H};

/* ---- circles: clean, noisy, occluded (Fig. 16) -------------------------------- */

typedef struct {
  double r;
  double noise;  /* salt-and-pepper fraction */
  int occluded;  /* clear the right 30 % of the disc's top two thirds */
} circle_case;

static const circle_case circle_cases[] = {
  {20, 0.00, 0}, {50, 0.00, 0},
  {20, 0.05, 0}, {50, 0.05, 0},
  {20, 0.05, 1}, {50, 0.05, 1},
};

START_TEST (test_circle_fits)
{
  const circle_case *c = &circle_cases[_i];
  uint8_t *m = calloc (W * H, 1);
  const double cx = 117.3, cy = 96.6;
  draw_ellipse (m, W, W, H, cx, cy, c->r, c->r, 0);
  if (c->occluded)
    occlude (m, W, W, (int) (cx + 0.4 * c->r), 0, (int) (cy + 0.3 * c->r));
  if (c->noise > 0)
    salt_pepper (m, W, W, H, c->noise, 1234u + (uint32_t) c->r);

  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  cs_blob_detail d;
  cs_blob_get_detail (b, &d);
  ck_assert (d.circle_ok && d.ellipse_ok);

  double ce_c = hypot (d.circle_cx - cx, d.circle_cy - cy);
  double re_c = fabs (d.circle_r - c->r) / c->r;
  double ce_e = hypot (d.ellipse_cx - cx, d.ellipse_cy - cy);
  double ae_e = fmax (fabs (d.ellipse_major - c->r), fabs (d.ellipse_minor - c->r)) / c->r;
  printf ("circle r=%.0f noise=%.2f occl=%d: circle centre err %.3f px, radius err "
      "%.2f %% (inliers %.2f, rms %.2f px) | ellipse centre err %.3f px, axis err "
      "%.2f %% | centroid err %.3f px | conf %.3f\n", c->r, c->noise, c->occluded,
      ce_c, 100 * re_c, d.circle_inlier_ratio, d.circle_rms, ce_e, 100 * ae_e,
      hypot (d.centroid_x - cx, d.centroid_y - cy), t.confidence);

  /* The record uses the circle when both fits run. */
  ck_assert_double_eq_tol (t.cx, d.circle_cx, 1e-12);
  ck_assert_double_eq_tol (t.radius, d.circle_r, 1e-12);
  ck_assert_msg (ce_c < 1.0, "circle centre error %.3f px", ce_c);
  ck_assert_msg (re_c < 0.03, "circle radius error %.2f %%", 100 * re_c);
  if (!c->occluded) {
    ck_assert_msg (ce_e < 1.0, "ellipse centre error %.3f px", ce_e);
    ck_assert_msg (ae_e < 0.05, "ellipse axis error %.2f %%", 100 * ae_e);
    /* Moments of a disc: sigma = r/2. */
    ck_assert_double_eq_tol (t.sigma_x, c->r / 2, 0.05 * c->r / 2);
    ck_assert_double_eq_tol (t.sigma_y, c->r / 2, 0.05 * c->r / 2);
    ck_assert_double_eq_tol (t.area, M_PI * c->r * c->r, 0.05 * M_PI * c->r * c->r);
    ck_assert (t.confidence > 0.9);
  } else {
    /* Fig. 16, noisy case: the robust circle is the better fit, by a margin. */
    ck_assert_msg (re_c + ce_c / c->r < 0.5 * (ae_e + ce_e / c->r),
        "circle (%.3f) not clearly better than ellipse (%.3f)", re_c + ce_c / c->r,
        ae_e + ce_e / c->r);
    ck_assert (t.confidence < 0.95);
  }
  /* bbox holds the visible disc. */
  ck_assert_int_le (t.bbox.x, (int) (cx - c->r) + 1);
  ck_assert_int_ge (t.bbox.x + t.bbox.width, (int) (cx + (c->occluded ? 0.4 : 1.0) * c->r) - 1);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

/* Fig. 16 over many noise seeds: mean errors of both fits, circle must win. */
START_TEST (test_fig16_statistics)
{
  const double r = 30;
  double sum_c = 0, sum_e = 0;
  const int runs = 20;
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  uint8_t *m = malloc (W * H);
  for (int k = 0; k < runs; k++) {
    uint32_t s = 99u + k;
    double cx = 90 + (lcg (&s) % 60), cy = 80 + (lcg (&s) % 40);
    memset (m, 0, W * H);
    draw_ellipse (m, W, W, H, cx, cy, r, r, 0);
    /* an occluder from a random side: a horizontal or vertical band */
    int side = k % 4;
    for (int y = 0; y < H; y++)
      for (int x = 0; x < W; x++) {
        int hit = (side == 0 && x > cx + 0.5 * r && y < cy) ||
            (side == 1 && x < cx - 0.5 * r && y > cy) ||
            (side == 2 && y < cy - 0.5 * r) || (side == 3 && y > cy + 0.6 * r && x > cx);
        if (hit)
          m[y * W + x] = 0;
      }
    salt_pepper (m, W, W, H, 0.05, 7u * k + 1);
    cs_target t;
    ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
    cs_blob_detail d;
    cs_blob_get_detail (b, &d);
    ck_assert (d.circle_ok);
    sum_c += fabs (d.circle_r - r) / r;
    sum_e += d.ellipse_ok ? fabs (sqrt (d.ellipse_major * d.ellipse_minor) - r) / r : 1.0;
  }
  printf ("Fig.16 statistics (r=30, 5%% salt&pepper, occluded, %d runs): mean radius "
      "error circle %.2f %%, ellipse %.2f %%\n", runs, 100 * sum_c / runs,
      100 * sum_e / runs);
  ck_assert (sum_c / runs < 0.03);
  ck_assert (sum_c < sum_e);
  free (m);
  cs_blob_destroy (b);
}
END_TEST

/* ---- rotated ellipses --------------------------------------------------------- */

static const double angles[] = {0, 17, 30, 45, 60, 80, -30, -72};

START_TEST (test_rotated_ellipse)
{
  double ang = angles[_i];
  uint8_t *m = calloc (W * H, 1);
  const double cx = 121.4, cy = 99.2, a = 60, bb = 30;
  draw_ellipse (m, W, W, H, cx, cy, a, bb, ang);
  salt_pepper (m, W, W, H, 0.02, 77u + _i);
  cs_blob *b = make_blob (CS_BLOB_FIT_ELLIPSE);
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  double dang = fabs (t.angle - ang);
  if (dang > 90)
    dang = 180 - dang;
  printf ("ellipse %.0f deg: angle err %.2f deg, axes %.2f/%.2f (true %.0f/%.0f), centre "
      "err %.3f px\n", ang, dang, t.major, t.minor, a, bb, hypot (t.cx - cx, t.cy - cy));
  ck_assert_msg (dang < 3.0, "angle error %.2f deg", dang);
  ck_assert (fabs (t.major - a) / a < 0.05);
  ck_assert (fabs (t.minor - bb) / bb < 0.05);
  ck_assert (hypot (t.cx - cx, t.cy - cy) < 1.0);
  /* Ellipse only: radius is the geometric mean of the axes. */
  ck_assert_double_eq_tol (t.radius, sqrt (t.major * t.minor), 1e-9);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

/* ---- component choice ----------------------------------------------------------- */

START_TEST (test_prefer_nearest)
{
  uint8_t *m = calloc (W * H, 1);
  draw_ellipse (m, W, W, H, 60, 100, 30, 30, 0);   /* big, left */
  draw_ellipse (m, W, W, H, 190, 60, 15, 15, 0);   /* small, right */
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert (hypot (t.cx - 60, t.cy - 100) < 1.0);
  cs_blob_detail d;
  cs_blob_get_detail (b, &d);
  ck_assert_int_eq (d.n_components, 2);

  double pred[2] = {175, 70};
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, pred, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert (hypot (t.cx - 190, t.cy - 60) < 1.0);
  ck_assert (fabs (t.radius - 15) < 0.45);

  double pred2[2] = {80, 110};
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, pred2, &t), CS_OK);
  ck_assert (hypot (t.cx - 60, t.cy - 100) < 1.0);

  /* Gate: nothing within 25 px of the prediction → lost. */
  cs_blob_config cfg;
  cs_blob_get_config (b, &cfg);
  cfg.prefer_gate = 25;
  ck_assert_int_eq (cs_blob_set_config (b, &cfg), CS_OK);
  double far[2] = {120, 180};
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, far, &t), CS_OK);
  ck_assert (t.lost);
  ck_assert_int_eq (t.lighting, -1);
  /* ... and the gate still admits the near one. */
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, pred, &t), CS_OK);
  ck_assert (!t.lost && hypot (t.cx - 190, t.cy - 60) < 1.0);
  /* With a gate a speck right at the prediction does not beat the target a little
   * farther off (the ball rebounding while the prediction runs on). */
  for (int y = 58; y < 63; y++)
    for (int x = 218; x < 223; x++)
      m[y * W + x] = 255;
  cfg.prefer_gate = 60;
  cfg.min_area = 12;
  ck_assert_int_eq (cs_blob_set_config (b, &cfg), CS_OK);
  double at_speck[2] = {221, 60};
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, at_speck, &t), CS_OK);
  ck_assert_msg (!t.lost && hypot (t.cx - 190, t.cy - 60) < 1.0, "picked (%.1f, %.1f)",
      t.cx, t.cy);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

START_TEST (test_posterior_mass)
{
  /* Two equal discs; the posterior is high on the right one only. */
  uint8_t *m = calloc (W * H, 1), *p = calloc (W * H, 1);
  draw_ellipse (m, W, W, H, 60, 100, 25, 25, 0);
  draw_ellipse (m, W, W, H, 180, 100, 25, 25, 0);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++)
      if (m[y * W + x])
        p[y * W + x] = x > 120 ? 230 : 100;
  cs_blob *b = make_blob (CS_BLOB_FIT_CIRCLE);
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, p, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert (hypot (t.cx - 180, t.cy - 100) < 1.0);
  cs_blob_detail d;
  cs_blob_get_detail (b, &d);
  ck_assert_double_eq_tol (d.mean_posterior, 230 / 255.0, 1e-9);
  ck_assert (t.confidence > 0.8 * 230 / 255.0 && t.confidence <= 230 / 255.0);
  /* Circle only: axes are the radius, angle 0. */
  ck_assert_double_eq_tol (t.major, t.radius, 1e-12);
  ck_assert_double_eq_tol (t.angle, 0, 1e-12);
  cs_blob_destroy (b);
  free (m);
  free (p);
}
END_TEST

/* Step 3's score (blob.h): a round, filled disc beats larger components of the same
 * posterior that are ragged (a speckled wall), hollow (a ring) or elongated (a
 * line); and the same disc beats its own speckle. */
START_TEST (test_target_shape_wins)
{
  uint8_t *m = calloc (W * H, 1), *p = calloc (W * H, 1);
  draw_ellipse (m, W, W, H, 200, 40, 12, 12, 0);          /* the ball: 450 px */
  for (int y = 100; y < 190; y++)                          /* a wall: 100×90, half of */
    for (int x = 10; x < 110; x++)                         /* it lit in ragged rows */
      if (((x / 3) + (y / 5)) % 2 == 0 || y % 7 == 0)
        m[y * W + x] = 255;
  draw_ellipse (m, W, W, H, 60, 50, 40, 40, 0);            /* a ring, r 40 − 30 */
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++)
      if (hypot (x - 60, y - 50) < 30)
        m[y * W + x] = 0;
  for (int x = 120; x < 236; x++)                          /* a line: 116×4 */
    for (int y = 192; y < 196; y++)
      m[y * W + x] = 255;
  for (int i = 0; i < W * H; i++)
    p[i] = m[i] ? 200 : 0;
  cs_blob *b = make_blob_raw ();
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, p, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert_msg (hypot (t.cx - 200, t.cy - 40) < 1.5, "picked (%.1f, %.1f)", t.cx, t.cy);
  /* without a posterior the area stands in for the mass: the same choice */
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (hypot (t.cx - 200, t.cy - 40) < 1.5);
  cs_blob_destroy (b);
  free (m);
  free (p);
}
END_TEST

/* Step 3's rectangle factor (blob.h): a solid square three times the disc's area
 * loses to the disc (on moments alone it would win: aspect 1, fill 0.955, a larger
 * ln(1 + area)); a disc cut by the frame's edge does not lose to the square's
 * equal; a square in the frame's corner keeps its score. */
START_TEST (test_rectangle_loses)
{
  uint8_t *m = calloc (W * H, 1);
  draw_ellipse (m, W, W, H, 200, 60, 15, 15, 0);          /* the ball: ~707 px */
  for (int y = 120; y < 166; y++)                          /* a patch: 46×46 */
    for (int x = 40; x < 86; x++)
      m[y * W + x] = 255;
  cs_blob *b = make_blob_raw ();
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert_msg (!t.lost && hypot (t.cx - 200, t.cy - 60) < 1.5, "picked (%.1f, %.1f)",
      t.cx, t.cy);
  /* the ball cut by the top edge (centre 5 px inside: 0.6 of it visible) */
  memset (m, 0, W * H);
  draw_ellipse (m, W, W, H, 200, 5, 15, 15, 0);
  for (int y = 120; y < 146; y++)                          /* a patch of ~its area */
    for (int x = 40; x < 60; x++)
      m[y * W + x] = 255;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert_msg (!t.lost && hypot (t.cx - 200, t.cy - 9) < 4, "picked (%.1f, %.1f)",
      t.cx, t.cy);
  /* a square in the frame's corner may be the corner of a ball: not lowered */
  memset (m, 0, W * H);
  draw_ellipse (m, W, W, H, 200, 60, 10, 10, 0);           /* ~314 px */
  for (int y = 0; y < 40; y++)
    for (int x = 0; x < 40; x++)
      m[y * W + x] = 255;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert_msg (!t.lost && t.cx < 40 && t.cy < 40, "picked (%.1f, %.1f)", t.cx, t.cy);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

START_TEST (test_roi_offset)
{
  /* The mask covers a 100×80 window at (90, 70) of a 320×240 frame. */
  const int fw = 320, fh = 240, rw = 100, rh = 80, stride = 128;
  uint8_t *m = calloc (stride * rh, 1);
  draw_ellipse (m, stride, rw, rh, 48.5, 41.25, 22, 22, 0);
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  cs_target t;
  cs_rect roi = {90, 70, rw, rh};
  ck_assert_int_eq (cs_blob_find (b, m, stride, NULL, roi, fw, fh, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert (hypot (t.cx - 138.5, t.cy - 111.25) < 0.5);
  ck_assert_int_ge (t.bbox.x, 90);
  ck_assert_int_ge (t.bbox.y, 70);
  ck_assert (abs (t.bbox.x - (int) ceil (138.5 - 22)) <= 1);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

START_TEST (test_empty_and_specks)
{
  uint8_t *m = calloc (W * H, 1);
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  cs_target t;
  t.lost = false;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (t.lost);
  ck_assert_int_eq (t.lighting, -1);
  /* 3 % isolated salt only: morphology and min_area remove everything. */
  salt_pepper (m, W, W, H, 0.03, 5);
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (t.lost);
  cs_blob_detail d;
  cs_blob_get_detail (b, &d);
  ck_assert_int_eq (d.n_components, 0);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

/* Shapes no circle explains (a bar, an L): the record stays finite and near the shape. */
START_TEST (test_degenerate_shapes)
{
  uint8_t *m = calloc (W * H, 1);
  for (int y = 97; y < 103; y++)
    for (int x = 40; x < 200; x++)
      m[y * W + x] = 255;
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  cs_target t;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert (isfinite (t.cx) && isfinite (t.cy) && isfinite (t.radius));
  ck_assert_msg (fabs (t.cx - 119.5) < 10 && fabs (t.cy - 99.5) < 10, "bar: %.1f,%.1f",
      t.cx, t.cy);
  ck_assert (t.radius < 160);
  cs_blob_detail d;
  cs_blob_get_detail (b, &d);
  /* the bar is a long thin ellipse (the outline points of the long edges stretch the
   * algebraic fit beyond the half-length 80), not a circle */
  ck_assert (d.ellipse_ok);
  ck_assert_msg (d.ellipse_major > 70 && d.ellipse_major < 2 * 166 && d.ellipse_minor < 6, "bar ellipse %.2f x %.2f", d.ellipse_major, d.ellipse_minor);
  ck_assert (fabs (d.ellipse_angle) < 1.0);
  /* an L of two bars */
  for (int y = 20; y < 103; y++)
    for (int x = 40; x < 46; x++)
      m[y * W + x] = 255;
  ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
  ck_assert (!t.lost && isfinite (t.cx) && isfinite (t.cy));
  ck_assert (t.cx > 0 && t.cx < W && t.cy > 0 && t.cy < H);
  cs_blob_destroy (b);
  free (m);
}
END_TEST

START_TEST (test_bad_args)
{
  uint8_t m[16 * 16] = {0};
  cs_target t;
  cs_blob *b = NULL;
  cs_blob_config cfg;
  ck_assert_int_eq (cs_blob_create (NULL, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_create (NULL, &b), CS_OK);
  cs_rect r = {0, 0, 16, 16};
  ck_assert_int_eq (cs_blob_find (NULL, m, 16, NULL, r, 16, 16, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, NULL, 16, NULL, r, 16, 16, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, r, 16, 16, NULL, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, m, 15, NULL, r, 16, 16, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, r, 15, 16, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, r, 0, 0, NULL, &t), CS_ERR_ARG);
  cs_rect neg = {-1, 0, 8, 8}, empty = {0, 0, 0, 8}, over = {10, 10, 8, 8};
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, neg, 16, 16, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, empty, 16, 16, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, over, 16, 16, NULL, &t), CS_ERR_ARG);
  double nanp[2] = {NAN, 0};
  ck_assert_int_eq (cs_blob_find (b, m, 16, NULL, r, 16, 16, nanp, &t), CS_ERR_ARG);

  /* Every bad configuration. */
  cs_blob_config_default (&cfg);
  ck_assert_int_eq (cs_blob_config_validate (&cfg), CS_OK);
  ck_assert_int_eq (cs_blob_config_validate (NULL), CS_ERR_ARG);
#define BAD(stmt)                                                  \
  do {                                                             \
    cs_blob_config_default (&cfg);                                 \
    stmt;                                                          \
    ck_assert_int_eq (cs_blob_config_validate (&cfg), CS_ERR_ARG); \
    cs_blob *x = (cs_blob *) 0x1;                                  \
    ck_assert_int_eq (cs_blob_create (&cfg, &x), CS_ERR_ARG);      \
    ck_assert_ptr_null (x);                                        \
    ck_assert_int_eq (cs_blob_set_config (b, &cfg), CS_ERR_ARG);   \
  } while (0)
  BAD (cfg.open_radius = -1);
  BAD (cfg.open_radius = 33);
  BAD (cfg.close_radius = -2);
  BAD (cfg.min_area = 0);
  BAD (cfg.max_components = 0);
  BAD (cfg.max_components = 5000);
  BAD (cfg.fit = (cs_blob_fit) 0);
  BAD (cfg.fit = (cs_blob_fit) 4);
  BAD (cfg.prefer_gate = -1);
  BAD (cfg.prefer_gate = NAN);
  BAD (cfg.ransac_iterations = 0);
#undef BAD

  /* Fits. */
  double xy[10] = {0, 0, 1, 1, 2, 2, 3, 3, 4, 4}, cx, cy, ma, mi, an, rr;
  ck_assert_int_eq (cs_fit_ellipse_direct (NULL, 5, &cx, &cy, &ma, &mi, &an), CS_ERR_ARG);
  ck_assert_int_eq (cs_fit_ellipse_direct (xy, 4, &cx, &cy, &ma, &mi, &an), CS_ERR_ARG);
  ck_assert_int_eq (cs_fit_ellipse_direct (xy, 5, &cx, &cy, &ma, &mi, &an), CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_fit_circle_robust (xy, 2, 10, 1, &cx, &cy, &rr, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_fit_circle_robust (xy, 5, 0, 1, &cx, &cy, &rr, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_fit_circle_robust (xy, 5, 50, 1, &cx, &cy, &rr, NULL, NULL),
      CS_ERR_NUMERIC);
  ck_assert_int_eq (cs_fit_circle_kasa (xy, 5, &cx, &cy, &rr), CS_ERR_NUMERIC);

  /* Patch. */
  cs_target lost = cs_target_lost ();
  cs_rect pr;
  ck_assert_int_eq (cs_blob_random_patch (NULL, 1, 5, &pr), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_random_patch (&lost, 1, 0, &pr), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_random_patch (&lost, 1, 5, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_random_patch (&lost, 1, 5, &pr), CS_ERR_STATE);

  cs_blob_destroy (b);
  cs_blob_destroy (NULL);
}
END_TEST

/* ---- random patch ------------------------------------------------------------- */

START_TEST (test_random_patch)
{
  cs_target t = cs_target_lost ();
  t.lost = false;
  t.cx = 150.3;
  t.cy = 90.7;
  t.major = 40;
  t.minor = 18;
  t.angle = 35;
  const double th = t.angle * M_PI / 180;
  double sx = 0, sy = 0;
  int distinct = 0;
  cs_rect prev = {0};
  for (unsigned s = 0; s < 300; s++) {
    cs_rect r;
    ck_assert_int_eq (cs_blob_random_patch (&t, s, 9, &r), CS_OK);
    ck_assert_int_eq (r.width, 9);
    ck_assert_int_eq (r.height, 9);
    /* every pixel centre of the patch is inside the ellipse */
    for (int y = r.y; y < r.y + 9; y++)
      for (int x = r.x; x < r.x + 9; x++) {
        double dx = x - t.cx, dy = y - t.cy;
        double u = (dx * cos (th) + dy * sin (th)) / t.major;
        double v = (-dx * sin (th) + dy * cos (th)) / t.minor;
        ck_assert (u * u + v * v <= 1.0);
      }
    cs_rect again;
    ck_assert_int_eq (cs_blob_random_patch (&t, s, 9, &again), CS_OK);
    ck_assert (memcmp (&r, &again, sizeof r) == 0);
    if (s > 0 && (r.x != prev.x || r.y != prev.y))
      distinct++;
    prev = r;
    sx += r.x + 4;
    sy += r.y + 4;
  }
  /* Random, and spread around the centre (mean within 2 px of it). */
  ck_assert_int_gt (distinct, 200);
  ck_assert (fabs (sx / 300 - t.cx) < 2.0 && fabs (sy / 300 - t.cy) < 2.0);
  cs_rect r;
  ck_assert_int_eq (cs_blob_random_patch (&t, 1, 40, &r), CS_ERR_NODATA);
}
END_TEST

/* ---- run-length path against the full-frame OpenCV path (cfg.dense) ------------- */

static int
same_double (double a, double b)
{
  return (isnan (a) && isnan (b)) || a == b;
}

/* Every field of the target and of the detail is identical (bit for bit: both paths
 * sum the same integers and the same posterior values in the same order). */
static void
assert_same_result (const cs_target *a, const cs_target *b, const cs_blob_detail *da,
    const cs_blob_detail *db, int k)
{
  ck_assert_msg (a->lost == b->lost, "case %d: lost %d vs %d", k, a->lost, b->lost);
  const double ta[] = { a->cx, a->cy, a->major, a->minor, a->angle, a->radius, a->area,
    a->sigma_x, a->sigma_y, a->confidence, a->p_o };
  const double tb[] = { b->cx, b->cy, b->major, b->minor, b->angle, b->radius, b->area,
    b->sigma_x, b->sigma_y, b->confidence, b->p_o };
  for (size_t i = 0; i < sizeof ta / sizeof ta[0]; i++)
    ck_assert_msg (same_double (ta[i], tb[i]), "case %d: target field %zu: %.17g vs %.17g",
        k, i, ta[i], tb[i]);
  ck_assert_msg (a->bbox.x == b->bbox.x && a->bbox.y == b->bbox.y &&
      a->bbox.width == b->bbox.width && a->bbox.height == b->bbox.height,
      "case %d: bbox differs", k);
  ck_assert_int_eq (a->lighting, b->lighting);
  ck_assert_msg (da->n_components == db->n_components, "case %d: %d vs %d components", k,
      da->n_components, db->n_components);
  ck_assert_int_eq (da->n_boundary, db->n_boundary);
  ck_assert (da->ellipse_ok == db->ellipse_ok && da->circle_ok == db->circle_ok);
  const double xa[] = { da->centroid_x, da->centroid_y, da->ellipse_cx, da->ellipse_cy,
    da->ellipse_major, da->ellipse_minor, da->ellipse_angle, da->circle_cx, da->circle_cy,
    da->circle_r, da->circle_inlier_ratio, da->circle_rms, da->mean_posterior, da->fill };
  const double xb[] = { db->centroid_x, db->centroid_y, db->ellipse_cx, db->ellipse_cy,
    db->ellipse_major, db->ellipse_minor, db->ellipse_angle, db->circle_cx, db->circle_cy,
    db->circle_r, db->circle_inlier_ratio, db->circle_rms, db->mean_posterior, db->fill };
  for (size_t i = 0; i < sizeof xa / sizeof xa[0]; i++)
    ck_assert_msg (same_double (xa[i], xb[i]), "case %d: detail field %zu: %.17g vs %.17g",
        k, i, xa[i], xb[i]);
}

/* Random masks: discs and rectangles (some across the roi's border), salt and pepper
 * from sparse to half the pixels, stripes and checkerboards (diagonal 8-neighbours),
 * all-foreground rows and columns at the border; morphology radii 0..3, with and
 * without posterior and predicted point, in a roi of a larger frame with padding. */
START_TEST (test_sparse_equals_dense)
{
  const int FW = 320, FH = 260, PAD = 7;
  uint8_t *m = malloc ((size_t) (FW + PAD) * FH), *p = malloc ((size_t) (FW + PAD) * FH);
  uint32_t seed = 12345u + 977u * (uint32_t) _i;
  int n_found = 0, n_multi = 0;
  const int cases = 60;
  for (int k = 0; k < cases; k++) {
    const int stride = FW + PAD;
    memset (m, 0, (size_t) stride * FH);
    const int kind = (int) (lcg (&seed) % 6);
    const int rw = 40 + (int) (lcg (&seed) % (FW - 40)), rh = 30 + (int) (lcg (&seed) % (FH - 30));
    const cs_rect roi = { (int) (lcg (&seed) % (FW - rw + 1)), (int) (lcg (&seed) % (FH - rh + 1)),
      rw, rh };
    uint8_t *rm = m + (size_t) roi.y * stride + roi.x;
    const int nd = 1 + (int) (lcg (&seed) % 6);
    for (int d = 0; d < nd; d++) {
      double cx = (double) (lcg (&seed) % (rw + 20)) - 10, cy = (double) (lcg (&seed) % (rh + 20)) - 10;
      double a = 2 + lcg (&seed) % 40, b = 2 + lcg (&seed) % 40;
      draw_ellipse (rm, stride, rw, rh, cx, cy, a, b, (double) (lcg (&seed) % 180));
      if (lcg (&seed) % 3 == 0) {
        int x0 = (int) (lcg (&seed) % rw), y0 = (int) (lcg (&seed) % rh);
        /* MIN evaluates its arguments twice: draw the lengths first */
        const int lx = 1 + (int) (lcg (&seed) % 60), ly = 1 + (int) (lcg (&seed) % 60);
        int x1 = MIN (rw, x0 + lx), y1 = MIN (rh, y0 + ly);
        for (int y = y0; y < y1; y++)
          memset (rm + (size_t) y * stride + x0, 200, (size_t) (x1 - x0));
      }
    }
    if (kind == 1) {
      salt_pepper (rm, stride, rw, rh, 0.02 + (lcg (&seed) % 100) / 200.0, seed);
    } else if (kind == 2) {
      for (int y = 0; y < rh; y++)
        for (int x = 0; x < rw; x++)
          if (((x + y) & 1) == 0 && (x / 16 + y / 16) % 3 == 0)
            rm[(size_t) y * stride + x] = 255;
    } else if (kind == 3) {
      for (int y = 0; y < rh; y++)
        for (int x = 0; x < rw; x++)
          if (((x / 2) + (y / 3)) % 4 == 0)
            rm[(size_t) y * stride + x] = 1;
    } else if (kind == 4) {
      for (int y = 0; y < rh; y++)
        rm[(size_t) y * stride] = rm[(size_t) y * stride + rw - 1] = 255;
      memset (rm, 255, (size_t) rw);
      salt_pepper (rm, stride, rw, rh, 0.01, seed);
    } else if (kind == 5) {
      for (int y = 0; y < rh; y++)
        memset (rm + (size_t) y * stride, 255, (size_t) rw);
      salt_pepper (rm, stride, rw, rh, 0.1, seed);
    }
    /* bytes outside the roi must not be read as mask: fill the padding */
    for (int y = 0; y < FH; y++)
      for (int x = 0; x < stride; x++)
        if (x < roi.x || x >= roi.x + rw || y < roi.y || y >= roi.y + rh)
          m[(size_t) y * stride + x] = (uint8_t) (lcg (&seed) | 1);
    for (size_t i = 0; i < (size_t) stride * FH; i++)
      p[i] = (uint8_t) lcg (&seed);
    const uint8_t *prob = lcg (&seed) % 2 ? p + (size_t) roi.y * stride + roi.x : NULL;
    cs_blob_config cfg;
    cs_blob_config_default (&cfg);
    cfg.open_radius = (int) (lcg (&seed) % 4);
    cfg.close_radius = (int) (lcg (&seed) % 4);
    cfg.min_area = 1 + (int) (lcg (&seed) % 30);
    cfg.max_components = 1 + (int) (lcg (&seed) % 20);
    cfg.fit = (cs_blob_fit) (1 + lcg (&seed) % 3);
    cfg.ransac_iterations = 50;
    double pred[2] = { roi.x + (double) (lcg (&seed) % rw), roi.y + (double) (lcg (&seed) % rh) };
    const double *prefer = lcg (&seed) % 2 ? pred : NULL;
    cfg.prefer_gate = prefer && lcg (&seed) % 2 ? 30.0 : 0.0;
    cs_blob *bs = NULL, *bd = NULL;
    ck_assert_int_eq (cs_blob_create (&cfg, &bs), CS_OK);
    cfg.dense = true;
    ck_assert_int_eq (cs_blob_create (&cfg, &bd), CS_OK);
    cs_target ts, td;
    cs_blob_detail ds, dd;
    /* twice: the second call reuses the first one's buffers */
    for (int rep = 0; rep < 2; rep++) {
      ck_assert_int_eq (cs_blob_find (bs, rm, stride, prob, roi, FW, FH, prefer, &ts), CS_OK);
      ck_assert_int_eq (cs_blob_find (bd, rm, stride, prob, roi, FW, FH, prefer, &td), CS_OK);
      cs_blob_get_detail (bs, &ds);
      cs_blob_get_detail (bd, &dd);
      assert_same_result (&ts, &td, &ds, &dd, k);
    }
    n_found += !ts.lost;
    n_multi += ds.n_components > 1;
    cs_blob_destroy (bs);
    cs_blob_destroy (bd);
  }
  /* the cases are not all trivial */
  ck_assert_int_ge (n_found, cases / 2);
  ck_assert_int_ge (n_multi, cases / 4);
  free (m);
  free (p);
}
END_TEST

/* Equal areas: the component whose first pixel comes first in raster order wins,
 * on both paths (two 5×5 squares, the right one starting a row higher). */
START_TEST (test_equal_area_tie)
{
  uint8_t *m = calloc (W * H, 1);
  for (int y = 0; y < 5; y++) {
    memset (m + (size_t) (50 + y) * W + 20, 255, 5);
    memset (m + (size_t) (49 + y) * W + 150, 255, 5);
  }
  for (int dense = 0; dense < 2; dense++) {
    cs_blob_config cfg;
    cs_blob_config_default (&cfg);
    cfg.open_radius = cfg.close_radius = 0;
    cfg.min_area = 5;
    cfg.dense = dense;
    cs_blob *b = NULL;
    ck_assert_int_eq (cs_blob_create (&cfg, &b), CS_OK);
    cs_target t;
    ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
    ck_assert (!t.lost);
    ck_assert_int_eq (t.bbox.x, 150);
    ck_assert_int_eq (t.bbox.y, 49);
    cs_blob_destroy (b);
  }
  free (m);
}
END_TEST

/* Five random ellipses in a w × h mask (row pitch w), with salt-and-pepper noise
 * when noise is set. */
static void
random_mask (uint8_t *m, int w, int h, int noise, uint32_t *seed)
{
  memset (m, 0, (size_t) w * h);
  for (int d = 0; d < 5; d++)
    draw_ellipse (m, w, w, h, lcg (seed) % w, lcg (seed) % h, 3 + lcg (seed) % 30,
        3 + lcg (seed) % 30, lcg (seed) % 180);
  if (noise)
    salt_pepper (m, w, w, h, 0.05, *seed);
}

/* A blob stage of the default config with 50 RANSAC iterations, on the dense
 * (OpenCV) or the run-length path. */
static cs_blob *
make_blob_path (int dense)
{
  cs_blob_config cfg;
  cs_blob_config_default (&cfg);
  cfg.ransac_iterations = 50;
  cfg.dense = dense;
  cs_blob *b = NULL;
  ck_assert_int_eq (cs_blob_create (&cfg, &b), CS_OK);
  return b;
}

/* cs_blob_find_within: the same result as cs_blob_find on the mask with the pixels
 * outside the support zeroed (both paths), whatever lies outside; an empty support or
 * one outside the roi finds nothing. */
START_TEST (test_find_within)
{
  const int FW = 300, FH = 220;
  uint8_t *m = malloc ((size_t) FW * FH), *z = malloc ((size_t) FW * FH);
  uint32_t seed = 777u;
  for (int k = 0; k < 40; k++) {
    random_mask (m, FW, FH, k % 2, &seed);
    const cs_rect roi = { (int) (lcg (&seed) % 40), (int) (lcg (&seed) % 30), FW - 40, FH - 30 };
    cs_rect sup = { (int) (lcg (&seed) % FW) - 20, (int) (lcg (&seed) % FH) - 20,
      (int) (lcg (&seed) % FW), (int) (lcg (&seed) % FH) };
    if (k == 0)
      sup = roi;
    memcpy (z, m, (size_t) FW * FH);
    for (int y = 0; y < FH; y++)
      for (int x = 0; x < FW; x++)
        if (x < sup.x || x >= sup.x + sup.width || y < sup.y || y >= sup.y + sup.height)
          z[(size_t) y * FW + x] = 0;
    const uint8_t *mm = m + (size_t) roi.y * FW + roi.x, *zz = z + (size_t) roi.y * FW + roi.x;
    for (int dense = 0; dense < 2; dense++) {
      cs_blob *b = make_blob_path (dense);
      cs_target tw, tz;
      cs_blob_detail dw, dz;
      ck_assert_int_eq (cs_blob_find_within (b, mm, FW, NULL, roi, sup, FW, FH, NULL, &tw),
          CS_OK);
      cs_blob_get_detail (b, &dw);
      ck_assert_int_eq (cs_blob_find (b, zz, FW, NULL, roi, FW, FH, NULL, &tz), CS_OK);
      cs_blob_get_detail (b, &dz);
      assert_same_result (&tw, &tz, &dw, &dz, k);
      cs_blob_destroy (b);
    }
  }
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  memset (m, 255, (size_t) FW * FH);
  cs_target t;
  const cs_rect roi = { 0, 0, FW, FH };
  ck_assert_int_eq (cs_blob_find_within (b, m, FW, NULL, roi, (cs_rect) { 10, 10, 0, 50 },
          FW, FH, NULL, &t), CS_OK);
  ck_assert (t.lost);
  ck_assert_int_eq (cs_blob_find_within (b, m, FW, NULL, roi, (cs_rect) { FW, 0, 10, 10 },
          FW, FH, NULL, &t), CS_OK);
  ck_assert (t.lost);
  ck_assert_int_eq (cs_blob_find_within (b, m, FW, NULL, roi, (cs_rect) { 0, 0, -1, 10 },
          FW, FH, NULL, &t), CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find_within (b, m, FW, NULL, roi, (cs_rect) { 5, 5, 50, 40 },
          FW, FH, NULL, &t), CS_OK);
  ck_assert (!t.lost);
  ck_assert (t.bbox.x == 5 && t.bbox.y == 5 && t.bbox.width == 50 && t.bbox.height == 40);
  cs_blob_destroy (b);
  free (m);
  free (z);
}
END_TEST

/* cs_blob_find_spans: the result of cs_blob_find_within on the mask zeroed outside
 * the rows' spans, with their bounding box as support; random masks and spans (some
 * rows empty, some spans past the roi), both component paths, and the bad calls. */
START_TEST (test_find_spans)
{
  const int FW = 300, FH = 220;
  uint8_t *m = malloc ((size_t) FW * FH), *z = malloc ((size_t) FW * FH);
  uint8_t *p = malloc ((size_t) FW * FH);
  cs_span *sp = malloc (sizeof (cs_span) * FH);
  uint32_t seed = 4711u;
  for (int i = 0; i < FW * FH; i++)
    p[i] = (uint8_t) lcg (&seed);
  for (int k = 0; k < 40; k++) {
    random_mask (m, FW, FH, k % 2, &seed);
    const cs_rect roi = { (int) (lcg (&seed) % 40), (int) (lcg (&seed) % 30), FW - 40, FH - 30 };
    /* spans in frame columns: random, a quarter empty, some reaching past the roi */
    int bx0 = INT_MAX, bx1 = INT_MIN, by0 = -1, by1 = -1;
    memset (z, 0, (size_t) FW * FH);
    for (int i = 0; i < roi.height; i++) {
      int a = (int) (lcg (&seed) % (FW + 40)) - 20, e = a + (int) (lcg (&seed) % FW);
      if (lcg (&seed) % 4 == 0)
        e = a - (int) (lcg (&seed) % 3);
      sp[i] = (cs_span) { a, e };
      const int ca = MAX (a, roi.x), ce = MIN (e, roi.x + roi.width);
      const int y = roi.y + i;
      for (int x = ca; x < ce; x++)
        z[(size_t) y * FW + x] = m[(size_t) y * FW + x];
      if (ca < ce) {
        bx0 = MIN (bx0, ca);
        bx1 = MAX (bx1, ce);
        if (by0 < 0)
          by0 = y;
        by1 = y;
      }
    }
    const cs_rect box = by0 < 0 ? (cs_rect) { roi.x, roi.y, 0, 0 }
        : (cs_rect) { bx0, by0, bx1 - bx0, by1 - by0 + 1 };
    const size_t o = (size_t) roi.y * FW + roi.x;
    for (int dense = 0; dense < 2; dense++) {
      cs_blob *b = make_blob_path (dense);
      cs_target ts, tz;
      cs_blob_detail ds, dz;
      const uint8_t *pp = k % 3 ? p + o : NULL;
      ck_assert_int_eq (cs_blob_find_spans (b, m + o, FW, pp, roi, sp, FW, FH, NULL, &ts),
          CS_OK);
      cs_blob_get_detail (b, &ds);
      ck_assert_int_eq (cs_blob_find_within (b, z + o, FW, pp, roi, box, FW, FH, NULL, &tz),
          CS_OK);
      cs_blob_get_detail (b, &dz);
      assert_same_result (&ts, &tz, &ds, &dz, k);
      cs_blob_destroy (b);
    }
  }
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  cs_target t;
  const cs_rect roi = { 0, 0, FW, FH };
  ck_assert_int_eq (cs_blob_find_spans (b, m, FW, NULL, roi, NULL, FW, FH, NULL, &t),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find_spans (NULL, m, FW, NULL, roi, sp, FW, FH, NULL, &t),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_blob_find_spans (b, m, FW, NULL, (cs_rect) { 0, 0, FW, FH + 1 }, sp,
          FW, FH, NULL, &t), CS_ERR_ARG);
  for (int i = 0; i < FH; i++)
    sp[i] = (cs_span) { 0, 0 };
  memset (m, 255, (size_t) FW * FH);
  ck_assert_int_eq (cs_blob_find_spans (b, m, FW, NULL, roi, sp, FW, FH, NULL, &t), CS_OK);
  ck_assert (t.lost);              /* no span: nothing is read */
  cs_blob_destroy (b);
  free (m);
  free (z);
  free (p);
  free (sp);
}
END_TEST

/* The support the element passes: cs_classify_stats.target_bbox is the bounding box of
 * the mask's non-zero pixels (tight with a mask, containing them without), and the
 * blob stage within it gives cs_blob_find's result. An orange disc and orange
 * speckles on grey noise, a one-condition model of that orange. */
START_TEST (test_classifier_support)
{
  const int FW = 400, FH = 300;
  uint8_t *rgb = malloc ((size_t) 3 * FW * FH), *mask = malloc ((size_t) FW * FH);
  uint8_t *prob = malloc ((size_t) FW * FH);
  uint32_t seed = 99u;
  cs_model model;
  memset (&model, 0, sizeof model);
  model.version = CS_MODEL_VERSION;
  model.n_e = 10;
  model.n_conditions = 1;
  double h[3], c;
  ck_assert (cs_l1l2l3 (230, 110, 30, CS_ACHROMATIC_DEFAULT, h, &c));
  cs_condition *cd = &model.cond[0];
  for (int j = 0; j < 3; j++)
    cd->h_n[j] = h[j];
  cd->cov[0][0] = cd->cov[1][1] = 4e-4;
  cd->chroma_mean = c;
  cd->chroma_var = 1e-3;
  cd->weight = 1.0;
  cd->learned = true;
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&model, NULL, &cls), CS_OK);
  cs_blob *b = make_blob (CS_BLOB_FIT_BOTH);
  for (int k = 0; k < 12; k++) {
    for (int i = 0; i < FW * FH; i++) {
      uint8_t g = (uint8_t) (100 + lcg (&seed) % 20);
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
    }
    const double cx = 30 + lcg (&seed) % (FW - 60), cy = 30 + lcg (&seed) % (FH - 60);
    for (int y = 0; y < FH; y++)
      for (int x = 0; x < FW; x++)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= 20 * 20 ||
            (k % 3 == 0 && lcg (&seed) % 997 == 0)) {
          rgb[3 * (y * FW + x)] = (uint8_t) (225 + lcg (&seed) % 10);
          rgb[3 * (y * FW + x) + 1] = (uint8_t) (105 + lcg (&seed) % 10);
          rgb[3 * (y * FW + x) + 2] = (uint8_t) (25 + lcg (&seed) % 10);
        }
    const cs_image img = { rgb, FW, FH, 3 * FW, CS_PIX_RGB };
    const cs_rect roi = k % 2 ? (cs_rect) { 0, 0, FW, FH } : (cs_rect) { 20, 10, FW - 60, FH - 30 };
    cs_classify_stats st;
    ck_assert_int_eq (cs_classifier_run (cls, &img, roi, prob, mask, NULL, FW, &st), CS_OK);
    int x0 = FW, y0 = FH, x1 = -1, y1 = -1;
    for (int y = roi.y; y < roi.y + roi.height; y++)
      for (int x = roi.x; x < roi.x + roi.width; x++)
        if (mask[y * FW + x]) {
          x0 = MIN (x0, x);
          x1 = x > x1 ? x : x1;
          y0 = MIN (y0, y);
          y1 = y;
        }
    ck_assert_int_gt (st.n_target, 0);
    ck_assert_int_eq (st.target_bbox.x, x0);
    ck_assert_int_eq (st.target_bbox.y, y0);
    ck_assert_int_eq (st.target_bbox.width, x1 - x0 + 1);
    ck_assert_int_eq (st.target_bbox.height, y1 - y0 + 1);
    const uint8_t *mm = mask + (size_t) roi.y * FW + roi.x, *pp = prob + (size_t) roi.y * FW + roi.x;
    cs_target tw, tf;
    cs_blob_detail dw, df;
    ck_assert_int_eq (cs_blob_find_within (b, mm, FW, pp, roi, st.target_bbox, FW, FH, NULL,
            &tw), CS_OK);
    cs_blob_get_detail (b, &dw);
    ck_assert_int_eq (cs_blob_find (b, mm, FW, pp, roi, FW, FH, NULL, &tf), CS_OK);
    cs_blob_get_detail (b, &df);
    assert_same_result (&tw, &tf, &dw, &df, k);
    ck_assert (!tf.lost);
    /* the rows' spans: each row's first to one past its last target pixel, and the
     * blob stage within them gives the same result again */
    cs_span sp[FH];
    ck_assert_int_eq (cs_classifier_target_spans (cls, sp, roi.height), CS_OK);
    for (int i = 0; i < roi.height; i++) {
      const uint8_t *mr = mask + (size_t) (roi.y + i) * FW;
      int a = -1, e = -1;
      for (int x = roi.x; x < roi.x + roi.width; x++)
        if (mr[x]) {
          if (a < 0)
            a = x;
          e = x + 1;
        }
      if (a < 0)
        ck_assert_int_le (sp[i].x1, sp[i].x0);
      else
        ck_assert_msg (sp[i].x0 == a && sp[i].x1 == e, "frame %d row %d: span %d..%d, "
            "mask %d..%d", k, i, sp[i].x0, sp[i].x1, a, e);
    }
    cs_target ts;
    cs_blob_detail ds;
    ck_assert_int_eq (cs_blob_find_spans (b, mm, FW, pp, roi, sp, FW, FH, NULL, &ts), CS_OK);
    cs_blob_get_detail (b, &ds);
    assert_same_result (&ts, &tw, &ds, &dw, k);
    ck_assert_int_eq (cs_classifier_target_spans (cls, sp, roi.height + 1), CS_ERR_ARG);
    ck_assert_int_eq (cs_classifier_target_spans (cls, NULL, 1), CS_ERR_ARG);
    /* without a mask the box still holds every target pixel */
    cs_classify_stats s2;
    cs_classifier_reset (cls);
    ck_assert_int_eq (cs_classifier_run (cls, &img, roi, NULL, NULL, NULL, FW, &s2), CS_OK);
    cs_classifier_reset (cls);
    cs_classify_stats s3;
    ck_assert_int_eq (cs_classifier_run (cls, &img, roi, NULL, mask, NULL, FW, &s3), CS_OK);
    ck_assert_int_eq (s2.n_target, s3.n_target);
    ck_assert_int_le (s2.target_bbox.x, s3.target_bbox.x);
    ck_assert_int_ge (s2.target_bbox.x + s2.target_bbox.width,
        s3.target_bbox.x + s3.target_bbox.width);
    ck_assert_int_eq (s2.target_bbox.y, s3.target_bbox.y);
    ck_assert_int_eq (s2.target_bbox.height, s3.target_bbox.height);
  }
  /* no target: an empty box */
  memset (rgb, 110, (size_t) 3 * FW * FH);
  const cs_image grey = { rgb, FW, FH, 3 * FW, CS_PIX_RGB };
  cs_classify_stats st;
  ck_assert_int_eq (cs_classifier_run (cls, &grey, (cs_rect) { 0, 0, FW, FH }, prob, mask,
          NULL, FW, &st), CS_OK);
  ck_assert_int_eq (st.n_target, 0);
  ck_assert (st.target_bbox.width == 0 && st.target_bbox.height == 0);
  cs_blob_destroy (b);
  cs_classifier_destroy (cls);
  free (rgb);
  free (mask);
  free (prob);
}
END_TEST

/* The circle fit's AVX2 and scalar paths (CS_NO_AVX2) give the same bits: noisy
 * arcs and full circles, point counts not a multiple of 4, outliers. */
START_TEST (test_circle_scalar_path)
{
  uint32_t seed = 4242u;
  double *xy = malloc (sizeof (double) * 2 * 1203);
  for (int k = 0; k < 30; k++) {
    const int n = 3 + (int) (lcg (&seed) % 1200);
    const double cx = lcg (&seed) % 500, cy = lcg (&seed) % 400, r = 3 + lcg (&seed) % 200;
    const double span = (k % 3 == 0 ? 1.0 : 0.3 + (lcg (&seed) % 70) / 100.0) * 2 * M_PI;
    for (int i = 0; i < n; i++) {
      const double a = span * i / n;
      const double noise = ((lcg (&seed) % 2001) / 1000.0 - 1.0) * (k % 4);
      const int outlier = lcg (&seed) % 10 == 0;
      xy[2 * i] = cx + (r + noise + (outlier ? r / 3 : 0)) * cos (a);
      xy[2 * i + 1] = cy + (r + noise) * sin (a);
    }
    double v[2][5];
    cs_status st[2];
    for (int scalar = 0; scalar < 2; scalar++) {
      if (scalar)
        setenv ("CS_NO_AVX2", "1", 1);
      st[scalar] = cs_fit_circle_robust (xy, n, 100, (unsigned) k, &v[scalar][0],
          &v[scalar][1], &v[scalar][2], &v[scalar][3], &v[scalar][4]);
      unsetenv ("CS_NO_AVX2");
    }
    ck_assert_int_eq (st[0], st[1]);
    if (st[0] == CS_OK)
      for (int j = 0; j < 5; j++)
        ck_assert_msg (v[0][j] == v[1][j], "case %d (n %d): value %d %.17g vs %.17g", k, n,
            j, v[0][j], v[1][j]);
  }
  free (xy);
}
END_TEST

/* The adaptive RANSAC budget (blob.h CS_FIT_CIRCLE_ADAPT_*): on large outlines with
 * 0, 30, 55 and 75 % of the points off the circle (scattered over its box), the fit
 * is as close to the circle as with the full count forced by a copy below the
 * bound's size. A budget stuck at the minimum (8 triples) misses the last case. */
START_TEST (test_circle_adaptive_budget)
{
  uint32_t seed = 99u;
  const int n = 1500;
  double *xy = malloc (sizeof (double) * 2 * n);
  const double share[4] = { 0.0, 0.3, 0.55, 0.75 };
  for (int c = 0; c < 4; c++) {
    const double cx = 400.5, cy = 300.25, r = 180.0;
    for (int i = 0; i < n; i++) {
      const double a = 2 * M_PI * i / n;
      const double noise = ((lcg (&seed) % 2001) / 1000.0 - 1.0) * 0.5;
      if ((lcg (&seed) % 1000) < share[c] * 1000) {
        xy[2 * i] = cx - r + (lcg (&seed) % 3600) / 10.0;
        xy[2 * i + 1] = cy - r + (lcg (&seed) % 3600) / 10.0;
      } else {
        xy[2 * i] = cx + (r + noise) * cos (a);
        xy[2 * i + 1] = cy + (r + noise) * sin (a);
      }
    }
    double ax, ay, ar, ai, bx, by, br, bi;
    ck_assert_int_eq (cs_fit_circle_robust (xy, n, 200, 7, &ax, &ay, &ar, &ai, NULL), CS_OK);
    /* every other point: still a circle, below the adaptive bound (full count) */
    double *half = malloc (sizeof (double) * 2 * (CS_FIT_CIRCLE_ADAPT_POINTS - 1));
    const int m = CS_FIT_CIRCLE_ADAPT_POINTS - 1;
    for (int i = 0; i < m; i++) {
      half[2 * i] = xy[2 * (i * n / m)];
      half[2 * i + 1] = xy[2 * (i * n / m) + 1];
    }
    ck_assert_int_eq (cs_fit_circle_robust (half, m, 200, 7, &bx, &by, &br, &bi, NULL), CS_OK);
    free (half);
    printf ("adaptive budget, %.0f %% off the circle: centre error %.3f px, radius %.3f "
        "(inliers %.3f); full count on %d of the points: %.3f px, %.3f (%.3f)\n",
        100 * share[c], hypot (ax - cx, ay - cy), ar - r, ai, m, hypot (bx - cx, by - cy),
        br - r, bi);
    ck_assert_msg (hypot (ax - cx, ay - cy) < 0.15 && fabs (ar - r) < 0.15,
        "adaptive, %.0f %% off: centre error %g, radius error %g", 100 * share[c],
        hypot (ax - cx, ay - cy), ar - r);
    /* the reference sees a third of the points: its error may be larger */
    ck_assert_msg (hypot (bx - cx, by - cy) < 0.5 && fabs (br - r) < 0.5,
        "full count, %.0f %% off: centre error %g, radius error %g", 100 * share[c],
        hypot (bx - cx, by - cy), br - r);
  }
  free (xy);
}
END_TEST

/* ---- cost of the fits (figures only; the paper: circle slower) ------------------- */

static double
now_s (void)
{
  struct timespec ts;
  clock_gettime (CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

START_TEST (test_fit_cost)
{
  uint8_t *m = calloc (W * H, 1);
  draw_ellipse (m, W, W, H, 120, 100, 50, 50, 0);
  salt_pepper (m, W, W, H, 0.05, 3);
  double tt[3];
  const cs_blob_fit fits[3] = {CS_BLOB_FIT_ELLIPSE, CS_BLOB_FIT_CIRCLE, CS_BLOB_FIT_BOTH};
  const int reps = 30;
  int nb = 0;
  for (int f = 0; f < 3; f++) {
    cs_blob *b = make_blob (fits[f]);
    cs_target t;
    double t0 = now_s ();
    for (int k = 0; k < reps; k++)
      ck_assert_int_eq (cs_blob_find (b, m, W, NULL, full, W, H, NULL, &t), CS_OK);
    tt[f] = (now_s () - t0) / reps;
    cs_blob_detail d;
    cs_blob_get_detail (b, &d);
    nb = d.n_boundary;
    cs_blob_destroy (b);
  }
  /* Fit alone, on the outline points. */
  int n = 0;
  double *xy = malloc (sizeof (double) * 2 * 400);
  for (int i = 0; i < 400; i++) {
    double a = 2 * M_PI * i / 400;
    xy[2 * n] = 100 + 50 * cos (a);
    xy[2 * n + 1] = 80 + 50 * sin (a);
    n++;
  }
  double cx, cy, ma, mi, an, rr;
  double t0 = now_s ();
  for (int k = 0; k < 200; k++)
    ck_assert_int_eq (cs_fit_ellipse_direct (xy, n, &cx, &cy, &ma, &mi, &an), CS_OK);
  double te = (now_s () - t0) / 200;
  t0 = now_s ();
  for (int k = 0; k < 200; k++)
    ck_assert_int_eq (cs_fit_circle_robust (xy, n, 200, k, &cx, &cy, &rr, NULL, NULL),
        CS_OK);
  double tc = (now_s () - t0) / 200;
  ck_assert (fabs (rr - 50) < 1e-6 && fabs (ma - 50) < 1e-6);
  printf ("cost on %dx%d mask, r=50, %d outline points: find(ellipse) %.3f ms, "
      "find(circle) %.3f ms, find(both) %.3f ms; fits alone on 400 points: ellipse "
      "%.1f us, circle (200 RANSAC) %.1f us (x%.0f)\n", W, H, nb, tt[0] * 1e3,
      tt[1] * 1e3, tt[2] * 1e3, te * 1e6, tc * 1e6, tc / te);
  free (xy);
  free (m);
}
END_TEST

/* cs_target_lighting: the most frequent condition under the mask, as a plain count
 * gives it (ties to the lower index), on random masks and maps whose rows are not a
 * multiple of the 16-byte step, with runs of one condition (the step's fast case),
 * offsets inside the buffer, and the -1 cases. */
static int
lighting_naive (const uint8_t *m, const int8_t *l, int stride, cs_rect r)
{
  long h[128] = { 0 };
  for (int y = r.y; y < r.y + r.height; y++)
    for (int x = r.x; x < r.x + r.width; x++)
      if (m[(size_t) y * stride + x] && l[(size_t) y * stride + x] >= 0)
        h[l[(size_t) y * stride + x]]++;
  int best = -1;
  long bc = 0;
  for (int i = 0; i < 128; i++)
    if (h[i] > bc) {
      bc = h[i];
      best = i;
    }
  return best;
}

START_TEST (test_target_lighting)
{
  const int LW = 157, LH = 61;
  uint8_t *m = malloc ((size_t) LW * LH);
  int8_t *l = malloc ((size_t) LW * LH);
  unsigned seed = 7;
  for (int trial = 0; trial < 300; trial++) {
    const int n_cond = 1 + trial % 12, mode = trial % 3;
    for (int i = 0; i < LW * LH; i++) {
      seed = seed * 1103515245u + 12345u;
      const unsigned v = seed >> 8;
      /* mode 0 speckled, 1 long runs of one condition, 2 a few pixels only */
      m[i] = mode == 2 ? (v % 97 == 0 ? 255 : 0)
          : mode == 1 ? (v % 50 ? 255 : 0) : (v % 4 ? (uint8_t) (1 + v % 255) : 0);
      l[i] = mode == 1 ? (int8_t) ((i / 37) % n_cond) : (int8_t) ((int) (v >> 4) % (n_cond + 1) - 1);
    }
    cs_rect r = { (int) (seed % 20), (int) ((seed >> 5) % 10), 1 + (int) ((seed >> 9) % 130),
      1 + (int) ((seed >> 17) % 50) };
    ck_assert_int_eq (cs_target_lighting (m, l, LW, r), lighting_naive (m, l, LW, r));
  }
  /* a tie goes to the lower index; nothing under the mask, NULL, empty: -1 */
  memset (m, 0, (size_t) LW * LH);
  memset (l, -1, (size_t) LW * LH);
  cs_rect all = { 0, 0, LW, LH };
  /* 32 pixels of condition 2 in two whole 16-byte steps of a row against 31 of
   * condition 1 spread over rows: 2 wins by one */
  memset (m + LW, 255, 32);
  memset (l + LW, 2, 32);
  for (int k = 0; k < 31; k++) {
    m[(size_t) (3 + k) * LW + 5] = 255;
    l[(size_t) (3 + k) * LW + 5] = 1;
  }
  ck_assert_int_eq (cs_target_lighting (m, l, LW, all), 2);
  memset (m, 0, (size_t) LW * LH);
  memset (l, -1, (size_t) LW * LH);
  ck_assert_int_eq (cs_target_lighting (m, l, LW, all), -1);
  m[5] = m[40] = m[300] = m[301] = 255;
  l[5] = 3; l[40] = 1; l[300] = 3; l[301] = 1;
  ck_assert_int_eq (cs_target_lighting (m, l, LW, all), 1);
  ck_assert_int_eq (cs_target_lighting (NULL, l, LW, all), -1);
  ck_assert_int_eq (cs_target_lighting (m, NULL, LW, all), -1);
  ck_assert_int_eq (cs_target_lighting (m, l, LW, (cs_rect) { 0, 0, 0, 5 }), -1);
  ck_assert_int_eq (cs_target_lighting (m, l, LW - 1, all), -1);
  free (m);
  free (l);
}
END_TEST

static Suite *
blob_suite (void)
{
  Suite *s = suite_create ("blob");
  TCase *tc = tcase_create ("fit");
  tcase_set_timeout (tc, 60);
  tcase_add_loop_test (tc, test_circle_fits, 0,
      (int) (sizeof circle_cases / sizeof circle_cases[0]));
  tcase_add_test (tc, test_fig16_statistics);
  tcase_add_loop_test (tc, test_rotated_ellipse, 0, (int) (sizeof angles / sizeof angles[0]));
  suite_add_tcase (s, tc);
  TCase *tc2 = tcase_create ("choice");
  tcase_add_test (tc2, test_prefer_nearest);
  tcase_add_test (tc2, test_posterior_mass);
  tcase_add_test (tc2, test_target_shape_wins);
  tcase_add_test (tc2, test_rectangle_loses);
  tcase_add_test (tc2, test_roi_offset);
  tcase_add_test (tc2, test_empty_and_specks);
  tcase_add_test (tc2, test_degenerate_shapes);
  tcase_add_test (tc2, test_bad_args);
  tcase_add_test (tc2, test_random_patch);
  tcase_add_test (tc2, test_fit_cost);
  suite_add_tcase (s, tc2);
  TCase *tc3 = tcase_create ("sparse");
  tcase_set_timeout (tc3, 60);
  tcase_add_loop_test (tc3, test_sparse_equals_dense, 0, 4);
  tcase_add_test (tc3, test_equal_area_tie);
  tcase_add_test (tc3, test_find_within);
  tcase_add_test (tc3, test_find_spans);
  tcase_add_test (tc3, test_classifier_support);
  tcase_add_test (tc3, test_circle_scalar_path);
  tcase_add_test (tc3, test_target_lighting);
  tcase_add_test (tc3, test_circle_adaptive_budget);
  suite_add_tcase (s, tc3);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (blob_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
