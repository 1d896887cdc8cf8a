"""The CLI, the run loop and its output file: bad input is refused before anything is written, runs resume bit
for bit, killed runs keep every flushed sample, forced failures stop with the documented message and status."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from warpsph.cli import main
from warpsph.io_hdf5 import RunFileError, open_run

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


@pytest.mark.parametrize("args, field, text", [
    (["--N", "-5"], "numerics.N", "-5"),
    (["--set", "fluid.fill_height=0.07"], "fluid.fill_height", "0.07"),
    (["--set", "numerics.Cdelta=6"], "numerics.Cdelta", "C_delta"),
])
def test_bad_input_is_refused_before_output(tmp_path, capsys, args, field, text):
    out = tmp_path / "run.h5"
    rc = main(["run", "heave_tank", "--device", "cpu", "--out", str(out), "--quiet"] + args)
    err = capsys.readouterr().err
    assert rc == 2
    assert field in err and text in err
    assert not out.exists()


def _small(extra=()):
    return ["run", "heave_tank", "--N", "12", "--device", "cpu", "--quiet", "--set", "output.snapshot_every=0.02"] + \
        list(extra)


def _series(path):
    with open_run(path) as f:
        return {k: f["series"][k][()] for k in f["series"]}, {k: f["frames"][k][()] for k in f["frames"]}, \
            dict(f.attrs)


def test_resume_is_bitwise_identical(tmp_path):
    a = tmp_path / "a.h5"
    b = tmp_path / "b.h5"
    # reorder on both sides of the checkpoint (step 300 = 42·7 + 6); the roof impact (~0.5 T) mixes the order
    ro = ["--set", "numerics.reorder_every=7"]
    assert main(_small(["--periods", "0.6", "--out", str(a)] + ro)) == 0
    # b: stop after 300 steps (checkpoint), then resume to the same end
    assert main(_small(["--periods", "0.6", "--out", str(b), "--max-steps", "300"] + ro)) == 3  # stopped, resumable
    _, _, attrs = _series(b)
    assert attrs["status"] == "interrupted"
    assert main(["run", "--resume", str(b), "--quiet"]) == 0
    sa, fa, at_a = _series(a)
    sb, fb, at_b = _series(b)
    assert at_a["status"] == at_b["status"] == "complete"
    for k in sa:
        assert np.array_equal(sa[k], sb[k], equal_nan=True), k
    for k in fa:
        assert np.array_equal(fa[k], fb[k]), k
    ca = np.load(str(a) + ".ckpt.npz")
    cb = np.load(str(b) + ".ckpt.npz")
    for k in ("state_x", "state_u", "state_rho", "state_mass", "state_pid", "state_t", "state_work"):
        assert np.array_equal(ca[k], cb[k]), k
    assert not np.array_equal(ca["state_pid"], np.arange(ca["state_pid"].size))  # the reordering did happen


def test_pipelined_loop_writes_the_same_run(tmp_path):
    """The pipelined loop (the GPU default: a batch's output is written while the next batch runs) gives the file
    and the state of the plain loop, bit for bit — also when it stops at max_steps with a batch in flight and is
    resumed, and with snapshots every few polls (their slots are read one batch late)."""
    a = tmp_path / "a.h5"
    b = tmp_path / "b.h5"
    # frequent reordering: the batches of the two loops differ in length (the pipelined one polls twice as often
    # when snapshots are dense), so both run different numbers of no-op steps past t_end, where a reordering must
    # not happen (kernels/reorder.py), or the final sample would differ at round-off
    ro = ["--set", "numerics.reorder_every=7"]
    assert main(_small(["--periods", "0.3", "--out", str(a), "--pipeline", "off"] + ro)) == 0
    assert main(_small(["--periods", "0.3", "--out", str(b), "--pipeline", "on", "--max-steps", "150"] + ro)) == 3
    assert _series(b)[2]["status"] == "interrupted"
    assert main(["run", "--resume", str(b), "--quiet", "--pipeline", "on"]) == 0
    sa, fa, at_a = _series(a)
    sb, fb, at_b = _series(b)
    assert at_a["status"] == at_b["status"] == "complete"
    assert len(sa["t"]) > 100 and len(fa["t"]) >= 10
    for k in sa:
        assert np.array_equal(sa[k], sb[k], equal_nan=True), k
    for k in fa:
        assert np.array_equal(fa[k], fb[k]), k
    ca, cb = np.load(str(a) + ".ckpt.npz"), np.load(str(b) + ".ckpt.npz")
    for k in ("state_x", "state_u", "state_rho", "state_t", "state_work"):
        assert np.array_equal(ca[k], cb[k]), k


def test_pipeline_switch_from_the_environment(tmp_path, monkeypatch, heave_case):
    """WARPSPH_PIPELINE=on|off sets the loop where no option reaches (studies); anything else is refused by name."""
    from warpsph.simulation import Simulation
    case = heave_case(**{"numerics.N": 8, "run.periods": 0.01})
    assert Simulation(case, out=str(tmp_path / "a.h5"), device="cpu").pipeline is False  # CPU default: as capture
    monkeypatch.setenv("WARPSPH_PIPELINE", "on")
    assert Simulation(case, out=str(tmp_path / "b.h5"), device="cpu").pipeline is True
    assert Simulation(case, out=str(tmp_path / "c.h5"), device="cpu", pipeline=False).pipeline is False
    monkeypatch.setenv("WARPSPH_PIPELINE", "yes")
    with pytest.raises(ValueError, match="WARPSPH_PIPELINE = 'yes': must be 'on' or 'off'"):
        Simulation(case, out=str(tmp_path / "d.h5"), device="cpu")


def test_sigkill_leaves_readable_file(tmp_path):
    out = tmp_path / "k.h5"
    cmd = [sys.executable, "-m", "warpsph"] + _small(["--periods", "5", "--out", str(out)])
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    n = 0
    while time.time() - t0 < 120:
        time.sleep(0.5)
        if out.exists():
            try:
                with open_run(out) as f:
                    n = f["frames/t"].shape[0]
            except (OSError, RunFileError):  # not yet a complete run file
                n = 0
            if n >= 3:
                break
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert n >= 3
    s, fr, attrs = _series(out)
    assert attrs["status"] == "running"  # killed: never marked complete
    assert fr["t"].shape[0] >= n
    assert fr["x"].shape[0] == fr["t"].shape[0] and np.all(np.isfinite(fr["x"]))
    lens = {len(v) for v in s.values()}
    assert len(lens) == 1 and lens.pop() > 0
    assert np.all(np.diff(s["t"]) > 0)


def test_sigterm_checkpoints_and_resumes(tmp_path):
    out = tmp_path / "s.h5"
    # the tank at rest runs for as long as needed (the heave stops at the first impact, docs/walls.md)
    cmd = [sys.executable, "-m", "warpsph", "run", "hydrostatic_tank", "--N", "12", "--t-end", "5", "--device", "cpu",
           "--quiet", "--out", str(out)]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while time.time() - t0 < 120 and not out.exists():
        time.sleep(0.2)
    time.sleep(4.0)
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=60)
    s1, _, attrs = _series(out)
    assert attrs["status"] == "interrupted" and "SIGTERM" in attrs["status_reason"]
    assert os.path.exists(str(out) + ".ckpt.npz")
    # and the run continues from the checkpoint to its end
    assert main(["run", "--resume", str(out), "--quiet", "--t-end", str(float(s1["t"][-1]) + 0.01)]) == 0
    s2, _, attrs = _series(out)
    assert attrs["status"] == "complete" and s2["t"][-1] > s1["t"][-1]
    assert np.array_equal(s2["t"][: len(s1["t"]) - 1], s1["t"][:-1])


@pytest.mark.parametrize("what, expect", [("nan", "NaN/Inf"), ("escape", "outside the tank")])
def test_forced_failure_stops_with_message(tmp_path, heave_case, what, expect):
    from warpsph.simulation import Simulation, SimulationError

    case = heave_case(**{"numerics.N": 12, "run.periods": 0.2})
    out = tmp_path / f"{what}.h5"
    sim = Simulation(case, out=str(out), device="cpu", quiet=True, poll_every=10)
    x = sim.state.x.numpy()
    u = sim.state.u.numpy()
    if what == "nan":
        u[5] = [np.nan, 0.0]
    else:
        x[5] = [case.tank.L + 0.01, 0.01]  # 1 cm beyond the right wall
    sim.state.x.assign(x)
    sim.state.u.assign(u)
    with pytest.raises(SimulationError, match=expect):
        sim.run()
    with open_run(out) as f:
        assert f.attrs["status"] == "failed"
        assert expect in f.attrs["status_reason"]
        assert "t = " in f.attrs["status_reason"] and "step" in f.attrs["status_reason"]


def test_a_last_step_cut_to_round_off_is_not_a_collapse(tmp_path, case_file):
    """t_end a hair past a multiple of the acoustic step: the last step is cut to ~1e-15 s to land on t_end, which
    the health check must not take for a collapsed time step (the run completes, exit 0)."""
    from warpsph.config import load_case

    case = load_case(case_file("hydrostatic_tank"), overrides={"numerics.N": 8, "run.settle_time": 0.0})
    dtc = case.numerics.cfl_c * case.h / case.properties.c0
    t_end = 12 * dtc * (1 + 1e-12)
    out = tmp_path / "r.h5"
    rc = main(["run", "hydrostatic_tank", "--N", "8", "--t-end", repr(t_end), "--set", "run.settle_time=0",
               "--device", "cpu", "--quiet", "--out", str(out)])
    assert rc == 0
    with open_run(out) as f:
        assert f.attrs["status"] == "complete"
        dt = f["series/dt"][()]
        assert 0 < dt[dt > 0].min() < 1e-9 * dtc  # the cut step is there
