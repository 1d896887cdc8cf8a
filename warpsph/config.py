"""Case format of warpsph: a TOML file -> validated, frozen dataclasses.

A case file has the tables ``[case] [tank] [fluid] [properties] [numerics]
[motion] [output] [run]``; every key is optional and falls back to the
documented default (docs/cases.md).  All validation happens here, before any
computation:

* unknown tables / keys are rejected with the closest valid name;
* each value is type- and range-checked (``bool`` is not a number, an ``int``
  is accepted where a float is expected, never the other way round);
* cross-key checks: geometry (fluid inside the tank, meniscus fits),
  alternative keys (``motion.amplitude`` / ``motion.amplitude_ratio``,
  ``run.periods`` / ``run.t_end``), resolution limits, the motion table, and
  the weak-compressibility requirement (paper eq. 4) on ``properties.c0``.

Errors are collected and raised together as one :class:`CaseError`.

Public API::

    case = load_case("cases/heave_tank.toml", overrides={"numerics.N": 200})
    case = case_from_dict({...}, overrides=None, base_dir=".")
    case.to_dict()                 # plain nested dict of all values
    case.dr, case.nx, case.dx, case.h, case.U_max, case.dE, case.dP,
    case.run_end_time, ...         # derived helpers (see Case)

The schema (``SCHEMA``) is the single source of truth for keys, defaults,
allowed ranges, units and descriptions (the key tables of docs/cases.md are
written from it, warpsph/case_keys.py); the dataclasses below mirror it field
by field.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import json
import math
import numbers
import os
import re

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10 (pyproject allows it): same API
    import tomli as tomllib
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional

import numpy as np

__all__ = [
    "CaseError",
    "Case",
    "Tank",
    "Fluid",
    "Properties",
    "Numerics",
    "Motion",
    "Output",
    "Run",
    "load_case",
    "list_cases",
    "resolve_case",
    "case_from_dict",
    "default_dict",
    "parse_override",
    "parse_overrides",
    "slab_impact_speed",
    "SCHEMA",
    "OUTPUT_FIELDS",
    "NamedValues",
    "MAX_FLUID_PARTICLES",
]

# Names accepted in output.fields (what the snapshot writer knows how to write).
OUTPUT_FIELDS = ("x", "u", "p", "rho", "muT_mu", "vorticity", "fs")

# Resolution limit: estimated number of fluid particles (fluid area / dr^2).
MAX_FLUID_PARTICLES = 2.0e7

# Weak-compressibility factor of paper eq. (4): c0 >= 10 * max(U, sqrt(dp/rho0)).
WC_FACTOR = 10.0


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------


class CaseError(ValueError):
    """Invalid case definition.

    Attributes
    ----------
    field : str
        Dotted name of the offending key (``"numerics.N"``); for several
        errors, the field of the first one.
    value : Any
        The offending value (as given).
    allowed : str
        Human-readable description of what is allowed.
    errors : list[CaseError]
        All individual errors (``[self]`` for a single one).
    """

    def __init__(self, message: str, field: str = "", value: Any = None,
                 allowed: str = "", errors: Optional[list] = None):
        super().__init__(message)
        self.field = field
        self.value = value
        self.allowed = allowed
        self.errors = list(errors) if errors else [self]

    @classmethod
    def combine(cls, errors: list) -> "CaseError":
        if len(errors) == 1:
            return errors[0]
        first = errors[0]
        msg = "\n".join(str(e) for e in errors)
        return cls(msg, first.field, first.value, first.allowed, errors)


def _fmt(v: Any) -> str:
    """Format a value the way it would be written in TOML (for messages)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "(none)"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {_fmt(x)}" for k, x in v.items()) + "}"
    return str(v)


def _g(x: float) -> str:
    """Compact number formatting for derived quantities in messages."""
    return f"{x:.4g}"


def _err(field_: str, value: Any, allowed: str, note: str = "") -> CaseError:
    """Standard message: ``field = value: must be <allowed> [(note)]``."""
    msg = f"{field_} = {_fmt(value)}: must be {allowed}"
    if note:
        msg += f" ({note})"
    return CaseError(msg, field_, value, allowed)


def _alt_err(field_: str, value: Any, other: str, other_value: Any) -> CaseError:
    """Two alternative keys given together."""
    allowed = f"either {other} or {field_}, not both"
    msg = (f"{field_} = {_fmt(value)}: cannot be combined with {other} = {_fmt(other_value)} "
           f"(allowed: {allowed})")
    return CaseError(msg, field_, value, allowed)


def _typename(v: Any) -> str:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, numbers.Integral):
        return "integer"
    if isinstance(v, numbers.Real):
        return "float"
    if isinstance(v, str):
        return "string"
    if isinstance(v, (list, tuple)):
        return "array"
    if isinstance(v, Mapping):
        return "table"
    return type(v).__name__


# ---------------------------------------------------------------------------
# Value converters (one per key type). Each has ``.allowed`` (text) and is
# called with the raw value; it returns the normalised value or raises _Bad.
# ---------------------------------------------------------------------------


class _Bad(Exception):
    """Raised by a converter; the argument is an optional note (e.g. 'got bool')."""


def _is_bool(v: Any) -> bool:
    return isinstance(v, (bool, np.bool_))


class _Num:
    """Real number (or integer with ``integer=True``) with optional bounds."""

    def __init__(self, integer: bool = False, gt=None, ge=None, lt=None, le=None):
        self.integer = integer
        self.gt, self.ge, self.lt, self.le = gt, ge, lt, le
        parts = []
        for op, b in ((">", gt), (">=", ge), ("<", lt), ("<=", le)):
            if b is not None:
                parts.append(f"{op} {b:g}" if isinstance(b, float) else f"{op} {b}")
        kind = "an integer" if integer else "a number"
        self.allowed = kind + (" " + " and ".join(parts) if parts else "")

    def __call__(self, v: Any):
        if _is_bool(v) or not isinstance(v, numbers.Real):
            raise _Bad(f"got {_typename(v)}")
        if self.integer:
            if not isinstance(v, numbers.Integral):
                raise _Bad(f"got {_typename(v)}")
            v = int(v)
        else:
            v = float(v)
            if not math.isfinite(v):
                raise _Bad("not finite")
        if ((self.gt is not None and not v > self.gt)
                or (self.ge is not None and not v >= self.ge)
                or (self.lt is not None and not v < self.lt)
                or (self.le is not None and not v <= self.le)):
            raise _Bad("")
        return v


class _Bool:
    allowed = "true or false"

    def __call__(self, v: Any):
        if not _is_bool(v):
            raise _Bad(f"got {_typename(v)}")
        return bool(v)


class _Enum:
    def __init__(self, *choices: str):
        self.choices = choices
        self.allowed = "one of " + ", ".join(repr(c) for c in choices)

    def __call__(self, v: Any):
        if not isinstance(v, str):
            raise _Bad(f"got {_typename(v)}")
        if v not in self.choices:
            close = difflib.get_close_matches(v.lower(), self.choices, n=1, cutoff=0.6)
            raise _Bad(f"did you mean {close[0]!r}?" if close else "")
        return v


class _IntChoice:
    """An integer from a fixed set."""

    def __init__(self, *choices: int):
        self.choices = choices
        self.allowed = "one of " + ", ".join(str(c) for c in choices)

    def __call__(self, v: Any):
        if _is_bool(v) or not isinstance(v, numbers.Integral):
            raise _Bad(f"got {_typename(v)}")
        if int(v) not in self.choices:
            raise _Bad("")
        return int(v)


class _Str:
    def __init__(self, allowed: str = "a string", pattern: Optional[str] = None):
        self.allowed = allowed
        self.pattern = re.compile(pattern) if pattern else None

    def __call__(self, v: Any):
        if not isinstance(v, str):
            raise _Bad(f"got {_typename(v)}")
        if self.pattern is not None and not self.pattern.fullmatch(v):
            raise _Bad("")
        return v


class _Point:
    """[x, y] pair of finite numbers -> tuple of floats."""

    allowed = "a list [x, y] of 2 numbers (m)"

    def __call__(self, v: Any):
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            raise _Bad(f"got {_typename(v)}" if not isinstance(v, (list, tuple))
                       else f"got {len(v)} elements")
        out = []
        for x in v:
            if _is_bool(x) or not isinstance(x, numbers.Real) or not math.isfinite(float(x)):
                raise _Bad(f"element {_fmt(x)} is not a finite number")
            out.append(float(x))
        return tuple(out)


class _Rects:
    """List of [x0, y0, x1, y1] with x0 < x1, y0 < y1 -> tuple of 4-tuples.

    Bounds against the tank are a cross-key check (needs tank.L, tank.D).
    """

    allowed = "a list of rectangles [x0, y0, x1, y1] (m) with x0 < x1 and y0 < y1"

    def __call__(self, v: Any):
        if not isinstance(v, (list, tuple)):
            raise _Bad(f"got {_typename(v)}")
        out = []
        for k, r in enumerate(v):
            if not isinstance(r, (list, tuple)) or len(r) != 4:
                raise _Bad(f"rectangle {k} is not a list of 4 numbers")
            vals = []
            for x in r:
                if _is_bool(x) or not isinstance(x, numbers.Real) or not math.isfinite(float(x)):
                    raise _Bad(f"rectangle {k} has a non-number element {_fmt(x)}")
                vals.append(float(x))
            x0, y0, x1, y1 = vals
            if not (x0 < x1 and y0 < y1):
                raise _Bad(f"rectangle {k} {_fmt(vals)} has x0 >= x1 or y0 >= y1")
            out.append(tuple(vals))
        return tuple(out)


