/* colorservo — windowcrop: the LMS-predicted search window (paper section 3.5).
 *
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/**
 * SECTION:element-windowcrop
 * @title: windowcrop
 *
 * Restricts the colour-target search to a window predicted by NLMS filters from the
 * previous detections and the camera's own motion (paper section 3.5, eq. 46–49; the
 * maths is in `lib/colorservo/window.h`). The window's centre follows the target,
 * its size is `scale-x · σ_x + 2·tolerance` by `scale-y · σ_y + 2·tolerance` (eq. 46–47
 * with the spread σ of the target's pixels) plus `error-margin` times the running
 * RMS prediction error, clamped to `min-*`/`max-*`.
 *
 * The prediction is learned from the upstream custom event
 * "colorservo/window-feedback" (see `plugins/gstcsmeta.h`) that targetservo sends once
 * per frame and colorclassify lets through: the detected centre and spread, whether
 * the target was lost, and the image motion of the scene the camera command is
 * expected to cause (shift-x/-y, minus the paper's x_co, y_co: eq. 49's input
 * x̄ − x_co is x̄ + shift-x). Without feedback — at start, after a flush, or when no
 * feedback arrived for more than `lost-frames` frames — the window is the full frame
 * and the meta says `fallback=TRUE`. While the target is lost the window widens by
 * `widen` per frame around the last prediction; after `lost-frames` lost frames it
 * falls back to the full frame.
 *
 * Every buffer leaves with a #GstVideoRegionOfInterestMeta of type "search-window"
 * and a "colorservo/window" param structure: `offset-x`, `offset-y` (gint, where the
 * buffer's pixel (0,0) lies in the full frame), `full-width`, `full-height` (gint,
 * full frame size) and `fallback` (gboolean). Its rectangle is the window in
 * full-frame pixels, so `rect − offset` is the region of the buffer to process.
 *
 * Two modes:
 *
 * - `mode=mark` (default): the frame passes untouched, in place — no pixel is copied
 *   (unless `draw=true`). Downstream processes only the marked rectangle. This keeps
 *   full-frame video for display and recording and costs nothing.
 * - `mode=crop`: the output is a fixed `crop-width` × `crop-height` frame (caps cannot
 *   change per frame) centred on the window and clamped inside the frame, so elements
 *   that cannot read the meta still only see the window. The window meta's offset
 *   tells everyone downstream how to go back to full-frame coordinates. Existing
 *   ROI metas of the input are translated into the crop's coordinates (and dropped
 *   when they fall outside it) — a non-in-place transform would drop them. Their
 *   param structures are copied unchanged. The trade-off: one copy of the crop per
 *   frame, the rest of the image is gone for display, and a window larger than the
 *   crop is cut to it; while in fallback the crop scans the frame tile by tile (one
 *   tile per frame) so a lost target is still found. The crop must fit the frame: a
 *   frame smaller than the crop is passed at its own size.
 *
 * `draw=true` paints the window border (green while tracking, red in fallback) into
 * the video for debugging; in mark mode this makes the frame writable (one copy if
 * it is shared).
 *
 * Allocation: in mark mode upstream's allocation query passes through to downstream
 * (GstBaseTransform does so for an in-place element), so upstream fills
 * colorclassify's pool of huge-page frames (#GstColorClassify:huge-pages); in crop
 * mode the element allocates its crops from downstream's pool and upstream uses its
 * own. Changing the mode asks upstream to query again.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 pantiltsimsrc port=4000 ! windowcrop draw=true ! colorclassify model=ball.csm \
 *   ! targetservo name=s target-diameter=0.2 ! videoconvert ! autovideosink \
 *   s.control ! pantiltsink device=tcp://127.0.0.1:4000 protocol=pelco-d
 * ]| The search window follows the simulated ball; colorclassify only classifies it.
 * |[
 * gst-launch-1.0 videotestsrc ! video/x-raw,format=RGB,width=1280,height=720 \
 *   ! windowcrop mode=crop crop-width=320 crop-height=240 ! videoconvert ! autovideosink
 * ]| Without feedback the 320×240 crop scans the frame tile by tile.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstwindowcrop.h"
#include "gstcsmeta.h"
#include "colorservo/window.h"

#include <math.h>
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_window_crop_debug);
#define GST_CAT_DEFAULT gst_window_crop_debug

#define DEFAULT_PROP_MODE GST_WINDOW_CROP_MODE_MARK
#define DEFAULT_PROP_CROP_WIDTH 320
#define DEFAULT_PROP_CROP_HEIGHT 240
#define DEFAULT_PROP_SCALE_X 6.0
#define DEFAULT_PROP_SCALE_Y 6.0
#define DEFAULT_PROP_TOLERANCE 8.0
#define DEFAULT_PROP_ERROR_MARGIN 3.0
#define DEFAULT_PROP_MIN_WIDTH 32
#define DEFAULT_PROP_MIN_HEIGHT 32
#define DEFAULT_PROP_MAX_WIDTH 0
#define DEFAULT_PROP_MAX_HEIGHT 0
#define DEFAULT_PROP_LMS_STEP 0.3
#define DEFAULT_PROP_LMS_ORDER 2
#define DEFAULT_PROP_LOST_FRAMES 10
#define DEFAULT_PROP_WIDEN 1.5
#define DEFAULT_PROP_DRAW FALSE

#define DRAW_THICKNESS 2

enum
{
  PROP_0,
  PROP_MODE,
  PROP_CROP_WIDTH,
  PROP_CROP_HEIGHT,
  PROP_SCALE_X,
  PROP_SCALE_Y,
  PROP_TOLERANCE,
  PROP_ERROR_MARGIN,
  PROP_MIN_WIDTH,
  PROP_MIN_HEIGHT,
  PROP_MAX_WIDTH,
  PROP_MAX_HEIGHT,
  PROP_LMS_STEP,
  PROP_LMS_ORDER,
  PROP_LOST_FRAMES,
  PROP_WIDEN,
  PROP_DRAW,
};

struct _GstWindowCrop
{
  GstBaseTransform parent;

  /* negotiated */
  GstVideoInfo in_info, out_info;
  gboolean negotiated;

  /* properties (under the object lock) */
  GstWindowCropMode mode;
  gint crop_width, crop_height;
  gdouble scale_x, scale_y, tolerance, error_margin;
  gint min_width, min_height, max_width, max_height;
  gdouble lms_step;
  gint lms_order;
  gint lost_frames;
  gdouble widen;
  gboolean draw;
  gboolean config_dirty;      /* predictor parameters changed since applied */

  /* state (under the object lock) */
  cs_window_predictor *pred;
  gboolean have_feedback;     /* at least one feedback since start/flush */
  guint frames_since_feedback;
  guint scan_tile;            /* crop-mode fallback scan position */
  guint64 n_feedback;
};

