/* Transports: configuration and serial error handling (libserialport cannot open a
 * pseudo-terminal, so the serial path is tested for its errors), and the whole path
 * client → link → loopback server → simulated head → reply over TCP and UDP. */
#define _GNU_SOURCE
#include <check.h>
#include <fcntl.h>
#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include "colorservo/link.h"
#include "colorservo/ptzserver.h"

static double
now_s (void)
{
  struct timespec ts;
  clock_gettime (CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static cs_link_config
cfg_for (const char *dev)
{
  cs_link_config c;
  cs_link_config_default (&c);
  c.device = dev;
  return c;
}

START_TEST (test_config_check)
{
  static const char *const bad[] = { "tcp://localhost", "tcp://:4000", "tcp://h:0",
    "tcp://h:70000", "udp://h:12x", "ftp://h:21", "", "tcp://[::1:5" };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    cs_link_config c = cfg_for (bad[i]);
    ck_assert_msg (cs_link_config_check (&c, NULL) == CS_ERR_ARG, "'%s' accepted", bad[i]);
    cs_link *l = (cs_link *) 1;
    char err[200];
    ck_assert_int_eq (cs_link_open (&c, &l, err, sizeof err), CS_ERR_ARG);
    ck_assert_ptr_null (l);
    ck_assert (strlen (err) > 0);
  }
  cs_link_kind k;
  cs_link_config c = cfg_for ("tcp://127.0.0.1:4000");
  ck_assert_int_eq (cs_link_config_check (&c, &k), CS_OK);
  ck_assert_int_eq (k, CS_LINK_TCP);
  c = cfg_for ("udp://[::1]:52381");
  ck_assert_int_eq (cs_link_config_check (&c, &k), CS_OK);
  ck_assert_int_eq (k, CS_LINK_UDP);
  c = cfg_for ("/dev/ttyUSB0");
  ck_assert_int_eq (cs_link_config_check (&c, &k), CS_OK);
  ck_assert_int_eq (k, CS_LINK_SERIAL);
  /* Serial settings: non-standard baud, 9 data bits, 3 stop bits, bad parity. */
  c.baud = 12345;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_ERR_ARG);
  c.baud = 0;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_ERR_ARG);
  c.baud = 115200;
  c.data_bits = 9;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_ERR_ARG);
  c.data_bits = 7;
  c.stop_bits = 3;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_ERR_ARG);
  c.stop_bits = 2;
  c.parity = (cs_link_parity) 7;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_ERR_ARG);
  c.parity = CS_PARITY_EVEN;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_OK);
  c = cfg_for ("tcp://127.0.0.1:4000");
  c.connect_timeout_ms = 0;
  ck_assert_int_eq (cs_link_config_check (&c, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_link_config_check (NULL, NULL), CS_ERR_ARG);
}
END_TEST

START_TEST (test_serial_missing_port)
{
  cs_link_config c = cfg_for ("/dev/ttyCSNOSUCHPORT7");
  cs_link *l = (cs_link *) 1;
  char err[256];
  cs_status st = cs_link_open (&c, &l, err, sizeof err);
#if HAVE_SERIAL
  ck_assert_int_eq (st, CS_ERR_IO);
  ck_assert_msg (strstr (err, "/dev/ttyCSNOSUCHPORT7") != NULL, "message '%s'", err);
#else
  ck_assert_int_eq (st, CS_ERR_UNSUPPORTED);
#endif
  ck_assert_ptr_null (l);
#if HAVE_SERIAL
  /* libserialport cannot open a pseudo-terminal: a clear error, not a hang or a crash. */
  int m = posix_openpt (O_RDWR | O_NOCTTY);
  if (m >= 0 && grantpt (m) == 0 && unlockpt (m) == 0) {
    char pts[128];
    snprintf (pts, sizeof pts, "%s", ptsname (m));
    c = cfg_for (pts);
    st = cs_link_open (&c, &l, err, sizeof err);
    ck_assert_int_eq (st, CS_ERR_IO);
    ck_assert_ptr_null (l);
    ck_assert_msg (strstr (err, pts) && strstr (err, "pseudo-terminal"), "message '%s'", err);
  }
  if (m >= 0)
    close (m);
#endif
  /* A path that is not a serial device at all is refused the same clear way. */
  c = cfg_for ("/etc/hostname");
  st = cs_link_open (&c, &l, err, sizeof err);
  ck_assert (st == CS_ERR_IO || st == CS_ERR_UNSUPPORTED);
  ck_assert_ptr_null (l);
  ck_assert (strlen (err) > 0);
}
END_TEST

