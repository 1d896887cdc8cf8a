"""The validation scripts (validation/*/) find their case and run: each at a toy size for a few steps on the CPU,
so a moved script or a renamed key fails here and not on the GPU machine. Their numbers are checked in the
validation runs themselves (docs/validation.md)."""
import json
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def _script(*parts):
    return [sys.executable, os.path.join(ROOT, "validation", *parts)]


def _run(cmd, tmp_path):
    env = {**os.environ, "PYTHONPATH": ROOT}
    return subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)


def test_heave_validation_runs_and_writes_its_analysis(tmp_path):
    out = tmp_path / "out"  # not there yet: the script creates it
    r = _run(_script("heave", "heave_validation.py") + ["--N", "8", "--periods", "0.005", "--device", "cpu",
                                                        "--out", str(out)], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "# heave_N8: complete" in r.stdout
    an = json.loads((out / "heave_N8_analysis.json").read_text())
    assert an["run_status"] == "complete"


def test_heave_validation_bad_key_is_one_line(tmp_path):
    r = _run(_script("heave", "heave_validation.py") + ["--N", "8", "--periods", "0.005", "--device", "cpu",
                                                        "--set", "numerics.C_S=-1", "--out", str(tmp_path)], tmp_path)
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == ["heave_validation.py: numerics.C_S = -1: must be a number >= 0"]


def test_c_delta_study_runs_a_variant(tmp_path):
    r = _run(_script("c_delta", "c_delta_study.py") + ["--N", "8", "--periods", "0.005", "--device", "cpu",
                                                       "--out", str(tmp_path), "--variants", "heave-1.08"], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "| heave-1.08 | complete |" in r.stdout


def test_shifting_variants_table_without_run_files_says_so(tmp_path):
    r = _run(_script("shifting_variants", "shifting_variants.py") + ["table", str(tmp_path)], tmp_path)
    assert r.returncode == 1 and "no variant's run file" in r.stderr


def test_shifting_variants_run_writes_what_table_reads(tmp_path):
    out = str(tmp_path / "out")
    r = _run(_script("shifting_variants", "shifting_variants.py") + ["run", "--N", "8", "--periods", "0.005",
                                                                     "--device", "cpu", "--only", "shifting_off",
                                                                     "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    t = _run(_script("shifting_variants", "shifting_variants.py") + ["table", out], tmp_path)
    assert t.returncode == 0 and "| shifting_off |" in t.stdout, t.stderr[-2000:]
