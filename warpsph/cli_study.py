"""``warpsph study ensemble|convergence|aggregate|plot``: many runs of one case, run locally or through Dask,
resumable, aggregated into Table I and Figs. 16–19 of the paper (docs/study.md)."""
from __future__ import annotations

import json
import os
import sys

__all__ = ["register", "cmd_study_run", "cmd_study_aggregate", "cmd_study_plot"]


def _log(quiet):
    return (lambda msg: None) if quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))


def cmd_study_run(args):
    from warpsph.config import resolve_case
    from warpsph.config import parse_overrides
    from warpsph.study import (StudyError, canonical_command, format_markdown, plan_study, run_study,
                               validate_request)

    kind = args.study_cmd
    engine = args.engine or ("dask" if args.scheduler else "local")
    Ns = args.N  # None: the case's numerics.N, resolved below
    # argument checks first: nothing is read or written on bad input
    validate_request(kind, Ns if Ns is not None else [100], args.realisations, args.noise, engine, args.workers,
                     args.scheduler, args.max_steps, args.wall_limit, args.grid_points, args.batch)
    if args.device is not None and args.device not in ("auto", "cpu", "cuda") and \
            not (args.device.startswith("cuda:") and args.device[5:].isdigit()):
        raise StudyError(f"--device {args.device!r}: allowed: auto, cpu, cuda, cuda:K")
    case_path = resolve_case(args.case)
    ov = parse_overrides(args.set or [])
    if Ns is None:
        from warpsph.config import load_case

        Ns = [load_case(case_path, overrides={k: v for k, v in ov.items()}).numerics.N]
    out = args.out or (f"{os.path.splitext(os.path.basename(case_path))[0]}_{kind}_N{'-'.join(map(str, Ns))}")
    command = canonical_command(kind, args.case, Ns, args.realisations, args.noise, args.periods, args.t_end,
                                out, args.set)
    manifest, cases = plan_study(kind, case_path, Ns, args.realisations, args.noise, periods=args.periods,
                                 t_end=args.t_end, overrides=ov, out=out, command=command)
    try:
        manifest, results = run_study(manifest, cases, out, engine=engine, scheduler=args.scheduler,
                                      workers=args.workers, device=args.device, max_steps=args.max_steps,
                                      wall_limit=args.wall_limit, retry_failed=args.retry_failed,
                                      quiet=args.quiet, grid_points=args.grid_points, log=_log(args.quiet),
                                      batch=args.batch)
    except KeyboardInterrupt:
        print(f"warpsph study: interrupted; the manifest is up to date, run the same command to resume:\n  {command}",
              file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(results, indent=1))
    elif not args.quiet:
        print(format_markdown(results))
    print(f"warpsph study: {manifest['status']}; results in {os.path.join(os.path.abspath(out), 'study_results.md')}",
          file=sys.stderr)
    return 1 if manifest["status"] == "failed" else 0


def cmd_study_aggregate(args):
    from warpsph.study import aggregate, format_markdown

    if not os.path.isdir(args.dir):
        raise FileNotFoundError(f"study directory {args.dir!r} not found")
    res = aggregate(args.dir, grid_points=args.grid_points)
    print(json.dumps(res, indent=1) if args.json else format_markdown(res))
    return 0


def cmd_study_plot(args):
    from warpsph.plot_study import plot_study

    if not os.path.isdir(args.dir):
        raise FileNotFoundError(f"study directory {args.dir!r} not found")
    try:
        out = plot_study(args.dir, args.figure, args.out)
    except ImportError as e:
        print(f"warpsph: {e}", file=sys.stderr)
        return 2
    for p in (out if isinstance(out, list) else [out]):
        print(f"warpsph: wrote {os.path.abspath(p)}")
    return 0


