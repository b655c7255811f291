"""The seed's contact model: a linear spring acting below a cut-off gap ``eta R``.

Gap ``delta_n = y_p - y_wall - (1 + eta) R``; while ``delta_n < 0`` the wall pushes with
``F = -k_n delta_n`` (plus ``-c_n d(delta_n)/dt`` when a dry restitution below 1 asks for a
dashpot). The stiffness is set at contact onset from the velocity ``V_c`` then:

    T_H = [((m/L) / E)^2 R / (2 V_c)]^(1/5),      k_n = (m/L) pi^2 / (alpha T_H)^2,

so that a dry, undamped contact lasts ``alpha T_H`` (seed, eqs. kn and Tc:
:func:`hertz_time`, :func:`spring_stiffness`, array functions; the ODE model
``theory.ode`` uses them too, so its spring is this one). The body is
integrated exactly through a contact for a force held constant over the step (see
``body.py``), so contact onset and end are events located inside a step, not found a step
late.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from theory.validation import checked_array, scalar_or_array


def hertz_time(mass_per_length, youngs_modulus, radius, v_c):
    """[Tc] Hertz-like contact time of the seed, ``T_H = [((m/L)/E)^2 R/(2 V_c)]^(1/5)``.

    ``mass_per_length`` is ``m/L = rho_p pi R^2`` (kg/m, the solid's mass, no added mass),
    ``youngs_modulus`` E (Pa), ``radius`` R (m), ``v_c`` the velocity at contact onset (m/s;
    only its magnitude enters, so a signed, downward ``V_c`` is accepted; 0 is refused).
    """
    m = checked_array("mass_per_length", mass_per_length, low=0.0)
    E = checked_array("youngs_modulus", youngs_modulus, low=0.0)
    R = checked_array("radius", radius, low=0.0)
    v = np.abs(checked_array("v_c", v_c))
    if np.any(v == 0.0):
        raise ValueError("v_c must be a finite, non-zero velocity (|v_c| > 0)")
    return scalar_or_array(((m / E) ** 2 * R / (2.0 * v)) ** 0.2)


def spring_stiffness(mass_per_length, alpha, t_h):
    """[kn] ``k_n = (m/L) pi^2/(alpha T_H)^2`` (N/m^2 per unit length): the stiffness whose
    dry contact time ``pi sqrt((m/L)/k_n)`` is ``alpha T_H``."""
    m = checked_array("mass_per_length", mass_per_length, low=0.0)
    alpha = checked_array("alpha", alpha, low=0.0)
    t_h = checked_array("t_h", t_h, low=0.0)
    return scalar_or_array(m * np.pi**2 / (alpha * t_h) ** 2)


@dataclass(frozen=True)
class SpringContact:
    eta: float
    alpha: float
    youngs_modulus: float
    steps_per_contact: int = 40
    dry_restitution: float = 1.0
    wall_y: float = 0.0
    # Floor on the onset speed used in T_H (T_H diverges as V_c -> 0, e.g. for a body
    # released in contact); a fraction of the reference speed sqrt(g R) of the scene.
    min_onset_speed: float = 1e-6

    def __post_init__(self) -> None:
        checks = [("eta", self.eta, 0.0, 1.0), ("alpha", self.alpha, 0.0, math.inf),
                  ("youngs_modulus", self.youngs_modulus, 0.0, math.inf),
                  ("dry_restitution", self.dry_restitution, 0.0, 1.0 + 1e-15)]
        for name, val, lo, hi in checks:
            if not (math.isfinite(val) and lo < val <= hi):
                raise ValueError(f"contact {name} = {val!r} must be in ({lo}, {hi}]")
        if self.steps_per_contact < 2:
            raise ValueError("contact steps_per_contact must be >= 2")

    def threshold(self, radius: float) -> float:
        """Centre height at which contact starts."""
        return self.wall_y + (1.0 + self.eta) * radius

    def gap(self, y: float, radius: float) -> float:
        return y - self.threshold(radius)

    def hertz_time(self, mass: float, radius: float, v_c: float) -> float:
        # hertz_time's formula on scalars (the time step asks for it every step, and the
        # array function's checks cost more than the arithmetic): E was checked here, the
        # speed is at least min_onset_speed; a mass or radius that is not > 0 still goes
        # through the checks (their message)
        speed = max(abs(v_c), self.min_onset_speed)
        if not (mass > 0.0 and radius > 0.0 and math.isfinite(mass * radius)):
            return float(hertz_time(mass, self.youngs_modulus, radius, speed))
        return ((mass / self.youngs_modulus) ** 2 * radius / (2.0 * speed)) ** 0.2

    def duration(self, mass: float, radius: float, v_c: float) -> float:
        """Dry contact duration ``alpha T_H``."""
        return self.alpha * self.hertz_time(mass, radius, v_c)

    def stiffness_and_damping(self, mass: float, radius: float, v_c: float
                              ) -> tuple[float, float, float]:
        """``(k_n, c_n, T_H)`` for a contact starting at speed ``v_c``."""
        t_h = self.hertz_time(mass, radius, v_c)
        k = float(spring_stiffness(mass, self.alpha, t_h))
        c = 0.0
        if self.dry_restitution < 1.0:
            # damping ratio giving restitution e for a linear spring-dashpot
            le = math.log(self.dry_restitution)
            zeta = -le / math.sqrt(math.pi**2 + le * le)
            c = 2.0 * zeta * math.sqrt(k * mass)
        return k, c, t_h

    def dt_limit(self, mass: float, radius: float, v: float) -> float:
        """Largest step while in (or entering) contact: ``alpha T_H / N_c``."""
        return self.duration(mass, radius, v) / self.steps_per_contact
