#!/usr/bin/env python3
"""Embedding colorservo in a Python/GI application: run a pipeline, print the target
of every frame from the buffer metas and from colorclassify's element messages.

    track.py [--frames N] [--model PATH] [--pipeline DESCRIPTION]

Without --pipeline, a first pipeline learns a ball's colour model from the simulated
camera (pantiltsimsrc, no head) into --model (when that file does not exist yet), then
the ball is tracked on a figure eight, the frames scaled by videoscale to half size
before the application sees them:

    pantiltsimsrc ... width=320 height=240 ! colorclassify model=... message-interval=1
      ! videoscale ! video/x-raw,width=160,height=120 ! appsink name=sink

A --pipeline of your own must end in an appsink named "sink" and hold a colorclassify
with message-interval=1 (a camera: v4l2src ! videoconvert ! colorclassify model=...).

Each frame gives one line of key=value fields (the reference, share/doc/colorservo,
explains them):
  frame, pts (s)          buffer timestamp
  found                   1 when the target ROI says the target was found
  cx, cy, radius, confidence, rect   from the "target" ROI meta (id 0x43530001), in
                          the coordinates of the frame the application receives
  msg-cx, msg-cy          from the "colorclassify" element message, in the
                          coordinates of the frame colorclassify processed
  truth-cx, truth-cy      from the "ground-truth" ROI meta (id 0x43530003) of the
                          simulator, when present
Exit status: 0 when the pipeline reached EOS, 1 on a pipeline error, 2 on bad usage.
"""
import argparse
import os
import sys
import tempfile

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstVideo", "1.0")
gi.require_version("GstApp", "1.0")
from gi.repository import Gst, GstApp, GstVideo  # noqa: E402

# ROI ids of the colorservo metas (reference: metas.md).
TARGET_ID = 0x43530001
WINDOW_ID = 0x43530002
GROUND_TRUTH_ID = 0x43530003

# Learning: the ball rests at the image centre under the room's light; colorclassify
# learns from an 8 px square inside it and writes the model.
LEARN_PIPELINE = (
    "pantiltsimsrc is-live=false num-buffers=60 scenario=static "
    "lighting=steady protocol=none width=320 height=240 seed=7 "
    "! colorclassify learn=true learn-region=156,116,8,8 learn-frames=50 "
    "model=\"{model}\" message-interval=0 ! fakesink")
# Tracking: the ball moves on a figure eight; the application sees half-size frames.
DEFAULT_PIPELINE = (
    "pantiltsimsrc is-live=false num-buffers={frames} scenario=figure-eight "
    "lighting=steady protocol=none width=320 height=240 seed=3 "
    "! colorclassify model=\"{model}\" message-interval=1 "
    "! videoscale ! video/x-raw,width=160,height=120 ! appsink name=sink sync=false")


def run_to_eos(desc):
    """Runs a pipeline to its end; None on success, else the error text."""
    pipeline = Gst.parse_launch(desc)
    pipeline.set_state(Gst.State.PLAYING)
    msg = pipeline.get_bus().timed_pop_filtered(
        Gst.CLOCK_TIME_NONE, Gst.MessageType.EOS | Gst.MessageType.ERROR)
    pipeline.set_state(Gst.State.NULL)
    if msg.type == Gst.MessageType.ERROR:
        err, dbg = msg.parse_error()
        return "%s: %s" % (msg.src.get_name(), err.message)
    return None


def target_from_buffer(buf):
    """The target ROI's fields, or None when the buffer carries none."""
    roi = GstVideo.buffer_get_video_region_of_interest_meta_id(buf, TARGET_ID)
    if roi is None:
        return None
    s = roi.get_param("colorservo/target")
    if s is None:
        return None
    return {
        "found": 0 if s.get_value("lost") else 1,
        "cx": s.get_value("cx"), "cy": s.get_value("cy"),
        "radius": s.get_value("radius"), "confidence": s.get_value("confidence"),
        "rect": "%d,%d,%dx%d" % (roi.x, roi.y, roi.w, roi.h),
    }


def truth_from_buffer(buf):
    roi = GstVideo.buffer_get_video_region_of_interest_meta_id(buf, GROUND_TRUTH_ID)
    s = roi.get_param("colorservo/ground-truth") if roi is not None else None
    if s is None:
        return None
    return {"truth-cx": s.get_value("cx"), "truth-cy": s.get_value("cy")}


