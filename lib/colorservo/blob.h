/* colorservo — the blob stage: from a classified mask to one target record.
 *
 * Paper: end of section 2.2.2 (falsely classified pixels are removed by erosion and
 * dilation of the binary image), section 3.6 and Fig. 16 (the target's image radius is
 * measured by a fast ellipse fit, ref. [32] = Fitzgibbon, Pilu & Fisher, "Direct least
 * square fitting of ellipses", 1999, or by a slower, more precise circle fit), section
 * 2.2.3 (the model updater takes a random patch inside the fitted circle/ellipse).
 *
 * Pipeline of cs_blob_find():
 *  1. binarise the mask (non-zero = target), morphological opening (erosion then
 *     dilation, removes isolated false positives) then closing (dilation then erosion,
 *     fills pin holes), both with a disc of the configured radius;
 *  2. 8-connected components; those smaller than min_area are dropped, the
 *     max_components largest are considered (equal areas: the component whose first
 *     pixel comes first in raster order);
 *  3. the target component is the one that looks most like one target:
 *       score = mean posterior × (roundness · fill)² × ln(1 + area)
 *     with roundness = min(1, aspect / CS_BLOB_ROUND_ASPECT), aspect = √(λmin/λmax)
 *     of its pixel covariance, and fill = min(1, area / (4π √det Σ)) (1 for a
 *     filled disc or ellipse, less for ragged or hollow shapes): a round,
 *     well-filled, confident blob beats a larger irregular region of target-like
 *     colour (a lit wall, a shirt), and ln(area) prefers a ball to the speckle
 *     around it. Roundness saturates at the aspect of a half disc (√(1/4 −
 *     16/(9π²)) / (1/2) = 0.53; its fill is 0.95): a ball lit from above whose
 *     shaded half the classifier drops (a model with a calibrated colour noise,
 *     noise.h) is as round as a whole one, while stripes and edges (aspect < 0.3)
 *     still lose (figures: docs/detection-experiments.md). A component that
 *     fills more than CS_BLOB_BOX_FILL of its bounding box (both sides ≥ 8 px) is
 *     a rectangle (a patch, a panel): a disc fills π/4 of its box, so does a half
 *     disc, and a disc cut by one straight edge at most 0.85, while the moments
 *     above take a rectangle for a disc (aspect ≥ 0.5 saturates, fill 12/4π =
 *     0.955). Its score is multiplied by k², k falling linearly from 1 at
 *     CS_BLOB_BOX_FILL to 0.1 at a full box; a component touching two adjacent
 *     sides of the support (the corner piece of a larger ball) is exempt. When a
 *     predicted point is given: with a gate, the component within it of the
 *     largest score × exp(−2 (d / gate)²), d its centroid's distance to the point
 *     (so a speck next to the prediction does not beat the target a little farther
 *     off); without a gate, the nearest;
 *  4. moments of the component: area m00, centroid (m10/m00, m01/m00), standard
 *     deviations sigma_x = sqrt(mu20/m00), sigma_y = sqrt(mu02/m00), bounding box;
 *  5. boundary: the crack-edge points (midpoints between a pixel of the hole-filled
 *     component and each background 4-neighbour), i.e. the digitised outline at
 *     sub-pixel position, so a disc of radius R gives points at distance ≈ R;
 *  6. ellipse fit: direct least squares (Fitzgibbon [32]): minimise ‖D a‖² subject to
 *     aᵀ C a = 4ac − b² = 1 for the conic a x² + b xy + c y² + d x + e y + f = 0,
 *     solved as the generalised eigenproblem S a = λ C a (S = DᵀD), numerically
 *     stabilised as Halíř & Flusser (1998). Cost O(n) in boundary points n, one 3×3
 *     eigenproblem: ≈ 7 µs for 400 points (measured by tests/blob, a shared machine);
 *  7. circle fit: algebraic Kåsa fit (x² + y² + D x + E y + F = 0, linear LS) for a
 *     start, RANSAC over random point triples (circle through three points, inliers
 *     within max(1 px, 3 % of r); equal inlier counts: the smaller residual sum),
 *     then a geometric fit (Gauss–Newton on Σ (‖p_i − c‖ − r)² over the inliers,
 *     re-trimmed each iteration). Robust to occlusions and boundary clutter, cost
 *     O(iterations · n): ≈ 0.08–0.11 ms for 400 points and 200 RANSAC iterations
 *     (residuals 4 at a time with AVX2; CS_NO_AVX2 set: the scalar path, same
 *     results), ~12× the ellipse fit — the paper's "slower, more precise" option. A
 *     whole cs_blob_find() on a 240×200 mask with a r = 50 disc and 5 % salt and
 *     pepper takes ≈ 0.24–0.37 ms with the ellipse only, ≈ 0.31–0.38 ms with both
 *     fits (tests/blob); a r = 180 ball on a 1920×1080 mask, within the classifier's
 *     box, ≈ 0.7–0.8 ms with both (its outline's 1 440 points).
 *
 * Cost. Steps 1–2 run on the mask's runs of non-zero pixels (per row, maximal
 * [x0, x1) intervals): one read of the mask skipping zero bytes 32 at a time, then
 * erosion, dilation (per output row the 2r+1 neighbouring rows' runs, shrunk or
 * grown by the disc's row half-widths, intersected or merged) and components (runs
 * of neighbouring rows that overlap with one pixel of slack are 8-connected,
 * union-find) whose cost is proportional to the number of runs, i.e. to the
 * candidates' outline, not to the roi's area. The results are those of OpenCV's
 * morphologyEx (MORPH_ELLIPSE disc, default borders: outside counts as foreground
 * for erosion, background for dilation) and connectedComponentsWithStats over the
 * whole roi, which cfg.dense runs instead (tests/blob checks both agree on random
 * masks). Steps 4–5 work in the chosen component's bounding box only.
 *
 * Coordinates: the mask (and posterior) passed in covers `roi` of a frame_w×frame_h
 * frame: mask[0] is full-frame pixel (roi.x, roi.y). The target record is always in
 * full-frame pixels (pixel centres at integer coordinates).
 */
