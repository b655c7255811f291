"""The approach to the wall with the unsteady terms the seed's model leaves out.

The seed (eq. motion) writes the deceleration near the wall as ``m* dV/dt = F_lub`` with a
constant mass ``m* = (rho_p + rho_f) pi R^2`` and the leading-order lubrication force, "the
gravity force and steady drag ... omitted, assuming that their balance is independent of
the cylinder position", and says that "an accurate force balance on a cylindrical particle
approaching a wall, where unsteady contributions are accounted for, would be necessary,
however not available currently". This module is that force balance, each term
switchable, so a report can show what each contributes. Per unit length, ``u > 0`` the
speed toward the wall, ``zeta`` the gap, ``d zeta/dt = -u``:

    (m + m_a(zeta)) du/dt = W' - F_far(u) - F_wall(zeta, u) + (1/2) m_a'(zeta) u^2

* ``W' = (rho_p - rho_f) g pi R^2`` the apparent weight and ``F_far`` the drag of the body
  far from the wall (``drag = "explicit"``): ``F_far = kappa D(u)``, ``D`` the drag law of
  :func:`theory.drag.drag_force` (confined Stokes drag or White's correlation, whichever is
  larger), its scale ``kappa`` chosen so that the approach started from rest at the release
  gap reaches the run's own ``V_t`` (its largest speed) - the one number the seed's model
  takes from the run as well. Nothing is fitted to the approach's end, the contact or the
  rebound. When the body decelerates, ``F_far`` falls below ``W'`` and the weight pushes
  it on; a body that has not reached its plateau is still accelerated by it.
  ``drag = "balanced"`` is the seed's assumption instead: ``W' = F_far`` at every speed,
  and the body starts at ``V_t`` at the release gap.
* ``F_wall = mu u f(zeta/R)`` the Stokes resistance of the cylinder moving toward the wall
  (:mod:`theory.lubrication`): ``wall = "jeffrey-onishi"`` (exact, Jeffrey & Onishi 1981),
  ``"leading"`` (the seed's eq. Flub) or ``None``. With an explicit far drag the two viscous
  forces are two estimates of one resistance, each valid in its own limit (the wall's Stokes
  resistance in the film, the far drag where inertia screens the wall, as Oseen's length
  does), so ``blend = "max"`` takes the larger one (the same reasoning as
  :mod:`theory.drag`'s ``max(F_Faxen, F_White)``); ``blend = "sum"`` adds them, which
  counts the far field twice where both are of the same size.
* ``m_a = C(zeta/R) rho_f pi R^2`` the wall-dependent added mass of potential flow
  (:func:`theory.added_mass.wall_added_mass_coefficient`, 1 far away, ``pi^2/3 - 1`` at
  contact) with its ``(1/2) m_a' u^2`` term (Lagrange's equation for a mass that depends on
  the position: the kinetic energy of body and fluid changes only by the work of the other
  forces). ``added_mass = False`` keeps ``C = 1``, the seed's ``m*``.
* Left out: the history (Basset-type) force and the film's own inertia; the DNS says which
  of them, if any, is missing (``density-ratio`` case).

Limits (``tests/test_theory_approach.py``): ``drag = "balanced"``, ``added_mass = False``,
``wall = "leading"`` is the seed's model, ``1 - (St_c/St)(1 - sqrt(eta R/zeta_0))`` from a
release gap ``zeta_0`` (``1 - St_c/St`` far away); ``wall = None`` with the added mass
conserves ``(1/2)(m + m_a) u^2`` (:func:`theory.added_mass.inviscid_vc_over_vt`).

Everything is in SI units; the integration is in time (``scipy.integrate.solve_ivp``,
LSODA: the film makes the end stiff) until the gap reaches the cut-off ``eta R``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from theory.added_mass import coefficient_at, slope_at
from theory.drag import drag_force
from theory.lubrication import FORCES, LUBRICATION_FORMS
from theory.validation import check_choice

DRAG_MODES = ("explicit", "balanced")
BLENDS = ("max", "sum")
KAPPA_BRACKET = (0.02, 50.0)  # far-drag scales searched for the run's V_t
_RTOL = 1e-9

__all__ = ["DRAG_MODES", "BLENDS", "Settling", "ApproachTerms", "SEED_TERMS", "FULL_TERMS",
           "Approach", "approach"]


@dataclass(frozen=True)
class Settling:
    """The physical problem: a disc of radius ``radius`` (m) and density ``rho_p`` released
    at rest at gap ``release_gap`` (m) above the wall, in a fluid ``rho_f``, ``mu`` under
    ``gravity``, centred in a channel of half-width ``half_width`` (m, ``math.inf``:
    unbounded), contact at the gap ``eta R``; ``v_t`` the run's own terminal velocity
    (its largest speed before contact, m/s, a magnitude)."""

    radius: float
    rho_p: float
    rho_f: float
    mu: float
    gravity: float
    half_width: float
    release_gap: float
    eta: float
    v_t: float

    def __post_init__(self) -> None:
        for name in ("radius", "rho_p", "rho_f", "mu", "gravity", "half_width", "release_gap",
                     "eta", "v_t"):
            v = getattr(self, name)
            if not (v > 0.0) or (math.isinf(v) and name != "half_width"):
                raise ValueError(f"Settling.{name} must be a finite number > 0; got {v!r}")
        if self.rho_p <= self.rho_f:
            raise ValueError(f"Settling.rho_p = {self.rho_p!r} <= rho_f = {self.rho_f!r}: "
                             "the body does not settle")
        if self.release_gap <= self.eta * self.radius:
            raise ValueError(f"Settling.release_gap = {self.release_gap!r} m is not above the "
                             f"cut-off eta R = {self.eta * self.radius!r} m")


@dataclass(frozen=True)
class ApproachTerms:
    """Which terms the force balance has (module docstring)."""

    drag: str = "explicit"
    wall: str | None = "jeffrey-onishi"
    added_mass: bool = True
    blend: str = "max"

    def __post_init__(self) -> None:
        check_choice("drag", self.drag, DRAG_MODES)
        if self.wall is not None:
            check_choice("wall", self.wall, LUBRICATION_FORMS)
        check_choice("blend", self.blend, BLENDS)

    @property
    def label(self) -> str:
        parts = ["far drag and weight" if self.drag == "explicit" else "drag = weight",
                 {"jeffrey-onishi": "Jeffrey & Onishi", "leading": "leading-order film",
                  None: "no wall resistance"}[self.wall],
                 "wall added mass" if self.added_mass else "C_M = 1"]
        return ", ".join(parts)


SEED_TERMS = ApproachTerms(drag="balanced", wall="leading", added_mass=False)
FULL_TERMS = ApproachTerms()


@dataclass(frozen=True)
class Approach:
    """The model's approach: ``vc_over_vt`` its speed at the cut-off over its largest speed
    (0 when it stops before the cut-off), ``v_max`` (m/s) and the gap where it was reached
    (m), ``kappa`` the far-drag scale that gave the run's ``V_t`` (1 with a balanced drag)."""

    vc_over_vt: float
    v_max: float
    gap_at_v_max: float
    kappa: float
    stopped: bool


