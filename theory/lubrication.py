"""The force on a cylinder moving normal to a plane wall in Stokes flow, per unit length,
``F = mu V f``: the exact solution and its thin-gap forms, for the ODE model
(``theory.ode``, ``theory.added_mass``), the seed's closed forms (``theory.seed``) and the
IBM cases (``stokes-cylinder-wall``, ``speed-vs-error``).

* Exact (Jeffrey & Onishi, Q. J. Mech. Appl. Math. 34, 1981):
  ``f = 4 pi / (alpha - tanh alpha)``, ``cosh alpha = d/a = 1 + zeta/R`` (``d`` the
  centre-to-wall distance, ``a = R`` the radius, ``zeta = d - a`` the gap).
* Its lubrication expansion: ``f = 3 sqrt 2 pi (a/h)^(3/2) [1 + 21/20 h/a + 249/5600
  (h/a)^2 + ...]`` (``h`` the gap).
* Leading order, the seed's eq. Flub: ``f = (6/sqrt 2) pi (R/zeta)^(3/2)``.

The scalar functions of ``h = zeta/R`` that the integrators call (:data:`FORCES`: ``f`` and
``df/dh``) are the implementation; the public array functions vectorize them. ``alpha`` is
computed as ``log1p(h + sqrt(h (2 + h)))`` and ``alpha - tanh alpha`` from its series
below ``alpha = 0.01``, so that neither cancels at small gaps.
"""

from __future__ import annotations

import math

import numpy as np

from theory.validation import checked_array, scalar_or_array

LUBRICATION_FORMS = ("leading", "jeffrey-onishi")
_SQ2 = math.sqrt(2.0)

__all__ = ["LUBRICATION_FORMS", "FORCES", "leading_order_force_coefficient", "jeffrey_onishi",
           "jeffrey_onishi_small_gap"]


def _f_leading(h: float) -> float:
    return 3.0 * _SQ2 * math.pi * h**-1.5


def _df_leading(h: float) -> float:
    return -4.5 * _SQ2 * math.pi * h**-2.5


def _alpha_minus_tanh(a: float) -> float:
    if a < 1e-2:  # series: the difference cancels to alpha^3/3
        a2 = a * a
        return a * a2 * (1.0 / 3.0 - a2 * (2.0 / 15.0 - a2 * 17.0 / 315.0))
    return a - math.tanh(a)


def _f_jo(h: float) -> float:
    s = math.sqrt(h * (2.0 + h))  # sinh(alpha)
    a = math.log1p(h + s)  # acosh(1 + h) without cancellation
    return 4.0 * math.pi / _alpha_minus_tanh(a)


def _df_jo(h: float) -> float:
    s = math.sqrt(h * (2.0 + h))
    a = math.log1p(h + s)
    g = _alpha_minus_tanh(a)
    t = math.tanh(a)
    return -4.0 * math.pi * t * t / (g * g * s)


# each form's (f(h), df/dh) for a float h = zeta/R > 0 (no argument checks: integrators)
FORCES = {"leading": (_f_leading, _df_leading), "jeffrey-onishi": (_f_jo, _df_jo)}


def leading_order_force_coefficient(gap_over_radius):
    """Eq. Flub: ``F/(mu V) = (6/sqrt 2) pi (R/zeta)^(3/2)`` (magnitude, per unit length)."""
    h = checked_array("gap_over_radius", gap_over_radius, low=0.0)
    return scalar_or_array(np.vectorize(_f_leading, otypes=[float])(h))


def jeffrey_onishi(d_over_a):
    """Jeffrey & Onishi (1981): ``F/(mu V) = 4 pi/(alpha - tanh alpha)``, ``cosh alpha =
    d/a`` (centre-to-wall distance over radius, ``> 1``). Exact Stokes force per unit length
    on a cylinder moving toward a plane wall."""
    d = checked_array("d_over_a", d_over_a, low=1.0)
    return scalar_or_array(np.vectorize(_f_jo, otypes=[float])(d - 1.0))


def jeffrey_onishi_small_gap(d_over_a: float) -> float:
    """Lubrication expansion ``3 sqrt 2 pi (a/h)^(3/2) [1 + 21/20 h/a + 249/5600 (h/a)^2]``."""
    e = float(d_over_a) - 1.0
    return _f_leading(e) * (1.0 + 21.0 / 20.0 * e + 249.0 / 5600.0 * e * e)
