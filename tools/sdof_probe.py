"""The tank on a spring's coupling slope F_1 (docs/sdof.md) and the cost of its second stage pass: 20 steps of the
shipped slowd_release case and of the same tank at rest (free_decay) at N = 12 and 25 on the CPU.

    python tools/sdof_probe.py
"""
import time

from warpsph.config import load_case
from warpsph.model import build_model
from warpsph.solver import SolverDeltaLES
from warpsph.state import State


def main():
    for N in (12, 25):
        for name in ("slowd_release", "free_decay"):
            case = load_case(name, overrides={"numerics.N": N, "run.t_end": 1.0})
            m = build_model(case, "cpu")
            st = State(m)
            sol = SolverDeltaLES(m, t_end=1.0)
            sol.step(st)  # compiles the kernels
            t0 = time.time()
            for _ in range(20):
                sol.step(st)
            ms = 1e3 * (time.time() - t0) / 20
            extra = ""
            if sol.sdof:
                extra = f"  F_1 = {sol.slope.numpy()[0, 0]:.4g} kg/m, M = {float(m.sdof.M):.4f} kg/m"
            print(f"N = {N:3d} {name:14s} {ms:6.1f} ms/step{extra}")


if __name__ == "__main__":
    main()
