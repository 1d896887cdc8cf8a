"""Time integration on the device: the classical RK4 stage update with fixed buffers, the clock, and the
settling's velocity damping. Δt is chosen on the device (kernels/time_step.py) and the works are integrated with
the same RK4 weights (kernels/budget.py), so a whole step can be captured as a graph and the host synchronises
only at its polling cadence.
"""
import warp as wp

from .sph import SPHParams, member_of

wp.set_module_options({"enable_backward": False})


@wp.kernel
def rk4_stage(prm: SPHParams, x0: wp.array(dtype=wp.vec2), u0: wp.array(dtype=wp.vec2), r0: wp.array(dtype=float),
              xs: wp.array(dtype=wp.vec2), us: wp.array(dtype=wp.vec2), rs: wp.array(dtype=float),
              xa: wp.array(dtype=wp.vec2), ua: wp.array(dtype=wp.vec2), ra: wp.array(dtype=float),
              kx: wp.array(dtype=wp.vec2), ku: wp.array(dtype=wp.vec2), kr: wp.array(dtype=float),
              dt: wp.array(dtype=wp.float64), b: float, c_next: float, first: int, last: int):
    """Classical RK4 with fixed buffers: acc += b Δt k_s; stage state Y_s+1 = Y_n + c Δt k_s; Y_n+1 = acc (Δt of
    the particle's member)."""
    i = wp.tid()
    h = float(dt[member_of(prm, i)])
    if first != 0:
        ax = x0[i] + b * h * kx[i]
        au = u0[i] + b * h * ku[i]
        ar = r0[i] + b * h * kr[i]
    else:
        ax = xa[i] + b * h * kx[i]
        au = ua[i] + b * h * ku[i]
        ar = ra[i] + b * h * kr[i]
    if last != 0:
        x0[i] = ax
        u0[i] = au
        r0[i] = ar
        xs[i] = ax
        us[i] = au
        rs[i] = ar
    else:
        xa[i] = ax
        ua[i] = au
        ra[i] = ar
        xs[i] = x0[i] + c_next * h * kx[i]
        us[i] = u0[i] + c_next * h * ku[i]
        rs[i] = r0[i] + c_next * h * kr[i]


@wp.kernel
def advance_clock(t: wp.array(dtype=wp.float64), dt: wp.array(dtype=wp.float64), step: wp.array(dtype=int)):
    """The clock of member b (one thread each)."""
    b = wp.tid()
    if dt[b] > wp.float64(0.0):
        t[b] = t[b] + dt[b]
        step[b] = step[b] + 1


@wp.kernel
def damp_velocity(prm: SPHParams, u: wp.array(dtype=wp.vec2), dt: wp.array(dtype=wp.float64), tau: wp.float64):
    """u ← u exp(−Δt/τ) after a step of the settling of the initial state (warpsph/settle.py); Δt read on the
    device, so the settling loop needs no host read per step."""
    i = wp.tid()
    u[i] = u[i] * float(wp.exp(-dt[member_of(prm, i)] / tau))


def launch_rk4_stage(model, state, y, acc, f, dt, b, c_next, s):
    """RK4 stage s on the fluid: acc += b Δt k_s, y = Y_n + c_next Δt k_s; the last stage writes Y_n+1 into
    `state` (y, acc: tuples (x, u, ρ) of the stage state and the accumulator; k_s from the StageFields f)."""
    wp.launch(rk4_stage, model.n_fluid, inputs=[model.params, state.x, state.u, state.rho, *y, *acc, f.kx, f.ku, f.kr,
                                                dt, b, c_next, int(s == 0), int(s == 3)])


def launch_advance_clock(model, state, dt):
    """t += Δt, step += 1 of every member whose Δt > 0 (a member at its end stays put)."""
    wp.launch(advance_clock, model.params.n_members, inputs=[state.t, dt, state.step])
