"""Scene files: TOML, data only, validated against a declarative key table.

A scene declares what the solver must model and nothing else: ``[domain] [grid] [fluid]
[body] [contact] [run] [output]`` (``scenes/README.md`` is the user reference; its key
tables are generated from :data:`TABLES` by :func:`reference_markdown`, and a test checks
that they match, so the docs cannot drift from the code).

Entry points: :func:`load_scene` (a ``.toml`` path) and :func:`parse_scene` (a mapping) return
a frozen :class:`Scene`, or raise ONE :class:`SceneError` listing every problem of the file,
each naming the key with its table, the offending value and what is allowed. Nothing is
written, nothing is allocated (the grid size is computed in closed form before the solver
builds anything, see :func:`grid_shape`).

SI units everywhere. ``python -m core.scene FILE...`` checks files; ``python -m core.scene
--reference`` prints the generated key reference.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import numbers
import re
import sys
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from core import drag

# --- constants --------------------------------------------------------------------------------

MIN_GAP_CELLS = 4  # fewest cells across the contact cut-off eta R that a scene may have
GAP_CELLS_ADVISED = 20  # the seed's resolution of the gap; fewer is accepted with a warning
# memory estimate of the solver per grid cell (fields, operators, factorizations, work):
# the peak resident size measured over the first steps is 330-440 bytes per cell from 4e4
# to 1e6 cells (uniform and rebound grids, with and without a body)
BYTES_PER_CELL = 500
SIDES = ("left", "right", "bottom", "top")
SIDE_KINDS = ("wall", "symmetry", "periodic")
DOF_NAMES = ("x", "y", "rotation")
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$")
_ON_LINE_RTOL = 1e-9  # a centre within 1e-9 R of a symmetry line lies on it


class SceneError(ValueError):
    """Every problem of one scene, one per line. ``errors`` holds the lines without the file
    prefix, ``source`` the file (or None)."""

    def __init__(self, errors: list[str] | str, source: str | None = None):
        self.errors = [errors] if isinstance(errors, str) else list(errors)
        self.source = source
        prefix = f"{source}: " if source else ""
        n = len(self.errors)
        head = f"{prefix}invalid scene ({n} error{'s' if n != 1 else ''}):"
        super().__init__("\n".join([head, *(f"{prefix}{e}" for e in self.errors)]))


# --- the dataclasses the solver reads ---------------------------------------------------------

@dataclass(frozen=True)
class Domain:
    x_min: float
    x_max: float
    y_min: float
    y_max: float
    left: str = "wall"
    right: str = "wall"
    bottom: str = "wall"
    top: str = "wall"
    left_velocity: float = 0.0
    right_velocity: float = 0.0
    bottom_velocity: float = 0.0
    top_velocity: float = 0.0

    @property
    def width(self) -> float:
        return self.x_max - self.x_min

    @property
    def height(self) -> float:
        return self.y_max - self.y_min

    def side(self, name: str) -> str:
        return getattr(self, name)


@dataclass(frozen=True)
class GridSpec:
    """Keys that do not apply to ``kind`` are None (see the key table)."""

    kind: str
    nx: int | None = None
    ny: int | None = None
    cells_per_diameter: float | None = None
    gap_cells: int | None = None
    x_gap_cells_per_radius: float | None = None
    ratio: float | None = None
    x_bands: tuple[tuple[float, float, float], ...] | None = None
    y_bands: tuple[tuple[float, float, float], ...] | None = None
    max_cells: int = 4_000_000


@dataclass(frozen=True)
class Fluid:
    """Exactly one of ``viscosity`` / ``target_stokes`` is set; use
    :attr:`Scene.fluid_viscosity` for the viscosity in both cases."""

    density: float
    viscosity: float | None = None
    target_stokes: float | None = None
    model: str = "navier-stokes"
    gravity: float = 9.81


@dataclass(frozen=True)
class Body:
    radius: float
    density: float
    x: float
    y: float
    shape: str = "disc"
    motion: str = "free"
    dofs: tuple[str, ...] = ("y",)
    velocity: tuple[float, float] = (0.0, 0.0)
    angular_velocity: float = 0.0
    frozen_position: bool | None = None  # only for motion = "prescribed" (else None)

    @property
    def diameter(self) -> float:
        return 2.0 * self.radius

    @property
    def mass_per_length(self) -> float:
        """Mass per unit length of the whole disc, ``rho_p pi R^2``."""
        return self.density * math.pi * self.radius**2


@dataclass(frozen=True)
class Contact:
    eta: float
    youngs_modulus: float
    model: str = "spring"
    alpha: float = 1.0
    steps_per_contact: int = 40
    dry_restitution: float = 1.0
    wall: str = "bottom"


@dataclass(frozen=True)
class Run:
    t_end: float
    cfl: float = 0.5
    body_cfl: float = 0.25
    dt_max: float | None = None
    dt: float | None = None
    stop: str = "t_end"
    after_rebound: float = 0.0
    steady_tol: float = 1e-6
    max_steps: int = 10_000_000
    wall_time_limit: float | None = None


@dataclass(frozen=True)
class Output:
    series_every: int = 1
    fields_every: int = 0
    snapshot_times: tuple[float, ...] = ()
    checkpoint_every: int = 0
    vtk: bool = False


# --- the declarative key table ----------------------------------------------------------------

REQUIRED: Any = type("Required", (), {"__repr__": lambda self: "REQUIRED"})()


@dataclass(frozen=True)
class Key:
    """One key of a table: its type, allowed range or values, default and meaning.

    ``type``: "float", "int", "str", "bool", "floats" (list of floats, sorted and deduplicated),
    "vec2" ([u, v] floats), "strs" (list of distinct strings from ``choices``), "bands" (list of
    [start, end, h] triples). ``when = (selector, values)``: the key applies only when the
    table's ``selector`` key has one of ``values`` (it is an error to give it otherwise).
    ``group``: exactly one key of the group must be given.
    """

    name: str
    type: str
    default: Any = REQUIRED
    doc: str = ""
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None
    when: tuple[str, tuple[str, ...]] | None = None
    group: str | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED and self.group is None

    def allowed(self) -> str:
        """Human-readable type and range, e.g. ``float in (0, 0.5]``."""
        names = {"float": "float", "int": "int", "str": "str", "bool": "bool",
                 "floats": "list of floats", "vec2": "[u, v] floats",
                 "strs": "list of distinct str", "bands": "list of [start, end, h]"}
        text = names[self.type]
        if self.choices:
            text += " from " if self.type == "strs" else " in "
            text += "{" + ", ".join(f'"{c}"' for c in self.choices) + "}"
        rng = self.range_text()
        if rng:
            text += ("" if self.type in ("float", "int") else ", each") + " " + rng
        return text

    def range_text(self) -> str:
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            left, right = "([" [not self.lo_open], ")]" [not self.hi_open]
            return f"in {left}{_num(lo)}, {_num(hi)}{right}"
        if lo is not None:
            return f"{'>' if self.lo_open else '>='} {_num(lo)}"
        if hi is not None:
            return f"{'<' if self.hi_open else '<='} {_num(hi)}"
        return ""

    def in_range(self, v: float) -> bool:
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi))


@dataclass(frozen=True)
class Table:
    name: str
    cls: type
    required: bool
    doc: str
    keys: tuple[Key, ...]

    def key(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)


def _num(v: float) -> str:
    if isinstance(v, int) or float(v).is_integer() and abs(v) < 1e15:
        return f"{int(v):_}" if abs(v) >= 100_000 else str(int(v))
    return repr(float(v))


def _pos(name, doc, unit="", default=REQUIRED, **kw) -> Key:
    return Key(name, "float", default, doc, unit, lo=0.0, lo_open=True, **kw)


_F, _I, _S, _B = "float", "int", "str", "bool"

_DOMAIN = Table("domain", Domain, True, "The rectangle and its four sides.", (
    Key("x_min", _F, doc="left edge", unit="m"),
    Key("x_max", _F, doc="right edge, > x_min", unit="m"),
    Key("y_min", _F, doc="bottom edge (the contact wall is y = y_min), gravity acts along -y",
        unit="m"),
    Key("y_max", _F, doc="top edge, > y_min", unit="m"),
    *(Key(s, _S, "wall", choices=SIDE_KINDS,
          doc=f"kind of the {s} side; periodic needs the opposite side periodic too")
      for s in SIDES),
    *(Key(f"{s}_velocity", _F, 0.0, unit="m/s",
          doc=f"tangential velocity of the {s} wall (along "
              f"{'+y' if s in ('left', 'right') else '+x'}); nonzero only on a wall")
      for s in SIDES),
))

_K_UNI, _K_REB, _K_BAND = ("kind", ("uniform",)), ("kind", ("rebound",)), ("kind", ("banded",))

_GRID = Table("grid", GridSpec, True, "The MAC grid. `kind` selects which other keys apply.", (
    Key("kind", _S, choices=("uniform", "banded", "rebound"),
        doc='"uniform"; "banded" (uniform bands joined by geometric stretching, '
            'core/grid.py banded_axis); "rebound" (the seed\'s grid, built from the body '
            'and the contact, core/grid.py rebound_grid)'),
    Key("nx", _I, lo=2, hi=20000, when=_K_UNI, doc="cells along x"),
    Key("ny", _I, lo=2, hi=20000, when=_K_UNI, doc="cells along y"),
    Key("cells_per_diameter", _F, 30.0, lo=4, hi=400, when=_K_REB,
        doc="cells per diameter along the fall path and around the body"),
    Key("gap_cells", _I, 20, lo=1, hi=400, when=_K_REB,
        doc=f"uniform cells across the contact cut-off eta R at the wall "
            f"(refused below {MIN_GAP_CELLS}, warned below {GAP_CELLS_ADVISED})"),
    Key("x_gap_cells_per_radius", _F, 100.0, lo=1, hi=2000, when=_K_REB,
        doc="cells per radius along x in the lubrication neck |x - x_min| < 0.3 R"),
    Key("ratio", _F, 1.1, lo=1, hi=1.5, lo_open=True, when=("kind", ("banded", "rebound")),
        doc="largest ratio of neighbouring cell widths in the stretched zones"),
    Key("x_bands", "bands", when=_K_BAND,
        doc="uniform bands along x: the first starts at x_min, bands increase and stay "
            "inside the domain; end > start, 0 < h <= end - start", unit="m"),
    Key("y_bands", "bands", when=_K_BAND, doc="uniform bands along y, as x_bands", unit="m"),
    Key("max_cells", _I, 4_000_000, lo=4,
        doc=f"refuse a grid with more cells (about {BYTES_PER_CELL} bytes per cell), "
            "before anything is allocated"),
))

_FLUID = Table("fluid", Fluid, True, "The fluid and gravity.", (
    _pos("density", "fluid density rho_f", "kg/m^3"),
    _pos("viscosity", "dynamic viscosity mu; give exactly one of viscosity, target_stokes",
         "Pa s", group="viscosity"),
    _pos("target_stokes", "the Stokes number St = rho* D V_t / (9 mu) to aim at: mu is "
         "solved from an estimate of V_t (core/drag.py); the measured St is reported",
         group="viscosity"),
    Key("model", _S, "navier-stokes", choices=("navier-stokes", "stokes"),
        doc='"stokes" drops the advection term'),
    Key("gravity", _F, 9.81, lo=0.0, unit="m/s^2", doc="gravitational acceleration along -y"),
))

_BODY = Table("body", Body, True, "The rigid body.", (
    Key("shape", _S, "disc", choices=("disc",), doc="body shape"),
    _pos("radius", "radius R", "m"),
    _pos("density", "body density rho_p", "kg/m^3"),
    Key("x", _F, doc="initial centre x; may lie ON a symmetry side (then a half-disc is "
        "simulated)", unit="m"),
    Key("y", _F, doc="initial centre y", unit="m"),
    Key("motion", _S, "free", choices=("free", "prescribed", "fixed"),
        doc='"free": Newton\'s law on `dofs`; "prescribed": constant `velocity`; "fixed": '
            "at rest"),
    Key("dofs", "strs", ("y",), choices=DOF_NAMES,
        doc="degrees of freedom of a free body (order does not matter; ignored unless "
            'motion = "free")'),
    Key("velocity", "vec2", (0.0, 0.0), unit="m/s",
        doc="initial velocity (free) or constant velocity (prescribed) [u, v]"),
    Key("angular_velocity", _F, 0.0, unit="rad/s",
        doc="initial (free) or constant (prescribed) angular velocity, counter-clockwise"),
    Key("frozen_position", _B, False, when=("motion", ("prescribed",)),
        doc="prescribed only: impose the velocity on the surface but keep the disc at its "
            "initial position (the quasi-steady trick for forces at a fixed gap)"),
))

_CONTACT = Table("contact", Contact, False,
                 "Optional: the seed's spring contact with the bottom wall. Absent = no "
                 "contact model.", (
    Key("model", _S, "spring", choices=("spring",),
        doc="linear spring F = -k_n delta_n below the cut-off, delta_n = y - y_min - (1+eta) R"),
    Key("eta", _F, lo=0.0, hi=0.5, lo_open=True, doc="cut-off length (apparent roughness) "
        "in units of R: contact starts when the gap is below eta R"),
    Key("alpha", _F, 1.0, lo=0.0, hi=100.0, lo_open=True,
        doc="elasticity parameter: the dry contact lasts alpha T_H (seed eq. kn)"),
    _pos("youngs_modulus", "Young's modulus E of the body (and wall), enters T_H", "Pa"),
    Key("steps_per_contact", _I, 40, lo=4, hi=100000,
        doc="time steps per estimated contact duration alpha T_H"),
    Key("dry_restitution", _F, 1.0, lo=0.0, hi=1.0, lo_open=True,
        doc="restitution of the dry contact; a dashpot is added when < 1"),
    Key("wall", _S, "bottom", choices=("bottom",), doc="the wall the body can touch"),
))

_RUN = Table("run", Run, True, "Time stepping and stopping.", (
    _pos("t_end", "simulated time at which the run stops (at the latest)", "s"),
    Key("cfl", _F, 0.5, lo=0.0, hi=1.5, lo_open=True, doc="advective CFL number"),
    Key("body_cfl", _F, 0.25, lo=0.0, hi=1.0, lo_open=True,
        doc="body displacement per step over the local wall-normal cell size"),
    _pos("dt_max", "upper bound of the adaptive time step (none if absent)", "s", None),
    _pos("dt", "a fixed time step forced by the user (adaptive if absent)", "s", None),
    Key("stop", _S, "t_end", choices=("t_end", "rebound", "steady"),
        doc='"t_end"; "rebound": when the contact has ended (plus after_rebound); '
            '"steady": when the flow is steady (steady_tol)'),
    Key("after_rebound", _F, 0.0, lo=0.0,
        doc="extra simulated time after the contact ends, in units of the contact duration"),
    Key("steady_tol", _F, 1e-6, lo=0.0, hi=1.0, lo_open=True, hi_open=True,
        doc='with stop = "steady": the relative change of the velocity field (as the solver '
            "measures it) below which the flow counts as steady"),
    Key("max_steps", _I, 10_000_000, lo=1, doc="refuse to take more steps than this"),
    _pos("wall_time_limit", "stop the run after this wall-clock time (none if absent)", "s",
         None),
))

_OUTPUT = Table("output", Output, False, "What the run writes. Absent = all defaults.", (
    Key("series_every", _I, 1, lo=1, doc="write a time-series row every N steps"),
    Key("fields_every", _I, 0, lo=0, doc="write the fields every N steps (0 = never)"),
    Key("snapshot_times", "floats", (), lo=0.0, unit="s",
        doc="times at which to write the fields (sorted, duplicates removed)"),
    Key("checkpoint_every", _I, 0, lo=0, doc="write a restart checkpoint every N steps "
        "(0 = never)"),
    Key("vtk", _B, False, doc="write fields as VTK (.vtr + .pvd) as well"),
))

TABLES: dict[str, Table] = {t.name: t for t in
                            (_DOMAIN, _GRID, _FLUID, _BODY, _CONTACT, _RUN, _OUTPUT)}
TOP_KEYS: tuple[Key, ...] = (
    Key("name", _S, doc="scene name (letters, digits, '.', '_', '-'; at most 100; used in "
        "file names)"),
    Key("description", _S, "", doc="free text"),
)


# --- values -----------------------------------------------------------------------------------

class _Invalid(Exception):
    pass


def _describe(v: Any) -> str:
    kinds = {bool: "bool", int: "int", float: "float", str: "string", list: "array",
             tuple: "array", dict: "table"}
    kind = next((n for t, n in kinds.items() if isinstance(v, t)), type(v).__name__)
    text = repr(v)
    return f"{kind} {text if len(text) <= 60 else text[:57] + '...'}"


def _show(v: Any) -> str:
    text = json.dumps(v) if isinstance(v, str) else repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_bool(v: Any) -> bool:
    return isinstance(v, (bool, np.bool_))


def _as_float(v: Any) -> float:
    if _is_bool(v) or not isinstance(v, numbers.Real):
        raise _Invalid(f"expected a float, got {_describe(v)}")
    try:
        f = float(v)
    except (OverflowError, ValueError):
        raise _Invalid("not a finite float") from None
    if not math.isfinite(f):
        raise _Invalid("NaN and inf are not allowed")
    return f


def _as_int(v: Any) -> int:
    if _is_bool(v) or not isinstance(v, numbers.Integral):
        raise _Invalid(f"expected an integer, got {_describe(v)}")
    return int(v)


def _as_list(v: Any) -> list:
    if not isinstance(v, (list, tuple)):
        raise _Invalid(f"expected an array, got {_describe(v)}")
    return list(v)


def _check_value(key: Key, v: Any) -> Any:
    """Convert and range-check one value; raises _Invalid with the problem."""
    t = key.type
    if t == "float" or t == "int":
        x = _as_float(v) if t == "float" else _as_int(v)
        if not key.in_range(x):
            raise _Invalid(f"out of range (must be {key.range_text()})")
        return x
    if t == "str":
        if not isinstance(v, str):
            raise _Invalid(f"expected a string, got {_describe(v)}")
        if key.choices and v not in key.choices:
            raise _Invalid(f"not one of the allowed values{_close(v, key.choices)}")
        return v
    if t == "bool":
        if not _is_bool(v):
            raise _Invalid(f"expected true or false, got {_describe(v)}")
        return bool(v)
    items = _as_list(v)
    if t == "vec2":
        if len(items) != 2:
            raise _Invalid(f"expected 2 numbers [u, v], got {len(items)}")
        return tuple(_as_float(x) for x in items)
    if t == "floats":
        out = []
        for i, x in enumerate(items):
            try:
                f = _as_float(x)
            except _Invalid as e:
                raise _Invalid(f"element {i}: {e}") from None
            if not key.in_range(f):
                raise _Invalid(f"element {i} = {f!r} out of range (must be {key.range_text()})")
            out.append(f)
        return tuple(sorted(set(out)))
    if t == "strs":
        for i, x in enumerate(items):
            if not isinstance(x, str):
                raise _Invalid(f"element {i}: expected a string, got {_describe(x)}")
            if x not in key.choices:
                raise _Invalid(f"element {i} = {_show(x)} is not one of the allowed values"
                               f"{_close(x, key.choices)}")
        if not items:
            raise _Invalid("must not be empty")
        if len(set(items)) != len(items):
            raise _Invalid("elements must be distinct")
        return tuple(c for c in key.choices if c in items)
    if t == "bands":
        if not items:
            raise _Invalid("must not be empty")
        bands = []
        for i, b in enumerate(items):
            try:
                b = _as_list(b)
                if len(b) != 3:
                    raise _Invalid(f"expected [start, end, h], got {len(b)} numbers")
                s, e, h = (_as_float(x) for x in b)
            except _Invalid as err:
                raise _Invalid(f"band {i}: {err}") from None
            if not (e > s and h > 0 and h <= e - s):
                raise _Invalid(f"band {i} = [{s!r}, {e!r}, {h!r}]: need end > start and "
                               "0 < h <= end - start")
            if bands and s < bands[-1][1]:
                raise _Invalid(f"band {i} starts at {s!r}, before band {i - 1} ends "
                               f"({bands[-1][1]!r}): bands must increase")
            bands.append((s, e, h))
        return tuple(bands)
    raise AssertionError(t)  # pragma: no cover


def _close(word: str, options) -> str:
    m = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    hint = f" (did you mean {_show(m[0])}?)" if m else ""
    return hint


def _unknown(path: str, word: str, allowed) -> str:
    m = difflib.get_close_matches(word, list(allowed), n=1, cutoff=0.6)
    hint = f" (did you mean '{m[0]}'?)" if m else ""
    return f"{path}: unknown key{hint}; allowed: {', '.join(allowed)}"


def _key_error(path: str, key: Key, v: Any, problem: str) -> str:
    return f"{path} = {_show(v)}: {problem}; allowed: {key.allowed()}"


def _applies(key: Key, vals: Mapping[str, Any]) -> bool | None:
    """True/False, or None when the selector itself is invalid."""
    if key.when is None:
        return True
    sel, options = key.when
    if vals.get(sel) is None:
        return None
    return vals[sel] in options


def _parse_table(tbl: Table, raw: Any, errors: list[str]) -> dict | None:
    """Validated values of one table (defaults filled), or None if it has errors."""
    head = f"[{tbl.name}]"
    if not isinstance(raw, Mapping):
        errors.append(f"{head}: must be a table, got {_describe(raw)}")
        return None
    n0 = len(errors)
    names = [k.name for k in tbl.keys]
    for name in raw:
        if name not in names:
            errors.append(_unknown(f"{head} {name}", str(name), names))
    vals: dict[str, Any] = {}
    for key in tbl.keys:  # selectors come before the keys that depend on them
        path = f"{head} {key.name}"
        present = raw.get(key.name) is not None
        applies = _applies(key, vals)
        if applies is False:
            if present:
                sel, options = key.when
                errors.append(f"{path}: not used with {sel} = {_show(vals[sel])} (only with "
                              f"{sel} in {{{', '.join(_show(o) for o in options)}}})")
            vals[key.name] = None
            continue
        if present:
            try:
                vals[key.name] = _check_value(key, raw[key.name])
            except _Invalid as e:
                errors.append(_key_error(path, key, raw[key.name], str(e)))
                vals[key.name] = None
        elif key.required and applies:
            what = f"{key.allowed()}{', ' + key.unit if key.unit else ''}"
            errors.append(f"{path}: required key missing ({what}: {key.doc})")
            vals[key.name] = None
        else:
            vals[key.name] = None if key.default is REQUIRED else key.default
    groups = {k.group for k in tbl.keys if k.group}
    for g in sorted(groups):
        members = [k.name for k in tbl.keys if k.group == g]
        given = [m for m in members if raw.get(m) is not None]
        if len(given) != 1:
            state = "none given" if not given else f"{' and '.join(given)} given"
            errors.append(f"{head} {' / '.join(members)}: give exactly one of "
                          f"{', '.join(members)} ({state})")
    return vals if len(errors) == n0 else None


# --- scene -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Scene:
    name: str
    description: str
    domain: Domain
    grid: GridSpec
    fluid: Fluid
    body: Body
    contact: Contact | None
    run: Run
    output: Output
    warnings: tuple[str, ...] = field(default=(), compare=False)
    source: str | None = field(default=None, compare=False)

    # canonical form and identity
    def to_dict(self) -> dict[str, Any]:
        """Plain, canonical dict (defaults filled; keys that do not apply and None values
        left out, so that ``parse_scene(s.to_dict()) == s``)."""
        out: dict[str, Any] = {"name": self.name, "description": self.description}
        for tbl in TABLES.values():
            obj = getattr(self, tbl.name)
            if obj is None:
                continue
            d = {}
            for key in tbl.keys:
                v = getattr(obj, key.name)
                if v is not None:
                    d[key.name] = _plain(v)
            out[tbl.name] = d
        return out

    def hash(self) -> str:
        """sha256 of the canonical JSON of :meth:`to_dict` (the key of result caches)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"),
                          ensure_ascii=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def to_toml(self) -> str:
        """The canonical scene as TOML text (``load_scene`` of it gives an equal Scene)."""
        return dump_toml(self.to_dict())

    def with_overrides(self, **dotted: Any) -> Scene:
        """A new validated Scene with ``"table.key": value`` (or ``"name"``,
        ``"description"``, or a whole table ``"contact": {...} | None``) replaced.

        ``None`` removes a key (back to its default). Setting a key of an exclusive group
        (``fluid.viscosity`` / ``fluid.target_stokes``) removes the other one, and changing a
        selector (``grid.kind``, ``body.motion``) removes the keys that no longer apply,
        unless they are overridden too.
        """
        d = self.to_dict()
        errors = []
        for path, value in dotted.items():
            parts = path.split(".")
            if len(parts) == 1:
                if value is None:
                    d.pop(path, None)
                else:
                    d[path] = value
                continue
            if len(parts) != 2 or parts[0] not in TABLES:
                errors.append(_unknown(f"override {path!r}", parts[0],
                                       [k.name for k in TOP_KEYS] + list(TABLES)))
                continue
            tname, kname = parts
            tbl, sub = TABLES[tname], d.setdefault(tname, {})
            if not isinstance(sub, dict):
                errors.append(f"override {path!r}: [{tname}] is not a table")
                continue
            if value is None:
                sub.pop(kname, None)
                continue
            sub[kname] = value
            key = next((k for k in tbl.keys if k.name == kname), None)
            if key is None:
                continue  # parse_scene reports the unknown key
            for other in tbl.keys:
                overridden = f"{tname}.{other.name}" in dotted
                if other is key or overridden:
                    continue
                stale = (key.group and other.group == key.group) or (
                    other.when and other.when[0] == kname and value not in other.when[1])
                if stale:
                    sub.pop(other.name, None)
        if errors:
            raise SceneError(errors, self.source)
        src = self.source
        if src and not src.endswith(" (with overrides)"):
            src += " (with overrides)"
        return parse_scene(d, source=src)

    # derived quantities
    @property
    def body_symmetry_sides(self) -> tuple[str, ...]:
        """Symmetry sides on which the body centre lies (the body is then cut by them:
        a half-disc for one side)."""
        return _symmetry_sides(self.domain, self.body)

    @property
    def confinement_half_width(self) -> float:
        """Half-width ``l`` of the channel used by the drag estimate: ``x_max - x`` with a
        left symmetry side, ``x - x_min`` with a right one, half the domain width otherwise."""
        return _half_width(self.domain, self.body)

    @cached_property
    def fluid_viscosity(self) -> float:
        """The viscosity: given, or solved from ``target_stokes`` (core/drag.py)."""
        if self.fluid.viscosity is not None:
            return self.fluid.viscosity
        return _viscosity_from_stokes(self.fluid, self.body, self.domain)

    @cached_property
    def estimated_terminal_velocity(self) -> float | None:
        """Estimated settling speed (m/s) from core/drag.py, None if the body does not settle
        (rho_p <= rho_f, no gravity) or the estimate does not apply."""
        f, b = self.fluid, self.body
        try:
            return drag.terminal_velocity_estimate(b.radius, b.density, f.density,
                                                   self.fluid_viscosity, f.gravity,
                                                   self.confinement_half_width)
        except (ValueError, ArithmeticError):
            return None

    @property
    def n_cells(self) -> int:
        nx, ny = grid_shape(self)
        return nx * ny

    @property
    def memory_estimate(self) -> int:
        """Bytes the solver will hold for this grid (``BYTES_PER_CELL`` per cell)."""
        return self.n_cells * BYTES_PER_CELL


