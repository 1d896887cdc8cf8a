"""Particle shifting velocity, paper eq. (37), with the free-surface treatment of spec §2.7 item 5.

    δu_i* = −Ma l c0 Σ_j [1 + R (W_ij/W(Δr))^n] ∇_i W_ij V_j      (raw sum from the gradients pass)
      Ma l c0 = U l: U = U_max of the case, or numerics.shifting_velocity = "local": U_i = min(U_max, κ max_j |u_ij|)
    λ_i < λ_noshift, or a free-surface particle with under 1/3 of a full support:  δu_i = 0   (decided at stage 0)
    free surface or its vicinity:  δu_i = (I − n_i ⊗ n_i) δu_i*      (normal component removed)
      or, numerics.shifting_zone = "off": δu_i = 0 there
      or, numerics.shifting_surface = "truncated": δu_i − w_i (δu_i·Γ̂_i) Γ̂_i at every particle, Γ_i = Σ_j ∇W_ij V_j,
      w_i = min(1, |Γ_i| h / τ_t), 1 at flagged particles (docs/shifting.md); numerics.shifting_truncation_bottom = b:
      w_i scaled by clamp((y_i − b h)/h, 0, 1) at unflagged particles (the component that fills voids at the bottom)
    then the cap  |δu_i| ≤ β max_{j∈F} |u_ij|, β = 1/2 in (37)         (projection first, then cap: spec §2.6)
                                                   (numerics.shifting_cap; the tank at rest stays still with β = 1/16, docs/continuity.md)
Dummy particles have δu = 0; les-sph has no shifting.
"""
import warp as wp

from .sph import SCHEME_LES_SPH, SHIFT_TRUNCATED, SPHParams, wall_gaps, wall_normal

wp.set_module_options({"enable_backward": False})


@wp.func
def clip_into_walls(prm: SPHParams, xi: wp.vec2, d: wp.vec2, c: float):
    """Remove the component of δu that points into a wall (x = 0, L; y = 0, D) closer than c."""
    gaps = wall_gaps(prm, xi)
    r = d
    for k in range(4):
        n = wall_normal(k)
        if gaps[k] < c and wp.dot(r, n) < 0.0:
            r = r - wp.dot(r, n) * n
    return r


@wp.kernel
def freeze_shift_mask(prm: SPHParams, lam: wp.array(dtype=float), fs: wp.array(dtype=int), n_neigh: wp.array(dtype=int),
                      mask_out: wp.array(dtype=int)):
    """1 where the particle is not shifted: λ_i < λ_noshift, or a free-surface particle with under 1/3 of a full
    support. Decided at the first RK stage with the free-surface flags and frozen for the step, like them: a
    threshold crossed between stages would switch δu on or off inside the step, and the RK4 quadrature of the
    shifting power is then only first-order accurate there (the closure ε grows with it; docs/continuity.md)."""
    i = wp.tid()
    full = 3.14159265 * prm.support * prm.support / (prm.dr * prm.dr)
    off = int(0)
    if lam[i] < prm.lambda_noshift or (fs[i] == 1 and float(n_neigh[i]) < full / 3.0):
        off = 1
    mask_out[i] = off


@wp.func
def remove_truncation_component(prm: SPHParams, d: wp.vec2, gamma: wp.vec2, flagged: int, y: float):
    """δu − w (δu·Γ̂) Γ̂ with w = min(1, |Γ| h / τ_t), and w = 1 at free-surface and vicinity particles.

    Γ_i = Σ_j ∇_i W_ij V_j vanishes for a full support and reaches |Γ| h ≈ 0.7 at a flat surface. The pair sums
    of (33) carry 2 ρ_i δu_i·Γ_i (continuity) and 2 ρ_i u_i (δu_i·Γ_i) (momentum), which are not the continuum's
    δu·∇ρ but a spurious source wherever the support is truncated, flagged as free surface or not (voids, jets,
    fragments). Removing the component of δu along Γ_i removes that source exactly, and where the support is
    truncated Γ̂ is the normal to the fluid, so this is the paper's "normal component nullified" carried to every
    truncated support. The weight is continuous in |Γ|, so a particle crossing τ_t inside a step does not switch
    its shifting on or off between RK stages (docs/shifting.md).

    With numerics.shifting_truncation_bottom = b > 0 the weight of an unflagged particle is also scaled by
    clamp((y − b h)/h, 0, 1): next to the bottom the component along Γ_i is kept. In the tension phase of the heave
    the first voids open along the bottom, the particles beside them have truncated supports, and the component
    the removal takes is the one that moves them into the voids; without it the fluid tears from the bottom and
    hits the ceiling as one slab (docs/shifting.md). The ramp keeps w continuous in y."""
    gl = wp.length(gamma)
    if gl <= 0.0:
        return d
    w = wp.min(1.0, gl * prm.h / prm.shift_trunc)
    if flagged != 0:
        w = 1.0
    elif prm.shift_trunc_bottom > 0.0:
        w = w * wp.clamp((y - prm.shift_trunc_bottom * prm.h) / prm.h, 0.0, 1.0)
    gh = gamma / gl
    return d - w * wp.dot(d, gh) * gh


