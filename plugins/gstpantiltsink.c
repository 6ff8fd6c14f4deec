/* colorservo — pantiltsink: writes pan-tilt commands to a real head.
 *
 * SECTION:element-pantiltsink
 * @title: pantiltsink
 *
 * Receives `application/x-pan-tilt` command lines (colorservo/ptcmd.h: one
 * `PTC1 seq=… mode=…` line per command, from targetservo's control pad or replayed by
 * filesrc in arbitrary chunks, reassembled here) and drives a pan-tilt head over a
 * serial port, TCP (ser2net-style raw socket) or UDP, speaking Pelco-D, Pelco-P, Sony
 * VISCA, VISCA over IP, FLIR/DP PTU ASCII or the Pololu Maestro compact protocol.
 *
 * Behaviour
 * - Latest command wins: render() only stores the newest command and returns; a writer
 *   thread sends it. A command that arrives before the previous one was sent replaces
 *   it (counted as overwritten), so there is never a growing queue.
 * - Soft limits and rate limits always hold, on every request ever sent: every command
 *   becomes a setpoint trajectory computed here — absolute/relative/home targets are
 *   clamped to [pan-min, pan-max] × [tilt-min, tilt-max] and approached at no more than
 *   max-pan-rate / max-tilt-rate; velocity commands are clamped to the rate limits and
 *   integrated into a setpoint that stops at the soft limits. The setpoint goes to the
 *   head as absolute positions at update-rate; no velocity is ever sent. A head that
 *   jumps to each setpoint (a digital PTZ) moves in those steps, and a servo reading
 *   its pose between frames sees a step's worth of error: give it an update-rate of 5×
 *   the frame rate or more (README, "A head this project did not write"). While the
 *   head's position is not known (no position reply yet, query-rate = 0, a head that
 *   does not answer) the setpoint starts from the pose dead-reckoned from the commands
 *   sent at no more than head-max-rate (colorservo/ptguard.h): the pose commanded last,
 *   or home (0, 0) clamped to the limits before any. Every request passes that guard
 *   last, which clamps it again.
 * - After connecting and after every reconnection the setpoints are held until the
 *   head's first position reply (at most 1 s or half reply-timeout; query-rate > 0),
 *   so the head moves on from where it really is within the rate limits, even if it
 *   was power-cycled or moved.
 * - A link fault (cannot connect, peer closed, write timeout) posts a
 *   GST_ELEMENT_WARNING once per outage (the very first connection is retried quietly
 *   every 100 ms for 1 s first: a simulator or ser2net starting beside the pipeline)
 *   and reconnects with exponential backoff
 *   (100 ms doubling to reconnect-max); the pipeline keeps PLAYING. With
 *   fault-is-error=true the fault is a GST_ELEMENT_ERROR (RESOURCE) instead.
 * - Position queries at query-rate: replies are posted as element messages and sent
 *   upstream as the "colorservo/head-pose" custom event (plugins/gstcsmeta.h) on the
 *   sink pad, for targetservo. Queries left unanswered for reply-timeout (3 s by
 *   default; a silent or mute peer, replies that never parse) are a link fault.
 * - A head that stops reading: when more than 128 bytes wait unsent in the OS (TCP
 *   send queue, serial output queue), setpoints and queries are dropped instead of
 *   queued (counted in stats "stale"; a warning and "pantiltsink-stale" once per
 *   episode), and the latest setpoint goes when the head reads again.
 * - Every wait is bounded (timeout for connect and write, ≤ 50 ms polls); flushing
 *   and state changes interrupt the writer (unlock/unlock_stop).
 * - EOS: a velocity is stopped; EOS is held (at most 10 s, interrupted by flushes)
 *   until the last command went out and its target was reached, so a replayed file
 *   that ends does not cut the last move short.
 *
 * Defaults: sync=false (commands apply as they arrive), async=false (a control sink does
 * not hold up preroll).
 *
 * Element messages
 * - "pantiltsink-pose", each position reply:
 *     pan, tilt (gdouble, deg); pan-rate, tilt-rate (gdouble, deg/s, difference of the
 *     last two replies); running-time (guint64, when the reply arrived,
 *     GST_CLOCK_TIME_NONE before PLAYING)
 * - "pantiltsink-clamped", at most twice a second while commands exceed the limits:
 *     requested-pan, requested-tilt, requested-pan-rate, requested-tilt-rate (gdouble,
 *     as received), pan, tilt, pan-rate, tilt-rate (gdouble, what will be used),
 *     count (guint64, clamped commands so far), timestamp, stream-time, running-time,
 *     duration (guint64, of the buffer that carried the command)
 * - "pantiltsink-link", on connect and on loss:
 *     connected (gboolean), device (string), reason (string, the system's error text
 *     when connected is FALSE), reconnects (guint64)
 * - "pantiltsink-link-down", once per outage (besides the warning), when the link
 *     cannot be opened or is lost (peer closed, write timeout, read error, queries
 *     unanswered for reply-timeout):
 *     device (string), reason (string, the system's error text), reconnects (guint64,
 *     reconnections so far)
 * - "pantiltsink-stale", once per episode of a head that does not read:
 *     device (string), pending (guint64, bytes not sent yet)
 * - "pantiltsink-link-up", on every connect, the first one included:
 *     device (string), reconnects (guint64, 0 on the first connect), down-time
 *     (guint64, ns the link was down before this connect; 0 on a first connect that
 *     never failed)
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=commands.ptc ! pantiltsink device=/dev/ttyUSB0 \
 *     protocol=pelco-d address=1 baud=9600 pan-min=-90 pan-max=90
 * gst-launch-1.0 pantiltsimsrc port=4000 ! … ! targetservo name=s … \
 *     s.control ! pantiltsink device=tcp://127.0.0.1:4000 protocol=pelco-d
 * … s.control ! pantiltsink protocol=onvif \
 *     device=http://192.168.1.64/onvif/ptz_service onvif-profile=Profile_1 \
 *     onvif-pan-range=180 onvif-tilt-range=90 head-max-rate=90
 * ]|
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <math.h>
#include <string.h>

#include "gstpantiltsink.h"
#include "gstcsmeta.h"

GST_DEBUG_CATEGORY_STATIC (gst_pan_tilt_sink_debug);
#define GST_CAT_DEFAULT gst_pan_tilt_sink_debug

#define DEFAULT_PROP_DEVICE NULL
#define DEFAULT_PROP_PROTOCOL CS_PTZ_PELCO_D
#define DEFAULT_PROP_ADDRESS 1
#define DEFAULT_PROP_BAUD 9600
#define DEFAULT_PROP_VISCA_MODEL CS_VISCA_GENERIC
#define DEFAULT_PROP_ONVIF_PROFILE "Profile_1"
#define DEFAULT_PROP_ONVIF_PAN_RANGE 180.0
#define DEFAULT_PROP_ONVIF_TILT_RANGE 90.0
#define DEFAULT_PROP_PAN_MIN -170.0
#define DEFAULT_PROP_PAN_MAX 170.0
#define DEFAULT_PROP_TILT_MIN -60.0
#define DEFAULT_PROP_TILT_MAX 60.0
#define DEFAULT_PROP_MAX_PAN_RATE 60.0
#define DEFAULT_PROP_MAX_TILT_RATE 60.0
#define DEFAULT_PROP_HEAD_MAX_RATE 60.0
#define DEFAULT_PROP_QUERY_RATE 5.0
#define DEFAULT_PROP_UPDATE_RATE 20.0
#define DEFAULT_PROP_TIMEOUT 500
#define DEFAULT_PROP_RECONNECT_MAX 2000
#define DEFAULT_PROP_FAULT_IS_ERROR FALSE
#define DEFAULT_PROP_REPLY_TIMEOUT 3000

#define RECONNECT_MIN_MS 100
#define UNANSWERED_WARN 10      /* position queries without a pose before a warning */
/* The first connection is retried quietly (every 100 ms) this long before it is an
 * outage: a simulator or ser2net starting beside the pipeline. */
#define FIRST_CONNECT_GRACE_US (1 * G_USEC_PER_SEC)
#define EOS_DRAIN_S 10
#define MAX_LINE_BYTES (4 * CS_PTCMD_MAX_LINE)
/* More than this many bytes not yet sent: the head is not reading, and a setpoint or
 * query is dropped instead of queued behind stale ones (latest wins). */
#define STALE_BYTES (2 * CS_PTZ_MAX_ENCODED)

enum
{
  PROP_0,
  PROP_DEVICE,
  PROP_PROTOCOL,
  PROP_ADDRESS,
  PROP_BAUD,
  PROP_VISCA_MODEL,
  PROP_ONVIF_PROFILE,
  PROP_ONVIF_PAN_RANGE,
  PROP_ONVIF_TILT_RANGE,
  PROP_PAN_MIN,
  PROP_PAN_MAX,
  PROP_TILT_MIN,
  PROP_TILT_MAX,
  PROP_MAX_PAN_RATE,
  PROP_MAX_TILT_RATE,
  PROP_HEAD_MAX_RATE,
  PROP_QUERY_RATE,
  PROP_UPDATE_RATE,
  PROP_TIMEOUT,
  PROP_RECONNECT_MAX,
  PROP_FAULT_IS_ERROR,
  PROP_REPLY_TIMEOUT,
  PROP_STATS,
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_CS_PAN_TILT_CAPS));

