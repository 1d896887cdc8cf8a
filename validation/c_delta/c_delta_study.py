"""The C_δ question (spec §2.4, docs/c_delta.md): run hydrostatic rest and the heave case with C_δ = 6 (as printed) and
C_δ = 6·C_S = 1.08 (the reading (6 C_S l)² ‖D‖), report stability, the active Δt bound and the dissipation.

    python validation/c_delta/c_delta_study.py --N 50 --periods 2 [--device cuda:0] [--out DIR] [--variants ...]
Prints a Markdown table and writes DIR/c_delta_study.json.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

from warpsph.config import load_case  # noqa: E402
from warpsph.io_hdf5 import open_run  # noqa: E402
from warpsph.kernels.time_step import BOUND_NAMES, N_BOUND_COUNTED  # noqa: E402
from warpsph.simulation import Simulation, SimulationError  # noqa: E402


def run_variant(name, case_name, overrides, out_dir, device, wall_limit):
    case = load_case(case_name, overrides=overrides)  # the shipped case of that name
    out = os.path.join(out_dir, f"{name}.h5")
    sim = Simulation(case, out=out, device=device, quiet=True, wall_limit=wall_limit)
    t0 = time.time()
    err = ""
    try:
        res = sim.run()
        status = res["status"]
    except SimulationError as e:
        status, err = "failed", str(e)
    wall = time.time() - t0
    with open_run(out) as f:
        s = {k: f["series"][k][()] for k in ("t", "E_diss", "E_V", "E_Vturb", "E_N", "E_delta", "E_shift", "E_B",
                                             "eps", "dt_bound", "pen_max", "u_max", "p_max", "step")}
    T = case.motion.period or 1.0
    dE = case.dE
    n = len(s["t"])
    b = s["dt_bound"].astype(int)
    frac = {k: float(np.mean(b == i)) if n else 0.0 for i, k in enumerate(BOUND_NAMES[:N_BOUND_COUNTED])}
    last = {k: float(v[-1]) / dE if n else float("nan") for k, v in s.items()
            if k in ("E_diss", "E_V", "E_Vturb", "E_N", "E_delta", "E_shift", "E_B")}
    return dict(variant=name, case=case_name, overrides=overrides, status=status, error=err,
                t_over_T=float(s["t"][-1]) / T if n else 0.0, steps=int(s["step"][-1]) if n else 0, wall_s=wall,
                dt_bound_fraction=frac, E_over_dE=last, eps_max_over_dE=float(np.abs(s["eps"]).max() / dE) if n else 0,
                pen_max=float(s["pen_max"].max()) if n else 0, u_max=float(s["u_max"].max()) if n else 0,
                p_max=float(s["p_max"].max()) if n else 0)


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--N", type=int, default=50)
    p.add_argument("--periods", type=float, default=2.0)
    p.add_argument("--rest-time", type=float, default=0.5, help="seconds of hydrostatic rest")
    p.add_argument("--device", default="auto")
    p.add_argument("--out", default=os.environ.get("OUT", "."))
    p.add_argument("--wall-limit", type=float, default=240.0, help="wall seconds per variant")
    p.add_argument("--variants", nargs="*", default=["rest-6", "rest-1.08", "heave-6", "heave-1.08"])
    a = p.parse_args(argv)
    table = {
        "rest-6": ("hydrostatic_tank", {"numerics.C_delta": 6.0, "run.t_end": a.rest_time}),
        "rest-1.08": ("hydrostatic_tank", {"numerics.C_delta": 1.08, "run.t_end": a.rest_time}),
        "heave-6": ("heave_tank", {"numerics.C_delta": 6.0, "run.periods": a.periods}),
        "heave-1.08": ("heave_tank", {"numerics.C_delta": 1.08, "run.periods": a.periods}),
        "heave-1.08-noslip": ("heave_tank", {"numerics.C_delta": 1.08, "run.periods": a.periods,
                                             "numerics.wall": "no-slip"}),
        "heave-1.08-notension": ("heave_tank", {"numerics.C_delta": 1.08, "run.periods": a.periods,
                                                "numerics.wall_tension": False}),
        "heave-1.08-notension-cfl075": ("heave_tank", {"numerics.C_delta": 1.08, "run.periods": a.periods,
                                                       "numerics.wall_tension": False, "numerics.cfl_c": 0.75}),
        "heave-1.08-cfl075": ("heave_tank", {"numerics.C_delta": 1.08, "run.periods": a.periods,
                                             "numerics.cfl_c": 0.75}),
        "heave-6-noslip": ("heave_tank", {"numerics.C_delta": 6.0, "run.periods": a.periods,
                                          "numerics.wall": "no-slip"}),
    }
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for v in a.variants:
        if v in table:
            cname, ov = table[v]
        else:  # generic variant "heave:numerics.shifting=false,numerics.wall=no-slip" (values parsed as TOML)
            from warpsph.config import parse_override

            kind, _, spec = v.partition(":")
            cname = "heave_tank" if kind == "heave" else "hydrostatic_tank"
            ov = {"run.periods": a.periods} if kind == "heave" else {"run.t_end": a.rest_time}
            ov.update(dict(parse_override(x) for x in spec.split(",") if x))
        ov = dict(ov, **{"numerics.N": a.N})
        r = run_variant(v, cname, ov, a.out, a.device, a.wall_limit)
        rows.append(r)
        print(json.dumps(r), flush=True)
    print("\n| variant | status | reached t/T (rest: s) | steps | wall s | Δt bound c/v/a/δ | E_diss/ΔE | E_Vturb | E_N "
          "(δ, shift, B) | max|ε|/ΔE | max pen/Δr | max |u| |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        f = r["dt_bound_fraction"]
        e = r["E_over_dE"]
        print(f"| {r['variant']} | {r['status']} | {r['t_over_T']:.3f} | {r['steps']} | {r['wall_s']:.0f} | "
              f"{f['c']:.2f}/{f['v']:.2f}/{f['a']:.2f}/{f['delta']:.2f} | {e.get('E_diss', 0):.3f} | "
              f"{e.get('E_Vturb', 0):.3f} | {e.get('E_N', 0):.3f} ({e.get('E_delta', 0):.3f}, {e.get('E_shift', 0):.3f},"
              f" {e.get('E_B', 0):.3f}) | {r['eps_max_over_dE']:.1e} | {r['pen_max']:.2f} | {r['u_max']:.2f} |")
    with open(os.path.join(a.out, "c_delta_study.json"), "w") as fh:
        json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
