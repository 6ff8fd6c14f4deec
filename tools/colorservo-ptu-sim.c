/* colorservo-ptu-sim — a simulated pan-tilt head on a loopback port.
 *
 *   colorservo-ptu-sim --protocol P (--tcp PORT | --udp PORT) [--address N]
 *                      [--host 127.X.Y.Z] [--head SPEC] [--log FILE] [--duration S]
 *                      [--quiet]
 *
 * Serves the head model of colorservo/head.h on 127.0.0.1:PORT (or another loopback
 * address given by --host) speaking protocol P
 * (--head SPEC: the head model as key=value pairs on the defaults, e.g.
 * "dynamics=integrator,pan-rate=90,tilt-rate=60,accel=off,table=pelco,quantum=0.01,
 * jitter=0.02"; the keys are those of cs_head_config_parse in colorservo/head.h)
 * (pelco-d, pelco-p, visca, visca-ip, flir-ptu, maestro), answers position queries,
 * logs every decoded command (to FILE, or stderr) with the simulated time, prints the
 * pose once a second, and exits cleanly on SIGINT/SIGTERM or after --duration seconds.
 * PORT 0 picks a free port; the port in use is printed on the first line of stdout:
 *   listening tcp HOST:PORT protocol P
 * One controller at a time: a second one while the first is active is refused and
 * logged as WARN (colorservo/ptzserver.h). FILE must be a regular file: a symlink,
 * device or FIFO is refused (exit 2; omit --log for stderr); each line is one write.
 */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/ptzserver.h"
#include "colorservo/rowfile.h"

static volatile sig_atomic_t stop_requested = 0;

static void
on_signal (int sig)
{
  (void) sig;
  stop_requested = 1;
}

typedef struct {
  cs_rowfile *rf;          /* --log FILE, one write per line; NULL: stderr */
  cs_head *head;
  bool failed;
} log_ctx;

static void
log_line (cs_log_level level, const char *msg, void *ud)
{
  log_ctx *c = ud;
  cs_head_pose p = cs_head_get_pose (c->head);
  const char *tag = level == CS_LOG_WARNING ? "WARN" : "recv";
  if (!c->rf) {
    fprintf (stderr, "%10.3f %s %s\n", p.time, tag, msg);
    return;
  }
  cs_rowfile_printf (c->rf, "%10.3f %s %s\n", p.time, tag, msg);
  if (!c->failed && cs_rowfile_commit (c->rf) != CS_OK) {
    fprintf (stderr, "colorservo-ptu-sim: %s (logging stopped)\n", cs_rowfile_error (c->rf));
    c->failed = true;
  }
}

static void
usage (FILE *f)
{
  fprintf (f,
      "usage: colorservo-ptu-sim --protocol P (--tcp PORT | --udp PORT) [--address N]\n"
      "                          [--host 127.X.Y.Z] [--head SPEC]\n"
      "                          [--log FILE] [--duration S] [--quiet]\n"
      "  P: pelco-d, pelco-p, visca, visca-ip, flir-ptu, maestro\n"
      "  SPEC: head model, key=value,... : dynamics=second-order|first-order|integrator,\n"
      "        wn=, zeta=, tau=, rate=, accel= (0|off = none), min=, max= (pan-/tilt-\n"
      "        prefixed for one axis), latency=, table=linear|pelco, quantum=,\n"
      "        report-delay=, jitter=, position-only=0|1, seed=\n"
      "  PORT: 0..65535 on HOST, a loopback address (default 127.0.0.1; 0 = any free\n"
      "        port, printed)\n");
}

static int
parse_int (const char *s, long lo, long hi, long *out)
{
  char *end = NULL;
  errno = 0;
  long v = strtol (s, &end, 10);
  if (!s[0] || *end || errno || v < lo || v > hi)
    return -1;
  *out = v;
  return 0;
}

