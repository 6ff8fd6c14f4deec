/* colorservo — pan-tilt protocol byte codecs; see colorservo/ptz.h. */
#define _GNU_SOURCE                        /* memmem */
#include "colorservo/ptz.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const protocol_names[CS_PTZ_N_PROTOCOLS] = {
  "pelco-d", "pelco-p", "visca", "visca-ip", "flir-ptu", "maestro", "onvif"
};

const char *
cs_ptz_protocol_name (cs_ptz_protocol p)
{
  if ((int) p < 0 || p >= CS_PTZ_N_PROTOCOLS)
    return "invalid";
  return protocol_names[p];
}

cs_status
cs_ptz_protocol_from_name (const char *name, cs_ptz_protocol *out)
{
  if (!name || !out)
    return CS_ERR_ARG;
  for (int i = 0; i < CS_PTZ_N_PROTOCOLS; i++) {
    if (strcmp (name, protocol_names[i]) == 0) {
      *out = (cs_ptz_protocol) i;
      return CS_OK;
    }
  }
  return CS_ERR_ARG;
}

cs_status
cs_ptz_config_default (cs_ptz_protocol protocol, cs_ptz_config *cfg)
{
  if (!cfg || (int) protocol < 0 || protocol >= CS_PTZ_N_PROTOCOLS)
    return CS_ERR_ARG;
  memset (cfg, 0, sizeof *cfg);
  cfg->protocol = protocol;
  cfg->address = 1;
  cfg->pan_max_rate = 60.0;
  cfg->tilt_max_rate = 60.0;
  if (protocol == CS_PTZ_VISCA || protocol == CS_PTZ_VISCA_IP) {
    cfg->pan_max_rate = 100.0;
    cfg->tilt_max_rate = 90.0;
  }
  cfg->visca_model = CS_VISCA_GENERIC;
  cfg->visca_pan_units = 14.4;
  cfg->visca_tilt_units = 14.4;
  cfg->visca_pan_nibbles = 4;
  cfg->flir_pan_res = 185.1428;
  cfg->flir_tilt_res = 185.1428;
  cs_maestro_channel ch = { .channel = 0, .us_min = 1000.0, .us_max = 2000.0,
    .deg_min = -90.0, .deg_max = 90.0 };
  cfg->maestro_pan = ch;
  ch.channel = 1;
  cfg->maestro_tilt = ch;
  snprintf (cfg->onvif_profile, sizeof cfg->onvif_profile, "Profile_1");
  cfg->onvif_pan_range = 180.0;
  cfg->onvif_tilt_range = 90.0;
  return CS_OK;
}

static bool
pos_finite (double v)
{
  return isfinite (v) && v > 0.0;
}

static bool
maestro_ok (const cs_maestro_channel *c)
{
  return c->channel >= 0 && c->channel <= 23 && isfinite (c->us_min) &&
      isfinite (c->us_max) && c->us_min >= 64.0 && c->us_min <= 4000.0 &&
      c->us_max >= 64.0 && c->us_max <= 4000.0 && c->us_min != c->us_max &&
      isfinite (c->deg_min) && isfinite (c->deg_max) && c->deg_min != c->deg_max;
}

/* A profile token goes into the XML as it is: 1..63 characters, none that XML would
 * need escaped or that ends the string. */
static bool
onvif_token_ok (const char *t)
{
  size_t n = strnlen (t, 64);
  if (n == 0 || n >= 64)
    return false;
  for (size_t i = 0; i < n; i++) {
    const unsigned char c = (unsigned char) t[i];
    if (c < 0x21 || c == '<' || c == '>' || c == '&' || c == '"' || c == '\'' || c >= 0x7f)
      return false;
  }
  return true;
}

cs_status
cs_ptz_config_validate (const cs_ptz_config *cfg)
{
  if (!cfg || (int) cfg->protocol < 0 || cfg->protocol >= CS_PTZ_N_PROTOCOLS)
    return CS_ERR_ARG;
  if (!pos_finite (cfg->pan_max_rate) || !pos_finite (cfg->tilt_max_rate))
    return CS_ERR_ARG;
  switch (cfg->protocol) {
    case CS_PTZ_PELCO_D:
      if (cfg->address < 1 || cfg->address > 255)
        return CS_ERR_ARG;
      break;
    case CS_PTZ_PELCO_P:
      if (cfg->address < 1 || cfg->address > 32)
        return CS_ERR_ARG;
      break;
    case CS_PTZ_VISCA:
    case CS_PTZ_VISCA_IP:
      if (cfg->protocol == CS_PTZ_VISCA && (cfg->address < 1 || cfg->address > 7))
        return CS_ERR_ARG;
      if ((int) cfg->visca_model < 0 || cfg->visca_model > CS_VISCA_CUSTOM)
        return CS_ERR_ARG;
      if (cfg->visca_model == CS_VISCA_CUSTOM &&
          (!pos_finite (cfg->visca_pan_units) || !pos_finite (cfg->visca_tilt_units) ||
           (cfg->visca_pan_nibbles != 4 && cfg->visca_pan_nibbles != 5)))
        return CS_ERR_ARG;
      break;
    case CS_PTZ_FLIR_PTU:
      if (!pos_finite (cfg->flir_pan_res) || !pos_finite (cfg->flir_tilt_res))
        return CS_ERR_ARG;
      break;
    case CS_PTZ_MAESTRO:
      if (!maestro_ok (&cfg->maestro_pan) || !maestro_ok (&cfg->maestro_tilt) ||
          cfg->maestro_pan.channel == cfg->maestro_tilt.channel)
        return CS_ERR_ARG;
      break;
    case CS_PTZ_ONVIF:
      if (!pos_finite (cfg->onvif_pan_range) || !pos_finite (cfg->onvif_tilt_range) ||
          !onvif_token_ok (cfg->onvif_profile))
        return CS_ERR_ARG;
      break;
    default:
      return CS_ERR_ARG;
  }
  return CS_OK;
}

void
cs_visca_units (const cs_ptz_config *cfg, double *pan_units, double *tilt_units,
    int *pan_nibbles)
{
  double p = 14.4, t = 14.4;
  int n = 4;
  switch (cfg ? cfg->visca_model : CS_VISCA_GENERIC) {
    case CS_VISCA_EVI_D70:
      p = 2267.0 / 170.0;      /* 0x08DB at +170° */
      t = 1200.0 / 90.0;       /* 0x04B0 at +90° */
      break;
    case CS_VISCA_EVI_D30:
      p = 880.0 / 100.0;       /* 0x0370 at +100° */
      t = 300.0 / 25.0;        /* 0x012C at +25° */
      break;
    case CS_VISCA_CUSTOM:
      p = cfg->visca_pan_units;
      t = cfg->visca_tilt_units;
      n = cfg->visca_pan_nibbles;
      break;
    case CS_VISCA_GENERIC:
    default:
      break;
  }
  if (pan_units)
    *pan_units = p;
  if (tilt_units)
    *tilt_units = t;
  if (pan_nibbles)
    *pan_nibbles = n;
}

/* ---- Pelco ------------------------------------------------------------------------ */

cs_status
cs_pelco_d_frame (int address, uint8_t cmd1, uint8_t cmd2, uint8_t data1, uint8_t data2,
    uint8_t out[CS_PELCO_D_LEN])
{
  if (!out || address < 1 || address > 255)
    return CS_ERR_ARG;
  out[0] = 0xFF;
  out[1] = (uint8_t) address;
  out[2] = cmd1;
  out[3] = cmd2;
  out[4] = data1;
  out[5] = data2;
  out[6] = (uint8_t) (out[1] + out[2] + out[3] + out[4] + out[5]);
  return CS_OK;
}

