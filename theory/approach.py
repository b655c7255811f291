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
* ``wall = "measured"``: the wall's quasi-steady resistance at the body's Reynolds number
  as the solver measures it at constant speed (:mod:`theory.wall_resistance`): ``F_far +
  Phi(zeta/R, Re_u) mu u f_JO(zeta/R)`` with ``Re_u = rho_f u D/mu`` the current speed's
  (needs ``blend = "sum"``; ``wall_table`` the grid the table was measured on). Measured at
  constant speed, it contains potential flow's
  ``(1/2) m_a' u^2`` (dropped from the balance then, not counted twice) but not the
  acceleration reaction, which the mass ``m + m_a(zeta)`` keeps. It is a measured input,
  not a limit, and it is not taken from a rebound: the held approaches never reach the wall.
* ``m_a = C(zeta/R) rho_f pi R^2`` the wall-dependent added mass of potential flow
  (:func:`theory.added_mass.wall_added_mass_coefficient`, 1 far away, ``pi^2/3 - 1`` at
  contact) with its ``(1/2) m_a' u^2`` term (Lagrange's equation for a mass that depends on
  the position: the kinetic energy of body and fluid changes only by the work of the other
  forces). ``added_mass = False`` keeps ``C = 1``, the seed's ``m*``.
  ``blend = "excess"`` adds to the far drag only what the wall's Stokes resistance exceeds
  the confined far field's own (``F_far + max(F_wall - mu u lambda_Faxen, 0)``, the
  channel's Faxen coefficient of :mod:`theory.drag`): the wall's increment without the
  double count, as if Oseen's screening did not act.
* ``film``: the squeeze film's inertia beyond potential flow, derived here for the
  cylinder (no source with this form was found; the parallel-plate analogues are the
  first-order-inertia squeeze films of Kuzma, Appl. Sci. Res. 18, 1967, and Jones &
  Wilson, J. Lubr. Technol. 97, 1975, on where the expansion fails; cited from reference
  lists, not read). In the gap ``h(x) = zeta + x^2/2R`` the flux is ``q = u x``
  (``dh/dt = -u``) and the depth-integrated momentum is, exactly for a profile that
  vanishes on both walls, ``rho (d_t q + d_x int u^2 dy) = -h d_x p + [mu d_y u]``. Plug
  flow (potential flow's, ``int u^2 = q^2/h``) gives ``-d_x p = rho (u' x/h + 2 zeta u^2
  x/h^3)``, whose force ``int p dx`` has a ``zeta``-dependent part ``-m_a,loc(zeta) u'``
  with ``m_a,loc = const - 2 sqrt 2 pi rho_f R^(3/2) zeta^(1/2)`` and ``(sqrt 2 pi/2)
  rho_f u^2 R (R/zeta)^(1/2)``: exactly the contact limit of potential flow's
  ``m_a u'`` and ``-(1/2) m_a' u^2`` (``C ~ C_contact - 2 sqrt(2 zeta/R)``). The viscous
  film's parabolic profile ``u = 6 (q/h) y/h (1 - y/h)`` carries ``int u^2 = (6/5) q^2/h``,
  ``beta = 6/5`` times the plug's:

  - ``"convective"`` (the averaged-inertia method of squeeze-film theory): only the
    momentum flux changes (``d_t q`` is the same for any profile), the ``u^2`` force is
    ``beta`` times potential flow's: ``+(beta - 1) (1/2) m_a' u^2`` on the right-hand
    side, ``(beta - 1)(sqrt 2 pi/2) rho_f u^2 R (R/zeta)^(1/2)`` against the approach as
    ``zeta -> 0``;
  - ``"o-re"``: the regular perturbation to first order in the film Reynolds number
    ``rho_f u zeta/mu`` (the inertia of the parabolic profile, averaged with the
    profile's own weight ``6 y(h - y)/h^3``, the solvability condition of the O(Re)
    profile): ``-d_x p_1 = rho [(6/5) q_t/h + (3/5) q u/h^2 + (81/35) q q_x/h^2 -
    (54/35) h_x q^2/h^3]``, which for this film is ``beta = 6/5`` times the plug's in
    both the local acceleration and the ``u^2`` force (the force integrals, with ``x =
    sqrt(2 R zeta) s``, are ``int s^2/(1 + s^2)^3 ds = pi/16`` and its kin): the film
    behaves as ``beta`` times potential flow's wall added mass, so this form scales the
    wall's part ``C - 1`` by ``beta`` (``1 + beta (C - 1)`` and its slope), which keeps
    the Lagrangian structure (without viscous forces ``(1/2)(m + m_a) u^2`` is conserved
    with that mass).

  Both are the film's limit ``rho_f u zeta/mu << 1`` applied at every gap (where the film
  is inertial the profile is plug-like and ``beta -> 1``): upper estimates of the film's
  share; both vanish with ``rho_f`` and far from the wall with ``m_a'``.
