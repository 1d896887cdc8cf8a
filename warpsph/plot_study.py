"""Study figures (docs/study.md): ``plot_study(path, figure, out=None, **opts)`` → PNG path(s).

Figures (``FIGURES``):

``ensemble``     every member's E_diss/ΔE against t/T (thin), the ensemble average (eq. 47, thick) ± one standard
                 deviation (band), per resolution; the legend carries Table I's numbers (Figs. 16–17, Table I).
``detrended``    E_diss − P̄t (in ΔE) for the members with the smallest and largest 1 − R² and the ensemble
                 average (Fig. 17); ``members="all"`` or a list of member indices shows others.
``curves_vs_N``  the ensemble-average E_diss/ΔE of each resolution with the standard deviation as error bars
                 (Fig. 18).
``rate_vs_N``    P̄/ΔP against N: per-period mean of the average curve ± semi-period standard deviation (Fig. 19)
                 and the mean ± standard deviation of the members' regression rates (Fig. 18's spread).

``path`` is the study directory (or its study.json / study_results.json); the results are aggregated first when
study_results.json or study_curves.npz is missing. matplotlib is imported lazily and draws with the Agg
canvas (no display, no pyplot state). ``warpsph plot DIR --figure NAME`` dispatches here for a directory.
"""
from __future__ import annotations

import json
import os

import numpy as np

__all__ = ["plot_study", "FIGURES"]

FIGURES = ("ensemble", "detrended", "curves_vs_N", "rate_vs_N")
PLOT_HINT = 'pip install "warpsph-slosh[plot]"'


def _mpl():
    try:
        import matplotlib

        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as e:
        raise ImportError(f"matplotlib is not installed ({e}): {PLOT_HINT}", name="matplotlib") from None
    return matplotlib, Figure, FigureCanvasAgg


def _load(path):
    from warpsph.study import CURVES, MANIFEST, RESULTS_JSON, aggregate

    d = path if os.path.isdir(path) else os.path.dirname(os.path.abspath(path))
    rj, cz = os.path.join(d, RESULTS_JSON), os.path.join(d, CURVES)
    if not (os.path.exists(rj) and os.path.exists(cz)):
        if not os.path.exists(os.path.join(d, MANIFEST)):
            raise FileNotFoundError(f"{d}: not a study directory (no {MANIFEST} or {RESULTS_JSON})")
        aggregate(d)
    with open(rj, encoding="utf-8") as fh:
        res = json.load(fh)
    with np.load(cz) as z:
        curves = {k: z[k] for k in z.files}
    return d, res, curves


def _groups(res):
    return [g for g in res.get("groups", []) if g.get("n_complete")]


def _x(curves, res, N):
    T = float(res.get("T") or 0.0)
    t = curves[f"N{N}_t"]
    return (t / T, "t/T") if T > 0 else (t, "t (s)")


def _scale(res):
    dE = res.get("dE")
    return (float(dE), "/ΔE") if dE else (1.0, " (J/m)")


def _num(v):
    return float("nan") if v is None else float(v)


def _fig_ensemble(ax, res, curves, opts):
    cmap = _cmap(len(_groups(res)))
    s, unit = _scale(res)
    for k, g in enumerate(_groups(res)):
        N = g["N"]
        x, xl = _x(curves, res, N)
        Em, Es, Eall = curves[f"N{N}_E_mean"] / s, curves[f"N{N}_E_std"] / s, curves[f"N{N}_E_members"] / s
        col = cmap(k)
        for row in Eall:
            ax.plot(x, row, color=col, lw=0.6, alpha=0.45)
        if np.all(np.isfinite(Es)):
            ax.fill_between(x, Em - Es, Em + Es, color=col, alpha=0.2, lw=0)
        lab = (f"N = {N}: average of {g['n_complete']}, P̄/ΔP = {_num(g['average_curve']['rate_over_dP']):.4g}; "
               f"members {_num(g['rate_mean_over_dP']):.4g} ± {_num(g['rate_std_over_dP']):.2g}")
        ax.plot(x, Em, color="k" if len(_groups(res)) == 1 else col, lw=2.0, label=lab)
        ax.set_xlabel(xl)
    ax.set_ylabel(f"E_diss{unit}")
    ax.set_title(opts.get("title") or f"{res.get('case', '')}: ensemble (Table I, Figs. 16-17)")
    ax.legend(fontsize=7, loc="best")


def _fig_detrended(ax, res, curves, opts):
    s, unit = _scale(res)
    gs = _groups(res)
    want = opts.get("members", "extremes")
    if opts.get("N") is not None:
        gs = [g for g in gs if g["N"] == int(opts["N"])]
    elif len(gs) > 1:
        gs = [gs[-1]]  # the finest resolution
    for g in gs:
        N = g["N"]
        x, xl = _x(curves, res, N)
        idx = list(curves[f"N{N}_members"])
        if want == "all":
            show = idx
        elif want == "extremes":
            show = list(dict.fromkeys([g["one_minus_r2_min_member"], g["one_minus_r2_max_member"]]))
        else:
            show = [int(i) for i in want]
        rates = {m["index"]: m for m in g["members"]}
        colours = ["tab:blue", "tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown"]
        for n, i in enumerate(show):
            if i not in idx:
                continue
            row = curves[f"N{N}_detrended_members"][idx.index(i)] / s
            m = rates[i]
            ax.plot(x, row, lw=0.9, color=colours[n % len(colours)],
                    label=f"member {i:03d}: P̄/ΔP = {_num(m['rate_over_dP']):.4g}, "
                          f"(1−R²)·10⁵ = {1e5 * m['one_minus_r2']:.1f}")
        ax.plot(x, curves[f"N{N}_detrended_mean"] / s, color="k", lw=1.8,
                label=f"ensemble average: P̄/ΔP = {_num(g['average_curve']['rate_over_dP']):.4g}, "
                      f"(1−R²)·10⁵ = {1e5 * g['average_curve']['one_minus_r2']:.1f}")
        ax.set_xlabel(xl)
        ax.set_title(opts.get("title") or f"{res.get('case', '')}, N = {N}: E_diss − P̄t (Fig. 17)")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylabel(f"(E_diss − P̄ t){unit}")
    ax.legend(fontsize=7, loc="best")


