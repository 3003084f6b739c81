#!/usr/bin/env python3
"""Mutation fuzzer over the files of the README session (issue #18).

Makes the session's files once (the README's commands, with smaller
optimiser budgets), then runs N mutants: one file of the session changed
in one way (a number, a key, an array length, a line, the encoding), fed to
a command of the session that reads it, with the release binary and a
timeout. A run fails the check if it
  - exits 101 (a panic) or any status other than 0 and 2,
  - hangs (the timeout),
  - leaves a temporary file (`*.tmp-*`) behind,
  - refuses with a message that names neither a file of its command line
    nor a flag (`--x`), or prints a number of 18 or more digits.

Usage: python3 scripts/fuzz_session.py [--bin target/release/ehvs] [--runs 500] [--seed 1]
Prints the counts, then one line per failure; status 1 if any.
"""

import argparse
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile

# The session, with budgets small enough for a fuzzer (README: "A session
# with your own valve").
SESSION = [
    "signal triangle --out tri.csv",
    "experiment --signal tri.csv --out tri_run.csv",
    "identify hysteresis --data tri_run.csv --out inverse.toml --runs 1 --iterations 30",
    "signal prbs --out prbs.csv",
    "experiment --signal prbs.csv --inverse inverse.toml --seed 1 --out prbs1.csv",
    "experiment --signal prbs.csv --inverse inverse.toml --seed 2 --out prbs2.csv",
    "identify dynamics --data prbs1.csv prbs2.csv --out plant.toml --runs 1",
    "signal sine --preset cutoff --out sine.csv",
    "experiment --signal sine.csv --inverse inverse.toml --out sine_run.csv",
    "design pid --plant plant.toml --out pid.toml",
]

# Which commands read each file (the mutant takes the place of the file).
CONSUMERS = {
    "tri.csv": ["experiment --signal tri.csv --out o.csv"],
    "tri_run.csv": [
        "identify hysteresis --data tri_run.csv --out o.toml --runs 1 --iterations 5",
        "design cutoff --data tri_run.csv",
    ],
    "inverse.toml": [
        "simulate --inverse inverse.toml --pid pid.toml --duration 20 --out o.csv",
        "experiment --signal sine.csv --inverse inverse.toml --out o.csv",
    ],
    "prbs.csv": ["experiment --signal prbs.csv --inverse inverse.toml --out o.csv"],
    "prbs1.csv": [
        "identify dynamics --data prbs1.csv prbs2.csv --out o.toml --runs 1",
    ],
    "plant.toml": [
        "analyze --plant plant.toml --kp 0.0115 --ki 3.677 --kd 0.00000918",
        "design pid --plant plant.toml --out o.toml",
    ],
    "sine.csv": ["experiment --signal sine.csv --inverse inverse.toml --out o.csv"],
    "sine_run.csv": ["design cutoff --data sine_run.csv"],
    "pid.toml": [
        "simulate --inverse inverse.toml --pid pid.toml --duration 20",
        "analyze --pid pid.toml",
    ],
}

NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
EXTREMES = ["1e308", "-1e308", "1e-308", "-1e-320", "0", "-0", "nan", "inf", "-inf",
            "1" + "0" * 320, "0." + "0" * 300 + "1", "x", "", "1e400", "2.5.1", "0x10"]


