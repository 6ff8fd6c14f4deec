/* lib/colour/classify.c — per-pixel MAP classification over lighting conditions
 * (paper eq. 10–12) with an illumination map, a target prior and a background
 * histogram. See colorservo/classify.h for the model and its equations. */
#include "colorservo/classify.h"
#include "colorservo/colour.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Background histogram over the chart (l1, l3) ∈ [0, 0.5]² (one of l1, l2, l3 is
 * always exactly 1/2, so neither l1 nor l3 exceeds it) and chroma c ∈ [0, 2]. */
#define HB_L 64
#define HB_C 32
#define CHART_MAX 0.5
#define CHROMA_MAX 2.0
#define VAR_FLOOR 1e-6

struct cs_classifier {
  cs_classifier_config cfg;
  cs_model model;
  int n;                          /* conditions */

  /* per condition: chart mean, inverse covariance (a b; b c), log normaliser */
  double mu[CS_MODEL_MAX_CONDITIONS][2];
  double icov[CS_MODEL_MAX_CONDITIONS][3];
  double cmu[CS_MODEL_MAX_CONDITIONS], cinv[CS_MODEL_MAX_CONDITIONS];
  double lognorm[CS_MODEL_MAX_CONDITIONS];
  double weight[CS_MODEL_MAX_CONDITIONS];  /* p(q_e|l), normalised */

  /* RGB table */
  int bits, shift;
  uint64_t *cand_bits;            /* 1 bit per quantised colour: candidate? */
  uint32_t *cand_index;           /* quantised colour → candidate number */
  float *lik;                     /* n_cand × n: p(h|l) */
  uint32_t *bin;                  /* n_cand: background histogram bin */
  long n_cand;

  /* background histogram */
  int n_bins;
  float *hist;                    /* running probability mass per bin */
  float *frame_hist;              /* this frame's (1 − posterior) weights */
  double inv_binvol, floor_density;
  long frames;

  /* illumination map */
  int width, height, cols, rows;
  float *map;                     /* cols·rows·n, p(l|cell) */
  float *rho;                     /* cols·rows·n, π_l / max π for this frame */
  int32_t *cell_votes;            /* cols·rows·n, this frame's votes */
  double acc_dx, acc_dy;

  double p_o;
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
  if (!in_range (c->bg_rate, 0, 1) || c->bg_rate <= 0)
    return CS_ERR_ARG;
  if (c->lut_bits < 4 || c->lut_bits > 7)
    return CS_ERR_ARG;
  return CS_OK;
}

