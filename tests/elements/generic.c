/* tests/elements/generic — every element of the colorservo plugin through
 * NULL ↔ READY ↔ PAUSED ↔ PLAYING hundreds of times with buffers flowing, and the
 * registry check that no element of the plugin escapes this test.
 *
 * Under `meson test --setup valgrind` the same cycles are checked for leaks. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <stdlib.h>
#include <string.h>
#include <glib/gstdio.h>

#include "colorservo/ptcmd.h"

#define W 160
#define H 120

static guint
n_cycles (void)
{
  /* Fewer under valgrind, where each cycle is ~50x slower. */
  return g_getenv ("CS_UNDER_VALGRIND") ? 20 : 200;
}

static void
set_state_ok (GstElement *e, GstState s)
{
  GstStateChangeReturn r = gst_element_set_state (e, s);
  fail_if (r == GST_STATE_CHANGE_FAILURE, "%s: change to %s failed", GST_OBJECT_NAME (e),
      gst_element_state_get_name (s));
  r = gst_element_get_state (e, NULL, NULL, 5 * GST_SECOND);
  fail_if (r == GST_STATE_CHANGE_FAILURE || r == GST_STATE_CHANGE_ASYNC,
      "%s: did not reach %s within 5 s", GST_OBJECT_NAME (e), gst_element_state_get_name (s));
}

/* Walk through every state up and down, the way a pipeline does. */
static void
state_walk (GstElement *e, guint cycle)
{
  static const GstState up[] = { GST_STATE_READY, GST_STATE_PAUSED, GST_STATE_PLAYING };
  if (cycle % 4 == 0) {
    for (guint i = 0; i < G_N_ELEMENTS (up); i++)
      set_state_ok (e, up[i]);
  } else {
    set_state_ok (e, GST_STATE_PLAYING);     /* NULL → PLAYING in one call */
  }
}

static void
state_back (GstElement *e, guint cycle)
{
  if (cycle % 3 == 0) {
    set_state_ok (e, GST_STATE_PAUSED);
    set_state_ok (e, GST_STATE_READY);
  }
  set_state_ok (e, GST_STATE_NULL);
}

static GstBuffer *
video_buffer (guint n)
{
  GstBuffer *b = gst_buffer_new_allocate (NULL, W * H * 4, NULL);
  GstMapInfo m;
  gst_buffer_map (b, &m, GST_MAP_WRITE);
  for (gsize i = 0; i < m.size; i += 4) {      /* an orange disc on grey */
    gint x = (i / 4) % W, y = (i / 4) / W;
    gboolean in = (x - 80) * (x - 80) + (y - 60) * (y - 60) < 400;
    m.data[i] = in ? 230 : 120;
    m.data[i + 1] = in ? 140 : 120;
    m.data[i + 2] = in ? 20 : 120;
    m.data[i + 3] = 255;
  }
  gst_buffer_unmap (b, &m);
  GST_BUFFER_PTS (b) = n * GST_SECOND / 30;
  GST_BUFFER_DURATION (b) = GST_SECOND / 30;
  return b;
}

static void
push_stream_start (GstHarness *h, const gchar *caps, guint cycle)
{
  gchar *id = g_strdup_printf ("generic-%u", cycle);
  GstSegment seg;
  gst_segment_init (&seg, GST_FORMAT_TIME);
  gst_harness_push_event (h, gst_event_new_stream_start (id));
  GstCaps *c = gst_caps_from_string (caps);
  gst_harness_push_event (h, gst_event_new_caps (c));
  gst_caps_unref (c);
  gst_harness_push_event (h, gst_event_new_segment (&seg));
  g_free (id);
}

/* Harnesses play filters and sinks as soon as they are made, so the properties an
 * element needs to start are set on it before it goes into the harness. */
static GstHarness *
harness_with_props (const gchar *name, const gchar *props, const gchar *sink,
    const gchar *src)
{
  GstElement *e = gst_element_factory_make (name, NULL);
  fail_unless (e != NULL, "no element %s", name);
  gchar **kv = g_strsplit (props ? props : "", " ", -1);
  for (gchar **p = kv; *p; p++) {
    if (!**p)
      continue;
    gchar **pair = g_strsplit (*p, "=", 2);
    fail_unless (pair[1] != NULL);
    gst_util_set_object_arg (G_OBJECT (e), pair[0], pair[1]);
    g_strfreev (pair);
  }
  g_strfreev (kv);
  GstHarness *h = gst_harness_new_with_element (e, sink, src);
  gst_object_unref (e);
  return h;
}

/* A filter: states cycle while video buffers go through. */
static void
cycle_filter (const gchar *name, const gchar *props)
{
  const gchar *caps = "video/x-raw,format=RGBx,width=160,height=120,framerate=30/1";
  GstHarness *h = harness_with_props (name, props, "sink", "src");
  gst_harness_set_src_caps_str (h, caps);
  guint pushed = 0, received = 0;
  for (guint c = 0; c < n_cycles (); c++) {
    set_state_ok (h->element, GST_STATE_NULL);
    state_walk (h->element, c);
    push_stream_start (h, caps, c);
    for (guint k = 0; k < 2; k++) {
      GstFlowReturn r = gst_harness_push (h, video_buffer (pushed++));
      fail_unless (r == GST_FLOW_OK, "%s: push returned %s in cycle %u", name,
          gst_flow_get_name (r), c);
    }
    GstBuffer *b;
    while ((b = gst_harness_try_pull (h))) {
      received++;
      gst_buffer_unref (b);
    }
    state_back (h->element, c);
  }
  fail_unless_equals_int (received, pushed);
  gst_harness_teardown (h);
}

