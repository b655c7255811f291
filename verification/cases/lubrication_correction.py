"""Case ``lubrication-correction``: the sub-grid film correction (``core.film``) restores
Jeffrey & Onishi's force on coarse grids that do not resolve the gap, and adds nothing
where the grid resolves it.

Problem. The frozen-gap Stokes problem of ``stokes-cylinder-wall`` (a disc of radius
``a = R = 1``, mu = rho = 1, centred at ``(0, d)``, its surface moving toward the wall
``y = 0`` at ``V = -1``; steady Stokes by GMRES on the step map,
``verification.ibm_setups.steady_force``, ``dt = 100 a^2/nu``) at d/a in {1.001, 1.005,
1.01, 1.05, 1.1, 1.5, 2} on the grids a corrected rebound runs on: no band finer than the
body's, uniform square cells of side ``Delta = 2R/cpd`` from the wall and the symmetry
plane to 1.5 R beyond the disc (``verification.film_calibration.uniform_gap_grid``,
stretched at 1.1 to the box 160 R), ``cpd`` = 15 and 30 cells per diameter (quick tier;
the full tier adds 45 and 60), the IBM leaving the first row of cells at the wall unforced
as a corrected scene's does (``[lubrication] unforced_wall_rows = 1``). The gaps span
``s = h/Delta`` from a fraction of a cell to ~15-30 cells across the gap. The case checks
that the cells are squares of side Delta over the disc and the gap (they are what the
calibration assumed).

Each force is taken without the correction (the grid's own ``F_grid``) and with it,
``F_corr = F_grid - c(h) V`` (``core.film.FilmCorrection.coefficient``: ``c(h) = mu
f_JO(h/R) (1 - r(h/Delta))`` below the activation gap ``h_a = n_a Delta``, zero at and
above it), for ``n_a = 4`` and ``n_a = 8`` where the grid allows it (``h_a <= R``, the
largest activation gap a scene may ask for). The contact cut-off is set to ``eta = 1e-4``,
below every frozen gap, so the correction's saturation at ``eta R`` (the contact's
business) never acts here. Since ``r`` is the table's share of the exact force, below
``h_a`` the corrected error is exactly ``r_grid - r_table`` (the correction's own error: how
well the calibration carries over to this grid and gap); at and above ``h_a`` it is the
grid's own error ``r_grid - 1 ~ -0.45/s``, the volume-fraction IBM's first-order deficit,
which the correction does not touch by design.

Reference. Jeffrey & Onishi (Q. J. Mech. Appl. Math. 34, 1981), exact:
``F/(mu V) = 4 pi/(alpha - tanh alpha)``, ``cosh alpha = d/a`` (``theory.lubrication``;
values in ``verification/CASES.md``). The resolved fraction ``r(s)`` is the table of
``core/film.py`` (``RESOLVED_FRACTION``), measured by ``verification/film_calibration.py``
on the calibration grid (``Delta = R/25``).

Check. Per grid, ``max_rel_error_corrected_cpd<N>``: ``max |F_corr/F_JO - 1|`` over all
seven gaps with ``n_a = 4`` <= 0.03 (the issue's criterion, at every gap; the n_a = 8
figures and ``max_rel_error_uncorrected_cpd<N>`` are reported). ``no_double_counting``: at
every gap at or above the activation gap the corrected force equals the uncorrected one
exactly (the uncorrected error there is reported, with ``-error * s``, the first-order
constant). ``max_resolved_fraction_deviation``: the calibration's universality, ``max
|r_grid(s) - r_table(s)|`` over every gap and grid, <= 0.01: the accuracy
``verification/film_calibration.py`` claims for the table (1 % from 15 to 50 cells per
diameter), on the grids of this case; it is the corrected force's error wherever the
correction acts, so it must sit well inside the 3 % budget. The table's own interpolation
error (``r`` measured on the calibration grid at this case's ``s``, against the table) is
reported apart, so that a deviation can be told between the interpolation and the grid.
Where the 3 % criterion fails, the record says at which gap, by how much, and the smallest
activation (in cells and in R) that would meet it on that grid
(``activation_needed_cells_cpd<N>``; NaN where no activation would, because the correction
itself misses by more than the tolerance below it).

The neck band (T-LUBC-6). A corrected rebound may refine x over the neck
(``[lubrication] neck_cells_per_radius``: the lateral flow of a contact, ``core/film.py``).
Its ``r`` depends on the grid as well as on ``s``, so ``core/film.py`` holds one table per
measured grid (``NECK_RESOLVED_FRACTION``, 10-30 cells per diameter) and interpolates in the
cell size between them. The same gaps on that grid (``verification.film_calibration.
neck_gap_grid``) at ``neck_grid``'s cells per diameter, one measured (15, coarse-rebound's)
and one between two measured grids (25, between 21 and 28; the full tier adds 18): where the
correction acts (below ``h_a``) the corrected error <= 0.03
(``neck_max_rel_error_where_corrected``), and ``neck_max_fraction_deviation`` = ``max
|r_grid - r_table|`` over every gap <= 0.01, as for square cells: the table and its
interpolation in the cell size on a grid it was not measured on.

Diagnostics (reported, no criterion). T-LUBC-4 (``max_rel_error_offset_disc_cpd<N>``,
``zero_error_offset_*``): the gaps at and above the activation gap again, with the forced
disc 0.28 cells larger than the body (``offset_disc_cells``; the full tier adds 0.25 and
0.3, ``offset_sweep_cells``), and the offset at which the error vanishes (linear between the
samples that bracket it, the body's disc being offset 0). If the grid's own error there is
the volume-fraction forcing's no-slip surface lying a fraction of a cell inside the disc it
forces, the larger disc removes it, and the zero-error offset is the same fraction of the
cell on every grid at the same cells across the gap (``zero_error_offset_equal_s_spread``:
15 and 30 cells per diameter share s = 7.5). T-LUBC-5 (``resolved_film_rel_error_*``): the
same offset on a grid whose band resolves the gap (``ibm_setups.wall_grid``, 20 cells per
diameter, 10 across the gap), at a body-scale gap and across a resolved film: why no scene,
and in particular not the resolved reference, can take a single offset.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from core.film import (
    NECK_HALF_WIDTH,
    NECK_RESOLVED_FRACTION,
    FilmCorrection,
    resolved_fraction,
)
from theory.lubrication import jeffrey_onishi
from verification.case import register
from verification.film_calibration import neck_gap_grid, uniform_gap_grid
from verification.film_calibration import resolved_fraction as calibration_fraction
from verification.ibm_setups import steady_force, wall_grid

GAPS = [1.001, 1.005, 1.01, 1.05, 1.1, 1.5, 2.0]
V = -1.0  # toward the wall (R = mu = 1: F/(mu |V|) is the force itself)
# T-LUBC-4's reading: the zero-error offsets of two grids at the same s within this many
# cells are "the same fraction of a cell" (a tenth of the offset's size)
SHIFT_SPREAD = 0.03

_COMMON = {
    "numba_threads": 1, "d_over_a": GAPS, "box": 160.0, "ratio": 1.1, "dt": 100.0,
    "activation_cells": [4, 8], "criterion_activation": 4, "eta": 1e-4,
    "tolerance": 0.03, "universality_tolerance": 0.01,
    "unforced_wall_rows": 1,  # as a corrected scene's IBM ([lubrication] default)
    # the diagnostic of the misses above the activation gap: the same gaps with the forced
    # disc this many cells larger than the body (no scene does this), the headline offset
    # and the sweep that brackets the error's zero; and the same offset on a grid whose band
    # resolves the gap (stokes-cylinder-wall's grid, as the resolved rebounds' is)
    "offset_disc_cells": 0.28, "offset_sweep_cells": [],
    "resolved_film_grid": {"cells_per_diameter": 20, "film_cells": 10, "ratio": 1.2,
                           "d_over_a": [2.0, 1.1]},
    # T-LUBC-6: the neck band's tables, on a measured grid and between two measured ones
    "neck_grid": {"neck_cells_per_radius": 50.0, "cells_per_diameter": [15, 25]},
}
PARAMS = {
    "quick": {**_COMMON, "cells_per_diameter": [15, 30],
              # the table's interpolation is measured at the s of these grids
              "interpolation_check": [15]},
    # the full tier brackets the error's zero closely (the quick tier interpolates between
    # the body's disc and the headline offset: the error is close to linear in the offset,
    # measured 0.2768 against 0.2768 cells with 0.25 and 0.3 at 15 cells/D, d/a = 2, and
    # 0.2613 against 0.2618 at 30, d/a = 2; and it keeps the tier's cost)
    "full": {**_COMMON, "cells_per_diameter": [15, 30, 45, 60],
             "interpolation_check": [15, 30, 45, 60], "offset_sweep_cells": [0.25, 0.3],
             "neck_grid": {"neck_cells_per_radius": 50.0, "cells_per_diameter": [15, 18, 25]}},
}


# --------------------------------------------------------------------------- helpers

def allowed_activations(spacing: float, cells: Sequence[float], radius: float = 1.0
                        ) -> list[float]:
    """The activations (in cells) whose gap ``n spacing`` is at most ``radius``: above it
    the correction would act on a body that is not in a thin film (issue 17, item 6)."""
    return [n for n in cells if n * spacing <= radius * (1.0 + 1e-12)]


def corrected_force(force: float, correction: FilmCorrection, gap: float,
                    velocity: float) -> float:
    """The grid's force plus the correction's ``-c(h) V`` (per unit length)."""
    return force - correction.coefficient(gap) * velocity


def needed_activation(cells_across: Sequence[float], error_uncorrected: Sequence[float],
                      deviation: Sequence[float], tol: float) -> float:
    """The activation (in cells) above which the corrected error is within ``tol`` at
    every gap: the activation gap must exceed the largest ``s`` whose uncorrected error is
    beyond ``tol`` (returned; 0.0 when none is), and below it the correction's own error,
    the ``deviation`` ``r_grid - r_table``, must be within ``tol`` (NaN when it is not:
    no activation meets ``tol``)."""
    s = np.asarray(cells_across, dtype=float)
    bad = np.abs(np.asarray(error_uncorrected, dtype=float)) > tol
    if not bad.any():
        return 0.0
    s_star = float(s[bad].max())
    below = s <= s_star
    if np.any(np.abs(np.asarray(deviation, dtype=float)[below]) > tol):
        return math.nan
    return s_star


def uniform_extent(faces: np.ndarray, spacing: float, rtol: float = 1e-9) -> float:
    """How far from the axis' low end its cells are all of width ``spacing``."""
    w = np.diff(np.asarray(faces, dtype=float))
    off = np.flatnonzero(np.abs(w / spacing - 1.0) > rtol)
    n = int(off[0]) if off.size else w.size
    return float(faces[n] - faces[0])


