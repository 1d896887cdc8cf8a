"""The shifting against the current at rest, by region (docs/continuity.md).

    python tools/rest_layers.py [KEY=VALUE ...]      e.g.  python tools/rest_layers.py numerics.shifting_cap=0.5
Hydrostatic case, N = 20, to 0.3 s, CPU. At 0.0005, 0.05, 0.1, 0.2, 0.3 s, for the first two fluid layers above the
bottom, the first column at each side wall and the interior: the mean component into the nearest wall of the raw
shifting velocity δu* (before the projection and the cap), of δu and of u, and the mean |u|, cap (β max_j |u_ij|)
and |δu*|, in % of √(gH).
"""
import sys

import numpy as np

from _diag import setup


def main(argv):
    case, m, st, sol = setup("hydrostatic_tank", {"numerics.N": 20, "run.t_end": 0.3}, argv)
    dr, L, nf = case.dr, case.tank.L, m.n_fluid
    c = np.sqrt(case.properties.g * case.fluid.fill_height)
    pct = lambda v: v / c * 100.0  # noqa: E731

    def report(tag):
        x, u = st.x.numpy()[:nf].copy(), st.u.numpy()[:nf].copy()
        ds = sol.ds.numpy()[:nf].copy()
        raw = -sol.prm.shift_coef * sol.shift_sum.numpy()[:nf].copy()  # δu* of (37) before projection and cap
        cap = case.numerics.shifting_cap * sol.uij_max.numpy()[:nf].copy()
        fs = sol.fs.numpy()[:nf].copy()
        lines = [tag]
        # (name, particles, the wall-normal component, its sign: + = into the nearest wall)
        regions = (("bottom L1", x[:, 1] < dr, 1, -1), ("bottom L2", (x[:, 1] > dr) & (x[:, 1] < 2 * dr), 1, -1),
                   ("left L1", (x[:, 0] < dr) & (fs == 0), 0, -1), ("right L1", (x[:, 0] > L - dr) & (fs == 0), 0, 1),
                   ("interior", (x[:, 0] > 5 * dr) & (x[:, 0] < L - 5 * dr) & (x[:, 1] > 4 * dr) & (fs == 0), 1, -1))
        for name, sel, k, sgn in regions:
            lines.append(f"{name}: n={sel.sum()} δu*·n_wall {pct(sgn * raw[sel, k].mean()):+.4f}% "
                         f"δu·n {pct(sgn * ds[sel, k].mean()):+.4f}% u·n {pct(sgn * u[sel, k].mean()):+.4f}% "
                         f"|u| {pct(np.linalg.norm(u[sel], axis=1).mean()):.4f}% cap {pct(cap[sel].mean()):.4f}% "
                         f"|δu*| {pct(np.linalg.norm(raw[sel], axis=1).mean()):.3f}%")
        print("\n   ".join(lines), flush=True)

    marks = [0.0005, 0.05, 0.1, 0.2, 0.3]
    while marks:
        sol.step(st)
        t = float(st.t.numpy()[0])
        if t >= marks[0]:
            marks.pop(0)
            report(f"t={t:.4f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
