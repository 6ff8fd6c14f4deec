#!/usr/bin/env python3
"""tests/e2e/robocup-elements.py — the RoboCup stills through the elements, as a user
plays a folder of frames: colorservo-learn --labels on one robot of one venue, then
every other folder, in time order, through

  multifilesrc ! jpegdec ! videoconvert ! colorclassify model=M
    ! targetservo mode=static telemetry=T ! fakesink

(a stream: the classifier is never reset), scored from targetservo's telemetry: the
reported target is correct when its centre lies in a ball box (YOLO class 0);
single-target recall = correct / frames with a ball, precision = correct / frames with
a target. Learned on 20190606/r4; scored on its other robot (r2) and on two other
venues (20220715 Bangkok, 20230709 Bordeaux). Asserted at what holds today, issue 12's
goal (>= 0.90 both) printed beside. Exits 77 without $CS_SHARED_DATA/robocup_ml.

usage: robocup-elements.py  (CS_BUILD_ROOT, CS_SHARED_DATA from the test environment)
"""
import csv
import glob
import os
import subprocess
import sys
import tempfile

build = os.environ["CS_BUILD_ROOT"]
data = os.path.join(os.environ.get("CS_SHARED_DATA", ""), "robocup_ml")
if not os.path.isdir(os.path.join(data, "20190606", "r4")):
    print("no robocup_ml data in CS_SHARED_DATA: skipped")
    sys.exit(77)
tool = os.path.join(build, "tools", "colorservo-learn")
W, H = 608, 800  # every robocup_ml image

# (folder, least recall, least precision) that hold today; goal 0.90 / 0.90. With the
# model's calibrated colour noise (colorservo-learn --labels, sigma 24 on r4;
# colorclassify's default noise-sigma=-1 takes it) from 0.095 / 0.083, 0.425 / 0.314
# and 0.161 / 0.157 to 0.429 / 0.818, 0.483 / 0.393 and 0.530 / 0.908. Growing the
# target into its shaded part (colorclassify grow=true, blob.h step 8): r2 and
# 20220715 unchanged (0.429 / 0.818, 0.494 / 0.402), 20230709 0.530 / 0.908 -> 0.524 /
# 0.898. A lost target grown from the mask's best speck: r2 0.429 / 0.818 -> 0.667 /
# 0.875, 20220715 0.494 / 0.398, 20230709 0.524 / 0.898 -> 0.619 / 0.912.
TESTS = [("20190606/r2", 0.62, 0.83), ("20220715", 0.46, 0.36), ("20230709", 0.58, 0.88)]


def boxes(jpg):
    out = []
    txt = jpg[:-4] + ".txt"
    if os.path.exists(txt):
        for line in open(txt):
            p = line.split()
            if len(p) == 5 and p[0] == "0":
                cx, cy, w, h = (float(v) for v in p[1:])
                out.append(((cx - w / 2) * W, (cy - h / 2) * H, (cx + w / 2) * W,
                            (cy + h / 2) * H))
    return out


def main():
    with tempfile.TemporaryDirectory(prefix="cs-robocup-el-") as tmp:
        model = os.path.join(tmp, "ball.csm")
        r4 = os.path.join(data, "20190606", "r4")
        p = subprocess.run([tool, "-q", "--labels", r4, "-o", model, r4],
                           capture_output=True, text=True, timeout=300)
        if p.returncode != 0:
            sys.exit("FAIL: colorservo-learn: %s%s" % (p.stdout, p.stderr))
        failed = []
        for folder, rec_min, prec_min in TESTS:
            frames = sorted(glob.glob(os.path.join(data, folder, "*.jpg"))
                            + glob.glob(os.path.join(data, folder, "*", "*.jpg")))
            seq = os.path.join(tmp, folder.replace("/", "_"))
            os.mkdir(seq)
            for k, f in enumerate(frames):
                os.symlink(f, os.path.join(seq, "%05d.jpg" % k))
            tel = os.path.join(tmp, folder.replace("/", "_") + ".csv")
            cmd = ["gst-launch-1.0", "-q", "multifilesrc",
                   "location=" + os.path.join(seq, "%05d.jpg"), "index=0",
                   "caps=image/jpeg,framerate=10/1", "!", "jpegdec", "!", "videoconvert", "!",
                   "video/x-raw,format=RGBx", "!", "colorclassify", "model=" + model, "!",
                   "targetservo", "mode=static", "telemetry=" + tel, "!", "fakesink"]
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
            rows = list(csv.DictReader(open(tel))) if os.path.exists(tel) else []
            if p.returncode != 0 or len(rows) != len(frames):
                sys.exit("FAIL: %s: pipeline exit %d, %d rows for %d frames\n%s" % (
                    folder, p.returncode, len(rows), len(frames), p.stderr))
            with_ball = reported = correct = 0
            for f, r in zip(frames, rows):
                bx = boxes(f)
                with_ball += bool(bx)
                if r["lost"] != "0":
                    continue
                reported += 1
                x, y = float(r["target_x"]), float(r["target_y"])
                correct += any(a <= x < c and b <= y < d for a, b, c, d in bx)
            rec = correct / with_ball if with_ball else 0.0
            prec = correct / reported if reported else 0.0
            print("robocup-elements: learned 20190606/r4, %-12s %3d frames, %3d with a ball: "
                  "single-target recall %.3f (asserted >= %.2f, goal >= 0.90), precision "
                  "%.3f (asserted >= %.2f, goal >= 0.90)" % (folder, len(frames), with_ball,
                                                             rec, rec_min, prec, prec_min))
            if rec < rec_min or prec < prec_min:
                failed.append(folder)
        if failed:
            sys.exit("FAIL: below what held: " + ", ".join(failed))
    print("PASS")


if __name__ == "__main__":
    main()
