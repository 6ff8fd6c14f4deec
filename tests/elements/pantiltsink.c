/* pantiltsink against the loopback protocol server (lib/colorservo/ptzserver.h):
 * the head reaches commanded angles over TCP and UDP, a server restart mid-stream is
 * a warning plus a reconnection, limits hold for random input, flushing and state
 * changes never hang on a stuck link. Ports are chosen free at run time (port 0). */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "colorservo/ptcmd.h"
#include "colorservo/ptzserver.h"
#include "gstcsmeta.h"
#include "elemgst.c"

typedef struct {
  cs_head *head;
  cs_ptz_server *srv;
  cs_ptz_serve *sv;
  int port;
} Sim;

static void
sim_up (Sim * s, cs_ptz_protocol p, cs_ptz_serve_transport t, int port, cs_head * head)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  hc.pan.min_angle = -175;
  hc.pan.max_angle = 175;
  hc.tilt.min_angle = -80;
  hc.tilt.max_angle = 80;
  hc.pan.max_rate = hc.tilt.max_rate = 200;
  hc.pan.max_accel = hc.tilt.max_accel = 2000;
  if (head)
    s->head = head;
  else
    fail_unless_equals_int (cs_head_create (&hc, &s->head), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (p, &pc);
  pc.pan_max_rate = pc.tilt_max_rate = 60.0;    /* as the sink's head-max-rate */
  fail_unless_equals_int (cs_ptz_server_create (&pc, s->head, &s->srv), CS_OK);
  cs_ptz_serve_config sc = {.transport = t,.port = port,.step_head = TRUE };
  fail_unless_equals_int (cs_ptz_serve_create (&sc, s->srv, &s->sv), CS_OK);
  s->port = cs_ptz_serve_port (s->sv);
  fail_unless_equals_int (cs_ptz_serve_start (s->sv), CS_OK);
}

/* Kills the server; keeps the head unless free_head. */
static void
sim_down (Sim * s, gboolean free_head)
{
  cs_ptz_serve_destroy (s->sv);
  cs_ptz_server_destroy (s->srv);
  s->sv = NULL;
  s->srv = NULL;
  if (free_head) {
    cs_head_destroy (s->head);
    s->head = NULL;
  }
}

static cs_head_pose
sim_pose (Sim * s)
{
  cs_ptz_serve_lock (s->sv);
  cs_head_pose p = cs_head_get_pose (s->head);
  cs_ptz_serve_unlock (s->sv);
  return p;
}

static GstHarness *
sink_harness (const gchar * extra, const gchar * scheme, int port, const gchar * proto,
    GstBus ** bus)
{
  GstElement *e = gst_element_factory_make ("pantiltsink", NULL);
  fail_unless (e != NULL);
  gchar *dev = g_strdup_printf ("%s://127.0.0.1:%d", scheme, port);
  g_object_set (e, "device", dev, NULL);
  g_free (dev);
  gst_util_set_object_arg (G_OBJECT (e), "protocol", proto);
  gchar **kv = g_strsplit (extra ? extra : "", " ", -1);
  for (gchar ** p = kv; *p; p++) {
    gchar **pair = g_strsplit (*p, "=", 2);
    if (pair[0] && pair[1])
      gst_util_set_object_arg (G_OBJECT (e), pair[0], pair[1]);
    g_strfreev (pair);
  }
  g_strfreev (kv);
  /* the bus first: the harness starts the sink at once, and start() already posts */
  *bus = gst_bus_new ();
  gst_element_set_bus (e, *bus);
  GstHarness *h = gst_harness_new_with_element (e, "sink", NULL);
  gst_object_unref (e);
  gst_harness_set_src_caps_str (h, GST_CS_PAN_TILT_CAPS);
  return h;
}

static gboolean
wait_pose (Sim * s, double pan, double tilt, double tol, double seconds)
{
  gint64 end = g_get_monotonic_time () + (gint64) (seconds * 1e6);
  while (g_get_monotonic_time () < end) {
    cs_head_pose p = sim_pose (s);
    if (fabs (p.pan - pan) < tol && fabs (p.tilt - tilt) < tol)
      return TRUE;
    g_usleep (20000);
  }
  return FALSE;
}