def register(subparsers):
    s = subparsers.add_parser("study", help="ensemble / convergence studies (Table I, Figs. 16-19; docs/study.md)")
    ssub = s.add_subparsers(dest="study_cmd", required=True)

    def common(q, many_N):
        q.add_argument("case", help="case TOML file or shipped case name")
        if many_N:
            q.add_argument("--N", type=int, nargs="+", required=True, metavar="N",
                           help="resolutions (numerics.N), e.g. --N 25 50 100 200 400 800")
            q.add_argument("--realisations", type=int, default=1, help="members per resolution (default 1)")
        else:
            q.add_argument("--N", type=int, nargs=1, metavar="N", help="resolution (default: the case's numerics.N)")
            q.add_argument("--realisations", type=int, default=10, help="members (default 10, as Table I)")
        q.add_argument("--noise", type=float, default=0.01,
                       help="initial lattice noise in dr, run.lattice_noise (default 0.01, the paper's 1%%)")
        if many_N:
            q.add_argument("--periods", type=float, nargs="+", metavar="P",
                           help="run length in forcing periods: one value, or one per N (e.g. 140 140 140 140 70 20)")
            q.add_argument("--t-end", type=float, nargs="+", dest="t_end", metavar="S",
                           help="run length in seconds: one value, or one per N")
        else:
            q.add_argument("--periods", type=float, help="run length in forcing periods (run.periods)")
            q.add_argument("--t-end", type=float, dest="t_end", help="run length in seconds (run.t_end)")
        q.add_argument("--out", help="study directory (default CASE_<kind>_N<N>)")
        q.add_argument("--engine", help="local (default: members one after another) | dask")
        q.add_argument("--batch", type=int, default=1, metavar="B",
                       help="local engine: step B members together in one batch (same N; docs/study.md)")
        q.add_argument("--scheduler", metavar="ADDRESS",
                       help="existing Dask scheduler, e.g. tcp://head:8786 (implies dask)")
        q.add_argument("--workers", type=int, metavar="K",
                       help="local dask cluster: CPU worker processes (CPU-only), or at most K GPUs")
        q.add_argument("--device", help="auto (default) | cpu | cuda | cuda:K for the members")
        q.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a case key for every member (run.seed=K sets the base seed)")
        q.add_argument("--max-steps", type=int, dest="max_steps",
                       help="stop each member (with a checkpoint) after this many steps; rerun to continue")
        q.add_argument("--wall-limit", type=float, dest="wall_limit",
                       help="stop each member (with a checkpoint) after this many wall-clock seconds")
        q.add_argument("--retry-failed", action="store_true", help="rerun members whose file says 'failed'")
        q.add_argument("--grid-points", type=int, dest="grid_points",
                       help="points of the common time grid of the ensemble average (default 20000)")
        q.add_argument("--quiet", action="store_true", help="no progress lines or table")
        q.add_argument("--json", action="store_true", help="print study_results.json")
        q.set_defaults(func=cmd_study_run)

    e = ssub.add_parser("ensemble", help="R realisations of one case at one N (Table I, Figs. 16-17)")
    common(e, many_N=False)
    c = ssub.add_parser("convergence", help="the case at several N, R realisations each (Figs. 18-19)")
    common(c, many_N=True)

    a = ssub.add_parser("aggregate", help="recompute study_results.json/.md from the member files")
    a.add_argument("dir", metavar="DIR", help="study directory (its manifest and member files)")
    a.add_argument("--grid-points", type=int, dest="grid_points",
                   help="points of the common time grid of the ensemble average (default 20000)")
    a.add_argument("--json", action="store_true", help="print study_results.json")
    a.set_defaults(func=cmd_study_aggregate)

    p = ssub.add_parser("plot", help="study figures (PNG)")
    p.add_argument("dir", metavar="DIR", help="study directory (with study_results.json)")
    p.add_argument("--figure", default="all",
                   help="ensemble | detrended | curves_vs_N | rate_vs_N | all (default: all)")
    p.add_argument("--out", help="PNG file (default DIR/study_<figure>.png)")
    p.set_defaults(func=cmd_study_plot)
    return s
