"""Terminal-velocity estimate of a settling 2D cylinder and Stokes-number targeting.

The seed varies the Stokes number ``St = rho* D V_t / (9 mu)`` (``rho* = rho_p + C_M rho_f``)
by changing the viscosity at fixed densities. A scene may therefore ask for a *target* St
instead of a viscosity; :func:`viscosity_for_stokes` returns the viscosity whose estimated
terminal velocity gives that St. The estimate only needs to be good to ~20-30 %: the
simulation always measures and reports the St it actually reached.

Drag per unit length of a cylinder of radius ``R`` (diameter ``D``) at speed ``V``:

* confined Stokes drag (Faxen's series for a cylinder centred in a channel of half-width
  ``l``, ``k = R/l``, accurate to ~1e-4 for ``k <= 0.3``; Faxen 1946 as quoted by Happel &
  Brenner 1965, ``verification/CASES.md``):

      F_S = mu V lambda(k),
      lambda = 4 pi / (ln(1/k) - 0.9157 + 1.7244 k^2 - 1.7302 k^4 + 2.4056 k^6 - 4.5913 k^8)

* inertial drag of an unbounded cylinder, White's correlation (F. M. White, *Viscous Fluid
  Flow*, 1991, eq. 3-225; about +-10 % on the measured drag for 1 < Re < 2e5):

      F_I = 0.5 rho_f V^2 D C_D,   C_D = 1 + 10 Re^(-2/3),   Re = rho_f V D / mu.

Blend: ``F = max(F_S, F_I)``. The two are not independent mechanisms but two estimates of the
same drag, each valid in its own limit: F_S is exact as Re -> 0 in the channel (where the
unbounded drag has no linear term, the Stokes paradox, and F_I / V -> 0), F_I at Re >> 1
where the walls at distance ``l >> R`` matter little. Adding them would double count the
viscous drag at Re = O(1) (at Re = 1, k = 0.05 both give C_D ~ 11-12, the sum twice the
truth); the maximum takes the dominant one, is continuous and increasing in V (so the force
balance has exactly one root), and reproduces both limits exactly. Its worst error is
expected near the crossover (Re ~ 1.3 for k = 0.05, where 12.06/Re = 1 + 10 Re^(-2/3)):
confinement and inertia both add drag there and the maximum keeps only one, so F may be
underestimated by up to ~30 % (V_t overestimated by up to ~15-30 %; an estimate, not
measured here). At the seed's Re = 40, White's C_D = 1.86 against ~1.5-1.6 measured for the
unbounded cylinder (Tritton 1959) plus a few % of wall effect: since V_t ~ C_D^(-1/2) in
that regime, V_t is underestimated by ~5-10 %.

Terminal velocity: ``(rho_p - rho_f) g pi R^2 = F(V_t)`` solved with ``brentq`` on
``[0, min(V_S, V_I)]`` where ``V_S`` and ``V_I`` are the speeds at which F_S or the quadratic
part of F_I alone balance the weight (both upper bounds since ``F >= F_S`` and
``F >= 0.5 rho_f V^2 D``). All functions take SI units and return SI units; St is
:func:`theory.dimensionless.stokes_number`.

The solver's scene module imports this one (a scene may give ``fluid.target_stokes``
instead of a viscosity): :func:`viscosity_for_stokes` sets the DNS's viscosity, so its
numbers are part of every such DNS's input.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from theory.dimensionless import stokes_number

FAXEN_COEFFS = (-0.9157, 1.7244, -1.7302, 2.4056, -4.5913)  # constant, k^2, k^4, k^6, k^8
K_MAX = 0.5  # confinement beyond which Faxen's series is not used (it changes sign at ~0.64)
MU_BRACKET = (1e-10, 1e10)  # Pa s, the search interval of viscosity_for_stokes
_RTOL = 4.0 * 2.220446049250313e-16  # brentq's finest relative tolerance


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {value!r}: must be finite and > 0")
    return v


def faxen_lambda(k: float) -> float:
    """Faxen's drag coefficient ``lambda(k) = F / (mu V)`` of a cylinder centred in a channel,
    ``k = R / half_width`` in ``[0, K_MAX]``; ``lambda(0) = 0`` (unbounded: Stokes paradox)."""
    k = float(k)
    if not (math.isfinite(k) and 0.0 <= k <= K_MAX):
        raise ValueError(
            f"confinement k = R/half_width = {k!r}: Faxen's series is used for 0 <= k <= {K_MAX}"
        )
    if k == 0.0:
        return 0.0
    c0, c2, c4, c6, c8 = FAXEN_COEFFS
    k2 = k * k
    den = math.log(1.0 / k) + c0 + k2 * (c2 + k2 * (c4 + k2 * (c6 + k2 * c8)))
    return 4.0 * math.pi / den


def white_drag_coefficient(re: float) -> float:
    """White's correlation for an unbounded cylinder, ``C_D = 1 + 10 Re^(-2/3)``."""
    return 1.0 + 10.0 * re ** (-2.0 / 3.0)


def faxen_terminal_velocity(radius: float, rho_p: float, rho_f: float, mu: float,
                            gravity: float, half_width: float) -> float:
    """``U_t = (rho_p - rho_f) g pi a^2 / (mu lambda(k))``, ``k = a/l`` (Faxen): the
    terminal velocity where Faxen's drag alone balances the buoyant weight (Re -> 0)."""
    lam = faxen_lambda(radius / half_width)
    return (rho_p - rho_f) * gravity * math.pi * radius**2 / (mu * lam)