class _Fields:
    """Subset of OUTPUT_FIELDS, no duplicates -> tuple of str."""

    allowed = "a list of distinct names from " + ", ".join(repr(f) for f in OUTPUT_FIELDS)

    def __call__(self, v: Any):
        if not isinstance(v, (list, tuple)):
            raise _Bad(f"got {_typename(v)}")
        seen = []
        for x in v:
            if not isinstance(x, str):
                raise _Bad(f"element {_fmt(x)} is a {_typename(x)}")
            if x not in OUTPUT_FIELDS:
                close = difflib.get_close_matches(x, OUTPUT_FIELDS, n=1, cutoff=0.6)
                raise _Bad(f"unknown field {x!r}" + (f"; did you mean {close[0]!r}?" if close else ""))
            if x in seen:
                raise _Bad(f"duplicate field {x!r}")
            seen.append(x)
        return tuple(seen)


class NamedValues(tuple):
    """A TOML table {name: value} kept in its order as a tuple of (name, value) pairs (hashable, so a frozen Case
    stays hashable); ``to_dict`` writes it back as the table."""

    def names(self):
        return [k for k, _ in self]

    def values(self):
        return [v for _, v in self]


class _Named:
    """A table {name: value} (TOML: ``{ bottom = [0.05, 0.0025], mid = [0.05, 0.015] }``) of measurement points;
    names are the series' suffixes, so they are identifiers."""

    NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")

    def __init__(self, conv, what, limit=64):
        self.conv = conv
        self.limit = limit
        self.allowed = (f"a table {{name = {what}, ...}} (names: a letter, then letters, digits or '_'; "
                        f"at most {limit} entries)")

    def __call__(self, v: Any):
        if isinstance(v, (list, tuple)) and all(isinstance(x, (list, tuple)) and len(x) == 2
                                                and isinstance(x[0], str) for x in v):
            v = dict(v)  # the (name, value) pairs of a NamedValues
        if not isinstance(v, Mapping):
            raise _Bad(f"got {_typename(v)}")
        if len(v) > self.limit:
            raise _Bad(f"{len(v)} entries")
        out = []
        for name, x in v.items():
            if not isinstance(name, str) or not self.NAME.fullmatch(name):
                raise _Bad(f"name {name!r} is not an identifier")
            try:
                out.append((name, self.conv(x)))
            except _Bad as e:
                raise _Bad(f"{name} = {_fmt(x)}: must be {self.conv.allowed}" + (f", {e}" if str(e) else ""))
        return NamedValues(out)


@dataclass(frozen=True)
class _Key:
    conv: Callable[[Any], Any]
    default: Any
    unit: str = ""
    # Optional keys accept None (e.g. from to_dict / JSON) meaning "not given".
    optional: bool = False
    # Input-only alias (not stored on the dataclass, not written by to_dict).
    alias: bool = False
    # What the key means, one phrase: the description column of docs/cases.md (tools/case_keys.py)
    doc: str = ""

    @property
    def allowed(self) -> str:
        return self.conv.allowed


_POS = _Num(gt=0.0)
_NONNEG = _Num(ge=0.0)
_UNIT = _Num(ge=0.0, le=1.0)

