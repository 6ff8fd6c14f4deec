/* tests/elements/colorclassify — GstHarness tests of the colour-target classifier.
 *
 * Frames come from the shared dichromatic renderer (tests/common/synth): an orange
 * ball (r = 40 px) on a textured background with skin/wood-like distractors, gamma
 * 2.2, sensor noise σ = 2, fixed seeds. A model is learned once per run with the
 * library (cs_learner) from frames under four lights and written to a temporary
 * directory; the element's own learn mode is tested separately.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gstcsmeta.h"
#include "colorservo/model.h"

/* tests/elements/meson.build does not link synth_dep (yet): build the renderer in. */
#include "../common/synth.c"
#include "elemtest.c"
#include "elemgst.c"

#define FW 320
#define FH 240
#define CAPS_FMT "video/x-raw,format=%s,width=%d,height=%d,framerate=30/1"

static gchar *tmp_dir;
static gchar *model_path;

/* ---- frames ------------------------------------------------------------------- */

static void
scene_for (synth_scene * s, gint w, gint h, double cx, double cy, int light, unsigned seed)
{
  synth_scene_default (s, w, h);
  s->cx = cx;
  s->cy = cy;
  s->radius = 40;
  s->seed = seed;
  switch (light % 4) {
    case 0:
      s->light = synth_light_neutral (0.85);
      break;
    case 1:
      s->light = synth_light_warm (0.9);
      break;
    case 2:
      s->light = synth_light_cool (0.8);
      break;
    default:
      s->light = synth_light_kelvin (4500, 0.7);
      break;
  }
}

/* Renders into a buffer of any supported format; truth (may be NULL, w*h) gets the
 * ball mask. */
static GstBuffer *
render_buffer (const gchar * format, const synth_scene * s, guint8 * truth, guint64 n)
{
  GstVideoInfo info;
  GstVideoFrame f;
  const gint w = s->width, h = s->height;
  guint8 *rgb = g_malloc (3 * w * h);
  fail_unless (synth_render (s, rgb, 3 * w, truth, w) == 0);
  gst_video_info_set_format (&info, gst_video_format_from_string (format), w, h);
  GstBuffer *buf = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (&info), NULL);
  fail_unless (gst_video_frame_map (&f, &info, buf, GST_MAP_WRITE));
  const GstVideoFormatInfo *fi = info.finfo;
  const gint bpp = GST_VIDEO_FORMAT_INFO_PSTRIDE (fi, 0);
  for (gint y = 0; y < h; y++) {
    guint8 *row = (guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0) +
        y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0);
    for (gint x = 0; x < w; x++) {
      guint8 *p = row + x * bpp;
      memset (p, 0xff, bpp);
      for (int c = 0; c < 3; c++)
        p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, c)] = rgb[3 * (y * w + x) + c];
    }
  }
  gst_video_frame_unmap (&f);
  g_free (rgb);
  GST_BUFFER_PTS (buf) = n * GST_SECOND / 30;
  GST_BUFFER_DURATION (buf) = GST_SECOND / 30;
  return buf;
}

static GstBuffer *
ball_buffer (const gchar * format, double cx, double cy, int light, guint64 n,
    guint8 * truth)
{
  synth_scene s;
  scene_for (&s, FW, FH, cx, cy, light, 100u + (unsigned) n);
  return render_buffer (format, &s, truth, n);
}

/* ---- the model fixture ---------------------------------------------------------- */

static void
learn_scene (synth_scene * s, int k, void *user)
{
  (void) user;
  scene_for (s, FW, FH, FW / 2.0, FH / 2.0, k % 4, 500u + k);
}

static void
learn_model_once (void)
{
  if (model_path)
    return;
  tmp_dir = g_dir_make_tmp ("colorclassify-XXXXXX", NULL);
  g_assert_true (tmp_dir != NULL);
  model_path = elemtest_learn_model (tmp_dir, FW, FH, 48, 40, learn_scene, NULL);
}

static void
cleanup_tmp (void)
{
  elemtest_remove_dir (&tmp_dir);
  g_clear_pointer (&model_path, g_free);
}

static GstHarness *
harness_with (const gchar * format, const gchar * first_prop, ...)
{
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  fail_unless (e != NULL);
  g_object_set (e, "model", model_path, NULL);
  if (first_prop) {
    va_list ap;
    va_start (ap, first_prop);
    g_object_set_valist (G_OBJECT (e), first_prop, ap);
    va_end (ap);
  }
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  gchar *caps = g_strdup_printf (CAPS_FMT, format, FW, FH);
  gst_harness_set_src_caps_str (h, caps);
  g_free (caps);
  return h;
}

/* ---- tests ------------------------------------------------------------------------ */

static const gchar *formats[] = { "RGB", "BGR", "RGBx", "BGRx", "xRGB", "xBGR", "RGBA",
  "BGRA"
};

/* Every accepted format finds the ball, centre within 2 px, through the ROI meta. */
GST_START_TEST (test_formats_and_meta)
{
  const gchar *fmt = formats[__i__];
  GstHarness *h = harness_with (fmt, NULL);
  const double cx = 141.3, cy = 128.6;
  double worst = 0;
  const guint64 frames = g_getenv ("CS_UNDER_VALGRIND") ? 1 : 4;
  for (guint64 n = 0; n < frames; n++) {
    GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer (fmt, cx, cy, 0, n, NULL));
    fail_unless (out != NULL);
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t));
    fail_if (t.lost, "%s frame %d: target lost", fmt, (int) n);
    double e = hypot (t.cx - cx, t.cy - cy);
    worst = MAX (worst, e);
    fail_unless (e < 2.0, "%s: centre error %.2f px", fmt, e);
    fail_unless (fabs (t.radius - 40) < 4.0, "%s: radius %.2f", fmt, t.radius);
    fail_unless (t.bbox.width > 60 && t.bbox.width <= 84);
    fail_unless (t.confidence > 0.5 && t.confidence <= 1.0);
    fail_unless (t.p_o > 0 && t.p_o < 1);
    fail_unless (t.lighting >= 0);
    /* the ROI rect is the bbox */
    GstVideoRegionOfInterestMeta *roi = gst_buffer_get_video_region_of_interest_meta (out);
    fail_unless (roi != NULL);
    fail_unless_equals_int (roi->roi_type, g_quark_from_string (GST_CS_ROI_TARGET));
    gst_buffer_unref (out);
  }
  GST_INFO ("%s: worst centre error %.3f px", fmt, worst);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_caps_rejected)
{
  learn_model_once ();
  const gchar *bad[] = { "video/x-raw,format=I420,width=320,height=240,framerate=30/1",
    "video/x-raw,format=GRAY8,width=320,height=240,framerate=30/1",
    "video/x-raw,format=RGB16,width=320,height=240,framerate=30/1",
    "audio/x-raw,format=S16LE,rate=8000,channels=1,layout=interleaved"
  };
  for (guint i = 0; i < G_N_ELEMENTS (bad); i++) {
    GstElement *e = gst_element_factory_make ("colorclassify", NULL);
    g_object_set (e, "model", model_path, NULL);
    GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
    gst_object_unref (e);
    gst_harness_set_src_caps_str (h, bad[i]);
    GstBuffer *b = gst_buffer_new_allocate (NULL, 320 * 240 * 2, NULL);
    GstFlowReturn ret = gst_harness_push (h, b);
    fail_unless (ret == GST_FLOW_NOT_NEGOTIATED, "%s accepted (%s)", bad[i],
        gst_flow_get_name (ret));
    gst_harness_teardown (h);
  }
  /* and the template says so */
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  GstPad *sink = gst_element_get_static_pad (e, "sink");
  GstCaps *tmpl = gst_pad_get_pad_template_caps (sink);
  GstCaps *i420 = gst_caps_from_string (bad[0]);
  fail_if (gst_caps_can_intersect (tmpl, i420));
  for (guint i = 0; i < G_N_ELEMENTS (formats); i++) {
    gchar *s = g_strdup_printf (CAPS_FMT, formats[i], FW, FH);
    GstCaps *c = gst_caps_from_string (s);
    fail_unless (gst_caps_can_intersect (tmpl, c));
    gst_caps_unref (c);
    g_free (s);
  }
  gst_caps_unref (i420);
  gst_caps_unref (tmpl);
  gst_object_unref (sink);
  gst_object_unref (e);
}
GST_END_TEST;

