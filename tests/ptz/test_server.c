/* The head-side server against the client, protocol by protocol, in memory: commands
 * in any chunking reach the simulated head, queries come back as the head's pose. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/ptzserver.h"

/* The protocols the simulated heads speak: all before CS_PTZ_ONVIF (whose server
 * side is a third-party camera's, tests/interop). */
#define N_SIMULATED CS_PTZ_ONVIF

typedef struct {
  cs_head *head;
  cs_ptz_server *srv;
  cs_ptz_client *cli;
  cs_ptz_config cfg;
} rig;

static void
rig_init (rig *r, cs_ptz_protocol p)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  ck_assert_int_eq (cs_head_create (&hc, &r->head), CS_OK);
  cs_ptz_config_default (p, &r->cfg);
  if (p == CS_PTZ_MAESTRO) {     /* a servo that covers the head's full range */
    r->cfg.maestro_pan.deg_min = -180;
    r->cfg.maestro_pan.deg_max = 180;
    r->cfg.maestro_pan.us_min = 500;
    r->cfg.maestro_pan.us_max = 2500;
  }
  ck_assert_int_eq (cs_ptz_server_create (&r->cfg, r->head, &r->srv), CS_OK);
  ck_assert_int_eq (cs_ptz_client_create (&r->cfg, &r->cli), CS_OK);
}

static void
rig_free (rig *r)
{
  cs_ptz_client_destroy (r->cli);
  cs_ptz_server_destroy (r->srv);
  cs_head_destroy (r->head);
}

/* Sends bytes to the server in random chunks; replies go to the client, also in chunks. */
static void
transfer (rig *r, const uint8_t *b, size_t n)
{
  size_t off = 0;
  while (off < n) {
    size_t k = 1 + (size_t) (rand () % 5);
    if (r->cfg.protocol == CS_PTZ_VISCA_IP)
      k = n;                               /* datagrams stay whole */
    if (k > n - off)
      k = n - off;
    uint8_t rep[256];
    size_t rl;
    ck_assert_int_eq (cs_ptz_server_feed (r->srv, b + off, k, rep, sizeof rep, &rl), CS_OK);
    for (size_t o = 0; o < rl;) {
      size_t m = 1 + (size_t) (rand () % 4);
      if (m > rl - o)
        m = rl - o;
      cs_ptz_client_feed (r->cli, rep + o, m);
      o += m;
    }
    off += k;
  }
}

static void
send_req (rig *r, cs_ptz_request req)
{
  uint8_t b[CS_PTZ_MAX_ENCODED];
  int n = cs_ptz_client_encode (r->cli, &req, b, sizeof b);
  ck_assert_msg (n > 0, "%s: encode %d", cs_ptz_protocol_name (r->cfg.protocol), n);
  transfer (r, b, (size_t) n);
}

static void
run (rig *r, double s)
{
  for (double t = 0; t < s; t += 0.05)
    cs_head_step (r->head, 0.05);
}

/* Resolution of each protocol's position replies, degrees. */
static double
resolution (cs_ptz_protocol p)
{
  switch (p) {
    case CS_PTZ_PELCO_D: case CS_PTZ_PELCO_P: return 0.01;
    case CS_PTZ_VISCA: case CS_PTZ_VISCA_IP: return 1.0 / 14.4;
    case CS_PTZ_FLIR_PTU: return 185.1428 / 3600.0;
    default: return 0.1;                   /* Maestro: quarter-µs over 2000 µs / 360° */
  }
}

START_TEST (test_goto_query_roundtrip)
{
  cs_ptz_protocol p = (cs_ptz_protocol) _i;
  srand (100 + _i);
  rig r;
  rig_init (&r, p);
  uint8_t b[CS_PTZ_MAX_ENCODED];
  int n = cs_ptz_client_encode_init (r.cli, b, sizeof b);
  if (n > 0)
    transfer (&r, b, (size_t) n);
  const double targets[][2] = { { 30.0, -12.5 }, { -100.25, 40.0 }, { 0.0, 0.0 },
    { 150.0, -55.0 } };
  uint32_t last_seq = 0;
  for (size_t k = 0; k < sizeof targets / sizeof targets[0]; k++) {
    send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_GOTO, .pan = targets[k][0],
          .tilt = targets[k][1] });
    run (&r, 3.0);
    send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_QUERY });
    cs_ptz_feedback fb;
    uint32_t seq;
    cs_ptz_client_feedback (r.cli, &fb, &seq);
    ck_assert_msg (seq == last_seq + 1, "%s: no pose after query %zu", cs_ptz_protocol_name (p), k);
    last_seq = seq;
    cs_head_pose hp = cs_head_get_pose (r.head);
    double tol = resolution (p) + 0.02;
    ck_assert_msg (fabs (hp.pan - targets[k][0]) < 0.05 && fabs (hp.tilt - targets[k][1]) < 0.05,
        "%s: head at %.3f,%.3f for %.3f,%.3f", cs_ptz_protocol_name (p), hp.pan, hp.tilt,
        targets[k][0], targets[k][1]);
    ck_assert_msg (fabs (fb.pan - hp.pan) < tol && fabs (fb.tilt - hp.tilt) < tol,
        "%s: reported %.4f,%.4f, head %.4f,%.4f", cs_ptz_protocol_name (p), fb.pan, fb.tilt,
        hp.pan, hp.tilt);
    ck_assert_uint_eq (fb.n_bad, 0);
    ck_assert_uint_eq (fb.n_errors, 0);
  }
  cs_ptz_server_stats st;
  cs_ptz_server_get_stats (r.srv, &st);
  ck_assert_uint_eq (st.n_bad, 0);
  ck_assert_uint_ge (st.n_queries, 4);
  rig_free (&r);
}
END_TEST

