#!/usr/bin/env python3
"""tests/interop/pelco_d_head_loop.py — the closed loop around a Pelco-D head that is not
lib/colorservo/head.h: a head written for this test from the Pelco-D protocol (7-byte
frames, checksum, the extended position commands and queries) and from issue 13's
description of the head that sent the loop into oscillation:

  - speed mode: pan speed byte 0..0x3F -> 0..90 deg/s, tilt 0..0x3F -> 0..60 deg/s,
    linear, pure integration, no acceleration limit, moving continuously in wall time;
  - position mode (Set Pan / Tilt Position, 0x4B / 0x4D): a first-order lag of 80 ms
    towards the setpoint;
  - pan and tilt queried separately: Query Pan / Tilt Position (0x51 / 0x53) answered
    with 0x59 / 0x5B, hundredths of a degree, 0..35999.

The camera on it is rendered here too (a room of matt patches in world angles, an
orange ball passing at 3 m in front of it, sensor noise), each frame from the head's
pose at its capture time, streamed in real time into the project's own pipeline:

  fdsrc ! rawvideoparse WxH ! windowcrop ! colorclassify update=true
    ! targetservo hfov=60 target-diameter=0.22 ! fakesink
  s.control ! queue ! pantiltsink tcp://... protocol=pelco-d head-max-rate=90 query-rate=30

head-max-rate=90 holds for pan only: the tilt axis delivers 2/3 of what the sink
assumes, which the servo's identification is there to learn (issue 13). Scored on the
renderer's truth: RMS centring error from 2 s on, % of the width; frames with the ball
out of view; frames in phase 2; the same run with PI alone (init-frames=100000).
Issue 13's goal: <= 2 %, never out of view, phase 2 reached, no worse than PI alone.
A last run is the issue's scene as a whole: the lights go off half-way (the frame
x0.3-0.45, bluer) under the model learned before. What holds today is asserted beside
the goal.

usage: pelco_d_head_loop.py SOURCE_DIR BUILD_DIR [--runs FPSxWIDTH,...] [--seconds S]
                            [--keep DIR]
(--runs: only those, each against 2 % and PI + 0, and no lights-off run; --keep: the
telemetry, truth and logs of every run in DIR)
"""
import argparse
import csv
import math
import os
import re
import socket
import socketserver
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

HFOV = 60.0
PAN_MAX, TILT_MAX = 90.0, 60.0     # deg/s at speed byte 0x3F
LAG = 0.08                         # s, position mode
BALL_R, BALL_D = 0.11, 3.0         # m: radius, distance of its path

# (fps, width, RMS % bound, margin over PI alone, least frames in phase 2) that hold
# today; the goal is 2 %, a margin of 0 and phase 2 reached at every rate. Measured on
# 2026-12-25, two runs of 12 s each (a shared 2-core machine, real time), RMS % of
# width, PI alone in brackets: 5 fps 1.27 / 1.22 (1.24 / 1.22), 10 fps 0.52 / 0.53
# (0.51 / 0.49), 15 fps 0.36 / 0.36 (0.43 / 0.43), 30 fps 0.21 / 0.20 (0.31 / 0.31),
# 60 fps 0.29 / 0.29 (0.29 / 0.29), 640x480 at 10 fps 0.54 / 0.53 (0.55 / 0.49); phase
# 2 in 0, 13-15, 92-93, 263, 0 and 13-14 frames. Two runs of one configuration differ
# by up to 0.05 % at 10-60 fps and 0.2 % at 5 fps (60 frames), so the margin is PI +
# 0.15 (PI alone is run only where phase 2 was entered): phase 2 is 0.01-0.06 % behind
# PI alone at 10 fps (as in bench/loop), ahead at 15 and 30, not entered at 5 and 60
# (as in bench/loop: at 5 fps the identification does not converge in the run, each
# 10 deg re-reference of its output being a gap; at 60 fps with 30 Hz queries a fresh
# pose comes in under two frames of three, servo.h phase2_min_fresh).

