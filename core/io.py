"""Output of a run: fields as VTK rectilinear grids (``.vtr``) with a ``.pvd`` time
collection (through pyvista), off-screen PNG snapshots, raw fields as ``.npz``, time series
as CSV, and the :class:`FieldWriter` that a running simulation calls after each step.

Fields on the MAC grid (``core/grid.py``: padded arrays, one ghost layer each side) become
*cell data* of a rectilinear grid whose points are the face coordinates (``nx+1`` by
``ny+1`` points, ``nx`` by ``ny`` cells, one layer in z):

- ``pressure``: ``rho_f * p`` in Pa (``p`` is the kinematic pressure of ``FluidState``);
- ``velocity``: ``(u, v, 0)`` at the cell centres, the mean of the two faces of each cell
  (exact linear interpolation: a centre is the midpoint of its faces, also on stretched
  grids);
- ``vorticity``: ``dv/dx - du/dy`` at the cell centres, the mean of the four corner values;
  the corner values (the MAC grid's natural vorticity, from the boundary-filled ghosts, so
  wall vorticity included) are also written as *point data* ``vorticity_node``;
- ``solid_fraction``: the exact area fraction of each cell covered by the disc, if a body is
  given (``core/ibm.py``'s closed form);
- anything in ``extra`` (cell arrays ``(nx, ny)`` or point arrays ``(nx+1, ny+1)``).

VTK arrays are flattened x fastest (Fortran order). The time and the step are field data
(``TimeValue``, ``step``).

Everything here only *reads* the simulation state, so writing fields never changes a run.
Raw fields go under the run's output directory (``out/`` is git-ignored, never committed).
pyvista and matplotlib are imported only when a file that needs them is written.

Driver hook: ``fw = field_writer(sim, out_dir)`` (None unless ``[output] fields_every`` or
``snapshot_times`` is set), ``fw.start(sim)`` before the first step (it writes the initial
state, or after a restart drops the records later than the restored time) and
``fw.after_step(sim)`` after each step; ``Simulation.run`` makes these calls. The writer
is one per simulation (kept as ``sim.field_writer``) and idempotent per step, so a caller
that writes the final state too (``python -m core run --vtk``) never writes a step twice.

Headless rendering: with no X display, VTK >= 9.4 tries X first, warns, and falls back to
EGL (Mesa llvmpipe here); :func:`snapshot_png` selects the EGL (else OSMesa) render window
up front, which is silent and works on this machine, and falls back to matplotlib
(``pcolormesh`` on the stretched grid) if pyvista cannot render.
"""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from core import atomic
from core.fluid import FluidState
from core.grid import Grid

FIELD_NAMES = ("pressure", "velocity", "vorticity")  # always written (cell data)
SNAPSHOT_FIELDS = {  # name: (label, colormap, symmetric colour range)
    "vorticity": ("vorticity [1/s]", "RdBu_r", True),
    "speed": ("speed [m/s]", "viridis", False),
    "pressure": ("pressure [Pa]", "coolwarm", True),
    "solid_fraction": ("solid fraction", "Greys", False),
}
CLIM_PERCENTILE = 99.0  # colour range: this percentile of |value| over the cells in view


class Disc(NamedTuple):
    """Where the body is, for the solid fraction and the pictures. ``cutoff``: the contact
    cut-off ``eta R`` (drawn as a line above the wall), ``wall_y``: the contact wall."""

    x: float
    y: float
    radius: float
    cutoff: float | None = None
    wall_y: float | None = None


def disc_of(sim) -> Disc | None:
    """The :class:`Disc` of a :class:`core.simulation.Simulation` (None without a body)."""
    b, s = getattr(sim, "body", None), getattr(sim, "body_state", None)
    if b is None or s is None:
        return None
    c = b.contact
    return Disc(float(s.x), float(s.y), float(b.radius),
                None if c is None else float(c.eta * b.radius),
                None if c is None else float(c.wall_y))


def _as_disc(body) -> Disc | None:
    if body is None or isinstance(body, Disc):
        return body
    return Disc(*(float(q) for q in body))


# --- fields at cell centres and nodes (plain numpy) ---------------------------------------------

