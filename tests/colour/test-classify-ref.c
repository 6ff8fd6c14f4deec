/* tests/colour/test-classify-ref.c — the optimised classifier (lib/colour/classify.c:
 * quantised-RGB tables, AVX2 gathers, the AVX2 phase 2, the frame-to-frame prefetch)
 * against a plain scalar evaluation of the equations of colorservo/classify.h
 * (eq. 10–12 and the posterior), written here from the model alone, and its AVX2
 * path against its scalar path (CS_NO_AVX2), so that a speed-up cannot silently
 * change a result.
 *
 * The reference needs only public state, which holds exactly on the first frame
 * after create/reset: p(o) = p_o_initial, a uniform map (ρ_l = w_l / max w) and an
 * empty background histogram (B = the floor alone). Later frames (learned
 * histogram, voted and shifted map, p(o) from the previous frame) are covered by
 * running the two paths side by side, which must agree bit for bit (outputs,
 * statistics, map, p(o) and the background density on a grid of colours); so do the
 * AVX-512 phase 1 (lib/colour/classify_avx512.c, off with CS_NO_AVX512), the AVX2
 * one, the scalar one and the AVX-512 fused kernel with its table of uniform cells
 * (CS_DENSE=always) on frames of the pantiltsimsrc scene and on a heavily cluttered
 * one (a quarter of the pixels candidates, ten conditions). */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/scene.h"
#include "synth.h"
#include "testmodel.h"

#define W 320
#define H 240
#define NPIX (W * H)

/* The library's floor under a chroma variance (lib/colour/classify.c VAR_FLOOR). */
#define REF_VAR_FLOOR 1e-6
#define REF_TOP_K 4

/* Scalar reference of one pixel: the posterior (−1 = never target: achromatic or
 * outside the gate), the best condition (−1 likewise). Evaluated, as the tables are,
 * at the centre of the pixel's cell of the (lut_bits)³ RGB cube. */
static double
ref_pixel (const cs_model *m, const cs_classifier_config *cfg, const uint8_t *px,
    int *best_l)
{
  const int shift = 8 - cfg->lut_bits;
  const double half = ((1 << shift) - 1) / 2.0;
  double rgb[3];
  for (int c = 0; c < 3; c++)
    rgb[c] = (double) ((px[c] >> shift) << shift) + half;
  double h[3], chroma;
  *best_l = -1;
  if (!cs_l1l2l3 (rgb[0], rgb[1], rgb[2], cfg->achromatic > 0 ? cfg->achromatic : 1e-9,
          h, &chroma))
    return -1;
  const int n = m->n_conditions;
  double wsum = 0, wmax = 0;
  for (int l = 0; l < n; l++)
    wsum += m->cond[l].weight;
  for (int l = 0; l < n; l++)
    wmax = fmax (wmax, m->cond[l].weight / wsum);
  /* p(h|l) (eq. 12) of the conditions within the gate */
  double lik[CS_MODEL_MAX_CONDITIONS];
  int in[CS_MODEL_MAX_CONDITIONS];
  double dmin = INFINITY;
  for (int l = 0; l < n; l++) {
    const cs_condition *c = &m->cond[l];
    const double a = c->cov[0][0], b = c->cov[0][1], d = c->cov[1][1];
    const double det = a * d - b * b;
    const double e0 = h[0] - c->h_n[0], e1 = h[2] - c->h_n[2];
    double q = (d * e0 * e0 - 2 * b * e0 * e1 + a * e1 * e1) / det;
    double lognorm = -log (2.0 * M_PI) - 0.5 * log (det);
    if (cfg->use_chroma) {
      const double v = c->chroma_var > REF_VAR_FLOOR ? c->chroma_var : REF_VAR_FLOOR;
      q += (chroma - c->chroma_mean) * (chroma - c->chroma_mean) / v;
      lognorm += -0.5 * log (2.0 * M_PI * v);
    }
    dmin = fmin (dmin, q);
    in[l] = q <= cfg->gate;
    lik[l] = exp (lognorm - 0.5 * q);
  }
  if (!(dmin <= cfg->gate))
    return -1;
  /* the REF_TOP_K most likely conditions within the gate are evaluated */
  int keep[CS_MODEL_MAX_CONDITIONS] = { 0 };
  for (int k = 0; k < REF_TOP_K; k++) {
    int bi = -1;
    for (int l = 0; l < n; l++)
      if (in[l] && !keep[l] && (bi < 0 || lik[l] > lik[bi]))
        bi = l;
    if (bi >= 0)
      keep[bi] = 1;
  }
  /* T(h, x) = max_l p(h|l)·ρ_l (eq. 10–11) with the uniform map of a first frame */
  double t = -1;
  for (int l = 0; l < n; l++) {
    if (!keep[l])
      continue;
    const double rho = (m->cond[l].weight / wsum) / wmax;
    const double v = lik[l] * rho;
    if (v > t) {
      t = v;
      *best_l = l;
    }
  }
  const double volume = 0.5 * 0.5 * (cfg->use_chroma ? 2.0 : 1.0);
  const double bg = (1.0 - cfg->p_o_initial) * cfg->bg_floor / volume;
  const double pt = cfg->p_o_initial * t;
  return pt / (pt + bg);
}

