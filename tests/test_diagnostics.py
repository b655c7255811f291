"""Derived results: V_t, V_c, the approach velocities at given gaps, e, St."""

import math
from types import SimpleNamespace

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from core.diagnostics import derived_results, velocity_at_gap


def test_velocity_at_gap_interpolates_linearly_in_the_gap():
    gap = np.array([3.0, 2.0, 1.0, 0.5])
    v = np.array([-1.0, -0.9, -0.7, -0.6])
    assert velocity_at_gap(gap, v, 1.5) == -0.8
    assert velocity_at_gap(gap, v, 1.0) == -0.7
    assert math.isnan(velocity_at_gap(gap, v, 0.1))  # never reached


@given(st.floats(0.01, 0.99), st.floats(0.1, 10.0))
def test_velocity_at_gap_is_exact_for_a_velocity_linear_in_the_gap(level, slope):
    gap = np.linspace(1.0, 0.0, 37)
    v = -1.0 + slope * (1.0 - gap)
    assert math.isclose(velocity_at_gap(gap, v, level), -1.0 + slope * (1.0 - level),
                        rel_tol=1e-12, abs_tol=1e-12)


def test_approach_velocities_are_taken_before_contact_onset():
    # uniform deceleration toward the wall, contact at t = 1, rebound at t = 1.1
    t = np.linspace(0.0, 1.2, 1201)
    R = 1.0
    v = np.where(t < 1.0, -1.0 + 0.5 * t, 0.4)
    gap = np.where(t < 1.0, 2.0 - (t - 0.25 * t**2) * (2.0 - 0.01) / 0.75, 0.01)
    events = [SimpleNamespace(kind="onset", t=1.0, v=-0.5, k_n=1.0, t_h=1.0),
              SimpleNamespace(kind="end", t=1.1, v=0.4)]
    out = derived_results({"t": t, "v": v, "gap": gap}, events, radius=R, rho_p=8.0,
                          rho_f=1.0, mu=0.1)
    # the gap reaches R where t - t^2/4 = 0.75/1.99, i.e. before the onset
    t1 = 2.0 - 2.0 * math.sqrt(1.0 - 0.75 / 1.99)
    assert math.isclose(out["V_gap_1R"], -1.0 + 0.5 * t1, abs_tol=1e-5)
    assert out["V_gap_0p1R"] > out["V_gap_1R"]  # slower nearer the wall
    assert out["V_t"] == -1.0 and out["e"] == 0.4
