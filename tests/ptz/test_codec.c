/* Table tests of the pan-tilt byte codecs against the protocols' documented vectors,
 * and rejection of malformed / truncated replies. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/ptz.h"

static void
expect_bytes (const uint8_t *got, int n, const uint8_t *want, int wn, const char *what)
{
  ck_assert_msg (n == wn, "%s: length %d, want %d", what, n, wn);
  for (int i = 0; i < wn; i++)
    ck_assert_msg (got[i] == want[i], "%s: byte %d is %02X, want %02X", what, i, got[i],
        want[i]);
}

/* ---- the documented vectors ---------------------------------------------------- */

typedef struct {
  const char *name;
  uint8_t cmd1, cmd2, d1, d2;
  uint8_t want[7];
} pelco_vec;

static const pelco_vec pelco_d_vectors[] = {
  { "stop", 0x00, 0x00, 0x00, 0x00, { 0xFF, 0x01, 0x00, 0x00, 0x00, 0x00, 0x01 } },
  { "pan right 0x20", 0x00, 0x02, 0x20, 0x00, { 0xFF, 0x01, 0x00, 0x02, 0x20, 0x00, 0x23 } },
  { "set pan 90.00", 0x00, 0x4B, 0x23, 0x28, { 0xFF, 0x01, 0x00, 0x4B, 0x23, 0x28, 0x97 } },
  { "set tilt 10.00", 0x00, 0x4D, 0x03, 0xE8, { 0xFF, 0x01, 0x00, 0x4D, 0x03, 0xE8, 0x39 } },
  { "query pan", 0x00, 0x51, 0x00, 0x00, { 0xFF, 0x01, 0x00, 0x51, 0x00, 0x00, 0x52 } },
};

START_TEST (test_pelco_d_vectors)
{
  const pelco_vec *v = &pelco_d_vectors[_i];
  uint8_t f[7];
  ck_assert_int_eq (cs_pelco_d_frame (1, v->cmd1, v->cmd2, v->d1, v->d2, f), CS_OK);
  expect_bytes (f, 7, v->want, 7, v->name);
  /* Parsing the frame back gives the fields. */
  int addr;
  uint8_t c1, c2, d1, d2;
  ck_assert_int_eq (cs_pelco_parse_frame (CS_PTZ_PELCO_D, v->want, 7, &addr, &c1, &c2, &d1,
          &d2), CS_OK);
  ck_assert_int_eq (addr, 1);
  ck_assert (c1 == v->cmd1 && c2 == v->cmd2 && d1 == v->d1 && d2 == v->d2);
}
END_TEST

START_TEST (test_pelco_d_generic)
{
  /* The same vectors through the degree-level encoder. */
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_PELCO_D, &cfg);
  uint8_t b[CS_PTZ_MAX_ENCODED];
  cs_ptz_request r = { .type = CS_PTZ_REQ_STOP };
  int n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b);
  expect_bytes (b, n, pelco_d_vectors[0].want, 7, "generic stop");
  /* Speed code 0x20 = 32/63 of the top rate. */
  r = (cs_ptz_request) { .type = CS_PTZ_REQ_MOVE, .pan_rate = 32.0 / 63.0 * cfg.pan_max_rate };
  n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b);
  expect_bytes (b, n, pelco_d_vectors[1].want, 7, "generic pan right");
  r = (cs_ptz_request) { .type = CS_PTZ_REQ_GOTO, .pan = 90.0, .tilt = 10.0 };
  n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b);
  ck_assert_int_eq (n, 14);
  expect_bytes (b, 7, pelco_d_vectors[2].want, 7, "generic set pan");
  expect_bytes (b + 7, 7, pelco_d_vectors[3].want, 7, "generic set tilt");
  r = (cs_ptz_request) { .type = CS_PTZ_REQ_QUERY };
  n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b);
  ck_assert_int_eq (n, 14);
  expect_bytes (b, 7, pelco_d_vectors[4].want, 7, "generic query pan");
  ck_assert (b[7 + 3] == 0x53);
  /* Left/down set the other bits; negative angles wrap to 36000 + v. */
  r = (cs_ptz_request) { .type = CS_PTZ_REQ_MOVE, .pan_rate = -cfg.pan_max_rate,
    .tilt_rate = -1000.0 };
  n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b);
  ck_assert (n == 7 && b[3] == (CS_PELCO_LEFT | CS_PELCO_DOWN) && b[4] == 0x3F && b[5] == 0x3F);
  ck_assert_int_eq (cs_pelco_deg_to_wire (-10.0), 35000);
  ck_assert (fabs (cs_pelco_wire_to_deg (35000) + 10.0) < 1e-9);
  ck_assert_int_eq (cs_pelco_speed_code (0.01, 60.0), 1);   /* non-zero never 0 */
  ck_assert_int_eq (cs_pelco_speed_code (0.0, 60.0), 0);
  r.type = CS_PTZ_REQ_REL;
  ck_assert_int_eq (cs_ptz_encode (&cfg, &r, 0, b, sizeof b), CS_ERR_UNSUPPORTED);
}
END_TEST

START_TEST (test_pelco_p_vector)
{
  static const uint8_t want[8] = { 0xA0, 0x00, 0x00, 0x02, 0x20, 0x00, 0xAF, 0x2D };
  uint8_t f[8];
  ck_assert_int_eq (cs_pelco_p_frame (1, 0x00, 0x02, 0x20, 0x00, f), CS_OK);
  expect_bytes (f, 8, want, 8, "pelco-p pan right");
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_PELCO_P, &cfg);
  cs_ptz_request r = { .type = CS_PTZ_REQ_MOVE, .pan_rate = 32.0 / 63.0 * cfg.pan_max_rate };
  uint8_t b[CS_PTZ_MAX_ENCODED];
  int n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b);
  expect_bytes (b, n, want, 8, "generic pelco-p pan right");
  int addr;
  ck_assert_int_eq (cs_pelco_parse_frame (CS_PTZ_PELCO_P, want, 8, &addr, NULL, NULL, NULL,
          NULL), CS_OK);
  ck_assert_int_eq (addr, 1);
  ck_assert_int_eq (cs_pelco_p_frame (33, 0, 0, 0, 0, f), CS_ERR_ARG);
  ck_assert_int_eq (cs_pelco_d_frame (0, 0, 0, 0, 0, f), CS_ERR_ARG);
}
END_TEST

