/* colorservo — colorclassify: colour-target detection under varying light.
 *
 * This library is free software; you can redistribute it and/or modify it under the
 * terms of the GNU Library General Public License as published by the Free Software
 * Foundation; either version 2.1 of the License, or (at your option) any later version.
 */
/**
 * SECTION:element-colorclassify
 * @title: colorclassify
 *
 * Finds a coloured target (a ball) in each frame, robustly under changing light, as in
 * "Color-based visual servoing under varying illumination conditions" (sections 2.2
 * and 3.6): every pixel of the processed region is classified by a MAP decision over
 * the learned lighting conditions (eq. 10–12, libcolorservo classify.h); the binary
 * image is cleaned by erosion and dilation, the target component is chosen and an
 * ellipse (direct least squares) and/or a robust circle are fitted (blob.h). The
 * result travels with the buffer as a #GstVideoRegionOfInterestMeta of type "target"
 * (param structure "colorservo/target", see gstcsmeta.h) and in element messages.
 *
 * The element works in place; video passes through, optionally overdrawn
 * (#GstColorClassify:display).
 *
 * ## Learning
 *
 * With #GstColorClassify:learn=true the element does not need an existing model: it
 * accumulates #GstColorClassify:learn-region (full-frame pixels) over
 * #GstColorClassify:learn-frames frames (frames whose region holds too few chromatic
 * pixels are not counted), learns the model (SVD + EM, model.h), writes it to
 * #GstColorClassify:model, posts a "colorservo-learned" element message and switches
 * to classifying with the new model (the learn property then reads back false).
 * The target should fill the region and the light should vary while learning.
 * What would only fail after learning fails at start: a learn-region that is not
 * "x,y,w,h" (refused when set; an error at start unless a valid region was set
 * before it, which is then used with a warning), a model path in a folder that cannot be written or that is something
 * other than a regular file (a device node or FIFO is never replaced); a region not
 * inside the frame fails at the first frame, and a stream that ends before
 * learn-frames frames were learned is an error saying nothing was written.
 *
 * ## Online model update
 *
 * With #GstColorClassify:update=true, every #GstColorClassify:update-interval frames in
 * which the target is found, a random square patch inside the fitted ellipse (side
 * radius/2, 4..16 px) gives a nominal colour and covariance; a new lighting condition
 * replaces the least used one when it is far from all known ones (eq. 13,
 * cs_model_update), and the classifier continues with the updated model (paper 2.2.3;
 * the library's cs_target_update_model, blob.h, does all of it).
 * The update can only learn a light while the target is still found under it, so
 * the novelty threshold (#GstColorClassify:update-novelty, Mahalanobis² with the
 * condition's and the patch's covariances summed) must lie below the distance at
 * which detection fails: with the default 2 a slow drift towards an unseen light is
 * followed condition by condition (new conditions are appended up to 10, then the
 * least used one is replaced).
 *
 * ## Colour constancy
 *
 * With #GstColorClassify:constancy=true, every whole frame (not a windowcrop crop)
 * gives a grey-edge estimate of the scene's light (cs_illum_grey_edge, the estimator
 * colorservo-learn stored the learning light with, model format 2), and the
 * classifier sees every colour through the von Kries gains that map it back to the
 * learning light (cs_classifier_set_illuminant); its table is rebuilt only when a
 * gain moves by more than 3 %. Online-update patches are taken through the same
 * gains. Meant for cameras with a fixed white balance: behind an auto white balance
 * the light is already corrected and the estimate only adds the scene's jitter
 * (measured on the RoboCup stills, which come from such cameras: cross-venue
 * single-target recall 0.27 without, 0.22 with). A model without a learning light
 * (format 1) ignores it.
 *
 * ## Colour noise
 *
 * #GstColorClassify:noise-sigma=-1 (the default) takes the model's calibrated colour
 * noise: colorservo-learn --labels tries a grid of sigmas over its labelled learning
 * images and stores the one whose single target scores best (model format 3,
 * lib/colorservo/noise.h "Calibration"). Compressed video's colour errors exceed the
 * sensor noise, so on such footage it is much larger than the simulator's 2.4 (24 on
 * the RoboCup cameras): dark, weakly coloured pixels then count as grey instead of
 * as target. A model without a calibrated sigma uses 2.4; a value >= 0 overrides.
 *
 * ## Growth
 *
 * With #GstColorClassify:grow=true (the default) the target, once chosen on the
 * classifier's decision, grows into its weakly coloured part before it is fitted: a
 * milder decision (the same posterior with the colour noise sigma divided by 3,
 * classify.h "Growth") extends its component over connected pixels within its box
 * widened by its size, and the circle and ellipse are fitted on the result
 * (blob.h step 8). A ball lit from one side, whose shaded half the calibrated
 * decision drops, is then fitted as a disc: its centre, radius and distance, and
 * the mask, cover the whole ball. Which component is the target does not change, and
 * a target that already fills its fitted circle or ellipse is left as it is. When no
 * component passes (a small ball of which the decision kept a few pixels), the
 * mask's best speck of 3 pixels or more grows instead, and the target is what it
 * grows into. Measured on the RoboCup stills (tests/colour/robocup.c, cross-venue,
 * one frame): ball boxes matched by a mask component 0.153 → 0.268, the single
 * target's recall / precision 0.537 / 0.669 → 0.618 / 0.686. The milder decision has a
 * colour table of its own, built at the first growth after the model or the
 * constancy gains changed: with #GstColorClassify:update=true or constancy=true such
 * a frame costs one table build more (as long as the classifier's own).
 *
 * ## Threshold
 *
 * #GstColorClassify:threshold is applied live to the posterior of each pixel; the
 * classifier's own target prior p(o) (eq. 11) is computed with the threshold the
 * element started with.
 *
 * ## Baseline
 *
 * #GstColorClassify:method=gray-world replaces the classifier by a baseline for
 * comparisons (the paper's Fig. 17): each processed region is corrected by
 * gray-world and classified by a fixed HSV threshold, tuned once on the pixels the
 * Bayes classifier finds in the first frame where it finds the target.
 *
 * ## Search window
 *
 * If a buffer carries a "search-window" ROI meta (windowcrop), only that region is
 * classified. In mark mode (the buffer is the full frame) the window rect is
 * processed; in crop mode (the buffer is the crop) the whole buffer is processed and
 * its offset-x/offset-y place it in the full frame. Either way the target record is
 * in full-frame pixels. Without the meta the whole buffer is the frame.
 *
 * The upstream "colorservo/window-feedback" event (targetservo) is always forwarded
 * upstream; its shift-x/shift-y (the image motion the camera command is expected to
 * cause) shifts the illumination map p(l) and the predicted target position so both
 * follow the scene.
 *
 * ## Frames on huge pages
 *
 * With #GstColorClassify:huge-pages (default) the element answers upstream's
 * allocation query with a video buffer pool of frame memory (allocator
 * "colorservo-frame", plugins/gstcsmemory.h): frames of 1 MiB and more sit on 2 MiB
 * transparent huge pages, so the ~200 short rows of a search window cost a few TLB
 * entries instead of one per 4 KiB page (bench/window, in-process A/B: the cold
 * windowed pass 9–15 % faster; the full frame is not). The pool comes first,
 * downstream's answer (its pools, params and metas) after it — unless downstream
 * offers memory of its own kind (a display sink's zero-copy pool, GL or dmabuf
 * memory), which then stays first: copying every frame into it would cost more than
 * the pages save. It only helps when upstream allocates from it (videotestsrc,
 * videoconvert, most decoders; windowcrop mode=mark passes the query through). The
 * element's own full-frame planes (posterior, mask, lighting) are frame memory too.
 *
 * The target component is the one nearest to the previous target (moved by the
 * feedback shift) within max(40 px, 4 × its radius); when none lies there, or the
 * target was lost, the one with the largest posterior mass.
 *
 * ## Element messages
 *
 * Every #GstColorClassify:message-interval frames (0: never) an element message
 * "colorclassify" is posted with the fields:
 *
 * * `timestamp` (#guint64): buffer timestamp (PTS), ns or GST_CLOCK_TIME_NONE
 * * `stream-time` (#guint64): stream time of the buffer, ns
 * * `running-time` (#guint64): running time of the buffer, ns
 * * `duration` (#guint64): buffer duration, ns or GST_CLOCK_TIME_NONE
 * * `frame` (#guint64): frames processed since start
 * * `learning` (#gboolean): TRUE while the element is learning (target fields lost)
 * * `lost` (#gboolean): TRUE when no target was found (the fields below are 0)
 * * `cx`, `cy` (#gdouble): target centre, full-frame px
 * * `major`, `minor` (#gdouble): fitted ellipse semi-axes, px
 * * `angle` (#gdouble): ellipse major-axis orientation, degrees from +x (y down)
 * * `radius` (#gdouble): fitted circle radius, px
 * * `area` (#gdouble): pixels of the target component
 * * `sigma-x`, `sigma-y` (#gdouble): standard deviation of the component, px
 * * `bbox-x`, `bbox-y`, `bbox-width`, `bbox-height` (#gint): bounding box, full-frame
 * * `confidence` (#gdouble): 0..1, mean posterior × shape fill ratio
 * * `p-o` (#gdouble): target prior p(o) used for the frame (eq. 11)
 * * `lighting` (#gint): most likely lighting condition inside the target, −1 unknown
 * * `window-x`, `window-y`, `window-width`, `window-height` (#gint): region
 *   classified, full-frame px
 * * `target-pixels` (#gint): pixels classified as target in the region
 * * `conditions` (#gint): lighting conditions in the model (0 while learning)
 * * `updates` (#guint): lighting conditions replaced by the online update so far
 *
 * When learning finishes an element message "colorservo-learned" is posted with
 * `path` (#gchararray, the model file written), `frames` (#gint, frames learned
 * from), `conditions` (#gint, lighting conditions found), `n-e` (#gint, basis
 * functions kept).
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 v4l2src ! videoconvert ! colorclassify learn=true model=ball.csm \
 *     learn-region=280,200,80,80 learn-frames=100 display=overlay ! videoconvert ! autovideosink
 * gst-launch-1.0 filesrc location=ball.mp4 ! decodebin ! videoconvert ! \
 *     colorclassify model=ball.csm display=mask ! videoconvert ! autovideosink
 * ]|
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstcolorclassify.h"
#include "gstcsmemory.h"
#include "gstcsmeta.h"
#include "gstcstext.h"

#include <errno.h>
#include <glib/gstdio.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"

GST_DEBUG_CATEGORY_STATIC (gst_color_classify_debug);
#define GST_CAT_DEFAULT gst_color_classify_debug

#define DEFAULT_PROP_MODEL NULL
#define DEFAULT_PROP_LEARN FALSE
#define DEFAULT_PROP_LEARN_REGION NULL
#define DEFAULT_PROP_LEARN_FRAMES 60
#define DEFAULT_PROP_UPDATE FALSE
#define DEFAULT_PROP_UPDATE_INTERVAL 10
#define DEFAULT_PROP_UPDATE_NOVELTY 2.0
#define DEFAULT_PROP_THRESHOLD 0.5
#define DEFAULT_PROP_DISPLAY GST_COLOR_CLASSIFY_DISPLAY_NONE
#define DEFAULT_PROP_MESSAGE_INTERVAL 1
#define DEFAULT_PROP_FIT GST_COLOR_CLASSIFY_FIT_BOTH
#define DEFAULT_PROP_METHOD GST_COLOR_CLASSIFY_METHOD_BAYES
#define DEFAULT_PROP_MIN_AREA 20
#define DEFAULT_PROP_MORPHOLOGY_RADIUS 1
#define DEFAULT_PROP_NOISE_SIGMA CS_CLASSIFY_NOISE_FROM_MODEL
#define DEFAULT_PROP_NOISE_EXPONENT CS_CLASSIFY_NOISE_FROM_MODEL
#define DEFAULT_PROP_HUGE_PAGES TRUE
#define DEFAULT_PROP_CONSTANCY FALSE
#define DEFAULT_PROP_GROW TRUE

/* A crop's full frame larger than this per side is not believed (full-frame pixel
 * coordinates must stay far from G_MAXINT for the blob and drawing arithmetic). */
