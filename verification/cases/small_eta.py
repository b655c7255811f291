"""Case ``small-eta``: the critical Stokes number down to the experiments' cut-off, with the
sub-grid film correction (issue 17, item 4), and the seed's Fig. 11 at that cut-off.

Problem. The seed's rebound scene (disc R = 1 mm, rho_p/rho_f = 8) on the coarse grid of a
corrected rebound (``verification.rebound_study.corrected_scene``: ``[grid] wall_band =
false``, the ``[lubrication]`` defaults; quick tier 15 cells per diameter on the quick
scene, full tier 30 on the seed's scene) at cut-off lengths ``eta`` down to 1e-4 (quick:
1e-2, 3e-3, 1e-3, 6.3e-4; full adds 3e-4 and 1e-4). ``eta = 6.3e-4`` is the seed's
experimental ``St_c = 75`` through [Stc]. Resolving the film there would need cells of
``eta R / 20 = 3e-5 R``; the corrected grid's near-wall cell is ``2R/cpd``, 1000-2000 times
wider.

The contact. The spring acts below the cut-off ``eta R``; its dry overlap
``V_c alpha T_H / pi`` must stay below ``eta R`` or the disc reaches the wall (the run
stops, ``wall-reached``). At ``alpha = 1`` it does not below ``eta ~ 1e-3``, so the St_c
runs take ``alpha = min(1, f pi eta R / (V_c T_H(V_c)))`` with ``f = 0.5`` (half the cut-off)
and ``V_c`` the seed's estimate ``V_t max(1 - St_c/St, 0.05)`` (V_t: the scene's drag
estimate): a contact stiff enough for the cut-off; St_c is a statement about the approach
(``V_c/V_t``), which the stiffness does not enter. The Fig. 11 runs fix ``alpha`` per curve
(two stiffnesses, both within the cut-off over the curve's St range).

Reference. The seed's [Stc] ``St_c = 8/(3 sqrt 2) eta^(-1/2)`` (the disc), joined to
``eta-refinement``'s resolved points (``eta`` 0.1 to 0.005, the same tier's runs, read from
the sweep cache): the exponent over the joined ``eta`` range (three decades in the full
tier). Fig. 11 a/c of the seed: ``e`` against ``St/St_c`` with [e_model1], [e_model2]
(``theory.seed.e_mC1``, ``e_mC2``: the seed's fits of its experiments' contact times,
``t_C1 V_t/D = (6 +- 3) 1e-2`` and ``t_C2 V_t/D = (8 +- 4) 1e-3 sqrt(St/St_c - 1)``, with its
``gamma = 2``, ``S_tilde = 2``, ``St_c = 75``), and [modelrestitution] ``e_mC`` for the disc
(``gamma = 8/(3 sqrt 2)``, ``S_tilde = pi/4``) with each run's measured contact time: the
seed's model of the same simulation.

Measurement. St_c per eta by least squares of ``V_c/V_t = 1 - St_c/St`` over the rebounds
above the bracket (``verification.rebound_study.estimate_stc``, as ``eta-refinement``);
``St_c = A eta^b`` by least squares in log-log over the resolved points (eta >= 0.005) and
the corrected ones below them.

Checks.

* ``st_c_exponent``: ``b`` of the joined fit in [-0.6, -0.4] (issue 17's criterion);
  reported: ``A`` against 1.886, the corrected points' own fit, and at ``eta = 0.01`` (both
  grids) the corrected St_c over the resolved one.
* ``cpu_per_rebound_eta6p3e-4``: the largest CPU time of one corrected rebound at
  ``eta = 6.3e-4`` (every run of that eta; each runs alone in a one-worker process),
  ``<= 60 s`` ("one corrected rebound at eta = 6.3e-4 takes under a minute on one core").

Reported for Fig. 11: per stiffness, ``max |e - e_mC|`` (the disc's model with the measured
contact time) and the share of the rebounds inside the e_mC1 and e_mC2 bands; and the dry
overlap that the seed's fitted contact times would need, ``V_c t_c / pi`` over ``eta R``: the
spring below the cut-off cannot last as long as the experiments' contacts did (they deform
the solid, which the cut-off model does not), so the DNS takes stiffer springs and the
bands are drawn as the seed draws them, against the experiments.

Tables T-SETA-1 (St_c per eta), T-SETA-2 (Fig. 11 runs), T-SETA-3 (every corrected run);
figures ``small_eta_stc`` (log-log St_c against eta) and ``small_eta_fig11``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from core.contact import hertz_time
from theory import seed as M
from verification import rebound_study as RS
from verification.case import register
from verification.cases import eta_refinement as ER

EXPERIMENTS_ETA = 6.3e-4  # [Stc] at the seed's experimental St_c = 75
_FIG11 = {"eta": EXPERIMENTS_ETA, "alphas": [0.1, 0.4],
          "ratios": [1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0]}
PARAMS = {
    "quick": {"base": "quick", "cells_per_diameter": 15.0,
              "etas": [1e-2, 3e-3, 1e-3, EXPERIMENTS_ETA],
              "ratios": [0.6, 1.25, 2.5, 6.0], "overlap_fraction": 0.5, "fig11": _FIG11,
              "cpu_limit_s": 60.0},
    "full": {"base": "full", "cells_per_diameter": 30.0,
             "etas": [1e-2, 3e-3, 1e-3, EXPERIMENTS_ETA, 3e-4, 1e-4],
             "ratios": [0.6, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0, 2.5, 6.0],
             "overlap_fraction": 0.5, "fig11": _FIG11, "cpu_limit_s": 60.0},
}
RESOLVED_MIN_ETA = 0.005  # below it the resolved grid is out of reach: the corrected points


def contact_alpha(scene: Any, st_over_stc: float, fraction: float) -> float:
    """``alpha`` whose dry overlap ``V_c alpha T_H / pi`` is ``fraction`` of ``eta R`` at the
    seed's estimate of ``V_c`` (``V_t max(1 - St_c/St, 0.05)``), at most 1."""
    R = scene.body.radius
    vc = scene.estimated_terminal_velocity * max(1.0 - 1.0 / st_over_stc, 0.05)
    t_h = hertz_time(scene.body.density * math.pi * R * R, scene.contact.youngs_modulus, R, vc)
    return min(1.0, fraction * math.pi * scene.contact.eta * R / (vc * float(t_h)))


