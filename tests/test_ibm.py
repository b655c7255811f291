"""Volume-fraction IBM (core/ibm.py): exact geometry, the implicit forcing against its
explicit limit and a dense solve, the forcing of fully solid nodes, and a coarse
Jeffrey-Onishi force with an a-priori tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from core.boundaries import Boundaries
from core.grid import Axis, Grid
from core.ibm import (
    DiscIBM,
    _BoxSolver,
    quadrant_area,
    rectangle_fraction,
    tensor_fraction,
    tensor_fraction_numpy,
)


def _quadrant_quad(x: float, y: float) -> float:
    """Area of the unit disc with X <= x, Y <= y by adaptive quadrature over X."""
    hi = min(x, 1.0)
    if hi <= -1.0:
        return 0.0

    def strip(X):
        w = math.sqrt(max(1.0 - X * X, 0.0))
        return max(0.0, min(y, w) + w)

    # breakpoints at the kinks X = +-sqrt(1 - y^2); one within 1e-8 of an end of [-1, 1]
    # (|y| < 1e-4) is dropped: quad mishandles a breakpoint a few ulps from its endpoint
    # (it returned pi/4 + 2.4e-6 at y = 6e-8), and the kink then only bounds a sliver of
    # width y^2/2 < 5e-9 where the integrand is below 1e-4
    pts = [p for p in (math.sqrt(max(1 - y * y, 0.0)), -math.sqrt(max(1 - y * y, 0.0)))
           if -1.0 + 1e-8 < p < min(hi, 1.0 - 1e-8)]
    val, _ = quad(strip, -1.0, hi, points=pts or None, epsabs=1e-14, epsrel=1e-13,
                  limit=200)
    return val


# --------------------------------------------------------------------------- geometry

def test_quadrant_area_known_values():
    assert quadrant_area(1.0, 1.0) == pytest.approx(math.pi, abs=1e-15)
    assert quadrant_area(5.0, 7.0) == pytest.approx(math.pi, abs=1e-15)
    assert quadrant_area(0.0, 0.0) == pytest.approx(math.pi / 4, abs=1e-15)
    assert quadrant_area(0.0, 3.0) == pytest.approx(math.pi / 2, abs=1e-15)
    assert quadrant_area(3.0, 0.0) == pytest.approx(math.pi / 2, abs=1e-15)
    assert quadrant_area(-1.0, 0.5) == 0.0
    assert quadrant_area(0.5, -1.0) == 0.0
    # circular segment below y = c: acos(-c)... area = (theta - sin theta)/2, cos(theta/2) = -c
    for c in (-0.7, -0.2, 0.3, 0.9):
        theta = 2.0 * math.acos(-c)
        assert quadrant_area(2.0, c) == pytest.approx(0.5 * (theta - math.sin(theta)),
                                                      abs=1e-14)


@given(st.floats(-1.3, 1.3), st.floats(-1.3, 1.3))
@settings(max_examples=60, deadline=None)
def test_quadrant_area_equals_quadrature(x, y):
    assert quadrant_area(x, y) == pytest.approx(_quadrant_quad(x, y), abs=2e-12)


def test_rectangle_fraction_monte_carlo():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.0, 1.0, size=(400_000, 2))
    inside = np.hypot(pts[:, 0] - 0.1, pts[:, 1] + 0.2) <= 0.8
    for x0, x1, y0, y1 in ((-1, 1, -1, 1), (-0.5, 0.3, -0.9, 0.1), (0.2, 0.9, -0.4, 0.6)):
        sel = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
        n = sel.sum()
        est = inside[sel].mean()
        sigma = math.sqrt(est * (1 - est) / n)
        frac = float(rectangle_fraction(x0, x1, y0, y1, 0.1, -0.2, 0.8))
        assert abs(frac - est) < 5 * sigma + 1e-12


@given(xc=st.floats(-2, 2), yc=st.floats(-2, 2), R=st.floats(0.05, 1.5),
       seed=st.integers(0, 2**31 - 1), nx=st.integers(1, 30), ny=st.integers(1, 30))
@settings(max_examples=80, deadline=None)
def test_fractions_add_up_to_disc_area(xc, yc, R, seed, nx, ny):
    """Any tensor partition of a box holding the disc: sum(fraction * area) = pi R^2."""
    rng = np.random.default_rng(seed)
    xs = np.sort(np.concatenate([[xc - R - rng.uniform(0, 1)], rng.uniform(xc - R, xc + R, nx),
                                 [xc + R + rng.uniform(0, 1)]]))
    ys = np.sort(np.concatenate([[yc - R - rng.uniform(0, 1)], rng.uniform(yc - R, yc + R, ny),
                                 [yc + R + rng.uniform(0, 1)]]))
    x0, x1 = xs[:-1, None], xs[1:, None]
    y0, y1 = ys[None, :-1], ys[None, 1:]
    frac = rectangle_fraction(x0, x1, y0, y1, xc, yc, R)
    area = (x1 - x0) * (y1 - y0)
    assert np.all((frac >= 0) & (frac <= 1))
    assert float(np.sum(frac * area)) == pytest.approx(math.pi * R * R, rel=1e-12, abs=1e-14)


def _random_axis(rng, lo, hi, n, bc_lo="wall", bc_hi="wall"):
    w = rng.uniform(0.3, 1.0, n) * np.exp(rng.normal(0, 0.4, n))
    faces = lo + (hi - lo) * np.concatenate([[0.0], np.cumsum(w)]) / w.sum()
    return Axis(faces, bc_lo, bc_hi)


@pytest.mark.parametrize("seed", range(5))
def test_solid_area_on_random_stretched_grid(seed):
    rng = np.random.default_rng(seed)
    g = Grid(_random_axis(rng, -3, 3, int(rng.integers(20, 60))),
             _random_axis(rng, -3, 3, int(rng.integers(20, 60))))
    B = Boundaries(g)
    R = float(rng.uniform(0.3, 1.2))
    xc, yc = rng.uniform(-0.5, 0.5, 2)
    ibm = DiscIBM(g, B, R, 1.0)
    assert ibm.solid_volume(float(xc), float(yc)) == pytest.approx(math.pi * R * R, rel=1e-12)
    # half domain cut by a symmetry line through the centre: half the area
    gh = Grid(_random_axis(rng, 0, 3, int(rng.integers(20, 60)), "symmetry", "wall"), g.y)
    ibm_h = DiscIBM(gh, Boundaries(gh), R, 1.0, mirror=True)
    assert ibm_h.solid_volume(0.0, float(yc)) == pytest.approx(0.5 * math.pi * R * R,
                                                               rel=1e-12)


# --------------------------------------------------------------------------- forcing

def _random_case(seed, mirror=False):
    rng = np.random.default_rng(seed)
    if mirror:
        gx = _random_axis(rng, 0, 3, 40, "symmetry", "wall")
    else:
        gx = _random_axis(rng, -3, 3, 50)
    g = Grid(gx, _random_axis(rng, -3, 3, 55))
    B = Boundaries(g)
    u = rng.normal(size=g.shape_u)
    v = rng.normal(size=g.shape_v)
    B.fill_u(u)
    B.fill_v(v)
    xc = 0.0 if mirror else float(rng.uniform(-0.3, 0.3))
    return g, B, u, v, xc, float(rng.uniform(-0.3, 0.3)), rng


@pytest.mark.parametrize("seed", range(3))
def test_implicit_forcing_tends_to_explicit_blend(seed):
    g, B, u, v, xc, yc, rng = _random_case(seed)
    U, V, om, dt = 0.3, -0.7, 0.4, 1e-3
    ue, ve = u.copy(), v.copy()
    Fe = DiscIBM(g, B, 0.8, 1.0, implicit=False).force(ue, ve, xc, yc, U, V, om, dt)
    for c, tol in ((1e-9, 1e-5), (1e-12, 1e-8)):
        ui, vi = u.copy(), v.copy()
        Fi = DiscIBM(g, B, 0.8, 1.0, implicit=True).force(ui, vi, xc, yc, U, V, om, dt, c=c)
        scale = np.max(np.abs(Fe))
        assert np.max(np.abs(Fi - Fe)) <= tol * scale
        assert np.max(np.abs(ui - ue)) <= tol * np.max(np.abs(u))
        assert np.max(np.abs(vi - ve)) <= tol * np.max(np.abs(v))


def _dense_K(bs: _BoxSolver) -> np.ndarray:
    def tri(t):
        lower, diag, upper = t
        n = diag.size
        T = np.diag(diag)
        T[np.arange(1, n), np.arange(n - 1)] = lower[1:]
        T[np.arange(n - 1), np.arange(1, n)] = upper[:-1]
        return T

    Tx, Ty = tri(bs.tx), tri(bs.ty)
    nbx, nby = bs.shape
    return np.kron(Tx, np.eye(nby)) + np.kron(np.eye(nbx), Ty)


@pytest.mark.parametrize("shape", [(7, 5), (5, 9), (12, 12), (60, 52), (50, 61), (1, 6),
                                   (6, 1)])
def test_box_solver_equals_dense_solve(shape):
    """M e = Phi diag(H) r, M = (1 - Phi) H + Phi diag(H), H = I - c K: the banded Cholesky
    of the symmetrized system (solid unknowns eliminated) against the dense solve of M as
    written and against the sparse-LU reference, both orderings, degenerate boxes."""
    rng = np.random.default_rng(sum(shape))
    g = Grid(_random_axis(rng, 0, 1, shape[0] + 6), _random_axis(rng, 0, 1, shape[1] + 6))
    B = Boundaries(g)
    ibm = DiscIBM(g, B, 0.2, 1.0)
    for comp in ("u", "v"):
        i0, j0 = 2, 3
        ib, jb = slice(i0, i0 + shape[0]), slice(j0, j0 + shape[1])
        bs = ibm._box_solver(comp, ib, jb)
        phi = rng.uniform(0, 1, shape)
        phi[rng.uniform(size=shape) < 0.2] = 0.0
        phi[rng.uniform(size=shape) < 0.2] = 1.0
        phi.flat[0] = 1.0 - 1e-9  # nearly solid: a huge but finite diagonal
        r = rng.normal(size=shape)
        for c in (1e-4, 0.37):
            e, dtf = bs.solve(phi, c, r)
            K = _dense_K(bs)
            H = np.eye(K.shape[0]) - c * K
            p = phi.ravel()
            M = (1 - p)[:, None] * H + np.diag(p * np.diag(H))
            e_ref = np.linalg.solve(M, p * np.diag(H) * r.ravel())
            assert np.allclose(e.ravel(), e_ref, rtol=1e-10, atol=1e-12 * np.abs(e_ref).max())
            assert np.allclose(dtf.ravel(), H @ e_ref, rtol=1e-9,
                               atol=1e-11 * np.abs(H @ e_ref).max())
            e_sp, dtf_sp = bs.reference_solve(phi, c, r)
            assert np.max(np.abs(e - e_sp)) <= 1e-11 * np.abs(e_sp).max()
            assert np.max(np.abs(dtf - dtf_sp)) <= 1e-10 * np.abs(dtf_sp).max()
        # fully solid unknowns take the correction exactly: e = r
        full = phi >= 1.0
        assert np.array_equal(e[full], r[full])


def test_box_solver_weights_are_the_control_volumes():
    """The operators' weights W (of K = W^-1 S) equal the unknowns' control-volume widths,
    so the symmetrizing volume V and the force's dV are the same."""
    rng = np.random.default_rng(5)
    g = Grid(_random_axis(rng, 0, 1, 17), _random_axis(rng, 0, 2, 23))
    ibm = DiscIBM(g, Boundaries(g), 0.2, 1.0)
    for comp, (bx, by) in (("u", (ibm._u_x, ibm._u_y)), ("v", (ibm._v_x, ibm._v_y))):
        _, _, (wx, wy) = ibm._operators()[comp]
        assert np.allclose(wx, bx[1] - bx[0], rtol=1e-14)
        assert np.allclose(wy, by[1] - by[0], rtol=1e-14)


