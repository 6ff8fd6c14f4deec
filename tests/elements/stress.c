/* tests/elements/stress — every property that is changeable in PLAYING
 * (GST_PARAM_MUTABLE_PLAYING), of every element of the plugin, set from other threads
 * (gst_harness_stress_property_start_full) while buffers flow.
 *
 * Each property gets two threads that set two different valid values, so its value
 * keeps changing under the streaming thread. While the stress runs (>= 300 ms and
 * >= 30 buffers) every output is checked (metas present, window inside the frame,
 * commands parse, are finite and within the widest limits stressed, head within its
 * soft limits); afterwards every property holds one of its two values, the bus holds
 * no error, and with settled properties the element still does its job (ball found,
 * window on the target, servo pans towards the target, head stops at the soft limit,
 * frames follow the scene). Criticals fail the test (gst-check). A table check fails
 * when an element gains a mutable property that is not stressed here.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>
#include <math.h>
#include <string.h>

#include "gstcsmeta.h"
#include "colorservo/model.h"
#include "colorservo/ptcmd.h"
#include "colorservo/ptzserver.h"

/* the shared synthetic renderer (tests/common/synth), as elements/colorclassify does */
#include "../common/synth.c"
#include "elemtest.c"
#include "elemgst.c"

#define FW 320
#define FH 240
#define STRESS_MIN_US (300 * G_TIME_SPAN_MILLISECOND)
#define STRESS_MIN_BUFFERS 30
/* The writers' sleeps between two sets, µs (different, so the two interleave). */
#define STRESS_PERIOD_A_US 100
#define STRESS_PERIOD_B_US 170

/* Under memcheck (CS_UNDER_VALGRIND) the threads run one at a time, each ~30x slower:
 * writers sleeping 100 µs spend the run in the property setters (colorclassify:
 * 280000 sets in 2 min for its 30 buffers) and starve the streaming thread when the
 * machine is busy. 20x longer sleeps keep about the ratio of sets to buffers of a
 * native run: each writer still sets its value about 100 times or more during the
 * stress, every buffer still sees values change. */
static guint
period_scale (void)
{
  return g_getenv ("CS_UNDER_VALGRIND") ? 20 : 1;
}

/* ---- the generic part ----------------------------------------------------------- */

typedef struct {
  const gchar *name;
  const gchar *a, *b;           /* two valid values, as gst-launch would parse them */
} StressProp;

typedef struct {
  guint n;
  GValue *values;               /* 2 n */
  GstHarnessThread **threads;   /* 2 n */
} Stress;

/* Every writable, PLAYING-mutable property the element itself defines is in the table,
 * and every table entry is such a property. */
static void
check_table_covers (GstElement * e, const StressProp * t, guint n)
{
  guint np = 0;
  GParamSpec **ps = g_object_class_list_properties (G_OBJECT_GET_CLASS (e), &np);
  guint mutable = 0;
  for (guint i = 0; i < np; i++) {
    if (ps[i]->owner_type != G_OBJECT_TYPE (e) || !(ps[i]->flags & G_PARAM_WRITABLE) ||
        !(ps[i]->flags & GST_PARAM_MUTABLE_PLAYING))
      continue;
    mutable++;
    gboolean found = FALSE;
    for (guint k = 0; k < n && !found; k++)
      found = !strcmp (t[k].name, ps[i]->name);
    fail_unless (found, "%s: mutable property '%s' is not stressed",
        GST_OBJECT_NAME (e), ps[i]->name);
  }
  g_free (ps);
  for (guint k = 0; k < n; k++) {
    GParamSpec *p = g_object_class_find_property (G_OBJECT_GET_CLASS (e), t[k].name);
    fail_unless (p != NULL && (p->flags & GST_PARAM_MUTABLE_PLAYING),
        "'%s' is not a PLAYING-mutable property", t[k].name);
  }
  fail_unless_equals_int (mutable, n);
}

/* The stress running, for a teardown after a failed assertion (stress_abort): a copy,
 * the test's own Stress is on a stack a failure longjmps out of. */
static Stress active_stress;

