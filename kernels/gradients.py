"""First neighbour pass of every RK stage: renormalisation and gradients (paper eqs. 34–36, spec §2.4–2.7).

For each fluid particle i over all neighbours j (fluid and dummies):
    L_i      = Σ_j (r_j − r_i) ⊗ ∇_i W_ij V_j                          renormalisation matrix (35)
    λ_i      = λ_min(L_i)                                               free-surface indicator
    ⟨∇ρ⟩^L_i = L_i^-1 Σ_j (ρ_j − ρ_i) ∇_i W_ij V_j                      (35)
    (∇u)_i   = Σ_j (u_j − u_i) ⊗ (L_i^-1 ∇_i W_ij) V_j                  (spec §2.5; dummies use M_w ũ_w)
    ν_i      = −L_i^-1 Σ_j ∇_i W_ij V_j,  n_i = ν_i/|ν_i|               outward normal (spec §2.7)
    Γ_i      = Σ_j ∇_i W_ij V_j,  Σ_j W_ij V_j (+ W(0) V_i)              truncation vector and kernel fill
    ‖D_i‖, μ_i^T = ρ0 (C_S l)² ‖D_i‖ (36),  ν_i^δ = (C_δ l)² ‖D_i‖ (34) (kernels/turbulence.py), ω_i = ∂v/∂x − ∂u/∂y
and the raw shifting sum Σ_j [1 + R (W_ij/W(Δr))^n] ∇_i W_ij V_j of (37) with max_{j∈F} |u_ij| for its cap.
les-sph (spec §8) uses the un-renormalised ∇u (as DualSPHysics) and stores the SPS stress τ/ρ of
kernels/turbulence.py.
Where λ_min(L_i) < λ_sing, L_i^-1 := I (splashes; the choice is not in the paper).
"""
import warp as wp

from .neighbors import lane_query
from .turbulence import smagorinsky_delta_les, sps_closure
from .sph import (SCHEME_LES_SPH, SPHParams, int_power, member_of, safe_inverse, strain_norm, sym_min_eig,
                  wendland_grad, wendland_w)

wp.set_module_options({"enable_backward": False})


@wp.struct
class GradSums:
    """The neighbour sums of pass 1 for one fluid particle (or one lane's share; kernels combine lanes)."""

    Lm: wp.mat22  # Σ (r_j − r_i) ⊗ ∇W V_j
    grho: wp.vec2  # Σ (ρ_j − ρ_i) ∇W V_j
    gu: wp.mat22  # Σ (u_j − u_i) ⊗ ∇W V_j
    gsum: wp.vec2  # Σ ∇W V_j
    wsum: float  # Σ W V_j (neighbours only; the finish adds the particle's own W(0) V_i)
    ssum: wp.vec2  # Σ [1 + R (W/W(Δr))^n] ∇W V_j
    umax: float  # max_{j∈F} |u_ij|
    nn: int  # neighbours


@wp.func
def grad_sums_add(a: GradSums, b: GradSums) -> GradSums:
    r = GradSums()
    r.Lm = a.Lm + b.Lm
    r.grho = a.grho + b.grho
    r.gu = a.gu + b.gu
    r.gsum = a.gsum + b.gsum
    r.wsum = a.wsum + b.wsum
    r.ssum = a.ssum + b.ssum
    r.umax = wp.max(a.umax, b.umax)
    r.nn = a.nn + b.nn
    return r


