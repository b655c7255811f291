"""Fused step kernels of ``core.fused`` against their numpy references (compositions of the
``core.operators`` references), on random stretched grids and every boundary-condition
mix; and a fluid step through them against the same step made of the separate references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import geom, grids, solenoidal

from core import fused
from core import operators as ops
from core.boundaries import Boundaries
from core.fluid import FluidSolver, FluidState
from core.grid import Axis, Grid

TOL = 1e-12  # relative to the largest term of the sum (round-off of a few operations)


@settings(max_examples=40, deadline=None)
@given(grids(), st.booleans(), st.booleans(), st.floats(1e-4, 10.0), st.floats(1e-4, 1.0))
def test_predictor_rhs_matches_reference(gr, advect, first, nu, dt):
    grid, rng = gr
    dxc, dxf, dyc, dyf = geom(grid)
    u = rng.standard_normal(grid.shape_u)
    v = rng.standard_normal(grid.shape_v)
    p = rng.standard_normal(grid.shape_p)
    pu, pv = rng.standard_normal(grid.shape_u), rng.standard_normal(grid.shape_v)
    ca, cb = (1.0, 0.0) if first else (1.0 + 0.5 * 0.7, 0.5 * 0.7)
    rhs = fused.PredictorRHS(grid.geometry())
    for comp, q, prev, kernel, ref, lap, grad, adv in (
            ("u", u, pu, rhs.u, fused.predictor_rhs_u_numpy, ops.laplacian_u_numpy,
             lambda: ops.gradient_x_numpy(p, dxf), ops.advection_u_numpy),
            ("v", v, pv, rhs.v, fused.predictor_rhs_v_numpy, ops.laplacian_v_numpy,
             lambda: ops.gradient_y_numpy(p, dyf), ops.advection_v_numpy)):
        adv_out, out = np.zeros_like(q), np.zeros_like(q)
        kernel(u, v, p, None if first else prev, nu, ca, cb, dt, advect, adv_out, out)
        r_ref, n_ref = ref(u, v, p, prev, nu, ca, cb, dt, advect, dxc, dxf, dyc, dyf)
        terms = nu * np.abs(lap(q, dxc, dxf, dyc, dyf)).max() + np.abs(grad()).max()
        if advect:
            terms += ca * np.abs(adv(u, v, dxc, dxf, dyc, dyf)).max() + cb * np.abs(prev).max()
            np.testing.assert_allclose(adv_out, n_ref, rtol=0,
                                       atol=TOL * np.abs(n_ref).max(), err_msg=comp)
        else:
            assert not adv_out.any()  # no advection: nothing stored
        np.testing.assert_allclose(out, r_ref, rtol=0, atol=TOL * dt * terms, err_msg=comp)


@settings(max_examples=40, deadline=None)
@given(grids(), st.floats(1e-4, 1.0), st.floats(0.0, 1.0))
def test_project_matches_reference(gr, dt, thnu):
    grid, rng = gr
    dxc, dxf, dyc, dyf = geom(grid)
    B = Boundaries(grid)
    su, sv, sp = B.u_slices(), B.v_slices(), B.p_slices()
    u, v = solenoidal(grid, rng)
    p = rng.standard_normal(grid.shape_p)
    phi = B.fill_p(rng.standard_normal(grid.shape_p))
    div = rng.standard_normal(grid.shape_p)
    a = [x.copy() for x in (u, v, p)]
    b = [x.copy() for x in (u, v, p)]
    fused.project(*a, phi, div, dt, thnu, dxf, dyf, su, sv, sp)
    fused.project_numpy(*b, phi, div, dt, thnu, dxf, dyf, su, sv, sp)
    gscale = dt * (np.abs(ops.gradient_x_numpy(phi, dxf)).max()
                   + np.abs(ops.gradient_y_numpy(phi, dyf)).max())
    scales = (gscale, gscale, 2.0 + thnu * 5.0)
    for k, (x, y, scale) in enumerate(zip(a, b, scales, strict=True)):
        np.testing.assert_allclose(x, y, rtol=0, atol=TOL * (np.abs(y).max() + scale),
                                   err_msg=f"array {k}")
    # only the unknowns move
    for x, y, s in ((a[0], u, su), (a[1], v, sv), (a[2], p, sp)):
        mask = np.ones(x.shape, bool)
        mask[s] = False
        assert np.array_equal(x[mask], y[mask])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("field", ["u", "v", "p", "prev"])
def test_predictor_kernels_propagate_non_finite_values(bad, field):
    """The predictor kernels may fuse and reassociate (fastmath "contract", "reassoc") but
    not assume finite values: a NaN or inf in any input reaches the right-hand side next to
    it (the blow-up check downstream relies on it)."""
    grid = Grid(Axis(np.linspace(0.0, 1.0, 9)), Axis(np.linspace(0.0, 2.0, 13)))
    rng = np.random.default_rng(7)
    rhs = fused.PredictorRHS(grid.geometry())
    for comp in ("u", "v"):
        u, v = rng.standard_normal(grid.shape_u), rng.standard_normal(grid.shape_v)
        p = rng.standard_normal(grid.shape_p)
        prev = rng.standard_normal(grid.shape_u if comp == "u" else grid.shape_v)
        {"u": u, "v": v, "p": p, "prev": prev}[field][3, 4] = bad
        q = u if comp == "u" else v
        adv, out = np.zeros_like(q), np.zeros_like(q)
        getattr(rhs, comp)(u, v, p, prev, 0.1, 1.5, 0.5, 1e-3, True, adv, out)
        assert not np.isfinite(out).all(), (comp, field)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("which", [0, 1, 2])
def test_all_finite_matches_reference(bad, which):
    rng = np.random.default_rng(3)
    arrs = [rng.standard_normal((9, 7)), rng.standard_normal((8, 8)),
            rng.standard_normal((8, 7)) * 1e300]  # large but finite values are finite
    assert fused.all_finite(*arrs) and fused.all_finite_numpy(*arrs)
    for pos in ((0, 0), (3, 4), (-1, -1)):
        arrs_bad = [a.copy() for a in arrs]
        arrs_bad[which][pos] = bad
        assert not fused.all_finite(*arrs_bad)
        assert not fused.all_finite_numpy(*arrs_bad)


def _reference_step(fl: FluidSolver, s: FluidState, dt: float) -> FluidState:
    """One step of ``FluidSolver.step`` written with the separate numpy references."""
    g = fl.geom
    a = (g["dxc"], g["dxf"], g["dyc"], g["dyf"])
    su, sv, sp = fl.su, fl.sv, fl.sp
    fl._set_dt(dt)
    fl.fill(s)
    ru = fl.nu * ops.laplacian_u_numpy(s.u, *a) - ops.gradient_x_numpy(s.p, g["dxf"])
    rv = fl.nu * ops.laplacian_v_numpy(s.v, *a) - ops.gradient_y_numpy(s.p, g["dyf"])
    nu_, nv_ = ops.advection_u_numpy(s.u, s.v, *a), ops.advection_v_numpy(s.u, s.v, *a)
    if s.adv_u is None:
        ru -= nu_
        rv -= nv_
    else:
        w = dt / s.dt_prev
        ru -= (1.0 + 0.5 * w) * nu_ - 0.5 * w * s.adv_u
        rv -= (1.0 + 0.5 * w) * nv_ - 0.5 * w * s.adv_v
    s.adv_u, s.adv_v = nu_, nv_
    s.u[su] += fl.helm_u.solve(dt * ru[su])
    s.v[sv] += fl.helm_v.solve(dt * rv[sv])
    fl.B.fill_u(s.u)
    fl.B.fill_v(s.v)
    div = ops.divergence_numpy(s.u, s.v, g["dxc"], g["dyc"])
    phi = np.zeros(fl.grid.shape_p)
    phi[sp] = fl.poisson.solve(div[sp] / dt)
    fl.B.fill_p(phi)
    s.u[su] -= dt * ops.gradient_x_numpy(phi, g["dxf"])[su]
    s.v[sv] -= dt * ops.gradient_y_numpy(phi, g["dyf"])[sv]
    s.p[sp] += phi[sp] - fl.theta * fl.nu * div[sp]
    fl.fill(s)
    s.t += dt
    s.step += 1
    s.dt_prev = dt
    return s


@settings(max_examples=15, deadline=None)
@given(grids(max_n=16))
def test_fluid_steps_match_the_reference_composition(gr):
    grid, rng = gr
    u, v = solenoidal(grid, rng)
    s = FluidState(u, v, np.zeros(grid.shape_p))
    fl = FluidSolver(grid, 0.05)
    r = s.copy()
    # steps the advection is stable at (CFL 0.3, at most 0.01): at the fixed dt = 0.01 a
    # grid of tiny cells made the field grow 8x in three steps, and the fused and reference
    # compositions' round-off grew with it past the 1e-11 tolerance (found by hypothesis,
    # and failing on v0.4.2's code as well: the two orders of summation are both right)
    dt0 = min(0.01, 0.3 / fl.max_cfl(s, 1.0))
    for dt in (dt0, 1.3 * dt0, 1.3 * dt0):
        fl.step(s, dt)
        _reference_step(fl, r, dt)
    scale = max(np.abs(r.u).max(), np.abs(r.v).max())
    assert np.max(np.abs(s.u - r.u)) <= 1e-11 * scale
    assert np.max(np.abs(s.v - r.v)) <= 1e-11 * scale
    assert np.max(np.abs(s.p - r.p)) <= 1e-11 * (np.abs(r.p).max() + scale)
    assert np.max(np.abs(s.adv_u - r.adv_u)) <= 1e-11 * np.abs(r.adv_u).max()


@settings(max_examples=30, deadline=None)
@given(grids(), st.floats(1e-3, 1e4))
def test_divergence_scaled_matches_reference(gr, scale):
    grid, rng = gr
    dxc, dxf, dyc, dyf = geom(grid)
    u, v = rng.standard_normal(grid.shape_u), rng.standard_normal(grid.shape_v)
    out = np.zeros(grid.shape_p)
    fused.divergence_scaled(u, v, dxc, dyc, scale, out)
    ref = fused.divergence_scaled_numpy(u, v, dxc, dyc, scale)
    terms = scale * 2.0 * (np.abs(u).max() / dxc.min() + np.abs(v).max() / dyc.min())
    np.testing.assert_allclose(out, ref, rtol=0, atol=TOL * terms)
    assert not out[0].any() and not out[-1].any()  # the ghost ring is not written
