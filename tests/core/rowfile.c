/* Whole-row output files (colorservo/rowfile.h): rows reach the file whole, a kill -9
 * mid-run leaves only whole rows, write errors (/dev/full, a full tmpfs) are reported
 * and leave no cut row, and symlinks, devices and FIFOs are refused unless asked (a
 * FIFO never hangs the open). */
#define _GNU_SOURCE
#include <check.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <dirent.h>
#include <unistd.h>

#include "colorservo/rowfile.h"

static char dir[256];

static void
make_dir (void)
{
  snprintf (dir, sizeof dir, "/tmp/cs-rowfile-XXXXXX");
  ck_assert_ptr_nonnull (mkdtemp (dir));
}

static void
remove_dir (void)
{
  DIR *d = opendir (dir);
  if (!d)
    return;
  struct dirent *e;
  while ((e = readdir (d))) {
    if (e->d_name[0] == '.')
      continue;
    char p[600];
    snprintf (p, sizeof p, "%s/%s", dir, e->d_name);
    unlink (p);
  }
  closedir (d);
  rmdir (dir);
}

static char *
slurp (const char *path, size_t *len)
{
  FILE *f = fopen (path, "rb");
  ck_assert_ptr_nonnull (f);
  char *b = malloc (1 << 24);
  *len = fread (b, 1, (1 << 24) - 1, f);
  b[*len] = '\0';
  fclose (f);
  return b;
}

/* Every line ends with '\n' and has `fields` comma-separated fields whose row number
 * counts up from 0. Returns the number of whole rows. With page_cut, the last row may
 * be cut where a SIGKILL can cut one write(2) (rowfile.h): at a page boundary of the
 * file, never elsewhere. */
static long
check_rows_cut (const char *text, size_t len, int fields, bool page_cut)
{
  long rows = 0;
  const char *p = text, *end = text + len;
  while (p < end) {
    const char *nl = memchr (p, '\n', (size_t) (end - p));
    if (!nl && page_cut && len % 4096 == 0)
      break;
    ck_assert_msg (nl != NULL, "cut last row after %ld rows (file length %zu): '%.40s'",
        rows, len, p);
    int commas = 0;
    for (const char *q = p; q < nl; q++)
      commas += *q == ',';
    ck_assert_msg (commas == fields - 1, "row %ld has %d fields", rows, commas + 1);
    ck_assert_int_eq (strtol (p, NULL, 10), rows);
    rows++;
    p = nl + 1;
  }
  return rows;
}

static long
check_rows (const char *text, size_t len, int fields)
{
  return check_rows_cut (text, len, fields, false);
}

static cs_rowfile *
open_ok (const char *path, bool special)
{
  cs_rowfile_config c = {.path = path,.allow_special = special };
  cs_rowfile *f = NULL;
  char err[256];
  cs_status st = cs_rowfile_open (&c, &f, err, sizeof err);
  ck_assert_msg (st == CS_OK, "%s: %s", path, err);
  return f;
}

static void
write_row (cs_rowfile *f, long i)
{
  /* in two pieces, as an element builds a row */
  ck_assert_int_eq (cs_rowfile_printf (f, "%ld,%.6f,%s", i, i * 0.5, "abs"), CS_OK);
  ck_assert_int_eq (cs_rowfile_printf (f, ",%d,%.3f\n", (int) (i % 7), 1.0 / (i + 1)),
      CS_OK);
}

