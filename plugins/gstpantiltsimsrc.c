/* colorservo — pantiltsimsrc: a simulated pan-tilt camera.
 *
 * SECTION:element-pantiltsimsrc
 * @title: pantiltsimsrc
 *
 * A live video source that renders a physically plausible scene (libcolorservo's
 * cs_scene: a room of measured reflectances, hue-alike distractors, a coloured ball on
 * a scripted trajectory, dichromatic shading with a highlight and a cast shadow, real
 * illuminant spectra and camera sensitivities, white balance, gamma, sensor noise) as
 * seen from a simulated pan-tilt head (cs_head: 2nd-order servo axes with rate,
 * acceleration and latency limits by default; #GstPanTiltSimSrc:head-model picks
 * another model of colorservo/head.h: first-order lag, integrator, no acceleration
 * limit, differing pan/tilt top speeds, a Pelco speed table, quantised and delayed,
 * jittered position replies, a position-only head). The head is served on 127.0.0.1:#GstPanTiltSimSrc:port
 * speaking a real protocol (#GstPanTiltSimSrc:protocol: Pelco-D/P, VISCA, VISCA over
 * IP (UDP), FLIR PTU, Maestro), so `pantiltsink` drives it exactly as hardware.
 *
 * Frame n is captured at simulated time t = n · frame duration: the head advances by
 * one frame duration per frame (commands received meanwhile are applied by the
 * serving thread) and the frame is rendered from the head's pose at t, blurred by the
 * head's motion during an exposure of half the frame duration. With
 * #GstBaseSrc:is-live (default) the element waits on the pipeline clock until each
 * frame's capture time; with is-live=false it produces frames as fast as downstream
 * takes them (simulated time still advances by one frame duration per buffer), which
 * offline tests use. The scene is deterministic for a #GstPanTiltSimSrc:seed.
 *
 * Ground truth travels with every buffer as a #GstVideoRegionOfInterestMeta of type
 * "ground-truth", id 0x43530003 (GST_CS_ROI_ID_GROUND_TRUTH in gstcsmeta.h), (rect:
 * bounding box of the ball's pixels, clipped; 0×0 when it is not
 * in view) with a param structure "colorservo/ground-truth":
 *  - time (gdouble, s): simulated capture time
 *  - cx, cy (gdouble, px): projection of the ball's centre (NaN when behind the camera)
 *  - radius (gdouble, px): fx·R/z, the ball's apparent radius
 *  - x, y, z (gdouble, m): the ball's centre in the world frame (x right, y up, z
 *    forward at pan = tilt = 0; the camera is at the origin)
 *  - cam-x, cam-y, cam-z (gdouble, m): the same in the camera frame
 *  - pan, tilt (gdouble, deg): the head pose rendered (positive pan = right, tilt = up)
 *  - visible (gboolean), pixels (gint): pixels whose centre sees the ball
 *  - lighting (gchararray): the lights in force, e.g. "FL2+D65", "off:D65",
 *    "cct:4500K+D65"; lamp-on (gboolean); lamp-intensity, ambient-intensity (gdouble)
 *
 * #GstPanTiltSimSrc:ground-truth names a CSV file that receives the same, one row per
 * frame: pts (s, as targetservo's telemetry), true_x, true_y, true_radius (px), x, y, z (world, m), pan, tilt
 * (deg), lighting, then visible, cam_x, cam_y, cam_z, lamp_intensity, time. Each row
 * goes to the file in one write with its frame (a killed pipeline leaves whole rows);
 * the path must be a regular file unless
 * #GstPanTiltSimSrc:ground-truth-special-files; a write error is an element error.
 *
 * The head and its server exist from the NULL→READY change on (so the port answers
 * before any sink of the pipeline starts) to READY→NULL; each READY→PAUSED starts a
 * new run with the head at rest at pan = tilt = 0.
 *
 * Element message "pantiltsimsrc-listening", posted when the server is bound (in the
 * NULL→READY change): port (gint), host (gchararray "127.0.0.1"), transport
 * (gchararray "tcp" or "udp"), protocol (gchararray, as #GstPanTiltSimSrc:protocol).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 pantiltsimsrc port=4000 lighting=lights-off ! videoconvert ! autovideosink
 * ]| Shows the simulated camera; drive it with
 * `... ! pantiltsink device=tcp://127.0.0.1:4000 protocol=pelco-d`.
 * |[
 * gst-launch-1.0 pantiltsimsrc is-live=false num-buffers=300 scenario=figure-eight \
 *     ground-truth=gt.csv ! videoconvert ! x264enc ! mp4mux ! filesink location=sim.mp4
 * ]| Renders ten seconds offline with the ground truth beside it.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstpantiltsimsrc.h"
#include "gstcsmeta.h"
#include "colorservo/rowfile.h"

#include <errno.h>
#include <math.h>
#include <string.h>

GST_DEBUG_CATEGORY_STATIC (gst_pan_tilt_sim_src_debug);
#define GST_CAT_DEFAULT gst_pan_tilt_sim_src_debug

#define DEFAULT_PROP_WIDTH 640
#define DEFAULT_PROP_HEIGHT 480
#define DEFAULT_PROP_FPS_N 30
#define DEFAULT_PROP_FPS_D 1
#define DEFAULT_PROP_SEED 1
#define DEFAULT_PROP_SCENARIO CS_TRAJ_PASS_BY
#define DEFAULT_PROP_LIGHTING CS_LIGHT_LIGHTS_OFF
#define DEFAULT_PROP_EVENT_TIME 5.0
#define DEFAULT_PROP_TARGET_DIAMETER 0.2
#define DEFAULT_PROP_HFOV 60.0
#define DEFAULT_PROP_TARGET_REFLECTANCE "cc:red"
#define DEFAULT_PROP_LAMP "FL2"
#define DEFAULT_PROP_AMBIENT "D65"
#define DEFAULT_PROP_OFF_DURATION 0.0
#define DEFAULT_PROP_OFF_AMBIENT 1.0
#define DEFAULT_PROP_WINDOW "D50"
#define DEFAULT_PROP_WINDOW_INTENSITY 0.0
#define DEFAULT_PROP_DISTRACTORS 4
#define DEFAULT_PROP_NOISE 1.0
#define DEFAULT_PROP_HEAD_MAX_RATE 120.0
#define DEFAULT_PROP_HEAD_LATENCY 0.04
#define DEFAULT_PROP_HEAD_MODEL NULL
#define DEFAULT_PROP_PROTOCOL CS_PTZ_PELCO_D
#define DEFAULT_PROP_ADDRESS 1
#define DEFAULT_PROP_PORT 0
#define DEFAULT_PROP_GROUND_TRUTH NULL
#define DEFAULT_PROP_GROUND_TRUTH_SPECIAL FALSE
#define DEFAULT_PROP_IS_LIVE TRUE

enum
{
  PROP_0,
  PROP_WIDTH,
  PROP_HEIGHT,
  PROP_FRAMERATE,
  PROP_SEED,
  PROP_SCENARIO,
  PROP_LIGHTING,
  PROP_EVENT_TIME,
  PROP_TARGET_DIAMETER,
  PROP_HFOV,
  PROP_TARGET_REFLECTANCE,
  PROP_LAMP,
  PROP_AMBIENT,
  PROP_OFF_DURATION,
  PROP_OFF_AMBIENT,
  PROP_WINDOW,
  PROP_WINDOW_INTENSITY,
  PROP_DISTRACTORS,
  PROP_NOISE,
  PROP_HEAD_MAX_RATE,
  PROP_HEAD_LATENCY,
  PROP_HEAD_MODEL,
  PROP_PROTOCOL,
  PROP_ADDRESS,
  PROP_PORT,
  PROP_BOUND_PORT,
  PROP_GROUND_TRUTH,
  PROP_GROUND_TRUTH_SPECIAL,
  PROP_IS_LIVE,
};

#define SIM_FORMATS "{ RGB, RGBx, BGRx, xRGB, xBGR, BGR }"

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_VIDEO_CAPS_MAKE (SIM_FORMATS)));

#define gst_pan_tilt_sim_src_parent_class parent_class
G_DEFINE_TYPE (GstPanTiltSimSrc, gst_pan_tilt_sim_src, GST_TYPE_PUSH_SRC);
GST_ELEMENT_REGISTER_DEFINE (pantiltsimsrc, "pantiltsimsrc", GST_RANK_NONE,
    GST_TYPE_PAN_TILT_SIM_SRC);

static void gst_pan_tilt_sim_src_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
static void gst_pan_tilt_sim_src_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);
static void gst_pan_tilt_sim_src_finalize (GObject * object);

/* ------------------------------------------------------------------ enums */