def resolved_viscosity(scene: Scene) -> float:
    """Same as :attr:`Scene.fluid_viscosity`."""
    return scene.fluid_viscosity


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def _symmetry_sides(dom: Domain, body: Body) -> tuple[str, ...]:
    tol = _ON_LINE_RTOL * body.radius
    dist = {"left": body.x - dom.x_min, "right": dom.x_max - body.x,
            "bottom": body.y - dom.y_min, "top": dom.y_max - body.y}
    return tuple(s for s in SIDES if dom.side(s) == "symmetry" and abs(dist[s]) <= tol)


def _half_width(dom: Domain, body: Body) -> float:
    if dom.left == "symmetry" and dom.right != "symmetry":
        return dom.x_max - body.x
    if dom.right == "symmetry" and dom.left != "symmetry":
        return body.x - dom.x_min
    return 0.5 * dom.width


def _viscosity_from_stokes(fluid: Fluid, body: Body, dom: Domain) -> float:
    return drag.viscosity_for_stokes(fluid.target_stokes, body.radius, body.density,
                                     fluid.density, fluid.gravity, _half_width(dom, body))


# --- grid size in closed form (nothing allocated) -------------------------------------------

def _banded_count(lo: float, hi: float, bands, ratio: float) -> tuple[int, float]:
    """Cells of ``core.grid.banded_axis(lo, hi, bands, ratio)`` and where its bands end.

    A rough count (band lengths over their spacing) answers absurd requests (over a million
    cells along one axis); below that the 1D widths themselves are built (a few thousand
    numbers), so the count is exact.
    """
    from core.grid import _close_axis, band_widths

    rough = sum((end - start) / h for start, end, h in bands)
    if rough > 1e6:  # far beyond any grid this solver can hold: no need to be exact
        return int(rough), bands[-1][1]
    try:
        widths, pos = band_widths(lo, [tuple(b) for b in bands], ratio)
    except ValueError:  # malformed bands: reported by the band checks, count roughly
        return int(rough) + 1, bands[-1][1]
    if pos < hi:
        widths = _close_axis(widths, hi - pos, ratio)  # ValueError: reported by the caller
    return len(widths), pos


