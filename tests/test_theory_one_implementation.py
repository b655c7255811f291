"""One implementation of each formula (issue 15): where each reference formula is defined in
the tree, and, for the implementations merged into ``theory``, that the callers of the one
that went get the same numbers from the one that stayed.

The removed implementations are kept below verbatim (``_old_*``, the expressions as they
were) so that the comparison is with the code the published results came from:

- bit for bit where the DNS or a published metric depends on them: the DNS's St and Re
  (``core.diagnostics``), the St of the viscosity targeting (``theory.drag``), the ODE's
  ``m*``, the film loss of ``rebound-st-sweep``, Faxen's terminal velocity of
  ``settling-channel``, Jeffrey & Onishi at the gaps of ``stokes-cylinder-wall``;
- to round-off elsewhere (the bound of each comparison is stated and measured);
- the wall's added mass to 1e-10: the series of ``theory.added_mass`` (kept: its
  Euler-Maclaurin tail has the documented ~1e-10 accuracy, and it is finite at contact)
  against the direct sum that ``hard-cases`` used (exact to round-off, but its cost grows
  as ``gap^(-1/2)`` and it needs ~1e9 terms at contact); at the gaps of the published
  ``C_M_potential`` (``zeta/R`` ~ 0.0095-0.0099) the two differ by < 3e-12.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from theory import added_mass, dimensionless, drag, lubrication, ode, seed

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("core", "theory", "verification", "benchmarks", "tests")
EPS = np.finfo(float).eps

# function name -> where it is defined ("path:qualname"), the only place in the tree
WHERE = {
    "effective_density": ["theory/dimensionless.py:effective_density"],
    "added_mass_per_length": ["theory/dimensionless.py:added_mass_per_length"],
    "stokes_number": ["theory/dimensionless.py:stokes_number"],
    "reynolds_number": ["theory/dimensionless.py:reynolds_number"],
    "rho_star": ["theory/ode.py:Scene.rho_star"],  # a property: the function above
    "m_star": ["theory/ode.py:Scene.m_star"],  # a property: the function above
    "faxen_lambda": ["theory/drag.py:faxen_lambda"],
    "faxen_terminal_velocity": ["theory/drag.py:faxen_terminal_velocity"],
    "terminal_velocity_estimate": ["theory/drag.py:terminal_velocity_estimate"],
    "viscosity_for_stokes": ["theory/drag.py:viscosity_for_stokes"],
    "jeffrey_onishi": ["theory/lubrication.py:jeffrey_onishi"],
    "jeffrey_onishi_small_gap": ["theory/lubrication.py:jeffrey_onishi_small_gap"],
    "jeffrey_onishi_force_coefficient": [],
    "leading_order_force_coefficient": ["theory/lubrication.py:leading_order_force_coefficient"],
    "lubrication_coefficient": ["theory/seed.py:lubrication_coefficient"],
    "wall_added_mass_coefficient": ["theory/added_mass.py:wall_added_mass_coefficient"],
    "added_mass_potential": [],
    "inviscid_vc_over_vt": ["theory/added_mass.py:inviscid_vc_over_vt"],
    "critical_stokes": ["theory/seed.py:critical_stokes"],
    "critical_stokes_effective": ["theory/ode.py:critical_stokes_effective"],
    "vc_over_vt_leading_order": ["theory/seed.py:vc_over_vt_leading_order"],
    "finite_gap_vc": [],
    "contact_time": ["theory/seed.py:contact_time"],
    "vr_over_vc": ["theory/seed.py:vr_over_vc"],
    # the method applies the contact's floor on the onset speed and calls the function
    "hertz_time": ["core/contact.py:hertz_time", "core/contact.py:SpringContact.hertz_time"],
    "spring_stiffness": ["core/contact.py:spring_stiffness"],
    # adapters for measured values (NaN where the run measured none) around theory's
    # functions, with no expression of their own
    "oscillator_vr_vc": ["verification/rebound_study.py:oscillator_vr_vc"],
    "spring_time": ["verification/rebound_study.py:spring_time"],
    "film_loss_lubrication": ["verification/cases/rebound_st_sweep.py:film_loss_lubrication"],
}


def _visit(node, rel: str, prefix: str, found: dict[str, list[str]]) -> None:
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            q = prefix + child.name
            found.setdefault(child.name, []).append(f"{rel}:{q}")
            _visit(child, rel, q + ".", found)
        elif isinstance(child, ast.ClassDef):
            _visit(child, rel, prefix + child.name + ".", found)


def _definitions() -> dict[str, list[str]]:
    """Every function and method of the tree by name: ``path:qualname``."""
    found: dict[str, list[str]] = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel == "tests/test_theory_one_implementation.py":
                continue  # the removed implementations, kept for the comparison
            _visit(ast.parse(path.read_text(), filename=rel), rel, "", found)
    return found


@pytest.fixture(scope="module")
def definitions() -> dict[str, list[str]]:
    return _definitions()


@pytest.mark.parametrize("name", sorted(WHERE))
def test_each_formula_is_defined_once(definitions, name):
    assert sorted(definitions.get(name, [])) == sorted(WHERE[name])


def test_a_name_seen_from_another_module_is_the_same_object():
    """A module that uses another's formula imports it: the name, where it exists outside
    its home, is the home's object (``theory.drag.stokes_number`` is St), never a copy."""
    from core import contact

    homes = {"stokes_number": dimensionless, "reynolds_number": dimensionless,
             "effective_density": dimensionless, "added_mass_per_length": dimensionless,
             "leading_order_force_coefficient": lubrication, "jeffrey_onishi": lubrication,
             "FORCES": lubrication, "LUBRICATION_FORMS": lubrication,
             "wall_added_mass_coefficient": added_mass, "faxen_lambda": drag,
             "hertz_time": contact, "spring_stiffness": contact}
    for name, home in homes.items():
        for mod in (dimensionless, drag, seed, lubrication, ode, added_mass):
            assert getattr(mod, name, getattr(home, name)) is getattr(home, name), (
                mod.__name__, name)
    assert drag.stokes_number is dimensionless.stokes_number
    assert ode.hertz_time is contact.hertz_time
    for mod in (drag, seed, ode):  # the old homes of the merged names
        for gone in ("reynolds_number", "jeffrey_onishi_force_coefficient"):
            assert not hasattr(mod, gone), (mod.__name__, gone)


