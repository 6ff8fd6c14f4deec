/* tests/sim: embedded spectra and the scene renderer of the simulated camera.
 * Every test checks numbers against the geometry/photometry the header promises. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/scene.h"
#include "colorservo/spectra.h"

#define DEG (M_PI / 180.0)

/* ------------------------------------------------------------------ helpers */

static cs_scene *
make_scene (const cs_scene_config *cfg)
{
  cs_scene *s = NULL;
  ck_assert_int_eq (cs_scene_create (cfg, &s), CS_OK);
  ck_assert_ptr_nonnull (s);
  return s;
}

typedef struct {
  int w, h;
  uint8_t *rgb;   /* packed RGB */
  uint8_t *mask;
} frame;

static frame
frame_new (int w, int h)
{
  frame f = {w, h, calloc ((size_t) w * h * 3, 1), calloc ((size_t) w * h, 1)};
  ck_assert (f.rgb && f.mask);
  return f;
}

static void
frame_free (frame *f)
{
  free (f->rgb);
  free (f->mask);
}

static void
render (cs_scene *s, frame *f, double t, double pan, double tilt, cs_scene_truth *gt)
{
  ck_assert_int_eq (cs_scene_render (s, t, pan, tilt, f->rgb, f->w * 3, CS_PIX_RGB,
          f->mask, f->w, gt), CS_OK);
}

/* Centroid and count of the mask. */
static int
mask_centroid (const frame *f, double *cx, double *cy)
{
  double sx = 0, sy = 0;
  int n = 0;
  for (int y = 0; y < f->h; y++)
    for (int x = 0; x < f->w; x++)
      if (f->mask[y * f->w + x]) {
        sx += x;
        sy += y;
        n++;
      }
  *cx = n ? sx / n : NAN;
  *cy = n ? sy / n : NAN;
  return n;
}

/* Mean linear (decoded) RGB over a rectangle, skipping target pixels. */
static void
mean_linear (const frame *f, int x0, int y0, int w, int h, double out[3])
{
  double s[3] = {0, 0, 0};
  int n = 0;
  for (int y = y0; y < y0 + h; y++)
    for (int x = x0; x < x0 + w; x++) {
      if (f->mask[y * f->w + x])
        continue;
      const uint8_t *p = f->rgb + (y * f->w + x) * 3;
      for (int c = 0; c < 3; c++)
        s[c] += cs_spectra_decode (p[c]);
      n++;
    }
  ck_assert_int_gt (n, 0);
  for (int c = 0; c < 3; c++)
    out[c] = s[c] / n;
}

static void
quiet (cs_scene_config *c)
{
  c->noise_shot = 0.0;
  c->noise_read = 0.0;
}

/* ------------------------------------------------------------------ spectra */

START_TEST (test_spectra_tables)
{
  double v[CS_SPECTRA_N], rgb[3], g[3];
  ck_assert_uint_ge (cs_spectra_count (CS_SPECTRA_ILLUMINANT), 20);
  ck_assert_uint_eq (cs_spectra_count (CS_SPECTRA_DAYLIGHT_BASIS), 3);
  ck_assert_uint_eq (cs_spectra_count (CS_SPECTRA_CAMERA), 3);
  ck_assert_uint_ge (cs_spectra_count (CS_SPECTRA_REFLECTANCE), 54);
  ck_assert_uint_eq (cs_spectra_count (CS_SPECTRA_N_KINDS), 0);
  ck_assert_ptr_null (cs_spectra_name (CS_SPECTRA_CAMERA, 3));
  ck_assert_str_eq (cs_spectra_name (CS_SPECTRA_CAMERA, 0), "R");
  /* published values: D65 at 400 nm, cc:red at 700 nm */
  ck_assert_int_eq (cs_spectra_get (CS_SPECTRA_ILLUMINANT, "D65", v), CS_OK);
  ck_assert_double_eq_tol (v[0], 82.7549, 1e-3);
  ck_assert_double_eq_tol (v[16], 100.0, 1e-3);
  ck_assert_int_eq (cs_spectra_get (CS_SPECTRA_REFLECTANCE, "cc:red", v), CS_OK);
  ck_assert (v[30] > 0.3 && v[5] < 0.1);
  ck_assert_int_eq (cs_spectra_get (CS_SPECTRA_REFLECTANCE, "no such", v), CS_ERR_ARG);
  ck_assert_int_eq (cs_spectra_get (CS_SPECTRA_REFLECTANCE, NULL, v), CS_ERR_ARG);
  ck_assert_int_eq (cs_spectra_get (CS_SPECTRA_N_KINDS, "D65", v), CS_ERR_ARG);
  /* white balance at D65: a white under D65 comes out (1, 1, 1) */
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, "D65", v);
  ck_assert_int_eq (cs_spectra_white_balance (v, g), CS_OK);
  cs_spectra_camera_raw (NULL, v, rgb);
  for (int c = 0; c < 3; c++)
    ck_assert_double_eq_tol (g[c] * rgb[c], 1.0, 1e-12);
  /* under illuminant A the same white is reddish: R/B well above 1 */
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, "A", v);
  cs_spectra_camera_raw (NULL, v, rgb);
  double rb = (g[0] * rgb[0]) / (g[2] * rgb[2]);
  printf ("white under A with D65 balance: R/B = %.2f\n", rb);
  ck_assert (rb > 1.5);
  memset (v, 0, sizeof v);
  ck_assert_int_eq (cs_spectra_white_balance (v, g), CS_ERR_ARG);
  ck_assert_int_eq (cs_spectra_encode (0.0), 0);
  ck_assert_int_eq (cs_spectra_encode (1.0), 255);
  ck_assert_int_eq (cs_spectra_encode (0.5), 186);
  ck_assert_double_eq_tol (cs_spectra_decode (186), 0.5, 0.005);
}
END_TEST

