"""Case ``grid-refinement-rebound``: ``V_t``, ``V_c``, ``e`` and ``t_c`` of one rebound
converge with the grid.

Problem. One rebound of the seed's scene, eta = 0.01, alpha = 1, St about 3 St_c (target
57; the St the DNS reaches is reported), on three grids refined by 2 everywhere: cells
across the cut-off ``eta R`` at the wall (``gap_cells``), cells per diameter along the fall
path and around the body, and cells per radius along x in the lubrication neck.

* full tier: the seed's scene (release from 90 R, 20R x 100R half domain), levels
  (cells per diameter, gap cells, x cells per radius) = (15, 10, 50), (30, 20, 100) (the
  seed's resolution, 94 x 1500 cells), (60, 40, 200);
* quick tier: a shorter fall (release from 15 R in a 20R x 25R half domain, from the coarse
  preset ``seed-rebound-quick.toml``) on (7.5, 5, 25), (15, 10, 50), (30, 20, 100).

The physical scene is held fixed: the viscosity is computed once, from the tier's base
scene and the target St (``theory/drag.py``), and set as ``fluid.viscosity`` on every level,
so only the grid changes. Runs go through the cached sweep (``verification/sweep.py``).

Reference. Richardson extrapolation and the Grid Convergence Index (Celik et al., J. Fluids
Eng. 130, 078001, 2008; safety factor 1.25; ``verification/convergence.py``), grid size
``h = eta R / gap_cells`` (refinement ratio 2 between levels).

Check. ``gci_fine_e`` (GCI_12 of e on the finest grid, a fraction) is reported for every
tier; the full tier accepts ``gci_fine_e <= 0.05`` (5 %). The quick tier's grids are coarser
than the seed's, and its criterion is only that the GCI is finite (the data converge); the
5 % target is a full-tier criterion. ``observed_order_e`` and the order and GCI of every
quantity (``V_t``, ``V_c``, ``V_r``, ``e``, ``t_c``, ``V_c/V_t``, ``-V_r/V_c`` and the
one-point ``St (1 - e)``) are reported, with the convergence type (monotonic or
oscillatory).

Tables: T-GRID-1 (per grid: cells, V_t, V_c, e, t_c, wall time; then order, extrapolated
value and GCI per quantity), T-GRID-2 (the whole GCI record of every quantity). Figure
``grid_refinement_rebound``.
"""

from __future__ import annotations

import math

import numpy as np

from verification import rebound_study as RS
from verification.case import register

PARAMS = {"quick": {"study": "quick", "gci_limit": None},
          "full": {"study": "full", "gci_limit": 0.05}}
LABELS = {"V_t": "|V_t| (m/s)", "V_c": "|V_c| (m/s)", "V_r": "V_r (m/s)", "e": "e",
          "t_c": "t_c (s)", "Vc_over_Vt": "V_c/V_t", "minus_Vr_over_Vc": "-V_r/V_c",
          "stc_point": "St (1 - e)"}


@register("grid-refinement-rebound", title="Grid convergence of one rebound (V_t, V_c, e, t_c)",
          reference="Richardson extrapolation and GCI (Celik et al. 2008), refinement ratio 2",
          params=PARAMS, headline="gci_fine_e",
          tolerances={"gci_fine_e": 0.1, "observed_order_e": 0.05})
