/* colorservo — per-pixel Bayesian colour classification under varying light
 * (paper section 2.2.2, eq. 10–12).
 *
 * For a pixel x of colour h (l1l2l3, eq. 2, in the chart z = (l1, l3)) with chroma
 * magnitude c (colour.h), and the model's lighting conditions l = 1..N_LS
 * (model.h), the classifier evaluates
 *
 *   p(h | l)   = N(z; z_N(l), Σ_h(l)) · N(c; c̄(l), var_c(l))              (eq. 12)
 *       the measurement likelihood around the nominal colour h_N(l). We use the
 *       normalised Gaussian exp(−½ d²) / (2π √|Σ|); eq. 12 as printed drops the ½
 *       and writes the constant as (2π/|Σ|)^(−3/2), which is not a density in 2-D.
 *       The chroma factor is the chroma cue (config `use_chroma`).
 *       Measurement noise (config `noise_sigma` > 0): the colour's own sensor
 *       noise, propagated through eq. 2 to first order (Gevers & Stokman), widens
 *       the likelihood: for a colour (R, G, B) with per-channel variance
 *       σ²(x) = noise_sigma² · (x/128)^(−2·noise_exponent) + w²/12 (w = the RGB
 *       table's bin width, its quantisation noise),
 *         Σ_noise(RGB) = J · diag(σ²(R), σ²(G), σ²(B)) · Jᵀ,
 *       J = ∂(l1, l3, c)/∂(R, G, B) (cs_l1l2l3_jacobian, colour.h). The learned
 *       Σ_h (here ⊕ var_c(l) with the chroma cue) already holds the learning
 *       frames' noise, so the noise widens it only where it exceeds it: with
 *       Σ_h = L Lᵀ and L⁻¹ Σ_noise L⁻ᵀ = U diag(λ_k) Uᵀ,
 *         Σ(RGB, l) = L U diag(max(1, λ_k)) Uᵀ Lᵀ     (Σ_h ≤ Σ ≤ Σ_h + Σ_noise)
 *         p(h | l) = N((z, c); (z_N(l), c̄(l)), Σ(RGB, l))
 *       (a 3-D Gaussian with the chroma cue, 2-D in z without), with its own
 *       inverse and normaliser per colour. Dark colours, whose l1l2l3 is
 *       noise-bound (σ_l ∝ σ/D), get broad likelihoods instead of being rejected
 *       by a covariance learned at brighter levels, while colours at the learning
 *       level keep (nearly) Σ_h; the gate below uses the same covariance. At a tie
 *       of two channels (the sign of their difference is noise) the two one-sided
 *       propagations are averaged.
 *       The σ in use is the config's, or (CS_CLASSIFY_NOISE_FROM_MODEL, the
 *       default) the model's `noise_sigma`, calibrated on the learning camera's
 *       labelled images (noise.h "Calibration"; compressed video's colour errors
 *       exceed its sensor noise), else 2.4.
 *   π_l(x)     ∝ p(q_e | l) · p(l | x)                                     (eq. 11)
 *       p(q_e|l) is the condition weight of the model, p(l|x) the illumination map.
 *   T(h, x)    = max_l  p(h | l) · π_l(x) / max_k π_k(x)                   (eq. 10)
 *       the MAP over lighting conditions. Dividing by max_k π_k keeps T a density of
 *       the target's colour under the locally most plausible light: with a uniform
 *       map T is the likelihood under the best-fitting condition, and the map can
 *       only *lower* conditions that are implausible at x. l̂(x) is the argmax.
 *   B(h)       = background density of z (and c) in the same chart: a running,
 *       quantised histogram (64×64 chart bins × 32 chroma bins) of the processed
 *       window of previous frames, plus a uniform floor: a prior pseudo-count for
 *       background colours not seen yet, worth τ = 30 frames of histogram, so it
 *       falls as the histogram fills: bg_floor · τ/(τ + k) on the k-th frame after
 *       a reset, never below `bg_floor_min` (a broad, noise-widened likelihood
 *       at a dark colour, peak ~10¹–10², can then beat the floor once the scene's
 *       background is known, while a new look-alike on the first frames cannot). Only
 *       pixels outside the target zone teach it, each with weight 1 − posterior:
 *       the zone is the group of map cells holding the densest block of target
 *       pixels (grown over cells at least half as full as the fullest, dilated by
 *       one cell), so the target never learns itself as background. Detected
 *       pixels (posterior ≥ threshold) outside the zone teach only when the zone
 *       is clearly the target: it holds at least 0.7 of the frame's target pixels,
 *       or the frame is implausible (below). A frame with no target pixel only
 *       decays the histogram (an undetected target may be what fills the window);
 *       a frame whose target pixels exceed `max_target_fraction` of the window
 *       (implausible: a broad model, a target-coloured scene) teaches with every
 *       pixel outside the zone. The first frame (and the first after a reset) has
 *       only the floor. One target is assumed: a second object of the target's
 *       colour beside a dominant target is learned as background and lowers the
 *       posterior of that colour, which is what its presence means for a
 *       single-target tracker.
 *       Except the model's core: pixels whose histogram bin lies within
 *       Mahalanobis² `core_gate` of a principal condition never teach it (below).
 *   p(o)       = target prior: the previous frame's target fraction in the processed
 *       window, never below `p_o_floor` (so one all-miss frame cannot stop the
 *       detection for good) and never above 1 − p_o_floor.
 *   posterior  p(target | h, x) = p(o)·T / (p(o)·T + (1 − p(o))·B)
 *   decision   mask = 255 where posterior ≥ threshold.
 *
 * Stability. The posterior feeds back through p(o) (next frame's prior) and B (what
 * the background histogram learns), and on its own that loop collapses: a partly
 * missed target (a ring, a small target away from the densest cells) teaches its
 * own colours as background, so the next frame misses more. Three rules bound it:
 *   - the model's core — the bins within Mahalanobis² core_gate of a principal
 *     condition (weight ≥ 0.1 of the largest) — never teaches the background, so
 *     B at a core colour is the floor alone;
 *   - the floor never exceeds p_o_floor/(1 − p_o_floor) · (1 − t)/t · T_core, T_core
 *     the least T on the core boundary (uniform map), so at any p(o) ≥ p_o_floor a
 *     core colour has posterior ≥ t;
 *   - a detected pixel teaches only beside a dominant zone (B(h) above). Under a
 *     light the model never saw, the target's colours leave the core while some
 *     look-alikes' enter it; the densest block is then often a look-alike (a small
 *     target beside larger patches), the target lies outside the zone, and its
 *     detected pixels, teaching with weight 1 − posterior, drove it out within a
 *     few frames (figures: docs/detection-experiments.md). Now a detected colour
 *     loses its posterior only through pixels of that colour the scene shows as
 *     not target, or beside a zone that holds most of the target pixels, where the
 *     other detections are taken for look-alikes.
 * So a target whose colours lie in the core is found in every frame it is visible,
 * whatever earlier frames did, and one outside it is not driven out by its own
 * detections unless a look-alike holds most of the frame's target pixels; the
 * feedback acts on the rest of the likelihood (rim, shading,
 * blended colours), where look-alikes are lowered as before. The price: a
 * look-alike of the core colour is not suppressed by B, nor is a detected one
 * beside a doubtful zone — the blob stage (shape, size) and the search window pick
 * the target among such components (figures: docs/detection-experiments.md).
 *
 * Achromatic pixels (|R−G|+|R−B|+|G−B| < `achromatic` 8-bit counts) are never
 * target (posterior 0, light −1). With `noise_sigma` > 0 a colour is also
 * achromatic when D is below 2.5 σ_D, its own noise (σ_D² = Σ_k (∂D/∂k)² σ²(k),
 * the channel variances below): at dark levels the hue of a near-grey colour is
 * noise (the fixed threshold of 12 counts is the same 2.5 σ_D at σ = 2). Measured
 * on the simulator after a lights-off to 30 % ambient: 3 σ_D instead cut the
 * window's false positives 139 → 34 px but also the ball's dark rim, and the
 * closed loop's distance error rose from 2.3–2.6 % to 7.5–9.4 %.
 *
 * Illumination map p(l | x). The frame is divided into cells of `map_cell` pixels;
 * each cell holds a distribution over the N_LS conditions, uniform at start.
 * Voting (section 2.2.2): after a frame, in every cell with V > 0 target pixels of
 * which v_l had l̂ = l, p(l|cell) ← (1 − map_rate)·p(l|cell) + map_rate·v_l / V,
 * which raises the used condition and lowers the others (the sum stays 1). Every
 * frame, every cell also decays toward uniform: p ← (1 − map_decay)·p + map_decay/N.
 * The map is attached to the scene, not to the sensor: when the camera moves, the
 * caller calls cs_classifier_shift_map() with the image motion the pan-tilt command
 * causes (pixels the scene moves by in the image); the map is shifted by whole cells
 * (sub-cell motion is accumulated), and cells entering the frame start uniform.
 * Without shifts the decay makes a stale map fade instead of misleading.
 *
 * Speed. At create / set_model time the classifier tabulates, for every colour of
 * a (lut_bits)³ quantised RGB cube (evaluated at the cell centre), whether it can be
 * the target at all (chromatic and within Mahalanobis² `gate` of some condition: a
 * 1-bit table, 32 KiB at 6 bits) and, for those candidates, p(h|l) of its four most
 * likely conditions and its histogram bin (32 bytes each). Conditions outside a
 * colour's best four are not evaluated for it (exact for N_LS ≤ 4). Per frame, pass 1
 * tests one table bit per pixel, pass 2 evaluates only the candidates (where ρ of a
 * colour's most likely condition is 1, as in cells whose map was never voted, its
 * other conditions are not read). Both go 8 pixels per step with AVX2 gathers of
 * the table, the map and the histogram, 16 with AVX-512 (F, BW, VBMI, VPOPCNTDQ:
 * lib/colour/classify_avx512.c), where the CPU has them. The AVX-512 pass 1 first
 * looks each group of 16 pixels up in a 512-bit table of 32×32×32 RGB cubes that
 * hold a candidate (one register, a byte permute): a group in none skips the
 * table's gather. Where the CPU gathers faster 8 at a time, the AVX2 pass 1 is
 * faster in clutter: on an AVX-512 CPU the classifier times its frames with each and
 * runs the faster (classify.c choose_phase1; the results are the same either way;
 * figures in README, "The elements at the speed of the library"). Where the last
 * call found candidates in more than 1/32 of its pixels (clutter), a frame's rows
 * take one fused AVX-512 pass instead: each group of 16 pixels is tested, evaluated
 * and written whole; and in cells whose map is still uniform (never voted, the bulk
 * of a cluttered frame) a candidate's result is read from a per-call table of every
 * candidate colour's posterior under that map: its MAP term is fixed with the tables,
 * the call adds the histogram and p(o). The background update counts each row's
 * candidates per map cell (no cell word per pixel) and tests the zone once a cell;
 * with many candidates per bin it adds without testing for a bin's first touch and
 * scans the bins the candidate colours fall in afterwards (CS_TEACH=scan / test
 * forces either). The histogram keeps the candidate colours' bins side by side (on
 * bench/element's models they are 1 322 and 1 628 of 131 072 bins: a few cache
 * lines, not one each); a table rebuild moves its state with them. The fused pass reads a
 * candidate's table words in 64-bit pairs. The vector paths give bit-identical
 * results to the scalar ones (tests/colour/test-classify-ref.c); setting the
 * environment variable CS_NO_AVX512 (any value) before cs_classifier_create keeps
 * that classifier on AVX2, CS_NO_AVX2 on the scalar paths, CS_DENSE=always puts every
 * call with a mask on the fused pass but a window of at most a quarter of the frame,
 * CS_DENSE=never none (for tests and benchmarks). A call on at most a quarter of the
 * frame (a search window) lists the target colours it met, and the next call
 * prefetches their table entries at once: from memory, a window's cost is the latency
 * of those few hundred scattered entries, not their number (bench/window).
 * Each call clears the roi's rows of its planes and writes the candidates. With
 * retain_outputs a caller that keeps the planes between calls (colorclassify) skips
 * the clearing of rows the last call left without a candidate: those already hold
 * prob 0, mask 0, light −1. The flags hold for the same planes, stride and roi
 * columns; other planes or columns are cleared whole. The caller reports its own
 * writes (cs_classifier_outputs_changed); the growth reports its own. Clearing was
 * most of a sparse frame's cost at live rates, when the planes have left the caches
 * between frames (README, "The elements at the speed of the library").
 * Colours outside the gate get posterior 0 (their likelihood is below e^(−gate/2) of
 * the peak). Against OpenCV cvtColor(RGB2HSV) + inRange on the same frames
 * (bench/classify: rendered 1080p scenes and the RoboCup stills; bench/element): see
 * README, "The elements at the speed of the library". Noise propagation
 * (noise_sigma > 0) costs at table build time (measured, 10 conditions, 6 bits, same run: 10 ms → 63–66 ms, 5.9–6.3×; 2
 * conditions ~4 → 17–32 ms) and adds candidate colours near the learned ones (table
 * colours: 10-condition synthetic model 28.5k → 35.3k, the simulator's 2-condition
 * model 63.6k → 72.1k); per frame it is unchanged on lit scenes (0.88–0.90×) and
 * 1.9× on a 10× dimmer 1080p frame (108k → 195k candidate pixels).
 * Density scale. T is a density over (l1, l3, c); `bg_floor`, `bg_floor_min` are relative to the
 * uniform density 2 of that domain. A broad model (e.g. learned from small, noisy
 * real patches, peak density ~10²) needs a lower floor (~0.1), or its posterior stays
 * below 0.5 wherever p(o) is small; a tight one (~10⁴) works with the default 1.
 * One classifier is not thread-safe; distinct classifiers are independent.
 */
