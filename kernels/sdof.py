"""The tank on a spring (``motion.kind = "sdof"``): its state integrated with the fluid, its acceleration solved
at every RK stage together with the fluid's force (docs/sdof.md).

Tank equation (per metre of span; y from the static equilibrium of the loaded spring, y_b the base):
    m_t a = −k (y − y_b) − c (v − v_b) + M g − F_y(a)
F_y(a) = Σ m dv̂/dt + M (g + a) is the force of the tank on the fluid (the budget's F_y). It depends on a only
through g_eff = −(g + a) ĵ: in the body force (where it cancels in F_y) and in the Adami extrapolation of the
dummy pressures, p_w = [Σ p_f W + g_eff·Σ ρ_f r_wf W] / Σ W, whose pressure force on the fluid is linear in p_w.
So F_y(a) = F_y(a_g) + F_1 (a − a_g) exactly, with F_1 = Σ_w (∂p_w/∂a) Σ_f V_f V_w ∂_y W (``wall_force_slope``):
one evaluation at a_g = 0 and its slope give a by one division, and the stage is evaluated again at that a.

Columns of kin[s] (float64): 0 t_s, 1 y, 2 v, 3 a, 4 y_b, 5 v_b, 6 P_damper, 7 P_base, 8 residual of the tank
equation at the solved a (N/m), 9 E_tank, 10 m_t, 11 E_couple − E_couple(0) (docs/sdof.md). The imposed motions
write columns 0–3 only; the others stay 0.
Tank state (float64): 0 y_n, 1 v_n, 2–3 the RK4 accumulators of y and v, 4–5 the stage state y_s, v_s.
"""
import warp as wp

from .motion import N_KIN as _N_KIN
from .motion import MotionParams, tank_kinematics
from .budget import SUM_FDYN, SUM_MASS, SUM_MV
from .sph import SPHParams, wendland_grad, wendland_w

wp.set_module_options({"enable_backward": False})

N_KIN = _N_KIN


@wp.struct
class SDOFParams:
    m: wp.float64  # tank mass m_t (kg/m)
    k: wp.float64  # stiffness (N/m per m of span)
    c: wp.float64  # damping (N s/m per m of span)
    M: wp.float64  # fluid mass, Σ of the device masses (kg/m): the spring's preload (m_t + M) g
    g: wp.float64
    E0: wp.float64  # E_couple at t = 0


@wp.kernel
def tank_stage_kinematics(base: MotionParams, sp: SDOFParams, t: wp.array(dtype=wp.float64),
                          dt: wp.array(dtype=wp.float64), c: wp.float64, stage: int, tank: wp.array(dtype=wp.float64),
                          kin: wp.array2d(dtype=wp.float64)):
    """kin[stage] = (t_s, y_s, v_s, a_g = 0, y_b, v_b): the stage's tank state from the RK update, the base law."""
    ts = t[0] + c * dt[0]
    b = tank_kinematics(base, ts)
    kin[stage, 0] = ts
    kin[stage, 1] = tank[4]
    kin[stage, 2] = tank[5]
    kin[stage, 3] = wp.float64(0.0)
    kin[stage, 4] = b[0]
    kin[stage, 5] = b[1]
    kin[stage, 10] = sp.m


@wp.kernel
def wall_force_slope(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), rho: wp.array(dtype=float),
                     mass: wp.array(dtype=float), vol: wp.array(dtype=float), out: wp.array2d(dtype=wp.float64)):
    """Dummy w's part of F_1 = ∂F_y/∂a_tank: ∂p_w/∂a = −Σ ρ_f (y_w − y_f) W / Σ W (the extrapolation of
    kernels/boundary.py), times the pressure force's ∂/∂p_w summed as kernels/rhs.py sums it,
    Σ_f V_f (−V_w ∂_y W_fw) with V_f = m_f/ρ_f (rhs_finish's V of F_y)."""
    k = wp.tid()
    w = prm.n_fluid + k
    xw = x[w]
    s = float(0.0)
    sry = float(0.0)
    sg = wp.float64(0.0)
    for j in wp.hash_grid_query(grid, wp.vec3(xw[0], xw[1], 0.0), prm.support):
        if j < prm.n_fluid:
            rwf = xw - x[j]
            r = wp.length(rwf)
            if r < prm.support and r > 0.0:
                wk = wendland_w(r, prm.h, prm.alpha)
                s += wk
                sry += rho[j] * wk * rwf[1]
                G = wendland_grad(-rwf, r, prm.h, prm.alpha)  # ∇_f W_fw, r_fw = x_f − x_w as in rhs_gather
                sg += wp.float64(mass[j]) / wp.float64(rho[j]) * wp.float64(G[1])
    dpda = wp.float64(0.0)
    if s > 0.0:
        dpda = -wp.float64(sry / s)
    out[0, k] = -dpda * wp.float64(vol[w]) * sg  # pressure_delta: −(p_i + p_w) V_w G


