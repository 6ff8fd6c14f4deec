#!/usr/bin/python3
"""colorservo-report: score and plot a tracking run.

Reads the telemetry CSV written by targetservo (telemetry=PATH) and, when given, the
ground truth CSV written by pantiltsimsrc (ground-truth=PATH); prints a summary and
writes PNG plots (the paper's Fig. 18 and 19 for this run):

  tracking-error.png   target offset from the image centre, px, over time
  commands.png         pan/tilt commands and head pose, deg, over time
  distance.png         estimated vs true distance, m, over time

With --check the run is also judged against bounds (used by the end-to-end test):
the exit status is 1 when any bound is exceeded, and each verdict is printed.
Corrupt input (see read_csv) is a one-line error on stderr and exit status 2, and so
is an --out that is not a folder or a plot path that is a symlink or not a regular
file (plots replace regular files only, never following a symlink). A UTF-8 byte-order
mark is accepted. Ground truth whose pts match none (or only some) of the telemetry
frames is said so instead of leaving the distance line out.
"""
import argparse
import csv
import io
import math
import os
import stat
import sys
import tempfile


# targetservo's telemetry `phase` column: the names (or numbers) of the state-feedback
# phase, as opposed to PI initialisation.
ADAPTIVE_PHASES = ("adaptive", "feedback", "state-feedback", "2")


# Columns the report reads (required), and the columns that must hold numbers when
# present. Corrupt input — unreadable, not UTF-8, a row with the wrong number of fields,
# a missing column, a field that is not a finite number within +-1e9, a lost/visible
# flag other than 0/1, no rows — is a one-line error and exit status 2.
TELEMETRY_REQUIRED = ("pts", "target_x", "target_y", "lost", "distance",
                      "pan", "tilt", "pan_cmd", "tilt_cmd")
TELEMETRY_NUMERIC = TELEMETRY_REQUIRED + ("radius", "alpha", "beta", "azimuth",
                                          "elevation", "x", "y", "z")
TRUTH_REQUIRED = ("pts", "true_x", "true_y", "x", "y", "z")
TRUTH_NUMERIC = TRUTH_REQUIRED + ("true_radius", "pan", "tilt", "visible", "cam_x",
                                  "cam_y", "cam_z", "lamp_intensity", "time")
FLAGS = ("lost", "visible")
MAX_ABS = 1e9


class InputError(Exception):
    """Corrupt or unusable input: the message names the file (and line)."""


def read_csv(path, what, required, numeric):
    rows = []
    line = 0
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            text = f.read()
        # a writer killed by SIGKILL may leave its last row cut at a page boundary
        # (lib/colorservo/rowfile.h): a last line without its newline is dropped
        if text and not text.endswith("\n") and "\n" in text:
            cut = text[text.rindex("\n") + 1:]
            WARNINGS.append(f"{path}: last line cut ({len(cut)} bytes, a killed "
                            "writer?), ignored")
            text = text[:text.rindex("\n") + 1]
        reader = csv.reader(io.StringIO(text, newline=""))
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise InputError(f"{path}: empty file (no {what} header)") from None
        missing = [c for c in required if c not in header]
        if missing:
            raise InputError(f"{path}: not a {what} CSV: missing column(s) "
                             f"{', '.join(missing)}")
        if len(set(header)) != len(header):
            raise InputError(f"{path}: line 1: a column name appears twice")
        check = [c for c in header if c in numeric]
        for fields in reader:
            line = reader.line_num
            if not fields:
                continue                      # blank line
            if len(fields) != len(header):
                raise InputError(f"{path}: line {line}: {len(fields)} fields, the "
                                 f"header has {len(header)}")
            r = dict(zip(header, fields))
            for c in check:
                try:
                    v = float(r[c])
                except ValueError:
                    raise InputError(f"{path}: line {line}: {c} = {r[c][:40]!r} is "
                                     f"not a number") from None
                if not math.isfinite(v) or abs(v) > MAX_ABS:
                    raise InputError(f"{path}: line {line}: {c} = {r[c][:40]!r} is "
                                     f"not a finite number within +-{MAX_ABS:g}")
                if c in FLAGS and v not in (0.0, 1.0):
                    raise InputError(f"{path}: line {line}: {c} = {r[c][:40]!r} is "
                                     f"neither 0 nor 1")
                r[c] = v
            rows.append(r)
    except UnicodeDecodeError as e:
        raise InputError(f"{path}: not UTF-8 text (byte {e.start})") from None
    except csv.Error as e:
        raise InputError(f"{path}: line {line + 1}: {e}") from None
    except OSError as e:
        raise InputError(f"{path}: {e.strerror or e}") from None
    if not rows:
        raise InputError(f"{path}: no {what} rows")
    return rows