#ifndef COLORSERVO_CLASSIFY_H
#define COLORSERVO_CLASSIFY_H

#include "colorservo/common.h"
#include "colorservo/model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double threshold;    /* posterior decision threshold, 0 < t < 1 (default 0.5) */
  double p_o_floor;    /* least target prior p(o), 0 < f ≤ 0.5 (default 0.01) */
  double p_o_initial;  /* p(o) before the first frame, f ≤ p ≤ 1 − f (default 0.05) */
  int map_cell;        /* illumination-map cell size, pixels, 4..1024 (default 32) */
  double map_rate;     /* voting rate η of the map, 0..1 (default 0.2) */
  double map_decay;    /* per-frame decay of the map toward uniform, 0..1 (0.01) */
  double achromatic;   /* achromatic threshold on |R−G|+|R−B|+|G−B|, 8-bit counts,
                          0..510 (default CS_ACHROMATIC_DEFAULT = 12) */
  double gate;         /* Mahalanobis² beyond which a colour is never target,
                          1..400 (default 25) */
  double bg_floor;     /* background density floor on the first frame after a reset,
                          as a multiple of the uniform density over the (l1, l3, c)
                          domain, > 0 (default 1) */
  double bg_rate;      /* running background histogram update rate, 0 < r ≤ 1
                          (default 0.3) */
  int lut_bits;        /* bits per channel of the RGB table, 4..7 (default 6:
                          256 KiB index bits + 1 MiB index) */
  bool use_chroma;     /* include the chroma cue in p(h|l) (default true) */
  double max_target_fraction; /* a frame whose target pixels exceed this fraction of
                          the window is not trusted to locate the target: all its
                          pixels teach the background; 0 < f ≤ 1 (default 0.5) */
  double bg_floor_min; /* the floor falls as the background histogram fills:
                          bg_floor / (1 + k) on the k-th frame after a reset, never
                          below this (same units; values above bg_floor act as
                          bg_floor), > 0 (default 0.1) */
  double noise_sigma;  /* sensor noise σ in 8-bit code values at mid-grey (code 128),
                          per channel, 0..64; 0 = no noise propagation (p(h|l) uses
                          Σ_h alone). Default CS_CLASSIFY_NOISE_FROM_MODEL: the
                          model's σ (model.h noise_sigma: calibrated on labelled
                          images or measured on the learning frames) when it has
                          one, else CS_CLASSIFY_NOISE_SIGMA_DEFAULT = 2.4, the
                          simulator's noise model (scene.h defaults) at code 128 */
  double noise_exponent; /* how σ grows toward black in code values:
                          σ(x) = noise_sigma · (max(x, 8) / 128)^(−noise_exponent)
                          for a channel value x (8-bit); 0..2. 0 = the same σ at
                          every level; a sensor whose noise is constant in linear
                          light behind a gamma-γ encoding has γ − 1 (1.2 at 2.2),
                          pure shot noise γ/2 − 1 (≈ 0). Default
                          CS_CLASSIFY_NOISE_FROM_MODEL: the model's (model.h
                          noise_exponent) when its noise_sigma > 0, else
                          CS_CLASSIFY_NOISE_EXPONENT_DEFAULT = 0.7, the simulator's
                          shot + read noise behind gamma 2.2 fitted over codes 16..128
                          (σ 10 at code 16, 2.4 at code 128). Measured: a camera whose
                          noise is constant in code values (exponent 0) left at 0.7
                          lost the dim half of a ball under a lamp turned off
                          (tests/interop/pelco_d_head_loop.py: centre 2.2–2.4 px off,
                          RMS centring 1.2–1.7 % of the width against 0.34–0.35) */
  double core_gate;    /* the model's core (see "Stability"): Mahalanobis² under
                          a principal condition within which a colour never teaches
                          the background and the floor keeps it target at p_o_floor;
                          0 ≤ core_gate ≤ gate, 0 = no core (default
                          CS_CLASSIFY_CORE_GATE_DEFAULT = 4, i.e. 2 σ) */
  double grow_ratio;   /* the weak decision of cs_classifier_grow (see "Growth"):
                          the noise σ in use divided by this, 1..100; 0 = none
                          (cs_classifier_grow then grows nothing). Default
                          CS_CLASSIFY_GROW_RATIO_DEFAULT = 3 */
  bool retain_outputs; /* the caller keeps prob, mask and light as the last call left
                          them, and reports any change it makes with
                          cs_classifier_outputs_changed: rows the last call left
                          cleared (no candidate) are then not cleared again (see
                          "Speed"). Default false: every call writes every roi pixel */
} cs_classifier_config;