static void
stress_start (Stress * s, GstHarness * h, const StressProp * t, guint n)
{
  GObjectClass *k = G_OBJECT_GET_CLASS (h->element);
  check_table_covers (h->element, t, n);
  s->n = n;
  s->values = g_new0 (GValue, 2 * n);
  s->threads = g_new0 (GstHarnessThread *, 2 * n);
  active_stress = *s;
  for (guint i = 0; i < n; i++) {
    GParamSpec *ps = g_object_class_find_property (k, t[i].name);
    for (guint j = 0; j < 2; j++) {
      GValue *v = &s->values[2 * i + j];
      g_value_init (v, ps->value_type);
      fail_unless (gst_value_deserialize_with_pspec (v, j ? t[i].b : t[i].a, ps),
          "%s=%s", t[i].name, j ? t[i].b : t[i].a);
      /* different periods, so the two writers interleave */
      s->threads[2 * i + j] = gst_harness_stress_property_start_full (h, t[i].name, v,
          (j ? STRESS_PERIOD_B_US : STRESS_PERIOD_A_US) * period_scale ());
    }
  }
}

/* Stops the threads; checks each property holds one of its two values. Returns the
 * number of property sets done. */
static guint
stress_stop (Stress * s, GstElement * e, const StressProp * t)
{
  guint sets = 0;
  for (guint i = 0; i < 2 * s->n; i++)
    sets += gst_harness_stress_thread_stop (s->threads[i]);
  active_stress.n = 0;
  for (guint i = 0; i < s->n; i++) {
    GValue got = G_VALUE_INIT;
    GParamSpec *ps = g_object_class_find_property (G_OBJECT_GET_CLASS (e), t[i].name);
    g_value_init (&got, ps->value_type);
    g_object_get_property (G_OBJECT (e), t[i].name, &got);
    gchar *gs = gst_value_serialize (&got);
    gchar *as = gst_value_serialize (&s->values[2 * i]);
    gchar *bs = gst_value_serialize (&s->values[2 * i + 1]);
    fail_unless (gs && (!g_strcmp0 (gs, as) || !g_strcmp0 (gs, bs)),
        "%s = %s after the stress, neither %s nor %s", t[i].name, gs, as, bs);
    g_free (gs);
    g_free (as);
    g_free (bs);
    g_value_unset (&got);
    g_value_unset (&s->values[2 * i]);
    g_value_unset (&s->values[2 * i + 1]);
  }
  g_free (s->values);
  g_free (s->threads);
  GST_INFO ("stress: %u property sets", sets);
  fail_unless (sets > 2 * s->n, "only %u property sets", sets);
  return sets;
}

/* After a failed assertion: stop the writers (gst_harness_teardown frees them but does
 * not stop them) without checking anything. */
static void
stress_abort (void)
{
  Stress *s = &active_stress;
  if (!s->n)
    return;
  for (guint i = 0; i < 2 * s->n; i++)
    if (s->threads[i])
      gst_harness_stress_thread_stop (s->threads[i]);
  for (guint i = 0; i < 2 * s->n; i++)
    if (G_IS_VALUE (&s->values[i]))
      g_value_unset (&s->values[i]);
  g_free (s->values);
  g_free (s->threads);
  s->n = 0;
}

/* Until the stress has run long enough and enough buffers went through. */
static gboolean
keep_going (gint64 start, guint n_out)
{
  return g_get_monotonic_time () - start < STRESS_MIN_US || n_out < STRESS_MIN_BUFFERS;
}

static guint
count_messages (GstBus * bus, GstMessageType type)
{
  guint n = 0;
  GstMessage *m;
  while ((m = gst_bus_pop_filtered (bus, type))) {
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
      GError *err = NULL;
      gchar *dbg = NULL;
      gst_message_parse_error (m, &err, &dbg);
      GST_ERROR ("error message: %s (%s)", err->message, dbg);
      g_clear_error (&err);
      g_free (dbg);
    }
    n += GST_MESSAGE_TYPE (m) == type;
    gst_message_unref (m);
  }
  return n;
}

static GstBus *
attach_bus (GstElement * e)
{
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (e, bus);
  return bus;
}

/* ---- frames --------------------------------------------------------------------- */

static GstBuffer *
rgb_buffer (const guint8 * rgb, gint w, gint h, guint64 n)
{
  GstBuffer *buf = gst_buffer_new_memdup (rgb, (gsize) 3 * w * h);
  GST_BUFFER_PTS (buf) = n * GST_SECOND / 30;
  GST_BUFFER_DURATION (buf) = GST_SECOND / 30;
  return buf;
}

