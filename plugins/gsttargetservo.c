/* colorservo — targetservo: two-phase pan-tilt visual servo and target localisation.
 *
 * This library is free software; you can redistribute it and/or modify it under the
 * terms of the GNU Library General Public License as published by the Free Software
 * Foundation; either version 2.1 of the License, or (at your option) any later version.
 */
/**
 * SECTION:element-targetservo
 * @title: targetservo
 *
 * Keeps a target centred with a pan-tilt head and estimates its 3D position, as in
 * "Color-based visual servoing under varying illumination conditions", section 3.
 * It reads the "target" ROI meta that colorclassify attaches to each buffer
 * (gstcsmeta.h), turns the target centre into the angles α, β off the optical axis
 * (eq. 16–17, from the camera intrinsics) and runs, per axis, the two-phase servo of
 * libcolorservo (servo.h): a PI regulator while the plant is identified online with
 * an NLMS filter (eq. 23–34), then, once the identification has converged, a Kalman
 * current observer (eq. 35–36) with pole-placement state feedback (eq. 37–45) plus a
 * feed-forward of the estimated target rate. It falls back to the PI when the model
 * diverges or the target has been lost for long. The target's azimuth, elevation
 * and distance (f·D/(2r), low-pass filtered, section 3.6) are estimated every frame.
 *
 * Video passes through untouched (in place, no copy, metas kept).
 *
 * ## The control pad
 *
 * An always source pad "control" carries `application/x-pan-tilt, format=ptc1`: one
 * command line (colorservo/ptcmd.h, `PTC1 seq=… t=… mode=… …`) per video frame, with
 * the frame's PTS and duration, to link to pantiltsink (or a filesink to record, a
 * filesrc to replay). When it is not linked, commands are dropped silently. The pad
 * has its own streaming thread fed by a short queue (64 commands, the oldest dropped
 * when full: the latest command wins), so a sink prerolling on the command branch
 * never blocks the video (no queue element needed after the pad). With
 * #GstTargetServo:command=vel (default: the simulated head and Pelco-style heads
 * take speed commands) the line is `mode=vel` with pan_rate/tilt_rate in deg/s (pan
 * and tilt carry the integrated setpoint for information); with command=abs it is
 * `mode=abs` with the setpoint in degrees and the rate limits as pan_rate/tilt_rate.
 * A lost target gives rate 0 (vel) or an unchanged setpoint (abs) after coasting, and
 * is held so once declared lost (see "targetservo-lost" below).
 * In #GstTargetServo:mode=static nothing is sent on the control pad.
 *
 * The "colorservo/head-pose" events arriving upstream on the control pad (pantiltsink
 * reports the head's position) feed, per axis, a pose estimate (libcolorservo pose.h)
 * stamped with their arrival time, together with the commands sent: the pose at the
 * frame's capture is the newest report moved on by a robust rate fit of the reports
 * of the last 0.5 s, never further than the commands of that time could have moved
 * the head and never faster than max-pan-rate / max-tilt-rate; a report older than
 * 0.5 s is no estimate. Without reports (or none in the last 0.5 s) the pose is the
 * integrated command. A frame's capture is when it came, less its age by its PTS
 * (at most 0.5 s) when upstream is live; a non-live source (fdsrc or appsrc carrying
 * a camera's stream) stamps frames from its first one, not at capture, so its frames
 * are taken as captured when they come (make appsrc is-live=true with capture times
 * as PTS when they are late). The servo takes the estimate whenever there is one, and
 * enters phase 2 only while about every frame brings a fresh report (libcolorservo
 * servo.h phase2_min_fresh: two thirds of the frames of the last second; e.g.
 * pantiltsink query-rate=30 at up to 30 fps): with sparser reports it stays on the
 * PI, which measured better than a state feedback identified on an extrapolated pose
 * (servo.h require_pose).
 *
 * ## Window feedback
 *
 * Every frame a "colorservo/window-feedback" event goes upstream on the video sink
 * pad (to windowcrop and colorclassify): lost, cx, cy, sigma-x, sigma-y, radius of
 * the target (px, full frame) and shift-x, shift-y = the image motion the command
 * just sent will cause over the next frame, px (0 in static mode).
 *
 * ## Element messages
 *
 * Every #GstTargetServo:message-interval frames (0: never) an element message
 * "targetservo" is posted with the fields:
 *
 * * `timestamp` (#guint64): buffer PTS, ns or GST_CLOCK_TIME_NONE
 * * `stream-time` (#guint64): stream time of the buffer, ns
 * * `running-time` (#guint64): running time of the buffer, ns
 * * `duration` (#guint64): buffer duration, ns or GST_CLOCK_TIME_NONE
 * * `frame` (#guint64): frames processed since start
 * * `lost` (#gboolean): no target in this frame (alpha/beta are then the last ones)
 * * `phase` (#gint): 1 = PI + identification, 2 = state feedback (both axes in phase
 *   2), 0 = static mode
 * * `pan-phase`, `tilt-phase` (#gint): per-axis phase (1 or 2; 0 static)
 * * `alpha`, `beta` (#gdouble): target angles off the optical axis, degrees (eq. 16–17)
 * * `pan`, `tilt` (#gdouble): head pose used, degrees (feedback or integrated command)
 * * `pose-feedback` (#gboolean): TRUE when the pose comes from head-pose events
 * * `servo-feedback` (#gboolean): TRUE when the servo uses them too (a pose estimate
 *   once per frame)
 * * `pan-cmd`, `tilt-cmd` (#gdouble): command sent: deg/s (vel) or deg (abs)
 * * `pan-rate`, `tilt-rate` (#gdouble): commanded rates, deg/s
 * * `pan-a1`, `pan-a0`, `pan-c1`, `pan-c0`, `tilt-a1`, … (#gdouble): identified ARX
 *   parameters of each axis, y(k) = −a1·y(k−1) − a0·y(k−2) + c1·u(k−1) + c0·u(k−2)
 * * `pan-k1`, `pan-k2`, `tilt-k1`, `tilt-k2` (#gdouble): state-feedback gains (eq. 45)
 * * `pan-target-rate`, `tilt-target-rate` (#gdouble): estimated target rates, deg/s
 * * `pan-fallbacks`, `tilt-fallbacks` (#gint): state-feedback → PI fall-backs so far
 * * `pan-fallback`, `tilt-fallback` (#gchararray): reason of the latest one: none, lost,
 *   pose, model, implausible (identified gain not that of the head), runaway (error
 *   growing under a clamped or wrong-way command); see libcolorservo servo.h
 * * `azimuth`, `elevation` (#gdouble): target direction, degrees (world frame)
 * * `distance` (#gdouble): filtered camera–target distance, m (0 until known)
 * * `x`, `y`, `z` (#gdouble): target position, m (x right, y up, z forward at pan =
 *   tilt = 0)
 *
 * Loop faults are posted whatever message-interval is:
 *
 * * "targetservo-limit-cycle", when an axis' limit-cycle guard (libcolorservo servo.h
 *   "Limit-cycle guard": the rate command swinging from side to side) rises a level:
 *   `timestamp`, `running-time`, `frame` (#guint64), `axis` (#gchararray, pan or
 *   tilt), `level` (#gint, 1..3: from 1 the Smith compensation is off), `events`
 *   (#gint, limit cycles so far), `pi-scale` (#gdouble, the PI gain scale now).
 *
 * * "targetservo-lost", once, when the target has been missing for
 *   #GstTargetServo:lost-frames consecutive frames: `timestamp`, `running-time`
 *   (#guint64, ns, of that frame), `frame` (#guint64), `lost-frames` (#guint64, the
 *   frames missing so far), `alpha`, `beta` (#gdouble, where it was last seen, deg),
 *   `pan`, `tilt` (#gdouble, head pose, deg). From then on the head is held: the
 *   command is rate 0 (command=vel) or the setpoint of that moment (command=abs)
 *   until the target is back. (Before that, the servo itself sends rate 0 in phase 1,
 *   and in phase 2 coasts on the target-rate feed-forward for 5 frames, then rate 0.)
 * * "targetservo-reacquired", on the first frame with the target after a
 *   "targetservo-lost": `timestamp`, `running-time`, `frame` (#guint64), `gap-frames`
 *   (#guint64, frames the target was missing), `gap` (#guint64, ns from the first
 *   missing frame to this one, by PTS; GST_CLOCK_TIME_NONE without PTS), `alpha`,
 *   `beta`, `pan`, `tilt` (#gdouble, deg).
 *
 * ## Telemetry
 *
 * With #GstTargetServo:telemetry=PATH a CSV file is written: a header row, then one
 * row per frame: pts (s), target_x, target_y, radius (px), alpha, beta, pan, tilt
 * (deg), pan_cmd, tilt_cmd (deg/s or deg), command (vel/abs/none), phase,
 * azimuth, elevation (deg), distance, x, y, z (m), lost (0/1), pan_phase, tilt_phase
 * (per-axis phase: 1 = PI + identification, 2 = state feedback, 0 = static; `phase`
 * is the lower of the two), then per axis (pan, tilt) pan_delay, tilt_delay (loop delay
 * in use, frames; colorservo/servo.h "Loop delay"), pan_delay_conf, tilt_delay_conf
 * (the estimate's confidence, 0–1), pan_pi_scale, tilt_pi_scale (phase-1 PI gain
 * scale s: kp·s, ki·s²), pan_fallbacks, tilt_fallbacks (phase 2 → 1 fall-backs so
 * far), pan_ramp_gain, tilt_ramp_gain (the model's ramp gain of the plausibility check;
 * 0 while undefined), pan_model_delay, tilt_model_delay (d_m, frames: the dead time
 * of the identified model, colorservo/servo.h "Delay-aware phase 2"; 1 = the paper's
 * one-frame model; 0 in static mode). Readers go by column name: new columns are appended.
 * Each row goes to the file in one write as its frame is done, so a killed pipeline
 * leaves whole rows only. The path must be a regular file (a symlink, device or FIFO
 * is refused unless #GstTargetServo:telemetry-special-files); a write error (disk
 * full) is an element error naming the file, and no row is written after it.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 pantiltsimsrc port=4000 ! windowcrop ! colorclassify model=ball.csm \
 *   ! targetservo name=s target-diameter=0.2 telemetry=run.csv ! videoconvert \
 *   ! autovideosink  s.control ! pantiltsink device=tcp://127.0.0.1:4000 protocol=pelco-d
 * ]|
 * Static camera, localisation only:
 * |[
 * gst-launch-1.0 filesrc location=ball.mkv ! decodebin ! videoconvert \
 *   ! colorclassify model=ball.csm ! targetservo mode=static target-diameter=0.2 \
 *   camera-matrix="800,0,319.5;0,800,239.5;0,0,1" ! fakesink
 * ]|
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gsttargetservo.h"
#include "gstcsmeta.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "colorservo/camera.h"
#include "colorservo/locate.h"
#include "colorservo/ptcmd.h"
#include "colorservo/rowfile.h"
#include "colorservo/servo.h"
#include "colorservo/pose.h"

GST_DEBUG_CATEGORY_STATIC (gst_target_servo_debug);
#define GST_CAT_DEFAULT gst_target_servo_debug

#define DEFAULT_PROP_FX 0.0
#define DEFAULT_PROP_FY 0.0
#define DEFAULT_PROP_CX -1.0
#define DEFAULT_PROP_CY -1.0
#define DEFAULT_PROP_HFOV 60.0
#define DEFAULT_PROP_CAMERA_MATRIX NULL
#define DEFAULT_PROP_TARGET_DIAMETER 0.2
#define DEFAULT_PROP_WN 7.0
#define DEFAULT_PROP_ZETA 0.9
#define DEFAULT_PROP_S_POLES NULL
#define DEFAULT_PROP_KP 5.0
#define DEFAULT_PROP_KI 6.0
#define DEFAULT_PROP_LMS_MU 0.5
#define DEFAULT_PROP_INIT_FRAMES 45
#define DEFAULT_PROP_LOST_FRAMES 15
#define DEFAULT_PROP_PAN_MIN -170.0
#define DEFAULT_PROP_PAN_MAX 170.0
#define DEFAULT_PROP_TILT_MIN -60.0
#define DEFAULT_PROP_TILT_MAX 60.0
#define DEFAULT_PROP_MAX_PAN_RATE 120.0
#define DEFAULT_PROP_MAX_TILT_RATE 120.0
#define DEFAULT_PROP_MODE GST_TARGET_SERVO_MODE_PAN_TILT
#define DEFAULT_PROP_COMMAND GST_TARGET_SERVO_COMMAND_VEL
#define DEFAULT_PROP_TELEMETRY NULL
#define DEFAULT_PROP_TELEMETRY_SPECIAL FALSE
#define DEFAULT_PROP_MESSAGE_INTERVAL 1
#define DEFAULT_PROP_DISTANCE_TAU 0.2

enum
{
  PROP_0,
  PROP_FX,
  PROP_FY,
  PROP_CX,
  PROP_CY,
  PROP_HFOV,
  PROP_CAMERA_MATRIX,
  PROP_TARGET_DIAMETER,
  PROP_WN,
  PROP_ZETA,
  PROP_S_POLES,
  PROP_KP,
  PROP_KI,
  PROP_LMS_MU,
  PROP_INIT_FRAMES,
  PROP_LOST_FRAMES,
  PROP_PAN_MIN,
  PROP_PAN_MAX,
  PROP_TILT_MIN,
  PROP_TILT_MAX,
  PROP_MAX_PAN_RATE,
  PROP_MAX_TILT_RATE,
  PROP_MODE,
  PROP_COMMAND,
  PROP_TELEMETRY,
  PROP_TELEMETRY_SPECIAL,
  PROP_MESSAGE_INTERVAL,
  PROP_DISTANCE_TAU,
};

#define FRAME_MAX_AGE 0.5     /* s: cs_pose_config max_age's default */

