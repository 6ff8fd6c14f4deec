/* elements/targetservo: GstHarness tests of the servo element — commands on the
 * control pad close the loop around the simulated head, head-pose feedback, window
 * feedback, telemetry, static mode, properties while PLAYING, state changes. */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <glib/gstdio.h>
#include <unistd.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gstcsmeta.h"
#include "elemgst.c"
#include "colorservo/camera.h"
#include "colorservo/plant.h"
#include "colorservo/ptcmd.h"
#include "colorservo/ptzserver.h"

#define T_NS (GST_SECOND / 30)
#define CAPS "video/x-raw,format=RGB,width=640,height=480,framerate=30/1"
#define MATRIX "800,0,319.5;0,800,239.5;0,0,1"

typedef struct {
  GstHarness *h;      /* video sink/src */
  GstHarness *hc;     /* control pad */
  GstBus *bus;
} fixture;

/* props: space-separated key=value pairs (values without spaces) */
static void
set_props (GstElement * e, const gchar * props)
{
  gchar **kv = g_strsplit (props ? props : "", " ", -1);
  for (gchar ** p = kv; *p; p++) {
    gchar *eq = strchr (*p, '=');
    if (!eq)
      continue;
    *eq = '\0';
    gst_util_set_object_arg (G_OBJECT (e), *p, eq + 1);
  }
  g_strfreev (kv);
}

static void
fixture_setup (fixture * f, const gchar * props)
{
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  fail_unless (e != NULL);
  g_object_set (e, "camera-matrix", MATRIX, NULL);
  set_props (e, props);
  f->h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  f->hc = gst_harness_new_with_element (f->h->element, NULL, "control");
  f->bus = gst_bus_new ();
  gst_element_set_bus (f->h->element, f->bus);
  gst_harness_set_src_caps_str (f->h, CAPS);
  gst_harness_play (f->hc);
}

static void
fixture_teardown (fixture * f)
{
  gst_harness_teardown (f->hc);
  gst_harness_teardown (f->h);
  gst_bus_set_flushing (f->bus, TRUE);
  gst_object_unref (f->bus);
}

static GstBuffer *
frame_with_target (guint k, const cs_target * t)
{
  GstBuffer *b = gst_buffer_new_allocate (NULL, 64, NULL);
  GST_BUFFER_PTS (b) = k * T_NS;
  GST_BUFFER_DURATION (b) = T_NS;
  gst_cs_buffer_add_target_meta (b, t);
  return b;
}


static cs_ptcmd
pull_command (GstHarness * hc)
{
  GstBuffer *b = gst_harness_pull (hc);
  fail_unless (b != NULL);
  GstMapInfo map;
  fail_unless (gst_buffer_map (b, &map, GST_MAP_READ));
  cs_ptcmd c;
  fail_unless_equals_int (cs_ptcmd_parse ((const char *) map.data, map.size, &c), CS_OK);
  fail_unless (map.size > 0 && map.data[map.size - 1] == '\n');
  gst_buffer_unmap (b, &map);
  gst_buffer_unref (b);
  return c;
}

static GstStructure *
pop_message (GstBus * bus)
{
  GstMessage *m;
  GstStructure *last = NULL;
  while ((m = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT))) {
    const GstStructure *s = gst_message_get_structure (m);
    if (s && gst_structure_has_name (s, "targetservo")) {
      if (last)
        gst_structure_free (last);
      last = gst_structure_copy (s);
    }
    gst_message_unref (m);
  }
  return last;
}

static gdouble
get_d (const GstStructure * s, const gchar * f)
{
  gdouble v = NAN;
  fail_unless (gst_structure_get_double (s, f, &v), "no field %s", f);
  return v;
}

/* Closed loop: plant → target meta → element → command → head. */
static double
closed_loop (fixture * f, cs_plant * pl, const cs_camera * cam, int frames,
    int feedback_every, int *phase2_frames, double *rms_late)
{
  double a = 0, b = 0, se = 0;
  int ne = 0;
  *phase2_frames = 0;
  for (int k = 0; k < frames; k++) {
    cs_target m;
    cs_plant_truth tr;
    cs_plant_observe (pl, &m, &tr);
    if (feedback_every > 0 && k % feedback_every == 0) {
      GstCsHeadPose p = { tr.pose.pan, tr.pose.tilt, tr.pose.pan_rate, tr.pose.tilt_rate,
        GST_CLOCK_TIME_NONE };
      fail_unless (gst_harness_push_upstream_event (f->hc, gst_cs_head_pose_event_new (&p)));
    }
    fail_unless_equals_int (gst_harness_push (f->h, frame_with_target (k, &m)), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f->h));
    cs_ptcmd c = pull_command (f->hc);
    fail_unless_equals_int (c.seq, k);
    fail_unless_equals_int (c.mode, CS_PTCMD_VEL);
    fail_unless (fabs (c.t - k / 30.0) < 1e-5, "t %f at frame %d", c.t, k);
    cs_head_move (cs_plant_head (pl), c.pan_rate, c.tilt_rate);
    GstStructure *s = pop_message (f->bus);
    fail_unless (s != NULL);
    /* the pan axis: on a horizontal pass-by the tilt axis never moves, so it has
     * nothing to identify and rightly stays in phase 1 */
    gint phase = 0;
    gst_structure_get_int (s, "pan-phase", &phase);
    if (phase == 2)
      (*phase2_frames)++;
    if (g_getenv ("TS_DEBUG") && k % 10 == 0)
      g_printerr ("%d phase %d a1 %.3f a0 %.3f c1 %.3f c0 %.3f alpha %.3f\n", k, phase,
          get_d (s, "pan-a1"), get_d (s, "pan-a0"), get_d (s, "pan-c1"), get_d (s, "pan-c0"),
          get_d (s, "alpha"));
    gst_structure_free (s);
    cs_plant_step (pl, 1.0 / 30);
    a = tr.alpha;
    b = tr.beta;
    if (k >= frames / 2) {
      se += a * a + b * b;
      ne++;
    }
  }
  (void) cam;
  if (rms_late)
    *rms_late = ne ? sqrt (se / ne) : 0;
  return hypot (a, b);
}

