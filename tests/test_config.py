"""Tests of the case format (warpsph/config.py). Fast; no Warp needed."""

import json
import math
import os
import sys
from dataclasses import fields
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from warpsph.config import (  # noqa: E402
    SCHEMA,
    Case,
    CaseError,
    Fluid,
    Motion,
    Numerics,
    Output,
    Properties,
    Run,
    Tank,
    case_from_dict,
    default_dict,
    load_case,
    parse_overrides,
    slab_impact_speed,
)

CASES = ROOT / "cases"
SHIPPED = ["heave_tank", "heave_tank_noslip", "heave_tank_les_sph", "hydrostatic_tank", "free_decay"]


def heave_dict():
    """The paper's case as a dict (all other keys default)."""
    return {"case": {"name": "t"}, "motion": {"kind": "harmonic", "amplitude": 0.1034, "frequency": 7.0}}


def error_of(data, overrides=None, base_dir="."):
    with pytest.raises(CaseError) as ei:
        case_from_dict(data, overrides=overrides, base_dir=base_dir)
    return ei.value


def assert_names(e, field, value_text, allowed_text):
    """.field is `field`; the message names the field, the value and what is allowed."""
    assert e.field == field, (e.field, str(e))
    msg = str(e)
    assert field in msg, msg
    assert value_text in msg, msg
    assert allowed_text in msg, msg
    assert allowed_text in e.allowed or allowed_text in msg


# ---------------------------------------------------------------------------
# shipped cases and derived values
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_cases_load(name):
    case = load_case(CASES / f"{name}.toml")
    assert isinstance(case, Case)
    assert case.name == name
    assert case.run_end_time > 0
    json.dumps(case.to_dict())  # JSON-serialisable
    json.dumps(case.derived())


def test_heave_tank_derived_values():
    case = load_case(CASES / "heave_tank.toml", overrides={"numerics.N": 200})
    assert case.motion.A == pytest.approx(0.1034)
    assert case.motion.amplitude == pytest.approx(0.1034)
    assert case.motion.omega == pytest.approx(14 * math.pi)
    assert case.motion.period == pytest.approx(1 / 7)
    assert case.dE == pytest.approx(6.0861, abs=1e-3)
    assert case.dP == pytest.approx(42.603, abs=1e-2)
    assert case.nx == 667
    assert case.dr == pytest.approx(0.03 / 200)
    assert case.dx == pytest.approx(0.1 / 667)
    assert case.h == pytest.approx(2 * 0.03 / 200)
    assert case.U_max == pytest.approx(4.548, abs=1e-3)
    assert case.amplitude_ratio == pytest.approx(2.068)
    assert case.run_end_time == pytest.approx(2.0 / 7)
    assert case.probe_point == pytest.approx((case.h, 0.06 - case.h))
    # eq. (4) numbers of the spec: v_rel = 0.6695 wA = 3.045 m/s, sqrt(dp/rho) = 2.51 m/s
    assert case.U_est == pytest.approx(0.6695 * case.U_max, rel=1e-3)
    assert math.sqrt(case.dp_max / 1000) == pytest.approx(2.509, abs=1e-3)
    assert case.c0_min == pytest.approx(30.45, abs=0.01)
    # C_delta default is 6 C_S (see docs/c_delta.md)
    assert case.numerics.C_delta == pytest.approx(6 * 0.18)


def test_default_N50_lattice():
    case = load_case(CASES / "heave_tank.toml")
    assert case.numerics.N == 50
    assert case.nx == 167
    assert case.dr == pytest.approx(6e-4)


def test_noslip_differs_only_in_wall():
    a = load_case(CASES / "heave_tank.toml").to_dict()
    b = load_case(CASES / "heave_tank_noslip.toml").to_dict()
    assert b["numerics"]["wall"] == "no-slip" and a["numerics"]["wall"] == "free-slip"
    for d in (a, b):
        d["numerics"].pop("wall")
        d.pop("case")
    assert a == b


