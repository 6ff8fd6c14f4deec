/* bench/window — per-frame cost of windowed vs full-frame classification (paper
 * section 3.5: "in order to increase the tracking sampling rate … a search window").
 *
 * A ~100 px orange ball (radius 50) moves across a textured 1920×1080 scene
 * (tests/common/synth). The same classifier (lib/colour, eq. 10–12) runs on
 *  - the full frame every frame, and
 *  - the LMS-predicted window (lib/window, eq. 46–49), fed back each frame with the
 *    centroid and spread of the mask inside the window.
 * The model is built by filling cs_model from patches of the ball under two lights.
 * Both runs write the full-frame mask and measure the target the same way: the
 * classifier's own moments (cs_classify_stats, centroid and spread). Timed are
 * cs_classifier_run, plus the window's prediction for the windowed run; rendering
 * is not. Prints ms/frame for both and the ratio, and how often the
 * windowed run found the ball (a fast window that loses the target is worthless).
 *
 * Frame and masks are cs_frame_alloc memory (2 MiB pages where the system has
 * transparent huge pages), as colorclassify's buffer pool gives upstream and its
 * own masks use; the same cold passes are repeated on malloc'd frame and masks
 * (4 KiB pages, what an element gets from an upstream that ignores the pool).
 * A window's ~200 short rows each sit on another 4 KiB page, so there the cold
 * window pays a TLB miss and page walk per row; the streaming full frame hardly
 * (measured in-process, same code, frame and masks on 2 MiB against 4 KiB pages:
 * the cold window 9–15 % faster, the full frame unchanged within ±3 %).
 *
 * Also measured: the classifier's fixed cost per call (a 16×16 roi), which bounds
 * the speed-up whatever the window size.
 * Times are CPU time of the benchmark thread (the machine may be shared), medians
 * over the frames; "cold" is one pass over a new frame (copied into the pass's
 * buffer, as upstream writes a capture, then the caches evicted), "warm" the minimum
 * of repeats on the same frame.
 *
 * Usage: bench_window [frames]   (default 24)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "colorservo/window.h"
#include "synth.h"

#define W 1920
#define H 1080
#define RADIUS 50.0

static double
now_s (void)
{
  struct timespec ts;
  /* CPU time of this thread: the machine is shared, wall time would count others */
  clock_gettime (CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void
scene_at (synth_scene *s, int k)
{
  synth_scene_default (s, W, H);
  s->radius = RADIUS;
  s->cx = 300.0 + 9.0 * k;                 /* 9 px/frame to the right */
  s->cy = 540.0 + 120.0 * sin (k / 15.0);  /* and a slow vertical swing */
  s->noise_seed = 100 + k;
}

/* One lighting condition of the model from n patch pixels of the ball. */
static int
fill_condition (cs_condition *c, const uint8_t *rgb, int n)
{
  double s1 = 0, s3 = 0, s11 = 0, s33 = 0, s13 = 0, sc = 0, scc = 0, s2 = 0;
  int m = 0;
  for (int i = 0; i < n; i++) {
    double h[3], chroma;
    if (!cs_l1l2l3 (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], CS_ACHROMATIC_DEFAULT, h,
            &chroma))
      continue;
    s1 += h[0]; s2 += h[1]; s3 += h[2];
    s11 += h[0] * h[0]; s33 += h[2] * h[2]; s13 += h[0] * h[2];
    sc += chroma; scc += chroma * chroma;
    m++;
  }
  if (m < 10)
    return -1;
  memset (c, 0, sizeof *c);
  c->h_n[0] = s1 / m;
  c->h_n[1] = s2 / m;
  c->h_n[2] = s3 / m;
  c->cov[0][0] = s11 / m - c->h_n[0] * c->h_n[0] + 1e-4;
  c->cov[1][1] = s33 / m - c->h_n[2] * c->h_n[2] + 1e-4;
  c->cov[0][1] = c->cov[1][0] = s13 / m - c->h_n[0] * c->h_n[2];
  c->chroma_mean = sc / m;
  c->chroma_var = scc / m - c->chroma_mean * c->chroma_mean + 1e-4;
  c->usage = m;
  c->learned = true;
  return 0;
}

static int
build_model (cs_model *model)
{
  memset (model, 0, sizeof *model);
  model->version = CS_MODEL_VERSION;
  model->n_e = 1;
  synth_light lights[2] = { synth_light_neutral (1.0), synth_light_warm (1.0) };
  enum { NPIX = 2000 };
  static uint8_t rgb[3 * NPIX];
  for (int l = 0; l < 2; l++) {
    synth_scene s;
    scene_at (&s, 0);
    s.light = lights[l];
    if (synth_patch (&s, NPIX, 7 + l, rgb) != 0 || fill_condition (&model->cond[l], rgb,
            NPIX) != 0)
      return -1;
    model->cond[l].weight = 0.5;
    model->cond[l].q_e[0] = 1.0;
  }
  model->n_conditions = 2;
  model->n_frames = 2;
  model->n_pixels = NPIX;
  model->r_inv[0][0] = 1.0;
  snprintf (model->name, sizeof model->name, "orange ball (bench)");
  return 0;
}