def test_tensor_fraction_kernel_matches_references():
    """The numpy tensor form is bitwise ``rectangle_fraction`` (same arithmetic per cell);
    the numba kernel equals it to the round-off of a difference of quadrant areas (a few
    ulps of pi, divided by the cell's area in units of R^2), on cells from 1e-4 R to R."""
    rng = np.random.default_rng(9)
    for n, spread in ((40, 1.5), (60, 0.05)):
        xe = np.sort(rng.uniform(-spread, spread, n))
        ye = np.sort(rng.uniform(-1.5, 1.5, n - 7))
        for xc, yc, R in ((0.1, -0.2, 0.9), (0.0, 0.0, 1.3), (1.4, 1.4, 0.2), (0.0, 1.0, 1.0)):
            ref = tensor_fraction_numpy(xe, ye, xc, yc, R)
            b = rectangle_fraction(xe[:-1, None], xe[1:, None], ye[None, :-1], ye[None, 1:],
                                   xc, yc, R)
            assert np.array_equal(ref, b)
            a = tensor_fraction(xe, ye, xc, yc, R)
            cell = np.outer(np.diff(xe), np.diff(ye)) / R**2
            assert np.all(np.abs(a - ref) <= 16 * np.finfo(float).eps * np.pi / cell)
            assert np.all((a >= 0) & (a <= 1))