/* Reads the output frame's RGB at (x, y). */
static void
frame_rgb (GstVideoFrame * f, gint x, gint y, guint8 rgb[3])
{
  const GstVideoFormatInfo *fi = f->info.finfo;
  const guint8 *p = (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (f, 0) +
      y * GST_VIDEO_FRAME_PLANE_STRIDE (f, 0) + x * GST_VIDEO_FORMAT_INFO_PSTRIDE (fi, 0);
  for (int c = 0; c < 3; c++)
    rgb[c] = p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, c)];
}

static void
map_out (GstBuffer * out, const gchar * fmt, GstVideoFrame * f)
{
  GstVideoInfo info;
  gst_video_info_set_format (&info, gst_video_format_from_string (fmt), FW, FH);
  fail_unless (gst_video_frame_map (f, &info, out, GST_MAP_READ));
}

GST_START_TEST (test_display_mask)
{
  const gchar *fmt = __i__ ? "BGRA" : "RGB";
  GstHarness *h = harness_with (fmt, "display", 2 /* mask */ , NULL);
  guint8 *truth = g_malloc (FW * FH), *mask = g_malloc (FW * FH);
  GstBuffer *out = NULL;
  for (guint64 n = 0; n < 3; n++) {
    if (out)
      gst_buffer_unref (out);
    out = gst_harness_push_and_pull (h, ball_buffer (fmt, 170, 110, 1, n, truth));
  }
  GstVideoFrame f;
  map_out (out, fmt, &f);
  for (gint y = 0; y < FH; y++)
    for (gint x = 0; x < FW; x++) {
      guint8 c[3];
      frame_rgb (&f, x, y, c);
      fail_unless ((c[0] == 0 || c[0] == 255) && c[0] == c[1] && c[1] == c[2],
          "pixel %d,%d not binary: %d %d %d", x, y, c[0], c[1], c[2]);
      mask[y * FW + x] = c[0];
    }
  gst_video_frame_unmap (&f);
  double prec, rec;
  double f1 = synth_f1 (mask, FW, truth, FW, FW, FH, 0, 0, 0, 0, &prec, &rec);
  GST_INFO ("mask display %s: F1 %.3f (precision %.3f, recall %.3f)", fmt, f1, prec, rec);
  fail_unless (f1 > 0.85, "mask F1 %.3f (precision %.3f recall %.3f)", f1, prec, rec);
  gst_buffer_unref (out);
  g_free (truth);
  g_free (mask);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Pushes three frames of the ball through a display=probability harness: the mean
 * grey level of the last output over the ball's pixels and over the rest (every
 * output pixel checked grey), and the target found in it. */
static void
probability_means (GstHarness * h, double *in, double *outside, cs_target * t)
{
  guint8 *truth = g_malloc (FW * FH);
  GstBuffer *out = NULL;
  for (guint64 n = 0; n < 3; n++) {
    if (out)
      gst_buffer_unref (out);
    out = gst_harness_push_and_pull (h, ball_buffer ("RGBx", 150, 120, 2, n, truth));
  }
  fail_unless (gst_cs_buffer_get_target (out, t));
  GstVideoFrame f;
  map_out (out, "RGBx", &f);
  double sin = 0, sout = 0;
  long nin = 0, nout = 0;
  for (gint y = 0; y < FH; y++)
    for (gint x = 0; x < FW; x++) {
      guint8 c[3];
      frame_rgb (&f, x, y, c);
      fail_unless (c[0] == c[1] && c[1] == c[2], "not grey at %d,%d", x, y);
      if (truth[y * FW + x]) {
        sin += c[0];
        nin++;
      } else {
        sout += c[0];
        nout++;
      }
    }
  gst_video_frame_unmap (&f);
  gst_buffer_unref (out);
  g_free (truth);
  *in = sin / MAX (nin, 1);
  *outside = sout / MAX (nout, 1);
}

GST_START_TEST (test_display_probability)
{
  GstHarness *h = harness_with ("RGBx", "display", 3, NULL);
  double in, outside;
  cs_target t;
  probability_means (h, &in, &outside, &t);
  GST_INFO ("probability display: mean grey inside %.1f, outside %.1f", in, outside);
  fail_unless (in > 150 && outside < 30, "inside %.1f outside %.1f", in, outside);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Mean probability (display=probability, grey levels) over the ball's pixels, for one
 * pair of noise settings; the ball still found. */
static double
ball_probability (double sigma, double exponent)
{
  GstHarness *h = harness_with ("RGBx", "display", 3, "noise-sigma", sigma,
      "noise-exponent", exponent, NULL);
  double v = 0;
  g_object_get (h->element, "noise-exponent", &v, NULL);
  fail_unless (v == exponent);
  double in, outside;
  cs_target t;
  probability_means (h, &in, &outside, &t);
  fail_unless (!t.lost);
  gst_harness_teardown (h);
  return in;
}

/* noise-sigma and noise-exponent reach the classifier: the ball's probabilities
 * change with them (a steeper exponent widens the dark channel's likelihood). */
GST_START_TEST (test_noise_properties)
{
  const double flat = ball_probability (2.4, 0.0), def = ball_probability (2.4, 0.7),
      steep = ball_probability (2.4, 2.0), none = ball_probability (0.0, 0.7);
  GST_INFO ("mean ball probability: exponent 0 %.2f, 0.7 %.2f, 2 %.2f; no noise %.2f",
      flat, def, steep, none);
  fail_unless (flat != def && def != steep, "noise-exponent has no effect (%.3f %.3f %.3f)",
      flat, def, steep);
  fail_unless (none != def);
  /* out of range is refused (GLib warns, the value stays); -1, the default, is the
   * model's (0.7 for a model without a measured or calibrated noise) */
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  GParamSpecDouble *ps = G_PARAM_SPEC_DOUBLE (g_object_class_find_property (
          G_OBJECT_GET_CLASS (e), "noise-exponent"));
  fail_unless (ps->minimum == -1.0 && ps->maximum == 2.0 && ps->default_value == -1.0);
  fail_unless (ball_probability (2.4, -1.0) == def, "the default is not 0.7 here");
  gst_object_unref (e);
}
GST_END_TEST;

GST_START_TEST (test_display_lighting_and_overlay)
{
  /* lighting: ball pixels coloured (not black), background black */
  GstHarness *h = harness_with ("RGB", "display", 4, NULL);
  guint8 *truth = g_malloc (FW * FH);
  GstBuffer *out = NULL;
  for (guint64 n = 0; n < 3; n++) {
    if (out)
      gst_buffer_unref (out);
    out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 160, 120, 0, n, truth));
  }
  GstVideoFrame f;
  map_out (out, "RGB", &f);
  long col_in = 0, nin = 0, col_out = 0, nout = 0;
  for (gint y = 0; y < FH; y++)
    for (gint x = 0; x < FW; x++) {
      guint8 c[3];
      frame_rgb (&f, x, y, c);
      gboolean coloured = c[0] || c[1] || c[2];
      if (truth[y * FW + x]) {
        col_in += coloured;
        nin++;
      } else {
        col_out += coloured;
        nout++;
      }
    }
  gst_video_frame_unmap (&f);
  GST_INFO ("lighting display: coloured %.3f inside, %.4f outside",
      (double) col_in / nin, (double) col_out / nout);
  fail_unless (col_in > 0.8 * nin && col_out < 0.02 * nout);
  gst_buffer_unref (out);
  gst_harness_teardown (h);

  /* overlay: the input survives except the drawn curves; the circle is green */
  h = harness_with ("RGB", "display", 1, NULL);
  GstBuffer *in = ball_buffer ("RGB", 160, 120, 0, 0, NULL);
  GstBuffer *copy = gst_buffer_copy_deep (in);
  out = gst_harness_push_and_pull (h, in);
  cs_target t;
  fail_unless (gst_cs_buffer_get_target (out, &t) && !t.lost);
  GstVideoFrame fo, fi;
  map_out (out, "RGB", &fo);
  map_out (copy, "RGB", &fi);
  long changed = 0, green = 0;
  for (gint y = 0; y < FH; y++)
    for (gint x = 0; x < FW; x++) {
      guint8 a[3], b[3];
      frame_rgb (&fo, x, y, a);
      frame_rgb (&fi, x, y, b);
      if (memcmp (a, b, 3))
        changed++;
      if (a[0] == 0 && a[1] == 255 && a[2] == 0)
        green++;
    }
  /* a pixel on the fitted circle, straight right of the centre */
  int gx = (int) lround (t.cx + t.radius), gy = (int) lround (t.cy);
  guint8 c[3];
  frame_rgb (&fo, gx, gy, c);
  gst_video_frame_unmap (&fo);
  gst_video_frame_unmap (&fi);
  GST_INFO ("overlay: %ld pixels changed, %ld green", changed, green);
  fail_unless (c[0] == 0 && c[1] == 255 && c[2] == 0, "no circle at %d,%d", gx, gy);
  fail_unless (green > 100 && changed < 0.05 * FW * FH);
  gst_buffer_unref (out);
  gst_buffer_unref (copy);
  g_free (truth);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Messages on a bus, throttled by message-interval, fields filled. */