static void
ball_scene (synth_scene * s, double cx, double cy, int light, unsigned seed)
{
  synth_scene_default (s, FW, FH);
  s->cx = cx;
  s->cy = cy;
  s->radius = 40;
  s->seed = seed;
  s->light = light % 2 ? synth_light_warm (0.9) : synth_light_neutral (0.85);
}

static GstBuffer *
ball_buffer (double cx, double cy, guint64 n)
{
  synth_scene s;
  ball_scene (&s, cx, cy, (int) (n / 8), 100u + (unsigned) n);
  guint8 *rgb = g_malloc (3 * FW * FH);
  fail_unless (synth_render (&s, rgb, 3 * FW, NULL, 0) == 0);
  GstBuffer *b = rgb_buffer (rgb, FW, FH, n);
  g_free (rgb);
  return b;
}

static gchar *tmp_dir, *model_path;

static void
learn_scene (synth_scene * s, int k, void *user)
{
  (void) user;
  ball_scene (s, FW / 2.0, FH / 2.0, k % 2, 500u + k);
}

static void
learn_model_once (void)
{
  if (model_path)
    return;
  tmp_dir = g_dir_make_tmp ("cs-stress-XXXXXX", NULL);
  g_assert_true (tmp_dir != NULL);
  model_path = elemtest_learn_model (tmp_dir, FW, FH, 32, 40, learn_scene, NULL);
}

static void
cleanup_tmp (void)
{
  elemtest_remove_dir (&tmp_dir);
  g_clear_pointer (&model_path, g_free);
}

#define RGB_CAPS "video/x-raw,format=RGB,width=320,height=240,framerate=30/1"

/* ---- colorclassify ---------------------------------------------------------------- */

static const StressProp classify_props[] = {
  {"display", "overlay", "mask"},
  {"fit", "ellipse", "both"},
  {"message-interval", "0", "3"},
  {"min-area", "20", "60"},
  {"morphology-radius", "0", "2"},
  {"threshold", "0.4", "0.7"},
  {"update", "true", "false"},
  {"constancy", "true", "false"},
  {"grow", "false", "true"},
  {"update-interval", "1", "5"},
  {"update-novelty", "1.5", "3"},
};

GST_START_TEST (test_colorclassify)
{
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  fail_unless (e != NULL);
  g_object_set (e, "model", model_path, NULL);
  GstBus *bus = attach_bus (e);
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  gst_harness_set_src_caps_str (h, RGB_CAPS);
  Stress s;
  stress_start (&s, h, classify_props, G_N_ELEMENTS (classify_props));
  guint n = 0, found = 0;
  for (gint64 t0 = g_get_monotonic_time (); keep_going (t0, n); n++) {
    double cx = 150 + 10 * sin (n * 0.2), cy = 115;
    GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer (cx, cy, n));
    cs_target t;
    fail_unless (out != NULL && gst_cs_buffer_get_target (out, &t), "frame %u: no meta", n);
    fail_unless_equals_int (gst_buffer_get_size (out), 3 * FW * FH);
    if (!t.lost) {
      fail_unless (isfinite (t.cx) && isfinite (t.cy) && t.area > 0);
      found += hypot (t.cx - cx, t.cy - cy) < 8;
    }
    gst_buffer_unref (out);
  }
  stress_stop (&s, h->element, classify_props);
  GST_INFO ("colorclassify: ball found in %u/%u frames under stress", found, n);
  fail_unless (found >= n * 3 / 4, "ball found in %u/%u frames", found, n);
  /* settled: the ball is found where it is */
  g_object_set (h->element, "threshold", 0.5, "display", 0, "update", FALSE, "constancy",
      FALSE, NULL);
  for (guint k = 0; k < 5; k++, n++) {
    GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer (170, 120, n));
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t) && !t.lost);
    fail_unless (hypot (t.cx - 170, t.cy - 120) < 3, "at %.1f,%.1f", t.cx, t.cy);
    gst_buffer_unref (out);
  }
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR), 0);
  gst_harness_teardown (h);
  drop_bus (bus);
  cleanup_tmp ();               /* the test may run in a forked child */
}
GST_END_TEST;

