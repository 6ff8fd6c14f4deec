/* pantiltsink against heads that misbehave (issue 15, items 1 and 4). The peer is in
 * the test: a TCP listener or UDP socket that decodes every Pelco-D frame it reads and
 * integrates the pan those frames command (set-pan positions, and pan speed codes ×
 * time), as a head would execute them.
 *  - item 1: a silent TCP head, one that answers garbage, a mute UDP head and a link
 *    that closes and reconnects: the integrated commanded pan stays inside
 *    [pan-min, pan-max], and an unanswered query stream is a link fault (link-down)
 *    after reply-timeout;
 *  - item 4: a head that stops reading for a while: stale commands are dropped and
 *    flagged, and when it reads again it gets the latest setpoint, not a backlog. */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "colorservo/ptcmd.h"
#include "colorservo/ptz.h"
#include "gstcsmeta.h"
#include "elemgst.c"

#define HEAD_MAX_RATE 60.0     /* the sink's head-max-rate: Pelco speed 0x3F */

typedef enum {
  PEER_SILENT,                 /* TCP: reads, never answers */
  PEER_GARBAGE,                /* TCP: answers every read with random bytes */
  PEER_RECONNECT,              /* TCP: closes each connection after 1 s */
  PEER_MUTE_UDP,               /* UDP: reads datagrams, never answers */
  PEER_STALL,                  /* TCP: stops reading between stall_from and stall_to */
} PeerMode;

typedef struct {
  PeerMode mode;
  int lfd, port;
  GThread *thread;
  gint stop;
  GMutex lock;
  /* decoded (lock) */
  double pan, rate, last_t;    /* integrated commanded pan, current pan rate */
  double pan_lo, pan_hi;       /* extremes of the integrated pan */
  guint n_goto, n_move, n_frames, n_conns;
  double last_goto;            /* pan of the last set-pan frame */
  /* stall */
  double stall_from, stall_to; /* s since the peer started */
  gsize burst;                 /* bytes read in the first 100 ms after the stall */
  double t0;
  guint8 acc[4096];
  gsize acc_len;
} Peer;

static double
mono_s (void)
{
  return g_get_monotonic_time () * 1e-6;
}

/* Integrates up to t, then applies one frame. */
static void
peer_frame (Peer * p, const guint8 * f, double t)
{
  guint8 c1, c2, d1, d2;
  if (cs_pelco_parse_frame (CS_PTZ_PELCO_D, f, CS_PELCO_D_LEN, NULL, &c1, &c2, &d1,
          &d2) != CS_OK)
    return;
  p->pan += p->rate * (t - p->last_t);
  p->last_t = t;
  p->n_frames++;
  if (c1 == 0 && c2 == CS_PELCO_SET_PAN) {
    p->pan = p->last_goto = cs_pelco_wire_to_deg ((guint16) (d1 << 8 | d2));
    p->n_goto++;
  } else if (c1 == 0 && (c2 & 0x01) == 0 && c2 <= 0x1E) {
    /* a drive frame: right/left with the pan speed code (0 bits: stop) */
    double r = d1 * HEAD_MAX_RATE / CS_PELCO_MAX_SPEED;
    p->rate = (c2 & CS_PELCO_RIGHT) ? r : (c2 & CS_PELCO_LEFT) ? -r : 0.0;
    if (c2 & (CS_PELCO_RIGHT | CS_PELCO_LEFT))
      p->n_move++;
  }
  p->pan_lo = MIN (p->pan_lo, p->pan);
  p->pan_hi = MAX (p->pan_hi, p->pan);
}

static void
peer_feed (Peer * p, const guint8 * b, gsize n)
{
  double t = mono_s ();
  g_mutex_lock (&p->lock);
  for (gsize i = 0; i < n; i++) {
    if (p->acc_len == sizeof p->acc)
      p->acc_len = 0;
    p->acc[p->acc_len++] = b[i];
  }
  gsize k = 0;
  while (p->acc_len - k >= CS_PELCO_D_LEN) {
    if (p->acc[k] == 0xFF && cs_pelco_parse_frame (CS_PTZ_PELCO_D, p->acc + k,
            CS_PELCO_D_LEN, NULL, NULL, NULL, NULL, NULL) == CS_OK) {
      peer_frame (p, p->acc + k, t);
      k += CS_PELCO_D_LEN;
    } else {
      k++;
    }
  }
  memmove (p->acc, p->acc + k, p->acc_len - k);
  p->acc_len -= k;
  g_mutex_unlock (&p->lock);
}

