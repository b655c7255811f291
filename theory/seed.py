"""Closed-form reduced-order models of the seed paper (Aguilar-Corona, Abbas, Mercier &
Lacaze, "Viscous rebound of a quasi-2D cylinder on a solid wall"), vectorized over arrays.

Every function broadcasts its array arguments with numpy and returns a numpy float (0-d
inputs) or an array. SI units; the dimensionless groups are computed from their
definitions, never assumed. Bad inputs (NaN, non-positive viscosity, ``eta <= 0``,
negative Stokes numbers, ...) raise ``ValueError`` naming the argument and its allowed range.

Conventions. The gap ``zeta = y_p - R`` is measured upward from the wall; the seed's
velocities are signed (``V_t < 0`` toward the wall, ``V_r > 0`` after the rebound), so
``V_c/V_t >= 0``, ``V_r/V_c <= 0`` and ``e = -V_r/V_t >= 0``. The functions below return
those ratios; inputs that are speeds (``v_t``, ``v_c``) are magnitudes.

Equations (seed labels in brackets):

* [Stc] ``St_c = gamma eta^(-1/2)``; ``gamma = 8/(3 sqrt 2)`` for the disc (appendix
  "Calculation of the collision-to-terminal velocity ratio"), ``gamma = 2`` in the seed's
  discussion of its experiments.
* [Vc_Vt] ``V_c/V_t = 1 - St_c/St`` (zero below ``St_c``: the body stops before contact).
* [damp_oscill] ``lambda = (6/sqrt 2) pi mu eta^(-3/2)``, eq. Flub's coefficient at the
  cut-off (``mu f(eta)`` with :func:`theory.lubrication.leading_order_force_coefficient`);
  contact time of the undamped spring ``tau = pi sqrt(m*/k_n)``; [Vr_Vc0]
  ``V_r/V_c = -exp(-lambda tau / (2 m*))``.
* [e_general] ``e = (1 - St_c/St) exp(-lambda tau / (2 m*))``; [e_RB] ``e_RB = 1 - St_c/St``.
* [e_Iz], [tc_Iz] the Izard et al. balance ``lambda |V_c| = k_n eta R``.
* [modelrestitution] ``e_mC`` with the shape factor ``S_tilde = S_obj/D^2``;
  [e_model1], [e_model2] ``e_mC1``, ``e_mC2`` with the seed's contact-time fits.

Elsewhere: [St], [Re], ``rho*`` and ``m*`` in :mod:`theory.dimensionless`; the stiffness rule
[Tc], [kn] (``T_H``, ``k_n``) in :mod:`core.contact`, which the solver's contact uses.

Algebra checked with sympy (``tests/test_theory_seed.py`` repeats the checks):

* ``12 pi (1/(2 eps))^(3/2) = (6/sqrt 2) pi eps^(-3/2)``: the appendix's exponent is
  ``(1/(2 eps))^(3/2)``, not ``(eps/2)^(3/2)``, and it matches eq. Flub and the leading
  term ``3 sqrt(2) pi mu V (a/h)^(3/2)`` of Jeffrey & Onishi (1981).
* [modelrestitution] equals [e_general] exactly when ``tau = (t_c V_t/D) D/V_t``,
  ``m* = rho* S_tilde D^2``, ``mu = rho* D V_t/(9 St)`` and ``eta = (gamma/St_c)^2``: the
  printed prefactor ``pi/(3 sqrt 2)`` is consistent (``S_tilde = pi/4`` for the disc).
* The prefactor ``pi/(6 sqrt 2)`` printed in [e_model1] and [e_model2] is
  ``pi/(3 sqrt 2 S_tilde)`` with ``S_tilde = 2``, the seed's cylinder with its tail: also
  consistent, so ``e_mC1``/``e_mC2`` are ``e_mC`` with ``S_tilde = 2`` (the default here).
* [e_Iz] is consistent with [e_general] and ``k_n = lambda |V_c|/(eta R)``,
  ``tau = pi sqrt(m*/k_n)``. The printed [tc_Iz],
  ``tau_Iz V_t/D = (pi/2) ((3/sqrt 2)(rho_p/rho*) St/(1 - St_c/St))^(1/2) eta^(5/4)``,
  is NOT: the same balance gives
  ``tau_Iz V_t/D = (pi/2) ((3/(2 sqrt 2)) St/(1 - St_c/St))^(1/2) eta^(5/4)``, smaller by
  ``sqrt(2 rho_p/rho*)`` (a factor ``sqrt 2`` remains even if the true mass ``rho_p pi R^2``
  replaces ``m*`` in ``tau``). :func:`tau_Iz` implements the consistent form (the one that
  reproduces ``e_Iz`` through ``e_general``); :func:`tau_Iz_printed` keeps the printed one.
"""