static guint
count_messages (GstBus * bus, GstMessageType type, const gchar * name)
{
  guint n = 0;
  GstMessage *m;
  while ((m = gst_bus_pop_filtered (bus, type))) {
    if (!name || (gst_message_get_structure (m) &&
            gst_structure_has_name (gst_message_get_structure (m), name)))
      n++;
    gst_message_unref (m);
  }
  return n;
}

/* Pops every message: returns the element messages named `name`, *last (may be
 * NULL) gets a copy of the last one, *warnings (may be NULL) the warnings. */
static guint
pop_named_w (GstBus * bus, const gchar * name, GstStructure ** last, guint * warnings)
{
  guint n = 0;
  GstMessage *m;
  while ((m = gst_bus_pop (bus))) {
    const GstStructure *st = gst_message_get_structure (m);
    if (warnings && GST_MESSAGE_TYPE (m) == GST_MESSAGE_WARNING)
      (*warnings)++;
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ELEMENT && st &&
        gst_structure_has_name (st, name)) {
      n++;
      if (last) {
        if (*last)
          gst_structure_free (*last);
        *last = gst_structure_copy (st);
      }
    }
    gst_message_unref (m);
  }
  return n;
}

static guint
pop_named (GstBus * bus, const gchar * name, GstStructure ** last)
{
  return pop_named_w (bus, name, last, NULL);
}

static guint64
field_u64 (const GstStructure * st, const gchar * f)
{
  guint64 v = 0;
  fail_unless (gst_structure_get_uint64 (st, f, &v), "no field %s", f);
  return v;
}

static guint64
stat_of (GstElement * e, const gchar * field)
{
  GstStructure *s = NULL;
  guint64 v = 0;
  g_object_get (e, "stats", &s, NULL);
  fail_unless (s != NULL);
  fail_unless (gst_structure_get_uint64 (s, field, &v));
  gst_structure_free (s);
  return v;
}

static void
reach_angles (cs_ptz_protocol p, cs_ptz_serve_transport t, const gchar * scheme)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, p, t, 0, NULL);
  GstHarness *h = sink_harness ("query-rate=20 max-pan-rate=90 max-tilt-rate=90", scheme,
      s.port, cs_ptz_protocol_name (p), &bus);
  gst_harness_play (h);
  /* First a pose is learnt from the queries, then the targets. */
  const double targets[][2] = { {30.0, -10.0}, {-45.5, 25.0} };
  for (guint k = 0; k < G_N_ELEMENTS (targets); k++) {
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (k, CS_PTCMD_ABS,
                targets[k][0], targets[k][1], 0, 0)), GST_FLOW_OK);
    fail_unless (wait_pose (&s, targets[k][0], targets[k][1], 0.1, 5.0),
        "%s: head at %.2f,%.2f, wanted %.2f,%.2f", cs_ptz_protocol_name (p),
        sim_pose (&s).pan, sim_pose (&s).tilt, targets[k][0], targets[k][1]);
  }
  /* Position feedback: element messages and upstream head-pose events (after the
   * servo has settled: it overshoots the end of a ramp by a few tenths). */
  g_usleep (800000);
  cs_head_pose settled = sim_pose (&s);
  GstMessage *m;
  gboolean saw_pose = FALSE;
  while ((m = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT))) {
    const GstStructure *st = gst_message_get_structure (m);
    if (gst_structure_has_name (st, "pantiltsink-pose")) {
      gdouble pan, tilt;
      fail_unless (gst_structure_get_double (st, "pan", &pan));
      fail_unless (gst_structure_get_double (st, "tilt", &tilt));
      saw_pose = TRUE;
    }
    gst_message_unref (m);
  }
  fail_unless (saw_pose);
  fail_unless (gst_harness_upstream_events_received (h) > 0);
  GstEvent *ev, *last = NULL;
  while ((ev = gst_harness_try_pull_upstream_event (h))) {
    if (GST_EVENT_TYPE (ev) == GST_EVENT_CUSTOM_UPSTREAM) {
      if (last)
        gst_event_unref (last);
      last = ev;
    } else {
      gst_event_unref (ev);
    }
  }
  fail_unless (last != NULL);
  GstCsHeadPose hp;
  fail_unless (gst_cs_head_pose_event_parse (last, &hp));
  gst_event_unref (last);
  double tol = p == CS_PTZ_VISCA_IP ? 0.15 : 0.05;
  fail_unless (fabs (hp.pan - settled.pan) < tol && fabs (hp.tilt - settled.tilt) < tol,
      "head-pose event %.3f,%.3f, head %.3f,%.3f", hp.pan, hp.tilt, settled.pan,
      settled.tilt);
  fail_unless (fabs (settled.pan + 45.5) < 0.05 && fabs (settled.tilt - 25.0) < 0.05);
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_WARNING, NULL), 0);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_START_TEST (test_reach_tcp_pelco_d)
{
  reach_angles (CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP, "tcp");
}