/* Closed loop through pantiltsink over TCP (Pelco-D) to a simulated head of the model
 * `spec` (head.h), as colorservo-ptu-sim serves it: the head runs on the wall clock
 * in the server's thread, frames come at `fps` in real time with the target's angle
 * off the axis from the head's true pose, pantiltsink's head-pose events are handed
 * back to targetservo's control pad. The target moves at 6 deg/s from 8° right.
 * Returns the RMS |α| of the second half (deg); *worst gets the largest |α| then. */
static double
loop_through_sink (const char *spec, int fps, double seconds, double *worst)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  char err[200];
  fail_unless (cs_head_config_parse (&hc, spec, err, sizeof err) == CS_OK, "%s", err);
  cs_head *head;
  fail_unless_equals_int (cs_head_create (&hc, &head), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &pc);
  cs_ptz_server *srv;
  fail_unless_equals_int (cs_ptz_server_create (&pc, head, &srv), CS_OK);
  cs_ptz_serve_config sc = {.transport = CS_PTZ_SERVE_TCP,.port = 0,.step_head = TRUE };
  cs_ptz_serve *sv;
  fail_unless_equals_int (cs_ptz_serve_create (&sc, srv, &sv), CS_OK);
  fail_unless_equals_int (cs_ptz_serve_start (sv), CS_OK);

  fixture f;
  gchar *props = g_strdup_printf ("message-interval=0 max-pan-rate=%g max-tilt-rate=%g",
      hc.pan.max_rate, hc.tilt.max_rate);
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  g_object_set (e, "camera-matrix", MATRIX, NULL);
  set_props (e, props);
  g_free (props);
  f.h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  f.hc = gst_harness_new_with_element (f.h->element, NULL, "control");
  f.bus = gst_bus_new ();
  gst_element_set_bus (f.h->element, f.bus);
  gchar *caps = g_strdup_printf ("video/x-raw,format=RGB,width=640,height=480,"
      "framerate=%d/1", fps);
  gst_harness_set_src_caps_str (f.h, caps);
  g_free (caps);
  gst_harness_play (f.hc);

  GstElement *sink = gst_element_factory_make ("pantiltsink", NULL);
  fail_unless (sink != NULL);
  gchar *dev = g_strdup_printf ("tcp://127.0.0.1:%d", cs_ptz_serve_port (sv));
  g_object_set (sink, "device", dev, "query-rate", 30.0, "head-max-rate", hc.pan.max_rate,
      NULL);
  gst_util_set_object_arg (G_OBJECT (sink), "protocol", "pelco-d");
  g_free (dev);
  GstBus *sbus = gst_bus_new ();
  gst_element_set_bus (sink, sbus);
  GstHarness *hs = gst_harness_new_with_element (sink, "sink", NULL);
  gst_object_unref (sink);
  gst_harness_set_src_caps_str (hs, GST_CS_PAN_TILT_CAPS);

  const GstClockTime T = GST_SECOND / fps;
  const int frames = (int) (seconds * fps);
  const double fx = 800.0;
  double se = 0, w = 0;
  int ne = 0;
  const gint64 t0 = g_get_monotonic_time ();
  for (int k = 0; k < frames; k++) {
    /* real time: frame k at t0 + k·T */
    const gint64 due = t0 + (gint64) (k * (1e6 / fps));
    const gint64 now = g_get_monotonic_time ();
    if (due > now)
      g_usleep (due - now);
    cs_ptz_serve_lock (sv);
    cs_head_pose hp = cs_head_get_pose (head);
    cs_ptz_serve_unlock (sv);
    const double tk = (g_get_monotonic_time () - t0) / 1e6;
    const double az = 8.0 + 6.0 * tk, alpha = az - hp.pan, beta = 2.0 - hp.tilt;
    cs_target m = target_at (319.5 + fx * tan (alpha * M_PI / 180),
        239.5 - fx * tan (beta * M_PI / 180), 10);
    if (fabs (alpha) > 21.0 || fabs (beta) > 16.0)
      m = cs_target_lost ();
    if (k >= frames / 2) {
      se += alpha * alpha + beta * beta;
      ne++;
      w = fmax (w, hypot (alpha, beta));
    }
    /* head-pose events from the sink back to targetservo */
    GstEvent *ev;
    while ((ev = gst_harness_try_pull_upstream_event (hs)))
      fail_unless (gst_harness_push_upstream_event (f.hc, ev));
    GstBuffer *b = gst_buffer_new_allocate (NULL, 64, NULL);
    GST_BUFFER_PTS (b) = k * T;
    GST_BUFFER_DURATION (b) = T;
    gst_cs_buffer_add_target_meta (b, &m);
    fail_unless_equals_int (gst_harness_push (f.h, b), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f.h));
    GstBuffer *cmd = gst_harness_pull (f.hc);
    fail_unless (cmd != NULL);
    fail_unless_equals_int (gst_harness_push (hs, cmd), GST_FLOW_OK);
  }
  gst_harness_teardown (hs);
  gst_bus_set_flushing (sbus, TRUE);
  gst_object_unref (sbus);
  fixture_teardown (&f);
  cs_ptz_serve_destroy (sv);
  cs_ptz_server_destroy (srv);
  cs_head_destroy (head);
  *worst = w;
  return ne ? sqrt (se / ne) : 0;
}

