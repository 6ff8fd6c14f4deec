/* lib/colour/classify.c — per-pixel MAP classification over lighting conditions
 * (paper eq. 10–12) with an illumination map, a target prior and a background
 * histogram. See colorservo/classify.h for the model and its equations. */
#include "colorservo/classify.h"
#include "colorservo/colour.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define CS_HAVE_AVX2_PATH 1
#else
#define CS_HAVE_AVX2_PATH 0
#endif
#ifndef CS_HAVE_AVX512_PATH      /* set by lib/colour/meson.build */
#define CS_HAVE_AVX512_PATH 0
#endif
#include "classify_simd.h"

/* Background histogram over the chart (l1, l3) ∈ [0, 0.5]² (one of l1, l2, l3 is
 * always exactly 1/2, so neither l1 nor l3 exceeds it) and chroma c ∈ [0, 2]. */
#define HB_L 64
#define HB_C 32
#define CHART_MAX 0.5
#define CHROMA_MAX 2.0
#define VAR_FLOOR 1e-6
/* Conditions kept per candidate colour: its TOP_K most likely ones. With N_LS ≤
 * TOP_K the MAP is exact; beyond, a condition outside a colour's four best would
 * need a ρ ratio above their likelihood ratio to win, which the map's decay toward
 * uniform keeps from happening in practice. Keeps one candidate in 32 bytes (16 with
 * at most two conditions, cand2_t). */
#define TOP_K 4   /* the evaluation below is unrolled for exactly 4 */

/* One candidate colour of the quantised RGB cube. */
typedef struct {
  float lik[TOP_K];   /* p(h|l) of its TOP_K most likely conditions, 0 = unused */
  uint8_t l[TOP_K];   /* those conditions */
  uint32_t bin;       /* background histogram bin */
  float lik0;         /* lik[0] again, and bin | l[0] << CS_LUT_L_SHIFT: one 64-bit */
  uint32_t bin_l0;    /* word, all the AVX-512 kernel reads where slot 0 wins */
} cand_t;

/* The same in 16 bytes, for models of at most two conditions (a candidate then has
 * at most two): a small window's ~1500 target colours touch half as many cold
 * lines (in-process A/B on the bench scene: the cold window 7–11 % faster, the full
 * frame unchanged). Words: lik[0], lik[1], l[0] | l[1] << 8, bin. */
typedef struct {
  float lik[2];
  uint32_t lpk;
  uint32_t bin;
} cand2_t;

/* The background histogram is kept as hist_true[b] = hist_scale · hist[b]: a decay
 * multiplies the scale only, and a frame adds its pixels to the bins they fell in, so
 * a call costs O(its pixels), not O(bins). The bins ever written since the last
 * clear are listed (live) so that folding the scale back in (when it gets small) and
 * clearing touch only those. */
#define HIST_SCALE_MIN 1e-12
#define TEACH_SCAN_RATIO 2       /* candidates per listed bin from which teach scans */

/* The share of a frame's target pixels its zone must hold for detections outside
 * the zone to teach the background (classify.h "Stability"). */
#define ZONE_DOMINANT 0.7

/* The map's decay toward uniform (every cell, every call) is applied lazily: a cell
 * is brought up to date when it is read, k pending steps at once, since k steps of
 * m ← (1−d)·m + d/N are m ← 1/N + (1−d)^k·(m − 1/N). A windowed call then costs its
 * own cells, not the whole map's. (1−d)^k is tabled up to DECAY_POW_N − 1. */
#define DECAY_POW_N 64

/* Frame-to-frame prefetch. A windowed call touches few table entries (the target's
 * few hundred colours) but each in a table far larger than the caches, through a
 * dependent chain (bit table → index → candidate → histogram bin) that the CPU
 * cannot overlap: from memory, that latency dominates a small window's cost. The
 * colours a call used are listed (first occurrences, at most PF_MAX) and the next
 * call starts by prefetching all their entries at once. Results do not depend on it;
 * full-frame calls neither list (it would cost them for nothing) nor need it. */
#define PF_MAX 2048
/* Only every PF_STEP-th candidate of a row is looked at for the list: a target's
 * colours recur (each ~10–20 times in a 100 px ball), so the list still holds
 * nearly all of them, at a quarter of the cost. */
#define PF_STEP 4

typedef struct {
  uint32_t colour;   /* quantised RGB index */
  uint32_t id;       /* candidate number */
  uint32_t bin;      /* its histogram bin */
} pf_entry;

struct cs_classifier {
  cs_classifier_config cfg;
  double noise_sigma;          /* the σ in use: cfg.noise_sigma, or the model's
                                  (CS_CLASSIFY_NOISE_FROM_MODEL), set by prepare_model */
  double noise_exponent;       /* the exponent in use, the same way */
  cs_model model;
  int n;                          /* conditions */

  /* per condition: chart mean, inverse covariance (a b; b c), log normaliser */
  double mu[CS_MODEL_MAX_CONDITIONS][2];
  double icov[CS_MODEL_MAX_CONDITIONS][3];
  double cmu[CS_MODEL_MAX_CONDITIONS], cinv[CS_MODEL_MAX_CONDITIONS];
  double lognorm[CS_MODEL_MAX_CONDITIONS];
  double cov[CS_MODEL_MAX_CONDITIONS][3];  /* Σ_h(l): (1,1), (1,3), (3,3) */
  double cvar[CS_MODEL_MAX_CONDITIONS];    /* var_c(l), floored (0 without chroma) */
  double cmax[CS_MODEL_MAX_CONDITIONS];    /* largest eigenvalue of Σ_h(l) ⊕ var_c(l) */
  double linv[CS_MODEL_MAX_CONDITIONS][4]; /* L⁻¹ of Σ_h(l) = L Lᵀ: (1,1), (2,1), (2,2),
                                              and 1/√var_c(l) (1 without chroma) */
  double logdet_h[CS_MODEL_MAX_CONDITIONS]; /* log |Σ_h(l) ⊕ var_c(l)| */
  double weight[CS_MODEL_MAX_CONDITIONS];  /* p(q_e|l), normalised */

  /* RGB table */
  int bits, shift;
  uint64_t *cand_bits;            /* 1 bit per quantised colour: candidate? */
  uint8_t coarse[64] __attribute__ ((aligned (64)));
                                  /* 1 bit per 32×32×32 cube of 8-bit RGB, bit c of
                                     byte c >> 3, c = (R>>5)<<6 | (G>>5)<<3 | (B>>5):
                                     set when a candidate colour lies in it (the
                                     AVX-512 phase 1 skips the table for groups of
                                     16 pixels in empty cubes) */
  uint32_t *cand_rank;            /* per 32 colours: candidates before them (rank) */
  uint64_t *cand_wr;              /* per 32 colours: their bit word | rank << 32 (the
                                     fused kernel's one gather for both) */
  cand_t *cand;                   /* n_cand candidate colours (NULL when cand2) */
  cand2_t *cand2;                 /* the same, compact, when n ≤ 2 (else NULL) */
  uint16_t *xcell;                /* width: map column of each image column */
  uint16_t *row_x;                /* width + 16: candidate columns of the current row */
  uint32_t *row_idx;              /* width + 16: their table indices (phase 1 scratch;
                                     the AVX2 phase 1 stores 8 at a time, AVX-512 16) */
  uint32_t *row_col;              /* width + 16: their quantised colours */
  long n_cand;
  uint32_t *lut;                  /* n_cand: per call, each candidate's result where ρ
                                     is the uniform map's row (classify_simd.h
                                     CS_LUT_*; built by build_lut for dense calls) */
  float *lut_best;                /* n_cand: its MAP term T under that row (eq. 10) */
  uint32_t *lut_lb;               /* n_cand: its bin | l̂ << CS_LUT_L_SHIFT there; both
                                     fixed with the tables, as the row is */
  uint64_t *seen;                 /* n_cand bits: candidate is in pf (listed) */
  pf_entry *pf;                   /* PF_MAX: the colours of the last small call */
  int n_pf;

  /* background histogram. Its n_bins bins are stored in slots: slot_of[bin], bin_at
   * [slot] its inverse. build_tables gives the candidate colours' bins the first
   * slots (rising), so the few bins a frame reads and writes (about 1 600 of the
   * 131 072 on bench/element's scenes) share a few cache lines instead of one line
   * each. Every per-bin array below (and cand_t's bin) is indexed by slot. */
  int n_bins;
  uint32_t *slot_of, *bin_at;     /* n_bins each */
  float *hist;                    /* running mass per slot, divided by hist_scale */
  double hist_scale;
  uint64_t *frame_hist;           /* this frame's background mass per bin, in 1/255 of
                                     a pixel (0 between calls: only the touched bins
                                     are cleared); 64 bits, as a frame of more than
                                     2^32 / 255 pixels can put them in one bin */
  uint32_t *touched;              /* n_bins: bins of frame_hist this frame wrote */
  long n_cand_bins;               /* the bins the candidate colours fall in: slots 0 ..
                                     n_cand_bins − 1 */
  int teach_mode;                 /* the background update lists its bins by 0: the
                                     candidates' count (teach_range), 1: scanning
                                     (CS_TEACH=scan at create time, for the tests),
                                     −1: testing each add (CS_TEACH=test) */
  uint32_t *live;                 /* n_bins: bins of hist written since the clear */
  uint8_t *live_mark;             /* n_bins: bin is in live */
  long n_live;
  double inv_binvol, floor_density, floor_min_density;
  uint64_t *core_bin;             /* n_bins bits: the bin's colour is in the model's core
                                     (classify.h "Stability"): it never teaches */
  double core_floor_cap;          /* the floor's ceiling that keeps core colours
                                     target at p(o) = p_o_floor (INFINITY: no core) */
  long frames;
  double gain[3];                 /* von Kries gains the table was built with
                                     (cs_classifier_set_illuminant; 1 = none) */

  /* illumination map */
  int width, height, cols, rows;
  float *map;                     /* cols·rows·n, p(l|cell), as of the cell's stamp */
  uint64_t *map_stamp;            /* cols·rows: decay steps applied to the cell */
  uint64_t map_clock;             /* decay steps so far (one per call) */
  float decay_pow[DECAY_POW_N];   /* (1 − map_decay)^k */
  float *rho;                     /* cols·rows·n, π_l / max π for this frame */
  int32_t *cell_votes;            /* cols·rows·n, this frame's votes */
  double acc_dx, acc_dy;
  uint8_t *zone;                  /* cols·rows: cell belongs to the target zone */
  uint8_t *uni;                   /* cols·rows: this call's ρ row of the cell is the
                                     uniform map's (the lut applies) */
  double cand_share;              /* candidates per pixel of the last call (0: none) */
  int dense_mode;                 /* 0: by cand_share; 1: every call that can (the
                                     environment variable CS_DENSE=always at create
                                     time, for the tests); −1: never (CS_DENSE=never) */
  int *stack;                     /* cols·rows: flood-fill scratch */
  int32_t *cell_tot;              /* cols·rows: find_zone's votes per cell (scratch) */
  cs_span *tspan;                 /* height: per row of the last call's roi, its first
                                     to one past its last target column */

  /* this frame's candidate pixels, for the background update: their histogram bins
   * and weights in raster order, and per (row of the frame, map column) how many of
   * the row's candidates lie in that cell (a row's candidates rise along it, so the
   * counts cut fc_bin into cells: the zone test is one per cell, not per pixel) */
  uint32_t *fc_bin;               /* bin | (255 − posterior·255) << 24 */
  uint16_t *fc_cnt;               /* height·cols; a row holds ≤ 65535 pixels; valid in
                                     the rows whose fc_rown is non-zero */
  uint16_t *fc_rown;              /* height: the row's candidates */
  /* retain_outputs (classify.h "Speed"): per row of the frame, whether the last
   * call's planes hold only cleared values there (prob 0, mask 0, light −1), and
   * the planes and columns those flags describe */
  uint8_t *row_clean;
  const void *out_prob, *out_mask, *out_light;
  int out_stride, out_x0, out_w;
  long fc_cap;

  double p_o;
  long prev_target;               /* target pixels of the previous frame, −1 = none */
  bool avx2;                      /* phases 1 and 2 may use the AVX2 gather paths
                                     (off when the CPU lacks AVX2 or the environment
                                     variable CS_NO_AVX2 is set at create time) */
  bool p1_avx2;                   /* this frame's phase 1 on the AVX2 kernel although
                                     avx512 is set (see choose_phase1) */
  double p1_ns[2];                /* rows' time per pixel, ns, with the AVX-512 [0]
                                     and the AVX2 [1] phase 1 (EMA; 0 = not yet) */
  uint64_t p1_frames;             /* frames timed */
  bool avx512;                    /* phases 1 and 2 may use the AVX-512 kernels
                                     (classify_avx512.c; off when the CPU lacks F, BW,
                                     VBMI or VPOPCNTDQ, or CS_NO_AVX512 or CS_NO_AVX2
                                     is set at create time) */
  uint32_t pack_lut[256];         /* AVX2 phase 1: for an 8-bit candidate mask, the
                                     lanes of its set bits, 3 bits each, lowest first */

  /* growth (classify.h "Growth") */
  cs_classifier *weak;            /* the same model and config at σ / grow_ratio: only
                                     its tables are read (NULL: no growth) */
  bool weak_stale;                /* weak is not (yet) for this model: made by the next
                                     cs_classifier_grow */
  bool weak_gains_stale;          /* ... or not for these gains: its tables rebuilt */
  bool ran;                       /* a call since create / reset: rho, run_p_o and
                                     run_roi hold it */
  double run_p_o;                 /* the p(o) that call used */
  cs_rect run_roi;                /* and its clipped roi */
  uint8_t *grow_state;            /* region scratch: 0 unknown, 1 not weak, 2 in */
  int *grow_queue;
  size_t grow_cap;
};

void
cs_classifier_config_default (cs_classifier_config *cfg)
{
  if (!cfg)
    return;
  cfg->threshold = 0.5;
  cfg->p_o_floor = 0.01;
  cfg->p_o_initial = 0.05;
  cfg->map_cell = 32;
  cfg->map_rate = 0.2;
  cfg->map_decay = 0.01;
  cfg->achromatic = CS_ACHROMATIC_DEFAULT;
  cfg->gate = 25.0;
  cfg->bg_floor = 1.0;
  cfg->bg_rate = 0.3;
  cfg->lut_bits = 6;
  cfg->use_chroma = true;
  cfg->max_target_fraction = 0.5;
  cfg->noise_sigma = CS_CLASSIFY_NOISE_FROM_MODEL;
  cfg->noise_exponent = CS_CLASSIFY_NOISE_FROM_MODEL;
  cfg->bg_floor_min = 0.1;
  cfg->core_gate = CS_CLASSIFY_CORE_GATE_DEFAULT;
  cfg->grow_ratio = CS_CLASSIFY_GROW_RATIO_DEFAULT;
  cfg->retain_outputs = false;
}

static bool
in_range (double v, double lo, double hi)
{
  return isfinite (v) && v >= lo && v <= hi;
}

static cs_status
check_config (const cs_classifier_config *c)
{
  if (!in_range (c->threshold, 0, 1) || c->threshold <= 0 || c->threshold >= 1)
    return CS_ERR_ARG;
  if (!in_range (c->p_o_floor, 0, 0.5) || c->p_o_floor <= 0)
    return CS_ERR_ARG;
  if (!in_range (c->p_o_initial, c->p_o_floor, 1.0 - c->p_o_floor))
    return CS_ERR_ARG;
  if (c->map_cell < 4 || c->map_cell > 1024)
    return CS_ERR_ARG;
  if (!in_range (c->map_rate, 0, 1) || !in_range (c->map_decay, 0, 1))
    return CS_ERR_ARG;
  if (!in_range (c->achromatic, 0, 510) || !in_range (c->gate, 1, 400))
    return CS_ERR_ARG;
  if (!isfinite (c->bg_floor) || c->bg_floor <= 0)
    return CS_ERR_ARG;
  if (!isfinite (c->bg_floor_min) || c->bg_floor_min <= 0)
    return CS_ERR_ARG;
  if (!in_range (c->bg_rate, 0, 1) || c->bg_rate <= 0)
    return CS_ERR_ARG;
  if (c->lut_bits < 4 || c->lut_bits > 7)
    return CS_ERR_ARG;
  if (!in_range (c->max_target_fraction, 0, 1) || c->max_target_fraction <= 0)
    return CS_ERR_ARG;
  if ((c->noise_sigma != CS_CLASSIFY_NOISE_FROM_MODEL && !in_range (c->noise_sigma, 0, 64))
      || (c->noise_exponent != CS_CLASSIFY_NOISE_FROM_MODEL &&
          !in_range (c->noise_exponent, 0, 2)))
    return CS_ERR_ARG;
  if (!in_range (c->core_gate, 0, c->gate))
    return CS_ERR_ARG;
  if (!in_range (c->grow_ratio, 0, 100) || (c->grow_ratio > 0 && c->grow_ratio < 1))
    return CS_ERR_ARG;
  return CS_OK;
}

