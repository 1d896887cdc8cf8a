"""Command line: ``warpsph run | analyze | ballistic | replay | plot | study | export``."""
from __future__ import annotations

import argparse
import importlib
import json
import os
import signal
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


# exit codes (README, docs/output.md)
EXIT_COMPLETE, EXIT_FAILED, EXIT_USAGE, EXIT_RESUMABLE, EXIT_SIGNAL = 0, 1, 2, 3, 130


class SignalHold:
    """Signals kept, never raised: SIGINT from the first line of main() until the command starts its work, and
    SIGTERM too while a run builds its model.

    A KeyboardInterrupt raised while a module is imported can come out as an ImportError: a C extension whose init
    imports another module (numpy's core imports datetime) turns the error it gets into one. Then a traceback
    reaches the user, or a library's ``except ImportError`` swallows the Ctrl-C and a run goes on to its end. Held,
    the signal is only noted; the command looks at ``signum`` once its imports (and, for ``run``, the model
    build and Warp's kernel loads) are done, and stops there."""

    def __init__(self, *signals):
        self.signum = None
        self._old = {s: signal.signal(s, self._note) for s in signals}

    def _note(self, signum, frame):
        if self.signum is None:
            self.signum = signum

    def release(self):
        """Give the signals back to the handlers they had (idempotent)."""
        for s, h in self._old.items():
            signal.signal(s, h)
        self._old = {}


class UsageError(ValueError):
    """A command line that cannot be run as given (exit 2)."""


def _check_run_args(args):
    if args.periods is not None and args.t_end is not None:
        raise UsageError("warpsph run: give --periods or --t-end, not both")
    if args.max_steps is not None and args.max_steps < 1:
        raise UsageError(f"warpsph run: --max-steps {args.max_steps}: must be >= 1")
    if args.resume:
        given = [o for o, v in (("CASE", args.case), ("--N", args.N), ("--out", args.out),
                                ("--overwrite", args.overwrite or None)) if v not in (None, False)]
        if given:
            raise UsageError(f"warpsph run --resume: {', '.join(given)} cannot be used with --resume (the case and "
                             "the output are the run file's; only --periods, --t-end and --set run.* may change)")
    elif not args.case:
        raise UsageError("warpsph run: give a CASE file (or --resume RUN.h5)")
    if isinstance(args.rerun, str):
        from warpsph.io_hdf5 import check_output_path

        try:
            check_output_path(args.rerun)
        except ValueError as e:
            raise UsageError(f"--rerun: {e}") from None


def _resume_case(args):
    from warpsph.config import case_from_dict, parse_overrides
    from warpsph.runfile import RunFileError, open_run

    ov = parse_overrides(args.set or [])
    if args.periods is not None:
        ov["run.periods"], ov["run.t_end"] = args.periods, None
    if args.t_end is not None:
        ov["run.t_end"], ov["run.periods"] = args.t_end, None
    with open_run(args.resume) as f:
        cdict = f.case  # RunFileError (one line) where it cannot be parsed
    try:
        case_from_dict(cdict)
    except Exception as e:  # noqa: BLE001 - a corrupt file fails in any type; a CaseError here is the file's
        why = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise RunFileError(f"{args.resume!r}: the case stored in the file cannot be used (corrupt file?): "
                           f"{why}") from None
    return case_from_dict(cdict, overrides=ov)  # a bad --set is the user's: reported as an invalid case


# seconds per particle and step on the CPU: a third of the 1.4e-5 s measured at N = 16 on the 2-core machine
# (1320 particles, 204 steps in 3.8 s), so that the estimate below is a lower bound
CPU_S_PER_PARTICLE_STEP = 5e-6


def _warn_cpu_time(sim, quiet):
    """A CPU run whose lower-bound estimate exceeds an hour gets a warning before it starts (it stops on SIGINT
    or SIGTERM within one step, and resumes)."""
    if not sim.device.startswith("cpu"):
        return
    n = sim.model.n_fluid + sim.model.n_boundary
    steps = sim.t_end / max(sim.dt_max, 1e-30)  # at least: no step is longer than the acoustic bound
    hours = steps * n * CPU_S_PER_PARTICLE_STEP / 3600.0
    if hours > 1.0:
        print(f"warpsph: warning: on the CPU this run needs about {hours:.3g} h or more ({n} particles, >= "
              f"{steps:.3g} steps); consider a GPU or a smaller N", file=sys.stderr)



