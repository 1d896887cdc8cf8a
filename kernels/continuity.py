"""The continuity equation, in one place.

δ-LES-SPH, paper eq. (33a) with the LES δ-term (34):
    dρ_i/dt = C_i^u + C_i^δu + D_i
    C_i^u   = −ρ_i Σ_j u_ji·∇_i W_ij V_j                                   (u_j = 0 for wall dummies)
    C_i^δu  = −ρ_i Σ_j δu_ji·∇_i W_ij V_j                                  (numerics.ale_terms = "transport", default)
            = −ρ_i Σ_j δu_ji·∇_i W_ij V_j + Σ_j (ρ_j δu_j + ρ_i δu_i)·∇_i W_ij V_j     ("pair": (33a) as printed)
            = δu_i·⟨∇ρ⟩_i^L ("gradient"),  0 ("none");  δu_w = 0 at dummies
    The default drops the flux div(ρδu) of (33a): with fixed particle masses the density must follow the particles'
    own motion u + δu for ρ_i V_i = m_i to keep describing the area they cover. Without it ("none") the shifting
    creates fluid volume wherever div δu > 0 (unflagged surfaces, voids) and over a few periods of the heave the
    fluid becomes a "particle gas" filling the tank; the printed pair form drifts the other way (the particles
    crowd at ρ ≈ ρ0) and the runs fail (docs/continuity.md).
    D_i     = Σ_j δ_ij ψ_ji·∇_i W_ij V_j,  over fluid neighbours only (no diffusive flux through the wall, spec §3.1)
    ψ_ji    = 2[(ρ_j − ρ_i) − ½(⟨∇ρ⟩_i^L + ⟨∇ρ⟩_j^L)·r_ji] r_ji/|r_ji|²,   δ_ij = 2ν_i^δ ν_j^δ/(ν_i^δ + ν_j^δ)
les-sph (Monaghan 1994, spec §8):  dρ_i/dt = Σ_j m_j u_ij·∇_i W_ij  (m_w = ρ_w V_w), the form that pairs with the
Monaghan pressure gradient so that fluid–fluid pressure work cancels exactly (R_FF = 0).
"""
import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.func
def continuity_velocity(rho_i: float, u_ji: wp.vec2, G: wp.vec2, vj: float):
    """C^u pair term −ρ_i u_ji·∇W V_j (δ-LES-SPH)."""
    return -rho_i * wp.dot(u_ji, G) * vj


@wp.func
def continuity_monaghan(rho_j: float, u_ij: wp.vec2, G: wp.vec2, vj: float):
    """C^u pair term m_j u_ij·∇W (les-sph)."""
    return rho_j * vj * wp.dot(u_ij, G)


@wp.func
def continuity_shift(rho_i: float, rho_j: float, ds_i: wp.vec2, ds_j: wp.vec2, G: wp.vec2, vj: float):
    """C^δu pair term: the ALE shifting terms of (33a)."""
    return (-rho_i * wp.dot(ds_j - ds_i, G) + wp.dot(rho_j * ds_j + rho_i * ds_i, G)) * vj


@wp.func
def density_diffusion_rate(rij: wp.vec2, r2: float, G: wp.vec2, vj: float, delta_ij: float):
    """Pair share of κ_i = Σ_j 2 δ_ij |F_ij| V_j, the diagonal of the linear part of D (∇_i W_ij = F_ij r_ij, F < 0):
    D_i = Σ_j 2 δ_ij |F_ij| V_j (ρ_j − ρ_i) + (gradient correction), so the Gershgorin discs of that part lie in
    [−2 κ_i, 0] (docs/time_step.md)."""
    return -2.0 * delta_ij * wp.dot(rij, G) / r2 * vj


@wp.func
def density_diffusion(rho_i: float, rho_j: float, grho_i: wp.vec2, grho_j: wp.vec2, r_ji: wp.vec2, r2: float,
                      G: wp.vec2, vj: float, delta_ij: float):
    """D pair term δ_ij ψ_ji·∇W V_j of (34)."""
    psi = 2.0 * ((rho_j - rho_i) - 0.5 * wp.dot(grho_i + grho_j, r_ji)) / r2 * r_ji
    return delta_ij * wp.dot(psi, G) * vj
