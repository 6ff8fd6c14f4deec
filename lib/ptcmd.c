/* colorservo — pan-tilt command line format; see colorservo/ptcmd.h. */
#include "colorservo/ptcmd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const mode_names[] = { "abs", "rel", "vel", "stop", "home" };

const char *
cs_ptcmd_mode_name (cs_ptcmd_mode m)
{
  if ((int) m < 0 || m > CS_PTCMD_HOME)
    return "invalid";
  return mode_names[m];
}

int
cs_ptcmd_format (const cs_ptcmd *c, char *buf, size_t len)
{
  if (!c || !buf || len < CS_PTCMD_MAX_LINE || (int) c->mode < 0 || c->mode > CS_PTCMD_HOME)
    return CS_ERR_ARG;
  if (!isfinite (c->t) || !isfinite (c->pan) || !isfinite (c->tilt) ||
      !isfinite (c->pan_rate) || !isfinite (c->tilt_rate))
    return CS_ERR_ARG;
  /* Values beyond ±1e6 are never meaningful angles; refusing them bounds the line. */
  if (fabs (c->t) > 1e9 || fabs (c->pan) > 1e6 || fabs (c->tilt) > 1e6 ||
      fabs (c->pan_rate) > 1e6 || fabs (c->tilt_rate) > 1e6)
    return CS_ERR_ARG;
  int n = snprintf (buf, len,
      "PTC1 seq=%u t=%.6f mode=%s pan=%.4f tilt=%.4f pan_rate=%.4f tilt_rate=%.4f\n",
      (unsigned) c->seq, c->t, mode_names[c->mode], c->pan, c->tilt,
      c->pan_rate, c->tilt_rate);
  if (n < 0 || (size_t) n >= len)
    return CS_ERR_ARG;
  return n;
}

/* Parses "key=<number>" at *p, advancing past it and one following space. */
static bool
parse_field (const char **p, const char *end, const char *key, double *out)
{
  size_t klen = strlen (key);
  if ((size_t) (end - *p) < klen + 2 || memcmp (*p, key, klen) != 0 || (*p)[klen] != '=')
    return false;
  const char *s = *p + klen + 1;
  char tmp[48];
  size_t n = 0;
  while (s + n < end && s[n] != ' ' && n < sizeof tmp - 1) {
    tmp[n] = s[n];
    n++;
  }
  if (n == 0 || n == sizeof tmp - 1)
    return false;
  tmp[n] = '\0';
  for (size_t i = 0; i < n; i++)         /* plain decimal only: no hex, inf, nan */
    if (!strchr ("0123456789+-.eE", tmp[i]))
      return false;
  char *stop = NULL;
  double v = strtod (tmp, &stop);
  if (stop != tmp + n || !isfinite (v))
    return false;
  *out = v;
  s += n;
  if (s < end && *s == ' ')
    s++;
  *p = s;
  return true;
}

cs_status
cs_ptcmd_parse (const char *line, size_t len, cs_ptcmd *out)
{
  if (!line || !out)
    return CS_ERR_ARG;
  const char *end = line + len;
  if (len > 0 && end[-1] == '\n')
    end--;
  if (end > line && end[-1] == '\r')
    end--;
  if ((size_t) (end - line) >= CS_PTCMD_MAX_LINE * 2)
    return CS_ERR_FORMAT;
  for (const char *q = line; q < end; q++)
    if (*q < 0x20 || *q > 0x7e)
      return CS_ERR_FORMAT;

  const char *p = line;
  if (end - p < 5 || memcmp (p, "PTC", 3) != 0)
    return CS_ERR_FORMAT;
  if (memcmp (p, "PTC1 ", 5) != 0)
    return (p[3] >= '0' && p[3] <= '9') ? CS_ERR_VERSION : CS_ERR_FORMAT;
  p += 5;

  cs_ptcmd c = {0};
  double seq;
  if (!parse_field (&p, end, "seq", &seq) || seq < 0 || seq > 4294967295.0 ||
      seq != floor (seq))
    return CS_ERR_FORMAT;
  c.seq = (uint32_t) seq;
  if (!parse_field (&p, end, "t", &c.t))
    return CS_ERR_FORMAT;

  if (end - p < 6 || memcmp (p, "mode=", 5) != 0)
    return CS_ERR_FORMAT;
  p += 5;
  int mode = -1;
  for (int i = 0; i <= CS_PTCMD_HOME; i++) {
    size_t ml = strlen (mode_names[i]);
    if ((size_t) (end - p) >= ml + 1 && memcmp (p, mode_names[i], ml) == 0 && p[ml] == ' ') {
      mode = i;
      p += ml + 1;
      break;
    }
  }
  if (mode < 0)
    return CS_ERR_FORMAT;
  c.mode = (cs_ptcmd_mode) mode;

  if (!parse_field (&p, end, "pan", &c.pan) || !parse_field (&p, end, "tilt", &c.tilt) ||
      !parse_field (&p, end, "pan_rate", &c.pan_rate) ||
      !parse_field (&p, end, "tilt_rate", &c.tilt_rate) || p != end)
    return CS_ERR_FORMAT;
  *out = c;
  return CS_OK;
}
