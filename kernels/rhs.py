"""The fused right-hand-side pass: continuity + momentum + per-particle energy terms (spec §4.2–4.3).

One gather loop per fluid particle evaluates every pair term of :mod:`.continuity` and :mod:`.momentum`,
split into fluid (F) and boundary (B) neighbours where the energy budget needs it, then writes
dr/dt = u + δu, du/dt, dρ/dt and the particle's float64 contributions to the global sums (sums[SUM_*, i])
and maxima (maxs[MAX_*, i]; their layout and the closed budget they add up to: kernels/budget.py),
column-major so that the writes coalesce and kernels/reduce.py reads whole tiles; the maxima carry the
particle's health (kernels/health.py).
"""
import warp as wp

from .continuity import (continuity_monaghan, continuity_shift, continuity_velocity, density_diffusion,
                         density_diffusion_rate)
from .momentum import (ale_shift, ale_sun2019, artificial_viscosity_monaghan, pressure_delta, pressure_monaghan,
                       sps_stress, viscous_delta, viscous_lo_shao)
from .boundary import wall_contact_acceleration
from .budget import (MAX_ACC, MAX_BAD, MAX_KD, MAX_MUT, MAX_NEGP, MAX_NUD, MAX_NUEFF, MAX_P, MAX_PEN, MAX_U,
                     SUM_EC, SUM_EK, SUM_EKI, SUM_EP, SUM_EPI, SUM_FDYN, SUM_FWALL, SUM_MASS, SUM_MU, SUM_MV, SUM_PAV,
                     N_MAX_C, N_SUM_C, SUM_PB, SUM_PCT, SUM_PD, SUM_PS, SUM_PSG, SUM_PSR, SUM_PV, SUM_PVT, SUM_RFF,
                     SUM_RFF_ABS)
from .health import health_flag, wall_penetration
from .motion import N_KIN_C, stage_g_eff
from .neighbors import lane_query
from .sph import (ALE_GRADIENT, ALE_PAIR, ALE_TRANSPORT, SCHEME_LES_SPH, SPHParams, eos_energy, harmonic_mean,
                  member_of, wendland_grad)

wp.set_module_options({"enable_backward": False})

@wp.struct
class RhsSums:
    """The pair sums of one fluid particle (or of one lane's share of its neighbours; kernels add lanes)."""

    cu_f: float  # C^u over fluid neighbours
    cu_b: float  # C^u over dummies
    cds: float  # C^δu (+ the transport term)
    dd: float  # D, density diffusion
    kd: float  # κ_i, the diagonal of the linear part of D (docs/time_step.md)
    mp_f: wp.vec2  # M^p over fluid neighbours
    mp_b: wp.vec2  # M^p over dummies
    mds: wp.vec2  # M^δu (ALE pair terms)
    flam: wp.vec2  # F^lam
    fav: wp.vec2  # les-sph: Monaghan's artificial viscosity
    fturb: wp.vec2  # F^turb
    fv_b: wp.vec2  # viscous + turbulent force of the dummies (for F_y^wall)


@wp.func
def rhs_sums_add(a: RhsSums, b: RhsSums) -> RhsSums:
    r = RhsSums()
    r.cu_f = a.cu_f + b.cu_f
    r.cu_b = a.cu_b + b.cu_b
    r.cds = a.cds + b.cds
    r.dd = a.dd + b.dd
    r.kd = a.kd + b.kd
    r.mp_f = a.mp_f + b.mp_f
    r.mp_b = a.mp_b + b.mp_b
    r.mds = a.mds + b.mds
    r.flam = a.flam + b.flam
    r.fav = a.fav + b.fav
    r.fturb = a.fturb + b.fturb
    r.fv_b = a.fv_b + b.fv_b
    return r


@wp.func
def rhs_sums_zero() -> RhsSums:
    a = RhsSums()
    a.cu_f = float(0.0)
    a.cu_b = float(0.0)
    a.cds = float(0.0)
    a.dd = float(0.0)
    a.kd = float(0.0)
    a.mp_f = wp.vec2(0.0, 0.0)
    a.mp_b = wp.vec2(0.0, 0.0)
    a.mds = wp.vec2(0.0, 0.0)
    a.flam = wp.vec2(0.0, 0.0)
    a.fav = wp.vec2(0.0, 0.0)
    a.fturb = wp.vec2(0.0, 0.0)
    a.fv_b = wp.vec2(0.0, 0.0)
    return a


