"""Settling of the initial state before t = 0 (``run.settle_time``; docs/continuity.md).

The lattice starts with the pressure of the scheme's discrete balance at rest (warpsph/initial_state.py), which
holds away from the lateral walls; at the wall-surface corners no pressure on the lattice is in balance (0.07 g
left), and the corners' start-up transient sends waves through the tank (docs/initial_state.md). With
fluid.initial_pressure = "hydrostatic" the top layers too start 0.1–0.2 g out of balance. Settling runs the
scheme itself for ``settle_time`` seconds with the tank held at its t = 0 acceleration (motion "constant",
a = a_tank(0), so g_eff = g + a_tank(0) as in the initial hydrostatics) and the velocities
damped after every step, u ← u exp(−Δt/τ) with τ = settle_time/10: the particles and their densities relax into
the discrete equilibrium. Then u = 0, t = 0 and the step counter, the energy integrals and the Δt-bound counts are
cleared: the run starts from the settled positions and densities, its energy budget from there.

Masses, particle set and slot order are those of the run's model (the settling model is built from the same case
with only the motion replaced, so the lattice and the masses are the same), and the state is handed over whole.
"""
from __future__ import annotations

import numpy as np

DAMPING_PER_SETTLE_TIME = 10.0  # τ = settle_time / 10: ten damping times in the settling window


def settle_case(case):
    """The case the settling runs: the tank held at a_tank(0), no period, for run.settle_time seconds."""
    from warpsph.model import initial_tank_acceleration

    ov = {"motion.kind": "constant", "motion.acceleration": initial_tank_acceleration(case.motion),
          "motion.amplitude": None, "motion.frequency": None, "motion.table": None,
          "run.periods": None, "run.t_end": case.run.settle_time, "run.settle_time": 0.0}
    return case.with_overrides(ov)


def settle(model, state, log=None):
    """Settle `state` (fresh, at t = 0) of `model` in place; returns a summary dict, or None if settle_time = 0."""
    import warp as wp

    from warpsph.kernels.integrate import damp_velocity
    from warpsph.model import build_model
    from warpsph.solver import SolverDeltaLES

    case = model.case
    ts = case.run.settle_time
    if ts <= 0.0:
        return None
    tau = ts / DAMPING_PER_SETTLE_TIME
    smodel = build_model(settle_case(case), model.device)
    if smodel.n_total != model.n_total or not np.array_equal(smodel.mass.numpy(), model.mass.numpy()):
        raise RuntimeError("settling: the settling model's particles differ from the run's (internal error)")
    sol = SolverDeltaLES(smodel, t_end=ts)  # no recorder: the settling's rows are not part of the run
    with wp.ScopedDevice(model.device):
        while float(state.t.numpy()[0]) < ts * (1.0 - 1e-12):
            for _ in range(50):  # the solver's steps past t_end are no-ops
                sol.step(state)
                wp.launch(damp_velocity, model.n_fluid, inputs=[model.params, state.u, sol.dt, wp.float64(tau)])
        u = state.u.numpy()[: model.n_fluid]
        u_max = float(np.sqrt((u * u).sum(axis=1)).max())
        steps = int(state.step.numpy()[0])
        for a in (state.u, state.t, state.step, state.work, state.bound_counts):
            a.zero_()
    state.host_step = None
    info = {"settle_time": ts, "tau": tau, "steps": steps, "u_max_before_reset": u_max}
    if log is not None:
        log(f"warpsph: settled the initial state for {ts:g} s ({steps} steps, damping time {tau:g} s; "
            f"max speed {u_max:.3g} m/s before the reset to rest)")
    return info