GST_END_TEST;

GST_START_TEST (test_reach_tcp_flir)
{
  reach_angles (CS_PTZ_FLIR_PTU, CS_PTZ_SERVE_TCP, "tcp");
}

GST_END_TEST;

GST_START_TEST (test_reach_udp_visca_ip)
{
  reach_angles (CS_PTZ_VISCA_IP, CS_PTZ_SERVE_UDP, "udp");
}

GST_END_TEST;

GST_START_TEST (test_server_restart)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP, 0, NULL);
  int port = s.port;
  GstHarness *h = sink_harness ("query-rate=10 reconnect-max=200 timeout=200", "tcp", port,
      "pelco-d", &bus);
  gst_harness_play (h);
  fail_unless_equals_int (gst_harness_push (h, cmd_buffer (0, CS_PTCMD_ABS, 10, 5, 0, 0)),
      GST_FLOW_OK);
  fail_unless (wait_pose (&s, 10, 5, 0.1, 4.0));
  /* the first connect: one link-up, no reconnect yet, no link-down */
  GstStructure *up = NULL, *down = NULL;
  fail_unless_equals_int (pop_named (bus, "pantiltsink-link-up", &up), 1);
  fail_unless_equals_uint64 (field_u64 (up, "reconnects"), 0);
  fail_unless_equals_uint64 (field_u64 (up, "down-time"), 0);
  g_clear_pointer (&up, gst_structure_free);
  /* Kill the server; keep streaming 400 commands while it is gone. */
  sim_down (&s, FALSE);
  for (guint i = 0; i < 400; i++) {
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (i + 1, CS_PTCMD_ABS,
                -20.0 + i * 0.1, -5.0, 0, 0)), GST_FLOW_OK);
    g_usleep (1000);
  }
  g_usleep (300000);
  /* a warning and one link-down for the whole outage (however many reconnects fail) */
  guint warnings = 0;
  fail_unless_equals_int (pop_named_w (bus, "pantiltsink-link-down", &down, &warnings), 1);
  fail_unless (warnings >= 1, "no warning after the server died");
  fail_unless (strlen (gst_structure_get_string (down, "reason")) > 0);
  fail_unless (g_str_has_prefix (gst_structure_get_string (down, "device"), "tcp://"));
  g_clear_pointer (&down, gst_structure_free);
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR, NULL), 0);
  GstState state;
  gst_element_get_state (h->element, &state, NULL, 0);
  fail_unless_equals_int (state, GST_STATE_PLAYING);
  guint64 writes_down = stat_of (h->element, "writes");
  /* Back on the same port: the sink reconnects, the head goes to the LATEST command. */
  sim_up (&s, CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP, port, s.head);
  fail_unless (wait_pose (&s, -20.0 + 399 * 0.1, -5.0, 0.1, 5.0),
      "after restart the head is at %.2f,%.2f", sim_pose (&s).pan, sim_pose (&s).tilt);
  fail_unless (stat_of (h->element, "reconnects") >= 1);
  /* link-up on reconnect, with the time it was down (≥ the 300 ms + 400 commands) */
  fail_unless_equals_int (pop_named (bus, "pantiltsink-link-up", &up), 1);
  fail_unless (field_u64 (up, "reconnects") >= 1);
  fail_unless (field_u64 (up, "down-time") >= 300 * GST_MSECOND,
      "down for %" G_GUINT64_FORMAT " ns", field_u64 (up, "down-time"));
  g_clear_pointer (&up, gst_structure_free);
  /* Nothing was queued up: 400 commands arrived while down, far fewer went out after
   * (slew steps at 20 Hz plus queries over the ~1 s it took). */
  guint64 writes_up = stat_of (h->element, "writes") - writes_down;
  fail_unless (writes_up < 150, "%" G_GUINT64_FORMAT " writes after reconnect", writes_up);
  fail_unless (stat_of (h->element, "commands") == 401);
  gst_element_get_state (h->element, &state, NULL, 0);
  fail_unless_equals_int (state, GST_STATE_PLAYING);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_END_TEST;