GST_START_TEST (test_messages)
{
  GstHarness *h = harness_with ("RGB", "message-interval", 2, NULL);
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (h->element, bus);
  for (guint64 n = 0; n < 6; n++)
    gst_buffer_unref (gst_harness_push_and_pull (h, ball_buffer ("RGB", 120, 100, 3, n,
                NULL)));
  int count = 0;
  GstMessage *msg;
  while ((msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT))) {
    const GstStructure *s = gst_message_get_structure (msg);
    if (gst_structure_has_name (s, "colorclassify")) {
      guint64 ts, rt, st, dur, frame;
      gboolean lost = TRUE;
      gdouble cx, cy, radius;
      fail_unless (gst_structure_get (s, "timestamp", G_TYPE_UINT64, &ts,
              "running-time", G_TYPE_UINT64, &rt, "stream-time", G_TYPE_UINT64, &st,
              "duration", G_TYPE_UINT64, &dur, "frame", G_TYPE_UINT64, &frame,
              "lost", G_TYPE_BOOLEAN, &lost, "cx", G_TYPE_DOUBLE, &cx,
              "cy", G_TYPE_DOUBLE, &cy, "radius", G_TYPE_DOUBLE, &radius, NULL));
      fail_unless (gst_structure_has_field (s, "confidence") &&
          gst_structure_has_field (s, "p-o") && gst_structure_has_field (s, "lighting")
          && gst_structure_has_field (s, "window-width")
          && gst_structure_has_field (s, "sigma-x"));
      fail_unless_equals_uint64 (frame % 2, 0);
      fail_unless_equals_uint64 (ts, (frame - 1) * GST_SECOND / 30);
      fail_unless_equals_uint64 (rt, ts);
      fail_unless_equals_uint64 (dur, GST_SECOND / 30);
      fail_if (lost);
      fail_unless (hypot (cx - 120, cy - 100) < 2.0, "message centre %.1f,%.1f", cx, cy);
      count++;
    }
    gst_message_unref (msg);
  }
  fail_unless_equals_int (count, 3);

  /* 0 = no messages */
  g_object_set (h->element, "message-interval", 0, NULL);
  for (guint64 n = 6; n < 9; n++)
    gst_buffer_unref (gst_harness_push_and_pull (h, ball_buffer ("RGB", 120, 100, 3, n,
                NULL)));
  fail_unless (gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT) == NULL);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Search window: mark mode (process only the rect), crop mode (offsets). */
GST_START_TEST (test_search_window)
{
  GstHarness *h = harness_with ("RGB", NULL);
  /* mark mode, window on the ball */
  GstBuffer *b = ball_buffer ("RGB", 200, 130, 0, 0, NULL);
  GstCsWindow w = { {140, 70, 120, 120}, 0, 0, FW, FH, FALSE };
  gst_cs_buffer_add_window_meta (b, &w);
  GstBuffer *out = gst_harness_push_and_pull (h, b);
  cs_target t;
  fail_unless (gst_cs_buffer_get_target (out, &t));
  fail_if (t.lost);
  fail_unless (hypot (t.cx - 200, t.cy - 130) < 2.0);
  gst_buffer_unref (out);
  /* mark mode, window away from the ball: nothing there */
  b = ball_buffer ("RGB", 200, 130, 0, 1, NULL);
  GstCsWindow w2 = { {0, 0, 90, 90}, 0, 0, FW, FH, FALSE };
  gst_cs_buffer_add_window_meta (b, &w2);
  out = gst_harness_push_and_pull (h, b);
  fail_unless (gst_cs_buffer_get_target (out, &t));
  fail_unless (t.lost);
  gst_buffer_unref (out);
  gst_harness_teardown (h);

  /* crop mode: a 160x120 crop at (100, 60) of a 320x240 frame */
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  g_object_set (e, "model", model_path, NULL);
  h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  gst_harness_set_src_caps_str (h, "video/x-raw,format=RGB,width=160,height=120,"
      "framerate=30/1");
  for (guint64 n = 0; n < 3; n++) {
    synth_scene s;
    /* the ball at full-frame (180, 125) = crop (80, 65) */
    scene_for (&s, 160, 120, 80, 65, 0, 300u + n);
    b = render_buffer ("RGB", &s, NULL, n);
    GstCsWindow wc = { {100, 60, 160, 120}, 100, 60, FW, FH, FALSE };
    gst_cs_buffer_add_window_meta (b, &wc);
    out = gst_harness_push_and_pull (h, b);
    fail_unless (gst_cs_buffer_get_target (out, &t));
    fail_if (t.lost);
    fail_unless (hypot (t.cx - 180, t.cy - 125) < 2.0, "crop: %.1f,%.1f", t.cx, t.cy);
    fail_unless (t.bbox.x >= 100 && t.bbox.y >= 60);
    gst_buffer_unref (out);
  }
  gst_harness_teardown (h);
}
GST_END_TEST;

