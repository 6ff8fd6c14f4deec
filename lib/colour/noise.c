/* lib/colour/noise.c — sensor-noise estimate from flat areas of ordinary frames,
 * for the classifier's noise_sigma / noise_exponent. Method and its reasons:
 * colorservo/noise.h. */
#include "colorservo/noise.h"
#include "colorservo/classify.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* |second difference| of unclipped pixels (1..254) is at most 506; one cell per
 * integer value. */
#define NS 511
/* A bin's first-pass spread is its own with this many samples, the frame's
 * otherwise. */
#define PASS1_MIN 32
#define PASS1_YSTEP 4
#define MAD_TO_SIGMA 1.482602218505602   /* 1 / Φ⁻¹(3/4) */

struct cs_noise_est {
  cs_noise_config cfg;
  int nb;              /* level bins */
  int64_t *hist;       /* nb × NS: |s| of the selected samples, all frames */
  int64_t *level_sum;  /* nb: sum of the selected samples' levels (codes) */
  int64_t *scratch;    /* nb × NS: the current frame's first (unselected) pass */
  long n_frames;
};

void
cs_noise_config_default (cs_noise_config *cfg)
{
  if (!cfg)
    return;
  cfg->bin_width = 16;
  cfg->min_bin_count = 2000;
  cfg->min_bins = 3;
  cfg->min_span = 2.0;
  cfg->flat_k = 2.5;
  cfg->fit_lo = 16;
  cfg->fit_hi = 240;
}

static bool
config_ok (const cs_noise_config *c)
{
  return c->bin_width >= 4 && c->bin_width <= 64 && c->min_bin_count >= 10
      && c->min_bins >= 3 && c->min_bins <= CS_NOISE_MAX_BINS
      && isfinite (c->min_span) && c->min_span >= 1.0
      && isfinite (c->flat_k) && c->flat_k > 0.0
      && c->fit_lo >= 0 && c->fit_lo < c->fit_hi && c->fit_hi <= 255;
}

cs_status
cs_noise_create (const cs_noise_config *cfg, cs_noise_est **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  cs_noise_config c;
  if (cfg)
    c = *cfg;
  else
    cs_noise_config_default (&c);
  if (!config_ok (&c))
    return CS_ERR_ARG;
  cs_noise_est *e = calloc (1, sizeof *e);
  if (!e)
    return CS_ERR_NOMEM;
  e->cfg = c;
  e->nb = (256 + c.bin_width - 1) / c.bin_width;
  e->hist = calloc ((size_t) e->nb * NS, sizeof *e->hist);
  e->scratch = calloc ((size_t) e->nb * NS, sizeof *e->scratch);
  e->level_sum = calloc ((size_t) e->nb, sizeof *e->level_sum);
  if (!e->hist || !e->scratch || !e->level_sum) {
    cs_noise_destroy (e);
    return CS_ERR_NOMEM;
  }
  *out = e;
  return CS_OK;
}

void
cs_noise_destroy (cs_noise_est *e)
{
  if (!e)
    return;
  free (e->hist);
  free (e->scratch);
  free (e->level_sum);
  free (e);
}

void
cs_noise_reset (cs_noise_est *e)
{
  if (!e)
    return;
  memset (e->hist, 0, (size_t) e->nb * NS * sizeof *e->hist);
  memset (e->level_sum, 0, (size_t) e->nb * sizeof *e->level_sum);
  e->n_frames = 0;
}

/* Median of |s| from its integer histogram h[0..NS), the mass of value k spread
 * uniformly over [k − ½, k + ½] (value 0: over [0, ½], |s| ≥ 0). n = Σ h > 0. */
static double
median_abs (const int64_t *h, int64_t n)
{
  double half = 0.5 * (double) n, cum = 0;
  for (int k = 0; k < NS; k++) {
    if (h[k] > 0 && cum + (double) h[k] >= half) {
      double lo = k == 0 ? 0.0 : k - 0.5, w = k == 0 ? 0.5 : 1.0;
      return lo + (half - cum) / (double) h[k] * w;
    }
    cum += (double) h[k];
  }
  return NS - 0.5;
}

static int64_t
hist_count (const int64_t *h)
{
  int64_t n = 0;
  for (int k = 0; k < NS; k++)
    n += h[k];
  return n;
}

/* σ of the noise from the histogram of |second differences| (Var s = 6 σ²). */
static double
sigma_of (const int64_t *h, int64_t n)
{
  return MAD_TO_SIGMA * median_abs (h, n) / sqrt (6.0);
}