#define CS_CLASSIFY_CORE_GATE_DEFAULT 4.0
#define CS_CLASSIFY_NOISE_SIGMA_DEFAULT 2.4
#define CS_CLASSIFY_NOISE_FROM_MODEL (-1.0)
#define CS_CLASSIFY_NOISE_EXPONENT_DEFAULT CS_MODEL_NOISE_EXPONENT_DEFAULT
#define CS_CLASSIFY_GROW_RATIO_DEFAULT 3.0

/* Fills *cfg with the defaults above. */
void cs_classifier_config_default (cs_classifier_config *cfg);

/* Per-frame results of cs_classifier_run. */
typedef struct {
  double p_o;            /* the target prior used for this frame */
  double p_o_next;       /* the prior the next frame will use */
  long n_pixels;         /* pixels processed (clipped roi area) */
  long n_candidates;     /* pixels whose colour passed the table gate */
  long n_target;         /* pixels with posterior ≥ threshold */
  int n_conditions;      /* N_LS of the model */
  long votes[CS_MODEL_MAX_CONDITIONS]; /* target pixels per most likely condition */
  int best_condition;    /* condition with most votes, −1 if no target pixel */
  cs_rect roi;           /* the region actually processed (roi clipped) */
  cs_rect target_bbox;   /* bounding box of the target pixels, frame coordinates
                            ({0, 0, 0, 0} when n_target is 0): where the mask can be
                            non-zero (tight when mask is written; without a mask its
                            width spans those rows' candidates) */
  /* Moments of the target pixels, in frame coordinates (computed as they are
   * classified, at no extra pass): centroid, and central second moments (px²:
   * variances along x and y, covariance). NaN when n_target is 0. A window
   * predictor needs no more (lib/window: centre and spread σ = √var). */
  double target_cx, target_cy;
  double target_var_x, target_var_y, target_cov_xy;
} cs_classify_stats;