@wp.func
def _spring(sp: SDOFParams, kin: wp.array2d(dtype=wp.float64), s: int):
    """(spring force S_s = k (y − y_b) − (m_t + M) g, damper force D = c (v − v_b)), both as pulls on the tank."""
    return wp.vec2d(sp.k * (kin[s, 1] - kin[s, 4]) - (sp.m + sp.M) * sp.g, sp.c * (kin[s, 2] - kin[s, 5]))


@wp.kernel
def tank_solve(sp: SDOFParams, stage_sum: wp.array2d(dtype=wp.float64), slope: wp.array2d(dtype=wp.float64),
               stage: int, kin: wp.array2d(dtype=wp.float64)):
    """a from m_t a = −S_s − D − m_t g − [F_y(a_g) + F_1 (a − a_g)]: one division."""
    ag = kin[stage, 3]
    F = stage_sum[stage, SUM_FDYN] + stage_sum[stage, SUM_MASS] * (sp.g + ag)
    F1 = slope[stage, 0]
    f = _spring(sp, kin, stage)
    kin[stage, 3] = (-f[0] - f[1] - sp.m * sp.g - F + F1 * ag) / (sp.m + F1)


@wp.kernel
def tank_finish(sp: SDOFParams, stage_sum: wp.array2d(dtype=wp.float64), stage: int,
                kin: wp.array2d(dtype=wp.float64)):
    """After the evaluation at the solved a: the residual of the tank equation, the damper's and the base's
    powers, the tank's energy and the coupled system's energy beyond the fluid's tank-frame Ê_M + E_C."""
    s = stage
    a = kin[s, 3]
    y = kin[s, 1]
    v = kin[s, 2]
    yb = kin[s, 4]
    vb = kin[s, 5]
    F = stage_sum[s, SUM_FDYN] + stage_sum[s, SUM_MASS] * (sp.g + a)
    f = _spring(sp, kin, s)
    half = wp.float64(0.5)
    kin[s, 6] = -f[1] * (v - vb)  # P_damper = −c (v − v_b)²
    kin[s, 7] = -(f[0] + f[1]) * vb  # P_base: the work of whatever moves the base
    kin[s, 8] = sp.m * a + f[0] + f[1] + sp.m * sp.g + F
    e_tank = half * sp.m * v * v + sp.m * sp.g * y + half * sp.k * (y - yb) * (y - yb) - (sp.m + sp.M) * sp.g * (y - yb)
    kin[s, 9] = e_tank
    # E_M,inertial − Ê_M = ½ M v² + M g y + v M v̂_G (25), (29)
    kin[s, 11] = e_tank + half * sp.M * v * v + sp.M * sp.g * y + v * stage_sum[s, SUM_MV] - sp.E0


@wp.kernel
def tank_rk4_stage(tank: wp.array(dtype=wp.float64), kin: wp.array2d(dtype=wp.float64), stage: int,
                   dt: wp.array(dtype=wp.float64), b: wp.float64, c_next: wp.float64, first: int, last: int):
    """The fluid's RK4 (integrate.rk4_stage) for (y, v) with k_s = (v_s, a_s), in float64."""
    h = dt[0]
    ky = kin[stage, 2]
    kv = kin[stage, 3]
    ay = tank[2] + b * h * ky
    av = tank[3] + b * h * kv
    if first != 0:
        ay = tank[0] + b * h * ky
        av = tank[1] + b * h * kv
    if last != 0:
        tank[0] = ay
        tank[1] = av
        tank[4] = ay
        tank[5] = av
    else:
        tank[2] = ay
        tank[3] = av
        tank[4] = tank[0] + c_next * h * ky
        tank[5] = tank[1] + c_next * h * kv


def launch_tank_stage_kinematics(model, f, t, dt, c, s, tank):
    """The tank's y, v at stage s from its RK stage state, a = 0 until solved (tank_solve), into f.kin[s]."""
    wp.launch(tank_stage_kinematics, 1, inputs=[model.motion, model.sdof, t, dt, c, s, tank, f.kin])


def launch_tank_solve(model, f, x, rho, mass, reducer, slope, s):
    """The slope F_1 of the dummies' pressure force (reduced by `reducer` into slope[s]), then the tank's
    acceleration at stage s by one division, into f.kin[s]."""
    wp.launch(wall_force_slope, model.n_boundary,
              inputs=[model.params, f.grid.id, x, rho, mass, f.vol, reducer.vals])
    reducer(slope, s)
    wp.launch(tank_solve, 1, inputs=[model.sdof, f.stage_sum, slope, s, f.kin])


def launch_tank_finish(model, f, s):
    """The tank equation's residual, powers and energy at stage s."""
    wp.launch(tank_finish, 1, inputs=[model.sdof, f.stage_sum, s, f.kin])


def launch_tank_rk4_stage(f, tank, dt, b, c_next, s):
    """RK4 stage s of the tank's (y, v)."""
    wp.launch(tank_rk4_stage, 1, inputs=[tank, f.kin, s, dt, wp.float64(b), wp.float64(c_next), int(s == 0),
                                         int(s == 3)])