@wp.func
def shift_coefficient(prm: SPHParams, umax: float):
    """Ma l c0 = U l of (37). The paper's U is the case's velocity scale U_max; numerics.shifting_velocity =
    "local" takes U_i = min(U_max, κ max_j |u_ij|) instead, the flow's own velocity scale at the particle: of the
    order of U_max where the flow deforms the arrangement and zero where it does not (the tank at rest), where the
    case's U_max pins the particles to the lattice and amplifies the disorder (docs/shifting.md)."""
    if prm.shift_local > 0.0:
        return prm.shift_coef * wp.min(1.0, prm.shift_local * umax)
    return prm.shift_coef


@wp.kernel
def shifting_velocity(prm: SPHParams, x: wp.array(dtype=wp.vec2), normal: wp.array(dtype=wp.vec2),
                      gamma: wp.array(dtype=wp.vec2), fs: wp.array(dtype=int), off: wp.array(dtype=int),
                      shift_sum: wp.array(dtype=wp.vec2), uij_max: wp.array(dtype=float),
                      du_out: wp.array(dtype=wp.vec2)):
    i = wp.tid()
    d = wp.vec2(0.0, 0.0)
    if prm.shifting != 0 and prm.scheme != SCHEME_LES_SPH:
        d = -shift_coefficient(prm, uij_max[i]) * shift_sum[i]
        f = fs[i]
        if off[i] != 0 or (f != 0 and prm.shift_zone_off != 0):
            d = wp.vec2(0.0, 0.0)
        elif prm.shift_surface == SHIFT_TRUNCATED:
            d = remove_truncation_component(prm, d, gamma[i], f, x[i][1])
        elif f != 0:
            n = normal[i]
            d = d - wp.dot(d, n) * n
        if prm.shift_wall_clip > 0.0 and f != 0:
            # Shifting must not carry a free-surface or vicinity particle into the dummy layers: the projection
            # (I − n⊗n) turns δu* along the surface, and where the surface meets a wall (contact lines, films
            # running up the walls) that tangent points into the wall; in the tension phase the particle then
            # drifts through the dummies. So for these particles the component of δu into any wall closer than
            # numerics.shifting_wall_clip is removed. Interior particles keep the full δu: clipping them too
            # opens voids along the bottom under tension (numerical cavitation, docs/walls.md).
            d = clip_into_walls(prm, x[i], d, prm.shift_wall_clip)
        mag = wp.length(d)
        cap = prm.shift_cap * uij_max[i]
        if mag > cap:
            if mag > 0.0:
                d = d * (cap / mag)
    du_out[i] = d


def launch_freeze_shift_mask(model, f):
    """The no-shift mask f.shift_off, frozen for the step with the free-surface flags."""
    wp.launch(freeze_shift_mask, model.n_fluid, inputs=[model.params, f.lam, f.fs, f.n_neigh, f.shift_off])


def launch_shifting_velocity(model, f, x):
    """δu of (37) into f.ds."""
    wp.launch(shifting_velocity, model.n_fluid, inputs=[model.params, x, f.normal, f.gamma, f.fs, f.shift_off,
                                                        f.shift_sum, f.uij_max, f.ds])
