/* tests/model/labels.c — the YOLO label parser of colorservo-learn --labels
 * (tools/labels.c): what it accepts (CRLF, BOM, blank and comment lines, several boxes,
 * other classes), what it rejects with a line number (NaN, inf, hex, negative and
 * out-of-range numbers, wrong field counts, control characters, huge numbers), files
 * (empty, missing, a directory, too large) and the pixel rectangle of a box. */
#define _GNU_SOURCE
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../../tools/labels.h"

static cs_status
parse (const char *text, int cls, yolo_labels *out, char *err)
{
  return yolo_labels_parse (text, strlen (text), cls, out, err, 256);
}

/* Rejected with CS_ERR_FORMAT and a message naming line `line` and containing `what`. */
static void
expect_bad (const char *text, int line, const char *what)
{
  yolo_labels l;
  char err[256];
  cs_status s = parse (text, 0, &l, err);
  ck_assert_msg (s == CS_ERR_FORMAT, "accepted (%d): '%s'", s, text);
  char want[32];
  snprintf (want, sizeof want, "line %d:", line);
  ck_assert_msg (strstr (err, want) == err, "'%s': message '%s' does not start with '%s'",
      text, err, want);
  ck_assert_msg (strstr (err, what) != NULL, "'%s': message '%s' lacks '%s'", text, err,
      what);
}

START_TEST (test_basic)
{
  yolo_labels l;
  char err[256];
  ck_assert_int_eq (parse ("0 0.5 0.25 0.1 0.2\n", 0, &l, err), CS_OK);
  ck_assert_str_eq (err, "");
  ck_assert_int_eq (l.n_boxes, 1);
  ck_assert_int_eq (l.n_class, 1);
  ck_assert_int_eq (l.best.cls, 0);
  ck_assert_double_eq (l.best.cx, 0.5);
  ck_assert_double_eq (l.best.cy, 0.25);
  ck_assert_double_eq (l.best.w, 0.1);
  ck_assert_double_eq (l.best.h, 0.2);
  /* no final newline, tabs and extra blanks, exponents, signs */
  ck_assert_int_eq (parse (" \t3\t5e-1  +0.75 1E-1 .5 \t", 3, &l, err), CS_OK);
  ck_assert_int_eq (l.n_class, 1);
  ck_assert_int_eq (l.best.cls, 3);
  ck_assert_double_eq (l.best.cx, 0.5);
  ck_assert_double_eq (l.best.cy, 0.75);
  ck_assert_double_eq_tol (l.best.w, 0.1, 1e-15);
  ck_assert_double_eq (l.best.h, 0.5);
  /* the range ends: centre on the border, a box as large as the image, -0 */
  ck_assert_int_eq (parse ("0 0 1 1 1\n0 1 -0 0.5 1e-300\n", 0, &l, err), CS_OK);
  ck_assert_int_eq (l.n_class, 2);
  ck_assert_double_eq (l.best.w, 1);
}
END_TEST

START_TEST (test_empty)
{
  yolo_labels l;
  char err[256];
  const char *nothing[] = { "", "\n", "\r\n", "\n\n\n", "   \t \n", "# only a comment\n",
    "\xef\xbb\xbf", "\xef\xbb\xbf\r\n# c\r\n\r\n"
  };
  for (size_t i = 0; i < sizeof nothing / sizeof *nothing; i++) {
    memset (&l, 0x55, sizeof l);
    ck_assert_int_eq (parse (nothing[i], 0, &l, err), CS_OK);
    ck_assert_int_eq (l.n_boxes, 0);
    ck_assert_int_eq (l.n_class, 0);
  }
  /* zero length with a NULL text is an empty file too */
  ck_assert_int_eq (yolo_labels_parse (NULL, 0, 0, &l, err, sizeof err), CS_OK);
  ck_assert_int_eq (l.n_boxes, 0);
}
END_TEST

