"""Measurements of the recorded rows (docs/output.md): wave gauges and the force of the fluid on each wall.

Both run in the recorder's launches at the first stage of a step (the state at t_n), only on the steps that
record a row (the same rule as ``record.record_row``), and never feed back into the physics.

* Wave gauge at x = x_g (tank frame): the kernel fill φ(y) = Σ_j W(|(x_g, y) − x_j|) V_j over the fluid, sampled
  every Δr/4 along the vertical line; η is the highest y with φ ≥ 1/2 (linear between the samples), the classical
  SPH gauge (an interpolated level of the fluid's indicator function; a lone particle reaches φ = W(0) Δr² ≈ 0.14,
  so only fluid at least two layers thick counts); 0 where the line is dry.
* Wall force F_w = −Σ_{d∈w} Σ_{i∈F} V_i [M^p_id + F^v_id]: the fluid–dummy pair terms of the RHS (kernels/rhs.py,
  the same functions) summed per dummy, with the opposite sign (the force of the fluid on the wall, spec §(wall
  force)); a corner dummy gives its x part to the lateral wall and its y part to the bottom or the roof. The
  contact spring (``numerics.wall_contact``) of wall k on a fluid particle is booked once, by the dummy of the first
  layer of wall k whose span along the wall holds the particle's projection (``contact_share``; the owners:
  warpsph.recorder ``contact_owners``), so the four walls add up to −F_y_wall of the RHS (to float32 rounding of
  the pair terms) as long as such a particle stays within a support of that dummy.
"""
import warp as wp

from .neighbors import lane_query
from .rhs import continuity_pressure_pair, viscous_pair
from .sph import SCHEME_LES_SPH, SPHParams, wall_gaps, wall_normal, wendland_grad, wendland_w

wp.set_module_options({"enable_backward": False})

WALLS = ("bottom", "roof", "left", "right")
WALL_COLUMNS = [f"F_{w}_{c}" for w in WALLS for c in "xy"]
N_WALL_COL = wp.constant(len(WALL_COLUMNS))
GAUGE_LEVEL = wp.constant(0.5)  # the fill φ that marks the surface
GAUGE_SAMPLES_PER_DR = 4


@wp.func
def records_row(step: wp.array(dtype=int), dt: wp.array(dtype=wp.float64), every: int, force: int):
    """Whether this step records a series row (the rule of record.record_row)."""
    if force != 0:
        return True
    return dt[0] > wp.float64(0.0) and step[0] % every == 0


@wp.kernel
def gauge_fill(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), vol: wp.array(dtype=float),
               xg: wp.array(dtype=float), dy: float, step: wp.array(dtype=int), dt: wp.array(dtype=wp.float64),
               every: int, force: int, member: int, fill: wp.array2d(dtype=float)):
    """φ(x_g, k dy) = Σ_j W V_j over the fluid of batch member `member`, one thread per gauge and sample."""
    g, k = wp.tid()
    if not records_row(step, dt, every, force):
        return
    xp = wp.vec2(xg[g], float(k) * dy)
    s = float(0.0)
    for j in wp.hash_grid_query(grid, wp.vec3(xp[0], xp[1], 0.0), prm.support, member):
        if j < prm.n_fluid:
            r = wp.length(xp - x[j])
            if r < prm.support:
                s += wendland_w(r, prm.h, prm.alpha) * vol[j]
    fill[g, k] = s


@wp.kernel
def gauge_level(fill: wp.array2d(dtype=float), dy: float, eta: wp.array(dtype=wp.float64)):
    """η of gauge g: the highest sample with φ ≥ 1/2, interpolated to the crossing above it; 0 if none."""
    g = wp.tid()
    n = fill.shape[1]
    val = wp.float64(0.0)
    k = n - 1
    while k >= 0:
        fk = fill[g, k]
        if fk >= GAUGE_LEVEL:
            y = wp.float64(k) * wp.float64(dy)
            if k < n - 1:
                fu = fill[g, k + 1]
                y = y + wp.float64(dy) * wp.float64(fk - GAUGE_LEVEL) / wp.float64(fk - fu)
            val = y
            break
        k = k - 1
    eta[g] = val