GType
gst_pan_tilt_sim_src_scenario_get_type (void)
{
  static GType t = 0;
  static const GEnumValue values[] = {
    {CS_TRAJ_STATIC, "The ball rests in front of the camera", "static"},
    {CS_TRAJ_PASS_BY, "The ball passes back and forth across the view", "pass-by"},
    {CS_TRAJ_APPROACH, "The ball approaches and recedes (1.5 .. 4.5 m)", "approach"},
    {CS_TRAJ_FIGURE_EIGHT, "The ball draws a figure eight", "figure-eight"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&t)) {
    GType tmp = g_enum_register_static ("GstPanTiltSimSrcScenario", values);
    g_once_init_leave (&t, tmp);
  }
  return t;
}

GType
gst_pan_tilt_sim_src_lighting_get_type (void)
{
  static GType t = 0;
  static const GEnumValue values[] = {
    {CS_LIGHT_STEADY, "Steady lamp (FL2) and ambient daylight (D65)", "steady"},
    {CS_LIGHT_LIGHTS_OFF, "The lamp goes off at event-time: dimmer, bluer ambient light",
        "lights-off"},
    {CS_LIGHT_TEMPERATURE_SWEEP,
        "The lamp's colour temperature sweeps 3000 -> 7500 K over 8 s from event-time",
        "temperature-sweep"},
    {CS_LIGHT_FLICKER, "100 Hz lamp flicker (30% depth) aliased to the frame rate",
        "flicker"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&t)) {
    GType tmp = g_enum_register_static ("GstPanTiltSimSrcLighting", values);
    g_once_init_leave (&t, tmp);
  }
  return t;
}

GType
gst_pan_tilt_sim_src_protocol_get_type (void)
{
  static GType t = 0;
  static const GEnumValue values[] = {
    {GST_PAN_TILT_SIM_SRC_PROTOCOL_NONE, "No server: the head stays at pan = tilt = 0",
        "none"},
    {CS_PTZ_PELCO_D, "Pelco-D over TCP", "pelco-d"},
    {CS_PTZ_PELCO_P, "Pelco-P over TCP", "pelco-p"},
    {CS_PTZ_VISCA, "Sony VISCA over TCP", "visca"},
    {CS_PTZ_VISCA_IP, "Sony VISCA over IP (UDP)", "visca-ip"},
    {CS_PTZ_FLIR_PTU, "FLIR/DP PTU ASCII over TCP", "flir-ptu"},
    {CS_PTZ_MAESTRO, "Pololu Maestro over TCP", "maestro"},
    {0, NULL, NULL},
  };
  if (g_once_init_enter (&t)) {
    GType tmp = g_enum_register_static ("GstPanTiltSimSrcProtocol", values);
    g_once_init_leave (&t, tmp);
  }
  return t;
}

/* ------------------------------------------------------------------ helpers */

/* Scene configuration from the properties (object lock held). The mapping is
 * cs_scene_config_default plus the properties; the approach scenario uses a 1.5 m
 * amplitude around 3 m, the others 1 m. */
static cs_status
build_scene_config (GstPanTiltSimSrc * self, cs_scene_config * cfg)
{
  cs_scene_config_default (cfg);
  if (cs_scene_config_set_camera (cfg, self->width, self->height, self->hfov) != CS_OK)
    return CS_ERR_ARG;
  cfg->seed = self->seed;
  cfg->trajectory = self->scenario;
  cfg->amplitude = self->scenario == CS_TRAJ_APPROACH ? 1.5 : 1.0;
  cfg->lighting = self->lighting;
  cfg->event_time = self->event_time;
  cfg->target_diameter = self->target_diameter;
  if (self->target_reflectance) {
    if (strlen (self->target_reflectance) >= sizeof cfg->target_reflectance)
      return CS_ERR_ARG;
    g_strlcpy (cfg->target_reflectance, self->target_reflectance,
        sizeof cfg->target_reflectance);
  }
  if (!self->lamp || strlen (self->lamp) >= sizeof cfg->lamp ||
      !self->ambient || strlen (self->ambient) >= sizeof cfg->ambient)
    return CS_ERR_ARG;
  g_strlcpy (cfg->lamp, self->lamp, sizeof cfg->lamp);
  g_strlcpy (cfg->ambient, self->ambient, sizeof cfg->ambient);
  cfg->off_duration = self->off_duration;
  cfg->off_ambient = self->off_ambient;
  if (!self->window || strlen (self->window) >= sizeof cfg->window)
    return CS_ERR_ARG;
  g_strlcpy (cfg->window, self->window, sizeof cfg->window);
  cfg->window_intensity = self->window_intensity;
  cfg->n_distractors = self->distractors;
  cfg->noise_shot *= self->noise * self->noise;
  cfg->noise_read *= self->noise;
  if (self->fps_n > 0)
    cfg->exposure_time = MIN (0.5 * self->fps_d / (double) self->fps_n, 1.0);
  return cs_scene_config_validate (cfg);
}