# ------------------------------------------------------------------ the removed code, verbatim

def _old_diagnostics_re_st(rho_p, rho_f, mu, C_M, radius, vt):
    D = 2.0 * radius
    return rho_f * D * abs(vt) / mu, (rho_p + C_M * rho_f) * D * abs(vt) / (9.0 * mu)


def _old_drag_stokes_number(radius, rho_p, rho_f, mu, v, C_M=1.0):
    return (rho_p + C_M * rho_f) * 2.0 * radius * abs(v) / (9.0 * mu)


def _old_drag_reynolds_number(radius, rho_f, mu, v):
    return rho_f * 2.0 * radius * abs(v) / mu


def _old_ibm_jeffrey_onishi(d_over_a):
    al = math.acosh(float(d_over_a))
    return 4.0 * math.pi / (al - math.tanh(al))


def _old_ibm_jeffrey_onishi_small_gap(d_over_a):
    e = float(d_over_a) - 1.0
    return 3.0 * math.sqrt(2.0) * math.pi * e**-1.5 * (1.0 + 21.0 / 20.0 * e
                                                      + 249.0 / 5600.0 * e * e)


def _old_ode_leading_order_force_coefficient(h):
    return 3.0 * math.sqrt(2.0) * np.pi * np.asarray(h, dtype=float) ** -1.5


def _old_hard_cases_added_mass_potential(d_over_r):
    a = math.acosh(max(d_over_r, 1.0 + 1e-15))
    n = np.arange(1, int(40.0 / a) + 2, dtype=float)
    return float(2.0 * math.sinh(a) ** 2 * np.sum(1.0 / np.sinh(n * a) ** 2) - 1.0)


