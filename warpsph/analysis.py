"""`warpsph analyze`: the analysis of one run file (paper Sec. VII, spec §10), and the public façade of the
analysis modules.

``analyze_file(path, t_split=None, json=False, t_start=0.0)`` reads the run file (``warpsph.runfile``) and returns
one JSON-serialisable dict; ``format_report(res)`` renders it as text; ``main(argv)`` is the command line::

    python -m warpsph.analysis RUN.h5 [--json] [--t-split 8T|0.5] [--t-start 2T]

The pure-numpy parts live in one module per job and are re-exported here:

``warpsph.rate``          ``regress_rate`` (least squares with R², eq. (46) corrected), ``rate_per_period``
``warpsph.impacts``       ``detect_impacts``, ``semi_period_peaks``, ``first_burst``, ``impact_recoil``
``warpsph.energy_split``  ``energy_split``, ``split_components``
``warpsph.flow_checks``   ``snapshot_statistics``, ``kernel_fill``, ``covered_fraction``, ``bottom_contact``
``warpsph.turbulence``    ``turbulence_scales``, eqs. (43)–(45)
``warpsph.sdof_decay``    ``sdof_peaks``, ``sdof_damping``
``warpsph.report``        ``format_report``, ``jsonable``
``warpsph.analysis_base`` ``AnalysisError``, ``parse_time`` and the sample handling they share

Sign conventions: E_diss ≤ 0 and decreasing (paper convention); rates are the
signed slopes dE_diss/dt, hence negative (paper: P̄/ΔP = −2.906 at N = 200).
Energies are per metre of span (J/m), powers W/m.
"""
from __future__ import annotations

import argparse
import json as _json
import math
import os
import sys
from typing import Optional

import numpy as np

from warpsph.analysis_base import AnalysisError, NoPeriodError, fnum, open_analysed, parse_time, safe_div, \
    time_mean
from warpsph.energy_split import energy_split, split_at, split_components
from warpsph.flow_checks import bottom_contact, covered_fraction, kernel_fill, snapshot_statistics, \
    weak_compressibility
from warpsph.impacts import detect_impacts, first_burst, impact_criterion_summary, impact_recoil, \
    semi_period_peaks
from warpsph.rate import rate_per_period, regress_rate
from warpsph.report import format_report, jsonable
from warpsph.sdof_decay import case_sdof_damping, sdof_damping, sdof_peaks
from warpsph.turbulence import turbulence_scales

__all__ = [
    "AnalysisError",
    "regress_rate",
    "rate_per_period",
    "detect_impacts",
    "semi_period_peaks",
    "first_burst",
    "impact_recoil",
    "energy_split",
    "split_components",
    "turbulence_scales",
    "sdof_peaks",
    "sdof_damping",
    "snapshot_statistics",
    "weak_compressibility",
    "kernel_fill",
    "covered_fraction",
    "bottom_contact",
    "read_run",
    "analyze_file",
    "format_report",
    "jsonable",
    "parse_time",
    "main",
    "DT_BOUND_NAMES",
    "PAPER_REFERENCE",
]

#: dt_bound codes written by the solver.
DT_BOUND_NAMES = {0: "c", 1: "v", 2: "a", 3: "delta"}

#: Published values used for context in the report (paper Sec. VII, spec §10).
PAPER_REFERENCE = {
    "rate_N200_140T": -2.906,           # P̄_diss/ΔP, N = 200, 140 T
    "one_minus_r2_N200": 7.3e-5,
    "rate_N100_table1_mean": -2.780,    # mean of Table I (10 realisations)
    "rate_1D_inelastic": -4.57,         # ballistic model (paper: -4.6)
    "split_8T_N200": {"E_Vturb": 0.61, "E_N": 0.37, "E_V": 0.02},  # the paper has no wall term (E_B = 0)
    "first_impact_t_over_T_N200": 0.56,
    "dP_printed": 42.48,                # W(/m) as printed in the paper
}

_REQUIRED = ("t", "E_diss")


def read_run(path):
    """(attrs, case, series, units, notes) of a run file: the root attributes and the case as plain values, every
    series cut to a common valid length (``warpsph.runfile.valid_prefix``), their units, and notes on what was
    cut or could not be read. AnalysisError (one line) for a file that cannot be read or lacks a required series."""
    from warpsph.runfile import RunFileError

    if not os.path.exists(path):
        raise AnalysisError(f"file not found: {path}")
    notes = []
    with open_analysed(path) as f:
        attrs = f.meta
        try:
            case = f.case
        except RunFileError:
            case = None
            notes.append("case_json could not be parsed")
        tab = f.table()
    for name in _REQUIRED:
        if name not in tab.data:
            raise AnalysisError(f"{path}: missing series '{name}' (group series/)")
    return attrs, case, tab.data, tab.units, notes + tab.notes