#define MAX_FULL_SIDE (1 << 20)
/* Window-feedback shifts beyond this (px) mean "everything moved out": clamped so the
 * illumination map shift and the predicted position stay finite and in range. */
#define MAX_SHIFT 1e6

enum
{
  PROP_0,
  PROP_MODEL,
  PROP_LEARN,
  PROP_LEARN_REGION,
  PROP_LEARN_FRAMES,
  PROP_UPDATE,
  PROP_UPDATE_INTERVAL,
  PROP_UPDATE_NOVELTY,
  PROP_THRESHOLD,
  PROP_DISPLAY,
  PROP_MESSAGE_INTERVAL,
  PROP_FIT,
  PROP_METHOD,
  PROP_MIN_AREA,
  PROP_MORPHOLOGY_RADIUS,
  PROP_NOISE_SIGMA,
  PROP_NOISE_EXPONENT,
  PROP_HUGE_PAGES,
  PROP_CONSTANCY,
  PROP_GROW,
};

#define VIDEO_CAPS GST_VIDEO_CAPS_MAKE ("{ RGB, BGR, RGBx, BGRx, xRGB, xBGR, RGBA, BGRA }")

static GstStaticPadTemplate gst_color_classify_src_template =
GST_STATIC_PAD_TEMPLATE ("src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (VIDEO_CAPS));

static GstStaticPadTemplate gst_color_classify_sink_template =
GST_STATIC_PAD_TEMPLATE ("sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (VIDEO_CAPS));

struct _GstColorClassify
{
  GstVideoFilter videofilter;

  /* properties, under the object lock */
  gchar *model_path;
  gboolean learn;
  cs_rect learn_region;         /* width 0: not set (centre square) */
  gchar *learn_region_bad;      /* the last learn-region that did not parse, or NULL */
  gint learn_frames;
  gboolean update;
  gboolean constancy;
  gboolean grow;
  guint update_interval;
  gdouble update_novelty;
  gdouble threshold;
  GstColorClassifyDisplay display;
  guint message_interval;
  GstColorClassifyFit fit;
  GstColorClassifyMethod method;
  gint min_area;
  gint morphology_radius;
  gdouble noise_sigma;
  gdouble noise_exponent;
  gboolean huge_pages;
  gboolean tuning_changed;      /* threshold/blob settings to apply */
  gdouble pending_shift_x, pending_shift_y;     /* window feedback, not yet applied */

  /* streaming state */
  cs_pixfmt pixfmt;
  cs_pixlayout layout;
  gint width, height;
  gboolean learning;
  cs_learner *learner;
  gint learned, learn_rejected;
  gboolean learn_warned;
  cs_model *model;
  cs_classifier *cls;
  cs_blob *blob;
  guint8 *prob, *mask;
  gint8 *light;
  cs_span *spans;                 /* height: the classifier's target columns per row */
  gint learn_frames_target;
  gint last_off_x, last_off_y;
  gboolean have_off;
  guint64 frames;
  guint updates;
  cs_target last;
  gdouble threshold_applied;
  /* gray-world baseline (method=gray-world) */
  gboolean hsv_tuned;
  cs_hsv_range hsv;
  guint8 *gw_rgb;               /* gray-world corrected processed region, packed RGB */
  gsize gw_size;
};

#define gst_color_classify_parent_class parent_class
G_DEFINE_TYPE (GstColorClassify, gst_color_classify, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (colorclassify, "colorclassify", GST_RANK_NONE,
    GST_TYPE_COLOR_CLASSIFY);

#define GST_TYPE_COLOR_CLASSIFY_DISPLAY (gst_color_classify_display_get_type ())
static GType
gst_color_classify_display_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_COLOR_CLASSIFY_DISPLAY_NONE, "Video passes unchanged", "none"},
    {GST_COLOR_CLASSIFY_DISPLAY_OVERLAY,
        "Draw the fitted ellipse (blue), circle (green), centre, search window (yellow, "
        "when there is one) and a status line (lighting condition, p(o), or LOST)",
        "overlay"},
    {GST_COLOR_CLASSIFY_DISPLAY_MASK,
        "Binary frame: pixels classified as target white, all else black", "mask"},
    {GST_COLOR_CLASSIFY_DISPLAY_PROBABILITY, "Posterior p(o|x) as grey",
        "probability"},
    {GST_COLOR_CLASSIFY_DISPLAY_LIGHTING,
        "Pixels coloured by their most likely lighting condition", "lighting"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstColorClassifyDisplay", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define GST_TYPE_COLOR_CLASSIFY_FIT (gst_color_classify_fit_get_type ())
static GType
gst_color_classify_fit_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_COLOR_CLASSIFY_FIT_ELLIPSE, "Direct least-squares ellipse (fast)", "ellipse"},
    {GST_COLOR_CLASSIFY_FIT_CIRCLE, "Robust circle (slower, more precise)", "circle"},
    {GST_COLOR_CLASSIFY_FIT_BOTH, "Both; centre and radius from the circle", "both"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstColorClassifyFit", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define GST_TYPE_COLOR_CLASSIFY_METHOD (gst_color_classify_method_get_type ())
static GType
gst_color_classify_method_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_COLOR_CLASSIFY_METHOD_BAYES,
        "Bayesian MAP over the learned lighting conditions (eq. 10-12)", "bayes"},
    {GST_COLOR_CLASSIFY_METHOD_GRAY_WORLD,
        "Baseline: gray-world correction + a fixed HSV threshold tuned on the first "
          "detection", "gray-world"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstColorClassifyMethod", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

/* ---- helpers ---------------------------------------------------------------- */

/* Gray-world baseline: corrects the processed region pb of img (by the whole image's
 * gray-world illuminant) into self->gw_rgb and
 * writes the fixed HSV threshold's decision into mask and prob (0 or 255) there. */
static cs_status
classify_gray_world (GstColorClassify * self, const cs_image * img, cs_rect pb)
{
  double illum[3];
  gsize need = (gsize) pb.width * pb.height * 3;
  if (need > self->gw_size) {
    g_free (self->gw_rgb);
    self->gw_rgb = g_malloc (need);
    self->gw_size = need;
  }
  /* The illuminant is the average of the whole image (the gray-world assumption),
   * even when only the search window is classified. */
  cs_status st = cs_illum_grayworld (img, (cs_rect) { 0, 0, img->width, img->height },
      illum);
  if (st == CS_ERR_NODATA) {            /* an all-black or clipped region: no target */
    illum[0] = illum[1] = illum[2] = 1.0;
  } else if (st != CS_OK) {
    return st;
  }
  st = cs_illum_correct (img, pb, illum, self->gw_rgb, pb.width * 3);
  if (st != CS_OK)
    return st;
  if (!self->hsv_tuned)
    return CS_OK;                       /* tuning happens after the Bayes detection */
  cs_image gimg = { self->gw_rgb, pb.width, pb.height, pb.width * 3, CS_PIX_RGB };
  guint8 *m = self->mask + (gsize) pb.y * self->width + pb.x;
  st = cs_hsv_classify (&self->hsv, &gimg, (cs_rect) { 0, 0, pb.width, pb.height }, m,
      self->width, NULL);
  if (st != CS_OK)
    return st;
  for (int y = 0; y < pb.height; y++)
    memcpy (self->prob + (gsize) (pb.y + y) * self->width + pb.x,
        m + (gsize) y * self->width, pb.width);
  return CS_OK;   /* the caller reports the writes (cs_classifier_outputs_changed) */
}


/* Parses "x,y,w,h" (integers, w, h > 0, x, y >= 0; spaces allowed). */
static gboolean
parse_region (const gchar * s, cs_rect * r)
{
  int x, y, w, h;
  char tail;
  if (!s || sscanf (s, " %d , %d , %d , %d %c", &x, &y, &w, &h, &tail) != 4)
    return FALSE;
  if (x < 0 || y < 0 || w <= 0 || h <= 0)
    return FALSE;
  r->x = x;
  r->y = y;
  r->width = w;
  r->height = h;
  return TRUE;
}

static cs_pixfmt
pixfmt_from_video (GstVideoFormat f)
{
  switch (f) {
    case GST_VIDEO_FORMAT_RGB:
      return CS_PIX_RGB;
    case GST_VIDEO_FORMAT_BGR:
      return CS_PIX_BGR;
    case GST_VIDEO_FORMAT_RGBx:
      return CS_PIX_RGBX;
    case GST_VIDEO_FORMAT_BGRx:
      return CS_PIX_BGRX;
    case GST_VIDEO_FORMAT_xRGB:
      return CS_PIX_XRGB;
    case GST_VIDEO_FORMAT_xBGR:
      return CS_PIX_XBGR;
    case GST_VIDEO_FORMAT_RGBA:
      return CS_PIX_RGBA;
    case GST_VIDEO_FORMAT_BGRA:
      return CS_PIX_BGRA;
    default:
      return CS_PIX_N_FORMATS;
  }
}

static void
blob_config_from_props (GstColorClassify * self, cs_blob_config * cfg)
{
  cs_blob_config_default (cfg);
  cfg->open_radius = self->morphology_radius;
  cfg->close_radius = self->morphology_radius;
  cfg->min_area = self->min_area;
  cfg->fit = (cs_blob_fit) self->fit;
}

/* Pixel writer for packed RGB formats; clips to the frame. */
typedef struct
{
  guint8 *data;
  gint stride, width, height;
  cs_pixlayout lay;
} Canvas;

static inline void
canvas_put (const Canvas * c, int x, int y, guint8 r, guint8 g, guint8 b)
{
  if (x < 0 || y < 0 || x >= c->width || y >= c->height)
    return;
  guint8 *p = c->data + (gsize) y * c->stride + (gsize) x * c->lay.bpp;
  p[c->lay.r] = r;
  p[c->lay.g] = g;
  p[c->lay.b] = b;
}

/* Sets a whole pixel to grey v (the 4th byte of 4-byte formats, alpha or padding,
 * becomes 255 so RGBA output stays opaque). */
static inline void
canvas_grey (const Canvas * c, guint8 * p, guint8 v)
{
  if (c->lay.bpp == 4) {
    p[0] = p[1] = p[2] = p[3] = 255;
  }
  p[c->lay.r] = p[c->lay.g] = p[c->lay.b] = v;
}

static void
draw_conic (const Canvas * c, double cx, double cy, double a, double b, double ang_deg,
    guint8 r, guint8 g, guint8 bl)
{
  if (!(a > 0) || !(b > 0) || !isfinite (cx) || !isfinite (cy) || a > 1e5)
    return;
  double t = ang_deg * G_PI / 180.0, ct = cos (t), st = sin (t);
  int n = CLAMP ((int) (8 * a), 32, 4096);
  /* (cos u, sin u) for u = 2π i / n by rotation, re-anchored every 64 steps (no
   * trigonometry per point: at r = 180 px, 1 440 points) */
  const double du = 2 * G_PI / n, cd = cos (du), sd = sin (du);
  double cu = 1.0, su = 0.0;
  for (int i = 0; i < n; i++) {
    if ((i & 63) == 0) {
      cu = cos (du * i);
      su = sin (du * i);
    }
    double ex = a * cu, ey = b * su;
    int x = (int) lround (cx + ex * ct - ey * st);
    int y = (int) lround (cy + ex * st + ey * ct);
    canvas_put (c, x, y, r, g, bl);
    const double nc = cu * cd - su * sd;
    su = su * cd + cu * sd;
    cu = nc;
  }
}

/* The outline of rc, clipped to the frame; rc may lie anywhere (64-bit edges: a
 * learn-region or window near G_MAXINT must not overflow). */
static void
draw_rect (const Canvas * c, cs_rect rc, guint8 r, guint8 g, guint8 b)
{
  if (rc.width <= 0 || rc.height <= 0)
    return;
  const gint64 x0 = rc.x, y0 = rc.y, x1 = x0 + rc.width - 1, y1 = y0 + rc.height - 1;
  if (x1 < 0 || y1 < 0 || x0 >= c->width || y0 >= c->height)
    return;
  const int xa = (int) MAX (x0, 0), xb = (int) MIN (x1, c->width - 1);
  const int ya = (int) MAX (y0, 0), yb = (int) MIN (y1, c->height - 1);
  for (int x = xa; x <= xb; x++) {
    if (y0 >= 0)
      canvas_put (c, x, (int) y0, r, g, b);
    if (y1 < c->height)
      canvas_put (c, x, (int) y1, r, g, b);
  }
  for (int y = ya; y <= yb; y++) {
    if (x0 >= 0)
      canvas_put (c, (int) x0, y, r, g, b);
    if (x1 < c->width)
      canvas_put (c, (int) x1, y, r, g, b);
  }
}

static const guint8 lighting_palette[][3] = {
  {230, 25, 75}, {60, 180, 75}, {255, 225, 25}, {0, 130, 200}, {245, 130, 48},
  {145, 30, 180}, {70, 240, 240}, {240, 50, 230}, {210, 245, 60}, {250, 190, 212},
  {0, 128, 128}, {220, 190, 255}, {170, 110, 40}, {255, 250, 200}, {128, 0, 0},
  {170, 255, 195},
};

static void
post_learned (GstColorClassify * self, const gchar * path)
{
  GstStructure *s = gst_structure_new ("colorservo-learned",
      "path", G_TYPE_STRING, path,
      "frames", G_TYPE_INT, self->model->n_frames,
      "conditions", G_TYPE_INT, self->model->n_conditions,
      "n-e", G_TYPE_INT, self->model->n_e, NULL);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self), s));
}