# --------------------------------------------------------------------------- the case

def _solve(d, spacing, p, offset_cells: float = 0.0):
    g = uniform_gap_grid(d, spacing, box=float(p["box"]), ratio=float(p["ratio"]))
    F, info, wall, _ = steady_force(g, 0.0, d, V, dt=float(p["dt"]),
                                    radius=1.0 + offset_cells * spacing,
                                    unforced_wall_rows=int(p["unforced_wall_rows"]))
    if info["gmres_info"] != 0:
        raise RuntimeError(f"GMRES did not converge at d/a = {d}, Delta = {spacing:.4g} R "
                           f"(info {info['gmres_info']})")
    return {"F": F, "grid": g, "iterations": info["iterations"], "wall": wall}


def _measure_grid(cpd, p):
    """Every gap on the grid of ``cpd`` cells per diameter: forces, fractions, errors."""
    spacing = 2.0 / cpd
    acts = allowed_activations(spacing, p["activation_cells"])
    films = {n: FilmCorrection(mu=1.0, radius=1.0, eta=float(p["eta"]), spacing=spacing,
                               activation_cells=float(n),
                               unforced_wall_rows=int(p["unforced_wall_rows"])) for n in acts}
    rows = []
    for d in p["d_over_a"]:
        gap = d - 1.0
        s = gap / spacing
        jo = float(jeffrey_onishi(d))
        r = _solve(d, spacing, p)
        corr = {n: corrected_force(r["F"], f, gap, V) for n, f in films.items()}
        rows.append({
            "d": d, "gap": gap, "s": s, "jo": jo, "F": r["F"], "grid": r["grid"],
            "err": r["F"] / jo - 1.0, "r_grid": r["F"] / jo, "r_table": resolved_fraction(
                s, int(p["unforced_wall_rows"])),
            "corr": corr, "err_corr": {n: v / jo - 1.0 for n, v in corr.items()},
            "active": {n: gap < f.activation_gap for n, f in films.items()},
            "iterations": r["iterations"], "wall": r["wall"],
        })
    return {"cpd": cpd, "spacing": spacing, "activations": acts, "films": films, "rows": rows}


