"""Command line: ``warpsph run | analyze | ballistic | replay | plot | study | export``."""
from __future__ import annotations

import argparse
import json
import os
import sys

__all__ = ["main"]


def _load(args):
    from warpsph.config import load_case, parse_overrides

    ov = parse_overrides(args.set or [])
    if getattr(args, "N", None) is not None:
        ov["numerics.N"] = args.N
    if getattr(args, "periods", None) is not None:
        ov["run.periods"] = args.periods
        ov["run.t_end"] = None
    if getattr(args, "t_end", None) is not None:
        ov["run.t_end"] = args.t_end
        ov["run.periods"] = None
    if getattr(args, "device", None) is not None:
        ov["run.device"] = args.device
    return load_case(args.case, overrides=ov)


def cmd_run(args):
    if args.resume:
        from warpsph.io_hdf5 import open_run
        from warpsph.config import case_from_dict

        out = args.resume
        with open_run(out) as f:
            cdict = json.loads(f["case_json"][()])
        from warpsph.config import parse_overrides

        ov = parse_overrides(args.set or [])
        if args.periods is not None:
            ov["run.periods"], ov["run.t_end"] = args.periods, None
        if args.t_end is not None:
            ov["run.t_end"], ov["run.periods"] = args.t_end, None
        case = case_from_dict(cdict, overrides=ov)
    else:
        if not args.case:
            raise SystemExit("warpsph run: give a CASE file (or --resume RUN.h5)")
        case = _load(args)
        out = args.out or f"{case.name}_N{case.numerics.N}.h5"
        if os.path.exists(out) and not args.overwrite:
            raise SystemExit(f"warpsph run: output {out!r} exists; use --overwrite, another --out, or --resume {out}")
    rr = None
    if args.rerun is not False:
        from warpsph.replay import RerunLogger

        rr = RerunLogger(path=args.rerun if isinstance(args.rerun, str) else None, field=args.rerun_field)
    from warpsph.simulation import Simulation

    sim = Simulation(case, out=out, device=args.device or "auto", resume=bool(args.resume), quiet=args.quiet,
                     capture=None if args.capture is None else args.capture == "on", rerun=rr,
                     max_steps=args.max_steps, pipeline=None if args.pipeline is None else args.pipeline == "on")
    if not args.quiet:
        m = sim.model
        print(f"warpsph: case {case.name!r}, N = {case.numerics.N}, {m.n_fluid} fluid + {m.n_boundary} wall particles,"
              f" scheme {case.numerics.scheme}, device {sim.device}, t_end = {sim.t_end:.6g} s -> {out}",
              file=sys.stderr)
    from warpsph.simulation import SimulationError

    try:
        res = sim.run()
    except SimulationError as e:
        print(f"warpsph: run failed: {e}\nwarpsph: every sample up to the failure is in {os.path.abspath(out)}"
              f" (status 'failed'); the last checkpoint, if any, is {out}.ckpt.npz", file=sys.stderr)
        return 1
    if not args.json:
        c0, rho0 = case.properties.c0, case.properties.rho0
        ulim, plim = c0 / 10.0, rho0 * c0 * c0 / 100.0
        ok = res["wc_u_max"] <= ulim and res["wc_p_max"] <= plim
        print(f"warpsph: weak compressibility (eq. 4): max tank-frame speed {res['wc_u_max']:.3g} m/s (limit {ulim:.3g}),"
              f" max |p| {res['wc_p_max']:.4g} Pa (limit {plim:.4g}): {'within' if ok else 'EXCEEDED'}")
    print(json.dumps(res) if args.json else f"warpsph: {res['status']} ({res['steps']} steps, {res['wall_s']:.1f} s); "
          f"output in {os.path.abspath(out)}")
    return 0 if res["status"] in ("complete", "interrupted") else 1


def cmd_analyze(args):
    from warpsph.analysis import analyze_file, format_report

    res = analyze_file(args.run, t_split=args.t_split, t_start=args.t_start or 0.0)
    print(json.dumps(res, indent=1) if args.json else format_report(res))
    return 0


def cmd_ballistic(args):
    from warpsph.ballistic import ballistic_closed_form, ballistic_simulate, report

    case = _load(args)
    m = case.motion
    if m.kind != "harmonic":
        raise SystemExit(f"warpsph ballistic: motion.kind = {m.kind!r}: the 1D model needs a harmonic heave")
    T = m.period
    t_end = args.t_end if args.t_end is not None else (args.periods or 4.0) * T
    H, D, L, rho0 = case.fluid.fill_height, case.tank.D, case.tank.L, case.properties.rho0
    if args.gravity:
        res = ballistic_simulate(m.A, m.omega, D, H, L=L, rho0=rho0, g=case.properties.g, t_end=t_end)
    else:
        res = ballistic_closed_form(m.A, m.omega, D, H, L=L, rho0=rho0, t_end=t_end)
    print(report(res, as_json=args.json))
    return 0


