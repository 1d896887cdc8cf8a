"""Model: the static description of a run (particles' masses, wall layout, parameter structs) built from a Case.

Newton-style split: :class:`Model` never changes during a run; :class:`warpsph.state.State` holds what does.
``build_model`` returns it frozen (``Model.freeze``): its attributes and those of its parameter structs refuse
assignment, so a solver, a recorder or a tool cannot change the run's description behind its back (the device
arrays it holds are read only by convention).
Particle layout: fluid particles occupy [0, n_fluid), dummy wall particles [n_fluid, n_total).
"""
from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, dataclass

import numpy as np
import warp as wp

from warpsph.initial_state import equilibrium_pressure
from warpsph.kernels.motion import MotionParams
from warpsph.kernels.neighbors import neighbour_layout
from warpsph.kernels.sdof import SDOFParams
from warpsph.kernels.sph import SCHEME_DELTA_LES, SCHEME_LES_SPH, SHIFT_FLAGGED, SHIFT_TRUNCATED, SPHParams
from warpsph.kernels.time_step import StepParams

__all__ = ["Model", "build_model", "eos_density_np", "lattice", "wendland_grad_np", "wendland_w_np"]


def wendland_w_np(r, h):
    """Wendland C2 (2D) in numpy, for set-up and tests."""
    q = np.asarray(r, dtype=np.float64) / h
    alpha = 7.0 / (4.0 * math.pi * h * h)
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return alpha * t**4 * (1.0 + 2.0 * q)


def eos_density_np(p, rho0, c0, gamma):
    """The density of pressure p under kernels.sph.eos_pressure (γ = 1: ρ0 + p/c0², the linear EOS), in numpy:
    the initial hydrostatic state (spec §7) is in equilibrium under either EOS."""
    p = np.asarray(p, dtype=np.float64)
    if gamma == 1:
        return rho0 + p / c0**2
    return rho0 * (1.0 + gamma * p / (rho0 * c0**2)) ** (1.0 / gamma)


def wendland_grad_np(rij, h):
    """∇_i W_ij = −(5 α_D / h²)(1 − q/2)³ r_ij for r_ij = x_i − x_j (..., 2) in numpy: the host twin of
    kernels.sph.wendland_grad, for diagnostics and host reference sums in tests."""
    rij = np.asarray(rij, dtype=np.float64)
    q = np.linalg.norm(rij, axis=-1) / h
    alpha = 7.0 / (4.0 * math.pi * h * h)
    return rij * (-5.0 * alpha / (h * h) * np.clip(1.0 - 0.5 * q, 0.0, None) ** 3)[..., None]


@dataclass
class Model:
    case: object
    device: str
    n_fluid: int
    n_boundary: int
    dx: float
    dy: float
    params: SPHParams
    step_params: StepParams
    motion: MotionParams
    x0: np.ndarray  # (n_total, 2) float64 initial positions (fluid + dummies)
    rho_init: np.ndarray  # (n_fluid,) initial densities
    mass: wp.array  # (n_total,) fluid masses; dummies: ρ0 V_w (unused by the scheme)
    vol_wall: np.ndarray  # (n_boundary,) fixed dummy volumes
    wall_mirror: wp.array  # (n_boundary,) mat22: velocity map of dummies seen by ∇u
    wall_image: wp.array  # (n_boundary,) vec2: mirror node of each ghost inside the tank (wall_model = "ghost")
    probes: wp.array  # (1 + n_named,) vec2: p_probe's point, then output.probes in their order
    total_mass: float
    a0: float  # tank acceleration at t = 0
    sdof: object = None  # SDOFParams of the tank on a spring (motion.kind = "sdof"), else None
    y0: float = 0.0  # sdof: the tank's initial displacement and velocity
    v0: float = 0.0
    # neighbour layout (kernels/neighbors.py neighbour_layout): threads per fluid particle and per dummy in the
    # neighbour passes, grid cells per support (prm.cell = prm.support / cell_span)
    lanes: int = 1
    wall_lanes: int = 1
    cell_span: int = 1
    # a batch of members (warpsph/batch.py build_batch): fluid of member 0, 1, ..., then the dummies of member 0,
    # 1, ...; n_fluid, n_boundary count all members; member: (n_total,) int32 the member of each slot (the
    # neighbour grid's group)
    members: int = 1
    member: wp.array = None

    @property
    def n_total(self):
        return self.n_fluid + self.n_boundary

    @property
    def nf_member(self):
        """Fluid particles of one member (n_fluid in a solo run)."""
        return self.n_fluid // self.members

    @property
    def nb_member(self):
        """Dummy particles of one member."""
        return self.n_boundary // self.members

    def __setattr__(self, name, value):
        if self.__dict__.get("_frozen", False):
            raise FrozenInstanceError(f"the Model is frozen: cannot assign {name!r} (build another with build_model)")
        object.__setattr__(self, name, value)

    def freeze(self):
        """Refuse assignment from now on, to the model's attributes and to the fields of its parameter structs."""
        for v in (self.params, self.step_params, self.motion, self.sdof):
            if v is not None:
                freeze_struct(v)
        object.__setattr__(self, "_frozen", True)
        return self


