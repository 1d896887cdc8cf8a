"""The energy budget on the device (spec §4.3, §4.6): the layout of the per-particle sum and maximum columns the
RHS pass writes (sums[SUM_*, i], maxs[MAX_*, i]; kernels/rhs.py), the integrated works W_X and their RK4-weighted
accumulation W_X += b_s Δt P_X(s). warpsph/budget.py turns the recorded rows into the documented series.

Summed, the power columns obey exactly
    dÊ_K/dt + dÊ_P/dt + dE_C/dt = P_V + P_AV + P_V^turb + P_δ + P(δu) + P_B + P_NF + R_FF
(P_AV: les-sph's artificial viscosity, 0 for δ-LES-SPH.)
"""
import warp as wp

from .motion import N_KIN_C

wp.set_module_options({"enable_backward": False})

# Columns of the per-particle sum array (names for the host in SUM_COLUMNS, same order)
SUM_EK = wp.constant(0)  # ½ m |û|²                       tank-frame kinetic energy
SUM_EP = wp.constant(1)  # m g ŷ                          tank-frame potential energy (gravity only)
SUM_EC = wp.constant(2)  # m c0² [ln(ρ/ρ0) + ρ0/ρ − 1]    elastic energy (12)
SUM_MV = wp.constant(3)  # m v̂                            → M v̂_G
SUM_MU = wp.constant(4)  # m û (x)
SUM_PV = wp.constant(5)  # V û·F^lam
SUM_PVT = wp.constant(6)  # V û·F^turb
SUM_PD = wp.constant(7)  # V (p/ρ) D
SUM_PS = wp.constant(8)  # V û·M^δu + V (p/ρ) C^δu + g m δv   = P(δu)
SUM_PB = wp.constant(9)  # V û·M^{p,B} + V (p/ρ) C^{u,B}
SUM_RFF = wp.constant(10)  # V û·M^{p,F} + V (p/ρ) C^{u,F}   ≡ 0 in exact arithmetic
SUM_RFF_ABS = wp.constant(11)  # |V û·M^{p,F}| + |V (p/ρ) C^{u,F}|   scale of R_FF
SUM_FDYN = wp.constant(12)  # m dv̂/dt                       → F_y^dyn = M dv̂_G/dt
SUM_FWALL = wp.constant(13)  # V (M^{p,B} + F^{v,B})_y        wall-pressure force (19)–(20)
SUM_EKI = wp.constant(14)  # ½ m |û + v_tank ĵ|²            inertial-frame kinetic energy, direct
SUM_EPI = wp.constant(15)  # m g (ŷ + y_tank)               inertial-frame potential energy, direct
SUM_MASS = wp.constant(16)  # m
SUM_PCT = wp.constant(17)  # V û·ρ a_contact                 the contact spring's part of P_B
SUM_PAV = wp.constant(18)  # V û·F^AV                         les-sph's artificial viscosity (a numerical term)
SUM_PSR = wp.constant(19)  # V (p/ρ) C^δu                     the continuity part of P(δu)
SUM_PSG = wp.constant(20)  # g m δv                           the position part of P(δu) (E_P of the shift)
SUM_COLUMNS = ["E_K", "E_P", "E_C", "Mv", "Mu", "P_V", "P_Vturb", "P_delta", "P_shift", "P_B", "R_FF",
               "R_FF_abs", "F_dyn", "F_y_wall", "E_K_inertial", "E_P_inertial", "mass", "P_contact", "P_AV",
               "P_shift_rho", "P_shift_g"]
N_SUM = len(SUM_COLUMNS)

MAX_ACC = wp.constant(0)  # |dû/dt|                         Δt_a
MAX_NUEFF = wp.constant(1)  # (μ + μ_T)/ρ                    Δt_v
MAX_NUD = wp.constant(2)  # ν^δ                               Δt_δ
MAX_U = wp.constant(3)  # |û|                                 weak-compressibility check (4)
MAX_P = wp.constant(4)  # p
MAX_NEGP = wp.constant(5)  # −p
MAX_BAD = wp.constant(6)  # 1 if NaN/Inf, 2 if outside the tank
MAX_MUT = wp.constant(7)  # μ_T/μ
MAX_PEN = wp.constant(8)  # distance beyond the nearest wall line, in Δr (negative inside)
MAX_KD = wp.constant(9)  # κ_i = Σ_j 2 δ_ij |∇W_ij|/r_ij V_j       the δ-operator's row sum (Δt_δ)
MAX_COLUMNS = ["a_max", "nu_eff_max", "nu_delta_max", "u_max", "p_max", "neg_p_max", "bad", "muT_mu_max",
               "pen_max", "kappa_delta_max"]