/* A frame that exercises many table entries: the default ball scene with
 * distractors, with every 7th row replaced by colours scattered around the ball's
 * (so tails of rows, isolated candidates and gaps all occur). */
static void
render_frame (uint8_t *rgb, int k, synth_light light)
{
  synth_scene s;
  synth_scene_default (&s, W, H);
  s.light = light;
  s.cx = 120 + 9 * k;
  s.cy = 110 + 4 * k;
  s.noise_seed = 40 + k;
  s.n_distractors = 6;
  ck_assert_int_eq (synth_render (&s, rgb, 3 * W, NULL, 0), 0);
  unsigned st = 12345u + 977u * (unsigned) k;
  for (int y = 3; y < H; y += 7)
    for (int x = 0; x < W; x++) {
      uint8_t *p = rgb + ((size_t) y * W + x) * 3;
      st = st * 1103515245u + 12345u;
      const int dr = (int) ((st >> 8) % 61) - 30, dg = (int) ((st >> 14) % 61) - 30;
      const int db = (int) ((st >> 20) % 41) - 20;
      const int r = 200 + dr, g = 80 + dg, b = 25 + db;
      p[0] = (uint8_t) (r < 0 ? 0 : r > 255 ? 255 : r);
      p[1] = (uint8_t) (g < 0 ? 0 : g > 255 ? 255 : g);
      p[2] = (uint8_t) (b < 0 ? 0 : b > 255 ? 255 : b);
    }
}

static void
build_model (cs_model *m, int n)
{
  synth_scene s;
  synth_scene_default (&s, W, H);
  synth_light lights[6] = { synth_light_neutral (1.0), synth_light_warm (1.0),
    synth_light_cool (1.0), synth_light_neutral (0.3), synth_light_warm (0.4),
    synth_light_kelvin (4500, 0.7) };
  testmodel_build (m, &s, lights, n, 1e-4);
  /* unequal condition weights, so ρ is not all ones */
  for (int l = 0; l < n; l++)
    m->cond[l].weight *= 1.0 + 0.3 * l;
}

/* A classifier on the best path the CPU has (scalar 0), forced onto the scalar one
 * (1), or on the best with the AVX-512 fused kernel on every call (2: CS_DENSE). */
static cs_classifier *
make (const cs_model *m, const cs_classifier_config *cfg, int scalar)
{
  if (scalar == 1)
    setenv ("CS_NO_AVX2", "1", 1);
  if (scalar == 2)
    setenv ("CS_DENSE", "always", 1);
  cs_classifier *cls = NULL;
  const cs_status st = cs_classifier_create (m, cfg, &cls);
  unsetenv ("CS_NO_AVX2");
  unsetenv ("CS_DENSE");
  ck_assert_int_eq (st, CS_OK);
  return cls;
}

