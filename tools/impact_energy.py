"""Where the energy of an impact goes: kinetic, compressible and dissipated energy across a time window (docs/les_sph.md).

    python tools/impact_energy.py RUN.h5 [RUN2.h5 ...] [--from 0.44] [--to 0.5] [--every 0.005]
Prints, every `--every` periods in [from, to]: Ê_K, E_C, E_diss from the energies (28), the same with
[E_C − E_C(t0)] disregarded (the paper, below its eq. 28: "generally negligible ... can be disregarded in the
evaluation of the dissipated energy"), E_diss from the powers (42) and the closure residual ε, all in ΔE; then the
lowest value of the E_C-less reading in the window and when. A flat impact that stores the slab's kinetic energy
as compression shows as a sudden drop of the E_C-less reading; it stays a drop only if the compression energy is
then dissipated, not returned to the flow (an elastic rebound). Two more columns tell a rebound from a loss: the
tank-frame vertical velocity of the centre of mass v̂_G = Mv̂_G/M (m/s) and the work of the inertial force since
`--from`, −∫M a_tank v̂_G dt (ΔE: positive while the fluid falls towards the roof with the tank decelerating, negative
when a rebounding slab climbs back against it); the summary gives the restitution of the centre of mass,
e = −(most negative v̂_G after the fastest approach)/(fastest approach), and the work the recoiling fluid gives back
to the inertial force (energy of the slab that the impact did not take: it is not in E_diss).
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from warpsph.analysis import impact_recoil  # noqa: E402
from warpsph.io_hdf5 import open_run  # noqa: E402


def scan(path, t0, t1, every):
    with open_run(path) as h:
        s, a = h["series"], h.attrs
        T, dE = a["T"], a["dE"]
        t = s["t"][()] / T
        ek, ec = s["E_K"][()] / dE, s["E_C"][()] / dE
        e28, e42, eps = s["E_diss_28"][()] / dE, s["E_diss"][()] / dE, s["eps"][()] / dE
        e28m = e28 - (ec - ec[0])
        mv = s["Mv_G"][()]
        vg = mv / a["mass"]
        # the work of the inertial force on the fluid, ∫P_NF dt: the term (28) subtracts from Δ(Ê_M + E_C), so it is
        # that difference minus E_diss (28) — the device's RK4-weighted integral, not a quadrature of the stored rows
        em = ek + s["E_P"][()] / dE + ec
        w_in = (em - em[0]) - e28
        w_in -= w_in[min(np.searchsorted(t, t0), len(t) - 1)]
        print(f"{path}: {a['status']}, scheme {a.get('scheme', '?')}, N = {a['N']}")
        print("| t/T | Ê_K | E_C | E_diss (28) | (28) without E_C | E_diss (42) | ε | v̂_G m/s | inertial work |")
        print("|---|---|---|---|---|---|---|---|---|")
        for tt in np.arange(t0, t1 + 1e-9, every):
            j = min(np.searchsorted(t, tt), len(t) - 1)
            print(f"| {t[j]:.3f} | {ek[j]:.3f} | {ec[j]:.3f} | {e28[j]:+.3f} | {e28m[j]:+.3f} | {e42[j]:+.3f} | "
                  f"{eps[j]:+.3f} | {vg[j]:+.2f} | {w_in[j]:+.3f} |")
        m = (t >= t0) & (t <= t1)
        if m.any():
            k = np.argmin(e28m[m])
            print(f"lowest (28) without E_C in [{t0:g}, {t1:g}] T: {e28m[m][k]:+.3f} ΔE at t/T = {t[m][k]:.4f}; "
                  f"at {t1:g} T: {e28m[m][-1]:+.3f} ΔE")
            r = impact_recoil(t[m], mv[m], a["mass"])
            if np.isfinite(r["e"]):
                i = np.searchsorted(t[m], r["t_approach"])
                print(f"centre of mass: approach {r['approach']:+.2f} m/s at {r['t_approach']:.4f} T, recoil "
                      f"{r['recoil']:+.2f} m/s at {r['t_recoil']:.4f} T: restitution e = {r['e']:.2f}; the recoiling "
                      f"fluid gives {w_in[m][i:].max() - w_in[m][-1]:.3f} ΔE back to the inertial force by {t1:g} T")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--from", dest="t0", type=float, default=0.44)
    ap.add_argument("--to", dest="t1", type=float, default=0.5)
    ap.add_argument("--every", type=float, default=0.005)
    a = ap.parse_args(argv)
    for r in a.runs:
        scan(r, a.t0, a.t1, a.every)


if __name__ == "__main__":
    main()
