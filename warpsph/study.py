"""Ensemble and convergence studies: many runs of one case (paper Sec. VII.F–G, Table I, Figs. 16–19).

A study is a directory holding one HDF5 run file per member (``member_000.h5``, ...), written by the ordinary run
loop (`warpsph.simulation.Simulation`), and a manifest ``study.json`` (definition, command, members, seeds,
statuses). Member j of a study runs the case with ``run.seed = base seed + j`` and
``run.lattice_noise = noise``; the base seed is the case's ``run.seed`` (``--set run.seed=K``).

Re-running the same study skips the members whose file is complete (root attribute ``status == "complete"`` and
the end time reached) and resumes the unfinished ones from their checkpoint (``RUN.h5.ckpt.npz``). Members run
one after another on the local device (``engine="local"``) or as Dask distributed tasks (``engine="dask"``:
a local cluster of one worker process per GPU — or ``workers`` CPU processes — or an existing cluster given by
its scheduler address). Aggregation happens on the client once every member has returned: per-member
regression rate P̄/ΔP and 1 − R², the ensemble-average E_diss curve on a common time grid (eq. 47) and its rate,
mean and standard deviation of the rates, the detrended curves E − P̄t (Fig. 17) and, for a convergence study,
the rate against N with error bars (Figs. 18–19). Written as ``study_results.json``, ``study_results.md`` and
``study_curves.npz``. Layout and schema: docs/study.md.

Only numpy and h5py are needed at import; Warp is imported by the members, Dask only by the dask engine.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import math
import os
import shlex
import socket
import sys
import threading
import time
import traceback
import uuid

import numpy as np

from warpsph.report import jsonable
from warpsph.config import drop_added_defaults

__all__ = [
    "StudyError", "ENGINES", "KINDS", "MANIFEST", "RESULTS_JSON", "RESULTS_MD", "CURVES", "DASK_HINT",
    "validate_request", "plan_study", "run_study", "run_member", "run_batch", "member_file_state", "count_cuda_devices",
    "member_stats", "group_stats", "aggregate_series", "aggregate", "write_results", "format_markdown",
    "load_manifest", "PAPER_TABLE1",
]

ENGINES = ("local", "dask")
KINDS = ("ensemble", "convergence")
MANIFEST = "study.json"
RESULTS_JSON = "study_results.json"
RESULTS_MD = "study_results.md"
CURVES = "study_curves.npz"
LOCK = ".study.lock"
MANIFEST_SCHEMA = "warpsph-study/1"
RESULTS_SCHEMA = "warpsph-study-results/1"
NOISE_MAX = 0.5  # --noise must lie in [0, NOISE_MAX); the case key run.lattice_noise itself allows <= 0.2
DEFAULT_GRID_POINTS = 20000
DASK_HINT = 'pip install "warpsph-slosh[study]"'

#: Table I of the paper (N = 100, 10 realisations, 1 % lattice noise, 140 T): −P̄/ΔP and (1 − R²)·10⁵.
PAPER_TABLE1 = {
    "minus_rate_over_dP": [2.90, 2.78, 2.79, 2.82, 2.74, 2.78, 2.74, 2.78, 2.75, 2.73],
    "one_minus_r2_e5": [8.8, 6.2, 12.4, 9.5, 6.8, 11.1, 34.5, 21.2, 37.3, 34.5],
    "series_average_minus_rate_over_dP": 2.78,
    "series_average_one_minus_r2_e5": 1.9,
    "N": 100, "periods": 140, "noise": 0.01,
}
PAPER_TABLE1["mean"] = float(np.mean(PAPER_TABLE1["minus_rate_over_dP"]))
PAPER_TABLE1["std"] = float(np.std(PAPER_TABLE1["minus_rate_over_dP"], ddof=1))

# keys of the case that the study sets itself (given on the command line, not through --set)
_RESERVED = {"numerics.N": "--N", "run.lattice_noise": "--noise"}


class StudyError(ValueError):
    """Bad study input or an inconsistent study directory (the CLI reports it with exit code 2)."""


def _now():
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


# one JSON sanitiser for the whole package (NaN/Inf → null, numpy scalars → Python)
_jsonable = jsonable


def _atomic_write(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _case_hash(case_dict) -> str:
    return hashlib.sha256(json.dumps(case_dict, sort_keys=True).encode()).hexdigest()


# ====================================================================================================== input
def validate_request(kind="ensemble", N=(100,), realisations=1, noise=0.0, engine="local", workers=None,
                     scheduler=None, max_steps=None, wall_limit=None, grid_points=None, batch=1):
    """Check the study arguments; raise StudyError naming the value and what is allowed."""
    if isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1:
        raise StudyError(f"--batch {batch}: must be an integer >= 1 (members stepped together)")
    if batch > 1 and engine != "local":
        raise StudyError(f"--batch {batch}: only with the local engine (a Dask task runs one member)")
    if kind not in KINDS:
        raise StudyError(f"study kind {kind!r}: unknown; allowed: {', '.join(KINDS)}")
    Ns = list(N) if isinstance(N, (list, tuple)) else [N]
    if not Ns:
        raise StudyError("--N: give at least one resolution (a positive integer)")
    for n in Ns:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
            raise StudyError(f"--N {n}: must be a positive integer (the case also needs 4 <= numerics.N <= 3200)")
    if kind == "ensemble" and len(Ns) != 1:
        raise StudyError(f"--N {' '.join(map(str, Ns))}: an ensemble study has one resolution; "
                         f"use 'warpsph study convergence' for several")
    dup = sorted({n for n in Ns if Ns.count(n) > 1})
    if dup:
        raise StudyError(f"--N: N = {dup[0]} given more than once; allowed: distinct positive integers")
    if isinstance(realisations, bool) or not isinstance(realisations, (int, np.integer)) or realisations < 1:
        raise StudyError(f"--realisations {realisations}: must be an integer >= 1")
    try:
        nz = float(noise)
    except (TypeError, ValueError):
        raise StudyError(f"--noise {noise!r}: must be a number in [0, {NOISE_MAX})") from None
    if not (0.0 <= nz < NOISE_MAX):
        raise StudyError(f"--noise {noise}: must be in [0, {NOISE_MAX}) (a fraction of the particle spacing dr; "
                         f"the paper uses 0.01)")
    if engine not in ENGINES:
        raise StudyError(f"--engine {engine!r}: unknown engine; allowed: {', '.join(ENGINES)}")
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise StudyError(f"--workers {workers}: must be an integer >= 1")
        if engine != "dask":
            raise StudyError(f"--workers {workers}: only with --engine dask (the local engine runs members one "
                             f"after another)")
    if scheduler is not None:
        if engine != "dask":
            raise StudyError(f"--scheduler {scheduler!r}: only with --engine dask")
        if "://" not in str(scheduler) and ":" not in str(scheduler):
            raise StudyError(f"--scheduler {scheduler!r}: expected a scheduler address such as tcp://HOST:8786")
    if max_steps is not None and (isinstance(max_steps, bool) or max_steps < 1):
        raise StudyError(f"--max-steps {max_steps}: must be an integer >= 1")
    if wall_limit is not None and not (float(wall_limit) > 0):
        raise StudyError(f"--wall-limit {wall_limit}: must be > 0 seconds")
    if grid_points is not None and (isinstance(grid_points, bool) or grid_points < 3):
        raise StudyError(f"--grid-points {grid_points}: must be an integer >= 3")
    return Ns


# ====================================================================================================== plan
def plan_study(kind, case_path, N, realisations=1, noise=0.01, periods=None, t_end=None, overrides=None,
               out=None, command=None):
    """Build the study manifest (nothing is written): members, seeds and the validated case of each.

    periods / t_end: one value for every member, or (convergence) one per resolution, as in the paper's
    140 T, 70 T, 20 T at N = 200, 400, 800; neither: the case's run length.
    Returns ``(manifest, cases)`` where ``cases[j]`` is the ``Case.to_dict()`` of member j. Every member's case is
    validated here, so a bad value stops the study before anything is written.
    """
    from warpsph.config import load_case

    Ns = validate_request(kind, N, realisations, noise)
    ov = dict(overrides or {})
    for key, opt in _RESERVED.items():
        if key in ov:
            raise StudyError(f"--set {key}=...: set by the study; give it with {opt}")
    if periods is not None and t_end is not None:
        raise StudyError("--periods and --t-end are alternatives: give one")
    length = {}  # N -> the overrides of its run length

    def per_N(values, opt, key, other):
        vals = list(values) if isinstance(values, (list, tuple)) else [values]
        if len(vals) not in (1, len(Ns)):
            raise StudyError(f"{opt} {' '.join(map(str, vals))}: give one value or one per resolution "
                             f"({len(Ns)} for --N {' '.join(map(str, Ns))})")
        for n, v in zip(Ns, vals * len(Ns) if len(vals) == 1 else vals):
            length[n] = {key: v, other: None}

    if periods is not None:
        per_N(periods, "--periods", "run.periods", "run.t_end")
    if t_end is not None:
        per_N(t_end, "--t-end", "run.t_end", "run.periods")
    ov.update(length.get(Ns[0], {}))
    ov["numerics.N"] = Ns[0]
    ov["run.lattice_noise"] = float(noise)
    base = load_case(case_path, overrides=ov)
    device_request = base.run.device
    base_seed = int(base.run.seed)
    members, cases = [], []
    n_total = len(Ns) * realisations
    width = max(3, len(str(n_total - 1)))
    for iN, n in enumerate(Ns):
        for r in range(realisations):
            j = iN * realisations + r
            c = base.with_overrides({"numerics.N": n, "run.seed": base_seed + j, "run.device": "auto",
                                     **length.get(n, {})})
            cd = c.to_dict()
            cases.append(cd)
            members.append({
                "index": j, "name": f"member_{j:0{width}d}", "file": f"member_{j:0{width}d}.h5",
                "N": n, "realisation": r, "seed": base_seed + j, "lattice_noise": float(noise),
                "t_end": float(c.run_end_time), "case_sha256": _case_hash(cd),
                "status": "pending", "error": None, "runs": 0, "resumed": False,
            })
    T = base.motion.period
    t_ends = [next(m["t_end"] for m in members if m["N"] == n) for n in Ns]
    manifest = {
        "schema": MANIFEST_SCHEMA,
        "kind": kind,
        "command": command,
        "created": _now(),
        "updated": _now(),
        "case": {"source": os.path.abspath(case_path) if os.path.exists(case_path) else case_path,
                 "name": base.name, "overrides": {k: v for k, v in (overrides or {}).items()},
                 "dict": cases[0]},
        "definition": {"kind": kind, "N": Ns, "realisations": int(realisations), "noise": float(noise),
                       "t_end": t_ends, "periods": [te / T for te in t_ends] if T else None,
                       "base_seed": base_seed, "seeds": "base_seed + member index"},
        "device_request": device_request,
        "T": float(T or 0.0), "dE": float(base.dE), "dP": float(base.dP or 0.0),
        "members": members,
        "status": "pending",
        "invocations": [],
    }
    if out is not None:
        manifest["dir"] = os.path.abspath(out)
    return manifest, cases


def load_manifest(path):
    """The manifest of a study directory (or of ``DIR/study.json``)."""
    p = os.path.join(path, MANIFEST) if os.path.isdir(path) else path
    if not os.path.exists(p):
        raise StudyError(f"{p}: no study manifest (run 'warpsph study ensemble|convergence ... --out DIR' first)")
    with open(p, encoding="utf-8") as fh:
        return json.load(fh)


def _merge_existing(new, old, path, cases=None):
    """Check that an existing manifest describes the same study; carry its per-member records over. A member's
    case matches when its hash does, or (`cases`: the planned case dicts) when it does once the keys the old
    manifest's case lacks and that are at their defaults are left out (a key added to the format since)."""
    d_new, d_old = new["definition"], old.get("definition", {})
    diffs = [f"{k}: {d_old.get(k)!r} -> {d_new.get(k)!r}" for k in ("kind", "N", "realisations", "noise",
                                                                      "t_end", "base_seed")
             if _jsonable(d_old.get(k)) != _jsonable(d_new.get(k))
             and not (k == "realisations" and d_new.get("kind") == d_old.get("kind") == "ensemble"
                      and int(d_new[k]) > int(d_old.get(k) or 0))]  # an ensemble may grow
    if not diffs:
        ref = old.get("case", {}).get("dict")
        for j, (m_new, m_old) in enumerate(zip(new["members"], old.get("members", []))):
            if m_new.get("case_sha256") == m_old.get("case_sha256"):
                continue
            if cases is not None and isinstance(ref, dict) and j < len(cases):
                if _case_hash(drop_added_defaults(cases[j], ref)) == m_old.get("case_sha256"):
                    continue
            diffs.append(f"{m_new['name']}: its case differs from the recorded one (case file or --set changed?)")
            break
    if diffs:
        raise StudyError(f"{path} was written by a different study ({'; '.join(diffs)}); re-run its own command "
                         f"(recorded in the manifest: {old.get('command')!r}) or choose another --out")
    new["created"] = old.get("created", new["created"])
    new["invocations"] = list(old.get("invocations", []))
    for m_new, m_old in zip(new["members"], old["members"]):
        for k in ("runs", "resumed", "error", "status", "wall_s", "steps", "device", "host", "pid", "worker",
                  "cuda_visible_devices", "reason", "finished"):
            if k in m_old:
                m_new[k] = m_old[k]
    return new