struct _GstTargetServo
{
  GstBaseTransform parent;

  GstPad *controlpad;

  /* properties, under the object lock */
  gdouble fx, fy, cx, cy, hfov;
  gchar *camera_matrix;
  gdouble target_diameter;
  gdouble wn, zeta;
  gchar *s_poles;
  gdouble kp, ki, lms_mu;
  gint init_frames, lost_frames;
  gdouble pan_min, pan_max, tilt_min, tilt_max;
  gdouble max_pan_rate, max_tilt_rate;
  GstTargetServoMode mode;
  GstTargetServoCommand command;
  gchar *telemetry;
  gboolean telemetry_special;
  guint message_interval;
  gdouble distance_tau;
  gboolean dirty;
  /* head pose feedback, under the object lock */
  gboolean have_pose;          /* a head-pose report has come */
  cs_pose *pose_pan, *pose_tilt; /* per-axis pose estimates (colorservo/pose.h), fed
                                  with reports and commands on the monotonic clock */
  guint reports_pending;       /* head-pose reports since the last frame */

  /* streaming state */
  gint width, height;          /* negotiated frame size */
  gint fps_n, fps_d;
  gint cam_w, cam_h;           /* frame size the camera was built for */
  cs_camera cam;
  gboolean configured;
  cs_servo_axis *pan, *tilt;
  cs_locate *loc;
  GstTargetServoMode cur_mode;
  GstTargetServoCommand cur_command;
  guint cur_interval;
  gdouble cur_max_pan_rate, cur_max_tilt_rate;
  cs_rowfile *tele;            /* one write per row (colorservo/rowfile.h) */
  gchar *tele_path;
  guint32 seq;
  guint64 frames;
  GstClockTime last_pts;
  gint upstream_live;          /* −1 not asked yet (see frame_capture_time), 0, 1 */
  gdouble last_alpha, last_beta;
  gint guard_pan, guard_tilt;  /* limit-cycle guard levels last seen */
  guint64 lost_run;            /* consecutive frames without target */
  gboolean lost_declared;      /* "targetservo-lost" posted, not reacquired yet */
  GstClockTime lost_since;     /* PTS of the first frame of the current gap */
  gdouble hold_pan, hold_tilt; /* setpoints held while lost (abs) */
  gboolean control_ready;      /* sticky events sent on the control pad */
  GstSegment segment;

  /* control pad mailbox, under qlock; drained by the control pad's task */
  GMutex qlock;
  GCond qcond;
  GQueue queue;                /* GstBuffer / GstEvent */
  guint queued_buffers;
  gboolean q_flushing;
};

#define CONTROL_QUEUE_MAX 64

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS ("video/x-raw(ANY)"));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS ("video/x-raw(ANY)"));
static GstStaticPadTemplate control_template = GST_STATIC_PAD_TEMPLATE ("control",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (GST_CS_PAN_TILT_CAPS));

#define gst_target_servo_parent_class parent_class
G_DEFINE_TYPE (GstTargetServo, gst_target_servo, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE (targetservo, "targetservo", GST_RANK_NONE,
    GST_TYPE_TARGET_SERVO);

GType
gst_target_servo_mode_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_TARGET_SERVO_MODE_PAN_TILT, "Servo a pan-tilt head", "pan-tilt"},
    {GST_TARGET_SERVO_MODE_STATIC, "Static camera: localisation only, no commands",
        "static"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstTargetServoMode", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

GType
gst_target_servo_command_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_TARGET_SERVO_COMMAND_VEL, "Velocity commands (deg/s)", "vel"},
    {GST_TARGET_SERVO_COMMAND_ABS, "Absolute position commands (deg)", "abs"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstTargetServoCommand", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

static void gst_target_servo_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
static void gst_target_servo_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);
static void gst_target_servo_finalize (GObject * object);

/* ---------------------------------------------------------------- helpers */

/* "re,im;re,im" → two s-plane poles. */
static gboolean
parse_s_poles (const gchar * s, gdouble re[2], gdouble im[2])
{
  gchar **pairs = g_strsplit (s, ";", -1);
  gboolean ok = g_strv_length (pairs) == 2;
  for (gint i = 0; ok && i < 2; i++) {
    gchar **v = g_strsplit (pairs[i], ",", -1);
    ok = g_strv_length (v) == 2;
    for (gint j = 0; ok && j < 2; j++) {
      gchar *end = NULL;
      gchar *t = g_strstrip (v[j]);
      gdouble d = g_ascii_strtod (t, &end);
      ok = end != t && *end == '\0' && isfinite (d);
      if (j == 0)
        re[i] = d;
      else
        im[i] = d;
    }
    g_strfreev (v);
  }
  g_strfreev (pairs);
  return ok;
}

/* Creates the per-axis pose estimates for the rate limits set (the estimate's top
 * speed; updated by configure); called with the object lock held. */
