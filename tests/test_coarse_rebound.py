"""The coarse-rebound case's helpers: the corrected scene it builds and the e it compares
(its numbers are the report's; verification/cases/coarse_rebound.py)."""

from __future__ import annotations

import math

import pytest

from verification import rebound_study as RS
from verification.cases import coarse_rebound as C


@pytest.fixture(scope="module")
def quick():
    return RS.base_scene("quick")


@pytest.mark.parametrize("cpd, rows", [(15.0, 1), (30.0, 0)])
def test_the_corrected_scene_is_the_coarse_grid_with_the_correction(quick, cpd, rows):
    s = RS.corrected_scene(quick, cpd, rows)
    assert s.grid.wall_band is False and s.grid.cells_per_diameter == cpd
    assert s.lubrication.unforced_wall_rows == rows
    assert s.lubrication.activation_cells == RS.CORRECTION["activation_cells"]
    # the same physical problem: fluid, body, release and contact unchanged
    assert (s.fluid, s.body, s.contact, s.domain) == (quick.fluid, quick.body,
                                                      quick.contact, quick.domain)
    assert s.hash() != quick.hash()


def _run(**kw):
    base = dict(eta=0.01, alpha=1.0, target_st=40.0, status="finished", message="rebound",
                St=40.0, Re=40.0, V_t=-0.3, Vc_over_Vt=0.5, minus_Vr_over_Vc=0.9, e=0.45,
                t_c=1e-5, tc_Vt_over_D=0.002, min_gap_over_R=0.009, contact=True,
                rebounded=True, mu=0.017, k_n=1e9, steps=100, cells=100, wall_time_s=1.0,
                cpu_time_s=1.0, origin="ran")
    base.update(kw)
    return RS.Run(**base)


def test_e_is_the_measured_value_or_zero_without_rebound():
    assert C.e_or_zero(_run()) == 0.45
    assert C.e_or_zero(_run(rebounded=False, e=math.nan, message="settled")) == 0.0


def test_the_quick_reference_is_the_seed_resolution_on_the_quick_scene(quick):
    """The resolved reference of the quick tier is the quick scene at the seed's grid (30
    cells per diameter, 20 across eta R, 100 x cells per radius at the gap): finer than every
    corrected grid, and the same release, fluid, body and contact."""
    over = C.resolved_overrides(C.PARAMS["quick"]["resolved_grid"])
    seed = RS.base_scene("full").grid
    ref = quick.with_overrides(**over)
    assert (ref.grid.cells_per_diameter, ref.grid.gap_cells, ref.grid.x_gap_cells_per_radius) \
        == (seed.cells_per_diameter, seed.gap_cells, seed.x_gap_cells_per_radius) == (30, 20, 100)
    assert ref.grid.cells_per_diameter >= max(C.PARAMS["quick"]["cells_per_diameter"])
    assert (ref.fluid, ref.body, ref.contact) == (quick.fluid, quick.body, quick.contact)
    assert C.resolved_overrides({}) == {}


@pytest.mark.parametrize("tier", ["quick", "full"])
def test_the_corrected_grids_have_the_neck_band_and_the_study_point_is_a_case_point(tier):
    """Every corrected grid of the case gets the neck band (a measured r(s) table exists for
    it: the scene parses), and the neck study's point is one of the compared points (its
    reference is the case's resolved run there)."""
    p = C.PARAMS[tier]
    assert p["neck_cells_per_radius"] == 50.0
    base = RS.base_scene(p["base"])
    for cpd in p["cells_per_diameter"]:
        s = RS.corrected_scene(base, cpd, neck_cells_per_radius=p["neck_cells_per_radius"])
        assert s.lubrication.neck_cells_per_radius == 50.0 and s.grid.wall_band is False
        assert s.hash() != RS.corrected_scene(base, cpd).hash()
    assert p["contact_damping"] == "gap"
    s = C._corrected(p, base, 15.0)
    assert (s.lubrication.neck_cells_per_radius, s.lubrication.contact_damping) == (50.0, "gap")
    q = p["neck_study"]
    assert q["ratio"] in p["points"][q["alpha"]]
    assert 0.0 in q["corrected_neck"] and p["neck_cells_per_radius"] in q["corrected_neck"]