@wp.func
def continuity_pressure_pair(prm: SPHParams, les: bool, fluid: bool, rhoi: float, rhoj: float, pi: float, pj: float,
                             ui: wp.vec2, uj: wp.vec2, G: wp.vec2, vj: float):
    """(C^u, M^p) of the pair ij in each scheme's form; a fluid–dummy pair in tension drops out where walls never
    pull."""
    c = float(0.0)
    mp = wp.vec2(0.0, 0.0)
    # ten < 0: the pair pulls (wall tension); its sign is that of the pressure term of each scheme
    ten = float(0.0)
    if les:
        c = continuity_monaghan(rhoj, ui - uj, G, vj)
        mp = pressure_monaghan(rhoi, rhoj, pi, pj, G, vj)
        ten = pi / (rhoi * rhoi) + pj / (rhoj * rhoj)
    else:
        c = continuity_velocity(rhoi, uj - ui, G, vj)
        mp = pressure_delta(pi, pj, G, vj)
        ten = pi + pj
    if not fluid and prm.wall_tension == 0 and ten < 0.0:
        # walls that never pull: a fluid–dummy pair in tension drops out whole, its force and the compression
        # it causes, so the wall does no work on the fluid it lets go. Clamping the force alone kept the
        # compression term, whose power V_i V_j p_i u_i·∇W fed the detaching fluid (docs/walls.md)
        c = 0.0
        mp = wp.vec2(0.0, 0.0)
    return c, mp


@wp.func
def shift_diffusion_pair(prm: SPHParams, a: RhsSums, ale_t: bool, ale_on: bool, fluid: bool, rhoi: float,
                         rhoj: float, ui: wp.vec2, uj: wp.vec2, dsi: wp.vec2, dsj: wp.vec2, gri: wp.vec2, ndi: float,
                         grad_rho: wp.array(dtype=wp.vec2), nu_delta: wp.array(dtype=float), j: int, rij: wp.vec2,
                         r2: float, G: wp.vec2, vj: float) -> RhsSums:
    """δ-LES-SPH: the shifting's pair terms of continuity and momentum (transport form or ALE pair sums) and the
    density diffusion D with its rate κ_i, added to `a` in this order."""
    if ale_t:
        # transport: ρ_i follows particles that move with u + δu (masses are fixed, so ρ_i V_i = m_i
        # must keep describing the area they cover; docs/continuity.md)
        a.cds += continuity_velocity(rhoi, dsj - dsi, G, vj)
    if ale_on:
        a.cds += continuity_shift(rhoi, rhoj, dsi, dsj, G, vj)
        a.mds += ale_shift(rhoi, rhoj, ui, uj, dsi, dsj, G, vj)
        if prm.ale_sun != 0:
            a.mds += ale_sun2019(rhoi, ui, dsj - dsi, G, vj)
    if fluid:
        dij = harmonic_mean(ndi, nu_delta[j])
        a.dd += density_diffusion(rhoi, rhoj, gri, grad_rho[j], -rij, r2, G, vj, dij)
        a.kd += density_diffusion_rate(rij, r2, G, vj, dij)
    return a


