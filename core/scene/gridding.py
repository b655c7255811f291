"""The grid a scene declares: its size in closed form (nothing allocated) and its
construction.

:func:`grid_shape` counts the cells with ``core.grid``'s own band rule
(:func:`core.grid.banded_cell_count`, :func:`core.grid.rebound_cell_counts`: the widths of
each axis, never the grid), so the validation can refuse a grid too large for the memory
(``[grid] max_cells``) before anything is allocated, and the count is the one
:func:`build_grid` then builds (tests/test_scene.py checks both agree on random scenes).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from core import grid as g
from core.scene.schema import Body, Contact, Domain, GridSpec

if TYPE_CHECKING:
    from core.scene.model import Scene


def grid_shape(scene: Scene) -> tuple[int, int]:
    """(nx, ny) of the grid the scene declares, computed without building it."""
    (nx, _), (ny, _) = axis_counts(scene.grid, scene.domain, scene.body, scene.contact,
                                   neck_cells_per_radius(scene.lubrication))
    return nx, ny


def neck_cells_per_radius(lub) -> float:
    """The x cells per radius over the neck of a film correction's grid (``[lubrication]
    neck_cells_per_radius``; 0: none, and without [lubrication])."""
    return float(lub.neck_cells_per_radius) if lub is not None else 0.0


def axis_counts(grid: GridSpec, dom: Domain, body: Body | None, contact: Contact | None,
                neck_cells: float = 0.0) -> tuple[tuple[int, float], tuple[int, float]]:
    """``((nx, x_end), (ny, y_end))``: the cells along x and y and where the bands end (in
    domain coordinates; the domain's end for a uniform grid). Raises ValueError (with the
    reason) when an axis cannot be closed at the ratio; a rebound grid needs the body and
    the contact."""
    if grid.kind == "uniform":
        return (grid.nx, dom.x_max), (grid.ny, dom.y_max)
    if grid.kind == "banded":
        return (_banded_count(dom.x_min, dom.x_max, grid.x_bands, grid.ratio),
                _banded_count(dom.y_min, dom.y_max, grid.y_bands, grid.ratio))
    (nx, px), (ny, py) = g.rebound_cell_counts(
        body.radius, contact.eta, dom.width, dom.height, body.y - dom.y_min,
        grid.cells_per_diameter, grid.gap_cells, grid.x_gap_cells_per_radius, grid.ratio,
        grid.has_wall_band, neck_cells)
    return (nx, px + dom.x_min), (ny, py + dom.y_min)


def _banded_count(lo: float, hi: float, bands, ratio: float) -> tuple[int, float]:
    """``core.grid.banded_cell_count``; bands it refuses (already reported by the band
    checks of ``core.scene.sanity``) are counted roughly, so the other checks still run."""
    try:
        return g.banded_cell_count(lo, hi, bands, ratio)
    except g.BandError:
        return int(g.rough_cell_count(bands)) + 1, bands[-1][1]


def wall_spacing(grid: GridSpec, dom: Domain, body: Body, contact: Contact | None) -> float:
    """Wall-normal cell size at the bottom wall y = y_min (rebound needs the contact)."""
    if grid.kind == "uniform":
        return dom.height / grid.ny
    if grid.kind == "banded":
        return grid.y_bands[0][2]
    h_body = 2.0 * body.radius / grid.cells_per_diameter
    if not grid.has_wall_band:
        return h_body
    return g.wall_band(body.radius, contact.eta, grid.gap_cells, h_body)[1]


def film_spacing(grid: GridSpec, dom: Domain, body: Body, contact: Contact) -> float:
    """The cell side ``Delta`` at the gap below the body that a film correction
    (``core/film.py``) counts cells of: the larger of the wall-normal cell at the wall and
    the cell along x at the body's centre (the calibration's cells are square there)."""
    if grid.kind == "uniform":
        return max(dom.width / grid.nx, dom.height / grid.ny)
    if grid.kind == "banded":
        return max(grid.x_bands[0][2], grid.y_bands[0][2])
    h_body = 2.0 * body.radius / grid.cells_per_diameter
    if not grid.has_wall_band:
        return h_body
    h_neck = min(body.radius / grid.x_gap_cells_per_radius, h_body)
    return max(wall_spacing(grid, dom, body, contact), h_neck)


def build_grid(scene: Scene) -> g.Grid:
    """The ``core.grid.Grid`` the scene declares (call only on a validated scene)."""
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
                        gs.ratio, bc_x, bc_y, gs.has_wall_band,
                        neck_cells_per_radius(scene.lubrication))
    if d.x_min == 0.0 and d.y_min == 0.0:
        return g0
    return g.Grid(g.Axis(g0.x.faces + d.x_min, *bc_x), g.Axis(g0.y.faces + d.y_min, *bc_y))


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