# Table -> key -> spec.  Order here is the order of checks and of to_dict(), and of the key tables of docs/cases.md,
# which tools/case_keys.py writes from the unit, default, allowed values and doc given here.
SCHEMA: dict[str, dict[str, _Key]] = {
    "case": {
        "name": _Key(_Str("a non-empty string without '/' or '\\'", r"[^/\\]+"), None, optional=True,
                     doc='case name, used for output names; none: the file stem (`case_from_dict`: `"case"`)'),
        "description": _Key(_Str(), "", doc="free text"),
    },
    "tank": {
        "L": _Key(_POS, 0.1, "m", doc="tank width (x)"),
        "D": _Key(_POS, 0.06, "m", doc="tank height (y)"),
    },
    "fluid": {
        "fill_height": _Key(_POS, 0.03, "m", doc="still-water depth H, < `tank.D`; also sets the resolution dr = H/N"),
        "rectangles": _Key(_Rects(), (), doc="fluid blocks inside [0, L] x [0, D]; `[]` = flat fill up to "
                                                  "`fill_height` (see Rectangles below)"),
        "meniscus_angle_deg": _Key(_Num(gt=0.0, lt=90.0), 45.0, "deg", doc="contact angle θ of the initial menisci"),
        "meniscus_height": _Key(_NONNEG, 2.08e-3, "m", doc="vertical leg h_m of the meniscus triangle at each side "
                                "wall, < D − H − |a|, its width < L/2 (see Menisci below); 0 = none"),
        "surface_mode": _Key(_Num(integer=True, ge=0), 0, doc="initial surface η(x) = H + a cos(m π x / L); 0 = flat"),
        "surface_amplitude": _Key(_Num(), 0.0, "m", doc="amplitude a of the initial surface mode, with H − |a| > 0 and "
                                  "H + |a| < D; 0 when `surface_mode = 0`"),
        "initial_pressure": _Key(_Enum("equilibrium", "hydrostatic"), "equilibrium", doc="the initial pressure: the "
                                 "scheme's discrete balance at rest, layer by layer below the surface "
                                 "(docs/initial_state.md), or the continuous ρ0 g_eff (η − y)"),
    },
    "properties": {
        "rho0": _Key(_POS, 1000.0, "kg/m^3", doc="reference density"),
        "nu": _Key(_NONNEG, 1.0e-6, "m^2/s", doc="kinematic viscosity (μ = ρ0 ν available as `case.properties.mu`)"),
        "c0": _Key(_POS, 40.0, "m/s", doc="artificial speed of sound, p = c0² (ρ − ρ0); also the "
                                          "weak-compressibility rule below"),
        "g": _Key(_NONNEG, 9.81, "m/s^2", doc="gravity, pointing −y"),
    },
    "numerics": {
        "N": _Key(_Num(integer=True, ge=4, le=3200), 50,
                  doc="particles across the fill height: dr = H/N; also the resolution limits below"),
        "scheme": _Key(_Enum("delta-les-sph", "les-sph"), "delta-les-sph", doc="the paper's δ-LES-SPH (33)–(37) or "
                       "the LES-SPH comparison scheme (Monaghan 1994 + Dalrymple & Rogers 2006, spec §8)"),
        "C_S": _Key(_NONNEG, 0.18, doc="Smagorinsky constant of μ_T = ρ0 (C_S l)² ‖D‖, l = 4 dr"),
        "C_delta": _Key(_NONNEG, 1.08, doc="density-diffusion constant of ν^δ = (C_δ l)² ‖D‖ (see `C_delta` below)"),
        "shifting": _Key(_Bool(), True, doc="particle shifting (37) on/off"),
        "shifting_R": _Key(_NONNEG, 0.2, doc="R of (37)"),
        "shifting_n": _Key(_Num(integer=True, ge=1, le=16), 4, doc="exponent n of (37)"),
        "shifting_cap": _Key(_Num(gt=0.0, le=1.0), 0.5, doc="β of the robustness cap of (37), |δu_i| ≤ β max_j |u_ij| "
                             "(fluid neighbours); the paper's β = 1/2 (see `shifting_cap` below, docs/continuity.md)"),
        "ale_sun2019_term": _Key(_Bool(), True, doc="add the ALE momentum term −ρ_i u_i Σ_j δu_ji·∇W V_j of Sun et "
                                 "al. 2019 (spec §2.6)"),
        "wall_tension": _Key(_Bool(), True, doc="true: fluid–dummy pressure pairs act as printed and may attract "
                             "(walls sustain tension); false: walls never pull (see `wall_tension` below)"),
        "wall_contact": _Key(_Bool(), True, doc="a contact spring a = ω_s²(Δr/4 − d) n_w, ω_s = c0/(2Δr), on fluid "
                             "particles closer than Δr/4 to a wall line (safety net of the dummy walls; its power is "
                             "`P_contact`, part of P_B; docs/walls.md)"),
        "wall_model": _Key(_Enum("adami", "ghost"), "adami", doc="how the wall layers get p, ρ, ũ: `adami` Adami "
                           "et al. 2012 (Shepard mean of the fluid around the dummy + hydrostatic extrapolation); "
                           "`ghost` Marrone et al. 2011 fixed ghosts (first-order MLS at the mirror node, spec §3.2); "
                           "same lattice, same use in the equations (docs/walls.md)"),
        "wall_dummies": _Key(_Enum("all", "wetted"), "all", doc="Adami dummies only: `all` every dummy with its full "
                             "volume; `wetted` each dummy's volume scaled by the fill of the fluid unfolded across the "
                             "walls (see `wall_dummies` below, docs/walls.md)"),
        "shifting_wall_clip": _Key(_Num(ge=0.0, le=8.0), 4.0, "dr", doc="at free-surface and vicinity particles the "
                                   "component of δu that points into a wall closer than this is removed (0: off; "
                                   "interior particles are never clipped; see `shifting_wall_clip` below)"),
        "ale_terms": _Key(_Enum("transport", "none", "pair", "gradient"), "transport", doc="how the shifting "
                          "velocity δu enters the equations (see `ale_terms` below; docs/shifting.md, "
                          "docs/continuity.md)"),
        "ale_free_surface": _Key(_Bool(), True, doc='with `ale_terms = "pair"`: false keeps the ALE terms only for '
                                 "interior particles (fs = 0), dropping them at free-surface and vicinity particles "
                                 "whose kernel support is truncated (diagnostic, docs/walls.md)"),
        "shifting_surface": _Key(_Enum("flagged", "truncated"), "flagged", doc="which particles lose the normal "
                                 "component of δu (see `shifting_surface` below, docs/shifting.md)"),
        "shifting_zone": _Key(_Enum("project", "off"), "project", doc="δu at the free-surface and vicinity "
                              "particles: `project` removes its normal component (the paper), `off` sets it to zero "
                              "(see `shifting_zone` below, docs/shifting.md)"),
        "shifting_truncation": _Key(_Num(gt=0.0, le=1.0), 0.05, doc='τ_t of `shifting_surface = "truncated"`: the '
                                    "|Γ_i| h (0 for a full support, ≈ 0.7 at a flat surface) from which the whole "
                                    "component along Γ_i is removed (docs/shifting.md)"),
        "shifting_truncation_bottom": _Key(_Num(ge=0.0), 0.0, unit="h", doc='with `shifting_surface = "truncated"`, '
                                           "unflagged particles closer than this to the bottom keep the component "
                                           "of δu along Γ_i (the removal ramps in over the next h): the one that "
                                           "fills the voids opening there in tension; 0: off (docs/shifting.md)"),
        "shifting_velocity": _Key(_Enum("case", "local"), "case", doc="the velocity scale U of the coefficient "
                                  "U l of (37): `case` the case's U_max (ωA in the heave; the paper's), `local` U_i = min(U_max, κ max_j "
                                  "|u_ij|) per particle, the flow's own scale, zero where the fluid does not deform "
                                  "(the tank at rest; docs/shifting.md)"),
        "shifting_local_factor": _Key(_Num(gt=0.0, le=1000.0), 30.0, doc='κ of `shifting_velocity = "local"`: '
                                      "U_i = min(U_max, κ max_j |u_ij|) (docs/shifting.md)"),
        "cfl_c": _Key(_POS, 1.5, doc="Δt_c = cfl_c h / c0 (38)"),
        "cfl_v": _Key(_POS, 0.125, doc="Δt_v = cfl_v h² / (ν + ν_T) (38)"),
        "cfl_a": _Key(_POS, 0.5, doc="Δt_a = cfl_a sqrt(h / |a|) (38)"),
        "cfl_delta": _Key(_POS, 0.125, doc='with `delta_bound = "nu_max"`: Δt_δ = cfl_delta h² / max ν^δ (spec §6)'),
        "delta_bound": _Key(_Enum("nu_max", "operator", "off"), "nu_max", doc="the density-diffusion bound Δt_δ "
                            "(see `delta_bound` below, docs/time_step.md)"),
        "cfl_delta_operator": _Key(_Num(gt=0.0, le=1.0), 0.5, doc='the fraction c of RK4\'s limit taken by '
                                   '`delta_bound = "operator"` (measured: the operator alone is stable to 1.65× the '
                                   "bound at c = 1)"),
        "wall": _Key(_Enum("free-slip", "no-slip"), "free-slip", doc="wall condition for the viscous/turbulent terms"),
        "boundary_layers": _Key(_Num(integer=True, ge=4), 4, doc="layers of wall (dummy) particles; the kernel "
                                "support is 2h = 4 dr"),
        "fs_lambda_fs": _Key(_UNIT, 0.2, doc="free-surface detection: λ_min(L) <= this → free surface (Marrone "
                             "2010); < `fs_lambda_interior`"),
        "fs_lambda_interior": _Key(_UNIT, 0.75, doc="λ_min(L) > this → interior; in between the scan-region test "
                                   "decides"),
        "fs_lambda_noshift": _Key(_UNIT, 0.4, doc="λ_min(L) below this → no shifting (splashes, isolated particles)"),
        "fs_scan_radius": _Key(_POS, 1.0, "h", doc="radius of the scan region of the free-surface test, in units of h"),
        "sps_Cs": _Key(_NONNEG, 0.12, doc="Smagorinsky constant of the LES-SPH (SPS) scheme"),
        "sps_CI": _Key(_NONNEG, 0.0066, doc="isotropic (Yoshizawa) constant C_I of the LES-SPH scheme"),
        "les_artificial_viscosity": _Key(_Num(ge=0.0, le=1.0), 0.0, doc="α of Monaghan's artificial viscosity Π_ij "
                                         '= −α c0 μ_ij/ρ̄_ij (approaching pairs), > 0 only with `scheme = "les-sph"`; '
                                         "its work is counted in P_V (see `les_artificial_viscosity` below)"),
        "h_over_dr": _Key(_Num(ge=1.2, le=2.0), 2.0, doc="smoothing length h/Δr (Wendland C2, support 2h); 2 unless "
                          '`scheme = "les-sph"` (see `h_over_dr` below, docs/les_sph.md)'),
        "eos_gamma": _Key(_Num(integer=True, ge=1, le=7), 1, doc="exponent γ of the equation of state p = (ρ0c0²/γ)"
                          '[(ρ/ρ0)^γ − 1]; 1 unless `scheme = "les-sph"` (see `eos_gamma` below, docs/les_sph.md)'),
        "lsingular": _Key(_Num(ge=0.0, lt=1.0), 0.2, doc="λ_min(L) below which the renormalisation L⁻¹ is replaced "
                          "by I"),
        "wall_tolerance": _Key(_Num(gt=0.0, le=4.0), 0.5, doc="health check, in Δr: a fluid particle whose centre is "
                               "farther than this beyond a wall line stops the run (0.5: past the first dummy layer; "
                               "4: past all dummy layers)"),
        "reorder_every": _Key(_Num(integer=True, ge=0), 100, "steps", doc="sort the fluid particles by cell every "
                              "this many steps (0: never) so that neighbour loads stay coalesced (see `reorder_every` "
                              "below, docs/performance.md)"),
        "neighbour_lanes": _Key(_IntChoice(0, 1, 9), 0, doc="threads per particle in the neighbour passes: 1, or 9 "
                                "= one thread per cell of the 3 × 3 cells around the particle; 0 = auto (see "
                                "`neighbour_lanes` below, docs/performance.md)"),
        "grid_cells_per_support": _Key(_IntChoice(0, 1, 2, 3), 0, doc="cells m of the neighbour grid per support "
                                       "radius 2h; 2 and 3 need `neighbour_lanes` 0 or 1; 0 = auto (see "
                                       "`grid_cells_per_support` below, docs/performance.md)"),
    },
    "motion": {
        "kind": _Key(_Enum("harmonic", "none", "constant", "table", "sdof"), "harmonic", doc="type of motion (the "
                     'kinds below); `"sdof"`: the tank on a spring, its motion solved with the fluid (docs/sdof.md)'),
        "amplitude": _Key(_POS, 0.1034, "m", doc="harmonic: A in y = −A cos(ωt)"),
        "amplitude_ratio": _Key(_POS, None, optional=True, alias=True,
                                doc="harmonic: 2A/L, an alternative to `amplitude` (A = ratio·L/2)"),
        "frequency": _Key(_POS, 7.0, "Hz", doc="harmonic: f, ω = 2πf, period T = 1/f"),
        "acceleration": _Key(_Num(), 0.0, "m/s^2", doc="constant: tank acceleration a_tank (y = a t²/2; +y is up)"),
        "table": _Key(_Str("a path to a CSV file (string)", r".+"), None, optional=True,
                      doc="table: y_tank(t) samples (sdof: the base's y_b(t)); the CSV format is below"),
        # kind = "sdof", the tank on a spring (docs/sdof.md); masses and forces per metre of span
        "tank_mass": _Key(_POS, 6.0, "kg/m", doc="sdof: m_t, the dry tank's mass per metre of span"),
        "stiffness": _Key(_POS, None, "N/m per m", optional=True, doc="sdof: k; an alternative to `natural_frequency`"),
        "natural_frequency": _Key(_POS, None, "Hz", optional=True, doc="sdof: f0 of the dry tank, k = m_t (2π f0)²"),
        "damping_ratio": _Key(_NONNEG, None, optional=True,
                              doc="sdof: ζ of the dry tank, c = 2ζ√(k m_t); an alternative to `damping`; none = 0"),
        "damping": _Key(_NONNEG, None, "N s/m per m", optional=True, doc="sdof: c; none = 0"),
        "y0": _Key(_Num(), 0.0, "m", doc="sdof: initial displacement from the static equilibrium of the loaded spring "
                                         "(+y up)"),
        "v0": _Key(_Num(), 0.0, "m/s", doc="sdof: initial velocity"),
        "base": _Key(_Enum("none", "harmonic", "table"), "none", doc="sdof: the base excitation y_b(t), by the law of "
                     "that imposed kind with its keys (`amplitude`, `frequency`; `table`)"),
    },
    "output": {
        "snapshot_every": _Key(_POS, 0.05, "T or s", doc="interval between particle snapshots: in periods if the "
                               "motion has a period, else in seconds (`case.snapshot_interval` is in seconds)"),
        "series_every": _Key(_Num(integer=True, ge=1), 1, "steps",
                             doc="time series (energies, forces, probes) every this many steps"),
        "fields": _Key(_Fields(), OUTPUT_FIELDS, doc="particle fields written in snapshots (the names below)"),
        "probe": _Key(_Point(), None, "m", optional=True, doc="pressure probe, inside [0, L] x [0, D]; none = "
                      "top-left corner (h, D − h) (`case.probe_point`); series `p_probe`"),
        "probes": _Key(_Named(_Point(), "[x, y]"), NamedValues(), "m", doc="named pressure probes inside the tank "
                       "(names of at most 32 characters), series `p_probe_<name>` (the Shepard interpolation of "
                       "`probe`, all in one launch)"),
        "gauges": _Key(_Named(_Num(), "x"), NamedValues(), "m", doc="wave gauges on the vertical lines x = const, "
                       "0 < x < L (tank frame), series `eta_<name>`: the highest y where the kernel fill Σ W V ≥ 1/2 "
                       "(docs/output.md)"),
        "checkpoint_every_steps": _Key(_Num(integer=True, ge=0), 0, "steps",
                                       doc="restart checkpoint every this many steps; 0 = off"),
        "checkpoint_every_seconds": _Key(_NONNEG, 600.0, "s (wall)",
                                         doc="restart checkpoint every this much wall-clock time; 0 = off"),
        "flush_every": _Key(_Num(integer=True, ge=1), 1, "frames", doc="flush the output file every this many "
                            "snapshots"),
    },
    "run": {
        "periods": _Key(_POS, 2.0, "T", optional=True, doc="simulated time in periods; only with a periodic "
                        "(harmonic) motion"),
        "t_end": _Key(_POS, None, "s", optional=True, doc="simulated time in seconds; if given it wins (`periods` "
                      "becomes none)"),
        "device": _Key(_Str("'auto', 'cpu', 'cuda' or 'cuda:K' (K an integer >= 0)",
                            r"auto|cpu|cuda|cuda:\d+"), "auto", doc="Warp device"),
        # stored as an HDF5 int64 attribute
        "seed": _Key(_Num(integer=True, ge=0, le=2**63 - 1), 0, doc="random seed (lattice noise)"),
        "lattice_noise": _Key(_Num(ge=0.0, le=0.2), 0.0, "dr", doc="random displacement of the initial lattice, "
                              "uniform in ±x·dr per component (paper: 0.01)"),
        "settle_time": _Key(_NONNEG, 0.0, "s", doc="before t = 0, run the scheme this long with the tank held at its "
                            "t = 0 acceleration and the velocities damped, then start from rest (see `settle_time` "
                            "below, warpsph/settle.py)"),
    },
}