# ====================================================================================================== files
def member_file_state(path, case_dict=None, t_end=None):
    """State of a member's run file: ``(state, info)``.

    state: ``"missing"`` (no file), ``"complete"`` (status complete and t_end reached), ``"failed"`` (status
    failed), ``"unfinished"`` (running, interrupted, or complete short of t_end), ``"unreadable"`` (a file that
    HDF5 cannot open). info: status, reason, t_last, has_checkpoint, and ``case_matches`` when ``case_dict``
    is given (the file's case_json against it).
    """
    from warpsph.simulation import checkpoint_path

    info = {"has_checkpoint": os.path.exists(checkpoint_path(path)), "status": None, "reason": "", "t_last": None}
    if not os.path.exists(path):
        return "missing", info
    try:
        from warpsph.runfile import open_run

        with open_run(path) as f:
            status, reason = f.status, f.status_reason
            t = f.series("t")
            t_last = float(t[-1]) if t.size else None
            saved_case = f.case
    except Exception as e:  # noqa: BLE001 - a truncated or foreign file
        info["reason"] = f"{type(e).__name__}: {e}"
        return "unreadable", info
    info.update(status=status, reason=reason, t_last=t_last)
    if case_dict is not None:
        mine = json.loads(json.dumps(case_dict))
        if isinstance(saved_case, dict):  # a file written before a key was added to the format, at its default
            mine = drop_added_defaults(mine, saved_case)
        info["case_matches"] = saved_case == mine
        if t_end is None:
            from warpsph.config import case_from_dict

            t_end = case_from_dict(case_dict).run_end_time
    if status == "complete" and t_last is not None and (t_end is None or t_last >= t_end * (1 - 1e-12)):
        return "complete", info
    if status == "failed":
        return "failed", info
    return "unfinished", info


