"""Trace one fluid particle of the heave case (docs/walls.md, the penetration mechanism).

    python tools/trace_particle.py N [--first-out | --id I] T0 T1 [KEY=VALUE ...]
--first-out: run until the first particle is more than Δr/2 past a wall line (or T1) and print its neighbours;
--id I: print every 5 steps between t/T = T0 and T1 the particle's position (in Δr), velocity, pressure,
free-surface flag, λ, normal, shifting velocity δu and acceleration. CPU.
"""
import sys

import numpy as np

from _diag import setup


def main(argv):
    N, mode = int(argv[0]), argv[1]
    pid = int(argv[2]) if mode == "--id" else -1
    rest = argv[3:] if mode == "--id" else argv[2:]
    t0, t1 = float(rest[0]), float(rest[1])
    case, m, st, sol = setup("heave_tank", {"numerics.N": N, "run.periods": t1 + 0.01}, rest[2:], t_end=False)
    T, nf, dr, L, D = case.motion.period, m.n_fluid, case.dr, case.tank.L, case.tank.D
    k = 0
    while True:
        sol.step(st)
        k += 1
        t = float(st.t.numpy()[0]) / T
        if mode == "--first-out":
            x = st.in_model_order(st.x.numpy(), nf)  # particle (model) indices, whatever the slot order
            pen = np.stack([-x[:, 0], x[:, 0] - L, -x[:, 1], x[:, 1] - D], 1).max(1) / dr
            i = int(np.argmax(pen))
            if pen[i] > 0.5 or t > t1:
                f = sol.fields(st)
                print(f"t/T {t:.4f}: particle {i} at {pen[i]:.3f} dr past a wall, x {f['x'][i]} u {f['u'][i]}")
                xa = sol.xs.numpy()
                xa[:nf] = f["x"]
                p = sol.p.numpy()
                p[:nf] = f["p"]
                d = np.linalg.norm(xa - xa[i], axis=1)
                for j in np.argsort(d)[:20]:
                    print(f"  {'F' if j < nf else 'B'} {j:6d} d/dr={d[j] / dr:5.2f} "
                          f"dx/dr=({(xa[j, 0] - xa[i, 0]) / dr:5.2f},{(xa[j, 1] - xa[i, 1]) / dr:5.2f}) p={p[j]:9.1f}")
                return
        elif t >= t0 and k % 5 == 0:
            f = sol.fields(st)
            i = pid
            print(f"t/T={t:.4f} x/dr=({f['x'][i, 0] / dr:6.3f},{f['x'][i, 1] / dr:6.2f}) "
                  f"u=({f['u'][i, 0]:6.3f},{f['u'][i, 1]:5.2f}) p={f['p'][i]:7.0f} fs={f['fs'][i]} lam={f['lam'][i]:.2f} "
                  f"n=({f['normal'][i, 0]:5.2f},{f['normal'][i, 1]:5.2f}) ds=({f['ds'][i, 0]:6.3f},{f['ds'][i, 1]:6.3f}) "
                  f"a=({f['dudt'][i, 0]:8.0f},{f['dudt'][i, 1]:8.0f})", flush=True)
            if t > t1:
                return


if __name__ == "__main__":
    main(sys.argv[1:])
