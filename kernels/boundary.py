"""Adami, Hu & Adams (2012) dummy wall particles in the tank frame (spec §3.1).

For each dummy w, from its fluid neighbours f only:
    p_w = [Σ_f p_f W_wf + g_eff·Σ_f ρ_f r_wf W_wf] / Σ_f W_wf,   ρ_w = ρ0 + p_w/c0²,   ũ_w = Σ_f u_f W_wf / Σ_f W_wf
with g_eff = −(g + a_tank(t_s)) ĵ: the walls are at rest in the tank frame, so the wall acceleration enters
only through g_eff. Negative p_w is allowed (no clamping, as in the paper).
How ũ_w is used: ∇u uses the mirrored velocity M_w ũ_w (free-slip: reflect the normal component, corners
both; no-slip: −ũ_w); the no-slip viscous term uses 2u_wall − ũ_w = −ũ_w.
"""
import warp as wp

from .motion import stage_g_eff
from .sph import SPHParams, eos_density, wendland_w

wp.set_module_options({"enable_backward": False})


@wp.kernel
def dummy_wall_update(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
                      rho: wp.array(dtype=float), p: wp.array(dtype=float), kin: wp.array2d(dtype=wp.float64),
                      stage: int):
    k = wp.tid()
    w = prm.n_fluid + k
    xw = x[w]
    g_eff = stage_g_eff(prm.g, kin, stage)
    s = float(0.0)
    sp = float(0.0)
    srw = wp.vec2(0.0, 0.0)
    su = wp.vec2(0.0, 0.0)
    for j in wp.hash_grid_query(grid, wp.vec3(xw[0], xw[1], 0.0), prm.support):
        if j < prm.n_fluid:
            rwf = xw - x[j]
            r = wp.length(rwf)
            if r < prm.support:
                wk = wendland_w(r, prm.h, prm.alpha)
                s += wk
                sp += p[j] * wk
                srw += rho[j] * wk * rwf
                su += wk * u[j]
    pw = float(0.0)
    uw = wp.vec2(0.0, 0.0)
    if s > 0.0:
        pw = (sp + wp.dot(g_eff, srw)) / s
        uw = su / s
    p[w] = pw
    rho[w] = eos_density(pw, prm.rho0, prm.c0)
    u[w] = uw


@wp.func
def wall_contact_acceleration(prm: SPHParams, xi: wp.vec2):
    """Safety net of the dummy walls: a linear spring a = ω_s² (d_c − d) n_w on a fluid particle closer than
    d_c = Δr/4 to a wall line (d its distance, n_w the wall normal into the fluid), ω_s = c0 / (2Δr).

    The Adami pressure alone cannot stop a particle that slides into the dummies while its density does not
    rise (it separates from its fluid neighbours as it enters the wall; docs/walls.md). At rest the particles
    sit at Δr/2 from the walls, outside the spring's reach, so it changes nothing there; a particle arriving at
    5 m/s is stopped within (5 m/s)/ω_s = Δr/4, i.e. before the wall line. ω_s Δt_c = 1.5 with (38), inside the
    RK4 stability limit 2.8. The force is a wall force: its power is part of P_B and it enters F_y^wall."""
    a = wp.vec2(0.0, 0.0)
    dc = 0.25 * prm.dr
    w2 = prm.c0 * prm.c0 / (4.0 * prm.dr * prm.dr)
    d = xi[0]
    if d < dc:
        a = a + wp.vec2(w2 * (dc - d), 0.0)
    d = prm.L - xi[0]
    if d < dc:
        a = a - wp.vec2(w2 * (dc - d), 0.0)
    d = xi[1]
    if d < dc:
        a = a + wp.vec2(0.0, w2 * (dc - d))
    d = prm.D - xi[1]
    if d < dc:
        a = a - wp.vec2(0.0, w2 * (dc - d))
    return a
