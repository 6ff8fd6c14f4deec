/* tests/elements/metas — the colorservo ROI metas seen by other GStreamer elements:
 * distinct ids an application looks up, the params kept and scaled through
 * videoscale (rect, centre, spreads and the ellipse, exactly), and the target kept
 * through videocrop by the "colorservo-target" custom meta. See gstcsmeta.h. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <math.h>

#include "gstcsmeta.h"

#define W 160
#define H 120
#define CAPS_IN "video/x-raw,format=RGB,width=160,height=120,framerate=30/1"

static cs_target
sample_target (void)
{
  cs_target t = cs_target_lost ();
  t.lost = false;
  t.cx = 60.0;
  t.cy = 50.0;
  t.major = 12.0;
  t.minor = 6.0;
  t.angle = 30.0;
  t.radius = 8.0;
  t.area = 200.0;
  t.sigma_x = 5.0;
  t.sigma_y = 4.0;
  t.p_o = 0.2;
  t.confidence = 0.9;
  t.lighting = 1;
  t.bbox = (cs_rect) { 48, 40, 24, 20 };
  return t;
}

/* A frame carrying a target, a search window and a ground-truth ROI. */
static GstBuffer *
frame_with_metas (void)
{
  GstBuffer *buf = gst_buffer_new_allocate (NULL, W * H * 3, NULL);
  gst_buffer_memset (buf, 0, 0x40, W * H * 3);
  GST_BUFFER_PTS (buf) = 0;
  GST_BUFFER_DURATION (buf) = GST_SECOND / 30;
  cs_target t = sample_target ();
  fail_unless (gst_cs_buffer_add_target_meta_full (buf, &t, W, H) != NULL);
  GstCsWindow w = { { 20, 10, 100, 80 }, 0, 0, W, H, FALSE };
  fail_unless (gst_cs_buffer_add_window_meta (buf, &w) != NULL);
  fail_unless (gst_cs_buffer_add_roi (buf, GST_CS_ROI_GROUND_TRUTH,
          GST_CS_ROI_ID_GROUND_TRUTH, 50, 40, 20, 20,
          gst_structure_new (GST_CS_GROUND_TRUTH_PARAMS, "cx", G_TYPE_DOUBLE, 61.0,
              "cy", G_TYPE_DOUBLE, 49.0, "radius", G_TYPE_DOUBLE, 9.0,
              "pixels", G_TYPE_INT, 250, NULL)) != NULL);
  return buf;
}

