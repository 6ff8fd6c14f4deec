/* tests/elements/elemgst.c — GStreamer-side helpers shared by the element tests. */
#include "elemgst.h"

#include <gst/check/gstcheck.h>
#include <math.h>

GstBuffer *
cmd_buffer (guint32 seq, cs_ptcmd_mode mode, double pan, double tilt,
    double pan_rate, double tilt_rate)
{
  cs_ptcmd c = {.seq = seq,.t = -1,.mode = mode,.pan = pan,.tilt = tilt,
    .pan_rate = pan_rate,.tilt_rate = tilt_rate
  };
  char line[CS_PTCMD_MAX_LINE];
  int n = cs_ptcmd_format (&c, line, sizeof line);
  fail_unless (n > 0);
  return gst_buffer_new_memdup (line, (gsize) n);
}

cs_target
target_at (double cx, double cy, double r)
{
  cs_target t = cs_target_lost ();
  t.lost = FALSE;
  t.cx = cx;
  t.cy = cy;
  t.radius = t.major = t.minor = r;
  t.sigma_x = t.sigma_y = r / 2;
  t.area = M_PI * r * r;
  const int side = (int) (2 * r + 1);
  t.bbox = (cs_rect) { (int) (cx - r), (int) (cy - r), side, side };
  t.confidence = 1;
  return t;
}

void
drop_bus (GstBus * bus)
{
  gst_bus_set_flushing (bus, TRUE);
  gst_object_unref (bus);
}

gboolean
is_frame_memory (GstMemory * mem)
{
  GstAllocator *ours = gst_allocator_find ("colorservo-frame");
  const gboolean yes = ours && mem && mem->allocator == ours;
  if (ours)
    gst_object_unref (ours);
  return yes;
}

void
run_to_eos (GstElement * pipeline, GstClockTime timeout)
{
  GstBus *bus = gst_element_get_bus (pipeline);
  fail_unless (gst_element_set_state (pipeline, GST_STATE_PLAYING) !=
      GST_STATE_CHANGE_FAILURE);
  GstMessage *m = gst_bus_timed_pop_filtered (bus, timeout,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  gchar *why = NULL;
  if (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
    GError *err = NULL;
    gst_message_parse_error (m, &err, &why);
    g_free (why);
    why = g_strdup_printf ("%s: %s", GST_MESSAGE_SRC_NAME (m), err->message);
    g_error_free (err);
  } else if (!m) {
    why = g_strdup ("no EOS in time");
  }
  if (m)
    gst_message_unref (m);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  drop_bus (bus);
  fail_if (why != NULL, "%s", why);
}