/* ---- windowcrop --------------------------------------------------------------------- */

static const StressProp window_props[] = {
  {"draw", "true", "false"},
  {"error-margin", "1", "5"},
  {"lms-order", "1", "4"},
  {"lms-step", "0.1", "1.5"},
  {"lost-frames", "0", "10"},
  {"max-height", "0", "200"},
  {"max-width", "0", "240"},
  {"min-height", "16", "40"},
  {"min-width", "16", "48"},
  {"scale-x", "2", "8"},
  {"scale-y", "2", "8"},
  {"tolerance", "4", "30"},
  {"widen", "1.2", "3"},
};

GST_START_TEST (test_windowcrop)
{
  GstElement *e = gst_element_factory_make ("windowcrop", NULL);
  fail_unless (e != NULL);
  GstBus *bus = attach_bus (e);
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  gst_harness_set_src_caps_str (h, RGB_CAPS);
  guint8 *grey = g_malloc (3 * FW * FH);
  memset (grey, 0x60, 3 * FW * FH);
  Stress s;
  stress_start (&s, h, window_props, G_N_ELEMENTS (window_props));
  guint n = 0;
  for (gint64 t0 = g_get_monotonic_time (); keep_going (t0, n); n++) {
    GstCsWindowFeedback fb = { n % 9 == 0, 100.0 + (n % 60), 90.0 + (n % 30), 6, 6, 12,
      (n % 5) - 2.0, 0, GST_CLOCK_TIME_NONE
    };
    fail_unless (gst_harness_push_upstream_event (h,
            gst_cs_window_feedback_event_new (&fb)));
    GstBuffer *out = gst_harness_push_and_pull (h, rgb_buffer (grey, FW, FH, n));
    GstCsWindow w;
    fail_unless (out && gst_cs_buffer_get_window (out, &w), "frame %u: no window", n);
    fail_unless (w.rect.x >= 0 && w.rect.y >= 0 && w.rect.width > 0 && w.rect.height > 0
        && w.rect.x + w.rect.width <= FW && w.rect.y + w.rect.height <= FH,
        "frame %u: window %d,%d %dx%d", n, w.rect.x, w.rect.y, w.rect.width,
        w.rect.height);
    gst_buffer_unref (out);
  }
  stress_stop (&s, h->element, window_props);
  /* settled: after feedback on a target at (200, 150) the window holds it */
  g_object_set (h->element, "max-width", 0, "max-height", 0, "tolerance", 8.0, NULL);
  gboolean holds = FALSE;
  for (guint k = 0; k < 20; k++, n++) {
    GstCsWindowFeedback fb = { FALSE, 200, 150, 8, 8, 16, 0, 0, GST_CLOCK_TIME_NONE };
    fail_unless (gst_harness_push_upstream_event (h,
            gst_cs_window_feedback_event_new (&fb)));
    GstBuffer *out = gst_harness_push_and_pull (h, rgb_buffer (grey, FW, FH, n));
    GstCsWindow w;
    fail_unless (gst_cs_buffer_get_window (out, &w));
    holds = !w.fallback && w.rect.x <= 200 - 8 && w.rect.y <= 150 - 8 &&
        w.rect.x + w.rect.width >= 200 + 8 && w.rect.y + w.rect.height >= 150 + 8 &&
        w.rect.width < FW;
    gst_buffer_unref (out);
  }
  fail_unless (holds, "the window does not hold the target after the stress");
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR), 0);
  g_free (grey);
  gst_harness_teardown (h);
  drop_bus (bus);
}
GST_END_TEST;

/* ---- targetservo -------------------------------------------------------------------- */

#define MATRIX_A "800,0,319.5;0,800,239.5;0,0,1"
#define MATRIX_B "700,0,320;0,700,240;0,0,1"