#define FORMATS "{ RGB, BGR, RGBx, BGRx, xRGB, xBGR, RGBA, BGRA }"

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_VIDEO_CAPS_MAKE (FORMATS)));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_VIDEO_CAPS_MAKE (FORMATS)));

#define gst_window_crop_parent_class parent_class
G_DEFINE_TYPE (GstWindowCrop, gst_window_crop, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE (windowcrop, "windowcrop", GST_RANK_NONE,
    GST_TYPE_WINDOW_CROP);

GType
gst_window_crop_mode_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_WINDOW_CROP_MODE_MARK,
        "Pass the full frame in place with a search-window meta", "mark"},
    {GST_WINDOW_CROP_MODE_CROP,
        "Output a fixed-size crop around the window", "crop"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstWindowCropMode", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

/* ---- helpers ---------------------------------------------------------------------- */

/* Predictor configuration from the properties; called with the object lock held. */
static void
gst_window_crop_fill_config (GstWindowCrop * self, cs_window_config * cfg, gint width,
    gint height)
{
  cs_window_config_default (cfg, width, height);
  cfg->order = self->lms_order;
  cfg->mu = self->lms_step;
  cfg->c1 = self->scale_x;
  cfg->c2 = self->scale_y;
  cfg->epsilon = self->tolerance;
  cfg->error_margin = self->error_margin;
  cfg->min_width = self->min_width;
  cfg->min_height = self->min_height;
  cfg->max_width = self->max_width;
  cfg->max_height = self->max_height;
  cfg->lost_frames = self->lost_frames;
  cfg->widen = self->widen;
}

/* Applies changed properties to the predictor (object lock held). */
static void
gst_window_crop_apply_config_locked (GstWindowCrop * self)
{
  if (!self->pred || !self->config_dirty)
    return;
  cs_window_config cur, cfg;
  cs_window_predictor_get_config (self->pred, &cur);
  gst_window_crop_fill_config (self, &cfg, cur.frame_width, cur.frame_height);
  cs_status st = cs_window_predictor_set_config (self->pred, &cfg);
  if (st != CS_OK)
    GST_WARNING_OBJECT (self, "window parameters rejected (%s): min size %dx%d, "
        "max size %dx%d; keeping the previous ones", cs_strerror (st),
        cfg.min_width, cfg.min_height, cfg.max_width, cfg.max_height);
  self->config_dirty = FALSE;
}

/* (Re)creates the predictor for a frame size (object lock held). */
static gboolean
gst_window_crop_setup_predictor (GstWindowCrop * self, gint width, gint height)
{
  cs_window_config cfg;
  gst_window_crop_fill_config (self, &cfg, width, height);
  if (self->pred) {
    cs_window_config cur;
    cs_window_predictor_get_config (self->pred, &cur);
    if (cur.frame_width == width && cur.frame_height == height) {
      gst_window_crop_apply_config_locked (self);
      return TRUE;
    }
    cs_window_predictor_destroy (self->pred);
    self->pred = NULL;
  }
  cs_status st = cs_window_predictor_create (&cfg, &self->pred);
  if (st != CS_OK) {
    /* properties contradict each other (max < min): fall back to the defaults */
    GST_WARNING_OBJECT (self, "window parameters rejected (%s), using defaults",
        cs_strerror (st));
    cs_window_config_default (&cfg, width, height);
    st = cs_window_predictor_create (&cfg, &self->pred);
  }
  self->config_dirty = FALSE;
  self->have_feedback = FALSE;
  self->frames_since_feedback = 0;
  self->scan_tile = 0;
  return st == CS_OK;
}

static void
gst_window_crop_reset_locked (GstWindowCrop * self)
{
  if (self->pred)
    cs_window_predictor_reset (self->pred);
  self->have_feedback = FALSE;
  self->frames_since_feedback = 0;
  self->scan_tile = 0;
}

/* The window for the frame about to be processed (object lock held). */
static void
gst_window_crop_current_window_locked (GstWindowCrop * self, cs_window * w)
{
  gst_window_crop_apply_config_locked (self);
  cs_window_predictor_current (self->pred, w);
  if (!self->have_feedback || self->frames_since_feedback > (guint) self->lost_frames) {
    /* no (recent) feedback: nobody tells us where the target is */
    w->fallback = true;
    w->rect.x = w->rect.y = 0;
    w->rect.width = GST_VIDEO_INFO_WIDTH (&self->in_info);
    w->rect.height = GST_VIDEO_INFO_HEIGHT (&self->in_info);
  }
}

static gint
clamp_origin (gdouble centre, gint size, gint full)
{
  gint o = (gint) floor (centre - 0.5 * size + 0.5);
  return CLAMP (o, 0, MAX (full - size, 0));
}

/* Paints a rectangle border (buffer coordinates) into a mapped packed-RGB frame. */
static void
draw_rect (GstVideoFrame * frame, cs_rect r, gboolean ok)
{
  const GstVideoFormatInfo *fi = frame->info.finfo;
  const gint w = GST_VIDEO_FRAME_WIDTH (frame), h = GST_VIDEO_FRAME_HEIGHT (frame);
  const gint stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  const gint bpp = GST_VIDEO_FORMAT_INFO_PSTRIDE (fi, 0);
  const gint ro = GST_VIDEO_FORMAT_INFO_POFFSET (fi, 0);
  const gint go = GST_VIDEO_FORMAT_INFO_POFFSET (fi, 1);
  const gint bo = GST_VIDEO_FORMAT_INFO_POFFSET (fi, 2);
  guint8 *data = GST_VIDEO_FRAME_PLANE_DATA (frame, 0);
  const guint8 cr = ok ? 0 : 255, cg = ok ? 255 : 0, cb = 0;

  cs_rect c = cs_rect_clip (r, w, h);
  if (c.width <= 0 || c.height <= 0)
    return;
  const gint t = MIN (DRAW_THICKNESS, MIN (c.width, c.height));
  for (gint y = c.y; y < c.y + c.height; y++) {
    const gboolean edge_row = y < c.y + t || y >= c.y + c.height - t;
    guint8 *row = data + (gsize) y * stride;
    for (gint x = c.x; x < c.x + c.width; x++) {
      if (!edge_row && x >= c.x + t && x < c.x + c.width - t) {
        x = c.x + c.width - t - 1;     /* skip the interior */
        continue;
      }
      guint8 *px = row + (gsize) x * bpp;
      px[ro] = cr;
      px[go] = cg;
      px[bo] = cb;
    }
  }
}

static gboolean
remove_window_meta (GstBuffer * buf, GstMeta ** meta, gpointer user_data)
{
  if ((*meta)->info->api == GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE &&
      ((GstVideoRegionOfInterestMeta *) * meta)->roi_type ==
      g_quark_from_static_string (GST_CS_ROI_WINDOW))
    *meta = NULL;
  return TRUE;
}

/* Translates the ROI metas of inbuf by (−ox, −oy) into outbuf (crop coordinates),
 * clipped to out_w × out_h; those outside are dropped, as are old search windows. */
static void
translate_rois (GstWindowCrop * self, GstBuffer * inbuf, GstBuffer * outbuf, gint ox,
    gint oy, gint out_w, gint out_h)
{
  gpointer state = NULL;
  GstMeta *m;
  const GQuark window_q = g_quark_from_static_string (GST_CS_ROI_WINDOW);

  while ((m = gst_buffer_iterate_meta_filtered (inbuf, &state,
              GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    GstVideoRegionOfInterestMeta *roi = (GstVideoRegionOfInterestMeta *) m;
    if (roi->roi_type == window_q)
      continue;
    cs_rect r = { (gint) roi->x - ox, (gint) roi->y - oy, (gint) roi->w, (gint) roi->h };
    cs_rect c = cs_rect_clip (r, out_w, out_h);
    if (c.width <= 0 || c.height <= 0) {
      GST_LOG_OBJECT (self, "dropping ROI %s outside the crop",
          g_quark_to_string (roi->roi_type));
      continue;
    }
    GstVideoRegionOfInterestMeta *nr = gst_cs_buffer_add_roi (outbuf,
        g_quark_to_string (roi->roi_type), roi->id, c.x, c.y, c.width, c.height, NULL);
    if (!nr)
      continue;
    nr->parent_id = roi->parent_id;
    for (GList * l = roi->params; l; l = l->next)
      gst_video_region_of_interest_meta_add_param (nr,
          gst_structure_copy ((const GstStructure *) l->data));
  }
}

/* ---- GstBaseTransform vfuncs ------------------------------------------------------ */

static GstCaps *
gst_window_crop_transform_caps (GstBaseTransform * trans, GstPadDirection direction,
    GstCaps * caps, GstCaps * filter)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  GstCaps *ret;

  GST_OBJECT_LOCK (self);
  const GstWindowCropMode mode = self->mode;
  const gint cw = self->crop_width, ch = self->crop_height;
  GST_OBJECT_UNLOCK (self);

  if (mode == GST_WINDOW_CROP_MODE_MARK) {
    ret = gst_caps_ref (caps);
  } else {
    ret = gst_caps_new_empty ();
    for (guint i = 0; i < gst_caps_get_size (caps); i++) {
      GstStructure *s = gst_structure_copy (gst_caps_get_structure (caps, i));
      const gchar *dims[2] = { "width", "height" };
      const gint crop[2] = { cw, ch };
      for (gint d = 0; d < 2; d++) {
        const GValue *v = gst_structure_get_value (s, dims[d]);
        gint fixed = 0;
        if (v && G_VALUE_HOLDS_INT (v))
          fixed = g_value_get_int (v);
        if (direction == GST_PAD_SINK) {
          /* the crop, or the whole frame when it is smaller than the crop */
          gst_structure_set (s, dims[d], G_TYPE_INT,
              fixed > 0 ? MIN (fixed, crop[d]) : crop[d], NULL);
        } else if (fixed > 0 && fixed < crop[d]) {
          gst_structure_set (s, dims[d], G_TYPE_INT, fixed, NULL);
        } else if (fixed > 0) {
          gst_structure_set (s, dims[d], GST_TYPE_INT_RANGE, fixed, G_MAXINT, NULL);
        } else {
          gst_structure_set (s, dims[d], GST_TYPE_INT_RANGE, 1, G_MAXINT, NULL);
        }
      }
      ret = gst_caps_merge_structure (ret, s);
    }
  }

  if (filter) {
    GstCaps *tmp = gst_caps_intersect_full (filter, ret, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (ret);
    ret = tmp;
  }
  GST_DEBUG_OBJECT (self, "%s caps %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
      direction == GST_PAD_SINK ? "sink" : "src", caps, ret);
  return ret;
}

static gboolean
gst_window_crop_set_caps (GstBaseTransform * trans, GstCaps * incaps, GstCaps * outcaps)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  GstVideoInfo in, out;

  if (!gst_video_info_from_caps (&in, incaps) || !gst_video_info_from_caps (&out, outcaps))
    goto invalid_caps;
  if (GST_VIDEO_INFO_FORMAT (&in) != GST_VIDEO_INFO_FORMAT (&out))
    goto invalid_caps;

  GST_OBJECT_LOCK (self);
  const gboolean mark = self->mode == GST_WINDOW_CROP_MODE_MARK;
  if (mark && (in.width != out.width || in.height != out.height)) {
    GST_OBJECT_UNLOCK (self);
    goto invalid_caps;
  }
  if (!mark && (out.width > in.width || out.height > in.height)) {
    GST_OBJECT_UNLOCK (self);
    goto invalid_caps;
  }
  self->in_info = in;
  self->out_info = out;
  gboolean ok = gst_window_crop_setup_predictor (self, in.width, in.height);
  self->negotiated = ok;
  GST_OBJECT_UNLOCK (self);
  if (!ok)
    goto no_predictor;

  gst_base_transform_set_in_place (trans, mark);
  gst_base_transform_set_passthrough (trans, FALSE);
  GST_DEBUG_OBJECT (self, "%s mode, %dx%d -> %dx%d", mark ? "mark" : "crop",
      in.width, in.height, out.width, out.height);
  return TRUE;

invalid_caps:
  {
    GST_ERROR_OBJECT (self, "invalid caps: %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
        incaps, outcaps);
    return FALSE;
  }
no_predictor:
  {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
        ("cannot create the window predictor for %dx%d", in.width, in.height));
    return FALSE;
  }
}

static gboolean
gst_window_crop_get_unit_size (GstBaseTransform * trans, GstCaps * caps, gsize * size)
{
  GstVideoInfo info;
  if (!gst_video_info_from_caps (&info, caps))
    return FALSE;
  *size = GST_VIDEO_INFO_SIZE (&info);
  return TRUE;
}

/* Like the default (unit size = one frame), but a buffer shorter than its caps is
 * refused without the default's g_warning: the frame would be read past its end. */
static gboolean
gst_window_crop_transform_size (GstBaseTransform * trans, GstPadDirection direction,
    GstCaps * caps, gsize size, GstCaps * othercaps, gsize * othersize)
{
  GstVideoInfo info, other;
  if (!gst_video_info_from_caps (&info, caps) ||
      !gst_video_info_from_caps (&other, othercaps))
    return FALSE;
  if (size < GST_VIDEO_INFO_SIZE (&info)) {
    GST_WARNING_OBJECT (trans, "%" G_GSIZE_FORMAT "-byte buffer, its caps say %"
        G_GSIZE_FORMAT, size, GST_VIDEO_INFO_SIZE (&info));
    return FALSE;
  }
  *othersize = GST_VIDEO_INFO_SIZE (&other);
  return TRUE;
}

static gboolean
gst_window_crop_transform_meta (GstBaseTransform * trans, GstBuffer * outbuf,
    GstMeta * meta, GstBuffer * inbuf)
{
  /* ROI metas are translated by transform() itself */
  if (meta->info->api == GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE)
    return FALSE;
  return GST_BASE_TRANSFORM_CLASS (parent_class)->transform_meta (trans, outbuf, meta,
      inbuf);
}

static void
gst_window_crop_before_transform (GstBaseTransform * trans, GstBuffer * buf)
{
  GstClockTime ts = gst_segment_to_stream_time (&trans->segment, GST_FORMAT_TIME,
      GST_BUFFER_TIMESTAMP (buf));
  if (GST_CLOCK_TIME_IS_VALID (ts))
    gst_object_sync_values (GST_OBJECT (trans), ts);
}

static GstFlowReturn
gst_window_crop_transform_ip (GstBaseTransform * trans, GstBuffer * buf)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  cs_window w;

  GST_OBJECT_LOCK (self);
  if (!self->negotiated || !self->pred) {
    GST_OBJECT_UNLOCK (self);
    goto not_negotiated;
  }
  if (!gst_buffer_get_video_meta (buf) &&
      gst_buffer_get_size (buf) < GST_VIDEO_INFO_SIZE (&self->in_info)) {
    GST_OBJECT_UNLOCK (self);
    goto too_short;
  }
  gst_window_crop_current_window_locked (self, &w);
  self->frames_since_feedback++;
  const gboolean draw = self->draw;
  GST_OBJECT_UNLOCK (self);

  /* an upstream windowcrop's window is replaced by ours */
  gst_buffer_foreach_meta (buf, remove_window_meta, NULL);
  GstCsWindow cw = { w.rect, 0, 0, GST_VIDEO_INFO_WIDTH (&self->in_info),
    GST_VIDEO_INFO_HEIGHT (&self->in_info), w.fallback
  };
  if (!gst_cs_buffer_add_window_meta (buf, &cw))
    GST_WARNING_OBJECT (self, "could not attach the search-window meta");
  GST_LOG_OBJECT (self, "window %d,%d %dx%d%s", w.rect.x, w.rect.y, w.rect.width,
      w.rect.height, w.fallback ? " (fallback)" : "");

  if (draw) {
    GstVideoFrame frame;
    if (!gst_video_frame_map (&frame, &self->in_info, buf, GST_MAP_READWRITE))
      goto map_failed;
    draw_rect (&frame, w.rect, !w.fallback);
    gst_video_frame_unmap (&frame);
  }
  return GST_FLOW_OK;

not_negotiated:
  {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL), ("no caps set"));
    return GST_FLOW_NOT_NEGOTIATED;
  }