static gboolean
rebuild_scene (GstPanTiltSimSrc * self)
{
  cs_scene_config cfg;
  cs_scene *scene = NULL;
  cs_status st;

  GST_OBJECT_LOCK (self);
  st = build_scene_config (self, &cfg);
  self->scene_dirty = FALSE;
  GST_OBJECT_UNLOCK (self);
  if (st == CS_OK)
    st = cs_scene_create (&cfg, &scene);
  if (st != CS_OK) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("Invalid simulation settings"),
        ("cs_scene_create: %s (check target-reflectance, lamp, ambient, window)",
            cs_strerror (st)));
    return FALSE;
  }
  cs_scene_destroy (self->scene);
  self->scene = scene;
  return TRUE;
}

/* The server refused a second controller: a warning (from the serving thread). */
static void
serve_log (cs_log_level level, const char *msg, void *user_data)
{
  GstPanTiltSimSrc *self = user_data;
  if (level <= CS_LOG_WARNING)
    GST_ELEMENT_WARNING (self, RESOURCE, BUSY, ("Simulated head: %s", msg),
        ("one controller at a time (colorservo/ptzserver.h)"));
  else
    GST_INFO_OBJECT (self, "%s", msg);
}

/* One row per frame in one write (a kill leaves whole rows); a write error is an
 * element error naming the file, and no row is written after it. */
static void
write_gt_row (GstPanTiltSimSrc * self, GstClockTime pts, const cs_scene_truth * gt)
{
  if (!self->gt_file)
    return;
  cs_rowfile_printf (self->gt_file,
      "%.6f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.4f,%.4f,%s,%d,%.5f,%.5f,"
      "%.5f,%.4f,%.6f\n", GST_CLOCK_TIME_IS_VALID (pts) ? (gdouble) pts / GST_SECOND : -1.0,
      gt->u, gt->v, gt->radius, gt->world[0],
      gt->world[1], gt->world[2], gt->pan, gt->tilt, gt->light.name, gt->visible ? 1 : 0,
      gt->cam[0], gt->cam[1], gt->cam[2], gt->light.lamp_intensity, gt->time);
  if (cs_rowfile_commit (self->gt_file) == CS_OK)
    return;
  GST_ELEMENT_ERROR (self, RESOURCE, WRITE,
      ("Could not write ground-truth file \"%s\".", self->gt_open_path),
      ("%s", cs_rowfile_error (self->gt_file)));
  cs_rowfile_close (self->gt_file);
  self->gt_file = NULL;
}

static void
attach_gt_meta (GstBuffer * buf, const cs_scene_truth * gt)
{
  GstVideoRegionOfInterestMeta *roi;
  guint x = 0, y = 0, w = 0, h = 0;

  if (gt->visible) {
    x = gt->bbox.x;
    y = gt->bbox.y;
    w = gt->bbox.width;
    h = gt->bbox.height;
  }
  roi = gst_cs_buffer_add_roi (buf, GST_PAN_TILT_SIM_SRC_ROI_TYPE,
      GST_CS_ROI_ID_GROUND_TRUTH, x, y, w, h, gst_structure_new (GST_PAN_TILT_SIM_SRC_GT_PARAMS,
          "time", G_TYPE_DOUBLE, gt->time,
          "cx", G_TYPE_DOUBLE, gt->u, "cy", G_TYPE_DOUBLE, gt->v,
          "radius", G_TYPE_DOUBLE, gt->radius,
          "x", G_TYPE_DOUBLE, gt->world[0], "y", G_TYPE_DOUBLE, gt->world[1],
          "z", G_TYPE_DOUBLE, gt->world[2],
          "cam-x", G_TYPE_DOUBLE, gt->cam[0], "cam-y", G_TYPE_DOUBLE, gt->cam[1],
          "cam-z", G_TYPE_DOUBLE, gt->cam[2],
          "pan", G_TYPE_DOUBLE, gt->pan, "tilt", G_TYPE_DOUBLE, gt->tilt,
          "visible", G_TYPE_BOOLEAN, (gboolean) gt->visible,
          "pixels", G_TYPE_INT, gt->pixels,
          "lighting", G_TYPE_STRING, gt->light.name,
          "lamp-on", G_TYPE_BOOLEAN, (gboolean) gt->light.lamp_on,
          "lamp-intensity", G_TYPE_DOUBLE, gt->light.lamp_intensity,
          "ambient-intensity", G_TYPE_DOUBLE, gt->light.ambient_intensity, NULL));
  (void) roi;
}

/* Waits on the clock until running time `rt`. FALSE when unlocked (flushing). */
static gboolean
wait_until (GstPanTiltSimSrc * self, GstClockTime rt)
{
  GstClock *clock = gst_element_get_clock (GST_ELEMENT (self));
  GstClockID id;
  GstClockReturn ret;

  if (!clock)
    return TRUE;
  id = gst_clock_new_single_shot_id (clock,
      gst_element_get_base_time (GST_ELEMENT (self)) + rt);
  gst_object_unref (clock);

  GST_OBJECT_LOCK (self);
  if (self->unlocking) {
    GST_OBJECT_UNLOCK (self);
    gst_clock_id_unref (id);
    return FALSE;
  }
  self->clock_id = id;
  GST_OBJECT_UNLOCK (self);

  ret = gst_clock_id_wait (id, NULL);

  GST_OBJECT_LOCK (self);
  self->clock_id = NULL;
  GST_OBJECT_UNLOCK (self);
  gst_clock_id_unref (id);
  return ret != GST_CLOCK_UNSCHEDULED;
}

/* ------------------------------------------------------------------ vfuncs */

static GstCaps *
gst_pan_tilt_sim_src_get_caps (GstBaseSrc * bsrc, GstCaps * filter)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);
  GstCaps *caps = gst_pad_get_pad_template_caps (GST_BASE_SRC_PAD (bsrc));

  caps = gst_caps_make_writable (caps);
  GST_OBJECT_LOCK (self);
  gst_caps_set_simple (caps, "width", G_TYPE_INT, self->width,
      "height", G_TYPE_INT, self->height,
      "framerate", GST_TYPE_FRACTION, self->fps_n, self->fps_d,
      "pixel-aspect-ratio", GST_TYPE_FRACTION, 1, 1, NULL);
  GST_OBJECT_UNLOCK (self);
  if (filter) {
    GstCaps *tmp = gst_caps_intersect_full (filter, caps, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (caps);
    caps = tmp;
  }
  return caps;
}

