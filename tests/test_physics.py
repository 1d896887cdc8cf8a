"""Short physics runs on the CPU against analytic values: hydrostatics at rest and under a constant
20 g tank acceleration, the violent heave at N = 25 up to the first roof impact, and whether the heave's fluid
stays a fluid over 4 T at N = 12 (with and without particle shifting; docs/continuity.md)."""
import numpy as np
import pytest

from warpsph.analysis import bottom_contact, covered_fraction, impact_recoil, kernel_fill
from warpsph.ballistic import ballistic_closed_form
from warpsph.budget import derive_series
from warpsph.config import load_case
from warpsph.model import build_model
from warpsph.settle import settle
from warpsph.recorder import Recorder
from warpsph.solver import SolverDeltaLES
from warpsph.state import State


def _run(case, device, t_end, ring=200000, every=None, batch=100):
    """Step to t_end in batches of `batch` steps; `every(sol, st)` is called after each batch."""
    m = build_model(case, device)
    st = State(m)
    settle(m, st)  # run.settle_time (0: nothing), as warpsph run does before t = 0
    sol, rec = SolverDeltaLES(m, t_end=t_end), Recorder(m, ring_capacity=ring)
    rows = []
    while float(st.t.numpy()[0]) < t_end * (1 - 1e-12):
        for _ in range(batch):
            sol.step(st, recorder=rec)
        r = rec.read_series()
        if r is not None:
            rows.append(r)
        if every is not None:
            every(sol, st)
    sol.evaluate(st, rec)
    rows.append(rec.read_series())
    allr = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
    return m, st, sol, derive_series(allr, case.properties.g)


def _bottom_pressure(sol, st, m):
    """Pressure at y = 0 by a least-squares line p(y) through the central third of the column."""
    f = sol.fields(st)
    x, y, p = f["x"][:, 0], f["x"][:, 1], f["p"]
    L = m.case.tank.L
    k = (x > L / 3) & (x < 2 * L / 3) & (y < 0.8 * m.case.fluid.fill_height)
    a, b = np.polyfit(y[k], p[k], 1)
    return b


def _inside(st, m, tol=0.0):
    x = st.x.numpy()[: m.n_fluid]
    L, D = m.case.tank.L, m.case.tank.D
    return bool(np.all((x[:, 0] >= -tol) & (x[:, 0] <= L + tol) & (x[:, 1] >= -tol) & (x[:, 1] <= D + tol)))


@pytest.mark.slow
def test_hydrostatic_rest(device, case_file):
    """20 layers at rest for 0.5 s: p(y=0) within 1 % of ρ0 g H, small spurious currents, nobody leaves the tank."""
    case = load_case(case_file("hydrostatic_tank"), overrides={"numerics.N": 20, "run.t_end": 0.5})
    interior = []

    def interior_max(sol, st):
        f = sol.fields(st)
        interior.append((float(np.linalg.norm(f["u"], axis=1)[f["fs"] == 0].max()), float(st.t.numpy()[0])))

    m, st, sol, ser = _run(case, device, 0.5, every=interior_max)
    H, g, rho0 = case.fluid.fill_height, case.properties.g, case.properties.rho0
    pb = _bottom_pressure(sol, st, m)
    assert abs(pb - rho0 * g * H) < 0.01 * rho0 * g * H
    # The bound, max |u| < 0.5 % √(gH), on every particle over the whole run (the series maximum) and on
    # the interior (fs = 0) sampled every 100 steps (with β = 1/2 both fail: 2.6 % at 0.45 s).
    # The hydrostatic case settles the lattice for 0.2 s before t = 0 (run.settle_time, warpsph/settle.py: without
    # it the free surface's start-up transient reaches 2.4 %) and caps the shifting at β = 1/16 of the velocity
    # differences (numerics.shifting_cap: with the paper's β = 1/2 a current grows ~2× per 0.15 s, 2.7 % at 0.5 s,
    # settled or not). docs/continuity.md. Measured (CPU, 2026-12-12): series max 0.31 %, interior at most
    # 0.30 %, all particles 0.28 % at 0.5 s.
    f = sol.fields(st)
    speed = np.linalg.norm(f["u"], axis=1)
    c = np.sqrt(g * H)
    u_in, t_in = max(interior)
    print(f"max |u|/sqrt(gH): interior over the run {u_in / c:.4f} (t = {t_in:.3f} s), at 0.5 s "
          f"{speed[f['fs'] == 0].max() / c:.4f}; all at 0.5 s {speed.max() / c:.4f}, series max {ser['u_max'].max() / c:.4f}")
    print(" ".join(f"{t:.2f}:{u / c * 100:.2f}" for u, t in interior))
    assert u_in < 0.005 * c
    assert speed.max() < 0.005 * c
    assert ser["u_max"].max() < 0.005 * c
    assert _inside(st, m)
    # energy: the tank at rest dissipates less than 1e-4 ΔE over 0.5 s, and the budget closes; ΔE is the
    # paper's normaliser ρ0 L H g 2A = 6.086 J/m (the hydrostatic case has no amplitude of its own)
    dE = 1000.0 * 0.1 * 0.03 * 9.81 * 2 * 0.1034
    assert abs(ser["E_diss"][-1]) < 1e-4 * dE
    assert np.abs(ser["eps"]).max() < 1e-6 * dE


