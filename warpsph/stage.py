"""StageFields: the arrays an RK stage evaluates into, one bundle handed to every pass's launch wrapper.

A pass of kernels/ reads the stage state (x, u, ρ: the State at stage 0, the solver's stage buffers after) and
writes its results here: the neighbour grid, p and V (fluid + dummies), the pass-1 gradients and closures, the
free-surface flags, the shifting velocity, the RHS k = (dr/dt, dû/dt, dρ/dt), the per-particle budget columns and
their reductions per stage, and the stage kinematics. Allocated once per solver, so a step launches only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from warpsph.kernels import boundary, gradients, reduce, rhs, sdof
from warpsph.kernels.budget import N_MAX, N_SUM

__all__ = ["StageFields"]


@dataclass
class StageFields:
    grid: wp.HashGrid  # cells prm.cell = support / cell_span wide (kernels/neighbors.py)
    points: wp.array  # (n_total,) vec3: the stage positions as HashGrid points
    p: wp.array  # (n_total,) pressure [Pa]; dummies: the wall's
    vol: wp.array  # (n_total,) V = m/ρ [m²]; dummies: fixed
    ds: wp.array  # (n_total,) vec2 shifting velocity δu [m/s] (dummies stay 0)
    lam: wp.array  # (n_fluid,) λ_min(L_i)
    normal: wp.array  # (n_fluid,) vec2 outward normal
    grad_rho: wp.array  # (n_fluid,) vec2 ⟨∇ρ⟩^L
    grad_u: wp.array  # (n_fluid,) mat22 ∇u
    mu_t: wp.array  # (n_fluid,) μ_T (kernels/turbulence.py)
    nu_delta: wp.array  # (n_fluid,) ν^δ
    tau: wp.array  # (n_fluid,) mat22 les-sph's SPS stress τ/ρ
    vort: wp.array  # (n_fluid,) ω
    shift_sum: wp.array  # (n_fluid,) vec2 raw shifting sum of (37)
    uij_max: wp.array  # (n_fluid,) max_j |u_ij| (the shifting cap)
    n_neigh: wp.array  # (n_fluid,) neighbour count
    fs_raw: wp.array  # (n_fluid,) free-surface flags before the vicinity
    fs: wp.array  # (n_fluid,) 0 interior, 1 free surface, 2 vicinity (frozen for the step)
    shift_off: wp.array  # (n_fluid,) no-shift mask (frozen for the step)
    gamma: wp.array  # (n_fluid,) vec2 Γ_i = Σ_j ∇W V_j
    fill: wp.array  # (n_fluid,) Σ_j W V_j
    kx: wp.array  # (n_fluid,) vec2 dr/dt = u + δu
    ku: wp.array  # (n_fluid,) vec2 dû/dt
    kr: wp.array  # (n_fluid,) dρ/dt
    # per member b of a batch (warpsph/batch.py; b = 0 solo) a block of columns: b·N_SUM + SUM_*, b·N_MAX + MAX_*,
    # b·N_KIN + k, each member's per-particle columns over its own nf_member slots (its solo run's reduction tree)
    red_sum: reduce.ColumnReducer  # per-particle budget columns (its vals: sums[b·N_SUM + SUM_*, i]) → stage_sum
    red_max: reduce.ColumnReducer  # per-particle maxima (maxs[b·N_MAX + MAX_*, i]) → stage_max
    stage_sum: wp.array  # (4, B·N_SUM) float64, row s: the sums of stage s
    stage_max: wp.array  # (4, B·N_MAX) float64
    kin: wp.array  # (4, B·N_KIN) float64 tank kinematics of each stage (kernels/motion.py, kernels/sdof.py)
    lanes: int  # threads per fluid particle in the neighbour passes (model.lanes)
    wall_lanes: int  # threads per dummy in the wall pass
    part_grad: wp.array = None  # lanes > 1: each lane's share of the pass-1 sums
    part_rhs: wp.array = None  # lanes > 1: each lane's share of the RHS pair sums
    part_wall: wp.array = None  # wall_lanes > 1: each lane's share of the dummies' Shepard sums

    @property
    def sums(self):
        return self.red_sum.vals

    @property
    def maxs(self):
        return self.red_max.vals

    @classmethod
    def allocate(cls, model):
        dev = model.device
        nf, n, nb, B = model.n_fluid, model.n_total, model.n_boundary, model.members
        L, D = model.case.tank.L, model.case.tank.D
        cell = model.params.cell
        grid = wp.HashGrid(int(math.ceil(L / cell)) + 6, int(math.ceil(D / cell)) + 6, 1, device=dev)
        grid.reserve(n)
        z = lambda shape, dtype: wp.zeros(shape, dtype=dtype, device=dev)  # noqa: E731
        vol = z(n, float)
        v = np.zeros(n, np.float32)
        v[nf:] = model.vol_wall
        vol.assign(v)
        lanes, wall_lanes = model.lanes, model.wall_lanes
        # neighbour lanes: each lane writes its share of the pair sums into part_*, a combine kernel adds them in
        # lane order; the dummies' Shepard pass by the same rule, on their own count
        return cls(
            grid=grid, points=z(n, wp.vec3), p=z(n, float), vol=vol, ds=z(n, wp.vec2),
            lam=z(nf, float), normal=z(nf, wp.vec2), grad_rho=z(nf, wp.vec2), grad_u=z(nf, wp.mat22),
            mu_t=z(nf, float), nu_delta=z(nf, float), tau=z(nf, wp.mat22), vort=z(nf, float),
            shift_sum=z(nf, wp.vec2), uij_max=z(nf, float), n_neigh=z(nf, int), fs_raw=z(nf, int), fs=z(nf, int),
            shift_off=z(nf, int), gamma=z(nf, wp.vec2), fill=z(nf, float),
            kx=z(nf, wp.vec2), ku=z(nf, wp.vec2), kr=z(nf, float),
            red_sum=reduce.ColumnReducer(model.nf_member, B * N_SUM, int(reduce.OP_SUM), dev),
            red_max=reduce.ColumnReducer(model.nf_member, B * N_MAX, int(reduce.OP_MAX), dev),
            stage_sum=z((4, B * N_SUM), wp.float64), stage_max=z((4, B * N_MAX), wp.float64),
            kin=z((4, B * sdof.N_KIN), wp.float64), lanes=lanes, wall_lanes=wall_lanes,
            part_grad=wp.zeros(nf * lanes, dtype=gradients.GradSums, device=dev) if lanes > 1 else None,
            part_rhs=wp.zeros(nf * lanes, dtype=rhs.RhsSums, device=dev) if lanes > 1 else None,
            part_wall=wp.zeros(nb * wall_lanes, dtype=boundary.WallSums, device=dev) if wall_lanes > 1 else None,
        )