static gboolean
gst_pan_tilt_sim_src_set_caps (GstBaseSrc * bsrc, GstCaps * caps)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);
  GstVideoInfo info;

  if (!gst_video_info_from_caps (&info, caps))
    goto invalid_caps;
  switch (GST_VIDEO_INFO_FORMAT (&info)) {
    case GST_VIDEO_FORMAT_RGB: self->pixfmt = CS_PIX_RGB; break;
    case GST_VIDEO_FORMAT_BGR: self->pixfmt = CS_PIX_BGR; break;
    case GST_VIDEO_FORMAT_RGBx: self->pixfmt = CS_PIX_RGBX; break;
    case GST_VIDEO_FORMAT_BGRx: self->pixfmt = CS_PIX_BGRX; break;
    case GST_VIDEO_FORMAT_xRGB: self->pixfmt = CS_PIX_XRGB; break;
    case GST_VIDEO_FORMAT_xBGR: self->pixfmt = CS_PIX_XBGR; break;
    default: goto invalid_caps;
  }
  if (GST_VIDEO_INFO_FPS_N (&info) <= 0 || GST_VIDEO_INFO_FPS_D (&info) <= 0)
    goto invalid_caps;
  self->info = info;
  gst_base_src_set_blocksize (bsrc, GST_VIDEO_INFO_SIZE (&info));
  GST_DEBUG_OBJECT (self, "negotiated %" GST_PTR_FORMAT, caps);
  return TRUE;

invalid_caps:
  GST_ERROR_OBJECT (self, "unsupported caps %" GST_PTR_FORMAT, caps);
  return FALSE;
}

/* NULL→READY: the head and its server, so the port answers before any sink starts
 * (in a pipeline, sinks go READY→PAUSED before sources). */
static gboolean
gst_pan_tilt_sim_src_open (GstPanTiltSimSrc * self)
{
  cs_head_config hcfg;
  gint protocol, address, port;
  gchar *model;
  char err[256] = "";
  cs_status st;

  cs_head_config_default (&hcfg);
  GST_OBJECT_LOCK (self);
  hcfg.pan.max_rate = hcfg.tilt.max_rate = self->head_max_rate;
  hcfg.latency = self->head_latency;
  model = g_strdup (self->head_model);
  protocol = self->protocol;
  address = self->address;
  port = self->port;
  GST_OBJECT_UNLOCK (self);
  st = cs_head_config_parse (&hcfg, model, err, sizeof err);
  g_free (model);
  if (st != CS_OK)
    goto bad_model;
  if (cs_head_create (&hcfg, &self->head) != CS_OK)
    goto no_head;
  if (protocol == GST_PAN_TILT_SIM_SRC_PROTOCOL_NONE)
    return TRUE;

  cs_ptz_config pcfg;
  cs_ptz_serve_config scfg = { 0 };
  cs_ptz_config_default ((cs_ptz_protocol) protocol, &pcfg);
  pcfg.address = address;
  st = cs_ptz_server_create (&pcfg, self->head, &self->server);
  if (st != CS_OK)
    goto bad_protocol;
  scfg.transport = protocol == CS_PTZ_VISCA_IP ? CS_PTZ_SERVE_UDP : CS_PTZ_SERVE_TCP;
  scfg.port = port;
  scfg.step_head = false;     /* the streaming thread steps the head per frame */
  st = cs_ptz_serve_create (&scfg, self->server, &self->serve);
  if (st != CS_OK)
    goto no_bind;
  cs_ptz_serve_set_log (self->serve, serve_log, self);
  st = cs_ptz_serve_start (self->serve);
  if (st != CS_OK)
    goto no_bind;
  GST_OBJECT_LOCK (self);
  self->bound_port = cs_ptz_serve_port (self->serve);
  GST_OBJECT_UNLOCK (self);
  GST_INFO_OBJECT (self, "serving %s on 127.0.0.1:%d",
      cs_ptz_protocol_name ((cs_ptz_protocol) protocol), self->bound_port);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self),
          gst_structure_new (GST_PAN_TILT_SIM_SRC_MSG_LISTENING,
              "port", G_TYPE_INT, self->bound_port,
              "host", G_TYPE_STRING, "127.0.0.1",
              "transport", G_TYPE_STRING,
              scfg.transport == CS_PTZ_SERVE_UDP ? "udp" : "tcp",
              "protocol", G_TYPE_STRING,
              cs_ptz_protocol_name ((cs_ptz_protocol) protocol), NULL)));
  return TRUE;

bad_model:
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid head-model"), ("%s", err));
  return FALSE;
no_head:
  GST_ELEMENT_ERROR (self, RESOURCE, FAILED, ("Could not create the simulated head"),
      ("check head-max-rate and head-latency"));
  return FALSE;
bad_protocol:
  GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("Invalid protocol settings"),
      ("cs_ptz_server_create: %s (address %d)", cs_strerror (st), address));
  return FALSE;
no_bind:
  GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ_WRITE,
      ("Could not serve the simulated head on 127.0.0.1:%d", port),
      ("%s: %s", cs_strerror (st), g_strerror (errno)));
  return FALSE;
}

/* READY→NULL (and after a failed open). */
static void
gst_pan_tilt_sim_src_close (GstPanTiltSimSrc * self)
{
  cs_ptz_serve_destroy (self->serve);
  self->serve = NULL;
  cs_ptz_server_destroy (self->server);
  self->server = NULL;
  cs_head_destroy (self->head);
  self->head = NULL;
  GST_OBJECT_LOCK (self);
  self->bound_port = 0;
  GST_OBJECT_UNLOCK (self);
}

static GstStateChangeReturn
gst_pan_tilt_sim_src_change_state (GstElement * element, GstStateChange transition)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_NULL_TO_READY &&
      !gst_pan_tilt_sim_src_open (self)) {
    gst_pan_tilt_sim_src_close (self);
    return GST_STATE_CHANGE_FAILURE;
  }
  ret = GST_ELEMENT_CLASS (parent_class)->change_state (element, transition);
  if (transition == GST_STATE_CHANGE_READY_TO_NULL ||
      (transition == GST_STATE_CHANGE_NULL_TO_READY && ret == GST_STATE_CHANGE_FAILURE))
    gst_pan_tilt_sim_src_close (self);
  return ret;
}

static gboolean gst_pan_tilt_sim_src_stop (GstBaseSrc * bsrc);

