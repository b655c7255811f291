"""Case ``stokes-cylinder-wall``: the IBM + fluid solver reproduce the exact Stokes force on a
cylinder moving toward a plane wall, from d/a = 5 down to the lubrication range.

Problem. A disc of radius ``a = R = 1`` (mu = rho = 1) centred at ``(0, d)`` moves toward
the wall ``y = 0`` at ``V = -1`` in Stokes flow. The geometry is frozen (the disc stays at
``d``; its surface velocity is imposed by the implicit volume-fraction forcing of
``core.ibm.DiscIBM``), so the flow is steady: it is the fixed point of one Stokes step with
the IBM hook, found by GMRES on the step map (``core.steady.steady_stokes``). The half
domain ``[0, L/2] x [0, L]`` has a symmetry plane at x = 0 and no-slip walls elsewhere,
``L = 160 a`` (the box check below shows it is far enough). The force per unit length is
``F = -rho sum(f dV)`` (``DiscIBM.force``), reported as ``F/(mu V)``.

Grid (``verification.ibm_setups.wall_bands``, one rule for every gap ``h = d - a``): a
uniform wall band of ``film_cells`` cells across the gap that covers the lubrication film
up to 3h (``core.grid.FILM_FACTOR``, the rebound grid's rule with ``eta R -> h``), a fine x
band over the lubrication neck ``x < max(0.3 a, 2 sqrt(2 a h))`` with ``film_cells`` cells
across it, ``cells_per_diameter`` cells per diameter around the disc, geometric stretching
at ``ratio`` to the box. Refinement doubles ``cells_per_diameter`` and ``film_cells``
together and halves ``ratio - 1``, so that every cell halves, the stretched ones included
(their width at a distance s from a band is about ``(ratio - 1) s``): with the ratio held
at 1.1 the stretched cells beyond the film band do not refine, and the small-gap errors do
not fall monotonically (shown in T-JO-2). The finest quick grid is the rebound grid's
setting (ratio 1.1). The step ``dt = 100 a^2/nu`` puts every cell at ``nu dt/h^2 >= 2500``,
where the fixed point no longer depends on dt (checked in T-JO-2; at ``nu dt/h^2 = O(1)``
it does, see ``settling-channel``).

Reference. Jeffrey & Onishi (Q. J. Mech. Appl. Math. 34, 1981), exact bipolar-coordinate
solution: ``F/(mu V) = 4 pi/(alpha - tanh alpha)``, ``cosh alpha = d/a``; small gap
``3 sqrt 2 pi (a/h)^(3/2) [1 + 21/20 h/a + ...]`` (both in ``theory.lubrication``; the table
of values in ``verification/CASES.md``).

Check. For d/a in {5, 2, 1.5, 1.1, 1.05, 1.02} on three (quick) or four (full; three for d/a
<= 1.05, the tier's ``max_grid_small_gap``) grids: ``max_rel_error`` (d/a >= 1.1, finest
grid) <= 0.03, ``max_rel_error_small_gap`` (d/a in {1.05, 1.02}, finest grid) <= 0.05, the
error of every d/a falls with each refinement, and ``box_sensitivity`` (relative change of F
when L doubles, at d/a = 5, the most box-sensitive gap) <= 0.01. ``observed_order``: slope
of the max-norm relative error over all six d/a against the body cell size, fitted over the
finest three grids (``verification.convergence.ConvergenceTable``); per-d/a slopes are
metrics too. T-JO-2 also records the film-band finding: with the fine wall band stopped at h
(the seed's "cells across eta R" alone) the film at ``x ~ sqrt(2 a h)`` lies in stretched
cells and the error at d/a = 1.1 stalls (the record's notes give the numbers).
"""

from __future__ import annotations

import math
import time

import numpy as np

from theory.lubrication import jeffrey_onishi, jeffrey_onishi_small_gap
from verification.case import register
from verification.convergence import ConvergenceTable, fitted_order
from verification.ibm_setups import steady_wall_force

GAPS = [5.0, 2.0, 1.5, 1.1, 1.05, 1.02]
SMALL = (1.05, 1.02)