/* Two kinds of ptu-sim head at 10 and 15 fps through pantiltsink: the Pelco-
 * table integrator (90/60 deg/s, no acceleration limit, replies quantised to 0.01°)
 * and a first-order lag head with 30 ms dead time. The target never leaves the view
 * and stays near the centre (bounds hold today on a loaded machine; goal: 2 % of the
 * width = 0.9° here). */
GST_START_TEST (test_closed_loop_through_sink)
{
  static const char *heads[2] = {
    "dynamics=integrator,pan-rate=90,tilt-rate=60,accel=off,table=pelco,quantum=0.01",
    "dynamics=first-order,tau=0.08,latency=0.03",
  };
  static const int fps[2] = { 10, 15 };
  /* under memcheck (20-50x slower) the frames no longer come in real time relative to
   * the head: one short run exercises the code, the accuracy is not measured (as
   * elements/colorclassify's light ramp) */
  const gboolean vg = g_getenv ("CS_UNDER_VALGRIND") != NULL;
  for (int i = 0; i < (vg ? 1 : 2); i++)
    for (int j = 0; j < (vg ? 1 : 2); j++) {
      double worst;
      const double rms = loop_through_sink (heads[i], fps[j], vg ? 1.0 : 3.0, &worst);
      if (vg)
        continue;
      GST_INFO ("head %d at %d fps: RMS %.3f deg, worst %.3f deg", i, fps[j], rms, worst);
      g_printerr ("through pantiltsink: head %d at %d fps: RMS %.3f deg, worst %.3f "
          "deg\n", i, fps[j], rms, worst);
      /* 2 % of the 640 px width at fx 800: 0.92° (measured 0.17–0.34° RMS) */
      fail_unless (rms < 0.92, "head %d %d fps: RMS %.3f deg", i, fps[j], rms);
      fail_unless (worst < 3.0, "head %d %d fps: worst %.3f deg", i, fps[j], worst);
    }
}
GST_END_TEST;

/* The limit-cycle guard's message: a target that jumps from one side to the other every
 * frame makes the pan command swing at the rate limit; targetservo posts
 * "targetservo-limit-cycle" (axis pan, level 1) once the guard fires. */
