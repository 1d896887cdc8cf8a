"""The tank at rest with the heave case's own numerics (docs/initial_state.md).

The heave case (cases/heave_tank.toml: β = 1/2, flagged free surface, transport continuity, wall clip 4Δr) with
the tank held still (motion "none"), a flat surface (no menisci) and no settling.
"""
import numpy as np
import pytest

from warpsph.model import build_model
from warpsph.solver import SolverDeltaLES
from warpsph.state import State

REST = {"motion.kind": "none", "fluid.meniscus_height": 0.0, "run.settle_time": 0.0}
# The largest speed of any particle over the run that the heave's numerics hold at rest, in √(gH); the aim
# is 0.005 (docs/initial_state.md says which sources are left)
RUN_BOUND = 0.05
# the same with the wetted dummies (numerics.wall_dummies = "wetted", an option: docs/walls.md)
RUN_BOUND_WETTED = 0.02


def _rest_case(heave_case, N, t_end, **extra):
    return heave_case(**{"numerics.N": N, "run.t_end": t_end, **REST, **extra})


def _run_max(device, case, t_from=0.0, wall_gap=0.0):
    """The largest speed of any particle over the run in √(gH), every 10 steps; from t_from on and beyond
    wall_gap of the lateral walls if given."""
    m = build_model(case, device)
    st = State(m)
    sol = SolverDeltaLES(m, t_end=case.run_end_time)
    c = np.sqrt(case.properties.g * case.fluid.fill_height)
    worst, t_worst = 0.0, 0.0
    while float(st.t.numpy()[0]) < case.run_end_time * (1.0 - 1e-12):
        for _ in range(10):
            sol.step(st)
        u, x = st.u.numpy()[: m.n_fluid], st.x.numpy()[: m.n_fluid, 0]
        u = u[(x > wall_gap) & (x < case.tank.L - wall_gap)]
        s = float(np.sqrt((u * u).sum(axis=1)).max()) / c
        if s > worst and float(st.t.numpy()[0]) >= t_from:
            worst, t_worst = s, float(st.t.numpy()[0])
    print(f"largest speed of any particle from {t_from} s on {worst * 100:.2f} % sqrt(gH) at t = {t_worst:.3f} s")
    return worst


def _start_accelerations(case, device):
    m = build_model(case, device)
    st = State(m)
    sol = SolverDeltaLES(m, t_end=case.run_end_time)
    sol.evaluate(st)
    f = sol.fields(st)
    return f["x"], f["dudt"], case.properties.g


def test_rest_start_is_the_discrete_equilibrium(device, heave_case):
    """Away from the lateral walls the first evaluation of the scheme on the initial state is in balance: the
    initial pressure is the discrete equilibrium (warpsph/initial_state.py), not the continuous hydrostatics,
    whose top three layers start −0.16 / +0.12 / +0.04 g out of balance. Measured (CPU, N = 12, 2026-12-18):
    largest |du/dt| beyond 8Δr of the lateral walls 0.0004 g (hydrostatic start 0.16 g)."""
    case = _rest_case(heave_case, 12, 0.1)
    x, a, g = _start_accelerations(case, device)
    bulk = (x[:, 0] > 8 * case.dr) & (x[:, 0] < case.tank.L - 8 * case.dr)
    worst = float(np.linalg.norm(a[bulk], axis=1).max()) / g
    print(f"largest start-up acceleration away from the lateral walls {worst:.2e} g")
    assert worst < 2e-3
    # what remains is at the lateral walls' top columns (the wall-surface corners, docs/initial_state.md)
    assert float(np.linalg.norm(a, axis=1).max()) / g < 0.1


def test_rest_corner_with_wetted_dummies(device, heave_case):
    """The wall-surface corner at the start: with every dummy whole (numerics.wall_dummies = "all") the dummies
    beside the wall above the free surface push the top particle next to the wall away from it and down; with
    the wetted dummies (kernels/boundary.py dummy_wetness) those drop out. Measured (CPU, N = 12, 2026-12-18):
    largest |du/dt| anywhere 0.0225 g with "wetted", 0.0728 g with "all" (N = 16: 0.023 / 0.072 g)."""
    worst = {}
    for mode in ("all", "wetted"):
        case = _rest_case(heave_case, 12, 0.1, **{"numerics.wall_dummies": mode})
        x, a, g = _start_accelerations(case, device)
        worst[mode] = float(np.linalg.norm(a, axis=1).max()) / g
    print(f"largest start-up acceleration: all dummies {worst['all']:.4f} g, wetted {worst['wetted']:.4f} g")
    assert worst["all"] > 0.05
    assert worst["wetted"] < 0.03


@pytest.mark.slow
def test_rest_holds_with_the_heave_numerics(device, heave_case):
    """Every particle's speed over 0.5 s at N = 12, in √(gH), sampled every 10 steps.

    The bound the project aims at is 0.5 %; the scheme does not meet it yet: the wall-surface corners are not in
    balance under any initial pressure on the lattice (their discrete equilibrium sits ~0.15–0.2 Δr off the
    lattice) and start a current of 3–4 % in the first 0.05 s, and the shifting with β = 1/2 keeps a current of
    1–2 % going (docs/initial_state.md). The test holds the level reached, RUN_BOUND = 5 % (measured CPU,
    2026-12-18: 4.12 % at t = 0.054 s, a wall-surface corner), so a new source or a growing current fails it."""
    worst = _run_max(device, _rest_case(heave_case, 12, 0.5))
    assert worst < RUN_BOUND



@pytest.mark.slow
def test_rest_holds_with_wetted_dummies(device, heave_case):
    """As above with numerics.wall_dummies = "wetted" (docs/walls.md): the corner transient is a third, so the run's
    largest speed is that of the shifting's current. RUN_BOUND_WETTED holds the level reached (measured CPU,
    2026-12-18: 1.54 % at t = 0.077 s; with every dummy whole 4.12 % at 0.054 s)."""
    worst = _run_max(device, _rest_case(heave_case, 12, 0.5, **{"numerics.wall_dummies": "wetted"}))
    assert worst < RUN_BOUND_WETTED


@pytest.mark.slow
def test_rest_holds_with_the_local_shifting_scale(device, heave_case):
    """numerics.shifting_velocity = "local" (the coefficient of (37) on U_i = min(U_max, κ max_j |u_ij|) instead of
    the case's U_max, docs/shifting.md) with the wetted dummies, N = 12 over 1 s: beyond 4Δr of the lateral walls
    every particle stays under 0.5 % √(gH) from 0.2 s on — the shifting's current is gone. (The wall–surface
    corners still ring at up to 0.7 % there, docs/initial_state.md, so the bound is not asserted for them.)
    Measured (CPU, 2026-12-18): 0.23 % (local, κ = 30); with the case's U_max 1.32 % at 1 s, growing. At N = 24 the
    current comes back with the local scale too (3.7 % at 0.75 s, docs/shifting.md): this holds N = 12 only."""
    ov = {"numerics.wall_dummies": "wetted", "numerics.shifting_velocity": "local"}
    case = _rest_case(heave_case, 12, 1.0, **ov)
    worst = _run_max(device, case, t_from=0.2, wall_gap=4.0 * case.dr)
    assert worst < 0.005
