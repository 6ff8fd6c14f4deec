#!/usr/bin/env python3
"""tests/interop/onvif_pantiltsink.py — pantiltsink protocol=onvif against ipycam's
ONVIF PTZ service (onvif_camera.py), through the element as a user runs it:

  fdsrc ! pantiltsink device=http://127.0.0.1:PORT/onvif/ptz_service protocol=onvif
      head-max-rate=90 onvif-pan-range=180 onvif-tilt-range=90 query-rate=10

fed PTC1 command lines (docs/reference/control-pad.md) on stdin: turn at 30 / -15 deg/s
for 2 s, stop, go to (-20, 10). Checked on the camera's own state (its log, generic
units x 180 / 90 degrees) and on pantiltsink's pose messages (GetStatus replies).
Then colorservo-ptz (--protocol onvif) against a fresh camera: goto, query, move and
stop, a goto beyond the range refused.

usage: onvif_pantiltsink.py SOURCE_DIR BUILD_DIR
"""
import os
import re
import subprocess
import sys
import tempfile
import time

src, build = sys.argv[1], sys.argv[2]
PAN_RANGE, TILT_RANGE = 180.0, 90.0
failures = []


def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what, flush=True)
    if not ok:
        failures.append(what)


def cam_at(log, t):
    """The camera's (pan, tilt) in degrees at its time t (the last row before t)."""
    last = None
    for row in log:
        if row[0] > t:
            break
        last = row
    return last[1] * PAN_RANGE, last[2] * TILT_RANGE