START_TEST (test_spectra_daylight)
{
  double d65[CS_SPECTRA_N], day[CS_SPECTRA_N], a[CS_SPECTRA_N], bb[CS_SPECTRA_N];
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, "D65", d65);
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, "A", a);
  ck_assert_int_eq (cs_spectra_daylight (6504.0, day), CS_OK);
  ck_assert_int_eq (cs_spectra_blackbody (2856.0, bb), CS_OK);
  double e1 = 0, e2 = 0;
  for (int i = 0; i < CS_SPECTRA_N; i++) {
    e1 = fmax (e1, fabs (day[i] - d65[i]) / d65[i]);
    e2 = fmax (e2, fabs (bb[i] - a[i]) / a[i]);
  }
  printf ("daylight(6504 K) vs D65: max rel. error %.4f; Planck(2856 K) vs A: %.4f\n",
      e1, e2);
  ck_assert (e1 < 0.02);
  ck_assert (e2 < 0.02);
  /* the sweep light is continuous across its Planck/daylight mix */
  double lo[CS_SPECTRA_N], hi[CS_SPECTRA_N];
  for (double t = 3000.0; t < 7500.0; t += 50.0) {
    ck_assert_int_eq (cs_spectra_cct_light (t, lo), CS_OK);
    ck_assert_int_eq (cs_spectra_cct_light (t + 50.0, hi), CS_OK);
    for (int i = 0; i < CS_SPECTRA_N; i++)
      ck_assert (fabs (hi[i] - lo[i]) / lo[i] < 0.06);
    /* bluer as it gets hotter: camera B/R of a white rises */
    double cl[3], ch[3];
    cs_spectra_camera_raw (NULL, lo, cl);
    cs_spectra_camera_raw (NULL, hi, ch);
    ck_assert_msg (ch[2] / ch[0] > cl[2] / cl[0], "B/R not rising at %.0f K", t);
  }
  ck_assert_int_eq (cs_spectra_daylight (3000.0, day), CS_ERR_ARG);
  ck_assert_int_eq (cs_spectra_blackbody (500.0, day), CS_ERR_ARG);
  ck_assert_int_eq (cs_spectra_cct_light (NAN, day), CS_ERR_ARG);
  ck_assert_int_eq (cs_spectra_daylight (5000.0, NULL), CS_ERR_ARG);
}
END_TEST

/* ------------------------------------------------------------------ geometry */

/* The rendered ball's centre and radius match the ground-truth projection. */
START_TEST (test_centre_and_radius)
{
  const cs_trajectory trajs[] = {CS_TRAJ_PASS_BY, CS_TRAJ_APPROACH, CS_TRAJ_FIGURE_EIGHT};
  double worst_c = 0, worst_r = 0;
  for (size_t k = 0; k < 3; k++) {
    cs_scene_config cfg;
    cs_scene_config_default (&cfg);
    cfg.trajectory = trajs[k];
    cfg.amplitude = trajs[k] == CS_TRAJ_APPROACH ? 1.5 : 0.9;
    cs_scene *s = make_scene (&cfg);
    frame f = frame_new (cfg.width, cfg.height);
    for (int i = 0; i < 8; i++) {
      double t = i * 1.3;
      double pan = 8.0 * sin (t), tilt = 3.0 * cos (t);
      cs_scene_truth gt, gt2;
      render (s, &f, t, pan, tilt, &gt);
      ck_assert (gt.visible);
      double mx, my;
      int n = mask_centroid (&f, &mx, &my);
      ck_assert_int_eq (n, gt.pixels);
      double ec = hypot (mx - gt.u, my - gt.v);
      /* an off-axis sphere images as an ellipse: semi-minor axis f·R/z (the
       * truth's radius), semi-major larger by 1/cos θ (θ off the optical axis), so
       * the area-equivalent radius is f·R/z / sqrt(cos θ) */
      double cos_t = gt.cam[2] / sqrt (gt.cam[0] * gt.cam[0] + gt.cam[1] * gt.cam[1] +
          gt.cam[2] * gt.cam[2]);
      double req = sqrt (n / M_PI) * sqrt (cos_t);
      double sxx = 0, syy = 0, sxy = 0;
      for (int y = gt.bbox.y; y < gt.bbox.y + gt.bbox.height; y++)
        for (int x = gt.bbox.x; x < gt.bbox.x + gt.bbox.width; x++)
          if (f.mask[y * f.w + x]) {
            sxx += (x - mx) * (x - mx);
            syy += (y - my) * (y - my);
            sxy += (x - mx) * (y - my);
          }
      sxx /= n;
      syy /= n;
      sxy /= n;
      double lmin = 0.5 * (sxx + syy) - sqrt (0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
      double minor = 2.0 * sqrt (lmin + 1.0 / 12.0);   /* + pixel-quantisation term */
      double em = fabs (minor - gt.radius) / gt.radius;
      ck_assert_msg (em < 0.03, "minor axis %.2f vs f.R/z %.2f", minor, gt.radius);
      double er = fmax (em, fabs (req - gt.radius) / gt.radius);
      worst_c = fmax (worst_c, ec);
      worst_r = fmax (worst_r, er);
      ck_assert_msg (ec < 1.0, "centre error %.3f px (traj %d, t %.1f)", ec, (int) k, t);
      ck_assert_msg (er < 0.03, "radius error %.2f%%", 100 * er);
      /* radius is fx·R/z of the camera-frame centre */
      ck_assert_double_eq_tol (gt.radius, cfg.fx * 0.1 / gt.cam[2], 1e-9);
      /* the truth without rendering agrees with the render's */
      ck_assert_int_eq (cs_scene_truth_at (s, t, pan, tilt, &gt2), CS_OK);
      ck_assert_double_eq_tol (gt2.u, gt.u, 1e-9);
      ck_assert_int_le (abs (gt2.pixels - gt.pixels), 2 + gt.pixels / 500);
      /* the pixels the mask marks are the ball's colour: the interior (mask pixels
       * whose 4-neighbours are in the mask too) is reddish (R ≫ G, B); around it, in
       * the bounding box grown by 3 px, no pixel off the mask and its neighbours is */
      int red_in = 0, n_in = 0, red_out = 0, n_out = 0;
      for (int y = gt.bbox.y - 3; y < gt.bbox.y + gt.bbox.height + 3; y++)
        for (int x = gt.bbox.x - 3; x < gt.bbox.x + gt.bbox.width + 3; x++) {
          if (x < 1 || y < 1 || x >= f.w - 1 || y >= f.h - 1)
            continue;
          const uint8_t *p = f.rgb + (y * f.w + x) * 3;
          const uint8_t *mk = f.mask + y * f.w + x;
          bool red = p[0] > 40 && p[0] > 2.2 * p[1] && p[0] > 2.2 * p[2];
          int nb = !!mk[0] + !!mk[-1] + !!mk[1] + !!mk[-f.w] + !!mk[f.w];
          if (nb == 5) {
            red_in += red;
            n_in++;
          } else if (nb == 0) {
            red_out += red;
            n_out++;
          }
        }
      ck_assert_msg (red_in > 0.85 * n_in, "only %d of %d ball pixels reddish (the rest: highlight)", red_in,
          n_in);
      ck_assert_msg (red_out < 0.01 * n_out + 2, "%d reddish pixels around the ball",
          red_out);
    }
    frame_free (&f);
    cs_scene_destroy (s);
  }
  printf ("centre: worst error %.3f px; radius: worst error %.2f%%\n", worst_c,
      100 * worst_r);
}
END_TEST

/* Turning the head by Δ moves the image of a still ball by −fx·tan Δ. */
START_TEST (test_pan_tilt_shift)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.center[2] = 4.0;
  cs_scene *s = make_scene (&cfg);
  frame f = frame_new (cfg.width, cfg.height);
  double u0, v0, u, v;
  render (s, &f, 0.0, 0.0, 0.0, NULL);
  mask_centroid (&f, &u0, &v0);
  ck_assert_double_eq_tol (u0, cfg.cx, 0.5);
  ck_assert_double_eq_tol (v0, cfg.cy, 0.5);
  const double deltas[] = {-15.0, -5.0, 2.0, 10.0, 20.0};
  double worst = 0;
  for (int i = 0; i < 5; i++) {
    double d = deltas[i];
    render (s, &f, 0.0, d, 0.0, NULL);
    mask_centroid (&f, &u, &v);
    double e = fabs ((u - u0) - (-cfg.fx * tan (d * DEG)));
    worst = fmax (worst, e);
    ck_assert_msg (e < 1.0, "pan %.0f: shift %.2f px, expected %.2f", d, u - u0,
        -cfg.fx * tan (d * DEG));
    ck_assert_double_eq_tol (v, v0, 0.5);
    /* tilt up moves the ball down the image: v = cy + fy·tan Δ */
    double dt = d * 0.6;
    render (s, &f, 0.0, 0.0, dt, NULL);
    mask_centroid (&f, &u, &v);
    e = fabs ((v - v0) - cfg.fy * tan (dt * DEG));
    worst = fmax (worst, e);
    ck_assert_msg (e < 1.0, "tilt %.0f: shift %.2f px", dt, v - v0);
  }
  printf ("pan/tilt image shift: worst error vs f·tan(Δ) %.3f px\n", worst);
  frame_free (&f);
  cs_scene_destroy (s);
}
END_TEST

