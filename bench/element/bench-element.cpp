// bench/element — what colorclassify costs as an element (classification, morphology,
// components, fits, metas and the per-frame message), against OpenCV
// cvtColor(RGB2HSV) + inRange on the same 1920×1080 frame in the same streaming thread,
// frame by frame (the baseline runs before the element on odd frames, after it on
// even ones, so both see the same load and, on average, the same caches).
// Times are thread CPU time: the machine may be shared, and preemption is not our cost.
//
// Prints, each over several rounds:
//  - scene "ball": videotestsrc pattern=ball (an orange ball on black), display=none;
//  - two cluttered scenes: a rendered ball with skin- and wood-like
//    distractors (tests/common/synth), 5 % and 28 % of the pixels candidates;
//  - display=overlay against display=none (the overlay's extra cost);
//  - per scene, the library alone on the same frames: the classifier, the blob stage
//    within the classifier's target box and its full-frame OpenCV path (cfg.dense);
//  - the search window: colorclassify behind windowcrop against the full frame;
//  - streams per core: N pipelines 640×480@30 `windowcrop ! colorclassify !
//    targetservo` in this process, the chain's CPU time per frame;
//  - frame in (colorclassify's sink pad) → command bytes out (pantiltsink over TCP
//    loopback), median.
// Each figure is then checked against its goal (issue 14), one line each, "ok" or
// "SHORT OF GOAL": element / OpenCV ≤ 1.0 on every scene (median over the rounds),
// overlay / none ≤ 1.20 on every scene, ≥ 8 streams of 640×480@30 per core for the
// whole process with every stream holding 30 fps (≥ 29.5), frame in → command bytes
// out ≤ 1 ms median.
// Exit status 2 when an element is missing (the plugin is not on GST_PLUGIN_PATH_1_0),
// 1 when a run produced no figure (no frame timed, target lost in most frames, the
// two blob paths disagreeing, too few commands), 3 when every figure was measured
// but one or more is short of its goal.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <glib/gstdio.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>

extern "C" {
#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "synth.h"
}