GST_START_TEST (test_limits_hold_fuzz)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP, 0, NULL);
  GstHarness *h = sink_harness ("query-rate=20 pan-min=-30 pan-max=30 tilt-min=-20 "
      "tilt-max=20 max-pan-rate=40 max-tilt-rate=30 update-rate=50", "tcp", s.port,
      "pelco-d", &bus);
  gst_harness_play (h);
  /* Wait for the first pose so the sink knows where the head is. */
  gint64 end = g_get_monotonic_time () + 3 * G_USEC_PER_SEC;
  while (stat_of (h->element, "writes") < 3 && g_get_monotonic_time () < end)
    g_usleep (20000);
  g_usleep (200000);
  GRand *rnd = g_rand_new_with_seed (77);
  double max_pan = 0, max_tilt = 0, max_pr = 0, max_tr = 0;
  /* Head samples (time, pan, tilt): rates are judged over ≥ 100 ms windows, since the
   * servo answers each discrete setpoint step with a short velocity spike. */
  GArray *hist = g_array_new (FALSE, FALSE, sizeof (double) * 3);
  /* First drive into the limits on purpose: a huge velocity, then a far target. */
  const cs_ptcmd_mode push_modes[2] = { CS_PTCMD_VEL, CS_PTCMD_ABS };
  for (int j = 0; j < 2; j++) {
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (1000 + j, push_modes[j],
                -1000, 1000, 500, -500)), GST_FLOW_OK);
    for (int k = 0; k < (j == 0 ? 120 : 240); k++) {
      g_usleep (10000);
      cs_head_pose p = sim_pose (&s);
      max_pan = MAX (max_pan, fabs (p.pan));
      max_tilt = MAX (max_tilt, fabs (p.tilt));
      double smp[3] = { p.time, p.pan, p.tilt };
      g_array_append_vals (hist, smp, 1);
    }
    cs_head_pose p = sim_pose (&s);
    double want_pan = j == 0 ? 30.0 : -30.0, want_tilt = j == 0 ? -20.0 : 20.0;
    fail_unless (fabs (p.pan - want_pan) < 0.5 && fabs (p.tilt - want_tilt) < 0.5,
        "pushed %d: head at %.2f,%.2f", j, p.pan, p.tilt);
  }
  for (guint i = 0; i < 250; i++) {
    /* abs 35 %, vel 35 %, rel 15 %, stop 10 %, home 5 %; each held 5..40 ms. */
    gint32 pick = g_rand_int_range (rnd, 0, 100);
    cs_ptcmd_mode mode = pick < 35 ? CS_PTCMD_ABS : pick < 70 ? CS_PTCMD_VEL :
        pick < 85 ? CS_PTCMD_REL : pick < 95 ? CS_PTCMD_STOP : CS_PTCMD_HOME;
    double a = g_rand_double_range (rnd, -500, 500), b = g_rand_double_range (rnd, -500, 500);
    double r1 = g_rand_double_range (rnd, -900, 900), r2 = g_rand_double_range (rnd, -900, 900);
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (i, mode, a, b, r1, r2)),
        GST_FLOW_OK);
    gint32 hold = g_rand_int_range (rnd, 1, 9);
    for (int k = 0; k < hold; k++) {
      g_usleep (5000);
      cs_head_pose p = sim_pose (&s);
      max_pan = MAX (max_pan, fabs (p.pan));
      max_tilt = MAX (max_tilt, fabs (p.tilt));
      double smp[3] = { p.time, p.pan, p.tilt };
      g_array_append_vals (hist, smp, 1);
    }
  }
  g_rand_free (rnd);
  /* The soft limits and rate limits hold (tolerance: the servo's small overshoot). */
  fail_unless (max_pan <= 30.5, "pan reached %.2f", max_pan);
  fail_unless (max_tilt <= 20.5, "tilt reached %.2f", max_tilt);
  for (guint i = 0, j = 0; i < hist->len; i++) {
    const double *a = (const double *) hist->data + 3 * i;
    while (j < hist->len && ((const double *) hist->data)[3 * j] < a[0] + 0.1)
      j++;
    if (j == hist->len)
      break;
    const double *b = (const double *) hist->data + 3 * j;
    max_pr = MAX (max_pr, fabs (b[1] - a[1]) / (b[0] - a[0]));
    max_tr = MAX (max_tr, fabs (b[2] - a[2]) / (b[0] - a[0]));
  }
  g_array_free (hist, TRUE);
  g_print ("limits fuzz: max |pan| %.2f (limit 30), max |tilt| %.2f (20), 100-ms rates "
      "pan %.2f (40) tilt %.2f (30) deg/s\n", max_pan, max_tilt, max_pr, max_tr);
  fail_unless (max_pr > 30.0, "pan never moved fast (%.2f): test not exercised", max_pr);
  fail_unless (max_pr <= 40.0 * 1.05, "pan rate reached %.2f", max_pr);
  fail_unless (max_tr <= 30.0 * 1.05, "tilt rate reached %.2f", max_tr);
  fail_unless (count_messages (bus, GST_MESSAGE_ELEMENT, "pantiltsink-clamped") >= 1);
  fail_unless (stat_of (h->element, "clamped") > 100);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_END_TEST;