_FROZEN_STRUCTS = {}  # Warp struct instance class → its read-only subclass


def _refuse_assignment(self, name, value):
    raise FrozenInstanceError(f"the Model's {type(self).__name__} is frozen: cannot assign {name!r}")


def freeze_struct(inst):
    """Make a Warp struct instance refuse field assignment (its class swapped for a subclass whose __setattr__
    raises; launches read the instance's ctypes value and are unaffected)."""
    cls = type(inst)
    if cls in _FROZEN_STRUCTS.values():
        return inst
    frozen = _FROZEN_STRUCTS.get(cls)
    if frozen is None:
        frozen = _FROZEN_STRUCTS[cls] = type(cls.__name__, (cls,), {"__setattr__": _refuse_assignment})
    object.__setattr__(inst, "__class__", frozen)
    return inst


def lattice(case):
    """Fluid and dummy particle positions (spec §1, §3, §7). Returns (fluid_xy, eta, wall_xy, wall_kind, dyw)."""
    L, D = case.tank.L, case.tank.D
    fl = case.fluid
    dy = case.dr
    nx = case.nx
    dx = L / nx
    nl = case.numerics.boundary_layers
    ny = int(math.floor(D / dy + 1e-9))
    xs = (np.arange(nx) + 0.5) * dx
    ys = (np.arange(ny) + 0.5) * dy
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    X = X.ravel()
    Y = Y.ravel()
    # local free-surface height η(x) of the initial state
    if fl.rectangles:
        inside = np.zeros(X.shape, bool)
        eta = np.zeros(X.shape)
        for x0, y0, x1, y1 in fl.rectangles:
            m = (X >= x0) & (X < x1) & (Y >= y0) & (Y < y1)
            inside |= m
            eta = np.where(m, np.maximum(eta, y1), eta)
    else:
        H = fl.fill_height
        eta_x = np.full(X.shape, H)
        if fl.surface_mode > 0 and fl.surface_amplitude != 0.0:
            eta_x = H + fl.surface_amplitude * np.cos(fl.surface_mode * math.pi * X / L)
        hm = fl.meniscus_height
        if hm > 0.0:
            b = fl.meniscus_width  # horizontal leg of the meniscus triangle (config.Fluid.meniscus_width)
            dist = np.minimum(X, L - X)
            eta_x = eta_x + np.where(dist < b, hm * (1.0 - dist / b), 0.0)
        inside = Y < eta_x
        eta = eta_x
    fluid = np.stack([X[inside], Y[inside]], axis=1)
    eta = eta[inside]
    # dummy layers on the continuation of the lattice; the lateral columns use a spacing that fits D exactly
    nyw = max(1, int(round(D / dy)))
    dyw = D / nyw
    xo = np.concatenate([-(np.arange(nl)[::-1] + 0.5) * dx, xs, L + (np.arange(nl) + 0.5) * dx])
    yb = -(np.arange(nl)[::-1] + 0.5) * dy
    yr = D + (np.arange(nl) + 0.5) * dyw
    yw = (np.arange(nyw) + 0.5) * dyw
    walls = []
    kinds = []  # 0: lateral (reflect x), 1: bottom/roof (reflect y), 2: corner
    for yrow in np.concatenate([yb, yr]):
        for xv in xo:
            walls.append((xv, yrow))
            kinds.append(2 if (xv < 0 or xv > L) else 1)
    for xv in np.concatenate([-(np.arange(nl)[::-1] + 0.5) * dx, L + (np.arange(nl) + 0.5) * dx]):
        for yv in yw:
            walls.append((xv, yv))
            kinds.append(0)
    return fluid, eta, np.array(walls), np.array(kinds), dx, dy, dyw


