"""Case ``coarse-rebound``: rebounds on coarse grids with the sub-grid film correction,
against the resolved DNS, and the contact's convergence in the time step (issue 17, item 3).

Problem. The rebounds of ``rebound-st-sweep`` at ``eta = 0.01``, rigid (``alpha = 1``) and
soft (``alpha = 4``), at a few of its points (St through the viscosity, ``St/St_c`` from
1.25 to 26.5; the quick tier has one soft point, 6 St_c), on the tier's scene (quick:
``scenes/seed-rebound-quick.toml``, 30 R; full: ``scenes/seed-rebound.toml``, the seed's
90 R), each run twice:

* resolved: at the seed's resolution (30 cells per diameter, the band of 20 cells across
  ``eta R`` at the wall, 100 x cells per radius at the gap: the full tier's scene has it;
  the quick tier sets it on the quick scene, whose own 15 cells per diameter and 10 cells
  across ``eta R`` are coarser than the corrected grids and hold up to 27 % too little of
  the film's force, ``density-ratio``'s calibration);
* corrected: ``[grid] wall_band = false`` (near-wall cells of the body band's size, ``Delta
  = 2R/cpd``, at ``cpd`` = 15, 21 and 30 cells per diameter), x cells ``R/50`` over the
  neck ``|x| < 0.3 R`` (``[lubrication] neck_cells_per_radius = 50``; no band finer than the
  body's in y), and ``[lubrication]`` (Jeffrey & Onishi's force below 4 cells of gap, less
  the share the grid resolves, with the film's unresolved inertia; the first cell row at the
  wall unforced; in contact the film's damping at the actual gap, ``contact_damping =
  "gap"``; ``core/film.py``; ``verification.rebound_study.corrected_scene``). The neck
  band: in a contact the fluid squeezed sideways out of the neck (half-width ``sqrt(2 eta)
  R``, one body cell at 15 cells per diameter) must reverse with the body in ~11 us; on the
  body's cells that lateral flow dissipates, and the
  correction, which models the film's normal viscous force only, cannot carry it (T-CRB-4:
  the contact part against the neck's x cells). With that dissipation gone, the film's
  damping saturated at ``c(eta R)`` left the soft contact (``alpha = 4``), whose gap closes
  well below ``eta R``, 0.017-0.020 too fast on every grid (report v0.13.0): the resolved
  DNS's film acts at the actual gap, and so does the correction here.

Both are the same physical problem (same fluid, body, release and contact), so ``e``,
``V_c/V_t`` and ``-V_r/V_c`` are compared point by point, at the same viscosity.

The contact in the time step: at one point (``alpha = 1``, ``2.5 St_c``, quick scene) the
corrected rebound on 15 cells per diameter at ``[contact] steps_per_contact`` 40, 80 and
160, with the first wall row unforced (``unforced_wall_rows = 1``, the default) and forced
(``0``), and the resolved one. The contact lasts ~13 us, far below the film's viscous time
at the body's scale, so the contact part ``-V_r/V_c`` must converge as the contact's step
shrinks (the resolved DNS's does). Forced, a wall row the gap does not fit in is a piston:
the projection holds its fluid in and the suction grows as the step shrinks.

Reference. The resolved DNS of the same scene (the seed's resolution in the full tier;
``grid-refinement-rebound`` gives its grid uncertainty).

Checks (issue 17's criteria).

* ``max_abs_de_cpd<N>``: ``max |e_corr - e_resolved|`` over the points where both
  rebound (both below ``St_c``: both 0, counted), ``<= 0.02``, per corrected grid.
* ``speedup_at_accuracy``: the largest CPU-time ratio resolved/corrected among the grids
  that meet 0.02, ``>= 5``; NaN (a failure) when none meets it. The clock: one point
  (``timing_point``, 2.5 St_c, rigid) run resolved and corrected on every grid in one
  single-process worker, back to back after a warm-up, not from the cache (T-CRB-3): a
  cached run's CPU time is that of the hour it ran, and ratios are only compared when
  measured together. Reported beside it: the ratio of the points' mean CPU times and of
  the work (cells x steps), which no clock moves.
* ``contact_dt_change``: with the row unforced, ``|(-V_r/V_c)(160) - (-V_r/V_c)(40)|
  <= 0.02`` (the forced row's and the resolved run's are reported).

Where ``e`` misses, the tables split it into the approach ``V_c/V_t`` and the contact
``-V_r/V_c``, so the report says which part misses.

Diagnostic (reported, no criterion; ``neck_study``). T-CRB-4: at one point (``alpha = 1``,
26.5 St_c, where the contact part dominates ``e``) the corrected 15 cells/D rebound without
and with the neck band, and in the full tier the uncorrected DNS with the resolved wall
band, 15 cells/D body cells and x cells ``R/7.5`` (none finer than the body's), ``R/25``,
``R/50`` and ``R/100`` over the neck: the contact part follows the neck's x cells alone
(the band's ``R/50`` is where it has converged to the resolved value within ~0.002). Its
corrected runs keep the saturated contact damping, so that only the grid differs. The
time-step check runs the corrected grid without the band (its forced-row variant has no
``r(s)`` table with the band).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from theory import seed as M
from verification import rebound_study as RS
from verification.case import register

ETA = 0.01
_COMMON = {"eta": ETA, "points": {1.0: [0.75, 1.25, 2.5, 6.0, 26.5], 4.0: [2.5, 6.0, 26.5]},
           "cells_per_diameter": [15.0, 21.0, 30.0], "tolerance": 0.02, "speedup": 5.0,
           # x cells per radius over the neck of the corrected grids ([lubrication]
           # neck_cells_per_radius): the lateral neck flow of a contact, which the
           # correction does not model, dissipates on the body's cells (core/film.py)
           "neck_cells_per_radius": 50.0,
           # the film's damping in contact at the actual gap ([lubrication] contact_damping):
           # saturated at c(eta R), the soft contact kept 0.017-0.020 too much of its speed on
           # every grid once the neck band stopped the grid over-dissipating (report v0.13.0)
           "contact_damping": "gap",
           "dt_check": {"alpha": 1.0, "ratio": 2.5, "cells_per_diameter": 15.0,
                        "steps_per_contact": [40, 80, 160], "unforced_wall_rows": [1, 0]},
           "dt_tolerance": 0.02,
           # T-CRB-4: the contact part against the x cells over the neck at one point, the
           # corrected 15 cells/D without and with the band (and in the full tier, the
           # uncorrected DNS with the resolved wall band and 15 cells/D body cells, at these
           # x cells per radius over the neck: what the band's resolution is chosen from)
           "neck_study": {"alpha": 1.0, "ratio": 26.5, "cells_per_diameter": 15.0,
                          "corrected_neck": [0.0, 50.0], "uncorrected_x_cells_per_radius": []},
           # the speedup's clock: one point timed resolved and corrected in the same worker,
           # one run after the other (a cached run's CPU time is that of the hour it ran)
           "timing_point": {"alpha": 1.0, "ratio": 2.5}}
# the resolved reference: the seed's resolution ("seed": scenes/seed-rebound.toml's grid) on
# the tier's scene; the full tier's scene has it already
# (quick: one soft point, and the time-step check's resolved runs on the quick scene's own
# grid, to keep the tier's cost: the seed's resolution costs ~20 s a rebound there)
PARAMS = {"quick": {**_COMMON, "base": "quick", "resolved_grid": "seed",
                    "points": {1.0: [0.75, 1.25, 2.5, 6.0, 26.5], 4.0: [6.0]},
                    "dt_check": {**_COMMON["dt_check"], "resolved_grid": {}}},
          "full": {**_COMMON, "base": "full", "resolved_grid": {},
                   "neck_study": {**_COMMON["neck_study"],
                                  "uncorrected_x_cells_per_radius": [7.5, 25.0, 50.0, 100.0]}}}


def resolved_overrides(spec: Any) -> dict[str, Any]:
    """The grid overrides of the resolved reference: ``"seed"``, the seed scene's three
    resolution keys (cells per diameter, cells across ``eta R``, x cells per radius at the
    gap); or a dict of overrides."""
    if spec != "seed":
        return dict(spec)
    g = RS.base_scene("full").grid
    return {"grid.cells_per_diameter": float(g.cells_per_diameter),
            "grid.gap_cells": int(g.gap_cells),
            "grid.x_gap_cells_per_radius": float(g.x_gap_cells_per_radius)}


def _corrected(p, scene, cpd: float):
    """``scene`` corrected on ``cpd`` cells per diameter with the case's neck band and
    contact damping (the compared runs and their clock)."""
    return RS.corrected_scene(scene, cpd,
                              neck_cells_per_radius=float(p["neck_cells_per_radius"]),
                              contact_damping=str(p["contact_damping"]))


def e_or_zero(r: RS.Run) -> float:
    """``e`` of a physical point: its measured value, 0 when it did not rebound (settled
    before or in contact)."""
    return float(r.e) if r.rebounded and math.isfinite(r.e) else 0.0


@register(
    "coarse-rebound",
    title="Rebounds on coarse grids with the sub-grid film correction against the resolved "
          "DNS, and the contact's convergence in the time step",
    reference="the resolved DNS of the same scene (rebound-st-sweep's grid: the seed's 20 "
              "cells across eta R in the full tier); Jeffrey & Onishi (1981) for the "
              "correction (core/film.py)",
    params=PARAMS,
    headline="best_grid_max_abs_de",
    tolerances={**RS.COST_TOLERANCES},
    timings=("cpu_mean_resolved",
             *(f"{k}_cpd{c}" for k in ("cpu_ratio", "cpu_mean", "paired_cpu_ratio")
               for c in (15, 21, 30))),
)
def run(ctx):
    p = ctx.params
    base = RS.base_scene(p["base"])
    st_c = float(M.critical_stokes(p["eta"]))
    pts = [(float(a), float(k)) for a, ks in sorted(p["points"].items()) for k in ks]
    q = p["neck_study"]
    if (float(q["alpha"]), float(q["ratio"])) not in pts:  # refused before any run
        raise ValueError(f"neck_study: the point (alpha {q['alpha']}, {q['ratio']} St_c) is not "
                         f"among the case's points {pts}")
    over = resolved_overrides(p["resolved_grid"])
    resolved = [RS.st_scene(base, k * st_c, p["eta"], a, **over) for a, k in pts]
    grids = [float(c) for c in p["cells_per_diameter"]]
    # the corrected runs from the tier's scene itself (its band settings do not apply to them)
    plain = [RS.st_scene(base, k * st_c, p["eta"], a) for a, k in pts]
    coarse = {c: [_corrected(p, s, c) for s in plain] for c in grids}
    runs = RS.runs_of(resolved + [s for c in grids for s in coarse[c]], ctx, "coarse-rebound")
    n = len(pts)
    res_runs = runs[:n]
    by_grid = {c: runs[n * (i + 1):n * (i + 2)] for i, c in enumerate(grids)}
    bad = [r for r in runs if not r.ok]
    if bad:
        raise RuntimeError("coarse-rebound: runs without a physical result: " + "; ".join(
            f"alpha {r.alpha:g}, target St {r.target_st:g}: {r.status_text}" for r in bad))
    paired = _paired_cpu(ctx, p, base, st_c, grids)
    _comparison(ctx, p, pts, res_runs, by_grid, st_c, paired)
    _dt_check(ctx, p, base, st_c)
    _neck_study(ctx, p, base, st_c, pts, res_runs)
    _figure(ctx, pts, res_runs, by_grid)


def _neck_study(ctx, p, base, st_c, pts, res_runs) -> None:
    """T-CRB-4: the contact part ``-V_r/V_c`` at one point against the x cells over the
    neck: the corrected grid without and with the neck band, and (``uncorrected_x_cells_per_
    radius``) the uncorrected DNS on the resolved wall band with the corrected grid's body
    cells, which tells the neck's x cells from everything else."""
    q = p["neck_study"]
    a, k, cpd = float(q["alpha"]), float(q["ratio"]), float(q["cells_per_diameter"])
    point = RS.st_scene(base, k * st_c, p["eta"], a)
    scenes, labels = [], []
    for n in q["corrected_neck"]:
        scenes.append(RS.corrected_scene(point, cpd, neck_cells_per_radius=float(n)))
        labels.append(("corrected", float(n)))
    for n in q["uncorrected_x_cells_per_radius"]:
        scenes.append(RS.st_scene(base, k * st_c, p["eta"], a,
                                  **{**resolved_overrides(p["resolved_grid"]),
                                     "grid.cells_per_diameter": cpd,
                                     "grid.x_gap_cells_per_radius": float(n)}))
        labels.append(("uncorrected", float(n)))
    runs = RS.runs_of(scenes, ctx, "coarse-rebound, neck study")
    ref = res_runs[pts.index((a, k))]
    part = {lab: (r.minus_Vr_over_Vc if r.rebounded else math.nan)
            for lab, r in zip(labels, runs, strict=True)}
    r_ref = ref.minus_Vr_over_Vc if ref.rebounded else math.nan
    rows = []
    for (kind, n), r in zip(labels, runs, strict=True):
        h_over_r = 2.0 / cpd if (kind == "corrected" and n == 0.0) else min(1.0 / n, 2.0 / cpd)
        what = (f"corrected, {cpd:g} cells/D" + (", neck band" if n else "")
                if kind == "corrected" else
                f"uncorrected, {cpd:g} cells/D body, resolved wall band")
        rows.append([what, h_over_r, part[(kind, n)], part[(kind, n)] - r_ref, e_or_zero(r),
                     r.cpu_time_s])
        tag = f"{kind}_x{n:g}" if kind == "uncorrected" else f"corrected_neck{n:g}"
        ctx.metric(f"neck_contact_part_{tag}", part[(kind, n)])
    rows.append(["resolved (the reference)", math.nan, r_ref, 0.0, e_or_zero(ref),
                 ref.cpu_time_s])
    ctx.metric("neck_contact_part_resolved", r_ref)
    ctx.table("T-CRB-4", f"The contact part -V_r/V_c against the x cells over the neck "
              f"(|x| < 0.3 R), alpha = {a:g}, {k:g} St_c: the corrected grid without and with "
              "the neck band ([lubrication] neck_cells_per_radius), and the uncorrected DNS "
              "with the resolved wall band and the corrected grid's body cells; 'd' = this - "
              "resolved", ["run", "x cells over the neck / R", "-V_r/V_c", "d -V_r/V_c", "e",
                           "CPU time (s)"], rows)
    unc = [(n, part[("uncorrected", n)]) for n in q["uncorrected_x_cells_per_radius"]]
    c0, c1 = part.get(("corrected", 0.0)), part.get(("corrected", 50.0))
    text = []
    if c0 is not None and c1 is not None:
        text.append(f"corrected {cpd:g} cells/D: {c0:.4f} without the neck band, {c1:.4f} "
                    f"with it, against {r_ref:.4f} resolved")
    if len(unc) > 1:
        rising = all(b[1] >= a_[1] for a_, b in zip(unc, unc[1:], strict=False))
        text.append("uncorrected with the resolved wall band, x cells R/" + ", R/".join(
            f"{n:g}" for n, _ in unc) + " over the neck: " + ", ".join(
            f"{v:.4f}" for _, v in unc) + (" (rising toward the resolved value as the "
                                           "neck's x cells shrink)" if rising else
                                           " (not monotone in the neck's x cells)"))
    if text:
        ctx.note("Contact part -V_r/V_c at the neck study's point (T-CRB-4): "
                 + "; ".join(text) + ".")