START_TEST (test_visca_vector)
{
  static const uint8_t want[15] = { 0x81, 0x01, 0x06, 0x02, 0x18, 0x14, 0x00, 0x01, 0x00,
    0x00, 0x0F, 0x0F, 0x0B, 0x00, 0xFF };
  uint8_t b[32];
  int n = cs_visca_pos (1, false, 0x18, 0x14, 0x0100, -0x0050, 4, b, sizeof b);
  expect_bytes (b, n, want, 15, "visca absolute");
  /* The degree layer with 1 unit/deg custom units gives the same packet. */
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_VISCA, &cfg);
  cfg.visca_model = CS_VISCA_CUSTOM;
  cfg.visca_pan_units = cfg.visca_tilt_units = 1.0;
  cfg.visca_pan_nibbles = 4;
  cs_ptz_request r = { .type = CS_PTZ_REQ_GOTO, .pan = 256.0, .tilt = -80.0,
    .pan_rate = cfg.pan_max_rate, .tilt_rate = cfg.tilt_max_rate };
  uint8_t g[CS_PTZ_MAX_ENCODED];
  n = cs_ptz_encode (&cfg, &r, 0, g, sizeof g);
  expect_bytes (g, n, want, 15, "generic visca absolute");
  /* Speed 0 is clamped to 1 (heads reject 0), too high to the maximum. */
  n = cs_visca_pos (1, false, 0, 0x7F, 0, 0, 4, b, sizeof b);
  ck_assert (n == 15 && b[4] == 0x01 && b[5] == CS_VISCA_TILT_SPEED_MAX);
  /* 5-nibble pan: 20-bit two's complement, 16 bytes. */
  n = cs_visca_pos (1, true, 1, 1, -1, 2, 5, b, sizeof b);
  static const uint8_t want5[16] = { 0x81, 0x01, 0x06, 0x03, 0x01, 0x01, 0x0F, 0x0F, 0x0F,
    0x0F, 0x0F, 0x00, 0x00, 0x00, 0x02, 0xFF };
  expect_bytes (b, n, want5, 16, "visca relative 5-nibble");
  /* Out of range positions are refused, not wrapped. */
  ck_assert_int_eq (cs_visca_pos (1, false, 1, 1, 40000, 0, 4, b, sizeof b), CS_ERR_ARG);
  ck_assert_int_eq (cs_visca_pos (1, false, 1, 1, 0, 0, 4, b, 10), CS_ERR_ARG);
  /* Drive, home, inquiry. */
  static const uint8_t drive[9] = { 0x81, 0x01, 0x06, 0x01, 0x05, 0x06, 0x02, 0x01, 0xFF };
  n = cs_visca_drive (1, 5, 6, 1, 1, b, sizeof b);
  expect_bytes (b, n, drive, 9, "visca drive up-right");
  static const uint8_t home[5] = { 0x83, 0x01, 0x06, 0x04, 0xFF };
  n = cs_visca_home (3, b, sizeof b);
  expect_bytes (b, n, home, 5, "visca home");
  static const uint8_t inq[5] = { 0x81, 0x09, 0x06, 0x12, 0xFF };
  n = cs_visca_pos_inquiry (1, b, sizeof b);
  expect_bytes (b, n, inq, 5, "visca inquiry");
}
END_TEST

START_TEST (test_visca_reply_parse)
{
  static const uint8_t rep[11] = { 0x90, 0x50, 0x00, 0x01, 0x00, 0x00, 0x0F, 0x0F, 0x0B,
    0x00, 0xFF };
  int32_t p, t;
  ck_assert_int_eq (cs_visca_parse_pos_reply (1, rep, 11, 4, &p, &t), CS_OK);
  ck_assert_int_eq (p, 0x0100);
  ck_assert_int_eq (t, -0x0050);
  /* Truncated, wrong address, bad nibble, wrong terminator, wrong nibble count. */
  ck_assert_int_eq (cs_visca_parse_pos_reply (1, rep, 10, 4, &p, &t), CS_ERR_FORMAT);
  ck_assert_int_eq (cs_visca_parse_pos_reply (2, rep, 11, 4, &p, &t), CS_ERR_FORMAT);
  uint8_t bad[11];
  memcpy (bad, rep, 11);
  bad[4] = 0x10;
  ck_assert_int_eq (cs_visca_parse_pos_reply (1, bad, 11, 4, &p, &t), CS_ERR_FORMAT);
  memcpy (bad, rep, 11);
  bad[10] = 0xFE;
  ck_assert_int_eq (cs_visca_parse_pos_reply (1, bad, 11, 4, &p, &t), CS_ERR_FORMAT);
  ck_assert_int_eq (cs_visca_parse_pos_reply (1, rep, 11, 5, &p, &t), CS_ERR_FORMAT);
}
END_TEST