map_failed:
  {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, (NULL), ("cannot map the frame to draw"));
    return GST_FLOW_ERROR;
  }
too_short:
  {
    /* the window meta would describe pixels the buffer does not hold */
    GST_ELEMENT_ERROR (self, STREAM, FORMAT, ("Buffer too short for its caps"),
        ("%" G_GSIZE_FORMAT " bytes, a %dx%d frame needs %" G_GSIZE_FORMAT,
            gst_buffer_get_size (buf), GST_VIDEO_INFO_WIDTH (&self->in_info),
            GST_VIDEO_INFO_HEIGHT (&self->in_info), GST_VIDEO_INFO_SIZE (&self->in_info)));
    return GST_FLOW_ERROR;
  }
}

static GstFlowReturn
gst_window_crop_transform (GstBaseTransform * trans, GstBuffer * inbuf,
    GstBuffer * outbuf)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  GstVideoFrame in, out;
  cs_window w;
  gint ox, oy;

  GST_OBJECT_LOCK (self);
  if (!self->negotiated || !self->pred) {
    GST_OBJECT_UNLOCK (self);
    goto not_negotiated;
  }
  gst_window_crop_current_window_locked (self, &w);
  self->frames_since_feedback++;
  const gboolean draw = self->draw;
  const gint fw = GST_VIDEO_INFO_WIDTH (&self->in_info);
  const gint fh = GST_VIDEO_INFO_HEIGHT (&self->in_info);
  const gint cw = GST_VIDEO_INFO_WIDTH (&self->out_info);
  const gint ch = GST_VIDEO_INFO_HEIGHT (&self->out_info);
  if (w.fallback) {
    /* scan the frame tile by tile, one tile per frame */
    const guint nx = (fw + cw - 1) / cw, ny = (fh + ch - 1) / ch;
    const guint t = self->scan_tile++ % (nx * ny);
    ox = MIN ((gint) (t % nx) * cw, fw - cw);
    oy = MIN ((gint) (t / nx) * ch, fh - ch);
  } else {
    self->scan_tile = 0;
    /* centred on the predicted centre (the window may be clipped by the border) */
    ox = clamp_origin (CLAMP (w.cx, 0.0, (gdouble) fw), cw, fw);
    oy = clamp_origin (CLAMP (w.cy, 0.0, (gdouble) fh), ch, fh);
  }
  GST_OBJECT_UNLOCK (self);

  if (!gst_video_frame_map (&in, &self->in_info, inbuf, GST_MAP_READ))
    goto map_failed;
  if (!gst_video_frame_map (&out, &self->out_info, outbuf, GST_MAP_WRITE)) {
    gst_video_frame_unmap (&in);
    goto map_failed;
  }
  const gint bpp = GST_VIDEO_FRAME_COMP_PSTRIDE (&in, 0);
  const gint is = GST_VIDEO_FRAME_PLANE_STRIDE (&in, 0);
  const gint os = GST_VIDEO_FRAME_PLANE_STRIDE (&out, 0);
  const guint8 *src = GST_VIDEO_FRAME_PLANE_DATA (&in, 0);
  guint8 *dst = GST_VIDEO_FRAME_PLANE_DATA (&out, 0);
  for (gint y = 0; y < ch; y++)
    memcpy (dst + (gsize) y * os, src + (gsize) (oy + y) * is + (gsize) ox * bpp,
        (gsize) cw * bpp);

  /* what is processed: the window cut to the crop (the whole crop in fallback) */
  cs_rect crop = { ox, oy, cw, ch };
  cs_rect win = crop;
  if (!w.fallback) {
    cs_rect r = { w.rect.x - ox, w.rect.y - oy, w.rect.width, w.rect.height };
    cs_rect c = cs_rect_clip (r, cw, ch);
    if (c.width > 0 && c.height > 0) {
      win.x = c.x + ox;
      win.y = c.y + oy;
      win.width = c.width;
      win.height = c.height;
    }
  }
  if (draw) {
    cs_rect r = { win.x - ox, win.y - oy, win.width, win.height };
    draw_rect (&out, r, !w.fallback);
  }
  gst_video_frame_unmap (&out);
  gst_video_frame_unmap (&in);

  translate_rois (self, inbuf, outbuf, ox, oy, cw, ch);
  GstCsWindow meta = { win, ox, oy, fw, fh, w.fallback };
  if (!gst_cs_buffer_add_window_meta (outbuf, &meta))
    GST_WARNING_OBJECT (self, "could not attach the search-window meta");
  GST_LOG_OBJECT (self, "crop at %d,%d, window %d,%d %dx%d%s", ox, oy, win.x, win.y,
      win.width, win.height, w.fallback ? " (fallback)" : "");
  return GST_FLOW_OK;