def cell_velocity(grid: Grid, state: FluidState) -> tuple[np.ndarray, np.ndarray]:
    """``u, v`` at the cell centres, shape ``(nx, ny)`` each."""
    nx, ny = grid.shape
    u, v = state.u, state.v
    uc = 0.5 * (u[1:nx + 1, 1:ny + 1] + u[2:nx + 2, 1:ny + 1])
    vc = 0.5 * (v[1:nx + 1, 1:ny + 1] + v[1:nx + 1, 2:ny + 2])
    return uc, vc


def node_vorticity(grid: Grid, state: FluidState) -> np.ndarray:
    """``dv/dx - du/dy`` at the cell corners (faces x faces), shape ``(nx+1, ny+1)``.

    Corner ``(i, j)`` is padded face ``(I, J) = (i+1, j+1)``; ``v[I-1:I+1, J]`` and
    ``u[I, J-1:J+1]`` straddle it at the centre distances ``dxf[I]``, ``dyf[J]``. The ghosts
    must hold the boundary conditions (they do after every fluid step)."""
    nx, ny = grid.shape
    g = grid.geometry()
    u, v = state.u, state.v
    dvdx = (v[1:nx + 2, 1:ny + 2] - v[0:nx + 1, 1:ny + 2]) / g["dxf"][1:nx + 2, None]
    dudy = (u[1:nx + 2, 1:ny + 2] - u[1:nx + 2, 0:ny + 1]) / g["dyf"][None, 1:ny + 2]
    return dvdx - dudy


def cell_vorticity(grid: Grid, state: FluidState) -> np.ndarray:
    """Vorticity at the cell centres: the mean of the four corners (bilinear at the
    midpoint), shape ``(nx, ny)``."""
    w = node_vorticity(grid, state)
    return 0.25 * (w[:-1, :-1] + w[1:, :-1] + w[:-1, 1:] + w[1:, 1:])


def solid_fraction(grid: Grid, body) -> np.ndarray:
    """Exact fraction of each cell covered by the disc, shape ``(nx, ny)``."""
    from core.ibm import rectangle_fraction

    d = _as_disc(body)
    xf, yf = grid.x.faces, grid.y.faces
    return rectangle_fraction(xf[:-1, None], xf[1:, None], yf[None, :-1], yf[None, 1:],
                              d.x, d.y, d.radius)


def cell_fields(grid: Grid, state: FluidState, rho_f: float, body=None
                ) -> dict[str, np.ndarray]:
    """The cell data of :func:`write_vtr` as ``(nx, ny[, 3])`` arrays."""
    nx, ny = grid.shape
    uc, vc = cell_velocity(grid, state)
    out = {"pressure": float(rho_f) * state.p[1:nx + 1, 1:ny + 1],
           "velocity": np.stack([uc, vc, np.zeros_like(uc)], axis=-1),
           "vorticity": cell_vorticity(grid, state)}
    if body is not None:
        out["solid_fraction"] = solid_fraction(grid, body)
    return out


# --- VTK ---------------------------------------------------------------------------------------

def _flat(a: np.ndarray) -> np.ndarray:
    """(nx, ny[, k]) -> VTK order (x fastest)."""
    if a.ndim == 3:
        return np.ascontiguousarray(a.transpose(1, 0, 2).reshape(-1, a.shape[2]))
    return np.ascontiguousarray(a.ravel(order="F"))


def to_pyvista(grid: Grid, state: FluidState, rho_f: float, extra: Mapping | None = None,
               body=None):
    """A ``pyvista.RectilinearGrid`` of the fields (see the module docstring)."""
    import pyvista as pv

    nx, ny = grid.shape
    mesh = pv.RectilinearGrid(grid.x.faces, grid.y.faces, np.array([0.0]))
    for k, a in cell_fields(grid, state, rho_f, body).items():
        mesh.cell_data[k] = _flat(a)
    mesh.point_data["vorticity_node"] = _flat(node_vorticity(grid, state))
    for k, a in (extra or {}).items():
        a = np.asarray(a, dtype=float)
        if a.shape[:2] == (nx, ny):
            mesh.cell_data[k] = _flat(a)
        elif a.shape[:2] == (nx + 1, ny + 1):
            mesh.point_data[k] = _flat(a)
        else:
            raise ValueError(f"extra field {k!r}: shape {a.shape}; cell data is ({nx}, {ny}),"
                             f" point data ({nx + 1}, {ny + 1})")
    mesh.field_data["TimeValue"] = np.array([state.t])
    mesh.field_data["step"] = np.array([state.step])
    mesh.field_data["rho_f"] = np.array([float(rho_f)])
    d = _as_disc(body)
    if d is not None:
        mesh.field_data["body"] = np.array([d.x, d.y, d.radius])
    return mesh