def _tag(eta: float) -> str:
    """``6.3e-4`` -> ``6p3e-4`` (metric names carry no dots)."""
    mantissa, exponent = f"{eta:.1e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.').replace('.', 'p')}e{int(exponent)}"


@register(
    "small-eta",
    title="Critical Stokes number down to eta = 1e-4 with the sub-grid film correction, and "
          "the seed's Fig. 11 at the experiments' cut-off",
    reference="Seed: St_c = 8/(3 sqrt 2) eta^-1/2 (eqs. Vc_Vt, Stc); seed Fig. 11 a/c with "
              "e_mC1, e_mC2 (eqs. e_model1, e_model2); eta-refinement's resolved points",
    params=PARAMS,
    headline="st_c_exponent",
    tolerances={"st_c_exponent": 0.02, "st_c_prefactor": 0.05, **RS.COST_TOLERANCES},
    timings=("cpu_per_rebound_eta6p3e-4",),
)
def run(ctx):
    p = ctx.params
    base = RS.base_scene(p["base"])
    cpd, frac = float(p["cells_per_diameter"]), float(p["overlap_fraction"])
    scenes = []
    for eta in p["etas"]:
        st_c = float(M.critical_stokes(eta))
        for k in p["ratios"]:
            point = RS.st_scene(base, k * st_c, eta, 1.0)
            scenes.append(RS.corrected_scene(RS.st_scene(base, k * st_c, eta,
                                                contact_alpha(point, k, frac)), cpd))
    f11 = p["fig11"]
    st_c11 = float(M.critical_stokes(f11["eta"]))
    fig_scenes = [RS.corrected_scene(RS.st_scene(base, k * st_c11, f11["eta"], a), cpd)
                  for a in f11["alphas"] for k in f11["ratios"]]
    runs = RS.runs_of(scenes + fig_scenes, ctx, "small-eta")
    stc_runs, fig_runs = runs[:len(scenes)], runs[len(scenes):]
    bad = [r for r in runs if not r.ok]
    if bad:
        raise RuntimeError("small-eta: runs without a physical result: " + "; ".join(
            f"eta {r.eta:g}, alpha {r.alpha:.3g}, target St {r.target_st:g}: "
            f"{r.status_text} ({r.message[:100]})" for r in bad))
    resolved = _resolved_runs(ctx)
    est, fit = _stc_table(ctx, p, stc_runs, resolved)
    _cpu(ctx, p, runs)
    _fig11(ctx, f11, fig_runs, st_c11)
    ctx.table("T-SETA-3", f"Every corrected run ({cpd:g} cells per diameter, [grid] "
              "wall_band = false, [lubrication] defaults)", RS.RUN_COLUMNS,
              [RS.run_row(r) for r in RS.runs_table_sorted(runs)])
    cost = RS.cost_summary(runs)
    for k in ("n", "n_ran", "cpu_sum", "cpu_mean", "cpu_max"):
        ctx.metric(f"runs_{k}", cost[k])
    ctx.note(f"Cost of the corrected runs: {cost['n']} rebounds ({cost['n_ran']} ran now), "
             f"{cost['cpu_sum']:.0f} s CPU in total, {cost['cpu_mean']:.1f} s per rebound "
             f"(max {cost['cpu_max']:.1f} s).")
    _stc_figure(ctx, est, fit)