from __future__ import annotations

import math

import numpy as np

from theory.lubrication import leading_order_force_coefficient
from theory.validation import checked_array, scalar_or_array

GAMMA_DISC = 8.0 / (3.0 * math.sqrt(2.0))  # St_c prefactor of the disc (appendix Vc_Vt)
GAMMA_SEED_EXPERIMENTS = 2.0  # the seed's choice for its tailed cylinder
S_TILDE_DISC = math.pi / 4.0  # S_obj / D^2 of a disc
S_TILDE_SEED_CYLINDER = 2.0  # disc + tail of the seed's experimental object (approx.)
ST_C_SEED_EXPERIMENTS = 75.0

# Seed's contact-time fits (discussion section): t_C V_t/D
TC1_CENTRAL, TC1_SPREAD = 6e-2, 3e-2  # t_C1 V_t/D = (6 +- 3) 1e-2
TC2_CENTRAL, TC2_SPREAD = 8e-3, 4e-3  # t_C2 V_t/D = (8 +- 4) 1e-3 sqrt(St/St_c - 1)

__all__ = [
    "GAMMA_DISC", "GAMMA_SEED_EXPERIMENTS", "S_TILDE_DISC", "S_TILDE_SEED_CYLINDER",
    "ST_C_SEED_EXPERIMENTS", "critical_stokes", "eta_from_critical_stokes", "vc_over_vt",
    "vc_over_vt_leading_order", "lubrication_coefficient", "contact_time", "vr_over_vc",
    "e_general", "e_RB", "e_Iz", "tau_Iz", "tau_Iz_printed", "e_mC", "tc_mC1", "tc_mC2",
    "e_mC1", "e_mC2", "damping_exponent",
]


# --------------------------------------------------------------------------- approach

def critical_stokes(eta, gamma=GAMMA_DISC):
    """[Stc] ``St_c = gamma eta^(-1/2)``; ``gamma = 8/(3 sqrt 2)`` is the disc's value."""
    eta = checked_array("eta", eta, low=0.0)
    gamma = checked_array("gamma", gamma, low=0.0)
    return scalar_or_array(gamma / np.sqrt(eta))


def eta_from_critical_stokes(St_c, gamma=GAMMA_DISC):
    """Inverse of [Stc]: ``eta = (gamma/St_c)^2``."""
    St_c = checked_array("St_c", St_c, low=0.0)
    gamma = checked_array("gamma", gamma, low=0.0)
    return scalar_or_array((gamma / St_c) ** 2)


def _ratio_rb(St: np.ndarray, St_c: np.ndarray) -> np.ndarray:
    return np.maximum(1.0 - St_c / St, 0.0)


def vc_over_vt(St, St_c):
    """[Vc_Vt] ``V_c/V_t = 1 - St_c/St`` for ``St > St_c``, 0 below (no contact)."""
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    return scalar_or_array(_ratio_rb(St, St_c))


def vc_over_vt_leading_order(St, eta, zeta0_over_R=1.0):
    """Exact ``V_c/V_t`` of ``m* dV/dt = F_lub`` [motion]-[Flub] started at ``V_t`` from
    ``zeta0``, for the disc (``m* = rho* pi R^2``, leading-order lubrication):

        m*(V_c - V_t) = (12/sqrt 2) pi mu R^(3/2) [(eta R)^(-1/2) - zeta0^(-1/2)]
        V_c/V_t = 1 - (St_c/St) (1 - sqrt(eta R / zeta0)),  St_c = 8/(3 sqrt 2) eta^(-1/2).

    The seed's 1 - St_c/St is its limit ``zeta0 -> infinity``; at ``zeta0 = R`` (the seed's
    starting point) it drops ``(St_c/St) sqrt(eta)``, at most ``sqrt(eta)`` (at St = St_c).
    Zero when the body stops before contact.
    """
    St = checked_array("St", St, low=0.0)
    eta = checked_array("eta", eta, low=0.0)
    z0 = checked_array("zeta0_over_R", zeta0_over_R, low=0.0)
    if np.any(z0 <= eta):
        raise ValueError("zeta0_over_R must be > eta (start above the contact cut-off)")
    St_c = critical_stokes(eta)
    return scalar_or_array(np.maximum(1.0 - St_c / St * (1.0 - np.sqrt(eta / z0)), 0.0))


# --------------------------------------------------------------------------- contact

