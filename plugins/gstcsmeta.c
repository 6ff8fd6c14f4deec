/* colorservo — metas and events shared by the elements; see gstcsmeta.h. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include "gstcsmeta.h"

#include <math.h>

/* ---- the colorservo implementation of the ROI meta API ---------------------------- */

static gboolean
cs_roi_init (GstMeta *meta, gpointer params, GstBuffer *buffer)
{
  GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) meta;
  roi->roi_type = 0;
  roi->id = 0;
  roi->parent_id = 0;
  roi->x = roi->y = roi->w = roi->h = 0;
  roi->params = NULL;
  return TRUE;
}

static void
cs_roi_free (GstMeta *meta, GstBuffer *buffer)
{
  GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) meta;
  g_list_free_full (roi->params, (GDestroyNotify) gst_structure_free);
  roi->params = NULL;
}

static void
scale_field (GstStructure *s, const gchar *f, gdouble k)
{
  gdouble v;
  if (gst_structure_get_double (s, f, &v) && isfinite (v))
    gst_structure_set (s, f, G_TYPE_DOUBLE, v * k, NULL);
}

static void
scale_int_field (GstStructure *s, const gchar *f, gdouble k)
{
  gint v;
  if (gst_structure_get_int (s, f, &v))
    gst_structure_set (s, f, G_TYPE_INT, (gint) CLAMP (lround (v * k), G_MININT, G_MAXINT),
        NULL);
}

/* Ellipse (a, b, θ) under S = diag(sx, sy): M' = S R diag(a², b²) Rᵀ S. */
static void
scale_ellipse (GstStructure *s, gdouble sx, gdouble sy)
{
  gdouble a, b, th;
  if (!gst_structure_get_double (s, "major", &a) ||
      !gst_structure_get_double (s, "minor", &b) ||
      !gst_structure_get_double (s, "angle", &th) || !isfinite (a) || !isfinite (b) ||
      !isfinite (th))
    return;
  const gdouble r = th * G_PI / 180.0, c = cos (r), sn = sin (r);
  const gdouble a2 = a * a, b2 = b * b;
  const gdouble m11 = (c * c * a2 + sn * sn * b2) * sx * sx;
  const gdouble m22 = (sn * sn * a2 + c * c * b2) * sy * sy;
  const gdouble m12 = c * sn * (a2 - b2) * sx * sy;
  const gdouble mean = 0.5 * (m11 + m22), d = hypot (0.5 * (m11 - m22), m12);
  const gdouble l1 = mean + d, l2 = MAX (mean - d, 0.0);
  gdouble na = 0.5 * atan2 (2.0 * m12, m11 - m22) * 180.0 / G_PI;
  if (d == 0.0)
    na = th;                    /* a circle: keep the angle given */
  gst_structure_set (s, "major", G_TYPE_DOUBLE, sqrt (l1), "minor", G_TYPE_DOUBLE,
      sqrt (l2), "angle", G_TYPE_DOUBLE, na, NULL);
}

GstStructure *
gst_cs_roi_params_scale (const GstStructure *in, gdouble sx, gdouble sy)
{
  g_return_val_if_fail (in, NULL);
  GstStructure *s = gst_structure_copy (in);
  if (!isfinite (sx) || !isfinite (sy) || sx <= 0.0 || sy <= 0.0)
    return s;
  const gdouble sr = sqrt (sx * sy);
  if (gst_structure_has_name (s, GST_CS_TARGET_PARAMS)) {
    scale_field (s, "cx", sx);
    scale_field (s, "cy", sy);
    scale_field (s, "sigma-x", sx);
    scale_field (s, "sigma-y", sy);
    scale_field (s, "radius", sr);
    scale_field (s, "area", sx * sy);
    scale_ellipse (s, sx, sy);
  } else if (gst_structure_has_name (s, GST_CS_WINDOW_PARAMS)) {
    scale_int_field (s, "offset-x", sx);
    scale_int_field (s, "offset-y", sy);
    scale_int_field (s, "full-width", sx);
    scale_int_field (s, "full-height", sy);
  } else if (gst_structure_has_name (s, GST_CS_GROUND_TRUTH_PARAMS)) {
    scale_field (s, "cx", sx);
    scale_field (s, "cy", sy);
    scale_field (s, "radius", sr);
    scale_int_field (s, "pixels", sx * sy);
  }
  return s;
}

