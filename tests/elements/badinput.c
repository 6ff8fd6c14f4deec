/* tests/elements/badinput — robustness of colorclassify, windowcrop and targetservo
 * against bad input (issue 6): tiny and odd-sized frames with their natural strides,
 * caps changes mid-stream, all-black / all-white / noise frames, buffers shorter than
 * the caps say, and NaN / ±inf / huge values on every double property and in the
 * target / window-feedback data. Nothing may crash, and every ROI meta and control
 * command that comes out must hold finite numbers. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gstcsmeta.h"
#include "colorservo/model.h"
#include "colorservo/ptcmd.h"

/* tests/elements/meson.build does not link synth_dep: build the renderer in. */
#include "../common/synth.c"
#include "elemtest.c"
#include "elemgst.c"

#define CAPS_FMT "video/x-raw,format=%s,width=%d,height=%d,framerate=30/1"

static gchar *tmp_dir;
static gchar *model_path;

enum { FILL_BLACK, FILL_WHITE, FILL_NOISE, FILL_BALL, N_FILLS };

/* A frame of any packed RGB format with its natural (GstVideoInfo) strides. */
static GstBuffer *
make_frame (const gchar * format, gint w, gint h, int fill, guint64 n)
{
  GstVideoInfo info;
  GstVideoFrame f;
  fail_unless (gst_video_info_set_format (&info, gst_video_format_from_string (format),
          w, h));
  GstBuffer *buf = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (&info), NULL);
  guint8 *rgb = NULL;
  if (fill == FILL_BALL) {
    synth_scene s;
    synth_scene_default (&s, w, h);
    s.cx = w / 2.0;
    s.cy = h / 2.0;
    s.radius = MAX (MIN (w, h) / 6.0, 0.6);
    s.seed = 11u + (unsigned) n;
    s.light = synth_light_neutral (0.85);
    rgb = g_malloc (3 * (gsize) w * h);
    fail_unless (synth_render (&s, rgb, 3 * w, NULL, 0) == 0);
  }
  GRand *rnd = g_rand_new_with_seed (1234u + (guint32) n);
  fail_unless (gst_video_frame_map (&f, &info, buf, GST_MAP_WRITE));
  const GstVideoFormatInfo *fi = info.finfo;
  const gint bpp = GST_VIDEO_FORMAT_INFO_PSTRIDE (fi, 0);
  for (gint y = 0; y < h; y++) {
    guint8 *row = (guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0) +
        (gsize) y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0);
    for (gint x = 0; x < w; x++) {
      guint8 *p = row + (gsize) x * bpp;
      memset (p, 0xff, bpp);
      for (int c = 0; c < 3; c++) {
        guint8 v;
        switch (fill) {
          case FILL_BLACK:
            v = 0;
            break;
          case FILL_WHITE:
            v = 255;
            break;
          case FILL_NOISE:
            v = (guint8) g_rand_int_range (rnd, 0, 256);
            break;
          default:
            v = rgb[3 * ((gsize) y * w + x) + c];
            break;
        }
        p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, c)] = v;
      }
    }
  }
  gst_video_frame_unmap (&f);
  g_rand_free (rnd);
  g_free (rgb);
  GST_BUFFER_PTS (buf) = n * GST_SECOND / 30;
  GST_BUFFER_DURATION (buf) = GST_SECOND / 30;
  return buf;
}

/* ---- the model fixture (learned with the library, saved with cs_model_save) ----- */

#define LEARN_W 160
#define LEARN_H 120

static void
learn_scene (synth_scene * s, int k, void *user)
{
  (void) user;
  synth_scene_default (s, LEARN_W, LEARN_H);
  s->cx = LEARN_W / 2.0;
  s->cy = LEARN_H / 2.0;
  s->radius = 30;
  s->seed = 500u + k;
  s->light = (k % 3 == 0) ? synth_light_neutral (0.85) : (k % 3 == 1) ?
      synth_light_warm (0.9) : synth_light_cool (0.8);
}

static void
learn_model_once (void)
{
  if (model_path)
    return;
  tmp_dir = g_dir_make_tmp ("badinput-XXXXXX", NULL);
  g_assert_true (tmp_dir != NULL);
  model_path = elemtest_learn_model (tmp_dir, LEARN_W, LEARN_H, 32, 30, learn_scene, NULL);
}

