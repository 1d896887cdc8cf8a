"""Does the fluid stay on the bottom in the tension phase? (numerical cavitation, docs/walls.md, docs/shifting.md)

    python tools/bottom_scan.py N [KEY=VALUE ...]       e.g.  python tools/bottom_scan.py 25
    python tools/bottom_scan.py RUN.h5 [RUN2.h5 ...]    the snapshots of run files (any device)
Heave case; at t/T = 0.25 … 0.5 prints the fraction of the bottom (bins of Δr) with a fluid particle below
1.5 Δr, the largest gap between the bottom and the lowest particle of a column (`flow_checks.bottom_contact`), the
mean pressure near the bottom, the fluid's lowest and highest y and the max speed. CPU. With run files: the
fraction and the gap at every snapshot up to 0.6 T.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.flow_checks import bottom_contact  # noqa: E402


def scan_files(paths):
    from warpsph.io_hdf5 import open_run
    for path in paths:
        with open_run(path) as f:
            T, L, dr = float(f.attrs["T"]), float(f.attrs["L"]), float(f.attrs["dr"])
            t = f["frames/t"][()]
            print(path)
            for k in np.flatnonzero(t <= 0.6 * T + 1e-12):
                cov, gap = bottom_contact(f["frames/x"][k], L, dr)
                print(f"  t/T={t[k] / T:.3f} bottom coverage {cov:.3f}  max gap {gap:.1f} dr")


def simulate(argv):
    from _diag import setup
    case, m, st, sol = setup("heave_tank", {"numerics.N": int(argv[0]), "run.periods": 0.5}, argv[1:])
    T, dr, L = case.motion.period, case.dr, case.tank.L
    marks = [0.25, 0.3, 0.35, 0.4, 0.45, 0.5]
    while marks:
        sol.step(st)
        t = float(st.t.numpy()[0]) / T
        if t >= marks[0] * (1 - 1e-9):
            marks.pop(0)
            f = sol.fields(st)
            x, p = f["x"], f["p"]
            cov, gap = bottom_contact(x, L, dr)
            low = x[:, 1] < 1.5 * dr
            print(f"t/T={t:.3f} bottom coverage {cov:.3f}  max gap {gap:.1f} dr  p near bottom "
                  f"{p[low].mean() if low.any() else float('nan'):8.0f} Pa  y {x[:, 1].min() / dr:.2f}..{x[:, 1].max() / dr:.1f} dr"
                  f"  u_max {np.linalg.norm(f['u'], axis=1).max():.2f} m/s", flush=True)


def main(argv):
    if not argv:
        raise SystemExit(__doc__.strip().splitlines()[2].strip())
    if argv[0].endswith(".h5"):
        try:
            scan_files(argv)
        except (OSError, ValueError, KeyError) as exc:  # RunFileError is a ValueError; KeyError: no snapshots
            raise SystemExit(f"bottom_scan.py: {exc}") from None
    else:
        simulate(argv)


if __name__ == "__main__":
    main(sys.argv[1:])