* Left out: the history (Basset-type) force, which opposes the deceleration (it would raise
  ``V_c``, not lower it; every DNS run reaches its plateau before the wall).

Limits (``tests/test_theory_approach.py``): ``drag = "balanced"``, ``added_mass = False``,
``wall = "leading"`` is the seed's model, ``1 - (St_c/St)(1 - sqrt(eta R/zeta_0))`` from a
release gap ``zeta_0`` (``1 - St_c/St`` far away); ``wall = None`` with the added mass
conserves ``(1/2)(m + m_a) u^2`` (:func:`theory.added_mass.inviscid_vc_over_vt`), with
``film = "o-re"`` the same with ``C`` replaced by ``1 + beta (C - 1)``, and with ``film =
"convective"`` ``u`` goes as ``(m + m_a)^(-beta/2)``.

Everything is in SI units; the integration is in time (``scipy.integrate.solve_ivp``,
LSODA: the film makes the end stiff) until the gap reaches the cut-off ``eta R``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from theory.added_mass import coefficient_at, slope_at
from theory.drag import drag_force, faxen_lambda
from theory.lubrication import FORCES, LUBRICATION_FORMS
from theory.validation import check_choice
from theory.wall_resistance import DEFAULT_TABLE, TABLES, excess_coefficient

DRAG_MODES = ("explicit", "balanced")
WALL_FORMS = (*LUBRICATION_FORMS, "measured")
BLENDS = ("max", "sum", "excess")
FILM_FORMS = ("convective", "o-re")
FILM_BETA = 6.0 / 5.0  # momentum flux of the parabolic film profile over the plug flow's
KAPPA_BRACKET = (0.02, 50.0)  # far-drag scales searched for the run's V_t
_RTOL = 1e-9

__all__ = ["DRAG_MODES", "WALL_FORMS", "BLENDS", "FILM_FORMS", "FILM_BETA", "film_terms",
           "Settling", "ApproachTerms", "SEED_TERMS", "FULL_TERMS", "Approach", "approach"]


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
    film: str | None = None  # the squeeze film's inertia beyond potential flow (docstring)
    wall_table: str = DEFAULT_TABLE  # wall = "measured": the grid its table was measured on

    def __post_init__(self) -> None:
        check_choice("drag", self.drag, DRAG_MODES)
        if self.wall is not None:
            check_choice("wall", self.wall, WALL_FORMS)
        check_choice("blend", self.blend, BLENDS)
        check_choice("wall_table", self.wall_table, tuple(TABLES))
        if self.wall == "measured" and (self.blend != "sum" or self.film is not None):
            raise ValueError("ApproachTerms.wall = 'measured' is the excess over the far "
                             "drag at constant speed, film and potential-flow u^2 included: "
                             "it needs blend = 'sum' and film = None; got blend = "
                             f"{self.blend!r}, film = {self.film!r}")
        if self.film is not None:
            check_choice("film", self.film, FILM_FORMS)
            if not self.added_mass:
                raise ValueError(f"ApproachTerms.film = {self.film!r} corrects the wall's "
                                 "added mass, which added_mass = False leaves out: set "
                                 "added_mass = True or film = None")

    @property
    def label(self) -> str:
        parts = ["far drag and weight" if self.drag == "explicit" else "drag = weight",
                 {"jeffrey-onishi": "Jeffrey & Onishi", "leading": "leading-order film",
                  "measured": f"measured wall excess ({self.wall_table})",
                  None: "no wall resistance"}[self.wall],
                 "wall added mass" if self.added_mass else "C_M = 1"]
        if self.film is not None:
            parts.append({"convective": "film momentum flux 6/5",
                          "o-re": "film inertia 6/5 (O(Re) film)"}[self.film])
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


