"""What users and machines do to runs: SIGKILL, a full disk, two writers, stale or corrupt checkpoints, corrupt
or foreign files, bad paths and options. Each is resumed bit for bit or refused with one line (no traceback) and
the documented exit code: 0 complete, 1 run failed, 2 usage or input, 3 stopped and resumable, 130 signal before
the first sample."""
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from warpsph.cli import main
from warpsph.io_hdf5 import open_run

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
# checkpoints every 20 steps, snapshots every 0.01 s: 0.2 T is ~205 steps, ~21 frames
RUN = ["heave_tank", "--N", "12", "--periods", "0.2", "--device", "cpu", "--quiet",
       "--set", "output.snapshot_every=0.01", "--set", "output.checkpoint_every_steps=20"]


def _cli(*args, timeout=120, preexec=None):
    """warpsph in a subprocess: (returncode, stderr)."""
    p = subprocess.run([sys.executable, "-m", "warpsph", *args], cwd=ROOT, capture_output=True, text=True,
                       timeout=timeout, preexec_fn=preexec)
    return p.returncode, p.stderr


def _one_line(err):
    lines = [ln for ln in err.splitlines() if ln.strip() and "CUDA" not in ln]
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    return lines[0]


def _contents(path):
    with open_run(path) as f:
        return ({f"{g}/{k}": f[g][k][()] for g in ("series", "frames") for k in f[g]},
                {k: f.attrs[k] for k in f.attrs})


def _assert_same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    """The uninterrupted run: (path, contents, attrs, summary)."""
    d = tmp_path_factory.mktemp("ref")
    out = str(d / "ref.h5")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["run", *RUN, "--out", out, "--json"]) == 0
    data, attrs = _contents(out)
    return out, data, attrs, json.loads(buf.getvalue().strip().splitlines()[-1])


@pytest.fixture(scope="module")
def stopped40(tmp_path_factory):
    """A run stopped after 40 steps (file and checkpoint), to be copied."""
    d = tmp_path_factory.mktemp("stopped")
    out = str(d / "s.h5")
    assert main(["run", *RUN, "--out", out, "--max-steps", "40"]) == 3
    return out


def _copy_run(src, tmp_path, name="c.h5"):
    out = str(tmp_path / name)
    shutil.copy(src, out)
    shutil.copy(src + ".ckpt.npz", out + ".ckpt.npz")
    return out


def _stopped(tmp_path, steps, name="s.h5"):
    out = str(tmp_path / name)
    assert main(["run", *RUN, "--out", out, "--max-steps", str(steps)]) == 3
    return out


def _wait_for_checkpoint(p, out, timeout=60):
    t0 = time.time()
    while not os.path.exists(out + ".ckpt.npz") and time.time() - t0 < timeout and p.poll() is None:
        time.sleep(0.05)
    assert os.path.exists(out + ".ckpt.npz")


# ------------------------------------------------------------------------------------------------ the file
def test_sigkilled_run_resumes_bitwise(tmp_path, ref):
    out = str(tmp_path / "k.h5")
    p = subprocess.Popen([sys.executable, "-m", "warpsph", "run", *RUN, "--out", out], cwd=ROOT,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for_checkpoint(p, out)
    p.send_signal(signal.SIGKILL)
    assert p.wait() == -signal.SIGKILL
    assert _contents(out)[1]["status"] == "running"  # left "open for write" by the killed writer
    assert main(["run", "--resume", out, "--quiet"]) == 0
    data, attrs = _contents(out)
    assert attrs["status"] == "complete"
    _assert_same(data, ref[1])


def _fsize_limit(nbytes):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, resource.RLIM_INFINITY))
    return pre


def test_full_disk_stops_with_a_message_and_resumes_bitwise(tmp_path, ref):
    out = str(tmp_path / "f.h5")
    # full after a few checkpoints, before the end (the series' chunks make most of the file at the first poll)
    limit = (os.path.getsize(_stopped(tmp_path, 40, "s40.h5")) + os.path.getsize(ref[0])) // 2
    rc, err = _cli("run", *RUN, "--out", out, preexec=_fsize_limit(limit))
    assert rc == 3, err
    line = _one_line(err)
    assert "File too large" in line and f"--resume {out}" in line
    rc, err = _cli("run", "--resume", out, "--quiet")  # space is back
    assert rc == 0, err
    data, attrs = _contents(out)
    assert attrs["status"] == "complete"
    _assert_same(data, ref[1])