def lubrication_coefficient(mu, eta):
    """[damp_oscill] ``lambda = (6/sqrt 2) pi mu eta^(-3/2)`` (N s/m^2 per unit length):
    eq. Flub's coefficient frozen at the cut-off gap ``zeta = eta R``."""
    mu = checked_array("mu", mu, low=0.0)
    eta = checked_array("eta", eta, low=0.0)
    return scalar_or_array(mu * np.asarray(leading_order_force_coefficient(eta)))


def contact_time(m_star, k_n):
    """Contact time of the undamped spring, ``tau = pi sqrt(m*/k_n)`` (below eq. Vr_Vc0)."""
    m_star = checked_array("m_star", m_star, low=0.0)
    k_n = checked_array("k_n", k_n, low=0.0)
    return scalar_or_array(np.pi * np.sqrt(m_star / k_n))


def damping_exponent(lam, tau, m_star):
    """``lambda tau / (2 m*)``, the exponent of [Vr_Vc0]."""
    lam = checked_array("lam", lam, low=0.0, low_open=False)
    tau = checked_array("tau", tau, low=0.0, low_open=False)
    m_star = checked_array("m_star", m_star, low=0.0)
    return scalar_or_array(lam * tau / (2.0 * m_star))


def vr_over_vc(lam, tau, m_star):
    """[Vr_Vc0] ``V_r/V_c = -exp(-lambda tau/(2 m*))`` (damped oscillator, exact for the
    linear ODE when ``tau`` is its damped half period)."""
    return scalar_or_array(-np.exp(-np.asarray(damping_exponent(lam, tau, m_star))))


def e_general(St, St_c, lam, tau, m_star):
    """[e_general] ``e = (1 - St_c/St) exp(-lambda tau/(2 m*))``, 0 for ``St <= St_c``.

    ``lam`` (N s/m^2), ``tau`` (s), ``m_star`` (kg/m) are dimensional, per unit length.
    """
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    x = np.asarray(damping_exponent(lam, tau, m_star))
    return scalar_or_array(_ratio_rb(St, St_c) * np.exp(-x))


def e_RB(St, St_c):
    """[e_RB] rigid-body limit ``tau -> 0`` of [e_general]: ``e_RB = 1 - St_c/St``."""
    return vc_over_vt(St, St_c)


def e_Iz(St, St_c):
    """[e_Iz] ``e_Iz = (1 - St_c/St) exp[-(pi/(2 sqrt 2)) sqrt(St_c/(St - St_c))]``.

    From [e_general] with the Izard et al. (2014) balance ``lambda |V_c| = k_n eta R`` and
    ``tau = pi sqrt(m*/k_n)``; the step uses the disc relation ``St_c = 8/(3 sqrt 2)
    eta^(-1/2)``. 0 for ``St <= St_c``.
    """
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    above = St > St_c
    gap = np.where(above, St - St_c, 1.0)  # placeholder where masked: no 0-division
    x = np.pi / (2.0 * math.sqrt(2.0)) * np.sqrt(St_c / gap)
    return scalar_or_array(np.where(above, (1.0 - St_c / St) * np.exp(-x), 0.0))


def tau_Iz(St, St_c, eta):
    """Izard contact time, consistent with [e_Iz]:
    ``tau_Iz V_t/D = (pi/2) ((3/(2 sqrt 2)) St/(1 - St_c/St))^(1/2) eta^(5/4)``.

    Derived from ``k_n = lambda |V_c|/(eta R)``, ``tau = pi sqrt(m*/k_n)``,
    ``|V_c| = V_t (1 - St_c/St)``, ``mu = rho* D V_t/(9 St)``. Differs from the printed
    [tc_Iz] (:func:`tau_Iz_printed`) by the factor ``sqrt(2 rho_p/rho*)``. ``inf`` for
    ``St <= St_c`` (no contact: the balance has ``V_c = 0``). Returns ``tau_Iz V_t/D``.
    """
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    eta = checked_array("eta", eta, low=0.0)
    r = 1.0 - St_c / St
    safe = np.where(r > 0, r, 1.0)
    t = 0.5 * np.pi * np.sqrt(3.0 / (2.0 * math.sqrt(2.0)) * St / safe) * eta**1.25
    return scalar_or_array(np.where(r > 0, t, np.inf))