#ifndef COLORSERVO_BLOB_H
#define COLORSERVO_BLOB_H

#include "colorservo/classify.h"
#include "colorservo/common.h"
#include "colorservo/target.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The aspect (√(λmin/λmax)) from which a component counts as round (step 3). */
#define CS_BLOB_ROUND_ASPECT 0.5
/* The share of its bounding box above which a component counts as a rectangle
 * (step 3). */
#define CS_BLOB_BOX_FILL 0.88

/* Which shape fits run (bit set). */
typedef enum {
  CS_BLOB_FIT_ELLIPSE = 1,   /* direct least-squares ellipse only (fast) */
  CS_BLOB_FIT_CIRCLE = 2,    /* robust circle only (slower, more precise) */
  CS_BLOB_FIT_BOTH = 3,      /* both: ellipse axes/angle and circle radius */
} cs_blob_fit;

typedef struct {
  int open_radius;       /* opening disc radius, px, 0..32 (0 = none; default 1) */
  int close_radius;      /* closing disc radius, px, 0..32 (0 = none; default 1) */
  int min_area;          /* smallest component kept, px, >= 1 (default 20) */
  int max_components;    /* largest components considered, 1..1024 (default 16) */
  cs_blob_fit fit;       /* default CS_BLOB_FIT_BOTH */
  double prefer_gate;    /* px: with a predicted point, components whose centroid is
                            farther than this are rejected; 0 = no gate (default 0) */
  int ransac_iterations; /* circle RANSAC triples, 1..100000 (default 200) */
  unsigned seed;         /* RANSAC seed; each call reseeds, so results are
                            reproducible frame by frame (default 1) */
  bool dense;            /* reference path: OpenCV morphology and components over
                            every pixel of the roi; the same results as the default
                            run-length path, slower (for tests and benchmarks;
                            default false) */
} cs_blob_config;

/* Fills *cfg with the defaults above. */
void cs_blob_config_default (cs_blob_config *cfg);

/* Checks a configuration: CS_OK or CS_ERR_ARG. */
cs_status cs_blob_config_validate (const cs_blob_config *cfg);

