/* colorservo — serial / TCP / UDP byte transports; see colorservo/link.h. */
#define _GNU_SOURCE
#include "config.h"
#include "colorservo/link.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <math.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <linux/sockios.h>
#include <time.h>
#include <unistd.h>

#if HAVE_LIBSERIALPORT
#include <libserialport.h>
#endif

struct cs_link {
  cs_link_config cfg;
  char *device;
  cs_link_kind kind;
  char host[256];
  char port[8];
  int fd;                  /* socket, or the serial port's descriptor */
#if HAVE_LIBSERIALPORT
  struct sp_port *sp;
#endif
  int wake[2];             /* self-pipe for cs_link_interrupt */
  atomic_bool interrupted;
  char err[256];
  /* HTTP: the request path, whether the link is up, and the reply bodies not read yet */
  char path[512];
  bool http_up;
  uint8_t *rx;
  size_t rx_len;
};

#define HTTP_MAX_REPLY 65536     /* a larger reply is refused (CS_ERR_IO) */

static const int std_bauds[] = { 50, 75, 110, 134, 150, 200, 300, 600, 1200, 1800, 2400,
  4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600,
  1000000, 1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000 };

void
cs_link_config_default (cs_link_config *cfg)
{
  if (!cfg)
    return;
  memset (cfg, 0, sizeof *cfg);
  cfg->baud = 9600;
  cfg->parity = CS_PARITY_NONE;
  cfg->data_bits = 8;
  cfg->stop_bits = 1;
  cfg->connect_timeout_ms = 2000;
}

/* Splits "tcp://host:port"; host may be "[v6addr]". */
static cs_status
parse_net (const char *rest, char *host, size_t hl, char *port, size_t pl)
{
  const char *colon;
  const char *h = rest;
  size_t hn;
  if (*rest == '[') {
    const char *close_b = strchr (rest, ']');
    if (!close_b || close_b[1] != ':')
      return CS_ERR_ARG;
    h = rest + 1;
    hn = (size_t) (close_b - h);
    colon = close_b + 1;
  } else {
    colon = strrchr (rest, ':');
    if (!colon)
      return CS_ERR_ARG;
    hn = (size_t) (colon - rest);
  }
  if (hn == 0 || hn >= hl)
    return CS_ERR_ARG;
  const char *p = colon + 1;
  char *end = NULL;
  errno = 0;
  long v = strtol (p, &end, 10);
  if (end == p || *end != '\0' || errno || v < 1 || v > 65535)
    return CS_ERR_ARG;
  memcpy (host, h, hn);
  host[hn] = '\0';
  snprintf (port, pl, "%ld", v);
  return CS_OK;
}

static cs_status
check (const cs_link_config *cfg, cs_link_kind *kind, char *host, size_t hl, char *port,
    size_t pl)
{
  if (!cfg || !cfg->device || !cfg->device[0])
    return CS_ERR_ARG;
  char h[256], p[8];
  if (!host) {
    host = h;
    hl = sizeof h;
  }
  if (!port) {
    port = p;
    pl = sizeof p;
  }
  if (strncmp (cfg->device, "tcp://", 6) == 0 || strncmp (cfg->device, "udp://", 6) == 0) {
    if (parse_net (cfg->device + 6, host, hl, port, pl) != CS_OK)
      return CS_ERR_ARG;
    if (cfg->connect_timeout_ms < 1 || cfg->connect_timeout_ms > 60000)
      return CS_ERR_ARG;
    if (kind)
      *kind = cfg->device[0] == 't' ? CS_LINK_TCP : CS_LINK_UDP;
    return CS_OK;
  }
  if (strncmp (cfg->device, "http://", 7) == 0) {
    const char *auth = cfg->device + 7, *slash = strchr (auth, '/');
    char a[300];
    const size_t an = slash ? (size_t) (slash - auth) : strlen (auth);
    if (an == 0 || an >= sizeof a || (slash && strlen (slash) >= 512))
      return CS_ERR_ARG;
    memcpy (a, auth, an);
    a[an] = '\0';
    const char *colon = strrchr (a, ':'), *rb = strrchr (a, ']');
    if ((!colon || (rb && colon < rb)) && an + 3 < sizeof a)
      strcat (a, ":80");                   /* no port: HTTP's */
    if (parse_net (a, host, hl, port, pl) != CS_OK)
      return CS_ERR_ARG;
    for (const char *c = slash; c && *c; c++)
      if ((unsigned char) *c <= 0x20 || (unsigned char) *c >= 0x7f)
        return CS_ERR_ARG;                 /* the path goes into the request line */
    if (cfg->connect_timeout_ms < 1 || cfg->connect_timeout_ms > 60000)
      return CS_ERR_ARG;
    if (kind)
      *kind = CS_LINK_HTTP;
    return CS_OK;
  }
  if (strstr (cfg->device, "://"))
    return CS_ERR_ARG;                     /* an unknown scheme, not a path */
  bool baud_ok = false;
  for (size_t i = 0; i < sizeof std_bauds / sizeof std_bauds[0]; i++)
    baud_ok |= cfg->baud == std_bauds[i];
  if (!baud_ok || cfg->data_bits < 5 || cfg->data_bits > 8 ||
      (cfg->stop_bits != 1 && cfg->stop_bits != 2) || (int) cfg->parity < 0 ||
      cfg->parity > CS_PARITY_EVEN)
    return CS_ERR_ARG;
  if (kind)
    *kind = CS_LINK_SERIAL;
  return CS_OK;
}