START_TEST (test_crlf_comments_bom)
{
  yolo_labels l;
  char err[256];
  const char *text =
      "\xef\xbb\xbf# written by a labelling tool on Windows\r\n"
      "\r\n"
      "1 0.1 0.1 0.05 0.05\r\n"
      "   # indented comment\r\n"
      "0 0.6 0.4 0.2 0.3\r\n" "\t\r\n" "0 0.2 0.2 0.1 0.1";
  ck_assert_int_eq (parse (text, 0, &l, err), CS_OK);
  ck_assert_int_eq (l.n_boxes, 3);
  ck_assert_int_eq (l.n_class, 2);
  ck_assert_double_eq (l.best.cx, 0.6);
  ck_assert_double_eq (l.best.h, 0.3);
  /* the line numbers of errors count from the first line, BOM and all */
  expect_bad ("\xef\xbb\xbf# c\r\n\r\n0 0.5 0.5 0.1\r\n", 3, "4 fields");
  /* a lone CR is not a line end (old Mac files): reported, not misread */
  expect_bad ("0 0.5 0.5 0.1 0.1\r0 0.5 0.5 0.1 0.1\n", 1, "carriage return");
  /* a BOM not at the start is junk */
  expect_bad ("0 0.5 0.5 0.1 0.1\n\xef\xbb\xbf" "0 0.5 0.5 0.1 0.1\n", 2, "class");
  /* a comment after the fields is not a comment */
  expect_bad ("0 0.5 0.5 0.1 0.1 # ball\n", 1, "7 fields");
}
END_TEST

START_TEST (test_several_boxes_and_classes)
{
  yolo_labels l;
  char err[256];
  const char *text =
      "2 0.5 0.5 0.9 0.9\n"     /* a larger box of another class */
      "0 0.1 0.1 0.1 0.1\n"
      "0 0.3 0.3 0.2 0.2\n"     /* the largest of class 0 (area 0.04) */
      "0 0.7 0.7 0.4 0.1\n"     /* same area, later: not taken */
      "0 0.9 0.9 0.05 0.3\n";
  ck_assert_int_eq (parse (text, 0, &l, err), CS_OK);
  ck_assert_int_eq (l.n_boxes, 5);
  ck_assert_int_eq (l.n_class, 4);
  ck_assert_double_eq (l.best.cx, 0.3);
  ck_assert_double_eq (l.best.cy, 0.3);
  ck_assert_int_eq (parse (text, 2, &l, err), CS_OK);
  ck_assert_int_eq (l.n_class, 1);
  ck_assert_double_eq (l.best.w, 0.9);
  /* other classes only: no box, not an error */
  ck_assert_int_eq (parse (text, 1, &l, err), CS_OK);
  ck_assert_int_eq (l.n_boxes, 5);
  ck_assert_int_eq (l.n_class, 0);
  /* a large class number, leading zeros */
  ck_assert_int_eq (parse ("999999999 0.5 0.5 0.1 0.1\n007 0.5 0.5 0.2 0.2\n", 7, &l, err),
      CS_OK);
  ck_assert_int_eq (l.n_class, 1);
  ck_assert_int_eq (l.best.cls, 7);
  ck_assert_int_eq (parse ("999999999 0.5 0.5 0.1 0.1\n", 999999999, &l, err), CS_OK);
  ck_assert_int_eq (l.n_class, 1);
  /* a malformed line anywhere fails the file, even of another class */
  expect_bad ("0 0.5 0.5 0.1 0.1\n1 0.5 0.5 0 0.1\n", 2, "w 0 is outside (0, 1]");
}
END_TEST