static const StressProp servo_props[] = {
  {"camera-matrix", MATRIX_A, MATRIX_B},
  {"command", "vel", "abs"},
  {"cx", "-1", "320"},
  {"cy", "-1", "240"},
  {"distance-tau", "0", "0.5"},
  {"fx", "0", "800"},
  {"fy", "0", "800"},
  {"hfov", "50", "60"},
  {"init-frames", "10", "45"},
  {"ki", "2", "6"},
  {"kp", "2", "5"},
  {"lms-mu", "0.2", "0.8"},
  {"lost-frames", "5", "15"},
  {"max-pan-rate", "30", "90"},
  {"max-tilt-rate", "30", "90"},
  {"message-interval", "0", "2"},
  {"mode", "pan-tilt", "static"},
  {"pan-max", "90", "170"},
  {"pan-min", "-170", "-90"},
  {"s-poles", "-5,3;-5,-3", "-4,0;-6,0"},
  {"target-diameter", "0.2", "0.3"},
  {"tilt-max", "30", "60"},
  {"tilt-min", "-60", "-30"},
  {"wn", "5", "9"},
  {"zeta", "0.7", "1"},
};

static GstBuffer *
frame_with_target (guint64 k, double cx, double cy, gboolean lost)
{
  const cs_target t = lost ? cs_target_lost () : target_at (cx, cy, 10);
  GstBuffer *b = gst_buffer_new_allocate (NULL, 64, NULL);
  GST_BUFFER_PTS (b) = k * GST_SECOND / 30;
  GST_BUFFER_DURATION (b) = GST_SECOND / 30;
  gst_cs_buffer_add_target_meta (b, &t);
  return b;
}

/* Drains the control pad; checks every command; returns how many there were and the
 * last one in *last. */
static guint
drain_commands (GstHarness * hc, cs_ptcmd * last)
{
  guint n = 0;
  GstBuffer *b;
  while ((b = gst_harness_try_pull (hc))) {
    GstMapInfo map;
    cs_ptcmd c;
    fail_unless (gst_buffer_map (b, &map, GST_MAP_READ));
    fail_unless_equals_int (cs_ptcmd_parse ((const char *) map.data, map.size, &c), CS_OK);
    gst_buffer_unmap (b, &map);
    gst_buffer_unref (b);
    fail_unless (isfinite (c.pan) && isfinite (c.tilt) && isfinite (c.pan_rate) &&
        isfinite (c.tilt_rate), "non-finite command");
    /* the widest limits stressed: rates 90 deg/s, pan ±170, tilt ±60 */
    fail_unless (fabs (c.pan_rate) <= 90 + 1e-9 && fabs (c.tilt_rate) <= 90 + 1e-9,
        "rates %f, %f", c.pan_rate, c.tilt_rate);
    if (c.mode == CS_PTCMD_ABS)
      fail_unless (fabs (c.pan) <= 170 + 1e-9 && fabs (c.tilt) <= 60 + 1e-9,
          "position %f, %f", c.pan, c.tilt);
    *last = c;
    n++;
  }
  return n;
}

/* Pulls (waits for) the command of the frame with this pts, dropping older ones: the
 * control pad's task may still hold commands of the stress when the check starts
 * (under load they arrive after any drain), and taking those for this frame's would
 * test the wrong frames. */
static void
pull_command_for (GstHarness * hc, GstClockTime pts, cs_ptcmd * c)
{
  for (guint i = 0; i < 100000; i++) {
    GstBuffer *b = gst_harness_pull (hc);
    fail_unless (b != NULL, "no command for the frame at %" GST_TIME_FORMAT,
        GST_TIME_ARGS (pts));
    const GstClockTime bp = GST_BUFFER_PTS (b);
    if (bp == pts) {
      GstMapInfo map;
      fail_unless (gst_buffer_map (b, &map, GST_MAP_READ));
      fail_unless_equals_int (cs_ptcmd_parse ((const char *) map.data, map.size, c), CS_OK);
      gst_buffer_unmap (b, &map);
      gst_buffer_unref (b);
      return;
    }
    fail_unless (!GST_CLOCK_TIME_IS_VALID (bp) || bp < pts,
        "command at %" GST_TIME_FORMAT " after the frame at %" GST_TIME_FORMAT,
        GST_TIME_ARGS (bp), GST_TIME_ARGS (pts));
    gst_buffer_unref (b);
  }
  fail ("the command of the frame at %" GST_TIME_FORMAT " never came", GST_TIME_ARGS (pts));
}