def cmd_run(args):
    _check_run_args(args)
    from warpsph.io_hdf5 import OutputLock, check_output_path

    if args.resume:
        out = args.resume
    else:
        case = _load(args)
        out = args.out or f"{case.name}_N{case.numerics.N}.h5"
    check_output_path(out)
    lock = OutputLock(out).acquire()  # before the exists check: a second writer is refused, not raced
    try:
        if args.resume:
            _repair(out)
            case = _resume_case(args)
        elif os.path.exists(out) and not args.overwrite:
            raise UsageError(f"warpsph run: output {out!r} exists; use --overwrite, another --out, or --resume {out}")
        return _run(args, case, out, lock)
    finally:
        lock.release()


def _repair(out):
    """Under the lock: clear what a killed writer or a full disk left in the superblock, so the file opens."""
    import h5py

    from warpsph.io_hdf5 import clear_open_flags

    if os.path.isfile(out) and h5py.is_hdf5(out):
        clear_open_flags(out)


def _run(args, case, out, lock):
    from warpsph.io_hdf5 import OutputWriteError
    from warpsph.simulation import RunStopped, Simulation, SimulationError, checkpoint_path

    rr = None
    if args.rerun is not False:
        from warpsph.replay import RerunLogger

        rr = RerunLogger(path=args.rerun if isinstance(args.rerun, str) else None, field=args.rerun_field)
    held = getattr(args, "held", None) or SignalHold(signal.SIGINT)  # main() holds SIGINT since its first line
    term = SignalHold(signal.SIGTERM)  # and SIGTERM is kept too while Warp loads its kernels
    try:
        sim = Simulation(case, out=out, device=args.device or "auto", resume=bool(args.resume), quiet=args.quiet,
                         capture=None if args.capture is None else args.capture == "on", rerun=rr,
                         max_steps=args.max_steps, pipeline=None if args.pipeline is None else args.pipeline == "on",
                         lock=lock)
    finally:  # from here a signal goes to the run's own handler (Simulation.advance)
        term.release()
        held.release()
    signum = held.signum or term.signum
    if signum is not None:
        print(f"warpsph: stopped by {signal.Signals(signum).name} before the run started; nothing was written",
              file=sys.stderr)
        return EXIT_SIGNAL
    _warn_cpu_time(sim, args.quiet)
    if not args.quiet:
        m = sim.model
        print(f"warpsph: case {case.name!r}, N = {case.numerics.N}, {m.n_fluid} fluid + {m.n_boundary} wall particles,"
              f" scheme {case.numerics.scheme}, device {sim.device}, t_end = {sim.t_end:.6g} s -> {out}",
              file=sys.stderr)
    try:
        res = sim.run()
    except SimulationError as e:
        print(f"warpsph: run failed: {e}\nwarpsph: every sample up to the failure is in {os.path.abspath(out)}"
              f" (status 'failed'); the last checkpoint, if any, is {out}.ckpt.npz", file=sys.stderr)
        return EXIT_FAILED
    except OutputWriteError as e:
        if os.path.exists(checkpoint_path(out)):
            print(f"warpsph: stopped: {e}", file=sys.stderr)
            return EXIT_RESUMABLE
        print(f"warpsph: stopped: {str(e).split(';')[0]}; no checkpoint was written yet: free space and start "
              "again with --overwrite", file=sys.stderr)
        return EXIT_FAILED
    except RunStopped as e:
        print(f"warpsph: {e}", file=sys.stderr)
        return EXIT_SIGNAL
    _report(args, case, res, out)
    return {"complete": EXIT_COMPLETE, "interrupted": EXIT_RESUMABLE}.get(res["status"], EXIT_FAILED)


