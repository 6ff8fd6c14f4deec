/* colorservo — windowcrop: the LMS-predicted search window (paper section 3.5).
 * See gstwindowcrop.c for the element documentation. */
#ifndef __GST_WINDOW_CROP_H__
#define __GST_WINDOW_CROP_H__

#include <gst/gst.h>
#include <gst/base/gstbasetransform.h>
#include <gst/video/video.h>

G_BEGIN_DECLS

#define GST_TYPE_WINDOW_CROP (gst_window_crop_get_type ())
G_DECLARE_FINAL_TYPE (GstWindowCrop, gst_window_crop, GST, WINDOW_CROP,
    GstBaseTransform)

#define GST_TYPE_WINDOW_CROP_MODE (gst_window_crop_mode_get_type ())
GType gst_window_crop_mode_get_type (void);

/**
 * GstWindowCropMode:
 * @GST_WINDOW_CROP_MODE_MARK: pass the full frame untouched (in place, zero copy)
 *   with a "search-window" ROI meta naming the rectangle to process
 * @GST_WINDOW_CROP_MODE_CROP: output a fixed-size crop around the window; the
 *   "search-window" meta gives the crop's offset in the full frame
 */
typedef enum {
  GST_WINDOW_CROP_MODE_MARK,
  GST_WINDOW_CROP_MODE_CROP,
} GstWindowCropMode;

GST_ELEMENT_REGISTER_DECLARE (windowcrop);

G_END_DECLS
#endif /* __GST_WINDOW_CROP_H__ */
