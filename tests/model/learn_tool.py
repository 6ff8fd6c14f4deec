#!/usr/bin/env python3
"""tests/model/learn_tool.py — end-to-end test of tools/colorservo-learn.

Writes a PNG sequence (an orange ball under two lights, sensor noise, fixed seed)
and YOLO label files into a temporary directory, runs the tool on it with
--region and with --labels, checks that the written model loads (--info) with the
two lighting conditions, that the camera-noise estimate matches the frames' noise
(or is refused with too little data), and that bad input fails with a clear message.

usage: learn_tool.py PATH/TO/colorservo-learn
"""
import math
import os
import random
import re
import struct
import subprocess
import sys
import tempfile
import zlib

W, H = 64, 48
CX, CY, R = 32.0, 24.0, 18.0
BODY = (0.85, 0.30, 0.06)
LIGHTS = [(1.0, 0.30, 1.0), (0.50, 1.0, 0.80)]
FRAMES_PER_LIGHT = 20


def write_png(path, rgb):
    raw = b"".join(b"\x00" + bytes(rgb[y * W * 3:(y + 1) * W * 3]) for y in range(H))

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


def render(light, intensity, rng):
    lx, ly, lz = -0.4, -0.5, 0.77
    out = bytearray(W * H * 3)
    for y in range(H):
        for x in range(W):
            dx, dy = (x + 0.5 - CX) / R, (y + 0.5 - CY) / R
            d2 = dx * dx + dy * dy
            if d2 <= 1.0:
                nz = math.sqrt(1.0 - d2)
                shade = 0.3 + 0.7 * max(0.0, dx * lx + dy * ly + nz * lz)
                lin = [intensity * light[c] * BODY[c] * shade for c in range(3)]
            else:
                lin = [0.18 * intensity * light[c] for c in range(3)]
            for c in range(3):
                v = 255.0 * max(0.0, min(1.0, lin[c])) ** (1 / 2.2) + rng.gauss(0, 2) + 0.5
                out[3 * (y * W + x) + c] = max(0, min(255, int(v)))
    return out


def run(args, expect_ok=True):
    p = subprocess.run(args, capture_output=True, text=True, timeout=120)
    if expect_ok and p.returncode != 0:
        sys.exit("FAIL: %s -> %d\n%s%s" % (" ".join(args), p.returncode, p.stdout, p.stderr))
    return p


def expect_fail(args, needle, code=None):
    p = run(args, expect_ok=False)
    msg = p.stderr
    if p.returncode == 0 or (code is not None and p.returncode != code) or needle not in msg:
        sys.exit("FAIL: %s should fail (%s) with '%s'; got %d:\n%s" %
                 (" ".join(args), code, needle, p.returncode, msg))
    print("ok: %s -> %d: %s" % (" ".join(args[1:]), p.returncode, msg.strip().splitlines()[-1]))


