"""Case ``lubrication-ode``: the seed's closed form ``V_c/V_t = 1 - St_c/St`` against the
lubrication ODE it is derived from, and the seed's restitution models against the
lubrication/spring ODE.

Reference. The seed's eqs. motion and Flub, ``m* dV/dt = -(6/sqrt 2) pi mu (R/zeta)^(3/2) V``,
integrated from ``V = V_t`` at ``zeta0`` to ``zeta = eta R`` (appendix "Calculation of the
collision-to-terminal velocity ratio"), give exactly

    V_c/V_t = 1 - (St_c/St) (1 - sqrt(eta R/zeta0)),   St_c = 8/(3 sqrt 2) eta^(-1/2),

so the seed's ``1 - St_c/St`` [Vc_Vt] is the ``zeta0 -> infinity`` limit, and at the seed's
starting point ``zeta0 = R`` it drops ``(St_c/St) sqrt(eta)``: the deviation is largest,
``sqrt(eta)``, at ``St = St_c``. Acceptance: ``max_abs_error <= sqrt(eta) + 1e-8`` (the
dropped term plus the ODE's integration tolerance), and the ODE must reproduce the exact
finite-gap formula to 1e-8 (both integrations: in ``ln zeta`` and in time with events).
The exact Stokes force of Jeffrey & Onishi (1981) replaces the leading term in a second set
of runs; it is larger everywhere (by ``1 + (21/20) zeta/R + ...``), and its integral grows
without bound with ``zeta0`` (2D Stokes drag): how much the starting gap matters is measured.

Contact. With the contact phase, the ODE (frozen lubrication at ``zeta = eta R``, spring
``k_n`` from the seed's Hertz rule at the ODE's own ``V_c``) is compared with the seed's
[e_general] ``e = (1 - St_c/St) exp(-lambda tau/2m*)``, ``tau = pi sqrt(m*/k_n)``, for
``alpha`` in {1, 4, 7, 10} in the scene: rho_p/rho_f = 8, R = 1 mm, rho_f = 1000 kg/m^3,
E = 3 GPa (PVC), eta = 0.01, V_t = 0.3 m/s, St varied through ``mu = rho* D V_t/(9 St)``.
The figure of the seed's model curves (e_RB, e_Iz, e_mC1, e_mC2 with bands, St_c = 75,
gamma = 2) is drawn from ``theory.seed``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from core.contact import hertz_time, spring_stiffness
from theory import lubrication as L
from theory import ode as O
from theory import seed as M
from verification.case import register

SCENE = dict(radius=1e-3, rho_p=8000.0, rho_f=1000.0, v_t=0.3, youngs_modulus=3e9)
ODE_TOL = 1e-8  # solve_ivp rtol = 1e-10 on an O(1) quadrature: a few 1e-10 reached

PARAMS = {
    "quick": {"eta": 0.01, "n_st": 25, "zeta0": [1.0, 2.0, 5.0, 10.0],
              "eta_scaling": [0.1, 0.01, 1e-3, 1e-4], "alpha": [1.0, 4.0, 7.0, 10.0],
              "n_st_e": 14, "st_max_e": 500.0, "table_st_over": [1.0, 1.1, 1.25, 1.5, 2.0,
                                                                  3.0, 5.0, 10.0, 20.0, 50.0]},
    "full": {"eta": 0.01, "n_st": 201, "zeta0": [1.0, 2.0, 5.0, 10.0, 100.0],
             "eta_scaling": [0.1, 0.03, 0.01, 3e-3, 1e-3, 1e-4, 1e-5],
             "alpha": [1.0, 4.0, 7.0, 10.0], "n_st_e": 60, "st_max_e": 500.0,
             "table_st_over": [1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0,
                               50.0]},
}


def _vc(St, eta, zeta0=1.0, lubrication="leading", approach="zeta"):
    return np.array([O.solve(O.ReboundProblem(St=s, eta=eta, zeta0=zeta0,
                                              lubrication=lubrication),
                             approach=approach).Vc_over_Vt for s in np.atleast_1d(St)])


# --------------------------------------------------------------------------- approach

def _approach_study(ctx, p):
    eta = p["eta"]
    St_c = float(M.critical_stokes(eta))
    st_over = np.geomspace(1.0, 50.0, p["n_st"])
    St = st_over * St_c
    closed = M.vc_over_vt(St, St_c)

    ode_R = _vc(St, eta)  # the metric's ODE: leading order, zeta0 = R
    ode_R_time = _vc(St, eta, approach="time")
    err = np.abs(ode_R - closed)
    max_err = ctx.metric("max_abs_error", err.max())
    st_at_max = St[int(np.argmax(err))] / St_c
    ctx.metric("st_over_stc_at_max_error", st_at_max)
    ctx.check("max_abs_error", max_err, "<=", math.sqrt(eta) + ODE_TOL)

    exact = M.vc_over_vt_leading_order(St, eta, 1.0)
    dev_exact = max(np.abs(ode_R - exact).max(), np.abs(ode_R_time - exact).max())
    ctx.metric("max_abs_error_vs_finite_gap_formula", dev_exact)
    ctx.check("max_abs_error_vs_finite_gap_formula", dev_exact, "<=", ODE_TOL)
    ctx.metric("max_abs_diff_time_vs_zeta_integration", np.abs(ode_R - ode_R_time).max())

    # the limit in which the closed form is exact: a far start
    far = _vc(St, eta, zeta0=1e8)
    err_far = ctx.metric("max_abs_error_zeta0_1e8R", np.abs(far - closed).max())
    ctx.check("max_abs_error_zeta0_1e8R", err_far, "<=", math.sqrt(eta * 1e-8) + ODE_TOL)

    # starting gap and force law: V_c/V_t = 1 - St_c,eff/St exactly, St_c,eff from quadrature
    curves, worst_q = {}, 0.0
    for z0 in p["zeta0"]:
        for lub in L.LUBRICATION_FORMS:
            v = _vc(St, eta, z0, lub)
            s_eff = O.critical_stokes_effective(eta, z0, lub)
            worst_q = max(worst_q, np.abs(v - np.maximum(1 - s_eff / St, 0)).max())
            curves[(z0, lub)] = v
            tag = "leading" if lub == "leading" else "jo"
            ctx.metric(f"stc_eff_over_stc_{tag}_zeta0_{z0:g}R", s_eff / St_c)
            ctx.metric(f"max_abs_error_{tag}_zeta0_{z0:g}R", np.abs(v - closed).max())
    ctx.metric("max_abs_error_ode_vs_stc_eff_quadrature", worst_q)
    ctx.check("max_abs_error_ode_vs_stc_eff_quadrature", worst_q, "<=", ODE_TOL)

    # scaling of the deviation with eta: max error = sqrt(eta) exactly (exponent 1/2)
    errs = []
    for e in p["eta_scaling"]:
        sc = float(M.critical_stokes(e))
        s = np.geomspace(1.0, 50.0, 9) * sc
        errs.append(np.abs(_vc(s, e) - M.vc_over_vt(s, sc)).max())
    slope, log_c = np.polyfit(np.log(p["eta_scaling"]), np.log(errs), 1)
    ctx.metric("max_abs_error_eta_exponent", slope)
    ctx.metric("max_abs_error_eta_prefactor", math.exp(log_c))
    ctx.check("max_abs_error_eta_exponent_minus_half", abs(slope - 0.5), "<=", 1e-6)

    # table T-LUBODE-1
    zs = p["zeta0"]
    tab_over = np.array(p["table_st_over"])
    tab_St = tab_over * St_c
    cols = ["St/St_c", "St", "1 - St_c/St"] + [f"ODE zeta0={z:g}R" for z in zs] + [
        f"ODE JO zeta0={z:g}R" for z in (zs[0], zs[-1])] + [
        "ODE(R) - closed", "(St_c/St) sqrt(eta)"]
    tab = {(z, lub): _vc(tab_St, eta, z, lub) for z in zs for lub in L.LUBRICATION_FORMS}
    rows = []
    for i, (so, s) in enumerate(zip(tab_over, tab_St, strict=True)):
        c = float(M.vc_over_vt(s, St_c))
        row = [float(so), float(s), c] + [float(tab[(z, "leading")][i]) for z in zs]
        row += [float(tab[(z, "jeffrey-onishi")][i]) for z in (zs[0], zs[-1])]
        row += [float(tab[(zs[0], "leading")][i]) - c, math.sqrt(eta) / float(so)]
        rows.append(row)
    ctx.table("T-LUBODE-1", f"V_c/V_t: closed form 1 - St_c/St vs the lubrication ODE "
              f"(eta = {eta:g}, St_c = {St_c:.4g}) for several starting gaps zeta0 and the "
              "leading-order (eq. Flub) or Jeffrey-Onishi (JO) force", cols, rows)

    s_eff = {k: O.critical_stokes_effective(eta, k[0], k[1]) / St_c for k in curves}
    ctx.note(
        f"Approach phase, eta = {eta:g}: the ODE with the seed's leading-order force started "
        f"at zeta0 = R deviates from 1 - St_c/St by at most {max_err:.6g} (at St/St_c = "
        f"{st_at_max:.3g}), which is the term (St_c/St) sqrt(eta R/zeta0) = sqrt(eta) = "
        f"{math.sqrt(eta):.6g} that the seed drops by integrating from zeta0 = R but keeping "
        f"only the (eta R)^(-1/2) end of the integral. The ODE reproduces the exact finite-gap "
        f"formula to {dev_exact:.2g}; its rebound threshold is St_c (1 - sqrt(eta)) = "
        f"{s_eff[(1.0, 'leading')]:.4f} St_c, so between that and St_c the ODE rebounds where "
        "the closed form says it cannot. The deviation is sqrt(eta) at every eta (fitted "
        f"exponent {slope:.8f}), i.e. relative to V_c/V_t it matters near St_c and fades as "
        "St_c/St. The closed form is exact only for zeta0 -> infinity (error at zeta0 = 1e8 R: "
        f"{err_far:.2g}).")
    ctx.note(
        "Starting gap and force law: every such ODE gives exactly V_c/V_t = 1 - St_c,eff/St. "
        + "; ".join(f"zeta0 = {z:g}R: St_c,eff/St_c = {s_eff[(z, 'leading')]:.4f} (leading), "
                    f"{s_eff[(z, 'jeffrey-onishi')]:.4f} (Jeffrey-Onishi)" for z in zs)
        + ". The leading-order force underestimates the exact one in the zeta = O(R) region "
        f"({float(L.jeffrey_onishi(2.0)):.2f} vs "
        f"{float(L.leading_order_force_coefficient(1.0)):.2f} mu V at d/a = 2), so with the "
        "exact force the threshold rises above "
        "the seed's St_c, and keeps rising with zeta0 (the 2D Stokes force decays only like "
        "1/ln(zeta/R), which the seed's model assumes balanced by gravity): the seed's choice "
        "'V ~ V_t at zeta ~ R' is what makes 1 - St_c/St a fair approximation.")
    return st_over, closed, ode_R, curves, eta


def _approach_figure(ctx, st_over, closed, ode_R, curves, eta):
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax.plot(st_over, closed, "k-", lw=2, label="1 - St_c/St (seed)")
    zs = sorted({z for z, _ in curves})
    colors = dict(zip(zs, plt.cm.plasma(np.linspace(0, 0.8, len(zs))), strict=True))
    for (z0, lub), v in curves.items():
        ls = "--" if lub == "leading" else ":"
        ax.plot(st_over, v, ls, color=colors[z0],
                label=f"ODE {'leading' if lub == 'leading' else 'JO'}, zeta0={z0:g}R")
    ax.set(xscale="log", xlabel="St/St_c", ylabel="V_c/V_t", ylim=(0, 1.02),
           title=f"approach phase, eta = {eta:g}")
    ax.legend(fontsize=7)
    bx.plot(st_over, ode_R - closed, "o", ms=4, label="ODE (zeta0 = R) - closed form")
    bx.plot(st_over, math.sqrt(eta) / st_over, "k-", label="(St_c/St) sqrt(eta)")
    bx.set(xscale="log", yscale="log", xlabel="St/St_c", ylabel="deviation of V_c/V_t",
           title="the term the closed form drops")
    bx.legend(fontsize=8)
    ctx.figure("lubrication_ode_approach", fig)


# --------------------------------------------------------------------------- model curves

def _model_curves_figure(ctx):
    import matplotlib.pyplot as plt

    St_c, gamma = M.ST_C_SEED_EXPERIMENTS, M.GAMMA_SEED_EXPERIMENTS
    x = np.geomspace(1.0, 1e3, 400)
    St = x * St_c
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax.plot(x, M.e_RB(St, St_c), "k--", label="e_RB")
    ax.plot(x, M.e_Iz(St, St_c), "b-", label="e_Iz")
    for fn, col, lab in ((M.e_mC1, "green", "e_mC1"), (M.e_mC2, "c", "e_mC2")):
        c, lo, hi = fn(St, St_c, gamma)
        ax.plot(x, c, color=col, label=lab)
        ax.fill_between(x, lo, hi, color=col, alpha=0.25, lw=0)
    ax.set(xscale="log", xlabel="St/St_c", ylabel="e/e_0", ylim=(0, 1.02),
           title=f"seed's models, St_c = {St_c:g}, gamma = {gamma:g}")
    ax.legend(fontsize=8)
    for fn, col, lab in ((M.tc_mC1, "green", "t_C1 (fit)"), (M.tc_mC2, "c", "t_C2 (fit)")):
        c, lo, hi = fn(St, St_c)
        bx.plot(x, c, color=col, label=lab)
        bx.fill_between(x, lo, hi, color=col, alpha=0.25, lw=0)
    eta_lo, eta_hi = 3.6e-4, 15e-4  # the seed's range for tau_Iz in its Fig. 10(d)
    t_lo, t_hi = M.tau_Iz(St, St_c, eta_lo), M.tau_Iz(St, St_c, eta_hi)
    bx.fill_between(x, t_lo, t_hi, color="b", alpha=0.25, lw=0)
    bx.plot(x, np.sqrt(t_lo * t_hi), "b-", label="tau_Iz (consistent form)")
    bx.set(xscale="log", yscale="log", xlabel="St/St_c", ylabel="t_c V_t/D",
           title="contact-time laws behind the models")
    bx.legend(fontsize=8)
    ctx.figure("lubrication_ode_seed_models", fig)
    # numbers for the note, computed, not quoted
    e1 = M.e_mC1(10 * St_c, St_c, gamma)
    e2 = M.e_mC2(10 * St_c, St_c, gamma)
    ctx.note(
        f"Seed's model curves (St_c = {St_c:g}, gamma = {gamma:g}) at St = 10 St_c: "
        f"e_RB = {M.e_RB(10 * St_c, St_c):.3f}, e_Iz = {M.e_Iz(10 * St_c, St_c):.3f}, "
        f"e_mC1 = {e1[0]:.3f} [{e1[1]:.3f}, {e1[2]:.3f}], e_mC2 = {e2[0]:.3f} "
        f"[{e2[1]:.3f}, {e2[2]:.3f}]. e_mC1/e_mC2 use S_tilde = 2 (the printed pi/(6 sqrt 2) "
        "is pi/(3 sqrt 2 S_tilde) at S_tilde = 2: consistent). The printed tau_Iz is larger "
        "than the one consistent with e_Iz by sqrt(2 rho_p/rho*); the figure draws the "
        "consistent form (theory.seed.tau_Iz; the printed one is tau_Iz_printed).")


# --------------------------------------------------------------------------- figure 9b

def _e_closed(scene: O.Scene, alpha: float, eta: float) -> float:
    """Seed's [e_general] with tau = pi sqrt(m*/k_n), k_n from T_H at the closed-form V_c."""
    St_c = M.critical_stokes(eta)
    St = scene.St
    vcvt = float(M.vc_over_vt(St, St_c))
    if vcvt == 0.0:
        return 0.0
    t_h = hertz_time(scene.mass_per_length, scene.youngs_modulus, scene.radius,
                       vcvt * scene.v_t)
    tau = M.contact_time(scene.m_star, spring_stiffness(scene.mass_per_length, alpha, t_h))
    return float(M.e_general(St, St_c, M.lubrication_coefficient(scene.mu, eta), tau,
                             scene.m_star))