typedef struct {
  uint8_t prob[NPIX], mask[NPIX];
  int8_t light[NPIX];
} outputs;

/* First frame of a fresh classifier vs the reference, over `roi`, for both paths
 * and for models of 2, 3 and 6 conditions (the 2-slot and 4-slot evaluations and
 * the top-4 truncation), with and without the chroma cue. */
START_TEST (test_first_frame_matches_reference)
{
  static uint8_t rgb[NPIX * 3];
  static outputs o;
  static double ref_post[NPIX];
  static int ref_l[NPIX];
  const int n_cond[3] = { 2, 3, 6 };
  /* full frame, and a window with an odd origin and width (row tails of 1..7) */
  const cs_rect rois[2] = { { 0, 0, W, H }, { 37, 21, 203, 187 } };
  /* memcheck, ASan: fewer cases (each builds 6 tables, ~1 s each under ASan) */
  const int slow = getenv ("CS_UNDER_VALGRIND") != NULL || getenv ("CS_UNDER_SANITIZER")
      != NULL;
  for (int ci = 0; ci < 3; ci++)
    for (int chroma = 0; chroma < 2; chroma++) {
      if (slow && (ci == 1 || !chroma))
        continue;
      cs_model m;
      build_model (&m, n_cond[ci]);
      cs_classifier_config cfg;
      cs_classifier_config_default (&cfg);
      cfg.use_chroma = chroma;
      cfg.bg_floor = 0.05;   /* posteriors spread over (0, 1), not all ≈ 1 */
      /* the reference evaluates eq. 10–12 with the learned Σ_h alone; the noise
       * propagation that widens Σ per table colour is checked against its own
       * measurements in test-classify.c (test_dark_noisy_ball) and, path against
       * path, by the sequence test below, which keeps the default noise model */
      cfg.noise_sigma = 0;
      render_frame (rgb, ci, synth_light_warm (0.8));
      for (int i = 0; i < NPIX; i++)
        ref_post[i] = ref_pixel (&m, &cfg, rgb + 3 * (size_t) i, &ref_l[i]);
      for (int scalar = 0; scalar < 3; scalar++)
        for (int ri = 0; ri < 2; ri++) {
          cs_classifier *cls = make (&m, &cfg, scalar);
          const cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
          memset (&o, 0x5a, sizeof o);
          cs_classify_stats st;
          ck_assert_int_eq (cs_classifier_run (cls, &img, rois[ri], o.prob, o.mask,
                  o.light, W, &st), CS_OK);
          const cs_rect r = rois[ri];
          long cand = 0, target = 0, mid = 0, worst = 0, near_thr = 0;
          for (int y = r.y; y < r.y + r.height; y++)
            for (int x = r.x; x < r.x + r.width; x++) {
              const int i = y * W + x;
              const int bl = ref_l[i];
              const double post = ref_post[i];
              const double p = post < 0 ? 0.0 : post;
              const long d = labs ((long) o.prob[i] - lround (p * 255.0));
              if (d > worst)
                worst = d;
              ck_assert_msg (d <= 1, "n=%d chroma=%d scalar=%d roi %d: pixel (%d,%d) "
                  "prob %d, reference %.5f", n_cond[ci], chroma, scalar, ri, x, y,
                  o.prob[i], p);
              const int is_t = post >= cfg.threshold;
              if (fabs (post - cfg.threshold) < 1e-5) {
                near_thr++;     /* float vs double may round either way here */
                continue;
              }
              ck_assert_msg (o.mask[i] == (is_t ? 255 : 0), "pixel (%d,%d): mask %d, "
                  "reference posterior %.6f", x, y, o.mask[i], post);
              ck_assert_msg (o.light[i] == (is_t ? bl : -1), "pixel (%d,%d): light %d, "
                  "reference %d", x, y, o.light[i], is_t ? bl : -1);
              cand += post >= 0;
              target += is_t;
              mid += post > 0.05 && post < 0.95;
            }
          /* the comparison is not vacuous: many candidates, targets, and posteriors
           * away from 0 and 1 */
          ck_assert_msg (cand > 3000 && target > 1000 && mid > 200, "n=%d chroma=%d: "
              "%ld candidates, %ld targets, %ld mid-range", n_cond[ci], chroma, cand,
              target, mid);
          ck_assert_int_eq (st.n_candidates, cand + near_thr);
          ck_assert (near_thr < 5);
          /* outside the roi nothing was written */
          for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++)
              if (x < r.x || x >= r.x + r.width || y < r.y || y >= r.y + r.height)
                ck_assert (o.prob[y * W + x] == 0x5a && o.mask[y * W + x] == 0x5a);
          if (ci == 2 && chroma && ri == 0)
            printf ("reference (n=%d, %s): %ld candidates, %ld target, worst |Δprob| "
                "%ld/255\n", n_cond[ci], scalar == 1 ? "scalar" : scalar == 2
                ? "fused kernel" : "default path", cand,
                target, worst);
          cs_classifier_destroy (cls);
        }
    }
}
END_TEST

