#!/usr/bin/env python3
"""tests/interop/onvif_loop.py — the closed loop around a pan-tilt head this project did
not write: ipycam's digital PTZ (PyPI ipycam 1.3.0, onvif_camera.py --video) crops a
rendered scene with a moving ball by its own PTZ state and streams the crops; our
pipeline closes the loop through its ONVIF service, as a user would:

  fdsrc (the camera's stream) ! rawvideoparse 320x180 ! colorclassify ! targetservo hfov=60
    s.control ! queue ! pantiltsink protocol=onvif device=http://… onvif-pan-range=49.6
      onvif-tilt-range=27.9 head-max-rate=49.6 query-rate=FPS

The ranges are the small-angle degrees of ipycam's ±1 (pan: 240 output px at f =
277 px, tilt 135 px). The head's dynamics are ipycam's: pantiltsink slews with
AbsoluteMove setpoints and ipycam jumps to each. Scored on the camera's own truth
(where the ball is in the frame it streamed): RMS centring error from 2 s on, % of
the width, frames with the ball out of view; the same with PI alone (targetservo
init-frames=100000, its maximum: phase 2 never entered, which is checked). Issue 13's goal: every run <= 2 %, never out
of view, phase 2 reached, and phase 2 no worse than PI alone. What holds today is
asserted; the goal is printed beside it.

usage: onvif_loop.py SOURCE_DIR BUILD_DIR
"""
import csv
import math
import os
import socket
import subprocess
import sys
import tempfile

src, build = sys.argv[1], sys.argv[2]
SECONDS = 15
# (fps, RMS % bound, margin over PI alone) that hold today (issue 13's goals: 2 %, 0).
# Measured 2026-12-24 (wall-clock loops on a shared 2-core machine), PI alone for real
# (init-frames=100000; until 52917ca init-frames=1000000 was out of range and left at
# its default, so the "PI alone" runs were full runs). Before the limit-cycle guard
# low-passed the feed-forward from its first level (servo.h), 6 of 30 runs at 10 fps
# rang at 1.9-3.9 %; after, 10 fps 0.67-1.12 % in 16 runs and 1.89 once (PI alone
# 0.76), 15 fps 0.47-0.77 in 5 of 10 runs and 1.01-1.36 in the others (PI alone
# 0.39-0.62, and 1.04-1.33 in 3 of 9), 30 fps 0.41-0.92 (PI alone 0.32-0.40: phase 2
# still loses there); never out of view.
RUNS = [(10, 2.5, 2.0), (15, 2.5, 1.5), (30, 2.5, 1.0)]
failures = []


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def learn(tmp):
    d = os.path.join(tmp, "learn")
    os.mkdir(d)
    subprocess.run([sys.executable, os.path.join(src, "tests", "interop", "onvif_camera.py"),
                    os.path.join(tmp, "learn.log"), "--learn", d], check=True)
    model = os.path.join(tmp, "ball.csm")
    subprocess.run([os.path.join(build, "tools", "colorservo-learn"), "-q", "--region",
                    "154,84,12,12", "-o", model, os.path.join(d, "%05d.png")], check=True)
    return model


def run(tmp, model, fps, pi_only):
    tag = "%d-%s" % (fps, "pi" if pi_only else "full")
    truth, tel = os.path.join(tmp, tag + ".truth"), os.path.join(tmp, tag + ".csv")
    port = free_port()
    peer = subprocess.Popen(
        [sys.executable, os.path.join(src, "tests", "interop", "onvif_camera.py"),
         os.path.join(tmp, tag + ".log"), "--video", str(fps), str(SECONDS), truth],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
        env=dict(os.environ, ONVIF_PORT=str(port)))
    line = peer.stderr.readline().decode()      # "port N": listening
    if not line.startswith("port"):
        sys.exit("FAIL: the camera did not start: %r" % line)
    env = dict(os.environ, GST_PLUGIN_PATH_1_0=os.path.join(build, "plugins"))
    cmd = ["gst-launch-1.0", "-q", "fdsrc", "fd=0", "blocksize=172800", "!",
           "rawvideoparse", "format=rgb", "width=320", "height=180",
           "framerate=%d/1" % fps, "!", "colorclassify", "model=" + model, "!",
           "targetservo", "name=s", "hfov=60", "target-diameter=0.2", "telemetry=" + tel]
    if pi_only:
        cmd.append("init-frames=100000")
    cmd += ["!", "fakesink", "sync=false", "s.control", "!", "queue", "max-size-buffers=2",
            "leaky=downstream", "!", "pantiltsink",
            "device=http://127.0.0.1:%d/onvif/ptz_service" % port, "protocol=onvif",
            "onvif-pan-range=49.6", "onvif-tilt-range=27.9", "head-max-rate=49.6",
            "query-rate=%d" % fps]
    g = subprocess.run(cmd, env=env, stdin=peer.stdout, capture_output=True, text=True,
                       timeout=SECONDS + 60)
    peer.stdout.close()
    peer.wait(timeout=30)
    if g.returncode != 0:
        sys.exit("FAIL: pipeline exit %d\n%s%s" % (g.returncode, g.stdout, g.stderr))
    e, oov = [], 0
    for row in open(truth):
        t, bx, by, _, _ = (float(v) for v in row.split())
        if t < 2:
            continue
        if not (0 <= bx < 320 and 0 <= by < 180):
            oov += 1
        else:
            e.append((bx - 160) ** 2 + (by - 90) ** 2)
    rms = 100 * math.sqrt(sum(e) / len(e)) / 320 if e else float("inf")
    rows = list(csv.DictReader(open(tel)))
    p2 = sum(1 for r in rows if r.get("pan_phase") == "2")
    return rms, oov, p2, len(rows)


with tempfile.TemporaryDirectory(prefix="cs-onvif-loop-") as tmp:
    model = learn(tmp)
    print("onvif-loop: ipycam's digital PTZ over ONVIF, %d s per run; RMS centring error "
          "%% of width from 2 s on, frames out of view, frames in phase 2" % SECONDS)
    for fps, bound, margin in RUNS:
        rms, oov, p2, n = run(tmp, model, fps, False)
        pi, pi_oov, pi_p2, _ = run(tmp, model, fps, True)
        if pi_p2:
            sys.exit("FAIL: the PI-alone run entered phase 2 in %d frames" % pi_p2)
        print("onvif-loop: %2d fps: %.2f %% (PI alone %.2f %%), out of view %d (%d), "
              "phase 2 in %d of %d frames; asserted <= %.1f %%, 0 out, PI + %.2f; goal "
              "<= 2 %%, 0 out, phase 2 reached, no worse than PI"
              % (fps, rms, pi, oov, pi_oov, p2, n, bound, margin), flush=True)
        if rms > bound or oov or pi_oov or rms > pi + margin:
            failures.append("%d fps" % fps)
if failures:
    sys.exit("FAIL: beyond what is asserted: " + ", ".join(failures))
print("PASS")
