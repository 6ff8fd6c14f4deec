/* tests/elements/pantiltsimsrc.c — the simulated pan-tilt camera: caps, determinism,
 * ground truth (meta, CSV, image), the served protocol port, live pacing, bad
 * settings and property changes while playing. */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "colorservo/ptcmd.h"
#include "colorservo/ptz.h"
#include "colorservo/scene.h"

#define DEG (G_PI / 180.0)

static GstHarness *
sim_harness (gint w, gint h, const gchar *format)
{
  GstHarness *hr = gst_harness_new ("pantiltsimsrc");
  g_object_set (hr->element, "is-live", FALSE, "width", w, "height", h,
      "protocol", -1 /* none */, NULL);
  gchar *caps = g_strdup_printf ("video/x-raw,format=%s", format);
  gst_harness_set_sink_caps_str (hr, caps);
  g_free (caps);
  return hr;
}

static const GstStructure *
gt_of (GstBuffer *b, GstVideoRegionOfInterestMeta **roi_out)
{
  gpointer state = NULL;
  GstMeta *m;
  while ((m = gst_buffer_iterate_meta_filtered (b, &state,
              GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) m;
    if (roi->roi_type == g_quark_from_string ("ground-truth")) {
      if (roi_out)
        *roi_out = roi;
      return gst_video_region_of_interest_meta_get_param (roi, "colorservo/ground-truth");
    }
  }
  return NULL;
}

static gdouble
gt_double (const GstStructure *s, const gchar *field)
{
  gdouble v = NAN;
  fail_unless (gst_structure_get_double (s, field, &v), "no field %s", field);
  return v;
}

START_TEST (test_caps_and_timing)
{
  const gchar *formats[] = { "RGB", "RGBx", "BGRx", "xRGB" };
  const gint bpp[] = { 3, 4, 4, 4 };
  for (guint i = 0; i < G_N_ELEMENTS (formats); i++) {
    GstHarness *h = sim_harness (320, 240, formats[i]);
    g_object_set (h->element, "framerate", 15, 1, NULL);
    gst_harness_play (h);
    GstBuffer *b0 = gst_harness_pull (h), *b1 = gst_harness_pull (h);
    fail_unless (b0 && b1);
    GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);
    GstVideoInfo info;
    fail_unless (gst_video_info_from_caps (&info, caps));
    fail_unless_equals_string (gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (&info)),
        formats[i]);
    fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&info), 320);
    fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&info), 240);
    fail_unless_equals_int (GST_VIDEO_INFO_FPS_N (&info), 15);
    fail_unless_equals_int (GST_VIDEO_INFO_FPS_D (&info), 1);
    fail_unless_equals_int (gst_buffer_get_size (b0), 320 * 240 * bpp[i]);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b0), 0);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b1), GST_SECOND / 15);
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (b0), GST_SECOND / 15);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (b1), 1);
    gst_caps_unref (caps);
    gst_buffer_unref (b0);
    gst_buffer_unref (b1);
    gst_harness_teardown (h);
  }
  /* a format the element does not make fails negotiation */
  GstHarness *h = sim_harness (64, 48, "I420");
  gst_harness_play (h);
  GstBuffer *b = gst_harness_try_pull (h);
  fail_unless (b == NULL);
  gst_harness_teardown (h);
}
END_TEST

static GstBuffer *
nth_buffer (guint64 seed, guint n)
{
  GstHarness *h = sim_harness (160, 120, "RGB");
  g_object_set (h->element, "seed", seed, "scenario", 3 /* figure-eight */, NULL);
  gst_harness_play (h);
  GstBuffer *b = NULL;
  for (guint i = 0; i <= n; i++) {
    if (b)
      gst_buffer_unref (b);
    b = gst_harness_pull (h);
  }
  gst_harness_teardown (h);
  return b;
}