START_TEST (test_visca_ip_header)
{
  static const uint8_t inq[5] = { 0x81, 0x09, 0x06, 0x12, 0xFF };
  uint8_t d[32];
  int n = cs_visca_ip_wrap (CS_VISCA_IP_INQUIRY, 0x01020304u, inq, 5, d, sizeof d);
  static const uint8_t want[13] = { 0x01, 0x10, 0x00, 0x05, 0x01, 0x02, 0x03, 0x04, 0x81,
    0x09, 0x06, 0x12, 0xFF };
  expect_bytes (d, n, want, 13, "visca-ip inquiry");
  uint16_t type;
  uint32_t seq;
  const uint8_t *pl;
  size_t len;
  ck_assert_int_eq (cs_visca_ip_unwrap (d, 13, &type, &seq, &pl, &len), CS_OK);
  ck_assert (type == CS_VISCA_IP_INQUIRY && seq == 0x01020304u && len == 5 && pl == d + 8);
  /* Length field must match the datagram; unknown payload types are rejected. */
  ck_assert_int_eq (cs_visca_ip_unwrap (d, 12, &type, &seq, &pl, &len), CS_ERR_FORMAT);
  d[1] = 0x55;
  ck_assert_int_eq (cs_visca_ip_unwrap (d, 13, &type, &seq, &pl, &len), CS_ERR_FORMAT);
  ck_assert_int_eq (cs_visca_ip_unwrap (d, 7, &type, &seq, &pl, &len), CS_ERR_FORMAT);
  /* The generic VISCA-IP encoder uses address 1 and the given sequence number. */
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_VISCA_IP, &cfg);
  cs_ptz_request r = { .type = CS_PTZ_REQ_QUERY };
  n = cs_ptz_encode (&cfg, &r, 0x01020304u, d, sizeof d);
  expect_bytes (d, n, want, 13, "generic visca-ip inquiry");
  /* A session starts with the sequence-number RESET; commands then count from 1. */
  cs_ptz_client *c;
  ck_assert_int_eq (cs_ptz_client_create (&cfg, &c), CS_OK);
  static const uint8_t reset[9] = { 0x02, 0x00, 0x00, 0x01, 0, 0, 0, 0, 0x01 };
  n = cs_ptz_client_encode_init (c, d, sizeof d);
  expect_bytes (d, n, reset, 9, "visca-ip reset");
  n = cs_ptz_client_encode (c, &r, d, sizeof d);
  ck_assert (n == 13 && d[7] == 1 && d[4] == 0 && d[5] == 0 && d[6] == 0);
  static const uint8_t reset_ack[9] = { 0x02, 0x01, 0x00, 0x01, 0, 0, 0, 0, 0x01 };
  cs_ptz_client_feed (c, reset_ack, 9);
  cs_ptz_feedback fb;
  cs_ptz_client_feedback (c, &fb, NULL);
  ck_assert (fb.n_acks == 1 && fb.n_bad == 0);
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_maestro_vector)
{
  static const uint8_t want[4] = { 0x84, 0x00, 0x70, 0x2E };
  uint8_t b[8];
  int n = cs_maestro_set_target (0, 1500 * 4, b, sizeof b);
  expect_bytes (b, n, want, 4, "maestro 1500us");
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_MAESTRO, &cfg);
  /* 0° is the middle of 1000…2000 µs ↔ −90…+90°. */
  ck_assert_int_eq (cs_maestro_deg_to_qus (&cfg.maestro_pan, 0.0), 6000);
  ck_assert_int_eq (cs_maestro_deg_to_qus (&cfg.maestro_pan, 90.0), 8000);
  ck_assert_int_eq (cs_maestro_deg_to_qus (&cfg.maestro_pan, 500.0), 8000);  /* clamped */
  ck_assert (fabs (cs_maestro_qus_to_deg (&cfg.maestro_pan, 7000) - 45.0) < 1e-9);
  cs_ptz_request r = { .type = CS_PTZ_REQ_GOTO, .pan = 0.0, .tilt = 45.0 };
  uint8_t g[CS_PTZ_MAX_ENCODED];
  n = cs_ptz_encode (&cfg, &r, 0, g, sizeof g);
  ck_assert_int_eq (n, 16);                /* two speeds + two targets */
  expect_bytes (g + 8, 4, want, 4, "generic maestro pan target");
  ck_assert (g[12] == 0x84 && g[13] == 1 && (g[14] | (g[15] << 7)) == 7000);
  n = cs_maestro_get_position (5, b, sizeof b);
  ck_assert (n == 2 && b[0] == 0x90 && b[1] == 5);
  ck_assert_int_eq (cs_maestro_set_target (24, 6000, b, sizeof b), CS_ERR_ARG);
  ck_assert_int_eq (cs_maestro_set_target (0, 16384, b, sizeof b), CS_ERR_ARG);
}
END_TEST

START_TEST (test_flir_encode_and_replies)
{
  cs_ptz_config cfg;
  cs_ptz_config_default (CS_PTZ_FLIR_PTU, &cfg);
  cfg.flir_pan_res = cfg.flir_tilt_res = 180.0;  /* 20 counts per degree */
  uint8_t b[CS_PTZ_MAX_ENCODED + 1];
  cs_ptz_request r = { .type = CS_PTZ_REQ_GOTO, .pan = 10.0, .tilt = -5.0, .pan_rate = 20.0 };
  int n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b - 1);
  b[n] = 0;
  ck_assert_str_eq ((char *) b, "CI PS400 PP200 TP-100\n");
  r = (cs_ptz_request) { .type = CS_PTZ_REQ_MOVE, .pan_rate = -1.0, .tilt_rate = 2.0 };
  n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b - 1);
  b[n] = 0;
  ck_assert_str_eq ((char *) b, "CV PS-20 TS40\n");
  r = (cs_ptz_request) { .type = CS_PTZ_REQ_QUERY };
  n = cs_ptz_encode (&cfg, &r, 0, b, sizeof b - 1);
  b[n] = 0;
  ck_assert_str_eq ((char *) b, "PP TP\n");
  ck_assert_int_eq (cs_flir_deg_to_counts (1.0, 185.1428), 19);
  /* Replies: variable spacing, verbose text, echo, errors. */
  static const struct { const char *line; int ok; int hv; double v; } rep[] = {
    { "* 1234\r\n", 1, 1, 1234 }, { "*1234", 1, 1, 1234 }, { "*    -77  ", 1, 1, -77 },
    { "* Current Pan position is -4000\r\n", 1, 1, -4000 }, { "PP * 12", 1, 1, 12 },
    { "* 185.1428 seconds arc per position", 1, 1, 185.1428 }, { "*", 1, 0, 0 },
    { "! Illegal argument", 0, 0, 0 }, { "PP !", 0, 0, 0 },
  };
  for (size_t i = 0; i < sizeof rep / sizeof rep[0]; i++) {
    bool ok, hv;
    double v = 0;
    ck_assert_msg (cs_flir_parse_reply (rep[i].line, strlen (rep[i].line), &ok, &hv, &v) ==
        CS_OK, "reply '%s' rejected", rep[i].line);
    ck_assert_msg (ok == (bool) rep[i].ok && hv == (bool) rep[i].hv &&
        fabs (v - rep[i].v) < 1e-9, "reply '%s' misread", rep[i].line);
  }
  static const char *const malformed[] = { "", "1234", "Current", "* 12.3.4", "* 12x",
    "* 1e999", "* \x01 5" };
  for (size_t i = 0; i < sizeof malformed / sizeof malformed[0]; i++)
    ck_assert_msg (cs_flir_parse_reply (malformed[i], strlen (malformed[i]), NULL, NULL,
            NULL) == CS_ERR_FORMAT, "malformed '%s' accepted", malformed[i]);
}
END_TEST

