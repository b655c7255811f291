"""Case ``settling-channel``: terminal velocity of a cylinder settling on the centreline of
a channel at Re << 1, free-body DNS against Faxen's confined Stokes drag.

Problem. The preset ``scenes/settling-channel.toml`` with overrides
(``verification.ibm_setups.settling_scene``): a disc of radius R = 1 mm, density ratio
``rho_p/rho_f = 8`` (the seed's PVC/water-like ratio of its ODE scenes), released from rest
on the centreline of a closed channel of half-width ``l = R/k``, ``k`` in {0.1, 0.2, 0.3},
half domain ``x in [0, l]`` (symmetry at x = 0, wall at x = l), closed ends ``5 l`` above
and below. The viscosity is set so that Faxen's terminal velocity has ``Re = rho_f D
V_t/mu`` equal to the tier's ``reynolds`` (1e-5); the Stokes model is used (``fluid.model =
"stokes"``: advection is O(Re) and is dropped; the measured Re is reported and checked <=
0.1). The body is free (``dofs = ["y"]``) and coupled to the fluid by the driver's own
predictor-corrector step (``Simulation.from_scene`` + ``Simulation.step``): nothing of the
DNS path is bypassed.

Time stepping. ``[run] stop = "steady"`` makes the driver use backward Euler (``theta =
1``), which damps the start-up transient instead of ringing, with a fixed step ``dt = 0.5
tau_b``, ``tau_b = m/(mu lambda)`` the drag relaxation time of the body: the explicit force
coupling then approaches V_t monotonically (larger steps overshoot or ring). The run stops
when the body velocity changed by less than ``steady_tol = 1e-5`` (relative) over the last
half viscous time ``l^2/nu`` (and >= 5 steps). Justification: the slowest start-up mode
decays on ``4 l^2/(pi^2 nu) ~ 0.4 l^2/nu`` or faster, so a change below 1e-5 over 0.5 l^2/nu
bounds what is left of the transient by about 1.4e-5, a thousand times below the 2 % target.
At this Re the body moves far less than a cell before it is steady: the drag is that of a
body at one place on the grid.

Grids (``ibm_setups.channel_bands``): uniform cells ``D/cpd`` across the half channel and
over ``1.5 l`` around the body, stretched at 1.1 to the closed ends. The volume-fraction
IBM is first order (its effective surface lies a fraction of a cell inside the true one,
T-FAX-2), and the drag's sensitivity to the radius grows with k (``d ln lambda/d ln k``
= 0.69, 1.15, 1.71 at k = 0.1, 0.2, 0.3), so the finest grid is 40 cells per diameter
at k = 0.1, 0.2 and 80 at k = 0.3 (quick tier); the full tier adds a level.

Reference. Faxen's series for a cylinder centred between two plane walls (Faxen 1946, as
quoted by Happel & Brenner, *Low Reynolds Number Hydrodynamics*, 1965, ch. 7;
``verification/CASES.md``; accurate to ~1e-4 for k <= 0.3): ``F = mu U lambda(k)``,
``lambda = 4 pi/(ln(1/k) - 0.9157 + 1.7244 k^2 - 1.7302 k^4 + 2.4056 k^6 - 4.5913 k^8)``,
terminal velocity ``U_t = (rho_p - rho_f) g pi a^2/(mu lambda)`` (``theory.drag``).

Check. ``max_rel_error_vt`` (finest grid of each k) <= 0.02; every run reached the steady
criterion; the measured ``max_reynolds`` <= 0.1. Reported: per k the Richardson-
extrapolated V_t and the observed order from the finest three grids (GCI, Celik et al.
2008, ``verification.convergence.gci``; T-FAX-2), and two findings on the IBM (T-FAX-3):
the free body reaches the V_t of the steady prescribed-velocity drag computed with the
same step (so the coupling adds nothing), and that steady drag depends on ``nu dt/h^2``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from theory.drag import faxen_lambda
from verification.case import register
from verification.convergence import ConvergenceTable, fitted_order, gci
from verification.ibm_setups import (
    settle,
    settling_scene,
    steady_channel_drag,
)

PARAMS = {
    "quick": {
        "numba_threads": 1, "reynolds": 1e-5, "density_ratio": 8.0, "dt_over_tau": 0.5,
        "steady_tol": 1e-5, "window": 0.5,
        "grids": {"0.1": [10, 20, 40], "0.2": [10, 20, 40], "0.3": [20, 40, 80]},
        # a longer run at a larger Re: how much the velocity is modulated as the body
        # crosses cells (why the main runs use a small Re)
        "crossing_run": {"k": 0.1, "cpd": 10, "reynolds": 1e-2, "t_end_over_tv": 6.0,
                         "skip_over_tv": 2.5},
        # steady prescribed drag at the runs' own dt (k = 0.3, grids up to 40 cells/D)
        "coupling_check_k": 0.3, "coupling_check_cpd_max": 40,
        "dt_study": {"k": 0.3, "cpd": [10, 20],
                     "dt": [3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 1.0, 100.0]},
    },
    "full": {
        "numba_threads": 1, "reynolds": 1e-5, "density_ratio": 8.0, "dt_over_tau": 0.5,
        "steady_tol": 1e-5, "window": 0.5,
        "grids": {"0.1": [10, 20, 40, 80], "0.2": [10, 20, 40, 80],
                  "0.3": [10, 20, 40, 80, 160]},
        "crossing_run": {"k": 0.1, "cpd": 20, "reynolds": 1e-2, "t_end_over_tv": 6.0,
                         "skip_over_tv": 2.5},
        "coupling_check_k": 0.3, "coupling_check_cpd_max": 80,
        "dt_study": {"k": 0.3, "cpd": [10, 20, 40],
                     "dt": [1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 1.0, 100.0]},
    },
}


@register(
    "settling-channel",
    title="Terminal velocity of a cylinder settling in a channel at Re << 1 (free body) vs "
          "Faxen",
    reference="Faxen's drag of a cylinder centred between plane walls, lambda(k) = 4 pi/"
              "(ln(1/k) - 0.9157 + 1.7244 k^2 - 1.7302 k^4 + 2.4056 k^6 - 4.5913 k^8) "
              "(Faxen 1946, as quoted by Happel & Brenner 1965); GCI of "
              "Celik et al. 2008",
    params=PARAMS,
    headline="max_rel_error_vt",
    tolerances={"max_rel_error_vt": (0.01, 1e-6)},
)
def run(ctx):
    p = ctx.params
    t_start = time.perf_counter()
    runs: dict[float, list[dict]] = {}
    rows = []
    all_steady, max_re = True, 0.0
    for ks, cpds in p["grids"].items():
        k = float(ks)
        runs[k] = []
        for cpd in cpds:
            scene, info = settling_scene(k, cpd, p["reynolds"], p["density_ratio"],
                                         dt_over_tau=p["dt_over_tau"])
            r = settle(scene, info["t_visc"], tol=p["steady_tol"], window=p["window"])
            v = -r["v"]
            re = scene.fluid.density * 2.0 * scene.body.radius * v / scene.fluid.viscosity
            h = 2.0 * scene.body.radius / cpd
            nu_dt_h2 = scene.fluid.viscosity / scene.fluid.density * scene.run.dt / h**2
            err = v / info["v_t"] - 1.0
            rec = {"cpd": cpd, "v": v, "err": err, "re": re, "info": info, "run": r,
                   "nu_dt_h2": nu_dt_h2, "scene": scene}
            runs[k].append(rec)
            all_steady &= r["status"] == "steady"
            max_re = max(max_re, re)
            g = r["grid"]
            rows.append([k, cpd, f"{g.x.n}x{g.y.n}", info["v_t"], v, err, re, r["status"],
                         r["change"], r["steps"], r["t"][-1] / info["t_visc"],
                         r["displacement"] / scene.body.radius, nu_dt_h2,
                         round(r["wall_time"], 1)])
    ctx.table("T-FAX-1", "Free-body terminal velocity on the channel centreline (Stokes, "
              f"density ratio {p['density_ratio']:g}, Re_Faxen = {p['reynolds']:g}, dt = "
              f"{p['dt_over_tau']:g} m/(mu lambda), backward Euler) vs Faxen; 'change' = "
              f"relative change of V over the last {p['window']:g} l^2/nu at the stop",
              ["k = R/l", "cells/D", "nx x ny", "V_t Faxen [m/s]", "V_t DNS [m/s]",
               "rel error", "Re (measured)", "stop", "change", "steps", "t nu/l^2",
               "displacement/R", "nu dt/h^2", "wall s"], rows, float_format="{:.6g}")

    finest = {k: rs[-1] for k, rs in runs.items()}
    max_err = max(abs(r["err"]) for r in finest.values())
    ctx.metric("max_rel_error_vt", max_err)
    ctx.check("max_rel_error_vt", max_err, "<=", 0.02)
    for k, r in finest.items():
        ctx.metric(f"rel_error_vt_k{k:g}", r["err"])
    ctx.metric("max_reynolds", max_re)
    ctx.check("max_reynolds", max_re, "<=", 0.1)
    ctx.check_true("all_runs_steady", all_steady,
                   f"every free-body run reached the steady criterion (relative change of V "
                   f"< {p['steady_tol']:g} over {p['window']:g} l^2/nu)")

    # --- GCI / Richardson per k -----------------------------------------------------------
    grows = []
    for k, rs in runs.items():
        # the finest run's error as a shift of the effective radius, in cells:
        # lambda_num/lambda = V_Faxen/V = (a'/a)^s near k, s = d ln lambda / d ln k
        s_k = (math.log(faxen_lambda(k * 1.001)) - math.log(faxen_lambda(k / 1.001))) / (
            2.0 * math.log(1.001))
        ratio_a = (1.0 / (1.0 + rs[-1]["err"])) ** (1.0 / s_k)
        shift_cells = (1.0 - ratio_a) * rs[-1]["cpd"] / 2.0
        ctx.metric(f"effective_radius_shift_cells_k{k:g}", shift_cells)
        hs = [2.0 / r["cpd"] for r in rs[-3:]]
        vs = [r["v"] for r in rs[-3:]]
        g = gci(vs, h=hs)
        vt = rs[0]["info"]["v_t"]
        tab = ConvergenceTable(h_name="h/R", info=("cells/D",))
        for r in rs:
            tab.add_level(2.0 / r["cpd"], **{"cells/D": r["cpd"]}, vt=abs(r["err"]))
        fit = tab.fitted("vt")
        ctx.metric(f"observed_order_k{k:g}", g.p)
        ctx.metric(f"richardson_vt_rel_error_k{k:g}", g.phi_ext21 / vt - 1.0)
        ctx.metric(f"gci_fine_k{k:g}", g.gci_fine)
        grows.append([k, ", ".join(str(r["cpd"]) for r in rs[-3:]), g.p, fit.slope,
                      g.convergence, g.phi_ext21, vt, g.phi_ext21 / vt - 1.0, g.gci_fine,
                      g.gci_coarse, g.asymptotic_ratio, s_k, shift_cells])
    ctx.metric("observed_order", min(r[2] for r in grows))
    ctx.table("T-FAX-2", "Grid convergence of the free-body V_t (Celik et al. 2008, three "
              "finest grids): observed order p, Richardson-extrapolated V_t and its error vs "
              "Faxen, GCI of the finest grid; the finest grid's error read as an inward shift "
              "of the effective radius (s = d ln lambda/d ln k)",
              ["k", "cells/D", "p (GCI)", "slope of |error|", "convergence",
               "V_t extrapolated", "V_t Faxen", "extrapolated rel error", "GCI fine",
               "GCI coarse", "asymptotic ratio", "s", "radius shift [cells]"], grows,
              float_format="{:.6g}")

    # --- coupling check and dt dependence of the IBM's steady drag -----------------------
    drows = []
    kc = float(p["coupling_check_k"])
    worst_cpl = 0.0
    for r in runs[kc]:
        if r["cpd"] > p["coupling_check_cpd_max"]:
            continue
        sc, info = r["scene"], r["info"]
        nu = sc.fluid.viscosity / sc.fluid.density
        R = sc.body.radius
        dt_R = sc.run.dt * nu / R**2  # the run's step in units of R^2/nu
        F, sinfo, _, _ = steady_channel_drag(kc, r["cpd"], dt=dt_R)
        v_steady = info["v_t"] * faxen_lambda(kc) / F
        d = r["v"] / v_steady - 1.0
        worst_cpl = max(worst_cpl, abs(d))
        drows.append(["free body vs steady drag, same dt", kc, r["cpd"], dt_R,
                      r["nu_dt_h2"], F / faxen_lambda(kc) - 1.0, v_steady / info["v_t"] - 1.0,
                      r["err"], d])
    ctx.metric("max_rel_diff_free_body_vs_steady_drag", worst_cpl)
    ds = p["dt_study"]
    spread = {}
    for cpd in ds["cpd"]:
        vals = []
        for dtv in ds["dt"]:
            F, sinfo, _, g = steady_channel_drag(ds["k"], cpd, dt=dtv)
            h = 2.0 / cpd
            e = F / faxen_lambda(ds["k"]) - 1.0
            vals.append(e)
            drows.append(["steady drag vs dt", ds["k"], cpd, dtv, dtv / h**2, e,
                          1.0 / (1.0 + e) - 1.0, math.nan, math.nan])
        spread[cpd] = (min(vals), max(vals))
        ctx.metric(f"steady_drag_error_spread_over_dt_cpd{cpd}", max(vals) - min(vals))
    ctx.table("T-FAX-3", "The coupling and the time step: (a) the free body's V_t against the "
              "V_t of the steady prescribed-velocity drag (GMRES fixed point, "
              "ibm_setups.steady_channel_drag) at the same dt; (b) that steady drag against "
              "dt (units R^2/nu; h = D/cpd): the fixed point of the implicit volume-fraction "
              "forcing depends on nu dt/h^2", ["check", "k", "cells/D", "dt nu/R^2",
                                               "nu dt/h^2", "drag rel error",
                                               "implied V_t rel error",
                                               "free-body V_t rel error",
                                               "free vs steady"], drows,
              float_format="{:.6g}")

    # --- velocity modulation by the grid crossing ------------------------------------------
    cr = p["crossing_run"]
    sc, info = settling_scene(cr["k"], cr["cpd"], cr["reynolds"], p["density_ratio"],
                              dt_over_tau=p["dt_over_tau"], t_end_over_tv=cr["t_end_over_tv"])
    rc = settle(sc, info["t_visc"], tol=0.0, window=p["window"])  # tol 0: to t_end
    late = rc["t"] >= cr["skip_over_tv"] * info["t_visc"]
    vl = -rc["vs"][late]
    modulation = float((vl.max() - vl.min()) / vl.mean())
    h = 2.0 * sc.body.radius / cr["cpd"]
    cells = float(abs(rc["displacement"]) / h)
    ctx.metric("grid_crossing_modulation", modulation)
    ctx.note(
        f"Grid crossing: at k = {cr['k']:g}, {cr['cpd']} cells/D, Re = {cr['reynolds']:g}, the "
        f"body crosses {cells:.3g} cells in {cr['t_end_over_tv']:g} l^2/nu and, after "
        f"{cr['skip_over_tv']:g} l^2/nu, its velocity varies by {modulation:.2g} (peak to "
        "peak, relative): the volume-fraction forcing keeps the drag smooth but not exactly "
        "independent of the body's place in its cell. In the Stokes model V(t)/V_t against "
        "t nu/l^2 does not depend on Re except through the distance travelled, so the main "
        f"runs use Re = {p['reynolds']:g}: the body then moves far less than a cell before "
        "the steady criterion is met and the modulation cannot mimic an unsteady transient.")

    # --- figure ---------------------------------------------------------------------------
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.3))
    for k, rs in runs.items():
        hh = np.array([2.0 / r["cpd"] for r in rs])
        ee = np.array([abs(r["err"]) for r in rs])
        f = fitted_order(hh, ee)
        ax.loglog(hh, ee, "o-", label=f"k = {k:g} (slope {f.slope:.2f})")
    ax.axhline(0.02, color="r", ls="--", lw=0.8, label="acceptance 2 %")
    ax.set(xlabel="cell size h/R", ylabel="|V_t/V_Faxen - 1|",
           title="free-body terminal velocity vs grid")
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    for k, r in finest.items():
        rr, info = r["run"], r["info"]
        bx.plot(rr["t"] / info["t_visc"], -rr["vs"] / info["v_t"],
                label=f"k = {k:g}, {r['cpd']} cells/D")
    bx.axhline(1.0, color="k", lw=0.8)
    bx.set(xlabel="t nu / l^2", ylabel="V / V_Faxen", title="settling from rest (finest grids)")
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8)
    ctx.figure("settling_channel", fig)

    worst_k = max(finest, key=lambda k: abs(finest[k]["err"]))
    ctx.note(
        "Finest grids: V_t errors " + ", ".join(
            f"{r['err']:+.3g} (k = {k:g}, {r['cpd']} cells/D)" for k, r in finest.items())
        + f"; the largest at k = {worst_k:g}. The error is positive (the body settles too "
        "fast: the first-order IBM's effective surface lies inside the true one, by "
        + ", ".join(f"{ctx.metrics[f'effective_radius_shift_cells_k{k:g}']:.3g}"
                    for k in runs)
        + " cells at k = " + ", ".join(f"{k:g}" for k in runs)
        + ", and the drag is the more sensitive to the radius the more confined the body) and "
        "halves with the cell size; Richardson extrapolation from the finest three grids gives "
        + ", ".join(f"{ctx.metrics[f'richardson_vt_rel_error_k{k:g}']:+.2g} (k = {k:g})"
                    for k in runs) + f". Measured Re <= {max_re:.3g}.")
    ctx.note(
        f"Coupling: the free body's V_t equals that of the steady prescribed-velocity drag "
        f"at the same step to {worst_cpl:.2g} (k = {kc:g}). The steady drag itself depends on "
        "nu dt/h^2: " + "; ".join(f"{cpd} cells/D: drag error from {lo:+.3g} to {hi:+.3g}"
                                  for cpd, (lo, hi) in spread.items())
        + f" over dt in [{min(ds['dt']):g}, {max(ds['dt']):g}] R^2/nu. At the fixed point "
        "(du = 0, phi_projection = 0) the forcing row reads (1 - phi)(nu L u - G p) = phi "
        "(1/dt + theta nu |K_ii|)(u - U), K_ii the diagonal of the Laplacian: the 1/dt "
        "term pins every partly covered node to the body velocity when nu dt/h^2 << 1 "
        "(effective body larger, drag larger) and fades "
        "when nu dt/h^2 >> 1 (effective surface inside). core/ibm.py's 'independent of dt at "
        "steady state' holds only in the latter limit; the runs here have nu dt/h^2 >= "
        f"{min(r['nu_dt_h2'] for rs in runs.values() for r in rs):.3g}.")
    ctx.note(f"wall time of the case body: {time.perf_counter() - t_start:.1f} s")
