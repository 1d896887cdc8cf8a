"""``warpsph plot RUN.h5 [RUN2.h5 ...] --figure NAME [--out FILE.png] [--times 0.3,0.56] ...``: the figures of
Marrone et al. 2021 from run files (docs/figures.md); ``warpsph plot --list`` lists them.

When the positional argument is a directory (a study written by ``warpsph study``), the call is handed to
``warpsph.plot_study.plot_study(path, figure, out, **opts)``, imported lazily (``out`` None without --out: the
study module picks the file; ``opts``: the options given on the command line).

Nothing heavy is imported here: warpsph.plot imports matplotlib only when a figure is drawn.
"""
from __future__ import annotations

import os
import sys

__all__ = ["register", "cmd_plot"]

# python option name -> command-line flag (for messages)
FLAGS = {"times": "--times", "tmin": "--tmin", "tmax": "--tmax", "ballistic": "--ballistic",
         "ballistic_gravity": "--ballistic-gravity", "energies": "--energies", "smooth": "--smooth",
         "t_start": "--t-start", "labels": "--labels", "vmin": "--vmin", "vmax": "--vmax", "cmap": "--cmap", "parts": "--no-parts",
         "title": "--title", "dpi": "--dpi"}


def _options(args):
    """The options the user gave (None = not given, so each figure keeps its own default)."""
    opts = {
        "times": ",".join(args.times) if args.times else None,
        "tmin": args.tmin,
        "tmax": args.tmax,
        "ballistic": True if args.ballistic or args.ballistic_gravity else None,
        "energies": True if args.energies else None,
        "ballistic_gravity": True if args.ballistic_gravity else None,
        "smooth": args.smooth,
        "t_start": args.t_start,
        "labels": args.labels,
        "vmin": args.vmin,
        "vmax": args.vmax,
        "cmap": args.cmap,
        "parts": False if args.no_parts else None,
        "title": args.title,
        "dpi": args.dpi,
    }
    return {k: v for k, v in opts.items() if v is not None}


def _plot_study(path, figure, out, opts):
    try:
        from warpsph.plot_study import plot_study
    except ModuleNotFoundError as e:
        if e.name == "warpsph.plot_study":
            raise ValueError(f"{path!r} is a directory, i.e. a study (warpsph study); its figures need the module "
                             f"warpsph.plot_study, which this installation does not have yet. Give run files "
                             f"(RUN.h5) to plot single runs") from None
        raise
    res = plot_study(path, figure, out, **opts)  # out None: plot_study's own default
    if isinstance(res, dict):
        res = res.get("out", out)
    paths = res if isinstance(res, (list, tuple)) else [res if res is not None else out]
    print(f"warpsph: study figure {figure} -> " + ", ".join(os.path.abspath(p) for p in paths if p))
    return 0


def cmd_plot(args):
    from warpsph import plot as P

    if args.list:
        print(P.describe())
        return 0
    runs = args.runs or []
    if not runs:
        raise ValueError("warpsph plot: give one or more run files RUN.h5 (or a study directory) and "
                         f"--figure NAME; figures: {', '.join(P.FIGURES)}")
    if not args.figure:
        raise ValueError(f"warpsph plot: --figure is required; one of: {', '.join(P.FIGURES)} "
                         f"(warpsph plot --list describes them)")
    opts = _options(args)
    dirs = [r for r in runs if os.path.isdir(r)]
    try:
        if dirs:
            if len(runs) > 1:
                raise ValueError(f"a study directory ({dirs[0]!r}) must be given alone, got {len(runs)} paths")
            return _plot_study(runs[0], args.figure, args.out, opts)
        P.check_figure(args.figure)
        for r in runs:
            if not os.path.exists(r):
                raise FileNotFoundError(f"run file {r!r} not found")
        info = P.plot(args.figure, runs, args.out, strict=False, **opts)
    except ImportError as e:  # matplotlib missing (P.MatplotlibMissing, or from the study module)
        name = getattr(e, "name", None)
        if isinstance(e, P.MatplotlibMissing) or (name or "").split(".")[0] == "matplotlib":
            print(f"warpsph: warpsph plot needs matplotlib, which is not installed: {P.INSTALL_HINT}",
                  file=sys.stderr)
            return 2
        raise
    for k in info.get("ignored", []):
        print(f"warpsph plot: note: figure {args.figure!r} does not use {FLAGS.get(k, k)} (ignored)",
              file=sys.stderr)
    print(f"warpsph: figure {args.figure} -> {os.path.abspath(info['out'])}")
    return 0


def register(subparsers):
    q = subparsers.add_parser("plot", help="figures of the paper from run files (docs/figures.md)",
                              description="Figures of Marrone et al. 2021 from warpsph run files; "
                                          "`warpsph plot --list` lists them (docs/figures.md).")
    q.add_argument("runs", nargs="*", metavar="RUN.h5", help="run file(s), or one study directory")
    q.add_argument("--figure", "-f", metavar="NAME", help="figure name (see --list)")
    q.add_argument("--list", action="store_true", help="list the figures and exit")
    q.add_argument("--out", "-o", metavar="FILE.png", help="image file, format from the extension "
                   "(default <RUN>_<NAME>.png in the current directory)")
    q.add_argument("--times", action="append", metavar="T1,T2,...",
                   help="times in periods (t/T): snapshots of the field maps (nearest), marks on ediss")
    q.add_argument("--tmin", type=float, help="start of the time axis (periods)")
    q.add_argument("--tmax", type=float, help="end of the time axis (periods)")
    q.add_argument("--ballistic", action="store_true", help="ediss/compare: overlay the 1D inelastic model")
    q.add_argument("--ballistic-gravity", action="store_true",
                   help="ediss/compare: the 1D model with gravity (implies --ballistic)")
    q.add_argument("--energies", action="store_true",
                   help="ediss/compare: E_diss from the energies, eq. (28), not the sum of the powers (42); they "
                        "differ by the closure residual")
    q.add_argument("--smooth", type=float, help="pdiss: box-average window in periods (default 0.02, 0: raw)")
    q.add_argument("--t-start", help="longtime: start of the regression (seconds, or periods as 2T)")
    q.add_argument("--labels", help="compare/probe/maps: comma-separated legend labels, one per run")
    q.add_argument("--vmin", type=float, help="maps: lower end of the colour range")
    q.add_argument("--vmax", type=float, help="maps: upper end of the colour range")
    q.add_argument("--cmap", help="maps: matplotlib colour map")
    q.add_argument("--no-parts", action="store_true", help="components: leave out E_delta, E_shift, E_B")
    q.add_argument("--title", help="figure title")
    q.add_argument("--dpi", type=int, help="resolution of raster images (default 150)")
    q.set_defaults(func=cmd_plot)
    return q
