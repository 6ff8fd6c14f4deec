/* tests/elements/elemgst.h — GStreamer-side helpers shared by the element tests
 * (included as elemgst.c, like elemtest.c, but needs no renderer; plain names,
 * as the tests used before they shared them). */
#ifndef CS_ELEMGST_H
#define CS_ELEMGST_H

#include <gst/gst.h>

#include "colorservo/ptcmd.h"
#include "colorservo/target.h"

/* A control-pad buffer holding one formatted command line (t = −1: no time). */
GstBuffer *cmd_buffer (guint32 seq, cs_ptcmd_mode mode, double pan, double tilt,
    double pan_rate, double tilt_rate);

/* A found disc target of radius r centred at (cx, cy): moments, area and bounding box
 * of the disc, confidence 1. */
cs_target target_at (double cx, double cy, double r);

/* Lets a test's bus go. Queued messages hold a reference to their source element,
 * and the element holds the bus: the bus is flushed first, or element and bus keep
 * each other. */
void drop_bus (GstBus * bus);

/* TRUE when mem comes from colorclassify's frame allocator (plugins/gstcsmemory.h,
 * registered as "colorservo-frame"; the tests do not link the plugin's code). */
gboolean is_frame_memory (GstMemory * mem);

/* Sets pipeline PLAYING, waits (at most timeout) for EOS, fails the test on an error
 * message or the timeout; leaves the pipeline in NULL. */
void run_to_eos (GstElement * pipeline, GstClockTime timeout);

#endif
