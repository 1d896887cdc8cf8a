"""Batched members (warpsph/batch.py): B members stepped together write the run files of their solo runs, bit for
bit; a failing member stops alone; a killed batch resumes per member."""
import os

import h5py
import numpy as np
import pytest

from warpsph.batch import BatchError, BatchSimulation, build_batch, check_members
from warpsph.simulation import Simulation

SEEDS = (1, 2, 3)


def _member(heave_case, seed, **ov):
    # reorder_every = 5: the member-major sort by cell runs a few times in the ~27 steps; cfl_a = 0.02: the
    # acceleration bound of Δt is active at some steps of some members (seeds 2, 3), so the members' Δt
    # sequences and step counts differ (seed 2: 29 steps, the others 27)
    return heave_case(**{"numerics.N": 8, "run.periods": 0.05, "run.seed": seed, "run.lattice_noise": 0.02,
                         "output.snapshot_every": 0.02, "numerics.reorder_every": 5, "numerics.cfl_a": 0.02, **ov})


def _datasets(path):
    with h5py.File(path, "r") as f:
        out = {f"{g}/{k}": f[g][k][()] for g in ("series", "frames") for k in f[g]}
        return out, f.attrs["status"]


def _differing(a, b):
    """What of run file a differs from b's: every object's name, every dataset (NaN-aware, exact) and every
    attribute but the run's identity (run_id)."""
    out = []
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        na, nb = [], []
        fa.visit(na.append)
        fb.visit(nb.append)
        if na != nb:
            return [f"objects {sorted(set(na) ^ set(nb))}"]
        for name in [""] + na:
            oa, ob = (fa[name], fb[name]) if name else (fa, fb)
            keys = (set(oa.attrs) | set(ob.attrs)) - {"run_id"}
            out += [f"{name}@{k}" for k in keys if k not in oa.attrs or k not in ob.attrs
                    or not np.array_equal(oa.attrs[k], ob.attrs[k])]
            if isinstance(oa, h5py.Dataset):
                x, y = np.asarray(oa[()]), np.asarray(ob[()])
                same = np.array_equal(x, y, equal_nan=x.dtype.kind == "f") if x.shape == y.shape else False
                if not same:
                    out.append(name)
    return out


@pytest.fixture(scope="module")
def solo_runs(heave_case, tmp_path_factory):
    d = tmp_path_factory.mktemp("solo")
    paths = []
    for s in SEEDS:
        p = str(d / f"solo_{s}.h5")
        Simulation(_member(heave_case, s), out=p, device="cpu", quiet=True).run()
        paths.append(p)
    return paths


def _batch(heave_case, d, **kw):
    outs = [str(d / f"member_{s}.h5") for s in SEEDS]
    return BatchSimulation([_member(heave_case, s) for s in SEEDS], outs, device="cpu", **kw), outs


def test_batch_equals_solo_runs(heave_case, solo_runs, tmp_path):
    """Each member's series and snapshots equal its solo run's exactly (grouped neighbour queries in index order,
    member-ordered reductions); the members differ from one another (their seeds)."""
    sim, outs = _batch(heave_case, tmp_path)
    res = sim.run()
    assert [r["status"] for r in res] == ["complete"] * 3
    for out, solo in zip(outs, solo_runs):
        assert _differing(solo, out) == []
        assert _datasets(out)[1] == "complete"
    e = [_datasets(p)[0]["series/E_K"] for p in solo_runs]
    assert not np.array_equal(e[0][:20], e[1][:20]) and not np.array_equal(e[1][:20], e[2][:20])
    assert len(e[1]) != len(e[0])  # per-member Δt: member 1 ends on another step count
    assert len(_datasets(outs[0])[0]["frames/t"]) >= 2


def test_member_files_analyze_plot_replay(heave_case, solo_runs, tmp_path):
    """A member's file is a run file like its solo run's: warpsph analyze gives the solo result, plot draws it,
    replay converts it."""
    from warpsph.analysis import analyze_file
    from warpsph.cli import main

    sim, outs = _batch(heave_case, tmp_path)
    sim.run()
    r, ref = analyze_file(outs[1]), analyze_file(solo_runs[1])
    assert r["meta"]["status"] == "complete"
    for k in ("closure", "regression_full", "dt_bounds", "weak_compressibility", "split"):
        assert r[k] == ref[k], k
    pytest.importorskip("matplotlib")
    assert main(["plot", outs[1], "--figure", "ediss", "--out", str(tmp_path / "e.png")]) == 0
    assert os.path.getsize(tmp_path / "e.png") > 0
    pytest.importorskip("rerun")
    assert main(["replay", outs[1], "--out", str(tmp_path / "m.rrd")]) == 0
    assert os.path.getsize(tmp_path / "m.rrd") > 0