def test_les_sph_case_differs_only_in_scheme_artificial_viscosity_smoothing_length_and_eos():
    """The paper's comparison scheme as shipped (Monaghan 1994 + SPS with α = 0.1, h = 1.3Δr and Tait's EOS,
    docs/les_sph.md) runs the same tank, fill, fluid, motion, time-step factors and output as
    heave_tank."""
    a = load_case(CASES / "heave_tank.toml").to_dict()
    b = load_case(CASES / "heave_tank_les_sph.toml").to_dict()
    keys = ("scheme", "les_artificial_viscosity", "h_over_dr", "eos_gamma")
    assert tuple(b["numerics"][k] for k in keys) == ("les-sph", 0.1, 1.3, 7)
    assert tuple(a["numerics"][k] for k in keys) == ("delta-les-sph", 0.0, 2.0, 1)
    for d in (a, b):
        for k in keys:
            d["numerics"].pop(k)
        d.pop("case")
    assert a == b


def test_non_periodic_cases():
    hs = load_case(CASES / "hydrostatic_tank.toml")
    assert hs.motion.kind == "none" and hs.motion.period is None and hs.dP is None
    assert hs.motion.omega == 0.0 and hs.motion.A == 0.0
    assert hs.run.periods is None and hs.run_end_time == pytest.approx(5.0)
    assert hs.snapshot_interval == pytest.approx(0.05)
    assert hs.dE == pytest.approx(1000 * 0.1 * 0.03 * 9.81 * 0.03)
    assert hs.U_max == pytest.approx(math.sqrt(2 * 9.81 * 0.03))
    fd = load_case(CASES / "free_decay.toml")
    assert fd.fluid.surface_mode == 1
    assert fd.fluid.surface_amplitude == pytest.approx(0.005)
    assert fd.fluid.meniscus_height == 0.0


def test_defaults_and_schema_consistency():
    case = case_from_dict({})
    assert case.name == "case"
    assert case.numerics.N == 50 and case.numerics.scheme == "delta-les-sph"
    assert case.output.fields == ("x", "u", "p", "rho", "muT_mu", "vorticity", "fs")
    expected = default_dict()
    expected["case"]["name"] = "case"
    assert case.to_dict() == expected
    # every stored schema key is a dataclass field and vice versa
    derived = {"table_t", "table_y", "table_v", "table_a"}
    for tname, cls in [("tank", Tank), ("fluid", Fluid), ("properties", Properties),
                       ("numerics", Numerics), ("motion", Motion), ("output", Output), ("run", Run)]:
        stored = {k for k, s in SCHEMA[tname].items() if not s.alias}
        assert stored == {f.name for f in fields(cls)} - derived, tname


def test_slab_model():
    w = 14 * math.pi
    assert slab_impact_speed(0.1034, w, 0.03) == pytest.approx(0.6695 * w * 0.1034, rel=1e-3)
    # gap that does not close within one period -> 2 w A
    assert slab_impact_speed(0.001, w, 0.03) == pytest.approx(2 * w * 0.001)


# ---------------------------------------------------------------------------
# bad inputs: one per field class
# ---------------------------------------------------------------------------


def test_unknown_key_with_suggestion():
    e = error_of({"numerics": {"Cdelta": 6.0}})
    assert e.field == "numerics.Cdelta"
    assert "unknown key 'numerics.Cdelta' (did you mean 'numerics.C_delta'?)" in str(e)
    assert "C_delta" in e.allowed


def test_unknown_table_with_suggestion():
    e = error_of({"numeric": {"N": 50}})
    assert e.field == "numeric"
    assert "unknown table [numeric]" in str(e) and "did you mean [numerics]?" in str(e)
    assert "[numerics]" in e.allowed


def test_top_level_key_points_at_table():
    e = error_of({"N": 50})
    assert e.field == "N" and "'numerics.N'" in str(e)


def test_negative_N():
    e = error_of({"numerics": {"N": -5}})
    assert_names(e, "numerics.N", "-5", "an integer >= 4")
    assert str(e).startswith("numerics.N = -5: must be an integer >= 4")
    assert e.value == -5


