"""warpsph study: Dask and local engines give the same members, an interrupted study resumes without rerunning
finished members, a failed member is reported without stopping the others, the aggregation returns known
statistics, the figures are drawn, bad input is refused before anything is written."""
import json
import os
import sys

import numpy as np
import pytest

from warpsph import study
from warpsph.cli import main
from warpsph.io_hdf5 import open_run

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CASE = os.path.join(ROOT, "cases", "heave_tank.toml")
TINY = ["--N", "15", "--periods", "0.2", "--noise", "0.01", "--device", "cpu", "--quiet"]


def _ens(out, *extra, realisations=3):
    return ["study", "ensemble", "heave_tank", *TINY, "--realisations", str(realisations), "--out", str(out),
            *extra]


def _E(path):
    with open_run(path) as f:
        return f["series/E_diss"][()], f["series/t"][()], dict(f.attrs)


def _json(path):
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


# ---------------------------------------------------------------------------------------------- engines
def test_dask_cluster_matches_local_engine(tmp_path):
    pytest.importorskip("distributed")
    a, b = tmp_path / "local", tmp_path / "dask"
    assert main(_ens(a, "--engine", "local")) == 0
    assert main(_ens(b, "--engine", "dask", "--workers", "2")) == 0
    ra, rb = _json(a / study.RESULTS_JSON), _json(b / study.RESULTS_JSON)
    ga, gb = ra["groups"][0], rb["groups"][0]
    assert ga["n_complete"] == gb["n_complete"] == 3
    for ma, mb in zip(ga["members"], gb["members"]):
        assert ma["index"] == mb["index"] and ma["seed"] == mb["seed"]
        for k in ("rate_over_dP", "rate_W", "one_minus_r2", "E_diss_final", "n_samples"):
            assert ma[k] == mb[k], (ma["index"], k)
    assert ga["average_curve"]["rate_over_dP"] == gb["average_curve"]["rate_over_dP"]
    finals = []
    for j in range(3):
        Ea, ta, at_a = _E(a / f"member_00{j}.h5")
        Eb, tb, at_b = _E(b / f"member_00{j}.h5")
        assert np.array_equal(Ea, Eb) and np.array_equal(ta, tb), j  # bitwise
        assert at_a["status"] == at_b["status"] == "complete"
        assert int(at_b["seed"]) == j and float(at_b["lattice_noise"]) == 0.01
        finals.append(Ea[-1])
    assert len(set(finals)) == 3  # the seeds give different realisations
    mb = _json(b / study.MANIFEST)
    inv = mb["invocations"][-1]
    assert inv["engine"] == "dask" and inv["workers"] == 2 and inv["submitted"] == [0, 1, 2]
    assert mb["status"] == "complete"
    for m in mb["members"]:  # each member ran in a worker process, not here
        assert m["worker"].startswith("tcp://") and m["pid"] != os.getpid() and m["runs"] == 1
    assert {m["seed"] for m in mb["members"]} == {0, 1, 2}
    assert all(m["pid"] == os.getpid() for m in _json(a / study.MANIFEST)["members"])  # local: in this process


def test_existing_cluster_by_scheduler_address(tmp_path):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "st"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                                  resources={"GPU": 1}) as cluster:
        worker = next(iter(cluster.scheduler_info["workers"]))
        rc = main(["study", "ensemble", "heave_tank", "--N", "12", "--periods", "0.05", "--realisations", "2",
                   "--device", "cpu", "--quiet", "--out", str(out), "--scheduler", cluster.scheduler_address])
    assert rc == 0
    man = _json(out / study.MANIFEST)
    assert man["invocations"][-1]["engine"] == "dask"  # --scheduler implies the dask engine
    assert [m["status"] for m in man["members"]] == ["complete", "complete"]
    assert {m["worker"] for m in man["members"]} == {worker}


