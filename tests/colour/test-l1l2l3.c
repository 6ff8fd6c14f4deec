/* tests/colour/test-l1l2l3.c — l1l2l3 (eq. 2) invariances, the achromatic outcome,
 * the fixed-point form, region conversion over every pixel format, gray-world and
 * white-patch estimates and corrections, the HSV baseline, and bad arguments. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/colour.h"
#include "synth.h"

#define W 160
#define H 120

static const double bodies[][3] = {
  { 0.85, 0.30, 0.06 },  /* orange */
  { 0.10, 0.60, 0.20 },  /* green */
  { 0.15, 0.25, 0.80 },  /* blue */
  { 0.60, 0.10, 0.55 },  /* purple */
  { 0.70, 0.50, 0.38 },  /* skin */
  { 0.80, 0.75, 0.10 },  /* yellow */
};
#define N_BODIES ((int) (sizeof bodies / sizeof bodies[0]))

START_TEST (test_invariance)
{
  synth_light lights[3] = { synth_light_neutral (1), synth_light_warm (1),
    synth_light_cool (1) };
  double worst_scale = 0, worst_spec = 0, worst_gamma = 0, min_rgb_change = 1e9;
  double worst_gamma_spec = 0;
  for (int b = 0; b < N_BODIES; b++)
    for (int li = 0; li < 3; li++) {
      double ref[3], h0[3], c0;
      synth_dichromatic (bodies[b], &lights[li], 1.0, 0.0, ref);
      ck_assert (cs_l1l2l3 (255 * ref[0], 255 * ref[1], 255 * ref[2], 1.0, h0, &c0));
      ck_assert (fabs (h0[0] + h0[1] + h0[2] - 1) < 1e-12);
      /* one of the three is exactly 1/2: the chart (l1, l3) holds everything */
      double mx = fmax (h0[0], fmax (h0[1], h0[2]));
      ck_assert (fabs (mx - 0.5) < 1e-12);
      double g0[3];
      cs_l1l2l3 (255 * pow (ref[0], 1 / 2.2), 255 * pow (ref[1], 1 / 2.2),
          255 * pow (ref[2], 1 / 2.2), 1.0, g0, NULL);
      /* intensity (k_b) ×0.2 … ×3 */
      for (double k = 0.2; k <= 3.0001; k += 0.2) {
        double rgb[3], h[3];
        synth_dichromatic (bodies[b], &lights[li], k, 0.0, rgb);
        ck_assert (cs_l1l2l3 (255 * rgb[0], 255 * rgb[1], 255 * rgb[2], 1.0, h, NULL));
        for (int c = 0; c < 3; c++)
          worst_scale = fmax (worst_scale, fabs (h[c] - h0[c]));
        double drgb = 0;
        for (int c = 0; c < 3; c++)
          drgb = fmax (drgb, fabs (rgb[c] - ref[c]) / fmax (ref[c], 1e-9));
        if (fabs (k - 1) > 0.1)
          min_rgb_change = fmin (min_rgb_change, drgb);
        /* after gamma a scaling stays a scaling: still invariant */
        double hg[3];
        cs_l1l2l3 (255 * pow (rgb[0], 1 / 2.2), 255 * pow (rgb[1], 1 / 2.2),
            255 * pow (rgb[2], 1 / 2.2), 1.0, hg, NULL);
        for (int c = 0; c < 3; c++)
          worst_gamma = fmax (worst_gamma, fabs (hg[c] - g0[c]));
      }
      /* white highlights (body + k_s · white) under white light */
      if (li == 0)
        for (double ks = 0.05; ks <= 0.8; ks += 0.05) {
          double rgb[3], h[3], hg[3];
          synth_dichromatic (bodies[b], &lights[0], 0.7, ks, rgb);
          double base[3];
          synth_dichromatic (bodies[b], &lights[0], 0.7, 0.0, base);
          ck_assert (cs_l1l2l3 (255 * rgb[0], 255 * rgb[1], 255 * rgb[2], 1.0, h, NULL));
          for (int c = 0; c < 3; c++)
            worst_spec = fmax (worst_spec, fabs (h[c] - h0[c]));
          cs_l1l2l3 (255 * pow (rgb[0], 1 / 2.2), 255 * pow (rgb[1], 1 / 2.2),
              255 * pow (rgb[2], 1 / 2.2), 1.0, hg, NULL);
          for (int c = 0; c < 3; c++)
            worst_gamma_spec = fmax (worst_gamma_spec, fabs (hg[c] - g0[c]));
        }
    }
  printf ("colour/l1l2l3: max |dl| intensity x0.2..x3 %.2e (after gamma %.2e), "
      "white highlight %.2e (after gamma %.3f); min RGB change %.0f %%\n",
      worst_scale, worst_gamma, worst_spec, worst_gamma_spec, 100 * min_rgb_change);
  ck_assert (worst_scale < 1e-12);
  ck_assert (worst_gamma < 1e-12);
  ck_assert (worst_spec < 1e-12);
  ck_assert (min_rgb_change > 0.15);
  /* gamma bends the highlight invariance: it is measurable, not hidden */
  ck_assert (worst_gamma_spec > 1e-3);
}
END_TEST

