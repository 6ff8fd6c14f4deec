/* tests/elements/windowcrop — GstHarness tests of the LMS search-window element. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <math.h>

#include "gstcsmeta.h"

#define FW 320
#define FH 240
#define CAPS_FMT "video/x-raw,format=%s,width=%d,height=%d,framerate=30/1"

/* Every pixel encodes its coordinates: R = x, G = y, B = (x>>8) | (y>>8)<<4. */
static GstBuffer *
make_frame (const gchar * format, gint width, gint height, guint64 n)
{
  GstVideoInfo info;
  GstVideoFrame f;
  gst_video_info_set_format (&info, gst_video_format_from_string (format), width, height);
  GstBuffer *buf = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (&info), NULL);
  fail_unless (gst_video_frame_map (&f, &info, buf, GST_MAP_WRITE));
  const GstVideoFormatInfo *fi = info.finfo;
  const gint bpp = GST_VIDEO_FORMAT_INFO_PSTRIDE (fi, 0);
  for (gint y = 0; y < height; y++) {
    guint8 *row = (guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0) +
        y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0);
    for (gint x = 0; x < width; x++) {
      guint8 *p = row + x * bpp;
      memset (p, 0x77, bpp);
      p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, 0)] = x & 0xff;
      p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, 1)] = y & 0xff;
      p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, 2)] = ((x >> 8) & 0xf) | (((y >> 8) & 0xf) << 4);
    }
  }
  gst_video_frame_unmap (&f);
  GST_BUFFER_PTS (buf) = n * GST_SECOND / 30;
  GST_BUFFER_DURATION (buf) = GST_SECOND / 30;
  return buf;
}

/* Checks that a crop buffer holds the full frame's pixels from (ox, oy). */
static void
check_crop_content (GstBuffer * out, const gchar * format, gint cw, gint ch, gint ox,
    gint oy)
{
  GstVideoInfo info;
  GstVideoFrame f;
  gst_video_info_set_format (&info, gst_video_format_from_string (format), cw, ch);
  fail_unless (gst_video_frame_map (&f, &info, out, GST_MAP_READ));
  const GstVideoFormatInfo *fi = info.finfo;
  const gint bpp = GST_VIDEO_FORMAT_INFO_PSTRIDE (fi, 0);
  gint bad = 0;
  for (gint y = 0; y < ch; y++) {
    const guint8 *row = (const guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&f, 0) +
        y * GST_VIDEO_FRAME_PLANE_STRIDE (&f, 0);
    for (gint x = 0; x < cw; x++) {
      const guint8 *p = row + x * bpp;
      const gint fx = ox + x, fy = oy + y;
      if (p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, 0)] != (fx & 0xff) ||
          p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, 1)] != (fy & 0xff) ||
          p[GST_VIDEO_FORMAT_INFO_POFFSET (fi, 2)] !=
          (((fx >> 8) & 0xf) | (((fy >> 8) & 0xf) << 4)))
        bad++;
    }
  }
  gst_video_frame_unmap (&f);
  fail_unless_equals_int (bad, 0);
}

static void
send_feedback (GstHarness * h, gboolean lost, gdouble cx, gdouble cy, gdouble sigma,
    gdouble shift_x, gdouble shift_y)
{
  GstCsWindowFeedback fb = { lost, cx, cy, sigma, sigma, 2.0 * sigma, shift_x, shift_y,
    GST_CLOCK_TIME_NONE
  };
  fail_unless (gst_harness_push_upstream_event (h,
          gst_cs_window_feedback_event_new (&fb)));
}