def _restitution_study(ctx, p):
    import matplotlib.pyplot as plt

    eta = p["eta"]
    St_c = float(M.critical_stokes(eta))
    St = np.geomspace(St_c, p["st_max_e"], p["n_st_e"])
    alphas = p["alpha"]
    res = {}
    worst_osc, worst_rb = 0.0, -math.inf
    for a in alphas:
        base = O.Scene(mu=1.0, eta=eta, alpha=a, **SCENE)
        e_ode, e_along, e_cl = [], [], []
        for s in St:
            sc = base.with_stokes(s)
            r = O.solve(sc)
            e_ode.append(r.e)
            e_along.append(O.solve(replace(sc, contact_lubrication="along")).e)
            e_cl.append(_e_closed(sc, a, eta))
            if r.rebounded:  # contact phase against the damped-oscillator law [Vr_Vc0]
                lam = M.lubrication_coefficient(sc.mu, eta)
                pred = r.Vc_over_Vt * -M.vr_over_vc(lam, r.tau, sc.m_star)
                worst_osc = max(worst_osc, abs(r.e - pred))
            worst_rb = max(worst_rb, r.e - r.Vc_over_Vt)
        res[a] = tuple(np.array(v) for v in (e_ode, e_along, e_cl))
        dev = np.abs(res[a][0] - res[a][2])
        ctx.metric(f"max_abs_dev_e_ode_vs_closed_alpha_{a:g}", dev.max())
        ctx.metric(f"max_rel_reduction_e_along_vs_frozen_alpha_{a:g}",
                   np.max(1 - res[a][1][res[a][0] > 0] / res[a][0][res[a][0] > 0]))
    ctx.metric("max_abs_error_contact_vs_damped_oscillator", worst_osc)
    ctx.check("max_abs_error_contact_vs_damped_oscillator", worst_osc, "<=", ODE_TOL)
    ctx.check("e_ode_minus_vc_over_vt_max", worst_rb, "<=", 0.0)

    ode_rb = M.vc_over_vt_leading_order(St, eta)
    cols = ["St", "St/St_c", "mu [Pa s]", "Re", "e_RB", "e_Iz"]
    for a in alphas:
        cols += [f"e ODE a={a:g}", f"e closed a={a:g}"]
    rows = []
    for i, s in enumerate(St):
        sc = O.Scene(mu=1.0, eta=eta, alpha=alphas[0], **SCENE).with_stokes(s)
        row = [float(s), float(s / St_c), sc.mu, sc.Re, float(M.e_RB(s, St_c)),
               float(M.e_Iz(s, St_c))]
        for a in alphas:
            row += [float(res[a][0][i]), float(res[a][2][i])]
        rows.append(row)
    ctx.table("T-LUBODE-2", "Restitution e vs St: ODE (leading-order lubrication frozen at "
              "eta R during contact, k_n from T_H at the ODE's V_c, zeta0 = R) and the seed's "
              "e_general (tau = pi sqrt(m*/k_n)) per alpha; rho_p/rho_f = 8, R = 1 mm, "
              f"E = 3 GPa, eta = {eta:g}, V_t = 0.3 m/s", cols, rows)

    fig, ax = plt.subplots(figsize=(6.5, 4.6))
    x = np.geomspace(St_c, p["st_max_e"], 300)
    ax.plot(x, M.e_RB(x, St_c), "k--", label="e_RB")
    ax.plot(x, M.e_Iz(x, St_c), "k-", lw=1, label="e_Iz")
    for a, col in zip(alphas, plt.cm.plasma(np.linspace(0, 0.8, len(alphas))), strict=True):
        ax.plot(St, res[a][0], "o", color=col, ms=4, label=f"ODE, alpha={a:g}")
        ax.plot(St, res[a][2], ":", color=col, label=f"e_general, alpha={a:g}")
        ax.plot(St, res[a][1], "-", color=col, lw=0.6, alpha=0.7)
    ax.set(xscale="log", xlabel="St", ylabel="e", ylim=(0, 1.02),
           title="e vs St (style of the seed's Fig. 9b); thin: lubrication along the motion")
    ticks = [t for t in (20, 50, 100, 200, 500, 1000) if St_c <= t <= p["st_max_e"]]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])  # after set_xscale, which resets them
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.legend(fontsize=7, ncol=2)
    ctx.figure("lubrication_ode_restitution", fig)

    # explain the ODE - closed deviation: the ODE's V_c keeps the finite-gap term, its
    # contact lasts pi/omega_d, not pi/omega_0; feeding both into e_general closes the gap
    a = alphas[-1]
    i = int(np.argmax(np.abs(res[a][0] - res[a][2])))
    sc = O.Scene(mu=1.0, eta=eta, alpha=a, **SCENE).with_stokes(St[i])
    r = O.solve(sc)
    ctx.note(
        "Restitution: the ODE (frozen lubrication) and the seed's e_general differ by up to "
        + ", ".join(f"{ctx.metrics[f'max_abs_dev_e_ode_vs_closed_alpha_{b:g}']:.3g} "
                    f"(alpha = {b:g})" for b in alphas)
        + f". At alpha = {a:g}, St = {St[i]:.4g}: ODE e = {res[a][0][i]:.4f}, closed "
        f"{res[a][2][i]:.4f}; the ODE's V_c/V_t = {r.Vc_over_Vt:.4f} vs 1 - St_c/St = "
        f"{float(M.vc_over_vt(St[i], St_c)):.4f} (the finite-gap term, larger V_c also "
        f"shortens T_H ~ V_c^(-1/5)), and its contact lasts tau V_t/D = {r.tc_VtD:.4g} vs "
        f"pi sqrt(m*/k_n) V_t/D = {r.spring_time_VtD:.4g} (damped half period). With these two "
        "inputs e_general reproduces the ODE to "
        f"{worst_osc:.2g} over all points, so the deviation is fully explained. Near St_c the "
        "ODE rebounds (rigid limit e -> sqrt(eta) at St_c) where the closed form gives 0. "
        "With lubrication evaluated along the motion inside the contact (zeta < eta R), e "
        "drops by up to "
        + ", ".join(f"{100 * ctx.metrics[f'max_rel_reduction_e_along_vs_frozen_alpha_{b:g}']:.1f}"
                    f"% (alpha = {b:g})" for b in alphas)
        + ": the seed's frozen coefficient is optimistic for soft contacts whose overlap is a "
        "large fraction of eta R.")
    ctx.metric(f"e_ode_at_stc_alpha_{alphas[0]:g}", float(res[alphas[0]][0][0]))
    ctx.metric("rigid_limit_vc_over_vt_at_stc", float(ode_rb[0]))


