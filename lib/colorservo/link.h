/* colorservo — byte transports to a pan-tilt head.
 *
 * A cs_link is one of
 *   - a serial port through libserialport ("/dev/ttyUSB0", "COM3"): baud, parity,
 *     data bits, stop bits, no flow control;
 *   - a TCP client, "tcp://host:port" (raw bytes, as ser2net or a FLIR E-series PTU);
 *   - a UDP socket connected to "udp://host:port" (VISCA over IP);
 *   - HTTP, "http://host:port/path" (an ONVIF camera's PTZ service): every write is
 *     one request, POST path with the bytes as its body (Content-Type
 *     application/soap+xml), on a connection of its own (Connection: close, as
 *     HTTP/1.0 servers need), and returns once the reply is in; the reply's body is
 *     what the next reads return. A reply that is not 2xx and holds no SOAP envelope
 *     is CS_ERR_IO ("HTTP 404"); a refused or reset connection CS_ERR_LINK. Opening
 *     checks that the server accepts a connection. An exchange is not cut short by
 *     cs_link_interrupt (a half-sent request would be lost anyway): it ends within
 *     the write's timeout (plus the connect timeout), and the interrupt applies to
 *     the next wait.
 * Every wait is bounded: connect, write and read take a timeout in milliseconds
 * (≥ 1; 0 for read/write means "do not wait"), implemented with non-blocking I/O and
 * poll(). cs_link_interrupt() wakes any wait from another thread (an element's unlock).
 * libserialport's own blocking calls are never used with timeout 0 (which waits
 * forever): the port's file descriptor is polled instead.
 *
 * Errors are cs_status codes; cs_link_error() gives the last message in English,
 * including the system's or libserialport's text ("open /dev/ttyUSB9: No such file or
 * directory"). A cs_link is used from one thread at a time, except cs_link_interrupt.
 */
#ifndef COLORSERVO_LINK_H
#define COLORSERVO_LINK_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  CS_LINK_SERIAL = 0,
  CS_LINK_TCP,
  CS_LINK_UDP,
  CS_LINK_HTTP,
} cs_link_kind;

typedef enum {
  CS_PARITY_NONE = 0,
  CS_PARITY_ODD,
  CS_PARITY_EVEN,
} cs_link_parity;

typedef struct {
  const char *device;      /* serial path, "tcp://host:port", "udp://host:port" or
                              "http://host:port/path" (copied) */
  int baud;                /* serial: 50..4000000 (standard rates), default 9600 */
  cs_link_parity parity;
  int data_bits;           /* 5..8 */
  int stop_bits;           /* 1 or 2 */
  int connect_timeout_ms;  /* TCP connect bound, 1..60000 */
} cs_link_config;

typedef struct cs_link cs_link;

/* 9600 8N1, 2000 ms connect timeout, device NULL. */
void cs_link_config_default (cs_link_config *cfg);
/* Parses cfg->device: kind, and for TCP/UDP/HTTP host and port (host ≤ 255 chars,
 * port 1..65535; HTTP: port 80 when absent, a path < 512 chars without spaces or
 * control characters, "/" when absent). CS_ERR_ARG for a malformed address or bad
 * serial settings. */
cs_status cs_link_config_check (const cs_link_config *cfg, cs_link_kind *kind);

/* Opens the link (connects TCP within the timeout). On failure *out is NULL and, when
 * err/errlen are given, err receives the message. CS_ERR_ARG (bad config),
 * CS_ERR_IO (open/connect failed: no such port, refused, …), CS_ERR_TIMEOUT
 * (connect timeout), CS_ERR_UNSUPPORTED (serial without libserialport). */
cs_status cs_link_open (const cs_link_config *cfg, cs_link **out, char *err,
    size_t errlen);
/* Closes and frees. NULL is a no-op. */
void cs_link_close (cs_link *l);
/* Closes the transport and opens it again with the same configuration. */
cs_status cs_link_reopen (cs_link *l);
cs_link_kind cs_link_get_kind (const cs_link *l);
/* Writes all n bytes within timeout_ms (UDP: one datagram). CS_ERR_TIMEOUT when the
 * peer does not take them in time (*written, if given, says how many went out),
 * CS_ERR_LINK when the peer closed / the link is down, CS_ERR_STATE if interrupted. */
cs_status cs_link_write (cs_link *l, const uint8_t *buf, size_t n, int timeout_ms,
    size_t *written);
/* Reads what is available (up to cap bytes), waiting at most timeout_ms for the first
 * byte. *got = 0 with CS_ERR_TIMEOUT when nothing came; CS_ERR_LINK when the peer
 * closed; CS_ERR_STATE if interrupted. UDP: one datagram per call (truncated to cap). */
cs_status cs_link_read (cs_link *l, uint8_t *buf, size_t cap, size_t *got,
    int timeout_ms);
/* Bytes written but not yet on their way to the peer: TCP, what the socket has not
 * sent yet (SIOCOUTQNSD: it grows when the peer stops reading and its window closes);
 * serial, the OS output queue; UDP, 0 (a datagram goes at once or not at all).
 * CS_ERR_LINK when closed, CS_ERR_UNSUPPORTED when the system cannot tell. */
cs_status cs_link_pending (cs_link *l, size_t *bytes);
/* Discards unread input (serial: flushes the OS buffer too). */
void cs_link_drain (cs_link *l);
/* Wakes a wait in cs_link_write/read in another thread, which returns CS_ERR_STATE;
 * the flag stays set until cs_link_clear_interrupt, and while it is set every wait
 * returns at once (a write that can proceed without waiting still writes; a read
 * returns CS_ERR_STATE). Async-signal-safe. */
void cs_link_interrupt (cs_link *l);
void cs_link_clear_interrupt (cs_link *l);
/* The last error message (static storage of the link; "" when none). */
const char *cs_link_error (const cs_link *l);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_LINK_H */