class _ThreadSignals:
    """Stand-in for the `signal` module seen by warpsph.simulation when a member runs outside the main thread
    (a Dask worker thread): `signal.signal` may only be called from the main thread, so the run loop's
    SIGINT/SIGTERM handlers are not installed there (the worker process owns its signals; a killed member resumes
    from its last periodic checkpoint). Everything else is the real module."""

    def __init__(self, real):
        self._real = real

    def __getattr__(self, name):
        return getattr(self._real, name)

    def signal(self, signum, handler):  # noqa: D401 - mimic signal.signal
        return self._real.getsignal(signum)

    def siginterrupt(self, signum, flag):
        return None


_sig_lock = threading.Lock()
_sig_users = 0


@contextlib.contextmanager
def _signals_for_this_thread():
    """Workaround (Simulation.run installs signal handlers, which raises ValueError outside the main thread)."""
    global _sig_users
    if threading.current_thread() is threading.main_thread():
        yield
        return
    from warpsph import simulation as _sim

    with _sig_lock:
        if _sig_users == 0 and not isinstance(_sim.signal, _ThreadSignals):
            _sim.signal = _ThreadSignals(_sim.signal)
        _sig_users += 1
    try:
        yield
    finally:
        with _sig_lock:
            _sig_users -= 1
            if _sig_users == 0 and isinstance(_sim.signal, _ThreadSignals):
                _sim.signal = _sim.signal._real


def _worker_address():
    try:
        from distributed import get_worker

        return get_worker().address
    except Exception:  # noqa: BLE001 - not in a Dask worker (or no dask)
        return None


def run_member(spec):
    """Run (or skip, or resume) one member; the task shipped to Dask workers. Never raises for a failed run:
    returns a dict with ``index``, ``status`` (complete | interrupted | failed), ``error``, ``skipped``,
    ``resumed``, ``ran``, ``steps``, ``wall_s``, ``device``, ``host``, ``pid``, ``worker``,
    ``cuda_visible_devices``.

    spec: ``index``, ``path`` (absolute), ``case`` (a ``Case.to_dict()``), ``device``, and optionally
    ``max_steps``, ``wall_limit``, ``retry_failed``, ``quiet``.
    """
    t0 = time.time()
    out = {"index": spec["index"], "host": socket.gethostname(), "pid": os.getpid(), "worker": _worker_address(),
           "cuda_visible_devices": os.environ.get("CUDA_VISIBLE_DEVICES"), "skipped": False, "resumed": False,
           "ran": False, "error": None, "reason": "", "steps": 0, "wall_s": 0.0, "device": None}
    path = spec["path"]
    try:
        from warpsph.config import case_from_dict
        from warpsph.simulation import Simulation, checkpoint_path

        case = case_from_dict(spec["case"])
        state, info = member_file_state(path, spec["case"], case.run_end_time)
        if state != "missing" and state != "unreadable" and info.get("case_matches") is False:
            raise StudyError(f"{path} holds a run of a different case; move it away to rerun this member")
        if state == "complete":
            out.update(status="complete", skipped=True)
            return out
        if state == "failed" and not spec.get("retry_failed"):
            out.update(status="failed", skipped=True, error=info["reason"] or "failed (see the run file)")
            return out
        resume = state in ("unfinished", "failed") and os.path.exists(checkpoint_path(path))
        with _signals_for_this_thread():
            sim = Simulation(case, out=path, device=spec.get("device") or "auto", resume=resume,
                             quiet=spec.get("quiet", True), max_steps=spec.get("max_steps"),
                             wall_limit=spec.get("wall_limit"))
            out.update(device=sim.device, resumed=resume, ran=True)
            res = sim.run()
        out.update(status=res["status"], reason=res["reason"], steps=int(res["steps"]))
        if res["status"] == "failed":
            out["error"] = res["reason"]
    except Exception as e:  # noqa: BLE001 - report the member's failure, let the others run
        tb = traceback.format_exc(limit=3)
        out.update(status="failed", error=f"{type(e).__name__}: {e}", traceback=tb)
    finally:
        out["wall_s"] = time.time() - t0
    return out


# ====================================================================================================== engines
def count_cuda_devices(timeout=120):
    """CUDA devices visible to a fresh process (Warp in a subprocess, so this process does not touch CUDA)."""
    code = ("import warp as wp\nwp.config.quiet = True\nwp.config.log_level = wp.LOG_ERROR\nwp.init()\n"
            "print('NCUDA', wp.get_cuda_device_count())\n")
    import subprocess

    try:
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.SubprocessError):
        return 0
    for line in p.stdout.splitlines():
        if line.startswith("NCUDA"):
            return int(line.split()[1])
    return 0