/* The window-feedback event is forwarded upstream unchanged. */
GST_START_TEST (test_feedback_event)
{
  GstHarness *h = harness_with ("RGB", NULL);
  gst_buffer_unref (gst_harness_push_and_pull (h, ball_buffer ("RGB", 160, 120, 0, 0,
              NULL)));
  GstCsWindowFeedback fb = { FALSE, 160, 120, 20, 20, 40, 12.5, -3.0, 0 };
  fail_unless (gst_harness_push_upstream_event (h, gst_cs_window_feedback_event_new (&fb)));
  GstEvent *ev;
  gboolean seen = FALSE;
  while ((ev = gst_harness_try_pull_upstream_event (h))) {
    GstCsWindowFeedback got;
    if (gst_cs_window_feedback_event_parse (ev, &got)) {
      fail_unless (got.shift_x == 12.5 && got.shift_y == -3.0 && got.cx == 160);
      seen = TRUE;
    }
    gst_event_unref (ev);
  }
  fail_unless (seen);
  /* the ball moved with the commanded motion: still found where it is */
  GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 172.5, 117, 0, 1,
          NULL));
  cs_target t;
  fail_unless (gst_cs_buffer_get_target (out, &t) && !t.lost);
  fail_unless (hypot (t.cx - 172.5, t.cy - 117) < 2.0);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Properties changed while PLAYING from another thread; buffers keep flowing. */
GST_START_TEST (test_stress_properties)
{
  GstHarness *h = harness_with ("RGB", "message-interval", 0, NULL);
  /* two threads per property with different values, so the value keeps changing */
  GValue thr_lo = G_VALUE_INIT, thr_hi = G_VALUE_INIT, d_mask = G_VALUE_INIT,
      d_over = G_VALUE_INIT, area = G_VALUE_INIT;
  g_value_init (&thr_lo, G_TYPE_DOUBLE);
  g_value_set_double (&thr_lo, 0.3);
  g_value_init (&thr_hi, G_TYPE_DOUBLE);
  g_value_set_double (&thr_hi, 0.8);
  GType dt = g_type_from_name ("GstColorClassifyDisplay");
  fail_unless (dt != 0);
  g_value_init (&d_mask, dt);
  g_value_set_enum (&d_mask, 2);
  g_value_init (&d_over, dt);
  g_value_set_enum (&d_over, 1);
  g_value_init (&area, G_TYPE_INT);
  g_value_set_int (&area, 50);
  GstHarnessThread *th[5];
  th[0] = gst_harness_stress_property_start_full (h, "threshold", &thr_lo, 100);
  th[1] = gst_harness_stress_property_start_full (h, "threshold", &thr_hi, 130);
  th[2] = gst_harness_stress_property_start_full (h, "display", &d_mask, 100);
  th[3] = gst_harness_stress_property_start_full (h, "display", &d_over, 170);
  th[4] = gst_harness_stress_property_start_full (h, "min-area", &area, 1000);
  int found = 0;
  for (guint64 n = 0; n < 20; n++) {
    GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 150, 110, 0, n,
            NULL));
    cs_target t;
    fail_unless (out && gst_cs_buffer_get_target (out, &t));
    found += !t.lost;
    gst_buffer_unref (out);
  }
  guint changes = 0;
  for (int i = 0; i < 5; i++)
    changes += gst_harness_stress_thread_stop (th[i]);
  GST_INFO ("stress: %u property sets", changes);
  fail_unless (changes > 20);
  GST_INFO ("stress: target found in %d/20 frames", found);
  fail_unless (found >= 15);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* A higher threshold can only shrink the classified region (live, no restart). */
GST_START_TEST (test_threshold_live)
{
  GstHarness *h = harness_with ("RGB", NULL);
  double area[3];
  const double thr[3] = { 0.2, 0.5, 0.95 };
  for (int k = 0; k < 3; k++) {
    g_object_set (h->element, "threshold", thr[k], NULL);
    GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 150, 110, 0, 0,
            NULL));
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t));
    area[k] = t.lost ? 0 : t.area;
    gst_buffer_unref (out);
  }
  GST_INFO ("area at threshold 0.2/0.5/0.95: %.0f %.0f %.0f", area[0], area[1], area[2]);
  fail_unless (area[0] >= area[1] && area[1] >= area[2]);
  fail_unless (area[1] > 0.8 * G_PI * 40 * 40);
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Blob settings applied live: min-area above the ball's area loses it, the fit
 * choice shows in the record (circle only: axes = radius). */
GST_START_TEST (test_blob_settings_live)
{
  GstHarness *h = harness_with ("RGB", NULL);
  cs_target t;
  GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 150, 110, 0, 0, NULL));
  fail_unless (gst_cs_buffer_get_target (out, &t) && !t.lost);
  fail_unless (fabs (t.major - t.radius) > 1e-9 || fabs (t.minor - t.radius) > 1e-9);
  gst_buffer_unref (out);
  g_object_set (h->element, "min-area", 10000, NULL);
  out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 150, 110, 0, 1, NULL));
  fail_unless (gst_cs_buffer_get_target (out, &t) && t.lost);
  gst_buffer_unref (out);
  g_object_set (h->element, "min-area", 20, "morphology-radius", 3, NULL);
  gst_util_set_object_arg (G_OBJECT (h->element), "fit", "circle");
  out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 150, 110, 0, 2, NULL));
  fail_unless (gst_cs_buffer_get_target (out, &t) && !t.lost);
  fail_unless (hypot (t.cx - 150, t.cy - 110) < 2.0);
  fail_unless_equals_float (t.major, t.radius);
  fail_unless_equals_float (t.minor, t.radius);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}
GST_END_TEST;

GST_START_TEST (test_state_changes)
{
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  g_object_set (e, "model", model_path, NULL);
  const GstState seq[] = { GST_STATE_READY, GST_STATE_PAUSED, GST_STATE_PLAYING,
    GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_NULL, GST_STATE_PLAYING,
    GST_STATE_NULL, GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_PLAYING,
    GST_STATE_NULL
  };
  for (guint i = 0; i < G_N_ELEMENTS (seq); i++)
    fail_unless (gst_element_set_state (e, seq[i]) == GST_STATE_CHANGE_SUCCESS,
        "to %s", gst_element_state_get_name (seq[i]));
  gst_object_unref (e);

  /* and with data flowing in between */
  GstHarness *h = harness_with ("RGB", NULL);
  for (int k = 0; k < 3; k++) {
    GstBuffer *out = gst_harness_push_and_pull (h, ball_buffer ("RGB", 150, 110, 0, k,
            NULL));
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t) && !t.lost);
    gst_buffer_unref (out);
    fail_unless (gst_element_set_state (h->element, GST_STATE_READY) ==
        GST_STATE_CHANGE_SUCCESS);
    fail_unless (gst_element_set_state (h->element, GST_STATE_PLAYING) ==
        GST_STATE_CHANGE_SUCCESS);
  }
  gst_harness_teardown (h);
}
GST_END_TEST;

/* Going to PAUSED with `path` as model must fail with RESOURCE/SETTINGS naming it. */
static void
expect_model_error (const gchar * path, const gchar * must_contain)
{
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (e, bus);
  g_object_set (e, "model", path, NULL);
  fail_unless (gst_element_set_state (e, GST_STATE_PAUSED) == GST_STATE_CHANGE_FAILURE);
  GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  fail_unless (msg != NULL, "no error message for %s", path ? path : "(null)");
  GError *err = NULL;
  gchar *dbg = NULL;
  gst_message_parse_error (msg, &err, &dbg);
  GST_INFO ("error for %s: %s / %s", path, err->message, dbg);
  fail_unless (err->domain == GST_RESOURCE_ERROR);
  fail_unless_equals_int (err->code, GST_RESOURCE_ERROR_SETTINGS);
  if (path)
    fail_unless (strstr (err->message, path) != NULL, "message: %s", err->message);
  if (must_contain)
    fail_unless (dbg && strstr (dbg, must_contain) != NULL, "debug: %s", dbg);
  g_error_free (err);
  g_free (dbg);
  gst_message_unref (msg);
  gst_element_set_state (e, GST_STATE_NULL);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_object_unref (e);
}

