/* bench/ptz — how long a command takes from the buffer entering pantiltsink to its
 * bytes arriving at the head, over TCP loopback (Pelco-D, 14-byte goto per command).
 * Baseline in the same run: the library path alone (cs_ptz_encode + cs_link_write).
 * Prints median, p99 and max in microseconds; no pass/fail. */
#include <arpa/inet.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <math.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "colorservo/link.h"
#include "colorservo/ptcmd.h"
#include "colorservo/ptz.h"

#define N_CMDS 600
#define FRAME 14                 /* Pelco-D set pan + set tilt */

typedef struct {
  int lfd;
  pthread_mutex_t m;
  pthread_cond_t c;
  size_t bytes;                  /* received on the current connection */
  gint64 arrival[N_CMDS + 8];    /* monotonic µs when command k was complete */
  int done;
  int quit;
} Listener;

static void *
listen_thread (void *p)
{
  Listener *L = p;
  while (!L->quit) {
    int fd = accept (L->lfd, NULL, NULL);
    if (fd < 0)
      break;
    pthread_mutex_lock (&L->m);
    L->bytes = 0;
    L->done = 0;
    pthread_mutex_unlock (&L->m);
    uint8_t buf[4096];
    ssize_t n;
    while ((n = recv (fd, buf, sizeof buf, 0)) > 0) {
      gint64 t = g_get_monotonic_time ();
      pthread_mutex_lock (&L->m);
      L->bytes += (size_t) n;
      while ((size_t) (L->done + 1) * FRAME <= L->bytes && L->done < N_CMDS + 8)
        L->arrival[L->done++] = t;
      pthread_cond_broadcast (&L->c);
      pthread_mutex_unlock (&L->m);
    }
    close (fd);
  }
  return NULL;
}

/* Waits until command k arrived; returns its arrival time or −1 after 1 s. */
static gint64
wait_arrival (Listener *L, int k)
{
  gint64 end = g_get_monotonic_time () + G_USEC_PER_SEC;
  gint64 t = -1;
  pthread_mutex_lock (&L->m);
  while (L->done <= k) {
    struct timespec ts;
    clock_gettime (CLOCK_REALTIME, &ts);
    ts.tv_nsec += 20 * 1000000L;
    if (ts.tv_nsec >= 1000000000L) {
      ts.tv_sec++;
      ts.tv_nsec -= 1000000000L;
    }
    pthread_cond_timedwait (&L->c, &L->m, &ts);
    if (g_get_monotonic_time () > end)
      break;
  }
  if (L->done > k)
    t = L->arrival[k];
  pthread_mutex_unlock (&L->m);
  return t;
}

static int
cmp_d (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;
  return x < y ? -1 : x > y;
}

static void
report (const char *name, double *lat, int n)
{
  if (n == 0) {
    printf ("%-28s no samples\n", name);
    return;
  }
  qsort (lat, (size_t) n, sizeof *lat, cmp_d);
  double mean = 0;
  for (int i = 0; i < n; i++)
    mean += lat[i];
  mean /= n;
  printf ("%-28s n=%d median=%.1f us p99=%.1f us max=%.1f us mean=%.1f us\n", name, n,
      lat[n / 2], lat[(int) floor (0.99 * (n - 1))], lat[n - 1], mean);
}

