"""Tensor-product staggered (MAC) grids with non-uniform spacing.

Storage convention (used by every module of the core): each array carries one ghost layer
on each side, in both directions.

- An axis of ``n`` cells has centres ``0..n-1`` stored at padded index ``k+1`` (padded
  length ``n+2``) and faces ``0..n`` stored at padded index ``k+1`` (padded length ``n+3``).
- In padded indices, *cell* ``J`` lies between *faces* ``J`` and ``J+1``; *face* ``I`` lies
  between *cells* ``I-1`` and ``I``.
- Pressure ``p`` has shape ``(nx+2, ny+2)``, ``u`` (x-faces) ``(nx+3, ny+2)``, ``v``
  (y-faces) ``(nx+2, ny+3)``.

Geometric arrays come padded the same way: ``dc`` (cell widths, length ``n+2``) and ``df``
(distance between the centres on either side of a face, length ``n+3``). Ghost geometry
mirrors the boundary for walls and symmetry planes and wraps for periodic axes, so that
ghost-cell stencils reproduce the boundary conditions exactly (see ``boundaries.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

BC_KINDS = ("wall", "symmetry", "periodic")
# beyond this many cells (bands' length over their spacing) along one axis no grid fits in
# memory: banded_cell_count estimates instead of computing the widths
EXACT_COUNT_LIMIT = 1e6


class BandError(ValueError):
    """Bands that :func:`banded_axis` refuses whatever the axis' end (a band with
    ``end <= start`` or ``h <= 0``, a first band that does not start at the low end, a
    ratio <= 1), as opposed to bands whose axis cannot be closed (a plain ValueError)."""


@dataclass(frozen=True)
class Axis:
    """One direction of the grid: its face coordinates and its two boundary kinds."""

    faces: np.ndarray
    lo: str = "wall"
    hi: str = "wall"

    def __post_init__(self) -> None:
        f = np.asarray(self.faces, dtype=float)
        if f.ndim != 1 or f.size < 3:
            raise ValueError("an axis needs at least 2 cells (3 face coordinates)")
        if not np.all(np.isfinite(f)) or np.any(np.diff(f) <= 0):
            raise ValueError("face coordinates must be finite and strictly increasing")
        for side, kind in (("lo", self.lo), ("hi", self.hi)):
            if kind not in BC_KINDS:
                raise ValueError(f"boundary {side}={kind!r}: allowed {BC_KINDS}")
        if (self.lo == "periodic") != (self.hi == "periodic"):
            raise ValueError("periodic boundaries come in pairs (lo and hi)")
        object.__setattr__(self, "faces", f)

    @property
    def n(self) -> int:
        return self.faces.size - 1

    @property
    def periodic(self) -> bool:
        return self.lo == "periodic"

    @property
    def length(self) -> float:
        return float(self.faces[-1] - self.faces[0])

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.faces)

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.faces[1:] + self.faces[:-1])

    @property
    def max_ratio(self) -> float:
        """Largest ratio of neighbouring cell widths (the stretching ratio)."""
        w = self.widths
        r = w[1:] / w[:-1]
        return float(np.max(np.maximum(r, 1.0 / r)))

    # --- padded geometry ------------------------------------------------------------------
    def padded_widths(self) -> np.ndarray:
        """Cell widths with one ghost cell each side (length n+2)."""
        w = self.widths
        if self.periodic:
            return np.concatenate([[w[-1]], w, [w[0]]])
        return np.concatenate([[w[0]], w, [w[-1]]])

    def padded_centre_distances(self) -> np.ndarray:
        """Distance between the two centres adjacent to each face (length n+3).

        Index ``I`` is face ``I-1``'s left neighbour distance... precisely: ``df[I]`` is the
        distance between padded cells ``I-1`` and ``I``; the two outermost entries belong to
        faces beyond the boundary and are only used by periodic stencils.
        """
        dc = self.padded_widths()
        df = np.empty(self.n + 3)
        df[1:-1] = 0.5 * (dc[1:] + dc[:-1])
        df[0] = df[1] if not self.periodic else 0.5 * (dc[0] + self.widths[-2])
        df[-1] = df[-2] if not self.periodic else 0.5 * (dc[-1] + self.widths[1])
        return df

    def padded_faces(self) -> np.ndarray:
        """Face coordinates with a ghost face each side (length n+3)."""
        f = self.faces
        w = self.padded_widths()
        return np.concatenate([[f[0] - w[0]], f, [f[-1] + w[-1]]])

    def padded_centres(self) -> np.ndarray:
        f = self.padded_faces()
        return 0.5 * (f[1:] + f[:-1])


@dataclass(frozen=True)
class Grid:
    """A 2D MAC grid: the tensor product of an x axis and a y axis."""

    x: Axis
    y: Axis
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.x.n, self.y.n)

    @property
    def n_cells(self) -> int:
        return self.x.n * self.y.n

    @property
    def shape_p(self) -> tuple[int, int]:
        return (self.x.n + 2, self.y.n + 2)

    @property
    def shape_u(self) -> tuple[int, int]:
        return (self.x.n + 3, self.y.n + 2)

    @property
    def shape_v(self) -> tuple[int, int]:
        return (self.x.n + 2, self.y.n + 3)

    def geometry(self) -> dict[str, np.ndarray]:
        """Padded 1D geometry: ``dxc, dyc`` (cell widths), ``dxf, dyf`` (centre distances)."""
        if "geom" not in self._cache:
            self._cache["geom"] = {
                "dxc": self.x.padded_widths(),
                "dyc": self.y.padded_widths(),
                "dxf": self.x.padded_centre_distances(),
                "dyf": self.y.padded_centre_distances(),
            }
        return self._cache["geom"]

    def cell_areas(self) -> np.ndarray:
        """Interior cell areas, shape (nx, ny)."""
        return np.outer(self.x.widths, self.y.widths)

    def min_spacing(self) -> tuple[float, float]:
        return float(self.x.widths.min()), float(self.y.widths.min())

    def describe(self) -> str:
        return (
            f"{self.x.n} x {self.y.n} cells ({self.n_cells} total); "
            f"dx in [{self.x.widths.min():.3g}, {self.x.widths.max():.3g}], "
            f"dy in [{self.y.widths.min():.3g}, {self.y.widths.max():.3g}]; "
            f"stretching ratio x {self.x.max_ratio:.3f}, y {self.y.max_ratio:.3f}"
        )


# --- builders -------------------------------------------------------------------------------

def uniform_axis(lo: float, hi: float, n: int, bc_lo: str = "wall", bc_hi: str = "wall") -> Axis:
    if not (hi > lo) or n < 2:
        raise ValueError(f"uniform axis needs hi > lo and n >= 2 (got {lo}, {hi}, {n})")
    return Axis(np.linspace(lo, hi, n + 1), bc_lo, bc_hi)


def uniform_grid(
    nx: int,
    ny: int,
    x: tuple[float, float] = (0.0, 1.0),
    y: tuple[float, float] = (0.0, 1.0),
    bc_x: tuple[str, str] = ("wall", "wall"),
    bc_y: tuple[str, str] = ("wall", "wall"),
) -> Grid:
    return Grid(uniform_axis(*x, nx, *bc_x), uniform_axis(*y, ny, *bc_y))


def _geometric_widths(h0: float, h1: float, ratio: float) -> np.ndarray:
    """Widths growing (or shrinking) geometrically from h0 toward h1, excluding both.

    The number of cells is the smallest that keeps the ratio at most ``ratio``; the actual
    ratio is then slightly smaller so that the sequence lands exactly on h1.
    """
    if np.isclose(h0, h1, rtol=1e-12, atol=0.0):
        return np.empty(0)
    steps = int(np.ceil(abs(np.log(h1 / h0)) / np.log(ratio) - 1e-9))
    q = (h1 / h0) ** (1.0 / steps)
    return h0 * q ** np.arange(1, steps)


def _fit_tail(h: float, length: float, ratio: float) -> np.ndarray | None:
    """Fewest widths ``h q, h q^2, ...`` summing to ``length``: growing (``1 <= q <= ratio``)
    if possible, else gently shrinking (``1/ratio <= q < 1``); None if neither fits."""
    # smallest m with h (r + ... + r^m) = h r (r^m - 1)/(r - 1) >= length
    m = max(1, math.ceil(math.log1p(length * (ratio - 1.0) / (h * ratio)) / math.log(ratio)
                         - 1e-9))
    lo_q, hi_q = 1.0, ratio
    if m * h > length * (1 + 1e-12):  # even q = 1 overshoots: try a shrinking tail
        m = max(1, math.ceil(length / h - 1e-12))
        lo_q, hi_q = 1.0 / ratio, 1.0
        if h * np.sum((1.0 / ratio) ** np.arange(1, m + 1)) > length * (1 + 1e-12):
            return None
    k = np.arange(1, m + 1)
    for _ in range(200):  # bisection: the sum is increasing in q
        q = 0.5 * (lo_q + hi_q)
        if h * np.sum(q**k) < length:
            lo_q = q
        else:
            hi_q = q
    w = h * q**k
    return w * (length / w.sum())


def _close_axis(widths: list[float], length: float, ratio: float) -> list[float]:
    """Widths after the bands that end exactly ``length`` further, at ratio <= ``ratio``.

    Some lengths cannot be filled by a growing tail (between ``h ratio`` and ``2 h``, say);
    then the last uniform cells are handed to the tail until it fits, so the stretching
    ratio is never exceeded.
    """
    h = widths[-1]
    n_last = 1  # trailing cells of the last band's width
    while n_last < len(widths) and np.isclose(widths[-n_last - 1], h, rtol=1e-9, atol=0.0):
        n_last += 1
    for k in range(n_last + 1):
        tail = _fit_tail(h, length + k * h, ratio)
        if tail is not None:
            return widths[:len(widths) - k] + list(tail)
    raise ValueError(f"cannot close the axis: {length:.6g} left after the bands is not "
                     f"reachable from cells of {h:.6g} at a stretching ratio <= {ratio}; "
                     "lengthen or shorten the last band")


def _geometric_tail(h: float, length: float, ratio: float) -> np.ndarray:
    """Widths growing from ``h`` (ratio in [1, ``ratio``]) that sum to ``length``."""
    tail = _fit_tail(h, length, ratio)
    if tail is None:
        raise ValueError(f"a stretched tail from {h:.6g} cannot fill {length:.6g} at a "
                         f"ratio <= {ratio}")
    return tail


def band_widths(lo: float, bands: list[tuple[float, float, float]], ratio: float
                ) -> tuple[list[float], float]:
    """Cell widths of the bands and their geometric transitions, and where they end."""
    if ratio <= 1.0:
        raise BandError(f"stretching ratio must be > 1 (got {ratio})")
    widths: list[float] = []
    pos = lo
    for k, (start, end, h) in enumerate(bands):
        if h <= 0 or end <= start:
            raise BandError(f"band {k}: need end > start and h > 0 (got {start}, {end}, {h})")
        if k == 0 and not np.isclose(start, lo):
            raise BandError("the first band must start at the axis' low end")
        if widths:
            trans = _geometric_widths(widths[-1], h, ratio)
            widths.extend(trans)
            pos += float(trans.sum())
        m = max(1, int(round((end - pos) / h)))
        widths.extend([h] * m)
        pos += m * h
    return widths, pos


def banded_widths(lo: float, hi: float, bands: list[tuple[float, float, float]], ratio: float
                  ) -> tuple[list[float], float]:
    """The cell widths of ``banded_axis(lo, hi, bands, ratio)`` (the bands, their transitions
    and the stretched tail that closes the axis at ``hi``), and where the bands end."""
    widths, pos = band_widths(lo, bands, ratio)
    if pos < hi:
        widths = _close_axis(widths, hi - pos, ratio)
    return widths, pos


def rough_cell_count(bands: list[tuple[float, float, float]]) -> float:
    """The bands' lengths over their spacing: the cells of the bands without transitions."""
    return sum((end - start) / h for start, end, h in bands)


