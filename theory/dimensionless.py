"""The seed's dimensionless groups and the masses they are built from (seed, below eqs. St
and motion), for every caller: the DNS's derived results (``core.diagnostics``), the
Stokes-number targeting (``theory.drag``), the ODE model (``theory.ode``), the cases.

* ``rho* = rho_p + C_M rho_f``: particle density plus added mass (``C_M = 1``, the
  unbounded cylinder);
* ``m* = rho* pi R^2``: mass per unit length with added mass;
* [St] ``St = rho* D V_t / (9 mu)``;
* [Re] ``Re = rho_f D V_t / mu``.

SI units; ``v_t`` is a speed (a magnitude). Numbers or numpy arrays (broadcast); a value
outside its range raises ``ValueError`` naming it (:mod:`theory.validation`). The
operation order is part of the contract: ``core.diagnostics`` reports these St and Re for
every DNS, and the St targeting solves for the viscosity through them, so a rewrite of an
expression would move the DNS's numbers by round-off.
"""

from __future__ import annotations

import numpy as np

from theory.validation import checked_array, scalar_or_array

__all__ = ["effective_density", "added_mass_per_length", "stokes_number", "reynolds_number"]


def effective_density(rho_p, rho_f, C_M=1.0):
    """``rho* = rho_p + C_M rho_f`` (below eq. St): particle density plus added mass."""
    rho_p = checked_array("rho_p", rho_p, low=0.0)
    rho_f = checked_array("rho_f", rho_f, low=0.0, low_open=False)
    C_M = checked_array("C_M", C_M, low=0.0, low_open=False)
    return scalar_or_array(rho_p + C_M * rho_f)


def added_mass_per_length(rho_p, rho_f, radius, C_M=1.0):
    """``m* = rho* pi R^2`` (below eq. motion), mass per unit length with added mass."""
    radius = checked_array("radius", radius, low=0.0)
    return scalar_or_array(np.asarray(effective_density(rho_p, rho_f, C_M)) * np.pi * radius**2)


def stokes_number(rho_p, rho_f, diameter, v_t, mu, C_M=1.0):
    """[St] ``St = rho* D V_t / (9 mu)`` with ``rho* = rho_p + C_M rho_f``; ``v_t`` a speed."""
    diameter = checked_array("diameter", diameter, low=0.0)
    v_t = checked_array("v_t", v_t, low=0.0)
    mu = checked_array("mu", mu, low=0.0)
    rho_star = np.asarray(effective_density(rho_p, rho_f, C_M))
    return scalar_or_array(rho_star * diameter * v_t / (9.0 * mu))


def reynolds_number(rho_f, diameter, v_t, mu):
    """[Re] ``Re = rho_f D V_t / mu``; ``v_t`` a speed."""
    rho_f = checked_array("rho_f", rho_f, low=0.0, low_open=False)
    diameter = checked_array("diameter", diameter, low=0.0)
    v_t = checked_array("v_t", v_t, low=0.0)
    mu = checked_array("mu", mu, low=0.0)
    return scalar_or_array(rho_f * diameter * v_t / mu)