def analyze_file(path, t_split=None, json: bool = False, t_start=0.0,
                 impact_kwargs: Optional[dict] = None):
    """Analyse a warpsph HDF5 run file; return one JSON-serialisable dict
    (or, with ``json=True``, its JSON text).

    ``t_split``  time of the energy split (s, or "8T"); default: last sample
                 (the paper uses 8 T).  Clamped to the last sample with a note.
    ``t_start``  start of the analysed window for the regression, the rates
                 per period, the impact list and the turbulence averages (s,
                 or "2T"); the whole-series regression is always reported too.
    Times given in periods for a motion without a period are ignored with a
    note (defaults used); per-period quantities are then skipped with a note.

    Main keys: meta, normalisation (dE, dP, dP_used, note), regression_full,
    regression (window), per_period, split, impacts, first_impact_t_over_T,
    weak_compressibility, probe, closure, dt_bounds, turbulence, notes.
    Rates are signed (negative) and given both in W/m and /ΔP.
    """
    attrs, case, S, units, notes = read_run(path)
    t, Ed = S["t"], S["E_diss"]
    T = fnum(attrs, "T", 0.0)
    if not math.isfinite(T):
        T = 0.0
    has_T = T > 0
    # the blocks append their notes in this order, which the report keeps
    dE, dP, norm = _normalisation(attrs, T, notes)
    ts = _time_arg(t_start, "t_start", 0.0, T, notes)
    tsp_arg = _time_arg(t_split, "t_split", None, T, notes)
    win = t >= ts - 1e-12 * max(1.0, abs(ts))
    if int(win.sum()) < 3:
        raise AnalysisError(
            f"too few samples after t_start = {ts:g} s: {int(win.sum())} (need at least 3)")
    tw, Ew = t[win], Ed[win]
    reg_full = _rate_block(regress_rate(t, Ed), dP)
    reg = _rate_block(regress_rate(tw, Ew), dP) if ts > t[0] else dict(reg_full)
    per = _per_period_block(tw, Ew, T, ts, dP, notes)
    split = _split_block(S, tsp_arg, T, dE, notes)
    impact_block = _impact_block(tw, Ew, T, dE, dP, impact_kwargs or {}, notes)
    wc, snap = _weak_compressibility_block(path, S, fnum(attrs, "rho0"), fnum(attrs, "c0"), notes)
    res = {
        "meta": _meta(path, attrs, case, S, T, ts, win, notes),
        "normalisation": norm,
        "regression_full": reg_full,
        "regression": reg,
        "per_period": per,
        "split": split,
        "impacts": impact_block,
        "first_impact_t_over_T": impact_block["first_t_over_T"],
        "weak_compressibility": wc,
        "probe": _probe_block(S, T, wc["pressure_limit"]),
        "measurements": _measurement_block(S, T),
        "closure": _closure_block(S, dE, notes),
        "dt_bounds": _dt_bounds_block(S, notes),
        "turbulence": _turbulence_block(attrs, S, win, reg, dE, dP, notes),
        "eddy_viscosity": ({k: v for k, v in snap.items() if k.startswith("muT_mu")} if snap else None),
        "sdof": case_sdof_damping(case, S),
        "reference": PAPER_REFERENCE,
        "notes": notes,
    }
    if attrs.get("status") not in (None, "complete"):  # analysed up to its last row
        notes.append(f"run status is {attrs.get('status')!r} (not 'complete')")
    res = jsonable(res)
    if json:
        return _json.dumps(res, indent=2)
    return res