/* 8-bit quantisation: invariance holds to the quantisation noise for bright enough
 * pixels, and the fixed-point form agrees with the double form. */
START_TEST (test_quantised)
{
  double worst = 0;
  for (int b = 0; b < N_BODIES; b++) {
    synth_light n = synth_light_neutral (1);
    double ref[3], h0[3];
    synth_dichromatic (bodies[b], &n, 1.0, 0.0, ref);
    cs_l1l2l3 (255 * pow (ref[0], 1 / 2.2), 255 * pow (ref[1], 1 / 2.2),
        255 * pow (ref[2], 1 / 2.2), 1.0, h0, NULL);
    for (double k = 0.3; k <= 1.0001; k += 0.1) {
      double rgb[3], h[3];
      synth_dichromatic (bodies[b], &n, k, 0.0, rgb);
      uint8_t q[3];
      for (int c = 0; c < 3; c++)
        q[c] = synth_encode (rgb[c], 2.2);
      ck_assert (cs_l1l2l3 (q[0], q[1], q[2], CS_ACHROMATIC_DEFAULT, h, NULL));
      for (int c = 0; c < 3; c++)
        worst = fmax (worst, fabs (h[c] - h0[c]));
    }
  }
  printf ("colour/l1l2l3: max |dl| after 8-bit gamma encoding, intensity x0.3..x1: %.4f\n",
      worst);
  ck_assert (worst < 0.03);

  long n = 0, mismatch = 0;
  for (int r = 0; r < 256; r += 3)
    for (int g = 0; g < 256; g += 5)
      for (int b = 0; b < 256; b += 7) {
        double h[3], c;
        uint8_t l1q, l3q, cq;
        bool okd = cs_l1l2l3 (r, g, b, 12, h, &c);
        bool oki = cs_l1l2l3_u8 ((uint8_t) r, (uint8_t) g, (uint8_t) b, 12, &l1q, &l3q,
            &cq);
        ck_assert_int_eq (okd, oki);
        n++;
        if (!okd)
          continue;
        if (abs (l1q - (int) lround (255 * h[0])) > 0
            || abs (l3q - (int) lround (255 * h[2])) > 0
            || abs (cq - (int) lround (127.5 * c)) > 0)
          mismatch++;
        ck_assert_int_le (abs (l1q - (int) (255 * h[0] + 0.5)), 1);
        ck_assert_int_le (abs (l3q - (int) (255 * h[2] + 0.5)), 1);
        ck_assert_int_le (abs (cq - (int) (127.5 * c + 0.5)), 1);
      }
  printf ("colour/l1l2l3: fixed point vs double over %ld colours: %ld differ by one "
      "step (ties)\n", n, mismatch);
  ck_assert (mismatch <= n / 100);
}
END_TEST

/* The analytic Jacobian of (l1, l3, c) (cs_l1l2l3_jacobian) against central finite
 * differences of cs_l1l2l3, at colours of every channel ordering and of several
 * levels (away from ties, where |x| has no derivative). */