START_TEST (test_determinism)
{
  GstBuffer *a = nth_buffer (7, 3), *b = nth_buffer (7, 3), *c = nth_buffer (8, 3);
  GstMapInfo ma, mb, mc;
  gst_buffer_map (a, &ma, GST_MAP_READ);
  gst_buffer_map (b, &mb, GST_MAP_READ);
  gst_buffer_map (c, &mc, GST_MAP_READ);
  fail_unless_equals_int (ma.size, mb.size);
  fail_unless (memcmp (ma.data, mb.data, ma.size) == 0, "same seed, different frames");
  fail_unless (memcmp (ma.data, mc.data, ma.size) != 0, "different seeds, same frames");
  /* the seed changes the noise only: mean difference small, not zero */
  double sad = 0;
  for (gsize i = 0; i < ma.size; i++)
    sad += abs ((int) ma.data[i] - (int) mc.data[i]);
  sad /= ma.size;
  fail_unless (sad > 0.2 && sad < 8.0, "mean |difference| %.2f", sad);
  gst_buffer_unmap (a, &ma);
  gst_buffer_unmap (b, &mb);
  gst_buffer_unmap (c, &mc);
  gst_buffer_unref (a);
  gst_buffer_unref (b);
  gst_buffer_unref (c);
}
END_TEST

/* Ground truth on buffers agrees with the library's scene, with the image, and with
 * the CSV file. */
START_TEST (test_ground_truth)
{
  gchar *path = g_build_filename (g_get_tmp_dir (), "pantiltsimsrc-gt-XXXXXX.csv", NULL);
  gint fd = g_mkstemp (path);
  fail_unless (fd >= 0);
  close (fd);
  const gint W = 320, H = 240, N = 12;
  GstHarness *h = sim_harness (W, H, "RGB");
  g_object_set (h->element, "scenario", 3 /* figure-eight */, "lighting", 1 /* off */,
      "event-time", 0.2, "seed", (guint64) 5, "ground-truth", path, NULL);
  gst_harness_play (h);

  cs_scene_config cfg;
  cs_scene_config_default (&cfg);
  cs_scene_config_set_camera (&cfg, W, H, 60.0);
  cfg.trajectory = CS_TRAJ_FIGURE_EIGHT;
  cfg.lighting = CS_LIGHT_LIGHTS_OFF;
  cfg.event_time = 0.2;
  cs_scene *scene = NULL;
  fail_unless_equals_int (cs_scene_create (&cfg, &scene), CS_OK);

  GstClockTime pts[12];
  gdouble cxs[12];
  double worst = 0;
  for (gint i = 0; i < N; i++) {
    GstBuffer *b = gst_harness_pull (h);
    GstVideoRegionOfInterestMeta *roi = NULL;
    const GstStructure *s = gt_of (b, &roi);
    fail_unless (s != NULL, "no ground-truth meta on buffer %d", i);
    pts[i] = GST_BUFFER_PTS (b);
    double t = i / 30.0;
    cs_scene_truth gt;
    fail_unless_equals_int (cs_scene_truth_at (scene, t, 0, 0, &gt), CS_OK);
    cxs[i] = gt_double (s, "cx");
    fail_unless (fabs (gt_double (s, "time") - t) < 1e-6);
    fail_unless (fabs (cxs[i] - gt.u) < 1e-6 && fabs (gt_double (s, "cy") - gt.v) < 1e-6);
    fail_unless (fabs (gt_double (s, "radius") - gt.radius) < 1e-9);
    fail_unless (fabs (gt_double (s, "x") - gt.world[0]) < 1e-9);
    fail_unless (fabs (gt_double (s, "z") - gt.world[2]) < 1e-9);
    fail_unless_equals_string (gst_structure_get_string (s, "lighting"),
        t >= 0.2 ? "off:D65" : "FL2+D65");
    gboolean vis = FALSE;
    gst_structure_get_boolean (s, "visible", &vis);
    fail_unless (vis);
    fail_unless (roi->w > 0 && roi->h > 0);
    /* the image: reddish pixels inside the meta's rect are centred on (cx, cy) */
    GstMapInfo map;
    gst_buffer_map (b, &map, GST_MAP_READ);
    double sx = 0, sy = 0;
    int n = 0;
    for (guint y = roi->y; y < roi->y + roi->h; y++)
      for (guint x = roi->x; x < roi->x + roi->w; x++) {
        const guint8 *p = map.data + (y * W + x) * 3;
        if (p[0] > 40 && p[0] > 2.2 * p[1] && p[0] > 2.2 * p[2]) {
          sx += x;
          sy += y;
          n++;
        }
      }
    gst_buffer_unmap (b, &map);
    fail_unless (n > 0.8 * G_PI * gt.radius * gt.radius, "only %d red pixels", n);
    double e = hypot (sx / n - gt.u, sy / n - gt.v);
    worst = MAX (worst, e);
    fail_unless (e < 1.5, "image centroid %.2f px from the ground truth", e);
    gst_buffer_unref (b);
  }
  printf ("pantiltsimsrc: image centroid vs ground truth, worst %.2f px\n", worst);
  gst_harness_teardown (h);   /* stop(): the CSV is flushed and closed */
  cs_scene_destroy (scene);

  gchar *text = NULL;
  fail_unless (g_file_get_contents (path, &text, NULL, NULL));
  gchar **lines = g_strsplit (text, "\n", -1);
  fail_unless (g_str_has_prefix (lines[0],
          "pts,true_x,true_y,true_radius,x,y,z,pan,tilt,lighting"));
  for (gint i = 0; i < N; i++) {
    gchar **f = g_strsplit (lines[i + 1], ",", -1);
    fail_unless (g_strv_length (f) >= 10);
    fail_unless (fabs (g_ascii_strtod (f[0], NULL) - (gdouble) pts[i] / GST_SECOND) < 1e-6);
    fail_unless (fabs (g_ascii_strtod (f[1], NULL) - cxs[i]) < 1e-3);
    fail_unless_equals_string (f[9], i / 30.0 >= 0.2 ? "off:D65" : "FL2+D65");
    g_strfreev (f);
  }
  /* the source may have run ahead of the pulls: later rows continue the sequence */
  guint nl = g_strv_length (lines);
  fail_unless (nl >= (guint) N + 2 && lines[nl - 1][0] == '\0', "%u CSV lines", nl);
  for (guint i = N + 1; i + 1 < nl; i++)
    fail_unless (fabs (g_ascii_strtod (lines[i], NULL) - (i - 1) / 30.0) < 1e-6,
        "row %u: %s", i, lines[i]);
  g_strfreev (lines);
  g_free (text);
  g_unlink (path);
  g_free (path);
}
END_TEST