static GstBuffer *
run_through (const gchar *launch, GstBuffer *in)
{
  GstHarness *h = gst_harness_new_parse (launch);
  gst_harness_set_src_caps_str (h, CAPS_IN);
  fail_unless_equals_int (gst_harness_push (h, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull (h);
  fail_unless (out != NULL, "%s produced no buffer", launch);
  gst_harness_teardown (h);
  return out;
}

static gdouble
field_d (const GstStructure *s, const gchar *f)
{
  gdouble v = NAN;
  fail_unless (gst_structure_get_double (s, f, &v), "%s has no %s",
      gst_structure_get_name (s), f);
  return v;
}

static const GstStructure *
roi_params (GstBuffer *buf, gint id, const gchar *type, const gchar *params)
{
  GstVideoRegionOfInterestMeta *roi = gst_buffer_get_video_region_of_interest_meta_id (buf,
      id);
  fail_unless (roi != NULL, "no ROI with id 0x%x", id);
  fail_unless_equals_string (g_quark_to_string (roi->roi_type), type);
  const GstStructure *s = gst_video_region_of_interest_meta_get_param (roi, params);
  fail_unless (s != NULL, "ROI %s lost its %s params", type, params);
  return s;
}

GST_START_TEST (test_ids_distinct)
{
  GstBuffer *buf = frame_with_metas ();
  roi_params (buf, GST_CS_ROI_ID_TARGET, GST_CS_ROI_TARGET, GST_CS_TARGET_PARAMS);
  roi_params (buf, GST_CS_ROI_ID_WINDOW, GST_CS_ROI_WINDOW, GST_CS_WINDOW_PARAMS);
  roi_params (buf, GST_CS_ROI_ID_GROUND_TRUTH, GST_CS_ROI_GROUND_TRUTH,
      GST_CS_GROUND_TRUTH_PARAMS);
  fail_unless (gst_buffer_get_video_region_of_interest_meta_id (buf, 0) == NULL,
      "no colorservo ROI may have id 0, the id every other element uses first");
  cs_target t;
  fail_unless (gst_cs_buffer_get_target (buf, &t));
  fail_unless (fabs (t.cx - 60.0) < 1e-9 && t.bbox.width == 24);
  gst_buffer_unref (buf);
}
GST_END_TEST;

/* A point on the ellipse (a, b, θ) scaled by (sx, sy) must lie on the scaled ellipse. */
static gdouble
ellipse_residual (gdouble a, gdouble b, gdouble th, gdouble na, gdouble nb, gdouble nth,
    gdouble sx, gdouble sy)
{
  gdouble worst = 0.0;
  const gdouble r = th * G_PI / 180.0, nr = nth * G_PI / 180.0;
  for (int k = 0; k < 36; k++) {
    const gdouble p = k * G_PI / 18.0;
    const gdouble x = sx * (a * cos (p) * cos (r) - b * sin (p) * sin (r));
    const gdouble y = sy * (a * cos (p) * sin (r) + b * sin (p) * cos (r));
    const gdouble u = x * cos (nr) + y * sin (nr), v = -x * sin (nr) + y * cos (nr);
    worst = MAX (worst, fabs (u * u / (na * na) + v * v / (nb * nb) - 1.0));
  }
  return worst;
}

GST_START_TEST (test_params_scale_exact)
{
  GstStructure *s = gst_structure_new (GST_CS_TARGET_PARAMS, "cx", G_TYPE_DOUBLE, 10.0,
      "cy", G_TYPE_DOUBLE, 20.0, "major", G_TYPE_DOUBLE, 12.0, "minor", G_TYPE_DOUBLE, 6.0,
      "angle", G_TYPE_DOUBLE, 30.0, "radius", G_TYPE_DOUBLE, 8.0, "area", G_TYPE_DOUBLE,
      200.0, "sigma-x", G_TYPE_DOUBLE, 5.0, "sigma-y", G_TYPE_DOUBLE, 4.0,
      "lighting", G_TYPE_INT, 2, NULL);
  const gdouble sc[][2] = { { 2.0, 2.0 }, { 2.0, 0.5 }, { 0.25, 3.0 } };
  for (guint i = 0; i < G_N_ELEMENTS (sc); i++) {
    GstStructure *o = gst_cs_roi_params_scale (s, sc[i][0], sc[i][1]);
    fail_unless (fabs (field_d (o, "cx") - 10.0 * sc[i][0]) < 1e-9);
    fail_unless (fabs (field_d (o, "cy") - 20.0 * sc[i][1]) < 1e-9);
    fail_unless (fabs (field_d (o, "sigma-y") - 4.0 * sc[i][1]) < 1e-9);
    fail_unless (fabs (field_d (o, "area") - 200.0 * sc[i][0] * sc[i][1]) < 1e-9);
    fail_unless (fabs (field_d (o, "radius") - 8.0 * sqrt (sc[i][0] * sc[i][1])) < 1e-9);
    const gdouble res = ellipse_residual (12.0, 6.0, 30.0, field_d (o, "major"),
        field_d (o, "minor"), field_d (o, "angle"), sc[i][0], sc[i][1]);
    fail_unless (res < 1e-9, "scale %g×%g: scaled boundary off the ellipse by %g",
        sc[i][0], sc[i][1], res);
    fail_unless (field_d (o, "major") >= field_d (o, "minor"));
    gint li = -1;
    fail_unless (gst_structure_get_int (o, "lighting", &li) && li == 2);
    gst_structure_free (o);
  }
  gst_structure_free (s);
}
GST_END_TEST;

GST_START_TEST (test_through_videoscale)
{
  /* 160×120 → 320×60: sx = 2, sy = 0.5 */
  GstBuffer *out = run_through ("videoscale ! capsfilter caps=video/x-raw,width=320,height=60",
      frame_with_metas ());
  GstVideoRegionOfInterestMeta *roi = gst_buffer_get_video_region_of_interest_meta_id (out,
      GST_CS_ROI_ID_TARGET);
  fail_unless (roi != NULL, "target ROI lost by videoscale");
  fail_unless (roi->x == 96 && roi->y == 20 && roi->w == 48 && roi->h == 10,
      "rect %u,%u %ux%u", roi->x, roi->y, roi->w, roi->h);
  const GstStructure *s = roi_params (out, GST_CS_ROI_ID_TARGET, GST_CS_ROI_TARGET,
      GST_CS_TARGET_PARAMS);
  fail_unless (fabs (field_d (s, "cx") - 120.0) < 1e-9, "cx %g", field_d (s, "cx"));
  fail_unless (fabs (field_d (s, "cy") - 25.0) < 1e-9, "cy %g", field_d (s, "cy"));
  fail_unless (fabs (field_d (s, "sigma-x") - 10.0) < 1e-9);
  fail_unless (fabs (field_d (s, "confidence") - 0.9) < 1e-9);
  fail_unless (ellipse_residual (12.0, 6.0, 30.0, field_d (s, "major"), field_d (s, "minor"),
          field_d (s, "angle"), 2.0, 0.5) < 1e-9);
  cs_target t;
  fail_unless (gst_cs_buffer_get_target (out, &t));
  fail_unless (!t.lost && fabs (t.cx - 120.0) < 1e-9 && t.bbox.x == 96);

  const GstStructure *w = roi_params (out, GST_CS_ROI_ID_WINDOW, GST_CS_ROI_WINDOW,
      GST_CS_WINDOW_PARAMS);
  gint fw = 0, fh = 0;
  fail_unless (gst_structure_get_int (w, "full-width", &fw) && fw == 320);
  fail_unless (gst_structure_get_int (w, "full-height", &fh) && fh == 60);
  const GstStructure *g = roi_params (out, GST_CS_ROI_ID_GROUND_TRUTH,
      GST_CS_ROI_GROUND_TRUTH, GST_CS_GROUND_TRUTH_PARAMS);
  fail_unless (fabs (field_d (g, "cx") - 122.0) < 1e-9);
  fail_unless (fabs (field_d (g, "radius") - 9.0) < 1e-9);     /* √(2·0.5) = 1 */

  /* the custom meta is copied as measured, in the 160×120 frame */
  GstCustomMeta *cm = gst_buffer_get_custom_meta (out, GST_CS_TARGET_CUSTOM_META);
  fail_unless (cm != NULL, "colorservo-target custom meta lost by videoscale");
  GstStructure *cs = gst_custom_meta_get_structure (cm);
  fail_unless (fabs (field_d (cs, "cx") - 60.0) < 1e-9);
  fail_unless (gst_structure_get_int (cs, "frame-width", &fw) && fw == W);
  gst_buffer_unref (out);
}
GST_END_TEST;

GST_START_TEST (test_through_videocrop)
{
  GstBuffer *out = run_through ("videocrop left=10 top=20 right=30 bottom=0",
      frame_with_metas ());
  /* GStreamer 1.22's videocrop drops every ROI; the custom meta carries the target */
  GstCustomMeta *cm = gst_buffer_get_custom_meta (out, GST_CS_TARGET_CUSTOM_META);
  fail_unless (cm != NULL, "colorservo-target custom meta lost by videocrop");
  GstStructure *cs = gst_custom_meta_get_structure (cm);
  fail_unless (fabs (field_d (cs, "cx") - 60.0) < 1e-9);
  fail_unless (fabs (field_d (cs, "major") - 12.0) < 1e-9);
  gint fw = 0, fh = 0, lighting = -1;
  guint x = 0;
  gboolean lost = TRUE;
  fail_unless (gst_structure_get_int (cs, "frame-width", &fw) && fw == W);
  fail_unless (gst_structure_get_int (cs, "frame-height", &fh) && fh == H);
  fail_unless (gst_structure_get_uint (cs, "x", &x) && x == 48);
  fail_unless (gst_structure_get_int (cs, "lighting", &lighting) && lighting == 1);
  fail_unless (gst_structure_get_boolean (cs, "lost", &lost) && !lost);
  gst_buffer_unref (out);

  /* videoscale then videocrop: the custom meta still says what was measured */
  out = run_through ("videoscale ! capsfilter caps=video/x-raw,width=320,height=240 ! videocrop left=8",
      frame_with_metas ());
  cm = gst_buffer_get_custom_meta (out, GST_CS_TARGET_CUSTOM_META);
  fail_unless (cm != NULL);
  fail_unless (fabs (field_d (gst_custom_meta_get_structure (cm), "cy") - 50.0) < 1e-9);
  gst_buffer_unref (out);
}
GST_END_TEST;

static Suite *
metas_suite (void)
{
  Suite *s = suite_create ("metas");
  TCase *tc = tcase_create ("metas");
  tcase_add_test (tc, test_ids_distinct);
  tcase_add_test (tc, test_params_scale_exact);
  tcase_add_test (tc, test_through_videoscale);
  tcase_add_test (tc, test_through_videocrop);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (metas);