static gboolean
make_classifier (GstColorClassify * self, gdouble threshold)
{
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cfg.threshold = CLAMP (threshold, 0.001, 0.999);  /* the classifier wants 0 < t < 1 */
  /* the planes stay ours between frames; every write of ours to them is reported
   * (cs_classifier_outputs_changed), so rows left cleared are not cleared again */
  cfg.retain_outputs = TRUE;
  GST_OBJECT_LOCK (self);
  cfg.noise_sigma = self->noise_sigma;
  cfg.noise_exponent = self->noise_exponent;
  GST_OBJECT_UNLOCK (self);
  cs_classifier_destroy (self->cls);
  self->cls = NULL;
  cs_status st = cs_classifier_create (self->model, &cfg, &self->cls);
  if (st != CS_OK) {
    GST_ELEMENT_ERROR (self, LIBRARY, INIT, ("Could not set up the classifier"),
        ("cs_classifier_create: %s", cs_strerror (st)));
    return FALSE;
  }
  self->threshold_applied = cfg.threshold;
  return TRUE;
}

/* Learning finished (enough frames): SVD + EM, save, switch to classifying. */
static gboolean
finish_learning (GstColorClassify * self)
{
  gchar *path;
  gdouble threshold;
  GST_OBJECT_LOCK (self);
  path = g_strdup (self->model_path);
  threshold = self->threshold;
  GST_OBJECT_UNLOCK (self);

  cs_status st = cs_learner_finish (self->learner, self->model);
  if (st != CS_OK) {
    GST_ELEMENT_ERROR (self, LIBRARY, FAILED, ("Learning the colour model failed"),
        ("cs_learner_finish after %d frames: %s", self->learned, cs_strerror (st)));
    g_free (path);
    return FALSE;
  }
  char *err = NULL;
  st = cs_model_save (self->model, path, &err);
  if (st != CS_OK) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
        ("Could not write the model file \"%s\"", path),
        ("%s", err ? err : cs_strerror (st)));
    free (err);
    g_free (path);
    return FALSE;
  }
  GST_INFO_OBJECT (self, "learned %d conditions from %d frames, saved to %s",
      self->model->n_conditions, self->learned, path);
  cs_learner_destroy (self->learner);
  self->learner = NULL;
  self->learning = FALSE;
  if (!make_classifier (self, threshold)) {
    g_free (path);
    return FALSE;
  }
  post_learned (self, path);
  g_free (path);
  GST_OBJECT_LOCK (self);
  self->learn = FALSE;
  GST_OBJECT_UNLOCK (self);
  g_object_notify (G_OBJECT (self), "learn");
  return TRUE;
}

/* Colour constancy: the grey-edge estimate of the learning light's estimator
 * (model.h) handed to the classifier. A flat frame (no estimate) keeps the last. */
static void
set_scene_light (GstColorClassify * self, const cs_image * img)
{
  double e[3];
  if (cs_illum_grey_edge (img, (cs_rect) { 0, 0, img->width, img->height },
          cs_illum_grey_edge_step (img->width, img->height), CS_LEARN_ILLUM_P, e) != CS_OK)
    return;
  cs_status st = cs_classifier_set_illuminant (self->cls, e);
  if (st != CS_OK)
    GST_WARNING_OBJECT (self, "colour constancy: %s", cs_strerror (st));
}

/* Online model update (paper 2.2.3, eq. 13) from a random patch inside the target
 * (blob.h cs_target_update_model). */
static void
online_update (GstColorClassify * self, const cs_image * img, const cs_target * t,
    gint off_x, gint off_y, gdouble novelty)
{
  cs_update_config ucfg;
  cs_update_config_default (&ucfg);
  ucfg.novelty_mahal = novelty;
  cs_target_update u;
  cs_status st = cs_target_update_model (t, (unsigned) self->frames, img, off_x, off_y,
      self->cls, self->model, &ucfg, &u);
  GST_LOG_OBJECT (self, "update patch %d,%d %dx%d: h_n %.4f %.4f %.4f, chroma %.3f, "
      "nearest condition at Mahalanobis² %.2f: %s, replaced %d", u.patch.x, u.patch.y,
      u.patch.width, u.patch.height, u.h_n[0], u.h_n[1], u.h_n[2], u.chroma, u.novelty,
      cs_strerror (st), u.replaced);
  if (st != CS_OK && u.replaced >= 0) {
    GST_WARNING_OBJECT (self, "classifier rejected the updated model: %s",
        cs_strerror (st));
  } else if (st == CS_OK && u.replaced >= 0) {
    self->updates++;
    GST_INFO_OBJECT (self, "online update replaced lighting condition %d "
        "(h_n %.3f %.3f %.3f)", u.replaced, u.h_n[0], u.h_n[1], u.h_n[2]);
  }
}

