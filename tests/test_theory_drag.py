"""The terminal-velocity estimate and the Stokes-number targeting (theory.drag): Faxen's
lambda(k) against its published values, the estimate reproduces Faxen at Re -> 0 and White's
correlation at Re >> 1 (the blend is their maximum), the St targeting round-trips to 1e-8,
and bad inputs are clear ValueErrors."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import FAST

from theory import dimensionless, drag


def _faxen_reference(k):
    """Faxen, as quoted by Happel & Brenner (verification/CASES.md): lambda = 4 pi / (ln(1/k)
    - 0.9157 + 1.7244 k^2 - 1.7302 k^4 + 2.4056 k^6 - 4.5913 k^8)."""
    return 4 * math.pi / (math.log(1 / k) - 0.9157 + 1.7244 * k**2 - 1.7302 * k**4
                          + 2.4056 * k**6 - 4.5913 * k**8)


@pytest.mark.parametrize("k,lam", [(0.05, 6.028966), (0.1, 8.950671), (0.2, 16.53279),
                                   (0.3, 29.16263)])
def test_faxen_lambda_values(k, lam):
    assert drag.faxen_lambda(k) == pytest.approx(_faxen_reference(k), rel=1e-14)
    assert drag.faxen_lambda(k) == pytest.approx(lam, rel=2e-6)


@pytest.mark.parametrize("k", [0.02, 0.05, 0.1, 0.2, 0.3])
def test_terminal_velocity_reproduces_faxen_at_tiny_re(k):
    R, rho_p, rho_f, g = 1e-3, 1100.0, 1000.0, 9.81
    mu = 50.0  # Re ~ 1e-7
    v = drag.terminal_velocity_estimate(R, rho_p, rho_f, mu, g, R / k)
    weight = (rho_p - rho_f) * g * math.pi * R**2
    assert dimensionless.reynolds_number(rho_f, 2 * R, v, mu) < 1e-5
    assert weight / (mu * v) == pytest.approx(_faxen_reference(k), rel=1e-12)
    assert v == pytest.approx(drag.faxen_terminal_velocity(R, rho_p, rho_f, mu, g, R / k),
                              rel=1e-12)


def test_terminal_velocity_follows_white_at_high_re_and_blend_is_max():
    R, rho_p, rho_f, g, mu = 1e-3, 8000.0, 1000.0, 9.81, 1e-4
    v = drag.terminal_velocity_estimate(R, rho_p, rho_f, mu, g, math.inf)
    re = dimensionless.reynolds_number(rho_f, 2 * R, v, mu)
    assert re > 1000
    weight = (rho_p - rho_f) * g * math.pi * R**2
    assert 0.5 * rho_f * v**2 * 2 * R * drag.white_drag_coefficient(re) == pytest.approx(
        weight, rel=1e-12)
    for vv in (1e-6, 1e-3, 0.1, 1.0):
        f_s = mu * vv * drag.faxen_lambda(0.05)
        f_i = 0.5 * rho_f * vv**2 * 2 * R * drag.white_drag_coefficient(
            dimensionless.reynolds_number(rho_f, 2 * R, vv, mu))
        assert drag.drag_force(vv, R, rho_f, mu, 20 * R) == pytest.approx(max(f_s, f_i),
                                                                           rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.05, 2000), st.floats(1e-4, 1e-2), st.floats(1.05, 20),
       st.floats(0.01, 0.4), st.floats(0.0, 1.0))
def test_st_targeting_round_trips(target, R, ratio, k, C_M):
    rho_f = 1000.0
    mu = drag.viscosity_for_stokes(target, R, ratio * rho_f, rho_f, 9.81, R / k, C_M)
    v = drag.terminal_velocity_estimate(R, ratio * rho_f, rho_f, mu, 9.81, R / k)
    assert dimensionless.stokes_number(ratio * rho_f, rho_f, 2 * R, v, mu, C_M) == pytest.approx(
        target, rel=1e-8)


@FAST
@given(st.floats(1e-4, 1.0), st.floats(1.01, 10))
def test_st_decreases_with_viscosity(mu, factor):
    def st_(m):
        v = drag.terminal_velocity_estimate(1e-3, 8000, 1000, m, 9.81, 0.02)
        return dimensionless.stokes_number(8000, 1000, 2 * 1e-3, v, m)
    assert st_(mu * factor) < st_(mu)


def test_drag_errors_are_clear_value_errors():
    with pytest.raises(ValueError, match="does not settle"):
        drag.terminal_velocity_estimate(1e-3, 900, 1000, 0.01, 9.81, 0.02)
    with pytest.raises(ValueError, match="Faxen"):
        drag.terminal_velocity_estimate(1e-3, 8000, 1000, 0.01, 9.81, 1.5e-3)
    with pytest.raises(ValueError, match="not reachable"):
        drag.viscosity_for_stokes(1e30, 1e-3, 8000, 1000, 9.81, 0.02)
    with pytest.raises(ValueError, match="mu"):
        drag.terminal_velocity_estimate(1e-3, 8000, 1000, math.nan, 9.81, 0.02)
