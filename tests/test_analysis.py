"""Tests for warpsph.analysis (energy-series post-processing, paper Sec. VII)."""
import json
import math

import h5py
import numpy as np
import pytest

from warpsph.analysis import (
    AnalysisError,
    analyze_file,
    detect_impacts,
    energy_split,
    format_report,
    impact_recoil,
    kernel_fill,
    main,
    parse_time,
    semi_period_peaks,
    snapshot_statistics,
    first_burst,
    rate_per_period,
    regress_rate,
    turbulence_scales,
)

# paper case (spec §1)
RHO0, G, L, D, H = 1000.0, 9.81, 0.1, 0.06, 0.03
OMEGA = 14.0 * math.pi
T_PAPER = 2.0 * math.pi / OMEGA
A_PAPER = 2.068 * L / 2.0
DE_PAPER = RHO0 * L * H * G * 2.0 * A_PAPER          # 6.0861 J/m
DP_PAPER = DE_PAPER / T_PAPER                         # 42.603 W/m
M_PAPER = RHO0 * L * H                                # 3 kg/m
C0, NU = 40.0, 1.0e-6

SERIES = ["t", "step", "dt", "dt_bound", "y_tank", "v_tank", "a_tank", "E_K", "E_P", "E_C",
          "E_diss", "E_V", "E_Vturb", "E_N", "E_delta", "E_shift", "E_B", "eps", "P_V",
          "P_Vturb", "P_delta", "P_shift", "P_B", "P_NF", "P_ext", "P_diss", "R_FF", "F_y",
          "F_y_wall", "E_M_inertial", "E_M_inertial_direct", "E_M_stat", "E_M_dyn",
          "W_ext_dyn", "u_max", "p_max", "p_min", "p_probe"]


# --------------------------------------------------------------------------
# fixture helper: synthetic run file in the solver's layout
# --------------------------------------------------------------------------
def staircase(t, times, heights, width=0.0):
    """Sum of downward steps; width > 0 gives tanh-smoothed steps."""
    E = np.zeros_like(t)
    for ts, h in zip(times, heights):
        if width > 0:
            E -= h * 0.5 * (1.0 + np.tanh((t - ts) / width))
        else:
            E -= h * (t >= ts)
    return E