/* Validates the model and fills the per-condition constants. */
static cs_status
prepare_model (cs_classifier *cls, const cs_model *m)
{
  if (m->n_conditions < 1 || m->n_conditions > CS_MODEL_MAX_CONDITIONS)
    return CS_ERR_ARG;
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
    cls->lognorm[l] = -log (2.0 * M_PI) - 0.5 * log (det);
    if (cls->cfg.use_chroma) {
      double v = c->chroma_var > VAR_FLOOR ? c->chroma_var : VAR_FLOOR;
      cls->cmu[l] = c->chroma_mean;
      cls->cinv[l] = 1.0 / v;
      cls->lognorm[l] += -0.5 * log (2.0 * M_PI * v);
    } else {
      cls->cmu[l] = 0;
      cls->cinv[l] = 0;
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

/* Builds the quantised-RGB table: candidates and their likelihoods. */
static cs_status
build_tables (cs_classifier *cls)
{
  int bits = cls->cfg.lut_bits, levels = 1 << bits, shift = 8 - bits;
  size_t ncol = (size_t) 1 << (3 * bits);
  uint64_t *cb = calloc ((ncol + 63) / 64, sizeof *cb);
  uint32_t *ci = malloc (ncol * sizeof *ci);
  size_t cap = 4096;
  float *lik = malloc (cap * (size_t) cls->n * sizeof *lik);
  uint32_t *bin = malloc (cap * sizeof *bin);
  if (!cb || !ci || !lik || !bin)
    goto nomem;
  long nc = 0;
  double half = ((1 << shift) - 1) / 2.0, gate = cls->cfg.gate;
  double thr = cls->cfg.achromatic;
  for (int qr = 0; qr < levels; qr++)
    for (int qg = 0; qg < levels; qg++)
      for (int qb = 0; qb < levels; qb++) {
        size_t idx = ((size_t) qr << (2 * bits)) | ((size_t) qg << bits) | (size_t) qb;
        ci[idx] = 0;
        double r = (qr << shift) + half, g = (qg << shift) + half, b = (qb << shift) + half;
        double h[3], c;
        if (!cs_l1l2l3 (r, g, b, thr > 0 ? thr : 1e-9, h, &c))
          continue;
        double d2[CS_MODEL_MAX_CONDITIONS], dmin = INFINITY;
        for (int l = 0; l < cls->n; l++) {
          double e0 = h[0] - cls->mu[l][0], e1 = h[2] - cls->mu[l][1];
          double q = cls->icov[l][0] * e0 * e0 + 2 * cls->icov[l][1] * e0 * e1
              + cls->icov[l][2] * e1 * e1;
          if (cls->cfg.use_chroma) {
            double ec = c - cls->cmu[l];
            q += ec * ec * cls->cinv[l];
          }
          d2[l] = q;
          if (q < dmin)
            dmin = q;
        }
        if (!(dmin <= gate))
          continue;
        if ((size_t) nc == cap) {
          cap *= 2;
          float *nl = realloc (lik, cap * (size_t) cls->n * sizeof *lik);
          if (!nl)
            goto nomem;
          lik = nl;
          uint32_t *nb = realloc (bin, cap * sizeof *bin);
          if (!nb)
            goto nomem;
          bin = nb;
        }
        for (int l = 0; l < cls->n; l++)
          lik[(size_t) nc * cls->n + l] = d2[l] <= gate
              ? (float) exp (cls->lognorm[l] - 0.5 * d2[l]) : 0.0f;
        bin[nc] = (uint32_t) hist_bin (cls, h[0], h[2], c);
        ci[idx] = (uint32_t) nc;
        cb[idx >> 6] |= (uint64_t) 1 << (idx & 63);
        nc++;
      }
  free (cls->cand_bits);
  free (cls->cand_index);
  free (cls->lik);
  free (cls->bin);
  cls->cand_bits = cb;
  cls->cand_index = ci;
  cls->lik = lik;
  cls->bin = bin;
  cls->n_cand = nc;
  cls->bits = bits;
  cls->shift = shift;
  return CS_OK;

nomem:
  free (cb);
  free (ci);
  free (lik);
  free (bin);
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
  cls->acc_dx = cls->acc_dy = 0;
}

static void
free_map (cs_classifier *cls)
{
  free (cls->map);
  free (cls->rho);
  free (cls->cell_votes);
  cls->map = NULL;
  cls->rho = NULL;
  cls->cell_votes = NULL;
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
  cls->rho = malloc (n * sizeof (float));
  cls->cell_votes = malloc (n * sizeof (int32_t));
  if (!cls->map || !cls->rho || !cls->cell_votes) {
    free_map (cls);
    return CS_ERR_NOMEM;
  }
  cls->width = width;
  cls->height = height;
  cls->cols = cols;
  cls->rows = rows;
  map_uniform (cls);
  return CS_OK;
}

void
cs_classifier_reset (cs_classifier *cls)
{
  if (!cls)
    return;
  map_uniform (cls);
  cls->p_o = cls->cfg.p_o_initial;
  memset (cls->hist, 0, (size_t) cls->n_bins * sizeof (float));
  cls->frames = 0;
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
  cs_status st = prepare_model (cls, model);
  if (st != CS_OK) {
    free (cls);
    return st;
  }
  cls->model = *model;
  cls->n_bins = HB_L * HB_L * (cfg->use_chroma ? HB_C : 1);
  cls->hist = calloc ((size_t) cls->n_bins, sizeof (float));
  cls->frame_hist = calloc ((size_t) cls->n_bins, sizeof (float));
  if (!cls->hist || !cls->frame_hist) {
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
  st = build_tables (cls);
  if (st != CS_OK) {
    cs_classifier_destroy (cls);
    return st;
  }
  cs_classifier_reset (cls);
  *out = cls;
  return CS_OK;
}

void
cs_classifier_destroy (cs_classifier *cls)
{
  if (!cls)
    return;
  free (cls->cand_bits);
  free (cls->cand_index);
  free (cls->lik);
  free (cls->bin);
  free (cls->hist);
  free (cls->frame_hist);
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
  return CS_OK;
}

/* ---- per frame ----------------------------------------------------------------- */

typedef struct {
  double p_o, thr;
  double floor_d, inv_binvol;
  double sum_post;
  long n_cand, n_target;
} frame_ctx;

/* The hot loop over one row, for one pixel layout (inlined with constant offsets). */
static inline __attribute__ ((always_inline)) void
classify_row (cs_classifier *cls, frame_ctx *fc, const uint8_t *src, int bpp, int ro,
    int go, int bo, int y, int x0, int w, uint8_t *prob, uint8_t *mask, int8_t *light)
{
  const uint64_t *cb = cls->cand_bits;
  const int bits = cls->bits, shift = cls->shift, n = cls->n, cell = cls->cfg.map_cell;
  const int cell_row = (y / cell) * cls->cols;
  const uint8_t *p = src + (size_t) x0 * bpp;
  for (int x = 0; x < w; x++, p += bpp) {
    uint32_t idx = ((uint32_t) (p[ro] >> shift) << (2 * bits))
        | ((uint32_t) (p[go] >> shift) << bits) | (uint32_t) (p[bo] >> shift);
    if (!((cb[idx >> 6] >> (idx & 63)) & 1))
      continue;
    /* candidate: full MAP over conditions */
    uint32_t k = cls->cand_index[idx];
    int c = cell_row + (x0 + x) / cell;
    const float *lk = cls->lik + (size_t) k * n;
    const float *rho = cls->rho + (size_t) c * n;
    float best = 0;
    int bl = -1;
    for (int l = 0; l < n; l++) {
      float t = lk[l] * rho[l];
      if (t > best) {
        best = t;
        bl = l;
      }
    }
    uint32_t bn = cls->bin[k];
    double B = cls->hist[bn] * fc->inv_binvol + fc->floor_d;
    double pt = fc->p_o * best;
    double post = pt / (pt + (1.0 - fc->p_o) * B);
    fc->n_cand++;
    fc->sum_post += post;
    cls->frame_hist[bn] += (float) (1.0 - post);
    int pq = (int) (post * 255.0 + 0.5);
    if (prob)
      prob[x] = (uint8_t) pq;
    if (post >= fc->thr) {
      fc->n_target++;
      cls->cell_votes[(size_t) c * n + bl]++;
      if (mask)
        mask[x] = 255;
      if (light)
        light[x] = (int8_t) bl;
    }
  }
}

#define ROW_LOOP(BPP, RO, GO, BO)                                              \
  for (int y = roi.y; y < roi.y + roi.height; y++) {                           \
    size_t o = (size_t) y * out_stride + roi.x;                                \
    if (prob) memset (prob + o, 0, (size_t) roi.width);                        \
    if (mask) memset (mask + o, 0, (size_t) roi.width);                        \
    if (light) memset (light + o, 0xff, (size_t) roi.width);                   \
    classify_row (cls, &fc, img->data + (size_t) y * img->stride, BPP, RO, GO, \
        BO, y, roi.x, roi.width, prob ? prob + o : NULL, mask ? mask + o : NULL, \
        light ? light + o : NULL);                                             \
  }

cs_status
cs_classifier_run (cs_classifier *cls, const cs_image *img, cs_rect roi,
    uint8_t *prob, uint8_t *mask, int8_t *light, int out_stride,
    cs_classify_stats *stats)
{
  if (!cls || cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  if ((prob || mask || light) && out_stride < img->width)
    return CS_ERR_ARG;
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
  const int n = cls->n, ncells = cls->cols * cls->rows;

  /* per-cell condition prior relative to its best: ρ_l = π_l / max π (eq. 11) */
  for (int c = 0; c < ncells; c++) {
    float *m = cls->map + (size_t) c * n, *r = cls->rho + (size_t) c * n;
    float mx = 0;
    for (int l = 0; l < n; l++) {
      r[l] = (float) (cls->weight[l] * m[l]);
      if (r[l] > mx)
        mx = r[l];
    }
    for (int l = 0; l < n; l++)
      r[l] = mx > 0 ? r[l] / mx : 1.0f;
  }
  memset (cls->cell_votes, 0, (size_t) ncells * n * sizeof (int32_t));
  memset (cls->frame_hist, 0, (size_t) cls->n_bins * sizeof (float));

  frame_ctx fc = { cls->p_o, cls->cfg.threshold, cls->floor_density, cls->inv_binvol,
    0, 0, 0 };
  switch (img->format) {
    case CS_PIX_RGB: ROW_LOOP (3, 0, 1, 2); break;
    case CS_PIX_BGR: ROW_LOOP (3, 2, 1, 0); break;
    case CS_PIX_RGBX: case CS_PIX_RGBA: ROW_LOOP (4, 0, 1, 2); break;
    case CS_PIX_BGRX: case CS_PIX_BGRA: ROW_LOOP (4, 2, 1, 0); break;
    case CS_PIX_XRGB: ROW_LOOP (4, 1, 2, 3); break;
    case CS_PIX_XBGR: ROW_LOOP (4, 3, 2, 1); break;
    default: return CS_ERR_ARG;
  }

  long npix = (long) roi.width * roi.height;

  /* running background histogram: H ← (1−λ)H + λ·F/ΣF, λ ≥ 1/(frames+1) so the
   * first frames are not diluted by the empty start */
  double lam = cls->cfg.bg_rate, ftot = (double) npix - fc.sum_post;
  if (lam < 1.0 / (cls->frames + 1))
    lam = 1.0 / (cls->frames + 1);
  if (ftot > 0.5) {
    float a = (float) (1.0 - lam), bsc = (float) (lam / ftot);
    for (int i = 0; i < cls->n_bins; i++)
      cls->hist[i] = a * cls->hist[i] + bsc * cls->frame_hist[i];
  }
  cls->frames++;

  /* illumination map: voting in cells with target pixels, then decay (sec. 2.2.2) */
  long votes[CS_MODEL_MAX_CONDITIONS] = { 0 };
  float eta = (float) cls->cfg.map_rate, dec = (float) cls->cfg.map_decay;
  float uni = 1.0f / n;
  for (int c = 0; c < ncells; c++) {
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
    if (dec > 0)
      for (int l = 0; l < n; l++)
        m[l] = (1 - dec) * m[l] + dec * uni;
  }

  /* target prior for the next frame, with its floor (never stuck at 0) */
  double frac = (double) fc.n_target / (double) npix, f = cls->cfg.p_o_floor;
  double used = cls->p_o;
  cls->p_o = frac < f ? f : frac > 1 - f ? 1 - f : frac;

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
  }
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
  /* whole cells, rounding to nearest so ±half a cell of error at most */
  long sx = lround (cls->acc_dx / cell), sy = lround (cls->acc_dy / cell);
  if (sx == 0 && sy == 0)
    return CS_OK;
  cls->acc_dx -= (double) sx * cell;
  cls->acc_dy -= (double) sy * cell;
  int cols = cls->cols, rows = cls->rows;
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
  memcpy (out, cls->map, need * sizeof (float));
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
  memcpy (p, cls->map + (size_t) c * cls->n, (size_t) cls->n * sizeof (float));
  return CS_OK;
}

double
cs_classifier_p_o (const cs_classifier *cls)
{
  return cls ? cls->p_o : 0.0;
}