def _integrate(s: Settling, terms: ApproachTerms, kappa: float) -> Approach:
    R = s.radius
    m = s.rho_p * math.pi * R * R
    m_f = s.rho_f * math.pi * R * R
    weight = (s.rho_p - s.rho_f) * s.gravity * math.pi * R * R
    f_wall = FORCES[terms.wall][0] if terms.wall is not None else None
    explicit = terms.drag == "explicit"
    cut = s.eta * R

    def rhs(t, y):
        zeta, u = y
        h = max(zeta, cut) / R
        f_visc = s.mu * u * f_wall(h) if f_wall is not None else 0.0
        if explicit:
            f_far = kappa * drag_force(max(u, 0.0), R, s.rho_f, s.mu, s.half_width)
            drive = weight - (max(f_far, f_visc) if terms.blend == "max" else f_far + f_visc)
        else:
            drive = -f_visc
        if terms.added_mass:
            C, dC = coefficient_at(h), slope_at(h)
            drive += 0.5 * m_f * dC / R * u * u
        else:
            C = 1.0
        return [-u, drive / (m + m_f * C)]

    def at_cutoff(t, y):
        return y[0] - cut
    at_cutoff.terminal, at_cutoff.direction = True, -1

    def at_rest(t, y):  # the approach stops (after the start from rest)
        return y[1] if t > 0.0 else 1.0
    at_rest.terminal, at_rest.direction = True, -1

    u0 = 0.0 if explicit else s.v_t
    # a time scale long enough for any approach: the fall from the release gap at a tenth
    # of V_t, or the viscous relaxation of the mass, whichever is longer
    t_end = 100.0 * max(s.release_gap / s.v_t, (m + 3 * m_f) / (s.mu * 4.0 * math.pi))
    sol = solve_ivp(rhs, (0.0, t_end), [s.release_gap, u0], method="LSODA", rtol=_RTOL,
                    atol=[1e-9 * cut, 1e-9 * s.v_t], events=[at_cutoff, at_rest])
    if sol.status < 0:
        raise RuntimeError(f"the approach integration failed: {sol.message}")
    u = sol.y[1]
    k = int(u.argmax())
    reached = sol.status == 1 and len(sol.t_events[0]) > 0
    v_c = float(sol.y_events[0][0][1]) if reached else 0.0
    v_max = float(u[k])
    return Approach(vc_over_vt=v_c / v_max if v_max > 0 else 0.0, v_max=v_max,
                    gap_at_v_max=float(sol.y[0][k]), kappa=kappa, stopped=not reached)


def approach(s: Settling, terms: ApproachTerms = FULL_TERMS) -> Approach:
    """The approach of ``s`` with ``terms``: with an explicit far drag, ``kappa`` is solved
    so that the largest speed is the run's ``v_t`` (``ValueError`` if no scale in
    :data:`KAPPA_BRACKET` does); with a balanced drag the body starts at ``v_t``."""
    if terms.drag == "balanced":
        return _integrate(s, terms, 1.0)

    def miss(log_kappa: float) -> float:
        return _integrate(s, terms, math.exp(log_kappa)).v_max / s.v_t - 1.0

    lo, hi = (math.log(k) for k in KAPPA_BRACKET)
    m_lo, m_hi = miss(lo), miss(hi)
    if not (m_lo > 0.0 > m_hi):
        raise ValueError(f"no far-drag scale in {KAPPA_BRACKET} gives the run's V_t = "
                         f"{s.v_t:.4g} m/s (largest speeds {s.v_t * (1 + m_lo):.4g} to "
                         f"{s.v_t * (1 + m_hi):.4g} m/s): check V_t and the release gap")
    log_k = brentq(miss, lo, hi, xtol=1e-9, rtol=1e-12)  # V_max to ~1e-9: plenty
    return _integrate(s, terms, math.exp(log_k))