def _visible_devices(n):
    """The CUDA_VISIBLE_DEVICES value for each of the n GPUs this process sees (respects the parent's mask)."""
    cur = os.environ.get("CUDA_VISIBLE_DEVICES")
    if cur:
        ids = [s.strip() for s in cur.split(",") if s.strip()]
        if len(ids) >= n:
            return ids[:n]
    return [str(k) for k in range(n)]


def _import_distributed():
    try:
        import distributed  # noqa: F401
    except ImportError as e:
        raise StudyError(f"--engine dask needs dask.distributed, which is not installed ({e}): {DASK_HINT}") from None
    return distributed


def _local_cluster(n_workers, gpu_ids, quiet):
    """A local Dask cluster of one single-threaded worker process per GPU (pinned with CUDA_VISIBLE_DEVICES and
    offering resources {"GPU": 1}), or n_workers CPU worker processes when gpu_ids is empty."""
    import logging

    from distributed import Nanny, Scheduler, SpecCluster

    common = {"nthreads": 1, "memory_limit": 0, "host": "127.0.0.1", "dashboard": False,
              "silence_logs": logging.ERROR if quiet else logging.WARNING}
    workers = {}
    if gpu_ids:
        for k, dev in enumerate(gpu_ids):
            workers[f"gpu{k}"] = {"cls": Nanny, "options": {**common, "env": {"CUDA_VISIBLE_DEVICES": dev},
                                                             "resources": {"GPU": 1}}}
    else:
        for k in range(n_workers):
            workers[f"cpu{k}"] = {"cls": Nanny, "options": dict(common)}
    scheduler = {"cls": Scheduler, "options": {"host": "127.0.0.1", "port": 0, "dashboard": False,
                                               "dashboard_address": None}}
    return SpecCluster(workers=workers, scheduler=scheduler, silence_logs=common["silence_logs"])


def _run_local(specs, on_result, log):
    for spec in specs:
        res = run_member(spec)
        on_result(res)
        if res.get("status") == "interrupted" and str(res.get("reason", "")).startswith("signal"):
            log("warpsph study: interrupted by a signal; the remaining members are left for the next run")
            break


def _member_step(spec):
    """The step number of a member's checkpoint (0: none, a fresh start): the members of one batch start on the
    same step, so that the reordering cadence of each is that of its solo run (warpsph/batch.py)."""
    from warpsph.simulation import checkpoint_path

    ck = checkpoint_path(spec["path"])
    if not os.path.exists(ck):
        return 0
    try:
        with np.load(ck, allow_pickle=False) as z:
            return int(z["step"])
    except Exception:  # noqa: BLE001 - an unreadable checkpoint: its member's resume reports it
        return -1


def run_batch(specs):
    """Run (or resume) the members of `specs` together as one batch (warpsph/batch.py BatchSimulation); one result
    dict per spec, those of ``run_member``. A batch that cannot be built fails its members with its one-line
    reason."""
    from warpsph.batch import BatchSimulation
    from warpsph.config import case_from_dict
    from warpsph.simulation import checkpoint_path

    t0 = time.time()
    outs = [{"index": sp["index"], "host": socket.gethostname(), "pid": os.getpid(), "worker": None,
             "cuda_visible_devices": os.environ.get("CUDA_VISIBLE_DEVICES"), "skipped": False, "resumed": False,
             "ran": False, "error": None, "reason": "", "steps": 0, "wall_s": 0.0, "device": None} for sp in specs]
    try:
        cases = [case_from_dict(sp["case"]) for sp in specs]
        resume = [os.path.exists(checkpoint_path(sp["path"])) and
                  member_file_state(sp["path"], sp["case"], c.run_end_time)[0] in ("unfinished", "failed")
                  for sp, c in zip(specs, cases)]
        sim = BatchSimulation(cases, [sp["path"] for sp in specs], device=specs[0].get("device") or "auto",
                              resume=resume, max_steps=specs[0].get("max_steps"),
                              wall_limit=specs[0].get("wall_limit"), quiet=specs[0].get("quiet", True))
        summaries = sim.run()
        for o, r, res in zip(outs, resume, summaries):
            o.update(device=sim.device, resumed=r, ran=True, status=res["status"], reason=res["reason"],
                     steps=int(res["steps"]), error=res["reason"] if res["status"] == "failed" else None)
    except Exception as e:  # noqa: BLE001 - report the batch's failure on its members
        for o in outs:
            o.update(status="failed", error=f"{type(e).__name__}: {e}", traceback=traceback.format_exc(limit=3))
    wall = time.time() - t0
    for o in outs:
        o["wall_s"] = wall
    return outs


def _run_batches(specs, batch, on_result, log):
    """The local engine with --batch: members of one N whose checkpoints are at one step, `batch` at a time."""
    groups = {}
    for sp in specs:
        groups.setdefault((sp["case"]["numerics"]["N"], _member_step(sp)), []).append(sp)
    for group in groups.values():
        for k in range(0, len(group), batch):
            results = run_batch(group[k:k + batch])
            for res in results:
                on_result(res)
            if any(r.get("status") == "interrupted" and str(r.get("reason", "")).startswith("signal")
                   for r in results):
                log("warpsph study: interrupted by a signal; the remaining members are left for the next run")
                return