@wp.func
def gradient_gather(
    prm: SPHParams,
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    wall_mirror: wp.array(dtype=wp.mat22),
    i: int,
    lane: int,
    n_lanes: int,
) -> GradSums:
    """The sums of pass 1 over the neighbours in this lane's cells (kernels/neighbors.py lane_query)."""
    xi = x[i]
    ui = u[i]
    rhoi = rho[i]
    a = GradSums()
    a.Lm = wp.mat22(0.0)
    a.grho = wp.vec2(0.0, 0.0)
    a.gu = wp.mat22(0.0)
    a.gsum = wp.vec2(0.0, 0.0)
    a.wsum = float(0.0)
    a.ssum = wp.vec2(0.0, 0.0)
    a.umax = float(0.0)
    a.nn = int(0)
    qp, qr = lane_query(prm, xi, lane, n_lanes)
    for j in wp.hash_grid_query(grid, qp, qr, member_of(prm, i)):
        if j == i:
            continue
        rij = xi - x[j]
        r = wp.length(rij)
        if r >= prm.support or r <= 0.0:
            continue
        G = wendland_grad(rij, r, prm.h, prm.alpha)
        vj = vol[j]
        uj = u[j]
        if j < prm.n_fluid:
            a.umax = wp.max(a.umax, wp.length(ui - uj))
        else:
            uj = wall_mirror[j - prm.n_fluid] * uj  # velocity seen by ∇u at the wall (cap: fluid only, spec §2.6)
        a.Lm += wp.outer(-rij, G) * vj
        a.grho += (rho[j] - rhoi) * vj * G
        a.gu += wp.outer(uj - ui, G) * vj
        a.gsum += vj * G
        w = wendland_w(r, prm.h, prm.alpha)
        a.wsum += w * vj
        wr = w / prm.w_dr
        a.ssum += (1.0 + prm.shift_R * int_power(wr, int(prm.shift_n))) * vj * G
        a.nn += 1
    return a


@wp.func
def gradient_finish(
    prm: SPHParams,
    i: int,
    a: GradSums,
    rho: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    lam_out: wp.array(dtype=float),
    normal_out: wp.array(dtype=wp.vec2),
    grad_rho_out: wp.array(dtype=wp.vec2),
    grad_u_out: wp.array(dtype=wp.mat22),
    mu_t_out: wp.array(dtype=float),
    nu_delta_out: wp.array(dtype=float),
    tau_out: wp.array(dtype=wp.mat22),
    vort_out: wp.array(dtype=float),
    shift_sum_out: wp.array(dtype=wp.vec2),
    uij_max_out: wp.array(dtype=float),
    n_neigh_out: wp.array(dtype=int),
    gamma_out: wp.array(dtype=wp.vec2),
    fill_out: wp.array(dtype=float),
):
    """From the sums of particle i: λ_i, L_i^-1 and everything of pass 1 that depends on them."""
    rhoi = rho[i]
    Lm = a.Lm
    grho = a.grho
    gu = a.gu
    gsum = a.gsum
    lam = sym_min_eig(Lm)
    Linv = safe_inverse(Lm, lam, prm.lambda_sing)
    if prm.scheme != SCHEME_LES_SPH:
        gu = gu * wp.transpose(Linv)  # (∇u)[a][b] = Σ du[a] (L^-1 G)[b] V
    nvec = -(Linv * gsum)
    nl = wp.length(nvec)
    if nl > 0.0:
        nvec = nvec / nl
    dn = strain_norm(gu)
    tau = wp.mat22(0.0)
    mu_t = float(0.0)
    nud = float(0.0)
    if prm.scheme == SCHEME_LES_SPH:
        mu_t, tau = sps_closure(prm, rhoi, gu, dn)
    else:
        mu_t, nud = smagorinsky_delta_les(prm, dn)
    lam_out[i] = lam
    normal_out[i] = nvec
    grad_rho_out[i] = Linv * grho
    grad_u_out[i] = gu
    mu_t_out[i] = mu_t
    nu_delta_out[i] = nud
    tau_out[i] = tau
    vort_out[i] = gu[1, 0] - gu[0, 1]
    shift_sum_out[i] = a.ssum
    uij_max_out[i] = a.umax
    n_neigh_out[i] = a.nn
    gamma_out[i] = gsum
    fill_out[i] = a.wsum + wendland_w(0.0, prm.h, prm.alpha) * vol[i]