def _paired_cpu(ctx, p, base, st_c, grids) -> dict[float, float]:
    """CPU time of one rebound, resolved over corrected per grid, measured now: the point
    ``timing_point`` run in one single-process worker, a short warm-up first (it loads the
    compiled kernels), then the resolved run and the corrected ones back to back, none from
    the cache (and none written to it)."""
    from verification.sweep import run_sweep

    q = p["timing_point"]
    a, k = float(q["alpha"]), float(q["ratio"])
    plain = RS.st_scene(base, k * st_c, p["eta"], a)
    warm = _corrected(p, plain, grids[0]).with_overrides(**{"run.max_steps": 20})
    scenes = [warm, RS.st_scene(base, k * st_c, p["eta"], a,
                                **resolved_overrides(p["resolved_grid"]))]
    scenes += [_corrected(p, plain, c) for c in grids]
    res = run_sweep(scenes, workers=1, fresh=True, cache_dir=None,
                    progress=bool(getattr(ctx, "progress", False)),
                    desc="coarse-rebound, paired timing")
    cpu = [float(i.get("cpu_time_s", math.nan)) for i in res.info][1:]
    ratios = {c: cpu[0] / cpu[1 + i] for i, c in enumerate(grids)}
    rows = [["resolved", cpu[0], 1.0]] + [[f"corrected, {c:g} cells/D", cpu[1 + i],
                                             ratios[c]] for i, c in enumerate(grids)]
    ctx.table("T-CRB-3", f"The speedup's clock: one rebound (alpha = {a:g}, {k:g} St_c) run "
              "resolved and corrected in the same single-process worker, back to back after "
              "a warm-up, not from the cache: CPU time and resolved over corrected",
              ["run", "CPU time (s)", "resolved / this"], rows)
    for c, r in ratios.items():
        ctx.timing(f"paired_cpu_ratio_cpd{c:g}", r)
    return ratios