@register(
    "lubrication-correction",
    title="Sub-grid film correction on coarse grids: frozen-gap Stokes force toward a wall "
          "with and without it, vs Jeffrey & Onishi",
    reference="Jeffrey & Onishi, Q. J. Mech. Appl. Math. 34 (1981) 129-137: F = 4 pi mu V/"
              "(alpha - tanh alpha), cosh alpha = d/a; the resolved fraction r(h/Delta) of "
              "core/film.py (verification/film_calibration.py)",
    params=PARAMS,
    headline="max_rel_error_corrected",
    tolerances={"max_rel_error_corrected": (0.01, 1e-6),
                "max_rel_error_uncorrected": (0.01, 1e-6),
                "max_resolved_fraction_deviation": (0.05, 1e-6)},
)
def run(ctx):
    p = ctx.params
    tol, utol = float(p["tolerance"]), float(p["universality_tolerance"])
    n_crit = p["criterion_activation"]
    # refused before any solve, so that nothing is lost to a bad parameter
    if not float(p["offset_disc_cells"]) > 0.0:
        raise ValueError(f"offset_disc_cells = {p['offset_disc_cells']}: the diagnostic needs "
                         "an offset > 0 (cells of the grid)")
    t_start = time.perf_counter()
    grids = [_measure_grid(cpd, p) for cpd in p["cells_per_diameter"]]
    acts_all = list(p["activation_cells"])

    _check_square_cells(ctx, grids)
    _table_per_gap(ctx, grids, acts_all)
    summary = _criteria(ctx, grids, acts_all, n_crit, tol)
    dev = _universality(ctx, grids, p, utol)
    _figure(ctx, grids, acts_all, n_crit, tol, utol, dev)
    _notes(ctx, grids, summary, n_crit, tol, dev)
    _neck_grids(ctx, p, n_crit, tol, utol)
    _offset_disc(ctx, grids, p, n_crit, tol)
    ctx.timing("wall_time_s_case", time.perf_counter() - t_start)


