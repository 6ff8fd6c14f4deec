/* colorservo — GStreamer plugin: registers the elements, nothing else. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <gst/gst.h>

#include "plugin-elements.h"

static gboolean
plugin_init (GstPlugin *plugin)
{
  gboolean ret = FALSE;

#define CS_REGISTER(name) ret |= GST_ELEMENT_REGISTER (name, plugin);
  CS_PLUGIN_ELEMENTS (CS_REGISTER)
#undef CS_REGISTER

  return ret;
}

GST_PLUGIN_DEFINE (GST_VERSION_MAJOR, GST_VERSION_MINOR, colorservo,
    "Colour-target detection under varying light and pan-tilt visual servoing",
    plugin_init, VERSION, GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