/* ---- client reply parsing ------------------------------------------------------- */

static cs_ptz_client *
client_for (cs_ptz_protocol p)
{
  cs_ptz_config cfg;
  cs_ptz_config_default (p, &cfg);
  cs_ptz_client *c = NULL;
  ck_assert_int_eq (cs_ptz_client_create (&cfg, &c), CS_OK);
  return c;
}

static void
query (cs_ptz_client *c)
{
  uint8_t b[CS_PTZ_MAX_ENCODED];
  cs_ptz_request r = { .type = CS_PTZ_REQ_QUERY };
  ck_assert_int_gt (cs_ptz_client_encode (c, &r, b, sizeof b), 0);
}

START_TEST (test_client_pelco_replies)
{
  cs_ptz_client *c = client_for (CS_PTZ_PELCO_D);
  uint8_t pan[7], tilt[7];
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_PAN, 0x23, 0x28, pan);   /* 90.00 */
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_TILT, 0x88, 0xB8, tilt); /* 35000 → −10.00 */
  /* Junk, a corrupt frame, then the good ones split byte by byte. */
  uint8_t junk[] = { 0x12, 0xFF, 0x01, 0x00, 0x59, 0x23, 0x28, 0x00 };
  ck_assert_int_eq (cs_ptz_client_feed (c, junk, sizeof junk), CS_OK);
  for (int i = 0; i < 7; i++)
    cs_ptz_client_feed (c, pan + i, 1);
  for (int i = 0; i < 7; i++)
    cs_ptz_client_feed (c, tilt + i, 1);
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fb.have_pan && fb.have_tilt && seq == 1);
  ck_assert (fabs (fb.pan - 90.0) < 1e-9 && fabs (fb.tilt + 10.0) < 1e-9);
  ck_assert_uint_ge (fb.n_bad, 1);
  /* Out-of-range position (> 36000) and another address are never taken. */
  uint8_t oor[7], other[7];
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_PAN, 0x8C, 0xA1, oor);   /* 36001 */
  cs_pelco_d_frame (2, 0, CS_PELCO_REPLY_PAN, 0x00, 0x64, other);
  cs_ptz_client_feed (c, oor, 7);
  cs_ptz_client_feed (c, other, 7);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fabs (fb.pan - 90.0) < 1e-9);
  /* A truncated frame yields nothing. */
  cs_ptz_client_reset (c);
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_PAN, 0x00, 0x64, pan);
  cs_ptz_client_feed (c, pan, 6);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fabs (fb.pan - 90.0) < 1e-9);
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_client_visca_replies)
{
  cs_ptz_client *c = client_for (CS_PTZ_VISCA);
  /* ack, completion, an error, a garbage packet, a truncated-then-complete reply. */
  static const uint8_t s1[] = { 0x90, 0x41, 0xFF, 0x90, 0x51, 0xFF, 0x90, 0x60, 0x02, 0xFF,
    0x90, 0x50, 0x01, 0xFF, 0x90, 0x50, 0x00, 0x01, 0x00 };
  static const uint8_t s2[] = { 0x00, 0x0F, 0x0F, 0x0B, 0x00, 0xFF };
  cs_ptz_client_feed (c, s1, sizeof s1);
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (!fb.have_pan && fb.n_acks == 2 && fb.n_errors == 1 && fb.n_bad == 1);
  cs_ptz_client_feed (c, s2, sizeof s2);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fb.have_pan && fb.have_tilt && seq == 1);
  ck_assert (fabs (fb.pan - 256.0 / 14.4) < 1e-9 && fabs (fb.tilt + 80.0 / 14.4) < 1e-9);
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_client_flir_maestro_replies)
{
  cs_ptz_client *c = client_for (CS_PTZ_FLIR_PTU);
  uint8_t b[CS_PTZ_MAX_ENCODED];
  ck_assert_int_gt (cs_ptz_client_encode_init (c, b, sizeof b), 0);
  query (c);
  const char *in = "*  90.0000\r\n* 45\r\nPP * 200\r\n* Current tilt position is -40\r\n";
  cs_ptz_client_feed (c, (const uint8_t *) in, strlen (in));
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fabs (cs_ptz_client_config (c)->flir_pan_res - 90.0) < 1e-9);
  ck_assert (fabs (cs_ptz_client_config (c)->flir_tilt_res - 45.0) < 1e-9);
  ck_assert (seq == 1 && fabs (fb.pan - 5.0) < 1e-9 && fabs (fb.tilt + 0.5) < 1e-9);
  /* A query answered with junk or an error does not move the pose. */
  query (c);
  in = "* 12.5\r\n! Illegal\r\n";
  cs_ptz_client_feed (c, (const uint8_t *) in, strlen (in));
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (seq == 1 && fabs (fb.pan - 5.0) < 1e-9 && fb.n_errors == 1 && fb.n_bad >= 1);
  cs_ptz_client_destroy (c);

  c = client_for (CS_PTZ_MAESTRO);
  static const uint8_t stray[] = { 0x70, 0x17 };
  cs_ptz_client_feed (c, stray, 2);        /* unasked bytes are dropped */
  query (c);
  static const uint8_t rep[] = { 0x70, 0x17, 0x58 };   /* 6000 → 0°, then half */
  cs_ptz_client_feed (c, rep, 3);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fb.have_pan && !fb.have_tilt && fabs (fb.pan) < 1e-9 && fb.n_bad == 2);
  static const uint8_t rep2[] = { 0x1B };  /* 0x1B58 = 7000 → 45° */
  cs_ptz_client_feed (c, rep2, 1);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (seq == 1 && fabs (fb.tilt - 45.0) < 1e-9);
  cs_ptz_client_destroy (c);
}
END_TEST