def _fig_curves_vs_N(ax, res, curves, opts):
    s, unit = _scale(res)
    gs = _groups(res)
    cmap = _cmap(len(gs))
    for k, g in enumerate(gs):
        N = g["N"]
        x, xl = _x(curves, res, N)
        Em, Es = curves[f"N{N}_E_mean"] / s, curves[f"N{N}_E_std"] / s
        every = max(1, x.size // int(opts.get("error_bars", 20)))
        yerr = Es if np.all(np.isfinite(Es)) else None
        ax.errorbar(x, Em, yerr=yerr, errorevery=every, color=cmap(k), lw=1.2, capsize=2, elinewidth=0.8,
                    label=f"N = {N} ({g['n_complete']} member{'s' if g['n_complete'] > 1 else ''})")
        ax.set_xlabel(xl)
    ax.set_ylabel(f"ensemble-average E_diss{unit}")
    ax.set_title(opts.get("title") or f"{res.get('case', '')}: ensemble average per resolution (Fig. 18)")
    ax.legend(fontsize=8, loc="best")


def _fig_rate_vs_N(ax, res, curves, opts):
    c = res.get("convergence", {})
    N = np.asarray(c.get("N", []), float)
    if N.size == 0:
        ax.text(0.5, 0.5, "no complete member", ha="center", va="center", transform=ax.transAxes)
        return
    f = lambda key: np.array([np.nan if v is None else v for v in c.get(key, [])], float)  # noqa: E731
    pm, ps = -f("per_period_mean_over_dP"), f("per_period_semi_std_over_dP")
    mm, ms = -f("member_rate_mean_over_dP"), f("member_rate_std_over_dP")
    av = -f("average_curve_rate_over_dP")
    if np.any(np.isfinite(pm)):
        ax.errorbar(N, pm, yerr=np.nan_to_num(ps), fmt="o-", color="k", capsize=3,
                    label="per-period mean of the average curve ± semi-period σ (Fig. 19)")
    ax.errorbar(N * 1.04, mm, yerr=np.nan_to_num(ms), fmt="s--", color="tab:blue", capsize=3, ms=4,
                label="members' regression rates: mean ± σ")
    ax.plot(N * 0.96, av, "^", color="tab:red", ms=5, label="regression of the average curve")
    if opts.get("paper", True):
        ax.plot([100], [-res["reference"]["paper_table1"]["mean"]], "x", color="0.4", ms=7,
                label="paper, Table I mean (N = 100)")
    if N.size > 1:
        from matplotlib.ticker import NullFormatter

        ax.set_xscale("log")
        ax.set_xticks(N)
        ax.set_xticklabels([str(int(n)) for n in N])
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("N")
    ax.set_ylabel("P̄/ΔP")
    ax.set_title(opts.get("title") or f"{res.get('case', '')}: dissipation rate against resolution (Figs. 18-19)")
    ax.legend(fontsize=7, loc="best")


_DRAW = {"ensemble": _fig_ensemble, "detrended": _fig_detrended, "curves_vs_N": _fig_curves_vs_N,
         "rate_vs_N": _fig_rate_vs_N}


def _cmap(n):
    import matplotlib

    cm = matplotlib.colormaps["viridis"]
    return lambda k: cm(0.15 + 0.7 * (k / max(1, n - 1)))


def plot_study(path, figure="ensemble", out=None, **opts):
    """Draw one study figure (or ``figure="all"``) as PNG; returns its path (a list for "all").

    opts: ``dpi`` (150), ``size`` ((7.5, 4.5) inches), ``title``, ``tmin``/``tmax`` (time axis, in periods when
    the motion has one); other options of ``warpsph plot`` are ignored; detrended: ``members`` ("extremes", "all" or
    member indices), ``N``; curves_vs_N: ``error_bars`` (how many, 20); rate_vs_N: ``paper`` (True: mark the
    paper's Table I mean).
    """
    if figure == "all":
        d = path if os.path.isdir(path) else os.path.dirname(os.path.abspath(path))
        return [plot_study(path, f, os.path.join(d, f"study_{f}.png") if out is None else
                           f"{os.path.splitext(out)[0]}_{f}.png", **opts) for f in FIGURES]
    if figure not in _DRAW:
        raise ValueError(f"figure {figure!r}: unknown; allowed: {', '.join(FIGURES)}, all")
    _, Figure, FigureCanvasAgg = _mpl()
    d, res, curves = _load(path)
    fig = Figure(figsize=opts.get("size", (7.5, 4.5)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    if not _groups(res):
        ax.text(0.5, 0.5, "no complete member yet", ha="center", va="center", transform=ax.transAxes)
    else:
        _DRAW[figure](ax, res, curves, opts)
        if figure != "rate_vs_N" and (opts.get("tmin") is not None or opts.get("tmax") is not None):
            ax.set_xlim(opts.get("tmin"), opts.get("tmax"))
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    out = out or os.path.join(d, f"study_{figure}.png")
    fig.savefig(out, dpi=opts.get("dpi", 150))
    return out