def test_non_integer_N():
    e = error_of({"numerics": {"N": 50.5}})
    assert_names(e, "numerics.N", "50.5", "an integer")
    assert "got float" in str(e)
    e = error_of({"numerics": {"N": "50"}})
    assert_names(e, "numerics.N", "'50'", "an integer")
    assert "got string" in str(e)


def test_bool_is_not_a_number():
    e = error_of({"properties": {"c0": True}})
    assert_names(e, "properties.c0", "true", "a number > 0")
    assert "got bool" in str(e)
    e = error_of({"numerics": {"N": True}})
    assert_names(e, "numerics.N", "true", "an integer")


def test_int_accepted_where_float_expected():
    case = case_from_dict({"properties": {"c0": 50}})
    assert case.properties.c0 == 50.0 and isinstance(case.properties.c0, float)


def test_fluid_taller_than_tank():
    e = error_of({"fluid": {"fill_height": 0.07}})
    assert_names(e, "fluid.fill_height", "0.07", "< tank.D = 0.06")


def test_rectangle_outside_tank():
    e = error_of({"fluid": {"rectangles": [[0.0, 0.0, 0.05, 0.02], [0.05, 0.0, 0.12, 0.02]]},
                  "motion": {"kind": "none"}, "run": {"t_end": 1.0}})
    assert_names(e, "fluid.rectangles", "[0.05, 0.0, 0.12, 0.02]", "inside the tank [0, 0.1] x [0, 0.06]")
    assert "rectangle 1" in str(e)
    e = error_of({"fluid": {"rectangles": [[0.05, 0.0, 0.01, 0.02]]}})
    assert_names(e, "fluid.rectangles", "0.05", "x0 < x1")


def test_rectangles_ok():
    case = case_from_dict({"fluid": {"rectangles": [[0.0, 0.0, 0.04, 0.03], [0.02, 0.0, 0.06, 0.02]]},
                           "motion": {"kind": "none"}, "run": {"t_end": 0.5}})
    assert case.fluid.fill_height == pytest.approx(0.03)
    assert case.fluid_area == pytest.approx(0.04 * 0.03 + 0.02 * 0.02)
    assert case.fluid.rectangles[0] == (0.0, 0.0, 0.04, 0.03)


def test_bad_scheme():
    e = error_of({"numerics": {"scheme": "delta-sph"}})
    assert_names(e, "numerics.scheme", "'delta-sph'", "one of 'delta-les-sph', 'les-sph'")


def test_bad_grid_cells_per_support():
    e = error_of({"numerics": {"grid_cells_per_support": 4}})
    assert_names(e, "numerics.grid_cells_per_support", "4", "one of 0, 1, 2, 3")
    e = error_of({"numerics": {"grid_cells_per_support": 2, "neighbour_lanes": 9}})  # lanes split a 3 × 3 grid
    assert_names(e, "numerics.grid_cells_per_support", "2", "0 or 1 when numerics.neighbour_lanes = 9")


def test_bad_neighbour_lanes():
    e = error_of({"numerics": {"neighbour_lanes": 4}})
    assert_names(e, "numerics.neighbour_lanes", "4", "one of 0, 1, 9")
    e = error_of({"numerics": {"neighbour_lanes": True}})
    assert_names(e, "numerics.neighbour_lanes", "true", "one of 0, 1, 9")  # TOML spelling of the value


def test_artificial_viscosity_needs_les_sph():
    e = error_of({"numerics": {"les_artificial_viscosity": 0.05}})
    assert_names(e, "numerics.les_artificial_viscosity", "0.05", "0 unless numerics.scheme = 'les-sph'")
    case_from_dict({**heave_dict(), "numerics": {"scheme": "les-sph", "les_artificial_viscosity": 0.05}})


def test_smoothing_length_is_the_classical_schemes_choice_only():
    e = error_of({"numerics": {"h_over_dr": 1.3}})
    assert_names(e, "numerics.h_over_dr", "1.3", "2 unless numerics.scheme = 'les-sph'")
    e = error_of({"numerics": {"scheme": "les-sph", "h_over_dr": 1.0}})
    assert_names(e, "numerics.h_over_dr", "1.0", ">= 1.2 and <= 2")
    c = case_from_dict({**heave_dict(), "numerics": {"scheme": "les-sph", "h_over_dr": 1.3}})
    assert c.h == pytest.approx(1.3 * c.dr)


