"""Crash-safe HDF5 output of a run (engineering notes §4): SWMR, every dataset created up front, flushed at
each output cadence, so a killed run leaves every flushed sample readable with ``h5py.File(p, "r", swmr=True)``.

Layout (documented in docs/output.md):
  /            attrs: code, version, status (running|complete|failed|interrupted), status_reason, scheme, N, ...
  /case_json   the validated case, JSON
  /series/<name>   1-D float64, one row per recorded step (see warpsph.budget.SERIES_META), attrs units, description
  /fluid/mass, /fluid/id   per fluid particle, constant (absent in files written before they were added)
  /frames/t, /frames/step (int64), /frames/<field>   snapshots (F, n_fluid[, 2]), deflate-compressed
  /boundary/x  dummy particle positions (static)
"""
from __future__ import annotations

import json
import os

import h5py
import numpy as np

from warpsph.budget import SERIES_META

__all__ = ["RunWriter", "open_run", "FRAME_FIELDS"]

FRAME_FIELDS = {  # name: (trailing shape, dtype, units, description)
    "x": ((2,), "f4", "m", "position (tank frame)"),
    "u": ((2,), "f4", "m/s", "tank-frame velocity û"),
    "p": ((), "f4", "Pa", "pressure"),
    "rho": ((), "f4", "kg/m^3", "density"),
    "muT_mu": ((), "f4", "1", "turbulent / molecular viscosity μ_T/μ"),
    "vorticity": ((), "f4", "1/s", "vorticity ∂v/∂x − ∂u/∂y"),
    "fs": ((), "i1", "1", "free-surface flag: 0 interior, 1 free surface, 2 vicinity"),
}


# One chunk per snapshot, written once: deflate (built into every HDF5, so ParaView reads it, unlike LZF) at level
# 1 after byte shuffling; ~0.6-0.7 of the size for ~20 ms per N = 100 snapshot on a CPU core (docs/performance.md).
FRAME_FILTERS = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
# SWMR needs the 1.10 format at least; HDF5 2.0's own format (h5py's "latest") writes a filtered dataset's layout in
# a version that HDF5 1.14 (VTK, ParaView) cannot read, so the files keep to the 1.14 format.
LIBVER = ("v110", "v114")


def _write_fluid(f, model):
    """/fluid/mass and /fluid/id: constant per fluid particle, in the snapshots' (model) order."""
    nf = model.n_fluid
    g = f.create_group("fluid")
    g.create_dataset("mass", data=model.mass.numpy()[:nf].astype(np.float32)).attrs["units"] = "kg/m"
    g.create_dataset("id", data=np.arange(nf, dtype=np.int32)).attrs["units"] = "1"


def open_run(path):
    """Open a run file for reading, also one left by a killed writer."""
    try:
        return h5py.File(path, "r", swmr=True)
    except OSError:
        return h5py.File(path, "r")


class RunWriter:
    def __init__(self, path, model, case_dict, fields, attrs, resume_counts=None):
        """Create `path` (or, with resume_counts = (n_series, n_frames), reopen it and truncate to them)."""
        self.path = os.fspath(path)
        nf = model.n_fluid
        self.fields = [f for f in fields if f in FRAME_FIELDS]
        if resume_counts is None:
            f = h5py.File(self.path, "w", libver=LIBVER)
            f.attrs.update({k: v for k, v in attrs.items() if v is not None})
            f.attrs["status"] = "running"
            f.attrs["status_reason"] = ""
            f.create_dataset("case_json", data=json.dumps(case_dict))
            b = f.create_group("boundary")
            b.create_dataset("x", data=model.x0[nf:].astype(np.float32))
            s = f.create_group("series")
            for name, (units, desc) in SERIES_META.items():
                d = s.create_dataset(name, (0,), maxshape=(None,), dtype="f8", chunks=(4096,))
                d.attrs["units"] = units
                d.attrs["description"] = desc
            _write_fluid(f, model)
            fr = f.create_group("frames")
            for name, dtype in (("t", "f8"), ("step", "i8")):
                fr.create_dataset(name, (0,), maxshape=(None,), dtype=dtype, chunks=(256,))
            fr["t"].attrs["units"] = "s"
            for name in self.fields:
                shape, dtype, units, desc = FRAME_FIELDS[name]
                d = fr.create_dataset(name, (0, nf) + shape, maxshape=(None, nf) + shape, dtype=dtype,
                                      chunks=(1, nf) + shape, **FRAME_FILTERS)
                d.attrs["units"] = units
                d.attrs["description"] = desc
        else:
            f = h5py.File(self.path, "a", libver=LIBVER)
            ns, nfr = resume_counts
            for d in f["series"].values():
                d.resize(ns, axis=0)
            for d in f["frames"].values():
                d.resize(nfr, axis=0)
            f.attrs["status"] = "running"
            f.attrs["status_reason"] = ""
        self.f = f
        f.flush()
        f.swmr_mode = True

    @property
    def n_series(self):
        return self.f["series/t"].shape[0]

    @property
    def n_frames(self):
        return self.f["frames/t"].shape[0]

    def append_series(self, series: dict):
        g = self.f["series"]
        n = len(series["t"])
        for name in SERIES_META:
            d = g[name]
            k = d.shape[0]
            d.resize(k + n, axis=0)
            d[k:] = series[name]

    def append_frame(self, snap: dict):
        g = self.f["frames"]
        for name in ["t", "step"] + self.fields:
            d = g[name]
            k = d.shape[0]
            d.resize(k + 1, axis=0)
            d[k] = snap[name]

    def set_attrs(self, **kw):
        for k, v in kw.items():
            self.f.attrs[k] = v

    def flush(self):
        self.f.flush()

    def close(self, status=None, reason=""):
        if self.f is None:
            return
        if status is not None:
            self.f.attrs["status"] = status
            self.f.attrs["status_reason"] = reason
        self.f.flush()
        self.f.close()
        self.f = None