def _comparison(ctx, p, pts, res_runs, by_grid, st_c, paired) -> None:
    tol, rows, worst = float(p["tolerance"]), [], {}
    cpu_res = float(np.mean([r.cpu_time_s for r in res_runs]))
    ctx.timing("cpu_mean_resolved", cpu_res)
    # the machine-independent cost beside the CPU: cells x steps (a cached run's CPU time
    # is that of the hour it ran)
    work_res = float(np.mean([r.cells * r.steps for r in res_runs]))
    speed, work = {}, {}
    for c, cr in by_grid.items():
        de = []
        for (a, k), r, q in zip(pts, res_runs, cr, strict=True):
            d = e_or_zero(q) - e_or_zero(r)
            de.append(d)
            both = r.rebounded and q.rebounded
            rows.append([f"{c:g}", a, k, r.St, q.St, e_or_zero(r), e_or_zero(q), d,
                         r.Vc_over_Vt if both else math.nan,
                         q.Vc_over_Vt - r.Vc_over_Vt if both else math.nan,
                         r.minus_Vr_over_Vc if both else math.nan,
                         q.minus_Vr_over_Vc - r.minus_Vr_over_Vc if both else math.nan,
                         r.cpu_time_s, q.cpu_time_s])
        i = int(np.argmax(np.abs(de)))
        worst[c] = (abs(de[i]), pts[i], de[i])
        tag = f"cpd{c:g}"
        cpu = float(np.mean([q.cpu_time_s for q in cr]))
        speed[c] = cpu_res / cpu
        work[c] = work_res / float(np.mean([q.cells * q.steps for q in cr]))
        ctx.timing(f"cpu_mean_{tag}", cpu)
        ctx.timing(f"cpu_ratio_{tag}", speed[c])
        ctx.metric(f"work_ratio_{tag}", work[c])
        ctx.metric(f"mean_de_{tag}", float(np.mean(de)))
        ctx.check(f"max_abs_de_{tag}", worst[c][0], "<=", tol)
    # the headline: the largest |de| of the most accurate grid (each grid's is its criterion)
    ctx.metric("best_grid_max_abs_de", min(w[0] for w in worst.values()))
    ctx.table("T-CRB-1", "Corrected rebounds on coarse grids ([grid] wall_band = false, "
              f"[lubrication] neck_cells_per_radius = {p['neck_cells_per_radius']:g}, "
              f"contact_damping = \"{p['contact_damping']}\", the other keys at their "
              "defaults) against the resolved DNS of the same scene, point by "
              "point at the same viscosity (eta = 0.01): e (0 without rebound), and its "
              "approach V_c/V_t and contact -V_r/V_c parts; 'd' = corrected - resolved; "
              "CPU time per rebound",
              ["cells/D", "alpha", "St/St_c (target)", "St resolved", "St corrected",
               "e resolved", "e corrected", "d e", "V_c/V_t resolved", "d V_c/V_t",
               "-V_r/V_c resolved", "d -V_r/V_c", "CPU resolved (s)", "CPU corrected (s)"],
              rows)
    good = [c for c in by_grid if worst[c][0] <= tol]
    best = max((paired[c] for c in good), default=math.nan)
    ctx.check("speedup_at_accuracy", best, ">=", float(p["speedup"]))
    for c, (w, (a, k), d) in worst.items():
        ctx.note(f"{c:g} cells per diameter: largest |e_corr - e_resolved| = {w:.4f} "
                 f"(alpha {a:g}, {k:g} St_c: {d:+.4f}); CPU {paired[c]:.2f} times less than "
                 f"the resolved DNS (T-CRB-3, timed together; {speed[c]:.2f} from the mean "
                 f"of the points' own CPU times; work, cells x steps: {work[c]:.2f} times "
                 "less)")
    if not good:
        ctx.note(f"No corrected grid meets {tol:g}, so speedup_at_accuracy has no value "
                 "(T-CRB-1 splits each miss into the approach and the contact)")
    elif best < float(p["speedup"]):
        ctx.note(f"Only the grids of {', '.join(f'{c:g}' for c in good)} cells per diameter "
                 f"meet {tol:g}, at {best:.2f} times less CPU than the resolved DNS (T-CRB-3)")


