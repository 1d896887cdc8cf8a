"""Where the shifting's continuity power, or another power of the budget, goes in and out, by place and window (CPU).

    python tools/shift_where.py [N] [PERIODS] [--power COLUMN] [KEY=VALUE ...]   default N = 16, 1 T, the heave case
Every step, a per-particle power of the step's last RK stage times the step: by default the continuity part of
P(δu) (the column `P_shift_rho` of kernels/budget.py), with --power any power column there (P_Vturb: where the
eddy viscosity dissipates; P_delta, P_V, P_B, P_shift). Summed over windows of t/T (0–0.45 the rise and the
tension phase, 0.45–0.56 the flight, 0.56–0.66 the first impacts, 0.66–1, then one window per further period) and
over classes: the free-surface flag (fs = 0 interior, 1 free surface, 2 vicinity), |Γ_i| h (a full support below
0.02, truncated above 0.05), the distance to the nearest wall line (2Δr), the sign of p_i, the unflagged full
supports under tension, and the particles whose kernel fill Σ_j W_ij V_j is below 0.8 (spray and thin jets). In
ΔE; the last row is each class's share of the particle-time in %. The last stage stands for the step, so the
total is the series' work (E_shift_rho for the default) to a few 1e-3 ΔE, enough to say where it comes from.
"""
import sys

import numpy as np

from _diag import setup

from warpsph.kernels import budget

WINDOWS = (0.0, 0.45, 0.56, 0.66, 1.0)
CLASSES = ("all", "fs=0", "fs=1", "fs=2", "|G|h<.02", ".02-.05", ">.05", "wall<2dr", "p<0", "p>=0", "bulk p<0",
           "fill<.8")


def class_masks(f, h, dr, L, D):
    """Boolean masks of CLASSES over the fluid particles of the fields `f`."""
    g = np.linalg.norm(f["gamma"], axis=1) * h
    x = f["x"]
    gap = np.minimum.reduce([x[:, 0], L - x[:, 0], x[:, 1], D - x[:, 1]])
    fs, p = f["fs"], f["p"]
    return (np.ones_like(g, bool), fs == 0, fs == 1, fs == 2, g < 0.02, (g >= 0.02) & (g < 0.05), g >= 0.05,
            gap < 2 * dr, p < 0, p >= 0, (fs == 0) & (p < 0) & (g < 0.05), f["fill"] < 0.8)


def power_column(argv):
    """(column index, name, the other arguments) of `--power NAME` in argv (default P_shift_rho)."""
    name = "P_shift_rho"
    if "--power" in argv:
        k = argv.index("--power")
        if k + 1 >= len(argv) or not argv[k + 1].startswith("P_") or argv[k + 1] not in budget.SUM_COLUMNS:
            powers = ", ".join(c for c in budget.SUM_COLUMNS if c.startswith("P_"))
            raise SystemExit(f"shift_where.py: --power needs one of {powers}")
        name, argv = argv[k + 1], argv[:k] + argv[k + 2:]
    return budget.SUM_COLUMNS.index(name), name, argv


def main(argv):
    col, name, argv = power_column(argv)
    nums = [a for a in argv if "=" not in a]
    N = int(nums[0]) if nums else 16
    P = float(nums[1]) if len(nums) > 1 else 1.0
    case, m, st, sol = setup("heave_tank", {"numerics.N": N, "run.periods": P}, [a for a in argv if "=" in a])
    T, dE, h = case.motion.period, case.dE, float(m.params.h)
    edges = list(WINDOWS) + [float(k) for k in range(2, int(np.ceil(P)) + 1)]
    acc = np.zeros((len(edges) - 1, len(CLASSES)))
    share = np.zeros(len(CLASSES))  # particle-time of each class, to read a class's work against its size
    t = 0.0
    while t < case.run_end_time * (1 - 1e-12):
        sol.step(st)
        t1 = float(st.t.numpy()[0])
        f = sol.fields(st)
        power = f["sums"][:, col] * (t1 - t)
        k = min(max(int(np.searchsorted(edges, t1 / T)) - 1, 0), len(edges) - 2)
        masks = class_masks(f, h, case.dr, case.tank.L, case.tank.D)
        acc[k] += [power[mk].sum() for mk in masks]
        share += [(t1 - t) * mk.mean() for mk in masks]
        t = t1
    print(f"N = {N}, {m.n_fluid} fluid particles, {' '.join(a for a in argv if '=' in a) or 'defaults'}; "
          f"work of {name} in ΔE")
    print("window t/T " + " ".join(f"{c:>9s}" for c in CLASSES))
    for k in range(len(edges) - 1):
        print(f"{edges[k]:4.2f}-{edges[k + 1]:4.2f}  " + " ".join(f"{v / dE:+9.4f}" for v in acc[k]))
    print("total      " + " ".join(f"{v / dE:+9.4f}" for v in acc.sum(0)))
    print("time %     " + " ".join(f"{100 * v / t:9.1f}" for v in share))


if __name__ == "__main__":
    main(sys.argv[1:])
