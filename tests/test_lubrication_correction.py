"""The helpers of the ``lubrication-correction`` case (verification/cases/
lubrication_correction.py) and one small run of the case itself: which activations a grid
allows, the corrected force, the activation a grid would need for a tolerance, the extent
of the square cells, and a record whose numbers obey the identity the case relies on
(below the activation gap the corrected error is ``r_grid - r_table``; above it nothing
changes)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from core.film import FilmCorrection, resolved_fraction
from theory.lubrication import jeffrey_onishi
from verification.cases.lubrication_correction import (
    allowed_activations,
    corrected_force,
    equal_s_spread,
    needed_activation,
    uniform_extent,
    zero_error_offset,
)


def test_an_activation_gap_above_the_radius_is_not_allowed():
    assert allowed_activations(2.0 / 15.0, [4, 8]) == [4]  # 8 cells: 1.07 R
    assert allowed_activations(2.0 / 30.0, [4, 8]) == [4, 8]
    assert allowed_activations(0.125, [8, 9]) == [8]  # exactly R is allowed
    assert allowed_activations(2.0, [1]) == []


def test_the_correction_restores_the_exact_force_of_a_grid_that_resolves_the_table_share():
    spacing = 2.0 / 15.0
    corr = FilmCorrection(mu=1.0, radius=1.0, eta=1e-4, spacing=spacing, activation_cells=4)
    for d in (1.001, 1.05, 1.1, 1.5):
        gap = d - 1.0
        jo = float(jeffrey_onishi(d))
        grid_force = resolved_fraction(gap / spacing) * jo
        assert corrected_force(grid_force, corr, gap, -1.0) == pytest.approx(jo, rel=1e-13)
        # a body moving away feels the film pulling it back: the correction changes sign
        assert corrected_force(-grid_force, corr, gap, 1.0) == pytest.approx(-jo, rel=1e-13)
    for gap in (corr.activation_gap, 1.0):  # at and above h_a: the grid's force, bit for bit
        assert corrected_force(26.021, corr, gap, -1.0) == 26.021


def test_the_needed_activation_is_the_largest_gap_the_grid_misses():
    s = [0.0075, 0.75, 3.75, 7.5]
    dev = [1e-4, 0.006, -0.006, -0.008]
    assert needed_activation(s, [-0.99, -0.52, -0.126, -0.066], dev, 0.03) == 7.5
    assert needed_activation(s, [-0.99, -0.52, -0.029, -0.02], dev, 0.03) == 0.75
    assert needed_activation(s, [-0.02, 0.01, 0.0, 0.029], dev, 0.03) == 0.0
    # the correction itself misses by more than the tolerance below the miss: none helps
    assert math.isnan(needed_activation(s, [-0.99, -0.52, -0.126, -0.066],
                                        [1e-4, 0.04, 0.0, 0.0], 0.03))


def test_uniform_extent_stops_at_the_first_cell_of_another_width():
    assert uniform_extent(np.array([0.0, 1.0, 2.0, 3.0, 4.5, 7.0]), 1.0) == 3.0
    assert uniform_extent(np.array([0.0, 0.5, 1.0]), 0.5) == 1.0
    assert uniform_extent(np.array([0.0, 2.0, 3.0]), 1.0) == 0.0
    from verification.film_calibration import uniform_gap_grid

    spacing = 2.0 / 15.0
    g = uniform_gap_grid(1.5, spacing)
    assert uniform_extent(g.x.faces, spacing) == pytest.approx(11 * spacing, rel=1e-12)
    assert uniform_extent(g.y.faces, spacing) == pytest.approx(22 * spacing, rel=1e-12)


def test_the_zero_error_offset_is_interpolated_between_the_samples_that_bracket_it():
    assert zero_error_offset([0.0, 0.25, 0.28], [-0.06, -0.006, 0.0008]) == pytest.approx(
        0.25 + 0.006 * 0.03 / 0.0068, rel=1e-12)
    assert zero_error_offset([0.0, 0.2, 0.3], [-0.1, 0.0, 0.1]) == 0.2
    assert math.isnan(zero_error_offset([0.0, 0.25, 0.3], [-0.06, -0.02, -0.01]))  # no zero
    assert math.isnan(zero_error_offset([], []))


def test_the_equal_s_spread_compares_grids_at_the_same_cells_across_the_gap():
    pts = [(15, 7.5, 0.277), (30, 7.5, 0.275), (30, 15.0, 0.262), (15, 3.0, math.nan)]
    assert equal_s_spread(pts) == pytest.approx(0.002, abs=1e-12)
    assert math.isnan(equal_s_spread([(15, 7.5, 0.277), (30, 15.0, 0.262)]))


def test_a_small_run_of_the_case_obeys_the_corrections_identity(tmp_path):
    """15 cells per diameter at d/a = 1.1 (corrected: the error is r_grid - r_table) and
    2 (above h_a = 0.53 R: untouched, the grid's -6.6 %, so the 3 % criterion fails and
    the record says which activation would be needed)."""
    from verification import case as case_mod

    case = case_mod.discover()["lubrication-correction"]
    small = {**case.params["quick"], "d_over_a": [1.1, 2.0], "cells_per_diameter": [15],
             "interpolation_check": [],
             "neck_grid": {"neck_cells_per_radius": 50.0, "cells_per_diameter": [15]}}
    rec = case_mod.run_case(dataclasses.replace(case, params={"quick": small}), "quick",
                            tmp_path)
    m = rec["metrics"]
    r_grid = 1.0 + m["rel_error_uncorrected_cpd15_d1.1"]
    assert m["rel_error_corrected_cpd15_d1.1"] == pytest.approx(
        r_grid - resolved_fraction(0.1 / (2.0 / 15.0)), abs=1e-12)
    assert abs(m["rel_error_corrected_cpd15_d1.1"]) < 0.01
    assert m["rel_error_corrected_cpd15_d2"] == m["rel_error_uncorrected_cpd15_d2"]
    assert -0.08 < m["rel_error_corrected_cpd15_d2"] < -0.05
    assert m["max_change_above_activation"] == 0.0
    assert m["activation_needed_cells_cpd15"] == pytest.approx(7.5, rel=1e-12)
    # the diagnostic: the miss above activation is a shift of the surface by a fraction of
    # a cell (a disc 0.28 cells larger removes it; the error's zero lies in 0.25-0.3)...
    assert abs(m["max_rel_error_offset_disc_cpd15"]) < 0.005
    assert 0.25 < m["zero_error_offset_cpd15_d2"] < 0.3
    # ...which a grid resolving the film does not have there: the same offset ruins it
    assert abs(m["resolved_film_rel_error_d1.1"]) < 0.02
    assert m["resolved_film_rel_error_offset_d1.1"] > 0.3
    assert m["resolved_film_rel_error_d2"] < -0.04
    assert abs(m["resolved_film_rel_error_offset_d2"]) < 0.01
    assert any("a fixed fraction of a cell" in n for n in rec["notes"])
    assert any("would ruin the resolved reference's film" in n for n in rec["notes"])
    # the neck band's grid: corrected where the correction acts, to its table's accuracy
    # (the table was measured on this grid); above h_a the grid's own error, untouched
    assert m["neck_max_rel_error_where_corrected_cpd15"] < 0.01
    assert m["neck_max_fraction_deviation"] < 0.01
    assert 0.02 < m["neck_max_rel_error_above_activation_cpd15"] < 0.06
    assert rec["criteria_passed"] == {"square_cells_at_the_gap": True,
                                      "max_rel_error_corrected_cpd15": False,
                                      "no_double_counting": True,
                                      "max_resolved_fraction_deviation": True,
                                      "neck_max_rel_error_where_corrected": True,
                                      "neck_max_fraction_deviation": True}
    assert (tmp_path / "tables" / "T-LUBC-6.md").is_file()
    assert any("FAILS by" in n and "above 7.5 cells" in n for n in rec["notes"])
    assert (tmp_path / "tables" / "T-LUBC-1.md").is_file()
    assert (tmp_path / "figures" / "lubrication_correction.png").is_file()


def test_a_zero_diagnostic_offset_is_refused_before_any_solve(tmp_path):
    from verification import case as case_mod

    case = case_mod.discover()["lubrication-correction"]
    bad = {**case.params["quick"], "offset_disc_cells": 0.0}
    rec = case_mod.run_case(dataclasses.replace(case, params={"quick": bad}), "quick",
                            tmp_path)
    assert not rec["passed"] and "offset_disc_cells = 0.0" in rec["error"]
    assert rec["metrics"] == {}  # refused before the first solve: no metric was recorded