def _neck_grids(ctx, p, n_crit, tol, utol):
    """T-LUBC-6: the gaps on corrected grids with the neck band, against the band's tables
    (``core.film.neck_resolved_fraction``: measured per grid, interpolated between)."""
    q = p["neck_grid"]
    n_neck = float(q["neck_cells_per_radius"])
    rows, worst_dev, worst_corr = [], (0.0, math.nan, math.nan), 0.0
    for cpd in q["cells_per_diameter"]:
        spacing = 2.0 / float(cpd)
        film = FilmCorrection(mu=1.0, radius=1.0, eta=float(p["eta"]), spacing=spacing,
                              activation_cells=float(n_crit),
                              unforced_wall_rows=int(p["unforced_wall_rows"]),
                              neck_cells_per_radius=n_neck)
        measured = (int(cpd), n_neck) in NECK_RESOLVED_FRACTION
        acting, above = [], []
        for d in p["d_over_a"]:
            gap, jo = d - 1.0, float(jeffrey_onishi(d))
            g = neck_gap_grid(d, spacing, n_neck, box=float(p["box"]), ratio=float(p["ratio"]))
            F, info, _, _ = steady_force(g, 0.0, d, V, dt=float(p["dt"]),
                                         unforced_wall_rows=int(p["unforced_wall_rows"]))
            if info["gmres_info"] != 0:
                raise RuntimeError(f"GMRES did not converge at d/a = {d} on the neck grid of "
                                   f"{cpd} cells/D (info {info['gmres_info']})")
            s = gap / spacing
            r_table = film.resolved(s)
            err = F / jo - 1.0
            err_c = corrected_force(F, film, gap, V) / jo - 1.0
            active = gap < film.activation_gap
            (acting if active else above).append(abs(err_c))
            dev = F / jo - r_table
            if abs(dev) > worst_dev[0]:
                worst_dev = (abs(dev), cpd, d)
            rows.append([cpd, "measured" if measured else "interpolated", d, s, F / jo,
                         r_table, dev, err, err_c, "yes" if active else "no",
                         info["iterations"]])
        e_act, e_above = max(acting, default=math.nan), max(above, default=math.nan)
        worst_corr = max(worst_corr, max(acting, default=0.0))
        ctx.metric(f"neck_max_rel_error_where_corrected_cpd{cpd}", e_act)
        ctx.metric(f"neck_max_rel_error_above_activation_cpd{cpd}", e_above)
    ctx.metric("neck_max_rel_error_where_corrected", worst_corr)
    ctx.metric("neck_max_fraction_deviation", worst_dev[0])
    ctx.check("neck_max_rel_error_where_corrected", worst_corr, "<=", tol)
    ctx.check("neck_max_fraction_deviation", worst_dev[0], "<=", utol)
    ctx.table("T-LUBC-6", f"The neck band ([lubrication] neck_cells_per_radius = {n_neck:g}: "
              f"x cells R/{n_neck:g} over |x| < {NECK_HALF_WIDTH:g} R, square cells Delta = "
              "2R/cells-per-diameter elsewhere near the gap): the frozen-gap force against "
              "the band's table r(s) of core/film.py (measured on that grid, or interpolated "
              "in the cell size between two measured grids) and against Jeffrey & Onishi, "
              f"without and with the correction (n_a = {n_crit:g})",
              ["cells/D", "table", "d/a", "s = h/Delta", "r grid", "r table",
               "r grid - r table", "rel error, no correction", "rel error, corrected",
               "correction acts", "GMRES its"], rows, float_format="{:.5g}")
    ctx.note(f"Neck band (T-LUBC-6): where the correction acts the corrected error is at most "
             f"{worst_corr:.3g}; the table (with its interpolation between measured grids) "
             f"matches the grid's r to {worst_dev[0]:.3g} (at {worst_dev[1]} cells/D, d/a = "
             f"{worst_dev[2]:g}). Above the activation gap the error is the grid's own, as on "
             "square cells (T-LUBC-6's uncorrected column).")


def zero_error_offset(offsets: Sequence[float], errors: Sequence[float]) -> float:
    """The offset (cells) at which the error crosses zero, linear between the first pair
    of consecutive samples (offsets ascending) whose errors change sign; NaN if none does
    (the zero lies outside the sampled offsets: no extrapolation)."""
    o = np.asarray(offsets, dtype=float)
    e = np.asarray(errors, dtype=float)
    for k in range(o.size - 1):
        if e[k] == 0.0:
            return float(o[k])
        if e[k] * e[k + 1] < 0.0:
            return float(o[k] - e[k] * (o[k + 1] - o[k]) / (e[k + 1] - e[k]))
    return float(o[-1]) if e.size and e[-1] == 0.0 else math.nan


def equal_s_spread(points: Sequence[tuple[float, float, float]]) -> float:
    """``points``: (cells/D, s, zero-error offset). The largest spread (max - min) of the
    zero-error offset among points at the same s on different grids: how far the shift is
    from a fixed fraction of the cell; NaN if no s is shared by two grids."""
    by_s: dict[float, dict[float, float]] = {}
    for cpd, s, z in points:
        if not math.isnan(z):
            by_s.setdefault(round(s, 9), {})[cpd] = z
    spreads = [max(v.values()) - min(v.values()) for v in by_s.values() if len(v) > 1]
    return max(spreads) if spreads else math.nan