static GstBuffer *
push_pull (GstHarness * h, const gchar * format, gint w, gint hh, guint64 n)
{
  fail_unless_equals_int (gst_harness_push (h, make_frame (format, w, hh, n)),
      GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull (h);
  fail_unless (out != NULL);
  return out;
}

static GstHarness *
new_harness (const gchar * format, gint w, gint hh, const gchar * first_prop, ...)
{
  GstHarness *h = gst_harness_new ("windowcrop");
  if (first_prop) {
    va_list args;
    va_start (args, first_prop);
    g_object_set_valist (G_OBJECT (h->element), first_prop, args);
    va_end (args);
  }
  gchar *caps = g_strdup_printf (CAPS_FMT, format, w, hh);
  gst_harness_set_src_caps_str (h, caps);
  g_free (caps);
  return h;
}

/* ---- crop geometry ---------------------------------------------------------------- */

GST_START_TEST (test_crop_geometry)
{
  const gchar *formats[] = { "RGB", "BGR", "RGBx", "BGRx", "xRGB", "xBGR", "RGBA", "BGRA" };
  for (guint i = 0; i < G_N_ELEMENTS (formats); i++) {
    const gchar *fmt = formats[i];
    GstHarness *h = new_harness (fmt, FW, FH, "mode", 1, "crop-width", 64,
        "crop-height", 48, NULL);
    GstCsWindow w;

    /* no feedback yet: fallback, the crop scans tiles, first at (0,0) then (64,0) */
    GstBuffer *out = push_pull (h, fmt, FW, FH, 0);
    GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);
    GstVideoInfo oi;
    fail_unless (gst_video_info_from_caps (&oi, caps));
    fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&oi), 64);
    fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&oi), 48);
    fail_unless_equals_string (gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (&oi)),
        fmt);
    gst_caps_unref (caps);
    fail_unless_equals_int (gst_buffer_get_size (out), GST_VIDEO_INFO_SIZE (&oi));
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_unless (w.fallback);
    fail_unless_equals_int (w.offset_x, 0);
    fail_unless_equals_int (w.offset_y, 0);
    fail_unless_equals_int (w.full_width, FW);
    fail_unless_equals_int (w.full_height, FH);
    check_crop_content (out, fmt, 64, 48, 0, 0);
    gst_buffer_unref (out);
    out = push_pull (h, fmt, FW, FH, 1);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_unless_equals_int (w.offset_x, 64);
    check_crop_content (out, fmt, 64, 48, 64, 0);
    gst_buffer_unref (out);

    /* a target at (200, 150): the crop is centred on its window */
    send_feedback (h, FALSE, 200.0, 150.0, 4.0, 0.0, 0.0);
    out = push_pull (h, fmt, FW, FH, 2);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_if (w.fallback);
    fail_unless_equals_int (w.offset_x, 200 - 32);
    fail_unless_equals_int (w.offset_y, 150 - 24);
    check_crop_content (out, fmt, 64, 48, 168, 126);
    /* the window (full-frame coords) lies inside the crop and around the target */
    fail_unless (w.rect.x >= w.offset_x && w.rect.x + w.rect.width <= w.offset_x + 64);
    fail_unless (w.rect.y >= w.offset_y && w.rect.y + w.rect.height <= w.offset_y + 48);
    fail_unless (w.rect.x <= 200 - 8 && w.rect.x + w.rect.width >= 200 + 8);
    gst_buffer_unref (out);

    /* near the corner the crop is clamped inside the frame */
    send_feedback (h, FALSE, 315.0, 3.0, 4.0, 0.0, 0.0);
    out = push_pull (h, fmt, FW, FH, 3);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_unless_equals_int (w.offset_x, FW - 64);
    fail_unless_equals_int (w.offset_y, 0);
    check_crop_content (out, fmt, 64, 48, FW - 64, 0);
    gst_buffer_unref (out);
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_crop_larger_than_frame)
{
  /* a frame smaller than the crop passes at its own size */
  GstHarness *h = new_harness ("RGB", 100, 60, "mode", 1, "crop-width", 320,
      "crop-height", 240, NULL);
  GstBuffer *out = push_pull (h, "RGB", 100, 60, 0);
  GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);
  GstVideoInfo oi;
  fail_unless (gst_video_info_from_caps (&oi, caps));
  fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&oi), 100);
  fail_unless_equals_int (GST_VIDEO_INFO_HEIGHT (&oi), 60);
  gst_caps_unref (caps);
  check_crop_content (out, "RGB", 100, 60, 0, 0);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- ROI translation -------------------------------------------------------------- */