START_TEST (test_move_stop_home)
{
  cs_ptz_protocol p = (cs_ptz_protocol) _i;
  srand (200 + _i);
  rig r;
  rig_init (&r, p);
  /* Velocity 20 deg/s pan, −10 deg/s tilt for 1 s moves the head that way. */
  send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_MOVE, .pan_rate = 20.0, .tilt_rate = -10.0 });
  run (&r, 1.0);
  cs_head_pose hp = cs_head_get_pose (r.head);
  ck_assert_msg (hp.pan > 8.0 && hp.tilt < -4.0, "%s: move gave %.2f,%.2f",
      cs_ptz_protocol_name (p), hp.pan, hp.tilt);
  if (p != CS_PTZ_MAESTRO) {               /* rate codes: within a speed step */
    ck_assert_msg (fabs (hp.pan_rate - 20.0) < 3.0 && fabs (hp.tilt_rate + 10.0) < 3.0,
        "%s: rates %.2f,%.2f", cs_ptz_protocol_name (p), hp.pan_rate, hp.tilt_rate);
  }
  cs_head_pose before = cs_head_get_pose (r.head);
  send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_STOP, .pan = before.pan,
        .tilt = before.tilt });
  run (&r, 1.0);
  cs_head_pose a = cs_head_get_pose (r.head);
  run (&r, 0.5);
  cs_head_pose b2 = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (b2.pan - a.pan) < 0.05 && fabs (b2.tilt - a.tilt) < 0.05,
      "%s: still moving after stop", cs_ptz_protocol_name (p));
  send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_HOME });
  run (&r, 3.0);
  hp = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (hp.pan) < 0.05 && fabs (hp.tilt) < 0.05, "%s: home gave %.2f,%.2f",
      cs_ptz_protocol_name (p), hp.pan, hp.tilt);
  rig_free (&r);
}
END_TEST

START_TEST (test_relative)
{
  cs_ptz_protocol ps[] = { CS_PTZ_VISCA, CS_PTZ_FLIR_PTU };
  for (int i = 0; i < 2; i++) {
    rig r;
    rig_init (&r, ps[i]);
    send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_GOTO, .pan = 10.0, .tilt = 5.0 });
    run (&r, 2.0);
    send_req (&r, (cs_ptz_request) { .type = CS_PTZ_REQ_REL, .pan = -25.0, .tilt = 10.0 });
    run (&r, 2.0);
    cs_head_pose hp = cs_head_get_pose (r.head);
    ck_assert_msg (fabs (hp.pan + 15.0) < 0.1 && fabs (hp.tilt - 15.0) < 0.1,
        "%s: relative gave %.2f,%.2f", cs_ptz_protocol_name (ps[i]), hp.pan, hp.tilt);
    rig_free (&r);
  }
}
END_TEST