/* ---- replies as real heads send them (see the table in colorservo/ptz.h) ---------- */

/* Feeds s in chunks of 1, 2, 3… bytes. */
static void
feed_chunked (cs_ptz_client *c, const uint8_t *s, size_t n)
{
  size_t k = 1;
  for (size_t o = 0; o < n; o += k, k = k % 5 + 1)
    cs_ptz_client_feed (c, s + o, o + k > n ? n - o : k);
}

START_TEST (test_client_visca_lenient)
{
  cs_ptz_client *c = client_for (CS_PTZ_VISCA);
  query (c);
  /* A camera that completes after the motion: the ACK of a move, the position reply of
   * an inquiry sent meanwhile, the completion on socket 2, a network-change notice,
   * broadcasts coming round the chain, and an error with its code. */
  static const uint8_t s[] = {
    0x90, 0x42, 0xFF,
    0x90, 0x50, 0x00, 0x01, 0x00, 0x00, 0x0F, 0x0F, 0x0B, 0x00, 0xFF,
    0x90, 0x52, 0xFF,
    0x90, 0x38, 0xFF,
    0x88, 0x30, 0x02, 0xFF, 0x88, 0x01, 0x00, 0x01, 0xFF,
    0x90, 0x50, 0xFF,                       /* IF_Clear's completion */
    0x90, 0x61, 0x41, 0xFF,
  };
  feed_chunked (c, s, sizeof s);
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_msg (seq == 1 && fb.n_acks == 3 && fb.n_errors == 1 && fb.n_bad == 0,
      "seq %u acks %u errors %u bad %u", seq, fb.n_acks, fb.n_errors, fb.n_bad);
  ck_assert (fabs (fb.pan - 256.0 / 14.4) < 1e-9 && fabs (fb.tilt + 80.0 / 14.4) < 1e-9);
  ck_assert_int_eq (fb.last_error, 0x41);
  ck_assert_str_eq (fb.last_error_text, "VISCA: command not executable");
  ck_assert_uint_eq (fb.n_unanswered, 0);
  static const uint8_t syn[] = { 0x90, 0x60, 0x02, 0xFF };
  cs_ptz_client_feed (c, syn, sizeof syn);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_str_eq (fb.last_error_text, "VISCA: syntax error");
  ck_assert_str_eq (cs_visca_error_name (0x03), "command buffer full");
  ck_assert_str_eq (cs_visca_error_name (0x77), "unknown error");
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_client_visca_ip_lenient)
{
  cs_ptz_client *c = client_for (CS_PTZ_VISCA_IP);
  uint8_t b[CS_PTZ_MAX_ENCODED];
  ck_assert_int_eq (cs_ptz_client_encode_resync (c, b, sizeof b), 0);   /* none due */
  ck_assert_int_eq (cs_ptz_client_encode_init (c, b, sizeof b), 9);
  /* Reset reply, an ACK whose sequence number the camera restarted (0), and a
   * position reply under the command type 0x0100 instead of 0x0111. */
  static const uint8_t d1[] = { 0x02, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x01 };
  static const uint8_t d2[] = { 0x01, 0x11, 0x00, 0x03, 0x00, 0x00, 0x00, 0x00, 0x90, 0x41,
    0xFF };
  static const uint8_t d3[] = { 0x01, 0x00, 0x00, 0x0B, 0x00, 0x00, 0x00, 0x07, 0x90, 0x50,
    0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xFF };
  query (c);
  cs_ptz_client_feed (c, d1, sizeof d1);
  cs_ptz_client_feed (c, d2, sizeof d2);
  cs_ptz_client_feed (c, d3, sizeof d3);
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_msg (seq == 1 && fb.n_acks == 2 && fb.n_bad == 0 && fb.n_errors == 0,
      "seq %u acks %u bad %u errors %u", seq, fb.n_acks, fb.n_bad, fb.n_errors);
  ck_assert (fabs (fb.pan - 256.0 / 14.4) < 1e-9);
  /* A bare VISCA reply (a camera answering without the header). */
  static const uint8_t bare[] = { 0x90, 0x51, 0xFF };
  cs_ptz_client_feed (c, bare, sizeof bare);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_uint_eq (fb.n_acks, 3);
  /* Sequence-number error: reported, and the next request is preceded by a reset
   * (sequence 0), after which commands count from 1 again. */
  static const uint8_t seqerr[] = { 0x02, 0x01, 0x00, 0x02, 0x00, 0x00, 0x00, 0x05, 0x0F, 0x01 };
  cs_ptz_client_feed (c, seqerr, sizeof seqerr);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fb.n_errors == 1 && fb.last_error == 0x0F01);
  ck_assert_str_eq (fb.last_error_text, "VISCA-IP: sequence number error");
  int n = cs_ptz_client_encode_resync (c, b, sizeof b);
  static const uint8_t reset[] = { 0x02, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x01 };
  expect_bytes (b, n, reset, 9, "resync");
  ck_assert_int_eq (cs_ptz_client_encode_resync (c, b, sizeof b), 0);   /* once */
  cs_ptz_request stop = { .type = CS_PTZ_REQ_STOP };
  n = cs_ptz_client_encode (c, &stop, b, sizeof b);
  ck_assert (n == 17 && b[7] == 0x01 && b[4] == 0 && b[5] == 0 && b[6] == 0);
  /* Message error: reported, no reset asked for. */
  static const uint8_t msgerr[] = { 0x02, 0x01, 0x00, 0x02, 0x00, 0x00, 0x00, 0x06, 0x0F, 0x02 };
  cs_ptz_client_feed (c, msgerr, sizeof msgerr);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_str_eq (fb.last_error_text, "VISCA-IP: message error");
  ck_assert_int_eq (cs_ptz_client_encode_resync (c, b, sizeof b), 0);
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_client_pelco_lenient)
{
  cs_ptz_client *c = client_for (CS_PTZ_PELCO_D);
  uint8_t pan[7], tilt[7];
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_PAN, 0x0B, 0xB8, pan);    /* 30.00 */
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_TILT, 0x01, 0xF4, tilt);  /* 5.00 */
  /* A head that never answers: the unanswered count grows, nothing else happens. */
  for (int k = 0; k < 3; k++)
    query (c);
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (!fb.have_pan && seq == 0 && fb.n_unanswered == 3);
  /* Late answers, after general responses (FF addr alarms sum) to other commands,
   * interleaved: taken, and the count comes down. */
  uint8_t s[64];
  size_t n = 0;
  static const uint8_t general[] = { 0xFF, 0x01, 0x00, 0x01 };
  memcpy (s + n, general, 4), n += 4;
  memcpy (s + n, pan, 7), n += 7;
  memcpy (s + n, general, 4), n += 4;
  memcpy (s + n, tilt, 7), n += 7;
  memcpy (s + n, general, 4), n += 4;
  feed_chunked (c, s, n);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_msg (seq == 1 && fb.n_bad == 0 && fb.n_acks == 3 && fb.n_unanswered == 2,
      "seq %u bad %u acks %u unanswered %u", seq, fb.n_bad, fb.n_acks, fb.n_unanswered);
  ck_assert (fabs (fb.pan - 30.0) < 1e-9 && fabs (fb.tilt - 5.0) < 1e-9);
  /* A general response with a bad sum is junk, not an acknowledgement. */
  static const uint8_t badgen[] = { 0xFF, 0x01, 0x00, 0x02, 0xFF, 0x01, 0x00, 0x01 };
  cs_ptz_client_feed (c, badgen, sizeof badgen);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fb.n_acks == 4 && fb.n_bad >= 1);
  /* 36000 is a full turn: 0°. */
  unsigned bad0 = fb.n_bad;
  cs_pelco_d_frame (1, 0, CS_PELCO_REPLY_TILT, 0x8C, 0xA0, tilt);
  cs_ptz_client_feed (c, tilt, 7);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fabs (fb.tilt) < 1e-12 && fb.n_bad == bad0);
  /* Replies of another head on the bus (address 2) are not ours. */
  cs_pelco_d_frame (2, 0, CS_PELCO_REPLY_PAN, 0x00, 0x64, pan);
  cs_ptz_client_feed (c, pan, 7);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert (fabs (fb.pan - 30.0) < 1e-9);
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_client_flir_lenient)
{
  cs_ptz_client *c = client_for (CS_PTZ_FLIR_PTU);
  /* Echo on, verbose: each line starts with the command; a limit error names the
   * limit and keeps the following replies in step. */
  cs_ptz_request g = { .type = CS_PTZ_REQ_GOTO, .pan = 200.0, .tilt = 0.0 };
  uint8_t b[CS_PTZ_MAX_ENCODED];
  ck_assert_int_gt (cs_ptz_client_encode (c, &g, b, sizeof b), 0);   /* CI PP TP */
  query (c);
  const char *in = "CI *\r\nPP3889 ! Maximum allowable Pan position is 3306\r\nTP0 *\r\n"
      "PP * Current Pan position is 1000\r\nTP * Current Tilt position is -200\r\n";
  feed_chunked (c, (const uint8_t *) in, strlen (in));
  cs_ptz_feedback fb;
  uint32_t seq;
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_msg (seq == 1 && fb.n_acks == 2 && fb.n_errors == 1 && fb.n_bad == 0,
      "seq %u acks %u errors %u bad %u", seq, fb.n_acks, fb.n_errors, fb.n_bad);
  ck_assert (fabs (fb.pan - 1000 * 185.1428 / 3600) < 1e-9);
  ck_assert (fabs (fb.tilt + 200 * 185.1428 / 3600) < 1e-9);
  ck_assert_str_eq (fb.last_error_text, "PTU: Maximum allowable Pan position is 3306");
  cs_ptz_client_destroy (c);
}
END_TEST

