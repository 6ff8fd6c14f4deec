/* The CSV outputs of the elements (issue 15): targetservo's telemetry and
 * pantiltsimsrc's ground truth.
 *  - item 2: a write error (/dev/full, a full tmpfs) is an element error naming the
 *    file, and the file keeps whole rows only;
 *  - item 3: kill -9 mid-run, then both CSV files parse (header, whole rows);
 *  - item 6: a symlink, a device or a FIFO as the path is refused (the symlink's target
 *    untouched, the FIFO never hangs the start) unless *-special-files=true; the same
 *    for colorclassify's model= (learning never replaces a device node, reading a FIFO
 *    never hangs);
 *  - item 5: colorclassify learn=true never fails in silence: a stream that ends
 *    before learn-frames, an invalid or out-of-frame learn-region, a model path that
 *    cannot be written are errors (the last two before any frame is learned). */
#define _GNU_SOURCE
#include <gst/check/gstcheck.h>
#include <glib/gstdio.h>

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static gchar *
tmp_dir (void)
{
  gchar *d = g_dir_make_tmp ("cs-outputs-XXXXXX", NULL);
  fail_unless (d != NULL);
  return d;
}

static void
rm_dir (const gchar * d)
{
  GDir *dir = g_dir_open (d, 0, NULL);
  if (dir) {
    const gchar *n;
    while ((n = g_dir_read_name (dir))) {
      gchar *p = g_build_filename (d, n, NULL);
      g_unlink (p);
      g_free (p);
    }
    g_dir_close (dir);
  }
  g_rmdir (d);
}

/* Runs the pipeline to EOS or error within 20 s; returns the error message (or NULL)
 * and its debug text in *dbg. */
