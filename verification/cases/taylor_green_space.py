"""taylor-green-space: second-order spatial accuracy of the fluid solver.

Problem. The decaying Taylor-Green vortex (``verification/taylor_green.py``), ``k = 1``,
``nu = 0.1``, Navier-Stokes with advection, from the exact state at ``t = 0`` to ``T = 0.2``,
on three grid families refined by 2:

- ``periodic-uniform``: periodic box ``[0, 2 pi]^2``, uniform cells;
- ``symmetry-mapped``: the box ``[pi/2, 3 pi/2]^2`` whose four sides are exact symmetry
  planes of the vortex (symmetry boundary conditions), with the smooth mapping
  ``x(s) = s + beta sin(2 pi s)/(2 pi)``, ``beta = 0.3`` (``-beta`` in y): widths vary by a
  factor 1.86 across the box, neighbour ratio 1.13 on the coarsest grid;
- ``periodic-mapped``: the periodic box with the same mapping.

The initial velocity is the discretely divergence-free one from the stream function at the
cell corners, the initial pressure the exact ``p(-dt/2)`` (the stepper's pressure lives at
half steps).

Reference. The exact solution ``u = -cos x sin y e^(-2 nu t)``, ``v = sin x cos y e^(-2 nu t)``
(Taylor & Green, Proc. R. Soc. A 158, 1937).

Check. Error = max norm over both velocity components on the unknowns at ``T``; grid size
``h`` = largest cell width; ``observed_order`` = slope of ``log e`` against ``log h`` fitted
over the finest three levels (``verification.convergence.ConvergenceTable``), in [1.9, 2.1]
for every family (the headline is the smallest of the three). The pressure
error (at ``T - dt/2``, area-weighted mean removed) and its order are reported.

Time step. The same ``dt`` on every level (quick: 0.005, advective CFL <= 0.3 on the
finest 128^2 grid; full: 0.002, CFL <= 0.25 on 512^2), small enough that the temporal error
does not pollute the spatial one: the case measures the temporal error on the second-finest
grid of each family (``|u(dt) - u(dt/2)|`` times 4/3, Richardson for a second-order scheme;
to leading order it does not depend on the grid) and checks that it is at most 1% of the
finest level's error. A pollution fraction ``f`` at the finest level shifts the last
pairwise order by at most ``log2(1 + f)``, 0.014 for ``f = 0.01``.

Tables: T-TGV-1 (errors and pairwise rates per family and level), T-TGV-1-FIT (fitted
orders). Figure: ``taylor_green_space`` (log-log errors, fitted slopes).
"""

from __future__ import annotations

import time

import numpy as np

from verification.case import register
from verification.convergence import ConvergenceTable, convergence_figure
from verification.taylor_green import (
    TaylorGreen,
    periodic_box,
    pressure_error,
    symmetry_box,
    velocity_error,
)
from verification.taylor_green import run as run_vortex

FAMILIES = {
    "periodic-uniform": lambda n: periodic_box(n, beta=0.0),
    "symmetry-mapped": lambda n: symmetry_box(n, beta=0.3),
    "periodic-mapped": lambda n: periodic_box(n, beta=0.3),
}

PARAMS = {
    "quick": {"numba_threads": 1, "levels": [16, 32, 64, 128], "nu": 0.1, "t_end": 0.2, "dt": 0.005,
              "families": list(FAMILIES)},
    "full": {"numba_threads": 1, "levels": [16, 32, 64, 128, 256, 512], "nu": 0.1, "t_end": 0.2,
             "dt": 0.002,
             "families": list(FAMILIES)},
}


def _vel_diff(a, b, solver) -> float:
    return float(max(np.max(np.abs(a.u[solver.su] - b.u[solver.su])),
                     np.max(np.abs(a.v[solver.sv] - b.v[solver.sv]))))


