"""Case ``speed-vs-error``: what accuracy costs. Work-precision tables and figures (error
against wall time, log-log, one curve per method or fidelity) for three studies, and the
cost growth of one rebound.

1. Taylor-Green (T-SVE-1, figure ``speed_vs_error_tgv``). The decaying vortex of
   ``taylor-green-space`` (``k = 1``, ``nu = 0.1``, Navier-Stokes, ``T = 0.2``, periodic box,
   uniform ``n x n`` grids, initial state from the stream function). Error: max norm of the
   velocity against the exact solution at ``T`` (``verification/taylor_green.py``). Two
   time-step choices: a fixed ``dt`` (the spatial study's: 0.005 quick, 0.002 full) and a
   CFL-tied ``dt = T / ceil(T / (C h / |u|max))``, ``C = 0.5``, ``|u|max = 1``. Cost: the
   whole answer (solver set-up and all steps), median of repetitions.
   Expected slopes: cost grows as ``n^2`` per step (FFT/tridiagonal solver, nearly linear in
   the cells) times the number of steps (fixed: constant; CFL: ``~n``), the error as
   ``n^-2`` while the spatial error dominates, so ``error ~ time^-1`` with a fixed ``dt`` and
   ``time^(-2/3)`` with the CFL ``dt``; the CFL step should nevertheless be cheaper at every
   grid, the temporal error of the fixed small ``dt`` being far below the spatial error.

2. Stokes cylinder-wall force (T-SVE-2, figure ``speed_vs_error_jo``). The steady Stokes
   problem of ``stokes-cylinder-wall`` (half domain ``[0, L/2] x [0, L]``, ``L = 40 R``,
   disc at height ``d`` moving toward the wall at ``V = -1``, frozen geometry, GMRES on the
   step map; ``verification/ibm_setups.steady_wall_force``) on a ladder of grids refined
   together by about ``sqrt 2``: (cells per diameter, cells across the gap) = (10, 5),
   (14, 7), (20, 10), (28, 14), (40, 20). Error: ``|F/(mu V) - F_JO| / F_JO`` with the exact
   ``F_JO = 4 pi / (alpha - tanh alpha)``, ``cosh alpha = d/R`` (Jeffrey & Onishi, Q. J.
   Mech. Appl. Math. 34, 1981). Two gaps, ``d/R = 1.5`` (the criterion's curve) and
   ``d/R = 1.1``. Cost: the whole call (grid, IBM set-up, steady solve), the median of up
   to three runs within a small budget (single runs for the costlier grids).

3. Restitution coefficient across fidelities (T-SVE-3, figure ``speed_vs_error_e``). One
   rebound: the seed's scene with ``eta = 0.01``, ``alpha = 1``, target ``St = 40``. The
   viscosity is computed once from the tier's preset and the target St
   (``theory/drag.py``) and then held fixed (``fluid.viscosity``) on every grid, so only the
   grid changes. Fidelities:

   * closed forms (``theory/seed.py``): ``e_RB = 1 - St_c/St``; ``e_Iz``; ``e_general`` with
     the contact time measured by the finest DNS;
   * the lubrication/spring ODE (``theory/ode.py``): leading-order lubrication (eq. Flub)
     and Jeffrey-Onishi lubrication, both with the lubrication frozen at ``eta R`` during
     contact (the seed's damped oscillator), and Jeffrey-Onishi followed along the contact;
   * DNS (``core.simulation.run_scene`` through the cached sweep ``verification/sweep.py``)
     on a ladder refined by about ``sqrt 2`` in cells per diameter, cells across ``eta R``
     and x cells per radius in the neck (kept at 5 x gap cells, the presets' ratio): quick
     tier on ``seed-rebound-quick.toml`` (release from 30 R: a shorter fall than the seed's
     90 R) with (10, 5, 25), (14, 7, 35), (20, 10, 50), (28, 14, 70); full tier on
     ``seed-rebound.toml`` with (10, 7, 35), (15, 10, 50), (21, 14, 70), (30, 20, 100),
     the last one the seed's resolution. ``steps_per_contact`` stays at the seed's 40.

   The DNS ladder runs twice: with the exact viscous solve (the default) and with ``[run]
   viscous_solve = "factorized"`` (approximate factorization, Kim & Moin 1985; two products
   a step instead of six), each level's e and cost in T-SVE-3 and the figure. Criterion
   ``factorized_e_within_reference_uncertainty``: the finest factorized rebound's ``|e -
   e_exact|`` at most the exact ladder's reference uncertainty (its GCI band, or its last
   change under refinement): the splitting error must hide inside what the grid study
   cannot resolve anyway.

   A third ladder, the corrected film (issue 17, item 5): the same rebound on grids
   without the wall band and with the sub-grid film correction
   (``verification.rebound_study.corrected_scene``), quick 10, 14, 20, 28 and full 10, 15,
   21, 30 cells per diameter, with the correction's defaults and again with the settings
   ``coarse-rebound`` validates (``VALIDATED``: the neck band, ``[lubrication]
   neck_cells_per_radius = 50``, and the film's damping at the actual gap in contact,
   ``contact_damping = "gap"``). T-SVE-5 and figure ``speed_vs_error_film``: CPU per
   rebound against ``|e - e_ref|`` with ``e_ref`` the finest resolved run, both films, the
   frontier (the points no other point beats in both), and per corrected level the
   resolved ladder's CPU at its error (log-log interpolation) over its own. Reported, no
   criterion: ``coarse-rebound`` holds the corrected film's criteria.

   The reduced models are evaluated twice: at the scene's nominal St (the drag estimate of
   ``V_t``, the way they are used without any DNS) and at the St measured by the finest
   DNS (then only the rebound model differs, not the terminal velocity).

   Reference. The Richardson extrapolate of the three finest DNS levels (Celik et al. 2008,
   ``verification/convergence.gci``, grid size ``h = eta R / gap_cells``) if they converge
   monotonically with an apparent order in [0.5, 4]; otherwise the finest DNS, and the case
   says so. Two errors are distinguished in the table and the figure:

   * discretization error of the DNS: ``e_DNS(grid) - e_ref`` along the ladder (with the
     finest DNS as reference these are differences to the finest grid: lower bounds of the
     true discretization error when the ladder is not in its asymptotic range);
   * model error of the reduced models: ``e_model - e_ref``, which no refinement removes
     (lubrication form, start at ``V_t`` from ``zeta = R``, frozen or followed lubrication
     during contact, no flow history), reported also against the finest DNS.

4. Cost growth of one rebound (T-SVE-4): the least-squares exponent of the CPU time of the
   DNS ladder's rebounds against the cells across ``eta R`` (and against the cell count),
   with the local exponents between levels. The growth of the time per step with the cell
   count is the benchmarks' (``nox -s bench -- --growth``).

Timing. Cheap items (closed forms, ODE, Taylor-Green, steady Stokes) are timed in this
process on one numba thread as the median of repetitions (closed forms: 2e4+ calls, ODE:
up to 50 solves); each DNS is a single run in a one-worker process pool, timed by the sweep
(``wall_time_s`` and ``cpu_time_s`` of the task, read back from the cache for runs that were
cached: then the time is the one measured when the run was made). Wall times depend on the
machine and on its load: CPU times are reported alongside, and the load average at the start
and the end of the case is recorded (metrics and a note).

Acceptance. Each study has at least 3 points; along the ladders (each Taylor-Green curve,
the Stokes ladder at ``d/R = 1.5``, the DNS ladder of study 3) the error decreases as the
work increases, the work being a count (cells x steps; cells x GMRES iterations for the
Stokes ladder) so that the verdict does not depend on one run's clock; whether the wall times
followed the work in the run is reported (``*_wall_monotone_in_work``); the three tables and
figures are written. The slopes and the errors are
metrics, not criteria (they measure the machine as much as the method).
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np

from verification.case import register
from verification.work_precision import (
    Curve,
    autonumber,
    decreasing_with_cost,
    loglog_slope,
    pareto_front,
    time_call,
    work_precision_figure,
)

QUICK_LADDER = [(10.0, 5, 25.0), (14.0, 7, 35.0), (20.0, 10, 50.0), (28.0, 14, 70.0)]
FULL_LADDER = [(10.0, 7, 35.0), (15.0, 10, 50.0), (21.0, 14, 70.0), (30.0, 20, 100.0)]
JO_LADDER = [(10, 5), (14, 7), (20, 10), (28, 14), (40, 20)]  # (cells/D, film cells)
# the corrected film with the settings coarse-rebound validates (its criteria pass with them):
# the neck band and the film's damping at the actual gap in contact, a fourth ladder
VALIDATED = {"neck_cells_per_radius": 50.0, "contact_damping": "gap"}

PARAMS = {
    "quick": {
        "numba_threads": 1,
        "tgv": {"levels": [16, 32, 64, 128, 256], "nu": 0.1, "t_end": 0.2, "dt_fixed": 0.005,
                "cfl": 0.5, "repeat": 3, "budget_s": 2.0},
        "jo": {"gaps": [1.5, 1.1], "criterion_gap": 1.5, "ladder": JO_LADDER, "box": 40.0,
               "repeat": 3, "budget_s": 2.0},
        "e": {"scene": "seed-rebound-quick.toml", "target_stokes": 40.0, "eta": 0.01,
              "alpha": 1.0, "ladder": QUICK_LADDER, "workers": 1, "fresh": False,
              "ode_repeat": 50, "ode_budget_s": 1.5, "closed_repeat": 15,
              "factorized": True, "corrected_ladder": [10.0, 14.0, 20.0, 28.0],
              "validated_correction": VALIDATED},
    },
    "full": {
        "numba_threads": 1,
        "tgv": {"levels": [16, 32, 64, 128, 256, 512], "nu": 0.1, "t_end": 0.2,
                "dt_fixed": 0.002, "cfl": 0.5, "repeat": 5, "budget_s": 10.0},
        "jo": {"gaps": [1.5, 1.1], "criterion_gap": 1.5, "ladder": JO_LADDER, "box": 40.0,
               "repeat": 3, "budget_s": 20.0},
        "e": {"scene": "seed-rebound.toml", "target_stokes": 40.0, "eta": 0.01,
              "alpha": 1.0, "ladder": FULL_LADDER, "workers": 1, "fresh": False,
              "ode_repeat": 50, "ode_budget_s": 3.0, "closed_repeat": 25,
              "factorized": True, "corrected_ladder": [10.0, 15.0, 21.0, 30.0],
              "validated_correction": VALIDATED},
    },
}

# timings measure the machine: the report's diff lists them only when they move a lot
_TIME_TOL = {"rel": 3.0, "abs": 1e-3}
_TOLERANCES: dict[str, Any] = {
    "tgv_order_per_time": (0.5, 0.05), "tgv_order_per_time_cfl": (0.5, 0.05),
    "jo_order_per_time": (0.5, 0.05),
    "tgv_order_per_cpu_time": (0.5, 0.05), "jo_order_per_cpu_time": (0.5, 0.05),
    "jo_best_wall_s_d1p5": _TIME_TOL, "jo_best_wall_s_d1p1": _TIME_TOL,
    "rebound_cpu_exponent_gap_cells": (0.5, 0.05), "rebound_cpu_exponent_cells": (0.5, 0.05),
    "rebound_steps_exponent_gap_cells": (0.5, 0.05), "jo_best_wall_s": _TIME_TOL,
    "tgv_finest_wall_s_fixed": _TIME_TOL, "tgv_finest_wall_s_cfl": _TIME_TOL,
    "tgv_speedup_cfl_at_finest": _TIME_TOL, "jo_best_error_per_second": _TIME_TOL,
    "load_average_start": {"rel": 10.0, "abs": 10.0},
    "load_average_end": {"rel": 10.0, "abs": 10.0},
    **{f"{k}_{m}_s": _TIME_TOL for k in ("wall", "cpu")
       for m in ("e_RB", "e_Iz", "e_general", "ode_leading", "ode_jo", "ode_jo_along")},
    **{f"{k}_dns_level{i}_s": _TIME_TOL for k in ("wall", "cpu") for i in range(1, 7)},
}


def _label_gap(d: float) -> str:
    return f"d/R={d:g}"


@register(
    "speed-vs-error",
    title="Work-precision: error against wall time across grids and fidelities",
    reference="Taylor-Green exact decay; Jeffrey & Onishi 1981 force; finest DNS or its "
              "Richardson extrapolate for e",
    params=PARAMS,
    headline="tgv_order_per_time",
    tolerances=_TOLERANCES,
)
def run(ctx):
    load0 = _load()
    ctx.metric("load_average_start", load0)
    t0 = time.perf_counter()
    walls = {}
    s = time.perf_counter()
    _tgv_study(ctx, ctx.params["tgv"])
    walls["Taylor-Green"] = time.perf_counter() - s
    s = time.perf_counter()
    _jo_study(ctx, ctx.params["jo"])
    walls["Stokes cylinder-wall"] = time.perf_counter() - s
    s = time.perf_counter()
    _e_study(ctx, ctx.params["e"])
    walls["restitution"] = time.perf_counter() - s
    load1 = _load()
    ctx.metric("load_average_end", load1)
    have = all(f"tables/{t}.md" in ctx.tables for t in ("T-SVE-1", "T-SVE-2", "T-SVE-3")) \
        and all(f"figures/{f}.png" in ctx.figures
                for f in ("speed_vs_error_tgv", "speed_vs_error_jo", "speed_vs_error_e"))
    have = have and all((ctx.out_dir / p).exists() for p in ctx.tables + ctx.figures)
    ctx.check_true("three_studies_written", have,
                   "the three studies each wrote a table (T-SVE-1..3) and a figure")
    ctx.note(
        f"Machine: {os.cpu_count()} logical CPUs, shared with other jobs; 1-minute load "
        f"average {load0:.2f} at the start of the case and {load1:.2f} at its end "
        f"(studies took {', '.join(f'{k} {v:.0f} s' for k, v in walls.items())}; case "
        f"{time.perf_counter() - t0:.0f} s). Wall times are medians of repetitions for the "
        "in-process items and single runs for the DNS; on this machine they move by tens "
        "of percent between runs, so the slopes are good to about +-0.1 and the CPU times "
        "(also tabulated) are the steadier measure of cost.")


def _load() -> float:
    try:
        return float(os.getloadavg()[0])
    except (OSError, AttributeError):
        return math.nan


# =========================================================================== study 1

def _cfl_dt(h: float, t_end: float, cfl: float, u_max: float = 1.0) -> float:
    n = int(math.ceil(t_end / (cfl * h / u_max) - 1e-9))
    return t_end / n


def _tgv_study(ctx, p):
    from verification.taylor_green import TaylorGreen, periodic_box, run, velocity_error

    tg = TaylorGreen(nu=p["nu"])
    T = p["t_end"]
    choices = {f"fixed dt={p['dt_fixed']:g}": lambda h: p["dt_fixed"],
               f"CFL {p['cfl']:g}": lambda h: _cfl_dt(h, T, p["cfl"])}
    run(tg, periodic_box(p["levels"][0]), p["dt_fixed"], T)  # warm-up: numba, FFT plans
    rows, curves, data, works = [], [], {}, {}
    for name, dt_of in choices.items():
        cost, cpu, err, work = [], [], [], []
        for n in p["levels"]:
            grid = periodic_box(n)
            h = float(grid.x.widths.max())
            dt = dt_of(h)
            t = time_call(lambda g=grid, d=dt: run(tg, g, d, T), repeat=p["repeat"],
                          budget_s=p["budget_s"])
            solver, s = t.result
            e = velocity_error(tg, solver, s)
            cost.append(t.median_s)
            cpu.append(t.cpu_median_s)
            err.append(e)
            work.append(n * n * int(round(T / dt)))  # periodic_box(n) is n x n cells
            rows.append([name, n, h, dt, int(round(T / dt)), e, t.median_s, t.cpu_median_s,
                         t.repeats, t.spread])
        data[name] = (cost, cpu, err)
        works[name] = work
        curves.append(Curve(name, cost, err, labels=[str(n) for n in p["levels"]],
                            marker="o" if name.startswith("fixed") else "s"))
    names = list(choices)
    fit_fixed = loglog_slope(*data[names[0]][::2], last=3)
    fit_cfl = loglog_slope(*data[names[1]][::2], last=3)
    ctx.metric("tgv_order_per_time", fit_fixed.slope)
    ctx.metric("tgv_order_per_time_cfl", fit_cfl.slope)
    ctx.metric("tgv_order_per_cpu_time", loglog_slope(*data[names[0]][1:], last=3).slope)
    ctx.metric("tgv_min_error_fixed", min(data[names[0]][2]))
    ctx.metric("tgv_min_error_cfl", min(data[names[1]][2]))
    ctx.metric("tgv_finest_wall_s_fixed", data[names[0]][0][-1])
    ctx.metric("tgv_finest_wall_s_cfl", data[names[1]][0][-1])
    ctx.metric("tgv_speedup_cfl_at_finest", data[names[0]][0][-1] / data[names[1]][0][-1])
    ctx.metric("tgv_error_ratio_cfl_vs_fixed_at_finest",
               data[names[1]][2][-1] / data[names[0]][2][-1])
    for name in names:
        cost, _, err = data[name]
        key = "fixed" if name.startswith("fixed") else "cfl"
        ctx.check(f"tgv_points_{key}", len(err), ">=", 3)
        ctx.check_true(f"tgv_error_decreases_with_cost_{key}",
                       decreasing_with_cost(works[name], err),
                       f"Taylor-Green, {name}: the error decreases as the work (cells x "
                       "steps) grows")
        ctx.timing(f"tgv_wall_monotone_in_work_{key}", float(_monotone(works[name], cost)))
    front = pareto_front([c for n in names for c in data[n][0]],
                         [e for n in names for e in data[n][2]])
    flat = [(n, lev) for n in names for lev in p["levels"]]
    on_front = {flat[i] for i in front}
    for r in rows:
        r.append("yes" if (r[0], r[1]) in on_front else "")
    ctx.table("T-SVE-1", f"Taylor-Green work-precision (nu={p['nu']:g}, T={T:g}, periodic "
              "uniform n x n): max-norm velocity error against wall time per answer (median "
              "of repetitions, one numba thread)",
              ["dt choice", "n", "h", "dt", "steps", "error u,v", "wall [s]", "CPU [s]",
               "repetitions", "spread (max-min)/median", "Pareto"], rows,
              float_format="{:.4g}")
    fig = work_precision_figure(curves, title="speed-vs-error: Taylor-Green (labels: n)",
                                ylabel="max |u - u_exact|", slope_of=names, slope_last=3)
    ctx.figure("speed_vs_error_tgv", fig)
    ctx.note(f"T-SVE-1: slope of log error against log wall time over the three costliest "
             f"grids: {fit_fixed.slope:.2f} with {names[0]} (expected about -1: cost ~ n^2, "
             f"error ~ n^-2), {fit_cfl.slope:.2f} with {names[1]} (expected about -2/3: cost "
             f"~ n^3). At the finest grid the CFL step is "
             f"{data[names[0]][0][-1] / data[names[1]][0][-1]:.1f}x cheaper for an error "
             f"{data[names[1]][2][-1] / data[names[0]][2][-1]:.4f}x the fixed-dt one: the "
             "temporal error is negligible against the spatial one at both steps.")


# =========================================================================== study 2

def _jo_study(ctx, p):
    from theory.lubrication import jeffrey_onishi
    from verification.ibm_setups import steady_wall_force

    box = p["box"]
    ladder = [tuple(x) for x in p["ladder"]]
    c0, f0 = ladder[0]
    steady_wall_force(p["gaps"][0], c0, f0, box)  # warm-up: numba kernels of the IBM
    rows, curves, data, works = [], [], {}, {}
    for d in p["gaps"]:
        ref = jeffrey_onishi(d)
        cost, cpu, err, work = [], [], [], []
        for cpd, film_cells in ladder:
            t = time_call(lambda d=d, c=cpd, f=film_cells: steady_wall_force(d, c, f, box),
                          repeat=p["repeat"], budget_s=p["budget_s"])
            r = t.result
            rel = (r.coefficient - ref) / ref
            cost.append(t.median_s)
            cpu.append(t.cpu_median_s)
            err.append(abs(rel))
            nx, ny = r.grid.shape
            work.append(nx * ny * r.iterations)
            rows.append([_label_gap(d), cpd, film_cells, f"{nx} x {ny}", r.coefficient, ref,
                         rel, t.median_s, t.cpu_median_s, t.repeats, r.iterations,
                         "ok" if r.gmres_info == 0 else f"gmres info {r.gmres_info}"])
        data[d] = (cost, cpu, err)
        works[d] = work
        curves.append(Curve(_label_gap(d), cost, err,
                            labels=[f"{c:g}/{g}" for c, g in ladder],
                            marker="o" if d == p["criterion_gap"] else "s"))
    dc = p["criterion_gap"]
    cost, cpu, err = data[dc]
    fit = loglog_slope(cost, err, last=3)
    ctx.metric("jo_order_per_time", fit.slope)
    ctx.metric("jo_order_per_cpu_time", loglog_slope(cpu, err, last=3).slope)
    for d, (cs, _, es) in data.items():
        tag = f"{d:g}".replace(".", "p")
        k = int(np.argmin(es))
        ctx.metric(f"jo_best_rel_error_d{tag}", es[k])
        ctx.metric(f"jo_best_wall_s_d{tag}", cs[k])
        ctx.metric(f"jo_finest_rel_error_d{tag}", es[-1])
    k = int(np.argmin(err))
    ctx.metric("jo_best_error", err[k])
    ctx.metric("jo_best_wall_s", cost[k])
    # the accuracy one second of wall time buys: best error among the grids of the
    # criterion ladder that cost at most 1 s (NaN if none does)
    within = [e for cs, e in zip(cost, err, strict=True) if cs <= 1.0]
    ctx.metric("jo_best_error_per_second", min(within) if within else math.nan)
    for d, (_, _, es) in data.items():
        ctx.check(f"jo_points_{_label_gap(d)}", len(es), ">=", 3)
    ctx.check_true("jo_error_decreases_with_cost", decreasing_with_cost(works[dc], err),
                   f"Stokes cylinder-wall at {_label_gap(dc)}: the force error decreases as "
                   "the work (cells x GMRES iterations) grows")
    ctx.timing("jo_wall_monotone_in_work", float(_monotone(works[dc], cost)))
    other = [d for d in p["gaps"] if d != dc]
    for d in other:
        cs, _, es = data[d]
        mono = decreasing_with_cost(works[d], es)
        ctx.metric(f"jo_monotone_{_label_gap(d)}", float(mono))
        if not mono:
            k2 = int(np.argmin(es))
            ctx.note(f"T-SVE-2, {_label_gap(d)}: the error is not monotone in the cost: it "
                     f"falls to {es[k2]:.2g} at {cs[k2]:.2g} s (grid {ladder[k2][0]:g}/"
                     f"{ladder[k2][1]}) and is {es[-1]:.2g} on the finest grid: below about "
                     "1e-3 the remaining error is not one power of the grid size (presumably "
                     "several contributions of similar size: film, disc surface, box), "
                     "so this curve is shown but not used for the criterion.")
    ctx.table("T-SVE-2", f"Stokes cylinder-wall force work-precision (box {box:g} R, ratio "
              "1.1): F/(mu V) against Jeffrey & Onishi, wall time of the whole solve "
              "(median of up to 3 runs within a budget)",
              ["gap", "cells per D", "gap cells", "grid", "F/(mu V)", "Jeffrey-Onishi",
               "rel. error", "wall [s]", "CPU [s]", "repetitions", "GMRES its", "solver"],
              rows, float_format="{:.5g}")
    fig = work_precision_figure(curves, title="speed-vs-error: Stokes cylinder-wall force "
                                "(labels: cells per D / gap cells)",
                                ylabel="|F - F_JO| / F_JO", slope_of=[_label_gap(dc)],
                                slope_last=3, front=False)
    ctx.figure("speed_vs_error_jo", fig)
    ctx.note(f"T-SVE-2: at {_label_gap(dc)} the error falls from {err[0]:.3g} "
             f"({cost[0]:.2g} s) to {err[-1]:.3g} ({cost[-1]:.2g} s), slope {fit.slope:.2f} "
             "against wall time over the three costliest grids; the grids refine cells per "
             "diameter and cells across the gap together, by about sqrt 2 per level.")


# =========================================================================== study 3

def _dns_scenes(p):
    from core.scene import load_scene
    from verification.provenance import ROOT

    base = load_scene(ROOT / "scenes" / p["scene"])
    base = base.with_overrides(**{"fluid.target_stokes": float(p["target_stokes"]),
                                  "contact.eta": float(p["eta"]),
                                  "contact.alpha": float(p["alpha"])})
    mu = float(base.fluid_viscosity)  # computed once, then held fixed on every grid
    scenes = [base.with_overrides(**{"fluid.viscosity": mu,
                                     "grid.cells_per_diameter": float(cpd),
                                     "grid.gap_cells": int(gap),
                                     "grid.x_gap_cells_per_radius": float(xg)})
              for cpd, gap, xg in p["ladder"]]
    return base, mu, scenes


def _monotone(work, wall) -> bool:
    """True if, ordered by the work count, the measured wall times strictly increase: the
    criteria order by work (a count); this says whether the clock agreed in this run."""
    return decreasing_with_cost(work, [-w for w in wall])


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _e_study(ctx, p):
    from theory import dimensionless
    from theory import ode as O
    from theory import seed as M
    from verification.convergence import gci
    from verification.sweep import run_sweep

    base, mu, scenes = _dns_scenes(p)
    b, c, fl = base.body, base.contact, base.fluid
    v_t_nominal = float(base.estimated_terminal_velocity)
    R, D = b.radius, b.diameter
    m_star = float(dimensionless.added_mass_per_length(b.density, fl.density, R))
    St_c = float(M.critical_stokes(c.eta))
    lam = float(M.lubrication_coefficient(mu, c.eta))

    # ---- DNS ladder (single runs, one worker: the timing of one run is not shared)
    res = run_sweep(scenes, workers=p["workers"], fresh=p["fresh"], progress=ctx.progress,
                    desc="speed-vs-error DNS")
    dns = []
    for (cpd, gap, xg), s, r, inf in zip(p["ladder"], scenes, res, res.info, strict=True):
        dns.append({"cpd": cpd, "gap": gap, "xg": xg, "cells": s.n_cells,
                    "e": _f(r.get("e")), "St": _f(r.get("St")), "V_t": _f(r.get("V_t")),
                    "t_c": _f(r.get("t_c")), "status": r.get("status"),
                    "message": r.get("message"), "plateau": r.get("plateau"),
                    "wall": _f(inf.get("wall_time_s")), "cpu": _f(inf.get("cpu_time_s")),
                    "origin": inf.get("origin"), "h": c.eta * R / gap,
                    "steps": r.get("steps")})
    dns_f = []
    if p.get("factorized"):
        scenes_f = [s.with_overrides(**{"run.viscous_solve": "factorized"}) for s in scenes]
        res_f = run_sweep(scenes_f, workers=p["workers"], fresh=p["fresh"],
                          progress=ctx.progress, desc="speed-vs-error DNS (factorized)")
        for x, r, inf in zip(dns, res_f, res_f.info, strict=True):
            dns_f.append({**x, "e": _f(r.get("e")), "St": _f(r.get("St")),
                          "status": r.get("status"), "message": r.get("message"),
                          "wall": _f(inf.get("wall_time_s")), "cpu": _f(inf.get("cpu_time_s")),
                          "origin": inf.get("origin"), "steps": r.get("steps")})
    dns_c = []
    if p.get("corrected_ladder"):
        from verification.rebound_study import corrected_scene

        held = base.with_overrides(**{"fluid.viscosity": mu})
        ladder = [float(c) for c in p["corrected_ladder"]]
        scenes_c = [corrected_scene(held, cpd) for cpd in ladder]
        kinds, cpds = ["corrected"] * len(ladder), list(ladder)
        if p.get("validated_correction"):
            scenes_c += [corrected_scene(held, cpd, **p["validated_correction"])
                         for cpd in ladder]
            kinds, cpds = kinds + ["validated"] * len(ladder), cpds + ladder
        res_c = run_sweep(scenes_c, workers=p["workers"], fresh=p["fresh"],
                          progress=ctx.progress, desc="speed-vs-error DNS (corrected film)")
        for kind, cpd, s, r, inf in zip(kinds, cpds, scenes_c, res_c, res_c.info,
                                        strict=True):
            dns_c.append({"kind": kind, "cpd": cpd, "cells": s.n_cells, "e": _f(r.get("e")),
                          "St": _f(r.get("St")), "status": r.get("status"),
                          "message": r.get("message"), "wall": _f(inf.get("wall_time_s")),
                          "cpu": _f(inf.get("cpu_time_s")), "origin": inf.get("origin"),
                          "steps": r.get("steps")})
    ok = [x for x in dns if math.isfinite(x["e"])]
    if len(ok) < 2:
        raise RuntimeError("speed-vs-error: fewer than two DNS levels gave e: "
                           + "; ".join(f"{x['cpd']:g}/{x['gap']}: {x['status']} "
                                       f"{x['message']}" for x in dns))
    fine = ok[-1]

    # ---- reference: Richardson extrapolate of the three finest levels, or the finest DNS
    g = None
    if len(ok) >= 3:
        three = ok[-3:]
        g = gci([x["e"] for x in three], h=[x["h"] for x in three])
    use_rich = bool(g is not None and g.convergence == "monotonic" and 0.5 <= g.p <= 4.0
                    and math.isfinite(g.phi_ext21))
    if use_rich:
        e_ref, ref_name = g.phi_ext21, "Richardson extrapolate of the three finest DNS"
        why = (f"the three finest levels converge monotonically with apparent order "
               f"p = {g.p:.2f} (in [0.5, 4]); GCI_fine = {100 * g.gci_fine:.2g} %")
    else:
        e_ref, ref_name = fine["e"], "finest DNS"
        if g is None:
            state = "fewer than three DNS levels"
        elif g.converged:
            state = f"Celik: {g.convergence}, apparent order {g.p:.2f} outside [0.5, 4]"
        else:
            pairs = zip(ok[-3:-1], ok[-2:], strict=True)
            diffs = ", ".join(f"{abs(a['e'] - z['e']):.2g}" for a, z in pairs)
            state = (f"Celik: {g.convergence}: the differences between successive levels, "
                     f"{diffs}, do not shrink with refinement")
        why = (f"the three finest levels are not in the asymptotic range ({state}), so a "
               "Richardson extrapolate would not be reliable; the DNS errors are then "
               "differences to the finest grid, lower bounds of the discretization error")
    # what the reference itself is uncertain by, at least: its last change under refinement
    # (with a Richardson reference: the GCI band of the finest level)
    prev = ok[-2]
    ref_unc = g.gci_fine_abs if use_rich else abs(fine["e"] - prev["e"])
    ctx.metric("reference_is_richardson", float(use_rich))
    ctx.metric("e_ref", e_ref)
    ctx.metric("e_ref_uncertainty", ref_unc)
    ctx.metric("e_dns_fine", fine["e"])
    ctx.metric("St_dns_fine", fine["St"])
    ctx.metric("t_c_dns_fine", fine["t_c"])
    ctx.metric("viscosity", mu)
    ctx.metric("e_dns_monotone_convergence",
               float(g is not None and g.convergence == "monotonic"))
    if g is not None and g.converged:
        ctx.metric("e_dns_apparent_order", g.p)
        ctx.metric("e_dns_gci_fine", g.gci_fine)
        ctx.metric("e_dns_richardson", g.phi_ext21)

    # ---- reduced models at the nominal St and at the finest DNS's St
    v_t_dns = abs(fine["V_t"])

    def st_of(v_t):
        return float(dimensionless.stokes_number(b.density, fl.density, D, v_t, mu))

    St_nom, St_dns = st_of(v_t_nominal), st_of(v_t_dns)
    tau_dns = fine["t_c"]

    def ode_scene(v_t, lub, cl):
        return O.Scene(mu=mu, radius=R, rho_p=b.density, rho_f=fl.density, v_t=v_t,
                       eta=c.eta, alpha=c.alpha, youngs_modulus=c.youngs_modulus,
                       lubrication=lub, contact_lubrication=cl)

    models: list[tuple[str, str, str, Any]] = [
        ("e_RB", "closed form", "e_RB = 1 - St_c/St", lambda st, v: M.e_RB(st, St_c)),
        ("e_Iz", "closed form", "e_Iz (Izard et al. balance)", lambda st, v: M.e_Iz(st, St_c)),
        ("e_general", "closed form", "e_general, t_c of the finest DNS",
         lambda st, v: M.e_general(st, St_c, lam, tau_dns, m_star)),
        ("ode_leading", "ODE", "ODE, leading-order lubrication, frozen in contact",
         lambda st, v: O.solve(ode_scene(v, "leading", "frozen")).e),
        ("ode_jo", "ODE", "ODE, Jeffrey-Onishi lubrication, frozen in contact",
         lambda st, v: O.solve(ode_scene(v, "jeffrey-onishi", "frozen")).e),
        ("ode_jo_along", "ODE", "ODE, Jeffrey-Onishi lubrication, followed in contact",
         lambda st, v: O.solve(ode_scene(v, "jeffrey-onishi", "along")).e),
    ]
    mres = {}
    for key, fid, desc, fn in models:
        def call(fn=fn):
            return fn(St_nom, v_t_nominal)

        if fid == "closed form":
            number = autonumber(call, target_s=0.01)
            t = time_call(call, repeat=p["closed_repeat"], number=number, warmup=1)
        else:
            t = time_call(call, repeat=p["ode_repeat"], warmup=1, budget_s=p["ode_budget_s"])
        e_nom = float(t.result)
        e_at_dns = float(fn(St_dns, v_t_dns))
        mres[key] = {"fid": fid, "desc": desc, "e_nom": e_nom, "e_dns": e_at_dns, "t": t}
        ctx.metric(f"wall_{key}_s", t.median_s)
        ctx.metric(f"cpu_{key}_s", t.cpu_median_s)
        ctx.metric(f"e_{key}", e_nom)
        ctx.metric(f"e_{key}_at_dns_st", e_at_dns)
    ctx.metric("e_dns_fine_minus_ode", fine["e"] - mres["ode_leading"]["e_nom"])
    ctx.metric("e_dns_fine_minus_ode_jo", fine["e"] - mres["ode_jo"]["e_nom"])
    ctx.metric("e_dns_fine_minus_e_rb", fine["e"] - mres["e_RB"]["e_nom"])
    ctx.metric("e_dns_fine_minus_e_general", fine["e"] - mres["e_general"]["e_nom"])
    for key, m in mres.items():
        m["err_nom"] = m["e_nom"] - e_ref
        m["err_dns"] = m["e_dns"] - e_ref
        ctx.metric(f"model_error_{key}", m["err_nom"])
        ctx.metric(f"model_error_{key}_at_dns_st", m["err_dns"])

    # ---- DNS discretization errors, metrics
    for i, x in enumerate(dns, 1):
        x["err"] = x["e"] - e_ref
        is_ref = (not use_rich) and x is fine
        x["is_ref"] = is_ref
        ctx.metric(f"e_dns_level{i}", x["e"])
        ctx.metric(f"wall_dns_level{i}_s", x["wall"])
        ctx.metric(f"cpu_dns_level{i}_s", x["cpu"])
    for i, (x, xf) in enumerate(zip(dns, dns_f, strict=False), 1):
        xf["err"] = xf["e"] - e_ref
        ctx.metric(f"e_dns_factorized_level{i}", xf["e"])
        ctx.metric(f"e_factorized_minus_exact_level{i}", xf["e"] - x["e"])
        ctx.metric(f"wall_dns_factorized_level{i}_s", xf["wall"])
        ctx.metric(f"cpu_dns_factorized_level{i}_s", xf["cpu"])
        ctx.metric(f"cpu_factorized_over_exact_level{i}", xf["cpu"] / x["cpu"])
    if dns_f:
        fine_f = dns_f[dns.index(fine)]
        ctx.metric("e_factorized_minus_exact_finest", fine_f["e"] - fine["e"])
        ctx.check("factorized_e_within_reference_uncertainty", abs(fine_f["e"] - fine["e"]),
                  "<=", ref_unc)
    ladder = [x for x in ok if not x["is_ref"]]
    ctx.metric("dns_discretization_error_coarsest", abs(ladder[0]["err"]))
    ctx.metric("dns_discretization_error_finest_nonref", abs(ladder[-1]["err"]))
    # e_general takes the DNS's contact time: not an independent reduced model
    indep = [k for k in mres if k != "e_general"]
    best_model = min(indep, key=lambda k: abs(mres[k]["err_nom"]))
    ctx.metric("best_model_abs_error", abs(mres[best_model]["err_nom"]))
    ctx.metric("best_model_abs_error_at_dns_st", min(abs(mres[k]["err_dns"]) for k in indep))

    # ---- table
    rows = []
    for x in dns:
        kind = ("reference" if x["is_ref"] else
                f"discretization (DNS vs {'extrapolate' if use_rich else 'finest DNS'})")
        rows.append(["DNS", f"{x['cpd']:g} / {x['gap']} / {x['xg']:g}", x["cells"], x["St"],
                     x["wall"], x["cpu"], f"single run ({x['origin']})", x["e"],
                     "-" if x["is_ref"] else x["err"], "-" if x["is_ref"] else abs(x["err"]),
                     kind, "-"])
    for x in dns_f:
        rows.append(["DNS, factorized viscous solve", f"{x['cpd']:g} / {x['gap']} / {x['xg']:g}",
                     x["cells"], x["St"], x["wall"], x["cpu"], f"single run ({x['origin']})",
                     x["e"], x["err"], abs(x["err"]),
                     "discretization + splitting (vs the exact ladder's reference)",
                     x["e"] - fine["e"]])
    if use_rich:
        rows.append(["Richardson", "3 finest DNS", "-", "-", "-", "-", "-", e_ref, 0.0, 0.0,
                     f"reference (GCI_fine {100 * g.gci_fine:.2g} %)", "-"])
    def model_kind(err):
        return "model (vs reference)" if abs(err) > ref_unc else \
            "model, within the reference's uncertainty"

    for at_dns in (False, True):
        for m in mres.values():
            t = m["t"]
            e_m, err = (m["e_dns"], m["err_dns"]) if at_dns else (m["e_nom"], m["err_nom"])
            rows.append([m["fid"], m["desc"] + (" [St of the finest DNS]" if at_dns else ""),
                         "-", St_dns if at_dns else St_nom, t.median_s, t.cpu_median_s,
                         t.describe(), e_m, err, abs(err), model_kind(err), e_m - fine["e"]])
    ctx.table("T-SVE-3", f"Restitution coefficient e across fidelities ({p['scene']}, "
              f"eta={c.eta:g}, alpha={c.alpha:g}, target St {p['target_stokes']:g}, fixed "
              f"mu = {mu:.6g} Pa s); reference: {ref_name} (e_ref = {e_ref:.5f}). "
              "Discretization error (DNS ladder) and model error (reduced models) are "
              "kept apart",
              ["fidelity", "method / grid (cells per D / gap cells / x cells per R)",
               "cells", "St", "wall [s]", "CPU [s]", "timing", "e", "e - e_ref",
               "|e - e_ref|", "error kind", "e - e_DNS,finest"], rows,
              float_format="{:.4g}")

    rebound_growth(ctx, ok)
    if dns_c:
        film_frontier(ctx, ok, dns_c)

    # ---- criteria
    n_points = len(ok) + len(mres)
    ctx.check("e_points", n_points, ">=", 3)
    ctx.check("e_dns_levels", len(ok), ">=", 3)
    # ordered by the work (cells x steps), a count: one run's wall time is too noisy on a
    # shared machine to order neighbouring levels (a 2.24 s coarsest level once came out
    # slower than the next level's 2.08 s); whether the wall times follow is reported
    work = [x["cells"] * _f(x["steps"]) for x in ladder]
    ctx.check_true("e_dns_error_decreases_with_cost",
                   len(ladder) >= 2 and decreasing_with_cost(work, [abs(x["err"]) for x in ladder]),
                   f"DNS ladder: |e - e_ref| ({ref_name}) decreases as the work (cells x "
                   "steps) grows")
    ctx.timing("e_dns_wall_monotone_in_work", float(_monotone(work, [x["wall"] for x in ladder])))

    # ---- figure
    _e_figure(ctx, ladder, dns, mres, e_ref, ref_name, g if use_rich else None, ref_unc,
              dns_f)

    ctx.note(f"T-SVE-3 reference: {ref_name}, because {why}.")
    st_ratio = ctx.metric("st_dns_over_nominal", St_dns / St_nom)
    shift = max(abs(m["err_dns"] - m["err_nom"]) for k, m in mres.items() if k in indep)
    ctx.metric("model_error_shift_nominal_to_dns_st", shift)
    ctx.note(
        f"T-SVE-3: the finest DNS reached St = {St_dns:.4g}, {100 * (st_ratio - 1):+.1f} % "
        f"from the nominal {St_nom:.4g} (the drag estimate of V_t behind target_stokes); the "
        f"independent models' errors change by up to {shift:.3g} between the two St. Where "
        "that change is larger than the errors themselves, the agreement at the nominal St "
        "is partly a cancellation between the V_t estimate and the rebound model: the rows "
        "at the DNS's St are the comparison of the rebound physics alone.")
    ctx.note(
        f"T-SVE-3: the reduced models are evaluated at the nominal St = {St_nom:.4g} (drag "
        f"estimate of V_t = {v_t_nominal:.4g} m/s) and at the St = {St_dns:.4g} the finest "
        f"DNS reached (|V_t| = {v_t_dns:.4g} m/s). Their errors are model errors: the "
        f"closest independent one, {mres[best_model]['desc']}, is off by "
        f"{mres[best_model]['err_nom']:+.4f} ({mres[best_model]['err_dns']:+.4f} at the DNS's "
        f"St), the coarsest DNS ({ladder[0]['cpd']:g}/{ladder[0]['gap']}, "
        f"{ladder[0]['wall']:.3g} s) by {ladder[0]['err']:+.4f} (discretization). The "
        f"reference is itself uncertain by at least {ref_unc:.2g} ("
        + ("its GCI band" if use_rich else "its change from the previous level") +
        "): model errors below that are not resolved by this reference and are marked so. "
        "e_general uses the contact time of the finest DNS, so it needs a DNS first (its "
        "wall time is only the formula's) and is not counted as an independent model. The "
        "DNS ladder keeps steps_per_contact = 40: the contact integration error is not "
        "refined away and is part of the reference.")


def _e_figure(ctx, ladder, dns, mres, e_ref, ref_name, g, ref_unc, dns_f=()):
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12.0, 4.8))
    markers = {"e_RB": "v", "e_Iz": "<", "e_general": ">", "ode_leading": "D",
               "ode_jo": "s", "ode_jo_along": "P"}
    curves = [Curve("DNS (discretization error)", [x["wall"] for x in ladder],
                    [abs(x["err"]) for x in ladder],
                    labels=[f"{x['cpd']:g}/{x['gap']}" for x in ladder], marker="o",
                    style={"color": "k"})]
    fac = [x for x in dns_f if math.isfinite(x["e"]) and math.isfinite(x["wall"])]
    if fac:
        curves.append(Curve("DNS, factorized viscous solve", [x["wall"] for x in fac],
                            [abs(x["err"]) for x in fac],
                            labels=[f"{x['cpd']:g}/{x['gap']}" for x in fac], marker="x",
                            style={"color": "0.45", "ls": "--"}))
    for i, (key, m) in enumerate(mres.items()):
        color = f"C{i}"
        curves.append(Curve(f"{key} (model error)", [m["t"].median_s], [abs(m["err_nom"])],
                            line=False, marker=markers[key], style={"color": color}))
        curves.append(Curve(f"_{key} at DNS St", [m["t"].median_s], [abs(m["err_dns"])],
                            line=False, marker=markers[key],
                            style={"color": color, "markerfacecolor": "none"}))
    work_precision_figure(curves, ax=ax1, ylabel=f"|e - e_ref| (ref: {ref_name})",
                          title="speed-vs-error: e at one St (open markers: models at the "
                                "DNS's St)",
                          legend={"loc": "upper center", "bbox_to_anchor": (0.5, -0.14),
                                  "ncol": 3})
    if math.isfinite(ref_unc) and ref_unc > 0:
        ax1.axhline(ref_unc, color="0.4", lw=1, ls=":")
        ax1.annotate("reference uncertainty (at least)", (0.02, ref_unc),
                     xycoords=("axes fraction", "data"), ha="left", va="bottom", fontsize=7)
    # right: e itself against cost
    ax2.axhline(e_ref, color="k", lw=1, ls="--", label=f"e_ref = {e_ref:.4f}")
    if math.isfinite(ref_unc) and ref_unc > 0:
        ax2.axhspan(e_ref - ref_unc, e_ref + ref_unc, color="0.8", alpha=0.5,
                    label="GCI band" if g is not None else "reference uncertainty (at least)")
    xs = [x for x in dns if math.isfinite(x["e"])]
    ax2.plot([x["wall"] for x in xs], [x["e"] for x in xs], "ko-", label="DNS")
    if fac:
        ax2.plot([x["wall"] for x in fac], [x["e"] for x in fac], "x--", color="0.45",
                 label="DNS, factorized viscous")
    for i, (key, m) in enumerate(mres.items()):
        ax2.plot([m["t"].median_s], [m["e_nom"]], markers[key], color=f"C{i}", label=key)
        ax2.plot([m["t"].median_s], [m["e_dns"]], markers[key], color=f"C{i}",
                 markerfacecolor="none")
    ax2.set_xscale("log")
    ax2.set_xlabel("wall time per answer (s)")
    ax2.set_ylabel("e")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=4)
    ax2.set_title("e against cost (open markers: models at the DNS's St)", fontsize=10)
    ctx.figure("speed_vs_error_e", fig)


def film_frontier(ctx, ok, dns_c):
    """Resolved film against corrected film (issue 17, item 5): CPU per rebound against
    ``|e - e_ref|`` with ``e_ref`` the finest resolved run (T-SVE-5, figure
    ``speed_vs_error_film``); which points are on the frontier; per corrected level, the
    resolved CPU at the same error (log-log interpolation along the resolved ladder)."""
    fine = ok[-1]
    res = [{**x, "kind": "resolved", "grid": f"{x['cpd']:g} / {x['gap']}"} for x in ok[:-1]]
    cor = [{**x, "kind": "corrected", "grid": f"{x['cpd']:g} / -"} for x in dns_c
           if math.isfinite(x["e"]) and x.get("kind", "corrected") == "corrected"]
    # the validated settings (neck band, damping at the actual gap): VALIDATED
    val = [{**x, "kind": "corrected, neck band + gap damping", "grid": f"{x['cpd']:g} / -"}
           for x in dns_c if math.isfinite(x["e"]) and x.get("kind") == "validated"]
    for x in res + cor + val:
        x["abs_err"] = abs(x["e"] - fine["e"])
        x["work"] = x["cells"] * _f(x["steps"])
    pts = res + cor + val
    front = {int(i) for i in pareto_front([x["cpu"] for x in pts], [x["abs_err"] for x in pts])}
    # the same frontier in work (cells x steps), which one run's clock cannot move (a fresh
    # worker's first run also loads the compiled kernels)
    front_w = {int(i) for i in pareto_front([x["work"] for x in pts],
                                            [x["abs_err"] for x in pts])}
    # resolved CPU at a corrected level's error: along the resolved ladder, whose error
    # falls with its cost, interpolated in log-log (NaN outside the ladder's range)
    lr = sorted((x["abs_err"], x["cpu"]) for x in res if x["abs_err"] > 0)
    rows = []
    for i, x in enumerate(pts):
        at = math.nan
        if x["kind"] != "resolved" and len(lr) >= 2 and x["abs_err"] > 0:
            le = np.log([a for a, _ in lr])
            lc = np.log([b for _, b in lr])
            t = math.log(x["abs_err"])
            if le[0] <= t <= le[-1]:
                at = float(np.exp(np.interp(t, le, lc))) / x["cpu"]
        x["cpu_ratio_at_error"] = at
        rows.append([x["kind"], x["grid"], x["cells"], x["steps"], x["work"], x["cpu"],
                     x["e"], x["abs_err"], "yes" if i in front else "no",
                     "yes" if i in front_w else "no", at])
    rows.append(["resolved (reference)", f"{fine['cpd']:g} / {fine['gap']}", fine["cells"],
                 fine["steps"], fine["cells"] * _f(fine["steps"]), fine["cpu"], fine["e"],
                 0.0, "-", "-", math.nan])
    ctx.table("T-SVE-5", "Resolved film (the wall band, the ladder of T-SVE-3) against "
              "corrected film ([grid] wall_band = false with the sub-grid film correction, "
              "verification.rebound_study.corrected_scene: its defaults, and with the neck "
              "band and the damping at the actual gap that coarse-rebound validates, "
              "[lubrication] neck_cells_per_radius = 50, contact_damping = \"gap\") for "
              "the same rebound: CPU per "
              "rebound against |e - e_ref|, e_ref the finest resolved run; 'frontier': no "
              "other point is both cheaper (in CPU; in work) and closer; 'resolved CPU at "
              "this error': the "
              "resolved ladder's CPU at the corrected level's error (log-log interpolation) "
              "over the corrected level's CPU",
              ["film", "grid (cells per D / gap cells)", "cells", "steps", "work (cells x "
               "steps)", "CPU [s]", "e", "|e - e_ref|", "frontier (CPU)",
               "frontier (work)", "resolved CPU at this error / CPU"], rows,
              float_format="{:.4g}")
    on = [x for i, x in enumerate(pts) if i in front]
    # the CPU frontier follows the clock (its membership moved with one run's load): a
    # timing for the report's diff; the work frontier below is a count, a result
    ctx.timing("film_frontier_points", len(on))
    ctx.timing("film_frontier_corrected_points", sum(x["kind"] == "corrected" for x in on))
    ctx.metric("film_frontier_work_corrected_points",
               sum(pts[i]["kind"] == "corrected" for i in front_w))
    lowest = min(x["abs_err"] for x in res) if res else math.nan
    ctx.metric("resolved_coarsest_error_over_corrected_best",
               max(x["abs_err"] for x in res) / min(x["abs_err"] for x in cor)
               if res and cor else math.nan)
    best = min(cor, key=lambda x: x["abs_err"]) if cor else None
    if best is not None:
        ctx.metric("corrected_best_abs_error", best["abs_err"])
        ctx.timing("corrected_best_cpu_s", best["cpu"])
        ctx.timing("corrected_best_cpu_ratio_at_error", best["cpu_ratio_at_error"])
    ratios = [x["cpu_ratio_at_error"] for x in cor if math.isfinite(x["cpu_ratio_at_error"])]
    if ratios:
        ctx.timing("corrected_max_cpu_ratio_at_error", max(ratios))
    if val:
        ctx.metric("film_frontier_work_validated_points",
                   sum(pts[i]["kind"] == val[0]["kind"] for i in front_w))
        ctx.timing("film_frontier_validated_points",
                   sum(x["kind"] == val[0]["kind"] for x in on))
        vbest = min(val, key=lambda x: x["abs_err"])
        ctx.metric("validated_best_abs_error", vbest["abs_err"])
        ctx.metric("validated_max_abs_error", max(x["abs_err"] for x in val))
        ctx.timing("validated_best_cpu_s", vbest["cpu"])
        ctx.timing("validated_best_cpu_ratio_at_error", vbest["cpu_ratio_at_error"])
    ctx.note(
        "T-SVE-5 (resolved against corrected film, e_ref the finest resolved run "
        f"{fine['cpd']:g}/{fine['gap']}, e = {fine['e']:.4f}): the frontier holds "
        f"{len(on)} of {len(pts)} points, {sum(x['kind'] == 'corrected' for x in on)} of them "
        f"corrected ({sum(pts[i]['kind'] == 'corrected' for i in front_w)} in work); the "
        f"resolved ladder's errors run from {lowest:.3g} to "
        f"{max(x['abs_err'] for x in res):.3g}. " + "; ".join(
            f"corrected {x['cpd']:g} cells per D: |e - e_ref| = {x['abs_err']:.3g} at "
            f"{x['cpu']:.3g} s CPU" + (f", {x['cpu_ratio_at_error']:.3g} times less than the "
                                       "resolved film at that error"
                                       if math.isfinite(x["cpu_ratio_at_error"]) else
                                       " (outside the resolved ladder's error range)")
            for x in cor)
        + "".join(
            f"; with the neck band and the gap damping, {x['cpd']:g} cells per D: |e - "
            f"e_ref| = {x['abs_err']:.3g} at {x['cpu']:.3g} s CPU" for x in val)
        + ". CPU times of cached runs are those recorded when they ran; the work column is "
        "the machine-independent count.")
    for kind, group in (("the defaults", cor), ("the neck band and the gap damping", val)):
        errs = [x["abs_err"] for x in sorted(group, key=lambda x: x["work"])]
        if len(errs) >= 2 and not errs[-1] < errs[0]:
            # the reading follows from the run: a corrected ladder whose distance to the
            # finest resolved run does not shrink with its cells
            ctx.note(f"The corrected ladder with {kind} does not approach the finest resolved "
                     f"run as its cells grow (|e - e_ref| {errs[0]:.3g} on the coarsest, "
                     f"{errs[-1]:.3g} on the finest), against that run's own last change "
                     "under refinement, "
                     f"{abs(ok[-1]['e'] - ok[-2]['e']):.3g} (not yet in the asymptotic "
                     "range, T-SVE-3). coarse-rebound compares the corrected film with the "
                     "seed's resolution instead.")
    _film_figure(ctx, res, cor, front, pts, fine, val)


def _film_figure(ctx, res, cor, front, pts, fine, val=()):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for group, m, col, label in ((res, "o-", "k", "resolved film (wall band)"),
                                 (cor, "s--", "tab:orange", "corrected film (coarse grid)"),
                                 (val, "^:", "tab:blue", "corrected, neck band + gap "
                                                         "damping")):
        if not group:
            continue
        g = [x for x in group if x["abs_err"] > 0]
        ax.plot([x["cpu"] for x in g], [x["abs_err"] for x in g], m, color=col, label=label)
        for x in g:
            ax.annotate(x["grid"], (x["cpu"], x["abs_err"]), fontsize=7,
                        xytext=(4, 3), textcoords="offset points")
    fr = sorted((pts[i]["cpu"], pts[i]["abs_err"]) for i in front if pts[i]["abs_err"] > 0)
    if fr:
        ax.step([c for c, _ in fr], [e for _, e in fr], where="post", color="tab:red",
                lw=2, alpha=0.35, label="frontier")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU per rebound (s)")
    ax.set_ylabel(f"|e - e_ref| (e_ref: finest resolved, {fine['cpd']:g}/{fine['gap']})")
    ax.set_title("e at eta = 0.01: resolved against corrected film", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ctx.figure("speed_vs_error_film", fig)


def rebound_growth(ctx, ok):
    """T-SVE-4: how the cost of one rebound grows with the near-wall resolution.

    Fits ``CPU = C * n^p`` over the DNS ladder, with ``n`` the cells across ``eta R``
    (the other directions are refined with it), and the same against the cell count and
    the step count. CPU time, not wall time: the machine is shared.
    """
    lv = [x for x in ok if math.isfinite(x["cpu"]) and x["cpu"] > 0]
    if len(lv) < 2:
        ctx.note("T-SVE-4: fewer than two DNS levels with a CPU time; no growth fit.")
        return
    gap = np.array([x["gap"] for x in lv], float)
    cells = np.array([x["cells"] for x in lv], float)
    steps = np.array([_f(x["steps"]) for x in lv], float)
    cpu = np.array([x["cpu"] for x in lv], float)

    def slope(xs, ys):  # exponent of ys ~ xs^p (log-log least squares)
        return loglog_slope(xs, ys).slope

    p_gap = ctx.metric("rebound_cpu_exponent_gap_cells", slope(gap, cpu))
    p_cells = ctx.metric("rebound_cpu_exponent_cells", slope(cells, cpu))
    p_steps = slope(gap, steps) if np.all(np.isfinite(steps)) else math.nan
    ctx.metric("rebound_steps_exponent_gap_cells", p_steps)
    rows = []
    for i, x in enumerate(lv):
        local = "-" if i == 0 else slope(gap[i - 1:i + 1], cpu[i - 1:i + 1])
        rows.append([x["gap"], x["cells"], x["steps"], x["cpu"], x["wall"],
                     x["cpu"] / x["steps"] * 1e3 if x["steps"] else "-", local])
    rows.append(["fit", "-", "-", "-", "-", "-",
                 f"CPU ~ gap_cells^{p_gap:.2f} ~ cells^{p_cells:.2f}"])
    ctx.table("T-SVE-4", "Cost growth of one rebound with the near-wall resolution (DNS "
              "ladder of T-SVE-3): least-squares exponent of CPU time against cells across "
              "eta R, and the local exponent between consecutive levels",
              ["cells across eta R", "cells", "steps", "CPU [s]", "wall [s]",
               "CPU per step [ms]", "local exponent"], rows, float_format="{:.4g}")
    ctx.note(f"T-SVE-4: one rebound costs CPU ~ (cells across eta R)^{p_gap:.2f} "
             f"(~ cells^{p_cells:.2f}); the step count grows as ^{p_steps:.2f} (1 if the "
             "body's motion across the finest cell alone set the time step).")
