"""The helper of case ``film-time-step`` (verification/cases/film_time_step.py)."""

from __future__ import annotations

import numpy as np
import pytest

from verification.cases.film_time_step import force_at_gaps


def test_force_at_gaps_is_exact_for_a_power_law_and_keeps_the_sign():
    """The film force is close to a power of the gap over a step: interpolating as one is
    exact for one, from unsorted samples, and keeps the force's sign."""
    gap = np.array([0.9, 0.5, 0.7, 0.3, 0.1])
    F = -2.5 * gap**-1.5
    got = force_at_gaps(gap, F, [0.8, 0.4, 0.2])
    assert got == pytest.approx(list(-2.5 * np.array([0.8, 0.4, 0.2])**-1.5), rel=1e-12)


def test_force_at_gaps_differs_from_linear_interpolation_where_it_matters():
    """Between 0.1 and 0.3 R a linear interpolation of h^-1.5 is 25 % off at 0.2 R; the
    power-law one is exact (the case compares forces to 2 %)."""
    gap = np.array([0.1, 0.3])
    F = gap**-1.5
    linear = float(np.interp(0.2, gap, F))
    assert abs(linear / 0.2**-1.5 - 1.0) > 0.2
    assert force_at_gaps(gap, F, [0.2])[0] == pytest.approx(0.2**-1.5, rel=1e-12)
