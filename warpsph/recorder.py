"""Recorder: the run's output on the device (series rows and snapshots) and its reads by the host.

The solver only steps; a recorder passed to ``SolverDeltaLES.step(state, recorder=...)`` is handed the first
stage of each step (the state at t_n, Δt chosen) and launches there, into the same captured graph as the step:
the pressure probes, the wave gauges and the walls' forces (kernels/measure.py), one series row every
`series_every` steps into a device ring buffer (kernels/record.py ``record_row``), and, when t_n reaches the next output time, a snapshot into one of a few device slots
(``snapshot_store``, ``snapshot_commit``; scattered into particle order by ``pid``). The run loop
(warpsph.simulation) owns the recorder and reads it at its polling cadence: ``read_series``, ``read_snapshots``,
pipelined through ``copy_to_host`` / ``wait_host``. What it records never feeds back into the physics.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from warpsph.kernels import measure, probe, record, reduce, sdof
from warpsph.kernels.budget import N_MAX, N_SUM, N_WORK
from warpsph.kernels.measure import GAUGE_SAMPLES_PER_DR, WALL_COLUMNS

__all__ = ["Recorder", "SNAPSHOT_FIELDS"]

SNAPSHOT_FIELDS = ("x", "u", "p", "rho", "muT_mu", "vorticity", "fs")  # kernels/record.py snapshot_store


def contact_owners(xb, dx, dy, L, D):
    """The dummies that book the contact spring (kernels/measure.py wall_force): for each dummy of the first layer
    of a wall (not a corner) its wall in the order of ``sph.wall_gaps`` (0 left, 1 right, 2 bottom, 3 roof; −1 for
    the others) and its span along the wall, the ends of each wall open, so every particle has one owner per wall."""
    nb = len(xb)
    contact = np.full(nb, -1, np.int32)
    span = np.zeros((nb, 2), np.float32)
    x, y = xb[:, 0], xb[:, 1]
    inner = {0: (x < 0.0) & (x > -dx), 1: (x > L) & (x < L + dx), 2: (y < 0.0) & (y > -dy), 3: (y > D) & (y < D + dy)}
    across = {0: (y > 0.0) & (y < D), 1: (y > 0.0) & (y < D), 2: (x > 0.0) & (x < L), 3: (x > 0.0) & (x < L)}
    for k in range(4):
        idx = np.flatnonzero(inner[k] & across[k])
        along = (y if k < 2 else x)[idx]
        order = np.argsort(along)
        idx, along = idx[order], along[order]
        mid = 0.5 * (along[1:] + along[:-1])  # the spans meet half-way between neighbouring dummies
        lo = np.concatenate([[-1.0e30], mid])
        hi = np.concatenate([mid, [1.0e30]])
        contact[idx] = k
        span[idx, 0], span[idx, 1] = lo, hi
    return contact, span


class Recorder:
    """Series rows and snapshots of a run of `model`.

    Parameters
    ----------
    series_every : record one series row every this many steps
    ring_capacity : rows held on the device between two host reads
    snapshot_interval : simulated seconds between snapshots (0: none), the first at `snapshot_start`
    snapshot_slots : snapshots held on the device between two host reads
    member : the member of a batch this recorder records (warpsph/batch.py): `model` is then that member's own
        (solo) model, and the launches read the member's views of the batch's state and stage fields (its clock,
        its columns, its slots; ``member_views``), so its rows and snapshots are those of its solo run
    """

    def __init__(self, model, series_every=1, ring_capacity=4096, snapshot_interval=0.0, snapshot_start=0.0,
                 snapshot_slots=8, member=0):
        self.model = model
        self.member = int(member)
        dev = self.device = model.device
        nf = model.n_fluid
        z = lambda shape, dtype: wp.zeros(shape, dtype=dtype, device=dev)  # noqa: E731
        self.series_every = int(series_every)
        self.probe_out = z(len(model.probes), wp.float64)
        out = model.case.output
        names = out.probes.names()
        if len(names) != len(model.probes) - 1:  # build_model(probes=...): numbered instead
            names = [str(k) for k in range(1, len(model.probes))]
        self.columns = record.row_columns(names, out.gauges.names())
        self._allocate_measurements(model)
        self.ring = z((ring_capacity, len(self.columns)), wp.float64)
        self.rows = z(1, int)
        self.rows_read = 0
        self.snapshot_interval = float(snapshot_interval)
        self.snap_next = wp.full(1, snapshot_start if snapshot_interval > 0 else 1.0e300, dtype=wp.float64,
                                 device=dev)
        self.snap_count = z(1, int)
        self.snaps_read = 0
        S = snapshot_slots
        self.snap = {
            "x": z((S, nf), wp.vec2), "u": z((S, nf), wp.vec2), "p": z((S, nf), float), "rho": z((S, nf), float),
            "muT_mu": z((S, nf), float), "vorticity": z((S, nf), float), "fs": z((S, nf), int),
        }
        self.snap_t = z(S, wp.float64)
        self.snap_step = z(S, int)
        self._mirror = None  # host copies for the pipelined step loop (copy_to_host), and its event
        self._event = None

    def _allocate_measurements(self, model):
        """The wave gauges' lines and fill samples (every Δr/4 over [0, D]) and the walls' force columns: each
        dummy's wall for x and y (a corner's x part to its lateral wall, its y part to the bottom or roof)."""
        dev, case = self.device, model.case
        xg = np.asarray(case.output.gauges.values(), np.float32)
        self.gauge_x = wp.array(xg, dtype=float, device=dev)
        self.gauge_dy = float(model.dy / GAUGE_SAMPLES_PER_DR)
        n_samp = int(np.floor(case.tank.D / self.gauge_dy)) + 1
        self.gauge_fill = wp.zeros((len(xg), n_samp), dtype=float, device=dev)
        self.eta_out = wp.zeros(len(xg), dtype=wp.float64, device=dev)
        xb = model.x0[model.n_fluid:]
        L, D = case.tank.L, case.tank.D
        col = {w: 2 * k for k, w in enumerate(measure.WALLS)}
        cx = np.where(xb[:, 0] < 0.0, col["left"], np.where(xb[:, 0] > L, col["right"],
                      np.where(xb[:, 1] < 0.0, col["bottom"], col["roof"])))
        cy = np.where(xb[:, 1] < 0.0, col["bottom"], np.where(xb[:, 1] > D, col["roof"],
                      np.where(xb[:, 0] < 0.0, col["left"], col["right"]))) + 1
        self.wall_side = wp.array(np.stack([cx, cy], 1).astype(np.int32), dtype=int, device=dev)
        contact, span = contact_owners(xb, model.dx, model.dy, L, D)
        self.wall_contact = wp.array(contact, dtype=int, device=dev)
        self.wall_span = wp.array(span, dtype=wp.vec2, device=dev)
        self.red_wall = reduce.ColumnReducer(model.n_boundary, len(WALL_COLUMNS), int(reduce.OP_SUM), dev)
        self.wall_out = wp.zeros((1, len(WALL_COLUMNS)), dtype=wp.float64, device=dev)

    def member_views(self, solver, state):
        """This member's views of the batch: its clock, Δt and bound (1-element slices), its column blocks of the
        stage sums, maxima and kinematics, its works, and its fluid slots (contiguous: kernels/reorder.py keeps
        the members apart). A solo run's member 0 views the whole arrays."""
        b, f, bm = self.member, solver.stage, solver.model
        nf, NS, NM, NK, NW = bm.nf_member, N_SUM, N_MAX, sdof.N_KIN, N_WORK
        one = slice(b, b + 1)
        fl = slice(b * nf, (b + 1) * nf)
        return dict(t=state.t[one], step=state.step[one], dt=solver.dt[one], bound=solver.bound[one],
                    kin=f.kin[:, b * NK:(b + 1) * NK], sums=f.stage_sum[:, b * NS:(b + 1) * NS],
                    maxs=f.stage_max[:, b * NM:(b + 1) * NM], work=state.work[b * NW:(b + 1) * NW],
                    x=state.x[fl], u=state.u[fl], rho=state.rho[fl], pid=state.pid[fl], p=f.p[fl], mu_t=f.mu_t[fl],
                    vort=f.vort[fl], fs=f.fs[fl])

    def _measure(self, solver, state, v, force_row):
        """The wave gauges and the walls' forces of this step's row (skipped inside the kernels on the others)."""
        m, f, prm = self.model, solver.stage, solver.model.params
        every, b = self.series_every, self.member
        if self.eta_out.shape[0]:
            wp.launch(measure.gauge_fill, self.gauge_fill.shape,
                      inputs=[prm, f.grid.id, state.x, f.vol, self.gauge_x, self.gauge_dy, v["step"], v["dt"],
                              every, force_row, b, self.gauge_fill])
            wp.launch(measure.gauge_level, self.eta_out.shape[0],
                      inputs=[self.gauge_fill, self.gauge_dy, self.eta_out])
        wp.launch(measure.wall_force, m.n_boundary,
                  inputs=[prm, f.grid.id, state.x, state.u, state.rho, f.p, f.vol, state.mass, f.mu_t, f.tau,
                          solver.model.wall_mirror, self.wall_side, self.wall_contact, self.wall_span, v["step"],
                          v["dt"], every, force_row, b, self.red_wall.vals])
        self.red_wall(self.wall_out, 0)

    # ------------------------------------------------------------------ device side (inside the step)
    def record(self, solver, state, force_row=0):
        """The launches at the first stage of a step of `solver` on `state`: x, u, ρ of the state are the stage's
        own; p, μ_T, ω, the free-surface flags, the maxima and sums come from the solver's StageFields, Δt and its
        bound from the solver (a batch member's: its views, ``member_views``)."""
        m, f = self.model, solver.stage
        nf = m.n_fluid
        v = self.member_views(solver, state)
        wp.launch(probe.pressure_probe, len(m.probes),
                  inputs=[solver.model.params, f.grid.id, state.x, f.p, f.vol, m.probes, self.member, self.probe_out])
        self._measure(solver, state, v, force_row)
        wp.launch(record.record_row, 1, inputs=[v["t"], v["dt"], v["step"], v["bound"], v["kin"], v["sums"],
                                                v["maxs"], v["work"], self.probe_out, self.wall_out, self.eta_out,
                                                self.series_every, force_row, self.ring, self.rows])
        wp.launch(record.snapshot_store, nf,
                  inputs=[v["t"], self.snap_next, self.snap_count, m.params.mu, v["pid"], v["x"], v["u"], v["p"],
                          v["rho"], v["mu_t"], v["vort"], v["fs"]] + [self.snap[k] for k in SNAPSHOT_FIELDS])
        wp.launch(record.snapshot_commit, 1,
                  inputs=[v["t"], v["step"], self.snap_next, self.snap_count,
                          wp.float64(max(self.snapshot_interval, 1e-300)), self.snap_t, self.snap_step])

    # ------------------------------------------------------------------ counters (checkpoints)
    def counters(self):
        """(rows read, snapshots read, next snapshot time as a host array): what a checkpoint keeps."""
        return self.rows_read, self.snaps_read, self.snap_next.numpy()

    def restore(self, rows, snaps, snap_next):
        """Continue from a checkpoint's counters: the device counts start where the rows read so far end."""
        self.rows_read = int(rows)
        self.rows.assign(np.array([self.rows_read], np.int32))
        self.snaps_read = int(snaps)
        self.snap_count.assign(np.array([self.snaps_read], np.int32))
        self.snap_next.assign(snap_next)

    def unread_last_row(self):
        """Take back the last row read (an extended complete run: its final row is the next step's first)."""
        self.rows_read -= 1
        self.rows.assign(np.array([self.rows_read], np.int32))

    # ------------------------------------------------------------------ host reads (output cadence only)
    def copy_to_host(self, state):
        """Queue copies of the series ring, its row counter, the snapshot counters and the clock into host mirrors
        (page-locked on a GPU, so the copies are asynchronous) behind the work launched so far; returns what
        ``wait_host`` waits on. The step loop launches the next steps and only then waits, so the device never
        idles while the host writes the output (warpsph.simulation)."""
        srcs = {name: getattr(self, name) for name in ("ring", "rows", "snap_count", "snap_t", "snap_step")}
        b = self.member
        srcs.update(t=state.t[b:b + 1], step=state.step[b:b + 1])
        cuda = wp.get_device(self.device).is_cuda
        if self._mirror is None:
            self._mirror = {k: wp.empty(a.shape, dtype=a.dtype, device="cpu", pinned=cuda) for k, a in srcs.items()}
        for k, a in srcs.items():
            wp.copy(self._mirror[k], a)
        if not cuda:
            return None
        if self._event is None:
            self._event = wp.Event(self.device)
        return wp.record_event(self._event)

    def wait_host(self, event):
        """Wait until the copies of ``copy_to_host`` have landed (the steps queued after them keep running)."""
        if event is not None:
            wp.synchronize_event(event)

    def host_clock(self):
        """(t, step) as of the last ``copy_to_host``."""
        return float(self._mirror["t"].numpy()[0]), int(self._mirror["step"].numpy()[0])

    def _src(self, name, host):
        return self._mirror[name] if host else getattr(self, name)

    def read_series(self, host=False):
        """New series rows since the last read, as a dict of float64 arrays keyed by ``self.columns``; ``host``: from
        the mirrors of the last ``copy_to_host`` instead of the device (which waits for all queued work)."""
        total = int(self._src("rows", host).numpy()[0])
        cap = self.ring.shape[0]
        new = total - self.rows_read
        if new > cap:
            raise RuntimeError(f"series ring buffer overflow: {new} rows > capacity {cap}; poll more often")
        if new <= 0:
            return None
        ring = self._src("ring", host).numpy()
        idx = np.arange(self.rows_read, total) % cap
        self.rows_read = total
        block = ring[idx]
        return {name: block[:, k].copy() for k, name in enumerate(self.columns)}

    def read_snapshots(self, host=False):
        """New snapshots since the last read; ``host``: their count, times and steps from the mirrors, the fields
        of each new slot copied when there is one (snapshots are rarer than polls, so that wait is rare)."""
        total = int(self._src("snap_count", host).numpy()[0])
        S = self.snap_t.shape[0]
        out = []
        if total - self.snaps_read > S:
            raise RuntimeError(f"snapshot slots overflowed ({total - self.snaps_read} > {S}); poll more often")
        if total > self.snaps_read:
            st = self._src("snap_t", host).numpy()
            ss = self._src("snap_step", host).numpy()
            for c in range(self.snaps_read, total):
                k = c % S
                out.append({"t": float(st[k]), "step": int(ss[k]),
                            **{f: a[k].numpy().copy() for f, a in self.snap.items()}})
        self.snaps_read = total
        return out