@pytest.mark.parametrize("extra", [[], ["--overwrite"]])
def test_a_second_writer_of_one_file_is_refused(tmp_path, ref, extra):
    out = str(tmp_path / "same.h5")
    p = subprocess.Popen([sys.executable, "-m", "warpsph", "run", *RUN, "--out", out], cwd=ROOT,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _wait_for_checkpoint(p, out)
    rc, err = _cli("run", *RUN, "--out", out, *extra)
    assert rc == 2
    assert "being written by another warpsph run" in _one_line(err)
    assert p.wait(timeout=120) == 0, p.stderr.read()
    data, attrs = _contents(out)
    assert attrs["status"] == "complete"
    _assert_same(data, ref[1])


def test_checkpoint_must_match_the_file(tmp_path, capsys, stopped40):
    out = _copy_run(stopped40, tmp_path, "s.h5")
    old = str(tmp_path / "old.h5")
    shutil.copy(out, old)
    assert main(["run", "--resume", out, "--quiet", "--max-steps", "40"]) == 3
    # the file of step 40 with the checkpoint of step 80: the rows 41..80 are not in the file
    shutil.copy(out + ".ckpt.npz", old + ".ckpt.npz")
    capsys.readouterr()
    assert main(["run", "--resume", old, "--quiet"]) == 2
    assert "is newer than the file" in capsys.readouterr().err
    # another run's checkpoint (same case, same step counts)
    other = _stopped(tmp_path, 80, "other.h5")
    shutil.copy(other + ".ckpt.npz", out + ".ckpt.npz")
    capsys.readouterr()
    assert main(["run", "--resume", out, "--quiet"]) == 2
    assert "belongs to another run" in capsys.readouterr().err


def test_resume_of_a_complete_run_adds_nothing(tmp_path, capsys, ref):
    out = str(tmp_path / "c.h5")
    shutil.copy(ref[0], out)
    shutil.copy(ref[0] + ".ckpt.npz", out + ".ckpt.npz")
    capsys.readouterr()
    assert main(["run", "--resume", out, "--quiet"]) == 0
    assert "(0 steps" in capsys.readouterr().out
    data, attrs = _contents(out)
    _assert_same(data, ref[1])
    # extended: the final row of the old end is not repeated
    assert main(["run", "--resume", out, "--quiet", "--periods", "0.25"]) == 0
    t = _contents(out)[0]["series/t"]
    assert np.all(np.diff(t) > 0) and len(t) > len(ref[1]["series/t"])


def test_resumed_run_reports_eq4_maxima_of_the_whole_run(tmp_path, capsys, ref):
    out = _stopped(tmp_path, 150)  # after the largest speeds of the first part
    capsys.readouterr()
    assert main(["run", "--resume", out, "--quiet", "--json"]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    attrs = _contents(out)[1]
    for k in ("wc_u_max", "wc_p_max"):
        assert res[k] == ref[3][k] and attrs[k] == ref[2][k], k


# ------------------------------------------------------------------------------------------------ stopping
def test_a_signal_stops_a_run_within_a_step(tmp_path, heave_case):
    """One batch of 10^6 steps (hours at N = 12): SIGTERM stops it at the next step, with a checkpoint."""
    from warpsph.simulation import Simulation

    case = heave_case(**{"numerics.N": 12, "run.periods": 50.0, "output.snapshot_every": 1.0})
    out = tmp_path / "t.h5"
    sim = Simulation(case, out=str(out), device="cpu", quiet=True, poll_every=10**6)
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGTERM))
    t0 = time.time()
    timer.start()
    res = sim.run()
    assert time.time() - t0 < 30.0
    assert res["status"] == "interrupted" and "SIGTERM" in res["reason"] and res["steps"] > 0
    assert os.path.exists(str(out) + ".ckpt.npz")


