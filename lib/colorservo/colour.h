/* colorservo — the l1l2l3 colour space and colour-constancy / HSV baselines
 * (paper section 2.1.2, eq. 2).
 *
 * l1l2l3 (Gevers & Smeulders), eq. 2:
 *
 *        D  = |R − G| + |R − B| + |G − B|
 *   l1 = |R − G| / D,   l2 = |R − B| / D,   l3 = |G − B| / D,    l1 + l2 + l3 = 1
 *
 * Under the dichromatic model (eq. 1) with a white highlight, l1l2l3 does not change
 * with intensity (k_b scaling) nor with the highlight (k_s term adds the same amount
 * to R, G and B), so it depends only on body reflectance and illuminant colour
 * (eq. 3). Gamma keeps the intensity invariance (a power law maps a scaling to a
 * scaling) but bends the highlight invariance.
 *
 * Two degrees of freedom: the largest of the three differences is always the sum of
 * the other two, so one of l1, l2, l3 is exactly 1/2. The library works in the chart
 * (l1, l3) (l2 = 1 − l1 − l3), as the model (model.h) does.
 *
 * Near-grey pixels. When D is small, the ratios are dominated by sensor noise
 * (Gevers & Stokman: σ_l ∝ σ_sensor / D). Every conversion here takes an
 * `achromatic threshold` on D (in the units of the input, e.g. 8-bit counts) and
 * reports such pixels as ACHROMATIC: their l1l2l3 is undefined and they are never
 * a target.
 *
 * Chroma magnitude c = D / (R + G + B) ∈ [0, 2] (0 for grey, 2 for a pure primary):
 * scale invariant like l1l2l3, but falls with white highlights and with washed-out
 * look-alikes; the classifier (classify.h) uses it as a second cue.
 *
 * Image-level helpers take any cs_pixfmt (common.h) and a full-frame cs_rect region.
 * Nothing here allocates except where stated; nothing prints.
 */
#ifndef COLORSERVO_COLOUR_H
#define COLORSERVO_COLOUR_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Default achromatic threshold on D for 8-bit input: 12 counts (noise σ ≈ 2 per
 * channel gives σ_D ≈ 5; below ~2.5 σ_D the hue is noise). */
#define CS_ACHROMATIC_DEFAULT 12.0

/* ---- per pixel ------------------------------------------------------------ */

/* RGB (any non-negative scale) → l1l2l3 (eq. 2) in double.
 * h[3] (required) receives (l1, l2, l3); *chroma (may be NULL) receives
 * c = D / (R + G + B) (0 when R + G + B = 0).
 * Returns true for a chromatic pixel. Returns false when D < achromatic_threshold
 * (or D == 0, or any input is negative or not finite): the pixel is ACHROMATIC,
 * h is set to (0, 0, 0) and *chroma to the computed value (0 for invalid input). */
bool cs_l1l2l3 (double r, double g, double b, double achromatic_threshold,
    double h[3], double *chroma);

/* Jacobian of (l1, l3, c) with respect to (R, G, B) at a colour: the first-order
 * noise propagation of Gevers & Stokman through eq. 2 and the chroma formula.
 * With d1 = |R−G|, d2 = |R−B|, d3 = |G−B|, D = d1 + d2 + d3, S = R + G + B and
 * s1, s2, s3 the signs of R−G, R−B, G−B:
 *   ∂D/∂(R,G,B)  = (s1 + s2, −s1 + s3, −s2 − s3)
 *   ∂l1          = (∂d1 · D − d1 · ∂D) / D²,   ∂d1 = (s1, −s1, 0)
 *   ∂l3          = (∂d3 · D − d3 · ∂D) / D²,   ∂d3 = (0, s3, −s3)
 *   ∂c           = (∂D · S − D · (1, 1, 1)) / S²
 * jac[i][k] (required) = ∂(l1, l3, c)_i / ∂(R, G, B)_k, in the inverse units of the
 * input (per 8-bit count for 8-bit input). At a tie (two channels equal) |x| has no
 * derivative: the sign is taken as 0 there, the mean of the two one-sided
 * derivatives. Returns false (jac zeroed) where cs_l1l2l3 reports ACHROMATIC with
 * the same threshold, or when R + G + B = 0. The derivative of the outcome "1/2"
 * of the largest difference is exact (it is constant away from ties). */
bool cs_l1l2l3_jacobian (double r, double g, double b, double achromatic_threshold,
    double jac[3][3]);

/* Chroma magnitude c = (|R−G| + |R−B| + |G−B|) / (R + G + B); 0 for black. */
double cs_chroma (double r, double g, double b);

/* Fixed-point form for 8-bit input: l1, l3 and c quantised to 8 bits,
 *   *l1q = round(255 · l1), *l3q = round(255 · l3), *cq = round(127.5 · c),
 * computed with integer arithmetic only (no floating point, no division by zero).
 * Returns true for chromatic pixels; false (outputs set to 0) when
 * D < achromatic_threshold (8-bit counts, 0..510). Any output may be NULL. */
bool cs_l1l2l3_u8 (uint8_t r, uint8_t g, uint8_t b, int achromatic_threshold,
    uint8_t *l1q, uint8_t *l3q, uint8_t *cq);

/* ---- image regions -------------------------------------------------------- */

/* Copies `roi` (full-frame; must lie inside the image) of img as packed RGB into
 * rgb (3 · roi.width · roi.height bytes, row-major). CS_ERR_ARG on NULL, an invalid
 * image (cs_image_validate), or an empty or out-of-frame roi. */