static void
gst_target_servo_make_pose (GstTargetServo * self)
{
  cs_pose_config pc;
  cs_pose *a = NULL, *b = NULL;
  cs_pose_config_default (&pc);
  pc.max_rate = self->max_pan_rate;
  if (cs_pose_create (&pc, &a) != CS_OK)
    return;
  pc.max_rate = self->max_tilt_rate;
  if (cs_pose_create (&pc, &b) != CS_OK) {
    cs_pose_destroy (a);
    return;
  }
  cs_pose_destroy (self->pose_pan);
  cs_pose_destroy (self->pose_tilt);
  self->pose_pan = a;
  self->pose_tilt = b;
  self->have_pose = FALSE;
}

/* Builds camera, servo and locate configurations from the properties for a
 * frame_w × frame_h frame and applies them. Called from the streaming thread. */
static gboolean
gst_target_servo_configure (GstTargetServo * self, gint frame_w, gint frame_h)
{
  cs_camera cam;
  cs_servo_config pc, tc;
  cs_locate_config lc;
  gchar *err = NULL;
  gboolean ok = TRUE;
  gdouble fx, fy, cx, cy, hfov;
  gchar *matrix, *poles;

  GST_OBJECT_LOCK (self);
  fx = self->fx;
  fy = self->fy;
  cx = self->cx;
  cy = self->cy;
  hfov = self->hfov;
  matrix = g_strdup (self->camera_matrix);
  poles = g_strdup (self->s_poles);

  cs_servo_config_default (&pc);
  pc.kp = self->kp;
  pc.ki = self->ki;
  pc.wn = self->wn;
  pc.zeta = self->zeta;
  pc.ident.mu = self->lms_mu;
  pc.init_frames = self->init_frames;
  pc.lost_frames = self->lost_frames;
  pc.position_commands = self->command == GST_TARGET_SERVO_COMMAND_ABS;
  if (self->fps_n > 0 && self->fps_d > 0)
    pc.period = CLAMP ((gdouble) self->fps_d / self->fps_n, 1e-3, 1.0);
  tc = pc;
  pc.min_angle = self->pan_min;
  pc.max_angle = self->pan_max;
  pc.max_rate = self->max_pan_rate;
  tc.min_angle = self->tilt_min;
  tc.max_angle = self->tilt_max;
  tc.max_rate = self->max_tilt_rate;
  tc.seed = 2;
  cs_locate_config_default (&lc);
  lc.target_diameter = self->target_diameter;
  lc.tau = self->distance_tau;
  self->cur_mode = self->mode;
  self->cur_command = self->command;
  self->cur_interval = self->message_interval;
  if (!self->pose_pan)
    gst_target_servo_make_pose (self);
  if (self->pose_pan) {
    cs_pose_set_max_rate (self->pose_pan, self->max_pan_rate);
    cs_pose_set_max_rate (self->pose_tilt, self->max_tilt_rate);
  }
  self->cur_max_pan_rate = self->max_pan_rate;
  self->cur_max_tilt_rate = self->max_tilt_rate;
  self->dirty = FALSE;
  GST_OBJECT_UNLOCK (self);

  /* camera: camera-matrix, else fx/fy (cx/cy < 0: frame centre), else hfov */
  if (cs_camera_from_hfov (MAX (frame_w, 1), MAX (frame_h, 1), hfov, &cam) != CS_OK) {
    err = g_strdup_printf ("bad frame size %dx%d or hfov %g", frame_w, frame_h, hfov);
    goto bad;
  }
  if (matrix && *matrix) {
    cs_status st = cs_camera_parse_matrix (matrix, &cam);
    if (st != CS_OK) {
      err = g_strdup_printf ("camera-matrix \"%s\": %s", matrix, cs_strerror (st));
      goto bad;
    }
  } else if (fx > 0 && fy > 0) {
    cam.fx = fx;
    cam.fy = fy;
    if (cx >= 0)
      cam.cx = cx;
    if (cy >= 0)
      cam.cy = cy;
  }
  lc.camera = cam;

  if (poles && *poles) {
    pc.use_s_poles = tc.use_s_poles = TRUE;
    if (!parse_s_poles (poles, pc.s_re, pc.s_im)) {
      err = g_strdup_printf ("s-poles \"%s\": expected \"re,im;re,im\"", poles);
      goto bad;
    }
    memcpy (tc.s_re, pc.s_re, sizeof pc.s_re);
    memcpy (tc.s_im, pc.s_im, sizeof pc.s_im);
  }
  if (cs_servo_config_validate (&pc) != CS_OK || cs_servo_config_validate (&tc) != CS_OK) {
    err = g_strdup ("invalid servo settings (angle limits min < max, poles in the "
        "left half-plane inside the primary strip, real or conjugate pair)");
    goto bad;
  }

  if (!self->pan) {
    if (cs_servo_axis_create (&pc, &self->pan) != CS_OK ||
        cs_servo_axis_create (&tc, &self->tilt) != CS_OK) {
      err = g_strdup ("cannot create the servo");
      goto bad;
    }
    cs_servo_axis_reset (self->pan, 0.0);
    cs_servo_axis_reset (self->tilt, 0.0);
  } else {
    cs_servo_axis_set_config (self->pan, &pc);
    cs_servo_axis_set_config (self->tilt, &tc);
  }
  if (!self->loc) {
    if (cs_locate_create (&lc, &self->loc) != CS_OK) {
      err = g_strdup ("cannot create the locator (target-diameter, camera)");
      goto bad;
    }
  } else if (cs_locate_set_config (self->loc, &lc) != CS_OK) {
    err = g_strdup ("invalid locator settings");
    goto bad;
  }
  self->cam = cam;
  self->cam_w = frame_w;
  self->cam_h = frame_h;
  self->configured = TRUE;
  GST_DEBUG_OBJECT (self, "camera fx %g fy %g cx %g cy %g for %dx%d", cam.fx, cam.fy,
      cam.cx, cam.cy, frame_w, frame_h);
done:
  g_free (matrix);
  g_free (poles);
  return ok;

bad:
  ok = FALSE;
  if (self->configured) {
    GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS, ("Invalid settings, keeping the "
            "previous ones"), ("%s", err));
    ok = TRUE;                  /* keep running with the previous configuration */
  } else {
    GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS, ("Invalid settings"), ("%s", err));
  }
  g_free (err);
  goto done;
}

/* Hands a buffer or an event to the control pad's thread (takes ownership). */
static void
gst_target_servo_enqueue (GstTargetServo * self, GstMiniObject * obj)
{
  g_mutex_lock (&self->qlock);
  if (self->q_flushing) {
    g_mutex_unlock (&self->qlock);
    gst_mini_object_unref (obj);
    return;
  }
  if (GST_IS_BUFFER (obj)) {
    if (self->queued_buffers >= CONTROL_QUEUE_MAX) {
      /* latest command wins: drop the oldest queued command */
      for (GList * l = self->queue.head; l; l = l->next) {
        if (GST_IS_BUFFER (l->data)) {
          gst_mini_object_unref (l->data);
          g_queue_delete_link (&self->queue, l);
          self->queued_buffers--;
          break;
        }
      }
    }
    self->queued_buffers++;
  }
  g_queue_push_tail (&self->queue, obj);
  g_cond_signal (&self->qcond);
  g_mutex_unlock (&self->qlock);
}

static void
gst_target_servo_clear_queue (GstTargetServo * self)
{
  GstMiniObject *obj;
  while ((obj = g_queue_pop_head (&self->queue)))
    gst_mini_object_unref (obj);
  self->queued_buffers = 0;
}

static void
gst_target_servo_control_loop (gpointer user_data)
{
  GstTargetServo *self = GST_TARGET_SERVO (user_data);
  GstMiniObject *obj;

  g_mutex_lock (&self->qlock);
  while (g_queue_is_empty (&self->queue) && !self->q_flushing)
    g_cond_wait (&self->qcond, &self->qlock);
  if (self->q_flushing) {
    g_mutex_unlock (&self->qlock);
    gst_pad_pause_task (self->controlpad);
    return;
  }
  obj = g_queue_pop_head (&self->queue);
  if (GST_IS_BUFFER (obj))
    self->queued_buffers--;
  g_mutex_unlock (&self->qlock);

  if (GST_IS_BUFFER (obj)) {
    GstFlowReturn fr = gst_pad_push (self->controlpad, GST_BUFFER_CAST (obj));
    if (fr != GST_FLOW_OK && fr != GST_FLOW_NOT_LINKED && fr != GST_FLOW_FLUSHING)
      GST_DEBUG_OBJECT (self, "control pad: %s", gst_flow_get_name (fr));
  } else {
    gst_pad_push_event (self->controlpad, GST_EVENT_CAST (obj));
  }
}

static void
gst_target_servo_control_start (GstTargetServo * self)
{
  g_mutex_lock (&self->qlock);
  self->q_flushing = FALSE;
  g_mutex_unlock (&self->qlock);
  gst_pad_start_task (self->controlpad, gst_target_servo_control_loop, self, NULL);
}

static void
gst_target_servo_control_flush (GstTargetServo * self)
{
  g_mutex_lock (&self->qlock);
  self->q_flushing = TRUE;
  gst_target_servo_clear_queue (self);
  g_cond_broadcast (&self->qcond);
  g_mutex_unlock (&self->qlock);
}

