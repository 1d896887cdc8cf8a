"""SolverDeltaLES: the RK4 driver of the δ-LES-SPH (and les-sph) right-hand side, graph-capturable.

A step launches, per RK stage s (spec §6), one named term after the other, each a launch wrapper beside its
kernel taking the Model and the stage's fields (warpsph.stage.StageFields):
  kinematics(t_s) → neighbour grid → EOS → walls → gradients → [s = 0: free surface, no-shift mask]
  → shifting → fused RHS (continuity, momentum, energy terms) → float64 reductions
  → [s = 0: Δt selection; the recorder's launches, if one is passed] → work += b_s Δt P_s → RK4 stage update
and finally advances the device clock. Nothing in a step reads device memory on the host, so the step can
be captured once (``capture()``, with the recorder's launches inside) and replayed with ``wp.capture_launch``.
The solver records no output (warpsph.recorder) and never changes the Model.
"""
from __future__ import annotations

import math

import numpy as np
import warp as wp

from warpsph.kernels import (boundary, budget, free_surface, gradients, health, integrate, measure, motion, neighbors,
                             probe, record, reduce, reorder, rhs, sdof, shifting, sph, time_step, turbulence)
from warpsph.kernels.neighbors import grid_cells_per_support, neighbour_lanes, neighbour_layout  # noqa: F401
from warpsph.kernels.time_step import RunControl
from warpsph.stage import StageFields

__all__ = ["SolverDeltaLES", "RK4_B", "RK4_C", "neighbour_lanes", "grid_cells_per_support", "neighbour_layout"]

RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)  # weights
RK4_C = (0.0, 0.5, 0.5, 1.0)  # stage times
KERNEL_MODULES = (boundary, budget, free_surface, gradients, health, integrate, measure, motion, neighbors, probe,
                  record, reduce, reorder, rhs, sdof, shifting, sph, time_step, turbulence)


def case_t_end(model):
    """The end of the run its case asks for (s)."""
    return float(model.case.run_end_time)