static int
free_port (int type)
{
  int fd = socket (AF_INET, type, 0);
  struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  bind (fd, (struct sockaddr *) &a, sizeof a);
  socklen_t l = sizeof a;
  getsockname (fd, (struct sockaddr *) &a, &l);
  close (fd);
  return ntohs (a.sin_port);
}

START_TEST (test_tcp_refused)
{
  char dev[64];
  snprintf (dev, sizeof dev, "tcp://127.0.0.1:%d", free_port (SOCK_STREAM));
  cs_link_config c = cfg_for (dev);
  cs_link *l = NULL;
  char err[256];
  double t0 = now_s ();
  ck_assert_int_eq (cs_link_open (&c, &l, err, sizeof err), CS_ERR_IO);
  ck_assert (now_s () - t0 < 1.0);
  ck_assert_msg (strstr (err, "refused") != NULL, "message '%s'", err);
}
END_TEST

typedef struct {
  cs_head *head;
  cs_ptz_server *srv;
  cs_ptz_serve *sv;
} served;

static void
serve_up (served *s, cs_ptz_protocol p, cs_ptz_serve_transport t, int port)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  ck_assert_int_eq (cs_head_create (&hc, &s->head), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (p, &pc);
  ck_assert_int_eq (cs_ptz_server_create (&pc, s->head, &s->srv), CS_OK);
  cs_ptz_serve_config sc = { .transport = t, .port = port, .step_head = true };
  ck_assert_int_eq (cs_ptz_serve_create (&sc, s->srv, &s->sv), CS_OK);
  ck_assert_int_gt (cs_ptz_serve_port (s->sv), 0);
  ck_assert_int_eq (cs_ptz_serve_start (s->sv), CS_OK);
}

static void
serve_down (served *s)
{
  cs_ptz_serve_destroy (s->sv);
  cs_ptz_server_destroy (s->srv);
  cs_head_destroy (s->head);
}

/* Sends a request; for queries, reads until a new pose arrives (≤ 2 s). */
static bool
exchange (cs_link *l, cs_ptz_client *c, cs_ptz_request r)
{
  uint8_t b[CS_PTZ_MAX_ENCODED];
  uint32_t seq0;
  cs_ptz_client_feedback (c, NULL, &seq0);
  int n = cs_ptz_client_encode (c, &r, b, sizeof b);
  ck_assert_int_gt (n, 0);
  ck_assert_int_eq (cs_link_write (l, b, (size_t) n, 500, NULL), CS_OK);
  if (r.type != CS_PTZ_REQ_QUERY)
    return true;
  double t0 = now_s ();
  while (now_s () - t0 < 2.0) {
    uint8_t in[256];
    size_t got;
    cs_status st = cs_link_read (l, in, sizeof in, &got, 100);
    if (st == CS_OK)
      cs_ptz_client_feed (c, in, got);
    uint32_t seq;
    cs_ptz_client_feedback (c, NULL, &seq);
    if (seq != seq0)
      return true;
  }
  return false;
}

static void
full_path (cs_ptz_protocol p, cs_ptz_serve_transport t)
{
  served s;
  serve_up (&s, p, t, 0);
  char dev[64];
  snprintf (dev, sizeof dev, "%s://127.0.0.1:%d", t == CS_PTZ_SERVE_TCP ? "tcp" : "udp",
      cs_ptz_serve_port (s.sv));
  cs_link_config lc = cfg_for (dev);
  cs_link *l = NULL;
  char err[256];
  ck_assert_msg (cs_link_open (&lc, &l, err, sizeof err) == CS_OK, "open: %s", err);
  cs_ptz_config pc;
  cs_ptz_config_default (p, &pc);
  cs_ptz_client *c;
  ck_assert_int_eq (cs_ptz_client_create (&pc, &c), CS_OK);
  exchange (l, c, (cs_ptz_request) { .type = CS_PTZ_REQ_GOTO, .pan = 25.0, .tilt = -8.0 });
  /* The head reaches the commanded angles; the queried pose says so. */
  double t0 = now_s ();
  cs_ptz_feedback fb = { 0 };
  bool reached = false;
  while (now_s () - t0 < 4.0 && !reached) {
    ck_assert_msg (exchange (l, c, (cs_ptz_request) { .type = CS_PTZ_REQ_QUERY }),
        "%s: no reply", cs_ptz_protocol_name (p));
    cs_ptz_client_feedback (c, &fb, NULL);
    reached = fabs (fb.pan - 25.0) < 0.1 && fabs (fb.tilt + 8.0) < 0.1;
    usleep (50000);
  }
  ck_assert_msg (reached, "%s over %s: pose %.3f,%.3f", cs_ptz_protocol_name (p), dev,
      fb.pan, fb.tilt);
  cs_ptz_serve_lock (s.sv);
  cs_head_pose hp = cs_head_get_pose (s.head);
  cs_ptz_serve_unlock (s.sv);
  ck_assert (fabs (hp.pan - 25.0) < 0.1 && fabs (hp.tilt + 8.0) < 0.1);
  cs_ptz_client_destroy (c);
  cs_link_close (l);
  serve_down (&s);
}