# The lights-off run (fps, width, seconds; off at half-way) and its bound. Measured
# 2026-12-25 (14 s, off at 7 s): 15 fps 0.36 / 0.37 % (before 0.38 / 0.39, after 0.34
# / 0.35), never lost. With the classifier's default noise model instead of the one
# colorservo-learn measured (noise-exponent 0.7, this camera's 0.00), 10 / 15 / 30 fps
# 1.30 / 1.26 / 0.98 %, after the event 1.61 / 1.61 / 1.27: the dim ball's shaded half
# was taken for noise (fitted radius 9.9 -> 7.8 px, centre 2.2-2.4 px off).
LIGHTS_RUN, LIGHTS_BOUND = (15, 320, 14.0), 2.0
RUNS = [(5, 320, 2.0, 0.15, 0), (10, 320, 2.0, 0.15, 0), (15, 320, 2.0, 0.15, 1),
        (30, 320, 2.0, 0.15, 1), (60, 320, 2.0, 0.15, 0), (10, 640, 2.0, 0.15, 0)]


class Axis:
    def __init__(self, top):
        self.top, self.pos, self.rate, self.sp, self.speed_mode = top, 0.0, 0.0, 0.0, True

    def advance(self, dt):
        if self.speed_mode:
            self.pos += self.rate * dt
        else:
            step = (self.sp - self.pos) * (1.0 - math.exp(-dt / LAG))
            lim = self.top * dt
            self.pos += max(-lim, min(lim, step))
        self.pos = max(-170.0, min(170.0, self.pos))


class PelcoHead:
    """Pelco-D receiver, address 1; the pose moves on the wall clock."""

    def __init__(self):
        self.lock = threading.Lock()
        self.pan, self.tilt = Axis(PAN_MAX), Axis(TILT_MAX)
        self.t = time.monotonic()
        self.frames = self.bad = 0

    def _advance(self):
        now = time.monotonic()
        dt, self.t = now - self.t, now
        self.pan.advance(dt)
        self.tilt.advance(dt)

    def pose(self):
        with self.lock:
            self._advance()
            return self.pan.pos, self.tilt.pos

    def frame(self, f):
        """One checked frame; returns the reply bytes (b'' for none)."""
        addr, c1, c2, d1, d2 = f[1], f[2], f[3], f[4], f[5]
        with self.lock:
            self._advance()
            self.frames += 1
            if c2 & 1:                                  # extended command
                v = (d1 << 8) | d2
                if c2 == 0x4B or c2 == 0x4D:
                    ax = self.pan if c2 == 0x4B else self.tilt
                    deg = v / 100.0
                    ax.sp = deg - 360.0 if deg > 180.0 else deg
                    ax.speed_mode = False
                elif c2 == 0x51 or c2 == 0x53:
                    deg = self.pan.pos if c2 == 0x51 else self.tilt.pos
                    w = int(round(deg * 100.0)) % 36000
                    r = [0xFF, addr, 0x00, 0x59 if c2 == 0x51 else 0x5B, w >> 8, w & 0xFF]
                    return bytes(r + [sum(r[1:]) & 0xFF])
                return b""                              # presets, aux, ...: no reply
            ps = PAN_MAX * min(d1, 0x3F) / 0x3F
            ts = TILT_MAX * min(d2, 0x3F) / 0x3F
            self.pan.rate = ps if c2 & 0x02 else -ps if c2 & 0x04 else 0.0
            self.tilt.rate = ts if c2 & 0x08 else -ts if c2 & 0x10 else 0.0
            self.pan.speed_mode = self.tilt.speed_mode = True
            return b""


def serve(head):
    class Handler(socketserver.BaseRequestHandler):
        def handle(self):
            buf = b""
            self.request.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            while True:
                try:
                    data = self.request.recv(4096)
                except OSError:
                    return
                if not data:
                    return
                buf += data
                out = b""
                while len(buf) >= 7:
                    if buf[0] != 0xFF:
                        buf = buf[1:]
                        continue
                    f = buf[:7]
                    if sum(f[1:6]) & 0xFF != f[6]:
                        head.bad += 1
                        buf = buf[1:]
                        continue
                    buf = buf[7:]
                    if f[1] == 1 or f[1] == 0xFF:
                        out += head.frame(f)
                if out:
                    self.request.sendall(out)

    srv = socketserver.ThreadingTCPServer(("127.0.0.1", 0), Handler)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


