/* colorservo-ptz — send one command to a pan-tilt head and print its reply.
 *
 *   colorservo-ptz --device DEV --protocol P [--address N] [--baud B] [--timeout MS]
 *                  [--pan-range LO:HI] [--tilt-range LO:HI]
 *                  [--onvif-profile TOKEN] [--onvif-pan-range DEG] [--onvif-tilt-range DEG]
 *                  [--max-rate PAN[:TILT]]
 *                  goto PAN TILT | rel PAN TILT | move PAN_SPEED TILT_SPEED | stop |
 *                  home | query
 *
 * DEV: a serial port, tcp://host:port, udp://host:port or (onvif) http://host[:port]/path,
 * the camera's PTZ service. Angles in degrees, speeds in deg/s. "query" prints
 * "pan=<deg> tilt=<deg>"; other commands print what the head answered (VISCA
 * ack/completion, PTU "*"/"!", ONVIF the SOAP response's name, nothing for Pelco/Maestro,
 * which do not acknowledge). ONVIF: the media profile token every request names
 * (default Profile_1) and the degrees at the generic spaces' ±1 (default 180 pan, 90
 * tilt), as pantiltsink's onvif-* properties. --max-rate: the deg/s of the top speed
 * (Pelco code 0x3F, VISCA's top code, ONVIF velocity 1; default the protocol's, 60
 * or VISCA 100/90), which `move` speeds are scaled to. Exit status: 0 done, 1
 * link/protocol failure, 2 usage.
 *
 * A goto or rel the protocol cannot express as given is refused (exit 2) rather than
 * sent wrapped or clamped: Pelco-D/P pan and tilt −180…180° (the wire wraps at 360°),
 * VISCA the model's range (colorservo/ptz.h: generic and EVI-D70 pan ±170°, tilt
 * −30…+90°; EVI-D30 ±100° / ±25°), Maestro the calibrated channel range (−90…+90°),
 * FLIR PTU pan ±180°, tilt ±90°, Pelco tilt ±90°, ONVIF ±onvif-pan-range /
 * ±onvif-tilt-range (the generic space's ±1); --pan-range/--tilt-range narrow
 * that to the head's own limits (a head clamps silently). rel moves by at most the
 * width of the range. Speeds are at most 1000 deg/s.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/link.h"
#include "colorservo/ptz.h"

static void
usage (FILE *f)
{
  fprintf (f,
      "usage: colorservo-ptz --device DEV --protocol P [--address N] [--baud B] "
      "[--timeout MS]\n"
      "                      [--pan-range LO:HI] [--tilt-range LO:HI]\n"
      "                      [--onvif-profile TOKEN] [--onvif-pan-range DEG] "
      "[--onvif-tilt-range DEG]\n"
      "                      [--max-rate PAN[:TILT]]\n"
      "                      goto PAN TILT | rel PAN TILT | move PAN_SPEED TILT_SPEED |\n"
      "                      stop | home | query\n"
      "  DEV: /dev/ttyUSB0, tcp://host:port, udp://host:port or (onvif)\n"
      "       http://host[:port]/path (the camera's PTZ service, e.g. /onvif/ptz_service)\n"
      "  P:   pelco-d, pelco-p, visca, visca-ip, flir-ptu, maestro, onvif\n"
      "  --pan-range/--tilt-range: the head's limits, deg; goto/rel outside them (or\n"
      "  outside what P can express) is refused\n"
      "  --onvif-profile: the media profile token (default Profile_1); --onvif-pan-range,\n"
      "  --onvif-tilt-range: degrees at the generic position space's 1 (default 180, 90)\n"
      "  --max-rate: deg/s at the top speed (ONVIF: at velocity 1), which move speeds\n"
      "  are scaled to; TILT defaults to PAN\n");
}

/* A number, or -1 (not one, or not finite). */
static int
num (const char *s, double *out)
{
  char *end = NULL;
  double v = strtod (s, &end);
  if (!s[0] || *end || !isfinite (v))
    return -1;
  *out = v;
  return 0;
}