@wp.func
def viscous_pair(prm: SPHParams, les: bool, fluid: bool, nu: float, rhoi: float, rhoj: float, ui: wp.vec2,
                 uj: wp.vec2, mti: float, taui: wp.mat22, u: wp.array(dtype=wp.vec2), mu_t: wp.array(dtype=float),
                 tau: wp.array(dtype=wp.mat22), wall_mirror: wp.array(dtype=wp.mat22), j: int, nf: int,
                 rij: wp.vec2, r2: float, G: wp.vec2, vj: float):
    """(F^lam, F^AV, F^turb) of the pair ij. Dummies act with their mirrored velocity M_w ũ_w: no-slip −ũ_w
    (2 u_wall − ũ_w), free-slip the normal component reversed, so the wall exerts no shear but does resist the
    normal approach, as ghost particles do (Marrone et al. 2011). Without that normal viscous stress jets sliding
    along free-slip walls penetrate the dummy layers (docs/walls.md)."""
    uv = uj
    mtj = float(0.0)
    tauj = taui
    if fluid:  # each scheme loads only the neighbour field it uses (the pass is bound by its loads at large N)
        if les:
            tauj = tau[j]
        else:
            mtj = mu_t[j]
    else:
        uv = wall_mirror[j - nf] * u[j]
        mtj = mti
    uij = ui - uv
    fl = wp.vec2(0.0, 0.0)
    fa = wp.vec2(0.0, 0.0)
    ft = wp.vec2(0.0, 0.0)
    if les:
        fl = viscous_lo_shao(rhoi, rhoj, nu, uij, rij, r2, prm.visc_eta2, G, vj)
        if prm.av_alpha > 0.0:  # a numerical dissipation, booked apart from the physical viscosity (P_AV)
            fa = artificial_viscosity_monaghan(rhoi, rhoj, prm.c0, prm.h, prm.av_alpha, uij, rij, r2,
                                               prm.visc_eta2, G, vj)
        ft = sps_stress(rhoi, rhoj, taui, tauj, G, vj)
    else:
        fl = viscous_delta(prm.mu, uij, rij, r2, G, vj)
        mt = mti
        if fluid:
            mt = harmonic_mean(mti, mtj)
        ft = viscous_delta(mt, uij, rij, r2, G, vj)
    return fl, fa, ft


@wp.func
def rhs_gather(
    prm: SPHParams,
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    p: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    ds: wp.array(dtype=wp.vec2),
    grad_rho: wp.array(dtype=wp.vec2),
    mu_t: wp.array(dtype=float),
    nu_delta: wp.array(dtype=float),
    tau: wp.array(dtype=wp.mat22),
    fs: wp.array(dtype=int),
    wall_mirror: wp.array(dtype=wp.mat22),
    i: int,
    lane: int,
    n_lanes: int,
) -> RhsSums:
    """Every pair term of continuity and momentum for particle i, over the neighbour candidates of this lane
    (kernels/neighbors.py lane_query: one lane, the whole support; LANES_2D lanes, one cell each)."""
    nf = prm.n_fluid
    les = prm.scheme == SCHEME_LES_SPH
    xi = x[i]
    ui = u[i]
    rhoi = rho[i]
    pi = p[i]
    dsi = ds[i]
    gri = grad_rho[i]
    mti = mu_t[i]
    ndi = nu_delta[i]
    taui = tau[i]
    nu = prm.mu / prm.rho0
    ale_on = prm.ale_terms == ALE_PAIR and (prm.ale_free_surface != 0 or fs[i] == 0)
    ale_t = prm.ale_terms == ALE_TRANSPORT

    a = rhs_sums_zero()
    qp, qr = lane_query(prm, xi, lane, n_lanes)
    for j in wp.hash_grid_query(grid, qp, qr, member_of(prm, i)):
        if j == i:
            continue
        rij = xi - x[j]
        r = wp.length(rij)
        if r >= prm.support or r <= 0.0:
            continue
        r2 = r * r
        G = wendland_grad(rij, r, prm.h, prm.alpha)
        vj = vol[j]
        rhoj = rho[j]
        pj = p[j]
        fluid = j < nf
        # velocity of j in continuity / ALE terms: the wall velocity (0 in the tank frame) for dummies
        uj = wp.vec2(0.0, 0.0)
        dsj = wp.vec2(0.0, 0.0)
        if fluid:
            uj = u[j]
            dsj = ds[j]
        c, mp = continuity_pressure_pair(prm, les, fluid, rhoi, rhoj, pi, pj, ui, uj, G, vj)
        if not les:
            a = shift_diffusion_pair(prm, a, ale_t, ale_on, fluid, rhoi, rhoj, ui, uj, dsi, dsj, gri, ndi, grad_rho,
                                     nu_delta, j, rij, r2, G, vj)
        if fluid:
            a.cu_f += c
            a.mp_f += mp
        else:
            a.cu_b += c
            a.mp_b += mp
        fl, fa, ft = viscous_pair(prm, les, fluid, nu, rhoi, rhoj, ui, uj, mti, taui, u, mu_t, tau, wall_mirror, j, nf,
                                  rij, r2, G, vj)
        a.flam += fl
        a.fav += fa
        a.fturb += ft
        if not fluid:
            a.fv_b += fl + fa + ft
    return a


