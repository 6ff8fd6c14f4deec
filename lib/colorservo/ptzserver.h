/* colorservo — the head side of the pan-tilt protocols: decode what a controller
 * sends, drive a simulated head (colorservo/head.h), answer its queries.
 *
 * Two layers:
 *  - cs_ptz_server: a pure byte-stream machine. Feed it received bytes in any
 *    chunking; complete commands are applied to the head (goto/rel/move/stop/home) and
 *    the protocol's replies (position replies, VISCA ack + completion, PTU "*" lines,
 *    Maestro position words) are produced in order. No I/O, no threads.
 *  - cs_ptz_serve: a loopback (127.0.0.1) TCP or UDP endpoint around a server, driven
 *    either by the caller (cs_ptz_serve_step, poll-based with a bounded timeout) or by
 *    its own thread (cs_ptz_serve_start). This is what the `pantiltsimsrc` element and
 *    the `colorservo-ptu-sim` tool embed, so `pantiltsink` drives them as hardware.
 *
 * What each protocol's server answers (wire formats and where the simulated heads
 * differ from the documents: colorservo/ptz.h, "Specifications and the field")
 *   Pelco-D/P: 0x4B/0x4D set pan/tilt (each applied with the other axis' current
 *     setpoint), cmd2 direction bits + speeds → velocity (speed code · max_rate / 0x3F;
 *     left+right or up+down together: that axis still), no pan-tilt bit → stop,
 *     0x51/0x53 → 0x59/0x5B replies; presets 0x03 set / 0x05 clear / 0x07 go to
 *     (data2 = preset 0..255, the head's pose at "set"; an unset preset does nothing);
 *     auxiliaries 0x09/0x0B and other extended commands are logged and ignored.
 *     Pelco-D address 0xFF is a broadcast: executed, queries not answered. Frames for
 *     another address are ignored, frames with a bad checksum dropped (counted in
 *     n_bad; resync on the next sync byte). No reply to set commands.
 *   VISCA (and VISCA over IP): absolute, relative, drive, home/reset, IF_Clear, power
 *     on/off, memory (preset) set/recall/reset 04 3F; commands → y0 41 FF then y0 51 FF
 *     (executed at once, so always socket 1), IF_Clear → y0 50 FF, cancel 2s → y0 6s 05
 *     (no socket); inquiries 09 06 12 position, 09 06 11 top speeds, 09 04 00 power (on),
 *     09 04 47 zoom (0: no lens); other camera commands 01 04 … → y0 61 41 FF (not
 *     executable); anything else well-formed → y0 60 02 FF (syntax error). Broadcasts:
 *     address set 88 30 0w → 88 30 0(w+1), IF_Clear 88 01 00 01 passed on.
 *     Over IP: payload types 0x0100 and 0x0110 both carry commands and inquiries
 *     (the packet says which), replies under 0x0111 with the request's sequence number;
 *     control 0x0200 01 (sequence reset) → 0x0201 01; a bare VISCA packet (no header)
 *     is answered bare; replies sent to the head are dropped; other payload types →
 *     0x0201 0F 02 (abnormality in message). Sequence numbers are not checked.
 *   FLIR PTU: PP/TP/PO/TO/PS/TS/H/HP/HT/CI/CV/R/PR/TR/PN/PX/TN/TX/EE/ED/FT/FV/E/A/I/S/V
 *     and queries PP/TP/PS/TS; each command answered with "*" or "* <value>", unknown
 *     ones with "! Illegal command", positions beyond the head's range with
 *     "! Maximum allowable Pan position is N" (not executed). With echo on (EE) each
 *     reply line starts with its command; verbose (FV) query replies are in words
 *     ("* Current Pan position is 1234"). Lines end "\r\n". Positions in PS/TS speed
 *     mode CV are velocities (counts/s).
 *   Maestro: compact protocol and Pololu protocol (AA 0C cmd&7F …; other device numbers
 *     ignored): 0x84 targets (per configured channel; target 0 = pulses off: the axis
 *     holds), 0x9F multiple targets, 0x87/0x89 speed/accel (logged; the simulated head
 *     keeps its own rate limits), 0xA2 home (0°), 0x90 → 2-byte position in quarter-µs,
 *     0x93 moving state, 0xA1 errors (none).
 *
 * Thread-safety: a cs_ptz_server and its head are not locked. When a cs_ptz_serve
 * thread runs (cs_ptz_serve_start), touch the head only between cs_ptz_serve_lock()
 * and cs_ptz_serve_unlock().
 */
#ifndef COLORSERVO_PTZSERVER_H
#define COLORSERVO_PTZSERVER_H

#include "colorservo/common.h"
#include "colorservo/head.h"
#include "colorservo/ptz.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cs_ptz_server cs_ptz_server;

typedef struct {
  unsigned n_commands;   /* motion commands applied to the head */
  unsigned n_queries;    /* queries answered */
  unsigned n_bad;        /* frames/lines rejected (checksum, framing, address, junk) */
  size_t n_bytes;        /* bytes fed in total */
  size_t n_reply_dropped;  /* reply bytes dropped because nobody took them */
} cs_ptz_server_stats;

/* Creates a server speaking cfg->protocol (cfg copied; only cfg->address is answered,
 * plus VISCA broadcast 0x88). `head` is borrowed: it must outlive the server.
 * CS_ERR_ARG: NULL pointers or an invalid cfg (cs_ptz_config_validate);
 * CS_ERR_UNSUPPORTED for CS_PTZ_ONVIF (the simulated heads speak the byte protocols;
 * the ONVIF client is tested against a third-party ONVIF camera, tests/interop). */
cs_status cs_ptz_server_create (const cs_ptz_config *cfg, cs_head *head,
    cs_ptz_server **out);