START_TEST (test_bad_configs)
{
  cs_ptz_config cfg;
  ck_assert_int_eq (cs_ptz_config_default (CS_PTZ_N_PROTOCOLS, &cfg), CS_ERR_ARG);
  ck_assert_int_eq (cs_ptz_config_validate (NULL), CS_ERR_ARG);
  cs_ptz_protocol p;
  ck_assert_int_eq (cs_ptz_protocol_from_name ("visca-ip", &p), CS_OK);
  ck_assert_int_eq (p, CS_PTZ_VISCA_IP);
  ck_assert_int_eq (cs_ptz_protocol_from_name ("pelco", &p), CS_ERR_ARG);
  struct { cs_ptz_protocol p; int what; } cases[] = {
    { CS_PTZ_PELCO_D, 0 }, { CS_PTZ_PELCO_D, 1 }, { CS_PTZ_PELCO_P, 2 }, { CS_PTZ_VISCA, 3 },
    { CS_PTZ_VISCA, 4 }, { CS_PTZ_FLIR_PTU, 5 }, { CS_PTZ_MAESTRO, 6 }, { CS_PTZ_MAESTRO, 7 },
    { CS_PTZ_VISCA, 8 },
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    cs_ptz_config_default (cases[i].p, &cfg);
    ck_assert_int_eq (cs_ptz_config_validate (&cfg), CS_OK);
    switch (cases[i].what) {
      case 0: cfg.address = 0; break;
      case 1: cfg.pan_max_rate = NAN; break;
      case 2: cfg.address = 33; break;
      case 3: cfg.address = 8; break;
      case 4: cfg.visca_model = CS_VISCA_CUSTOM; cfg.visca_pan_nibbles = 6; break;
      case 5: cfg.flir_tilt_res = 0; break;
      case 6: cfg.maestro_tilt.channel = cfg.maestro_pan.channel; break;
      case 7: cfg.maestro_pan.us_max = cfg.maestro_pan.us_min; break;
      case 8: cfg.tilt_max_rate = -1; break;
    }
    ck_assert_msg (cs_ptz_config_validate (&cfg) == CS_ERR_ARG, "bad config %zu accepted", i);
    cs_ptz_client *c = (cs_ptz_client *) 1;
    ck_assert_int_eq (cs_ptz_client_create (&cfg, &c), CS_ERR_ARG);
    ck_assert_ptr_null (c);
    uint8_t b[CS_PTZ_MAX_ENCODED];
    cs_ptz_request r = { .type = CS_PTZ_REQ_STOP };
    ck_assert_int_eq (cs_ptz_encode (&cfg, &r, 0, b, sizeof b), CS_ERR_ARG);
  }
  /* Non-finite requests and short buffers. */
  cs_ptz_config_default (CS_PTZ_PELCO_D, &cfg);
  uint8_t b[CS_PTZ_MAX_ENCODED];
  cs_ptz_request r = { .type = CS_PTZ_REQ_GOTO, .pan = NAN };
  ck_assert_int_eq (cs_ptz_encode (&cfg, &r, 0, b, sizeof b), CS_ERR_ARG);
  r.pan = 0;
  ck_assert_int_eq (cs_ptz_encode (&cfg, &r, 0, b, 10), CS_ERR_ARG);
  r.type = (cs_ptz_req_type) 99;
  ck_assert_int_eq (cs_ptz_encode (&cfg, &r, 0, b, sizeof b), CS_ERR_ARG);
}
END_TEST