/* The target moments of the statistics are those of the mask (computed here in
 * a second pass, in doubles): centroid and central second moments. */
static void
check_moments (const cs_classify_stats *st, const uint8_t *mask, int stride)
{
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int y = st->roi.y; y < st->roi.y + st->roi.height; y++)
    for (int x = st->roi.x; x < st->roi.x + st->roi.width; x++)
      if (mask[(size_t) y * stride + x]) {
        n++; sx += x; sy += y; sxx += (double) x * x; syy += (double) y * y;
        sxy += (double) x * y;
      }
  ck_assert_int_eq ((long) n, st->n_target);
  if (n == 0) {
    ck_assert (isnan (st->target_cx) && isnan (st->target_var_x));
    return;
  }
  const double cx = sx / n, cy = sy / n;
  ck_assert_msg (fabs (st->target_cx - cx) < 1e-9 && fabs (st->target_cy - cy) < 1e-9,
      "centroid (%.6f, %.6f) vs mask (%.6f, %.6f)", st->target_cx, st->target_cy, cx, cy);
  ck_assert (fabs (st->target_var_x - (sxx / n - cx * cx)) < 1e-6);
  ck_assert (fabs (st->target_var_y - (syy / n - cy * cy)) < 1e-6);
  ck_assert (fabs (st->target_cov_xy - (sxy / n - cx * cy)) < 1e-6);
}

/* A sequence (background learning, map voting and shifts, p(o) from the previous
 * frame, windows that move and change size, the frame-to-frame prefetch list): the
 * AVX2 and the scalar path give identical outputs, statistics and maps. */