def test_a_long_cpu_run_is_warned_about(capsys):
    from types import SimpleNamespace

    from warpsph.cli import _warn_cpu_time

    sim = SimpleNamespace(device="cpu", model=SimpleNamespace(n_fluid=338_000, n_boundary=8_000), t_end=1.0,
                          dt_max=1e-5)
    _warn_cpu_time(sim, quiet=True)
    assert "warning: on the CPU this run needs about" in capsys.readouterr().err
    sim.model.n_fluid, sim.model.n_boundary = 500, 300  # 0.11 h by the estimate
    _warn_cpu_time(sim, quiet=True)
    assert capsys.readouterr().err == ""


def test_max_steps_stops_after_exactly_that_many_steps(tmp_path, capsys):
    out = str(tmp_path / "m.h5")
    assert main(["run", *RUN, "--out", out, "--max-steps", "10"]) == 3
    data, attrs = _contents(out)
    assert attrs["status"] == "interrupted"
    assert np.load(out + ".ckpt.npz")["state_step"][0] == 10
    assert data["series/step"][-1] == 9  # rows are the states at the start of steps 0..9


def test_summary_counts_the_steps_that_advanced_the_clock(ref):
    assert ref[3]["steps"] == len(ref[1]["series/t"]) - 1  # the final row is the state at t_end


@pytest.mark.parametrize("delay", [0.3, 1.0, 2.0])
def test_early_ctrl_c_leaves_no_traceback_and_no_running_file(tmp_path, delay):
    out = str(tmp_path / "e.h5")
    p = subprocess.Popen([sys.executable, "-m", "warpsph", "run", *RUN, "--out", out], cwd=ROOT,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=60)[1]
    assert "Traceback" not in err
    assert p.returncode in (3, 130), err
    if p.returncode == 130:
        assert not os.path.exists(out)
    else:
        assert _contents(out)[1]["status"] == "interrupted"


# sitecustomize of the child below: SIGINT at the first Python call in the file WARPSPH_TEST_SIGINT_IN, as a Ctrl-C
# that lands while that module is imported
SIGINT_IN_IMPORT = """
import os, signal, sys
_where = os.environ["WARPSPH_TEST_SIGINT_IN"]
def _profile(frame, event, arg):
    if event == "call" and frame.f_code.co_filename.endswith(_where):
        sys.setprofile(None)
        sys.stderr.write("sigint sent\\n")
        signal.raise_signal(signal.SIGINT)
sys.setprofile(_profile)
"""