def _old_seed_lubrication_coefficient(mu, eta):
    return 6.0 / math.sqrt(2.0) * np.pi * np.asarray(mu) * np.asarray(eta) ** -1.5


def _old_contact_oscillator_lambda(mu, eta):
    return 6.0 / math.sqrt(2.0) * math.pi * mu * eta**-1.5


def _old_rebound_study_oscillator_vr_vc(mu, eta, t_c, mstar):
    lam = float(_old_seed_lubrication_coefficient(mu, eta))
    return float(math.exp(-lam * t_c / (2.0 * mstar)))


def _old_ode_scene_m_star(rho_p, rho_f, radius, C_M=1.0):
    rho_star = float(dimensionless.effective_density(rho_p, rho_f, C_M))
    return rho_star * math.pi * radius**2


def _old_film_loss_lubrication(St, eta, zeta0):
    return 8.0 / (3.0 * math.sqrt(2.0)) * (eta ** -0.5 - zeta0 ** -0.5) / St


def _old_settling_scene_v_t(k, rho_p, rho_f, mu, gravity, radius):
    lam = drag.faxen_lambda(k)
    W = (rho_p - rho_f) * gravity * math.pi * radius**2
    return W / (mu * lam)


# ------------------------------------------------------------------ bit for bit

@pytest.fixture
def rng():
    """The random inputs of a comparison: the same ones whichever tests run before."""
    return np.random.default_rng(15)


def _draws(rng, n, lo, hi):
    """``n`` values log-uniform in ``[lo, hi]``."""
    return np.exp(rng.uniform(math.log(lo), math.log(hi), n))


def test_dns_st_and_re_are_the_same_bits(rng):
    n = 5000
    for rho_p, rho_f, mu, C_M, R, v in zip(_draws(rng, n, 10, 2e4), _draws(rng, n, 1, 2e3),
                                           _draws(rng, n, 1e-6, 10), rng.uniform(0, 1, n),
                                           _draws(rng, n, 1e-5, 1e-1), -_draws(rng, n, 1e-6, 10),
                                           strict=True):
        re, st = _old_diagnostics_re_st(rho_p, rho_f, mu, C_M, R, v)
        assert float(dimensionless.reynolds_number(rho_f, 2.0 * R, abs(v), mu)) == re
        assert float(dimensionless.stokes_number(rho_p, rho_f, 2.0 * R, abs(v), mu, C_M)) == st
        # the St targeting's St (theory.drag) and the old drag module's
        assert float(dimensionless.stokes_number(rho_p, rho_f, 2.0 * R, -v, mu, C_M)) == \
            _old_drag_stokes_number(R, rho_p, rho_f, mu, -v, C_M)
        assert float(dimensionless.reynolds_number(rho_f, 2.0 * R, -v, mu)) == \
            _old_drag_reynolds_number(R, rho_f, mu, -v)


def test_dns_results_call_the_dimensionless_groups():
    from core.diagnostics import derived_results

    t = np.linspace(0.0, 1.0, 200)
    v = -0.3 * (1.0 - np.exp(-10 * t))
    v[150:] = np.linspace(v[149], 0.0, 50)  # decelerates: V_t is the peak speed
    out = derived_results({"t": t, "v": v, "gap": 1.0 + np.cumsum(v) * (t[1] - t[0])}, [],
                          radius=1e-3, rho_p=8000.0, rho_f=1000.0, mu=1.3e-3, C_M=1.0,
                          has_contact=False)
    re, st = _old_diagnostics_re_st(8000.0, 1000.0, 1.3e-3, 1.0, 1e-3, out["V_t"])
    assert (out["Re"], out["St"]) == (re, st)
    assert type(out["St"]) is float and type(out["Re"]) is float