static int
connect_tcp (int port)
{
  int fd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = { 0 };
  a.sin_family = AF_INET;
  a.sin_port = htons (port);
  a.sin_addr.s_addr = htonl (INADDR_LOOPBACK);
  fail_unless (fd >= 0);
  fail_unless (connect (fd, (struct sockaddr *) &a, sizeof a) == 0, "connect: %s",
      g_strerror (errno));
  return fd;
}

static void
send_request (int fd, cs_ptz_client *c, cs_ptz_req_type type, double pan, double tilt)
{
  cs_ptz_request req = { 0 };
  uint8_t buf[CS_PTZ_MAX_ENCODED];
  req.type = type;
  req.pan = pan;
  req.tilt = tilt;
  int n = cs_ptz_client_encode (c, &req, buf, sizeof buf);
  fail_unless (n > 0, "encode: %d", n);
  fail_unless (write (fd, buf, n) == n);
}

/* The head is served on the bound port; a Pelco-D client moves it and reads it back,
 * and the rendered pose (ground truth) and image follow. */
START_TEST (test_served_port)
{
  const gint W = 320, H = 240;
  GstHarness *h = sim_harness (W, H, "RGB");
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (h->element, bus);
  g_object_set (h->element, "protocol", CS_PTZ_PELCO_D, "port", 0,
      "scenario", 0 /* static */, "head-max-rate", 20.0, "head-latency", 0.1, NULL);
  gst_harness_play (h);
  GstBuffer *b = gst_harness_pull (h);
  gst_buffer_unref (b);

  gint port = 0;
  g_object_get (h->element, "bound-port", &port, NULL);
  fail_unless (port > 0);
  GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT);
  fail_unless (msg != NULL);
  const GstStructure *ms = gst_message_get_structure (msg);
  fail_unless (gst_structure_has_name (ms, "pantiltsimsrc-listening"));
  gint mport = 0;
  gst_structure_get_int (ms, "port", &mport);
  fail_unless_equals_int (mport, port);
  fail_unless_equals_string (gst_structure_get_string (ms, "transport"), "tcp");
  fail_unless_equals_string (gst_structure_get_string (ms, "protocol"), "pelco-d");
  gst_message_unref (msg);

  cs_ptz_config pcfg;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &pcfg);
  cs_ptz_client *client = NULL;
  fail_unless_equals_int (cs_ptz_client_create (&pcfg, &client), CS_OK);
  int fd = connect_tcp (port);
  send_request (fd, client, CS_PTZ_REQ_GOTO, 10.0, -5.0);
  g_usleep (300 * 1000);   /* the serving thread polls every 10 ms */

  /* The source runs ahead of the pulls (not live), so frames rendered before the
   * command reached the head may be queued: pull until the pose has settled (the
   * head, 120 deg/s and ω_n 12 rad/s, needs < 1 s = 30 frames once commanded). */
  const GstStructure *s = NULL;
  double pan = 0, tilt = 0;
  gint settled = 0;
  double prev_pan = 0, max_step = 0;
  b = NULL;
  for (gint i = 0; i < 3000 && settled < 10; i++) {
    if (b)
      gst_buffer_unref (b);
    b = gst_harness_pull (h);
    s = gt_of (b, NULL);
    pan = gt_double (s, "pan");
    tilt = gt_double (s, "tilt");
    max_step = MAX (max_step, fabs (pan - prev_pan));
    prev_pan = pan;
    settled = (fabs (pan - 10.0) < 0.1 && fabs (tilt + 5.0) < 0.1) ? settled + 1 : 0;
  }
  /* head-max-rate=20 deg/s: at most 20/30 deg per frame */
  printf ("pantiltsimsrc: fastest pan step %.3f deg/frame (limit %.3f)\n", max_step,
      20.0 / 30.0);
  fail_unless (max_step <= 20.0 / 30.0 + 1e-6 && max_step > 0.5 * 20.0 / 30.0);
  printf ("pantiltsimsrc: after goto(10, -5): rendered pan %.3f tilt %.3f\n", pan, tilt);
  fail_unless (fabs (pan - 10.0) < 0.1 && fabs (tilt + 5.0) < 0.1);
  /* the still ball moved by −fx·tan Δ, +fy·tan Δ (tilt down moves it up) */
  double fx = (W / 2.0) / tan (30.0 * DEG);
  double cx = gt_double (s, "cx"), cy = gt_double (s, "cy");
  fail_unless (fabs (cx - ((W - 1) / 2.0 - fx * tan (pan * DEG))) < 1.0, "cx %.2f", cx);
  fail_unless (cy < (H - 1) / 2.0 - 20.0, "cy %.2f", cy);
  gst_buffer_unref (b);

  /* position query → Pelco replies with the head's angles */
  send_request (fd, client, CS_PTZ_REQ_QUERY, 0, 0);
  cs_ptz_feedback fb = { 0 };
  uint32_t seq = 0;
  gint64 end = g_get_monotonic_time () + 3 * G_USEC_PER_SEC;
  while (!(fb.have_pan && fb.have_tilt) && g_get_monotonic_time () < end) {
    struct pollfd p = { fd, POLLIN, 0 };
    if (poll (&p, 1, 100) > 0) {
      uint8_t in[256];
      ssize_t n = read (fd, in, sizeof in);
      fail_unless (n > 0);
      cs_ptz_client_feed (client, in, n);
      cs_ptz_client_feedback (client, &fb, &seq);
    }
  }
  fail_unless (fb.have_pan && fb.have_tilt, "no position reply");
  printf ("pantiltsimsrc: queried pan %.2f tilt %.2f\n", fb.pan, fb.tilt);
  fail_unless (fabs (fb.pan - pan) < 0.05 && fabs (fb.tilt - tilt) < 0.05);
  close (fd);
  cs_ptz_client_destroy (client);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}