/* Validates the model and fills the per-condition constants. */
static cs_status
prepare_model (cs_classifier *cls, const cs_model *m)
{
  if (m->n_conditions < 1 || m->n_conditions > CS_MODEL_MAX_CONDITIONS)
    return CS_ERR_ARG;
  if (!(m->noise_sigma >= 0 && m->noise_sigma <= CS_MODEL_MAX_NOISE_SIGMA))
    return CS_ERR_ARG;
  cls->noise_sigma = cls->cfg.noise_sigma != CS_CLASSIFY_NOISE_FROM_MODEL
      ? cls->cfg.noise_sigma
      : m->noise_sigma > 0 ? m->noise_sigma : CS_CLASSIFY_NOISE_SIGMA_DEFAULT;
  if (!(m->noise_exponent >= 0 && m->noise_exponent <= CS_MODEL_MAX_NOISE_EXPONENT))
    return CS_ERR_ARG;
  cls->noise_exponent = cls->cfg.noise_exponent != CS_CLASSIFY_NOISE_FROM_MODEL
      ? cls->cfg.noise_exponent
      : m->noise_sigma > 0 ? m->noise_exponent : CS_CLASSIFY_NOISE_EXPONENT_DEFAULT;
  double wsum = 0;
  for (int l = 0; l < m->n_conditions; l++) {
    const cs_condition *c = &m->cond[l];
    if (!isfinite (c->h_n[0]) || !isfinite (c->h_n[1]) || !isfinite (c->h_n[2])
        || !isfinite (c->weight) || c->weight < 0)
      return CS_ERR_ARG;
    double a = c->cov[0][0], b = c->cov[0][1], b2 = c->cov[1][0], d = c->cov[1][1];
    if (!isfinite (a) || !isfinite (b) || !isfinite (b2) || !isfinite (d))
      return CS_ERR_ARG;
    if (fabs (b - b2) > 1e-9 * (fabs (a) + fabs (d)) + 1e-15)
      return CS_ERR_ARG;
    double det = a * d - b * b;
    if (!(a > 0) || !(d > 0) || !(det > 1e-18))
      return CS_ERR_ARG;
    if (cls->cfg.use_chroma && (!isfinite (c->chroma_mean)
            || !isfinite (c->chroma_var) || c->chroma_var < 0))
      return CS_ERR_ARG;
    wsum += c->weight;
  }
  if (!(wsum > 0))
    return CS_ERR_ARG;

  cls->n = m->n_conditions;
  for (int l = 0; l < cls->n; l++) {
    const cs_condition *c = &m->cond[l];
    double a = c->cov[0][0], b = c->cov[0][1], d = c->cov[1][1];
    double det = a * d - b * b;
    cls->mu[l][0] = c->h_n[0];
    cls->mu[l][1] = c->h_n[2];
    cls->icov[l][0] = d / det;
    cls->icov[l][1] = -b / det;
    cls->icov[l][2] = a / det;
    cls->cov[l][0] = a;
    cls->cov[l][1] = b;
    cls->cov[l][2] = d;
    cls->cmax[l] = 0.5 * (a + d) + sqrt (0.25 * (a - d) * (a - d) + b * b);
    {
      const double l11 = sqrt (a), l21 = b / l11, l22 = sqrt (det) / l11;
      cls->linv[l][0] = 1.0 / l11;
      cls->linv[l][1] = -l21 / (l11 * l22);
      cls->linv[l][2] = 1.0 / l22;
      cls->linv[l][3] = 1.0;
      cls->logdet_h[l] = log (det);
    }
    cls->lognorm[l] = -log (2.0 * M_PI) - 0.5 * log (det);
    if (cls->cfg.use_chroma) {
      double v = c->chroma_var > VAR_FLOOR ? c->chroma_var : VAR_FLOOR;
      cls->cmu[l] = c->chroma_mean;
      cls->cinv[l] = 1.0 / v;
      cls->cvar[l] = v;
      if (v > cls->cmax[l])
        cls->cmax[l] = v;
      cls->linv[l][3] = 1.0 / sqrt (v);
      cls->logdet_h[l] += log (v);
      cls->lognorm[l] += -0.5 * log (2.0 * M_PI * v);
    } else {
      cls->cmu[l] = 0;
      cls->cinv[l] = 0;
      cls->cvar[l] = 0;
    }
    cls->weight[l] = c->weight / wsum;
  }
  return CS_OK;
}

static int
hist_bin (const cs_classifier *cls, double l1, double l3, double c)
{
  int i = (int) (l1 / CHART_MAX * HB_L), j = (int) (l3 / CHART_MAX * HB_L);
  i = i < 0 ? 0 : i >= HB_L ? HB_L - 1 : i;
  j = j < 0 ? 0 : j >= HB_L ? HB_L - 1 : j;
  int k = 0;
  if (cls->cfg.use_chroma) {
    k = (int) (c / CHROMA_MAX * HB_C);
    k = k < 0 ? 0 : k >= HB_C ? HB_C - 1 : k;
  }
  return (k * HB_L + j) * HB_L + i;
}

/* Per-channel measurement variance of an 8-bit value x (classify.h): the sensor's
 * σ(x)² = noise_sigma² · (max(x, 8)/128)^(−2·noise_exponent), plus q = w²/12, the
 * quantisation noise of a table bin of width w. */
static double
channel_var (const cs_classifier *cls, double x, double q)
{
  double xs = x < 8.0 ? 8.0 : x;
  double sd = cls->noise_sigma * pow (xs / 128.0, -cls->noise_exponent);
  return sd * sd + q;
}

/* Σ_noise = J diag(var) Jᵀ over (l1, l3, c) (eq. 2 to first order) for one sign
 * pattern of the channel differences, accumulated with weight w into out
 * (row-major 3×3). False when the colour is achromatic. */
static bool
add_noise_cov (double r, double g, double b, double thr, const double var[3],
    double w, double out[9])
{
  double jac[3][3];
  if (!cs_l1l2l3_jacobian (r, g, b, thr, jac))
    return false;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double acc = 0;
      for (int k = 0; k < 3; k++)
        acc += jac[i][k] * var[k] * jac[j][k];
      out[i * 3 + j] += w * acc;
    }
  return true;
}

/* The noise covariance of (l1, l3, c) measured at the colour (r, g, b) (8-bit scale,
 * the table bin's centre), see classify.h. At a tie of two channels the sign of
 * their difference is the noise's: the propagations of the two orderings (the
 * channels nudged by ±(0, 1, 2)·1e-6) are averaged. False when achromatic. */
static bool
colour_noise_cov (double r, double g, double b, double thr, const double var[3],
    double out[9])
{
  memset (out, 0, 9 * sizeof (double));
  if (r != g && r != b && g != b)
    return add_noise_cov (r, g, b, thr, var, 1.0, out);
  const double e = 1e-6;
  return add_noise_cov (r, g + e, b + 2 * e, thr, var, 0.5, out)
      && add_noise_cov (r, g - e, b - 2 * e, thr, var, 0.5, out);
}

/* Eigen-decomposition of a symmetric n×n matrix (n ≤ 3, row-major a, destroyed) by
 * cyclic Jacobi rotations: lam[k] the eigenvalues, column k of v (row-major) the
 * eigenvector. */
static void
jacobi_sym (int n, double a[9], double lam[3], double v[9])
{
  for (int i = 0; i < 9; i++)
    v[i] = (i % 4 == 0) ? 1.0 : 0.0;
  for (int sweep = 0; sweep < 12; sweep++) {
    double off = 0, diag = 0;
    for (int i = 0; i < n; i++) {
      diag += fabs (a[i * 3 + i]);
      for (int j = i + 1; j < n; j++)
        off += fabs (a[i * 3 + j]);
    }
    if (off <= 1e-10 * diag)
      break;
    for (int p = 0; p < n; p++)
      for (int q = p + 1; q < n; q++) {
        double apq = a[p * 3 + q];
        if (apq == 0.0)
          continue;
        double th = (a[q * 3 + q] - a[p * 3 + p]) / (2.0 * apq);
        double t = (th >= 0 ? 1.0 : -1.0) / (fabs (th) + sqrt (th * th + 1.0));
        double c = 1.0 / sqrt (t * t + 1.0), sn = t * c;
        for (int k = 0; k < n; k++) {           /* A ← A·J */
          double akp = a[k * 3 + p], akq = a[k * 3 + q];
          a[k * 3 + p] = c * akp - sn * akq;
          a[k * 3 + q] = sn * akp + c * akq;
        }
        for (int k = 0; k < n; k++) {           /* A ← Jᵀ·A */
          double apk = a[p * 3 + k], aqk = a[q * 3 + k];
          a[p * 3 + k] = c * apk - sn * aqk;
          a[q * 3 + k] = sn * apk + c * aqk;
        }
        for (int k = 0; k < n; k++) {           /* V ← V·J */
          double vkp = v[k * 3 + p], vkq = v[k * 3 + q];
          v[k * 3 + p] = c * vkp - sn * vkq;
          v[k * 3 + q] = sn * vkp + c * vkq;
        }
      }
  }
  for (int k = 0; k < n; k++)
    lam[k] = a[k * 3 + k];
}

/* A colour whose D = |R−G| + |R−B| + |G−B| is within NOISE_ACHROMATIC_K of its own
 * noise (σ_D from the channel variances) has a hue that is noise: it is treated as
 * achromatic, as the fixed `achromatic` threshold (12 counts ≈ 2.5 σ_D at σ = 2)
 * does for the default noise. */
#define NOISE_ACHROMATIC_K 2.5

static bool
noise_achromatic (double r, double g, double b, const double var[3])
{
  const double s1 = r > g ? 1 : r < g ? -1 : 0, s2 = r > b ? 1 : r < b ? -1 : 0;
  const double s3 = g > b ? 1 : g < b ? -1 : 0;
  const double d = fabs (r - g) + fabs (r - b) + fabs (g - b);
  const double k0 = s1 + s2, k1 = -s1 + s3, k2 = -s2 - s3;
  const double var_d = k0 * k0 * var[0] + k1 * k1 * var[1] + k2 * k2 * var[2];
  return d * d < NOISE_ACHROMATIC_K * NOISE_ACHROMATIC_K * var_d;
}

/* Lower bound of noisy_mahal's d² (below): the Mahalanobis² under Σ_h + Σ_noise,
 * which is at least as wide as noisy_mahal's covariance. Lets the table skip the
 * eigen-decomposition for the (many) conditions a colour is far from. */
static double
sum_mahal (const cs_classifier *cls, int l, double e0, double e1, double ec,
    const double nz[9])
{
  double a = cls->cov[l][0] + nz[0], bb = cls->cov[l][1] + nz[1];
  double d = cls->cov[l][2] + nz[4];
  if (!cls->cfg.use_chroma) {
    double det = a * d - bb * bb;
    return det > 0 ? (d * e0 * e0 - 2 * bb * e0 * e1 + a * e1 * e1) / det : 0.0;
  }
  double x = nz[2], y = nz[5], v = cls->cvar[l] + nz[8];
  double c00 = d * v - y * y, c01 = -(bb * v - y * x), c02 = bb * y - d * x;
  double c11 = a * v - x * x, c12 = -(a * y - bb * x), c22 = a * d - bb * bb;
  double det = a * c00 + bb * c01 + x * c02;
  if (!(det > 0))
    return 0.0;
  return (c00 * e0 * e0 + c11 * e1 * e1 + c22 * ec * ec
      + 2 * (c01 * e0 * e1 + c02 * e0 * ec + c12 * e1 * ec)) / det;
}

/* Mahalanobis² and log normaliser of the measurement e = (l1, l3[, c]) − mean under
 * condition l with the noise nz (row-major 3×3 over (l1, l3, c)), classify.h:
 *   Σ = Σ_h^½ · U · diag(max(1, λ_k)) · Uᵀ · Σ_h^½ᵀ,
 * where Σ_h (⊕ var_c) = L Lᵀ (Cholesky) and U diag(λ) Uᵀ = L⁻¹ Σ_noise L⁻ᵀ: the
 * learned covariance already holds the learning frames' noise, so the measurement
 * noise widens the likelihood only along the directions, and by the amount, that it
 * exceeds Σ_h (Σ_h ≤ Σ ≤ Σ_h + Σ_noise). Then
 *   d² = Σ_k (u_kᵀ L⁻¹ e)² / max(1, λ_k),  log|Σ| = log|Σ_h| + Σ_k log max(1, λ_k).
 * False if Σ_h is not positive definite (the caller then uses Σ_h alone). */
static bool
noisy_mahal (const cs_classifier *cls, int l, double e0, double e1, double ec,
    const double nz[9], double *d2, double *lognorm)
{
  const int n = cls->cfg.use_chroma ? 3 : 2;
  /* Li = L⁻¹ (lower triangular, the chroma row diagonal; prepare_model) */
  const double *il = cls->linv[l];
  const double li[9] = { il[0], 0, 0, il[1], il[2], 0, 0, 0, il[3] };
  const double e[3] = { e0, e1, ec };
  double w[3], m[9], t[9];
  for (int i = 0; i < n; i++) {
    w[i] = 0;
    for (int k = 0; k < n; k++)
      w[i] += li[i * 3 + k] * e[k];
  }
  for (int i = 0; i < n; i++)                 /* t = Li · N */
    for (int j = 0; j < n; j++) {
      double acc = 0;
      for (int k = 0; k < n; k++)
        acc += li[i * 3 + k] * nz[k * 3 + j];
      t[i * 3 + j] = acc;
    }
  for (int i = 0; i < n; i++)                 /* m = t · Liᵀ */
    for (int j = 0; j < n; j++) {
      double acc = 0;
      for (int k = 0; k < n; k++)
        acc += t[i * 3 + k] * li[j * 3 + k];
      m[i * 3 + j] = acc;
    }
  for (int i = 0; i < n; i++)                 /* exact symmetry for the rotations */
    for (int j = i + 1; j < n; j++)
      m[i * 3 + j] = m[j * 3 + i] = 0.5 * (m[i * 3 + j] + m[j * 3 + i]);
  const double logdet0 = cls->logdet_h[l];
  /* the two cases without a rotation: every λ ≤ 1 (trace ≤ 1: Σ = Σ_h), and every
   * λ ≥ 1 (N' − I positive definite, leading minors: Σ = Σ_h^½ N' Σ_h^½ᵀ) */
  double tr = m[0] + m[4] + (n == 3 ? m[8] : 0.0);
  if (tr <= 1.0) {
    *d2 = w[0] * w[0] + w[1] * w[1] + (n == 3 ? w[2] * w[2] : 0.0);
    *lognorm = -0.5 * n * log (2.0 * M_PI) - 0.5 * logdet0;
    return true;
  }
  {
    double a0 = m[0] - 1, b0 = m[1], c0 = m[2], d0 = m[4] - 1, g0 = m[5], f0 = m[8] - 1;
    double minor2 = a0 * d0 - b0 * b0;
    double minor3 = n == 3 ? a0 * (d0 * f0 - g0 * g0) - b0 * (b0 * f0 - g0 * c0)
        + c0 * (b0 * g0 - d0 * c0) : 1.0;
    if (a0 > 0 && minor2 > 0 && minor3 > 0) {
      /* solve N' x = w by the adjugate; det N' > 0 */
      double A = m[0], B = m[1], C = m[2], D = m[4], E = m[5], F = n == 3 ? m[8] : 1.0;
      if (n == 2) {
        double det = A * D - B * B;
        *d2 = (D * w[0] * w[0] - 2 * B * w[0] * w[1] + A * w[1] * w[1]) / det;
        *lognorm = -log (2.0 * M_PI) - 0.5 * (logdet0 + log (det));
        return true;
      }
      double c00 = D * F - E * E, c01 = -(B * F - E * C), c02 = B * E - D * C;
      double c11 = A * F - C * C, c12 = -(A * E - B * C), c22 = A * D - B * B;
      double det = A * c00 + B * c01 + C * c02;
      *d2 = (c00 * w[0] * w[0] + c11 * w[1] * w[1] + c22 * w[2] * w[2]
          + 2 * (c01 * w[0] * w[1] + c02 * w[0] * w[2] + c12 * w[1] * w[2])) / det;
      *lognorm = -1.5 * log (2.0 * M_PI) - 0.5 * (logdet0 + log (det));
      return true;
    }
  }
  double lam[3], v[9];
  jacobi_sym (n, m, lam, v);
  double q = 0, logdet = logdet0;
  for (int k = 0; k < n; k++) {
    double s = lam[k] > 1.0 ? lam[k] : 1.0, u = 0;
    for (int i = 0; i < n; i++)
      u += v[i * 3 + k] * w[i];
    q += u * u / s;
    logdet += log (s);
  }
  *d2 = q;
  *lognorm = -0.5 * n * log (2.0 * M_PI) - 0.5 * logdet;
  return true;
}

/* The floor is a prior pseudo-count for background colours not seen yet, worth
 * FLOOR_PRIOR_FRAMES frames of histogram: its weight falls as the histogram
 * accumulates evidence. */
#define FLOOR_PRIOR_FRAMES 30.0

/* The background floor for this frame (classify.h): bg_floor on the first frame after
 * a reset, bg_floor · τ / (τ + k) on the k-th (τ = FLOOR_PRIOR_FRAMES), never below
 * bg_floor_min. */
static double
floor_now (const cs_classifier *cls)
{
  double f = cls->floor_density * FLOOR_PRIOR_FRAMES
      / (FLOOR_PRIOR_FRAMES + (double) cls->frames);
  f = f > cls->floor_min_density ? f : cls->floor_min_density;
  return f < cls->core_floor_cap ? f : cls->core_floor_cap;
}

/* The model's core (classify.h "Stability"): the histogram bins whose centre lies
 * within Mahalanobis² core_gate of a principal condition (weight ≥ CORE_WEIGHT of the
 * largest), and the floor's ceiling
 *   cap = p_o_floor / (1 − p_o_floor) · (1 − t) / t · min_l e^(−core_gate/2) N_l(peak) ·
 *         w_l / w_max
 * under which a core colour's posterior stays ≥ t at the least prior. */
#define CORE_WEIGHT 0.1

/* cls->core_bin is a bit set of bins (16 KiB at full size: it stays in L1 while the
 * background update looks up every candidate's bin) */
static inline void
core_set (uint64_t *set, uint32_t b)
{
  set[b >> 6] |= (uint64_t) 1 << (b & 63);
}

static inline bool
core_has (const uint64_t *set, uint32_t b)
{
  return (set[b >> 6] >> (b & 63)) & 1;
}

static void
build_core (cs_classifier *cls)
{
  const double cg = cls->cfg.core_gate;
  memset (cls->core_bin, 0, (size_t) cls->n_bins / 8);
  cls->core_floor_cap = INFINITY;
  if (!(cg > 0))
    return;
  double wmax = 0;
  for (int l = 0; l < cls->n; l++)
    wmax = cls->weight[l] > wmax ? cls->weight[l] : wmax;
  bool principal[CS_MODEL_MAX_CONDITIONS];
  double tmin = INFINITY;
  for (int l = 0; l < cls->n; l++) {
    principal[l] = cls->weight[l] >= CORE_WEIGHT * wmax;
    if (principal[l]) {
      double t = exp (cls->lognorm[l] - 0.5 * cg) * cls->weight[l] / wmax;
      tmin = t < tmin ? t : tmin;
    }
  }
  const double f = cls->cfg.p_o_floor, thr = cls->cfg.threshold;
  cls->core_floor_cap = f / (1.0 - f) * (1.0 - thr) / thr * tmin;
  const int nk = cls->cfg.use_chroma ? HB_C : 1;
  for (int k = 0; k < nk; k++)
    for (int j = 0; j < HB_L; j++)
      for (int i = 0; i < HB_L; i++) {
        const double l1 = (i + 0.5) * CHART_MAX / HB_L, l3 = (j + 0.5) * CHART_MAX / HB_L;
        const double c = (k + 0.5) * CHROMA_MAX / HB_C;
        for (int l = 0; l < cls->n; l++) {
          if (!principal[l])
            continue;
          const double e0 = l1 - cls->mu[l][0], e1 = l3 - cls->mu[l][1];
          const double ec = cls->cfg.use_chroma ? c - cls->cmu[l] : 0.0;
          const double q = cls->icov[l][0] * e0 * e0 + 2 * cls->icov[l][1] * e0 * e1
              + cls->icov[l][2] * e1 * e1 + ec * ec * cls->cinv[l];
          if (q <= cg) {
            core_set (cls->core_bin, cls->slot_of[(k * HB_L + j) * HB_L + i]);
            break;
          }
        }
      }
  /* a new model's core forgets what the histogram held there */
  for (long i = 0; i < cls->n_live; i++)
    if (core_has (cls->core_bin, cls->live[i]))
      cls->hist[cls->live[i]] = 0.0f;
}