START_TEST (test_trajectories)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  double p[3];
  /* pass-by: starts at the centre, reaches +A after half a period, −A after 1.5 */
  cfg.trajectory = CS_TRAJ_PASS_BY;
  cs_scene *s = make_scene (&cfg);
  cs_scene_target_position (s, 0.0, p);
  ck_assert_double_eq_tol (p[0], 0.0, 1e-9);
  cs_scene_target_position (s, cfg.period / 2, p);
  ck_assert_double_eq_tol (p[0], cfg.amplitude, 1e-9);
  cs_scene_target_position (s, 1.5 * cfg.period, p);
  ck_assert_double_eq_tol (p[0], -cfg.amplitude, 1e-9);
  /* steady pace in the middle of a pass: speed ≈ (π/2)·2A/period at the centre */
  double q[3];
  cs_scene_target_position (s, 0.0, p);
  cs_scene_target_position (s, 0.01, q);
  ck_assert_double_eq_tol ((q[0] - p[0]) / 0.01, M_PI * cfg.amplitude / cfg.period, 0.01);
  ck_assert_int_eq (cs_scene_target_position (s, -1.0, p), CS_ERR_ARG);
  cs_scene_destroy (s);
  /* approach: z spans centre ± A */
  cfg.trajectory = CS_TRAJ_APPROACH;
  cfg.amplitude = 1.5;
  s = make_scene (&cfg);
  double zmin = 1e9, zmax = -1e9;
  for (double t = 0; t < cfg.period; t += 0.05) {
    cs_scene_target_position (s, t, p);
    zmin = fmin (zmin, p[2]);
    zmax = fmax (zmax, p[2]);
  }
  ck_assert_double_eq_tol (zmin, cfg.center[2] - 1.5, 0.01);
  ck_assert_double_eq_tol (zmax, cfg.center[2] + 1.5, 0.01);
  cs_scene_destroy (s);
}
END_TEST

/* ------------------------------------------------------------------ light */

/* Lights off: the room keeps only the ambient light — darker by the configured ratio,
 * and its colour moves to the ambient's (white balance fixed at D65). */
