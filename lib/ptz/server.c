/* colorservo — head side of the pan-tilt protocols; see colorservo/ptzserver.h. */
#include "colorservo/ptzserver.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define IN_BUF 512
#define REPLY_BUF 4096
#define FLIR_TOKEN 32

struct cs_ptz_server {
  cs_ptz_config cfg;
  cs_head *head;
  uint8_t in[IN_BUF];
  size_t in_len;
  uint8_t reply[REPLY_BUF];
  size_t reply_len;
  /* Per-axis setpoints, so single-axis commands keep the other axis' target. */
  double sp_pan, sp_tilt;
  bool velocity;           /* last motion command was a velocity command */
  bool flir_cv;            /* PTU in velocity control mode (CV) */
  int32_t flir_ps, flir_ts;  /* PTU speeds, counts/s */
  bool flir_skip;          /* discarding an over-long PTU token */
  bool flir_echo;          /* PTU EE: each command echoed before its reply */
  bool flir_verbose;       /* PTU FV: query replies in words */
  struct { bool set; double pan, tilt; } preset[256];  /* Pelco and VISCA presets */
  bool maestro_skip;       /* Pololu-protocol command for another device number */
  cs_ptz_server_stats st;
  cs_log_fn log;
  void *log_ud;
};

static void
slog (cs_ptz_server *s, cs_log_level lvl, const char *fmt, ...)
{
  if (!s->log)
    return;
  char msg[256];
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (msg, sizeof msg, fmt, ap);
  va_end (ap);
  s->log (lvl, msg, s->log_ud);
}

cs_status
cs_ptz_server_create (const cs_ptz_config *cfg, cs_head *head, cs_ptz_server **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!head || cs_ptz_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  if (cfg->protocol == CS_PTZ_ONVIF)
    return CS_ERR_UNSUPPORTED;   /* the simulated heads speak the byte protocols */
  cs_ptz_server *s = calloc (1, sizeof *s);
  if (!s)
    return CS_ERR_NOMEM;
  s->cfg = *cfg;
  s->head = head;
  cs_head_pose p = cs_head_get_pose (head);
  s->sp_pan = p.pan;
  s->sp_tilt = p.tilt;
  *out = s;
  return CS_OK;
}

void
cs_ptz_server_destroy (cs_ptz_server *s)
{
  free (s);
}

void
cs_ptz_server_reset (cs_ptz_server *s)
{
  if (!s)
    return;
  s->in_len = 0;
  s->reply_len = 0;
  s->flir_skip = false;
  s->maestro_skip = false;
}

void
cs_ptz_server_set_log (cs_ptz_server *s, cs_log_fn fn, void *user_data)
{
  if (!s)
    return;
  s->log = fn;
  s->log_ud = user_data;
}

void
cs_ptz_server_get_stats (const cs_ptz_server *s, cs_ptz_server_stats *st)
{
  if (s && st)
    *st = s->st;
}

cs_head *
cs_ptz_server_head (cs_ptz_server *s)
{
  return s ? s->head : NULL;
}

const cs_ptz_config *
cs_ptz_server_config (const cs_ptz_server *s)
{
  return s ? &s->cfg : NULL;
}

/* ---- replies and head actions ----------------------------------------------------- */

static void
reply_put (cs_ptz_server *s, const uint8_t *b, size_t n)
{
  if (n > REPLY_BUF)
    return;
  if (s->reply_len + n > REPLY_BUF) {
    size_t drop = s->reply_len + n - REPLY_BUF;
    memmove (s->reply, s->reply + drop, s->reply_len - drop);
    s->reply_len -= drop;
    s->st.n_reply_dropped += drop;
  }
  memcpy (s->reply + s->reply_len, b, n);
  s->reply_len += n;
}

static void
reply_str (cs_ptz_server *s, const char *str)
{
  reply_put (s, (const uint8_t *) str, strlen (str));
}

static void
sync_setpoints (cs_ptz_server *s)
{
  if (s->velocity) {            /* after a velocity command the targets are "here" */
    cs_head_pose p = cs_head_get_pose (s->head);
    s->sp_pan = p.pan;
    s->sp_tilt = p.tilt;
  }
}

/* Absolute move; pan_rate/tilt_rate (deg/s, 0 = the head's full speed) are the
 * speeds protocols such as VISCA carry with the move. */
static void
do_goto_rate (cs_ptz_server *s, double pan, double tilt, double pan_rate, double tilt_rate)
{
  const cs_head_config *hc = cs_head_get_config (s->head);
  if (!isfinite (pan) || !isfinite (tilt))
    return;
  pan = fmin (fmax (pan, hc->pan.min_angle), hc->pan.max_angle);
  tilt = fmin (fmax (tilt, hc->tilt.min_angle), hc->tilt.max_angle);
  s->sp_pan = pan;
  s->sp_tilt = tilt;
  s->velocity = false;
  cs_head_goto_rate (s->head, pan, tilt, pan_rate, tilt_rate);
  s->st.n_commands++;
  slog (s, CS_LOG_INFO, "goto pan=%.3f tilt=%.3f", pan, tilt);
}

static void
do_goto (cs_ptz_server *s, double pan, double tilt)
{
  do_goto_rate (s, pan, tilt, 0.0, 0.0);
}

static void
do_goto_pan (cs_ptz_server *s, double pan)
{
  sync_setpoints (s);
  do_goto (s, pan, s->sp_tilt);
}

static void
do_goto_tilt (cs_ptz_server *s, double tilt)
{
  sync_setpoints (s);
  do_goto (s, s->sp_pan, tilt);
}