GST_START_TEST (test_limit_cycle_message)
{
  fixture f;
  fixture_setup (&f, "message-interval=0");
  const double dx = 800.0 * tan (8.0 * M_PI / 180);
  for (int k = 0; k < 60; k++) {
    cs_target t = target_at (319.5 + (k % 2 ? dx : -dx), 239.5, 10);
    fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (k, &t)), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f.h));
    pull_command (f.hc);
  }
  GstMessage *m;
  int found = 0;
  while ((m = gst_bus_pop_filtered (f.bus, GST_MESSAGE_ELEMENT))) {
    const GstStructure *s = gst_message_get_structure (m);
    if (s && gst_structure_has_name (s, "targetservo-limit-cycle")) {
      const gchar *axis = gst_structure_get_string (s, "axis");
      gint level = 0, events = 0;
      guint64 frame = 0;
      fail_unless (gst_structure_get_int (s, "level", &level));
      fail_unless (gst_structure_get_int (s, "events", &events));
      fail_unless (gst_structure_get_uint64 (s, "frame", &frame));
      fail_unless (gst_structure_has_field (s, "pi-scale"));
      fail_unless (gst_structure_has_field (s, "running-time"));
      if (found == 0) {
        fail_unless_equals_string (axis, "pan");
        fail_unless_equals_int (level, 1);
        fail_unless_equals_int (events, 1);
        fail_unless (frame >= 4 && frame < 40, "frame %" G_GUINT64_FORMAT, frame);
      }
      found++;
    }
    gst_message_unref (m);
  }
  fail_unless (found >= 1 && found <= 3, "%d limit-cycle messages", found);
  fixture_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_commands_center_target)
{
  fixture f;
  fixture_setup (&f, NULL);
  /* first frame: target right of and above the centre → pan right, tilt up */
  cs_target t = target_at (420, 180, 10);
  fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (0, &t)), GST_FLOW_OK);
  GstBuffer *vb = gst_harness_pull (f.h);
  /* video passes through with its meta */
  cs_target back;
  fail_unless (gst_cs_buffer_get_target (vb, &back));
  fail_unless (back.cx == 420);
  gst_buffer_unref (vb);
  cs_ptcmd c = pull_command (f.hc);
  fail_unless (c.pan_rate > 0 && c.tilt_rate > 0, "rates %f %f", c.pan_rate, c.tilt_rate);
  fixture_teardown (&f);

  /* the loop closed around the simulated head centres a static target 6° off */
  fixture_setup (&f, NULL);
  cs_plant_config pc;
  cs_plant_config_default (&pc);
  pc.traj.type = CS_TRAJ_STATIC;
  pc.traj.p0[0] = 0.32;
  pc.traj.p0[1] = -0.2;
  pc.traj.p0[2] = 3.0;
  cs_plant *pl;
  fail_unless_equals_int (cs_plant_create (&pc, &pl), CS_OK);
  cs_target m0;
  cs_plant_truth tr0;
  cs_plant_observe (pl, &m0, &tr0);
  int p2;
  const double err = closed_loop (&f, pl, &pc.camera, 60, 0, &p2, NULL);
  GST_INFO ("static target: %.2f deg off-centre at start, %.3f after 2 s", hypot (tr0.alpha,
          tr0.beta), err);
  fail_unless (hypot (tr0.alpha, tr0.beta) > 5.0);
  fail_unless (err < 0.3, "still %.3f deg off-centre", err);
  cs_plant_destroy (pl);
  fixture_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_head_pose_feedback)
{
  fixture f;
  fixture_setup (&f, NULL);
  GstCsHeadPose p = { 20.0, 0.0, 0.0, 0.0, GST_CLOCK_TIME_NONE };
  fail_unless (gst_harness_push_upstream_event (f.hc, gst_cs_head_pose_event_new (&p)));
  cs_target t = target_at (319.5 + 80, 239.5, 10);     /* α = atan(0.1) */
  fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (0, &t)), GST_FLOW_OK);
  gst_buffer_unref (gst_harness_pull (f.h));
  pull_command (f.hc);
  GstStructure *s = pop_message (f.bus);
  fail_unless (s != NULL);
  gboolean fbk = FALSE;
  fail_unless (gst_structure_get_boolean (s, "pose-feedback", &fbk) && fbk);
  fail_unless (fabs (get_d (s, "pan") - 20.0) < 1e-9);
  const double alpha = atan (0.1) * 180 / M_PI;
  fail_unless (fabs (get_d (s, "alpha") - alpha) < 1e-6);
  fail_unless (fabs (get_d (s, "azimuth") - (20.0 + alpha)) < 1e-6, "azimuth %f",
      get_d (s, "azimuth"));
  gst_structure_free (s);
  fixture_teardown (&f);

  /* with feedback every frame the servo identifies the head and reaches phase 2 on a
   * pass-by, keeping the target close to the centre */
  fixture_setup (&f, NULL);
  cs_plant_config pc;
  cs_plant_config_default (&pc);
  pc.traj.p0[0] = -1.0;
  pc.traj.p0[2] = 3.0;
  pc.traj.v[0] = 1.0;
  pc.initial_pan = atan2 (-1.0, 3.0) * 180 / M_PI;
  cs_plant *pl;
  fail_unless_equals_int (cs_plant_create (&pc, &pl), CS_OK);
  int p2;
  double rms;
  const double err = closed_loop (&f, pl, &pc.camera, 150, 1, &p2, &rms);
  GST_INFO ("pass-by with feedback: %d frames in phase 2, final error %.3f deg, RMS of "
      "the second half %.3f deg", p2, err, rms);
  fail_unless (p2 > 20, "only %d frames in phase 2", p2);
  fail_unless (err < 0.5, "final error %.3f deg", err);
  fail_unless (rms < 0.5, "RMS %.3f deg", rms);
  cs_plant_destroy (pl);
  fixture_teardown (&f);

  /* reports every 6th frame (a 5 Hz poll): the servo takes the pose estimate but,
   * with a fresh report in one frame of six, stays on the PI */
  fixture_setup (&f, NULL);
  fail_unless_equals_int (cs_plant_create (&pc, &pl), CS_OK);
  closed_loop (&f, pl, &pc.camera, 120, 6, &p2, &rms);
  fail_unless_equals_int (p2, 0);
  fail_unless (rms < 1.5, "RMS %.3f deg on the PI", rms);
  p = (GstCsHeadPose) { 33.0, 1.0, 0.0, 0.0, GST_CLOCK_TIME_NONE };
  fail_unless (gst_harness_push_upstream_event (f.hc, gst_cs_head_pose_event_new (&p)));
  cs_target tc = target_at (319.5, 239.5, 10);
  gst_harness_push (f.h, frame_with_target (120, &tc));
  gst_buffer_unref (gst_harness_pull (f.h));
  pull_command (f.hc);
  s = pop_message (f.bus);
  fail_unless (s != NULL);
  gboolean sfb = FALSE;
  fail_unless (gst_structure_get_boolean (s, "servo-feedback", &sfb));
  fail_unless (sfb);
  /* the report moved on over the time to this frame (pose.h: ≤ top speed × age) */
  fail_unless (fabs (get_d (s, "pan") - 33.0) < 0.1, "pan %f", get_d (s, "pan"));
  fail_unless (fabs (get_d (s, "azimuth") - get_d (s, "pan")) < 1e-6);
  gst_structure_free (s);
  cs_plant_destroy (pl);
  fixture_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_window_feedback)
{
  fixture f;
  fixture_setup (&f, NULL);
  GstEvent *ev;
  while ((ev = gst_harness_try_pull_upstream_event (f.h)))
    gst_event_unref (ev);
  cs_target t = target_at (420, 240, 12);
  fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (0, &t)), GST_FLOW_OK);
  gst_buffer_unref (gst_harness_pull (f.h));
  gboolean found = FALSE;
  while ((ev = gst_harness_try_pull_upstream_event (f.h))) {
    GstCsWindowFeedback fb;
    if (gst_cs_window_feedback_event_parse (ev, &fb)) {
      found = TRUE;
      fail_if (fb.lost);
      fail_unless (fb.cx == 420 && fb.cy == 240 && fb.radius == 12 && fb.sigma_x == 6);
      /* panning right moves the scene left */
      fail_unless (fb.shift_x < 0, "shift-x %f", fb.shift_x);
      fail_unless_equals_uint64 (fb.pts, 0);
    }
    gst_event_unref (ev);
  }
  fail_unless (found);
  /* lost frame: feedback says lost */
  cs_target lost = cs_target_lost ();
  gst_harness_push (f.h, frame_with_target (1, &lost));
  gst_buffer_unref (gst_harness_pull (f.h));
  found = FALSE;
  while ((ev = gst_harness_try_pull_upstream_event (f.h))) {
    GstCsWindowFeedback fb;
    if (gst_cs_window_feedback_event_parse (ev, &fb)) {
      found = TRUE;
      fail_unless (fb.lost);
    }
    gst_event_unref (ev);
  }
  fail_unless (found);
  fixture_teardown (&f);
}
GST_END_TEST;