int
main (int argc, char **argv)
{
  const char *proto_name = NULL, *log_path = NULL, *host = "127.0.0.1";
  const char *head_spec = NULL;
  long port = -1, address = 1;
  double duration = 0;
  int transport = -1;
  int quiet = 0;

  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp (a, "--help") || !strcmp (a, "-h")) {
      usage (stdout);
      return 0;
    } else if (!strcmp (a, "--quiet")) {
      quiet = 1;
      continue;
    }
    if (!v) {
      fprintf (stderr, "colorservo-ptu-sim: %s needs a value\n", a);
      usage (stderr);
      return 2;
    }
    i++;
    if (!strcmp (a, "--protocol")) {
      proto_name = v;
    } else if (!strcmp (a, "--tcp") || !strcmp (a, "--udp")) {
      if (parse_int (v, 0, 65535, &port) < 0) {
        fprintf (stderr, "colorservo-ptu-sim: bad port '%s' (0..65535)\n", v);
        return 2;
      }
      transport = a[2] == 't' ? CS_PTZ_SERVE_TCP : CS_PTZ_SERVE_UDP;
    } else if (!strcmp (a, "--address")) {
      if (parse_int (v, 1, 255, &address) < 0) {
        fprintf (stderr, "colorservo-ptu-sim: bad address '%s'\n", v);
        return 2;
      }
    } else if (!strcmp (a, "--host")) {
      host = v;
    } else if (!strcmp (a, "--head")) {
      head_spec = v;
    } else if (!strcmp (a, "--log")) {
      log_path = v;
    } else if (!strcmp (a, "--duration")) {
      char *end = NULL;
      duration = strtod (v, &end);
      if (*end || !(duration > 0) || duration > 1e7) {
        fprintf (stderr, "colorservo-ptu-sim: bad duration '%s' (seconds > 0)\n", v);
        return 2;
      }
    } else {
      fprintf (stderr, "colorservo-ptu-sim: unknown option '%s'\n", a);
      usage (stderr);
      return 2;
    }
  }
  cs_ptz_protocol proto;
  if (!proto_name || cs_ptz_protocol_from_name (proto_name, &proto) != CS_OK) {
    fprintf (stderr, "colorservo-ptu-sim: --protocol must be one of pelco-d, pelco-p, "
        "visca, visca-ip, flir-ptu, maestro\n");
    return 2;
  }
  if (proto == CS_PTZ_ONVIF) {
    fprintf (stderr, "colorservo-ptu-sim: onvif is not simulated (the simulated heads "
        "speak the byte protocols: pelco-d, pelco-p, visca, visca-ip, flir-ptu, "
        "maestro)\n");
    return 2;
  }
  if (transport < 0) {
    fprintf (stderr, "colorservo-ptu-sim: give --tcp PORT or --udp PORT\n");
    return 2;
  }

  cs_head_config hc;
  cs_head_config_default (&hc);
  {
    char err[256];
    if (cs_head_config_parse (&hc, head_spec, err, sizeof err) != CS_OK) {
      fprintf (stderr, "colorservo-ptu-sim: --head: %s\n", err);
      return 2;
    }
  }
  cs_head *head = NULL;
  cs_ptz_config pc;
  cs_ptz_config_default (proto, &pc);
  pc.address = (int) address;
  cs_ptz_server *srv = NULL;
  cs_ptz_serve *sv = NULL;
  cs_rowfile *logf = NULL;
  int rc = 1;
  cs_status st;

  if ((st = cs_head_create (&hc, &head)) != CS_OK) {
    fprintf (stderr, "colorservo-ptu-sim: head: %s\n", cs_strerror (st));
    goto out;
  }
  if ((st = cs_ptz_server_create (&pc, head, &srv)) != CS_OK) {
    fprintf (stderr, "colorservo-ptu-sim: address %ld is not valid for %s\n", address,
        proto_name);
    rc = 2;
    goto out;
  }
  if (log_path) {
    /* a regular file only: never through a symlink, never a device or FIFO (omit
     * --log for stderr) */
    char err[512];
    cs_rowfile_config rc_cfg = { .path = log_path, .allow_special = false };
    if (cs_rowfile_open (&rc_cfg, &logf, err, sizeof err) != CS_OK) {
      fprintf (stderr, "colorservo-ptu-sim: cannot open log: %s\n", err);
      rc = 2;
      goto out;
    }
  }
  log_ctx lc = { logf, head, false };
  cs_ptz_server_set_log (srv, log_line, &lc);
  cs_ptz_serve_config sc = { .transport = (cs_ptz_serve_transport) transport,
    .port = (int) port, .step_head = true, .host = host };
  if ((st = cs_ptz_serve_create (&sc, srv, &sv)) != CS_OK) {
    fprintf (stderr, "colorservo-ptu-sim: cannot listen on %s:%ld: %s\n", host, port,
        st == CS_ERR_ARG ? "not a 127.x.y.z address" : strerror (errno));
    goto out;
  }
  cs_ptz_serve_set_log (sv, log_line, &lc);
  printf ("listening %s %s:%d protocol %s\n", transport == CS_PTZ_SERVE_TCP ? "tcp" :
      "udp", host, cs_ptz_serve_port (sv), proto_name);
  fflush (stdout);

  struct sigaction sa;
  memset (&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction (SIGINT, &sa, NULL);
  sigaction (SIGTERM, &sa, NULL);

  struct timespec t0, now;
  clock_gettime (CLOCK_MONOTONIC, &t0);
  double next_print = 1.0;
  while (!stop_requested) {
    if ((st = cs_ptz_serve_step (sv, 20)) != CS_OK) {
      fprintf (stderr, "colorservo-ptu-sim: %s\n", cs_strerror (st));
      goto out;
    }
    clock_gettime (CLOCK_MONOTONIC, &now);
    double el = (now.tv_sec - t0.tv_sec) + (now.tv_nsec - t0.tv_nsec) * 1e-9;
    if (!quiet && el >= next_print) {
      cs_head_pose p = cs_head_get_pose (head);
      printf ("t=%.1f pan=%.3f tilt=%.3f pan_rate=%.2f tilt_rate=%.2f\n", el, p.pan, p.tilt,
          p.pan_rate, p.tilt_rate);
      fflush (stdout);
      next_print += 1.0;
    }
    if (duration > 0 && el >= duration)
      break;
  }
  cs_ptz_server_stats ss;
  cs_ptz_server_get_stats (srv, &ss);
  printf ("exit: %u commands, %u queries, %u rejected, %zu bytes\n", ss.n_commands,
      ss.n_queries, ss.n_bad, ss.n_bytes);
  rc = 0;

out:
  cs_ptz_serve_destroy (sv);
  cs_ptz_server_destroy (srv);
  cs_head_destroy (head);
  cs_rowfile_close (logf);
  return rc;
}
