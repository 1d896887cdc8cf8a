"""Benchmark of the RK4 step (docs/performance.md): particles, neighbours, ms per step, particle-steps/s, pair interactions/s,
the bare neighbour-count ceiling on the same particles, GPU memory and the share of device time per kernel.

    python tools/bench.py --device cuda:0 --N 50 100 200 400 800 [--steps 50] [--json out.json] [--order ...]
                          [--lanes 0 1 9] [--grid 0 1 2 3]
    python tools/bench.py --device cpu --N 25 50 --no-capture
The case is the paper's heave tank at t = 0 (hydrostatic lattice); the step is graph-captured on CUDA.
--checkpoint RUN.h5.ckpt.npz benchmarks the state of a real run instead (its case, particles, slot order and
clock: the violent flow, with its free-surface particles and the order it has between two reorderings); --N and
--order are then ignored.
--order picks the particle order the steps run on:
  lattice    the initial row-major lattice order (what a run has at t = 0: the best case without reordering);
  scrambled  a random permutation of the fluid slots, the order after many periods of mixing, never reordered;
  reordered  the same scrambled start, then sorted by cell (kernels/reorder.py) before timing; the cost of one
             reordering is timed separately and reported per step at `numerics.reorder_every`.
The kernel profile is one eager step timed with Warp's activity timing (wp.timing_begin) on CUDA, launch by
launch on the CPU.
--batch B [B ...] times batches of B members instead (warpsph/batch.py: seeds 1..B, lattice noise 0.01 Δr, each
member recording its series row as in a run): member-steps per second of the batch against the same members run
one after another (B = 1 is the solo run), per N:
    python tools/bench.py --device cuda:0 --N 25 50 100 --batch 1 2 4 10
"""
import argparse
import json
import os
import sys
import time
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import warp as wp  # noqa: E402

wp.config.log_level = wp.LOG_WARNING

from warpsph.config import case_from_dict, load_case  # noqa: E402
from warpsph.kernels import neighbors  # noqa: E402
from warpsph.model import build_model  # noqa: E402
from warpsph.recorder import Recorder  # noqa: E402
from warpsph.solver import SolverDeltaLES  # noqa: E402
from warpsph.state import State  # noqa: E402


def kernel_profile(sol, st, device, rec=None):
    """Device time per kernel name over one eager step (ms), largest first. CUDA: Warp's activity timing; CPU: each
    launch timed on the host (CPU launches run synchronously, in one thread), grid builds and sorts not included."""
    if device.startswith("cuda"):
        wp.synchronize_device(device)
        wp.timing_begin(cuda_filter=wp.TIMING_ALL)
        sol._step_launches(st, rec)
        res = wp.timing_end()
        agg = defaultdict(float)
        for r in res:
            agg[r.name] += r.elapsed
        return sorted(agg.items(), key=lambda kv: -kv[1])
    agg = defaultdict(float)
    launch = wp.launch

    def timed(kernel, *args, **kw):
        t0 = time.perf_counter()
        out = launch(kernel, *args, **kw)
        agg[kernel.key] += (time.perf_counter() - t0) * 1e3
        return out

    wp.launch = timed  # the solver calls wp.launch through the warp module
    try:
        sol._step_launches(st, rec)
    finally:
        wp.launch = launch
    return sorted(agg.items(), key=lambda kv: -kv[1])


def checkpoint_case(path, lanes, grid=0):
    """The case and state arrays of a run's checkpoint (warpsph.simulation.write_checkpoint), with an end time far
    enough ahead for any number of benchmark steps."""
    ck = np.load(path)
    data = json.loads(str(ck["case_json"]))
    data["run"].pop("t_end", None)
    data["run"]["periods"] = 1e6
    data["numerics"]["neighbour_lanes"] = lanes
    data["numerics"]["grid_cells_per_support"] = grid
    case = case_from_dict(data)
    return case, {k[6:]: ck[k] for k in ck.files if k.startswith("state_")}