static gboolean
gst_target_servo_control_activate (GstPad * pad, GstObject * parent, GstPadMode mode,
    gboolean active)
{
  GstTargetServo *self = GST_TARGET_SERVO (parent);
  if (mode != GST_PAD_MODE_PUSH)
    return FALSE;
  if (active) {
    gst_target_servo_control_start (self);
    return TRUE;
  }
  gst_target_servo_control_flush (self);
  return gst_pad_stop_task (pad);
}

static void
gst_target_servo_ensure_control_events (GstTargetServo * self)
{
  if (self->control_ready)
    return;
  gchar *sid = gst_pad_create_stream_id (self->controlpad, GST_ELEMENT (self), "control");
  gst_target_servo_enqueue (self, GST_MINI_OBJECT_CAST (gst_event_new_stream_start (sid)));
  g_free (sid);
  GstCaps *caps = gst_static_pad_template_get_caps (&control_template);
  gst_target_servo_enqueue (self, GST_MINI_OBJECT_CAST (gst_event_new_caps (caps)));
  gst_caps_unref (caps);
  GstSegment seg;
  if (self->segment.format == GST_FORMAT_TIME)
    seg = self->segment;
  else
    gst_segment_init (&seg, GST_FORMAT_TIME);
  gst_target_servo_enqueue (self, GST_MINI_OBJECT_CAST (gst_event_new_segment (&seg)));
  self->control_ready = TRUE;
}

static void
write_telemetry_header (cs_rowfile * f)
{
  cs_rowfile_printf (f, "%s", "pts,target_x,target_y,radius,alpha,beta,pan,tilt,pan_cmd,tilt_cmd,command,"
      "phase,azimuth,elevation,distance,x,y,z,lost,pan_phase,tilt_phase,"
      "pan_delay,tilt_delay,pan_delay_conf,tilt_delay_conf,pan_pi_scale,tilt_pi_scale,"
      "pan_fallbacks,tilt_fallbacks,pan_ramp_gain,tilt_ramp_gain,"
      "pan_model_delay,tilt_model_delay\n");
}

/* Commits the pending row; a write error is an element error naming the file, and no
 * further rows are written. */
static void
commit_telemetry (GstTargetServo * self)
{
  if (cs_rowfile_commit (self->tele) == CS_OK)
    return;
  GST_ELEMENT_ERROR (self, RESOURCE, WRITE,
      ("Could not write telemetry file \"%s\".", self->tele_path),
      ("%s", cs_rowfile_error (self->tele)));
  cs_rowfile_close (self->tele);
  self->tele = NULL;
}

/* ---------------------------------------------------------------- vfuncs */

static gboolean
gst_target_servo_start (GstBaseTransform * trans)
{
  GstTargetServo *self = GST_TARGET_SERVO (trans);
  gchar *path;

  GST_OBJECT_LOCK (self);
  path = g_strdup (self->telemetry);
  gboolean special = self->telemetry_special;
  self->dirty = TRUE;
  self->have_pose = FALSE;
  self->reports_pending = 0;
  cs_pose_reset (self->pose_pan);
  cs_pose_reset (self->pose_tilt);
  GST_OBJECT_UNLOCK (self);
  self->guard_pan = self->guard_tilt = 0;

  self->seq = 0;
  self->frames = 0;
  self->last_pts = GST_CLOCK_TIME_NONE;
  self->upstream_live = -1;
  self->last_alpha = self->last_beta = 0.0;
  self->lost_run = 0;
  self->lost_declared = FALSE;
  self->lost_since = GST_CLOCK_TIME_NONE;
  self->hold_pan = self->hold_tilt = 0.0;
  self->configured = FALSE;
  self->control_ready = FALSE;
  gst_segment_init (&self->segment, GST_FORMAT_UNDEFINED);
  char err[512] = "";
  if (path && *path) {
    cs_rowfile_config rc = {.path = path,.allow_special = special };
    if (cs_rowfile_open (&rc, &self->tele, err, sizeof err) != CS_OK)
      goto open_failed;
    g_free (self->tele_path);
    self->tele_path = path;
    write_telemetry_header (self->tele);
    commit_telemetry (self);
    return self->tele != NULL;
  }
  g_free (path);
  return TRUE;

open_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
      ("Could not open telemetry file \"%s\" for writing.", path), ("%s%s", err,
          strstr (err, "refused") ? "; telemetry-special-files=true allows it" : ""));
  g_free (path);
  return FALSE;
}

static gboolean
gst_target_servo_stop (GstBaseTransform * trans)
{
  GstTargetServo *self = GST_TARGET_SERVO (trans);
  cs_rowfile_close (self->tele);
  self->tele = NULL;
  cs_servo_axis_destroy (self->pan);
  cs_servo_axis_destroy (self->tilt);
  cs_locate_destroy (self->loc);
  self->pan = self->tilt = NULL;
  self->loc = NULL;
  self->configured = FALSE;
  return TRUE;
}

static gboolean
gst_target_servo_set_caps (GstBaseTransform * trans, GstCaps * incaps,
    GstCaps * outcaps)
{
  GstTargetServo *self = GST_TARGET_SERVO (trans);
  GstStructure *s = gst_caps_get_structure (incaps, 0);
  gint w = 0, h = 0, n = 0, d = 1;
  if (!gst_structure_get_int (s, "width", &w) || !gst_structure_get_int (s, "height", &h)
      || w <= 0 || h <= 0)
    goto no_size;
  if (!gst_structure_get_fraction (s, "framerate", &n, &d))
    n = 0, d = 1;
  self->width = w;
  self->height = h;
  GST_OBJECT_LOCK (self);
  self->fps_n = n;
  self->fps_d = d;
  self->dirty = TRUE;
  GST_OBJECT_UNLOCK (self);
  return TRUE;

no_size:
  GST_ERROR_OBJECT (self, "caps without width/height: %" GST_PTR_FORMAT, incaps);
  return FALSE;
}

static gboolean
gst_target_servo_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstTargetServo *self = GST_TARGET_SERVO (trans);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_STREAM_START:
      self->control_ready = FALSE;   /* new stream: re-send the sticky events */
      break;
    case GST_EVENT_SEGMENT:
      gst_event_copy_segment (event, &self->segment);
      self->upstream_live = -1;     /* a new segment may come from another source */
      if (self->segment.format == GST_FORMAT_TIME && self->control_ready)
        gst_target_servo_enqueue (self,
            GST_MINI_OBJECT_CAST (gst_event_new_segment (&self->segment)));
      break;
    case GST_EVENT_FLUSH_START:
      gst_target_servo_control_flush (self);
      gst_pad_push_event (self->controlpad, gst_event_ref (event));
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_pad_stop_task (self->controlpad);
      gst_pad_push_event (self->controlpad, gst_event_ref (event));
      self->last_pts = GST_CLOCK_TIME_NONE;
      if (gst_pad_is_active (self->controlpad))
        gst_target_servo_control_start (self);
      break;
    case GST_EVENT_EOS:
      gst_target_servo_ensure_control_events (self);
      gst_target_servo_enqueue (self, GST_MINI_OBJECT_CAST (gst_event_ref (event)));
      break;
    default:
      break;
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->sink_event (trans, event);
}

static gboolean
gst_target_servo_control_event (GstPad * pad, GstObject * parent, GstEvent * event)
{
  GstTargetServo *self = GST_TARGET_SERVO (parent);
  GstCsHeadPose pose;

  if (gst_cs_head_pose_event_parse (event, &pose)) {
    GST_LOG_OBJECT (self, "head pose pan %g tilt %g", pose.pan, pose.tilt);
    const gdouble now = g_get_monotonic_time () / 1e6;
    GST_OBJECT_LOCK (self);
    if (self->pose_pan && cs_pose_report (self->pose_pan, now, pose.pan) == CS_OK &&
        cs_pose_report (self->pose_tilt, now, pose.tilt) == CS_OK) {
      self->reports_pending++;
      self->have_pose = TRUE;
    }
    GST_OBJECT_UNLOCK (self);
    gst_event_unref (event);
    return TRUE;
  }
  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_RECONFIGURE:
      gst_event_unref (event);
      return TRUE;
    default:
      /* seeks, QoS, navigation from the command branch are not for the video */
      gst_event_unref (event);
      return FALSE;
  }
}

/* The frame's capture on the monotonic clock, which the pose reports and commands
 * are stamped on: now, less the frame's age (the pipeline's running time now − the
 * frame's, by its PTS) when upstream is live and the age is plausible (0 ..
 * FRAME_MAX_AGE, the pose estimate's horizon); else now. Only a live source (a camera
 * element, appsrc is-live=true) stamps frames at their capture; a non-live one (fdsrc
 * or appsrc carrying a camera's stream, a file) counts PTS from its first frame, and
 * its "age" is how long the pipeline ran before that frame came: an offset of any
 * size, which would read the pose that much early. Upstream liveness is asked once per
 * segment (a latency query). */