START_TEST (test_full_path_tcp)
{
  full_path (CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP);
  full_path (CS_PTZ_FLIR_PTU, CS_PTZ_SERVE_TCP);
  full_path (CS_PTZ_VISCA, CS_PTZ_SERVE_TCP);
}
END_TEST

START_TEST (test_full_path_udp)
{
  full_path (CS_PTZ_VISCA_IP, CS_PTZ_SERVE_UDP);
  full_path (CS_PTZ_MAESTRO, CS_PTZ_SERVE_UDP);
}
END_TEST

static void *
interrupter (void *p)
{
  usleep (100000);
  cs_link_interrupt (p);
  return NULL;
}

START_TEST (test_timeouts_interrupt_reconnect)
{
  served s;
  serve_up (&s, CS_PTZ_PELCO_D, CS_PTZ_SERVE_TCP, 0);
  char dev[64];
  snprintf (dev, sizeof dev, "tcp://127.0.0.1:%d", cs_ptz_serve_port (s.sv));
  cs_link_config lc = cfg_for (dev);
  cs_link *l = NULL;
  ck_assert_int_eq (cs_link_open (&lc, &l, NULL, 0), CS_OK);
  /* Nothing to read: a bounded wait. */
  uint8_t b[64];
  size_t got;
  double t0 = now_s ();
  ck_assert_int_eq (cs_link_read (l, b, sizeof b, &got, 150), CS_ERR_TIMEOUT);
  double dt = now_s () - t0;
  ck_assert_msg (dt >= 0.14 && dt < 0.6, "read timeout took %.3f s", dt);
  ck_assert_uint_eq (got, 0);
  /* A long wait is cut short by an interrupt from another thread. */
  pthread_t th;
  pthread_create (&th, NULL, interrupter, l);
  t0 = now_s ();
  ck_assert_int_eq (cs_link_read (l, b, sizeof b, &got, 5000), CS_ERR_STATE);
  dt = now_s () - t0;
  pthread_join (th, NULL);
  ck_assert_msg (dt < 1.0, "interrupt took %.3f s", dt);
  /* While the flag is set, waits return at once; a write that needs no wait goes out. */
  ck_assert_int_eq (cs_link_read (l, b, sizeof b, &got, 1000), CS_ERR_STATE);
  b[0] = 0;
  ck_assert_int_eq (cs_link_write (l, b, 1, 100, NULL), CS_OK);
  cs_link_clear_interrupt (l);
  /* The server drops us: reads say the link is down; reopen restores it. */
  usleep (50000);
  cs_ptz_serve_drop_client (s.sv);
  t0 = now_s ();
  cs_status st;
  do
    st = cs_link_read (l, b, sizeof b, &got, 100);
  while (st == CS_ERR_TIMEOUT && now_s () - t0 < 2.0);
  ck_assert_int_eq (st, CS_ERR_LINK);
  ck_assert (strlen (cs_link_error (l)) > 0);
  ck_assert_int_eq (cs_link_reopen (l), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &pc);
  cs_ptz_client *c;
  cs_ptz_client_create (&pc, &c);
  ck_assert (exchange (l, c, (cs_ptz_request) { .type = CS_PTZ_REQ_QUERY }));
  ck_assert_uint_ge (cs_ptz_serve_n_connections (s.sv), 2);
  cs_ptz_client_destroy (c);
  cs_link_close (l);
  serve_down (&s);
}
END_TEST

