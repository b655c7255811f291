"""The wall's quasi-steady resistance to a cylinder approaching it at finite Reynolds number,
as measured by the suite's solver (a table, not a closed form).

Between the film, where Jeffrey & Onishi's Stokes resistance holds, and the far field,
where the body's own drag does, no published resistance covers a cylinder moving toward a
wall at Reynolds numbers of 1-500. The disc held at its speed ``u`` on the way to the wall
(issue 16's diagnostic) feels the far drag plus an excess that this module tabulates in
units of Jeffrey & Onishi's resistance at the same gap and speed:

    F(zeta, u) = F_far(u) + Phi(zeta/R, Re) mu u f(zeta/R),   Re = rho_f u D / mu,

``f`` of :mod:`theory.lubrication` (exact). ``Phi`` was measured by
``python -m verification.approach_calibration`` (that module says how: the seed's scene and
grid, the speed frozen at a gap of 8 R after a free fall from 90 R, the excess over the force
at 6 R). Measured at constant speed, the excess contains potential flow's
``-(1/2) m_a' u^2`` and the wake's wall effect; the acceleration reaction ``m_a(zeta) du/dt``
it does not contain (a model using it keeps that term: ``theory.approach``, ``wall =
"measured"``).

Interpolation: linear in ``(ln zeta, ln Re)`` between the table's nodes; ``Re`` clamped to
the table's range; below the first gap ``Phi`` keeps its value there (the film, where the
grid resolves Jeffrey & Onishi's force: ``Phi`` near 1); ``Phi = 0`` from the reference gap
:data:`REF_GAP` on (the far drag is the force there by definition), linear in ``zeta``
between the last tabulated gap and it.
"""

from __future__ import annotations

import bisect
import math

__all__ = ["GAPS", "PHI", "REF_GAP", "excess_coefficient"]

REF_GAP = 6.0  # Phi = 0 at and beyond this gap (in R): F_far is the force there
# measured by ``python -m verification.approach_calibration`` (core of 2026-12-18)
GAPS = (0.012, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.5, 0.7,
        1.0, 1.5, 2.0, 3.0, 4.0)
# rows (Re, (Phi at each of GAPS)), Re increasing; each with its held speed and viscosity
PHI = (
    # u = 0.1165 m/s, mu = 0.2675 Pa s
    (0.8707, (0.6867, 0.7706, 0.8488, 0.8909, 0.8422, 0.8478, 0.8448, 0.8538,
          0.8580, 0.8485, 0.8024, 0.7483, 0.6642, 0.5467, 0.4393, 0.2804, 0.1601)),
    # u = 0.1849 m/s, mu = 0.1285 Pa s
    (2.878, (0.8163, 0.8739, 0.9159, 0.9370, 0.9034, 0.9045, 0.8979, 0.8878,
          0.8837, 0.8650, 0.8020, 0.7334, 0.6329, 0.4986, 0.3839, 0.2289, 0.1231)),
    # u = 0.2703 m/s, mu = 0.0523 Pa s
    (10.34, (0.9225, 0.9501, 0.9666, 0.9762, 0.9628, 0.9663, 0.9659, 0.9654,
          0.9651, 0.9405, 0.8681, 0.7806, 0.6621, 0.5097, 0.3877, 0.2259, 0.1243)),
    # u = 0.3521 m/s, mu = 0.0217 Pa s
    (32.45, (0.9790, 1.0017, 1.0209, 1.0761, 1.0745, 1.1132, 1.1475, 1.1666,
          1.2230, 1.2457, 1.1917, 1.0818, 0.9500, 0.7259, 0.5836, 0.3343, 0.1861)),
    # u = 0.4363 m/s, mu = 0.007677 Pa s
    (113.7, (1.1012, 1.1429, 1.1963, 1.3305, 1.4722, 1.6092, 1.7598, 1.8982,
          2.1597, 2.3538, 2.3485, 2.2292, 2.0277, 1.5134, 1.2450, 0.7312, 0.3849)),
    # u = 0.4956 m/s, mu = 0.0028 Pa s
    (354, (1.4107, 1.5311, 1.6904, 2.0598, 2.4704, 2.9940, 3.4154, 3.9141,
          4.9439, 5.5664, 5.9501, 5.5192, 5.2437, 3.7844, 3.6722, 2.0091, 1.0925)),
    # u = 0.5384 m/s, mu = 0.00125 Pa s
    (861.4, (2.0681, 2.3568, 2.7218, 3.5262, 4.5246, 6.0574, 6.6515, 7.7023,
          10.9441, 12.3681, 13.3179, 12.6848, 12.0951, 8.4264, 7.9836, 4.6549, 2.4854)),
)

_LN_GAPS = [math.log(g) for g in GAPS]
_LN_RE = [math.log(r) for r, _ in PHI]


def _along_gap(row: tuple[float, ...], h: float) -> float:
    if h >= REF_GAP:
        return 0.0
    if h >= GAPS[-1]:  # to 0 at the reference gap
        return row[-1] * (REF_GAP - h) / (REF_GAP - GAPS[-1])
    if h <= GAPS[0]:
        return row[0]
    x = math.log(h)
    k = bisect.bisect_right(_LN_GAPS, x) - 1
    w = (x - _LN_GAPS[k]) / (_LN_GAPS[k + 1] - _LN_GAPS[k])
    return (1.0 - w) * row[k] + w * row[k + 1]


def excess_coefficient(h: float, re: float) -> float:
    """``Phi`` at ``h = zeta/R > 0`` and Reynolds number ``re = rho_f u D/mu >= 0`` (a
    float, for the integrators; module docstring for the interpolation)."""
    if not (h > 0.0 and re >= 0.0):
        raise ValueError(f"excess_coefficient: needs h > 0 and re >= 0; got h = {h!r}, "
                         f"re = {re!r}")
    if re <= PHI[0][0]:
        return _along_gap(PHI[0][1], h)
    if re >= PHI[-1][0]:
        return _along_gap(PHI[-1][1], h)
    x = math.log(re)
    k = bisect.bisect_right(_LN_RE, x) - 1
    w = (x - _LN_RE[k]) / (_LN_RE[k + 1] - _LN_RE[k])
    return (1.0 - w) * _along_gap(PHI[k][1], h) + w * _along_gap(PHI[k + 1][1], h)
