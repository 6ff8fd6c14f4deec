#!/usr/bin/python3
"""tests/examples — the embedding examples and the ROI lookup from Python/GI.

  check-examples.py py  EXAMPLE_PY  : runs examples/track.py (its own learning, 90
        frames through videoscale 320x240 -> 160x120)
  check-examples.py c   EXAMPLE_EXE : runs the C example the same way
  check-examples.py gi              : GstVideo.buffer_get_video_region_of_interest_meta_id
        from Python with windowcrop upstream, through videoscale and videocrop
Each asserts: the target found in every tracked frame (the simulator's ball is always
in view), its ROI centre within 2 px of the simulator's ground truth, and equal to the
element message's centre scaled by 1/2 within 1e-3 px (the meta's params scaled by
the transform, not re-measured). Exit 77 (skip) when python3-gi or the GStreamer
typelibs are missing."""
import os
import subprocess
import sys
import tempfile

try:
    import gi
    gi.require_version("Gst", "1.0")
    gi.require_version("GstVideo", "1.0")
    gi.require_version("GstApp", "1.0")
    from gi.repository import Gst, GstApp, GstVideo  # noqa: F401
except (ImportError, ValueError) as e:
    print("SKIP: python3-gi / gir1.2-gstreamer-1.0 / gir1.2-gst-plugins-base-1.0: %s" % e)
    sys.exit(77)

TARGET_ID, WINDOW_ID, GT_ID = 0x43530001, 0x43530002, 0x43530003
FRAMES = 90
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def fields(line):
    return dict(kv.split("=", 1) for kv in line.split()[1:] if "=" in kv) if line else {}


def judge(rows, label):
    """rows: list of dicts with found, cx, cy, truth-cx, truth-cy, msg-cx, msg-cy."""
    check(len(rows) == FRAMES, "%s: %d frames printed, want %d" % (label, len(rows), FRAMES))
    found = [r for r in rows if r.get("found") == "1"]
    check(len(found) == len(rows), "%s: target found in %d of %d frames"
          % (label, len(found), len(rows)))
    err = [max(abs(float(r["cx"]) - float(r["truth-cx"])),
               abs(float(r["cy"]) - float(r["truth-cy"]))) for r in found if "truth-cx" in r]
    check(len(err) == len(found), "%s: ground-truth ROI missing in %d frames"
          % (label, len(found) - len(err)))
    worst = max(err) if err else float("inf")
    check(worst <= 2.0, "%s: ROI centre %.2f px from the truth (bound 2)" % (label, worst))
    scale = [max(abs(float(r["msg-cx"]) / 2 - float(r["cx"])),
                 abs(float(r["msg-cy"]) / 2 - float(r["cy"]))) for r in found if "msg-cx" in r]
    check(len(scale) == len(found), "%s: %d frames without a message"
          % (label, len(found) - len(scale)))
    ws = max(scale) if scale else float("inf")
    check(ws < 1e-3, "%s: ROI centre vs message/2 off by %.4f px" % (label, ws))
    print("%s: %d frames, found %d, worst |ROI - truth| %.2f px, worst |ROI - msg/2| %.5f px"
          % (label, len(rows), len(found), worst, ws))


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
    check(p.returncode == 0, "%s exited %d" % (cmd[0], p.returncode))
    return p.stdout.splitlines()


def example_py(path):
    with tempfile.TemporaryDirectory() as d:
        lines = run([sys.executable, path, "--frames", str(FRAMES),
                     "--model", os.path.join(d, "ball.csm")])
    judge([fields("x " + l) for l in lines if l.startswith("frame=")], "track.py")
    # bad usage is an error, not a traceback
    p = subprocess.run([sys.executable, path, "--pipeline", "fakesrc ! fakesink"],
                       capture_output=True, text=True, timeout=60)
    check(p.returncode == 2 and "Traceback" not in p.stderr,
          "track.py without an appsink: exit %d, %s" % (p.returncode, p.stderr.strip()))


def example_c(path):
    with tempfile.TemporaryDirectory() as d:
        lines = run([path, os.path.join(d, "ball.csm"), str(FRAMES)])
    bufs = [fields(l) for l in lines if l.startswith("buffer ")]
    msgs = {f["pts"]: f for f in (fields(l) for l in lines if l.startswith("message "))}
    rows = []
    for b in bufs:
        m = msgs.get(b["pts"])
        if m and m.get("lost") == "0":
            b["msg-cx"], b["msg-cy"] = m["cx"], m["cy"]
        rows.append(b)
    judge(rows, "track (C)")
    p = subprocess.run([path, "/nonexistent", "x"], capture_output=True, text=True, timeout=60)
    check(p.returncode == 2, "C example with FRAMES=x: exit %d" % p.returncode)