/* A peer that accepts (via the backlog) but never reads nor answers. */
static int
stuck_listener (int *port, int backlog)
{
  int fd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = {.sin_family = AF_INET,.sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  int small = 1024;
  setsockopt (fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  fail_unless (bind (fd, (struct sockaddr *) &a, sizeof a) == 0);
  fail_unless (listen (fd, backlog) == 0);
  socklen_t l = sizeof a;
  getsockname (fd, (struct sockaddr *) &a, &l);
  *port = ntohs (a.sin_port);
  return fd;
}

GST_START_TEST (test_flush_stuck_link)
{
  int port;
  int lfd = stuck_listener (&port, 4);
  GstBus *bus;
  GstHarness *h = sink_harness ("query-rate=50 update-rate=200 timeout=300", "tcp", port,
      "pelco-d", &bus);
  gst_harness_play (h);
  for (guint i = 0; i < 200; i++)
    gst_harness_push (h, cmd_buffer (i, CS_PTCMD_VEL, 0, 0, 30, 10));
  g_usleep (200000);
  gint64 t0 = g_get_monotonic_time ();
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_start ()));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_stop (TRUE)));
  gint64 dt = g_get_monotonic_time () - t0;
  fail_unless (dt < 500000, "flush took %" G_GINT64_FORMAT " us", dt);
  gst_harness_set_src_caps_str (h, GST_CS_PAN_TILT_CAPS);
  fail_unless_equals_int (gst_harness_push (h, cmd_buffer (999, CS_PTCMD_STOP, 0, 0, 0, 0)),
      GST_FLOW_OK);
  t0 = g_get_monotonic_time ();
  fail_unless_equals_int (gst_element_set_state (h->element, GST_STATE_NULL),
      GST_STATE_CHANGE_SUCCESS);
  dt = g_get_monotonic_time () - t0;
  fail_unless (dt < 1500000, "stop took %" G_GINT64_FORMAT " us", dt);
  gst_harness_teardown (h);
  drop_bus (bus);
  close (lfd);
}

GST_END_TEST;