def _report(args, case, res, out):
    if args.json:
        print(json.dumps(res))
        return
    if res["steps"] or res["status"] != "complete":
        c0, rho0 = case.properties.c0, case.properties.rho0
        ulim, plim = c0 / 10.0, rho0 * c0 * c0 / 100.0
        ok = res["wc_u_max"] <= ulim and res["wc_p_max"] <= plim
        print(f"warpsph: weak compressibility (eq. 4): max tank-frame speed {res['wc_u_max']:.3g} m/s (limit {ulim:.3g}),"
              f" max |p| {res['wc_p_max']:.4g} Pa (limit {plim:.4g}): {'within' if ok else 'EXCEEDED'}")
    more = f"; {res['reason']}" if res["reason"] else ""
    print(f"warpsph: {res['status']} ({res['steps']} steps, {res['wall_s']:.1f} s){more}; output in "
          f"{os.path.abspath(out)}")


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
        raise UsageError(f"warpsph ballistic: motion.kind = {m.kind!r}: the 1D model needs a harmonic heave")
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
    from warpsph.config import SCHEMA, list_cases

    if args.keys is not None:  # the key tables of docs/cases.md, from the same SCHEMA
        from warpsph.case_keys import schema_text

        tables = list(SCHEMA) if args.keys == "" else [args.keys]
        print("\n\n".join(schema_text(t) for t in tables))
        return 0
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
    c = sub.add_parser("cases", help="list the shipped cases (name and description), or the case keys")
    c.add_argument("--keys", nargs="?", const="", metavar="TABLE",
                   help="print every key of the case format (of one table: numerics, motion, ...) with its allowed "
                        "values, default, unit and description")
    c.set_defaults(func=cmd_cases)
    _formatter_everywhere(p)
    return p


# the modules each command imports, loaded while main() holds the signals (SignalHold)
_PRELOAD = {"run": ("warpsph.config", "warpsph.io_hdf5", "warpsph.simulation"), "analyze": ("warpsph.analysis",),
            "ballistic": ("warpsph.config", "warpsph.ballistic"), "cases": ("warpsph.config",),
            "replay": ("warpsph.replay",), "plot": ("warpsph.plot",), "study": ("warpsph.study",),
            "export": ("warpsph.export",)}


def main(argv=None):
    """Run a command; every input or environment error ends in one line on stderr and its exit code."""
    held = SignalHold(signal.SIGINT)  # a Ctrl-C while numpy, h5py or Warp load: kept, never raised inside them
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.cmd is None:  # `warpsph` alone: the help, with the usage's exit status
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        for name in _PRELOAD.get(args.cmd, ()):
            importlib.import_module(name)
        if held.signum is None and args.cmd == "run":
            args.held = held  # held on through the model build: `_run` releases it
            return args.func(args)
        held.release()
        if held.signum is not None:
            raise KeyboardInterrupt
        return args.func(args)
    except KeyboardInterrupt:
        print("warpsph: interrupted before the run started; nothing was written", file=sys.stderr)
        return EXIT_SIGNAL
    except Exception as e:  # noqa: BLE001 - sorted by kind below
        if _interrupted_import(e):
            print("warpsph: interrupted before the run started; nothing was written", file=sys.stderr)
            return EXIT_SIGNAL
        return _error_exit(e)
    finally:
        held.release()


def _interrupted_import(e):
    """An error that a Ctrl-C turned into another while a module was imported (see SignalHold)."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def _error_exit(e):
    """One line and the exit code for what reached main(); a bug (anything else) keeps its traceback."""
    from warpsph.config import CaseError

    try:
        raise e
    except CaseError as e:
        print(f"warpsph: invalid case: {e}", file=sys.stderr)
        return EXIT_USAGE
    except (FileNotFoundError, ValueError) as e:
        print(f"warpsph: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. `warpsph analyze F | head -1`: the reader is gone, which is no error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_COMPLETE
    except OSError as e:  # the environment: permissions, a vanished file, an unreadable HDF5 file
        what = f"{e.filename!r}: " if getattr(e, "filename", None) else ""
        print(f"warpsph: error: {what}{e.strerror or str(e).splitlines()[0]}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