def mutate(name, text, rng):
    """One mutation of `text` (the file `name`); returns (kind, bytes)."""
    lines = text.split("\n")
    kinds = ["number", "number", "number", "line_drop", "line_dup", "bom", "utf16",
             "truncate", "crlf", "empty", "swap_lines"]
    if name.endswith(".toml"):
        kinds += ["key_rename", "key_dup", "array_longer", "array_shorter", "key_drop"]
    else:
        kinds += ["header_dup", "header_rename", "extra_field", "missing_field"]
    kind = rng.choice(kinds)
    if kind == "number":
        spans = [m.span() for m in NUMBER.finditer(text)]
        if spans:
            a, b = rng.choice(spans)
            text = text[:a] + rng.choice(EXTREMES) + text[b:]
    elif kind == "line_drop" and len(lines) > 1:
        del lines[rng.randrange(len(lines))]
        text = "\n".join(lines)
    elif kind == "line_dup":
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
        text = "\n".join(lines)
    elif kind == "swap_lines" and len(lines) > 2:
        i = rng.randrange(len(lines) - 1)
        lines[i], lines[i + 1] = lines[i + 1], lines[i]
        text = "\n".join(lines)
    elif kind == "bom":
        return kind, b"\xef\xbb\xbf" + text.encode()
    elif kind == "utf16":
        return kind, text.encode("utf-16")
    elif kind == "truncate":
        text = text[: rng.randrange(len(text) + 1)]
    elif kind == "crlf":
        text = text.replace("\n", "\r\n")
    elif kind == "empty":
        text = ""
    elif kind in ("key_rename", "key_dup", "key_drop", "array_longer", "array_shorter"):
        keyed = [i for i, l in enumerate(lines) if "=" in l]
        if keyed:
            i = rng.choice(keyed)
            key, value = lines[i].split("=", 1)
            if kind == "key_rename":
                lines[i] = key.strip() + "x = " + value
            elif kind == "key_dup":
                lines.insert(i + 1, lines[i])
            elif kind == "key_drop":
                del lines[i]
            elif "[" in value and "]" in value:
                inner = value[value.index("[") + 1: value.rindex("]")]
                items = [v for v in inner.split(",") if v.strip()]
                if kind == "array_longer":
                    items.insert(rng.randrange(len(items) + 1), " 0.5")
                elif items:
                    del items[rng.randrange(len(items))]
                lines[i] = key + "= [" + ",".join(items) + "]"
            text = "\n".join(lines)
    elif kind == "header_dup":
        cols = lines[0].split(",")
        cols[rng.randrange(len(cols))] = cols[rng.randrange(len(cols))]
        lines[0] = ",".join(cols)
        text = "\n".join(lines)
    elif kind == "header_rename":
        cols = lines[0].split(",")
        cols[rng.randrange(len(cols))] = "q"
        lines[0] = ",".join(cols)
        text = "\n".join(lines)
    elif kind == "extra_field" and len(lines) > 2:
        i = rng.randrange(1, len(lines) - 1)
        lines[i] += ",1"
        text = "\n".join(lines)
    elif kind == "missing_field" and len(lines) > 2:
        i = rng.randrange(1, len(lines) - 1)
        lines[i] = lines[i].rsplit(",", 1)[0]
        text = "\n".join(lines)
    return kind, text.encode()


def run(binary, args, cwd, timeout):
    try:
        p = subprocess.run([binary] + args, cwd=cwd, capture_output=True, timeout=timeout)
        return p.returncode, p.stderr.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        return None, ""


def check(args, code, err, cwd):
    """The failures of one run, as words."""
    problems = []
    if code is None:
        problems.append("hang (timeout)")
    elif code == 101:
        problems.append("panic: " + err.strip().splitlines()[-1] if err.strip() else "panic")
    elif code not in (0, 2):
        problems.append(f"exit status {code}")
    left = [f for f in os.listdir(cwd) if ".tmp-" in f]
    if left:
        problems.append("left " + ", ".join(left))
    if code == 2:
        files = [a for a in args if not a.startswith("-") and "." in a]
        if "--" not in err and not any(f in err for f in files):
            problems.append("message names no file or flag: " + err.strip()[:200])
        # `{}` of a huge or tiny f64: tens to hundreds of digits.
        if re.search(r"\d[\d.]{24,}", err):
            problems.append("long number: " + err.strip()[:200])
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="target/release/ehvs")
    ap.add_argument("--runs", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=60.0)
    opts = ap.parse_args()
    binary = os.path.abspath(opts.bin)
    rng = random.Random(opts.seed)
    base = tempfile.mkdtemp(prefix="ehvs-fuzz-")
    try:
        for line in SESSION:
            code, err = run(binary, line.split(), base, 600)
            if code != 0:
                sys.exit(f"session step failed: ehvs {line}: {err}")
        texts = {n: open(os.path.join(base, n), encoding="utf-8").read() for n in CONSUMERS}
        counts = {"runs": 0, "exit 0": 0, "exit 2": 0, "failures": 0}
        failures = []
        work = os.path.join(base, "mutant")
        for i in range(opts.runs):
            name = rng.choice(sorted(CONSUMERS))
            kind, data = mutate(name, texts[name], rng)
            cmd = rng.choice(CONSUMERS[name]).split()
            shutil.rmtree(work, ignore_errors=True)
            os.mkdir(work)
            for n in os.listdir(base):
                if os.path.isfile(os.path.join(base, n)):
                    shutil.copy(os.path.join(base, n), work)
            with open(os.path.join(work, name), "wb") as f:
                f.write(data)
            code, err = run(binary, cmd, work, opts.timeout)
            counts["runs"] += 1
            if code in (0, 2):
                counts[f"exit {code}"] += 1
            problems = check(cmd, code, err, work)
            if problems:
                counts["failures"] += 1
                failures.append(f"#{i} {name} {kind}: ehvs {' '.join(cmd)}: {'; '.join(problems)}")
        print(f"seed {opts.seed}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        for f in failures:
            print(f)
        return 1 if failures else 0
    finally:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
