"""Where the particle shifting creates volume, and where it does work (docs/continuity.md).

    python tools/shift_volume.py [KEY=VALUE ...]      e.g.  python tools/shift_volume.py numerics.N=12 run.periods=2
Heave case on the CPU (N = 12, 2 T by default). Every 20 steps, from the shifting velocity δu of the last RK stage:
the volume rate of the shifting at each fluid particle, V_i div δu_i with div δu_i = Σ_j (δu_j − δu_i)·∇_i W_ij V_j
(fluid and dummy neighbours, δu = 0 at dummies): the rate at which the particles' own motion δu changes the
area they cover. With numerics.ale_terms = "none" the densities do not follow it, so the positive part is fluid
volume created from nothing. And the pressure work of the shifting with the transport continuity, −V_i p_i div δu_i
(its part of P(δu); the rest is the potential-energy term g m δv). Printed per half period, summed by free-surface
class (fs = 0 interior, 1 free surface, 2 vicinity) and by λ band: the volume as a fraction of the fluid area L H
per period, the work in ΔP; and the work split by the sign of the particle's pressure (tension p < 0 or not).
"""
import sys

import numpy as np

from _diag import setup
from warpsph.model import wendland_grad_np


def main(argv):
    case, m, st, sol = setup("heave_tank", {"numerics.N": 12, "run.periods": 2.0}, argv)
    T = case.motion.period
    nf = m.n_fluid
    h = case.h
    area = case.tank.L * case.fluid.fill_height
    bands = [(0.0, 0.4), (0.4, 0.75), (0.75, 0.9), (0.9, 0.97), (0.97, 9.0)]
    acc_fs = np.zeros(3)
    acc_l = np.zeros(len(bands))
    work_fs = np.zeros(3)
    work_l = np.zeros(len(bands))
    work_p = np.zeros(2)  # p < 0, p >= 0
    nsamp = 0
    half = 0.5
    k = 0
    while True:
        sol.step(st)
        k += 1
        t = float(st.t.numpy()[0])
        if k % 20 == 0:
            x = sol.xs.numpy().astype(np.float64)  # last stage positions (fluid + dummies)
            ds = sol.ds.numpy().astype(np.float64)
            vol = sol.vol.numpy().astype(np.float64)
            fs = sol.fs.numpy()
            lam = sol.lam.numpy()
            xi = x[:nf]
            G = wendland_grad_np(xi[:, None, :] - x[None, :, :], h)
            div = np.einsum("ijk,ijk->i", ds[None, :, :] - ds[:nf, None, :], G * vol[None, :, None])
            rate = vol[:nf] * div
            p = sol.p.numpy()[:nf].astype(np.float64)
            work = -p * rate
            work_p += (work[p < 0].sum(), work[p >= 0].sum())
            for c in range(3):
                acc_fs[c] += rate[fs == c].sum()
                work_fs[c] += work[fs == c].sum()
            for b, (lo, hi) in enumerate(bands):
                band = (lam >= lo) & (lam < hi)
                acc_l[b] += rate[band].sum()
                work_l[b] += work[band].sum()
            nsamp += 1
        if t >= half * T * (1 - 1e-9) or t >= case.run_end_time * (1 - 1e-9):
            f = T / area / max(nsamp, 1)
            w = 1.0 / case.dP / max(nsamp, 1)
            print(f"t/T {t / T:.2f}  V div δu per period / (L H): by fs 0,1,2: "
                  + " ".join(f"{v * f:+.4f}" for v in acc_fs) + "  by λ " +
                  " ".join(f"[{lo:g},{hi:g}) {v * f:+.4f}" for (lo, hi), v in zip(bands, acc_l)))
            print(f"          −V p div δu / ΔP:           by fs 0,1,2: "
                  + " ".join(f"{v * w:+.3f}" for v in work_fs) + "  by λ " +
                  " ".join(f"[{lo:g},{hi:g}) {v * w:+.3f}" for (lo, hi), v in zip(bands, work_l))
                  + f"  by p: < 0 {work_p[0] * w:+.3f}, >= 0 {work_p[1] * w:+.3f}")
            for a in (acc_fs, acc_l, work_fs, work_l, work_p):
                a[:] = 0
            nsamp = 0
            half += 0.5
            if t >= case.run_end_time * (1 - 1e-9):
                break


if __name__ == "__main__":
    main(sys.argv[1:])