static void
cleanup_tmp (void)
{
  elemtest_remove_dir (&tmp_dir);
  g_clear_pointer (&model_path, g_free);
}

/* ---- checks ----------------------------------------------------------------------- */

/* Every double of every ROI meta's param structures is finite; the target record
 * and the window lie sanely; returns the number of ROI metas. */
static gint
check_metas (GstBuffer * b, gboolean check_window)
{
  gpointer state = NULL;
  GstMeta *meta;
  gint n = 0;
  while ((meta = gst_buffer_iterate_meta_filtered (b, &state,
              GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) meta;
    n++;
    for (GList * l = roi->params; l; l = l->next) {
      const GstStructure *s = l->data;
      for (gint i = 0; i < gst_structure_n_fields (s); i++) {
        const gchar *fname = gst_structure_nth_field_name (s, i);
        const GValue *v = gst_structure_get_value (s, fname);
        if (G_VALUE_HOLDS_DOUBLE (v))
          fail_unless (isfinite (g_value_get_double (v)), "%s.%s = %f",
              gst_structure_get_name (s), fname, g_value_get_double (v));
      }
    }
  }
  cs_target t;
  if (gst_cs_buffer_get_target (b, &t)) {
    const double d[] = { t.cx, t.cy, t.major, t.minor, t.angle, t.radius, t.area,
      t.sigma_x, t.sigma_y, t.confidence, t.p_o
    };
    for (guint i = 0; i < G_N_ELEMENTS (d); i++)
      fail_unless (isfinite (d[i]), "target field %u = %f", i, d[i]);
    fail_unless (t.bbox.width >= 0 && t.bbox.height >= 0);
  }
  GstCsWindow w;
  if (check_window && gst_cs_buffer_get_window (b, &w)) {
    fail_unless (w.full_width > 0 && w.full_height > 0);
    fail_unless (w.rect.width >= 0 && w.rect.height >= 0);
    fail_unless (w.rect.x >= 0 && w.rect.y >= 0 &&
        w.rect.x + w.rect.width <= w.full_width &&
        w.rect.y + w.rect.height <= w.full_height, "window %d,%d %dx%d in %dx%d",
        w.rect.x, w.rect.y, w.rect.width, w.rect.height, w.full_width, w.full_height);
  }
  return n;
}

static gint
check_metas_finite (GstBuffer * b)
{
  return check_metas (b, TRUE);
}

/* The output buffer holds at least what its pad's caps say. */
static void
check_out_size (GstHarness * h, GstBuffer * out)
{
  GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (caps != NULL);
  GstVideoInfo info;
  fail_unless (gst_video_info_from_caps (&info, caps));
  fail_unless (gst_buffer_get_size (out) >= GST_VIDEO_INFO_SIZE (&info),
      "%" G_GSIZE_FORMAT " bytes for %dx%d", gst_buffer_get_size (out),
      GST_VIDEO_INFO_WIDTH (&info), GST_VIDEO_INFO_HEIGHT (&info));
  gst_caps_unref (caps);
}

static void
set_caps (GstHarness * h, const gchar * format, gint w, gint hh)
{
  gchar *caps = g_strdup_printf (CAPS_FMT, format, w, hh);
  gst_harness_set_src_caps_str (h, caps);
  g_free (caps);
}

static void
push_check (GstHarness * h, const gchar * format, gint w, gint hh, int fill, guint64 n)
{
  fail_unless_equals_int (gst_harness_push (h, make_frame (format, w, hh, fill, n)),
      GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull (h);
  fail_unless (out != NULL);
  check_metas_finite (out);
  check_out_size (h, out);
  gst_buffer_unref (out);
}

/* Frames shorter than the caps say must be refused with an error flow. */
static void
push_short (GstHarness * h, const gchar * format, gint w, gint hh)
{
  GstVideoInfo info;
  gst_video_info_set_format (&info, gst_video_format_from_string (format), w, hh);
  gsize sizes[] = { 0, 1, GST_VIDEO_INFO_SIZE (&info) / 2, GST_VIDEO_INFO_SIZE (&info) - 1 };
  for (guint i = 0; i < G_N_ELEMENTS (sizes); i++) {
    GstBuffer *b = gst_buffer_new_allocate (NULL, sizes[i], NULL);
    if (sizes[i])
      gst_buffer_memset (b, 0, 0x80, sizes[i]);
    GstFlowReturn r = gst_harness_push (h, b);
    fail_unless (r != GST_FLOW_OK, "a %" G_GSIZE_FORMAT "-byte buffer for %dx%d %s "
        "was accepted", sizes[i], w, hh, format);
  }
}

static const struct { gint w, h; } sizes[] = {
  {1, 1}, {2, 2}, {641, 479}, {1, 480}, {639, 1}, {3, 5}, {17, 13},
};
static const gchar *formats[] = { "RGB", "BGRx", "BGR", "xRGB" };
static const gdouble bad_values[] = { NAN, INFINITY, -INFINITY, 1e308, -1e308, 1e20,
  -1e20, 0.0, -0.0, 1e-300, DBL_MIN, 4.9e-324, 2147483648.0, -2147483649.0
};

/* ---- colorclassify ---------------------------------------------------------------- */

/* The harness starts its element: properties must be set before. */
static GstHarness *
harness_for (GstElement * e)
{
  GstHarness *h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  return h;
}

static GstHarness *
classify_harness (const gchar * display)
{
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  fail_unless (e != NULL);
  g_object_set (e, "model", model_path, NULL);
  gst_util_set_object_arg (G_OBJECT (e), "display", display);
  return harness_for (e);
}

static const gchar *displays[] = { "none", "overlay", "mask", "probability", "lighting" };

GST_START_TEST (test_classify_sizes_and_fills)
{
  const gchar *display = displays[__i__ % G_N_ELEMENTS (displays)];
  for (guint s = 0; s < G_N_ELEMENTS (sizes); s++) {
    const gchar *fmt = formats[(s + __i__) % G_N_ELEMENTS (formats)];
    GstHarness *h = classify_harness (display);
    set_caps (h, fmt, sizes[s].w, sizes[s].h);
    for (int fill = 0; fill < N_FILLS; fill++) {
      fail_unless_equals_int (gst_harness_push (h, make_frame (fmt, sizes[s].w,
                  sizes[s].h, fill, fill)), GST_FLOW_OK);
      GstBuffer *out = gst_harness_pull (h);
      check_metas_finite (out);
      check_out_size (h, out);
      cs_target t;
      fail_unless (gst_cs_buffer_get_target (out, &t), "no target record");
      /* a found target lies inside the frame */
      fail_unless (t.lost || (t.cx >= -0.5 && t.cx <= sizes[s].w - 0.5 &&
              t.cy >= -0.5 && t.cy <= sizes[s].h - 0.5), "target at %f,%f in %dx%d",
          t.cx, t.cy, sizes[s].w, sizes[s].h);
      gst_buffer_unref (out);
    }
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_classify_caps_change)
{
  learn_model_once ();
  GstElement *e = gst_element_factory_make ("colorclassify", NULL);
  g_object_set (e, "model", model_path, "update", TRUE, "update-interval", 1,
      "display", __i__, NULL);
  if (__i__ == 1)
    gst_util_set_object_arg (G_OBJECT (e), "method", "gray-world");
  GstHarness *h = harness_for (e);
  static const struct { const gchar *f; gint w, h; } seq[] = {
    {"RGB", 640, 480}, {"RGB", 320, 241}, {"RGB", 640, 480}, {"BGRx", 640, 480},
    {"BGRx", 1, 1}, {"RGB", 641, 479},
  };
  guint64 n = 0;
  for (guint i = 0; i < G_N_ELEMENTS (seq); i++) {
    set_caps (h, seq[i].f, seq[i].w, seq[i].h);
    for (int k = 0; k < 3; k++, n++)
      push_check (h, seq[i].f, seq[i].w, seq[i].h, k == 2 ? FILL_NOISE : FILL_BALL, n);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* A search-window meta that does not fit the buffer is ignored, not trusted. */
GST_START_TEST (test_classify_bad_window_meta)
{
  GstHarness *h = classify_harness ("overlay");
  set_caps (h, "RGB", 33, 17);
  static const GstCsWindow wins[] = {
    {{-50, -50, 10, 10}, 0, 0, 33, 17, FALSE},
    {{0, 0, 100000, 100000}, 0, 0, 33, 17, FALSE},
    {{5, 5, 0, 0}, 0, 0, 33, 17, FALSE},
    {{5, 5, 10, 10}, -3, 2, 640, 480, FALSE},
    {{5, 5, 10, 10}, 630, 470, 640, 480, FALSE},
    {{5, 5, 10, 10}, G_MAXINT - 5, G_MAXINT - 5, G_MAXINT, G_MAXINT, FALSE},
    {{5, 5, 10, 10}, 10, 10, 1, 1, TRUE},
  };
  for (guint i = 0; i < G_N_ELEMENTS (wins); i++) {
    GstBuffer *b = make_frame ("RGB", 33, 17, FILL_BALL, i);
    fail_unless (gst_cs_buffer_add_window_meta (b, &wins[i]));
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
    GstBuffer *out = gst_harness_pull (h);
    /* the (bad) window meta passes through as it came: check the target only */
    check_metas (out, FALSE);
    cs_target t;
    fail_unless (gst_cs_buffer_get_target (out, &t));
    gst_buffer_unref (out);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Window feedback (upstream, from targetservo) with non-finite or huge shifts. */
GST_START_TEST (test_classify_bad_feedback)
{
  GstHarness *h = classify_harness ("overlay");
  g_object_set (h->element, "update", TRUE, "update-interval", 1, NULL);
  set_caps (h, "RGB", 96, 72);
  guint64 n = 0;
  push_check (h, "RGB", 96, 72, FILL_BALL, n++);
  for (guint v = 0; v < G_N_ELEMENTS (bad_values); v++) {
    for (int k = 0; k < 2; k++) {
      GstEvent *ev = gst_event_new_custom (GST_EVENT_CUSTOM_UPSTREAM,
          gst_structure_new (GST_CS_EVENT_WINDOW_FEEDBACK,
              "lost", G_TYPE_BOOLEAN, FALSE, "cx", G_TYPE_DOUBLE, bad_values[v],
              "cy", G_TYPE_DOUBLE, 36.0, "sigma-x", G_TYPE_DOUBLE, bad_values[v],
              "sigma-y", G_TYPE_DOUBLE, 3.0, "radius", G_TYPE_DOUBLE, bad_values[v],
              "shift-x", G_TYPE_DOUBLE, k ? 1.0 : bad_values[v],
              "shift-y", G_TYPE_DOUBLE, bad_values[v], NULL));
      fail_unless (gst_harness_push_upstream_event (h, ev));
      push_check (h, "RGB", 96, 72, FILL_BALL, n++);
    }
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_classify_learn_tiny)
{
  learn_model_once ();
  static const struct { gint w, h; const gchar *region; } cases[] = {
    {1, 1, NULL}, {2, 2, NULL}, {1, 480, NULL}, {639, 1, NULL},
    {40, 30, "1000,1000,10,10"}, {40, 30, "30,20,100,100"},
    {40, 30, "2147483647,2147483647,2147483647,2147483647"},
    {40, 30, "0,0,2147483647,2147483647"}, {40, 30, "39,29,1,1"},
  };
  for (guint c = 0; c < G_N_ELEMENTS (cases); c++) {
    gchar *path = g_build_filename (tmp_dir, "tiny.csm", NULL);
    GstElement *e = gst_element_factory_make ("colorclassify", NULL);
    g_object_set (e, "model", path, "learn", TRUE, "learn-frames", 2,
        "learn-region", cases[c].region, "display", 1, NULL);
    GstHarness *h = harness_for (e);
    set_caps (h, "RGB", cases[c].w, cases[c].h);
    for (int k = 0; k < 6; k++) {
      GstFlowReturn r = gst_harness_push (h, make_frame ("RGB", cases[c].w, cases[c].h,
              k % 2 ? FILL_NOISE : FILL_BALL, k));
      /* learning from almost nothing may fail, but only with an error flow */
      if (r != GST_FLOW_OK)
        break;
      GstBuffer *out = gst_harness_pull (h);
      check_metas_finite (out);
      gst_buffer_unref (out);
    }
    gst_harness_teardown (h);
    g_unlink (path);
    g_free (path);
  }
}

GST_END_TEST;

GST_START_TEST (test_classify_short_buffers)
{
  GstHarness *h = classify_harness ("overlay");
  set_caps (h, "RGB", 641, 479);
  push_check (h, "RGB", 641, 479, FILL_BALL, 0);
  push_short (h, "RGB", 641, 479);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- windowcrop ------------------------------------------------------------------- */

static GstHarness *
crop_harness (gboolean crop, gboolean draw)
{
  GstElement *e = gst_element_factory_make ("windowcrop", NULL);
  fail_unless (e != NULL);
  gst_util_set_object_arg (G_OBJECT (e), "mode", crop ? "crop" : "mark");
  g_object_set (e, "draw", draw, NULL);
  return harness_for (e);
}

static void
send_feedback (GstHarness * h, gboolean lost, gdouble cx, gdouble cy, gdouble sigma,
    gdouble shift)
{
  /* built by hand: gst_cs_window_feedback_event_new refuses non-finite values, an
   * element from elsewhere need not */
  GstEvent *ev = gst_event_new_custom (GST_EVENT_CUSTOM_UPSTREAM,
      gst_structure_new (GST_CS_EVENT_WINDOW_FEEDBACK,
          "lost", G_TYPE_BOOLEAN, lost, "cx", G_TYPE_DOUBLE, cx, "cy", G_TYPE_DOUBLE, cy,
          "sigma-x", G_TYPE_DOUBLE, sigma, "sigma-y", G_TYPE_DOUBLE, sigma,
          "radius", G_TYPE_DOUBLE, 2.0 * sigma, "shift-x", G_TYPE_DOUBLE, shift,
          "shift-y", G_TYPE_DOUBLE, -shift, NULL));
  fail_unless (gst_harness_push_upstream_event (h, ev));
}

GST_START_TEST (test_crop_sizes)
{
  const gboolean crop = __i__ & 1, draw = (__i__ >> 1) & 1;
  for (guint s = 0; s < G_N_ELEMENTS (sizes); s++) {
    const gchar *fmt = formats[(s + __i__) % G_N_ELEMENTS (formats)];
    GstHarness *h = crop_harness (crop, draw);
    set_caps (h, fmt, sizes[s].w, sizes[s].h);
    guint64 n = 0;
    for (int fill = 0; fill < N_FILLS; fill++)
      push_check (h, fmt, sizes[s].w, sizes[s].h, fill, n++);
    /* feedback anywhere, including far outside the frame and non-finite */
    for (guint v = 0; v < G_N_ELEMENTS (bad_values); v++) {
      send_feedback (h, v % 3 == 0, bad_values[v], sizes[s].h / 2.0, 5, 0);
      push_check (h, fmt, sizes[s].w, sizes[s].h, FILL_NOISE, n++);
      send_feedback (h, FALSE, sizes[s].w / 2.0, bad_values[v], bad_values[v],
          bad_values[v]);
      push_check (h, fmt, sizes[s].w, sizes[s].h, FILL_NOISE, n++);
    }
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_crop_caps_change)
{
  const gboolean crop = __i__ & 1;
  GstElement *e = gst_element_factory_make ("windowcrop", NULL);
  gst_util_set_object_arg (G_OBJECT (e), "mode", crop ? "crop" : "mark");
  g_object_set (e, "draw", TRUE, "crop-width", 100, "crop-height", 80, NULL);
  GstHarness *h = harness_for (e);
  static const struct { const gchar *f; gint w, h; } seq[] = {
    {"RGB", 640, 480}, {"RGB", 320, 241}, {"RGB", 640, 480}, {"BGRx", 640, 480},
    {"BGRx", 1, 1}, {"RGB", 641, 479}, {"BGRx", 50, 3}, {"RGB", 2, 2},
  };
  guint64 n = 0;
  for (guint i = 0; i < G_N_ELEMENTS (seq); i++) {
    set_caps (h, seq[i].f, seq[i].w, seq[i].h);
    for (int k = 0; k < 3; k++, n++) {
      send_feedback (h, FALSE, 600, 450, 4, 0);
      push_check (h, seq[i].f, seq[i].w, seq[i].h, FILL_NOISE, n);
    }
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Input ROI metas anywhere (crop mode translates them into the crop). */
GST_START_TEST (test_crop_extreme_rois)
{
  GstHarness *h = crop_harness (__i__, FALSE);
  set_caps (h, "RGB", 64, 48);
  static const guint rois[][4] = {
    {0, 0, 0, 0}, {G_MAXUINT, G_MAXUINT, G_MAXUINT, G_MAXUINT},
    {G_MAXINT, 0, 10, 10}, {0x80000000u, 0x80000000u, 5, 5}, {10, 10, G_MAXINT, G_MAXINT},
    {63, 47, 1, 1}, {64, 48, 1, 1}, {G_MAXUINT - 4, 3, 10, 10},
  };
  for (guint i = 0; i < G_N_ELEMENTS (rois); i++) {
    GstBuffer *b = make_frame ("RGB", 64, 48, FILL_NOISE, i);
    fail_unless (gst_buffer_add_video_region_of_interest_meta (b, "target", rois[i][0],
            rois[i][1], rois[i][2], rois[i][3]) != NULL);
    fail_unless_equals_int (gst_harness_push (h, b), GST_FLOW_OK);
    GstBuffer *out = gst_harness_pull (h);
    check_metas_finite (out);
    check_out_size (h, out);
    gst_buffer_unref (out);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Extreme settings: the smallest crop, the largest scales and margins, inverted
 * window limits, on tiny and odd frames with feedback far away. */
GST_START_TEST (test_crop_extreme_settings)
{
  static const struct { gint w, h; } fr[] = { {1, 1}, {15, 17}, {641, 479} };
  for (guint i = 0; i < G_N_ELEMENTS (fr); i++) {
    GstElement *e = gst_element_factory_make ("windowcrop", NULL);
    gst_util_set_object_arg (G_OBJECT (e), "mode", __i__ ? "crop" : "mark");
    g_object_set (e, "crop-width", 16, "crop-height", 16, "scale-x", 100.0,
        "scale-y", 0.1, "tolerance", 1000.0, "error-margin", 20.0, "min-width", 8192,
        "min-height", 8192, "max-width", 1, "max-height", 1, "draw", TRUE, NULL);
    GstHarness *h = harness_for (e);
    set_caps (h, "BGRx", fr[i].w, fr[i].h);
    for (int k = 0; k < 8; k++) {
      send_feedback (h, k == 5, k % 2 ? -1e9 : 1e9, 1e9, k * 1e6, k % 3 ? 0 : 1e9);
      push_check (h, "BGRx", fr[i].w, fr[i].h, FILL_WHITE, k);
    }
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_crop_short_buffers)
{
  const gboolean crop = __i__ & 1, draw = (__i__ >> 1) & 1;
  GstHarness *h = crop_harness (crop, draw);
  set_caps (h, "RGB", 641, 479);
  push_check (h, "RGB", 641, 479, FILL_NOISE, 0);
  push_short (h, "RGB", 641, 479);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- double properties: NaN / inf / huge ------------------------------------------ */

/* Tries every bad value on every writable double property of e: the value read back
 * must stay finite and inside the declared range. */
static void
hammer_double_props (GstElement * e)
{
  guint n = 0;
  GParamSpec **ps = g_object_class_list_properties (G_OBJECT_GET_CLASS (e), &n);
  guint tried = 0;
  for (guint i = 0; i < n; i++) {
    if (G_PARAM_SPEC_VALUE_TYPE (ps[i]) != G_TYPE_DOUBLE ||
        !(ps[i]->flags & G_PARAM_WRITABLE) || !(ps[i]->flags & G_PARAM_READABLE))
      continue;
    GParamSpecDouble *d = G_PARAM_SPEC_DOUBLE (ps[i]);
    for (guint v = 0; v < G_N_ELEMENTS (bad_values); v++) {
      GValue val = G_VALUE_INIT;
      g_value_init (&val, G_TYPE_DOUBLE);
      g_value_set_double (&val, bad_values[v]);
      GValue probe = G_VALUE_INIT;
      g_value_init (&probe, G_TYPE_DOUBLE);
      g_value_set_double (&probe, bad_values[v]);
      gboolean out_of_range = g_param_value_validate (ps[i], &probe)
          || isnan (bad_values[v]);
      g_value_unset (&probe);
      if (out_of_range)
        ASSERT_WARNING (g_object_set_property (G_OBJECT (e), ps[i]->name, &val));
      else
        g_object_set_property (G_OBJECT (e), ps[i]->name, &val);
      gdouble back = NAN;
      g_object_get (e, ps[i]->name, &back, NULL);
      fail_unless (isfinite (back) && back >= d->minimum && back <= d->maximum,
          "%s: set %g, reads back %g (range %g..%g)", ps[i]->name, bad_values[v], back,
          d->minimum, d->maximum);
      g_value_unset (&val);
      tried++;
    }
  }
  g_free (ps);
  fail_unless (tried > 0);
}

GST_START_TEST (test_classify_double_props)
{
  GstHarness *h = classify_harness ("overlay");
  set_caps (h, "RGB", 64, 48);
  push_check (h, "RGB", 64, 48, FILL_BALL, 0);
  g_object_set (h->element, "update", TRUE, "update-interval", 1, NULL);
  hammer_double_props (h->element);
  for (int k = 1; k < 6; k++)
    push_check (h, "RGB", 64, 48, k % 2 ? FILL_BALL : FILL_WHITE, k);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_crop_double_props)
{
  GstHarness *h = crop_harness (__i__, TRUE);
  set_caps (h, "RGB", 64, 48);
  push_check (h, "RGB", 64, 48, FILL_NOISE, 0);
  hammer_double_props (h->element);
  for (int k = 1; k < 6; k++) {
    send_feedback (h, FALSE, 30 + k, 20, 3, 1);
    push_check (h, "RGB", 64, 48, FILL_NOISE, k);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- targetservo ------------------------------------------------------------------ */

typedef struct
{
  GstHarness *h, *hc;
} servo;

static void
servo_setup (servo * s, const gchar * caps)
{
  GstElement *e = gst_element_factory_make ("targetservo", NULL);
  fail_unless (e != NULL);
  g_object_set (e, "camera-matrix", "800,0,319.5;0,800,239.5;0,0,1", NULL);
  s->h = gst_harness_new_with_element (e, "sink", "src");
  gst_object_unref (e);
  s->hc = gst_harness_new_with_element (s->h->element, NULL, "control");
  gst_harness_set_src_caps_str (s->h, caps);
  gst_harness_play (s->hc);
}

static void
servo_teardown (servo * s)
{
  gst_harness_teardown (s->hc);
  gst_harness_teardown (s->h);
}

/* Pushes one frame with target t (NULL: no meta) and checks the command. */
static void
servo_step (servo * s, GstBuffer * b, const cs_target * t, guint64 k)
{
  GST_BUFFER_PTS (b) = k * GST_SECOND / 30;
  GST_BUFFER_DURATION (b) = GST_SECOND / 30;
  if (t)
    gst_cs_buffer_add_target_meta (b, t);
  fail_unless_equals_int (gst_harness_push (s->h, b), GST_FLOW_OK);
  GstBuffer *vb = gst_harness_pull (s->h);
  fail_unless (vb != NULL);
  gst_buffer_unref (vb);
  /* one command per frame, maybe pushed from another thread: wait for it */
  GstBuffer *cb = gst_harness_pull (s->hc);
  guint ncmd = 0;
  for (; cb; cb = gst_harness_try_pull (s->hc)) {
    ncmd++;
    GstMapInfo map;
    fail_unless (gst_buffer_map (cb, &map, GST_MAP_READ));
    cs_ptcmd c;
    fail_unless_equals_int (cs_ptcmd_parse ((const char *) map.data, map.size, &c), CS_OK);
    fail_unless (isfinite (c.t) && isfinite (c.pan) && isfinite (c.tilt) &&
        isfinite (c.pan_rate) && isfinite (c.tilt_rate), "command %.*s",
        (int) map.size, map.data);
    gst_buffer_unmap (cb, &map);
    gst_buffer_unref (cb);
  }
  fail_unless (ncmd >= 1, "no command for frame %" G_GUINT64_FORMAT, k);
}

GST_START_TEST (test_servo_sizes_and_caps)
{
  servo s;
  servo_setup (&s, "video/x-raw,format=RGB,width=640,height=480,framerate=30/1");
  static const struct { const gchar *f; gint w, h; } seq[] = {
    {"RGB", 640, 480}, {"RGB", 320, 241}, {"RGB", 640, 480}, {"BGRx", 640, 480},
    {"RGB", 1, 1}, {"RGB", 2, 2}, {"RGB", 641, 479}, {"RGB", 1, 480}, {"RGB", 639, 1},
  };
  guint64 k = 0;
  for (guint i = 0; i < G_N_ELEMENTS (seq); i++) {
    set_caps (s.h, seq[i].f, seq[i].w, seq[i].h);
    for (int j = 0; j < 4; j++, k++) {
      cs_target t = target_at (seq[i].w * 0.7, seq[i].h * 0.3, 3);
      servo_step (&s, make_frame (seq[i].f, seq[i].w, seq[i].h, FILL_NOISE, k),
          j == 3 ? NULL : &t, k);
    }
  }
  servo_teardown (&s);
}

GST_END_TEST;

/* Non-finite and huge target records: nothing non-finite may reach the control pad. */
GST_START_TEST (test_servo_bad_targets)
{
  servo s;
  servo_setup (&s, "video/x-raw,format=RGB,width=640,height=480,framerate=30/1");
  guint64 k = 0;
  for (int j = 0; j < 5; j++, k++) {
    cs_target t = target_at (330, 250, 10);
    servo_step (&s, gst_buffer_new_allocate (NULL, 64, NULL), &t, k);
  }
  for (guint v = 0; v < G_N_ELEMENTS (bad_values); v++) {
    for (int field = 0; field < 3; field++, k++) {
      cs_target t = target_at (330, 250, 10);
      if (field == 0)
        t.cx = bad_values[v];
      else if (field == 1)
        t.cy = bad_values[v];
      else {
        t.radius = t.major = t.minor = bad_values[v];
        t.bbox = (cs_rect) { G_MININT, G_MAXINT, G_MAXINT, G_MAXINT };
      }
      servo_step (&s, gst_buffer_new_allocate (NULL, 64, NULL), &t, k);
    }
  }
  servo_teardown (&s);
}

GST_END_TEST;

GST_START_TEST (test_servo_double_props)
{
  servo s;
  servo_setup (&s, "video/x-raw,format=RGB,width=640,height=480,framerate=30/1");
  cs_target t = target_at (400, 200, 10);
  servo_step (&s, gst_buffer_new_allocate (NULL, 64, NULL), &t, 0);
  hammer_double_props (s.h->element);
  for (guint64 k = 1; k < 20; k++) {
    t = target_at (400 - k, 200 + k, 10);
    servo_step (&s, gst_buffer_new_allocate (NULL, 64, NULL), &t, k);
  }
  servo_teardown (&s);
}

GST_END_TEST;

static Suite *
badinput_suite (void)
{
  Suite *s = suite_create ("badinput");
  TCase *tc = tcase_create ("general");
  tcase_set_timeout (tc, 120);
  tcase_add_loop_test (tc, test_classify_sizes_and_fills, 0, G_N_ELEMENTS (displays));
  tcase_add_loop_test (tc, test_classify_caps_change, 0, 2);
  tcase_add_test (tc, test_classify_bad_window_meta);
  tcase_add_test (tc, test_classify_bad_feedback);
  tcase_add_test (tc, test_classify_learn_tiny);
  tcase_add_test (tc, test_classify_short_buffers);
  tcase_add_test (tc, test_classify_double_props);
  tcase_add_loop_test (tc, test_crop_sizes, 0, 4);
  tcase_add_loop_test (tc, test_crop_caps_change, 0, 2);
  tcase_add_loop_test (tc, test_crop_extreme_rois, 0, 2);
  tcase_add_loop_test (tc, test_crop_extreme_settings, 0, 2);
  tcase_add_loop_test (tc, test_crop_short_buffers, 0, 4);
  tcase_add_loop_test (tc, test_crop_double_props, 0, 2);
  tcase_add_test (tc, test_servo_sizes_and_caps);
  tcase_add_test (tc, test_servo_bad_targets);
  tcase_add_test (tc, test_servo_double_props);
  suite_add_tcase (s, tc);
  return s;
}

int
main (int argc, char **argv)
{
  gst_check_init (&argc, &argv);
  learn_model_once ();          /* before forking: every test reads the same model */
  Suite *s = badinput_suite ();
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int nf = srunner_ntests_failed (sr);
  srunner_free (sr);
  cleanup_tmp ();
  return nf == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