def write_vtr(path: str | Path, grid: Grid, state: FluidState, rho_f: float,
              extra: Mapping | None = None, body=None) -> Path:
    """Write the fields of ``state`` as a ``.vtr`` file (atomically); return its path."""
    path = Path(path)
    if path.suffix != ".vtr":
        raise ValueError(f"{path}: a VTK rectilinear grid file ends with .vtr")
    mesh = to_pyvista(grid, state, rho_f, extra, body)
    with atomic.atomic_path(path, suffix=".vtr") as tmp:
        mesh.save(str(tmp), binary=True)
    return path


def read_vtr(path: str | Path):
    """Read a ``.vtr`` file back (a ``pyvista.RectilinearGrid``)."""
    import pyvista as pv

    return pv.read(str(path))


class PvdCollection:
    """A ``.pvd`` collection (ParaView's time series index) of data files.

    Each :meth:`add` rewrites the XML atomically (``core/atomic.py``), so a
    killed run leaves a valid collection of the files written so far. File names are stored
    relative to the ``.pvd``'s directory. ``resume=True`` reads an existing collection (a
    restarted run); :meth:`truncate` drops the entries after a time (those a restarted run
    will write again).
    """

    def __init__(self, path: str | Path, resume: bool = False):
        self.path = Path(path)
        self.entries: list[tuple[float, str, int]] = []  # (time, relative file, part)
        if resume and self.path.exists():
            self.entries = self.read(self.path)

    @staticmethod
    def read(path: str | Path) -> list[tuple[float, str, int]]:
        root = ET.parse(path).getroot()
        return [(float(ds.get("timestep")), ds.get("file"), int(ds.get("part", "0")))
                for ds in root.iter("DataSet")]

    @property
    def times(self) -> list[float]:
        return [e[0] for e in self.entries]

    @property
    def files(self) -> list[Path]:
        return [self.path.parent / e[1] for e in self.entries]

    def __len__(self) -> int:
        return len(self.entries)

    def add(self, file: str | Path, t: float, part: int = 0) -> None:
        rel = Path(os.path.relpath(Path(file).absolute(), self.path.parent.absolute()))
        rel_s = rel.as_posix()
        self.entries = [e for e in self.entries if not (e[1] == rel_s and e[2] == part)]
        self.entries.append((float(t), rel_s, int(part)))
        self.entries.sort(key=lambda e: (e[0], e[2]))
        self.write()

    def truncate(self, t_max: float) -> None:
        """Drop the entries with a time above ``t_max``."""
        self.entries = [e for e in self.entries if e[0] <= t_max]
        self.write()

    def write(self) -> None:
        root = ET.Element("VTKFile", type="Collection", version="0.1",
                          byte_order="LittleEndian")
        col = ET.SubElement(root, "Collection")
        for t, f, part in self.entries:
            ET.SubElement(col, "DataSet", timestep=repr(t), group="", part=str(part), file=f)
        ET.indent(root)
        text = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
        atomic.write_text(self.path, text)


# --- raw fields, series, JSON -------------------------------------------------------------------