#define gst_pan_tilt_sink_parent_class parent_class
G_DEFINE_TYPE (GstPanTiltSink, gst_pan_tilt_sink, GST_TYPE_BASE_SINK);
GST_ELEMENT_REGISTER_DEFINE (pantiltsink, "pantiltsink", GST_RANK_NONE,
    GST_TYPE_PAN_TILT_SINK);

GType
gst_pan_tilt_sink_protocol_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {CS_PTZ_PELCO_D, "Pelco-D (7-byte frames, RS-485)", "pelco-d"},
    {CS_PTZ_PELCO_P, "Pelco-P (8-byte frames, RS-485)", "pelco-p"},
    {CS_PTZ_VISCA, "Sony VISCA (RS-232)", "visca"},
    {CS_PTZ_VISCA_IP, "Sony VISCA over IP (UDP 52381)", "visca-ip"},
    {CS_PTZ_FLIR_PTU, "FLIR / Directed Perception PTU ASCII", "flir-ptu"},
    {CS_PTZ_MAESTRO, "Pololu Maestro compact protocol (servos)", "maestro"},
    {CS_PTZ_ONVIF, "ONVIF PTZ service (IP cameras; SOAP over http://)", "onvif"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstPanTiltSinkProtocol", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

GType
gst_pan_tilt_sink_visca_model_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {CS_VISCA_GENERIC, "Generic VISCA PTZ (PTZOptics/Minrray class, 14.4 units/deg)",
        "generic"},
    {CS_VISCA_EVI_D70, "Sony EVI-D70 (13.33 units/deg)", "evi-d70"},
    {CS_VISCA_EVI_D30, "Sony EVI-D30/D31 (pan 8.8, tilt 12 units/deg)", "evi-d30"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstPanTiltSinkViscaModel", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

/* ---- helpers ---------------------------------------------------------------------- */

typedef struct {
  gdouble pan_min, pan_max, tilt_min, tilt_max;
  gdouble max_pan_rate, max_tilt_rate;
  gdouble query_rate, update_rate;
  gint timeout_ms, reconnect_max_ms, reply_timeout_ms;
  gdouble head_max_rate;
  gboolean fault_is_error;
} Limits;

static void
snapshot (GstPanTiltSink * self, Limits * l)
{
  GST_OBJECT_LOCK (self);
  l->pan_min = MIN (self->pan_min, self->pan_max);
  l->pan_max = MAX (self->pan_min, self->pan_max);
  l->tilt_min = MIN (self->tilt_min, self->tilt_max);
  l->tilt_max = MAX (self->tilt_min, self->tilt_max);
  l->max_pan_rate = self->max_pan_rate;
  l->max_tilt_rate = self->max_tilt_rate;
  l->query_rate = self->query_rate;
  l->update_rate = self->update_rate;
  l->timeout_ms = self->timeout_ms;
  l->reconnect_max_ms = self->reconnect_max_ms;
  l->reply_timeout_ms = self->reply_timeout_ms;
  l->head_max_rate = self->head_max_rate;
  l->fault_is_error = self->fault_is_error;
  GST_OBJECT_UNLOCK (self);
}

static gdouble
clampd (gdouble v, gdouble lo, gdouble hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

static gdouble
now_s (void)
{
  return g_get_monotonic_time () * 1e-6;
}

static void
guard_config (const Limits * l, cs_ptguard_config * c)
{
  cs_ptguard_config_default (c);
  c->pan_min = l->pan_min;
  c->pan_max = l->pan_max;
  c->tilt_min = l->tilt_min;
  c->tilt_max = l->tilt_max;
  c->pan_top_rate = c->tilt_top_rate = l->head_max_rate;
  c->reply_timeout = l->reply_timeout_ms * 1e-3;
}

/* The limits of this iteration, for every request that goes out. */
static void
guard_sync (GstPanTiltSink * self, const Limits * l)
{
  cs_ptguard_config c;
  guard_config (l, &c);
  cs_ptguard_configure (self->guard, &c);
}

static GstClockTime
current_running_time (GstPanTiltSink * self)
{
  GstClock *clock = gst_element_get_clock (GST_ELEMENT (self));
  GstClockTime rt = GST_CLOCK_TIME_NONE;
  if (clock) {
    GstClockTime now = gst_clock_get_time (clock);
    GstClockTime base = gst_element_get_base_time (GST_ELEMENT (self));
    if (GST_ELEMENT (self)->current_state == GST_STATE_PLAYING && now >= base)
      rt = now - base;
    gst_object_unref (clock);
  }
  return rt;
}

/* "pantiltsink-link" (both directions) plus the explicit "pantiltsink-link-down" /
 * "pantiltsink-link-up" messages; down_us: how long the link was down before this
 * connect (0 for the first connect and for a loss). */
static void
post_link_message (GstPanTiltSink * self, gboolean connected, const gchar * reason,
    gint64 down_us)
{
  guint64 n;
  g_mutex_lock (&self->lock);
  n = self->n_reconnects;
  g_mutex_unlock (&self->lock);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self),
          gst_structure_new ("pantiltsink-link", "connected", G_TYPE_BOOLEAN, connected,
              "device", G_TYPE_STRING, self->link_cfg.device,
              "reason", G_TYPE_STRING, reason ? reason : "",
              "reconnects", G_TYPE_UINT64, n, NULL)));
  GstStructure *s;
  if (connected)
    s = gst_structure_new ("pantiltsink-link-up",
        "device", G_TYPE_STRING, self->link_cfg.device,
        "reconnects", G_TYPE_UINT64, n,
        "down-time", G_TYPE_UINT64, (guint64) MAX (down_us, 0) * GST_USECOND, NULL);
  else
    s = gst_structure_new ("pantiltsink-link-down",
        "device", G_TYPE_STRING, self->link_cfg.device,
        "reason", G_TYPE_STRING, reason ? reason : "",
        "reconnects", G_TYPE_UINT64, n, NULL);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self), s));
}

/* Writes bytes; on a fault closes the link and returns FALSE. */
static gboolean
link_send (GstPanTiltSink * self, const uint8_t * b, size_t n, const Limits * lim,
    gchar ** fault)
{
  cs_link *l = self->link;       /* only this thread replaces it */
  if (!l || n == 0)
    return l != NULL;
  size_t written = 0;
  cs_status st = cs_link_write (l, b, n, lim->timeout_ms, &written);
  if (st == CS_ERR_STATE) {
    /* A flush or stop interrupted a write that had to wait (the peer is not reading):
     * a partly sent frame would desynchronise the head, so start over cleanly. */
    *fault = g_strdup_printf ("write interrupted after %zu of %zu bytes (peer not "
        "reading)", written, n);
    return FALSE;
  }
  if (st != CS_OK) {
    *fault = g_strdup_printf ("%s (%s)", cs_link_error (l), cs_strerror (st));
    return FALSE;
  }
  g_mutex_lock (&self->lock);
  self->n_writes++;
  g_mutex_unlock (&self->lock);
  return TRUE;
}

/* TRUE when more than STALE_BYTES wait unsent: the head is not reading. The first
 * time in an episode posts a warning and "pantiltsink-stale". */
static gboolean
link_backlogged (GstPanTiltSink * self)
{
  size_t pending = 0;
  if (!self->link || cs_link_pending (self->link, &pending) != CS_OK ||
      pending <= STALE_BYTES) {
    if (self->backlogged)
      GST_INFO_OBJECT (self, "the head reads its commands again");
    self->backlogged = FALSE;
    return FALSE;
  }
  if (!self->backlogged) {
    self->backlogged = TRUE;
    GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
        ("Pan-tilt head on %s is not reading its commands: stale commands are dropped",
            self->link_cfg.device), ("%zu bytes not sent yet; only the latest "
            "setpoint will go once the head reads again", pending));
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self),
            gst_structure_new ("pantiltsink-stale", "device", G_TYPE_STRING,
                self->link_cfg.device, "pending", G_TYPE_UINT64, (guint64) pending,
                NULL)));
  }
  return TRUE;
}

/* Sends a request through the guard (every request, so the soft limits hold on all of
 * them). A droppable one (setpoint, query) is not sent while the link is backlogged:
 * counted as stale, and the next setpoint is sent even if unchanged. */