static void
post_frame_message (GstColorClassify * self, GstBuffer * buf, const cs_target * t,
    cs_rect win, gint target_pixels)
{
  GstBaseTransform *trans = GST_BASE_TRANSFORM (self);
  GstClockTime ts = GST_BUFFER_PTS (buf), st = GST_CLOCK_TIME_NONE,
      rt = GST_CLOCK_TIME_NONE;
  if (GST_CLOCK_TIME_IS_VALID (ts)) {
    st = gst_segment_to_stream_time (&trans->segment, GST_FORMAT_TIME, ts);
    rt = gst_segment_to_running_time (&trans->segment, GST_FORMAT_TIME, ts);
  }
  GstStructure *s = gst_structure_new ("colorclassify",
      "timestamp", G_TYPE_UINT64, ts,
      "stream-time", G_TYPE_UINT64, st,
      "running-time", G_TYPE_UINT64, rt,
      "duration", G_TYPE_UINT64, GST_BUFFER_DURATION (buf),
      "frame", G_TYPE_UINT64, self->frames,
      "learning", G_TYPE_BOOLEAN, self->learning,
      "lost", G_TYPE_BOOLEAN, (gboolean) t->lost,
      "cx", G_TYPE_DOUBLE, t->cx, "cy", G_TYPE_DOUBLE, t->cy,
      "major", G_TYPE_DOUBLE, t->major, "minor", G_TYPE_DOUBLE, t->minor,
      "angle", G_TYPE_DOUBLE, t->angle, "radius", G_TYPE_DOUBLE, t->radius,
      "area", G_TYPE_DOUBLE, t->area,
      "sigma-x", G_TYPE_DOUBLE, t->sigma_x, "sigma-y", G_TYPE_DOUBLE, t->sigma_y,
      "bbox-x", G_TYPE_INT, t->bbox.x, "bbox-y", G_TYPE_INT, t->bbox.y,
      "bbox-width", G_TYPE_INT, t->bbox.width,
      "bbox-height", G_TYPE_INT, t->bbox.height,
      "confidence", G_TYPE_DOUBLE, t->confidence, "p-o", G_TYPE_DOUBLE, t->p_o,
      "lighting", G_TYPE_INT, t->lighting,
      "window-x", G_TYPE_INT, win.x, "window-y", G_TYPE_INT, win.y,
      "window-width", G_TYPE_INT, win.width, "window-height", G_TYPE_INT, win.height,
      "target-pixels", G_TYPE_INT, target_pixels,
      "conditions", G_TYPE_INT, self->learning ? 0 : self->model->n_conditions,
      "updates", G_TYPE_UINT, self->updates, NULL);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self), s));
}

/* Most frequent lighting condition among target pixels of the component's bbox. */
static gint
dominant_lighting (GstColorClassify * self, const cs_target * t, gint off_x, gint off_y)
{
  cs_rect r = { t->bbox.x - off_x, t->bbox.y - off_y, t->bbox.width, t->bbox.height };
  r = cs_rect_clip (r, self->width, self->height);
  return cs_target_lighting (self->mask, self->light, self->width, r);
}

static void
render_display (GstColorClassify * self, GstVideoFrame * frame,
    GstColorClassifyDisplay display, const cs_target * t, cs_rect proc,
    gint off_x, gint off_y)
{
  Canvas c;
  c.data = GST_VIDEO_FRAME_PLANE_DATA (frame, 0);
  c.stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  c.width = self->width;
  c.height = self->height;
  c.lay = self->layout;

  if (self->learning) {
    if (display == GST_COLOR_CLASSIFY_DISPLAY_OVERLAY) {
      cs_rect lr = proc;
      lr.x -= off_x;
      lr.y -= off_y;
      draw_rect (&c, lr, 255, 0, 0);
    }
    return;
  }

  /* proc in buffer coordinates */
  cs_rect pb = { proc.x - off_x, proc.y - off_y, proc.width, proc.height };
  switch (display) {
    case GST_COLOR_CLASSIFY_DISPLAY_NONE:
      break;
    case GST_COLOR_CLASSIFY_DISPLAY_MASK:
    case GST_COLOR_CLASSIFY_DISPLAY_PROBABILITY:
    case GST_COLOR_CLASSIFY_DISPLAY_LIGHTING:
      for (int y = 0; y < c.height; y++) {
        guint8 *row = c.data + (gsize) y * c.stride;
        const guint8 *m = self->mask + (gsize) y * self->width;
        const guint8 *p = self->prob + (gsize) y * self->width;
        const gint8 *l = self->light + (gsize) y * self->width;
        gboolean yin = y >= pb.y && y < pb.y + pb.height;
        for (int x = 0; x < c.width; x++) {
          guint8 *px = row + (gsize) x * c.lay.bpp;
          gboolean in = yin && x >= pb.x && x < pb.x + pb.width;
          if (display == GST_COLOR_CLASSIFY_DISPLAY_MASK) {
            canvas_grey (&c, px, in && m[x] ? 255 : 0);
          } else if (display == GST_COLOR_CLASSIFY_DISPLAY_PROBABILITY) {
            canvas_grey (&c, px, in ? p[x] : 0);
          } else {
            canvas_grey (&c, px, 0);
            if (in && l[x] >= 0) {
              const guint8 *col = lighting_palette[l[x] % G_N_ELEMENTS (lighting_palette)];
              px[c.lay.r] = col[0];
              px[c.lay.g] = col[1];
              px[c.lay.b] = col[2];
            }
          }
        }
      }
      break;
    case GST_COLOR_CLASSIFY_DISPLAY_OVERLAY:
      /* the window, when there is one (the whole frame's border would say nothing,
       * and its two columns cost a cache line a row) */
      if (pb.x > 0 || pb.y > 0 || pb.width < c.width || pb.height < c.height)
        draw_rect (&c, pb, 255, 255, 0);
      if (!t->lost) {
        double cx = t->cx - off_x, cy = t->cy - off_y;
        draw_conic (&c, cx, cy, t->major, t->minor, t->angle, 0, 0, 255);
        draw_conic (&c, cx, cy, t->radius, t->radius, 0, 0, 255, 0);
        for (int d = -4; d <= 4; d++) {
          canvas_put (&c, (int) lround (cx) + d, (int) lround (cy), 255, 0, 0);
          canvas_put (&c, (int) lround (cx), (int) lround (cy) + d, 255, 0, 0);
        }
      }
      {
        /* status line: lighting condition of the target (of the model's N), p(o) */
        gchar line[64];
        const gint n = self->model ? self->model->n_conditions : 0;
        if (t->lost)
          g_snprintf (line, sizeof line, "LOST  N=%d", n);
        else
          g_snprintf (line, sizeof line, "LIGHT %d/%d  PO %.3f", t->lighting, n, t->p_o);
        const gint scale = c.height >= 360 ? 2 : 1;
        gst_cs_draw_text (c.data, c.width, c.height, c.stride, &c.lay, 4, 4, scale, line,
            t->lost ? 255 : 255, t->lost ? 64 : 255, t->lost ? 64 : 0);
      }
      break;
  }
}

/* learn=true: everything that would only fail after learning fails now — a
 * learn-region that did not parse, a model path that cannot be written (no such
 * folder, not writable, or something other than a regular file there: a device node
 * or FIFO is never replaced). */
static gboolean
learn_settings_ok (GstColorClassify * self, const gchar * path)
{
  gchar *bad;
  cs_rect kept;
  GST_OBJECT_LOCK (self);
  bad = g_strdup (self->learn_region_bad);
  kept = self->learn_region;
  GST_OBJECT_UNLOCK (self);
  if (bad && kept.width <= 0) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid learn-region \"%s\"", bad),
        ("expected \"x,y,w,h\" in full-frame pixels with x, y >= 0 and w, h > 0"));
    g_free (bad);
    return FALSE;
  }
  if (bad)
    GST_ELEMENT_WARNING (self, RESOURCE, SETTINGS, ("Invalid learn-region \"%s\" "
            "refused", bad), ("learning from the region set before it, %d,%d,%d,%d",
            kept.x, kept.y, kept.width, kept.height));
  g_free (bad);
  GStatBuf st;
  if (g_lstat (path, &st) == 0 && !S_ISREG (st.st_mode)) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
        ("Could not write the model file \"%s\"", path),
        ("it exists and is not a regular file (%s): refused before learning",
            S_ISLNK (st.st_mode) ? "a symbolic link" : S_ISFIFO (st.st_mode) ? "a FIFO" :
            S_ISDIR (st.st_mode) ? "a folder" : "a device or socket"));
    return FALSE;
  }
  gchar *dir = g_path_get_dirname (path);
  gboolean ok = g_access (dir, W_OK | X_OK) == 0 &&
      (g_access (path, F_OK) != 0 || g_access (path, W_OK) == 0);
  int e = errno;
  if (!ok)
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
        ("Could not write the model file \"%s\"", path),
        ("%s: %s (checked before learning)", dir, g_strerror (e)));
  g_free (dir);
  return ok;
}

/* ---- vfuncs ------------------------------------------------------------------- */

static gboolean gst_color_classify_stop (GstBaseTransform * trans);

/* EOS while still learning: nothing was written, and the user is told. */
static gboolean
gst_color_classify_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (trans);
  if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && self->learning) {
    gchar *path;
    GST_OBJECT_LOCK (self);
    path = g_strdup (self->model_path);
    GST_OBJECT_UNLOCK (self);
    GST_ELEMENT_ERROR (self, STREAM, FAILED,
        ("The stream ended while learning: no model written to \"%s\"", path),
        ("%d of learn-frames=%d frames learned (%d rejected: too few coloured pixels "
            "in learn-region)", self->learned, self->learn_frames_target,
            self->learn_rejected));
    g_free (path);
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->sink_event (trans, event);
}

static gboolean
gst_color_classify_start (GstBaseTransform * trans)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (trans);
  gchar *path;
  gboolean learn;
  gint learn_frames;
  gdouble threshold;
  cs_blob_config bcfg;

  GST_OBJECT_LOCK (self);
  path = g_strdup (self->model_path);
  learn = self->learn;
  learn_frames = self->learn_frames;
  threshold = self->threshold;
  blob_config_from_props (self, &bcfg);
  self->tuning_changed = FALSE;
  self->pending_shift_x = self->pending_shift_y = 0;
  GST_OBJECT_UNLOCK (self);

  self->frames = 0;
  self->updates = 0;
  self->learned = self->learn_rejected = 0;
  self->learn_warned = FALSE;
  self->last = cs_target_lost ();
  self->model = g_new0 (cs_model, 1);

  if (cs_blob_create (&bcfg, &self->blob) != CS_OK)
    goto blob_failed;

  if (!path || !*path)
    goto no_path;

  if (learn) {
    if (!learn_settings_ok (self, path))
      goto failed;
    cs_learn_config lcfg;
    cs_learn_config_default (&lcfg);
    lcfg.min_frames = learn_frames;
    /* N_e basis functions need at least N_e frames (rows of H, eq. 7) */
    lcfg.n_e = MIN (lcfg.n_e, learn_frames);
    self->learn_frames_target = learn_frames;
    cs_status st = cs_learner_create (&lcfg, &self->learner);
    if (st != CS_OK)
      goto learner_failed;
    self->learning = TRUE;
  } else {
    char *err = NULL;
    GStatBuf mst;
    if (g_stat (path, &mst) == 0 && !S_ISREG (mst.st_mode)) {
      /* a FIFO would block the start, a device is not a model */
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
          ("Could not load the colour model \"%s\"", path),
          ("not a regular file (a FIFO, device or folder)"));
      goto failed;
    }
    cs_status st = cs_model_load (path, self->model, &err);
    if (st != CS_OK) {
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
          ("Could not load the colour model \"%s\"", path),
          ("%s (%s)", err ? err : "no details", cs_strerror (st)));
      free (err);
      goto failed;
    }
    self->learning = FALSE;
    if (!make_classifier (self, threshold))
      goto failed;
  }
  g_free (path);
  return TRUE;

