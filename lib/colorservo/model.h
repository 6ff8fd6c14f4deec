/* colorservo — the target's colour model under varying light (paper section 2.2.1).
 *
 * Learning. Patches of the target (p pixels) are accumulated over f frames while the
 * light varies; every pixel's l1l2l3 triplet h (eq. 2) goes into the f × 3p colour
 * measurement matrix H (eq. 7). The SVD H = U Σ Vᵀ, truncated to N_e terms, gives
 *   Q = U_Ne Σ_Ne   (f × N_e: one illuminant coefficient vector q_e(t) per frame)
 *   S = V_Neᵀ       (N_e × 3p: the reflection characteristics σ(x_i), N_e × 3 each)
 * so that H ≈ Q·S. An EM Gaussian mixture over the rows of Q, with the number of
 * components grown from 1 until the log-likelihood gain falls below a threshold
 * (Fig. 1), gives the N_LS lighting conditions: their illuminant vectors
 * L = [q_e(1) … q_e(N_LS)]ᵀ (eq. 8), their nominal colours H_N (N_LS × 3, the mean
 * patch colour of the frames in each cluster), the per-condition measurement
 * covariance Σ_h, the mixture weights p(q_e|l), and R⁻¹ = pinv(H_N)·L (3 × N_e,
 * eq. 9), so that a nominal colour h_N maps to an illuminant vector q_e = h_N·R⁻¹
 * (eq. 13, used by the online update).
 *
 * The model is plain data (this struct), so the classifier, the updater and the
 * file reader/writer share it. Sizes are bounded by CS_MODEL_MAX_*.
 *
 * Colour coordinates. l1l2l3 sums to 1, so a 3×3 covariance is singular; the model
 * stores covariances in the 2-D chart (l1, l3) (l2 = 1 − l1 − l3), plus a
 * chroma-magnitude cue c = (|R−G|+|R−B|+|G−B|) / (R+G+B) ∈ [0, 2] per condition
 * (mean and variance), which separates saturated targets from washed-out look-alikes.
 */
#ifndef COLORSERVO_MODEL_H
#define COLORSERVO_MODEL_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_MODEL_VERSION 4          /* written; versions 1..4 are read */
#define CS_MODEL_MAX_NOISE_SIGMA 64.0 /* largest calibrated noise_sigma (8-bit codes) */
#define CS_MODEL_MAX_NOISE_EXPONENT 2.0 /* largest noise_exponent */
/* The noise exponent of a model whose file does not say (versions 1..3) and of a new
 * one (cs_learner_finish): the classifier's default, at which colorservo-learn
 * --labels calibrates noise_sigma (= CS_CLASSIFY_NOISE_EXPONENT_DEFAULT). */
#define CS_MODEL_NOISE_EXPONENT_DEFAULT 0.7
#define CS_MODEL_MAX_NE 16          /* most illuminant basis functions */
#define CS_MODEL_MAX_CONDITIONS 32  /* most lighting conditions */
#define CS_LEARN_MAX_PATCH 4096     /* most pixels per patch (cs_learn_config.patch_pixels) */

typedef struct {
  double q_e[CS_MODEL_MAX_NE];  /* illuminant vector, row of L (eq. 8) */
  double h_n[3];                /* nominal colour (l1, l2, l3), row of H_N */
  double cov[2][2];             /* Σ_h in the (l1, l3) chart, regularised, SPD */
  double chroma_mean;           /* mean chroma magnitude of the target under l */
  double chroma_var;            /* its variance */
  double weight;                /* p(q_e|l): EM mixture weight, Σ weights = 1 */
  double usage;                 /* decayed count of pixels classified under l */
  bool learned;                 /* true: from EM; false: added by the online update */
} cs_condition;

