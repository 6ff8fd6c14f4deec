#!/usr/bin/python3
"""colorservo-learn against corrupt input (issue 15, item 8): a corrupt PNG in the
middle of a numbered pattern and a truncated mp4 are errors (exit 2) instead of a
model learned from the frames before them; --name with a tab is refused before any
frame is read. Usage: learn_input.py PATH/TO/colorservo-learn SOURCE_ROOT"""
import os
import random
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(sys.argv[2], "tests", "model"))
import learn_tool  # noqa: E402  (the PNG writer and the ball renderer)

TOOL = sys.argv[1]
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(*args):
    return subprocess.run([TOOL, *args], capture_output=True, text=True, timeout=120)


rng = random.Random(7)
with tempfile.TemporaryDirectory(prefix="cs-learn-input-") as tmp:
    frames = os.path.join(tmp, "frames")
    os.mkdir(frames)
    for n in range(40):
        light = learn_tool.LIGHTS[n // 20]
        learn_tool.write_png(os.path.join(frames, "%05d.png" % n),
                             learn_tool.render(light, 0.5 + 0.2 * rng.random(), rng))
    pattern = os.path.join(frames, "%05d.png")
    model = os.path.join(tmp, "ball.csm")
    args = ["--region", "25,17,14,14", "--min-frames", "20", "-o", model]
    p = run(*args, pattern)
    check(p.returncode == 0 and os.path.exists(model), f"clean pattern learns: {p.stderr[-200:]!r}")
    os.remove(model)
    # frame 25 of 40 corrupt: the whole run fails, nothing is written
    with open(os.path.join(frames, "00025.png"), "r+b") as f:
        f.seek(40)
        f.write(b"\x00" * 200)
    p = run(*args, pattern)
    check(p.returncode == 2 and "00025.png" in p.stderr and not os.path.exists(model),
          f"corrupt PNG in a pattern: exit {p.returncode}, {p.stderr.strip()[-160:]!r}")
    # the same as a directory and as a glob
    for inp in (frames, os.path.join(frames, "*.png")):
        p = run(*args, inp)
        check(p.returncode == 2 and "00025.png" in p.stderr, f"corrupt PNG in {inp}")
    # --name with a tab: refused before reading anything
    p = run("--name", "a\tb", *args, os.path.join(tmp, "does-not-exist.mp4"))
    check(p.returncode == 2 and "control character" in p.stderr,
          f"--name with a tab: exit {p.returncode}, {p.stderr.strip()!r}")
    # -o on a FIFO, a symlink, a device: refused, nothing replaced
    fifo, link = os.path.join(tmp, "fifo.csm"), os.path.join(tmp, "link.csm")
    os.mkfifo(fifo)
    os.symlink(os.path.join(tmp, "elsewhere"), link)
    for out in (fifo, link, "/dev/null"):
        p = run("--region", "25,17,14,14", "--min-frames", "20", "-o", out,
                os.path.join(tmp, "frames", "00000.png"))
        check(p.returncode == 2 and "not a regular file" in p.stderr,
              f"-o {out}: exit {p.returncode}, {p.stderr.strip()[-120:]!r}")
    check(os.path.islink(link) and os.path.exists("/dev/null") and
          not os.path.isfile("/dev/null"), "FIFO, link and /dev/null left alone")
    # a truncated mp4 (made with GStreamer when it can)
    mp4 = os.path.join(tmp, "v.mp4")
    gst = shutil.which("gst-launch-1.0")
    made = gst and subprocess.run(
        [gst, "-q", "videotestsrc", "num-buffers=60", "pattern=ball", "!",
         "video/x-raw,width=64,height=48", "!", "videoconvert", "!", "openh264enc", "!",
         "h264parse", "!", "mp4mux", "faststart=true", "!", "filesink",
         "location=" + mp4], capture_output=True, timeout=60).returncode == 0
    if made and os.path.getsize(mp4) > 2000:
        data = open(mp4, "rb").read()
        cut = os.path.join(tmp, "cut.mp4")
        open(cut, "wb").write(data[:len(data) * 6 // 10])
        p = run("--region", "20,14,10,10", "--min-frames", "10", "-o", model, cut)
        check(p.returncode == 2 and "corrupt or truncated video" in p.stderr,
              f"truncated mp4: exit {p.returncode}, {p.stderr.strip()[-160:]!r}")
    else:
        print("skip truncated mp4: cannot make one here")

sys.exit(1 if failures else 0)
