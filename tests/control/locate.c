/* control/locate: 3D position from head pose + (α, β) + apparent size (section 3.6). */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/locate.h"
#include "colorservo/plant.h"
#ifdef CS_HAVE_BLOB
#include "colorservo/blob.h"
#endif

static void
config_640 (cs_locate_config *lc)
{
  cs_locate_config_default (lc);
  lc->camera = (cs_camera) { .fx = 800, .fy = 800, .cx = 319.5, .cy = 239.5,
    .width = 640, .height = 480 };
  lc->target_diameter = 0.2;
}

/* The measured radius: from a rendered disc mask through the blob stage when it is
 * built, else the true radius plus Gaussian noise (σ = 0.25 px). */
static double
measure_radius (double u, double v, double r, uint64_t *rng, const char **how)
{
#ifdef CS_HAVE_BLOB
  static uint8_t mask[480 * 640];
  memset (mask, 0, sizeof mask);
  for (int y = (int) floor (v - r - 1); y <= (int) ceil (v + r + 1); y++)
    for (int x = (int) floor (u - r - 1); x <= (int) ceil (u + r + 1); x++)
      if (x >= 0 && y >= 0 && x < 640 && y < 480 && (x - u) * (x - u) + (y - v) * (y - v) <= r * r)
        mask[y * 640 + x] = 255;
  cs_blob_config bc;
  cs_blob_config_default (&bc);
  cs_blob *blob;
  ck_assert_int_eq (cs_blob_create (&bc, &blob), CS_OK);
  cs_target t;
  cs_rect roi = { 0, 0, 640, 480 };
  ck_assert_int_eq (cs_blob_find (blob, mask, 640, NULL, roi, 640, 480, NULL, &t), CS_OK);
  cs_blob_destroy (blob);
  ck_assert (!t.lost);
  *how = "blob circle fit on a rendered disc mask";
  (void) rng;
  return t.radius;
#else
  *how = "true radius + N(0, 0.25 px)";
  return r + 0.25 * cs_plant_gauss (rng);
#endif
}

START_TEST (test_distance_7m)
{
  cs_locate_config lc;
  config_640 (&lc);
  cs_locate *loc;
  ck_assert_int_eq (cs_locate_create (&lc, &loc), CS_OK);
  uint64_t rng = 21;
  const double d = 7.0, R = 0.1;
  const double r_true = 800 * R / sqrt (d * d - R * R);   /* 11.43 px */
  double worst_raw = 0, worst_filt = 0;
  const char *how = "";
  cs_location out;
  for (int k = 0; k < 60; k++) {
    /* the ball wanders by sub-pixel steps around the image centre */
    const double u = 319.5 + 6 * sin (k * 0.37) + 0.13 * k / 60.0, v = 239.5 + 4 * cos (k * 0.29);
    const double r = measure_radius (u, v, r_true, &rng, &how);
    ck_assert_int_eq (cs_locate_step (loc, 0, 0, u, v, r, 1.0 / 30, false, &out), CS_OK);
    ck_assert (out.valid && !out.lost);
    worst_raw = fmax (worst_raw, fabs (out.distance_raw - d) / d);
    if (k >= 15)
      worst_filt = fmax (worst_filt, fabs (out.distance - d) / d);
  }
  printf ("distance at 7 m (r = %.2f px, %s): worst raw error %.2f%%, filtered %.2f%%\n",
      r_true, how, 100 * worst_raw, 100 * worst_filt);
  ck_assert_msg (worst_filt < 0.02, "filtered distance error %.3f%%", 100 * worst_filt);
  ck_assert_double_lt (worst_raw, 0.05);
  /* a lost frame keeps the last location, flagged */
  ck_assert_int_eq (cs_locate_step (loc, 0, 0, NAN, NAN, NAN, 1.0 / 30, true, &out), CS_OK);
  ck_assert (out.lost && out.valid);
  ck_assert_double_eq_tol (out.distance, d, 0.02 * d);
  cs_locate_destroy (loc);
}
END_TEST