no_path:
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("No model file given"),
      ("Set the \"model\" property: the file to read, or with learn=true the file "
          "to write"));
  goto failed;
blob_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS, ("Invalid blob settings"),
      ("min-area %d, morphology-radius %d", bcfg.min_area, bcfg.open_radius));
  goto failed;
learner_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS, ("Could not set up learning"),
      ("cs_learner_create with learn-frames=%d failed", learn_frames));
  goto failed;
failed:
  /* basetransform does not call stop() after a failed start() */
  gst_color_classify_stop (trans);
  g_free (path);
  return FALSE;
}

static gboolean
gst_color_classify_stop (GstBaseTransform * trans)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (trans);
  cs_classifier_destroy (self->cls);
  self->cls = NULL;
  cs_learner_destroy (self->learner);
  self->learner = NULL;
  cs_blob_destroy (self->blob);
  self->blob = NULL;
  g_clear_pointer (&self->model, g_free);
  g_clear_pointer (&self->prob, cs_frame_free);
  g_clear_pointer (&self->mask, cs_frame_free);
  g_clear_pointer (&self->light, cs_frame_free);
  g_clear_pointer (&self->spans, g_free);
  g_clear_pointer (&self->gw_rgb, g_free);
  self->gw_size = 0;
  self->hsv_tuned = FALSE;
  self->learning = FALSE;
  return TRUE;
}

static gboolean
gst_color_classify_set_info (GstVideoFilter * filter, GstCaps * incaps,
    GstVideoInfo * in_info, GstCaps * outcaps, GstVideoInfo * out_info)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (filter);
  cs_pixfmt f = pixfmt_from_video (GST_VIDEO_INFO_FORMAT (in_info));
  if (f == CS_PIX_N_FORMATS || cs_pixfmt_layout (f, &self->layout) != CS_OK)
    goto unsupported;
  self->pixfmt = f;
  self->width = GST_VIDEO_INFO_WIDTH (in_info);
  self->height = GST_VIDEO_INFO_HEIGHT (in_info);
  gsize n = (gsize) self->width * self->height;
  cs_frame_free (self->prob);
  cs_frame_free (self->mask);
  cs_frame_free (self->light);
  g_free (self->gw_rgb);
  self->gw_rgb = NULL;
  self->gw_size = 0;
  self->hsv_tuned = FALSE;
  /* full-frame planes on huge pages (from 1 MiB, i.e. 1024x1024), zeroed: a search
   * window touches ~200 of their rows, each on another small page otherwise */
  self->prob = cs_frame_alloc (n, NULL);
  self->mask = cs_frame_alloc (n, NULL);
  self->light = cs_frame_alloc (n, NULL);
  g_free (self->spans);
  self->spans = g_new (cs_span, self->height);
  if (!self->prob || !self->mask || !self->light) {
    g_clear_pointer (&self->prob, cs_frame_free);
    g_clear_pointer (&self->mask, cs_frame_free);
    g_clear_pointer (&self->light, cs_frame_free);
    GST_ELEMENT_ERROR (self, RESOURCE, NO_SPACE_LEFT, ("Out of memory"),
        ("three %dx%d planes", self->width, self->height));
    return FALSE;
  }
  /* new planes (perhaps at the old addresses): none of their rows is known cleared */
  if (self->cls)
    cs_classifier_outputs_changed (self->cls, (cs_rect) { 0, 0, self->width, self->height });
  self->have_off = FALSE;
  GST_DEBUG_OBJECT (self, "%dx%d %s", self->width, self->height,
      gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (in_info)));
  return TRUE;

unsupported:
  GST_ERROR_OBJECT (self, "unsupported format %s",
      gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (in_info)));
  return FALSE;
}

static gboolean
gst_color_classify_src_event (GstBaseTransform * trans, GstEvent * event)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (trans);
  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_UPSTREAM) {
    GstCsWindowFeedback fb;
    if (gst_cs_window_feedback_event_parse (event, &fb)) {
      GST_LOG_OBJECT (self, "window feedback: shift %.2f, %.2f", fb.shift_x,
          fb.shift_y);
      if (isfinite (fb.shift_x) && isfinite (fb.shift_y)) {
        GST_OBJECT_LOCK (self);
        self->pending_shift_x = CLAMP (self->pending_shift_x + fb.shift_x, -MAX_SHIFT,
            MAX_SHIFT);
        self->pending_shift_y = CLAMP (self->pending_shift_y + fb.shift_y, -MAX_SHIFT,
            MAX_SHIFT);
        GST_OBJECT_UNLOCK (self);
      }
    }
  }
  /* always forwarded upstream (windowcrop needs it too) */
  return GST_BASE_TRANSFORM_CLASS (parent_class)->src_event (trans, event);
}


/* The blob stage on the planes at offset o: within the classifier's target columns
 * (self->spans, frame coordinates) when by_rows, else within support. */
static cs_status
find_target (GstColorClassify *self, gsize o, cs_rect proc, cs_rect support,
    gboolean by_rows, int full_w, int full_h, const double *prefer, cs_target *t)
{
  if (by_rows)
    return cs_blob_find_spans (self->blob, self->mask + o, self->width, self->prob + o,
        proc, self->spans, full_w, full_h, prefer, t);
  return cs_blob_find_within (self->blob, self->mask + o, self->width, self->prob + o,
      proc, support, full_w, full_h, prefer, t);
}