GST_START_TEST (test_missing_and_corrupt_model)
{
  learn_model_once ();
  gchar *missing = g_build_filename (tmp_dir, "does-not-exist.csm", NULL);
  expect_model_error (missing, missing);
  gchar *corrupt = g_build_filename (tmp_dir, "corrupt.csm", NULL);
  fail_unless (g_file_set_contents (corrupt, "colorservo-model 1\nthis is not a model\n\x01\x02",
          -1, NULL));
  expect_model_error (corrupt, corrupt);
  /* truncated copy of a real model */
  gchar *text = NULL;
  gsize len = 0;
  fail_unless (g_file_get_contents (model_path, &text, &len, NULL));
  gchar *trunc = g_build_filename (tmp_dir, "truncated.csm", NULL);
  fail_unless (g_file_set_contents (trunc, text, len / 2, NULL));
  expect_model_error (trunc, trunc);
  expect_model_error (NULL, NULL);
  g_free (text);
  g_free (missing);
  g_free (corrupt);
  g_free (trunc);
}
GST_END_TEST;

/* Learn mode with no model file yet: learns, writes a loadable model, posts
 * "colorservo-learned", then classifies with it. */
GST_START_TEST (test_learn_mode)
{
  learn_model_once ();
  gchar *path = g_build_filename (tmp_dir, "learned.csm", NULL);
  g_unlink (path);
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  g_object_set (e, "model", path, "learn", TRUE, "learn-region", "140,100,40,40",
      "learn-frames", 40, "message-interval", 0, NULL);
  gchar *region = NULL;
  g_object_get (e, "learn-region", &region, NULL);
  fail_unless_equals_string (region, "140,100,40,40");
  g_free (region);
  /* malformed regions are refused, the previous one is kept */
  const gchar *bad_regions[] = { "1,2,3", "10,10,-5,4", "a,b,c,d", "1,2,3,4,5", "-1,0,4,4" };
  for (guint i = 0; i < G_N_ELEMENTS (bad_regions); i++) {
    g_object_set (e, "learn-region", bad_regions[i], NULL);
    g_object_get (e, "learn-region", &region, NULL);
    fail_unless_equals_string (region, "140,100,40,40");
    g_free (region);
  }
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (e, bus);
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_harness_set_src_caps_str (h, "video/x-raw,format=BGRx,width=320,height=240,"
      "framerate=30/1");
  guint64 n = 0;
  gboolean learned = FALSE;
  for (; n < 60 && !learned; n++) {
    synth_scene s;
    scene_for (&s, FW, FH, 160, 120, (int) (n % 4), 900u + n);
    s.light.intensity *= 0.8 + 0.4 * ((n * 37) % 11) / 10.0;
    GstBuffer *out = gst_harness_push_and_pull (h, render_buffer ("BGRx", &s, NULL, n));
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t));
    gst_buffer_unref (out);
    GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT);
    if (msg) {
      const GstStructure *st = gst_message_get_structure (msg);
      if (gst_structure_has_name (st, "colorservo-learned")) {
        fail_unless_equals_string (gst_structure_get_string (st, "path"), path);
        gint frames = 0, conds = 0;
        fail_unless (gst_structure_get_int (st, "frames", &frames));
        fail_unless (gst_structure_get_int (st, "conditions", &conds));
        fail_unless (frames == 40 && conds >= 1, "frames %d conditions %d", frames,
            conds);
        learned = TRUE;
      }
      gst_message_unref (msg);
    } else {
      fail_if (t.lost == FALSE, "target reported while learning");
    }
  }
  fail_unless (learned, "no colorservo-learned message after %d frames", (int) n);
  fail_unless (n <= 45, "learning took %d frames", (int) n);
  gboolean learn = TRUE;
  g_object_get (e, "learn", &learn, NULL);
  fail_if (learn);
  cs_model m;
  char *err = NULL;
  fail_unless_equals_int (cs_model_load (path, &m, &err), CS_OK);
  fail_unless (m.n_conditions >= 1);
  /* now it classifies */
  int found = 0;
  for (int k = 0; k < 4; k++, n++) {
    synth_scene s;
    scene_for (&s, FW, FH, 200, 140, k, 1900u + n);
    GstBuffer *out = gst_harness_push_and_pull (h, render_buffer ("BGRx", &s, NULL, n));
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t));
    if (!t.lost && hypot (t.cx - 200, t.cy - 140) < 2.0)
      found++;
    gst_buffer_unref (out);
  }
  fail_unless (found >= 3, "learned model found the ball in %d/4 frames", found);
  gst_element_set_bus (e, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
  gst_object_unref (e);
  g_free (path);
}
GST_END_TEST;

/* Online update (eq. 13): the light drifts from neutral to one the model never saw.
 * Returns the frames (of the last `tail`) where the ball is found, and the number
 * of conditions the update replaced. */
static int
run_light_ramp (gboolean update, const double end_gain[3], int frames, int tail,
    guint * updates)
{
  GstHarness *h = harness_with ("RGB", "update", update, "update-interval", 1,
      "message-interval", 1, NULL);
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (h->element, bus);
  int found = 0;
  for (int n = 0; n < frames; n++) {
    double a = MIN (1.0, (double) n / (frames - tail));
    synth_scene s;
    scene_for (&s, FW, FH, 160, 120, 0, 700u + n);
    s.light = synth_light_rgb (1 + a * (end_gain[0] - 1), 1 + a * (end_gain[1] - 1),
        1 + a * (end_gain[2] - 1), 0.85);
    GstBuffer *out = gst_harness_push_and_pull (h, render_buffer ("RGB", &s, NULL, n));
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t));
    gboolean ok = !t.lost && hypot (t.cx - 160, t.cy - 120) < 2.0 && t.area > 0.7 *
        G_PI * 40 * 40;
    if (n >= frames - tail)
      found += ok;
    GST_DEBUG ("update=%d frame %d: lost %d area %.0f centre %.1f,%.1f", update, n,
        t.lost, t.area, t.cx, t.cy);
    gst_buffer_unref (out);
  }
  *updates = 0;
  GstMessage *msg;
  while ((msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT))) {
    const GstStructure *st = gst_message_get_structure (msg);
    if (gst_structure_has_name (st, "colorclassify"))
      gst_structure_get_uint (st, "updates", updates);
    gst_message_unref (msg);
  }
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
  return found;
}

GST_START_TEST (test_online_update)
{
  const double end_gain[3] = { 0.55, 1.0, 0.45 };
  guint up_on, up_off;
  int on = run_light_ramp (TRUE, end_gain, 60, 8, &up_on);
  /* (the run without update is the slow half; valgrind only checks the other) */
  int off = g_getenv ("CS_UNDER_VALGRIND") ? 0 : run_light_ramp (FALSE, end_gain, 60, 8,
      &up_off);
  if (g_getenv ("CS_UNDER_VALGRIND"))
    up_off = 0;
  GST_INFO ("online update under a new light: found %d/8 with update (%u conditions "
      "replaced), %d/8 without", on, up_on, off);
  fail_unless_equals_int (up_off, 0);
  fail_unless (up_on >= 1);
  fail_unless (on >= 7);
  fail_unless (on > off);
}
GST_END_TEST;