def _offset_disc(ctx, grids, p, n_crit, tol):
    """Where the 3 % criterion can miss, at or above the activation gap, the error is the
    grid's own. The diagnostic: the same gaps with the forced disc larger than the body by
    a fraction of a cell (``offset_sweep_cells``; ``offset_disc_cells`` the headline one).
    If the miss is the volume-fraction forcing's no-slip surface lying a fraction of a cell
    inside the disc it forces (a first-order shift of the surface, not a missing force),
    the larger disc removes it, and the offset at which the error vanishes is the same
    fraction of the cell on every grid at the same cells across the gap (T-LUBC-4). No
    scene runs this disc: on a grid whose band resolves the gap, the same offset ruins the
    film (T-LUBC-5, ``_offset_resolved_film``)."""
    off = float(p["offset_disc_cells"])
    sweep = sorted({0.0, off, *(float(x) for x in p["offset_sweep_cells"])})
    rows, zeros = [], []
    for G in grids:
        film = G["films"].get(n_crit)
        if film is None:
            continue
        worst = 0.0
        for q in G["rows"]:
            if q["gap"] < film.activation_gap:
                continue
            errs, its = [], []
            for o in sweep:
                if o == 0.0:
                    errs.append(q["err"])
                    continue
                r = _solve(q["d"], G["spacing"], p, offset_cells=o)
                errs.append(r["F"] / q["jo"] - 1.0)
                its.append(r["iterations"])
            z = zero_error_offset(sweep, errs)
            zeros.append((G["cpd"], q["s"], z))
            worst = max(worst, abs(errs[sweep.index(off)]))
            ctx.metric(f"zero_error_offset_cpd{G['cpd']}_d{q['d']:g}", z)
            rows.append([G["cpd"], q["d"], q["s"], *errs, z, max(its, default=0)])
        ctx.metric(f"max_rel_error_offset_disc_cpd{G['cpd']}", worst)
    if not rows:
        return
    spread = equal_s_spread(zeros)
    ctx.metric("zero_error_offset_equal_s_spread", spread)
    z_all = [z for *_, z in zeros if not math.isnan(z)]
    ctx.table("T-LUBC-4", f"Diagnostic of the errors at and above the activation gap (n_a = "
              f"{n_crit:g}), where the correction is off: the grid's own error with the "
              "body's disc (0, the criterion's) and with the forced disc larger than the body "
              "by a fraction of a cell Delta (the body's gap and Jeffrey & Onishi's force "
              "unchanged); the offset at which the error vanishes (linear between the samples "
              "that bracket it)",
              ["cells/D", "d/a", "s = h/Delta"]
              + [("rel error, body's disc" if o == 0.0 else f"rel error, disc + {o:g} Delta")
                 for o in sweep]
              + ["zero-error offset (cells)", "GMRES its (most)"], rows)
    big = max(abs(x[3]) for x in rows)
    small = max(abs(x[3 + sweep.index(off)]) for x in rows)
    by_s = ", ".join(f"{z:.3g} at s = {s_:.3g}" for _, s_, z in sorted(zeros, key=lambda t: t[1])
                     if not math.isnan(z))
    same_s = ("no s is shared by two grids here" if math.isnan(spread) else
              f"at the same s on different grids it agrees to {spread:.2g} cells")
    where = ("does not vanish within the sampled offsets" if not z_all else
             f"vanishes at an offset of {min(z_all):.3g}-{max(z_all):.3g} cells")
    # the reading follows from the run: a zero inside the samples, and where two grids share
    # an s, the same offset on both (within SHIFT_SPREAD cells)
    fixed = bool(z_all) and (math.isnan(spread) or spread <= SHIFT_SPREAD)
    reading = ("the miss is the volume-fraction forcing's no-slip surface lying a fixed "
               "fraction of a cell inside the disc it forces, a first-order shift of the "
               "surface, not a missing force; its size depends a little on the cells across "
               f"the gap ({by_s})" if fixed else
               "these runs do not show the miss to be a fixed fraction of a cell")
    ctx.note(f"Above the activation gap the grid's own error reaches {big:.3g} with the "
             f"body's disc and at most {small:.3g} with the forced disc {off:g} cells larger "
             f"(T-LUBC-4). The error {where}; {same_s}: {reading}.")
    _offset_resolved_film(ctx, p, off, tol)


def _offset_resolved_film(ctx, p, off, tol):
    """The same offset on a grid whose band resolves the gap (``stokes-cylinder-wall``'s
    kind of grid, and the resolved rebounds'): where the disc's surface sees the body
    band's cells the offset removes the error as on the uniform grids, but across a
    resolved film the surface sees cells far smaller than the body band's, whose shift is
    far smaller than the offset: a single offset cannot serve the resolved reference."""
    q = p["resolved_film_grid"]
    cpd, film_cells = float(q["cells_per_diameter"]), int(q["film_cells"])
    h_body = 2.0 / cpd
    rows = []
    for d in q["d_over_a"]:
        g = wall_grid(float(d), cpd, film_cells, float(p["box"]), ratio=float(q["ratio"]))
        jo = float(jeffrey_onishi(d))
        errs = []
        for o in (0.0, off):
            F, info, _, _ = steady_force(g, 0.0, float(d), V, dt=float(p["dt"]),
                                         radius=1.0 + o * h_body)
            if info["gmres_info"] != 0:
                raise RuntimeError(f"GMRES did not converge at d/a = {d} on the resolved-film "
                                   f"grid (info {info['gmres_info']})")
            errs.append(F / jo - 1.0)
        h_min = float(g.y.widths.min())
        ctx.metric(f"resolved_film_rel_error_d{d:g}", errs[0])
        ctx.metric(f"resolved_film_rel_error_offset_d{d:g}", errs[1])
        rows.append([cpd, film_cells, d, d - 1.0, h_min, errs[0], errs[1]])
    ctx.table("T-LUBC-5", f"The same diagnostic on a grid whose band resolves the gap "
              f"(verification.ibm_setups.wall_grid: {cpd:g} cells/D in the body band, "
              f"{film_cells} cells across the gap, stretched at {q['ratio']:g}): the grid's "
              f"error with the body's disc and with the disc {off:g} body-band cells larger",
              ["cells/D (body band)", "cells across the gap", "d/a", "h/R",
               "smallest cell (y)/R", "rel error, body's disc",
               f"rel error, disc + {off:g} body-band cells"], rows, float_format="{:.4g}")
    film = [r for r in rows if r[3] < 0.5]
    if not film:
        return
    w = max(film, key=lambda r: abs(r[6]))
    # the reading follows from the run: the offset makes the resolved film's force worse
    # than the criterion allows and than the grid's own error
    ruins = abs(w[6]) > max(tol, 2.0 * abs(w[5]))
    if ruins:
        ctx.note(f"On a grid whose band resolves the gap (T-LUBC-5) the grid's own error is "
                 f"{w[5]:+.3g} across the film (d/a = {w[2]:g}) and the same offset makes it "
                 f"{w[6]:+.3g}: the surface's shift is a fraction of the cell it sees, and "
                 "there it sees the film band's, far smaller than the body band's. No scene "
                 "forces a larger disc: a single offset would ruin the resolved reference's "
                 "film, and the corrected rebounds are compared with that reference, whose "
                 "body band has the coarse grids' shift on the disc's sides and top. Meeting "
                 "3 % at the gaps above activation needs a surface shift that follows the "
                 "local cell (and vanishes where a band resolves the gap), in the resolved "
                 "reference as well, or an activation above R, which the correction refuses.")
    else:
        ctx.note(f"On a grid whose band resolves the gap (T-LUBC-5) the same offset moves the "
                 f"film's error from {w[5]:+.3g} to {w[6]:+.3g} (d/a = {w[2]:g}): within "
                 f"{tol:g}, so this run does not rule out a single offset for the resolved "
                 "reference.")