/* Builds the quantised-RGB table: candidates and their likelihoods. */
/* The candidate table is indexed by rank: the candidate colours are numbered in
 * colour order, and colour idx's number is cand_rank[idx / 32] (the candidates
 * before its 32-colour word) plus the set bits of that word below it. Instead of a
 * 4-byte number per colour of the cube (1 MiB at 6 bits, 8 MiB at 7, nearly all of
 * it for colours that are no candidate), 4 bytes per 32 colours, next to the bit
 * table every pixel reads anyway: a small window's candidates no longer wait for a
 * cold line of a table far larger than the caches before their entry. */
static inline uint32_t
rank_word (const uint64_t *cb, size_t w)
{
  return (uint32_t) (cb[w >> 1] >> (32 * (w & 1)));
}

static inline uint32_t
cand_id (const uint64_t *cb, const uint32_t *rank, uint32_t idx)
{
  const uint32_t below = rank_word (cb, idx >> 5) & ((1u << (idx & 31)) - 1u);
  return rank[idx >> 5] + (uint32_t) __builtin_popcount (below);
}

static void rho_row (const cs_classifier *cls, const float *m, float *r);
static inline float cand_best (const cand_t *cand, const cand2_t *cand2, uint32_t id,
    const float *rho, int *bl, uint32_t *bin);

static cs_status
build_tables (cs_classifier *cls)
{
  int bits = cls->cfg.lut_bits, levels = 1 << bits, shift = 8 - bits;
  size_t ncol = (size_t) 1 << (3 * bits);
  uint64_t *cb = calloc ((ncol + 63) / 64, sizeof *cb);
  uint32_t *ci = malloc ((ncol + 31) / 32 * sizeof *ci);
  size_t cap = 4096;
  cand_t *cand = malloc (cap * sizeof *cand);
  uint64_t *seen = NULL;
  uint32_t *lut = NULL;
  uint64_t *wr = NULL, *bm = NULL;
  uint32_t *cbins = NULL, *llb = NULL, *slot_of = NULL, *bin_at = NULL;
  float *lbest = NULL, *nhist = NULL;
  uint8_t *nmark = NULL;
  long nbins = 0;
  cand2_t *c2 = NULL;
  if (!cb || !ci || !cand)
    goto nomem;
  long nc = 0;
  double half = ((1 << shift) - 1) / 2.0, gate = cls->cfg.gate;
  double thr = cls->cfg.achromatic;
  /* per-level channel variance: sensor noise at the bin centre + the quantisation
   * noise of a table bin (w = 2^shift counts wide: w²/12) */
  const double qvar = (double) (1 << shift) * (double) (1 << shift) / 12.0;
  double lvar[128];
  for (int q = 0; q < levels; q++)
    lvar[q] = channel_var (cls, (q << shift) + half, qvar);
  for (int qr = 0; qr < levels; qr++)
    for (int qg = 0; qg < levels; qg++)
      for (int qb = 0; qb < levels; qb++) {
        size_t idx = ((size_t) qr << (2 * bits)) | ((size_t) qg << bits) | (size_t) qb;
        /* the colour as it would look under the learning light (von Kries gains of
         * the colour constancy; 1 without it): its value and its noise scale */
        const double *gn = cls->gain;
        double r = gn[0] * ((qr << shift) + half), g = gn[1] * ((qg << shift) + half);
        double b = gn[2] * ((qb << shift) + half);
        double h[3], c;
        if (!cs_l1l2l3 (r, g, b, thr > 0 ? thr : 1e-9, h, &c))
          continue;
        double d2[CS_MODEL_MAX_CONDITIONS], ln[CS_MODEL_MAX_CONDITIONS], dmin = INFINITY;
        double nz[9];
        const double var[3] = { gn[0] * gn[0] * lvar[qr], gn[1] * gn[1] * lvar[qg],
          gn[2] * gn[2] * lvar[qb] };
        if (cls->noise_sigma > 0) {
          if (noise_achromatic (r, g, b, var))
            continue;
          /* before any propagation: |∂l1|, |∂l3| ≤ 2/D and |∂c| ≤ 4/S per channel
           * bound tr Σ_noise, so |e|² / (λmax(Σ_h) + bound) ≤ d²; a colour far from
           * every condition even so is skipped (most of the cube) */
          const double dd = fabs (r - g) + fabs (r - b) + fabs (g - b), ss = r + g + b;
          const double tb = (var[0] + var[1] + var[2])
              * (8.0 / (dd * dd) + (cls->cfg.use_chroma ? 16.0 / (ss * ss) : 0.0));
          bool near = false;
          for (int l = 0; l < cls->n && !near; l++) {
            double e0 = h[0] - cls->mu[l][0], e1 = h[2] - cls->mu[l][1];
            double ec = cls->cfg.use_chroma ? c - cls->cmu[l] : 0.0;
            near = e0 * e0 + e1 * e1 + ec * ec <= gate * (cls->cmax[l] + tb);
          }
          if (!near)
            continue;
        }
        const bool noisy = cls->noise_sigma > 0
            && colour_noise_cov (r, g, b, thr > 0 ? thr : 1e-9, var, nz);
        /* |e|² / (λmax(Σ_h) + tr Σ_noise) ≤ d² under Σ_h + Σ_noise: a cheap first test */
        const double ntr = noisy ? nz[0] + nz[4] + (cls->cfg.use_chroma ? nz[8] : 0.0) : 0;
        for (int l = 0; l < cls->n; l++) {
          double e0 = h[0] - cls->mu[l][0], e1 = h[2] - cls->mu[l][1];
          double ec = cls->cfg.use_chroma ? c - cls->cmu[l] : 0.0, q;
          if (noisy && ((e0 * e0 + e1 * e1 + ec * ec) > gate * (cls->cmax[l] + ntr)
                  || sum_mahal (cls, l, e0, e1, ec, nz) > gate)) {
            d2[l] = INFINITY;          /* beyond the gate even with Σ_h + Σ_noise */
            ln[l] = 0.0;
            continue;
          }
          if (!noisy || !noisy_mahal (cls, l, e0, e1, ec, nz, &q, &ln[l])) {
            q = cls->icov[l][0] * e0 * e0 + 2 * cls->icov[l][1] * e0 * e1
                + cls->icov[l][2] * e1 * e1 + ec * ec * cls->cinv[l];
            ln[l] = cls->lognorm[l];
          }
          d2[l] = q;
          if (q < dmin)
            dmin = q;
        }
        if (!(dmin <= gate))
          continue;
        if ((size_t) nc == cap) {
          cap *= 2;
          cand_t *nn = realloc (cand, cap * sizeof *cand);
          if (!nn)
            goto nomem;
          cand = nn;
        }
        cand_t *e = &cand[nc];
        memset (e, 0, sizeof *e);
        /* keep the TOP_K most likely conditions within the gate, best first */
        for (int l = 0; l < cls->n; l++) {
          if (!(d2[l] <= gate))
            continue;
          float v = (float) exp (ln[l] - 0.5 * d2[l]);
          for (int k = 0; k < TOP_K; k++) {
            if (v > e->lik[k]) {
              for (int j = TOP_K - 1; j > k; j--) {
                e->lik[j] = e->lik[j - 1];
                e->l[j] = e->l[j - 1];
              }
              e->lik[k] = v;
              e->l[k] = (uint8_t) l;
              break;
            }
          }
        }
        e->bin = (uint32_t) hist_bin (cls, h[0], h[2], c);   /* the slot below */
        cb[idx >> 6] |= (uint64_t) 1 << (idx & 63);
        nc++;
      }
  /* the bins the candidates fall in (every bin the background update can write) */
  bm = calloc ((size_t) cls->n_bins / 64 + 1, sizeof *bm);
  if (!bm)
    goto nomem;
  for (long k = 0; k < nc; k++)
    bm[cand[k].bin >> 6] |= (uint64_t) 1 << (cand[k].bin & 63);
  for (size_t w = 0; w <= (size_t) cls->n_bins / 64; w++)
    nbins += __builtin_popcountll (bm[w]);
  cbins = malloc (((size_t) nbins + 1) * sizeof *cbins);
  if (!cbins)
    goto nomem;
  nbins = 0;
  for (size_t w = 0; w <= (size_t) cls->n_bins / 64; w++)
    for (uint64_t v = bm[w]; v; v &= v - 1)
      cbins[nbins++] = (uint32_t) (w * 64 + (size_t) __builtin_ctzll (v));
  free (bm);
  bm = NULL;
  /* the slots: the candidates' bins first (rising), then the others (rising) */
  const int nb = cls->n_bins;
  slot_of = malloc ((size_t) nb * sizeof *slot_of);
  bin_at = malloc ((size_t) nb * sizeof *bin_at);
  if (!slot_of || !bin_at)
    goto nomem;
  for (int b = 0; b < nb; b++)
    slot_of[b] = UINT32_MAX;
  for (long i = 0; i < nbins; i++) {
    slot_of[cbins[i]] = (uint32_t) i;
    bin_at[i] = cbins[i];
  }
  for (int b = 0, sl = (int) nbins; b < nb; b++)
    if (slot_of[b] == UINT32_MAX) {
      slot_of[b] = (uint32_t) sl;
      bin_at[sl++] = (uint32_t) b;
    }
  for (long k = 0; k < nc; k++) {
    cand[k].bin = slot_of[cand[k].bin];
    cand[k].lik0 = cand[k].lik[0];
    cand[k].bin_l0 = cand[k].bin | (uint32_t) cand[k].l[0] << CS_LUT_L_SHIFT;
  }
  /* the histogram's state moves to the new slots (a model or gain change moves the
   * candidates' bins) */
  if (cls->bin_at) {
    nhist = calloc ((size_t) nb, sizeof *nhist);
    nmark = calloc ((size_t) nb, 1);
    if (!nhist || !nmark)
      goto nomem;
  }
  /* candidates are numbered in colour order, so a colour's number is its rank among
   * the set bits: the count before its 32-colour word plus the set bits below it */
  uint32_t before = 0;
  for (size_t w = 0; w < (ncol + 31) / 32; w++) {
    ci[w] = before;
    before += (uint32_t) __builtin_popcount (rank_word (cb, w));
  }
  /* the marks of the frame-to-frame prefetch list */
  seen = calloc ((size_t) nc / 64 + 1, sizeof *seen);
  lut = malloc (((size_t) nc + 1) * sizeof *lut);
  lbest = malloc (((size_t) nc + 1) * sizeof *lbest);
  llb = malloc (((size_t) nc + 1) * sizeof *llb);
  wr = malloc ((ncol + 31) / 32 * sizeof *wr);
  if (!seen || !lut || !lbest || !llb || !wr)
    goto nomem;
  for (size_t w = 0; w < (ncol + 31) / 32; w++)
    wr[w] = rank_word (cb, w) | (uint64_t) ci[w] << 32;
  /* at most two conditions: the compact table (cand2_t) replaces cand_t */
  if (cls->n <= 2) {
    c2 = malloc (((size_t) nc + 1) * sizeof *c2);
    if (!c2)
      goto nomem;
    for (long k = 0; k < nc; k++) {
      c2[k].lik[0] = cand[k].lik[0];
      c2[k].lik[1] = cand[k].lik[1];
      c2[k].lpk = (uint32_t) cand[k].l[0] | (uint32_t) cand[k].l[1] << 8;
      c2[k].bin = cand[k].bin;
    }
    free (cand);
    cand = NULL;
  }
  {
    /* each candidate's MAP term and winner under the uniform map's ρ row, as
     * cs_classifier_run makes that row (build_lut adds the per-call posterior) */
    float umap[CS_MODEL_MAX_CONDITIONS], urow[CS_MODEL_MAX_CONDITIONS];
    for (int l = 0; l < cls->n; l++)
      umap[l] = 1.0f / cls->n;
    rho_row (cls, umap, urow);
    for (long id = 0; id < nc; id++) {
      int bl;
      uint32_t bin;
      lbest[id] = cand_best (cand, c2, (uint32_t) id, urow, &bl, &bin);
      llb[id] = bin | (uint32_t) bl << CS_LUT_L_SHIFT;
    }
  }
  free (cls->cand_bits);
  free (cls->cand_rank);
  free (cls->cand);
  free (cls->cand2);
  free (cls->seen);
  free (cls->lut);
  free (cls->lut_best);
  free (cls->lut_lb);
  cls->lut_best = lbest;
  cls->lut_lb = llb;
  free (cbins);                  /* their slots are 0 .. nbins − 1 */
  cls->n_cand_bins = nbins;
  if (nhist) {
    for (long i = 0; i < cls->n_live; i++) {
      const uint32_t o = cls->live[i], t = slot_of[cls->bin_at[o]];
      nhist[t] = cls->hist[o];
      nmark[t] = 1;
      cls->live[i] = t;
    }
    free (cls->hist);
    free (cls->live_mark);
    cls->hist = nhist;
    cls->live_mark = nmark;
  }
  free (cls->slot_of);
  free (cls->bin_at);
  cls->slot_of = slot_of;
  cls->bin_at = bin_at;
  cls->lut = lut;
  cls->cand2 = c2;
  cls->cand_bits = cb;
  memset (cls->coarse, 0, sizeof cls->coarse);
  for (size_t q = 0; q < ((size_t) 1 << (3 * bits)); q++)
    if (cb[q >> 6] >> (q & 63) & 1) {
      const size_t qr = q >> (2 * bits), qg = (q >> bits) & ((1u << bits) - 1);
      const size_t qb = q & ((1u << bits) - 1);
      const size_t c = (qr >> (bits - 3)) << 6 | (qg >> (bits - 3)) << 3 | (qb >> (bits - 3));
      cls->coarse[c >> 3] |= (uint8_t) (1u << (c & 7));
    }
  cls->cand_rank = ci;
  free (cls->cand_wr);
  cls->cand_wr = wr;
  cls->cand = cand;
  cls->seen = seen;
  cls->n_pf = 0;                 /* its entries named the old tables */
  cls->n_cand = nc;
  cls->bits = bits;
  cls->shift = shift;
  build_core (cls);              /* its bins are slots: where this build put them */
  return CS_OK;

nomem:
  free (lbest);
  free (llb);
  free (slot_of);
  free (bin_at);
  free (nhist);
  free (nmark);
  free (bm);
  free (cbins);
  free (cb);
  free (ci);
  free (cand);
  free (c2);
  free (seen);
  free (lut);
  free (wr);
  return CS_ERR_NOMEM;
}

static void
map_uniform (cs_classifier *cls)
{
  if (!cls->map)
    return;
  size_t n = (size_t) cls->cols * cls->rows * cls->n;
  float u = 1.0f / cls->n;
  for (size_t i = 0; i < n; i++)
    cls->map[i] = u;
  for (size_t c = 0; c < (size_t) cls->cols * cls->rows; c++)
    cls->map_stamp[c] = cls->map_clock;
  cls->acc_dx = cls->acc_dy = 0;
}

/* (1 − map_decay)^k, the factor of k pending decay steps. */
static float
decay_factor (const cs_classifier *cls, uint64_t k)
{
  return k < DECAY_POW_N ? cls->decay_pow[k]
      : (float) pow (1.0 - cls->cfg.map_decay, (double) k);
}

/* Cell c's map entries as of now, into out[n] (may be the map itself). */
static void
map_cell_now (const cs_classifier *cls, int c, float *out)
{
  const float *m = cls->map + (size_t) c * cls->n;
  const uint64_t k = cls->map_clock - cls->map_stamp[c];
  if (k == 0) {
    memmove (out, m, (size_t) cls->n * sizeof (float));
    return;
  }
  const float uni = 1.0f / cls->n, f = decay_factor (cls, k);
  for (int l = 0; l < cls->n; l++)
    out[l] = uni + f * (m[l] - uni);
}

/* Brings cell c up to date (its pending decay steps applied). */
static inline void
map_cell_update (cs_classifier *cls, int c)
{
  if (cls->map_stamp[c] != cls->map_clock) {
    map_cell_now (cls, c, cls->map + (size_t) c * cls->n);
    cls->map_stamp[c] = cls->map_clock;
  }
}

static void
free_map (cs_classifier *cls)
{
  free (cls->map);
  free (cls->map_stamp);
  cls->map_stamp = NULL;
  free (cls->rho);
  free (cls->cell_votes);
  free (cls->zone);
  free (cls->uni);
  free (cls->stack);
  free (cls->cell_tot);
  free (cls->tspan);
  free (cls->fc_bin);
  free (cls->fc_cnt);
  free (cls->fc_rown);
  free (cls->xcell);
  free (cls->row_x);
  free (cls->row_idx);
  free (cls->row_col);
  cls->row_col = NULL;
  free (cls->row_clean);
  cls->row_clean = NULL;
  cls->xcell = NULL;
  cls->row_x = NULL;
  cls->row_idx = NULL;
  cls->map = NULL;
  cls->rho = NULL;
  cls->cell_votes = NULL;
  cls->zone = NULL;
  cls->uni = NULL;
  cls->stack = NULL;
  cls->cell_tot = NULL;
  cls->tspan = NULL;
  cls->fc_bin = NULL;
  cls->fc_cnt = NULL;
  cls->fc_rown = NULL;
  cls->fc_cap = 0;
  cls->width = cls->height = cls->cols = cls->rows = 0;
}