def _resolved_runs(ctx) -> list[RS.Run]:
    """``eta-refinement``'s runs of this tier (its scenes, so the sweep cache serves them)."""
    q = ER.PARAMS[ctx.tier]
    base = RS.base_scene(q["base"])
    curves = [{"eta": eta, "alpha": 1.0, "ratios": q["ratios"]} for eta in q["etas"]]
    return RS.run_curves(base, curves, ctx, bracket_etas=q["etas"],
                         desc="small-eta (eta-refinement's resolved runs)")


def joined_estimates(est: dict[tuple[str, float], Any]) -> dict[float, Any]:
    """One estimate per eta for the joined fit: the resolved grid's at ``eta >=
    RESOLVED_MIN_ETA`` and the corrected grid's below it (at an eta both ran, 0.01, the
    resolved one: the reference; a resolved run below the limit is not used)."""
    return {eta: s for (kind, eta), s in est.items()
            if (kind == "resolved") == (eta >= RESOLVED_MIN_ETA)}


def _stc_table(ctx, p, stc_runs, resolved
               ) -> tuple[dict[tuple[str, float], RS.StcEstimate], RS.PowerFit]:
    est: dict[tuple[str, float], RS.StcEstimate] = {}
    rows = []
    for kind, runs, etas in (("resolved", resolved, ER.PARAMS[ctx.tier]["etas"]),
                             ("corrected", stc_runs, p["etas"])):
        for eta in etas:
            s = RS.estimate_stc([r for r in runs if r.ok], float(eta))
            est[(kind, float(eta))] = s
            alphas = [r.alpha for r in runs if math.isclose(r.eta, eta)]
            rows.append([kind, eta, len(alphas), min(alphas), max(alphas), s.bracket.lo,
                         s.bracket.hi, s.vc_fit.st_c, s.vc_fit.stderr, s.vc_fit.n, s.model,
                         s.vc_fit.st_c / s.model, s.finite_gap_threshold])
            if kind == "corrected":
                ctx.metric(f"st_c_eta{_tag(eta)}", s.vc_fit.st_c)
                ctx.metric(f"st_c_over_model_eta{_tag(eta)}", s.vc_fit.st_c / s.model)
    ctx.table("T-SETA-1", "Critical Stokes number per cut-off eta: least squares of V_c/V_t "
              "= 1 - St_c/St over the rebounds above the bracket; resolved (eta-refinement's "
              "runs) and corrected (this case's); the seed's model 8/(3 sqrt 2) eta^-1/2 and "
              "the leading-order ODE's threshold from zeta0 = R",
              ["grid", "eta", "runs", "alpha min", "alpha max", "no rebound at St <=",
               "rebound at St >=", "St_c (V_c/V_t fit)", "stderr", "points", "St_c model",
               "fit / model", "ODE threshold"], rows)
    joined = joined_estimates(est)
    etas = sorted(joined, reverse=True)
    fit = RS.fit_power_law(etas, [joined[e].vc_fit.st_c for e in etas])
    own = RS.fit_power_law(p["etas"], [est[("corrected", float(e))].vc_fit.st_c
                                       for e in p["etas"]])
    ctx.metric("st_c_exponent", fit.b)
    ctx.metric("st_c_prefactor", fit.A)
    ctx.metric("st_c_exponent_stderr", fit.stderr_b)
    ctx.metric("st_c_fit_r_squared", fit.r_squared)
    ctx.metric("st_c_points", fit.n)
    ctx.metric("st_c_decades", math.log10(max(etas) / min(etas)))
    ctx.metric("st_c_exponent_corrected_only", own.b)
    ctx.metric("st_c_prefactor_corrected_only", own.A)
    junction = est[("corrected", 0.01)].vc_fit.st_c / est[("resolved", 0.01)].vc_fit.st_c \
        if ("corrected", 0.01) in est and ("resolved", 0.01) in est else math.nan
    ctx.metric("st_c_corrected_over_resolved_eta001", junction)
    lo, hi = ER.EXPONENT_RANGE
    ctx.check_true("st_c_exponent", math.isfinite(fit.b) and lo <= fit.b <= hi and fit.n >= 3,
                   f"st_c_exponent = {fit.b:.4g} (from {fit.n} eta values, "
                   f"{min(etas):g} to {max(etas):g}) in [{lo:g}, {hi:g}]")
    ctx.note(f"St_c = A eta^b over {fit.n} eta values from {max(etas):g} to {min(etas):g} "
             f"(resolved down to {RESOLVED_MIN_ETA:g}, corrected below): b = {fit.b:.4f} "
             f"(stderr {fit.stderr_b:.2g}, R^2 {fit.r_squared:.4f}), A = {fit.A:.4g} against "
             f"the seed's -1/2 and {M.GAMMA_DISC:.4g}. The corrected points alone: b = "
             f"{own.b:.4f}, A = {own.A:.4g}. At eta = 0.01, where both grids ran, the "
             f"corrected St_c is {junction:.4f} times the resolved one.")
    return est, fit