static double
cpu_ms ()
{
  struct timespec ts;
  clock_gettime (CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

static double
process_cpu_s ()
{
  struct rusage ru;
  getrusage (RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec +
      1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

static double
median (std::vector<double> v)
{
  if (v.empty ())
    return NAN;
  std::sort (v.begin (), v.end ());
  return v[v.size () / 2];
}

/* The goals a figure is checked against, and the failures so far. */
#define GOAL_ELEMENT_RATIO 1.0
#define GOAL_OVERLAY_RATIO 1.20
#define GOAL_STREAMS_PER_CORE 8.0
#define GOAL_STREAM_FPS 29.5
#define GOAL_LATENCY_MS 1.0

struct Goal {
  std::string what;
  double value, goal;
  bool at_most;   // value ≤ goal (else ≥)
};

static bool
goal_met (const Goal &g)
{
  return g.at_most ? g.value <= g.goal : g.value >= g.goal;
}

static void
die (int code, const char *fmt, const char *arg = "")
{
  std::fprintf (stderr, "bench_element: ");
  std::fprintf (stderr, fmt, arg);
  std::fprintf (stderr, "\n");
  std::exit (code);
}

/* ---- models --------------------------------------------------------------------- */

// Mean and covariance of the chromatic pixels of rgb[] as one lighting condition.
static bool
condition_from_pixels (const uint8_t *rgb, int n, double weight, cs_condition *cd)
{
  double m[3] = { 0, 0, 0 }, s11 = 0, s13 = 0, s33 = 0, c1 = 0, c2 = 0;
  int k = 0;
  for (int i = 0; i < n; i++) {
    double h[3], c;
    if (!cs_l1l2l3 (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], CS_ACHROMATIC_DEFAULT, h,
            &c))
      continue;
    for (int j = 0; j < 3; j++)
      m[j] += h[j];
    s11 += h[0] * h[0];
    s13 += h[0] * h[2];
    s33 += h[2] * h[2];
    c1 += c;
    c2 += c * c;
    k++;
  }
  if (k < 10)
    return false;
  std::memset (cd, 0, sizeof *cd);
  for (int j = 0; j < 3; j++)
    cd->h_n[j] = m[j] / k;
  cd->cov[0][0] = s11 / k - cd->h_n[0] * cd->h_n[0] + 1e-4;
  cd->cov[0][1] = cd->cov[1][0] = s13 / k - cd->h_n[0] * cd->h_n[2];
  cd->cov[1][1] = s33 / k - cd->h_n[2] * cd->h_n[2] + 1e-4;
  cd->chroma_mean = c1 / k;
  cd->chroma_var = std::max (c2 / k - cd->chroma_mean * cd->chroma_mean, 0.0) + 1e-4;
  cd->weight = weight;
  cd->learned = true;
  return true;
}

static void
model_init (cs_model *m, int n)
{
  std::memset (m, 0, sizeof *m);
  m->version = CS_MODEL_VERSION;
  m->n_e = 10;
  m->n_conditions = n;
}

static std::string
save_model (const cs_model *m, const std::string &dir, const char *name)
{
  std::string path = dir + "/" + name;
  char *err = nullptr;
  if (cs_model_save (m, path.c_str (), &err) != CS_OK)
    die (1, "cannot save the model: %s", err ? err : "?");
  free (err);
  return path;
}

/* ---- frames --------------------------------------------------------------------- */

static const char *BALL_SRC = "videotestsrc pattern=ball foreground-color=0xffff8020";

// n frames of a pipeline ending in appsink name=out, packed RGB w×h.
static std::vector<std::vector<uint8_t>>
grab_frames (const std::string &src, int w, int h, int n)
{
  gchar *desc = g_strdup_printf ("%s num-buffers=%d ! video/x-raw,format=RGB,width=%d,"
      "height=%d ! appsink name=out sync=false", src.c_str (), n, w, h);
  GError *err = nullptr;
  GstElement *p = gst_parse_launch (desc, &err);
  g_free (desc);
  if (!p || err)
    die (2, "%s", err ? err->message : "cannot build the frame grabber");
  GstElement *sink = gst_bin_get_by_name (GST_BIN (p), "out");
  gst_element_set_state (p, GST_STATE_PLAYING);
  std::vector<std::vector<uint8_t>> out;
  for (int i = 0; i < n; i++) {
    GstSample *s = nullptr;
    g_signal_emit_by_name (sink, "pull-sample", &s);
    if (!s)
      break;
    GstBuffer *b = gst_sample_get_buffer (s);
    GstMapInfo mi;
    gst_buffer_map (b, &mi, GST_MAP_READ);
    const int stride = GST_ROUND_UP_4 (3 * w);
    std::vector<uint8_t> f ((size_t) 3 * w * h);
    for (int y = 0; y < h; y++)
      std::memcpy (&f[(size_t) 3 * w * y], mi.data + (size_t) stride * y, (size_t) 3 * w);
    gst_buffer_unmap (b, &mi);
    gst_sample_unref (s);
    out.push_back (std::move (f));
  }
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (p);
  if ((int) out.size () < n)
    die (1, "%s", "videotestsrc gave too few frames");
  return out;
}

/* ---- one pipeline, timed at colorclassify's pads ---------------------------------- */

struct Timing {
  std::vector<double> el, cv;   // ms per frame: element, OpenCV baseline
  double t0 = 0;
  long k = 0;
  bool baseline = true;
  int found = 0, messages = 0;
  cv::Mat hsv, mask;
  int w = 0, h = 0;
  long skip = 3;                // first frames: cold caches, first allocations
};

static void
opencv_baseline (Timing *t, GstBuffer *b)
{
  GstMapInfo mi;
  if (!gst_buffer_map (b, &mi, GST_MAP_READ))
    return;
  cv::Mat frame (t->h, t->w, CV_8UC3, mi.data, (size_t) GST_ROUND_UP_4 (3 * t->w));
  const double a = cpu_ms ();
  cv::cvtColor (frame, t->hsv, cv::COLOR_RGB2HSV);
  cv::inRange (t->hsv, cv::Scalar (5, 100, 60), cv::Scalar (25, 255, 255), t->mask);
  const double e = cpu_ms () - a;
  gst_buffer_unmap (b, &mi);
  if (t->k >= t->skip)
    t->cv.push_back (e);
}

static GstPadProbeReturn
sink_probe (GstPad *, GstPadProbeInfo *info, gpointer user)
{
  Timing *t = (Timing *) user;
  if (t->baseline && (t->k & 1))
    opencv_baseline (t, GST_PAD_PROBE_INFO_BUFFER (info));
  t->t0 = cpu_ms ();
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
src_probe (GstPad *, GstPadProbeInfo *info, gpointer user)
{
  Timing *t = (Timing *) user;
  const double e = cpu_ms () - t->t0;
  if (t->k >= t->skip)
    t->el.push_back (e);
  if (t->baseline && !(t->k & 1))
    opencv_baseline (t, GST_PAD_PROBE_INFO_BUFFER (info));
  t->k++;
  return GST_PAD_PROBE_OK;
}

static GstBusSyncReply
count_targets (GstBus *, GstMessage *msg, gpointer user)
{
  Timing *t = (Timing *) user;
  const GstStructure *s = gst_message_get_structure (msg);
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ELEMENT && s &&
      gst_structure_has_name (s, "colorclassify")) {
    gboolean lost = TRUE;
    gst_structure_get_boolean (s, "lost", &lost);
    t->messages++;
    t->found += !lost;
  }
  return GST_BUS_PASS;
}

static void
attach (GstElement *p, const char *first, const char *last, Timing *t)
{
  GstElement *a = gst_bin_get_by_name (GST_BIN (p), first);
  GstElement *b = gst_bin_get_by_name (GST_BIN (p), last);
  if (!a || !b)
    die (1, "no element %s in the pipeline", !a ? first : last);
  GstPad *sp = gst_element_get_static_pad (a, "sink"), *op = gst_element_get_static_pad (b, "src");
  gst_pad_add_probe (sp, GST_PAD_PROBE_TYPE_BUFFER, sink_probe, t, nullptr);
  gst_pad_add_probe (op, GST_PAD_PROBE_TYPE_BUFFER, src_probe, t, nullptr);
  gst_object_unref (sp);
  gst_object_unref (op);
  gst_object_unref (a);
  gst_object_unref (b);
}

static GstElement *
launch (const std::string &desc)
{
  GError *err = nullptr;
  GstElement *p = gst_parse_launch (desc.c_str (), &err);
  if (!p || err) {
    std::fprintf (stderr, "bench_element: %s\n  in: %s\n", err ? err->message : "?",
        desc.c_str ());
    std::exit (2);
  }
  return p;
}

// Waits for EOS (or an error: exit 1).
static void
wait_eos (GstElement *p)
{
  GstBus *bus = gst_element_get_bus (p);
  GstMessage *m = gst_bus_timed_pop_filtered (bus, 120 * GST_SECOND,
      (GstMessageType) (GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  if (!m || GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
    GError *e = nullptr;
    if (m)
      gst_message_parse_error (m, &e, nullptr);
    std::fprintf (stderr, "bench_element: pipeline failed: %s\n", e ? e->message : "timeout");
    std::exit (1);
  }
  gst_message_unref (m);
  gst_object_unref (bus);
}

// Runs desc (its colorclassify named cc, or the chain first..last) to EOS; frames, if
// given, are pushed into appsrc name=src in turn (n frames in all).
static Timing
run_timed (const std::string &desc, int w, int h, const std::vector<std::vector<uint8_t>> *frames,
    int n, const char *first = "cc", const char *last = "cc", bool baseline = true)
{
  Timing t;
  t.w = w;
  t.h = h;
  t.baseline = baseline;
  GstElement *p = launch (desc);
  attach (p, first, last, &t);
  GstBus *bus = gst_element_get_bus (p);
  gst_bus_set_sync_handler (bus, count_targets, &t, nullptr);
  gst_object_unref (bus);
  if (gst_element_set_state (p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE)
    die (1, "%s", "pipeline did not start (model file? caps?)");
  if (frames) {
    GstElement *src = gst_bin_get_by_name (GST_BIN (p), "src");
    const int stride = GST_ROUND_UP_4 (3 * w);
    for (int i = 0; i < n; i++) {
      const std::vector<uint8_t> &f = (*frames)[(size_t) i % frames->size ()];
      GstBuffer *b = gst_buffer_new_allocate (nullptr, (gsize) stride * h, nullptr);
      GstMapInfo mi;
      gst_buffer_map (b, &mi, GST_MAP_WRITE);
      for (int y = 0; y < h; y++)
        std::memcpy (mi.data + (size_t) stride * y, &f[(size_t) 3 * w * y], (size_t) 3 * w);
      gst_buffer_unmap (b, &mi);
      GST_BUFFER_PTS (b) = gst_util_uint64_scale (i, GST_SECOND, 30);
      GST_BUFFER_DURATION (b) = GST_SECOND / 30;
      gst_app_src_push_buffer (GST_APP_SRC (src), b);
    }
    gst_app_src_end_of_stream (GST_APP_SRC (src));
    gst_object_unref (src);
  }
  wait_eos (p);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (p);
  if (t.el.empty () || (baseline && t.cv.empty ()))
    die (1, "%s", "no frame was timed");
  return t;
}

/* ---- scenes -------------------------------------------------------------------- */

struct Scene {
  std::string name, src;        // src: a source description, or "" for appsrc frames
  std::string model;
  std::vector<std::vector<uint8_t>> frames;
  double cand_frac, target_frac;
};

static std::string
pipeline_for (const Scene &s, int w, int h, const std::string &cc_props,
    const std::string &before = "", const std::string &after = "")
{
  char caps[160];
  std::snprintf (caps, sizeof caps, "video/x-raw,format=RGB,width=%d,height=%d,framerate=30/1",
      w, h);
  std::string src = s.src.empty ()
      ? std::string ("appsrc name=src format=time block=true max-bytes=20000000 caps=\"") +
      caps + "\""
      : s.src + " num-buffers=%N ! " + caps;
  return src + " ! " + before + "colorclassify name=cc model=\"" + s.model + "\" " +
      cc_props + " ! " + after + "fakesink sync=false";
}

static std::string
with_frames (std::string d, int n)
{
  size_t i = d.find ("%N");
  if (i != std::string::npos)
    d.replace (i, 2, std::to_string (n));
  return d;
}

// Candidate and target fraction of a frame under the model (the library alone).
static void
scene_fractions (Scene &s, int w, int h)
{
  cs_model m;
  char *err = nullptr;
  if (cs_model_load (s.model.c_str (), &m, &err) != CS_OK)
    die (1, "model: %s", err ? err : "?");
  free (err);
  cs_classifier *cls = nullptr;
  if (cs_classifier_create (&m, nullptr, &cls) != CS_OK)
    die (1, "%s", "classifier");
  std::vector<uint8_t> mask ((size_t) w * h);
  cs_classify_stats st;
  cs_image img = { s.frames[0].data (), w, h, 3 * w, CS_PIX_RGB };
  for (int i = 0; i < 5; i++)
    cs_classifier_run (cls, &img, cs_rect { 0, 0, w, h }, nullptr, mask.data (), nullptr, w,
        &st);
  s.cand_frac = (double) st.n_candidates / st.n_pixels;
  s.target_frac = (double) st.n_target / st.n_pixels;
  cs_classifier_destroy (cls);
}

// The library parts on the scene's frames, in this thread, interleaved: the classifier
// (full frame), the blob stage on its mask (run-length path within the classifier's
// target box, as the element runs it, and the full-frame OpenCV path cfg.dense),
// OpenCV HSV + inRange. Medians, ms.
static void
library_breakdown (const Scene &s, int w, int h, int reps, double *t_cls, double *t_blob,
    double *t_dense, double *t_cv)
{
  cs_model m;
  char *err = nullptr;
  if (cs_model_load (s.model.c_str (), &m, &err) != CS_OK)
    die (1, "model: %s", err ? err : "?");
  free (err);
  cs_classifier *cls = nullptr;
  if (cs_classifier_create (&m, nullptr, &cls) != CS_OK)
    die (1, "%s", "classifier");
  cs_blob_config bc;
  cs_blob_config_default (&bc);
  cs_blob *bs = nullptr, *bd = nullptr;
  cs_blob_create (&bc, &bs);
  bc.dense = true;
  cs_blob_create (&bc, &bd);
  std::vector<uint8_t> prob ((size_t) w * h), mask ((size_t) w * h);
  std::vector<int8_t> light ((size_t) w * h);
  std::vector<cs_span> spans ((size_t) h);
  cv::Mat hsv, cvm;
  std::vector<double> a, b, c, d;
  for (int i = 0; i < reps + 2; i++) {
    const std::vector<uint8_t> &f = s.frames[(size_t) i % s.frames.size ()];
    cs_image img = { (uint8_t *) f.data (), w, h, 3 * w, CS_PIX_RGB };
    cs_classify_stats st;
    cs_target ts, td;
    const double t0 = cpu_ms ();
    cs_classifier_run (cls, &img, cs_rect { 0, 0, w, h }, prob.data (), mask.data (),
        light.data (), w, &st);
    const double t1 = cpu_ms ();
    cs_classifier_target_spans (cls, spans.data (), h);
    cs_blob_find_spans (bs, mask.data (), w, prob.data (), cs_rect { 0, 0, w, h },
        spans.data (), w, h, nullptr, &ts);
    const double t2 = cpu_ms ();
    cs_blob_find (bd, mask.data (), w, prob.data (), cs_rect { 0, 0, w, h }, w, h, nullptr, &td);
    const double t3 = cpu_ms ();
    cv::Mat frame (h, w, CV_8UC3, (void *) f.data ());
    cv::cvtColor (frame, hsv, cv::COLOR_RGB2HSV);
    cv::inRange (hsv, cv::Scalar (5, 100, 60), cv::Scalar (25, 255, 255), cvm);
    const double t4 = cpu_ms ();
    if (ts.lost != td.lost || (!ts.lost && (ts.cx != td.cx || ts.radius != td.radius)))
      die (1, "%s", "the run-length and the dense blob paths disagree");
    if (i >= 2) {
      a.push_back (t1 - t0);
      b.push_back (t2 - t1);
      c.push_back (t3 - t2);
      d.push_back (t4 - t3);
    }
  }
  *t_cls = median (a);
  *t_blob = median (b);
  *t_dense = median (c);
  *t_cv = median (d);
  cs_blob_destroy (bs);
  cs_blob_destroy (bd);
  cs_classifier_destroy (cls);
}

/* ---- streams per core ------------------------------------------------------------ */

static void
streams_per_core (const Scene &ball, int n_streams, double seconds, double *chain_ms,
    double *spc_chain, double *spc_process, double *fps_min)
{
  std::vector<GstElement *> ps;
  std::vector<Timing *> ts;
  for (int i = 0; i < n_streams; i++) {
    char d[1024];
    std::snprintf (d, sizeof d, "%s is-live=true ! video/x-raw,format=RGB,width=640,"
        "height=480,framerate=30/1 ! windowcrop name=wc ! colorclassify name=cc "
        "model=\"%s\" ! targetservo name=ts ! fakesink sync=false", BALL_SRC,
        ball.model.c_str ());
    GstElement *p = launch (d);
    Timing *t = new Timing ();
    t->baseline = false;
    t->skip = 30;
    attach (p, "wc", "ts", t);
    ps.push_back (p);
    ts.push_back (t);
  }
  for (GstElement *p : ps)
    if (gst_element_set_state (p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE)
      die (1, "%s", "a stream did not start");
  g_usleep ((gulong) (1.5 * G_USEC_PER_SEC));  // warm-up (the skipped frames)
  std::vector<long> k0;
  for (Timing *t : ts)
    k0.push_back (t->k);
  const double c0 = process_cpu_s ();
  const gint64 w0 = g_get_monotonic_time ();
  g_usleep ((gulong) (seconds * G_USEC_PER_SEC));
  const double c1 = process_cpu_s ();
  const gint64 w1 = g_get_monotonic_time ();
  std::vector<long> k1;
  for (Timing *t : ts)
    k1.push_back (t->k);
  for (GstElement *p : ps) {
    gst_element_set_state (p, GST_STATE_NULL);
    gst_object_unref (p);
  }
  const double wall = (w1 - w0) * 1e-6;
  std::vector<double> all;
  long frames = 0;
  *fps_min = INFINITY;
  for (size_t i = 0; i < ts.size (); i++) {
    all.insert (all.end (), ts[i]->el.begin (), ts[i]->el.end ());
    frames += k1[i] - k0[i];
    *fps_min = std::min (*fps_min, (k1[i] - k0[i]) / wall);
    delete ts[i];
  }
  if (all.empty () || frames == 0)
    die (1, "%s", "the streams delivered no frame");
  double mean = 0;
  for (double v : all)
    mean += v;
  mean /= all.size ();
  *chain_ms = mean;
  *spc_chain = (1000.0 / 30.0) / mean;
  // process: every thread of the process (sources, servo control threads, sinks)
  const double cpu_per_frame = (c1 - c0) / frames;
  *spc_process = (1.0 / 30.0) / cpu_per_frame;
}

/* ---- frame in → command bytes out ------------------------------------------------ */

struct Listener {
  int lfd = -1;
  std::mutex m;
  std::vector<gint64> arrivals;   // monotonic µs of each received chunk
  std::atomic<bool> quit { false };
};

static void *
listen_thread (void *p)
{
  Listener *L = (Listener *) p;
  while (!L->quit) {
    int fd = accept (L->lfd, nullptr, nullptr);
    if (fd < 0)
      break;
    uint8_t buf[4096];
    ssize_t n;
    while ((n = recv (fd, buf, sizeof buf, 0)) > 0) {
      std::lock_guard<std::mutex> g (L->m);
      L->arrivals.push_back (g_get_monotonic_time ());
    }
    close (fd);
  }
  return nullptr;
}

struct InTimes {
  std::mutex m;
  std::vector<gint64> t;
};

static GstPadProbeReturn
in_probe (GstPad *, GstPadProbeInfo *, gpointer user)
{
  InTimes *it = (InTimes *) user;
  std::lock_guard<std::mutex> g (it->m);
  it->t.push_back (g_get_monotonic_time ());
  return GST_PAD_PROBE_OK;
}

// Median over frames of (first bytes received after the frame entered colorclassify,
// before the next frame entered) − (frame in); *n_cmd frames had a command.
static double
command_latency (const Scene &ball, const std::vector<std::vector<uint8_t>> &frames, int n,
    int *n_cmd)
{
  Listener L;
  L.lfd = socket (AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a;
  std::memset (&a, 0, sizeof a);
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl (INADDR_LOOPBACK);
  if (bind (L.lfd, (struct sockaddr *) &a, sizeof a) < 0 || listen (L.lfd, 4) < 0)
    die (1, "%s", "listen");
  socklen_t al = sizeof a;
  getsockname (L.lfd, (struct sockaddr *) &a, &al);
  pthread_t th;
  pthread_create (&th, nullptr, listen_thread, &L);
  char d[1024];
  std::snprintf (d, sizeof d, "appsrc name=src format=time is-live=true caps=\"video/x-raw,"
      "format=RGB,width=640,height=480,framerate=30/1\" ! colorclassify name=cc "
      "model=\"%s\" ! targetservo name=s ! fakesink sync=false s.control ! pantiltsink "
      "device=tcp://127.0.0.1:%d protocol=pelco-d query-rate=0", ball.model.c_str (),
      ntohs (a.sin_port));
  GstElement *p = launch (d);
  InTimes it;
  GstElement *cc = gst_bin_get_by_name (GST_BIN (p), "cc");
  GstPad *sp = gst_element_get_static_pad (cc, "sink");
  gst_pad_add_probe (sp, GST_PAD_PROBE_TYPE_BUFFER, in_probe, &it, nullptr);
  gst_object_unref (sp);
  gst_object_unref (cc);
  if (gst_element_set_state (p, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE)
    die (1, "%s", "latency pipeline did not start");
  GstElement *src = gst_bin_get_by_name (GST_BIN (p), "src");
  const int stride = GST_ROUND_UP_4 (3 * 640);
  for (int i = 0; i < n; i++) {
    const std::vector<uint8_t> &f = frames[(size_t) i % frames.size ()];
    GstBuffer *b = gst_buffer_new_allocate (nullptr, (gsize) stride * 480, nullptr);
    GstMapInfo mi;
    gst_buffer_map (b, &mi, GST_MAP_WRITE);
    for (int y = 0; y < 480; y++)
      std::memcpy (mi.data + (size_t) stride * y, &f[(size_t) 3 * 640 * y], 3 * 640);
    gst_buffer_unmap (b, &mi);
    GST_BUFFER_PTS (b) = gst_util_uint64_scale (i, GST_SECOND, 30);
    GST_BUFFER_DURATION (b) = GST_SECOND / 30;
    gst_app_src_push_buffer (GST_APP_SRC (src), b);
    g_usleep (G_USEC_PER_SEC / 30);
  }
  g_usleep (100000);
  gst_object_unref (src);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (p);
  L.quit = true;
  shutdown (L.lfd, SHUT_RDWR);
  close (L.lfd);
  pthread_join (th, nullptr);
  std::vector<double> lat;
  {
    std::lock_guard<std::mutex> g (L.m);
    std::lock_guard<std::mutex> g2 (it.m);
    size_t j = 0;
    for (size_t i = 10; i < it.t.size (); i++) {   // the first frames: start-up
      const gint64 t_in = it.t[i], t_next = i + 1 < it.t.size () ? it.t[i + 1] : INT64_MAX;
      while (j < L.arrivals.size () && L.arrivals[j] < t_in)
        j++;
      if (j < L.arrivals.size () && L.arrivals[j] < t_next)
        lat.push_back ((L.arrivals[j] - t_in) * 1e-3);
    }
  }
  *n_cmd = (int) lat.size ();
  return median (lat);
}

/* ---- main ------------------------------------------------------------------------ */

int
main (int argc, char **argv)
{
  gst_init (&argc, &argv);
  int rounds = argc > 1 ? std::atoi (argv[1]) : 5;
  int per_round = argc > 2 ? std::atoi (argv[2]) : 30;
  int n_streams = argc > 3 ? std::atoi (argv[3]) : 8;
  rounds = std::max (rounds, 1);
  per_round = std::max (per_round, 8);
  n_streams = std::max (n_streams, 1);
  for (const char *e : { "colorclassify", "windowcrop", "targetservo", "pantiltsink",
          "videotestsrc", "appsrc", "appsink", "fakesink" }) {
    GstElementFactory *f = gst_element_factory_find (e);
    if (!f)
      die (2, "no element %s: run it with GST_PLUGIN_PATH_1_0=<build>/plugins "
          "(meson test -C build --benchmark element)", e);
    gst_object_unref (f);
  }
  cv::setNumThreads (1);
  const int W = 1920, H = 1080;
  gchar *tmp = g_dir_make_tmp ("bench-element-XXXXXX", nullptr);
  if (!tmp)
    die (1, "%s", "no temporary directory");
  const std::string dir = tmp;
  g_free (tmp);

  // The ball scene and its model: one condition from the ball's inner pixels.
  Scene ball;
  ball.name = "ball (videotestsrc)";
  ball.src = BALL_SRC;
  ball.frames = grab_frames (std::string (BALL_SRC), W, H, 4);
  {
    std::vector<uint8_t> px;
    for (const auto &f : ball.frames)
      for (size_t i = 0; i < (size_t) W * H; i++)
        if (f[3 * i] > 200 && f[3 * i + 1] > 90 && f[3 * i + 2] < 80)
          px.insert (px.end (), &f[3 * i], &f[3 * i] + 3);
    cs_model m;
    model_init (&m, 1);
    if (!condition_from_pixels (px.data (), (int) (px.size () / 3), 1.0, &m.cond[0]))
      die (1, "%s", "no ball pixels in the videotestsrc frames");
    ball.model = save_model (&m, dir, "ball.csm");
  }
  scene_fractions (ball, W, H);

  // Cluttered scenes: the synthetic ball with distractors, a 10-condition model.
  synth_scene s;
  synth_scene_default (&s, W, H);
  s.shadow = 1;
  const synth_light lights[10] = {
    synth_light_neutral (1.0), synth_light_neutral (0.2), synth_light_warm (1.0),
    synth_light_cool (1.0), synth_light_warm (0.2), synth_light_cool (0.2),
    synth_light_kelvin (4000, 1.0), synth_light_kelvin (5000, 0.5),
    synth_light_kelvin (10000, 0.6), synth_light_neutral (0.5),
  };
  std::string clutter_model;
  {
    cs_model m;
    model_init (&m, 10);
    for (int l = 0; l < 10; l++) {
      synth_scene q = s;
      q.light = lights[l];
      std::vector<uint8_t> rgb (3 * 600);
      synth_patch (&q, 600, 100u + l, rgb.data ());
      if (!condition_from_pixels (rgb.data (), 600, 0.1, &m.cond[l]))
        die (1, "%s", "synthetic patch without colour");
    }
    clutter_model = save_model (&m, dir, "clutter.csm");
  }
  struct { const char *name; synth_light light; int distractors; } cl[] = {
    { "clutter (neutral light, 4 distractors)", synth_light_neutral (0.8), 4 },
    { "clutter (warm light, 12 distractors)", synth_light_warm (0.6), 12 },
  };
  std::vector<Scene> scenes { ball };
  for (auto &c : cl) {
    Scene sc;
    sc.name = c.name;
    sc.model = clutter_model;
    for (int k = 0; k < 4; k++) {   // the ball moves a little from frame to frame
      synth_scene q = s;
      q.light = c.light;
      q.n_distractors = c.distractors;
      q.cx += 12 * k;
      q.cy += 5 * k;
      q.noise_seed = 1 + k;
      std::vector<uint8_t> f ((size_t) 3 * W * H);
      synth_render (&q, f.data (), 3 * W, nullptr, 0);
      sc.frames.push_back (std::move (f));
    }
    scene_fractions (sc, W, H);
    scenes.push_back (std::move (sc));
  }

  std::printf ("bench/element: colorclassify per frame (thread CPU) against OpenCV "
      "cvtColor(RGB2HSV)+inRange on the same frame, same thread; %dx%d RGB, %d rounds of "
      "%d frames\n", W, H, rounds, per_round);
  int status = 0;
  std::vector<Goal> goals;
  for (const Scene &sc : scenes) {
    std::printf ("scene %s: %.1f %% candidates, %.2f %% target pixels\n", sc.name.c_str (),
        100 * sc.cand_frac, 100 * sc.target_frac);
    std::vector<double> r_none, r_over, el_none, el_over, cvs;
    int found = 0, msgs = 0;
    for (int r = 0; r < rounds; r++) {
      const std::vector<std::vector<uint8_t>> *fr = sc.src.empty () ? &sc.frames : nullptr;
      Timing a = run_timed (with_frames (pipeline_for (sc, W, H, "display=none"), per_round),
          W, H, fr, per_round);
      Timing b = run_timed (with_frames (pipeline_for (sc, W, H, "display=overlay"), per_round),
          W, H, fr, per_round);
      const double ea = median (a.el), ca = median (a.cv), eb = median (b.el),
          cb = median (b.cv);
      el_none.push_back (ea);
      el_over.push_back (eb);
      cvs.push_back (ca);
      cvs.push_back (cb);
      r_none.push_back (ea / ca);
      r_over.push_back ((eb / cb) / (ea / ca));
      found += a.found;
      msgs += a.messages;
    }
    auto lo = [] (const std::vector<double> &v) { return *std::min_element (v.begin (), v.end ()); };
    auto hi = [] (const std::vector<double> &v) { return *std::max_element (v.begin (), v.end ()); };
    std::printf ("  colorclassify display=none   : %7.2f ms/frame (rounds %.2f–%.2f)\n",
        median (el_none), lo (el_none), hi (el_none));
    std::printf ("  OpenCV HSV + inRange         : %7.2f ms/frame (rounds %.2f–%.2f)\n",
        median (cvs), lo (cvs), hi (cvs));
    std::printf ("  ratio element / OpenCV       : %7.2f (rounds %.2f–%.2f)\n",
        median (r_none), lo (r_none), hi (r_none));
    std::printf ("  colorclassify display=overlay: %7.2f ms/frame; overlay / none %.3f "
        "(rounds %.3f–%.3f)\n", median (el_over), median (r_over), lo (r_over), hi (r_over));
    std::printf ("  target found in %d of %d frames\n", found, msgs);
    goals.push_back ({ "element / OpenCV, " + sc.name, median (r_none), GOAL_ELEMENT_RATIO,
        true });
    goals.push_back ({ "overlay / none, " + sc.name, median (r_over), GOAL_OVERLAY_RATIO,
        true });
    double l_cls, l_blob, l_dense, l_cv;
    library_breakdown (sc, W, H, std::max (per_round, 10), &l_cls, &l_blob, &l_dense, &l_cv);
    std::printf ("  library alone: cs_classifier_run %.2f ms (%.2f× OpenCV %.2f ms), "
        "cs_blob_find_spans %.3f ms (full-frame OpenCV path %.3f ms: %.1f×)\n", l_cls,
        l_cls / l_cv, l_cv, l_blob, l_dense, l_dense / l_blob);
    if (msgs == 0 || found < msgs / 2) {
      std::fprintf (stderr, "bench_element: the target was not found in scene %s: the "
          "figures above do not measure the tracking path\n", sc.name.c_str ());
      status = 1;
    }
  }

  // The search window: colorclassify behind windowcrop (mark mode) against the full
  // frame, both followed by targetservo (its feedback drives the window).
  {
    const Scene &sc = scenes[0];
    std::vector<double> r_win;
    double e_full = 0, e_win = 0;
    for (int r = 0; r < rounds; r++) {
      Timing a = run_timed (with_frames (pipeline_for (sc, W, H, "display=none", "",
                  "targetservo mode=static ! "), per_round), W, H, nullptr, per_round);
      Timing b = run_timed (with_frames (pipeline_for (sc, W, H, "display=none",
                  "windowcrop ! ", "targetservo mode=static ! "), per_round), W, H, nullptr,
          per_round);
      e_full = median (a.el);
      e_win = median (b.el);
      r_win.push_back ((median (a.el) / median (a.cv)) / (median (b.el) / median (b.cv)));
    }
    std::printf ("search window (windowcrop mode=mark, scene ball): full frame %.2f ms, "
        "window %.3f ms (last round); full / window %.1f× (rounds %.1f–%.1f)\n", e_full,
        e_win, median (r_win), *std::min_element (r_win.begin (), r_win.end ()),
        *std::max_element (r_win.begin (), r_win.end ()));
  }

  // Streams per core.
  {
    double chain_ms, spc_chain, spc_proc, fps_min;
    streams_per_core (scenes[0], n_streams, 5.0, &chain_ms, &spc_chain, &spc_proc, &fps_min);
    std::printf ("streams: %d × 640x480@30 videotestsrc ! windowcrop ! colorclassify ! "
        "targetservo in one process: chain %.3f ms/frame → %.1f streams per core; whole "
        "process (sources and all threads) %.1f streams per core; slowest stream %.1f fps\n",
        n_streams, chain_ms, spc_chain, spc_proc, fps_min);
    goals.push_back ({ "streams per core (whole process)", spc_proc, GOAL_STREAMS_PER_CORE,
        false });
    goals.push_back ({ "slowest of the streams, fps", fps_min, GOAL_STREAM_FPS, false });
  }

  // Frame in → command bytes out.
  {
    std::vector<std::vector<uint8_t>> small = grab_frames (std::string (BALL_SRC), 640, 480, 30);
    int n_cmd = 0;
    const double lat = command_latency (scenes[0], small, 150, &n_cmd);
    std::printf ("latency: frame into colorclassify → pantiltsink's command bytes on TCP "
        "loopback: median %.3f ms over %d commanded frames\n", lat, n_cmd);
    goals.push_back ({ "latency frame in → command out, median ms", lat, GOAL_LATENCY_MS,
        true });
    if (n_cmd < 20) {
      std::fprintf (stderr, "bench_element: too few commands arrived (%d)\n", n_cmd);
      status = 1;
    }
  }
  g_unlink (ball.model.c_str ());
  g_unlink (clutter_model.c_str ());
  g_rmdir (dir.c_str ());

  int short_of = 0;
  std::printf ("goals (issue 14):\n");
  for (const Goal &g : goals) {
    const bool ok = goal_met (g);
    short_of += !ok;
    std::printf ("  %-13s %-58s %8.3f (goal %s %.2f)\n", ok ? "ok" : "SHORT OF GOAL",
        g.what.c_str (), g.value, g.at_most ? "≤" : "≥", g.goal);
  }
  if (short_of)
    std::printf ("%d of %zu figures SHORT OF GOAL\n", short_of, goals.size ());
  return status ? status : short_of ? 3 : 0;
}