static gboolean
send_request_full (GstPanTiltSink * self, const cs_ptz_request * r, gboolean droppable,
    const Limits * lim, gchar ** fault)
{
  uint8_t b[CS_PTZ_MAX_ENCODED];
  if (droppable && link_backlogged (self)) {
    if (r->type != CS_PTZ_REQ_QUERY) {
      g_mutex_lock (&self->lock);
      self->n_stale++;
      g_mutex_unlock (&self->lock);
      self->resend = TRUE;
    }
    return TRUE;
  }
  cs_ptz_request q = *r;
  cs_status st = cs_ptguard_filter (self->guard, now_s (), &q);
  if (st != CS_OK) {
    GST_WARNING_OBJECT (self, "request %d refused by the guard: %s", r->type,
        cs_strerror (st));
    return TRUE;
  }
  /* A VISCA-IP camera that reported a sequence-number error gets a reset first. */
  int m = cs_ptz_client_encode_resync (self->client, b, sizeof b);
  if (m > 0 && !link_send (self, b, (size_t) m, lim, fault))
    return FALSE;
  int n = cs_ptz_client_encode (self->client, &q, b, sizeof b);
  if (n < 0) {
    GST_WARNING_OBJECT (self, "cannot encode request %d for %s: %s", q.type,
        cs_ptz_protocol_name (self->ptz_cfg.protocol), cs_strerror (n));
    return TRUE;
  }
  if (q.type == CS_PTZ_REQ_GOTO)
    self->resend = FALSE;
  return link_send (self, b, (size_t) n, lim, fault);
}

static gboolean
send_request (GstPanTiltSink * self, const cs_ptz_request * r, const Limits * lim,
    gchar ** fault)
{
  return send_request_full (self, r, FALSE, lim, fault);
}

static gboolean
send_setpoint (GstPanTiltSink * self, const Limits * lim, gchar ** fault)
{
  cs_ptz_request r = {.type = CS_PTZ_REQ_GOTO,.pan = self->sp_pan,.tilt = self->sp_tilt,
    .pan_rate = self->motion == GST_PAN_TILT_SINK_VELOCITY ? fabs (self->rate_pan) :
        self->rate_pan,
    .tilt_rate = self->motion == GST_PAN_TILT_SINK_VELOCITY ? fabs (self->rate_tilt) :
        self->rate_tilt
  };
  if (r.pan_rate <= 0)
    r.pan_rate = lim->max_pan_rate;
  if (r.tilt_rate <= 0)
    r.tilt_rate = lim->max_tilt_rate;
  return send_request_full (self, &r, TRUE, lim, fault);
}

/* The head has not said where it is: the setpoint starts at the guard's dead-reckoned
 * pose (the pose commanded last, or home clamped to the limits). */
static void
sp_from_guard (GstPanTiltSink * self, const Limits * lim)
{
  cs_ptguard_pose gp;
  cs_ptguard_get_pose (self->guard, now_s (), &gp);
  self->sp_pan = clampd (gp.pan, lim->pan_min, lim->pan_max);
  self->sp_tilt = clampd (gp.tilt, lim->tilt_min, lim->tilt_max);
  self->have_sp = TRUE;
}

/* Starts slewing or turning the setpoint: it starts from the head's pose if there is
 * none yet. Resuming from rest, the setpoint moves from now on (no credit for the idle
 * time, so the rate limit holds over any interval); between slewing and velocity the
 * clock just runs on. */
static void
start_motion (GstPanTiltSink * self, GstPanTiltSinkMotion motion)
{
  if (!self->have_sp) {
    self->sp_pan = self->pose_pan;
    self->sp_tilt = self->pose_tilt;
    self->have_sp = TRUE;
  }
  if (self->motion == GST_PAN_TILT_SINK_IDLE)
    self->last_update_us = g_get_monotonic_time ();
  self->motion = motion;
}

/* Turns a received command into the motion state (writer thread). Returns FALSE on a
 * link fault. */
static gboolean
apply_command (GstPanTiltSink * self, const cs_ptcmd * c, const Limits * lim,
    gchar ** fault)
{
  gboolean known = self->have_sp || self->have_pose;
  cs_ptguard_pose gp;
  cs_ptguard_get_pose (self->guard, now_s (), &gp);
  gdouble base_pan = self->have_sp ? self->sp_pan : known ? self->pose_pan : gp.cmd_pan;
  gdouble base_tilt = self->have_sp ? self->sp_tilt : known ? self->pose_tilt :
      gp.cmd_tilt;
  if (self->await_pose_until_us) {
    /* Waiting for the head's position: remember the command, send nothing yet. */
    switch (c->mode) {
      case CS_PTCMD_ABS:
      case CS_PTCMD_REL:
      case CS_PTCMD_HOME:
        self->tgt_pan = clampd (c->mode == CS_PTCMD_HOME ? 0.0 : c->pan +
            (c->mode == CS_PTCMD_REL ? base_pan : 0.0), lim->pan_min, lim->pan_max);
        self->tgt_tilt = clampd (c->mode == CS_PTCMD_HOME ? 0.0 : c->tilt +
            (c->mode == CS_PTCMD_REL ? base_tilt : 0.0), lim->tilt_min, lim->tilt_max);
        self->rate_pan = c->pan_rate > 0 && c->mode == CS_PTCMD_ABS ?
            MIN (c->pan_rate, lim->max_pan_rate) : lim->max_pan_rate;
        self->rate_tilt = c->tilt_rate > 0 && c->mode == CS_PTCMD_ABS ?
            MIN (c->tilt_rate, lim->max_tilt_rate) : lim->max_tilt_rate;
        self->motion = GST_PAN_TILT_SINK_SLEW;
        break;
      case CS_PTCMD_VEL:
        self->rate_pan = clampd (c->pan_rate, -lim->max_pan_rate, lim->max_pan_rate);
        self->rate_tilt = clampd (c->tilt_rate, -lim->max_tilt_rate, lim->max_tilt_rate);
        self->motion = GST_PAN_TILT_SINK_VELOCITY;
        break;
      default:
        /* Stop: hold wherever the head turns out to be. */
        self->have_sp = FALSE;
        self->motion = GST_PAN_TILT_SINK_IDLE;
        break;
    }
    return TRUE;
  }
  switch (c->mode) {
    case CS_PTCMD_ABS:
    case CS_PTCMD_REL:
    case CS_PTCMD_HOME:{
      gdouble p = c->pan, t = c->tilt;
      if (c->mode == CS_PTCMD_HOME)
        p = t = 0.0;
      if (c->mode == CS_PTCMD_REL) {
        p += base_pan;
        t += base_tilt;
      }
      self->tgt_pan = clampd (p, lim->pan_min, lim->pan_max);
      self->tgt_tilt = clampd (t, lim->tilt_min, lim->tilt_max);
      self->rate_pan = c->pan_rate > 0 && c->mode == CS_PTCMD_ABS ?
          MIN (c->pan_rate, lim->max_pan_rate) : lim->max_pan_rate;
      self->rate_tilt = c->tilt_rate > 0 && c->mode == CS_PTCMD_ABS ?
          MIN (c->tilt_rate, lim->max_tilt_rate) : lim->max_tilt_rate;
      if (!known)
        sp_from_guard (self, lim);
      start_motion (self, GST_PAN_TILT_SINK_SLEW);
      return TRUE;
    }
    case CS_PTCMD_VEL:
      self->rate_pan = clampd (c->pan_rate, -lim->max_pan_rate, lim->max_pan_rate);
      self->rate_tilt = clampd (c->tilt_rate, -lim->max_tilt_rate, lim->max_tilt_rate);
      if (!known)
        sp_from_guard (self, lim);
      start_motion (self, GST_PAN_TILT_SINK_VELOCITY);
      return TRUE;
    case CS_PTCMD_STOP:
    default:
      self->motion = GST_PAN_TILT_SINK_IDLE;
      if (!self->have_sp) {
        /* Nothing commanded yet: stop where the head is (the guard's pose). */
        cs_ptz_request r = {.type = CS_PTZ_REQ_STOP };
        return send_request (self, &r, lim, fault);
      }
      /* the setpoint holds */
      return TRUE;
  }
}

