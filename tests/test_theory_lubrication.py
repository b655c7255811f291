"""The Stokes force on a cylinder approaching a wall (theory.lubrication): Jeffrey & Onishi's
exact coefficient against its published values and its small-gap expansion, the seed's
leading order, the derivatives the ODE integrators use."""

import math

import pytest

from theory import lubrication as L


@pytest.mark.parametrize("d_over_a, ref, leading", [
    (1.01, "13468.66", "13328.65"), (1.1, "465.931", "421.489"), (1.5, "57.8915", "37.699"),
    (2.0, "27.8675", "13.329"), (5.0, "9.57339", "1.666")])
def test_jeffrey_onishi_table(d_over_a, ref, leading):
    """The table of F_perp/(mu V) in verification/CASES.md (Jeffrey & Onishi 1981), to half
    a unit of the last printed digit."""

    def half_unit(text):
        return 0.5 * 10.0 ** -len(text.split(".")[1])

    assert L.jeffrey_onishi(d_over_a) == pytest.approx(
        float(ref), abs=half_unit(ref))
    assert L.leading_order_force_coefficient(d_over_a - 1.0) == pytest.approx(
        float(leading), abs=half_unit(leading))


@pytest.mark.parametrize("h", [1e-4, 1e-3, 1e-2])
def test_jeffrey_onishi_small_gap_series(h):
    """F = 3 sqrt(2) pi mu V (a/h)^(3/2) [1 + (21/20) h/a + (249/5600)(h/a)^2 + O(h^3)]."""
    series = 3 * math.sqrt(2) * math.pi * h**-1.5 * (1 + 21 / 20 * h + 249 / 5600 * h**2)
    rel = L.jeffrey_onishi(1.0 + h) / series - 1.0
    assert abs(rel) < 0.1 * h**3 + 1e-12
    # (1 + h) - 1 differs from h by round-off: ~1e-12 relative at h = 1e-4
    assert L.jeffrey_onishi_small_gap(1.0 + h) == pytest.approx(series, rel=1e-10)


def test_jeffrey_onishi_derivative():
    (f_jo, df_jo), (f_lead, df_lead) = L.FORCES["jeffrey-onishi"], L.FORCES["leading"]
    for h in (1e-4, 5e-3, 0.3, 4.0):
        dh = 1e-4 * h  # central difference: truncation ~1e-8, round-off ~1e-8
        fd = (f_jo(h + dh) - f_jo(h - dh)) / (2 * dh)
        assert df_jo(h) == pytest.approx(fd, rel=1e-7)
        fd = (f_lead(h + dh) - f_lead(h - dh)) / (2 * dh)
        assert df_lead(h) == pytest.approx(fd, rel=1e-7)