typedef struct {
  int version;                  /* format version: CS_MODEL_VERSION for a model
                                   learned or built in memory, the file's (1 ..
                                   CS_MODEL_VERSION) for one loaded; saving always
                                   writes CS_MODEL_VERSION */
  int n_e;                      /* N_e, basis functions kept from the SVD (default 10) */
  int n_conditions;             /* N_LS */
  cs_condition cond[CS_MODEL_MAX_CONDITIONS];
  double r_inv[3][CS_MODEL_MAX_NE]; /* R⁻¹ = pinv(H_N)·L (eq. 9), 3 × n_e */
  double sigma_mean[CS_MODEL_MAX_NE][3]; /* mean reflection characteristics σ̄ (N_e × 3) */
  double singular_values[CS_MODEL_MAX_NE]; /* the first n_e singular values of H */
  int n_frames;                 /* f: frames the model was learned from */
  int n_pixels;                 /* p: pixels per patch */
  double loglik[CS_MODEL_MAX_CONDITIONS]; /* EM log-likelihood per component count (Fig. 1) */
  int n_loglik;                 /* entries of loglik */
  char name[64];                /* free text, e.g. "yellow ball" */
  double illum[3];              /* the learning light as the camera saw it: the mean
                                   (geometric) of the learning frames' grey-edge
                                   estimates (cs_illum_grey_edge over the whole frame,
                                   cs_illum_grey_edge_step, CS_LEARN_ILLUM_P), geometric
                                   mean 1; (0, 0, 0) = unknown (a version-1 file,
                                   pixels given without their frame). The classifier's
                                   colour constancy maps a scene's estimate back to it
                                   (classify.h, cs_classifier_set_illuminant) */
  double noise_sigma;           /* the camera's effective colour noise σ at code 128
                                   (8-bit codes), calibrated on labelled images of
                                   the learning camera (colorservo-learn --labels:
                                   the σ whose classifier finds the labelled target
                                   best), 0 = not calibrated (a version-1/2 file, or
                                   learned without labels). The classifier uses it
                                   for noise_sigma = CS_CLASSIFY_NOISE_FROM_MODEL
                                   (classify.h, "Measurement noise"). Also the σ
                                   colorservo-learn measured on unlabelled learning
                                   frames (noise.h, --noise-frames), with: */
  double noise_exponent;        /* [0, CS_MODEL_MAX_NOISE_EXPONENT]: the exponent p of
                                   that σ's law σ(x) = noise_sigma·(x/128)^(−p),
                                   meaningful with noise_sigma > 0: measured with it,
                                   or CS_MODEL_NOISE_EXPONENT_DEFAULT for a calibrated
                                   σ (the exponent it was calibrated at), a version
                                   1–3 file and a new model. The classifier uses it
                                   for noise_exponent = CS_CLASSIFY_NOISE_FROM_MODEL.
                                   A model built by hand sets it with noise_sigma */
} cs_model;

/* The grey-edge estimate's Minkowski norm, at learning and in colorclassify (with
 * cs_illum_grey_edge_step, colour.h): the same estimator on both sides, so the ratio
 * is the light's. */
#define CS_LEARN_ILLUM_P 6.0

/* Learning configuration. */
typedef struct {
  int n_e;                 /* N_e (default 10; 1..CS_MODEL_MAX_NE, ≤ 3·patch_pixels) */
  int max_conditions;      /* most lighting conditions EM may find (default 10;
                              1..CS_MODEL_MAX_CONDITIONS) */
  double loglik_gain;      /* stop growing when the gain per added component, per
                              sample, falls below this (default 0.05 nats; > 0) */
  int patch_pixels;        /* p: pixels sampled from each frame's region (default 64;
                              1..CS_LEARN_MAX_PATCH) */
  int min_frames;          /* f must reach this before learning (default 30; ≥ 2 and
                              ≥ n_e) */
  double min_chroma;       /* pixels less saturated than this are skipped as grey (0.05;
                              0 ≤ min_chroma < 2); pixels whose channel differences sum
                              to less than CS_ACHROMATIC_DEFAULT (12, 8-bit units,
                              colour.h) are always skipped */
  double min_separation;   /* a mixture whose closest two components have pixel colour
                              distributions closer than this (Mahalanobis², (l1, l3)
                              chart, mean covariance) is not accepted: same light
                              (default 1, i.e. 1 σ; ≥ 0, 0 disables) */
  unsigned seed;           /* pixel sampling and EM initialisation seed */
  cs_log_fn log;           /* optional progress callback (NULL: silent) */
  void *log_data;
} cs_learn_config;

/* Fills *cfg with the defaults above (seed 1, no log). */
void cs_learn_config_default (cs_learn_config *cfg);
/* CS_OK if every field is in range, CS_ERR_ARG otherwise (also for NULL). */
cs_status cs_learn_config_check (const cs_learn_config *cfg);

/* The learner copies *cfg; it accumulates patches (one row of H per accepted frame)
 * until cs_learner_finish(). Memory grows by 4·p doubles per frame. */
typedef struct cs_learner cs_learner;