@pytest.mark.parametrize("where", ["datetime.py", "h5py/__init__.py", "warp/__init__.py"])
def test_a_ctrl_c_inside_an_import_stops_the_run_without_a_traceback(tmp_path, where):
    """numpy's core imports datetime from C, which turns a KeyboardInterrupt into an ImportError: raised there,
    the Ctrl-C became a traceback (or, where a library catches ImportError, was lost and the run went on)."""
    (tmp_path / "sitecustomize.py").write_text(SIGINT_IN_IMPORT)
    env = dict(os.environ, WARPSPH_TEST_SIGINT_IN=where,
               PYTHONPATH=os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")])))
    out = str(tmp_path / "i.h5")
    p = subprocess.run([sys.executable, "-m", "warpsph", "run", *RUN, "--out", out], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=120)
    assert "sigint sent" in p.stderr, f"{where} was not imported by the run; pick another module"
    assert "Traceback" not in p.stderr, p.stderr
    assert p.returncode == 130, p.stderr
    assert not os.path.exists(out)


def test_a_signal_between_the_open_and_the_first_step_leaves_a_resumable_file(tmp_path, monkeypatch):
    """The window a timed Ctrl-C hits only by chance: the file is open, no step has run. The run takes its first
    step (the sample the budget is referred to), stops as interrupted with a checkpoint, and resumes."""
    from warpsph.simulation import Simulation

    opened = Simulation._start

    def start_then_signal(self):
        ok = opened(self)
        self._handle_signal(signal.SIGINT, None)
        return ok

    monkeypatch.setattr(Simulation, "_start", start_then_signal)
    out = str(tmp_path / "w.h5")
    assert main(["run", *RUN, "--out", out]) == 3
    data, attrs = _contents(out)
    assert attrs["status"] == "interrupted" and data["series/step"][0] == 0
    monkeypatch.setattr(Simulation, "_start", opened)
    assert main(["run", "--resume", out, "--quiet"]) == 0


def test_a_signal_while_the_model_is_built_stops_before_anything_is_written(tmp_path, monkeypatch, capsys):
    """A Ctrl-C while the model is built and Warp loads its kernels is kept for the run, never raised inside
    them (a library that catches it would let the run go on): exit 130, no file."""
    from warpsph import model

    built = model.build_model

    def build_then_signal(*a, **k):
        m = built(*a, **k)
        os.kill(os.getpid(), signal.SIGINT)
        return m

    monkeypatch.setattr(model, "build_model", build_then_signal)
    out = str(tmp_path / "b.h5")
    assert main(["run", *RUN, "--out", out]) == 130
    assert not os.path.exists(out)
    assert "before the run started" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------ failures
def test_failed_health_check_keeps_the_frames_before_it(tmp_path):
    """les-sph at N = 12: a particle crosses the roof at 0.656 T and is back inside by the poll. The snapshots of
    that poll before the failure (0.60 T and 0.65 T) are kept, and the message says what happened. The start is the
    continuous hydrostatics: the failure is one trajectory's, and the discrete-equilibrium start takes another."""
    out = str(tmp_path / "h.h5")
    assert main(["run", "heave_tank", "--N", "12", "--periods", "0.7", "--device", "cpu", "--quiet",
                 "--set", "numerics.scheme=les-sph", "--set", "fluid.initial_pressure=hydrostatic",
                 "--out", out]) == 1
    data, attrs = _contents(out)
    reason = attrs["status_reason"]
    assert attrs["status"] == "failed" and "outside the tank" in reason and "(0 outside)" not in reason
    t_fail = float(reason.split(" at t = ")[1].split()[0])
    t = data["frames/t"]
    snap = float(np.median(np.diff(t)))
    assert np.all(t < t_fail) and t_fail - t[-1] < snap  # the last snapshot before the failure is there


# ------------------------------------------------------------------------------------------------ corrupt input
@pytest.mark.parametrize("how", ["truncate", "zero", "flip", "garbage", "missing"])
def test_corrupt_checkpoint_is_refused(tmp_path, capsys, stopped40, how):
    out = _copy_run(stopped40, tmp_path)
    before = _contents(out)[0]
    ck = out + ".ckpt.npz"
    raw = bytearray(open(ck, "rb").read())
    if how == "truncate":
        raw = raw[: len(raw) // 2]
    elif how == "zero":
        raw = bytearray(len(raw))
    elif how == "flip":
        raw[len(raw) // 3] ^= 0x01
    elif how == "garbage":
        raw = bytearray(b"not a checkpoint\n")
    if how == "missing":
        os.remove(ck)
    else:
        open(ck, "wb").write(raw)
    capsys.readouterr()
    assert main(["run", "--resume", out, "--quiet"]) == 2
    assert "checkpoint" in _one_line(capsys.readouterr().err)
    _assert_same(_contents(out)[0], before)  # nothing written before is lost


@pytest.mark.parametrize("how", ["truncated", "flipped", "text"])
def test_corrupt_run_file_on_resume_is_refused_at_once(tmp_path, capsys, stopped40, how):
    out = _copy_run(stopped40, tmp_path)
    raw = bytearray(open(out, "rb").read())
    if how == "truncated":
        raw = raw[: len(raw) // 2]
    elif how == "flipped":  # bytes of the chunk index and the rows before the checkpoint
        rng = np.random.default_rng(3)
        for k in rng.integers(2048, len(raw) // 2, 64):
            raw[k] ^= 0x10
    else:
        raw = bytearray(b"hello\n")
    open(out, "wb").write(raw)
    capsys.readouterr()
    t0 = time.time()
    assert main(["run", "--resume", out, "--quiet"]) == 2
    assert out in _one_line(capsys.readouterr().err)
    assert time.time() - t0 < 30.0  # at once: no SWMR read retrying past the end


@pytest.mark.parametrize("cmd", [["analyze"], ["replay"], ["plot", "--figure", "ediss"]])
@pytest.mark.parametrize("kind", ["empty", "text", "foreign", "truncated"])
def test_readers_refuse_bad_files_with_one_line(tmp_path, ref, capsys, cmd, kind):
    p = str(tmp_path / f"{kind}.h5")
    if kind == "empty":
        open(p, "wb").close()
    elif kind == "text":
        open(p, "w").write("hello\n")
    elif kind == "foreign":
        import h5py

        with h5py.File(p, "w") as f:
            f["x"] = 1
    else:
        open(p, "wb").write(open(ref[0], "rb").read()[: os.path.getsize(ref[0]) // 2])
    extra = ["--out", str(tmp_path / "x.png")] if cmd[0] == "plot" else ["--out", str(tmp_path / "x.rrd")] \
        if cmd[0] == "replay" else []
    assert main(cmd + [p] + extra) == 2
    err = capsys.readouterr().err
    assert p in _one_line(err)


def test_replay_of_a_file_without_samples_is_refused(tmp_path, capsys, heave_case):
    from warpsph.io_hdf5 import RunWriter
    from warpsph.model import build_model

    case = heave_case(**{"numerics.N": 8})
    p = str(tmp_path / "zero.h5")
    w = RunWriter(p, build_model(case, "cpu"), case.to_dict(), case.output.fields, {"code": "warpsph"})
    w.close("running")
    assert main(["replay", p, "--out", str(tmp_path / "z.rrd")]) == 2
    assert "nothing to replay" in _one_line(capsys.readouterr().err)
    assert not os.path.exists(tmp_path / "z.rrd")


def test_analyze_into_a_closed_pipe_is_quiet(ref):
    p = subprocess.run(f"{sys.executable} -m warpsph analyze {ref[0]} | head -1", shell=True, cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert "Traceback" not in p.stderr and "BrokenPipe" not in p.stderr
    assert p.stdout.count("\n") == 1


def test_analyze_dt_min_skips_the_final_row(ref):
    from warpsph.analysis import analyze_file

    dtb = analyze_file(ref[0])["dt_bounds"]
    assert dtb["dt_min"] == pytest.approx(float(np.min(ref[1]["series/dt"][:-1])), rel=1e-12)
    assert dtb["dt_min"] > 0.0


# ------------------------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("args, text", [
    (["--periods", "1", "--t-end", "1"], "--periods or --t-end, not both"),
    (["--max-steps", "0"], "--max-steps 0: must be >= 1"),
    (["--max-steps", "-5"], "--max-steps -5: must be >= 1"),
    (["--set", "run.t_end=-1"], "run.t_end = -1"),
    (["--set", "run.t_end=nan"], "run.t_end = nan"),
    (["--set", "run.t_end=inf"], "run.t_end = inf"),
    (["--set", "run.seed=99999999999999999999"], "run.seed = 99999999999999999999"),
    (["--rerun", "nodir/x.rrd"], "--rerun: output 'nodir/x.rrd'"),
    (["--set", "fluid.rectangles=[[0, 0, 0.1, 1e-5]]", "--set", "properties.c0=1000"], "GiB on cpu"),
])
def test_bad_options_are_refused_before_any_output(tmp_path, capsys, monkeypatch, args, text):
    monkeypatch.chdir(tmp_path)
    base = RUN if "run.t_end" not in " ".join(args) else [a for a in RUN if a not in ("--periods", "0.2")]
    rc = main(["run", *base, "--out", "o.h5", *args])
    assert rc == 2
    assert text in _one_line(capsys.readouterr().err)
    assert os.listdir(tmp_path) == []


def test_t_end_in_the_case_file_is_validated(tmp_path, capsys, case_file):
    p = tmp_path / "bad.toml"
    p.write_text(open(case_file("hydrostatic_tank")).read().replace("t_end = 5.0", "t_end = -1.0", 1))
    assert main(["run", str(p), "--device", "cpu", "--out", str(tmp_path / "o.h5")]) == 2
    assert "run.t_end = -1.0" in capsys.readouterr().err


def _bad_paths(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    d = tmp_path / "adir"
    d.mkdir()
    return {"missing dir": (str(tmp_path / "nodir" / "o.h5"), [], "does not exist"),
            "under a file": (str(f / "o.h5"), [], "is not a directory"),
            "a directory": (str(d), ["--overwrite"], "is a directory"),
            "long name": (str(tmp_path / ("n" * 250 + ".h5")), [], "name is too long")}


@pytest.mark.parametrize("which", ["missing dir", "under a file", "a directory", "long name", "read-only dir"])
def test_bad_output_paths_are_refused_before_the_model_is_built(tmp_path, capsys, monkeypatch, which):
    import warpsph.simulation as S

    if which == "read-only dir":
        if os.geteuid() == 0:
            pytest.skip("root writes into read-only directories")
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        out, extra, text = str(ro / "o.h5"), [], "is not writable"
    else:
        out, extra, text = _bad_paths(tmp_path)[which]
    monkeypatch.setattr(S.Simulation, "__init__", lambda *a, **k: pytest.fail("the model was built"))
    assert main(["run", *RUN, "--out", out, *extra]) == 2
    assert text in _one_line(capsys.readouterr().err)


@pytest.mark.parametrize("extra, text", [(["--N", "16"], "--N"), (["--out", "x.h5"], "--out"),
                                         (["heave_tank"], "CASE")])
def test_resume_refuses_options_it_would_ignore(tmp_path, capsys, ref, extra, text):
    assert main(["run", "--resume", ref[0], *extra]) == 2
    line = _one_line(capsys.readouterr().err)
    assert text in line and "cannot be used with --resume" in line


def test_non_utf8_case_file_is_named(tmp_path, capsys):
    p = tmp_path / "latin.toml"
    p.write_bytes(b'[case]\nname = "caf\xe9"\n')
    assert main(["run", str(p), "--device", "cpu", "--out", str(tmp_path / "o.h5")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert str(p) in line and "not UTF-8" in line


def test_non_utf8_motion_table_is_named(tmp_path, capsys, case_file):
    csv = tmp_path / "m.csv"
    csv.write_bytes(b"t,y\n0,0\n1,0\xe9\n")
    p = tmp_path / "tab.toml"
    text = open(case_file("hydrostatic_tank")).read()
    p.write_text(text.replace('kind = "none"', f'kind = "table"\ntable = "{csv}"', 1))
    assert main(["run", str(p), "--device", "cpu", "--t-end", "0.1", "--out", str(tmp_path / "o.h5")]) == 2
    err = capsys.readouterr().err
    assert "motion.table" in err and "not UTF-8" in err


def test_dam_break_front_sets_the_c0_floor(case_file):
    """A tank without a period holding a column (fluid.rectangles): U_est = 2 sqrt(g H), Ritter's front, not
    sqrt(2 g H); a flat fill keeps sqrt(2 g H)."""
    from warpsph.config import CaseError, load_case

    col = {"fluid.rectangles": [[0.0, 0.0, 0.04, 0.03]]}  # a 4 cm wide, 3 cm high column in the 10 cm tank
    H, g = 0.03, 9.81
    with pytest.raises(CaseError, match="properties.c0") as e:  # above 10 sqrt(2 g H), below 10 x 2 sqrt(g H)
        load_case(case_file("hydrostatic_tank"), overrides={**col, "properties.c0": 12.0 * (2 * g * H) ** 0.5})
    assert "dam-break front" in str(e.value)
    ok = load_case(case_file("hydrostatic_tank"), overrides={**col, "properties.c0": 20.2 * (g * H) ** 0.5})
    assert ok.fluid.fill_height == H and ok.U_est == pytest.approx(2 * (g * H) ** 0.5, rel=1e-12)
    flat = load_case(case_file("hydrostatic_tank"))
    assert flat.U_est == pytest.approx((2 * g * flat.fluid.fill_height) ** 0.5, rel=1e-12)
