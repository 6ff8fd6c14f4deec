#!/usr/bin/python3
"""colorservo-report against awkward input (issue 15, items 9 and 6): --out on an
existing file, a UTF-8 byte-order mark, ground truth that does not overlap the
telemetry, plot paths that are symlinks. Usage: report.py tools/colorservo-report.py"""
import os
import subprocess
import sys
import tempfile

REPORT = sys.argv[1]
# the interpreter the pipelines run the report with (it has matplotlib)
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
HEAD = ("pts,target_x,target_y,radius,alpha,beta,pan,tilt,pan_cmd,tilt_cmd,command,"
        "phase,azimuth,elevation,distance,x,y,z,lost,pan_phase,tilt_phase\n")
TRUTH_HEAD = ("pts,true_x,true_y,true_radius,x,y,z,pan,tilt,lighting,visible,cam_x,"
              "cam_y,cam_z,lamp_intensity,time\n")
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def telemetry(path, n=40, t0=0.0, bom=False):
    with open(path, "w", encoding="utf-8-sig" if bom else "utf-8") as f:
        f.write(HEAD)
        for i in range(n):
            f.write(f"{t0 + i / 30:.6f},{80 + i % 3},{60},5,0,0,0,0,0,0,vel,1,0,0,3.0,"
                    f"0,0,3,0,1,1\n")


def truth(path, n=40, t0=0.0):
    with open(path, "w") as f:
        f.write(TRUTH_HEAD)
        for i in range(n):
            f.write(f"{t0 + i / 30:.6f},80,60,5,0,0,3.1,0,0,steady,1,0,0,0,1,{i / 30}\n")


def run(*args):
    p = subprocess.run([PY, REPORT, *args, "--width", "160", "--height", "120"],
                       capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


with tempfile.TemporaryDirectory() as d:
    tel, gt = os.path.join(d, "tel.csv"), os.path.join(d, "gt.csv")
    telemetry(tel)
    truth(gt)
    # --out on an existing file: a one-line error, no traceback
    afile = os.path.join(d, "afile")
    open(afile, "w").write("x")
    rc, out, err = run(tel, "--out", afile)
    check(rc == 2 and "exists and is not a folder" in err and "Traceback" not in err,
          f"--out on a file: exit {rc}, {err.strip()!r}")
    # a UTF-8 BOM
    bom = os.path.join(d, "bom.csv")
    telemetry(bom, bom=True)
    rc, out, err = run(bom)
    check(rc == 0 and "frames: 40" in out, f"UTF-8 BOM: exit {rc}, {err.strip()!r}")
    # overlapping truth gives the distance line
    rc, out, err = run(tel, "--truth", gt)
    check(rc == 0 and "distance error: median" in out, f"overlapping truth: {out!r}")
    # truth that does not overlap: said so, on stdout and stderr
    far = os.path.join(d, "far.csv")
    truth(far, t0=100.0)
    rc, out, err = run(tel, "--truth", far)
    check(rc == 0 and "matched 0 of 40" in out and "does not overlap" in err and
          "distance error: none" in out, f"non-overlapping truth: {out!r} {err!r}")
    rc, out, err = run(tel, "--truth", far, "--check")
    check(rc == 1 and "FAIL median distance error" in out, f"--check: exit {rc}")
    # half overlapping: the share is said
    half = os.path.join(d, "half.csv")
    truth(half, n=20)
    rc, out, err = run(tel, "--truth", half)
    check("matched 20 of 40" in out, f"half overlap: {out!r}")
    # plots: a symlink in --out is refused and its target untouched
    outd = os.path.join(d, "plots")
    os.makedirs(outd)
    precious = os.path.join(d, "precious")
    open(precious, "w").write("keep me\n")
    os.symlink(precious, os.path.join(outd, "commands.png"))
    rc, out, err = run(tel, "--out", outd)
    check(rc == 2 and "symbolic link" in err and open(precious).read() == "keep me\n",
          f"symlink plot path: exit {rc}, {err.strip()!r}")
    os.unlink(os.path.join(outd, "commands.png"))
    # and a normal run writes the three plots, replacing regular files
    open(os.path.join(outd, "distance.png"), "w").write("old")
    rc, out, err = run(tel, "--truth", gt, "--out", outd)
    names = sorted(n for n in os.listdir(outd))
    check(rc == 0 and names == ["commands.png", "distance.png", "tracking-error.png"] and
          os.path.getsize(os.path.join(outd, "distance.png")) > 1000,
          f"plots written: {names}, exit {rc} {err.strip()!r}")

    # a Python without matplotlib (here the same one with -S: no site packages): the
    # scores, then one line naming what is missing, exit 2, never a traceback
    p = subprocess.run([PY, "-S", REPORT, tel, "--truth", gt, "--out", outd, "--width",
                        "160", "--height", "120"], capture_output=True, text=True, timeout=60)
    check(p.returncode == 2 and "frames: 40" in p.stdout and "need matplotlib" in p.stderr
          and "Traceback" not in p.stderr,
          f"no matplotlib: exit {p.returncode}, {p.stderr.strip()!r}")

sys.exit(1 if failures else 0)