def write_fields_npz(path: str | Path, grid: Grid, state: FluidState, rho_f: float,
                     body=None) -> Path:
    """The raw padded fields (``u, v, p`` kinematic, ``t``, ``step``), the face coordinates
    and the body position, atomically. :func:`read_fields_npz` reads them back."""
    path = Path(path)
    d: dict[str, Any] = {"u": state.u, "v": state.v, "p": state.p, "t": np.array(state.t),
                         "step": np.array(state.step), "x_faces": grid.x.faces,
                         "y_faces": grid.y.faces, "rho_f": np.array(float(rho_f))}
    disc = _as_disc(body)
    if disc is not None:
        d["body"] = np.array([disc.x, disc.y, disc.radius])
    with atomic.atomic_path(path, suffix=".npz") as tmp:
        np.savez(tmp, **d)
    return path


def read_fields_npz(path: str | Path) -> tuple[FluidState, dict[str, np.ndarray]]:
    """``(state, meta)`` of a :func:`write_fields_npz` file (meta: faces, rho_f, body)."""
    with np.load(path, allow_pickle=False) as z:
        st = FluidState.from_arrays({k: z[k] for k in ("u", "v", "p", "t", "step")})
        meta = {k: np.array(z[k]) for k in z.files if k not in ("u", "v", "p", "t", "step")}
    return st, meta


def write_series_csv(path: str | Path, series: Mapping[str, Sequence[float]],
                     keys: Iterable[str] | None = None) -> Path:
    """Columns of equal length as CSV (a header line, ``%.17g``: floats round-trip
    exactly; NaN as ``nan``), atomically. The format of the run's ``series.csv``."""
    path = Path(path)
    keys = list(keys) if keys is not None else list(series)
    cols = [np.asarray(series[k], dtype=float) for k in keys]
    n = {c.size for c in cols}
    if len(n) > 1:
        lengths = {k: c.size for k, c in zip(keys, cols, strict=True)}
        raise ValueError(f"series columns of different lengths: {lengths}")
    rows = np.column_stack(cols) if cols and cols[0].size else np.empty((0, len(keys)))
    with atomic.atomic_path(path) as tmp:
        np.savetxt(tmp, rows, delimiter=",", header=",".join(keys), comments="", fmt="%.17g")
    return path