START_TEST (test_stuck_peer_write_timeout)
{
  /* A peer that accepts and never reads: writes time out instead of blocking. */
  int lfd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  ck_assert_int_eq (bind (lfd, (struct sockaddr *) &a, sizeof a), 0);
  listen (lfd, 1);
  socklen_t al = sizeof a;
  getsockname (lfd, (struct sockaddr *) &a, &al);
  char dev[64];
  snprintf (dev, sizeof dev, "tcp://127.0.0.1:%d", ntohs (a.sin_port));
  cs_link_config lc = cfg_for (dev);
  cs_link *l = NULL;
  ck_assert_int_eq (cs_link_open (&lc, &l, NULL, 0), CS_OK);
  size_t big = 64u << 20;
  uint8_t *buf = calloc (1, big);
  size_t written = 0;
  double t0 = now_s ();
  cs_status st = cs_link_write (l, buf, big, 200, &written);
  double dt = now_s () - t0;
  ck_assert_int_eq (st, CS_ERR_TIMEOUT);
  ck_assert_msg (dt < 1.5, "write timeout took %.3f s", dt);
  ck_assert (written > 0 && written < big);
  /* What the peer did not take waits unsent: cs_link_pending says so. */
  size_t pending = 0;
  ck_assert_int_eq (cs_link_pending (l, &pending), CS_OK);
  ck_assert_msg (pending > 1024, "pending %zu", pending);
  /* A write blocked on that peer is cut short by an interrupt. */
  pthread_t th;
  pthread_create (&th, NULL, interrupter, l);
  t0 = now_s ();
  st = cs_link_write (l, buf, big, 5000, &written);
  dt = now_s () - t0;
  pthread_join (th, NULL);
  ck_assert_int_eq (st, CS_ERR_STATE);
  ck_assert_msg (dt < 1.0, "interrupted write took %.3f s", dt);
  free (buf);
  cs_link_close (l);
  /* A peer that reads: nothing waits. */
  close (accept (lfd, NULL, NULL));      /* the stuck connection */
  ck_assert_int_eq (cs_link_open (&lc, &l, NULL, 0), CS_OK);
  int afd = accept (lfd, NULL, NULL);
  ck_assert_int_ge (afd, 0);
  uint8_t small[64];
  memset (small, 0x5A, sizeof small);
  ck_assert_int_eq (cs_link_write (l, small, sizeof small, 200, NULL), CS_OK);
  uint8_t in[64];
  ck_assert_int_eq (recv (afd, in, sizeof in, MSG_WAITALL), (ssize_t) sizeof in);
  ck_assert_int_eq (in[0], 0x5A);
  ck_assert_int_eq (cs_link_pending (l, &pending), CS_OK);
  ck_assert_uint_eq (pending, 0);
  ck_assert_int_eq (cs_link_pending (NULL, &pending), CS_ERR_ARG);
  close (afd);
  cs_link_close (l);
  close (lfd);
}
END_TEST

/* Issue 15 item 10: one controller at a time, a second one refused and said. */
typedef struct {
  int n;
  char last[256];
} log_seen;

static void
log_catch (cs_log_level level, const char *msg, void *ud)
{
  log_seen *l = ud;
  if (level == CS_LOG_WARNING) {
    l->n++;
    snprintf (l->last, sizeof l->last, "%s", msg);
  }
}

static cs_link *
controller (int port, const char *scheme)
{
  char dev[64];
  snprintf (dev, sizeof dev, "%s://127.0.0.1:%d", scheme, port);
  cs_link_config lc = cfg_for (dev);
  cs_link *l = NULL;
  ck_assert_int_eq (cs_link_open (&lc, &l, NULL, 0), CS_OK);
  return l;
}

/* A query answered within timeout_s (a refused TCP controller sees its link closed). */
static bool
answered (cs_link *l, cs_ptz_client *c, double timeout_s)
{
  uint8_t b[CS_PTZ_MAX_ENCODED];
  uint32_t seq0;
  cs_ptz_client_feedback (c, NULL, &seq0);
  cs_ptz_request r = { .type = CS_PTZ_REQ_QUERY };
  int n = cs_ptz_client_encode (c, &r, b, sizeof b);
  if (cs_link_write (l, b, (size_t) n, 200, NULL) != CS_OK)
    return false;
  double t0 = now_s ();
  while (now_s () - t0 < timeout_s) {
    uint8_t in[256];
    size_t got;
    cs_status st = cs_link_read (l, in, sizeof in, &got, 50);
    if (st == CS_OK)
      cs_ptz_client_feed (c, in, got);
    else if (st != CS_ERR_TIMEOUT)
      return false;
    uint32_t seq;
    cs_ptz_client_feedback (c, NULL, &seq);
    if (seq != seq0)
      return true;
  }
  return false;
}

