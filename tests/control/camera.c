/* control/camera: intrinsics, camera-matrix strings, α/β (eq. 16–17) and back. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "colorservo/camera.h"

START_TEST (test_hfov)
{
  cs_camera c;
  ck_assert_int_eq (cs_camera_from_hfov (640, 480, 90.0, &c), CS_OK);
  ck_assert_double_eq_tol (c.fx, 320.0, 1e-9);
  ck_assert_double_eq_tol (c.fy, 320.0, 1e-9);
  ck_assert_double_eq_tol (c.cx, 319.5, 1e-12);
  ck_assert_double_eq_tol (c.cy, 239.5, 1e-12);
  /* the frame edge is at half the field of view */
  double a, b;
  ck_assert_int_eq (cs_camera_pixel_to_angles (&c, c.cx + 320.0, c.cy, &a, &b), CS_OK);
  ck_assert_double_eq_tol (a, 45.0, 1e-9);
  ck_assert_double_eq_tol (b, 0.0, 1e-12);
  ck_assert_int_eq (cs_camera_from_hfov (0, 480, 60, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_from_hfov (640, -1, 60, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_from_hfov (640, 480, 0, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_from_hfov (640, 480, 180, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_from_hfov (640, 480, NAN, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_from_hfov (640, 480, 60, NULL), CS_ERR_ARG);
}
END_TEST

START_TEST (test_angles)
{
  cs_camera c = { .fx = 800, .fy = 780, .cx = 320, .cy = 240, .width = 640, .height = 480 };
  double a, b, u, v;
  /* eq. 16–17 by hand: u − cx = 80 px → atan(0.1); v above the centre → β > 0 */
  ck_assert_int_eq (cs_camera_pixel_to_angles (&c, 400, 162, &a, &b), CS_OK);
  ck_assert_double_eq_tol (a, atan (0.1) * 180 / M_PI, 1e-12);
  ck_assert_double_eq_tol (b, atan (0.1) * 180 / M_PI, 1e-12);
  /* round trip over the frame */
  double worst = 0;
  for (int y = 0; y < 480; y += 37)
    for (int x = 0; x < 640; x += 41) {
      ck_assert_int_eq (cs_camera_pixel_to_angles (&c, x, y, &a, &b), CS_OK);
      ck_assert_int_eq (cs_camera_angles_to_pixel (&c, a, b, &u, &v), CS_OK);
      worst = fmax (worst, fmax (fabs (u - x), fabs (v - y)));
    }
  ck_assert_double_le (worst, 1e-9);
  ck_assert_int_eq (cs_camera_pixel_to_angles (&c, NAN, 0, &a, &b), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_angles_to_pixel (&c, 90, 0, &u, &v), CS_ERR_ARG);
  cs_camera bad = c;
  bad.fx = 0;
  ck_assert_int_eq (cs_camera_pixel_to_angles (&bad, 1, 1, &a, &b), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_validate (&bad), CS_ERR_ARG);
  bad = c;
  bad.width = 0;
  ck_assert_int_eq (cs_camera_validate (&bad), CS_ERR_ARG);
  /* rotation shift: panning right by atan(10/800) moves the scene 10 px left */
  double dx, dy;
  cs_camera_rotation_shift (&c, atan (10.0 / 800) * 180 / M_PI, 0, &dx, &dy);
  ck_assert_double_eq_tol (dx, -10.0, 1e-9);
  ck_assert_double_eq_tol (dy, 0.0, 1e-12);
}
END_TEST

/* Exactly what GStreamer's cameracalibrate puts in its `settings` property
 * (cv::FileStorage XML in memory: cameraMatrix + distCoeffs). */
static const char *xml_settings =
    "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
    "<cameraMatrix type_id=\"opencv-matrix\">\n  <rows>3</rows>\n  <cols>3</cols>\n"
    "  <dt>d</dt>\n  <data>\n    8.1234500000000003e+02 0. 3.2150000000000000e+02 0.\n"
    "    8.0987600000000000e+02 2.4025000000000000e+02 0. 0. 1.</data></cameraMatrix>\n"
    "<distCoeffs type_id=\"opencv-matrix\">\n  <rows>5</rows>\n  <cols>1</cols>\n"
    "  <dt>d</dt>\n  <data>\n    -0.1 0.01 0. 0. 0.</data></distCoeffs>\n</opencv_storage>\n";

START_TEST (test_parse)
{
  cs_camera c = { .width = 640, .height = 480 };
  ck_assert_int_eq (cs_camera_parse_matrix (xml_settings, &c), CS_OK);
  ck_assert_double_eq_tol (c.fx, 812.345, 1e-9);
  ck_assert_double_eq_tol (c.fy, 809.876, 1e-9);
  ck_assert_double_eq_tol (c.cx, 321.5, 1e-9);
  ck_assert_double_eq_tol (c.cy, 240.25, 1e-9);
  ck_assert_int_eq (c.width, 640);
  const char *yaml = "%YAML:1.0\n---\ncameraMatrix: !!opencv-matrix\n   rows: 3\n"
      "   cols: 3\n   dt: d\n   data: [ 700., 0., 300., 0., 710., 200., 0., 0., 1. ]\n";
  ck_assert_int_eq (cs_camera_parse_matrix (yaml, &c), CS_OK);
  ck_assert_double_eq_tol (c.fx, 700, 1e-12);
  ck_assert_double_eq_tol (c.fy, 710, 1e-12);
  ck_assert_double_eq_tol (c.cy, 200, 1e-12);
  ck_assert_int_eq (cs_camera_parse_matrix ("[800, 0, 319.5; 0, 800, 239.5; 0, 0, 1]", &c),
      CS_OK);
  ck_assert_double_eq_tol (c.cx, 319.5, 1e-12);
  ck_assert_double_eq_tol (c.fx, 800, 1e-12);
  /* refused, and the camera is left untouched */
  const cs_camera before = c;
  const char *bad[] = { "", "800 0 320 0 800 240 0 0", "800 0 320 0 800 240 0 0 1 5",
    "800 0 320 0 800 240 0 0 2", "-800 0 320 0 800 240 0 0 1", "800 5 320 0 800 240 0 0 1",
    "800 0 320 0 800 240 0 0 nan", "abc", "<opencv_storage><x>1</x></opencv_storage>",
    "<not xml", "%YAML:1.0\ncameraMatrix: [1, 2" };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_msg (cs_camera_parse_matrix (bad[i], &c) == CS_ERR_FORMAT, "accepted '%s'",
        bad[i]);
    ck_assert (c.fx == before.fx && c.cx == before.cx);
  }
  ck_assert_int_eq (cs_camera_parse_matrix (NULL, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_camera_parse_matrix ("1 0 0 0 1 0 0 0 1", NULL), CS_ERR_ARG);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("control/camera");
  TCase *tc = tcase_create ("camera");
  tcase_add_test (tc, test_hfov);
  tcase_add_test (tc, test_angles);
  tcase_add_test (tc, test_parse);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