# ---------------------------------------------------------------------------------------------- resume
def test_interrupted_study_resumes_and_skips_finished_members(tmp_path):
    out = tmp_path / "st"
    manifest, cases = study.plan_study("ensemble", CASE, [15], 3, 0.01, periods=0.2)
    os.makedirs(out)

    def spec(j, path=None, **kw):
        return {"index": j, "path": str(path or out / f"member_00{j}.h5"), "case": cases[j], "device": "cpu", **kw}

    assert study.run_member(spec(0))["status"] == "complete"                 # finished
    r1 = study.run_member(spec(1, max_steps=60))                              # stopped with a checkpoint
    assert r1["status"] == "interrupted" and os.path.exists(out / "member_001.h5.ckpt.npz")
    assert not (out / "member_002.h5").exists()                               # not started
    assert study.member_file_state(str(out / "member_001.h5"), cases[1])[0] == "unfinished"
    m0 = os.stat(out / "member_000.h5").st_mtime_ns

    assert main(_ens(out)) == 0
    man = _json(out / study.MANIFEST)
    assert [m["status"] for m in man["members"]] == ["complete"] * 3
    assert man["members"][0]["runs"] == 0 and not man["members"][0]["resumed"]
    assert man["members"][1]["runs"] == 1 and man["members"][1]["resumed"]
    assert man["members"][2]["runs"] == 1 and not man["members"][2]["resumed"]
    assert man["invocations"][-1]["skipped_complete"] == [0] and man["invocations"][-1]["submitted"] == [1, 2]
    assert os.stat(out / "member_000.h5").st_mtime_ns == m0
    # the resumed member is bit for bit an uninterrupted run
    study.run_member(spec(1, path=tmp_path / "ref1.h5"))
    E1, t1, _ = _E(out / "member_001.h5")
    Er, tr, _ = _E(tmp_path / "ref1.h5")
    assert np.array_equal(E1, Er) and np.array_equal(t1, tr)
    assert _json(out / study.RESULTS_JSON)["groups"][0]["n_complete"] == 3

    # the same command again runs nothing
    mt = [os.stat(out / f"member_00{j}.h5").st_mtime_ns for j in range(3)]
    assert main(_ens(out)) == 0
    assert [os.stat(out / f"member_00{j}.h5").st_mtime_ns for j in range(3)] == mt
    man = _json(out / study.MANIFEST)
    assert man["invocations"][-1]["submitted"] == [] and [m["runs"] for m in man["members"]] == [0, 1, 1]
    # another definition in the same directory is refused (the ensemble may grow, nothing else changes)
    rc = main(["study", "ensemble", "heave_tank", "--N", "15", "--periods", "0.3", "--noise", "0.01",
               "--realisations", "3", "--device", "cpu", "--quiet", "--out", str(out)])
    assert rc == 2


def test_study_from_an_earlier_version_resumes(tmp_path):
    """A study written before a key joined the case format (here numerics.les_artificial_viscosity; left
    at its default) resumes: the manifest's hashes, the member files' cases and the checkpoints lack the key, and
    neither the study nor the run refuses them as another case. Emulated by removing the key from everything the
    first invocation recorded, then running the same command again."""
    import h5py

    out = tmp_path / "st"
    assert main(_ens(out, "--max-steps", "40", realisations=2)) == 0
    mp = out / study.MANIFEST
    man = _json(mp)
    assert [m["status"] for m in man["members"]] == ["interrupted"] * 2

    def old(d):
        d = json.loads(json.dumps(d))
        del d["numerics"]["les_artificial_viscosity"]
        return d

    man["case"]["dict"] = old(man["case"]["dict"])
    _, cases = study.plan_study("ensemble", CASE, [15], 2, 0.01, periods=0.2)
    for m, cd in zip(man["members"], cases):
        m["case_sha256"] = study._case_hash(old(cd))
        f = out / m["file"]
        with h5py.File(f, "r+") as h:
            cj = old(json.loads(h["case_json"][()]))
            del h["case_json"]
            h["case_json"] = json.dumps(cj)
        ck = out / (m["file"] + ".ckpt.npz")
        data = dict(np.load(ck))
        data["case_json"] = np.array(json.dumps(old(json.loads(str(data["case_json"])))))
        for k in ("sha256", "run_id", "digests", "step", "wc", "final"):  # not written by that version
            data.pop(k, None)
        np.savez(ck, **data)
    with open(mp, "w", encoding="utf-8") as fh:
        json.dump(man, fh)
    assert main(_ens(out, realisations=2)) == 0
    man = _json(mp)
    assert [m["status"] for m in man["members"]] == ["complete"] * 2
    assert all(m["resumed"] for m in man["members"])
    # a key that really differs still makes another study
    assert main(_ens(out, "--set", "numerics.les_artificial_viscosity=0.1", "--set", "numerics.scheme=les-sph",
                     realisations=2)) == 2


