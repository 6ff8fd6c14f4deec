#!/usr/bin/python3
"""Deterministic mutation fuzzer for tools/colorservo-report.py's CSV input.

   fuzz_telemetry.py REPORT_PY CORPUS_DIR [--iterations N] [--seed S] [--out DIR]

The seed corpus (tests/fuzz/corpus/telemetry/) holds excerpts of real runs:
NAME.telemetry.csv (targetservo) and, when the run had one, NAME.truth.csv
(pantiltsimsrc). Each iteration mutates one file of a pair (truncation, byte and bit
flips, NaN/inf/huge numbers, a column dropped from the header or a row, extra or
missing fields, NUL bytes and invalid UTF-8, duplicated/shuffled lines, empty file,
header only, splices) and runs the report in-process on it (every 50th with plots).

Pass: every input either is accepted (exit 0 or 1, a summary printed) or rejected
with exit status 2 and one line "colorservo-report: ..." on stderr — never an
exception. The unmutated seeds must be accepted, a table of known-corrupt inputs
must be rejected, and a few rejections are re-run as separate processes to show the
user sees one line and no traceback. A failing input is saved to --out.
"""
import argparse
import contextlib
import importlib.util
import io
import os
import random
import subprocess
import sys
import tempfile
import traceback

SPECIALS = [b"nan", b"NaN", b"inf", b"-inf", b"1e309", b"-1e400", b"1e300", b"9" * 400,
            b"", b" ", b"0x10", b"1,2", b'"', b'"a\nb"', b"\x00", b"\xff\xfe", b"-0",
            b"1e-320", b"2", b"-1", b"abs", b"\xc3\x28", b"1_000", b"+", b"."]