def banded_cell_count(lo: float, hi: float, bands: list[tuple[float, float, float]],
                      ratio: float) -> tuple[int, float]:
    """Cells of ``banded_axis(lo, hi, bands, ratio)`` and where its bands end, without
    building the axis (its 1D widths, a few thousand numbers, are computed).

    Exact, except beyond :data:`EXACT_COUNT_LIMIT` cells (:func:`rough_cell_count`), far
    beyond any grid the solver can hold: then the rough count and the last band's end.
    Raises :class:`BandError` for bands ``banded_axis`` refuses, ValueError when the axis
    cannot be closed; bands that end beyond ``hi`` are counted (``banded_axis`` refuses
    them when its second-to-last face is not below ``hi``).
    """
    rough = rough_cell_count(bands)
    if rough > EXACT_COUNT_LIMIT:
        return int(rough), bands[-1][1]
    widths, pos = banded_widths(lo, hi, bands, ratio)
    return len(widths), pos


def banded_axis(
    lo: float,
    hi: float,
    bands: list[tuple[float, float, float]],
    ratio: float = 1.1,
    bc_lo: str = "wall",
    bc_hi: str = "wall",
) -> Axis:
    """Uniform bands joined by geometric stretching at a ratio of at most ``ratio``.

    ``bands`` is a list of ``(start, end, h)``: cells of width about ``h`` uniformly filling
    ``[start, end]`` (``end`` is extended if the stretching needs room). The first band
    starts at ``lo``. Between bands, and after the last band up to ``hi``, widths grow
    geometrically up to ``hi``, with the growth factor adjusted (never above ``ratio``) so
    that the last face lands exactly on ``hi``.
    """
    widths, _ = banded_widths(lo, hi, bands, ratio)
    faces = lo + np.concatenate([[0.0], np.cumsum(widths)])
    faces[-1] = hi
    if faces[-2] >= hi:
        raise ValueError("bands extend beyond the axis' high end")
    return Axis(faces, bc_lo, bc_hi)