START_TEST (test_direction_and_point)
{
  /* the plant projects known 3D points; locate recovers direction and position */
  cs_plant_config pc;
  cs_plant_config_default (&pc);
  pc.noise_px = 0;
  pc.noise_radius = 0;
  cs_locate_config lc;
  config_640 (&lc);
  lc.tau = 0;
  cs_locate *loc;
  ck_assert_int_eq (cs_locate_create (&lc, &loc), CS_OK);
  const double poses[][2] = { { 0, 0 }, { 30, 0 }, { -20, 15 }, { 60, -25 } };
  const double pts[][3] = { { 0.3, 0.2, 4 }, { 2.5, -0.5, 4 }, { -1.5, 1.5, 4 }, { 4, -1.5, 2.5 } };
  double worst_dir = 0, worst_pos = 0;
  for (int i = 0; i < 4; i++) {
    pc.traj.type = CS_TRAJ_STATIC;
    memcpy (pc.traj.p0, pts[i], sizeof pts[i]);
    pc.initial_pan = poses[i][0];
    pc.initial_tilt = poses[i][1];
    cs_plant *pl;
    ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
    cs_target m;
    cs_plant_truth tr;
    cs_plant_observe (pl, &m, &tr);
    ck_assert_msg (tr.visible, "point %d not visible", i);
    cs_location out;
    cs_locate_reset (loc);
    ck_assert_int_eq (cs_locate_step (loc, tr.pose.pan, tr.pose.tilt, m.cx, m.cy, m.radius,
            1.0 / 30, false, &out), CS_OK);
    worst_dir = fmax (worst_dir, fmax (fabs (out.azimuth - tr.azimuth),
            fabs (out.elevation - tr.elevation)));
    const double dp = sqrt (pow (out.x - tr.pos[0], 2) + pow (out.y - tr.pos[1], 2) +
        pow (out.z - tr.pos[2], 2));
    worst_pos = fmax (worst_pos, dp / tr.distance);
    if (fabs (tr.pose.tilt) < 1e-9)     /* tilt 0: azimuth = pan + α exactly */
      ck_assert_double_eq_tol (out.azimuth, tr.pose.pan + out.alpha, 1e-9);
    /* to first order the paper's pose + (α, β) */
    ck_assert_double_lt (fabs (out.elevation - (tr.pose.tilt + out.beta)), 1.0);
    cs_plant_destroy (pl);
  }
  ck_assert_msg (worst_dir < 1e-6, "direction error %.3g deg", worst_dir);
  /* only the on-axis size formula's approximation is left: < 0.5 % */
  ck_assert_msg (worst_pos < 0.005, "position error %.3f%%", 100 * worst_pos);
  cs_locate_destroy (loc);
}
END_TEST

START_TEST (test_lowpass)
{
  cs_locate_config lc;
  config_640 (&lc);
  lc.tau = 0.3;
  cs_locate *loc;
  ck_assert_int_eq (cs_locate_create (&lc, &loc), CS_OK);
  uint64_t rng = 4;
  double raw_var = 0, filt_var = 0;
  cs_location out;
  const double r0 = 800 * 0.1 / 5.0;
  for (int k = 0; k < 300; k++) {
    const double r = r0 + 0.4 * cs_plant_gauss (&rng);
    cs_locate_step (loc, 0, 0, 320, 240, r, 1.0 / 30, false, &out);
    if (k > 30) {
      raw_var += pow (out.distance_raw - 5.0, 2);
      filt_var += pow (out.distance - 5.0, 2);
    }
  }
  ck_assert_msg (filt_var < 0.2 * raw_var, "low-pass: %.4g vs %.4g", filt_var, raw_var);
  /* radius below min_radius: no distance update */
  cs_locate_step (loc, 0, 0, 320, 240, 0.2, 1.0 / 30, false, &out);
  ck_assert_double_eq (out.distance_raw, 0.0);
  ck_assert_double_eq_tol (out.distance, 5.0, 0.1);
  cs_locate_destroy (loc);
}
END_TEST