/* Cost per frame (figures only, no pass/fail on time): 640x480, ball r = 40. */
GST_START_TEST (test_throughput)
{
  if (g_getenv ("CS_UNDER_VALGRIND"))
    return;
  learn_model_once ();
  const gchar *fits[] = { "ellipse", "circle", "both" };
  for (guint f = 0; f < G_N_ELEMENTS (fits); f++) {
    GstElement *e = gst_element_factory_make ("colorclassify", NULL);
    gst_util_set_object_arg (G_OBJECT (e), "fit", fits[f]);
    g_object_set (e, "model", model_path, "message-interval", 0, NULL);
    GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
    gst_object_unref (e);
    gst_harness_set_src_caps_str (h, "video/x-raw,format=RGB,width=640,height=480,"
        "framerate=30/1");
    const int n = 15;
    GstBuffer *bufs[15];
    for (int k = 0; k < n; k++) {
      synth_scene s;
      scene_for (&s, 640, 480, 300 + 3 * k, 240, 0, 40u + k);
      bufs[k] = render_buffer ("RGB", &s, NULL, k);
    }
    gint64 t0 = g_get_monotonic_time ();
    int found = 0;
    for (int k = 0; k < n; k++) {
      GstBuffer *out = gst_harness_push_and_pull (h, bufs[k]);
      cs_target t;
      found += gst_cs_buffer_get_target (out, &t) && !t.lost;
      gst_buffer_unref (out);
    }
    double ms = (g_get_monotonic_time () - t0) / 1000.0 / n;
    g_print ("colorclassify 640x480 fit=%s: %.2f ms/frame (%.0f fps), found %d/%d\n",
        fits[f], ms, 1000.0 / ms, found, n);
    fail_unless (found == n);
    gst_harness_teardown (h);
  }
}
GST_END_TEST;

/* ---- the frame pool (huge-pages) ----------------------------------------------- */

#define HUGE_PAGE ((guintptr) 2 << 20)

/* An upstream's allocation query for caps_str, sent from the harness into its element
 * (which must answer it). */
static GstQuery *
query_allocation (GstHarness * h, const gchar * caps_str)
{
  GstCaps *caps = gst_caps_from_string (caps_str);
  GstQuery *q = gst_query_new_allocation (caps, TRUE);
  gst_caps_unref (caps);
  fail_unless (gst_pad_peer_query (h->srcpad, q), "allocation query not answered");
  return q;
}

/* Checks that the first pool of q is a video pool of frame memory configured for
 * size-byte buffers, that its buffers' memory is ours, aligned to `align` (+1) bytes,
 * and that the first allocation param is our allocator. */
static void
check_frame_pool (GstQuery * q, gsize size, guintptr align)
{
  fail_unless (gst_query_get_n_allocation_pools (q) >= 1);
  GstBufferPool *pool = NULL;
  guint psize, min, max;
  gst_query_parse_nth_allocation_pool (q, 0, &pool, &psize, &min, &max);
  fail_unless (pool != NULL);
  fail_unless (GST_IS_VIDEO_BUFFER_POOL (pool));
  fail_unless_equals_int (psize, size);
  GstStructure *config = gst_buffer_pool_get_config (pool);
  GstAllocator *alloc = NULL;         /* transfer none */
  fail_unless (gst_buffer_pool_config_get_allocator (config, &alloc, NULL));
  GstAllocator *ours = gst_allocator_find ("colorservo-frame");
  fail_unless (ours != NULL, "colorservo-frame allocator not registered");
  fail_unless (alloc == ours, "pool allocator is %s", alloc ? GST_OBJECT_NAME (alloc) : "NULL");
  gst_structure_free (config);

  fail_unless (gst_query_get_n_allocation_params (q) >= 1);
  GstAllocator *palloc = NULL;
  gst_query_parse_nth_allocation_param (q, 0, &palloc, NULL);
  fail_unless (palloc == ours);
  gst_object_unref (palloc);

  fail_unless (gst_buffer_pool_set_active (pool, TRUE));
  GstBuffer *bufs[3];
  for (int i = 0; i < 3; i++) {
    fail_unless_equals_int (gst_buffer_pool_acquire_buffer (pool, &bufs[i], NULL),
        GST_FLOW_OK);
    fail_unless_equals_int (gst_buffer_n_memory (bufs[i]), 1);
    GstMemory *mem = gst_buffer_peek_memory (bufs[i], 0);
    fail_unless (is_frame_memory (mem));
    fail_unless_equals_string (mem->allocator->mem_type, "CsFrameMemory");
    GstMapInfo map;
    fail_unless (gst_buffer_map (bufs[i], &map, GST_MAP_READWRITE));
    fail_unless (map.size == size);
    fail_unless (((guintptr) map.data & (align - 1)) == 0, "%p not %#" G_GINTPTR_MODIFIER
        "x-aligned", map.data, align);
    /* plain memory: writable everywhere, zeroed by the allocator */
    fail_unless (map.data[0] == 0 && map.data[size - 1] == 0);
    memset (map.data, 0xa5, size);
    gst_buffer_unmap (bufs[i], &map);
  }
  /* copies (make_writable on a shared frame) and shares stay frame memory */
  GstBuffer *copy = gst_buffer_copy_deep (bufs[0]);
  GstMemory *cm = gst_buffer_peek_memory (copy, 0);
  fail_unless (is_frame_memory (cm));
  fail_unless (gst_memory_get_sizes (cm, NULL, NULL) == size);
  GstMapInfo map;
  fail_unless (gst_buffer_map (copy, &map, GST_MAP_READ));
  fail_unless (map.data[0] == 0xa5 && map.data[size - 1] == 0xa5);
  gst_buffer_unmap (copy, &map);
  GstMemory *sub = gst_memory_share (gst_buffer_peek_memory (bufs[1], 0), 16, 64);
  fail_unless (is_frame_memory (sub));
  fail_unless (gst_memory_map (sub, &map, GST_MAP_READ));
  fail_unless (map.size == 64 && map.data[0] == 0xa5);
  gst_memory_unmap (sub, &map);
  gst_memory_unref (sub);
  gst_buffer_unref (copy);
  for (int i = 0; i < 3; i++)
    gst_buffer_unref (bufs[i]);
  fail_unless (gst_buffer_pool_set_active (pool, FALSE));
  gst_object_unref (pool);
  gst_object_unref (ours);
}

/* No pool in q is of frame memory, nor is the first allocation param's allocator. */
static void
check_no_frame_pool (GstQuery * q)
{
  GstAllocator *ours = gst_allocator_find ("colorservo-frame");
  for (guint i = 0; i < gst_query_get_n_allocation_pools (q); i++) {
    GstBufferPool *pool = NULL;
    gst_query_parse_nth_allocation_pool (q, i, &pool, NULL, NULL, NULL);
    if (!pool)
      continue;
    GstStructure *config = gst_buffer_pool_get_config (pool);
    GstAllocator *alloc = NULL;       /* transfer none */
    gst_buffer_pool_config_get_allocator (config, &alloc, NULL);
    fail_if (ours && alloc == ours, "pool %u is of frame memory", i);
    gst_structure_free (config);
    gst_object_unref (pool);
  }
  for (guint i = 0; i < gst_query_get_n_allocation_params (q); i++) {
    GstAllocator *alloc = NULL;
    gst_query_parse_nth_allocation_param (q, i, &alloc, NULL);
    fail_if (ours && alloc == ours, "allocation param %u is the frame allocator", i);
    if (alloc)
      gst_object_unref (alloc);
  }
  if (ours)
    gst_object_unref (ours);
}