@pytest.mark.slow
def test_constant_acceleration_20g(device, heave_case):
    """Tank accelerated at a = 20 g for 0.1 s: p(y=0) within 2 % of ρ0 (g + a) H."""
    a = 20 * 9.81
    case = heave_case(**{"numerics.N": 20, "motion.kind": "constant", "motion.acceleration": a,
                         "motion.amplitude": None, "motion.frequency": None, "fluid.meniscus_height": 0.0,
                         "run.periods": None, "run.t_end": 0.1})
    m, st, sol, ser = _run(case, device, 0.1)
    H, g, rho0 = case.fluid.fill_height, case.properties.g, case.properties.rho0
    pb = _bottom_pressure(sol, st, m)
    assert abs(pb - rho0 * (g + a) * H) < 0.02 * rho0 * (g + a) * H
    assert _inside(st, m)
    # the exact global force of the tank on the fluid F_y = Σ m dv̂/dt + M (g + a) ≈ M (g + a) at rest
    M = m.total_mass
    assert abs(ser["F_y"][-1] - M * (g + a)) < 0.02 * M * (g + a)


def _heave(heave_case, device, wall, periods=0.75, N=25):
    case = heave_case(**{"numerics.N": N, "run.periods": periods, "numerics.wall": wall})
    T = case.motion.period
    m = build_model(case, device)
    st = State(m)
    sol, rec = SolverDeltaLES(m, t_end=periods * T), Recorder(m, ring_capacity=200000)
    D, dr = case.tank.D, case.dr
    t_hit = None
    rows = []
    finite = True
    while float(st.t.numpy()[0]) < periods * T * (1 - 1e-12):
        for _ in range(10):
            sol.step(st, recorder=rec)
        x = st.x.numpy()[: m.n_fluid]
        finite &= bool(np.all(np.isfinite(x)))
        if not finite:
            break
        if t_hit is None and x[:, 1].max() > D - dr:  # a fluid particle within one spacing of the roof
            t_hit = float(st.t.numpy()[0]) / T
        r = rec.read_series()
        if r is not None:
            rows.append(r)
    allr = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
    return case, m, st, derive_series(allr, case.properties.g), t_hit, finite


@pytest.fixture(scope="module")
def heave_run(heave_case):
    """The paper's case (free-slip) at N = 25 over one period (checked: the closure over one
    period, the roof impact within 0.75 T), shared by the tests below (one ~2 min CPU run)."""
    return _heave(heave_case, "cpu", "free-slip", periods=1.0)