typedef struct cs_classifier cs_classifier;

/* Creates a classifier for `model` (copied: the caller may free or change its model
 * afterwards; call cs_classifier_set_model to apply changes). cfg NULL = defaults.
 * Returns CS_ERR_ARG for NULL model/out, a configuration value outside its range
 * or NaN, or a model with 0 (or > CS_MODEL_MAX_CONDITIONS) conditions, non-finite
 * values, a covariance that is not symmetric positive definite, a negative chroma
 * variance, or weights that are negative or all zero. CS_ERR_NOMEM on allocation
 * failure. *out is NULL on failure. */
cs_status cs_classifier_create (const cs_model *model, const cs_classifier_config *cfg,
    cs_classifier **out);

/* Frees everything; NULL is a no-op. */
void cs_classifier_destroy (cs_classifier *cls);

/* Forgets the scene state: illumination map back to uniform, p(o) back to
 * p_o_initial, background histogram emptied. The model and tables are kept. */
void cs_classifier_reset (cs_classifier *cls);

/* Replaces the model (e.g. after an online update, eq. 13) and rebuilds the tables.
 * If the number of conditions is unchanged the illumination map is kept (a replaced
 * condition's map entries are the caller's concern: the map keeps its old votes);
 * otherwise the map is reset to uniform. Same model checks as _create; on error the
 * classifier keeps its previous model. */