/* A negotiated colorclassify harness for caps; with meta, the harness (downstream)
 * says it reads the video meta. */
static GstHarness *
pool_harness (const gchar * caps, gboolean huge_pages, gboolean meta)
{
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  fail_unless (e != NULL);
  g_object_set (e, "model", model_path, "huge-pages", huge_pages, NULL);
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  if (meta)
    gst_harness_add_propose_allocation_meta (h, GST_VIDEO_META_API_TYPE, NULL);
  gst_harness_set_src_caps_str (h, caps);
  return h;
}

/* colorclassify answers upstream's allocation query with a pool of frame memory:
 * 2 MiB-aligned for a 1.2 MB 640x480 RGBx frame (huge pages), 64-byte aligned for a
 * 300 KB 320x240 one; downstream's answer (its param, a meta it reads) is kept after
 * ours. huge-pages=false restores the plain in-place answer. */
GST_START_TEST (test_frame_pool)
{
  static const struct
  {
    gint w, h;
    guintptr align;
  } sizes[] = { {640, 480, HUGE_PAGE}, {320, 240, 64} };
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  gboolean huge = FALSE;
  g_object_get (e, "huge-pages", &huge, NULL);
  fail_unless (huge, "huge-pages defaults to true");
  gst_object_unref (e);
  for (guint k = 0; k < G_N_ELEMENTS (sizes); k++) {
    gchar *caps = g_strdup_printf (CAPS_FMT, "RGBx", sizes[k].w, sizes[k].h);
    const gsize size = (gsize) sizes[k].w * sizes[k].h * 4;
    GstHarness *h = pool_harness (caps, TRUE, TRUE);
    GstQuery *q = query_allocation (h, caps);
    check_frame_pool (q, size, sizes[k].align);
    fail_unless (gst_query_find_allocation_meta (q, GST_VIDEO_META_API_TYPE, NULL));
    /* the harness's own param (NULL allocator: system memory) comes after ours */
    fail_unless_equals_int (gst_query_get_n_allocation_params (q), 2);
    gst_query_unref (q);
    gst_harness_teardown (h);

    /* a downstream that does not read the video meta: none is proposed upstream */
    h = pool_harness (caps, TRUE, FALSE);
    q = query_allocation (h, caps);
    check_frame_pool (q, size, sizes[k].align);
    fail_if (gst_query_find_allocation_meta (q, GST_VIDEO_META_API_TYPE, NULL));
    gst_query_unref (q);
    gst_harness_teardown (h);

    h = pool_harness (caps, FALSE, TRUE);
    q = query_allocation (h, caps);
    check_no_frame_pool (q);
    fail_unless_equals_int (gst_query_get_n_allocation_pools (q), 0);
    fail_unless (gst_query_find_allocation_meta (q, GST_VIDEO_META_API_TYPE, NULL));
    gst_query_unref (q);
    gst_harness_teardown (h);
    g_free (caps);
  }
}
GST_END_TEST;

/* A downstream offering memory of its own kind (here: an allocator whose memory is
 * not system memory, as a display sink's zero-copy pool or GL memory) keeps its
 * answer first: colorclassify adds no pool of its own in front of it. */
GST_START_TEST (test_frame_pool_keeps_special_downstream)
{
  gchar *caps = g_strdup_printf (CAPS_FMT, "RGBx", 640, 480);
  GstHarness *h = pool_harness (caps, TRUE, TRUE);
  GstAllocator *special = gst_allocator_find ("colorservo-frame");
  fail_unless (special != NULL);
  fail_if (g_strcmp0 (special->mem_type, GST_ALLOCATOR_SYSMEM) == 0);
  GstAllocationParams params;
  gst_allocation_params_init (&params);
  gst_harness_set_propose_allocator (h, special, &params);   /* takes the ref */
  GstQuery *q = query_allocation (h, caps);
  fail_unless_equals_int (gst_query_get_n_allocation_pools (q), 0);
  fail_unless_equals_int (gst_query_get_n_allocation_params (q), 1);
  GstAllocator *down0 = NULL;
  gst_query_parse_nth_allocation_param (q, 0, &down0, NULL);
  fail_unless (down0 != NULL && g_strcmp0 (down0->mem_type, special->mem_type) == 0);
  gst_object_unref (down0);
  gst_query_unref (q);
  gst_harness_teardown (h);

  /* a plain system-memory allocator downstream: ours goes in front of it */
  h = pool_harness (caps, TRUE, TRUE);
  gst_harness_set_propose_allocator (h, gst_allocator_find (NULL), &params);
  q = query_allocation (h, caps);
  check_frame_pool (q, (gsize) 640 * 480 * 4, HUGE_PAGE);
  fail_unless_equals_int (gst_query_get_n_allocation_params (q), 2);
  gst_query_unref (q);
  gst_harness_teardown (h);
  g_free (caps);
}
GST_END_TEST;

/* The answer to an allocation query for caps sent into "before ! colorclassify
 * props model=…" (a parsed harness, torn down again). */
static GstQuery *
chain_query (const gchar * before, const gchar * props, const gchar * caps)
{
  gchar *desc = g_strdup_printf ("%s ! colorclassify %s model=\"%s\"", before, props,
      model_path);
  GstHarness *h = gst_harness_new_parse (desc);
  g_free (desc);
  gst_harness_set_src_caps_str (h, caps);
  GstQuery *q = query_allocation (h, caps);
  gst_harness_teardown (h);
  return q;
}

/* The allocation query passes windowcrop in mark mode (in place) and reaches
 * colorclassify; in crop mode windowcrop answers for its own full-frame input, and
 * colorclassify's pool (for the crop) is not offered upstream. */
GST_START_TEST (test_frame_pool_through_windowcrop)
{
  learn_model_once ();
  gchar *caps = g_strdup_printf (CAPS_FMT, "RGBx", 640, 480);
  GstQuery *q = chain_query ("windowcrop mode=mark", "", caps);
  check_frame_pool (q, 640 * 480 * 4, HUGE_PAGE);
  gst_query_unref (q);

  q = chain_query ("windowcrop mode=mark", "huge-pages=false", caps);
  check_no_frame_pool (q);
  gst_query_unref (q);

  /* windowcrop answers itself (GstBaseTransform: the metas only, no pool) */
  q = chain_query ("windowcrop mode=crop crop-width=320 crop-height=240", "", caps);
  check_no_frame_pool (q);
  fail_unless_equals_int (gst_query_get_n_allocation_pools (q), 0);
  gst_query_unref (q);
  g_free (caps);
}
GST_END_TEST;

static GstPadProbeReturn
count_frame_buffers (GstPad * pad, GstPadProbeInfo * info, gpointer user)
{
  guint *n = user;              /* [buffers, of frame memory, huge-page aligned] */
  GstBuffer *b = GST_PAD_PROBE_INFO_BUFFER (info);
  (void) pad;
  n[0]++;
  if (gst_buffer_n_memory (b) == 1 && is_frame_memory (gst_buffer_peek_memory (b, 0))) {
    n[1]++;
    GstMapInfo map;
    if (gst_buffer_map (b, &map, GST_MAP_READ)) {
      if (((guintptr) map.data & (HUGE_PAGE - 1)) == 0)
        n[2]++;
      gst_buffer_unmap (b, &map);
    }
  }
  return GST_PAD_PROBE_OK;
}