@pytest.mark.slow
def test_heave_N25_finite_and_jets_hit_the_roof(heave_run):
    case, m, st, ser, t_hit, finite = heave_run
    assert finite and np.all(np.isfinite(ser["E_K"]))
    assert t_hit is not None and 0.3 < t_hit < 0.75
    print(f"first roof contact at t/T = {t_hit:.3f} (paper: 0.56 at N = 200)")


@pytest.mark.slow
def test_heave_N25_keeps_particles_inside(heave_run):
    """Through the first roof impact and the bottom impact (1 T) no fluid particle gets past the first
    dummy layer (Δr/2 beyond the wall line). Before the wall clip of the shifting (docs/walls.md) films on the
    side walls went 0.87 Δr past the wall line at t/T ≈ 0.55; measured now: < 0.41 Δr over 1 T."""
    case, m, st, ser, t_hit, finite = heave_run
    assert ser["pen_max"].max() < 0.5 and _inside(st, m, tol=0.5 * case.dr)


@pytest.mark.slow
def test_energy_budget_closes_on_violent_heave(heave_run):
    """The energy budget: closure ε < 1e-3 ΔE, R_FF at round-off, frame identity (29) to 1e-9, dissipative signs."""
    case, m, st, ser, t_hit, finite = heave_run
    dE = case.dE
    assert np.abs(ser["eps"]).max() < 1e-3 * dE
    assert np.all(np.abs(ser["R_FF"]) <= 1e-5 * ser["R_FF_abs"] + 1e-12)
    rel = np.abs(ser["E_M_inertial"] - ser["E_M_inertial_direct"]) / np.abs(ser["E_M_inertial_direct"])
    assert rel.max() < 1e-9
    assert np.all(ser["P_V"] <= 0.0) and np.all(ser["P_Vturb"] <= 0.0)
    assert ser["P_delta"].mean() <= 0.0
    # the two readings of E_diss agree: (42) from the powers and (28) from the energies, up to the closure
    assert np.abs(ser["E_diss"] - ser["E_diss_28"] - (ser["E_diss"] - ser["E_diss_28"])[0]).max() < 1e-3 * dE
    # something was dissipated by the impacts, and it is a sizeable fraction of ΔE
    assert ser["E_diss"][-1] < -0.05 * dE


def _largest_drop(ser, T, window):
    """The largest fall of E_diss (28) over any `window` (periods) of the series, and the time (t/T) it ends."""
    t, e = ser["t"] / T, ser["E_diss_28"]
    j = np.searchsorted(t, t - window)  # for each row, the first row within `window` before it
    drop = e[j] - e
    k = int(np.argmax(drop))
    return float(drop[k]), float(t[k])