def run(ctx):
    p = ctx.params
    sp = RS.GRID_STUDY[p["study"]]
    g = RS.grid_study(sp, ctx)
    from core.scene import grid_shape

    shapes = [grid_shape(s) for s in g.scenes]
    for q, res in g.gci.items():
        ctx.metric(f"observed_order_{q}", res.p if res is not None else math.nan)
        ctx.metric(f"gci_fine_{q}", res.gci_fine if res is not None else math.nan)
        ctx.metric(f"gci_coarse_{q}", res.gci_coarse if res is not None else math.nan)
        ctx.metric(f"extrapolated_{q}", res.phi_ext21 if res is not None else math.nan)
    for i, (r, inf) in enumerate(zip(g.results, g.info, strict=True)):
        ctx.metric(f"e_level{i + 1}", RS.as_float(r.get("e")))
        ctx.metric(f"wall_time_s_level{i + 1}", RS.as_float(inf.get("wall_time_s")))
        ctx.metric(f"cpu_time_s_level{i + 1}", RS.as_float(inf.get("cpu_time_s")))
        ctx.metric(f"steps_level{i + 1}", RS.as_float(r.get("steps")))
    ctx.metric("St_finest", g.values["St"][-1])
    ctx.metric("viscosity", g.mu)

    # ---- T-GRID-1: per grid, then order / extrapolation / GCI per quantity
    main_q = ["V_t", "V_c", "e", "t_c"]
    cols = ["row", "cells per D", "gap cells", "x cells per R", "cells", "h / R", "St",
            *[LABELS[q] for q in main_q], "wall time (s)", "CPU time (s)", "steps"]
    rows = []
    for i, (lv, sc, r, inf) in enumerate(zip(g.levels, g.scenes, g.results, g.info,
                                             strict=True)):
        nx, ny = shapes[i]
        rows.append([f"level {i + 1}", lv[0], lv[1], lv[2], f"{nx} x {ny} = {nx * ny}",
                     g.h[i] / sc.body.radius, g.values["St"][i],
                     *[g.values[q][i] for q in main_q], RS.as_float(inf.get("wall_time_s")),
                     RS.as_float(inf.get("cpu_time_s")), int(r.get("steps") or 0)])
    blank = [""] * 6
    for name, attr in (("observed order p", "p"), ("extrapolated (Richardson)", "phi_ext21"),
                       ("GCI_fine (%)", "gci_fine"), ("GCI_coarse (%)", "gci_coarse"),
                       ("convergence", "convergence")):
        vals = []
        for q in main_q:
            res = g.gci[q]
            v = getattr(res, attr) if res is not None else math.nan
            if attr.startswith("gci") and isinstance(v, float):
                v = 100.0 * v
            vals.append(v)
        rows.append([name, *blank, *vals, "", "", ""])
    ctx.table("T-GRID-1", f"One rebound on three grids (eta = 0.01, alpha = 1, fixed viscosity "
              f"{g.mu:.6g} Pa s, {p['study']} tier); h = eta R / gap cells, ratio 2; GCI of "
              "Celik et al. (2008), safety factor 1.25", cols, rows)

    cols2 = ["quantity", "phi coarse", "phi medium", "phi fine", "p", "convergence",
             "extrapolated", "e_a21 (%)", "GCI_fine (%)", "GCI_coarse (%)",
             "asymptotic ratio"]
    rows2 = []
    for q, res in g.gci.items():
        v = g.values[q]
        if res is None:
            rows2.append([LABELS[q], *v, math.nan, "n/a", math.nan, math.nan, math.nan,
                          math.nan, math.nan])
            continue
        rows2.append([LABELS[q], *v, res.p, res.convergence, res.phi_ext21,
                      100 * res.e_a21, 100 * res.gci_fine, 100 * res.gci_coarse,
                      res.asymptotic_ratio])
    ctx.table("T-GRID-2", "Observed order, Richardson extrapolate and GCI of every quantity",
              cols2, rows2)

    # ---- checks
    e_res = g.gci["e"]
    gci_e = e_res.gci_fine if e_res is not None else math.nan
    ctx.metric("observed_order_e", e_res.p if e_res is not None else math.nan)
    ctx.metric("gci_fine_e", gci_e)
    failed = [f"level {i + 1}: {r.get('status')} {r.get('message', '')}"
              for i, r in enumerate(g.results) if r.get("message") != "rebound"]
    ctx.check_true("all_levels_rebound", not failed,
                   "every level finished with a rebound" + (f" ({'; '.join(failed)})"
                                                            if failed else ""))
    if p["gci_limit"] is not None:
        ctx.check("gci_fine_e", gci_e, "<=", p["gci_limit"])
    else:
        ctx.check_true("gci_fine_e_finite", math.isfinite(gci_e),
                       f"gci_fine_e = {gci_e:.4g} is finite (quick tier: coarse grids; the "
                       "5 % target is a full-tier criterion)")
        ctx.note("Quick tier: the grids are coarser than the seed's (its finest level is the "
                 "seed's resolution, in a shorter fall), so only a finite GCI is required; "
                 "the acceptance gci_fine_e <= 5 % applies to the full tier, whose levels "
                 "are 10/20/40 cells across eta R on the seed's scene.")
    conv = {q: (r.convergence if r is not None else "n/a") for q, r in g.gci.items()}
    spread = {q: float(np.ptp(v)) / abs(v[-1]) if v[-1] else math.nan
              for q, v in g.values.items() if q in g.gci}
    for q, v in spread.items():
        ctx.metric(f"level_spread_{q}", v)
    not_asym = [LABELS[q] for q, c in conv.items() if c not in ("monotonic", "oscillatory")]
    if not_asym:
        ctx.note("Not in the asymptotic range (the differences between levels do not shrink "
                 "by r^p): " + ", ".join(not_asym) + ". For those the order, extrapolate and "
                 "GCI are not a valid error band (Celik et al.); the spread of the three levels "
                 "relative to the finest is the honest measure: " + ", ".join(
                     f"{LABELS[q]} {100 * spread[q]:.3g} %" for q in g.gci
                     if LABELS[q] in not_asym) + ".")
    ctx.note("Convergence per quantity: " + ", ".join(
        f"{LABELS[q]}: {c}, p = {g.gci[q].p:.3g}, GCI_fine = {100 * g.gci[q].gci_fine:.3g} %"
        if g.gci[q] is not None else f"{LABELS[q]}: {c}" for q, c in conv.items())
        + ". The GCI of the middle level (GCI_coarse) is the band of "
        + ("the seed's resolution" if p["study"] == "full" else "the quick scene's resolution")
        + (f": {100 * e_res.gci_coarse:.3g} % for e." if e_res is not None and e_res.converged
           else ": not meaningful for e here (not converging)."))
    ctx.note("Cost per level (wall / CPU s, steps, cells): " + "; ".join(
        f"level {i + 1} {g.levels[i]}: {RS.as_float(inf.get('wall_time_s')):.0f} / "
        f"{RS.as_float(inf.get('cpu_time_s')):.0f} s, {r.get('steps')} steps, "
        f"{shapes[i][0] * shapes[i][1]} cells ({inf.get('origin')})"
        for i, (r, inf) in enumerate(zip(g.results, g.info, strict=True))))
    _figure(ctx, g)


def _figure(ctx, g):
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    qs = ["V_t", "V_c", "e", "t_c"]
    fig, axs = plt.subplots(2, 2, figsize=(9, 6.5))
    n = [s.grid.gap_cells for s in g.scenes]
    for ax, q in zip(axs.flat, qs, strict=True):
        v = g.values[q]
        ax.plot(n, v, "o-", label="DNS")
        res = g.gci[q]
        if res is not None and res.converged:
            ext = res.phi_ext21
            ax.axhline(ext, color="k", ls="--", lw=0.8, label=f"Richardson ({res.p:.2f})")
            band = res.gci_fine_abs
            ax.fill_between([min(n) * 0.9, max(n) * 1.1], v[-1] - band, v[-1] + band,
                            color="tab:blue", alpha=0.15,
                            label=f"GCI_fine {100 * res.gci_fine:.2g} %")
        ax.set(xscale="log", xlabel="cells across eta R", ylabel=LABELS[q])
        ax.set_xticks(n, [str(k) for k in n])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.legend(fontsize=7)
    fig.suptitle("grid convergence of one rebound (eta = 0.01, alpha = 1)")
    fig.tight_layout()
    ctx.figure("grid_refinement_rebound", fig)