not_negotiated:
  {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL), ("no caps set"));
    return GST_FLOW_NOT_NEGOTIATED;
  }
map_failed:
  {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, (NULL), ("cannot map the frames"));
    return GST_FLOW_ERROR;
  }
}

static gboolean
gst_window_crop_src_event (GstBaseTransform * trans, GstEvent * event)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  GstCsWindowFeedback fb;

  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_UPSTREAM &&
      gst_cs_window_feedback_event_parse (event, &fb)) {
    cs_window_obs obs = { 0 };
    obs.lost = fb.lost;
    obs.cx = fb.cx;
    obs.cy = fb.cy;
    obs.sigma_x = MAX (fb.sigma_x, 0.0);
    obs.sigma_y = MAX (fb.sigma_y, 0.0);
    obs.radius = MAX (fb.radius, 0.0);
    obs.shift_x = fb.shift_x;
    obs.shift_y = fb.shift_y;
    GST_OBJECT_LOCK (self);
    if (self->pred) {
      gst_window_crop_apply_config_locked (self);
      cs_status st = cs_window_predictor_update (self->pred, &obs, NULL);
      if (st == CS_OK) {
        self->have_feedback = TRUE;
        self->frames_since_feedback = 0;
        self->n_feedback++;
      } else {
        GST_WARNING_OBJECT (self, "ignoring window feedback: %s", cs_strerror (st));
      }
    }
    GST_OBJECT_UNLOCK (self);
    GST_LOG_OBJECT (self, "feedback %s centre %.1f,%.1f sigma %.1f,%.1f shift %.1f,%.1f",
        fb.lost ? "lost" : "found", fb.cx, fb.cy, fb.sigma_x, fb.sigma_y, fb.shift_x,
        fb.shift_y);
    gst_event_unref (event);
    return TRUE;                /* consumed: we are its addressee */
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->src_event (trans, event);
}

