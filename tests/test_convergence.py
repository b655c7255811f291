"""Convergence tools: the NASA/Celik GCI fixture, exact orders on power laws, non-uniform
ratios, oscillatory and divergent detection, the convergence table and figure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from verification.convergence import (
    ConvergenceTable,
    convergence_figure,
    fitted_order,
    gci,
    pairwise_orders,
    richardson,
)

# NASA's example (NPARC tutorial, verification/CASES.md): phi_1 = 0.97050 on the finest grid, r = 2.
NASA = (0.97050, 0.96854, 0.96178)


def test_nasa_fixture_reproduced_to_printed_digits():
    g = gci(NASA, r=2)
    assert g.convergence == "monotonic"
    assert round(g.p, 4) == 1.7862
    assert round(g.phi_ext21, 6) == 0.971300
    # The definition that reproduces the printed digits: relative differences of the grid
    # solutions themselves, GCI_12 = Fs |(phi2-phi1)/phi1| / (r^p - 1) and
    # GCI_23 = Fs |(phi3-phi2)/phi2| / (r^p - 1), Fs = 1.25 (Celik's e_a, not e_ext).
    assert round(100 * g.gci_fine, 4) == 0.1031
    assert round(100 * g.gci_coarse, 4) == 0.3562
    # Asymptotic range check GCI_23 / (r^p GCI_12) ~ 1 (NASA prints 1.0020).
    assert round(g.asymptotic_ratio, 4) == 1.0020


def test_nasa_fixture_alternative_definitions_do_not_match():
    """Guard the choice above: the extrapolated-error form gives other digits."""
    g = gci(NASA, r=2)
    alt12 = 1.25 * g.e_ext21 * 100
    alt23 = 1.25 * g.e_ext32 * 100
    assert round(alt12, 4) != 0.1031 and round(alt23, 4) != 0.3562


def test_nasa_fixture_with_grid_sizes_in_any_order():
    g1 = gci(NASA, h=(1.0, 2.0, 4.0))
    g2 = gci(tuple(reversed(NASA)), h=(4.0, 2.0, 1.0))
    for g in (g1, g2):
        assert g.r21 == g.r32 == 2.0
        assert g.p == pytest.approx(1.78616959, rel=1e-8)
        assert g.gci_fine == pytest.approx(gci(NASA, r=2).gci_fine, rel=1e-14)


def test_richardson_matches_gci_extrapolation():
    g = gci(NASA, r=2)
    assert richardson(NASA[0], NASA[1], 2.0, g.p) == pytest.approx(g.phi_ext21, rel=1e-15)
    # exact for a pure power law
    h = np.array([0.1, 0.2])
    phi = 3.0 + 0.7 * h**2
    assert richardson(phi[0], phi[1], 2.0, 2.0) == pytest.approx(3.0, abs=1e-14)
    with pytest.raises(ValueError):
        richardson(1.0, 2.0, 1.0, 2.0)


orders = st.floats(0.5, 4.0)
consts = st.floats(1e-3, 1e3)
ratios = st.floats(1.2, 3.0)


@settings(max_examples=60, deadline=None)
@given(p=orders, c=consts, r1=ratios, r2=ratios, r3=ratios, h0=st.floats(1e-3, 1e-1))
def test_exact_orders_on_power_law(p, c, r1, r2, r3, h0):
    h = h0 * np.cumprod([1.0, r1, r2, r3])  # finest first, non-uniform ratios
    e = c * h**p
    np.testing.assert_allclose(pairwise_orders(h, e), p, rtol=1e-9)
    np.testing.assert_allclose(pairwise_orders(h[::-1], e[::-1]), p, rtol=1e-9)
    fit = fitted_order(h, e)
    assert fit.levels == 3 and fit.h == tuple(h[:3])
    assert fit.slope == pytest.approx(p, rel=1e-9)
    assert fit.constant == pytest.approx(c, rel=1e-6)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    assert fit.stderr < 1e-8


@settings(max_examples=60, deadline=None)
@given(p=orders, c=st.floats(0.01, 10.0), sign=st.sampled_from([-1.0, 1.0]),
       phi_exact=st.floats(0.5, 5.0), r21=ratios, r32=ratios)
def test_gci_recovers_order_and_limit_for_nonuniform_ratios(p, c, sign, phi_exact, r21, r32):
    h = np.array([1.0, r21, r21 * r32]) * 0.05
    phi = phi_exact + sign * c * h**p
    g = gci(phi, h)
    assert g.convergence == "monotonic"
    assert g.r21 == pytest.approx(r21) and g.r32 == pytest.approx(r32)
    assert g.p == pytest.approx(p, rel=1e-7)
    assert g.phi_ext21 == pytest.approx(phi_exact, rel=1e-9, abs=1e-12)
    assert g.phi_ext32 == pytest.approx(phi_exact, rel=1e-9, abs=1e-12)
    # On a pure power law the asymptotic ratio is |phi1/phi2| (GCIs are relative to phi).
    assert g.asymptotic_ratio == pytest.approx(abs(phi[0] / phi[1]), rel=1e-7)


def test_nonuniform_ratio_uses_celik_iteration_or_its_fallback():
    h = np.array([0.01, 0.02, 0.022])  # r21 = 2, r32 = 1.1
    g = gci(1.0 + h**1.5, h)
    assert g.solver == "fixed-point iteration" and g.iterations > 1
    assert g.p == pytest.approx(1.5, rel=1e-9)
    # r32 > r21^2: the fixed point is not contracting; the same equation is solved by brentq
    h = np.array([0.01, 0.011, 0.044])
    g = gci(1.0 + h**2, h)
    assert g.solver.startswith("brentq")
    assert g.p == pytest.approx(2.0, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(p=orders, r21=ratios, r32=ratios)
def test_oscillatory_convergence_detected_and_order_recovered(p, r21, r32):
    # Alternating-sign error: Celik's s = -1 branch is exact for this model.
    h = np.array([1.0, r21, r21 * r32]) * 0.1
    phi = 2.0 + np.array([1.0, -1.0, 1.0]) * 0.3 * h**p
    g = gci(phi, h)
    assert g.convergence == "oscillatory" and g.oscillatory and g.converged
    assert g.p == pytest.approx(p, rel=1e-7)
    assert any("oscillatory" in n for n in g.notes)


def test_divergence_and_degenerate_cases_reported():
    g = gci([1.0, 1.1, 1.15], r=2)  # differences grow with refinement
    assert g.convergence == "divergent" and not g.converged
    g = gci([1.0, 1.1, 1.05], r=2)  # differences alternate and grow
    assert g.convergence == "oscillatory-divergent"
    g = gci([1.0, 1.0, 1.2], r=2)
    assert g.convergence == "degenerate" and math.isnan(g.p)
    with pytest.raises(ValueError):
        gci([1.0, 2.0], r=2)
    with pytest.raises(ValueError):
        gci([1.0, 2.0, 3.0], h=[1.0, 1.0, 2.0])


def test_fit_uses_finest_three_levels_and_reports_quality():
    h = np.array([0.4, 0.2, 0.1, 0.05, 0.025])
    e = h**2
    e[0] *= 10.0  # pre-asymptotic coarsest level must not spoil the headline order
    fit = fitted_order(h, e)
    assert fit.slope == pytest.approx(2.0, rel=1e-12)
    assert fitted_order(h, e, levels=None).slope > 2.2
    assert fitted_order(h, e, levels=None).r_squared < 1.0
    noisy = fitted_order(h[2:], e[2:] * np.array([1.0, 1.3, 1.0]))
    assert noisy.stderr > 0 and noisy.r_squared < 1.0
    # non-positive errors: NaN (the case's check then fails), not an exception
    assert math.isnan(fitted_order([1.0, 0.5, 0.25], [1.0, 0.0, 0.1]).slope)
    assert math.isnan(pairwise_orders([1.0, 0.5], [0.0, 1.0])[0])


def test_convergence_table_rows_and_rates():
    t = ConvergenceTable()
    for n in (8, 16, 32, 48):  # last ratio is 1.5, not 2
        h = 1.0 / n
        t.add_level(h, u=2.0 * h**2, p=h, n=n)
    cols = t.columns()
    assert cols == ["level", "h", "n", "error u", "rate u", "error p", "rate p"]
    rows = t.rows()
    assert len(rows) == 4 and all(len(r) == len(cols) for r in rows)
    assert rows[0][4] == "-" and rows[0][6] == "-"
    assert [r[4] for r in rows[1:]] == ["2.00", "2.00", "2.00"]
    assert [r[6] for r in rows[1:]] == ["1.00", "1.00", "1.00"]
    assert t.fitted("u").slope == pytest.approx(2.0, rel=1e-12)
    fcols, frows = t.fit_rows()
    assert fcols[1] == "fitted order" and frows[1][1] == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError):
        t.add_level(0.01, u=1.0)  # quantities must match earlier levels


def test_convergence_table_through_case_context(tmp_path):
    from verification.case import CaseContext

    ctx = CaseContext(case_id="x", tier="quick", out_dir=tmp_path, params={})
    t = ConvergenceTable(info=())
    for h in (0.1, 0.05, 0.025):
        t.add_level(h, err=h**2)
    t.to_ctx(ctx, "T-CONV-1", "test table")
    md = (tmp_path / "tables" / "T-CONV-1.md").read_text()
    assert "| level | h | error err | rate err |" in md and "| 2.00 |" in md


def test_convergence_figure_has_fitted_slope_and_reference(tmp_path):
    h = np.array([0.1, 0.05, 0.025, 0.0125])
    fig = convergence_figure(h, {"u": 3 * h**2, "v": h**1}, title="t")
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["u (slope 2.00)", "v (slope 1.00)", "slope 2"]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    ref = ax.get_lines()[-1]
    x, y = ref.get_data()
    assert math.log(y[1] / y[0]) / math.log(x[1] / x[0]) == pytest.approx(2.0)
    fig.savefig(tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000