/* Advances the setpoint trajectory and sends it (writer thread). */
static gboolean
update_setpoint (GstPanTiltSink * self, const Limits * lim, gint64 now, gboolean force,
    gchar ** fault)
{
  if (self->await_pose_until_us) {
    if (now < self->await_pose_until_us)
      return TRUE;               /* hold until the head says where it is */
    /* No position reply in time: go on from the guard's dead-reckoned pose. */
    GST_INFO_OBJECT (self, "no position reply after connecting; dead-reckoning");
    self->await_pose_until_us = 0;
    force = TRUE;
    if (!self->have_sp && self->motion != GST_PAN_TILT_SINK_IDLE) {
      sp_from_guard (self, lim);
      self->last_update_us = now;
    }
  }
  if (!self->have_sp)
    return TRUE;
  force |= self->resend;
  gdouble period = 1.0 / MAX (lim->update_rate, 0.1);
  gdouble dt = (now - self->last_update_us) * 1e-6;
  if (!force && self->motion == GST_PAN_TILT_SINK_IDLE)
    return TRUE;
  if (!force && dt < period * 0.999)
    return TRUE;
  dt = clampd (dt, 0.0, 1.5 * period);
  gdouble op = self->sp_pan, ot = self->sp_tilt;
  if (self->motion == GST_PAN_TILT_SINK_SLEW) {
    gdouble tp = clampd (self->tgt_pan, lim->pan_min, lim->pan_max);
    gdouble tt = clampd (self->tgt_tilt, lim->tilt_min, lim->tilt_max);
    gdouble mp = MIN (self->rate_pan, lim->max_pan_rate) * dt;
    gdouble mt = MIN (self->rate_tilt, lim->max_tilt_rate) * dt;
    self->sp_pan += clampd (tp - self->sp_pan, -mp, mp);
    self->sp_tilt += clampd (tt - self->sp_tilt, -mt, mt);
    if (fabs (self->sp_pan - tp) < 1e-9 && fabs (self->sp_tilt - tt) < 1e-9)
      self->motion = GST_PAN_TILT_SINK_IDLE;
  } else if (self->motion == GST_PAN_TILT_SINK_VELOCITY) {
    self->sp_pan += clampd (self->rate_pan, -lim->max_pan_rate, lim->max_pan_rate) * dt;
    self->sp_tilt += clampd (self->rate_tilt, -lim->max_tilt_rate, lim->max_tilt_rate) * dt;
  }
  self->sp_pan = clampd (self->sp_pan, lim->pan_min, lim->pan_max);
  self->sp_tilt = clampd (self->sp_tilt, lim->tilt_min, lim->tilt_max);
  self->last_update_us = now;
  if (!force && fabs (op - self->sp_pan) < 1e-6 && fabs (ot - self->sp_tilt) < 1e-6)
    return TRUE;
  return send_setpoint (self, lim, fault);
}

static void
handle_replies (GstPanTiltSink * self, const uint8_t * b, size_t n)
{
  cs_ptz_client_feed (self->client, b, n);
  cs_ptz_feedback fb;
  guint32 seq;
  cs_ptz_client_feedback (self->client, &fb, &seq);
  if (fb.n_errors != self->n_head_errors) {
    GST_WARNING_OBJECT (self, "head replied with an error (%u so far): %s", fb.n_errors,
        fb.last_error_text);
    self->n_head_errors = fb.n_errors;
  }
  if (seq == self->pose_seq)
    return;
  self->pose_seq = seq;
  gint64 now = g_get_monotonic_time ();
  GstCsHeadPose pose = {.pan = fb.pan,.tilt = fb.tilt };
  if (self->have_pose && now > self->pose_time_us) {
    gdouble dt = (now - self->pose_time_us) * 1e-6;
    pose.pan_rate = (fb.pan - self->pose_pan) / dt;
    pose.tilt_rate = (fb.tilt - self->pose_tilt) / dt;
  }
  self->pose_pan = fb.pan;
  self->pose_tilt = fb.tilt;
  self->pose_time_us = now;
  cs_ptguard_report (self->guard, now * 1e-6, fb.pan, fb.tilt);
  if (self->await_pose_until_us) {
    /* The head's position after (re)connecting: move on from there, within the rate
     * limits, to the target (or back to the setpoint it had before). */
    self->await_pose_until_us = 0;
    if (self->motion == GST_PAN_TILT_SINK_IDLE && self->have_sp) {
      self->tgt_pan = self->sp_pan;
      self->tgt_tilt = self->sp_tilt;
      self->motion = GST_PAN_TILT_SINK_SLEW;
    }
    self->sp_pan = fb.pan;
    self->sp_tilt = fb.tilt;
    self->have_sp = TRUE;
    self->last_update_us = now;
  } else if (!self->have_pose && self->motion == GST_PAN_TILT_SINK_VELOCITY) {
    /* Now known: the velocity goes on from where the head really is. */
    Limits lim;
    snapshot (self, &lim);
    self->sp_pan = clampd (fb.pan, lim.pan_min, lim.pan_max);
    self->sp_tilt = clampd (fb.tilt, lim.tilt_min, lim.tilt_max);
    self->have_sp = TRUE;
    self->last_update_us = now;
  }
  self->have_pose = TRUE;
  pose.running_time = current_running_time (self);
  GST_LOG_OBJECT (self, "pose %.3f %.3f", pose.pan, pose.tilt);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self),
          gst_structure_new ("pantiltsink-pose", "pan", G_TYPE_DOUBLE, pose.pan,
              "tilt", G_TYPE_DOUBLE, pose.tilt, "pan-rate", G_TYPE_DOUBLE, pose.pan_rate,
              "tilt-rate", G_TYPE_DOUBLE, pose.tilt_rate, "running-time", G_TYPE_UINT64,
              pose.running_time, NULL)));
  gst_pad_push_event (GST_BASE_SINK_PAD (self), gst_cs_head_pose_event_new (&pose));
}

static gboolean
try_connect (GstPanTiltSink * self, const Limits * lim, gchar ** fault)
{
  cs_link *l = NULL;
  char err[256];
  self->link_cfg.connect_timeout_ms = MAX (lim->timeout_ms, 1);
  cs_status st = cs_link_open (&self->link_cfg, &l, err, sizeof err);
  if (st != CS_OK) {
    *fault = g_strdup_printf ("%s (%s)", err, cs_strerror (st));
    return FALSE;
  }
  g_mutex_lock (&self->lock);
  self->link = l;
  if (self->flushing || self->quit)
    cs_link_interrupt (l);
  g_mutex_unlock (&self->lock);
  cs_ptz_client_reset (self->client);
  cs_ptguard_relink (self->guard, now_s ());
  self->backlogged = FALSE;
  self->have_pose = FALSE;
  self->next_query_us = 0;
  /* hold for the first reply at most 1 s, and well within reply-timeout */
  gint64 hold_us = G_USEC_PER_SEC;
  if (lim->reply_timeout_ms > 0)
    hold_us = MIN (hold_us, (gint64) lim->reply_timeout_ms * 500);
  self->await_pose_until_us = lim->query_rate > 0 ? g_get_monotonic_time () + hold_us : 0;
  uint8_t b[CS_PTZ_MAX_ENCODED];
  int n = cs_ptz_client_encode_init (self->client, b, sizeof b);
  if (n > 0 && !link_send (self, b, (size_t) n, lim, fault))
    return FALSE;
  return TRUE;
}

static void
drop_link (GstPanTiltSink * self)
{
  g_mutex_lock (&self->lock);
  cs_link *l = self->link;
  self->link = NULL;
  g_mutex_unlock (&self->lock);
  cs_link_close (l);
}

