"""The time step (38) on the device: Δt = min(Δt_c, Δt_v, Δt_a, Δt_δ) from the first-stage maxima (the state at
t_n), or a fixed Δt; clipped to land on t_end (docs/time_step.md). The bounds' codes and names are defined here
only: the active one is recorded per row (dt_bound) and counted per run (State.bound_counts).
"""
import warp as wp

from .budget import MAX_ACC, MAX_KD, MAX_NUD, MAX_NUEFF, N_MAX_C

wp.set_module_options({"enable_backward": False})

BOUND_C = wp.constant(0)  # acoustic    Δt_c = cfl_c · 2Δr / c0
BOUND_V = wp.constant(1)  # viscous     Δt_v = cfl_v · min (2Δr)² ρ/(μ + μ_T)
BOUND_A = wp.constant(2)  # acceleration Δt_a = cfl_a · min sqrt(2Δr/|a|)
BOUND_D = wp.constant(3)  # density diffusion Δt_δ (added to (38); docs/time_step.md)
BOUND_FIXED = wp.constant(4)
RK4_REAL_LIMIT_HALF = wp.constant(wp.float64(1.39265))  # half of RK4's stability interval [−2.7853, 0] on the real axis
BOUND_NAMES = ["c", "v", "a", "delta", "fixed"]  # by code; the first four are the bounds of (38), counted per run
N_BOUND_COUNTED = 4


@wp.struct
class StepParams:
    h: wp.float64
    c0: wp.float64
    g: wp.float64
    cfl_c: wp.float64
    cfl_v: wp.float64
    cfl_a: wp.float64
    cfl_delta: wp.float64  # delta_bound = nu_max: Δt_δ = cfl_delta h²/max ν^δ
    delta_bound: int  # 0 off, 1 nu_max, 2 operator
    cfl_delta_op: wp.float64  # delta_bound = operator: the fraction of RK4's real-axis limit, Δt_δ κ_max ≤ 1.3926


@wp.struct
class RunControl:
    """What a run asks of the time step beyond the case's numerics (the solver's own; the Model stays frozen)."""

    dt_fixed: wp.float64  # > 0: fixed time step (convergence studies, tests)
    t_end: wp.float64  # Δt is clipped to land on t_end; past it a step is a no-op (Δt = 0)


@wp.kernel
def select_time_step(sp: StepParams, rc: RunControl, t_stop: wp.array(dtype=wp.float64),
                     stage_max: wp.array2d(dtype=wp.float64), t: wp.array(dtype=wp.float64),
                     dt: wp.array(dtype=wp.float64), bound: wp.array(dtype=int), bound_counts: wp.array(dtype=int)):
    """Δt of member m (one thread each) = min(Δt_v, Δt_a, Δt_c, Δt_δ) from its first-stage maxima (the state at
    t_n, columns m·N_MAX + MAX_*); clipped to min(t_end, t_stop[m]) (a member stopped alone: t_stop = its t)."""
    m = wp.tid()
    o = m * N_MAX_C
    h = sp.h
    tiny = wp.float64(1.0e-30)
    dtc = sp.cfl_c * h / sp.c0
    dtv = sp.cfl_v * h * h / wp.max(stage_max[0, o + MAX_NUEFF], tiny)
    dta = sp.cfl_a * wp.sqrt(h / wp.max(stage_max[0, o + MAX_ACC], tiny))
    dtd = wp.float64(1.0e30)
    if sp.delta_bound == 1:
        dtd = sp.cfl_delta * h * h / wp.max(stage_max[0, o + MAX_NUD], tiny)
    elif sp.delta_bound == 2:
        # the Gershgorin row sum κ_i of the δ-operator bounds its spectrum by [−2 κ_max, 0]; RK4 is stable on
        # the negative real axis down to −2.785, so Δt κ_max ≤ 1.3926 (docs/time_step.md)
        dtd = sp.cfl_delta_op * wp.float64(RK4_REAL_LIMIT_HALF) / wp.max(stage_max[0, o + MAX_KD], tiny)
    d = dtc
    b = BOUND_C
    if dtv < d:
        d = dtv
        b = BOUND_V
    if dta < d:
        d = dta
        b = BOUND_A
    if dtd < d:
        d = dtd
        b = BOUND_D
    if rc.dt_fixed > wp.float64(0.0):
        d = rc.dt_fixed
        b = BOUND_FIXED
    remaining = wp.min(rc.t_end, t_stop[m]) - t[m]
    if remaining < d:
        d = wp.max(remaining, wp.float64(0.0))  # land exactly on t_end; later steps are no-ops
    dt[m] = d
    bound[m] = b
    if d > wp.float64(0.0) and b < 4:
        k = m * 5 + b
        bound_counts[k] = bound_counts[k] + 1


def launch_select_time_step(model, rc, t_stop, f, state, dt, bound):
    """Δt (and its bound) of every member from the maxima of stage 0 of the StageFields f, under the run control
    rc and the members' own ends t_stop."""
    wp.launch(select_time_step, model.params.n_members,
              inputs=[model.step_params, rc, t_stop, f.stage_max, state.t, dt, bound, state.bound_counts])