/* READY→PAUSED: a fresh scene and run; the head starts at rest. */
static gboolean
gst_pan_tilt_sim_src_start (GstBaseSrc * bsrc)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);
  gchar *path;

  gst_video_info_init (&self->info);
  self->n_frames = 0;
  self->have_start = FALSE;
  self->start_offset = 0;
  self->unlocking = FALSE;

  if (!rebuild_scene (self))
    return FALSE;
  if (self->serve)
    cs_ptz_serve_lock (self->serve);
  cs_head_reset (self->head);
  if (self->server)
    cs_ptz_server_reset (self->server);
  if (self->serve)
    cs_ptz_serve_unlock (self->serve);

  GST_OBJECT_LOCK (self);
  path = g_strdup (self->gt_path);
  gboolean special = self->gt_special;
  GST_OBJECT_UNLOCK (self);
  char err[512] = "";
  if (path && *path) {
    cs_rowfile_config rc = {.path = path,.allow_special = special };
    if (cs_rowfile_open (&rc, &self->gt_file, err, sizeof err) != CS_OK)
      goto no_gt_file;
    cs_rowfile_printf (self->gt_file, "%s", "pts,true_x,true_y,true_radius,x,y,z,pan,"
        "tilt,lighting,visible,cam_x,cam_y,cam_z,lamp_intensity,time\n");
    if (cs_rowfile_commit (self->gt_file) != CS_OK) {
      g_strlcpy (err, cs_rowfile_error (self->gt_file), sizeof err);
      cs_rowfile_close (self->gt_file);
      self->gt_file = NULL;
      goto no_gt_file;
    }
    g_free (self->gt_open_path);
    self->gt_open_path = path;
    return TRUE;
  }
  g_free (path);
  return TRUE;

no_gt_file:
  GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
      ("Could not open ground-truth file \"%s\" for writing.", path),
      ("%s%s", err, strstr (err, "refused") ?
          "; ground-truth-special-files=true allows it" : ""));
  g_free (path);
  gst_pan_tilt_sim_src_stop (bsrc);   /* basesrc does not call stop after a failed start */
  return FALSE;
}

static gboolean
gst_pan_tilt_sim_src_stop (GstBaseSrc * bsrc)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);

  cs_scene_destroy (self->scene);
  self->scene = NULL;
  cs_rowfile_close (self->gt_file);
  self->gt_file = NULL;
  return TRUE;
}

static gboolean
gst_pan_tilt_sim_src_unlock (GstBaseSrc * bsrc)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);

  GST_OBJECT_LOCK (self);
  self->unlocking = TRUE;
  if (self->clock_id)
    gst_clock_id_unschedule (self->clock_id);
  GST_OBJECT_UNLOCK (self);
  return TRUE;
}

static gboolean
gst_pan_tilt_sim_src_unlock_stop (GstBaseSrc * bsrc)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);

  GST_OBJECT_LOCK (self);
  self->unlocking = FALSE;
  GST_OBJECT_UNLOCK (self);
  return TRUE;
}

static gboolean
gst_pan_tilt_sim_src_query (GstBaseSrc * bsrc, GstQuery * query)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (bsrc);

  if (GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    GstClockTime lat = 0;
    GST_OBJECT_LOCK (self);
    if (self->fps_n > 0)
      lat = gst_util_uint64_scale_int (GST_SECOND, self->fps_d, self->fps_n);
    GST_OBJECT_UNLOCK (self);
    /* a live frame is delivered once rendered, within one frame time of capture */
    gst_query_set_latency (query, gst_base_src_is_live (bsrc), lat, lat);
    return TRUE;
  }
  return GST_BASE_SRC_CLASS (parent_class)->query (bsrc, query);
}

static GstFlowReturn
gst_pan_tilt_sim_src_fill (GstPushSrc * psrc, GstBuffer * buf)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (psrc);
  GstBaseSrc *bsrc = GST_BASE_SRC (psrc);
  GstVideoFrame frame;
  cs_scene_truth gt;
  cs_head_pose pose;
  GstClockTime pts, dur, sim;
  gboolean dirty;
  cs_status st;
  gint fps_n = GST_VIDEO_INFO_FPS_N (&self->info), fps_d = GST_VIDEO_INFO_FPS_D (&self->info);

  if (G_UNLIKELY (GST_VIDEO_INFO_FORMAT (&self->info) == GST_VIDEO_FORMAT_UNKNOWN))
    goto not_negotiated;
  GST_OBJECT_LOCK (self);
  dirty = self->scene_dirty;
  GST_OBJECT_UNLOCK (self);
  if (dirty && !rebuild_scene (self))
    return GST_FLOW_ERROR;
  if (GST_VIDEO_INFO_WIDTH (&self->info) != cs_scene_get_config (self->scene)->width ||
      GST_VIDEO_INFO_HEIGHT (&self->info) != cs_scene_get_config (self->scene)->height)
    goto not_negotiated;

  sim = gst_util_uint64_scale (self->n_frames, (guint64) fps_d * GST_SECOND, fps_n);
  dur = gst_util_uint64_scale (self->n_frames + 1, (guint64) fps_d * GST_SECOND, fps_n) -
      sim;

  if (gst_base_src_is_live (bsrc)) {
    if (!self->have_start) {
      GstClock *clock = gst_element_get_clock (GST_ELEMENT (self));
      if (clock) {
        GstClockTime now = gst_clock_get_time (clock);
        GstClockTime base = gst_element_get_base_time (GST_ELEMENT (self));
        self->start_offset = now > base ? now - base : 0;
        gst_object_unref (clock);
      }
      self->have_start = TRUE;
    }
    pts = self->start_offset + sim;
    if (!wait_until (self, pts))
      return GST_FLOW_FLUSHING;
  } else {
    pts = sim;
  }

  /* The head advances by one frame duration per frame; the pose at capture time. */
  if (self->serve)
    cs_ptz_serve_lock (self->serve);
  if (self->n_frames > 0)
    cs_head_step (self->head, (double) dur / GST_SECOND);
  pose = cs_head_get_pose (self->head);
  if (self->serve)
    cs_ptz_serve_unlock (self->serve);

  if (!gst_video_frame_map (&frame, &self->info, buf, GST_MAP_WRITE))
    goto map_failed;
  st = cs_scene_render_moving (self->scene, (double) sim / GST_SECOND, pose.pan,
      pose.tilt, pose.pan_rate, pose.tilt_rate, GST_VIDEO_FRAME_PLANE_DATA (&frame, 0), GST_VIDEO_FRAME_PLANE_STRIDE (&frame, 0),
      self->pixfmt, NULL, 0, &gt);
  gst_video_frame_unmap (&frame);
  if (st != CS_OK)
    goto render_failed;

  attach_gt_meta (buf, &gt);
  write_gt_row (self, pts, &gt);

  GST_BUFFER_PTS (buf) = pts;
  GST_BUFFER_DTS (buf) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (buf) = dur;
  GST_BUFFER_OFFSET (buf) = self->n_frames;
  GST_BUFFER_OFFSET_END (buf) = self->n_frames + 1;
  if (self->n_frames == 0)
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DISCONT);
  self->n_frames++;
  return GST_FLOW_OK;

not_negotiated:
  GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
      ("format wasn't negotiated before fill, or size changed without renegotiation"));
  return GST_FLOW_NOT_NEGOTIATED;
map_failed:
  GST_ELEMENT_ERROR (self, RESOURCE, WRITE, (NULL), ("could not map the output buffer"));
  return GST_FLOW_ERROR;
render_failed:
  GST_ELEMENT_ERROR (self, STREAM, FAILED, (NULL), ("cs_scene_render: %s",
          cs_strerror (st)));
  return GST_FLOW_ERROR;
}