START_TEST (test_avx2_and_scalar_paths_identical)
{
  static uint8_t rgb[NPIX * 3];
  static outputs a, b;
  const int n_cond[2] = { 2, 6 };
  for (int ci = 0; ci < 2; ci++) {
    cs_model m;
    build_model (&m, n_cond[ci]);
    cs_classifier_config cfg;
    cs_classifier_config_default (&cfg);
    cfg.map_cell = 16;
    cfg.bg_floor = 0.2;
    cs_classifier *va = make (&m, &cfg, 0), *sc = make (&m, &cfg, 1);
    long total_target = 0;
    const int frames = getenv ("CS_UNDER_VALGRIND") ? 6 : 14;
    for (int k = 0; k < frames; k++) {
      const synth_light lt = k < 7 ? synth_light_neutral (1.0) : synth_light_warm (0.7);
      render_frame (rgb, k, lt);
      const cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
      /* full frames, then windows around the ball of varying size and offset */
      cs_rect roi = { 0, 0, W, H };
      if (k % 3 != 0)
        roi = (cs_rect) { 120 + 9 * k - 45 - k, 110 + 4 * k - 40, 90 + 3 * k, 83 + k };
      memset (&a, 0, sizeof a);
      memset (&b, 0, sizeof b);
      cs_classify_stats sa, sb;
      ck_assert_int_eq (cs_classifier_run (va, &img, roi, a.prob, a.mask, a.light, W,
              &sa), CS_OK);
      ck_assert_int_eq (cs_classifier_run (sc, &img, roi, b.prob, b.mask, b.light, W,
              &sb), CS_OK);
      ck_assert_msg (memcmp (&a, &b, sizeof a) == 0, "n=%d frame %d: outputs differ",
          n_cond[ci], k);
      ck_assert (memcmp (&sa, &sb, sizeof sa) == 0);
      check_moments (&sa, a.mask, W);
      total_target += sa.n_target;
      float ma[(W / 16) * (H / 16) * CS_MODEL_MAX_CONDITIONS];
      float mb[(W / 16) * (H / 16) * CS_MODEL_MAX_CONDITIONS];
      ck_assert_int_eq (cs_classifier_get_map (va, ma, sizeof ma / sizeof ma[0]), CS_OK);
      ck_assert_int_eq (cs_classifier_get_map (sc, mb, sizeof mb / sizeof mb[0]), CS_OK);
      ck_assert (memcmp (ma, mb, (size_t) (W / 16) * (H / 16) * n_cond[ci]
              * sizeof (float)) == 0);
      ck_assert (cs_classifier_p_o (va) == cs_classifier_p_o (sc));
      if (k == 5) {
        ck_assert_int_eq (cs_classifier_shift_map (va, -20.0, 9.0), CS_OK);
        ck_assert_int_eq (cs_classifier_shift_map (sc, -20.0, 9.0), CS_OK);
      }
    }
    ck_assert_msg (total_target > 400 * frames, "only %ld target pixels", total_target);
    /* after a model change the prefetch list is dropped: still identical */
    cs_model m2;
    build_model (&m2, n_cond[ci] == 2 ? 3 : 2);
    ck_assert_int_eq (cs_classifier_set_model (va, &m2), CS_OK);
    ck_assert_int_eq (cs_classifier_set_model (sc, &m2), CS_OK);
    const cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
    const cs_rect win = { 100, 90, 120, 100 };
    ck_assert_int_eq (cs_classifier_run (va, &img, win, a.prob, a.mask, a.light, W,
            NULL), CS_OK);
    ck_assert_int_eq (cs_classifier_run (sc, &img, win, b.prob, b.mask, b.light, W,
            NULL), CS_OK);
    ck_assert (memcmp (&a, &b, sizeof a) == 0);
    cs_classifier_destroy (va);
    cs_classifier_destroy (sc);
  }
}
END_TEST

/* One lighting condition from the chromatic pixels of rgb[] where mask is set (all
 * when mask is NULL): mean, covariance of (l1, l3) + 1e-4·I, chroma statistics. */
static int
condition_from (const uint8_t *rgb, const uint8_t *mask, int n, cs_condition *cd)
{
  double m[3] = { 0, 0, 0 }, s11 = 0, s13 = 0, s33 = 0, c1 = 0, c2 = 0;
  int k = 0;
  for (int i = 0; i < n; i++) {
    double h[3], c;
    if ((mask && !mask[i]) || !cs_l1l2l3 (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2],
            CS_ACHROMATIC_DEFAULT, h, &c))
      continue;
    for (int j = 0; j < 3; j++)
      m[j] += h[j];
    s11 += h[0] * h[0];
    s13 += h[0] * h[2];
    s33 += h[2] * h[2];
    c1 += c;
    c2 += c * c;
    k++;
  }
  if (k < 10)
    return 0;
  memset (cd, 0, sizeof *cd);
  for (int j = 0; j < 3; j++)
    cd->h_n[j] = m[j] / k;
  cd->cov[0][0] = s11 / k - cd->h_n[0] * cd->h_n[0] + 1e-4;
  cd->cov[0][1] = cd->cov[1][0] = s13 / k - cd->h_n[0] * cd->h_n[2];
  cd->cov[1][1] = s33 / k - cd->h_n[2] * cd->h_n[2] + 1e-4;
  cd->chroma_mean = c1 / k;
  cd->chroma_var = fmax (c2 / k - cd->chroma_mean * cd->chroma_mean, 0.0) + 1e-4;
  cd->weight = 1.0;
  cd->learned = true;
  return k;
}