START_TEST (test_rows_whole)
{
  make_dir ();
  char path[300];
  snprintf (path, sizeof path, "%s/t.csv", dir);
  cs_rowfile *f = open_ok (path, false);
  for (long i = 0; i < 1000; i++) {
    write_row (f, i);
    ck_assert_int_eq (cs_rowfile_commit (f), CS_OK);
  }
  ck_assert_int_eq (cs_rowfile_commit (f), CS_OK);       /* nothing pending */
  /* readable at once, without closing (no stdio buffer in between) */
  size_t len;
  char *t = slurp (path, &len);
  ck_assert_uint_eq (len, cs_rowfile_size (f));
  ck_assert_int_eq (check_rows (t, len, 5), 1000);
  free (t);
  ck_assert_int_eq (cs_rowfile_close (f), CS_OK);
  /* An existing regular file is truncated. */
  f = open_ok (path, false);
  write_row (f, 0);
  ck_assert_int_eq (cs_rowfile_commit (f), CS_OK);
  cs_rowfile_close (f);
  t = slurp (path, &len);
  ck_assert_int_eq (check_rows (t, len, 5), 1);
  free (t);
  /* bad arguments */
  cs_rowfile_config c = {.path = "" };
  ck_assert_int_eq (cs_rowfile_open (&c, &f, NULL, 0), CS_ERR_ARG);
  ck_assert_ptr_null (f);
  c.path = "/nonexistent-dir/x.csv";
  char err[256];
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  ck_assert_msg (strstr (err, "/nonexistent-dir/x.csv") && strstr (err, "No such file"),
      "%s", err);
  ck_assert_int_eq (cs_rowfile_close (NULL), CS_OK);
  remove_dir ();
}
END_TEST

/* kill -9 while writing as fast as possible: the file parses, every row whole. */
START_TEST (test_kill9_mid_run)
{
  make_dir ();
  char path[300];
  snprintf (path, sizeof path, "%s/k.csv", dir);
  for (int round = 0; round < 5; round++) {
    int ready[2];
    ck_assert_int_eq (pipe (ready), 0);
    pid_t pid = fork ();
    ck_assert_int_ge (pid, 0);
    if (pid == 0) {
      /* no ck_assert here: Check's assertions write to its pipe, shared with the
       * parent, and a kill mid-message would corrupt it */
      cs_rowfile_config c0 = {.path = path };
      cs_rowfile *f = NULL;
      if (cs_rowfile_open (&c0, &f, NULL, 0) != CS_OK)
        _exit (2);
      char c = 1;
      for (long i = 0;; i++) {
        if (cs_rowfile_printf (f, "%ld,%.6f,%s", i, i * 0.5, "abs") != CS_OK ||
            cs_rowfile_printf (f, ",%d,%.3f\n", (int) (i % 7), 1.0 / (i + 1)) != CS_OK ||
            cs_rowfile_commit (f) != CS_OK)
          _exit (3);
        if (i == 100 && write (ready[1], &c, 1) != 1)
          _exit (4);
      }
    }
    char c;
    ck_assert_int_eq (read (ready[0], &c, 1), 1);
    usleep (2000 + 3000 * round);
    kill (pid, SIGKILL);
    int status;
    waitpid (pid, &status, 0);
    ck_assert (WIFSIGNALED (status));
    close (ready[0]);
    close (ready[1]);
    size_t len;
    char *t = slurp (path, &len);
    long rows = check_rows_cut (t, len, 5, true);
    ck_assert_int_gt (rows, 100);
    free (t);
  }
  remove_dir ();
}
END_TEST

START_TEST (test_dev_full)
{
  /* Refused by default (a device), reported when allowed. */
  cs_rowfile_config c = {.path = "/dev/full" };
  cs_rowfile *f = NULL;
  char err[256];
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  ck_assert_msg (strstr (err, "/dev/full") && strstr (err, "character device"), "%s", err);
  f = open_ok ("/dev/full", true);
  write_row (f, 0);
  ck_assert_int_eq (cs_rowfile_commit (f), CS_ERR_IO);
  ck_assert_msg (strstr (cs_rowfile_error (f), "/dev/full") &&
      strstr (cs_rowfile_error (f), "No space left"), "%s", cs_rowfile_error (f));
  write_row (f, 1);
  ck_assert_int_eq (cs_rowfile_commit (f), CS_ERR_STATE);
  cs_rowfile_close (f);
}
END_TEST