/* Reads fd until the peer stops or (mode RECONNECT) 1 s passed; FALSE on EOF. */
static gboolean
peer_serve (Peer * p, int fd, GRand * rnd)
{
  double opened = mono_s ();
  gboolean stalled_done = FALSE;
  while (!g_atomic_int_get (&p->stop)) {
    double now = mono_s () - p->t0;
    if (p->mode == PEER_RECONNECT && mono_s () - opened > 1.0)
      return TRUE;
    if (p->mode == PEER_STALL && now >= p->stall_from && now < p->stall_to) {
      g_usleep (10000);
      continue;
    }
    struct pollfd pf = {.fd = fd,.events = POLLIN };
    if (poll (&pf, 1, 20) <= 0)
      continue;
    guint8 b[512];
    ssize_t n = recv (fd, b, sizeof b, MSG_DONTWAIT);
    if (n == 0 && p->mode != PEER_MUTE_UDP)
      return FALSE;
    if (n < 0)
      continue;
    if (p->mode == PEER_STALL && now >= p->stall_to && !stalled_done) {
      /* The backlog: whatever is there within 100 ms of reading again. */
      gsize burst = (gsize) n;
      double until = mono_s () + 0.1;
      peer_feed (p, b, (gsize) n);
      while (mono_s () < until) {
        ssize_t m = recv (fd, b, sizeof b, MSG_DONTWAIT);
        if (m > 0) {
          burst += (gsize) m;
          peer_feed (p, b, (gsize) m);
        } else {
          g_usleep (1000);
        }
      }
      g_mutex_lock (&p->lock);
      p->burst = burst;
      g_mutex_unlock (&p->lock);
      stalled_done = TRUE;
      continue;
    }
    peer_feed (p, b, (gsize) n);
    if (p->mode == PEER_GARBAGE) {
      guint8 junk[32];
      for (guint i = 0; i < sizeof junk; i++)
        junk[i] = (guint8) g_rand_int (rnd);
      if (g_rand_boolean (rnd))
        junk[0] = 0xFF;        /* looks like a frame start */
      ssize_t w = send (fd, junk, sizeof junk, MSG_NOSIGNAL | MSG_DONTWAIT);
      (void) w;
    }
  }
  return TRUE;
}