static void
second_controller (cs_ptz_serve_transport t, const char *scheme)
{
  served s;
  cs_head_config hc;
  cs_head_config_default (&hc);
  ck_assert_int_eq (cs_head_create (&hc, &s.head), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &pc);
  ck_assert_int_eq (cs_ptz_server_create (&pc, s.head, &s.srv), CS_OK);
  cs_ptz_serve_config sc = { .transport = t, .port = 0, .step_head = true };
  ck_assert_int_eq (cs_ptz_serve_create (&sc, s.srv, &s.sv), CS_OK);
  log_seen seen = { 0 };
  cs_ptz_serve_set_log (s.sv, log_catch, &seen);
  ck_assert_int_eq (cs_ptz_serve_start (s.sv), CS_OK);
  int port = cs_ptz_serve_port (s.sv);
  cs_ptz_client *ca, *cb;
  cs_ptz_client_create (&pc, &ca);
  cs_ptz_client_create (&pc, &cb);
  /* A streams queries: the controller. */
  cs_link *a = controller (port, scheme);
  ck_assert (answered (a, ca, 1.0));
  ck_assert (answered (a, ca, 1.0));
  /* B is refused (twice: said once for UDP, counted each time); A keeps working. */
  cs_link *b = controller (port, scheme);
  ck_assert_msg (!answered (b, cb, 0.4), "second controller answered");
  if (t == CS_PTZ_SERVE_UDP)
    ck_assert (!answered (b, cb, 0.4));
  ck_assert (answered (a, ca, 1.0));
  ck_assert_uint_ge (cs_ptz_serve_n_refused (s.sv), 1);
  ck_assert_int_eq (seen.n, 1);
  ck_assert_msg (strstr (seen.last, "refused a second controller") &&
      strstr (seen.last, scheme), "log '%s'", seen.last);
  /* A goes quiet for the takeover time: B takes over. */
  usleep ((useconds_t) (CS_PTZ_SERVE_TAKEOVER_S * 1e6 + 200000));
  if (t == CS_PTZ_SERVE_TCP) {
    cs_link_close (b);
    b = controller (port, scheme);
  }
  ck_assert_msg (answered (b, cb, 1.0), "no takeover after A went quiet");
  cs_link_close (a);
  cs_link_close (b);
  cs_ptz_client_destroy (ca);
  cs_ptz_client_destroy (cb);
  serve_down (&s);
}

START_TEST (test_second_controller_refused)
{
  second_controller (CS_PTZ_SERVE_TCP, "tcp");
  second_controller (CS_PTZ_SERVE_UDP, "udp");
}
END_TEST

START_TEST (test_serve_errors)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  cs_head *h;
  cs_head_create (&hc, &h);
  cs_ptz_config pc;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &pc);
  cs_ptz_server *srv;
  cs_ptz_server_create (&pc, h, &srv);
  cs_ptz_serve_config sc = { .transport = CS_PTZ_SERVE_TCP, .port = 70000 };
  cs_ptz_serve *sv = (cs_ptz_serve *) 1;
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &sv), CS_ERR_ARG);
  ck_assert_ptr_null (sv);
  /* A port in use cannot be bound twice. */
  sc.port = 0;
  cs_ptz_serve *a = NULL, *b = NULL;
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &a), CS_OK);
  ck_assert_int_eq (cs_ptz_serve_step (a, 0), CS_OK);
  sc.port = cs_ptz_serve_port (a);
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &b), CS_ERR_IO);
  ck_assert_int_eq (cs_ptz_serve_start (a), CS_OK);
  ck_assert_int_eq (cs_ptz_serve_step (a, 0), CS_ERR_STATE);
  cs_ptz_serve_destroy (a);
  /* The port is free again at once (SO_REUSEADDR): a restarted server gets it back. */
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &b), CS_OK);
  cs_ptz_serve_destroy (b);
  cs_ptz_server_destroy (srv);
  cs_head_destroy (h);
}
END_TEST

/* A client that binds the head's own port on the wildcard address, as visca-over-ip
 * does for its inquiry socket: with the head on 127.0.0.2 its replies reach the client;
 * with both on 127.0.0.1 they come back to the head, which drops them silently. */