GST_START_TEST (test_stop_while_connect_hangs)
{
  /* A full accept queue: SYNs are dropped, connect() would hang; the timeout bounds it. */
  int port;
  int lfd = stuck_listener (&port, 0);
  int fillers[4];
  for (int i = 0; i < 4; i++) {
    fillers[i] = socket (AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    struct sockaddr_in a = {.sin_family = AF_INET,.sin_port = htons (port),
      .sin_addr.s_addr = htonl (INADDR_LOOPBACK)
    };
    connect (fillers[i], (struct sockaddr *) &a, sizeof a);
  }
  g_usleep (50000);
  GstBus *bus;
  GstHarness *h = sink_harness ("timeout=400", "tcp", port, "pelco-d", &bus);
  gint64 t0 = g_get_monotonic_time ();
  gst_harness_play (h);
  gst_harness_push (h, cmd_buffer (1, CS_PTCMD_ABS, 5, 5, 0, 0));
  g_usleep (300000);
  fail_unless_equals_int (gst_element_set_state (h->element, GST_STATE_NULL),
      GST_STATE_CHANGE_SUCCESS);
  gint64 dt = g_get_monotonic_time () - t0;
  fail_unless (dt < 2500000, "start+stop took %" G_GINT64_FORMAT " us", dt);
  gst_harness_teardown (h);
  drop_bus (bus);
  for (int i = 0; i < 4; i++)
    close (fillers[i]);
  close (lfd);
}

GST_END_TEST;

GST_START_TEST (test_chunked_lines_and_junk)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, CS_PTZ_VISCA, CS_PTZ_SERVE_TCP, 0, NULL);
  GstHarness *h = sink_harness ("query-rate=20", "tcp", s.port, "visca", &bus);
  gst_harness_play (h);
  /* Three lines, one of them junk, delivered in 7-byte chunks (as filesrc would). */
  GString *all = g_string_new (NULL);
  const double tg[][2] = { {12.0, 3.0}, {-33.0, -7.0} };
  for (int k = 0; k < 2; k++) {
    cs_ptcmd c = {.seq = (guint32) k,.t = -1,.mode = CS_PTCMD_ABS,.pan = tg[k][0],
      .tilt = tg[k][1]
    };
    char line[CS_PTCMD_MAX_LINE];
    cs_ptcmd_format (&c, line, sizeof line);
    g_string_append (all, line);
    if (k == 0)
      g_string_append (all, "PTC1 this is not a command\n");
  }
  for (gsize off = 0; off < all->len; off += 7) {
    gsize n = MIN (7, all->len - off);
    gst_harness_push (h, gst_buffer_new_memdup (all->str + off, n));
  }
  g_string_free (all, TRUE);
  fail_unless (wait_pose (&s, -33.0, -7.0, 0.1, 5.0), "head at %.2f,%.2f",
      sim_pose (&s).pan, sim_pose (&s).tilt);
  fail_unless_equals_int (stat_of (h->element, "bad-lines"), 1);
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_WARNING, NULL), 1);
  /* Limits changed while PLAYING apply to the next command. */
  g_object_set (h->element, "pan-max", 5.0, NULL);
  gst_harness_push (h, cmd_buffer (5, CS_PTCMD_ABS, 50.0, 0.0, 0, 0));
  fail_unless (wait_pose (&s, 5.0, 0.0, 0.1, 5.0), "head at %.2f", sim_pose (&s).pan);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_END_TEST;

GST_START_TEST (test_eos_drains)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP, 0, NULL);
  GstHarness *h = sink_harness ("query-rate=20 max-pan-rate=50", "tcp", s.port, "pelco-d",
      &bus);
  gst_harness_play (h);
  g_usleep (300000);             /* the first pose is known */
  /* A far target then EOS at once (a replayed file ends): EOS returns only when the
   * setpoint got there, so a pipeline shutting down at EOS does not cut the move. */
  gst_harness_push (h, cmd_buffer (1, CS_PTCMD_ABS, 60.0, -10.0, 0, 0));
  gint64 t0 = g_get_monotonic_time ();
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  double dt = (g_get_monotonic_time () - t0) * 1e-6;
  fail_unless (dt > 0.9 && dt < 5.0, "EOS drained in %.2f s (60 deg at 50 deg/s)", dt);
  fail_unless (wait_pose (&s, 60.0, -10.0, 0.1, 1.0), "head at %.2f,%.2f",
      sim_pose (&s).pan, sim_pose (&s).tilt);
  gst_harness_teardown (h);
  drop_bus (bus);

  /* A velocity then EOS: the head is stopped, not left turning. */
  h = sink_harness ("query-rate=20", "tcp", s.port, "pelco-d", &bus);
  gst_harness_play (h);
  g_usleep (300000);
  gst_harness_push (h, cmd_buffer (1, CS_PTCMD_VEL, 0, 0, -30.0, 0.0));
  g_usleep (500000);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  g_usleep (500000);
  cs_head_pose a = sim_pose (&s);
  g_usleep (500000);
  cs_head_pose b = sim_pose (&s);
  fail_unless (a.pan < 55.0, "velocity did not act (%.2f)", a.pan);
  fail_unless (fabs (b.pan - a.pan) < 0.05, "still turning after EOS: %.2f → %.2f", a.pan,
      b.pan);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_END_TEST;

