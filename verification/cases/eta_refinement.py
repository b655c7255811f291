"""Case ``eta-refinement``: the critical Stokes number scales as ``eta^(-1/2)``.

Problem. The seed's rebound scene (disc R = 1 mm, rho_p/rho_f = 8, alpha = 1) at cut-off
lengths ``eta`` in {0.1, 0.05, 0.02, 0.01, 0.005}. The grid follows eta: the rebound grid's
``gap_cells`` is fixed (quick tier 10, full tier 20, the seed's value), so the wall-normal
spacing is ``eta R / gap_cells`` and the lubrication film at contact onset is resolved by the
same number of cells at every eta. Per eta, a few runs at fixed ratios St/St_c (St_c the
seed's model value): one below the threshold and the others above (an alpha = 1 run is
added below, then above, when the planned points do not bracket the threshold).

Reference. The seed's [Stc] ``St_c = gamma eta^(-1/2)``, ``gamma = 8/(3 sqrt 2) = 1.886``
for the disc (from [Vc_Vt], the lubrication-only approach); the exact leading-order ODE
from ``zeta0 = R`` has its threshold at ``St_c (1 - sqrt eta)``.

Measurement. St_c per eta by least squares in St_c of ``V_c/V_t = 1 - St_c/St`` over the
rebounds above the bracket (the headline: [Stc] is a statement about the approach, and
``V_c/V_t`` does not carry the contact's damping, whose ``lambda ~ eta^(-3/2)`` grows fast
as eta falls); the same fit of ``e`` (``e_RB``) and the bracket from the rebound flags are
reported. Then ``St_c = A eta^b`` by least squares in log-log
(``verification.rebound_study.fit_power_law``).

Check: ``st_c_exponent`` (b of the V_c/V_t estimates) in [-0.6, -0.4]. Reported:
``st_c_prefactor`` (A, against 1.886), the exponents of the e_RB-fit and bracket-midpoint
estimates, per eta the estimates and their ratio to the model.

Table T-ETA-1 (and T-ETA-2, every run); figure ``eta_refinement`` (log-log St_c against
eta with the fit and the seed's ``8/(3 sqrt 2) eta^(-1/2)``).
"""

from __future__ import annotations

import math

import numpy as np

from theory import ode as O
from theory import seed as M
from verification import rebound_study as RS
from verification.case import register

ETAS = [0.1, 0.05, 0.02, 0.01, 0.005]

PARAMS = {
    # ratios shared with rebound-st-sweep's eta = 0.01 and 0.1 curves: those runs are cached
    "quick": {"base": "quick", "etas": ETAS, "ratios": [0.6, 1.25, 2.5]},
    "full": {"base": "full", "etas": ETAS,
             "ratios": [0.6, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0, 2.5]},
}
EXPONENT_RANGE = (-0.6, -0.4)


@register("eta-refinement", title="Critical Stokes number against the cut-off eta",
          reference="Seed: St_c = 8/(3 sqrt 2) eta^-1/2 (eqs. Vc_Vt, Stc)",
          params=PARAMS, headline="st_c_exponent",
          tolerances={"st_c_exponent": 0.02, "st_c_prefactor": 0.05, **RS.COST_TOLERANCES})
