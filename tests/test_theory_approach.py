"""The approach model with the unsteady terms (theory/approach.py) and the slope of the
wall's added mass: its limits are the seed's closed form and energy conservation, its far
drag gives back the run's V_t, each term moves V_c/V_t the way its physics says."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import seed
from theory.added_mass import (
    coefficient_at,
    inviscid_vc_over_vt,
    slope_at,
    wall_added_mass_coefficient,
    wall_added_mass_slope,
)
from theory.approach import (
    FULL_TERMS,
    SEED_TERMS,
    ApproachTerms,
    Settling,
    approach,
    film_terms,
)
from theory.dimensionless import stokes_number


def settling(ratio: float = 8.0, mu: float = 0.017, v_t: float = 0.34, gap: float = 0.029,
             eta: float = 0.01) -> Settling:
    return Settling(radius=1e-3, rho_p=1000.0 * ratio, rho_f=1000.0, mu=mu, gravity=9.81,
                    half_width=0.02, release_gap=gap, eta=eta, v_t=v_t)


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-5, 50.0))
def test_added_mass_slope_is_the_derivative_of_the_coefficient(h):
    d = 1e-3 * h
    C = [float(wall_added_mass_coefficient(h + k * d)) for k in (-2, -1, 1, 2)]
    fd = (C[0] - 8.0 * C[1] + 8.0 * C[2] - C[3]) / (12.0 * d)
    slope = float(wall_added_mass_slope(h))
    assert slope < 0.0
    # the coefficient is good to ~1e-10 relative: the difference quotient to ~1e-10 / d
    assert slope == pytest.approx(fd, rel=1e-7, abs=1e-9 / d)


def test_added_mass_slope_near_contact_goes_as_the_inverse_square_root():
    # C ~ C_contact - 2 sqrt(2 h): h^(1/2) dC/dh tends to -sqrt(2) (the coefficient's own
    # approach to C_contact, a separate check of the slope's series)
    for h in (1e-10, 1e-12):
        c = (float(wall_added_mass_coefficient(h)) - float(wall_added_mass_coefficient(0.0)))
        assert c / math.sqrt(h) == pytest.approx(-2.0 * math.sqrt(2.0), rel=2e-4)
        assert math.sqrt(h) * float(wall_added_mass_slope(h)) == pytest.approx(
            -math.sqrt(2.0), rel=2e-4)


@pytest.mark.parametrize("gap_over_R", [1.0, 29.0, 89.0])
@pytest.mark.parametrize("eta", [0.01, 0.1])
def test_seed_terms_give_the_seeds_closed_form_from_the_release_gap(gap_over_R, eta):
    s = settling(mu=0.005, v_t=0.4, gap=gap_over_R * 1e-3, eta=eta)
    St = float(stokes_number(s.rho_p, s.rho_f, 2e-3, s.v_t, s.mu))
    St_c = float(seed.critical_stokes(eta))
    closed = 1.0 - (St_c / St) * (1.0 - math.sqrt(eta / gap_over_R))
    assert approach(s, SEED_TERMS).vc_over_vt == pytest.approx(closed, rel=1e-6)


@pytest.mark.parametrize("ratio", [2.0, 8.0, 80.0])
def test_without_viscous_forces_the_added_mass_conserves_the_energy(ratio):
    s = settling(ratio=ratio, gap=1e4 * 1e-3)  # far: C = 1 to 5e-9
    terms = ApproachTerms(drag="balanced", wall=None, added_mass=True)
    assert approach(s, terms).vc_over_vt == pytest.approx(inviscid_vc_over_vt(0.01, ratio),
                                                          rel=1e-6)


@pytest.mark.parametrize("ratio", [8.0, 80.0])
def test_the_far_drag_gives_back_the_runs_terminal_velocity(ratio):
    s = settling(ratio=ratio, mu=0.017 if ratio == 8 else 0.1, v_t=0.34 if ratio == 8 else 0.6)
    a = approach(s, FULL_TERMS)
    assert a.v_max == pytest.approx(s.v_t, rel=1e-7)
    assert 0.3 < a.kappa < 3.0  # the drag law is the right size: no large correction
    assert not a.stopped and 0.0 < a.vc_over_vt < 1.0


def test_each_term_moves_the_approach_the_way_its_physics_says():
    s = settling(mu=0.0017)  # St ~ 400: inertia dominates the approach
    balanced = dict(drag="balanced")
    lead = approach(s, ApproachTerms(wall="leading", added_mass=False, **balanced))
    jo = approach(s, ApproachTerms(wall="jeffrey-onishi", added_mass=False, **balanced))
    am = approach(s, ApproachTerms(wall="jeffrey-onishi", added_mass=True, **balanced))
    full = approach(s, FULL_TERMS)
    assert jo.vc_over_vt < lead.vc_over_vt  # the exact resistance exceeds its leading term
    assert am.vc_over_vt < jo.vc_over_vt  # the added mass grows near the wall: it brakes
    assert full.vc_over_vt > am.vc_over_vt  # the weight pushes on as the drag falls


def test_a_body_that_stops_before_the_cutoff_has_no_contact_speed():
    s = settling(mu=0.2, v_t=0.05)  # St ~ 0.5, far below St_c
    a = approach(s, SEED_TERMS)
    assert a.stopped and a.vc_over_vt == 0.0


@pytest.mark.parametrize("kw, word", [({"ratio": 0.9}, "does not settle"),
                                      ({"gap": 1e-6}, "release_gap"),
                                      ({"v_t": -1.0}, "v_t"), ({"mu": math.nan}, "mu")])
def test_bad_problems_are_refused_naming_the_value(kw, word):
    with pytest.raises(ValueError, match=word):
        settling(**kw)


@pytest.mark.parametrize("kw", [{"drag": "quadratic"}, {"wall": "oseen"}, {"blend": "min"}])
def test_unknown_terms_are_refused(kw):
    with pytest.raises(ValueError, match="must be one of"):
        ApproachTerms(**kw)


def test_a_terminal_velocity_no_drag_scale_reaches_is_refused():
    with pytest.raises(ValueError, match="no far-drag scale"):
        approach(settling(v_t=50.0))  # faster than free fall from 29 R allows


def test_at_low_stokes_the_added_mass_carries_the_body_further():
    """The added mass is inertia too: where the film's viscous braking dominates (St ~ 40),
    a heavier body+fluid keeps more speed than the energy its growth costs."""
    s = settling()
    balanced = dict(drag="balanced", wall="jeffrey-onishi")
    without = approach(s, ApproachTerms(added_mass=False, **balanced))
    with_am = approach(s, ApproachTerms(added_mass=True, **balanced))
    assert with_am.vc_over_vt > without.vc_over_vt


# --------------------------------------------------------------------------- film inertia

def test_film_momentum_flux_near_contact_is_a_fifth_more_than_potential_flows():
    """The parabolic film's u^2 force, (beta - 1) (1/2)|m_a'| u^2 extra, tends to
    (1/5)(sqrt 2 pi/2) rho_f u^2 R (R/zeta)^(1/2) (the thin-gap integral of the module
    docstring); the O(Re) film's slope is 6/5 of potential flow's, -(6/5) sqrt 2 h^(-1/2)."""
    for h in (1e-10, 1e-12):  # the slope's next term is O(h^(1/2)) relative
        C, dC, extra = film_terms(h, "convective")
        assert (C, extra) == (coefficient_at(h), pytest.approx(0.2, rel=1e-15))
        # force per rho_f u^2 R: (1/2) extra |dC| pi R^2 / R, over (R/zeta)^(1/2)
        force = 0.5 * extra * abs(dC) * math.pi * math.sqrt(h)
        assert force == pytest.approx(0.2 * math.sqrt(2.0) * math.pi / 2.0, rel=2e-4)
        C_re, dC_re, extra_re = film_terms(h, "o-re")
        assert extra_re == 0.0
        assert math.sqrt(h) * dC_re == pytest.approx(-1.2 * math.sqrt(2.0), rel=2e-4)
        assert C_re == pytest.approx(1.0 + 1.2 * (coefficient_at(h) - 1.0), rel=1e-14)
    # far from the wall both vanish with m_a': C - 1 ~ (R/d)^2/2
    assert film_terms(1e3, "o-re")[0] - 1.0 == pytest.approx(1.2 * 0.5e-6, rel=1e-2)
    assert abs(film_terms(1e3, None)[1]) < 2e-9
    assert film_terms(0.1, None) == (coefficient_at(0.1), slope_at(0.1), 0.0)


@pytest.mark.parametrize("ratio", [2.0, 8.0, 80.0, 8000.0])
def test_without_viscous_forces_the_film_forms_have_closed_forms(ratio):
    """wall = None, balanced drag, from far away: the O(Re) film conserves the energy with
    the mass 1 + (6/5)(C - 1); the convective form gives u ~ (m + m_a)^(-beta/2); both go to
    potential flow's as rho_f/rho_p -> 0."""
    s = settling(ratio=ratio, gap=1e4 * 1e-3)
    C = coefficient_at(0.01)
    terms = dict(drag="balanced", wall=None, added_mass=True)
    o_re = approach(s, ApproachTerms(film="o-re", **terms)).vc_over_vt
    conv = approach(s, ApproachTerms(film="convective", **terms)).vc_over_vt
    plain = approach(s, ApproachTerms(**terms)).vc_over_vt
    assert o_re == pytest.approx(math.sqrt((ratio + 1.0) / (ratio + 1.0 + 1.2 * (C - 1.0))),
                                 rel=1e-6)
    assert conv == pytest.approx(((ratio + 1.0) / (ratio + C)) ** 0.6, rel=1e-6)
    assert o_re < plain and conv < plain  # the film's extra inertia brakes
    if ratio == 8000.0:
        assert plain - min(o_re, conv) < 3e-5