/* ------------------------------------------------------------------ class */

static void
gst_pan_tilt_sim_src_class_init (GstPanTiltSimSrcClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSrcClass *basesrc_class = GST_BASE_SRC_CLASS (klass);
  GstPushSrcClass *pushsrc_class = GST_PUSH_SRC_CLASS (klass);
  const GParamFlags rw = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS;
  const GParamFlags live = rw | GST_PARAM_MUTABLE_PLAYING;

  gobject_class->set_property = gst_pan_tilt_sim_src_set_property;
  gobject_class->get_property = gst_pan_tilt_sim_src_get_property;
  gobject_class->finalize = gst_pan_tilt_sim_src_finalize;
  element_class->change_state = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_change_state);

  g_object_class_install_property (gobject_class, PROP_WIDTH,
      g_param_spec_int ("width", "Width",
          "Frame width in pixels (16 .. 4096); the caps are fixed to it", 16, 4096,
          DEFAULT_PROP_WIDTH, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_HEIGHT,
      g_param_spec_int ("height", "Height",
          "Frame height in pixels (16 .. 4096); the caps are fixed to it", 16, 4096,
          DEFAULT_PROP_HEIGHT, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_FRAMERATE,
      gst_param_spec_fraction ("framerate", "Frame rate",
          "Frames per second (1/1 .. 240/1); simulated time advances by 1/framerate "
          "per frame", 1, 1, 240, 1, DEFAULT_PROP_FPS_N, DEFAULT_PROP_FPS_D,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_SEED,
      g_param_spec_uint64 ("seed", "Seed",
          "Seed of the sensor noise: the same seed and settings give the same frames",
          0, G_MAXUINT64, DEFAULT_PROP_SEED, live));
  g_object_class_install_property (gobject_class, PROP_SCENARIO,
      g_param_spec_enum ("scenario", "Scenario",
          "Trajectory of the ball (3 m in front of the camera, 1 m amplitude; approach: "
          "1.5 .. 4.5 m), 8 s per pass/period", GST_TYPE_PAN_TILT_SIM_SRC_SCENARIO,
          DEFAULT_PROP_SCENARIO, live));
  g_object_class_install_property (gobject_class, PROP_LIGHTING,
      g_param_spec_enum ("lighting", "Lighting",
          "Illumination schedule; its change happens at event-time",
          GST_TYPE_PAN_TILT_SIM_SRC_LIGHTING, DEFAULT_PROP_LIGHTING, live));
  g_object_class_install_property (gobject_class, PROP_EVENT_TIME,
      g_param_spec_double ("event-time", "Event time",
          "Simulated time of the lighting event in seconds (lights off, sweep start)",
          0.0, 1e6, DEFAULT_PROP_EVENT_TIME, live));
  g_object_class_install_property (gobject_class, PROP_TARGET_DIAMETER,
      g_param_spec_double ("target-diameter", "Target diameter",
          "Diameter of the ball in metres (0.01 .. 0.5)", 0.01, 0.5,
          DEFAULT_PROP_TARGET_DIAMETER, live));
  g_object_class_install_property (gobject_class, PROP_HFOV,
      g_param_spec_double ("hfov", "Horizontal field of view",
          "Horizontal field of view of the pinhole camera in degrees (5 .. 150); "
          "fx = fy = (width/2)/tan(hfov/2), principal point at the image centre",
          5.0, 150.0, DEFAULT_PROP_HFOV, live));
  g_object_class_install_property (gobject_class, PROP_TARGET_REFLECTANCE,
      g_param_spec_string ("target-reflectance", "Target reflectance",
          "Embedded reflectance of the ball, e.g. \"cc:red\", \"cc:orange yellow\", "
          "\"cc:yellow\", \"pmc:Orange\" (ColorChecker / PMC names)",
          DEFAULT_PROP_TARGET_REFLECTANCE, live));
  g_object_class_install_property (gobject_class, PROP_LAMP,
      g_param_spec_string ("lamp", "Lamp",
          "Embedded illuminant of the directional lamp: \"A\", \"D50\", \"D65\", "
          "\"FL1\" .. \"FL12\", \"LED-B1\" .. \"LED-B5\", \"LED-RGB1\", ... "
          "(ignored by temperature-sweep)", DEFAULT_PROP_LAMP, live));
  g_object_class_install_property (gobject_class, PROP_AMBIENT,
      g_param_spec_string ("ambient", "Ambient light",
          "Embedded illuminant of the ambient light that remains when the lamp is off",
          DEFAULT_PROP_AMBIENT, live));
  g_object_class_install_property (gobject_class, PROP_OFF_DURATION,
      g_param_spec_double ("off-duration", "Off duration",
          "lights-off: seconds until the lamp comes back on (0 = stays off)",
          0.0, 1e6, DEFAULT_PROP_OFF_DURATION, live));
  g_object_class_install_property (gobject_class, PROP_OFF_AMBIENT,
      g_param_spec_double ("off-ambient", "Ambient while off",
          "lights-off: factor on the ambient light while the lamp is off (0 .. 1; 1 = "
          "unchanged). Much of a room's diffuse light is the lamp's own light "
          "inter-reflected off walls and ceiling and goes with it: e.g. 0.3 leaves the "
          "ball several times dimmer", 0.0, 1.0, DEFAULT_PROP_OFF_AMBIENT, live));
  g_object_class_install_property (gobject_class, PROP_WINDOW,
      g_param_spec_string ("window", "Window light",
          "Embedded illuminant of the daylight beam through the window in the left wall "
          "(see window-intensity)", DEFAULT_PROP_WINDOW, live));
  g_object_class_install_property (gobject_class, PROP_WINDOW_INTENSITY,
      g_param_spec_double ("window-intensity", "Window intensity",
          "Intensity of a parallel daylight beam entering through a window in the left "
          "wall that lights a patch of the floor and far wall (never the ball's paths) "
          "and stays on through lights-off (0 = no window, .. 100)",
          0.0, 100.0, DEFAULT_PROP_WINDOW_INTENSITY, live));
  g_object_class_install_property (gobject_class, PROP_DISTRACTORS,
      g_param_spec_int ("distractors", "Distractors",
          "Number of hue-alike patches (skin, orange, brown) on the far wall (0 .. 6)",
          0, CS_SCENE_MAX_DISTRACTORS, DEFAULT_PROP_DISTRACTORS, live));
  g_object_class_install_property (gobject_class, PROP_NOISE,
      g_param_spec_double ("noise", "Noise",
          "Sensor noise scale: 1 = default shot (variance v/3000) and read (0.003) "
          "noise, 0 = noiseless (0 .. 10)", 0.0, 10.0, DEFAULT_PROP_NOISE, live));
  g_object_class_install_property (gobject_class, PROP_HEAD_MAX_RATE,
      g_param_spec_double ("head-max-rate", "Head maximum rate",
          "Top speed of each head axis in deg/s (1 .. 1000); the axes are 2nd-order "
          "servos (ω_n 12 rad/s, ζ 0.8, 600 deg/s², pan ±170°, tilt ±60°)",
          1.0, 1000.0, DEFAULT_PROP_HEAD_MAX_RATE, rw));
  g_object_class_install_property (gobject_class, PROP_HEAD_LATENCY,
      g_param_spec_double ("head-latency", "Head latency",
          "Seconds between a command's arrival and its effect on the head (0 .. 1)",
          0.0, 1.0, DEFAULT_PROP_HEAD_LATENCY, rw));
  /**
   * GstPanTiltSimSrc:head-model:
   *
   * The simulated head's model as comma-separated key=value pairs applied on top of
   * #GstPanTiltSimSrc:head-max-rate and #GstPanTiltSimSrc:head-latency (which set
   * rate= and latency= first): dynamics=second-order|first-order|integrator; per
   * axis or, with a pan- or tilt- prefix, for one: wn= (rad/s), zeta=, tau= (s,
   * first-order lag), rate= (deg/s), accel= (deg/s², 0 or off = no limit), min=,
   * max= (deg); latency= (s, dead time); table=linear|pelco (64 speed codes on a
   * non-linear curve); quantum= (deg, reply resolution); report-delay=, jitter= (s,
   * age of a reply's pose: delay + U(0, jitter)); position-only=1 (velocity commands
   * refused); seed=. Example: "dynamics=integrator,pan-rate=90,tilt-rate=60,
   * accel=off,table=pelco,jitter=0.02". Colorservo/head.h has the equations. Applied
   * at the NULL→READY change; an invalid string fails it with a settings error.
   */
  g_object_class_install_property (gobject_class, PROP_HEAD_MODEL,
      g_param_spec_string ("head-model", "Head model",
          "Head dynamics, speed table and reply timing as key=value pairs, e.g. "
          "\"dynamics=integrator,pan-rate=90,tilt-rate=60,accel=off,table=pelco\"",
          DEFAULT_PROP_HEAD_MODEL, rw));
  g_object_class_install_property (gobject_class, PROP_PROTOCOL,
      g_param_spec_enum ("protocol", "Protocol",
          "Pan-tilt protocol the simulated head is served with (visca-ip on UDP, the "
          "others on TCP); bound in the NULL->READY change", GST_TYPE_PAN_TILT_SIM_SRC_PROTOCOL,
          DEFAULT_PROP_PROTOCOL, rw));
  g_object_class_install_property (gobject_class, PROP_ADDRESS,
      g_param_spec_int ("address", "Address",
          "Device address the head answers to (Pelco-D 1..255, Pelco-P 1..32, VISCA "
          "1..7; ignored by the others)", 1, 255, DEFAULT_PROP_ADDRESS, rw));
  g_object_class_install_property (gobject_class, PROP_PORT,
      g_param_spec_int ("port", "Port",
          "Loopback port (127.0.0.1) the head is served on; 0 = pick a free port (see "
          "bound-port and the \"pantiltsimsrc-listening\" message); bound in the "
          "NULL->READY change", 0, 65535, DEFAULT_PROP_PORT, rw));
  g_object_class_install_property (gobject_class, PROP_BOUND_PORT,
      g_param_spec_int ("bound-port", "Bound port",
          "Port the head is actually served on (0 while not serving)", 0, 65535, 0,
          G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_property (gobject_class, PROP_GROUND_TRUTH,
      g_param_spec_string ("ground-truth", "Ground-truth file",
          "Path of a CSV file receiving one row of ground truth per frame (NULL: none)",
          DEFAULT_PROP_GROUND_TRUTH, rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_GROUND_TRUTH_SPECIAL,
      g_param_spec_boolean ("ground-truth-special-files", "Ground truth to special files",
          "Let ground-truth be a device, FIFO or symlink (FALSE: only a regular file, "
          "never following a symlink)", DEFAULT_PROP_GROUND_TRUTH_SPECIAL,
          rw | GST_PARAM_MUTABLE_READY));
  g_object_class_install_property (gobject_class, PROP_IS_LIVE,
      g_param_spec_boolean ("is-live", "Is live",
          "Live: wait on the clock until each frame's capture time; not live: "
          "produce frames as fast as downstream takes them",
          DEFAULT_PROP_IS_LIVE, rw | GST_PARAM_MUTABLE_READY));

  gst_element_class_set_static_metadata (element_class,
      "Simulated pan-tilt camera", "Source/Video",
      "Renders a ball under changing light as seen by a simulated pan-tilt head "
      "served on a loopback port with a real pan-tilt protocol. Ground-truth meta, "
      "messages: " CS_DOCDIR "/metas.md, messages.md",
      "colorservo developers");
  gst_element_class_add_static_pad_template (element_class, &src_template);

  basesrc_class->get_caps = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_get_caps);
  basesrc_class->set_caps = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_set_caps);
  basesrc_class->start = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_start);
  basesrc_class->stop = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_stop);
  basesrc_class->unlock = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_unlock);
  basesrc_class->unlock_stop = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_unlock_stop);
  basesrc_class->query = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_query);
  pushsrc_class->fill = GST_DEBUG_FUNCPTR (gst_pan_tilt_sim_src_fill);

  gst_type_mark_as_plugin_api (GST_TYPE_PAN_TILT_SIM_SRC_SCENARIO, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_PAN_TILT_SIM_SRC_LIGHTING, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_PAN_TILT_SIM_SRC_PROTOCOL, 0);

  GST_DEBUG_CATEGORY_INIT (gst_pan_tilt_sim_src_debug, "pantiltsimsrc", 0,
      "Simulated pan-tilt camera");
}