def _cpu(ctx, p, runs) -> None:
    at = [r.cpu_time_s for r in runs if math.isclose(r.eta, EXPERIMENTS_ETA)]
    worst = max(at)
    ctx.timing("cpu_per_rebound_eta6p3e-4", worst)
    ctx.check("cpu_per_rebound_eta6p3e-4", worst, "<=", float(p["cpu_limit_s"]))
    ctx.note(f"At eta = {EXPERIMENTS_ETA:g}: {len(at)} corrected rebounds, CPU {min(at):.1f} "
             f"to {worst:.1f} s each (median {float(np.median(at)):.1f} s), each run alone "
             "in a one-worker process; the machine is named in the report's header.")


def _fig11(ctx, f11, fig_runs, st_c) -> None:
    rows = []
    for a in f11["alphas"]:
        mine = [r for r in fig_runs if math.isclose(r.alpha, a)]
        dev, in1, in2, n = [], 0, 0, 0
        for r in mine:
            x = r.St / st_c
            e = r.e if r.rebounded else 0.0
            model = float(M.e_mC(r.St, st_c, r.tc_Vt_over_D)) if r.rebounded else math.nan
            c1, lo1, hi1 = (float(v) for v in M.e_mC1(x * M.ST_C_SEED_EXPERIMENTS))
            c2, lo2, hi2 = (float(v) for v in M.e_mC2(x * M.ST_C_SEED_EXPERIMENTS))
            if r.rebounded:
                n += 1
                dev.append(abs(e - model))
                in1 += lo1 <= e <= hi1
                in2 += lo2 <= e <= hi2
            rows.append([a, r.St, x, e, r.Vc_over_Vt, r.minus_Vr_over_Vc, r.tc_Vt_over_D,
                         model, c1, lo1, hi1, c2, lo2, hi2])
        tag = f"alpha{a:g}".replace(".", "")
        ctx.metric(f"fig11_max_abs_de_emc_{tag}", max(dev) if dev else math.nan)
        ctx.metric(f"fig11_share_in_emc1_band_{tag}", in1 / n if n else math.nan)
        ctx.metric(f"fig11_share_in_emc2_band_{tag}", in2 / n if n else math.nan)
    ctx.table("T-SETA-2", f"The seed's Fig. 11 a/c at eta = {f11['eta']:g}: e against "
              f"St/St_c (St_c = {st_c:.4g}, the disc's [Stc]) for two spring stiffnesses; "
              "e_mC: the disc's [modelrestitution] with the run's measured contact time; "
              "e_mC1, e_mC2: the seed's bands (its experiments' contact-time fits, gamma = 2, "
              "S_tilde = 2, St_c = 75) at the same St/St_c",
              ["alpha", "St", "St/St_c", "e", "V_c/V_t", "-V_r/V_c", "t_c V_t/D", "e_mC",
               "e_mC1", "e_mC1 low", "e_mC1 high", "e_mC2", "e_mC2 low", "e_mC2 high"], rows)
    reb = [r for r in fig_runs if r.rebounded]
    if reb:
        vc = float(np.median([r.Vc_over_Vt for r in reb]))
        eta = float(f11["eta"])
        x = float(np.median([r.St / st_c for r in reb]))
        tc1 = M.TC1_CENTRAL
        tc2 = M.TC2_CENTRAL * math.sqrt(max(x - 1.0, 0.0))
        # dry overlap V_c t_c / pi of a spring lasting t_c, over eta R: (V_c/V_t)(t_c V_t/D)
        # (2R) / (pi eta R)
        need1, need2 = (vc * tc * 2.0 / (math.pi * eta) for tc in (tc1, tc2))
        ctx.metric("seed_tc1_overlap_over_eta_R", need1)
        ctx.metric("seed_tc2_overlap_over_eta_R", need2)
        got = max(r.tc_Vt_over_D for r in reb)
        ctx.note(f"Fig. 11 contact times: the DNS's springs last t_c V_t/D <= {got:.2g}. A "
                 f"spring lasting the seed's fitted t_C1 V_t/D = {tc1:g} (t_C2 V_t/D = "
                 f"{tc2:.2g} at St/St_c = {x:.3g}) would overlap {need1:.3g} ({need2:.3g}) "
                 f"times eta R at V_c/V_t = {vc:.3f}: it would carry the disc through the "
                 "wall. The experiments' contacts deform the solid, which the cut-off spring "
                 "does not model; so the seed's bands are drawn against its experiments' fits "
                 "and e_mC with the DNS's own contact time is the model of these runs.")
    _fig11_figure(ctx, f11, fig_runs, st_c)