def initial_tank_acceleration(mot) -> float:
    """a_tank(0), the vertical tank acceleration (m/s²) the initial hydrostatics and the settling use."""
    if mot.kind == "harmonic":
        return mot.A * mot.omega**2  # y = −A cos ωt
    if mot.kind == "constant":
        return mot.acceleration
    if mot.kind == "table":
        return float(mot.table_a[0])
    return 0.0


def build_model(case, device: str = "cpu", probes=None) -> Model:
    """Particles, masses and parameter structs of a case (spec §7 initial state)."""
    num = case.numerics
    pr = case.properties
    mot = case.motion
    fluid, eta, walls, kinds, dx, dy, dyw = lattice(case)
    if case.run.lattice_noise > 0.0:
        rng = np.random.default_rng(case.run.seed)
        fluid = fluid + case.run.lattice_noise * dy * rng.uniform(-1.0, 1.0, size=fluid.shape)
    # initial acceleration of the tank: hydrostatics under g + a_tank(0) (spec §7)
    a0 = initial_tank_acceleration(mot)
    g_eff0 = pr.g + a0
    p_init = pr.rho0 * g_eff0 * np.maximum(eta - fluid[:, 1], 0.0)
    nf = len(fluid)
    nb = len(walls)
    vol_wall = np.full(nb, dx * dy)
    vol_wall[kinds == 0] = dx * dyw
    vol_wall[(walls[:, 1] > case.tank.D)] = dx * dyw
    if case.fluid.initial_pressure == "equilibrium":  # the scheme's own balance, not the continuum's
        p_init = equilibrium_pressure(case, fluid, walls, np.full(nf, dx * dy), vol_wall, eta, p_init, g_eff0)
    rho_init = eos_density_np(p_init, pr.rho0, pr.c0, num.eos_gamma)
    mass_f = rho_init * dx * dy
    mir, img = _wall_reflections(case, walls, kinds)
    h = case.h  # numerics.h_over_dr · Δr: 2Δr, the les-sph case file's 1.3Δr (docs/les_sph.md)
    prm = SPHParams()
    prm.n_fluid = nf
    prm.n_total = nf + nb
    prm.n_members = 1
    prm.nf_member = nf
    prm.nb_member = nb
    prm.dr = dy
    prm.h = h
    prm.support = 2.0 * h
    # the neighbour layout of this device and these counts, decided once (kernels/neighbors.py neighbour_layout)
    lanes, wall_lanes, cell_span = neighbour_layout(num, nf, nb, device)
    prm.cell_span = cell_span
    prm.cell = prm.support / cell_span
    prm.alpha = 7.0 / (4.0 * math.pi * h * h)
    prm.w_dr = float(wendland_w_np(dy, h))
    prm.rho0 = pr.rho0
    prm.c0 = pr.c0
    prm.eos_gamma = int(num.eos_gamma)
    prm.mu = pr.rho0 * pr.nu
    prm.g = pr.g
    prm.g64 = wp.float64(pr.g)
    prm.l_filter = 4.0 * dy
    prm.C_S = num.C_S
    prm.C_delta = num.C_delta
    prm.shift_coef = case.U_max * 4.0 * dy  # Ma l c0 = U_max l   (37)
    prm.shift_R = num.shifting_R
    prm.shift_n = float(num.shifting_n)
    prm.shifting = int(bool(num.shifting))
    prm.ale_sun = int(bool(num.ale_sun2019_term))
    prm.ale_terms = {"none": 0, "pair": 1, "gradient": 2, "transport": 3}[num.ale_terms]
    prm.ale_free_surface = int(bool(num.ale_free_surface))
    prm.wall_tension = int(bool(num.wall_tension))
    prm.wall_contact = int(bool(num.wall_contact))
    prm.wall_wet = int(num.wall_dummies == "wetted")
    prm.shift_wall_clip = float(num.shifting_wall_clip) * dy
    prm.shift_cap = float(num.shifting_cap)
    prm.shift_surface = int(SHIFT_TRUNCATED) if num.shifting_surface == "truncated" else int(SHIFT_FLAGGED)
    prm.shift_trunc = float(num.shifting_truncation)
    prm.shift_trunc_bottom = float(num.shifting_truncation_bottom)
    prm.shift_zone_off = int(num.shifting_zone == "off")
    local = num.shifting_velocity == "local" and case.U_max > 0.0  # U_max = 0 (no gravity, no motion): no shift
    prm.shift_local = float(num.shifting_local_factor) / case.U_max if local else 0.0
    prm.scheme = int(SCHEME_LES_SPH) if num.scheme == "les-sph" else int(SCHEME_DELTA_LES)
    prm.lambda_fs = num.fs_lambda_fs
    prm.lambda_int = num.fs_lambda_interior
    prm.lambda_noshift = num.fs_lambda_noshift
    prm.lambda_sing = num.lsingular
    prm.scan_radius = num.fs_scan_radius * h
    prm.sps_smag = (num.sps_Cs * dy) ** 2
    prm.sps_blin = (2.0 / 3.0) * num.sps_CI * dy * dy
    prm.visc_eta2 = 0.01 * h * h
    prm.av_alpha = float(num.les_artificial_viscosity)
    prm.L = case.tank.L
    prm.wall_tol = num.wall_tolerance * dy
    prm.D = case.tank.D

    sp = _step_params(case)

    sdof = sdof_params(mot, mass_f, pr.g) if mot.kind == "sdof" else None
    if mot.kind == "sdof":
        mot = mot.base_motion()  # MotionParams carries the base's law
    mp = _motion_params(mot, device)

    if probes is None:  # p_probe first, then the named probes (kernels/record.py row_columns)
        probes = [case.output.probe] if case.output.probe is not None else [(h, case.tank.D - h)]
        probes += list(case.output.probes.values())
    mass = np.concatenate([mass_f, pr.rho0 * vol_wall])
    return Model(
        case=case, device=device, n_fluid=nf, n_boundary=nb, dx=dx, dy=dy, params=prm, step_params=sp,
        motion=mp, x0=np.concatenate([fluid, walls]), rho_init=rho_init,
        mass=wp.array(mass.astype(np.float32), dtype=float, device=device), vol_wall=vol_wall,
        wall_mirror=wp.array(mir, dtype=wp.mat22, device=device),
        wall_image=wp.array(img.astype(np.float32), dtype=wp.vec2, device=device),
        probes=wp.array(np.asarray(probes, np.float32), dtype=wp.vec2, device=device),
        total_mass=float(mass_f.sum()), a0=a0, sdof=sdof,
        y0=case.motion.y0 if sdof is not None else 0.0, v0=case.motion.v0 if sdof is not None else 0.0,
        lanes=lanes, wall_lanes=wall_lanes, cell_span=cell_span,
        member=wp.zeros(nf + nb, dtype=wp.int32, device=device),
    ).freeze()