def num(row, key, default=math.nan):
    try:
        v = float(row[key])
        return v
    except (KeyError, ValueError, TypeError):
        return default


def rms(values):
    values = [v for v in values if not math.isnan(v)]
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else math.nan


def median(values):
    values = sorted(v for v in values if not math.isnan(v))
    if not values:
        return math.nan
    n = len(values)
    return values[n // 2] if n % 2 else 0.5 * (values[n // 2 - 1] + values[n // 2])


# Warnings about input that was still read (printed once the report is made, so a
# refused input gets exactly one error line).
WARNINGS = []


def main(argv=None):
    try:
        rc = run(argv)
    except InputError as e:
        print(f"colorservo-report: {e}", file=sys.stderr)
        return 2
    for w in WARNINGS:
        print(f"colorservo-report: warning: {w}", file=sys.stderr)
    return rc


def run(argv):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("telemetry", help="telemetry CSV from targetservo")
    ap.add_argument("--truth", help="ground-truth CSV from pantiltsimsrc")
    ap.add_argument("--width", type=int, required=True, help="frame width, px")
    ap.add_argument("--height", type=int, required=True, help="frame height, px")
    ap.add_argument("--out", help="folder for the PNG plots (none: no plots)")
    ap.add_argument("--skip", type=float, default=0.0,
                    help="seconds at the start left out of the scores (initialisation)")
    ap.add_argument("--check", action="store_true", help="judge against the bounds below")
    ap.add_argument("--max-rms", type=float, default=40.0, help="bound on RMS centring error, px")
    ap.add_argument("--max-lost-run", type=int, default=15,
                    help="bound on the longest run of lost frames after --skip")
    ap.add_argument("--max-dist-err", type=float, default=0.15,
                    help="bound on the median relative distance error")
    ap.add_argument("--static", action="store_true",
                    help="score as a static-camera run (default: when every telemetry "
                         "row has phase 0, targetservo mode=static)")
    ap.add_argument("--min-detection", type=float, default=0.0,
                    help="static run: bound on the detection rate (0..1) for --check")
    ap.add_argument("--require-adaptive", action="store_true",
                    help="require the adaptive (state-feedback) phase to be engaged")
    ap.add_argument("--lost-after", type=float, default=None,
                    help="also report the fraction of frames lost after this time, s")
    ap.add_argument("--check-lost-after", type=float, default=None,
                    help="judge that at least this fraction of the frames after "
                         "--lost-after is lost (for baselines expected to fail)")
    args = ap.parse_args(argv)
    if args.width <= 0 or args.height <= 0 or args.skip < 0 or not math.isfinite(args.skip):
        ap.error("--width and --height must be positive, --skip finite and >= 0")

    if args.out:
        check_out(args.out)
    tel = read_csv(args.telemetry, "telemetry", TELEMETRY_REQUIRED, TELEMETRY_NUMERIC)
    truth = {}
    if args.truth:
        for r in read_csv(args.truth, "ground-truth", TRUTH_REQUIRED, TRUTH_NUMERIC):
            truth[round(num(r, "pts") * 1000)] = r

    if args.static or all(r.get("phase", "") == "0" for r in tel):
        return static_report(args, tel, truth)

    cx0, cy0 = args.width / 2.0, args.height / 2.0
    t, ex, ey, lost, dist, tdist = [], [], [], [], [], []
    pan, tilt, pan_cmd, tilt_cmd, phase = [], [], [], [], []
    matched = 0
    for r in tel:
        pts = num(r, "pts")
        t.append(pts)
        is_lost = num(r, "lost", 1.0) != 0.0
        lost.append(is_lost)
        g = truth.get(round(pts * 1000))
        matched += g is not None
        if g is not None and num(g, "visible", 1.0) != 0.0:
            # Centring error is about where the target really is, not where we think.
            ex.append(num(g, "true_x") - cx0)
            ey.append(num(g, "true_y") - cy0)
            tdist.append(math.sqrt(num(g, "x") ** 2 + num(g, "y") ** 2 + num(g, "z") ** 2))
        else:
            ex.append(math.nan if is_lost else num(r, "target_x") - cx0)
            ey.append(math.nan if is_lost else num(r, "target_y") - cy0)
            tdist.append(math.nan)
        dist.append(math.nan if is_lost else num(r, "distance"))
        pan.append(num(r, "pan"))
        tilt.append(num(r, "tilt"))
        pan_cmd.append(num(r, "pan_cmd"))
        tilt_cmd.append(num(r, "tilt_cmd"))
        # An axis that never moves (tilt on a horizontal pass-by) may stay in phase 1:
        # the adaptive phase is engaged when either axis is in it.
        axes = [r.get("pan_phase"), r.get("tilt_phase")]
        phase.append(max(axes) if all(axes) else r.get("phase", ""))

    t0 = t[0]
    scored = [i for i in range(len(t)) if t[i] - t0 >= args.skip]
    err = [math.hypot(ex[i], ey[i]) for i in scored]
    rms_err = rms(err)
    n_lost = sum(1 for i in scored if lost[i])
    longest, run = 0, 0
    for i in scored:
        run = run + 1 if lost[i] else 0
        longest = max(longest, run)
    rel = [abs(dist[i] - tdist[i]) / tdist[i] for i in scored
           if not math.isnan(dist[i]) and not math.isnan(tdist[i]) and tdist[i] > 0]
    med_rel = median(rel)
    adaptive = sum(1 for p in phase if p in ADAPTIVE_PHASES)
    lost_after = None
    if args.lost_after is not None:
        after = [i for i in range(len(t)) if t[i] - t0 >= args.lost_after]
        lost_after = sum(1 for i in after if lost[i]) / max(1, len(after))

    print(f"frames: {len(t)} ({len(scored)} scored after {args.skip:.1f} s)")
    print(f"RMS centring error: {rms_err:.1f} px")
    print(f"frames lost: {n_lost} (longest run {longest})")
    if args.truth and matched < len(t):
        span = sorted(truth)
        print(f"ground truth matched {matched} of {len(t)} telemetry frames (truth pts "
              f"{span[0] / 1000:.3f}..{span[-1] / 1000:.3f} s, telemetry "
              f"{min(t):.3f}..{max(t):.3f} s)")
        if matched == 0:
            print(f"colorservo-report: warning: {args.truth} does not overlap "
                  f"{args.telemetry} (no common pts): no distance or true-centring "
                  f"score", file=sys.stderr)
    if rel:
        print(f"distance error: median {100 * med_rel:.1f} %, "
              f"RMS {rms([d * 100 for d in rel]):.1f} %")
    elif args.truth:
        print("distance error: none (no frame with both a distance estimate and a "
              "matching visible ground truth)")
    print(f"adaptive phase frames: {adaptive}")
    if lost_after is not None:
        print(f"frames lost after {args.lost_after:.1f} s: {100 * lost_after:.0f} %")

    if args.out:
        plot(args.out, t, ex, ey, lost, pan, tilt, pan_cmd, tilt_cmd, dist, tdist, phase)

    if args.check or args.check_lost_after is not None:
        verdicts = [
            (rms_err <= args.max_rms, f"RMS centring error {rms_err:.1f} <= {args.max_rms} px"),
            (longest <= args.max_lost_run, f"longest lost run {longest} <= {args.max_lost_run}"),
        ]
        if args.truth:
            verdicts.append((rel and med_rel <= args.max_dist_err,
                             f"median distance error {100 * med_rel:.1f} % <= "
                             f"{100 * args.max_dist_err:.0f} %"))
        if args.require_adaptive:
            verdicts.append((adaptive > 0, f"adaptive phase engaged ({adaptive} frames)"))
        if args.check_lost_after is not None and lost_after is not None:
            verdicts = [(lost_after >= args.check_lost_after,
                         f"lost {100 * lost_after:.0f} % >= {100 * args.check_lost_after:.0f} %"
                         f" of the frames after {args.lost_after:.1f} s")]
        ok = True
        for good, text in verdicts:
            print(("PASS " if good else "FAIL ") + text)
            ok = ok and bool(good)
        return 0 if ok else 1
    return 0


def jitter(values):
    """Frame-to-frame noise of a track, robust to constant-velocity motion: the RMS of
    v[i] - (v[i-1] + v[i+1]) / 2 over runs of three found frames, / sqrt(1.5) so that
    white noise of standard deviation s gives s. NaN with fewer than 3 such frames."""
    d = [values[i] - 0.5 * (values[i - 1] + values[i + 1]) for i in range(1, len(values) - 1)
         if not any(math.isnan(v) for v in values[i - 1:i + 2])]
    return rms(d) / math.sqrt(1.5) if len(d) >= 3 else math.nan


def static_report(args, tel, truth):
    """A static camera (no servo): detection rate, position jitter and distance; the
    centring error and the adaptive phase mean nothing there."""
    t0 = num(tel[0], "pts")
    rows = [r for r in tel if num(r, "pts") - t0 >= args.skip]
    found = [r for r in rows if num(r, "lost", 1.0) == 0.0]
    rate = len(found) / max(1, len(rows))
    longest, run = 0, 0
    for r in rows:
        run = run + 1 if num(r, "lost", 1.0) != 0.0 else 0
        longest = max(longest, run)

    def track(key):
        return [num(r, key) if num(r, "lost", 1.0) == 0.0 else math.nan for r in rows]

    jx, jy = jitter(track("target_x")), jitter(track("target_y"))
    jxyz = [jitter(track(k)) for k in ("x", "y", "z")]
    dist = sorted(num(r, "distance") for r in found
                  if math.isfinite(num(r, "distance")) and num(r, "distance") > 0)
    print(f"frames: {len(tel)} ({len(rows)} scored after {args.skip:.1f} s), static camera")
    print(f"detection rate: {100 * rate:.1f} % ({len(found)} of {len(rows)} frames; "
          f"longest lost run {longest})")
    print(f"position jitter: x {jx:.2f} px, y {jy:.2f} px; 3D x {100 * jxyz[0]:.1f} cm, "
          f"y {100 * jxyz[1]:.1f} cm, z {100 * jxyz[2]:.1f} cm")
    if dist:
        q1, q3 = dist[len(dist) // 4], dist[(3 * len(dist)) // 4]
        print(f"distance: median {median(dist):.3f} m, interquartile {q1:.3f}..{q3:.3f} m")
    else:
        print("distance: none (target never found)")
    verdicts = [(longest <= args.max_lost_run, f"longest lost run {longest} <= {args.max_lost_run}"),
                (rate >= args.min_detection,
                 f"detection rate {100 * rate:.1f} % >= {100 * args.min_detection:.0f} %")]
    if truth:
        errs = []
        for r in found:
            g = truth.get(round(num(r, "pts") * 1000))
            if g is not None and num(g, "visible", 1.0) != 0.0:
                errs.append(math.hypot(num(r, "target_x") - num(g, "true_x"),
                                       num(r, "target_y") - num(g, "true_y")))
        if errs:
            print(f"position error against the truth: RMS {rms(errs):.2f} px, "
                  f"median {median(errs):.2f} px")
    if args.check:
        ok = True
        for good, text in verdicts:
            print(("PASS " if good else "FAIL ") + text)
            ok = ok and bool(good)
        return 0 if ok else 1
    return 0
PLOTS = ("tracking-error.png", "commands.png", "distance.png")


def check_out(out):
    """--out must be a folder (created when missing) whose plot paths are absent or
    regular files: a symlink, FIFO or device there is refused, not written through."""
    if os.path.lexists(out) and not os.path.isdir(out):
        raise InputError(f"--out {out}: exists and is not a folder")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise InputError(f"--out {out}: {e.strerror or e}") from None
    for name in PLOTS:
        p = os.path.join(out, name)
        try:
            m = os.lstat(p).st_mode
        except FileNotFoundError:
            continue
        if not stat.S_ISREG(m):
            kind = "a symbolic link" if stat.S_ISLNK(m) else "not a regular file"
            raise InputError(f"{p}: {kind}; refused (remove it or choose another --out)")


def save(fig, out, name):
    """Writes the figure to a new file beside its path, then renames it over the path:
    a regular file is replaced, nothing is ever written through a link."""
    fd, tmp = tempfile.mkstemp(prefix="." + name, suffix=".png", dir=out)
    mask = os.umask(0)
    os.umask(mask)
    os.fchmod(fd, 0o666 & ~mask)
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, dpi=110, format="png")
        os.replace(tmp, os.path.join(out, name))
    except BaseException:
        os.unlink(tmp)
        raise


def plot(out, t, ex, ey, lost, pan, tilt, pan_cmd, tilt_cmd, dist, tdist, phase):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise InputError(f"--out: the plots need matplotlib, which {sys.executable} "
                         f"cannot import ({e}); install python3-matplotlib and run "
                         f"/usr/bin/python3, or omit --out (the scores above are "
                         f"complete)") from None
    check_out(out)
    t0 = t[0]
    tt = [x - t0 for x in t]

    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(tt, ex, label="x error")
    ax.plot(tt, ey, label="y error")
    lost_t = [tt[i] for i in range(len(tt)) if lost[i]]
    if lost_t:
        ax.plot(lost_t, [0] * len(lost_t), "rx", ms=4, label="lost")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("target offset from centre (px)")
    ax.set_title("Tracking error (cf. paper Fig. 18)")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, out, "tracking-error.png")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(tt, pan_cmd, label="pan command", lw=1)
    ax.plot(tt, pan, label="pan", lw=1.5, alpha=0.7)
    ax.plot(tt, tilt_cmd, label="tilt command", lw=1)
    ax.plot(tt, tilt, label="tilt", lw=1.5, alpha=0.7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("pose (deg); command (deg/s, or deg)")
    ax.set_title("Pan/tilt commands (velocity or position, as sent) and head pose")
    ax.legend(loc="upper right", ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, out, "commands.png")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(tt, dist, label="estimated", lw=1)
    if any(not math.isnan(d) for d in tdist):
        ax.plot(tt, tdist, label="true", lw=1.5, alpha=0.7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance (m)")
    ax.set_title("Distance estimate (cf. paper Fig. 19)")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, out, "distance.png")
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
