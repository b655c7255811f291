"""Case ``film-time-step``: a moving body's film force against the time step, with the
step's pressure taken once (``[run] pressure_coupling = "single"``, the default) and
converged (``"converged"``, ``core/coupling.py``).

Problem. The quick scene's disc (R = 1 mm, mu = 0.017 Pa s, rho_f = 1000 kg/m^3, Stokes
flow) moves at a constant V = 1 mm/s toward the wall, from 2 R to a gap of 0.2 R, on 15
cells per diameter without the sub-eta R band (the grid of a corrected rebound, issue 17) in
an 8 R x 12 R half domain, at ``run.body_cfl`` 0.25 and 0.1 (the body moves 0.25 and 0.1 of
a cell a step). The hydrodynamic force ``F(h)`` at the gaps ``h`` in {0.8, 0.6, 0.4, 0.2} R
(interpolated between the two steps around each gap, as a power of ``h``) is set against
the force on the disc held at that gap with the same surface velocity (frozen position,
steady Stokes by GMRES on the step map, each on its own grid) and against Jeffrey & Onishi.

Reference. Physically the film is quasi-steady here (gap Reynolds number ``rho V h/mu <
0.01``, viscous time over the gap ``h^2/nu`` below 3 % of the time ``h/V`` the gap takes to
change), so the force at a gap must not depend on the time step beyond the step's own
truncation error. Jeffrey & Onishi (Q. J. Mech. Appl. Math. 34, 1981): ``F/(mu V) = 4 pi /
(alpha - tanh alpha)``, ``cosh alpha = 1 + h/R`` (``theory.lubrication``).

Check. ``converged_cfl_change``: with the converged coupling, ``max |F(0.25)/F(0.1) - 1|``
over the gaps <= 0.02. Reported: the same for the single pass (it lags by several steps,
scenes/README.md "pressure_coupling"), each force over the frozen one and over Jeffrey &
Onishi (the frozen calibration of ``core/film.py`` assumes the moving share equals the
frozen one), and the converged coupling's cost (fluid steps per step).
"""

from __future__ import annotations

import math
import time

import numpy as np

from core.scene import load_scene
from core.simulation import Simulation
from theory.lubrication import jeffrey_onishi
from verification.case import register
from verification.provenance import ROOT

R, V = 1e-3, 1e-3
PARAMS = {
    tier: {"cells_per_diameter": 15.0, "gaps": [0.8, 0.6, 0.4, 0.2], "body_cfl": [0.25, 0.1],
           "couplings": ["single", "converged"], "start": 2.0, "domain": [8.0, 12.0],
           "coupling_rtol": 1e-4, "tolerance": 0.02}
    for tier in ("quick", "full")
}


def _scene(p, **over):
    base = load_scene(ROOT / "scenes" / "seed-rebound-quick.toml")
    common = {
        "grid.wall_band": False, "grid.cells_per_diameter": float(p["cells_per_diameter"]),
        "fluid.model": "stokes", "fluid.target_stokes": None, "fluid.viscosity": 0.017,
        "body.motion": "prescribed", "body.velocity": [0.0, -V],
        "domain.x_max": p["domain"][0] * R, "domain.y_max": p["domain"][1] * R}
    return base.with_overrides(**common, **over)


def force_at_gaps(gap: np.ndarray, force: np.ndarray, targets) -> list[float]:
    """``force`` at each target gap, interpolated as a power of the gap between the two
    recorded gaps around it (the film force is close to a power law over a step)."""
    order = np.argsort(gap)
    lg, lf = np.log(gap[order]), np.log(np.abs(force[order]))
    return [float(math.copysign(math.exp(np.interp(math.log(h), lg, lf)), force[order][0]))
            for h in targets]


def _moving(p, coupling, body_cfl):
    over = {"body.y": p["start"] * R, "run.body_cfl": body_cfl, "run.stop": "t_end",
            "run.t_end": (p["start"] - 1.0 - min(p["gaps"]) + 1e-3) * R / V,
            "run.pressure_coupling": coupling}
    if coupling == "converged":
        over["run.coupling_rtol"] = p["coupling_rtol"]
    sim = Simulation.from_scene(_scene(p, **over))
    c0 = time.process_time()
    sim.run(progress=False)
    cpu = time.process_time() - c0
    ser = sim.series_arrays()
    gaps = np.asarray(ser["gap"]) / R
    keep = gaps > 0.0
    F = force_at_gaps(gaps[keep][1:], np.asarray(ser["Fy"])[keep][1:], p["gaps"])
    t = sim.results()["timings"]
    per_step = t["coupling_products"] / t["coupling_steps"] if "coupling_steps" in t else 1.0
    return {"F": F, "steps": sim.state.step, "cpu": cpu, "products_per_step": per_step}


