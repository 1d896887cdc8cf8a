"""warpsph export: the XDMF sidecar points at the run file's own datasets; VTK and CSV round-trip the snapshots."""
import base64
import csv
import os
import shutil
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from warpsph.cli import main
from warpsph.export import ExportError, export_csv, export_vtk, export_xdmf

XDMF_TYPES = {("Float", "4"): "f4", ("Float", "8"): "f8", ("Char", "1"): "i1", ("UChar", "1"): "u1",
              ("Int", "4"): "i4", ("Int", "8"): "i8"}


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """ONE tiny run on the CPU (N = 12, 0.1 periods, 3 snapshots), shared by the module."""
    out = str(tmp_path_factory.mktemp("export") / "heave.h5")
    assert main(["run", "heave_tank", "--N", "12", "--periods", "0.1", "--device", "cpu", "--quiet", "--out", out]) == 0
    return out


def frames(run):
    with h5py.File(run, "r") as f:
        fr = {k: f["frames"][k][()] for k in f["frames"]}
        fr["mass"] = f["fluid/mass"][()] if "fluid/mass" in f else None
        return fr, f["boundary/x"][()]


def hdf_items(root):
    for d in root.iter("DataItem"):
        if d.get("Format") == "HDF":
            yield d


def test_xdmf_points_at_existing_datasets(run_file, tmp_path):
    out = tmp_path / "sub" / "heave.xdmf"
    assert main(["export", run_file, "--xdmf", "--out", str(out)]) == 0
    root = ET.parse(out).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    fr, walls = frames(run_file)
    n = fr["t"].shape[0]
    fluid, wgrid = root.find("Domain").findall("Grid")
    assert fluid.get("CollectionType") == "Temporal" and len(fluid) == n
    times = [float(g.find("Time").get("Value")) for g in fluid]
    np.testing.assert_array_equal(times, fr["t"])
    names = {a.get("Name") for a in fluid[0].findall("Attribute")}
    assert names >= {"u", "p", "rho", "muT_mu", "vorticity", "fs"}
    assert fluid[0].find("Topology").get("TopologyType") == "Polyvertex"
    assert wgrid.get("Name") == "walls" and int(wgrid.find("Topology").get("NumberOfElements")) == walls.shape[0]
    items = list(hdf_items(root))
    assert len(items) >= n * (len(names) + 1) + 1
    with h5py.File(run_file, "r") as f:
        for d in items:
            fname, path = d.text.split(":")
            assert os.path.normpath(os.path.join(out.parent, fname)) == os.path.normpath(run_file)
            ds = f[path]  # KeyError: the sidecar names a dataset that is not there
            assert tuple(int(s) for s in d.get("Dimensions").split()) == ds.shape, path
            assert XDMF_TYPES[d.get("NumberType"), d.get("Precision")] == ds.dtype.str[1:], path
    for k, g in enumerate(fluid):  # each snapshot selects its own frame of the datasets
        sel = g.find("Geometry/DataItem/DataItem").text.split()
        assert sel[0] == str(k) and sel[-3:] == ["1", str(fr["x"].shape[1]), "2"]


def read_vtp(path):
    """{name: array} of a VTK XML PolyData file written with inline base64 binary arrays (UInt32 header)."""
    types = {"Float32": "<f4", "Float64": "<f8", "Int8": "i1", "Int32": "<i4", "Int64": "<i8"}
    out = {}
    for d in ET.parse(path).getroot().iter("DataArray"):
        raw = base64.b64decode(d.text)
        nbytes = int(np.frombuffer(raw[:4], "<u4")[0])
        a = np.frombuffer(raw[4:4 + nbytes], types[d.get("type")])
        out[d.get("Name")] = a.reshape(-1, int(d.get("NumberOfComponents"))).squeeze()
    return out


def test_vtk_round_trip(run_file, tmp_path):
    assert main(["export", run_file, "--vtk", str(tmp_path)]) == 0
    fr, walls = frames(run_file)
    pvd = ET.parse(tmp_path / "run.pvd").getroot()
    sets = [d for d in pvd.iter("DataSet") if d.get("part") == "0"]
    assert [float(d.get("timestep")) for d in sets] == list(fr["t"])
    for k, d in enumerate(sets):
        a = read_vtp(tmp_path / d.get("file"))
        np.testing.assert_array_equal(a["Points"][:, :2], fr["x"][k])
        np.testing.assert_array_equal(a["Points"][:, 2], 0.0)
        np.testing.assert_array_equal(a["u"][:, :2], fr["u"][k])
        for name in ("p", "rho", "muT_mu", "vorticity", "fs"):
            np.testing.assert_array_equal(a[name], fr[name][k])
        np.testing.assert_array_equal(a["connectivity"], np.arange(fr["x"].shape[1]))
    np.testing.assert_array_equal(read_vtp(tmp_path / "walls.vtp")["Points"][:, :2], walls)


