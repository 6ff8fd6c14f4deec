/* bench/servo: targetservo element-to-command latency.
 *
 * A buffer carrying a "target" ROI meta is pushed into targetservo's sink pad; the
 * time until its command line arrives downstream of the control pad (which has its
 * own streaming thread) is the latency. One buffer in flight at a time, N buffers;
 * prints median, p99 and max, the synchronous part (push call → return), and the
 * library-only cost of the same work as a baseline measured in the same run.
 * Usage: bench_servo [N] (default 5000). */
#include <gst/gst.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gstcsmeta.h"
#include "colorservo/camera.h"
#include "colorservo/locate.h"
#include "colorservo/plant.h"
#include "colorservo/ptcmd.h"
#include "colorservo/servo.h"

static GMutex lock;
static GCond cond;
static guint64 arrived_ns;
static gint64 arrived_seq = -1;

static guint64
now_ns (void)
{
  struct timespec ts;
  clock_gettime (CLOCK_MONOTONIC, &ts);
  return (guint64) ts.tv_sec * 1000000000ull + (guint64) ts.tv_nsec;
}

static GstFlowReturn
control_chain (GstPad * pad, GstObject * parent, GstBuffer * buf)
{
  const guint64 t = now_ns ();
  g_mutex_lock (&lock);
  arrived_ns = t;
  arrived_seq = (gint64) GST_BUFFER_OFFSET (buf);
  g_cond_signal (&cond);
  g_mutex_unlock (&lock);
  gst_buffer_unref (buf);
  return GST_FLOW_OK;
}

static GstFlowReturn
video_chain (GstPad * pad, GstObject * parent, GstBuffer * buf)
{
  gst_buffer_unref (buf);
  return GST_FLOW_OK;
}

static gboolean
sink_event (GstPad * pad, GstObject * parent, GstEvent * ev)
{
  gst_event_unref (ev);
  return TRUE;
}

static int
cmp_u64 (const void *a, const void *b)
{
  const guint64 x = *(const guint64 *) a, y = *(const guint64 *) b;
  return x < y ? -1 : x > y;
}

static void
report (const char *what, guint64 * v, int n)
{
  qsort (v, n, sizeof *v, cmp_u64);
  printf ("%-36s median %8.1f us   p99 %8.1f us   max %8.1f us\n", what,
      v[n / 2] / 1e3, v[(int) (0.99 * (n - 1))] / 1e3, v[n - 1] / 1e3);
}