def _wall_reflections(case, walls, kinds):
    """The dummies' velocity mirror (what ∇u sees at a wall) and the ghosts' mirror nodes (wall_model = "ghost")."""
    num, nb = case.numerics, len(walls)
    # velocity seen by ∇u at the dummies: free-slip mirrors the normal component (corners: both)
    mir = np.zeros((nb, 2, 2), np.float32)
    if num.wall == "no-slip":
        mir[:] = -np.eye(2)
    else:
        mir[kinds == 0] = np.diag([-1.0, 1.0])
        mir[kinds == 1] = np.diag([1.0, -1.0])
        mir[kinds == 2] = -np.eye(2)
    # mirror nodes of the ghosts (wall_model = "ghost", spec §3.2): reflect across the wall, corners through the corner
    L_, D_ = case.tank.L, case.tank.D
    img = walls.astype(np.float64).copy()
    img[:, 0] = np.where(walls[:, 0] < 0.0, -walls[:, 0], np.where(walls[:, 0] > L_, 2.0 * L_ - walls[:, 0], walls[:, 0]))
    img[:, 1] = np.where(walls[:, 1] < 0.0, -walls[:, 1], np.where(walls[:, 1] > D_, 2.0 * D_ - walls[:, 1], walls[:, 1]))
    return mir, img