/* A real full file system (a 64 KiB tmpfs; skipped where mounting is not allowed):
 * the error comes, and the file ends on a whole row. */
START_TEST (test_full_tmpfs)
{
  make_dir ();
  if (mount ("cs-rowfile", dir, "tmpfs", 0, "size=64k") != 0) {
    fprintf (stderr, "full tmpfs: cannot mount (%s), part skipped\n", strerror (errno));
    remove_dir ();
    return;
  }
  char path[300];
  snprintf (path, sizeof path, "%s/full.csv", dir);
  cs_rowfile *f = open_ok (path, false);
  cs_status st = CS_OK;
  long i;
  for (i = 0; i < 100000 && st == CS_OK; i++) {
    for (int k = 0; k < 20; k++)
      write_row (f, i * 20 + k);           /* rows committed 20 at a time (a frame) */
    st = cs_rowfile_commit (f);
  }
  ck_assert_int_eq (st, CS_ERR_IO);
  ck_assert_msg (strstr (cs_rowfile_error (f), "No space left"), "%s",
      cs_rowfile_error (f));
  cs_rowfile_close (f);
  size_t len;
  char *t = slurp (path, &len);
  long rows = check_rows (t, len, 5);
  ck_assert_int_eq (rows % 20, 0);
  ck_assert_int_gt (rows, 100);
  fprintf (stderr, "full tmpfs: %ld whole rows (%zu bytes) kept, error after frame %ld\n",
      rows, len, i);
  free (t);
  umount (dir);
  remove_dir ();
}
END_TEST

START_TEST (test_refuse_special)
{
  make_dir ();
  char target[300], link[300], fifo[300];
  snprintf (target, sizeof target, "%s/precious", dir);
  snprintf (link, sizeof link, "%s/link.csv", dir);
  snprintf (fifo, sizeof fifo, "%s/fifo", dir);
  FILE *p = fopen (target, "w");
  fputs ("keep me\n", p);
  fclose (p);
  ck_assert_int_eq (symlink (target, link), 0);
  ck_assert_int_eq (mkfifo (fifo, 0600), 0);
  cs_rowfile_config c = {.path = link };
  cs_rowfile *f = NULL;
  char err[256];
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  ck_assert_msg (strstr (err, "symbolic link"), "%s", err);
  size_t len;
  char *t = slurp (target, &len);
  ck_assert_str_eq (t, "keep me\n");        /* the target was not truncated */
  free (t);
  /* a FIFO: refused at once, no hang; allowed, still no hang without a reader */
  c.path = fifo;
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  ck_assert_msg (strstr (err, "FIFO"), "%s", err);
  c.allow_special = true;
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  ck_assert_msg (strstr (err, "no reader"), "%s", err);
  /* a directory and /dev/null */
  c.allow_special = false;
  c.path = dir;
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  c.path = "/dev/null";
  ck_assert_int_eq (cs_rowfile_open (&c, &f, err, sizeof err), CS_ERR_IO);
  /* asked for: the symlink is followed */
  f = open_ok (link, true);
  write_row (f, 0);
  ck_assert_int_eq (cs_rowfile_commit (f), CS_OK);
  cs_rowfile_close (f);
  t = slurp (target, &len);
  ck_assert_int_eq (check_rows (t, len, 5), 1);
  free (t);
  remove_dir ();
}
END_TEST

static Suite *
rowfile_suite (void)
{
  Suite *s = suite_create ("rowfile");
  TCase *tc = tcase_create ("rowfile");
  tcase_set_timeout (tc, 30);
  tcase_add_test (tc, test_rows_whole);
  tcase_add_test (tc, test_kill9_mid_run);
  tcase_add_test (tc, test_dev_full);
  tcase_add_test (tc, test_full_tmpfs);
  tcase_add_test (tc, test_refuse_special);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (rowfile_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