def _rebound_bands(grid: GridSpec, dom: Domain, body: Body, contact: Contact):
    """The bands of ``core.grid.rebound_grid``, in coordinates relative to (x_min, y_min)."""
    from core.grid import rebound_bands

    return rebound_bands(body.radius, contact.eta, body.y - dom.y_min,
                         grid.cells_per_diameter, grid.gap_cells, grid.x_gap_cells_per_radius)


def grid_shape(scene: Scene) -> tuple[int, int]:
    """(nx, ny) of the grid the scene declares, computed without building it."""
    (nx, _), (ny, _) = _axis_counts(scene.grid, scene.domain, scene.body, scene.contact)
    return nx, ny


def _axis_counts(grid: GridSpec, dom: Domain, body: Body | None, contact: Contact | None):
    if grid.kind == "uniform":
        return (grid.nx, dom.x_max), (grid.ny, dom.y_max)
    if grid.kind == "banded":
        return (_banded_count(dom.x_min, dom.x_max, grid.x_bands, grid.ratio),
                _banded_count(dom.y_min, dom.y_max, grid.y_bands, grid.ratio))
    xb, yb = _rebound_bands(grid, dom, body, contact)
    (nx, px), (ny, py) = (_banded_count(0.0, dom.width, xb, grid.ratio),
                          _banded_count(0.0, dom.height, yb, grid.ratio))
    return (nx, px + dom.x_min), (ny, py + dom.y_min)