int
main (int argc, char **argv)
{
  const int n = argc > 1 ? atoi (argv[1]) : 5000;
  if (n < 10) {
    fprintf (stderr, "usage: %s [N >= 10]\n", argv[0]);
    return 2;
  }
  gst_init (&argc, &argv);
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  if (!e) {
    fprintf (stderr, "targetservo not found (GST_PLUGIN_PATH_1_0?)\n");
    return 1;
  }
  g_object_set (e, "message-interval", 0, NULL);
  GstPad *src = gst_pad_new ("src", GST_PAD_SRC);
  GstPad *vsink = gst_pad_new ("vsink", GST_PAD_SINK);
  GstPad *csink = gst_pad_new ("csink", GST_PAD_SINK);
  gst_pad_set_chain_function (vsink, video_chain);
  gst_pad_set_chain_function (csink, control_chain);
  gst_pad_set_event_function (vsink, sink_event);
  gst_pad_set_event_function (csink, sink_event);
  GstPad *esink = gst_element_get_static_pad (e, "sink");
  GstPad *esrc = gst_element_get_static_pad (e, "src");
  GstPad *ectl = gst_element_get_static_pad (e, "control");
  if (gst_pad_link (src, esink) != GST_PAD_LINK_OK || gst_pad_link (esrc, vsink) !=
      GST_PAD_LINK_OK || gst_pad_link (ectl, csink) != GST_PAD_LINK_OK) {
    fprintf (stderr, "link failed\n");
    return 1;
  }
  gst_pad_set_active (src, TRUE);
  gst_pad_set_active (vsink, TRUE);
  gst_pad_set_active (csink, TRUE);
  gst_element_set_state (e, GST_STATE_PLAYING);
  gst_pad_push_event (src, gst_event_new_stream_start ("bench"));
  GstCaps *caps = gst_caps_from_string ("video/x-raw,format=RGB,width=640,height=480,"
      "framerate=30/1");
  gst_pad_push_event (src, gst_event_new_caps (caps));
  gst_caps_unref (caps);
  GstSegment seg;
  gst_segment_init (&seg, GST_FORMAT_TIME);
  gst_pad_push_event (src, gst_event_new_segment (&seg));

  cs_camera cam;
  cs_camera_from_hfov (640, 480, 60.0, &cam);
  guint64 *lat = g_new (guint64, n), *sync = g_new (guint64, n), *lib = g_new (guint64, n);
  uint64_t rng = 1;
  for (int k = 0; k < n; k++) {
    cs_target t = cs_target_lost ();
    t.lost = FALSE;
    t.cx = 320 + 40 * sin (k * 0.05) + cs_plant_gauss (&rng);
    t.cy = 240 + 30 * cos (k * 0.03);
    t.radius = t.major = t.minor = 15;
    t.sigma_x = t.sigma_y = 7.5;
    GstBuffer *b = gst_buffer_new_allocate (NULL, 64, NULL);
    GST_BUFFER_PTS (b) = k * (GST_SECOND / 30);
    GST_BUFFER_DURATION (b) = GST_SECOND / 30;
    gst_cs_buffer_add_target_meta (b, &t);
    const guint64 t0 = now_ns ();
    GstFlowReturn fr = gst_pad_push (src, b);
    const guint64 t1 = now_ns ();
    if (fr != GST_FLOW_OK) {
      fprintf (stderr, "push: %s\n", gst_flow_get_name (fr));
      return 1;
    }
    g_mutex_lock (&lock);
    while (arrived_seq != k)
      g_cond_wait (&cond, &lock);
    lat[k] = arrived_ns - t0;
    g_mutex_unlock (&lock);
    sync[k] = t1 - t0;
  }

  /* baseline: the same per-frame work straight on the library */
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  cs_servo_axis *pan, *tilt;
  cs_servo_axis_create (&sc, &pan);
  cs_servo_axis_create (&sc, &tilt);
  cs_locate_config lc;
  cs_locate_config_default (&lc);
  cs_locate *loc;
  cs_locate_create (&lc, &loc);
  char line[CS_PTCMD_MAX_LINE];
  for (int k = 0; k < n; k++) {
    const double u = 320 + 40 * sin (k * 0.05), v = 240 + 30 * cos (k * 0.03);
    const guint64 t0 = now_ns ();
    double a, b;
    cs_camera_pixel_to_angles (&cam, u, v, &a, &b);
    cs_servo_input ip = { a, true, 0, false, 1.0 / 30 }, it = { b, true, 0, false, 1.0 / 30 };
    cs_servo_output op, ot;
    cs_servo_axis_step (pan, &ip, &op);
    cs_servo_axis_step (tilt, &it, &ot);
    cs_location l;
    cs_locate_step (loc, op.pose, ot.pose, u, v, 15, 1.0 / 30, false, &l);
    cs_ptcmd c = { (uint32_t) k, k / 30.0, CS_PTCMD_VEL, op.setpoint, ot.setpoint, op.rate,
      ot.rate };
    cs_ptcmd_format (&c, line, sizeof line);
    lib[k] = now_ns () - t0;
  }
  printf ("targetservo element-to-command latency, %d buffers (one in flight):\n", n);
  report ("buffer in -> command out (control)", lat, n);
  report ("synchronous part (push returns)", sync, n);
  report ("library only (servo x2+locate+fmt)", lib, n);
  printf ("ratio element latency / library work (medians): %.1f\n",
      (double) lat[n / 2] / (double) MAX (lib[n / 2], 1));

  cs_servo_axis_destroy (pan);
  cs_servo_axis_destroy (tilt);
  cs_locate_destroy (loc);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_object_unref (esink);
  gst_object_unref (esrc);
  gst_object_unref (ectl);
  gst_object_unref (e);
  gst_object_unref (src);
  gst_object_unref (vsink);
  gst_object_unref (csink);
  g_free (lat);
  g_free (sync);
  g_free (lib);
  return 0;
}
