"""The run driver: device selection, the step loop, output, health checks, checkpoints, progress.

The loop launches (or replays) `poll_every` steps without reading the device, then polls: new series rows and
snapshots are copied back, written and flushed; the health of the state is checked; a checkpoint is written on
its cadence or on SIGINT/SIGTERM. Pipelined (the default with graph capture): the copies of a batch's rows are
queued behind it, the next batch is launched, and only then does the host wait for the copies and write them,
so the device is never idle while the output is written; before a checkpoint or a stop the batch in flight is
collected too. The physics never depends on the polling cadence or the pipelining, so a resumed run is bit for
bit the uninterrupted one.

The run can be stepped: each ``advance`` sets the solver's run control t_end to its target (the last step is cut
to land on it, later steps of the batch are no-ops) and runs the same loop to it; callbacks are called at the
polls of the plain loop. Without a file (``out=None``) a ``MemoryWriter`` (warpsph/memory_output.py) takes the
rows and snapshots the run file would.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import sys
import time
import uuid

import numpy as np

from warpsph.budget import derive_series
from warpsph.io_hdf5 import OutputLock, OutputWriteError, RunFileError

__all__ = ["Simulation", "SimulationError", "RunStopped", "choose_device", "checkpoint_path"]


class SimulationError(RuntimeError):
    """A run stopped because its state became invalid (what, where, when in the message; `t` the time of the
    first invalid row)."""

    def __init__(self, message, t=float("inf")):
        super().__init__(message)
        self.t = float(t)


class RunStopped(RuntimeError):
    """A signal arrived before the first sample was written: nothing to keep, nothing to resume."""


def choose_device(request: str = "auto") -> str:
    import warp as wp

    wp.init()
    ncuda = wp.get_cuda_device_count()
    if request in (None, "auto"):
        return "cuda:0" if ncuda > 0 else "cpu"
    if request == "cuda":
        request = "cuda:0"
    if request.startswith("cuda"):
        k = int(request.split(":")[1])
        if k >= ncuda:
            raise ValueError(f"run.device = {request!r}: only {ncuda} CUDA device(s) available; use 'cpu' or 'auto'")
    return request


def memory_estimate(case) -> float:
    """A lower bound of the bytes a run allocates: the lattice laid over the whole tank (x and y, float64, at
    Δr; warpsph.model.lattice), the neighbour grid's cell ranges (8 B a cell, cells one support wide; the
    solver's are as wide or narrower) and about 1 kB per fluid or dummy particle."""
    dr, h, L, D = case.dr, case.h, case.tank.L, case.tank.D
    cells = (math.ceil(L / (2 * h)) + 6) * (math.ceil(D / (2 * h)) + 6)
    n = case.n_fluid_estimate + case.numerics.boundary_layers * (L + 2 * D) / dr
    return 16.0 * (L / dr + 1) * (D / dr + 1) + 8.0 * cells + 1000.0 * n


def device_memory(device) -> float:
    import warp as wp

    if device.startswith("cuda"):
        return float(wp.get_device(device).total_memory)
    return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def check_memory(case, device):
    """Refuse (ValueError, one line) a case whose estimate exceeds the device's memory, before allocating it."""
    need, have = memory_estimate(case), device_memory(device)
    if need > have:
        raise ValueError(f"the case needs at least {need / 2**30:.3g} GiB on {device} (dr = {case.dr:.3g} m: "
                         f"{case.n_fluid_estimate:.3g} fluid particles and a neighbour grid over the "
                         f"{case.tank.L:g} x {case.tank.D:g} m tank), more than its {have / 2**30:.3g} GiB; "
                         "use a smaller numerics.N or a larger fluid region")


def checkpoint_path(out_path) -> str:
    return os.fspath(out_path) + ".ckpt.npz"