def wall_spacing(grid: GridSpec, dom: Domain, body: Body, contact: Contact | None) -> float:
    """Wall-normal cell size at the bottom wall y = y_min (rebound needs the contact)."""
    if grid.kind == "uniform":
        return dom.height / grid.ny
    if grid.kind == "banded":
        return grid.y_bands[0][2]
    return contact.eta * body.radius / grid.gap_cells


def build_grid(scene: Scene):
    """The ``core.grid.Grid`` the scene declares (call only on a validated scene)."""
    from core import grid as g

    d, gs = scene.domain, scene.grid
    bc_x, bc_y = (d.left, d.right), (d.bottom, d.top)
    if gs.kind == "uniform":
        return g.uniform_grid(gs.nx, gs.ny, (d.x_min, d.x_max), (d.y_min, d.y_max), bc_x, bc_y)
    if gs.kind == "banded":
        return g.Grid(g.banded_axis(d.x_min, d.x_max, list(gs.x_bands), gs.ratio, *bc_x),
                      g.banded_axis(d.y_min, d.y_max, list(gs.y_bands), gs.ratio, *bc_y))
    b, c = scene.body, scene.contact
    g0 = g.rebound_grid(b.radius, c.eta, d.width, d.height, b.y - d.y_min,
                        gs.cells_per_diameter, gs.gap_cells, gs.x_gap_cells_per_radius,
                        gs.ratio, bc_x, bc_y)
    if d.x_min == 0.0 and d.y_min == 0.0:
        return g0
    return g.Grid(g.Axis(g0.x.faces + d.x_min, *bc_x), g.Axis(g0.y.faces + d.y_min, *bc_y))


