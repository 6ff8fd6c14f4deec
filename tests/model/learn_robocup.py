#!/usr/bin/env python3
"""tests/model/learn_robocup.py — colorservo-learn on real images: the robocup_ml
subset in $CS_SHARED_DATA (yellow ball, YOLO labels, venue 20190606 "perfect light").
Exits 77 (skip) when the data is absent.

Checks: the tool learns a model from the labelled images, it loads, it has between 1
and 10 lighting conditions, and every nominal colour is yellow-like in l1l2l3
(R ≈ G > B puts |R−B| and |G−B| first: l2 + l3 > 0.75, l1 < 0.3). Then --validate
runs it as colorclassify does over images it never saw: the venue's other robot
(20190606/r2) and two other venues (20220715 Bangkok, 20230709 Bordeaux); the
figures are asserted at what holds today, issue 12's goals printed beside them.
20220716 and 20240222 were never used while tuning (reported apart in the notes).

usage: learn_robocup.py PATH/TO/colorservo-learn
"""
import os
import re
import subprocess
import sys
import tempfile

tool = sys.argv[1]
data = os.environ.get("CS_SHARED_DATA", "")
venue = os.path.join(data, "robocup_ml", "20190606", "r4")
if not data or not os.path.isdir(venue):
    print("no robocup_ml data in CS_SHARED_DATA: skipped")
    sys.exit(77)
with tempfile.TemporaryDirectory(prefix="cs-learn-robocup-") as tmp:
    model = os.path.join(tmp, "ball.csm")
    p = subprocess.run([tool, "--labels", venue, "--class", "0", "-o", model,
                        os.path.join(venue, "*.jpg")], capture_output=True, text=True, timeout=120)
    print(p.stdout, p.stderr)
    if p.returncode != 0:
        sys.exit("FAIL: tool exit %d" % p.returncode)
    m = re.search(r"frames read (\d+), used (\d+)", p.stderr)
    if not m or int(m.group(2)) < 30:
        sys.exit("FAIL: expected at least 30 labelled frames used")
    info = subprocess.run([tool, "--info", model], capture_output=True, text=True, timeout=60)
    if info.returncode != 0:
        sys.exit("FAIL: model does not load: " + info.stderr)
    n = int(re.search(r"(\d+) lighting condition", info.stdout).group(1))
    cols = [tuple(map(float, c)) for c in
            re.findall(r"h_n = \(([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\)", info.stdout)]
    if not 1 <= n <= 10 or len(cols) != n:
        sys.exit("FAIL: %d conditions" % n)
    for l1, l2, l3 in cols:
        if not (l2 + l3 > 0.75 and l1 < 0.3):
            sys.exit("FAIL: nominal colour (%.3f %.3f %.3f) is not yellow-like" % (l1, l2, l3))
    print("learned: %d conditions, nominal colours %s" % (n, cols))
    sig = re.search(r"colour noise \(calibrated on labelled images or measured on the "
                    r"learning frames\): sigma ([0-9.]+) at code 128, exponent 0\.70",
                    info.stdout)
    if not sig:
        sys.exit("FAIL: the model's colour noise was not calibrated: " + info.stdout)
    print("calibrated colour noise sigma %s" % sig.group(1))
    # held out: (folder, least boxes found, most false detections per image, least
    # single-target recall, least precision); goals: 0.90, 0.5, 0.90, 0.90.
    # 20220716 (Bangkok, next day) and 20240222 (De Locht, five years later) were kept
    # out of every tuning run of issue 12: measured once with each finished change.
    # With the noise calibration (sigma 24 on r4) found fell and everything else rose
    # (before: found 0.42 / 0.59, FP 110 / 180, recall 0.16 / 0.23, precision
    # 0.16 / 0.23 on 20220716 / 20240222).
    # The blob stage's roundness (blob.h step 3) then: 20220716 recall / precision
    # 0.440 / 0.493 -> 0.473 / 0.530, 20240222 unchanged.
    # The target grown into its shaded part where it does not fill its fitted shape
    # (blob.h step 8), found / FP / recall / precision: r2 0.095 / 0.77 / 0.405 /
    # 0.680 -> 0.286 / 1.06 / 0.476 / 0.800, 20220715 0.434 / 13.9 / 0.632 / 0.474 ->
    # 0.481 / 13.9 / 0.609 / 0.457, 20230709 0.029 / 2.01 / 0.673 / 0.837 -> 0.154 /
    # 2.10 / 0.655 / 0.815; kept out of tuning: 20220716 0.233 / 4.28 / 0.473 / 0.530
    # -> 0.327 / 4.28 / 0.480 / 0.537, 20240222 0.125 / 0.83 / 0.364 / 0.762 -> 0.250 /
    # 0.95 / 0.375 / 0.786.
    # A lost target grown from the mask's best speck (blob.h step 8): r2 recall /
    # precision 0.476 / 0.800 -> 0.571 / 0.828, 20230709 0.655 / 0.815 -> 0.726 /
    # 0.824, 20220715 unchanged; kept out of tuning: 20220716 0.480 / 0.537 -> 0.500 /
    # 0.536, 20240222 0.375 / 0.786 -> 0.489 / 0.827 (found 0.250 -> 0.273, FP 0.95 ->
    # 1.05).
    held = [("20190606/r2", 0.28, 1.5, 0.54, 0.79), ("20220715", 0.45, 17.0, 0.57, 0.42),
            ("20230709", 0.14, 3.0, 0.69, 0.79),
            ("20220716", 0.30, 6.0, 0.47, 0.50), ("20240222", 0.24, 1.5, 0.45, 0.79)]
    bad = []
    for folder, found_min, fp_max, rec_min, prec_min in held:
        v = subprocess.run([tool, "-q", "--info", model, "--validate",
                            os.path.join(data, "robocup_ml", folder)],
                           capture_output=True, text=True, timeout=300)
        m = re.search(r"boxes found ([0-9.]+) .*false detections ([0-9.]+) per image; "
                      r"single target: recall ([0-9.]+), precision ([0-9.]+)", v.stdout)
        if v.returncode != 0 or not m:
            sys.exit("FAIL: --validate %s: %s%s" % (folder, v.stdout, v.stderr))
        found, fp, rec, prec = (float(g) for g in m.groups())
        print("validate %-12s found %.3f (asserted >= %.2f, goal >= 0.90), FP/img %.2f "
              "(<= %.1f, goal <= 0.5), single-target recall %.3f (>= %.2f, goal >= 0.90), "
              "precision %.3f (>= %.2f, goal >= 0.90)" % (folder, found, found_min, fp, fp_max,
                                                          rec, rec_min, prec, prec_min))
        if found < found_min or fp > fp_max or rec < rec_min or prec < prec_min:
            bad.append(folder)
    if bad:
        sys.exit("FAIL: --validate below what held: " + ", ".join(bad))
    print("PASS")
