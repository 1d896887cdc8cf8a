"""A batch of members against their solo runs on one device: every series and snapshot dataset compared exactly.

    python tools/batch_check.py --device cuda:0 --N 25 --periods 0.3 [--members 3] [--out /tmp/batch_check]

Runs the members (heave tank, seeds 1..B, lattice noise 0.01 Δr, reordered every 50 steps) together
(warpsph/batch.py BatchSimulation) and one after another (Simulation), both captured on CUDA, and prints per
member its rows, frames and the datasets that differ (with the largest difference); exits 1 if any differs.
tests/test_batch.py makes the same comparison on the CPU.
"""
import argparse
import os
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.batch import BatchSimulation  # noqa: E402
from warpsph.config import load_case  # noqa: E402
from warpsph.simulation import Simulation  # noqa: E402

CASE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cases", "heave_tank.toml")


def differing(a, b):
    """(dataset, largest |difference| or 'shape') of the series and frames of run file a that differ from b's."""
    out = []
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for g in ("series", "frames"):
            for k in fa[g]:
                x, y = fa[g][k][()], fb[g][k][()]
                if x.shape != y.shape:
                    out.append((f"{g}/{k}", "shape"))
                elif not np.array_equal(x, y, equal_nan=True):
                    out.append((f"{g}/{k}", float(np.nanmax(np.abs(x.astype(float) - y.astype(float))))))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--N", type=int, default=25)
    p.add_argument("--periods", type=float, default=0.3)
    p.add_argument("--members", type=int, default=3)
    p.add_argument("--out", default="/tmp/batch_check")
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    cases = [load_case(CASE, overrides={"numerics.N": a.N, "run.periods": a.periods, "run.seed": 1 + b,
                                        "run.lattice_noise": 0.01, "numerics.reorder_every": 50})
             for b in range(a.members)]
    batch = [os.path.join(a.out, f"batch_{b}.h5") for b in range(a.members)]
    solo = [os.path.join(a.out, f"solo_{b}.h5") for b in range(a.members)]
    for f in batch + solo:
        if os.path.exists(f):
            os.remove(f)
    t0 = time.time()
    res = BatchSimulation(cases, batch, device=a.device).run()
    tb = time.time() - t0
    t0 = time.time()
    for c, f in zip(cases, solo):
        Simulation(c, out=f, device=a.device, quiet=True).run()
    print(f"N = {a.N}, {a.periods} T, {a.members} members on {a.device}: batch {tb:.1f} s, one after another "
          f"{time.time() - t0:.1f} s; {[r['status'] for r in res]}")
    bad = 0
    for b in range(a.members):
        d = differing(solo[b], batch[b])
        with h5py.File(solo[b], "r") as f:
            rows, frames = len(f["series/t"]), len(f["frames/t"])
        print(f"member {b}: {rows} rows, {frames} frames, differing: {d[:6] or 'none'}")
        bad += bool(d)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