START_TEST (test_rejects)
{
  rig r;
  rig_init (&r, CS_PTZ_PELCO_D);
  uint8_t f[7], rep[64];
  size_t rl;
  /* Bad checksum and another address: the head does not move. */
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_PAN, 0x23, 0x28, f);
  f[6] ^= 0x01;
  cs_ptz_server_feed (r.srv, f, 7, rep, sizeof rep, &rl);
  cs_pelco_d_frame (2, 0, CS_PELCO_SET_PAN, 0x23, 0x28, f);
  cs_ptz_server_feed (r.srv, f, 7, rep, sizeof rep, &rl);
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_PAN, 0x8C, 0xA1, f);   /* 36001: out of range */
  cs_ptz_server_feed (r.srv, f, 7, rep, sizeof rep, &rl);
  run (&r, 1.0);
  cs_head_pose hp = cs_head_get_pose (r.head);
  ck_assert (fabs (hp.pan) < 1e-9);
  cs_ptz_server_stats st;
  cs_ptz_server_get_stats (r.srv, &st);
  ck_assert_uint_eq (st.n_commands, 0);
  ck_assert_uint_ge (st.n_bad, 2);
  /* A query to another address gets no reply; ours does, 7 bytes. */
  cs_pelco_d_frame (3, 0, CS_PELCO_QUERY_PAN, 0, 0, f);
  cs_ptz_server_feed (r.srv, f, 7, rep, sizeof rep, &rl);
  ck_assert_uint_eq (rl, 0);
  cs_pelco_d_frame (1, 0, CS_PELCO_QUERY_PAN, 0, 0, f);
  cs_ptz_server_feed (r.srv, f, 7, rep, sizeof rep, &rl);
  ck_assert_uint_eq (rl, 7);
  ck_assert (rep[3] == CS_PELCO_REPLY_PAN);
  /* Replies that do not fit stay pending. */
  cs_ptz_server_feed (r.srv, f, 7, rep, 3, &rl);
  ck_assert_uint_eq (rl, 3);
  cs_ptz_server_take_reply (r.srv, rep + 3, sizeof rep - 3, &rl);
  ck_assert_uint_eq (rl, 4);
  rig_free (&r);

  rig_init (&r, CS_PTZ_VISCA);
  static const uint8_t unknown[] = { 0x81, 0x01, 0x06, 0x7F, 0xFF };
  static const uint8_t speed0[] = { 0x81, 0x01, 0x06, 0x01, 0x00, 0x00, 0x01, 0x01, 0xFF };
  cs_ptz_server_feed (r.srv, unknown, sizeof unknown, rep, sizeof rep, &rl);
  ck_assert (rl == 4 && rep[0] == 0x90 && rep[1] == 0x60 && rep[2] == 0x02);
  cs_ptz_server_feed (r.srv, speed0, sizeof speed0, rep, sizeof rep, &rl);
  ck_assert (rl == 4 && rep[1] == 0x60);
  static const uint8_t home[] = { 0x81, 0x01, 0x06, 0x04, 0xFF };
  cs_ptz_server_feed (r.srv, home, sizeof home, rep, sizeof rep, &rl);
  static const uint8_t ackdone[] = { 0x90, 0x41, 0xFF, 0x90, 0x51, 0xFF };
  ck_assert (rl == 6 && memcmp (rep, ackdone, 6) == 0);
  rig_free (&r);

  rig_init (&r, CS_PTZ_FLIR_PTU);
  const char *in = "PP100 XQ5 PP12x tp\n";
  cs_ptz_server_feed (r.srv, (const uint8_t *) in, strlen (in), rep, sizeof rep - 1, &rl);
  rep[rl] = 0;
  ck_assert_str_eq ((char *) rep, "*\r\n! Illegal command\r\n! Illegal argument\r\n* 0\r\n");
  rig_free (&r);

  /* Bad arguments. */
  cs_ptz_server *s = (cs_ptz_server *) 1;
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &cfg);
  ck_assert_int_eq (cs_ptz_server_create (&cfg, NULL, &s), CS_ERR_ARG);
  ck_assert_ptr_null (s);
  /* ONVIF is not simulated */
  cs_head_config hc;
  cs_head_config_default (&hc);
  cs_head *h = NULL;
  ck_assert_int_eq (cs_head_create (&hc, &h), CS_OK);
  cs_ptz_config_default (CS_PTZ_ONVIF, &cfg);
  s = (cs_ptz_server *) 1;
  ck_assert_int_eq (cs_ptz_server_create (&cfg, h, &s), CS_ERR_UNSUPPORTED);
  ck_assert_ptr_null (s);
  cs_head_destroy (h);
}
END_TEST

/* ---- what real controllers send (bytes as sent by visca-over-ip, Pelco keyboards,
 * PTU terminals and Pololu's libraries); see the table in colorservo/ptz.h ---------- */

/* Feeds one packet/datagram, returns the reply bytes (reply_len in *rl). */
static const uint8_t *
feed1 (rig *r, const uint8_t *b, size_t n, size_t *rl)
{
  static uint8_t rep[512];
  ck_assert_int_eq (cs_ptz_server_feed (r->srv, b, n, rep, sizeof rep, rl), CS_OK);
  return rep;
}

#define EXPECT_REPLY(r, in, want) do { \
    size_t rl_; \
    const uint8_t *rep_ = feed1 ((r), (in), sizeof (in), &rl_); \
    ck_assert_msg (rl_ == sizeof (want) && memcmp (rep_, (want), sizeof (want)) == 0, \
        "%s:%d: reply of %zu bytes differs", __FILE__, __LINE__, rl_); \
  } while (0)

