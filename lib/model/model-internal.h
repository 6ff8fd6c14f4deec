/* lib/model — internal helpers shared by the model sources (not installed).
 *
 * Pixel conversion RGB → l1l2l3 (paper eq. 2) plus the chroma magnitude
 * c = (|R−G| + |R−B| + |G−B|) / (R + G + B), with lib/colour's achromatic rule
 * (colour.h: D < CS_ACHROMATIC_DEFAULT counts is undefined) and the learner's
 * min_chroma and a clipping rule on top; eq. 2 itself is lib/colour's cs_l1l2l3()
 * (one definition in the tree).
 */
#ifndef CS_MODEL_INTERNAL_H
#define CS_MODEL_INTERNAL_H

#include <stdint.h>

#include "colorservo/colour.h"
#include "colorservo/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Below this sum of absolute channel differences (8-bit units) l1l2l3 is undefined
 * (sensor noise) whatever min_chroma says. */
#define CS_MODEL_MIN_DIFF_SUM CS_ACHROMATIC_DEFAULT

/* Pixels with a channel at or above this (8-bit) are clipped by the sensor: their
 * colour no longer follows the dichromatic model (eq. 1), so learning skips them. */
#define CS_MODEL_SATURATED 250.0

/* Converts one 8-bit pixel. Returns 0 and fills l[3] (l1, l2, l3; sum 1) and
 * *chroma when the pixel is chromatic enough (chroma ≥ min_chroma and the
 * difference sum ≥ CS_MODEL_MIN_DIFF_SUM and no channel is saturated), −1 when it
 * is near-grey or clipped (outputs untouched). */
static inline int
cs_model_pixel_l123 (double r, double g, double b, double min_chroma, double l[3],
    double *chroma)
{
  if (r >= CS_MODEL_SATURATED || g >= CS_MODEL_SATURATED || b >= CS_MODEL_SATURATED)
    return -1;
  double h[3], c;
  if (!cs_l1l2l3 (r, g, b, CS_MODEL_MIN_DIFF_SUM, h, &c) || c < min_chroma)
    return -1;
  l[0] = h[0];
  l[1] = h[1];
  l[2] = h[2];
  *chroma = c;
  return 0;
}

/* Message helper: *errmsg = malloc'd printf result (if errmsg non-NULL). */
void cs_model_set_error (char **errmsg, const char *fmt, ...)
    __attribute__ ((format (printf, 2, 3)));

#ifdef __cplusplus
}
#endif
#endif