static gdouble
frame_capture_time (GstTargetServo * self, GstClockTime pts)
{
  const gdouble now_s = g_get_monotonic_time () / 1e6;
  if (self->upstream_live < 0) {
    GstQuery *q = gst_query_new_latency ();
    gboolean live = FALSE;
    if (gst_pad_peer_query (GST_BASE_TRANSFORM_SINK_PAD (self), q))
      gst_query_parse_latency (q, &live, NULL, NULL);
    gst_query_unref (q);
    self->upstream_live = live ? 1 : 0;
    GST_DEBUG_OBJECT (self, "upstream is %slive: frames %s", live ? "" : "not ",
        live ? "aged by their PTS" : "taken as captured when they come");
  }
  const GstClockTime rt = gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME,
      pts);
  GstClock *clock = GST_CLOCK_TIME_IS_VALID (rt) ?
      gst_element_get_clock (GST_ELEMENT (self)) : NULL;
  if (!clock)
    return now_s;
  const GstClockTime cnow = gst_clock_get_time (clock);
  const GstClockTime base = gst_element_get_base_time (GST_ELEMENT (self));
  gst_object_unref (clock);
  if (cnow < base)
    return now_s;
  const gdouble age = ((gdouble) (cnow - base) - (gdouble) rt) / GST_SECOND;
  GST_LOG_OBJECT (self, "frame %.4f s behind the running time", age);
  return self->upstream_live && age > 0.0 && age <= FRAME_MAX_AGE ? now_s - age : now_s;
}