@register(
    "lubrication-ode",
    title="Closed-form V_c/V_t = 1 - St_c/St and the seed's restitution models vs the "
          "lubrication/spring ODE",
    reference="ODE `m* zeta'' = F_lub + F_contact` of the seed (eqs. motion, Flub, "
              "damp_oscill; appendix 'Calculation of the collision-to-terminal velocity "
              "ratio'), exact finite-gap solution `V_c/V_t = 1 - (St_c/St)(1 - sqrt(eta R/"
              "zeta0))`; Jeffrey & Onishi, Q. J. Mech. Appl. Math. 34 (1981) for the exact "
              "force `4 pi mu V/(alpha - tanh alpha)`",
    params=PARAMS,
    headline="max_abs_error",
    tolerances={"max_abs_error": (1e-6, 1e-10),
                "max_abs_error_vs_finite_gap_formula": (1.0, 1e-8),
                "max_abs_diff_time_vs_zeta_integration": (1.0, 1e-8),
                "max_abs_error_ode_vs_stc_eff_quadrature": (1.0, 1e-8),
                "max_abs_error_contact_vs_damped_oscillator": (1.0, 1e-8),
                "max_abs_error_zeta0_1e8R": (1.0, 1e-8)},
)
def run(ctx):
    p = ctx.params
    st_over, closed, ode_R, curves, eta = _approach_study(ctx, p)
    _approach_figure(ctx, st_over, closed, ode_R, curves, eta)
    _model_curves_figure(ctx)
    _restitution_study(ctx, p)