START_TEST (test_jacobian)
{
  static const double cols[][3] = {
    { 135, 50, 42 }, { 59, 14, 19 }, { 20, 200, 90 }, { 30, 60, 240 }, { 250, 10, 120 },
    { 90, 91.5, 30 }, { 17, 40, 63 }, { 200, 180, 20 }, { 5.5, 1.5, 3 },
  };
  double worst = 0;
  for (size_t i = 0; i < sizeof cols / sizeof cols[0]; i++) {
    const double *c = cols[i];
    double jac[3][3];
    ck_assert (cs_l1l2l3_jacobian (c[0], c[1], c[2], 1.0, jac));
    for (int k = 0; k < 3; k++) {
      const double e = 1e-5;
      double p[3] = { c[0], c[1], c[2] }, m[3] = { c[0], c[1], c[2] };
      p[k] += e;
      m[k] -= e;
      double hp[3], hm[3], cp, cm;
      ck_assert (cs_l1l2l3 (p[0], p[1], p[2], 1.0, hp, &cp));
      ck_assert (cs_l1l2l3 (m[0], m[1], m[2], 1.0, hm, &cm));
      const double fd[3] = { (hp[0] - hm[0]) / (2 * e), (hp[2] - hm[2]) / (2 * e),
        (cp - cm) / (2 * e) };
      for (int r = 0; r < 3; r++) {
        double scale = fabs (fd[r]) > 1e-3 ? fabs (fd[r]) : 1e-3;
        double rel = fabs (jac[r][k] - fd[r]) / scale;
        if (rel > worst)
          worst = rel;
        ck_assert_msg (rel < 1e-5, "colour %zu d%d/dch%d: analytic %.9g, FD %.9g", i, r,
            k, jac[r][k], fd[r]);
      }
    }
    /* l1 + l2 + l3 = 1 and the 1/2 rule: scaling RGB leaves l1l2l3 and c unchanged,
     * so the Jacobian is orthogonal to the colour itself (Euler: J·RGB = 0) */
    for (int r = 0; r < 3; r++) {
      double dot = jac[r][0] * c[0] + jac[r][1] * c[1] + jac[r][2] * c[2];
      ck_assert_msg (fabs (dot) < 1e-12, "J·RGB row %d = %g", r, dot);
    }
  }
  printf ("colour/l1l2l3: Jacobian vs finite differences: worst relative error %.2g\n",
      worst);
  /* achromatic, black, invalid: false and zeroed */
  double jac[3][3];
  ck_assert (!cs_l1l2l3_jacobian (100, 102, 101, 12.0, jac));
  for (int r = 0; r < 3; r++)
    for (int k = 0; k < 3; k++)
      ck_assert (jac[r][k] == 0.0);
  ck_assert (!cs_l1l2l3_jacobian (0, 0, 0, 0.0, jac));
  ck_assert (!cs_l1l2l3_jacobian (-1, 50, 3, 1.0, jac));
  ck_assert (!cs_l1l2l3_jacobian (NAN, 50, 3, 1.0, jac));
  /* a tie: sign 0, the mean of the two one-sided derivatives */
  double jp[3][3], jm[3][3];
  ck_assert (cs_l1l2l3_jacobian (100, 40, 40, 1.0, jac));
  ck_assert (cs_l1l2l3_jacobian (100, 40 + 1e-9, 40, 1.0, jp));
  ck_assert (cs_l1l2l3_jacobian (100, 40 - 1e-9, 40, 1.0, jm));
  for (int r = 0; r < 3; r++)
    for (int k = 0; k < 3; k++)
      ck_assert (fabs (jac[r][k] - 0.5 * (jp[r][k] + jm[r][k])) < 1e-9);
}
END_TEST