static gpointer
writer_thread (gpointer data)
{
  GstPanTiltSink *self = data;
  gint backoff = RECONNECT_MIN_MS;
  gint64 next_connect = 0;
  gboolean outage_reported = FALSE, ever_connected;
  gint64 connected_at = g_get_monotonic_time ();
  const gint64 started_at = connected_at;
  gint64 down_at = 0;                          /* when the current outage began */
  Limits lim;

  g_mutex_lock (&self->lock);
  ever_connected = self->link != NULL;         /* start() may have connected already */
  g_mutex_unlock (&self->lock);

  for (;;) {
    cs_ptcmd cmd;
    gboolean have_cmd = FALSE;
    gchar *fault = NULL;
    snapshot (self, &lim);
    guard_sync (self, &lim);
    gint64 now = g_get_monotonic_time ();

    g_mutex_lock (&self->lock);
    if (self->quit) {
      self->busy = FALSE;
      g_cond_broadcast (&self->cond);
      g_mutex_unlock (&self->lock);
      break;
    }
    if (self->have_cmd && !self->flushing) {
      cmd = self->cmd;
      have_cmd = TRUE;
      self->have_cmd = FALSE;
    }
    self->busy = self->link != NULL && (have_cmd ||
        self->motion == GST_PAN_TILT_SINK_SLEW || self->await_pose_until_us != 0);
    g_cond_broadcast (&self->cond);
    gboolean flushing = self->flushing;
    gboolean up = self->link != NULL;
    if (!up && now < next_connect && !have_cmd) {
      g_cond_wait_until (&self->cond, &self->lock, next_connect);
      g_mutex_unlock (&self->lock);
      continue;
    }
    g_mutex_unlock (&self->lock);

    if (!up) {
      if (now < next_connect) {
        /* Link down: remember the command so the head gets it on reconnect. */
        if (have_cmd)
          apply_command (self, &cmd, &lim, &fault);
        g_free (fault);
        continue;
      }
      if (!try_connect (self, &lim, &fault)) {
        drop_link (self);
        if (lim.fault_is_error) {
          GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ_WRITE,
              ("Could not open pan-tilt link %s", self->link_cfg.device), ("%s", fault));
          g_free (fault);
          break;
        }
        gboolean grace = !ever_connected &&
            g_get_monotonic_time () - started_at < FIRST_CONNECT_GRACE_US;
        if (!outage_reported && !grace) {
          outage_reported = TRUE;
          GST_ELEMENT_WARNING (self, RESOURCE, OPEN_READ_WRITE,
              ("Could not open pan-tilt link %s, retrying", self->link_cfg.device),
              ("%s", fault));
          down_at = g_get_monotonic_time ();
          post_link_message (self, FALSE, fault, 0);
        }
        if (grace)
          backoff = RECONNECT_MIN_MS;
        GST_DEBUG_OBJECT (self, "connect failed: %s; next try in %d ms", fault, backoff);
        g_clear_pointer (&fault, g_free);
        next_connect = g_get_monotonic_time () + (gint64) backoff * 1000;
        backoff = MIN (backoff * 2, MAX (lim.reconnect_max_ms, RECONNECT_MIN_MS));
        if (have_cmd)
          apply_command (self, &cmd, &lim, &fault);
        g_free (fault);
        fault = NULL;
        continue;
      }
      g_mutex_lock (&self->lock);
      if (ever_connected)
        self->n_reconnects++;
      g_mutex_unlock (&self->lock);
      ever_connected = TRUE;
      outage_reported = FALSE;
      connected_at = g_get_monotonic_time ();
      GST_INFO_OBJECT (self, "link %s up", self->link_cfg.device);
      post_link_message (self, TRUE, NULL,
          down_at ? g_get_monotonic_time () - down_at : 0);
      down_at = 0;
      /* Re-send where the head should be (it may have been power-cycled). */
      if (self->have_sp && !update_setpoint (self, &lim, g_get_monotonic_time (), TRUE, &fault))
        goto link_fault;
      continue;
    }

    now = g_get_monotonic_time ();
    if (have_cmd && !apply_command (self, &cmd, &lim, &fault))
      goto link_fault;
    if (!flushing && !update_setpoint (self, &lim, now, have_cmd, &fault))
      goto link_fault;
    if (!flushing && lim.query_rate > 0 && now >= self->next_query_us) {
      cs_ptz_request q = {.type = CS_PTZ_REQ_QUERY };
      self->next_query_us = now + (gint64) (1e6 / lim.query_rate);
      if (!send_request_full (self, &q, TRUE, &lim, &fault))
        goto link_fault;
      cs_ptz_feedback qfb;
      cs_ptz_client_feedback (self->client, &qfb, NULL);
      if (qfb.n_unanswered >= UNANSWERED_WARN && !self->warned_unanswered) {
        GST_WARNING_OBJECT (self, "%u position queries unanswered: the head gives no "
            "pose feedback (late replies are still taken)", qfb.n_unanswered);
        self->warned_unanswered = TRUE;
      }
    }
    /* Queries unanswered for reply-timeout: a head that is not there any more. */
    if (!flushing && cs_ptguard_check (self->guard, now_s ()) == CS_ERR_TIMEOUT) {
      fault = g_strdup_printf ("no reply to position queries for %d ms (reply-timeout)",
          lim.reply_timeout_ms);
      goto link_fault;
    }

    /* Wait for replies until the next thing to do (≤ 50 ms; new commands, flushes and
     * stop interrupt the wait). */
    {
      gint64 deadline = now + 50000;
      if (self->motion == GST_PAN_TILT_SINK_SLEW || self->motion == GST_PAN_TILT_SINK_VELOCITY)
        deadline = MIN (deadline, self->last_update_us +
            (gint64) (1e6 / MAX (lim.update_rate, 0.1)));
      if (lim.query_rate > 0)
        deadline = MIN (deadline, self->next_query_us);
      gint wait_ms = (gint) ((deadline - g_get_monotonic_time () + 999) / 1000);
      wait_ms = CLAMP (wait_ms, 0, 50);
      uint8_t in[512];
      size_t got = 0;
      cs_status st = cs_link_read (self->link, in, sizeof in, &got, wait_ms);
      if (st == CS_OK) {
        handle_replies (self, in, got);
      } else if (st == CS_ERR_STATE) {
        cs_link_clear_interrupt (self->link);
      } else if (st != CS_ERR_TIMEOUT) {
        fault = g_strdup_printf ("%s (%s)", cs_link_error (self->link), cs_strerror (st));
        goto link_fault;
      }
    }
    continue;

  link_fault:
    GST_DEBUG_OBJECT (self, "link fault: %s", fault);
    drop_link (self);
    if (lim.fault_is_error) {
      GST_ELEMENT_ERROR (self, RESOURCE, WRITE,
          ("Pan-tilt link %s failed", self->link_cfg.device), ("%s", fault));
      g_free (fault);
      break;
    }
    if (!outage_reported) {
      outage_reported = TRUE;
      GST_ELEMENT_WARNING (self, RESOURCE, WRITE,
          ("Pan-tilt link %s lost, reconnecting", self->link_cfg.device), ("%s", fault));
      down_at = g_get_monotonic_time ();
      post_link_message (self, FALSE, fault, 0);
    }
    g_free (fault);
    /* A link that worked for a while retries fast; one that fails right after each
     * connect (a peer that accepts and never reads) keeps backing off. */
    if (g_get_monotonic_time () - connected_at > 2 * G_USEC_PER_SEC)
      backoff = RECONNECT_MIN_MS;
    next_connect = g_get_monotonic_time () + (gint64) backoff * 1000;
    backoff = MIN (backoff * 2, MAX (lim.reconnect_max_ms, RECONNECT_MIN_MS));
  }

  /* Leaving: nothing to stop, every request sent was a position within the limits. */
  return NULL;
}

/* Parses complete lines from the reassembly buffer; returns TRUE with the last valid
 * command in *out. */
static gboolean
take_lines (GstPanTiltSink * self, cs_ptcmd * out)
{
  gboolean have = FALSE;
  guint start = 0;
  for (guint i = 0; i < self->line->len; i++) {
    if (self->line->data[i] != '\n')
      continue;
    guint len = i - start;
    const char *l = (const char *) self->line->data + start;
    if (self->line_overflow) {
      self->line_overflow = FALSE;           /* the tail of an over-long line */
    } else if (len > 0 && !(len == 1 && l[0] == '\r')) {
      cs_ptcmd c;
      cs_status st = cs_ptcmd_parse (l, len, &c);
      if (st == CS_OK) {
        *out = c;
        have = TRUE;
      } else {
        if (self->n_bad_lines++ == 0) {
          /* A bounded copy: GStreamer's printf runs strlen() on a "%.*s" argument, and
           * the line is not NUL-terminated (ASan: heap-buffer-overflow). */
          gchar *shown = g_strndup (l, MIN (len, 80));
          GST_ELEMENT_WARNING (self, STREAM, DECODE, ("Invalid pan-tilt command line"),
              ("'%s': %s (further bad lines are only logged)", shown, cs_strerror (st)));
          g_free (shown);
        }
        GST_DEBUG_OBJECT (self, "bad line: %s", cs_strerror (st));
      }
    }
    start = i + 1;
  }
  if (start > 0)
    g_byte_array_remove_range (self->line, 0, start);
  if (self->line->len > MAX_LINE_BYTES) {
    /* No newline in sight: drop it, and skip up to the next newline. */
    GST_WARNING_OBJECT (self, "dropping %u bytes without a newline", self->line->len);
    g_byte_array_set_size (self->line, 0);
    self->line_overflow = TRUE;
    self->n_bad_lines++;
  }
  return have;
}

static void
report_clamp (GstPanTiltSink * self, GstBuffer * buf, const cs_ptcmd * in,
    const cs_ptcmd * out)
{
  self->n_clamped++;
  GST_DEBUG_OBJECT (self, "command clamped: %.2f,%.2f → %.2f,%.2f", in->pan, in->tilt,
      out->pan, out->tilt);
  gint64 now = g_get_monotonic_time ();
  if (self->last_clamp_msg != GST_CLOCK_TIME_NONE &&
      now - (gint64) self->last_clamp_msg < 500000)
    return;
  self->last_clamp_msg = (GstClockTime) now;
  GstBaseSink *bs = GST_BASE_SINK (self);
  GstClockTime ts = GST_BUFFER_PTS (buf), st = GST_CLOCK_TIME_NONE, rt = GST_CLOCK_TIME_NONE;
  GST_OBJECT_LOCK (self);
  if (GST_CLOCK_TIME_IS_VALID (ts) && bs->segment.format == GST_FORMAT_TIME) {
    st = gst_segment_to_stream_time (&bs->segment, GST_FORMAT_TIME, ts);
    rt = gst_segment_to_running_time (&bs->segment, GST_FORMAT_TIME, ts);
  }
  GST_OBJECT_UNLOCK (self);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self),
          gst_structure_new ("pantiltsink-clamped",
              "requested-pan", G_TYPE_DOUBLE, in->pan,
              "requested-tilt", G_TYPE_DOUBLE, in->tilt,
              "requested-pan-rate", G_TYPE_DOUBLE, in->pan_rate,
              "requested-tilt-rate", G_TYPE_DOUBLE, in->tilt_rate,
              "pan", G_TYPE_DOUBLE, out->pan, "tilt", G_TYPE_DOUBLE, out->tilt,
              "pan-rate", G_TYPE_DOUBLE, out->pan_rate,
              "tilt-rate", G_TYPE_DOUBLE, out->tilt_rate,
              "count", G_TYPE_UINT64, self->n_clamped,
              "timestamp", G_TYPE_UINT64, ts, "stream-time", G_TYPE_UINT64, st,
              "running-time", G_TYPE_UINT64, rt,
              "duration", G_TYPE_UINT64, GST_BUFFER_DURATION (buf), NULL)));
}

