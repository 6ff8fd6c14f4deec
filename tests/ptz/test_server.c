/* The head-side server against the client, protocol by protocol, in memory: commands
 * in any chunking reach the simulated head, queries come back as the head's pose. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/ptzserver.h"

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
  cs_pelco_d_frame (1, 0, CS_PELCO_SET_PAN, 0x8C, 0xA0, f);   /* 36000: out of range */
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
}
END_TEST

/* Random bytes: no crash, the head stays within its limits, replies stay bounded. */
START_TEST (test_server_fuzz)
{
  srand (4242);
  for (int p = 0; p < CS_PTZ_N_PROTOCOLS; p++) {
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
  tcase_add_loop_test (tc, test_goto_query_roundtrip, 0, CS_PTZ_N_PROTOCOLS);
  tcase_add_loop_test (tc, test_move_stop_home, 0, CS_PTZ_N_PROTOCOLS);
  tcase_add_test (tc, test_relative);
  tcase_add_test (tc, test_rejects);
  tcase_add_test (tc, test_server_fuzz);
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