static GError *
run (const gchar * desc, gchar ** dbg)
{
  GError *perr = NULL;
  GstElement *p = gst_parse_launch (desc, &perr);
  fail_unless (p != NULL && perr == NULL, "%s: %s", desc, perr ? perr->message : "");
  GstBus *bus = gst_element_get_bus (p);
  gst_element_set_state (p, GST_STATE_PLAYING);
  GstMessage *m = gst_bus_timed_pop_filtered (bus, 20 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (m != NULL, "%s: neither EOS nor an error in 20 s (a hang)", desc);
  GError *err = NULL;
  *dbg = NULL;
  if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
    gst_message_parse_error (m, &err, dbg);
  gst_message_unref (m);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (p);
  return err;
}

#define SRC "pantiltsimsrc is-live=false protocol=none width=96 height=72 "

/* Header then rows of the header's field count, each ending in '\n'; returns rows. */
static gint
csv_rows (const gchar * path)
{
  gchar *text = NULL;
  gsize len = 0;
  fail_unless (g_file_get_contents (path, &text, &len, NULL), "cannot read %s", path);
  fail_unless (len > 0 && text[len - 1] == '\n', "%s: last row cut (%zu bytes)", path,
      len);
  gchar **lines = g_strsplit (text, "\n", -1);
  guint n = g_strv_length (lines) - 1;          /* after the final '\n' */
  fail_unless (n >= 1, "%s: no header", path);
  guint fields = 0;
  for (const gchar * c = lines[0]; *c; c++)
    fields += *c == ',';
  for (guint i = 1; i < n; i++) {
    guint f = 0;
    for (const gchar * c = lines[i]; *c; c++)
      f += *c == ',';
    fail_unless (f == fields, "%s: row %u has %u fields, header %u", path, i, f + 1,
        fields + 1);
  }
  g_strfreev (lines);
  g_free (text);
  return (gint) n - 1;
}

GST_START_TEST (test_write_error_dev_full)
{
  gchar *dbg = NULL;
  GError *e = run (SRC "num-buffers=30 ! targetservo telemetry=/dev/full "
      "telemetry-special-files=true ! fakesink", &dbg);
  fail_unless (e != NULL, "telemetry=/dev/full was silent");
  fail_unless (e->domain == GST_RESOURCE_ERROR);
  fail_unless (strstr (e->message, "/dev/full"), "%s", e->message);
  fail_unless (dbg && strstr (dbg, "No space left"), "%s", dbg);
  g_clear_error (&e);
  g_free (dbg);
  e = run (SRC "num-buffers=30 ground-truth=/dev/full ground-truth-special-files=true "
      "! fakesink", &dbg);
  fail_unless (e != NULL && strstr (e->message, "/dev/full"), "ground-truth=/dev/full");
  fail_unless (dbg && strstr (dbg, "No space left"), "%s", dbg);
  g_clear_error (&e);
  g_free (dbg);
}

GST_END_TEST;

/* A full disk mid-run (a 16 KiB tmpfs; skipped where mounting is not allowed). */
GST_START_TEST (test_write_error_full_disk)
{
  gchar *d = tmp_dir ();
  if (mount ("cs-outputs", d, "tmpfs", 0, "size=16k") != 0) {
    g_print ("full disk: cannot mount a tmpfs (%s), skipped\n", g_strerror (errno));
    rm_dir (d);
    g_free (d);
    return;
  }
  gchar *tele = g_build_filename (d, "telemetry.csv", NULL);
  gchar *desc = g_strdup_printf (SRC "num-buffers=2000 ! targetservo telemetry=%s ! "
      "fakesink", tele);
  gchar *dbg = NULL;
  GError *e = run (desc, &dbg);
  fail_unless (e != NULL, "a full disk was silent");
  fail_unless (strstr (e->message, tele), "%s", e->message);
  fail_unless (dbg && strstr (dbg, "No space left"), "%s", dbg);
  gint rows = csv_rows (tele);
  g_print ("full disk: error '%s' (%s); %d whole rows kept\n", e->message, dbg, rows);
  fail_unless (rows > 10);
  g_clear_error (&e);
  g_free (dbg);
  g_free (desc);
  g_unlink (tele);
  g_free (tele);
  umount (d);
  rm_dir (d);
  g_free (d);
}

GST_END_TEST;

GST_START_TEST (test_kill9_mid_run)
{
  gchar *d = tmp_dir ();
  gchar *tele = g_build_filename (d, "telemetry.csv", NULL);
  gchar *gt = g_build_filename (d, "truth.csv", NULL);
  gchar *desc = g_strdup_printf (SRC "ground-truth=%s ! targetservo telemetry=%s ! "
      "fakesink sync=false", gt, tele);
  for (int round = 0; round < 3; round++) {
    g_unlink (tele);
    g_unlink (gt);
    /* a real gst-launch-1.0 (as the pipelines/ scripts run it), killed -9 */
    gchar *cmd = g_strdup_printf ("gst-launch-1.0 -q %s", desc);
    gchar **argv = NULL;
    fail_unless (g_shell_parse_argv (cmd, NULL, &argv, NULL));
    g_free (cmd);
    pid_t pid = fork ();
    fail_unless (pid >= 0);
    if (pid == 0) {
      int devnull = open ("/dev/null", O_WRONLY);
      dup2 (devnull, 1);
      dup2 (devnull, 2);
      execvp (argv[0], argv);
      _exit (127);
    }
    g_strfreev (argv);
    /* wait for some rows, then kill at a different moment each round */
    gint64 end = g_get_monotonic_time () + 10 * G_USEC_PER_SEC;
    GStatBuf st;
    while (g_get_monotonic_time () < end && (g_stat (tele, &st) != 0 || st.st_size < 4000))
      g_usleep (5000);
    g_usleep (1000 + 30000 * round);
    kill (pid, SIGKILL);
    int status;
    waitpid (pid, &status, 0);
    fail_unless (WIFSIGNALED (status));
    gint rt = csv_rows (tele), rg = csv_rows (gt);
    g_print ("kill -9 round %d: telemetry %d rows, truth %d rows, all whole\n", round, rt,
        rg);
    fail_unless (rt > 5 && rg > 5, "round %d: %d telemetry rows, %d truth rows", round, rt, rg);
  }
  g_free (desc);
  g_free (tele);
  g_free (gt);
  rm_dir (d);
  g_free (d);
}

GST_END_TEST;

GST_START_TEST (test_outputs_refuse_special)
{
  gchar *d = tmp_dir ();
  gchar *target = g_build_filename (d, "precious.txt", NULL);
  gchar *link = g_build_filename (d, "link.csv", NULL);
  gchar *fifo = g_build_filename (d, "fifo.csv", NULL);
  fail_unless (g_file_set_contents (target, "keep me\n", -1, NULL));
  fail_unless (symlink (target, link) == 0);
  fail_unless (mkfifo (fifo, 0600) == 0);
  const gchar *paths[] = { link, fifo, "/dev/null" };
  for (guint k = 0; k < 2; k++) {
    for (guint i = 0; i < G_N_ELEMENTS (paths); i++) {
      gchar *desc = k == 0 ?
          g_strdup_printf (SRC "num-buffers=5 ! targetservo telemetry=%s ! fakesink",
          paths[i]) : g_strdup_printf (SRC "num-buffers=5 ground-truth=%s ! fakesink",
          paths[i]);
      gchar *dbg = NULL;
      gint64 t0 = g_get_monotonic_time ();
      GError *e = run (desc, &dbg);
      gint64 dt = g_get_monotonic_time () - t0;
      fail_unless (e != NULL, "%s accepted", paths[i]);
      fail_unless (strstr (e->message, paths[i]), "%s", e->message);
      fail_unless (dbg && strstr (dbg, "refused") && strstr (dbg, "special-files=true"),
          "%s", dbg);
      fail_unless (dt < 5 * G_USEC_PER_SEC, "%s took %" G_GINT64_FORMAT " us", paths[i],
          dt);
      g_clear_error (&e);
      g_free (dbg);
      g_free (desc);
    }
  }
  gchar *text = NULL;
  fail_unless (g_file_get_contents (target, &text, NULL, NULL));
  fail_unless_equals_string (text, "keep me\n");
  g_free (text);
  /* asked for: the symlink's target receives the rows */
  gchar *desc = g_strdup_printf (SRC "num-buffers=5 ! targetservo telemetry=%s "
      "telemetry-special-files=true ! fakesink", link);
  gchar *dbg = NULL;
  GError *e = run (desc, &dbg);
  fail_unless (e == NULL, "%s", e ? e->message : "");
  fail_unless_equals_int (csv_rows (target), 5);
  g_free (desc);
  g_unlink (link);
  g_unlink (fifo);
  g_free (target);
  g_free (link);
  g_free (fifo);
  rm_dir (d);
  g_free (d);
}

GST_END_TEST;

#define LEARN_SRC "pantiltsimsrc is-live=false protocol=none width=160 height=120 " \
    "scenario=static lighting=temperature-sweep event-time=0 seed=7 "

GST_START_TEST (test_learn_fails_loudly)
{
  gchar *d = tmp_dir ();
  gchar *model = g_build_filename (d, "m.csm", NULL);
  gchar *dbg = NULL;
  /* the stream ends after 10 frames of the 50 asked for */
  gchar *desc = g_strdup_printf (LEARN_SRC "num-buffers=10 ! colorclassify learn=true "
      "learn-frames=50 model=%s ! fakesink", model);
  GError *e = run (desc, &dbg);
  fail_unless (e != NULL, "a stream shorter than learn-frames was silent");
  fail_unless (strstr (e->message, "no model written") && strstr (e->message, model),
      "%s", e->message);
  fail_unless (dbg && strstr (dbg, "of learn-frames=50"), "%s", dbg);
  fail_if (g_file_test (model, G_FILE_TEST_EXISTS));
  g_clear_error (&e);
  g_free (dbg);
  g_free (desc);
  /* an invalid learn-region: refused at start, not replaced by the default square */
  desc = g_strdup_printf (LEARN_SRC "num-buffers=60 ! colorclassify learn=true "
      "learn-frames=20 learn-region=10,10,0,5 model=%s ! fakesink", model);
  gint64 t0 = g_get_monotonic_time ();
  e = run (desc, &dbg);
  fail_unless (e != NULL && strstr (e->message, "Invalid learn-region"), "%s",
      e ? e->message : "accepted");
  fail_unless (g_get_monotonic_time () - t0 < 3 * G_USEC_PER_SEC);
  g_clear_error (&e);
  g_free (dbg);
  g_free (desc);
  /* a region outside the frame: at the first frame */
  desc = g_strdup_printf (LEARN_SRC "num-buffers=60 ! colorclassify learn=true "
      "learn-frames=20 learn-region=150,100,40,40 model=%s ! fakesink", model);
  e = run (desc, &dbg);
  fail_unless (e != NULL && strstr (e->message, "not inside the 160x120 frame"), "%s",
      e ? e->message : "accepted");
  g_clear_error (&e);
  g_free (dbg);
  g_free (desc);
  /* a model path that cannot be written: before learning */
  desc = g_strdup_printf (LEARN_SRC "num-buffers=60 ! colorclassify learn=true "
      "learn-frames=20 model=%s/no-such-dir/m.csm ! fakesink", d);
  e = run (desc, &dbg);
  fail_unless (e != NULL && strstr (e->message, "Could not write the model file"), "%s",
      e ? e->message : "accepted");
  fail_unless (dbg && strstr (dbg, "before learning"), "%s", dbg);
  g_clear_error (&e);
  g_free (dbg);
  g_free (desc);
  /* and a good run still learns and writes the model */
  desc = g_strdup_printf (LEARN_SRC "num-buffers=30 ! colorclassify learn=true "
      "learn-frames=20 learn-region=74,54,12,12 model=%s ! fakesink", model);
  e = run (desc, &dbg);
  fail_unless (e == NULL, "%s: %s", e ? e->message : "", dbg ? dbg : "");
  fail_unless (g_file_test (model, G_FILE_TEST_IS_REGULAR));
  g_free (desc);
  g_unlink (model);
  g_free (model);
  rm_dir (d);
  g_free (d);
}

GST_END_TEST;

GST_START_TEST (test_model_path_special)
{
  gchar *d = tmp_dir ();
  gchar *fifo = g_build_filename (d, "fifo.csm", NULL);
  gchar *link = g_build_filename (d, "link.csm", NULL);
  gchar *target = g_build_filename (d, "precious.txt", NULL);
  fail_unless (mkfifo (fifo, 0600) == 0);
  fail_unless (g_file_set_contents (target, "keep me\n", -1, NULL));
  fail_unless (symlink (target, link) == 0);
  const gchar *paths[] = { fifo, link, "/dev/null" };
  for (guint i = 0; i < G_N_ELEMENTS (paths); i++) {
    gchar *desc = g_strdup_printf (LEARN_SRC "num-buffers=30 ! colorclassify learn=true "
        "learn-frames=20 model=%s ! fakesink", paths[i]);
    gchar *dbg = NULL;
    GError *e = run (desc, &dbg);
    fail_unless (e != NULL && strstr (dbg, "not a regular file"), "%s: %s", paths[i],
        dbg ? dbg : "accepted");
    g_clear_error (&e);
    g_free (dbg);
    g_free (desc);
  }
  struct stat st;
  fail_unless (lstat ("/dev/null", &st) == 0 && S_ISCHR (st.st_mode));
  gchar *text = NULL;
  fail_unless (g_file_get_contents (target, &text, NULL, NULL));
  fail_unless_equals_string (text, "keep me\n");
  g_free (text);
  /* reading: a FIFO as model= does not hang the start */
  gchar *desc = g_strdup_printf (LEARN_SRC "num-buffers=3 ! colorclassify model=%s ! "
      "fakesink", fifo);
  gchar *dbg = NULL;
  gint64 t0 = g_get_monotonic_time ();
  GError *e = run (desc, &dbg);
  fail_unless (e != NULL && g_get_monotonic_time () - t0 < 5 * G_USEC_PER_SEC);
  fail_unless (strstr (dbg, "not a regular file"), "%s", dbg);
  g_clear_error (&e);
  g_free (dbg);
  g_free (desc);
  g_unlink (fifo);
  g_unlink (link);
  g_free (fifo);
  g_free (link);
  g_free (target);
  rm_dir (d);
  g_free (d);
}

GST_END_TEST;

static Suite *
outputs_suite (void)
{
  Suite *s = suite_create ("outputs");
  TCase *tc = tcase_create ("outputs");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_write_error_dev_full);
  tcase_add_test (tc, test_write_error_full_disk);
  tcase_add_test (tc, test_kill9_mid_run);
  tcase_add_test (tc, test_outputs_refuse_special);
  tcase_add_test (tc, test_learn_fails_loudly);
  tcase_add_test (tc, test_model_path_special);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (outputs);