cs_status cs_image_get_rgb (const cs_image *img, cs_rect roi, uint8_t *rgb);

/* Converts `roi` (must lie inside the image) into arrays of roi.width · roi.height
 * entries, row-major: l1, l3, chroma (float) and valid (1 chromatic, 0 achromatic;
 * achromatic entries get l1 = l3 = 0). Any output array may be NULL. l2 = 1 − l1 − l3.
 * CS_ERR_ARG on a bad image, roi or a negative/non-finite threshold. */
cs_status cs_image_to_l1l2l3 (const cs_image *img, cs_rect roi,
    double achromatic_threshold, float *l1, float *l3, float *chroma,
    uint8_t *valid);

/* ---- illuminant estimates and von Kries correction (baselines, Fig. 17) ---- */

/* Gray-world: the illuminant colour is the mean RGB of the region (pixels with a
 * channel ≥ 250 — clipped — or with R+G+B < 15 — black — are skipped).
 * illum[3] receives it normalised so the largest channel is 1.
 * CS_ERR_ARG on bad arguments; CS_ERR_NODATA if no usable pixel. */
cs_status cs_illum_grayworld (const cs_image *img, cs_rect roi, double illum[3]);

/* White-patch (max-RGB): the illuminant is the per-channel `percentile`
 * (0 < percentile ≤ 1, e.g. 0.99; 1 = the maximum) of the region's unclipped
 * pixels, normalised so the largest channel is 1.
 * CS_ERR_ARG on bad arguments; CS_ERR_NODATA if no usable pixel. */
cs_status cs_illum_whitepatch (const cs_image *img, cs_rect roi, double percentile,
    double illum[3]);

/* Grey-edge (van de Weijer, Gevers & Gijsenij 2007, first order, Minkowski norm p):
 * the illuminant colour is e_c = (Σ |∇I_c|^p / n)^(1/p) over the region, the
 * gradient ∇I = (I(x+step, y) − I(x, y), I(x, y+step) − I(x, y)) taken at every
 * step-th pixel of every step-th row (step ≥ 1; 4–8 keep a 1080p frame under a
 * millisecond), skipping points where any of the three pixels is clipped (a channel
 * ≥ 250) or black (R+G+B < 15). Edges average over the surfaces on both sides, so a
 * large uniform object (the target filling the frame) weighs only by its rim, unlike
 * gray-world. p = 6 is the usual choice (1 ≤ p ≤ 16). illum[3] receives e
 * normalised to a geometric mean of 1. CS_ERR_ARG on bad arguments; CS_ERR_NODATA
 * with fewer than 64 usable points or no edge in some channel (a flat frame). */
cs_status cs_illum_grey_edge (const cs_image *img, cs_rect roi, int step, double p,
    double illum[3]);
/* The step the learner and colorclassify use for a width × height frame: 4, or
 * sparser so that about 20000 points are read (640×480: 4; 1920×1080: 10, ~0.15 ms). */
int cs_illum_grey_edge_step (int width, int height);

/* Von Kries correction: out_c = in_c / illum_c (clamped to 255) for the pixels of
 * roi, written as packed RGB into dst (roi.width × roi.height, dst_stride bytes per
 * row ≥ 3 · roi.width). Because a power law keeps a diagonal scaling diagonal, this is
 * valid on gamma-encoded values when illum was estimated on the same values.
 * CS_ERR_ARG on bad arguments or an illum channel ≤ 0 or not finite. */
cs_status cs_illum_correct (const cs_image *img, cs_rect roi, const double illum[3],
    uint8_t *dst, int dst_stride);

/* ---- fixed HSV-threshold classifier (baseline) --------------------------- */

/* HSV ranges; H in degrees [0, 360), S and V in [0, 1] (V = max(R,G,B)/255,
 * S = (max − min)/max). If h_lo > h_hi the hue range wraps through 0°. */
typedef struct {
  double h_lo, h_hi;
  double s_lo, s_hi;
  double v_lo, v_hi;
} cs_hsv_range;

/* RGB (8-bit) → H (degrees, 0 for grey), S, V (0..1). Any output may be NULL. */
void cs_rgb_to_hsv (uint8_t r, uint8_t g, uint8_t b, double *h, double *s, double *v);

/* Writes 255 (inside all three ranges) or 0 into mask for the pixels of roi;
 * mask is full-frame (mask_stride bytes per row ≥ img->width), written only inside
 * roi (clipped to the frame). *n_target (may be NULL) receives the count of 255s.
 * CS_ERR_ARG on bad arguments or ranges with NaN / outside their domains. */
cs_status cs_hsv_classify (const cs_hsv_range *range, const cs_image *img,
    cs_rect roi, uint8_t *mask, int mask_stride, int *n_target);

/* Tunes ranges from a labelled image: the HSV of the pixels of roi (clipped) where
 * truth ≠ 0 (full-frame mask, truth_stride bytes per row). Each range spans the
 * central `coverage` fraction (0 < coverage ≤ 1, e.g. 0.98) of the labelled values
 * (hue taken circularly around its circular mean), widened by `margin` (fraction of
 * the full scale, e.g. 0.02 → 7.2° hue, 0.02 S and V) and clamped to the domain.
 * CS_ERR_ARG on bad arguments; CS_ERR_NODATA when fewer than 10 labelled pixels. */
cs_status cs_hsv_tune (const cs_image *img, const uint8_t *truth, int truth_stride,
    cs_rect roi, double coverage, double margin, cs_hsv_range *out);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_COLOUR_H */