END_TEST

/* The port answers from READY on, before any sink in a pipeline has started. */
START_TEST (test_served_in_ready)
{
  GstElement *e = gst_element_factory_make ("pantiltsimsrc", NULL);
  g_object_set (e, "is-live", FALSE, "port", 0, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_READY),
      GST_STATE_CHANGE_SUCCESS);
  gint port = 0;
  g_object_get (e, "bound-port", &port, NULL);
  fail_unless (port > 0);
  int fd = connect_tcp (port);
  close (fd);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_NULL),
      GST_STATE_CHANGE_SUCCESS);
  g_object_get (e, "bound-port", &port, NULL);
  fail_unless_equals_int (port, 0);
  gst_object_unref (e);
}
END_TEST

/* VISCA over IP: the head is served on UDP; a datagram client drives and reads it. */
START_TEST (test_served_udp_visca)
{
  GstHarness *h = sim_harness (160, 120, "RGB");
  g_object_set (h->element, "protocol", CS_PTZ_VISCA_IP, "port", 0, "scenario", 0, NULL);
  gst_harness_play (h);
  gst_buffer_unref (gst_harness_pull (h));
  gint port = 0;
  g_object_get (h->element, "bound-port", &port, NULL);
  fail_unless (port > 0);

  cs_ptz_config pcfg;
  cs_ptz_config_default (CS_PTZ_VISCA_IP, &pcfg);
  cs_ptz_client *client = NULL;
  fail_unless_equals_int (cs_ptz_client_create (&pcfg, &client), CS_OK);
  int fd = socket (AF_INET, SOCK_DGRAM, 0);
  struct sockaddr_in a = { 0 };
  a.sin_family = AF_INET;
  a.sin_port = htons (port);
  a.sin_addr.s_addr = htonl (INADDR_LOOPBACK);
  fail_unless (connect (fd, (struct sockaddr *) &a, sizeof a) == 0);
  send_request (fd, client, CS_PTZ_REQ_GOTO, -12.0, 4.0);
  g_usleep (300 * 1000);
  GstBuffer *b = NULL;
  const GstStructure *s = NULL;
  double pan = 0, tilt = 0;
  gint settled = 0;
  for (gint i = 0; i < 3000 && settled < 10; i++) {
    if (b)
      gst_buffer_unref (b);
    b = gst_harness_pull (h);
    s = gt_of (b, NULL);
    pan = gt_double (s, "pan");
    tilt = gt_double (s, "tilt");
    settled = (fabs (pan + 12.0) < 0.2 && fabs (tilt - 4.0) < 0.2) ? settled + 1 : 0;
  }
  printf ("pantiltsimsrc visca-ip: rendered pan %.3f tilt %.3f\n", pan, tilt);
  fail_unless (fabs (pan + 12.0) < 0.2 && fabs (tilt - 4.0) < 0.2);
  gst_buffer_unref (b);
  send_request (fd, client, CS_PTZ_REQ_QUERY, 0, 0);
  cs_ptz_feedback fb = { 0 };
  uint32_t seq = 0;
  gint64 end = g_get_monotonic_time () + 3 * G_USEC_PER_SEC;
  while (!(fb.have_pan && fb.have_tilt) && g_get_monotonic_time () < end) {
    struct pollfd p = { fd, POLLIN, 0 };
    if (poll (&p, 1, 100) > 0) {
      uint8_t in[256];
      ssize_t n = recv (fd, in, sizeof in, 0);
      if (n > 0)
        cs_ptz_client_feed (client, in, n);
      cs_ptz_client_feedback (client, &fb, &seq);
    }
  }
  fail_unless (fb.have_pan && fb.have_tilt, "no VISCA position reply");
  fail_unless (fabs (fb.pan - pan) < 0.2 && fabs (fb.tilt - tilt) < 0.2,
      "queried %.2f %.2f", fb.pan, fb.tilt);
  close (fd);
  cs_ptz_client_destroy (client);
  gst_harness_teardown (h);
}
END_TEST