static void
gst_pan_tilt_sim_src_init (GstPanTiltSimSrc * self)
{
  self->width = DEFAULT_PROP_WIDTH;
  self->height = DEFAULT_PROP_HEIGHT;
  self->fps_n = DEFAULT_PROP_FPS_N;
  self->fps_d = DEFAULT_PROP_FPS_D;
  self->seed = DEFAULT_PROP_SEED;
  self->scenario = DEFAULT_PROP_SCENARIO;
  self->lighting = DEFAULT_PROP_LIGHTING;
  self->event_time = DEFAULT_PROP_EVENT_TIME;
  self->target_diameter = DEFAULT_PROP_TARGET_DIAMETER;
  self->hfov = DEFAULT_PROP_HFOV;
  self->target_reflectance = g_strdup (DEFAULT_PROP_TARGET_REFLECTANCE);
  self->lamp = g_strdup (DEFAULT_PROP_LAMP);
  self->ambient = g_strdup (DEFAULT_PROP_AMBIENT);
  self->off_duration = DEFAULT_PROP_OFF_DURATION;
  self->off_ambient = DEFAULT_PROP_OFF_AMBIENT;
  self->window = g_strdup (DEFAULT_PROP_WINDOW);
  self->window_intensity = DEFAULT_PROP_WINDOW_INTENSITY;
  self->distractors = DEFAULT_PROP_DISTRACTORS;
  self->noise = DEFAULT_PROP_NOISE;
  self->head_max_rate = DEFAULT_PROP_HEAD_MAX_RATE;
  self->head_latency = DEFAULT_PROP_HEAD_LATENCY;
  self->head_model = g_strdup (DEFAULT_PROP_HEAD_MODEL);
  self->protocol = DEFAULT_PROP_PROTOCOL;
  self->address = DEFAULT_PROP_ADDRESS;
  self->port = DEFAULT_PROP_PORT;
  self->gt_path = NULL;
  gst_video_info_init (&self->info);

  gst_base_src_set_live (GST_BASE_SRC (self), DEFAULT_PROP_IS_LIVE);
  gst_base_src_set_format (GST_BASE_SRC (self), GST_FORMAT_TIME);
}