cs_status cs_classifier_set_model (cs_classifier *cls, const cs_model *model);

/* Classifies the pixels of `roi` (full-frame coordinates, clipped to the image) of
 * img (any cs_pixfmt). Output buffers are full-frame sized (img->height rows of
 * out_stride bytes, out_stride ≥ img->width) and are written ONLY inside the
 * clipped roi; everything outside is left untouched. Each output may be NULL:
 *   prob  — posterior p(target | h, x) · 255, rounded
 *   mask  — 255 where posterior ≥ threshold, else 0
 *   light — l̂ (0..N_LS−1) for target pixels, −1 for the others
 * stats (may be NULL) receives the per-frame figures. Updates the illumination map
 * (voting + decay), the background histogram and p(o) for the next frame.
 * The illumination map is sized from the first frame; a frame of another size
 * resets the scene state (as _reset) before it is processed.
 * CS_ERR_ARG for NULL cls/img, an invalid image (cs_image_validate), out_stride <
 * width while an output is given, or a roi that is empty or entirely outside the
 * frame. CS_ERR_UNSUPPORTED for images wider than 65535 pixels. */
cs_status cs_classifier_run (cs_classifier *cls, const cs_image *img, cs_rect roi,
    uint8_t *prob, uint8_t *mask, int8_t *light, int out_stride,
    cs_classify_stats *stats);