# --- cross-key checks ---------------------------------------------------------------------------

def _check_domain(dom: Domain, err: list[str]) -> None:
    for lo, hi in (("x_min", "x_max"), ("y_min", "y_max")):
        a, b = getattr(dom, lo), getattr(dom, hi)
        if not b > a:
            err.append(f"[domain] {hi} = {b!r}: must be > {lo} = {a!r}")
    for a, b in (("left", "right"), ("bottom", "top")):
        if (dom.side(a) == "periodic") != (dom.side(b) == "periodic"):
            err.append(f"[domain] {a} / {b} = {_show(dom.side(a))} / {_show(dom.side(b))}: "
                       "periodic must be on both sides of an axis")
    for s in SIDES:
        v = getattr(dom, f"{s}_velocity")
        if v != 0.0 and dom.side(s) != "wall":
            err.append(f"[domain] {s}_velocity = {v!r}: a tangential velocity needs {s} = "
                       f'"wall" (it is {_show(dom.side(s))})')


def _check_body(body: Body, dom: Domain, err: list[str]) -> None:
    r = body.radius
    if not (dom.x_min <= body.x <= dom.x_max and dom.y_min <= body.y <= dom.y_max):
        err.append(f"[body] x, y = ({body.x!r}, {body.y!r}): body outside the domain "
                   f"[{dom.x_min!r}, {dom.x_max!r}] x [{dom.y_min!r}, {dom.y_max!r}]")
        return
    on_line = _symmetry_sides(dom, body)
    lines = {"left": ("x", dom.x_min, body.x - dom.x_min), "right": ("x", dom.x_max,
             dom.x_max - body.x), "bottom": ("y", dom.y_min, body.y - dom.y_min),
             "top": ("y", dom.y_max, dom.y_max - body.y)}
    for s, (ax, at, dist) in lines.items():
        kind = dom.side(s)
        if s in on_line or dist >= r:
            continue
        where = f"{ax}={at!r} ({s} side; centre at distance {dist:.6g} < R = {r!r})"
        if kind == "wall":
            err.append(f"[body] {ax} = {getattr(body, ax)!r}: body overlaps the wall at {where}")
        elif kind == "symmetry":
            err.append(f"[body] {ax} = {getattr(body, ax)!r}: body crosses the symmetry line "
                       f"at {where}; put the centre on the line (a half-disc) or at least R "
                       "away")
        else:
            err.append(f"[body] {ax} = {getattr(body, ax)!r}: body crosses the periodic side "
                       f"at {where}; bodies across periodic sides are not supported")
    locked: dict[str, str] = {}  # velocity component -> why it must be 0
    for s in on_line:
        normal, tangential = ("x", "y") if s in ("left", "right") else ("y", "x")
        why = f"the centre lies on the {s} symmetry line"
        locked.setdefault(normal, why)
        locked.setdefault("rotation", why)
        if body.motion == "free":
            bad = [d for d in body.dofs if d != tangential]
            if bad:
                err.append(f"[body] dofs = {list(body.dofs)!r}: {why}, so only "
                           f"[\"{tangential}\"] may be a dof (not {', '.join(bad)})")
    for dof in DOF_NAMES:
        if body.motion == "fixed":
            locked.setdefault(dof, 'a body with motion = "fixed" is at rest')
        elif body.motion == "free" and dof not in body.dofs:
            locked.setdefault(dof, f'"{dof}" is not in dofs')
    for dof, why in locked.items():
        if dof == "rotation" and body.angular_velocity != 0.0:
            err.append(f"[body] angular_velocity = {body.angular_velocity!r}: must be 0 ({why})")
        elif dof != "rotation" and body.velocity["xy".index(dof)] != 0.0:
            err.append(f"[body] velocity = {list(body.velocity)!r}: the {dof} velocity must "
                       f"be 0 ({why})")