GST_START_TEST (test_state_cycles)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, CS_PTZ_PELCO_P, CS_PTZ_SERVE_TCP, 0, NULL);
  GstHarness *h = sink_harness ("query-rate=20", "tcp", s.port, "pelco-p", &bus);
  const GstState path[] = { GST_STATE_READY, GST_STATE_PAUSED, GST_STATE_PLAYING,
    GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_NULL
  };
  for (int cycle = 0; cycle < 3; cycle++) {
    for (guint k = 0; k < 3; k++)
      fail_unless (gst_element_set_state (h->element, path[k]) != GST_STATE_CHANGE_FAILURE);
    gst_harness_set_src_caps_str (h, GST_CS_PAN_TILT_CAPS);
    double pan = -20.0 + 20.0 * cycle;
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (cycle, CS_PTCMD_ABS, pan,
                5.0 * cycle, 0, 0)), GST_FLOW_OK);
    fail_unless (wait_pose (&s, pan, 5.0 * cycle, 0.1, 4.0), "cycle %d: head at %.2f,%.2f",
        cycle, sim_pose (&s).pan, sim_pose (&s).tilt);
    for (guint k = 3; k < G_N_ELEMENTS (path); k++)
      fail_unless (gst_element_set_state (h->element, path[k]) != GST_STATE_CHANGE_FAILURE);
  }
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR, NULL), 0);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_END_TEST;

GST_START_TEST (test_properties_while_playing)
{
  Sim s;
  GstBus *bus;
  sim_up (&s, CS_PTZ_MAESTRO, CS_PTZ_SERVE_UDP, 0, NULL);
  GstHarness *h = sink_harness ("query-rate=20 pan-min=-80 pan-max=80 tilt-min=-80 "
      "tilt-max=80", "udp", s.port, "maestro", &bus);
  gst_harness_play (h);
  GValue v = G_VALUE_INIT;
  g_value_init (&v, G_TYPE_DOUBLE);
  g_value_set_double (&v, 25.0);
  GstHarnessThread *t1 = gst_harness_stress_property_start_full (h, "pan-max", &v, 2000);
  g_value_set_double (&v, 7.0);
  GstHarnessThread *t2 = gst_harness_stress_property_start_full (h, "query-rate", &v, 3000);
  g_value_unset (&v);
  for (guint i = 0; i < 100; i++) {
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (i, i % 2 ? CS_PTCMD_VEL :
                CS_PTCMD_ABS, 60.0 - i, 10.0, 20.0, -5.0)), GST_FLOW_OK);
    g_usleep (5000);
  }
  gst_harness_stress_thread_stop (t1);
  gst_harness_stress_thread_stop (t2);
  /* pan-max stayed 25 (the value stressed): the Maestro servo went no further. */
  gst_harness_push (h, cmd_buffer (200, CS_PTCMD_ABS, 70.0, 0.0, 0, 0));
  fail_unless (wait_pose (&s, 25.0, 0.0, 0.2, 5.0), "head at %.2f,%.2f",
      sim_pose (&s).pan, sim_pose (&s).tilt);
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_ERROR, NULL), 0);
  gst_harness_teardown (h);
  drop_bus (bus);
  sim_down (&s, TRUE);
}

GST_END_TEST;

