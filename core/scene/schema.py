"""The scene's key schema: every table and key a scene file may hold, declared once.

:data:`TABLES` (``[domain] [grid] [fluid] [body] [contact] [run] [output]``) and
:data:`TOP_KEYS` declare each key's type, range or choices, default, unit and meaning
(:class:`Key`); ``core.scene.parse`` validates values against them, ``core.scene.text``
generates the key reference of ``scenes/README.md`` from them, and the frozen dataclasses
below (one per table) are what the solver reads.

The message helpers at the end (:func:`show_value`, :func:`describe_value`,
:func:`unknown_key`, :func:`key_paths`, :func:`name_error`) are public: every validator of
scene keys (the scene parser, :meth:`Scene.with_overrides`, the sweep specs of
``verification/sweep.py``) words its messages with them.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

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
ON_LINE_RTOL = 1e-9  # a centre within 1e-9 R of a symmetry line lies on it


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
    wall_band: bool | None = None  # rebound: None (absent) = true

    @property
    def has_wall_band(self) -> bool:
        """A rebound grid resolves the film with its band across eta R unless told not to."""
        return self.wall_band is not False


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
    amplitude: float | None = None  # only for motion = "oscillating" (else None)
    frequency: float | None = None  # only for motion = "oscillating" (else None)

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
    pressure_coupling: str = "single"
    coupling_rtol: float | None = None  # only with pressure_coupling = "converged"
    viscous_solve: str = "exact"


@dataclass(frozen=True)
class Lubrication:
    model: str = "jeffrey-onishi"
    activation_cells: float = 4.0
    unforced_wall_rows: int = 1
    film_inertia: bool = True
    neck_cells_per_radius: float = 0.0
    contact_damping: str = "cutoff"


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
    Key("wall_band", _B, None, when=_K_REB,
        doc="the uniform band of gap_cells cells across eta R at the wall and the fine x band "
            "over the neck (absent = true); false: the body band reaches the wall (near-wall "
            "cells of the body's size), for a scene whose [lubrication] corrects the film "
            "(gap_cells and x_gap_cells_per_radius are then not used)"),
    Key("max_cells", _I, 4_000_000, lo=4,
        doc=f"refuse a grid with more cells (about {BYTES_PER_CELL} bytes per cell), "
            "before anything is allocated"),
))

_FLUID = Table("fluid", Fluid, True, "The fluid and gravity.", (
    _pos("density", "fluid density rho_f", "kg/m^3"),
    _pos("viscosity", "dynamic viscosity mu; give exactly one of viscosity, target_stokes",
         "Pa s", group="viscosity"),
    _pos("target_stokes", "the Stokes number St = rho* D V_t / (9 mu) to aim at: mu is "
         "solved from an estimate of V_t (theory/drag.py); the measured St is reported",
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
    Key("motion", _S, "free", choices=("free", "prescribed", "fixed", "oscillating"),
        doc='"free": Newton\'s law on `dofs`; "prescribed": constant `velocity`; "fixed": '
            'at rest; "oscillating": y(t) = y - amplitude sin(2 pi frequency t) about the '
            "initial centre y (no contact, velocity and angular_velocity 0)"),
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
    _pos("amplitude", "oscillating only: amplitude A of the motion along y; U_max = 2 pi f A, "
         "KC = U_max / (f D) = 2 pi A / D", "m", when=("motion", ("oscillating",))),
    _pos("frequency", "oscillating only: frequency f of the motion", "Hz",
         when=("motion", ("oscillating",))),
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
    Key("pressure_coupling", _S, "single", choices=("single", "converged"),
        doc='"single": one pass a step, the predictor using the previous pressure; '
            '"converged": the step\'s pressure iterated to its fixed point by GMRES '
            "(core/coupling.py), which removes the moving body's lag of several steps in the "
            "film, at one fluid step per iteration (for coarse grids)"),
    Key("coupling_rtol", _F, 1e-4, lo=0.0, hi=0.1, lo_open=True,
        when=("pressure_coupling", ("converged",)),
        doc="relative residual at which the step's pressure counts as converged"),
    Key("viscous_solve", _S, "exact", choices=("exact", "factorized"),
        doc='how the predictor solves its viscous Helmholtz problems (I - c L) du = r, c = '
            'theta nu dt: "exact": fast diagonalization (core/elliptic.py); "factorized": '
            "the approximate factorization (I - c Lx)(I - c Ly) du = r (Kim & Moin 1985, "
            "core/factorized.py), two O(N) tridiagonal sweeps, splitting error c^2 Lx Ly du "
            '= O(dt^3) a step (second order kept); not with stop = "steady"'),
))

_LUBRICATION = Table(
    "lubrication", Lubrication, False,
    "Optional: the sub-grid film correction (core/film.py): below the activation gap, the "
    "part of Jeffrey & Onishi's normal force the grid does not resolve, saturated at the "
    "contact cut-off eta R. Absent = no correction. Normal motion only (body dofs = [\"y\"]).",
    (Key("model", _S, "jeffrey-onishi", choices=("jeffrey-onishi",),
         doc="the exact Stokes resistance of a cylinder moving toward a wall (Jeffrey & "
             "Onishi 1981; the seed's eq. Flub is its leading term)"),
     Key("activation_cells", _F, 4.0, lo=0.5, hi=64.0,
         doc="the correction acts below this many near-wall cells of gap; the activation gap "
             "must lie between eta R and R"),
     Key("unforced_wall_rows", _I, 1, lo=0, hi=1,
         doc="the immersed boundary does not force the unknowns inside this many cell rows "
             "above the contact wall, so the fluid can leave a gap the grid does not resolve "
             "(the correction carries the film there; Kempe & Froehlich 2012); 0 forces them "
             "as elsewhere. The rows must lie below the activation gap"),
     Key("neck_cells_per_radius", _F, 0.0, lo=0.0, hi=400.0,
         doc="on a rebound grid without the wall band ([grid] wall_band = false), x cells per "
             "radius over the lubrication neck |x| < 0.3 R (0: the body's cells there too). "
             "The correction models the film's normal viscous force, not the fluid squeezed "
             "sideways out of the neck and back during a contact, which the body's cells "
             "make dissipate (coarse-rebound, T-CRB-4). The film's resolved share r(s) is "
             "then that grid's: measured for 50, on 10 to 30 cells per diameter, eta <= "
             "0.01125 and unforced_wall_rows = 1 (core.film.NECK_RESOLVED_FRACTION); "
             "anything else is refused"),
     Key("contact_damping", _S, "cutoff", choices=("cutoff", "gap"),
         doc="the film's damping while in contact: \"cutoff\" holds it at c(eta R), saturated "
             "at the contact cut-off as issue 17 specifies; \"gap\" takes it at the actual gap "
             "eta R + delta_n (floored at 1e-3 eta R), as the resolved DNS's film sees it. "
             "Saturated, a soft contact keeps too much of its speed once the grid no longer "
             "over-dissipates the contact (with the neck band): coarse-rebound runs \"gap\" "
             "with neck_cells_per_radius = 50 (core/film.py)"),
     Key("film_inertia", _B, True,
         doc="the body carries the film's inertia the grid does not resolve below the "
             "activation gap: the wall's share of potential flow's added mass, (C(h) - 1) "
             "rho_f pi R^2, times the unresolved share 1 - r (core/film.py); false: the "
             "viscous force alone"),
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
                            (_DOMAIN, _GRID, _FLUID, _BODY, _CONTACT, _LUBRICATION, _RUN,
                             _OUTPUT)}
TOP_KEYS: tuple[Key, ...] = (
    Key("name", _S, doc="scene name (letters, digits, '.', '_', '-'; at most 100; used in "
        "file names)"),
    Key("description", _S, "", doc="free text"),
)



# --- messages ---------------------------------------------------------------------------------

# an unknown-key message lists the allowed keys up to this many: every table's keys (the
# largest, [run], has 13), not the 60-odd dotted keys of an override
MAX_LISTED = 16


def describe_value(v: Any) -> str:
    """A value with its TOML kind, for "expected X, got ..." messages: ``float 1.5``."""
    kinds = {bool: "bool", int: "int", float: "float", str: "string", list: "array",
             tuple: "array", dict: "table"}
    kind = next((n for t, n in kinds.items() if isinstance(v, t)), type(v).__name__)
    text = repr(v)
    return f"{kind} {text if len(text) <= 60 else text[:57] + '...'}"


def show_value(v: Any) -> str:
    """A value as the user wrote it (strings in double quotes), cut at 60 characters."""
    text = json.dumps(v) if isinstance(v, str) else repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def value_hint(word: str, options: Iterable[str]) -> str:
    """`` (did you mean "x"?)`` for the closest allowed value, or an empty string."""
    m = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {show_value(m[0])}?)" if m else ""


def key_hint(word: str, allowed: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest allowed key, or an empty string."""
    m = difflib.get_close_matches(word, list(allowed), n=1, cutoff=0.6)
    return f" (did you mean '{m[0]}'?)" if m else ""


def unknown_key(path: str, word: str, allowed: Iterable[str], what: str = "key") -> str:
    """``<path>: unknown key (did you mean 'x'?); allowed: a, b, c``; beyond
    :data:`MAX_LISTED` allowed keys (all dotted scene keys, say) the list is replaced by a
    pointer to the key reference."""
    allowed = list(allowed)
    listing = ", ".join(allowed) if len(allowed) <= MAX_LISTED else "see scenes/README.md"
    return f"{path}: unknown {what}{key_hint(word, allowed)}; allowed: {listing}"


def key_paths() -> list[str]:
    """Every key a scene may set, as the dotted path of an override: ``name``,
    ``description``, ``domain.x_min``, ..., ``output.vtk``."""
    return [k.name for k in TOP_KEYS] + [f"{t}.{k.name}" for t, tbl in TABLES.items()
                                         for k in tbl.keys]


def name_error(value: str) -> str | None:
    """The message for a ``name`` that :data:`NAME_PATTERN` refuses (it is used in file
    names), or None when it is valid."""
    if NAME_PATTERN.match(value):
        return None
    return (f"name = {show_value(value)}: allowed: 1 to 100 letters, digits, '.', '_', '-' "
            "(not starting with '.', '_' or '-')")