def _check_square_cells(ctx, grids):
    worst = []
    for G in grids:
        for row in G["rows"]:
            g = row["grid"]
            x_end = uniform_extent(g.x.faces, G["spacing"])
            y_end = uniform_extent(g.y.faces, G["spacing"])
            worst.append(x_end >= 1.0 and y_end >= row["d"] + 1.0)
    ctx.check_true("square_cells_at_the_gap", all(worst),
                   "cells are squares of side Delta (to 1e-9) from the symmetry plane to "
                   "x = R and from the wall to the top of the disc, on every grid and gap")


def _table_per_gap(ctx, grids, acts_all):
    rows = []
    for G in grids:
        for q in G["rows"]:
            row = [G["cpd"], G["spacing"], q["d"], q["gap"], q["s"], q["jo"], q["F"],
                   q["err"], -q["err"] * q["s"]]
            for n in acts_all:
                if n in G["films"]:
                    c = G["films"][n].coefficient(q["gap"])
                    row += [c, q["corr"][n], q["err_corr"][n]]
                else:
                    row += [math.nan, math.nan, math.nan]
            row += [q["iterations"], round(q["wall"], 2)]
            rows.append(row)
    cols = ["cells/D", "Delta/R", "d/a", "h/R", "s = h/Delta", "JO", "F_grid/(mu V)",
            "rel error, no correction", "-error * s"]
    for n in acts_all:
        cols += [f"c/mu (n_a = {n:g})", f"F_corr (n_a = {n:g})", f"rel error (n_a = {n:g})"]
    cols += ["GMRES its", "wall s"]
    ctx.table("T-LUBC-1", "Frozen-gap Stokes force of a disc moving toward a wall on coarse "
              "grids without a gap band (uniform square cells Delta = 2R/cells-per-diameter "
              "near the gap), without and with the sub-grid film correction F_corr = F_grid "
              "+ c(h)|V| (activation gap n_a Delta; n/a: n_a Delta > R, not allowed), vs "
              "Jeffrey & Onishi (JO); -error * s: the grid's first-order constant",
              cols, rows, float_format="{:.6g}")


