"""Fault injection against the run loop and its output: N trials of a tiny CPU run, each hit by one fault, then
resumed; prints a table of the outcomes (docs/validation.md).

    python tools/fault_inject.py --trials 20 [--seed 1] [--N 12] [--keep DIR]

Faults, drawn in turn: `kill` (SIGKILL at a random moment), `diskfull` (a file-size limit, RLIMIT_FSIZE, at a
random fraction of the final file; SIGXFSZ ignored so that writes fail with EFBIG), `concurrent` (a second writer
of the same file while the first runs, also with --overwrite), `checkpoint` (the checkpoint of a stopped run
truncated, zeroed, or one byte flipped), `flip` (64 random bytes of a stopped run's .h5 flipped).

Outcomes: "resumed bitwise" (every series row and frame equals the uninterrupted run's after `--resume`),
"refused with a message" (exit 2 with one line on stderr naming what is wrong, no traceback, nothing written
before lost), "anything else" (a traceback, a hang past the timeout, a resumed run that differs, a crash).
"""
from __future__ import annotations

import argparse
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
KINDS = ("kill", "diskfull", "concurrent", "checkpoint", "flip")
TIMEOUT = 120.0


def run_args(N, out, *extra):
    return [sys.executable, "-m", "warpsph", "run", "heave_tank", "--N", str(N), "--periods", "0.2", "--quiet",
            "--device", "cpu", "--set", "output.snapshot_every=0.01", "--set", "output.checkpoint_every_steps=20",
            "--out", out, *extra]


def resume_args(out):
    return [sys.executable, "-m", "warpsph", "run", "--resume", out, "--quiet"]


def call(cmd, preexec=None, timeout=TIMEOUT):
    try:
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout, preexec_fn=preexec)
        return p.returncode, p.stderr
    except subprocess.TimeoutExpired:
        return "timeout", ""


def contents(path):
    with h5py.File(path, "r") as f:
        return {f"{g}/{k}": f[g][k][()] for g in ("series", "frames") for k in f[g]}, f.attrs["status"]


def same(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


def refused(rc, err):
    lines = [ln for ln in err.splitlines() if ln.strip() and "CUDA" not in ln]
    return rc == 2 and len(lines) == 1 and "Traceback" not in err


def resume_until_done(out, ref, tries=3):
    """--resume until complete; 'bitwise' when it then equals the reference, else what happened."""
    for _ in range(tries):
        rc, err = call(resume_args(out))
        if rc == 0:
            data, status = contents(out)
            return "bitwise" if status == "complete" and same(data, ref) else "other: resumed but differs"
        if refused(rc, err):
            return "refused"
        if rc != 3:
            return f"other: rc {rc}: {err.strip().splitlines()[-1:] if err.strip() else ''}"
    return "other: never completed"


def stopped_run(N, out, rng):
    rc, err = call(run_args(N, out, "--max-steps", str(rng.randrange(30, 150))))
    assert rc == 3, (rc, err)


def trial(kind, N, d, ref, size, rng):
    out = os.path.join(d, "t.h5")
    if kind == "kill":
        p = subprocess.Popen(run_args(N, out), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(2.0, 5.0))
        p.send_signal(signal.SIGKILL)
        p.wait()
        if not os.path.exists(out + ".ckpt.npz"):
            return "other: no checkpoint before the kill" if p.returncode != -9 else "skip"
        return resume_until_done(out, ref)
    if kind == "diskfull":
        lim = int(rng.uniform(*size))  # between the file of the first checkpoint and the whole file

        def pre():
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (lim, resource.RLIM_INFINITY))
        rc, err = call(run_args(N, out), preexec=pre)
        if "Traceback" in err or rc not in (1, 3):
            return f"other: disk full gave rc {rc}"
        if rc == 1:  # full before the first checkpoint: refused to resume, said so
            return "refused" if "no checkpoint was written yet" in err else f"other: rc 1: {err.strip()[-200:]}"
        return resume_until_done(out, ref)
    if kind == "concurrent":
        extra = ("--overwrite",) if rng.random() < 0.5 else ()
        p = subprocess.Popen(run_args(N, out), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        while not os.path.exists(out + ".lock") and p.poll() is None:
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 1.5))
        rc2, err2 = call(run_args(N, out, *extra))
        p.wait(timeout=TIMEOUT)
        data, status = contents(out)
        ok1 = p.returncode == 0 and status == "complete" and same(data, ref)
        return "refused" if ok1 and refused(rc2, err2) else f"other: first rc {p.returncode}, second rc {rc2}"
    stopped_run(N, out, rng)
    before, _ = contents(out)
    if kind == "checkpoint":
        ck = out + ".ckpt.npz"
        raw = bytearray(open(ck, "rb").read())
        how = rng.choice(("truncate", "zero", "flip"))
        if how == "truncate":
            raw = raw[: rng.randrange(1, len(raw))]
        elif how == "zero":
            raw = bytearray(len(raw))
        else:
            raw[rng.randrange(len(raw))] ^= 0xFF
        open(ck, "wb").write(raw)
    else:
        raw = bytearray(open(out, "rb").read())
        for _ in range(64):
            raw[rng.randrange(len(raw))] ^= 1 << rng.randrange(8)
        open(out, "wb").write(raw)
    res = resume_until_done(out, ref)
    if res == "refused" and kind == "checkpoint":  # nothing written before is lost
        res = "refused" if same(contents(out)[0], before) else "other: refused, but the file changed"
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--N", type=int, default=12)
    ap.add_argument("--keep", help="keep the trial directories under this one")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    base = tempfile.mkdtemp(prefix="warpsph-faults-", dir=a.keep)
    ref_path = os.path.join(base, "ref.h5")
    rc, err = call(run_args(a.N, ref_path))
    assert rc == 0, err
    ref, _ = contents(ref_path)
    first = os.path.join(base, "first.h5")
    rc, err = call(run_args(a.N, first, "--max-steps", "20"))
    assert rc == 3, err
    size = (0.9 * os.path.getsize(first), os.path.getsize(ref_path))  # a tenth of the draws before it
    table = {k: {"bitwise": 0, "refused": 0, "other": 0} for k in KINDS}
    notes = []
    for i in range(a.trials):
        kind = KINDS[i % len(KINDS)]
        d = os.path.join(base, f"trial{i:03d}")
        os.makedirs(d)
        res = trial(kind, a.N, d, ref, size, rng)
        if res == "skip":
            continue
        table[kind][res.split(":")[0]] += 1
        print(f"trial {i:3d} {kind:10s} {res}", file=sys.stderr, flush=True)
        if res.startswith("other"):
            notes.append(f"trial {i} ({kind}): {res}")
        if not a.keep:
            shutil.rmtree(d)
    tot = {c: sum(t[c] for t in table.values()) for c in ("bitwise", "refused", "other")}
    print("| fault | trials | resumed bitwise | refused with a message | anything else |")
    print("|---|---|---|---|---|")
    for k, t in list(table.items()) + [("all", tot)]:
        print(f"| {k} | {sum(t.values())} | {t['bitwise']} | {t['refused']} | {t['other']} |")
    for n in notes:
        print(n)
    if not a.keep:
        shutil.rmtree(base)
    return 1 if tot["other"] else 0


if __name__ == "__main__":
    sys.exit(main())