@pytest.mark.parametrize("engine", ["local", "dask"])
def test_failed_member_is_reported_and_others_complete(tmp_path, engine):
    if engine == "dask":
        pytest.importorskip("distributed")
    out = tmp_path / "st"
    manifest, cases = study.plan_study("ensemble", CASE, [15], 3, 0.01, periods=0.05)
    cases[1] = json.loads(json.dumps(cases[1]))
    cases[1]["numerics"]["N"] = 2  # refused by the case validation inside the member
    man, res = study.run_study(manifest, cases, str(out), engine=engine, device="cpu", quiet=True,
                               workers=2 if engine == "dask" else None, log=lambda m: None)
    st = [m["status"] for m in man["members"]]
    assert st == ["complete", "failed", "complete"]
    assert "numerics.N" in man["members"][1]["error"]
    assert man["status"] == "failed" and res["status"] == "failed"
    assert res["groups"][0]["n_complete"] == 2 and res["groups"][0]["indices"] == [0, 2]
    assert "numerics.N" in (out / study.RESULTS_MD).read_text()


# ---------------------------------------------------------------------------------------------- aggregation
def test_aggregation_of_synthetic_series_gives_known_statistics():
    T, dP, dE = 0.5, 2.0, 3.0
    minus = np.array(study.PAPER_TABLE1["minus_rate_over_dP"])  # Table I's ten rates
    slopes = -minus * dP
    t = np.linspace(0.0, 10 * T, 2001)
    t_other = np.linspace(0.0, 10 * T, 1501)  # one member on another time grid: the interpolated path
    ms = [{"index": j, "t": t_other if j == 3 else t, "E": 0.01 * j + b * (t_other if j == 3 else t)}
          for j, b in enumerate(slopes)]
    res, curves = study.aggregate_series({100: ms}, T, dP, dE)
    g = res["groups"][0]
    assert g["n_complete"] == 10 and not g["grid"]["shared_samples"]
    for m, b in zip(g["members"], slopes):
        assert m["rate_over_dP"] == pytest.approx(b / dP, rel=1e-12)
        assert m["one_minus_r2"] == pytest.approx(0.0, abs=1e-20)
        assert m["per_period"]["mean_over_dP"] == pytest.approx(b / dP, rel=1e-10)
    assert g["rate_mean_over_dP"] == pytest.approx(-2.781, abs=1e-12)
    assert g["rate_std_over_dP"] == pytest.approx(np.std(minus, ddof=1), rel=1e-10)
    assert g["rate_std_over_dP"] == pytest.approx(0.0503, abs=5e-4)  # the paper's σ ≈ 0.05
    assert g["average_curve"]["rate_over_dP"] == pytest.approx(-2.781, rel=1e-10)
    assert g["most_dissipative_member"] == 0 and g["least_dissipative_member"] == 9
    # curves: mean and standard deviation over the members on the common grid, detrended = intercept
    grid = curves["N100_t"]
    Eg = np.vstack([0.01 * j + b * grid for j, b in enumerate(slopes)])
    assert np.allclose(curves["N100_E_mean"], Eg.mean(axis=0), rtol=0, atol=1e-12)
    assert np.allclose(curves["N100_E_std"], Eg.std(axis=0, ddof=1), rtol=0, atol=1e-12)
    assert np.allclose(curves["N100_detrended_members"], 0.01 * np.arange(10)[:, None], atol=1e-12)

    # a fluctuation on top (two impacts per period): rates still found, 1 − R² > 0, the extremes of Fig. 17
    amp = [0.0, 0.02, 0.05]
    ms = [{"index": j, "t": t, "E": -2.8 * dP * t + a * np.cos(4 * np.pi * t / T)} for j, a in enumerate(amp)]
    res, _ = study.aggregate_series({50: ms[:2], 25: ms}, T, dP, dE, kind="convergence")
    assert res["convergence"]["N"] == [25, 50]
    g25 = res["groups"][0]
    assert g25["N"] == 25 and g25["one_minus_r2_min_member"] == 0 and g25["one_minus_r2_max_member"] == 2
    assert g25["rate_mean_over_dP"] == pytest.approx(-2.8, abs=1e-3)
    assert g25["average_curve"]["per_period"]["mean_over_dP"] == pytest.approx(-2.8, abs=1e-6)
    assert g25["members"][2]["one_minus_r2"] > g25["members"][1]["one_minus_r2"] > 0


