"""MAC grid builders: the seed preset, the banded builder and its cell count without
building, the padded geometry, bad inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.grid import (
    EXACT_COUNT_LIMIT,
    Axis,
    BandError,
    Grid,
    banded_axis,
    banded_cell_count,
    banded_widths,
    neck_half_width,
    rebound_bands,
    rebound_cell_counts,
    rebound_grid,
    seed_grid,
    uniform_axis,
    uniform_grid,
    wall_band,
)

TINY = 1e-9


# --- seed preset ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def seed():
    return seed_grid()


def test_seed_domain_and_boundaries(seed):
    assert seed.x.faces[0] == 0.0 and seed.x.faces[-1] == 20.0
    assert seed.y.faces[0] == 0.0 and seed.y.faces[-1] == 100.0
    assert (seed.x.lo, seed.x.hi, seed.y.lo, seed.y.hi) == ("symmetry", "wall", "wall", "wall")
    assert seed.shape == (94, 1500)  # 1460 before the wall band covered the film (3 eta R)


def test_seed_twenty_cells_across_the_cutoff(seed):
    # eta R = 0.01 R: exactly 20 cells lie below it, each 5e-4 R wide
    below = seed.y.faces[1:] <= 0.01 + 1e-12
    assert np.count_nonzero(below) == 20
    np.testing.assert_allclose(seed.y.widths[:20], 0.01 / 20, rtol=1e-12)
    assert seed.y.faces[20] == pytest.approx(0.01, abs=1e-12)


def test_seed_thirty_cells_per_diameter_on_the_fall_path(seed):
    # y: uniform D/30 from about R to the release height + 1.5 R (the fall path)
    c, w = seed.y.centres, seed.y.widths
    path = (c > 1.0) & (c < 91.5)
    np.testing.assert_allclose(2.0 / w[path], 30.0, rtol=1e-9)
    # x: at least 30 cells per diameter across the disc (|x| < 1.5 R), and exactly 30 in the
    # uniform band next to its edge
    xc, xw = seed.x.centres, seed.x.widths
    assert np.all(xw[xc < 1.5] <= 2.0 / 30.0 * (1 + TINY))
    band = (xc > 0.9) & (xc < 1.5)
    np.testing.assert_allclose(2.0 / xw[band], 30.0, rtol=1e-9)
    # lubrication neck |x| < 0.3 R: 100 cells per radius
    np.testing.assert_allclose(xw[xc < 0.3], 0.01, rtol=1e-12)


def test_seed_stretching_ratio_bounded(seed):
    assert seed.x.max_ratio <= 1.1 + TINY
    assert seed.y.max_ratio <= 1.1 + TINY


def test_rebound_grid_scales_with_radius():
    g1, g2 = seed_grid(radius=1.0), seed_grid(radius=0.003)
    assert g1.shape == g2.shape
    np.testing.assert_allclose(g2.x.faces, 0.003 * g1.x.faces, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(g2.y.faces, 0.003 * g1.y.faces, rtol=1e-9, atol=1e-15)


def test_rebound_grid_resolution_knobs():
    g = rebound_grid(1.0, 0.1, 20.0, 100.0, 90.0, cells_per_diameter=15.0, gap_cells=10)
    assert np.count_nonzero(g.y.faces[1:] <= 0.1 + 1e-12) == 10
    c = g.y.centres
    np.testing.assert_allclose(2.0 / g.y.widths[(c > 2) & (c < 91)], 15.0, rtol=1e-9)


# --- banded builder ---------------------------------------------------------------------------


@st.composite
def band_specs(draw):
    """Bands that leave the builder the room its documented guarantee needs: each band
    starts after the geometric transition into it (about ``(h1 - h0) r / (r - 1)`` long)
    and the tail after the last band is long enough for widths that grow (at least
    ``3/(r - 1) + 10`` cells; shorter tails hit the bug recorded below)."""
    ratio = draw(st.floats(1.02, 1.3))
    h0 = draw(st.floats(1e-3, 1e-2))
    nb = draw(st.integers(1, 3))
    bands, start, h = [], 0.0, h0
    for k in range(nb):
        if k:
            h_new = h * draw(st.floats(1.0, 20.0))
            start += (h_new - h) * ratio / (ratio - 1.0) + h_new
            h = h_new
        length = h * draw(st.integers(1, 40))
        bands.append((start, start + length, h))
        start += length
    hi = start + h * (3.0 / (ratio - 1.0) + 10.0) * draw(st.floats(1.0, 10.0))
    return bands, ratio, hi


@settings(max_examples=60, deadline=None)
@given(band_specs())
def test_banded_lands_on_both_ends_with_bounded_ratio(spec):
    bands, ratio, hi = spec
    ax = banded_axis(0.0, hi, bands, ratio)
    assert ax.faces[0] == 0.0
    assert ax.faces[-1] == hi
    assert np.all(np.diff(ax.faces) > 0)
    assert ax.max_ratio <= ratio * (1 + TINY)
    # the first band is uniform at its h
    h0 = bands[0][2]
    m = max(1, int(round(bands[0][1] / h0)))
    np.testing.assert_allclose(ax.widths[:m], h0, rtol=1e-12)


# formerly a strict xfail (ratios 3.3 and 1.51): the tail now takes over band cells
@pytest.mark.parametrize("hi,ratio", [(1.03, 1.1), (1.11, 1.02)])
def test_banded_short_tail_keeps_ratio_or_raises(hi, ratio):
    try:
        ax = banded_axis(0.0, hi, [(0.0, 1.0, 0.1)], ratio)
    except ValueError:
        return
    assert ax.max_ratio <= ratio * (1 + TINY)


# --- counting without building -----------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(band_specs(), st.floats(0.0, 1.0))
def test_banded_cell_count_is_the_built_axis(spec, cut):
    """The count the scene validation uses is the axis banded_axis builds, also where the
    domain ends before the bands (``hi`` anywhere from the first band's end on)."""
    bands, ratio, hi = spec
    hi = bands[0][1] + cut * (hi - bands[0][1])
    try:
        ax = banded_axis(0.0, hi, bands, ratio)
    except ValueError:
        return  # bands beyond hi or an unclosable tail: the scene checks report those
    n, end = banded_cell_count(0.0, hi, bands, ratio)
    widths, end_w = banded_widths(0.0, hi, bands, ratio)
    assert n == ax.n == len(widths) and end == end_w
    np.testing.assert_array_equal(ax.faces[:-1], np.concatenate([[0.0], np.cumsum(widths)])[:-1])


@settings(max_examples=40, deadline=None)
@given(st.floats(0.002, 0.5), st.floats(4.0, 40.0), st.integers(4, 40), st.floats(2.0, 200.0),
       st.floats(1.02, 1.5), st.floats(1.0, 20.0))
def test_rebound_cell_counts_are_the_built_grid(eta, cpd, gap_cells, xg, ratio, release):
    release = max(release, 1.0 + 3.0 * eta)
    args = (1e-3, eta, 0.02, 1e-3 * (release + 10.0), 1e-3 * release, cpd, gap_cells, xg,
            ratio)
    try:
        g = rebound_grid(*args)
    except ValueError:
        return
    (nx, _), (ny, _) = rebound_cell_counts(*args)
    assert (nx, ny) == g.shape


def test_refused_bands_raise_band_error_and_unclosable_tails_a_plain_value_error():
    for bands, ratio in (([(0.0, 1.0, 0.1)], 1.0), ([(0.0, 0.0, 0.1)], 1.1),
                         ([(0.5, 1.0, 0.1)], 1.1)):
        with pytest.raises(BandError):
            banded_cell_count(0.0, 10.0, bands, ratio)
        with pytest.raises(BandError):
            banded_axis(0.0, 10.0, bands, ratio)
    with pytest.raises(ValueError, match="cannot close the axis") as info:
        banded_cell_count(0.0, 0.51, [(0.0, 0.5, 0.5)], 1.01)
    assert not isinstance(info.value, BandError)


def test_absurd_bands_are_counted_roughly_without_building():
    bands = [(0.0, 1.0, 1e-7)]  # 1e7 cells: far beyond EXACT_COUNT_LIMIT
    assert 1.0 / 1e-7 > EXACT_COUNT_LIMIT
    assert banded_cell_count(0.0, 2.0, bands, 1.1) == (int(1.0 / 1e-7), 1.0)


def test_rebound_bands_are_the_wall_band_and_the_neck():
    """The rule ibm_setups.wall_bands shares: gap_cells cells across eta R up to 3 eta R,
    never coarser than the body cells; the neck out to max(0.3 R, 2 sqrt(2 eta) R)."""
    xb, yb = rebound_bands(2.0, 0.02, 10.0, cells_per_diameter=30.0, gap_cells=20)
    assert yb[0] == (0.0, *wall_band(2.0, 0.02, 20, 4.0 / 30.0)) == (0.0, 0.12, 0.002)
    assert xb[0][1] == neck_half_width(2.0, 0.02) == 2.0 * 2.0 * np.sqrt(0.04)
    assert neck_half_width(1.0, 1e-3) == 0.3
    assert wall_band(1.0, 0.5, 2, 0.1, film_factor=1.0) == (0.5, 0.1)  # capped at h_body



def test_a_corrected_grid_has_the_body_cells_and_optionally_the_neck_band_in_x():
    """Without the wall band: the body's cells 2R/cpd everywhere, or, with
    neck_cells_per_radius = N, x cells R/N over the neck (the width r(s) is measured with,
    core.film.NECK_HALF_WIDTH, for eta <= 0.01125); y is the same either way."""
    from core.film import NECK_HALF_WIDTH

    h = 2.0 / 15.0
    xb0, yb0 = rebound_bands(1.0, 0.01, 30.0, 15.0, with_wall_band=False)
    assert xb0 == [(0.0, 1.5, h)] and yb0 == [(0.0, 31.5, h)]
    xb, yb = rebound_bands(1.0, 0.01, 30.0, 15.0, with_wall_band=False,
                           neck_cells_per_radius=50.0)
    assert yb == yb0
    assert xb == [(0.0, NECK_HALF_WIDTH, 0.02), (NECK_HALF_WIDTH, 1.5, h)]
    g = rebound_grid(1.0, 0.01, 8.0, 60.0, 30.0, 15.0, with_wall_band=False,
                     neck_cells_per_radius=50.0)
    w = np.diff(g.x.faces)
    assert np.allclose(w[g.x.faces[1:] <= NECK_HALF_WIDTH + 1e-12], 0.02)
    assert np.allclose(np.diff(g.y.faces)[g.y.faces[1:] <= 31.5], h)

# recorded at commit 5df2d0c, before the wall band and the neck became core.grid.wall_band and
# neck_half_width: the quick and the seed scenes (SI), and seed_grid (R = 1)
RECORDED_REBOUND_BANDS = {
    (0.001, 0.01, 0.03, 15.0, 10, 50.0): (
        ((0.0, 0.0003, 2e-05), (0.0003, 0.0015, 0.00013333333333333334)),
        ((0.0, 3e-05, 1.0000000000000002e-06), (3e-05, 0.0315, 0.00013333333333333334))),
    (0.001, 0.01, 0.09, 30.0, 20, 100.0): (
        ((0.0, 0.0003, 1e-05), (0.0003, 0.0015, 6.666666666666667e-05)),
        ((0.0, 3e-05, 5.000000000000001e-07), (3e-05, 0.0915, 6.666666666666667e-05))),
    (1.0, 0.01, 90.0, 30.0, 20, 100.0): (
        ((0.0, 0.3, 0.01), (0.3, 1.5, 0.06666666666666667)),
        ((0.0, 0.03, 0.0005), (0.03, 91.5, 0.06666666666666667))),
}


@pytest.mark.parametrize("args", sorted(RECORDED_REBOUND_BANDS))
def test_rebound_bands_are_the_recorded_ones_bit_for_bit(args):
    """The DNS grids must not move by an ulp: the bands (sums, products, quotients and
    square roots, correctly rounded on every machine) are the recorded floats."""
    xb, yb = rebound_bands(*args)
    got = tuple(tuple(tuple(float(v) for v in b) for b in bb) for bb in (xb, yb))
    assert got == RECORDED_REBOUND_BANDS[args]


# --- padded geometry ---------------------------------------------------------------------------


def test_padded_geometry_conventions():
    ax = Axis(np.array([0.0, 1.0, 3.0, 6.0]), "symmetry", "wall")
    np.testing.assert_allclose(ax.padded_widths(), [1, 1, 2, 3, 3])
    np.testing.assert_allclose(ax.padded_centre_distances()[1:-1], [1, 1.5, 2.5, 3])
    pa = Axis(np.array([0.0, 1.0, 3.0, 6.0]), "periodic", "periodic")
    np.testing.assert_allclose(pa.padded_widths(), [3, 1, 2, 3, 1])
    # wrapped distances: the outermost faces see the neighbours across the period
    np.testing.assert_allclose(pa.padded_centre_distances(), [2.5, 2, 1.5, 2.5, 2, 1.5])
    g = Grid(ax, pa)
    assert g.shape_p == (5, 5) and g.shape_u == (6, 5) and g.shape_v == (5, 6)
    np.testing.assert_allclose(g.cell_areas().sum(), 36.0)


# --- bad inputs --------------------------------------------------------------------------------


@pytest.mark.parametrize("faces", [[0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 2.0, 1.0],
                                   [0.0, np.nan, 1.0], [0.0, 1.0, np.inf]])
def test_axis_rejects_bad_faces(faces):
    with pytest.raises(ValueError):
        Axis(np.array(faces))


@pytest.mark.parametrize("lo,hi", [("wall", "slip"), ("periodic", "wall"), ("wall", "periodic")])
def test_axis_rejects_bad_boundaries(lo, hi):
    with pytest.raises(ValueError):
        Axis(np.linspace(0, 1, 5), lo, hi)


@pytest.mark.parametrize("args", [(1.0, 0.0, 4), (0.0, 1.0, 1), (0.0, 0.0, 4)])
def test_uniform_axis_rejects_bad_input(args):
    with pytest.raises(ValueError):
        uniform_axis(*args)


def test_uniform_grid_rejects_bad_boundary():
    with pytest.raises(ValueError):
        uniform_grid(4, 4, bc_x=("wall", "outflow"))


@pytest.mark.parametrize("bands,ratio,hi", [
    ([(0.0, 1.0, 0.1)], 1.0, 10.0),            # ratio must exceed 1
    ([(0.0, 1.0, 0.1)], 0.9, 10.0),
    ([(0.0, 1.0, -0.1)], 1.1, 10.0),           # h > 0
    ([(0.0, 0.0, 0.1)], 1.1, 10.0),            # end > start
    ([(0.5, 1.0, 0.1)], 1.1, 10.0),            # first band starts at lo
    ([(0.0, 20.0, 0.1)], 1.1, 10.0),           # bands beyond hi
])
def test_banded_rejects_bad_input(bands, ratio, hi):
    with pytest.raises(ValueError):
        banded_axis(0.0, hi, bands, ratio)