/* CS_ERR_ARG for a NULL out or a bad cfg (see cs_learn_config_check), CS_ERR_NOMEM. */
cs_status cs_learner_create (const cs_learn_config *cfg, cs_learner **out);
void cs_learner_destroy (cs_learner *l);      /* NULL is a no-op */
void cs_learner_reset (cs_learner *l);        /* forgets every frame */
/* Samples cfg.patch_pixels pixels of `region` (full-frame, clipped) of img as one row
 * of H. Sampling is deterministic: p relative positions in [0,1)², drawn once from
 * cfg.seed, are mapped into the region, so pixel i of the patch is the same point of
 * a region that follows the target (column i of H keeps its meaning, eq. 7).
 * Near-grey samples (see min_chroma) and clipped ones (a channel ≥ 250) do not
 * follow eq. 1: they are replaced in H by the mean colour of the frame's valid
 * samples and left out of Σ_h and the chroma statistics. A frame with fewer than
 * half valid samples is skipped: returns CS_ERR_NODATA (not fatal).
 * CS_ERR_ARG: NULL l, invalid image, empty region or region outside the frame. */
cs_status cs_learner_add_frame (cs_learner *l, const cs_image *img, cs_rect region);
/* Same, from explicit pixels: `rgb` holds n RGB triplets (n ≥ patch_pixels, else
 * CS_ERR_ARG); the first patch_pixels of them form the patch, in order (same
 * grey/clipped rule and CS_ERR_NODATA). */
cs_status cs_learner_add_pixels (cs_learner *l, const uint8_t *rgb, int n);
int cs_learner_frames (const cs_learner *l);  /* frames accepted so far */
/* SVD + EM (eq. 7–9, Fig. 1; method in lib/model/learn.cpp): fills *model (name
 * empty). CS_ERR_NODATA before min_frames frames, CS_ERR_ARG for NULL arguments,
 * CS_ERR_NUMERIC if the decomposition fails. The learner keeps its frames: more may be
 * added and finish called again.
 *
 * EM dimension: EM runs on the rows of Q centred and rotated onto their principal
 * axes, keeping the d axes that hold 99.5 % of the variance (d ≤ n_e) and at most
 * f / (2·max_conditions) − 1 of them (≥ 1), so few frames give a low-dimensional,
 * well-posed mixture; covariances get a floor: the pixel-noise variance left in the
 * SVD residual of H, and at least 10⁻³ of the smallest kept variance.
 * Growth stops at the first k whose gain is below loglik_gain or whose closest two
 * components are less than min_separation apart; N_LS = k − 1.
 * model->loglik[k−1] is the mean log-likelihood per frame of the best k-component
 * mixture in that space; n_loglik counts the sizes tried, including the rejected
 * one (so n_loglik = n_conditions + 1 unless max_conditions or f/2 was reached). */
cs_status cs_learner_finish (cs_learner *l, cs_model *model);

/* Model file (text, versioned; format documented in lib/model/FORMAT.md), written
 * and read in the C locale whatever the process locale, numbers with 17 significant
 * digits so a round trip is exact.
 * On failure *errmsg (if non-NULL) receives a malloc'd message "PATH:LINE: problem"
 * (PATH is "<memory>" for cs_model_parse); the caller frees it; on success *errmsg
 * is set to NULL. Returns: CS_ERR_ARG (NULL arguments; for save, a model that fails
 * cs_model_validate), CS_ERR_IO (open/read/write failure), CS_ERR_FORMAT (malformed,
 * truncated, inconsistent file), CS_ERR_VERSION (a "colorservo-model N" header with
 * N ≠ CS_MODEL_VERSION). On failure *m is left zeroed. */
cs_status cs_model_save (const cs_model *m, const char *path, char **errmsg);
cs_status cs_model_load (const char *path, cs_model *m, char **errmsg);
/* Same from/to memory (used by tests and fuzzers). */
cs_status cs_model_parse (const char *text, size_t len, cs_model *m, char **errmsg);
/* Checks internal consistency: version, 1 ≤ n_e ≤ CS_MODEL_MAX_NE,
 * 1 ≤ n_conditions ≤ CS_MODEL_MAX_CONDITIONS, 0 ≤ n_loglik ≤ CS_MODEL_MAX_CONDITIONS,
 * finite values, h_n in [0,1] summing to 1 (±1e-6), symmetric positive-definite
 * covariances, chroma_var ≥ 0, weights ≥ 0 summing to 1 (±1e-9), usage ≥ 0,
 * singular values ≥ 0, NUL-terminated name without control characters.
 * CS_OK or CS_ERR_ARG. */