def test_tait_equation_of_state_is_the_classical_schemes_choice_only():
    e = error_of({"numerics": {"eos_gamma": 7}})
    assert_names(e, "numerics.eos_gamma", "7", "1 unless numerics.scheme = 'les-sph'")
    e = error_of({"numerics": {"scheme": "les-sph", "eos_gamma": 1.4}})
    assert_names(e, "numerics.eos_gamma", "1.4", "an integer")
    e = error_of({"numerics": {"scheme": "les-sph", "eos_gamma": 8}})
    assert_names(e, "numerics.eos_gamma", "8", ">= 1 and <= 7")
    c = case_from_dict({**heave_dict(), "numerics": {"scheme": "les-sph", "eos_gamma": 7}})
    assert c.numerics.eos_gamma == 7


def test_bad_wall():
    e = error_of({"numerics": {"wall": "noslip"}})
    assert_names(e, "numerics.wall", "'noslip'", "one of 'free-slip', 'no-slip'")
    assert "did you mean 'no-slip'?" in str(e)


def test_bad_motion_kind():
    e = error_of({"motion": {"kind": "sinus"}})
    assert_names(e, "motion.kind", "'sinus'", "'harmonic', 'none', 'constant', 'table'")


def test_c0_too_small():
    e = error_of({"properties": {"c0": 20}})
    assert_names(e, "properties.c0", "20", "30.45")
    msg = str(e)
    assert "weak compressibility (eq. 4)" in msg
    assert "c0 >= 30.45 m/s" in msg
    assert "3.045" in msg and "2.509" in msg  # U_est and sqrt(dp_max/rho0)
    assert e.allowed.startswith("a number >= 30.45")


def test_table_csv_non_monotone(tmp_path):
    (tmp_path / "m.csv").write_text("t,y\n0.0,0.0\n0.1,0.01\n0.05,0.02\n0.3,0.03\n0.4,0.0\n")
    e = error_of({"motion": {"kind": "table", "table": "m.csv"}, "run": {"t_end": 0.3}},
                 base_dir=str(tmp_path))
    assert_names(e, "motion.table", "m.csv", "strictly increasing t")
    assert "not strictly increasing" in str(e)


def test_table_csv_other_problems(tmp_path):
    (tmp_path / "short.csv").write_text("t,y\n0,0\n1,0\n2,0\n")
    (tmp_path / "hdr.csv").write_text("time,y\n0,0\n1,0\n2,0\n3,0\n")
    (tmp_path / "late.csv").write_text("t,y\n0.1,0\n1,0\n2,0\n3,0\n")
    for f, note in [("short.csv", "only 3 data rows"), ("hdr.csv", "header"),
                    ("late.csv", "t[0] = 0.1 > 0"), ("missing.csv", "cannot read")]:
        e = error_of({"motion": {"kind": "table", "table": f}, "run": {"t_end": 1.0}},
                     base_dir=str(tmp_path))
        assert e.field == "motion.table" and note in str(e), str(e)
    # the table must cover the run
    (tmp_path / "ok.csv").write_text("t,y\n0,0\n1,0\n2,0\n3,0\n")
    e = error_of({"motion": {"kind": "table", "table": "ok.csv"}, "run": {"t_end": 5.0}},
                 base_dir=str(tmp_path))
    assert e.field == "motion.table" and "ends at t = 3" in str(e)
    e = error_of({"motion": {"kind": "table"}, "run": {"t_end": 1.0}})
    assert e.field == "motion.table" and "required" in str(e)