with tempfile.TemporaryDirectory(prefix="cs-onvif-") as tmp:
    camlog = os.path.join(tmp, "camera.log")
    cam = subprocess.Popen([sys.executable, os.path.join(src, "tests", "interop",
                                                        "onvif_camera.py"), camlog],
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    line = cam.stdout.readline()
    m = re.match(r"port (\d+)", line)
    if not m:
        sys.exit("FAIL: the ONVIF camera did not start: %r" % line)
    port = int(m.group(1))
    print("ipycam ONVIF PTZ service on 127.0.0.1:%d" % port, flush=True)
    env = dict(os.environ, GST_PLUGIN_PATH_1_0=os.path.join(build, "plugins"))
    sink = subprocess.Popen(
        ["gst-launch-1.0", "-m", "fdsrc", "fd=0", "!", "pantiltsink",
         "device=http://127.0.0.1:%d/onvif/ptz_service" % port, "protocol=onvif",
         "head-max-rate=90", "onvif-pan-range=%g" % PAN_RANGE,
         "onvif-tilt-range=%g" % TILT_RANGE, "query-rate=10", "fault-is-error=true"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, env=env)
    t0 = time.monotonic()

    def send(seq, mode, pan=0, tilt=0, pr=0, tr=0):
        sink.stdin.write("PTC1 seq=%d t=-1 mode=%s pan=%g tilt=%g pan_rate=%g "
                         "tilt_rate=%g\n" % (seq, mode, pan, tilt, pr, tr))
        sink.stdin.flush()
        return time.monotonic() - t0

    time.sleep(0.5)
    t_vel = send(0, "vel", pr=30, tr=-15)
    time.sleep(2.0)
    t_stop = send(1, "stop")
    time.sleep(0.6)
    send(2, "abs", pan=-20, tilt=10)         # slewed at max-pan-rate: ~1.4 s
    time.sleep(2.5)
    out, _ = sink.communicate(timeout=30)     # closes stdin: EOS
    cam.stdin.close()
    cam.wait(timeout=10)
    log = [tuple(float(v) for v in r.split()) for r in open(camlog) if r.strip()]

# the camera's clock started before ours: align on its first movement
moving = [r for r in log if abs(r[1]) > 1e-6]
check(bool(moving), "the camera moved at all")
if failures:
    print(out[-3000:])
    sys.exit(1)
tc0 = moving[0][0] - 0.05                    # camera time of the vel command, ±50 ms
stop_c = tc0 + (t_stop - t_vel)
p_stop, t_stopd = cam_at(log, stop_c + 0.3)
check(abs(p_stop - 30 * (t_stop - t_vel)) < 6.0 and abs(t_stopd + 15 * (t_stop - t_vel)) < 3.0,
      "turned at 30 / -15 deg/s for %.2f s: camera at pan %.1f, tilt %.1f deg (expected "
      "%.1f, %.1f, within 6 / 3)" % (t_stop - t_vel, p_stop, t_stopd, 30 * (t_stop - t_vel),
                                     -15 * (t_stop - t_vel)))
p_still, t_still = cam_at(log, stop_c + 0.55)
check(abs(p_still - p_stop) < 0.05 and abs(t_still - t_stopd) < 0.05,
      "stopped: pan %.2f -> %.2f over 0.25 s" % (p_stop, p_still))
p_end, t_end = cam_at(log, log[-1][0])
check(abs(p_end + 20) < 0.5 and abs(t_end - 10) < 0.5,
      "went to (-20, 10): camera at (%.2f, %.2f) deg" % (p_end, t_end))
poses = [(float(a), float(b), float(c)) for a, b, c in re.findall(
    r"pantiltsink-pose, pan=\(double\)([-0-9.e]+), tilt=\(double\)([-0-9.e]+), "
    r"pan-rate=\(double\)([-0-9.e]+)", out)]
check(len(poses) >= 30, "%d pose reports from GetStatus (query-rate 10 over ~5.6 s)"
      % len(poses))
if poses:
    rates = [r for _, _, r in poses if abs(r) > 1]
    check(any(abs(r - 30) < 3 for r in rates),
          "pose rate while turning near 30 deg/s (seen %s)" % sorted(set(round(r) for r in rates)))
    check(abs(poses[-1][0] - p_end) < 0.5 and abs(poses[-1][1] - t_end) < 0.5,
          "last reported pose (%.2f, %.2f) = the camera's (%.2f, %.2f)"
          % (poses[-1][0], poses[-1][1], p_end, t_end))
check("ERROR" not in out and "link-down" not in out, "no error, no link fault")

# colorservo-ptz, the command-line check of a head, on the same camera: a goto, then
# a query reads it back (ipycam jumps to a setpoint), an out-of-range goto is refused.
with tempfile.TemporaryDirectory(prefix="cs-onvif-ptz-") as tmp:
    cam = subprocess.Popen([sys.executable, os.path.join(src, "tests", "interop",
                                                        "onvif_camera.py"),
                            os.path.join(tmp, "camera.log")],
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    m = re.match(r"port (\d+)", cam.stdout.readline())
    ptz = [os.path.join(build, "tools", "colorservo-ptz"), "--device",
           "http://127.0.0.1:%d/onvif/ptz_service" % int(m.group(1)) if m else "?",
           "--protocol", "onvif", "--onvif-pan-range", "%g" % PAN_RANGE,
           "--onvif-tilt-range", "%g" % TILT_RANGE]
    g = subprocess.run(ptz + ["goto", "33.5", "-12"], capture_output=True, text=True)
    check(g.returncode == 0 and "AbsoluteMoveResponse" in g.stdout,
          "colorservo-ptz goto 33.5 -12: exit %d, %r" % (g.returncode, (g.stdout + g.stderr).strip()))
    q = subprocess.run(ptz + ["query"], capture_output=True, text=True)
    pq = re.match(r"pan=([-0-9.]+) tilt=([-0-9.]+)", q.stdout)
    check(q.returncode == 0 and pq and abs(float(pq.group(1)) - 33.5) < 0.05 and
          abs(float(pq.group(2)) + 12) < 0.05,
          "colorservo-ptz query: exit %d, %r (expected pan=33.5 tilt=-12)"
          % (q.returncode, (q.stdout + q.stderr).strip()))
    # move: ContinuousMove, velocity 1 = --max-rate; ipycam moves one generic unit per
    # second at velocity 1, so 180:90 deg/s; the camera turns from the move's arrival
    # to the stop's (1 s of sleep plus the tool's start-up)
    mv = ptz + ["--max-rate", "180:90"]
    g = subprocess.run(mv + ["move", "30", "-15"], capture_output=True, text=True)
    time.sleep(1.0)
    subprocess.run(mv + ["stop"], capture_output=True, text=True)
    q = subprocess.run(ptz + ["query"], capture_output=True, text=True)
    pq = re.match(r"pan=([-0-9.]+) tilt=([-0-9.]+)", q.stdout)
    dp, dt = (float(pq.group(1)) - 33.5, float(pq.group(2)) + 12) if pq else (0, 0)
    check(g.returncode == 0 and "ContinuousMoveResponse" in g.stdout and
          0.9 <= dp / 30 <= 2.5 and abs(dt / dp + 0.5) < 0.05 if dp else False,
          "colorservo-ptz move 30 -15 (--max-rate 180:90) for ~1 s, then stop: moved "
          "%.1f / %.1f deg (%r)" % (dp, dt, (g.stdout + g.stderr).strip()[-60:]))
    r = subprocess.run(ptz + ["goto", "190", "0"], capture_output=True, text=True)
    check(r.returncode == 2 and "refused" in r.stderr,
          "colorservo-ptz goto 190 0 beyond onvif-pan-range 180: exit %d, %r"
          % (r.returncode, r.stderr.strip()))
    cam.stdin.close()
    cam.wait(timeout=10)
if failures:
    print(out[-3000:])
    sys.exit(1)
print("PASS")