/* The angles the protocol can express as given (see the comment at the top). */
static void
angle_range (const cs_ptz_config *pc, double pan[2], double tilt[2])
{
  switch (pc->protocol) {
    case CS_PTZ_VISCA:
    case CS_PTZ_VISCA_IP:
      if (pc->visca_model == CS_VISCA_EVI_D30) {
        pan[0] = -100, pan[1] = 100, tilt[0] = -25, tilt[1] = 25;
      } else {
        pan[0] = -170, pan[1] = 170, tilt[0] = -30, tilt[1] = 90;
      }
      break;
    case CS_PTZ_MAESTRO:
      pan[0] = fmin (pc->maestro_pan.deg_min, pc->maestro_pan.deg_max);
      pan[1] = fmax (pc->maestro_pan.deg_min, pc->maestro_pan.deg_max);
      tilt[0] = fmin (pc->maestro_tilt.deg_min, pc->maestro_tilt.deg_max);
      tilt[1] = fmax (pc->maestro_tilt.deg_min, pc->maestro_tilt.deg_max);
      break;
    case CS_PTZ_FLIR_PTU:
      pan[0] = -180, pan[1] = 180, tilt[0] = -90, tilt[1] = 90;
      break;
    case CS_PTZ_ONVIF:                       /* the generic space's −1 … 1 */
      pan[0] = -pc->onvif_pan_range, pan[1] = pc->onvif_pan_range;
      tilt[0] = -pc->onvif_tilt_range, tilt[1] = pc->onvif_tilt_range;
      break;
    default:                                 /* Pelco-D/P: hundredths 0..35999 */
      pan[0] = -180, pan[1] = 180, tilt[0] = -90, tilt[1] = 90;
      break;
  }
}

/* 0 when v (an absolute angle, or a relative move when rel) fits [lo, hi]. */
static int
check_angle (const char *what, double v, const double r[2], bool rel,
    const char *proto)
{
  double lo = rel ? -(r[1] - r[0]) : r[0], hi = rel ? r[1] - r[0] : r[1];
  if (v >= lo && v <= hi)
    return 0;
  fprintf (stderr, "colorservo-ptz: %s %g is outside %g..%g deg%s (%s and the given "
      "ranges); refused, nothing sent\n", what, v, lo, hi, rel ? " of move" : "", proto);
  return -1;
}