@pytest.mark.slow
def test_les_sph_cavitates_then_loses_energy_at_a_flat_roof_impact(case_file, heave_run):
    """The les-sph comparison (paper §VII.B, Fig. 5–8): the classical scheme as shipped (cases/heave_tank_les_sph.toml: les-sph
    with Monaghan's artificial viscosity α = 0.1, the classical smoothing length h = 1.3Δr, Tait's EOS and the
    default walls, which hold tension) keeps the fluid on the bottom in tension until it cavitates numerically and
    separates; the slab then hits the roof flat and E_diss (28) falls at once, like the 1D model's first step
    (2.28 ΔE). δ-LES-SPH (the module's N = 25 run) keeps the fluid together and shows no such step. Measured
    2026-12-13 at N = 25 over 0.7 T (docs/les_sph.md): half the bottom bare at 0.393 T, p_min −30 kPa
    (the physical suction ρ(ω²A − g)H ≈ 6 kPa); the slab at the roof at 0.483 T with 2.93 m/s; largest 0.05 T fall
    of E_diss (28) 1.44 ΔE (at 0.532 T), −1.42 / −1.96 ΔE at 0.52 / 0.7 T; closure 0.156 ΔE (linear EOS:
    the same times, −1.41 ΔE at 0.52 T, 0.12 ΔE). With h = 2Δr the same N = 25 run separated at
    0.45–0.50 T and hit the roof at 0.60 T; the paper (N = 200): 0.385 and 0.462 T. δ-LES-SPH: largest 0.05 T fall
    0.34 ΔE, at 0.655 T (docs/les_sph.md)."""
    case = load_case(case_file("heave_tank_les_sph"), overrides={"numerics.N": 25, "run.periods": 0.7})
    assert case.h == pytest.approx(1.3 * case.dr)
    T, L, dr = case.motion.period, case.tank.L, case.dr
    samples = []

    def sample(sol, st):
        f = sol.fields(st)
        samples.append((float(st.t.numpy()[0]) / T, *bottom_contact(f["x"], L, dr), float(f["p"].min())))

    m, _, _, ser = _run(case, "cpu", case.run_end_time, every=sample, batch=20)
    tt, cov, _, p_min = (np.array(c) for c in zip(*samples))
    assert cov[tt <= 0.33].min() >= 0.9  # held to the bottom through the first part of the tension phase
    t_sep = tt[np.argmax(cov < 0.5)]  # half the bottom bare (paper: the fluid separates at 0.385 T)
    print(f"les-sph: half the bottom bare at t/T = {t_sep:.3f}, p_min {p_min[(tt > 0.3) & (tt < 0.48)].min():.0f} Pa")
    assert 0.36 < t_sep < 0.44
    assert cov[(tt >= 0.45) & (tt <= 0.6)].max() < 0.3  # and lifted off
    assert p_min[(tt > 0.3) & (tt < 0.48)].min() < -10000.0  # in tension beyond the physical suction (~6 kPa)
    drop, t_drop = _largest_drop(ser, T, 0.05)
    print(f"les-sph: largest E_diss fall in 0.05 T {drop / case.dE:.2f} dE at t/T = {t_drop:.3f}")
    assert drop > 1.0 * case.dE and 0.45 < t_drop < 0.6  # the flat impact: a sudden, lasting loss
    assert ser["E_diss_28"][-1] < -1.5 * case.dE  # lasting: no elastic rebound gives it back by 0.7 T
    print(f"les-sph: E_diss (28) at 0.52 / 0.7 T {np.interp(0.52 * T, ser['t'], ser['E_diss_28']) / case.dE:.2f} / "
          f"{ser['E_diss_28'][-1] / case.dE:.2f} dE, closure {np.abs(ser['eps']).max() / case.dE:.3f} dE")
    assert np.abs(ser["eps"]).max() < 0.2 * case.dE
    # the slab reaches the roof near the paper's time (0.462 T at N = 200; 0.60 T at N = 25 with h = 2Δr) at about
    # the 1D model's relative speed ωA(1 − cos θ) = 0.669 ωA (3.04 m/s; measured 2.93 here), then recoils
    # (e = 0.55 here, 0.44 / 0.42 at N = 50 / 100; 0.69–0.76 at N = 50–200 with h = 2Δr: docs/les_sph.md)
    mo, fl = case.motion, case.fluid
    v_1d = ballistic_closed_form(mo.A, mo.omega, case.tank.D, fl.fill_height, L=L).v_rel[0]
    w = (ser["t"] > 0.4 * T) & (ser["t"] < 0.7 * T)
    r = impact_recoil(ser["t"][w] / T, ser["Mv_G"][w], m.total_mass)
    print(f"les-sph: slab at the roof {r['approach']:.2f} m/s at t/T = {r['t_approach']:.3f} (1D model {v_1d:.2f}), "
          f"recoil {r['recoil']:.2f} m/s, e = {r['e']:.2f}")
    assert 0.85 * v_1d < r["approach"] < 1.05 * v_1d
    assert 0.45 < r["t_approach"] < 0.52
    _, _, _, ser_d, _, _ = heave_run
    drop_d, t_d = _largest_drop(ser_d, T, 0.05)
    print(f"delta-les-sph: largest E_diss fall in 0.05 T {drop_d / case.dE:.2f} dE at t/T = {t_d:.3f}")
    assert drop_d < 0.5 * case.dE