@wp.func
def contact_share(prm: SPHParams, xi: wp.vec2, k: int, span: wp.vec2):
    """The contact spring of wall k on a particle at xi (kernels/boundary.py wall_contact_acceleration, the term of
    that wall) where its coordinate along the wall lies in [span[0], span[1]), else 0."""
    a = wp.vec2(0.0, 0.0)
    along = xi[1]
    if k >= 2:
        along = xi[0]
    gap = wall_gaps(prm, xi)[k]
    dc = 0.25 * prm.dr
    if gap < dc and along >= span[0] and along < span[1]:
        a = (prm.c0 * prm.c0 / (4.0 * prm.dr * prm.dr) * (dc - gap)) * wall_normal(k)
    return a


@wp.kernel
def wall_force(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
               rho: wp.array(dtype=float), p: wp.array(dtype=float), vol: wp.array(dtype=float),
               mass: wp.array(dtype=float), mu_t: wp.array(dtype=float), tau: wp.array(dtype=wp.mat22),
               wall_mirror: wp.array(dtype=wp.mat22), side: wp.array2d(dtype=int), contact: wp.array(dtype=int),
               span: wp.array(dtype=wp.vec2), step: wp.array(dtype=int), dt: wp.array(dtype=wp.float64), every: int,
               force: int, member: int, vals: wp.array2d(dtype=wp.float64)):
    """Dummy d's share of its walls' force: −Σ_i V_i (M^p + F^v)_id over its fluid neighbours (and, for a dummy
    of a first layer, contact[d] = its wall in the order of ``wall_gaps``, the contact spring on the particles whose
    projection lies in span[d]), into the columns side[d, 0] (x) and side[d, 1] (y) of vals (float64 per dummy,
    reduced by the recorder). b counts the dummies of batch member `member` (0 in a solo run)."""
    b = wp.tid()
    if not records_row(step, dt, every, force):
        return
    nf = prm.n_fluid
    d = nf + member * prm.nb_member + b
    les = prm.scheme == SCHEME_LES_SPH
    nu = prm.mu / prm.rho0
    xd = x[d]
    rhod = rho[d]
    pd = p[d]
    vd = vol[d]
    zero = wp.vec2(0.0, 0.0)
    fx = wp.float64(0.0)
    fy = wp.float64(0.0)
    qp, qr = lane_query(prm, xd, 0, 1)
    for i in wp.hash_grid_query(grid, qp, qr, member):
        if i >= nf:
            continue
        rij = x[i] - xd  # r_i − r_d: the RHS's pair seen from the fluid particle i
        r = wp.length(rij)
        if r >= prm.support or r <= 0.0:
            continue
        G = wendland_grad(rij, r, prm.h, prm.alpha)
        rhoi = rho[i]
        ui = u[i]
        cu, mp = continuity_pressure_pair(prm, les, False, rhoi, rhod, p[i], pd, ui, zero, G, vd)
        fl, fa, ft = viscous_pair(prm, les, False, nu, rhoi, rhod, ui, zero, mu_t[i], tau[i], u, mu_t, tau,
                                  wall_mirror, d, nf, rij, r * r, G, vd)
        fi = mp + fl + fa + ft
        if contact[b] >= 0 and prm.wall_contact != 0:
            fi = fi + rhoi * contact_share(prm, x[i], contact[b], span[b])
        vi = wp.float64(mass[i]) / wp.float64(rhoi)
        fx -= vi * wp.float64(fi[0])
        fy -= vi * wp.float64(fi[1])
    for col in range(N_WALL_COL):
        vals[col, b] = wp.float64(0.0)
    vals[side[b, 0], b] = fx
    vals[side[b, 1], b] = fy
