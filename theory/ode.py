"""Lubrication/spring ODE model of the seed's rebound: the reduced model that the seed's
closed forms are derived from, solved numerically with event detection.

    m* zeta'' = F_lub(zeta, zeta') + F_contact(zeta) + F_dashpot          [motion], [damp_oscill]

``zeta = y_p - R`` is the gap (upward positive), ``V = zeta'`` is signed (``< 0`` toward
the wall). The body starts at the terminal velocity ``V = -V_t`` from ``zeta0`` (default R,
the seed's "V ~ V_t at zeta ~ R"); gravity and the unbounded drag are taken as balanced
(the seed's assumption below eq. motion), so only the wall-induced force acts.

Lubrication force per unit length, ``F_lub = -mu f(zeta/R) V`` (``f`` from
:mod:`theory.lubrication`):

* ``"leading"``: eq. Flub, ``f = (6/sqrt 2) pi (R/zeta)^(3/2)`` (thin-gap limit);
* ``"jeffrey-onishi"``: the exact Stokes force on a cylinder moving normal to a wall
  (Jeffrey & Onishi, Q. J. Mech. Appl. Math. 34, 1981),
  ``f = 4 pi / (alpha - tanh alpha)``, ``cosh alpha = d/a = 1 + zeta/R``.

Contact, while ``delta_n = zeta - eta R < 0``: ``F_c = -k_n delta_n`` (linear spring), an
optional dashpot ``-c_d V``, and lubrication either frozen at ``zeta = eta R`` (the seed's
damped oscillator [damp_oscill], ``"frozen"``) or evaluated along the motion (``"along"``).
The stiffness is given directly or from the seed's rule [kn], [Tc]
``k_n = (m/L) pi^2/(alpha T_H)^2``, ``T_H = [((m/L)/E)^2 R/(2 V_c)]^(1/5)`` with ``V_c``
the speed at contact onset, so ``tau0 = pi sqrt(m*/k_n)`` scales as ``V_c^(-1/5)``: the
functions of the solver's contact model (:mod:`core.contact`), so the ODE's spring is the
DNS's.

Nondimensionalization (used inside, and for the dimensionless API): lengths by R,
velocities by V_t, times by R/V_t, forces per length by m* V_t^2/R. The lubrication
coefficient becomes ``c(zeta) = 2 f(zeta)/(9 pi St)`` (``St = rho* D V_t/(9 mu)``,
``m* = rho* pi R^2``), the spring ``omega = pi/(2 T)`` with ``T = tau0 V_t/D``, and the
dashpot ``c_d R/(m* V_t)``.

Phases and how they are solved (:func:`solve`):

1. Approach. ``F_lub`` is linear in V, so ``m* dV/dzeta = -mu f(zeta)`` and
   ``V(zeta) = -V_t + (mu/m*) int_zeta^zeta0 f``: ``approach="zeta"`` (default) integrates
   this in ``s = ln zeta`` with ``solve_ivp`` and an event ``V = 0`` (the body stops before
   contact: no rebound, ``e = 0``), exact and insensitive to the infinite time that
   stopping takes; ``approach="time"`` integrates ``(zeta, V)`` in time (explicit
   ``DOP853``: the approach is not stiff) with events for contact onset and for
   ``|V| < 1e-9 V_t`` (stopped; a rebound slower than ``1e-9 V_t`` also counts as none).
   With the leading-order force the exact result is
   ``V_c/V_t = 1 - (St_c/St)(1 - sqrt(eta R/zeta0))``, ``St_c = 8/(3 sqrt 2) eta^(-1/2)``:
   the seed's ``1 - St_c/St`` is its ``zeta0 -> infinity`` limit and at ``zeta0 = R`` it
   drops ``(St_c/St) sqrt(eta)`` (see :func:`theory.seed.vc_over_vt_leading_order`).
   For any force of this form, ``V_c/V_t = 1 - St_c,eff/St`` with
   ``St_c,eff = (2/(9 pi)) int_eta^(zeta0/R) f`` (:func:`critical_stokes_effective`).
2. Contact, from ``delta = 0`` at ``V_c`` to the event ``delta = 0`` rising (contact end,
   ``V_r``), with ``contact="ode"`` (default; DOP853 when the lubrication is frozen, LSODA
   with the analytic Jacobian when it follows the motion) or ``contact="analytic"``
   (frozen lubrication only: the damped-oscillator closed form, ``tau = pi/omega_d``,
   ``V_r/V_c = -exp(-c tau/2m*)``). An overdamped contact never returns to ``delta = 0``:
   no rebound (exact criterion ``c >= 2 sqrt(k m*)`` when frozen, a time limit otherwise).

``e = -V_r/V_t``; ``tau`` is the time spent with ``delta < 0`` (the seed's ``t_c``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import quad, solve_ivp

from core.contact import hertz_time, spring_stiffness
from theory import dimensionless, seed
from theory.lubrication import FORCES, LUBRICATION_FORMS
from theory.validation import check_choice, checked_array

CONTACT_LUBRICATION = ("frozen", "along")
_V_STOP = 1e-9  # |V|/V_t below which the time-domain approach counts as stopped

__all__ = [
    "CONTACT_LUBRICATION", "critical_stokes_effective", "ReboundProblem", "Scene",
    "ReboundResult", "solve", "e_of_st", "dashpot_for_dry_restitution",
]


# --------------------------------------------------------------------------- approach

def critical_stokes_effective(eta, zeta0=1.0, lubrication="leading"):
    """``St_c,eff = (2/(9 pi)) int_eta^zeta0 f(h) dh``: the approach ODE gives exactly
    ``V_c/V_t = 1 - St_c,eff/St`` (``eta``, ``zeta0`` in units of R). Closed form for
    ``"leading"``: ``(8/(3 sqrt 2)) (eta^(-1/2) - zeta0^(-1/2))``; quadrature (in ``ln h``)
    for ``"jeffrey-onishi"``, which grows without bound as ``zeta0 -> infinity``
    (``f ~ 4 pi/ln(2 zeta/R)``: the 2D Stokes drag is not a wall effect)."""
    eta = float(checked_array("eta", eta, low=0.0))
    zeta0 = float(checked_array("zeta0", zeta0, low=eta))
    check_choice("lubrication", lubrication, LUBRICATION_FORMS)
    if lubrication == "leading":
        return seed.GAMMA_DISC * (eta**-0.5 - zeta0**-0.5)
    f_jo = FORCES["jeffrey-onishi"][0]
    val, _ = quad(lambda s: f_jo(math.exp(s)) * math.exp(s), math.log(eta), math.log(zeta0),
                  epsabs=0.0, epsrel=1e-12, limit=200)
    return 2.0 * val / (9.0 * math.pi)


# --------------------------------------------------------------------------- inputs

def _pos(name: str, x, *, allow_zero: bool = False) -> float:
    return float(checked_array(name, x, low=0.0, low_open=not allow_zero))


@dataclass(frozen=True)
class ReboundProblem:
    """Dimensionless scene (lengths in R, velocities in V_t, the disc's ``m* = rho* pi R^2``).

    St: Stokes number ``rho* D V_t/(9 mu)``.
    eta: contact cut-off ``eta R`` over R.
    contact_time: ``tau0 V_t/D`` of the undamped spring, ``tau0 = pi sqrt(m*/k_n)``, at a
        contact speed ``|V_c| = V_t``; ``None`` for an approach-only problem.
    contact_time_exponent: ``tau0 ~ (|V_c|/V_t)^p``; 0 for a fixed ``k_n``, ``-1/5`` for the
        seed's Hertz rule (``k_n`` from ``T_H(V_c)``).
    zeta0: starting gap over R (starts at ``V = -V_t``).
    lubrication: ``"leading"`` (eq. Flub) or ``"jeffrey-onishi"`` (exact Stokes).
    contact_lubrication: ``"frozen"`` at ``zeta = eta R`` (eq. damp_oscill) or ``"along"``.
    dashpot: ``c_d R/(m* V_t)`` (0: elastic contact, the seed's choice).
    """

    St: float
    eta: float
    contact_time: float | None = None
    contact_time_exponent: float = 0.0
    zeta0: float = 1.0
    lubrication: str = "leading"
    contact_lubrication: str = "frozen"
    dashpot: float = 0.0

    def __post_init__(self):
        _pos("St", self.St)
        eta = _pos("eta", self.eta)
        z0 = _pos("zeta0", self.zeta0)
        if z0 <= eta:
            raise ValueError(f"zeta0 must be > eta (start above the cut-off); got zeta0={z0!r}"
                             f" <= eta={eta!r}")
        if self.contact_time is not None:
            _pos("contact_time", self.contact_time)
        checked_array("contact_time_exponent", self.contact_time_exponent)
        _pos("dashpot", self.dashpot, allow_zero=True)
        check_choice("lubrication", self.lubrication, LUBRICATION_FORMS)
        check_choice("contact_lubrication", self.contact_lubrication, CONTACT_LUBRICATION)


@dataclass(frozen=True)
class Scene:
    """Dimensional scene (SI units, per unit length of cylinder).

    mu: viscosity (Pa s); radius: R (m); rho_p, rho_f: densities (kg/m^3); v_t: terminal
    speed (m/s, > 0); eta: cut-off over R; C_M: added-mass coefficient (seed: 1).
    zeta0: starting gap (m), default R.
    Contact stiffness: ``k_n`` (N/m^2) directly, or ``alpha`` with ``youngs_modulus`` (Pa)
    for the seed's rule evaluated at the contact-onset speed; neither: approach only.
    dashpot: ``c_d`` (N s/m^2). lubrication, contact_lubrication: as in ReboundProblem.
    """

    mu: float
    radius: float
    rho_p: float
    rho_f: float
    v_t: float
    eta: float
    C_M: float = 1.0
    zeta0: float | None = None
    k_n: float | None = None
    alpha: float | None = None
    youngs_modulus: float | None = None
    dashpot: float = 0.0
    lubrication: str = "leading"
    contact_lubrication: str = "frozen"

    def __post_init__(self):
        for name in ("mu", "radius", "rho_p", "v_t", "eta"):
            _pos(name, getattr(self, name))
        _pos("rho_f", self.rho_f, allow_zero=True)
        _pos("C_M", self.C_M, allow_zero=True)
        if self.k_n is not None and (self.alpha is not None or self.youngs_modulus is not None):
            raise ValueError("give either k_n or (alpha, youngs_modulus), not both")
        if (self.alpha is None) != (self.youngs_modulus is None):
            raise ValueError("alpha and youngs_modulus must be given together")
        self.problem()  # validates the rest

    @property
    def diameter(self) -> float:
        return 2.0 * self.radius

    @property
    def rho_star(self) -> float:
        return float(dimensionless.effective_density(self.rho_p, self.rho_f, self.C_M))

    @property
    def m_star(self) -> float:
        return float(dimensionless.added_mass_per_length(self.rho_p, self.rho_f, self.radius,
                                                         self.C_M))

    @property
    def mass_per_length(self) -> float:
        return self.rho_p * math.pi * self.radius**2

    @property
    def St(self) -> float:
        return float(dimensionless.stokes_number(self.rho_p, self.rho_f, self.diameter,
                                                 self.v_t, self.mu, self.C_M))

    @property
    def Re(self) -> float:
        return float(dimensionless.reynolds_number(self.rho_f, self.diameter, self.v_t,
                                                   self.mu))

    def with_stokes(self, St: float) -> Scene:
        """The same scene with the viscosity set so that its Stokes number is ``St``."""
        St = _pos("St", St)
        return replace(self, mu=self.rho_star * self.diameter * self.v_t / (9.0 * St))

    def problem(self) -> ReboundProblem:
        T = None
        p = 0.0
        if self.k_n is not None:
            T = float(seed.contact_time(self.m_star, self.k_n)) * self.v_t / self.diameter
        elif self.alpha is not None:
            m = self.mass_per_length
            t_h = hertz_time(m, self.youngs_modulus, self.radius, self.v_t)
            k_ref = spring_stiffness(m, self.alpha, t_h)
            T = float(seed.contact_time(self.m_star, k_ref)) * self.v_t / self.diameter
            p = -0.2  # T_H ~ V_c^(-1/5), tau0 ~ T_H
        z0 = self.radius if self.zeta0 is None else _pos("zeta0", self.zeta0)
        return ReboundProblem(
            St=self.St, eta=self.eta, contact_time=T, contact_time_exponent=p,
            zeta0=z0 / self.radius, lubrication=self.lubrication,
            contact_lubrication=self.contact_lubrication,
            dashpot=_pos("dashpot", self.dashpot, allow_zero=True) * self.radius
            / (self.m_star * self.v_t))


def dashpot_for_dry_restitution(e_dry: float, contact_time: float) -> float:
    """Dimensionless dashpot ``c_d R/(m* V_t)`` giving the dry restitution ``e_dry`` to a
    spring of undamped contact time ``contact_time = tau0 V_t/D`` (no fluid):
    ``e_dry = exp(-zeta_d pi/sqrt(1 - zeta_d^2))``, ``c = 2 zeta_d omega``."""
    e_dry = float(checked_array("e_dry", e_dry, low=0.0, high=1.0))
    omega = math.pi / (2.0 * _pos("contact_time", contact_time))
    ln = -math.log(e_dry)
    return 2.0 * omega * ln / math.sqrt(math.pi**2 + ln**2)


# --------------------------------------------------------------------------- result

@dataclass(frozen=True)
class ReboundResult:
    """Outcome of one rebound. Ratios are signed as in the seed: ``V_c/V_t >= 0``,
    ``V_r/V_c <= 0``, ``e = -V_r/V_t >= 0``.

    Vc_over_Vt, Vr_over_Vc, e; tc_VtD: time in contact ``tau V_t/D`` (nan without contact,
    inf if the contact never ends); reached_contact, rebounded; zeta_stop: gap over R where
    the body stopped (nan if it reached contact); delta_max: largest overlap over R;
    spring_time_VtD: ``tau0 V_t/D`` of the spring at the actual contact speed; nfev: RHS
    evaluations; diameter, v_t: scales for the SI properties (2 and 1 for a dimensionless
    problem, i.e. units of R and V_t).
    """

    problem: ReboundProblem
    Vc_over_Vt: float
    Vr_over_Vc: float
    e: float
    tc_VtD: float
    reached_contact: bool
    rebounded: bool
    zeta_stop: float
    delta_max: float
    spring_time_VtD: float
    nfev: int
    diameter: float = 2.0
    v_t: float = 1.0

    @property
    def V_t(self) -> float:
        return -self.v_t

    @property
    def V_c(self) -> float:
        return -self.v_t * self.Vc_over_Vt

    @property
    def V_r(self) -> float:
        return self.e * self.v_t

    @property
    def tau(self) -> float:
        """Contact time ``tau`` (s for a Scene; units of R/V_t for a ReboundProblem)."""
        return self.tc_VtD * self.diameter / self.v_t


# --------------------------------------------------------------------------- solver

def _coef(problem: ReboundProblem):
    """Dimensionless lubrication coefficient c(h) and dc/dh, ``c = 2 f/(9 pi St)``."""
    f, df = FORCES[problem.lubrication]
    k = 2.0 / (9.0 * math.pi * problem.St)
    return (lambda h: k * f(h)), (lambda h: k * df(h))


def _approach_zeta(problem, c, rtol, atol):
    """Integrate ``dV/ds = -c(e^s) e^s``, ``s = ln zeta``, from zeta0 down to eta."""

    def rhs(s, y):
        h = math.exp(s)
        return [-c(h) * h]

    def stopped(s, y):
        return y[0]

    stopped.terminal, stopped.direction = True, 1.0
    sol = solve_ivp(rhs, (math.log(problem.zeta0), math.log(problem.eta)), [-1.0],
                    method="DOP853", events=stopped, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"approach integration failed: {sol.message}")
    if sol.t_events[0].size:
        return 0.0, math.exp(float(sol.t_events[0][0])), sol.nfev
    return -float(sol.y[0, -1]), math.nan, sol.nfev


def _approach_time(problem, c, rtol, atol):
    """Integrate ``(zeta, V)`` in time with events for contact and stopping. Not stiff:
    the velocity relaxes on the time the gap takes to close, so an explicit method wins
    (measured: DOP853 ~20x faster than Radau with the analytic Jacobian, same accuracy)."""
    eta = problem.eta

    def rhs(t, y):
        return [y[1], -c(y[0]) * y[1]]

    def contact(t, y):
        return y[0] - eta

    def stopped(t, y):
        return y[1] + _V_STOP

    contact.terminal, contact.direction = True, -1.0
    stopped.terminal, stopped.direction = True, 1.0
    sol = solve_ivp(rhs, (0.0, 1e9), [problem.zeta0, -1.0], method="DOP853",
                    events=[contact, stopped], rtol=rtol, atol=[atol * eta, atol * 1e-2])
    if not sol.success:
        raise RuntimeError(f"approach integration failed: {sol.message}")
    nfev = sol.nfev
    if sol.t_events[0].size:
        return -float(sol.y_events[0][0][1]), math.nan, nfev
    if sol.t_events[1].size:
        return 0.0, float(sol.y_events[1][0][0]), nfev
    raise RuntimeError("approach: neither contact nor stop within the time limit")


def _contact_analytic(vc, omega, ctot):
    """Damped oscillator ``d'' + c d' + w^2 d = 0``, ``d(0) = 0``, ``d'(0) = -vc``."""
    g = 0.5 * ctot
    if g == omega:  # critical: d = -vc t exp(-g t), never back to 0
        return math.inf, 0.0, vc / (g * math.e)
    if g > omega:  # overdamped: d = -vc (e^(r1 t) - e^(r2 t))/(r1 - r2), one zero
        q = math.sqrt(g * g - omega * omega)
        r1, r2 = -g + q, -g - q
        t_max = math.log(r2 / r1) / (r1 - r2)
        return math.inf, 0.0, vc * (math.exp(r1 * t_max) - math.exp(r2 * t_max)) / (r1 - r2)
    wd = math.sqrt(omega * omega - g * g)
    t_end = math.pi / wd
    t_max = math.atan2(wd, g) / wd
    dmax = vc / wd * math.exp(-g * t_max) * math.sin(wd * t_max)
    return t_end, vc * math.exp(-g * t_end), dmax


def _contact_ode(problem, vc, omega, c, dc, rtol, method):
    """Integrate ``(delta, V)`` from contact onset; returns (duration, V_r, delta_max, nfev)."""
    eta, cd, w2 = problem.eta, problem.dashpot, omega * omega
    floor = 1e-12 * eta  # the lubrication forbids zeta <= 0; guard trial steps only
    if problem.contact_lubrication == "frozen":
        c0 = c(eta)

        def rhs(t, y):
            return [y[1], -(c0 + cd) * y[1] - w2 * y[0]]

        def jac(t, y):
            return [[0.0, 1.0], [-w2, -(c0 + cd)]]
    else:
        def rhs(t, y):
            h = max(eta + y[0], floor)
            return [y[1], -(c(h) + cd) * y[1] - w2 * y[0]]

        def jac(t, y):
            h = max(eta + y[0], floor)
            return [[0.0, 1.0], [-dc(h) * y[1] - w2, -(c(h) + cd)]]

    def end(t, y):
        return y[0]

    def turn(t, y):
        return y[1]

    end.terminal, end.direction = True, 1.0
    turn.terminal, turn.direction = False, 1.0
    c_eta = c(eta) + cd
    period = math.pi / omega
    t_lim = 200.0 * (period + c_eta / w2)  # an overdamped contact never ends: give up here
    if method is None:
        # frozen: linear and non-stiff (the overdamped case never gets here); along: stiff
        # once the overlap squeezes the gap toward 0, where LSODA switches to BDF
        method = "DOP853" if problem.contact_lubrication == "frozen" else "LSODA"
    kw = {"jac": jac} if method in ("Radau", "BDF", "LSODA") else {}
    scale = vc / omega
    sol = solve_ivp(rhs, (0.0, t_lim), [0.0, -vc], method=method, events=[end, turn],
                    rtol=rtol, atol=[1e-3 * rtol * scale, 1e-3 * rtol * vc],
                    first_step=min(1e-2 * period, 1e-2 / max(c_eta, 1e-300)), **kw)
    if not sol.success:
        raise RuntimeError(f"contact integration failed: {sol.message}")
    dmax = -float(sol.y_events[1][0][0] if sol.t_events[1].size else np.min(sol.y[0]))
    if sol.t_events[0].size:
        return float(sol.t_events[0][0]), float(sol.y_events[0][0][1]), dmax, sol.nfev
    return math.inf, 0.0, dmax, sol.nfev


def solve(problem: ReboundProblem | Scene, *, approach: str = "zeta", contact: str = "ode",
          rtol: float = 1e-10, atol: float = 1e-12, method: str | None = None
          ) -> ReboundResult:
    """Solve one rebound (see the module docstring for the phases and methods).

    problem: a dimensionless :class:`ReboundProblem` or a dimensional :class:`Scene`.
    approach: ``"zeta"`` (exact quadrature form, default) or ``"time"``.
    contact: ``"ode"`` (default) or ``"analytic"`` (frozen lubrication only).
    rtol, atol: tolerances of ``solve_ivp`` (atol relative to the state scales).
    method: ``solve_ivp`` method for the contact phase (default: DOP853 frozen, LSODA along).
    """
    scales = {}
    if isinstance(problem, Scene):
        scales = {"diameter": problem.diameter, "v_t": problem.v_t}
        problem = problem.problem()
    check_choice("approach", approach, ("zeta", "time"))
    check_choice("contact", contact, ("ode", "analytic"))
    rtol = _pos("rtol", rtol)
    atol = _pos("atol", atol)
    if contact == "analytic" and problem.contact_lubrication != "frozen":
        raise ValueError("contact='analytic' requires contact_lubrication='frozen'")
    c, dc = _coef(problem)
    if approach == "zeta":
        vc, zstop, nfev = _approach_zeta(problem, c, rtol, atol)
    else:
        vc, zstop, nfev = _approach_time(problem, c, rtol, atol)
    nan = math.nan
    common = dict(problem=problem, Vc_over_Vt=vc, zeta_stop=zstop, **scales)
    if vc <= 0.0:
        return ReboundResult(Vr_over_Vc=nan, e=0.0, tc_VtD=nan, reached_contact=False,
                             rebounded=False, delta_max=0.0, spring_time_VtD=nan, nfev=nfev,
                             **common)
    if problem.contact_time is None:
        return ReboundResult(Vr_over_Vc=nan, e=nan, tc_VtD=nan, reached_contact=True,
                             rebounded=False, delta_max=nan, spring_time_VtD=nan, nfev=nfev,
                             **common)
    T = problem.contact_time * vc**problem.contact_time_exponent
    omega = math.pi / (2.0 * T)  # half period 2T in units of R/V_t
    ctot = c(problem.eta) + problem.dashpot
    if problem.contact_lubrication == "frozen" and 0.5 * ctot >= omega:
        # critically/over-damped linear oscillator: delta returns to 0 only as t -> inf
        duration, vr, dmax = _contact_analytic(vc, omega, ctot)
    elif contact == "analytic":
        duration, vr, dmax = _contact_analytic(vc, omega, ctot)
    else:
        duration, vr, dmax, n = _contact_ode(problem, vc, omega, c, dc, rtol, method)
        nfev += n
    # a creeping overdamped contact can graze delta = 0 with V ~ 0: that is no rebound
    rebounded = bool(math.isfinite(duration) and vr > _V_STOP)
    if not rebounded:
        duration, vr = math.inf, 0.0
    return ReboundResult(Vr_over_Vc=-vr / vc, e=vr, tc_VtD=0.5 * duration,
                         reached_contact=True, rebounded=rebounded, delta_max=dmax,
                         spring_time_VtD=T, nfev=nfev, **common)


def e_of_st(St, template: ReboundProblem | Scene, **solve_kw) -> np.ndarray:
    """``e`` over an array of Stokes numbers: ``template`` with St replaced (for a
    :class:`Scene`, through the viscosity, everything else fixed). Extra keywords go to
    :func:`solve`."""
    St = checked_array("St", St, low=0.0)
    out = np.empty(St.shape)
    for i, s in np.ndenumerate(St):
        p = template.with_stokes(s) if isinstance(template, Scene) else replace(template, St=s)
        out[i] = solve(p, **solve_kw).e
    return out