def _criteria(ctx, grids, acts_all, n_crit, tol):
    summary = []
    unchanged, max_change = True, 0.0
    overall_corr, overall_unc = 0.0, 0.0
    for G in grids:
        cpd, rows = G["cpd"], G["rows"]
        err_unc = [q["err"] for q in rows]
        i_unc = int(np.argmax(np.abs(err_unc)))
        e_unc = abs(err_unc[i_unc])
        overall_unc = max(overall_unc, e_unc)
        ctx.metric(f"max_rel_error_uncorrected_cpd{cpd}", e_unc)
        for q in rows:
            ctx.metric(f"rel_error_uncorrected_cpd{cpd}_d{q['d']:g}", q["err"])
        s_need = needed_activation([q["s"] for q in rows], err_unc,
                                   [q["r_grid"] - q["r_table"] for q in rows], tol)
        ctx.metric(f"activation_needed_cells_cpd{cpd}", s_need)
        ctx.metric(f"activation_needed_gap_cpd{cpd}", s_need * G["spacing"])
        for n in acts_all:
            if n not in G["films"]:
                summary.append({"cpd": cpd, "n": n, "allowed": False,
                                "h_a": n * G["spacing"]})
                continue
            h_a = G["films"][n].activation_gap
            e = [q["err_corr"][n] for q in rows]
            i = int(np.argmax(np.abs(e)))
            tag = f"cpd{cpd}" + ("" if n == n_crit else f"_na{n:g}")
            ctx.metric(f"max_rel_error_corrected_{tag}", abs(e[i]))
            for q in rows:
                ctx.metric(f"rel_error_corrected_{tag}_d{q['d']:g}", q["err_corr"][n])
            acting = [abs(q["err_corr"][n]) for q in rows if q["active"][n]]
            resolved = [abs(q["err"]) for q in rows if not q["active"][n]]
            for q in rows:
                if not q["active"][n]:
                    change = abs(q["corr"][n] - q["F"])
                    max_change = max(max_change, change)
                    unchanged = unchanged and q["corr"][n] == q["F"]
            e_act = max(acting, default=math.nan)
            e_res = max(resolved, default=math.nan)
            ctx.metric(f"max_rel_error_where_corrected_{tag}", e_act)
            ctx.metric(f"max_rel_error_above_activation_{tag}", e_res)
            if n == n_crit:
                overall_corr = max(overall_corr, abs(e[i]))
                ctx.check(f"max_rel_error_corrected_cpd{cpd}", abs(e[i]), "<=", tol)
            summary.append({"cpd": cpd, "n": n, "allowed": True, "h_a": h_a,
                            "max_corr": abs(e[i]), "d_corr": rows[i]["d"],
                            "e_act": e_act, "e_res": e_res, "max_unc": e_unc,
                            "d_unc": rows[i_unc]["d"], "s_need": s_need,
                            "passed": abs(e[i]) <= tol,
                            "fails": [(q["d"], q["s"], q["err_corr"][n], q["active"][n])
                                      for q in rows if abs(q["err_corr"][n]) > tol]})
    ctx.metric("max_rel_error_corrected", overall_corr)
    ctx.metric("max_rel_error_uncorrected", overall_unc)
    ctx.metric("max_change_above_activation", max_change)
    ctx.check_true("no_double_counting", unchanged,
                   "at every gap at or above the activation gap (every grid and activation) "
                   "the corrected force is the uncorrected one, bit for bit "
                   f"(largest change {max_change:.3g})")
    srows = []
    for S in summary:
        G = next(g for g in grids if g["cpd"] == S["cpd"])
        if not S["allowed"]:
            srows.append([S["cpd"], G["spacing"], S["n"], S["h_a"], "no (h_a > R)"]
                         + [math.nan] * 6 + ["-"])
            continue
        srows.append([S["cpd"], G["spacing"], S["n"], S["h_a"], "yes", S["max_corr"],
                      S["d_corr"], S["e_act"], S["e_res"], S["max_unc"], S["s_need"],
                      ("pass" if S["passed"] else "FAIL") if S["n"] == n_crit
                      else "(reported)"])
    gaps = ", ".join(f"{q['d']:g}" for q in grids[0]["rows"])
    title = (f"Summary per grid and activation: max |F/F_JO - 1| over d/a in {{{gaps}}} "
             "with the correction; where it acts (h < h_a: the calibration's error on "
             "this grid) and above (h >= h_a: the grid's own IBM error, untouched); "
             f"without it; the activation (cells) the grid would need for {tol:g} at every "
             f"gap (it must exceed this; 0: none needed); the criterion is n_a = {n_crit:g}")
    ctx.table("T-LUBC-2", title,
              ["cells/D", "Delta/R", "n_a", "h_a/R", "allowed", "max |error| corrected",
               "at d/a", "max |error| where corrected", "max |error| above h_a",
               "max |error| uncorrected", "activation needed (cells)", "criterion"],
              srows, float_format="{:.4g}")
    return summary


def _universality(ctx, grids, p, utol):
    """r on each case grid against the table; on the calibration grid at the same s (the
    table's interpolation alone) for the grids of ``interpolation_check``."""
    cal: dict[float, float] = {}
    for G in grids:
        if G["cpd"] in p["interpolation_check"]:
            for q in G["rows"]:
                s = round(q["s"], 12)
                if s not in cal:
                    cal[s] = calibration_fraction(
                        q["s"], unforced_wall_rows=int(p["unforced_wall_rows"]))
    rows, dev, rel, interp = [], [], [], []
    for G in grids:
        worst = 0.0
        for q in G["rows"]:
            d_abs = q["r_grid"] - q["r_table"]
            worst = max(worst, abs(d_abs))
            dev.append((abs(d_abs), G["cpd"], q["d"], q["s"]))
            rel.append(abs(q["r_grid"] / q["r_table"] - 1.0))
            rc = cal.get(round(q["s"], 12), math.nan)
            if not math.isnan(rc):
                interp.append((abs(rc - q["r_table"]), q["s"], rc - q["r_table"]))
            rows.append([G["cpd"], q["d"], q["s"], q["r_grid"], q["r_table"], d_abs,
                         q["r_grid"] / q["r_table"] - 1.0, rc, rc - q["r_table"],
                         q["r_grid"] - rc])
        ctx.metric(f"max_resolved_fraction_deviation_cpd{G['cpd']}", worst)
    top = max(dev)
    ctx.metric("max_resolved_fraction_deviation", top[0])
    ctx.metric("max_resolved_fraction_rel_deviation", max(rel))
    i_top = max(interp, default=(math.nan, math.nan, math.nan))
    ctx.metric("max_table_interpolation_error", i_top[0])
    ctx.check("max_resolved_fraction_deviation", top[0], "<=", utol)
    ctx.table("T-LUBC-3", "The calibration's universality: the resolved fraction r = F_grid/"
              "F_JO on each case grid against the table of core/film.py at the same s = "
              "h/Delta (absolute deviation: the corrected force's relative error wherever "
              "the correction acts; relative deviation: large only where r itself is small); "
              "r on the calibration grid (Delta = R/25) at the same s splits the deviation "
              "into the table's interpolation and the grid's dependence (n/a: not measured)",
              ["cells/D", "d/a", "s", "r grid", "r table", "r grid - r table",
               "r grid / r table - 1", "r calibration grid", "interpolation error",
               "r grid - r calibration grid"], rows, float_format="{:.5g}")
    return {"top": top, "interp": i_top, "points": sorted({(x[1], x[2]) for x in interp})}