@pytest.mark.parametrize("d", [5.0, 2.0, 1.5, 1.1, 1.05, 1.02, 1.01])
def test_jeffrey_onishi_at_the_published_gaps_is_the_same_bits(d):
    assert float(lubrication.jeffrey_onishi(d)) == _old_ibm_jeffrey_onishi(d)
    assert lubrication.jeffrey_onishi_small_gap(d) == _old_ibm_jeffrey_onishi_small_gap(d)


def test_leading_order_coefficient_is_the_same_bits(rng):
    h = _draws(rng, 20000, 1e-6, 1e3)
    assert np.array_equal(lubrication.leading_order_force_coefficient(h),
                          _old_ode_leading_order_force_coefficient(h))


@pytest.mark.parametrize("radius", [1e-3, 1e-2, 5e-4, 2e-3, 1.0])  # the scenes' and tests'
def test_ode_m_star_is_the_same_bits_at_the_trees_radii(radius):
    sc = ode.Scene(mu=1e-3, radius=radius, rho_p=8000.0, rho_f=1000.0, v_t=0.3, eta=0.01)
    assert sc.m_star == _old_ode_scene_m_star(8000.0, 1000.0, radius)


def test_film_loss_is_the_same_bits(rng):
    from verification.cases.rebound_st_sweep import film_loss_lubrication

    for St, eta in zip(_draws(rng, 2000, 1, 1e3), _draws(rng, 2000, 1e-4, 0.099), strict=True):
        assert film_loss_lubrication(St, eta) == _old_film_loss_lubrication(St, eta, 0.1)
    assert film_loss_lubrication(1.0, 0.1, zeta0=1.0) == _old_film_loss_lubrication(1.0, 0.1,
                                                                                      1.0)
    assert film_loss_lubrication(1.0, 1.0, zeta0=math.inf) == _old_film_loss_lubrication(
        1.0, 1.0, math.inf)


@pytest.mark.parametrize("k", [0.1, 0.2, 0.3])  # settling-channel's confinements
def test_faxen_terminal_velocity_is_the_same_bits(rng, k):
    for mu in _draws(rng, 200, 1e-4, 10.0):
        old = _old_settling_scene_v_t(k, 8000.0, 1000.0, mu, 9.81, 1e-3)
        assert drag.faxen_terminal_velocity(1e-3, 8000.0, 1000.0, mu, 9.81, 1e-3 / k) == old


# ------------------------------------------------------------------ to round-off

def test_jeffrey_onishi_elsewhere_agrees_to_round_off(rng):
    """The old ``acosh`` form loses digits in ``alpha - tanh alpha`` (the kept form uses its
    series below alpha = 0.01): the two differ by the old one's cancellation, a few eps
    times ``alpha/(alpha - tanh alpha)``, 2.3e-13 relative at worst (``d/a - 1 = 1e-3``)."""
    d = 1.0 + _draws(rng, 5000, 1e-3, 100.0)
    old = np.array([_old_ibm_jeffrey_onishi(x) for x in d])
    rel = np.abs(lubrication.jeffrey_onishi(d) / old - 1.0)
    assert np.max(rel) < 5e-13
    a = np.arccosh(d)
    assert np.all(rel <= 8 * EPS * a / (a - np.tanh(a)))


def test_lubrication_coefficient_agrees_to_round_off(rng):
    """``lambda = mu f(eta)`` with f's constant ``3 sqrt 2 pi`` (the ODE's) instead of
    ``(6/sqrt 2) pi``: the two differ by one ulp, lambda by at most a few."""
    mu, eta = _draws(rng, 20000, 1e-6, 10.0), _draws(rng, 20000, 1e-6, 1.0)
    new = seed.lubrication_coefficient(mu, eta)
    assert np.max(np.abs(new / _old_seed_lubrication_coefficient(mu, eta) - 1.0)) < 4 * EPS
    old_case = np.array([_old_contact_oscillator_lambda(a, b) for a, b in zip(mu, eta,
                                                                               strict=True)])
    assert np.max(np.abs(new / old_case - 1.0)) < 4 * EPS