/* Clamps an incoming command to the limits (for the report; the writer clamps again
 * against the limits current when it moves). */
static gboolean
clamp_command (GstPanTiltSink * self, cs_ptcmd * c)
{
  Limits l;
  snapshot (self, &l);
  cs_ptcmd o = *c;
  if (c->mode == CS_PTCMD_ABS) {
    o.pan = clampd (c->pan, l.pan_min, l.pan_max);
    o.tilt = clampd (c->tilt, l.tilt_min, l.tilt_max);
  }
  if (c->mode == CS_PTCMD_ABS || c->mode == CS_PTCMD_VEL) {
    gdouble pr = c->mode == CS_PTCMD_ABS ? fabs (c->pan_rate) : c->pan_rate;
    gdouble tr = c->mode == CS_PTCMD_ABS ? fabs (c->tilt_rate) : c->tilt_rate;
    o.pan_rate = clampd (pr, -l.max_pan_rate, l.max_pan_rate);
    o.tilt_rate = clampd (tr, -l.max_tilt_rate, l.max_tilt_rate);
  }
  gboolean changed = o.pan != c->pan || o.tilt != c->tilt || o.pan_rate != c->pan_rate ||
      o.tilt_rate != c->tilt_rate;
  *c = o;
  return changed;
}

/* ---- vfuncs ----------------------------------------------------------------------- */

static gboolean
gst_pan_tilt_sink_start (GstBaseSink * bsink)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (bsink);
  gchar *device;
  cs_ptz_protocol proto;
  gint address, baud;
  gdouble head_rate;
  cs_visca_model visca_model;
  cs_link_kind kind;

  GST_OBJECT_LOCK (self);
  device = g_strdup (self->device);
  proto = self->protocol;
  address = self->address;
  baud = self->baud;
  head_rate = self->head_max_rate;
  visca_model = self->visca_model;
  gchar onvif_profile[sizeof self->ptz_cfg.onvif_profile];
  const gboolean profile_fits = g_strlcpy (onvif_profile, self->onvif_profile ?
      self->onvif_profile : "", sizeof onvif_profile) < sizeof onvif_profile;
  const gdouble onvif_pan_range = self->onvif_pan_range;
  const gdouble onvif_tilt_range = self->onvif_tilt_range;
  GST_OBJECT_UNLOCK (self);

  if (!device || !device[0])
    goto no_device;

  g_free ((gchar *) self->link_cfg.device);    /* the previous start's; defaults clear it */
  cs_link_config_default (&self->link_cfg);
  self->link_cfg.device = device;
  self->link_cfg.baud = baud;
  if (cs_link_config_check (&self->link_cfg, NULL) != CS_OK)
    goto bad_device;

  cs_ptz_config_default (proto, &self->ptz_cfg);
  self->ptz_cfg.address = address;
  self->ptz_cfg.pan_max_rate = self->ptz_cfg.tilt_max_rate = head_rate;
  self->ptz_cfg.visca_model = visca_model;
  memcpy (self->ptz_cfg.onvif_profile, onvif_profile, sizeof onvif_profile);
  self->ptz_cfg.onvif_pan_range = onvif_pan_range;
  self->ptz_cfg.onvif_tilt_range = onvif_tilt_range;
  if ((proto == CS_PTZ_ONVIF) != (cs_link_config_check (&self->link_cfg, &kind) == CS_OK &&
          kind == CS_LINK_HTTP))
    goto bad_transport;
  if (!profile_fits || cs_ptz_client_create (&self->ptz_cfg, &self->client) != CS_OK)
    goto bad_protocol;
  {
    Limits lim;
    cs_ptguard_config gc;
    snapshot (self, &lim);
    guard_config (&lim, &gc);
    if (cs_ptguard_create (&gc, &self->guard) != CS_OK) {
      GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid soft limits or rates"),
          (NULL));
      goto open_failed;
    }
  }

  self->motion = GST_PAN_TILT_SINK_IDLE;
  self->have_sp = self->have_pose = FALSE;
  self->pose_seq = 0;
  self->resend = self->backlogged = FALSE;
  self->next_query_us = 0;
  self->await_pose_until_us = 0;
  self->n_bad_lines = self->n_clamped = 0;
  self->last_clamp_msg = GST_CLOCK_TIME_NONE;
  self->line_overflow = FALSE;
  g_byte_array_set_size (self->line, 0);
  self->quit = self->flushing = self->have_cmd = self->busy = FALSE;
  self->last_mode = CS_PTCMD_STOP;
  self->n_commands = self->n_overwritten = self->n_writes = self->n_reconnects = 0;
  self->n_stale = 0;

  /* Open now; a head that is not there yet (a simulator that starts after us, a
   * cable) is retried by the writer unless fault-is-error. */
  {
    Limits lim;
    gchar *fault = NULL;
    snapshot (self, &lim);
    if (!try_connect (self, &lim, &fault)) {
      drop_link (self);
      if (lim.fault_is_error) {
        GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ_WRITE,
            ("Could not open pan-tilt link %s", device), ("%s", fault));
        g_free (fault);
        goto open_failed;
      }
      GST_INFO_OBJECT (self, "initial open failed (%s); the writer retries", fault);
      g_free (fault);
    } else {
      post_link_message (self, TRUE, NULL, 0);
    }
  }

  self->thread = g_thread_try_new ("pantiltsink", writer_thread, self, NULL);
  if (!self->thread)
    goto no_thread;
  return TRUE;

no_device:
  GST_ELEMENT_ERROR (self, RESOURCE, NOT_FOUND, ("No device set"),
      ("set device= to a serial port path, tcp://host:port, udp://host:port or "
          "http://host:port/path (onvif)"));
  g_free (device);
  return FALSE;
bad_device:
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid device '%s'", device),
      ("expected a serial port path (with a standard baud rate, %d given), "
          "tcp://host:port, udp://host:port or http://host:port/path", baud));
  return FALSE;
bad_transport:
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Protocol %s does not run over '%s'",
          cs_ptz_protocol_name (proto), device), ("onvif needs device=http://host:port/"
          "path (the camera's PTZ service, e.g. /onvif/ptz_service); the other "
          "protocols a serial port, tcp:// or udp://"));
  return FALSE;
bad_protocol:
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid settings for protocol %s",
          cs_ptz_protocol_name (proto)), ("address %d out of range for the protocol "
          "(Pelco-D 1..255, Pelco-P 1..32, VISCA 1..7), head-max-rate invalid, or an "
          "onvif-profile token that is empty, over 63 characters or holds spaces, "
          "quotes or <>&", address));
  return FALSE;
open_failed:
  cs_ptz_client_destroy (self->client);
  self->client = NULL;
  cs_ptguard_destroy (self->guard);
  self->guard = NULL;
  return FALSE;
no_thread:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, ("Could not start the writer thread"), (NULL));
  drop_link (self);
  cs_ptz_client_destroy (self->client);
  self->client = NULL;
  cs_ptguard_destroy (self->guard);
  self->guard = NULL;
  return FALSE;
}

static gboolean
gst_pan_tilt_sink_stop (GstBaseSink * bsink)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (bsink);
  g_mutex_lock (&self->lock);
  self->quit = TRUE;
  if (self->link)
    cs_link_interrupt (self->link);
  g_cond_broadcast (&self->cond);
  g_mutex_unlock (&self->lock);
  if (self->thread) {
    g_thread_join (self->thread);
    self->thread = NULL;
  }
  drop_link (self);
  cs_ptz_client_destroy (self->client);
  self->client = NULL;
  cs_ptguard_destroy (self->guard);
  self->guard = NULL;
  GST_DEBUG_OBJECT (self, "stopped: %" G_GUINT64_FORMAT " commands, %" G_GUINT64_FORMAT
      " overwritten, %" G_GUINT64_FORMAT " writes", self->n_commands, self->n_overwritten,
      self->n_writes);
  return TRUE;
}

static gboolean
gst_pan_tilt_sink_unlock (GstBaseSink * bsink)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (bsink);
  g_mutex_lock (&self->lock);
  self->flushing = TRUE;
  self->have_cmd = FALSE;
  if (self->link)
    cs_link_interrupt (self->link);
  g_cond_broadcast (&self->cond);
  g_mutex_unlock (&self->lock);
  return TRUE;
}

static gboolean
gst_pan_tilt_sink_unlock_stop (GstBaseSink * bsink)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (bsink);
  g_mutex_lock (&self->lock);
  self->flushing = FALSE;
  g_cond_broadcast (&self->cond);
  g_mutex_unlock (&self->lock);
  return TRUE;
}