def _stc_figure(ctx, est, fit) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    for kind, m in (("resolved", "o"), ("corrected", "s")):
        pts = sorted((eta, s.vc_fit.st_c) for (k, eta), s in est.items() if k == kind)
        ax.plot([a for a, _ in pts], [b for _, b in pts], m, label=f"DNS, {kind} film")
    etas = np.logspace(-4.2, -0.9, 50)
    ax.plot(etas, M.critical_stokes(etas), "k--", label="seed: 8/(3 sqrt 2) eta^-1/2")
    if math.isfinite(fit.b):
        ax.plot(etas, fit(etas), "-", color="tab:red", lw=0.8,
                label=f"fit: {fit.A:.3g} eta^{fit.b:.3f}")
    ax.axvline(EXPERIMENTS_ETA, color="0.6", lw=0.8, label="the experiments' St_c = 75")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("eta")
    ax.set_ylabel("St_c (V_c/V_t fit)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ctx.figure("small_eta_stc", fig)


def _fig11_figure(ctx, f11, fig_runs, st_c) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 5.0), sharey=True)
    x = np.linspace(1.0, max(f11["ratios"]) * 1.1, 200)
    for ax, (name, fn) in zip(axes, (("e_mC1", M.e_mC1), ("e_mC2", M.e_mC2)), strict=True):
        c, lo, hi = fn(x * M.ST_C_SEED_EXPERIMENTS)
        ax.fill_between(x, lo, hi, color="0.85", label="the seed's model's band")
        ax.plot(x, c, color="0.4", label="the seed's model (its experiments' contact times)")
        ax.plot(x, M.e_RB(x * st_c, st_c), "k:", label="e_RB = 1 - St_c/St")
        for a, m, col in zip(f11["alphas"], ("o", "s"), ("tab:blue", "tab:green"),
                             strict=False):
            mine = sorted((r for r in fig_runs if math.isclose(r.alpha, a)),
                          key=lambda r: r.St)
            ax.plot([r.St / st_c for r in mine], [r.e if r.rebounded else 0.0 for r in mine],
                    m, color=col, label=f"DNS, alpha = {a:g}")
            reb = [r for r in mine if r.rebounded]
            ax.plot([r.St / st_c for r in reb],
                    [float(M.e_mC(r.St, st_c, r.tc_Vt_over_D)) for r in reb], "--",
                    color=col, lw=0.8, label=f"e_mC of the disc with the DNS's t_c, alpha = {a:g}")
        ax.set_xlabel("St/St_c")
        ax.set_title(f"eta = {f11['eta']:g}, against the seed's {name}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("e")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.subplots_adjust(bottom=0.27)
    ctx.figure("small_eta_fig11", fig)
