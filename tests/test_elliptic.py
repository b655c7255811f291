"""Elliptic solvers: fast diagonalization is a backward-stable direct solver on any stretched
tensor grid and BC mix; the singular (Neumann/periodic) Poisson problem is handled by
projection and a zero-mean gauge; FD agrees with splu and pyamg within the a-posteriori
forward-error bound; the batched Thomas kernels match their numpy references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import AXIS_BCS, random_axis

from core import tridiagonal
from core.boundaries import Boundaries
from core.elliptic import (
    DIRICHLET,
    NEUMANN,
    FastDiagonalization,
    PyamgSolver,
    SpluSolver,
    backward_error,
    centre_operator,
    face_operator,
)
from core.grid import Axis, Grid, seed_grid, uniform_axis

EPS = np.finfo(float).eps


def operators(grid: Grid, var: str):
    B = Boundaries(grid)
    return {"p": B.p_operators, "u": B.u_operators, "v": B.v_operators}[var]()


@st.composite
def systems(draw, max_n=24):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    bx = draw(st.sampled_from(AXIS_BCS))
    by = draw(st.sampled_from(AXIS_BCS))
    nx, ny = draw(st.integers(2, max_n)), draw(st.integers(2, max_n))
    sigma = draw(st.floats(0.0, 1.2))
    grid = Grid(random_axis(rng, nx, bx, sigma), random_axis(rng, ny, by, sigma))
    var = draw(st.sampled_from("puv"))
    if draw(st.booleans()):
        a, c = 0.0, draw(st.sampled_from([-1.0, 1.0])) * 10 ** draw(st.floats(-3, 3))
    else:
        a, c = 1.0, 10 ** draw(st.floats(-6, 2))
    return grid, var, a, c, rng


def manufactured(fd, rng):
    """``x_true`` random (zero area-weighted mean if singular) and ``b = A x_true``."""
    A = fd.matrix()
    x = fd.gauge(rng.standard_normal((fd.op_x.m, fd.op_y.m)))
    return A, x, (A @ x.ravel()).reshape(x.shape)


def dense_inverse(fd) -> np.ndarray:
    """The solver's inverse ``G`` from a dense bordered system (independent of FD): for a
    singular operator, ``G b`` is the zero-mean solution of ``A x = P b`` (``P`` the
    area-weighted projection on the range ``{w . b = 0}``)."""
    A = fd.matrix().toarray()
    n = A.shape[0]
    if not fd.singular:
        return np.linalg.inv(A)
    w = fd.area.ravel()
    K = np.zeros((n + 1, n + 1))
    K[:n, :n], K[:n, n], K[n, :n] = A, 1.0, w
    rhs = np.vstack([np.eye(n), np.zeros((1, n))])
    return np.linalg.solve(K, rhs)[:n]


def forward_bound(A, G, x_ref, xs, b):
    """LAPACK-style bound on ``||x_a - x_b|| / ||x_ref||``: ``|G| (|r_a| + |r_b| + rho)``,
    ``rho`` the rounding of the computed residuals."""
    absA = abs(A)
    k = int(np.diff(A.indptr).max()) + 1
    gamma = k * EPS / (1 - k * EPS)
    bf = b.ravel()
    v = np.zeros_like(bf)
    for x in xs:
        v += np.abs(A @ x.ravel() - bf) + gamma * (absA @ np.abs(x.ravel()) + np.abs(bf))
    return float(np.max(np.abs(G) @ v) / np.max(np.abs(x_ref)))


# --- backward error ---------------------------------------------------------------------------


@settings(max_examples=120, deadline=None)
@given(systems())
def test_fd_backward_error_random_stretched_grids(sys_):
    grid, var, a, c, rng = sys_
    fd = FastDiagonalization(*operators(grid, var), a, c)
    A, x_true, b = manufactured(fd, rng)
    x = fd.solve(b)
    assert backward_error(A, x, b) <= 1e-10
    # normwise backward stability: in practice round-off level, not just <= 1e-10
    assert backward_error(A, x, b) <= 1e3 * EPS


@settings(max_examples=40, deadline=None)
@given(systems())
def test_solve_add_is_target_plus_solve(sys_):
    """``solve_add(b, t)`` adds the solve to ``t`` (a padded array's interior) inside the
    last product: equal to ``t + solve(b)`` to the rounding of one addition (bitwise while
    BLAS takes the modes in one inner block), the ghosts untouched. An addition's rounding
    is relative to its terms, not to its result: where ``t`` and the solve nearly cancel,
    the two orders differ by an ulp of the terms (hypothesis found 1.4e-17 on a result of
    0.028 whose terms were of order 1)."""
    grid, var, a, c, rng = sys_
    fd = FastDiagonalization(*operators(grid, var), a, c)
    b = rng.standard_normal((fd.op_x.m, fd.op_y.m))
    padded = rng.standard_normal((fd.op_x.m + 3, fd.op_y.m + 2))
    before = padded.copy()
    target = padded[2:2 + fd.op_x.m, 1:1 + fd.op_y.m]
    x = fd.solve(b)
    ref = target + x
    scale = np.abs(target) + np.abs(x)
    fd.solve_add(b, target)
    assert np.all(np.abs(target - ref) <= 2 * EPS * scale)
    inner = np.zeros(padded.shape, dtype=bool)
    inner[2:2 + fd.op_x.m, 1:1 + fd.op_y.m] = True
    assert np.array_equal(padded[~inner], before[~inner])


@pytest.mark.parametrize("var,a,c", [("p", 0.0, -1.0), ("u", 1.0, 1e-3), ("v", 0.0, -1.0)])
def test_fd_backward_error_seed_grid(var, a, c):
    grid = seed_grid()
    fd = FastDiagonalization(*operators(grid, var), a, c)
    A, x_true, b = manufactured(fd, np.random.default_rng(7))
    x = fd.solve(b)
    assert backward_error(A, x, b) <= 1e-10
    if var == "p":
        assert fd.singular
        w = fd.area
        assert abs(np.sum(w * x)) <= 1e-12 * np.sum(w) * np.max(np.abs(x))


# --- null space -------------------------------------------------------------------------------


@pytest.mark.parametrize("bx,by", [(("symmetry", "wall"), ("wall", "wall")),
                                   (("periodic", "periodic"), ("wall", "symmetry")),
                                   (("periodic", "periodic"), ("periodic", "periodic"))])
def test_singular_poisson_projection_and_gauge(bx, by):
    rng = np.random.default_rng(3)
    grid = Grid(random_axis(rng, 13, bx, 0.5), random_axis(rng, 17, by, 0.5))
    fd = FastDiagonalization(*operators(grid, "p"), 0.0, -1.0)
    assert fd.singular
    A, x_true, b = manufactured(fd, rng)
    w = fd.area
    # a compatible right-hand side (w . b = 0) is solved exactly, zero-mean gauge
    assert abs(np.sum(w * b)) <= 1e-12 * np.sum(np.abs(w * b))
    x = fd.solve(b)
    assert backward_error(A, x, b) <= 1e3 * EPS
    assert abs(np.sum(w * x)) <= 1e-13 * np.sum(w) * np.max(np.abs(x))
    np.testing.assert_allclose(x, x_true, atol=1e-11 * np.max(np.abs(x_true)))
    # the gauge: x_true + const has the same right-hand side, and gives the same answer
    assert np.allclose(fd.solve((A @ (x_true + 5.0).ravel()).reshape(b.shape)), x, atol=1e-11)
    # an incompatible right-hand side is projected on the range: b + const -> same x
    x2 = fd.solve(b + 3.0)
    np.testing.assert_allclose(x2, x, atol=1e-11 * np.max(np.abs(x)))
    # and the residual of the projected problem is at round-off
    assert backward_error(A, x2, fd.project(b + 3.0)) <= 1e3 * EPS


def test_nonsingular_when_any_dirichlet_or_helmholtz():
    grid = Grid(uniform_axis(0, 1, 6, "symmetry", "wall"), uniform_axis(0, 1, 5))
    B = Boundaries(grid)
    assert FastDiagonalization(*B.p_operators(), 0.0, -1.0).singular
    assert not FastDiagonalization(*B.p_operators(), 1.0, 0.1).singular
    assert not FastDiagonalization(*B.u_operators(), 0.0, -1.0).singular  # Dirichlet faces
    assert not FastDiagonalization(*B.v_operators(), 0.0, -1.0).singular


# --- agreement with the baselines ---------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(systems(max_n=14))
def test_fd_agrees_with_splu_and_pyamg_within_forward_bound(sys_):
    grid, var, a, c, rng = sys_
    ops = operators(grid, var)
    fd = FastDiagonalization(*ops, a, c)
    A, x_true, b = manufactured(fd, rng)
    G = dense_inverse(fd)
    x_fd = fd.solve(b)
    x_sl = SpluSolver(*ops, a, c).solve(b)
    err = np.max(np.abs(x_fd - x_sl)) / np.max(np.abs(x_sl))
    assert err <= forward_bound(A, G, x_sl, [x_fd, x_sl], b)
    # FD agrees with x_true within the same kind of bound
    assert np.max(np.abs(x_fd - x_true)) / np.max(np.abs(x_true)) <= forward_bound(
        A, G, x_true, [x_fd], b)
    if fd.singular:
        # pyamg's CG stagnates or drifts on the singular (pure Neumann / periodic) pressure
        # problems, as on the seed grid (benchmarks/test_bench_elliptic.py): measured
        # residuals up to 3 |b| here, which the a-posteriori bound would still "cover".
        # It is a baseline for the nonsingular ones only.
        return
    am = PyamgSolver(*ops, a, c, tol=1e-12)
    x_am = am.solve(b)
    # CG must have solved something: an aborted one (e.g. run on a negative definite
    # system) returns zero, which the a-posteriori bound below still covers. On these
    # random, strongly anisotropic grids AMG may stop short of 1e-12 in 500 iterations,
    # which the bound accounts for.
    r_am = np.max(np.abs(A @ x_am.ravel() - b.ravel())) / np.max(np.abs(b))
    assert r_am <= 1e-2
    err_am = np.max(np.abs(x_fd - x_am)) / np.max(np.abs(x_true))
    assert err_am <= forward_bound(A, G, x_true, [x_fd, x_am], b)


def test_fd_matches_splu_on_seed_grid_within_forward_bound():
    """Seed grid, singular Poisson: FD and splu agree within the LAPACK-style bound
    ``|| |G| (|r_fd| + |r_splu| + rho) || / ||x||``, and FD is within its own bound of
    ``x_true``; ``|| |G| v ||`` by Higham's estimator (the poisson-exact case's
    ``inverse_norm_inf``). Measured: FD vs splu ~1e-10 (splu, which pins one unknown, is the
    less accurate of the two), FD vs x_true ~1e-11."""
    from verification.cases.poisson_exact import inverse_norm_inf

    grid = seed_grid()
    ops = operators(grid, "p")
    fd = FastDiagonalization(*ops, 0.0, -1.0)
    A, x_true, b = manufactured(fd, np.random.default_rng(11))
    x_fd, x_sl = fd.solve(b), SpluSolver(*ops, 0.0, -1.0).solve(b)
    absA, bf = abs(A), b.ravel()
    gamma = 6 * EPS / (1 - 6 * EPS)

    def v(x):
        return np.abs(A @ x.ravel() - bf) + gamma * (absA @ np.abs(x.ravel()) + np.abs(bf))

    err = np.max(np.abs(x_fd - x_sl)) / np.max(np.abs(x_sl))
    assert err <= inverse_norm_inf(fd, v(x_fd) + v(x_sl)) / np.max(np.abs(x_sl))
    err_true = np.max(np.abs(x_fd - x_true)) / np.max(np.abs(x_true))
    assert err_true <= inverse_norm_inf(fd, v(x_fd)) / np.max(np.abs(x_true))


def test_set_coefficients_equals_fresh_solver():
    rng = np.random.default_rng(5)
    grid = Grid(random_axis(rng, 9, ("symmetry", "wall"), 0.4),
                random_axis(rng, 12, ("wall", "wall"), 0.4))
    ops = operators(grid, "u")
    fd = FastDiagonalization(*ops, 1.0, 0.0)
    b = rng.standard_normal((ops[0].m, ops[1].m))
    for a, c in [(1.0, 0.3), (1.0, 1e-5), (0.0, -1.0)]:
        fd.set_coefficients(a, c)
        np.testing.assert_allclose(fd.solve(b), FastDiagonalization(*ops, a, c).solve(b),
                                   rtol=1e-12, atol=1e-13 * np.abs(fd.solve(b)).max())


def test_mode_selection():
    per = uniform_axis(0, 1, 8, "periodic", "periodic")
    wall = uniform_axis(0, 1, 5)
    assert FastDiagonalization(*operators(Grid(per, wall), "p"), 0.0, -1.0).mode == "x"
    assert FastDiagonalization(*operators(Grid(wall, per), "p"), 0.0, -1.0).mode == "y"
    assert FastDiagonalization(*operators(Grid(per, per), "p"), 0.0, -1.0).mode == "both"
    big = uniform_axis(0, 1, 20)
    assert FastDiagonalization(*operators(Grid(wall, big), "p"), 0.0, -1.0).mode == "x"
    assert FastDiagonalization(*operators(Grid(big, wall), "p"), 0.0, -1.0).mode == "y"


# --- 1D operators ---------------------------------------------------------------------------


def test_centre_operator_is_second_order_on_a_stretched_axis():
    """``W^-1 S`` applied to a smooth function with Neumann data matches its second
    derivative at second order (max norm over interior centres)."""
    errs = []
    for n in (32, 64, 128):
        s = np.linspace(0, 1, n + 1)
        ax = Axis(s + 0.3 * np.sin(2 * np.pi * s) / (2 * np.pi))
        op = centre_operator(ax, NEUMANN, NEUMANN)
        c = ax.centres
        f = np.cos(np.pi * c)  # f' = 0 at both ends
        errs.append(np.max(np.abs(op.sparse_L() @ f + np.pi**2 * f)))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 1.8)
    assert op.singular and not centre_operator(ax, DIRICHLET, NEUMANN).singular


def test_face_operator_periodic_is_singular_and_symmetric():
    rng = np.random.default_rng(0)
    ax = random_axis(rng, 9, ("periodic", "periodic"), 0.5)
    op = face_operator(ax)
    S = op.dense_S()
    assert op.singular and op.periodic
    np.testing.assert_allclose(S, S.T)
    np.testing.assert_allclose(S @ np.ones(op.m), 0.0, atol=1e-12 * np.abs(S).max())


# --- batched Thomas ---------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 12), st.integers(1, 40), st.integers(0, 2**32 - 1), st.booleans(),
       st.floats(1e-12, 10.0))
def test_separable_factor_is_the_factor_of_its_diagonals(m, n, seed, pin, c):
    """``factor_separable`` (the diagonals formed on the fly, into the old factor's memory)
    is bitwise ``factor`` of ``w s^T - c diag``, the fast-diagonalization solve's modes."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.1, 2.0, n)
    s = rng.uniform(0.5, 3.0, m)
    diag = -rng.uniform(0.1, 4.0, n)
    e = -c * rng.uniform(0.1, 2.0, max(n - 1, 1))
    pin_first = (rng.random(m) < 0.3) if pin else None
    ref = tridiagonal.factor(w[:, None] * s[None, :] - c * diag[:, None], e, pin_first)
    old = np.full((n, m), np.nan)
    got = tridiagonal.factor_separable(w, s, diag, c, e, pin_first, out=old)
    assert got is old and np.array_equal(got, ref)
    assert np.array_equal(tridiagonal.factor_separable(w, s, diag, c, e, pin_first), ref)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 12), st.integers(1, 40), st.integers(0, 2**32 - 1), st.booleans(),
       st.booleans())