static void
submit (GstPanTiltSink * self, const cs_ptcmd * c)
{
  g_mutex_lock (&self->lock);
  if (self->have_cmd)
    self->n_overwritten++;     /* latest command wins */
  self->cmd = *c;
  self->have_cmd = TRUE;
  self->last_mode = c->mode;
  self->cmd_time_us = g_get_monotonic_time ();
  self->n_commands++;
  if (self->link)
    cs_link_interrupt (self->link);
  g_cond_broadcast (&self->cond);
  g_mutex_unlock (&self->lock);
}

static GstFlowReturn
gst_pan_tilt_sink_render (GstBaseSink * bsink, GstBuffer * buf)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (bsink);
  GstMapInfo map;
  cs_ptcmd c;

  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    goto map_failed;
  g_byte_array_append (self->line, map.data, (guint) map.size);
  gst_buffer_unmap (buf, &map);

  if (!take_lines (self, &c))
    return GST_FLOW_OK;
  cs_ptcmd orig = c;
  if (clamp_command (self, &c))
    report_clamp (self, buf, &orig, &c);
  submit (self, &c);
  return GST_FLOW_OK;

map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, READ, ("Could not map buffer"), (NULL));
  return GST_FLOW_ERROR;
}

static gboolean
gst_pan_tilt_sink_event (GstBaseSink * bsink, GstEvent * event)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (bsink);
  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_EOS:{
      /* The stream is over. A velocity must not run on forever: stop. Then, like a
       * sink draining its device, let the writer finish the last command (send it,
       * finish slewing to its target) before EOS goes on — at most EOS_DRAIN_S, and
       * never while flushing or with the link down. */
      gint64 end = g_get_monotonic_time () + EOS_DRAIN_S * G_USEC_PER_SEC;
      g_mutex_lock (&self->lock);
      gboolean vel = self->last_mode == CS_PTCMD_VEL;
      g_mutex_unlock (&self->lock);
      if (vel) {
        cs_ptcmd stop = {.mode = CS_PTCMD_STOP,.t = -1 };
        submit (self, &stop);
      }
      g_mutex_lock (&self->lock);
      while ((self->have_cmd || self->busy) && !self->flushing && !self->quit &&
          self->link && self->thread) {
        if (!g_cond_wait_until (&self->cond, &self->lock, end)) {
          GST_WARNING_OBJECT (self, "EOS: head still moving after %d s", EOS_DRAIN_S);
          break;
        }
      }
      g_mutex_unlock (&self->lock);
      break;
    }
    case GST_EVENT_FLUSH_STOP:
      g_byte_array_set_size (self->line, 0);
      self->line_overflow = FALSE;
      break;
    default:
      break;
  }
  return GST_BASE_SINK_CLASS (parent_class)->event (bsink, event);
}

/* ---- GObject ---------------------------------------------------------------------- */

static void gst_pan_tilt_sink_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
static void gst_pan_tilt_sink_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);

