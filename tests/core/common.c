/* Status strings, pixel layouts, image validation, rectangle clipping. */
#include <check.h>
#include <string.h>
#include "colorservo/common.h"

START_TEST (test_strerror_covers_all)
{
  for (int s = CS_OK; s >= CS_ERR_NODATA; s--)
    ck_assert_str_ne (cs_strerror (s), "unknown error");
  ck_assert_str_eq (cs_strerror (-999), "unknown error");
}
END_TEST

START_TEST (test_layouts)
{
  cs_pixlayout l;
  ck_assert_int_eq (cs_pixfmt_layout (CS_PIX_BGRX, &l), CS_OK);
  ck_assert_int_eq (l.bpp, 4);
  ck_assert_int_eq (l.r, 2);
  ck_assert_int_eq (l.b, 0);
  ck_assert_int_eq (cs_pixfmt_layout (CS_PIX_XRGB, &l), CS_OK);
  ck_assert_int_eq (l.r, 1);
  ck_assert_int_eq (l.b, 3);
  ck_assert_int_eq (cs_pixfmt_layout (CS_PIX_N_FORMATS, &l), CS_ERR_ARG);
  ck_assert_int_eq (cs_pixfmt_layout ((cs_pixfmt) -1, &l), CS_ERR_ARG);
  ck_assert_int_eq (cs_pixfmt_layout (CS_PIX_RGB, NULL), CS_ERR_ARG);
}
END_TEST

START_TEST (test_image_validate)
{
  uint8_t px[12] = {0};
  cs_image img = { px, 2, 2, 6, CS_PIX_RGB };
  ck_assert_int_eq (cs_image_validate (&img), CS_OK);
  img.stride = 5;
  ck_assert_int_eq (cs_image_validate (&img), CS_ERR_ARG);
  img.stride = 6; img.width = 0;
  ck_assert_int_eq (cs_image_validate (&img), CS_ERR_ARG);
  img.width = 2; img.data = NULL;
  ck_assert_int_eq (cs_image_validate (&img), CS_ERR_ARG);
  ck_assert_int_eq (cs_image_validate (NULL), CS_ERR_ARG);
}
END_TEST

START_TEST (test_rect_clip)
{
  cs_rect r = cs_rect_clip ((cs_rect) { -10, -5, 30, 20 }, 15, 10);
  ck_assert_int_eq (r.x, 0); ck_assert_int_eq (r.y, 0);
  ck_assert_int_eq (r.width, 15); ck_assert_int_eq (r.height, 10);
  r = cs_rect_clip ((cs_rect) { 20, 0, 5, 5 }, 15, 10);
  ck_assert_int_eq (r.width, 0); ck_assert_int_eq (r.height, 0);
  r = cs_rect_clip ((cs_rect) { 2147483600, 0, 1000, 5 }, 15, 10);   /* no overflow */
  ck_assert_int_eq (r.width, 0);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("common");
  TCase *tc = tcase_create ("common");
  tcase_add_test (tc, test_strerror_covers_all);
  tcase_add_test (tc, test_layouts);
  tcase_add_test (tc, test_image_validate);
  tcase_add_test (tc, test_rect_clip);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