/* The main job's path: pantiltsink drives the simulated head through Pelco-D over
 * TCP, as it would drive hardware; the rendered pose follows the command stream. */
START_TEST (test_driven_by_pantiltsink)
{
  GstElementFactory *f = gst_element_factory_find ("pantiltsink");
  if (!f) {
    printf ("pantiltsink not built: closed-loop test not run\n");
    return;
  }
  gst_object_unref (f);
  GstHarness *h = gst_harness_new ("pantiltsimsrc");
  gst_harness_use_systemclock (h);
  g_object_set (h->element, "is-live", TRUE, "width", 160, "height", 120,
      "protocol", CS_PTZ_PELCO_D, "port", 0, "scenario", 0, NULL);
  gst_harness_set_sink_caps_str (h, "video/x-raw,format=RGB");
  gst_harness_play (h);
  gst_buffer_unref (gst_harness_pull (h));
  gint port = 0;
  g_object_get (h->element, "bound-port", &port, NULL);
  fail_unless (port > 0);

  GstElement *sink = gst_element_factory_make ("pantiltsink", NULL);
  gchar *dev = g_strdup_printf ("tcp://127.0.0.1:%d", port);
  g_object_set (sink, "device", dev, NULL);
  gst_util_set_object_arg (G_OBJECT (sink), "protocol", "pelco-d");
  g_free (dev);
  GstHarness *hs = gst_harness_new_with_element (sink, "sink", NULL);
  gst_object_unref (sink);
  gst_harness_set_src_caps_str (hs, "application/x-pan-tilt, format=(string)ptc1");
  gst_harness_play (hs);
  cs_ptcmd cmd = { 0 };
  cmd.seq = 1;
  cmd.t = 0.0;
  cmd.mode = CS_PTCMD_ABS;
  cmd.pan = 15.0;
  cmd.tilt = 3.0;
  char line[CS_PTCMD_MAX_LINE];
  int n = cs_ptcmd_format (&cmd, line, sizeof line);
  fail_unless (n > 0);
  GstBuffer *cb = gst_buffer_new_memdup (line, n);
  GST_BUFFER_PTS (cb) = 0;
  fail_unless_equals_int (gst_harness_push (hs, cb), GST_FLOW_OK);

  /* live at 30 fps: up to 10 s of frames for the sink to connect, slew and settle */
  double pan = 0, tilt = 0;
  gint settled = 0;
  for (gint i = 0; i < 300 && settled < 5; i++) {
    GstBuffer *b = gst_harness_pull (h);
    fail_unless (b != NULL);
    const GstStructure *s = gt_of (b, NULL);
    pan = gt_double (s, "pan");
    tilt = gt_double (s, "tilt");
    settled = (fabs (pan - 15.0) < 0.2 && fabs (tilt - 3.0) < 0.2) ? settled + 1 : 0;
    gst_buffer_unref (b);
  }
  printf ("pantiltsimsrc driven by pantiltsink (pelco-d/tcp): pan %.2f tilt %.2f\n", pan,
      tilt);
  fail_unless (settled >= 5, "head at pan %.2f tilt %.2f, commanded 15, 3", pan, tilt);
  gst_harness_teardown (hs);
  gst_harness_teardown (h);
}
END_TEST