START_TEST (test_lenient_visca)
{
  rig r;
  rig_init (&r, CS_PTZ_VISCA);
  /* IF_Clear: socket-0 completion; broadcast IF_Clear and address set pass round. */
  static const uint8_t ifclear[] = { 0x81, 0x01, 0x00, 0x01, 0xFF };
  static const uint8_t ifclear_rep[] = { 0x90, 0x50, 0xFF };
  EXPECT_REPLY (&r, ifclear, ifclear_rep);
  static const uint8_t bifclear[] = { 0x88, 0x01, 0x00, 0x01, 0xFF };
  EXPECT_REPLY (&r, bifclear, bifclear);
  static const uint8_t addrset[] = { 0x88, 0x30, 0x01, 0xFF };
  static const uint8_t addrset_rep[] = { 0x88, 0x30, 0x02, 0xFF };
  EXPECT_REPLY (&r, addrset, addrset_rep);
  static const uint8_t ackdone[] = { 0x90, 0x41, 0xFF, 0x90, 0x51, 0xFF };
  /* Drive with the pan axis stopped at speed 0 (visca-over-ip pantilt(0, -2)):
   * tilt down at speed 2, pan still. */
  static const uint8_t drive0[] = { 0x81, 0x01, 0x06, 0x01, 0x00, 0x02, 0x03, 0x02, 0xFF };
  EXPECT_REPLY (&r, drive0, ackdone);
  run (&r, 1.0);
  cs_head_pose hp = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (hp.pan) < 1e-9 && fabs (hp.tilt_rate + 2 * 90.0 / 0x14) < 0.5,
      "drive 00 02 03 02: pan %.3f tilt rate %.3f", hp.pan, hp.tilt_rate);
  /* visca-over-ip's stop: speeds 0, both directions stop. */
  static const uint8_t stop0[] = { 0x81, 0x01, 0x06, 0x01, 0x00, 0x00, 0x03, 0x03, 0xFF };
  EXPECT_REPLY (&r, stop0, ackdone);
  run (&r, 1.0);
  hp = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (hp.tilt_rate) < 0.05 && fabs (hp.pan_rate) < 0.05, "after stop: %.4f %.4f",
      hp.pan_rate, hp.tilt_rate);
  /* The vector: pan speed 0x0A with tilt 0 stopped. */
  static const uint8_t pan0a[] = { 0x81, 0x01, 0x06, 0x01, 0x0A, 0x00, 0x02, 0x03, 0xFF };
  EXPECT_REPLY (&r, pan0a, ackdone);
  run (&r, 0.5);
  hp = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (hp.pan_rate - 10 * 100.0 / 0x18) < 0.5 && fabs (hp.tilt_rate) < 1e-6,
      "drive 0A 00 02 03: rates %.3f %.3f", hp.pan_rate, hp.tilt_rate);
  /* Tilt speed 0x18 (pan's top, sent for both axes by some clients): clamped to 0x14. */
  static const uint8_t t18[] = { 0x81, 0x01, 0x06, 0x01, 0x01, 0x18, 0x03, 0x01, 0xFF };
  EXPECT_REPLY (&r, t18, ackdone);
  run (&r, 0.5);
  hp = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (hp.tilt_rate - 90.0) < 0.5, "tilt speed 0x18: %.3f", hp.tilt_rate);
  /* Still strict: speed 0 with a moving direction, speed 0x19, direction 04. */
  static const uint8_t bad1[] = { 0x81, 0x01, 0x06, 0x01, 0x00, 0x01, 0x02, 0x03, 0xFF };
  static const uint8_t bad2[] = { 0x81, 0x01, 0x06, 0x01, 0x19, 0x01, 0x02, 0x03, 0xFF };
  static const uint8_t bad3[] = { 0x81, 0x01, 0x06, 0x01, 0x01, 0x01, 0x04, 0x03, 0xFF };
  static const uint8_t syntax[] = { 0x90, 0x60, 0x02, 0xFF };
  EXPECT_REPLY (&r, bad1, syntax);
  EXPECT_REPLY (&r, bad2, syntax);
  EXPECT_REPLY (&r, bad3, syntax);
  /* Absolute move at speeds 00 00: the slowest speed, 1. */
  static const uint8_t abs0[] = { 0x81, 0x01, 0x06, 0x02, 0x00, 0x00, 0x00, 0x01, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0xFF };
  EXPECT_REPLY (&r, abs0, ackdone);
  /* Presets: memory set here, home, recall comes back. */
  run (&r, 10.0);
  cs_head_pose at = cs_head_get_pose (r.head);
  ck_assert_msg (fabs (at.pan - 256 / 14.4) < 0.05, "abs at speed 0: pan %.3f", at.pan);
  static const uint8_t mset[] = { 0x81, 0x01, 0x04, 0x3F, 0x01, 0x07, 0xFF };
  static const uint8_t mrecall[] = { 0x81, 0x01, 0x04, 0x3F, 0x02, 0x07, 0xFF };
  static const uint8_t home[] = { 0x81, 0x01, 0x06, 0x04, 0xFF };
  EXPECT_REPLY (&r, mset, ackdone);
  EXPECT_REPLY (&r, home, ackdone);
  run (&r, 3.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 0.05);
  EXPECT_REPLY (&r, mrecall, ackdone);
  run (&r, 3.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan - at.pan) < 0.05);
  /* Power on/off: acknowledged, the head stays on; power inquiry says on. */
  static const uint8_t pwr[] = { 0x81, 0x01, 0x04, 0x00, 0x02, 0xFF };
  EXPECT_REPLY (&r, pwr, ackdone);
  static const uint8_t pwrq[] = { 0x81, 0x09, 0x04, 0x00, 0xFF };
  static const uint8_t pwrq_rep[] = { 0x90, 0x50, 0x02, 0xFF };
  EXPECT_REPLY (&r, pwrq, pwrq_rep);
  static const uint8_t zoomq[] = { 0x81, 0x09, 0x04, 0x47, 0xFF };
  static const uint8_t zoomq_rep[] = { 0x90, 0x50, 0x00, 0x00, 0x00, 0x00, 0xFF };
  EXPECT_REPLY (&r, zoomq, zoomq_rep);
  static const uint8_t maxq[] = { 0x81, 0x09, 0x06, 0x11, 0xFF };
  static const uint8_t maxq_rep[] = { 0x90, 0x50, 0x18, 0x14, 0xFF };
  EXPECT_REPLY (&r, maxq, maxq_rep);
  /* A lens command: not executable (no lens), not a syntax error. */
  static const uint8_t zoom[] = { 0x81, 0x01, 0x04, 0x07, 0x23, 0xFF };
  static const uint8_t notexec[] = { 0x90, 0x61, 0x41, 0xFF };
  EXPECT_REPLY (&r, zoom, notexec);
  /* Cancel of socket 1: nothing pending, "no socket". */
  static const uint8_t cancel[] = { 0x81, 0x21, 0xFF };
  static const uint8_t cancel_rep[] = { 0x90, 0x61, 0x05, 0xFF };
  EXPECT_REPLY (&r, cancel, cancel_rep);
  /* Another camera's packet: silence. */
  static const uint8_t other[] = { 0x82, 0x09, 0x06, 0x12, 0xFF };
  size_t rl;
  feed1 (&r, other, sizeof other, &rl);
  ck_assert_uint_eq (rl, 0);
  rig_free (&r);
}
END_TEST