START_TEST (test_lights_off)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  quiet (&cfg);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.center[0] = -1.0;   /* ball off to the side, image centre sees the far wall */
  cfg.lighting = CS_LIGHT_LIGHTS_OFF;
  cfg.event_time = 2.0;
  cfg.off_duration = 3.0;
  cs_scene *s = make_scene (&cfg);
  frame f = frame_new (cfg.width, cfg.height);
  cs_scene_truth on, off, back;
  double m_on[3], m_off[3], m_back[3];
  /* the grey tiles of the far wall around the image centre: neutral under the
   * ambient D65 alone (the white-balance light) */
  frame fo = frame_new (cfg.width, cfg.height);
  render (s, &fo, 2.0, 0, 0, &off);
  uint8_t *sel = calloc ((size_t) f.w * f.h, 1);
  int nsel = 0;
  for (int y = 140; y < 340; y++)
    for (int x = 220; x < 420; x++) {
      const uint8_t *p = fo.rgb + (y * f.w + x) * 3;
      if (abs (p[0] - p[1]) <= 2 && abs (p[2] - p[1]) <= 2 && !fo.mask[y * f.w + x]) {
        sel[y * f.w + x] = 1;
        nsel++;
      }
    }
  ck_assert_int_gt (nsel, 2000);
  memcpy (fo.mask, sel, (size_t) f.w * f.h);
  for (int i = 0; i < f.w * f.h; i++)
    fo.mask[i] = !sel[i];
  frame *frames[3] = {&f, &f, &f};
  const double times[3] = {1.9, 2.0, 5.1};
  double *means[3] = {m_on, m_off, m_back};
  cs_scene_truth *gts[3] = {&on, &off, &back};
  for (int k = 0; k < 3; k++) {
    render (s, frames[k], times[k], 0, 0, gts[k]);
    /* average over the selection only: reuse the mean helper with fo's mask */
    uint8_t *keep = f.mask;
    f.mask = fo.mask;
    mean_linear (&f, 220, 140, 200, 200, means[k]);
    f.mask = keep;
  }
  free (sel);
  frame_free (&fo);
  ck_assert (on.light.lamp_on && !off.light.lamp_on && back.light.lamp_on);
  ck_assert_double_eq_tol (off.light.lamp_intensity, 0.0, 1e-12);
  ck_assert_str_eq (off.light.name, "off:D65");
  ck_assert_str_eq (on.light.name, "FL2+D65");
  /* expected for a grey wall facing −z: lamp·(n·l) + ambient vs ambient alone */
  double l = sqrt (0.45 * 0.45 + 0.75 * 0.75 + 0.5 * 0.5);
  double kb = 0.5 / l;
  double amb = 0.75 * cfg.ambient_intensity;   /* a wall's share of the sky-like ambient */
  double ratio = amb / (cfg.lamp_intensity * kb + amb);
  double got = m_off[1] / m_on[1];
  printf ("lights-off: G ratio %.3f (expected %.3f); B/R on %.3f off %.3f\n", got, ratio,
      m_on[2] / m_on[0], m_off[2] / m_off[0]);
  ck_assert_double_eq_tol (got, ratio, 0.05 * ratio);
  /* colour: predicted from the spectra, white under (FL2·k + D65) vs D65 alone */
  double fl2[CS_SPECTRA_N], d65[CS_SPECTRA_N], g[3], rf[3], rd[3], M[9], of[3], od[3];
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, "FL2", fl2);
  cs_spectra_get (CS_SPECTRA_ILLUMINANT, "D65", d65);
  cs_spectra_white_balance (d65, g);
  ck_assert_int_eq (cs_spectra_colour_matrix (d65, M), CS_OK);
  cs_spectra_camera_raw (NULL, fl2, rf);
  cs_spectra_camera_raw (NULL, d65, rd);
  for (int c = 0; c < 3; c++) {
    of[c] = od[c] = 0;
    for (int j = 0; j < 3; j++) {
      of[c] += M[3 * c + j] * g[j] * rf[j];
      od[c] += M[3 * c + j] * g[j] * rd[j];
    }
  }
  double pred_on[3];
  for (int c = 0; c < 3; c++)
    pred_on[c] = cfg.lamp_intensity * kb * of[c] / of[1] +
        amb * od[c] / od[1];
  double br_pred = pred_on[2] / pred_on[0];
  ck_assert_double_eq_tol (m_on[2] / m_on[0], br_pred, 0.06 * br_pred);
  ck_assert_double_eq_tol (m_off[2] / m_off[0], 1.0, 0.06);   /* grey under D65 */
  ck_assert (fabs (m_off[2] / m_off[0] - m_on[2] / m_on[0]) > 0.1);
  /* and the lamp comes back */
  ck_assert_double_eq_tol (m_back[1], m_on[1], 0.01 * m_on[1]);
  frame_free (&f);
  cs_scene_destroy (s);
}
END_TEST

START_TEST (test_temperature_sweep)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  quiet (&cfg);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.center[0] = -1.0;
  cfg.lighting = CS_LIGHT_TEMPERATURE_SWEEP;
  cfg.event_time = 1.0;
  cfg.sweep_duration = 4.0;
  cfg.ambient_intensity = 0.05;
  cs_scene *s = make_scene (&cfg);
  frame f = frame_new (cfg.width, cfg.height);
  double prev = 0, first = 0, last = 0;
  for (int i = 0; i <= 6; i++) {
    cs_scene_truth gt;
    double m[3], t = i;
    render (s, &f, t, 0, 0, &gt);
    mean_linear (&f, 300, 220, 40, 40, m);
    double expect = i <= 1 ? 3000.0 : (i >= 5 ? 7500.0 : 3000.0 + (i - 1) * 4500.0 / 4);
    ck_assert_double_eq_tol (gt.light.cct, expect, 1e-6);
    double br = m[2] / m[0];
    if (i == 0)
      first = br;
    if (i >= 2 && i <= 5)
      ck_assert_msg (br > prev + 0.02, "B/R not rising at %d K", (int) gt.light.cct);
    prev = br;
    last = br;
  }
  printf ("temperature sweep 3000 -> 7500 K: wall B/R %.3f -> %.3f\n", first, last);
  ck_assert (first < 0.6 && last > 1.05);
  frame_free (&f);
  cs_scene_destroy (s);
}
END_TEST

/* 100 Hz flicker at 30 fps: the frame brightness repeats every 3 frames. */
START_TEST (test_flicker)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  quiet (&cfg);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.center[0] = -1.0;
  cfg.lighting = CS_LIGHT_FLICKER;
  cfg.flicker_depth = 0.5;
  cfg.exposure_time = 0.002;
  cs_scene *s = make_scene (&cfg);
  frame f = frame_new (cfg.width, cfg.height);
  double g[9];
  for (int i = 0; i < 9; i++) {
    double m[3];
    cs_scene_truth gt;
    render (s, &f, 0.1 + i / 30.0, 0, 0, &gt);
    mean_linear (&f, 300, 220, 40, 40, m);
    g[i] = m[1];
  }
  double lo = 1e9, hi = 0;
  for (int i = 0; i < 9; i++) {
    lo = fmin (lo, g[i]);
    hi = fmax (hi, g[i]);
    if (i >= 3)
      ck_assert_double_eq_tol (g[i], g[i - 3], 0.01 * g[i]);
  }
  printf ("flicker: frame G %.3f .. %.3f (period 3 frames)\n", lo, hi);
  ck_assert (hi / lo > 1.2);
  frame_free (&f);
  cs_scene_destroy (s);
}
END_TEST