def _run_dask(specs, on_result, log, scheduler=None, workers=None, device="auto", quiet=False):
    _import_distributed()
    from distributed import Client, as_completed

    cluster = None
    resources = None
    if scheduler is not None:
        client = Client(scheduler, timeout="60s")
        try:
            client.wait_for_workers(1, timeout=120)
        except Exception as e:  # noqa: BLE001
            client.close()
            raise StudyError(f"--scheduler {scheduler}: no worker joined within 120 s ({e})") from None
        winfo = client.scheduler_info().get("workers", {})
        gpu_workers = [a for a, w in winfo.items() if (w.get("resources") or {}).get("GPU", 0) >= 1]
        use_gpu = device.startswith("cuda") or (device == "auto" and bool(gpu_workers))
        if use_gpu and not gpu_workers:
            client.close()
            raise StudyError(f"--device {device}: members on CUDA are submitted with resources={{'GPU': 1}}, but no "
                             f"worker of {scheduler} offers a GPU resource (start each with --resources GPU=1, "
                             f"docs/study.md)")
        if use_gpu:
            resources = {"GPU": 1}
            member_device = "cuda:0" if device in ("auto", "cuda") else device
        else:
            member_device = device
        log(f"warpsph study: dask cluster {scheduler}: {len(winfo)} workers"
            f"{f', {len(gpu_workers)} with a GPU' if gpu_workers else ''}; members on "
            f"{'CUDA, one per GPU worker' if use_gpu else member_device}")
    else:
        ngpu = 0 if device == "cpu" else count_cuda_devices()
        if device.startswith("cuda") and ngpu == 0:
            raise StudyError(f"--device {device}: no CUDA device is visible; use --device cpu (or auto)")
        if ngpu > 0:
            ids = _visible_devices(ngpu)[: (workers or ngpu)]
            cluster = _local_cluster(0, ids, quiet)
            resources = {"GPU": 1}
            member_device = "cuda:0"  # each worker sees exactly its own GPU
            log(f"warpsph study: local dask cluster, {len(ids)} GPU worker(s) (CUDA_VISIBLE_DEVICES = "
                f"{', '.join(ids)}), one member per GPU")
        else:
            n = workers or max(1, min(len(specs), os.cpu_count() or 1))
            cluster = _local_cluster(n, [], quiet)
            member_device = "cpu"
            log(f"warpsph study: local dask cluster, {n} CPU worker process(es)")
        client = Client(cluster)
    tag = uuid.uuid4().hex[:8]
    try:
        futs = {}
        for spec in specs:
            s = dict(spec, device=member_device, quiet=True)
            f = client.submit(run_member, s, key=f"warpsph-member-{spec['index']:05d}-{tag}", pure=False,
                              resources=resources)
            futs[f] = spec["index"]
        for f in as_completed(list(futs)):
            try:
                res = f.result()
            except Exception as e:  # noqa: BLE001 - e.g. KilledWorker: the member is reported, the others go on
                res = {"index": futs[f], "status": "failed", "error": f"{type(e).__name__}: {e}", "ran": True,
                       "skipped": False, "resumed": False}
            on_result(res)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ====================================================================================================== run
@contextlib.contextmanager
def _lock(dirpath):
    path = os.path.join(dirpath, LOCK)
    me = {"pid": os.getpid(), "host": socket.gethostname(), "since": _now()}
    if os.path.exists(path):
        try:
            with open(path, encoding="utf-8") as fh:
                other = json.load(fh)
        except (OSError, ValueError):
            other = {}
        alive = False
        if other.get("host") == me["host"]:
            try:
                os.kill(int(other.get("pid", -1)), 0)
                alive = int(other.get("pid", -1)) != me["pid"]
            except (OSError, ValueError, TypeError):
                alive = False
        elif other:
            raise StudyError(f"{dirpath} is locked by pid {other.get('pid')} on {other.get('host')} since "
                             f"{other.get('since')}; if no study runs there any more, delete {path}")
        if alive:
            raise StudyError(f"{dirpath} is in use by another study process (pid {other.get('pid')}); "
                             f"wait for it or delete {path} if it is stale")
    _atomic_write(path, json.dumps(me))
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.remove(path)


def _study_status(members):
    st = [m["status"] for m in members]
    if all(s == "complete" for s in st):
        return "complete"
    if any(s == "failed" for s in st):
        return "failed"
    return "incomplete"


def run_study(manifest, cases, out, engine="local", scheduler=None, workers=None, device=None, max_steps=None,
              wall_limit=None, retry_failed=False, quiet=False, grid_points=None, log=None, batch=1):
    """Run the members of a planned study in directory ``out`` (created), skipping finished ones and resuming
    unfinished ones; then aggregate. batch > 1: the local engine steps that many members together
    (warpsph/batch.py). Returns ``(manifest, results)``."""
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    validate_request(manifest["kind"], manifest["definition"]["N"], manifest["definition"]["realisations"],
                     manifest["definition"]["noise"], engine, workers, scheduler, max_steps, wall_limit,
                     grid_points, batch)
    out = os.path.abspath(out)
    mpath = os.path.join(out, MANIFEST)
    if os.path.exists(out) and not os.path.isdir(out):
        raise StudyError(f"--out {out}: exists and is not a directory")
    if os.path.exists(mpath):
        manifest = _merge_existing(manifest, load_manifest(mpath), mpath, cases)
    manifest["dir"] = out
    device = device or manifest.get("device_request") or "auto"
    if engine == "dask":
        _import_distributed()  # before anything is written
    # check the member files before anything runs (foreign files stop the study)
    states = []
    for m, cd in zip(manifest["members"], cases):
        state, info = member_file_state(os.path.join(out, m["file"]), cd, m["t_end"])
        if state not in ("missing", "unreadable") and info.get("case_matches") is False:
            raise StudyError(f"{os.path.join(out, m['file'])} holds a run of a different case than {m['name']} of "
                             f"this study; move it away or choose another --out")
        states.append((state, info))
    os.makedirs(out, exist_ok=True)
    with _lock(out):
        todo = []
        for m, cd, (state, info) in zip(manifest["members"], cases, states):
            if state == "complete":
                m.update(status="complete", error=None)
            elif state == "failed" and not retry_failed:
                m.update(status="failed", error=m.get("error") or info["reason"] or "failed")
            else:
                m["status"] = {"missing": "pending", "unreadable": "pending", "failed": "failed"}.get(state,
                                                                                                 "interrupted")
                todo.append({"index": m["index"], "path": os.path.join(out, m["file"]), "case": cd,
                             "device": device, "max_steps": max_steps, "wall_limit": wall_limit,
                             "retry_failed": retry_failed, "quiet": quiet})
        inv = {"time": _now(), "engine": engine, "scheduler": scheduler, "workers": workers, "device": device,
               "host": socket.gethostname(), "submitted": [s["index"] for s in todo],
               "skipped_complete": [m["index"] for m, (st, _) in zip(manifest["members"], states) if st == "complete"],
               "max_steps": max_steps, "wall_limit": wall_limit}
        manifest["invocations"].append(inv)
        manifest["status"] = "running" if todo else _study_status(manifest["members"])
        _save_manifest(mpath, manifest)
        # the skipped members by why they are skipped ("2 skipped: 2 complete"; failed ones only without --retry-failed)
        n_done = len(inv["skipped_complete"])
        n_failed = len(manifest["members"]) - len(todo) - n_done
        why = f"{n_done} complete" + (f", {n_failed} failed (--retry-failed runs them again)" if n_failed else "")
        log(f"warpsph study: {manifest['kind']} of {manifest['case']['name']!r}, {len(manifest['members'])} members "
            f"in {out}: {len(todo)} to run, {len(manifest['members']) - len(todo)} skipped: {why}")
        by_index = {m["index"]: m for m in manifest["members"]}

        def on_result(res):
            m = by_index[res["index"]]
            if res.get("ran"):
                m["runs"] = int(m.get("runs", 0)) + 1
                m["resumed"] = bool(res.get("resumed"))
            m["status"] = res.get("status", "failed")
            m["error"] = res.get("error")
            m["reason"] = res.get("reason", "")
            for k in ("wall_s", "steps", "device", "host", "pid", "worker", "cuda_visible_devices"):
                if res.get(k) is not None:
                    m[k] = res[k]
            m["finished"] = _now()
            manifest["updated"] = _now()
            _save_manifest(mpath, manifest)
            what = m["status"] + (" (resumed)" if res.get("resumed") else "") + \
                (" (skipped)" if res.get("skipped") else "")
            where = f" on {res.get('worker') or res.get('host')}" if res.get("worker") else ""
            err = f": {m['error']}" if m["error"] else (f": {m['reason']}" if m["status"] == "interrupted" else "")
            log(f"warpsph study: {m['name']} (N = {m['N']}, seed {m['seed']}) {what} in "
                f"{float(res.get('wall_s') or 0.0):.1f} s{where}{err}")

        try:
            if todo:
                if engine == "local" and batch > 1:
                    _run_batches(todo, batch, on_result, log)
                elif engine == "local":
                    _run_local(todo, on_result, log)
                else:
                    _run_dask(todo, on_result, log, scheduler=scheduler, workers=workers, device=device, quiet=quiet)
        finally:
            manifest["status"] = _study_status(manifest["members"])
            manifest["updated"] = _now()
            _save_manifest(mpath, manifest)
        results = aggregate(out, grid_points=grid_points, manifest=manifest)
    return manifest, results