# Pairs of alternative keys: giving both explicitly is an error; an override
# of one of them removes the other from the file data.
_ALTERNATIVES = {
    "motion.amplitude": "motion.amplitude_ratio",
    "motion.amplitude_ratio": "motion.amplitude",
    "run.periods": "run.t_end",
    "run.t_end": "run.periods",
    "motion.stiffness": "motion.natural_frequency",
    "motion.natural_frequency": "motion.stiffness",
    "motion.damping_ratio": "motion.damping",
    "motion.damping": "motion.damping_ratio",
}


SDOF_KEYS = ("tank_mass", "stiffness", "natural_frequency", "damping_ratio", "damping", "y0", "v0", "base")


def _check_sdof(mo, nu_, given, ok, errors, bad):
    """motion.kind = "sdof": one of stiffness / natural_frequency, at most one of damping_ratio / damping, and
    the numerics whose fluid force is affine in a_tank (the exact coupling of kernels/sdof.py; docs/sdof.md)."""
    for a, b in (("stiffness", "natural_frequency"), ("damping_ratio", "damping")):
        if f"motion.{a}" in given and f"motion.{b}" in given:
            errors.append(_alt_err(f"motion.{b}", mo[b], f"motion.{a}", mo[a]))
            bad.add(f"motion.{b}")
    if not ok("motion.kind") or mo["kind"] != "sdof":
        return
    if ok("motion.stiffness", "motion.natural_frequency") and mo["stiffness"] is None \
            and mo["natural_frequency"] is None:
        errors.append(_err("motion.stiffness", None, "a number > 0 (N/m per m)",
                           "motion.kind = 'sdof' needs motion.stiffness or motion.natural_frequency"))
        bad.add("motion.stiffness")
    for key, need, why in (("scheme", "delta-les-sph", "les-sph's pressure term is not linear in the wall pressure"),
                           ("wall_model", "adami", "the coupling's slope is that of the Adami extrapolation"),
                           ("wall_tension", True, "a pair that drops out makes the wall force not affine in a_tank")):
        if ok(f"numerics.{key}") and nu_[key] != need:
            want = "true" if need is True else repr(need)
            errors.append(_err(f"numerics.{key}", nu_[key], f"{want} when motion.kind = 'sdof' ({why})"))
            bad.add(f"numerics.{key}")
    if ok("numerics.ale_terms") and nu_["ale_terms"] == "gradient":  # ⟨∇ρ⟩ holds the dummies' ρ_w(a)
        errors.append(_err("numerics.ale_terms", "gradient", "'transport', 'none' or 'pair' when motion.kind = "
                           "'sdof' (the gradient form's momentum term depends on a_tank through the wall density)"))
        bad.add("numerics.ale_terms")


def default_dict() -> dict:
    """Nested dict of all documented defaults (as to_dict() would write them)."""
    out = {}
    for t, keys in SCHEMA.items():
        out[t] = {k: _plain(spec.default) for k, spec in keys.items() if not spec.alias}
    return out


def _plain(v: Any) -> Any:
    """Tuples -> lists, recursively, a NamedValues -> its table (JSON / TOML friendly)."""
    if isinstance(v, NamedValues):
        return {k: _plain(x) for k, x in v}
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


# ---------------------------------------------------------------------------
# Dataclasses
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Tank:
    L: float  # width (m)
    D: float  # height (m)


@dataclass(frozen=True)
class Fluid:
    fill_height: float  # H (m); with rectangles: max y1 (info only)
    rectangles: tuple  # ((x0, y0, x1, y1), ...) (m); () = flat fill up to fill_height
    meniscus_angle_deg: float
    meniscus_height: float  # vertical leg of the meniscus triangle (m)
    surface_mode: int  # 0 = flat; m >= 1: eta(x) = H + a cos(m pi x / L)
    surface_amplitude: float  # a (m)
    initial_pressure: str  # "equilibrium": the scheme's discrete balance; "hydrostatic": ρ0 g_eff (η − y)

    @property
    def meniscus_width(self) -> float:
        """Horizontal leg of the meniscus triangle, b = h_m tan(theta) (m).

        theta is the contact angle measured inside the liquid between the wall
        and the free surface, so theta = 45 deg gives a right isosceles triangle.
        """
        return self.meniscus_height * math.tan(math.radians(self.meniscus_angle_deg))


@dataclass(frozen=True)
class Properties:
    rho0: float  # kg/m^3
    nu: float  # m^2/s
    c0: float  # m/s
    g: float  # m/s^2 (magnitude, pointing -y)

    @property
    def mu(self) -> float:
        """Dynamic viscosity rho0*nu (Pa s)."""
        return self.rho0 * self.nu


@dataclass(frozen=True)
class Numerics:
    N: int
    scheme: str
    C_S: float
    C_delta: float
    shifting: bool
    shifting_R: float
    shifting_n: int
    shifting_cap: float
    ale_sun2019_term: bool
    wall_tension: bool
    wall_contact: bool
    wall_model: str
    wall_dummies: str
    shifting_wall_clip: float
    ale_terms: str
    ale_free_surface: bool
    shifting_surface: str
    shifting_zone: str
    shifting_truncation: float
    shifting_truncation_bottom: float
    shifting_velocity: str
    shifting_local_factor: float
    cfl_c: float
    cfl_v: float
    cfl_a: float
    cfl_delta: float
    delta_bound: str
    cfl_delta_operator: float
    wall: str
    boundary_layers: int
    fs_lambda_fs: float
    fs_lambda_interior: float
    fs_lambda_noshift: float
    fs_scan_radius: float
    sps_Cs: float
    sps_CI: float
    lsingular: float
    wall_tolerance: float
    reorder_every: int = 100
    neighbour_lanes: int = 0
    grid_cells_per_support: int = 0
    les_artificial_viscosity: float = 0.0
    h_over_dr: float = 2.0
    eos_gamma: int = 1