def cmd_cases(args):
    from warpsph.config import list_cases

    cases = list_cases()
    w = max(map(len, cases), default=0)
    for name, desc in cases.items():
        print(f"{name:<{w}}  {desc}")
    return 0


class _HelpFormatter(argparse.HelpFormatter):
    """Every option's help ends with its default, where it has one (None and off switches have none to show)."""

    def _get_help_string(self, action):
        h = action.help or ""
        if "%(default)" in h or "default" in h or action.default in (None, False, argparse.SUPPRESS) or \
                action.nargs == 0 or not (action.option_strings or action.nargs in ("?", "*")):
            return h
        return h + " (default: %(default)s)"


def _formatter_everywhere(parser):
    """Give every parser and sub-parser (also those registered by cli_*.py) the same help formatter."""
    parser.formatter_class = _HelpFormatter
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for q in a.choices.values():
                _formatter_everywhere(q)


def build_parser():
    from warpsph import __version__

    p = argparse.ArgumentParser(prog="warpsph", description="δ-LES-SPH for violent sloshing (Marrone et al. 2021)")
    p.add_argument("--version", action="version", version=f"warpsph {__version__} (distribution warpsph-slosh)")
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND")

    def case_args(q, case_required=True, length="the case's run.periods / run.t_end"):
        q.add_argument("case", nargs=None if case_required else "?",
                       help="case TOML file or shipped case name (warpsph cases lists them)")
        q.add_argument("--N", type=int, help="particles across the fill height (default: the case's numerics.N)")
        q.add_argument("--periods", type=float, help=f"length in forcing periods (default: {length})")
        q.add_argument("--t-end", type=float, dest="t_end", help=f"length in seconds, instead of --periods (default: {length})")
        q.add_argument("--set", action="append", metavar="KEY=VALUE", help="override any case key, e.g. numerics.wall=no-slip")

    r = sub.add_parser("run", help="run a case")
    case_args(r, case_required=False)
    r.add_argument("--device", help="cpu | cuda | cuda:K (default: the GPU when there is one)")
    r.add_argument("--out", help="output HDF5 file (default CASE_N<N>.h5)")
    r.add_argument("--overwrite", action="store_true", help="replace the output file if it exists")
    r.add_argument("--resume", metavar="RUN.h5", help="continue a run from its last checkpoint")
    r.add_argument("--quiet", action="store_true", help="no progress bar (batch jobs)")
    r.add_argument("--json", action="store_true", help="print the run summary as JSON")
    r.add_argument("--capture", choices=["on", "off"], help="graph capture of the step (default: on for CUDA)")
    r.add_argument("--pipeline", choices=["on", "off"],
                   help="write one batch's output while the next batch runs (default: as --capture)")
    r.add_argument("--max-steps", type=int, help="stop (with a checkpoint) after this many steps")
    r.add_argument("--rerun", nargs="?", const=True, default=False, metavar="FILE.rrd",
                   help="log to rerun: a viewer (no FILE) or a recording file")
    r.add_argument("--rerun-field", default="muT_mu", help="particle field shown first in rerun (every field is recorded)")
    r.set_defaults(func=cmd_run)

    a = sub.add_parser("analyze", help="dissipation rate, impacts, energy split of a run")
    a.add_argument("run", metavar="RUN.h5", help="run file (also one left by a killed run)")
    a.add_argument("--json", action="store_true", help="print the results as JSON")
    a.add_argument("--t-split", help="time of the E_diss split (seconds, or e.g. 8T)")
    a.add_argument("--t-start", help="start of the regression window (seconds, or e.g. 1T)")
    a.set_defaults(func=cmd_analyze)

    b = sub.add_parser("ballistic", help="the 1D inelastic model for a case")
    case_args(b, length="4 periods")
    b.add_argument("--gravity", action="store_true", help="keep gravity (event-driven integration)")
    b.add_argument("--json", action="store_true", help="print the results as JSON")
    b.set_defaults(func=cmd_ballistic)

    for extra in ("replay", "plot", "study", "export"):
        try:
            mod = __import__(f"warpsph.cli_{extra}", fromlist=["register"])
            mod.register(sub)
        except ImportError:
            pass
    c = sub.add_parser("cases", help="list the shipped cases (name and description)")
    c.set_defaults(func=cmd_cases)
    _formatter_everywhere(p)
    return p


def main(argv=None):
    from warpsph.config import CaseError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.cmd is None:  # `warpsph` alone: the help, with the usage's exit status
        parser.print_help(sys.stderr)
        return 2
    try:
        return args.func(args)
    except CaseError as e:
        print(f"warpsph: invalid case: {e}", file=sys.stderr)
        return 2
    except (FileNotFoundError, ValueError) as e:
        print(f"warpsph: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