def _save_manifest(path, manifest):
    _atomic_write(path, json.dumps(_jsonable(manifest), indent=1) + "\n")


# ====================================================================================================== aggregation
def read_member_series(path):
    """(t, E_diss, attrs) of a member's run file: the rows both series have, up to the first that is not finite
    or not in increasing time; attrs: T, dP, dE, N, seed, lattice_noise as floats, where the file has them."""
    from warpsph.runfile import open_run

    with open_run(path) as f:
        tab = f.table(["t", "E_diss"])
        attrs = {k: f.attrs[k] for k in ("T", "dP", "dE", "N", "seed", "lattice_noise") if k in f.attrs}
    t, E = tab.data["t"], tab.data["E_diss"]
    ok = np.isfinite(E)
    if not ok.all():
        k = int(np.argmax(~ok))
        t, E = t[:k], E[:k]
    return t, E, {k: float(v) for k, v in attrs.items()}


def _div(a, b):
    return a / b if (b and math.isfinite(b)) else float("nan")


def member_stats(t, E, T, dP, dE):
    """Regression rate (and per-period rates when T > 0) of one member's E_diss(t)."""
    from warpsph.analysis_base import AnalysisError
    from warpsph.rate import rate_per_period, regress_rate

    t = np.asarray(t, np.float64)
    E = np.asarray(E, np.float64)
    fit = regress_rate(t, E)
    s = {"rate_W": fit["slope"], "rate_over_dP": _div(fit["slope"], dP), "intercept": fit["intercept"],
         "one_minus_r2": fit["one_minus_r2"], "r2": fit["r2"],
         "slope_stderr_over_dP": _div(fit["slope_stderr"], dP), "n_samples": int(t.size),
         "t_final": float(t[-1]), "t_final_over_T": _div(float(t[-1]), T), "E_diss_final": float(E[-1]),
         "E_diss_final_over_dE": _div(float(E[-1]), dE), "per_period": None}
    if T and T > 0:
        try:
            r = rate_per_period(t, E, T)
            s["per_period"] = {"n_periods": r["n_periods"], "mean_over_dP": _div(r["mean"], dP),
                               "std_over_dP": _div(r["std"], dP), "semi_std_over_dP": _div(r["semi_std"], dP),
                               "n_semi": r["n_semi"], "secant_mean_over_dP": _div(r["secant_mean"], dP)}
        except AnalysisError as e:
            s["per_period_note"] = str(e)
    return s


def _common_grid(series, grid_points):
    ts = [t for t, _ in series]
    same = all(t.shape == ts[0].shape and np.array_equal(t, ts[0]) for t in ts[1:])
    if same and ts[0].size <= grid_points:
        return ts[0].copy(), True
    t0 = max(float(t[0]) for t in ts)
    t1 = min(float(t[-1]) for t in ts)
    n = int(min(grid_points, max(t.size for t in ts)))
    return np.linspace(t0, t1, max(n, 3)), False


def group_stats(members, T, dP, dE, grid_points=DEFAULT_GRID_POINTS):
    """Ensemble statistics of the members of one resolution.

    members: list of dicts with ``index``, ``t``, ``E`` (and optionally ``seed``). Returns ``(stats, curves)``:
    stats holds each member's `member_stats`, the mean and standard deviation (ddof = 1) of the member rates,
    the members with the smallest and largest 1 − R² (the two curves of Fig. 17), and the rate of the
    ensemble-average curve E^ave_i = (1/R) Σ_j E^j_i (eq. 47) on the common grid; curves holds the grid, the
    members' E on it, the mean, the standard deviation and the detrended curves E − P̄t.
    """

    per = []
    for m in members:
        st = member_stats(m["t"], m["E"], T, dP, dE)
        per.append({"index": int(m["index"]), "seed": m.get("seed"), **st})
    rates = np.array([p["rate_over_dP"] for p in per])
    rates_W = np.array([p["rate_W"] for p in per])
    omr2 = np.array([p["one_minus_r2"] for p in per])
    idx = np.array([p["index"] for p in per])
    R = len(per)
    std = float(np.std(rates, ddof=1)) if R > 1 else float("nan")
    mean = float(np.mean(rates))
    grid, shared = _common_grid([(np.asarray(m["t"], float), np.asarray(m["E"], float)) for m in members],
                                grid_points)
    Eg = np.vstack([np.interp(grid, np.asarray(m["t"], float), np.asarray(m["E"], float)) for m in members])
    Emean = Eg.mean(axis=0)
    Estd = Eg.std(axis=0, ddof=1) if R > 1 else np.full_like(Emean, np.nan)
    # the ensemble-average curve gets the same regression and per-period rates as a member
    st_avg = member_stats(grid, Emean, T, dP, dE)
    avg = {k: st_avg[k] for k in ("rate_W", "rate_over_dP", "one_minus_r2", "intercept", "per_period")}
    if "per_period_note" in st_avg:
        avg["per_period_note"] = st_avg["per_period_note"]
    det = Eg - rates_W[:, None] * grid[None, :]
    det_mean = Emean - avg["rate_W"] * grid
    # deviation from each member's own regression line, on the grid (what Fig. 17 shows, offset removed)
    dev = np.array([np.max(np.abs(Eg[k] - (per[k]["intercept"] + rates_W[k] * grid))) for k in range(R)])
    stats = {
        "n_complete": R, "members": per, "indices": idx.tolist(),
        "rate_mean_over_dP": mean, "rate_std_over_dP": std, "rate_std_relative": _div(std, abs(mean)),
        "rate_min_over_dP": float(rates.min()), "rate_max_over_dP": float(rates.max()),
        "rate_mean_W": float(np.mean(rates_W)),
        "one_minus_r2_mean": float(np.mean(omr2)),
        "one_minus_r2_min_member": int(idx[int(np.argmin(omr2))]),
        "one_minus_r2_max_member": int(idx[int(np.argmax(omr2))]),
        "most_dissipative_member": int(idx[int(np.argmin(rates))]),
        "least_dissipative_member": int(idx[int(np.argmax(rates))]),
        "E_diss_final_mean_over_dE": float(np.mean([p["E_diss_final_over_dE"] for p in per])),
        "E_diss_final_std_over_dE": (float(np.std([p["E_diss_final_over_dE"] for p in per], ddof=1))
                                     if R > 1 else float("nan")),
        "max_deviation_from_line_over_dE": {str(int(i)): _div(float(d), dE) for i, d in zip(idx, dev)},
        "average_curve": avg,
        "grid": {"n": int(grid.size), "t0": float(grid[0]), "t1": float(grid[-1]), "shared_samples": bool(shared)},
    }
    curves = {"t": grid, "E_members": Eg, "E_mean": Emean, "E_std": Estd, "members": idx,
              "detrended_members": det, "detrended_mean": det_mean, "rates_W": rates_W}
    return stats, curves


