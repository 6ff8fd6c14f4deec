/* colorservo — a tiny built-in bitmap font for on-video status text (no pango
 * dependency): 5×7 glyphs for digits, capital letters and a few signs, drawn into
 * packed RGB frames of any cs_pixfmt. Used by the overlays of the elements. */
#ifndef __GST_CS_TEXT_H__
#define __GST_CS_TEXT_H__

#include <glib.h>
#include "colorservo/common.h"

G_BEGIN_DECLS

/* Draws `text` (ASCII; lower case is drawn as upper case, unknown characters as a
 * blank) at (x, y) (top-left, pixels) with each font pixel `scale`×`scale` pixels,
 * in colour (r, g, b) on a dark box, clipped to the frame. Returns the width drawn. */
gint gst_cs_draw_text (guint8 *data, gint width, gint height, gint stride,
    const cs_pixlayout *lay, gint x, gint y, gint scale, const gchar *text,
    guint8 r, guint8 g, guint8 b);

G_END_DECLS
#endif
