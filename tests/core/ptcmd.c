/* application/x-pan-tilt line format: round trip and strict rejection. */
#include <check.h>
#include <math.h>
#include <string.h>
#include "colorservo/ptcmd.h"

START_TEST (test_round_trip)
{
  cs_ptcmd c = { .seq = 42, .t = 1.25, .mode = CS_PTCMD_ABS, .pan = -12.3456,
    .tilt = 7.5, .pan_rate = 30, .tilt_rate = 0 };
  char buf[CS_PTCMD_MAX_LINE];
  int n = cs_ptcmd_format (&c, buf, sizeof buf);
  ck_assert_int_gt (n, 0);
  ck_assert_str_eq (buf, "PTC1 seq=42 t=1.250000 mode=abs pan=-12.3456 tilt=7.5000 "
      "pan_rate=30.0000 tilt_rate=0.0000\n");
  cs_ptcmd d;
  ck_assert_int_eq (cs_ptcmd_parse (buf, n, &d), CS_OK);
  ck_assert_uint_eq (d.seq, 42);
  ck_assert_int_eq (d.mode, CS_PTCMD_ABS);
  ck_assert_double_eq_tol (d.pan, -12.3456, 1e-9);
  ck_assert_double_eq_tol (d.t, 1.25, 1e-9);
  for (int m = CS_PTCMD_ABS; m <= CS_PTCMD_HOME; m++) {
    c.mode = (cs_ptcmd_mode) m;
    n = cs_ptcmd_format (&c, buf, sizeof buf);
    ck_assert_int_eq (cs_ptcmd_parse (buf, n - 1, &d), CS_OK);   /* without '\n' */
    ck_assert_int_eq (d.mode, m);
  }
}
END_TEST

START_TEST (test_format_rejects)
{
  cs_ptcmd c = { .mode = CS_PTCMD_VEL, .pan_rate = NAN };
  char buf[CS_PTCMD_MAX_LINE];
  ck_assert_int_eq (cs_ptcmd_format (&c, buf, sizeof buf), CS_ERR_ARG);
  c.pan_rate = 1e300;
  ck_assert_int_eq (cs_ptcmd_format (&c, buf, sizeof buf), CS_ERR_ARG);
  c.pan_rate = 0;
  ck_assert_int_eq (cs_ptcmd_format (&c, buf, 10), CS_ERR_ARG);
  c.mode = (cs_ptcmd_mode) 99;
  ck_assert_int_eq (cs_ptcmd_format (&c, buf, sizeof buf), CS_ERR_ARG);
}
END_TEST

START_TEST (test_parse_rejects)
{
  static const char *bad[] = {
    "",
    "PTC1",
    "PTC1 seq=1 t=0 mode=abs pan=1 tilt=2 pan_rate=0",                 /* missing field */
    "PTC1 seq=1 t=0 mode=abs pan=1 tilt=2 pan_rate=0 tilt_rate=0 x=1",  /* extra */
    "PTC1 seq=1 t=0 mode=fly pan=1 tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=1 t=0 mode=abs pan=nan tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=1 t=0 mode=abs pan=inf tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=1 t=0 mode=abs pan=1e999 tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=1 t=0 mode=abs pan=0x10 tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=-1 t=0 mode=abs pan=1 tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=1.5 t=0 mode=abs pan=1 tilt=2 pan_rate=0 tilt_rate=0",
    "PTC1 seq=1 t=0 mode=abs tilt=2 pan=1 pan_rate=0 tilt_rate=0",      /* order */
    "PTC1 seq=1 t=0 mode=abs pan=1 tilt=2 pan_rate=0 tilt_rate=0\n\n",
    "PTC1 seq=1 t=0 mode=abs pan= tilt=2 pan_rate=0 tilt_rate=0",
    "XYZ1 seq=1 t=0 mode=abs pan=1 tilt=2 pan_rate=0 tilt_rate=0",
  };
  cs_ptcmd d;
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    ck_assert_msg (cs_ptcmd_parse (bad[i], strlen (bad[i]), &d) == CS_ERR_FORMAT,
        "accepted: %s", bad[i]);
  const char *v2 = "PTC2 seq=1 t=0 mode=abs pan=1 tilt=2 pan_rate=0 tilt_rate=0";
  ck_assert_int_eq (cs_ptcmd_parse (v2, strlen (v2), &d), CS_ERR_VERSION);
  char nul[] = "PTC1 seq=1 t=0 mode=abs pan=1\0 tilt=2 pan_rate=0 tilt_rate=0";
  ck_assert_int_eq (cs_ptcmd_parse (nul, sizeof nul - 1, &d), CS_ERR_FORMAT);
  ck_assert_int_eq (cs_ptcmd_parse (NULL, 0, &d), CS_ERR_ARG);
}
END_TEST

int
main (void)
{
  Suite *s = suite_create ("ptcmd");
  TCase *tc = tcase_create ("ptcmd");
  tcase_add_test (tc, test_round_trip);
  tcase_add_test (tc, test_format_rejects);
  tcase_add_test (tc, test_parse_rejects);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