static void
do_move (cs_ptz_server *s, double pr, double tr)
{
  s->velocity = true;
  cs_head_move (s->head, pr, tr);
  s->st.n_commands++;
  slog (s, CS_LOG_INFO, "move pan_rate=%.3f tilt_rate=%.3f", pr, tr);
}

static void
do_stop (cs_ptz_server *s)
{
  s->velocity = true;
  cs_head_stop (s->head);
  s->st.n_commands++;
  slog (s, CS_LOG_INFO, "stop");
}

static void
do_home (cs_ptz_server *s)
{
  do_goto (s, 0.0, 0.0);
  slog (s, CS_LOG_INFO, "home");
}

static void
bad (cs_ptz_server *s, const char *what)
{
  s->st.n_bad++;
  slog (s, CS_LOG_WARNING, "rejected: %s", what);
}

static void
consume (cs_ptz_server *s, size_t n)
{
  if (n >= s->in_len) {
    s->in_len = 0;
    return;
  }
  memmove (s->in, s->in + n, s->in_len - n);
  s->in_len -= n;
}

typedef enum { PRESET_SET, PRESET_CLEAR, PRESET_CALL } preset_op;

/* Presets store the head's current pose; recalling an unset one does nothing. */
static void
preset_cmd (cs_ptz_server *s, preset_op op, int k)
{
  if (k < 0 || k > 255)
    return;
  cs_head_pose p = cs_head_get_pose (s->head);
  switch (op) {
    case PRESET_SET:
      s->preset[k].set = true;
      s->preset[k].pan = p.pan;
      s->preset[k].tilt = p.tilt;
      slog (s, CS_LOG_INFO, "preset %d set at pan=%.3f tilt=%.3f", k, p.pan, p.tilt);
      break;
    case PRESET_CLEAR:
      s->preset[k].set = false;
      slog (s, CS_LOG_INFO, "preset %d cleared", k);
      break;
    case PRESET_CALL:
      if (s->preset[k].set)
        do_goto (s, s->preset[k].pan, s->preset[k].tilt);
      else
        slog (s, CS_LOG_INFO, "preset %d not set: ignored", k);
      break;
  }
}

/* ---- Pelco ------------------------------------------------------------------------ */

static void
pelco_reply (cs_ptz_server *s, uint8_t c2, double deg)
{
  uint16_t v = cs_pelco_deg_to_wire (deg);
  uint8_t f[8];
  if (s->cfg.protocol == CS_PTZ_PELCO_D) {
    cs_pelco_d_frame (s->cfg.address, 0, c2, (uint8_t) (v >> 8), (uint8_t) v, f);
    reply_put (s, f, CS_PELCO_D_LEN);
  } else {
    cs_pelco_p_frame (s->cfg.address, 0, c2, (uint8_t) (v >> 8), (uint8_t) v, f);
    reply_put (s, f, CS_PELCO_P_LEN);
  }
}

/* One frame for us; broadcast (Pelco-D address 0xFF) frames act but never answer,
 * as several receivers on the bus would answer at once. */
static void
pelco_frame (cs_ptz_server *s, uint8_t c1, uint8_t c2, uint8_t d1, uint8_t d2,
    bool broadcast)
{
  if (c2 & 0x01) {                         /* extended command */
    uint16_t v = (uint16_t) ((d1 << 8) | d2);
    cs_head_pose p = cs_head_get_report (s->head);
    switch (c2) {
      case CS_PELCO_SET_PAN:
      case CS_PELCO_SET_TILT:
        if (v > 36000) {                   /* 36000 = 360.00°, a full turn: 0 */
          bad (s, "pelco position out of range");
          return;
        }
        v %= 36000;
        if (c2 == CS_PELCO_SET_PAN)
          do_goto_pan (s, cs_pelco_wire_to_deg (v));
        else
          do_goto_tilt (s, cs_pelco_wire_to_deg (v));
        return;
      case CS_PELCO_QUERY_PAN:
      case CS_PELCO_QUERY_TILT:
        if (broadcast) {
          slog (s, CS_LOG_INFO, "broadcast query: not answered");
          return;
        }
        s->st.n_queries++;
        slog (s, CS_LOG_INFO, "query %s", c2 == CS_PELCO_QUERY_PAN ? "pan" : "tilt");
        if (c2 == CS_PELCO_QUERY_PAN)
          pelco_reply (s, CS_PELCO_REPLY_PAN, p.pan);
        else
          pelco_reply (s, CS_PELCO_REPLY_TILT, p.tilt);
        return;
      case CS_PELCO_SET_PRESET:
      case CS_PELCO_CLEAR_PRESET:
      case CS_PELCO_GO_PRESET:
        if (c1 != 0 || d1 != 0) {
          bad (s, "pelco preset frame");
          return;
        }
        preset_cmd (s, c2 == CS_PELCO_SET_PRESET ? PRESET_SET :
            (c2 == CS_PELCO_CLEAR_PRESET ? PRESET_CLEAR : PRESET_CALL), d2);
        return;
      case CS_PELCO_SET_AUX:
      case CS_PELCO_CLEAR_AUX:
        slog (s, CS_LOG_INFO, "auxiliary %u %s: no relay on the simulated head", d2,
            c2 == CS_PELCO_SET_AUX ? "set" : "cleared");
        return;
      default:
        slog (s, CS_LOG_INFO, "ignored extended command 0x%02X", c2);
        return;
    }
  }
  if (c1 == 0 && (c2 & 0x1E) == 0) {
    do_stop (s);
    return;
  }
  double pr = 0.0, tr = 0.0;
  uint8_t ps = d1 > CS_PELCO_MAX_SPEED ? CS_PELCO_MAX_SPEED : d1;
  uint8_t ts = d2 > CS_PELCO_MAX_SPEED ? CS_PELCO_MAX_SPEED : d2;
  if ((c2 & CS_PELCO_RIGHT) && !(c2 & CS_PELCO_LEFT))
    pr = ps * s->cfg.pan_max_rate / CS_PELCO_MAX_SPEED;
  else if ((c2 & CS_PELCO_LEFT) && !(c2 & CS_PELCO_RIGHT))
    pr = -ps * s->cfg.pan_max_rate / CS_PELCO_MAX_SPEED;
  if ((c2 & CS_PELCO_UP) && !(c2 & CS_PELCO_DOWN))
    tr = ts * s->cfg.tilt_max_rate / CS_PELCO_MAX_SPEED;
  else if ((c2 & CS_PELCO_DOWN) && !(c2 & CS_PELCO_UP))
    tr = -ts * s->cfg.tilt_max_rate / CS_PELCO_MAX_SPEED;
  do_move (s, pr, tr);
}