def bench_one(N, device, steps, capture, order, lanes=0, checkpoint=None, grid=0):
    if checkpoint:
        case, saved = checkpoint_case(checkpoint, lanes, grid)
        N = case.numerics.N
    else:
        case = load_case("heave_tank",
                         overrides={"numerics.N": N, "run.periods": 100.0, "numerics.neighbour_lanes": lanes,
                                    "numerics.grid_cells_per_support": grid})
    with wp.ScopedDevice(device):
        m = build_model(case, device)
        st = State(m)
        if checkpoint:
            st.load_numpy(saved)
        elif order != "lattice":
            st.permute_fluid(np.random.default_rng(1).permutation(m.n_fluid))  # the order after mixing
        sol = SolverDeltaLES(m)
        rec = Recorder(m, ring_capacity=max(4096, steps + 10))  # a run's step records its series row
        every = sol.reorder_every
        sol.reorder_every = 0  # reorder explicitly below, so that the timed steps are all plain steps
        sol.step(st, recorder=rec)  # compile / load
        if capture:
            sol.capture(st, rec)
        t_reorder = None
        if every and order in ("reordered", "checkpoint+sorted"):
            sol._reorder_launches(st)  # compile, and sort the scrambled slots by cell
            t_reorder = _seconds_per_call(lambda: sol._reorder_launches(st), 5, device)
        sol.step(st, recorder=rec)
        dt_step = _seconds_per_call(lambda: sol.step(st, recorder=rec), steps, device)
        prof = kernel_profile(sol, st, device, rec)
        # neighbour statistics and the bare neighbour-count ceiling over the same particles
        cnt = wp.zeros(m.n_total, dtype=int)
        wp.launch(neighbors.count_neighbors, m.n_total, inputs=[m.params, sol.grid.id, st.x, cnt])
        nn = cnt.numpy()
        t_count = _seconds_per_call(lambda: wp.launch(neighbors.count_neighbors, m.n_total,
                                                      inputs=[m.params, sol.grid.id, st.x, cnt]), 20, device)
        mem = None
        if device.startswith("cuda"):
            free, total = wp.get_device(device).free_memory, wp.get_device(device).total_memory
            mem = (total - free) / 2**30
    n = m.n_total
    nf = m.n_fluid
    pairs_step = float(nn[:nf].sum()) * (3 * 4 + 2) + float(nn[nf:].sum()) * 4  # fluid passes ×4 stages + FS/VFS
    ceiling_pairs = float(nn.sum()) / t_count
    # the ceiling expressed as an equivalent step: every neighbour pass of a step at the bare-count rate
    step_ceiling = pairs_step / ceiling_pairs
    r = dict(N=N, device=device, order=order, lanes=sol.lanes, grid=sol.cell_span, n_fluid=nf, n_boundary=m.n_boundary,
             neighbours_mean=float(nn[:nf].mean()), ms_per_step=dt_step * 1e3, particle_steps_per_s=n / dt_step,
             pairs_per_s=pairs_step / dt_step, rhs_evals_per_step=4, bare_count_ms=t_count * 1e3,
             ceiling_pairs_per_s=ceiling_pairs, fraction_of_ceiling=step_ceiling / dt_step, gpu_mem_used_GiB=mem,
             captured=capture, reorder_every=every,
             reorder_ms=t_reorder * 1e3 if t_reorder is not None else None,
             t_over_T=float(st.t.numpy()[0]) / case.motion.period if case.motion.period else None,
             n_free_surface=int(np.count_nonzero(sol.fs.numpy() == 1)),
             n_vicinity=int(np.count_nonzero(sol.fs.numpy() == 2)))
    if prof is not None:
        tot = sum(v for _, v in prof)
        r["profile_ms"] = {k: v for k, v in prof}
        r["profile_total_ms"] = tot
    return r


def _time_steps(sol, st, rec, steps, capture, device):
    """Seconds per step of `sol` on `st` with the recorder `rec` (None: the solver alone), captured or eager."""
    sol.graph = None
    sol.step(st, recorder=rec)  # compile / load
    if capture:
        sol.capture(st, rec)
    sol.step(st, recorder=rec)
    return _seconds_per_call(lambda: sol.step(st, recorder=rec), steps, device)


def _seconds_per_call(fn, reps, device):
    """Wall seconds per call of fn over reps calls, the device synchronised before and after."""
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    wp.synchronize_device(device)
    return (time.perf_counter() - t0) / reps


def bench_batch(N, device, steps, capture, B):
    """ms per batch step and member-steps/s of B members of the heave tank at N (B = 1: one solo run's), with the
    members' recorders (as in a run) and without (the solver alone)."""
    from warpsph.batch import _BatchRecorder, build_batch

    cases = [load_case("heave_tank",
                       overrides={"numerics.N": N, "run.periods": 100.0, "run.seed": 1 + b, "run.lattice_noise": 0.01})
             for b in range(B)]
    with wp.ScopedDevice(device):
        if B == 1:
            m = build_model(cases[0], device)
            rec = Recorder(m, ring_capacity=max(4096, 2 * steps + 10))
        else:
            m, solos = build_batch(cases, device)
            rec = _BatchRecorder([Recorder(s, ring_capacity=max(4096, 2 * steps + 10), member=b)
                                  for b, s in enumerate(solos)])
        st = State(m)
        sol = SolverDeltaLES(m)
        sol.reorder_every = 0
        dt_step = _time_steps(sol, st, rec, steps, capture, device)
        dt_bare = _time_steps(sol, st, None, steps, capture, device)
    return dict(N=N, device=device, B=B, n_fluid_member=m.nf_member, ms_per_step=dt_step * 1e3,
                ms_per_step_no_recorder=dt_bare * 1e3, member_steps_per_s=B / dt_step, captured=capture)


