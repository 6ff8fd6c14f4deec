/* colorservo — what the elements of the plugin say to each other.
 *
 * Downstream, with each buffer (GstVideoRegionOfInterestMeta):
 *  - roi_type "target" (colorclassify): rect = bounding box of the target, full-frame;
 *    param structure "colorservo/target" with fields
 *      cx, cy (gdouble, px)       centre of the fitted ellipse
 *      major, minor (gdouble, px) ellipse semi-axes; angle (gdouble, deg)
 *      radius (gdouble, px)       fitted circle radius
 *      area (gdouble, px²)        pixels of the target component
 *      sigma-x, sigma-y (gdouble, px) spread of the component
 *      p-o (gdouble)              target prior p(o) used for the frame
 *      confidence (gdouble, 0..1)
 *      lighting (gint)            most likely lighting condition, −1 unknown
 *      lost (gboolean)            TRUE: no target in this frame (rect is 0×0)
 *    id GST_CS_ROI_ID_TARGET.
 *  - roi_type "search-window" (windowcrop): rect = the window processed, full-frame;
 *    id GST_CS_ROI_ID_WINDOW;
 *    param structure "colorservo/window" with fields
 *      offset-x, offset-y (gint)  where the buffer's (0,0) lies in the full frame
 *                                 (0,0 in mark mode, the crop origin in crop mode)
 *      full-width, full-height (gint)  size of the full frame
 *      fallback (gboolean)        TRUE: the window is the full frame (target lost)
 *  - roi_type "ground-truth" (pantiltsimsrc): id GST_CS_ROI_ID_GROUND_TRUTH, param
 *    structure "colorservo/ground-truth" (fields: see gstpantiltsimsrc.c).
 *
 * The ids are distinct so that an application reaches each ROI with
 * gst_buffer_get_video_region_of_interest_meta_id() (from Python/GI:
 * GstVideo.buffer_get_video_region_of_interest_meta_id(buf, 0x43530001)).
 * These ROI metas are of the GstVideoRegionOfInterestMeta API (every ROI consumer
 * sees them) with a colorservo implementation whose transform keeps the params:
 *  - copy: rect, id, parent_id and every param structure are copied;
 *  - scale (videoscale, videoconvertscale; sx = out width / in width, sy likewise):
 *    rect as GStreamer scales it (x·sx, y·sy, w·sx, h·sy, truncated), and in our
 *    param structures every length: cx, cy, sigma-x, offset-x, full-width… by sx
 *    (y-ones by sy), radius by √(sx·sy), area and pixels by sx·sy, and the ellipse
 *    exactly: its shape matrix M = R(angle) diag(major², minor²) R(angle)ᵀ becomes
 *    S M S with S = diag(sx, sy), whose eigen-decomposition gives major, minor, angle.
 * videocrop drops them (1.22 drops every size-tagged meta; the matrix transform of later
 * versions is not implemented here, so they are dropped there too); for that the
 * target is also carried by the custom meta "colorservo-target" (GstCustomMeta, no
 * tags, so every element copies it): its structure holds the "colorservo/target"
 * fields plus x, y, w, h (the rect) and frame-width, frame-height (the size of the
 * frame these coordinates refer to, 0 unknown); it is never rescaled or translated.
 * From Python: buf.get_custom_meta("colorservo-target").get_structure().
 *
 * Upstream, as GST_EVENT_CUSTOM_UPSTREAM with a named structure:
 *  - "colorservo/window-feedback" (targetservo → windowcrop, colorclassify):
 *      lost (gboolean), cx, cy, sigma-x, sigma-y, radius (gdouble, px, full-frame),
 *      shift-x, shift-y (gdouble, px): the image motion of the static scene that the
 *      camera command just sent is expected to cause, 0 for a static camera. Sign:
 *      a pan to the right moves the scene LEFT, so shift-x < 0; a tilt up moves it
 *      down (image y grows downwards), so shift-y > 0. The paper's camera control
 *      signal of eq. 49 is x_co = −shift-x, so its input u = x̄ − x_co = x̄ + shift-x.
 *      pts (guint64, GstClockTime of the frame)
 *  - "colorservo/head-pose" (pantiltsink → targetservo, on its control pad):
 *      pan, tilt (gdouble, deg), pan-rate, tilt-rate (gdouble, deg/s),
 *      running-time (guint64, when the pose was read, GST_CLOCK_TIME_NONE unknown)
 */