static gboolean
cs_roi_transform (GstBuffer *dest, GstMeta *meta, GstBuffer *buffer, GQuark type,
    gpointer data)
{
  const GstVideoRegionOfInterestMeta *src = (const GstVideoRegionOfInterestMeta *) meta;
  GstVideoRegionOfInterestMeta *dst;
  gdouble sx = 1.0, sy = 1.0;
  guint x = src->x, y = src->y, w = src->w, h = src->h;

  if (GST_VIDEO_META_TRANSFORM_IS_SCALE (type)) {
    const GstVideoMetaTransform *tr = data;
    const gint ow = GST_VIDEO_INFO_WIDTH (tr->in_info);
    const gint oh = GST_VIDEO_INFO_HEIGHT (tr->in_info);
    const gint nw = GST_VIDEO_INFO_WIDTH (tr->out_info);
    const gint nh = GST_VIDEO_INFO_HEIGHT (tr->out_info);
    if (ow <= 0 || oh <= 0 || nw <= 0 || nh <= 0)
      return FALSE;
    sx = (gdouble) nw / ow;
    sy = (gdouble) nh / oh;
    x = (guint) (((guint64) src->x * nw) / ow);
    y = (guint) (((guint64) src->y * nh) / oh);
    w = (guint) (((guint64) src->w * nw) / ow);
    h = (guint) (((guint64) src->h * nh) / oh);
  } else if (!GST_META_TRANSFORM_IS_COPY (type)) {
    return FALSE;
  }
  dst = (GstVideoRegionOfInterestMeta *) gst_buffer_add_meta (dest,
      gst_cs_roi_meta_get_info (), NULL);
  if (!dst)
    return FALSE;
  dst->roi_type = src->roi_type;
  dst->id = src->id;
  dst->parent_id = src->parent_id;
  dst->x = x;
  dst->y = y;
  dst->w = w;
  dst->h = h;
  for (GList *l = src->params; l; l = l->next)
    dst->params = g_list_append (dst->params, sx == 1.0 && sy == 1.0 ?
        gst_structure_copy (l->data) : gst_cs_roi_params_scale (l->data, sx, sy));
  return TRUE;
}

const GstMetaInfo *
gst_cs_roi_meta_get_info (void)
{
  static gsize once = 0;
  static const GstMetaInfo *info = NULL;
  if (g_once_init_enter (&once)) {
    /* the plugin and a program linking this file may both register it: one wins */
    const GstMetaInfo *mi = gst_meta_get_info ("GstCsRegionOfInterestMeta");
    if (!mi)
      mi = gst_meta_register (GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE,
          "GstCsRegionOfInterestMeta", sizeof (GstVideoRegionOfInterestMeta),
          cs_roi_init, cs_roi_free, cs_roi_transform);
    info = mi;
    g_once_init_leave (&once, 1);
  }
  return info;
}

GstVideoRegionOfInterestMeta *
gst_cs_buffer_add_roi (GstBuffer *buf, const gchar *type, gint id, guint x, guint y,
    guint w, guint h, GstStructure *params)
{
  g_return_val_if_fail (GST_IS_BUFFER (buf) && type, NULL);
  if (!gst_buffer_is_writable (buf)) {
    if (params)
      gst_structure_free (params);
    g_return_val_if_reached (NULL);
  }
  GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *)
      gst_buffer_add_meta (buf, gst_cs_roi_meta_get_info (), NULL);
  if (!roi) {
    if (params)
      gst_structure_free (params);
    return NULL;
  }
  roi->roi_type = g_quark_from_string (type);
  roi->id = id;
  roi->parent_id = -1;
  roi->x = x;
  roi->y = y;
  roi->w = w;
  roi->h = h;
  if (params)
    gst_video_region_of_interest_meta_add_param (roi, params);
  return roi;
}