def _step_params(case):
    """StepParams: the constants of the time-step bounds (38) and the δ-term's bound (docs/time_step.md)."""
    num, pr, h = case.numerics, case.properties, case.h
    sp = StepParams()
    sp.h = wp.float64(h)
    sp.c0 = wp.float64(pr.c0)
    sp.g = wp.float64(pr.g)
    sp.cfl_c = wp.float64(num.cfl_c)
    sp.cfl_v = wp.float64(num.cfl_v)
    sp.cfl_a = wp.float64(num.cfl_a)
    sp.cfl_delta = wp.float64(num.cfl_delta)
    sp.delta_bound = {"off": 0, "nu_max": 1, "operator": 2}[num.delta_bound]
    sp.cfl_delta_op = wp.float64(num.cfl_delta_operator)
    return sp


def _motion_params(mot, device):
    """MotionParams of an imposed motion (for a tank on a spring, its base's law)."""
    mp = MotionParams()
    mp.kind = {"none": 0, "harmonic": 1, "constant": 2, "table": 3}[mot.kind]
    mp.A = wp.float64(mot.A if mot.kind == "harmonic" else 0.0)
    mp.omega = wp.float64(mot.omega)
    mp.accel = wp.float64(mot.acceleration if mot.kind == "constant" else 0.0)
    if mot.kind == "table":
        tt, ty, tv, ta = (np.asarray(v, np.float64) for v in (mot.table_t, mot.table_y, mot.table_v, mot.table_a))
    else:
        tt = ty = tv = ta = np.zeros(1)
    mp.n_table = len(tt)
    mp.table_t = wp.array(tt, dtype=wp.float64, device=device)
    mp.table_y = wp.array(ty, dtype=wp.float64, device=device)
    mp.table_v = wp.array(tv, dtype=wp.float64, device=device)
    mp.table_a = wp.array(ta, dtype=wp.float64, device=device)
    return mp


def sdof_params(mot, mass_f, g):
    """SDOFParams of a sdof motion; M is the sum of the device's float32 masses (the sum the RHS reduces), so
    the spring's preload balances the discrete hydrostatic force."""
    M = float(np.sum(mass_f.astype(np.float32).astype(np.float64)))
    sp = SDOFParams()
    m, k, c = mot.tank_mass, mot.k_spring, mot.c_damper
    sp.m, sp.k, sp.c, sp.M, sp.g = (wp.float64(v) for v in (m, k, c, M, g))
    y, v = mot.y0, mot.v0  # E_couple(0) of kernels/sdof.py: the base at 0, the fluid at rest in the tank
    e0 = 0.5 * m * v * v + m * g * y + 0.5 * k * y * y - (m + M) * g * y + 0.5 * M * v * v + M * g * y
    sp.E0 = wp.float64(e0)
    return sp