/* The target's centre and spread from the classifier's moments; false when
 * (almost) nothing was found. */
static bool
target_of (const cs_classify_stats *st, double *cx, double *cy, double *sx, double *sy)
{
  if (st->n_target < 20)
    return false;
  *cx = st->target_cx;
  *cy = st->target_cy;
  *sx = sqrt (st->target_var_x);
  *sy = sqrt (st->target_var_y);
  return true;
}

static int
cmp_double (const void *a, const void *b)
{
  const double x = *(const double *) a, y = *(const double *) b;
  return x < y ? -1 : x > y;
}

/* Median of n values (sorts v); robust to the preemption spikes of a shared box. */
static double
median (double *v, int n)
{
  qsort (v, n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Every timed pass starts from the same cold state, as in a pipeline where a new
 * capture arrives and other elements ran in between: 256 MiB of unrelated memory is
 * written and read first, evicting the image, the classifier's tables and the page
 * tables from every cache level. (16 MiB, more than L2, was used before: on the
 * shared VMs we measure on, the last-level cache is larger, and what survived in it
 * depended on what ran just before the pass.) Without it the pass timed second
 * would find the tables warmed by the first. */
#define EVICT_BYTES (256u << 20)

static void
evict_caches (uint8_t *scratch)
{
  static unsigned round;
  volatile unsigned acc = 0;
  memset (scratch, (int) (++round & 0xff), EVICT_BYTES);
  for (size_t i = 0; i < EVICT_BYTES; i += 64)
    acc += scratch[i];
  (void) acc;
}

/* One cold pass: the new frame arrives in dst (copied from src, as upstream writes a
 * capture into the buffer), other work evicts the caches, then the call is timed
 * (*dt, s). */
static cs_status
cold_pass (cs_classifier *cls, uint8_t *dst, const uint8_t *src, const cs_image *img,
    cs_rect roi, uint8_t *mask, uint8_t *scratch, cs_classify_stats *stats, double *dt)
{
  memcpy (dst, src, (size_t) img->stride * img->height);
  evict_caches (scratch);
  const double t0 = now_s ();
  const cs_status st = cs_classifier_run (cls, img, roi, NULL, mask, NULL, img->width,
      stats);
  *dt = now_s () - t0;
  return st;
}

enum { T_FULL, T_WIN, T_WIN_CLS, T_BBOX, T_TINY, T_WARM_WIN, T_WARM_FULL, T_FULL_4K,
  T_WIN_4K, N_T };

int
main (int argc, char **argv)
{
  const int frames = argc > 1 ? atoi (argv[1]) : 24;
  if (frames < 4 || frames > 10000) {
    fprintf (stderr, "usage: %s [frames 4..10000]\n", argv[0]);
    return 2;
  }
  cs_model model;
  if (build_model (&model) != 0) {
    fprintf (stderr, "bench_window: could not build the model\n");
    return 1;
  }
  /* one classifier per timed series (their states must not disturb each other) */
  cs_classifier *full = NULL, *win = NULL, *probe = NULL, *full_4k = NULL, *win_4k = NULL;
  cs_status st = cs_classifier_create (&model, NULL, &full);
  if (st == CS_OK)
    st = cs_classifier_create (&model, NULL, &win);
  if (st == CS_OK)
    st = cs_classifier_create (&model, NULL, &probe);
  if (st == CS_OK)
    st = cs_classifier_create (&model, NULL, &full_4k);
  if (st == CS_OK)
    st = cs_classifier_create (&model, NULL, &win_4k);
  if (st != CS_OK) {
    fprintf (stderr, "bench_window: classifier: %s\n", cs_strerror (st));
    return 1;
  }
  cs_window_config wc;
  cs_window_config_default (&wc, W, H);
  cs_window_predictor *pred = NULL;
  if ((st = cs_window_predictor_create (&wc, &pred)) != CS_OK) {
    fprintf (stderr, "bench_window: predictor: %s\n", cs_strerror (st));
    return 1;
  }

  const int stride = 3 * W;
  bool huge = false, huge_m = false, huge_w = false;
  uint8_t *rgb = cs_frame_alloc ((size_t) stride * H, &huge);
  uint8_t *mask_full = cs_frame_alloc ((size_t) W * H, &huge_m);
  uint8_t *mask_win = cs_frame_alloc ((size_t) W * H, &huge_w);
  uint8_t *rgb_4k = malloc ((size_t) stride * H);
  uint8_t *mask_full_4k = calloc ((size_t) W * H, 1);
  uint8_t *mask_win_4k = calloc ((size_t) W * H, 1);
  uint8_t *src = malloc ((size_t) stride * H);
  uint8_t *scratch = malloc (EVICT_BYTES);
  double *t[N_T];
  for (int i = 0; i < N_T; i++)
    t[i] = calloc (frames, sizeof (double));
  if (!rgb || !mask_full || !mask_win || !rgb_4k || !mask_full_4k || !mask_win_4k
      || !src || !scratch || !t[N_T - 1])
    return 1;

  double area = 0, err_full = 0, err_win = 0;
  double cand_full = 0, cand_win = 0, cand_bbox = 0;
  int found_full = 0, found_win = 0, n_timed = 0, n_fallback = 0;
  for (int k = 0; k < frames; k++) {
    synth_scene s;
    scene_at (&s, k);
    if (synth_render (&s, src, stride, NULL, 0) != 0)
      return 1;
    const cs_image img = { rgb, W, H, stride, CS_PIX_RGB };
    const cs_image img_4k = { rgb_4k, W, H, stride, CS_PIX_RGB };
    const cs_rect all = { 0, 0, W, H };
    double cx = 0, cy = 0, sx = 0, sy = 0;
    cs_window w;
    cs_window_predictor_current (pred, &w);

    /* four cold passes: windowed and full, on huge-page and on 4 KiB-page memory;
     * which memory goes first alternates (whatever ran before the first pass then
     * weighs on both alike) */
    cs_classify_stats sw0, sf0;
    double dt[4];
    for (int j = 0; j < 2 && st == CS_OK; j++) {
      const int small = (j + k) & 1;
      uint8_t *dst = small ? rgb_4k : rgb;
      const cs_image *im = small ? &img_4k : &img;
      st = cold_pass (small ? win_4k : win, dst, src, im, w.rect, small ? mask_win_4k
          : mask_win, scratch, small ? NULL : &sw0, &dt[2 * small]);
      if (st == CS_OK)
        st = cold_pass (small ? full_4k : full, dst, src, im, all, small ? mask_full_4k
            : mask_full, scratch, small ? NULL : &sf0, &dt[2 * small + 1]);
    }
    if (st != CS_OK) {
      fprintf (stderr, "bench_window: classification: %s\n", cs_strerror (st));
      return 1;
    }
    /* the window's prediction from the windowed pass's detection, timed too */
    const double t1 = now_s ();
    cs_window_obs obs = { .lost = true };
    if (target_of (&sw0, &cx, &cy, &sx, &sy)) {
      obs.lost = false;
      obs.cx = cx; obs.cy = cy; obs.sigma_x = sx; obs.sigma_y = sy;
    }
    cs_window_predictor_update (pred, &obs, NULL);
    const double t2 = now_s ();
    if (!obs.lost) {
      found_win++;
      err_win += hypot (cx - s.cx, cy - s.cy);
    }
    if (w.fallback)
      n_fallback++;
    if (target_of (&sf0, &cx, &cy, &sx, &sy)) {
      found_full++;
      err_full += hypot (cx - s.cx, cy - s.cy);
    }

    /* bounds, on a classifier of their own (its state must not disturb `win`):
     * the cost of the ball's own bounding box, which every window has to pay, and
     * the fixed cost of a call (16×16 roi) */
    const cs_rect bbox = { (int) floor (s.cx - RADIUS), (int) floor (s.cy - RADIUS),
      (int) (2 * RADIUS) + 2, (int) (2 * RADIUS) + 2 };
    const cs_rect tiny = { (int) s.cx - 8, (int) s.cy - 8, 16, 16 };
    cs_classify_stats sf, sw, sb;
    const double t5 = now_s ();
    st = cs_classifier_run (probe, &img, bbox, NULL, NULL, NULL, W, &sb);
    const double t6 = now_s ();
    if (st == CS_OK)
      st = cs_classifier_run (probe, &img, tiny, NULL, NULL, NULL, W, NULL);
    const double t7 = now_s ();
    /* warm: the same frame again, minimum of repeats (image and tables in cache):
     * the classifier's throughput, against the cold single pass above, which is
     * what a pipeline sees for a freshly captured frame */
    double warm_win = 1e9, warm_full = 1e9;
    for (int r = 0; r < 5 && st == CS_OK; r++) {
      const double a = now_s ();
      st = cs_classifier_run (probe, &img, w.rect, NULL, NULL, NULL, W, NULL);
      const double b = now_s ();
      warm_win = fmin (warm_win, b - a);
    }
    for (int r = 0; r < 3 && st == CS_OK; r++) {
      const double a = now_s ();
      st = cs_classifier_run (probe, &img, all, NULL, NULL, NULL, W, NULL);
      const double b = now_s ();
      warm_full = fmin (warm_full, b - a);
    }
    /* candidate counts (pixels that need the full evaluation), outside the timing */
    if (st == CS_OK)
      st = cs_classifier_run (probe, &img, all, NULL, NULL, NULL, W, &sf);
    if (st == CS_OK)
      st = cs_classifier_run (probe, &img, w.rect, NULL, NULL, NULL, W, &sw);
    if (st != CS_OK)
      return 1;

    if (k >= 2) {               /* skip the first frames: warm-up, fallback */
      t[T_WIN][n_timed] = dt[0] + (t2 - t1);
      t[T_WIN_CLS][n_timed] = dt[0];
      t[T_FULL][n_timed] = dt[1];
      t[T_BBOX][n_timed] = t6 - t5;
      t[T_TINY][n_timed] = t7 - t6;
      t[T_WARM_WIN][n_timed] = warm_win;
      t[T_WARM_FULL][n_timed] = warm_full;
      t[T_WIN_4K][n_timed] = dt[2];
      t[T_FULL_4K][n_timed] = dt[3];
      cand_full += sf.n_candidates;
      cand_win += sw.n_candidates;
      cand_bbox += sb.n_candidates;
      area += (double) w.rect.width * w.rect.height / ((double) W * H);
      n_timed++;
    }
  }

  double ms[N_T];
  for (int i = 0; i < N_T; i++)
    ms[i] = 1e3 * median (t[i], n_timed);
  printf ("bench/window: %d frames of %dx%d, ball radius %.0f px, %d timed "
      "(median CPU ms per frame)\n", frames, W, H, RADIUS, n_timed);
  printf ("  memory     : frame and masks from cs_frame_alloc, huge pages %s "
      "(as colorclassify's pool provides)\n", huge && huge_m && huge_w ? "advised"
      : "unavailable (4 KiB pages)");
  printf ("  full frame : %8.3f ms/frame  found %d/%d  mean centre error %.2f px  "
      "%.0f candidates/frame\n", ms[T_FULL], found_full, frames,
      found_full ? err_full / found_full : NAN, cand_full / n_timed);
  printf ("  windowed   : %8.3f ms/frame  found %d/%d  mean centre error %.2f px  "
      "%.0f candidates/frame\n               mean window %.2f%% of the frame, "
      "%d fallback frames; %.3f ms in cs_classifier_run, the rest the window "
      "prediction\n", ms[T_WIN], found_win, frames,
      found_win ? err_win / found_win : NAN, cand_win / n_timed, 100.0 * area / n_timed,
      n_fallback, ms[T_WIN_CLS]);
  printf ("  ball bbox  : %8.3f ms/frame  %.0f candidates/frame (the floor of any "
      "window: best speed-up %.1fx)\n", ms[T_BBOX], cand_bbox / n_timed,
      ms[T_FULL] / ms[T_BBOX]);
  printf ("  16x16 roi  : %8.3f ms/frame  (the classifier's fixed cost per call)\n",
      ms[T_TINY]);
  printf ("  speed-up   : %8.1fx  (full / windowed, cold single pass)\n",
      ms[T_FULL] / ms[T_WIN]);
  printf ("  classifier : %8.1fx  (full / windowed cs_classifier_run alone, cold; the "
      "windowed figure above also pays the prediction)\n",
      ms[T_FULL] / ms[T_WIN_CLS]);
  printf ("  warm       : full %.3f ms, window %.3f ms: %.1fx (same frame again, cached)\n",
      ms[T_WARM_FULL], ms[T_WARM_WIN], ms[T_WARM_FULL] / ms[T_WARM_WIN]);
  printf ("  4 KiB pages: full %.3f ms, window %.3f ms: %.1fx (cs_classifier_run alone, "
      "cold, frame and masks from malloc)\n", ms[T_FULL_4K], ms[T_WIN_4K],
      ms[T_FULL_4K] / ms[T_WIN_4K]);

  for (int i = 0; i < N_T; i++)
    free (t[i]);
  cs_frame_free (rgb);
  cs_frame_free (mask_full);
  cs_frame_free (mask_win);
  free (rgb_4k);
  free (mask_full_4k);
  free (mask_win_4k);
  free (src);
  free (scratch);
  cs_window_predictor_destroy (pred);
  cs_classifier_destroy (full);
  cs_classifier_destroy (win);
  cs_classifier_destroy (probe);
  cs_classifier_destroy (full_4k);
  cs_classifier_destroy (win_4k);
  return 0;
}