static gboolean
gst_window_crop_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_FLUSH_STOP:
    case GST_EVENT_STREAM_START:
      /* new or repositioned content: the old prediction means nothing */
      GST_OBJECT_LOCK (self);
      gst_window_crop_reset_locked (self);
      GST_OBJECT_UNLOCK (self);
      break;
    default:
      break;
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->sink_event (trans, event);
}

static gboolean
gst_window_crop_start (GstBaseTransform * trans)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  GST_OBJECT_LOCK (self);
  gst_window_crop_reset_locked (self);
  self->n_feedback = 0;
  GST_OBJECT_UNLOCK (self);
  return TRUE;
}

static gboolean
gst_window_crop_stop (GstBaseTransform * trans)
{
  GstWindowCrop *self = GST_WINDOW_CROP (trans);
  GST_OBJECT_LOCK (self);
  cs_window_predictor_destroy (self->pred);
  self->pred = NULL;
  self->negotiated = FALSE;
  GST_OBJECT_UNLOCK (self);
  return TRUE;
}

/* ---- GObject ---------------------------------------------------------------------- */

static void gst_window_crop_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
static void gst_window_crop_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);

static void
gst_window_crop_finalize (GObject * object)
{
  GstWindowCrop *self = GST_WINDOW_CROP (object);
  cs_window_predictor_destroy (self->pred);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_window_crop_class_init (GstWindowCropClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  const GParamFlags live = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
      GST_PARAM_MUTABLE_PLAYING | GST_PARAM_CONTROLLABLE;
  const GParamFlags ready = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
      GST_PARAM_MUTABLE_READY;

  GST_DEBUG_CATEGORY_INIT (gst_window_crop_debug, "windowcrop", 0,
      "colorservo LMS search window");

  gobject_class->set_property = gst_window_crop_set_property;
  gobject_class->get_property = gst_window_crop_get_property;
  gobject_class->finalize = gst_window_crop_finalize;

  /**
   * GstWindowCrop:mode:
   *
   * mark: pass the frame in place with a search-window meta; crop: output a fixed
   * crop-width × crop-height region around the window. Changes the output caps, so
   * it is set before the pipeline runs (a later change renegotiates).
   */
  g_object_class_install_property (gobject_class, PROP_MODE,
      g_param_spec_enum ("mode", "Mode",
          "mark: full frame in place + search-window meta; crop: fixed-size crop "
          "around the window (output caps crop-width x crop-height)",
          GST_TYPE_WINDOW_CROP_MODE, DEFAULT_PROP_MODE, ready));
  g_object_class_install_property (gobject_class, PROP_CROP_WIDTH,
      g_param_spec_int ("crop-width", "Crop width",
          "Output width in mode=crop, pixels (16..8192; a narrower frame passes at "
          "its own width)", 16, 8192, DEFAULT_PROP_CROP_WIDTH, ready));
  g_object_class_install_property (gobject_class, PROP_CROP_HEIGHT,
      g_param_spec_int ("crop-height", "Crop height",
          "Output height in mode=crop, pixels (16..8192; a lower frame passes at "
          "its own height)", 16, 8192, DEFAULT_PROP_CROP_HEIGHT, ready));
  g_object_class_install_property (gobject_class, PROP_SCALE_X,
      g_param_spec_double ("scale-x", "Scale factor C1",
          "C1 of eq. 46: window width = C1 x sigma_x + 2 x tolerance, sigma_x the "
          "standard deviation of the target's x coordinates (dimensionless, "
          "0.1..100; 4 = a disc's bounding box)", 0.1, 100.0, DEFAULT_PROP_SCALE_X,
          live));
  g_object_class_install_property (gobject_class, PROP_SCALE_Y,
      g_param_spec_double ("scale-y", "Scale factor C2",
          "C2 of eq. 47: window height = C2 x sigma_y + 2 x tolerance "
          "(dimensionless, 0.1..100)", 0.1, 100.0, DEFAULT_PROP_SCALE_Y, live));
  g_object_class_install_property (gobject_class, PROP_TOLERANCE,
      g_param_spec_double ("tolerance", "Tolerance epsilon",
          "Tolerance epsilon of eq. 46-47 added on every side of the window, pixels "
          "(0..1000)", 0.0, 1000.0, DEFAULT_PROP_TOLERANCE, live));
  g_object_class_install_property (gobject_class, PROP_ERROR_MARGIN,
      g_param_spec_double ("error-margin", "Error margin",
          "Extra half-size per pixel of running RMS centre prediction error "
          "(multiplier, 0..20; 0 = eq. 46-47 alone)", 0.0, 20.0,
          DEFAULT_PROP_ERROR_MARGIN, live));
  g_object_class_install_property (gobject_class, PROP_MIN_WIDTH,
      g_param_spec_int ("min-width", "Minimum width",
          "Smallest window width, pixels (1..8192)", 1, 8192, DEFAULT_PROP_MIN_WIDTH,
          live));
  g_object_class_install_property (gobject_class, PROP_MIN_HEIGHT,
      g_param_spec_int ("min-height", "Minimum height",
          "Smallest window height, pixels (1..8192)", 1, 8192, DEFAULT_PROP_MIN_HEIGHT,
          live));
  g_object_class_install_property (gobject_class, PROP_MAX_WIDTH,
      g_param_spec_int ("max-width", "Maximum width",
          "Largest window width, pixels (0..8192, "
          "0 = frame width; must not be below min-width)", 0, 8192,
          DEFAULT_PROP_MAX_WIDTH, live));
  g_object_class_install_property (gobject_class, PROP_MAX_HEIGHT,
      g_param_spec_int ("max-height", "Maximum height",
          "Largest window height, pixels (0..8192, 0 = frame height; must not be "
          "below min-height)", 0, 8192, DEFAULT_PROP_MAX_HEIGHT, live));
  g_object_class_install_property (gobject_class, PROP_LMS_STEP,
      g_param_spec_double ("lms-step", "LMS step",
          "Normalised LMS step size mu of the position and size predictors "
          "(0.001..1.999; larger adapts faster, smaller is less noisy)", 0.001, 1.999,
          DEFAULT_PROP_LMS_STEP, live));
  g_object_class_install_property (gobject_class, PROP_LMS_ORDER,
      g_param_spec_int ("lms-order", "LMS order",
          "Taps M of each NLMS predictor (eq. 48-49; 1..16, the paper uses 2). "
          "Changing it restarts the prediction", 1, CS_WINDOW_MAX_ORDER,
          DEFAULT_PROP_LMS_ORDER, live));
  g_object_class_install_property (gobject_class, PROP_LOST_FRAMES,
      g_param_spec_int ("lost-frames", "Lost frames",
          "Consecutive lost frames (or frames without feedback) searched with a "
          "widened window before falling back to the full frame (frames, 0..10000; "
          "0 = fall back at once)", 0, 10000, DEFAULT_PROP_LOST_FRAMES, live));
  g_object_class_install_property (gobject_class, PROP_WIDEN,
      g_param_spec_double ("widen", "Widen factor",
          "Window size factor per lost frame (1..10; 1 = keep the size)", 1.0, 10.0,
          DEFAULT_PROP_WIDEN, live));
  g_object_class_install_property (gobject_class, PROP_DRAW,
      g_param_spec_boolean ("draw", "Draw",
          "Paint the window border into the video (green tracking, red fallback), "
          "for debugging", DEFAULT_PROP_DRAW, live));

  gst_element_class_set_static_metadata (element_class, "LMS search window",
      "Filter/Effect/Video",
      "Predicts the target's search window with NLMS filters (Color-based visual "
      "servoing, eq. 46-49) and marks or crops it. Search-window meta: "
      CS_DOCDIR "/metas.md",
      "colorservo developers");
  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);

  trans_class->transform_caps = GST_DEBUG_FUNCPTR (gst_window_crop_transform_caps);
  trans_class->set_caps = GST_DEBUG_FUNCPTR (gst_window_crop_set_caps);
  trans_class->get_unit_size = GST_DEBUG_FUNCPTR (gst_window_crop_get_unit_size);
  trans_class->transform_size = GST_DEBUG_FUNCPTR (gst_window_crop_transform_size);
  trans_class->transform_meta = GST_DEBUG_FUNCPTR (gst_window_crop_transform_meta);
  trans_class->before_transform = GST_DEBUG_FUNCPTR (gst_window_crop_before_transform);
  trans_class->transform = GST_DEBUG_FUNCPTR (gst_window_crop_transform);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_window_crop_transform_ip);
  trans_class->src_event = GST_DEBUG_FUNCPTR (gst_window_crop_src_event);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_window_crop_sink_event);
  trans_class->start = GST_DEBUG_FUNCPTR (gst_window_crop_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_window_crop_stop);
  trans_class->passthrough_on_same_caps = FALSE;
  trans_class->transform_ip_on_passthrough = FALSE;

  gst_type_mark_as_plugin_api (GST_TYPE_WINDOW_CROP_MODE, 0);
}