/* Details of the last cs_blob_find(), for diagnostics, tests and overlays. */
typedef struct {
  int n_components;          /* components passing min_area (after morphology) */
  double centroid_x, centroid_y; /* centroid of the target component, full-frame */
  bool ellipse_ok;           /* ellipse fit ran and produced a valid ellipse */
  double ellipse_cx, ellipse_cy, ellipse_major, ellipse_minor, ellipse_angle;
  bool circle_ok;            /* circle fit ran and produced a valid circle */
  double circle_cx, circle_cy, circle_r;
  double circle_inlier_ratio;  /* inliers / boundary points of the final circle */
  double circle_rms;         /* geometric RMS residual of the inliers, px */
  int n_boundary;            /* crack-edge points of the outline */
  double mean_posterior;     /* mean p(o|x) over the component, 0..1 (1: no prob) */
  double fill;               /* shape quality: area vs fitted area, 0..1 */
} cs_blob_detail;

typedef struct cs_blob cs_blob;

/* Creates a blob stage. cfg NULL = defaults. *out is owned by the caller
 * (cs_blob_destroy). CS_ERR_ARG for a bad cfg or NULL out, CS_ERR_NOMEM. */
cs_status cs_blob_create (const cs_blob_config *cfg, cs_blob **out);
void cs_blob_destroy (cs_blob *blob);
/* Replaces the configuration (CS_ERR_ARG if invalid; the old one is kept). */
cs_status cs_blob_set_config (cs_blob *blob, const cs_blob_config *cfg);
void cs_blob_get_config (const cs_blob *blob, cs_blob_config *cfg);

/* Finds the target in a classified mask.
 *  mask       roi.width × roi.height bytes, row pitch `stride`; non-zero = target.
 *             Read only; not modified.
 *  stride     bytes per row of mask and prob, >= roi.width.
 *  prob       NULL or the posterior p(o|x) as 0..255, same layout as mask; weights the
 *             component choice (posterior mass) and the confidence.
 *  roi        where the mask lies in the full frame; must lie inside
 *             [0, frame_w) × [0, frame_h) and be non-empty.
 *  prefer_xy  NULL, or a predicted centre {x, y} (full-frame px): pick the component
 *             nearest to it (see prefer_gate) instead of the heaviest one.
 *  out        the target record. When no component passes, *out = cs_target_lost()
 *             and the call still returns CS_OK. p_o and lighting are left for the
 *             caller (0 and −1 here).
 * Centre: the circle centre when the circle fit runs and succeeds, else the ellipse
 * centre, else the centroid. Radius: the circle radius, or sqrt(major·minor) when
 * only the ellipse runs. Axes: the ellipse's, or the circle radius twice when only the
 * circle runs (angle 0). Confidence = mean posterior × fill, fill = min(A, A_fit) /
 * max(A, A_fit) with A the component area and A_fit the fitted circle (or ellipse)
 * area.
 * Returns CS_OK, CS_ERR_ARG (NULL blob/mask/out, bad roi, stride < roi.width),
 * CS_ERR_NOMEM. */
cs_status cs_blob_find (cs_blob *blob, const uint8_t *mask, int stride,
    const uint8_t *prob, cs_rect roi, int frame_w, int frame_h,
    const double *prefer_xy, cs_target *out);

/* cs_blob_find() when every non-zero mask pixel of roi is known to lie in `support`
 * (full-frame; e.g. cs_classify_stats.target_bbox): the pixels of roi outside it are
 * taken as zero and not read, so the cost no longer depends on the roi's area. The
 * result is that of cs_blob_find() on the mask with those pixels zeroed; an empty
 * support (or one outside roi) gives *out = cs_target_lost () and CS_OK.
 * cs_blob_find() is this call with support = roi. Same errors, and CS_ERR_ARG for a
 * support of negative width or height. */
cs_status cs_blob_find_within (cs_blob *blob, const uint8_t *mask, int stride,
    const uint8_t *prob, cs_rect roi, cs_rect support, int frame_w, int frame_h,
    const double *prefer_xy, cs_target *out);

/* cs_blob_find() when the non-zero mask pixels of roi row i lie in rows[i] (frame
 * columns; i < roi.height; e.g. cs_classifier_target_spans): only those columns are
 * read, so the cost follows the target pixels' rows, not the box around them. The
 * result is that of cs_blob_find_within() with the spans' bounding box as support,
 * on the mask with the pixels outside the spans zeroed. Same errors as
 * cs_blob_find_within, and CS_ERR_ARG for NULL rows. */