def _coherence_run(heave_case, periods=4.0, **ov):
    """Heave at N = 12 (80–110 s over 4 T on one CPU core): at the end, the covered fraction of the tank (4Δr cells
    holding a particle; 0.5 = H/D for the fluid at rest) and the kernel fill (median Σ_j W_ij L H/n away from the
    walls: 1 for a coherent fluid, 0.5 for the particle gas), the wall work E_B/ΔE, the closure max|ε|/ΔE and the
    mean dissipation rate over 1 T to the end (after the first roof and bottom impacts) in ΔP."""
    case = heave_case(**{"numerics.N": 12, "run.periods": periods, **ov})
    m, st, sol, ser = _run(case, "cpu", case.run_end_time)
    L, D, dr, T = case.tank.L, case.tank.D, case.dr, case.motion.period
    x = st.x.numpy()[: m.n_fluid]
    covered = covered_fraction(x, L, D, dr)
    fill = kernel_fill(x, L, D, case.h, L * case.fluid.fill_height / m.n_fluid)
    i1 = np.searchsorted(ser["t"], 1.0 * T)
    rate = (ser["E_diss"][-1] - ser["E_diss"][i1]) / (ser["t"][-1] - ser["t"][i1]) / case.dP
    return covered, fill, ser["E_B"][-1] / case.dE, np.abs(ser["eps"]).max() / case.dE, rate


@pytest.mark.slow
def test_heave_without_shifting_stays_a_fluid_and_dissipates_steadily(heave_case):
    """docs/continuity.md: without particle shifting the fragmented fluid stays a fluid over 4 T — it never
    covers the tank (measured 2026-12-12: 0.68 at 4 T, ≤ 0.75 throughout; kernel fill 0.98), the fixed walls take
    energy out (E_B −0.93 ΔE) and the dissipation goes on at a steady rate (−2.64 ΔP over 1–4 T), between zero and
    the 1D inelastic model's −4.57 ΔP, which loses all the relative kinetic energy at every impact (the upper
    bound)."""
    covered, fill, e_b, eps, rate = _coherence_run(heave_case, **{"numerics.shifting": False})
    assert covered < 0.85 and fill > 0.9
    assert e_b < 0.0
    assert eps < 1e-3
    assert -4.6 < rate < -1.5


@pytest.mark.slow
def test_heave_with_shifting_stays_a_fluid(heave_case):
    """The scheme as it runs by default: shifting with the transport continuity (docs/continuity.md). The
    fluid stays a fluid over 4 T (measured 2026-12-12: covered 0.73, kernel fill 0.97 at 4 T) and dissipates at a
    steady rate (−3.09 ΔP over 1–4 T at this coarse N, within the same physical bounds as above). The closure bound
    is 1.5e-3 ΔE over the 4 T (measured 7.5e-4): the shifting power is larger now that the shifting moves mass, and
    ε (the RK4 quadrature error of the budget, not a round-off) grows with it; per period it stays under the
    spec's 1e-3 ΔE. E_B is not bounded here: at N = 12 it ends at +0.8 ΔE, at N = 25 at −0.70 ΔE (docs)."""
    covered, fill, e_b, eps, rate = _coherence_run(heave_case)
    assert eps < 1.5e-3
    assert covered < 0.85 and fill > 0.9
    assert -4.6 < rate < -1.5


@pytest.mark.slow
def test_shifting_without_transport_continuity_turns_the_fluid_into_a_gas(heave_case):
    """The defect the transport continuity removes, kept as a check of the diagnosis and of the measure: with
    numerics.ale_terms = "none" (the shifting moves particles, the densities do not follow) the particles spread
    over the tank at a falling number density — measured 2026-12-12 at N = 12: kernel fill 0.66 at 3 T (0.52 at
    4 T) with every density within a few per cent of ρ0. Bound: fill < 0.8 at 3 T."""
    covered, fill, e_b, eps, rate = _coherence_run(heave_case, periods=3.0, **{"numerics.ale_terms": "none"})
    assert eps < 1e-3
    assert fill < 0.8
