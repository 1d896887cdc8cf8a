"""Does the fluid leave the bottom in the tension phase, and where does it cavitate? (docs/les_sph.md)

    python tools/cavitation_scan.py RUN.h5 [--from 0.2] [--to 0.6] [--p-cav -5000]
Reads the snapshots of a run made with `output.fields` holding "x" and "p" (e.g.
`--set 'output.fields=["x","p"]' --set output.snapshot_every=0.05`). For each snapshot in [from, to] T it prints
the fraction of the bottom (bins of Δr) with a fluid particle below 1.5 Δr, the largest gap between the bottom and
the lowest particle of a column, the number of particles below p_cav and the smallest pressure, with E_diss, E_B
and E_C at that time. The paper's LES-SPH leaves the bottom near t/T = 0.385 (numerical cavitation) and hits the
roof flat near 0.46; δ-LES-SPH keeps the fluid on the bottom.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.analysis import bottom_contact  # noqa: E402
from warpsph.io_hdf5 import open_run  # noqa: E402


def scan(path, t0, t1, p_cav):
    with open_run(path) as h:
        s, fr, a = h["series"], h["frames"], h.attrs
        T, dE, L, dr = a["T"], a["dE"], a["L"], a["dr"]
        if "p" not in fr or "x" not in fr:
            raise SystemExit(f"{path}: the snapshots hold {sorted(fr.keys())}; need 'x' and 'p' (output.fields)")
        t = s["t"][()]
        print(f"{path}: {a['status']}, scheme {a.get('scheme', '?')}, N = {a['N']}, to t/T = {t[-1] / T:.3f}")
        print(f"| t/T | bottom covered | largest bottom gap (Δr) | particles p < {p_cav:.0f} Pa | p_min (Pa) | "
              "E_diss/ΔE | E_B/ΔE | E_C/ΔE |")
        print("|---|---|---|---|---|---|---|---|")
        for k in range(len(fr["t"])):
            tk = fr["t"][k] / T
            if tk < t0 - 1e-9 or tk > t1 + 1e-9:
                continue
            j = min(np.searchsorted(t, fr["t"][k]), len(t) - 1)
            x, p = fr["x"][k], fr["p"][k]
            cov, gap = bottom_contact(x, L, dr)
            print(f"| {tk:.3f} | {cov:.2f} | {gap:.1f} | {int(np.sum(p < p_cav))} | {p.min():.0f} | "
                  f"{s['E_diss'][j] / dE:+.3f} | {s['E_B'][j] / dE:+.3f} | {s['E_C'][j] / dE:+.3f} |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--from", dest="t0", type=float, default=0.2, help="first t/T (default 0.2)")
    ap.add_argument("--to", dest="t1", type=float, default=0.6, help="last t/T (default 0.6)")
    ap.add_argument("--p-cav", type=float, default=-5000.0, help="tension threshold in Pa (default −5000)")
    a = ap.parse_args(argv)
    for r in a.runs:
        scan(r, a.t0, a.t1, a.p_cav)


if __name__ == "__main__":
    main()