#ifndef __GST_CS_META_H__
#define __GST_CS_META_H__

#include <gst/gst.h>
#include <gst/video/video.h>
#include "colorservo/target.h"

G_BEGIN_DECLS

#define GST_CS_ROI_TARGET "target"
#define GST_CS_ROI_GROUND_TRUTH "ground-truth"
#define GST_CS_ROI_ID_TARGET 0x43530001       /* "CS" 1 */
#define GST_CS_ROI_ID_WINDOW 0x43530002
#define GST_CS_ROI_ID_GROUND_TRUTH 0x43530003
#define GST_CS_TARGET_CUSTOM_META "colorservo-target"
#define GST_CS_GROUND_TRUTH_PARAMS "colorservo/ground-truth"
#define GST_CS_ROI_WINDOW "search-window"
#define GST_CS_TARGET_PARAMS "colorservo/target"
#define GST_CS_WINDOW_PARAMS "colorservo/window"
#define GST_CS_EVENT_WINDOW_FEEDBACK "colorservo/window-feedback"
#define GST_CS_EVENT_HEAD_POSE "colorservo/head-pose"
#define GST_CS_PAN_TILT_CAPS "application/x-pan-tilt, format=(string)ptc1"

/* A colorservo ROI meta (the transform above) of roi_type `type` and id `id` on buf,
 * taking ownership of `params` (NULL: none). NULL if buf is not writable. */
GstVideoRegionOfInterestMeta *gst_cs_buffer_add_roi (GstBuffer *buf, const gchar *type,
    gint id, guint x, guint y, guint w, guint h, GstStructure *params);
/* The GstMetaInfo of that implementation (API GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE). */
const GstMetaInfo *gst_cs_roi_meta_get_info (void);
/* Scales a copy of one of our param structures by (sx, sy) as described above;
 * structures of other names are copied unchanged. */
GstStructure *gst_cs_roi_params_scale (const GstStructure *s, gdouble sx, gdouble sy);

/* Target meta: attach / read (FALSE when the buffer carries none). The ROI and the
 * "colorservo-target" custom meta; frame_w × frame_h is the full frame the target's
 * coordinates refer to (0 × 0 unknown). */
GstVideoRegionOfInterestMeta *gst_cs_buffer_add_target_meta (GstBuffer *buf,
    const cs_target *t);
GstVideoRegionOfInterestMeta *gst_cs_buffer_add_target_meta_full (GstBuffer *buf,
    const cs_target *t, gint frame_w, gint frame_h);
gboolean gst_cs_buffer_get_target (GstBuffer *buf, cs_target *t);

/* Search-window meta. */
typedef struct {
  cs_rect rect;            /* full-frame window */
  gint offset_x, offset_y; /* buffer origin in the full frame */
  gint full_width, full_height;
  gboolean fallback;
} GstCsWindow;

GstVideoRegionOfInterestMeta *gst_cs_buffer_add_window_meta (GstBuffer *buf,
    const GstCsWindow *w);
gboolean gst_cs_buffer_get_window (GstBuffer *buf, GstCsWindow *w);

/* Window feedback event. */
typedef struct {
  gboolean lost;
  gdouble cx, cy, sigma_x, sigma_y, radius;
  gdouble shift_x, shift_y;
  GstClockTime pts;
} GstCsWindowFeedback;

GstEvent *gst_cs_window_feedback_event_new (const GstCsWindowFeedback *fb);
gboolean gst_cs_window_feedback_event_parse (GstEvent *event, GstCsWindowFeedback *fb);

/* Head pose event. */
typedef struct {
  gdouble pan, tilt, pan_rate, tilt_rate;
  GstClockTime running_time;
} GstCsHeadPose;

GstEvent *gst_cs_head_pose_event_new (const GstCsHeadPose *pose);
gboolean gst_cs_head_pose_event_parse (GstEvent *event, GstCsHeadPose *pose);

G_END_DECLS
#endif