cs_status
cs_pelco_p_frame (int address, uint8_t cmd1, uint8_t cmd2, uint8_t data1, uint8_t data2,
    uint8_t out[CS_PELCO_P_LEN])
{
  if (!out || address < 1 || address > 32)
    return CS_ERR_ARG;
  out[0] = 0xA0;
  out[1] = (uint8_t) (address - 1);
  out[2] = cmd1;
  out[3] = cmd2;
  out[4] = data1;
  out[5] = data2;
  out[6] = 0xAF;
  uint8_t x = 0;
  for (int i = 0; i < 7; i++)
    x ^= out[i];
  out[7] = x;
  return CS_OK;
}

cs_status
cs_pelco_parse_frame (cs_ptz_protocol protocol, const uint8_t *f, size_t len,
    int *address, uint8_t *cmd1, uint8_t *cmd2, uint8_t *data1, uint8_t *data2)
{
  if (!f)
    return CS_ERR_FORMAT;
  int addr;
  if (protocol == CS_PTZ_PELCO_D) {
    if (len != CS_PELCO_D_LEN || f[0] != 0xFF ||
        (uint8_t) (f[1] + f[2] + f[3] + f[4] + f[5]) != f[6] || f[1] == 0)
      return CS_ERR_FORMAT;
    addr = f[1];
  } else if (protocol == CS_PTZ_PELCO_P) {
    if (len != CS_PELCO_P_LEN || f[0] != 0xA0 || f[6] != 0xAF || f[1] > 31)
      return CS_ERR_FORMAT;
    uint8_t x = 0;
    for (int i = 0; i < 7; i++)
      x ^= f[i];
    if (x != f[7])
      return CS_ERR_FORMAT;
    addr = f[1] + 1;
  } else {
    return CS_ERR_FORMAT;
  }
  if (address)
    *address = addr;
  if (cmd1)
    *cmd1 = f[2];
  if (cmd2)
    *cmd2 = f[3];
  if (data1)
    *data1 = f[4];
  if (data2)
    *data2 = f[5];
  return CS_OK;
}

uint16_t
cs_pelco_deg_to_wire (double deg)
{
  if (!isfinite (deg))
    return 0;
  long v = lround (fmod (deg, 360.0) * 100.0) % 36000;
  if (v < 0)
    v += 36000;
  return (uint16_t) v;
}

double
cs_pelco_wire_to_deg (uint16_t v)
{
  return v > 18000 ? (v - 36000) / 100.0 : v / 100.0;
}

uint8_t
cs_pelco_speed_code (double rate, double max_rate)
{
  if (!isfinite (rate) || !(max_rate > 0) || rate == 0.0)
    return 0;
  long c = lround (fabs (rate) / max_rate * CS_PELCO_MAX_SPEED);
  if (c < 1)
    c = 1;
  if (c > CS_PELCO_MAX_SPEED)
    c = CS_PELCO_MAX_SPEED;
  return (uint8_t) c;
}

/* ---- VISCA ------------------------------------------------------------------------ */

