"""The validated scene: :class:`Scene`, its canonical form and identity, and the quantities
derived from it (the viscosity of a ``target_stokes`` scene, the estimated terminal
velocity, the symmetry lines the body lies on, the grid size and memory).

A Scene is only ever made by ``core.scene.parse.parse_scene`` (so it is always valid);
:meth:`Scene.with_overrides` goes through it again.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from core.scene.gridding import grid_shape
from core.scene.schema import (
    BYTES_PER_CELL,
    ON_LINE_RTOL,
    SIDES,
    TABLES,
    TOP_KEYS,
    Body,
    Contact,
    Domain,
    Fluid,
    GridSpec,
    Lubrication,
    Output,
    Run,
    SceneError,
    unknown_key,
)
from core.scene.text import dump_toml
from theory import drag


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
    lubrication: Lubrication | None = None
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
                errors.append(unknown_key(f"override {path!r}", parts[0],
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
        from core.scene.parse import parse_scene  # parse builds Scenes: imported when used

        return parse_scene(d, source=src)

    # derived quantities
    @property
    def body_symmetry_sides(self) -> tuple[str, ...]:
        """Symmetry sides on which the body centre lies (the body is then cut by them:
        a half-disc for one side)."""
        return symmetry_sides(self.domain, self.body)

    @property
    def confinement_half_width(self) -> float:
        """Half-width ``l`` of the channel used by the drag estimate: ``x_max - x`` with a
        left symmetry side, ``x - x_min`` with a right one, half the domain width otherwise."""
        return channel_half_width(self.domain, self.body)

    @cached_property
    def fluid_viscosity(self) -> float:
        """The viscosity: given, or solved from ``target_stokes`` (theory/drag.py)."""
        if self.fluid.viscosity is not None:
            return self.fluid.viscosity
        return viscosity_from_stokes(self.fluid, self.body, self.domain)

    @cached_property
    def estimated_terminal_velocity(self) -> float | None:
        """Estimated settling speed (m/s) from theory/drag.py, None if the body does not settle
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


def symmetry_sides(dom: Domain, body: Body) -> tuple[str, ...]:
    """:attr:`Scene.body_symmetry_sides` of a domain and a body."""
    tol = ON_LINE_RTOL * body.radius
    dist = {"left": body.x - dom.x_min, "right": dom.x_max - body.x,
            "bottom": body.y - dom.y_min, "top": dom.y_max - body.y}
    return tuple(s for s in SIDES if dom.side(s) == "symmetry" and abs(dist[s]) <= tol)


def channel_half_width(dom: Domain, body: Body) -> float:
    """:attr:`Scene.confinement_half_width` of a domain and a body."""
    if dom.left == "symmetry" and dom.right != "symmetry":
        return dom.x_max - body.x
    if dom.right == "symmetry" and dom.left != "symmetry":
        return body.x - dom.x_min
    return 0.5 * dom.width


def viscosity_from_stokes(fluid: Fluid, body: Body, dom: Domain) -> float:
    """The viscosity that gives ``fluid.target_stokes`` (theory/drag.py); raises ValueError or
    ArithmeticError where the estimate does not apply."""
    return drag.viscosity_for_stokes(fluid.target_stokes, body.radius, body.density,
                                     fluid.density, fluid.gravity, channel_half_width(dom, body))

