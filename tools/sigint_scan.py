"""A Ctrl-C at every K-th Python call of `warpsph run`, from main()'s signal hold to the start of the step loop.

Each trial runs the CLI in a subprocess whose sitecustomize raises SIGINT at the K-th Python function call of the
main thread (a deterministic stand-in for a Ctrl-C that lands there), and tabulates the exit codes: 130 (stopped
before anything was written) and 3 (stopped after the first step, resumable) are right; a traceback, or exit 0 (the
signal lost and the run gone on to its end), is a defect. The scan starts at the first call after main() has
installed its hold (cli.SignalHold, at build_parser): before it are Python's own start, the import of warpsph.cli
and the first lines of main(), where no handler of ours is installed yet.

    python tools/sigint_scan.py [--stride 500] [--first K] [--last 80000] [--jobs 2]
"""
from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
RUN = ["-m", "warpsph", "run", "heave_tank", "--N", "12", "--periods", "0.2", "--device", "cpu", "--quiet",
       "--set", "output.snapshot_every=0.01", "--set", "output.checkpoint_every_steps=20"]

SITECUSTOMIZE = """
import os, signal, sys
_k, _mark, _n = int(os.environ["SIGINT_AT_CALL"]), os.environ.get("SIGINT_MARK"), [0]
def _profile(frame, event, arg):
    if event != "call":
        return
    _n[0] += 1
    if _mark and frame.f_code.co_name == _mark:
        sys.setprofile(None)
        sys.stderr.write(f"mark {_mark} at call {_n[0]}\\n")
    elif _n[0] == _k:
        sys.setprofile(None)
        signal.raise_signal(signal.SIGINT)
sys.setprofile(_profile)
"""


def trial(k, site, out_dir, mark=None):
    """(exit code, stderr) of one run with SIGINT at Python call k (0: none; `mark`: report that function's call)."""
    out = os.path.join(out_dir, f"k{k}.h5")
    env = dict(os.environ, SIGINT_AT_CALL=str(k),
               PYTHONPATH=os.pathsep.join(filter(None, [site, os.environ.get("PYTHONPATH")])))
    if mark:
        env["SIGINT_MARK"] = mark
    p = subprocess.run([sys.executable, *RUN, "--out", out, "--overwrite"], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=300)
    return p.returncode, p.stderr


def call_of(name, site, out_dir):
    """The Python call number at which `name` is first entered in an undisturbed run."""
    err = trial(0, site, out_dir, mark=name)[1]
    line = next((ln for ln in err.splitlines() if ln.startswith(f"mark {name} at call ")), None)
    if line is None:
        sys.exit(f"sigint_scan: {name} was never called; is warpsph installed?")
    return int(line.rsplit(" ", 1)[1])


def positive(text):
    """An argparse type: an integer >= 1 (a stride or a job count of 0 would make no trials or no workers)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stride", type=positive, default=500, help="calls between two trials")
    ap.add_argument("--first", type=int, default=None, help="first call tried (default: main()'s hold in place)")
    ap.add_argument("--last", type=int, default=None, help="last call tried (default: the run loop's start)")
    ap.add_argument("--jobs", type=positive, default=2, help="trials side by side")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(tmp, "sitecustomize.py"), "w") as f:
            f.write(SITECUSTOMIZE)
        start = call_of("main", tmp, tmp)
        hold = call_of("build_parser", tmp, tmp)
        first, last = max(a.first or hold, hold), a.last or call_of("_advance", tmp, tmp)
        ks = list(range(first, last + 1, a.stride))
        with ThreadPoolExecutor(a.jobs) as pool:
            results = list(pool.map(lambda k: (k, *trial(k, tmp, tmp)), ks))
    tally = collections.Counter()
    bad = []
    for k, rc, err in results:
        kind = "traceback" if "Traceback" in err else f"exit {rc}"
        tally[kind] += 1
        if kind not in ("exit 130", "exit 3"):
            bad.append((k, kind, err.strip().splitlines()[-1] if err.strip() else ""))
    print(f"SIGINT at calls {first}..{last} (main() entered at call {start}, the hold in place from {hold}), "
          f"every {a.stride}: {len(ks)} trials")
    print("| outcome | trials |\n|---|---|")
    for kind, n in sorted(tally.items()):
        print(f"| {kind} | {n} |")
    for k, kind, last_line in bad:
        print(f"call {k}: {kind}: {last_line}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