def test_plot_study_draws_each_figure(tmp_path):
    pytest.importorskip("matplotlib")
    from warpsph.plot_study import FIGURES, plot_study

    T, dP, dE = 0.5, 2.0, 3.0
    t = np.linspace(0.0, 4 * T, 801)
    groups = {N: [{"index": 3 * k + j, "t": t, "E": -(2.5 + 0.1 * k + 0.03 * j) * dP * t
                   + 0.02 * np.cos(4 * np.pi * t / T + j)} for j in range(3)] for k, N in enumerate([25, 50])}
    res, curves = study.aggregate_series(groups, T, dP, dE, kind="convergence")
    res["case"] = "synthetic"
    study.write_results(str(tmp_path), res, curves)
    assert (tmp_path / study.RESULTS_MD).read_text().count("| 25 |") == 1
    for fig in FIGURES:
        out = plot_study(str(tmp_path), fig, str(tmp_path / f"{fig}.png"))
        data = open(out, "rb").read()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, fig
    outs = plot_study(str(tmp_path), "all")
    assert len(outs) == len(FIGURES) and all(os.path.getsize(p) > 5000 for p in outs)
    with pytest.raises(ValueError, match="unknown"):
        plot_study(str(tmp_path), "table_ii")


# ---------------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("args, text", [
    (["--N", "0"], "--N 0: must be a positive integer"),
    (["--N", "-3"], "--N -3: must be a positive integer"),
    (["--realisations", "0"], "--realisations 0: must be an integer >= 1"),
    (["--noise", "0.5"], "--noise 0.5: must be in [0, 0.5)"),
    (["--noise", "-0.01"], "--noise -0.01: must be in [0, 0.5)"),
    (["--noise", "nan"], "--noise nan: must be in [0, 0.5)"),
    (["--noise", "0.3"], "run.lattice_noise = 0.3"),
    (["--engine", "ray"], "--engine 'ray': unknown engine; allowed: local, dask"),
    (["--engine", "dask", "--workers", "0"], "--workers 0: must be an integer >= 1"),
    (["--engine", "local", "--scheduler", "tcp://head:8786"], "only with --engine dask"),
    (["--set", "run.lattice_noise=0.1"], "give it with --noise"),
    (["--batch", "0"], "--batch 0: must be an integer >= 1"),
    (["--engine", "dask", "--batch", "2"], "--batch 2: only with the local engine"),
])
def test_bad_input_is_refused_before_anything_is_written(tmp_path, capsys, args, text):
    out = tmp_path / "st"
    base = ["study", "ensemble", "heave_tank", "--N", "15", "--periods", "0.2", "--device", "cpu", "--quiet",
            "--out", str(out)]
    rc = main(base + args)
    err = capsys.readouterr().err
    assert rc == 2
    assert text in err
    assert not out.exists()


def test_convergence_bad_input(tmp_path, capsys):
    out = tmp_path / "c"
    rc = main(["study", "convergence", "heave_tank", "--N", "25", "25", "--periods", "0.2", "--out", str(out)])
    assert rc == 2 and "N = 25 given more than once" in capsys.readouterr().err and not out.exists()
    rc = main(["study", "convergence", "heave_tank", "--N", "25", "0", "--periods", "0.2", "--out", str(out)])
    assert rc == 2 and "--N 0" in capsys.readouterr().err and not out.exists()
    rc = main(["study", "convergence", "heave_tank", "--N", "25", "50", "--periods", "1", "2", "3", "--out", str(out)])
    assert rc == 2 and "give one value or one per resolution" in capsys.readouterr().err and not out.exists()


def test_missing_dask_gives_install_hint(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = tmp_path / "st"
    rc = main(_ens(out, "--engine", "dask"))
    err = capsys.readouterr().err
    assert rc == 2 and 'pip install "warpsph-slosh[study]"' in err
    assert not out.exists()


def test_markdown_prints_rates_signed_as_analyze():
    """One sign convention: the Markdown prints P̄/ΔP negative, as the JSON and `warpsph analyze` do."""
    T, dP, dE = 0.5, 2.0, 3.0
    t = np.linspace(0.0, 4 * T, 801)
    ms = [{"index": j, "t": t, "E": -(2.7 + 0.1 * j) * dP * t} for j in range(3)]
    res, _ = study.aggregate_series({100: ms}, T, dP, dE)
    res["reference"] = {"paper_table1": study.PAPER_TABLE1}
    md = study.format_markdown(res)
    row = next(line for line in md.splitlines() if line.startswith("| P̄/ΔP |"))
    assert [float(v) for v in row.strip("|").split("|")[1:4]] == pytest.approx([-2.7, -2.8, -2.9], abs=1e-3)
    assert "−P̄" not in md and "P̄/ΔP mean -2.781" in md