def load_report(path):
    spec = importlib.util.spec_from_file_location("colorservo_report", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def split_fields(line):
    return line.split(b",")


def mutate(rng, data, other):
    """One or a few random mutations of data (bytes)."""
    for _ in range(rng.choice((1, 1, 1, 2, 3))):
        lines = data.split(b"\n")
        k = rng.randrange(16)
        if k == 0 and data:                                   # truncate
            data = data[:rng.randrange(len(data))]
        elif k == 1 and data:                                 # byte flips
            b = bytearray(data)
            for _ in range(rng.randint(1, 8)):
                b[rng.randrange(len(b))] = rng.randrange(256)
            data = bytes(b)
        elif k == 2 and data:                                 # bit flips
            b = bytearray(data)
            for _ in range(rng.randint(1, 8)):
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            data = bytes(b)
        elif k in (3, 4, 5) and len(lines) > 1:               # a special value in a field
            i = rng.randrange(1, len(lines)) if k != 5 else rng.randrange(len(lines))
            f = split_fields(lines[i])
            f[rng.randrange(len(f))] = rng.choice(SPECIALS)
            lines[i] = b",".join(f)
            data = b"\n".join(lines)
        elif k == 6:                                          # drop a column (header)
            f = split_fields(lines[0])
            if len(f) > 1:
                j = rng.randrange(len(f))
                lines = [b",".join(x for n, x in enumerate(split_fields(l)) if n != j)
                         for l in lines]
                data = b"\n".join(lines)
        elif k == 7 and len(lines) > 1:                       # a row with a field less/more
            i = rng.randrange(1, len(lines))
            f = split_fields(lines[i])
            if rng.random() < 0.5 and f:
                del f[rng.randrange(len(f))]
            else:
                f.insert(rng.randrange(len(f) + 1), b"1")
            lines[i] = b",".join(f)
            data = b"\n".join(lines)
        elif k == 8:                                          # empty / header only / no header
            data = rng.choice((b"", lines[0] + b"\n", b"\n".join(lines[1:]), b"\n\n"))
        elif k == 9 and len(lines) > 2:                       # duplicate / shuffle / delete lines
            i = rng.randrange(len(lines))
            op = rng.randrange(3)
            if op == 0:
                lines.insert(i, lines[rng.randrange(len(lines))])
            elif op == 1:
                j = rng.randrange(len(lines))
                lines[i], lines[j] = lines[j], lines[i]
            else:
                del lines[i]
            data = b"\n".join(lines)
        elif k == 10:                                         # random bytes inserted
            pos = rng.randrange(len(data) + 1)
            junk = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
            data = data[:pos] + junk + data[pos:]
        elif k == 11 and len(lines) > 1:                      # huge numbers everywhere in a row
            i = rng.randrange(1, len(lines))
            f = split_fields(lines[i])
            lines[i] = b",".join(rng.choice((b"1e308", b"-1e308", b"1e12", b"4e9"))
                                 for _ in f)
            data = b"\n".join(lines)
        elif k == 12 and other:                               # splice with the other file
            a, b = rng.randrange(len(data) + 1), rng.randrange(len(other) + 1)
            data = data[:a] + other[b:]
        elif k == 13:                                         # CR line ends, BOM, quotes
            data = rng.choice((data.replace(b"\n", b"\r\n"), b"\xef\xbb\xbf" + data,
                               data.replace(b",", b'","', 3)))
        elif k == 14 and len(lines) > 1:                      # a very long field
            i = rng.randrange(1, len(lines))
            f = split_fields(lines[i])
            f[rng.randrange(len(f))] = b"1" * rng.choice((1000, 200000))
            lines[i] = b",".join(f)
            data = b"\n".join(lines)
        elif k == 15 and len(lines) > 1:                      # a header name changed
            f = split_fields(lines[0])
            f[rng.randrange(len(f))] = rng.choice((b"PTS", b"", b"pts", b"lost", b"x"))
            lines[0] = b",".join(f)
            data = b"\n".join(lines)
    return data


def run_report(report, argv):
    """Runs report.main(argv) in-process; returns (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = report.main(argv)
        except SystemExit as e:      # argparse; never expected here
            status = e.code
    return status, out.getvalue(), err.getvalue()


def judge(status, out, err):
    """None when the outcome is acceptable, else why not."""
    if status in (0, 1):
        return None if out.startswith("frames: ") else f"exit {status} without a summary"
    if status == 2:
        lines = err.strip().split("\n")
        if len(lines) == 1 and lines[0].startswith("colorservo-report: "):
            return None
        return f"exit 2 but stderr is not one error line: {err[:300]!r}"
    return f"exit status {status!r}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("report")
    ap.add_argument("corpus")
    ap.add_argument("--iterations", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=None, help="folder for failing inputs")
    args = ap.parse_args()

    report = load_report(args.report)
    names = sorted(f[:-len(".telemetry.csv")] for f in os.listdir(args.corpus)
                   if f.endswith(".telemetry.csv"))
    assert names, "empty corpus"
    seeds = []
    for n in names:
        tel = open(os.path.join(args.corpus, n + ".telemetry.csv"), "rb").read()
        tp = os.path.join(args.corpus, n + ".truth.csv")
        truth = open(tp, "rb").read() if os.path.exists(tp) else None
        seeds.append((n, tel, truth))

    tmp = tempfile.mkdtemp(prefix="cs-fuzz-telemetry-")
    tel_path, truth_path = os.path.join(tmp, "telemetry.csv"), os.path.join(tmp, "truth.csv")
    plots = os.path.join(tmp, "plots")
    failures = 0
    counts = {0: 0, 1: 0, 2: 0}

    def case(tel, truth, plot=False, label=""):
        nonlocal failures
        with open(tel_path, "wb") as f:
            f.write(tel)
        argv = [tel_path, "--width", "320", "--height", "240", "--skip", "1", "--check",
                "--lost-after", "1.5"]
        if truth is not None:
            with open(truth_path, "wb") as f:
                f.write(truth)
            argv += ["--truth", truth_path]
        if plot:
            argv += ["--out", plots]
        try:
            status, out, err = run_report(report, argv)
            why = judge(status, out, err)
        except Exception:                         # the failure this fuzzer looks for
            status, why = None, "exception:\n" + traceback.format_exc()
        if status in counts:
            counts[status] += 1
        if why:
            failures += 1
            print(f"FAIL {label}: {why}")
            if args.out:
                os.makedirs(args.out, exist_ok=True)
                base = os.path.join(args.out, f"crash-{failures}")
                open(base + ".telemetry.csv", "wb").write(tel)
                if truth is not None:
                    open(base + ".truth.csv", "wb").write(truth)
                print(f"  saved as {base}.*")
        return status

    # 1. the real seeds are accepted, with and without plots
    for n, tel, truth in seeds:
        for plot in (False, True):
            st = case(tel, truth, plot, f"seed {n}")
            if st not in (0, 1):
                failures += 1
                print(f"FAIL seed {n}: rejected (exit {st})")

    # 2. known-corrupt inputs are rejected (exit 2)
    n0, tel0, truth0 = seeds[0]
    head, body = tel0.split(b"\n", 1)
    row = body.split(b"\n", 1)[0]
    corrupt = {
        "empty file": b"",
        "header only": head + b"\n",
        "no header": body,
        "NaN pts": head + b"\n" + b"nan" + row[row.index(b","):] + b"\n",
        "inf target_x": head + b"\n" + b",".join(
            (b"inf" if i == head.split(b",").index(b"target_x") else f)
            for i, f in enumerate(row.split(b","))) + b"\n",
        "huge pts": head + b"\n" + b"1e300" + row[row.index(b","):] + b"\n",
        "missing column": head.replace(b"pts,", b"") + b"\n" + body,
        "short row": tel0 + b"1,2,3\n",
        "lost = 7": head + b"\n" + b",".join(
            (b"7" if i == head.split(b",").index(b"lost") else f)
            for i, f in enumerate(row.split(b","))) + b"\n",
        "invalid UTF-8": tel0[:200] + b"\xff\xfe" + tel0[200:],
        "NUL byte": tel0[:100] + b"\x00" + tel0[100:],
    }
    for label, data in corrupt.items():
        st = case(data, truth0, False, f"corrupt telemetry ({label})")
        if st != 2:
            failures += 1
            print(f"FAIL corrupt telemetry ({label}): exit {st}, expected 2")
    if truth0 is not None:
        st = case(tel0, truth0.replace(b"true_x", b"tru_x"), False, "truth missing column")
        if st != 2:
            failures += 1
            print(f"FAIL truth without true_x: exit {st}, expected 2")

    # 3. mutations
    rng = random.Random(args.seed)
    for it in range(args.iterations):
        n, tel, truth = seeds[rng.randrange(len(seeds))]
        plot = it % 50 == 49
        if truth is not None and rng.random() < 0.4:
            case(tel, mutate(rng, truth, tel), plot, f"iteration {it} ({n}, truth)")
        else:
            case(mutate(rng, tel, truth), truth, plot, f"iteration {it} ({n}, telemetry)")

    # 4. as the user runs it: one line on stderr, exit 2, no traceback
    for label in ("NaN pts", "missing column", "invalid UTF-8"):
        with open(tel_path, "wb") as f:
            f.write(corrupt[label])
        p = subprocess.run([sys.executable, args.report, tel_path, "--width", "320",
                            "--height", "240"], capture_output=True, text=True)
        if p.returncode != 2 or "Traceback" in p.stderr or \
                len(p.stderr.strip().split("\n")) != 1:
            failures += 1
            print(f"FAIL subprocess ({label}): exit {p.returncode}, stderr {p.stderr!r}")
        else:
            print(f"subprocess ({label}): exit 2, {p.stderr.strip()}")

    total = sum(counts.values())
    print(f"fuzz telemetry: {total} executions ({args.iterations} mutated), "
          f"{counts[0] + counts[1]} accepted, {counts[2]} rejected with exit 2, "
          f"{failures} failures")
    for f in os.listdir(plots) if os.path.isdir(plots) else []:
        os.unlink(os.path.join(plots, f))
    for f in (tel_path, truth_path):
        if os.path.exists(f):
            os.unlink(f)
    if os.path.isdir(plots):
        os.rmdir(plots)
    os.rmdir(tmp)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