/* videotestsrc ! windowcrop ! colorclassify ! fakesink: the source fills
 * colorclassify's pool, so every frame colorclassify gets is frame memory (huge-page
 * aligned for 640x480 RGBx); with huge-pages=false none is. */
GST_START_TEST (test_frame_pool_pipeline)
{
  static const struct
  {
    gint w, h;
    gboolean huge_pages, aligned;
  } runs[] = { {320, 240, TRUE, FALSE}, {640, 480, TRUE, TRUE}, {320, 240, FALSE, FALSE} };
  learn_model_once ();
  const guint frames = 10;
  for (guint k = 0; k < G_N_ELEMENTS (runs); k++) {
    gchar *desc = g_strdup_printf ("videotestsrc num-buffers=%u ! "
        "video/x-raw,format=RGBx,width=%d,height=%d ! windowcrop ! "
        "colorclassify name=cc huge-pages=%s message-interval=0 model=\"%s\" ! "
        "fakesink", frames, runs[k].w, runs[k].h, runs[k].huge_pages ? "true" : "false",
        model_path);
    GError *err = NULL;
    GstElement *p = gst_parse_launch (desc, &err);
    fail_unless (p != NULL && err == NULL, "%s: %s", desc, err ? err->message : "");
    g_free (desc);
    GstElement *cc = gst_bin_get_by_name (GST_BIN (p), "cc");
    GstPad *sink = gst_element_get_static_pad (cc, "sink");
    guint n[3] = { 0, 0, 0 };
    gst_pad_add_probe (sink, GST_PAD_PROBE_TYPE_BUFFER, count_frame_buffers, n, NULL);
    gst_object_unref (sink);
    gst_object_unref (cc);
    run_to_eos (p, 30 * GST_SECOND);
    gst_object_unref (p);
    fail_unless_equals_int (n[0], frames);
    fail_unless_equals_int (n[1], runs[k].huge_pages ? frames : 0);
    if (runs[k].aligned)
      fail_unless_equals_int (n[2], frames);
  }
}
GST_END_TEST;

typedef struct
{
  GstElement *windowcrop;
  guint n, switch_at;
  gboolean frame[64];           /* per upstream buffer: frame memory */
  guint cc_n;
  gboolean cc_frame[64];        /* per buffer colorclassify got: frame memory */
} ModeSwitch;

static GstPadProbeReturn
upstream_buffer (GstPad * pad, GstPadProbeInfo * info, gpointer user)
{
  ModeSwitch *m = user;
  GstBuffer *b = GST_PAD_PROBE_INFO_BUFFER (info);
  (void) pad;
  if (m->n < G_N_ELEMENTS (m->frame))
    m->frame[m->n] = is_frame_memory (gst_buffer_peek_memory (b, 0));
  if (++m->n == m->switch_at)
    g_object_set (m->windowcrop, "mode", 0 /* mark */ , NULL);
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
cc_buffer (GstPad * pad, GstPadProbeInfo * info, gpointer user)
{
  ModeSwitch *m = user;
  (void) pad;
  if (m->cc_n < G_N_ELEMENTS (m->cc_frame))
    m->cc_frame[m->cc_n] =
        is_frame_memory (gst_buffer_peek_memory (GST_PAD_PROBE_INFO_BUFFER (info), 0));
  m->cc_n++;
  return GST_PAD_PROBE_OK;
}

/* windowcrop mode=crop allocates its crops from colorclassify's pool while upstream
 * keeps its own; switching to mark mode makes upstream ask again and fill
 * colorclassify's pool. */
GST_START_TEST (test_frame_pool_mode_switch)
{
  learn_model_once ();
  const guint frames = 16;
  gchar *desc = g_strdup_printf ("videotestsrc num-buffers=%u ! "
      "video/x-raw,format=RGBx,width=640,height=480 ! windowcrop name=wc mode=crop "
      "crop-width=320 crop-height=240 ! colorclassify name=cc message-interval=0 "
      "model=\"%s\" ! fakesink", frames, model_path);
  GstElement *p = gst_parse_launch (desc, NULL);
  g_free (desc);
  fail_unless (p != NULL);
  ModeSwitch m = { 0 };
  m.windowcrop = gst_bin_get_by_name (GST_BIN (p), "wc");
  m.switch_at = 6;
  GstPad *pad = gst_element_get_static_pad (m.windowcrop, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, upstream_buffer, &m, NULL);
  gst_object_unref (pad);
  GstElement *cc = gst_bin_get_by_name (GST_BIN (p), "cc");
  pad = gst_element_get_static_pad (cc, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, cc_buffer, &m, NULL);
  gst_object_unref (pad);
  gst_object_unref (cc);
  run_to_eos (p, 30 * GST_SECOND);
  gst_object_unref (m.windowcrop);
  gst_object_unref (p);
  fail_unless_equals_int (m.n, frames);
  /* crop mode: upstream's own memory, colorclassify's crops from its pool */
  fail_unless_equals_int (m.cc_n, frames);
  /* (buffer switch_at - 1, during which the mode changes, is already processed in
   * mark mode) */
  for (guint i = 0; i + 1 < m.switch_at; i++) {
    fail_if (m.frame[i], "crop mode: upstream buffer %u is frame memory", i);
    fail_unless (m.cc_frame[i], "crop mode: crop %u is not frame memory", i);
  }
  /* mark mode: a couple of frames for upstream to renegotiate, then frame memory */
  for (guint i = m.switch_at + 3; i < frames; i++) {
    fail_unless (m.frame[i], "mark mode: upstream buffer %u is not frame memory", i);
    fail_unless (m.cc_frame[i]);
  }
}
GST_END_TEST;

static Suite *
colorclassify_suite (void)
{
  Suite *s = suite_create ("colorclassify");
  TCase *tc = tcase_create ("general");
  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_loop_test (tc, test_formats_and_meta, 0, G_N_ELEMENTS (formats));
  tcase_add_test (tc, test_caps_rejected);
  tcase_add_loop_test (tc, test_display_mask, 0, 2);
  tcase_add_test (tc, test_display_probability);
  tcase_add_test (tc, test_noise_properties);
  tcase_add_test (tc, test_display_lighting_and_overlay);
  tcase_add_test (tc, test_messages);
  tcase_add_test (tc, test_search_window);
  tcase_add_test (tc, test_feedback_event);
  tcase_add_test (tc, test_stress_properties);
  tcase_add_test (tc, test_threshold_live);
  tcase_add_test (tc, test_blob_settings_live);
  tcase_add_test (tc, test_state_changes);
  tcase_add_test (tc, test_missing_and_corrupt_model);
  tcase_add_test (tc, test_learn_mode);
  tcase_add_test (tc, test_online_update);
  tcase_add_test (tc, test_throughput);
  tcase_add_test (tc, test_frame_pool);
  tcase_add_test (tc, test_frame_pool_keeps_special_downstream);
  tcase_add_test (tc, test_frame_pool_through_windowcrop);
  tcase_add_test (tc, test_frame_pool_pipeline);
  tcase_add_test (tc, test_frame_pool_mode_switch);
  return s;
}

int
main (int argc, char **argv)
{
  gst_check_init (&argc, &argv);
  /* one process for all tests: the model is learned once */
  setenv ("CK_FORK", "no", 0);
  SRunner *sr = srunner_create (colorclassify_suite ());
  srunner_set_fork_status (sr, CK_NOFORK);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  cleanup_tmp ();
  g_free (model_path);
  g_free (tmp_dir);
  return failed ? 1 : 0;
}
