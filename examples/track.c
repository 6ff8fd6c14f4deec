/* Embedding colorservo in a C application: run a pipeline, print the target of every
 * frame from the buffer metas (a pad probe) and from colorclassify's element messages
 * (the bus).
 *
 *   colorservo-example-track MODEL [FRAMES]
 *
 * When MODEL does not exist a first pipeline learns it from the simulated camera
 * (pantiltsimsrc, no head, the ball at rest at the image centre); then the ball is
 * tracked on a figure eight for FRAMES frames (default 90), the frames scaled to half
 * size by videoscale before the application sees them. Lines printed:
 *   buffer pts=S found=0|1 cx= cy= radius= confidence= rect=X,Y,WxH truth-cx= truth-cy=
 *     from the "target" ROI meta (id 0x43530001) and the simulator's "ground-truth"
 *     ROI meta (id 0x43530003), in the coordinates of the frame received (160×120);
 *   message frame=N pts=S lost=0|1 cx= cy=
 *     from the "colorclassify" element message, in the coordinates of the frame
 *     colorclassify processed (320×240).
 * The reference (share/doc/colorservo: metas.md, messages.md) lists every field.
 * Exit status: 0 at EOS, 1 on a pipeline error, 2 on bad usage.
 *
 * Build against an installed GStreamer: cc track.c $(pkg-config --cflags --libs
 * gstreamer-video-1.0) — the plugin itself is found at run time (GST_PLUGIN_PATH). */
#include <gst/gst.h>
#include <gst/video/video.h>
#include <stdio.h>
#include <stdlib.h>

/* ROI ids of the colorservo metas (metas.md). */
#define TARGET_ID 0x43530001
#define GROUND_TRUTH_ID 0x43530003

static GstPadProbeReturn
on_buffer (G_GNUC_UNUSED GstPad * pad, GstPadProbeInfo * info,
    G_GNUC_UNUSED gpointer user_data)
{
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  GstVideoRegionOfInterestMeta *roi =
      gst_buffer_get_video_region_of_interest_meta_id (buf, TARGET_ID);
  const GstStructure *s = roi ?
      gst_video_region_of_interest_meta_get_param (roi, "colorservo/target") : NULL;
  gboolean lost = TRUE;
  gdouble cx = 0, cy = 0, radius = 0, confidence = 0;

  if (!s) {
    printf ("buffer pts=%.3f no-target-meta\n", (double) GST_BUFFER_PTS (buf) / GST_SECOND);
    return GST_PAD_PROBE_OK;
  }
  gst_structure_get (s, "lost", G_TYPE_BOOLEAN, &lost, "cx", G_TYPE_DOUBLE, &cx,
      "cy", G_TYPE_DOUBLE, &cy, "radius", G_TYPE_DOUBLE, &radius,
      "confidence", G_TYPE_DOUBLE, &confidence, NULL);
  /* this line is printed in parts from the streaming thread while the main thread
   * prints the bus messages: hold stdout's lock so no message lands inside it */
  flockfile (stdout);
  printf ("buffer pts=%.3f found=%d cx=%.3f cy=%.3f radius=%.3f confidence=%.3f "
      "rect=%u,%u,%ux%u", (double) GST_BUFFER_PTS (buf) / GST_SECOND, !lost, cx, cy,
      radius, confidence, roi->x, roi->y, roi->w, roi->h);
  GstVideoRegionOfInterestMeta *gt =
      gst_buffer_get_video_region_of_interest_meta_id (buf, GROUND_TRUTH_ID);
  const GstStructure *g = gt ?
      gst_video_region_of_interest_meta_get_param (gt, "colorservo/ground-truth") : NULL;
  if (g && gst_structure_get (g, "cx", G_TYPE_DOUBLE, &cx, "cy", G_TYPE_DOUBLE, &cy, NULL))
    printf (" truth-cx=%.3f truth-cy=%.3f", cx, cy);
  printf ("\n");
  funlockfile (stdout);
  return GST_PAD_PROBE_OK;
}