static void
gst_pan_tilt_sink_finalize (GObject * object)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (object);
  g_free (self->device);
  g_free (self->onvif_profile);
  g_free ((gchar *) self->link_cfg.device);
  g_byte_array_unref (self->line);
  g_mutex_clear (&self->lock);
  g_cond_clear (&self->cond);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_pan_tilt_sink_class_init (GstPanTiltSinkClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSinkClass *bsink_class = GST_BASE_SINK_CLASS (klass);
  const GParamFlags rw = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS;
  const GParamFlags live = rw | GST_PARAM_MUTABLE_PLAYING | GST_PARAM_CONTROLLABLE;

  GST_DEBUG_CATEGORY_INIT (gst_pan_tilt_sink_debug, "pantiltsink", 0,
      "pan-tilt head command sink");

  gobject_class->set_property = gst_pan_tilt_sink_set_property;
  gobject_class->get_property = gst_pan_tilt_sink_get_property;
  gobject_class->finalize = gst_pan_tilt_sink_finalize;

  g_object_class_install_property (gobject_class, PROP_DEVICE,
      g_param_spec_string ("device", "Device",
          "Where the head is: a serial port path (/dev/ttyUSB0), tcp://host:port "
          "(raw socket, e.g. ser2net), udp://host:port (e.g. VISCA over IP on 52381) or "
          "http://host:port/path (onvif: the camera's PTZ service)",
          DEFAULT_PROP_DEVICE, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PROTOCOL,
      g_param_spec_enum ("protocol", "Protocol", "Pan-tilt protocol the head speaks",
          GST_TYPE_PAN_TILT_SINK_PROTOCOL, DEFAULT_PROP_PROTOCOL,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_ADDRESS,
      g_param_spec_int ("address", "Address",
          "Receiver address: Pelco-D 1..255, Pelco-P 1..32, VISCA 1..7 (ignored by "
          "visca-ip, flir-ptu and maestro)", 1, 255, DEFAULT_PROP_ADDRESS,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_BAUD,
      g_param_spec_int ("baud", "Baud rate",
          "Serial baud rate, a standard rate 50..4000000 (8N1; ignored for tcp:// and "
          "udp://)", 50, 4000000, DEFAULT_PROP_BAUD, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_VISCA_MODEL,
      g_param_spec_enum ("visca-model", "VISCA model",
          "VISCA position units per degree of the camera model (visca, visca-ip)",
          GST_TYPE_PAN_TILT_SINK_VISCA_MODEL, DEFAULT_PROP_VISCA_MODEL,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_ONVIF_PROFILE,
      g_param_spec_string ("onvif-profile", "ONVIF profile",
          "Media profile token every ONVIF PTZ request names (onvif)",
          DEFAULT_PROP_ONVIF_PROFILE, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_ONVIF_PAN_RANGE,
      g_param_spec_double ("onvif-pan-range", "ONVIF pan range",
          "Pan degrees at the ONVIF generic position space's x = 1 (onvif; velocity 1 "
          "is head-max-rate)", 0.001, 3600.0, DEFAULT_PROP_ONVIF_PAN_RANGE,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_ONVIF_TILT_RANGE,
      g_param_spec_double ("onvif-tilt-range", "ONVIF tilt range",
          "Tilt degrees at the ONVIF generic position space's y = 1 (onvif)", 0.001,
          3600.0, DEFAULT_PROP_ONVIF_TILT_RANGE, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_PAN_MIN,
      g_param_spec_double ("pan-min", "Pan minimum",
          "Soft limit: smallest pan angle ever commanded, degrees", -360.0, 360.0,
          DEFAULT_PROP_PAN_MIN, live));
  g_object_class_install_property (gobject_class, PROP_PAN_MAX,
      g_param_spec_double ("pan-max", "Pan maximum",
          "Soft limit: largest pan angle ever commanded, degrees", -360.0, 360.0,
          DEFAULT_PROP_PAN_MAX, live));
  g_object_class_install_property (gobject_class, PROP_TILT_MIN,
      g_param_spec_double ("tilt-min", "Tilt minimum",
          "Soft limit: smallest tilt angle ever commanded, degrees", -180.0, 180.0,
          DEFAULT_PROP_TILT_MIN, live));
  g_object_class_install_property (gobject_class, PROP_TILT_MAX,
      g_param_spec_double ("tilt-max", "Tilt maximum",
          "Soft limit: largest tilt angle ever commanded, degrees", -180.0, 180.0,
          DEFAULT_PROP_TILT_MAX, live));
  g_object_class_install_property (gobject_class, PROP_MAX_PAN_RATE,
      g_param_spec_double ("max-pan-rate", "Maximum pan rate",
          "Rate limit of the commanded pan, deg/s", 0.01, 1000.0,
          DEFAULT_PROP_MAX_PAN_RATE, live));
  g_object_class_install_property (gobject_class, PROP_MAX_TILT_RATE,
      g_param_spec_double ("max-tilt-rate", "Maximum tilt rate",
          "Rate limit of the commanded tilt, deg/s", 0.01, 1000.0,
          DEFAULT_PROP_MAX_TILT_RATE, live));
  g_object_class_install_property (gobject_class, PROP_HEAD_MAX_RATE,
      g_param_spec_double ("head-max-rate", "Head maximum rate",
          "The head's speed at the protocol's top speed code (Pelco 0x3F, VISCA 0x18/0x14), "
          "deg/s: converts rates to speed codes", 0.1, 1000.0, DEFAULT_PROP_HEAD_MAX_RATE,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_QUERY_RATE,
      g_param_spec_double ("query-rate", "Query rate",
          "Position queries per second (0 = never; the head's position is then unknown)",
          0.0, 100.0, DEFAULT_PROP_QUERY_RATE, live));
  g_object_class_install_property (gobject_class, PROP_UPDATE_RATE,
      g_param_spec_double ("update-rate", "Update rate",
          "Setpoints sent per second while the head moves, Hz (mind the baud rate: a "
          "Pelco goto is 14 bytes)", 1.0, 200.0, DEFAULT_PROP_UPDATE_RATE, live));
  g_object_class_install_property (gobject_class, PROP_TIMEOUT,
      g_param_spec_int ("timeout", "Timeout",
          "Bound on connecting and on each write, milliseconds; a write that does not "
          "complete in time is a link fault", 1, 60000, DEFAULT_PROP_TIMEOUT, live));
  g_object_class_install_property (gobject_class, PROP_RECONNECT_MAX,
      g_param_spec_int ("reconnect-max", "Reconnect maximum",
          "Longest wait between reconnection attempts, milliseconds (backoff starts at "
          "100 ms and doubles)", 100, 600000, DEFAULT_PROP_RECONNECT_MAX, live));
  g_object_class_install_property (gobject_class, PROP_FAULT_IS_ERROR,
      g_param_spec_boolean ("fault-is-error", "Fault is error",
          "A link fault is an error that stops the pipeline instead of a warning and a "
          "reconnection", DEFAULT_PROP_FAULT_IS_ERROR, live));
  g_object_class_install_property (gobject_class, PROP_REPLY_TIMEOUT,
      g_param_spec_int ("reply-timeout", "Reply timeout",
          "Position queries unanswered this long are a link fault, milliseconds (0 = "
          "never; with query-rate = 0 nothing is asked)", 0, 600000,
          DEFAULT_PROP_REPLY_TIMEOUT, live));
  g_object_class_install_property (gobject_class, PROP_STATS,
      g_param_spec_boxed ("stats", "Statistics",
          "Counters: commands (received), overwritten (replaced before sending: latest "
          "wins), writes, reconnects, bad-lines, clamped, stale (setpoints dropped while the "
          "head was not reading) (all guint64)",
          GST_TYPE_STRUCTURE, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_set_static_metadata (element_class, "Pan-tilt head sink",
      "Sink/Device", "Drives a pan-tilt head (Pelco-D/P, VISCA, VISCA over IP, FLIR PTU, "
      "Pololu Maestro, ONVIF) over serial, TCP, UDP or HTTP from application/x-pan-tilt "
      "commands. "
      "Line format, messages: " CS_DOCDIR "/control-pad.md, messages.md",
      "colorservo developers");

  bsink_class->start = GST_DEBUG_FUNCPTR (gst_pan_tilt_sink_start);
  bsink_class->stop = GST_DEBUG_FUNCPTR (gst_pan_tilt_sink_stop);
  bsink_class->unlock = GST_DEBUG_FUNCPTR (gst_pan_tilt_sink_unlock);
  bsink_class->unlock_stop = GST_DEBUG_FUNCPTR (gst_pan_tilt_sink_unlock_stop);
  bsink_class->render = GST_DEBUG_FUNCPTR (gst_pan_tilt_sink_render);
  bsink_class->event = GST_DEBUG_FUNCPTR (gst_pan_tilt_sink_event);

  gst_type_mark_as_plugin_api (GST_TYPE_PAN_TILT_SINK_PROTOCOL, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_PAN_TILT_SINK_VISCA_MODEL, 0);
}

static void
gst_pan_tilt_sink_init (GstPanTiltSink * self)
{
  self->device = g_strdup (DEFAULT_PROP_DEVICE);
  self->protocol = DEFAULT_PROP_PROTOCOL;
  self->address = DEFAULT_PROP_ADDRESS;
  self->baud = DEFAULT_PROP_BAUD;
  self->visca_model = DEFAULT_PROP_VISCA_MODEL;
  self->onvif_profile = g_strdup (DEFAULT_PROP_ONVIF_PROFILE);
  self->onvif_pan_range = DEFAULT_PROP_ONVIF_PAN_RANGE;
  self->onvif_tilt_range = DEFAULT_PROP_ONVIF_TILT_RANGE;
  self->pan_min = DEFAULT_PROP_PAN_MIN;
  self->pan_max = DEFAULT_PROP_PAN_MAX;
  self->tilt_min = DEFAULT_PROP_TILT_MIN;
  self->tilt_max = DEFAULT_PROP_TILT_MAX;
  self->max_pan_rate = DEFAULT_PROP_MAX_PAN_RATE;
  self->max_tilt_rate = DEFAULT_PROP_MAX_TILT_RATE;
  self->head_max_rate = DEFAULT_PROP_HEAD_MAX_RATE;
  self->query_rate = DEFAULT_PROP_QUERY_RATE;
  self->update_rate = DEFAULT_PROP_UPDATE_RATE;
  self->timeout_ms = DEFAULT_PROP_TIMEOUT;
  self->reconnect_max_ms = DEFAULT_PROP_RECONNECT_MAX;
  self->fault_is_error = DEFAULT_PROP_FAULT_IS_ERROR;
  self->reply_timeout_ms = DEFAULT_PROP_REPLY_TIMEOUT;
  self->line = g_byte_array_new ();
  self->last_clamp_msg = GST_CLOCK_TIME_NONE;
  g_mutex_init (&self->lock);
  g_cond_init (&self->cond);
  cs_link_config_default (&self->link_cfg);
  gst_base_sink_set_sync (GST_BASE_SINK (self), FALSE);
  gst_base_sink_set_async_enabled (GST_BASE_SINK (self), FALSE);
  gst_base_sink_set_last_sample_enabled (GST_BASE_SINK (self), FALSE);
}

static void
gst_pan_tilt_sink_set_property (GObject * object, guint prop_id, const GValue * value,
    GParamSpec * pspec)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_DEVICE:
      g_free (self->device);
      self->device = g_value_dup_string (value);
      break;
    case PROP_PROTOCOL:
      self->protocol = (cs_ptz_protocol) g_value_get_enum (value);
      break;
    case PROP_ADDRESS:
      self->address = g_value_get_int (value);
      break;
    case PROP_BAUD:
      self->baud = g_value_get_int (value);
      break;
    case PROP_VISCA_MODEL:
      self->visca_model = (cs_visca_model) g_value_get_enum (value);
      break;
    case PROP_ONVIF_PROFILE:
      g_free (self->onvif_profile);
      self->onvif_profile = g_value_dup_string (value);
      break;
    case PROP_ONVIF_PAN_RANGE:
      self->onvif_pan_range = g_value_get_double (value);
      break;
    case PROP_ONVIF_TILT_RANGE:
      self->onvif_tilt_range = g_value_get_double (value);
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
    case PROP_HEAD_MAX_RATE:
      self->head_max_rate = g_value_get_double (value);
      break;
    case PROP_QUERY_RATE:
      self->query_rate = g_value_get_double (value);
      break;
    case PROP_UPDATE_RATE:
      self->update_rate = g_value_get_double (value);
      break;
    case PROP_TIMEOUT:
      self->timeout_ms = g_value_get_int (value);
      break;
    case PROP_RECONNECT_MAX:
      self->reconnect_max_ms = g_value_get_int (value);
      break;
    case PROP_FAULT_IS_ERROR:
      self->fault_is_error = g_value_get_boolean (value);
      break;
    case PROP_REPLY_TIMEOUT:
      self->reply_timeout_ms = g_value_get_int (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_pan_tilt_sink_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstPanTiltSink *self = GST_PAN_TILT_SINK (object);

  if (prop_id == PROP_STATS) {
    g_mutex_lock (&self->lock);
    GstStructure *s = gst_structure_new ("pantiltsink-stats",
        "commands", G_TYPE_UINT64, self->n_commands,
        "overwritten", G_TYPE_UINT64, self->n_overwritten,
        "writes", G_TYPE_UINT64, self->n_writes,
        "reconnects", G_TYPE_UINT64, self->n_reconnects,
        "bad-lines", G_TYPE_UINT64, self->n_bad_lines,
        "clamped", G_TYPE_UINT64, self->n_clamped,
        "stale", G_TYPE_UINT64, self->n_stale, NULL);
    g_mutex_unlock (&self->lock);
    g_value_take_boxed (value, s);
    return;
  }
  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_DEVICE:
      g_value_set_string (value, self->device);
      break;
    case PROP_PROTOCOL:
      g_value_set_enum (value, self->protocol);
      break;
    case PROP_ADDRESS:
      g_value_set_int (value, self->address);
      break;
    case PROP_BAUD:
      g_value_set_int (value, self->baud);
      break;
    case PROP_VISCA_MODEL:
      g_value_set_enum (value, self->visca_model);
      break;
    case PROP_ONVIF_PROFILE:
      g_value_set_string (value, self->onvif_profile);
      break;
    case PROP_ONVIF_PAN_RANGE:
      g_value_set_double (value, self->onvif_pan_range);
      break;
    case PROP_ONVIF_TILT_RANGE:
      g_value_set_double (value, self->onvif_tilt_range);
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
    case PROP_HEAD_MAX_RATE:
      g_value_set_double (value, self->head_max_rate);
      break;
    case PROP_QUERY_RATE:
      g_value_set_double (value, self->query_rate);
      break;
    case PROP_UPDATE_RATE:
      g_value_set_double (value, self->update_rate);
      break;
    case PROP_TIMEOUT:
      g_value_set_int (value, self->timeout_ms);
      break;
    case PROP_RECONNECT_MAX:
      g_value_set_int (value, self->reconnect_max_ms);
      break;
    case PROP_FAULT_IS_ERROR:
      g_value_set_boolean (value, self->fault_is_error);
      break;
    case PROP_REPLY_TIMEOUT:
      g_value_set_int (value, self->reply_timeout_ms);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}
