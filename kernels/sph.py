"""Shared SPH building blocks: the parameter struct, the Wendland C2 kernel, the linear EOS.

Symbols follow Marrone et al. (2021) and ``docs/architecture.md`` (symbol table):
h = 2Δr (smoothing length), support 2h = l = 4Δr, α_D = 7/(4πh²); les-sph may run a shorter h
(numerics.h_over_dr, the classical 1.3Δr), with l = 4Δr unused there.
"""
import warp as wp

wp.set_module_options({"enable_backward": False})

# Scheme codes (static choices live in the params struct, so one kernel serves both schemes)
SCHEME_DELTA_LES = wp.constant(0)
SCHEME_LES_SPH = wp.constant(1)
# How the ALE shifting terms of (33) are evaluated (numerics.ale_terms)
ALE_NONE = wp.constant(0)
ALE_PAIR = wp.constant(1)  # the pair sums as printed in (33)
ALE_GRADIENT = wp.constant(2)  # their continuum value δu·∇ρ, ρ(δu·∇)u + u(δu·∇ρ) from the renormalised gradients
ALE_TRANSPORT = wp.constant(3)  # continuity follows the particles, −ρ_i Σ_j δu_ji·∇W V_j; momentum without ALE terms
# Which particles lose the normal component of the shifting velocity (numerics.shifting_surface)
SHIFT_FLAGGED = wp.constant(0)  # free-surface and vicinity particles: (I − n⊗n) δu (spec §2.7)
SHIFT_TRUNCATED = wp.constant(1)  # every particle in proportion to the truncation of its support (docs/shifting.md)


@wp.struct
class SPHParams:
    """Everything a kernel needs about the case, passed by value at launch (no recompile on change)."""

    n_fluid: int  # fluid particles occupy indices [0, n_fluid); boundary (dummy) particles follow
    n_total: int
    n_members: int  # members of a batch (warpsph/batch.py; 1 for a solo run): fluid of member 0, 1, ..., then
    nf_member: int  # the dummies of member 0, 1, ...: each member's nf_member fluid and nb_member dummy slots
    nb_member: int  # are contiguous
    dr: float  # lattice spacing Δr (= Δy)
    h: float  # smoothing length h = numerics.h_over_dr · Δr (2Δr; les-sph's case file 1.3Δr)
    support: float  # kernel support radius 2h (= l = 4Δr at h = 2Δr)
    cell: float  # neighbour-grid cell width, support / cell_span (set by the solver; kernels/neighbors.py)
    cell_span: int  # grid cells per support radius m: a query visits (2m + 1)² cells
    alpha: float  # Wendland C2 normalisation 7 / (4 π h²)
    w_dr: float  # W(Δr), reference value of the shifting law (37)
    rho0: float
    c0: float  # sound speed at ρ0
    eos_gamma: int  # EOS exponent γ: 1 linear (eq. 33), 7 Tait (les-sph only)
    mu: float  # dynamic viscosity μ = ρ0 ν
    g: float  # gravity magnitude (tank frame adds a_tank)
    g64: wp.float64  # the same in float64, for the energy sums (E_P must match the host's M g y exactly)
    l_filter: float  # LES filter length l = 4Δr
    C_S: float  # Smagorinsky constant of (36)
    C_delta: float  # δ-term constant of (34)
    shift_coef: float  # Ma · l · c0 = U_max · l  of (37)
    shift_R: float
    shift_n: float
    shifting: int  # 1: particle shifting on
    ale_terms: int  # ALE_NONE, ALE_PAIR or ALE_GRADIENT: the shifting terms C^δu, M^δu of (33)
    ale_free_surface: int  # 0: no ALE terms for free-surface / vicinity particles (diagnostic)
    ale_sun: int  # 1: add −ρ_i u_i Σ δu_ji·∇W V_j (Sun et al. 2019), spec §2.6
    shift_cap: float  # |δu_i| ≤ shift_cap · max_j |u_ij|, the robustness cap of (37) (paper: 1/2)
    shift_surface: int  # SHIFT_FLAGGED or SHIFT_TRUNCATED
    shift_local: float  # κ / U_max: the coefficient is shift_coef · min(1, shift_local · max_j |u_ij|); 0: U_max
    shift_zone_off: int  # 1: δu = 0 at free-surface and vicinity particles (numerics.shifting_zone = "off")
    shift_trunc: float  # τ_t: |Γ_i| h at which the whole component of δu along Γ_i is removed (SHIFT_TRUNCATED)
    shift_trunc_bottom: float  # b: unflagged particles with y < b h keep that component, ramped in up to (b + 1) h
    shift_wall_clip: float  # free-surface/vicinity particles: no δu into a wall closer than this (0: off)
    wall_contact: int  # 1: the contact spring of boundary.wall_contact_acceleration acts within Δr/4 of a wall
    wall_wet: int  # 1: a dummy's volume is scaled by the fluid fill at its mirror node (kernels/boundary.py dummy_wetness)
    wall_tension: int  # 1: fluid–dummy pressure pairs may attract; 0: a pair in tension drops out (kernels/rhs.py)
    scheme: int  # SCHEME_DELTA_LES or SCHEME_LES_SPH
    lambda_fs: float  # λ ≤ this: free surface (Marrone 2010)
    lambda_int: float  # λ > this: interior
    lambda_noshift: float  # λ < this: no shifting (splash / isolated)
    lambda_sing: float  # λ_min(L) < this: L^-1 := I (singular renormalisation)
    scan_radius: float  # radius of the scan-region disk (absolute, default h)
    sps_smag: float  # les-sph: (C_s Δ)²
    sps_blin: float  # les-sph: (2/3) C_I Δ²
    visc_eta2: float  # les-sph Lo & Shao regulariser η² = 0.01 h²
    av_alpha: float  # les-sph: Monaghan's artificial viscosity α (0: off, the spec's reading of the paper)
    L: float  # tank length (for health checks)
    wall_tol: float  # a particle counts as outside the tank beyond the first dummy layer (Δr/2 past the wall)
    D: float  # tank height