def _frozen(p, h):
    sim = Simulation.from_scene(_scene(p, **{
        "body.y": (1.0 + h) * R, "body.frozen_position": True, "run.stop": "steady",
        "run.dt": 0.03, "run.t_end": 1.0, "run.steady_tol": 1e-8}))
    sim.run(progress=False)
    if sim.status != "finished":
        raise RuntimeError(f"frozen-gap steady solve at h = {h} R: {sim.message}")
    return float(sim.F_h[1])


@register(
    "film-time-step",
    title="A moving body's film force against the time step: one pressure pass a step, or "
          "the step's pressure converged",
    reference="quasi-steady film (gap Reynolds number < 0.01): the force at a gap does not "
              "depend on the time step; the frozen-position force on the same grid; "
              "Jeffrey & Onishi, Q. J. Mech. Appl. Math. 34 (1981) 129-137",
    params=PARAMS,
    headline="converged_cfl_change",
    tolerances={"converged_cfl_change": (0.005, 1e-6), "single_cfl_change": (0.02, 1e-6)},
    timings=("converged_products_per_step", "cpu_s_converged", "cpu_s_single"),
)
def run(ctx):
    p = ctx.params
    gaps, cfls = list(p["gaps"]), list(p["body_cfl"])
    runs = {(c, b): _moving(p, c, b) for c in p["couplings"] for b in cfls}
    frozen = [_frozen(p, h) for h in gaps]
    jo = [0.017 * V * float(jeffrey_onishi(1.0 + h)) for h in gaps]
    rows = []
    for (c, b), r in runs.items():
        for h, F, Ff, Fj in zip(gaps, r["F"], frozen, jo, strict=True):
            rows.append([c, b, h, F / Fj, F / Ff, r["steps"], r["products_per_step"]])
    rows += [["frozen (steady)", "", h, Ff / Fj, 1.0, "", ""] for h, Ff, Fj in
             zip(gaps, frozen, jo, strict=True)]
    ctx.table("T-FTS-1", "Film force of a disc moving toward a wall at a constant speed "
              "(Stokes, 15 cells per diameter, no sub-eta R band) at gaps h, per pressure "
              "coupling and body CFL, over Jeffrey & Onishi (JO) and over the force on the "
              "disc held at that gap (frozen); fluid steps per step of the coupling",
              ["coupling", "body_cfl", "h/R", "F/F_JO", "F/F_frozen", "steps",
               "fluid steps per step"], rows, float_format="{:.4g}")
    change = {}
    for c in p["couplings"]:
        a, b = runs[(c, cfls[0])]["F"], runs[(c, cfls[1])]["F"]
        change[c] = max(abs(x / y - 1.0) for x, y in zip(a, b, strict=True))
        ctx.metric(f"{c}_cfl_change", change[c])
        for h, F, Ff in zip(gaps, runs[(c, cfls[-1])]["F"], frozen, strict=True):
            ctx.metric(f"{c}_over_frozen_h{h:g}", F / Ff)
        ctx.timing(f"cpu_s_{c}", sum(runs[(c, b)]["cpu"] for b in cfls))
    ctx.timing("converged_products_per_step",
               max(runs[("converged", b)]["products_per_step"] for b in cfls))
    ctx.check("converged_cfl_change", change["converged"], "<=", float(p["tolerance"]))
    _figure(ctx, gaps, runs, frozen, jo, cfls, p["couplings"])
    lo = min(runs[("converged", cfls[-1])]["F"][i] / frozen[i] for i in range(len(gaps)))
    ctx.note(f"Between body_cfl {cfls[0]:g} and {cfls[1]:g} the film force moves by up to "
             f"{change['single']:.1%} with one pressure pass a step and by "
             f"{change['converged']:.2%} with the step's pressure converged, at "
             f"{max(runs[('converged', b)]['products_per_step'] for b in cfls):.1f} fluid "
             "steps a step: the single pass lags by several steps (its pressure inside the "
             "disc, which keeps the disc impermeable, relaxes a few per cent a step).")
    ctx.note(f"Converged, the moving force is {lo:.3f} of the frozen one at worst, and "
             "time-step independent: the rest is the moving problem's own, not separated "
             "here (the start's unsteady Stokes flow develops over the domain's diffusion "
             "time, (8 R)^2/nu = 3.8 s, against the 0.8 s of travel; the fractions move). "
             "The frozen-gap calibration of core/film.py does not carry over to a moving "
             "body as it is (issue 17).")


def _figure(ctx, gaps, runs, frozen, jo, cfls, couplings):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(gaps, np.array(frozen) / np.array(jo), "k-o", label="frozen (steady)")
    styles = {"single": "--", "converged": "-"}
    for c in couplings:
        for b, m in zip(cfls, ("s", "^", "v", "D")[:len(cfls)], strict=True):
            F = np.array(runs[(c, b)]["F"])
            ax.plot(gaps, F / np.array(jo), styles[c], marker=m,
                    label=f"{c}, body_cfl {b:g}")
    ax.set_xlabel("gap h / R")
    ax.set_ylabel("F / F_JO")
    ax.set_title("Moving film force against the time step (15 cells/D)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ctx.figure("film_time_step", fig)