FILM_FACTOR = 3.0  # the uniform wall band covers the lubrication film up to 3 eta R


def wall_band(radius: float, eta: float, gap_cells: int, h_body: float,
              film_factor: float = FILM_FACTOR) -> tuple[float, float]:
    """``(end, h)`` of the uniform band at the wall below a disc of radius ``radius`` at the
    gap ``eta R``: ``gap_cells`` cells across the gap (never coarser than the body band's
    ``h_body``), up to ``film_factor`` gaps from the wall so that it covers the lubrication
    film (see :func:`rebound_bands`)."""
    return film_factor * eta * radius, min(eta * radius / gap_cells, h_body)


def neck_half_width(radius: float, eta: float) -> float:
    """Half-width of the fine x band over the lubrication neck at the gap ``eta R``:
    ``max(0.3 R, 2 sqrt(2 eta) R)``, out to where the local gap ``eta R + x^2/(2R)`` has
    grown to 5 eta R."""
    return max(0.3, 2.0 * np.sqrt(2.0 * eta)) * radius


def rebound_bands(radius: float, eta: float, y_release: float,
                  cells_per_diameter: float = 30.0, gap_cells: int = 20,
                  x_gap_cells_per_radius: float = 100.0, with_wall_band: bool = True,
                  neck_cells_per_radius: float = 0.0):
    """Bands ``(start, end, h)`` in x and y of the rebound grid (coordinates from the
    symmetry line and from the wall).

    The uniform wall band has ``gap_cells`` cells across ``eta R`` and extends to
    ``FILM_FACTOR eta R``; the fine x band covers the lubrication neck,
    ``|x| < max(0.3 R, 2 sqrt(2 eta) R)``. Stopping the fine band at ``eta R`` (the seed's
    "20 cells in y < 0.01 R") leaves the film at ``x ~ sqrt(2 R h)`` in cells stretched at
    the ratio, about 10 cells across the local gap whatever ``gap_cells`` is: the
    Jeffrey-Onishi force at d/a = 1.1 then stalls at -4 to -5 % under refinement, against
    -0.1 % with the film band (measured; see ``stokes-cylinder-wall``).

    Without the wall band (a film correction's grid) the cells are the body's, ``2R/cpd``,
    except, when ``neck_cells_per_radius > 0``, over the neck in x, where they are
    ``R/neck_cells_per_radius`` (``[lubrication] neck_cells_per_radius``: the lateral flow
    out of and back into the neck during a contact, which the correction does not model).
    """
    d = 2.0 * radius
    h_body = d / cells_per_diameter
    if not with_wall_band:  # no band finer than the body's in y: a film correction's grid
        ybands = [(0.0, y_release + 1.5 * radius, h_body)]
        if neck_cells_per_radius > 0.0:
            neck = neck_half_width(radius, eta)
            h_neck = min(radius / neck_cells_per_radius, h_body)
            return ([(0.0, neck, h_neck), (neck, max(1.5 * radius, neck + h_body), h_body)],
                    ybands)
        return [(0.0, 1.5 * radius, h_body)], ybands
    film, h_wall = wall_band(radius, eta, gap_cells, h_body)
    ybands = [(0.0, film, h_wall), (film, y_release + 1.5 * radius, h_body)]
    h_neck = min(radius / x_gap_cells_per_radius, h_body)
    neck = neck_half_width(radius, eta)
    xbands = [(0.0, neck, h_neck), (neck, max(1.5 * radius, neck + h_body), h_body)]
    return xbands, ybands


