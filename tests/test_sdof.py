"""The tank on a spring (motion.kind = "sdof", docs/sdof.md): the empty tank is the analytic damped oscillator,
a tank with liquid at rest oscillates at √(k/(m_t + M)), the coupled energy budget closes over a violent
release, and bad sdof input gets a one-line error."""
import math

import numpy as np
import pytest
import warp as wp

from _stepping import run_to_end
from warpsph.budget import derive_series
from warpsph.config import CaseError, load_case
from warpsph.kernels import budget, integrate, motion, sdof
from warpsph.model import build_model
from warpsph.recorder import Recorder
from warpsph.solver import RK4_B, RK4_C, SolverDeltaLES
from warpsph.state import State

F0, M_T, Y0 = 6.5, 6.0, 0.01


def _empty_tank(zeta, cycles=10, per_cycle=1000):
    """The solver's tank launches (kernels/sdof.py) with no fluid: the stage sums and the slope F_1 are 0, M = 0.
    Returns t, y, E_tank, W_damper at every step."""
    w0 = 2 * math.pi * F0
    k = M_T * w0 * w0
    sp = sdof.SDOFParams()
    sp.m, sp.k, sp.c, sp.M, sp.g, sp.E0 = (wp.float64(v) for v in (M_T, k, 2 * zeta * math.sqrt(k * M_T), 0, 9.81, 0))
    base = motion.MotionParams()
    base.kind = 0
    for name in ("table_t", "table_y", "table_v", "table_a"):
        setattr(base, name, wp.zeros(1, dtype=wp.float64, device="cpu"))
    tank = wp.array([Y0, 0.0, 0.0, 0.0, Y0, 0.0], dtype=wp.float64, device="cpu")
    kin = wp.zeros((4, sdof.N_KIN), dtype=wp.float64, device="cpu")
    sums = wp.zeros((4, budget.N_SUM), dtype=wp.float64, device="cpu")
    slope = wp.zeros((4, 1), dtype=wp.float64, device="cpu")
    t = wp.zeros(1, dtype=wp.float64, device="cpu")
    dt = wp.full(1, 1.0 / (F0 * per_cycle), dtype=wp.float64, device="cpu")
    step = wp.zeros(1, dtype=int, device="cpu")
    work = wp.zeros(budget.N_WORK, dtype=wp.float64, device="cpu")
    out = []
    for _ in range(cycles * per_cycle + 1):
        for s in range(4):
            wp.launch(sdof.tank_stage_kinematics, 1, inputs=[base, sp, t, dt, wp.float64(RK4_C[s]), s, tank, kin])
            wp.launch(sdof.tank_solve, 1, inputs=[sp, sums, slope, s, kin])
            wp.launch(sdof.tank_finish, 1, inputs=[sp, sums, s, kin])
            if s == 0:
                k0 = kin.numpy()[0]
                out.append((t.numpy()[0], k0[1], k0[9], work.numpy()[budget.WORK_COLUMNS.index("W_damper")]))
            wp.launch(budget.accumulate_work, (1, budget.N_WORK),  # (members, work columns)
                      inputs=[sums, kin, s, wp.float64(RK4_B[s]), wp.float64(9.81), dt, work])
            c_next = RK4_C[s + 1] if s < 3 else 0.0
            wp.launch(sdof.tank_rk4_stage, 1, inputs=[tank, kin, s, dt, wp.float64(RK4_B[s]), wp.float64(c_next),
                                                      int(s == 0), int(s == 3)])
        wp.launch(integrate.advance_clock, 1, inputs=[t, dt, step])
    return (np.array(c) for c in zip(*out))


@pytest.mark.parametrize("zeta", [0.0, 0.02])
def test_empty_tank_is_the_analytic_oscillator(zeta):
    """y(t) = e^{−ζω0 t}(y0 cos ω_d t + ζω0 y0/ω_d sin ω_d t) to 1e-6 y0 over 10 cycles (frequency and decrement
    both); the damper's work closes the tank's energy, and ζ = 0 keeps it to the RK4 truncation, 1e-10."""
    t, y, E, Wd = _empty_tank(zeta)
    w0 = 2 * math.pi * F0
    wd = w0 * math.sqrt(1 - zeta * zeta)
    exact = np.exp(-zeta * w0 * t) * Y0 * (np.cos(wd * t) + zeta * w0 / wd * np.sin(wd * t))
    print(f"zeta {zeta}: max|y - exact|/y0 {np.max(np.abs(y - exact)) / Y0:.2e}, "
          f"energy closure {np.max(np.abs(E - E[0] - Wd)) / E[0]:.2e}")
    assert np.max(np.abs(y - exact)) < 1e-6 * Y0
    assert np.max(np.abs(E - E[0] - Wd)) < 1e-10 * E[0]
    if zeta > 0:
        assert Wd[-1] < -0.9 * E[0]  # 10 cycles at ζ = 0.02 take 1 − e^{−2·0.02·2π·10} = 92 % of the energy


