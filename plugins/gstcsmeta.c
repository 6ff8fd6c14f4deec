/* colorservo — metas and events shared by the elements; see gstcsmeta.h. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include "gstcsmeta.h"

#include <math.h>

static GstVideoRegionOfInterestMeta *
find_roi (GstBuffer *buf, const gchar *type)
{
  gpointer state = NULL;
  GstMeta *m;
  GQuark q = g_quark_from_static_string (type);
  while ((m = gst_buffer_iterate_meta_filtered (buf, &state,
              GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) m;
    if (roi->roi_type == q)
      return roi;
  }
  return NULL;
}

static gboolean
finite_target (const cs_target *t)
{
  return isfinite (t->cx) && isfinite (t->cy) && isfinite (t->major) &&
      isfinite (t->minor) && isfinite (t->angle) && isfinite (t->radius) &&
      isfinite (t->area) && isfinite (t->sigma_x) && isfinite (t->sigma_y) &&
      isfinite (t->confidence) && isfinite (t->p_o);
}

GstVideoRegionOfInterestMeta *
gst_cs_buffer_add_target_meta (GstBuffer *buf, const cs_target *t)
{
  g_return_val_if_fail (GST_IS_BUFFER (buf) && t, NULL);
  cs_target v = *t;
  if (!finite_target (&v)) {
    v = cs_target_lost ();
  }
  guint x = 0, y = 0, w = 0, h = 0;
  if (!v.lost && v.bbox.width > 0 && v.bbox.height > 0) {
    x = MAX (v.bbox.x, 0);
    y = MAX (v.bbox.y, 0);
    w = v.bbox.width;
    h = v.bbox.height;
  }
  GstVideoRegionOfInterestMeta *roi =
      gst_buffer_add_video_region_of_interest_meta (buf, GST_CS_ROI_TARGET, x, y, w, h);
  if (!roi)
    return NULL;
  GstStructure *s = gst_structure_new (GST_CS_TARGET_PARAMS,
      "cx", G_TYPE_DOUBLE, v.cx, "cy", G_TYPE_DOUBLE, v.cy,
      "major", G_TYPE_DOUBLE, v.major, "minor", G_TYPE_DOUBLE, v.minor,
      "angle", G_TYPE_DOUBLE, v.angle, "radius", G_TYPE_DOUBLE, v.radius,
      "area", G_TYPE_DOUBLE, v.area,
      "sigma-x", G_TYPE_DOUBLE, v.sigma_x, "sigma-y", G_TYPE_DOUBLE, v.sigma_y,
      "p-o", G_TYPE_DOUBLE, v.p_o, "confidence", G_TYPE_DOUBLE, v.confidence,
      "lighting", G_TYPE_INT, v.lighting, "lost", G_TYPE_BOOLEAN, (gboolean) v.lost,
      NULL);
  gst_video_region_of_interest_meta_add_param (roi, s);
  return roi;
}

static gdouble
get_d (const GstStructure *s, const gchar *f)
{
  gdouble v = 0.0;
  if (!gst_structure_get_double (s, f, &v) || !isfinite (v))
    v = 0.0;
  return v;
}

gboolean
gst_cs_buffer_get_target (GstBuffer *buf, cs_target *t)
{
  g_return_val_if_fail (GST_IS_BUFFER (buf) && t, FALSE);
  GstVideoRegionOfInterestMeta *roi = find_roi (buf, GST_CS_ROI_TARGET);
  if (!roi)
    return FALSE;
  GstStructure *s = gst_video_region_of_interest_meta_get_param (roi, GST_CS_TARGET_PARAMS);
  if (!s)
    return FALSE;
  gboolean lost = TRUE;
  gint lighting = -1;
  gst_structure_get_boolean (s, "lost", &lost);
  gst_structure_get_int (s, "lighting", &lighting);
  *t = cs_target_lost ();
  t->lost = lost;
  t->cx = get_d (s, "cx");
  t->cy = get_d (s, "cy");
  t->major = get_d (s, "major");
  t->minor = get_d (s, "minor");
  t->angle = get_d (s, "angle");
  t->radius = get_d (s, "radius");
  t->area = get_d (s, "area");
  t->sigma_x = get_d (s, "sigma-x");
  t->sigma_y = get_d (s, "sigma-y");
  t->p_o = get_d (s, "p-o");
  t->confidence = get_d (s, "confidence");
  t->lighting = lighting;
  t->bbox.x = roi->x;
  t->bbox.y = roi->y;
  t->bbox.width = roi->w;
  t->bbox.height = roi->h;
  return TRUE;
}

GstVideoRegionOfInterestMeta *
gst_cs_buffer_add_window_meta (GstBuffer *buf, const GstCsWindow *w)
{
  g_return_val_if_fail (GST_IS_BUFFER (buf) && w, NULL);
  GstVideoRegionOfInterestMeta *roi = gst_buffer_add_video_region_of_interest_meta (buf,
      GST_CS_ROI_WINDOW, MAX (w->rect.x, 0), MAX (w->rect.y, 0),
      MAX (w->rect.width, 0), MAX (w->rect.height, 0));
  if (!roi)
    return NULL;
  gst_video_region_of_interest_meta_add_param (roi, gst_structure_new (GST_CS_WINDOW_PARAMS,
          "offset-x", G_TYPE_INT, w->offset_x, "offset-y", G_TYPE_INT, w->offset_y,
          "full-width", G_TYPE_INT, w->full_width, "full-height", G_TYPE_INT, w->full_height,
          "fallback", G_TYPE_BOOLEAN, w->fallback, NULL));
  return roi;
}

gboolean
gst_cs_buffer_get_window (GstBuffer *buf, GstCsWindow *w)
{
  g_return_val_if_fail (GST_IS_BUFFER (buf) && w, FALSE);
  GstVideoRegionOfInterestMeta *roi = find_roi (buf, GST_CS_ROI_WINDOW);
  if (!roi)
    return FALSE;
  GstStructure *s = gst_video_region_of_interest_meta_get_param (roi, GST_CS_WINDOW_PARAMS);
  memset (w, 0, sizeof *w);
  w->rect.x = roi->x;
  w->rect.y = roi->y;
  w->rect.width = roi->w;
  w->rect.height = roi->h;
  if (s) {
    gst_structure_get_int (s, "offset-x", &w->offset_x);
    gst_structure_get_int (s, "offset-y", &w->offset_y);
    gst_structure_get_int (s, "full-width", &w->full_width);
    gst_structure_get_int (s, "full-height", &w->full_height);
    gst_structure_get_boolean (s, "fallback", &w->fallback);
  }
  return TRUE;
}

static gboolean
finite_all (const gdouble *v, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (!isfinite (v[i]))
      return FALSE;
  return TRUE;
}

GstEvent *
gst_cs_window_feedback_event_new (const GstCsWindowFeedback *fb)
{
  g_return_val_if_fail (fb, NULL);
  const gdouble v[] = { fb->cx, fb->cy, fb->sigma_x, fb->sigma_y, fb->radius,
    fb->shift_x, fb->shift_y };
  g_return_val_if_fail (finite_all (v, G_N_ELEMENTS (v)), NULL);
  return gst_event_new_custom (GST_EVENT_CUSTOM_UPSTREAM,
      gst_structure_new (GST_CS_EVENT_WINDOW_FEEDBACK,
          "lost", G_TYPE_BOOLEAN, fb->lost,
          "cx", G_TYPE_DOUBLE, fb->cx, "cy", G_TYPE_DOUBLE, fb->cy,
          "sigma-x", G_TYPE_DOUBLE, fb->sigma_x, "sigma-y", G_TYPE_DOUBLE, fb->sigma_y,
          "radius", G_TYPE_DOUBLE, fb->radius,
          "shift-x", G_TYPE_DOUBLE, fb->shift_x, "shift-y", G_TYPE_DOUBLE, fb->shift_y,
          "pts", G_TYPE_UINT64, (guint64) fb->pts, NULL));
}

gboolean
gst_cs_window_feedback_event_parse (GstEvent *event, GstCsWindowFeedback *fb)
{
  g_return_val_if_fail (GST_IS_EVENT (event) && fb, FALSE);
  if (GST_EVENT_TYPE (event) != GST_EVENT_CUSTOM_UPSTREAM)
    return FALSE;
  const GstStructure *s = gst_event_get_structure (event);
  if (!s || !gst_structure_has_name (s, GST_CS_EVENT_WINDOW_FEEDBACK))
    return FALSE;
  guint64 pts = GST_CLOCK_TIME_NONE;
  memset (fb, 0, sizeof *fb);
  fb->lost = TRUE;
  gst_structure_get_boolean (s, "lost", &fb->lost);
  fb->cx = get_d (s, "cx");
  fb->cy = get_d (s, "cy");
  fb->sigma_x = get_d (s, "sigma-x");
  fb->sigma_y = get_d (s, "sigma-y");
  fb->radius = get_d (s, "radius");
  fb->shift_x = get_d (s, "shift-x");
  fb->shift_y = get_d (s, "shift-y");
  gst_structure_get_uint64 (s, "pts", &pts);
  fb->pts = pts;
  return TRUE;
}

GstEvent *
gst_cs_head_pose_event_new (const GstCsHeadPose *p)
{
  g_return_val_if_fail (p, NULL);
  const gdouble v[] = { p->pan, p->tilt, p->pan_rate, p->tilt_rate };
  g_return_val_if_fail (finite_all (v, G_N_ELEMENTS (v)), NULL);
  return gst_event_new_custom (GST_EVENT_CUSTOM_UPSTREAM,
      gst_structure_new (GST_CS_EVENT_HEAD_POSE,
          "pan", G_TYPE_DOUBLE, p->pan, "tilt", G_TYPE_DOUBLE, p->tilt,
          "pan-rate", G_TYPE_DOUBLE, p->pan_rate, "tilt-rate", G_TYPE_DOUBLE, p->tilt_rate,
          "running-time", G_TYPE_UINT64, (guint64) p->running_time, NULL));
}

gboolean
gst_cs_head_pose_event_parse (GstEvent *event, GstCsHeadPose *p)
{
  g_return_val_if_fail (GST_IS_EVENT (event) && p, FALSE);
  if (GST_EVENT_TYPE (event) != GST_EVENT_CUSTOM_UPSTREAM)
    return FALSE;
  const GstStructure *s = gst_event_get_structure (event);
  if (!s || !gst_structure_has_name (s, GST_CS_EVENT_HEAD_POSE))
    return FALSE;
  if (!gst_structure_has_field (s, "pan") || !gst_structure_has_field (s, "tilt"))
    return FALSE;
  guint64 rt = GST_CLOCK_TIME_NONE;
  p->pan = get_d (s, "pan");
  p->tilt = get_d (s, "tilt");
  p->pan_rate = get_d (s, "pan-rate");
  p->tilt_rate = get_d (s, "tilt-rate");
  gst_structure_get_uint64 (s, "running-time", &rt);
  p->running_time = rt;
  return TRUE;
}