@wp.kernel
def renormalised_gradients(
    prm: SPHParams,
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    wall_mirror: wp.array(dtype=wp.mat22),
    # outputs (fluid-sized)
    lam_out: wp.array(dtype=float),
    normal_out: wp.array(dtype=wp.vec2),
    grad_rho_out: wp.array(dtype=wp.vec2),
    grad_u_out: wp.array(dtype=wp.mat22),
    mu_t_out: wp.array(dtype=float),
    nu_delta_out: wp.array(dtype=float),
    tau_out: wp.array(dtype=wp.mat22),
    vort_out: wp.array(dtype=float),
    shift_sum_out: wp.array(dtype=wp.vec2),
    uij_max_out: wp.array(dtype=float),
    n_neigh_out: wp.array(dtype=int),
    gamma_out: wp.array(dtype=wp.vec2),
    fill_out: wp.array(dtype=float),
):
    """Pass 1, one thread per fluid particle."""
    i = wp.tid()
    a = gradient_gather(prm, grid, x, u, rho, vol, wall_mirror, i, 0, 1)
    gradient_finish(prm, i, a, rho, vol, lam_out, normal_out, grad_rho_out, grad_u_out, mu_t_out, nu_delta_out, tau_out,
                    vort_out, shift_sum_out, uij_max_out, n_neigh_out, gamma_out, fill_out)


@wp.kernel
def gradients_lanes(
    prm: SPHParams,
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec2),
    u: wp.array(dtype=wp.vec2),
    rho: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    wall_mirror: wp.array(dtype=wp.mat22),
    n_lanes: int,
    part: wp.array(dtype=GradSums),
):
    """Pass 1 split over n_lanes threads per particle (launch dim (n_fluid, n_lanes)), as kernels/rhs.py."""
    i, lane = wp.tid()
    part[i * n_lanes + lane] = gradient_gather(prm, grid, x, u, rho, vol, wall_mirror, i, lane, n_lanes)


@wp.kernel
def gradients_combine(
    prm: SPHParams,
    part: wp.array(dtype=GradSums),
    n_lanes: int,
    rho: wp.array(dtype=float),
    vol: wp.array(dtype=float),
    # outputs (fluid-sized)
    lam_out: wp.array(dtype=float),
    normal_out: wp.array(dtype=wp.vec2),
    grad_rho_out: wp.array(dtype=wp.vec2),
    grad_u_out: wp.array(dtype=wp.mat22),
    mu_t_out: wp.array(dtype=float),
    nu_delta_out: wp.array(dtype=float),
    tau_out: wp.array(dtype=wp.mat22),
    vort_out: wp.array(dtype=float),
    shift_sum_out: wp.array(dtype=wp.vec2),
    uij_max_out: wp.array(dtype=float),
    n_neigh_out: wp.array(dtype=int),
    gamma_out: wp.array(dtype=wp.vec2),
    fill_out: wp.array(dtype=float),
):
    """The lanes' sums added in lane order (deterministic), then the same finish as ``renormalised_gradients``."""
    i = wp.tid()
    a = part[i * n_lanes]
    for lane in range(1, n_lanes):
        a = grad_sums_add(a, part[i * n_lanes + lane])
    gradient_finish(prm, i, a, rho, vol, lam_out, normal_out, grad_rho_out, grad_u_out, mu_t_out, nu_delta_out, tau_out,
                    vort_out, shift_sum_out, uij_max_out, n_neigh_out, gamma_out, fill_out)


def launch_renormalised_gradients(model, f, x, u, rho):
    """Pass 1 into the StageFields f: one thread per fluid particle, or f.lanes lanes + combine."""
    prm, nf, K = model.params, model.n_fluid, f.lanes
    out = [f.lam, f.normal, f.grad_rho, f.grad_u, f.mu_t, f.nu_delta, f.tau, f.vort, f.shift_sum, f.uij_max,
           f.n_neigh, f.gamma, f.fill]
    if K > 1:
        wp.launch(gradients_lanes, (nf, K), inputs=[prm, f.grid.id, x, u, rho, f.vol, model.wall_mirror, K, f.part_grad])
        wp.launch(gradients_combine, nf, inputs=[prm, f.part_grad, K, rho, f.vol], outputs=out)
    else:
        wp.launch(renormalised_gradients, nf, inputs=[prm, f.grid.id, x, u, rho, f.vol, model.wall_mirror], outputs=out)
