"""The sub-grid film correction (core/film.py) and the body's integration of it
(core/body.py): the grid's resolved fraction, the correction's coefficient, and the
approach and contact against an accurate ODE solution of the same equations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from core.body import BodyState, RigidDisc
from core.contact import SpringContact
from core.film import (
    NECK_RESOLVED_FRACTION,
    RESOLVED_FRACTION,
    FilmCorrection,
    neck_resolved_fraction,
    resolved_fraction,
)
from theory.lubrication import jeffrey_onishi

R, MU, ETA = 1e-3, 0.017, 0.01


def film(spacing=2 * R / 15, cells=4.0, eta=ETA, rho_f=0.0):
    return FilmCorrection(mu=MU, radius=R, eta=eta, spacing=spacing, activation_cells=cells,
                          rho_f=rho_f)


@pytest.mark.parametrize("rows", sorted(RESOLVED_FRACTION))
def test_the_resolved_fraction_interpolates_its_table_and_has_the_right_limits(rows):
    for s, r in RESOLVED_FRACTION[rows]:
        assert resolved_fraction(s, rows) == pytest.approx(r, rel=1e-12)
    s = np.geomspace(1e-4, 1e3, 400)
    r = np.array([resolved_fraction(x, rows) for x in s])
    assert np.all(np.diff(r) > 0) and r[0] > 0 and r[-1] < 1
    assert resolved_fraction(1e3, rows) == pytest.approx(1.0, abs=1e-3)  # ~1 - c/s
    assert resolved_fraction(0.0, rows) == 0.0


def test_the_tables_differ_only_where_the_disc_reaches_into_the_unforced_row():
    """From one cell across the gap on, the disc is above the first row: the IBM forces the
    same unknowns with the row unforced or not, so the two tables are the same numbers;
    below, the unforced row holds less of the film (the correction adds more)."""
    one, zero = dict(RESOLVED_FRACTION[1]), dict(RESOLVED_FRACTION[0])
    assert one.keys() == zero.keys()
    for s in one:
        if s >= 1.0:
            assert one[s] == zero[s], s
        else:
            assert 0.0 < one[s] < zero[s], s
    with pytest.raises(ValueError, match="unforced_wall_rows"):
        resolved_fraction(0.5, 2)
    with pytest.raises(ValueError, match="unforced_wall_rows"):
        FilmCorrection(mu=MU, radius=R, eta=ETA, spacing=2 * R / 15, activation_cells=4.0,
                       unforced_wall_rows=3)


def test_the_coefficient_adds_what_the_grid_misses_and_saturates_at_the_cutoff():
    f = film()
    for h_over_r in (0.02, 0.1, 0.3):
        h = h_over_r * R
        exact = MU * float(jeffrey_onishi(1.0 + h_over_r))
        assert f.coefficient(h) == pytest.approx(exact * (1 - resolved_fraction(h / f.spacing)),
                                                 rel=1e-12)
    assert f.coefficient(0.5 * f.cutoff) == f.coefficient(f.cutoff) == f.coefficient(0.0)
    assert f.coefficient(f.activation_gap) == 0.0 and f.coefficient(2 * R) == 0.0


@pytest.mark.parametrize("kw, word", [({"cells": 0.05}, "not above the cut-off"),
                                      ({"spacing": -1.0}, "spacing")])
def test_a_correction_that_cannot_act_is_refused(kw, word):
    with pytest.raises(ValueError, match=word):
        film(**kw)


def _disc(corr):
    contact = SpringContact(eta=ETA, alpha=1.0, youngs_modulus=3e9, wall_y=0.0)
    return RigidDisc(radius=R, density=8000.0, rho_f=1000.0, contact=contact, film=corr)


@pytest.mark.parametrize("rho_f", [0.0, 1000.0])
def test_the_approach_in_the_film_matches_an_accurate_solution(rho_f):
    """``(m + m_a(h)) v' = -W' - c(h) v`` from 1.5 R at -0.3 m/s (``m_a`` the film's
    unresolved inertia, 0 without it): contact time and speed against LSODA at rtol 1e-11,
    the step 2e-4 s (20 times the film's time scale at the cut-off)."""
    corr = film(rho_f=rho_f)
    disc = _disc(corr)
    s = BodyState(t=0.0, x=0.0, y=1.5 * R, theta=0.0, u=0.0, v=-0.3, omega=0.0)
    while not disc.events and s.t < 0.1:
        s = disc.advance(s, 2e-4, np.zeros(3))
    onset = disc.events[0]
    m, w = disc.mass, disc.buoyant_weight

    def rhs(t, yv):
        h = yv[0] - R
        return [yv[1], (-w - corr.coefficient(h) * yv[1]) / (m + corr.added_mass(h))]

    def hit(t, yv):
        return yv[0] - (1 + ETA) * R
    hit.terminal = True
    ref = solve_ivp(rhs, (0, 0.1), [1.5 * R, -0.3], method="LSODA", rtol=1e-11,
                    atol=[1e-15, 1e-13], events=hit)
    assert onset.t == pytest.approx(ref.t_events[0][0], rel=2e-5)
    assert onset.v == pytest.approx(ref.y_events[0][0][1], rel=3e-4)


def test_the_films_inertia_is_the_walls_added_mass_the_grid_misses():
    """``m_a(h) = (C(h_e/R) - 1) rho_f pi R^2 (1 - r(h_e/Delta))``, ``h_e = max(h, eta R)``:
    zero without a density and at and above the activation gap; saturated at the cut-off;
    it grows toward the wall (C grows, r falls)."""
    from theory.added_mass import coefficient_at

    f = film(rho_f=1000.0)
    for h_over_r in (0.02, 0.1, 0.25):
        h = h_over_r * R
        want = ((coefficient_at(h_over_r) - 1.0) * 1000.0 * math.pi * R * R
                * (1.0 - resolved_fraction(h / f.spacing)))
        assert f.added_mass(h) == pytest.approx(want, rel=1e-12)
    assert f.added_mass(0.0) == f.added_mass(0.5 * f.cutoff) == f.added_mass(f.cutoff) > 0
    assert f.added_mass(f.activation_gap) == 0.0 and film().added_mass(f.cutoff) == 0.0
    gaps = np.linspace(f.cutoff, 0.99 * f.activation_gap, 50)
    assert np.all(np.diff([f.added_mass(h) for h in gaps]) < 0)
    # at the cut-off: C(0.01) - 1 = 1.034 (verification/CASES.md) times 1 - r(0.075 cells),
    # r = 0.023-0.038 at 0.07-0.1 cells: about one displaced mass of fluid
    assert 0.99 < f.added_mass(f.cutoff) / (1000.0 * math.pi * R * R) < 1.012
    with pytest.raises(ValueError, match="rho_f"):
        film(rho_f=-1.0)


def test_in_contact_the_films_damping_joins_the_spring():
    """The rebound's exit speed with the film is the damped oscillator's with the dashpot
    ``c(eta R)`` (and no film force once the gap is above the activation gap)."""
    corr = film()
    disc = _disc(corr)
    y0 = (1 + ETA) * R
    s = BodyState(t=0.0, x=0.0, y=y0 + 1e-9, theta=0.0, u=0.0, v=-0.2, omega=0.0)
    while len(disc.events) < 2 and s.t < 0.05:
        s = disc.advance(s, 2e-6, np.full(3, 0.0) + [0, disc.buoyant_weight, 0])
    onset, end = disc.events[:2]
    m = disc.mass
    gamma = corr.coefficient(0.0) / (2 * m)
    wd = math.sqrt(onset.k_n / m - gamma**2)
    # x(t) = -(V_c/wd) e^(-gamma t) sin(wd t): back at x = 0 after pi/wd
    assert end.t - onset.t == pytest.approx(math.pi / wd, rel=1e-6)
    assert end.v / onset.v == pytest.approx(-math.exp(-gamma * math.pi / wd), rel=1e-6)


@pytest.mark.parametrize("alpha", [1.0, 4.0])
def test_in_contact_at_the_actual_gap_the_films_damping_follows_the_gap(alpha):
    """``contact_damping = "gap"``: in contact the dashpot is ``c(eta R + delta_n)``. The exit
    speed is the ODE's ``m x'' = -k x - c(eta R + x) x'`` (solved finely here) to 2e-4, and
    below the saturated oscillator's (the gap closes below eta R, where c is larger): more
    so for the soft contact, whose gap closes further."""
    corr = FilmCorrection(mu=MU, radius=R, eta=ETA, spacing=2 * R / 15, activation_cells=4.0,
                          contact_damping="gap")
    contact = SpringContact(eta=ETA, alpha=alpha, youngs_modulus=3e9, wall_y=0.0)
    disc = RigidDisc(radius=R, density=8000.0, rho_f=1000.0, contact=contact, film=corr)
    y0 = (1 + ETA) * R
    s = BodyState(t=0.0, x=0.0, y=y0 + 1e-9, theta=0.0, u=0.0, v=-0.2, omega=0.0)
    while len(disc.events) < 2 and s.t < 0.05:
        s = disc.advance(s, 2e-6, np.full(3, 0.0) + [0, disc.buoyant_weight, 0])
    onset, end = disc.events[:2]
    m, k = disc.mass, onset.k_n
    assert corr.contact_coefficient(0.0) == corr.coefficient(0.0)  # at eta R: the same
    assert corr.contact_coefficient(-0.5 * corr.cutoff) > corr.coefficient(0.0)

    def rhs(t, z):
        return [z[1], (-k * z[0] - corr.contact_coefficient(z[0]) * z[1]) / m]

    def back(t, z):
        return z[0]
    back.terminal, back.direction = True, 1
    sol = solve_ivp(rhs, (0.0, 10 * (end.t - onset.t)), [0.0, onset.v], events=back,
                    rtol=1e-11, atol=1e-16, first_step=1e-12)
    assert sol.t_events[0].size == 1
    assert end.v / onset.v == pytest.approx(sol.y_events[0][0][1] / onset.v, rel=2e-4)
    gamma = corr.coefficient(0.0) / (2 * m)
    wd = math.sqrt(k / m - gamma**2)
    assert -end.v / onset.v < math.exp(-gamma * math.pi / wd)
    with pytest.raises(ValueError, match="contact_damping"):
        FilmCorrection(mu=MU, radius=R, eta=ETA, spacing=2 * R / 15, activation_cells=4.0,
                       contact_damping="actual")


def test_the_resolved_fraction_is_the_grids_on_another_grid():
    """The table (measured at Delta = R/25) on a grid twice as coarse: r within 1.5 %."""
    from verification.film_calibration import resolved_fraction as measured

    for s in (0.1, 1.0, 4.0):
        assert measured(s, spacing=2.0 / 25.0) == pytest.approx(resolved_fraction(s), rel=0.015)


# --- the neck band's r(s) (``[lubrication] neck_cells_per_radius``) ---------------------------

NECK_GRIDS = sorted({c for c, _ in NECK_RESOLVED_FRACTION})


@pytest.mark.parametrize("cpd", NECK_GRIDS)
def test_the_neck_fraction_is_its_grids_table(cpd):
    for s, r in NECK_RESOLVED_FRACTION[(cpd, 50.0)]:
        assert neck_resolved_fraction(s, cpd, 50.0) == pytest.approx(r, rel=1e-12)


def test_between_two_measured_grids_the_neck_fraction_is_linear_in_the_cell_size():
    lo, hi = 21.0, 28.0
    for cpd in (22.0, 24.5, 27.0):
        w = (1 / lo - 1 / cpd) / (1 / lo - 1 / hi)
        for s in (0.03, 0.7, 6.0):
            a, b = neck_resolved_fraction(s, lo, 50.0), neck_resolved_fraction(s, hi, 50.0)
            assert neck_resolved_fraction(s, cpd, 50.0) == pytest.approx(
                (1 - w) * a + w * b, rel=1e-12)
            assert min(a, b) <= neck_resolved_fraction(s, cpd, 50.0) <= max(a, b)


def test_the_neck_band_resolves_more_of_the_film_than_square_cells():
    """Fine x cells over the neck hold more of the film at every s below a few cells: the
    neck grid's correction adds less (measured: r(1) 0.755 against 0.571 at 15/D)."""
    for cpd in NECK_GRIDS:
        for s in (0.01, 0.1, 1.0, 3.0):
            assert neck_resolved_fraction(s, cpd, 50.0) > resolved_fraction(s, 1)
    plain, neck = film(), film_neck()
    gap = 0.5 * plain.activation_gap
    assert 0.0 < neck.coefficient(gap) < plain.coefficient(gap)
    assert neck.added_mass(gap) < film(rho_f=1000.0).added_mass(gap)


@pytest.mark.parametrize("kw, says", [
    ({"neck_cells_per_radius": 40.0}, "measured for neck_cells_per_radius in [50.0]"),
    ({"spacing": 2 * R / 35}, "measured on 10 to 30 cells per diameter, this grid has 35"),
    ({"spacing": 2 * R / 9.5}, "this grid has 9.5"),
    ({"unforced_wall_rows": 0}, "measured with 1 unforced wall row, not 0"),
    ({"eta": 0.02}, "the neck band is 0.4 R wide"),
])
def test_a_neck_band_without_a_measured_table_is_refused(kw, says):
    with pytest.raises(ValueError, match="neck_cells_per_radius = ") as err:
        film_neck(**kw)
    assert says in str(err.value)


def test_the_neck_table_is_the_calibrations_command():
    """One entry of the table against ``python -m verification.film_calibration 1 --neck 50
    --cpd 15``'s measurement (the frozen-gap problem on that grid)."""
    from verification.film_calibration import resolved_fraction as measured

    assert measured(1.0, 2.0 / 15.0, 1, 50.0) == pytest.approx(
        dict(NECK_RESOLVED_FRACTION[(15, 50.0)])[1], abs=6e-6)


def film_neck(spacing=2 * R / 15, eta=ETA, neck_cells_per_radius=50.0, unforced_wall_rows=1,
              rho_f=1000.0):
    return FilmCorrection(mu=MU, radius=R, eta=eta, spacing=spacing, activation_cells=4.0,
                          unforced_wall_rows=unforced_wall_rows, rho_f=rho_f,
                          neck_cells_per_radius=neck_cells_per_radius)


def test_the_neck_tables_resolve_the_oscillation_with_the_lowest_points_place_in_its_row():
    """Under a coarse row the band's thin columns make r oscillate with a period of one cell
    in s (core/film.py): on 15 cells per diameter r peaks near s = 2.5 and 3.5 and dips
    near 3 (+-0.025 at s = 2-3), where the square-cell table rises monotonically; the
    tables sample every eighth of a cell so that their interpolant follows it."""
    t = dict(NECK_RESOLVED_FRACTION[(15, 50.0)])
    assert t[2.5] > t[3.0] + 0.01 and t[3.5] > t[3.0] + 0.02 and t[3.5] > t[4.0]
    assert t[2.5] - t[2.0] > 0.04  # the swing at s = 2-3
    s = [x for x in t if 1.0 <= x <= 8.0]
    assert np.allclose(np.diff(s), 0.125)
    sq = [resolved_fraction(x, 1) for x in s]
    assert np.all(np.diff(sq) > 0)