def ball_at(t):
    """World angles (deg) of the ball: passing to and fro at 3 m (x = 2.5 sin, up to
    1.3 m/s: 26 deg/s at the middle), rising and falling by 0.4 m."""
    x = 2.5 * math.sin(2 * math.pi * t / 12.0)
    z = 0.4 * math.sin(2 * math.pi * t / 5.0 + 1.0)
    return math.degrees(math.atan2(x, BALL_D)), math.degrees(math.atan2(z, BALL_D))


class Camera:
    LIGHTS_OFF_GAIN = np.array([0.30, 0.36, 0.45])

    def __init__(self, w, seed=1, lights_off=None):
        self.w, self.h = w, w * 3 // 4
        self.lights_off = lights_off
        self.f = (w / 2) / math.tan(math.radians(HFOV / 2))
        rng = np.random.default_rng(seed)
        # matt patches 6 deg a side: greys, blues, greens, beige, a dull brown
        base = np.array([[120, 120, 118], [90, 96, 110], [70, 110, 80], [180, 176, 160],
                         [60, 70, 100], [140, 120, 100], [200, 200, 196], [100, 80, 70]],
                        float)
        self.table = np.clip(base[rng.integers(0, len(base), 997)] +
                             rng.normal(0, 8, (997, 3)), 0, 255)
        self.rng = rng
        xs = (np.arange(self.w) + 0.5 - self.w / 2) / self.f
        ys = (np.arange(self.h) + 0.5 - self.h / 2) / self.f
        self.ax = np.degrees(np.arctan(xs))
        self.ay = np.degrees(np.arctan(ys))

    def render(self, pan, tilt, t):
        i = np.floor((pan + self.ax) / 6.0).astype(np.int64)
        j = np.floor((tilt - self.ay) / 6.0).astype(np.int64)
        img = self.table[(i[None, :] * 7 + j[:, None] * 131) % len(self.table)]
        baz, bel = ball_at(t)
        bx = self.w / 2 + self.f * math.tan(math.radians(baz - pan))
        by = self.h / 2 - self.f * math.tan(math.radians(bel - tilt))
        r = self.f * BALL_R / BALL_D
        x0, x1 = int(max(0, bx - r - 1)), int(min(self.w, bx + r + 2))
        y0, y1 = int(max(0, by - r - 1)), int(min(self.h, by + r + 2))
        if x0 < x1 and y0 < y1:
            yy, xx = np.mgrid[y0:y1, x0:x1]
            dx, dy = (xx + 0.5 - bx) / r, (yy + 0.5 - by) / r
            d2 = dx * dx + dy * dy
            cover = np.clip((1.0 - np.sqrt(d2)) * r + 0.5, 0.0, 1.0)   # antialiased rim
            nz = np.sqrt(np.clip(1.0 - d2, 0.0, 1.0))
            shade = 0.35 + 0.65 * np.clip(-0.4 * dx - 0.5 * dy + 0.77 * nz, 0.0, 1.0)
            col = np.array([235.0, 115.0, 30.0])[None, None, :] * shade[..., None]
            a = cover[..., None]
            img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - a) + col * a
        if self.lights_off is not None and t >= self.lights_off:
            img = img * self.LIGHTS_OFF_GAIN        # the lamp off: daylight, dimmer, bluer
        img = img + self.rng.normal(0, 2.0, img.shape)
        return np.clip(img, 0, 255).astype(np.uint8), bx, by