START_TEST (test_achromatic)
{
  double h[3] = { 9, 9, 9 }, c = 9;
  /* exact greys, black, and near-greys below the threshold */
  ck_assert (!cs_l1l2l3 (0, 0, 0, 12, h, &c));
  ck_assert (h[0] == 0 && h[1] == 0 && h[2] == 0 && c == 0);
  for (int v = 0; v < 256; v += 17) {
    ck_assert (!cs_l1l2l3 (v, v, v, 12, h, &c));
    ck_assert (c == 0);
    ck_assert (!cs_l1l2l3 (v, v + 2, v > 0 ? v - 1 : v + 1, 12, h, &c));
    ck_assert (!cs_l1l2l3_u8 ((uint8_t) v, (uint8_t) v, (uint8_t) v, 12, NULL, NULL,
            NULL));
    uint8_t a = 7, b = 7, d = 7;
    ck_assert (!cs_l1l2l3_u8 ((uint8_t) v, (uint8_t) (v + 2 > 255 ? 255 : v + 2),
            (uint8_t) v, 12, &a, &b, &d));
    ck_assert (a == 0 && b == 0 && d == 0);
  }
  /* threshold 0 still flags exact greys (D == 0 is undefined) */
  ck_assert (!cs_l1l2l3 (100, 100, 100, 0, h, NULL));
  ck_assert (cs_l1l2l3 (100, 101, 100, 0, h, NULL));
  /* invalid input */
  ck_assert (!cs_l1l2l3 (-1, 10, 200, 0, h, &c));
  ck_assert (!cs_l1l2l3 (NAN, 10, 200, 0, h, &c));
  ck_assert (!cs_l1l2l3 (INFINITY, 10, 200, 0, h, &c));
  /* just above the threshold: defined */
  ck_assert (cs_l1l2l3 (100, 106, 100, 12, h, NULL));   /* D = 12 */
  ck_assert (!cs_l1l2l3 (100, 105, 100, 12, h, NULL));  /* D = 10 */
  /* chroma magnitude */
  ck_assert (fabs (cs_chroma (255, 0, 0) - 2.0) < 1e-12);
  ck_assert (cs_chroma (80, 80, 80) == 0);
  ck_assert (cs_chroma (0, 0, 0) == 0);
  ck_assert (fabs (cs_chroma (200, 100, 50) - cs_chroma (40, 20, 10)) < 1e-12);
  ck_assert (cs_chroma (200, 100, 50) > cs_chroma (230, 130, 80));  /* + white */
}
END_TEST

static void
repack (const uint8_t *rgb, cs_pixfmt fmt, uint8_t *out, int *stride)
{
  cs_pixlayout lay;
  cs_pixfmt_layout (fmt, &lay);
  *stride = W * lay.bpp + 12;
  memset (out, 0xEE, (size_t) *stride * H);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      uint8_t *o = out + (size_t) y * *stride + (size_t) x * lay.bpp;
      const uint8_t *p = rgb + ((size_t) y * W + x) * 3;
      o[lay.r] = p[0];
      o[lay.g] = p[1];
      o[lay.b] = p[2];
    }
}