/* Random bytes never crash the parsers nor produce a pose that was never sent. */
START_TEST (test_client_fuzz)
{
  srand (1234);
  for (int p = 0; p < CS_PTZ_N_PROTOCOLS; p++) {
    cs_ptz_client *c = client_for ((cs_ptz_protocol) p);
    for (int k = 0; k < 2000; k++) {
      uint8_t buf[37];
      size_t n = (size_t) (rand () % (int) sizeof buf);
      for (size_t i = 0; i < n; i++)
        buf[i] = (uint8_t) rand ();
      if (k % 50 == 0)
        query (c);
      ck_assert_int_eq (cs_ptz_client_feed (c, buf, n), CS_OK);
    }
    cs_ptz_feedback fb;
    cs_ptz_client_feedback (c, &fb, NULL);
    if (fb.have_pan)
      ck_assert (isfinite (fb.pan) && fabs (fb.pan) <= 1e6);
    ck_assert_uint_gt (fb.n_bad, 0);
    cs_ptz_client_destroy (c);
  }
}
END_TEST

/* ONVIF (ptz.h "ONVIF PTZ service"): the SOAP bodies of every request, the replies of
 * a third-party camera (ipycam's GetStatus envelope) and of another prefix style,
 * faults, acks, byte-by-byte delivery, positions outside the generic space, tokens. */
static const char onvif_status[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<soap:Envelope xmlns:soap=\"http://www.w3.org/2003/05/soap-envelope\" "
    "xmlns:tt=\"http://www.onvif.org/ver10/schema\" "
    "xmlns:ptz=\"http://www.onvif.org/ver20/ptz/wsdl\"><soap:Body>"
    "<ptz:GetStatusResponse><ptz:PTZStatus><tt:Position>"
    "<tt:PanTilt x=\"0.25\" y=\"-0.5\" space=\"http://www.onvif.org/ver10/tptz/"
    "PanTiltSpaces/PositionGenericSpace\"/><tt:Zoom x=\"0.0\"/></tt:Position>"
    "<tt:MoveStatus><tt:PanTilt>IDLE</tt:PanTilt></tt:MoveStatus>"
    "</ptz:PTZStatus></ptz:GetStatusResponse></soap:Body></soap:Envelope>\n";

START_TEST (test_onvif_encode)
{
  cs_ptz_config cfg;
  ck_assert_int_eq (cs_ptz_config_default (CS_PTZ_ONVIF, &cfg), CS_OK);
  ck_assert_str_eq (cs_ptz_protocol_name (CS_PTZ_ONVIF), "onvif");
  cfg.pan_max_rate = cfg.tilt_max_rate = 90;
  char b[CS_PTZ_MAX_ENCODED + 1];
  struct {
    cs_ptz_request r;
    const char *want[4];
  } cases[] = {
    { { CS_PTZ_REQ_MOVE, 0, 0, 45, -90 }, { "<tptz:ContinuousMove>",
        "<tptz:ProfileToken>Profile_1</tptz:ProfileToken>",
        "<tt:PanTilt x=\"0.5000\" y=\"-1.0000\"", "VelocityGenericSpace" } },
    { { CS_PTZ_REQ_MOVE, 0, 0, 900, 0 }, { "x=\"1.0000\" y=\"0.0000\"", NULL } },
    { { CS_PTZ_REQ_GOTO, 90, -45, 0, 0 }, { "<tptz:AbsoluteMove>",
        "<tptz:Position><tt:PanTilt x=\"0.50000\" y=\"-0.50000\"",
        "PositionGenericSpace", NULL } },
    { { CS_PTZ_REQ_GOTO, 400, 0, 45, 9 }, { "x=\"1.00000\"",
        "<tptz:Speed><tt:PanTilt x=\"0.5000\" y=\"0.1000\"", NULL } },
    { { CS_PTZ_REQ_REL, -18, 9, 0, 0 }, { "<tptz:RelativeMove>",
        "<tptz:Translation><tt:PanTilt x=\"-0.10000\" y=\"0.10000\"",
        "TranslationGenericSpace", NULL } },
    { { CS_PTZ_REQ_STOP }, { "<tptz:Stop>", "<tptz:PanTilt>true</tptz:PanTilt>", NULL } },
    { { CS_PTZ_REQ_HOME }, { "<tptz:GotoHomePosition>", NULL } },
    { { CS_PTZ_REQ_QUERY }, { "<tptz:GetStatus>", NULL } },
  };
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    int n = cs_ptz_encode (&cfg, &cases[k].r, 0, (uint8_t *) b, sizeof b - 1);
    ck_assert_int_gt (n, 0);
    b[n] = '\0';
    ck_assert_msg (strstr (b, "<s:Envelope") && strstr (b, "</s:Body></s:Envelope>"),
        "%s", b);
    for (int j = 0; j < 4 && cases[k].want[j]; j++)
      ck_assert_msg (strstr (b, cases[k].want[j]), "case %zu: no %s in %s", k,
          cases[k].want[j], b);
  }
  /* a token that would break the XML, empty, or a range ≤ 0 */
  cs_ptz_request q = { .type = CS_PTZ_REQ_QUERY };
  const char *bad[] = { "", "a b", "x\"y", "<t>", "a&b" };
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    cs_ptz_config c2 = cfg;
    snprintf (c2.onvif_profile, sizeof c2.onvif_profile, "%s", bad[k]);
    ck_assert_int_eq (cs_ptz_config_validate (&c2), CS_ERR_ARG);
    ck_assert_int_eq (cs_ptz_encode (&c2, &q, 0, (uint8_t *) b, sizeof b), CS_ERR_ARG);
  }
  cs_ptz_config c3 = cfg;
  c3.onvif_tilt_range = 0;
  ck_assert_int_eq (cs_ptz_config_validate (&c3), CS_ERR_ARG);
  ck_assert_int_eq (cs_ptz_encode (&cfg, &q, 0, (uint8_t *) b, 100), CS_ERR_ARG);
}
END_TEST