def fmt(v):
    return "%.3f" % v if isinstance(v, float) else str(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=90, help="frames of the default pipeline")
    ap.add_argument("--model", help="model file the default pipeline learns (temporary)")
    ap.add_argument("--pipeline", help="a pipeline description ending in appsink name=sink")
    args = ap.parse_args()
    if args.frames <= 0:
        ap.error("--frames must be positive")

    Gst.init(None)
    tmpdir = None
    if args.pipeline:
        desc = args.pipeline
    else:
        model = args.model
        if not model:
            tmpdir = tempfile.TemporaryDirectory(prefix="track-")
            model = os.path.join(tmpdir.name, "ball.csm")
        if not os.path.exists(model):
            print("track.py: learning the ball's colour model into %s" % model,
                  file=sys.stderr)
            err = run_to_eos(LEARN_PIPELINE.format(model=model))
            if err:
                print("track.py: learning failed: %s" % err, file=sys.stderr)
                return 1
        desc = DEFAULT_PIPELINE.format(frames=args.frames, model=model)
    try:
        pipeline = Gst.parse_launch(desc)
    except gi.repository.GLib.Error as e:
        print("track.py: bad pipeline: %s" % e.message, file=sys.stderr)
        return 2
    sink = pipeline.get_by_name("sink")
    if not isinstance(sink, GstApp.AppSink):
        print("track.py: the pipeline has no appsink named \"sink\"", file=sys.stderr)
        return 2

    frames = {}     # pts -> fields, printed once both the buffer and the message are in
    order = []

    def record(pts, fields):
        if pts not in frames:
            frames[pts] = {}
            order.append(pts)
        frames[pts].update(fields)

    def flush(final):
        while order:
            f = frames[order[0]]
            if not final and not ("msg" in f and "buf" in f):
                break
            pts = order.pop(0)
            del frames[pts]
            f.pop("msg", None)
            f.pop("buf", None)
            keys = ["frame", "pts", "found", "cx", "cy", "radius", "confidence", "rect",
                    "msg-cx", "msg-cy", "truth-cx", "truth-cy"]
            print(" ".join("%s=%s" % (k, fmt(f[k])) for k in keys if k in f), flush=True)

    bus = pipeline.get_bus()
    pipeline.set_state(Gst.State.PLAYING)
    status = 0
    n = 0
    eos = False
    while not eos:
        sample = sink.try_pull_sample(10 * Gst.MSECOND)
        if sample is not None:
            buf = sample.get_buffer()
            fields = {"buf": 1, "pts": buf.pts / Gst.SECOND}
            t = target_from_buffer(buf)
            if t is not None:
                fields.update(t)
            g = truth_from_buffer(buf)
            if g is not None:
                fields.update(g)
            record(buf.pts, fields)
        while True:
            msg = bus.pop()
            if msg is None:
                break
            if msg.type == Gst.MessageType.ELEMENT:
                s = msg.get_structure()
                if s is not None and s.get_name() == "colorclassify":
                    f = {"msg": 1, "frame": s.get_value("frame")}
                    if not s.get_value("lost"):
                        f.update({"msg-cx": s.get_value("cx"), "msg-cy": s.get_value("cy")})
                    record(s.get_value("timestamp"), f)
            elif msg.type == Gst.MessageType.ERROR:
                err, dbg = msg.parse_error()
                print("track.py: error from %s: %s (%s)" % (msg.src.get_name(), err.message,
                      dbg), file=sys.stderr)
                status = 1
                eos = True
            elif msg.type == Gst.MessageType.EOS:
                eos = True
        flush(False)
        n += 1
    # what the appsink still holds after EOS
    while True:
        sample = sink.try_pull_sample(0)
        if sample is None:
            break
        buf = sample.get_buffer()
        fields = {"buf": 1, "pts": buf.pts / Gst.SECOND}
        fields.update(target_from_buffer(buf) or {})
        fields.update(truth_from_buffer(buf) or {})
        record(buf.pts, fields)
    flush(True)
    pipeline.set_state(Gst.State.NULL)
    return status


if __name__ == "__main__":
    sys.exit(main())
