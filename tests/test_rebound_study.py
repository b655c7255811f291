"""The critical-Stokes estimators and helpers of verification/rebound_study.py, on synthetic
data (no DNS): exact e_RB data returns the St_c it was made with, bracketing follows the
rebound flags, the power-law fit returns a known exponent, the adaptive bracketing adds the
right runs, and only finished rebounds and settlings are physical points (an incomplete,
interrupted or running record has e = NaN and shows its status)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import dimensionless
from theory import seed as M
from verification import rebound_study as RS


def _run(St, e, *, eta=0.01, alpha=1.0, rebounded=None, vc=None, target=None, ok=True):
    rebounded = (e > 0) if rebounded is None else rebounded
    return RS.Run(eta=eta, alpha=alpha, target_st=St if target is None else target,
                  status="finished", message="rebound" if rebounded else "settled",
                  St=St if ok else math.nan, Re=St, V_t=-0.3,
                  Vc_over_Vt=e if vc is None else vc, minus_Vr_over_Vc=1.0, e=e,
                  t_c=1e-5, tc_Vt_over_D=1e-3, min_gap_over_R=0.005, contact=rebounded,
                  rebounded=rebounded, mu=0.01, k_n=1e8, steps=1000, cells=20000,
                  wall_time_s=10.0, cpu_time_s=8.0, origin="ran", mstar=9e3 * math.pi * 1e-6)


# --------------------------------------------------------------------------- e_RB fit

@pytest.mark.parametrize("st_c", [5.96, 18.86, 42.0])
def test_fit_exact_e_rb_returns_its_st_c(st_c):
    St = st_c * np.array([1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 26.5])
    fit = RS.fit_stc_rb(St, M.e_RB(St, st_c))
    assert fit.st_c == pytest.approx(st_c, rel=1e-12)
    assert fit.rms < 1e-12 and fit.n == St.size
    assert fit.stderr < 1e-10


def test_clipped_fit_with_points_below_st_c():
    """Exact data of max(0, 1 - St_c/St) including runs below St_c (e = 0) return St_c;
    the unclipped line would be pulled away by them."""
    st_c = 18.86
    St = np.array([8.0, 12.0, 15.0, 25.0, 40.0, 100.0, 500.0])
    e = M.e_RB(St, st_c)
    fit = RS.fit_stc_rb(St, e)
    assert fit.st_c == pytest.approx(st_c, rel=1e-12)
    assert fit.n == 4 and fit.rms < 1e-12
    assert abs(RS.fit_stc_rb(St, e, clip=False).st_c - st_c) > 1.0


def test_clipped_fit_is_the_global_minimum():
    rng = np.random.default_rng(3)
    St = np.geomspace(3, 500, 12)
    y = np.maximum(M.e_RB(St, 5.96) + rng.normal(0, 0.02, St.size), 0.0)
    fit = RS.fit_stc_rb(St, y)

    def sse(s):
        return np.sum((y - np.maximum(1 - s / St, 0)) ** 2)

    scan = np.linspace(0.01, 50, 20001)
    assert sse(fit.st_c) <= min(sse(s) for s in scan) + 1e-12
    assert fit.st_c == pytest.approx(5.96, abs=0.5)


def test_asymptote_fit():
    St = np.array([40.0, 100.0, 200.0, 500.0])
    f = RS.fit_asymptote(St, 0.9 - 15.0 / St)
    assert f.A == pytest.approx(0.9, rel=1e-12) and f.S == pytest.approx(15.0, rel=1e-10)
    assert math.isnan(RS.fit_asymptote([40.0], [0.5]).A)


def test_counts_as_rebound():
    assert RS.counts_as_rebound(_run(30.0, 0.3))
    assert not RS.counts_as_rebound(_run(3.0, 0.02, rebounded=True))  # a creeping contact
    assert not RS.counts_as_rebound(_run(3.0, 0.0))
    assert not RS.counts_as_rebound(_run(3.0, math.nan, rebounded=True))


def test_fit_is_the_least_squares_minimum():
    rng = np.random.default_rng(1)
    St = np.geomspace(25, 500, 9)
    y = M.e_RB(St, 18.86) + rng.normal(0, 0.01, St.size)
    fit = RS.fit_stc_rb(St, y)

    def sse(s):
        return np.sum((y - (1 - s / St)) ** 2)

    for d in (-1e-3, 1e-3):
        assert sse(fit.st_c) < sse(fit.st_c + d)
    assert fit.st_c == pytest.approx(18.86, abs=1.0)


def test_fit_ignores_non_finite_and_handles_empty():
    St = np.array([30.0, 60.0, np.nan, 90.0])
    y = np.array([1 - 20 / 30, 1 - 20 / 60, 0.5, np.nan])
    assert RS.fit_stc_rb(St, y).st_c == pytest.approx(20.0, rel=1e-12)
    assert RS.fit_stc_rb(St, y).n == 2
    empty = RS.fit_stc_rb([], [])
    assert math.isnan(empty.st_c) and empty.n == 0
    with pytest.raises(ValueError):
        RS.fit_stc_rb([1.0, 2.0], [0.5])


# --------------------------------------------------------------------------- bracket

def test_bracket_from_rebound_flags():
    St = [10.0, 14.1, 23.6, 47.1, 113.0]
    b = RS.bracket_stc(St, [False, False, True, True, True])
    assert (b.lo, b.hi) == (14.1, 23.6)
    assert b.closed and b.consistent
    assert b.mid == pytest.approx(math.sqrt(14.1 * 23.6))


def test_bracket_open_and_inverted():
    b = RS.bracket_stc([20.0, 40.0], [True, True])
    assert math.isnan(b.lo) and b.hi == 20.0 and not b.closed and math.isnan(b.mid)
    b = RS.bracket_stc([5.0, 8.0], [False, False])
    assert b.lo == 8.0 and math.isnan(b.hi) and not b.closed
    inv = RS.bracket_stc([10.0, 20.0, 30.0], [False, True, False])  # settles above a rebound
    assert inv.lo == 30.0 and inv.hi == 20.0 and not inv.consistent
    nan_st = RS.bracket_stc([np.nan, 20.0], [False, True])  # a run without V_t is skipped
    assert math.isnan(nan_st.lo) and nan_st.hi == 20.0


def test_estimate_stc_uses_rigid_rebounds_above_the_bracket():
    st_c = 18.86
    St = np.array([10.0, 15.0, 25.0, 40.0, 100.0, 500.0])
    e = M.e_RB(St, st_c)
    runs = [_run(s, float(x)) for s, x in zip(St, e, strict=True)]
    # soft contacts and another eta must not enter the eta = 0.01 rigid estimate
    runs += [_run(40.0, 0.1, alpha=10.0), _run(40.0, 0.99, eta=0.1)]
    # a failed run (no finite St) must not either
    runs += [_run(30.0, 0.9, ok=False)]
    # a creeping contact below the threshold (rebound at 2 % of V_t) counts as no rebound
    runs += [_run(12.0, 0.02, rebounded=True)]
    est = RS.estimate_stc(runs, 0.01)
    assert (est.bracket.lo, est.bracket.hi) == (15.0, 25.0)
    assert est.e_fit.st_c == pytest.approx(st_c, rel=1e-12)
    assert est.vc_fit.st_c == pytest.approx(st_c, rel=1e-12)
    assert est.e_fit.n == 4
    assert est.model == pytest.approx(8 / (3 * math.sqrt(2)) / 0.1)
    assert est.finite_gap_threshold == pytest.approx(est.model * 0.9)
    assert est.best == est.e_fit.st_c


# --------------------------------------------------------------------------- power law

def test_power_law_returns_known_exponent():
    eta = np.array([0.1, 0.05, 0.02, 0.01, 0.005])
    f = RS.fit_power_law(eta, 1.886 * eta**-0.5)
    assert f.b == pytest.approx(-0.5, abs=1e-12)
    assert f.A == pytest.approx(1.886, rel=1e-12)
    assert f.r_squared == pytest.approx(1.0) and f.n == 5
    assert f(0.01) == pytest.approx(18.86)
    rng = np.random.default_rng(0)
    noisy = RS.fit_power_law(eta, 2.0 * eta**-0.45 * np.exp(rng.normal(0, 0.01, eta.size)))
    assert noisy.b == pytest.approx(-0.45, abs=0.03)
    assert 0 < noisy.stderr_b < 0.05


def test_power_law_degenerate_inputs():
    two = RS.fit_power_law([0.1, 0.01], [6.0, 19.0])
    assert math.isfinite(two.b) and math.isnan(two.stderr_b)
    assert math.isnan(RS.fit_power_law([0.1], [6.0]).b)
    skip = RS.fit_power_law([0.1, 0.01, 0.005], [6.0, np.nan, -1.0])  # nothing fittable left
    assert math.isnan(skip.b) and skip.n == 1


# --------------------------------------------------------------------------- other helpers

def test_monotone_violation():
    assert RS.monotone_violation([1, 2, 3], [0.0, 0.5, 0.9]) == 0.0
    assert RS.monotone_violation([3, 1, 2], [0.9, 0.0, 0.5]) == 0.0  # sorted by x first
    assert RS.monotone_violation([1, 2, 3, 4], [0.0, 0.6, 0.5, 0.55]) == pytest.approx(0.1)
    assert RS.monotone_violation([1, 2], [0.5, np.nan]) == 0.0


def test_oscillator_matches_core_model():
    mu, eta, t_c, ms = 0.012, 0.01, 2e-5, float(
        dimensionless.added_mass_per_length(8000.0, 1000.0, 1e-3))
    lam = M.lubrication_coefficient(mu, eta)
    assert RS.oscillator_vr_vc(mu, eta, t_c, ms) == pytest.approx(
        -float(M.vr_over_vc(lam, t_c, ms)), rel=1e-14)
    assert ms == pytest.approx(9000.0 * math.pi * 1e-6)
    assert math.isnan(RS.oscillator_vr_vc(mu, eta, math.nan, ms))
    assert RS.spring_time(1e8, ms) == pytest.approx(math.pi * math.sqrt(ms / 1e8))


def test_grid_values_one_point_stc():
    v = RS.grid_values({"V_t": -0.3, "V_c": -0.15, "V_r": 0.1, "e": 0.6, "St": 50.0,
                        "t_c": 1e-5, "Vc_over_Vt": 0.5, "minus_Vr_over_Vc": 0.66})
    assert v["V_t"] == 0.3 and v["V_c"] == 0.15 and v["stc_point"] == pytest.approx(20.0)


def test_curve_targets_are_shared_between_cases():
    from verification.cases import eta_refinement, rebound_st_sweep

    sweep = {c["eta"]: set(RS.curve_targets(c)) for c in
             rebound_st_sweep.PARAMS["quick"]["curves"] if c["alpha"] == 1.0}
    eta_t = {e: set(RS.curve_targets({"eta": e, "ratios": eta_refinement.PARAMS["quick"]
                                      ["ratios"]})) for e in (0.01, 0.1)}
    # the eta study's points above the threshold at 0.01 and 0.1 are the sweep's (cached)
    assert eta_t[0.1] <= sweep[0.1]
    assert len(eta_t[0.01] & sweep[0.01]) == 2
    assert RS.curve_targets({"eta": 0.01, "ratios": [1.0, 26.5]}) == [18.86, 499.7]


# --------------------------------------------------------------------------- adaptive bracket

def test_run_curves_adds_bracketing_runs(monkeypatch):
    """A fake solver with a rebound threshold at St = 10 (eta = 0.1) and 17 (eta = 0.01):
    the planned points of eta = 0.1 all rebound, so run_curves adds lower ones."""
    calls = []

    def fake_runs_of(scenes, ctx=None, desc=""):
        calls.append(len(scenes))
        out = []
        for s in scenes:
            st, eta = s.fluid.target_stokes, s.contact.eta
            thr = 10.0 if eta == 0.1 else 17.0
            e = max(0.0, 1 - thr / st)
            out.append(_run(st, e, eta=eta, alpha=s.contact.alpha, target=st))
        return out

    monkeypatch.setattr(RS, "runs_of", fake_runs_of)
    base = RS.base_scene("quick")
    curves = [{"eta": 0.01, "alpha": 1.0, "ratios": [0.75, 1.25]},
              {"eta": 0.1, "alpha": 1.0, "ratios": [2.0, 3.0]}]  # St 11.92, 17.88: rebound
    runs = RS.run_curves(base, curves, bracket_etas=[0.01, 0.1], extra_rounds=3)
    est = RS.estimate_stc(runs, 0.1)
    assert est.bracket.closed and est.bracket.lo < 10.0 < est.bracket.hi
    assert calls[0] == 4 and len(calls) == 2  # one extra round was enough (11.92 * 0.6)
    assert RS.estimate_stc(runs, 0.01).bracket.closed  # needed nothing added


def test_film_loss_is_the_integral_of_the_lubrication_force():
    # m* dV = -lambda(zeta) dzeta with lambda = (6/sqrt 2) pi mu (R/zeta)^(3/2): integrate
    # from 0.1 R to eta R in dimensional units and compare with the closed form in St
    import math

    from scipy.integrate import quad

    from verification.cases.rebound_st_sweep import film_loss_lubrication

    R, mu, rho_p, rho_f, v_t, eta = 1e-3, 2e-3, 8000.0, 1000.0, 0.4, 0.01
    m_star = (rho_p + rho_f) * math.pi * R**2
    dv, _ = quad(lambda z: 6 / math.sqrt(2) * math.pi * mu * (R / z) ** 1.5, eta * R, 0.1 * R)
    St = float(dimensionless.stokes_number(rho_p, rho_f, 2 * R, v_t, mu))
    assert math.isclose(dv / m_star / v_t, film_loss_lubrication(St, eta), rel_tol=1e-9)


def test_approach_split_separates_film_and_outer_loss(tmp_path):
    # a run that follows lubrication exactly in the film and loses 0.1 V_t before it
    import dataclasses
    from types import SimpleNamespace

    from verification.case import CaseContext
    from verification.cases.rebound_st_sweep import approach_split, film_loss_lubrication

    St, eta = 60.0, 0.01
    v01 = 0.9  # V(0.1 R) / V_t
    vc = v01 - film_loss_lubrication(St, eta)
    r = dataclasses.replace(_run(St, vc, vc=vc), V_gap_0p1R=-0.3 * v01)  # V_t = -0.3
    soft = dataclasses.replace(r, alpha=4.0)  # soft contacts are left out
    ctx = CaseContext(case_id="x", tier="quick", out_dir=tmp_path, params={})
    approach_split(ctx, [r, soft], {eta: SimpleNamespace(model=18.86)})
    assert ctx.metrics["film_loss_ratio_min"] == pytest.approx(1.0, rel=1e-12)
    assert ctx.metrics["film_loss_ratio_max"] == pytest.approx(1.0, rel=1e-12)
    assert ctx.metrics["outer_loss_max"] == pytest.approx(0.1, rel=1e-12)
    rows = (tmp_path / "tables" / "T-REB-3.csv").read_text().strip().splitlines()
    assert len(rows) == 2  # header + the rigid run


# ------------------------------------------------------------------ level uncertainty

@settings(max_examples=30, deadline=None)
@given(st.floats(min_value=0.5, max_value=2.0, allow_nan=False),
       st.floats(min_value=-1.0, max_value=1.0, allow_nan=False).filter(lambda c: abs(c) > 1e-3),
       st.floats(min_value=1.0, max_value=3.0, allow_nan=False))
def test_level_uncertainty_of_an_exact_power_law(exact, coef, p):
    """phi(h) = exact + C h^p on h = 0.04, 0.02, 0.01: Richardson extrapolation is exact, so
    the middle level's GCI band is Fs times its error and the coarsest level's Richardson
    estimate is Fs times its error (Fs = 1.25)."""
    h = [0.04, 0.02, 0.01]
    phi = [exact + coef * x**p for x in h]
    u_mid, how_mid = RS.level_uncertainty(phi, h, 1)
    u_coarse, how_coarse = RS.level_uncertainty(phi, h, 0)
    assert (how_mid, how_coarse) == ("GCI", "Richardson")
    assert u_mid == pytest.approx(1.25 * abs(phi[1] - exact), rel=1e-6)
    assert u_coarse == pytest.approx(1.25 * abs(phi[0] - exact), rel=1e-6)


def test_level_uncertainty_falls_back_to_the_spread():
    h = [0.04, 0.02, 0.01]
    assert RS.level_uncertainty([1.0, 1.1, 1.05], h, 1) == (pytest.approx(0.1), "spread")
    assert RS.level_uncertainty([1.0, 1.01, 1.05], h, 0) == (pytest.approx(0.05), "spread")
    u, how = RS.level_uncertainty([1.0, math.nan, 1.05], h, 1)
    assert math.isnan(u) and how == "spread"
    with pytest.raises(ValueError, match="level"):
        RS.level_uncertainty([1.0, 1.1, 1.15], h, 2)


# ------------------------------------------------------------------ run-status vocabulary

# records in the vocabulary of core.simulation.run_scene (no solver needed)
RECORDS = {
    "rebound": {"status": "finished", "message": "rebound", "St": 40.0, "e": 0.5,
                "Vc_over_Vt": 0.6, "rebounded": True, "contact": True},
    "settled": {"status": "finished", "message": "settled", "St": 10.0, "e": 0.0,
                "Vc_over_Vt": 0.0, "rebounded": False},
    "incomplete": {"status": "incomplete", "message": "t_end", "St": None, "V_t": None,
                   "e": None, "Vc_over_Vt": None, "rebounded": False,
                   "e_reason": "no contact before the run stopped (incomplete: t_end at "
                               "t = 0.03 s)"},
    "in contact": {"status": "incomplete", "message": "max_steps", "St": 30.0, "e": None,
                   "Vc_over_Vt": 0.4, "rebounded": False, "contact": True,
                   "e_reason": "in contact when the run stopped (incomplete: max_steps)"},
    "interrupted": {"status": "interrupted", "message": "SIGTERM", "St": 30.0, "e": None,
                    "Vc_over_Vt": None, "e_reason": "interrupted before contact"},
    "running": {"status": "running", "pid": 1234, "started": "2026-01-01T00:00:00+00:00"},
    # the old core's cut-short run: "finished" at t_end with e = 0, never a physical point
    "finished at t_end": {"status": "finished", "message": "t_end", "St": 60.0, "e": 0.0,
                          "Vc_over_Vt": 0.0, "rebounded": False},
}


def _made_runs():
    scene = RS.st_scene(RS.base_scene("quick"), 40.0, 0.01, 1.0)
    return {k: RS.make_run(scene, r, {"origin": "cached"}) for k, r in RECORDS.items()}


def test_only_finished_rebounds_and_settlings_are_physical_points():
    runs = _made_runs()
    assert {k for k, r in runs.items() if r.ok} == {"rebound", "settled"}
    for k in ("incomplete", "interrupted", "running"):
        r = runs[k]
        assert math.isnan(r.e) and math.isnan(r.Vc_over_Vt) and not r.rebounded, k
    assert math.isnan(runs["incomplete"].St) and math.isnan(runs["incomplete"].V_t)
    status = RS.RUN_COLUMNS.index("status")
    assert {k: RS.run_row(r)[status] for k, r in runs.items()} == {
        "rebound": "rebound", "settled": "settled", "incomplete": "incomplete (t_end)",
        "in contact": "incomplete (max_steps)", "interrupted": "interrupted",
        "running": "running", "finished at t_end": "t_end"}


def test_a_cut_short_run_is_not_a_no_rebound_point():
    """A run stopped at t_end before any contact says nothing about St_c: the bracket's
    "no rebound" end comes from settled runs only."""
    runs = _made_runs()
    est = RS.estimate_stc(list(runs.values()), 0.01)
    assert est.bracket == RS.Bracket(10.0, 40.0, True)  # the settled run: e = 0 at St 10
    # the same as from the two physical points alone: the other runs add nothing
    two = RS.estimate_stc([runs["rebound"], runs["settled"]], 0.01)
    assert (two.bracket, two.e_fit.st_c, two.e_fit.n) == (est.bracket, est.e_fit.st_c, 1)