@wp.func
def rhs_finish(
    prm: SPHParams,
    i: int,
    a: RhsSums,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    p: wp.array(dtype=float),
    mass: wp.array(dtype=float),
    ds: wp.array(dtype=wp.vec2),
    grad_rho: wp.array(dtype=wp.vec2),
    mu_t: wp.array(dtype=float),
    nu_delta: wp.array(dtype=float),
    grad_u: wp.array(dtype=wp.mat22),
    kin: wp.array2d(dtype=wp.float64),
    stage: int,
    dxdt: wp.array(dtype=wp.vec2),
    dudt: wp.array(dtype=wp.vec2),
    drhodt: wp.array(dtype=float),
    sums: wp.array2d(dtype=wp.float64),
    maxs: wp.array2d(dtype=wp.float64),
):
    """From the pair sums of particle i: dr/dt, dû/dt, dρ/dt and its energy columns and maxima (those of its
    member mb: columns mb·N_SUM + SUM_*, mb·N_MAX + MAX_* at its slot il within the member, so each member's
    columns reduce in the tree of its solo run)."""
    mb = member_of(prm, i)
    il = i - mb * prm.nf_member
    os = mb * N_SUM_C
    om = mb * N_MAX_C
    xi = x[i]
    ui = u[i]
    rhoi = rho[i]
    pi = p[i]
    dsi = ds[i]
    gri = grad_rho[i]
    mti = mu_t[i]
    ndi = nu_delta[i]
    cu_f = a.cu_f
    cu_b = a.cu_b
    cds = a.cds
    dd = a.dd
    mp_f = a.mp_f
    mp_b = a.mp_b
    mds = a.mds
    flam = a.flam
    fav = a.fav
    fturb = a.fturb
    fv_b = a.fv_b
    if prm.ale_terms == ALE_GRADIENT:
        # the ALE terms of (33) in their continuum value: −ρ div δu + div(ρδu) = δu·∇ρ for continuity and
        # div(ρu⊗δu) − ρu div δu = ρ(δu·∇)u + u(δu·∇ρ) for momentum, with the renormalised ⟨∇ρ⟩^L and ∇u of
        # pass 1. Unlike the pair sums they carry no spurious source where the support is truncated
        # (free surface, thin jets), which is what made P(δu) positive there (docs/continuity.md)
        cds += wp.dot(dsi, gri)
        mds += rhoi * (grad_u[i] * dsi) + wp.dot(dsi, gri) * ui
    a_ct = wp.vec2(0.0, 0.0)
    if prm.wall_contact != 0:
        a_ct = wall_contact_acceleration(prm, xi)
        mp_b += rhoi * a_ct  # a wall force: counted in P_B and F_y^wall, and reported alone as P_contact
    g_eff = stage_g_eff(prm.g, kin, stage, mb)
    force = mp_f + mp_b + mds + flam + fav + fturb
    acc = force / rhoi + g_eff
    drho = cu_f + cu_b + cds + dd
    dxdt[i] = ui + dsi
    dudt[i] = acc
    drhodt[i] = drho

    # --- per-particle energy terms, float64 (spec §4.3)
    m = wp.float64(mass[i])
    vi = m / wp.float64(rhoi)
    ux = wp.float64(ui[0])
    uy = wp.float64(ui[1])
    pr = wp.float64(pi) / wp.float64(rhoi)
    g = prm.g64
    half = wp.float64(0.5)
    vt = kin[stage, mb * N_KIN_C + 2]
    yt = kin[stage, mb * N_KIN_C + 1]
    sums[os + SUM_EK, il] = half * m * (ux * ux + uy * uy)
    sums[os + SUM_EP, il] = m * g * wp.float64(xi[1])
    sums[os + SUM_EC, il] = m * eos_energy(wp.float64(rhoi), wp.float64(prm.rho0), wp.float64(prm.c0), prm.eos_gamma)
    sums[os + SUM_MV, il] = m * uy
    sums[os + SUM_MU, il] = m * ux
    sums[os + SUM_PV, il] = vi * (ux * wp.float64(flam[0]) + uy * wp.float64(flam[1]))
    sums[os + SUM_PVT, il] = vi * (ux * wp.float64(fturb[0]) + uy * wp.float64(fturb[1]))
    sums[os + SUM_PD, il] = vi * pr * wp.float64(dd)
    p_s_rho = vi * pr * wp.float64(cds)
    p_s_g = g * m * wp.float64(dsi[1])
    sums[os + SUM_PS, il] = vi * (ux * wp.float64(mds[0]) + uy * wp.float64(mds[1])) + p_s_rho + p_s_g
    sums[os + SUM_PSR, il] = p_s_rho
    sums[os + SUM_PSG, il] = p_s_g
    sums[os + SUM_PAV, il] = vi * (ux * wp.float64(fav[0]) + uy * wp.float64(fav[1]))
    sums[os + SUM_PB, il] = vi * (ux * wp.float64(mp_b[0]) + uy * wp.float64(mp_b[1])) + vi * pr * wp.float64(cu_b)
    a_ff = vi * (ux * wp.float64(mp_f[0]) + uy * wp.float64(mp_f[1]))
    c_ff = vi * pr * wp.float64(cu_f)
    sums[os + SUM_RFF, il] = a_ff + c_ff
    sums[os + SUM_RFF_ABS, il] = wp.abs(a_ff) + wp.abs(c_ff)
    sums[os + SUM_FDYN, il] = m * wp.float64(acc[1])
    sums[os + SUM_FWALL, il] = vi * wp.float64(mp_b[1] + fv_b[1])
    vyi = uy + vt
    sums[os + SUM_EKI, il] = half * m * (ux * ux + vyi * vyi)
    sums[os + SUM_EPI, il] = m * g * (wp.float64(xi[1]) + yt)
    sums[os + SUM_MASS, il] = m
    sums[os + SUM_PCT, il] = m * (ux * wp.float64(a_ct[0]) + uy * wp.float64(a_ct[1]))

    maxs[om + MAX_ACC, il] = wp.float64(wp.length(acc))
    maxs[om + MAX_NUEFF, il] = wp.float64((prm.mu + mti) / rhoi)
    maxs[om + MAX_NUD, il] = wp.float64(ndi)
    maxs[om + MAX_KD, il] = wp.float64(a.kd)
    maxs[om + MAX_U, il] = wp.float64(wp.length(ui))
    maxs[om + MAX_P, il] = wp.float64(pi)
    maxs[om + MAX_NEGP, il] = wp.float64(-pi)
    maxs[om + MAX_MUT, il] = wp.float64(mti / prm.mu)
    maxs[om + MAX_BAD, il] = health_flag(prm, xi, acc, drho)
    maxs[om + MAX_PEN, il] = wp.float64(wall_penetration(prm, xi))


