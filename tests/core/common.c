/* Status strings, pixel layouts, image validation, rectangle clipping, frame memory. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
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

/* The system's transparent-huge-page mode: the word in brackets of
 * /sys/kernel/mm/transparent_hugepage/enabled ("never" when absent). */
static const char *
thp_mode (void)
{
  static char mode[16];
  char line[128] = "";
  FILE *f = fopen ("/sys/kernel/mm/transparent_hugepage/enabled", "r");
  if (f) {
    if (!fgets (line, sizeof line, f))
      line[0] = 0;
    fclose (f);
  }
  const char *a = strchr (line, '['), *b = a ? strchr (a, ']') : NULL;
  if (!a || !b || b - a - 1 >= (long) sizeof mode)
    return "never";
  memcpy (mode, a + 1, (size_t) (b - a - 1));
  mode[b - a - 1] = 0;
  return mode;
}

/* AnonHugePages (KiB) of the mapping that holds p, from /proc/self/smaps; −1 if not
 * found. */
static long
anon_huge_kb (const void *p)
{
  FILE *f = fopen ("/proc/self/smaps", "r");
  if (!f)
    return -1;
  char line[512];
  int inside = 0;
  long kb = -1;
  const unsigned long a = (unsigned long) p;
  while (fgets (line, sizeof line, f)) {
    unsigned long lo, hi;
    if (sscanf (line, "%lx-%lx ", &lo, &hi) == 2 && strchr (line, '-') < strchr (line, ' '))
      inside = a >= lo && a < hi;
    else if (inside && sscanf (line, "AnonHugePages: %ld", &kb) == 1)
      break;
  }
  fclose (f);
  return kb;
}

START_TEST (test_frame_alloc)
{
  bool huge = true;
  ck_assert_ptr_null (cs_frame_alloc (0, &huge));
  ck_assert (!huge);
  /* small: 64-byte aligned, zeroed, never advised */
  uint8_t *s = cs_frame_alloc (1000, &huge);
  ck_assert_ptr_nonnull (s);
  ck_assert_uint_eq ((uintptr_t) s % 64, 0);
  ck_assert (!huge);
  for (int i = 0; i < 1000; i++)
    ck_assert_uint_eq (s[i], 0);
  cs_frame_free (s);
  ck_assert_uint_eq (cs_frame_alloc_size (1000), 1024);
  /* a 1080p RGB frame: 2 MiB-aligned, whole 2 MiB pages, zeroed, advised */
  const size_t n = (size_t) 1920 * 1080 * 3;
  ck_assert_uint_eq (cs_frame_alloc_size (n), 3 * CS_FRAME_HUGE_PAGE);
  ck_assert_uint_eq (cs_frame_alloc_size (CS_FRAME_HUGE_MIN), CS_FRAME_HUGE_PAGE);
  ck_assert_uint_eq (cs_frame_alloc_size ((size_t) -1), 0);   /* wraps: refused */
  ck_assert_ptr_null (cs_frame_alloc ((size_t) -1, NULL));
  uint8_t *f = cs_frame_alloc (n, &huge);
  ck_assert_ptr_nonnull (f);
  ck_assert_uint_eq ((uintptr_t) f % CS_FRAME_HUGE_PAGE, 0);
  for (size_t i = 0; i < cs_frame_alloc_size (n); i += 4093)
    ck_assert_uint_eq (f[i], 0);
  const char *mode = thp_mode ();
  const long kb = anon_huge_kb (f);
  printf ("transparent huge pages: %s; a %zu-byte frame: advised %s, %ld KiB on huge "
      "pages\n", mode, n, huge ? "yes" : "no", kb);
  if (strcmp (mode, "never") != 0)
    ck_assert_msg (huge, "THP mode %s, but the advice was refused", mode);
  f[n - 1] = 7;   /* the whole request is usable */
  cs_frame_free (f);
  cs_frame_free (NULL);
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
  tcase_add_test (tc, test_frame_alloc);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