static GstFlowReturn
gst_color_classify_transform_frame_ip (GstVideoFilter * filter, GstVideoFrame * frame)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (filter);
  GstBuffer *buf = frame->buffer;
  GstColorClassifyDisplay display;
  guint message_interval, update_interval;
  gdouble update_novelty;
  gboolean update, tuning, constancy, grow;
  gdouble threshold, shift_x, shift_y;
  cs_rect learn_region;
  cs_blob_config bcfg;
  GstColorClassifyMethod method;

  GST_OBJECT_LOCK (self);
  method = self->method;
  display = self->display;
  message_interval = self->message_interval;
  update = self->update;
  constancy = self->constancy;
  grow = self->grow;
  update_interval = self->update_interval;
  update_novelty = self->update_novelty;
  threshold = self->threshold;
  learn_region = self->learn_region;
  tuning = self->tuning_changed;
  self->tuning_changed = FALSE;
  if (tuning)
    blob_config_from_props (self, &bcfg);
  shift_x = self->pending_shift_x;
  shift_y = self->pending_shift_y;
  self->pending_shift_x = self->pending_shift_y = 0;
  GST_OBJECT_UNLOCK (self);

  self->frames++;
  if (tuning && cs_blob_set_config (self->blob, &bcfg) != CS_OK)
    GST_WARNING_OBJECT (self, "invalid blob settings ignored");

  cs_image img;
  img.data = GST_VIDEO_FRAME_PLANE_DATA (frame, 0);
  img.width = self->width;
  img.height = self->height;
  img.stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  img.format = self->pixfmt;

  /* Where this buffer lies in the full frame, and the region to process. */
  gint off_x = 0, off_y = 0, full_w = self->width, full_h = self->height;
  cs_rect proc = { 0, 0, self->width, self->height };   /* full-frame */
  GstCsWindow win;
  if (gst_cs_buffer_get_window (buf, &win)) {
    gboolean mark = win.offset_x == 0 && win.offset_y == 0 &&
        win.full_width == self->width && win.full_height == self->height;
    if (mark) {
      proc = cs_rect_clip (win.rect, self->width, self->height);
    } else if (win.offset_x >= 0 && win.offset_y >= 0 &&
        win.full_width <= MAX_FULL_SIDE && win.full_height <= MAX_FULL_SIDE &&
        (gint64) win.offset_x + self->width <= win.full_width &&
        (gint64) win.offset_y + self->height <= win.full_height) {
      off_x = win.offset_x;
      off_y = win.offset_y;
      full_w = win.full_width;
      full_h = win.full_height;
      proc.x = off_x;
      proc.y = off_y;
    } else {
      GST_WARNING_OBJECT (self, "inconsistent search-window meta (offset %d,%d, "
          "full %dx%d for a %dx%d buffer) ignored", win.offset_x, win.offset_y,
          win.full_width, win.full_height, self->width, self->height);
    }
  }
  if (proc.width <= 0 || proc.height <= 0) {
    proc.x = off_x;
    proc.y = off_y;
    proc.width = self->width;
    proc.height = self->height;
  }
  /* proc in buffer coordinates */
  cs_rect pb = { proc.x - off_x, proc.y - off_y, proc.width, proc.height };

  cs_target t = cs_target_lost ();
  gint target_pixels = 0;
  cs_status st = CS_OK;

  if (self->learning) {
    if (learn_region.width <= 0) {
      int side = MAX (MIN (full_w, full_h) / 4, 2);
      learn_region.x = (full_w - side) / 2;
      learn_region.y = (full_h - side) / 2;
      learn_region.width = learn_region.height = side;
    } else if ((gint64) learn_region.x + learn_region.width > full_w ||
        (gint64) learn_region.y + learn_region.height > full_h) {
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("learn-region %d,%d,%d,%d is not "
              "inside the %dx%d frame", learn_region.x, learn_region.y,
              learn_region.width, learn_region.height, full_w, full_h), (NULL));
      return GST_FLOW_ERROR;
    }
    cs_rect lr = { learn_region.x - off_x, learn_region.y - off_y,
      learn_region.width, learn_region.height
    };
    lr = cs_rect_clip (lr, self->width, self->height);
    st = lr.width > 0 ? cs_learner_add_frame (self->learner, &img, lr)
        : CS_ERR_NODATA;
    if (st == CS_OK) {
      self->learned++;
    } else if (st == CS_ERR_NODATA) {
      self->learn_rejected++;
      if (!self->learn_warned && self->learn_rejected > 30 &&
          self->learn_rejected > 2 * self->learned) {
        GST_ELEMENT_WARNING (self, STREAM, FAILED,
            ("The learn region holds too few coloured pixels"),
            ("%d of %d frames rejected; is learn-region=%d,%d,%d,%d on the target?",
                self->learn_rejected, self->learn_rejected + self->learned,
                learn_region.x, learn_region.y, learn_region.width,
                learn_region.height));
        self->learn_warned = TRUE;
      }
    } else {
      goto learn_failed;
    }
    render_display (self, frame, display, &t, learn_region, off_x, off_y);
    if (message_interval > 0 && self->frames % message_interval == 0)
      post_frame_message (self, buf, &t, learn_region, 0);
    gst_cs_buffer_add_target_meta_full (buf, &t, full_w, full_h);
    if (self->learned >= self->learn_frames_target && !finish_learning (self))
      return GST_FLOW_ERROR;
    return GST_FLOW_OK;
  }

  /* In crop mode the buffer origin moves with the window: the scene moves by the
   * opposite amount in buffer coordinates, and the illumination map must follow. */
  gdouble map_dx = shift_x, map_dy = shift_y;
  if (self->have_off) {
    map_dx -= off_x - self->last_off_x;
    map_dy -= off_y - self->last_off_y;
  }
  self->last_off_x = off_x;
  self->last_off_y = off_y;
  self->have_off = TRUE;
  map_dx = CLAMP (map_dx, -MAX_SHIFT, MAX_SHIFT);
  map_dy = CLAMP (map_dy, -MAX_SHIFT, MAX_SHIFT);
  if (map_dx != 0 || map_dy != 0)
    cs_classifier_shift_map (self->cls, map_dx, map_dy);

  /* Colour constancy (classify.h): the scene's grey-edge light, from whole frames
   * only (a crop is mostly the target, whose rim would bias it); the classifier
   * rebuilds its table only when the light moved. */
  if (constancy && full_w == self->width && full_h == self->height)
    set_scene_light (self, &img);
  else if (!constancy)
    cs_classifier_set_illuminant (self->cls, NULL);

  cs_classify_stats stats = { 0 };
  const gboolean baseline = method == GST_COLOR_CLASSIFY_METHOD_GRAY_WORLD;
  if (baseline && self->hsv_tuned) {
    st = classify_gray_world (self, &img, pb);
    memset (self->light + (gsize) pb.y * self->width, -1, (gsize) pb.height * self->width);
    cs_classifier_outputs_changed (self->cls, pb);
  } else {
    /* The baseline is tuned on the first frame where the Bayes classifier finds the
     * target: until then it runs, and the corrected region is kept for the tuning. */
    st = cs_classifier_run (self->cls, &img, pb, self->prob, self->mask,
        self->light, self->width, &stats);
    if (st == CS_OK && baseline)
      st = classify_gray_world (self, &img, pb);
  }
  if (st != CS_OK)
    goto classify_failed;

  /* Where the mask can be non-zero (full-frame): the classifier's box of its target
   * pixels, so the blob stage reads only that; the whole region when the mask comes
   * from elsewhere (the baseline) or is re-decided below. */
  cs_rect support = proc;
  /* and, where it is the classifier's mask, its target columns row by row */
  gboolean by_rows = FALSE;
  /* The decision threshold is live: re-decide from the posterior. */
  if (threshold != self->threshold_applied) {
    int thr = (int) ceil (threshold * 255.0 - 1e-9);
    for (int y = pb.y; y < pb.y + pb.height; y++) {
      const guint8 *p = self->prob + (gsize) y * self->width;
      guint8 *m = self->mask + (gsize) y * self->width;
      for (int x = pb.x; x < pb.x + pb.width; x++) {
        m[x] = p[x] >= thr ? 255 : 0;
        target_pixels += p[x] >= thr;
      }
    }
    cs_classifier_outputs_changed (self->cls, pb);
  } else if (baseline) {
    for (int y = pb.y; y < pb.y + pb.height; y++) {
      const guint8 *m = self->mask + (gsize) y * self->width;
      for (int x = pb.x; x < pb.x + pb.width; x++)
        target_pixels += m[x] != 0;
    }
  } else {
    target_pixels = (gint) MIN (stats.n_target, (long) G_MAXINT);
    support = stats.target_bbox;   /* buffer coordinates, as the classifier saw it */
    support.x += off_x;
    support.y += off_y;
    by_rows = cs_classifier_target_spans (self->cls, self->spans, pb.height) == CS_OK;
    for (int i = 0; by_rows && i < pb.height; i++) {
      self->spans[i].x0 += off_x;
      self->spans[i].x1 += off_x;
    }
  }

  /* Blob: prefer the previous target moved by the commanded image motion. */
  const gsize o = (gsize) pb.y * self->width + pb.x;
  double pred[2];
  const double *prefer = NULL;
  if (!self->last.lost) {
    pred[0] = self->last.cx + shift_x;
    pred[1] = self->last.cy + shift_y;
    prefer = pred;
  }
  st = CS_OK;
  if (prefer) {
    cs_blob_config cur;
    cs_blob_get_config (self->blob, &cur);
    cur.prefer_gate = MAX (40.0, 4.0 * self->last.radius);
    cs_blob_set_config (self->blob, &cur);
    st = find_target (self, o, proc, support, by_rows, full_w, full_h, prefer, &t);
  }
  if (st == CS_OK && (!prefer || t.lost))
    st = find_target (self, o, proc, support, by_rows, full_w, full_h, NULL, &t);
  if (st == CS_OK && grow && !baseline)
    st = cs_blob_grow_target (self->blob, self->cls, &img, off_x, off_y, self->mask,
        self->prob, self->width, proc, support, full_w, full_h, &t);
  if (st != CS_OK)
    goto blob_failed;
  t.p_o = stats.p_o;
  if (!t.lost && !baseline)
    t.lighting = dominant_lighting (self, &t, off_x, off_y);
  self->last = t;

  if (baseline && !self->hsv_tuned && !t.lost) {
    cs_image gimg = { self->gw_rgb, pb.width, pb.height, pb.width * 3, CS_PIX_RGB };
    if (cs_hsv_tune (&gimg, self->mask + o, self->width,
            (cs_rect) { 0, 0, pb.width, pb.height }, 0.98, 0.02, &self->hsv) == CS_OK) {
      self->hsv_tuned = TRUE;
      GST_INFO_OBJECT (self, "gray-world baseline tuned: H %.1f..%.1f S %.2f..%.2f "
          "V %.2f..%.2f", self->hsv.h_lo, self->hsv.h_hi, self->hsv.s_lo, self->hsv.s_hi,
          self->hsv.v_lo, self->hsv.v_hi);
    }
  }

  if (update && !baseline && !t.lost && update_interval > 0 && self->frames % update_interval == 0)
    online_update (self, &img, &t, off_x, off_y, update_novelty);

  render_display (self, frame, display, &t, proc, off_x, off_y);
  gst_cs_buffer_add_target_meta_full (buf, &t, full_w, full_h);
  if (message_interval > 0 && self->frames % message_interval == 0)
    post_frame_message (self, buf, &t, proc, target_pixels);
  return GST_FLOW_OK;

learn_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, FAILED, ("Learning failed"),
      ("cs_learner_add_frame: %s", cs_strerror (st)));
  return GST_FLOW_ERROR;
classify_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, FAILED, ("Pixel classification failed"),
      ("cs_classifier_run on %d,%d %dx%d: %s", pb.x, pb.y, pb.width, pb.height,
          cs_strerror (st)));
  return GST_FLOW_ERROR;
blob_failed:
  GST_ELEMENT_ERROR (self, LIBRARY, FAILED, ("Target extraction failed"),
      ("cs_blob_find: %s", cs_strerror (st)));
  return GST_FLOW_ERROR;
}

/* GstVideoFilter only warns about a buffer it cannot map as a frame and lets it
 * through (GST_FLOW_OK): a buffer shorter than the caps say is a stream error here. */
/* Puts allocator/params first among the query's allocation params, keeping the others
 * (downstream's) after it, in order: upstream allocates from the first. */
static void
prepend_allocation_param (GstQuery * query, GstAllocator * allocator,
    const GstAllocationParams * params)
{
  const guint n = gst_query_get_n_allocation_params (query);
  GstAllocator **allocs = g_newa (GstAllocator *, n + 1);
  GstAllocationParams *ps = g_newa (GstAllocationParams, n + 1);
  for (guint i = 0; i < n; i++)
    gst_query_parse_nth_allocation_param (query, i, &allocs[i], &ps[i]);
  while (gst_query_get_n_allocation_params (query) > 0)
    gst_query_remove_nth_allocation_param (query, 0);
  gst_query_add_allocation_param (query, allocator, params);
  for (guint i = 0; i < n; i++) {
    gst_query_add_allocation_param (query, allocs[i], &ps[i]);
    if (allocs[i])
      gst_object_unref (allocs[i]);
  }
}

/* The same for a pool. */
static void
prepend_allocation_pool (GstQuery * query, GstBufferPool * pool, guint size, guint min,
    guint max)
{
  const guint n = gst_query_get_n_allocation_pools (query);
  GstBufferPool **pools = g_newa (GstBufferPool *, n + 1);
  guint *sz = g_newa (guint, 3 * (n + 1));
  for (guint i = 0; i < n; i++)
    gst_query_parse_nth_allocation_pool (query, i, &pools[i], &sz[3 * i], &sz[3 * i + 1],
        &sz[3 * i + 2]);
  while (gst_query_get_n_allocation_pools (query) > 0)
    gst_query_remove_nth_allocation_pool (query, 0);
  gst_query_add_allocation_pool (query, pool, size, min, max);
  for (guint i = 0; i < n; i++) {
    gst_query_add_allocation_pool (query, pools[i], sz[3 * i], sz[3 * i + 1],
        sz[3 * i + 2]);
    if (pools[i])
      gst_object_unref (pools[i]);
  }
}

/* TRUE when downstream's answer offers memory of its own kind: an allocator that is
 * not plain system memory, or a pool that is not a plain (video) buffer pool — a
 * display sink's zero-copy pool, GL or dmabuf memory. */