static cs_status
alloc_map (cs_classifier *cls, int width, int height)
{
  free_map (cls);
  int cell = cls->cfg.map_cell;
  int cols = (width + cell - 1) / cell, rows = (height + cell - 1) / cell;
  size_t n = (size_t) cols * rows * CS_MODEL_MAX_CONDITIONS;
  cls->map = malloc (n * sizeof (float));
  cls->map_stamp = malloc ((size_t) cols * rows * sizeof (uint64_t));
  cls->rho = malloc (n * sizeof (float));
  cls->cell_votes = malloc (n * sizeof (int32_t));
  cls->zone = malloc ((size_t) cols * rows);
  cls->uni = malloc ((size_t) cols * rows);
  cls->stack = malloc ((size_t) cols * rows * sizeof (int));
  cls->cell_tot = malloc ((size_t) cols * rows * sizeof (int32_t));
  cls->tspan = malloc ((size_t) height * sizeof (cs_span));
  cls->fc_cap = (long) width * height / 16 + 1024;
  /* + 16: the fused kernel stores 16 words at a time */
  cls->fc_bin = malloc (((size_t) cls->fc_cap + 16) * sizeof (uint32_t));
  cls->fc_cnt = malloc ((size_t) height * cols * sizeof (uint16_t));
  cls->fc_rown = malloc ((size_t) height * sizeof (uint16_t));
  cls->xcell = malloc ((size_t) width * sizeof (uint16_t));
  cls->row_x = malloc (((size_t) width + 16) * sizeof (uint16_t));
  cls->row_idx = malloc (((size_t) width + 16) * sizeof (uint32_t));
  cls->row_col = malloc (((size_t) width + 16) * sizeof (uint32_t));
  cls->row_clean = calloc ((size_t) height, 1);
  if (!cls->map || !cls->map_stamp || !cls->rho || !cls->cell_votes || !cls->zone
      || !cls->uni || !cls->stack || !cls->cell_tot || !cls->tspan || !cls->fc_bin
      || !cls->fc_cnt || !cls->fc_rown || !cls->xcell || !cls->row_x || !cls->row_idx
      || !cls->row_col || !cls->row_clean) {
    free_map (cls);
    return CS_ERR_NOMEM;
  }
  for (int x = 0; x < width; x++)
    cls->xcell[x] = (uint16_t) (x / cell);
  cls->width = width;
  cls->height = height;
  cls->cols = cols;
  cls->rows = rows;
  map_uniform (cls);
  return CS_OK;
}

/* Empties the background histogram (only the bins written since the last clear). */
static void
hist_clear (cs_classifier *cls)
{
  for (long i = 0; i < cls->n_live; i++) {
    cls->hist[cls->live[i]] = 0.0f;
    cls->live_mark[cls->live[i]] = 0;
  }
  cls->n_live = 0;
  cls->hist_scale = 1.0;
}

/* Folds hist_scale into the stored bins (before it gets too small for them). */
static void
hist_fold_scale (cs_classifier *cls)
{
  const float s = (float) cls->hist_scale;
  for (long i = 0; i < cls->n_live; i++)
    cls->hist[cls->live[i]] *= s;
  cls->hist_scale = 1.0;
}

void
cs_classifier_reset (cs_classifier *cls)
{
  if (!cls)
    return;
  map_uniform (cls);
  cls->p_o = cls->cfg.p_o_initial;
  cls->prev_target = -1;
  hist_clear (cls);
  cls->frames = 0;
  cls->ran = false;
}

/* (Re)creates the weak classifier of "Growth" for cls's model and gains: none when
 * grow_ratio is 0 or no noise is propagated. */
static cs_status
make_weak (cs_classifier *cls)
{
  cs_classifier_destroy (cls->weak);
  cls->weak = NULL;
  if (!(cls->cfg.grow_ratio > 0) || !(cls->noise_sigma > 0))
    return CS_OK;
  cs_classifier_config wc = cls->cfg;
  wc.grow_ratio = 0;
  wc.retain_outputs = false;
  wc.noise_sigma = cls->noise_sigma / cls->cfg.grow_ratio;
  cs_classifier *w = NULL;
  cs_status st = cs_classifier_create (&cls->model, &wc, &w);
  if (st != CS_OK)
    return st;
  if (cls->gain[0] != 1.0 || cls->gain[1] != 1.0 || cls->gain[2] != 1.0) {
    memcpy (w->gain, cls->gain, sizeof w->gain);
    st = build_tables (w);
    if (st != CS_OK) {
      cs_classifier_destroy (w);
      return st;
    }
  }
  cls->weak = w;
  return CS_OK;
}

