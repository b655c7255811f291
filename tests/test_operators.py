"""Stencils of ``core.operators`` and ghost filling of ``core.boundaries``: numba kernels equal
their numpy references; the advection operator conserves kinetic energy to round-off for a
discretely divergence-free field on any stretched grid and BC mix; the explicit Laplacians
equal the sparse operators the implicit solvers use; divergence and gradient are adjoint;
ghost values reproduce each boundary condition."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import AXIS_BCS, geom, grids, random_axis, solenoidal

from core import operators as ops
from core.boundaries import Boundaries
from core.grid import Axis, Grid

EPS = np.finfo(float).eps


# --- numba kernels against their numpy references --------------------------------------------


@settings(max_examples=40, deadline=None)
@given(grids())
def test_kernels_match_numpy_references(gr):
    grid, rng = gr
    dxc, dxf, dyc, dyf = geom(grid)
    u = rng.standard_normal(grid.shape_u)
    v = rng.standard_normal(grid.shape_v)
    p = rng.standard_normal(grid.shape_p)
    pairs = [
        (ops.divergence(u, v, dxc, dyc), ops.divergence_numpy(u, v, dxc, dyc)),
        (ops.gradient_x(p, dxf), ops.gradient_x_numpy(p, dxf)),
        (ops.gradient_y(p, dyf), ops.gradient_y_numpy(p, dyf)),
        (ops.laplacian_u(u, dxc, dxf, dyc, dyf), ops.laplacian_u_numpy(u, dxc, dxf, dyc, dyf)),
        (ops.laplacian_v(v, dxc, dxf, dyc, dyf), ops.laplacian_v_numpy(v, dxc, dxf, dyc, dyf)),
        (ops.advection_u(u, v, dxc, dxf, dyc, dyf),
         ops.advection_u_numpy(u, v, dxc, dxf, dyc, dyf)),
        (ops.advection_v(u, v, dxc, dxf, dyc, dyf),
         ops.advection_v_numpy(u, v, dxc, dxf, dyc, dyf)),
    ]
    for k, (a, b) in enumerate(pairs):
        assert a.shape == b.shape, k
        scale = np.max(np.abs(b)) + 1e-300
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * scale, err_msg=f"kernel {k}")


# --- energy conservation of the advection operator ----------------------------------------


@settings(max_examples=60, deadline=None)
@given(grids())
def test_advection_conserves_kinetic_energy(gr):
    """``sum u . N(u) dV`` over the unknowns vanishes to round-off (skew-symmetry of the
    Verstappen-Veldman form) for a discretely solenoidal field, any stretching, any BCs."""
    grid, rng = gr
    dxc, dxf, dyc, dyf = geom(grid)
    u, v = solenoidal(grid, rng)
    B = Boundaries(grid)
    div = ops.divergence(u, v, dxc, dyc)[B.p_slices()]
    assert np.max(np.abs(div)) <= 1e3 * EPS * (np.max(np.abs(u)) / dxc.min()
                                               + np.max(np.abs(v)) / dyc.min())
    au = ops.advection_u(u, v, dxc, dxf, dyc, dyf)
    av = ops.advection_v(u, v, dxc, dxf, dyc, dyf)
    su, sv = B.u_slices(), B.v_slices()
    Vu = dxf[su[0], None] * dyc[None, su[1]]
    Vv = dxc[sv[0], None] * dyf[None, sv[1]]
    work = np.sum(u[su] * au[su] * Vu) + np.sum(v[sv] * av[sv] * Vv)
    scale = np.sum(np.abs(u[su] * au[su]) * Vu) + np.sum(np.abs(v[sv] * av[sv]) * Vv)
    assert abs(work) <= 1e3 * EPS * scale


def test_advection_energy_is_not_conserved_for_a_divergent_field():
    """Control: the cancellation above is not generic. A random (non-solenoidal) field
    exchanges energy with the advection term at O(1) relative level."""
    rng = np.random.default_rng(2)
    grid = Grid(random_axis(rng, 12, ("symmetry", "wall"), 0.5),
                random_axis(rng, 10, ("wall", "wall"), 0.5))
    B = Boundaries(grid)
    dxc, dxf, dyc, dyf = geom(grid)
    u = B.fill_u(rng.standard_normal(grid.shape_u))
    v = B.fill_v(rng.standard_normal(grid.shape_v))
    au, av = ops.advection_u(u, v, dxc, dxf, dyc, dyf), ops.advection_v(u, v, dxc, dxf, dyc, dyf)
    su, sv = B.u_slices(), B.v_slices()
    Vu = dxf[su[0], None] * dyc[None, su[1]]
    Vv = dxc[sv[0], None] * dyf[None, sv[1]]
    work = np.sum(u[su] * au[su] * Vu) + np.sum(v[sv] * av[sv] * Vv)
    scale = np.sum(np.abs(u[su] * au[su]) * Vu) + np.sum(np.abs(v[sv] * av[sv]) * Vv)
    assert abs(work) > 1e-3 * scale


# --- explicit stencils against the implicit operators ------------------------------------------


def sparse_2d(ox, oy):
    return (sp.kron(ox.sparse_L(), sp.identity(oy.m))
            + sp.kron(sp.identity(ox.m), oy.sparse_L())).tocsr()


@settings(max_examples=40, deadline=None)
@given(grids())
def test_laplacian_stencils_equal_sparse_operators(gr):
    grid, rng = gr
    B = Boundaries(grid)
    dxc, dxf, dyc, dyf = geom(grid)
    for var in "uvp":
        if var == "u":
            q = B.fill_u(rng.standard_normal(grid.shape_u))
            lap = ops.laplacian_u(q, dxc, dxf, dyc, dyf)
            sl, (ox, oy) = B.u_slices(), B.u_operators()
        elif var == "v":
            q = B.fill_v(rng.standard_normal(grid.shape_v))
            lap = ops.laplacian_v(q, dxc, dxf, dyc, dyf)
            sl, (ox, oy) = B.v_slices(), B.v_operators()
        else:
            # pressure: the projection's operator D G, with G zero on wall/symmetry faces
            q = B.fill_p(rng.standard_normal(grid.shape_p))
            gx, gy = ops.gradient_x(q, dxf), ops.gradient_y(q, dyf)
            B.fill_u(gx)
            B.fill_v(gy)
            lap = ops.divergence(gx, gy, dxc, dyc)
            sl, (ox, oy) = B.p_slices(), B.p_operators()
        L = sparse_2d(ox, oy)
        expect = (L @ q[sl].ravel()).reshape(q[sl].shape)
        # round-off bound of the stencil as the kernel evaluates it: ghost values (up to
        # max |q| of the padded array) times unfolded coefficients 1/(dc df); the folded
        # sparse row sum can be much smaller (wall ghosts cancel part of the centre)
        hx = min(np.min(dxc), np.min(dxf))
        hy = min(np.min(dyc), np.min(dyf))
        scale = np.max(np.abs(q)) * 2.0 * (1.0 / hx**2 + 1.0 / hy**2)
        # and the spacings themselves: differences of coordinates of size |x| carry an
        # error eps |x|, so two ways of computing a spacing h differ by ~eps |x|/h relative
        # (faces near 0.55 with h = 0.0067 gave 1e2 eps)
        coord = max(np.max(np.abs(grid.x.faces)), np.max(np.abs(grid.y.faces)))
        scale *= 1.0 + coord / min(hx, hy)
        np.testing.assert_allclose(lap[sl], expect, rtol=0, atol=1e2 * EPS * scale,
                                   err_msg=f"variable {var}")


@settings(max_examples=30, deadline=None)
@given(grids())
def test_divergence_and_gradient_are_adjoint(gr):
    """``sum_cells p (D u) A = - sum_faces (G p) u V`` for u vanishing on the boundary faces
    (summation by parts), the property that makes the projection an orthogonal one."""
    grid, rng = gr
    B = Boundaries(grid)
    dxc, dxf, dyc, dyf = geom(grid)
    u = B.fill_u(rng.standard_normal(grid.shape_u))
    v = B.fill_v(rng.standard_normal(grid.shape_v))
    p = B.fill_p(rng.standard_normal(grid.shape_p))
    sp_, su, sv = B.p_slices(), B.u_slices(), B.v_slices()
    lhs = np.sum(p[sp_] * ops.divergence(u, v, dxc, dyc)[sp_] * grid.cell_areas())
    Vu = dxf[su[0], None] * dyc[None, su[1]]
    Vv = dxc[sv[0], None] * dyf[None, sv[1]]
    rhs = -(np.sum(ops.gradient_x(p, dxf)[su] * u[su] * Vu)
            + np.sum(ops.gradient_y(p, dyf)[sv] * v[sv] * Vv))
    scale = np.sum(np.abs(p[sp_]) * (np.abs(u[2:-1, 1:-1]).max() + np.abs(v).max())
                   * grid.cell_areas() / np.minimum.outer(grid.x.widths, grid.y.widths))
    assert abs(lhs - rhs) <= 1e2 * EPS * scale


# --- ghost filling -------------------------------------------------------------------------------


@pytest.mark.parametrize("bx", AXIS_BCS)
@pytest.mark.parametrize("by", AXIS_BCS)
def test_ghost_filling_reproduces_each_bc(bx, by):
    rng = np.random.default_rng(hash((bx, by)) % 2**32)
    grid = Grid(random_axis(rng, 7, bx, 0.5), random_axis(rng, 6, by, 0.5))
    walls = {s: float(rng.uniform(-2, 2)) for s, k in
             (("left", bx[0]), ("right", bx[1]), ("bottom", by[0]), ("top", by[1])) if k == "wall"}
    B = Boundaries(grid, wall_velocity=walls)
    nx, ny = grid.shape
    u = B.fill_u(rng.standard_normal(grid.shape_u))
    v = B.fill_v(rng.standard_normal(grid.shape_v))
    p = B.fill_p(rng.standard_normal(grid.shape_p))
    J, I = slice(1, ny + 1), slice(1, nx + 1)
    # x direction: u normal, v tangential, p Neumann or periodic
    if grid.x.periodic:
        np.testing.assert_array_equal(u[nx + 1], u[1])
        np.testing.assert_array_equal(u[0], u[nx])
        np.testing.assert_array_equal(u[nx + 2], u[2])
        np.testing.assert_array_equal(v[0], v[nx])
        np.testing.assert_array_equal(v[nx + 1], v[1])
        np.testing.assert_array_equal(p[0], p[nx])
        np.testing.assert_array_equal(p[nx + 1], p[1])
    else:
        # no flux through the side (corner ghosts, outside every unknown's stencil, excluded)
        assert np.all(u[1, J] == 0) and np.all(u[nx + 1, J] == 0)
        for side, ghost, first in (("left", 0, 1), ("right", nx + 1, nx)):
            kind = B.kind(side)
            if kind == "wall":  # tangential velocity on the wall = U_wall
                np.testing.assert_allclose(0.5 * (v[ghost] + v[first]), walls[side], atol=1e-14)
            else:  # symmetry: zero normal gradient
                np.testing.assert_array_equal(v[ghost], v[first])
            np.testing.assert_array_equal(p[ghost], p[first])
    if grid.y.periodic:
        np.testing.assert_array_equal(v[:, ny + 1], v[:, 1])
        np.testing.assert_array_equal(v[:, 0], v[:, ny])
        np.testing.assert_array_equal(u[:, 0], u[:, ny])
        np.testing.assert_array_equal(u[:, ny + 1], u[:, 1])
        np.testing.assert_array_equal(p[I, 0], p[I, ny])
    else:
        assert np.all(v[I, 1] == 0) and np.all(v[I, ny + 1] == 0)
        for side, ghost, first in (("bottom", 0, 1), ("top", ny + 1, ny)):
            if B.kind(side) == "wall":
                np.testing.assert_allclose(0.5 * (u[:, ghost] + u[:, first]), walls[side],
                                           atol=1e-14)
            else:
                np.testing.assert_array_equal(u[:, ghost], u[:, first])
            np.testing.assert_array_equal(p[I, ghost], p[I, first])
    # no flux through walls and symmetry planes, periodic fluxes cancel: the discrete
    # divergence theorem gives a zero net volume source
    dxc, _, dyc, _ = geom(grid)
    div = ops.divergence(u, v, dxc, dyc)[I, J]
    net = np.sum(div * grid.cell_areas())
    assert abs(net) <= 1e-12 * np.sum(np.abs(div) * grid.cell_areas())


def test_wall_velocity_on_a_non_wall_side_is_rejected():
    grid = Grid(Axis(np.linspace(0, 1, 5), "symmetry", "wall"), Axis(np.linspace(0, 1, 5)))
    with pytest.raises(ValueError):
        Boundaries(grid, wall_velocity={"left": 1.0})
    with pytest.raises(ValueError):
        Boundaries(grid, wall_velocity={"middle": 1.0})
    Boundaries(grid, wall_velocity={"left": 0.0, "top": 1.0})  # zero on symmetry is fine


def test_max_cfl_rate_matches_numpy_reference():
    from core.grid import Axis, Grid

    rng = np.random.default_rng(3)
    g = Grid(Axis(np.cumsum(np.r_[0, rng.uniform(0.5, 2, 17)]), "symmetry", "wall"),
             Axis(np.cumsum(np.r_[0, rng.uniform(0.5, 2, 23)])))
    G = g.geometry()
    u, v = rng.standard_normal(g.shape_u), rng.standard_normal(g.shape_v)
    ref = ops.max_cfl_rate_numpy(u, v, G["dxc"], G["dyc"])
    assert ref > 0
    assert abs(ops.max_cfl_rate(u, v, G["dxc"], G["dyc"]) - ref) <= 1e-14 * ref


@settings(max_examples=60, deadline=None)
@given(grids(), st.sampled_from([None, np.nan, np.inf, -np.inf, -np.nan]),
       st.sampled_from(["u", "v"]), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_max_cfl_rate_kernel_matches_reference_and_propagates_nan(gr, bad, comp, wi, wj):
    """The integer-ordered max of the kernel equals numpy's max; a non-finite value anywhere
    in the interior of u (faces 1..nx+1 x 1..ny, boundary faces included) or v (1..nx x
    1..ny+1) makes the rate non-finite, a NaN a NaN (the step's blow-up check relies on it;
    a zero field gives exactly 0)."""
    grid, rng = gr
    G = grid.geometry()
    u, v = rng.standard_normal(grid.shape_u), rng.standard_normal(grid.shape_v)
    assert ops.max_cfl_rate(0 * u, 0 * v, G["dxc"], G["dyc"]) == 0.0
    if bad is None:
        ref = ops.max_cfl_rate_numpy(u, v, G["dxc"], G["dyc"])
        assert ops.max_cfl_rate(u, v, G["dxc"], G["dyc"]) == pytest.approx(ref, rel=1e-14)
        return
    nx, ny = grid.shape
    q, (mi, mj) = (u, (nx + 1, ny)) if comp == "u" else (v, (nx, ny + 1))
    i, j = 1 + round(wi * (mi - 1)), 1 + round(wj * (mj - 1))
    q[i, j] = bad
    rate = ops.max_cfl_rate(u, v, G["dxc"], G["dyc"])
    assert not np.isfinite(rate)
    assert np.isnan(rate) == bool(np.isnan(bad))


@pytest.mark.parametrize("bx", AXIS_BCS)
@pytest.mark.parametrize("by", AXIS_BCS)
def test_fill_kernels_match_the_numpy_references_bitwise(bx, by):
    """The numba fills against ``fill_*_numpy``: every entry, corners and ghosts included."""
    rng = np.random.default_rng(hash((bx, by, "kernel")) % 2**32)
    grid = Grid(random_axis(rng, 7, bx, 0.5), random_axis(rng, 6, by, 0.5))
    walls = {s: float(rng.uniform(-2, 2)) for s, k in
             (("left", bx[0]), ("right", bx[1]), ("bottom", by[0]), ("top", by[1])) if k == "wall"}
    B = Boundaries(grid, wall_velocity=walls)
    for fast, ref, shape in ((B.fill_u, B.fill_u_numpy, grid.shape_u),
                             (B.fill_v, B.fill_v_numpy, grid.shape_v),
                             (B.fill_p, B.fill_p_numpy, grid.shape_p)):
        q = rng.standard_normal(shape)
        a, b = fast(q.copy()), ref(q.copy())
        assert np.array_equal(a, b), (fast.__name__, np.argwhere(a != b)[:5])