/* Pops the element messages: counts those named "targetservo-lost" and
 * "targetservo-reacquired", *lost / *back get a copy of the last of each. */
static void
pop_faults (GstBus * bus, guint * nl, GstStructure ** lost, guint * nb,
    GstStructure ** back)
{
  GstMessage *m;
  *nl = *nb = 0;
  *lost = *back = NULL;
  while ((m = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT))) {
    const GstStructure *s = gst_message_get_structure (m);
    GstStructure **dst = NULL;
    if (s && gst_structure_has_name (s, "targetservo-lost")) {
      (*nl)++;
      dst = lost;
    } else if (s && gst_structure_has_name (s, "targetservo-reacquired")) {
      (*nb)++;
      dst = back;
    }
    if (dst) {
      if (*dst)
        gst_structure_free (*dst);
      *dst = gst_structure_copy (s);
    }
    gst_message_unref (m);
  }
}

/* The target occluded for 2 s (60 frames): "targetservo-lost" once, after lost-frames
 * frames; the head held while lost (rate 0 / setpoint unchanged); then
 * "targetservo-reacquired" with the gap. Both command modes. */
GST_START_TEST (test_lost_reacquired)
{
  for (int abs = 0; abs < 2; abs++) {
    fixture f;
    fixture_setup (&f, abs ? "lost-frames=10 command=abs message-interval=0" :
        "lost-frames=10 message-interval=0");
    const guint from = 90, gap = 60, n = 170;
    const cs_target seen = target_at (330, 250, 12);   /* off-centre: the head moves */
    const cs_target none = cs_target_lost ();
    cs_ptcmd held = { 0 };
    guint lost_msgs = 0, back_msgs = 0;
    gboolean moved_after = FALSE;
    for (guint k = 0; k < n; k++) {
      const gboolean hidden = k >= from && k < from + gap;
      fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (k,
                  hidden ? &none : &seen)), GST_FLOW_OK);
      gst_buffer_unref (gst_harness_pull (f.h));
      cs_ptcmd c = pull_command (f.hc);
      fail_unless_equals_int (c.mode, abs ? CS_PTCMD_ABS : CS_PTCMD_VEL);
      GstStructure *s, *sb;
      guint nl, nb;
      pop_faults (f.bus, &nl, &s, &nb, &sb);
      /* lost on the 10th missing frame, never before */
      if (k == from + 9) {
        fail_unless_equals_int (nl, 1);
        guint64 v = 0, fr = 0;
        fail_unless (gst_structure_get_uint64 (s, "lost-frames", &v));
        fail_unless_equals_uint64 (v, 10);
        fail_unless (gst_structure_get_uint64 (s, "frame", &fr));
        fail_unless_equals_uint64 (fr, k);
        fail_unless (gst_structure_get_uint64 (s, "timestamp", &v));
        fail_unless_equals_uint64 (v, k * T_NS);
        fail_unless (get_d (s, "alpha") > 0 && get_d (s, "beta") < 0);
        held = c;
      } else {
        fail_unless_equals_int (nl, 0);
      }
      lost_msgs += nl;
      if (s)
        gst_structure_free (s);
      if (k > from + 9 && k < from + gap) {
        /* held while lost */
        if (abs) {
          fail_unless (c.pan == held.pan && c.tilt == held.tilt,
              "frame %u: setpoint %f,%f moved from %f,%f", k, c.pan, c.tilt, held.pan,
              held.tilt);
        } else {
          fail_unless (c.pan_rate == 0 && c.tilt_rate == 0, "frame %u: rate %f,%f", k,
              c.pan_rate, c.tilt_rate);
        }
      }
      if (k < from && !abs)
        fail_unless (c.pan_rate > 0 && c.tilt_rate < 0, "frame %u: no motion", k);
      s = sb;
      if (k == from + gap) {
        fail_unless_equals_int (nb, 1);
        guint64 v = 0;
        fail_unless (gst_structure_get_uint64 (s, "gap-frames", &v));
        fail_unless_equals_uint64 (v, gap);
        fail_unless (gst_structure_get_uint64 (s, "gap", &v));
        fail_unless_equals_uint64 (v, gap * T_NS);
        fail_unless (gst_structure_get_uint64 (s, "frame", &v));
        fail_unless_equals_uint64 (v, k);
      } else {
        fail_unless_equals_int (nb, 0);
      }
      back_msgs += nb;
      if (s)
        gst_structure_free (s);
      if (k >= from + gap && (abs ? c.pan != held.pan : c.pan_rate != 0))
        moved_after = TRUE;
    }
    fail_unless_equals_int (lost_msgs, 1);
    fail_unless_equals_int (back_msgs, 1);
    fail_unless (moved_after, "the servo did not resume after the target came back");
    fixture_teardown (&f);
  }
}
GST_END_TEST;