static int
udp_bound_any (int port)
{
  int fd = socket (AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ck_assert_int_ge (fd, 0);
  int one = 1;
  setsockopt (fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in a = { .sin_family = AF_INET, .sin_port = htons ((uint16_t) port),
    .sin_addr.s_addr = htonl (INADDR_ANY) };
  ck_assert_int_eq (bind (fd, (struct sockaddr *) &a, sizeof a), 0);
  struct timeval tv = { .tv_sec = 0, .tv_usec = 300000 };
  setsockopt (fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  return fd;
}

static ssize_t
inquire (int fd, const char *host, int port, uint8_t *rep, size_t cap)
{
  static const uint8_t inq[] = { 0x01, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x02,
    0x81, 0x09, 0x06, 0x12, 0xFF };
  struct sockaddr_in to = { .sin_family = AF_INET, .sin_port = htons ((uint16_t) port) };
  inet_pton (AF_INET, host, &to.sin_addr);
  ck_assert_int_eq (sendto (fd, inq, sizeof inq, 0, (struct sockaddr *) &to, sizeof to),
      (ssize_t) sizeof inq);
  return recv (fd, rep, cap, 0);
}

START_TEST (test_serve_host_shared_port)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  cs_head *h;
  ck_assert_int_eq (cs_head_create (&hc, &h), CS_OK);
  cs_ptz_config pc;
  cs_ptz_config_default (CS_PTZ_VISCA_IP, &pc);
  cs_ptz_server *srv;
  ck_assert_int_eq (cs_ptz_server_create (&pc, h, &srv), CS_OK);
  cs_ptz_serve_config sc = { .transport = CS_PTZ_SERVE_UDP, .host = "10.0.0.1" };
  cs_ptz_serve *sv = (cs_ptz_serve *) 1;
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &sv), CS_ERR_ARG);   /* not loopback */
  ck_assert_ptr_null (sv);
  sc.host = "127.0.0.x";
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &sv), CS_ERR_ARG);
  /* Head on 127.0.0.2: the reply reaches the client bound to *:port. */
  sc.host = "127.0.0.2";
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &sv), CS_OK);
  ck_assert_int_eq (cs_ptz_serve_start (sv), CS_OK);
  int port = cs_ptz_serve_port (sv);
  int fd = udp_bound_any (port);
  uint8_t rep[64];
  ssize_t n = inquire (fd, "127.0.0.2", port, rep, sizeof rep);
  ck_assert_int_eq (n, 19);
  ck_assert (rep[0] == 0x01 && rep[1] == 0x11 && rep[7] == 0x02 && rep[8] == 0x90 &&
      rep[9] == 0x50);
  close (fd);
  cs_ptz_serve_destroy (sv);
  /* Head on 127.0.0.1: the client sends from the head's own address; the request is
   * decoded but not answered (the answer would come back to the head). */
  sc.host = NULL;
  ck_assert_int_eq (cs_ptz_serve_create (&sc, srv, &sv), CS_OK);
  ck_assert_int_eq (cs_ptz_serve_start (sv), CS_OK);
  port = cs_ptz_serve_port (sv);
  fd = udp_bound_any (port);
  cs_ptz_server_stats st0, st1;
  cs_ptz_serve_lock (sv);
  cs_ptz_server_get_stats (srv, &st0);
  cs_ptz_serve_unlock (sv);
  n = inquire (fd, "127.0.0.1", port, rep, sizeof rep);
  ck_assert_int_lt (n, 0);                 /* the client never sees the reply */
  cs_ptz_serve_lock (sv);
  cs_ptz_server_get_stats (srv, &st1);
  cs_ptz_serve_unlock (sv);
  ck_assert_uint_eq (st1.n_queries, st0.n_queries + 1);
  ck_assert_uint_eq (st1.n_bad, st0.n_bad);
  close (fd);
  cs_ptz_serve_destroy (sv);
  cs_ptz_server_destroy (srv);
  cs_head_destroy (h);
}
END_TEST

/* ---- HTTP (ONVIF) ------------------------------------------------------------------ */

/* A loopback HTTP/1.0-style server: per connection it reads one request, checks it,
 * answers with `mode`'s reply and closes (as Python's http.server does). */