START_TEST (test_approach_recede)
{
  /* static camera, ball approaching from 10 m to 2 m and receding (0.5 Hz-ish), noisy
   * radius: the filtered distance follows within a few percent */
  cs_plant_config pc;
  cs_plant_config_default (&pc);
  pc.traj.type = CS_TRAJ_APPROACH;
  pc.traj.p0[0] = 0.2;
  pc.traj.p0[1] = 0.1;
  pc.traj.p0[2] = 6.0;
  pc.traj.v[0] = 0.0;      /* (the default trajectory is a pass-by along x) */
  pc.traj.v[2] = -1.0;
  pc.traj.amp = 4.0;
  pc.traj.omega = 0.5;
  pc.noise_radius = 0.2;
  pc.dropout = 0.05;
  cs_plant *pl;
  ck_assert_int_eq (cs_plant_create (&pc, &pl), CS_OK);
  cs_locate_config lc;
  config_640 (&lc);
  lc.tau = 0.1;
  cs_locate *loc;
  ck_assert_int_eq (cs_locate_create (&lc, &loc), CS_OK);
  double se = 0, se_raw = 0, worst = 0;
  int n = 0, n_raw = 0, lost = 0;
  for (int k = 0; k < 600; k++) {
    cs_target m;
    cs_plant_truth tr;
    cs_plant_observe (pl, &m, &tr);
    cs_location out;
    ck_assert_int_eq (cs_locate_step (loc, tr.pose.pan, tr.pose.tilt, m.cx, m.cy, m.radius,
            1.0 / 30, m.lost, &out), CS_OK);
    lost += m.lost;
    if (k > 30) {
      const double e = (out.distance - tr.distance) / tr.distance;
      se += e * e;
      worst = fmax (worst, fabs (e));
      n++;
      if (!m.lost) {
        const double er = (out.distance_raw - tr.distance) / tr.distance;
        se_raw += er * er;
        n_raw++;
      }
    }
    cs_plant_step (pl, 1.0 / 30);
  }
  const double rms = sqrt (se / n), rms_raw = sqrt (se_raw / n_raw);
  printf ("approach/recede 2-10 m at up to 2 m/s: distance RMS error filtered %.2f%% "
      "(raw %.2f%%), worst %.2f%%, %d dropouts\n", 100 * rms, 100 * rms_raw, 100 * worst,
      lost);
  ck_assert_int_gt (lost, 10);
  ck_assert_int_lt (lost, 60);
  /* the low-pass lag at 2 m/s dominates here (raw is better while moving fast; the
   * filter pays off at rest, test_lowpass): both stay within a few percent */
  ck_assert_double_lt (rms, 0.05);
  ck_assert_double_lt (rms_raw, 0.03);
  ck_assert_double_lt (worst, 0.15);
  cs_locate_destroy (loc);
  cs_plant_destroy (pl);
}
END_TEST

START_TEST (test_bad)
{
  cs_locate_config ok;
  config_640 (&ok);
  cs_locate *loc = (cs_locate *) 1;
  ck_assert_int_eq (cs_locate_create (NULL, &loc), CS_ERR_ARG);
  ck_assert_ptr_null (loc);
  for (int i = 0; i < 6; i++) {
    cs_locate_config c = ok;
    switch (i) {
      case 0: c.target_diameter = 0; break;
      case 1: c.target_diameter = NAN; break;
      case 2: c.tau = -1; break;
      case 3: c.min_radius = 0; break;
      case 4: c.camera.fx = -1; break;
      case 5: c.camera.height = 0; break;
    }
    ck_assert_msg (cs_locate_create (&c, &loc) == CS_ERR_ARG, "case %d", i);
  }
  ck_assert_int_eq (cs_locate_create (&ok, &loc), CS_OK);
  cs_location out;
  ck_assert_int_eq (cs_locate_step (loc, NAN, 0, 1, 1, 5, 0.03, false, &out), CS_ERR_ARG);
  ck_assert_int_eq (cs_locate_step (loc, 0, 0, INFINITY, 1, 5, 0.03, false, &out), CS_ERR_ARG);
  ck_assert_int_eq (cs_locate_step (loc, 0, 0, 1, 1, NAN, 0.03, false, &out), CS_ERR_ARG);
  cs_locate_config bad = ok;
  bad.tau = NAN;
  ck_assert_int_eq (cs_locate_set_config (loc, &bad), CS_ERR_ARG);
  cs_locate_destroy (loc);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/locate");
  TCase *tc = tcase_create ("locate");
  tcase_add_test (tc, test_distance_7m);
  tcase_add_test (tc, test_direction_and_point);
  tcase_add_test (tc, test_lowpass);
  tcase_add_test (tc, test_approach_recede);
  tcase_add_test (tc, test_bad);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