/* Where the last call's mask holds its target pixels, row by row: rows[i] for the
 * frame row roi.y + i of that call's (clipped) roi, i < n ≤ roi.height, the columns
 * (frame coordinates) from the row's first to one past its last target pixel, empty
 * (0, 0) for a row without one (without a mask, a row's span covers its candidates).
 * Their bounding box is cs_classify_stats.target_bbox. What the call wrote, not what
 * the caller or cs_classifier_grow changed since. For the blob stage (blob.h
 * cs_blob_find_spans), so that it reads only those columns. CS_ERR_ARG for NULL cls
 * or rows, before the first call, or n outside 0 .. roi.height. */
cs_status cs_classifier_target_spans (const cs_classifier *cls, cs_span *rows, int n);

/* With retain_outputs: rows r.y .. r.y + r.height − 1 of the output planes were
 * changed by the caller since the last call (e.g. a mask decided again at another
 * threshold), so the next call writes them whole. cs_classifier_grow reports its own
 * writes. No effect without retain_outputs, for NULL cls or an empty r. */
void cs_classifier_outputs_changed (cs_classifier *cls, cs_rect r);

/* Growth: the target's outline into its weakly coloured part. With a calibrated
 * colour noise (noise.h) the decision keeps a ball's well-lit, well-coloured half and
 * drops its shaded half with the dark, weakly coloured clutter of the scene: the
 * target component is a half disc, or a speck at the top of a small ball. The weak
 * decision is this classifier's posterior (same p(o), map, background histogram and
 * threshold, the last call's) under the noise σ in use divided by grow_ratio: the
 * likelihood is narrower, but the achromatic rule (D < 2.5 σ_D) lets darker colours
 * through. From the non-zero mask pixels inside `seed` (frame coordinates; the
 * blob stage's target component, blob.h cs_blob_grow_target) the mask grows over
 * 8-connected pixels that pass the weak decision (or are in the mask already: a
 * component it reaches joins and grows too), within `seed` widened by its
 * larger side on every side (a shaded half lies within one diameter of the lit one;
 * clutter does not grow without bound) and within the last cs_classifier_run call's
 * roi. Grown pixels get mask 255 and prob the weak posterior (·255). The other
 * pixels, and the classifier's state, are unchanged. mask and prob are the last
 * call's outputs (frame layout, `stride`; prob may be NULL); img its image.
 * *grown (may be NULL): the box of the seed pixels and the grown ones ({0,0,0,0}
 * without seeds); returns the number of pixels grown in *n (may be NULL).
 * The weak decision's table is built by the first call after create, set_model or
 * a change of the colour-constancy gains (as long as the classifier's own build,
 * "Speed"); a classifier that never grows never builds it.
 * CS_ERR_ARG for NULL cls, img or mask, or stride < width; CS_ERR_STATE before the
 * first call, or with an image of another size; CS_ERR_NOMEM. Figures (RoboCup):
 * docs/detection-experiments.md. */