@dataclass(frozen=True)
class Motion:
    """Prescribed vertical tank motion y_tank(t)."""

    kind: str  # "harmonic" | "none" | "constant" | "table" | "sdof"
    amplitude: float  # A (m), harmonic: y = -A cos(omega t)
    frequency: float  # f (Hz)
    acceleration: float  # constant tank acceleration (m/s^2)
    table: Optional[str]  # absolute path of the CSV (or None)
    # kind == "sdof" (docs/sdof.md): the base moves by the law of `base` with the keys above
    tank_mass: float = 6.0
    stiffness: Optional[float] = None
    natural_frequency: Optional[float] = None
    damping_ratio: Optional[float] = None
    damping: Optional[float] = None
    y0: float = 0.0
    v0: float = 0.0
    base: str = "none"
    # Loaded from the table (kind == "table"); empty tuples otherwise.
    table_t: tuple = ()
    table_y: tuple = ()
    table_v: tuple = ()
    table_a: tuple = ()

    @property
    def omega(self) -> float:
        """2 pi f for harmonic motion, else 0."""
        return 2.0 * math.pi * self.frequency if self.kind == "harmonic" else 0.0

    @property
    def period(self) -> Optional[float]:
        """1/f for harmonic motion, else None."""
        return 1.0 / self.frequency if self.kind == "harmonic" else None

    @property
    def A(self) -> float:
        """Harmonic amplitude (m), 0 for other kinds."""
        return self.amplitude if self.kind == "harmonic" else 0.0

    # Kinematics (numpy, vectorised; the solver has its own Warp version).
    def tank_position(self, t):
        t = np.asarray(t, dtype=float)
        if self.kind == "harmonic":
            return -self.amplitude * np.cos(self.omega * t)
        if self.kind == "constant":
            return 0.5 * self.acceleration * t * t
        if self.kind == "table":
            return np.interp(t, self.table_t, self.table_y)
        return np.zeros_like(t)

    def tank_velocity(self, t):
        t = np.asarray(t, dtype=float)
        if self.kind == "harmonic":
            return self.amplitude * self.omega * np.sin(self.omega * t)
        if self.kind == "constant":
            return self.acceleration * t
        if self.kind == "table":
            return np.interp(t, self.table_t, self.table_v)
        return np.zeros_like(t)

    def tank_acceleration(self, t):
        t = np.asarray(t, dtype=float)
        if self.kind == "harmonic":
            return self.amplitude * self.omega ** 2 * np.cos(self.omega * t)
        if self.kind == "constant":
            return np.full_like(t, self.acceleration)
        if self.kind == "table":
            return np.interp(t, self.table_t, self.table_a)
        return np.zeros_like(t)

    @property
    def k_spring(self) -> float:
        """sdof: the stiffness k, given or m_t (2π f0)² (N/m per m of span)."""
        if self.stiffness is not None:
            return self.stiffness
        return self.tank_mass * (2.0 * math.pi * (self.natural_frequency or 0.0)) ** 2

    @property
    def c_damper(self) -> float:
        """sdof: the damping c, given or 2 ζ √(k m_t) (ζ of the dry tank; N s/m per m of span)."""
        if self.damping is not None:
            return self.damping
        return 2.0 * (self.damping_ratio or 0.0) * math.sqrt(self.k_spring * self.tank_mass)

    def base_motion(self) -> "Motion":
        """sdof: the base's law as an imposed Motion (kind = base; keys amplitude, frequency, table)."""
        return dataclasses.replace(self, kind=self.base)

    @property
    def a_max(self) -> float:
        """Maximum |a_tank| (m/s^2); sdof: the bound ω0² |y0| + ω0 |v0| of the dry tank, plus the base's."""
        if self.kind == "sdof":
            w0 = math.sqrt(self.k_spring / self.tank_mass)
            return w0 * w0 * abs(self.y0) + w0 * abs(self.v0) + self.base_motion().a_max
        if self.kind == "harmonic":
            return self.amplitude * self.omega ** 2
        if self.kind == "constant":
            return abs(self.acceleration)
        if self.kind == "table":
            return float(np.max(np.abs(self.table_a)))
        return 0.0


@dataclass(frozen=True)
class Output:
    snapshot_every: float  # in periods if the motion has one, else seconds
    series_every: int
    fields: tuple
    probe: Optional[tuple]  # (x, y) m, None = top-left corner (h, D - h)
    checkpoint_every_steps: int
    checkpoint_every_seconds: float
    flush_every: int
    probes: NamedValues = NamedValues()  # ((name, (x, y)), ...) m: series p_probe_<name>
    gauges: NamedValues = NamedValues()  # ((name, x), ...) m: series eta_<name>


@dataclass(frozen=True)
class Run:
    periods: Optional[float]  # None when t_end is given
    t_end: Optional[float]
    device: str
    seed: int
    lattice_noise: float
    settle_time: float  # s of damped settling before t = 0 (warpsph/settle.py); 0: none


def slab_impact_speed(A: float, omega: float, gap: float) -> float:
    """Impact speed of the 1D ballistic slab model (paper Sec. VII.C), for the eq. (4) estimate.

    v_rel = omega A (1 - cos theta) with A (theta - sin theta) = gap (``warpsph.ballistic.solve_theta``); when the
    gap does not close within half a period the bound 2 omega A is returned.
    """
    from warpsph.ballistic import solve_theta

    if gap <= 0.0:
        return 0.0
    try:
        theta = solve_theta(A, gap, 0.0)
    except ValueError:
        return 2.0 * omega * A
    return omega * A * (1.0 - math.cos(theta))


def _union_area(rects) -> float:
    """Exact area of a union of axis-aligned rectangles (coordinate compression)."""
    xs = sorted({r[0] for r in rects} | {r[2] for r in rects})
    ys = sorted({r[1] for r in rects} | {r[3] for r in rects})
    area = 0.0
    for i in range(len(xs) - 1):
        xm = 0.5 * (xs[i] + xs[i + 1])
        for j in range(len(ys) - 1):
            ym = 0.5 * (ys[j] + ys[j + 1])
            if any(r[0] < xm < r[2] and r[1] < ym < r[3] for r in rects):
                area += (xs[i + 1] - xs[i]) * (ys[j + 1] - ys[j])
    return area