def drag_force(v: float, radius: float, rho_f: float, mu: float, half_width: float) -> float:
    """Drag per unit length at speed ``v >= 0``: ``max(F_Faxen, F_White)`` (module doc)."""
    if v <= 0.0:
        return 0.0
    d = 2.0 * radius
    f_s = mu * v * faxen_lambda(radius / half_width)
    # 0.5 rho V^2 D (1 + 10 Re^-2/3) with rho V^2 D Re^-2/3 = (rho D)^1/3 V^4/3 mu^2/3,
    # which stays finite as V -> 0
    f_i = 0.5 * rho_f * v * v * d + 5.0 * (rho_f * d) ** (1 / 3) * v ** (4 / 3) * mu ** (2 / 3)
    return max(f_s, f_i)


def _arithmetic_as_value_error(func):
    """Turn float trouble at absurd inputs (overflow, underflow to 0, no convergence) into
    ValueError, and refuse a result that is not a finite positive number."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kw):
        try:
            out = func(*args, **kw)
        except (ArithmeticError, RuntimeError) as e:  # RuntimeError: brentq did not converge
            raise ValueError(f"{func.__name__}: inputs outside the range where the estimate "
                             f"can be computed in floating point ({e})") from None
        if not (math.isfinite(out) and out > 0):
            raise ValueError(f"{func.__name__}: inputs outside the range where the estimate "
                             f"can be computed in floating point (got {out!r})")
        return out

    return wrapper


@_arithmetic_as_value_error
def terminal_velocity_estimate(radius: float, rho_p: float, rho_f: float, mu: float,
                               gravity: float, half_width: float) -> float:
    """Estimated terminal settling speed (a magnitude, m/s) of a disc centred between walls
    ``half_width`` away: the root of ``(rho_p - rho_f) g pi R^2 = F_drag(V)``.

    ``half_width = math.inf`` means unbounded (then only White's drag acts). Raises
    ``ValueError`` for non-positive inputs, a body that does not settle (``rho_p <= rho_f``)
    or a confinement ``R/half_width > K_MAX``.
    """
    radius = _positive("radius", radius)
    rho_p = _positive("rho_p", rho_p)
    rho_f = _positive("rho_f", rho_f)
    mu = _positive("mu", mu)
    gravity = _positive("gravity", gravity)
    half_width = float(half_width)
    if not (half_width > 0):
        raise ValueError(f"half_width = {half_width!r}: must be > 0")
    if rho_p <= rho_f:
        raise ValueError(
            f"rho_p = {rho_p!r} <= rho_f = {rho_f!r}: the body does not settle"
        )
    lam = faxen_lambda(radius / half_width)
    weight = (rho_p - rho_f) * gravity * math.pi * radius**2
    v_inertial = math.sqrt(2.0 * weight / (rho_f * 2.0 * radius))
    v_hi = v_inertial if lam == 0.0 else min(v_inertial, weight / (mu * lam))
    v_hi *= 1.0 + 1e-9  # both are exact upper bounds; the margin absorbs their round-off

    def residual(v: float) -> float:
        return drag_force(v, radius, rho_f, mu, half_width) - weight

    if residual(v_hi) == 0.0:
        return v_hi
    return float(brentq(residual, 0.0, v_hi, xtol=1e-300, rtol=_RTOL, maxiter=500))


@_arithmetic_as_value_error
def viscosity_for_stokes(target_st: float, radius: float, rho_p: float, rho_f: float,
                         gravity: float, half_width: float, C_M: float = 1.0) -> float:
    """Viscosity (Pa s) at which ``St = rho* D V_t(mu) / (9 mu)`` equals ``target_st``, with
    ``V_t`` from :func:`terminal_velocity_estimate`.

    St decreases monotonically with mu (``V_t`` does, and so does ``1/mu``), so the root is
    unique; it is found with ``brentq`` on ``log mu`` over ``MU_BRACKET``. Raises
    ``ValueError`` when the target is not bracketed there (or the inputs are invalid).
    """
    target_st = _positive("target_st", target_st)
    C_M = float(C_M)
    if not (math.isfinite(C_M) and C_M >= 0):
        raise ValueError(f"C_M = {C_M!r}: must be finite and >= 0")

    def st_of(log_mu: float) -> float:
        mu = math.exp(log_mu)
        v = terminal_velocity_estimate(radius, rho_p, rho_f, mu, gravity, half_width)
        with np.errstate(over="ignore"):  # absurd inputs overflow to inf, like float math
            return float(stokes_number(rho_p, rho_f, 2.0 * radius, v, mu, C_M))

    lo, hi = math.log(MU_BRACKET[0]), math.log(MU_BRACKET[1])
    st_lo, st_hi = st_of(lo), st_of(hi)  # St(mu_min) is the largest reachable
    if not (st_hi <= target_st <= st_lo):
        raise ValueError(
            f"target St = {target_st!r} not reachable for viscosities in "
            f"[{MU_BRACKET[0]:g}, {MU_BRACKET[1]:g}] Pa s (St spans [{st_hi:.3g}, {st_lo:.3g}])"
        )

    def residual(log_mu: float) -> float:
        return math.log(st_of(log_mu)) - math.log(target_st)

    log_mu = brentq(residual, lo, hi, xtol=1e-15, rtol=_RTOL, maxiter=500)
    return math.exp(log_mu)