typedef struct {
  int lfd, port;
  int mode;              /* 0: 200 + echo of the body; 1: 404; 2: 500 + SOAP fault;
                            3: never answers; 4: 200 split in two writes, no length */
  int n_ok;              /* requests that were well-formed */
  char path[64];
} http_srv;

static void *
http_serve (void *arg)
{
  http_srv *h = arg;
  for (;;) {
    int fd = accept (h->lfd, NULL, NULL);
    if (fd < 0)
      return NULL;
    char req[4096];
    size_t n = 0;
    char *hdr_end = NULL;
    long clen = -1;
    for (;;) {
      ssize_t r = recv (fd, req + n, sizeof req - 1 - n, 0);
      if (r <= 0)
        break;
      n += (size_t) r;
      req[n] = '\0';
      if (!hdr_end && (hdr_end = strstr (req, "\r\n\r\n"))) {
        const char *cl = strcasestr (req, "Content-Length:");
        clen = cl ? strtol (cl + 15, NULL, 10) : -1;
      }
      if (hdr_end && clen >= 0 && (long) (n - (size_t) (hdr_end + 4 - req)) >= clen)
        break;
    }
    char line[128];
    snprintf (line, sizeof line, "POST %s HTTP/1.1\r\n", h->path);
    const char *body = hdr_end ? hdr_end + 4 : "";
    if (strncmp (req, line, strlen (line)) == 0 && strcasestr (req, "\r\nHost: 127.0.0.1:") &&
        strstr (req, "Content-Type: application/soap+xml") &&
        strstr (req, "Connection: close") && clen == (long) strlen (body))
      h->n_ok++;
    char out[8192];
    int k = 0;
    if (h->mode == 0)
      k = snprintf (out, sizeof out, "HTTP/1.0 200 OK\r\nContent-Type: application/soap+xml"
          "\r\nContent-Length: %zu\r\n\r\n%s", strlen (body), body);
    else if (h->mode == 1)
      k = snprintf (out, sizeof out, "HTTP/1.0 404 Not Found\r\nContent-Length: 9\r\n\r\n"
          "not found");
    else if (h->mode == 2)
      k = snprintf (out, sizeof out, "HTTP/1.0 500 Internal\r\ncontent-length: 50\r\n\r\n"
          "<s:Envelope><s:Body><s:Fault/></s:Body></s:Envelope>");
    if (h->mode == 3) {
      usleep (800 * 1000);
    } else if (h->mode == 4) {
      static const char a[] = "HTTP/1.0 200 OK\r\nServer: t\r\n\r\n<Envelope>";
      send (fd, a, sizeof a - 1, MSG_NOSIGNAL);
      usleep (30 * 1000);
      send (fd, "</Envelope>", 11, MSG_NOSIGNAL);
    } else {
      send (fd, out, (size_t) k, MSG_NOSIGNAL);
    }
    close (fd);
  }
}

static void
http_start (http_srv *h, pthread_t *th)
{
  h->lfd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  ck_assert_int_eq (bind (h->lfd, (struct sockaddr *) &a, sizeof a), 0);
  socklen_t l = sizeof a;
  getsockname (h->lfd, (struct sockaddr *) &a, &l);
  h->port = ntohs (a.sin_port);
  ck_assert_int_eq (listen (h->lfd, 8), 0);
  pthread_create (th, NULL, http_serve, h);
}