START_TEST (test_bad_numbers)
{
  expect_bad ("0 nan 0.5 0.1 0.1\n", 1, "cx 'nan' is not a finite decimal");
  expect_bad ("0 0.5 NaN 0.1 0.1\n", 1, "cy 'NaN'");
  expect_bad ("0 0.5 0.5 inf 0.1\n", 1, "w 'inf'");
  expect_bad ("0 0.5 0.5 0.1 -Infinity\n", 1, "h '-Infinity'");
  expect_bad ("0 0x0.8p0 0.5 0.1 0.1\n", 1, "cx '0x0.8p0'");
  expect_bad ("0 0.5 0.5 1e999 0.1\n", 1, "w '1e999' is not a finite");
  expect_bad ("0 0.5, 0.5 0.1 0.1\n", 1, "cx '0.5,'");
  expect_bad ("0 0,5 0,5 0.1 0.1\n", 1, "cx '0,5'");  /* decimal comma */
  expect_bad ("0 . 0.5 0.1 0.1\n", 1, "cx '.'");
  expect_bad ("0 0.5 0.5 1e 0.1\n", 1, "w '1e'");
  expect_bad ("0 0.5 0.5 0.1 --1\n", 1, "h '--1'");
  expect_bad ("0 -0.1 0.5 0.1 0.1\n", 1, "cx -0.1 is outside [0, 1]");
  expect_bad ("0 0.5 1.0000001 0.1 0.1\n", 1, "cy 1.0000001 is outside [0, 1]");
  expect_bad ("0 0.5 0.5 -0.2 0.1\n", 1, "w -0.2 is outside (0, 1]");
  expect_bad ("0 0.5 0.5 0.1 0\n", 1, "h 0 is outside (0, 1]");
  expect_bad ("0 0.5 0.5 0.1 1.5\n", 1, "h 1.5 is outside");
  expect_bad ("0 0.5 0.5 0.1 1e-400\n", 1, "h 1e-400 is outside"); /* underflows to 0 */
  expect_bad ("0 0.5 0.5 0.1 640\n", 1, "h 640 is outside");       /* pixels, not YOLO */
  /* class */
  expect_bad ("-1 0.5 0.5 0.1 0.1\n", 1, "class '-1' is not an integer");
  expect_bad ("+1 0.5 0.5 0.1 0.1\n", 1, "class '+1'");
  expect_bad ("0.0 0.5 0.5 0.1 0.1\n", 1, "class '0.0'");
  expect_bad ("ball 0.5 0.5 0.1 0.1\n", 1, "class 'ball'");
  expect_bad ("1000000000 0.5 0.5 0.1 0.1\n", 1, "class '1000000000'");
  expect_bad ("99999999999999999999 0.5 0.5 0.1 0.1\n", 1, "class '99999999999999999999'");
}
END_TEST

START_TEST (test_bad_lines)
{
  expect_bad ("0\n", 1, "1 field,");
  expect_bad ("0 0.5 0.5 0.1\n", 1, "4 fields");
  expect_bad ("0 0.5 0.5 0.1 0.1 0.9\n", 1, "6 fields");     /* + confidence */
  expect_bad ("0 0.5 0.5 0.1 0.1 0.2 0.2 0.3 0.3\n", 1, "9 fields");  /* polygon */
  expect_bad ("0 0.5 0.5 0.1 0.1\n\n# c\n1 2\n", 4, "2 fields");
  expect_bad ("0 0.5 0.5\v0.1 0.1\n", 1, "control character 0x0b");
  expect_bad ("0 0.5 0.5 0.1 0.1\x7f\n", 1, "control character 0x7f");
  /* a NUL byte (binary file): the length is explicit, so it is seen */
  yolo_labels l;
  char err[256];
  const char nul[] = "0 0.5 0.5 0.1 0.1\n0 0.5\0 0.5 0.1 0.1\n";
  ck_assert_int_eq (yolo_labels_parse (nul, sizeof nul - 1, 0, &l, err, sizeof err),
      CS_ERR_FORMAT);
  ck_assert_str_eq (err, "line 2: control character 0x00");
  /* non-ASCII bytes in a field are quoted as '?' in the message */
  expect_bad ("0 0.5 0.5 0.1 0.\xc2\xb5\n", 1, "h '0.?" "?'");
}
END_TEST

START_TEST (test_huge)
{
  yolo_labels l;
  char err[256];
  /* a line of a megabyte of blanks around a valid box */
  size_t pad = 1 << 20;
  char *t = malloc (2 * pad + 64);
  memset (t, ' ', pad);
  size_t n = pad + (size_t) sprintf (t + pad, "0 0.5 0.5 0.1 0.1");
  memset (t + n, '\t', pad);
  n += pad;
  ck_assert_int_eq (yolo_labels_parse (t, n, 0, &l, err, sizeof err), CS_OK);
  ck_assert_int_eq (l.n_class, 1);
  /* a two-megabyte number: rejected (too long), shortened in the message */
  memset (t, '1', 2 * pad);
  memcpy (t, "0 0.", 4);
  memcpy (t + 2 * pad - 16, " 0.5 0.1 0.1\n", 13);
  ck_assert_int_eq (yolo_labels_parse (t, 2 * pad - 3, 0, &l, err, sizeof err), CS_ERR_FORMAT);
  ck_assert_str_eq (err, "line 1: cx '0.1111111111111111111111...' is longer than 64 "
      "characters");
  /* a number of YOLO_LABELS_MAX_NUMBER characters is still read */
  char num[YOLO_LABELS_MAX_NUMBER + 1];
  memset (num, '0', sizeof num);
  memcpy (num, "0.5", 3);
  num[YOLO_LABELS_MAX_NUMBER] = 0;
  char line[256];
  snprintf (line, sizeof line, "0 %s 0.5 0.1 0.1\n", num);
  ck_assert_int_eq (parse (line, 0, &l, err), CS_OK);
  ck_assert_double_eq (l.best.cx, 0.5);
  /* many lines: 100000 boxes, the largest in the middle */
  size_t cap = 100000 * 32;
  char *m = malloc (cap), *p = m;
  for (int i = 0; i < 100000; i++)
    p += sprintf (p, "%d 0.5 0.5 %s 0.1\n", i % 3, i == 50001 ? "0.9" : "0.1");
  ck_assert_int_eq (yolo_labels_parse (m, (size_t) (p - m), 0, &l, err, sizeof err), CS_OK);
  ck_assert_int_eq (l.n_boxes, 100000);
  ck_assert_int_eq (l.n_class, 33334);
  ck_assert_double_eq (l.best.w, 0.9);  /* line 50002: 50001 % 3 == 0 */
  free (m);
  free (t);
}
END_TEST