static bool
parse_pelco (cs_ptz_server *s)
{
  bool d = s->cfg.protocol == CS_PTZ_PELCO_D;
  uint8_t sync = d ? 0xFF : 0xA0;
  size_t flen = d ? CS_PELCO_D_LEN : CS_PELCO_P_LEN;
  if (s->in_len == 0)
    return false;
  if (s->in[0] != sync) {
    size_t i = 1;
    while (i < s->in_len && s->in[i] != sync)
      i++;
    bad (s, "bytes outside a frame");
    consume (s, i);
    return true;
  }
  if (s->in_len < flen)
    return false;
  int addr;
  uint8_t c1, c2, d1, d2;
  if (cs_pelco_parse_frame (s->cfg.protocol, s->in, flen, &addr, &c1, &c2, &d1, &d2) != CS_OK) {
    bad (s, "pelco checksum/framing");
    consume (s, 1);
    return true;
  }
  consume (s, flen);
  bool broadcast = d && addr == 0xFF && s->cfg.address != 0xFF;
  if (addr != s->cfg.address && !broadcast)
    return true;
  pelco_frame (s, c1, c2, d1, d2, broadcast);
  return true;
}

/* ---- VISCA ------------------------------------------------------------------------ */

static void
visca_reply (cs_ptz_server *s, const uint8_t *p, size_t n, bool ip, uint32_t seq)
{
  if (ip) {
    uint8_t w[CS_VISCA_MAX_PACKET + CS_VISCA_IP_HEADER];
    int m = cs_visca_ip_wrap (CS_VISCA_IP_REPLY, seq, p, n, w, sizeof w);
    if (m > 0)
      reply_put (s, w, (size_t) m);
  } else {
    reply_put (s, p, n);
  }
}

static bool
visca_nibbles (const uint8_t *p, int n, int bits_total, int32_t *out)
{
  uint32_t v = 0;
  for (int i = 0; i < n; i++) {
    if (p[i] > 0x0F)
      return false;
    v = (v << 4) | p[i];
  }
  uint32_t m = 1u << (bits_total - 1);
  *out = (int32_t) ((v ^ m) - m);
  return true;
}

/* Speed byte of a pan-tilt command: 1..0x18 accepted and clamped to the axis' top
 * code (tilt codes 0x15..0x18 are the pan range some clients send for both axes);
 * 0 only where zero_ok (an axis whose direction is "stop", or a position move, whose
 * 0 is taken as 1). Returns the code or −1 when out of range. */
static int
visca_speed_code (uint8_t v, int top, bool zero_ok)
{
  if (v == 0)
    return zero_ok ? 0 : -1;
  if (v > CS_VISCA_PAN_SPEED_MAX)
    return -1;
  return v > top ? top : v;
}

static void
visca_position_reply (cs_ptz_server *s, uint8_t y, bool ip, uint32_t seq)
{
  double pu, tu;
  int nib;
  cs_visca_units (&s->cfg, &pu, &tu, &nib);
  cs_head_pose pose = cs_head_get_report (s->head);
  uint8_t r[CS_VISCA_MAX_PACKET];
  int32_t up = (int32_t) lround (pose.pan * pu), ut = (int32_t) lround (pose.tilt * tu);
  uint32_t a = (uint32_t) up, b = (uint32_t) ut;
  size_t k = 0;
  r[k++] = y;
  r[k++] = 0x50;
  for (int i = nib - 1; i >= 0; i--)
    r[k++] = (uint8_t) ((a >> (4 * i)) & 0x0F);
  for (int i = 3; i >= 0; i--)
    r[k++] = (uint8_t) ((b >> (4 * i)) & 0x0F);
  r[k++] = 0xFF;
  visca_reply (s, r, k, ip, seq);
}