def _normalisation(attrs, T, notes):
    """(ΔE, the ΔP the rates are divided by, the normalisation block): the file's dE and dP, else ΔE = ρ0 L H g 2A
    from the attributes and ΔP = ΔE/T."""
    has_T = T > 0
    dE = fnum(attrs, "dE")
    if not (math.isfinite(dE) and dE > 0):
        dE_c = fnum(attrs, "rho0") * fnum(attrs, "L") * fnum(attrs, "H") * fnum(attrs, "g") * 2.0 * fnum(attrs, "A")
        if math.isfinite(dE_c) and dE_c > 0:
            notes.append("attr dE missing: ΔE = ρ0 L H g 2A recomputed from attrs")
            dE = dE_c
        else:
            dE = float("nan")
            notes.append("ΔE unavailable: normalised energies are NaN")
    dP = fnum(attrs, "dP", 0.0)
    if not (math.isfinite(dP) and dP > 0):
        dP = dE / T if has_T else float("nan")
    if has_T:
        dP_note = (f"rates normalised with ΔP = ΔE/T = {dP:.5g} W/m computed from the case "
                   f"inputs (file attr dP); the paper prints ΔP = "
                   f"{PAPER_REFERENCE['dP_printed']} W for its case (ΔE/T = 42.603 W/m, "
                   f"0.3% higher); normalising with the printed value would multiply the "
                   f"rates/ΔP by {dP / PAPER_REFERENCE['dP_printed']:.4f}")
    else:
        dP_note = "motion has no period: ΔP undefined, rates reported in W/m only"
    norm = {"dE": dE, "dP": fnum(attrs, "dP", float("nan")), "dP_used": dP,
            "dP_paper_printed": PAPER_REFERENCE["dP_printed"], "note": dP_note}
    return dE, dP, norm


def _time_arg(value, what, default, T, notes):
    """A time option (s, or "8T"); a time in periods without a period is ignored with a note."""
    try:
        v = parse_time(value, T)
    except NoPeriodError as exc:
        notes.append(f"{what} ignored: {exc}")
        return default
    return default if v is None else float(v)


def _rate_block(fit, dP):
    return {**fit, "rate_W": fit["slope"], "rate_over_dP": safe_div(fit["slope"], dP),
            "slope_stderr_over_dP": safe_div(fit["slope_stderr"], dP)}


def _per_period_block(tw, Ew, T, ts, dP, notes):
    """The rates of every complete period and semi-period of the window, over ΔP (None without a period)."""
    if not T > 0:
        notes.append("per-period rates skipped: motion has no period (T = 0)")
        return None
    try:
        r = rate_per_period(tw, Ew, T, t_start=ts)
    except AnalysisError as exc:
        notes.append(f"per-period rates skipped: {exc}")
        return None
    return {
        "n_periods": r["n_periods"], "n_semi": r["n_semi"],
        "rates_over_dP": r["rates"] / dP,
        "period_start_over_T": r["period_start"] / T,
        "mean_W": r["mean"], "mean_over_dP": r["mean"] / dP,
        "std_periods_over_dP": r["std"] / dP,
        "semi_mean_over_dP": r["semi_mean"] / dP,
        "semi_std_over_dP": r["semi_std"] / dP,
        "secant_mean_over_dP": r["secant_mean"] / dP,
        "secant_rates_over_dP": r["secant_rates"] / dP,
    }


def _split_block(S, tsp_arg, T, dE, notes):
    """The energy split at t_split, clamped to the record (default: its last sample)."""
    t = S["t"]
    comps = split_components(S)
    if comps is None:
        missing = [c for c in ("E_V", "E_Vturb", "E_N") if c not in S]
        notes.append(f"energy split skipped: missing series {missing}")
        return None
    if tsp_arg is None:
        tsp = float(t[-1])
    else:
        tsp = tsp_arg
        if tsp > t[-1]:
            notes.append(f"t_split = {tsp:g} s beyond the last sample; using t = {t[-1]:g} s")
            tsp = float(t[-1])
        if tsp < t[0]:
            notes.append(f"t_split = {tsp:g} s before the first sample; using t = {t[0]:g} s")
            tsp = float(t[0])
    return split_at(t, comps, S["E_diss"], S, tsp, T if T > 0 else float("nan"), dE)