GST_START_TEST (test_telemetry)
{
  gchar *path = g_build_filename (g_get_tmp_dir (), "targetservo-telemetry-XXXXXX.csv", NULL);
  gint fd = g_mkstemp (path);
  fail_unless (fd >= 0);
  close (fd);
  gchar *props = g_strdup_printf ("telemetry=%s", path);
  fixture f;
  fixture_setup (&f, props);
  const int n = 25;
  for (int k = 0; k < n; k++) {
    cs_target t = k == 10 ? cs_target_lost () : target_at (330 + k, 240, 10);
    fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (k, &t)), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f.h));
  }
  fixture_teardown (&f);
  gchar *text = NULL;
  fail_unless (g_file_get_contents (path, &text, NULL, NULL));
  gchar **lines = g_strsplit (text, "\n", -1);
  const guint nl = g_strv_length (lines);
  fail_unless_equals_int (nl, n + 2);          /* header, n rows, empty tail */
  fail_unless_equals_string (lines[nl - 1], "");
  const char *want[] = { "pts", "target_x", "target_y", "radius", "alpha", "beta", "pan",
    "tilt", "pan_cmd", "tilt_cmd", "command", "phase", "azimuth", "elevation", "distance",
    "x", "y", "z", "lost", "pan_phase", "tilt_phase", "pan_delay", "tilt_delay",
    "pan_delay_conf", "tilt_delay_conf", "pan_pi_scale", "tilt_pi_scale",
    "pan_fallbacks", "tilt_fallbacks", "pan_ramp_gain", "tilt_ramp_gain",
    "pan_model_delay", "tilt_model_delay" };
  gchar **head = g_strsplit (lines[0], ",", -1);
  fail_unless_equals_int (g_strv_length (head), G_N_ELEMENTS (want));
  for (guint i = 0; i < G_N_ELEMENTS (want); i++)
    fail_unless_equals_string (head[i], want[i]);
  g_strfreev (head);
  for (int k = 0; k < n; k++) {
    gchar **v = g_strsplit (lines[k + 1], ",", -1);
    fail_unless_equals_int (g_strv_length (v), G_N_ELEMENTS (want));
    fail_unless (fabs (g_ascii_strtod (v[0], NULL) - k / 30.0) < 1e-5);
    fail_unless_equals_string (v[10], "vel");
    fail_unless_equals_string (v[18], k == 10 ? "1" : "0");
    if (k != 10)
      fail_unless (fabs (g_ascii_strtod (v[1], NULL) - (330 + k)) < 1e-3);
    /* distance f·D/(2r) = 800·0.2/20 = 8 m */
    if (k < 10)
      fail_unless (fabs (g_ascii_strtod (v[14], NULL) - 8.0) < 0.01, "distance %s", v[14]);
    /* loop-delay columns: the nominal 1-frame delay until a confident estimate (25
     * frames are fewer than the estimator's window/3 = 30), full PI gains, no
     * fall-back yet, confidence in [0, 1] */
    fail_unless (fabs (g_ascii_strtod (v[21], NULL) - 1.0) < 1e-9, "pan_delay %s", v[21]);
    fail_unless (fabs (g_ascii_strtod (v[22], NULL) - 1.0) < 1e-9, "tilt_delay %s", v[22]);
    for (int c = 23; c <= 24; c++) {
      const double conf = g_ascii_strtod (v[c], NULL);
      fail_unless (conf >= 0 && conf <= 1, "confidence %s", v[c]);
    }
    fail_unless (fabs (g_ascii_strtod (v[25], NULL) - 1.0) < 1e-9, "pan_pi_scale %s", v[25]);
    fail_unless (fabs (g_ascii_strtod (v[26], NULL) - 1.0) < 1e-9, "tilt_pi_scale %s", v[26]);
    fail_unless_equals_string (v[27], "0");
    fail_unless_equals_string (v[28], "0");
    fail_unless (isfinite (g_ascii_strtod (v[29], NULL)) && isfinite (g_ascii_strtod (v[30],
                NULL)));
    /* the model's dead time: the paper's one frame at the nominal delay */
    fail_unless_equals_string (v[31], "1");
    fail_unless_equals_string (v[32], "1");
    g_strfreev (v);
  }
  g_strfreev (lines);
  g_free (text);
  g_unlink (path);
  g_free (path);
  g_free (props);
}
GST_END_TEST;

