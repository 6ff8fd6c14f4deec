/* colorservo — the pan-tilt command stream (`application/x-pan-tilt`).
 *
 * targetservo's `control` pad emits one command per buffer as one line of ASCII text,
 * so a file written by filesink is readable, diffable and can be replayed by filesrc
 * (pantiltsink reassembles lines from arbitrary chunks):
 *
 *   PTC1 seq=<u32> t=<seconds> mode=<abs|rel|vel|stop|home> pan=<deg> tilt=<deg>
 *        pan_rate=<deg/s> tilt_rate=<deg/s>\n
 *
 * (one line; fields separated by single spaces, in this order; numbers in C locale.)
 * mode=abs: go to (pan, tilt) with at most (pan_rate, tilt_rate) (0 = head's default);
 * mode=rel: move by (pan, tilt); mode=vel: turn at (pan_rate, tilt_rate), pan/tilt
 * ignored; stop and home take no values (written as 0). `t` is the stream time of the
 * video frame the command was computed from (seconds, −1 when unknown).
 */
#ifndef COLORSERVO_PTCMD_H
#define COLORSERVO_PTCMD_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_PTCMD_MAX_LINE 160   /* longest line the formatter writes, incl. '\n' */

typedef enum {
  CS_PTCMD_ABS = 0,
  CS_PTCMD_REL,
  CS_PTCMD_VEL,
  CS_PTCMD_STOP,
  CS_PTCMD_HOME,
} cs_ptcmd_mode;

typedef struct {
  uint32_t seq;
  double t;              /* s, or −1 */
  cs_ptcmd_mode mode;
  double pan, tilt;      /* deg */
  double pan_rate, tilt_rate;  /* deg/s */
} cs_ptcmd;

const char *cs_ptcmd_mode_name (cs_ptcmd_mode m);

/* Writes one line (with '\n', NUL-terminated) into buf of size len ≥ CS_PTCMD_MAX_LINE.
 * Returns the line length, or a negative cs_status (CS_ERR_ARG for non-finite values). */
int cs_ptcmd_format (const cs_ptcmd *cmd, char *buf, size_t len);

/* Parses one line (with or without the trailing '\n'; len bytes, need not be NUL-
 * terminated). Strict: unknown keys, missing fields, non-finite numbers, junk → 
 * CS_ERR_FORMAT; a different version tag → CS_ERR_VERSION. */
cs_status cs_ptcmd_parse (const char *line, size_t len, cs_ptcmd *out);

#ifdef __cplusplus
}
#endif
#endif
