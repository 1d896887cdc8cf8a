"""Throughput of members sharing one GPU (`warpsph study ... --members-per-gpu K`, issue 8).

    python tools/members_per_gpu.py [--N 100] [--members 4] [--periods 0.3] [--out DIR]
Runs the same K-member ensemble twice on cuda:0 — members one after another, then all K together on their own
streams — after a warm-up that compiles the kernels, and prints the wall times, the speed-up and whether every
member's E_diss series is bitwise the same in both.
"""
import argparse
import os
import shutil
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.cli import main as cli  # noqa: E402
from warpsph.io_hdf5 import open_run  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--N", type=int, default=100)
    p.add_argument("--members", type=int, default=4)
    p.add_argument("--periods", type=float, default=0.3)
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--out", default="/tmp/mpg")
    a = p.parse_args(argv)
    shutil.rmtree(a.out, ignore_errors=True)
    base = ["study", "ensemble", "heave_tank", "--N", str(a.N), "--noise", "0.01", "--device", a.device, "--quiet"]
    cli(base + ["--realisations", "1", "--periods", "0.01", "--out", os.path.join(a.out, "warm")])
    wall = {}
    for k in (1, a.members):
        d = os.path.join(a.out, f"k{k}")
        t0 = time.time()
        rc = cli(base + ["--realisations", str(a.members), "--periods", str(a.periods), "--out", d,
                         "--members-per-gpu", str(k)])
        wall[k] = time.time() - t0
        print(f"members-per-gpu {k}: rc {rc}, wall {wall[k]:.1f} s", flush=True)
    same = []
    for j in range(a.members):
        E = []
        for k in (1, a.members):
            with open_run(os.path.join(a.out, f"k{k}", f"member_{j:03d}.h5")) as f:
                E.append(f["series/E_diss"][()])
        same.append(bool(E[0].shape == E[1].shape and np.array_equal(E[0], E[1])))
    print(f"\n| N | members | periods | one after another (s) | together, own streams (s) | speed-up | "
          f"bitwise equal members |")
    print("|---|---|---|---|---|---|---|")
    print(f"| {a.N} | {a.members} | {a.periods} | {wall[1]:.1f} | {wall[a.members]:.1f} | "
          f"{wall[1] / wall[a.members]:.2f} | {sum(same)}/{a.members} |")


if __name__ == "__main__":
    main()