/* Live: frames are paced by the clock at the frame rate; latency is reported. */
START_TEST (test_live)
{
  GstHarness *h = gst_harness_new ("pantiltsimsrc");
  gst_harness_use_systemclock (h);
  g_object_set (h->element, "is-live", TRUE, "width", 160, "height", 120,
      "framerate", 50, 1, "protocol", -1, NULL);
  gst_harness_set_sink_caps_str (h, "video/x-raw,format=BGRx");
  gst_harness_play (h);
  GstBuffer *b = gst_harness_pull (h);
  GstClockTime pts0 = GST_BUFFER_PTS (b);
  gst_buffer_unref (b);
  gint64 t0 = g_get_monotonic_time ();
  for (gint i = 1; i <= 10; i++) {
    b = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b) - pts0, i * 20 * GST_MSECOND);
    gst_buffer_unref (b);
  }
  gint64 dt = g_get_monotonic_time () - t0;
  printf ("pantiltsimsrc live 50 fps: 10 frames in %.0f ms\n", dt / 1000.0);
  fail_unless (dt > 150 * 1000, "live frames came too fast: %" G_GINT64_FORMAT " us", dt);
  GstQuery *q = gst_query_new_latency ();
  fail_unless (gst_element_query (h->element, q));
  gboolean live = FALSE;
  GstClockTime min = 0, max = 0;
  gst_query_parse_latency (q, &live, &min, &max);
  fail_unless (live);
  fail_unless_equals_uint64 (min, 20 * GST_MSECOND);
  gst_query_unref (q);
  gst_harness_teardown (h);
}
END_TEST