def test_csv_round_trip(run_file, tmp_path):
    assert main(["export", run_file, "--csv", str(tmp_path)]) == 0
    fr, _ = frames(run_file)
    with open(tmp_path / "frames.csv") as fh:
        index = list(csv.DictReader(fh))
    assert [float(r["t"]) for r in index] == list(fr["t"])
    assert [int(r["step"]) for r in index] == [int(s) for s in fr["step"]]
    for k, r in enumerate(index):
        a = np.genfromtxt(tmp_path / r["file"], delimiter=",", names=True)
        np.testing.assert_array_equal(np.float32(a["x"]), fr["x"][k][:, 0])
        np.testing.assert_array_equal(np.float32(a["y"]), fr["x"][k][:, 1])
        np.testing.assert_array_equal(np.float32(a["v"]), fr["u"][k][:, 1])
        np.testing.assert_array_equal(np.float32(a["p"]), fr["p"][k])
        np.testing.assert_array_equal(a["fs"], fr["fs"][k])
        if fr["mass"] is not None:
            np.testing.assert_array_equal(np.float32(a["mass"]), fr["mass"])
    s = np.genfromtxt(tmp_path / "series.csv", delimiter=",", names=True)
    with h5py.File(run_file, "r") as f:
        np.testing.assert_array_equal(s["E_diss"], f["series/E_diss"][()])
        np.testing.assert_array_equal(s["t"], f["series/t"][()])


def test_bad_input_is_one_line(run_file, tmp_path, capsys):
    txt = tmp_path / "not.h5"
    txt.write_text("hello")
    empty = tmp_path / "empty.h5"
    shutil.copy(run_file, empty)  # a valid run file whose snapshots are cut away
    with h5py.File(empty, "a") as f:
        for d in f["frames"].values():
            d.resize(0, axis=0)
    blocker = tmp_path / "file"
    blocker.write_text("")
    cases = [([str(txt), "--xdmf"], "not an HDF5 file"), ([str(empty), "--csv", str(tmp_path / "c")], "no snapshots"),
             ([str(tmp_path / "missing.h5"), "--xdmf"], "not found"),
             ([run_file, "--vtk", str(blocker / "sub")], "cannot create the output directory"),
             ([run_file], "give at least one of")]
    for argv, msg in cases:
        assert main(["export"] + argv) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
    with pytest.raises(ExportError):
        export_xdmf(str(empty))


def test_vtk_reads_the_exports(run_file, tmp_path):
    """With the vtk package (optional, pip install vtk): VTK's XDMF reader and its .vtp reader see the data."""
    vtk = pytest.importorskip("vtk")
    from vtkmodules.util.numpy_support import vtk_to_numpy

    fr, walls = frames(run_file)
    xdmf = export_xdmf(run_file, tmp_path / "a.xdmf")["out"]
    r = vtk.vtkXdmfReader()
    r.SetFileName(xdmf)
    r.UpdateInformation()
    times = r.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    np.testing.assert_allclose(times, fr["t"])
    r.UpdateTimeStep(times[-1])
    out = r.GetOutputDataObject(0)
    fluid, wall = out.GetBlock(0), out.GetBlock(1)
    np.testing.assert_array_equal(vtk_to_numpy(fluid.GetPoints().GetData())[:, :2], fr["x"][-1])
    np.testing.assert_array_equal(vtk_to_numpy(fluid.GetPointData().GetArray("p")), fr["p"][-1])
    assert wall.GetNumberOfPoints() == walls.shape[0]
    export_vtk(run_file, tmp_path / "vtk")
    p = vtk.vtkXMLPolyDataReader()
    p.SetFileName(str(tmp_path / "vtk" / "fluid_0001.vtp"))
    p.Update()
    o = p.GetOutput()
    assert o.GetNumberOfVerts() == fr["x"].shape[1]
    np.testing.assert_array_equal(vtk_to_numpy(o.GetPointData().GetArray("rho")), fr["rho"][1])


def test_run_file_layout(run_file):
    """Per-particle masses and ids, integer snapshot steps, compressed snapshot datasets."""
    with h5py.File(run_file, "r") as f:
        m, ids = f["fluid/mass"][()], f["fluid/id"][()]
        nf = f.attrs["n_fluid"]
        assert m.shape == ids.shape == (nf,) and m.dtype == np.float32 and ids.dtype.kind == "i"
        np.testing.assert_array_equal(ids, np.arange(nf))
        assert m.min() > 0 and float(m.sum()) == pytest.approx(float(f.attrs["mass"]), rel=1e-6)
        vol = m / f["frames/rho"][0]  # m = ρ_init ΔxΔy, particle by particle: the volumes at t = 0 are one lattice cell
        np.testing.assert_allclose(vol, np.median(vol), rtol=1e-4)
        step = f["frames/step"]
        assert step.dtype.kind == "i"
        ser_t, ser_step = f["series/t"][()], f["series/step"][()]
        for t, s in zip(f["frames/t"][()], step[()]):  # a snapshot is the state at the start of its step
            assert s == int(ser_step[np.argmin(np.abs(ser_t - t))])
        for name in ("x", "u", "p", "fs"):
            assert f["frames"][name].compression == "gzip" and f["frames"][name].shuffle


def test_older_file_without_masses(run_file, tmp_path):
    """A file of the older layout (no /fluid, float steps) still exports, without the mass column."""
    old = tmp_path / "old.h5"
    with h5py.File(run_file, "r") as src, h5py.File(old, "w") as f:
        for k in ("frames", "series", "boundary", "case_json"):
            src.copy(k, f)
        f.attrs.update(src.attrs)
        del f["frames/step"]
        f["frames/step"] = src["frames/step"][()].astype(np.float64)
    export_csv(str(old), tmp_path / "c")
    assert "mass" not in open(tmp_path / "c" / "fluid_0000.csv").readline()
    root = ET.parse(export_xdmf(str(old))["out"]).getroot()
    assert "mass" not in {a.get("Name") for a in root.iter("Attribute")}