cs_status cs_model_validate (const cs_model *m);

/* Online update (section 2.2.3, eq. 13). Given the nominal colour (l1,l2,l3) and
 * covariance of a patch taken inside the fitted target, decide whether it is a new
 * lighting condition: if h_n is far (Mahalanobis > cfg threshold) from every known
 * condition and physically plausible (q_e = h_n·R⁻¹ reproduces h_n through σ̄ within
 * tolerance and the chroma is target-like), it replaces the least used condition,
 * whose probability is set to the mean of the others. Returns the index replaced
 * through *replaced (−1 if no update was made).
 *
 * Details: the distance to condition l is (h − h_n(l))ᵀ(Σ_h(l) + cov)⁻¹(h − h_n(l)) in
 * the (l1, l3) chart; "plausible" also needs chroma_mean ≥ min_chroma_ratio × the
 * smallest chroma_mean of the model's conditions and a distance ≤ max_shift to the
 * nearest nominal colour. The replaced condition is the one with the smallest usage
 * (ties: smallest weight, then lowest index); it gets q_e = h_n·R⁻¹, h_n, cov +
 * cov_floor·I, the chroma figures, usage = mean usage of the others, learned = false,
 * weight = mean weight of the others, then all weights are renormalised to sum 1.
 * R⁻¹ and σ̄ are not changed. While n_conditions < cfg.max_conditions the new
 * condition is appended instead of replacing one (same weight rule), so a model
 * learned under few lights can grow to the paper's 10 before it starts forgetting;
 * *replaced then receives the new index.
 * Returns CS_OK (also when no update was made), CS_ERR_ARG for NULL pointers, an
 * invalid model or config, h_n not finite/non-negative/summing to 1, cov not SPD,
 * chroma values not finite or negative. */
typedef struct {
  double novelty_mahal;    /* min Mahalanobis distance² to count as new (default 9) */
  double plausibility;     /* max reconstruction error ‖h_n − q_eᵀσ̄‖ (default 0.08) */
  double cov_floor;        /* floor added to a new condition's covariance (1e-4) */
  double max_shift;        /* a new nominal colour must lie within this Euclidean
                              distance (l1l2l3 units) of the nearest known nominal
                              colour: illuminant changes move a surface's colour
                              continuously, a larger jump is another material
                              (default 0.35; > 0) */
  double min_chroma_ratio; /* chroma_mean must reach this fraction of the smallest
                              learned chroma_mean: washed-out/grey patches are not the
                              target (default 0.5; 0..1) */
  int max_conditions;      /* append new conditions up to this count, then replace
                              (default 10; 1..CS_MODEL_MAX_CONDITIONS) */
} cs_update_config;

void cs_update_config_default (cs_update_config *cfg);
/* CS_OK if every field is finite and in range, CS_ERR_ARG otherwise. */
cs_status cs_update_config_check (const cs_update_config *cfg);
/* The colour statistics of a patch inside the fitted target, the input of
 * cs_model_update: over the chromatic pixels of `patch` (full-frame pixels, inside
 * the image; achromatic threshold CS_ACHROMATIC_DEFAULT), each seen through the
 * classifier's colour-constancy gains (gain = NULL: none; classify.h
 * cs_classifier_get_gains) so that the statistics live where the model's colours
 * do: h_n = the mean (l1, l2, l3), cov = the covariance of (l1, l3) + 1e-5·I (one
 * of l1, l2, l3 is always 1/2, so one hue lies on a line of the chart and its
 * covariance alone is singular), the chroma's mean and variance.
 * CS_ERR_ARG: NULL arguments, an invalid image, a patch not inside it, a
 * non-positive gain; CS_ERR_NODATA when fewer than half of the pixels (or fewer
 * than 5) are chromatic. */
cs_status cs_model_patch_colour (const cs_image *img, cs_rect patch, const double gain[3],
    double h_n[3], double cov[2][2], double *chroma_mean, double *chroma_var);

cs_status cs_model_update (cs_model *m, const cs_update_config *cfg,
    const double h_n[3], const double cov[2][2], double chroma_mean, double chroma_var,
    int *replaced);

#ifdef __cplusplus
}
#endif
#endif