static GstFlowReturn
gst_target_servo_transform_ip (GstBaseTransform * trans, GstBuffer * buf)
{
  GstTargetServo *self = GST_TARGET_SERVO (trans);
  cs_target t;
  GstCsWindow win;
  gint fw = self->width, fh = self->height;
  gboolean dirty, have_pose;
  guint reports;

  /* full-frame size: from a search-window meta (crop mode), else the caps */
  if (gst_cs_buffer_get_window (buf, &win) && win.full_width > 0 && win.full_height > 0) {
    fw = win.full_width;
    fh = win.full_height;
  }
  GST_OBJECT_LOCK (self);
  dirty = self->dirty;
  reports = self->reports_pending;
  self->reports_pending = 0;
  const guint64 lost_frames = (guint64) MAX (self->lost_frames, 1);
  GST_OBJECT_UNLOCK (self);
  if (dirty || !self->configured || fw != self->cam_w || fh != self->cam_h) {
    if (!gst_target_servo_configure (self, fw, fh))
      return GST_FLOW_ERROR;
  }

  if (!gst_cs_buffer_get_target (buf, &t))
    t = cs_target_lost ();

  /* timing */
  const GstClockTime pts = GST_BUFFER_PTS (buf);
  gdouble dt = 0.0;             /* ≤ 0: the servo uses the nominal period */
  if (GST_CLOCK_TIME_IS_VALID (pts) && GST_CLOCK_TIME_IS_VALID (self->last_pts) &&
      pts > self->last_pts)
    dt = (gdouble) (pts - self->last_pts) / GST_SECOND;
  if (dt > 1.0)
    dt = 0.0;
  self->last_pts = pts;
  const gdouble T = dt > 0 ? dt : (self->fps_n > 0 && self->fps_d > 0 ?
      (gdouble) self->fps_d / self->fps_n : 1.0 / 30.0);

  /* head pose at the frame's capture (colorservo/pose.h) */
  const gdouble now_s = g_get_monotonic_time () / 1e6;
  const gdouble t_frame = frame_capture_time (self, pts);
  cs_pose_estimate ep = { 0 }, et = { 0 };
  GST_OBJECT_LOCK (self);
  have_pose = self->have_pose;
  if (have_pose) {
    cs_pose_get (self->pose_pan, t_frame, &ep);
    cs_pose_get (self->pose_tilt, t_frame, &et);
  }
  GST_OBJECT_UNLOCK (self);

  /* angles off the optical axis (eq. 16–17) */
  gdouble alpha = self->last_alpha, beta = self->last_beta;
  gboolean valid = !t.lost &&
      cs_camera_pixel_to_angles (&self->cam, t.cx, t.cy, &alpha, &beta) == CS_OK;
  if (valid) {
    self->last_alpha = alpha;
    self->last_beta = beta;
  }

  const gboolean is_static = self->cur_mode == GST_TARGET_SERVO_MODE_STATIC;
  cs_servo_output op = { 0 }, ot = { 0 };
  gdouble pan_pose = have_pose ? ep.angle : 0.0, tilt_pose = have_pose ? et.angle : 0.0;
  /* the servo takes the estimate while it is valid (a report in the last 0.5 s: late
   * or sparse reports do not switch the pose source, each switch being an
   * identification gap and a re-referenced target estimator); whether frames bring
   * fresh reports often enough for phase 2 is the servo's decision (pose_stale) */
  const gboolean servo_pose = have_pose && ep.valid && et.valid;
  if (!is_static) {
    /* no report since the previous frame: the pose is the old one moved on by its
     * rate, not a measurement of what the commands did (the servo's delay estimate
     * skips it) */
    const gboolean stale = reports == 0;
    cs_servo_input ip = { alpha, valid, ep.angle, servo_pose, dt, stale, ep.age };
    cs_servo_input it = { beta, valid, et.angle, servo_pose, dt, stale, et.age };
    if (cs_servo_axis_step (self->pan, &ip, &op) != CS_OK)
      GST_DEBUG_OBJECT (self, "pan servo held (non-finite input)");
    if (cs_servo_axis_step (self->tilt, &it, &ot) != CS_OK)
      GST_DEBUG_OBJECT (self, "tilt servo held (non-finite input)");
    if (!have_pose) {
      pan_pose = op.pose;
      tilt_pose = ot.pose;
    }
  }
  /* the limit-cycle guard (servo.h): a message when an axis' level rises */
  gint guard_rise = 0;
  cs_servo_loop_info gp = { 0 }, gt = { 0 };
  if (!is_static) {
    cs_servo_axis_get_loop (self->pan, &gp);
    cs_servo_axis_get_loop (self->tilt, &gt);
    if (gp.guard_level > self->guard_pan)
      guard_rise |= 1;
    if (gt.guard_level > self->guard_tilt)
      guard_rise |= 2;
    self->guard_pan = gp.guard_level;
    self->guard_tilt = gt.guard_level;
  }

  /* loop faults: the target lost for lost-frames frames is declared lost (message);
   * the head is then held (rate 0, or the setpoint of that moment in abs mode) until
   * the target is back (message with the gap) */
  gboolean post_lost = FALSE, post_back = FALSE;
  guint64 gap = 0;
  GstClockTime gap_ns = GST_CLOCK_TIME_NONE;
  if (!valid) {
    if (self->lost_run++ == 0)
      self->lost_since = pts;
    if (!self->lost_declared && self->lost_run >= lost_frames) {
      self->lost_declared = post_lost = TRUE;
      self->hold_pan = op.setpoint;
      self->hold_tilt = ot.setpoint;
    }
  } else {
    if (self->lost_declared) {
      post_back = TRUE;
      gap = self->lost_run;
      if (GST_CLOCK_TIME_IS_VALID (pts) && GST_CLOCK_TIME_IS_VALID (self->lost_since) &&
          pts >= self->lost_since)
        gap_ns = pts - self->lost_since;
    }
    self->lost_declared = FALSE;
    self->lost_run = 0;
  }
  if (self->lost_declared && !is_static) {
    op.rate = ot.rate = 0.0;
    op.delivered = ot.delivered = 0.0;
    op.u = ot.u = 0.0;
    op.setpoint = self->hold_pan;
    ot.setpoint = self->hold_tilt;
  }

  /* localisation (3.6) from the pose of this frame */
  cs_location loc = { 0 };
  cs_locate_step (self->loc, pan_pose, tilt_pose, t.cx, t.cy, t.radius, T, !valid, &loc);

  /* command on the control pad */
  const gboolean vel = self->cur_command == GST_TARGET_SERVO_COMMAND_VEL;
  gdouble pan_cmd = 0, tilt_cmd = 0;
  if (!is_static) {
    cs_ptcmd cmd = { 0 };
    char line[CS_PTCMD_MAX_LINE];
    GstClockTime st = gst_segment_to_stream_time (&self->segment, GST_FORMAT_TIME, pts);
    cmd.seq = self->seq++;
    cmd.t = GST_CLOCK_TIME_IS_VALID (st) ? (gdouble) st / GST_SECOND : -1.0;
    if (self->segment.format != GST_FORMAT_TIME)
      cmd.t = GST_CLOCK_TIME_IS_VALID (pts) ? (gdouble) pts / GST_SECOND : -1.0;
    cmd.pan = op.setpoint;
    cmd.tilt = ot.setpoint;
    if (vel) {
      cmd.mode = CS_PTCMD_VEL;
      cmd.pan_rate = op.rate;
      cmd.tilt_rate = ot.rate;
      pan_cmd = op.rate;
      tilt_cmd = ot.rate;
    } else {
      cmd.mode = CS_PTCMD_ABS;
      cmd.pan_rate = self->cur_max_pan_rate;
      cmd.tilt_rate = self->cur_max_tilt_rate;
      pan_cmd = op.setpoint;
      tilt_cmd = ot.setpoint;
    }
    GST_OBJECT_LOCK (self);
    if (vel) {
      /* the rate the head is expected to move at (its learned speed table) */
      cs_pose_command_rate (self->pose_pan, now_s, op.delivered);
      cs_pose_command_rate (self->pose_tilt, now_s, ot.delivered);
    } else {
      cs_pose_command_position (self->pose_pan, now_s, cmd.pan);
      cs_pose_command_position (self->pose_tilt, now_s, cmd.tilt);
    }
    GST_OBJECT_UNLOCK (self);
    int n = cs_ptcmd_format (&cmd, line, sizeof line);
    if (n > 0) {
      gst_target_servo_ensure_control_events (self);
      GstBuffer *out = gst_buffer_new_memdup (line, n);
      GST_BUFFER_PTS (out) = pts;
      GST_BUFFER_DTS (out) = GST_BUFFER_DTS (buf);
      GST_BUFFER_DURATION (out) = GST_BUFFER_DURATION (buf);
      GST_BUFFER_OFFSET (out) = cmd.seq;
      gst_target_servo_enqueue (self, GST_MINI_OBJECT_CAST (out));
    } else {
      GST_WARNING_OBJECT (self, "could not format a command: %s", cs_strerror (n));
    }
  }

  /* window feedback upstream */
  GstCsWindowFeedback fb = { 0 };
  fb.lost = !valid;
  if (valid) {
    fb.cx = t.cx;
    fb.cy = t.cy;
    fb.sigma_x = t.sigma_x;
    fb.sigma_y = t.sigma_y;
    fb.radius = t.radius;
  }
  if (!is_static)
    cs_camera_rotation_shift (&self->cam, op.u, ot.u, &fb.shift_x, &fb.shift_y);
  fb.pts = pts;
  GstEvent *fev = gst_cs_window_feedback_event_new (&fb);
  if (fev)
    gst_pad_push_event (GST_BASE_TRANSFORM_SINK_PAD (trans), fev);

  const gint pan_phase = is_static ? 0 : op.phase;
  const gint tilt_phase = is_static ? 0 : ot.phase;
  const gint phase = is_static ? 0 : MIN (pan_phase, tilt_phase);

  if (self->tele) {
    cs_rowfile_printf (self->tele, "%.6f,%.3f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%s,%d,"
        "%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%d,%d",
        GST_CLOCK_TIME_IS_VALID (pts) ? (gdouble) pts / GST_SECOND : -1.0,
        valid ? t.cx : 0.0, valid ? t.cy : 0.0, valid ? t.radius : 0.0, alpha, beta,
        pan_pose, tilt_pose, pan_cmd, tilt_cmd,
        is_static ? "none" : (vel ? "vel" : "abs"), phase, loc.azimuth, loc.elevation,
        loc.distance, loc.x, loc.y, loc.z, valid ? 0 : 1, pan_phase, tilt_phase);
    /* loop-delay columns, appended (readers go by name) */
    cs_servo_loop_info lp = { 0 }, lt = { 0 };
    gint fbp = 0, fbt = 0;
    if (!is_static) {
      cs_servo_axis_get_loop (self->pan, &lp);
      cs_servo_axis_get_loop (self->tilt, &lt);
      fbp = cs_servo_axis_get_fallbacks (self->pan, NULL);
      fbt = cs_servo_axis_get_fallbacks (self->tilt, NULL);
    }
    cs_rowfile_printf (self->tele, ",%.3f,%.3f,%.3f,%.3f,%.4f,%.4f,%d,%d,%.4f,%.4f,%d,%d\n",
        lp.delay, lt.delay, lp.confidence, lt.confidence, lp.pi_scale, lt.pi_scale,
        fbp, fbt, isfinite (lp.ramp_gain) ? lp.ramp_gain : 0.0,
        isfinite (lt.ramp_gain) ? lt.ramp_gain : 0.0, lp.model_delay, lt.model_delay);
    commit_telemetry (self);    /* one write per frame: a kill leaves whole rows */
  }

  if (self->cur_interval > 0 && self->frames % self->cur_interval == 0) {
    GstClockTime running = gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME,
        pts);
    GstClockTime stream = gst_segment_to_stream_time (&self->segment, GST_FORMAT_TIME,
        pts);
    cs_arx mp = { 0 }, mt = { 0 };
    gdouble kp[2] = { 0, 0 }, kt[2] = { 0, 0 };
    cs_servo_fallback fp = CS_SERVO_FALLBACK_NONE, ft = CS_SERVO_FALLBACK_NONE;
    gint np = 0, nt = 0;
    if (!is_static) {
      np = cs_servo_axis_get_fallbacks (self->pan, &fp);
      nt = cs_servo_axis_get_fallbacks (self->tilt, &ft);
      cs_servo_axis_get_model (self->pan, &mp);
      cs_servo_axis_get_model (self->tilt, &mt);
      cs_servo_axis_get_gain (self->pan, kp);
      cs_servo_axis_get_gain (self->tilt, kt);
    }
    GstStructure *s = gst_structure_new ("targetservo",
        "timestamp", G_TYPE_UINT64, (guint64) pts,
        "stream-time", G_TYPE_UINT64, (guint64) stream,
        "running-time", G_TYPE_UINT64, (guint64) running,
        "duration", G_TYPE_UINT64, (guint64) GST_BUFFER_DURATION (buf),
        "frame", G_TYPE_UINT64, self->frames,
        "lost", G_TYPE_BOOLEAN, !valid,
        "phase", G_TYPE_INT, phase,
        "pan-phase", G_TYPE_INT, pan_phase, "tilt-phase", G_TYPE_INT, tilt_phase,
        "alpha", G_TYPE_DOUBLE, alpha, "beta", G_TYPE_DOUBLE, beta,
        "pan", G_TYPE_DOUBLE, pan_pose, "tilt", G_TYPE_DOUBLE, tilt_pose,
        "pose-feedback", G_TYPE_BOOLEAN, have_pose,
        "servo-feedback", G_TYPE_BOOLEAN, servo_pose && !is_static,
        "pan-cmd", G_TYPE_DOUBLE, pan_cmd, "tilt-cmd", G_TYPE_DOUBLE, tilt_cmd,
        "pan-rate", G_TYPE_DOUBLE, op.rate, "tilt-rate", G_TYPE_DOUBLE, ot.rate,
        "pan-a1", G_TYPE_DOUBLE, mp.a1, "pan-a0", G_TYPE_DOUBLE, mp.a0,
        "pan-c1", G_TYPE_DOUBLE, mp.c1, "pan-c0", G_TYPE_DOUBLE, mp.c0,
        "tilt-a1", G_TYPE_DOUBLE, mt.a1, "tilt-a0", G_TYPE_DOUBLE, mt.a0,
        "tilt-c1", G_TYPE_DOUBLE, mt.c1, "tilt-c0", G_TYPE_DOUBLE, mt.c0,
        "pan-k1", G_TYPE_DOUBLE, kp[0], "pan-k2", G_TYPE_DOUBLE, kp[1],
        "tilt-k1", G_TYPE_DOUBLE, kt[0], "tilt-k2", G_TYPE_DOUBLE, kt[1],
        "pan-target-rate", G_TYPE_DOUBLE, op.target_rate,
        "tilt-target-rate", G_TYPE_DOUBLE, ot.target_rate,
        "pan-fallbacks", G_TYPE_INT, np, "tilt-fallbacks", G_TYPE_INT, nt,
        "pan-fallback", G_TYPE_STRING, cs_servo_fallback_name (fp),
        "tilt-fallback", G_TYPE_STRING, cs_servo_fallback_name (ft),
        "azimuth", G_TYPE_DOUBLE, loc.azimuth, "elevation", G_TYPE_DOUBLE, loc.elevation,
        "distance", G_TYPE_DOUBLE, loc.distance,
        "x", G_TYPE_DOUBLE, loc.x, "y", G_TYPE_DOUBLE, loc.y, "z", G_TYPE_DOUBLE, loc.z,
        NULL);
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self), s));
  }
  for (gint a = 0; a < 2; a++) {
    if (!(guard_rise & (1 << a)))
      continue;
    const cs_servo_loop_info *li = a == 0 ? &gp : &gt;
    GstStructure *s = gst_structure_new ("targetservo-limit-cycle",
        "timestamp", G_TYPE_UINT64, (guint64) pts,
        "running-time", G_TYPE_UINT64, (guint64) gst_segment_to_running_time (&self->segment,
            GST_FORMAT_TIME, pts),
        "frame", G_TYPE_UINT64, self->frames,
        "axis", G_TYPE_STRING, a == 0 ? "pan" : "tilt",
        "level", G_TYPE_INT, li->guard_level,
        "events", G_TYPE_INT, li->guard_events,
        "pi-scale", G_TYPE_DOUBLE, li->pi_scale, NULL);
    GST_INFO_OBJECT (self, "%" GST_PTR_FORMAT, s);
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self), s));
  }
  if (post_lost || post_back) {
    GstClockTime running = gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME,
        pts);
    GstStructure *s;
    if (post_lost)
      s = gst_structure_new ("targetservo-lost",
          "timestamp", G_TYPE_UINT64, (guint64) pts,
          "running-time", G_TYPE_UINT64, (guint64) running,
          "frame", G_TYPE_UINT64, self->frames,
          "lost-frames", G_TYPE_UINT64, self->lost_run,
          "alpha", G_TYPE_DOUBLE, self->last_alpha, "beta", G_TYPE_DOUBLE, self->last_beta,
          "pan", G_TYPE_DOUBLE, pan_pose, "tilt", G_TYPE_DOUBLE, tilt_pose, NULL);
    else
      s = gst_structure_new ("targetservo-reacquired",
          "timestamp", G_TYPE_UINT64, (guint64) pts,
          "running-time", G_TYPE_UINT64, (guint64) running,
          "frame", G_TYPE_UINT64, self->frames,
          "gap-frames", G_TYPE_UINT64, gap,
          "gap", G_TYPE_UINT64, (guint64) gap_ns,
          "alpha", G_TYPE_DOUBLE, alpha, "beta", G_TYPE_DOUBLE, beta,
          "pan", G_TYPE_DOUBLE, pan_pose, "tilt", G_TYPE_DOUBLE, tilt_pose, NULL);
    GST_INFO_OBJECT (self, "%" GST_PTR_FORMAT, s);
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self), s));
  }
  self->frames++;
  return GST_FLOW_OK;
}