/* 0 or 255: the noise of this pixel is clipped. */
#define CLIPPED(p) ((uint8_t) ((p) - 1) >= 254)

/* One pass over channel `off` of the frame, every `ystep`-th row. thr2 == NULL: the
 * first pass (every unclipped sample into `hist`, no level sums). Otherwise the second: samples whose
 * flatness statistics (pixels disjoint from the sample's) are within the level bin's
 * thresholds thr2 (second differences) and thr1 (first difference). */
static void
scan_channel (const cs_image *img, int ystep, int bpp, int off, int bw, int64_t *hist,
    int64_t *level_sum, const int *thr2, const int *thr1)
{
  const int w = img->width, h = img->height;
  for (int y = 1; y + 1 < h; y += ystep) {
    const uint8_t *r0 = img->data + (size_t) (y - 1) * img->stride + off;
    const uint8_t *r1 = r0 + img->stride, *r2 = r1 + img->stride;
    for (int x = 1; x + 1 < w; x++) {
      const int a = (x - 1) * bpp, b = x * bpp, c = (x + 1) * bpp;
      const int p0 = r0[a], p1 = r0[b], p2 = r0[c];
      const int p3 = r1[a], p4 = r1[b], p5 = r1[c];
      const int p6 = r2[a], p7 = r2[b], p8 = r2[c];
      if (CLIPPED (p0) | CLIPPED (p1) | CLIPPED (p2) | CLIPPED (p3) | CLIPPED (p4)
          | CLIPPED (p5) | CLIPPED (p6) | CLIPPED (p7) | CLIPPED (p8))
        continue;
      /* horizontal sample in the middle row; tests: the rows above and below and
       * the vertical difference through the centre column; level beside the centre */
      const int sh = abs (p3 - 2 * p4 + p5);
      const int lh = (p1 + p7 + 1) >> 1, bh = lh / bw;
      /* vertical sample in the middle column (the transpose) */
      const int sv = abs (p1 - 2 * p4 + p7);
      const int lv = (p3 + p5 + 1) >> 1, bv = lv / bw;
      if (!thr2) {
        hist[bh * NS + sh]++;
        hist[bv * NS + sv]++;
        continue;
      }
      if (abs (p0 - 2 * p1 + p2) <= thr2[bh] && abs (p6 - 2 * p7 + p8) <= thr2[bh]
          && abs (p1 - p7) <= thr1[bh]) {
        hist[bh * NS + sh]++;
        level_sum[bh] += lh;
      }
      if (abs (p0 - 2 * p3 + p6) <= thr2[bv] && abs (p2 - 2 * p5 + p8) <= thr2[bv]
          && abs (p3 - p5) <= thr1[bv]) {
        hist[bv * NS + sv]++;
        level_sum[bv] += lv;
      }
    }
  }
}