def main():
    tool = sys.argv[1]
    rng = random.Random(7)
    with tempfile.TemporaryDirectory(prefix="cs-learn-tool-") as tmp:
        frames = os.path.join(tmp, "frames")
        labels = os.path.join(tmp, "labels")
        os.mkdir(frames)
        os.mkdir(labels)
        n = 0
        for li, light in enumerate(LIGHTS):
            for _ in range(FRAMES_PER_LIGHT):
                img = render(light, 0.5 + 0.2 * rng.random(), rng)
                write_png(os.path.join(frames, "%05d.png" % n), img)
                with open(os.path.join(labels, "%05d.txt" % n), "w") as f:
                    f.write("1 0.1 0.1 0.05 0.05\n")  # another class: ignored
                    f.write("0 %.6f %.6f %.6f %.6f\n" % (CX / W, CY / H, 2 * R / W, 2 * R / H))
                n += 1
        model = os.path.join(tmp, "ball.csm")
        pattern = os.path.join(frames, "%05d.png")

        # Image pattern + fixed region.
        p = run([tool, "--region", "25,17,14,14", "--min-frames", "20", "--name", "test ball",
                 "-o", model, pattern])
        print(p.stdout + p.stderr)
        if "learned 2 lighting conditions" not in p.stdout or "frames read 40, used 40" not in p.stderr:
            sys.exit("FAIL: expected 2 conditions from 40 frames")
        info = run([tool, "--info", model]).stdout
        print(info)
        if "2 lighting conditions" not in info or '"test ball"' not in info:
            sys.exit("FAIL: --info does not show the learned model")
        # The frames' noise is N(0, 2) after gamma plus the rounding: sigma(x) = 2.02, p = 0.
        m = re.search(r"noise: sigma ([0-9.]+) at code 128, exponent (-?[0-9.]+).*"
                      r"stored in the model, as colorclassify noise-sigma=([0-9.]+)", p.stdout)
        if not m or abs(float(m.group(1)) / math.sqrt(4 + 1 / 12) - 1) > 0.15 \
                or abs(float(m.group(2))) > 0.2 or m.group(3) != m.group(1):
            sys.exit("FAIL: noise estimate (true sigma 2.02, exponent 0):\n" + p.stdout)
        # ... and the model carries it for colorclassify's defaults
        s = re.search(r"measured on the learning frames\): sigma ([0-9.]+) at code 128, "
                      r"exponent (-?[0-9.]+)", info)
        if not s or abs(float(s.group(1)) - float(m.group(1))) > 0.01 \
                or abs(float(s.group(2)) - float(m.group(2))) > 0.01:
            sys.exit("FAIL: --info does not show the measured noise:\n" + info)
        p = run([tool, "--region", "25,17,14,14", "--min-frames", "20", "--noise-frames", "0",
                 "-o", model, pattern])
        if "noise:" in p.stdout:
            sys.exit("FAIL: --noise-frames 0 still estimates the noise:\n" + p.stdout)
        # One frame of 64x48 is too little: the tool says so instead of guessing.
        p = run([tool, "--region", "25,17,14,14", "--min-frames", "20", "--noise-frames", "1",
                 "-o", model, pattern])
        if "noise: not estimated (not enough data" not in p.stdout:
            sys.exit("FAIL: one small frame should not give a noise estimate:\n" + p.stdout)

        # No warning for a well-placed region; --validate on labelled images held out
        # (frames 30-39 with their labels beside them): the synthetic ball is found.
        if "warning: on the background" in p.stdout or "warning: low chroma" in p.stdout:
            sys.exit("FAIL: a warning for a region on the ball:\n" + p.stdout)
        held = os.path.join(tmp, "held")
        os.mkdir(held)
        for k in range(30, 40):
            for ext, src in ((".png", frames), (".txt", labels)):
                with open(os.path.join(src, "%05d%s" % (k, ext)), "rb") as fi, \
                        open(os.path.join(held, "%05d%s" % (k, ext)), "wb") as fo:
                    fo.write(fi.read())
        v = run([tool, "--info", model, "--validate", held]).stdout
        print(v)
        m = re.search(r"validate: 10 images of .*, 10 with class 0 \(10 boxes\): boxes found "
                      r"([0-9.]+) .*false detections ([0-9.]+) per image; single target: recall "
                      r"([0-9.]+), precision ([0-9.]+)", v)
        if not m or float(m.group(1)) < 0.9 or float(m.group(2)) > 0.5 \
                or float(m.group(3)) < 0.9 or float(m.group(4)) < 0.9:
            sys.exit("FAIL: --validate on the held-out synthetic frames:\n" + v)
        expect_fail([tool, "--info", model, "--validate", os.path.join(tmp, "none")],
                    "is not a directory", 2)
        # A region on the background (the lit floor in the corner): the model then takes
        # most of the frame outside it as target, and the tool says so.
        p = run([tool, "--region", "0,0,8,8", "--min-frames", "20", "--noise-frames", "0",
                 "-o", os.path.join(tmp, "bg.csm"), pattern])
        if "warning: on the background?" not in p.stdout:
            sys.exit("FAIL: no warning for a region on the background:\n" + p.stdout)

        # Directory input + YOLO labels (central 60 % of each box).
        model2 = os.path.join(tmp, "ball2.csm")
        p = run([tool, "--labels", labels, "--class", "0", "--min-frames", "20", "-o", model2, frames])
        if "learned 2 lighting conditions" not in p.stdout:
            sys.exit("FAIL: --labels run:\n" + p.stdout + p.stderr)
        run([tool, "--info", model2])
        # Labels of a class that is not there: every frame unlabelled.
        expect_fail([tool, "--labels", labels, "--class", "3", "--min-frames", "20",
                     "-o", model2, frames], "too few usable frames", 1)
        # A malformed label file is bad input, named with its line (tools/labels.c).
        with open(os.path.join(labels, "00003.txt"), "w") as f:
            f.write("0 0.5 0.5 0.1 0.1\n0 nan 0.5 0.1 0.1\n")
        expect_fail([tool, "--labels", labels, "--min-frames", "20", "-o", model2, frames],
                    "00003.txt: line 2: cx 'nan' is not a finite decimal number", 2)
        # A missing label file is an image without objects: skipped.
        os.remove(os.path.join(labels, "00003.txt"))
        p = run([tool, "--labels", labels, "--min-frames", "20", "-o", model2, frames])
        if p.returncode != 0 or "unlabelled 1" not in p.stderr:
            sys.exit("FAIL: a missing label file is not skipped:\n" + p.stdout + p.stderr)

        # Bad input.
        expect_fail([tool, "--region", "25,17,14,14", "-o", model, os.path.join(tmp, "none.mp4")],
                    "No such file", 2)
        expect_fail([tool, "--region", "200,200,10,10", "-o", model, pattern], "outside the 64x48 frame", 2)
        expect_fail([tool, "--region", "25,17,14,14", "--frames", "10", "-o", model, pattern],
                    "too few usable frames: 10 of the 30", 1)
        expect_fail([tool, "--region", "25,17,-4,14", "-o", model, pattern], "bad value", 2)
        expect_fail([tool, "--region", "25,17,14,14", "--basis", "0", "-o", model, pattern], "bad value", 2)
        expect_fail([tool, "--region", "25,17,14,14", "--noise-frames", "-1", "-o", model, pattern],
                    "bad value", 2)
        expect_fail([tool, "-o", model, pattern], "exactly one of --region and --labels", 2)
        expect_fail([tool, "--region", "1,1,4,4", pattern], "need -o MODEL", 2)
        expect_fail([tool, "--region", "1,1,4,4", "--min-frames", "20", "-o",
                     os.path.join(tmp, "no", "dir.csm"), pattern], "cannot write", 1)
        expect_fail([tool, "--info", os.path.join(tmp, "none.csm")], "cannot open", 2)
        with open(os.path.join(tmp, "bad.csm"), "w") as f:
            f.write("colorservo-model 7\n")
        expect_fail([tool, "--info", os.path.join(tmp, "bad.csm")], "bad.csm:1: unsupported model version 7", 1)
        if run([tool, "--help"]).stdout.count("--region") < 1:
            sys.exit("FAIL: --help")
    print("PASS")


if __name__ == "__main__":
    main()