def test_table_motion(tmp_path):
    import numpy as np
    t = np.linspace(-0.01, 0.5, 400)
    A, w = 0.01, 20.0
    rows = "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(t, -A * np.cos(w * t)))
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mot.csv").write_text("# tank position\nt,y\n" + rows + "\n")
    (tmp_path / "case.toml").write_text(
        '[motion]\nkind = "table"\ntable = "sub/mot.csv"\n[run]\nt_end = 0.4\n')
    case = load_case(tmp_path / "case.toml")
    m = case.motion
    assert case.name == "case" and m.period is None and case.dP is None
    assert os.path.isabs(m.table) and len(m.table_t) == 400
    assert m.table_v[200] == pytest.approx(A * w * math.sin(w * t[200]), rel=1e-3)
    assert m.table_a[200] == pytest.approx(A * w * w * math.cos(w * t[200]), rel=1e-2, abs=1e-3)
    assert float(m.tank_acceleration(t[200])) == pytest.approx(m.table_a[200])
    assert case.U_max >= A * w * 0.99
    # round trip works from another directory (absolute path stored)
    assert case_from_dict(case.to_dict(), base_dir="/") == case


def test_periods_and_t_end_both_given():
    e = error_of({"run": {"periods": 2.0, "t_end": 0.5}})
    assert_names(e, "run.t_end", "0.5", "either run.periods or run.t_end, not both")
    assert "run.periods = 2.0" in str(e)
    case = case_from_dict({"run": {"t_end": 0.5}})
    assert case.run_end_time == 0.5 and case.run.periods is None


def test_amplitude_and_ratio():
    case = case_from_dict({"motion": {"amplitude_ratio": 2.068}})
    assert case.motion.amplitude == pytest.approx(0.1034)
    e = error_of({"motion": {"amplitude_ratio": 2.068, "amplitude": 0.1}})
    assert_names(e, "motion.amplitude_ratio", "2.068", "either motion.amplitude or motion.amplitude_ratio")


def test_periods_refused_without_period():
    e = error_of({"motion": {"kind": "none"}, "run": {"periods": 3.0}})
    assert_names(e, "run.periods", "3.0", "'harmonic'")
    e = error_of({"motion": {"kind": "constant", "acceleration": 200.0}})
    assert e.field == "run.t_end" and "no period" in str(e)


def test_lattice_noise_out_of_range():
    e = error_of({"run": {"lattice_noise": 0.5}})
    assert_names(e, "run.lattice_noise", "0.5", "a number >= 0 and <= 0.2")


def test_bad_output_field_name():
    e = error_of({"output": {"fields": ["x", "velocity"]}})
    assert_names(e, "output.fields", "'velocity'", "'muT_mu'")
    assert "unknown field 'velocity'" in str(e)


def test_bad_device():
    e = error_of({"run": {"device": "gpu"}})
    assert_names(e, "run.device", "'gpu'", "'cuda:K'")
    for ok in ("auto", "cpu", "cuda", "cuda:1"):
        assert case_from_dict({"run": {"device": ok}}).run.device == ok


def test_geometry_checks():
    e = error_of({"fluid": {"meniscus_height": 0.04}})
    assert_names(e, "fluid.meniscus_height", "0.04", "< 0.03")
    e = error_of({"fluid": {"surface_mode": 1, "surface_amplitude": 0.04}})
    assert e.field == "fluid.surface_amplitude"
    e = error_of({"fluid": {"surface_amplitude": 0.004}})
    assert_names(e, "fluid.surface_amplitude", "0.004", "0 when fluid.surface_mode = 0")
    e = error_of({"fluid": {"meniscus_angle_deg": 90}})
    assert_names(e, "fluid.meniscus_angle_deg", "90", "< 90")
    e = error_of({"output": {"probe": [0.2, 0.01]}})
    assert_names(e, "output.probe", "0.2", "inside the tank")


def test_resolution_limit():
    e = error_of({"numerics": {"N": 3200}})
    assert_names(e, "numerics.N", "3200", "<= 2e+07 fluid particles")


def test_several_errors_collected():
    e = error_of({"numerics": {"N": -5, "wall": "sticky"}, "run": {"seed": -1}})
    lines = str(e).splitlines()
    assert len(lines) == 3 and len(e.errors) == 3
    assert e.field == "numerics.N"
    assert {x.field for x in e.errors} == {"numerics.N", "numerics.wall", "run.seed"}


