"""The added mass of a cylinder near a wall, and the seed's approach model with it.

The seed's approach model (eq. motion) keeps the added mass constant, ``m* = (rho_p +
C_M rho_f) pi R^2`` with ``C_M = 1`` (the unbounded cylinder), and only the quasi-steady
lubrication force decelerates the body. In potential flow the added mass of a circular
cylinder moving normal to a plane wall grows as the gap closes,

    C(zeta) = 2 sinh^2(alpha) sum_{n >= 1} sinh^-2(n alpha) - 1,   cosh alpha = 1 + zeta/R,

(the dipole at the centre and its images in the wall and in the circle, repeated: Milne-
Thomson's circle theorem; ``tests/test_theory_added_mass.py`` sums the image series directly), from
``C = 1`` far away (``C - 1 ~ (R/d)^2 / 2``) to ``C = pi^2/3 - 1 = 2.290`` at contact. The
fluid's kinetic energy ``(1/2) C rho_f pi R^2 V^2`` then rises as the body approaches at a
given speed, so the body slows even without viscosity: with the lubrication force added,

    d/dzeta [ (1/2) (m + m_a(zeta)) V^2 ] = -F_lub = mu f(zeta) |V|       (approach)

(``m = rho_p pi R^2``, ``m_a = C rho_f pi R^2``, the lubrication work per unit descent on
the right). Dimensionless as in ``theory/ode.py`` (lengths by R, speeds by V_t, masses
by ``m*`` with ``C_M = 1``): ``E = (1/2) M(h) u^2``, ``M = (rho_p/rho_f + C(h)) /
(rho_p/rho_f + 1)``, ``dE/dh = c(h) u``, ``c = 2 f/(9 pi St)``. Without lubrication it
conserves E: ``V_c/V_t = sqrt((rho_p/rho_f + 1)/(rho_p/rho_f + C(eta)))``, 0.947 at the
seed's density ratio 8 and ``eta = 0.01``; with an infinite density ratio it is the seed's
model exactly.

The coefficient is the one reference for every caller: the approach model here, and the
``hard-cases`` case's potential-flow ``C_M`` at the gap of the largest compression (its
``d/R`` is ``1 + zeta/R``). The approach model is one the suite adds to read the DNS
against (``rebound-st-sweep``), not one of the seed's: superposing the inviscid added mass
and the quasi-steady lubrication force is the simplest account of the body's inertia near
the wall, not an exact one.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from theory.lubrication import FORCES, LUBRICATION_FORMS
from theory.validation import check_choice, checked_array, scalar_or_array

C_CONTACT = math.pi**2 / 3.0 - 1.0  # added-mass coefficient of a cylinder touching the wall
_K_EXPLICIT = 50  # terms summed explicitly before the Euler-Maclaurin tail
_H_FAR = 1e12  # "infinity" for the approach start (C - 1 ~ 5e-25, leading-order rest 2e-6/St)

__all__ = ["C_CONTACT", "coefficient_at", "slope_at", "wall_added_mass_coefficient",
           "wall_added_mass_slope",
           "approach_vc_over_vt", "inviscid_vc_over_vt"]


def _inv_sinh2(x: np.ndarray) -> np.ndarray:
    """``1/sinh^2 x`` for ``x > 0`` without overflow: ``4 q/(1 - q)^2``, ``q = exp(-2x)``."""
    q = np.exp(-2.0 * x)
    return 4.0 * q / (-np.expm1(-2.0 * x)) ** 2


def coefficient_at(h: float) -> float:
    """``C`` at ``h = zeta/R >= 0`` for a float, without argument checks: the scalar the
    integrators call (:func:`wall_added_mass_coefficient` is the checked array form)."""
    if h == 0.0:
        return C_CONTACT
    a = math.log1p(h + math.sqrt(h * (2.0 + h)))  # acosh(1 + h) without cancellation
    n = np.arange(1, _K_EXPLICIT)
    head = float(np.sum(_inv_sinh2(n * a)))
    # Euler-Maclaurin tail from K on, g(n) = sinh^-2(n a): int_K^inf g + g(K)/2 - g'(K)/12;
    # the next term is ~ 2/(30 K^5) of the sum (7e-11 at K = 50) when a is small, and
    # vanishes with exp(-2 K a) when it is not.
    x = _K_EXPLICIT * a
    g = float(_inv_sinh2(np.array(x)))
    coth_minus_1 = 2.0 * math.exp(-2.0 * x) / -math.expm1(-2.0 * x)
    dg = -2.0 * a * g / math.tanh(x)  # d/dn sinh^-2(n a) = -2 a coth(n a) sinh^-2(n a)
    tail = coth_minus_1 / a + 0.5 * g - dg / 12.0
    sinh2 = h * (2.0 + h)  # sinh^2(a) = cosh^2 - 1
    return 2.0 * sinh2 * (head + tail) - 1.0


def slope_at(h: float) -> float:
    """``dC/dh`` for a float ``h``, without argument checks (the integrators' scalar):
    ``dC/dh = 4 cosh(a) S + 2 sinh(a) dS/da`` (``S = sum sinh^-2(n a)``, ``da/dh =
    1/sinh a``), the sums as in :func:`coefficient_at`. Its two terms cancel to leading order
    near contact (``C ~ C_CONTACT - 2 sqrt(2 h)``), which costs a factor ~``1/a`` of the
    series' relative accuracy."""
    if h == 0.0:
        return -math.inf
    a = math.log1p(h + math.sqrt(h * (2.0 + h)))
    n = np.arange(1, _K_EXPLICIT)
    g = _inv_sinh2(n * a)
    coth = 1.0 / np.tanh(n * a)
    S_head = float(np.sum(g))
    dS_head = float(np.sum(-2.0 * n * coth * g))  # d/da sinh^-2(n a) = -2 n coth sinh^-2
    K = float(_K_EXPLICIT)
    x = K * a
    gK = float(_inv_sinh2(np.array(x)))
    cothK = 1.0 / math.tanh(x)
    coth_minus_1 = 2.0 * math.exp(-2.0 * x) / -math.expm1(-2.0 * x)
    S_tail = coth_minus_1 / a + 0.5 * gK + 2.0 * a * gK * cothK / 12.0
    # p(n) = -2 n coth(n a) sinh^-2(n a): int_K^inf p dn (by parts) + p(K)/2 - p'(K)/12
    p = -2.0 * K * cothK * gK
    dp = -2.0 * cothK * gK + 2.0 * K * a * gK * gK + 4.0 * K * a * cothK**2 * gK
    dS_tail = -(K / a) * gK - coth_minus_1 / a**2 + 0.5 * p - dp / 12.0
    sinh_a = math.sqrt(h * (2.0 + h))
    return 4.0 * (1.0 + h) * (S_head + S_tail) + 2.0 * sinh_a * (dS_head + dS_tail)


def wall_added_mass_slope(gap_over_radius):
    """``dC/d(zeta/R)`` of :func:`wall_added_mass_coefficient` (negative: the added mass
    grows as the gap closes; ``~ -sqrt(2) (zeta/R)^(-1/2)`` near contact, where
    ``C ~ C_CONTACT - 2 sqrt(2 zeta/R)``; ``-inf`` at it), for the
    ``(1/2) m_a' V^2`` force of a body whose added mass changes along its path."""
    h = checked_array("gap_over_radius", gap_over_radius, low=0.0, low_open=False)
    return scalar_or_array(np.vectorize(slope_at, otypes=[float])(h))


def wall_added_mass_coefficient(gap_over_radius):
    """Potential-flow added-mass coefficient ``C = m_a/(rho_f pi R^2)`` of a circular cylinder
    moving normal to a plane wall at gap ``zeta`` (``gap_over_radius = zeta/R >= 0``): 1 far
    away, ``pi^2/3 - 1`` at contact. Relative accuracy ~1e-10."""
    h = checked_array("gap_over_radius", gap_over_radius, low=0.0, low_open=False)
    return scalar_or_array(np.vectorize(coefficient_at, otypes=[float])(h))


def inviscid_vc_over_vt(eta: float, density_ratio: float) -> float:
    """``V_c/V_t = sqrt((rho_p/rho_f + 1)/(rho_p/rho_f + C(eta)))``: the approach without
    lubrication, which conserves ``(1/2)(m + m_a) V^2`` from far away (``C = 1``) to the
    cut-off; the limit of :func:`approach_vc_over_vt` as St -> infinity."""
    rho = density_ratio
    return math.sqrt((rho + 1.0) / (rho + float(wall_added_mass_coefficient(eta))))


def approach_vc_over_vt(St: float, eta: float, density_ratio: float, *,
                        lubrication: str = "leading", zeta0: float = math.inf,
                        added_mass: bool = True, rtol: float = 1e-10) -> float:
    """``V_c/V_t`` of the approach ODE above with the wall's added mass (``added_mass=False``:
    ``C = 1`` throughout, the seed's model), started at speed ``V_t`` at gap ``zeta0 R``
    (default: far away, where the seed's closed form starts too). ``St = rho* D V_t/(9 mu)``
    with ``rho* = rho_p + rho_f``; ``density_ratio = rho_p/rho_f``. 0 when the body stops
    before the cut-off ``eta R``."""
    St = float(checked_array("St", St, low=0.0))
    eta = float(checked_array("eta", eta, low=0.0))
    rho = float(checked_array("density_ratio", density_ratio, low=0.0))
    check_choice("lubrication", lubrication, LUBRICATION_FORMS)
    z0 = float(zeta0) if zeta0 == math.inf else float(checked_array("zeta0", zeta0, low=eta))
    if math.isinf(z0):
        if lubrication != "leading":
            raise ValueError("zeta0 must be finite with lubrication='jeffrey-onishi' (the 2D "
                             "Stokes drag integrated from infinity diverges)")
        z0 = _H_FAR
    f = FORCES[lubrication][0]
    scale = 2.0 / (9.0 * math.pi * St)

    def mass(h: float) -> float:
        return (rho + (coefficient_at(h) if added_mass else 1.0)) / (rho + 1.0)

    def rhs(s, y):  # s = ln h, y = [E]: dE/ds = h c(h) u
        h = math.exp(s)
        u = math.sqrt(max(2.0 * y[0] / mass(h), 0.0))
        return [h * scale * f(h) * u]

    def stopped(s, y):
        return y[0]
    stopped.terminal, stopped.direction = True, -1

    sol = solve_ivp(rhs, (math.log(z0), math.log(eta)), [0.5 * mass(z0)], method="DOP853",
                    rtol=rtol, atol=1e-14, events=stopped)
    if sol.status == 1 or sol.y[0, -1] <= 0.0:
        return 0.0
    return math.sqrt(2.0 * sol.y[0, -1] / mass(eta))
