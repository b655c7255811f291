"""The film's resolved fraction: how much of the exact wall force a grid resolves.

A disc moving toward a plane wall at speed ``V`` in Stokes flow feels ``F = mu V f(h/R)``,
``f`` Jeffrey & Onishi's resistance (``theory.lubrication``). On a grid whose cells near the
gap are squares of side ``Delta``, the volume-fraction IBM resolves ``r F``; measured on the
frozen-gap problem (``verification.ibm_setups.steady_force``: steady Stokes, the disc held
at gap ``h`` with its surface moving at ``V``), ``r`` is a function of ``s = h/Delta``, the
cells across the gap, alone: from 15 to 50 cells per diameter it agrees to better than 1 %
at every ``s`` from 0.01 to 24 (``lubrication-correction`` re-measures it on the rebound
grids). It falls to 0 as the gap closes below a cell (the grid cannot hold the film) and
rises to 1 as ``1 - 0.45/s`` far from the wall (the IBM's first-order error, in cells of the
gap).

``python -m verification.film_calibration [ROWS]`` measures ``r`` on the calibration grid
(uniform cells ``Delta = R/25``, 50 per diameter, within 1.5 R of the gap; stretched at 1.1
to a box of 160 R) with ``ROWS`` (default 1) unforced cell rows at the wall, as a corrected
scene's IBM has them, and prints the table that ``core/film.py`` holds for that number
(``RESOLVED_FRACTION``).

``python -m verification.film_calibration 1 --neck N --cpd C`` measures it on a corrected
grid with the neck band instead (``[lubrication] neck_cells_per_radius = N``): square cells
``Delta = 2R/C`` as above, but x cells ``R/N`` over ``|x| < 0.3 R``
(``core.film.NECK_HALF_WIDTH``). There ``r`` depends on the grid as well as on ``s`` (the band
resolves more of the film on coarser grids), so ``core/film.py`` holds one table per grid
(``NECK_RESOLVED_FRACTION``).
"""

from __future__ import annotations

import sys

from core.film import NECK_HALF_WIDTH
from core.grid import Grid, banded_axis
from theory.lubrication import jeffrey_onishi
from verification.ibm_setups import steady_force

CALIBRATION_SPACING = 0.04  # Delta / R of the calibration grid
BOX = 160.0  # box size in R (the stokes-cylinder-wall case's)
CELLS_ACROSS = (0.005, 0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.0,
                1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0)
# with the neck band's thin columns under a coarse row, r depends on where the disc's lowest
# point sits in its cell row: it oscillates with a period of one cell in s (+-0.025 at s = 2-3
# on 15 cells per diameter, less on finer grids; square cells show none), so the neck tables
# sample s every eighth of a cell up to 8 cells (the largest activation a 15/D grid allows)
NECK_CELLS_ACROSS = tuple(sorted({*(s for s in CELLS_ACROSS if s < 1.0), 0.6, 0.8, 0.9,
                                  *(1.0 + k / 8.0 for k in range(57)), 10.0, 12.0, 16.0,
                                  24.0}))


def uniform_gap_grid(d_over_a: float, spacing: float, box: float = BOX,
                     ratio: float = 1.1) -> Grid:
    """The half-domain grid of the frozen-gap problem with uniform square cells of side
    ``spacing`` (in R) over ``x < 1.5 R`` and from the wall to 1.5 R above the disc."""
    return Grid(banded_axis(0.0, 0.5 * box, [(0.0, 1.5, spacing)], ratio, "symmetry", "wall"),
                banded_axis(0.0, box, [(0.0, d_over_a + 1.5, spacing)], ratio, "wall",
                            "wall"))


def neck_gap_grid(d_over_a: float, spacing: float, neck_cells_per_radius: float,
                  box: float = BOX, ratio: float = 1.1) -> Grid:
    """:func:`uniform_gap_grid` with the neck band of a corrected rebound grid
    (``core.grid.rebound_bands``): x cells ``R/neck_cells_per_radius`` over ``|x| <
    NECK_HALF_WIDTH R``, then ``spacing`` to 1.5 R."""
    h_neck = min(1.0 / neck_cells_per_radius, spacing)
    return Grid(banded_axis(0.0, 0.5 * box, [(0.0, NECK_HALF_WIDTH, h_neck),
                                             (NECK_HALF_WIDTH, 1.5, spacing)], ratio,
                            "symmetry", "wall"),
                banded_axis(0.0, box, [(0.0, d_over_a + 1.5, spacing)], ratio, "wall",
                            "wall"))


def resolved_fraction(s: float, spacing: float = CALIBRATION_SPACING,
                      unforced_wall_rows: int = 1, neck_cells_per_radius: float = 0.0,
                      box: float = BOX) -> float:
    """``F_grid / F_JO`` at ``s = h/Delta`` cells across the gap on a grid of ``spacing``
    (with the neck band if ``neck_cells_per_radius > 0``), the IBM leaving
    ``unforced_wall_rows`` rows at the wall unforced (as a corrected scene's does,
    ``[lubrication] unforced_wall_rows``)."""
    d = 1.0 + s * spacing
    g = (neck_gap_grid(d, spacing, neck_cells_per_radius, box) if neck_cells_per_radius > 0
         else uniform_gap_grid(d, spacing, box))
    F, *_ = steady_force(g, 0.0, d, -1.0, dt=100.0, unforced_wall_rows=unforced_wall_rows)
    return F / float(jeffrey_onishi(d))


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m verification.film_calibration",
                                 description="r(s) = F_grid/F_JO on the frozen-gap problem")
    ap.add_argument("rows", nargs="?", type=int, default=1, choices=(0, 1),
                    help="unforced wall rows (default 1)")
    ap.add_argument("--neck", type=float, default=0.0, metavar="N",
                    help="x cells per radius over the neck (a corrected grid's band; "
                         "needs --cpd)")
    ap.add_argument("--cpd", type=float, default=None, metavar="C",
                    help="cells per diameter of the grid (default: the calibration's, "
                         f"{2.0 / CALIBRATION_SPACING:g})")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    if a.neck < 0.0 or (a.neck > 0.0 and a.cpd is None):
        ap.error("--neck N needs N >= 0 and --cpd C (the neck band's table is per grid)")
    if a.cpd is not None and not a.cpd > 0.0:
        ap.error(f"--cpd {a.cpd:g}: cells per diameter must be > 0")
    spacing = CALIBRATION_SPACING if a.cpd is None else 2.0 / a.cpd
    band = f", x cells R/{a.neck:g} over |x| < {NECK_HALF_WIDTH:g} R" if a.neck else ""
    print(f"# s = h/Delta, r = F_grid/F_JO; Delta = {spacing:.6g} R{band}, box {BOX:g} R, "
          f"{a.rows} unforced wall row(s)")
    for s in (NECK_CELLS_ACROSS if a.neck else CELLS_ACROSS):
        r = resolved_fraction(s, spacing, a.rows, a.neck)
        print(f"    ({s!r}, {r:.5f}),", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