/* Dichromatic features: a whitish highlight on the ball and a cast shadow on the wall. */
START_TEST (test_highlight_and_shadow)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  quiet (&cfg);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.center[2] = 5.2;   /* close to the far wall so the shadow is near */
  cfg.target_diameter = 0.4;
  cfg.n_distractors = 0;
  cfg.light_dir[0] = -0.3;   /* lamp behind the camera: the shadow falls on the far wall */
  cfg.light_dir[1] = 0.3;
  cfg.light_dir[2] = -0.9;
  cs_scene *s = make_scene (&cfg);
  frame f = frame_new (cfg.width, cfg.height);
  cs_scene_truth gt;
  render (s, &f, 0.0, 0.0, 0.0, &gt);
  /* the highlight (lamp-coloured interface term) lifts G far above the body's */
  int hist[256] = {0}, nb = 0, gmax = 0;
  for (int i = 0; i < f.w * f.h; i++)
    if (f.mask[i]) {
      int g = f.rgb[i * 3 + 1];
      hist[g]++;
      nb++;
      gmax = g > gmax ? g : gmax;
    }
  int med = 0;
  for (int acc = 0; med < 256 && (acc += hist[med]) < nb / 2; med++)
    ;
  printf ("highlight: ball G median %d, max %d\n", med, gmax);
  ck_assert_int_gt (gmax, 150);
  ck_assert_int_lt (med, 90);
  /* shadow centre: along −l from the ball to the far wall; compared with the same
   * pixels when the ball is elsewhere, the wall keeps only the ambient term */
  double n = sqrt (cfg.light_dir[0] * cfg.light_dir[0] + cfg.light_dir[1] * cfg.light_dir[1] +
      cfg.light_dir[2] * cfg.light_dir[2]);
  double l[3] = {cfg.light_dir[0] / n, cfg.light_dir[1] / n, cfg.light_dir[2] / n};
  double k = (cfg.room_front - gt.world[2]) / (-l[2]);
  double q[3] = {gt.world[0] - k * l[0], gt.world[1] - k * l[1], cfg.room_front};
  double u, v;
  cs_scene_project (s, 0, 0, q, NULL, &u, &v);
  cs_scene_config c2 = cfg;
  c2.center[0] += 1.5;
  cs_scene *s2 = make_scene (&c2);
  frame f2 = frame_new (cfg.width, cfg.height);
  render (s2, &f2, 0.0, 0.0, 0.0, NULL);
  double in[3], out[3];
  mean_linear (&f, (int) u - 2, (int) v - 2, 5, 5, in);
  mean_linear (&f2, (int) u - 2, (int) v - 2, 5, 5, out);
  double kb = -l[2];
  double amb = 0.75 * cfg.ambient_intensity;   /* a wall's share of the ambient */
  double expect = amb / (amb + kb * cfg.lamp_intensity);
  printf ("shadow at (%.0f, %.0f): G ratio to lit %.3f (expected %.3f)\n", u, v,
      in[1] / out[1], expect);
  ck_assert_double_eq_tol (in[1] / out[1], expect, 0.05 * expect);
  frame_free (&f2);
  cs_scene_destroy (s2);
  frame_free (&f);
  cs_scene_destroy (s);
}
END_TEST

/* ------------------------------------------------------------------ sensor */

START_TEST (test_determinism_and_noise)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  cfg.noise_shot = 0.0;
  cfg.noise_read = 0.01;
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.center[0] = -1.0;
  cs_scene *a = make_scene (&cfg), *b = make_scene (&cfg);
  cfg.seed = 2;
  cs_scene *c = make_scene (&cfg);
  cfg.noise_read = 0.0;
  cs_scene *q = make_scene (&cfg);
  frame fa = frame_new (cfg.width, cfg.height), fb = frame_new (cfg.width, cfg.height);
  frame fc = frame_new (cfg.width, cfg.height), fq = frame_new (cfg.width, cfg.height);
  render (a, &fa, 0.5, 1, 1, NULL);
  render (b, &fb, 0.5, 1, 1, NULL);
  render (c, &fc, 0.5, 1, 1, NULL);
  render (q, &fq, 0.5, 1, 1, NULL);
  size_t nb = (size_t) fa.w * fa.h * 3;
  ck_assert (memcmp (fa.rgb, fb.rgb, nb) == 0);
  ck_assert (memcmp (fa.rgb, fc.rgb, nb) != 0);
  /* same seed, next frame: fresh noise */
  render (b, &fb, 0.5 + 1 / 30.0, 1, 1, NULL);
  ck_assert (memcmp (fa.rgb, fb.rgb, nb) != 0);
  /* measured noise vs configured: σ_code ≈ σ_lin · d(code)/dv around the mean */
  double s1 = 0, s2 = 0, sm = 0;
  int n = 0;
  for (int y = 200; y < 280; y++)
    for (int x = 280; x < 360; x++) {
      size_t i = ((size_t) y * fa.w + x) * 3 + 1;
      double d = (double) fa.rgb[i] - fq.rgb[i];
      s1 += d;
      s2 += d * d;
      sm += fq.rgb[i];
      n++;
    }
  double sd = sqrt (s2 / n - (s1 / n) * (s1 / n));
  double code = sm / n, vlin = cs_spectra_decode ((uint8_t) lround (code));
  double slope = 255.0 / 2.2 * pow (vlin, 1.0 / 2.2 - 1.0);
  double expect = 0.01 * slope;
  printf ("read noise 0.01: measured %.2f codes, expected %.2f (mean code %.0f)\n", sd,
      expect, code);
  ck_assert_double_eq_tol (sd, expect, 0.2 * expect);
  frame_free (&fa);
  frame_free (&fb);
  frame_free (&fc);
  frame_free (&fq);
  cs_scene_destroy (a);
  cs_scene_destroy (b);
  cs_scene_destroy (c);
  cs_scene_destroy (q);
}
END_TEST

/* A head turning during the exposure smears the image along the motion; the ball's
 * centroid stays on the ground truth of the mid-exposure pose. */