START_TEST (test_bad_settings)
{
  struct {
    const gchar *prop;
    const gchar *value;
  } bad[] = {
    {"ground-truth", "/nonexistent-dir/for/sure/gt.csv"},
    {"target-reflectance", "cc:unobtainium"},
    {"target-reflectance", ""},
    {"lamp", "cc:red"},
    {"ambient", "D99"},
    {"window", "cc:red"},
  };
  for (guint i = 0; i < G_N_ELEMENTS (bad); i++) {
    GstElement *e = gst_element_factory_make ("pantiltsimsrc", NULL);
    g_object_set (e, "is-live", FALSE, "protocol", -1, bad[i].prop, bad[i].value, NULL);
    fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
        GST_STATE_CHANGE_FAILURE);
    gst_element_set_state (e, GST_STATE_NULL);
    gst_object_unref (e);
  }
  /* a port already served by another instance: a clear error, not a crash */
  GstElement *e1 = gst_element_factory_make ("pantiltsimsrc", NULL);
  g_object_set (e1, "is-live", FALSE, "port", 0, NULL);
  fail_unless (gst_element_set_state (e1, GST_STATE_PAUSED) != GST_STATE_CHANGE_FAILURE);
  gint busy = 0;
  g_object_get (e1, "bound-port", &busy, NULL);
  fail_unless (busy > 0);
  GstElement *e2 = gst_element_factory_make ("pantiltsimsrc", NULL);
  g_object_set (e2, "is-live", FALSE, "port", busy, NULL);
  fail_unless_equals_int (gst_element_set_state (e2, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e2, GST_STATE_NULL);
  gst_element_set_state (e1, GST_STATE_NULL);
  gst_object_unref (e2);
  gst_object_unref (e1);

  /* Pelco-P answers addresses 1..32 only */
  GstElement *e = gst_element_factory_make ("pantiltsimsrc", NULL);
  g_object_set (e, "is-live", FALSE, "protocol", CS_PTZ_PELCO_P, "address", 100, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_object_unref (e);
}
END_TEST

/* noise=0 removes the sensor noise (the seed no longer matters); lamp, ambient and
 * distractors reach the scene. */
START_TEST (test_scene_properties)
{
  GstBuffer *b[2];
  for (gint i = 0; i < 2; i++) {
    GstHarness *h = sim_harness (160, 120, "RGB");
    g_object_set (h->element, "noise", 0.0, "seed", (guint64) (i + 1), "lamp", "A",
        "ambient", "D50", "distractors", 0, "lighting", 0, NULL);
    gst_harness_play (h);
    b[i] = gst_harness_pull (h);
    const GstStructure *s = gt_of (b[i], NULL);
    fail_unless_equals_string (gst_structure_get_string (s, "lighting"), "A+D50");
    gst_harness_teardown (h);
  }
  GstMapInfo m0, m1;
  gst_buffer_map (b[0], &m0, GST_MAP_READ);
  gst_buffer_map (b[1], &m1, GST_MAP_READ);
  fail_unless (memcmp (m0.data, m1.data, m0.size) == 0, "noise=0 frames differ");
  /* under illuminant A with a D65 white balance the grey walls come out warm */
  double r = 0, bl = 0;
  for (gsize i = 0; i < m0.size; i += 3) {
    r += m0.data[i];
    bl += m0.data[i + 2];
  }
  fail_unless (r > 1.3 * bl, "R/B of the frame %.2f", r / bl);
  gst_buffer_unmap (b[0], &m0);
  gst_buffer_unmap (b[1], &m1);
  gst_buffer_unref (b[0]);
  gst_buffer_unref (b[1]);
}
END_TEST

/* off-ambient scales the ambient once the lamp is off; window-intensity adds a lit
 * patch (brighter pixels only, a small part of the frame) that stays through it. */
START_TEST (test_window_properties)
{
  GstBuffer *b[2];
  for (gint i = 0; i < 2; i++) {
    GstHarness *h = sim_harness (160, 120, "RGB");
    g_object_set (h->element, "noise", 0.0, "scenario", 0, "lighting", 1 /* off */,
        "event-time", 0.0, "off-ambient", 0.3, "window-intensity", i ? 0.8 : 0.0, NULL);
    gdouble oa, wi;
    g_object_get (h->element, "off-ambient", &oa, "window-intensity", &wi, NULL);
    fail_unless (oa == 0.3 && wi == (i ? 0.8 : 0.0));
    gst_harness_play (h);
    b[i] = gst_harness_pull (h);
    const GstStructure *s = gt_of (b[i], NULL);
    fail_unless (fabs (gt_double (s, "ambient-intensity") - 0.3 * 0.35) < 1e-9,
        "ambient while off %g", gt_double (s, "ambient-intensity"));
    gst_harness_teardown (h);
  }
  GstMapInfo m0, m1;
  gst_buffer_map (b[0], &m0, GST_MAP_READ);
  gst_buffer_map (b[1], &m1, GST_MAP_READ);
  gsize brighter = 0, darker = 0;
  for (gsize i = 0; i < m0.size; i += 3) {
    brighter += m1.data[i + 1] > m0.data[i + 1];
    darker += m1.data[i + 1] < m0.data[i + 1];
  }
  gsize n = m0.size / 3;
  fail_unless (brighter > n / 50 && brighter < n / 4 && darker == 0,
      "window patch: %" G_GSIZE_FORMAT " brighter, %" G_GSIZE_FORMAT " darker of %"
      G_GSIZE_FORMAT, brighter, darker, n);
  gst_buffer_unmap (b[0], &m0);
  gst_buffer_unmap (b[1], &m1);
  gst_buffer_unref (b[0]);
  gst_buffer_unref (b[1]);
}
END_TEST

/* Scene properties change while playing; buffers keep coming and follow them. */
START_TEST (test_properties_while_playing)
{
  GstHarness *h = sim_harness (160, 120, "RGBx");
  gst_harness_play (h);
  GValue v = G_VALUE_INIT;
  g_value_init (&v, G_TYPE_UINT64);
  g_value_set_uint64 (&v, 99);
  GstHarnessThread *t = gst_harness_stress_property_start_full (h, "seed", &v, 2000);
  g_value_unset (&v);
  for (gint i = 0; i < 20; i++)
    gst_buffer_unref (gst_harness_pull (h));
  gst_harness_stress_thread_stop (t);
  g_object_set (h->element, "scenario", 0 /* static */, "lighting", 3 /* flicker */,
      NULL);
  /* buffers already queued in the harness were made before the change */
  gboolean applied = FALSE;
  for (gint i = 0; i < 40 && !applied; i++) {
    GstBuffer *b = gst_harness_pull (h);
    const GstStructure *s = gt_of (b, NULL);
    applied = g_str_has_prefix (gst_structure_get_string (s, "lighting"), "FL2~100Hz");
    if (applied)
      fail_unless (fabs (gt_double (s, "x")) < 1e-9 &&
          fabs (gt_double (s, "z") - 3.0) < 1e-9, "scenario not static");
    gst_buffer_unref (b);
  }
  fail_unless (applied, "lighting change not applied while playing");
  gst_harness_teardown (h);
}
END_TEST

static Suite *
pantiltsimsrc_suite (void)
{
  Suite *s = suite_create ("pantiltsimsrc");
  TCase *tc = tcase_create ("general");
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_caps_and_timing);
  tcase_add_test (tc, test_determinism);
  tcase_add_test (tc, test_ground_truth);
  tcase_add_test (tc, test_served_port);
  tcase_add_test (tc, test_served_in_ready);
  tcase_add_test (tc, test_served_udp_visca);
  tcase_add_test (tc, test_live);
  tcase_add_test (tc, test_driven_by_pantiltsink);
  tcase_add_test (tc, test_window_properties);
  tcase_add_test (tc, test_bad_settings);
  tcase_add_test (tc, test_scene_properties);
  tcase_add_test (tc, test_properties_while_playing);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (pantiltsimsrc);