GST_START_TEST (test_static_mode)
{
  fixture f;
  fixture_setup (&f, "mode=static target-diameter=0.2");
  const double R = 0.1, d = 7.0, r = 800 * R / d;   /* 11.43 px at 7 m */
  double dist = 0;
  for (int k = 0; k < 30; k++) {
    cs_target t = target_at (300 + k, 250, r);
    fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (k, &t)), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f.h));
    GstStructure *s = pop_message (f.bus);
    fail_unless (s != NULL);
    gint phase = -1;
    gst_structure_get_int (s, "phase", &phase);
    fail_unless_equals_int (phase, 0);
    fail_unless (get_d (s, "pan-cmd") == 0.0);
    dist = get_d (s, "distance");
    gst_structure_free (s);
    GstEvent *ev;
    while ((ev = gst_harness_try_pull_upstream_event (f.h))) {
      GstCsWindowFeedback fb;
      if (gst_cs_window_feedback_event_parse (ev, &fb))
        fail_unless (fb.shift_x == 0 && fb.shift_y == 0);
      gst_event_unref (ev);
    }
  }
  fail_unless (fabs (dist - d) / d < 0.02, "distance %f", dist);
  /* no commands on the control pad */
  g_usleep (20000);
  fail_unless_equals_int (gst_harness_buffers_received (f.hc), 0);
  fixture_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_properties_playing)
{
  fixture f;
  fixture_setup (&f, NULL);
  cs_target t = target_at (600, 240, 10);         /* far right: wants a fast pan */
  for (int k = 0; k < 5; k++) {
    gst_harness_push (f.h, frame_with_target (k, &t));
    gst_buffer_unref (gst_harness_pull (f.h));
    pull_command (f.hc);
  }
  g_object_set (f.h->element, "max-pan-rate", 5.0, NULL);
  for (int k = 5; k < 10; k++) {
    gst_harness_push (f.h, frame_with_target (k, &t));
    gst_buffer_unref (gst_harness_pull (f.h));
    cs_ptcmd c = pull_command (f.hc);
    fail_unless (fabs (c.pan_rate) <= 5.0 + 1e-9, "pan rate %f", c.pan_rate);
    fail_unless (c.pan_rate > 0);
  }
  g_object_set (f.h->element, "command", 1 /* abs */ , NULL);
  gst_harness_push (f.h, frame_with_target (10, &t));
  gst_buffer_unref (gst_harness_pull (f.h));
  cs_ptcmd c = pull_command (f.hc);
  fail_unless_equals_int (c.mode, CS_PTCMD_ABS);
  fail_unless (c.pan > 0 && c.pan_rate == 5.0);
  /* a new target size applies while playing */
  g_object_set (f.h->element, "target-diameter", 0.3, NULL);
  /* hammer a few properties from other threads while streaming */
  GValue v = G_VALUE_INIT;
  g_value_init (&v, G_TYPE_DOUBLE);
  g_value_set_double (&v, 2.0);
  GstHarnessThread *th = gst_harness_stress_property_start_full (f.h, "kp", &v, 100);
  GValue v2 = G_VALUE_INIT;
  g_value_init (&v2, G_TYPE_DOUBLE);
  g_value_set_double (&v2, 0.3);
  GstHarnessThread *th2 = gst_harness_stress_property_start_full (f.h, "target-diameter",
      &v2, 100);
  for (int k = 11; k < 60; k++) {
    fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (k, &t)), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f.h));
    pull_command (f.hc);
  }
  gst_harness_stress_thread_stop (th);
  gst_harness_stress_thread_stop (th2);
  g_value_unset (&v);
  g_value_unset (&v2);
  /* the new diameter is in use: 800·0.3/20 = 12 m */
  GstStructure *s = pop_message (f.bus);
  fail_unless (s != NULL);
  fail_unless (fabs (get_d (s, "distance") - 12.0) < 0.1, "distance %f",
      get_d (s, "distance"));
  gst_structure_free (s);
  /* an invalid setting while playing keeps the previous ones (warning, no error) */
  g_object_set (f.h->element, "s-poles", "nonsense", NULL);
  fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (60, &t)), GST_FLOW_OK);
  gst_buffer_unref (gst_harness_pull (f.h));
  pull_command (f.hc);
  g_object_set (f.h->element, "s-poles", "-5,3;-5,-3", NULL);
  fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (61, &t)), GST_FLOW_OK);
  gst_buffer_unref (gst_harness_pull (f.h));
  pull_command (f.hc);
  fixture_teardown (&f);
}
GST_END_TEST;