def _atomic_savez(path, **arrays):
    tmp = path + ".tmp"
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:  # a full disk or a signal: the previous checkpoint stays, no partial one next to it
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def _arrays_sha256(arrays) -> str:
    """sha256 over the names, dtypes, shapes and bytes of a checkpoint's arrays (all but "sha256")."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        if k == "sha256":
            continue
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


class _Progress:
    """t/T, steps/s, ETA and the active Δt bound; tqdm when installed, a plain line otherwise."""

    def __init__(self, t_end, period, quiet):
        self.quiet = quiet
        self.t_end = t_end
        self.period = period
        self.t0 = time.time()
        self.last = 0.0
        self.bar = None
        if not quiet:
            try:
                from tqdm import tqdm

                unit = "T" if period else "s"
                total = t_end / period if period else t_end
                self.bar = tqdm(total=round(total, 6), unit=unit, file=sys.stderr, dynamic_ncols=True,
                                bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} {unit} [{elapsed}<{remaining}] {postfix}")
            except ImportError:
                self.bar = None

    def update(self, t, steps_done, bound, force=False):
        if self.quiet:
            return
        now = time.time()
        if not force and now - self.last < 0.5:
            return
        self.last = now
        rate = steps_done / max(now - self.t0, 1e-9)
        from warpsph.kernels.time_step import BOUND_NAMES as names

        bname = names[int(bound)] if 0 <= int(bound) < len(names) else "?"
        if self.bar is not None:
            x = t / self.period if self.period else t
            self.bar.n = round(min(x, self.bar.total), 6)
            self.bar.set_postfix_str(f"{rate:.1f} steps/s, dt bound {bname}", refresh=True)
        else:
            frac = t / self.t_end if self.t_end > 0 else 1.0
            eta = (now - self.t0) * (1 - frac) / max(frac, 1e-9)
            tt = f"t/T = {t / self.period:.4f}" if self.period else f"t = {t:.4f} s"
            print(f"\r{tt}  {rate:.1f} steps/s  ETA {eta:.0f} s  dt bound {bname}   ", end="", file=sys.stderr)

    def close(self):
        if self.bar is not None:
            self.bar.close()
        elif not self.quiet:
            print(file=sys.stderr)


class Simulation:
    """One run of a case, run whole or stepped: ``Simulation(case, out="run.h5").run()``, or
    ``sim = Simulation(case)`` (no file) and ``sim.advance(0.5)``, ``sim.advance(periods=2)``, ... with
    ``sim.add_callback(fn, every=100)`` called between steps (docs/python.md).

    out: the run file (with its checkpoint ``out + ".ckpt.npz"`` and its lock ``out + ".lock"``); None: nothing
    is written, the series and snapshots stay in memory (``series()``, ``snapshots()``), bounded by
    ``keep_rows`` / ``keep_frames`` (the latest rows and snapshots; None: all; warpsph/memory_output.py).
    capture: replay the step as a graph (default on CUDA; on the CPU eager launches are as fast for small N).
    pipeline: overlap the output of one batch of steps with the next batch (default: the environment variable
    WARPSPH_PIPELINE = on|off if set, else as capture; never while a callback is registered, since a callback
    reads the state of its poll). lock: an acquired OutputLock of `out` (else the first advance takes one).
    parts: (model, state, solver, recorder) built elsewhere: a member of a batch (warpsph/batch.py), whose
    output, health checks and checkpoints are those of this class; the batch steps it.
    """

    def __init__(self, case, out=None, device="auto", resume=False, quiet=False, capture=None,
                 poll_every=None, rerun=None, dt_fixed=0.0, max_steps=None, wall_limit=None, pipeline=None,
                 lock=None, keep_rows=None, keep_frames=None, parts=None):
        import warp as wp

        if out is None and resume:
            raise ValueError("resume=True needs the run file to continue: give out=...")
        wp.config.log_level = wp.LOG_WARNING
        self.case = case
        self.out = None if out is None else os.fspath(out)
        self.device = choose_device(device if device != "auto" else case.run.device)
        self.quiet = quiet
        self.max_steps = max_steps
        self.wall_limit = wall_limit
        self.rerun = rerun
        from warpsph.memory_output import MemoryWriter
        from warpsph.model import build_model
        from warpsph.recorder import Recorder
        from warpsph.solver import SolverDeltaLES
        from warpsph.state import State

        self._memory = None if out is not None else MemoryWriter(case.output.fields, keep_rows, keep_frames)
        self.period = case.motion.period
        self.t_end = case.run_end_time
        if parts is not None:  # a member of a batch (warpsph/batch.py): its model, views of the batch, its recorder
            self.model, self.state, self.solver, self.recorder = parts
        else:
            check_memory(case, self.device)
            with wp.ScopedDevice(self.device):
                self.model = build_model(case, self.device)
                self.state = State(self.model)
                self.solver = SolverDeltaLES(self.model, dt_fixed=dt_fixed, t_end=self.t_end)
                self.recorder = Recorder(self.model, series_every=case.output.series_every,
                                         snapshot_interval=case.snapshot_interval)
        if capture is None:
            capture = self.device.startswith("cuda")
        self.capture = capture
        if pipeline is None:  # WARPSPH_PIPELINE=on|off sets the default where no option reaches (studies, tools)
            env = os.environ.get("WARPSPH_PIPELINE", "").strip().lower()
            if env not in ("", "on", "off"):
                raise ValueError(f"WARPSPH_PIPELINE = {env!r}: must be 'on' or 'off' (or unset: as capture)")
            pipeline = capture if env == "" else env == "on"
        self.pipeline = bool(pipeline)
        # poll so that neither the ring buffer nor the snapshot slots can overflow between two polls
        # Δt never exceeds the acoustic bound, so a snapshot interval spans at least interval/Δt_c steps; pipelined,
        # a batch's snapshot slots are read after the next batch ran, so two batches must fit the 8 slots
        dt_c = case.numerics.cfl_c * self.model.params.h / case.properties.c0
        self.dt_max = max(dt_c, float(dt_fixed or 0.0))  # no step is longer (the pipelined loop's end test)
        per_batch = 2.0 if self.pipeline else 4.0
        by_snap = per_batch * case.snapshot_interval / dt_c if case.snapshot_interval > 0 else 1e9
        ck = case.output.checkpoint_every_steps or 200  # a checkpoint is written at a poll: poll at its cadence
        self.poll_every = self._poll_base = int(poll_every or max(1, min(200, ck, int(by_snap))))
        self.ref = None
        self.resume = resume
        self.lock = lock
        self._stop_signal = None
        self._callbacks = []
        self._cb_stop = None  # the reason a callback gave to stop
        self._phase = "new"  # new: nothing run yet; open: between two advances; done: complete, stopped or failed
        self.status, self.reason = None, ""
        self._target, self._limit = self.t_end, None
        self.launched = 0
        self._step_known = 0

    # ------------------------------------------------------------------ attrs of the output file
    def _attrs(self):
        import warp as wp

        import warpsph

        c = self.case
        m = self.model
        return dict(code="warpsph", run_id=uuid.uuid4().hex, version=warpsph.__version__,
                    warp_version=wp.__version__, device=self.device,
                    units="SI, per metre of span", scheme=c.numerics.scheme, wall=c.numerics.wall, N=c.numerics.N,
                    n_fluid=m.n_fluid, n_boundary=m.n_boundary, T=float(self.period or 0.0),
                    omega=float(c.motion.omega), A=float(c.motion.A), dE=float(c.dE), dP=float(c.dP or 0.0),
                    mass=float(m.total_mass), rho0=c.properties.rho0, c0=c.properties.c0, nu=c.properties.nu,
                    g=c.properties.g, L=c.tank.L, D=c.tank.D, H=c.fluid.fill_height, dr=c.dr, dx=m.dx, h=c.h,
                    C_delta=c.numerics.C_delta, C_S=c.numerics.C_S, seed=c.run.seed,
                    lattice_noise=c.run.lattice_noise, settle_time=c.run.settle_time, motion=c.motion.kind,
                    dP_note="dP = dE/T computed from the case inputs (the paper prints 42.48 W; 42.60 W/m from its inputs)")

    def _due(self, t, step, wall0, ck_steps, ck_secs):
        """What the loop must do after a poll, in this order: "end" (t_end reached), "signal", "max_steps", "wall"
        (wall-time limit), "callback" (a callback asked to stop), "pause" (the target of ``advance`` reached),
        "checkpoint" (its cadence), or None (go on)."""
        if t >= self.t_end * (1 - 1e-12):
            return "end"
        if self._stop_signal is not None:
            return "signal"
        if self.max_steps is not None and self.launched >= self.max_steps:
            return "max_steps"
        if self.wall_limit is not None and time.time() - wall0 > self.wall_limit:
            return "wall"
        if self._cb_stop is not None:
            return "callback"
        if t >= self._target * (1 - 1e-12) or (self._limit is not None and self.launched >= self._limit):
            return "pause"
        if (ck_steps and step - self.last_ckpt_step >= ck_steps) or \
                (ck_secs and time.time() - self.last_ckpt_wall >= ck_secs):
            return "checkpoint"
        return None

    def _steps_left(self):
        """Steps this advance may still launch (max_steps, advance(steps=...)); None: no limit."""
        left = [k - self.launched for k in (self.max_steps, self._limit) if k is not None]
        return min(left) if left else None

    def _batch(self):
        """Launch (or replay) up to `poll_every` steps; nothing is read back. It ends early at a signal, so that a
        stop waits for one step, not a batch, on any size, and at exactly `max_steps` steps. With callbacks
        (plain loop) a batch ends on a multiple of `poll_every` in step numbers, where the callbacks are due."""
        n = self.poll_every
        if self._callbacks:
            n -= self._step_known % n
        left = self._steps_left()
        if left is not None:
            n = min(n, left)
        k = 0
        first = self.launched == 0 and self.ref is None  # a fresh run's first step: the budget's reference sample
        while k < n and (self._stop_signal is None or (first and k == 0)):
            self.solver.step(self.state, recorder=self.recorder)
            k += 1
        self.launched += k
        self._step_known += k

    # ------------------------------------------------------------------ checkpoints
    def write_checkpoint(self, final=False):
        """The state and the run's identity (run id, step, row and frame counts, sha256 of the rows written), with
        a sha256 of all that: a resume refuses a corrupt checkpoint and one that does not match the file. A run
        without a file has no checkpoint."""
        if self.out is None:
            return
        s = self.state.to_numpy()
        rows, snaps, snap_next = self.recorder.counters()
        w = self.writer
        arrays = {f"state_{k}": v for k, v in s.items()}
        arrays.update(rows=np.int64(rows), snaps=np.int64(snaps), snap_next=snap_next,
                      n_series=np.int64(w.n_series), n_frames=np.int64(w.n_frames),
                      ref=np.array([self.ref[k] for k in ("E_K", "E_P", "E_C")]),
                      case_json=np.array(json.dumps(self.case.to_dict())), run_id=np.array(w.run_id),
                      step=np.int64(s["step"][0]), digests=np.array(json.dumps(w.hexdigests())),
                      wc=np.array([getattr(self, "wc_u", 0.0), getattr(self, "wc_p", 0.0)]),
                      final=np.int64(final))
        arrays["sha256"] = np.array(_arrays_sha256(arrays))
        try:
            _atomic_savez(checkpoint_path(self.out), **arrays)
        except OSError as e:
            raise OutputWriteError(f"writing the checkpoint {checkpoint_path(self.out)!r} failed ({e.strerror}); "
                                   f"the previous checkpoint is kept: free space and continue with  warpsph run "
                                   f"--resume {self.out}") from None
        self.last_ckpt_wall = time.time()
        self.last_ckpt_step = int(s["step"][0])

    def _read_checkpoint(self):
        """The checkpoint's arrays, checked against their sha256 and the case; one-line errors."""
        path = checkpoint_path(self.out)
        if not os.path.exists(path):
            raise RunFileError(f"--resume: no checkpoint {path!r} next to {self.out!r}")
        try:
            with np.load(path, allow_pickle=False) as z:
                ck = {k: z[k] for k in z.files}
        except Exception as e:  # noqa: BLE001 - a truncated, zeroed or foreign file fails in many ways
            raise RunFileError(f"--resume: the checkpoint {path!r} cannot be read (corrupt or truncated: "
                               f"{type(e).__name__}); not resumed") from None
        if "sha256" in ck and str(ck.pop("sha256")) != _arrays_sha256(ck):
            raise RunFileError(f"--resume: the checkpoint {path!r} is corrupt (sha256 mismatch); not resumed")
        try:
            saved = json.loads(str(ck["case_json"]))
            state = {k[6:]: ck[k] for k in ck if k.startswith("state_")}
            int(ck["rows"]), int(ck["n_series"]), int(ck["n_frames"]), ck["snap_next"], ck["ref"]
        except (KeyError, ValueError, TypeError) as e:
            raise RunFileError(f"--resume: the checkpoint {path!r} is incomplete ({e}); not resumed") from None
        self._check_case(saved)
        return ck, state

    def _check_case(self, saved):
        mine = json.loads(json.dumps(self.case.to_dict()))
        saved["run"].pop("periods", None), mine["run"].pop("periods", None)
        saved["run"].pop("t_end", None), mine["run"].pop("t_end", None)
        from warpsph.config import drop_added_defaults

        legacy = saved.get("numerics", {}).get("ale_terms")
        if isinstance(legacy, bool):  # ale_terms was once a switch: false = "none", true = "pair"
            saved["numerics"]["ale_terms"] = "pair" if legacy else "none"
        mine = drop_added_defaults(mine, saved)  # keys added to the format after the checkpoint, at their defaults
        if saved != mine:
            raise ValueError("--resume: the case differs from the checkpoint's (only run.periods / run.t_end may "
                             "change on resume)")

    def _load_checkpoint(self):
        """Load the checkpoint into the state; returns what RunWriter needs to check and reopen the file."""
        import warp as wp

        ck, state = self._read_checkpoint()
        try:
            self.state.load_numpy(state)
        except Exception as e:  # noqa: BLE001 - arrays of another model
            raise RunFileError(f"--resume: the checkpoint's state does not fit the case ({e})") from None
        self.recorder.restore(ck["rows"], ck["snaps"], ck["snap_next"])
        self.ref = dict(zip(("E_K", "E_P", "E_C"), (float(v) for v in ck["ref"])))
        if "wc" in ck:  # the eq. (4) maxima of the part before the checkpoint
            self.wc_u, self.wc_p = (float(v) for v in ck["wc"])
        wp.synchronize_device(self.device)
        return dict(n_series=int(ck["n_series"]), n_frames=int(ck["n_frames"]),
                    run_id=str(ck["run_id"]) if "run_id" in ck else None,
                    step=int(ck["step"]) if "step" in ck else None,
                    digests=json.loads(str(ck["digests"])) if "digests" in ck else None,
                    final=bool(ck["final"]) if "final" in ck else False)

    # ------------------------------------------------------------------ polling
    def _poll(self, host=False):
        """Write the rows and snapshots recorded since the last poll; ``host``: from the recorder's host mirrors
        of the last ``copy_to_host`` (pipelined loop), else read from the device (waits for all queued work)."""
        rec = self.recorder
        rows = rec.read_series(host=host)
        if rows is not None:
            if self.ref is None:
                self.ref = {k: float(rows[k][0]) for k in ("E_K", "E_P", "E_C")}
            ser = derive_series(rows, self.case.properties.g, self.ref)
            self.writer.append_series(ser)
            self.last_row = {k: float(v[-1]) for k, v in ser.items()}
        failure = None
        try:
            if rows is not None:
                self._check_health(rows)
        except SimulationError as e:  # the frames before the failure are samples of a valid state: write them first
            failure = e
        for snap in rec.read_snapshots(host=host):
            if failure is not None and snap["t"] >= failure.t:
                continue
            self.writer.append_frame(snap)
            if self.rerun is not None:
                self.rerun.log_frame(snap, self.last_row)
        if rows is not None and self.rerun is not None:
            self.rerun.log_series(ser)
        self.writer.flush()
        if failure is not None:
            raise failure
        return rows

    def _check_health(self, rows):
        bad = rows["bad"]
        c = self.case
        if np.any(bad > 0) or not np.all(np.isfinite(rows["E_K"])):
            k = int(np.argmax(bad > 0)) if np.any(bad > 0) else int(np.argmax(~np.isfinite(rows["E_K"])))
            t = rows["t"][k]
            pid = self.state.pid.numpy()  # report particle indices of the model, whatever the slot order
            x = self.state.in_model_order(self.state.x.numpy(), self.model.n_fluid, pid)
            u = self.state.in_model_order(self.state.u.numpy(), self.model.n_fluid, pid)
            nan = ~np.all(np.isfinite(x), axis=1) | ~np.all(np.isfinite(u), axis=1)
            tol = self.model.params.wall_tol  # the first dummy layer, Δr/2 beyond the wall
            out = (x[:, 0] < -tol) | (x[:, 0] > c.tank.L + tol) | (x[:, 1] < -tol) | (x[:, 1] > c.tank.D + tol)
            tT = f" (t/T = {t / self.period:.4f})" if self.period else ""
            if bad[k] == 1 or nan.any() or not np.isfinite(rows["E_K"][k]):
                idx = np.flatnonzero(nan)
                where = f"particle {idx[0]}" if idx.size else "the right-hand side"
                raise SimulationError(f"NaN/Inf in the solution at t = {t:.6g} s{tT}, step {int(rows['step'][k])}:"
                                      f" {where} ({idx.size} particles non-finite)", t)
            idx = np.flatnonzero(out)
            # the device flags the step where a particle is out; by the poll it may be back inside
            where = (f"particle {idx[0]} at (x, y) = ({x[idx[0], 0]:.6g}, {x[idx[0], 1]:.6g}) m ({idx.size} outside "
                     "at the poll)" if idx.size else
                     "a particle flagged by the device at that step, back inside by the poll")
            raise SimulationError(f"particle outside the tank [0, {c.tank.L}] x [0, {c.tank.D}] m (+ {self.case.numerics.wall_tolerance:g} Δr) at t = {t:.6g} s"
                                  f"{tT}, step {int(rows['step'][k])}: {where}", t)
        from warpsph.kernels.time_step import BOUND_NAMES

        dtc = c.numerics.cfl_c * self.model.params.h / c.properties.c0
        # the last step is cut to land on t_end (or an advance's target) and may be as short as round-off: it has
        # not collapsed
        live = (rows["dt"] > 0) & (rows["t"] + rows["dt"] < self._target * (1 - 1e-12))
        dts = rows["dt"][live]
        if dts.size and dts.min() < 1e-3 * dtc:
            k = int(np.argmin(np.where(live, rows["dt"], np.inf)))
            raise SimulationError(f"time step collapsed to {dts.min():.3g} s (< 1e-3 x acoustic bound {dtc:.3g} s) at"
                                  f" t = {rows['t'][k]:.6g} s, step {int(rows['step'][k])}, bound "
                                  f"{BOUND_NAMES[int(rows['dt_bound'][k])]}", rows["t"][k])
        # weak compressibility (4): report, do not stop
        umax = float(rows["u_max"].max())
        pmax = float(max(rows["p_max"].max(), rows["neg_p_max"].max()))
        self.wc_u = max(getattr(self, "wc_u", 0.0), umax)
        self.wc_p = max(getattr(self, "wc_p", 0.0), pmax)

    # ------------------------------------------------------------------ the loop
    def _handle_signal(self, signum, frame):
        self._stop_signal = signum

    def run(self):
        """Run (or resume, or continue after ``advance``) to t_end under the output's lock (OutputLock; the CLI
        takes it before building the model and passes it as ``lock``); returns the summary dict."""
        return self.advance(self.t_end)

    def advance(self, t=None, *, periods=None, steps=None):
        """Run on to the time `t` (s), or to ``periods`` forcing periods from the start, or for ``steps`` more
        steps; returns the summary dict of this call (``status``: "paused" where the run can go on, else
        "complete" at t_end, "interrupted" or "failed", as ``run``). Calls can be repeated.

        The last step of each call is cut to land exactly on `t` (the solver's RunControl t_end, as at the end of
        a run), so a run split at a time that is not on its own step sequence takes one short step there and
        differs from the uninterrupted run after it: the physics is the same, the Δt sequence is not. Split at a
        time the run reaches anyway (a fixed Δt and t a multiple of it, or ``steps=``), advance(t1); advance(t2)
        is the run to t2 bit for bit. Reaching the case's t_end completes the run: the final sample is recorded
        and the file (if any) closed as complete."""
        if self._phase == "done":
            raise RuntimeError(f"the run is {self.status} ({self.reason or 'at t_end'}); nothing more to advance")
        self._check_target(t, periods, steps)
        wall0 = time.time()
        old = {s: signal.signal(s, self._handle_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        for s in old:  # restart interrupted system calls: HDF5 does not retry a write that fails with EINTR
            signal.siginterrupt(s, False)
        try:
            if self._phase == "new" and not self._open():
                t_now = float(self.state.t.numpy()[0])
                return self._summary("complete", f"already complete at t = {t_now:.6g} s (t_end = "
                                     f"{self.t_end:.6g} s); nothing to run (extend with --t-end or --periods)",
                                     0, wall0)
            return self._advance(t, periods, steps, wall0)
        finally:
            for s, h in old.items():
                signal.signal(s, h)

    def _check_target(self, t, periods, steps):
        """One-line ValueErrors for an advance that cannot be done (checked again against the clock once open)."""
        given = [k for k, v in (("t", t), ("periods", periods), ("steps", steps)) if v is not None]
        if len(given) != 1:
            raise ValueError(f"advance takes one of t (s), periods or steps; got {', '.join(given) or 'none'}")
        if periods is not None and not self.period:
            raise ValueError(f"advance(periods={periods!r}): motion.kind = {self.case.motion.kind!r} has no period;"
                             " give t in seconds")
        if steps is not None and (isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1):
            raise ValueError(f"advance(steps={steps!r}): must be a positive whole number of steps")
        target = t if t is not None else periods * self.period if periods is not None else None
        if target is not None:
            if not isinstance(target, (int, float, np.floating, np.integer)) or not math.isfinite(target):
                raise ValueError(f"advance to t = {target!r}: must be a finite time in s")
            if target > self.t_end * (1 + 1e-12):
                raise ValueError(f"advance to t = {target:.6g} s: beyond the run's end t_end = {self.t_end:.6g} s "
                                 "(set run.t_end or run.periods in the case)")

    def _advance(self, t, periods, steps, wall0):
        target = self.t_end if steps is not None else float(t if t is not None else periods * self.period)
        t_now = float(self.state.t.numpy()[0])
        if target < t_now * (1 - 1e-12):
            raise ValueError(f"advance to t = {target:.6g} s: before the current time t = {t_now:.6g} s")
        self._target = min(target, self.t_end)
        self._limit = None if steps is None else self.launched + int(steps)
        step0 = int(self.state.step.numpy()[0])
        status, reason = "failed", "unknown"
        prog = _Progress(self._target, self.period, self.quiet)
        try:
            status, reason = self._loop(prog, wall0)
        except SimulationError as e:
            status, reason = "failed", str(e)
            raise
        except OutputWriteError:
            status = None  # the file is detached: nothing more is written into it
            raise
        except BaseException as e:  # noqa: BLE001 - record why, keep what is written, re-raise
            status, reason = "failed", f"{type(e).__name__}: {e}"
            raise
        finally:
            prog.close()
            if status != "paused":
                self._finish(status, reason)
        self.status, self.reason = status, reason
        return self._summary(status, reason, int(self.state.step.numpy()[0]) - step0, wall0)

    def _open(self):
        """Take the output's lock, settle or resume, open the output (file or memory); False where a resumed run
        has nothing left to do."""
        self._own_lock = None
        if self.out is not None and self.lock is None:
            self._own_lock = OutputLock(self.out).acquire()
        try:
            started = self._start()
        except BaseException:
            self._release()
            self._phase, self.status = "done", "failed"
            raise
        if not started:
            self._release()
            self._phase, self.status, self.reason = "done", "complete", "already complete"
            return False
        self._phase = "open"
        self.last_row = {}
        self.last_ckpt_wall = time.time()
        self._step_known = self.last_ckpt_step = int(self.state.step.numpy()[0])
        t0 = float(self.state.t.numpy()[0])
        for cb in self._callbacks:
            cb.start(self._step_known, t0)
        return True

    def _release(self):
        if getattr(self, "_own_lock", None) is not None:
            self._own_lock.release()
            self._own_lock = None

    def _finish(self, status, reason):
        """The end of the run (complete, stopped, failed): close the output with its status, release the lock."""
        self._phase = "done"
        self.status, self.reason = status or "failed", reason  # None: the file was detached by a failed write
        try:
            if getattr(self, "writer", None) is not None:
                self._close(status, reason)
        finally:
            self._release()

    def close(self):
        """End a run that an ``advance`` left before t_end: a checkpoint, the file closed as "interrupted" (the
        CLI's ``--resume`` continues it), the lock released. Nothing to do for a run that ended."""
        if self._phase != "open":
            return
        t = float(self.state.t.numpy()[0])
        self.write_checkpoint()
        how = f"; resume with --resume {self.out}" if self.out is not None else ""
        self._finish("interrupted", f"stopped at t = {t:.6g} s before t_end = {self.t_end:.6g} s{how}")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ in-memory view (steppable use)
    @property
    def t(self):
        """The state's time (s)."""
        return float(self.state.t.numpy()[0])

    @property
    def step(self):
        """The state's step number."""
        return int(self.state.step.numpy()[0])

    def series(self, name=None):
        """The series written so far by their documented names (warpsph.budget.SERIES_META: those of
        ``open_run(out).series``), {name: float64 array}, or one of them by `name`."""
        from warpsph.budget import SERIES_META

        if name is not None and name not in SERIES_META:
            raise ValueError(f"unknown series {name!r}: the documented ones are warpsph.budget.SERIES_META")
        w = getattr(self, "writer", None)
        if w is None:
            data = {k: np.zeros(0) for k in SERIES_META}
        elif self.out is None:
            data = w.series()
        elif w.f is not None:
            data = {k: w.ds[f"series/{k}"][()] for k in SERIES_META}
        else:
            from warpsph.runfile import open_run

            with open_run(self.out) as f:
                data = {k: f[f"series/{k}"][()] for k in SERIES_META}
        return data if name is None else data[name]

    def fields(self, *names):
        """The state's fluid fields now, host copies in model order: {"x", "u", "rho", "mass"} or those named."""
        return _step_view(self, self.t, self.step).fields(*names)

    def snapshots(self):
        """The snapshots written so far, each {"t", "step", <field>: array in model order} (the case's
        output.fields); a run without a file keeps the latest ``keep_frames`` of them."""
        w = getattr(self, "writer", None)
        if w is None:
            return []
        if self.out is None:
            return w.frames()
        if w.f is not None:
            names = ["t", "step"] + w.fields
            return [{k: w.ds[f"frames/{k}"][i] for k in names} for i in range(w.n_frames)]
        from warpsph.runfile import open_run

        with open_run(self.out) as f:
            return [f.frame(i) for i in range(f.n_frames)]

    def add_callback(self, fn, every=None, every_t=None):
        """Call ``fn(view)`` every `every` steps or every `every_t` simulated seconds (warpsph.memory_output
        StepView: t, step, the latest series row, the state's fields on demand). Calls happen at polls, between
        two batches of steps: the poll cadence becomes the largest divisor of the callbacks' `every` not above
        its own, so a step callback is called at every multiple of `every` in step numbers; a time callback at
        the first poll at or after each multiple of `every_t`. ``fn`` returning False, or raising StopIteration
        (its message the reason), stops the run: status "interrupted", the file and checkpoint kept valid."""
        cb = _Callback(fn, every, every_t, self.dt_max)
        self._callbacks.append(cb)
        self.poll_every = _poll_cadence(self._poll_base, self._callbacks)
        if self._phase == "open":
            cb.start(self._step_known, self.t)
        return cb

    def _call_back(self, t, step):
        view = None
        for cb in self._callbacks:
            if not cb.due(step, t):
                continue
            view = view or _step_view(self, t, step)
            try:
                go = cb.fn(view)
            except StopIteration as e:
                go, why = False, str(e)
            else:
                why = ""
            if go is False:
                self._cb_stop = (f"stopped by the callback {cb.name} at t = {t:.6g} s, step {step}"
                                 + (f": {why}" if why else ""))
                return

    def _summary(self, status, reason, steps, wall0):
        from warpsph.kernels.time_step import BOUND_NAMES, N_BOUND_COUNTED

        counts = self.state.bound_counts.numpy()
        tot = max(1, int(counts[:N_BOUND_COUNTED].sum()))
        return {"status": status, "reason": reason, "out": self.out, "steps": steps,
                "wall_s": time.time() - wall0,
                "dt_bound_fraction": {n: float(counts[k]) / tot for k, n in enumerate(BOUND_NAMES[:N_BOUND_COUNTED])},
                "wc_u_max": float(getattr(self, "wc_u", 0.0)), "wc_p_max": float(getattr(self, "wc_p", 0.0))}

    def _start(self):
        """Load the checkpoint (resume) or settle the lattice; then open the file. Returns False where a resumed
        run has nothing left to do (it reached t_end already)."""
        c = self.case
        # SIGTERM's default while a resume reads the file: HDF5 may spend long in C on a corrupt one, where a
        # Python handler cannot run; nothing is written before the writer opens the file
        term = signal.signal(signal.SIGTERM, signal.SIG_DFL) if self.resume else None
        resume = self._load_checkpoint() if self.resume else None
        if resume is not None and float(self.state.t.numpy()[0]) >= self.t_end * (1 - 1e-12):
            return False
        if resume is not None and resume["final"]:  # extended: the final row at the old t_end is the next step's
            resume["keep_series"] = resume["n_series"] - 1
            self.recorder.unread_last_row()
        if not self.resume:
            if self.out is not None and os.path.exists(checkpoint_path(self.out)):
                os.remove(checkpoint_path(self.out))
            from warpsph.settle import settle  # a resumed run continues from its settled checkpoint

            settle(self.model, self.state, log=None if self.quiet else (lambda s: print(s, file=sys.stderr)))
        if self._stop_signal is not None:
            where = f" to {self.out!r}" if self.out is not None else ""
            raise RunStopped(f"stopped by {signal.Signals(self._stop_signal).name} before the first sample; "
                             f"nothing was written{where}")
        from warpsph.io_hdf5 import RunWriter

        if self.out is None:
            self.writer = self._memory
            self.writer.set_attrs(**self._attrs())
        else:
            self.writer = RunWriter(self.out, self.model, c.to_dict(), c.output.fields, self._attrs(), resume)
        if term is not None:
            signal.signal(signal.SIGTERM, term)
        if self.rerun is not None:
            self.rerun.start(self.model, c)
        return True

    def _close(self, status, reason):
        c = self.case
        try:
            if status is not None and self.writer.f is not None:
                self.writer.set_attrs(dt_bound_counts=self.state.bound_counts.numpy().astype(np.int64),
                                      wc_u_max=float(getattr(self, "wc_u", 0.0)),
                                      wc_p_max=float(getattr(self, "wc_p", 0.0)),
                                      wc_u_limit=c.properties.c0 / 10.0,
                                      wc_p_limit=c.properties.rho0 * c.properties.c0**2 / 100.0)
        finally:
            self.writer.close(status, reason)
            if self.rerun is not None:
                self.rerun.close()

    def _loop(self, prog, wall0):
        """The step loop (plain, or pipelined where no callback is registered) to the advance's target; returns
        (status, reason)."""
        import warp as wp

        c = self.case
        ck_steps = c.output.checkpoint_every_steps
        ck_secs = c.output.checkpoint_every_seconds
        pipelined = self.pipeline and not self._callbacks
        target = self._target
        with wp.ScopedDevice(self.device):
            self.solver.rc.t_end = wp.float64(target)  # Δt is clipped to land on the target; steps past it no-ops
            self.state.host_step = None  # the no-op steps past an earlier target: count steps by the device's clock
            if self.capture:  # the run control is part of the graph: captured for this target
                self.solver.capture(self.state, self.recorder)
            rec, batch = self.recorder, self._batch
            t_known = float(self.state.t.numpy()[0])  # the start time, read before anything is queued
            self._step_known = int(self.state.step.numpy()[0])
            batch()
            pending = rec.copy_to_host(self.state)
            while True:
                # pipelined: the next batch runs while this one's output is written — not past max_steps, and
                # not where this batch and the next could reach the target, so that the steps after it (no-ops)
                # are those of the plain loop and the final row is its own
                left = self._steps_left()
                ahead = (pipelined and (left is None or left > 0)
                         and t_known + 2 * self.poll_every * self.dt_max < target * (1 - 1e-12))
                if ahead:
                    batch()
                rec.wait_host(pending)
                self._poll(host=True)
                t, step = rec.host_clock()
                t_known = t
                due = self._due(t, step, wall0, ck_steps, ck_secs)
                if due and ahead:  # collect the batch in flight, so that the state is the one written
                    rec.wait_host(rec.copy_to_host(self.state))
                    self._poll(host=True)
                    t, step = rec.host_clock()
                    ahead = False
                    due = self._due(t, step, wall0, ck_steps, ck_secs)
                if not ahead:
                    self._step_known = step
                    if self._callbacks:  # the state is the polled one (plain loop): the callbacks may look at it
                        self._call_back(t, step)
                        due = self._due(t, step, wall0, ck_steps, ck_secs)
                prog.update(t, self.launched, self.last_row.get("dt_bound", 0))
                if due == "end":
                    break
                if due:
                    self.write_checkpoint()  # on its cadence, before a stop, or where an advance pauses
                stop = self._stop_reason(due)
                if stop is not None:
                    return stop
                if not ahead:
                    batch()
                pending = rec.copy_to_host(self.state)
            # final sample at t_end (the last row recorded was at the start of the last step)
            self.solver.evaluate(self.state, self.recorder)
            self._poll()
            self.write_checkpoint(final=True)
        return "complete", ""

    def _stop_reason(self, due):
        """(status, reason) of a poll that ends the loop short of t_end, or None."""
        if due in ("signal", "max_steps", "wall"):
            return "interrupted", stop_message(due, self._stop_signal, self.launched, self.wall_limit)
        if due == "callback":
            return "interrupted", self._cb_stop
        if due == "pause":
            return "paused", f"at t = {float(self.state.t.numpy()[0]):.6g} s"
        return None


def stop_message(due, signum=None, launched=0, wall_limit=None):
    """The reason a run (or a batch of members, warpsph/batch.py) gives for stopping short of t_end at a signal,
    at max_steps or at its wall-time limit."""
    if due == "signal":
        return f"signal {signal.Signals(signum).name}; resume with --resume"
    if due == "max_steps":
        return f"stopped after {launched} steps (max_steps)"
    return f"wall-time limit {wall_limit} s reached"


class _Callback:
    """A registered callback and when it is next due (in step numbers or simulated seconds)."""

    def __init__(self, fn, every, every_t, dt_max):
        if not callable(fn):
            raise ValueError(f"add_callback: {fn!r} is not callable")
        if (every is None) == (every_t is None):
            raise ValueError("add_callback takes one of every (steps) or every_t (s)")
        if every is not None and (isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1):
            raise ValueError(f"add_callback(every={every!r}): must be a positive whole number of steps")
        if every_t is not None and not (isinstance(every_t, (int, float)) and math.isfinite(every_t) and every_t > 0):
            raise ValueError(f"add_callback(every_t={every_t!r}): must be a positive time in s")
        self.fn, self.name = fn, getattr(fn, "__name__", repr(fn))
        self.every = None if every is None else int(every)
        self.every_t = None if every_t is None else float(every_t)
        # a time callback polls at most every_t / Δt_max steps apart, so that no multiple of every_t is skipped
        self.poll_steps = self.every if self.every is not None else max(1, int(self.every_t / dt_max))
        self.next = None

    def start(self, step, t):
        """Due next at the first multiple of `every` after `step` (or of `every_t` after `t`)."""
        if self.every is not None:
            self.next = (step // self.every + 1) * self.every
        else:
            self.next = (math.floor(t / self.every_t * (1 + 1e-12)) + 1) * self.every_t

    def due(self, step, t):
        if self.every is not None:
            if step < self.next:
                return False
            self.start(step, t)
            return True
        if t < self.next * (1 - 1e-12):
            return False
        self.start(step, t)
        return True


def _poll_cadence(base, callbacks):
    """The largest divisor of the step callbacks' gcd not above `base` (polls land on all their multiples), and
    no more steps than a time callback's every_t spans."""
    g = 0
    for cb in callbacks:
        if cb.every is not None:
            g = math.gcd(g, cb.every)
    pe = base
    if g:
        pe = next(d for d in range(min(g, base), 0, -1) if g % d == 0)
    for cb in callbacks:
        if cb.every is None:
            pe = min(pe, cb.poll_steps)
    return pe


def _step_view(sim, t, step):
    from warpsph.memory_output import StepView

    return StepView(sim, t, step, getattr(sim, "last_row", {}))