PARAMS = {
    "quick": {
        "numba_threads": 1, "d_over_a": GAPS, "box": 160.0, "dt": 100.0,
        # (cells per diameter, film cells across the gap, stretching ratio), coarse to fine
        "grids": [[10, 5, 1.4], [20, 10, 1.2], [40, 20, 1.1]],
        "box_check": {"d_over_a": [5.0, 2.0], "boxes": [40.0, 80.0, 160.0, 320.0],
                      "grid": 1, "metric_boxes": [160.0, 320.0], "metric_d": 5.0},
        "dt_check": {"d_over_a": 2.0, "grid": 1, "dts": [1.0, 100.0]},
        "film_check": {"d_over_a": 1.1, "grids": [1, 2]},
        "fixed_ratio_check": {"d_over_a": [1.1, 1.05, 1.02], "ratio": 1.1, "grids": [0, 1],
                              "main_grid": 2},
        "anisotropy_check": {"d_over_a": 1.05, "grid": 1},
    },
    "full": {
        "numba_threads": 1, "d_over_a": GAPS, "box": 160.0, "dt": 100.0,
        "grids": [[10, 5, 1.4], [20, 10, 1.2], [40, 20, 1.1], [80, 40, 1.05]],
        # on the fourth grid a small gap needs thousands of GMRES iterations: d/a in
        # {1.05, 1.02} stop at the third grid (the lubrication scale is resolved there by
        # 20 cells)
        "max_grid_small_gap": 3,
        "box_check": {"d_over_a": [5.0, 2.0, 1.1], "boxes": [40.0, 80.0, 160.0, 320.0],
                      "grid": 2, "metric_boxes": [160.0, 320.0], "metric_d": 5.0},
        "dt_check": {"d_over_a": 2.0, "grid": 2, "dts": [1.0, 10.0, 100.0, 1000.0]},
        "film_check": {"d_over_a": 1.1, "grids": [0, 1, 2]},
        "fixed_ratio_check": {"d_over_a": [1.1, 1.05, 1.02], "ratio": 1.1, "grids": [0, 1],
                              "main_grid": 2},
        "anisotropy_check": {"d_over_a": 1.05, "grid": 1},
    },
}


def _solve(d, grid_spec, box, dt, film=True, **band_kw):
    cpd, film_cells, ratio = grid_spec
    r = steady_wall_force(d, cpd, int(film_cells), box, film=film, ratio=ratio, dt=dt,
                          **band_kw)
    if r.gmres_info != 0:
        raise RuntimeError(f"GMRES did not converge at d/a = {d}, grid {grid_spec} "
                           f"(info {r.gmres_info})")
    return r