def _check_contact(c: Contact, body: Body | None, dom: Domain | None,
                   err: list[str], warn: list[str]) -> None:
    if dom is not None and dom.bottom != "wall":
        err.append(f'[contact] wall = "bottom": the bottom side is {_show(dom.bottom)}, a '
                   'contact needs [domain] bottom = "wall"')
    if body is None:
        return
    if body.motion != "free" or "y" not in body.dofs:
        why = f'motion = "{body.motion}"' if body.motion != "free" else "y is not a dof"
        warn.append(f"[contact]: the body cannot move freely in y ({why}); the contact force "
                    "has no effect")
    if dom is not None:
        gap = body.y - dom.y_min - body.radius
        if 0.0 <= gap < c.eta * body.radius:
            warn.append(f"[body] y = {body.y!r}: released in contact (gap {gap:.6g} m < "
                        f"eta R = {c.eta * body.radius:.6g} m)")


def _check_grid(grid: GridSpec, dom: Domain, body: Body | None, contact: Contact | None,
                err: list[str], warn: list[str]) -> None:
    if grid.kind == "banded":
        for ax, lo, hi in (("x", dom.x_min, dom.x_max), ("y", dom.y_min, dom.y_max)):
            bands = getattr(grid, f"{ax}_bands")
            tol = 1e-12 * (hi - lo)
            if abs(bands[0][0] - lo) > tol:
                err.append(f"[grid] {ax}_bands: the first band starts at {bands[0][0]!r}, it "
                           f"must start at {ax}_min = {lo!r}")
            if bands[-1][1] > hi + tol:
                err.append(f"[grid] {ax}_bands: the last band ends at {bands[-1][1]!r}, beyond "
                           f"{ax}_max = {hi!r}")
    if grid.kind == "rebound":
        if contact is None:
            err.append('[grid] kind = "rebound": needs a [contact] table (eta sets the '
                       'near-wall spacing); use kind = "banded" or "uniform" without contact')
            return
        if body is None:
            return
        if not (dom.left == "symmetry" and abs(body.x - dom.x_min) <= _ON_LINE_RTOL * body.radius):
            err.append('[grid] kind = "rebound": the seed\'s grid refines around x = x_min, it '
                       'needs the body centre on the left symmetry line ([domain] left = '
                       '"symmetry", [body] x = x_min); use kind = "banded" otherwise')
            return
        if body.y + 1.5 * body.radius >= dom.y_max or 1.5 * body.radius >= dom.width:
            err.append(f'[grid] kind = "rebound": needs 1.5 R of room above the body and '
                       f"beside it ([body] y + 1.5 R = {body.y + 1.5 * body.radius:.6g} must be "
                       f"< y_max = {dom.y_max!r}, x_min + 1.5 R < x_max)")
            return
    if grid.kind == "rebound" and (body is None or contact is None):
        return
    try:
        (nx, px), (ny, py) = _axis_counts(grid, dom, body, contact)
    except ValueError as exc:
        err.append(f"[grid] {'x_bands / y_bands' if grid.kind == 'banded' else 'kind'}: {exc}")
        return
    if grid.kind == "banded":
        h_last = {"x": grid.x_bands[-1][2], "y": grid.y_bands[-1][2]}
    elif grid.kind == "rebound":  # both axes end with the body band's cells
        h_last = dict.fromkeys("xy", 2.0 * body.radius / grid.cells_per_diameter)
    else:
        h_last = dict.fromkeys("xy", math.inf)
    for ax, pos, hi in (("x", px, dom.x_max), ("y", py, dom.y_max)):
        # core/grid.py shrinks the last cell to end on the boundary: allow down to half a cell
        if pos > hi + 0.5 * h_last[ax]:
            keys = f"{ax}_bands" if grid.kind == "banded" else "kind"
            err.append(f"[grid] {keys}: the bands, with the geometric transitions between them "
                       f"(ratio {grid.ratio!r}), end at {ax} = {pos:.6g}, beyond {ax}_max = "
                       f"{hi!r} by more than half a cell; shorten a band or leave more room "
                       "for the stretching")
    for ax, count in (("x", nx), ("y", ny)):
        if count < 2:
            keys = f"{ax}_bands" if grid.kind == "banded" else "kind"
            err.append(f"[grid] {keys}: the {ax} axis would have {count} cell; at least 2 are "
                       "needed (use finer bands)")
    n = nx * ny
    if n > grid.max_cells:
        err.append(f"[grid] max_cells = {grid.max_cells:_}: the grid has {nx:_} x {ny:_} = "
                   f"{n:_} cells (about {format_bytes(n * BYTES_PER_CELL)} at ~{BYTES_PER_CELL} "
                   f"bytes per cell); coarsen it ({coarsen_hint(grid.kind)}) or raise "
                   "max_cells if the machine has the memory")
    if contact is None or body is None:
        return
    if grid.kind == "rebound":
        return  # gap_cells: see _check_gap_cells
    eta_r = contact.eta * body.radius
    h = wall_spacing(grid, dom, body, contact)
    cells = eta_r / h
    key = "ny" if grid.kind == "uniform" else "y_bands"
    if cells < MIN_GAP_CELLS:
        need = f"dy <= {eta_r / MIN_GAP_CELLS:.6g} m"
        if grid.kind == "uniform":
            need += f", ny >= {math.ceil(MIN_GAP_CELLS * dom.height / eta_r - 1e-9):_}"
        err.append(f"[grid] {key} / [contact] eta: the contact cut-off eta R = {eta_r:.6g} m is "
                   f"resolved by {cells:.3g} cells at the bottom wall (dy = {h:.6g} m); at "
                   f"least {MIN_GAP_CELLS} are needed ({need}); use [grid] kind = \"rebound\" "
                   f"with gap_cells >= {GAP_CELLS_ADVISED}, or refine the wall band")
    elif cells < GAP_CELLS_ADVISED:
        warn.append(f"[grid] {key}: only {cells:.3g} cells across eta R = {eta_r:.6g} m at the "
                    f"bottom wall ({GAP_CELLS_ADVISED} advised)")