@wp.kernel
def fluid_rhs(
    prm: SPHParams,
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    p: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    mass: wp.array(dtype=float),
    ds: wp.array(dtype=wp.vec2),
    grad_rho: wp.array(dtype=wp.vec2),
    mu_t: wp.array(dtype=float),
    nu_delta: wp.array(dtype=float),
    tau: wp.array(dtype=wp.mat22),
    grad_u: wp.array(dtype=wp.mat22),
    fs: wp.array(dtype=int),
    wall_mirror: wp.array(dtype=wp.mat22),
    kin: wp.array2d(dtype=wp.float64),
    stage: int,
    # outputs
    dxdt: wp.array(dtype=wp.vec2),
    dudt: wp.array(dtype=wp.vec2),
    drhodt: wp.array(dtype=float),
    sums: wp.array2d(dtype=wp.float64),
    maxs: wp.array2d(dtype=wp.float64),
):
    """Pass 2, one thread per fluid particle."""
    i = wp.tid()
    a = rhs_gather(prm, grid, x, u, rho, p, vol, ds, grad_rho, mu_t, nu_delta, tau, fs, wall_mirror, i, 0, 1)
    rhs_finish(prm, i, a, x, u, rho, p, mass, ds, grad_rho, mu_t, nu_delta, grad_u, kin, stage, dxdt, dudt, drhodt,
               sums, maxs)


