/* colorservo — pantiltsink: writes pan-tilt commands to a real head. */
#ifndef __GST_PAN_TILT_SINK_H__
#define __GST_PAN_TILT_SINK_H__

#include <gst/gst.h>
#include <gst/base/gstbasesink.h>

#include "colorservo/link.h"
#include "colorservo/ptcmd.h"
#include "colorservo/ptguard.h"
#include "colorservo/ptz.h"

G_BEGIN_DECLS

#define GST_TYPE_PAN_TILT_SINK (gst_pan_tilt_sink_get_type ())
G_DECLARE_FINAL_TYPE (GstPanTiltSink, gst_pan_tilt_sink, GST, PAN_TILT_SINK, GstBaseSink)

#define GST_TYPE_PAN_TILT_SINK_PROTOCOL (gst_pan_tilt_sink_protocol_get_type ())
GType gst_pan_tilt_sink_protocol_get_type (void);
#define GST_TYPE_PAN_TILT_SINK_VISCA_MODEL (gst_pan_tilt_sink_visca_model_get_type ())
GType gst_pan_tilt_sink_visca_model_get_type (void);

/* Writer-thread motion state (see the SECTION block of gstpantiltsink.c). */
typedef enum {
  GST_PAN_TILT_SINK_IDLE = 0,  /* setpoint holds */
  GST_PAN_TILT_SINK_SLEW,      /* setpoint slews to a target at ≤ the rate limits */
  GST_PAN_TILT_SINK_VELOCITY,  /* setpoint integrates a velocity, clamped to the limits */
} GstPanTiltSinkMotion;

struct _GstPanTiltSink {
  GstBaseSink parent;

  /* properties (GST_OBJECT_LOCK) */
  gchar *device;
  cs_ptz_protocol protocol;
  gint address;
  gint baud;
  cs_visca_model visca_model;
  gchar *onvif_profile;
  gdouble onvif_pan_range, onvif_tilt_range;
  gdouble pan_min, pan_max, tilt_min, tilt_max;
  gdouble max_pan_rate, max_tilt_rate;
  gdouble head_max_rate;
  gdouble query_rate, update_rate;
  gint timeout_ms, reconnect_max_ms, reply_timeout_ms;
  gboolean fault_is_error;

  /* streaming thread: line reassembly */
  GByteArray *line;
  gboolean line_overflow;
  guint64 n_bad_lines;
  guint64 n_clamped;
  GstClockTime last_clamp_msg;

  /* shared with the writer thread (lock) */
  GMutex lock;
  GCond cond;
  GThread *thread;
  gboolean quit, flushing;
  gboolean have_cmd;
  gboolean busy;               /* writer: a target is still being approached */
  cs_ptcmd_mode last_mode;     /* mode of the last command received */
  cs_ptcmd cmd;
  gint64 cmd_time_us;          /* g_get_monotonic_time () when it arrived */
  cs_link *link;               /* replaced by the writer only, under lock */
  guint64 n_commands, n_overwritten, n_writes, n_reconnects, n_stale;

  /* writer thread only */
  cs_link_config link_cfg;
  cs_ptz_config ptz_cfg;
  cs_ptz_client *client;
  cs_ptguard *guard;           /* every request on the wire passes it (soft limits) */
  GstPanTiltSinkMotion motion;
  gboolean have_sp, have_pose;
  gdouble sp_pan, sp_tilt, tgt_pan, tgt_tilt, rate_pan, rate_tilt;
  gdouble pose_pan, pose_tilt;
  gint64 pose_time_us;
  guint32 pose_seq;
  gint64 last_update_us, next_query_us;
  gint64 await_pose_until_us;  /* after (re)connecting: hold setpoints until the head
                                * reports where it is (0 = not waiting) */
  gboolean warned_direct;
  guint n_head_errors;         /* error replies already logged */
  gboolean warned_unanswered;  /* "the head does not answer its queries" logged */
  gboolean resend;             /* a setpoint was dropped as stale: send the next one */
  gboolean backlogged;         /* in a stale episode (the head is not reading) */
};

GST_ELEMENT_REGISTER_DECLARE (pantiltsink);

G_END_DECLS
#endif /* __GST_PAN_TILT_SINK_H__ */