START_TEST (test_lenient_visca_ip)
{
  rig r;
  rig_init (&r, CS_PTZ_VISCA_IP);
  /* visca-over-ip's start-up: reset (sequence 1), then IF_Clear under 0x0100. */
  static const uint8_t reset[] = { 0x02, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x01 };
  static const uint8_t reset_rep[] = { 0x02, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x01 };
  EXPECT_REPLY (&r, reset, reset_rep);
  static const uint8_t ifclear[] = { 0x01, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x02,
    0x81, 0x01, 0x00, 0x01, 0xFF };
  static const uint8_t ifclear_rep[] = { 0x01, 0x11, 0x00, 0x03, 0x00, 0x00, 0x00, 0x02,
    0x90, 0x50, 0xFF };
  EXPECT_REPLY (&r, ifclear, ifclear_rep);
  /* The position inquiry under either payload type, answered under 0x0111 with the
   * request's sequence number. */
  static const uint8_t inq100[] = { 0x01, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x03,
    0x81, 0x09, 0x06, 0x12, 0xFF };
  static const uint8_t inq110[] = { 0x01, 0x10, 0x00, 0x05, 0x00, 0x00, 0x00, 0x04,
    0x81, 0x09, 0x06, 0x12, 0xFF };
  static const uint8_t inq_rep3[] = { 0x01, 0x11, 0x00, 0x0B, 0x00, 0x00, 0x00, 0x03,
    0x90, 0x50, 0, 0, 0, 0, 0, 0, 0, 0, 0xFF };
  static const uint8_t inq_rep4[] = { 0x01, 0x11, 0x00, 0x0B, 0x00, 0x00, 0x00, 0x04,
    0x90, 0x50, 0, 0, 0, 0, 0, 0, 0, 0, 0xFF };
  EXPECT_REPLY (&r, inq100, inq_rep3);
  EXPECT_REPLY (&r, inq110, inq_rep4);
  /* The drive and stop vectors: ACK then completion, socket 1, same sequence. */
  static const uint8_t drive[] = { 0x01, 0x00, 0x00, 0x09, 0x00, 0x00, 0x00, 0x05,
    0x81, 0x01, 0x06, 0x01, 0x0A, 0x00, 0x02, 0x03, 0xFF };
  static const uint8_t stop[] = { 0x01, 0x00, 0x00, 0x09, 0x00, 0x00, 0x00, 0x06,
    0x81, 0x01, 0x06, 0x01, 0x00, 0x00, 0x03, 0x03, 0xFF };
  static const uint8_t ackdone5[] = { 0x01, 0x11, 0x00, 0x03, 0x00, 0x00, 0x00, 0x05,
    0x90, 0x41, 0xFF, 0x01, 0x11, 0x00, 0x03, 0x00, 0x00, 0x00, 0x05, 0x90, 0x51, 0xFF };
  static const uint8_t ackdone6[] = { 0x01, 0x11, 0x00, 0x03, 0x00, 0x00, 0x00, 0x06,
    0x90, 0x41, 0xFF, 0x01, 0x11, 0x00, 0x03, 0x00, 0x00, 0x00, 0x06, 0x90, 0x51, 0xFF };
  EXPECT_REPLY (&r, drive, ackdone5);
  run (&r, 0.5);
  ck_assert (cs_head_get_pose (r.head).pan > 1.0);
  EXPECT_REPLY (&r, stop, ackdone6);
  /* A bare VISCA packet in a datagram: answered bare. */
  static const uint8_t bare[] = { 0x81, 0x09, 0x06, 0x11, 0xFF };
  static const uint8_t bare_rep[] = { 0x90, 0x50, 0x18, 0x14, 0xFF };
  EXPECT_REPLY (&r, bare, bare_rep);
  /* An unknown payload type: control reply "abnormality in message". */
  static const uint8_t unk[] = { 0x01, 0x20, 0x00, 0x02, 0x00, 0x00, 0x00, 0x07, 0x01, 0x02 };
  static const uint8_t unk_rep[] = { 0x02, 0x01, 0x00, 0x02, 0x00, 0x00, 0x00, 0x07, 0x0F, 0x02 };
  EXPECT_REPLY (&r, unk, unk_rep);
  /* A camera's own reply looped back (type 0x0111): dropped, no answer. */
  size_t rl;
  feed1 (&r, inq_rep3, sizeof inq_rep3, &rl);
  ck_assert_uint_eq (rl, 0);
  rig_free (&r);
}
END_TEST

