"""The lubrication/spring ODE model (theory.ode) against its exact limits."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import FINITE

from core.contact import hertz_time, spring_stiffness
from theory import lubrication as L
from theory import ode as O
from theory import seed as M

# rtol = 1e-10 in solve_ivp; the approach is a quadrature of a smooth integrand, so the
# accumulated error in V_c/V_t stays within a few 1e-10: we assert 1e-8.
TOL_ODE = 1e-8


# ------------------------------------------------------------------ approach (no contact)

@pytest.mark.parametrize("approach", ["zeta", "time"])
@pytest.mark.parametrize("eta", [0.1, 0.01, 1e-3])
@pytest.mark.parametrize("St_over", [1.0, 1.3, 10.0, 50.0])
def test_approach_reproduces_lubrication_closed_form(approach, eta, St_over):
    """m*(V_c - V_t) = impulse of F_lub from zeta0 = R to eta R, exactly:
    V_c/V_t = 1 - (St_c/St)(1 - sqrt(eta)); the seed's 1 - St_c/St misses (St_c/St) sqrt(eta).
    """
    St_c = M.critical_stokes(eta)
    St = St_over * St_c
    r = O.solve(O.ReboundProblem(St=St, eta=eta), approach=approach)
    assert r.reached_contact
    exact = 1.0 - St_c / St * (1.0 - math.sqrt(eta))
    assert r.Vc_over_Vt == pytest.approx(exact, abs=TOL_ODE)
    dev = r.Vc_over_Vt - M.vc_over_vt(St, St_c)
    assert dev == pytest.approx(math.sqrt(eta) / St_over, abs=TOL_ODE)
    assert abs(dev) <= math.sqrt(eta) + TOL_ODE


@pytest.mark.parametrize("St_over", [1.05, 3.0, 30.0])
def test_approach_limit_far_start(St_over):
    """zeta0 -> infinity is the limit in which 1 - St_c/St is exact."""
    eta = 0.01
    St_c = M.critical_stokes(eta)
    r = O.solve(O.ReboundProblem(St=St_over * St_c, eta=eta, zeta0=1e8))
    # remaining finite-gap term (St_c/St) sqrt(eta R/zeta0) = 1e-5/St_over
    assert r.Vc_over_Vt - M.vc_over_vt(St_over * St_c, St_c) == pytest.approx(
        1e-5 / St_over, abs=TOL_ODE)


@pytest.mark.parametrize("approach", ["zeta", "time"])
@pytest.mark.parametrize("zeta0", [1.0, 5.0])
def test_stop_before_contact(approach, zeta0):
    """Below St_c,eff the body stops at zeta_s = (St/gamma + zeta0^(-1/2))^(-2): e = 0."""
    eta = 0.01
    St_eff = O.critical_stokes_effective(eta, zeta0)
    St = 0.9 * St_eff
    r = O.solve(O.ReboundProblem(St=St, eta=eta, zeta0=zeta0, contact_time=0.01),
                approach=approach)
    assert not r.reached_contact and not r.rebounded
    assert r.e == 0.0 and r.Vc_over_Vt == 0.0
    z_s = (St / M.GAMMA_DISC + zeta0**-0.5) ** -2
    assert r.zeta_stop == pytest.approx(z_s, rel=1e-6)
    assert r.zeta_stop > eta


@pytest.mark.parametrize("zeta0", [1.0, 2.0, 10.0])
def test_jeffrey_onishi_approach_matches_quadrature(zeta0):
    eta = 0.01
    St_eff = O.critical_stokes_effective(eta, zeta0, "jeffrey-onishi")
    # the exact force exceeds the leading term everywhere: larger threshold
    assert St_eff > O.critical_stokes_effective(eta, zeta0, "leading")
    for St in (1.2 * St_eff, 20 * St_eff):
        for approach in ("zeta", "time"):
            r = O.solve(O.ReboundProblem(St=St, eta=eta, zeta0=zeta0,
                                         lubrication="jeffrey-onishi"), approach=approach)
            assert r.Vc_over_Vt == pytest.approx(1 - St_eff / St, abs=TOL_ODE)


def test_critical_stokes_effective_leading_closed_form():
    for eta, z0 in ((0.01, 1.0), (1e-3, 7.0)):
        assert O.critical_stokes_effective(eta, z0) == pytest.approx(
            M.critical_stokes(eta) * (1 - math.sqrt(eta / z0)), rel=1e-14)


# ------------------------------------------------------------------ contact phase

def _oscillator(vc, c, w):
    """V_r/V_c = -exp(-c tau/2), tau = pi/omega_d (the damped oscillator, verification/CASES.md)."""
    wd = math.sqrt(w * w - c * c / 4)
    tau = math.pi / wd
    return -math.exp(-c * tau / 2), tau


@pytest.mark.parametrize("St_over, T, dashpot", [
    (1.1, 0.01, 0.0), (3.0, 0.005, 0.0), (30.0, 0.05, 0.0), (3.0, 0.01, 20.0),
    (1.02, 0.002, 0.0)])
def test_damped_oscillator_reproduced(St_over, T, dashpot):
    """Frozen lubrication + spring from delta = 0 at V_c: the ODE gives the closed form."""
    eta = 0.01
    St = St_over * M.critical_stokes(eta)
    p = O.ReboundProblem(St=St, eta=eta, contact_time=T, dashpot=dashpot)
    r = O.solve(p)
    assert r.rebounded
    c = 2 * L.leading_order_force_coefficient(eta) / (9 * math.pi * St) + dashpot
    ratio, tau = _oscillator(r.Vc_over_Vt, c, math.pi / (2 * T))
    assert r.Vr_over_Vc == pytest.approx(ratio, rel=1e-6)
    assert r.tc_VtD == pytest.approx(tau / 2, rel=1e-6)  # tau in R/V_t, tc in D/V_t
    assert r.e == pytest.approx(r.Vc_over_Vt * -ratio, rel=1e-6)
    ra = O.solve(p, contact="analytic")
    assert ra.e == pytest.approx(r.e, rel=1e-8)
    assert ra.delta_max == pytest.approx(r.delta_max, rel=1e-7)


def test_damped_oscillator_dimensional_matches_models():
    """Scene with k_n: V_r/V_c equals models.vr_over_vc(lambda, tau, m*) with the ODE's tau."""
    sc = O.Scene(mu=5e-3, radius=1e-3, rho_p=8000.0, rho_f=1000.0, v_t=0.3, eta=0.01,
                 k_n=2e5)
    r = O.solve(sc)
    lam = M.lubrication_coefficient(sc.mu, sc.eta)
    assert r.Vr_over_Vc == pytest.approx(M.vr_over_vc(lam, r.tau, sc.m_star), rel=1e-7)
    wd = math.sqrt(sc.k_n / sc.m_star - (lam / (2 * sc.m_star)) ** 2)
    assert r.tau == pytest.approx(math.pi / wd, rel=1e-7)
    assert r.V_c == pytest.approx(-sc.v_t * r.Vc_over_Vt) and r.V_r == pytest.approx(
        sc.v_t * r.e)