cs_status cs_blob_find_spans (cs_blob *blob, const uint8_t *mask, int stride,
    const uint8_t *prob, cs_rect roi, const cs_span *rows, int frame_w, int frame_h,
    const double *prefer_xy, cs_target *out);

/* A target whose component fills at least this share of its fitted shape
 * (cs_blob_detail.fill) is not grown (step 8). */
#define CS_BLOB_GROW_FILL 0.9
/* The least speck a lost target grows from (step 8), px. */
#define CS_BLOB_SPECK_AREA 3

/* Step 8, growth: a target found on the classifier's decision (t, from this blob
 * stage's last cs_blob_find / _within, on the same mask) grown into its shaded part
 * and fitted again. The classifier's weak decision extends the component
 * (classify.h "Growth", seeded with t's box); then the component nearest to t's
 * centre within the grown box is the target, its moments, outline and fits redone.
 * The target is chosen on the confident mask, so growth changes where its outline
 * lies (a half-lit ball becomes a disc: its circle, radius and distance), not which
 * component it is. When no component passed (t lost), the seed is the best speck of
 * the mask, without morphology and from CS_BLOB_SPECK_AREA pixels on (a small ball
 * of which the decision kept a few pixels): the target is what grows from it, if it
 * then passes min_area. A component that already fills its fitted circle or ellipse
 * (fill ≥ CS_BLOB_GROW_FILL) is left as it is: growing a whole ball only adds the
 * rim's blend with the background, and costs a second pass of the blob stage
 * (measured on the RoboCup stills, tests/colour/robocup.c: growing every target
 * moved more centres out of their ball box than it brought in, single-target recall
 * 0.537 → 0.527; with the rule 0.540).
 *  cls, img   the classifier and the image of the last cs_classifier_run call;
 *  off_x/y    where img's origin lies in the full frame (0 unless the classifier saw
 *             a crop); mask and prob that call's outputs (img's layout, `stride`;
 *             prob may be NULL), written where the target grows;
 *  roi, support, frame_w, frame_h   as for the cs_blob_find(_within) call that found
 *             t (full frame; roi − (off_x, off_y) must lie in img; support = roi for
 *             cs_blob_find): a lost target's speck is looked for within support;
 *  t          in: the target, or a lost one; out: the grown one (p_o and lighting
 *             kept), unchanged when nothing grew.
 * CS_OK, CS_ERR_ARG (NULL blob, cls, img, mask or t, bad roi), CS_ERR_STATE (no
 * classifier call to grow from), CS_ERR_NOMEM. */
cs_status cs_blob_grow_target (cs_blob *blob, cs_classifier *cls, const cs_image *img,
    int off_x, int off_y, uint8_t *mask, uint8_t *prob, int stride, cs_rect roi,
    cs_rect support, int frame_w, int frame_h, cs_target *t);

/* The most frequent lighting condition (cs_target.lighting) among the pixels of r
 * whose mask is non-zero and whose light (cs_classifier_run's map output: the
 * condition index, < 0 for none) is ≥ 0; ties go to the lower index. mask and light
 * share the row pitch `stride` and r lies inside both (the caller clips it). −1 when
 * no such pixel, for NULL input, an empty r or stride < r.x + r.width. */
int cs_target_lighting (const uint8_t *mask, const int8_t *light, int stride, cs_rect r);

/* Copies the details of the last cs_blob_find() call (zeros before the first). */
void cs_blob_get_detail (const cs_blob *blob, cs_blob_detail *out);

/* Direct least-squares ellipse fit (Fitzgibbon [32]) of n points xy[2i], xy[2i+1].
 * Outputs the centre, semi-axes (major >= minor) and the major axis angle in degrees
 * (−90, 90] from +x (y down). CS_ERR_ARG (NULL, n < 5), CS_ERR_NUMERIC (degenerate
 * points: the best conic is not an ellipse). */
cs_status cs_fit_ellipse_direct (const double *xy, int n, double *cx, double *cy,
    double *major, double *minor, double *angle_deg);

