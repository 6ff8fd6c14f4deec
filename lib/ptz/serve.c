/* colorservo — loopback TCP/UDP endpoint around a cs_ptz_server; see ptzserver.h. */
#define _GNU_SOURCE
#include "colorservo/ptzserver.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

struct cs_ptz_serve {
  cs_ptz_serve_config cfg;
  cs_ptz_server *server;
  int fd;                   /* listening TCP socket or the UDP socket */
  int client;               /* accepted TCP client, −1 none */
  int port;
  struct sockaddr_in self;  /* bound address */
  struct sockaddr_in peer;  /* UDP: last sender */
  bool have_peer;
  unsigned n_conn, n_refused;
  double last_rx;           /* monotonic time the current controller last sent */
  unsigned n_rx;            /* reads / datagrams from the current controller */
  struct sockaddr_in refused_peer;  /* UDP: the last refused sender (said once) */
  cs_log_fn log;
  void *log_ud;
  double last_t;            /* monotonic time of the last head step */
  pthread_mutex_t lock;
  pthread_t thread;
  atomic_bool running;
  bool thread_started;
};

static double
now_s (void)
{
  struct timespec ts;
  clock_gettime (CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int
set_nonblock (int fd)
{
  int fl = fcntl (fd, F_GETFL, 0);
  return fl < 0 ? -1 : fcntl (fd, F_SETFL, fl | O_NONBLOCK);
}

cs_status
cs_ptz_serve_create (const cs_ptz_serve_config *cfg, cs_ptz_server *server,
    cs_ptz_serve **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!cfg || !server || cfg->port < 0 || cfg->port > 65535 ||
      (cfg->transport != CS_PTZ_SERVE_TCP && cfg->transport != CS_PTZ_SERVE_UDP))
    return CS_ERR_ARG;
  struct in_addr host = { .s_addr = htonl (INADDR_LOOPBACK) };
  if (cfg->host && (inet_pton (AF_INET, cfg->host, &host) != 1 ||
          (ntohl (host.s_addr) >> 24) != 127))
    return CS_ERR_ARG;
  cs_ptz_serve *sv = calloc (1, sizeof *sv);
  if (!sv)
    return CS_ERR_NOMEM;
  sv->cfg = *cfg;
  sv->cfg.host = NULL;                     /* not kept: the caller's string */
  sv->server = server;
  sv->client = -1;
  pthread_mutex_init (&sv->lock, NULL);
  bool tcp = cfg->transport == CS_PTZ_SERVE_TCP;
  sv->fd = socket (AF_INET, (tcp ? SOCK_STREAM : SOCK_DGRAM) | SOCK_CLOEXEC, 0);
  if (sv->fd < 0)
    goto io_error;
  int one = 1;
  setsockopt (sv->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in a = { 0 };
  a.sin_family = AF_INET;
  a.sin_addr = host;
  a.sin_port = htons ((uint16_t) cfg->port);
  if (bind (sv->fd, (struct sockaddr *) &a, sizeof a) < 0)
    goto io_error;
  if (tcp && listen (sv->fd, 4) < 0)
    goto io_error;
  if (set_nonblock (sv->fd) < 0)
    goto io_error;
  socklen_t al = sizeof a;
  if (getsockname (sv->fd, (struct sockaddr *) &a, &al) < 0)
    goto io_error;
  sv->port = ntohs (a.sin_port);
  sv->self = a;
  sv->last_t = now_s ();
  *out = sv;
  return CS_OK;

io_error:
  {
    int e = errno;
    if (sv->fd >= 0)
      close (sv->fd);
    pthread_mutex_destroy (&sv->lock);
    free (sv);
    errno = e;
    return CS_ERR_IO;
  }
}

static void
drop_client (cs_ptz_serve *sv)
{
  if (sv->client >= 0) {
    close (sv->client);
    sv->client = -1;
  }
}

void
cs_ptz_serve_destroy (cs_ptz_serve *sv)
{
  if (!sv)
    return;
  cs_ptz_serve_stop (sv);
  drop_client (sv);
  if (sv->fd >= 0)
    close (sv->fd);
  pthread_mutex_destroy (&sv->lock);
  free (sv);
}

int
cs_ptz_serve_port (const cs_ptz_serve *sv)
{
  return sv ? sv->port : -1;
}

unsigned
cs_ptz_serve_n_connections (const cs_ptz_serve *sv)
{
  return sv ? sv->n_conn : 0;
}

unsigned
cs_ptz_serve_n_refused (const cs_ptz_serve *sv)
{
  return sv ? sv->n_refused : 0;
}

void
cs_ptz_serve_set_log (cs_ptz_serve *sv, cs_log_fn fn, void *user_data)
{
  if (!sv)
    return;
  sv->log = fn;
  sv->log_ud = user_data;
}

/* The current controller is still active: a second one must be refused. */
static bool
controller_active (const cs_ptz_serve *sv, double now)
{
  bool have = sv->cfg.transport == CS_PTZ_SERVE_TCP ? sv->client >= 0 : sv->have_peer;
  return have && sv->n_rx >= 2 && now - sv->last_rx < CS_PTZ_SERVE_TAKEOVER_S;
}

static void
say_refused (cs_ptz_serve *sv, const struct sockaddr_in *from)
{
  sv->n_refused++;
  if (!sv->log)
    return;
  char msg[200], a[INET_ADDRSTRLEN] = "?";
  if (from)
    inet_ntop (AF_INET, &from->sin_addr, a, sizeof a);
  snprintf (msg, sizeof msg, "refused a second controller (%s %s:%u): another one is "
      "connected and active on port %d", sv->cfg.transport == CS_PTZ_SERVE_TCP ? "tcp" :
      "udp", a, from ? (unsigned) ntohs (from->sin_port) : 0u, sv->port);
  sv->log (CS_LOG_WARNING, msg, sv->log_ud);
}

void
cs_ptz_serve_lock (cs_ptz_serve *sv)
{
  if (sv)
    pthread_mutex_lock (&sv->lock);
}

void
cs_ptz_serve_unlock (cs_ptz_serve *sv)
{
  if (sv)
    pthread_mutex_unlock (&sv->lock);
}

void
cs_ptz_serve_drop_client (cs_ptz_serve *sv)
{
  if (!sv)
    return;
  pthread_mutex_lock (&sv->lock);
  drop_client (sv);
  pthread_mutex_unlock (&sv->lock);
}

/* Called with the lock held. */
static void
advance_head (cs_ptz_serve *sv)
{
  double t = now_s ();
  double dt = t - sv->last_t;
  if (!sv->cfg.step_head) {
    sv->last_t = t;
    return;
  }
  if (dt < 1e-4)
    return;
  if (dt > 1.0)
    dt = 1.0;                              /* a stalled caller: do not jump far */
  cs_head_step (cs_ptz_server_head (sv->server), dt);
  sv->last_t = t;
}

static void
handle_bytes (cs_ptz_serve *sv, const uint8_t *buf, size_t n, bool udp)
{
  uint8_t reply[4096];
  size_t rl = 0;
  advance_head (sv);
  cs_ptz_server_feed (sv->server, buf, n, reply, sizeof reply, &rl);
  if (rl == 0)
    return;
  if (udp) {
    sendto (sv->fd, reply, rl, MSG_DONTWAIT | MSG_NOSIGNAL, (struct sockaddr *) &sv->peer,
        sizeof sv->peer);
  } else if (sv->client >= 0) {
    /* Never stall on a client that does not read: what does not fit is dropped. */
    ssize_t w = send (sv->client, reply, rl, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
      drop_client (sv);
  }
}

static cs_status
serve_round (cs_ptz_serve *sv, int timeout_ms)
{
  bool tcp = sv->cfg.transport == CS_PTZ_SERVE_TCP;
  struct pollfd pfd[2];
  int np = 0;
  pthread_mutex_lock (&sv->lock);
  pfd[np++] = (struct pollfd) { .fd = sv->fd, .events = POLLIN };
  int client = sv->client;
  if (tcp && client >= 0)
    pfd[np++] = (struct pollfd) { .fd = client, .events = POLLIN };
  pthread_mutex_unlock (&sv->lock);
  int r = poll (pfd, (nfds_t) np, timeout_ms);
  pthread_mutex_lock (&sv->lock);
  if (r < 0) {
    advance_head (sv);
    pthread_mutex_unlock (&sv->lock);
    return errno == EINTR ? CS_OK : CS_ERR_IO;
  }
  uint8_t buf[4096];
  if (tcp) {
    if (np == 2 && client == sv->client && (pfd[1].revents & (POLLIN | POLLHUP | POLLERR))) {
      ssize_t n = recv (sv->client, buf, sizeof buf, MSG_DONTWAIT);
      if (n > 0) {
        sv->last_rx = now_s ();
        sv->n_rx++;
        handle_bytes (sv, buf, (size_t) n, false);
      }
      else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
        drop_client (sv);
    }
    if (pfd[0].revents & POLLIN) {
      struct sockaddr_in from;
      socklen_t fl = sizeof from;
      int c = accept4 (sv->fd, (struct sockaddr *) &from, &fl, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (c >= 0 && controller_active (sv, now_s ())) {
        close (c);
        say_refused (sv, &from);
      } else if (c >= 0) {
        drop_client (sv);                  /* a quiet or closed controller is replaced */
        sv->last_rx = now_s ();
        sv->n_rx = 0;
        int one = 1;
        setsockopt (c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        sv->client = c;
        sv->n_conn++;
        cs_ptz_server_reset (sv->server);
      }
    }
  } else if (pfd[0].revents & POLLIN) {
    struct sockaddr_in from;
    socklen_t fl = sizeof from;
    ssize_t n = recvfrom (sv->fd, buf, sizeof buf, MSG_DONTWAIT, (struct sockaddr *) &from, &fl);
    /* From our own address: a client bound to our port on this machine, or one of our
     * replies coming back. Decoded, never answered: the answer would come back here. */
    bool own = n > 0 && from.sin_port == sv->self.sin_port &&
        from.sin_addr.s_addr == sv->self.sin_addr.s_addr;
    bool other = n > 0 && !own && (!sv->have_peer || from.sin_port != sv->peer.sin_port ||
        from.sin_addr.s_addr != sv->peer.sin_addr.s_addr);
    /* A VISCA-over-IP client may use two sockets, one of them bound to the camera's
     * port (Sony's convention, visca-over-ip's inquiry socket): from the controller's
     * address, a socket on our port and the active one are one controller. */
    bool sibling = other && sv->have_peer
        && from.sin_addr.s_addr == sv->peer.sin_addr.s_addr
        && (from.sin_port == sv->self.sin_port || sv->peer.sin_port == sv->self.sin_port);
    if (other && !sibling && controller_active (sv, now_s ())) {
      bool again = from.sin_port == sv->refused_peer.sin_port &&
          from.sin_addr.s_addr == sv->refused_peer.sin_addr.s_addr;
      sv->refused_peer = from;
      if (again)
        sv->n_refused++;
      else
        say_refused (sv, &from);
      n = 0;
    }
    if (own) {
      uint8_t sink[512];
      size_t rl;
      advance_head (sv);
      cs_ptz_server_feed (sv->server, buf, (size_t) n, NULL, 0, &rl);
      do
        cs_ptz_server_take_reply (sv->server, sink, sizeof sink, &rl);
      while (rl > 0);
      cs_ptz_server_reset (sv->server);
    } else if (n > 0) {
      if (other) {
        sv->n_conn++;
        sv->n_rx = 0;
        cs_ptz_server_reset (sv->server);
      }
      sv->last_rx = now_s ();
      sv->n_rx++;
      sv->peer = from;
      sv->have_peer = true;
      handle_bytes (sv, buf, (size_t) n, true);
      if (sv->cfg.transport == CS_PTZ_SERVE_UDP)
        cs_ptz_server_reset (sv->server);  /* datagrams never continue each other */
    }
  }
  advance_head (sv);
  pthread_mutex_unlock (&sv->lock);
  return CS_OK;
}

cs_status
cs_ptz_serve_step (cs_ptz_serve *sv, int timeout_ms)
{
  if (!sv || timeout_ms < 0 || timeout_ms > 10000)
    return CS_ERR_ARG;
  if (sv->thread_started)
    return CS_ERR_STATE;
  return serve_round (sv, timeout_ms);
}

static void *
serve_thread (void *p)
{
  cs_ptz_serve *sv = p;
  while (atomic_load (&sv->running))
    serve_round (sv, 10);
  return NULL;
}

cs_status
cs_ptz_serve_start (cs_ptz_serve *sv)
{
  if (!sv)
    return CS_ERR_ARG;
  if (sv->thread_started)
    return CS_OK;
  atomic_store (&sv->running, true);
  if (pthread_create (&sv->thread, NULL, serve_thread, sv) != 0) {
    atomic_store (&sv->running, false);
    return CS_ERR_NOMEM;
  }
  sv->thread_started = true;
  return CS_OK;
}

void
cs_ptz_serve_stop (cs_ptz_serve *sv)
{
  if (!sv || !sv->thread_started)
    return;
  atomic_store (&sv->running, false);
  pthread_join (sv->thread, NULL);
  sv->thread_started = false;
}