START_TEST (test_motion_blur)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  quiet (&cfg);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.exposure_time = 1.0 / 120.0;
  cs_scene *s = make_scene (&cfg);
  frame f = frame_new (cfg.width, cfg.height), g = frame_new (cfg.width, cfg.height);
  cs_scene_truth gt, gt2;
  render (s, &f, 0.5, 3.0, 0.0, &gt);
  ck_assert_int_eq (cs_scene_render_moving (s, 0.5, 3.0, 0.0, 0.0, 0.0, g.rgb, g.w * 3,
          CS_PIX_RGB, g.mask, g.w, &gt2), CS_OK);
  ck_assert (memcmp (f.rgb, g.rgb, (size_t) f.w * f.h * 3) == 0);   /* rate 0 = still */
  const double rate = 120.0;   /* deg/s: blur = rate·te·fx·π/180 px */
  double blur = rate * cfg.exposure_time * M_PI / 180.0 * cfg.fx;
  ck_assert_int_eq (cs_scene_render_moving (s, 0.5, 3.0, 0.0, rate, 0.0, g.rgb, g.w * 3,
          CS_PIX_RGB, g.mask, g.w, &gt2), CS_OK);
  ck_assert_double_eq_tol (gt2.u, gt.u, 1e-9);
  ck_assert_int_eq (gt2.pixels, gt.pixels);
  /* along the ball's centre row the blurred frame is the still frame averaged over
   * the sub-poses (3 image shifts spread over the blur length, linear light) */
  int yc = (int) lround (gt.v);
  const uint8_t *rs = f.rgb + (size_t) yc * f.w * 3, *rb = g.rgb + (size_t) yc * f.w * 3;
  double e_pred = 0, e_still = 0;
  for (int x = (int) (gt.u - 50); x <= (int) (gt.u + 50); x++)
    for (int c = 0; c < 3; c++) {
      double pred = 0;
      for (int q = 0; q < 3; q++) {
        /* turning right moves the image left: the sample at x saw x + shift */
        double xs = x + blur * ((double) q / 2 - 0.5);
        int xi = (int) floor (xs);
        double w = xs - xi;
        pred += (1.0 / 3) * ((1 - w) * cs_spectra_decode (rs[xi * 3 + c]) +
            w * cs_spectra_decode (rs[(xi + 1) * 3 + c]));
      }
      double v = cs_spectra_decode (rb[x * 3 + c]);
      e_pred += fabs (v - pred);
      e_still += fabs (v - cs_spectra_decode (rs[x * 3 + c]));
    }
  printf ("motion blur %.1f px: |blurred - predicted| %.3f, |blurred - still| %.3f\n",
      blur, e_pred, e_still);
  ck_assert (e_pred < 0.25 * e_still);
  ck_assert_int_eq (cs_scene_render_moving (s, 0.5, 0, 0, NAN, 0, g.rgb, g.w * 3,
          CS_PIX_RGB, NULL, 0, NULL), CS_ERR_ARG);
  frame_free (&f);
  frame_free (&g);
  cs_scene_destroy (s);
}
END_TEST

/* Shot noise: variance proportional to the linear signal (per pixel). */
START_TEST (test_shot_noise)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  cs_scene_config_set_camera (&cfg, 320, 240, 60.0);
  cfg.noise_read = 0.0;
  cfg.noise_shot = 0.001;
  cs_scene *a = make_scene (&cfg);
  cfg.noise_shot = 0.0;
  cs_scene *q = make_scene (&cfg);
  frame fa = frame_new (cfg.width, cfg.height), fq = frame_new (cfg.width, cfg.height);
  render (a, &fa, 0.25, 0, 0, NULL);
  render (q, &fq, 0.25, 0, 0, NULL);
  double got = 0, want = 0;
  int n = 0;
  for (size_t i = 0; i < (size_t) fa.w * fa.h * 3; i++) {
    uint8_t c = fq.rgb[i];
    if (c < 40 || c > 230)
      continue;   /* stay away from clipping and the steep dark end */
    double v = cs_spectra_decode (c);
    double slope = 255.0 / 2.2 * pow (v, 1.0 / 2.2 - 1.0);
    double d = (double) fa.rgb[i] - c;
    got += d * d;
    want += 0.001 * v * slope * slope + 1.0 / 12.0;
    n++;
  }
  ck_assert_int_gt (n, 10000);
  printf ("shot noise 0.001: measured rms %.2f codes, expected %.2f\n", sqrt (got / n),
      sqrt (want / n));
  ck_assert_double_eq_tol (sqrt (got / n), sqrt (want / n), 0.2 * sqrt (want / n));
  frame_free (&fa);
  frame_free (&fq);
  cs_scene_destroy (a);
  cs_scene_destroy (q);
}
END_TEST

/* Every packed format carries the same colours. */
START_TEST (test_formats)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  cs_scene_config_set_camera (&cfg, 160, 120, 60.0);
  cs_scene *s = make_scene (&cfg);
  uint8_t ref[160 * 120 * 3];
  ck_assert_int_eq (cs_scene_render (s, 1.0, 0, 0, ref, 160 * 3, CS_PIX_RGB, NULL, 0,
          NULL), CS_OK);
  for (int fmt = 0; fmt < CS_PIX_N_FORMATS; fmt++) {
    cs_pixlayout lay;
    cs_pixfmt_layout ((cs_pixfmt) fmt, &lay);
    int stride = 160 * lay.bpp + 8;
    uint8_t *buf = calloc ((size_t) stride * 120, 1);
    ck_assert_int_eq (cs_scene_render (s, 1.0, 0, 0, buf, stride, (cs_pixfmt) fmt, NULL,
            0, NULL), CS_OK);
    for (int y = 0; y < 120; y++)
      for (int x = 0; x < 160; x++) {
        const uint8_t *p = buf + y * stride + x * lay.bpp, *r = ref + (y * 160 + x) * 3;
        ck_assert (p[lay.r] == r[0] && p[lay.g] == r[1] && p[lay.b] == r[2]);
        if (lay.bpp == 4)
          ck_assert_int_eq (p[6 - lay.r - lay.g - lay.b], 255);
      }
    free (buf);
  }
  cs_scene_destroy (s);
}
END_TEST

/* ------------------------------------------------------------------ errors */

/* The window and off_ambient (scene.h): while the lamp is off the ambient is scaled
 * by off_ambient; the window's beam adds window_intensity·(n·window_dir) to the room
 * points it reaches — on the far wall (ambient share 0.75, n·D = 0.3/|D|) and on the
 * floor (1, 0.6/|D|) — stays on through the lights-off and never reaches the ball. */