/* Inquiries (8x 09 …): true when answered. */
static bool
visca_inquiry (cs_ptz_server *s, const uint8_t *p, size_t n, uint8_t y, bool ip,
    uint32_t seq)
{
  if (n != 5)
    return false;
  if (p[2] == 0x06 && p[3] == 0x12) {        /* pan-tilt position */
    slog (s, CS_LOG_INFO, "query");
    visca_position_reply (s, y, ip, seq);
  } else if (p[2] == 0x06 && p[3] == 0x11) { /* pan-tilt maximum speeds */
    const uint8_t r[5] = { y, 0x50, CS_VISCA_PAN_SPEED_MAX, CS_VISCA_TILT_SPEED_MAX, 0xFF };
    slog (s, CS_LOG_INFO, "query max speed");
    visca_reply (s, r, 5, ip, seq);
  } else if (p[2] == 0x04 && p[3] == 0x00) { /* power: always on */
    const uint8_t r[4] = { y, 0x50, 0x02, 0xFF };
    slog (s, CS_LOG_INFO, "query power");
    visca_reply (s, r, 4, ip, seq);
  } else if (p[2] == 0x04 && p[3] == 0x47) { /* zoom position: a fixed lens, wide end */
    const uint8_t r[7] = { y, 0x50, 0, 0, 0, 0, 0xFF };
    slog (s, CS_LOG_INFO, "query zoom");
    visca_reply (s, r, 7, ip, seq);
  } else {
    return false;
  }
  s->st.n_queries++;
  return true;
}

/* Pan-tilt commands (8x 01 06 …): true when executed. */
static bool
visca_pan_tilt (cs_ptz_server *s, const uint8_t *p, size_t n)
{
  double pu, tu;
  int nib;
  cs_visca_units (&s->cfg, &pu, &tu, &nib);
  uint8_t c = p[3];
  if ((c == 0x02 || c == 0x03) && n == (size_t) (11 + nib)) {
    int32_t up, ut;
    int ps = visca_speed_code (p[4], CS_VISCA_PAN_SPEED_MAX, true);
    int ts = visca_speed_code (p[5], CS_VISCA_TILT_SPEED_MAX, true);
    if (ps < 0 || ts < 0 || !visca_nibbles (p + 6, nib, 4 * nib, &up) ||
        !visca_nibbles (p + 6 + nib, 4, 16, &ut))
      return false;
    const double pr = (ps ? ps : 1) * s->cfg.pan_max_rate / CS_VISCA_PAN_SPEED_MAX;
    const double tr = (ts ? ts : 1) * s->cfg.tilt_max_rate / CS_VISCA_TILT_SPEED_MAX;
    if (c == 0x02) {
      do_goto_rate (s, up / pu, ut / tu, pr, tr);
    } else {
      sync_setpoints (s);
      do_goto_rate (s, s->sp_pan + up / pu, s->sp_tilt + ut / tu, pr, tr);
    }
    return true;
  }
  if (c == 0x01 && n == 9) {
    if (p[6] < 1 || p[6] > 3 || p[7] < 1 || p[7] > 3)
      return false;
    int ps = visca_speed_code (p[4], CS_VISCA_PAN_SPEED_MAX, p[6] == 3);
    int ts = visca_speed_code (p[5], CS_VISCA_TILT_SPEED_MAX, p[7] == 3);
    if (ps < 0 || ts < 0)
      return false;
    double pr = ps * s->cfg.pan_max_rate / CS_VISCA_PAN_SPEED_MAX;
    double tr = ts * s->cfg.tilt_max_rate / CS_VISCA_TILT_SPEED_MAX;
    pr = p[6] == 1 ? -pr : (p[6] == 2 ? pr : 0.0);
    tr = p[7] == 1 ? tr : (p[7] == 2 ? -tr : 0.0);
    if (pr == 0.0 && tr == 0.0)
      do_stop (s);
    else
      do_move (s, pr, tr);
    return true;
  }
  if ((c == 0x04 || c == 0x05) && n == 5) {
    do_home (s);
    return true;
  }
  return false;
}

