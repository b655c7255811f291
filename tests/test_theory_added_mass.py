"""The wall's added mass and the approach model with it (theory.added_mass) against an
independent image series, its limits, and a time-domain integration of the same physics."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from strategies import FINITE

from theory import added_mass as A
from theory import seed as M
from theory.lubrication import jeffrey_onishi as JO
from theory.lubrication import leading_order_force_coefficient as lead


def image_series_coefficient(h: float, n_images: int = 200_000) -> float:
    """Added mass by repeated images, computed without the closed sum: the moving cylinder
    is a dipole of strength a^2 U at its centre; its image in the wall (distance 2d from
    the centre) has an image in the circle at a^2/(2d) from the centre, of strength scaled
    by a^2/(2d)^2 (Milne-Thomson's circle theorem), and so on: C = 1 + 2 sum mu_k/mu_0."""
    a, d = 1.0, 1.0 + h
    s, mu, total = 0.0, 1.0, 0.0
    for _ in range(n_images):
        r = 2.0 * d - s  # centre to the wall image of the previous image
        mu *= a * a / (r * r)
        s = a * a / r
        total += mu
        if mu < 1e-18 * total:
            break
    return 1.0 + 2.0 * total


@settings(max_examples=25, deadline=None)
@given(st.floats(min_value=-3.0, max_value=1.5, **FINITE))
@example(-3.0)
def test_coefficient_matches_image_series(log10_h):
    h = 10.0**log10_h
    ref = image_series_coefficient(h)
    assert float(A.wall_added_mass_coefficient(h)) == pytest.approx(ref, rel=1e-9)


def test_contact_and_far_limits():
    assert float(A.wall_added_mass_coefficient(0.0)) == pytest.approx(math.pi**2 / 3 - 1,
                                                                      rel=1e-15)
    # continuous at contact (C(0) - C(h) ~ sqrt h)
    assert abs(float(A.wall_added_mass_coefficient(1e-12)) - A.C_CONTACT) < 1e-5
    for d in (10.0, 100.0, 1000.0):  # C - 1 = (1/2)(R/d)^2 + O(d^-4)
        c = float(A.wall_added_mass_coefficient(d - 1.0))
        assert abs((c - 1.0) * 2.0 * d * d - 1.0) < 1.0 / d**2


@settings(max_examples=50, deadline=None)
@given(st.floats(min_value=-8.0, max_value=3.0, **FINITE),
       st.floats(min_value=1e-3, max_value=1.0, **FINITE))
def test_coefficient_decreases_with_gap(log10_h, rel_step):
    h = 10.0**log10_h
    c0, c1 = (float(A.wall_added_mass_coefficient(x)) for x in (h, h * (1.0 + rel_step)))
    assert 1.0 < c1 < c0 <= A.C_CONTACT


def test_coefficient_bad_input_names_the_argument():
    for bad in (-1e-3, math.nan, math.inf):
        with pytest.raises(ValueError, match="gap_over_radius"):
            A.wall_added_mass_coefficient(bad)


# ------------------------------------------------------------------ approach

@settings(max_examples=20, deadline=None)
@given(st.floats(min_value=1e-3, max_value=0.3, **FINITE),
       st.floats(min_value=0.5, max_value=50.0, **FINITE))
def test_inviscid_limit_conserves_energy(eta, rho):
    """No viscosity: (1/2)(m + m_a) V^2 is conserved, V_c/V_t = sqrt((rho+1)/(rho+C(eta)))."""
    ref = math.sqrt((rho + 1.0) / (rho + float(A.wall_added_mass_coefficient(eta))))
    assert A.approach_vc_over_vt(1e15, eta, rho) == pytest.approx(ref, rel=1e-9)
    assert A.inviscid_vc_over_vt(eta, rho) == ref


@settings(max_examples=20, deadline=None)
@given(st.floats(min_value=1e-3, max_value=0.3, **FINITE),
       st.floats(min_value=1.0, max_value=500.0, **FINITE),
       st.floats(min_value=0.5, max_value=20.0, **FINITE))
def test_constant_added_mass_is_the_seeds_model(eta, st_over_stc, zeta0):
    """added_mass=False: the seed's model exactly, 1 - (St_c/St)(1 - sqrt(eta R/zeta0)) from
    a finite start and 1 - St_c/St from far away (up to the start at 1e12 R: 2e-6/St)."""
    St = st_over_stc * float(M.critical_stokes(eta))
    if zeta0 > eta:
        ref = float(M.vc_over_vt_leading_order(St, eta, zeta0))
        got = A.approach_vc_over_vt(St, eta, 8.0, zeta0=zeta0, added_mass=False)
        assert got == pytest.approx(ref, abs=1e-8)
    far = A.approach_vc_over_vt(St, eta, 8.0, added_mass=False)
    assert far == pytest.approx(float(M.vc_over_vt(St, M.critical_stokes(eta))),
                                abs=1e-8 + 2.0 * M.GAMMA_DISC * 1e-6 / St)


def test_added_mass_slows_the_approach_and_fades_with_density_ratio():
    eta, St = 0.01, 80.0
    seed = A.approach_vc_over_vt(St, eta, 8.0, added_mass=False)
    with_am = [A.approach_vc_over_vt(St, eta, rho) for rho in (2.0, 8.0, 1e3, 1e6)]
    assert with_am[0] < with_am[1] < with_am[2] < with_am[3] < seed
    # the added mass's share of the inertia ~ (C - 1)/(rho + 1): its effect fades as 1/rho
    assert seed - with_am[3] < 2e-6
    # below the seed's St_c the body stops (the added mass only takes energy away)
    assert A.approach_vc_over_vt(0.9 * float(M.critical_stokes(eta)), eta, 8.0) == 0.0


@pytest.mark.parametrize("St, eta, lubrication", [(60.0, 0.01, "leading"),
                                                  (400.0, 0.01, "leading"),
                                                  (30.0, 0.1, "jeffrey-onishi")])
def test_energy_form_matches_time_integration(St, eta, lubrication):
    """The same physics written as the equation of motion in time,
    (M(h)) dV/dt = -(1/2) M'(h) V^2 - c(h) V (dimensionless, V < 0), with M' by central
    differences, integrated with an event at the cut-off: the energy form's V_c/V_t."""
    rho, zeta0 = 8.0, 5.0
    f = {"leading": lambda h: float(lead(h)),
         "jeffrey-onishi": lambda h: float(JO(1.0 + h))}[lubrication]

    def mass(h):
        return (rho + float(A.wall_added_mass_coefficient(h))) / (rho + 1.0)

    def rhs(t, y):
        h, v = y
        dm = (mass(h * (1 + 1e-6)) - mass(h * (1 - 1e-6))) / (2e-6 * h)
        return [v, (-0.5 * dm * v * v - 2.0 * f(h) / (9.0 * math.pi * St) * v) / mass(h)]

    def hit(t, y):
        return y[0] - eta
    hit.terminal, hit.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 1e3), [zeta0, -1.0], method="DOP853", rtol=1e-11,
                    atol=1e-13, events=hit)
    vc_time = -sol.y_events[0][0][1]
    vc_energy = A.approach_vc_over_vt(St, eta, rho, zeta0=zeta0, lubrication=lubrication)
    assert vc_energy == pytest.approx(vc_time, rel=1e-7)


def test_approach_bad_inputs():
    with pytest.raises(ValueError, match="zeta0 must be finite with lubrication"):
        A.approach_vc_over_vt(40.0, 0.01, 8.0, lubrication="jeffrey-onishi")
    with pytest.raises(ValueError, match="density_ratio"):
        A.approach_vc_over_vt(40.0, 0.01, 0.0)
    with pytest.raises(ValueError, match="zeta0"):
        A.approach_vc_over_vt(40.0, 0.01, 8.0, zeta0=0.005)
    with pytest.raises(ValueError, match="lubrication"):
        A.approach_vc_over_vt(40.0, 0.01, 8.0, lubrication="exact")
    assert np.isfinite(A.approach_vc_over_vt(40.0, 0.01, 8.0))