START_TEST (test_window_and_off_ambient)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  quiet (&cfg);
  cs_scene_config_set_camera (&cfg, 320, 240, 60.0);
  cfg.trajectory = CS_TRAJ_STATIC;
  cfg.lighting = CS_LIGHT_LIGHTS_OFF;
  cfg.event_time = 1.0;
  cfg.off_ambient = 0.3;
  cs_scene *plain = make_scene (&cfg);
  cfg.window_intensity = 0.8;
  cs_scene *win = make_scene (&cfg);
  cs_scene_light on, off;
  ck_assert_int_eq (cs_scene_light_at (win, 0.5, &on), CS_OK);
  ck_assert_int_eq (cs_scene_light_at (win, 1.5, &off), CS_OK);
  ck_assert_double_eq_tol (on.ambient_intensity, cfg.ambient_intensity, 1e-12);
  ck_assert_double_eq_tol (off.ambient_intensity, 0.3 * cfg.ambient_intensity, 1e-12);
  ck_assert_double_eq_tol (off.window_intensity, 0.8, 1e-12);
  ck_assert (!off.lamp_on);

  frame a = frame_new (cfg.width, cfg.height), b = frame_new (cfg.width, cfg.height);
  const double dn = sqrt (0.7 * 0.7 + 0.6 * 0.6 + 0.3 * 0.3);
  const double amb = off.ambient_intensity;
  const double r_wall = (0.75 * amb + 0.8 * 0.3 / dn) / (0.75 * amb);
  const double r_floor = (amb + 0.8 * 0.6 / dn) / amb;
  const double times[2] = {0.5, 1.5};
  for (int k = 0; k < 2; k++) {
    render (win, &a, times[k], 0, 0, NULL);
    render (plain, &b, times[k], 0, 0, NULL);
    int changed = 0, darker = 0, ball_diff = 0, n_wall = 0, n_floor = 0, n_other = 0;
    for (int i = 0; i < a.w * a.h; i++) {
      const uint8_t *pa = a.rgb + 3 * i, *pb = b.rgb + 3 * i;
      bool diff = memcmp (pa, pb, 3) != 0;
      if (a.mask[i]) {
        ball_diff += diff;
        continue;
      }
      if (!diff)
        continue;
      changed++;
      darker += pa[1] < pb[1];
      /* neutral tiles lit by the ambient alone (lights off): the ratio is exact */
      if (k == 1 && abs (pb[0] - pb[1]) <= 2 && abs (pb[2] - pb[1]) <= 2 && pb[1] >= 40 &&
          pa[1] < 250) {
        double r = cs_spectra_decode (pa[1]) / cs_spectra_decode (pb[1]);
        if (fabs (r - r_wall) < 0.06 * r_wall)
          n_wall++;
        else if (fabs (r - r_floor) < 0.06 * r_floor)
          n_floor++;
        else
          n_other++;
      }
    }
    printf ("window t=%.1f: %d px lit, ball px differing %d; neutral lights-off ratios: "
        "%d wall (%.2f), %d floor (%.2f), %d other\n", times[k], changed, ball_diff, n_wall,
        r_wall, n_floor, r_floor, n_other);
    ck_assert_int_gt (changed, a.w * a.h / 50);     /* a patch, */
    ck_assert_int_lt (changed, a.w * a.h / 4);      /* not the room */
    ck_assert_int_eq (darker, 0);
    ck_assert_int_eq (ball_diff, 0);
    if (k == 1) {
      ck_assert_int_gt (n_wall, 50);   /* the floor's lit tiles are wood or too dark */
      ck_assert_int_le (n_other, (n_wall + n_floor) / 10);   /* edge pixels only */
    }
  }
  frame_free (&a);
  frame_free (&b);
  cs_scene_destroy (win);
  cs_scene_destroy (plain);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_scene_config ok, c;
  cs_scene *s = (cs_scene *) 0x1;
  cs_scene_config_default (&ok);
  ck_assert_int_eq (cs_scene_config_validate (&ok), CS_OK);
#define BAD(stmt) do { c = ok; stmt; \
    ck_assert_int_eq (cs_scene_config_validate (&c), CS_ERR_ARG); \
    ck_assert_int_eq (cs_scene_create (&c, &s), CS_ERR_ARG); \
    ck_assert_ptr_eq (s, (cs_scene *) 0x1); } while (0)
  BAD (c.width = 4);
  BAD (c.height = 100000);
  BAD (c.fx = 0);
  BAD (c.fy = NAN);
  BAD (c.cx = INFINITY);
  BAD (c.target_diameter = 0);
  BAD (c.target_diameter = 3);
  BAD (strcpy (c.target_reflectance, "cc:unobtainium"));
  BAD (memset (c.lamp, 'x', sizeof c.lamp));
  BAD (strcpy (c.ambient, ""));
  BAD (strcpy (c.white_ref, "cc:red"));   /* a reflectance is not a light */
  BAD (c.trajectory = CS_TRAJ_N);
  BAD (c.trajectory = (cs_trajectory) -1);
  BAD (c.lighting = CS_LIGHT_N);
  BAD (c.period = 0);
  BAD (c.amplitude = -1);
  BAD (c.center[2] = 0.2);                 /* inside/behind the camera */
  BAD (c.center[2] = 5.95);                /* through the far wall */
  BAD (c.amplitude = 3.0);                 /* pass-by through the side walls */
  BAD (c.center[1] = NAN);
  BAD (c.room_front = 0.1);
  BAD (c.floor_y = 0.5);
  BAD (c.ceiling_y = -1);
  BAD (c.n_distractors = 7);
  BAD (c.light_dir[0] = c.light_dir[1] = c.light_dir[2] = 0);
  BAD (c.lamp_intensity = -0.1);
  BAD (c.specular = 11);
  BAD (c.shininess = 0.5);
  BAD (c.off_level = 1.5);
  BAD (c.off_ambient = -0.1);
  BAD (c.window_intensity = -1);
  BAD (strcpy (c.window, "cc:red"));
  BAD (c.window_dir[0] = 0.5);              /* the sun must shine in through the left wall */
  BAD (c.window_rect[1] = 3.0);             /* z1 < z0 */
  BAD (c.window_rect[3] = 2.0);             /* above the ceiling */
  BAD (c.cct_start = 500);
  BAD (c.sweep_duration = 0);
  BAD (c.flicker_hz = 0);
  BAD (c.flicker_depth = 2);
  BAD (c.exposure_time = 0);
  BAD (c.exposure = 0);
  BAD (c.noise_shot = -1);
  BAD (c.noise_read = 1);
  c = ok;
  c.trajectory = CS_TRAJ_APPROACH;
  c.amplitude = 2.8;                       /* z down to 0.2 m */
  ck_assert_int_eq (cs_scene_config_validate (&c), CS_ERR_ARG);