def _check_gap_cells(grid: GridSpec, err: list[str], warn: list[str]) -> None:
    """kind = "rebound": gap_cells cells across eta R (needs nothing but the grid)."""
    if grid.gap_cells < MIN_GAP_CELLS:
        err.append(f"[grid] gap_cells = {grid.gap_cells}: the contact cut-off eta R needs at "
                   f"least {MIN_GAP_CELLS} cells across it ({GAP_CELLS_ADVISED} advised, the "
                   "seed's resolution)")
    elif grid.gap_cells < GAP_CELLS_ADVISED:
        warn.append(f"[grid] gap_cells = {grid.gap_cells}: fewer than {GAP_CELLS_ADVISED} "
                    "cells across eta R (the seed's resolution); the lubrication film is "
                    "under-resolved")


def coarsen_hint(kind: str) -> str:
    """Which keys of a grid ``kind`` make it coarser."""
    return {"uniform": "lower nx, ny",
            "banded": "larger h in x_bands / y_bands, or a larger ratio",
            "rebound": "lower cells_per_diameter, gap_cells, x_gap_cells_per_radius, or a "
                       "larger ratio"}[kind]


def format_bytes(n: float) -> str:
    """``n`` bytes as "2.4 GB" (decimal units)."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n} B"


def _check_fluid(fluid: Fluid, body: Body | None, dom: Domain | None, err: list[str]) -> None:
    if fluid.target_stokes is None or body is None or dom is None:
        return
    st = fluid.target_stokes
    if body.density <= fluid.density or fluid.gravity <= 0:
        err.append(f"[fluid] target_stokes = {st!r}: needs a settling body ([body] density "
                   f"= {body.density!r} must exceed [fluid] density = {fluid.density!r}, and "
                   f"gravity = {fluid.gravity!r} must be > 0); give [fluid] viscosity instead")
        return
    try:
        _viscosity_from_stokes(fluid, body, dom)
    except (ValueError, ArithmeticError) as e:
        err.append(f"[fluid] target_stokes = {st!r}: cannot solve for the viscosity ({e}); "
                   "give [fluid] viscosity instead")


def _check_run(run: Run, body: Body | None, has_contact: bool, err: list[str],
               warn: list[str]) -> None:
    if run.stop == "rebound":
        if not has_contact:
            err.append('[run] stop = "rebound": needs a [contact] table')
        if body is not None and (body.motion != "free" or "y" not in body.dofs):
            err.append('[run] stop = "rebound": needs a free body with "y" in [body] dofs')
    if run.dt is not None and run.dt_max is not None and run.dt > run.dt_max:
        err.append(f"[run] dt = {run.dt!r}: larger than dt_max = {run.dt_max!r}")
    if run.dt is not None and run.dt > run.t_end:
        err.append(f"[run] dt = {run.dt!r}: larger than t_end = {run.t_end!r}")
    elif run.dt is not None and run.stop != "steady":
        _warn_forced_dt_steps(run, warn)


def _warn_forced_dt_steps(run: Run, warn: list[str]) -> None:
    """A forced dt whose steps to t_end exceed max_steps: the run stops at max_steps (an
    incomplete run), say where."""
    steps = math.ceil(run.t_end / run.dt * (1.0 - 1e-12))
    if steps <= run.max_steps:
        return
    warn.append(f"[run] dt = {run.dt!r}: t_end / dt = {steps:_} steps, more than max_steps = "
                f"{run.max_steps:_}: the run will stop at max_steps, at t = "
                f"{run.max_steps * run.dt:.6g} s instead of t_end = {run.t_end!r} s "
                f"(status \"incomplete\"); raise max_steps to at least {steps:_}, raise dt "
                "or lower t_end")


# --- entry points ---------------------------------------------------------------------------

def parse_scene(data: Mapping[str, Any], source: str | None = None) -> Scene:
    """Validate a scene mapping (as read from TOML) and return the Scene. ``None`` values
    count as absent keys. Raises one SceneError listing every problem."""
    if not isinstance(data, Mapping):
        raise SceneError([f"scene: expected a table of tables, got {_describe(data)}"], source)
    err: list[str] = []
    warn: list[str] = []
    allowed = [k.name for k in TOP_KEYS] + list(TABLES)
    for k in data:
        if k not in allowed:
            word = str(k)
            m = difflib.get_close_matches(word, allowed, n=1, cutoff=0.6)
            hint = f" (did you mean '{m[0]}'?)" if m else ""
            what = "table" if isinstance(data[k], Mapping) else "key"
            err.append(f"[{word}]: unknown {what}{hint}; allowed top-level keys and tables: "
                       f"{', '.join(allowed)}")
    top: dict[str, Any] = {}
    for key in TOP_KEYS:
        v = data.get(key.name)
        if v is None:
            if key.required:
                err.append(f"{key.name}: required key missing ({key.allowed()}: {key.doc})")
            top[key.name] = key.default if not key.required else None
            continue
        try:
            top[key.name] = _check_value(key, v)
        except _Invalid as e:
            err.append(_key_error(key.name, key, v, str(e)))
            continue
        if key.name == "name" and not NAME_PATTERN.match(v):
            err.append(f"name = {_show(v)}: allowed: 1 to 100 letters, digits, '.', '_', '-' "
                       "(not starting with '.', '_' or '-')")
    objs: dict[str, Any] = {}
    for tbl in TABLES.values():
        raw = data.get(tbl.name)
        if raw is None:
            if tbl.required:
                err.append(f"[{tbl.name}]: required table missing ({tbl.doc})")
                objs[tbl.name] = None
            else:
                objs[tbl.name] = tbl.cls() if tbl.name == "output" else None
            continue
        vals = _parse_table(tbl, raw, err)
        objs[tbl.name] = tbl.cls(**vals) if vals is not None else None
    contact_given = data.get("contact") is not None

    n0 = len(err)
    dom = objs["domain"]
    if dom is not None:
        _check_domain(dom, err)
        if len(err) > n0:
            dom = None
    body, contact, grid = objs["body"], objs["contact"], objs["grid"]
    if body is not None and dom is not None:
        n1 = len(err)
        _check_body(body, dom, err)
        if len(err) > n1:
            body = None
    if contact is not None:
        _check_contact(contact, body, dom, err, warn)
    if grid is not None and dom is not None and not (contact_given and contact is None):
        _check_grid(grid, dom, body, contact, err, warn)
    if grid is not None and grid.kind == "rebound" and contact_given:
        _check_gap_cells(grid, err, warn)
    if objs["fluid"] is not None:
        _check_fluid(objs["fluid"], body, dom, err)
    if objs["run"] is not None:
        _check_run(objs["run"], body, contact_given, err, warn)
        out = objs["output"]
        if out is not None and any(t > objs["run"].t_end for t in out.snapshot_times):
            warn.append(f"[output] snapshot_times: times after [run] t_end = "
                        f"{objs['run'].t_end!r} are never reached")
    if err:
        raise SceneError(err, source)
    return Scene(name=top["name"], description=top["description"], domain=objs["domain"],
                 grid=objs["grid"], fluid=objs["fluid"], body=objs["body"],
                 contact=objs["contact"], run=objs["run"], output=objs["output"],
                 warnings=tuple(warn), source=source)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file. Raises SceneError (never anything else) for an
    unreadable file, a TOML syntax error or an invalid scene."""
    src = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except OSError as e:
        raise SceneError([f"cannot read the file ({e.strerror or e})"], src) from None
    except UnicodeDecodeError as e:
        raise SceneError([f"the file is not UTF-8 text ({e})"], src) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError([f"TOML syntax error: {e}"], src) from None
    return parse_scene(data, source=src)