def learn(tmp, build, w):
    """A model learned from a few frames of the ball at the centre (colorservo-learn
    --region, as a user does with a still camera), with the camera's noise the tool
    measures on them (--noise-frames) in it."""
    cam = Camera(w, seed=7)
    d = os.path.join(tmp, "learn%d" % w)
    os.makedirs(d, exist_ok=True)
    for k in range(40):
        t = 2.5 + 0.05 * k                       # the ball near the middle of its path
        baz, bel = ball_at(t)
        img, _, _ = cam.render(baz, bel, t)
        with open(os.path.join(d, "%05d.ppm" % k), "wb") as fh:
            fh.write(b"P6 %d %d 255\n" % (cam.w, cam.h))
            fh.write(img.tobytes())
    s = int(cam.f * BALL_R / BALL_D * 0.8)
    model = os.path.join(tmp, "ball%d.csm" % w)
    r = subprocess.run([os.path.join(build, "tools", "colorservo-learn"), "--region",
                        "%d,%d,%d,%d" % (cam.w // 2 - s // 2, cam.h // 2 - s // 2, s, s),
                        "--noise-frames", "40", "-o", model, os.path.join(d, "%05d.ppm")],
                       check=True, capture_output=True, text=True)
    # the camera's noise as the tool measured it, stored in the model for colorclassify's
    # defaults: the renderer's is constant in code values (exponent 0), the classifier's
    # own default grows toward black (0.7) and took the dim ball's shaded half for
    # noise once the lights went off
    if not re.search(r"stored in the model, as colorclassify noise-sigma=\S+ "
                     r"noise-exponent=0\.0", r.stdout):
        sys.exit("FAIL: colorservo-learn did not store the camera's noise:\n" +
                 r.stdout + r.stderr)
    return model


def run(tmp, build, model, fps, w, seconds, pi_only, lights_off=None):
    head = PelcoHead()
    srv = serve(head)
    port = srv.server_address[1]
    cam = Camera(w, lights_off=lights_off)
    tag = "%d-%d-%s" % (fps, w, "pi" if pi_only else "full")
    tel = os.path.join(tmp, tag + ".csv")
    env = dict(os.environ, GST_PLUGIN_PATH_1_0=os.path.join(build, "plugins"))
    cmd = ["gst-launch-1.0", "-q", "fdsrc", "fd=0", "blocksize=%d" % (cam.w * cam.h * 3),
           "!", "rawvideoparse", "format=rgb", "width=%d" % cam.w, "height=%d" % cam.h,
           "framerate=%d/1" % fps, "!", "windowcrop", "!", "colorclassify",
           "model=" + model, "update=true", "!", "targetservo", "name=s", "hfov=%g" % HFOV,
           "target-diameter=%g" % (2 * BALL_R), "telemetry=" + tel]
    if pi_only:
        cmd.append("init-frames=100000")
    cmd += ["!", "fakesink", "sync=false", "s.control", "!", "queue", "max-size-buffers=2",
            "leaky=downstream", "!", "pantiltsink", "device=tcp://127.0.0.1:%d" % port,
            "protocol=pelco-d", "head-max-rate=90", "query-rate=30"]
    log = open(os.path.join(tmp, tag + ".log"), "w+")
    g = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE, stdout=log, stderr=log)
    truth = []
    t0 = time.monotonic()
    n = int(seconds * fps)
    try:
        for k in range(n):
            due = t0 + k / fps
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            t = time.monotonic() - t0
            pan, tilt = head.pose()
            img, bx, by = cam.render(pan, tilt, t)
            truth.append((t, bx, by, pan, tilt))
            g.stdin.write(img.tobytes())
            g.stdin.flush()
            if k == 0:
                # the clock starts once the pipeline has taken the first frame (the
                # write blocks until gst-launch is up), so no burst follows
                t0 = time.monotonic()
        g.stdin.close()
        g.wait(timeout=60)
    finally:
        if g.poll() is None:
            g.kill()
        srv.shutdown()
        srv.server_close()
    log.seek(0)
    if g.returncode != 0:
        sys.exit("FAIL: pipeline exit %d\n%s" % (g.returncode, log.read()))
    log.close()
    def score(t_from, t_to):
        e, out = [], 0
        for t, bx, by, _, _ in truth:
            if not t_from <= t < t_to:
                continue
            if not (0 <= bx < cam.w and 0 <= by < cam.h):
                out += 1
            else:
                e.append((bx - cam.w / 2) ** 2 + (by - cam.h / 2) ** 2)
        return (100 * math.sqrt(sum(e) / len(e)) / cam.w if e else float("inf")), out

    rms, oov = score(2.0, math.inf)
    if lights_off is not None:
        split = (score(2.0, lights_off)[0], score(lights_off, math.inf)[0])
    rows = list(csv.DictReader(open(tel)))
    p2 = sum(1 for r in rows if r.get("pan_phase") == "2")
    with open(os.path.join(tmp, tag + ".truth"), "w") as fh:
        for row in truth:
            fh.write("%.4f %.2f %.2f %.3f %.3f\n" % row)
    if lights_off is not None:
        return rms, oov, p2, len(rows), head.frames, head.bad, split
    return rms, oov, p2, len(rows), head.frames, head.bad


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("src")
    ap.add_argument("build")
    ap.add_argument("--seconds", type=float, default=12.0)
    ap.add_argument("--keep", help="keep telemetry and truth in this directory")
    ap.add_argument("--runs", help="FPSxWIDTH,... (default: the asserted set)")
    a = ap.parse_args()
    runs = RUNS
    if a.runs:
        runs = [(int(r.split("x")[0]), int(r.split("x")[1]), 2.0, 0.0, 1)
                for r in a.runs.split(",")]
    failures = []
    with tempfile.TemporaryDirectory(prefix="cs-pelco-loop-") as tmpd:
        tmp = a.keep or tmpd
        os.makedirs(tmp, exist_ok=True)
        models = {}
        print("pelco-d-head-loop: a Pelco-D head of this test's own (speed byte -> 90 / 60 "
              "deg/s, integrator, queries 0x51 / 0x53), %g s per run; RMS centring error "
              "%% of width from 2 s on, frames out of view, frames in phase 2"
              % a.seconds, flush=True)
        for fps, w, bound, margin, p2_min in runs:
            if w not in models:
                models[w] = learn(tmp, a.build, w)
            rms, oov, p2, n, fr, bad = run(tmp, a.build, models[w], fps, w, a.seconds, False)
            # without phase 2 the PI-alone run would be the same loop again (the two
            # differ by the run-to-run spread, up to 0.2 % at 5 fps): not run
            pi, pi_oov = rms, 0
            if p2:
                pi, pi_oov, pi_p2, _, _, _ = run(tmp, a.build, models[w], fps, w, a.seconds,
                                                 True)
                if pi_p2:
                    sys.exit("FAIL: the PI-alone run entered phase 2 in %d frames" % pi_p2)
            print("pelco-d-head-loop: %2d fps %dx%d: %.2f %% (PI alone %s), out of view %d "
                  "(%d), phase 2 in %d of %d frames, %d Pelco frames (%d bad); asserted "
                  "<= %.1f %%, 0 out, PI + %.2f, phase 2 in >= %d; goal <= 2 %%, 0 out, "
                  "phase 2 reached, no worse than PI"
                  % (fps, w, w * 3 // 4, rms, "%.2f %%" % pi if p2 else "the same loop",
                     oov, pi_oov, p2, n, fr, bad, bound, margin, p2_min), flush=True)
            if rms > bound or oov or pi_oov or rms > pi + margin or bad or p2 < p2_min:
                failures.append("%d fps %d px" % (fps, w))
        if not a.runs:
            # issue 13's scene: the lights go off half-way (x0.3-0.45, bluer), the model
            # learned before, colorclassify's online update on: full loop only
            fps, w, sec = LIGHTS_RUN
            rms, oov, p2, n, fr, bad, (before, after) = run(
                tmp, a.build, models[w], fps, w, sec, False, lights_off=sec / 2)
            print("pelco-d-head-loop: %2d fps %dx%d, lights off at %g s: %.2f %% (before "
                  "%.2f, after %.2f), out of view %d, phase 2 in %d of %d frames; asserted "
                  "<= %.1f %%, 0 out; goal <= 2 %%, 0 out"
                  % (fps, w, w * 3 // 4, sec / 2, rms, before, after, oov, p2, n,
                     LIGHTS_BOUND), flush=True)
            if rms > LIGHTS_BOUND or oov or bad:
                failures.append("lights off")
    if failures:
        sys.exit("FAIL: beyond what is asserted: " + ", ".join(failures))
    print("PASS")


if __name__ == "__main__":
    main()