def test_oscillator_agrees_to_round_off(rng):
    """exp of an exponent x that moved by a few ulp: relative change ~ x eps."""
    from verification.rebound_study import oscillator_vr_vc

    for mu, eta, t_c in zip(_draws(rng, 2000, 1e-4, 0.1), _draws(rng, 2000, 1e-3, 0.1),
                            _draws(rng, 2000, 1e-6, 1e-3), strict=True):
        ms = 9000.0 * math.pi * 1e-6
        old = _old_rebound_study_oscillator_vr_vc(mu, eta, t_c, ms)
        x = -math.log(old)
        assert oscillator_vr_vc(mu, eta, t_c, ms) == pytest.approx(old, rel=8 * EPS * (1 + x))


def test_ode_m_star_elsewhere_agrees_to_one_ulp(rng):
    """numpy's ``R**2`` is ``R*R``; Python's float ``**`` calls ``pow``, which is off by
    an ulp for ~0.1 % of the radii (none of the tree's)."""
    for R in _draws(rng, 3000, 1e-5, 1.0):
        new = float(dimensionless.added_mass_per_length(8000.0, 1000.0, R))
        assert new == pytest.approx(_old_ode_scene_m_star(8000.0, 1000.0, R), rel=2 * EPS)


def test_faxen_terminal_velocity_at_other_confinements_agrees_to_round_off():
    """``R/(R/k)`` is not always ``k`` (it is for 0.1, 0.2, 0.3): one ulp in ``k``."""
    for k in np.linspace(0.01, 0.5, 50):
        old = _old_settling_scene_v_t(k, 8000.0, 1000.0, 0.01, 9.81, 1e-3)
        new = drag.faxen_terminal_velocity(1e-3, 8000.0, 1000.0, 0.01, 9.81, 1e-3 / k)
        assert new == pytest.approx(old, rel=8 * EPS)


# ------------------------------------------------------------------ the added mass: 1e-10

def test_added_mass_agrees_with_the_direct_sum_to_its_stated_accuracy(rng):
    h = _draws(rng, 300, 1e-4, 100.0)
    old = np.array([_old_hard_cases_added_mass_potential(1.0 + x) for x in h])
    new = added_mass.wall_added_mass_coefficient(h)
    assert np.max(np.abs(new / old - 1.0)) < 1.1e-10  # ~1e-10 at h ~ 1e-3, EM tail
    assert np.max(np.abs(new[h > 0.1] / old[h > 0.1] - 1.0)) < 1e-14


@pytest.mark.parametrize("published", [2.034860901080726, 2.035483091828728,
                                       2.03614762040561, 2.036858622973839,
                                       2.0400656343253143])
def test_added_mass_at_the_published_gaps_moves_by_less_than_3e_12(published):
    """reports/v0.2.1, hard-cases, ``rho-*_C_M_potential``: find the gap that gave the
    published value with the old sum, evaluate the kept series there."""
    from scipy.optimize import brentq

    h = brentq(lambda x: _old_hard_cases_added_mass_potential(1.0 + x) - published,
               1e-3, 0.1, xtol=1e-15)
    assert _old_hard_cases_added_mass_potential(1.0 + h) == pytest.approx(published,
                                                                          rel=1e-13)
    assert float(added_mass.wall_added_mass_coefficient(h)) == pytest.approx(published,
                                                                             rel=3e-12)


def test_eta_refinement_curve_is_the_finite_start_threshold(rng):
    """``eta-refinement``'s dashed curve, once ``St_c (1 - sqrt eta)``, is now
    ``critical_stokes_effective(eta, 1)`` (a figure only): the same to round-off."""
    for eta in _draws(rng, 500, 1e-4, 0.5):
        old = float(seed.critical_stokes(eta)) * (1 - math.sqrt(eta))
        assert ode.critical_stokes_effective(eta, 1.0) == pytest.approx(old, rel=64 * EPS)