/* The phase-1 paths: 0 the best the CPU has (AVX-512 or AVX2), 1 AVX2 (or scalar
 * without it), 2 scalar, 3 the best with the AVX-512 fused kernel and its table of
 * uniform cells on every full frame (CS_DENSE=always; path 0 takes them only where
 * candidates are dense enough to pay, at 1080p). The background update lists the
 * bins it teaches by scanning on path 3 (CS_TEACH=scan), by testing each add on
 * path 4 (CS_TEACH=test), by the frame's candidate count on the others. On an
 * AVX-512 CPU path 0 switches kernels as it goes (classify.c choose_phase1: frame 0
 * on the AVX-512 phase 1, frame 1 on the AVX2 one, then the faster), so the
 * frame-by-frame comparison covers the switch. */
#define N_PATHS 5

static cs_classifier *
make_path (const cs_model *m, const cs_classifier_config *cfg, int path)
{
  if (path == 1 || path == 2)
    setenv ("CS_NO_AVX512", "1", 1);
  if (path == 2)
    setenv ("CS_NO_AVX2", "1", 1);
  if (path == 3) {
    setenv ("CS_DENSE", "always", 1);
    setenv ("CS_TEACH", "scan", 1);
  }
  if (path == 4)
    setenv ("CS_TEACH", "test", 1);
  cs_classifier *cls = NULL;
  const cs_status st = cs_classifier_create (m, cfg, &cls);
  unsetenv ("CS_NO_AVX512");
  unsetenv ("CS_NO_AVX2");
  unsetenv ("CS_DENSE");
  unsetenv ("CS_TEACH");
  ck_assert_int_eq (st, CS_OK);
  return cls;
}

/* Runs the paths side by side over `frames` frames from render(k) (every fourth as
 * BGRx) and checks outputs, statistics, map and p(o) identical; returns the
 * candidate and target pixels of the default path in all. */
typedef void (*frame_fn) (void *ctx, int k, uint8_t *rgb);