static void
gst_pan_tilt_sim_src_finalize (GObject * object)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (object);

  g_free (self->target_reflectance);
  g_free (self->lamp);
  g_free (self->ambient);
  g_free (self->window);
  g_free (self->gt_path);
  g_free (self->head_model);
  g_free (self->gt_open_path);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

/* ------------------------------------------------------------------ properties */

static void
gst_pan_tilt_sim_src_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (object);

  if (prop_id == PROP_IS_LIVE) {
    gst_base_src_set_live (GST_BASE_SRC (self), g_value_get_boolean (value));
    return;
  }
  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_WIDTH:
      self->width = g_value_get_int (value);
      break;
    case PROP_HEIGHT:
      self->height = g_value_get_int (value);
      break;
    case PROP_FRAMERATE:
      self->fps_n = gst_value_get_fraction_numerator (value);
      self->fps_d = gst_value_get_fraction_denominator (value);
      break;
    case PROP_SEED:
      self->seed = g_value_get_uint64 (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_SCENARIO:
      self->scenario = g_value_get_enum (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_LIGHTING:
      self->lighting = g_value_get_enum (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_EVENT_TIME:
      self->event_time = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_TARGET_DIAMETER:
      self->target_diameter = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_HFOV:
      self->hfov = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_TARGET_REFLECTANCE:
      g_free (self->target_reflectance);
      self->target_reflectance = g_value_dup_string (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_LAMP:
      g_free (self->lamp);
      self->lamp = g_value_dup_string (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_AMBIENT:
      g_free (self->ambient);
      self->ambient = g_value_dup_string (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_OFF_DURATION:
      self->off_duration = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_OFF_AMBIENT:
      self->off_ambient = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_WINDOW:
      g_free (self->window);
      self->window = g_value_dup_string (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_WINDOW_INTENSITY:
      self->window_intensity = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_DISTRACTORS:
      self->distractors = g_value_get_int (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_NOISE:
      self->noise = g_value_get_double (value);
      self->scene_dirty = TRUE;
      break;
    case PROP_HEAD_MAX_RATE:
      self->head_max_rate = g_value_get_double (value);
      break;
    case PROP_HEAD_LATENCY:
      self->head_latency = g_value_get_double (value);
      break;
    case PROP_HEAD_MODEL:
      g_free (self->head_model);
      self->head_model = g_value_dup_string (value);
      break;
    case PROP_PROTOCOL:
      self->protocol = g_value_get_enum (value);
      break;
    case PROP_ADDRESS:
      self->address = g_value_get_int (value);
      break;
    case PROP_PORT:
      self->port = g_value_get_int (value);
      break;
    case PROP_GROUND_TRUTH:
      g_free (self->gt_path);
      self->gt_path = g_value_dup_string (value);
      break;
    case PROP_GROUND_TRUTH_SPECIAL:
      self->gt_special = g_value_get_boolean (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_pan_tilt_sim_src_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstPanTiltSimSrc *self = GST_PAN_TILT_SIM_SRC (object);

  if (prop_id == PROP_IS_LIVE) {
    g_value_set_boolean (value, gst_base_src_is_live (GST_BASE_SRC (self)));
    return;
  }
  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_WIDTH:
      g_value_set_int (value, self->width);
      break;
    case PROP_HEIGHT:
      g_value_set_int (value, self->height);
      break;
    case PROP_FRAMERATE:
      gst_value_set_fraction (value, self->fps_n, self->fps_d);
      break;
    case PROP_SEED:
      g_value_set_uint64 (value, self->seed);
      break;
    case PROP_SCENARIO:
      g_value_set_enum (value, self->scenario);
      break;
    case PROP_LIGHTING:
      g_value_set_enum (value, self->lighting);
      break;
    case PROP_EVENT_TIME:
      g_value_set_double (value, self->event_time);
      break;
    case PROP_TARGET_DIAMETER:
      g_value_set_double (value, self->target_diameter);
      break;
    case PROP_HFOV:
      g_value_set_double (value, self->hfov);
      break;
    case PROP_TARGET_REFLECTANCE:
      g_value_set_string (value, self->target_reflectance);
      break;
    case PROP_LAMP:
      g_value_set_string (value, self->lamp);
      break;
    case PROP_AMBIENT:
      g_value_set_string (value, self->ambient);
      break;
    case PROP_OFF_DURATION:
      g_value_set_double (value, self->off_duration);
      break;
    case PROP_OFF_AMBIENT:
      g_value_set_double (value, self->off_ambient);
      break;
    case PROP_WINDOW:
      g_value_set_string (value, self->window);
      break;
    case PROP_WINDOW_INTENSITY:
      g_value_set_double (value, self->window_intensity);
      break;
    case PROP_DISTRACTORS:
      g_value_set_int (value, self->distractors);
      break;
    case PROP_NOISE:
      g_value_set_double (value, self->noise);
      break;
    case PROP_HEAD_MAX_RATE:
      g_value_set_double (value, self->head_max_rate);
      break;
    case PROP_HEAD_LATENCY:
      g_value_set_double (value, self->head_latency);
      break;
    case PROP_HEAD_MODEL:
      g_value_set_string (value, self->head_model);
      break;
    case PROP_PROTOCOL:
      g_value_set_enum (value, self->protocol);
      break;
    case PROP_ADDRESS:
      g_value_set_int (value, self->address);
      break;
    case PROP_PORT:
      g_value_set_int (value, self->port);
      break;
    case PROP_BOUND_PORT:
      g_value_set_int (value, self->bound_port);
      break;
    case PROP_GROUND_TRUTH:
      g_value_set_string (value, self->gt_path);
      break;
    case PROP_GROUND_TRUTH_SPECIAL:
      g_value_set_boolean (value, self->gt_special);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}