def make_run_file(path, n_periods=10, per_T=400, rate=-2.8, T=T_PAPER, steps=False,
                  lengths=None, drop=(), t_tail_zeros=0, status="complete"):
    """Write a synthetic run file.

    E_diss = rate*ΔP*t + 0.05 ΔE cos(4π t/T)   (steps=False; its regression slope
             over whole periods is rate*ΔP up to O(1/n²) discretisation),
    or a staircase of 2 steps/period of height 1.2 ΔE at (0.45 + k/2)T plus a
    ramp of 0.4 ΔP (steps=True).  Components E_V/E_Vturb/E_N = 2/61/37 % of E_diss.
    ``lengths``: {name: n} to truncate individual datasets (partially written file).
    """
    has_T = T > 0
    Tn = T if has_T else T_PAPER
    n = n_periods * per_T + 1
    t = np.linspace(0.0, n_periods * Tn, n)
    dE = DE_PAPER
    dP = dE / T if has_T else 0.0
    if steps:
        times = Tn * (0.45 + 0.5 * np.arange(2 * n_periods))
        Ed = -0.4 * (dE / Tn) * t + staircase(t, times, np.full(times.size, 1.2 * dE))
    else:
        Ed = rate * (dE / Tn) * t + 0.05 * dE * np.cos(4 * np.pi * t / Tn)
    s = {k: np.zeros(n) for k in SERIES}
    s["t"] = t
    s["step"] = np.arange(n, dtype=float) * 10
    s["dt"] = np.full(n, 1e-5)
    codes = np.zeros(n)
    codes[: n // 4] = 2          # 25 % acceleration-limited, 75 % acoustic
    s["dt_bound"] = codes
    s["y_tank"] = -A_PAPER * np.cos(OMEGA * t)
    s["v_tank"] = A_PAPER * OMEGA * np.sin(OMEGA * t)
    s["a_tank"] = A_PAPER * OMEGA ** 2 * np.cos(OMEGA * t)
    s["E_K"] = 0.7 * dE * (1.0 + 0.5 * np.sin(2 * OMEGA * t))
    s["E_diss"] = Ed
    s["E_V"], s["E_Vturb"], s["E_N"] = 0.02 * Ed, 0.61 * Ed, 0.37 * Ed
    s["E_delta"], s["E_shift"], s["E_B"] = 0.30 * Ed, 0.07 * Ed, 0.0 * Ed
    s["eps"] = 1e-6 * dE * np.sin(OMEGA * t)
    s["eps"][n // 2] = -3e-6 * dE
    s["u_max"] = 3.0 + 0.5 * np.sin(OMEGA * t)          # max 3.5 m/s
    s["p_max"] = 8000.0 + 1000.0 * np.sin(OMEGA * t)     # max 9 kPa
    s["p_min"] = -5000.0 - 1000.0 * np.sin(OMEGA * t)    # min -6 kPa
    s["p_probe"] = 4000.0 * np.sin(OMEGA * t) ** 2
    s["p_probe"][n // 3] = 7000.0
    if t_tail_zeros:
        for k in s:
            s[k][-t_tail_zeros:] = 0.0
    with h5py.File(path, "w") as f:
        f.attrs.update(dict(code="warpsph", status=status, scheme="delta-les-sph", N=50,
                            n_fluid=8000, n_boundary=1500, T=T if has_T else 0.0,
                            omega=OMEGA if has_T else 0.0, A=A_PAPER, dE=dE, dP=dP,
                            mass=M_PAPER, rho0=RHO0, c0=C0, nu=NU, g=G, L=L, D=D, H=H,
                            dr=H / 50))
        f["case_json"] = json.dumps({"name": "synthetic", "N": 50})
        g = f.create_group("series")
        for k, v in s.items():
            if k in drop:
                continue
            m = (lengths or {}).get(k, n)
            ds = g.create_dataset(k, data=v[:m], maxshape=(None,))
            ds.attrs["units"] = "-"
            ds.attrs["description"] = k
    return dict(t=t, E_diss=Ed, n=n, dE=dE, dP=dP)


# --------------------------------------------------------------------------
# regression
# --------------------------------------------------------------------------
def test_regress_noiseless_line_exact():
    t = np.linspace(3.0, 20.0, 777)
    fit = regress_rate(t, 1.7 - 2.906 * t)
    assert fit["slope"] == pytest.approx(-2.906, rel=1e-13)
    assert fit["intercept"] == pytest.approx(1.7, rel=1e-12)
    assert fit["r2"] == pytest.approx(1.0, abs=1e-14)
    assert fit["one_minus_r2"] < 1e-25
    assert fit["n"] == 777


def test_regress_hand_computed_5_points():
    # t̄ = 2, Ē = 3, Sxx = 10, Sxy = 8 -> b = 0.8, a = 1.4;
    # residuals -0.4, 0.8, -1.0, 1.2, -0.6 -> SS_res = 3.6, SS_tot = 10 -> R² = 0.64
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    E = np.array([1.0, 3.0, 2.0, 5.0, 4.0])
    fit = regress_rate(t, E)
    assert abs(fit["slope"] - 0.8) < 1e-12
    assert abs(fit["intercept"] - 1.4) < 1e-12
    assert abs(fit["r2"] - 0.64) < 1e-12
    assert abs(fit["one_minus_r2"] - 0.36) < 1e-12
    assert abs(fit["slope_stderr"] - math.sqrt(3.6 / 3 / 10)) < 1e-12


def test_regress_noisy_slope_and_r2():
    rng = np.random.default_rng(12345)
    n = 100_000
    t = np.linspace(0.0, 10.0, n)
    b, a = -2.9, 0.3
    var_t = np.var(t)
    sigma = math.sqrt(b * b * var_t / 9.0)          # chosen so that R² ≈ 0.9
    E = a + b * t + rng.normal(0.0, sigma, n)
    fit = regress_rate(t, E)
    se = sigma / math.sqrt(n * var_t)               # exact std of the LS slope
    assert abs(fit["slope"] - b) < 3.0 * se
    assert fit["slope_stderr"] == pytest.approx(se, rel=0.02)
    # 1 − R² = SS_res/SS_tot -> σ²/(σ² + b² var t) for n → ∞.  Both sums are sums of
    # n (nearly) independent squares, so the relative std of the ratio is ≈ sqrt(2/n)
    # (0.45 % here); 6 sqrt(2/n) relative on 1 − R² (= 0.0027 absolute on R²) is a
    # >5-sigma bound, and the bias O(1/n) is negligible.
    omr2_exact = sigma ** 2 / (sigma ** 2 + b * b * var_t)
    tol = 6.0 * math.sqrt(2.0 / n) * omr2_exact
    assert abs(fit["one_minus_r2"] - omr2_exact) < tol
    assert abs(fit["r2"] - (1.0 - omr2_exact)) < tol


def test_regress_errors():
    with pytest.raises(AnalysisError, match="too few samples"):
        regress_rate([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(AnalysisError, match="distinct"):
        regress_rate([1.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    assert issubclass(AnalysisError, ValueError)


# --------------------------------------------------------------------------
# rate per period
# --------------------------------------------------------------------------
def test_rate_per_period_ramp_plus_harmonics():
    # E = r t + A cos(4πt/T) + B cos(2πt/T): cos(2πmt/T) is orthogonal to t over a
    # whole period, so every period slope is r.  Over the semi-periods the
    # cos(2πt/T) term gives slopes ∓48B/(π²T) alternately (analytic LS slope of
    # cos(2πt/T) on [0, T/2]); cos(4πt/T) is still orthogonal.
    T, r, Aa, B, P = 0.5, -3.0, 0.2, 0.1, 12
    t = np.linspace(0.0, P * T, P * 2000 + 1)
    E = r * t + Aa * np.cos(4 * np.pi * t / T) + B * np.cos(2 * np.pi * t / T)
    rpp = rate_per_period(t, E, T)
    assert rpp["n_periods"] == P and rpp["n_semi"] == 2 * P
    # discrete grid with both period ends included: O(1/samples_per_period) error
    assert np.allclose(rpp["rates"], r, atol=1e-3 * abs(r))
    assert rpp["mean"] == pytest.approx(r, rel=1e-3)
    s = 48.0 * B / (math.pi ** 2 * T)
    assert np.allclose(rpp["semi_rates"][0::2], r - s, rtol=2e-3)
    assert np.allclose(rpp["semi_rates"][1::2], r + s, rtol=2e-3)
    n2 = 2 * P
    assert rpp["semi_std"] == pytest.approx(s * math.sqrt(n2 / (n2 - 1)), rel=5e-3)
    assert rpp["secant_mean"] == pytest.approx(r, rel=1e-12)


def test_rate_per_period_staircase():
    # two steps of height h per period at 0.3T and 0.8T: mean rate −2h/T;
    # LS slope of a unit step at t1 over [0,T] is 6 t1 (T − t1)/T³, hence the
    # per-period regression rate −6h(0.3·0.7 + 0.8·0.2)/T = −2.22 h/T.
    T, h, P = 1.0, 1.5, 8
    t = np.linspace(0.0, P * T, P * 4000 + 1)
    times = T * (np.concatenate([np.arange(P) + 0.3, np.arange(P) + 0.8]))
    E = staircase(t, np.sort(times), np.full(2 * P, h))
    rpp = rate_per_period(t, E, T)
    assert rpp["n_periods"] == P
    assert np.allclose(rpp["rates"], -2.22 * h / T, rtol=2e-3)
    assert np.allclose(rpp["secant_rates"], -2.0 * h / T, rtol=1e-12)
    assert rpp["secant_mean"] == pytest.approx(-2.0 * h / T, rel=1e-12)
    # t_start = T: the grid starts at T, the steps keep their phase -> same
    # slopes, one period fewer
    rpp2 = rate_per_period(t, E, T, t_start=1.0 * T)
    assert rpp2["n_periods"] == P - 1
    assert np.allclose(rpp2["rates"], -2.22 * h / T, rtol=2e-3)


def test_rate_per_period_errors():
    t = np.linspace(0, 1, 50)
    with pytest.raises(AnalysisError, match="period"):
        rate_per_period(t, -t, 0.0)
    with pytest.raises(AnalysisError, match="no complete period"):
        rate_per_period(t, -t, 2.0)
    with pytest.raises(AnalysisError, match="too few"):
        rate_per_period([0.0, 1.0], [0.0, -1.0], 0.5)


# --------------------------------------------------------------------------
# impacts
# --------------------------------------------------------------------------
def _stair_series(noise, ramp, per_T=1000, seed=7):
    rng = np.random.default_rng(seed)
    T, P = T_PAPER, 10
    t = np.linspace(0.0, P * T, P * per_T + 1)
    K = 2 * P
    times = T * (0.45 + 0.5 * np.arange(K) + 0.03 * np.sin(np.arange(K)))
    heights = 2.0 * (1.0 + 0.3 * np.sin(1.3 * np.arange(K)))
    E = -ramp * t / T
    for i, (ts, hh) in enumerate(zip(times, heights)):
        # alternate sharp and tanh-smoothed (finite-duration) steps
        E += staircase(t, [ts], [hh], width=0.0 if i % 2 == 0 else 0.01 * T)
    E += rng.normal(0.0, noise, t.size)
    return t, E, T, times, heights


@pytest.mark.parametrize("noise,ramp", [(0.0, 0.0), (0.02, 1.0), (0.02, 3.0)])
def test_detect_impacts_staircase(noise, ramp):
    t, E, T, times, heights = _stair_series(noise, ramp)
    dt = t[1] - t[0]
    ev = detect_impacts(t, E, T)
    assert len(ev) == len(times)
    for e, ts, hh in zip(ev, times, heights):
        assert abs(e["t"] - ts) <= dt
        assert e["t_over_T"] == pytest.approx(e["t"] / T)
        assert e["dE"] == pytest.approx(hh, rel=0.05)
        assert e["dE"] > 0 and e["duration"] >= 0.0
        assert e["t_begin"] <= e["t"] <= e["t_end"]


def test_detect_impacts_none_on_ramp_and_merge():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 5001)
    E = -3.0 * t + rng.normal(0, 1e-3, t.size)
    assert detect_impacts(t, E, 0.1) == []
    # two sub-steps 0.004 apart are one event (merge gap T/8 = 0.0125)
    E2 = -3.0 * t + staircase(t, [0.5, 0.504], [0.5, 0.5])
    ev = detect_impacts(t, E2, 0.1)
    assert len(ev) == 1
    assert ev[0]["dE"] == pytest.approx(1.0, rel=0.02)
    assert ev[0]["t"] == pytest.approx(0.502, abs=3e-4)
    # without a period the default window/merge gap are derived from the record
    ev = detect_impacts(t, E2, None)
    assert len(ev) == 1 and math.isnan(ev[0]["t_over_T"])


# --------------------------------------------------------------------------
# split, scales
# --------------------------------------------------------------------------
def test_energy_split():
    t = np.linspace(0.0, 2.0, 201)
    comps = {"E_V": -0.1 * t, "E_Vturb": -3.0 * t, "E_N": -1.9 * t}
    sp = energy_split(t, comps, 1.234)
    assert sp["values"]["E_Vturb"] == pytest.approx(-3.0 * 1.234, rel=1e-12)
    assert sp["total"] == pytest.approx(-5.0 * 1.234, rel=1e-12)
    assert sp["fractions"]["E_V"] == pytest.approx(0.02)
    assert sp["fractions"]["E_Vturb"] == pytest.approx(0.60)
    assert sp["fractions"]["E_N"] == pytest.approx(0.38)
    assert sum(sp["fractions"].values()) == pytest.approx(1.0)
    with pytest.raises(AnalysisError, match="outside"):
        energy_split(t, comps, 2.5)
    with pytest.raises(AnalysisError, match="samples"):
        energy_split(t, {"E_V": t[:10]}, 1.0)


def test_impact_recoil_of_a_bouncing_and_a_sticking_slab():
    """A slab of mass 3 kg/m falling onto the roof: v̂_G ramps to 3 m/s at t = 1, then either bounces to −1.5 m/s
    (e = 0.5 exactly), coasts to t = 1.2 and is brought back by the inertial force, or stops and stays (e: NaN, no recoil)."""
    t = np.linspace(0.0, 2.0, 2001)
    bounce = np.select([t <= 1.0, t <= 1.2], [3.0 * t, np.full_like(t, -1.5)], -1.5 + 1.5 * (t - 1.2))
    r = impact_recoil(t, 3.0 * bounce, 3.0)
    assert (r["approach"], r["t_approach"], r["recoil"]) == pytest.approx((3.0, 1.0, -1.5), abs=1e-12)
    assert r["e"] == pytest.approx(0.5, abs=1e-12)
    stick = np.where(t <= 1.0, 3.0 * t, 0.0)
    assert math.isnan(impact_recoil(t, 3.0 * stick, 3.0)["e"])


def test_turbulence_scales_paper_numbers():
    assert DE_PAPER == pytest.approx(6.0861, rel=1e-4)
    assert DP_PAPER == pytest.approx(42.603, rel=1e-4)
    k = 0.7 * 6.0861 / 3.0
    eps = 10.0 * 42.603 / 3.0
    sc = turbulence_scales(k, eps, 1e-6, 0.1, 0.03, 0.03 / 200)
    two = dict(rel=0.05)     # 2 significant digits
    assert sc["lambda_over_L"] == pytest.approx(3.2e-3, **two)
    assert sc["H_over_lambda"] == pytest.approx(95, **two)
    assert sc["eta_over_L"] == pytest.approx(9.2e-5, **two)
    assert sc["H_over_eta"] == pytest.approx(3275, **two)
    assert sc["l_over_H"] == pytest.approx(0.40, **two)
    assert sc["dr_over_lambda"] == pytest.approx((0.03 / 200) / sc["lambda"])
    assert sc["dr_over_eta"] == pytest.approx((0.03 / 200) / sc["eta"])
    with pytest.raises(AnalysisError, match="eps > 0"):
        turbulence_scales(k, -1.0, 1e-6, 0.1, 0.03, 1e-4)


def test_parse_time():
    assert parse_time("8T", 0.5) == 4.0
    assert parse_time("0.25", 0.5) == 0.25
    assert parse_time(1.5, 0.0) == 1.5
    assert parse_time(None, 1.0) is None
    with pytest.raises(AnalysisError, match="no period"):
        parse_time("8T", 0.0)
    with pytest.raises(AnalysisError, match="cannot parse"):
        parse_time("abc", 1.0)


# --------------------------------------------------------------------------
# file level
# --------------------------------------------------------------------------
def test_analyze_file_rate_split_and_checks(tmp_path):
    p = tmp_path / "run.h5"
    info = make_run_file(p, rate=-2.8)
    res = analyze_file(str(p), t_split="8T")
    json.dumps(res, allow_nan=False)                 # JSON-serialisable, no NaN
    nm = res["normalisation"]
    assert nm["dP_used"] == pytest.approx(42.603, rel=1e-4)
    assert "42.48" in nm["note"]
    reg = res["regression_full"]
    assert reg["rate_over_dP"] == pytest.approx(-2.8, rel=1e-3)
    assert 0 < reg["one_minus_r2"] < 1e-2
    assert res["regression"]["rate_over_dP"] == reg["rate_over_dP"]
    per = res["per_period"]
    assert per["n_periods"] == 10
    assert per["mean_over_dP"] == pytest.approx(-2.8, rel=2e-3)
    assert per["semi_std_over_dP"] < 0.01
    sp = res["split"]
    assert sp["t_over_T"] == pytest.approx(8.0)
    assert sp["fractions"]["E_Vturb"] == pytest.approx(0.61)
    assert sp["fractions"]["E_N"] == pytest.approx(0.37)
    assert sp["fractions"]["E_V"] == pytest.approx(0.02)
    Ed8 = np.interp(8 * T_PAPER, info["t"], info["E_diss"])
    assert sp["values"]["E_Vturb"] == pytest.approx(0.61 * Ed8, rel=1e-9)
    assert sp["over_dE"]["E_N"] == pytest.approx(0.37 * Ed8 / DE_PAPER, rel=1e-9)
    assert sp["E_N_parts_fraction_of_E_N"]["E_delta"] == pytest.approx(0.30 / 0.37)
    wc = res["weak_compressibility"]
    assert wc["speed_limit"] == pytest.approx(4.0)
    assert wc["pressure_limit"] == pytest.approx(16000.0)
    assert wc["u_max"] == pytest.approx(3.5, rel=1e-3)
    assert wc["u_max_ratio"] == pytest.approx(3.5 / 4.0, rel=1e-3)
    assert wc["p_abs_max"] == pytest.approx(9000.0, rel=1e-3)
    assert wc["p_ratio"] == pytest.approx(9000.0 / 16000.0, rel=1e-3)
    assert wc["ok"] is True
    assert res["probe"]["p_max"] == pytest.approx(7000.0)
    assert res["closure"]["eps_abs_max_over_dE"] == pytest.approx(3e-6)
    fr = res["dt_bounds"]["fractions"]
    assert fr["a"] == pytest.approx(0.25, abs=1e-3) and fr["c"] == pytest.approx(0.75, abs=1e-3)
    assert fr["v"] == 0.0 and fr["delta"] == 0.0
    tb = res["turbulence"]
    assert tb["kM_over_dE"] == pytest.approx(0.7, rel=1e-3)
    assert tb["epsM_over_dP"] == pytest.approx(2.8, rel=1e-3)
    ref = turbulence_scales(0.7 * DE_PAPER / M_PAPER, 2.8 * DP_PAPER / M_PAPER, NU, L, H, H / 50)
    assert tb["H_over_lambda"] == pytest.approx(ref["H_over_lambda"], rel=2e-3)
    rep = format_report(res)
    for key in ("P/ΔP (whole series)", "E_Vturb", "u_max", "first impact t/T",
                "max |eps| / ΔE", "H/λ", "42.48"):
        assert key in rep
    assert json.loads(analyze_file(str(p), json=True))["meta"]["n_samples"] == info["n"]


def test_analyze_file_impacts_and_t_start(tmp_path):
    p = tmp_path / "stairs.h5"
    make_run_file(p, steps=True, per_T=400)
    res = analyze_file(str(p))
    imp = res["impacts"]
    assert imp["n"] == 20
    assert res["first_impact_t_over_T"] == pytest.approx(0.45, abs=0.005)
    assert [e["t_over_T"] for e in imp["events"]] == pytest.approx(
        list(0.45 + 0.5 * np.arange(20)), abs=0.005)
    for e in imp["events"]:
        assert e["dE_over_dE"] == pytest.approx(1.2, rel=0.05)
    # overall rate ≈ −(0.4 + 2·1.2) ΔP = −2.8 ΔP (staircase end effects ~1 %)
    assert res["regression_full"]["rate_over_dP"] == pytest.approx(-2.8, rel=0.03)
    # secant mean over whole periods is exact
    assert res["per_period"]["secant_mean_over_dP"] == pytest.approx(-2.8, rel=1e-3)
    res2 = analyze_file(str(p), t_start="2T", t_split=0.5)
    assert res2["meta"]["t_start_over_T"] == pytest.approx(2.0)
    assert res2["per_period"]["n_periods"] == 8
    assert res2["impacts"]["n"] == 16
    assert res2["split"]["t"] == pytest.approx(0.5)
    assert res2["regression"]["t0"] >= 2 * T_PAPER - 1e-12
    assert res2["regression_full"]["t0"] == 0.0


def test_analyze_file_truncated(tmp_path):
    p = tmp_path / "trunc.h5"
    info = make_run_file(p, lengths={"t": info_len(-3), "E_K": info_len(-7), "p_min": info_len(-1)},
                         status="running")
    res = analyze_file(str(p))
    assert res["meta"]["n_samples"] == info["n"] - 7
    assert any("unequal lengths" in s for s in res["notes"])
    assert any("running" in s for s in res["notes"])
    assert res["regression_full"]["rate_over_dP"] == pytest.approx(-2.8, rel=5e-3)
    # preallocated rows left at zero by a killed run -> valid prefix only
    p2 = tmp_path / "zeros.h5"
    info2 = make_run_file(p2, t_tail_zeros=25)
    res2 = analyze_file(str(p2))
    assert res2["meta"]["n_samples"] == info2["n"] - 25
    assert any("increasing" in s for s in res2["notes"])


def info_len(d, n_periods=10, per_T=400):
    return n_periods * per_T + 1 + d


def test_analyze_file_no_period_and_missing_optional(tmp_path):
    p = tmp_path / "noT.h5"
    make_run_file(p, T=0.0, drop=("E_V", "eps", "dt_bound"))
    res = analyze_file(str(p))
    json.dumps(res, allow_nan=False)
    assert res["per_period"] is None
    assert any("per-period rates skipped" in s for s in res["notes"])
    assert res["split"] is None and res["closure"] is None and res["dt_bounds"] is None
    assert res["regression_full"]["rate_W"] == pytest.approx(-2.8 * DP_PAPER, rel=1e-3)
    assert res["regression_full"]["rate_over_dP"] is None
    assert isinstance(format_report(res), str)
    # times in periods cannot be honoured: ignored with a note, not an error
    res2 = analyze_file(str(p), t_split="8T", t_start="1T")
    assert any("t_split ignored" in s and "no period" in s for s in res2["notes"])
    assert any("t_start ignored" in s for s in res2["notes"])
    with pytest.raises(AnalysisError, match="cannot parse"):
        analyze_file(str(p), t_split="eightT")


def test_analyze_file_errors(tmp_path):
    with pytest.raises(AnalysisError, match="file not found"):
        analyze_file(str(tmp_path / "nope.h5"))
    p = tmp_path / "noE.h5"
    make_run_file(p, drop=("E_diss",))
    with pytest.raises(AnalysisError, match="missing series 'E_diss'"):
        analyze_file(str(p))
    p2 = tmp_path / "short.h5"
    make_run_file(p2, lengths={"t": 2})
    with pytest.raises(AnalysisError, match="too few samples"):
        analyze_file(str(p2))
    p3 = tmp_path / "nogroup.h5"
    with h5py.File(p3, "w") as f:
        f.attrs["code"] = "warpsph"
    with pytest.raises(AnalysisError, match="series"):
        analyze_file(str(p3))


def test_cli_main(tmp_path, capsys):
    p = tmp_path / "run.h5"
    make_run_file(p)
    assert main([str(p), "--json", "--t-split", "8T", "--t-start", "1T"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["split"]["t_over_T"] == pytest.approx(8.0)
    assert out["meta"]["t_start_over_T"] == pytest.approx(1.0)
    assert main([str(p)]) == 0
    assert "mean dissipation rate" in capsys.readouterr().out
    assert main([str(tmp_path / "missing.h5")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_kernel_fill_of_a_lattice_and_of_the_particle_gas():
    """kernel_fill (docs/continuity.md): the Wendland C2 kernel sum of a square lattice with the rest area per
    particle is 1 to the kernel's partition-of-unity error (measured 1.0012 at h = 2Δr; bound 2e-3); a checkerboard
    over the whole tank — half the number density, the "particle gas" — gives 0.5 (measured 0.503, its lattice
    spacing √2 Δr makes the partition error larger; bound 1e-2), and no particle away from the walls gives NaN."""
    dr, L, D = 0.002, 0.1, 0.06
    h = 2 * dr
    g = np.arange(dr / 2, L, dr)
    H = 0.03
    x = np.stack(np.meshgrid(g, np.arange(dr / 2, H, dr)), -1).reshape(-1, 2)
    area = L * H / len(x)
    assert abs(kernel_fill(x, L, D, h, area) - 1.0) < 2e-3
    # every other particle of a lattice over the whole tank: half the number density of the fluid at rest
    full = np.stack(np.meshgrid(g, np.arange(dr / 2, D, dr)), -1).reshape(-1, 2)
    gas = full[(np.arange(len(full)) + (np.arange(len(full)) // len(g))) % 2 == 0]
    assert abs(kernel_fill(gas, L, D, h, dr * dr) - 0.5) < 1e-2
    assert math.isnan(kernel_fill(x[x[:, 1] < h], L, D, h, area))


def test_semi_period_peaks_in_a_periodic_regime():
    """A steady dissipation of 2 ΔP-like units plus one smoothed step of known height per half period at phase 0.8
    (the continuous background that makes detect_impacts find nothing): semi_period_peaks recovers the phase of
    each peak to the smoothing window (T/40 = 0.05 of a half period) and the loss per half period (step +
    background × T/2) to 1e-3 relative."""
    T = 0.2
    t = np.linspace(0.0, 2.0 * T, 8001)
    half = T / 2
    heights = [1.0, 0.7, 1.3, 0.9]
    E = -2.0 * t / T
    for k, hgt in enumerate(heights):
        tk = (k + 0.8) * half
        E = E - hgt * 0.5 * (1.0 + np.tanh((t - tk) / (0.005 * T)))
    ev = semi_period_peaks(t, E, T)
    assert [e["k"] for e in ev] == [0, 1, 2, 3]
    for e, hgt in zip(ev, heights):
        assert abs(e["phase"] - 0.8) < 0.05
        assert e["dE"] == pytest.approx(hgt + 2.0 * half / T, rel=1e-3)
    with pytest.raises(AnalysisError):
        semi_period_peaks(t, E, None)


def test_first_burst_marks_the_onset_of_a_continuous_dissipation():
    """A quiet slab (0.01 ΔP-like units) until t0 = 0.56 T, then a continuous 2.5 units per period with a bump
    per half period — no isolated step, so detect_impacts finds none, as in the runs with shifting — the onset of
    first_burst is t0 to within the smoothing window (T/40), and its first peak lies after t0. A record that
    dissipates nothing is refused."""
    T = 0.2
    t = np.linspace(0.0, 3.0 * T, 12001)
    t0 = 0.56 * T
    ramp = np.clip(t - t0, 0.0, None) / T
    E = -0.01 * t / T - 2.5 * ramp - 0.3 * ramp * (1.0 + np.sin(4.0 * np.pi * t / T)) / 2.0
    assert detect_impacts(t, E, T) == []
    fb = first_burst(t, E, T)
    assert abs(fb["t_onset"] - t0) < T / 40.0
    assert fb["t_peak"] > t0
    assert fb["P_mean"] == pytest.approx((E[0] - E[-1]) / (t[-1] - t[0]))
    with pytest.raises(AnalysisError):
        first_burst(t, 0.01 * t, T)


def test_snapshot_statistics_from_the_fields_the_snapshots_hold(tmp_path):
    """The eddy viscosity's percentiles need only muT_mu in the snapshots (a run that saves x and muT_mu, as the
    long validation runs do, still reports them), and the share of particle-time above c0/10 only u: two frames of
    four particles, μ_T/μ 1…8 (median 4.5, max 8) and two of eight speeds above the 4 m/s limit."""
    p = tmp_path / "snap.h5"
    make_run_file(p)
    with h5py.File(p, "a") as f:
        fr = f.create_group("frames")
        fr["t"] = [0.0, 0.1]
        fr["muT_mu"] = np.arange(1.0, 9.0, dtype=np.float32).reshape(2, 4)
    snap = snapshot_statistics(str(p), 4.0, 16000.0)
    assert snap["muT_mu_p50"] == pytest.approx(4.5) and snap["muT_mu_max"] == pytest.approx(8.0)
    assert "speed_above_limit_fraction" not in snap
    wc = analyze_file(str(p))["weak_compressibility"]
    assert "speed_above_limit_fraction" not in wc
    with h5py.File(p, "a") as f:
        u = np.zeros((2, 4, 2), np.float32)
        u[0, 0, 0], u[1, 3, 1] = 5.0, -4.5
        f["frames"]["u"] = u
    snap = snapshot_statistics(str(p), 4.0, 16000.0)
    assert snap["speed_above_limit_fraction"] == pytest.approx(2 / 8)
    assert snap["muT_mu_p99"] == pytest.approx(np.percentile(np.arange(1.0, 9.0), 99))