def test_toml_syntax_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[numerics\nN = 5\n")
    with pytest.raises(CaseError) as ei:
        load_case(p)
    assert ei.value.field == "file" and "TOML" in str(ei.value)


# ---------------------------------------------------------------------------
# overrides and round trip
# ---------------------------------------------------------------------------


def test_overrides():
    case = load_case(CASES / "heave_tank.toml", overrides={"numerics.N": 100, "run.periods": 3.0,
                                                           "numerics.wall": "no-slip"})
    assert case.numerics.N == 100 and case.run.periods == 3.0 and case.numerics.wall == "no-slip"
    # t_end override replaces the file's periods instead of conflicting with it
    case = load_case(CASES / "heave_tank.toml", overrides={"run.t_end": 0.1})
    assert case.run_end_time == 0.1 and case.run.periods is None
    # None resets to the default
    case = load_case(CASES / "heave_tank.toml", overrides={"numerics.N": None})
    assert case.numerics.N == 50
    # overrides are validated like the file
    with pytest.raises(CaseError) as ei:
        load_case(CASES / "heave_tank.toml", overrides={"numerics.N": 2})
    assert ei.value.field == "numerics.N"


def test_bad_override_key():
    with pytest.raises(CaseError) as ei:
        load_case(CASES / "heave_tank.toml", overrides={"numerics.Cdelta": 6.0})
    e = ei.value
    assert e.field == "numerics.Cdelta" and "did you mean 'numerics.C_delta'?" in str(e)
    assert "overrides" in str(e)
    with pytest.raises(CaseError) as ei:
        load_case(CASES / "heave_tank.toml", overrides={"numeric.N": 6})
    assert ei.value.field == "numeric.N" and "[numerics]" in str(ei.value)
    with pytest.raises(CaseError) as ei:
        load_case(CASES / "heave_tank.toml", overrides={"N": 6})
    assert ei.value.field == "N"


def test_parse_overrides():
    ov = parse_overrides(["numerics.N=200", "numerics.wall=no-slip", "run.device='cuda:0'",
                          "numerics.shifting=false", "output.probe=[0.01, 0.05]"])
    assert ov == {"numerics.N": 200, "numerics.wall": "no-slip", "run.device": "cuda:0",
                  "numerics.shifting": False, "output.probe": [0.01, 0.05]}
    case = load_case(CASES / "heave_tank.toml", overrides=ov)
    assert case.output.probe == (0.01, 0.05)


@pytest.mark.parametrize("name", SHIPPED)
def test_round_trip(name):
    case = load_case(CASES / f"{name}.toml")
    d = case.to_dict()
    assert case_from_dict(d) == case
    assert case_from_dict(json.loads(json.dumps(d))) == case


def test_round_trip_variants():
    for data in [
        {"motion": {"amplitude_ratio": 1.5}, "run": {"t_end": 0.3}},
        {"fluid": {"rectangles": [[0.0, 0.0, 0.1, 0.02]]}, "output": {"probe": [0.05, 0.05],
                                                                     "fields": ["x", "p"]}},
        {"motion": {"kind": "constant", "acceleration": 200.0}, "run": {"t_end": 0.2}},
    ]:
        case = case_from_dict(data)
        assert case_from_dict(case.to_dict()) == case
    case = load_case(CASES / "heave_tank.toml")
    assert case.with_overrides({"numerics.N": 25}).numerics.N == 25


def test_case_is_frozen():
    case = load_case(CASES / "heave_tank.toml")
    with pytest.raises(Exception):
        case.numerics.N = 10
    hash(case)  # all fields immutable


def test_bad_shifting_cap():
    """β of the shifting cap |δu| ≤ β max_j |u_ij| of (37): 0 would switch the shifting off silently, above 1 the cap
    would allow more than the velocity differences themselves."""
    for v in (0.0, 1.5, -0.25):
        e = error_of({"numerics": {"shifting_cap": v}})
        assert_names(e, "numerics.shifting_cap", repr(v), "> 0 and <= 1")
    assert case_from_dict({"numerics": {"shifting_cap": 0.0625}}).numerics.shifting_cap == 0.0625