/* Runs desc to EOS; prints the "colorclassify" messages when `print`. */
static int
run (const gchar * desc, gboolean print)
{
  GError *err = NULL;
  GstElement *pipeline = gst_parse_launch (desc, &err);
  if (!pipeline) {
    fprintf (stderr, "track: bad pipeline: %s\n", err->message);
    g_clear_error (&err);
    return 2;
  }
  GstElement *sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  if (sink && print) {
    GstPad *pad = gst_element_get_static_pad (sink, "sink");
    gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, on_buffer, NULL, NULL);
    gst_object_unref (pad);
  }
  if (sink)
    gst_object_unref (sink);

  GstBus *bus = gst_element_get_bus (pipeline);
  int status = 0;
  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  for (gboolean done = FALSE; !done;) {
    GstMessage *msg = gst_bus_timed_pop_filtered (bus, GST_CLOCK_TIME_NONE,
        GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_ELEMENT);
    const GstStructure *s = gst_message_get_structure (msg);
    if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ELEMENT) {
      if (print && gst_structure_has_name (s, "colorclassify")) {
        guint64 frame = 0, pts = 0;
        gboolean lost = TRUE;
        gdouble cx = 0, cy = 0;
        gst_structure_get (s, "frame", G_TYPE_UINT64, &frame, "timestamp", G_TYPE_UINT64,
            &pts, "lost", G_TYPE_BOOLEAN, &lost, "cx", G_TYPE_DOUBLE, &cx,
            "cy", G_TYPE_DOUBLE, &cy, NULL);
        printf ("message frame=%" G_GUINT64_FORMAT " pts=%.3f lost=%d cx=%.3f cy=%.3f\n",
            frame, (double) pts / GST_SECOND, lost, cx, cy);
      }
    } else if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
      gchar *dbg = NULL;
      gst_message_parse_error (msg, &err, &dbg);
      fprintf (stderr, "track: error from %s: %s (%s)\n", GST_OBJECT_NAME (msg->src),
          err->message, dbg ? dbg : "");
      g_clear_error (&err);
      g_free (dbg);
      status = 1;
      done = TRUE;
    } else {
      done = TRUE;
    }
    gst_message_unref (msg);
  }
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (bus);
  gst_object_unref (pipeline);
  return status;
}

int
main (int argc, char **argv)
{
  setvbuf (stdout, NULL, _IOLBF, 0);   /* probe and bus lines in the order printed */
  gst_init (&argc, &argv);
  if (argc < 2 || argc > 3) {
    fprintf (stderr, "usage: %s MODEL [FRAMES]\n", argv[0]);
    return 2;
  }
  const char *model = argv[1];
  char *end = NULL;
  long frames = argc > 2 ? strtol (argv[2], &end, 10) : 90;
  if (argc > 2 && (*end || frames <= 0 || frames > 1000000)) {
    fprintf (stderr, "track: FRAMES must be a positive integer\n");
    return 2;
  }
  gchar *quoted = g_strescape (model, NULL);
  int status = 0;
  if (!g_file_test (model, G_FILE_TEST_EXISTS)) {
    fprintf (stderr, "track: learning the ball's colour model into %s\n", model);
    gchar *learn = g_strdup_printf ("pantiltsimsrc is-live=false num-buffers=60 "
        "scenario=static lighting=steady protocol=none width=320 height=240 seed=7 "
        "! colorclassify learn=true learn-region=156,116,8,8 learn-frames=50 "
        "model=\"%s\" message-interval=0 ! fakesink", quoted);
    status = run (learn, FALSE);
    g_free (learn);
  }
  if (status == 0) {
    gchar *track = g_strdup_printf ("pantiltsimsrc is-live=false num-buffers=%ld "
        "scenario=figure-eight lighting=steady protocol=none width=320 height=240 seed=3 "
        "! colorclassify model=\"%s\" message-interval=1 "
        "! videoscale ! video/x-raw,width=160,height=120 ! fakesink name=sink sync=false",
        frames, quoted);
    status = run (track, TRUE);
    g_free (track);
  }
  g_free (quoted);
  return status;
}