def _figure(ctx, grids, acts_all, n_crit, tol, utol, dev):
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 4.8), layout="constrained")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, G in enumerate(grids):
        c = colors[k % len(colors)]
        h = np.array([q["gap"] for q in G["rows"]])
        ax.loglog(h, [abs(q["err"]) for q in G["rows"]], "o--", color=c, mfc="none",
                  label=f"{G['cpd']} cells/D, no correction")
        for n in G["activations"]:
            style = "s-" if n == n_crit else "^:"
            ax.loglog(h, [abs(q["err_corr"][n]) for q in G["rows"]], style, color=c,
                      label=f"{G['cpd']} cells/D, corrected, n_a = {n:g}")
        ax.axvline(G["films"][n_crit].activation_gap, color=c, lw=0.8, alpha=0.5)
        s = np.array([q["s"] for q in G["rows"]])
        bx.semilogx(s, [q["r_grid"] - q["r_table"] for q in G["rows"]], "o-", color=c,
                    label=f"{G['cpd']} cells/D")
    ax.axhline(tol, color="k", lw=1, ls="-.", label=f"criterion {tol:g}")
    ax.set(xlabel="h/a = d/a - 1 (thin lines: activation gap, n_a = "
                  f"{n_crit:g})", ylabel="|F/F_JO - 1|",
           title="force error against the gap")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5)
    if dev["points"]:
        s_cal, d_cal = zip(*dev["points"], strict=True)
        bx.semilogx(s_cal, d_cal, "kx", label="calibration grid (the table's "
                    "interpolation alone)")
    for sgn in (-1, 1):
        bx.axhline(sgn * utol, color="k", lw=1, ls="-.")
    bx.axhline(0.0, color="k", lw=0.5)
    bx.set(xlabel="s = h/Delta (cells across the gap)", ylabel="r_grid - r_table",
           title="resolved fraction: case grids against the table "
                 f"(criterion +-{utol:g})")
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=7)
    ctx.figure("lubrication_correction", fig)


def _notes(ctx, grids, summary, n_crit, tol, dev):
    for S in summary:
        if not S["allowed"]:
            ctx.note(f"{S['cpd']} cells/D: n_a = {S['n']:g} is not allowed (h_a = "
                     f"{S['h_a']:.3g} R > R): not computed.")
            continue
        if S["max_corr"] <= tol:
            continue
        G = next(g for g in grids if g["cpd"] == S["cpd"])
        fails = "; ".join(f"d/a = {d:g} (s = {s:.3g} cells): {e:+.4g}" for d, s, e, _ in
                          S["fails"])
        if any(active for *_, active in S["fails"]):
            why = ("Some of these gaps are below the activation gap: there the correction "
                   "acts and misses, the calibration does not carry over to this grid "
                   "(T-LUBC-3).")
        else:
            why = ("These gaps are at or above the activation gap: the correction is off "
                   "there by design and the error is the grid's own first-order IBM deficit "
                   "(about 0.45/s of the force; T-LUBC-1's -error * s), untouched.")
        need = S["s_need"]
        need_txt = ("no activation would: the correction itself misses by more than "
                    f"{tol:g} below it" if math.isnan(need) else
                    f"an activation above {need:.3g} cells (h_a > {need * G['spacing']:.3g} "
                    "R" + (", beyond the allowed h_a <= R" if need * G["spacing"] >= 1.0
                           else "") + ")")
        what = "criterion FAILS" if S["n"] == n_crit else "bound (reported) is missed"
        ctx.note(f"{S['cpd']} cells/D, n_a = {S['n']:g} (h_a = {S['h_a']:.3g} R): the "
                 f"{tol:g} {what} by {S['max_corr'] - tol:.3g} at {fails}. {why} Where "
                 f"the correction acts the largest error is {S['e_act']:.3g}. Meeting {tol:g} "
                 f"at every gap on this grid needs {need_txt}.")
    top, interp = dev["top"], dev["interp"]
    split = ("the table's interpolation was not measured in this run" if math.isnan(interp[0])
             else "the table's interpolation alone (the calibration grid at the case's s) is "
                  f"off by at most {interp[0]:.3g} (at s = {interp[1]:.3g}), so the rest is "
                  "the grid's dependence: r depends mostly on the cells across the gap "
                  "and a little on the gap in radii at the same s (on the cells per "
                  "diameter; T-LUBC-3, last column)")
    ctx.note(f"Universality: max |r_grid - r_table| = {top[0]:.3g} at {top[1]} cells/D, "
             f"d/a = {top[2]:g} (s = {top[3]:.3g}); {split}.")
    rows = int(ctx.params["unforced_wall_rows"])
    jumps = ", ".join(f"{n:g} cells: {1.0 - resolved_fraction(float(n), rows):.3g}"
                      for n in sorted({S["n"] for S in summary if S["allowed"]}))
    ctx.note("At the activation gap the correction switches off from c = mu f_JO (1 - "
             "r(n_a)) to 0: the force on a body crossing h_a drops by the share 1 - r(n_a) "
             f"of the exact force ({jumps}), the grid's deficit just below h_a.")
