"""How much of the tank the particles cover, against the energy terms, frame by frame (docs/continuity.md).

    python tools/fill_scan.py RUN.h5 [RUN2.h5 ...]
For each snapshot: the fraction of 4Δr cells of the tank holding at least one particle (0.5 for the fluid at rest,
the filling ratio H/D), the median kernel sum Σ_j W_ij L H/n of the particles away from the walls (1 for a coherent
fluid, 0.5 for the gas; `warpsph.analysis.kernel_fill`), E_diss, E_B, E_C in ΔE, the smallest pressure and the
largest speed at that time. A fluid that turns into a particle gas filling the tank shows covered → 1.00 and the
kernel sum → 0.5 with p_min > 0 and E_C, E_B growing.
Make the run with snapshots, e.g. `warpsph run heave_tank --N 25 --periods 4 --set output.snapshot_every=0.5`.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.analysis import covered_fraction, kernel_fill  # noqa: E402
from warpsph.io_hdf5 import open_run  # noqa: E402


def scan(path):
    with open_run(path) as h:
        s, fr, a = h["series"], h["frames"], h.attrs
        T, dE, L, D, dr = a["T"], a["dE"], a["L"], a["D"], a["dr"]
        area = L * a["H"] / a["n_fluid"]
        h_ = a.get("h", 2.0 * dr)  # files written before numerics.h_over_dr hold no h: they ran with h = 2Δr
        t = s["t"][()]
        print(f"{path}: {a['status']}, N = {a['N']}, to t/T = {t[-1] / T:.3f}")
        print("| t/T | covered | kernel sum | E_diss/ΔE | E_B/ΔE | E_C/ΔE | p_min (Pa) | u_max (m/s) |")
        print("|---|---|---|---|---|---|---|---|")
        for k in range(len(fr["t"])):
            j = min(np.searchsorted(t, fr["t"][k]), len(t) - 1)
            x = fr["x"][k]
            print(f"| {fr['t'][k] / T:.2f} | {covered_fraction(x, L, D, dr):.2f} | {kernel_fill(x, L, D, h_, area):.3f} | "
                  f"{s['E_diss'][j] / dE:+.3f} | {s['E_B'][j] / dE:+.3f} | "
                  f"{s['E_C'][j] / dE:+.3f} | {s['p_min'][j]:.0f} | {s['u_max'][j]:.1f} |")


if __name__ == "__main__":
    for p in sys.argv[1:]:
        scan(p)