def _impact_block(tw, Ew, T, dE, dP, impact_kwargs, notes):
    """The isolated impacts of the window, their criterion, the peak of every half period and the first burst."""
    has_T = T > 0
    Tn = T if has_T else None
    window = impact_kwargs.get("window")
    impacts, crit = [], None
    try:
        for ev in detect_impacts(tw, Ew, Tn, **impact_kwargs):
            impacts.append({**ev, "dE_over_dE": safe_div(ev["dE"], dE),
                            "t_begin_over_T": ev["t_begin"] / T if has_T else float("nan")})
        crit = impact_criterion_summary(tw, Ew, Tn, window)
        crit["background_rate_over_dP"] = safe_div(crit["background_rate"], dP)
        crit["P_s_max_over_dP"] = safe_div(crit["P_s_max"], dP)
    except AnalysisError as exc:
        notes.append(f"impact detection skipped: {exc}")
    semi = []
    if has_T:
        try:
            semi = [{**e, "dE_over_dE": safe_div(e["dE"], dE), "P_peak_over_dP": safe_div(e["P_peak"], dP)}
                    for e in semi_period_peaks(tw, Ew, T, window)]
        except AnalysisError as exc:
            notes.append(f"semi-period peaks skipped: {exc}")
    burst = None
    try:
        burst = first_burst(tw, Ew, Tn, window)
        burst["P_peak_over_dP"] = safe_div(burst["P_peak"], dP)
    except AnalysisError as exc:
        notes.append(f"first burst skipped: {exc}")
    nan = float("nan")
    return {
        "first_burst": burst,
        "n": len(impacts), "events": impacts,
        "semi_periods": semi,
        "semi_period_phase_mean": float(np.mean([e["phase"] for e in semi])) if semi else nan,
        "semi_period_phase_std": float(np.std([e["phase"] for e in semi], ddof=1)) if len(semi) > 1 else nan,
        "semi_period_dE_mean_over_dE": float(np.mean([e["dE_over_dE"] for e in semi])) if semi else nan,
        "first_t": impacts[0]["t"] if impacts else nan,
        "first_t_over_T": impacts[0]["t_over_T"] if impacts else nan,
        "first_t_begin_over_T": impacts[0]["t_begin_over_T"] if impacts else nan,
        "mean_dE_over_dE": (float(np.mean([e["dE_over_dE"] for e in impacts]))
                            if impacts else nan),
        "per_period": (len(impacts) / ((tw[-1] - tw[0]) / T)) if (has_T and tw[-1] > tw[0]) else nan,
        "criterion": crit,
    }


def _weak_compressibility_block(path, S, rho0, c0, notes):
    """(eq. 4 from the series' maxima and the share of snapshot samples beyond it, the snapshot statistics)."""
    wc = weak_compressibility(S, rho0, c0, notes)
    snap = snapshot_statistics(path, wc["speed_limit"], wc["pressure_limit"])
    if snap is not None and "speed_above_limit_fraction" in snap:  # snapshots without u: no share
        wc["speed_above_limit_fraction"] = snap["speed_above_limit_fraction"]
        wc["pressure_above_limit_fraction"] = snap["pressure_above_limit_fraction"]
    return wc, snap


def _probe_block(S, T, p_lim):
    """The pressure probe's extremes (None without the series)."""
    if "p_probe" not in S or not S["p_probe"].size:
        return None
    t, pp = S["t"], S["p_probe"]
    i = int(np.nanargmax(pp))
    return {"p_max": float(pp[i]), "t_max": float(t[i]),
            "t_max_over_T": float(t[i]) / T if T > 0 else float("nan"),
            "p_min": float(np.nanmin(pp)),
            "p_max_over_limit": safe_div(float(pp[i]), p_lim),
            "p_abs_max_over_limit": safe_div(float(np.nanmax(np.abs(pp))), p_lim)}


WALL_FORCES = ("F_bottom_y", "F_roof_y", "F_left_x", "F_right_x")  # the walls' normal forces (docs/output.md)


def _measurement_block(S, T):
    """Per named probe its largest pressure, per wave gauge its range of η, per wall the extremes of its normal
    force, each with its time (series absent in files written before them: None)."""
    def extremes(name):
        v, t = S[name], S["t"]
        if not v.size or not np.isfinite(v).any():
            return None
        i, j = int(np.nanargmax(v)), int(np.nanargmin(v))
        return {"max": float(v[i]), "t_max_over_T": float(t[i]) / T if T > 0 else float("nan"),
                "min": float(v[j]), "t_min_over_T": float(t[j]) / T if T > 0 else float("nan")}

    out = {kind: {n[len(prefix):]: extremes(n) for n in S if n.startswith(prefix)}
           for kind, prefix in (("probes", "p_probe_"), ("gauges", "eta_"))}
    out["walls"] = {n: extremes(n) for n in WALL_FORCES if n in S}
    return out if any(out.values()) else None


def _closure_block(S, dE, notes):
    """The closure residual ε of the energy budget, over ΔE, and the fluid–fluid round-off R_FF."""
    if "eps" not in S:
        notes.append("series eps missing: closure residual not reported")
        return None
    ea = np.abs(S["eps"])
    closure = {"eps_abs_max": float(np.nanmax(ea)),
               "eps_abs_max_over_dE": safe_div(float(np.nanmax(ea)), dE),
               "eps_final_over_dE": safe_div(float(S["eps"][-1]), dE)}
    if "R_FF" in S:
        closure["R_FF_abs_max"] = float(np.nanmax(np.abs(S["R_FF"])))
    return closure