START_TEST (test_lenient_pelco)
{
  rig r;
  rig_init (&r, CS_PTZ_PELCO_D);
  uint8_t f[7];
  size_t rl;
  /* Broadcast (address 0xFF) pans right; its position query is not answered. */
  cs_pelco_d_frame (0xFF, 0, CS_PELCO_RIGHT, 0x20, 0, f);
  feed1 (&r, f, 7, &rl);
  ck_assert_uint_eq (rl, 0);
  run (&r, 0.5);
  ck_assert (cs_head_get_pose (r.head).pan > 5.0);
  cs_pelco_d_frame (0xFF, 0, CS_PELCO_QUERY_PAN, 0, 0, f);
  feed1 (&r, f, 7, &rl);
  ck_assert_uint_eq (rl, 0);
  cs_pelco_d_frame (0xFF, 0, 0, 0, 0, f);          /* broadcast stop */
  feed1 (&r, f, 7, &rl);
  run (&r, 1.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan_rate) < 0.05);
  /* Presets: set 5 here, home, go to 5; clear 5, go to 5 does nothing. */
  cs_head_pose at = cs_head_get_pose (r.head);
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_PRESET, 0, 5, f);
  feed1 (&r, f, 7, &rl);
  ck_assert_uint_eq (rl, 0);
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_PAN, 0, 0, f);
  feed1 (&r, f, 7, &rl);
  run (&r, 3.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 0.05);
  cs_pelco_d_frame (1, 0, CS_PELCO_GO_PRESET, 0, 5, f);
  feed1 (&r, f, 7, &rl);
  run (&r, 3.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan - at.pan) < 0.05);
  cs_pelco_d_frame (1, 0, CS_PELCO_CLEAR_PRESET, 0, 5, f);
  feed1 (&r, f, 7, &rl);
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_PAN, 0, 0, f);
  feed1 (&r, f, 7, &rl);
  cs_pelco_d_frame (1, 0, CS_PELCO_GO_PRESET, 0, 5, f);
  feed1 (&r, f, 7, &rl);
  run (&r, 3.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 0.05);
  /* Auxiliary on/off, zoom-speed and remote-reset extended commands: no reply, no
   * motion, not counted as bad. */
  cs_ptz_server_stats st0, st1;
  cs_ptz_server_get_stats (r.srv, &st0);
  const uint8_t ext[][2] = { { CS_PELCO_SET_AUX, 1 }, { CS_PELCO_CLEAR_AUX, 1 },
    { 0x25, 2 }, { 0x0F, 0 } };
  for (size_t k = 0; k < 4; k++) {
    cs_pelco_d_frame (1, 0, ext[k][0], 0, ext[k][1], f);
    feed1 (&r, f, 7, &rl);
    ck_assert_uint_eq (rl, 0);
  }
  /* Zoom tele alone: pan-tilt stop (a standard frame states every motion). */
  cs_pelco_d_frame (1, 0, 0x20, 0, 0, f);
  feed1 (&r, f, 7, &rl);
  cs_ptz_server_get_stats (r.srv, &st1);
  ck_assert_uint_eq (st1.n_bad, st0.n_bad);
  ck_assert_uint_eq (st1.n_commands, st0.n_commands + 1);
  run (&r, 1.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 0.05);
  /* 36000 (360.00°, pyptzcontroller's tilt 0) is a full turn: 0°. */
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_TILT, 0x03, 0xE8, f);      /* 10.00 */
  feed1 (&r, f, 7, &rl);
  run (&r, 2.0);
  ck_assert (fabs (cs_head_get_pose (r.head).tilt - 10.0) < 0.05);
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_TILT, 0x8C, 0xA0, f);
  feed1 (&r, f, 7, &rl);
  run (&r, 2.0);
  ck_assert (fabs (cs_head_get_pose (r.head).tilt) < 0.05);
  /* Left and right at once: no pan. */
  cs_pelco_d_frame (1, 0, CS_PELCO_LEFT | CS_PELCO_RIGHT, 0x3F, 0, f);
  feed1 (&r, f, 7, &rl);
  run (&r, 0.5);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 0.05);
  rig_free (&r);

  /* Pelco-P: presets the same way. */
  rig_init (&r, CS_PTZ_PELCO_P);
  uint8_t g[8];
  cs_pelco_p_frame (1, 0, CS_PELCO_SET_PAN, 0x07, 0xD0, g);      /* 20.00° */
  feed1 (&r, g, 8, &rl);
  run (&r, 3.0);
  cs_pelco_p_frame (1, 0, CS_PELCO_SET_PRESET, 0, 9, g);
  feed1 (&r, g, 8, &rl);
  cs_pelco_p_frame (1, 0, CS_PELCO_SET_PAN, 0, 0, g);
  feed1 (&r, g, 8, &rl);
  run (&r, 3.0);
  cs_pelco_p_frame (1, 0, CS_PELCO_GO_PRESET, 0, 9, g);
  feed1 (&r, g, 8, &rl);
  ck_assert_uint_eq (rl, 0);
  run (&r, 3.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan - 20.0) < 0.05);
  rig_free (&r);
}
END_TEST

