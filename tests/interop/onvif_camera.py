#!/usr/bin/env python3
"""tests/interop/onvif_camera.py — a third-party ONVIF PTZ camera for the interop tests:
ipycam's own ONVIF HTTP handler, ONVIF service and digital-PTZ controller (PyPI
ipycam, not written here), served on a loopback port.

usage: onvif_camera.py LOG [--video FPS SECONDS TRUTH | --learn DIR]
  Listens on $ONVIF_PORT (default: a free port) and prints "port N" on stdout (with
  --video on stderr) once listening. Without --video: every 10 ms appends
  "t pan tilt" (ipycam's generic units, ±1) to LOG; stops when stdin closes.
  With --video: renders a 1280×720 scene (a textured floor, an orange ball of radius
  24 px moving on a Lissajous path), lets ipycam's PTZ crop it (zoom 0.5: a 512×288
  crop, resized to 320×180, so pan ±1 moves the view by ±240 output px, tilt ±1 by
  ±135) and writes the crops as raw RGB to stdout at FPS in real time for SECONDS;
  per frame TRUTH gets "t ball_x ball_y pan tilt" (the ball in the output frame, px,
  and the PTZ state), LOG the PTZ state. The last frame is followed by EOF.
  With --learn: 30 PNG frames in DIR of the ball still at the view's centre (pan 0,
  tilt 0), for colorservo-learn --region, and exits.
"""
import math
import os
import socketserver
import sys
import threading
import time

import numpy as np

from ipycam.camera import IPCamera
from ipycam.config import CameraConfig
from ipycam.http import IPCameraHTTPHandler

SRC_W, SRC_H, OUT_W, OUT_H, ZOOM = 1280, 720, 320, 180, 0.5
R = 24


class Server(socketserver.ThreadingMixIn, socketserver.TCPServer):
    allow_reuse_address = True
    daemon_threads = True


def ball_at(t):
    """The ball's centre in the source frame at time t (s)."""
    return (SRC_W / 2 + 300 * math.sin(2 * math.pi * t / 9.0),
            SRC_H / 2 + 110 * math.sin(2 * math.pi * t / 6.0))


def scene():
    rng = np.random.default_rng(5)
    base = np.zeros((SRC_H, SRC_W, 3), np.float32)
    base[:] = (70, 110, 60)                      # a green floor
    tex = rng.normal(0, 12, (SRC_H // 8, SRC_W // 8, 1)).repeat(8, 0).repeat(8, 1)
    base += tex + rng.normal(0, 3, (SRC_H, SRC_W, 1))
    for k in range(0, SRC_W, 160):               # white lines, grey posts
        base[:, k:k + 4] = (200, 200, 195)
    base[200:260, 100:180] = (90, 90, 95)
    base[480:560, 1000:1060] = (150, 60, 140)
    return np.clip(base, 0, 255).astype(np.uint8)


def render(bg, cx, cy):
    f = bg.copy()
    y0, y1 = max(0, int(cy - R - 1)), min(SRC_H, int(cy + R + 2))
    x0, x1 = max(0, int(cx - R - 1)), min(SRC_W, int(cx + R + 2))
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d2 = (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2
    inside = d2 <= R * R
    shade = 0.65 + 0.35 * np.clip(1 - (yy - (cy - R)) / (2 * R), 0, 1)   # lit from above
    col = np.stack([235 * shade, 110 * shade, 30 * shade], -1)
    f[y0:y1, x0:x1][inside] = col[inside].astype(np.uint8)
    return f


def main():
    log = open(sys.argv[1], "w", buffering=1)
    video = "--video" in sys.argv
    if "--learn" in sys.argv:
        import cv2
        d = sys.argv[sys.argv.index("--learn") + 1]
        cam = IPCamera(CameraConfig())
        cam.ptz.output_width, cam.ptz.output_height = OUT_W, OUT_H
        cam.ptz.absolute_move(0.0, 0.0, ZOOM)
        bg = scene()
        for k in range(30):
            f = cam.ptz.apply_ptz(render(bg, SRC_W / 2 + (k % 5) - 2, SRC_H / 2 + (k % 3) - 1))
            cv2.imwrite(os.path.join(d, "%05d.png" % k), f[:, :, ::-1])   # RGB -> BGR file
        cam.ptz.stop()
        return
    os.chdir(os.path.dirname(os.path.abspath(sys.argv[1])))   # its presets file
    cam = IPCamera(CameraConfig())          # ONVIF service + PTZ controller, not started
    IPCameraHTTPHandler.camera = cam
    srv = Server(("127.0.0.1", int(os.environ.get("ONVIF_PORT", "0"))), IPCameraHTTPHandler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    if not video:
        print("port %d" % srv.server_address[1], flush=True)
        done = threading.Event()
        threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
        t0 = time.monotonic()
        while not done.is_set():
            st = cam.ptz.get_status()
            log.write("%.3f %.5f %.5f\n" % (time.monotonic() - t0, st["pan"], st["tilt"]))
            time.sleep(0.01)
    else:
        i = sys.argv.index("--video")
        fps, seconds, truth = float(sys.argv[i + 1]), float(sys.argv[i + 2]), sys.argv[i + 3]
        cam.ptz.output_width, cam.ptz.output_height = OUT_W, OUT_H
        cam.ptz.absolute_move(0.0, 0.0, ZOOM)
        out = os.fdopen(sys.stdout.fileno(), "wb", buffering=0)
        sys.stderr.write("port %d\n" % srv.server_address[1])
        sys.stderr.flush()
        tr = open(truth, "w", buffering=1)
        bg = scene()
        zf = 1.0 + ZOOM * (cam.ptz.max_zoom - 1.0)
        crop_w, crop_h = int(SRC_W / zf), int(SRC_H / zf)
        t0 = time.monotonic()
        n = int(round(fps * seconds))
        for k in range(n):
            while time.monotonic() - t0 < k / fps:
                time.sleep(0.001)
            t = time.monotonic() - t0
            cx, cy = ball_at(t)
            st = cam.ptz.get_status()
            frame = cam.ptz.apply_ptz(render(bg, cx, cy))
            # where apply_ptz cropped (its own formula, ipycam/ptz.py)
            ccx = SRC_W // 2 + int(st["pan"] * ((SRC_W - crop_w) // 2))
            ccy = SRC_H // 2 - int(st["tilt"] * ((SRC_H - crop_h) // 2))
            x1, y1 = max(0, ccx - crop_w // 2), max(0, ccy - crop_h // 2)
            bx, by = (cx - x1) * OUT_W / crop_w, (cy - y1) * OUT_H / crop_h
            tr.write("%.3f %.2f %.2f %.5f %.5f\n" % (t, bx, by, st["pan"], st["tilt"]))
            log.write("%.3f %.5f %.5f\n" % (t, st["pan"], st["tilt"]))
            try:
                out.write(np.ascontiguousarray(frame).tobytes())   # RGB
            except BrokenPipeError:
                break
            if k == 0:
                # the first write returns once the pipeline reads (gst-launch takes
                # 0.5-0.7 s to start): the clock starts then, or the next frames come
                # in a burst whose ball has moved by 0.7 s under timestamps 1/fps
                # apart (rawvideoparse's), a jump the loop reads as a target rate
                t0 = time.monotonic()
        out.close()
    srv.shutdown()
    cam.ptz.stop()


if __name__ == "__main__":
    main()