static void
gst_window_crop_init (GstWindowCrop * self)
{
  self->mode = DEFAULT_PROP_MODE;
  self->crop_width = DEFAULT_PROP_CROP_WIDTH;
  self->crop_height = DEFAULT_PROP_CROP_HEIGHT;
  self->scale_x = DEFAULT_PROP_SCALE_X;
  self->scale_y = DEFAULT_PROP_SCALE_Y;
  self->tolerance = DEFAULT_PROP_TOLERANCE;
  self->error_margin = DEFAULT_PROP_ERROR_MARGIN;
  self->min_width = DEFAULT_PROP_MIN_WIDTH;
  self->min_height = DEFAULT_PROP_MIN_HEIGHT;
  self->max_width = DEFAULT_PROP_MAX_WIDTH;
  self->max_height = DEFAULT_PROP_MAX_HEIGHT;
  self->lms_step = DEFAULT_PROP_LMS_STEP;
  self->lms_order = DEFAULT_PROP_LMS_ORDER;
  self->lost_frames = DEFAULT_PROP_LOST_FRAMES;
  self->widen = DEFAULT_PROP_WIDEN;
  self->draw = DEFAULT_PROP_DRAW;
  gst_video_info_init (&self->in_info);
  gst_video_info_init (&self->out_info);
}

