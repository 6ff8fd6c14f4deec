/* colorservo — pantiltsimsrc: a simulated pan-tilt camera (scene renderer + head
 * served on a loopback port speaking a real pan-tilt protocol). */
#ifndef __GST_PAN_TILT_SIM_SRC_H__
#define __GST_PAN_TILT_SIM_SRC_H__

#include <stdio.h>
#include <gst/gst.h>
#include <gst/base/gstpushsrc.h>
#include <gst/video/video.h>

#include "colorservo/head.h"
#include "colorservo/ptzserver.h"
#include "colorservo/scene.h"

G_BEGIN_DECLS

/* Ground truth attached to every buffer: a GstVideoRegionOfInterestMeta of this type
 * whose param structure has this name (fields: see the SECTION block). */
#define GST_PAN_TILT_SIM_SRC_ROI_TYPE "ground-truth"
#define GST_PAN_TILT_SIM_SRC_GT_PARAMS "colorservo/ground-truth"
#define GST_PAN_TILT_SIM_SRC_MSG_LISTENING "pantiltsimsrc-listening"

#define GST_TYPE_PAN_TILT_SIM_SRC (gst_pan_tilt_sim_src_get_type ())
G_DECLARE_FINAL_TYPE (GstPanTiltSimSrc, gst_pan_tilt_sim_src, GST, PAN_TILT_SIM_SRC,
    GstPushSrc)

#define GST_TYPE_PAN_TILT_SIM_SRC_SCENARIO (gst_pan_tilt_sim_src_scenario_get_type ())
GType gst_pan_tilt_sim_src_scenario_get_type (void);
#define GST_TYPE_PAN_TILT_SIM_SRC_LIGHTING (gst_pan_tilt_sim_src_lighting_get_type ())
GType gst_pan_tilt_sim_src_lighting_get_type (void);
#define GST_TYPE_PAN_TILT_SIM_SRC_PROTOCOL (gst_pan_tilt_sim_src_protocol_get_type ())
GType gst_pan_tilt_sim_src_protocol_get_type (void);

/* protocol property: CS_PTZ_* values, plus "none" (no server, the head stays put). */
#define GST_PAN_TILT_SIM_SRC_PROTOCOL_NONE (-1)

struct _GstPanTiltSimSrc {
  GstPushSrc parent;

  /* properties (GST_OBJECT_LOCK) */
  gint width, height;
  gint fps_n, fps_d;
  guint64 seed;
  cs_trajectory scenario;
  cs_lighting lighting;
  gdouble event_time;
  gdouble target_diameter;
  gdouble hfov;
  gchar *target_reflectance;
  gchar *lamp, *ambient;
  gdouble off_duration;
  gdouble off_ambient;          /* ambient factor while the lamp is off */
  gchar *window;                /* illuminant of the window's daylight beam */
  gdouble window_intensity;     /* 0 = no window */
  gint distractors;
  gdouble noise;
  gdouble head_max_rate, head_latency;
  gchar *head_model;            /* cs_head_config_parse spec, applied last */
  gint protocol;
  gint address;
  gint port;
  gint bound_port;
  gchar *gt_path;
  gboolean gt_special;          /* ground-truth may be a device, FIFO or symlink */
  gboolean scene_dirty;        /* a scene property changed: rebuild before next frame */

  /* streaming state */
  GstVideoInfo info;
  cs_pixfmt pixfmt;
  cs_scene *scene;
  cs_head *head;
  cs_ptz_server *server;
  cs_ptz_serve *serve;
  struct cs_rowfile *gt_file;  /* one write per row (colorservo/rowfile.h) */
  gchar *gt_open_path;
  guint64 n_frames;
  GstClockTime start_offset;   /* running time of frame 0 (live), 0 otherwise */
  gboolean have_start;
  GstClockID clock_id;
  gboolean unlocking;
};

GST_ELEMENT_REGISTER_DECLARE (pantiltsimsrc);

G_END_DECLS
#endif /* __GST_PAN_TILT_SIM_SRC_H__ */