@dataclass(frozen=True)
class Case:
    """A validated case.  Build with load_case() / case_from_dict()."""

    name: str
    description: str
    tank: Tank
    fluid: Fluid
    properties: Properties
    numerics: Numerics
    motion: Motion
    output: Output
    run: Run
    # Absolute path of the TOML file (provenance only; not compared).
    source: Optional[str] = field(default=None, compare=False)

    # ---- lattice -----------------------------------------------------------
    @property
    def dr(self) -> float:
        """Particle spacing Delta r = Delta y = fill_height / N (m)."""
        return self.fluid.fill_height / self.numerics.N

    @property
    def nx(self) -> int:
        """Lattice columns across the tank, round(N L / fill_height)."""
        return int(math.floor(self.numerics.N * self.tank.L / self.fluid.fill_height + 0.5))

    @property
    def dx(self) -> float:
        """Horizontal spacing L / nx (m)."""
        return self.tank.L / self.nx

    @property
    def h(self) -> float:
        """Smoothing length h = numerics.h_over_dr · dr (2 dr, support 2h = 4 dr, unless les-sph sets it)."""
        return self.numerics.h_over_dr * self.dr

    @property
    def fluid_area(self) -> float:
        """Nominal fluid area (m^2): L*H for the flat fill (menisci and the
        zero-mean cosine mode excluded), the union of the rectangles otherwise."""
        if self.fluid.rectangles:
            return _union_area(self.fluid.rectangles)
        return self.tank.L * self.fluid.fill_height

    @property
    def n_fluid_estimate(self) -> float:
        """Estimated number of fluid particles, fluid_area / dr^2."""
        return self.fluid_area / self.dr ** 2

    # ---- motion / scales ---------------------------------------------------
    @property
    def amplitude_ratio(self) -> float:
        """2A/L (paper: 2.068)."""
        return 2.0 * self.motion.A / self.tank.L

    @property
    def g_eff_max(self) -> float:
        """max_t |g + a_tank(t)| (m/s^2): the largest tank-frame body force."""
        m, g = self.motion, self.properties.g
        if m.kind == "harmonic":
            return g + m.amplitude * m.omega ** 2
        if m.kind == "constant":
            return abs(g + m.acceleration)
        if m.kind == "table":
            return float(np.max(np.abs(g + np.asarray(m.table_a))))
        if m.kind == "sdof":
            return g + m.a_max
        return g

    @property
    def U_max(self) -> float:
        """Velocity scale (m/s) used for Ma = U_max/c0 (shifting, Reynolds number).

        harmonic: omega A; constant/none: sqrt(2 |g + a| H); table: the larger of
        max |v_tank| and sqrt(2 g_eff_max H).
        """
        m, H = self.motion, self.fluid.fill_height
        if m.kind == "harmonic":
            return m.omega * m.amplitude
        u = math.sqrt(2.0 * self.g_eff_max * H)
        if m.kind == "table":
            u = max(u, float(np.max(np.abs(m.table_v))))
        return u

    @property
    def Ma(self) -> float:
        return self.U_max / self.properties.c0

    @property
    def dE(self) -> float:
        """Normalising energy (J/m): rho0 L H g 2A (harmonic; paper 6.086), else rho0 L H g H.

        With rectangles L*H is replaced by the union area of the rectangles.
        """
        rho_area_g = self.properties.rho0 * self.fluid_area * self.properties.g
        if self.motion.kind == "harmonic":
            return rho_area_g * 2.0 * self.motion.amplitude
        return rho_area_g * self.fluid.fill_height

    @property
    def dP(self) -> Optional[float]:
        """Normalising power dE / T (W/m), None without a period."""
        T = self.motion.period
        return self.dE / T if T else None

    # ---- weak compressibility (paper eq. 4) ------------------------------
    @property
    def U_est(self) -> float:
        """Expected maximum tank-frame fluid speed (m/s) for the eq. (4) check.

        harmonic: impact speed of the 1D ballistic slab model (gap D - H);
        otherwise sqrt(2 g_eff_max H), the speed of a drop of H, for a flat fill; for fluid rectangles, columns
        that collapse, 2 sqrt(g_eff_max H), the front speed of Ritter's dam-break solution, which exceeds it.
        """
        m, H = self.motion, self.fluid.fill_height
        if m.kind == "harmonic":
            return slab_impact_speed(m.amplitude, m.omega, self.tank.D - H)
        if self.fluid.rectangles:
            return 2.0 * math.sqrt(self.g_eff_max * H)
        return math.sqrt(2.0 * self.g_eff_max * H)

    @property
    def dp_max(self) -> float:
        """Expected maximum pressure (Pa): rho0 g_eff_max H (= rho0 (omega^2 A + g) H)."""
        return self.properties.rho0 * self.g_eff_max * self.fluid.fill_height

    @property
    def c0_min(self) -> float:
        """Smallest c0 accepted by eq. (4): 10 max(U_est, sqrt(dp_max/rho0))."""
        return WC_FACTOR * max(self.U_est, math.sqrt(self.dp_max / self.properties.rho0))

    # ---- run / output --------------------------------------------------------
    @property
    def run_end_time(self) -> float:
        """End time (s): run.t_end if given, else run.periods * T."""
        if self.run.t_end is not None:
            return self.run.t_end
        T = self.motion.period
        if T is None or self.run.periods is None:  # excluded by validation
            raise CaseError(f"run.t_end = (none): must be given for motion.kind = "
                            f"{self.motion.kind!r} (no period)", "run.t_end", None,
                            "a number > 0 (s)")
        return self.run.periods * T

    @property
    def snapshot_interval(self) -> float:
        """output.snapshot_every converted to seconds."""
        T = self.motion.period
        return self.output.snapshot_every * T if T else self.output.snapshot_every

    @property
    def probe_point(self) -> tuple:
        """output.probe, or the top-left corner (h, D - h) when not given."""
        if self.output.probe is not None:
            return self.output.probe
        return (self.h, self.tank.D - self.h)

    # ---- conversion ----------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain nested dict of all input values (defaults included).

        JSON-serialisable (None for unset optional keys) and accepted by
        case_from_dict(), which rebuilds an equal Case.  Input aliases
        (motion.amplitude_ratio) are not written: motion.amplitude is.
        Table data (motion.table_t, ...) is not written: motion.table is the
        absolute path of the CSV.
        """
        out = {"case": {"name": self.name, "description": self.description}}
        for tname, keys in SCHEMA.items():
            if tname == "case":
                continue
            obj = getattr(self, tname)
            out[tname] = {k: _plain(getattr(obj, k)) for k, spec in keys.items()
                          if not spec.alias}
        return out

    def derived(self) -> dict:
        """Plain dict of the derived quantities (for logs / output metadata)."""
        return {
            "dr": self.dr, "nx": self.nx, "dx": self.dx, "h": self.h,
            "fluid_area": self.fluid_area, "n_fluid_estimate": self.n_fluid_estimate,
            "omega": self.motion.omega, "period": self.motion.period, "A": self.motion.A,
            "amplitude_ratio": self.amplitude_ratio, "a_max": self.motion.a_max,
            "g_eff_max": self.g_eff_max, "U_max": self.U_max, "Ma": self.Ma,
            "dE": self.dE, "dP": self.dP, "U_est": self.U_est, "dp_max": self.dp_max,
            "c0_min": self.c0_min, "run_end_time": self.run_end_time,
            "snapshot_interval": self.snapshot_interval,
            "probe_point": list(self.probe_point),
            "meniscus_width": self.fluid.meniscus_width,
        }

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Case":
        """A new validated Case with dotted-key overrides applied."""
        return case_from_dict(self.to_dict(), overrides=overrides, source=self.source)


# ---------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------


def _suggest(word: str, candidates) -> Optional[str]:
    """Closest candidate (case-insensitive difflib match) or None."""
    cands = list(candidates)
    low = {c.lower(): c for c in cands}
    m = difflib.get_close_matches(word.lower(), list(low), n=1, cutoff=0.6)
    return low[m[0]] if m else None


def _unknown_key(table: str, key: str, value: Any, where: str = "") -> CaseError:
    valid = [k for k in SCHEMA[table]]
    s = _suggest(key, valid)
    dotted = f"{table}.{key}"
    msg = f"unknown key {dotted!r}"
    if s:
        msg += f" (did you mean '{table}.{s}'?)"
    msg += where
    allowed = f"one of the keys of [{table}]: " + ", ".join(valid)
    return CaseError(msg, dotted, value, allowed)


def _unknown_table(name: str, value: Any, where: str = "", field_: Optional[str] = None) -> CaseError:
    tables = list(SCHEMA)
    allowed = "one of the tables " + ", ".join(f"[{t}]" for t in tables)
    if isinstance(value, Mapping):
        s = _suggest(name, tables)
        msg = f"unknown table [{name}]" + (f" (did you mean [{s}]?)" if s else "")
        return CaseError(msg + where, field_ or name, value, allowed)
    # A bare top-level key: point at the table that has a key of (nearly) this name.
    # (Key names are unique across tables.)
    owner = {k: f"{t}.{k}" for t, keys in SCHEMA.items() for k in keys}
    s = _suggest(name, owner)
    msg = f"unknown key {name!r} (keys belong in a table"
    msg += f"; did you mean {owner[s]!r}?)" if s else ")"
    return CaseError(msg + where, field_ or name, value, allowed)


def _apply_overrides(data: dict, overrides: Mapping[str, Any]) -> tuple[dict, list]:
    """Apply dotted-key overrides to a deep copy of data; return (data, errors)."""
    data = copy.deepcopy(dict(data))
    errors = []
    where = " (in overrides)"
    for dotted, value in overrides.items():
        if not isinstance(dotted, str) or dotted.count(".") != 1:
            errors.append(CaseError(
                f"override key {dotted!r}: must be 'table.key' (e.g. 'numerics.N')",
                str(dotted), value, "a dotted key 'table.key'"))
            continue
        tname, key = dotted.split(".")
        if tname not in SCHEMA:
            errors.append(_unknown_table(tname, {}, where, field_=dotted))
            continue
        if key not in SCHEMA[tname]:
            errors.append(_unknown_key(tname, key, value, where))
            continue
        table = data.get(tname)
        if not isinstance(table, dict):
            table = {} if table is None else table
            if not isinstance(table, Mapping):
                continue  # reported as "must be a table" by the validator
            table = dict(table)
        data[tname] = table
        if value is None:
            table.pop(key, None)  # None resets to the default
        else:
            table[key] = value
        # Overriding one of two alternative keys replaces the other one.
        partner = _ALTERNATIVES.get(dotted)
        if partner and partner not in overrides:
            pt, pk = partner.split(".")
            table_p = data.get(pt)
            if isinstance(table_p, dict):
                table_p.pop(pk, None)
    return data, errors


def _read_table_csv(path: str, fname: str) -> tuple:
    """Read a 't,y' CSV -> (t, y) float arrays, raising CaseError on problems."""
    allowed = ("a CSV file with header 't,y' (s, m), >= 4 rows of finite numbers, "
               "strictly increasing t, t[0] <= 0")

    def bad(note: str):
        return _err(fname, path, allowed, note)

    try:
        with open(path, "r", encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except OSError as e:
        raise bad(f"cannot read: {e.strerror or e}")
    except UnicodeDecodeError as e:
        raise bad(f"not UTF-8 text (byte {e.start}: {e.reason})")
    rows = [ln.strip() for ln in lines]
    rows = [ln for ln in rows if ln and not ln.startswith("#")]
    if not rows:
        raise bad("file is empty")
    header = [c.strip() for c in rows[0].split(",")]
    if header != ["t", "y"]:
        raise bad(f"header is {rows[0]!r}")
    t, y = [], []
    for k, ln in enumerate(rows[1:], start=1):
        cols = [c.strip() for c in ln.split(",")]
        try:
            if len(cols) != 2:
                raise ValueError
            tv, yv = float(cols[0]), float(cols[1])
        except ValueError:
            raise bad(f"data row {k} {ln!r} is not two numbers")
        if not (math.isfinite(tv) and math.isfinite(yv)):
            raise bad(f"data row {k} {ln!r} is not finite")
        t.append(tv)
        y.append(yv)
    if len(t) < 4:
        raise bad(f"only {len(t)} data rows")
    ta = np.asarray(t)
    dt = np.diff(ta)
    if np.any(dt <= 0.0):
        k = int(np.argmax(dt <= 0.0)) + 1
        raise bad(f"t is not strictly increasing at data row {k + 1} (t = {t[k]!r} after {t[k - 1]!r})")
    if t[0] > 0.0:
        raise bad(f"t[0] = {t[0]!r} > 0: the table must start at or before t = 0")
    return ta, np.asarray(y)


def case_from_dict(data: Mapping[str, Any], overrides: Optional[Mapping[str, Any]] = None,
                   base_dir: str = ".", *, default_name: str = "case",
                   source: Optional[str] = None) -> Case:
    """Validate a nested dict (the parsed TOML) and build a Case.

    overrides: {"table.key": value}; applied before validation and validated
    like the rest (None resets a key to its default; overriding one of two
    alternative keys, e.g. run.t_end, drops the other, e.g. run.periods).
    base_dir: directory for relative paths (motion.table).
    default_name: case.name when the [case] table has none.
    source: provenance path stored on the Case (not compared).
    """
    if not isinstance(data, Mapping):
        raise CaseError(f"case data must be a table (dict), got {_typename(data)}",
                        "", data, "a table")
    errors: list[CaseError] = []
    if overrides:
        data, errs = _apply_overrides(data, overrides)
        errors += errs

    # ---- phase 1: structure and individual values
    vals, given, bad = _read_values(data, errors)

    def ok(*names: str) -> bool:
        return not any(n in bad for n in names)

    tank, fl, nu_, mo, out, run = (vals[t] for t in ("tank", "fluid", "numerics", "motion", "output", "run"))

    # ---- phase 2: cross-key checks
    _check_alternatives(tank, mo, run, given, ok, errors, bad)
    _check_geometry(tank, fl, ok, errors, bad)
    _check_numerics(nu_, ok, errors, bad)
    _check_probe(out, tank, ok, errors, bad)
    table_data = _read_motion_table(mo, base_dir, ok, errors, bad)
    _check_sdof(mo, nu_, given, ok, errors, bad)
    _check_end_time(mo, run, given, ok, errors, bad)
    if errors:
        raise CaseError.combine(errors)

    case = _build_case(vals, table_data, default_name, source)
    # ---- phase 3: checks on derived quantities
    _check_derived(case, errors)
    if errors:
        raise CaseError.combine(errors)
    return case


def _read_values(data, errors):
    """Phase 1, structure and individual values: (vals {table: {key: value}}, the dotted keys given explicitly
    (non-None), the dotted keys that failed); unknown tables and keys and bad values go to ``errors``."""
    vals: dict[str, dict[str, Any]] = {t: {} for t in SCHEMA}
    given: set[str] = set()  # dotted keys given explicitly (non-None)
    bad: set[str] = set()  # dotted keys that failed

    for tname, table in data.items():
        if tname not in SCHEMA:
            errors.append(_unknown_table(str(tname), table))
            continue
        if not isinstance(table, Mapping):
            errors.append(_err(tname, table, f"a table [{tname}]", f"got {_typename(table)}"))
            bad.update(f"{tname}.{k}" for k in SCHEMA[tname])
            continue
        for key, value in table.items():
            if key not in SCHEMA[tname]:
                errors.append(_unknown_key(tname, str(key), value))

    for tname, keys in SCHEMA.items():
        table = data.get(tname)
        table = table if isinstance(table, Mapping) else {}
        for key, spec in keys.items():
            dotted = f"{tname}.{key}"
            if dotted in bad:
                continue
            raw = table.get(key, None)
            if raw is None:
                if key in table and not spec.optional:
                    errors.append(_err(dotted, raw, spec.allowed, "got none"))
                    bad.add(dotted)
                    continue
                vals[tname][key] = spec.default
                continue
            try:
                vals[tname][key] = spec.conv(raw)
                given.add(dotted)
            except _Bad as e:
                note = str(e)
                allowed = spec.allowed + (f" ({spec.unit})" if spec.unit else "")
                errors.append(_err(dotted, raw, allowed, note))
                bad.add(dotted)
    return vals, given, bad


def _check_alternatives(tank, mo, run, given, ok, errors, bad):
    """Two keys for one quantity (motion.amplitude / amplitude_ratio, run.t_end / periods): one may be given."""
    if "motion.amplitude" in given and "motion.amplitude_ratio" in given:
        errors.append(_alt_err("motion.amplitude_ratio", mo["amplitude_ratio"],
                               "motion.amplitude", mo["amplitude"]))
        bad.add("motion.amplitude")
    elif "motion.amplitude_ratio" in given and ok("tank.L"):
        mo["amplitude"] = mo["amplitude_ratio"] * tank["L"] / 2.0
    if "run.periods" in given and "run.t_end" in given:
        errors.append(_alt_err("run.t_end", run["t_end"], "run.periods", run["periods"]))
        bad.add("run.t_end")
    elif not ok("run.t_end", "run.periods"):
        pass  # already reported (e.g. t_end = -1, nan, inf); its value is not there to use
    elif run["t_end"] is not None:
        run["periods"] = None  # t_end wins; keeps to_dict() round-trippable


def _check_geometry(tank, fl, ok, errors, bad):
    """The fluid inside the tank: rectangles, fill height, surface wave and menisci."""
    if ok("tank.L", "tank.D", "fluid.rectangles", "fluid.fill_height"):
        L, D = tank["L"], tank["D"]
        rects = fl["rectangles"]
        if rects:
            for k, r in enumerate(rects):
                if not (0.0 <= r[0] and r[2] <= L and 0.0 <= r[1] and r[3] <= D):
                    errors.append(_err("fluid.rectangles", list(r),
                                       f"inside the tank [0, {L:g}] x [0, {D:g}] (m)",
                                       f"rectangle {k} lies outside"))
                    bad.add("fluid.rectangles")
            if ok("fluid.rectangles"):
                fl["fill_height"] = max(r[3] for r in rects)  # info; sets dr
        else:
            H = fl["fill_height"]
            if not H < D:
                errors.append(_err("fluid.fill_height", H, f"a number > 0 and < tank.D = {D:g} (m)",
                                   "fluid taller than the tank"))
                bad.add("fluid.fill_height")
            if ok("fluid.fill_height", "fluid.surface_mode", "fluid.surface_amplitude"):
                a, m = fl["surface_amplitude"], fl["surface_mode"]
                if m == 0 and a != 0.0:
                    errors.append(_err("fluid.surface_amplitude", a,
                                       "0 when fluid.surface_mode = 0 (flat surface)"))
                    bad.add("fluid.surface_amplitude")
                elif not (H - abs(a) > 0.0 and H + abs(a) < D):
                    errors.append(_err("fluid.surface_amplitude", a,
                                       f"a number with |a| < {min(H, D - H):g} (m)",
                                       f"the surface must stay inside 0 < y < tank.D with "
                                       f"fill_height = {H:g}"))
                    bad.add("fluid.surface_amplitude")
            if ok("fluid.fill_height", "fluid.surface_amplitude",
                  "fluid.meniscus_height", "fluid.meniscus_angle_deg"):
                hm, th = fl["meniscus_height"], fl["meniscus_angle_deg"]
                b = hm * math.tan(math.radians(th))
                room = D - H - abs(fl["surface_amplitude"])
                if not hm < room:
                    errors.append(_err("fluid.meniscus_height", hm,
                                       f"a number >= 0 and < {room:.6g} (m)",
                                       "the meniscus must stay below the roof: "
                                       "tank.D - fill_height - |surface_amplitude|"))
                    bad.add("fluid.meniscus_height")
                elif not b < L / 2.0:
                    errors.append(_err("fluid.meniscus_height", hm,
                                       f"a number with meniscus width h_m tan(theta) < L/2 = {L / 2:g} (m)",
                                       f"width = {b:.6g} m at theta = {th:g} deg"))
                    bad.add("fluid.meniscus_height")


def _check_numerics(nu_, ok, errors, bad):
    """The numerics keys that depend on each other: the free-surface thresholds are ordered, the comparison
    scheme's own keys, the neighbour lanes and the grid."""
    # the free-surface thresholds must be ordered
    if ok("numerics.fs_lambda_fs", "numerics.fs_lambda_interior"):
        if not nu_["fs_lambda_fs"] < nu_["fs_lambda_interior"]:
            errors.append(_err("numerics.fs_lambda_fs", nu_["fs_lambda_fs"],
                               f"a number < numerics.fs_lambda_interior = {nu_['fs_lambda_interior']:g}"))
            bad.add("numerics.fs_lambda_fs")

    # keys of the comparison scheme only. δ-LES-SPH is defined with no artificial viscosity, h = 2Δr (its filter
    # l = 2h = 4Δr in (34), (36), (37)) and the linear EOS of eq. (33); classical SPH is commonly run with a shorter h,
    # where the tensile instability the comparison needs is open (docs/les_sph.md), and Monaghan 1994 used
    # Tait's EOS (γ = 7)
    for key, spec_value, why in (("les_artificial_viscosity", 0, "δ-LES-SPH has no artificial viscosity"),
                                 ("h_over_dr", 2, "δ-LES-SPH is defined with h = 2Δr, l = 4Δr"),
                                 ("eos_gamma", 1, "δ-LES-SPH uses the linear EOS of eq. 33")):
        if ok(f"numerics.{key}", "numerics.scheme") and nu_[key] != spec_value and nu_["scheme"] != "les-sph":
            errors.append(_err(f"numerics.{key}", nu_[key],
                               f"{spec_value} unless numerics.scheme = 'les-sph' ({why})"))

    # neighbour lanes split the 3 × 3 cells of the unrefined grid (warpsph/solver.py)
    if ok("numerics.neighbour_lanes", "numerics.grid_cells_per_support"):
        if nu_["neighbour_lanes"] > 1 and nu_["grid_cells_per_support"] > 1:
            errors.append(_err("numerics.grid_cells_per_support", nu_["grid_cells_per_support"],
                               "0 or 1 when numerics.neighbour_lanes = 9 (the lanes split the 3 × 3 cells of a grid "
                               "one support wide)"))


