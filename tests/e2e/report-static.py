#!/usr/bin/python3
"""colorservo-report on a static-camera run (targetservo mode=static, phase 0 in every
row): it prints the detection rate, the position jitter and the distance, and not the
centring error or the adaptive phase. Synthetic telemetry with known answers: a ball
moving at constant velocity with white position noise of 0.5 px, lost in 1 frame of
10, at 2.0 m; then the same rows with phase 1 must give the servoing report."""
import math
import os
import random
import re
import subprocess
import sys
import tempfile

src = os.environ.get("CS_SOURCE_ROOT", os.path.join(os.path.dirname(__file__), "..", ".."))
report = os.path.join(src, "tools", "colorservo-report.py")
cols = ["pts", "target_x", "target_y", "radius", "alpha", "beta", "pan", "tilt", "pan_cmd",
        "tilt_cmd", "command", "phase", "azimuth", "elevation", "distance", "x", "y", "z",
        "lost", "pan_phase", "tilt_phase"]


def telemetry(path, phase):
    rnd = random.Random(5)
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for k in range(400):
            lost = k % 10 == 9
            x = 100 + 1.5 * k + rnd.gauss(0, 0.5)
            y = 200 - 0.5 * k + rnd.gauss(0, 0.5)
            v = dict(pts=k / 30, target_x=0 if lost else x, target_y=0 if lost else y,
                     radius=10, alpha=0, beta=0, pan=0, tilt=0, pan_cmd=0, tilt_cmd=0,
                     command="none", phase=phase, azimuth=0, elevation=0,
                     distance=2.0 + rnd.gauss(0, 0.01), x=0.001 * k, y=0, z=2.0,
                     lost=int(lost), pan_phase=phase, tilt_phase=phase)
            f.write(",".join(str(v[c]) for c in cols) + "\n")


def run(path, *extra):
    p = subprocess.run([sys.executable, report, path, "--width", "640", "--height", "480",
                        *extra], capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


fails = 0
with tempfile.TemporaryDirectory() as d:
    path = os.path.join(d, "tel.csv")
    telemetry(path, 0)
    rc, out = run(path)
    print(out)
    rate = float(re.search(r"detection rate: ([0-9.]+) %", out).group(1))
    jx, jy = map(float, re.search(r"position jitter: x ([0-9.]+) px, y ([0-9.]+) px", out)
                 .groups())
    med = float(re.search(r"distance: median ([0-9.]+) m", out).group(1))
    for ok, what in [(rc == 0, "exit status %d" % rc),
                     (abs(rate - 90.0) < 0.01, "detection rate %.1f %%, want 90" % rate),
                     (0.4 < jx < 0.6 and 0.4 < jy < 0.6, "jitter %.2f, %.2f px, want 0.5" % (jx, jy)),
                     (abs(med - 2.0) < 0.01, "median distance %.3f, want 2.0" % med),
                     ("centring" not in out and "adaptive" not in out,
                      "the static report speaks of centring or the adaptive phase")]:
        if not ok:
            print("FAIL:", what)
            fails += 1
    rc, out = run(path, "--check", "--min-detection", "0.95")
    if rc != 1 or "FAIL detection rate" not in out:
        print("FAIL: --min-detection 0.95 did not fail the 90 % run:", rc, out)
        fails += 1
    telemetry(path, 1)
    rc, out = run(path)
    if rc != 0 or "RMS centring error" not in out or "detection rate" in out:
        print("FAIL: a servoing run got the static report:", out)
        fails += 1
print("FAIL" if fails else "PASS")
sys.exit(1 if fails else 0)