def _dt_check(ctx, p, base, st_c) -> None:
    q = p["dt_check"]
    point = RS.st_scene(base, float(q["ratio"]) * st_c, p["eta"], float(q["alpha"]))
    resolved = RS.st_scene(base, float(q["ratio"]) * st_c, p["eta"], float(q["alpha"]),
                           **resolved_overrides(q.get("resolved_grid", p["resolved_grid"])))
    spc = [int(n) for n in q["steps_per_contact"]]
    scenes, labels = [], []
    for rows in q["unforced_wall_rows"]:
        for n in spc:
            scenes.append(RS.corrected_scene(point, q["cells_per_diameter"], rows)
                          .with_overrides(**{"contact.steps_per_contact": n}))
            labels.append((f"rows{int(rows)}", f"corrected, {int(rows)} unforced row(s)", n))
    for n in spc:
        scenes.append(resolved.with_overrides(**{"contact.steps_per_contact": n}))
        labels.append(("resolved", "resolved", n))
    runs = RS.runs_of(scenes, ctx, "coarse-rebound, contact time step")
    parts: dict[str, list[float]] = {}
    text: dict[str, str] = {}
    rows = []
    for (key, what, n), r in zip(labels, runs, strict=True):
        ct = r.minus_Vr_over_Vc if r.rebounded else math.nan
        parts.setdefault(key, []).append(ct)
        text[key] = what
        rows.append([what, n, ct, r.Vc_over_Vt, e_or_zero(r), r.steps, r.cpu_time_s])
    ctx.table("T-CRB-2", f"The contact part -V_r/V_c against the contact's time step "
              f"(steps per contact), alpha = {q['alpha']:g}, {q['ratio']:g} St_c, quick "
              f"scene; corrected on {q['cells_per_diameter']:g} cells per diameter with the "
              "first wall row unforced (1) or forced (0), and resolved",
              ["run", "steps per contact", "-V_r/V_c", "V_c/V_t", "e", "steps",
               "CPU time (s)"], rows)
    change = {k: abs(v[-1] - v[0]) for k, v in parts.items()}
    for k, v in change.items():
        ctx.metric(f"contact_dt_change_{k}", v)
    ctx.check("contact_dt_change", change["rows1"], "<=", float(p["dt_tolerance"]))
    ctx.note("Contact part -V_r/V_c at " + " / ".join(str(n) for n in spc)
             + " steps per contact: " + "; ".join(
                 f"{text[k]}: " + " -> ".join(f"{x:.3f}" for x in v)
                 for k, v in parts.items()))
    _dt_figure(ctx, spc, {text[k]: v for k, v in parts.items()})