GST_START_TEST (test_bad_settings)
{
  /* an unusable camera matrix before streaming is an error, not a crash */
  GstHarness *h = gst_harness_new_with_padnames ("targetservo", "sink", "src");
  g_object_set (h->element, "camera-matrix", "1 2 3", NULL);
  gst_harness_set_src_caps_str (h, CAPS);
  cs_target t = target_at (320, 240, 10);
  fail_unless_equals_int (gst_harness_push (h, frame_with_target (0, &t)), GST_FLOW_ERROR);
  gst_harness_teardown (h);
  /* an unwritable telemetry path fails the state change */
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  g_object_set (e, "telemetry", "/nonexistent-dir/x/telemetry.csv", NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_object_unref (e);
}
GST_END_TEST;

GST_START_TEST (test_state_changes)
{
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  fail_unless (e != NULL);
  const GstState seq[] = { GST_STATE_READY, GST_STATE_PAUSED, GST_STATE_PLAYING,
    GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_NULL, GST_STATE_PLAYING, GST_STATE_NULL };
  for (int r = 0; r < 3; r++)
    for (guint i = 0; i < G_N_ELEMENTS (seq); i++)
      fail_unless (gst_element_set_state (e, seq[i]) != GST_STATE_CHANGE_FAILURE);
  gst_object_unref (e);
  /* and with data flowing between restarts */
  fixture f;
  fixture_setup (&f, NULL);
  for (int r = 0; r < 3; r++) {
    cs_target t = target_at (350, 200, 10);
    fail_unless_equals_int (gst_harness_push (f.h, frame_with_target (0, &t)), GST_FLOW_OK);
    gst_buffer_unref (gst_harness_pull (f.h));
    cs_ptcmd c = pull_command (f.hc);
    fail_unless_equals_int (c.seq, 0);          /* restarted from scratch */
    fail_unless (gst_element_set_state (f.h->element, GST_STATE_READY) ==
        GST_STATE_CHANGE_SUCCESS);
    gst_harness_play (f.h);
    gst_harness_play (f.hc);
    gst_harness_set_src_caps_str (f.h, CAPS);
  }
  fixture_teardown (&f);
}
GST_END_TEST;

static Suite *
targetservo_suite (void)
{
  Suite *s = suite_create ("targetservo");
  TCase *tc = tcase_create ("general");
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_commands_center_target);
  tcase_add_test (tc, test_head_pose_feedback);
  tcase_add_test (tc, test_closed_loop_through_sink);
  tcase_add_test (tc, test_limit_cycle_message);
  tcase_add_test (tc, test_window_feedback);
  tcase_add_test (tc, test_lost_reacquired);
  tcase_add_test (tc, test_telemetry);
  tcase_add_test (tc, test_static_mode);
  tcase_add_test (tc, test_properties_playing);
  tcase_add_test (tc, test_bad_settings);
  tcase_add_test (tc, test_state_changes);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (targetservo);