GST_START_TEST (test_targetservo)
{
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  fail_unless (e != NULL);
  /* the rate limits within the widest stressed (drain_commands' check) from the
   * first frame: with the defaults (120 deg/s) a command=abs frame before the
   * stress first set them carried 120 deg/s */
  g_object_set (e, "camera-matrix", MATRIX_A, "max-pan-rate", 90.0, "max-tilt-rate", 90.0,
      NULL);
  GstBus *bus = attach_bus (e);
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  GstHarness *hc = gst_harness_new_with_element (h->element, NULL, "control");
  gst_harness_set_src_caps_str (h, "video/x-raw,format=RGB,width=640,height=480,"
      "framerate=30/1");
  gst_harness_play (hc);
  Stress s;
  stress_start (&s, h, servo_props, G_N_ELEMENTS (servo_props));
  guint n = 0, commands = 0;
  cs_ptcmd c;
  for (gint64 t0 = g_get_monotonic_time (); keep_going (t0, n); n++) {
    /* the target wanders, and is lost now and then */
    double cx = 320 + 250 * sin (n * 0.05), cy = 240 + 150 * cos (n * 0.07);
    fail_unless_equals_int (gst_harness_push (h, frame_with_target (n, cx, cy,
                n % 23 > 19)), GST_FLOW_OK);
    GstBuffer *out = gst_harness_pull (h);
    fail_unless (out != NULL);
    gst_buffer_unref (out);
    commands += drain_commands (hc, &c);
  }
  stress_stop (&s, h->element, servo_props);
  GST_INFO ("targetservo: %u frames, %u commands under stress", n, commands);
  fail_unless (commands > 0);
  /* settled: after a loss longer than lost-frames the servo is back in its PI phase
   * (init-frames >= 10), where a target far right makes the head pan right */
  g_object_set (h->element, "mode", 0, "command", 0, "lost-frames", 5, "init-frames", 45,
      NULL);
  /* commands leave from the control pad's own task, which may still hold some of the
   * stress: each frame's command is found by its pts */
  for (guint k = 0; k < 8; k++, n++) {
    gst_harness_push (h, frame_with_target (n, 0, 0, TRUE));
    gst_buffer_unref (gst_harness_pull (h));
    pull_command_for (hc, n * GST_SECOND / 30, &c);
  }
  guint right = 0;
  for (guint k = 0; k < 10; k++, n++) {
    gst_harness_push (h, frame_with_target (n, 600, 240, FALSE));
    gst_buffer_unref (gst_harness_pull (h));
    pull_command_for (hc, n * GST_SECOND / 30, &c);
    GST_INFO ("after the stress: mode %d pan %.2f rate %.2f", c.mode, c.pan, c.pan_rate);
    if (k >= 5)
      right += c.mode == CS_PTCMD_VEL && c.pan_rate > 0;
  }
  fail_unless_equals_int (right, 5);
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR), 0);
  gst_harness_teardown (hc);
  gst_harness_teardown (h);
  drop_bus (bus);
}
GST_END_TEST;

/* ---- pantiltsink -------------------------------------------------------------------- */

static const StressProp sink_props[] = {
  {"fault-is-error", "true", "false"},
  {"max-pan-rate", "30", "60"},
  {"max-tilt-rate", "30", "60"},
  {"pan-max", "25", "40"},
  {"pan-min", "-40", "-25"},
  {"query-rate", "5", "30"},
  {"reconnect-max", "200", "2000"},
  {"reply-timeout", "2000", "3000"},
  {"tilt-max", "20", "30"},
  {"tilt-min", "-30", "-20"},
  {"timeout", "200", "500"},
  {"update-rate", "10", "50"},
};

static cs_head_pose
pose_of (cs_ptz_serve * sv, cs_head * head)
{
  cs_ptz_serve_lock (sv);
  cs_head_pose p = cs_head_get_pose (head);
  cs_ptz_serve_unlock (sv);
  return p;
}