START_TEST (test_http_exchange)
{
  http_srv h = { .mode = 0 };
  snprintf (h.path, sizeof h.path, "/onvif/ptz_service");
  pthread_t th;
  http_start (&h, &th);
  char dev[128];
  snprintf (dev, sizeof dev, "http://127.0.0.1:%d/onvif/ptz_service", h.port);
  cs_link_config c = cfg_for (dev);
  cs_link_kind k;
  ck_assert_int_eq (cs_link_config_check (&c, &k), CS_OK);
  ck_assert_int_eq (k, CS_LINK_HTTP);
  cs_link *l = NULL;
  char err[256];
  ck_assert_int_eq (cs_link_open (&c, &l, err, sizeof err), CS_OK);
  ck_assert_int_eq (cs_link_get_kind (l), CS_LINK_HTTP);
  /* nothing queued: a read waits and times out */
  uint8_t in[64];
  size_t got = 7;
  ck_assert_int_eq (cs_link_read (l, in, sizeof in, &got, 10), CS_ERR_TIMEOUT);
  ck_assert_uint_eq (got, 0);
  /* two exchanges: each body comes back as its reply, read in small pieces */
  const char *b1 = "<s:Envelope>one</s:Envelope>", *b2 = "<s:Envelope>two</s:Envelope>";
  size_t w = 0;
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 500, &w), CS_OK);
  ck_assert_uint_eq (w, strlen (b1));
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b2, strlen (b2), 500, NULL), CS_OK);
  ck_assert_uint_eq (h.n_ok, 2);
  char all[128] = "";
  size_t an = 0;
  while (cs_link_read (l, in, 5, &got, 0) == CS_OK) {
    memcpy (all + an, in, got);
    an += got;
  }
  all[an] = '\0';
  ck_assert_str_eq (all, "<s:Envelope>one</s:Envelope><s:Envelope>two</s:Envelope>");
  size_t pend = 9;
  ck_assert_int_eq (cs_link_pending (l, &pend), CS_OK);
  ck_assert_uint_eq (pend, 0);
  /* an interrupt does not cut an exchange short; it ends the next wait */
  cs_link_interrupt (l);
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 500, NULL), CS_OK);
  cs_link_drain (l);
  ck_assert_int_eq (cs_link_read (l, in, sizeof in, &got, 100), CS_ERR_STATE);
  cs_link_clear_interrupt (l);
  /* a reply without Content-Length, split: complete when the server closes */
  h.mode = 4;
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 500, NULL), CS_OK);
  ck_assert_int_eq (cs_link_read (l, in, sizeof in, &got, 0), CS_OK);
  ck_assert_int_eq ((int) got, 21);
  ck_assert_int_eq (memcmp (in, "<Envelope></Envelope>", 21), 0);
  /* a fault with HTTP 500 is a reply (the codec reads the fault); 404 is an error */
  h.mode = 2;
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 500, NULL), CS_OK);
  ck_assert_int_eq (cs_link_read (l, in, sizeof in, &got, 0), CS_OK);
  ck_assert_uint_eq (got, 50);
  h.mode = 1;
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 500, NULL),
      CS_ERR_IO);
  ck_assert_msg (strstr (cs_link_error (l), "HTTP 404"), "%s", cs_link_error (l));
  /* a server that never answers: the write times out within its bound */
  h.mode = 3;
  double t0 = now_s ();
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 200, NULL),
      CS_ERR_TIMEOUT);
  ck_assert (now_s () - t0 < 0.6);
  /* the server gone: the exchange fails as a link fault, the link opens no more */
  shutdown (h.lfd, SHUT_RDWR);
  close (h.lfd);
  pthread_join (th, NULL);
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 200, NULL),
      CS_ERR_LINK);
  ck_assert_int_eq (cs_link_write (l, (const uint8_t *) b1, strlen (b1), 200, NULL),
      CS_ERR_LINK);
  ck_assert_int_ne (cs_link_reopen (l), CS_OK);
  cs_link_close (l);
  /* addresses: no port, a path with a space, an unknown scheme */
  static const char *const bad[] = { "http://h:0/onvif", "http://h:80/a b",
    "https://h:443/x", "http://:80/x", "http:///x" };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    cs_link_config b = cfg_for (bad[i]);
    ck_assert_msg (cs_link_config_check (&b, NULL) == CS_ERR_ARG, "'%s' accepted", bad[i]);
  }
  static const char *const good[] = { "http://[::1]:8080", "http://192.168.1.64/onvif",
    "http://[fe80::1]/onvif/ptz_service", "http://camera" };
  for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
    cs_link_config g = cfg_for (good[i]);
    ck_assert_msg (cs_link_config_check (&g, &k) == CS_OK && k == CS_LINK_HTTP,
        "'%s' refused", good[i]);
  }
}
END_TEST

static Suite *
link_suite (void)
{
  Suite *s = suite_create ("ptz-link");
  TCase *tc = tcase_create ("link");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_config_check);
  tcase_add_test (tc, test_serial_missing_port);
  tcase_add_test (tc, test_tcp_refused);
  tcase_add_test (tc, test_full_path_tcp);
  tcase_add_test (tc, test_full_path_udp);
  tcase_add_test (tc, test_timeouts_interrupt_reconnect);
  tcase_add_test (tc, test_stuck_peer_write_timeout);
  tcase_add_test (tc, test_serve_errors);
  tcase_add_test (tc, test_serve_host_shared_port);
  tcase_add_test (tc, test_second_controller_refused);
  tcase_add_test (tc, test_http_exchange);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (link_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
