/* colorservo — the target record: what the detection stage tells the servo stage.
 *
 * Produced by the blob stage (blob.h) from a classified mask, carried between
 * GStreamer elements in a GstVideoRegionOfInterestMeta of type "target" (see
 * plugins/gstcsmeta.h for the param structure), and read by the servo.
 */
#ifndef COLORSERVO_TARGET_H
#define COLORSERVO_TARGET_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  bool lost;            /* true when no target was found: the other fields are stale */
  double cx, cy;        /* centre, full-frame pixels (ellipse centre, or centroid) */
  double major, minor;  /* ellipse semi-axes, pixels (major >= minor) */
  double angle;         /* ellipse orientation, degrees, of the major axis from +x */
  double radius;        /* fitted circle radius, pixels (best size cue for distance) */
  double area;          /* pixel count of the target component */
  double sigma_x;       /* standard deviation of the component's x coordinates, px */
  double sigma_y;       /* standard deviation of the component's y coordinates, px */
  cs_rect bbox;         /* bounding box of the component, full-frame */
  double confidence;    /* 0..1: mean posterior inside the component x shape quality */
  double p_o;           /* target prior p(o) used for this frame (paper eq. 11) */
  int lighting;         /* most likely lighting condition inside the target, -1 unknown */
} cs_target;

/* A lost target record (all numeric fields zero, lighting -1). */
static inline cs_target
cs_target_lost (void)
{
  cs_target t = {0};
  t.lost = true;
  t.lighting = -1;
  return t;
}

#ifdef __cplusplus
}
#endif
#endif