static const GstMetaInfo *
target_custom_info (void)
{
  static gsize once = 0;
  static const GstMetaInfo *info = NULL;
  if (g_once_init_enter (&once)) {
    const gchar *tags[] = { NULL };
    const GstMetaInfo *mi = gst_meta_get_info (GST_CS_TARGET_CUSTOM_META);
    if (!mi)
      mi = gst_meta_register_custom (GST_CS_TARGET_CUSTOM_META, tags, NULL, NULL, NULL);
    info = mi;
    g_once_init_leave (&once, 1);
  }
  return info;
}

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
  return gst_cs_buffer_add_target_meta_full (buf, t, 0, 0);
}

GstVideoRegionOfInterestMeta *
gst_cs_buffer_add_target_meta_full (GstBuffer *buf, const cs_target *t, gint frame_w,
    gint frame_h)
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
  GstStructure *s = gst_structure_new (GST_CS_TARGET_PARAMS,
      "cx", G_TYPE_DOUBLE, v.cx, "cy", G_TYPE_DOUBLE, v.cy,
      "major", G_TYPE_DOUBLE, v.major, "minor", G_TYPE_DOUBLE, v.minor,
      "angle", G_TYPE_DOUBLE, v.angle, "radius", G_TYPE_DOUBLE, v.radius,
      "area", G_TYPE_DOUBLE, v.area,
      "sigma-x", G_TYPE_DOUBLE, v.sigma_x, "sigma-y", G_TYPE_DOUBLE, v.sigma_y,
      "p-o", G_TYPE_DOUBLE, v.p_o, "confidence", G_TYPE_DOUBLE, v.confidence,
      "lighting", G_TYPE_INT, v.lighting, "lost", G_TYPE_BOOLEAN, (gboolean) v.lost,
      NULL);
  GstCustomMeta *cm = target_custom_info () ?
      gst_buffer_add_custom_meta (buf, GST_CS_TARGET_CUSTOM_META) : NULL;
  if (cm) {
    GstStructure *cs = gst_custom_meta_get_structure (cm);
    const gchar *field;
    for (guint i = 0; (field = i < (guint) gst_structure_n_fields (s) ?
            gst_structure_nth_field_name (s, i) : NULL); i++)
      gst_structure_set_value (cs, field, gst_structure_get_value (s, field));
    gst_structure_set (cs, "x", G_TYPE_UINT, x, "y", G_TYPE_UINT, y, "w", G_TYPE_UINT, w,
        "h", G_TYPE_UINT, h, "frame-width", G_TYPE_INT, MAX (frame_w, 0),
        "frame-height", G_TYPE_INT, MAX (frame_h, 0), NULL);
  }
  return gst_cs_buffer_add_roi (buf, GST_CS_ROI_TARGET, GST_CS_ROI_ID_TARGET, x, y, w, h,
      s);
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
  return gst_cs_buffer_add_roi (buf, GST_CS_ROI_WINDOW, GST_CS_ROI_ID_WINDOW,
      MAX (w->rect.x, 0), MAX (w->rect.y, 0), MAX (w->rect.width, 0),
      MAX (w->rect.height, 0), gst_structure_new (GST_CS_WINDOW_PARAMS,
          "offset-x", G_TYPE_INT, w->offset_x, "offset-y", G_TYPE_INT, w->offset_y,
          "full-width", G_TYPE_INT, w->full_width, "full-height", G_TYPE_INT, w->full_height,
          "fallback", G_TYPE_BOOLEAN, w->fallback, NULL));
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