@wp.func
def member_of(prm: SPHParams, i: int):
    """The batch member of slot i (the hash grid's group of the particle, warpsph/batch.py; 0 in a solo run)."""
    if prm.n_members <= 1:
        return 0
    if i < prm.n_fluid:
        return i / prm.nf_member
    return (i - prm.n_fluid) / prm.nb_member


@wp.func
def wendland_w(r: float, h: float, alpha: float):
    """Wendland C2 in 2D: W = α_D (1 − q/2)^4 (1 + 2q), q = r/h ≤ 2."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return alpha * t * t * t * t * (1.0 + 2.0 * q)


@wp.func
def wendland_grad(rij: wp.vec2, r: float, h: float, alpha: float):
    """∇_i W_ij = −(5 α_D / h²)(1 − q/2)³ r_ij  (regular at r → 0, antisymmetric in i, j)."""
    q = r / h
    if q >= 2.0:
        return wp.vec2(0.0, 0.0)
    t = 1.0 - 0.5 * q
    return rij * (-5.0 * alpha / (h * h) * t * t * t)


@wp.func
def wall_gaps(prm: SPHParams, xi: wp.vec2):
    """Signed distances of a point to the four wall lines of the tank frame, positive inside:
    (x, L − x, y, D − y) for the left, right, bottom and roof walls (inward normals +x, −x, +y, −y)."""
    return wp.vec4(xi[0], prm.L - xi[0], xi[1], prm.D - xi[1])


@wp.func
def wall_normal(k: int):
    """Inward unit normal of wall k in the order of `wall_gaps`."""
    if k == 0:
        return wp.vec2(1.0, 0.0)
    if k == 1:
        return wp.vec2(-1.0, 0.0)
    if k == 2:
        return wp.vec2(0.0, 1.0)
    return wp.vec2(0.0, -1.0)


@wp.func
def eos_pressure(rho: float, rho0: float, c0: float, gamma: int):
    """Equation of state p = (ρ0 c0²/γ)[(ρ/ρ0)^γ − 1], with c0 the sound speed at ρ0 for every γ.

    γ = 1 is the linear EOS p = c0² (ρ − ρ0) of the paper's eq. (33), written as such so that δ-LES-SPH's pressure
    is the same float to the last bit; γ = 7 is Tait's, the EOS of Monaghan 1994 (les-sph only,
    docs/les_sph.md). (1 + d)^γ − 1 with d = (ρ − ρ0)/ρ0 is built by f ← f + d(1 + f), free of the cancellation of
    pow(ρ/ρ0, γ) − 1, which in float32 costs 0.1 Pa of a 300 Pa hydrostatic pressure."""
    if gamma == 1:
        return c0 * c0 * (rho - rho0)
    d = (rho - rho0) / rho0
    f = d
    for _k in range(gamma - 1):
        f = f + d * (1.0 + f)
    return rho0 * c0 * c0 / float(gamma) * f


@wp.func
def eos_density(p: float, rho0: float, c0: float, gamma: int):
    """Inverse of `eos_pressure` (the dummy particles' density from their pressure). Tait's EOS has no density
    below p = −ρ0c0²/γ; a tension beyond it (never reached by fluid the EOS itself produced) maps to 1e-3 ρ0."""
    if gamma == 1:
        return rho0 + p / (c0 * c0)
    b = 1.0 + float(gamma) * p / (rho0 * c0 * c0)
    if b <= 0.0:
        return 1.0e-3 * rho0
    return rho0 * wp.pow(b, 1.0 / float(gamma))


@wp.func
def eos_energy(rho: wp.float64, rho0: wp.float64, c0: wp.float64, gamma: int):
    """Elastic energy per unit mass e(ρ) = ∫_ρ0^ρ p/ρ'² dρ' of `eos_pressure`, in float64 (E_C of eq. 12 is Σ m e):
    γ = 1: c0² [ln(ρ/ρ0) + ρ0/ρ − 1]; otherwise (c0²/γ) [(ρ/ρ0)^(γ−1)/(γ−1) + ρ0/ρ − γ/(γ−1)].
    Its derivative is exactly the p/ρ² the momentum and continuity sums use, so the budget closes for either."""
    one = wp.float64(1.0)
    x = rho / rho0
    if gamma == 1:
        return c0 * c0 * (wp.log(x) + one / x - one)
    g = wp.float64(gamma)
    xg = one
    for _k in range(gamma - 1):
        xg = xg * x
    return c0 * c0 / g * (xg / (g - one) + one / x - g / (g - one))


@wp.func
def safe_inverse(L: wp.mat22, lam_min: float, lam_sing: float):
    """L^-1, or the identity where the renormalisation is singular (splashes, isolated particles)."""
    if lam_min < lam_sing:
        return wp.identity(n=2, dtype=float)
    return wp.inverse(L)


@wp.func
def sym_min_eig(L: wp.mat22):
    """Smallest eigenvalue of the symmetric part of a 2×2 matrix."""
    a = L[0, 0]
    d = L[1, 1]
    b = 0.5 * (L[0, 1] + L[1, 0])
    m = 0.5 * (a + d)
    s = wp.sqrt(0.25 * (a - d) * (a - d) + b * b)
    return m - s


@wp.func
def strain_norm(G: wp.mat22):
    """‖D‖ = sqrt(2 D:D), D = ½(∇u + ∇uᵀ), in 2D."""
    d11 = G[0, 0]
    d22 = G[1, 1]
    d12 = 0.5 * (G[0, 1] + G[1, 0])
    return wp.sqrt(2.0 * (d11 * d11 + d22 * d22 + 2.0 * d12 * d12))


@wp.func
def int_power(x: float, n: int):
    """x^n for a small integer n ≥ 0 by repeated multiplication: wp.pow with a float exponent costs a log and an
    exp per pair in the shifting sum of (37)."""
    r = float(1.0)
    for _k in range(n):
        r = r * x
    return r


@wp.func
def harmonic_mean(a: float, b: float):
    """2ab/(a+b), zero when both vanish (μ_ij^T of (36), δ_ij of (34))."""
    s = a + b
    if s <= 0.0:
        return 0.0
    return 2.0 * a * b / s


@wp.func
def to_vec3(x: wp.vec2):
    return wp.vec3(x[0], x[1], 0.0)


@wp.kernel
def eos_update(prm: SPHParams, rho: wp.array(dtype=float), mass: wp.array(dtype=float),
               p: wp.array(dtype=float), vol: wp.array(dtype=float)):
    """Fluid pressure from the EOS and volume V_i = m_i/ρ_i (masses are constant, paper Sec. V)."""
    i = wp.tid()
    r = rho[i]
    p[i] = eos_pressure(r, prm.rho0, prm.c0, prm.eos_gamma)
    vol[i] = mass[i] / r


def launch_eos(model, f, rho, mass):
    """p_i and V_i of the fluid particles from their densities (StageFields f)."""
    wp.launch(eos_update, model.n_fluid, inputs=[model.params, rho, mass, f.p, f.vol])