def _figure(ctx, pts, res_runs, by_grid) -> None:
    import matplotlib.pyplot as plt

    alphas = sorted({a for a, _ in pts})
    fig, axes = plt.subplots(1, len(alphas), figsize=(5.0 * len(alphas), 4.0), squeeze=False)
    for ax, a in zip(axes[0], alphas, strict=True):
        idx = [i for i, (b, _) in enumerate(pts) if b == a]
        ax.plot([res_runs[i].St for i in idx], [e_or_zero(res_runs[i]) for i in idx], "k-o",
                label="resolved")
        for c, m in zip(by_grid, ("s", "^", "v"), strict=False):
            cr = by_grid[c]
            ax.plot([cr[i].St for i in idx], [e_or_zero(cr[i]) for i in idx], "--",
                    marker=m, label=f"corrected, {c:g} cells/D")
        ax.set_xscale("log")
        ax.set_xlabel("St")
        ax.set_ylabel("e")
        ax.set_title(f"alpha = {a:g}, eta = {ETA:g}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ctx.figure("coarse_rebound_e", fig)


def _dt_figure(ctx, spc, parts) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for (w, v), m in zip(parts.items(), ("o", "s", "^"), strict=False):
        ax.plot(spc, v, marker=m, label=w)
    ax.set_xscale("log", base=2)
    ax.set_xticks(spc, [str(n) for n in spc])
    ax.set_xlabel("steps per contact")
    ax.set_ylabel("-V_r/V_c")
    ax.set_title("Contact part against the contact's time step")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ctx.figure("coarse_rebound_contact_dt", fig)