def rebound_grid(
    radius: float,
    eta: float,
    x_extent: float,
    y_extent: float,
    y_release: float,
    cells_per_diameter: float = 30.0,
    gap_cells: int = 20,
    x_gap_cells_per_radius: float = 100.0,
    ratio: float = 1.1,
    bc_x: tuple[str, str] = ("symmetry", "wall"),
    bc_y: tuple[str, str] = ("wall", "wall"),
    with_wall_band: bool = True,
    neck_cells_per_radius: float = 0.0,
) -> Grid:
    """The seed's half-domain grid for a disc settling on the wall ``y = 0``.

    Uniform bands (``rebound_bands``) at the wall and along the fall path up to
    ``y_release + 1.5 R``, and around the body in x, joined and continued to the domain's
    ends by geometric stretching at most ``ratio``.
    """
    xbands, ybands = rebound_bands(radius, eta, y_release, cells_per_diameter, gap_cells,
                                   x_gap_cells_per_radius, with_wall_band,
                                   neck_cells_per_radius)
    return Grid(banded_axis(0.0, x_extent, xbands, ratio, *bc_x),
                banded_axis(0.0, y_extent, ybands, ratio, *bc_y))


def rebound_cell_counts(radius: float, eta: float, x_extent: float, y_extent: float,
                        y_release: float, cells_per_diameter: float = 30.0,
                        gap_cells: int = 20, x_gap_cells_per_radius: float = 100.0,
                        ratio: float = 1.1, with_wall_band: bool = True,
                        neck_cells_per_radius: float = 0.0
                        ) -> tuple[tuple[int, float], tuple[int, float]]:
    """``((nx, x_end), (ny, y_end))``: the cells of :func:`rebound_grid` (same arguments) and
    where its bands end along x and y, without building it (:func:`banded_cell_count`)."""
    xbands, ybands = rebound_bands(radius, eta, y_release, cells_per_diameter, gap_cells,
                                   x_gap_cells_per_radius, with_wall_band,
                                   neck_cells_per_radius)
    return (banded_cell_count(0.0, x_extent, xbands, ratio),
            banded_cell_count(0.0, y_extent, ybands, ratio))


def seed_grid(radius: float = 1.0, eta: float = 0.01, **kw) -> Grid:
    """The seed's grid: half domain [0, 20R] x [0, 100R], release at y = 90R,
    20 cells across eta R = 0.01 R, 30 cells per diameter, ratio <= 1.1."""
    kw.setdefault("cells_per_diameter", 30.0)
    kw.setdefault("gap_cells", 20)
    return rebound_grid(radius, eta, 20.0 * radius, 100.0 * radius, 90.0 * radius, **kw)
