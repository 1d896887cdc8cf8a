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
from .neighbors import lane_query
from .sph import SPHParams, eos_density, member_of, wall_gaps, wall_normal, wendland_w

wp.set_module_options({"enable_backward": False})


@wp.struct
class WallSums:
    """The Shepard sums of one dummy (or of one lane's cell; kernels add lanes)."""

    s: float  # Σ_f W_wf
    sp: float  # Σ_f p_f W_wf
    srw: wp.vec2  # Σ_f ρ_f r_wf W_wf
    su: wp.vec2  # Σ_f u_f W_wf


@wp.func
def wall_sums_add(a: WallSums, b: WallSums) -> WallSums:
    r = WallSums()
    r.s = a.s + b.s
    r.sp = a.sp + b.sp
    r.srw = a.srw + b.srw
    r.su = a.su + b.su
    return r


@wp.func
def dummy_gather(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
                 rho: wp.array(dtype=float), p: wp.array(dtype=float), w: int, lane: int, n_lanes: int) -> WallSums:
    """The sums of dummy w over its fluid neighbours in this lane's cells (kernels/neighbors.py lane_query)."""
    xw = x[w]
    a = WallSums()
    a.s = float(0.0)
    a.sp = float(0.0)
    a.srw = wp.vec2(0.0, 0.0)
    a.su = wp.vec2(0.0, 0.0)
    qp, qr = lane_query(prm, xw, lane, n_lanes)
    for j in wp.hash_grid_query(grid, qp, qr, member_of(prm, w)):
        if j < prm.n_fluid:
            rwf = xw - x[j]
            r = wp.length(rwf)
            if r < prm.support:
                wk = wendland_w(r, prm.h, prm.alpha)
                a.s += wk
                a.sp += p[j] * wk
                a.srw += rho[j] * wk * rwf
                a.su += wk * u[j]
    return a


@wp.func
def dummy_finish(prm: SPHParams, w: int, a: WallSums, u: wp.array(dtype=wp.vec2), rho: wp.array(dtype=float),
                 p: wp.array(dtype=float), kin: wp.array2d(dtype=wp.float64), stage: int):
    """p_w, ρ_w, ũ_w from the sums (a dummy without fluid neighbours gets p = 0 and ũ = 0)."""
    g_eff = stage_g_eff(prm.g, kin, stage, member_of(prm, w))
    pw = float(0.0)
    uw = wp.vec2(0.0, 0.0)
    if a.s > 0.0:
        pw = (a.sp + wp.dot(g_eff, a.srw)) / a.s
        uw = a.su / a.s
    p[w] = pw
    rho[w] = eos_density(pw, prm.rho0, prm.c0, prm.eos_gamma)
    u[w] = uw


@wp.kernel
def dummy_wall_update(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
                      rho: wp.array(dtype=float), p: wp.array(dtype=float), kin: wp.array2d(dtype=wp.float64),
                      stage: int):
    """One thread per dummy."""
    k = wp.tid()
    w = prm.n_fluid + k
    dummy_finish(prm, w, dummy_gather(prm, grid, x, u, rho, p, w, 0, 1), u, rho, p, kin, stage)


@wp.kernel
def dummy_wall_lanes(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
                     rho: wp.array(dtype=float), p: wp.array(dtype=float), n_lanes: int,
                     part: wp.array(dtype=WallSums)):
    """The dummies' sums split over n_lanes threads each (launch dim (n_boundary, n_lanes)): a few thousand dummies
    leave a GPU idle while each walks its neighbour cells in series (docs/performance.md)."""
    k, lane = wp.tid()
    part[k * n_lanes + lane] = dummy_gather(prm, grid, x, u, rho, p, prm.n_fluid + k, lane, n_lanes)


@wp.kernel
def dummy_wall_combine(prm: SPHParams, part: wp.array(dtype=WallSums), n_lanes: int, u: wp.array(dtype=wp.vec2),
                       rho: wp.array(dtype=float), p: wp.array(dtype=float), kin: wp.array2d(dtype=wp.float64),
                       stage: int):
    """The lanes' sums added in lane order, then the same finish as ``dummy_wall_update``."""
    k = wp.tid()
    a = part[k * n_lanes]
    for lane in range(1, n_lanes):
        a = wall_sums_add(a, part[k * n_lanes + lane])
    dummy_finish(prm, prm.n_fluid + k, a, u, rho, p, kin, stage)