def aggregate_series(groups, T, dP, dE, kind="ensemble", grid_points=DEFAULT_GRID_POINTS):
    """Aggregate in-memory series. groups: ``{N: [{"index", "t", "E", "seed"}, ...]}``.

    Returns ``(results, curves)``: results is the JSON-ready dict (``groups`` one entry per N with members, and
    ``convergence``, the rate against N), curves a flat dict of arrays keyed ``N<N>_<name>`` for the npz file.
    """
    res_groups, curves = [], {"T": np.float64(T or 0.0), "dP": np.float64(dP or 0.0), "dE": np.float64(dE)}
    for N in sorted(groups):
        ms = groups[N]
        if not ms:
            res_groups.append({"N": int(N), "n_complete": 0, "note": "no complete member"})
            continue
        st, cv = group_stats(ms, T, dP, dE, grid_points=grid_points)
        res_groups.append({"N": int(N), **st})
        for k, v in cv.items():
            curves[f"N{int(N)}_{k}"] = np.asarray(v)
    Ns = [g["N"] for g in res_groups if g.get("n_complete")]
    gg = [g for g in res_groups if g.get("n_complete")]

    def pp(g, key):
        p = g["average_curve"].get("per_period")
        return p[key] if p else float("nan")

    conv = {
        "N": Ns,
        "n_complete": [g["n_complete"] for g in gg],
        "average_curve_rate_over_dP": [g["average_curve"]["rate_over_dP"] for g in gg],
        "average_curve_one_minus_r2": [g["average_curve"]["one_minus_r2"] for g in gg],
        "member_rate_mean_over_dP": [g["rate_mean_over_dP"] for g in gg],
        "member_rate_std_over_dP": [g["rate_std_over_dP"] for g in gg],
        "per_period_mean_over_dP": [pp(g, "mean_over_dP") for g in gg],
        "per_period_semi_std_over_dP": [pp(g, "semi_std_over_dP") for g in gg],
    }
    results = {"schema": RESULTS_SCHEMA, "kind": kind, "T": float(T or 0.0), "dP": float(dP or 0.0),
               "dE": float(dE), "groups": res_groups, "convergence": conv, "curves": CURVES,
               "reference": {"paper_table1": PAPER_TABLE1,
                             "paper_rate_N200_140T_over_dP": -2.906}}
    return _jsonable(results), curves


def aggregate(path, grid_points=None, manifest=None):
    """Aggregate a study directory: read the complete members, write study_results.json / .md and
    study_curves.npz; return the results dict. Members that are not complete are listed, not used."""
    path = os.path.abspath(path)
    manifest = manifest or load_manifest(path)
    grid_points = int(grid_points or DEFAULT_GRID_POINTS)
    T, dP, dE = manifest.get("T", 0.0), manifest.get("dP", 0.0), manifest.get("dE", float("nan"))
    groups = {int(n): [] for n in manifest["definition"]["N"]}
    notes, status_list = [], []
    for m in manifest["members"]:
        fp = os.path.join(path, m["file"])
        state, info = member_file_state(fp, None, m["t_end"])
        rec = {"index": m["index"], "name": m["name"], "file": m["file"], "N": m["N"], "seed": m["seed"],
               "status": "complete" if state == "complete" else m.get("status", state),
               "error": m.get("error"), "runs": m.get("runs", 0)}
        if state == "complete":
            try:
                t, E, at = read_member_series(fp)
                if t.size < 3:
                    raise ValueError(f"only {t.size} valid samples")
                groups[int(m["N"])].append({"index": m["index"], "t": t, "E": E, "seed": m["seed"]})
                T = at.get("T", T) or T
                dP = at.get("dP", dP) or dP
                dE = at.get("dE", dE)
            except Exception as e:  # noqa: BLE001
                rec["status"] = "unreadable"
                rec["error"] = f"{type(e).__name__}: {e}"
                notes.append(f"{m['name']}: cannot be aggregated ({rec['error']})")
        else:
            notes.append(f"{m['name']}: {rec['status']}{' - ' + str(rec['error']) if rec['error'] else ''}; "
                         f"not in the statistics")
        status_list.append(rec)
    results, curves = aggregate_series(groups, T, dP, dE, kind=manifest["kind"], grid_points=grid_points)
    results.update(study=MANIFEST, dir=path, case=manifest["case"]["name"], command=manifest.get("command"),
                   definition=manifest["definition"], status=_study_status(
                       [{"status": r["status"]} for r in status_list]),
                   member_status=status_list, notes=notes, updated=_now())
    results = _jsonable(results)
    write_results(path, results, curves)
    return results