static double
now_ms (void)
{
  struct timespec ts;
  clock_gettime (CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

int
main (int argc, char **argv)
{
  const char *device = NULL, *proto_name = NULL;
  long address = 1, baud = 9600, timeout = 1000;
  double user_pan[2] = { -INFINITY, INFINITY }, user_tilt[2] = { -INFINITY, INFINITY };
  const char *onvif_profile = NULL;
  double onvif_range[2] = { 0, 0 };          /* pan, tilt; 0 = the default */
  double max_rate[2] = { 0, 0 };             /* pan, tilt deg/s; 0 = the default */
  int i = 1;
  for (; i < argc; i++) {
    const char *a = argv[i];
    if (a[0] != '-' || a[1] != '-')
      break;
    if (!strcmp (a, "--help")) {
      usage (stdout);
      return 0;
    }
    if (i + 1 >= argc) {
      fprintf (stderr, "colorservo-ptz: %s needs a value\n", a);
      return 2;
    }
    const char *v = argv[++i];
    char *end = NULL;
    if (!strcmp (a, "--device")) {
      device = v;
    } else if (!strcmp (a, "--pan-range") || !strcmp (a, "--tilt-range")) {
      double *r = a[2] == 'p' ? user_pan : user_tilt;
      const char *colon = strchr (v, ':');
      char lo[64];
      if (!colon || (size_t) (colon - v) >= sizeof lo) {
        fprintf (stderr, "colorservo-ptz: %s wants LO:HI, not '%s'\n", a, v);
        return 2;
      }
      memcpy (lo, v, (size_t) (colon - v));
      lo[colon - v] = '\0';
      if (num (lo, &r[0]) < 0 || num (colon + 1, &r[1]) < 0 || r[0] >= r[1]) {
        fprintf (stderr, "colorservo-ptz: %s wants LO:HI with LO < HI, not '%s'\n", a, v);
        return 2;
      }
    } else if (!strcmp (a, "--protocol")) {
      proto_name = v;
    } else if (!strcmp (a, "--max-rate")) {
      const char *colon = strchr (v, ':');
      char pan[64];
      const size_t n = colon ? (size_t) (colon - v) : strlen (v);
      if (n >= sizeof pan) {
        fprintf (stderr, "colorservo-ptz: --max-rate wants PAN[:TILT], not '%s'\n", v);
        return 2;
      }
      memcpy (pan, v, n);
      pan[n] = '\0';
      bool ok = num (pan, &max_rate[0]) == 0;
      max_rate[1] = max_rate[0];
      if (ok && colon)
        ok = num (colon + 1, &max_rate[1]) == 0;
      for (int k = 0; k < 2; k++)
        ok = ok && max_rate[k] > 0 && max_rate[k] <= 1000;
      if (!ok) {
        fprintf (stderr, "colorservo-ptz: --max-rate wants PAN[:TILT] in (0, 1000] deg/s, "
            "not '%s'\n", v);
        return 2;
      }
    } else if (!strcmp (a, "--onvif-profile")) {
      onvif_profile = v;
    } else if (!strcmp (a, "--onvif-pan-range") || !strcmp (a, "--onvif-tilt-range")) {
      double *r = &onvif_range[a[8] == 'p' ? 0 : 1];
      if (num (v, r) < 0 || *r <= 0 || *r > 3600) {
        fprintf (stderr, "colorservo-ptz: %s wants degrees in (0, 3600], not '%s'\n", a, v);
        return 2;
      }
    } else if (!strcmp (a, "--address") || !strcmp (a, "--baud") || !strcmp (a, "--timeout")) {
      errno = 0;
      long n = strtol (v, &end, 10);
      if (!v[0] || *end || errno || n < 1 || n > 4000000) {
        fprintf (stderr, "colorservo-ptz: bad value '%s' for %s\n", v, a);
        return 2;
      }
      if (a[2] == 'a')
        address = n;
      else if (a[2] == 'b')
        baud = n;
      else
        timeout = n > 60000 ? 60000 : n;
    } else {
      fprintf (stderr, "colorservo-ptz: unknown option '%s'\n", a);
      usage (stderr);
      return 2;
    }
  }
  if (!device || !proto_name || i >= argc) {
    usage (stderr);
    return 2;
  }
  cs_ptz_protocol proto;
  if (cs_ptz_protocol_from_name (proto_name, &proto) != CS_OK) {
    fprintf (stderr, "colorservo-ptz: unknown protocol '%s'\n", proto_name);
    return 2;
  }
  const char *verb = argv[i++];
  int nargs = argc - i;
  cs_ptz_request req = { 0 };
  double a1 = 0, a2 = 0;
  int want = 0;
  if (!strcmp (verb, "goto")) {
    req.type = CS_PTZ_REQ_GOTO;
    want = 2;
  } else if (!strcmp (verb, "rel")) {
    req.type = CS_PTZ_REQ_REL;
    want = 2;
  } else if (!strcmp (verb, "move")) {
    req.type = CS_PTZ_REQ_MOVE;
    want = 2;
  } else if (!strcmp (verb, "stop")) {
    req.type = CS_PTZ_REQ_STOP;
  } else if (!strcmp (verb, "home")) {
    req.type = CS_PTZ_REQ_HOME;
  } else if (!strcmp (verb, "query")) {
    req.type = CS_PTZ_REQ_QUERY;
  } else {
    fprintf (stderr, "colorservo-ptz: unknown command '%s'\n", verb);
    usage (stderr);
    return 2;
  }
  if (nargs != want) {
    fprintf (stderr, "colorservo-ptz: '%s' takes %d numeric argument%s, %d given\n", verb,
        want, want == 1 ? "" : "s", nargs);
    return 2;
  }
  for (int k = 0; k < want; k++) {
    if (num (argv[i + k], k == 0 ? &a1 : &a2) < 0) {
      fprintf (stderr, "colorservo-ptz: '%s' is not a finite number (%s %s)\n",
          argv[i + k], verb, k == 0 ? "pan" : "tilt");
      return 2;
    }
  }
  if (req.type == CS_PTZ_REQ_MOVE) {
    req.pan_rate = a1;
    req.tilt_rate = a2;
  } else {
    req.pan = a1;
    req.tilt = a2;
  }

  cs_ptz_config pc;
  cs_ptz_config_default (proto, &pc);
  pc.address = (int) address;
  if ((onvif_profile || onvif_range[0] > 0 || onvif_range[1] > 0) && proto != CS_PTZ_ONVIF) {
    fprintf (stderr, "colorservo-ptz: the --onvif-* options are for --protocol onvif\n");
    return 2;
  }
  if (onvif_profile) {
    if (strlen (onvif_profile) >= sizeof pc.onvif_profile) {
      fprintf (stderr, "colorservo-ptz: --onvif-profile is over %zu characters\n",
          sizeof pc.onvif_profile - 1);
      return 2;
    }
    strcpy (pc.onvif_profile, onvif_profile);
  }
  if (onvif_range[0] > 0)
    pc.onvif_pan_range = onvif_range[0];
  if (onvif_range[1] > 0)
    pc.onvif_tilt_range = onvif_range[1];
  if (max_rate[0] > 0) {
    pc.pan_max_rate = max_rate[0];
    pc.tilt_max_rate = max_rate[1];
  }
  /* the profile is the one ONVIF field the options set that can be malformed (the
   * address is checked at cs_ptz_client_create, with its own message) */
  if (proto == CS_PTZ_ONVIF && cs_ptz_config_validate (&pc) != CS_OK) {
    fprintf (stderr, "colorservo-ptz: --onvif-profile '%s' is not a token (empty or with "
        "spaces or markup)\n", pc.onvif_profile);
    return 2;
  }
  if (req.type == CS_PTZ_REQ_GOTO || req.type == CS_PTZ_REQ_REL) {
    double pr[2], tr[2];
    angle_range (&pc, pr, tr);
    pr[0] = fmax (pr[0], user_pan[0]);
    pr[1] = fmin (pr[1], user_pan[1]);
    tr[0] = fmax (tr[0], user_tilt[0]);
    tr[1] = fmin (tr[1], user_tilt[1]);
    if (pr[0] >= pr[1] || tr[0] >= tr[1]) {
      fprintf (stderr, "colorservo-ptz: --pan-range/--tilt-range do not overlap what %s "
          "can express\n", proto_name);
      return 2;
    }
    bool rel = req.type == CS_PTZ_REQ_REL;
    if (check_angle ("pan", a1, pr, rel, proto_name) < 0 ||
        check_angle ("tilt", a2, tr, rel, proto_name) < 0)
      return 2;
  } else if (req.type == CS_PTZ_REQ_MOVE && (fabs (a1) > 1000 || fabs (a2) > 1000)) {
    fprintf (stderr, "colorservo-ptz: speed %g deg/s is beyond 1000 deg/s; refused\n",
        fabs (a1) > 1000 ? a1 : a2);
    return 2;
  }
  cs_ptz_client *cli = NULL;
  if (cs_ptz_client_create (&pc, &cli) != CS_OK) {
    fprintf (stderr, "colorservo-ptz: address %ld is not valid for %s\n", address,
        proto_name);
    return 2;
  }
  cs_link_config lc;
  cs_link_config_default (&lc);
  lc.device = device;
  lc.baud = (int) baud;
  lc.connect_timeout_ms = (int) timeout;
  cs_link *link = NULL;
  char err[256];
  cs_status st = cs_link_open (&lc, &link, err, sizeof err);
  if (st != CS_OK) {
    fprintf (stderr, "colorservo-ptz: %s\n", err[0] ? err : cs_strerror (st));
    cs_ptz_client_destroy (cli);
    return st == CS_ERR_ARG ? 2 : 1;
  }
  int rc = 1;
  uint8_t out[2 * CS_PTZ_MAX_ENCODED];
  int n0 = cs_ptz_client_encode_init (cli, out, sizeof out);
  if (n0 < 0)
    n0 = 0;
  int n = cs_ptz_client_encode (cli, &req, out + n0, sizeof out - (size_t) n0);
  if (n < 0) {
    fprintf (stderr, "colorservo-ptz: %s cannot express '%s': %s\n", proto_name, verb,
        cs_strerror (n));
    rc = n == CS_ERR_UNSUPPORTED ? 1 : 2;
    goto out;
  }
  if ((st = cs_link_write (link, out, (size_t) (n0 + n), (int) timeout, NULL)) != CS_OK) {
    fprintf (stderr, "colorservo-ptz: %s\n", cs_link_error (link));
    goto out;
  }
  /* Replies: wait for the pose (query) or collect acknowledgements for a while. */
  double end = now_ms () + (req.type == CS_PTZ_REQ_QUERY ? timeout : fmin (timeout, 300));
  uint32_t seq = 0;
  uint8_t raw[2048];
  size_t n_raw = 0;
  while (now_ms () < end) {
    uint8_t in[512];
    size_t got = 0;
    st = cs_link_read (link, in, sizeof in, &got, (int) fmax (1, end - now_ms ()));
    if (st == CS_OK) {
      for (size_t k = 0; k < got && n_raw < sizeof raw; k++)
        raw[n_raw++] = in[k];
      cs_ptz_client_feed (cli, in, got);
    } else if (st != CS_ERR_TIMEOUT) {
      fprintf (stderr, "colorservo-ptz: %s\n", cs_link_error (link));
      goto out;
    }
    cs_ptz_client_feedback (cli, NULL, &seq);
    if (req.type == CS_PTZ_REQ_QUERY && seq > 0)
      break;
  }
  cs_ptz_feedback fb;
  cs_ptz_client_feedback (cli, &fb, &seq);
  if (req.type == CS_PTZ_REQ_QUERY) {
    if (seq == 0) {
      fprintf (stderr, "colorservo-ptz: no position reply within %ld ms%s\n", timeout,
          fb.n_bad ? " (malformed replies received)" : "");
      goto out;
    }
    printf ("pan=%.3f tilt=%.3f\n", fb.pan, fb.tilt);
  } else {
    printf ("sent %s (%d bytes): %u acknowledged, %u errors, %u malformed\n", verb, n,
        fb.n_acks, fb.n_errors, fb.n_bad);
    if (n_raw > 0) {
      /* The head's own words: text protocols as text, the others in hex. */
      printf ("reply:");
      if (proto == CS_PTZ_ONVIF) {
        /* the SOAP body's first element (the response or the Fault); the envelope
         * around it is long */
        raw[n_raw < sizeof raw ? n_raw : sizeof raw - 1] = '\0';
        const char *b = strstr ((const char *) raw, "Body");
        b = b ? strchr (b, '>') : NULL;
        b = b ? strchr (b, '<') : NULL;
        size_t k = b ? strcspn (b + 1, " />\r\n") : 0;
        printf (" %.*s", (int) k, b ? b + 1 : "(no SOAP body)");
        n_raw = 0;
      }
      for (size_t k = 0; k < n_raw; k++) {
        if (proto == CS_PTZ_FLIR_PTU)
          putchar (raw[k] == '\r' ? ' ' : (raw[k] == '\n' ? '|' : raw[k]));
        else
          printf (" %02X", raw[k]);
      }
      putchar ('\n');
    }
    if (fb.n_errors) {
      fprintf (stderr, "colorservo-ptz: the head answered with an error\n");
      goto out;
    }
  }
  rc = 0;
out:
  cs_link_close (link);
  cs_ptz_client_destroy (cli);
  return rc;
}