GST_START_TEST (test_pantiltsink)
{
  /* the loopback head: a simulated head behind a Pelco-D server on a free TCP port */
  cs_head_config hcfg;
  cs_head_config_default (&hcfg);
  hcfg.pan.min_angle = hcfg.tilt.min_angle = -90;
  hcfg.pan.max_angle = hcfg.tilt.max_angle = 90;
  hcfg.pan.max_rate = hcfg.tilt.max_rate = 200;
  hcfg.pan.max_accel = hcfg.tilt.max_accel = 2000;
  cs_head *head;
  fail_unless_equals_int (cs_head_create (&hcfg, &head), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &pc);
  pc.pan_max_rate = pc.tilt_max_rate = 60.0;
  cs_ptz_server *srv;
  fail_unless_equals_int (cs_ptz_server_create (&pc, head, &srv), CS_OK);
  cs_ptz_serve_config sc = {.transport = CS_PTZ_SERVE_TCP,.port = 0,.step_head = TRUE };
  cs_ptz_serve *sv;
  fail_unless_equals_int (cs_ptz_serve_create (&sc, srv, &sv), CS_OK);
  fail_unless_equals_int (cs_ptz_serve_start (sv), CS_OK);

  GstElement *e = gst_element_factory_make ("pantiltsink", NULL);
  fail_unless (e != NULL);
  gchar *dev = g_strdup_printf ("tcp://127.0.0.1:%d", cs_ptz_serve_port (sv));
  g_object_set (e, "device", dev, NULL);
  g_free (dev);
  gst_util_set_object_arg (G_OBJECT (e), "protocol", "pelco-d");
  GstBus *bus = attach_bus (e);
  GstHarness *h = gst_harness_new_with_element (e, "sink", NULL);
  gst_object_unref (e);
  gst_harness_set_src_caps_str (h, GST_CS_PAN_TILT_CAPS);
  gst_harness_play (h);
  Stress s;
  stress_start (&s, h, sink_props, G_N_ELEMENTS (sink_props));
  guint n = 0;
  for (gint64 t0 = g_get_monotonic_time (); keep_going (t0, n); n++) {
    double pan = 80 * sin (n * 0.1), tilt = 50 * cos (n * 0.13);
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (n, n % 3 ? CS_PTCMD_ABS :
                CS_PTCMD_VEL, pan, tilt, pan, tilt)), GST_FLOW_OK);
    g_usleep (5000);
    /* the soft limits hold whichever of the stressed values is in force (the head
     * may still be decelerating into the widest limit) */
    cs_head_pose p = pose_of (sv, head);
    fail_unless (fabs (p.pan) <= 40 + 2 && fabs (p.tilt) <= 30 + 2,
        "head at %.2f, %.2f under limits of at most 40, 30", p.pan, p.tilt);
  }
  stress_stop (&s, h->element, sink_props);
  /* settled: pan-max 25 stops a command to 70 at 25 */
  g_object_set (h->element, "pan-max", 25.0, "pan-min", -25.0, "tilt-max", 20.0,
      "tilt-min", -20.0, "max-pan-rate", 60.0, NULL);
  gst_harness_push (h, cmd_buffer (n + 1, CS_PTCMD_ABS, 70, 0, 0, 0));
  gboolean there = FALSE;
  for (gint64 end = g_get_monotonic_time () + 8 * G_USEC_PER_SEC;
      !there && g_get_monotonic_time () < end;) {
    cs_head_pose p = pose_of (sv, head);
    there = fabs (p.pan - 25) < 0.2 && fabs (p.tilt) < 0.2;
    g_usleep (20000);
  }
  fail_unless (there, "head at %.2f, %.2f, not at the soft limit 25, 0",
      pose_of (sv, head).pan, pose_of (sv, head).tilt);
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR), 0);
  gst_harness_teardown (h);
  drop_bus (bus);
  cs_ptz_serve_destroy (sv);
  cs_ptz_server_destroy (srv);
  cs_head_destroy (head);
}
GST_END_TEST;

/* ---- pantiltsimsrc ------------------------------------------------------------------ */

static const StressProp sim_props[] = {
  {"ambient", "D65", "A"},
  {"distractors", "0", "4"},
  {"event-time", "0.2", "5"},
  {"hfov", "50", "60"},
  {"lamp", "FL2", "D50"},
  {"lighting", "steady", "lights-off"},
  {"noise", "0", "1"},
  {"off-ambient", "0.3", "1"},
  {"off-duration", "0", "0.5"},
  {"scenario", "static", "pass-by"},
  {"seed", "1", "99"},
  {"target-diameter", "0.15", "0.25"},
  {"target-reflectance", "cc:red", "cc:orange"},
  {"window", "D50", "D65"},
  {"window-intensity", "0", "0.8"},
};

