"""Write cost and size of the snapshot datasets with and without compression (docs/performance.md).

Writes F snapshots of n fluid particles the way `RunWriter.append_frame` does (one chunk per frame, resize,
write, flush under SWMR) with each filter, then reads them back with a second SWMR reader. The fields are
synthetic but of a run's character: a lattice with float32 noise, hydrostatic pressure with 1 % noise, the
density from the linear EOS, noisy velocities, vorticity and μ_T/μ, the free-surface flag mostly 0.
With ``--run RUN.h5`` the size ratio is also measured on that run's own snapshots.

    python tools/bench_h5_compression.py [--n 33000 133000] [--frames 20] [--run heave.h5]
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time

import h5py
import numpy as np

from warpsph.io_hdf5 import FRAME_FIELDS, LIBVER, open_run

FILTERS = {"none": {}, "lzf": {"compression": "lzf", "shuffle": True},
           "gzip-1": {"compression": "gzip", "compression_opts": 1, "shuffle": True},
           "gzip-4": {"compression": "gzip", "compression_opts": 4, "shuffle": True}}


def synthetic(n, rng):
    side = int(np.sqrt(n * 3)) + 1
    X, Y = np.meshgrid(np.arange(side), np.arange(side // 3 + 1))
    x = np.stack([X.ravel()[:n], Y.ravel()[:n]], 1) * 1e-3 + rng.normal(0, 1e-4, (n, 2))
    p = 1000 * 9.81 * (0.03 - x[:, 1]) * (1 + rng.normal(0, 0.01, n))
    return {"x": x, "u": rng.normal(0, 0.5, (n, 2)), "p": p, "rho": 1000 + p / 1.6e5,
            "muT_mu": np.abs(rng.normal(2, 1, n)), "vorticity": rng.normal(0, 50, n),
            "fs": (rng.random(n) < 0.05).astype(np.int8)}


def write(path, frames, opts):
    n = frames[0]["p"].shape[0]
    with h5py.File(path, "w", libver=LIBVER) as f:
        ds = {}
        for name, (shape, dtype, _, _) in FRAME_FIELDS.items():
            ds[name] = f.create_dataset(name, (0, n) + shape, maxshape=(None, n) + shape, dtype=dtype,
                                        chunks=(1, n) + shape, **opts)
        f.swmr_mode = True
        t0 = time.perf_counter()
        for fr in frames:
            for name, d in ds.items():
                k = d.shape[0]
                d.resize(k + 1, axis=0)
                d[k] = fr[name]
            f.flush()
        dt = (time.perf_counter() - t0) / len(frames)
    with h5py.File(path, "r", swmr=True) as f:  # a SWMR reader sees every frame
        assert all(f[name].shape[0] == len(frames) for name in FRAME_FIELDS)
    return dt, os.path.getsize(path)


def run_ratio(run, opts, tmp):
    with open_run(run) as f:
        fr = f["frames"]
        n = min(fr[k].shape[0] for k in fr)
        frames = [{k: fr[k][i] for k in FRAME_FIELDS if k in fr} for i in range(n)]
    return write(os.path.join(tmp, "r.h5"), frames, opts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[33000, 133000], help="fluid particles (N = 100, 200)")
    ap.add_argument("--frames", type=int, default=20, help="snapshots written per filter")
    ap.add_argument("--run", help="also measure the size ratio on this run file's snapshots")
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.n:
            frames = [synthetic(n, rng) for _ in range(a.frames)]
            base = None
            for name, opts in FILTERS.items():
                dt, size = write(os.path.join(tmp, f"{name}.h5"), frames, opts)
                base = base or size
                print(f"n = {n:7d}  {name:7s} {dt * 1e3:8.2f} ms/frame  {size / 1e6:8.2f} MB  ({size / base:.2f})")
        if a.run:
            base = None
            for name, opts in FILTERS.items():
                dt, size = run_ratio(a.run, opts, tmp)
                base = base or size
                print(f"{a.run}  {name:7s} {dt * 1e3:8.2f} ms/frame  size {size / base:.2f}")


if __name__ == "__main__":
    main()