static void
paths_side_by_side (const cs_model *m, frame_fn render, void *ctx, int frames, long *n_cand,
    long *n_target)
{
  static uint8_t rgb[NPIX * 3];
  static outputs o[N_PATHS];
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cfg.map_cell = 16;
  cs_classifier *cls[N_PATHS];
  for (int p = 0; p < N_PATHS; p++)
    cls[p] = make_path (m, &cfg, p);
  *n_cand = *n_target = 0;
  static uint8_t bgrx[NPIX * 4];
  for (int k = 0; k < frames; k++) {
    render (ctx, k, rgb);
    cs_image img = { rgb, W, H, 3 * W, CS_PIX_RGB };
    if (k % 4 == 1) {
      /* every fourth frame as BGRx: the 4-byte loads of every kernel */
      for (int i = 0; i < NPIX; i++) {
        bgrx[4 * i] = rgb[3 * i + 2];
        bgrx[4 * i + 1] = rgb[3 * i + 1];
        bgrx[4 * i + 2] = rgb[3 * i];
        bgrx[4 * i + 3] = (uint8_t) (17 * i);   /* the padding byte is not read */
      }
      img = (cs_image) { bgrx, W, H, 4 * W, CS_PIX_BGRX };
    }
    /* full frames, and every third a window of odd width (the vector loops' tails) */
    cs_rect roi = { 0, 0, W, H };
    if (k % 3 == 2)
      roi = (cs_rect) { 13 + 7 * k, 21 + 3 * k, 181 + 2 * k, 120 };
    cs_classify_stats st[N_PATHS];
    for (int p = 0; p < N_PATHS; p++) {
      memset (&o[p], 0, sizeof o[p]);
      ck_assert_int_eq (cs_classifier_run (cls[p], &img, roi, o[p].prob, o[p].mask,
              o[p].light, W, &st[p]), CS_OK);
    }
    for (int p = 1; p < N_PATHS; p++) {
      ck_assert_msg (memcmp (&o[0], &o[p], sizeof o[0]) == 0,
          "frame %d: outputs of path 0 and %d differ", k, p);
      ck_assert (memcmp (&st[0], &st[p], sizeof st[0]) == 0);
      ck_assert (cs_classifier_p_o (cls[0]) == cs_classifier_p_o (cls[p]));
    }
    float ma[(W / 16) * (H / 16) * CS_MODEL_MAX_CONDITIONS];
    float mb[(W / 16) * (H / 16) * CS_MODEL_MAX_CONDITIONS];
    ck_assert_int_eq (cs_classifier_get_map (cls[0], ma, sizeof ma / sizeof ma[0]), CS_OK);
    for (int p = 1; p < N_PATHS; p++) {
      ck_assert_int_eq (cs_classifier_get_map (cls[p], mb, sizeof mb / sizeof mb[0]),
          CS_OK);
      ck_assert (memcmp (ma, mb, (size_t) (W / 16) * (H / 16) * m->n_conditions
              * sizeof (float)) == 0);
    }
    /* the background histogram (which the outputs show only to 1/255), on a grid of
     * colours: the same double on every path (a coarser grid under the checkers) */
    const int step = getenv ("CS_UNDER_VALGRIND") || getenv ("CS_UNDER_SANITIZER") ? 17 : 7;
    for (int r = 0; r < 256; r += step)
      for (int g = 0; g < 256; g += step)
        for (int b = 0; b < 256; b += step) {
          const double b0 = cs_classifier_background (cls[0], r, g, b);
          for (int p = 1; p < N_PATHS; p++)
            ck_assert_msg (cs_classifier_background (cls[p], r, g, b) == b0,
                "frame %d: background of (%d, %d, %d) on path 0 and %d differs", k, r, g,
                b, p);
        }
    *n_cand += st[0].n_candidates;
    *n_target += st[0].n_target;
  }
  for (int p = 0; p < N_PATHS; p++)
    cs_classifier_destroy (cls[p]);
}

/* pantiltsimsrc's scene (lib/sim, default room and lighting schedule), the head
 * panning across the distractor wall while the lights change. */
static void
render_sim (void *ctx, int k, uint8_t *rgb)
{
  const double t = 1.5 * k;
  ck_assert_int_eq (cs_scene_render ((cs_scene *) ctx, t, -25.0 + 4.0 * k, 2.0 - 0.5 * k,
          rgb, 3 * W, CS_PIX_RGB, NULL, 0, NULL), CS_OK);
}