@register(
    "stokes-cylinder-wall",
    title="Stokes force on a cylinder moving toward a wall (frozen geometry, steady) vs "
          "Jeffrey & Onishi",
    reference="Jeffrey & Onishi, Q. J. Mech. Appl. Math. 34 (1981) 129-137: F = 4 pi mu V/"
              "(alpha - tanh alpha), cosh alpha = d/a",
    params=PARAMS,
    headline="max_rel_error",
    tolerances={"max_rel_error": (0.01, 1e-6), "max_rel_error_small_gap": (0.01, 1e-6),
                "observed_order": (0.01, 0.0), "box_sensitivity": (0.05, 1e-7)},
)
def run(ctx):
    p = ctx.params
    grids = [tuple(g) for g in p["grids"]]
    box, dt = float(p["box"]), float(p["dt"])
    max_small = int(p.get("max_grid_small_gap", len(grids)))
    t_start = time.perf_counter()

    # --- main sweep ---------------------------------------------------------------------
    res: dict[float, list] = {}
    for d in p["d_over_a"]:
        n = max_small if d in SMALL else len(grids)
        res[d] = [_solve(d, g, box, dt) for g in grids[:n]]
    rows, errs, tabs = [], {}, {}
    for d in p["d_over_a"]:
        ref = jeffrey_onishi(d)
        e = [r.coefficient / ref - 1.0 for r in res[d]]
        errs[d] = e
        tabs[d] = tab = ConvergenceTable(h_name="h/a", info=())
        for i, ei in enumerate(e):
            tab.add_level(2.0 / grids[i][0], err=abs(ei))
        rates = tab.rates("err")
        for i, r in enumerate(res[d]):
            cpd, film_cells, ratio = grids[i]
            rich = math.nan
            if i >= 1:  # Richardson with the formal order 1 on this and the coarser grid
                rich = 2.0 * r.coefficient - res[d][i - 1].coefficient
            rows.append([d, ref, i, cpd, film_cells, ratio, f"{r.grid.x.n}x{r.grid.y.n}",
                         r.coefficient, e[i], "-" if math.isnan(rates[i]) else
                         f"{rates[i]:.2f}", rich, rich / ref - 1.0 if i else math.nan,
                         r.iterations, round(r.wall_time, 2)])
    ctx.table("T-JO-1", "F/(mu V) of a cylinder approaching a wall (Stokes, steady, frozen "
              f"geometry), box L = {box:g} a, dt = {dt:g} a^2/nu, vs Jeffrey & Onishi (JO); "
              "grid = (cells per diameter, cells across the gap and the neck, stretching "
              "ratio); rate = pairwise observed order of |error| in the body cell size; "
              "Richardson with order 1 from this grid and the previous one",
              ["d/a", "JO", "grid", "cells/D", "gap cells", "ratio", "nx x ny",
               "F/(mu V)", "rel error", "rate", "Richardson p=1", "Richardson rel error",
               "GMRES its", "wall s"], rows, float_format="{:.6g}")

    big = [d for d in p["d_over_a"] if d >= 1.1]
    small = [d for d in p["d_over_a"] if d in SMALL]
    max_err = max(abs(errs[d][-1]) for d in big)
    max_small_err = max(abs(errs[d][-1]) for d in small)
    ctx.metric("max_rel_error", max_err)
    ctx.metric("max_rel_error_small_gap", max_small_err)
    ctx.check("max_rel_error", max_err, "<=", 0.03)
    ctx.check("max_rel_error_small_gap", max_small_err, "<=", 0.05)
    for d in p["d_over_a"]:
        ctx.metric(f"rel_error_d{d:g}", errs[d][-1])
    falls = {d: all(abs(b) < abs(a) for a, b in zip(errs[d][:-1], errs[d][1:], strict=True))
             for d in p["d_over_a"]}
    ctx.check_true("errors_fall_with_refinement", all(falls.values()),
                   "|F/F_JO - 1| decreases with every refinement, for every d/a ("
                   + ", ".join(f"{d:g}: {'yes' if ok else 'NO'}" for d, ok in falls.items())
                   + ")")
    # observed order: max norm over all d/a, on the grids every d/a has
    n_common = min(len(e) for e in errs.values())
    worst = ConvergenceTable(h_name="h/a", info=())
    for i in range(n_common):
        worst.add_level(2.0 / grids[i][0], err=max(abs(errs[d][i]) for d in p["d_over_a"]))
    e_max = worst.errors["err"]
    fit = worst.fitted("err")
    ctx.metric("observed_order", fit.slope)
    for d in p["d_over_a"]:
        ctx.metric(f"observed_order_d{d:g}", tabs[d].fitted("err").slope)
    if len(grids) > n_common:
        large = ConvergenceTable(h_name="h/a", info=())
        for i, g in enumerate(grids):
            large.add_level(2.0 / g[0], err=max(abs(errs[d][i]) for d in p["d_over_a"]
                                                if len(errs[d]) == len(grids)))
        ctx.metric("observed_order_large_gaps_finest3", large.fitted("err").slope)

    # --- box size -------------------------------------------------------------------------
    bc = p["box_check"]
    gb = grids[bc["grid"]]
    brows, bvals = [], {}
    for d in bc["d_over_a"]:
        for L in bc["boxes"]:
            r = _solve(d, gb, L, dt)
            bvals[(d, L)] = r.coefficient
            brows.append(["box", d, f"L = {L:g} a", f"{gb}", r.coefficient,
                          r.coefficient / jeffrey_onishi(d) - 1.0, r.iterations])
    L1, L2 = bc["metric_boxes"]
    dm = bc["metric_d"]
    sens = abs(bvals[(dm, L2)] / bvals[(dm, L1)] - 1.0)
    ctx.metric("box_sensitivity", sens)
    ctx.check("box_sensitivity", sens, "<=", 0.01)
    for d in bc["d_over_a"]:
        ctx.metric(f"box_change_L40_to_L{max(bc['boxes']):g}_d{d:g}",
                   bvals[(d, max(bc["boxes"]))] / bvals[(d, min(bc["boxes"]))] - 1.0)

    # --- time step of the fixed point -------------------------------------------------
    dc = p["dt_check"]
    gd = grids[dc["grid"]]
    dvals = {}
    for s in dc["dts"]:
        r = _solve(dc["d_over_a"], gd, box, s)
        dvals[s] = r.coefficient
        hmin = min(r.grid.min_spacing())
        brows.append(["time step", dc["d_over_a"], f"dt = {s:g} a^2/nu (nu dt/h_min^2 = "
                      f"{s / hmin**2:.3g})", f"{gd}", r.coefficient,
                      r.coefficient / jeffrey_onishi(dc["d_over_a"]) - 1.0, r.iterations])
    dt_sens = abs(dvals[min(dc["dts"])] / dvals[max(dc["dts"])] - 1.0)
    ctx.metric("dt_sensitivity", dt_sens)

    # --- film band and fixed ratio: documented findings ---------------------------------
    fc = p["film_check"]
    film_err = []
    for i in fc["grids"]:
        r = _solve(fc["d_over_a"], grids[i], box, dt, film=False)
        e = r.coefficient / jeffrey_onishi(fc["d_over_a"]) - 1.0
        film_err.append(e)
        brows.append(["wall band only up to h", fc["d_over_a"], "film band 1 h (not 3 h)",
                      f"{grids[i]}", r.coefficient, e, r.iterations])
        ctx.metric(f"rel_error_film_band_h_d{fc['d_over_a']:g}_grid{i}", e)
    g_fixed = (grids[fc["grids"][0]][0], grids[fc["grids"][0]][1], 1.1)
    r = _solve(fc["d_over_a"], g_fixed, box, dt, film=False)
    film_fixed = r.coefficient / jeffrey_onishi(fc["d_over_a"]) - 1.0
    brows.append(["wall band only up to h", fc["d_over_a"], "film band 1 h, ratio 1.1",
                  f"{g_fixed}", r.coefficient, film_fixed, r.iterations])
    fr = p["fixed_ratio_check"]
    fixed = {}
    for d in fr["d_over_a"]:
        fixed[d] = []
        for i in fr["grids"]:
            g = (grids[i][0], grids[i][1], fr["ratio"])
            r = _solve(d, g, box, dt)
            e = r.coefficient / jeffrey_onishi(d) - 1.0
            fixed[d].append(e)
            brows.append(["ratio held at 1.1", d, f"ratio {fr['ratio']:g}", f"{g}",
                          r.coefficient, e, r.iterations])
        fixed[d].append(errs[d][fr["main_grid"]])  # the main path's grid at this ratio
    ac = p["anisotropy_check"]
    ga = grids[ac["grid"]]
    aniso = {}
    for label, kw in (("gap (y) cells doubled only", {"gap": 2 * ga[1], "neck": ga[1]}),
                      ("neck (x) cells doubled only", {"gap": ga[1], "neck": 2 * ga[1]})):
        r = _solve(ac["d_over_a"], (ga[0], kw["gap"], ga[2]), box, dt, neck_cells=kw["neck"])
        e = r.coefficient / jeffrey_onishi(ac["d_over_a"]) - 1.0
        aniso[label] = e
        brows.append(["anisotropy", ac["d_over_a"], label, f"({ga[0]}, gap {kw['gap']}, "
                      f"neck {kw['neck']}, {ga[2]})", r.coefficient, e, r.iterations])
    ctx.table("T-JO-2", "Checks of the set-up: box size L (half domain [0, L/2] x [0, L]); "
              "the time step of the steady fixed point; the film band (wall band only up to "
              "the gap h instead of 3 h, as with the seed's 'cells across eta R' alone); the "
              "stretching ratio held at 1.1 instead of refined with the cells; the gap and "
              "neck cells refined separately",
              ["check", "d/a", "variant", "grid", "F/(mu V)", "rel error vs JO",
               "GMRES its"], brows, float_format="{:.6g}")

    # --- figures ------------------------------------------------------------------------
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4))
    for d in p["d_over_a"]:
        hh = np.array([2.0 / grids[i][0] for i in range(len(errs[d]))])
        ee = np.abs(np.array(errs[d]))
        f = fitted_order(hh, ee)
        ax.loglog(hh, ee, "o-", label=f"d/a = {d:g} (slope {f.slope:.2f})")
    hh = np.array([2.0 / g[0] for g in grids])
    ax.loglog(hh, 0.5 * e_max[-1] * (hh / hh[n_common - 1]), "k--", lw=1, label="slope 1")
    ax.set(xlabel="body cell size h/a (gap cells and ratio - 1 refined with it)",
           ylabel="|F/F_JO - 1|", title="error vs grid")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    dd = np.geomspace(1.005, 6.0, 300)
    bx.loglog(dd - 1.0, [jeffrey_onishi(x) for x in dd], "k-", label="Jeffrey & Onishi")
    bx.loglog(dd - 1.0, [jeffrey_onishi_small_gap(x) for x in dd], "k:",
              label="lubrication expansion")
    for i in range(len(grids)):
        pts = [(d, res[d][i].coefficient) for d in p["d_over_a"] if len(res[d]) > i]
        bx.loglog([q[0] - 1.0 for q in pts], [q[1] for q in pts], "os^D"[i % 4], mfc="none",
                  label=f"IBM, grid {i} {grids[i]}")
    bx.set(xlabel="h/a = d/a - 1", ylabel="F/(mu V)", title="force vs gap")
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=7)
    ctx.figure("stokes_cylinder_wall", fig)

    # --- notes ----------------------------------------------------------------------------
    worst_d = max(big, key=lambda d: abs(errs[d][-1]))
    flips = [d for d in p["d_over_a"] if any(a * b < 0 for a, b in zip(errs[d][:-1],
                                                                         errs[d][1:],
                                                                         strict=True))]
    ctx.note(
        f"Finest grid: max |error| {max_err:.3g} over d/a >= 1.1 (at d/a = {worst_d:g}), "
        f"{max_small_err:.3g} at d/a in {{1.05, 1.02}}. For d/a >= 1.5 the error is negative "
        "and halves with the cell size (the volume-fraction IBM is first order: its "
        "effective surface lies a fraction of a cell inside the true one); at d/a <= 1.1 the "
        "force is dominated by the film, resolved by the gap cells, and the errors are "
        "smaller but fall faster than first order on these grids (not asymptotic: "
        "contributions of opposite sign from the neck cells, wide along x, and the wall "
        "cells partly cancel; T-JO-2). The error changes sign along the refinement at "
        + (f"d/a = {', '.join(f'{d:g}' for d in flips)}" if flips else "no d/a")
        + ". Observed order of the max-norm error over all d/a: "
        f"{fit.slope:.3f} (grids {list(range(n_common))}).")
    ctx.note(
        f"Box: at d/a = {dm:g}, F changes by {sens:.2g} from L = {L1:g} a to {L2:g} a; from "
        f"L = {min(bc['boxes']):g} a to {max(bc['boxes']):g} a by "
        + ", ".join(f"{bvals[(d, max(bc['boxes']))] / bvals[(d, min(bc['boxes']))] - 1.0:+.3g}"
                    f" (d/a = {d:g})" for d in bc["d_over_a"])
        + ": a box of 40 a would bias d/a = 5 by about 1 %. Time step: F changes by "
        f"{dt_sens:.2g} between dt = {min(dc['dts']):g} and {max(dc['dts']):g} a^2/nu.")
    ctx.note(
        f"Film band (d/a = {fc['d_over_a']:g}): with the uniform wall band stopped at h the "
        "errors are " + ", ".join(f"{e:+.3g}" for e in film_err) + " on grids "
        f"{fc['grids']} against " + ", ".join(f"{errs[fc['d_over_a']][i]:+.3g}"
                                               for i in fc["grids"])
        + " with the band up to 3 h: the film at x ~ sqrt(2 a h), where the local gap is "
        "2-3 h, then sits in stretched cells, and converges only as fast as they refine: "
        f"with the ratio held at 1.1 the error is {film_fixed:+.3g} on grid "
        f"{g_fixed} and {film_err[-1]:+.3g} on grid {grids[fc['grids'][-1]]} (it hardly moves "
        "while the cells halve). "
        f"Anisotropy (d/a = {ac['d_over_a']:g}, grid {ga}, error "
        f"{errs[ac['d_over_a']][ac['grid']]:+.3g}): "
        + ", ".join(f"{k}: {v:+.3g}" for k, v in aniso.items())
        + ": finer wall cells alone raise F, finer neck cells alone lower it; refined together "
        "their errors partly cancel. Ratio held at 1.1: errors "
        + "; ".join(f"d/a = {d:g}: " + ", ".join(f"{e:+.3g}" for e in fixed[d])
                    for d in fr["d_over_a"])
        + f" (grids {fr['grids']} at ratio {fr['ratio']:g}, then grid {fr['main_grid']}): not "
        "monotone, because the "
        "stretched cells next to the film do not refine.")
    ctx.note(f"wall time of the case body: {time.perf_counter() - t_start:.1f} s")