@register(
    "taylor-green-space",
    title="Second-order spatial accuracy: Taylor-Green vortex on uniform and stretched grids",
    reference="exact Taylor-Green decay (Taylor & Green 1937); u = -cos x sin y exp(-2 nu t)",
    params=PARAMS,
    headline="observed_order",
    tolerances={"observed_order": (0.01, 0.0)},
)
def run(ctx):
    P = ctx.params
    tg = TaylorGreen(nu=P["nu"])
    dt, t_end = P["dt"], P["t_end"]
    rows, fit_rows = [], []
    errors, hs = {}, {}
    orders = {}
    for fam in P["families"]:
        make = FAMILIES[fam]
        tab = ConvergenceTable(h_name="h (max width)", info=("n", "max ratio", "wall"))
        for n in P["levels"]:
            grid = make(n)
            t0 = time.perf_counter()
            solver, s = run_vortex(tg, grid, dt, t_end)
            wall = time.perf_counter() - t0
            tab.add_level(float(max(grid.x.widths.max(), grid.y.widths.max())), n=n,
                          u=velocity_error(tg, solver, s), p=pressure_error(tg, solver, s),
                          wall=wall, **{"max ratio": max(grid.x.max_ratio, grid.y.max_ratio)})
        h, e_u, e_p = tab.h, tab.errors["u"], tab.errors["p"]
        ru, rp = tab.rates("u"), tab.rates("p")
        for i, n in enumerate(tab.info["n"]):
            rows.append([fam, n, h[i], tab.info["max ratio"][i], e_u[i],
                         "-" if i == 0 else f"{ru[i]:.3f}", e_p[i],
                         "-" if i == 0 else f"{rp[i]:.3f}", tab.info["wall"][i]])
        fu, fp = tab.fitted("u"), tab.fitted("p")
        # temporal pollution on the second-finest grid
        grid = make(P["levels"][-2])
        solver_a, sa = run_vortex(tg, grid, dt, t_end)
        _, sb = run_vortex(tg, grid, 0.5 * dt, t_end)
        e_time = 4.0 / 3.0 * _vel_diff(sa, sb, solver_a)
        frac = e_time / e_u[-1]
        fit_rows.append([fam, fu.slope, fu.r_squared, fp.slope, e_time, frac])
        errors[f"{fam} u"] = e_u
        hs[f"{fam} u"] = h
        orders[fam] = fu.slope
        ctx.metric(f"observed_order_{fam}", fu.slope)
        ctx.metric(f"observed_order_p_{fam}", fp.slope)
        ctx.metric(f"finest_error_{fam}", e_u[-1])
        ctx.metric(f"temporal_error_fraction_{fam}", frac)
        ctx.check(f"observed_order_{fam}_ge", fu.slope, ">=", 1.9)
        ctx.check(f"observed_order_{fam}_le", fu.slope, "<=", 2.1)
        ctx.check(f"temporal_error_fraction_{fam}", frac, "<=", 0.01)
    ctx.metric("observed_order", min(orders.values()))
    ctx.table("T-TGV-1", f"Taylor-Green, nu={P['nu']:g}, T={t_end:g}, dt={dt:g}: max-norm errors "
              "of velocity and pressure (mean removed), pairwise rates",
              ["family", "n", "h (max width)", "max ratio", "error u,v", "rate u,v",
               "error p", "rate p", "wall [s]"], rows, float_format="{:.4g}")
    ctx.table("T-TGV-1-FIT", "Taylor-Green: orders fitted over the finest three levels; "
              "temporal error estimated on the second-finest grid",
              ["family", "observed order u,v", "R^2", "observed order p",
               "temporal error (dt vs dt/2)", "temporal / finest error"], fit_rows,
              float_format="{:.4g}")
    fig = convergence_figure(hs[next(iter(hs))], errors, h_by_label=hs,
                             title="taylor-green-space: velocity error (max norm)",
                             xlabel="h (largest cell width)", ylabel="max |u - u_exact|")
    ctx.figure("taylor_green_space", fig)