@wp.kernel
def fluid_rhs_lanes(
    prm: SPHParams,
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    p: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    ds: wp.array(dtype=wp.vec2),
    grad_rho: wp.array(dtype=wp.vec2),
    mu_t: wp.array(dtype=float),
    nu_delta: wp.array(dtype=float),
    tau: wp.array(dtype=wp.mat22),
    fs: wp.array(dtype=int),
    wall_mirror: wp.array(dtype=wp.mat22),
    n_lanes: int,
    part: wp.array(dtype=RhsSums),
):
    """Pass 2 split over n_lanes threads per particle (launch dim (n_fluid, n_lanes)): at small N one thread per
    particle leaves the GPU mostly idle while each walks ~45 neighbours in series (docs/performance.md)."""
    i, lane = wp.tid()
    part[i * n_lanes + lane] = rhs_gather(prm, grid, x, u, rho, p, vol, ds, grad_rho, mu_t, nu_delta, tau, fs,
                                          wall_mirror, i, lane, n_lanes)


@wp.kernel
def fluid_rhs_combine(
    prm: SPHParams,
    part: wp.array(dtype=RhsSums),
    n_lanes: int,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    p: wp.array(dtype=float),
    mass: wp.array(dtype=float),
    ds: wp.array(dtype=wp.vec2),
    grad_rho: wp.array(dtype=wp.vec2),
    mu_t: wp.array(dtype=float),
    nu_delta: wp.array(dtype=float),
    grad_u: wp.array(dtype=wp.mat22),
    kin: wp.array2d(dtype=wp.float64),
    stage: int,
    # outputs
    dxdt: wp.array(dtype=wp.vec2),
    dudt: wp.array(dtype=wp.vec2),
    drhodt: wp.array(dtype=float),
    sums: wp.array2d(dtype=wp.float64),
    maxs: wp.array2d(dtype=wp.float64),
):
    """The lanes' pair sums added in lane order (deterministic), then the same finish as ``fluid_rhs``."""
    i = wp.tid()
    a = part[i * n_lanes]
    for lane in range(1, n_lanes):
        a = rhs_sums_add(a, part[i * n_lanes + lane])
    rhs_finish(prm, i, a, x, u, rho, p, mass, ds, grad_rho, mu_t, nu_delta, grad_u, kin, stage, dxdt, dudt, drhodt,
               sums, maxs)


def launch_fluid_rhs(model, f, x, u, rho, mass, s):
    """Pass 2 at stage s into the StageFields f: k = (dr/dt, dû/dt, dρ/dt), the budget columns and maxima; one
    thread per fluid particle, or f.lanes lanes + combine."""
    prm, nf, K, gid = model.params, model.n_fluid, f.lanes, f.grid.id
    out = [f.kx, f.ku, f.kr, f.sums, f.maxs]
    if K > 1:
        wp.launch(fluid_rhs_lanes, (nf, K),
                  inputs=[prm, gid, x, u, rho, f.p, f.vol, f.ds, f.grad_rho, f.mu_t, f.nu_delta, f.tau, f.fs,
                          model.wall_mirror, K, f.part_rhs])
        wp.launch(fluid_rhs_combine, nf,
                  inputs=[prm, f.part_rhs, K, x, u, rho, f.p, mass, f.ds, f.grad_rho, f.mu_t, f.nu_delta, f.grad_u,
                          f.kin, s], outputs=out)
    else:
        wp.launch(fluid_rhs, nf,
                  inputs=[prm, gid, x, u, rho, f.p, f.vol, mass, f.ds, f.grad_rho, f.mu_t, f.nu_delta, f.tau, f.grad_u,
                          f.fs, model.wall_mirror, f.kin, s], outputs=out)