GST_START_TEST (test_bad_settings)
{
  GstElement *e = gst_element_factory_make ("pantiltsink", NULL);
  fail_unless (e != NULL);
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (e, bus);
  /* No device. */
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  fail_unless (count_messages (bus, GST_MESSAGE_ERROR, NULL) >= 1);
  gst_element_set_state (e, GST_STATE_NULL);
  /* Malformed address, bad address for the protocol. */
  g_object_set (e, "device", "tcp://127.0.0.1", NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e, GST_STATE_NULL);
  g_object_set (e, "device", "tcp://127.0.0.1:9", "protocol", CS_PTZ_VISCA, "address", 9,
      NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e, GST_STATE_NULL);
  /* ONVIF runs over http:// only, and the other protocols not over it; a profile
   * token that would break the XML, or longer than 63 characters, is refused */
  g_object_set (e, "device", "tcp://127.0.0.1:9", "protocol", CS_PTZ_ONVIF, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e, GST_STATE_NULL);
  g_object_set (e, "device", "http://127.0.0.1:9/onvif", "protocol", CS_PTZ_PELCO_D,
      "address", 1, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  gst_element_set_state (e, GST_STATE_NULL);
  const gchar *bad_tokens[] = { "a b", "Profile_<1>",
    "P123456789012345678901234567890123456789012345678901234567890123" };
  for (guint k = 0; k < G_N_ELEMENTS (bad_tokens); k++) {
    g_object_set (e, "device", "http://127.0.0.1:9/onvif", "protocol", CS_PTZ_ONVIF,
        "onvif-profile", bad_tokens[k], NULL);
    fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
        GST_STATE_CHANGE_FAILURE);
    gst_element_set_state (e, GST_STATE_NULL);
  }
  g_object_set (e, "onvif-profile", "Profile_1", NULL);
  count_messages (bus, GST_MESSAGE_ERROR, NULL);
  /* A refused connection: a warning by default (the head may come later) … */
  int fd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = {.sin_family = AF_INET,.sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  bind (fd, (struct sockaddr *) &a, sizeof a);
  socklen_t l = sizeof a;
  getsockname (fd, (struct sockaddr *) &a, &l);
  close (fd);
  gchar *dev = g_strdup_printf ("tcp://127.0.0.1:%d", ntohs (a.sin_port));
  g_object_set (e, "device", dev, "protocol", CS_PTZ_PELCO_D, "address", 1, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_SUCCESS);
  g_usleep (300000);             /* within the first connection's 1-s grace: quiet */
  fail_unless_equals_int (count_messages (bus, GST_MESSAGE_WARNING, NULL), 0);
  g_usleep (1000000);
  fail_unless (count_messages (bus, GST_MESSAGE_WARNING, NULL) >= 1);
  gst_element_set_state (e, GST_STATE_NULL);
  /* … and an error with fault-is-error, with the system's text. */
  g_object_set (e, "fault-is-error", TRUE, NULL);
  fail_unless_equals_int (gst_element_set_state (e, GST_STATE_PAUSED),
      GST_STATE_CHANGE_FAILURE);
  GstMessage *m = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
  fail_unless (m != NULL);
  GError *err = NULL;
  gchar *dbg = NULL;
  gst_message_parse_error (m, &err, &dbg);
  fail_unless (err->domain == GST_RESOURCE_ERROR);
  fail_unless (dbg && strstr (dbg, "refused"), "debug '%s'", dbg);
  g_error_free (err);
  g_free (dbg);
  gst_message_unref (m);
  gst_element_set_state (e, GST_STATE_NULL);
  g_free (dev);
  gst_object_unref (e);
  drop_bus (bus);
}

GST_END_TEST;

static Suite *
pantiltsink_suite (void)
{
  Suite *s = suite_create ("pantiltsink");
  TCase *tc = tcase_create ("general");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_reach_tcp_pelco_d);
  tcase_add_test (tc, test_reach_tcp_flir);
  tcase_add_test (tc, test_reach_udp_visca_ip);
  tcase_add_test (tc, test_server_restart);
  tcase_add_test (tc, test_limits_hold_fuzz);
  tcase_add_test (tc, test_flush_stuck_link);
  tcase_add_test (tc, test_stop_while_connect_hangs);
  tcase_add_test (tc, test_chunked_lines_and_junk);
  tcase_add_test (tc, test_eos_drains);
  tcase_add_test (tc, test_state_cycles);
  tcase_add_test (tc, test_properties_while_playing);
  tcase_add_test (tc, test_bad_settings);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (pantiltsink);
