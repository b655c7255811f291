"""Rigid disc: degrees of freedom, motion modes, and an exact piecewise integrator.

Per unit length: ``m dU/dt = F_h + (m - rho_f A) g + F_c`` and ``I dOmega/dt = T_h`` with
``m = rho_p pi R^2``, ``I = m R^2 / 2``. Over one step the external force (hydrodynamic +
buoyant weight) is held constant; the motion is then integrated *exactly*:

- free flight: constant acceleration;
- contact (wall-normal ``y`` only): a damped harmonic oscillator with constant forcing,
  solved in closed form, its onset and end located inside the step (the quadratic root of
  the free flight, and the root of the oscillation found by bracketing and ``brentq``).

So the only time-discretization error of a contact comes from how the caller evaluates the
external force (the fluid coupling), which is what ``contact-oscillator`` measures.

With a sub-grid film correction (``core/film.py``, scenes with ``[lubrication]``) the
wall-normal motion below the activation gap also feels ``-c(h) V``: in free flight it is
sub-cycled inside the step (each sub-step exact for ``c`` frozen at its mid gap, the gap
changing by at most :data:`FILM_SUBSTEP_GAP` of its distance to the cut-off), and in contact
``c(eta R)`` joins the contact's dashpot, which the oscillator integrates exactly.

``motion = "oscillating"``: a prescribed sinusoidal translation along y about the initial
centre ``y0`` (Duetsch et al. 1998's convention ``x(t) = -A sin(2 pi f t)``, on the y axis):
``y(t) = y0 - A sin(2 pi f t)``, ``v(t) = -2 pi f A cos(2 pi f t)``; the state at ``t + dt``
is the exact kinematics at that time (:meth:`RigidDisc.kinematics`), never an integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq

from core.contact import SpringContact
from core.film import FilmCorrection

MOTIONS = ("free", "prescribed", "fixed", "oscillating")
DOFS = ("x", "y", "rotation")
FILM_SUBSTEP_GAP = 0.05  # a film sub-step moves the gap by at most this share of h - eta R
FILM_MAX_SUBSTEPS = 100_000
FILM_CONTACT_SUBSTEPS = 16  # contact_damping = "gap": a contact step's sub-steps, c at mid gap


@dataclass(frozen=True)
class BodyState:
    t: float
    x: float
    y: float
    theta: float
    u: float
    v: float
    omega: float
    in_contact: bool = False
    k_n: float = 0.0  # stiffness of the current contact
    c_n: float = 0.0  # dashpot of the current contact


@dataclass(frozen=True)
class ContactEvent:
    kind: str  # "onset" | "end"
    t: float
    y: float
    v: float
    k_n: float = 0.0
    t_h: float = 0.0


@dataclass
class RigidDisc:
    radius: float
    density: float
    rho_f: float
    gravity: float = 9.81
    motion: str = "free"
    dofs: tuple[str, ...] = ("y",)
    contact: SpringContact | None = None
    film: FilmCorrection | None = None
    events: list[ContactEvent] = field(default_factory=list)
    # motion = "oscillating": y(t) = y0 - amplitude sin(2 pi frequency t)
    amplitude: float = 0.0
    frequency: float = 0.0
    y0: float = 0.0

    def __post_init__(self) -> None:
        if self.motion not in MOTIONS:
            raise ValueError(f"body motion {self.motion!r}: allowed {MOTIONS}")
        bad = [d for d in self.dofs if d not in DOFS]
        if bad:
            raise ValueError(f"body dofs {bad}: allowed {DOFS}")
        for name in ("radius", "density", "rho_f"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"body {name} = {val!r} must be finite and > 0")
        if self.motion == "oscillating":
            for name in ("amplitude", "frequency"):
                val = getattr(self, name)
                if not (math.isfinite(val) and val > 0):
                    raise ValueError(f"body {name} = {val!r} must be finite and > 0 for an "
                                     "oscillating body")

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def mass(self) -> float:
        return self.density * self.area

    @property
    def inertia(self) -> float:
        return 0.5 * self.mass * self.radius**2

    @property
    def buoyant_weight(self) -> float:
        """``(m - rho_f A) g`` along -y (N/m)."""
        return (self.density - self.rho_f) * self.area * self.gravity

    @property
    def angular_frequency(self) -> float:
        return 2.0 * math.pi * self.frequency

    @property
    def max_speed(self) -> float:
        """``U_max = 2 pi f A`` of an oscillating body."""
        return self.angular_frequency * self.amplitude

    def kinematics(self, t: float) -> tuple[float, float, float]:
        """``(y, v, dv/dt)`` of the oscillating body at time ``t``, exactly."""
        w, a = self.angular_frequency, self.amplitude
        sn, cs = math.sin(w * t), math.cos(w * t)
        return self.y0 - a * sn, -a * w * cs, a * w * w * sn

    # ------------------------------------------------------------------------------------
    def advance(self, s: BodyState, dt: float, force: np.ndarray,
                record: bool = True) -> BodyState:
        """State after ``dt`` under the hydrodynamic ``force = (Fx, Fy, T)`` held constant.

        ``record=False`` is a prediction: contact events are not stored.
        """
        if self.motion == "fixed":
            return replace(s, t=s.t + dt, u=0.0, v=0.0, omega=0.0)
        if self.motion == "oscillating":
            t1 = s.t + dt
            y, v, _ = self.kinematics(t1)
            return replace(s, t=t1, y=y, v=v, u=0.0, omega=0.0)
        if self.motion == "prescribed":
            return replace(s, t=s.t + dt, x=s.x + s.u * dt, y=s.y + s.v * dt,
                           theta=s.theta + s.omega * dt)
        m = self.mass
        x, u = s.x, s.u
        if "x" in self.dofs:
            ax = force[0] / m
            x, u = s.x + s.u * dt + 0.5 * ax * dt * dt, s.u + ax * dt
        theta, om = s.theta, s.omega
        if "rotation" in self.dofs:
            al = force[2] / self.inertia
            theta, om = s.theta + s.omega * dt + 0.5 * al * dt * dt, s.omega + al * dt
        y, v, state = s.y, s.v, s
        if "y" in self.dofs:
            fy = force[1] - self.buoyant_weight
            y, v, state = self._advance_y(s, dt, fy, record)
        return replace(state, t=s.t + dt, x=x, u=u, theta=theta, omega=om, y=y, v=v)

    # --- wall-normal motion with contact -------------------------------------------------
    def _advance_y(self, s: BodyState, dt: float, fy: float, record: bool):
        m, c = self.mass, self.contact
        y, v, t = s.y, s.v, s.t
        in_contact, k, cn = s.in_contact, s.k_n, s.c_n
        remaining = dt
        for _ in range(8):  # a step holds at most a few phase changes
            if remaining <= 0.0:
                break
            if c is None:
                y, v = y + v * remaining + 0.5 * fy / m * remaining**2, v + fy / m * remaining
                break
            y0 = c.threshold(self.radius)
            if not in_contact and self.film is not None and \
                    y - c.wall_y - self.radius < self.film.activation_gap:
                tau, y, v, hit = _film_flight(y, v, fy, m, self.film, c.wall_y + self.radius,
                                              y0, remaining)
                t += tau
                remaining -= tau
                if hit:
                    k, cn, t_h = c.stiffness_and_damping(m, self.radius, v)
                    in_contact = True
                    if record:
                        self.events.append(ContactEvent("onset", t, y, v, k, t_h))
                continue
            if not in_contact:
                tau = _free_hit_time(y - y0, v, fy / m, remaining)
                if tau is None:
                    y, v = y + v * remaining + 0.5 * fy / m * remaining**2, \
                        v + fy / m * remaining
                    break
                y, v = y0, v + fy / m * tau
                t += tau
                remaining -= tau
                k, cn, t_h = c.stiffness_and_damping(m, self.radius, v)
                in_contact = True
                if record:
                    self.events.append(ContactEvent("onset", t, y, v, k, t_h))
                continue
            if self.film is not None and self.film.contact_damping == "gap":
                tau, d_end, v_end, left = _film_contact(y - y0, v, fy, m, k, cn, self.film,
                                                        remaining)
            else:
                c_film = self.film.coefficient(0.0) if self.film is not None else 0.0
                tau, d_end, v_end, left = _oscillator(y - y0, v, fy, m, k, cn + c_film,
                                                      remaining)
            y, v = y0 + d_end, v_end
            t += tau
            remaining -= tau
            if not left:
                break
            in_contact = False
            if record:
                self.events.append(ContactEvent("end", t, y, v, k))
            k, cn = 0.0, 0.0
        return y, v, replace(s, in_contact=in_contact, k_n=k, c_n=cn)


def _film_contact(d0: float, v0: float, f: float, m: float, k: float, cn: float,
                  film: FilmCorrection, dt: float):
    """The contact phase (as :func:`_oscillator`) with the film's damping at the actual gap,
    ``c(eta R + delta_n)`` (``[lubrication] contact_damping = "gap"``,
    :meth:`FilmCorrection.contact_coefficient`): in :data:`FILM_CONTACT_SUBSTEPS` sub-steps,
    each exact for ``c`` frozen at its mid gap (a half sub-step with ``c`` at its start
    predicts that gap)."""
    used, d, v = 0.0, d0, v0
    sub = dt / FILM_CONTACT_SUBSTEPS
    for _ in range(FILM_CONTACT_SUBSTEPS + 1):
        tau = min(sub, dt - used)
        if tau <= 0.0:
            break
        c = cn + film.contact_coefficient(d)
        _, d_mid, _, _ = _oscillator(d, v, f, m, k, c, 0.5 * tau)
        c = cn + film.contact_coefficient(d_mid)
        t1, d1, v1, left = _oscillator(d, v, f, m, k, c, tau)
        used += t1
        if left:
            return used, 0.0, v1, True
        d, v = d1, v1
    return dt, d, v, False


def _film_flight(y: float, v: float, f: float, m: float, film: FilmCorrection, y_wall: float,
                 y_hit: float, dt: float) -> tuple[float, float, float, bool]:
    """Free flight under the constant force ``f`` and the film's ``-c(h) v`` (``h = y -
    y_wall``), the mass ``m`` plus the film's unresolved inertia, for at most ``dt``:
    returns ``(tau, y, v, hit)``, the time used, the state then and whether the contact
    threshold ``y_hit`` was reached (then ``y = y_hit``). It also stops, early, when the gap
    leaves the activation band (the caller goes on with the plain free flight)."""
    used = 0.0
    for _ in range(FILM_MAX_SUBSTEPS):
        left = dt - used
        if left <= 0.0:
            break
        h = y - y_wall
        if h >= film.activation_gap and v >= 0.0:
            break
        room = max(y - y_hit, 1e-3 * film.cutoff)  # distance to the cut-off, floored
        tau = left if v == 0.0 else min(left, FILM_SUBSTEP_GAP * room / abs(v))
        tau = max(tau, min(left, 1e-12 * dt))
        h_mid = y + 0.5 * v * tau - y_wall
        c = film.coefficient(h_mid)  # frozen at the mid gap, as the film's inertia
        m_s = m + film.added_mass(h_mid)
        y1, v1 = _damped_flight(y, v, f, m_s, c, tau)
        if y1 <= y_hit:  # the threshold inside this sub-step: find it
            def above(t: float, y=y, v=v, c=c, m_s=m_s) -> float:
                return _damped_flight(y, v, f, m_s, c, t)[0] - y_hit

            s = brentq(above, 0.0, tau, xtol=1e-15 * max(tau, 1e-300),
                       rtol=4 * np.finfo(float).eps)
            _, v_hit = _damped_flight(y, v, f, m_s, c, s)
            return used + s, y_hit, v_hit, True
        y, v = y1, v1
        used += tau
    return used, y, v, False


def _damped_flight(y: float, v: float, f: float, m: float, c: float,
                   t: float) -> tuple[float, float]:
    """``m v' = f - c v`` from ``(y, v)`` after ``t``, exactly (constant acceleration when
    ``c = 0``)."""
    if c == 0.0:
        return y + v * t + 0.5 * f / m * t * t, v + f / m * t
    lam = c / m
    v_inf = f / c
    e = math.exp(-lam * t)
    return y + v_inf * t + (v - v_inf) * (-math.expm1(-lam * t)) / lam, v_inf + (v - v_inf) * e


def _free_hit_time(d: float, v: float, a: float, dt: float) -> float | None:
    """First time in (0, dt] at which ``d + v t + a t^2 / 2`` reaches 0 from above."""
    if d < 0.0 or (d == 0.0 and (v < 0.0 or (v == 0.0 and a < 0.0))):
        return 0.0  # already at or below the threshold and not leaving it
    if d == 0.0:  # just left a contact, moving up: back only if decelerated to it
        t_back = -2.0 * v / a if a < 0.0 else math.inf
        return t_back if t_back <= dt else None
    # roots of a/2 t^2 + v t + d = 0, numerically stable form
    if a == 0.0:
        return -d / v if v < 0 and -d / v <= dt else None
    disc = v * v - 2.0 * a * d
    if disc < 0.0:
        return None
    sq = math.sqrt(disc)
    q = -0.5 * (v + math.copysign(sq, v)) if v != 0 else -0.5 * sq
    roots = [r for r in ((q / (0.5 * a)) if a != 0 else math.inf, (d / q) if q != 0 else
                         math.inf) if 0.0 < r <= dt]
    return min(roots) if roots else None


def _damped_spring(z0: float, v0: float, g: float, w0: float, d_eq: float):
    """``t -> (d, d')`` of ``z'' + 2 g z' + w0^2 z = 0``, ``z = d - d_eq``, from ``(z0, v0)``:
    under-damped (``g < w0``), critically damped, or over-damped (``g > w0``: a film's
    damping at a small cut-off, ``c ~ eta^-3/2``, against a soft spring). Each branch in a
    form without cancellation: the over-damped slow rate ``-w0^2/(g + s)``, and the
    critical form where ``s t`` is too small for the two exponentials to be told apart."""
    if w0 > g:
        wd = math.sqrt(w0 * w0 - g * g)
        A, B = z0, (v0 + g * z0) / wd

        def under(t: float) -> tuple[float, float]:
            e = math.exp(-g * t)
            cs, sn = math.cos(wd * t), math.sin(wd * t)
            z = e * (A * cs + B * sn)
            zd = e * ((-g * A + wd * B) * cs + (-g * B - wd * A) * sn)
            return z + d_eq, zd

        return under
    s = math.sqrt(max(g * g - w0 * w0, 0.0))
    slow, fast = -w0 * w0 / (g + s), -g - s  # the roots -g + s and -g - s
    B = v0 + g * z0

    def over(t: float) -> tuple[float, float]:
        if s * t < 1e-6:  # critical (or nearly): z = e^{-g t} (z0 + B t) to O((s t)^2)
            e = math.exp(-g * t)
            return e * (z0 + B * t) + d_eq, e * (v0 - g * B * t)
        c1 = (v0 - fast * z0) / (slow - fast)
        c2 = z0 - c1
        e1, e2 = math.exp(slow * t), math.exp(fast * t)
        return c1 * e1 + c2 * e2 + d_eq, slow * c1 * e1 + fast * c2 * e2

    return over


def _oscillator(d0: float, v0: float, f: float, m: float, k: float, c: float, dt: float):
    """Contact phase ``m d'' + c d' + k d = f`` from ``(d0 <= 0, v0)`` for at most ``dt``.

    Returns ``(tau, d, v, left)``: the time spent in contact, the state then, and whether
    the gap reopened (``d = 0``, ``v > 0``) inside the step.
    """
    g = c / (2.0 * m)
    w0 = math.sqrt(k / m)
    d_eq = f / k
    z0 = d0 - d_eq
    state = _damped_spring(z0, v0, g, w0, d_eq)
    wd = math.sqrt(max(w0 * w0 - g * g, 0.0))

    d_end, v_end = state(dt)
    # the gap may reopen and close again within a step only if dt > half a period: the
    # driver keeps dt <= alpha T_H / N_c, so bracketing on a few sub-intervals suffices
    # (an over-damped contact crosses its equilibrium at most once)
    n_sub = max(8, int(math.ceil(8 * dt * wd / math.pi)))
    ts = np.linspace(0.0, dt, n_sub + 1)
    prev_t, prev_d = 0.0, d0
    for tt in ts[1:]:
        dd, _ = state(float(tt))
        if prev_d <= 0.0 < dd or (prev_d < 0.0 <= dd):
            root = brentq(lambda s: state(s)[0], prev_t, float(tt), xtol=1e-15 * max(dt, 1e-300),
                          rtol=4 * np.finfo(float).eps, maxiter=200)
            _, vr = state(root)
            return root, 0.0, vr, True
        prev_t, prev_d = float(tt), dd
    return dt, d_end, v_end, False