GST_START_TEST (test_roi_translation)
{
  GstHarness *h = new_harness ("RGBx", FW, FH, "mode", 1, "crop-width", 64,
      "crop-height", 48, NULL);
  GstCsWindow w;
  gst_buffer_unref (push_pull (h, "RGBx", FW, FH, 0));
  send_feedback (h, FALSE, 200.0, 150.0, 4.0, 0.0, 0.0);   /* crop origin (168,126) */

  GstBuffer *in = make_frame ("RGBx", FW, FH, 1);
  GstVideoRegionOfInterestMeta *inside =
      gst_buffer_add_video_region_of_interest_meta (in, "face", 180, 130, 20, 10);
  gst_video_region_of_interest_meta_add_param (inside,
      gst_structure_new ("detection", "score", G_TYPE_DOUBLE, 0.75, NULL));
  inside->id = 7;
  gst_buffer_add_video_region_of_interest_meta (in, "edge", 160, 120, 20, 20);
  gst_buffer_add_video_region_of_interest_meta (in, "away", 0, 0, 30, 30);
  /* an upstream search window is replaced, not translated */
  GstCsWindow old = { {0, 0, 10, 10}, 0, 0, FW, FH, FALSE };
  gst_cs_buffer_add_window_meta (in, &old);

  fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull (h);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_unless_equals_int (w.offset_x, 168);
  fail_unless_equals_int (w.offset_y, 126);
  fail_unless (w.rect.width < 64 && w.rect.width > 0);

  gint n = 0, n_window = 0;
  gboolean seen_face = FALSE, seen_edge = FALSE;
  gpointer state = NULL;
  GstMeta *m;
  while ((m = gst_buffer_iterate_meta_filtered (out, &state,
              GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    GstVideoRegionOfInterestMeta *r = (GstVideoRegionOfInterestMeta *) m;
    const gchar *type = g_quark_to_string (r->roi_type);
    n++;
    if (!g_strcmp0 (type, GST_CS_ROI_WINDOW)) {
      n_window++;
    } else if (!g_strcmp0 (type, "face")) {
      seen_face = TRUE;
      fail_unless_equals_int (r->x, 180 - 168);
      fail_unless_equals_int (r->y, 130 - 126);
      fail_unless_equals_int (r->w, 20);
      fail_unless_equals_int (r->h, 10);
      fail_unless_equals_int (r->id, 7);
      GstStructure *s = gst_video_region_of_interest_meta_get_param (r, "detection");
      fail_unless (s != NULL);
      gdouble score = 0;
      fail_unless (gst_structure_get_double (s, "score", &score));
      fail_unless_equals_float (score, 0.75);
    } else if (!g_strcmp0 (type, "edge")) {
      /* (160,120)-(180,140) → (−8,−6)-(12,14), clipped to (0,0) 12×14 */
      seen_edge = TRUE;
      fail_unless_equals_int (r->x, 0);
      fail_unless_equals_int (r->y, 0);
      fail_unless_equals_int (r->w, 12);
      fail_unless_equals_int (r->h, 14);
    } else {
      fail ("ROI %s should have been dropped", type);
    }
  }
  fail_unless (seen_face && seen_edge);
  fail_unless_equals_int (n_window, 1);
  fail_unless_equals_int (n, 3);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- mark mode: zero copy, feedback, loss ---------------------------------------- */

GST_START_TEST (test_mark_zero_copy)
{
  GstHarness *h = new_harness ("RGB", FW, FH, NULL);
  GstBuffer *in = make_frame ("RGB", FW, FH, 0);
  GstMemory *mem = gst_buffer_peek_memory (in, 0);
  gst_buffer_ref (in);                /* keep it: the element must not write it */
  fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull (h);
  fail_unless (gst_buffer_peek_memory (out, 0) == mem);   /* same pixels, no copy */
  GstCsWindow w;
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_unless (w.fallback);
  fail_unless_equals_int (w.rect.width, FW);
  fail_unless_equals_int (w.rect.height, FH);
  fail_unless_equals_int (w.offset_x, 0);
  fail_unless_equals_int (w.offset_y, 0);
  GstCaps *caps = gst_pad_get_current_caps (h->sinkpad);
  GstVideoInfo oi;
  fail_unless (gst_video_info_from_caps (&oi, caps));
  fail_unless_equals_int (GST_VIDEO_INFO_WIDTH (&oi), FW);
  gst_caps_unref (caps);
  gst_buffer_unref (out);
  gst_buffer_unref (in);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_feedback_moves_and_shrinks)
{
  const gint W = 640, H = 480;
  GstHarness *h = new_harness ("BGRx", W, H, NULL);
  GstCsWindow w;
  GstBuffer *out = push_pull (h, "BGRx", W, H, 0);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_unless (w.fallback);
  gst_buffer_unref (out);

  /* a target moving 4 px/frame right, 2 px/frame down, σ = 8 px (r = 16) */
  gdouble prev_w = W, err = 0;
  for (gint k = 0; k < 40; k++) {
    const gdouble cx = 150 + 4.0 * k, cy = 120 + 2.0 * k;
    send_feedback (h, FALSE, cx, cy, 8.0, 0.0, 0.0);
    out = push_pull (h, "BGRx", W, H, k + 1);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_if (w.fallback);
    const gdouble nx = cx + 4.0, ny = cy + 2.0;      /* where it is in this frame */
    const gdouble wcx = w.rect.x + 0.5 * w.rect.width, wcy = w.rect.y + 0.5 * w.rect.height;
    err = hypot (wcx - nx, wcy - ny);
    /* the whole target (r = 16) is inside the window */
    fail_unless (w.rect.x <= nx - 16 && w.rect.x + w.rect.width >= nx + 16,
        "frame %d: window x %d..%d, target %.0f", k, w.rect.x, w.rect.x + w.rect.width, nx);
    fail_unless (w.rect.y <= ny - 16 && w.rect.y + w.rect.height >= ny + 16);
    if (k == 0)
      fail_unless (w.rect.width < prev_w / 4);      /* shrank from the full frame */
    prev_w = w.rect.width;
    gst_buffer_unref (out);
  }
  /* learned the motion: the window is centred on the target within a pixel, and its
   * size is C·σ + 2ε = 6·8 + 16 = 64 plus the small error margin */
  fail_unless (err < 1.5, "centre error %.2f px", err);
  fail_unless (w.rect.width >= 64 && w.rect.width <= 72, "width %d", w.rect.width);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_loss_fallback)
{
  GstHarness *h = new_harness ("RGB", FW, FH, "lost-frames", 3, "widen", 2.0, NULL);
  GstCsWindow w;
  gst_buffer_unref (push_pull (h, "RGB", FW, FH, 0));
  for (gint k = 0; k < 10; k++) {
    send_feedback (h, FALSE, 160.0, 120.0, 3.0, 0.0, 0.0);
    gst_buffer_unref (push_pull (h, "RGB", FW, FH, k + 1));
  }
  GstBuffer *out = push_pull (h, "RGB", FW, FH, 11);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_if (w.fallback);
  const gint w0 = w.rect.width;
  fail_unless (w0 >= 32 && w0 < 50, "width %d", w0);
  gst_buffer_unref (out);

  /* lost: the window doubles per frame for 3 frames, then the full frame */
  gint prev = w0;
  for (gint n = 1; n <= 3; n++) {
    send_feedback (h, TRUE, 0, 0, 0, 0.0, 0.0);
    out = push_pull (h, "RGB", FW, FH, 11 + n);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_if (w.fallback, "fell back after %d lost frames", n);
    fail_unless (abs (w.rect.width - 2 * prev) <= 2 || w.rect.width == FW,
        "lost %d: width %d after %d", n, w.rect.width, prev);
    prev = w.rect.width;
    gst_buffer_unref (out);
  }
  send_feedback (h, TRUE, 0, 0, 0, 0.0, 0.0);
  out = push_pull (h, "RGB", FW, FH, 15);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_unless (w.fallback);
  fail_unless_equals_int (w.rect.width, FW);
  fail_unless_equals_int (w.rect.height, FH);
  gst_buffer_unref (out);

  /* found again: small window at once */
  send_feedback (h, FALSE, 60.0, 50.0, 3.0, 0.0, 0.0);
  out = push_pull (h, "RGB", FW, FH, 16);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_if (w.fallback);
  fail_unless (w.rect.width <= w0 + 2);
  fail_unless (w.rect.x <= 60 - 6 && w.rect.x + w.rect.width >= 60 + 6);
  gst_buffer_unref (out);

  /* feedback stops altogether: after lost-frames frames without any, full frame */
  for (gint n = 1; n <= 4; n++) {
    out = push_pull (h, "RGB", FW, FH, 16 + n);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_unless_equals_int (w.fallback, n > 3);
    gst_buffer_unref (out);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_camera_shift)
{
  /* a static target seen by a camera panning right: the scene moves −6 px/frame in
   * the image (shift-x = −6, the paper's x_co = +6); the window must lead the target
   * from the first frame */
  GstHarness *h = new_harness ("RGB", FW, FH, NULL);
  GstCsWindow w;
  gst_buffer_unref (push_pull (h, "RGB", FW, FH, 0));
  gdouble x = 250.0;
  for (gint k = 0; k < 5; k++) {
    send_feedback (h, FALSE, x, 120.0, 4.0, -6.0, 0.0);
    x -= 6.0;
    GstBuffer *out = push_pull (h, "RGB", FW, FH, k + 1);
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_unless (fabs (w.rect.x + 0.5 * w.rect.width - x) <= 1.0, "frame %d: %d+%d vs %.0f",
        k, w.rect.x, w.rect.width, x);
    gst_buffer_unref (out);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_draw)
{
  GstHarness *h = new_harness ("RGB", FW, FH, "draw", TRUE, NULL);
  GstCsWindow w;
  gst_buffer_unref (push_pull (h, "RGB", FW, FH, 0));
  send_feedback (h, FALSE, 100.0, 100.0, 5.0, 0.0, 0.0);
  GstBuffer *in = make_frame ("RGB", FW, FH, 1);
  gst_buffer_ref (in);
  fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull (h);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_if (w.fallback);
  GstMapInfo mi, mo;
  fail_unless (gst_buffer_map (in, &mi, GST_MAP_READ));
  fail_unless (gst_buffer_map (out, &mo, GST_MAP_READ));
  const gint stride = GST_ROUND_UP_4 (FW * 3);
  const guint8 *corner = mo.data + w.rect.y * stride + w.rect.x * 3;
  fail_unless (corner[0] == 0 && corner[1] == 255 && corner[2] == 0);   /* green */
  const gint cx = w.rect.x + w.rect.width / 2, cy = w.rect.y + w.rect.height / 2;
  const guint8 *centre = mo.data + cy * stride + cx * 3;
  fail_unless (centre[0] == (cx & 0xff) && centre[1] == (cy & 0xff));  /* untouched */
  /* the shared input was not painted (copy on write) */
  const guint8 *in_corner = mi.data + w.rect.y * stride + w.rect.x * 3;
  fail_unless (in_corner[0] == (w.rect.x & 0xff) && in_corner[1] == (w.rect.y & 0xff));
  gst_buffer_unmap (in, &mi);
  gst_buffer_unmap (out, &mo);
  gst_buffer_unref (in);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_events)
{
  GstHarness *h = new_harness ("RGB", FW, FH, NULL);
  gst_buffer_unref (push_pull (h, "RGB", FW, FH, 0));
  GstEvent *ev;
  while ((ev = gst_harness_try_pull_upstream_event (h)))
    gst_event_unref (ev);
  /* feedback is consumed here */
  send_feedback (h, FALSE, 100, 100, 4, 0, 0);
  while ((ev = gst_harness_try_pull_upstream_event (h))) {
    const GstStructure *s = gst_event_get_structure (ev);
    fail_if (s && gst_structure_has_name (s, GST_CS_EVENT_WINDOW_FEEDBACK));
    gst_event_unref (ev);
  }
  /* other custom upstream events pass on */
  fail_unless (gst_harness_push_upstream_event (h,
          gst_event_new_custom (GST_EVENT_CUSTOM_UPSTREAM,
              gst_structure_new_empty ("someone/else"))));
  gboolean seen = FALSE;
  while ((ev = gst_harness_try_pull_upstream_event (h))) {
    const GstStructure *s = gst_event_get_structure (ev);
    if (s && gst_structure_has_name (s, "someone/else"))
      seen = TRUE;
    gst_event_unref (ev);
  }
  fail_unless (seen);
  /* malformed feedback (wrong field types, negative spread) does not break anything */
  fail_unless (gst_harness_push_upstream_event (h,
          gst_event_new_custom (GST_EVENT_CUSTOM_UPSTREAM,
              gst_structure_new (GST_CS_EVENT_WINDOW_FEEDBACK, "cx", G_TYPE_STRING,
                  "left", "sigma-x", G_TYPE_DOUBLE, -5.0, "lost", G_TYPE_BOOLEAN,
                  FALSE, NULL))));
  GstBuffer *out = push_pull (h, "RGB", FW, FH, 1);
  GstCsWindow w;
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_unless (w.rect.width > 0 && w.rect.x >= 0 && w.rect.x + w.rect.width <= FW);
  gst_buffer_unref (out);
  /* a flush forgets the prediction */
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_start ()));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_stop (TRUE)));
  GstSegment seg;
  gst_segment_init (&seg, GST_FORMAT_TIME);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
  out = push_pull (h, "RGB", FW, FH, 2);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  fail_unless (w.fallback);
  gst_buffer_unref (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- properties while playing, state changes ------------------------------------- */

static GValue *
make_double (gdouble v)
{
  GValue *val = g_new0 (GValue, 1);
  g_value_init (val, G_TYPE_DOUBLE);
  g_value_set_double (val, v);
  return val;
}

static GValue *
make_int (gint v)
{
  GValue *val = g_new0 (GValue, 1);
  g_value_init (val, G_TYPE_INT);
  g_value_set_int (val, v);
  return val;
}

static void
free_value (GValue * v)
{
  g_value_unset (v);
  g_free (v);
}

GST_START_TEST (test_properties_while_playing)
{
  GstHarness *h = new_harness ("RGBA", FW, FH, NULL);
  GValue *tol = make_double (25.0), *step = make_double (1.5), *scale = make_double (2.0),
      *order = make_int (5), *minw = make_int (200), *maxw = make_int (100),
      *lost = make_int (0), *widen = make_double (4.0);
  GValue b = G_VALUE_INIT;
  g_value_init (&b, G_TYPE_BOOLEAN);
  g_value_set_boolean (&b, TRUE);
  GstHarnessThread *t[] = {
    gst_harness_stress_property_start_full (h, "tolerance", tol, 100),
    gst_harness_stress_property_start_full (h, "lms-step", step, 100),
    gst_harness_stress_property_start_full (h, "scale-x", scale, 100),
    gst_harness_stress_property_start_full (h, "lms-order", order, 100),
    gst_harness_stress_property_start_full (h, "min-width", minw, 100),
    gst_harness_stress_property_start_full (h, "max-width", maxw, 100),
    gst_harness_stress_property_start_full (h, "lost-frames", lost, 100),
    gst_harness_stress_property_start_full (h, "widen", widen, 100),
    gst_harness_stress_property_start_full (h, "draw", &b, 100),
  };
  gint64 end = g_get_monotonic_time () + 300 * G_TIME_SPAN_MILLISECOND;
  guint64 n = 0;
  /* at least 300 ms of stress and 30 frames (valgrind is slow) */
  while (g_get_monotonic_time () < end || n < 30) {
    send_feedback (h, n % 7 == 0, 100.0 + (n % 50), 80.0, 5.0, 1.0, 0.0);
    GstBuffer *out = push_pull (h, "RGBA", FW, FH, n++);
    GstCsWindow w;
    fail_unless (gst_cs_buffer_get_window (out, &w));
    fail_unless (w.rect.x >= 0 && w.rect.y >= 0 && w.rect.width > 0 && w.rect.height > 0);
    fail_unless (w.rect.x + w.rect.width <= FW && w.rect.y + w.rect.height <= FH);
    gst_buffer_unref (out);
  }
  for (guint i = 0; i < G_N_ELEMENTS (t); i++)
    gst_harness_stress_thread_stop (t[i]);
  fail_unless (n > 10);
  /* the last values took effect: min-width 200 > max-width 100 is rejected with a
   * warning, the others apply; the window still comes out sane */
  gdouble v;
  g_object_get (h->element, "tolerance", &v, NULL);
  fail_unless_equals_float (v, 25.0);
  free_value (tol);
  free_value (step);
  free_value (scale);
  free_value (order);
  free_value (minw);
  free_value (maxw);
  free_value (lost);
  free_value (widen);
  g_value_unset (&b);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_live_tuning_applies)
{
  GstHarness *h = new_harness ("RGB", FW, FH, "error-margin", 0.0, NULL);
  GstCsWindow w;
  gst_buffer_unref (push_pull (h, "RGB", FW, FH, 0));
  send_feedback (h, FALSE, 160, 120, 5, 0, 0);
  GstBuffer *out = push_pull (h, "RGB", FW, FH, 1);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  gst_buffer_unref (out);
  fail_unless (abs (w.rect.width - (6 * 5 + 16)) <= 2, "width %d", w.rect.width);
  g_object_set (h->element, "tolerance", 30.0, "scale-y", 2.0, NULL);
  out = push_pull (h, "RGB", FW, FH, 2);
  fail_unless (gst_cs_buffer_get_window (out, &w));
  gst_buffer_unref (out);
  fail_unless (abs (w.rect.width - (6 * 5 + 60)) <= 2, "width %d", w.rect.width);
  fail_unless (abs (w.rect.height - (2 * 5 + 60)) <= 2, "height %d", w.rect.height);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_state_changes)
{
  for (gint mode = 0; mode < 2; mode++) {
    GstElement *e = gst_element_factory_make ("windowcrop", NULL);
    fail_unless (e != NULL);
    g_object_set (e, "mode", mode, NULL);
    const GstState seq[] = { GST_STATE_READY, GST_STATE_PAUSED, GST_STATE_PLAYING,
      GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_NULL, GST_STATE_PLAYING,
      GST_STATE_NULL
    };
    for (guint i = 0; i < G_N_ELEMENTS (seq); i++)
      fail_unless (gst_element_set_state (e, seq[i]) != GST_STATE_CHANGE_FAILURE);
    gst_object_unref (e);

    /* and with data: stream, stop, restart, stream again */
    GstHarness *h = new_harness ("xRGB", FW, FH, "mode", mode, NULL);
    for (gint round = 0; round < 3; round++) {
      send_feedback (h, FALSE, 100, 100, 4, 0, 0);
      GstBuffer *out = push_pull (h, "xRGB", FW, FH, round);
      GstCsWindow w;
      fail_unless (gst_cs_buffer_get_window (out, &w));
      gst_buffer_unref (out);
      fail_unless (gst_element_set_state (h->element, GST_STATE_NULL) ==
          GST_STATE_CHANGE_SUCCESS);
      fail_unless (gst_element_set_state (h->element, GST_STATE_PLAYING) !=
          GST_STATE_CHANGE_FAILURE);
      /* caps are sent again after the restart */
      gchar *caps = g_strdup_printf (CAPS_FMT, "xRGB", FW, FH);
      gst_harness_set_src_caps_str (h, caps);
      g_free (caps);
    }
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

static Suite *
windowcrop_suite (void)
{
  Suite *s = suite_create ("windowcrop");
  TCase *tc = tcase_create ("general");
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_crop_geometry);
  tcase_add_test (tc, test_crop_larger_than_frame);
  tcase_add_test (tc, test_roi_translation);
  tcase_add_test (tc, test_mark_zero_copy);
  tcase_add_test (tc, test_feedback_moves_and_shrinks);
  tcase_add_test (tc, test_loss_fallback);
  tcase_add_test (tc, test_camera_shift);
  tcase_add_test (tc, test_draw);
  tcase_add_test (tc, test_events);
  tcase_add_test (tc, test_properties_while_playing);
  tcase_add_test (tc, test_live_tuning_applies);
  tcase_add_test (tc, test_state_changes);
  return s;
}

GST_CHECK_MAIN (windowcrop);
