"""seed-rebound: the seed's scene end to end, with snapshots of the settling and the contact.

Problem. The seed's numerical setup (Aguilar-Corona, Abbas, Mercier & Lacaze, section
"Numerical simulations of 2D effective bouncing"): a disc released at rest on the symmetry
line of a half domain settles onto the bottom wall, touches it through the cut-off
``eta R = 0.01 R`` and a linear spring (``alpha = 1``), and rebounds. Quick tier: the
coarse preset ``scenes/seed-rebound-quick.toml`` (15 cells per diameter, 10 cells across
``eta R``, release from 30 R); full tier: ``scenes/seed-rebound.toml`` (the seed's
resolution: 30 cells per diameter, 20 across ``eta R``, release from 90 R), both at a
target Stokes number of 40 (density ratio 8, so ``St = Re``).

Reference. The seed's approach model ``V_c/V_t = 1 - St_c/St``, ``St_c = 8/(3 sqrt 2)
eta^-1/2 = 18.86`` (and its exact finite-starting-gap form, ``theory.seed``).

Check. The run rebounds (``0 < e < 1``), the minimum gap stays positive (the overlap never
reaches the wall), ``|V_c/V_t - (1 - St_c/St)| <= 0.1`` at the measured ``St``; the cost
of a step is reported with its breakdown (global fast-diagonalization solves, the immersed
boundary's local implicit solve, the rest).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from verification.case import register

ROOT = Path(__file__).resolve().parents[2]


@register(
    "seed-rebound",
    title="The seed's settling-and-rebound scene end to end (eta = 0.01, alpha = 1, St ~ 40)",
    reference="Approach model of the seed: `V_c/V_t = 1 - St_c/St`, `St_c = 8/(3 sqrt 2) "
              "eta^(-1/2)` (Aguilar-Corona et al., eq. Vc_Vt; cf. Davis et al. 1986)",
    params={"quick": {"scene": "scenes/seed-rebound-quick.toml"},
            "full": {"scene": "scenes/seed-rebound.toml"}},
    headline="e",
)
def run(ctx):
    import matplotlib.pyplot as plt

    from core.io import snapshot_png
    from core.scene import load_scene
    from core.simulation import Simulation
    from theory.seed import critical_stokes, vc_over_vt_leading_order

    scene = load_scene(ROOT / ctx.params["scene"])
    sim = Simulation.from_scene(scene)
    b, R = sim.body, sim.body.radius
    y0 = sim.body_state.y
    shots: dict[str, str] = {}
    fig_dir = ctx.out_dir / "figures"

    def snap(name: str, title: str) -> None:
        rel = f"figures/seed-rebound-{name}.png"
        bs = sim.body_state
        try:
            snapshot_png(fig_dir / f"seed-rebound-{name}.png", sim.grid, sim.state,
                         body=(bs.x, bs.y, R), rho_f=sim.rho_f, title=title)
            ctx.add_figure_file(rel)
            shots[name] = rel
        except Exception as exc:  # noqa: BLE001 - a missing picture must not hide numbers
            ctx.note(f"snapshot {name} could not be rendered: {type(exc).__name__}: {exc}")

    def pictures(sim) -> None:  # after each step: the settling and the contact, once each
        bs = sim.body_state
        if "settling" not in shots and bs.y <= 0.5 * (y0 + R):
            snap("settling", f"settling, y = {bs.y / R:.1f} R, V = {bs.v:.3g} m/s")
        if "contact" not in shots and bs.in_contact:
            snap("contact", f"in contact, gap = {(bs.y - R) / R:.4f} R")

    t0 = time.perf_counter()
    cpu0 = time.process_time()
    res = sim.run(progress=False, on_step=pictures)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    if b.events and "after" not in shots:
        snap("after", f"after the rebound, V = {sim.body_state.v:.3g} m/s")
    ctx.check_true("finished", res["status"] == "finished" and res["message"] == "rebound",
                   f"the run stops at its own condition, the rebound (status "
                   f"{res['status']}, {res['message']})")

    St, eta = res["St"], scene.contact.eta
    st_c = float(critical_stokes(eta))
    model = 1.0 - st_c / St
    finite = float(vc_over_vt_leading_order(St, eta, 1.0))
    for k in ("e", "V_t", "V_c", "V_r", "Vc_over_Vt", "minus_Vr_over_Vc", "t_c", "St", "Re",
              "min_gap_over_R"):
        ctx.metric(k, res[k])
    ctx.metric("vc_vt_model", model)
    ctx.metric("vc_vt_minus_model", res["Vc_over_Vt"] - model)
    ctx.metric("steps", res["steps"])
    ctx.metric("wall_time_run_s", wall)
    ctx.metric("cpu_time_run_s", cpu)
    T = res["timings"]
    step_ms = 1e3 * wall / max(res["steps"], 1)
    ctx.metric("time_per_step_ms", step_ms)
    fd = T["elliptic"]
    ctx.metric("share_fd_solves", fd / cpu)
    ctx.metric("share_ibm", T["hook"] / cpu)

    ctx.check_true("rebounds", bool(res["rebounded"]) and 0.0 < res["e"] < 1.0,
                   f"the disc rebounds with 0 < e < 1 (e = {res['e']:.4f})")
    ctx.check("min_gap_over_R", res["min_gap_over_R"], ">", 0.0)
    ctx.check("abs_vc_vt_minus_model", abs(res["Vc_over_Vt"] - model), "<=", 0.1)

    ctx.table("T-SEED-1", f"Derived results of the seed scene ({ctx.tier} tier, "
              f"{sim.grid.x.n} x {sim.grid.y.n} cells)",
              ["quantity", "value", "model / note"],
              [["St (= Re)", St, f"target {scene.fluid.target_stokes}"],
               ["V_t (m/s)", res["V_t"], "plateau" if res.get("plateau") else "peak speed"],
               ["V_c / V_t", res["Vc_over_Vt"], f"1 - St_c/St = {model:.4f}; finite start "
                                                f"gap R: {finite:.4f}"],
               ["-V_r / V_c", res["minus_Vr_over_Vc"], "lubrication during contact"],
               ["e = -V_r / V_t", res["e"], f"e_RB = {model:.4f}"],
               ["t_c (s)", res["t_c"], f"alpha T_H = {scene.contact.alpha * res['T_H']:.4g}"],
               ["t_c V_t / D", res["tc_Vt_over_D"], ""],
               ["min gap / R", res["min_gap_over_R"], f"cut-off eta = {eta}"],
               ["steps", res["steps"], ""],
               ["wall time (s)", wall, f"CPU {cpu:.1f} s"]])
    box = T["ibm_box_solves"]
    other = cpu - fd - T["hook"]
    ctx.table("T-SEED-2", "Where a step's time goes (CPU time of the process, whole run)",
              ["part", "seconds", "per step (ms)", "share"],
              [[name, sec, 1e3 * sec / res["steps"], sec / cpu] for name, sec in
               (("global elliptic solves (fast diagonalization, 3 per step)", fd),
                ("immersed boundary: banded Cholesky of its box (u and v)", box),
                ("immersed boundary: fractions, assembly, force", T["hook"] - box),
                ("everything else (predictor with advection, projection, body, driver)",
                 other))])
    ctx.note(f"The immersed boundary's box solve is itself an elliptic solve (the implicit "
             f"viscous operator blended with the solid fractions): counted with the global "
             f"solves, elliptic work is {100 * (fd + box) / cpu:.0f} % of the run's CPU time "
             f"(step / elliptic = {cpu / (fd + box):.2f}, imports and setup included); the "
             f"global solves alone {100 * fd / cpu:.0f} %.")

    ser = sim.series_arrays()
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    ax[0].plot(ser["t"], ser["y"] / R)
    ax[0].set(xlabel="t (s)", ylabel="y_p / R", title="position")
    ax[1].plot(ser["t"], ser["v"])
    ax[1].axhline(res["V_t"], ls=":", c="k", label="V_t")
    ax[1].set(xlabel="t (s)", ylabel="V (m/s)", title="velocity")
    ax[1].legend()
    t_on = res["t_onset"]
    near = ser["t"] > t_on - 40 * res["t_c"]
    ax[2].plot(ser["t"][near] - t_on, ser["gap"][near] / R)
    ax[2].axhline(eta, ls="--", c="r", label="cut-off eta R")
    ax[2].set(xlabel="t - t_onset (s)", ylabel="gap / R", title="gap near contact")
    ax[2].legend()
    fig.tight_layout()
    ctx.figure("seed-rebound-series", fig)
    ctx.note("Snapshots (vorticity; the half domain shown with its mirror image): "
             + ", ".join(shots) if shots else "no snapshot rendered")
    if not math.isfinite(res["e"]):
        ctx.note("e is not finite: the run did not complete a contact")