def test_failing_member_stops_alone(heave_case, solo_runs, tmp_path):
    """A member with a particle outside the tank fails at its first poll, its file closed "failed"; the others
    run on and still equal their solo runs."""
    sim, outs = _batch(heave_case, tmp_path, poll_every=5)
    x = sim.state.x.numpy()
    x[sim.model.nf_member + 3] = (-1.0, 0.1)  # member 1's fourth fluid particle, far beyond the left wall
    sim.state.x.assign(x)
    res = sim.run()
    assert [r["status"] for r in res] == ["complete", "failed", "complete"]
    assert "outside the tank" in res[1]["reason"]
    assert _datasets(outs[1])[1] == "failed"
    steps = sim.state.step.numpy()
    assert steps[1] == 5 < min(steps[0], steps[2])  # frozen at its failure (the first poll): no-ops after it
    for k in (0, 2):
        assert _differing(solo_runs[k], outs[k]) == []


def test_killed_batch_resumes(heave_case, solo_runs, tmp_path):
    """A batch stopped after 10 steps (checkpoints, files "interrupted") and resumed ends with each member's
    solo file."""
    sim, outs = _batch(heave_case, tmp_path, max_steps=10)
    res = sim.run()
    assert [r["status"] for r in res] == ["interrupted"] * 3
    assert all(os.path.exists(o + ".ckpt.npz") for o in outs)
    sim, outs = _batch(heave_case, tmp_path, resume=True)
    res = sim.run()
    assert [r["status"] for r in res] == ["complete"] * 3
    for out, solo in zip(outs, solo_runs):
        assert _differing(solo, out) == []


def test_member_with_a_corrupt_checkpoint_fails_alone(heave_case, solo_runs, tmp_path):
    """Resuming a stopped batch whose member 1 has a corrupt checkpoint: that member fails with its solo run's
    one-line error, the others resume and end with their solo files."""
    sim, outs = _batch(heave_case, tmp_path, max_steps=10)
    sim.run()
    with open(outs[1] + ".ckpt.npz", "r+b") as fh:
        fh.write(b"\0" * 64)
    sim, outs = _batch(heave_case, tmp_path, resume=True)
    res = sim.run()
    assert [r["status"] for r in res] == ["complete", "failed", "complete"]
    assert "checkpoint" in res[1]["reason"] and "\n" not in res[1]["reason"]
    for k in (0, 2):
        assert _differing(solo_runs[k], outs[k]) == []


def test_batch_refuses_what_it_cannot_hold(heave_case, case_file, monkeypatch, tmp_path):
    """Members of different cases, the settling, the tank on a spring, more memory than the device has: one-line
    BatchErrors, before anything is allocated."""
    from warpsph import simulation
    from warpsph.config import load_case

    with pytest.raises(BatchError, match="differs from member 0 in numerics.N"):
        check_members([_member(heave_case, 1), _member(heave_case, 2, **{"numerics.N": 10})])
    with pytest.raises(BatchError, match="settle_time"):
        build_batch([_member(heave_case, 1, **{"run.settle_time": 0.01})] * 2)
    sdof = load_case(case_file("slowd_release"), overrides={"numerics.N": 8})
    with pytest.raises(BatchError, match="'sdof'"):
        check_members([sdof, sdof])
    one = simulation.memory_estimate(_member(heave_case, 1))
    monkeypatch.setattr(simulation, "device_memory", lambda device: 2.5 * one)  # room for 2 members
    with pytest.raises(BatchError, match="a batch of 3 members needs at least"):
        _batch(heave_case, tmp_path)


def test_study_ensemble_batch_resumes_per_member(tmp_path):
    """warpsph study ensemble --batch 3: stopped after 10 steps, the same command resumes each member; each file
    ends equal to its member's solo run (study.run_member)."""
    from warpsph import study
    from warpsph.cli import main

    out = tmp_path / "st"
    args = ["study", "ensemble", "heave_tank", "--N", "8", "--periods", "0.05", "--noise", "0.02", "--device", "cpu",
            "--quiet", "--realisations", "3", "--out", str(out), "--batch", "3"]
    assert main(args + ["--max-steps", "10"]) == 0
    man = study.load_manifest(str(out / study.MANIFEST))
    assert [m["status"] for m in man["members"]] == ["interrupted"] * 3
    assert main(args) == 0
    man = study.load_manifest(str(out / study.MANIFEST))
    assert [m["status"] for m in man["members"]] == ["complete"] * 3 and all(m["resumed"] for m in man["members"])
    _, cases = study.plan_study("ensemble", os.path.join(os.path.dirname(__file__), "..", "cases",
                                                         "heave_tank.toml"), [8], 3, 0.02, periods=0.05)
    for j in range(3):
        ref = str(tmp_path / f"solo_{j}.h5")
        assert study.run_member({"index": j, "path": ref, "case": cases[j], "device": "cpu"})["status"] == "complete"
        assert _differing(ref, str(out / man["members"][j]["file"])) == []