static void
expect_text (rig *r, const char *in, const char *want)
{
  size_t rl;
  const uint8_t *rep = feed1 (r, (const uint8_t *) in, strlen (in), &rl);
  ck_assert_msg (rl == strlen (want) && memcmp (rep, want, rl) == 0,
      "'%s' gave '%.*s', want '%s'", in, (int) rl, (const char *) rep, want);
}

START_TEST (test_lenient_flir)
{
  rig r;
  rig_init (&r, CS_PTZ_FLIR_PTU);
  /* Limits: ±170° at 185.1428"/count = ±3306 counts, tilt ±60° = ±1167. */
  expect_text (&r, "PN PX TN TX ", "* -3306\r\n* 3306\r\n* -1167\r\n* 1167\r\n");
  /* Beyond them: "!" with the limit, no motion. */
  expect_text (&r, "PP4000 TP-2000 ",
      "! Maximum allowable Pan position is 3306\r\n"
      "! Minimum allowable Tilt position is -1167\r\n");
  expect_text (&r, "PO3400 ", "! Maximum allowable Pan position is 3306\r\n");
  run (&r, 1.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 1e-9);
  /* At the limit: accepted (the half count beyond 170° is clamped). */
  expect_text (&r, "PP3306 ", "*\r\n");
  run (&r, 5.0);
  /* Echo on: each reply follows its command on the line; verbose queries in words. */
  expect_text (&r, "EE ", "*\r\n");
  expect_text (&r, "pp ", "PP * 3306\r\n");
  expect_text (&r, "FV ", "FV *\r\n");
  expect_text (&r, "PP\n", "PP * Current Pan position is 3306\r\n");
  expect_text (&r, "XZ ", "XZ ! Illegal command\r\n");
  expect_text (&r, "ED FT ", "ED *\r\n*\r\n");
  expect_text (&r, "E ", "* Echoing disabled\r\n");
  /* Await / immediate / slaved modes and the version: acknowledged. */
  expect_text (&r, "I S A V ", "*\r\n*\r\n*\r\n* colorservo simulated pan-tilt unit\r\n");
  rig_free (&r);
}
END_TEST