cs_status
cs_link_config_check (const cs_link_config *cfg, cs_link_kind *kind)
{
  return check (cfg, kind, NULL, 0, NULL, 0);
}

static void
set_err (cs_link *l, const char *fmt, ...)
{
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (l->err, sizeof l->err, fmt, ap);
  va_end (ap);
}

static double
now_ms (void)
{
  struct timespec ts;
  clock_gettime (CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* Waits for events on fd or the wake pipe. Returns 1 ready, 0 timeout, CS_ERR_STATE
 * interrupted, CS_ERR_IO. */
static int
wait_fd (cs_link *l, short events, int timeout_ms)
{
  double deadline = now_ms () + timeout_ms;
  for (;;) {
    if (atomic_load (&l->interrupted))
      return CS_ERR_STATE;
    struct pollfd p[2] = { { .fd = l->fd, .events = events },
      { .fd = l->wake[0], .events = POLLIN } };
    int left = (int) (deadline - now_ms () + 0.999);
    if (left < 0)
      left = 0;
    int r = poll (p, 2, left);
    if (r < 0) {
      if (errno == EINTR)
        continue;
      set_err (l, "poll: %s", strerror (errno));
      return CS_ERR_IO;
    }
    if (atomic_load (&l->interrupted))
      return CS_ERR_STATE;
    if (r == 0)
      return 0;
    if (p[0].revents)
      return 1;
    if (now_ms () >= deadline)
      return 0;
  }
}

/* As wait_fd, on the socket alone: an HTTP exchange is not interrupted (it ends within
 * its timeout; an interrupt then applies to the next wait). Returns 1, 0 or CS_ERR_IO. */
static int
wait_sock (cs_link *l, short events, int timeout_ms)
{
  double deadline = now_ms () + timeout_ms;
  for (;;) {
    struct pollfd p = { .fd = l->fd, .events = events };
    int left = (int) (deadline - now_ms () + 0.999);
    int r = poll (&p, 1, left < 0 ? 0 : left);
    if (r < 0 && errno == EINTR)
      continue;
    if (r < 0) {
      set_err (l, "poll: %s", strerror (errno));
      return CS_ERR_IO;
    }
    return r > 0 ? 1 : 0;
  }
}

#if HAVE_LIBSERIALPORT
static cs_status
sp_status (cs_link *l, enum sp_return r, const char *what)
{
  switch (r) {
    case SP_OK:
      return CS_OK;
    case SP_ERR_ARG:
      set_err (l, "%s %s: invalid argument (no such port or bad setting)", what, l->device);
      return CS_ERR_ARG;
    case SP_ERR_FAIL: {
      char *m = sp_last_error_message ();
      set_err (l, "%s %s: %s", what, l->device, m ? m : "failed");
      if (m)
        sp_free_error_message (m);
      return CS_ERR_IO;
    }
    case SP_ERR_MEM:
      set_err (l, "%s %s: out of memory", what, l->device);
      return CS_ERR_NOMEM;
    case SP_ERR_SUPP:
      set_err (l, "%s %s: not supported on this system/port", what, l->device);
      return CS_ERR_UNSUPPORTED;
    default:
      set_err (l, "%s %s: libserialport error %d", what, l->device, (int) r);
      return CS_ERR_IO;
  }
}

static cs_status
open_serial (cs_link *l)
{
  enum sp_return r = sp_get_port_by_name (l->device, &l->sp);
  if (r != SP_OK) {
    l->sp = NULL;
    cs_status st = sp_status (l, r, "open");
    if (st == CS_ERR_ARG) {
      set_err (l, "open %s: no such serial port (libserialport finds no serial device "
          "there; pseudo-terminals are not supported)", l->device);
      st = CS_ERR_IO;
    }
    return st;
  }
  r = sp_open (l->sp, SP_MODE_READ_WRITE);
  if (r != SP_OK) {
    cs_status st = sp_status (l, r, "open");
    sp_free_port (l->sp);
    l->sp = NULL;
    return st == CS_ERR_ARG ? CS_ERR_IO : st;
  }
  enum sp_parity par = l->cfg.parity == CS_PARITY_ODD ? SP_PARITY_ODD :
      (l->cfg.parity == CS_PARITY_EVEN ? SP_PARITY_EVEN : SP_PARITY_NONE);
  const char *step = "set baud on";
  if ((r = sp_set_baudrate (l->sp, l->cfg.baud)) == SP_OK &&
      ((step = "set data bits on"), (r = sp_set_bits (l->sp, l->cfg.data_bits)) == SP_OK) &&
      ((step = "set parity on"), (r = sp_set_parity (l->sp, par)) == SP_OK) &&
      ((step = "set stop bits on"), (r = sp_set_stopbits (l->sp, l->cfg.stop_bits)) == SP_OK) &&
      ((step = "set flow control on"),
          (r = sp_set_flowcontrol (l->sp, SP_FLOWCONTROL_NONE)) == SP_OK) &&
      ((step = "get handle of"), (r = sp_get_port_handle (l->sp, &l->fd)) == SP_OK)) {
    return CS_OK;
  }
  cs_status st = sp_status (l, r, step);
  sp_close (l->sp);
  sp_free_port (l->sp);
  l->sp = NULL;
  l->fd = -1;
  return st;
}
#endif

static cs_status
open_net (cs_link *l)
{
  struct addrinfo hints = { 0 }, *res = NULL;
  hints.ai_socktype = l->kind == CS_LINK_UDP ? SOCK_DGRAM : SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  int g = getaddrinfo (l->host, l->port, &hints, &res);
  if (g != 0) {
    set_err (l, "resolve %s: %s", l->host, gai_strerror (g));
    return CS_ERR_IO;
  }
  cs_status st = CS_ERR_IO;
  for (struct addrinfo *a = res; a; a = a->ai_next) {
    int fd = socket (a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC,
        a->ai_protocol);
    if (fd < 0) {
      set_err (l, "socket: %s", strerror (errno));
      continue;
    }
    if (connect (fd, a->ai_addr, a->ai_addrlen) == 0) {
      l->fd = fd;
      st = CS_OK;
      break;
    }
    if (errno != EINPROGRESS) {
      set_err (l, "connect %s: %s", l->device, strerror (errno));
      close (fd);
      continue;
    }
    l->fd = fd;
    int w = l->kind == CS_LINK_HTTP ? wait_sock (l, POLLOUT, l->cfg.connect_timeout_ms)
        : wait_fd (l, POLLOUT, l->cfg.connect_timeout_ms);
    if (w == 1) {
      int e = 0;
      socklen_t el = sizeof e;
      getsockopt (fd, SOL_SOCKET, SO_ERROR, &e, &el);
      if (e == 0) {
        st = CS_OK;
        break;
      }
      set_err (l, "connect %s: %s", l->device, strerror (e));
      st = CS_ERR_IO;
    } else if (w == 0) {
      set_err (l, "connect %s: timed out after %d ms", l->device, l->cfg.connect_timeout_ms);
      st = CS_ERR_TIMEOUT;
    } else {
      set_err (l, "connect %s: interrupted", l->device);
      st = w == CS_ERR_STATE ? CS_ERR_STATE : CS_ERR_IO;
    }
    close (fd);
    l->fd = -1;
    if (st == CS_ERR_STATE)
      break;
  }
  freeaddrinfo (res);
  if (st == CS_OK && l->kind != CS_LINK_UDP) {
    int one = 1;
    setsockopt (l->fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  return st;
}

/* HTTP: the link is "up" while the server accepts connections; each write opens its
 * own (one request per connection), so opening only checks that one can. */
static cs_status
open_http (cs_link *l)
{
  cs_status st = open_net (l);
  if (st == CS_OK) {
    close (l->fd);
    l->fd = -1;
    l->http_up = true;
  }
  return st;
}

static cs_status
do_open (cs_link *l)
{
  l->err[0] = '\0';
  if (l->kind == CS_LINK_HTTP)
    return open_http (l);
  if (l->kind == CS_LINK_SERIAL) {
#if HAVE_LIBSERIALPORT
    return open_serial (l);
#else
    set_err (l, "open %s: built without libserialport", l->device);
    return CS_ERR_UNSUPPORTED;
#endif
  }
  return open_net (l);
}

static void
do_close (cs_link *l)
{
#if HAVE_LIBSERIALPORT
  if (l->sp) {
    sp_close (l->sp);
    sp_free_port (l->sp);
    l->sp = NULL;
    l->fd = -1;
  }
#endif
  if (l->fd >= 0) {
    close (l->fd);
    l->fd = -1;
  }
  l->http_up = false;
  l->rx_len = 0;
}

cs_status
cs_link_open (const cs_link_config *cfg, cs_link **out, char *err, size_t errlen)
{
  if (err && errlen)
    err[0] = '\0';
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  cs_link_kind kind;
  cs_link *l = calloc (1, sizeof *l);
  if (!l)
    return CS_ERR_NOMEM;
  l->fd = -1;
  l->wake[0] = l->wake[1] = -1;
  cs_status st = check (cfg, &kind, l->host, sizeof l->host, l->port, sizeof l->port);
  if (st != CS_OK) {
    if (err && errlen)
      snprintf (err, errlen, "invalid link configuration for '%s' (device address, baud "
          "rate, data/stop bits or parity)", cfg && cfg->device ? cfg->device : "(null)");
    free (l);
    return st;
  }
  l->cfg = *cfg;
  l->kind = kind;
  if (kind == CS_LINK_HTTP) {
    const char *slash = strchr (cfg->device + 7, '/');
    snprintf (l->path, sizeof l->path, "%s", slash ? slash : "/");
  }
  l->device = strdup (cfg->device);
  if (!l->device || pipe2 (l->wake, O_NONBLOCK | O_CLOEXEC) < 0) {
    free (l->device);
    free (l);
    return CS_ERR_NOMEM;
  }
  l->cfg.device = l->device;
  st = do_open (l);
  if (st != CS_OK) {
    if (err && errlen)
      snprintf (err, errlen, "%s", l->err);
    cs_link_close (l);
    return st;
  }
  *out = l;
  return CS_OK;
}

void
cs_link_close (cs_link *l)
{
  if (!l)
    return;
  do_close (l);
  if (l->wake[0] >= 0)
    close (l->wake[0]);
  if (l->wake[1] >= 0)
    close (l->wake[1]);
  free (l->device);
  free (l->rx);
  free (l);
}

cs_status
cs_link_reopen (cs_link *l)
{
  if (!l)
    return CS_ERR_ARG;
  do_close (l);
  return do_open (l);
}

cs_link_kind
cs_link_get_kind (const cs_link *l)
{
  return l ? l->kind : CS_LINK_SERIAL;
}

const char *
cs_link_error (const cs_link *l)
{
  return l ? l->err : "";
}

void
cs_link_interrupt (cs_link *l)
{
  if (!l)
    return;
  atomic_store (&l->interrupted, true);
  char c = 1;
  ssize_t r = write (l->wake[1], &c, 1);
  (void) r;
}

void
cs_link_clear_interrupt (cs_link *l)
{
  if (!l)
    return;
  char buf[64];
  while (read (l->wake[0], buf, sizeof buf) > 0)
    ;
  atomic_store (&l->interrupted, false);
}

static bool
is_down_errno (int e)
{
  return e == EPIPE || e == ECONNRESET || e == ECONNREFUSED || e == ENOTCONN ||
      e == ECONNABORTED || e == EHOSTUNREACH || e == ENETUNREACH || e == EIO ||
      e == ENXIO || e == EBADF;
}

/* One non-blocking write attempt: bytes written (≥ 0) or a negative cs_status. */
static long
try_write (cs_link *l, const uint8_t *buf, size_t n)
{
#if HAVE_LIBSERIALPORT
  if (l->sp) {
    enum sp_return r = sp_nonblocking_write (l->sp, buf, n);
    if (r >= 0)
      return r;
    return sp_status (l, r, "write") == CS_ERR_IO ? CS_ERR_LINK : CS_ERR_IO;
  }
#endif
  ssize_t w = send (l->fd, buf, n, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (w >= 0)
    return w;
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)
    return 0;
  set_err (l, "write %s: %s", l->device, strerror (errno));
  return is_down_errno (errno) ? CS_ERR_LINK : CS_ERR_IO;
}

/* Sends the n bytes within timeout_ms on the link's socket (UDP: one datagram; HTTP:
 * not interrupted, wait_sock); *written (may be NULL) says how many went out. */
static cs_status
send_all (cs_link *l, const uint8_t *buf, size_t n, int timeout_ms, size_t *written)
{
  const double deadline = now_ms () + timeout_ms;
  size_t done = 0;
  cs_status st = CS_OK;
  while (done < n) {
    long w = try_write (l, buf + done, n - done);
    if (w < 0) {
      st = (cs_status) w;
      break;
    }
    done += (size_t) w;
    if (done == n || (l->kind == CS_LINK_UDP && w > 0))
      break;                               /* all sent, or one datagram */
    int left = (int) (deadline - now_ms ());
    if (left <= 0) {
      set_err (l, "write %s: peer took %zu of %zu bytes in %d ms", l->device, done, n,
          timeout_ms);
      st = CS_ERR_TIMEOUT;
      break;
    }
    int r = l->kind == CS_LINK_HTTP ? wait_sock (l, POLLOUT, left)
        : wait_fd (l, POLLOUT, left);
    if (r < 0) {
      st = (cs_status) r;
      break;
    }
  }
  if (written)
    *written = done;
  return st;
}

/* Where the header of an HTTP reply ends (just past its blank line), 0 when not yet. */
static size_t
http_header_end (const uint8_t *p, size_t n)
{
  for (size_t i = 0; i + 3 < n; i++)
    if (p[i] == '\r' && p[i + 1] == '\n' && p[i + 2] == '\r' && p[i + 3] == '\n')
      return i + 4;
  return 0;
}

/* The Content-Length of a reply header (case-insensitive name), −1 without one. */
static long
http_content_length (const uint8_t *p, size_t hdr)
{
  static const char name[] = "content-length:";
  for (size_t i = 0; i + sizeof name - 1 < hdr; i++) {
    if (i > 0 && p[i - 1] != '\n')
      continue;
    if (strncasecmp ((const char *) p + i, name, sizeof name - 1) != 0)
      continue;
    char *end = NULL;
    errno = 0;
    long v = strtol ((const char *) p + i + sizeof name - 1, &end, 10);
    return errno || v < 0 ? -1 : v;
  }
  return -1;
}

/* HTTP (link.h): one POST exchange on a connection of its own, the reply's body queued
 * for cs_link_read. Connection refused or reset: CS_ERR_LINK (the link goes down). */
static cs_status
http_exchange (cs_link *l, const uint8_t *body, size_t n, int timeout_ms)
{
  const double deadline = now_ms () + timeout_ms;
  cs_status st = open_net (l);
  if (st != CS_OK) {                       /* refused, unreachable or timed out */
    l->http_up = false;
    return st == CS_ERR_TIMEOUT ? st : CS_ERR_LINK;
  }
  char head[1024];
  const bool v6 = strchr (l->host, ':') != NULL;
  int hn = snprintf (head, sizeof head, "POST %s HTTP/1.1\r\nHost: %s%s%s:%s\r\n"
      "Content-Type: application/soap+xml; charset=utf-8\r\nContent-Length: %zu\r\n"
      "Connection: close\r\n\r\n", l->path, v6 ? "[" : "", l->host, v6 ? "]" : "",
      l->port, n);
  uint8_t *resp = NULL;
  size_t rl = 0, hdr = 0;
  long clen = -1;
  if ((st = send_all (l, (const uint8_t *) head, (size_t) hn, timeout_ms, NULL)) != CS_OK
      || (st = send_all (l, body, n, (int) fmax (1, deadline - now_ms ()), NULL)) != CS_OK)
    goto done;
  if (!(resp = malloc (HTTP_MAX_REPLY + 1))) {
    st = CS_ERR_NOMEM;
    goto done;
  }
  for (;;) {
    if (hdr && clen >= 0 && rl >= hdr + (size_t) clen)
      break;                               /* the whole body is here */
    int left = (int) (deadline - now_ms ());
    if (left <= 0) {
      set_err (l, "%s: no complete reply within %d ms", l->device, timeout_ms);
      st = CS_ERR_TIMEOUT;
      goto done;
    }
    int r = wait_sock (l, POLLIN, left);
    if (r < 0) {
      st = (cs_status) r;
      goto done;
    }
    if (r == 0)
      continue;
    if (rl == HTTP_MAX_REPLY) {
      set_err (l, "%s: reply longer than %d bytes", l->device, HTTP_MAX_REPLY);
      st = CS_ERR_IO;
      goto done;
    }
    ssize_t got = recv (l->fd, resp + rl, HTTP_MAX_REPLY - rl, MSG_DONTWAIT);
    if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR))
      continue;
    if (got < 0) {
      set_err (l, "read %s: %s", l->device, strerror (errno));
      st = is_down_errno (errno) ? CS_ERR_LINK : CS_ERR_IO;
      goto done;
    }
    if (got == 0)
      break;                               /* the server closed: the reply is complete */
    rl += (size_t) got;
    if (!hdr && (hdr = http_header_end (resp, rl)) > 0)
      clen = http_content_length (resp, hdr);
  }
  resp[rl] = '\0';
  int code = 0;
  if (!hdr || sscanf ((const char *) resp, "HTTP/%*d.%*d %d", &code) != 1) {
    set_err (l, "%s: not an HTTP reply", l->device);
    st = CS_ERR_IO;
    goto done;
  }
  size_t blen = rl - hdr;
  if (clen >= 0 && (size_t) clen < blen)
    blen = (size_t) clen;
  const bool soap = memmem (resp + hdr, blen, "Envelope", 8) != NULL;
  if ((code < 200 || code > 299) && !soap) {
    set_err (l, "%s: HTTP %d", l->device, code);
    st = CS_ERR_IO;
    goto done;
  }
  if (l->rx_len + blen > HTTP_MAX_REPLY)
    l->rx_len = 0;                         /* nobody reads: keep the newest */
  if (!l->rx && !(l->rx = malloc (HTTP_MAX_REPLY))) {
    st = CS_ERR_NOMEM;
    goto done;
  }
  memcpy (l->rx + l->rx_len, resp + hdr, blen);
  l->rx_len += blen;
  st = CS_OK;
done:
  free (resp);
  close (l->fd);
  l->fd = -1;
  return st;
}

cs_status
cs_link_write (cs_link *l, const uint8_t *buf, size_t n, int timeout_ms, size_t *written)
{
  if (written)
    *written = 0;
  if (!l || (!buf && n) || timeout_ms < 0)
    return CS_ERR_ARG;
  if (l->kind == CS_LINK_HTTP) {
    if (!l->http_up) {
      set_err (l, "write %s: link is closed", l->device);
      return CS_ERR_LINK;
    }
    if (n == 0)
      return CS_OK;
    cs_status st = http_exchange (l, buf, n, timeout_ms > 0 ? timeout_ms : 1);
    if (st == CS_OK && written)
      *written = n;
    return st;
  }
  if (l->fd < 0) {
    set_err (l, "write %s: link is closed", l->device);
    return CS_ERR_LINK;
  }
  return send_all (l, buf, n, timeout_ms, written);
}

cs_status
cs_link_read (cs_link *l, uint8_t *buf, size_t cap, size_t *got, int timeout_ms)
{
  if (got)
    *got = 0;
  if (!l || !buf || !got || cap == 0 || timeout_ms < 0)
    return CS_ERR_ARG;
  if (l->kind == CS_LINK_HTTP) {
    if (!l->http_up) {
      set_err (l, "read %s: link is closed", l->device);
      return CS_ERR_LINK;
    }
    if (l->rx_len == 0) {                  /* replies arrive with the writes: wait idle */
      int r = wait_fd (l, 0, timeout_ms);
      return r < 0 ? (cs_status) r : CS_ERR_TIMEOUT;
    }
    const size_t k = cap < l->rx_len ? cap : l->rx_len;
    memcpy (buf, l->rx, k);
    memmove (l->rx, l->rx + k, l->rx_len - k);
    l->rx_len -= k;
    *got = k;
    return CS_OK;
  }
  if (l->fd < 0) {
    set_err (l, "read %s: link is closed", l->device);
    return CS_ERR_LINK;
  }
  int r = wait_fd (l, POLLIN, timeout_ms);
  if (r < 0)
    return (cs_status) r;
  if (r == 0)
    return CS_ERR_TIMEOUT;
#if HAVE_LIBSERIALPORT
  if (l->sp) {
    enum sp_return n = sp_nonblocking_read (l->sp, buf, cap);
    if (n < 0) {
      sp_status (l, n, "read");
      return CS_ERR_LINK;
    }
    if (n == 0) {                          /* readable but empty: device went away */
      set_err (l, "read %s: device disconnected", l->device);
      return CS_ERR_LINK;
    }
    *got = (size_t) n;
    return CS_OK;
  }
#endif
  ssize_t n = recv (l->fd, buf, cap, MSG_DONTWAIT);
  if (n > 0) {
    *got = (size_t) n;
    return CS_OK;
  }
  if (n == 0 && l->kind == CS_LINK_TCP) {
    set_err (l, "read %s: connection closed by peer", l->device);
    return CS_ERR_LINK;
  }
  if (n == 0)
    return CS_ERR_TIMEOUT;                 /* empty datagram */
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)
    return CS_ERR_TIMEOUT;
  set_err (l, "read %s: %s", l->device, strerror (errno));
  return is_down_errno (errno) ? CS_ERR_LINK : CS_ERR_IO;
}

cs_status
cs_link_pending (cs_link *l, size_t *bytes)
{
  if (bytes)
    *bytes = 0;
  if (!l || !bytes)
    return CS_ERR_ARG;
  if (l->kind == CS_LINK_HTTP)
    return l->http_up ? CS_OK : CS_ERR_LINK;  /* every write completes its exchange */
  if (l->fd < 0)
    return CS_ERR_LINK;
#if HAVE_LIBSERIALPORT
  if (l->sp) {
    enum sp_return n = sp_output_waiting (l->sp);
    if (n < 0)
      return sp_status (l, n, "output queue of") == CS_ERR_UNSUPPORTED ?
          CS_ERR_UNSUPPORTED : CS_ERR_IO;
    *bytes = (size_t) n;
    return CS_OK;
  }
#endif
  if (l->kind == CS_LINK_UDP)
    return CS_OK;
  int n = 0;
#ifdef SIOCOUTQNSD
  if (ioctl (l->fd, SIOCOUTQNSD, &n) == 0) {
    *bytes = n > 0 ? (size_t) n : 0;
    return CS_OK;
  }
#endif
  if (ioctl (l->fd, SIOCOUTQ, &n) == 0) {
    *bytes = n > 0 ? (size_t) n : 0;
    return CS_OK;
  }
  return CS_ERR_UNSUPPORTED;
}

void
cs_link_drain (cs_link *l)
{
  if (l && l->kind == CS_LINK_HTTP)
    l->rx_len = 0;
  if (!l || l->fd < 0)
    return;
#if HAVE_LIBSERIALPORT
  if (l->sp) {
    sp_flush (l->sp, SP_BUF_INPUT);
    return;
  }
#endif
  uint8_t buf[512];
  while (recv (l->fd, buf, sizeof buf, MSG_DONTWAIT) > 0)
    ;
}
