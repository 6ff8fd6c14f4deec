#!/usr/bin/env python3
"""tests/model/learn_robocup.py — colorservo-learn on real images: the robocup_ml
subset in $CS_SHARED_DATA (yellow ball, YOLO labels, venue 20190606 "perfect light").
Exits 77 (skip) when the data is absent.

Checks: the tool learns a model from the labelled images, it loads, it has between 1
and 10 lighting conditions, and every nominal colour is yellow-like in l1l2l3
(R ≈ G > B puts |R−B| and |G−B| first: l2 + l3 > 0.75, l1 < 0.3).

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
    if not m or int(m.group(2)) < 50:
        sys.exit("FAIL: expected at least 50 labelled frames used")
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
    print("PASS: %d conditions, nominal colours %s" % (n, cols))