def _dt_bounds_block(S, notes):
    """The share of the rows each Δt bound was active, and the range of Δt."""
    if "dt_bound" not in S:
        notes.append("series dt_bound missing")
        return None
    codes = np.rint(S["dt_bound"]).astype(int)
    fr = {}
    for c, name in DT_BOUND_NAMES.items():
        fr[name] = float(np.mean(codes == c)) if codes.size else float("nan")
    other = float(np.mean(~np.isin(codes, list(DT_BOUND_NAMES)))) if codes.size else 0.0
    dtb = {"fractions": fr, "other": other}
    if "dt" in S and np.any(S["dt"] > 0):
        dts = S["dt"][S["dt"] > 0]  # the final row (the state at t_end, no step after it) records dt = 0
        dtb.update(dt_min=float(np.nanmin(dts)), dt_max=float(np.nanmax(dts)),
                   dt_mean=float(np.nanmean(dts)))
    return dtb


def _turbulence_block(attrs, S, win, reg, dE, dP, notes):
    """The turbulence scales from the window's mean E_K/M and its regression rate over M."""
    M = fnum(attrs, "mass")
    if not ("E_K" in S and math.isfinite(M) and M > 0):
        notes.append("turbulence scales skipped: need series E_K and attr mass > 0")
        return None
    tw = S["t"][win]
    kk = time_mean(S["E_K"][win], tw) / M
    epsm = -reg["slope"] / M
    try:
        turb = turbulence_scales(kk, epsm, fnum(attrs, "nu"), fnum(attrs, "L"), fnum(attrs, "H"),
                                 fnum(attrs, "dr"))
    except AnalysisError as exc:
        notes.append(f"turbulence scales skipped: {exc}")
        return None
    turb.update(kM_over_dE=safe_div(kk * M, dE), epsM_over_dP=safe_div(epsm * M, dP),
                note=("k = time-mean tank-frame E_K/M, eps = -(regression rate)/M over "
                      "the analysed window; the paper uses post-impact values "
                      "kM/ΔE≈0.7, εM/ΔP≈10, so its λ, η are smaller"))
    return turb


def _meta(path, attrs, case, S, T, ts, win, notes):
    """The run's identity, scales and the analysed window."""
    t = S["t"]
    has_T = T > 0
    meta = {
        "path": os.path.abspath(path),
        "code": attrs.get("code"), "status": attrs.get("status"),
        "scheme": attrs.get("scheme"),
        "N": attrs.get("N"), "n_fluid": attrs.get("n_fluid"),
        "n_boundary": attrs.get("n_boundary"),
        "T": T, "omega": fnum(attrs, "omega"), "A": fnum(attrs, "A"), "mass": fnum(attrs, "mass"),
        "rho0": fnum(attrs, "rho0"), "c0": fnum(attrs, "c0"), "nu": fnum(attrs, "nu"), "g": fnum(attrs, "g"),
        "L": fnum(attrs, "L"), "D": fnum(attrs, "D"), "H": fnum(attrs, "H"), "dr": fnum(attrs, "dr"),
        "n_samples": int(t.size), "t_first": float(t[0]), "t_last": float(t[-1]),
        "t_last_over_T": float(t[-1]) / T if has_T else float("nan"),
        "t_start": ts, "t_start_over_T": ts / T if has_T else float("nan"),
        "n_samples_window": int(win.sum()),
        "series_present": sorted(S.keys()),
    }
    if case is not None:
        meta["case_name"] = case.get("name") if isinstance(case, dict) else None
    return meta


def _build_parser():
    p = argparse.ArgumentParser(
        prog="python -m warpsph.analysis",
        description="Energy-dissipation analysis of a warpsph run file (paper Sec. VII).")
    p.add_argument("path", help="run HDF5 file")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--t-split", default=None,
                   help="time of the energy split: seconds or periods (e.g. 8T); default last sample")
    p.add_argument("--t-start", default="0",
                   help="start of the analysed window: seconds or periods (e.g. 2T); default 0")
    return p


def main(argv=None) -> int:
    args = _build_parser().parse_args(argv)
    try:
        res = analyze_file(args.path, t_split=args.t_split, t_start=args.t_start)
    except AnalysisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(_json.dumps(res, indent=2))
    else:
        sys.stdout.write(format_report(res))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