START_TEST (test_region_formats)
{
  synth_scene s;
  synth_scene_default (&s, W, H);
  uint8_t *rgb = malloc (W * H * 3), *buf = malloc ((W * 4 + 12) * H);
  synth_render (&s, rgb, W * 3, NULL, 0);
  cs_rect roi = { 30, 20, 90, 70 };
  int n = roi.width * roi.height;
  float *l1 = malloc (n * sizeof (float)), *l3 = malloc (n * sizeof (float));
  float *ch = malloc (n * sizeof (float));
  float *r1 = malloc (n * sizeof (float)), *r3 = malloc (n * sizeof (float));
  float *rc = malloc (n * sizeof (float));
  uint8_t *v = malloc (n), *rv = malloc (n), *cut = malloc (3 * n);
  cs_image ref = { rgb, W, H, W * 3, CS_PIX_RGB };
  ck_assert_int_eq (cs_image_to_l1l2l3 (&ref, roi, 12, r1, r3, rc, rv), CS_OK);
  long nvalid = 0;
  for (int i = 0; i < n; i++) {
    int x = roi.x + i % roi.width, y = roi.y + i / roi.width;
    const uint8_t *p = rgb + ((size_t) y * W + x) * 3;
    double h[3], c;
    bool ok = cs_l1l2l3 (p[0], p[1], p[2], 12, h, &c);
    ck_assert_int_eq (rv[i], ok);
    ck_assert (fabs (r1[i] - h[0]) < 1e-6 && fabs (r3[i] - h[2]) < 1e-6);
    ck_assert (fabs (rc[i] - c) < 1e-6);
    nvalid += ok;
  }
  ck_assert (nvalid > n / 2);
  for (int fmt = 0; fmt < CS_PIX_N_FORMATS; fmt++) {
    int stride;
    repack (rgb, (cs_pixfmt) fmt, buf, &stride);
    cs_image img = { buf, W, H, stride, (cs_pixfmt) fmt };
    ck_assert_int_eq (cs_image_to_l1l2l3 (&img, roi, 12, l1, l3, ch, v), CS_OK);
    ck_assert (memcmp (l1, r1, n * sizeof (float)) == 0);
    ck_assert (memcmp (l3, r3, n * sizeof (float)) == 0);
    ck_assert (memcmp (ch, rc, n * sizeof (float)) == 0);
    ck_assert (memcmp (v, rv, n) == 0);
    ck_assert_int_eq (cs_image_get_rgb (&img, roi, cut), CS_OK);
    for (int y = 0; y < roi.height; y++)
      ck_assert (memcmp (cut + (size_t) y * roi.width * 3,
              rgb + ((size_t) (roi.y + y) * W + roi.x) * 3, roi.width * 3) == 0);
    /* NULL outputs are allowed */
    ck_assert_int_eq (cs_image_to_l1l2l3 (&img, roi, 12, NULL, NULL, NULL, v), CS_OK);
  }
  /* bad regions and arguments */
  cs_rect bad[] = { { -1, 0, 10, 10 }, { 0, 0, W + 1, 10 }, { 0, 0, 0, 5 },
    { 5, H - 2, 10, 5 }, { 0, 0, 10, -1 } };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_int_eq (cs_image_to_l1l2l3 (&ref, bad[i], 12, l1, l3, ch, v), CS_ERR_ARG);
    ck_assert_int_eq (cs_image_get_rgb (&ref, bad[i], cut), CS_ERR_ARG);
  }
  ck_assert_int_eq (cs_image_to_l1l2l3 (NULL, roi, 12, l1, l3, ch, v), CS_ERR_ARG);
  ck_assert_int_eq (cs_image_to_l1l2l3 (&ref, roi, -1, l1, l3, ch, v), CS_ERR_ARG);
  ck_assert_int_eq (cs_image_to_l1l2l3 (&ref, roi, NAN, l1, l3, ch, v), CS_ERR_ARG);
  ck_assert_int_eq (cs_image_get_rgb (&ref, roi, NULL), CS_ERR_ARG);
  cs_image badimg = ref;
  badimg.format = (cs_pixfmt) 99;
  ck_assert_int_eq (cs_image_to_l1l2l3 (&badimg, roi, 12, l1, l3, ch, v), CS_ERR_ARG);
  badimg = ref;
  badimg.stride = 10;
  ck_assert_int_eq (cs_image_get_rgb (&badimg, roi, cut), CS_ERR_ARG);
  free (rgb); free (buf); free (l1); free (l3); free (ch); free (r1); free (r3);
  free (rc); free (v); free (rv); free (cut);
}
END_TEST

/* Gray-world and white-patch recover the illuminant of a grey scene (after gamma the
 * gains are e^(1/γ)); von Kries correction brings the ball's l1l2l3 under a warm lamp
 * back toward its neutral-light value (the paper's Fig. 17 comparison). */