cs_status
cs_noise_add_frame (cs_noise_est *e, const cs_image *img)
{
  if (!e || cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  cs_pixlayout lay;
  if (cs_pixfmt_layout (img->format, &lay) != CS_OK)
    return CS_ERR_ARG;
  e->n_frames++;
  if (img->width < 3 || img->height < 3)
    return CS_OK;
  const int nb = e->nb, bw = e->cfg.bin_width;
  const int offs[3] = { lay.r, lay.g, lay.b };

  /* first pass: the frame's noise spread per level bin, without selection (edges
   * and texture inflate it, which only loosens the second pass's thresholds); a
   * rough figure is enough, so every PASS1_YSTEP-th row of frames that have them */
  memset (e->scratch, 0, (size_t) nb * NS * sizeof *e->scratch);
  const int ystep = img->height >= 64 ? PASS1_YSTEP : 1;
  for (int c = 0; c < 3; c++)
    scan_channel (img, ystep, lay.bpp, offs[c], bw, e->scratch, NULL, NULL, NULL);
  int64_t all[NS] = { 0 }, n_all = 0;
  for (int b = 0; b < nb; b++)
    for (int k = 0; k < NS; k++)
      all[k] += e->scratch[b * NS + k];
  n_all = hist_count (all);
  if (n_all < PASS1_MIN)
    return CS_OK;
  const double sigma_all = sigma_of (all, n_all);
  int thr2[CS_NOISE_MAX_BINS], thr1[CS_NOISE_MAX_BINS];
  for (int b = 0; b < nb; b++) {
    const int64_t *hb = e->scratch + (size_t) b * NS;
    int64_t n = hist_count (hb);
    double s = n >= PASS1_MIN ? sigma_of (hb, n) : sigma_all;
    /* under pure noise: sd of a second difference √6 σ, of a difference √2 σ; at
     * least 1 so a noise-free (integer-valued) flat area still passes */
    thr2[b] = (int) fmax (1.0, floor (e->cfg.flat_k * sqrt (6.0) * s));
    thr1[b] = (int) fmax (1.0, floor (e->cfg.flat_k * sqrt (2.0) * s));
  }
  /* second pass: flat samples only, accumulated */
  for (int c = 0; c < 3; c++)
    scan_channel (img, 1, lay.bpp, offs[c], bw, e->hist, e->level_sum, thr2, thr1);
  return CS_OK;
}

cs_status
cs_noise_estimate (const cs_noise_est *e, cs_noise_result *out)
{
  if (!e || !out)
    return CS_ERR_ARG;
  memset (out, 0, sizeof *out);
  out->n_frames = e->n_frames;
  out->n_level_bins = e->nb;
  double u[CS_NOISE_MAX_BINS], v[CS_NOISE_MAX_BINS];
  double lo = INFINITY, hi = 0;
  int m = 0;
  for (int b = 0; b < e->nb; b++) {
    const int64_t *hb = e->hist + (size_t) b * NS;
    int64_t n = hist_count (hb);
    cs_noise_bin *bin = &out->bin[b];
    bin->count = (long) n;
    if (n == 0) {
      bin->level = b * e->cfg.bin_width + 0.5 * (e->cfg.bin_width - 1);
      continue;
    }
    bin->level = (double) e->level_sum[b] / (double) n;
    bin->sigma = sigma_of (hb, n);
    /* enough samples, and the level far enough from 0 and 255 for the noise not to
     * be clipped (the clipped neighbourhoods were skipped, which truncates there) */
    if (n >= e->cfg.min_bin_count && bin->sigma > 0
        && bin->level >= e->cfg.fit_lo && bin->level <= e->cfg.fit_hi
        && bin->level - 3 * bin->sigma > 0 && bin->level + 3 * bin->sigma < 255) {
      bin->used = true;
      u[m] = log (bin->level / 128.0);
      v[m] = log (bin->sigma);
      lo = fmin (lo, bin->level);
      hi = fmax (hi, bin->level);
      out->n_samples += bin->count;
      m++;
    }
  }
  out->n_bins = m;
  if (m < e->cfg.min_bins || hi < e->cfg.min_span * lo)
    return CS_ERR_NODATA;

  /* ordinary least squares, v = a + β u, each bin weighted equally */
  double mu = 0, mv = 0;
  for (int i = 0; i < m; i++) {
    mu += u[i];
    mv += v[i];
  }
  mu /= m;
  mv /= m;
  double suu = 0, suv = 0;
  for (int i = 0; i < m; i++) {
    suu += (u[i] - mu) * (u[i] - mu);
    suv += (u[i] - mu) * (v[i] - mv);
  }
  if (!(suu > 0))
    return CS_ERR_NODATA;
  double beta = suv / suu, a = mv - beta * mu, rss = 0;
  for (int i = 0; i < m; i++) {
    double r = v[i] - (a + beta * u[i]);
    rss += r * r;
  }
  double sigma128 = exp (a), p = -beta;
  double se = sqrt (rss / (m - 2) / suu), rms = sqrt (rss / m);
  if (!isfinite (sigma128) || !isfinite (p) || !isfinite (se) || !isfinite (rms))
    return CS_ERR_NUMERIC;
  out->sigma128 = sigma128;
  out->exponent = p;
  out->exponent_se = se;
  out->rms_log_residual = rms;
  return CS_OK;
}

const double cs_noise_cal_sigma[CS_NOISE_CAL_N] = {
  CS_CLASSIFY_NOISE_SIGMA_DEFAULT, 4, 6, 8, 12, 16, 24, 32
};

int
cs_noise_cal_pick (const double score[CS_NOISE_CAL_N])
{
  double best = 0;
  for (int k = 0; k < CS_NOISE_CAL_N; k++)
    if (isfinite (score[k]) && score[k] > best)
      best = score[k];
  for (int k = 0; k < CS_NOISE_CAL_N; k++)
    if (isfinite (score[k]) && score[k] >= best - CS_NOISE_CAL_TIE)
      return k;
  return 0;
}