@pytest.mark.parametrize("implicit,c", [(False, 0.0), (True, 1e-3), (True, 0.5)])
def test_fully_solid_nodes_get_body_velocity(implicit, c):
    g, B, u, v, xc, yc, _ = _random_case(11)
    U, V, om = 0.25, -1.1, 0.7
    ibm = DiscIBM(g, B, 0.9, 1.0, implicit=implicit)
    ibm.force(u, v, xc, yc, U, V, om, 1e-2, c=c)
    fr = ibm.fractions(xc, yc)
    ub, vb, _, _ = ibm._views(fr, u, v)
    yu = ibm._u_pos[1][None, fr.ju]
    xv = ibm._v_pos[0][fr.iv, None]
    full_u, full_v = fr.phi_u == 1.0, fr.phi_v == 1.0
    assert full_u.sum() > 20 and full_v.sum() > 20
    tu = np.broadcast_to(U - om * (yu - yc), ub.shape)
    tv = np.broadcast_to(V + om * (xv - xc), vb.shape)
    assert np.max(np.abs(ub[full_u] - tu[full_u])) <= 1e-13
    assert np.max(np.abs(vb[full_v] - tv[full_v])) <= 1e-13


# --------------------------------------------------------------------------- steady force

def test_coarse_jeffrey_onishi_within_a_priori_bound():
    """d/a = 2 on a coarse grid (20 cells per diameter). The volume-fraction forcing puts
    the no-slip condition inside the cut cells, so the discrete disc acts like one of
    radius a' in [a - h, a] (h the body cell size): its force lies between the exact force
    at d/a' and the one at d/a (Jeffrey & Onishi's F/(mu V) depends on d/a only, and
    decreases with it). Box 40 a: its effect at d/a = 2 is 5e-4 (stokes-cylinder-wall)."""
    from theory.lubrication import jeffrey_onishi
    from verification.ibm_setups import steady_wall_force

    cpd = 20
    h = 2.0 / cpd
    r = steady_wall_force(2.0, cpd, 10, 40.0, ratio=1.2, dt=100.0)
    assert r.gmres_info == 0
    lo, hi = jeffrey_onishi(2.0 / (1.0 - h)), jeffrey_onishi(2.0)
    assert lo < r.coefficient < hi
    # and it is first order: the shift a - a' is a fraction of a cell (measured ~0.3 h)
    assert r.coefficient > jeffrey_onishi(2.0 / (1.0 - 0.5 * h))