START_TEST (test_illuminant_estimates)
{
  synth_scene s;
  synth_scene_default (&s, W, H);
  s.textured = 0;
  s.n_distractors = 0;
  s.cx = -1000;          /* grey wall only */
  s.bg_level = 0.5;
  uint8_t *rgb = malloc (W * H * 3), *cor = malloc (W * H * 3);
  cs_image img = { rgb, W, H, W * 3, CS_PIX_RGB };
  cs_rect full = { 0, 0, W, H };
  synth_light lights[3] = { synth_light_warm (1), synth_light_cool (1),
    synth_light_kelvin (4500, 0.8) };
  double worst_gw = 0, worst_wp = 0;
  for (int li = 0; li < 3; li++) {
    s.light = lights[li];
    synth_render (&s, rgb, W * 3, NULL, 0);
    double gw[3], wp[3], want[3], mx = 0;
    for (int c = 0; c < 3; c++) {
      want[c] = pow (lights[li].gain[c], 1 / 2.2);
      mx = fmax (mx, want[c]);
    }
    for (int c = 0; c < 3; c++)
      want[c] /= mx;
    ck_assert_int_eq (cs_illum_grayworld (&img, full, gw), CS_OK);
    ck_assert_int_eq (cs_illum_whitepatch (&img, full, 0.99, wp), CS_OK);
    for (int c = 0; c < 3; c++) {
      worst_gw = fmax (worst_gw, fabs (gw[c] - want[c]));
      worst_wp = fmax (worst_wp, fabs (wp[c] - want[c]));
    }
    /* corrected wall is grey */
    ck_assert_int_eq (cs_illum_correct (&img, full, gw, cor, W * 3), CS_OK);
    double m[3] = { 0 };
    for (int i = 0; i < W * H; i++)
      for (int c = 0; c < 3; c++)
        m[c] += cor[3 * i + c];
    for (int c = 1; c < 3; c++)
      ck_assert (fabs (m[c] / m[0] - 1) < 0.03);
  }
  printf ("colour/l1l2l3: illuminant error (max channel) gray-world %.4f, white-patch "
      "%.4f\n", worst_gw, worst_wp);
  ck_assert (worst_gw < 0.02);
  ck_assert (worst_wp < 0.03);

  /* ball under warm light, gray-world corrected, against the ball under neutral */
  synth_scene b;
  synth_scene_default (&b, W, H);
  b.n_distractors = 0;
  b.textured = 0;
  b.bg_level = 0.4;
  uint8_t *truth = malloc (W * H);
  double hn[3], hw[3], hc[3];
  for (int pass = 0; pass < 3; pass++) {
    b.light = pass == 0 ? synth_light_neutral (1) : synth_light_warm (1);
    synth_render (&b, rgb, W * 3, truth, W);
    const uint8_t *src = rgb;
    if (pass == 2) {
      double gw[3];
      ck_assert_int_eq (cs_illum_grayworld (&img, full, gw), CS_OK);
      ck_assert_int_eq (cs_illum_correct (&img, full, gw, cor, W * 3), CS_OK);
      src = cor;
    }
    double acc[3] = { 0 };
    int n = 0;
    for (int i = 0; i < W * H; i++) {
      double h[3];
      if (!truth[i] || !cs_l1l2l3 (src[3 * i], src[3 * i + 1], src[3 * i + 2], 12, h,
              NULL))
        continue;
      for (int c = 0; c < 3; c++)
        acc[c] += h[c];
      n++;
    }
    double *dst = pass == 0 ? hn : pass == 1 ? hw : hc;
    for (int c = 0; c < 3; c++)
      dst[c] = acc[c] / n;
  }
  double dw = hypot (hw[0] - hn[0], hw[2] - hn[2]);
  double dc = hypot (hc[0] - hn[0], hc[2] - hn[2]);
  printf ("colour/l1l2l3: ball chart distance to neutral: warm %.4f, warm gray-world "
      "corrected %.4f\n", dw, dc);
  ck_assert (dc < 0.5 * dw);

  /* bad arguments */
  double e[3];
  ck_assert_int_eq (cs_illum_grayworld (NULL, full, e), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_grayworld (&img, full, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_whitepatch (&img, full, 0, e), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_whitepatch (&img, full, 1.5, e), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_whitepatch (&img, full, NAN, e), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_whitepatch (&img, (cs_rect) { 0, 0, W + 1, H }, 0.9, e),
      CS_ERR_ARG);
  double zero[3] = { 1, 0, 1 }, nan3[3] = { 1, NAN, 1 }, one[3] = { 1, 1, 1 };
  ck_assert_int_eq (cs_illum_correct (&img, full, zero, cor, W * 3), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_correct (&img, full, nan3, cor, W * 3), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_correct (&img, full, one, cor, W * 3 - 1), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_correct (&img, full, one, NULL, W * 3), CS_ERR_ARG);
  /* a black image has no usable pixel */
  memset (rgb, 0, W * H * 3);
  ck_assert_int_eq (cs_illum_grayworld (&img, full, e), CS_ERR_NODATA);
  ck_assert_int_eq (cs_illum_whitepatch (&img, full, 0.99, e), CS_ERR_NODATA);
  free (rgb); free (cor); free (truth);
}
END_TEST

START_TEST (test_hsv_baseline)
{
  double h, s, v;
  cs_rgb_to_hsv (255, 0, 0, &h, &s, &v);
  ck_assert (h == 0 && s == 1 && v == 1);
  cs_rgb_to_hsv (0, 255, 0, &h, &s, &v);
  ck_assert (fabs (h - 120) < 1e-9);
  cs_rgb_to_hsv (0, 0, 255, &h, NULL, NULL);
  ck_assert (fabs (h - 240) < 1e-9);
  cs_rgb_to_hsv (255, 0, 128, &h, &s, NULL);
  ck_assert (h > 329 && h < 331);
  cs_rgb_to_hsv (90, 90, 90, &h, &s, &v);
  ck_assert (h == 0 && s == 0 && fabs (v - 90 / 255.0) < 1e-12);

  /* tuned on a labelled frame it finds the ball of that frame, also a red one whose
   * hue range wraps through 0° */
  double bodies2[2][3] = { { 0.85, 0.30, 0.06 }, { 0.80, 0.04, 0.09 } };
  uint8_t *rgb = malloc (W * H * 3), *truth = malloc (W * H), *mask = malloc (W * H);
  for (int k = 0; k < 2; k++) {
    synth_scene sc;
    synth_scene_default (&sc, W, H);
    memcpy (sc.body, bodies2[k], sizeof sc.body);
    synth_render (&sc, rgb, W * 3, truth, W);
    cs_image img = { rgb, W, H, W * 3, CS_PIX_RGB };
    cs_rect full = { 0, 0, W, H };
    cs_hsv_range r;
    ck_assert_int_eq (cs_hsv_tune (&img, truth, W, full, 0.98, 0.02, &r), CS_OK);
    if (k == 1)
      ck_assert (r.h_lo > r.h_hi);     /* wraps */
    int nt;
    ck_assert_int_eq (cs_hsv_classify (&r, &img, full, mask, W, &nt), CS_OK);
    double f1 = synth_f1 (mask, W, truth, W, W, H, 0, 0, 0, 0, NULL, NULL);
    printf ("colour/l1l2l3: HSV tuned on its own frame (%s): H %.1f-%.1f, F1 %.3f\n",
        k ? "red, wrapping" : "orange", r.h_lo, r.h_hi, f1);
    ck_assert (f1 > 0.9);
    long cnt = 0;
    for (int i = 0; i < W * H; i++)
      cnt += mask[i] != 0;
    ck_assert_int_eq (cnt, nt);
    /* roi-only writes */
    memset (mask, 0x33, W * H);
    ck_assert_int_eq (cs_hsv_classify (&r, &img, (cs_rect) { 10, 10, 20, 20 }, mask, W,
            NULL), CS_OK);
    ck_assert_int_eq (mask[0], 0x33);
    ck_assert_int_eq (mask[W * H - 1], 0x33);
    /* bad arguments */
    cs_hsv_range bad = r;
    bad.s_lo = NAN;
    ck_assert_int_eq (cs_hsv_classify (&bad, &img, full, mask, W, NULL), CS_ERR_ARG);
    bad = r;
    bad.v_hi = 1.5;
    ck_assert_int_eq (cs_hsv_classify (&bad, &img, full, mask, W, NULL), CS_ERR_ARG);
    bad = r;
    bad.h_lo = 400;
    ck_assert_int_eq (cs_hsv_classify (&bad, &img, full, mask, W, NULL), CS_ERR_ARG);
    ck_assert_int_eq (cs_hsv_classify (&r, &img, full, mask, W - 1, NULL), CS_ERR_ARG);
    ck_assert_int_eq (cs_hsv_classify (NULL, &img, full, mask, W, NULL), CS_ERR_ARG);
    ck_assert_int_eq (cs_hsv_tune (&img, truth, W, full, 0, 0.02, &r), CS_ERR_ARG);
    ck_assert_int_eq (cs_hsv_tune (&img, truth, W, full, 0.9, -1, &r), CS_ERR_ARG);
    ck_assert_int_eq (cs_hsv_tune (&img, NULL, W, full, 0.9, 0.02, &r), CS_ERR_ARG);
    ck_assert_int_eq (cs_hsv_tune (&img, truth, W, (cs_rect) { 0, 0, 0, 0 }, 0.9, 0.02,
            &r), CS_ERR_ARG);
    memset (truth, 0, W * H);
    ck_assert_int_eq (cs_hsv_tune (&img, truth, W, full, 0.9, 0.02, &r), CS_ERR_NODATA);
  }
  free (rgb); free (truth); free (mask);
}
END_TEST

static Suite *
l1l2l3_suite (void)
{
  Suite *s = suite_create ("colour/l1l2l3");
  TCase *tc = tcase_create ("l1l2l3");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_invariance);
  tcase_add_test (tc, test_quantised);
  tcase_add_test (tc, test_achromatic);
  tcase_add_test (tc, test_jacobian);
  tcase_add_test (tc, test_region_formats);
  tcase_add_test (tc, test_illuminant_estimates);
  tcase_add_test (tc, test_hsv_baseline);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (l1l2l3_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
