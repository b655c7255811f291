"""The small-eta case's contact rule (its numbers are the report's;
verification/cases/small_eta.py): the stiffness it picks keeps the spring's dry overlap at
the asked share of the cut-off, and a corrected rebound at the experiments' cut-off then
reaches contact, rebounds, and approaches as the seed's model says."""

from __future__ import annotations

import math

import pytest

from core.contact import hertz_time
from core.simulation import run_scene
from theory import seed as M
from verification import rebound_study as RS
from verification.cases import small_eta as S


@pytest.fixture(scope="module")
def quick():
    return RS.base_scene("quick")


def _dry_overlap(scene, alpha, ratio):
    R = scene.body.radius
    vc = scene.estimated_terminal_velocity * max(1.0 - 1.0 / ratio, 0.05)
    t_h = float(hertz_time(scene.body.density * math.pi * R * R,
                           scene.contact.youngs_modulus, R, vc))
    return vc * alpha * t_h / math.pi  # the undamped spring's largest overlap


@pytest.mark.parametrize("eta, ratio", [(6.3e-4, 2.5), (1e-4, 6.0), (1e-3, 2.5)])
@pytest.mark.parametrize("fraction", [0.25, 0.5])
def test_the_rule_puts_the_dry_overlap_at_the_asked_share_of_eta_R(quick, eta, ratio,
                                                                    fraction):
    st_c = float(M.critical_stokes(eta))
    s = RS.st_scene(quick, ratio * st_c, eta, 1.0)
    a = S.contact_alpha(s, ratio, fraction)
    assert 0.0 < a < 1.0
    assert _dry_overlap(s, a, ratio) == pytest.approx(fraction * eta * s.body.radius,
                                                      rel=1e-12)


def test_the_rule_is_capped_at_the_rigid_alpha(quick):
    # at eta = 0.1 the cut-off is wide: the seed's alpha = 1 fits far inside it
    s = RS.st_scene(quick, 2.5 * float(M.critical_stokes(0.1)), 0.1, 1.0)
    assert S.contact_alpha(s, 2.5, 0.5) == 1.0
    assert _dry_overlap(s, 1.0, 2.5) < 0.5 * 0.1 * s.body.radius


def test_a_corrected_rebound_at_the_experiments_cut_off(quick):
    """eta = 6.3e-4 on 15 cells per diameter (the film's cut-off 1/1000 of the wall cell):
    the seed's alpha = 1 would carry the disc through the wall; the rule's alpha does not,
    and the approach is the seed's 1 - St_c/St within 0.05 (quick scene, 30 R fall)."""
    eta, ratio = S.EXPERIMENTS_ETA, 2.5
    st_c = float(M.critical_stokes(eta))
    point = RS.st_scene(quick, ratio * st_c, eta, 1.0)
    a = S.contact_alpha(point, ratio, 0.5)
    res = run_scene(RS.corrected_scene(RS.st_scene(quick, ratio * st_c, eta, a), 15.0))
    assert res["status"] == "finished" and res["message"] == "rebound"
    assert 0.0 < res["min_gap_over_R"] < eta  # in contact, never at the wall
    assert res["Vc_over_Vt"] == pytest.approx(1.0 - 1.0 / ratio, abs=0.05)
    assert 0.3 < res["e"] < res["Vc_over_Vt"]  # the contact loses, but the disc rebounds


def test_the_tag_names_the_cut_off():
    assert S._tag(6.3e-4) == "6p3e-4"
    assert S._tag(1e-4) == "1e-4"
    assert S._tag(0.01) == "1e-2"


def test_the_joined_fit_takes_the_resolved_points_down_to_the_limit_and_corrected_below():
    # keys as _stc_table builds them; the values stand for the estimates
    est = {("resolved", 0.1): "r0.1", ("resolved", 0.01): "r0.01",
           ("resolved", S.RESOLVED_MIN_ETA): "r-limit", ("resolved", 0.003): "r0.003",
           ("corrected", 0.01): "c0.01", ("corrected", 0.003): "c0.003",
           ("corrected", S.EXPERIMENTS_ETA): "c6.3e-4"}
    assert S.joined_estimates(est) == {0.1: "r0.1", 0.01: "r0.01",
                                       S.RESOLVED_MIN_ETA: "r-limit", 0.003: "c0.003",
                                       S.EXPERIMENTS_ETA: "c6.3e-4"}