START_TEST (test_args_and_err_buffer)
{
  yolo_labels l;
  char err[8];
  ck_assert_int_eq (yolo_labels_parse ("0 0.5 0.5 0.1 0.1", 17, -1, &l, err, sizeof err),
      CS_ERR_ARG);
  ck_assert_int_eq (yolo_labels_parse (NULL, 3, 0, &l, err, sizeof err), CS_ERR_ARG);
  ck_assert_int_eq (yolo_labels_parse ("", 0, 0, NULL, err, sizeof err), CS_ERR_ARG);
  /* a small error buffer is truncated and terminated; none at all is fine */
  ck_assert_int_eq (yolo_labels_parse ("x", 1, 0, &l, err, sizeof err), CS_ERR_FORMAT);
  ck_assert_str_eq (err, "line 1:");
  ck_assert_int_eq (yolo_labels_parse ("x", 1, 0, &l, NULL, 0), CS_ERR_FORMAT);
  ck_assert_int_eq (yolo_labels_parse ("0 0.5 0.5 0.1 0.1", 17, 0, &l, NULL, 0), CS_OK);
}
END_TEST

static char tmpdir[64];

static void
setup (void)
{
  strcpy (tmpdir, "/tmp/cs-labels-XXXXXX");
  ck_assert_ptr_nonnull (mkdtemp (tmpdir));
}

