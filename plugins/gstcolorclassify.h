/* colorservo — colorclassify: colour-target detection under varying light.
 * See gstcolorclassify.c for the element documentation. */
#ifndef __GST_COLOR_CLASSIFY_H__
#define __GST_COLOR_CLASSIFY_H__

#include <gst/gst.h>
#include <gst/video/video.h>
#include <gst/video/gstvideofilter.h>

G_BEGIN_DECLS

#define GST_TYPE_COLOR_CLASSIFY (gst_color_classify_get_type ())
G_DECLARE_FINAL_TYPE (GstColorClassify, gst_color_classify, GST, COLOR_CLASSIFY,
    GstVideoFilter)

/**
 * GstColorClassifyDisplay:
 * @GST_COLOR_CLASSIFY_DISPLAY_NONE: video passes unchanged
 * @GST_COLOR_CLASSIFY_DISPLAY_OVERLAY: draw the fitted ellipse, circle, centre and
 *   the processed window over the video
 * @GST_COLOR_CLASSIFY_DISPLAY_MASK: binary frame: target pixels white, all else black
 * @GST_COLOR_CLASSIFY_DISPLAY_PROBABILITY: the posterior p(o|x) as grey (0..255)
 * @GST_COLOR_CLASSIFY_DISPLAY_LIGHTING: each pixel coloured by its most likely
 *   lighting condition (black where none)
 */
typedef enum {
  GST_COLOR_CLASSIFY_DISPLAY_NONE,
  GST_COLOR_CLASSIFY_DISPLAY_OVERLAY,
  GST_COLOR_CLASSIFY_DISPLAY_MASK,
  GST_COLOR_CLASSIFY_DISPLAY_PROBABILITY,
  GST_COLOR_CLASSIFY_DISPLAY_LIGHTING,
} GstColorClassifyDisplay;

/**
 * GstColorClassifyFit:
 * @GST_COLOR_CLASSIFY_FIT_ELLIPSE: direct least-squares ellipse (fast)
 * @GST_COLOR_CLASSIFY_FIT_CIRCLE: robust circle fit (slower, more precise)
 * @GST_COLOR_CLASSIFY_FIT_BOTH: both; centre and radius from the circle
 */
typedef enum {
  GST_COLOR_CLASSIFY_FIT_ELLIPSE = 1,
  GST_COLOR_CLASSIFY_FIT_CIRCLE = 2,
  GST_COLOR_CLASSIFY_FIT_BOTH = 3,
} GstColorClassifyFit;

/**
 * GstColorClassifyMethod:
 * @GST_COLOR_CLASSIFY_METHOD_BAYES: the paper's per-pixel MAP over lighting conditions
 * @GST_COLOR_CLASSIFY_METHOD_GRAY_WORLD: a baseline for comparisons: gray-world
 *   correction of each processed region and a fixed HSV threshold, tuned once on the
 *   first frame in which the Bayes classifier finds the target (Fig. 17 of the paper)
 */
typedef enum {
  GST_COLOR_CLASSIFY_METHOD_BAYES = 0,
  GST_COLOR_CLASSIFY_METHOD_GRAY_WORLD = 1,
} GstColorClassifyMethod;

GST_ELEMENT_REGISTER_DECLARE (colorclassify);

G_END_DECLS
#endif /* __GST_COLOR_CLASSIFY_H__ */