def test_tridiagonal_numba_matches_numpy(m, n, seed, pin, scaled):
    rng = np.random.default_rng(seed)
    # symmetric M-matrix systems (columns), weakly diagonally dominant (the Poisson case) or
    # strictly
    e = -rng.uniform(0.1, 2.0, max(n - 1, 1))
    ee = np.concatenate([[0.0], np.abs(e[: n - 1]), [0.0]])
    shift = rng.uniform(0.0, 1.0, (1, m)) * (rng.random((1, m)) < 0.7)
    d = (ee[:-1] + ee[1:])[:, None] + shift
    pin_first = (rng.random(m) < 0.3) if pin else None
    free = np.ones(m, bool) if pin_first is None else ~pin_first
    d[0, free] += 0.1  # systems that are not pinned are made nonsingular
    inv_n = tridiagonal.factor(d, e, pin_first)
    inv_r = tridiagonal.factor_numpy(d, e[: max(n - 1, 1)], pin_first)
    np.testing.assert_allclose(inv_n, inv_r, rtol=1e-14, atol=0)
    r = rng.standard_normal((n, m))
    w = rng.uniform(0.5, 2.0, n) if scaled else None
    x_n = tridiagonal.solve(inv_n, e, r, w=w)
    x_r = tridiagonal.solve_numpy(inv_r, e[: max(n - 1, 1)], r, w=w)
    np.testing.assert_allclose(x_n, x_r, rtol=1e-13, atol=1e-13 * np.abs(x_r).max())
    # in place (the fast-diagonalization solve overwrites its coefficients)
    r2 = r.copy()
    tridiagonal.solve(inv_n, e, r2, out=r2, w=w)
    np.testing.assert_array_equal(r2, x_n)
    # and it solves the systems: pinned ones have x_0 = 0 and satisfy rows 1..n-1
    rs = r if w is None else w[:, None] * r
    for k in range(m):
        T = np.diag(d[:, k]) + np.diag(e[: n - 1], 1) + np.diag(e[: n - 1], -1)
        res = T @ x_n[:, k] - rs[:, k]
        if pin_first is not None and pin_first[k]:
            assert x_n[0, k] == 0.0
            res = res[1:]
        scale = np.abs(T).sum(1).max() * np.abs(x_n[:, k]).max() + np.abs(rs[:, k]).max()
        assert np.max(np.abs(res), initial=0.0) <= 1e2 * EPS * scale


def test_inverse_norm_estimate_is_reproducible_and_leaves_the_global_generator_alone():
    """The poisson-exact case publishes Higham's estimate of ``||G||_inf``: the same number
    at every call (its start vectors come from a fixed seed), and the caller's numpy global
    random state is what it was. On a small grid the estimate is checked against the exact
    norm (the dense inverse): Higham's estimator never overestimates."""
    from verification.cases.poisson_exact import inverse_norm_inf

    grid = Grid(uniform_axis(0, 1, 12), uniform_axis(0, 2, 9, "symmetry", "wall"))
    fd = FastDiagonalization(*operators(grid, "p"), 0.0, -1.0)
    np.random.seed(5)  # noqa: NPY002 (the legacy global state is the subject)
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a, b = inverse_norm_inf(fd), inverse_norm_inf(fd)
    assert a == b
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    n = 12 * 9
    G = np.array([fd.solve(e.reshape(12, 9)).ravel() for e in np.eye(n)]).T
    exact = float(np.max(np.abs(G).sum(axis=1)))
    assert a <= exact * (1 + 1e-12) and a >= 0.3 * exact