def read_series_csv(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a series CSV (``series.csv`` of a run) as float arrays."""
    path = Path(path)
    with path.open() as f:
        keys = f.readline().strip().split(",")
        body = f.read()
    data = (np.loadtxt(body.splitlines(), delimiter=",", ndmin=2) if body.strip()
            else np.empty((0, len(keys))))
    return {k: data[:, i].copy() for i, k in enumerate(keys)}


def write_json(path: str | Path, obj: Any) -> Path:
    """JSON (sorted keys, NaN/inf as null), atomically."""
    return atomic.write_json(path, _jsonable(obj))


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (np.floating, np.integer)):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


# --- PNG snapshots ------------------------------------------------------------------------------

def _prepare_headless() -> None:
    """Choose VTK's off-screen render window before the first one is made: without a
    display, EGL (GPU or Mesa llvmpipe), else OSMesa. Without this, VTK >= 9.4 first tries
    X, prints 'bad X server connection' and then falls back to EGL anyway."""
    if os.environ.get("DISPLAY") or os.environ.get("VTK_DEFAULT_OPENGL_WINDOW"):
        return
    import vtk

    for cls in ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow"):
        if hasattr(vtk, cls):
            os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = cls
            return


def _view_box(name_or_box, grid: Grid, disc: Disc | None, mirrored: bool, zoom: float,
              aspect: float) -> tuple[str, tuple[float, float, float, float]]:
    x0, x1 = grid.x.faces[0], grid.x.faces[-1]
    y0, y1 = grid.y.faces[0], grid.y.faces[-1]
    if mirrored:
        x0 = 2.0 * x0 - x1
    if not isinstance(name_or_box, str):
        return "view", tuple(float(q) for q in name_or_box)
    if name_or_box == "domain":
        return "domain", (x0, x1, y0, y1)
    if disc is None:
        raise ValueError(f"view {name_or_box!r} needs a body")
    R = disc.radius
    if name_or_box == "body":  # the body and its near wake: 4 R each side, above the wall
        h = 4.0 * R
        bottom = max(disc.y - h, y0 - 0.05 * h)
        return "body", (disc.x - h * aspect, disc.x + h * aspect, bottom, bottom + 2.0 * h)
    if name_or_box == "gap":  # wall to the bottom of the disc, at least 2 zoom R high
        wall = disc.wall_y if disc.wall_y is not None else y0
        gap = max(disc.y - R - wall, 0.0)
        h = max(2.0 * zoom * R, 1.25 * gap + zoom * R)
        bottom = wall - 0.05 * h
        return "gap zoom", (disc.x - 0.5 * h * aspect, disc.x + 0.5 * h * aspect,
                            bottom, bottom + h)
    raise ValueError(f"view {name_or_box!r}: 'domain', 'body', 'gap' or (x0, x1, y0, y1)")


def _snapshot_data(grid: Grid, state: FluidState, field: str, rho_f: float | None,
                   disc: Disc | None, mirror: bool):
    if field not in SNAPSHOT_FIELDS:
        raise ValueError(f"field {field!r}: allowed {tuple(SNAPSHOT_FIELDS)}")
    label, cmap, sym = SNAPSHOT_FIELDS[field]
    nx, ny = grid.shape
    sign = 1.0
    if field == "vorticity":
        val, sign = cell_vorticity(grid, state), -1.0  # odd under x -> -x
    elif field == "speed":
        uc, vc = cell_velocity(grid, state)
        val = np.hypot(uc, vc)
    elif field == "pressure":
        val = state.p[1:nx + 1, 1:ny + 1] * (rho_f if rho_f is not None else 1.0)
        if rho_f is None:
            label = "kinematic pressure [m^2/s^2]"
    else:
        if disc is None:
            raise ValueError("field 'solid_fraction' needs a body")
        val = solid_fraction(grid, disc)
    xf, yf = grid.x.faces, grid.y.faces
    discs = [disc] if disc is not None else []
    if mirror:  # the half domain of a symmetry line, and its mirror image
        xm = 2.0 * xf[0] - xf[::-1]
        xf = np.concatenate([xm[:-1], xf])
        val = np.concatenate([sign * val[::-1], val], axis=0)
        if disc is not None and disc.x != grid.x.faces[0]:
            discs.append(disc._replace(x=2.0 * grid.x.faces[0] - disc.x))
    return xf, yf, val, label, cmap, sym, discs


def _clim(xf, yf, val, box, sym: bool) -> tuple[float, float]:
    """Colour range over the cells in view: the ``CLIM_PERCENTILE`` percentile by *area*
    (a stretched grid's many small cells in the film would otherwise set the range)."""
    xc, yc = 0.5 * (xf[1:] + xf[:-1]), 0.5 * (yf[1:] + yf[:-1])
    inx = (xc >= box[0]) & (xc <= box[1])
    iny = (yc >= box[2]) & (yc <= box[3])
    if not inx.any() or not iny.any():
        inx, iny = np.ones_like(inx), np.ones_like(iny)
    sel = val[np.ix_(inx, iny)].ravel()
    area = np.outer(np.diff(xf)[inx], np.diff(yf)[iny]).ravel()
    ok = np.isfinite(sel)
    sel, area = sel[ok], area[ok]
    if sel.size == 0:
        return (-1.0, 1.0)

    def pct(a: np.ndarray, q: float) -> float:
        order = np.argsort(a)
        c = np.cumsum(area[order])
        return float(a[order][min(int(np.searchsorted(c, q / 100.0 * c[-1])), a.size - 1)])

    if sym:
        m = pct(np.abs(sel), CLIM_PERCENTILE)
        m = m if m > 0 else float(np.max(np.abs(sel))) or 1.0
        return (-m, m)
    lo, hi = float(np.min(sel)), pct(sel, CLIM_PERCENTILE)
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def snapshot_png(path: str | Path, grid: Grid, state: FluidState, body=None, *,
                 field: str = "vorticity", rho_f: float | None = None,
                 views: Sequence = None, zoom: float = 0.3, mirror: bool | None = None,
                 panel_size: tuple[int, int] = (600, 600), title: str | None = None,
                 backend: str = "auto") -> str:
    """An off-screen PNG of one field: one panel per view, side by side.

    ``views``: ``"domain"`` (the whole domain), ``"body"`` (4 R around the disc), ``"gap"``
    (the wall and the bottom of the disc; at least ``2 zoom R`` high) or ``(x0, x1, y0, y1)``
    boxes; default ``("domain", "body", "gap")`` with a body, ``("domain",)`` without.
    ``mirror`` (default: when the left side is a symmetry line) shows the half domain with
    its mirror image. Colour range per panel: the ``CLIM_PERCENTILE`` percentile of
    ``|value|`` over the cells in view (symmetric for vorticity and pressure). The disc
    outline is black, the wall and the contact cut-off ``eta R`` are drawn as lines.

    ``backend``: ``"pyvista"`` (VTK off-screen), ``"matplotlib"`` (``pcolormesh`` on the
    stretched grid) or ``"auto"`` (pyvista, matplotlib if pyvista cannot render). Returns
    the backend that wrote the file.
    """
    path = Path(path)
    disc = _as_disc(body)
    if mirror is None:
        mirror = grid.x.lo == "symmetry"
    if views is None:
        views = ("domain", "body", "gap") if disc is not None else ("domain",)
    aspect = panel_size[0] / panel_size[1]
    boxes = [_view_box(v, grid, disc, mirror, zoom, aspect) for v in views]
    xf, yf, val, label, cmap, sym, discs = _snapshot_data(grid, state, field, rho_f, disc,
                                                          mirror)
    clims = [_clim(xf, yf, val, b, sym) for _, b in boxes]
    head = title if title is not None else f"t = {state.t:.6g} s, step {state.step}"
    wall = grid.y.faces[0] if disc is None or disc.wall_y is None else disc.wall_y
    lines = [("wall", wall)]
    if disc is not None and disc.cutoff is not None:
        lines.append(("cutoff", wall + disc.cutoff))
    args = (path, xf, yf, val, label, cmap, boxes, clims, discs, lines, panel_size, head)
    path.parent.mkdir(parents=True, exist_ok=True)
    if backend not in ("auto", "pyvista", "matplotlib"):
        raise ValueError(f"backend {backend!r}: 'auto', 'pyvista' or 'matplotlib'")
    if backend in ("auto", "pyvista"):
        try:
            _png_pyvista(*args)
            return "pyvista"
        except Exception:
            if backend == "pyvista":
                raise
    _png_matplotlib(*args)
    return "matplotlib"


def _outline(d: Disc, n: int = 256) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([d.x + d.radius * np.cos(a), d.y + d.radius * np.sin(a),
                            np.zeros(n)])


def _png_pyvista(path, xf, yf, val, label, cmap, boxes, clims, discs, lines, panel_size,
                 head) -> None:
    _prepare_headless()
    import pyvista as pv

    mesh = pv.RectilinearGrid(xf, yf, np.array([0.0]))
    mesh.cell_data[label] = _flat(val)
    n = len(boxes)
    W, H = panel_size
    pl = pv.Plotter(off_screen=True, shape=(1, n), window_size=(W * n, H), border=False)
    fs = max(8, round(14 * min(W, H) / 600))  # colour bar text
    try:
        for k, ((name, box), clim) in enumerate(zip(boxes, clims, strict=True)):
            pl.subplot(0, k)
            pl.set_background("white")
            span = max(box[1] - box[0], box[3] - box[2])
            z = 1e-3 * span  # overlays just above the field
            # scalar bars are keyed by title: one title per panel
            pl.add_mesh(mesh, scalars=label, cmap=cmap, clim=clim, show_edges=False, lighting=False,
                        scalar_bar_args={"title": f"{label} ({name})", "color": "black",
                                         "vertical": False, "position_x": 0.15,
                                         "position_y": 0.02, "width": 0.7, "height": 0.08,
                                         "title_font_size": fs, "label_font_size": fs,
                                         "fmt": "%.3g"})
            for d in discs:
                pts = _outline(d)
                pts[:, 2] = z
                pl.add_mesh(pv.lines_from_points(pts, close=True), color="black",
                            line_width=2)
            for kind, y in lines:
                seg = np.array([[box[0], y, z], [box[1], y, z]])
                pl.add_mesh(pv.lines_from_points(seg), line_width=2 if kind == "wall" else 1,
                            color="black" if kind == "wall" else "dimgray")
            pl.add_text(f"{head}: {name}" if k == 0 else name, position="upper_edge",
                        font_size=max(6, round(10 * min(W, H) / 600)), color="black")
            cx, cy = 0.5 * (box[0] + box[1]), 0.5 * (box[2] + box[3])
            hh, hw = 0.5 * (box[3] - box[2]), 0.5 * (box[1] - box[0])
            scale = 1.25 * max(hh, hw / (W / H))  # room for the title and the colour bar
            pl.enable_parallel_projection()
            pl.camera.focal_point = (cx, cy - 0.1 * scale, 0.0)
            pl.camera.position = (cx, cy - 0.1 * scale, 10.0 * span)
            pl.camera.up = (0.0, 1.0, 0.0)
            pl.camera.parallel_scale = scale
        with atomic.atomic_path(path, suffix=".png") as tmp:
            pl.screenshot(str(tmp))
    finally:
        pl.close()


def _png_matplotlib(path, xf, yf, val, label, cmap, boxes, clims, discs, lines, panel_size,
                    head) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    dpi = 100
    n = len(boxes)
    W, H = panel_size
    fig = Figure(figsize=(W * n / dpi, H / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (name, box), clim in zip(axes, boxes, clims, strict=True):
        qm = ax.pcolormesh(xf, yf, val.T, cmap=cmap, vmin=clim[0], vmax=clim[1],
                           shading="flat", rasterized=True)
        for d in discs:
            ax.add_patch(Circle((d.x, d.y), d.radius, fill=False, color="black", lw=1.2))
        for kind, y in lines:
            ax.axhline(y, color="black" if kind == "wall" else "dimgray",
                       lw=1.2 if kind == "wall" else 0.8, ls="-" if kind == "wall" else "--")
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"{head}: {name}", fontsize=9)
        ax.tick_params(labelsize=7)
        fig.colorbar(qm, ax=ax, orientation="horizontal", fraction=0.05, pad=0.08,
                     label=label)
    with atomic.atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")


def rendering_check() -> dict[str, Any]:
    """Can pyvista render off-screen here? Renders a tiny scene; reports the render window
    class and whether the image has content (used by ``python -m core check --render``)."""
    info: dict[str, Any] = {"display": os.environ.get("DISPLAY") or None}
    try:
        _prepare_headless()
        import pyvista as pv

        pl = pv.Plotter(off_screen=True, window_size=(64, 64))
        pl.add_mesh(pv.Sphere(), color="red")
        img = pl.screenshot(return_img=True)
        info["render_window"] = pl.ren_win.GetClassName()
        pl.close()
        info["pyvista"] = bool(np.std(img) > 0)
    except Exception as exc:  # noqa: BLE001 - reported, the caller falls back
        info["pyvista"] = False
        info["error"] = f"{type(exc).__name__}: {exc}"
    info["window_env"] = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")
    return info


# --- the field writer of a run ------------------------------------------------------------------

class FieldWriter:
    """Writes the fields of a running simulation under ``out_dir``:

    - every ``every`` steps (and the initial state), ``fields/step_NNNNNNN.npz`` (raw
      padded fields, :func:`write_fields_npz`), plus ``.vtr`` and ``fields.pvd`` if ``vtk``;
    - at the first step at or after each of ``times`` (no step lands on them exactly),
      the same files plus a PNG snapshot ``snapshots/snap_KK_step_NNNNNNN.png``
      (``png=False``: none);
    - ``fields/index.json``: every record (step, t, why, files), rewritten atomically.

    ``start`` (before the first step; after a restart it drops the records later than the
    restored time, which the run writes again) and ``after_step`` (after each step) are
    the only calls a driver makes; both are idempotent per step.
    """

    def __init__(self, out_dir: str | Path, *, every: int = 0, times: Iterable[float] = (),
                 vtk: bool = False, png: bool = True, png_kw: Mapping | None = None):
        self.out = Path(out_dir)
        self.every = int(every)
        self.times = tuple(sorted(float(t) for t in times))
        self.vtk, self.png = bool(vtk), bool(png)
        self.png_kw = dict(png_kw or {})
        self.pvd: PvdCollection | None = None
        self.records: list[dict[str, Any]] = []
        self._next = 0  # index of the next snapshot time
        self._last_step: int | None = None
        self.started = False
        self.png_backend: str | None = None

    @classmethod
    def for_simulation(cls, sim, out_dir: str | Path, **kw) -> FieldWriter | None:
        """From the run settings (``fields_every``, ``snapshot_times``, ``vtk``); None when
        the run writes no fields."""
        st = sim.settings
        if not st.fields_every and not st.snapshot_times:
            return None
        return cls(out_dir, every=st.fields_every, times=st.snapshot_times, vtk=st.vtk, **kw)

    @property
    def index_path(self) -> Path:
        return self.out / "fields" / "index.json"

    def start(self, sim) -> None:
        if self.started:
            return
        self.started = True
        t, step = sim.state.t, sim.state.step
        if self.vtk:
            self.pvd = PvdCollection(self.out / "fields.pvd", resume=step > 0)
            self.pvd.truncate(t)
        if step > 0 and self.index_path.exists():
            old = json.loads(self.index_path.read_text())
            self.records = [r for r in old if r["step"] <= step]
        while step > 0 and self._next < len(self.times) and self.times[self._next] <= t:
            self._next += 1  # passed before the restart
        if step == 0:
            self._check(sim)

    def after_step(self, sim) -> list[Path]:
        """Write what is due at the current step (``start`` first, if not yet called)."""
        if not self.started:
            self.start(sim)
        return self._check(sim)

    def _check(self, sim) -> list[Path]:
        s = sim.state
        if s.step == self._last_step:
            return []
        why = []
        if self.every and s.step % self.every == 0:
            why.append("every")
        snap = None
        while self._next < len(self.times) and s.t >= self.times[self._next] * (1 - 1e-12):
            snap = self._next  # several times within one step: one snapshot
            self._next += 1
        if snap is not None:
            why.append(f"snapshot_times[{snap}]")
        if not why:
            return []
        return self.write(sim, why, snap)

    @property
    def last_step(self) -> int | None:
        """The step written last (None before the first write)."""
        return self._last_step

    def write(self, sim, why: Sequence[str] = ("asked",), snap: int | None = None
              ) -> list[Path]:
        """Write the current state now (``snap``: index of the snapshot time, for a PNG)."""
        s, g = sim.state, sim.grid
        self._last_step = s.step
        if self.vtk and self.pvd is None:
            self.pvd = PvdCollection(self.out / "fields.pvd", resume=True)
        disc = disc_of(sim)
        stem = f"step_{s.step:07d}"
        files = [write_fields_npz(self.out / "fields" / f"{stem}.npz", g, s, sim.rho_f,
                                  disc)]
        if self.vtk:
            f = write_vtr(self.out / "fields" / f"{stem}.vtr", g, s, sim.rho_f, body=disc)
            self.pvd.add(f, s.t)
            files.append(f)
        if snap is not None and self.png:
            f = self.out / "snapshots" / f"snap_{snap:02d}_{stem}.png"
            kw = {"rho_f": sim.rho_f, **self.png_kw}
            self.png_backend = snapshot_png(f, g, s, disc, **kw)
            files.append(f)
        rel = [p.relative_to(self.out).as_posix() for p in files]
        self.records = [r for r in self.records if r["step"] != s.step]
        self.records.append({"step": s.step, "t": s.t, "why": list(why), "files": rel})
        write_json(self.index_path, self.records)
        return files


def field_writer(sim, out_dir: str | Path | None, **kw) -> FieldWriter | None:
    """The :class:`FieldWriter` of ``sim`` for ``out_dir`` (one per simulation: a second
    call returns the same writer, so a driver hook and a caller's hook never write twice),
    or None when there is no output directory or nothing to write."""
    if out_dir is None:
        return None
    fw = getattr(sim, "field_writer", None)
    if fw is not None and fw.out == Path(out_dir):
        return fw
    fw = FieldWriter.for_simulation(sim, out_dir, **kw)
    sim.field_writer = fw
    return fw