def _run(case):
    return run_to_end(case, ring=100000)


def test_small_amplitude_frequency_is_that_of_the_loaded_tank():
    """y0 = 0.5 mm (peak acceleration 0.06 g): the liquid moves with the tank, which oscillates at
    f = √(k/(m_t + M))/2π, within 1 %; the half period from the first minimum of y."""
    case = load_case("slowd_release", overrides={"numerics.N": 12, "properties.c0": 20.0, "motion.y0": 5e-4,
                                                 "run.t_end": 0.11})
    m, sol, s = _run(case)
    f = math.sqrt(case.motion.k_spring / (M_T + float(m.sdof.M))) / (2 * math.pi)
    i = int(np.argmin(s["y_tank"]))
    a, b, _ = np.polyfit(s["t"][i - 3:i + 4], s["y_tank"][i - 3:i + 4], 2)
    f_num = 1.0 / (2 * (-b / (2 * a)))
    print(f"f_num {f_num:.5f} Hz, f {f:.5f} Hz, ratio - 1 = {f_num / f - 1:.2e}, "
          f"max|a| {np.max(np.abs(s['a_tank'])) / case.properties.g:.3f} g")
    assert np.max(np.abs(s["a_tank"])) < 0.1 * case.properties.g
    assert abs(f_num / f - 1) < 0.01


def test_violent_release_closes_the_coupled_budget():
    """N = 25, y0 = 12 mm: the tank falls faster than g (the liquid leaves the bottom) and comes back; the coupled
    system's closure max |ε_sdof| < 1e-3 of the initial spring energy ½ k y0², and the tank equation holds at the
    solved a to float32 round-off of its forces (the fluid's force is affine in a_tank, solved, not lagged)."""
    case = load_case("slowd_release", overrides={"numerics.N": 25, "properties.c0": 20.0, "run.t_end": 0.08})
    m, sol, s = _run(case)
    k, y0, g = case.motion.k_spring, case.motion.y0, case.properties.g
    scale = k * np.abs(s["y_tank"]) + float(m.sdof.M) * g + M_T * np.abs(s["a_tank"])
    print(f"min a {np.min(s['a_tank']) / g:.3f} g, min y {np.min(s['y_tank']) / y0:.3f} y0, max|eps_sdof| "
          f"{np.max(np.abs(s['eps_sdof'])) / (0.5 * k * y0 * y0):.3e} E_s0, max|eps| {np.max(np.abs(s['eps'])):.3e}, "
          f"residual {np.max(np.abs(s['tank_residual']) / scale):.3e}, W_ext(end) {s['W_ext'][-1]:.4f} J/m")
    assert np.min(s["a_tank"]) < -1.5 * g and np.min(s["y_tank"]) < -0.5 * y0
    assert np.max(np.abs(s["eps_sdof"])) < 1e-3 * 0.5 * k * y0 * y0
    assert np.max(np.abs(s["tank_residual"]) / scale) < 1e-5
    assert np.max(np.abs(sol.kin.numpy()[:, 8])) < 1e-5 * float(np.max(scale))  # every stage of the last step


@pytest.mark.parametrize("ov, field", [
    ({"motion.stiffness": 0.0}, "motion.stiffness"),
    ({"motion.tank_mass": -1.0}, "motion.tank_mass"),
    ({"motion.damping_ratio": -0.1}, "motion.damping_ratio"),
    ({"motion.stiffness": 1e4, "motion.natural_frequency": 6.5}, "motion.natural_frequency"),
    ({"motion.damping": 1.0, "motion.damping_ratio": 0.1}, "motion.damping"),
    ({"motion.natural_frequency": None}, "motion.stiffness"),
    ({"numerics.scheme": "les-sph"}, "numerics.scheme"),
    ({"numerics.wall_tension": False}, "numerics.wall_tension"),
    ({"numerics.ale_terms": "gradient"}, "numerics.ale_terms"),
])
def test_bad_sdof_input_is_one_line_naming_the_field(ov, field):
    with pytest.raises(CaseError) as e:
        load_case("slowd_release", overrides=ov)
    msg = str(e.value)
    assert field in msg and "\n" not in msg