def film_terms(h: float, film: str | None) -> tuple[float, float, float]:
    """The wall's added-mass coefficient at ``h = zeta/R``, its slope ``dC/dh`` and the
    extra share of the ``(1/2) m_a' u^2`` force, with the film's inertia ``film``: ``None``
    potential flow (``C``, ``C'``, 0); ``"convective"`` the film's momentum flux (``C``,
    ``C'``, ``beta - 1``); ``"o-re"`` the O(Re) film, whose wall part of the added mass is
    ``beta`` times potential flow's (``1 + beta (C - 1)``, ``beta C'``, 0)."""
    C, dC = coefficient_at(h), slope_at(h)
    if film == "o-re":
        return 1.0 + FILM_BETA * (C - 1.0), FILM_BETA * dC, 0.0
    return C, dC, (FILM_BETA - 1.0 if film == "convective" else 0.0)


def _blend(blend: str, f_far: float, f_wall: float, f_stokes_far: float) -> float:
    """The viscous resistance from the far drag and the wall's (module docstring)."""
    if blend == "max":
        return max(f_far, f_wall)
    if blend == "sum":
        return f_far + f_wall
    return f_far + max(f_wall - f_stokes_far, 0.0)  # "excess"


def _integrate(s: Settling, terms: ApproachTerms, kappa: float) -> Approach:
    R = s.radius
    m = s.rho_p * math.pi * R * R
    m_f = s.rho_f * math.pi * R * R
    weight = (s.rho_p - s.rho_f) * s.gravity * math.pi * R * R
    measured = terms.wall == "measured"
    f_wall = FORCES["jeffrey-onishi" if measured else terms.wall][0] \
        if terms.wall is not None else None
    explicit = terms.drag == "explicit"
    re_per_speed = s.rho_f * 2.0 * R / s.mu
    cut = s.eta * R
    # the confined far field's own Stokes resistance (0 unbounded): what the wall adds to
    # it is the excess of F_wall over it
    lam_far = faxen_lambda(R / s.half_width) if math.isfinite(s.half_width) else 0.0

    def rhs(t, y):
        zeta, u = y
        h = max(zeta, cut) / R
        f_visc = s.mu * u * f_wall(h) if f_wall is not None else 0.0
        if measured:  # the measured excess over the far drag, in units of f_JO
            f_visc *= excess_coefficient(h, re_per_speed * max(u, 0.0), terms.wall_table)
        if explicit:
            f_far = kappa * drag_force(max(u, 0.0), R, s.rho_f, s.mu, s.half_width)
            drive = weight - _blend(terms.blend, f_far, f_visc, s.mu * u * lam_far)
        else:
            drive = -f_visc
        if terms.added_mass:
            C, dC, extra = film_terms(h, terms.film)
            if not measured:  # a force at constant speed: the measured excess has it
                drive += 0.5 * (1.0 + extra) * m_f * dC / R * u * u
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
                    atol=[1e-9 * cut, 1e-9 * s.v_t], events=[at_cutoff, at_rest],
                    dense_output=True)
    if sol.status < 0:
        raise RuntimeError(f"the approach integration failed: {sol.message}")
    reached = sol.status == 1 and len(sol.t_events[0]) > 0
    v_c = float(sol.y_events[0][0][1]) if reached else 0.0
    v_max, gap_at_v_max = _largest_speed(sol, rhs)
    return Approach(vc_over_vt=v_c / v_max if v_max > 0 else 0.0, v_max=v_max,
                    gap_at_v_max=gap_at_v_max, kappa=kappa, stopped=not reached)


def _largest_speed(sol, rhs) -> tuple[float, float]:
    """``(speed, gap)`` at the largest speed: the root of the acceleration on the dense
    output between the steps around the largest step value, not that value itself (it moved
    the far-drag scale solved for V_t by 1e-5 relative for a 1e-15 change of V_t, measured
    in the density-ratio case). The largest step value where the acceleration does not
    change sign there (a speed that only rises, or a maximum at an end)."""
    t, u = sol.t, sol.y[1]
    k = int(u.argmax())
    best = (float(u[k]), float(sol.y[0][k]))
    a, b = t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]

    def accel(tt: float) -> float:
        return float(rhs(tt, sol.sol(tt))[1])

    if b > a and accel(a) > 0.0 > accel(b):
        tp = brentq(accel, a, b, xtol=1e-14 * max(abs(b), 1e-300), rtol=1e-15)
        zeta, speed = (float(q) for q in sol.sol(tp))
        if speed > best[0]:
            best = (speed, zeta)
    return best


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