@wp.kernel
def ghost_wall_update(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
                      rho: wp.array(dtype=float), p: wp.array(dtype=float), vol: wp.array(dtype=float),
                      image: wp.array(dtype=wp.vec2), kin: wp.array2d(dtype=wp.float64), stage: int):
    """Fixed ghost particles of Marrone et al. (2011), spec §3.2: the same dummy lattice, but p and u come from a
    first-order MLS interpolation at the ghost's mirror node r_I inside the fluid (corner ghosts: the point
    mirror), p_k = p_I + ρ_I g_eff·(r_k − r_I), ρ_k from the EOS, ũ_k = u_I (the equations then mirror it as for
    the dummies). Falls back to the Shepard mean where the MLS matrix is ill-conditioned (near the free surface)."""
    k = wp.tid()
    w = prm.n_fluid + k
    xI = image[k]
    mb = member_of(prm, w)
    g_eff = stage_g_eff(prm.g, kin, stage, mb)
    A = wp.mat33(0.0)
    fp = wp.vec3(0.0, 0.0, 0.0)  # Σ V W q p
    fux = wp.vec3(0.0, 0.0, 0.0)
    fuy = wp.vec3(0.0, 0.0, 0.0)
    s = float(0.0)
    sp = float(0.0)
    su = wp.vec2(0.0, 0.0)
    for j in wp.hash_grid_query(grid, wp.vec3(xI[0], xI[1], 0.0), prm.support, mb):
        if j < prm.n_fluid:
            d = x[j] - xI
            r = wp.length(d)
            if r < prm.support:
                wv = wendland_w(r, prm.h, prm.alpha) * vol[j]
                q = wp.vec3(1.0, d[0] / prm.h, d[1] / prm.h)
                A += wv * wp.outer(q, q)
                fp += (wv * p[j]) * q
                fux += (wv * u[j][0]) * q
                fuy += (wv * u[j][1]) * q
                s += wv
                sp += wv * p[j]
                su += wv * u[j]
    pI = float(0.0)
    uI = wp.vec2(0.0, 0.0)
    if s > 0.0:
        pI = sp / s
        uI = su / s
        det = wp.determinant(A)
        if s > 0.5 and det > 1.0e-3 * s * s * s:
            beta = wp.inverse(A) * wp.vec3(1.0, 0.0, 0.0)  # A symmetric: β = A⁻¹e₁, f_I = β·Σ V W q f
            pI = wp.dot(beta, fp)
            uI = wp.vec2(wp.dot(beta, fux), wp.dot(beta, fuy))
    rhoI = eos_density(pI, prm.rho0, prm.c0, prm.eos_gamma)
    pw = pI + rhoI * wp.dot(g_eff, x[w] - xI)
    p[w] = pw
    rho[w] = eos_density(pw, prm.rho0, prm.c0, prm.eos_gamma)
    u[w] = uI


@wp.func
def fluid_fill(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), vol: wp.array(dtype=float), q: wp.vec2,
               member: int):
    """Σ_f W(q − x_f) V_f over the fluid particles of `member`."""
    s = float(0.0)
    for j in wp.hash_grid_query(grid, wp.vec3(q[0], q[1], 0.0), prm.support, member):
        if j < prm.n_fluid:
            r = wp.length(x[j] - q)
            if r < prm.support:
                s += wendland_w(r, prm.h, prm.alpha) * vol[j]
    return s


@wp.kernel
def dummy_wetness(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), mass: wp.array(dtype=float),
                  vol: wp.array(dtype=float)):
    """numerics.wall_dummies = "wetted": V_w = φ_w m_w/ρ0 with φ_w = clamp(3 S_w − 1, 0, 1), S_w the fill of the
    fluid unfolded across the walls at the dummy: Σ_f W V_f at x_w and at its mirrors across the nearer lateral
    wall, the nearer of bottom and lid, and both.

    A dummy stands for the fluid's mirror image across the wall. Where that image lies above the free surface
    there is no fluid to mirror, yet an Adami dummy still sits there and pushes every fluid neighbour with the
    pair's (p_i + p_w): the top particle next to a lateral wall is driven away from the wall and down, an
    imbalance that no pressure on the lattice removes (docs/walls.md). Unfolded, the fill is that of a wall-free
    fluid: 1 inside, 0.69 at the top fluid layer, 0.32 half a spacing above the surface, so the ramp keeps the
    dummies beside the fluid whole and removes those above it. S is continuous in the particle positions, so V_w
    does not switch between RK stages."""
    k = wp.tid()
    w = prm.n_fluid + k
    xw = x[w]
    xr = -xw[0]
    if xw[0] > 0.5 * prm.L:
        xr = 2.0 * prm.L - xw[0]
    yr = -xw[1]
    if xw[1] > 0.5 * prm.D:
        yr = 2.0 * prm.D - xw[1]
    mb = member_of(prm, w)
    s = fluid_fill(prm, grid, x, vol, xw, mb) + fluid_fill(prm, grid, x, vol, wp.vec2(xr, xw[1]), mb)
    s += fluid_fill(prm, grid, x, vol, wp.vec2(xw[0], yr), mb) + fluid_fill(prm, grid, x, vol, wp.vec2(xr, yr), mb)
    phi = wp.clamp(3.0 * s - 1.0, 0.0, 1.0)
    vol[w] = phi * mass[w] / prm.rho0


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
    gaps = wall_gaps(prm, xi)
    for k in range(4):
        if gaps[k] < dc:
            a = a + (w2 * (dc - gaps[k])) * wall_normal(k)
    return a


def launch_wall_update(model, f, x, u, rho, s):
    """p_w, ρ_w, ũ_w of the dummies at stage s [and their wetted volumes, numerics.wall_dummies]: Marrone ghosts (wall_model = "ghost"), or Adami dummies in one
    thread per dummy or split over f.wall_lanes lanes + combine."""
    prm, nb, gid = model.params, model.n_boundary, f.grid.id
    if model.case.numerics.wall_model == "ghost":
        wp.launch(ghost_wall_update, nb, inputs=[prm, gid, x, u, rho, f.p, f.vol, model.wall_image, f.kin, s])
    elif f.wall_lanes > 1:
        wp.launch(dummy_wall_lanes, (nb, f.wall_lanes), inputs=[prm, gid, x, u, rho, f.p, f.wall_lanes, f.part_wall])
        wp.launch(dummy_wall_combine, nb, inputs=[prm, f.part_wall, f.wall_lanes, u, rho, f.p, f.kin, s])
    else:
        wp.launch(dummy_wall_update, nb, inputs=[prm, gid, x, u, rho, f.p, f.kin, s])
    if model.case.numerics.wall_dummies == "wetted" and model.case.numerics.wall_model != "ghost":
        wp.launch(dummy_wetness, nb, inputs=[prm, gid, x, model.mass, f.vol])