static const GstStructure *
ground_truth (GstBuffer * b)
{
  gpointer state = NULL;
  GstMeta *m;
  while ((m = gst_buffer_iterate_meta_filtered (b, &state,
              GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) m;
    if (roi->roi_type == g_quark_from_string ("ground-truth"))
      return gst_video_region_of_interest_meta_get_param (roi, "colorservo/ground-truth");
  }
  return NULL;
}

/* pantiltsimsrc pushes from its own thread into the harness's unbounded queue: a
 * failed assertion (Check without fork longjmps out of the test) must not leave it
 * running, or the process fills its memory and never ends (valgrind: killed after
 * 22 min). The checked teardown stops the writers and the source. */
static GstHarness *sim_harness;
static GstBus *sim_bus;

static void
sim_teardown (void)
{
  stress_abort ();
  g_clear_pointer (&sim_harness, gst_harness_teardown);
  if (sim_bus)
    drop_bus (sim_bus);
  sim_bus = NULL;
}

GST_START_TEST (test_pantiltsimsrc)
{
  GstHarness *h = sim_harness = gst_harness_new ("pantiltsimsrc");
  GstBus *bus = sim_bus = attach_bus (h->element);
  g_object_set (h->element, "is-live", FALSE, "width", 160, "height", 120,
      "protocol", -1 /* none */ , NULL);
  gst_harness_set_sink_caps_str (h, "video/x-raw,format=RGB");
  gst_harness_play (h);
  Stress s;
  stress_start (&s, h, sim_props, G_N_ELEMENTS (sim_props));
  guint n = 0;
  for (gint64 t0 = g_get_monotonic_time (); keep_going (t0, n); n++) {
    GstBuffer *b = gst_harness_pull (h);
    fail_unless (b != NULL);
    fail_unless_equals_int (gst_buffer_get_size (b), 160 * 120 * 3);
    const GstStructure *gt = ground_truth (b);
    gdouble x = NAN, z = NAN;
    fail_unless (gt && gst_structure_get_double (gt, "x", &x) &&
        gst_structure_get_double (gt, "z", &z), "frame %u: no ground truth", n);
    fail_unless (isfinite (x) && isfinite (z) && z > 0, "x %f z %f", x, z);
    gst_buffer_unref (b);
  }
  stress_stop (&s, h->element, sim_props);
  /* settled: a static ball 3 m in front of the camera, within a few frames. Those
   * already queued in the harness were rendered before: the source runs ahead of this
   * thread, under memcheck by more than 40 frames, so they are dropped first. */
  g_object_set (h->element, "scenario", 0 /* static */ , NULL);
  for (guint q = gst_harness_buffers_in_queue (h); q > 0; q--)
    gst_buffer_unref (gst_harness_pull (h));
  gboolean settled = FALSE;
  for (guint k = 0; k < 40 && !settled; k++) {
    GstBuffer *b = gst_harness_pull (h);
    const GstStructure *gt = ground_truth (b);
    gdouble x = NAN, z = NAN;
    fail_unless (gt && gst_structure_get_double (gt, "x", &x) &&
        gst_structure_get_double (gt, "z", &z));
    settled = fabs (x) < 1e-9 && fabs (z - 3.0) < 1e-9;
    gst_buffer_unref (b);
  }
  fail_unless (settled, "scenario=static not applied after the stress");
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR), 0);
  sim_teardown ();
}
GST_END_TEST;

static Suite *
stress_suite (void)
{
  Suite *s = suite_create ("stress");
  TCase *tc = tcase_create ("properties-while-playing");
  tcase_add_test (tc, test_colorclassify);
  tcase_add_test (tc, test_windowcrop);
  tcase_add_test (tc, test_targetservo);
  tcase_add_test (tc, test_pantiltsink);
  suite_add_tcase (s, tc);
  TCase *sim = tcase_create ("source-while-playing");
  tcase_add_checked_fixture (sim, NULL, sim_teardown);
  tcase_add_test (sim, test_pantiltsimsrc);
  suite_add_tcase (s, sim);
  return s;
}

int
main (int argc, char **argv)
{
  gst_check_init (&argc, &argv);
  return gst_check_run_suite (stress_suite (), "stress", __FILE__);
}