def gi_lookup():
    """windowcrop upstream puts a search-window ROI before the target's: each is reached
    by its own id, through videoscale; through videocrop the custom meta keeps the
    target as measured."""
    Gst.init(None)
    with tempfile.TemporaryDirectory() as d:
        model = os.path.join(d, "ball.csm")
        learn = Gst.parse_launch(
            "pantiltsimsrc is-live=false num-buffers=60 scenario=static lighting=steady "
            "protocol=none width=320 height=240 seed=7 ! colorclassify learn=true "
            "learn-region=156,116,8,8 learn-frames=50 model=\"%s\" message-interval=0 "
            "! fakesink" % model)
        learn.set_state(Gst.State.PLAYING)
        msg = learn.get_bus().timed_pop_filtered(60 * Gst.SECOND,
                                                 Gst.MessageType.EOS | Gst.MessageType.ERROR)
        learn.set_state(Gst.State.NULL)
        check(msg is not None and msg.type == Gst.MessageType.EOS, "learning pipeline failed")
        for tail, sx in (("videoscale ! video/x-raw,width=640,height=480", 2.0),
                         ("videocrop left=40 top=20", None)):
            p = Gst.parse_launch(
                "pantiltsimsrc is-live=false num-buffers=30 scenario=figure-eight "
                "lighting=steady protocol=none width=320 height=240 seed=3 "
                "! windowcrop ! colorclassify model=\"%s\" message-interval=0 ! %s "
                "! appsink name=sink sync=false" % (model, tail))
            sink = p.get_by_name("sink")
            p.set_state(Gst.State.PLAYING)
            n = hits = 0
            while True:
                sample = sink.try_pull_sample(10 * Gst.SECOND)
                if sample is None:
                    break
                buf = sample.get_buffer()
                n += 1
                cm = buf.get_custom_meta("colorservo-target")
                check(cm is not None, "%s: no colorservo-target custom meta" % tail)
                if cm is None:
                    continue
                meas = cm.get_structure()
                if sx is None:
                    check(meas.get_value("frame-width") == 320,
                          "custom meta frame-width %s" % meas.get_value("frame-width"))
                    hits += 0 if meas.get_value("lost") else 1
                    continue
                t = GstVideo.buffer_get_video_region_of_interest_meta_id(buf, TARGET_ID)
                w = GstVideo.buffer_get_video_region_of_interest_meta_id(buf, WINDOW_ID)
                g = GstVideo.buffer_get_video_region_of_interest_meta_id(buf, GT_ID)
                check(t is not None and GstVideo.buffer_get_video_region_of_interest_meta_id(
                    buf, 0) is None, "%s: target ROI by id / no ROI with id 0" % tail)
                if t is None:
                    continue
                ts = t.get_param("colorservo/target")
                check(ts is not None, "%s: target params lost" % tail)
                check(w is not None and w.get_param("colorservo/window") is not None,
                      "%s: search-window ROI by id" % tail)
                check(g is not None and g.get_param("colorservo/ground-truth") is not None,
                      "%s: ground-truth ROI by id" % tail)
                if ts is None or ts.get_value("lost"):
                    continue
                hits += 1
                check(abs(ts.get_value("cx") - sx * meas.get_value("cx")) < 1e-9,
                      "%s: ROI cx %.3f, measured %.3f" % (tail, ts.get_value("cx"),
                                                          meas.get_value("cx")))
                if g is not None:
                    e = abs(ts.get_value("cx") - g.get_param("colorservo/ground-truth")
                            .get_value("cx"))
                    check(e < 4.0 * sx, "%s: ROI cx %.2f px from the truth (bound %g)"
                          % (tail, e, 4.0 * sx))
            p.set_state(Gst.State.NULL)
            check(n == 30 and hits == n, "%s: %d buffers, target found in %d" % (tail, n, hits))
            print("gi %s: %d buffers, target found in %d" % (tail, n, hits))


def main():
    mode = sys.argv[1]
    if mode == "py":
        example_py(sys.argv[2])
    elif mode == "c":
        example_c(sys.argv[2])
    else:
        gi_lookup()
    if failures:
        print("%d failure(s)" % len(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