static void
teardown (void)
{
  char cmd[128];
  snprintf (cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
  if (system (cmd) != 0)
    fprintf (stderr, "cannot remove %s\n", tmpdir);
}

static void
write_file (const char *path, const char *data, size_t n)
{
  FILE *f = fopen (path, "wb");
  ck_assert_ptr_nonnull (f);
  ck_assert_uint_eq (fwrite (data, 1, n, f), n);
  ck_assert_int_eq (fclose (f), 0);
}

START_TEST (test_files)
{
  yolo_labels l;
  char err[512], path[128];
  /* empty file */
  snprintf (path, sizeof path, "%s/empty.txt", tmpdir);
  write_file (path, "", 0);
  ck_assert_int_eq (yolo_labels_load (path, 0, &l, err, sizeof err), CS_OK);
  ck_assert_int_eq (l.n_boxes, 0);
  /* a CRLF file with two classes */
  snprintf (path, sizeof path, "%s/crlf.txt", tmpdir);
  const char *crlf = "1 0.2 0.2 0.1 0.1\r\n0 0.4 0.6 0.2 0.3\r\n";
  write_file (path, crlf, strlen (crlf));
  ck_assert_int_eq (yolo_labels_load (path, 0, &l, err, sizeof err), CS_OK);
  ck_assert_int_eq (l.n_class, 1);
  ck_assert_double_eq (l.best.cy, 0.6);
  /* malformed: the message names the file and the line */
  snprintf (path, sizeof path, "%s/bad.txt", tmpdir);
  write_file (path, "0 0.5 0.5 0.1 0.1\n0 nan 0.5 0.1 0.1\n", 36);
  ck_assert_int_eq (yolo_labels_load (path, 0, &l, err, sizeof err), CS_ERR_FORMAT);
  char want[256];
  snprintf (want, sizeof want, "%s: line 2: cx 'nan' is not a finite decimal number", path);
  ck_assert_str_eq (err, want);
  /* missing, a directory */
  snprintf (path, sizeof path, "%s/none.txt", tmpdir);
  ck_assert_int_eq (yolo_labels_load (path, 0, &l, err, sizeof err), CS_ERR_IO);
  ck_assert_ptr_nonnull (strstr (err, "No such file"));
  ck_assert_int_eq (yolo_labels_load (tmpdir, 0, &l, err, sizeof err), CS_ERR_FORMAT);
  ck_assert_ptr_nonnull (strstr (err, "not a regular file"));
  /* too large: a valid file of more than YOLO_LABELS_MAX_FILE bytes is refused */
  snprintf (path, sizeof path, "%s/huge.txt", tmpdir);
  FILE *f = fopen (path, "wb");
  ck_assert_ptr_nonnull (f);
  const char *line = "0 0.5 0.5 0.1 0.1\n";
  for (size_t n = 0; n <= YOLO_LABELS_MAX_FILE; n += strlen (line))
    fputs (line, f);
  fclose (f);
  ck_assert_int_eq (yolo_labels_load (path, 0, &l, err, sizeof err), CS_ERR_FORMAT);
  ck_assert_ptr_nonnull (strstr (err, "larger than"));
  ck_assert_int_eq (yolo_labels_load (NULL, 0, &l, err, sizeof err), CS_ERR_ARG);
}
END_TEST

START_TEST (test_rect)
{
  /* the central 60 % of a box at (0.5, 0.25) of 0.2 x 0.4 in a 640 x 480 image */
  yolo_box b = { 0, 0.5, 0.25, 0.2, 0.4 };
  cs_rect r = yolo_box_rect (&b, 0.6, 640, 480);
  ck_assert_int_eq (r.width, 77);       /* 0.2 * 0.6 * 640 = 76.8 */
  ck_assert_int_eq (r.height, 115);     /* 0.4 * 0.6 * 480 = 115.2 */
  ck_assert_int_eq (r.x, 282);          /* 320 - 38.4 = 281.6 */
  ck_assert_int_eq (r.y, 62);           /* 120 - 57.6 = 62.4 */
  /* shrink out of (0, 1] is taken as 1 */
  r = yolo_box_rect (&b, 0, 640, 480);
  ck_assert_int_eq (r.width, 128);
  r = yolo_box_rect (&b, NAN, 640, 480);
  ck_assert_int_eq (r.width, 128);
  /* a tiny box is at least one pixel; one on the border reaches past it */
  yolo_box t = { 0, 0, 1, 1e-9, 1e-9 };
  r = yolo_box_rect (&t, 0.6, 640, 480);
  ck_assert_int_eq (r.width, 1);
  ck_assert_int_eq (r.height, 1);
  ck_assert_int_eq (r.x, 0);
  ck_assert_int_eq (r.y, 480);
  yolo_box whole = { 0, 0.5, 0.5, 1, 1 };
  r = yolo_box_rect (&whole, 1, 640, 480);
  ck_assert (r.x == 0 && r.y == 0 && r.width == 640 && r.height == 480);
  /* not a parsed box, or no image: empty */
  yolo_box bad[] = { {0, NAN, 0.5, 0.1, 0.1}, {0, 0.5, 1e300, 0.1, 0.1},
  {0, 0.5, 0.5, 0, 0.1}, {0, 0.5, 0.5, 0.1, INFINITY}, {0, -0.5, 0.5, 0.1, 0.1}
  };
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    r = yolo_box_rect (&bad[i], 0.6, 640, 480);
    ck_assert_int_eq (r.width, 0);
    ck_assert_int_eq (r.height, 0);
  }
  r = yolo_box_rect (&b, 0.6, 0, 480);
  ck_assert_int_eq (r.width, 0);
  r = yolo_box_rect (&b, 0.6, 640, -1);
  ck_assert_int_eq (r.width, 0);
  r = yolo_box_rect (NULL, 0.6, 640, 480);
  ck_assert_int_eq (r.width, 0);
}
END_TEST

static Suite *
labels_suite (void)
{
  Suite *s = suite_create ("labels");
  TCase *tc = tcase_create ("yolo");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_basic);
  tcase_add_test (tc, test_empty);
  tcase_add_test (tc, test_crlf_comments_bom);
  tcase_add_test (tc, test_several_boxes_and_classes);
  tcase_add_test (tc, test_bad_numbers);
  tcase_add_test (tc, test_bad_lines);
  tcase_add_test (tc, test_huge);
  tcase_add_test (tc, test_args_and_err_buffer);
  tcase_add_test (tc, test_files);
  tcase_add_test (tc, test_rect);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (labels_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