def test_rigid_limit():
    """contact time -> 0: no loss in contact, e -> V_c/V_t (the ODE's e_RB)."""
    eta = 0.01
    St = 2 * M.critical_stokes(eta)
    exact = M.vc_over_vt_leading_order(St, eta)
    c = 2 * L.leading_order_force_coefficient(eta) / (9 * math.pi * St)  # ~ 25
    for T in (1e-3, 1e-5, 1e-7):
        w = math.pi / (2 * T)
        loss = 1 - O.solve(O.ReboundProblem(St=St, eta=eta, contact_time=T)).e / exact
        # exp(-c tau/2) with tau = pi/omega_d -> 1 - c T as T -> 0
        expected = -math.expm1(-c * T * w / math.sqrt(w * w - c * c / 4))
        assert loss == pytest.approx(expected, rel=1e-6, abs=1e-9)
        assert 0 < loss < 1.01 * c * T


def test_overdamped_contact_no_rebound():
    eta = 0.01
    St = 1.05 * M.critical_stokes(eta)
    c = 2 * L.leading_order_force_coefficient(eta) / (9 * math.pi * St)
    T_crit = math.pi / c  # omega = c/2 is critical damping
    for contact in ("ode", "analytic"):
        r = O.solve(O.ReboundProblem(St=St, eta=eta, contact_time=1.01 * T_crit),
                    contact=contact)
        assert r.reached_contact and not r.rebounded and r.e == 0.0
        assert math.isinf(r.tc_VtD)
    r = O.solve(O.ReboundProblem(St=St, eta=eta, contact_time=0.9 * T_crit))
    w = math.pi / (2 * 0.9 * T_crit)  # just underdamped: a weak rebound, e ~ 1e-4
    assert r.rebounded
    assert r.e == pytest.approx(
        r.Vc_over_Vt * math.exp(-c / 2 * math.pi / math.sqrt(w * w - c * c / 4)), rel=1e-6)


@pytest.mark.parametrize("lub", L.LUBRICATION_FORMS)
def test_lubrication_along_motion(lub):
    """Inside the contact zeta < eta R, so lubrication along the motion dissipates more
    than frozen at eta R; for short contacts (small overlap) the two agree."""
    eta = 0.01
    St = 3 * M.critical_stokes(eta)
    for T in (0.002, 0.01, 0.05):
        kw = dict(St=St, eta=eta, contact_time=T, lubrication=lub)
        e_f = O.solve(O.ReboundProblem(**kw)).e
        e_a = O.solve(O.ReboundProblem(contact_lubrication="along", **kw)).e
        assert e_a < e_f
    kw = dict(St=St, eta=eta, contact_time=1e-5, lubrication=lub)
    e_f = O.solve(O.ReboundProblem(**kw)).e
    e_a = O.solve(O.ReboundProblem(contact_lubrication="along", **kw)).e
    assert e_a == pytest.approx(e_f, rel=1e-4)


def test_dashpot_dry_restitution():
    """Without fluid (St -> infinity) the dashpot alone gives e = e_dry."""
    T = 0.01
    cd = O.dashpot_for_dry_restitution(0.6, T)
    r = O.solve(O.ReboundProblem(St=1e12, eta=0.01, contact_time=T, dashpot=cd))
    assert r.e == pytest.approx(0.6, rel=1e-6)