#undef BAD
  ck_assert_int_eq (cs_scene_config_validate (NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_create (&ok, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_create (NULL, &s), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_config_set_camera (&c, 640, 480, 0.5), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_config_set_camera (&c, 2, 480, 60), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_config_set_camera (NULL, 640, 480, 60), CS_ERR_ARG);
  cs_scene_destroy (NULL);

  /* bad render arguments */
  cs_scene_config_set_camera (&ok, 64, 48, 60);
  cs_scene *g = make_scene (&ok);
  uint8_t buf[64 * 48 * 4], m[64 * 48];
  cs_scene_truth gt;
  ck_assert_int_eq (cs_scene_render (g, 0, 0, 0, NULL, 64 * 3, CS_PIX_RGB, NULL, 0, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, 0, 0, 0, buf, 64 * 3 - 1, CS_PIX_RGB, NULL, 0,
          NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, 0, 0, 0, buf, 64 * 3, CS_PIX_RGBX, NULL, 0, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, 0, 0, 0, buf, 64 * 3, CS_PIX_N_FORMATS, NULL, 0,
          NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, 0, 0, 0, buf, 64 * 3, CS_PIX_RGB, m, 10, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, -1, 0, 0, buf, 64 * 3, CS_PIX_RGB, NULL, 0, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, NAN, 0, 0, buf, 64 * 3, CS_PIX_RGB, NULL, 0,
          NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (g, 0, INFINITY, 0, buf, 64 * 3, CS_PIX_RGB, NULL, 0,
          NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_render (NULL, 0, 0, 0, buf, 64 * 3, CS_PIX_RGB, NULL, 0,
          NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_truth_at (g, 0, NAN, 0, &gt), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_light_at (g, -2, &gt.light), CS_ERR_ARG);
  ck_assert_int_eq (cs_scene_project (g, 0, 0, NULL, NULL, NULL, NULL), CS_ERR_ARG);
  /* the ball behind the camera: not visible, no crash */
  ck_assert_int_eq (cs_scene_render (g, 0, 180, 0, buf, 64 * 3, CS_PIX_RGB, m, 64, &gt),
      CS_OK);
  ck_assert (!gt.visible && gt.pixels == 0 && isnan (gt.u));
  ck_assert_ptr_null (cs_trajectory_name (CS_TRAJ_N));
  ck_assert_str_eq (cs_trajectory_name (CS_TRAJ_FIGURE_EIGHT), "figure-eight");
  ck_assert_str_eq (cs_lighting_name (CS_LIGHT_LIGHTS_OFF), "lights-off");
  cs_scene_destroy (g);
}
END_TEST

/* ------------------------------------------------------------------ speed */

START_TEST (test_speed)
{
  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  cfg.lighting = CS_LIGHT_TEMPERATURE_SWEEP;
  cs_scene *s = make_scene (&cfg);
  uint8_t *buf = malloc (640 * 480 * 4);
  struct timespec t0, t1;
  const int n = 60;
  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &t0);
  for (int i = 0; i < n; i++)
    ck_assert_int_eq (cs_scene_render (s, i / 30.0, 0.3 * i, 0.1 * i, buf, 640 * 4,
            CS_PIX_RGBX, NULL, 0, NULL), CS_OK);
  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &t1);
  double dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  double fps = n / dt;
  printf ("render 640x480 RGBx, moving head, temperature sweep: %.1f ms/frame = %.0f fps "
      "(one core, CPU time)\n", 1e3 * dt / n, fps);
  /* while the head slews at 120 deg/s the frame averages sub-poses (motion blur) */
  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &t0);
  for (int i = 0; i < 20; i++)
    ck_assert_int_eq (cs_scene_render_moving (s, i / 30.0, 4.0 * i, 0.0, 120.0, 0.0, buf,
            640 * 4, CS_PIX_RGBX, NULL, 0, NULL), CS_OK);
  clock_gettime (CLOCK_PROCESS_CPUTIME_ID, &t1);
  double dtb = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  printf ("render 640x480 RGBx, slewing at 120 deg/s (motion blur): %.1f ms/frame = %.0f fps\n",
      1e3 * dtb / 20, 20 / dtb);
  /* a loose floor: the figure above is what matters; this catches a 3x regression.
   * Instrumented runs (valgrind, sanitizers) only report the figure. */
  if (!getenv ("CS_UNDER_VALGRIND") && !getenv ("CS_UNDER_SANITIZER"))
    ck_assert (fps > 10.0);
  free (buf);
  cs_scene_destroy (s);
}
END_TEST

static Suite *
scene_suite (void)
{
  Suite *s = suite_create ("sim");
  TCase *tc = tcase_create ("spectra");
  tcase_add_test (tc, test_spectra_tables);
  tcase_add_test (tc, test_spectra_daylight);
  suite_add_tcase (s, tc);
  tc = tcase_create ("scene");
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_centre_and_radius);
  tcase_add_test (tc, test_pan_tilt_shift);
  tcase_add_test (tc, test_trajectories);
  tcase_add_test (tc, test_lights_off);
  tcase_add_test (tc, test_temperature_sweep);
  tcase_add_test (tc, test_flicker);
  tcase_add_test (tc, test_highlight_and_shadow);
  tcase_add_test (tc, test_determinism_and_noise);
  tcase_add_test (tc, test_motion_blur);
  tcase_add_test (tc, test_shot_noise);
  tcase_add_test (tc, test_formats);
  tcase_add_test (tc, test_window_and_off_ambient);
  tcase_add_test (tc, test_bad_config);
  tcase_add_test (tc, test_speed);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (scene_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