START_TEST (test_colorclassify_states)
{
  /* Learn mode needs no existing model (it names the file to write); learning never
   * completes in 2 frames a cycle. */
  gchar *dir = g_dir_make_tmp ("cs-generic-XXXXXX", NULL);
  fail_unless (dir != NULL);
  gchar *props = g_strdup_printf ("learn=true learn-region=60,40,40,40 learn-frames=100000 "
      "model=%s/never-written.csm", dir);
  cycle_filter ("colorclassify", props);
  g_free (props);
  g_rmdir (dir);
  g_free (dir);
}
END_TEST

START_TEST (test_windowcrop_states)
{
  cycle_filter ("windowcrop", NULL);
}
END_TEST

START_TEST (test_targetservo_states)
{
  cycle_filter ("targetservo", NULL);
}
END_TEST

START_TEST (test_pantiltsink_states)
{
  /* Nothing listens on the port: the sink must keep going (warning + reconnect). */
  GstHarness *h = harness_with_props ("pantiltsink", "device=tcp://127.0.0.1:9 timeout=50",
      "sink", NULL);
  const gchar *caps = "application/x-pan-tilt, format=(string)ptc1";
  gst_harness_set_src_caps_str (h, caps);
  guint seq = 0;
  for (guint c = 0; c < n_cycles (); c++) {
    set_state_ok (h->element, GST_STATE_NULL);
    state_walk (h->element, c);
    push_stream_start (h, caps, c);
    for (guint k = 0; k < 2; k++) {
      cs_ptcmd cmd = { .seq = seq++, .t = seq / 30.0, .mode = CS_PTCMD_ABS,
        .pan = (gdouble) (seq % 40) - 20, .tilt = 5 };
      char line[CS_PTCMD_MAX_LINE];
      int n = cs_ptcmd_format (&cmd, line, sizeof line);
      fail_unless (n > 0);
      GstBuffer *b = gst_buffer_new_memdup (line, n);
      GST_BUFFER_PTS (b) = seq * GST_SECOND / 30;
      GstFlowReturn r = gst_harness_push (h, b);
      fail_unless (r == GST_FLOW_OK, "pantiltsink: push returned %s", gst_flow_get_name (r));
    }
    state_back (h->element, c);
  }
  gst_harness_teardown (h);
}
END_TEST

START_TEST (test_pantiltsimsrc_states)
{
  GstHarness *h = gst_harness_new ("pantiltsimsrc");
  g_object_set (h->element, "is-live", FALSE, "width", W, "height", H, "port", 0, NULL);
  guint pulled = 0;
  for (guint c = 0; c < n_cycles (); c++) {
    set_state_ok (h->element, GST_STATE_NULL);
    state_walk (h->element, c);
    for (guint k = 0; k < 2; k++) {
      GstBuffer *b = gst_harness_pull (h);
      fail_unless (b != NULL, "pantiltsimsrc: no buffer in cycle %u", c);
      pulled++;
      gst_buffer_unref (b);
    }
    state_back (h->element, c);
  }
  fail_unless_equals_int (pulled, 2 * n_cycles ());
  gst_harness_teardown (h);
}
END_TEST

/* Every element the plugin registers must have a state test above. */
START_TEST (test_every_element_covered)
{
  static const gchar *covered[] = { "colorclassify", "windowcrop", "targetservo",
    "pantiltsink", "pantiltsimsrc" };
  GList *features = gst_registry_get_feature_list_by_plugin (gst_registry_get (),
      "colorservo");
  guint n = 0;
  for (GList *l = features; l; l = l->next) {
    if (!GST_IS_ELEMENT_FACTORY (l->data))
      continue;
    const gchar *name = gst_plugin_feature_get_name (GST_PLUGIN_FEATURE (l->data));
    gboolean found = FALSE;
    for (guint i = 0; i < G_N_ELEMENTS (covered); i++)
      found |= g_str_equal (name, covered[i]);
    fail_unless (found, "element %s has no generic state test", name);
    n++;
  }
  gst_plugin_feature_list_free (features);
  fail_unless_equals_int (n, G_N_ELEMENTS (covered));
}
END_TEST

static Suite *
generic_suite (void)
{
  Suite *s = suite_create ("generic");
  TCase *tc = tcase_create ("states");
  tcase_set_timeout (tc, 600);
  tcase_add_test (tc, test_every_element_covered);
  tcase_add_test (tc, test_colorclassify_states);
  tcase_add_test (tc, test_windowcrop_states);
  tcase_add_test (tc, test_targetservo_states);
  tcase_add_test (tc, test_pantiltsink_states);
  tcase_add_test (tc, test_pantiltsimsrc_states);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (generic);