# --- TOML writer (for the canonical dict) -----------------------------------------------------

def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def dump_toml(d: Mapping[str, Any]) -> str:
    """TOML text of a scene dict (scalars at the top, then one [table] each)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, Mapping)]
    for k, v in d.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{k}]", *(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())]
    return "\n".join(lines) + "\n"


# --- generated reference -------------------------------------------------------------------------

def _default_text(key: Key) -> str:
    if key.default is REQUIRED:
        return "one of group" if key.group else "**required**"
    if key.default is None:
        return "none"
    if isinstance(key.default, bool):
        return "`true`" if key.default else "`false`"
    if isinstance(key.default, str):
        return f'`"{key.default}"`'
    if isinstance(key.default, tuple):
        return "`" + json.dumps(list(key.default)) + "`"
    if isinstance(key.default, int):
        return f"`{key.default:_}`" if key.default >= 100_000 else f"`{key.default}`"
    return f"`{key.default!r}`"


def reference_markdown() -> str:
    """The key reference of ``scenes/README.md``, generated from :data:`TABLES`."""
    out = ["### Top level", "", "| key | type and range | default | unit | meaning |",
           "|---|---|---|---|---|"]
    out += [f"| `{k.name}` | {k.allowed()} | {_default_text(k)} | | {k.doc} |" for k in TOP_KEYS]
    for tbl in TABLES.values():
        req = "required table" if tbl.required else "optional table"
        out += ["", f"### `[{tbl.name}]` ({req}, `{tbl.cls.__name__}`)", "", tbl.doc, "",
                "| key | type and range | default | unit | meaning |", "|---|---|---|---|---|"]
        for k in tbl.keys:
            doc = k.doc
            if k.when:
                sel, opts = k.when
                doc += f" *(only with {sel} = {' or '.join(_show(o) for o in opts)})*"
            allowed, doc = (t.replace("|", "\\|") for t in (k.allowed(), doc))
            out.append(f"| `{k.name}` | {allowed} | {_default_text(k)} | {k.unit} | {doc} |")
    return "\n".join(out) + "\n"


README_BEGIN = "<!-- BEGIN GENERATED KEY REFERENCE (python -m core.scene --reference) -->"
README_END = "<!-- END GENERATED KEY REFERENCE -->"


def main(argv: list[str] | None = None) -> int:
    """``python -m core.scene FILE...``: validate files; ``--reference``: print the keys."""
    args = sys.argv[1:] if argv is None else argv
    if args == ["--reference"]:
        print(reference_markdown(), end="")
        return 0
    if not args:
        print("usage: python -m core.scene FILE.toml... | --reference", file=sys.stderr)
        return 2
    status = 0
    for path in args:
        try:
            s = load_scene(path)
        except SceneError as e:
            print(e, file=sys.stderr)
            status = 1
            continue
        print(f"{path}: ok, {s.name}, {grid_shape(s)[0]} x {grid_shape(s)[1]} cells, "
              f"mu = {s.fluid_viscosity:.6g} Pa s, hash {s.hash()[:12]}")
        for w in s.warnings:
            print(f"{path}: warning: {w}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
