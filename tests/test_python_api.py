"""The documented Python API (docs/python.md): tools/example_api.py runs on a tiny case and prints what it says."""
import os
import re
import subprocess
import sys

import h5py

ROOT = os.path.join(os.path.dirname(__file__), "..")


def test_example_script_runs_a_tiny_case(tmp_path):
    out = tmp_path / "ex"
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "example_api.py"), "--N", "12", "--periods", "0.1",
                        "--device", "cpu", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "shipped case heave_tank:" in p.stdout
    assert re.search(r"run complete: \d+ steps", p.stdout)
    run = out / "heave_tank_N12.h5"
    with h5py.File(run, "r") as f:
        assert f.attrs["status"] == "complete" and f.attrs["N"] == 12
    m = re.search(r"E_diss\(t_end\) = (-?[\d.]+) ΔE; centre of mass at t = [\d.e-]+ s: y_G = ([\d.]+) m", p.stdout)
    assert m and float(m.group(1)) <= 0 and 0 < float(m.group(2)) < 0.03
    assert "== energy closure ==" in p.stdout  # the analysis report
    assert (out / "heave_tank_N12.xdmf").is_file() and (out / "csv" / "series.csv").is_file()


def test_the_case_of_write_a_case_loads(tmp_path):
    """docs/write_a_case.md: its TOML is a valid case with the numbers the page quotes."""
    import pytest

    import warpsph
    from warpsph.config import CaseError

    text = open(os.path.join(ROOT, "docs", "write_a_case.md"), encoding="utf-8").read()
    toml = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    path = tmp_path / "wide_tank.toml"
    path.write_text(toml)
    c = warpsph.load_case(str(path))
    assert (c.name, c.tank.L, c.tank.D, c.numerics.N, c.motion.A) == ("wide_tank", 0.2, 0.08, 40, pytest.approx(0.05))
    assert c.run_end_time == pytest.approx(0.8) and c.c0_min == pytest.approx(22.5369, rel=1e-4)
    with pytest.raises(CaseError, match=r"needs c0 >= 22.54 m/s"):
        warpsph.load_case(str(path), overrides={"properties.c0": 10})