def test_the_film_inertia_lowers_the_full_models_contact_speed_by_its_share():
    s = settling()
    full = approach(s, FULL_TERMS).vc_over_vt
    film = approach(s, ApproachTerms(film="convective")).vc_over_vt
    assert FULL_TERMS.film is None  # off by default: the committed variants are unchanged
    assert 0.002 < full - film < 0.02


def test_film_inertia_without_the_added_mass_is_refused():
    with pytest.raises(ValueError, match="film = 'o-re' corrects the wall's added mass"):
        ApproachTerms(added_mass=False, film="o-re")
    with pytest.raises(ValueError, match="must be one of"):
        ApproachTerms(film="tuck")


def test_the_excess_blend_adds_the_walls_stokes_increment_to_the_far_drag():
    """At St ~ 40 the wall's Stokes resistance exceeds the confined far field's from a few
    radii on: added to the far drag it brakes more than the larger of the two."""
    s = settling()
    assert approach(s, ApproachTerms(blend="excess")).vc_over_vt < \
        approach(s, FULL_TERMS).vc_over_vt - 0.02


@pytest.mark.parametrize("ratio,mu", [(8.0, 0.017), (80.0, 0.5)])
def test_far_drag_scale_is_smooth_in_the_runs_v_t(ratio, mu):
    """The scale solved for the run's V_t depends smoothly on it: the largest speed is
    located (the acceleration's sign change), not taken from the integrator's steps, whose
    largest moved the scale by 1e-5 relative for a 1e-15 change of V_t. A relative change
    d of V_t moves the scale and V_c/V_t by O(d), not by the steps' jitter."""
    base = settling(ratio=ratio, mu=mu)
    a = approach(base)
    assert abs(a.v_max / base.v_t - 1.0) < 1e-8
    for d in (1e-15, 1e-12, 1e-9):
        b = approach(Settling(**{**base.__dict__, "v_t": base.v_t * (1.0 + d)}))
        assert abs(b.kappa / a.kappa - 1.0) <= 1e-8 + 100.0 * d
        assert abs(b.vc_over_vt - a.vc_over_vt) <= 1e-8 + 100.0 * d