static void
gst_window_crop_set_property (GObject * object, guint prop_id, const GValue * value,
    GParamSpec * pspec)
{
  GstWindowCrop *self = GST_WINDOW_CROP (object);
  gboolean reconfigure = FALSE, mode_changed = FALSE;

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MODE:
      reconfigure = mode_changed =
          self->mode != (GstWindowCropMode) g_value_get_enum (value);
      self->mode = g_value_get_enum (value);
      break;
    case PROP_CROP_WIDTH:
      reconfigure = self->crop_width != g_value_get_int (value);
      self->crop_width = g_value_get_int (value);
      break;
    case PROP_CROP_HEIGHT:
      reconfigure = self->crop_height != g_value_get_int (value);
      self->crop_height = g_value_get_int (value);
      break;
    case PROP_SCALE_X:
      self->scale_x = g_value_get_double (value);
      break;
    case PROP_SCALE_Y:
      self->scale_y = g_value_get_double (value);
      break;
    case PROP_TOLERANCE:
      self->tolerance = g_value_get_double (value);
      break;
    case PROP_ERROR_MARGIN:
      self->error_margin = g_value_get_double (value);
      break;
    case PROP_MIN_WIDTH:
      self->min_width = g_value_get_int (value);
      break;
    case PROP_MIN_HEIGHT:
      self->min_height = g_value_get_int (value);
      break;
    case PROP_MAX_WIDTH:
      self->max_width = g_value_get_int (value);
      break;
    case PROP_MAX_HEIGHT:
      self->max_height = g_value_get_int (value);
      break;
    case PROP_LMS_STEP:
      self->lms_step = g_value_get_double (value);
      break;
    case PROP_LMS_ORDER:
      self->lms_order = g_value_get_int (value);
      break;
    case PROP_LOST_FRAMES:
      self->lost_frames = g_value_get_int (value);
      break;
    case PROP_WIDEN:
      self->widen = g_value_get_double (value);
      break;
    case PROP_DRAW:
      self->draw = g_value_get_boolean (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  self->config_dirty = TRUE;
  GST_OBJECT_UNLOCK (self);

  if (reconfigure)
    gst_base_transform_reconfigure_src (GST_BASE_TRANSFORM (self));
  /* upstream's allocation depends on the mode (in mark mode the query passes through
   * to downstream, e.g. colorclassify's huge-page pool; in crop mode this element
   * answers for its own input): let upstream ask again */
  if (mode_changed)
    gst_base_transform_reconfigure_sink (GST_BASE_TRANSFORM (self));
}

static void
gst_window_crop_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstWindowCrop *self = GST_WINDOW_CROP (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MODE:
      g_value_set_enum (value, self->mode);
      break;
    case PROP_CROP_WIDTH:
      g_value_set_int (value, self->crop_width);
      break;
    case PROP_CROP_HEIGHT:
      g_value_set_int (value, self->crop_height);
      break;
    case PROP_SCALE_X:
      g_value_set_double (value, self->scale_x);
      break;
    case PROP_SCALE_Y:
      g_value_set_double (value, self->scale_y);
      break;
    case PROP_TOLERANCE:
      g_value_set_double (value, self->tolerance);
      break;
    case PROP_ERROR_MARGIN:
      g_value_set_double (value, self->error_margin);
      break;
    case PROP_MIN_WIDTH:
      g_value_set_int (value, self->min_width);
      break;
    case PROP_MIN_HEIGHT:
      g_value_set_int (value, self->min_height);
      break;
    case PROP_MAX_WIDTH:
      g_value_set_int (value, self->max_width);
      break;
    case PROP_MAX_HEIGHT:
      g_value_set_int (value, self->max_height);
      break;
    case PROP_LMS_STEP:
      g_value_set_double (value, self->lms_step);
      break;
    case PROP_LMS_ORDER:
      g_value_set_int (value, self->lms_order);
      break;
    case PROP_LOST_FRAMES:
      g_value_set_int (value, self->lost_frames);
      break;
    case PROP_WIDEN:
      g_value_set_double (value, self->widen);
      break;
    case PROP_DRAW:
      g_value_set_boolean (value, self->draw);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}