@settings(max_examples=30, deadline=None)
@given(St_over=st.floats(0.5, 200, **FINITE), eta=st.floats(1e-4, 0.2, **FINITE),
       T=st.floats(1e-4, 0.1, **FINITE), lub=st.sampled_from(L.LUBRICATION_FORMS),
       along=st.booleans())
def test_ode_e_bounds(St_over, eta, T, lub, along):
    p = O.ReboundProblem(St=St_over * M.critical_stokes(eta), eta=eta, contact_time=T,
                         lubrication=lub, contact_lubrication="along" if along else "frozen")
    r = O.solve(p)
    assert 0.0 <= r.e < 1.0
    assert r.e <= r.Vc_over_Vt  # the contact only dissipates
    assert r.rebounded == (r.e > 0)


# ------------------------------------------------------------------ dimensional API

def test_scene_hertz_rule():
    """alpha, E: k_n from T_H at the ODE's own contact speed (seed's eqs kn, Tc)."""
    sc = O.Scene(mu=2e-2, radius=1e-3, rho_p=8000.0, rho_f=1000.0, v_t=0.3, eta=0.01,
                 alpha=4.0, youngs_modulus=3e9)
    assert sc.St == pytest.approx(9000 * 2e-3 * 0.3 / (9 * 2e-2), rel=1e-14)
    assert sc.Re == pytest.approx(sc.St, rel=1e-14)  # density ratio 8, C_M = 1
    r = O.solve(sc)
    t_h = hertz_time(sc.mass_per_length, 3e9, sc.radius, r.V_c)
    k_n = spring_stiffness(sc.mass_per_length, 4.0, t_h)
    tau0 = M.contact_time(sc.m_star, k_n)
    assert r.spring_time_VtD == pytest.approx(tau0 * sc.v_t / sc.diameter, rel=1e-12)
    same = O.solve(O.Scene(mu=2e-2, radius=1e-3, rho_p=8000.0, rho_f=1000.0, v_t=0.3,
                           eta=0.01, k_n=float(k_n)))
    assert same.e == pytest.approx(r.e, rel=1e-9)


def test_e_of_st():
    base = O.ReboundProblem(St=50.0, eta=0.01, contact_time=0.01)
    St = np.array([10.0, 20.0, 40.0, 200.0])
    e = O.e_of_st(St, base)
    assert e.shape == St.shape
    assert e[0] == 0.0 and np.all(np.diff(e) > 0)
    assert e[2] == O.solve(O.ReboundProblem(St=40.0, eta=0.01, contact_time=0.01)).e
    sc = O.Scene(mu=1e-3, radius=1e-3, rho_p=8000.0, rho_f=1000.0, v_t=0.3, eta=0.01,
                 k_n=1e6)
    e2 = O.e_of_st(St, sc)
    assert sc.with_stokes(40.0).St == pytest.approx(40.0, rel=1e-14)
    assert e2[2] == O.solve(sc.with_stokes(40.0)).e


# ------------------------------------------------------------------ bad inputs

@given(bad=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(float("nan"))))
def test_bad_problem_inputs(bad):
    with pytest.raises(ValueError, match="St must be"):
        O.ReboundProblem(St=bad, eta=0.01)
    with pytest.raises(ValueError, match="eta must be"):
        O.ReboundProblem(St=10.0, eta=bad)
    with pytest.raises(ValueError, match="contact_time must be"):
        O.ReboundProblem(St=10.0, eta=0.01, contact_time=bad)
    with pytest.raises(ValueError, match="mu must be"):
        O.Scene(mu=bad, radius=1e-3, rho_p=8000, rho_f=1000, v_t=0.3, eta=0.01)


def test_bad_choices():
    with pytest.raises(ValueError, match="zeta0 must be > eta"):
        O.ReboundProblem(St=10.0, eta=0.5, zeta0=0.4)
    with pytest.raises(ValueError, match="lubrication must be one of"):
        O.ReboundProblem(St=10.0, eta=0.01, lubrication="stokes")
    with pytest.raises(ValueError, match="contact_lubrication"):
        O.ReboundProblem(St=10.0, eta=0.01, contact_lubrication="none")
    with pytest.raises(ValueError, match="either k_n or"):
        O.Scene(mu=1e-3, radius=1e-3, rho_p=8000, rho_f=1000, v_t=0.3, eta=0.01, k_n=1.0,
                alpha=1.0, youngs_modulus=1e9)
    with pytest.raises(ValueError, match="together"):
        O.Scene(mu=1e-3, radius=1e-3, rho_p=8000, rho_f=1000, v_t=0.3, eta=0.01, alpha=1.0)
    with pytest.raises(ValueError, match="analytic"):
        O.solve(O.ReboundProblem(St=100.0, eta=0.01, contact_time=0.01,
                                 contact_lubrication="along"), contact="analytic")
    with pytest.raises(ValueError, match="d_over_a"):
        L.jeffrey_onishi(0.9)