START_TEST (test_lenient_maestro)
{
  rig r;
  rig_init (&r, CS_PTZ_MAESTRO);   /* pan channel 0: 500..2500 µs ↔ −180..180° */
  size_t rl;
  /* Pololu protocol, device 12: set target 2000 µs (8000 qus) on channel 0 → 90°. */
  static const uint8_t pololu[] = { 0xAA, 0x0C, 0x04, 0x00, 0x40, 0x3E };
  feed1 (&r, pololu, sizeof pololu, &rl);
  run (&r, 4.0);
  ck_assert_msg (fabs (cs_head_get_pose (r.head).pan - 90.0) < 0.1, "pololu target: %.3f",
      cs_head_get_pose (r.head).pan);
  /* Another device number: ignored, and the stream stays in step. */
  static const uint8_t other[] = { 0xAA, 0x0D, 0x04, 0x00, 0x70, 0x2E, 0x90, 0x00 };
  const uint8_t *rep = feed1 (&r, other, sizeof other, &rl);
  ck_assert_uint_eq (rl, 2);
  ck_assert_uint_eq (rep[0] | (rep[1] << 8), 8000);
  /* Pololu-protocol get position is answered like the compact one. */
  static const uint8_t pget[] = { 0xAA, 0x0C, 0x10, 0x00 };
  rep = feed1 (&r, pget, sizeof pget, &rl);
  ck_assert (rl == 2 && (rep[0] | (rep[1] << 8)) == 8000);
  /* Set multiple targets: channels 0 and 1 to 1500 µs (6000 qus) → 0°. */
  static const uint8_t multi[] = { 0x9F, 0x02, 0x00, 0x70, 0x2E, 0x70, 0x2E };
  feed1 (&r, multi, sizeof multi, &rl);
  run (&r, 4.0);
  ck_assert (fabs (cs_head_get_pose (r.head).pan) < 0.1);
  /* Target 0 ("off") while moving: the axis holds where it is, not at an end. */
  static const uint8_t go[] = { 0x84, 0x00, 0x40, 0x3E };
  static const uint8_t off[] = { 0x84, 0x00, 0x00, 0x00 };
  feed1 (&r, go, sizeof go, &rl);
  run (&r, 0.3);
  feed1 (&r, off, sizeof off, &rl);
  double held = cs_head_get_pose (r.head).pan;
  run (&r, 3.0);
  cs_head_pose hp = cs_head_get_pose (r.head);
  ck_assert_msg (hp.pan > 1.0 && hp.pan < 89.0 && fabs (hp.pan - held) < 10.0,
      "off at %.2f, now %.2f", held, hp.pan);
  rig_free (&r);
}
END_TEST

/* Random bytes: no crash, the head stays within its limits, replies stay bounded. */
START_TEST (test_server_fuzz)
{
  srand (4242);
  for (int p = 0; p < N_SIMULATED; p++) {
    rig r;
    rig_init (&r, (cs_ptz_protocol) p);
    const cs_head_config *hc = cs_head_get_config (r.head);
    for (int k = 0; k < 3000; k++) {
      uint8_t buf[40], rep[512];
      size_t n = (size_t) (rand () % (int) sizeof buf), rl;
      for (size_t i = 0; i < n; i++)
        buf[i] = (uint8_t) rand ();
      ck_assert_int_eq (cs_ptz_server_feed (r.srv, buf, n, rep, sizeof rep, &rl), CS_OK);
      ck_assert_uint_le (rl, sizeof rep);
      if (k % 20 == 0)
        cs_head_step (r.head, 0.02);
    }
    cs_head_pose hp = cs_head_get_pose (r.head);
    ck_assert (hp.pan >= hc->pan.min_angle && hp.pan <= hc->pan.max_angle);
    ck_assert (hp.tilt >= hc->tilt.min_angle && hp.tilt <= hc->tilt.max_angle);
    rig_free (&r);
  }
}
END_TEST

static Suite *
server_suite (void)
{
  Suite *s = suite_create ("ptz-server");
  TCase *tc = tcase_create ("server");
  tcase_add_loop_test (tc, test_goto_query_roundtrip, 0, N_SIMULATED);
  tcase_add_loop_test (tc, test_move_stop_home, 0, N_SIMULATED);
  tcase_add_test (tc, test_relative);
  tcase_add_test (tc, test_rejects);
  tcase_add_test (tc, test_server_fuzz);
  tcase_add_test (tc, test_lenient_visca);
  tcase_add_test (tc, test_lenient_visca_ip);
  tcase_add_test (tc, test_lenient_pelco);
  tcase_add_test (tc, test_lenient_flir);
  tcase_add_test (tc, test_lenient_maestro);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (server_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
