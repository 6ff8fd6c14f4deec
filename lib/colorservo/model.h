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
 * chroma-magnitude cue c = (|R−G|+|R−B|+|G−B|) / (R+G+B) ∈ [0, 2/3·…] per condition
 * (mean and variance), which separates saturated targets from washed-out look-alikes.
 */
#ifndef COLORSERVO_MODEL_H
#define COLORSERVO_MODEL_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_MODEL_VERSION 1
#define CS_MODEL_MAX_NE 16          /* most illuminant basis functions */
#define CS_MODEL_MAX_CONDITIONS 32  /* most lighting conditions */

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
  int version;                  /* CS_MODEL_VERSION */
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
} cs_model;

/* Learning configuration. */
typedef struct {
  int n_e;                 /* N_e (default 10; 1..CS_MODEL_MAX_NE) */
  int max_conditions;      /* most lighting conditions EM may find (default 10) */
  double loglik_gain;      /* stop growing when the gain per added component, per
                              sample, falls below this (default 0.05 nats) */
  int patch_pixels;        /* p: pixels sampled from each frame's region (default 64) */
  int min_frames;          /* f must reach this before learning (default 30) */
  double min_chroma;       /* pixels less saturated than this are skipped as grey (0.05) */
  unsigned seed;           /* pixel sampling and EM initialisation seed */
  cs_log_fn log;           /* optional progress callback (NULL: silent) */
  void *log_data;
} cs_learn_config;

void cs_learn_config_default (cs_learn_config *cfg);

typedef struct cs_learner cs_learner;

cs_status cs_learner_create (const cs_learn_config *cfg, cs_learner **out);
void cs_learner_destroy (cs_learner *l);
/* Samples cfg.patch_pixels pixels of `region` (full-frame, clipped) of img as one row
 * of H. Frames whose region holds too few chromatic pixels are skipped: returns
 * CS_ERR_NODATA (not fatal). */
cs_status cs_learner_add_frame (cs_learner *l, const cs_image *img, cs_rect region);
/* Same, from explicit pixels: `rgb` holds n RGB triplets (n ≥ patch_pixels). */
cs_status cs_learner_add_pixels (cs_learner *l, const uint8_t *rgb, int n);
int cs_learner_frames (const cs_learner *l);
/* SVD + EM: fills *model. CS_ERR_NODATA before min_frames frames. */
cs_status cs_learner_finish (cs_learner *l, cs_model *model);

/* Model file (text, versioned; format documented in lib/model/README or model.c).
 * On failure *errmsg (if non-NULL) receives a malloc'd message naming the file, the
 * line and the problem; the caller frees it. */
cs_status cs_model_save (const cs_model *m, const char *path, char **errmsg);
cs_status cs_model_load (const char *path, cs_model *m, char **errmsg);
/* Same from/to memory (used by tests and fuzzers). */
cs_status cs_model_parse (const char *text, size_t len, cs_model *m, char **errmsg);
/* Checks internal consistency (sizes, finite values, SPD covariances, weights). */
cs_status cs_model_validate (const cs_model *m);

/* Online update (section 2.2.3, eq. 13). Given the nominal colour (l1,l2,l3) and
 * covariance of a patch taken inside the fitted target, decide whether it is a new
 * lighting condition: if h_n is far (Mahalanobis > cfg threshold) from every known
 * condition and physically plausible (q_e = h_n·R⁻¹ reproduces h_n through σ̄ within
 * tolerance and the chroma is target-like), it replaces the least used condition,
 * whose probability is set to the mean of the others. Returns the index replaced
 * through *replaced (−1 if no update was made). */
typedef struct {
  double novelty_mahal;    /* min Mahalanobis distance² to count as new (default 9) */
  double plausibility;     /* max reconstruction error ‖h_n − q_eᵀσ̄‖ (default 0.08) */
  double cov_floor;        /* floor added to a new condition's covariance (1e-4) */
} cs_update_config;

void cs_update_config_default (cs_update_config *cfg);
cs_status cs_model_update (cs_model *m, const cs_update_config *cfg,
    const double h_n[3], const double cov[2][2], double chroma_mean, double chroma_var,
    int *replaced);

#ifdef __cplusplus
}
#endif
#endif