/* ---------------------------------------------------------------- class */

static void
gst_target_servo_class_init (GstTargetServoClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  const GParamFlags rw = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS;
  const GParamFlags live = rw | GST_PARAM_MUTABLE_PLAYING | GST_PARAM_CONTROLLABLE;

  GST_DEBUG_CATEGORY_INIT (gst_target_servo_debug, "targetservo", 0,
      "two-phase pan-tilt visual servo");

  gobject_class->set_property = gst_target_servo_set_property;
  gobject_class->get_property = gst_target_servo_get_property;
  gobject_class->finalize = gst_target_servo_finalize;

  g_object_class_install_property (gobject_class, PROP_FX,
      g_param_spec_double ("fx", "Focal length x",
          "Horizontal focal length in pixels (0 = derive from hfov); used with fy when "
          "camera-matrix is empty", 0.0, 1e6, DEFAULT_PROP_FX, live));
  g_object_class_install_property (gobject_class, PROP_FY,
      g_param_spec_double ("fy", "Focal length y",
          "Vertical focal length in pixels (0 = derive from hfov)", 0.0, 1e6,
          DEFAULT_PROP_FY, live));
  g_object_class_install_property (gobject_class, PROP_CX,
      g_param_spec_double ("cx", "Principal point x",
          "Principal point x in full-frame pixels (-1 = frame centre); used with fx/fy",
          -1.0, 1e6, DEFAULT_PROP_CX, live));
  g_object_class_install_property (gobject_class, PROP_CY,
      g_param_spec_double ("cy", "Principal point y",
          "Principal point y in full-frame pixels (-1 = frame centre); used with fx/fy",
          -1.0, 1e6, DEFAULT_PROP_CY, live));
  g_object_class_install_property (gobject_class, PROP_HFOV,
      g_param_spec_double ("hfov", "Horizontal field of view",
          "Horizontal field of view in degrees, for the default intrinsics "
          "fx = fy = (width/2)/tan(hfov/2), principal point at the frame centre",
          1.0, 179.0, DEFAULT_PROP_HFOV, live));
  g_object_class_install_property (gobject_class, PROP_CAMERA_MATRIX,
      g_param_spec_string ("camera-matrix", "Camera matrix",
          "Camera intrinsics overriding fx/fy/cx/cy/hfov: the OpenCV FileStorage text of "
          "cameracalibrate's 'settings' property, or 9 numbers row-major "
          "\"fx,0,cx;0,fy,cy;0,0,1\" (empty = unset)", DEFAULT_PROP_CAMERA_MATRIX, live));
  g_object_class_install_property (gobject_class, PROP_TARGET_DIAMETER,
      g_param_spec_double ("target-diameter", "Target diameter",
          "Real diameter of the (spherical) target in metres, for the distance f*D/(2r)",
          1e-4, 1e3, DEFAULT_PROP_TARGET_DIAMETER, live));
  g_object_class_install_property (gobject_class, PROP_WN,
      g_param_spec_double ("wn", "Natural frequency",
          "Desired closed-loop natural frequency in rad/s of the state-feedback phase "
          "(pole placement, z = exp(sT))", 0.01, 1000.0, DEFAULT_PROP_WN, live));
  g_object_class_install_property (gobject_class, PROP_ZETA,
      g_param_spec_double ("zeta", "Damping ratio",
          "Desired closed-loop damping ratio of the state-feedback phase", 0.01, 10.0,
          DEFAULT_PROP_ZETA, live));
  g_object_class_install_property (gobject_class, PROP_S_POLES,
      g_param_spec_string ("s-poles", "s-plane poles",
          "Two desired s-plane poles \"re,im;re,im\" (1/s; a real pair or a conjugate "
          "pair, re < 0) overriding wn/zeta; empty = use wn/zeta", DEFAULT_PROP_S_POLES,
          live));
  g_object_class_install_property (gobject_class, PROP_KP,
      g_param_spec_double ("kp", "PI proportional gain",
          "Proportional gain of the initialisation PI regulator, (deg/s) per degree",
          0.0, 1000.0, DEFAULT_PROP_KP, live));
  g_object_class_install_property (gobject_class, PROP_KI,
      g_param_spec_double ("ki", "PI integral gain",
          "Integral gain of the initialisation PI regulator, (deg/s) per degree-second",
          0.0, 1000.0, DEFAULT_PROP_KI, live));
  g_object_class_install_property (gobject_class, PROP_LMS_MU,
      g_param_spec_double ("lms-mu", "LMS step",
          "Normalised LMS step of the plant identification (0 < mu < 2); changing it "
          "restarts the identification", 0.001, 1.999, DEFAULT_PROP_LMS_MU, live));
  g_object_class_install_property (gobject_class, PROP_INIT_FRAMES,
      g_param_spec_int ("init-frames", "Initialisation frames",
          "Minimum number of frames in the PI + identification phase before the "
          "state feedback may take over", 1, 100000, DEFAULT_PROP_INIT_FRAMES, live));
  g_object_class_install_property (gobject_class, PROP_LOST_FRAMES,
      g_param_spec_int ("lost-frames", "Lost frames",
          "Frames without target after which the servo falls back to the PI phase",
          1, 100000, DEFAULT_PROP_LOST_FRAMES, live));
  g_object_class_install_property (gobject_class, PROP_PAN_MIN,
      g_param_spec_double ("pan-min", "Pan minimum", "Lowest pan angle commanded, degrees",
          -360.0, 360.0, DEFAULT_PROP_PAN_MIN, live));
  g_object_class_install_property (gobject_class, PROP_PAN_MAX,
      g_param_spec_double ("pan-max", "Pan maximum", "Highest pan angle commanded, degrees",
          -360.0, 360.0, DEFAULT_PROP_PAN_MAX, live));
  g_object_class_install_property (gobject_class, PROP_TILT_MIN,
      g_param_spec_double ("tilt-min", "Tilt minimum",
          "Lowest tilt angle commanded, degrees (+ up)", -180.0, 180.0,
          DEFAULT_PROP_TILT_MIN, live));
  g_object_class_install_property (gobject_class, PROP_TILT_MAX,
      g_param_spec_double ("tilt-max", "Tilt maximum",
          "Highest tilt angle commanded, degrees (+ up)", -180.0, 180.0,
          DEFAULT_PROP_TILT_MAX, live));
  g_object_class_install_property (gobject_class, PROP_MAX_PAN_RATE,
      g_param_spec_double ("max-pan-rate", "Maximum pan rate",
          "Largest pan rate commanded, deg/s", 0.01, 10000.0, DEFAULT_PROP_MAX_PAN_RATE,
          live));
  g_object_class_install_property (gobject_class, PROP_MAX_TILT_RATE,
      g_param_spec_double ("max-tilt-rate", "Maximum tilt rate",
          "Largest tilt rate commanded, deg/s", 0.01, 10000.0,
          DEFAULT_PROP_MAX_TILT_RATE, live));
  g_object_class_install_property (gobject_class, PROP_MODE,
      g_param_spec_enum ("mode", "Mode",
          "pan-tilt: servo the head; static: fixed camera, localisation only, nothing "
          "on the control pad", GST_TYPE_TARGET_SERVO_MODE, DEFAULT_PROP_MODE, live));
  g_object_class_install_property (gobject_class, PROP_COMMAND,
      g_param_spec_enum ("command", "Command type",
          "Commands sent on the control pad: vel (speeds, deg/s; suits the simulated "
          "head and Pelco-style heads) or abs (positions, deg)",
          GST_TYPE_TARGET_SERVO_COMMAND, DEFAULT_PROP_COMMAND, live));
  g_object_class_install_property (gobject_class, PROP_TELEMETRY,
      g_param_spec_string ("telemetry", "Telemetry file",
          "Path of a CSV file written with one row per frame (header first); empty = "
          "none. Opened when the element starts", DEFAULT_PROP_TELEMETRY,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_TELEMETRY_SPECIAL,
      g_param_spec_boolean ("telemetry-special-files", "Telemetry to special files",
          "Let telemetry be a device, FIFO or symlink (FALSE: only a regular file, "
          "never following a symlink)", DEFAULT_PROP_TELEMETRY_SPECIAL,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_MESSAGE_INTERVAL,
      g_param_spec_uint ("message-interval", "Message interval",
          "Post a \"targetservo\" element message every N frames (0 = never)",
          0, G_MAXUINT, DEFAULT_PROP_MESSAGE_INTERVAL, live));
  g_object_class_install_property (gobject_class, PROP_DISTANCE_TAU,
      g_param_spec_double ("distance-tau", "Distance filter time constant",
          "Time constant of the distance low-pass filter, seconds (0 = unfiltered)",
          0.0, 100.0, DEFAULT_PROP_DISTANCE_TAU, live));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_add_static_pad_template (element_class, &control_template);
  gst_element_class_set_static_metadata (element_class, "Target servo",
      "Filter/Analyzer/Video",
      "Two-phase pan-tilt visual servo (PI + identification, then Kalman observer "
      "and pole placement) and 3D target localisation from the target ROI meta. "
      "Messages, control pad: " CS_DOCDIR "/messages.md, control-pad.md",
      "colorservo developers");

  trans_class->start = GST_DEBUG_FUNCPTR (gst_target_servo_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_target_servo_stop);
  trans_class->set_caps = GST_DEBUG_FUNCPTR (gst_target_servo_set_caps);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_target_servo_sink_event);
  trans_class->transform_ip = GST_DEBUG_FUNCPTR (gst_target_servo_transform_ip);
  trans_class->transform_ip_on_passthrough = TRUE;
  trans_class->passthrough_on_same_caps = TRUE;

  gst_type_mark_as_plugin_api (GST_TYPE_TARGET_SERVO_MODE, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_TARGET_SERVO_COMMAND, 0);
}

static void
gst_target_servo_init (GstTargetServo * self)
{
  self->controlpad = gst_pad_new_from_static_template (&control_template, "control");
  gst_pad_set_event_function (self->controlpad,
      GST_DEBUG_FUNCPTR (gst_target_servo_control_event));
  gst_pad_set_activatemode_function (self->controlpad,
      GST_DEBUG_FUNCPTR (gst_target_servo_control_activate));
  gst_pad_use_fixed_caps (self->controlpad);
  gst_element_add_pad (GST_ELEMENT (self), self->controlpad);
  g_mutex_init (&self->qlock);
  g_cond_init (&self->qcond);
  g_queue_init (&self->queue);
  self->max_pan_rate = DEFAULT_PROP_MAX_PAN_RATE;
  self->max_tilt_rate = DEFAULT_PROP_MAX_TILT_RATE;
  gst_target_servo_make_pose (self);
  self->q_flushing = TRUE;

  self->fx = DEFAULT_PROP_FX;
  self->fy = DEFAULT_PROP_FY;
  self->cx = DEFAULT_PROP_CX;
  self->cy = DEFAULT_PROP_CY;
  self->hfov = DEFAULT_PROP_HFOV;
  self->camera_matrix = NULL;
  self->target_diameter = DEFAULT_PROP_TARGET_DIAMETER;
  self->wn = DEFAULT_PROP_WN;
  self->zeta = DEFAULT_PROP_ZETA;
  self->s_poles = NULL;
  self->kp = DEFAULT_PROP_KP;
  self->ki = DEFAULT_PROP_KI;
  self->lms_mu = DEFAULT_PROP_LMS_MU;
  self->init_frames = DEFAULT_PROP_INIT_FRAMES;
  self->lost_frames = DEFAULT_PROP_LOST_FRAMES;
  self->pan_min = DEFAULT_PROP_PAN_MIN;
  self->pan_max = DEFAULT_PROP_PAN_MAX;
  self->tilt_min = DEFAULT_PROP_TILT_MIN;
  self->tilt_max = DEFAULT_PROP_TILT_MAX;
  self->max_pan_rate = DEFAULT_PROP_MAX_PAN_RATE;
  self->max_tilt_rate = DEFAULT_PROP_MAX_TILT_RATE;
  self->mode = DEFAULT_PROP_MODE;
  self->command = DEFAULT_PROP_COMMAND;
  self->telemetry = NULL;
  self->message_interval = DEFAULT_PROP_MESSAGE_INTERVAL;
  self->distance_tau = DEFAULT_PROP_DISTANCE_TAU;
  self->dirty = TRUE;
  gst_segment_init (&self->segment, GST_FORMAT_UNDEFINED);

  gst_base_transform_set_in_place (GST_BASE_TRANSFORM (self), TRUE);
  gst_base_transform_set_passthrough (GST_BASE_TRANSFORM (self), TRUE);
}

static void
gst_target_servo_finalize (GObject * object)
{
  GstTargetServo *self = GST_TARGET_SERVO (object);
  g_free (self->camera_matrix);
  g_free (self->s_poles);
  g_free (self->telemetry);
  g_free (self->tele_path);
  cs_rowfile_close (self->tele);
  cs_servo_axis_destroy (self->pan);
  cs_servo_axis_destroy (self->tilt);
  cs_locate_destroy (self->loc);
  cs_pose_destroy (self->pose_pan);
  cs_pose_destroy (self->pose_tilt);
  gst_target_servo_clear_queue (self);
  g_mutex_clear (&self->qlock);
  g_cond_clear (&self->qcond);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_target_servo_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstTargetServo *self = GST_TARGET_SERVO (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_FX:
      self->fx = g_value_get_double (value);
      break;
    case PROP_FY:
      self->fy = g_value_get_double (value);
      break;
    case PROP_CX:
      self->cx = g_value_get_double (value);
      break;
    case PROP_CY:
      self->cy = g_value_get_double (value);
      break;
    case PROP_HFOV:
      self->hfov = g_value_get_double (value);
      break;
    case PROP_CAMERA_MATRIX:
      g_free (self->camera_matrix);
      self->camera_matrix = g_value_dup_string (value);
      break;
    case PROP_TARGET_DIAMETER:
      self->target_diameter = g_value_get_double (value);
      break;
    case PROP_WN:
      self->wn = g_value_get_double (value);
      break;
    case PROP_ZETA:
      self->zeta = g_value_get_double (value);
      break;
    case PROP_S_POLES:
      g_free (self->s_poles);
      self->s_poles = g_value_dup_string (value);
      break;
    case PROP_KP:
      self->kp = g_value_get_double (value);
      break;
    case PROP_KI:
      self->ki = g_value_get_double (value);
      break;
    case PROP_LMS_MU:
      self->lms_mu = g_value_get_double (value);
      break;
    case PROP_INIT_FRAMES:
      self->init_frames = g_value_get_int (value);
      break;
    case PROP_LOST_FRAMES:
      self->lost_frames = g_value_get_int (value);
      break;
    case PROP_PAN_MIN:
      self->pan_min = g_value_get_double (value);
      break;
    case PROP_PAN_MAX:
      self->pan_max = g_value_get_double (value);
      break;
    case PROP_TILT_MIN:
      self->tilt_min = g_value_get_double (value);
      break;
    case PROP_TILT_MAX:
      self->tilt_max = g_value_get_double (value);
      break;
    case PROP_MAX_PAN_RATE:
      self->max_pan_rate = g_value_get_double (value);
      break;
    case PROP_MAX_TILT_RATE:
      self->max_tilt_rate = g_value_get_double (value);
      break;
    case PROP_MODE:
      self->mode = g_value_get_enum (value);
      break;
    case PROP_COMMAND:
      self->command = g_value_get_enum (value);
      break;
    case PROP_TELEMETRY:
      g_free (self->telemetry);
      self->telemetry = g_value_dup_string (value);
      break;
    case PROP_TELEMETRY_SPECIAL:
      self->telemetry_special = g_value_get_boolean (value);
      break;
    case PROP_MESSAGE_INTERVAL:
      self->message_interval = g_value_get_uint (value);
      break;
    case PROP_DISTANCE_TAU:
      self->distance_tau = g_value_get_double (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  self->dirty = TRUE;
  GST_OBJECT_UNLOCK (self);
}

static void
gst_target_servo_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstTargetServo *self = GST_TARGET_SERVO (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_FX:
      g_value_set_double (value, self->fx);
      break;
    case PROP_FY:
      g_value_set_double (value, self->fy);
      break;
    case PROP_CX:
      g_value_set_double (value, self->cx);
      break;
    case PROP_CY:
      g_value_set_double (value, self->cy);
      break;
    case PROP_HFOV:
      g_value_set_double (value, self->hfov);
      break;
    case PROP_CAMERA_MATRIX:
      g_value_set_string (value, self->camera_matrix);
      break;
    case PROP_TARGET_DIAMETER:
      g_value_set_double (value, self->target_diameter);
      break;
    case PROP_WN:
      g_value_set_double (value, self->wn);
      break;
    case PROP_ZETA:
      g_value_set_double (value, self->zeta);
      break;
    case PROP_S_POLES:
      g_value_set_string (value, self->s_poles);
      break;
    case PROP_KP:
      g_value_set_double (value, self->kp);
      break;
    case PROP_KI:
      g_value_set_double (value, self->ki);
      break;
    case PROP_LMS_MU:
      g_value_set_double (value, self->lms_mu);
      break;
    case PROP_INIT_FRAMES:
      g_value_set_int (value, self->init_frames);
      break;
    case PROP_LOST_FRAMES:
      g_value_set_int (value, self->lost_frames);
      break;
    case PROP_PAN_MIN:
      g_value_set_double (value, self->pan_min);
      break;
    case PROP_PAN_MAX:
      g_value_set_double (value, self->pan_max);
      break;
    case PROP_TILT_MIN:
      g_value_set_double (value, self->tilt_min);
      break;
    case PROP_TILT_MAX:
      g_value_set_double (value, self->tilt_max);
      break;
    case PROP_MAX_PAN_RATE:
      g_value_set_double (value, self->max_pan_rate);
      break;
    case PROP_MAX_TILT_RATE:
      g_value_set_double (value, self->max_tilt_rate);
      break;
    case PROP_MODE:
      g_value_set_enum (value, self->mode);
      break;
    case PROP_COMMAND:
      g_value_set_enum (value, self->command);
      break;
    case PROP_TELEMETRY:
      g_value_set_string (value, self->telemetry);
      break;
    case PROP_TELEMETRY_SPECIAL:
      g_value_set_boolean (value, self->telemetry_special);
      break;
    case PROP_MESSAGE_INTERVAL:
      g_value_set_uint (value, self->message_interval);
      break;
    case PROP_DISTANCE_TAU:
      g_value_set_double (value, self->distance_tau);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}
