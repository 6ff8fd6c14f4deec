/* colorservo — the soft-limit guard of a pan-tilt command stream.
 *
 * Every request about to go to a head passes cs_ptguard_filter, which rewrites it so
 * that no request ever sent commands a pose outside [pan_min, pan_max] ×
 * [tilt_min, tilt_max], whether or not the head has ever reported where it is:
 *
 *   GOTO (p*, r)  → GOTO (clamp(p*), min(|r|, v_top))       (r = 0: v_top)
 *   REL  Δ        → GOTO (clamp(c + Δ), v_top)               c: the commanded pose
 *   MOVE ω        → GOTO (ω > 0 ? max : ω < 0 ? min : p̂, min(|ω|, v_top)) per axis
 *   HOME          → GOTO (clamp(0, 0), v_top)   (a head's own home need not be 0, 0)
 *   STOP          → STOP with pan/tilt = clamp(p̂) (protocols that stop by a target)
 *   QUERY         → unchanged (starts the reply watchdog)
 *
 * A velocity thus becomes a position move to the limit in its direction at its rate:
 * the head stops at the soft limit by itself, without the guard having to be called
 * again in time, and without knowing where the head started.
 *
 * The pose p̂ is dead-reckoned from the requests sent, within the head's top speed:
 * per axis, after a request at t₀ that commands the target c at rate r,
 *
 *   p̂(t) = p̂(t₀) + clamp(c − p̂(t₀), −r·(t − t₀), r·(t − t₀)),   r ≤ v_top,
 *
 * and a position report sets p̂ to the reported pose (the head goes on towards c).
 * Until the first report (after create, reset or relink) p̂ starts at the anchor:
 * the commanded pose if one was sent, else home (0, 0) clamped to the limits.
 *
 * Reply watchdog: a query sent while none is outstanding starts a clock; a report
 * stops it. cs_ptguard_check returns CS_ERR_TIMEOUT once a query has gone unanswered
 * for reply_timeout seconds: the caller treats the link as faulty.
 *
 * Times are seconds on any monotonic clock (non-decreasing across calls); angles
 * degrees; rates deg/s. The guard never prints and does no I/O.
 */
#ifndef COLORSERVO_PTGUARD_H
#define COLORSERVO_PTGUARD_H

#include "colorservo/common.h"
#include "colorservo/ptz.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double pan_min, pan_max;      /* soft limits, deg (finite, min ≤ max) */
  double tilt_min, tilt_max;
  double pan_top_rate;          /* the head's top speed, deg/s (finite, > 0) */
  double tilt_top_rate;
  double reply_timeout;         /* s: an unanswered query is a fault after it; 0 = never */
} cs_ptguard_config;

typedef struct {
  double pan, tilt;             /* dead-reckoned (or reported) pose p̂ at t, deg */
  double cmd_pan, cmd_tilt;     /* the pose commanded last (the anchor before any) */
  bool known;                   /* a report arrived since create/reset/relink */
} cs_ptguard_pose;

typedef struct cs_ptguard cs_ptguard;

/* Limits ±170° / ±60°, 60 deg/s top speed, 3 s reply timeout. */
void cs_ptguard_config_default (cs_ptguard_config *cfg);

/* CS_ERR_ARG for a configuration outside the ranges above. */
cs_status cs_ptguard_create (const cs_ptguard_config *cfg, cs_ptguard **out);
void cs_ptguard_destroy (cs_ptguard *g);
/* Forgets everything: pose unknown, p̂ = anchor = home clamped, no query outstanding. */
void cs_ptguard_reset (cs_ptguard *g);
/* New limits, speeds or timeout (e.g. properties changed while running); they apply
 * to the next request filtered. CS_ERR_ARG (and nothing changes) when invalid. */
cs_status cs_ptguard_configure (cs_ptguard *g, const cs_ptguard_config *cfg);

/* Rewrites *req (see the table above) and dead-reckons it as sent at time t.
 * CS_ERR_ARG for NULL, a non-finite value or an unknown type (req unchanged). */
cs_status cs_ptguard_filter (cs_ptguard *g, double t, cs_ptz_request *req);
/* The head reported (pan, tilt) at time t. CS_ERR_ARG for non-finite values. */
cs_status cs_ptguard_report (cs_ptguard *g, double t, double pan, double tilt);
/* The link was (re)opened at t: the head may have been moved or power-cycled, so the
 * pose is unknown again (p̂ and the commanded pose are kept as the anchor), and no
 * query is outstanding. */
void cs_ptguard_relink (cs_ptguard *g, double t);
/* CS_ERR_TIMEOUT when a query has been outstanding for more than reply_timeout at t
 * (never when reply_timeout = 0), else CS_OK. */
cs_status cs_ptguard_check (const cs_ptguard *g, double t);
/* The pose at time t. */
void cs_ptguard_get_pose (const cs_ptguard *g, double t, cs_ptguard_pose *out);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_PTGUARD_H */