def run(ctx):
    p = ctx.params
    base = RS.base_scene(p["base"])
    curves = [{"eta": eta, "alpha": 1.0, "ratios": p["ratios"]} for eta in p["etas"]]
    runs = RS.run_curves(base, curves, ctx, bracket_etas=p["etas"], desc="eta-refinement")
    ok = [r for r in runs if r.ok]
    bad = [r for r in runs if not r.ok]

    rows, est = [], {}
    for eta in p["etas"]:
        s = RS.estimate_stc(ok, eta)
        est[eta] = s
        sc = RS.st_scene(base, s.model, eta, 1.0)
        from core.scene import grid_shape

        nx, ny = grid_shape(sc)
        n_runs = sum(1 for r in runs if math.isclose(r.eta, eta))
        rows.append([eta, sc.grid.gap_cells, eta / sc.grid.gap_cells, f"{nx} x {ny}", n_runs,
                     s.bracket.lo, s.bracket.hi, s.vc_fit.st_c, s.vc_fit.stderr, s.vc_fit.rms,
                     s.e_fit.st_c, s.model, s.vc_fit.st_c / s.model, s.finite_gap_threshold])
        tag = f"{eta:g}".replace(".", "")
        ctx.metric(f"st_c_eta{tag}", s.vc_fit.st_c)
        ctx.metric(f"st_c_eta{tag}_e_fit", s.e_fit.st_c)
        ctx.metric(f"st_c_over_model_eta{tag}", s.vc_fit.st_c / s.model)
    ctx.table("T-ETA-1", "Critical Stokes number per cut-off eta (alpha = 1): bracket from "
              "the rebound flags, least squares of V_c/V_t = 1 - St_c/St (headline) and of "
              "e = 1 - St_c/St over the rebounds above the bracket; the seed's model and the "
              "ODE threshold from zeta0 = R",
              ["eta", "gap cells", "wall spacing / R", "grid", "runs", "no rebound at St <=",
               "rebound at St >=", "St_c (V_c/V_t fit)", "stderr", "rms residual",
               "St_c (e_RB fit)", "St_c model", "fit / model", "ODE threshold"], rows)
    ctx.table("T-ETA-2", "Every run of the eta study", RS.RUN_COLUMNS,
              [RS.run_row(r) for r in RS.runs_table_sorted(runs)])

    etas = np.array(p["etas"], dtype=float)
    fits = {
        "vc": RS.fit_power_law(etas, [est[e].vc_fit.st_c for e in etas]),
        "e": RS.fit_power_law(etas, [est[e].e_fit.st_c for e in etas]),
        "bracket": RS.fit_power_law(etas, [est[e].bracket.mid for e in etas]),
        # the same fit of the exact leading-order ODE's threshold from zeta0 = R
        "ode": RS.fit_power_law(etas, [est[e].finite_gap_threshold for e in etas]),
    }
    f = fits["vc"]
    ctx.metric("st_c_exponent", f.b)
    ctx.metric("st_c_prefactor", f.A)
    ctx.metric("st_c_exponent_stderr", f.stderr_b)
    ctx.metric("st_c_fit_r_squared", f.r_squared)
    ctx.metric("st_c_points", f.n)
    ctx.metric("st_c_exponent_e_fit", fits["e"].b)
    ctx.metric("st_c_prefactor_e_fit", fits["e"].A)
    ctx.metric("st_c_exponent_bracket_mid", fits["bracket"].b)
    ctx.metric("st_c_prefactor_bracket_mid", fits["bracket"].A)
    ctx.metric("st_c_exponent_finite_start_ode", fits["ode"].b)
    ctx.metric("st_c_prefactor_finite_start_ode", fits["ode"].A)
    lo, hi = EXPONENT_RANGE
    ctx.check_true("st_c_exponent", math.isfinite(f.b) and lo <= f.b <= hi and f.n >= 3,
                   f"st_c_exponent = {f.b:.4g} (from {f.n} eta values) in [{lo:g}, {hi:g}]")

    cost = RS.cost_summary(runs)
    for k in ("n", "n_ran", "cpu_sum", "cpu_mean", "cpu_max"):
        ctx.metric(f"runs_{k}", cost[k])
    ctx.note(
        f"St_c = A eta^b fitted over {f.n} eta values: from V_c/V_t, b = {f.b:.4f} "
        f"(stderr {f.stderr_b:.2g}, R^2 {f.r_squared:.4f}), A = {f.A:.4g} against the seed's "
        f"-1/2 and {M.GAMMA_DISC:.4g}; from the e_RB fits b = {fits['e'].b:.4f}, A = "
        f"{fits['e'].A:.4g}; from the bracket midpoints b = {fits['bracket'].b:.4f}. Per eta, "
        "St_c(V_c fit)/model: " + ", ".join(
            f"{e:g}: {est[e].vc_fit.st_c / est[e].model:.3f}" for e in p["etas"])
        + "; St_c(V_c fit)/ODE threshold St_c (1 - sqrt eta): " + ", ".join(
            f"{e:g}: {est[e].vc_fit.st_c / est[e].finite_gap_threshold:.3f}" for e in p["etas"])
        + f". The seed's closed form drops the finite start of the lubrication integral; the "
        f"exact leading-order ODE from zeta0 = R has the threshold St_c (1 - sqrt eta), whose "
        f"power-law fit over the same eta values is {fits['ode'].A:.4g} eta^{fits['ode'].b:.4f}"
        ": the DNS exponent lies between the seed's -1/2 and that. The e fit lies above the "
        "V_c fit by the contact's damping, which grows as eta falls (lambda ~ eta^-3/2), so "
        "its exponent is steeper.")
    ctx.note(f"Cost: {cost['n']} runs ({cost['n_ran']} ran now), {cost['cpu_sum']:.0f} s CPU "
             f"in total, {cost['cpu_mean']:.1f} s per run (max {cost['cpu_max']:.1f} s).")
    if bad:
        ctx.note(f"{len(bad)} run(s) failed and are left out: " + "; ".join(
            f"eta {r.eta:g}, target St {r.target_st:g}: {r.status} ({r.message[:120]})"
            for r in bad))
    _figure(ctx, etas, est, fits)


def _figure(ctx, etas, est, fits):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    x = np.geomspace(etas.min() / 1.5, etas.max() * 1.5, 100)
    ax.plot(x, M.critical_stokes(x), "k-", label="seed: 8/(3 sqrt 2) eta^-1/2")
    ax.plot(x, [O.critical_stokes_effective(e, 1.0) for e in x], "k--", lw=0.8,
            label="ODE threshold from zeta0 = R")
    lo = np.array([est[e].bracket.lo for e in etas])
    hi = np.array([est[e].bracket.hi for e in etas])
    mid = np.array([est[e].bracket.mid for e in etas])
    good = np.isfinite(lo) & np.isfinite(hi)
    ax.errorbar(etas[good] * 1.04, mid[good], yerr=[mid[good] - lo[good], hi[good] - mid[good]],
                fmt="none", ecolor="0.5", capsize=3, label="bracket (no rebound / rebound)")
    vc = np.array([est[e].vc_fit.st_c for e in etas])
    ef = np.array([est[e].e_fit.st_c for e in etas])
    ax.plot(etas, vc, "o", color="tab:blue", label="DNS, V_c/V_t fit")
    ax.plot(etas, ef, "s", mfc="none", color="tab:red", label="DNS, e_RB fit")
    for key, col, ls in (("vc", "tab:blue", "-"), ("e", "tab:red", ":")):
        f = fits[key]
        if math.isfinite(f.b):
            ax.plot(x, f(x), ls, color=col, lw=1,
                    label=f"fit {f.A:.3g} eta^{f.b:.3f} ({'V_c' if key == 'vc' else 'e'})")
    ax.set(xscale="log", yscale="log", xlabel="eta", ylabel="St_c",
           title="critical Stokes number against the cut-off")
    RS.plain_log_ticks(ax, "xy")
    ax.legend(fontsize=7)
    ctx.figure("eta_refinement", fig)