def _check_probe(out, tank, ok, errors, bad):
    """The pressure probes inside the tank, the wave gauges' lines across it."""
    if not ok("tank.L", "tank.D"):
        return
    L, D = tank["L"], tank["D"]
    inside = f"inside the tank [0, {L:g}] x [0, {D:g}] (m)"
    if ok("output.probe") and out["probe"] is not None:
        x, y = out["probe"]
        if not (0.0 <= x <= L and 0.0 <= y <= D):
            errors.append(_err("output.probe", list(out["probe"]), inside))
            bad.add("output.probe")
    if ok("output.probes"):
        for name, (x, y) in out["probes"]:
            if not (0.0 <= x <= L and 0.0 <= y <= D):
                errors.append(_err(f"output.probes.{name}", [x, y], inside))
                bad.add("output.probes")
    if ok("output.gauges"):
        for name, x in out["gauges"]:
            if not 0.0 < x < L:
                errors.append(_err(f"output.gauges.{name}", x, f"a number > 0 and < tank.L = {L:g} (m)",
                                   "a vertical line inside the tank"))
                bad.add("output.gauges")


def _read_motion_table(mo, base_dir, ok, errors, bad):
    """motion.table resolved against base_dir, and for a table motion (or a table base of the tank on a spring) its
    samples with their velocity and acceleration: the Motion fields table_t, table_y, table_v, table_a."""
    table_data = {}
    if ok("motion.table") and mo["table"] is not None:
        mo["table"] = os.path.abspath(os.path.join(base_dir, mo["table"]))
    if ok("motion.kind", "motion.table", "motion.base") and (mo["kind"] == "table" or (
            mo["kind"] == "sdof" and mo["base"] == "table")):
        if mo["table"] is None:
            errors.append(_err("motion.table", None, "a path to a 't,y' CSV file",
                               "required when motion.kind = 'table' or motion.base = 'table'"))
            bad.add("motion.table")
        else:
            try:
                t, y = _read_table_csv(mo["table"], "motion.table")
                # Second-order finite differences (np.gradient, edge_order=2).
                v = np.gradient(y, t, edge_order=2)
                a = np.gradient(v, t, edge_order=2)
                table_data = dict(table_t=tuple(t.tolist()), table_y=tuple(y.tolist()),
                                  table_v=tuple(v.tolist()), table_a=tuple(a.tolist()))
            except CaseError as e:
                errors.append(e)
                bad.add("motion.table")
    return table_data