class SolverDeltaLES:
    """RK4 integrator of the δ-LES-SPH system (33)–(38); ``scheme = "les-sph"`` reuses it with Monaghan terms.

    Parameters
    ----------
    model : warpsph.model.Model
    dt_fixed : > 0 forces a constant time step
    t_end : the end of the run (default the case's); steps past it are no-ops (Δt = 0)

    The model is read only: the run-control values (dt_fixed, t_end) live in the solver's own ``RunControl``.
    The stage's fields (``self.stage``) read as the solver's attributes too (``sol.p``, ``sol.fs``: tests, tools).
    """

    def __init__(self, model, dt_fixed=0.0, t_end=None):
        self.model = model
        self.device = model.device
        self.prm = model.params
        self.sp = model.step_params
        self.rc = RunControl()
        self.rc.dt_fixed = wp.float64(dt_fixed or 0.0)
        self.rc.t_end = wp.float64(case_t_end(model) if t_end is None else t_end)
        # neighbour layout: the model's (kernels/neighbors.py neighbour_layout)
        self.lanes, self.wall_lanes, self.cell_span = model.lanes, model.wall_lanes, model.cell_span
        self.stage = StageFields.allocate(model)
        self._allocate_rk4()
        self.sdof = model.sdof is not None  # the tank on a spring: the slope F_1 of its coupling (docs/sdof.md)
        if self.sdof:
            self.slope = wp.zeros((4, 1), dtype=wp.float64, device=self.device)
            self.red_slope = reduce.ColumnReducer(model.n_boundary, 1, int(reduce.OP_SUM), self.device)
        B = model.members
        self.dt = wp.full(B, 1.0e-6, dtype=wp.float64, device=self.device)  # per member of a batch
        self.bound = wp.zeros(B, dtype=int, device=self.device)
        # each member's own end (a member stopped alone: t_stop := its t, so its later steps are no-ops)
        self.t_stop = wp.full(B, 1.0e300, dtype=wp.float64, device=self.device)
        self.graph = None
        self._graph_state = None  # the state and the recorder the graph was captured with
        self._graph_recorder = None
        self.graph_reorder = None
        self._allocate_reorder()

    def _allocate_rk4(self):
        """The stage state Y_s (fluid + dummies: fluid entries from the RK update, dummy entries from the wall
        kernel) and the RK4 accumulator (fluid)."""
        m, dev = self.model, self.device
        nf, n = m.n_fluid, m.n_total
        z = lambda shape, dtype: wp.zeros(shape, dtype=dtype, device=dev)  # noqa: E731
        self.xs, self.us, self.rs = z(n, wp.vec2), z(n, wp.vec2), z(n, float)
        self.xa, self.ua, self.ra = z(nf, wp.vec2), z(nf, wp.vec2), z(nf, float)
        wp.copy(self.xs, wp.array(m.x0.astype(np.float32), dtype=wp.vec2, device=dev))

    def _allocate_reorder(self):
        """Reordering by cell (kernels/reorder.py): sort buffers (radix sort needs 2 n) and gather targets."""
        m, dev = self.model, self.device
        nf = m.n_fluid
        self.reorder_every = int(m.case.numerics.reorder_every)
        if self.reorder_every:
            z = lambda shape, dtype: wp.zeros(shape, dtype=dtype, device=dev)  # noqa: E731
            self.sort_keys, self.sort_perm = z(2 * nf, int), z(2 * nf, int)
            self.ro_x, self.ro_u, self.ro_rho, self.ro_mass, self.ro_pid = (z(nf, wp.vec2), z(nf, wp.vec2), z(nf, float),
                                                                           z(nf, float), z(nf, int))
            self.ncx = int(math.ceil(m.case.tank.L / self.prm.dr)) + 3  # Δr bins per row (kernels/reorder.py)
            self.ncy = int(math.ceil(m.case.tank.D / self.prm.dr)) + 3  # rows

    def __getattr__(self, name):
        # only reached for names the solver lacks: the stage's fields (StageFields)
        stage = self.__dict__.get("stage")
        if stage is not None and hasattr(stage, name):
            return getattr(stage, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # ------------------------------------------------------------------ right-hand side of one stage
    def _rhs(self, x, u, rho, mass, t, s, tank):
        m, f = self.model, self.stage
        if not self.sdof:
            motion.launch_stage_kinematics(m, f, t, self.dt, RK4_C[s], s)
        else:
            sdof.launch_tank_stage_kinematics(m, f, t, self.dt, RK4_C[s], s, tank)
        neighbors.launch_build_grid(m, f, x)
        sph.launch_eos(m, f, rho, mass)
        self._stage_pass(x, u, rho, mass, s, s == 0)
        if self.sdof:
            self._tank_coupling(x, u, rho, mass, s)

    def _tank_coupling(self, x, u, rho, mass, s):
        """The tank's acceleration at stage s (kernels/sdof.py): the pass just run at a_g = 0 gives F_y(a_g); its
        slope F_1 from the dummies; a by one division; the stage evaluated again at that a."""
        m, f = self.model, self.stage
        sdof.launch_tank_solve(m, f, x, rho, mass, self.red_slope, self.slope, s)
        self._stage_pass(x, u, rho, mass, s, False)
        sdof.launch_tank_finish(m, f, s)

    def _stage_pass(self, x, u, rho, mass, s, detect):
        """The stage's terms at kin[s]: walls, gradients, [detect: free surface], shifting, the fused RHS and its
        reductions."""
        m, f = self.model, self.stage
        boundary.launch_wall_update(m, f, x, u, rho, s)
        gradients.launch_renormalised_gradients(m, f, x, u, rho)
        if detect:  # free-surface flags: once per step, frozen for the other stages (spec §2.7 item 6)
            free_surface.launch_free_surface(m, f, x)
            shifting.launch_freeze_shift_mask(m, f)
        shifting.launch_shifting_velocity(m, f, x)
        rhs.launch_fluid_rhs(m, f, x, u, rho, mass, s)
        reduce.launch_stage_reductions(f, s)

    def _step_launches(self, state, recorder=None, force_row=0):
        m, f = self.model, self.stage
        for s in range(4):
            if s == 0:
                x, u, rho = state.x, state.u, state.rho
            else:
                x, u, rho = self.xs, self.us, self.rs
            self._rhs(x, u, rho, state.mass, state.t, s, state.tank)
            if s == 0:
                time_step.launch_select_time_step(m, self.rc, self.t_stop, f, state, self.dt, self.bound)
                if recorder is not None:  # the state at t_n with its Δt: the recorder's launches
                    recorder.record(self, state, force_row)
            budget.launch_accumulate_work(m, f, s, RK4_B[s], self.dt, state.work)
            c_next = RK4_C[s + 1] if s < 3 else 0.0
            integrate.launch_rk4_stage(m, state, (self.xs, self.us, self.rs), (self.xa, self.ua, self.ra), f, self.dt,
                                       RK4_B[s], c_next, s)
            if self.sdof:
                sdof.launch_tank_rk4_stage(f, state.tank, self.dt, RK4_B[s], c_next, s)
        integrate.launch_advance_clock(m, state, self.dt)

    def _reorder_launches(self, state):
        nf = self.model.n_fluid
        wp.launch(reorder.cell_keys, nf, inputs=[self.prm, state.x, self.ncx, self.ncy, state.t, self.rc.t_end,
                                                 self.t_stop, self.sort_keys, self.sort_perm])
        wp.utils.radix_sort_pairs(self.sort_keys, self.sort_perm, nf)
        wp.launch(reorder.gather_state, nf, inputs=[self.sort_perm, state.x, state.u, state.rho, state.mass, state.pid,
                                                    self.ro_x, self.ro_u, self.ro_rho, self.ro_mass, self.ro_pid])
        for dst, src in ((state.x, self.ro_x), (state.u, self.ro_u), (state.rho, self.ro_rho),
                         (state.mass, self.ro_mass), (state.pid, self.ro_pid)):
            wp.copy(dst, src, count=nf)

    def reorder(self, state):
        """Sort the fluid particles of `state` by cell (the physics is unchanged; sums change at round-off)."""
        if not self.reorder_every:
            return
        if self.graph_reorder is not None and self._graph_state is state:
            wp.capture_launch(self.graph_reorder)
        else:
            self._reorder_launches(state)

    # ------------------------------------------------------------------ public API
    def step(self, state_in, state_out=None, recorder=None):
        """Advance one RK4 step (Δt chosen on the device). ``state_out`` defaults to ``state_in`` (in place);
        `recorder` (warpsph.recorder.Recorder) records the state at t_n from within the step.

        Every `numerics.reorder_every` steps (counted by the state's step number, so a resumed run reorders at
        the same steps as the uninterrupted one) the fluid particles are first sorted by cell."""
        if state_out is not None and state_out is not state_in:
            state_out.assign(state_in)
        state = state_out if state_out is not None else state_in
        if self.reorder_every:
            k = getattr(state, "host_step", None)
            if k is None:  # one host read per State, at its first step here (a batch: its running members')
                k = int(state.step.numpy().max())
            if k > 0 and k % self.reorder_every == 0:
                self.reorder(state)
            state.host_step = k + 1
        if self.graph is not None and self._graph_state is state and self._graph_recorder is recorder:
            wp.capture_launch(self.graph)
        else:
            self._step_launches(state, recorder)

    def capture(self, state, recorder=None):
        """Capture one step on `state` (with `recorder`'s launches) as a graph, and the reordering as another;
        later ``step(state, recorder=recorder)`` calls replay them."""
        for m in KERNEL_MODULES:
            wp.load_module(m, device=self.device)
        with wp.ScopedCapture(device=self.device) as cap:
            self._step_launches(state, recorder)
        self.graph = cap.graph
        if self.reorder_every:
            with wp.ScopedCapture(device=self.device) as cap:
                self._reorder_launches(state)
            self.graph_reorder = cap.graph
        self._graph_state = state
        self._graph_recorder = recorder

    def evaluate(self, state, recorder=None):
        """Evaluate the first-stage RHS on `state` without advancing it; `recorder` records a series row (the
        final sample)."""
        t_end = self.rc.t_end
        self.rc.t_end = wp.float64(-1.0)  # Δt := 0, so the stage updates leave the state unchanged
        try:
            self._step_launches(state, recorder, force_row=1)
        finally:
            self.rc.t_end = t_end

    # ------------------------------------------------------------------ host reads (tests, tools)
    def fields(self, state):
        """Current per-particle diagnostics of the last evaluated stage (host copies in model order, for tests
        and tools)."""
        nf, f = self.model.n_fluid, self.stage
        pid = state.pid.numpy()
        o = lambda a: state.in_model_order(a, nf, pid)  # noqa: E731
        return {
            "x": o(state.x.numpy()), "u": o(state.u.numpy()), "rho": o(state.rho.numpy()),
            "p": o(f.p.numpy()), "lam": o(f.lam.numpy()), "normal": o(f.normal.numpy()),
            "fs": o(f.fs.numpy()), "mu_t": o(f.mu_t.numpy()), "nu_delta": o(f.nu_delta.numpy()),
            "vort": o(f.vort.numpy()), "ds": o(f.ds.numpy()), "n_neigh": o(f.n_neigh.numpy()),
            "gamma": o(f.gamma.numpy()), "fill": o(f.fill.numpy()), "shift_sum": o(f.shift_sum.numpy()),
            "dudt": o(f.ku.numpy()), "drhodt": o(f.kr.numpy()), "p_wall": f.p.numpy()[nf:],
            "sums": o(f.sums.numpy()[:, :nf].T),
            "maxs": o(f.maxs.numpy()[:, :nf].T),
        }