def test_damping_analysis_recovers_a_known_decrement():
    """sdof_damping on the free decay from rest y = e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t) (ζ = 0.03), sampled at
    ω_d Δt = 0.05: ζ_eq, the frequency and the amplitude of every cycle to 1e-4, and ΔW over a cycle / ½ k y² =
    1 − e^{−2δ} for W = the oscillator's loss."""
    from warpsph.analysis import sdof_damping

    zeta, w = 0.03, 2 * math.pi * 5.0
    wd = w * math.sqrt(1 - zeta ** 2)
    t = np.arange(0.0, 2.0, 0.05 / wd)
    y = np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))  # released from rest at y = 1
    v = np.gradient(y, t)
    k = w * w  # unit mass: the energy ½ v² + ½ k y² lost is the work the "liquid" took
    W = (0.5 * k * y[0] ** 2) - (0.5 * v * v + 0.5 * k * y * y)
    res = sdof_damping(t, y, W, k)
    c = res["cycles"]
    assert res["n_cycles"] >= 9 and res["envelope"]["t_max"][0] == 0.0  # the release counts
    assert np.max(np.abs(np.array(c["zeta_eq"]) / zeta - 1)) < 1e-4
    assert np.max(np.abs(np.array(c["frequency"]) * 2 * math.pi / wd - 1)) < 1e-4
    d = 2 * math.pi * zeta / math.sqrt(1 - zeta ** 2)
    assert np.max(np.abs(np.array(c["W_liquid_over_E"]) / (1 - math.exp(-2 * d)) - 1)) < 1e-2


def test_a_checkpointed_state_continues_the_tank_bit_for_bit():
    """The tank's state is part of State (its checkpoint): a state reloaded from to_numpy after 4 steps continues
    exactly as the one stepped on."""
    case = load_case("slowd_release", overrides={"numerics.N": 12, "run.t_end": 0.01})
    m = build_model(case, "cpu")
    a = State(m)
    sa = SolverDeltaLES(m)
    for _ in range(4):
        sa.step(a)
    b = State(m)
    b.load_numpy(a.to_numpy())
    sb = SolverDeltaLES(m)
    for _ in range(3):
        sa.step(a)
        sb.step(b)
    assert a.tank.numpy()[0] != case.motion.y0
    assert np.array_equal(a.tank.numpy(), b.tank.numpy()) and np.array_equal(a.x.numpy(), b.x.numpy())


def test_base_excitation_work_closes_the_budget():
    """Harmonic base (A = 3 mm, 5 Hz), ζ = 0.05, from the settled state (run.settle_time), N = 12, 0.1 s: the
    base's work W_base and the damper's W_damper enter the coupled closure, max |ε_sdof| < 1e-5 W_base."""
    case = load_case("slowd_release", overrides={
        "numerics.N": 12, "properties.c0": 20.0, "motion.y0": 0.0, "motion.base": "harmonic",
        "motion.amplitude": 0.003, "motion.frequency": 5.0, "motion.damping_ratio": 0.05, "run.t_end": 0.1,
        "run.settle_time": 0.01})
    from warpsph.settle import settle

    m = build_model(case, "cpu")
    st = State(m)
    settle(m, st)
    sol, rec = SolverDeltaLES(m, t_end=case.run_end_time), Recorder(m, ring_capacity=100000)
    while float(st.t.numpy()[0]) < case.run_end_time * (1 - 1e-12):
        for _ in range(50):
            sol.step(st, recorder=rec)
    sol.evaluate(st, rec)
    s = derive_series(rec.read_series(), case.properties.g)
    print(f"W_base {s['W_base'][-1]:.4f} J/m, W_damper {s['W_damper'][-1]:.4g} J/m, "
          f"max|eps_sdof| {np.max(np.abs(s['eps_sdof'])):.3e} J/m")
    assert s["y_base"][-1] == pytest.approx(0.006, rel=1e-9)  # y_b = A (1 − cos ωt) at t = 0.1 s = T/2
    assert s["W_base"][-1] > 0.1 and s["W_damper"][-1] < 0.0
    assert np.max(np.abs(s["eps_sdof"])) < 1e-5 * s["W_base"][-1]


def test_a_checkpoint_written_before_the_tank_on_a_spring_loads():
    """A heave checkpoint without `tank` and with the 13 works of before W_damper, W_base resumes: the tank is 0, the
    new works are 0, the old ones kept."""
    case = load_case("heave_tank", overrides={"numerics.N": 12})
    m = build_model(case, "cpu")
    old = State(m).to_numpy()
    del old["tank"]
    old["work"] = np.arange(1.0, 14.0)
    st = State(m)
    st.load_numpy(old)
    assert np.array_equal(st.work.numpy(), np.r_[np.arange(1.0, 14.0), 0.0, 0.0])
    assert not np.any(st.tank.numpy())