N_MAX = len(MAX_COLUMNS)

# Integrated works W_X = ∫ P_X dt (columns of the work array)
W_V = wp.constant(0)
W_VT = wp.constant(1)
W_D = wp.constant(2)
W_S = wp.constant(3)
W_B = wp.constant(4)
W_NF = wp.constant(5)
W_EXT = wp.constant(6)
W_EXTD = wp.constant(7)
W_RFF = wp.constant(8)
W_CT = wp.constant(9)  # part of W_B: the wall contact spring (kernels/boundary.py)
W_AV = wp.constant(10)  # les-sph's artificial viscosity
W_SR = wp.constant(11)  # part of W_shift: its continuity term V (p/ρ) C^δu
W_SG = wp.constant(12)  # part of W_shift: its position term g m δv
W_DAMP = wp.constant(13)  # tank on a spring: the damper's work −∫c (v − v_b)² dt (kernels/sdof.py; 0 otherwise)
W_BASE = wp.constant(14)  # tank on a spring: the work of the base excitation
WORK_COLUMNS = ["W_V", "W_Vturb", "W_delta", "W_shift", "W_B", "W_NF", "W_ext", "W_ext_dyn", "W_RFF", "W_contact",
                "W_AV", "W_shift_rho", "W_shift_g", "W_damper", "W_base"]
N_WORK = len(WORK_COLUMNS)
N_SUM_C = wp.constant(N_SUM)
N_MAX_C = wp.constant(N_MAX)
N_WORK_C = wp.constant(N_WORK)


@wp.func
def stage_powers(sums: wp.array2d(dtype=wp.float64), kin: wp.array2d(dtype=wp.float64), s: int, g: wp.float64,
                 col: int, member: int):
    """Power of work column `col` of `member` at stage s (W/m): its sums are the columns member·N_SUM + SUM_*,
    its kinematics member·N_KIN + k."""
    o = member * N_SUM_C
    ok = member * N_KIN_C
    a = kin[s, ok + 3]
    v = kin[s, ok + 2]
    if col == W_V:
        return sums[s, o + SUM_PV]
    if col == W_VT:
        return sums[s, o + SUM_PVT]
    if col == W_D:
        return sums[s, o + SUM_PD]
    if col == W_S:
        return sums[s, o + SUM_PS]
    if col == W_B:
        return sums[s, o + SUM_PB]
    if col == W_NF:
        return -a * sums[s, o + SUM_MV]  # P_NF = −a_tank M v̂_G   (31)
    if col == W_EXT:
        return v * (sums[s, o + SUM_FDYN] + sums[s, o + SUM_MASS] * (g + a))  # P_ext = v_tank F_y
    if col == W_EXTD:
        return v * sums[s, o + SUM_FDYN]  # P_ext^dyn = v_tank M dv̂_G/dt   (26)
    if col == W_CT:
        return sums[s, o + SUM_PCT]
    if col == W_AV:
        return sums[s, o + SUM_PAV]
    if col == W_SR:
        return sums[s, o + SUM_PSR]
    if col == W_SG:
        return sums[s, o + SUM_PSG]
    if col == W_DAMP:
        return kin[s, ok + 6]
    if col == W_BASE:
        return kin[s, ok + 7]
    return sums[s, o + SUM_RFF]


@wp.kernel
def accumulate_work(stage_sum: wp.array2d(dtype=wp.float64), kin: wp.array2d(dtype=wp.float64), stage: int,
                    b: wp.float64, g: wp.float64, dt: wp.array(dtype=wp.float64), work: wp.array(dtype=wp.float64)):
    """W_X += b_s Δt P_X(stage s) of member m (work[m·N_WORK + X]): the powers integrated with the RK4 weights
    (spec §4.6)."""
    m, col = wp.tid()
    k = m * N_WORK_C + col
    work[k] = work[k] + b * dt[m] * stage_powers(stage_sum, kin, stage, g, col, m)


def launch_accumulate_work(model, f, s, b, dt, work):
    """W_X += b Δt P_X(stage s) for every work column (b: the RK4 weight of stage s)."""
    wp.launch(accumulate_work, (model.params.n_members, N_WORK),
              inputs=[f.stage_sum, f.kin, s, wp.float64(b), model.params.g64, dt, work])