static int
clampi (int v, int lo, int hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

int
cs_visca_pos (int address, bool relative, int pan_speed, int tilt_speed, int32_t pan,
    int32_t tilt, int pan_nibbles, uint8_t *out, size_t cap)
{
  if (!out || address < 1 || address > 8 || (pan_nibbles != 4 && pan_nibbles != 5))
    return CS_ERR_ARG;
  int32_t pan_lim = pan_nibbles == 4 ? 32768 : 524288;
  if (pan < -pan_lim || pan >= pan_lim || tilt < -32768 || tilt > 32767)
    return CS_ERR_ARG;
  size_t len = (size_t) (11 + pan_nibbles);
  if (cap < len)
    return CS_ERR_ARG;
  size_t i = 0;
  out[i++] = (uint8_t) (0x80 | address);
  out[i++] = 0x01;
  out[i++] = 0x06;
  out[i++] = relative ? 0x03 : 0x02;
  out[i++] = (uint8_t) clampi (pan_speed, 1, CS_VISCA_PAN_SPEED_MAX);
  out[i++] = (uint8_t) clampi (tilt_speed, 1, CS_VISCA_TILT_SPEED_MAX);
  uint32_t up = (uint32_t) pan & (pan_nibbles == 4 ? 0xFFFFu : 0xFFFFFu);
  for (int k = pan_nibbles - 1; k >= 0; k--)
    out[i++] = (uint8_t) ((up >> (4 * k)) & 0x0F);
  uint32_t ut = (uint32_t) tilt & 0xFFFFu;
  for (int k = 3; k >= 0; k--)
    out[i++] = (uint8_t) ((ut >> (4 * k)) & 0x0F);
  out[i++] = 0xFF;
  return (int) i;
}

int
cs_visca_drive (int address, int pan_speed, int tilt_speed, int pan_dir, int tilt_dir,
    uint8_t *out, size_t cap)
{
  if (!out || cap < 9 || address < 1 || address > 8)
    return CS_ERR_ARG;
  out[0] = (uint8_t) (0x80 | address);
  out[1] = 0x01;
  out[2] = 0x06;
  out[3] = 0x01;
  out[4] = (uint8_t) clampi (pan_speed, 1, CS_VISCA_PAN_SPEED_MAX);
  out[5] = (uint8_t) clampi (tilt_speed, 1, CS_VISCA_TILT_SPEED_MAX);
  out[6] = pan_dir < 0 ? 0x01 : (pan_dir > 0 ? 0x02 : 0x03);
  out[7] = tilt_dir > 0 ? 0x01 : (tilt_dir < 0 ? 0x02 : 0x03);
  out[8] = 0xFF;
  return 9;
}

int
cs_visca_home (int address, uint8_t *out, size_t cap)
{
  if (!out || cap < 5 || address < 1 || address > 8)
    return CS_ERR_ARG;
  const uint8_t p[5] = { (uint8_t) (0x80 | address), 0x01, 0x06, 0x04, 0xFF };
  memcpy (out, p, 5);
  return 5;
}

int
cs_visca_pos_inquiry (int address, uint8_t *out, size_t cap)
{
  if (!out || cap < 5 || address < 1 || address > 8)
    return CS_ERR_ARG;
  const uint8_t p[5] = { (uint8_t) (0x80 | address), 0x09, 0x06, 0x12, 0xFF };
  memcpy (out, p, 5);
  return 5;
}

static int32_t
sign_extend (uint32_t v, int bits)
{
  uint32_t m = 1u << (bits - 1);
  return (int32_t) ((v ^ m) - m);
}

cs_status
cs_visca_parse_pos_reply (int address, const uint8_t *p, size_t len, int pan_nibbles,
    int32_t *pan, int32_t *tilt)
{
  if (!p || (pan_nibbles != 4 && pan_nibbles != 5) || address < 1 || address > 7)
    return CS_ERR_FORMAT;
  size_t want = (size_t) (7 + pan_nibbles);
  if (len != want || p[0] != (uint8_t) ((address + 8) << 4) || p[1] != 0x50 ||
      p[len - 1] != 0xFF)
    return CS_ERR_FORMAT;
  uint32_t up = 0, ut = 0;
  for (int k = 0; k < pan_nibbles; k++) {
    if (p[2 + k] > 0x0F)
      return CS_ERR_FORMAT;
    up = (up << 4) | p[2 + k];
  }
  for (int k = 0; k < 4; k++) {
    if (p[2 + pan_nibbles + k] > 0x0F)
      return CS_ERR_FORMAT;
    ut = (ut << 4) | p[2 + pan_nibbles + k];
  }
  if (pan)
    *pan = sign_extend (up, 4 * pan_nibbles);
  if (tilt)
    *tilt = sign_extend (ut, 16);
  return CS_OK;
}

const char *
cs_visca_error_name (int code)
{
  switch (code) {
    case 0x01: return "message length error";
    case 0x02: return "syntax error";
    case 0x03: return "command buffer full";
    case 0x04: return "command canceled";
    case 0x05: return "no socket (nothing to cancel)";
    case 0x41: return "command not executable";
    default: return "unknown error";
  }
}

static bool
visca_ip_type_known (uint16_t t)
{
  return t == 0x0100 || t == 0x0110 || t == 0x0111 || t == 0x0120 || t == 0x0200 ||
      t == 0x0201;
}

int
cs_visca_ip_wrap (uint16_t type, uint32_t seq, const uint8_t *payload, size_t len,
    uint8_t *out, size_t cap)
{
  if (!out || (!payload && len) || len > 16 || cap < len + CS_VISCA_IP_HEADER ||
      !visca_ip_type_known (type))
    return CS_ERR_ARG;
  out[0] = (uint8_t) (type >> 8);
  out[1] = (uint8_t) type;
  out[2] = (uint8_t) (len >> 8);
  out[3] = (uint8_t) len;
  out[4] = (uint8_t) (seq >> 24);
  out[5] = (uint8_t) (seq >> 16);
  out[6] = (uint8_t) (seq >> 8);
  out[7] = (uint8_t) seq;
  if (len)
    memmove (out + CS_VISCA_IP_HEADER, payload, len);
  return (int) (len + CS_VISCA_IP_HEADER);
}

cs_status
cs_visca_ip_unwrap (const uint8_t *d, size_t n, uint16_t *type, uint32_t *seq,
    const uint8_t **payload, size_t *len)
{
  if (!d || n < CS_VISCA_IP_HEADER)
    return CS_ERR_FORMAT;
  uint16_t t = (uint16_t) ((d[0] << 8) | d[1]);
  size_t l = (size_t) ((d[2] << 8) | d[3]);
  if (!visca_ip_type_known (t) || l < 1 || l > 16 || l != n - CS_VISCA_IP_HEADER)
    return CS_ERR_FORMAT;
  if (type)
    *type = t;
  if (seq)
    *seq = ((uint32_t) d[4] << 24) | ((uint32_t) d[5] << 16) | ((uint32_t) d[6] << 8) | d[7];
  if (payload)
    *payload = d + CS_VISCA_IP_HEADER;
  if (len)
    *len = l;
  return CS_OK;
}

/* ---- FLIR PTU --------------------------------------------------------------------- */

int32_t
cs_flir_deg_to_counts (double deg, double res)
{
  if (!isfinite (deg) || !(res > 0))
    return 0;
  double c = deg * 3600.0 / res;
  if (c > 2e9)
    c = 2e9;
  if (c < -2e9)
    c = -2e9;
  return (int32_t) lround (c);
}

double
cs_flir_counts_to_deg (int32_t counts, double res)
{
  return counts * res / 3600.0;
}

cs_status
cs_flir_parse_reply (const char *line, size_t len, bool *ok, bool *has_value, double *value)
{
  if (!line)
    return CS_ERR_FORMAT;
  while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r'))
    len--;
  size_t i = 0;
  while (i < len && line[i] != '*' && line[i] != '!')
    i++;
  if (i == len)
    return CS_ERR_FORMAT;
  bool good = line[i] == '*';
  bool hv = false;
  double v = 0.0;
  if (good) {
    size_t j = i + 1;
    /* Skip text up to the first number (verbose replies put words before it). */
    while (j < len) {
      char ch = line[j];
      if (ch >= '0' && ch <= '9')
        break;
      if ((ch == '-' || ch == '+') && j + 1 < len && line[j + 1] >= '0' && line[j + 1] <= '9')
        break;
      if ((unsigned char) ch < 0x20 && ch != '\t')
        return CS_ERR_FORMAT;              /* control characters: not a reply line */
      j++;
    }
    if (j < len) {
      char num[48];
      size_t k = 0;
      while (j < len && k < sizeof num - 1 && line[j] != ' ' && line[j] != '\t')
        num[k++] = line[j++];
      num[k] = '\0';
      char *end = NULL;
      v = strtod (num, &end);
      if (end == num || *end != '\0' || !isfinite (v))
        return CS_ERR_FORMAT;
      hv = true;
    }
  }
  if (ok)
    *ok = good;
  if (has_value)
    *has_value = hv;
  if (value)
    *value = v;
  return CS_OK;
}

/* ---- Maestro ---------------------------------------------------------------------- */

static int
maestro_3 (uint8_t op, int channel, uint16_t v, uint8_t *out, size_t cap)
{
  if (!out || cap < 4 || channel < 0 || channel > 23 || v > 16383)
    return CS_ERR_ARG;
  out[0] = op;
  out[1] = (uint8_t) channel;
  out[2] = (uint8_t) (v & 0x7F);
  out[3] = (uint8_t) ((v >> 7) & 0x7F);
  return 4;
}

int
cs_maestro_set_target (int channel, uint16_t quarter_us, uint8_t *out, size_t cap)
{
  return maestro_3 (0x84, channel, quarter_us, out, cap);
}

int
cs_maestro_set_speed (int channel, uint16_t speed, uint8_t *out, size_t cap)
{
  return maestro_3 (0x87, channel, speed, out, cap);
}

int
cs_maestro_get_position (int channel, uint8_t *out, size_t cap)
{
  if (!out || cap < 2 || channel < 0 || channel > 23)
    return CS_ERR_ARG;
  out[0] = 0x90;
  out[1] = (uint8_t) channel;
  return 2;
}

uint16_t
cs_maestro_deg_to_qus (const cs_maestro_channel *c, double deg)
{
  if (!c || !isfinite (deg))
    return 0;
  double lo = fmin (c->deg_min, c->deg_max), hi = fmax (c->deg_min, c->deg_max);
  deg = deg < lo ? lo : (deg > hi ? hi : deg);
  double us = c->us_min + (deg - c->deg_min) * (c->us_max - c->us_min) /
      (c->deg_max - c->deg_min);
  long q = lround (us * 4.0);
  return (uint16_t) (q < 0 ? 0 : (q > 16383 ? 16383 : q));
}

double
cs_maestro_qus_to_deg (const cs_maestro_channel *c, uint16_t qus)
{
  if (!c)
    return 0.0;
  double us = qus / 4.0;
  return c->deg_min + (us - c->us_min) * (c->deg_max - c->deg_min) / (c->us_max - c->us_min);
}

static uint16_t
maestro_speed (const cs_maestro_channel *c, double rate)
{
  if (!(fabs (rate) > 0) || !isfinite (rate))
    return 0;                              /* 0 = unlimited */
  double us_per_deg = fabs (c->us_max - c->us_min) / fabs (c->deg_max - c->deg_min);
  long s = lround (fabs (rate) * us_per_deg * 4.0 / 100.0);
  return (uint16_t) (s < 1 ? 1 : (s > 16383 ? 16383 : s));
}

/* ---- generic encoder -------------------------------------------------------------- */

typedef struct {
  uint8_t *buf;
  size_t cap, len;
  bool overflow;
} outbuf;

static void
put (outbuf *o, const uint8_t *b, int n)
{
  if (n < 0 || o->len + (size_t) n > o->cap) {
    o->overflow = true;
    return;
  }
  memcpy (o->buf + o->len, b, (size_t) n);
  o->len += (size_t) n;
}

static void
put_str (outbuf *o, const char *s)
{
  put (o, (const uint8_t *) s, (int) strlen (s));
}

static bool
req_finite (const cs_ptz_request *r)
{
  return isfinite (r->pan) && isfinite (r->tilt) && isfinite (r->pan_rate) &&
      isfinite (r->tilt_rate) && fabs (r->pan) < 1e6 && fabs (r->tilt) < 1e6 &&
      fabs (r->pan_rate) < 1e6 && fabs (r->tilt_rate) < 1e6;
}

static void
pelco_put (outbuf *o, const cs_ptz_config *cfg, uint8_t c1, uint8_t c2, uint8_t d1, uint8_t d2)
{
  uint8_t f[8];
  if (cfg->protocol == CS_PTZ_PELCO_D) {
    if (cs_pelco_d_frame (cfg->address, c1, c2, d1, d2, f) == CS_OK)
      put (o, f, CS_PELCO_D_LEN);
    else
      o->overflow = true;
  } else {
    if (cs_pelco_p_frame (cfg->address, c1, c2, d1, d2, f) == CS_OK)
      put (o, f, CS_PELCO_P_LEN);
    else
      o->overflow = true;
  }
}

static int
encode_pelco (const cs_ptz_config *cfg, const cs_ptz_request *r, outbuf *o)
{
  switch (r->type) {
    case CS_PTZ_REQ_GOTO:
    case CS_PTZ_REQ_HOME: {
      double p = r->type == CS_PTZ_REQ_HOME ? 0.0 : r->pan;
      double t = r->type == CS_PTZ_REQ_HOME ? 0.0 : r->tilt;
      uint16_t wp = cs_pelco_deg_to_wire (p), wt = cs_pelco_deg_to_wire (t);
      pelco_put (o, cfg, 0, CS_PELCO_SET_PAN, (uint8_t) (wp >> 8), (uint8_t) wp);
      pelco_put (o, cfg, 0, CS_PELCO_SET_TILT, (uint8_t) (wt >> 8), (uint8_t) wt);
      break;
    }
    case CS_PTZ_REQ_MOVE: {
      uint8_t ps = cs_pelco_speed_code (r->pan_rate, cfg->pan_max_rate);
      uint8_t ts = cs_pelco_speed_code (r->tilt_rate, cfg->tilt_max_rate);
      uint8_t c2 = 0;
      if (ps)
        c2 |= r->pan_rate > 0 ? CS_PELCO_RIGHT : CS_PELCO_LEFT;
      if (ts)
        c2 |= r->tilt_rate > 0 ? CS_PELCO_UP : CS_PELCO_DOWN;
      pelco_put (o, cfg, 0, c2, ps, ts);
      break;
    }
    case CS_PTZ_REQ_STOP:
      pelco_put (o, cfg, 0, 0, 0, 0);
      break;
    case CS_PTZ_REQ_QUERY:
      pelco_put (o, cfg, 0, CS_PELCO_QUERY_PAN, 0, 0);
      pelco_put (o, cfg, 0, CS_PELCO_QUERY_TILT, 0, 0);
      break;
    default:
      return CS_ERR_UNSUPPORTED;
  }
  return CS_OK;
}

static int
visca_speed (double rate, double max_rate, int top)
{
  if (!(fabs (rate) > 0))
    return top;                            /* 0 = the head's top speed */
  long c = lround (fabs (rate) / max_rate * top);
  return clampi ((int) c, 1, top);
}

static int
encode_visca (const cs_ptz_config *cfg, const cs_ptz_request *r, uint32_t seq, outbuf *o)
{
  bool ip = cfg->protocol == CS_PTZ_VISCA_IP;
  int addr = ip ? 1 : cfg->address;
  double pu, tu;
  int nib;
  cs_visca_units (cfg, &pu, &tu, &nib);
  uint8_t pkt[CS_VISCA_MAX_PACKET];
  int n;
  uint16_t type = CS_VISCA_IP_COMMAND;
  int ps = visca_speed (r->pan_rate, cfg->pan_max_rate, CS_VISCA_PAN_SPEED_MAX);
  int ts = visca_speed (r->tilt_rate, cfg->tilt_max_rate, CS_VISCA_TILT_SPEED_MAX);
  switch (r->type) {
    case CS_PTZ_REQ_GOTO:
    case CS_PTZ_REQ_REL: {
      double up = r->pan * pu, ut = r->tilt * tu;
      if (fabs (up) > 600000.0 || fabs (ut) > 40000.0)
        return CS_ERR_ARG;
      n = cs_visca_pos (addr, r->type == CS_PTZ_REQ_REL, ps, ts, (int32_t) lround (up),
          (int32_t) lround (ut), nib, pkt, sizeof pkt);
      break;
    }
    case CS_PTZ_REQ_MOVE: {
      int pd = r->pan_rate > 0 ? 1 : (r->pan_rate < 0 ? -1 : 0);
      int td = r->tilt_rate > 0 ? 1 : (r->tilt_rate < 0 ? -1 : 0);
      n = cs_visca_drive (addr, ps, ts, pd, td, pkt, sizeof pkt);
      break;
    }
    case CS_PTZ_REQ_STOP:
      n = cs_visca_drive (addr, 1, 1, 0, 0, pkt, sizeof pkt);
      break;
    case CS_PTZ_REQ_HOME:
      n = cs_visca_home (addr, pkt, sizeof pkt);
      break;
    case CS_PTZ_REQ_QUERY:
      n = cs_visca_pos_inquiry (addr, pkt, sizeof pkt);
      type = CS_VISCA_IP_INQUIRY;
      break;
    default:
      return CS_ERR_UNSUPPORTED;
  }
  if (n < 0)
    return n;
  if (ip) {
    uint8_t w[CS_VISCA_MAX_PACKET + CS_VISCA_IP_HEADER];
    int m = cs_visca_ip_wrap (type, seq, pkt, (size_t) n, w, sizeof w);
    if (m < 0)
      return m;
    put (o, w, m);
  } else {
    put (o, pkt, n);
  }
  return CS_OK;
}

static int
encode_flir (const cs_ptz_config *cfg, const cs_ptz_request *r, outbuf *o, int *n_replies)
{
  char s[128];
  int np = 0;
  int32_t cp = cs_flir_deg_to_counts (r->pan, cfg->flir_pan_res);
  int32_t ct = cs_flir_deg_to_counts (r->tilt, cfg->flir_tilt_res);
  int32_t sp = cs_flir_deg_to_counts (r->pan_rate, cfg->flir_pan_res);
  int32_t st = cs_flir_deg_to_counts (r->tilt_rate, cfg->flir_tilt_res);
  switch (r->type) {
    case CS_PTZ_REQ_GOTO:
    case CS_PTZ_REQ_REL: {
      const char *pp = r->type == CS_PTZ_REQ_GOTO ? "PP" : "PO";
      const char *tp = r->type == CS_PTZ_REQ_GOTO ? "TP" : "TO";
      int k = snprintf (s, sizeof s, "CI ");
      np = 1;
      if (sp != 0) {
        k += snprintf (s + k, sizeof s - (size_t) k, "PS%d ", abs (sp));
        np++;
      }
      if (st != 0) {
        k += snprintf (s + k, sizeof s - (size_t) k, "TS%d ", abs (st));
        np++;
      }
      snprintf (s + k, sizeof s - (size_t) k, "%s%d %s%d\n", pp, cp, tp, ct);
      np += 2;
      break;
    }
    case CS_PTZ_REQ_MOVE:
      snprintf (s, sizeof s, "CV PS%d TS%d\n", sp, st);
      np = 3;
      break;
    case CS_PTZ_REQ_STOP:
      snprintf (s, sizeof s, "H\n");
      np = 1;
      break;
    case CS_PTZ_REQ_HOME:
      snprintf (s, sizeof s, "CI PP0 TP0\n");
      np = 3;
      break;
    case CS_PTZ_REQ_QUERY:
      snprintf (s, sizeof s, "PP TP\n");
      np = 2;
      break;
    default:
      return CS_ERR_UNSUPPORTED;
  }
  put_str (o, s);
  if (n_replies)
    *n_replies = np;
  return CS_OK;
}

static int
encode_maestro (const cs_ptz_config *cfg, const cs_ptz_request *r, outbuf *o)
{
  const cs_maestro_channel *cp = &cfg->maestro_pan, *ct = &cfg->maestro_tilt;
  uint8_t b[4];
  switch (r->type) {
    case CS_PTZ_REQ_GOTO:
      put (o, b, cs_maestro_set_speed (cp->channel, maestro_speed (cp, r->pan_rate), b, 4));
      put (o, b, cs_maestro_set_speed (ct->channel, maestro_speed (ct, r->tilt_rate), b, 4));
      put (o, b, cs_maestro_set_target (cp->channel, cs_maestro_deg_to_qus (cp, r->pan), b, 4));
      put (o, b, cs_maestro_set_target (ct->channel, cs_maestro_deg_to_qus (ct, r->tilt), b, 4));
      break;
    case CS_PTZ_REQ_MOVE: {
      /* Velocity as "run to the end of the range at this speed"; rate 0 holds the
       * current position (req->pan/tilt). */
      double pend = r->pan_rate > 0 ? fmax (cp->deg_min, cp->deg_max) :
          (r->pan_rate < 0 ? fmin (cp->deg_min, cp->deg_max) : r->pan);
      double tend = r->tilt_rate > 0 ? fmax (ct->deg_min, ct->deg_max) :
          (r->tilt_rate < 0 ? fmin (ct->deg_min, ct->deg_max) : r->tilt);
      put (o, b, cs_maestro_set_speed (cp->channel, maestro_speed (cp, r->pan_rate), b, 4));
      put (o, b, cs_maestro_set_speed (ct->channel, maestro_speed (ct, r->tilt_rate), b, 4));
      put (o, b, cs_maestro_set_target (cp->channel, cs_maestro_deg_to_qus (cp, pend), b, 4));
      put (o, b, cs_maestro_set_target (ct->channel, cs_maestro_deg_to_qus (ct, tend), b, 4));
      break;
    }
    case CS_PTZ_REQ_STOP:
      put (o, b, cs_maestro_set_target (cp->channel, cs_maestro_deg_to_qus (cp, r->pan), b, 4));
      put (o, b, cs_maestro_set_target (ct->channel, cs_maestro_deg_to_qus (ct, r->tilt), b, 4));
      break;
    case CS_PTZ_REQ_HOME:
      b[0] = 0xA2;
      put (o, b, 1);
      break;
    case CS_PTZ_REQ_QUERY:
      put (o, b, cs_maestro_get_position (cp->channel, b, 4));
      put (o, b, cs_maestro_get_position (ct->channel, b, 4));
      break;
    default:
      return CS_ERR_UNSUPPORTED;
  }
  return CS_OK;
}

/* ONVIF: one SOAP 1.2 envelope (ptz.h "ONVIF PTZ service"). */
#define ONVIF_HEAD "<?xml version=\"1.0\" encoding=\"UTF-8\"?>" \
  "<s:Envelope xmlns:s=\"http://www.w3.org/2003/05/soap-envelope\" " \
  "xmlns:tptz=\"http://www.onvif.org/ver20/ptz/wsdl\" " \
  "xmlns:tt=\"http://www.onvif.org/ver10/schema\"><s:Body>"
#define ONVIF_TAIL "</s:Body></s:Envelope>"
#define ONVIF_SPACE "http://www.onvif.org/ver10/tptz/PanTiltSpaces/"

static double
unit_clamp (double v, double lo)
{
  return v < lo ? lo : (v > 1.0 ? 1.0 : v);
}

static int
encode_onvif (const cs_ptz_config *cfg, const cs_ptz_request *r, outbuf *o)
{
  char b[CS_PTZ_MAX_ENCODED];
  const char *tok = cfg->onvif_profile;
  const double x = unit_clamp (r->pan / cfg->onvif_pan_range, -1.0);
  const double y = unit_clamp (r->tilt / cfg->onvif_tilt_range, -1.0);
  int n;
  switch (r->type) {
    case CS_PTZ_REQ_GOTO:
    case CS_PTZ_REQ_REL: {
      const bool rel = r->type == CS_PTZ_REQ_REL;
      const char *op = rel ? "RelativeMove" : "AbsoluteMove";
      const char *el = rel ? "Translation" : "Position";
      char speed[256] = "";
      if (fabs (r->pan_rate) > 0 || fabs (r->tilt_rate) > 0)
        snprintf (speed, sizeof speed, "<tptz:Speed><tt:PanTilt x=\"%.4f\" y=\"%.4f\" "
            "space=\"" ONVIF_SPACE "GenericSpeedSpace\"/></tptz:Speed>",
            unit_clamp (fabs (r->pan_rate) / cfg->pan_max_rate, 0.0),
            unit_clamp (fabs (r->tilt_rate) / cfg->tilt_max_rate, 0.0));
      n = snprintf (b, sizeof b, ONVIF_HEAD "<tptz:%s><tptz:ProfileToken>%s"
          "</tptz:ProfileToken><tptz:%s><tt:PanTilt x=\"%.5f\" y=\"%.5f\" space=\""
          ONVIF_SPACE "%sGenericSpace\"/></tptz:%s>%s</tptz:%s>" ONVIF_TAIL, op, tok, el,
          x, y, el, el, speed, op);
      break;
    }
    case CS_PTZ_REQ_MOVE:
      n = snprintf (b, sizeof b, ONVIF_HEAD "<tptz:ContinuousMove><tptz:ProfileToken>%s"
          "</tptz:ProfileToken><tptz:Velocity><tt:PanTilt x=\"%.4f\" y=\"%.4f\" "
          "space=\"" ONVIF_SPACE "VelocityGenericSpace\"/></tptz:Velocity>"
          "</tptz:ContinuousMove>" ONVIF_TAIL, tok,
          unit_clamp (r->pan_rate / cfg->pan_max_rate, -1.0),
          unit_clamp (r->tilt_rate / cfg->tilt_max_rate, -1.0));
      break;
    case CS_PTZ_REQ_STOP:
      n = snprintf (b, sizeof b, ONVIF_HEAD "<tptz:Stop><tptz:ProfileToken>%s"
          "</tptz:ProfileToken><tptz:PanTilt>true</tptz:PanTilt><tptz:Zoom>false"
          "</tptz:Zoom></tptz:Stop>" ONVIF_TAIL, tok);
      break;
    case CS_PTZ_REQ_HOME:
      n = snprintf (b, sizeof b, ONVIF_HEAD "<tptz:GotoHomePosition><tptz:ProfileToken>%s"
          "</tptz:ProfileToken></tptz:GotoHomePosition>" ONVIF_TAIL, tok);
      break;
    case CS_PTZ_REQ_QUERY:
    default:
      n = snprintf (b, sizeof b, ONVIF_HEAD "<tptz:GetStatus><tptz:ProfileToken>%s"
          "</tptz:ProfileToken></tptz:GetStatus>" ONVIF_TAIL, tok);
      break;
  }
  if (n < 0 || (size_t) n >= sizeof b)
    return CS_ERR_ARG;
  put (o, (const uint8_t *) b, n);
  return 0;
}

static int
encode_any (const cs_ptz_config *cfg, const cs_ptz_request *req, uint32_t seq,
    uint8_t *buf, size_t cap, int *n_replies)
{
  if (!cfg || !req || !buf || cs_ptz_config_validate (cfg) != CS_OK || !req_finite (req) ||
      (int) req->type < 0 || req->type > CS_PTZ_REQ_QUERY)
    return CS_ERR_ARG;
  outbuf o = { buf, cap, 0, false };
  int st;
  if (n_replies)
    *n_replies = 0;
  switch (cfg->protocol) {
    case CS_PTZ_PELCO_D:
    case CS_PTZ_PELCO_P:
      st = encode_pelco (cfg, req, &o);
      break;
    case CS_PTZ_VISCA:
    case CS_PTZ_VISCA_IP:
      st = encode_visca (cfg, req, seq, &o);
      break;
    case CS_PTZ_FLIR_PTU:
      st = encode_flir (cfg, req, &o, n_replies);
      break;
    case CS_PTZ_MAESTRO:
      st = encode_maestro (cfg, req, &o);
      break;
    case CS_PTZ_ONVIF:
      st = encode_onvif (cfg, req, &o);
      break;
    default:
      return CS_ERR_ARG;
  }
  if (st < 0)
    return st;
  if (o.overflow)
    return CS_ERR_ARG;
  return (int) o.len;
}

int
cs_ptz_encode (const cs_ptz_config *cfg, const cs_ptz_request *req, uint32_t seq,
    uint8_t *buf, size_t cap)
{
  return encode_any (cfg, req, seq, buf, cap, NULL);
}

/* ---- client ----------------------------------------------------------------------- */

typedef enum {
  EXP_ACK = 0,      /* FLIR: a plain '*' line */
  EXP_PAN,          /* FLIR: PP value; Maestro: pan word */
  EXP_TILT,
  EXP_PAN_RES,
  EXP_TILT_RES,
} expect_kind;

#define CLIENT_BUF 8192         /* an ONVIF reply envelope; the byte protocols ≤ 64 */
#define CLIENT_EXPECT 64

struct cs_ptz_client {
  cs_ptz_config cfg;
  uint32_t seq;
  uint8_t buf[CLIENT_BUF];
  size_t len;
  expect_kind expect[CLIENT_EXPECT];
  int e_head, e_len;
  cs_ptz_feedback fb;
  bool new_pan, new_tilt;
  uint32_t pose_seq;
  bool want_resync;        /* VISCA-IP: the camera reported a sequence-number error */
};

cs_status
cs_ptz_client_create (const cs_ptz_config *cfg, cs_ptz_client **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cs_ptz_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_ptz_client *c = calloc (1, sizeof *c);
  if (!c)
    return CS_ERR_NOMEM;
  c->cfg = *cfg;
  *out = c;
  return CS_OK;
}

void
cs_ptz_client_destroy (cs_ptz_client *c)
{
  free (c);
}

void
cs_ptz_client_reset (cs_ptz_client *c)
{
  if (!c)
    return;
  c->len = 0;
  c->e_head = c->e_len = 0;
  c->new_pan = c->new_tilt = false;
  c->want_resync = false;
  c->fb.n_unanswered = 0;
}

static void
expect_push (cs_ptz_client *c, expect_kind k)
{
  if (c->e_len == CLIENT_EXPECT) {       /* never answered: forget the oldest */
    c->e_head = (c->e_head + 1) % CLIENT_EXPECT;
    c->e_len--;
  }
  c->expect[(c->e_head + c->e_len) % CLIENT_EXPECT] = k;
  c->e_len++;
}

static bool
expect_pop (cs_ptz_client *c, expect_kind *k)
{
  if (c->e_len == 0)
    return false;
  *k = c->expect[c->e_head];
  c->e_head = (c->e_head + 1) % CLIENT_EXPECT;
  c->e_len--;
  return true;
}

int
cs_ptz_client_encode (cs_ptz_client *c, const cs_ptz_request *req, uint8_t *buf, size_t cap)
{
  if (!c)
    return CS_ERR_ARG;
  int nrep = 0;
  int n = encode_any (&c->cfg, req, c->seq, buf, cap, &nrep);
  if (n < 0)
    return n;
  c->seq++;
  if (req->type == CS_PTZ_REQ_QUERY && c->fb.n_unanswered < UINT_MAX)
    c->fb.n_unanswered++;
  if (c->cfg.protocol == CS_PTZ_FLIR_PTU) {
    if (req->type == CS_PTZ_REQ_QUERY) {
      expect_push (c, EXP_PAN);
      expect_push (c, EXP_TILT);
    } else {
      for (int i = 0; i < nrep; i++)
        expect_push (c, EXP_ACK);
    }
  } else if (c->cfg.protocol == CS_PTZ_MAESTRO && req->type == CS_PTZ_REQ_QUERY) {
    expect_push (c, EXP_PAN);
    expect_push (c, EXP_TILT);
  }
  return n;
}

int
cs_ptz_client_encode_init (cs_ptz_client *c, uint8_t *buf, size_t cap)
{
  if (!c || !buf)
    return CS_ERR_ARG;
  if (c->cfg.protocol == CS_PTZ_VISCA_IP) {
    /* Control command RESET (payload type 0x0200, payload 0x01, sequence 0): cameras
     * expect it before the first command of a session; commands then count from 1. */
    static const uint8_t reset[1] = { 0x01 };
    int n = cs_visca_ip_wrap (0x0200, 0, reset, 1, buf, cap);
    if (n > 0)
      c->seq = 1;
    return n;
  }
  if (c->cfg.protocol != CS_PTZ_FLIR_PTU)
    return 0;
  static const char q[] = "PR TR\n";
  if (cap < sizeof q - 1)
    return CS_ERR_ARG;
  memcpy (buf, q, sizeof q - 1);
  expect_push (c, EXP_PAN_RES);
  expect_push (c, EXP_TILT_RES);
  return (int) (sizeof q - 1);
}

int
cs_ptz_client_encode_resync (cs_ptz_client *c, uint8_t *buf, size_t cap)
{
  if (!c || !buf)
    return CS_ERR_ARG;
  if (!c->want_resync)
    return 0;
  int n = cs_ptz_client_encode_init (c, buf, cap);
  if (n > 0)
    c->want_resync = false;
  return n;
}

static void
set_error (cs_ptz_client *c, int code, const char *text)
{
  c->fb.n_errors++;
  c->fb.last_error = code;
  snprintf (c->fb.last_error_text, sizeof c->fb.last_error_text, "%s", text);
}

static void
got_axis (cs_ptz_client *c, int axis, double deg)
{
  if (axis == 0) {
    c->fb.pan = deg;
    c->fb.have_pan = true;
    c->new_pan = true;
  } else {
    c->fb.tilt = deg;
    c->fb.have_tilt = true;
    c->new_tilt = true;
  }
  if (c->new_pan && c->new_tilt) {
    c->pose_seq++;
    c->new_pan = c->new_tilt = false;
    if (c->fb.n_unanswered > 0)
      c->fb.n_unanswered--;
  }
}

static void
consume (cs_ptz_client *c, size_t n)
{
  if (n >= c->len) {
    c->len = 0;
    return;
  }
  memmove (c->buf, c->buf + n, c->len - n);
  c->len -= n;
}

/* Returns true when it consumed something (call again), false when it needs input. */
static bool
parse_pelco (cs_ptz_client *c)
{
  bool d = c->cfg.protocol == CS_PTZ_PELCO_D;
  uint8_t sync = d ? 0xFF : 0xA0;
  size_t flen = d ? CS_PELCO_D_LEN : CS_PELCO_P_LEN;
  if (c->len == 0)
    return false;
  if (c->buf[0] != sync) {
    size_t i = 1;
    while (i < c->len && c->buf[i] != sync)
      i++;
    c->fb.n_bad++;
    consume (c, i);
    return true;
  }
  /* Pelco-D's 4-byte general response FF addr alarms sum (sum = addr + alarms), sent
   * by some receivers after every command: taken as an acknowledgement when no valid
   * 7-byte frame starts here and the next byte, if any, is a sync byte. */
  bool general = d && c->len >= 4 && c->buf[1] == c->cfg.address &&
      (uint8_t) (c->buf[1] + c->buf[2]) == c->buf[3] && (c->len == 4 || c->buf[4] == sync) &&
      (c->len > 4 || (c->buf[3] != CS_PELCO_REPLY_PAN && c->buf[3] != CS_PELCO_REPLY_TILT));
  if (c->len < flen && !general)
    return false;
  int addr;
  uint8_t c1, c2, d1, d2;
  if (c->len < flen || cs_pelco_parse_frame (c->cfg.protocol, c->buf, flen, &addr, &c1,
          &c2, &d1, &d2) != CS_OK) {
    if (general) {
      c->fb.n_acks++;
      consume (c, 4);
      return true;
    }
    c->fb.n_bad++;
    consume (c, 1);                        /* resync on the next sync byte */
    return true;
  }
  consume (c, flen);
  if (addr != c->cfg.address || c1 != 0)
    return true;                           /* other receivers, general responses */
  if (c2 == CS_PELCO_REPLY_PAN || c2 == CS_PELCO_REPLY_TILT) {
    uint16_t v = (uint16_t) ((d1 << 8) | d2);
    if (v > 36000) {                       /* 36000 = 360.00°, a full turn: 0 */
      c->fb.n_bad++;
      return true;
    }
    v %= 36000;
    got_axis (c, c2 == CS_PELCO_REPLY_PAN ? 0 : 1, cs_pelco_wire_to_deg (v));
  }
  return true;
}

static void
visca_packet (cs_ptz_client *c, const uint8_t *p, size_t n)
{
  int addr = c->cfg.protocol == CS_PTZ_VISCA_IP ? 1 : c->cfg.address;
  if (n < 3 || (p[0] & 0x80) != 0x80 || p[n - 1] != 0xFF) {
    c->fb.n_bad++;
    return;
  }
  if (p[0] == 0x88)
    return;          /* broadcasts coming round the chain: address set, IF_Clear */
  if ((p[0] & 0x8F) != 0x80) {
    c->fb.n_bad++;
    return;
  }
  if (p[0] != (uint8_t) ((addr + 8) << 4))
    return;                                /* another camera on the daisy chain */
  uint8_t k = p[1] & 0xF0;
  if (n == 3 && (k == 0x40 || k == 0x50)) {
    c->fb.n_acks++;                        /* any socket, in any order with replies */
    return;
  }
  if (n == 3 && p[1] == 0x38)
    return;                                /* network change: the chain was re-plugged */
  if (n == 4 && k == 0x60) {
    char t[64];
    snprintf (t, sizeof t, "VISCA: %s", cs_visca_error_name (p[2]));
    set_error (c, p[2], t);
    return;
  }
  if (p[1] == 0x50 && n > 3) {
    double pu, tu;
    int nib;
    cs_visca_units (&c->cfg, &pu, &tu, &nib);
    int32_t pan, tilt;
    if (cs_visca_parse_pos_reply (addr, p, n, nib, &pan, &tilt) != CS_OK) {
      c->fb.n_bad++;
      return;
    }
    got_axis (c, 0, pan / pu);
    got_axis (c, 1, tilt / tu);
    return;
  }
  c->fb.n_bad++;
}

static bool
parse_visca (cs_ptz_client *c)
{
  size_t i = 0;
  while (i < c->len && c->buf[i] != 0xFF)
    i++;
  if (i == c->len) {
    if (c->len > CS_VISCA_MAX_PACKET) {   /* no terminator in sight: junk */
      c->fb.n_bad++;
      c->len = 0;
    }
    return false;
  }
  if (i + 1 > CS_VISCA_MAX_PACKET)
    c->fb.n_bad++;
  else
    visca_packet (c, c->buf, i + 1);
  consume (c, i + 1);
  return true;
}

static bool
parse_visca_ip (cs_ptz_client *c)
{
  if (c->len > 0 && (c->buf[0] & 0xF0) == 0x90)
    return parse_visca (c);                /* a bare VISCA reply, without the header */
  if (c->len < CS_VISCA_IP_HEADER)
    return false;
  uint16_t t = (uint16_t) ((c->buf[0] << 8) | c->buf[1]);
  size_t l = (size_t) ((c->buf[2] << 8) | c->buf[3]);
  if (!visca_ip_type_known (t) || l < 1 || l > 16) {
    c->fb.n_bad++;
    consume (c, 1);
    return true;
  }
  if (c->len < CS_VISCA_IP_HEADER + l)
    return false;
  const uint8_t *pl = c->buf + CS_VISCA_IP_HEADER;
  if (t == 0x0201 && l == 2 && pl[0] == 0x0F && (pl[1] == 0x01 || pl[1] == 0x02)) {
    /* Control errors: the camera expected another sequence number (send a reset,
     * cs_ptz_client_encode_resync), or could not make sense of the message. */
    set_error (c, 0x0F00 | pl[1], pl[1] == 0x01 ? "VISCA-IP: sequence number error" :
        "VISCA-IP: message error");
    if (pl[1] == 0x01)
      c->want_resync = true;
  } else if (t == 0x0201) {
    c->fb.n_acks++;                        /* control reply (sequence reset) */
  } else if ((pl[0] & 0xF0) == 0x90 || pl[0] == 0x88) {
    visca_packet (c, pl, l);               /* a reply, whatever type the camera put */
  } else {
    c->fb.n_bad++;
  }
  consume (c, CS_VISCA_IP_HEADER + l);
  return true;
}

static bool
parse_flir (cs_ptz_client *c)
{
  size_t i = 0;
  while (i < c->len && c->buf[i] != '\n')
    i++;
  if (i == c->len) {
    if (c->len >= CLIENT_BUF - 1) {        /* an endless line: junk */
      c->fb.n_bad++;
      c->len = 0;
    }
    return false;
  }
  size_t l = i;
  while (l > 0 && c->buf[l - 1] == '\r')
    l--;
  if (l > 0) {
    bool ok, hv;
    double v;
    if (cs_flir_parse_reply ((const char *) c->buf, l, &ok, &hv, &v) != CS_OK) {
      c->fb.n_bad++;
    } else {
      expect_kind k;
      bool have = expect_pop (c, &k);
      if (!ok) {
        const char *m = memchr (c->buf, '!', l);
        size_t off = m ? (size_t) (m - (const char *) c->buf) + 1 : l;
        while (off < l && c->buf[off] == ' ')
          off++;
        char t[64];
        snprintf (t, sizeof t, "PTU: %.*s", (int) (l - off), (const char *) c->buf + off);
        set_error (c, 0, t);
      } else if (!have || k == EXP_ACK) {
        c->fb.n_acks++;
      } else if (!hv) {
        c->fb.n_bad++;                     /* a query answered without a value */
      } else if (k == EXP_PAN || k == EXP_TILT) {
        if (fabs (v) > 2e9 || v != floor (v))
          c->fb.n_bad++;
        else
          got_axis (c, k == EXP_PAN ? 0 : 1, cs_flir_counts_to_deg ((int32_t) v,
                  k == EXP_PAN ? c->cfg.flir_pan_res : c->cfg.flir_tilt_res));
      } else if (v > 0 && v < 1e6) {
        if (k == EXP_PAN_RES)
          c->cfg.flir_pan_res = v;
        else
          c->cfg.flir_tilt_res = v;
      } else {
        c->fb.n_bad++;
      }
    }
  }
  consume (c, i + 1);
  return true;
}

static bool
parse_maestro (cs_ptz_client *c)
{
  if (c->e_len == 0) {
    if (c->len > 0) {
      c->fb.n_bad += (unsigned) c->len;    /* nothing asked: unexpected bytes */
      c->len = 0;
    }
    return false;
  }
  if (c->len < 2)
    return false;
  uint16_t q = (uint16_t) (c->buf[0] | (c->buf[1] << 8));
  expect_kind k;
  expect_pop (c, &k);
  consume (c, 2);
  if (q > 16383 || (k != EXP_PAN && k != EXP_TILT)) {
    c->fb.n_bad++;
    return true;
  }
  const cs_maestro_channel *ch = k == EXP_PAN ? &c->cfg.maestro_pan : &c->cfg.maestro_tilt;
  got_axis (c, k == EXP_PAN ? 0 : 1, cs_maestro_qus_to_deg (ch, q));
  return true;
}

/* The first occurrence of the NUL-terminated needle in p[0, n), or NULL. */
static const char *
find (const char *p, size_t n, const char *needle)
{
  return memmem (p, n, needle, strlen (needle));
}

/* The value of attribute name="…" of the first element tag at or after p whose local
 * name is `elem` (any namespace prefix), within p[0, n). */
static bool
xml_attr (const char *p, size_t n, const char *elem, const char *name, double *v)
{
  const char *end = p + n;
  char pat[64];
  snprintf (pat, sizeof pat, "%s ", elem);
  for (const char *q = find (p, n, pat); q; q = find (q + 1, (size_t) (end - q - 1), pat)) {
    if (q == p || (q[-1] != '<' && q[-1] != ':'))
      continue;                             /* part of another name */
    const char *close = find (q, (size_t) (end - q), ">");
    if (!close)
      return false;
    char an[40];
    snprintf (an, sizeof an, " %s=\"", name);
    const char *a = find (q, (size_t) (close - q), an);
    if (!a)
      return false;
    a += strlen (an);
    char num[40];
    size_t k = 0;
    while (a + k < close && a[k] != '"' && k < sizeof num - 1) {
      num[k] = a[k];
      k++;
    }
    num[k] = '\0';
    char *e = NULL;
    const double d = strtod (num, &e);
    if (k == 0 || e != num + k || !isfinite (d))
      return false;
    *v = d;
    return true;
  }
  return false;
}

/* A position beyond this is not in the generic space (±1): malformed for us. */
#define ONVIF_MAX_GENERIC 1.5

/* One ONVIF reply envelope (the body the HTTP link delivered): a GetStatus reply
 * gives the pose, a Fault an error, anything else an acknowledgement. */
static bool
parse_onvif (cs_ptz_client *c)
{
  size_t ws = 0;
  while (ws < c->len && (c->buf[ws] == ' ' || c->buf[ws] == '\n' || c->buf[ws] == '\r' ||
          c->buf[ws] == '\t'))
    ws++;
  consume (c, ws);                          /* between envelopes: not malformed */
  const char *b = (const char *) c->buf;
  size_t end = 0;
  for (const char *q = find (b, c->len, "Envelope>"); q;
      q = find (q + 1, c->len - (size_t) (q + 1 - b), "Envelope>")) {
    const char *lt = q;
    while (lt > b && *lt != '<')
      lt--;
    if (*lt == '<' && lt[1] == '/') {
      end = (size_t) (q - b) + strlen ("Envelope>");
      break;
    }
  }
  if (end == 0) {
    if (c->len > 0 && !find (b, c->len, "<")) {
      c->fb.n_bad += (unsigned) c->len;    /* not XML at all */
      c->len = 0;
    }
    return false;
  }
  const char *fault = find (b, end, "Fault>");
  if (fault) {
    char text[64] = "ONVIF fault";
    const char *t = find (b, end, "Text");
    const char *gt = t ? find (t, (size_t) (b + end - t), ">") : NULL;
    if (gt) {
      size_t k = 0;
      const char *u = gt + 1;
      while (u + k < b + end && u[k] != '<' && k < sizeof text - 1) {
        text[k] = u[k];
        k++;
      }
      text[k] = '\0';
    }
    set_error (c, 0, text);
  } else if (find (b, end, "GetStatusResponse")) {
    const char *pos = find (b, end, "Position");
    double x, y;
    if (pos && xml_attr (pos, (size_t) (b + end - pos), "PanTilt", "x", &x) &&
        xml_attr (pos, (size_t) (b + end - pos), "PanTilt", "y", &y) &&
        fabs (x) <= ONVIF_MAX_GENERIC && fabs (y) <= ONVIF_MAX_GENERIC) {
      got_axis (c, 0, x * c->cfg.onvif_pan_range);
      got_axis (c, 1, y * c->cfg.onvif_tilt_range);
    } else {
      c->fb.n_bad++;
    }
  } else {
    c->fb.n_acks++;
  }
  consume (c, end);
  return true;
}

cs_status
cs_ptz_client_feed (cs_ptz_client *c, const uint8_t *in, size_t n)
{
  if (!c || (!in && n))
    return CS_ERR_ARG;
  while (n > 0) {
    size_t take = CLIENT_BUF - c->len;
    if (take > n)
      take = n;
    memcpy (c->buf + c->len, in, take);
    c->len += take;
    in += take;
    n -= take;
    for (;;) {
      bool more;
      switch (c->cfg.protocol) {
        case CS_PTZ_PELCO_D:
        case CS_PTZ_PELCO_P:
          more = parse_pelco (c);
          break;
        case CS_PTZ_VISCA:
          more = parse_visca (c);
          break;
        case CS_PTZ_VISCA_IP:
          more = parse_visca_ip (c);
          break;
        case CS_PTZ_FLIR_PTU:
          more = parse_flir (c);
          break;
        case CS_PTZ_ONVIF:
          more = parse_onvif (c);
          break;
        case CS_PTZ_MAESTRO:
        default:
          more = parse_maestro (c);
          break;
      }
      if (!more)
        break;
    }
    if (c->len == CLIENT_BUF) {            /* only an ONVIF reply larger than the buffer */
      c->fb.n_bad++;
      c->len = 0;
    }
  }
  return CS_OK;
}

void
cs_ptz_client_feedback (const cs_ptz_client *c, cs_ptz_feedback *fb, uint32_t *pose_seq)
{
  if (!c)
    return;
  if (fb)
    *fb = c->fb;
  if (pose_seq)
    *pose_seq = c->pose_seq;
}

const cs_ptz_config *
cs_ptz_client_config (const cs_ptz_client *c)
{
  return c ? &c->cfg : NULL;
}