static void
visca_packet (cs_ptz_server *s, const uint8_t *p, size_t n, bool ip, uint32_t seq)
{
  int addr = ip ? 1 : s->cfg.address;
  if (n < 3 || p[n - 1] != 0xFF || (p[0] & 0xF0) != 0x80) {
    bad (s, "visca framing");
    return;
  }
  int to = p[0] & 0x0F;
  if (to != addr && to != 8)
    return;                                /* another camera */
  if (to == 8) {
    /* Broadcasts: address set 88 30 0w FF (the chain's first camera takes w and passes
     * w + 1 on: we are the last, so the reply is 88 30 0(w+1) FF) and IF_Clear
     * 88 01 00 01 FF (passed on unchanged). Other broadcasts act as addressed. */
    if (n == 4 && p[1] == 0x30 && p[2] >= 1 && p[2] <= 7) {
      const uint8_t r[4] = { 0x88, 0x30, (uint8_t) (p[2] + 1), 0xFF };
      slog (s, CS_LOG_INFO, "address set");
      visca_reply (s, r, 4, ip, seq);
      return;
    }
    if (n == 5 && p[1] == 0x01 && p[2] == 0x00 && p[3] == 0x01) {
      slog (s, CS_LOG_INFO, "IF_Clear (broadcast)");
      visca_reply (s, p, 5, ip, seq);
      return;
    }
  }
  uint8_t y = (uint8_t) ((addr + 8) << 4);
  /* Every command is executed at once (the simulated head takes its new target
   * immediately), so socket 1 is always free: ACK y0 41, completion y0 51. */
  const uint8_t ack[3] = { y, 0x41, 0xFF }, done[3] = { y, 0x51, 0xFF };
  const uint8_t syntax[4] = { y, 0x60, 0x02, 0xFF };
  const uint8_t not_exec[4] = { y, 0x61, 0x41, 0xFF };
  if (n >= 4 && p[1] == 0x09) {
    if (visca_inquiry (s, p, n, y, ip, seq))
      return;
  } else if (n == 3 && (p[1] & 0xF0) == 0x20) {
    /* Cancel 8x 2s FF: nothing is ever pending, so "no socket" y0 6s 05. */
    const uint8_t r[4] = { y, (uint8_t) (0x60 | (p[1] & 0x0F)), 0x05, 0xFF };
    slog (s, CS_LOG_INFO, "cancel socket %d: none pending", p[1] & 0x0F);
    visca_reply (s, r, 4, ip, seq);
    return;
  } else if (n == 5 && p[1] == 0x01 && p[2] == 0x00 && p[3] == 0x01) {
    /* IF_Clear: empties the command buffers; answered by a socket-0 completion. */
    const uint8_t r[3] = { y, 0x50, 0xFF };
    slog (s, CS_LOG_INFO, "IF_Clear");
    visca_reply (s, r, 3, ip, seq);
    return;
  } else if (n >= 5 && p[1] == 0x01 && p[2] == 0x06) {
    if (visca_pan_tilt (s, p, n)) {
      visca_reply (s, ack, 3, ip, seq);
      visca_reply (s, done, 3, ip, seq);
      return;
    }
  } else if (n == 6 && p[1] == 0x01 && p[2] == 0x04 && p[3] == 0x00 &&
      (p[4] == 0x02 || p[4] == 0x03)) {
    slog (s, CS_LOG_INFO, "power %s (the simulated head stays on)", p[4] == 2 ? "on" : "off");
    visca_reply (s, ack, 3, ip, seq);
    visca_reply (s, done, 3, ip, seq);
    return;
  } else if (n == 7 && p[1] == 0x01 && p[2] == 0x04 && p[3] == 0x3F && p[4] <= 0x02) {
    /* Memory (preset) reset / set / recall, preset 0..255. */
    preset_cmd (s, p[4] == 0 ? PRESET_CLEAR : (p[4] == 1 ? PRESET_SET : PRESET_CALL), p[5]);
    visca_reply (s, ack, 3, ip, seq);
    visca_reply (s, done, 3, ip, seq);
    return;
  } else if (n >= 5 && p[1] == 0x01 && p[2] == 0x04) {
    /* Well-formed camera (lens, exposure, colour) command the simulated head has no
     * hardware for: "command not executable", as a camera in a mode that forbids it. */
    slog (s, CS_LOG_INFO, "camera command 04 %02X not executable", p[3]);
    visca_reply (s, not_exec, 4, ip, seq);
    return;
  }
  bad (s, "visca command");
  visca_reply (s, syntax, 4, ip, seq);
}

static bool
parse_visca (cs_ptz_server *s)
{
  size_t i = 0;
  while (i < s->in_len && s->in[i] != 0xFF)
    i++;
  if (i == s->in_len) {
    if (s->in_len > CS_VISCA_MAX_PACKET) {
      bad (s, "visca packet too long");
      s->in_len = 0;
    }
    return false;
  }
  if (i + 1 > CS_VISCA_MAX_PACKET)
    bad (s, "visca packet too long");
  else
    visca_packet (s, s->in, i + 1, false, 0);
  consume (s, i + 1);
  return true;
}

static void
visca_ip_control_reply (cs_ptz_server *s, uint32_t seq, const uint8_t *pl, size_t n)
{
  uint8_t r[CS_VISCA_IP_HEADER + 2];
  int m = cs_visca_ip_wrap (0x0201, seq, pl, n, r, sizeof r);
  if (m > 0)
    reply_put (s, r, (size_t) m);
}

static bool
parse_visca_ip (cs_ptz_server *s)
{
  if (s->in_len == 0)
    return false;
  if ((s->in[0] & 0xF0) == 0x80) {
    /* A bare VISCA packet in a datagram ("VISCA over UDP" without the header, as
     * PTZOptics-class cameras take on their raw port): answered bare. */
    size_t i = 0;
    while (i < s->in_len && s->in[i] != 0xFF)
      i++;
    if (i == s->in_len || i + 1 > CS_VISCA_MAX_PACKET) {
      bad (s, "visca-ip bare packet");
      s->in_len = 0;
      return false;
    }
    visca_packet (s, s->in, i + 1, false, 0);
    consume (s, i + 1);
    return true;
  }
  if (s->in_len < CS_VISCA_IP_HEADER) {
    bad (s, "visca-ip short datagram");
    s->in_len = 0;
    return false;
  }
  uint16_t t = (uint16_t) ((s->in[0] << 8) | s->in[1]);
  size_t l = (size_t) ((s->in[2] << 8) | s->in[3]);
  uint32_t seq = ((uint32_t) s->in[4] << 24) | ((uint32_t) s->in[5] << 16) |
      ((uint32_t) s->in[6] << 8) | s->in[7];
  if (l < 1 || l > 16 || s->in_len < CS_VISCA_IP_HEADER + l) {
    bad (s, "visca-ip header");
    s->in_len = 0;                         /* datagram framing: drop the rest */
    return false;
  }
  const uint8_t *pl = s->in + CS_VISCA_IP_HEADER;
  if (t == CS_VISCA_IP_COMMAND || t == CS_VISCA_IP_INQUIRY) {
    /* Either type carries either kind: the packet's 01/09 byte decides. */
    visca_packet (s, pl, l, true, seq);
  } else if (t == 0x0200 && l == 1 && pl[0] == 0x01) {
    slog (s, CS_LOG_INFO, "sequence number reset");
    visca_ip_control_reply (s, seq, pl, 1);
  } else if (t == CS_VISCA_IP_REPLY || t == 0x0201) {
    bad (s, "visca-ip reply sent to the camera");   /* never answered: no reply loops */
  } else {
    /* Unknown payload type or control payload: "abnormality in message". */
    bad (s, "visca-ip payload type");
    visca_ip_control_reply (s, seq, (const uint8_t[]) { 0x0F, 0x02 }, 2);
  }
  consume (s, CS_VISCA_IP_HEADER + l);
  return true;
}