cs_status
cs_classifier_create (const cs_model *model, const cs_classifier_config *cfg,
    cs_classifier **out)
{
  if (out)
    *out = NULL;
  if (!model || !out)
    return CS_ERR_ARG;
  cs_classifier_config def;
  if (!cfg) {
    cs_classifier_config_default (&def);
    cfg = &def;
  }
  if (check_config (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_classifier *cls = calloc (1, sizeof *cls);
  if (!cls)
    return CS_ERR_NOMEM;
  cls->cfg = *cfg;
  cls->gain[0] = cls->gain[1] = cls->gain[2] = 1.0;
  for (int k = 0; k < DECAY_POW_N; k++)
    cls->decay_pow[k] = (float) pow (1.0 - cfg->map_decay, k);
  cs_status st = prepare_model (cls, model);
  if (st != CS_OK) {
    free (cls);
    return st;
  }
  cls->model = *model;
  cls->n_bins = HB_L * HB_L * (cfg->use_chroma ? HB_C : 1);
  cls->hist = calloc ((size_t) cls->n_bins, sizeof (float));
  cls->frame_hist = calloc ((size_t) cls->n_bins, sizeof (uint64_t));
  cls->touched = malloc ((size_t) cls->n_bins * sizeof (uint32_t));
  cls->live = malloc ((size_t) cls->n_bins * sizeof (uint32_t));
  cls->live_mark = calloc ((size_t) cls->n_bins, 1);
  cls->core_bin = calloc ((size_t) cls->n_bins / 64, sizeof (uint64_t));
  cls->pf = malloc (PF_MAX * sizeof *cls->pf);
  cls->hist_scale = 1.0;
  if (!cls->hist || !cls->frame_hist || !cls->touched || !cls->live || !cls->live_mark
      || !cls->pf || !cls->core_bin) {
    cs_classifier_destroy (cls);
    return CS_ERR_NOMEM;
  }
  double binvol = (CHART_MAX / HB_L) * (CHART_MAX / HB_L);
  double volume = CHART_MAX * CHART_MAX;
  if (cfg->use_chroma) {
    binvol *= CHROMA_MAX / HB_C;
    volume *= CHROMA_MAX;
  }
  cls->inv_binvol = 1.0 / binvol;
  cls->floor_density = cfg->bg_floor / volume;
  cls->floor_min_density = (cfg->bg_floor_min < cfg->bg_floor ? cfg->bg_floor_min
      : cfg->bg_floor) / volume;
  st = build_tables (cls);
  if (st != CS_OK) {
    cs_classifier_destroy (cls);
    return st;
  }
  cs_classifier_reset (cls);
  cls->weak_stale = true;
  for (int msk = 0; msk < 256; msk++) {
    uint32_t v = 0;
    int k = 0;
    for (int j = 0; j < 8; j++)
      if (msk & (1 << j))
        v |= (uint32_t) j << (3 * k++);
    cls->pack_lut[msk] = v;
  }
#if CS_HAVE_AVX2_PATH
  __builtin_cpu_init ();
  cls->avx2 = __builtin_cpu_supports ("avx2") && getenv ("CS_NO_AVX2") == NULL;
  const char *tm = getenv ("CS_TEACH");
  cls->teach_mode = !tm ? 0 : strcmp (tm, "scan") == 0 ? 1 : strcmp (tm, "test") == 0
      ? -1 : 0;
  const char *dm = getenv ("CS_DENSE");
  cls->dense_mode = !dm ? 0 : strcmp (dm, "always") == 0 ? 1 : strcmp (dm, "never") == 0
      ? -1 : 0;
#if CS_HAVE_AVX512_PATH
  cls->avx512 = cls->avx2 && __builtin_cpu_supports ("avx512f")
      && __builtin_cpu_supports ("avx512bw") && __builtin_cpu_supports ("avx512vbmi")
      && __builtin_cpu_supports ("avx512vpopcntdq") && getenv ("CS_NO_AVX512") == NULL;
#endif
#endif
  *out = cls;
  return CS_OK;
}

void
cs_classifier_destroy (cs_classifier *cls)
{
  if (!cls)
    return;
  free (cls->cand_bits);
  free (cls->cand_rank);
  free (cls->cand_wr);
  free (cls->cand);
  free (cls->cand2);
  free (cls->seen);
  free (cls->lut);
  free (cls->lut_best);
  free (cls->lut_lb);
  free (cls->pf);
  free (cls->hist);
  free (cls->frame_hist);
  free (cls->touched);
  free (cls->live);
  free (cls->live_mark);
  free (cls->core_bin);
  free (cls->slot_of);
  free (cls->bin_at);
  free (cls->grow_state);
  free (cls->grow_queue);
  cs_classifier_destroy (cls->weak);
  free_map (cls);
  free (cls);
}

cs_status
cs_classifier_set_model (cs_classifier *cls, const cs_model *model)
{
  if (!cls || !model)
    return CS_ERR_ARG;
  /* Work on a copy: build_tables frees the old tables only on success, so on any
   * failure the classifier is left exactly as it was. */
  cs_classifier tmp = *cls;
  cs_status st = prepare_model (&tmp, model);
  if (st == CS_OK)
    st = build_tables (&tmp);
  if (st != CS_OK)
    return st;
  int old_n = cls->n;
  tmp.model = *model;
  *cls = tmp;
  if (cls->n != old_n)
    map_uniform (cls);
  /* the map's rows may have another length now: growth waits for the next call */
  cls->ran = false;
  cls->weak_stale = true;
  return CS_OK;
}

/* A table rebuild follows the scene's light only when a gain moved by more than
 * this (in ln units, 3 %) from the table's: estimates jitter from frame to frame. */
#define CONSTANCY_TOL 0.03
#define CONSTANCY_MAX_GAIN 4.0

cs_status
cs_classifier_set_illuminant (cs_classifier *cls, const double illum[3])
{
  if (!cls)
    return CS_ERR_ARG;
  double g[3] = { 1, 1, 1 };
  const double *ref = cls->model.illum;
  if (illum && ref[0] > 0) {
    for (int c = 0; c < 3; c++)
      if (!isfinite (illum[c]) || !(illum[c] > 0))
        return CS_ERR_ARG;
    double lg = 0;
    for (int c = 0; c < 3; c++) {
      g[c] = ref[c] / illum[c];
      lg += log (g[c]);
    }
    for (int c = 0; c < 3; c++) {
      g[c] /= exp (lg / 3.0);
      g[c] = g[c] > CONSTANCY_MAX_GAIN ? CONSTANCY_MAX_GAIN
          : g[c] < 1.0 / CONSTANCY_MAX_GAIN ? 1.0 / CONSTANCY_MAX_GAIN : g[c];
    }
  }
  bool moved = false;
  for (int c = 0; c < 3; c++)
    moved = moved || fabs (log (g[c] / cls->gain[c])) > CONSTANCY_TOL;
  if (!moved)
    return CS_OK;
  double old[3] = { cls->gain[0], cls->gain[1], cls->gain[2] };
  memcpy (cls->gain, g, sizeof g);
  cs_status st = build_tables (cls);   /* frees the old tables only on success */
  if (st != CS_OK) {
    memcpy (cls->gain, old, sizeof old);
    return st;
  }
  cls->weak_gains_stale = true;
  return CS_OK;
}

void
cs_classifier_get_gains (const cs_classifier *cls, double gain[3])
{
  for (int c = 0; c < 3; c++)
    gain[c] = cls ? cls->gain[c] : 1.0;
}

/* ---- per frame ----------------------------------------------------------------- */

typedef struct {
  float p_o, thr;
  float bg_a, bg_b;  /* (1 − p(o))·B(h) = bg_a · hist[bin] + bg_b for this frame */
  long n_cand, n_target;
  int overflow;      /* the candidate buffer was too small: skip the bg update */
  int collect;       /* list this call's colours for the next call's prefetch */
  int dense;         /* rows through the fused AVX-512 kernel (DENSE_SHARE) */
  int use_lut;       /* cls->lut and cls->uni hold for this call */
  double sx, sy, sxx, syy, sxy;  /* sums over the target pixels (frame coordinates) */
  int tx0, ty0, tx1, ty1;        /* bounding box of the target pixels (inclusive) */
  uint8_t *clean;    /* cls->row_clean with retain_outputs: this call records in it */
  int skip;          /* its flags hold for this call's planes: cleared rows are kept */
} frame_ctx;

#if CS_HAVE_AVX2_PATH
/* Phase 1 with AVX2: 8 pixels at a time, their table words fetched with one gather;
 * a group without candidates (the vast majority) costs no store at all.
 * Returns the number of candidates appended to xs/ids; *done = pixels consumed (the
 * caller finishes the tail). Bit idx of the uint64 bitset is bit idx&31 of uint32
 * word idx>>5 on this little-endian target. */
__attribute__ ((target ("avx2"))) static int
phase1_avx2 (const uint8_t *p, int w, int bpp, int ro, int go, int bo, int bits,
    const uint32_t *bits32, const uint32_t *rank, const uint32_t *pack_lut,
    uint16_t *xs, uint32_t *ids, uint32_t *cols, int *done)
{
  const int shift = 8 - bits;
  const __m128i cr = _mm_cvtsi32_si128 (8 * ro + shift);
  const __m128i cg = _mm_cvtsi32_si128 (8 * go + shift);
  const __m128i cbb = _mm_cvtsi32_si128 (8 * bo + shift);
  const __m128i sr = _mm_cvtsi32_si128 (2 * bits), sg = _mm_cvtsi32_si128 (bits);
  const __m256i lm = _mm256_set1_epi32 ((1 << bits) - 1);
  const __m256i m31 = _mm256_set1_epi32 (31), one = _mm256_set1_epi32 (1);
  const __m128i shuf = _mm_setr_epi8 (0, 1, 2, -1, 3, 4, 5, -1, 6, 7, 8, -1, 9, 10, 11,
      -1);
  const __m256i iota = _mm256_setr_epi32 (0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i lut_sh = _mm256_setr_epi32 (0, 3, 6, 9, 12, 15, 18, 21);
  const __m256i seven = _mm256_set1_epi32 (7);
  /* per-byte popcount of a nibble, for the rank's popcount of 32-bit lanes */
  const __m256i nib = _mm256_setr_epi8 (0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4,
      0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
  const __m256i low4 = _mm256_set1_epi8 (0x0f);
  const __m256i ones8 = _mm256_set1_epi8 (1), ones16 = _mm256_set1_epi16 (1);
  int m = 0, x = 0;
  /* bpp 3 reads 16 bytes at 3x + 12: stay 10 pixels from the row end */
  const int lim = bpp == 3 ? w - 10 : w - 8;
  for (; x <= lim; x += 8) {
    __m256i v;
    if (bpp == 3) {
      __m128i a = _mm_loadu_si128 ((const __m128i *) (p + 3 * (size_t) x));
      __m128i b = _mm_loadu_si128 ((const __m128i *) (p + 3 * (size_t) x + 12));
      v = _mm256_set_m128i (_mm_shuffle_epi8 (b, shuf), _mm_shuffle_epi8 (a, shuf));
    } else {
      v = _mm256_loadu_si256 ((const __m256i *) (p + 4 * (size_t) x));
    }
    __m256i r = _mm256_and_si256 (_mm256_srl_epi32 (v, cr), lm);
    __m256i g = _mm256_and_si256 (_mm256_srl_epi32 (v, cg), lm);
    __m256i b = _mm256_and_si256 (_mm256_srl_epi32 (v, cbb), lm);
    __m256i idx = _mm256_or_si256 (_mm256_or_si256 (_mm256_sll_epi32 (r, sr),
            _mm256_sll_epi32 (g, sg)), b);
    const __m256i wi = _mm256_srli_epi32 (idx, 5), sh = _mm256_and_si256 (idx, m31);
    __m256i word = _mm256_i32gather_epi32 ((const int *) bits32, wi, 4);
    __m256i bit = _mm256_and_si256 (_mm256_srlv_epi32 (word, sh), one);
    int msk = _mm256_movemask_ps (_mm256_castsi256_ps (_mm256_slli_epi32 (bit, 31)));
    if (msk) {
      /* the candidates' numbers: rank of their word (one more gather, from a table
       * as small as the bit table) plus the popcount of the bits below them */
      __m256i sel = _mm256_cmpeq_epi32 (bit, one);
      const __m256i below = _mm256_and_si256 (word, _mm256_sub_epi32 (_mm256_sllv_epi32 (
                  one, sh), one));
      const __m256i pc8 = _mm256_add_epi8 (_mm256_shuffle_epi8 (nib, _mm256_and_si256 (
                  below, low4)), _mm256_shuffle_epi8 (nib, _mm256_and_si256 (
                  _mm256_srli_epi16 (below, 4), low4)));
      const __m256i pc = _mm256_madd_epi16 (_mm256_maddubs_epi16 (pc8, ones8), ones16);
      __m256i ci = _mm256_add_epi32 (_mm256_mask_i32gather_epi32 (_mm256_setzero_si256 (),
              (const int *) rank, wi, sel, 4), pc);
      /* left-pack the candidate lanes (no branch on which lanes they are: the
       * bit gather may miss the cache, and a mispredicted per-lane loop would
       * wait for it) and store 8; only popcount(msk) of them are kept */
      const __m256i perm = _mm256_and_si256 (_mm256_srlv_epi32 (_mm256_set1_epi32 (
                  (int) pack_lut[msk]), lut_sh), seven);
      _mm256_storeu_si256 ((__m256i *) (ids + m), _mm256_permutevar8x32_epi32 (ci, perm));
      _mm256_storeu_si256 ((__m256i *) (cols + m), _mm256_permutevar8x32_epi32 (idx, perm));
      const __m256i xv = _mm256_permutevar8x32_epi32 (_mm256_add_epi32 (
              _mm256_set1_epi32 (x), iota), perm);
      _mm_storeu_si128 ((__m128i *) (xs + m), _mm_packus_epi32 (
              _mm256_castsi256_si128 (xv), _mm256_extracti128_si256 (xv, 1)));
      m += __builtin_popcount ((unsigned) msk);
    }
  }
  *done = x < 0 ? 0 : x;
  return m;
}

/* 8 int32 lanes (each 0..255 or −1) → 8 bytes, lane order kept. */
__attribute__ ((target ("avx2"))) static inline uint64_t
lanes_to_bytes (__m256i v)
{
  const __m256i pick = _mm256_setr_epi8 (0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1,
      -1, -1, -1, -1, 0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m256i b = _mm256_permutevar8x32_epi32 (_mm256_shuffle_epi8 (v, pick),
      _mm256_setr_epi32 (0, 4, 1, 1, 1, 1, 1, 1));
  return (uint64_t) _mm_cvtsi128_si64 (_mm256_castsi256_si128 (b));
}

/* Phase 2 with AVX2: the candidates of a row 8 at a time (eq. 10–11 and the
 * posterior of classify.h), with gathers for the table entries (rc->cw: cand_t, or
 * cand2_t when K = 2), the map prior ρ and the background histogram.
 * Every operation is the scalar loop's own, in the same order and precision (mul,
 * add, div, compare; no FMA), so the results are bit-identical to it. K is the
 * number of table slots that can be non-zero (min(N_LS, TOP_K), 2 or 4): with K = 2
 * the table is the compact one, without slots 2 and 3 (they would be zero and could
 * never win the max).
 * Returns the number of candidates done (a multiple of 8, the caller finishes the
 * rest) and adds the target pixels to *nt. */
__attribute__ ((target ("avx2"))) static inline __attribute__ ((always_inline)) int
phase2_avx2_k (const row_ctx *rc, int m, long *nt, int64_t *sx, int64_t *sxx, const int K)
{
  __m256i acc_x = _mm256_setzero_si256 ();           /* Σ x of target lanes, per lane */
  __m256i acc_xx0 = _mm256_setzero_si256 (), acc_xx1 = _mm256_setzero_si256 ();
  /* entry layout: cand_t (8 words: lik[0..3], l packed, bin, …) for K = 4, cand2_t (4
   * words: lik[0..1], l packed, bin) for K = 2 */
  const int *const cw = rc->cw;
  const int id_shift = K == 2 ? 2 : 3, l_word = K == 2 ? 2 : 4, bin_word = K == 2 ? 3 : 5;
  const __m256 p_o = _mm256_set1_ps (rc->p_o), thr = _mm256_set1_ps (rc->thr);
  const __m256 bg_a = _mm256_set1_ps (rc->bg_a), bg_b = _mm256_set1_ps (rc->bg_b);
  const __m256 c255 = _mm256_set1_ps (255.0f), half = _mm256_set1_ps (0.5f);
  const __m256 one_f = _mm256_set1_ps (1.0f);
  const __m256i nv = _mm256_set1_epi32 (rc->n), crow = _mm256_set1_epi32 (rc->cell_row);
  const __m256i ff = _mm256_set1_epi32 (0xff), i255 = _mm256_set1_epi32 (255);
  const __m256i seven = _mm256_set1_epi32 (7);
  const __m256i minus1 = _mm256_set1_epi32 (-1);
  const __m256i x0v = _mm256_set1_epi32 (rc->x0);
  const __m256 inv_cell = _mm256_set1_ps (rc->inv_cell);
  int32_t *const votes = rc->votes;
  const int n = rc->n;
  long ntl = 0;
  int i = 0;
  for (; i + 8 <= m; i += 8) {
    const __m256i id8 = _mm256_slli_epi32 (_mm256_loadu_si256 ((const __m256i *) (rc->ids
                + i)), id_shift);
    const __m128i x16 = _mm_loadu_si128 ((const __m128i *) (rc->xs + i));
    const __m256i xv = _mm256_cvtepu16_epi32 (x16);
    /* map column (x0 + x) / map_cell, as floor((x0 + x + ½) · (1/map_cell)) in float:
     * exact for columns < 2^21 (the error, ≤ (x0+x+½)/cell · 2^−23, stays below the
     * ½/cell margin to the next column boundary); images are < 2^16 wide */
    const __m256i cell = _mm256_add_epi32 (crow, _mm256_cvttps_epi32 (_mm256_mul_ps (
                _mm256_add_ps (_mm256_cvtepi32_ps (_mm256_add_epi32 (xv, x0v)), half),
                inv_cell)));
    const __m256i rbase = _mm256_mullo_epi32 (cell, nv);
    const __m256i lpk = _mm256_i32gather_epi32 (cw, _mm256_add_epi32 (id8,
            _mm256_set1_epi32 (l_word)), 4);
    /* ρ of the lanes' conditions: when the 8 columns share one map cell (columns
     * rise along the row, so the first and the last decide) and N_LS ≤ 16, the
     * cell's ρ row is one or two registers and a lane's value a permute of them;
     * otherwise a gather. The same float either way. */
    const int c0 = _mm256_extract_epi32 (cell, 0), c7 = _mm256_extract_epi32 (cell, 7);
    const int one_cell = c0 == c7 && n <= 16;
    __m256 rlo = _mm256_setzero_ps (), rhi = _mm256_setzero_ps ();
    if (one_cell) {
      rlo = _mm256_loadu_ps (rc->rho + (size_t) c0 * n);
      if (n > 8)
        rhi = _mm256_loadu_ps (rc->rho + (size_t) c0 * n + 8);
    }
#define RHO_OF(L) (one_cell ? (n > 8 ? _mm256_blendv_ps (_mm256_permutevar8x32_ps (rlo, (L)), \
            _mm256_permutevar8x32_ps (rhi, (L)), _mm256_castsi256_ps (_mm256_cmpgt_epi32 ((L), \
                    seven))) : _mm256_permutevar8x32_ps (rlo, (L))) \
    : _mm256_i32gather_ps (rc->rho, _mm256_add_epi32 (rbase, (L)), 4))
    const __m256i bin = _mm256_i32gather_epi32 (cw, _mm256_add_epi32 (id8,
            _mm256_set1_epi32 (bin_word)), 4);
    const __m256 h = _mm256_i32gather_ps (rc->hist, bin, 4);
    const __m256i l0 = _mm256_and_si256 (lpk, ff);
    const __m256 r0 = RHO_OF (l0);
    const __m256 t0 = _mm256_mul_ps (_mm256_i32gather_ps ((const float *) cw, id8, 4), r0);
    __m256 best = t0;
    __m256i bl = l0;
    /* Slot 0 holds the colour's most likely condition (lik[0] ≥ lik[k]) and ρ ≤ 1, so
     * where ρ(l0) = 1 every t_k = lik[k]·ρ ≤ lik[k] ≤ lik[0] = t0 and slot 0 wins the
     * max (ties go to the lower slot). In cells whose map is uniform (never voted:
     * most of a cluttered frame) that holds for every lane, and the other slots are
     * not fetched; the result is the full evaluation's, bit for bit. */
    if (_mm256_movemask_ps (_mm256_cmp_ps (r0, one_f, _CMP_EQ_OQ)) != 0xff) {
      const __m256i l1 = _mm256_and_si256 (_mm256_srli_epi32 (lpk, 8), ff);
      const __m256 t1 = _mm256_mul_ps (_mm256_i32gather_ps ((const float *) cw,
              _mm256_add_epi32 (id8, _mm256_set1_epi32 (1)), 4), RHO_OF (l1));
      /* branch-free max, ties to the lower slot, as the scalar loop */
      const __m256 g01 = _mm256_cmp_ps (t1, t0, _CMP_GT_OQ);
      best = _mm256_blendv_ps (t0, t1, g01);
      bl = _mm256_castps_si256 (_mm256_blendv_ps (_mm256_castsi256_ps (l0),
              _mm256_castsi256_ps (l1), g01));
      if (K > 2) {
        const __m256i l2 = _mm256_and_si256 (_mm256_srli_epi32 (lpk, 16), ff);
        const __m256i l3 = _mm256_srli_epi32 (lpk, 24);
        const __m256 t2 = _mm256_mul_ps (_mm256_i32gather_ps ((const float *) cw,
                _mm256_add_epi32 (id8, _mm256_set1_epi32 (2)), 4), RHO_OF (l2));
        const __m256 t3 = _mm256_mul_ps (_mm256_i32gather_ps ((const float *) cw,
                _mm256_add_epi32 (id8, _mm256_set1_epi32 (3)), 4), RHO_OF (l3));
        const __m256 g23 = _mm256_cmp_ps (t3, t2, _CMP_GT_OQ);
        const __m256 b23 = _mm256_blendv_ps (t2, t3, g23);
        const __m256 l23 = _mm256_blendv_ps (_mm256_castsi256_ps (l2),
            _mm256_castsi256_ps (l3), g23);
        const __m256 g = _mm256_cmp_ps (b23, best, _CMP_GT_OQ);
        best = _mm256_blendv_ps (best, b23, g);
        bl = _mm256_castps_si256 (_mm256_blendv_ps (_mm256_castsi256_ps (bl), l23, g));
      }
    }
    const __m256 pt = _mm256_mul_ps (p_o, best);
    const __m256 bg = _mm256_add_ps (_mm256_mul_ps (bg_a, h), bg_b);
    const __m256 post = _mm256_div_ps (pt, _mm256_add_ps (pt, bg));
    const __m256 ist = _mm256_cmp_ps (post, thr, _CMP_GE_OQ);
    const __m256i pq = _mm256_cvttps_epi32 (_mm256_add_ps (_mm256_mul_ps (post, c255),
            half));
    if (rc->store_fc) {
      if (c0 == c7) {
        rc->ccnt[c0] += 8;
      } else {
        int32_t cs[8];
        _mm256_storeu_si256 ((__m256i *) cs, cell);
        cs_count_cells (rc->ccnt, cs, 0xff, 8);
      }
      _mm256_storeu_si256 ((__m256i *) (rc->fbin + i), _mm256_or_si256 (bin,
              _mm256_slli_epi32 (_mm256_sub_epi32 (i255, pq), 24)));
    }
    const int tm = _mm256_movemask_ps (ist);
    ntl += __builtin_popcount ((unsigned) tm);
    /* moments: the target lanes' columns (row-relative, < 2^16: the per-lane Σx of a
     * row stays below 2^31) and their squares in 64 bits */
    const __m256i xt = _mm256_and_si256 (xv, _mm256_castps_si256 (ist));
    acc_x = _mm256_add_epi32 (acc_x, xt);
    acc_xx0 = _mm256_add_epi64 (acc_xx0, _mm256_mul_epu32 (xt, xt));
    const __m256i xo = _mm256_srli_epi64 (xt, 32);
    acc_xx1 = _mm256_add_epi64 (acc_xx1, _mm256_mul_epu32 (xo, xo));
    /* votes of the target lanes into their (cell, l̂) slots */
    const __m256i blt = _mm256_blendv_epi8 (minus1, bl, _mm256_castps_si256 (ist));
    if (tm && c0 == c7) {
      /* one cell (the common case): count the target lanes per condition */
      int32_t *vc = votes + (size_t) c0 * n;
      int left = tm;
      for (int l = 0; l < n && left; l++) {
        const int ml = _mm256_movemask_ps (_mm256_castsi256_ps (_mm256_cmpeq_epi32 (blt,
                    _mm256_set1_epi32 (l))));
        vc[l] += __builtin_popcount ((unsigned) ml);
        left &= ~ml;
      }
    } else if (tm) {
      int32_t cs[8], ls[8];
      _mm256_storeu_si256 ((__m256i *) cs, cell);
      _mm256_storeu_si256 ((__m256i *) ls, blt);
      for (int j = 0; j < 8; j++)
        if (tm & (1 << j))
          votes[cs[j] * n + ls[j]]++;
    }
    /* outputs: one 8-byte store per plane when the 8 columns are consecutive */
    const int xa = rc->xs[i];
    if (rc->xs[i + 7] - xa == 7) {
      if (rc->prob) {
        const uint64_t v = lanes_to_bytes (pq);
        memcpy (rc->prob + xa, &v, 8);
      }
      if (rc->mask) {
        const uint64_t v = lanes_to_bytes (_mm256_and_si256 (_mm256_castps_si256 (ist),
                ff));
        memcpy (rc->mask + xa, &v, 8);
      }
      if (rc->light) {
        const uint64_t v = lanes_to_bytes (blt);
        memcpy (rc->light + xa, &v, 8);
      }
    } else {
      int32_t pqs[8], lts[8];
      _mm256_storeu_si256 ((__m256i *) pqs, pq);
      _mm256_storeu_si256 ((__m256i *) lts, blt);
      for (int j = 0; j < 8; j++) {
        const int xi = rc->xs[i + j];
        if (rc->prob)
          rc->prob[xi] = (uint8_t) pqs[j];
        if (rc->mask)
          rc->mask[xi] = (uint8_t) (((tm >> j) & 1) ? 255 : 0);
        if (rc->light)
          rc->light[xi] = (int8_t) lts[j];
      }
    }
  }
#undef RHO_OF
  *nt += ntl;
  int32_t lx[8];
  int64_t lxx[8];
  _mm256_storeu_si256 ((__m256i *) lx, acc_x);
  _mm256_storeu_si256 ((__m256i *) lxx, acc_xx0);
  _mm256_storeu_si256 ((__m256i *) (lxx + 4), acc_xx1);
  for (int j = 0; j < 8; j++) {
    *sx += lx[j];
    *sxx += lxx[j];
  }
  return i;
}

__attribute__ ((target ("avx2"))) static int
phase2_avx2 (const row_ctx *rc, int m, long *nt, int64_t *sx, int64_t *sxx)
{
  return rc->n <= 2 ? phase2_avx2_k (rc, m, nt, sx, sxx, 2)
      : phase2_avx2_k (rc, m, nt, sx, sxx, TOP_K);
}
#endif

/* The MAP of candidate id over its table slots with its cell's ρ row (eq. 10–11):
 * max_k lik_k·ρ(l_k), ties to the lower slot; *bl = l̂, *bin = its histogram bin.
 * Branch-free: which slot wins varies from pixel to pixel, so a branch mispredicts.
 * The compact table has two slots (the other two would be 0·ρ and never win). */
static inline __attribute__ ((always_inline)) float
cand_best (const cand_t *cand, const cand2_t *cand2, uint32_t id, const float *rho,
    int *bl, uint32_t *bin)
{
  if (cand2) {
    const cand2_t *e = &cand2[id];
    const int la = (int) (e->lpk & 0xff), lb = (int) (e->lpk >> 8);
    const float t0 = e->lik[0] * rho[la], t1 = e->lik[1] * rho[lb];
    const int g01 = t1 > t0;
    *bl = g01 ? lb : la;
    *bin = e->bin;
    return g01 ? t1 : t0;
  }
  const cand_t *e = &cand[id];
  const float t0 = e->lik[0] * rho[e->l[0]], t1 = e->lik[1] * rho[e->l[1]];
  const float t2 = e->lik[2] * rho[e->l[2]], t3 = e->lik[3] * rho[e->l[3]];
  const int g01 = t1 > t0, g23 = t3 > t2;
  const float b01 = g01 ? t1 : t0, b23 = g23 ? t3 : t2;
  const int l01 = e->l[g01], l23 = e->l[2 + g23];
  const int g = b23 > b01;
  *bl = g ? l23 : l01;
  *bin = e->bin;
  return g ? b23 : b01;
}

/* The posterior of classify.h from the MAP term: p(o)·best / (p(o)·best + (1 −
 * p(o))·B(h)), B from the background histogram. */
static inline float
posterior (float p_o, float bg_a, float bg_b, float h, float best)
{
  const float pt = p_o * best;
  const float bg = bg_a * h + bg_b;
  return pt / (pt + bg);
}

#if CS_HAVE_AVX512_PATH
/* Every candidate's result for this call where ρ is the uniform map's row
 * (classify_simd.h CS_LUT_*): a dense call's groups of uniform cells read it in
 * place of their table entries, slots and histogram bins. The MAP term and its
 * winner are fixed with the tables (lut_best, lut_lb); the posterior is this call's,
 * by the row loop's operations, so the same bits. */
static void
build_lut (cs_classifier *cls, const frame_ctx *fc)
{
  if (cls->avx512) {
    cs_lut_posteriors_avx512 (cls->lut_best, cls->lut_lb, cls->hist, cls->n_cand, fc->p_o,
        fc->bg_a, fc->bg_b, fc->thr, cls->lut);
    return;
  }
  for (long id = 0; id < cls->n_cand; id++) {
    const uint32_t lb = cls->lut_lb[id];
    const float post = posterior (fc->p_o, fc->bg_a, fc->bg_b, cls->hist[lb & 0x1ffff],
        cls->lut_best[id]);
    const uint32_t pq = (uint8_t) (int) (post * 255.0f + 0.5f);
    cls->lut[id] = lb | (post >= fc->thr ? CS_LUT_TARGET : 0u) | (255u - pq) << 24;
  }
}
#endif

/* Zeroes the counts ccnt (indexed by map cell) of the cells a row's columns
 * [x0, x0 + w) fall in; cell_row: the row's first cell. */
static inline void
clear_row_counts (const cs_classifier *cls, uint16_t *ccnt, int cell_row, int x0, int w)
{
  const int c0 = cls->xcell[x0], c1 = cls->xcell[x0 + w - 1];
  memset (ccnt + cell_row + c0, 0, (size_t) (c1 - c0 + 1) * sizeof (uint16_t));
}

/* The hot loop over one row, for one pixel layout and table size (inlined with
 * constant offsets and shifts). Phase 1 is branch-free: one table bit per pixel,
 * compacting the candidates' columns; phase 2 evaluates only those. */
static inline __attribute__ ((always_inline)) void
classify_row (cs_classifier *cls, frame_ctx *fc, const uint8_t *src, int bpp, int ro,
    int go, int bo, int bits, int y, int x0, int w, uint8_t *prob, uint8_t *mask,
    int8_t *light)
{
  const uint64_t *cb = cls->cand_bits;
  const int shift = 8 - bits, n = cls->n;
  const int cell_row = (y / cls->cfg.map_cell) * cls->cols;
  /* the row's candidate counts, indexed by map cell (cell_row + column) */
  uint16_t *const ccnt = cls->fc_cnt + (size_t) y * cls->cols - cell_row;
  uint16_t *xs = cls->row_x;
  uint32_t *ids = cls->row_idx;
  const uint8_t *p = src + (size_t) x0 * bpp;
  const cand_t *const cand = cls->cand;
  const cand2_t *const cand2 = cls->cand2;
  const float *const hist = cls->hist;
  const float p_o = fc->p_o, thr = fc->thr, bg_a = fc->bg_a, bg_b = fc->bg_b;
  int m = 0, x = 0, m_vec = 0;   /* ids[0, m_vec) already hold candidate numbers */
  long nt = 0;
  int64_t sx = 0, sxx = 0;     /* Σ x, Σ x² of the row's target pixels (row-relative) */
  int t_first = -1, t_last = -1; /* the fused kernel's first and last target column */
#if CS_HAVE_AVX2_PATH
  const row_ctx rc0 = { cand2 ? (const int *) cand2 : (const int *) cand, ids, xs,
    cls->rho, hist, cls->cell_votes, ccnt, cls->fc_bin + fc->n_cand, prob, mask, light,
    cell_row, n, 1, p_o, thr, bg_a, bg_b, x0,
    1.0f / (float) cls->cfg.map_cell, fc->use_lut ? cls->lut : NULL, cls->uni,
    fc->skip && fc->clean[y] };
#endif
#if CS_HAVE_AVX512_PATH
  if (fc->dense) {
    /* phases 1 and 2 in one pass; the tail [x, w) below */
    clear_row_counts (cls, ccnt, cell_row, x0, w);
    const row_pixels px = { p, w, bpp, ro, go, bo, bits, cls->cand_wr };
    row_found f;
    x = cs_classify_row_dense_avx512 (&px, &rc0, &f);
    p += (size_t) x * bpp;
    fc->n_cand += f.m;
    nt = f.nt;
    sx = f.sx;
    sxx = f.sxx;
    t_first = f.first;
    t_last = f.last;
  } else
#endif
#if CS_HAVE_AVX2_PATH
  if (cls->avx512 && !cls->p1_avx2) {
#if CS_HAVE_AVX512_PATH
    m = cs_classify_phase1_avx512 (p, w, bpp, ro, go, bo, bits, (const uint32_t *) cb,
        cls->cand_rank, cls->coarse, xs, ids, cls->row_col, &x);
#endif
    p += (size_t) x * bpp;
    m_vec = m;
  } else if (cls->avx2) {
    m = phase1_avx2 (p, w, bpp, ro, go, bo, bits, (const uint32_t *) cb,
        cls->cand_rank, cls->pack_lut, xs, ids, cls->row_col, &x);
    p += (size_t) x * bpp;
    m_vec = m;
  }
#endif
  for (; x < w; x++, p += bpp) {
    uint32_t idx = ((uint32_t) (p[ro] >> shift) << (2 * bits))
        | ((uint32_t) (p[go] >> shift) << bits) | (uint32_t) (p[bo] >> shift);
    xs[m] = (uint16_t) x;
    ids[m] = idx;
    m += (int) ((cb[idx >> 6] >> (idx & 63)) & 1);
  }
  if (m == 0 && nt == 0)
    return;
#if CS_HAVE_AVX512_PATH
  if (!fc->dense)
#endif
    clear_row_counts (cls, ccnt, cell_row, x0, w);
  for (int i = m_vec; i < m; i++) {
    cls->row_col[i] = ids[i];
    ids[i] = cand_id (cb, cls->cand_rank, ids[i]);
  }
  if (fc->n_cand + m > cls->fc_cap)
    fc->overflow = 1;
  /* everything the loop reads goes into locals: the byte stores below may alias
   * anything, and would otherwise force reloads of the classifier's fields */
  const int store_fc = !fc->overflow;
  const uint16_t *const xcell = cls->xcell + x0;
  const float *const rho_base = cls->rho;
  int32_t *const votes = cls->cell_votes;
  uint32_t *const fbin = cls->fc_bin + fc->n_cand;
  int i0 = 0;                  /* candidates done by the vector phase 2 */
#if CS_HAVE_AVX2_PATH
  if (cls->avx2 && m >= 8) {
    row_ctx rc = rc0;
    rc.fbin = fbin;
    rc.store_fc = store_fc;
#if CS_HAVE_AVX512_PATH
    if (cls->avx512)
      i0 = cs_classify_phase2_avx512 (&rc, m, &nt, &sx, &sxx);
    else
#endif
      i0 = phase2_avx2 (&rc, m, &nt, &sx, &sxx);
  }
#endif
  int vslot = -1, vrun = 0;    /* run-length of votes into one (cell, l) slot */
  for (int i = i0; i < m; i++) {
    /* candidate: MAP over its conditions with the map prior ρ (eq. 10–11) */
    const int xi = xs[i];
    const int c = cell_row + xcell[xi];
    int bl;
    uint32_t ebin;
    const float best = cand_best (cand, cand2, ids[i], rho_base + (size_t) c * n, &bl,
        &ebin);
    /* (1 − p(o))·B(h), from the background histogram (classify.h) */
    const float post = posterior (p_o, bg_a, bg_b, hist[ebin], best);
    const int is_t = post >= thr;
    const uint8_t pq = (uint8_t) (int) (post * 255.0f + 0.5f);
    if (store_fc) {
      ccnt[c]++;
      fbin[i] = ebin | ((uint32_t) (255 - pq) << 24);  /* bin < 2^17 */
    }
    const int slot = c * n + bl;
    if (slot != vslot) {
      if (vslot >= 0)
        votes[vslot] += vrun;
      vslot = slot;
      vrun = 0;
    }
    vrun += is_t;
    nt += is_t;
    sx += xi & -is_t;
    sxx += (int64_t) (xi & -is_t) * xi;
    if (prob)
      prob[xi] = pq;
    if (mask)
      mask[xi] = (uint8_t) (is_t ? 255 : 0);
    if (light)
      light[xi] = (int8_t) (is_t ? bl : -1);
  }
  if (vslot >= 0)
    votes[vslot] += vrun;
  if (fc->collect) {
    /* first occurrences of this call's colours, for the next call's prefetch */
    uint64_t *const seen = cls->seen;
    const uint32_t *const cols = cls->row_col;
    int np = cls->n_pf;
    for (int i = 0; i < m && np < PF_MAX; i += PF_STEP) {
      const uint32_t id = ids[i];
      const uint64_t bit = (uint64_t) 1 << (id & 63);
      if (!(seen[id >> 6] & bit)) {
        seen[id >> 6] |= bit;
        pf_entry *q = &cls->pf[np++];
        q->colour = cols[i];
        q->id = id;
        q->bin = cand2 ? cand2[id].bin : cand[id].bin;
      }
    }
    cls->n_pf = np;
  }
  fc->n_cand += m;
  fc->n_target += nt;
  if (nt) {
    /* the row's first and last target pixel: the fused kernel's (it runs only with
     * a mask), then the tail's candidates (any candidate's without a mask) */
    int xa = t_first, xb = t_last;
    if (m > 0) {
      int ia = 0, ib = m - 1;
      if (mask) {
        while (ia < m && !mask[xs[ia]])
          ia++;
        while (ib >= 0 && !mask[xs[ib]])
          ib--;
      }
      if (ia < m && (xa < 0 || xs[ia] < xa))
        xa = xs[ia];
      if (ib >= 0 && xs[ib] > xb)
        xb = xs[ib];
    }
    cls->tspan[y] = (cs_span) { x0 + xa, x0 + xb + 1 };
    if (x0 + xa < fc->tx0)
      fc->tx0 = x0 + xa;
    if (x0 + xb > fc->tx1)
      fc->tx1 = x0 + xb;
    if (y < fc->ty0)
      fc->ty0 = y;
    fc->ty1 = y;
    /* to frame coordinates: x = x0 + xr */
    const double n_t = (double) nt, fx = (double) sx + n_t * x0;
    fc->sx += fx;
    fc->sxx += (double) sxx + 2.0 * x0 * (double) sx + n_t * x0 * (double) x0;
    fc->sy += n_t * y;
    fc->syy += n_t * y * (double) y;
    fc->sxy += fx * y;
  }
}

/* Pixels of cell k inside roi. */
static long
cell_area (const cs_classifier *cls, int k, cs_rect roi)
{
  int cell = cls->cfg.map_cell;
  int x0 = (k % cls->cols) * cell, y0 = (k / cls->cols) * cell;
  int x1 = x0 + cell, y1 = y0 + cell;
  if (x0 < roi.x) x0 = roi.x;
  if (y0 < roi.y) y0 = roi.y;
  if (x1 > roi.x + roi.width) x1 = roi.x + roi.width;
  if (y1 > roi.y + roi.height) y1 = roi.y + roi.height;
  return (x1 > x0 && y1 > y0) ? (long) (x1 - x0) * (y1 - y0) : 0;
}

static long
cell_total (const cs_classifier *cls, int k)
{
  const int32_t *v = cls->cell_votes + (size_t) k * cls->n;
  long s = 0;
  for (int l = 0; l < cls->n; l++)
    s += v[l];
  return s;
}

/* The cells a call works on: those the roi touches, dilated by one cell (clipped
 * to the map), inclusive bounds. Only their votes are cleared and counted, so the
 * map work of a call is proportional to the roi, not to the frame. Cells outside
 * have no vote this frame and lie farther than one cell from any that has. */
typedef struct {
  int r0, r1, c0, c1;
} cell_range;

static cell_range
roi_cells (const cs_classifier *cls, cs_rect roi)
{
  const int cell = cls->cfg.map_cell;
  cell_range g = { roi.y / cell - 1, (roi.y + roi.height - 1) / cell + 1,
    roi.x / cell - 1, (roi.x + roi.width - 1) / cell + 1 };
  if (g.r0 < 0) g.r0 = 0;
  if (g.c0 < 0) g.c0 = 0;
  if (g.r1 > cls->rows - 1) g.r1 = cls->rows - 1;
  if (g.c1 > cls->cols - 1) g.c1 = cls->cols - 1;
  return g;
}

static void
clear_zone (cs_classifier *cls, cs_rect roi)
{
  const cell_range g = roi_cells (cls, roi);
  for (int r = g.r0; r <= g.r1; r++)
    memset (cls->zone + (size_t) r * cls->cols + g.c0, 0, (size_t) (g.c1 - g.c0 + 1));
}

/* The target zone, at cell resolution: seeded at the densest 3×3 block of target
 * votes, grown over 8-connected "strong" cells (target fraction ≥ half the largest
 * cell fraction, so a compact target is followed while speckled false detections
 * next to it are not), then dilated by one cell to cover the target's rim.
 * Marks cls->zone (valid inside roi_cells) and returns the number of roi pixels
 * inside it, *votes the target pixels inside it. Works on roi_cells only: every
 * cell outside has no votes and no roi pixel, so the result is the one a scan of the
 * whole map would give. */
static long
find_zone (cs_classifier *cls, cs_rect roi, long *votes)
{
  *votes = 0;
  const int cols = cls->cols;
  const cell_range g = roi_cells (cls, roi);
  clear_zone (cls, roi);
  /* per-cell target fraction, in the rho scratch (recomputed every frame). Known
   * defect: the growth (cs_classifier_grow) reads the ρ rows of the last call after
   * it, and these writes clobber the rows of the first cells (the frame's top cell
   * rows), so a target grows there from wrong ρ; a scratch of its own changes the
   * detection figures (docs/detection-experiments.md, "ρ clobbered"). */
  float *frac = cls->rho;
  int32_t *const tot = cls->cell_tot;  /* each cell's votes, summed once */
  float fmax = 0;
  for (int r = g.r0; r <= g.r1; r++)
    for (int c = g.c0; c <= g.c1; c++) {
      const int k = r * cols + c;
      const long a = cell_area (cls, k, roi), v = cell_total (cls, k);
      tot[k] = (int32_t) v;
      frac[k] = a > 0 ? (float) v / (float) a : 0.0f;
      if (frac[k] > fmax)
        fmax = frac[k];
    }
  if (fmax <= 0)
    return 0;
  long best = 0;
  int bc = -1;
  for (int r = g.r0; r <= g.r1; r++)
    for (int c = g.c0; c <= g.c1; c++) {
      long s = 0;
      for (int rr = r - 1; rr <= r + 1; rr++)
        for (int cc = c - 1; cc <= c + 1; cc++)
          if (rr >= g.r0 && rr <= g.r1 && cc >= g.c0 && cc <= g.c1)
            s += tot[rr * cols + cc];
      if (s > best) {
        best = s;
        bc = r * cols + c;
      }
    }
  if (bc < 0)
    return 0;
  float strong = 0.5f * fmax;
  int sp = 0;
  /* seed: the voted cells of the densest block */
  for (int rr = bc / cols - 1; rr <= bc / cols + 1; rr++)
    for (int cc = bc % cols - 1; cc <= bc % cols + 1; cc++) {
      if (rr < g.r0 || rr > g.r1 || cc < g.c0 || cc > g.c1)
        continue;
      int k = rr * cols + cc;
      if (frac[k] > 0) {
        cls->zone[k] = 2;
        if (frac[k] >= strong)
          cls->stack[sp++] = k;
      }
    }
  while (sp > 0) {
    int k = cls->stack[--sp], r = k / cols, c = k % cols;
    for (int rr = r - 1; rr <= r + 1; rr++)
      for (int cc = c - 1; cc <= c + 1; cc++) {
        if (rr < g.r0 || rr > g.r1 || cc < g.c0 || cc > g.c1)
          continue;
        int q = rr * cols + cc;
        if (!cls->zone[q] && frac[q] >= strong) {
          cls->zone[q] = 2;
          cls->stack[sp++] = q;
        }
      }
  }
  /* dilate by one cell (value 1); cells marked 2 hold votes, so they are roi cells
   * and their neighbours lie inside g */
  for (int r = g.r0; r <= g.r1; r++)
    for (int c = g.c0; c <= g.c1; c++) {
      if (cls->zone[r * cols + c] != 2)
        continue;
      for (int rr = r - 1; rr <= r + 1; rr++)
        for (int cc = c - 1; cc <= c + 1; cc++)
          if (rr >= g.r0 && rr <= g.r1 && cc >= g.c0 && cc <= g.c1
              && !cls->zone[rr * cols + cc])
            cls->zone[rr * cols + cc] = 1;
    }
  long inside = 0;
  for (int r = g.r0; r <= g.r1; r++)
    for (int c = g.c0; c <= g.c1; c++)
      if (cls->zone[r * cols + c]) {
        inside += cell_area (cls, r * cols + c, roi);
        *votes += tot[r * cols + c];
      }
  return inside;
}

/* The frame histogram F of the background update, in 1/255 of a pixel. teach_range
 * adds candidates [a, b) of fc_bin, each with weight w = 255 − 255·posterior,
 * except a bin of the model's core or a weight ≤ det8 (0 then); teach_end lists
 * the bins it made non-zero (touched, nt of them) and sums 255 − what was added
 * (lost255). Sums of integers: the result does not depend on the order of the adds.
 *
 * Two ways to list the bins, the same result: testing each add (cheap for few
 * candidates), or, with scan, adding without a test and then scanning the bins the
 * candidate colours fall in (slots 0 .. n_cand_bins − 1): there the core's bins are
 * emptied, and lost255 is 255 per candidate less the mass left. For a frame with many
 * candidates the scan is cheaper: a test on every add costs about as much as the add
 * itself. */
typedef struct {
  uint64_t *fh;
  uint32_t *touched;
  const uint64_t *core;
  int det8;
  bool scan;
  long nt, n;                   /* n: candidates added (scan) */
  uint64_t lost255;
} teach_acc;

static void
teach_range (teach_acc *t, const uint32_t *fbin, long a, long b)
{
  uint64_t *const fh = t->fh;
  const int det8 = t->det8;
  if (t->scan && det8 < 0) {
    /* every weight teaches: F[bin] += w, nothing else per candidate */
    for (long i = a; i < b; i++)
      fh[fbin[i] & 0xffffff] += fbin[i] >> 24;
    t->n += b - a;
  } else if (t->scan) {
    for (long i = a; i < b; i++) {
      const uint32_t w = fbin[i] >> 24;
      fh[fbin[i] & 0xffffff] += w & -(uint32_t) ((int) w > det8);
    }
    t->n += b - a;
  } else {
    long nt = t->nt;
    uint64_t lost = 0;
    for (long i = a; i < b; i++) {
      const uint32_t w = fbin[i] >> 24, bin = fbin[i] & 0xffffff;
      const uint32_t add = (core_has (t->core, bin) || (int) w <= det8) ? 0 : w;
      if (fh[bin] == 0 && add > 0)
        t->touched[nt++] = bin; /* fh[bin] > 0 from here on: listed once */
      fh[bin] += add;
      lost += 255 - add;
    }
    t->nt = nt;
    t->lost255 += lost;
  }
}

static void
teach_end (teach_acc *t, long n_cand_bins)
{
  if (!t->scan)
    return;
  uint64_t *const fh = t->fh;
  long nt = t->nt;
  uint64_t kept = 0;
  for (long i = 0; i < n_cand_bins; i++) {
    const uint32_t bin = (uint32_t) i;
    if (!fh[bin])
      continue;
    if (core_has (t->core, bin)) {
      fh[bin] = 0;               /* the core never teaches: its mass is lost */
    } else {
      kept += fh[bin];
      t->touched[nt++] = bin;
    }
  }
  t->nt = nt;
  t->lost255 += 255 * (uint64_t) t->n - kept;
}

/* Running background histogram, H ← (1−λ)H + λ·F/|F|, from the pixels of the window
 * OUTSIDE the target zone (so the target never teaches the background, and false
 * detections away from it do while the zone is clearly the target: see "Stability"
 * in classify.h). λ ≥ 1/(frames+1) so the first frames are not diluted
 * by the empty start. A frame with no target pixel only decays H: with nothing
 * found, an undetected target could be what fills the window, and learning it as
 * background would lock it out. */
static void
update_background (cs_classifier *cls, const frame_ctx *fc, cs_rect roi)
{
  double lam = cls->cfg.bg_rate;
  if (lam < 1.0 / (cls->frames + 1))
    lam = 1.0 / (cls->frames + 1);
  cls->frames++;
  if (fc->n_target == 0 || fc->overflow) {
    /* H ← (1 − bg_rate)·H, on the scale alone */
    cls->hist_scale *= 1.0 - cls->cfg.bg_rate;
    if (cls->hist_scale < HIST_SCALE_MIN)
      hist_fold_scale (cls);
    return;
  }
  /* The zone never teaches. Outside it, a pixel teaches with weight 1 − posterior,
   * except a detected one (posterior ≥ threshold) in a frame whose zone may not be
   * the target (classify.h "Stability"): a plausible frame whose zone holds less
   * than ZONE_DOMINANT of its target pixels. A "target" covering more than
   * max_target_fraction of the window is implausible (a broad model, or a
   * target-coloured scene before any background was learned): then every pixel
   * outside the zone teaches, detected or not, as if the zone were dominant. */
  const double area = (double) roi.width * roi.height;
  const bool plausible = (double) fc->n_target <= cls->cfg.max_target_fraction * area;
  long zone_votes;
  const long inside = find_zone (cls, roi, &zone_votes);
  const bool dominant = (double) zone_votes >= ZONE_DOMINANT * (double) fc->n_target;
  /* a detected pixel's stored weight 1 − posterior is at most 1 − threshold (to the
   * posterior's 1/255): weights w/255 ≤ det_w are those with w ≤ det8 */
  const float det_w = plausible && !dominant ? 1.0f - (float) cls->cfg.threshold : -1.0f;
  int det8 = -1;
  while (det8 < 255 && (float) (det8 + 1) * (1.0f / 255.0f) <= det_w)
    det8++;
  /* outside the zone each other pixel teaches with weight w/255 = 1 − posterior: the
   * mass of the scene teaches fully. Masses are counted in 1/255 of a pixel, in
   * integers, so the sums do not depend on the order of the pixels (and carry no
   * chain of rounded additions). */
  /* the scan pays from a few candidates per bin it reads */
  const bool scan = cls->teach_mode != 0 ? cls->teach_mode > 0
      : fc->n_cand >= TEACH_SCAN_RATIO * cls->n_cand_bins;
  teach_acc t = { cls->frame_hist, cls->touched, cls->core_bin, det8, scan, 0, 0, 0 };
  const uint32_t *const fbin = cls->fc_bin;
  const int cols = cls->cols, map_cell = cls->cfg.map_cell;
  const int cx0 = roi.x / map_cell, cx1 = (roi.x + roi.width - 1) / map_cell;
  /* The candidates in raster order, cut into cells by the rows' counts: [k0, k) is
   * the stretch since the last zone cell, taught in one loop when the next zone cell
   * (or the end) is reached. A loop per cell would mispredict its exit at each. */
  long k0 = 0, k = 0;
  for (int y = roi.y; y < roi.y + roi.height; y++) {
    if (!cls->fc_rown[y])
      continue;                 /* its counts were not written */
    const uint16_t *const cn = cls->fc_cnt + (size_t) y * cols;
    const uint8_t *const zr = cls->zone + (size_t) (y / map_cell) * cols;
    for (int c = cx0; c <= cx1; c++) {
      if (zr[c]) {
        teach_range (&t, fbin, k0, k);
        k0 = k + cn[c];          /* the zone cell's candidates never teach */
      }
      k += cn[c];
    }
  }
  teach_range (&t, fbin, k0, k);
  teach_end (&t, cls->n_cand_bins);
  uint64_t *const fh = cls->frame_hist;
  const uint32_t *const touched = cls->touched;
  const long nt = t.nt;
  const double ftot = area - (double) inside - (double) t.lost255 / 255.0;
  if (ftot >= 1) {
    /* H ← (1−λ)·H + λ·F/|F|: the scale takes the (1−λ), the touched bins the rest */
    double s = cls->hist_scale * (1.0 - lam);
    if (1.0 - lam <= 0.0) {
      hist_clear (cls);          /* λ = 1 (first frame): nothing of H is kept */
      s = 1.0;
    } else if (s < HIST_SCALE_MIN) {
      hist_fold_scale (cls);
      s = 1.0 - lam;
    }
    const float bsc = (float) (lam / ftot / s / 255.0);
    for (long i = 0; i < nt; i++) {
      uint32_t b = touched[i];
      cls->hist[b] += bsc * (float) fh[b];
      if (!cls->live_mark[b]) {
        cls->live_mark[b] = 1;
        cls->live[cls->n_live++] = b;
      }
    }
    cls->hist_scale = s;
  }
  for (long i = 0; i < nt; i++)
    fh[touched[i]] = 0;
}

/* A window's rows are not contiguous (each starts on another page), so the hardware
 * prefetcher does not run ahead into the next one: fetch the row PF_AHEAD below
 * (image and outputs) while this one is classified. Full-width rows stream. */
#define PF_AHEAD 2

static inline void
prefetch_span (const void *p, size_t n, int write)
{
  const char *c = (const char *) p;
  for (size_t i = 0; i < n; i += 64) {
    if (write)
      __builtin_prefetch (c + i, 1, 3);
    else
      __builtin_prefetch (c + i, 0, 3);
  }
  if (write)
    __builtin_prefetch (c + n - 1, 1, 3);
  else
    __builtin_prefetch (c + n - 1, 0, 3);
}

#define ROW_PREFETCH(BPP, y)                                                   \
  if (pf && (y) + PF_AHEAD < roi.y + roi.height) {                             \
    const int yp = (y) + PF_AHEAD;                                             \
    size_t op = (size_t) yp * out_stride + roi.x;                              \
    prefetch_span (img->data + (size_t) yp * img->stride + (size_t) roi.x * BPP, \
        (size_t) roi.width * BPP, 0);                                          \
    if (prob) prefetch_span (prob + op, (size_t) roi.width, 1);                \
    if (mask) prefetch_span (mask + op, (size_t) roi.width, 1);                \
    if (light) prefetch_span (light + op, (size_t) roi.width, 1);              \
  }

#define ROW_LOOP(BPP, RO, GO, BO, BITS)                                        \
  for (int y = roi.y; y < roi.y + roi.height; y++) {                           \
    size_t o = (size_t) y * out_stride + roi.x;                                \
    ROW_PREFETCH (BPP, y)                                                      \
    /* the fused kernel writes its groups of 16 whole: clear only the tail */  \
    const size_t o0 = fc.dense ? (size_t) (roi.width & ~15) : 0;               \
    const size_t nw = (size_t) roi.width - o0;                                 \
    /* a row the last call left cleared needs no clearing (retain_outputs) */  \
    if (!(fc.skip && fc.clean[y])) {                                           \
      if (prob) memset (prob + o + o0, 0, nw);                                 \
      if (mask) memset (mask + o + o0, 0, nw);                                 \
      if (light) memset (light + o + o0, 0xff, nw);                            \
    }                                                                          \
    const long n_before = fc.n_cand;                                           \
    cls->tspan[y] = (cs_span) { 0, 0 };     /* classify_row sets a target's */ \
    classify_row (cls, &fc, img->data + (size_t) y * img->stride, BPP, RO, GO, \
        BO, BITS, y, roi.x, roi.width, prob ? prob + o : NULL,                 \
        mask ? mask + o : NULL, light ? light + o : NULL);                     \
    cls->fc_rown[y] = (uint16_t) (fc.n_cand - n_before);                       \
    if (fc.clean)                                                              \
      fc.clean[y] = fc.n_cand == n_before; /* no candidate: all cleared */     \
  }

/* The row loop of one pixel layout and table size, as a function of its own (the
 * offsets and shifts constant inside): a call runs one of them, and its code can be
 * prefetched (see prefetch_code). BITS 0 = the table's own (cls->bits). */
typedef void (*rows_fn) (cs_classifier *cls, frame_ctx *fcp, const cs_image *img,
    cs_rect roi, uint8_t *prob, uint8_t *mask, int8_t *light, int out_stride, int pf);

#define ROWS_FN(NAME, BPP, RO, GO, BO, BITS)                                   \
  static void                                                                  \
  NAME (cs_classifier *cls, frame_ctx *fcp, const cs_image *img, cs_rect roi,  \
      uint8_t *prob, uint8_t *mask, int8_t *light, int out_stride, int pf)     \
  {                                                                            \
    frame_ctx fc = *fcp;                                                       \
    const int bits = (BITS) ? (BITS) : cls->bits;                              \
    ROW_LOOP (BPP, RO, GO, BO, bits);                                          \
    *fcp = fc;                                                                 \
  }

#define ROWS_FNS(SUF, BITS)                                                    \
  ROWS_FN (rows_rgb##SUF, 3, 0, 1, 2, BITS)                                    \
  ROWS_FN (rows_bgr##SUF, 3, 2, 1, 0, BITS)                                    \
  ROWS_FN (rows_rgbx##SUF, 4, 0, 1, 2, BITS)                                   \
  ROWS_FN (rows_bgrx##SUF, 4, 2, 1, 0, BITS)                                   \
  ROWS_FN (rows_xrgb##SUF, 4, 1, 2, 3, BITS)                                   \
  ROWS_FN (rows_xbgr##SUF, 4, 3, 2, 1, BITS)
ROWS_FNS (6, 6)
ROWS_FNS (_n, 0)

static rows_fn
pick_rows (cs_pixfmt f, int bits)
{
  static const rows_fn six[] = { rows_rgb6, rows_bgr6, rows_rgbx6, rows_bgrx6,
    rows_xrgb6, rows_xbgr6 };
  static const rows_fn any[] = { rows_rgb_n, rows_bgr_n, rows_rgbx_n, rows_bgrx_n,
    rows_xrgb_n, rows_xbgr_n };
  int k;
  switch (f) {
    case CS_PIX_RGB: k = 0; break;
    case CS_PIX_BGR: k = 1; break;
    case CS_PIX_RGBX: case CS_PIX_RGBA: k = 2; break;
    case CS_PIX_BGRX: case CS_PIX_BGRA: k = 3; break;
    case CS_PIX_XRGB: k = 4; break;
    case CS_PIX_XBGR: k = 5; break;
    default: return NULL;
  }
  return bits == 6 ? six[k] : any[k];
}

/* Code prefetch. A small window's call is short (~0.1 ms) and, after the rest of a
 * pipeline ran, its code is no longer cached: instruction fetch misses one line at a
 * time (the front end cannot run ahead of a miss), ~200 lines of them. The data
 * prefetches below bring the hot functions' lines into L2 at the start, all at once
 * (in-process A/B on the bench scene: the cold window 5–13 % faster, the full frame
 * unchanged). The lengths are upper bounds of the functions' sizes at -O2 on x86-64
 * (a longer span only fetches neighbouring code); full-frame calls do not need it
 * (their loops run long). */
static void
prefetch_code (const void *fn, size_t len)
{
  for (size_t i = 0; i < len; i += 64)
    __builtin_prefetch ((const char *) fn + i, 0, 2);
}

/* Phase 1 kernel choice on AVX-512 CPUs. Both kernels find the same candidates (bit
 * for bit: colour/classify-ref); which is faster depends on the CPU and the scene:
 * the AVX-512 one skips groups of 16 pixels in empty RGB cubes (sparse scenes), the
 * AVX2 one is faster where its 8-wide gathers are cheaper (clutter on an AMD EPYC:
 * README, "The elements at the speed of the library"). So each kernel's rows time
 * per pixel over whole-width calls is kept (EMA, 1/4 a call) and the faster one
 * runs; both are measured on the first two such calls, and every P1_PROBE-th runs
 * the slower one so its figure follows the scene. A window (narrower than the
 * frame: latency-bound, its cost per pixel not comparable with a whole frame's)
 * always takes the AVX-512 kernel and is not timed. */
#define P1_PROBE 16

static void
choose_phase1 (cs_classifier *cls, bool window)
{
  cls->p1_avx2 = false;
  if (!cls->avx512 || window)
    return;
  const uint64_t k = cls->p1_frames;
  bool avx2;
  if (cls->p1_ns[0] <= 0 || cls->p1_ns[1] <= 0)
    avx2 = cls->p1_ns[0] > 0;            /* measure each once: AVX-512, then AVX2 */
  else {
    avx2 = cls->p1_ns[1] < cls->p1_ns[0];
    if (k % P1_PROBE == P1_PROBE - 1)
      avx2 = !avx2;                      /* the other one, to keep its figure fresh */
  }
  cls->p1_avx2 = avx2;
}

/* ρ_l = π_l / max π of one cell (eq. 11), π_l = p(q_e|l)·p(l|cell), from its map
 * entries m. */
static void
rho_row (const cs_classifier *cls, const float *m, float *r)
{
  const int n = cls->n;
  float mx = 0;
  for (int l = 0; l < n; l++) {
    r[l] = (float) (cls->weight[l] * m[l]);
    if (r[l] > mx)
      mx = r[l];
  }
  for (int l = 0; l < n; l++)
    r[l] = mx > 0 ? r[l] / mx : 1.0f;
}

/* The fused kernel (classify_simd.h cs_classify_row_dense_avx512) runs a call whose
 * previous call found at least DENSE_SHARE candidates per pixel, and the call builds
 * the lut when it expects at least LUT_MIN candidate pixels per table entry. Both
 * change the cost alone, never a result (colour/classify-ref). */
#define DENSE_SHARE (1.0 / 32)
#define LUT_MIN 2.0

cs_status
cs_classifier_run (cs_classifier *cls, const cs_image *img, cs_rect roi,
    uint8_t *prob, uint8_t *mask, int8_t *light, int out_stride,
    cs_classify_stats *stats)
{
  if (!cls || cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  if ((prob || mask || light) && out_stride < img->width)
    return CS_ERR_ARG;
  if (img->width > 65535)
    return CS_ERR_UNSUPPORTED;   /* row scratch holds 16-bit columns */
  if (roi.width <= 0 || roi.height <= 0)
    return CS_ERR_ARG;
  roi = cs_rect_clip (roi, img->width, img->height);
  if (roi.width <= 0 || roi.height <= 0)
    return CS_ERR_ARG;
  if (img->width != cls->width || img->height != cls->height) {
    cs_status st = alloc_map (cls, img->width, img->height);
    if (st != CS_OK)
      return st;
    cs_classifier_reset (cls);
  }
  const int n = cls->n;
  const cell_range g = roi_cells (cls, roi);
  const long npix = (long) roi.width * roi.height;
  const double f = cls->cfg.p_o_floor;

  /* p(o): the target pixels found in the previous frame over the pixels of THIS
   * frame's window (paper 2.2.2), so a window that shrinks around the target or
   * grows back to the full frame does not carry a stale fraction; floored. */
  if (cls->prev_target >= 0) {
    double frac = (double) cls->prev_target / (double) npix;
    cls->p_o = frac < f ? f : frac > 1 - f ? 1 - f : frac;
  }

  /* per-cell condition prior relative to its best: ρ_l = π_l / max π (eq. 11), in
   * the cells of the roi (only they are read); their votes start at 0. The uniform
   * map's row, and which cells have it (the lut's cells) */
  float urow[CS_MODEL_MAX_CONDITIONS], umap[CS_MODEL_MAX_CONDITIONS];
  for (int l = 0; l < n; l++)
    umap[l] = 1.0f / n;            /* map_uniform's value */
  rho_row (cls, umap, urow);
  for (int row = g.r0; row <= g.r1; row++) {
    for (int c = row * cls->cols + g.c0; c <= row * cls->cols + g.c1; c++) {
      map_cell_update (cls, c);
      float *r = cls->rho + (size_t) c * n;
      rho_row (cls, cls->map + (size_t) c * n, r);
      cls->uni[c] = memcmp (r, urow, (size_t) n * sizeof (float)) == 0;
    }
    memset (cls->cell_votes + ((size_t) row * cls->cols + g.c0) * n, 0,
        (size_t) (g.c1 - g.c0 + 1) * n * sizeof (int32_t));
  }
  frame_ctx fc = { (float) cls->p_o, (float) cls->cfg.threshold,
    (float) ((1.0 - cls->p_o) * cls->hist_scale * cls->inv_binvol),
    (float) ((1.0 - cls->p_o) * floor_now (cls)), 0, 0, 0, 0 };
  fc.tx0 = fc.ty0 = INT_MAX;
  if (cls->cfg.retain_outputs) {
    /* the flags describe the last call's planes and columns: other planes, or other
     * columns, are cleared whole (and recorded) */
    fc.skip = prob == cls->out_prob && mask == cls->out_mask
        && (const void *) light == cls->out_light && out_stride == cls->out_stride
        && roi.x == cls->out_x0 && roi.width == cls->out_w;
    if (!fc.skip)
      memset (cls->row_clean, 0, (size_t) cls->height);
    cls->out_prob = prob;
    cls->out_mask = mask;
    cls->out_light = light;
    cls->out_stride = out_stride;
    cls->out_x0 = roi.x;
    cls->out_w = roi.width;
    fc.clean = cls->row_clean;
  }
  fc.tx1 = fc.ty1 = -1;
  /* frame-to-frame prefetch (PF_MAX): the last small call's colours, all at once */
  for (int k = 0; k < cls->n_pf; k++) {
    const pf_entry *q = &cls->pf[k];
    __builtin_prefetch (&cls->cand_bits[q->colour >> 6]);
    __builtin_prefetch (&cls->cand_rank[q->colour >> 5]);
    __builtin_prefetch (cls->cand2 ? (const void *) &cls->cand2[q->id]
        : (const void *) &cls->cand[q->id]);
    __builtin_prefetch (&cls->hist[q->bin]);
    cls->seen[q->id >> 6] &= ~((uint64_t) 1 << (q->id & 63));  /* the list empties */
  }
  cls->n_pf = 0;
  /* a window of at most a quarter of the frame lists its colours for the next call */
  fc.collect = 4 * npix <= (long) img->width * img->height;
  /* make room for every pixel of the roi as a candidate (grown once, kept) */
  long need = (long) roi.width * roi.height;
  if (need > cls->fc_cap) {
    uint32_t *nb = realloc (cls->fc_bin, ((size_t) need + 16) * sizeof (uint32_t));
    if (nb) {
      cls->fc_bin = nb;
      cls->fc_cap = need;
    }
  }
#if CS_HAVE_AVX512_PATH
  fc.dense = cls->dense_mode >= 0 && cls->avx512 && mask && !fc.collect
      && cls->fc_cap >= need && (cls->dense_mode > 0 || cls->cand_share >= DENSE_SHARE);
  fc.use_lut = fc.dense && (cls->dense_mode > 0
      || cls->cand_share * (double) npix >= LUT_MIN * (double) cls->n_cand);
  if (fc.use_lut)
    build_lut (cls, &fc);
#endif
  const int pf = roi.width < img->width;
  const rows_fn rows = pick_rows (img->format, cls->bits);
  if (!rows)
    return CS_ERR_ARG;
  if (pf) {
    prefetch_code ((const void *) rows, 4160);
#if CS_HAVE_AVX2_PATH
    if (cls->avx2) {
#if CS_HAVE_AVX512_PATH
      if (cls->avx512) {
        prefetch_code ((const void *) cs_classify_phase1_avx512, 640);
        prefetch_code ((const void *) cs_classify_phase2_avx512, 3712);
      } else
#endif
      {
        prefetch_code ((const void *) phase1_avx2, 704);
        prefetch_code ((const void *) phase2_avx2, 3712);
      }
    }
#endif
    prefetch_code ((const void *) update_background, 1088);
    prefetch_code ((const void *) find_zone, 2368);
    prefetch_code ((const void *) cs_classifier_run, 3584);
  }
  choose_phase1 (cls, pf);
  struct timespec t0, t1;
  const bool timed = cls->avx512 && !pf && !fc.dense;  /* phase 1 kernels' figures */
  if (timed)
    clock_gettime (CLOCK_MONOTONIC, &t0);
  rows (cls, &fc, img, roi, prob, mask, light, out_stride, pf);
  if (timed) {
    clock_gettime (CLOCK_MONOTONIC, &t1);
    const double ns = ((double) (t1.tv_sec - t0.tv_sec) * 1e9
        + (double) (t1.tv_nsec - t0.tv_nsec)) / (double) npix;
    double *e = &cls->p1_ns[cls->p1_avx2 ? 1 : 0];
    *e = *e > 0 ? *e + 0.25 * (ns - *e) : ns;
    cls->p1_frames++;
  }

  cls->cand_share = (double) fc.n_cand / (double) npix;
  update_background (cls, &fc, roi);

  /* illumination map: voting in cells with target pixels, then decay (sec. 2.2.2);
   * the roi's cells are current (updated above), the decay is one more step of the
   * clock for every cell (map_cell_now) */
  long votes[CS_MODEL_MAX_CONDITIONS] = { 0 };
  float eta = (float) cls->cfg.map_rate;
  for (int row = g.r0; row <= g.r1; row++)
    for (int c = row * cls->cols + g.c0; c <= row * cls->cols + g.c1; c++) {
      float *m = cls->map + (size_t) c * n;
      const int32_t *v = cls->cell_votes + (size_t) c * n;
      long V = 0;
      for (int l = 0; l < n; l++) {
        V += v[l];
        votes[l] += v[l];
      }
      if (V > 0)
        for (int l = 0; l < n; l++)
          m[l] = (1 - eta) * m[l] + eta * (float) v[l] / (float) V;
    }
  if (cls->cfg.map_decay > 0)
    cls->map_clock++;

  /* target prior for the next frame (for a window of this size; the next call
   * rescales it to its own window), with its floor (never stuck at 0) */
  double frac = (double) fc.n_target / (double) npix;
  double used = cls->p_o;
  cls->ran = true;
  cls->run_p_o = used;
  cls->run_roi = roi;
  cls->p_o = frac < f ? f : frac > 1 - f ? 1 - f : frac;
  cls->prev_target = fc.n_target;

  if (stats) {
    memset (stats, 0, sizeof *stats);
    stats->p_o = used;
    stats->p_o_next = cls->p_o;
    stats->n_pixels = npix;
    stats->n_candidates = fc.n_cand;
    stats->n_target = fc.n_target;
    stats->n_conditions = n;
    stats->best_condition = -1;
    long bv = 0;
    for (int l = 0; l < n; l++) {
      stats->votes[l] = votes[l];
      if (votes[l] > bv) {
        bv = votes[l];
        stats->best_condition = l;
      }
    }
    stats->roi = roi;
    if (fc.n_target > 0)
      stats->target_bbox = (cs_rect) { fc.tx0, fc.ty0, fc.tx1 - fc.tx0 + 1,
        fc.ty1 - fc.ty0 + 1 };
    stats->target_cx = stats->target_cy = NAN;
    stats->target_var_x = stats->target_var_y = stats->target_cov_xy = NAN;
    if (fc.n_target > 0) {
      const double nt = (double) fc.n_target;
      const double cx = fc.sx / nt, cy = fc.sy / nt;
      stats->target_cx = cx;
      stats->target_cy = cy;
      stats->target_var_x = fmax (fc.sxx / nt - cx * cx, 0.0);
      stats->target_var_y = fmax (fc.syy / nt - cy * cy, 0.0);
      stats->target_cov_xy = fc.sxy / nt - cx * cy;
    }
  }
  return CS_OK;
}

/* ---- growth (classify.h "Growth") ------------------------------------------------- */

/* The weak posterior of the colour (r, g, b) at (x, y), frame coordinates inside the
 * last call's roi: the weak table's likelihoods, this classifier's ρ, histogram and
 * p(o) (classify_row's formula; bg_a, bg_b as there). −1 when the colour is no weak
 * candidate. */
static float
weak_post (const cs_classifier *cls, float bg_a, float bg_b, const uint8_t *px,
    const cs_pixlayout *lay, int x, int y)
{
  const cs_classifier *w = cls->weak;
  const int bits = w->bits, shift = w->shift;
  const uint32_t idx = ((uint32_t) (px[lay->r] >> shift) << (2 * bits))
      | ((uint32_t) (px[lay->g] >> shift) << bits) | (uint32_t) (px[lay->b] >> shift);
  if (!((w->cand_bits[idx >> 6] >> (idx & 63)) & 1))
    return -1.0f;
  const uint32_t id = cand_id (w->cand_bits, w->cand_rank, idx);
  const int c = (y / cls->cfg.map_cell) * cls->cols + x / cls->cfg.map_cell;
  const float *rho = cls->rho + (size_t) c * cls->n;
  float best = 0.0f;
  uint32_t bin;
  if (w->cand2) {
    const cand2_t *e = &w->cand2[id];
    const float t0 = e->lik[0] * rho[e->lpk & 0xff], t1 = e->lik[1] * rho[e->lpk >> 8];
    best = t1 > t0 ? t1 : t0;
    bin = e->bin;
  } else {
    const cand_t *e = &w->cand[id];
    for (int k = 0; k < TOP_K; k++) {
      const float t = e->lik[k] * rho[e->l[k]];
      best = t > best ? t : best;
    }
    bin = e->bin;
  }
  const float pt = (float) cls->run_p_o * best;
  /* the weak table's slot → the bin → this classifier's slot */
  return pt / (pt + bg_a * cls->hist[cls->slot_of[w->bin_at[bin]]] + bg_b);
}

/* Region scratch states (cs_classifier_grow). */
enum { GROW_UNSEEN = 0, GROW_NOT = 1, GROW_IN = 2 };

/* Rows y0 .. y1 − 1 of the planes may hold other than cleared values now. */
static void
outputs_changed_rows (cs_classifier *cls, int y0, int y1)
{
  if (!cls->row_clean)
    return;
  y0 = y0 > 0 ? y0 : 0;
  y1 = y1 < cls->height ? y1 : cls->height;
  if (y1 > y0)
    memset (cls->row_clean + y0, 0, (size_t) (y1 - y0));
}

void
cs_classifier_outputs_changed (cs_classifier *cls, cs_rect r)
{
  if (cls && r.width > 0 && r.height > 0)
    outputs_changed_rows (cls, r.y, r.y + r.height);
}

cs_status
cs_classifier_grow (cs_classifier *cls, const cs_image *img, cs_rect seed,
    uint8_t *prob, uint8_t *mask, int stride, cs_rect *grown, long *n)
{
  if (grown)
    *grown = (cs_rect) { 0, 0, 0, 0 };
  if (n)
    *n = 0;
  if (!cls || !mask || cs_image_validate (img) != CS_OK || stride < img->width)
    return CS_ERR_ARG;
  if (!cls->ran || img->width != cls->width || img->height != cls->height)
    return CS_ERR_STATE;
  cs_pixlayout lay;
  if (cs_pixfmt_layout (img->format, &lay) != CS_OK)
    return CS_ERR_ARG;
  if (cls->weak_stale) {
    const cs_status st = make_weak (cls);
    if (st != CS_OK)
      return st;
    cls->weak_stale = cls->weak_gains_stale = false;
  } else if (cls->weak_gains_stale && cls->weak) {
    double old[3];
    memcpy (old, cls->weak->gain, sizeof old);
    memcpy (cls->weak->gain, cls->gain, sizeof old);
    const cs_status st = build_tables (cls->weak);
    if (st != CS_OK) {
      memcpy (cls->weak->gain, old, sizeof old);
      return st;
    }
    cls->weak_gains_stale = false;
  }
  /* the seed box within the last call's roi, and the region around it */
  const cs_rect rr = cls->run_roi;
  seed = cs_rect_clip (seed, img->width, img->height);
  const int e = seed.width > seed.height ? seed.width : seed.height;
  int sx0 = seed.x > rr.x ? seed.x : rr.x, sy0 = seed.y > rr.y ? seed.y : rr.y;
  int sx1 = seed.x + seed.width, sy1 = seed.y + seed.height;    /* exclusive */
  sx1 = sx1 < rr.x + rr.width ? sx1 : rr.x + rr.width;
  sy1 = sy1 < rr.y + rr.height ? sy1 : rr.y + rr.height;
  if (seed.width <= 0 || seed.height <= 0 || sx1 <= sx0 || sy1 <= sy0)
    return CS_OK;
  int x0 = seed.x - e, y0 = seed.y - e, x1 = seed.x + seed.width + e;
  int y1 = seed.y + seed.height + e;
  x0 = x0 > rr.x ? x0 : rr.x;
  y0 = y0 > rr.y ? y0 : rr.y;
  x1 = x1 < rr.x + rr.width ? x1 : rr.x + rr.width;
  y1 = y1 < rr.y + rr.height ? y1 : rr.y + rr.height;
  const int rw = x1 - x0, rh = y1 - y0;
  outputs_changed_rows (cls, y0, y1);
  const size_t area = (size_t) rw * rh;
  if (area > cls->grow_cap) {
    uint8_t *st = realloc (cls->grow_state, area);
    if (st)
      cls->grow_state = st;
    int *q = realloc (cls->grow_queue, area * sizeof *q);
    if (q)
      cls->grow_queue = q;
    if (!st || !q)
      return CS_ERR_NOMEM;
    cls->grow_cap = area;
  }
  uint8_t *state = cls->grow_state;
  int *queue = cls->grow_queue;
  memset (state, GROW_UNSEEN, area);
  /* seeds: the mask's pixels in the seed box, all marked in; only those on the
   * mask's edge (a 4-neighbour outside it) can reach a new pixel, so only they are
   * queued (a large target's interior costs a read, not a search) */
  int qn = 0, bx0 = INT_MAX, by0 = INT_MAX, bx1 = -1, by1 = -1;
  for (int y = sy0; y < sy1; y++) {
    const uint8_t *m = mask + (size_t) y * stride;
    for (int x = sx0; x < sx1; x++) {
      if (!m[x])
        continue;
      const int k = (y - y0) * rw + (x - x0);
      state[k] = GROW_IN;
      bx0 = x < bx0 ? x : bx0;
      bx1 = x > bx1 ? x : bx1;
      by0 = y < by0 ? y : by0;
      by1 = y > by1 ? y : by1;
      const bool edge = x == x0 || x == x1 - 1 || y == y0 || y == y1 - 1 || !m[x - 1]
          || !m[x + 1] || !m[x - (ptrdiff_t) stride] || !m[x + (ptrdiff_t) stride];
      if (edge)
        queue[qn++] = k;
    }
  }
  long added = 0;
  if (cls->weak && qn > 0) {
    const float thr = (float) cls->cfg.threshold;
    const double q = 1.0 - cls->run_p_o;
    const float bg_a = (float) (q * cls->hist_scale * cls->inv_binvol);
    const float bg_b = (float) (q * floor_now (cls));
    for (int h = 0; h < qn; h++) {
      const int rx = queue[h] % rw, ry = queue[h] / rw;
      for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
          const int nx = rx + dx, ny = ry + dy;
          if (nx < 0 || ny < 0 || nx >= rw || ny >= rh)
            continue;
          uint8_t *sp = &state[(size_t) ny * rw + nx];
          if (*sp != GROW_UNSEEN)
            continue;
          const int X = nx + x0, Y = ny + y0;
          const size_t o = (size_t) Y * stride + X;
          float post = 0.0f;
          if (!mask[o]) {
            post = weak_post (cls, bg_a, bg_b, img->data + (size_t) Y * img->stride
                + (size_t) X * lay.bpp, &lay, X, Y);
            if (!(post >= thr)) {
              *sp = GROW_NOT;
              continue;
            }
          }
          /* a weak pixel, or the mask where the region touches it: joins */
          *sp = GROW_IN;
          queue[qn++] = ny * rw + nx;
          bx0 = X < bx0 ? X : bx0;
          bx1 = X > bx1 ? X : bx1;
          by0 = Y < by0 ? Y : by0;
          by1 = Y > by1 ? Y : by1;
          if (!mask[o]) {
            mask[o] = 255;
            if (prob)
              prob[o] = (uint8_t) (int) (post * 255.0f + 0.5f);
            added++;
          }
        }
    }
  }
  if (grown && bx1 >= 0)
    *grown = (cs_rect) { bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1 };
  if (n)
    *n = added;
  return CS_OK;
}

/* ---- illumination map access ------------------------------------------------------ */

cs_status
cs_classifier_shift_map (cs_classifier *cls, double dx, double dy)
{
  if (!cls || !isfinite (dx) || !isfinite (dy))
    return CS_ERR_ARG;
  if (!cls->map)
    return CS_OK;
  int cell = cls->cfg.map_cell, n = cls->n;
  cls->acc_dx += dx;
  cls->acc_dy += dy;
  /* A shift beyond the map's size empties it all the same: bound the accumulators
   * there so that huge values can neither overflow lround nor the cell arithmetic. */
  const double lim_x = (double) (cls->cols + 1) * cell, lim_y = (double) (cls->rows + 1) * cell;
  cls->acc_dx = cls->acc_dx > lim_x ? lim_x : cls->acc_dx < -lim_x ? -lim_x : cls->acc_dx;
  cls->acc_dy = cls->acc_dy > lim_y ? lim_y : cls->acc_dy < -lim_y ? -lim_y : cls->acc_dy;
  /* whole cells, rounding to nearest so ±half a cell of error at most */
  long sx = lround (cls->acc_dx / cell), sy = lround (cls->acc_dy / cell);
  if (sx == 0 && sy == 0)
    return CS_OK;
  cls->acc_dx -= (double) sx * cell;
  cls->acc_dy -= (double) sy * cell;
  int cols = cls->cols, rows = cls->rows;
  for (int c = 0; c < cols * rows; c++)
    map_cell_update (cls, c);   /* all current: the cells move, their stamps do not */
  float *tmp = cls->rho;   /* scratch: ρ is recomputed at every run */
  float uni = 1.0f / n;
  for (int r = 0; r < rows; r++)
    for (int c = 0; c < cols; c++) {
      long orow = r - sy, ocol = c - sx;
      float *d = tmp + ((size_t) r * cols + c) * n;
      if (orow < 0 || orow >= rows || ocol < 0 || ocol >= cols) {
        for (int l = 0; l < n; l++)
          d[l] = uni;
      } else {
        memcpy (d, cls->map + ((size_t) orow * cols + ocol) * n, n * sizeof (float));
      }
    }
  memcpy (cls->map, tmp, (size_t) rows * cols * n * sizeof (float));
  return CS_OK;
}

cs_status
cs_classifier_map_size (const cs_classifier *cls, int *cols, int *rows, int *cell)
{
  if (!cls)
    return CS_ERR_ARG;
  if (!cls->map)
    return CS_ERR_STATE;
  if (cols) *cols = cls->cols;
  if (rows) *rows = cls->rows;
  if (cell) *cell = cls->cfg.map_cell;
  return CS_OK;
}

cs_status
cs_classifier_get_map (const cs_classifier *cls, float *out, size_t n_out)
{
  if (!cls)
    return CS_ERR_ARG;
  if (!cls->map)
    return CS_ERR_STATE;
  size_t need = (size_t) cls->cols * cls->rows * cls->n;
  if (!out || n_out < need)
    return CS_ERR_ARG;
  for (int c = 0; c < cls->cols * cls->rows; c++)
    map_cell_now (cls, c, out + (size_t) c * cls->n);
  return CS_OK;
}

cs_status
cs_classifier_map_at (const cs_classifier *cls, int x, int y, float *p)
{
  if (!cls || !p)
    return CS_ERR_ARG;
  if (!cls->map)
    return CS_ERR_STATE;
  x = x < 0 ? 0 : x >= cls->width ? cls->width - 1 : x;
  y = y < 0 ? 0 : y >= cls->height ? cls->height - 1 : y;
  int c = (y / cls->cfg.map_cell) * cls->cols + x / cls->cfg.map_cell;
  map_cell_now (cls, c, p);
  return CS_OK;
}

double
cs_classifier_p_o (const cs_classifier *cls)
{
  return cls ? cls->p_o : 0.0;
}

bool
cs_classifier_is_achromatic (const cs_classifier *cls, uint8_t r, uint8_t g, uint8_t b)
{
  if (!cls)
    return false;
  /* as build_tables decides it for the bin of (r, g, b) */
  const int shift = 8 - cls->cfg.lut_bits;
  const double half = ((1 << shift) - 1) / 2.0;
  const double qvar = (double) (1 << shift) * (double) (1 << shift) / 12.0;
  const uint8_t in[3] = { r, g, b };
  double v[3], var[3];
  for (int k = 0; k < 3; k++) {
    const double centre = ((in[k] >> shift) << shift) + half;
    v[k] = cls->gain[k] * centre;
    var[k] = cls->gain[k] * cls->gain[k] * channel_var (cls, centre, qvar);
  }
  const double thr = cls->cfg.achromatic;
  double h[3];
  if (!cs_l1l2l3 (v[0], v[1], v[2], thr > 0 ? thr : 1e-9, h, NULL))
    return true;
  return cls->noise_sigma > 0 && noise_achromatic (v[0], v[1], v[2], var);
}

double
cs_classifier_background (const cs_classifier *cls, uint8_t r, uint8_t g, uint8_t b)
{
  if (!cls)
    return -1.0;
  const int bits = cls->bits, shift = 8 - bits;
  const uint32_t idx = ((uint32_t) (r >> shift) << (2 * bits))
      | ((uint32_t) (g >> shift) << bits) | (uint32_t) (b >> shift);
  if (!((cls->cand_bits[idx >> 6] >> (idx & 63)) & 1))
    return -1.0;
  const uint32_t id = cand_id (cls->cand_bits, cls->cand_rank, idx);
  const uint32_t bin = cls->cand2 ? cls->cand2[id].bin : cls->cand[id].bin;
  return (double) cls->hist[bin] * cls->hist_scale * cls->inv_binvol + floor_now (cls);
}

cs_status
cs_classifier_target_spans (const cs_classifier *cls, cs_span *rows, int n)
{
  if (!cls || !rows || !cls->ran || n < 0 || n > cls->run_roi.height)
    return CS_ERR_ARG;
  memcpy (rows, cls->tspan + cls->run_roi.y, (size_t) n * sizeof *rows);
  return CS_OK;
}