static gpointer
peer_thread (gpointer data)
{
  Peer *p = data;
  GRand *rnd = g_rand_new_with_seed (15);
  if (p->mode == PEER_MUTE_UDP) {
    g_atomic_int_inc ((gint *) & p->n_conns);
    peer_serve (p, p->lfd, rnd);
  } else {
    while (!g_atomic_int_get (&p->stop)) {
      struct pollfd pf = {.fd = p->lfd,.events = POLLIN };
      if (poll (&pf, 1, 20) <= 0)
        continue;
      int fd = accept (p->lfd, NULL, NULL);
      if (fd < 0)
        continue;
      if (p->mode == PEER_STALL) {
        int small = 1024;
        setsockopt (fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
      }
      g_atomic_int_inc ((gint *) & p->n_conns);
      peer_serve (p, fd, rnd);
      close (fd);
    }
  }
  g_rand_free (rnd);
  return NULL;
}

static void
peer_start_on (Peer * p, PeerMode mode, int port)
{
  memset (p, 0, sizeof *p);
  p->mode = mode;
  g_mutex_init (&p->lock);
  p->pan_lo = p->pan_hi = 0.0;
  p->t0 = p->last_t = mono_s ();
  gboolean udp = mode == PEER_MUTE_UDP;
  p->lfd = socket (AF_INET, udp ? SOCK_DGRAM : SOCK_STREAM, 0);
  struct sockaddr_in a = {.sin_family = AF_INET,.sin_addr.s_addr = htonl (INADDR_LOOPBACK),
    .sin_port = htons ((guint16) port)
  };
  int one = 1;
  setsockopt (p->lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (mode == PEER_STALL) {
    int small = 1024;           /* inherited by the accepted socket */
    setsockopt (p->lfd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  }
  fail_unless (bind (p->lfd, (struct sockaddr *) &a, sizeof a) == 0);
  if (!udp)
    fail_unless (listen (p->lfd, 4) == 0);
  socklen_t l = sizeof a;
  getsockname (p->lfd, (struct sockaddr *) &a, &l);
  p->port = ntohs (a.sin_port);
  p->thread = g_thread_new ("peer", peer_thread, p);
}

static void
peer_start (Peer * p, PeerMode mode)
{
  peer_start_on (p, mode, 0);
}

static void
peer_stop (Peer * p)
{
  g_atomic_int_set (&p->stop, 1);
  g_thread_join (p->thread);
  close (p->lfd);
  g_mutex_clear (&p->lock);
}

static GstHarness *
faults_harness (const gchar * scheme, int port, const gchar * extra, GstBus ** bus)
{
  GstElement *e = gst_element_factory_make ("pantiltsink", NULL);
  fail_unless (e != NULL);
  gchar *dev = g_strdup_printf ("%s://127.0.0.1:%d", scheme, port);
  g_object_set (e, "device", dev, "protocol", CS_PTZ_PELCO_D, NULL);
  g_free (dev);
  gchar **kv = g_strsplit (extra, " ", -1);
  for (gchar ** q = kv; *q; q++) {
    gchar **pair = g_strsplit (*q, "=", 2);
    if (pair[0] && pair[1])
      gst_util_set_object_arg (G_OBJECT (e), pair[0], pair[1]);
    g_strfreev (pair);
  }
  g_strfreev (kv);
  *bus = gst_bus_new ();
  gst_element_set_bus (e, *bus);
  GstHarness *h = gst_harness_new_with_element (e, "sink", NULL);
  gst_object_unref (e);
  gst_harness_set_src_caps_str (h, GST_CS_PAN_TILT_CAPS);
  return h;
}

static guint
count_named (GstBus * bus, const gchar * name)
{
  guint n = 0;
  GstMessage *m;
  while ((m = gst_bus_pop (bus))) {
    const GstStructure *st = gst_message_get_structure (m);
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ELEMENT && st && gst_structure_has_name (st,
            name))
      n++;
    gst_message_unref (m);
  }
  return n;
}

static guint64
stat_u64 (GstElement * e, const gchar * field)
{
  GstStructure *s = NULL;
  guint64 v = 0;
  g_object_get (e, "stats", &s, NULL);
  fail_unless (s && gst_structure_get_uint64 (s, field, &v));
  gst_structure_free (s);
  return v;
}

/* pan-min=-5 pan-max=5; velocity commands of +30 then −30 deg/s for `seconds` (an
 * unguarded sink commands 30·seconds degrees); returns the number of link-down
 * messages. */
static guint
drive_into_limits (PeerMode mode, double seconds)
{
  Peer p;
  GstBus *bus;
  peer_start (&p, mode);
  GstHarness *h = faults_harness (mode == PEER_MUTE_UDP ? "udp" : "tcp", p.port,
      "pan-min=-5 pan-max=5 query-rate=10 reply-timeout=800 timeout=200 "
      "reconnect-max=200 update-rate=50", &bus);
  gst_harness_play (h);
  gint64 end = g_get_monotonic_time () + (gint64) (seconds * 1e6);
  guint i = 0;
  while (g_get_monotonic_time () < end) {
    double r = (i / 50) % 3 == 2 ? -30.0 : 30.0;
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (i, CS_PTCMD_VEL, 0, 0, r,
                0)), GST_FLOW_OK);
    i++;
    g_usleep (20000);
  }
  guint downs = count_named (bus, "pantiltsink-link-down");
  gst_harness_teardown (h);
  drop_bus (bus);
  peer_stop (&p);
  g_print ("peer mode %d: %u frames (%u set-pan, %u drive), %u connections, integrated "
      "commanded pan in [%.3f, %.3f] (limits -5..5), %u link-down\n", mode, p.n_frames,
      p.n_goto, p.n_move, p.n_conns, p.pan_lo, p.pan_hi, downs);
  fail_unless (p.n_goto > 10, "the head got no positions: test not exercised");
  fail_unless (p.pan_hi > 4.0, "the velocity never acted (pan ≤ %.3f)", p.pan_hi);
  fail_unless (p.pan_lo >= -5.0 - 0.01 && p.pan_hi <= 5.0 + 0.01,
      "commanded pan left the limits: [%.3f, %.3f]", p.pan_lo, p.pan_hi);
  fail_unless_equals_int (p.n_move, 0);
  return downs;
}

GST_START_TEST (test_limits_silent_tcp)
{
  /* never answers: limits hold, and the unanswered queries are a link fault */
  fail_unless (drive_into_limits (PEER_SILENT, 2.5) >= 1);
}

GST_END_TEST;

GST_START_TEST (test_limits_garbage_replies)
{
  fail_unless (drive_into_limits (PEER_GARBAGE, 2.5) >= 1);
}

GST_END_TEST;

GST_START_TEST (test_limits_mute_udp)
{
  fail_unless (drive_into_limits (PEER_MUTE_UDP, 2.5) >= 1);
}

GST_END_TEST;

GST_START_TEST (test_limits_reconnecting_link)
{
  fail_unless (drive_into_limits (PEER_RECONNECT, 2.5) >= 1);
}

GST_END_TEST;

