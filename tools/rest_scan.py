"""Spurious current of the tank at rest over time (docs/walls.md, docs/validation.md; issue 2 asks < 0.5 % √(gH)).

    python tools/rest_scan.py [KEY=VALUE ...]      e.g.  python tools/rest_scan.py numerics.shifting=false
Hydrostatic case, N = 20, 1 s by default (override numerics.N, run.t_end); prints at 0.05 … 1 s the max interior
(fs = 0) speed with its position, the interior rms and the max over all particles, in √(gH). CPU.
"""
import sys

import numpy as np

from _diag import setup


def main(argv):
    case, m, st, sol = setup("hydrostatic_tank", {"numerics.N": 20, "run.t_end": 1.0}, argv)
    c = np.sqrt(case.properties.g * case.fluid.fill_height)
    dr = case.dr
    marks = [t for t in (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0) if t <= case.run_end_time]
    while marks:
        sol.step(st)
        t = float(st.t.numpy()[0])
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


if __name__ == "__main__":
    main(sys.argv[1:])
