"""Spurious current of the tank at rest over time (docs/continuity.md, docs/validation.md; the bound is 0.5 % √(gH)).

    python tools/rest_scan.py [KEY=VALUE ...]      e.g.  python tools/rest_scan.py numerics.shifting=false
Hydrostatic case, N = 20, 1 s by default (override numerics.N, run.t_end); prints at 0.05 … 1 s the max interior
(fs = 0) speed with its position, the interior rms and the max over all particles, in √(gH); at the end the
interior maximum over the whole run (sampled every 100 steps, as tests/test_physics.py::test_hydrostatic_rest does)
and the ratio of its mean over the second half of the run to the first (growth). CPU.
"""
import sys

import numpy as np

from _diag import setup


def main(argv):
    case, m, st, sol = setup("hydrostatic_tank", {"numerics.N": 20, "run.t_end": 1.0}, argv)
    c = np.sqrt(case.properties.g * case.fluid.fill_height)
    dr = case.dr
    marks = [t for t in (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0) if t <= case.run_end_time]
    samples = []  # (t, interior max) every 100 steps
    steps = 0
    while marks:
        sol.step(st)
        steps += 1
        t = float(st.t.numpy()[0])
        if steps % 100 == 0:
            f = sol.fields(st)
            samples.append((t, float(np.linalg.norm(f["u"], axis=1)[f["fs"] == 0].max())))
        if t >= marks[0] * (1 - 1e-9):
            marks.pop(0)
            f = sol.fields(st)
            sp = np.linalg.norm(f["u"], axis=1)
            x = f["x"]
            inn = f["fs"] == 0
            i = int(np.argmax(np.where(inn, sp, 0.0)))
            j = int(np.argmax(sp))
            print(f"t={t:.2f} s  interior max {sp[i] / c:.4f} at ({x[i, 0] / dr:.1f}, {x[i, 1] / dr:.1f}) dr  "
                  f"rms {np.sqrt((sp[inn] ** 2).mean()) / c:.4f}  all max {sp[j] / c:.4f} (fs = {f['fs'][j]})",
                  flush=True)
    a = np.array(samples)
    half = a[:, 0] <= 0.5 * case.run_end_time
    k = int(np.argmax(a[:, 1]))
    print(f"interior max over the run (every 100 steps) {a[k, 1] / c:.4f} at t={a[k, 0]:.2f} s; mean second half / "
          f"first half {a[~half, 1].mean() / a[half, 1].mean():.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