/* Item 4: the head stops reading for 2 s while setpoints stream at 200 Hz. */
GST_START_TEST (test_head_stops_reading)
{
  Peer p;
  GstBus *bus;
  peer_start (&p, PEER_STALL);
  p.stall_from = 0.5;
  p.stall_to = 2.5;
  GstHarness *h = faults_harness ("tcp", p.port, "pan-min=-90 pan-max=90 query-rate=0 "
      "update-rate=200 max-pan-rate=200 head-max-rate=200 timeout=5000", &bus);
  gst_harness_play (h);
  guint i = 0;
  double target = 0.0;
  while (mono_s () - p.t0 < 3.2) {
    target = -80.0 + (i % 1600) * 0.1;
    fail_unless_equals_int (gst_harness_push (h, cmd_buffer (i, CS_PTCMD_ABS, target, 0,
                0, 0)), GST_FLOW_OK);
    i++;
    g_usleep (2000);
  }
  double want = target;
  /* The latest setpoint arrives once TCP sees the window open again (its zero-window
   * probe, up to a few seconds after a long stall). */
  double last = NAN;
  gint64 until = g_get_monotonic_time () + 4 * G_USEC_PER_SEC;
  do {
    g_usleep (50000);
    g_mutex_lock (&p.lock);
    last = p.last_goto;
    g_mutex_unlock (&p.lock);
  } while (fabs (last - want) >= 0.05 && g_get_monotonic_time () < until);
  double waited = 4.0 - (until - g_get_monotonic_time ()) * 1e-6;
  guint stale_msgs = count_named (bus, "pantiltsink-stale");
  guint64 stale = stat_u64 (h->element, "stale");
  g_mutex_lock (&p.lock);
  gsize burst = p.burst;
  g_mutex_unlock (&p.lock);
  g_print ("head stopped reading 2 s: %" G_GUINT64_FORMAT " stale setpoints dropped, "
      "%u stale message(s), %zu bytes waiting when it read again, last set-pan %.2f "
      "(latest command %.2f) %.2f s after the last command\n", stale, stale_msgs, burst,
      last, want, waited);
  gst_harness_teardown (h);
  drop_bus (bus);
  peer_stop (&p);
  fail_unless (stale > 100, "only %" G_GUINT64_FORMAT " setpoints dropped", stale);
  fail_unless_equals_int (stale_msgs, 1);
  /* The backlog is the peer's own receive buffer and at most 128 bytes more, not 2 s
   * of 200-Hz setpoints (~5.6 kB; unbounded before). */
  fail_unless (burst > 0 && burst < 4096, "%zu bytes of backlog", burst);
  fail_unless (fabs (last - want) < 0.05, "head at %.2f, latest %.2f", last, want);
}

GST_END_TEST;

/* Item 10: a head that comes up 400 ms after the sink started (a simulator beside
 * the pipeline) is connected without a warning or a link-down. */
GST_START_TEST (test_head_starts_late)
{
  int fd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = {.sin_family = AF_INET,.sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  fail_unless (bind (fd, (struct sockaddr *) &a, sizeof a) == 0);
  socklen_t l = sizeof a;
  getsockname (fd, (struct sockaddr *) &a, &l);
  int port = ntohs (a.sin_port);
  close (fd);
  GstBus *bus;
  GstHarness *h = faults_harness ("tcp", port, "query-rate=10", &bus);
  gst_harness_play (h);
  g_usleep (400000);
  Peer p;
  peer_start_on (&p, PEER_SILENT, port);
  gint64 end = g_get_monotonic_time () + G_USEC_PER_SEC;
  while (g_atomic_int_get ((gint *) & p.n_conns) == 0 && g_get_monotonic_time () < end)
    g_usleep (20000);
  guint conns = g_atomic_int_get ((gint *) & p.n_conns);
  guint warnings = 0, downs = 0, ups = 0;
  GstMessage *m;
  while ((m = gst_bus_pop (bus))) {
    const GstStructure *st = gst_message_get_structure (m);
    warnings += GST_MESSAGE_TYPE (m) == GST_MESSAGE_WARNING;
    if (GST_MESSAGE_TYPE (m) == GST_MESSAGE_ELEMENT && st) {
      downs += gst_structure_has_name (st, "pantiltsink-link-down");
      ups += gst_structure_has_name (st, "pantiltsink-link-up");
    }
    gst_message_unref (m);
  }
  gst_harness_teardown (h);
  drop_bus (bus);
  peer_stop (&p);
  g_print ("head up 400 ms late: %u connection(s), %u warnings, %u link-down, %u link-up\n",
      conns, warnings, downs, ups);
  fail_unless (conns >= 1, "never connected");
  fail_unless_equals_int (warnings, 0);
  fail_unless_equals_int (downs, 0);
  fail_unless_equals_int (ups, 1);
}

GST_END_TEST;

static Suite *
faults_suite (void)
{
  Suite *s = suite_create ("pantiltsink-faults");
  TCase *tc = tcase_create ("faults");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_limits_silent_tcp);
  tcase_add_test (tc, test_limits_garbage_replies);
  tcase_add_test (tc, test_limits_mute_udp);
  tcase_add_test (tc, test_limits_reconnecting_link);
  tcase_add_test (tc, test_head_stops_reading);
  tcase_add_test (tc, test_head_starts_late);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (faults);