static gboolean
downstream_has_own_memory (GstQuery * query)
{
  gboolean own = FALSE;
  for (guint i = 0; i < gst_query_get_n_allocation_params (query) && !own; i++) {
    GstAllocator *a = NULL;
    gst_query_parse_nth_allocation_param (query, i, &a, NULL);
    own = a && g_strcmp0 (a->mem_type, GST_ALLOCATOR_SYSMEM) != 0;
    if (a)
      gst_object_unref (a);
  }
  for (guint i = 0; i < gst_query_get_n_allocation_pools (query) && !own; i++) {
    GstBufferPool *pool = NULL;
    gst_query_parse_nth_allocation_pool (query, i, &pool, NULL, NULL, NULL);
    if (!pool)
      continue;
    const GType t = G_OBJECT_TYPE (pool);
    own = t != GST_TYPE_BUFFER_POOL && t != GST_TYPE_VIDEO_BUFFER_POOL;
    if (!own) {
      GstStructure *config = gst_buffer_pool_get_config (pool);
      GstAllocator *a = NULL;
      if (gst_buffer_pool_config_get_allocator (config, &a, NULL))
        own = a && g_strcmp0 (a->mem_type, GST_ALLOCATOR_SYSMEM) != 0;
      gst_structure_free (config);
    }
    gst_object_unref (pool);
  }
  return own;
}

/* huge-pages=true: proposes upstream a GstVideoBufferPool of frame memory
 * (gstcsmemory.h, 2 MiB pages), first among the pools and allocation params.
 *
 * The element works in place, so GstBaseTransform has no query of its own towards
 * downstream (decide_query is NULL) and its default forwards the query downstream:
 * that answer is kept (its metas, its pools and params after ours, its min-buffers).
 * Unlike GstVideoFilter's default (which copies into its own output buffers, so only
 * its own support counts), GST_VIDEO_META_API_TYPE is not added here: the buffer
 * upstream fills goes downstream unchanged, and only downstream can say it reads
 * strides from the meta; it is there when downstream put it in its answer. */
static gboolean
gst_color_classify_propose_allocation (GstBaseTransform * trans,
    GstQuery * decide_query, GstQuery * query)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (trans);
  /* FALSE when nothing downstream answers (fakesink, appsink) */
  const gboolean ret = GST_BASE_TRANSFORM_CLASS (parent_class)->propose_allocation (trans,
      decide_query, query);

  GST_OBJECT_LOCK (self);
  const gboolean huge = self->huge_pages;
  GST_OBJECT_UNLOCK (self);
  if (!huge || gst_base_transform_is_passthrough (trans))
    return ret;
  if (downstream_has_own_memory (query)) {
    GST_DEBUG_OBJECT (self, "downstream offers memory of its own: its answer is kept");
    return ret;
  }

  GstCaps *caps = NULL;
  GstVideoInfo info;
  gst_query_parse_allocation (query, &caps, NULL);
  if (!caps || !gst_video_info_from_caps (&info, caps)) {
    GST_DEBUG_OBJECT (self, "allocation query without video caps: no pool proposed");
    return ret;
  }

  GstAllocationParams params;
  gst_allocation_params_init (&params);
  params.align = 15;
  if (gst_query_get_n_allocation_params (query) > 0) {
    /* downstream's layout needs (prefix, padding, alignment) still hold */
    GstAllocationParams down;
    gst_query_parse_nth_allocation_param (query, 0, NULL, &down);
    params.align |= down.align;
    params.prefix = down.prefix;
    params.padding = down.padding;
  }
  guint min = 0;
  for (guint i = 0; i < gst_query_get_n_allocation_pools (query); i++) {
    guint m;
    gst_query_parse_nth_allocation_pool (query, i, NULL, NULL, &m, NULL);
    min = MAX (min, m);
  }

  GstAllocator *allocator = gst_cs_frame_allocator_get ();
  GstBufferPool *pool = gst_video_buffer_pool_new ();
  GstStructure *config = gst_buffer_pool_get_config (pool);
  const guint size = (guint) GST_VIDEO_INFO_SIZE (&info);
  gst_buffer_pool_config_set_params (config, caps, size, min, 0);
  gst_buffer_pool_config_set_allocator (config, allocator, &params);
  if (!gst_buffer_pool_set_config (pool, config)) {
    GST_WARNING_OBJECT (self, "frame pool rejected its configuration: none proposed");
    gst_object_unref (pool);
    gst_object_unref (allocator);
    return ret;
  }
  prepend_allocation_pool (query, pool, size, min, 0);
  prepend_allocation_param (query, allocator, &params);
  GST_DEBUG_OBJECT (self, "proposed a %s pool of %u-byte frames (min %u)",
      GST_CS_FRAME_ALLOCATOR_NAME, size, min);
  gst_object_unref (pool);
  gst_object_unref (allocator);
  return TRUE;
}

static GstFlowReturn
gst_color_classify_transform_ip (GstBaseTransform * trans, GstBuffer * buf)
{
  GstVideoFilter *filter = GST_VIDEO_FILTER (trans);
  const gsize need = GST_VIDEO_INFO_SIZE (&filter->in_info);
  const gsize have = gst_buffer_get_size (buf);
  if (filter->negotiated && !gst_buffer_get_video_meta (buf) && have < need) {
    GST_ELEMENT_ERROR (trans, STREAM, FORMAT, ("Buffer too short for its caps"),
        ("%" G_GSIZE_FORMAT " bytes, a %dx%d %s frame needs %" G_GSIZE_FORMAT, have,
            GST_VIDEO_INFO_WIDTH (&filter->in_info),
            GST_VIDEO_INFO_HEIGHT (&filter->in_info),
            GST_VIDEO_INFO_NAME (&filter->in_info), need));
    return GST_FLOW_ERROR;
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->transform_ip (trans, buf);
}

/* ---- class ------------------------------------------------------------------------ */

static void gst_color_classify_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
static void gst_color_classify_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);
static void gst_color_classify_finalize (GObject * object);