/* ---- FLIR PTU --------------------------------------------------------------------- */

/* One reply line: with echo on (EE) the command token comes first, then the reply. */
static void
flir_reply (cs_ptz_server *s, const char *tok, const char *text)
{
  char r[160];
  snprintf (r, sizeof r, "%s%s%s\r\n", s->flir_echo ? tok : "", s->flir_echo ? " " : "",
      text);
  reply_str (s, r);
}

/* A query's value: terse "* 1234", verbose (FV) "* <what> is 1234". */
static void
flir_value (cs_ptz_server *s, const char *tok, const char *what, long v)
{
  char r[96];
  if (s->flir_verbose)
    snprintf (r, sizeof r, "* %s is %ld", what, v);
  else
    snprintf (r, sizeof r, "* %ld", v);
  flir_reply (s, tok, r);
}

/* Position limits of an axis in counts (the head's angle range). */
static void
flir_limits (cs_ptz_server *s, bool pan, int32_t *lo, int32_t *hi)
{
  const cs_head_config *hc = cs_head_get_config (s->head);
  const cs_head_axis_config *ax = pan ? &hc->pan : &hc->tilt;
  double res = pan ? s->cfg.flir_pan_res : s->cfg.flir_tilt_res;
  /* The nearest counts (as a client rounds the limit angle); the half count beyond
   * the angle is clamped to the head's range when executed. */
  *lo = cs_flir_deg_to_counts (ax->min_angle, res);
  *hi = cs_flir_deg_to_counts (ax->max_angle, res);
}

/* An absolute position command outside the axis' limits is refused with "!", as the
 * PTU does, and not executed. True when c is within them. */
static bool
flir_check_limit (cs_ptz_server *s, const char *tok, bool pan, long c)
{
  int32_t lo, hi;
  flir_limits (s, pan, &lo, &hi);
  if (c >= lo && c <= hi)
    return true;
  char r[96];
  snprintf (r, sizeof r, "! %s allowable %s position is %d", c > hi ? "Maximum" : "Minimum",
      pan ? "Pan" : "Tilt", c > hi ? hi : lo);
  bad (s, "ptu position beyond the limits");
  flir_reply (s, tok, r);
  return false;
}