def batch_table(rows):
    """The --batch table: each batch against its members one after another (the B = 1 row of its N)."""
    print("| N | fluid per member | B | ms per batch step | without recorders | member-steps/s | "
          "against solo, one after another |")
    print("|---|---|---|---|---|---|---|")
    solo = {r["N"]: r["member_steps_per_s"] for r in rows if r["B"] == 1}
    for r in rows:
        gain = f"{r['member_steps_per_s'] / solo[r['N']]:.2f}x" if r["N"] in solo else "-"
        print(f"| {r['N']} | {r['n_fluid_member']} | {r['B']} | {r['ms_per_step']:.3f} | "
              f"{r['ms_per_step_no_recorder']:.3f} | {r['member_steps_per_s']:.4g} | {gain} |")


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--N", type=int, nargs="+", default=[50, 100, 200])
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--no-capture", action="store_true")
    p.add_argument("--order", nargs="+", default=["lattice"], choices=["lattice", "scrambled", "reordered"])
    p.add_argument("--checkpoint", nargs="+", default=None, metavar="CKPT",
                   help="benchmark the state of these run checkpoints (RUN.h5.ckpt.npz) instead of the lattice")
    p.add_argument("--lanes", type=int, nargs="+", default=[0],
                   help="threads per particle in the neighbour passes (numerics.neighbour_lanes; 0: auto)")
    p.add_argument("--grid", type=int, nargs="+", default=[0],
                   help="neighbour-grid cells per support (numerics.grid_cells_per_support; 0: auto); a pair of "
                        "lanes 9 with grid > 1 is skipped (the lanes split the unrefined grid)")
    p.add_argument("--profile-top", type=int, default=8, help="kernels listed per size in the profile table")
    p.add_argument("--batch", type=int, nargs="+", default=None, metavar="B",
                   help="time batches of B members (warpsph/batch.py) against the solo run (B = 1)")
    p.add_argument("--json", default=None)
    a = p.parse_args(argv)
    wp.init()
    rows = []
    if a.batch:
        for N in a.N:
            for B in sorted(set([1] + a.batch)):
                rows.append(bench_batch(N, a.device, a.steps, not a.no_capture, B))
                print(json.dumps(rows[-1]), flush=True)
        print(f"\ndevice: {a.device} ({wp.get_device(a.device).name}), warp {wp.__version__}, "
              f"{time.strftime('%Y-%m-%d')}")
        batch_table(rows)
        if a.json:
            with open(a.json, "w") as fh:
                json.dump(rows, fh, indent=1)
        return
    # a checkpoint is timed as saved (the slot order a run has up to reorder_every steps after its last sort) and
    # sorted once more ("checkpoint+sorted"): the difference is what the particle order costs the real run
    jobs = ([(None, o, c) for c in a.checkpoint for o in ("checkpoint", "checkpoint+sorted")] if a.checkpoint
            else [(N, order, None) for N in a.N for order in a.order])
    for N, order, ck in jobs:
        for lanes in a.lanes:
            for grid in a.grid:
                if lanes > 1 and grid > 1:
                    continue
                r = bench_one(N, a.device, a.steps, capture=not a.no_capture, order=order, lanes=lanes,
                              checkpoint=ck, grid=grid)
                rows.append(r)
                print(json.dumps(r), flush=True)
    name = wp.get_device(a.device).name
    print(f"\ndevice: {a.device} ({name}), warp {wp.__version__}, {time.strftime('%Y-%m-%d')}")
    print("| N | order (t/T; FS, vicinity) | lanes | grid m | fluid | wall | nbrs | ms/step | particle-steps/s | pairs/s | bare count ms | ceiling fraction "
          "| reorder ms (per step) | GPU GiB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        mem = f"{r['gpu_mem_used_GiB']:.2f}" if r["gpu_mem_used_GiB"] is not None else "-"
        ro = (f"{r['reorder_ms']:.3f} ({r['reorder_ms'] / r['reorder_every']:.4f})" if r["reorder_ms"] is not None
              else "-")
        where = r["order"] + (f" ({r['t_over_T']:.2f} T; {r['n_free_surface']}, {r['n_vicinity']})"
                              if r["order"].startswith("checkpoint") else "")
        print(f"| {r['N']} | {where} | {r['lanes']} | {r['grid']} | {r['n_fluid']} | {r['n_boundary']} | {r['neighbours_mean']:.1f} | "
              f"{r['ms_per_step']:.3f} | {r['particle_steps_per_s']:.3g} | {r['pairs_per_s']:.3g} | "
              f"{r['bare_count_ms']:.3f} | {r['fraction_of_ceiling']:.2f} | {ro} | {mem} |")
    prof_rows = [r for r in rows if "profile_ms" in r]
    if prof_rows:
        print("\nShare of device time per kernel (one eager step; the captured step's time in brackets)")
        print("| N | order | lanes | grid m | eager kernels ms (captured ms) | top kernels: share |")
        print("|---|---|---|---|---|---|")
        for r in prof_rows:
            tot = r["profile_total_ms"]
            top = ", ".join(f"{k} {v / tot:.0%}" for k, v in list(r["profile_ms"].items())[:a.profile_top])
            print(f"| {r['N']} | {r['order']} | {r['lanes']} | {r['grid']} | {tot:.3f} ({r['ms_per_step']:.3f}) | {top} |")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