static void
gst_color_classify_class_init (GstColorClassifyClass * klass)
{
  GObjectClass *gobject_class = (GObjectClass *) klass;
  GstElementClass *element_class = (GstElementClass *) klass;
  GstBaseTransformClass *trans_class = (GstBaseTransformClass *) klass;
  GstVideoFilterClass *vfilter_class = (GstVideoFilterClass *) klass;

  GST_DEBUG_CATEGORY_INIT (gst_color_classify_debug, "colorclassify", 0,
      "colour-target classification");

  gobject_class->set_property = gst_color_classify_set_property;
  gobject_class->get_property = gst_color_classify_get_property;
  gobject_class->finalize = gst_color_classify_finalize;

  g_object_class_install_property (gobject_class, PROP_MODEL,
      g_param_spec_string ("model", "Model file",
          "Colour model file (colorservo text format) read when the element starts; "
          "with learn=true, the file the learned model is written to",
          DEFAULT_PROP_MODEL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LEARN,
      g_param_spec_boolean ("learn", "Learn",
          "Learn the model from learn-region over learn-frames frames, write it to "
          "'model', then classify with it (reads back false once learned)",
          DEFAULT_PROP_LEARN,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LEARN_REGION,
      g_param_spec_string ("learn-region", "Learn region",
          "Region holding the target while learning, \"x,y,w,h\" in full-frame pixels "
          "(x, y >= 0; w, h > 0); NULL = a centred square of side min(width,height)/4",
          DEFAULT_PROP_LEARN_REGION,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_LEARN_FRAMES,
      g_param_spec_int ("learn-frames", "Learn frames",
          "Frames of the learn region to accumulate before learning (frames with too "
          "few coloured pixels do not count; below 10 frames fewer than the paper's "
          "N_e = 10 illuminant basis functions are kept)", 2, 100000, DEFAULT_PROP_LEARN_FRAMES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_UPDATE,
      g_param_spec_boolean ("update", "Online update",
          "Online model update (paper 2.2.3, eq. 13): new lighting conditions seen "
          "inside the fitted target replace the least used ones",
          DEFAULT_PROP_UPDATE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING |
          GST_PARAM_CONTROLLABLE));
  g_object_class_install_property (gobject_class, PROP_CONSTANCY,
      g_param_spec_boolean ("constancy", "Colour constancy",
          "Follow light the model never saw: the scene's grey-edge illuminant maps "
          "colours back to the learning light (von Kries). For cameras with a fixed "
          "white balance; leave off behind auto white balance",
          DEFAULT_PROP_CONSTANCY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_GROW,
      g_param_spec_boolean ("grow", "Grow the target",
          "Grow the target's outline into its shaded part with a milder decision "
          "before it is fitted (see the element documentation, \"Growth\")",
          DEFAULT_PROP_GROW,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_UPDATE_INTERVAL,
      g_param_spec_uint ("update-interval", "Update interval",
          "Frames between two online update attempts (k)", 1, 10000,
          DEFAULT_PROP_UPDATE_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_UPDATE_NOVELTY,
      g_param_spec_double ("update-novelty", "Update novelty",
          "Online update: least Mahalanobis distance² of a patch's nominal colour from "
          "every known condition (covariances of both summed) for it to become a new "
          "condition. Must stay below the distance at which the target is lost (about "
          "5-7 with the default classifier), or the update never fires", 0.1, 100.0,
          DEFAULT_PROP_UPDATE_NOVELTY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_THRESHOLD,
      g_param_spec_double ("threshold", "Threshold",
          "Decision threshold on the posterior p(target|h,x): pixels at or above it "
          "are target", 0.0, 1.0, DEFAULT_PROP_THRESHOLD,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING |
          GST_PARAM_CONTROLLABLE));
  g_object_class_install_property (gobject_class, PROP_DISPLAY,
      g_param_spec_enum ("display", "Display", "What the output video shows",
          GST_TYPE_COLOR_CLASSIFY_DISPLAY, DEFAULT_PROP_DISPLAY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_MESSAGE_INTERVAL,
      g_param_spec_uint ("message-interval", "Message interval",
          "Frames between two \"colorclassify\" element messages (0 = no messages)",
          0, G_MAXUINT, DEFAULT_PROP_MESSAGE_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_FIT,
      g_param_spec_enum ("fit", "Fit",
          "Shape fit giving the target centre and radius",
          GST_TYPE_COLOR_CLASSIFY_FIT, DEFAULT_PROP_FIT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_METHOD,
      g_param_spec_enum ("method", "Method",
          "Pixel classifier: the paper's Bayesian MAP (bayes), or the gray-world + fixed "
          "HSV threshold baseline (gray-world; tuned once on the first frame where the "
          "Bayes classifier finds the target, for comparisons as in the paper's Fig. 17)",
          GST_TYPE_COLOR_CLASSIFY_METHOD, DEFAULT_PROP_METHOD,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MIN_AREA,
      g_param_spec_int ("min-area", "Minimum area",
          "Smallest target component, pixels (after morphology)", 1, G_MAXINT,
          DEFAULT_PROP_MIN_AREA,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING |
          GST_PARAM_CONTROLLABLE));
  g_object_class_install_property (gobject_class, PROP_MORPHOLOGY_RADIUS,
      g_param_spec_int ("morphology-radius", "Morphology radius",
          "Radius in pixels of the disc used to open (erode, dilate) and close "
          "(dilate, erode) the target mask; 0 = no morphology", 0, 32,
          DEFAULT_PROP_MORPHOLOGY_RADIUS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
  g_object_class_install_property (gobject_class, PROP_NOISE_SIGMA,
      g_param_spec_double ("noise-sigma", "Sensor noise sigma",
          "Camera noise sigma per channel in 8-bit codes at mid-grey, propagated into "
          "each colour's likelihood (classify.h, growing toward black with "
          "noise-exponent); -1 = the model's (colorservo-learn measures or calibrates "
          "it), else 2.4; 0 = none. Read when the classifier is built", -1.0, 64.0,
          DEFAULT_PROP_NOISE_SIGMA,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_NOISE_EXPONENT,
      g_param_spec_double ("noise-exponent", "Sensor noise exponent",
          "How fast the noise grows toward dark codes: sigma(x) = noise-sigma * "
          "(x/128)^-noise-exponent (noise constant in linear light behind gamma 2.2: "
          "1.2; pure shot noise: about 0); -1 = the model's (colorservo-learn measures "
          "it), else 0.7, the simulator's. Read when the classifier is built", -1.0, 2.0,
          DEFAULT_PROP_NOISE_EXPONENT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_HUGE_PAGES,
      g_param_spec_boolean ("huge-pages", "Huge pages",
          "Propose upstream a buffer pool whose frames are on 2 MiB transparent huge "
          "pages (allocator \"" GST_CS_FRAME_ALLOCATOR_NAME "\"; frames of 1 MiB and "
          "more, e.g. 640x480 RGBx). A search window (windowcrop mode=mark) makes the "
          "classifier visit ~200 short rows, each on another 4 KiB page: on huge pages "
          "that windowed pass is 9-15 % faster when cold (TLB misses), the full frame "
          "is not. Only helps when upstream allocates from the proposed pool "
          "(videotestsrc, videoconvert, most decoders do; v4l2src with its own mmap "
          "buffers does not). The pool is proposed ahead of downstream's plain pools; "
          "when downstream offers memory of its own kind (a display sink's zero-copy "
          "pool, GL, dmabuf) that answer is kept as it is. false: the "
          "allocation query is answered as by any in-place filter (downstream's answer "
          "only) and the frames come from upstream's or downstream's plain pool",
          DEFAULT_PROP_HUGE_PAGES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));

  gst_element_class_set_static_metadata (element_class,
      "Colour target classifier", "Filter/Analyzer/Video",
      "Finds a coloured target under varying light (Bayesian pixel classification, "
      "ellipse/circle fit) and attaches it as a \"target\" ROI meta. Messages, metas: "
      CS_DOCDIR "/messages.md, metas.md",
      "colorservo developers");
  gst_element_class_add_static_pad_template (element_class,
      &gst_color_classify_sink_template);
  gst_element_class_add_static_pad_template (element_class,
      &gst_color_classify_src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_color_classify_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_color_classify_stop);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_color_classify_sink_event);
  trans_class->src_event = GST_DEBUG_FUNCPTR (gst_color_classify_src_event);
  trans_class->propose_allocation =
      GST_DEBUG_FUNCPTR (gst_color_classify_propose_allocation);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_color_classify_transform_ip);
  vfilter_class->set_info = GST_DEBUG_FUNCPTR (gst_color_classify_set_info);
  vfilter_class->transform_frame_ip =
      GST_DEBUG_FUNCPTR (gst_color_classify_transform_frame_ip);

  gst_type_mark_as_plugin_api (GST_TYPE_COLOR_CLASSIFY_DISPLAY, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_COLOR_CLASSIFY_FIT, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_COLOR_CLASSIFY_METHOD, 0);
}

static void
gst_color_classify_init (GstColorClassify * self)
{
  self->model_path = g_strdup (DEFAULT_PROP_MODEL);
  self->learn = DEFAULT_PROP_LEARN;
  self->learn_region.width = self->learn_region.height = 0;
  self->learn_frames = DEFAULT_PROP_LEARN_FRAMES;
  self->update = DEFAULT_PROP_UPDATE;
  self->update_interval = DEFAULT_PROP_UPDATE_INTERVAL;
  self->update_novelty = DEFAULT_PROP_UPDATE_NOVELTY;
  self->threshold = DEFAULT_PROP_THRESHOLD;
  self->display = DEFAULT_PROP_DISPLAY;
  self->message_interval = DEFAULT_PROP_MESSAGE_INTERVAL;
  self->fit = DEFAULT_PROP_FIT;
  self->method = DEFAULT_PROP_METHOD;
  self->min_area = DEFAULT_PROP_MIN_AREA;
  self->morphology_radius = DEFAULT_PROP_MORPHOLOGY_RADIUS;
  self->noise_sigma = DEFAULT_PROP_NOISE_SIGMA;
  self->grow = DEFAULT_PROP_GROW;
  self->noise_exponent = DEFAULT_PROP_NOISE_EXPONENT;
  self->huge_pages = DEFAULT_PROP_HUGE_PAGES;
  self->last = cs_target_lost ();
  /* in place, never passthrough: the meta is added to every buffer */
  gst_base_transform_set_in_place (GST_BASE_TRANSFORM (self), TRUE);
}

static void
gst_color_classify_finalize (GObject * object)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (object);
  g_free (self->learn_region_bad);
  g_free (self->model_path);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_color_classify_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MODEL:
      g_free (self->model_path);
      self->model_path = g_value_dup_string (value);
      break;
    case PROP_LEARN:
      self->learn = g_value_get_boolean (value);
      break;
    case PROP_LEARN_REGION:{
      const gchar *s = g_value_get_string (value);
      cs_rect r;
      g_clear_pointer (&self->learn_region_bad, g_free);
      if (!s || !*s) {
        self->learn_region.width = self->learn_region.height = 0;
      } else if (parse_region (s, &r)) {
        self->learn_region = r;
      } else {
        /* refused, the previous region kept; said when learning starts (an error
         * when there is no previous region: never a silent default square) */
        self->learn_region_bad = g_strdup (s);
      }
      break;
    }
    case PROP_LEARN_FRAMES:
      self->learn_frames = g_value_get_int (value);
      break;
    case PROP_UPDATE:
      self->update = g_value_get_boolean (value);
      break;
    case PROP_GROW:
      self->grow = g_value_get_boolean (value);
      break;
    case PROP_CONSTANCY:
      self->constancy = g_value_get_boolean (value);
      break;
    case PROP_UPDATE_INTERVAL:
      self->update_interval = g_value_get_uint (value);
      break;
    case PROP_UPDATE_NOVELTY:
      self->update_novelty = g_value_get_double (value);
      break;
    case PROP_THRESHOLD:
      self->threshold = g_value_get_double (value);
      break;
    case PROP_NOISE_SIGMA:   /* any negative value: the model's */
      self->noise_sigma = g_value_get_double (value) < 0 ? CS_CLASSIFY_NOISE_FROM_MODEL
          : g_value_get_double (value);
      break;
    case PROP_NOISE_EXPONENT:   /* any negative value: the model's */
      self->noise_exponent = g_value_get_double (value) < 0 ? CS_CLASSIFY_NOISE_FROM_MODEL
          : g_value_get_double (value);
      break;
    case PROP_HUGE_PAGES:
      self->huge_pages = g_value_get_boolean (value);
      break;
    case PROP_DISPLAY:
      self->display = g_value_get_enum (value);
      break;
    case PROP_MESSAGE_INTERVAL:
      self->message_interval = g_value_get_uint (value);
      break;
    case PROP_FIT:
      self->fit = g_value_get_enum (value);
      self->tuning_changed = TRUE;
      break;
    case PROP_METHOD:
      self->method = g_value_get_enum (value);
      break;
    case PROP_MIN_AREA:
      self->min_area = g_value_get_int (value);
      self->tuning_changed = TRUE;
      break;
    case PROP_MORPHOLOGY_RADIUS:
      self->morphology_radius = g_value_get_int (value);
      self->tuning_changed = TRUE;
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_color_classify_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstColorClassify *self = GST_COLOR_CLASSIFY (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_MODEL:
      g_value_set_string (value, self->model_path);
      break;
    case PROP_LEARN:
      g_value_set_boolean (value, self->learn);
      break;
    case PROP_LEARN_REGION:
      if (self->learn_region.width > 0)
        g_value_take_string (value, g_strdup_printf ("%d,%d,%d,%d",
                self->learn_region.x, self->learn_region.y, self->learn_region.width,
                self->learn_region.height));
      else
        g_value_set_string (value, NULL);
      break;
    case PROP_LEARN_FRAMES:
      g_value_set_int (value, self->learn_frames);
      break;
    case PROP_UPDATE:
      g_value_set_boolean (value, self->update);
      break;
    case PROP_GROW:
      g_value_set_boolean (value, self->grow);
      break;
    case PROP_CONSTANCY:
      g_value_set_boolean (value, self->constancy);
      break;
    case PROP_UPDATE_INTERVAL:
      g_value_set_uint (value, self->update_interval);
      break;
    case PROP_UPDATE_NOVELTY:
      g_value_set_double (value, self->update_novelty);
      break;
    case PROP_THRESHOLD:
      g_value_set_double (value, self->threshold);
      break;
    case PROP_NOISE_SIGMA:
      g_value_set_double (value, self->noise_sigma);
      break;
    case PROP_NOISE_EXPONENT:
      g_value_set_double (value, self->noise_exponent);
      break;
    case PROP_HUGE_PAGES:
      g_value_set_boolean (value, self->huge_pages);
      break;
    case PROP_DISPLAY:
      g_value_set_enum (value, self->display);
      break;
    case PROP_MESSAGE_INTERVAL:
      g_value_set_uint (value, self->message_interval);
      break;
    case PROP_FIT:
      g_value_set_enum (value, self->fit);
      break;
    case PROP_METHOD:
      g_value_set_enum (value, self->method);
      break;
    case PROP_MIN_AREA:
      g_value_set_int (value, self->min_area);
      break;
    case PROP_MORPHOLOGY_RADIUS:
      g_value_set_int (value, self->morphology_radius);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}
