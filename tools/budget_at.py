"""Energy-budget terms of run files at chosen times, in ΔE (docs/walls.md and docs/validation.md tables).

    python tools/budget_at.py RUN.h5 [RUN2.h5 ...] [--at 0.5 0.6 1.0] [--series E_diss E_shift E_delta E_B E_Vturb]
For each file: E_diss at every --at (t/T, linear interpolation of the series), the other --series at the last
--at, the closure residual max |ε|/ΔE and the largest particle speed of the series (u_max).
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.io_hdf5 import open_run  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("runs", nargs="+")
    p.add_argument("--at", type=float, nargs="+", default=[0.5, 0.6, 1.0], help="times in periods T")
    p.add_argument("--series", nargs="+", default=["E_shift", "E_delta", "E_B", "E_Vturb"])
    a = p.parse_args(argv)
    for path in a.runs:
        with open_run(path) as f:
            s, T, dE = f["series"], float(f.attrs["T"]), float(f.attrs["dE"])
            t = s["t"][()]
            at = lambda k, x: float(np.interp(x * T, t, s[k][()])) / dE  # noqa: E731
            cols = [f"E_diss@{x:g}T {at('E_diss', x):+.3f}" for x in a.at]
            cols += [f"{k}@{a.at[-1]:g}T {at(k, a.at[-1]):+.3f}" for k in a.series]
            cols += [f"max|eps| {np.abs(s['eps'][()]).max() / dE:.1e}", f"u_max {s['u_max'][()].max():.2f} m/s",
                     f"status {f.attrs['status']}, to {t[-1] / T:.3f} T"]
        print(f"{path}: " + ", ".join(cols) + "  (ΔE units)")


if __name__ == "__main__":
    main()
