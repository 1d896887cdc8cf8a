"""Long heave runs for docs/validation.md: run the paper's case at a given N, then analyse it.

    python validation/heave/heave_validation.py --N 100 --periods 8 [--set numerics.wall_tolerance=4] [--out DIR] [--resume]
Prints the analysis (first impact, E_diss split at --t-split, regression rate, closure, Δt bounds) and writes
DIR/heave_N<N>.h5 and DIR/heave_N<N>_analysis.json. Snapshots are kept sparse so the file stays small.
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

from warpsph.analysis import analyze_file, format_report  # noqa: E402
from warpsph.config import load_case, parse_overrides  # noqa: E402
from warpsph.simulation import Simulation, SimulationError  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--N", type=int, default=100)
    p.add_argument("--periods", type=float, default=8.0)
    p.add_argument("--case", default="heave_tank")
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--device", default="auto")
    p.add_argument("--out", default=os.environ.get("OUT", "."))
    p.add_argument("--t-split", default=None)
    p.add_argument("--wall-limit", type=float, default=None)
    p.add_argument("--resume", action="store_true", help="continue DIR/heave_N<N>.h5 from its checkpoint")
    a = p.parse_args(argv)
    ov = {"numerics.N": a.N, "run.periods": a.periods, "output.snapshot_every": 1.0, "output.fields": ["x", "muT_mu"],
          "output.series_every": max(1, a.N // 25)}
    try:  # bad input (a case key, an unwritable folder, a corrupt file to resume) ends in one line
        ov.update(parse_overrides(a.set))
        case = load_case(a.case, overrides=ov)  # a path, or the name of a shipped case
        os.makedirs(a.out, exist_ok=True)
        run_and_report(a, case)
    except (ValueError, OSError) as exc:  # CaseError, RunFileError and AnalysisError are ValueErrors
        raise SystemExit(f"heave_validation.py: {exc}") from None


def run_and_report(a, case):
    """Run (or resume) the case into a.out and print its analysis, also written as JSON beside the run file."""
    tag = "_".join([f"heave_N{a.N}"] + [s.split("=")[0].split(".")[-1] for s in a.set])
    out = os.path.join(a.out, tag + ".h5")
    t0 = time.time()
    status = "?"
    try:
        res = Simulation(case, out=out, device=a.device, quiet=True, wall_limit=a.wall_limit,
                         resume=a.resume).run()
        status = res["status"]
    except SimulationError as e:
        status = f"failed: {e}"
    wall = time.time() - t0
    an = analyze_file(out, t_split=a.t_split or f"{min(a.periods, 8.0)}T")
    an["run_status"] = status
    an["wall_s"] = wall
    print(f"# {tag}: {status}; wall {wall:.0f} s")
    print(format_report(an))
    with open(os.path.join(a.out, tag + "_analysis.json"), "w") as fh:
        json.dump(an, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
