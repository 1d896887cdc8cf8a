"""Batched members: B runs of one case stepped together in one set of arrays, one neighbour grid and one graph.

At small N a step is launch-bound (~25 launches per RK stage whatever the particle count; docs/performance.md),
so the members of an ensemble cost nearly one run's time when stepped together. A batch differs from its members'
solo runs in the layout only:

* ``build_batch(cases)``: each member's own Model (``build_model``: its seed, its lattice noise), then one Model
  of all: the fluid of member 0, 1, ..., then the dummies of member 0, 1, ...; ``model.member`` the member of
  each slot. The members overlap in the tank's coordinates (an offset would cost float32 precision of the
  positions); the member is the neighbour grid's group (kernels/neighbors.py ``launch_build_grid``), and a
  grouped query visits the member's own points in index order, so a member's neighbour sums run in the order of
  its solo run.
* Per member: the clock, Δt and its bound, the works, the Δt-bound counters (warpsph/state.py), the stage
  kinematics and the column blocks of the float64 sums and maxima (warpsph/stage.py; each member's columns over
  its own slots, the reduction tree of its solo run), its own end ``solver.t_stop`` (a stopped member's steps are
  no-ops).
* ``BatchSimulation``: one ``Simulation`` per member (``parts=``: its Model, ``MemberState``, the batch's solver
  and a ``Recorder`` of the member), so each member writes its own run file, checkpoint and lock exactly as its
  solo run; the batch steps them all and polls each; a member whose health check fails is stopped alone (its
  file closed "failed", as a solo run's), the others go on.

Every member's series and snapshots equal its solo run's bit for bit (tests/test_batch.py). The members share the
case but for ``run.seed`` and ``run.lattice_noise``; the settling (``run.settle_time``) and the tank on a spring
are refused in a batch.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

__all__ = ["BatchError", "BatchSimulation", "MemberState", "build_batch", "check_members", "MEMBER_KEYS"]

MEMBER_KEYS = ("run.seed", "run.lattice_noise")  # what may differ between the members of a batch


class BatchError(ValueError):
    """A batch that cannot be built (one line)."""


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def check_members(cases):
    """One-line BatchError unless the cases differ in MEMBER_KEYS only (and the batch can hold them)."""
    if not cases:
        raise BatchError("a batch needs at least one member")
    ref = _flat(cases[0].to_dict())
    for b, c in enumerate(cases[1:], 1):
        d = _flat(c.to_dict())
        diff = sorted(k for k in set(ref) | set(d) if ref.get(k) != d.get(k) and k not in MEMBER_KEYS)
        if diff:
            raise BatchError(f"batch member {b} differs from member 0 in {', '.join(diff)}: the members of a batch "
                             f"share the case but for {', '.join(MEMBER_KEYS)}")
    c = cases[0]
    if c.motion.kind == "sdof":
        raise BatchError("motion.kind = 'sdof' (the tank on a spring) cannot run in a batch: run its members alone")
    if c.run.settle_time > 0.0:
        raise BatchError("run.settle_time > 0 cannot run in a batch: run its members alone, or settle_time = 0")


def _params(solo, B):
    """The batch's SPHParams: the member's, with the counts of B members."""
    from warpsph.kernels.sph import SPHParams

    prm = SPHParams()
    for name in SPHParams.vars:
        setattr(prm, name, getattr(solo.params, name))
    nf, nb = solo.n_fluid, solo.n_boundary
    prm.n_fluid, prm.n_total, prm.n_members, prm.nf_member, prm.nb_member = B * nf, B * (nf + nb), B, nf, nb
    return prm


def build_batch(cases, device="cpu"):
    """(batch Model, member Models) of the member cases (one per member; ``check_members``)."""
    import warp as wp

    from warpsph.model import Model, build_model

    check_members(cases)
    solos = [build_model(c, device) for c in cases]
    B, m0 = len(solos), solos[0]
    nf, nb = m0.n_fluid, m0.n_boundary
    if any(m.n_fluid != nf for m in solos):  # noise moves particles, never adds any
        raise BatchError("the members of a batch must have the same particle counts")
    def fluid_then_dummies(arrays):
        return np.concatenate([a[:nf] for a in arrays] + [a[nf:] for a in arrays])

    x0 = fluid_then_dummies([m.x0 for m in solos])
    mass = fluid_then_dummies([m.mass.numpy() for m in solos])
    member = np.concatenate([np.repeat(np.arange(B), nf), np.repeat(np.arange(B), nb)]).astype(np.int32)
    tile = lambda a, dt: wp.array(np.concatenate([a.numpy()] * B), dtype=dt, device=device)  # noqa: E731
    fields = {f.name: getattr(m0, f.name) for f in dataclasses.fields(Model)}
    fields.update(
        n_fluid=B * nf, n_boundary=B * nb, params=_params(m0, B), x0=x0,
        rho_init=np.concatenate([m.rho_init for m in solos]),
        mass=wp.array(mass, dtype=float, device=device), vol_wall=np.tile(m0.vol_wall, B),
        wall_mirror=tile(m0.wall_mirror, wp.mat22), wall_image=tile(m0.wall_image, wp.vec2),
        total_mass=float(sum(m.total_mass for m in solos)), members=B,
        member=wp.array(member, dtype=wp.int32, device=device))
    return Model(**fields).freeze(), solos


class MemberState:
    """Member b's view of the batch's State, shaped as its solo run's State (checkpoints, health checks): the
    clock, works, counters and tank state are slices of the batch's arrays; x, u, ρ, mass, pid its fluid slots
    (``to_numpy``/``load_numpy`` add its dummies)."""

    FIELDS = ("x", "u", "rho", "mass", "pid")
    CLOCK = ("t", "step", "work", "bound_counts", "tank")

    def __init__(self, state, b):
        from warpsph.kernels.budget import N_WORK

        model = state.model
        self.batch, self.b, self.device = state, b, state.device
        nf, nb = model.nf_member, model.nb_member
        self._fl = slice(b * nf, (b + 1) * nf)
        self._du = slice(model.n_fluid + b * nb, model.n_fluid + (b + 1) * nb)
        self.t, self.step = state.t[b:b + 1], state.step[b:b + 1]
        self.work = state.work[b * N_WORK:(b + 1) * N_WORK]
        self.bound_counts = state.bound_counts[b * 5:(b + 1) * 5]
        self.tank = state.tank[b * 6:(b + 1) * 6]
        for k in self.FIELDS:
            setattr(self, k, getattr(state, k)[self._fl])
        self.host_step = None

    def to_numpy(self) -> dict:
        out = {k: np.concatenate([getattr(self.batch, k)[s].numpy() for s in (self._fl, self._du)])
               for k in self.FIELDS}
        out.update({k: getattr(self, k).numpy().copy() for k in self.CLOCK})
        return out

    def load_numpy(self, data: dict):
        import warp as wp

        nf = self._fl.stop - self._fl.start
        for k in self.FIELDS + self.CLOCK:
            if k not in data:
                raise ValueError(f"state field {k!r} missing")
            src = np.asarray(data[k])
            parts = [(getattr(self.batch, k)[self._fl], src[:nf]), (getattr(self.batch, k)[self._du], src[nf:])] \
                if k in self.FIELDS else [(getattr(self, k), src)]
            for dst, v in parts:
                a = wp.array(v, dtype=dst.dtype, device=self.device)
                if a.shape != dst.shape:
                    raise ValueError(f"state field {k!r}: shape {src.shape} does not match the model")
                wp.copy(dst, a)

    def in_model_order(self, values, n=None, pid=None):
        from warpsph.state import State

        return State.in_model_order(self, values, n, pid)


class _BatchRecorder:
    """The launches of every member's Recorder at the first stage of a step (one graph with the step)."""

    def __init__(self, recorders):
        self.recorders = recorders

    def record(self, solver, state, force_row=0):
        for r in self.recorders:
            r.record(solver, state, force_row)


