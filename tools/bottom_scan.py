"""Does the fluid stay on the bottom in the tension phase? (numerical cavitation, docs/walls.md)

    python tools/bottom_scan.py N [KEY=VALUE ...]   e.g.  python tools/bottom_scan.py 25
Heave case; at t/T = 0.25 … 0.5 prints the fraction of the bottom (bins of Δr) with a fluid particle below
1.5 Δr, the largest gap between the bottom and the lowest particle of a column, the mean pressure near the bottom,
the fluid's lowest and highest y and the max speed. CPU.
"""
import sys

import numpy as np

from _diag import setup


def main(argv):
    case, m, st, sol = setup("heave_tank", {"numerics.N": int(argv[0]), "run.periods": 0.5}, argv[1:])
    T, dr, L = case.motion.period, case.dr, case.tank.L
    nb = int(round(L / dr))
    marks = [0.25, 0.3, 0.35, 0.4, 0.45, 0.5]
    while marks:
        sol.step(st)
        t = float(st.t.numpy()[0]) / T
        if t >= marks[0] * (1 - 1e-9):
            marks.pop(0)
            f = sol.fields(st)
            x, p = f["x"], f["p"]
            col = np.clip(np.floor(x[:, 0] / dr).astype(int), 0, nb - 1)
            low = x[:, 1] < 1.5 * dr
            cov = np.zeros(nb, bool)
            cov[col[low]] = True
            ymin = np.full(nb, np.inf)
            np.minimum.at(ymin, col, x[:, 1])
            gap = np.max(ymin[np.isfinite(ymin)]) / dr
            print(f"t/T={t:.3f} bottom coverage {cov.mean():.3f}  max gap {gap:.1f} dr  p near bottom "
                  f"{p[low].mean() if low.any() else float('nan'):8.0f} Pa  y {x[:, 1].min() / dr:.2f}..{x[:, 1].max() / dr:.1f} dr"
                  f"  u_max {np.linalg.norm(f['u'], axis=1).max():.2f} m/s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