int
main (int argc, char **argv)
{
  gst_init (&argc, &argv);
  /* Refuse to run without what is measured: the element (the plugin from the build
   * tree, GST_PLUGIN_PATH_1_0 as `meson test --benchmark` sets it). */
  GstElementFactory *f = gst_element_factory_find ("pantiltsink");
  if (!f) {
    fprintf (stderr, "bench_ptz: no pantiltsink element: run it with "
        "GST_PLUGIN_PATH_1_0=<build>/plugins (meson test -C build --benchmark ptz)\n");
    return 2;
  }
  gst_object_unref (f);
  Listener L = {.quit = 0 };
  pthread_mutex_init (&L.m, NULL);
  pthread_cond_init (&L.c, NULL);
  L.lfd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a = {.sin_family = AF_INET,.sin_addr.s_addr = htonl (INADDR_LOOPBACK) };
  if (bind (L.lfd, (struct sockaddr *) &a, sizeof a) < 0 || listen (L.lfd, 4) < 0) {
    perror ("bench_ptz: listen");
    return 1;
  }
  socklen_t al = sizeof a;
  getsockname (L.lfd, (struct sockaddr *) &a, &al);
  int port = ntohs (a.sin_port);
  pthread_t th;
  pthread_create (&th, NULL, listen_thread, &L);
  char dev[64];
  snprintf (dev, sizeof dev, "tcp://127.0.0.1:%d", port);
  static double lat_lib[N_CMDS], lat_sink[N_CMDS];
  int n_lib = 0, n_sink = 0;

  /* Baseline: the library path. */
  {
    cs_link_config lc;
    cs_link_config_default (&lc);
    lc.device = dev;
    cs_link *l = NULL;
    char err[256];
    if (cs_link_open (&lc, &l, err, sizeof err) != CS_OK) {
      fprintf (stderr, "bench_ptz: %s\n", err);
      return 1;
    }
    cs_ptz_config pc;
    cs_ptz_config_default (CS_PTZ_PELCO_D, &pc);
    g_usleep (50000);
    for (int k = 0; k < N_CMDS; k++) {
      cs_ptz_request r = {.type = CS_PTZ_REQ_GOTO,.pan = (k % 2) * 0.01 };
      uint8_t b[CS_PTZ_MAX_ENCODED];
      gint64 t0 = g_get_monotonic_time ();
      int n = cs_ptz_encode (&pc, &r, 0, b, sizeof b);
      cs_link_write (l, b, (size_t) n, 500, NULL);
      gint64 t1 = wait_arrival (&L, k);
      if (t1 >= 0)
        lat_lib[n_lib++] = (double) (t1 - t0);
      g_usleep (2000);
    }
    cs_link_close (l);
    g_usleep (100000);
  }

  /* The element: appsrc → pantiltsink, queries off so every byte is a command. */
  gchar *desc = g_strdup_printf ("appsrc name=src is-live=true format=time "
      "caps=\"application/x-pan-tilt,format=(string)ptc1\" ! pantiltsink name=sink "
      "device=%s protocol=pelco-d query-rate=0", dev);
  GError *gerr = NULL;
  GstElement *pipe = gst_parse_launch (desc, &gerr);
  g_free (desc);
  if (!pipe || gerr) {
    fprintf (stderr, "bench_ptz: %s (is the plugin on GST_PLUGIN_PATH_1_0?)\n",
        gerr ? gerr->message : "pipeline");
    return 1;
  }
  GstElement *src = gst_bin_get_by_name (GST_BIN (pipe), "src");
  gst_element_set_state (pipe, GST_STATE_PLAYING);
  gst_element_get_state (pipe, NULL, NULL, 2 * GST_SECOND);
  g_usleep (100000);
  for (int k = 0; k < N_CMDS + 1; k++) {
    cs_ptcmd c = {.seq = (guint32) k,.t = -1,.mode = CS_PTCMD_ABS,.pan = (k % 2) * 0.01 };
    char line[CS_PTCMD_MAX_LINE];
    int n = cs_ptcmd_format (&c, line, sizeof line);
    GstBuffer *buf = gst_buffer_new_memdup (line, (gsize) n);
    gint64 t0 = g_get_monotonic_time ();
    gst_app_src_push_buffer (GST_APP_SRC (src), buf);
    gint64 t1 = wait_arrival (&L, k);
    if (k > 0 && t1 >= 0)        /* command 0 is the warm-up (head position unknown) */
      lat_sink[n_sink++] = (double) (t1 - t0);
    g_usleep (2000);
  }
  gst_element_set_state (pipe, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (pipe);

  printf ("bench/ptz: command in → bytes on the wire, TCP loopback, Pelco-D goto (14 B)\n");
  report ("library encode+write", lat_lib, n_lib);
  report ("pantiltsink (appsrc push)", lat_sink, n_sink);
  if (n_lib && n_sink)
    printf ("ratio (median) sink/library: %.2f\n", lat_sink[n_sink / 2] / lat_lib[n_lib / 2]);
  L.quit = 1;
  shutdown (L.lfd, SHUT_RDWR);
  close (L.lfd);
  pthread_join (th, NULL);
  if (n_lib < N_CMDS / 2 || n_sink < N_CMDS / 2) {
    fprintf (stderr, "bench_ptz: too few commands arrived (library %d, element %d of %d)\n",
        n_lib, n_sink, N_CMDS);
    return 1;
  }
  return 0;
}