def write_results(path, results, curves):
    """Write study_results.json, study_results.md and study_curves.npz into directory ``path``."""
    os.makedirs(path, exist_ok=True)
    _atomic_write(os.path.join(path, RESULTS_JSON), json.dumps(_jsonable(results), indent=1) + "\n")
    _atomic_write(os.path.join(path, RESULTS_MD), format_markdown(results))
    tmp = os.path.join(path, CURVES + ".tmp.npz")
    np.savez(tmp, **curves)
    os.replace(tmp, os.path.join(path, CURVES))


# ====================================================================================================== report
def _f(v, spec=".4g", scale=1.0):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return format(v * scale, spec)


def _pm(v, e):
    return "n/a" if v is None else f"{_f(v)} ± {_f(e)}"


def format_markdown(results):
    """The study as Markdown: Table I (per-member P̄/ΔP and (1 − R²)·10⁵), members, rate against N."""
    d = results.get("definition", {})
    lines = []
    per = d.get("periods")
    te = d.get("t_end")
    te = te if isinstance(te, list) else [te]
    per = per if isinstance(per, list) or per is None else [per]
    lines.append(f"# warpsph study: {results.get('kind')} of `{results.get('case', '?')}`")
    lines.append("")
    lines.append(f"N = {', '.join(str(n) for n in d.get('N', []))}; {d.get('realisations')} realisation(s) per N; "
                 f"lattice noise {d.get('noise')} dr; seeds {d.get('base_seed')} + member index; "
                 f"t_end = {', '.join(_f(x, '.6g') for x in te)} s"
                 + (f" ({', '.join(_f(x, '.4g') for x in per)} T)" if per else "") + ".")
    if results.get("command"):
        lines.append("")
        lines.append(f"Command: `{results['command']}`")
    lines.append("")
    # rates signed as in the JSON and `warpsph analyze` (the paper's P̄/ΔP, negative = dissipation)
    lines.append(f"Status: **{results.get('status', '?')}**. Rates are P̄/ΔP (negative = dissipation, as in `warpsph analyze`), "
                 f"ΔP = {_f(results.get('dP'), '.5g')} W/m, ΔE = {_f(results.get('dE'), '.5g')} J/m.")
    for g in results.get("groups", []):
        lines.append("")
        lines.append(f"## N = {g['N']}" + (" — Table I" if results.get("kind") == "ensemble" else ""))
        lines.append("")
        if not g.get("n_complete"):
            lines.append("No complete member.")
            continue
        ms = g["members"]
        head = "| member | " + " | ".join(f"{m['index']:03d}" for m in ms) + " | Series average |"
        sep = "|---|" + "---|" * (len(ms) + 1)
        r1 = "| P̄/ΔP | " + " | ".join(_f(m["rate_over_dP"]) for m in ms) + \
            f" | {_f(g['average_curve']['rate_over_dP'])} |"
        r2 = "| (1 − R²)·10⁵ | " + " | ".join(_f(m["one_minus_r2"], ".3g", 1e5) for m in ms) + \
            f" | {_f(g['average_curve']['one_minus_r2'], '.3g', 1e5)} |"
        lines += [head, sep, r1, r2, ""]
        lines.append(f"Members complete: {g['n_complete']}. Mean of the members' rates P̄/ΔP = "
                     f"{_f(g['rate_mean_over_dP'])}, standard deviation σ = {_f(g['rate_std_over_dP'])} "
                     f"({_f(g['rate_std_relative'], '.1%') if g.get('rate_std_relative') is not None else 'n/a'}); "
                     f"ensemble-average curve (eq. 47): {_f(g['average_curve']['rate_over_dP'])}. "
                     f"Smallest / largest 1 − R²: member {g['one_minus_r2_min_member']:03d} / "
                     f"{g['one_minus_r2_max_member']:03d} (the two curves of Fig. 17).")
        pp = g["average_curve"].get("per_period")
        if pp:
            lines.append("")
            lines.append(f"Per-period rate of the average curve (Fig. 19): P̄/ΔP = {_f(pp['mean_over_dP'])} "
                         f"± {_f(pp['semi_std_over_dP'])} (semi-period σ, {pp['n_periods']} periods).")
    conv = results.get("convergence", {})
    if results.get("kind") == "convergence" and conv.get("N"):
        lines.append("")
        lines.append("## Rate against N (Figs. 18–19)")
        lines.append("")
        lines.append("| N | members | P̄/ΔP average curve | members mean ± σ | "
                     "per-period mean ± semi-period σ | (1 − R²)·10⁵ |")
        lines.append("|---|---|---|---|---|---|")
        for k, n in enumerate(conv["N"]):
            avg = _f(conv["average_curve_rate_over_dP"][k])
            mem = _pm(conv["member_rate_mean_over_dP"][k], conv["member_rate_std_over_dP"][k])
            ppm = _pm(conv["per_period_mean_over_dP"][k], conv["per_period_semi_std_over_dP"][k])
            lines.append(f"| {n} | {conv['n_complete'][k]} | {avg} | {mem} | {ppm} | "
                         f"{_f(conv['average_curve_one_minus_r2'][k], '.3g', 1e5)} |")
    ref = results.get("reference", {}).get("paper_table1")
    if ref:
        lines.append("")
        lines.append(f"Paper, Table I (N = 100, 140 T, 10 realisations): P̄/ΔP mean {-ref['mean']:.3f}, "
                     f"σ = {ref['std']:.3f}, series average {-ref['series_average_minus_rate_over_dP']:.2f}.")
    st = results.get("member_status", [])
    if st:
        lines.append("")
        lines.append("## Members")
        lines.append("")
        lines.append("| member | N | seed | status | runs | file | error |")
        lines.append("|---|---|---|---|---|---|---|")
        for r in st:
            err = (r.get("error") or "").replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {r['index']:03d} | {r['N']} | {r['seed']} | {r['status']} | {r.get('runs', 0)} | "
                         f"{r['file']} | {err} |")
    for n in results.get("notes", []):
        lines.append(f"\nNote: {n}")
    return "\n".join(lines) + "\n"


def canonical_command(kind, case, N, realisations, noise, periods, t_end, out, sets):
    """The command line that reruns (resumes) this study."""
    parts = ["warpsph", "study", kind, case, "--N", *[str(n) for n in N], "--realisations", str(realisations),
             "--noise", repr(float(noise))]
    for opt, v in (("--periods", periods), ("--t-end", t_end)):
        if v is not None:
            parts += [opt, *[repr(float(x)) for x in (v if isinstance(v, (list, tuple)) else [v])]]
    parts += ["--out", out]
    for s in sets or []:
        parts += ["--set", s]
    return shlex.join(parts)