static void
flir_token (cs_ptz_server *s, const char *tok, size_t n)
{
  char up[FLIR_TOKEN + 1];
  for (size_t i = 0; i < n; i++)
    up[i] = (char) toupper ((unsigned char) tok[i]);
  up[n] = '\0';
  size_t letters = 0;
  while (letters < n && isalpha ((unsigned char) up[letters]))
    letters++;
  char cmd[4] = { 0 };
  if (letters == 0 || letters > 2) {
    bad (s, "ptu command");
    flir_reply (s, up, "! Illegal command");
    return;
  }
  memcpy (cmd, up, letters);
  bool has_arg = letters < n;
  long arg = 0;
  if (has_arg) {
    char *end = NULL;
    arg = strtol (up + letters, &end, 10);
    if (end == up + letters || *end != '\0' || arg > 100000000L || arg < -100000000L) {
      bad (s, "ptu argument");
      flir_reply (s, up, "! Illegal argument");
      return;
    }
  }
  cs_head_pose pose = cs_head_get_report (s->head);
  double pres = s->cfg.flir_pan_res, tres = s->cfg.flir_tilt_res;
  bool pan = cmd[0] == 'P';
  double res = pan ? pres : tres;
  const char *axis = pan ? "Pan" : "Tilt";
  char what[48];
  if ((!strcmp (cmd, "PP") || !strcmp (cmd, "TP")) && !has_arg) {
    s->st.n_queries++;
    slog (s, CS_LOG_INFO, "query %s", pan ? "pan" : "tilt");
    snprintf (what, sizeof what, "Current %s position", axis);
    flir_value (s, up, what, cs_flir_deg_to_counts (pan ? pose.pan : pose.tilt, res));
  } else if (!strcmp (cmd, "PP") || !strcmp (cmd, "TP")) {
    if (!flir_check_limit (s, up, pan, arg))
      return;
    double deg = cs_flir_counts_to_deg ((int32_t) arg, res);
    if (pan)
      do_goto_pan (s, deg);
    else
      do_goto_tilt (s, deg);
    s->flir_cv = false;
    flir_reply (s, up, "*");
  } else if ((!strcmp (cmd, "PO") || !strcmp (cmd, "TO")) && has_arg) {
    sync_setpoints (s);
    double from = pan ? s->sp_pan : s->sp_tilt;
    long target = cs_flir_deg_to_counts (from, res) + arg;
    if (!flir_check_limit (s, up, pan, target))
      return;
    double deg = cs_flir_counts_to_deg ((int32_t) arg, res);
    if (pan)
      do_goto_pan (s, s->sp_pan + deg);
    else
      do_goto_tilt (s, s->sp_tilt + deg);
    flir_reply (s, up, "*");
  } else if ((!strcmp (cmd, "PN") || !strcmp (cmd, "PX") || !strcmp (cmd, "TN") ||
          !strcmp (cmd, "TX")) && !has_arg) {
    int32_t lo, hi;
    flir_limits (s, pan, &lo, &hi);
    s->st.n_queries++;
    snprintf (what, sizeof what, "%s %s position", cmd[1] == 'N' ? "Minimum" : "Maximum",
        axis);
    flir_value (s, up, what, cmd[1] == 'N' ? lo : hi);
  } else if (!strcmp (cmd, "PS") || !strcmp (cmd, "TS")) {
    if (!has_arg) {
      s->st.n_queries++;
      snprintf (what, sizeof what, "Desired %s speed", axis);
      flir_value (s, up, what, pan ? s->flir_ps : s->flir_ts);
      return;
    }
    if (pan)
      s->flir_ps = (int32_t) arg;
    else
      s->flir_ts = (int32_t) arg;
    if (s->flir_cv)
      do_move (s, cs_flir_counts_to_deg (s->flir_ps, pres),
          cs_flir_counts_to_deg (s->flir_ts, tres));
    else
      slog (s, CS_LOG_INFO, "%s speed %ld counts/s", pan ? "pan" : "tilt", arg);
    flir_reply (s, up, "*");
  } else if ((!strcmp (cmd, "PR") || !strcmp (cmd, "TR")) && !has_arg) {
    char r[64];
    if (s->flir_verbose)
      snprintf (r, sizeof r, "* %.4f seconds arc per %s position", res, axis);
    else
      snprintf (r, sizeof r, "* %.4f", res);
    s->st.n_queries++;
    flir_reply (s, up, r);
  } else if (!strcmp (cmd, "H") || !strcmp (cmd, "HP") || !strcmp (cmd, "HT")) {
    if (s->flir_cv)
      s->flir_ps = s->flir_ts = 0;
    do_stop (s);
    flir_reply (s, up, "*");
  } else if (!strcmp (cmd, "CI") || !strcmp (cmd, "CV")) {
    bool cv = cmd[1] == 'V';
    if (cv && !s->flir_cv)
      s->flir_ps = s->flir_ts = 0;
    s->flir_cv = cv;
    flir_reply (s, up, "*");
  } else if (!strcmp (cmd, "R")) {
    s->flir_cv = false;
    do_home (s);
    flir_reply (s, up, "*");
  } else if (!strcmp (cmd, "EE") || !strcmp (cmd, "ED")) {
    flir_reply (s, up, "*");               /* echoed as typed: under the old mode */
    s->flir_echo = cmd[1] == 'E';
  } else if (!strcmp (cmd, "FT") || !strcmp (cmd, "FV")) {
    s->flir_verbose = cmd[1] == 'V';
    flir_reply (s, up, "*");
  } else if (!strcmp (cmd, "E")) {
    flir_reply (s, up, s->flir_echo ? "* Echoing enabled" : "* Echoing disabled");
  } else if (!strcmp (cmd, "A") || !strcmp (cmd, "I") || !strcmp (cmd, "S")) {
    /* Await completion / immediate / slaved execution: the simulated head takes each
     * target at once, so all three are acknowledged at once. */
    flir_reply (s, up, "*");
  } else if (!strcmp (cmd, "V") && !has_arg) {
    flir_reply (s, up, "* colorservo simulated pan-tilt unit");
  } else {
    bad (s, "ptu command");
    flir_reply (s, up, "! Illegal command");
  }
}

static bool
parse_flir (cs_ptz_server *s)
{
  size_t i = 0;
  while (i < s->in_len && !isspace (s->in[i]))
    i++;
  if (i == s->in_len) {
    if (s->in_len > FLIR_TOKEN) {          /* over-long: reject and skip to delimiter */
      s->flir_skip = true;
      s->in_len = 0;
    }
    return false;
  }
  if (s->flir_skip) {
    s->flir_skip = false;
    bad (s, "ptu token too long");
    flir_reply (s, "", "! Illegal command");
  } else if (i > FLIR_TOKEN) {
    bad (s, "ptu token too long");
    flir_reply (s, "", "! Illegal command");
  } else if (i > 0) {
    flir_token (s, (const char *) s->in, i);
  }
  consume (s, i + 1);
  return true;
}

/* ---- Maestro ---------------------------------------------------------------------- */

/* Set target on one channel; target 0 stops the channel's pulses: the servo holds
 * where it is (the simulated head stays put on that axis). */
static void
maestro_target (cs_ptz_server *s, int ch, uint16_t v)
{
  const cs_maestro_channel *cp = &s->cfg.maestro_pan, *ct = &s->cfg.maestro_tilt;
  if (ch != cp->channel && ch != ct->channel) {
    slog (s, CS_LOG_INFO, "target on unused channel %d", ch);
    return;
  }
  bool pan = ch == cp->channel;
  double deg;
  if (v == 0) {
    cs_head_pose pose = cs_head_get_pose (s->head);
    deg = pan ? pose.pan : pose.tilt;
    slog (s, CS_LOG_INFO, "channel %d off: holds", ch);
  } else {
    deg = cs_maestro_qus_to_deg (pan ? cp : ct, cs_maestro_deg_to_qus (pan ? cp : ct,
            cs_maestro_qus_to_deg (pan ? cp : ct, v)));   /* within the calibrated range */
  }
  if (pan)
    do_goto_pan (s, deg);
  else
    do_goto_tilt (s, deg);
}

