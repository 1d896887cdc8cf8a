"""The momentum equation, pair terms (paper eq. 33b, 36; spec §2.3, §2.5, §8).

δ-LES-SPH:   ρ_i du_i/dt = M_i^p + M_i^δu + F_i^lam + F_i^turb + ρ_i g_eff
    M_i^p    = −Σ_j (p_j + p_i) ∇_i W_ij V_j
    M_i^δu   = Σ_j [ρ_j u_j (δu_j·∇_i W_ij) + ρ_i u_i (δu_i·∇_i W_ij)] V_j  [− ρ_i u_i Σ_j δu_ji·∇_i W_ij V_j, Sun 2019]
    F_i^lam  = K μ Σ_j π_ij ∇_i W_ij V_j,   F_i^turb = K Σ_j μ_ij^T π_ij ∇_i W_ij V_j,   π_ij = u_ij·r_ij/|r_ij|²,  K = 8
les-sph (Monaghan 1994 + Dalrymple & Rogers 2006), in the same ρ du/dt units:
    M_i^p    = −ρ_i Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij
    F_i^lam  = ρ_i Σ_j m_j 4ν (r_ij·∇_i W_ij) u_ij / [(ρ_i + ρ_j)(|r_ij|² + η²)]      (Lo & Shao)
    F_i^turb = ρ_i Σ_j m_j (τ_i/ρ_i² + τ_j/ρ_j²)·∇_i W_ij                          (SPS stress, Favre-averaged)
    F_i^av   = −ρ_i Σ_j m_j Π_ij ∇_i W_ij, Π_ij = −α c0 μ_ij/ρ̄_ij for u_ij·r_ij < 0     (Monaghan's artificial
               viscosity, μ_ij = h u_ij·r_ij/(|r_ij|² + η²); off unless numerics.les_artificial_viscosity > 0; it
               is added to F^lam, so its work is part of P_V)
"""
import warp as wp

wp.set_module_options({"enable_backward": False})

K_VISC = wp.constant(8.0)  # K = 2(n + 2) with n = 2 spatial dimensions


@wp.func
def pressure_delta(p_i: float, p_j: float, G: wp.vec2, vj: float):
    return -(p_i + p_j) * vj * G


@wp.func
def pressure_monaghan(rho_i: float, rho_j: float, p_i: float, p_j: float, G: wp.vec2, vj: float):
    return -rho_i * rho_j * vj * (p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)) * G


@wp.func
def ale_shift(rho_i: float, rho_j: float, u_i: wp.vec2, u_j: wp.vec2, ds_i: wp.vec2, ds_j: wp.vec2, G: wp.vec2,
              vj: float):
    """Σ_j (ρ_j u_j ⊗ δu_j + ρ_i u_i ⊗ δu_i)·∇W V_j, with (a⊗b)·c = a (b·c)."""
    return (rho_j * wp.dot(ds_j, G) * u_j + rho_i * wp.dot(ds_i, G) * u_i) * vj


@wp.func
def ale_sun2019(rho_i: float, u_i: wp.vec2, ds_ji: wp.vec2, G: wp.vec2, vj: float):
    """−ρ_i u_i (δu_ji·∇W) V_j: restores Galilean invariance of the ALE momentum terms (spec §2.6)."""
    return -rho_i * wp.dot(ds_ji, G) * vj * u_i


@wp.func
def viscous_delta(mu_eff: float, u_ij: wp.vec2, r_ij: wp.vec2, r2: float, G: wp.vec2, vj: float):
    """K μ_eff π_ij ∇W V_j of (36)."""
    return K_VISC * mu_eff * wp.dot(u_ij, r_ij) / r2 * vj * G


@wp.func
def viscous_lo_shao(rho_i: float, rho_j: float, nu: float, u_ij: wp.vec2, r_ij: wp.vec2, r2: float, eta2: float,
                    G: wp.vec2, vj: float):
    return rho_i * rho_j * vj * 4.0 * nu * wp.dot(r_ij, G) / ((rho_i + rho_j) * (r2 + eta2)) * u_ij


@wp.func
def artificial_viscosity_monaghan(rho_i: float, rho_j: float, c0: float, h: float, alpha: float, u_ij: wp.vec2,
                                  r_ij: wp.vec2, r2: float, eta2: float, G: wp.vec2, vj: float):
    """−ρ_i m_j Π_ij ∇W of an approaching pair (Monaghan 1992), zero for separating pairs: antisymmetric in i, j
    (conserves momentum) and dissipative (Σ V_i u_i·F_i^av = −Σ_pairs m_i m_j Π_ij u_ij·∇_i W_ij ≤ 0)."""
    ur = wp.dot(u_ij, r_ij)
    if ur >= 0.0 or alpha == 0.0:
        return wp.vec2(0.0, 0.0)
    mu = h * ur / (r2 + eta2)
    pi_ij = -alpha * c0 * mu / (0.5 * (rho_i + rho_j))
    return -rho_i * rho_j * vj * pi_ij * G


@wp.func
def sps_stress(rho_i: float, rho_j: float, tau_i: wp.mat22, tau_j: wp.mat22, G: wp.vec2, vj: float):
    """ρ_i m_j (τ_i/ρ_i² + τ_j/ρ_j²)·∇W with τ/ρ stored (so τ/ρ² = (τ/ρ)/ρ)."""
    return rho_i * rho_j * vj * ((tau_i / rho_i + tau_j / rho_j) * G)