START_TEST (test_paths_identical_on_sim_scene)
{
  static uint8_t rgb[NPIX * 3], mask[NPIX];
  cs_scene_config sc;
  cs_scene_config_default (&sc);
  ck_assert_int_eq (cs_scene_config_set_camera (&sc, W, H, 60.0), CS_OK);
  cs_scene *scene = NULL;
  ck_assert_int_eq (cs_scene_create (&sc, &scene), CS_OK);
  /* the model: one condition per lighting phase, from the ball's pixels (the truth
   * mask), the head pointed at the ball */
  cs_model m;
  memset (&m, 0, sizeof m);
  int n = 0;
  for (int i = 0; i < 8 && n < CS_MODEL_MAX_CONDITIONS; i++) {
    const double t = 2.0 * i;
    double world[3], cam[3], u, v;
    ck_assert_int_eq (cs_scene_target_position (scene, t, world), CS_OK);
    const double pan = atan2 (world[0], world[2]) * 180.0 / M_PI;
    const double tilt = atan2 (world[1], hypot (world[0], world[2])) * 180.0 / M_PI;
    ck_assert_int_eq (cs_scene_project (scene, pan, tilt, world, cam, &u, &v), CS_OK);
    ck_assert_int_eq (cs_scene_render (scene, t, pan, tilt, rgb, 3 * W, CS_PIX_RGB, mask,
            W, NULL), CS_OK);
    n += condition_from (rgb, mask, NPIX, &m.cond[n]) > 0;
  }
  ck_assert_int_ge (n, 2);
  m.version = CS_MODEL_VERSION;
  m.n_e = 10;
  m.n_conditions = n;
  for (int l = 0; l < n; l++)
    m.cond[l].weight = 1.0 / n;
  long nc, nt;
  paths_side_by_side (&m, render_sim, scene, getenv ("CS_UNDER_VALGRIND") ? 4 : 12, &nc, &nt);
  ck_assert_msg (nc > 1000 && nt > 100, "only %ld candidates, %ld target pixels", nc, nt);
  cs_scene_destroy (scene);
}
END_TEST

/* The element benchmark's heavy clutter (bench/element): warm light, twelve
 * look-alike discs, a ten-condition model; the ball moves from frame to frame. */
static void
render_clutter (void *ctx, int k, uint8_t *rgb)
{
  synth_scene s = *(const synth_scene *) ctx;
  s.cx += 6 * k;
  s.cy += 3 * k;
  s.noise_seed = 1 + k;
  ck_assert_int_eq (synth_render (&s, rgb, 3 * W, NULL, 0), 0);
}

START_TEST (test_paths_identical_on_heavy_clutter)
{
  static uint8_t patch[3 * 600];
  synth_scene s;
  synth_scene_default (&s, W, H);
  s.shadow = 1;
  const synth_light lights[10] = {
    synth_light_neutral (1.0), synth_light_neutral (0.2), synth_light_warm (1.0),
    synth_light_cool (1.0), synth_light_warm (0.2), synth_light_cool (0.2),
    synth_light_kelvin (4000, 1.0), synth_light_kelvin (5000, 0.5),
    synth_light_kelvin (10000, 0.6), synth_light_neutral (0.5),
  };
  cs_model m;
  memset (&m, 0, sizeof m);
  for (int l = 0; l < 10; l++) {
    synth_scene q = s;
    q.light = lights[l];
    synth_patch (&q, 600, 100u + l, patch);
    ck_assert_int_gt (condition_from (patch, NULL, 600, &m.cond[l]), 0);
    m.cond[l].weight = 0.1;
  }
  m.version = CS_MODEL_VERSION;
  m.n_e = 10;
  m.n_conditions = 10;
  s.light = synth_light_warm (0.6);
  s.n_distractors = 12;
  s.distractor_radius = 30;
  long nc, nt;
  const int frames = getenv ("CS_UNDER_VALGRIND") ? 4 : 12;
  paths_side_by_side (&m, render_clutter, &s, frames, &nc, &nt);
  ck_assert_msg (nc > 0.15 * NPIX * frames, "only %ld candidates", nc);
  ck_assert_msg (nt > 400 * frames, "only %ld target pixels", nt);
}
END_TEST

static Suite *
ref_suite (void)
{
  Suite *s = suite_create ("colour/classify-ref");
  TCase *tc = tcase_create ("reference");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_first_frame_matches_reference);
  tcase_add_test (tc, test_avx2_and_scalar_paths_identical);
  tcase_add_test (tc, test_paths_identical_on_sim_scene);
  tcase_add_test (tc, test_paths_identical_on_heavy_clutter);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (ref_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
