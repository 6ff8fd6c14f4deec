/* colorservo — estimating a camera's sensor noise from ordinary frames, to set the
 * classifier's `noise_sigma` and `noise_exponent` (classify.h):
 *
 *   σ(x) = σ128 · (x/128)^(−p)          per channel, x = the 8-bit code
 *
 * Method (spatial, one frame at a time, any scene):
 *   - Noise samples: second differences of three adjacent pixels of one channel,
 *       s_h = I(x−1,y) − 2 I(x,y) + I(x+1,y)   and   s_v = I(x,y−1) − 2 I(x,y) + I(x,y+1),
 *     Var(s) = 6 σ² for independent noise. A second difference cancels a linear
 *     gradient (shading, smooth texture), which a first difference would count as
 *     noise (on the test scenes' textured background the gradients reach several
 *     counts per pixel, more than σ itself).
 *   - Flat areas only: a sample counts when its 3×3 neighbourhood is flat, tested on
 *     the pixels NOT in the sample — for s_h, the second differences of the rows
 *     above and below and the vertical difference I(x,y−1) − I(x,y+1) (s_v: the
 *     transpose). Because the test shares no pixel with the sample, selecting on it
 *     does not truncate the sample's noise distribution (a test on the sample's own
 *     pixels would keep the quiet ones and underestimate σ). The thresholds are
 *     `flat_k` times the spread those statistics have under pure noise, with σ
 *     from a first, unselected pass over the same frame (per level bin, robust).
 *   - The level of a sample is the mean of the two test pixels beside its centre
 *     (again not its own pixels). Samples whose 3×3 neighbourhood touches 0 or 255
 *     (clipped) are skipped, and so are bins whose level lies within 3 σ of either
 *     or outside [fit_lo, fit_hi].
 *   - Per level bin (`bin_width` codes wide, the three channels pooled), a robust
 *     spread σ_b = 1.4826 · median|s| / √6 (MAD about 0; the median of the integer
 *     histogram interpolated within its unit cells).
 *   - A least-squares fit of log σ_b = log σ128 − p · log(x_b / 128) (x_b the bin's
 *     mean level), each bin with at least `min_bin_count` samples weighted equally
 *     (the bins' errors are mostly systematic — left-over texture — not counting).
 *
 * Why not temporal differences of a static scene: they need a still camera and scene
 * (colorservo-learn also takes single labelled photos), and a scene that moves, or a
 * camera that adjusts exposure, makes them overestimate. The spatial estimate's own
 * limit: noise correlated between neighbouring pixels (demosaicing, denoising, JPEG)
 * is partly cancelled by the differences, so on such cameras it underestimates; the
 * rounded 8-bit output's quantisation (variance 1/12) is included, as the classifier
 * sees it.
 *
 * Handle conventions as elsewhere (common.h): create / add frames / estimate /
 * reset / destroy; nothing prints; not thread-safe per handle.
 */
#ifndef COLORSERVO_NOISE_H
#define COLORSERVO_NOISE_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_NOISE_MAX_BINS 64   /* 256 / the smallest bin_width (4) */

typedef struct {
  int bin_width;       /* codes per level bin, 4..64 (default 16) */
  long min_bin_count;  /* samples a bin needs to enter the fit, ≥ 10 (default 2000) */
  int min_bins;        /* bins the fit needs, ≥ 3 (default 3) */
  double min_span;     /* highest / lowest fitted bin level, ≥ 1 (default 2): below
                          it the exponent is not determined */
  double flat_k;       /* flatness threshold in noise standard deviations of each
                          test statistic, > 0 (default 2.5) */
  double fit_lo, fit_hi; /* levels a fitted bin's mean must lie in, 0 ≤ fit_lo <
                          fit_hi ≤ 255 (default 16, 240): a camera's black-level
                          offset and highlight knee bend the extremes even where
                          the codes are not clipped */
} cs_noise_config;

void cs_noise_config_default (cs_noise_config *cfg);

typedef struct {
  double level;   /* mean level of the bin's samples (codes) */
  long count;     /* samples that passed the flatness test */
  double sigma;   /* robust σ of the bin (0 when count is 0) */
  bool used;      /* entered the fit */
} cs_noise_bin;

typedef struct {
  double sigma128;          /* σ at code 128 (8-bit counts) */
  double exponent;          /* p */
  double exponent_se;       /* standard error of p from the fit residuals */
  double rms_log_residual;  /* RMS of the residuals of log σ_b (0.05 ≈ 5 %) */
  long n_samples;           /* samples in the fitted bins */
  int n_bins;               /* fitted bins */
  long n_frames;            /* frames added */
  int n_level_bins;         /* entries of bin[] in use: 256 / bin_width rounded up */
  cs_noise_bin bin[CS_NOISE_MAX_BINS];
} cs_noise_result;

typedef struct cs_noise_est cs_noise_est;

/* cfg NULL → defaults. CS_ERR_ARG on a value outside its range, CS_ERR_NOMEM. */
cs_status cs_noise_create (const cs_noise_config *cfg, cs_noise_est **out);
void cs_noise_destroy (cs_noise_est *est);
/* Forgets every frame added. */
void cs_noise_reset (cs_noise_est *est);

/* Adds the samples of one frame (any cs_pixfmt; the whole frame). A frame too small
 * (< 3×3) or without flat, unclipped areas adds nothing and still returns CS_OK.
 * CS_ERR_ARG on NULL or an invalid image. */
cs_status cs_noise_add_frame (cs_noise_est *est, const cs_image *img);

/* Fits the model to everything added so far. *out (required) always receives the
 * per-bin table, n_frames and n_samples/n_bins of the bins that qualified.
 * CS_OK: sigma128, exponent, exponent_se and rms_log_residual are set (finite).
 * CS_ERR_NODATA: fewer than min_bins bins with min_bin_count samples, or their levels
 *   span less than min_span (then sigma128 = exponent = 0 and the rest 0 too).
 * CS_ERR_NUMERIC: the fit gave a non-finite value (not expected).
 * CS_ERR_ARG on NULL. */
cs_status cs_noise_estimate (const cs_noise_est *est, cs_noise_result *out);

/* Calibration on labelled images. Compressed video (JPEG, H.264, VP9: chroma
 * subsampling and quantisation) hides the camera's noise from the estimate above and
 * adds colour errors of its own, largest in dark, weakly coloured pixels and at
 * edges; their hue is then noise while their likelihood says otherwise. The
 * classifier's σ (model.h noise_sigma) is instead chosen where labels are known
 * (colorservo-learn --labels): each σ of the grid cs_noise_cal_sigma is tried over
 * the labelled learning images, each image on its own as a still (classifier reset),
 * scored by the blob stage's single target (correct when its centre lies in a label
 * box; F1 of recall over images with a box and precision over images with a
 * target), and cs_noise_cal_pick takes the best: the smallest σ within
 * CS_NOISE_CAL_TIE of the highest F1, so a camera whose σ does not matter keeps
 * the default (figures: docs/detection-experiments.md). */
#define CS_NOISE_CAL_N 8
#define CS_NOISE_CAL_TIE 0.01
extern const double cs_noise_cal_sigma[CS_NOISE_CAL_N];

/* Index into cs_noise_cal_sigma of the σ to use given score[k] (the F1 of σ k;
 * non-finite scores count as 0). */
int cs_noise_cal_pick (const double score[CS_NOISE_CAL_N]);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_NOISE_H */