/* NULL is a no-op. Does not destroy the head. */
void cs_ptz_server_destroy (cs_ptz_server *s);
/* Drops partially received input and pending replies (a new connection). */
void cs_ptz_server_reset (cs_ptz_server *s);

/* Decodes n received bytes (in may be NULL when n == 0), applies complete commands to
 * the head, and copies up to cap bytes of replies (all pending ones, in order) into
 * reply; *reply_len gets the count (reply may be NULL when cap == 0; replies that do not
 * fit stay pending for the next call or cs_ptz_server_take_reply; more than 4096
 * pending bytes drops the oldest, counted in n_reply_dropped).
 * For VISCA over IP each call must carry whole datagrams (header + payload).
 * Returns CS_OK (malformed input is skipped and counted, never an error), CS_ERR_ARG
 * for NULL pointers. */
cs_status cs_ptz_server_feed (cs_ptz_server *s, const uint8_t *in, size_t n,
    uint8_t *reply, size_t cap, size_t *reply_len);
/* Copies out pending replies without feeding input. */
cs_status cs_ptz_server_take_reply (cs_ptz_server *s, uint8_t *reply, size_t cap,
    size_t *reply_len);
/* Optional log: one CS_LOG_INFO line per decoded command ("goto pan=… tilt=…",
 * "query", …), CS_LOG_WARNING for rejected input. fn NULL disables. */
void cs_ptz_server_set_log (cs_ptz_server *s, cs_log_fn fn, void *user_data);
void cs_ptz_server_get_stats (const cs_ptz_server *s, cs_ptz_server_stats *st);
cs_head *cs_ptz_server_head (cs_ptz_server *s);
const cs_ptz_config *cs_ptz_server_config (const cs_ptz_server *s);

/* ---- loopback serving helper ------------------------------------------------------ */

/* One controller at a time. While the current one is active — it has sent at least
 * twice (a stream of commands or queries, not a one-shot tool), the last time within
 * CS_PTZ_SERVE_TAKEOVER_S seconds — a second one is refused: a new TCP connection is
 * closed at once, a datagram from another sender is dropped unanswered; each refusal
 * is counted and said through the log callback (once per refused sender for UDP). A
 * controller that has gone quiet that long (or closed, or sent only once) is replaced
 * by the new one, so a controller that reconnects after a fault takes over. */
#define CS_PTZ_SERVE_TAKEOVER_S 2.0

typedef enum {
  CS_PTZ_SERVE_TCP = 0,  /* one client at a time (see above) */
  CS_PTZ_SERVE_UDP,      /* replies go to the current controller */
} cs_ptz_serve_transport;

typedef struct {
  cs_ptz_serve_transport transport;
  int port;              /* 0..65535; 0 = any free port (cs_ptz_serve_port) */
  bool step_head;        /* advance the head by the monotonic clock on each step/loop */
  /* A loopback address "127.x.y.z" to bind, NULL = "127.0.0.1". Another one lets a
   * client on this machine bind the head's port for itself (visca-over-ip binds its
   * inquiry socket to the camera's port, 52381) and still reach the head. */
  const char *host;
} cs_ptz_serve_config;

typedef struct cs_ptz_serve cs_ptz_serve;

/* Binds host:port (SO_REUSEADDR, so a restarted server gets its port back).
 * `server` is borrowed. CS_ERR_ARG for bad arguments (host not an IPv4 loopback
 * address), CS_ERR_IO when the socket cannot be created or bound (errno kept).
 * UDP datagrams whose source is the endpoint's own address (a client bound to the
 * head's port on this machine sends from it, and the replies to such a client come
 * back to the endpoint) are decoded but never answered, so no reply loops. */
cs_status cs_ptz_serve_create (const cs_ptz_serve_config *cfg, cs_ptz_server *server,
    cs_ptz_serve **out);
/* Stops the thread if running, closes sockets. NULL is a no-op. */
void cs_ptz_serve_destroy (cs_ptz_serve *sv);
/* The bound port (useful with port 0). */
int cs_ptz_serve_port (const cs_ptz_serve *sv);
/* One round: waits at most timeout_ms (0..10000) for activity, accepts, reads, feeds
 * the server and writes its replies (non-blocking; a client that does not read gets
 * its replies dropped, never a stall). CS_ERR_STATE while the thread runs. */
cs_status cs_ptz_serve_step (cs_ptz_serve *sv, int timeout_ms);
/* Runs cs_ptz_serve_step(…, 10 ms) in a background thread until stop/destroy. */
cs_status cs_ptz_serve_start (cs_ptz_serve *sv);
/* Stops the thread (returns within ~20 ms); sockets stay open. No-op if not running. */
void cs_ptz_serve_stop (cs_ptz_serve *sv);
/* Guard for head/server access from other threads while the thread runs. */
void cs_ptz_serve_lock (cs_ptz_serve *sv);
void cs_ptz_serve_unlock (cs_ptz_serve *sv);
/* Drops the current TCP client (tests of reconnection); no-op for UDP. */
void cs_ptz_serve_drop_client (cs_ptz_serve *sv);
/* Number of TCP connections accepted so far (UDP: distinct sender changes). */
unsigned cs_ptz_serve_n_connections (const cs_ptz_serve *sv);
/* Second controllers refused so far (TCP connections closed, UDP datagrams dropped). */
unsigned cs_ptz_serve_n_refused (const cs_ptz_serve *sv);
/* Where refusals are said (CS_LOG_WARNING, from the serving thread); NULL: nowhere.
 * Set before cs_ptz_serve_start. */
void cs_ptz_serve_set_log (cs_ptz_serve *sv, cs_log_fn fn, void *user_data);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_PTZSERVER_H */