START_TEST (test_onvif_replies)
{
  cs_ptz_client *c = client_for (CS_PTZ_ONVIF);   /* ±1 = 180° pan, 90° tilt */
  cs_ptz_feedback fb;
  uint32_t seq = 0;
  query (c);
  /* byte by byte */
  for (size_t i = 0; i < sizeof onvif_status - 1; i++)
    ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) onvif_status + i, 1), CS_OK);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_uint_eq (seq, 1);
  ck_assert_double_eq_tol (fb.pan, 45.0, 1e-9);
  ck_assert_double_eq_tol (fb.tilt, -45.0, 1e-9);
  ck_assert_uint_eq (fb.n_unanswered, 0);
  ck_assert_uint_eq (fb.n_bad, 0);
  /* another prefix style, two envelopes in one read: an ack and a status */
  const char *ack = "<env:Envelope xmlns:env=\"http://www.w3.org/2003/05/soap-envelope\">"
      "<env:Body><tptz:ContinuousMoveResponse/></env:Body></env:Envelope>";
  const char *st2 = "<Envelope><Body><GetStatusResponse><PTZStatus><Position>"
      "<PanTilt space=\"g\" x=\"-1\" y=\"1e-1\"/></Position></PTZStatus>"
      "</GetStatusResponse></Body></Envelope>";
  char two[1024];
  snprintf (two, sizeof two, "%s%s", ack, st2);
  ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) two, strlen (two)), CS_OK);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_uint_eq (seq, 2);
  ck_assert_uint_eq (fb.n_acks, 1);
  ck_assert_double_eq_tol (fb.pan, -180.0, 1e-9);
  ck_assert_double_eq_tol (fb.tilt, 9.0, 1e-9);
  /* a fault: an error with its reason, the pose unchanged */
  const char *fault = "<s:Envelope><s:Body><s:Fault><s:Code><s:Value>s:Sender</s:Value>"
      "</s:Code><s:Reason><s:Text xml:lang=\"en\">Sender not authorized</s:Text>"
      "</s:Reason></s:Fault></s:Body></s:Envelope>";
  ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) fault, strlen (fault)), CS_OK);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_uint_eq (fb.n_errors, 1);
  ck_assert_str_eq (fb.last_error_text, "Sender not authorized");
  ck_assert_uint_eq (seq, 2);
  /* malformed: a position outside the generic space, no x, not a number, not XML */
  const char *badv[] = {
    "<Envelope><GetStatusResponse><Position><PanTilt x=\"3\" y=\"0\"/></Position>"
        "</GetStatusResponse></Envelope>",
    "<Envelope><GetStatusResponse><Position><PanTilt y=\"0\"/></Position>"
        "</GetStatusResponse></Envelope>",
    "<Envelope><GetStatusResponse><Position><PanTilt x=\"nan\" y=\"0\"/></Position>"
        "</GetStatusResponse></Envelope>",
    "HTTP junk without markup",
  };
  for (size_t k = 0; k < sizeof badv / sizeof badv[0]; k++) {
    const unsigned before = fb.n_bad;
    ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) badv[k], strlen (badv[k])),
        CS_OK);
    cs_ptz_client_feedback (c, &fb, &seq);
    ck_assert_uint_gt (fb.n_bad, before);
    ck_assert_uint_eq (seq, 2);
    ck_assert_double_eq_tol (fb.pan, -180.0, 1e-9);
  }
  /* an envelope larger than the client's buffer is dropped, and the next one read */
  static char big[9000];
  memset (big, ' ', sizeof big);
  memcpy (big, "<Envelope>", 10);
  ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) big, sizeof big), CS_OK);
  ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) "</Envelope>", 11), CS_OK);
  ck_assert_int_eq (cs_ptz_client_feed (c, (const uint8_t *) onvif_status,
          sizeof onvif_status - 1), CS_OK);
  cs_ptz_client_feedback (c, &fb, &seq);
  ck_assert_uint_eq (seq, 3);
  ck_assert_double_eq_tol (fb.pan, 45.0, 1e-9);
  cs_ptz_client_destroy (c);
}
END_TEST

static Suite *
codec_suite (void)
{
  Suite *s = suite_create ("ptz-codec");
  TCase *tc = tcase_create ("codec");
  tcase_add_loop_test (tc, test_pelco_d_vectors, 0,
      (int) (sizeof pelco_d_vectors / sizeof pelco_d_vectors[0]));
  tcase_add_test (tc, test_pelco_d_generic);
  tcase_add_test (tc, test_pelco_p_vector);
  tcase_add_test (tc, test_visca_vector);
  tcase_add_test (tc, test_visca_reply_parse);
  tcase_add_test (tc, test_visca_ip_header);
  tcase_add_test (tc, test_maestro_vector);
  tcase_add_test (tc, test_flir_encode_and_replies);
  tcase_add_test (tc, test_client_pelco_replies);
  tcase_add_test (tc, test_client_visca_replies);
  tcase_add_test (tc, test_client_flir_maestro_replies);
  tcase_add_test (tc, test_client_visca_lenient);
  tcase_add_test (tc, test_onvif_encode);
  tcase_add_test (tc, test_onvif_replies);
  tcase_add_test (tc, test_client_visca_ip_lenient);
  tcase_add_test (tc, test_client_pelco_lenient);
  tcase_add_test (tc, test_client_flir_lenient);
  tcase_add_test (tc, test_bad_configs);
  tcase_add_test (tc, test_client_fuzz);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (codec_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