def tau_Iz_printed(St, St_c, eta, rho_p, rho_star):
    """The seed's printed [tc_Iz], kept for comparison (see the module docstring):
    ``tau_Iz V_t/D = (pi/2) ((3/sqrt 2)(rho_p/rho*) St/(1 - St_c/St))^(1/2) eta^(5/4)``."""
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    eta = checked_array("eta", eta, low=0.0)
    rho_p = checked_array("rho_p", rho_p, low=0.0)
    rho_star = checked_array("rho_star", rho_star, low=0.0)
    r = 1.0 - St_c / St
    safe = np.where(r > 0, r, 1.0)
    t = 0.5 * np.pi * np.sqrt(3.0 / math.sqrt(2.0) * rho_p / rho_star * St / safe) * eta**1.25
    return scalar_or_array(np.where(r > 0, t, np.inf))


def e_mC(St, St_c, tc_VtD, gamma=GAMMA_DISC, S_tilde=S_TILDE_DISC):
    """[modelrestitution]
    ``e_mC = (1 - St_c/St) exp[-(pi/(3 sqrt 2)) (St_c/gamma)^3 (t_c V_t/D)/(S_tilde St)]``.

    [e_general] with ``tau = t_c`` written through ``t_c V_t/D``, ``m* = rho* S_tilde D^2``
    and ``eta = (gamma/St_c)^2``; exactly [e_general] for the disc (``S_tilde = pi/4``).
    ``tc_VtD`` is the dimensionless contact time ``t_c V_t/D``. 0 for ``St <= St_c``.
    """
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    tc = checked_array("tc_VtD", tc_VtD, low=0.0, low_open=False)
    gamma = checked_array("gamma", gamma, low=0.0)
    S_tilde = checked_array("S_tilde", S_tilde, low=0.0)
    x = np.pi / (3.0 * math.sqrt(2.0)) * (St_c / gamma) ** 3 * tc / (S_tilde * St)
    return scalar_or_array(_ratio_rb(St, St_c) * np.exp(-x))


def _band(central: np.ndarray, spread_rel: float):
    return central, central * (1.0 - spread_rel), central * (1.0 + spread_rel)


def tc_mC1(St, St_c=ST_C_SEED_EXPERIMENTS):
    """Seed's constant fit ``t_C1 V_t/D = (6 +- 3) 1e-2``: returns (central, low, high)."""
    St = checked_array("St", St, low=0.0)
    checked_array("St_c", St_c, low=0.0)
    c = np.full_like(St, TC1_CENTRAL)
    return tuple(scalar_or_array(a) for a in _band(c, TC1_SPREAD / TC1_CENTRAL))


def tc_mC2(St, St_c=ST_C_SEED_EXPERIMENTS):
    """Seed's fit ``t_C2 V_t/D = (8 +- 4) 1e-3 sqrt(St/St_c - 1)`` (0 below ``St_c``):
    returns (central, low, high)."""
    St = checked_array("St", St, low=0.0)
    St_c = checked_array("St_c", St_c, low=0.0)
    c = TC2_CENTRAL * np.sqrt(np.maximum(St / St_c - 1.0, 0.0))
    return tuple(scalar_or_array(a) for a in _band(c, TC2_SPREAD / TC2_CENTRAL))


def _e_band(St, St_c, tcs, gamma, S_tilde):
    central, lo_tc, hi_tc = tcs
    e_c = e_mC(St, St_c, central, gamma, S_tilde)
    # a longer contact dissipates more: the high contact time gives the low e
    return e_c, e_mC(St, St_c, hi_tc, gamma, S_tilde), e_mC(St, St_c, lo_tc, gamma, S_tilde)


def e_mC1(St, St_c=ST_C_SEED_EXPERIMENTS, gamma=GAMMA_SEED_EXPERIMENTS,
          S_tilde=S_TILDE_SEED_CYLINDER):
    """[e_model1] ``e_mC`` with ``t_C1 V_t/D = (6 +- 3) 1e-2``; returns (central, low, high).

    The printed prefactor ``pi/(6 sqrt 2)`` is ``pi/(3 sqrt 2 S_tilde)`` at ``S_tilde = 2``
    (the default), so this is exactly the printed formula. (The seed's text says
    "St/St_c = 75", meaning ``St_c = 75``.)
    """
    return _e_band(St, St_c, tc_mC1(St, St_c), gamma, S_tilde)


def e_mC2(St, St_c=ST_C_SEED_EXPERIMENTS, gamma=GAMMA_SEED_EXPERIMENTS,
          S_tilde=S_TILDE_SEED_CYLINDER):
    """[e_model2] ``e_mC`` with ``t_C2 V_t/D = (8 +- 4) 1e-3 sqrt(St/St_c - 1)``; returns
    (central, low, high). Same prefactor remark as :func:`e_mC1`."""
    return _e_band(St, St_c, tc_mC2(St, St_c), gamma, S_tilde)