cs_status cs_classifier_grow (cs_classifier *cls, const cs_image *img, cs_rect seed,
    uint8_t *prob, uint8_t *mask, int stride, cs_rect *grown, long *n);

/* Colour constancy for light the model never saw (von Kries on the learned
 * conditions). illum is the scene's light as the camera sees it, estimated by the
 * same estimator the learner used (cs_illum_grey_edge over the whole frame with
 * cs_illum_grey_edge_step and CS_LEARN_ILLUM_P, model.h); with the model's learning
 * light e_0 (cs_model.illum) the classifier evaluates every colour x as
 *   x' = diag(g) · x,   g_c = (e_0,c / e_c) / (Π_k e_0,k / e_k)^(1/3)
 * i.e. as it would look under the learning light at the same brightness (a
 * diagonal gain in linear light is a diagonal gain of gamma-encoded values too).
 * Gains are clamped to [1/4, 4]. The colour table is rebuilt (build cost, see
 * "Speed") only when a gain moved by more than 3 % from the table's, so a steady
 * light costs nothing per frame. The background histogram and the map are kept
 * (the histogram lives in the corrected colours). NULL illum, or a model without a
 * learning light (illum all 0), restores g = 1. CS_ERR_ARG for a NULL classifier or
 * a non-positive or non-finite illum; CS_ERR_NOMEM (the classifier unchanged). */
cs_status cs_classifier_set_illuminant (cs_classifier *cls, const double illum[3]);
/* The gains in use (1, 1, 1 without colour constancy). */
void cs_classifier_get_gains (const cs_classifier *cls, double gain[3]);

/* Moves the illumination map with the scene: the scene moved by (dx, dy) pixels in
 * the image (e.g. −focal·Δpan for a pan step). Whole cells are shifted, the rest is
 * carried to the next call; cells that enter are uniform. CS_ERR_ARG on NULL or
 * non-finite values. A no-op (CS_OK) before the first frame. */
cs_status cs_classifier_shift_map (cs_classifier *cls, double dx, double dy);

/* Illumination-map geometry: *cols × *rows cells of *cell pixels (any pointer may be
 * NULL). CS_ERR_STATE before the first frame. */
cs_status cs_classifier_map_size (const cs_classifier *cls, int *cols, int *rows,
    int *cell);

/* Copies the map into out (cols · rows · N_LS floats, index
 * (row · cols + col) · N_LS + l, each cell sums to 1); n_out is the capacity in
 * floats. CS_ERR_STATE before the first frame, CS_ERR_ARG if out is NULL or too
 * small. */
cs_status cs_classifier_get_map (const cs_classifier *cls, float *out, size_t n_out);

/* p(l | x) for the cell holding pixel (x, y) (clamped into the frame): p[N_LS].
 * CS_ERR_STATE before the first frame. */
cs_status cs_classifier_map_at (const cs_classifier *cls, int x, int y, float *p);

/* The target prior the next frame will use. */
double cs_classifier_p_o (const cs_classifier *cls);

/* Whether the classifier takes the colour (r, g, b) (8-bit) as achromatic, so never
 * as target whatever the model: the rule of "Achromatic pixels" above (D below
 * `achromatic`, or with noise_sigma > 0 below 2.5 σ_D) as the tables apply it, at the
 * colour's table bin and through the colour constancy's gains. False for NULL. With a
 * calibrated σ far above the sensor's noise this is a saturation floor: a pale
 * target's colours fall under it (docs/detection-experiments.md). */
bool cs_classifier_is_achromatic (const cs_classifier *cls, uint8_t r, uint8_t g,
    uint8_t b);

/* The background density B(h) the posterior of the colour (r, g, b) (8-bit) takes
 * now: the running histogram of the colour's bin, per unit volume of the bins, plus
 * the floor (B(h) above, "Posterior"); the posterior's denominator is p(o)·L +
 * (1 − p(o))·B. Negative for a colour that is never a candidate (achromatic or
 * outside every condition's gate: it has no posterior) and for NULL. */
double cs_classifier_background (const cs_classifier *cls, uint8_t r, uint8_t g,
    uint8_t b);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_CLASSIFY_H */