/* Robust circle fit of n points (Kåsa start, RANSAC with `iterations` triples from
 * `seed`, trimmed geometric refinement). inlier_ratio and rms may be NULL.
 * From CS_FIT_CIRCLE_ADAPT_POINTS points on, `iterations` is a ceiling: RANSAC stops
 * after N = ⌈log(1 − p) / log(1 − w³)⌉ triples (p = CS_FIT_CIRCLE_ADAPT_P, w the
 * best circle's inlier share so far; at least CS_FIT_CIRCLE_ADAPT_MIN), the usual
 * adaptive rule: a triple costs n residuals, and the outline of a large target
 * (a ball of r = 180 px has 1 440 crack points) mostly lies on its circle, so 200
 * triples there cost the blob stage 40 % of its time (bench/element's 28 % scene)
 * for nothing. Fewer points keep the full count: they cost little, and the
 * detection figures of the RoboCup stills and the real videos were chosen with it
 * (with the bound they are the same; every outline adaptive moved them by up to
 * ±0.035).
 * CS_ERR_ARG (NULL, n < 3, iterations < 1), CS_ERR_NUMERIC (collinear points). */
#define CS_FIT_CIRCLE_ADAPT_POINTS 512
#define CS_FIT_CIRCLE_ADAPT_P 0.99999
#define CS_FIT_CIRCLE_ADAPT_MIN 8
cs_status cs_fit_circle_robust (const double *xy, int n, int iterations, unsigned seed,
    double *cx, double *cy, double *r, double *inlier_ratio, double *rms);

/* Algebraic (Kåsa) circle fit, the fast non-robust baseline. */
cs_status cs_fit_circle_kasa (const double *xy, int n, double *cx, double *cy, double *r);

/* A random square patch of side patch_w px inside the fitted ellipse of t (all four
 * corners inside), for the model update (paper 2.2.3). Deterministic for a seed. The
 * patch is full-frame and not clipped to the frame (clip with cs_rect_clip).
 * Returns CS_OK, CS_ERR_ARG (NULL, patch_w < 1), CS_ERR_STATE (t->lost),
 * CS_ERR_NODATA (the ellipse cannot hold such a patch). */
cs_status cs_blob_random_patch (const cs_target *t, unsigned seed, int patch_w,
    cs_rect *out);

/* Online model update from the target (paper 2.2.3, eq. 13), as colorclassify
 * update=true runs it: of 8 random square patches (cs_blob_random_patch with seeds
 * 8·seed … 8·seed + 7, side clamp(radius / 2, 4, 16) px) inside t's fitted ellipse,
 * their colour statistics seen through cls's colour-constancy gains
 * (cs_model_patch_colour, model.h: the statistics live where the model's colours
 * do), the most novel one (below) is offered to cs_model_update with cfg (NULL:
 * cs_update_config_default): a patch on the part of the target the model already
 * takes teaches nothing. When that adds or replaces a condition, cls
 * is given the updated model (cs_classifier_set_model). model is the caller's copy
 * of cls's model, changed in place; img holds the frame's pixels from (off_x,
 * off_y) on (a crop of it; t is in frame coordinates).
 * *out (may be NULL): the patch (frame coordinates, {0,0,0,0} when none was taken),
 * its nominal colour h_n and mean chroma, its novelty (the least (h − h_n(l))ᵀ
 * (Σ_h(l) + cov)⁻¹ (h − h_n(l)) over the conditions, the measure cs_model_update
 * compares with cfg->novelty_mahal; NaN without a patch) and the condition added or
 * replaced (−1: none).
 * CS_OK also when nothing changed: t lost, no patch fits in it or inside the
 * image, too few chromatic pixels, a colour that is not new or not plausible.
 * CS_ERR_ARG for NULL cls, model, img or t, or a cfg out of range; an error of
 * cs_classifier_set_model leaves the classifier on its old model while `model` holds
 * the new one (the caller may retry or restore it). */
typedef struct {
  cs_rect patch;
  double h_n[3];
  double chroma;
  double novelty;
  int replaced;
} cs_target_update;

cs_status cs_target_update_model (const cs_target *t, unsigned seed, const cs_image *img,
    int off_x, int off_y, cs_classifier *cls, cs_model *model,
    const cs_update_config *cfg, cs_target_update *out);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_BLOB_H */
