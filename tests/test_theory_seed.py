"""Identities of the seed's closed-form rebound models (theory.seed)."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import FINITE

from theory import dimensionless
from theory import seed as M

etas = st.floats(1e-6, 0.5, **FINITE)
stokes = st.floats(1e-2, 1e5, **FINITE)
gammas = st.floats(0.1, 10.0, **FINITE)
tcs = st.floats(0.0, 1.0, **FINITE)


# ------------------------------------------------------------------ seed's numbers

def test_seed_numbers():
    # "St_c ~= 18.9 is imposed by eta = 0.01"; "St_c = 75 would correspond to 6.3e-4"
    assert M.critical_stokes(0.01) == pytest.approx(18.856180831641, rel=1e-12)
    assert M.eta_from_critical_stokes(75.0) == pytest.approx(6.32e-4, abs=0.005e-4)
    # "St_c from 50 to 100 (gamma = 2) would lead to eta in [4.0e-4, 1.6e-3]"
    lo, hi = M.eta_from_critical_stokes(np.array([100.0, 50.0]), gamma=2.0)
    assert (lo, hi) == (pytest.approx(4.0e-4), pytest.approx(1.6e-3))
    assert M.GAMMA_DISC == pytest.approx(1.8856, abs=1e-4)  # "gamma ~= 1.88 without tail"


@given(St_c=st.floats(1e-3, 1e6, **FINITE), gamma=gammas)
def test_critical_stokes_inverse(St_c, gamma):
    assert M.critical_stokes(M.eta_from_critical_stokes(St_c, gamma), gamma) == \
        pytest.approx(St_c, rel=1e-13)


# ------------------------------------------------------------------ e = 0 and bounds

@given(St=stokes, St_c=stokes, tc=tcs, gamma=gammas)
def test_e_zero_at_or_below_critical(St, St_c, tc, gamma):
    St = min(St, St_c)
    assert M.vc_over_vt(St, St_c) == 0.0
    assert M.e_RB(St, St_c) == 0.0
    assert M.e_Iz(St, St_c) == 0.0
    assert M.e_general(St, St_c, 1.0, 1e-3, 1e-2) == 0.0
    assert M.e_mC(St, St_c, tc, gamma) == 0.0
    assert all(x == 0.0 for x in M.e_mC1(St, St_c))
    assert all(x == 0.0 for x in M.e_mC2(St, St_c))


@given(St=stokes, St_c=stokes, tc=tcs, lam=st.floats(0, 1e3, **FINITE),
       tau=st.floats(0, 1.0, **FINITE), m=st.floats(1e-6, 1e3, **FINITE))
def test_e_bounds(St, St_c, tc, lam, tau, m):
    vals = [M.e_RB(St, St_c), M.e_Iz(St, St_c), M.e_general(St, St_c, lam, tau, m),
            M.e_mC(St, St_c, tc), *M.e_mC1(St, St_c), *M.e_mC2(St, St_c)]
    for v in vals:
        assert 0.0 <= v < 1.0
    assert M.e_general(St, St_c, lam, tau, m) <= M.e_RB(St, St_c)  # contact only dissipates


def test_e_values():
    # hand-evaluated points: e_RB(2 St_c) = 1/2; e_Iz(2 St_c) = exp(-pi/(2 sqrt 2))/2
    assert M.e_RB(40.0, 20.0) == 0.5
    assert M.e_Iz(40.0, 20.0) == pytest.approx(0.5 * math.exp(-math.pi / (2 * math.sqrt(2))),
                                               rel=1e-14)
    e = M.e_general(40.0, 20.0, 2.0, 0.1, 0.5)  # exponent 2*0.1/(2*0.5) = 0.2
    assert e == pytest.approx(0.5 * math.exp(-0.2), rel=1e-14)


# ------------------------------------------------------------------ tau -> 0

@given(St=stokes, St_c=stokes, lam=st.floats(1e-3, 1e3, **FINITE),
       m=st.floats(1e-3, 1e3, **FINITE))
def test_e_general_tends_to_e_RB(St, St_c, lam, m):
    assert M.e_general(St, St_c, lam, 0.0, m) == M.e_RB(St, St_c)
    # first order in tau: (e_RB - e)/(e_RB tau) -> lambda/(2 m*)
    eRB = M.e_RB(St, St_c)
    if eRB > 1e-6:
        tau = 1e-6 * m / lam
        slope = (eRB - M.e_general(St, St_c, lam, tau, m)) / (eRB * tau)
        assert slope == pytest.approx(lam / (2 * m), rel=1e-5)


# ------------------------------------------------------------------ e_mC identity

def test_e_mC_prefactor_symbolic():
    """[modelrestitution] is [e_general] with m* = rho* S D^2, mu from St, eta from St_c."""
    mu, R, rs, Vt, St, Stc, tc, g, S = sp.symbols("mu R rho_s V_t St St_c tc gamma S",
                                                  positive=True)
    D = 2 * R
    eta = (g / Stc) ** 2
    lam = 6 / sp.sqrt(2) * sp.pi * mu * eta ** sp.Rational(-3, 2)
    expo_general = lam * (tc * D / Vt) / (2 * rs * S * D**2)
    expo_printed = sp.pi / (3 * sp.sqrt(2)) * (Stc / g) ** 3 * tc / (S * St)
    ratio = sp.simplify(expo_general.subs(mu, rs * D * Vt / (9 * St)) / expo_printed)
    assert ratio == 1
    # e_mC1/e_mC2's pi/(6 sqrt 2) is pi/(3 sqrt 2 S) at S = 2
    assert sp.simplify(sp.pi / (3 * sp.sqrt(2) * 2) - sp.pi / (6 * sp.sqrt(2))) == 0
    # appendix: 12 pi (1/(2 eps))^(3/2) is eq. Flub's (6/sqrt 2) pi eps^(-3/2)
    e = sp.symbols("epsilon", positive=True)
    assert sp.simplify(12 * sp.pi * (1 / (2 * e)) ** sp.Rational(3, 2)
                       - 6 / sp.sqrt(2) * sp.pi * e ** sp.Rational(-3, 2)) == 0


@settings(max_examples=200)
@given(rho_p=st.floats(100, 2e4, **FINITE), ratio=st.floats(1e-3, 10, **FINITE),
       R=st.floats(1e-5, 1e-1, **FINITE), v_t=st.floats(1e-3, 10, **FINITE),
       mu=st.floats(1e-5, 10, **FINITE), eta=etas, tc=st.floats(0, 0.5, **FINITE),
       gamma=gammas)
def test_e_mC_equals_e_general_for_disc(rho_p, ratio, R, v_t, mu, eta, tc, gamma):
    rho_f = rho_p / ratio
    D = 2 * R
    St = dimensionless.stokes_number(rho_p, rho_f, D, v_t, mu)
    St_c = M.critical_stokes(eta, gamma)
    m_star = dimensionless.added_mass_per_length(rho_p, rho_f, R)
    e_g = M.e_general(St, St_c, M.lubrication_coefficient(mu, eta), tc * D / v_t, m_star)
    e_m = M.e_mC(St, St_c, tc, gamma=gamma, S_tilde=math.pi / 4)
    assert e_m == pytest.approx(e_g, rel=1e-11, abs=1e-300)


def test_e_mC1_mC2_printed_formulas_and_bands():
    St_c, g = 75.0, 2.0
    St = St_c * np.logspace(0.01, 3, 50)
    pref = math.pi / (6 * math.sqrt(2)) * (St_c / g) ** 3
    c1, lo1, hi1 = M.e_mC1(St)
    np.testing.assert_allclose(c1, (1 - St_c / St) * np.exp(-pref * 6e-2 / St), rtol=1e-13)
    np.testing.assert_allclose(lo1, (1 - St_c / St) * np.exp(-pref * 9e-2 / St), rtol=1e-13)
    np.testing.assert_allclose(hi1, (1 - St_c / St) * np.exp(-pref * 3e-2 / St), rtol=1e-13)
    c2, lo2, hi2 = M.e_mC2(St)
    t2 = 8e-3 * np.sqrt(St / St_c - 1)
    np.testing.assert_allclose(c2, (1 - St_c / St) * np.exp(-pref * t2 / St), rtol=1e-13)
    assert np.all(lo1 <= c1) and np.all(c1 <= hi1)
    assert np.all(lo2 <= c2) and np.all(c2 <= hi2)
    tc, tlo, thi = M.tc_mC2(St)
    np.testing.assert_allclose(thi - tc, tc - tlo, rtol=1e-12)
    np.testing.assert_allclose(thi / tc, 1.5, rtol=1e-12)


# ------------------------------------------------------------------ Izard

@given(St_over=st.floats(1.001, 1e3, **FINITE), eta=etas,
       rho_p=st.floats(100, 2e4, **FINITE), ratio=st.floats(0.5, 20, **FINITE))
def test_e_Iz_and_tau_Iz_from_force_balance(St_over, eta, rho_p, ratio):
    """k_n = lambda |V_c|/(eta R), tau = pi sqrt(m*/k_n) in e_general give e_Iz and tau_Iz."""
    rho_f, R, v_t = rho_p / ratio, 1e-3, 0.3
    St_c = M.critical_stokes(eta)
    St = St_over * St_c
    rho_s = dimensionless.effective_density(rho_p, rho_f)
    mu = rho_s * 2 * R * v_t / (9 * St)
    m_star = dimensionless.added_mass_per_length(rho_p, rho_f, R)
    lam = M.lubrication_coefficient(mu, eta)
    k_n = lam * v_t * M.vc_over_vt(St, St_c) / (eta * R)
    tau = M.contact_time(m_star, k_n)
    assert M.e_general(St, St_c, lam, tau, m_star) == pytest.approx(M.e_Iz(St, St_c),
                                                                    rel=1e-10, abs=1e-300)
    assert M.tau_Iz(St, St_c, eta) == pytest.approx(tau * v_t / (2 * R), rel=1e-12)
    printed = M.tau_Iz_printed(St, St_c, eta, rho_p, rho_s)
    assert printed / M.tau_Iz(St, St_c, eta) == pytest.approx(math.sqrt(2 * rho_p / rho_s),
                                                              rel=1e-12)


# ------------------------------------------------------------------ approach formula

@given(St=stokes, eta=etas)
def test_leading_order_finite_gap(St, eta):
    St_c = M.critical_stokes(eta)
    exact_R = M.vc_over_vt_leading_order(St, eta, 1.0)
    closed = M.vc_over_vt(St, St_c)
    if exact_R > 0 and closed > 0:  # both in their rebound range
        assert exact_R - closed == pytest.approx(St_c / St * math.sqrt(eta), rel=1e-9,
                                                 abs=1e-13)
    assert abs(exact_R - closed) <= math.sqrt(eta) * (1 + 1e-12)
    far = M.vc_over_vt_leading_order(St, eta, 1e12)  # zeta0 -> infinity
    assert far == pytest.approx(closed, abs=1e-6 * math.sqrt(eta) + 1e-13)


# ------------------------------------------------------------------ broadcasting

def test_broadcasting():
    St = np.linspace(1, 100, 7)[:, None]
    St_c = np.array([5.0, 20.0])[None, :]
    assert M.e_RB(St, St_c).shape == (7, 2)
    assert M.e_mC(St, St_c, 0.01).shape == (7, 2)
    assert np.ndim(M.e_RB(30.0, 20.0)) == 0


# ------------------------------------------------------------------ bad inputs

@given(mu=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(float("nan"))))
def test_bad_viscosity(mu):
    with pytest.raises(ValueError, match=r"mu must be finite and in \(0, inf\)"):
        M.lubrication_coefficient(mu, 0.01)
    with pytest.raises(ValueError, match="mu"):
        dimensionless.stokes_number(8000, 1000, 2e-3, 0.3, mu)


@given(eta=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(float("nan")),
                     st.just(float("inf"))))
def test_bad_eta(eta):
    with pytest.raises(ValueError, match=r"eta must be finite and in \(0, inf\)"):
        M.critical_stokes(eta)
    with pytest.raises(ValueError, match="eta"):
        M.lubrication_coefficient(1e-3, eta)
    with pytest.raises(ValueError, match="eta"):
        M.tau_Iz(100.0, 20.0, eta)


@given(St=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(float("nan"))))
def test_bad_stokes(St):
    for fn in (M.e_RB, M.e_Iz, M.vc_over_vt):
        with pytest.raises(ValueError, match="St must be"):
            fn(St, 20.0)
    with pytest.raises(ValueError, match="St must be"):
        M.e_mC1(np.array([100.0, St]))


def test_bad_misc():
    with pytest.raises(ValueError, match=r"tc_VtD must be finite and in \[0, inf\)"):
        M.e_mC(100.0, 20.0, -1e-3)
    with pytest.raises(ValueError, match="tau"):
        M.e_general(100.0, 20.0, 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="St_c"):
        M.e_RB(100.0, float("nan"))
    with pytest.raises(ValueError, match="zeta0_over_R"):
        M.vc_over_vt_leading_order(100.0, 0.1, 0.05)
    with pytest.raises(ValueError, match="rho_f"):
        dimensionless.effective_density(1000.0, -1.0)