class BatchSimulation:
    """B members of one case (``cases``, one per member; ``outs`` their run files) stepped together to t_end.

    ``run()`` returns each member's summary (that of ``Simulation.run``). resume: continue every member (or, a
    list, those marked) from its checkpoint (a member already complete stays frozen); max_steps, wall_limit:
    stop after that many batch steps or wall-clock seconds (each member's file closed "interrupted" with its
    checkpoint, as a solo run's ``--max-steps``).
    """

    def __init__(self, cases, outs, device="auto", resume=False, capture=None, poll_every=None, dt_fixed=0.0,
                 max_steps=None, wall_limit=None, quiet=True):
        import warp as wp

        from warpsph.recorder import Recorder
        from warpsph.simulation import Simulation, choose_device, device_memory, memory_estimate
        from warpsph.solver import SolverDeltaLES
        from warpsph.state import State

        if len(outs) != len(cases):
            raise BatchError(f"{len(cases)} member cases but {len(outs)} output files")
        wp.config.log_level = wp.LOG_WARNING
        self.device = choose_device(device if device != "auto" else cases[0].run.device)
        self.t_end = cases[0].run_end_time
        self.max_steps, self.wall_limit = max_steps, wall_limit
        resume = list(resume) if isinstance(resume, (list, tuple)) else [bool(resume)] * len(cases)
        need, have = len(cases) * memory_estimate(cases[0]), device_memory(self.device)
        if need > have:  # before allocating: B members take B times one member's memory
            raise BatchError(f"a batch of {len(cases)} members needs at least {need / 2**30:.3g} GiB on "
                             f"{self.device}, more than its {have / 2**30:.3g} GiB; use a smaller --batch")
        with wp.ScopedDevice(self.device):
            self.model, solos = build_batch(cases, self.device)
            self.state = State(self.model)
            self.solver = SolverDeltaLES(self.model, dt_fixed=dt_fixed, t_end=self.t_end)
            recs = [Recorder(m, series_every=m.case.output.series_every, snapshot_interval=m.case.snapshot_interval,
                             member=b) for b, m in enumerate(solos)]
        self.recorder = _BatchRecorder(recs)
        self.capture = self.device.startswith("cuda") if capture is None else bool(capture)
        self.members = [Simulation(c, out=o, device=self.device, resume=resume[b], quiet=quiet, capture=self.capture,
                                   pipeline=False, poll_every=poll_every, dt_fixed=dt_fixed,
                                   parts=(solos[b], MemberState(self.state, b), self.solver, recs[b]))
                        for b, (c, o) in enumerate(zip(cases, outs))]
        self.poll_every = min(m.poll_every for m in self.members)
        self.launched = 0
        self._stop_signal = None

    def _freeze(self, b):
        """Member b takes no more steps: its end := its time (its steps are no-ops from now on)."""
        import warp as wp

        wp.copy(self.solver.t_stop[b:b + 1], self.state.t[b:b + 1])

    def _open(self, summaries, wall0):
        """Open every member (resume or start); those with nothing left to run, or that cannot be opened (a
        corrupt checkpoint, a locked file: the one-line error of its solo run), are frozen. Returns the open."""
        from warpsph.io_hdf5 import RunFileError
        from warpsph.simulation import RunStopped

        active = []
        for b, sim in enumerate(self.members):
            try:
                opened = sim._open()
            except (RunFileError, RunStopped, OSError, ValueError, RuntimeError) as e:
                self._freeze(b)
                summaries[b] = sim._summary("failed", str(e), 0, wall0)
                continue
            if opened:
                active.append(b)
                continue
            self._freeze(b)
            summaries[b] = sim._summary("complete", "already complete", 0, wall0)
        return active

    def _poll(self, active, summaries, wall0):
        """Each open member writes its rows and snapshots; a failing one is stopped alone. Returns the open."""
        from warpsph.simulation import SimulationError

        still = []
        for b in active:
            sim = self.members[b]
            try:
                sim._poll()
            except SimulationError as e:
                self._freeze(b)
                sim._finish("failed", str(e))
                summaries[b] = sim._summary("failed", str(e), sim.step, wall0)
                continue
            still.append(b)
        return still

    def _stop(self, active, summaries, status, reason, wall0):
        for b in active:
            sim = self.members[b]
            sim.write_checkpoint()
            sim._finish(status, reason)
            summaries[b] = sim._summary(status, reason, sim.step, wall0)

    def _handle_signal(self, signum, frame):
        self._stop_signal = signum

    def run(self):
        """Step the batch to t_end (or to a stop); every member's summary, in member order."""
        import signal

        old = {s: signal.signal(s, self._handle_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            return self._run()
        finally:
            for s, h in old.items():
                signal.signal(s, h)

    def _run(self):
        import warp as wp

        wall0 = time.time()
        summaries = [None] * len(self.members)
        with wp.ScopedDevice(self.device):
            active = self._open(summaries, wall0)
            if not active:
                return summaries
            self.solver.rc.t_end = wp.float64(self.t_end)
            self.state.host_step = None
            if self.capture:
                self.solver.capture(self.state, self.recorder)
            out = self.members[0].case.output
            ck, ck_secs = out.checkpoint_every_steps, out.checkpoint_every_seconds
            last_ck, last_wall = int(self.state.step.numpy().max()), time.time()
            while active:
                self._steps()
                active = self._poll(active, summaries, wall0)
                t, step = self.state.t.numpy(), int(self.state.step.numpy().max())
                if all(t[b] >= self.t_end * (1 - 1e-12) for b in active):
                    break
                reason = self._stop_reason(wall0)
                if reason is not None:
                    self._stop(active, summaries, "interrupted", reason, wall0)
                    return summaries
                if (ck and step - last_ck >= ck) or (ck_secs and time.time() - last_wall >= ck_secs):
                    for b in active:  # on the solo run's cadences (output.checkpoint_every_steps / _seconds)
                        self.members[b].write_checkpoint()
                    last_ck, last_wall = step, time.time()
            if active:  # the final sample at t_end of every member still running
                self.solver.evaluate(self.state, self.recorder)
                for b in self._poll(active, summaries, wall0):
                    sim = self.members[b]
                    sim.write_checkpoint(final=True)
                    sim._finish("complete", "")
                    summaries[b] = sim._summary("complete", "", sim.step, wall0)
        return summaries

    def _steps(self):
        """Up to poll_every batch steps (fewer at a signal or at max_steps)."""
        n = self.poll_every
        if self.max_steps is not None:
            n = min(n, self.max_steps - self.launched)
        k = 0
        while k < n and (self._stop_signal is None or (self.launched == 0 and k == 0)):
            self.solver.step(self.state, recorder=self.recorder)
            k += 1
        self.launched += k

    def _stop_reason(self, wall0):
        from warpsph.simulation import stop_message

        if self._stop_signal is not None:
            due = "signal"
        elif self.max_steps is not None and self.launched >= self.max_steps:
            due = "max_steps"
        elif self.wall_limit is not None and time.time() - wall0 > self.wall_limit:
            due = "wall"
        else:
            return None
        return stop_message(due, self._stop_signal, self.launched, self.wall_limit)
