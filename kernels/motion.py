"""The imposed tank kinematics, in one place.

y_tank(t) is the displacement of the tank bottom from its initial position (spec §4.1), v_tank and a_tank its
derivatives. Kinds: 0 none, 1 harmonic heave y = −A cos ωt (+A so that y(0) = 0), 2 constant acceleration,
3 tabulated y(t) with linear interpolation of pre-differentiated y, v, a. Time is float64: t reaches 1e2 T
while Δt is 1e-5 T.
"""
import warp as wp

wp.set_module_options({"enable_backward": False})

MOTION_NONE = wp.constant(0)
MOTION_HARMONIC = wp.constant(1)
MOTION_CONSTANT = wp.constant(2)
MOTION_TABLE = wp.constant(3)
N_KIN = 12  # columns of a member's stage kinematics: kin[s, m·N_KIN + k] (the tank on a spring's: kernels/sdof.py)
N_KIN_C = wp.constant(N_KIN)


@wp.struct
class MotionParams:
    kind: int
    A: wp.float64
    omega: wp.float64
    accel: wp.float64
    n_table: int
    table_t: wp.array(dtype=wp.float64)
    table_y: wp.array(dtype=wp.float64)
    table_v: wp.array(dtype=wp.float64)
    table_a: wp.array(dtype=wp.float64)


@wp.func
def _table_lookup(m: MotionParams, t: wp.float64):
    """Linear interpolation of (y − y(t0), v, a); held constant outside the table."""
    n = m.n_table
    y0 = m.table_y[0]
    if t <= m.table_t[0]:
        return wp.vec3d(wp.float64(0.0), m.table_v[0], m.table_a[0])
    if t >= m.table_t[n - 1]:
        return wp.vec3d(m.table_y[n - 1] - y0, m.table_v[n - 1], m.table_a[n - 1])
    lo = int(0)
    hi = n - 1
    while hi - lo > 1:  # bisection: tables may be long experimental records
        mid = (lo + hi) // 2
        if m.table_t[mid] <= t:
            lo = mid
        else:
            hi = mid
    s = (t - m.table_t[lo]) / (m.table_t[hi] - m.table_t[lo])
    one = wp.float64(1.0)
    y = (one - s) * m.table_y[lo] + s * m.table_y[hi] - y0
    v = (one - s) * m.table_v[lo] + s * m.table_v[hi]
    a = (one - s) * m.table_a[lo] + s * m.table_a[hi]
    return wp.vec3d(y, v, a)


@wp.func
def tank_kinematics(m: MotionParams, t: wp.float64):
    """(y_tank, v_tank, a_tank) at time t."""
    zero = wp.float64(0.0)
    if m.kind == MOTION_HARMONIC:
        wt = m.omega * t
        return wp.vec3d(m.A * (wp.float64(1.0) - wp.cos(wt)), m.A * m.omega * wp.sin(wt),
                        m.A * m.omega * m.omega * wp.cos(wt))
    if m.kind == MOTION_CONSTANT:
        return wp.vec3d(wp.float64(0.5) * m.accel * t * t, m.accel * t, m.accel)
    if m.kind == MOTION_TABLE:
        return _table_lookup(m, t)
    return wp.vec3d(zero, zero, zero)


@wp.kernel
def stage_kinematics(m: MotionParams, t: wp.array(dtype=wp.float64), dt: wp.array(dtype=wp.float64),
                     c: wp.float64, stage: int, kin: wp.array2d(dtype=wp.float64)):
    """Tank state of member b (one thread each) at its RK stage time t_s = t_n + c Δt, written to
    kin[stage, b·N_KIN : b·N_KIN + 4] = (t_s, y, v, a)."""
    b = wp.tid()
    ts = t[b] + c * dt[b]
    k = tank_kinematics(m, ts)
    o = b * N_KIN_C
    kin[stage, o] = ts
    kin[stage, o + 1] = k[0]
    kin[stage, o + 2] = k[1]
    kin[stage, o + 3] = k[2]


@wp.func
def stage_g_eff(g: float, kin: wp.array2d(dtype=wp.float64), stage: int, member: int):
    """Body force per unit mass in the tank frame of `member`: g_eff = −(g + a_tank) ĵ (paper eq. 2, 22)."""
    return wp.vec2(0.0, -(g + float(kin[stage, member * N_KIN_C + 3])))


def launch_stage_kinematics(model, f, t, dt, c, s):
    """y, v, a of the imposed tank motion at t_s = t_n + c Δt into f.kin[s], for every member."""
    wp.launch(stage_kinematics, model.params.n_members, inputs=[model.motion, t, dt, c, s, f.kin])
