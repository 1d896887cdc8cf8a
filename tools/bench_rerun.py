"""Cost of live rerun logging (docs/performance.md): the same run with and without ``--rerun FILE.rrd``.

    python tools/bench_rerun.py [--N 25] [--periods 0.2] [--device cpu] [--repeat 2] [--snapshot-every 0.05]
Prints the wall times of the whole `warpsph run` command, the overhead and the recording size.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time


def timed(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--N", type=int, default=25)
    p.add_argument("--periods", type=float, default=0.2)
    p.add_argument("--device", default="cpu")
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--snapshot-every", type=float, default=0.05, help="output.snapshot_every (periods)")
    a = p.parse_args(argv)
    d = tempfile.mkdtemp()
    base = [sys.executable, "-m", "warpsph", "run", "heave_tank", "--N", str(a.N), "--periods", str(a.periods),
            "--device", a.device, "--quiet", "--overwrite", "--set", f"output.snapshot_every={a.snapshot_every}"]
    plain, logged = [], []
    rrd = os.path.join(d, "r.rrd")
    for k in range(a.repeat):
        plain.append(timed(base + ["--out", os.path.join(d, f"a{k}.h5")]))
        logged.append(timed(base + ["--out", os.path.join(d, f"b{k}.h5"), "--rerun", rrd]))
    mp, ml = sum(plain) / len(plain), sum(logged) / len(logged)
    print(f"N = {a.N}, {a.periods} T, device {a.device}, snapshot every {a.snapshot_every} T, {time.strftime('%Y-%m-%d')}")
    print("| | " + " | ".join(f"run {k + 1}" for k in range(a.repeat)) + " | mean |")
    print("|---|" + "---|" * (a.repeat + 1))
    print("| without --rerun | " + " | ".join(f"{t:.2f} s" for t in plain) + f" | {mp:.2f} s |")
    print("| with --rerun FILE.rrd | " + " | ".join(f"{t:.2f} s" for t in logged) + f" | {ml:.2f} s |")
    print(f"overhead: {ml - mp:+.2f} s ({100 * (ml - mp) / mp:+.1f} %), recording {os.path.getsize(rrd) / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