static bool
parse_maestro (cs_ptz_server *s)
{
  if (s->in_len == 0)
    return false;
  uint8_t op = s->in[0];
  if (op == 0xAA) {
    /* Pololu protocol: AA device command&7F data…, the same command as the compact
     * protocol's; device number 12 (the Maestro's default) is ours. */
    if (s->in_len < 3)
      return false;
    if ((s->in[1] & 0x80) || (s->in[2] & 0x80)) {
      bad (s, "maestro pololu header");
      consume (s, 1);
      return true;
    }
    s->maestro_skip = s->in[1] != 12;
    s->in[2] |= 0x80;
    consume (s, 2);
    return true;
  }
  if (!(op & 0x80)) {
    bad (s, "maestro data byte outside a command");
    consume (s, 1);
    return true;
  }
  size_t need;
  switch (op) {
    case 0x84: case 0x87: case 0x89: need = 4; break;
    case 0x90: need = 2; break;
    case 0xA1: case 0xA2: case 0x93: need = 1; break;
    case 0x9F:
      if (s->in_len < 2)
        return false;
      need = 3 + 2 * (size_t) (s->in[1] & 0x7F);
      break;
    default:
      bad (s, "maestro command");
      s->maestro_skip = false;
      consume (s, 1);
      return true;
  }
  for (size_t k = 1; k < need && k < s->in_len; k++) {
    if (s->in[k] & 0x80) {                 /* a new command inside this one */
      bad (s, "maestro truncated command");
      s->maestro_skip = false;
      consume (s, k);
      return true;
    }
  }
  if (s->in_len < need)
    return false;
  if (s->maestro_skip) {                   /* for another device on the line */
    s->maestro_skip = false;
    consume (s, need);
    return true;
  }
  const cs_maestro_channel *cp = &s->cfg.maestro_pan, *ct = &s->cfg.maestro_tilt;
  int ch = need >= 2 ? s->in[1] : -1;
  uint16_t v = need == 4 ? (uint16_t) (s->in[2] | (s->in[3] << 7)) : 0;
  cs_head_pose pose = cs_head_get_report (s->head);
  switch (op) {
    case 0x84:
      maestro_target (s, ch, v);
      break;
    case 0x9F: {                           /* set multiple targets: n, first, n × value */
      int count = s->in[1], first = s->in[2];
      for (int k = 0; k < count; k++)
        maestro_target (s, first + k, (uint16_t) (s->in[3 + 2 * k] | (s->in[4 + 2 * k] << 7)));
      break;
    }
    case 0x87:
    case 0x89:
      slog (s, CS_LOG_INFO, "%s channel %d = %u", op == 0x87 ? "speed" : "accel", ch, v);
      break;
    case 0x90: {
      uint16_t q = 0;
      if (ch == cp->channel)
        q = cs_maestro_deg_to_qus (cp, pose.pan);
      else if (ch == ct->channel)
        q = cs_maestro_deg_to_qus (ct, pose.tilt);
      uint8_t r[2] = { (uint8_t) (q & 0xFF), (uint8_t) (q >> 8) };
      s->st.n_queries++;
      slog (s, CS_LOG_INFO, "query channel %d", ch);
      reply_put (s, r, 2);
      break;
    }
    case 0x93: {                           /* get moving state */
      uint8_t r = pose.moving ? 1 : 0;
      reply_put (s, &r, 1);
      break;
    }
    case 0xA1: {                           /* get errors: none */
      uint8_t r[2] = { 0, 0 };
      reply_put (s, r, 2);
      break;
    }
    case 0xA2:
      do_home (s);
      break;
    default:
      break;
  }
  consume (s, need);
  return true;
}

/* ---- feed ------------------------------------------------------------------------- */

static bool
parse_one (cs_ptz_server *s)
{
  switch (s->cfg.protocol) {
    case CS_PTZ_PELCO_D:
    case CS_PTZ_PELCO_P:
      return parse_pelco (s);
    case CS_PTZ_VISCA:
      return parse_visca (s);
    case CS_PTZ_VISCA_IP:
      return parse_visca_ip (s);
    case CS_PTZ_FLIR_PTU:
      return parse_flir (s);
    case CS_PTZ_MAESTRO:
      return parse_maestro (s);
    default:
      return false;
  }
}

cs_status
cs_ptz_server_take_reply (cs_ptz_server *s, uint8_t *reply, size_t cap, size_t *reply_len)
{
  if (!s || !reply_len || (!reply && cap))
    return CS_ERR_ARG;
  size_t n = s->reply_len < cap ? s->reply_len : cap;
  if (n) {
    memcpy (reply, s->reply, n);
    memmove (s->reply, s->reply + n, s->reply_len - n);
    s->reply_len -= n;
  }
  *reply_len = n;
  return CS_OK;
}

cs_status
cs_ptz_server_feed (cs_ptz_server *s, const uint8_t *in, size_t n, uint8_t *reply,
    size_t cap, size_t *reply_len)
{
  if (!s || (!in && n) || !reply_len || (!reply && cap))
    return CS_ERR_ARG;
  s->st.n_bytes += n;
  while (n > 0) {
    size_t take = IN_BUF - s->in_len;
    if (take > n)
      take = n;
    memcpy (s->in + s->in_len, in, take);
    s->in_len += take;
    in += take;
    n -= take;
    while (parse_one (s))
      ;
    if (s->in_len == IN_BUF) {             /* parsers never keep this much: junk */
      bad (s, "input overflow");
      s->in_len = 0;
    }
  }
  return cs_ptz_server_take_reply (s, reply, cap, reply_len);
}