def _check_end_time(mo, run, given, ok, errors, bad):
    """A motion without a period needs run.t_end in seconds."""
    if ok("motion.kind", "run.periods", "run.t_end") and mo["kind"] != "harmonic" \
            and run["t_end"] is None:
        if "run.periods" in given:
            errors.append(_err("run.periods", run["periods"],
                               "given only for motion.kind = 'harmonic' (no period for "
                               f"{mo['kind']!r}); use run.t_end in seconds"))
            bad.add("run.periods")
        else:
            errors.append(_err("run.t_end", None, "a number > 0 (s)",
                               f"required for motion.kind = {mo['kind']!r}, which has no period"))
            bad.add("run.t_end")


def _build_case(vals, table_data, default_name, source):
    """The Case of the validated values."""
    tank, fl, pr, nu_, mo, out, run = (vals[t] for t in
                                       ("tank", "fluid", "properties", "numerics", "motion", "output", "run"))
    name = vals["case"]["name"] if vals["case"]["name"] is not None else default_name
    return Case(
        name=name,
        description=vals["case"]["description"],
        tank=Tank(**tank),
        fluid=Fluid(**fl),
        properties=Properties(**pr),
        numerics=Numerics(**nu_),
        motion=Motion(kind=mo["kind"], amplitude=mo["amplitude"], frequency=mo["frequency"],
                      acceleration=mo["acceleration"], table=mo["table"],
                      **{k: mo[k] for k in SDOF_KEYS}, **table_data),
        output=Output(**out),
        run=Run(**run),
        source=source,
    )


def _check_derived(case, errors):
    """Phase 3, the derived quantities: lattice size, particle count, the table's span, the c0 floor of eq. (4)."""
    N = case.numerics.N
    if case.nx < 4:
        errors.append(_err("numerics.N", N, "large enough for >= 4 lattice columns across tank.L",
                           f"nx = round(N L / fill_height) = {case.nx}"))
    if case.n_fluid_estimate > MAX_FLUID_PARTICLES:
        errors.append(_err("numerics.N", N,
                           f"small enough for <= {MAX_FLUID_PARTICLES:.0e} fluid particles",
                           f"fluid area / dr^2 = {case.n_fluid_estimate:.3g}"))
    if "table" in (case.motion.kind, case.motion.base if case.motion.kind == "sdof" else None) \
            and case.motion.table_t[-1] < case.run_end_time:
        errors.append(_err("motion.table", case.motion.table,
                           f"a table covering the run up to t = {case.run_end_time:g} s",
                           f"it ends at t = {case.motion.table_t[-1]:g} s"))
    c0, c0_min = case.properties.c0, case.c0_min
    if c0 < c0_min:
        U = case.U_est
        sp = math.sqrt(case.dp_max / case.properties.rho0)
        what = ("tank-frame slab impact speed" if case.motion.kind == "harmonic"
                else "2 sqrt(g_eff_max H), a dam-break front" if case.fluid.rectangles
                else "sqrt(2 g_eff_max H)")
        allowed = f"a number >= {c0_min:.4g} (m/s)"
        msg = (f"properties.c0 = {_fmt(c0)}: weak compressibility (eq. 4) needs "
               f"c0 >= {c0_min:.4g} m/s (10 x U_est = 10 x {_g(U)} m/s, U_est = {what}; "
               f"10 x sqrt(dp_max/rho0) = 10 x {_g(sp)} m/s, dp_max = {_g(case.dp_max)} Pa)")
        errors.append(CaseError(msg, "properties.c0", c0, allowed))


def drop_added_defaults(case_dict: Mapping[str, Any], reference: Mapping[str, Any]) -> dict:
    """A copy of `case_dict` without the keys that `reference` (a case dict written by an earlier version, e.g. in
    a checkpoint, a run file or a study manifest) lacks and that are at their defaults: a key added to the format
    later, left at its default, does not make another case (resuming such runs and studies must keep working)."""
    out = json.loads(json.dumps(case_dict))
    for sec, keys in SCHEMA.items():
        if sec not in out or sec not in reference or not isinstance(reference[sec], Mapping):
            continue
        for k, spec in keys.items():
            if k not in reference[sec] and k in out[sec] and out[sec][k] == _plain(spec.default):
                del out[sec][k]
    return out


# The shipped cases: the top-level cases/ folder of a source checkout, or warpsph/cases once installed.
_HERE = os.path.dirname(os.path.abspath(__file__))
CASE_DIRS = (os.path.join(_HERE, "..", "cases"), os.path.join(_HERE, "cases"))


def _shipped_dir():
    return next((d for d in CASE_DIRS if os.path.isdir(d) and any(n.endswith(".toml") for n in os.listdir(d))), None)


def resolve_case(name_or_path: str | os.PathLike) -> str:
    """A case file's path: an existing path as given, else the shipped case of that name (``heave_tank``)."""
    path = os.fspath(name_or_path)
    if os.path.exists(path):
        return path
    d = _shipped_dir()
    cand = d and os.path.join(d, path if path.endswith(".toml") else path + ".toml")
    if cand and os.path.basename(path) == path and os.path.isfile(cand):
        return os.path.normpath(cand)
    raise CaseError(f"case {path!r}: no such file, nor a shipped case of that name (warpsph cases lists them)",
                    "file", path, "a TOML case file or the name of a shipped case")


def list_cases() -> dict:
    """The shipped cases, ``{name: description}`` in name order (the description is the file's case.description)."""
    d = _shipped_dir()
    out = {}
    for n in sorted(os.listdir(d)) if d else []:
        if n.endswith(".toml"):
            with open(os.path.join(d, n), "rb") as fh:
                out[n[:-5]] = tomllib.load(fh).get("case", {}).get("description", "")
    return out


def load_case(path: str | os.PathLike, overrides: Optional[Mapping[str, Any]] = None) -> Case:
    """Read a TOML case file (a path, or the name of a shipped case: ``load_case("heave_tank")``), apply dotted
    overrides (``{"numerics.N": 50}``) and validate.

    Relative paths inside the file (motion.table) are relative to the file's
    directory; case.name defaults to the file stem.
    """
    path = resolve_case(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as e:
        raise CaseError(f"case file {path!r}: cannot read ({e.strerror or e})",
                        "file", path, "a readable TOML file")
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"case file {path!r}: TOML syntax error: {e}", "file", path,
                        "valid TOML")
    except UnicodeDecodeError as e:
        raise CaseError(f"case file {path!r}: not UTF-8 text (byte {e.start}: {e.reason})", "file", path,
                        "a UTF-8 TOML file")
    ap = os.path.abspath(path)
    stem = os.path.splitext(os.path.basename(path))[0]
    return case_from_dict(data, overrides=overrides, base_dir=os.path.dirname(ap),
                          default_name=stem, source=ap)


# ---------------------------------------------------------------------------
# Command-line helpers
# ---------------------------------------------------------------------------


def parse_override(text: str) -> tuple[str, Any]:
    """'numerics.N=200' -> ('numerics.N', 200).

    The right-hand side is parsed as a TOML value (numbers, true/false,
    "strings", [arrays]); if that fails it is taken as a bare string, so
    'numerics.wall=no-slip' works without quotes.
    """
    if "=" not in text:
        raise CaseError(f"override {text!r}: must be 'table.key=value'", text, text,
                        "'table.key=value'")
    key, rhs = text.split("=", 1)
    key, rhs = key.strip(), rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs
    return key, value


def parse_overrides(items) -> dict:
    """Several 'table.key=value' strings -> overrides dict (later ones win)."""
    return dict(parse_override(s) for s in items)
