"""Speed of the pressure Poisson solve on the seed's grid: fast diagonalization (FD) against
pre-factorized sparse LU (``splu``, factorization outside the timing) and against algebraic
multigrid (``pyamg``, to the same backward error), at three resolutions of the seed's grid
(15, 30 and 60 cells per diameter with 10, 20 and 40 cells across the cut-off; 30/20 is
``seed_grid()``, 94 x 1500 cells).

Problem: the singular Neumann Poisson problem of the projection, ``L x = b``, with a
compatible right-hand side ``b = A x_true`` (``x_true`` random, zero mean). Every benchmark
records the grid (``nx, ny, n_cells``) and the normwise backward error it reached
(``residual``, the ``max_rel_residual`` of ``verification/CASES.md``) in ``extra_info``.

pyamg, two ways:

- ``pyamg-core``: ``core.elliptic.PyamgSolver`` as it is (smoothed aggregation, default
  strength of connection, CG). On the seed grid it does not converge: CG either stagnates
  until its 500 iterations or aborts early ("Indefinite preconditioner detected in CG"),
  backward error 1e-7 to 5e-5 whatever ``tol``, so it cannot be timed "to the same
  residual"; it is run once, and its residual is recorded as it is.
- ``pyamg-sa-theta0.25``: the same symmetrized system with strength
  ``("symmetric", {"theta": 0.25})``, which does converge. Its ``tol`` is the largest of
  1e-12 ... 1e-15 for which its backward error is within 10x of FD's (chosen before the
  timing, both residuals recorded).

Targets (not asserted; timings depend on the machine and its load): FD at least 3x faster
than pre-factorized splu and 10x faster than pyamg on the seed grid.
"""

from __future__ import annotations

import time
from functools import cache

import numba
import numpy as np
import pytest
import scipy.sparse as sp

from core.boundaries import Boundaries
from core.elliptic import (
    EllipticSolver,
    FastDiagonalization,
    PyamgSolver,
    SpluSolver,
    backward_error,
)
from core.grid import seed_grid

SIZES = {15: 10, 30: 20, 60: 40}  # cells per diameter -> cells across eta R
SEED = 30
TOLS = (1e-12, 1e-13, 1e-14, 1e-15)


class TunedAmg(EllipticSolver):
    """Smoothed-aggregation AMG + CG on ``-Omega L`` with a strength threshold (baseline)."""

    name = "pyamg-sa-theta0.25"

    def __init__(self, op_x, op_y, a, c, tol=1e-12, theta=0.25):
        super().__init__(op_x, op_y, a, c)
        import pyamg

        self._area = self.area.ravel()
        self._sign = -1.0 if self.a == 0.0 else 1.0
        A = (self._sign * (sp.diags(self._area) @ self.matrix())).tocsr()
        self._A = 0.5 * (A + A.T)
        self._ml = pyamg.smoothed_aggregation_solver(
            self._A, symmetry="symmetric", strength=("symmetric", {"theta": theta}))
        self.tol = tol
        self.last_iterations = 0

    def solve(self, b):
        rhs = self._sign * self._area * self.project(b).ravel()
        res: list[float] = []
        x = self._ml.solve(rhs, tol=self.tol, accel="cg", maxiter=2000, residuals=res)
        self.last_iterations = len(res)
        return self.gauge(x.reshape(b.shape))


@cache
def problem(cpd: int):
    grid = seed_grid(cells_per_diameter=float(cpd), gap_cells=SIZES[cpd])
    ops = Boundaries(grid).p_operators()
    t0 = time.perf_counter()
    fd = FastDiagonalization(*ops, 0.0, -1.0)
    setup = time.perf_counter() - t0
    A = fd.matrix()
    x_true = fd.gauge(np.random.default_rng(cpd).standard_normal((ops[0].m, ops[1].m)))
    b = (A @ x_true.ravel()).reshape(x_true.shape)
    x_fd = fd.solve(b)
    return {"cpd": cpd, "grid": grid, "ops": ops, "fd": fd, "fd_setup_s": setup, "A": A, "b": b,
            "x_fd": x_fd, "res_fd": backward_error(A, x_fd, b)}


@cache
def splu(cpd: int):
    P = problem(cpd)
    t0 = time.perf_counter()
    s = SpluSolver(*P["ops"], 0.0, -1.0)
    return s, time.perf_counter() - t0


@cache
def tuned_amg(cpd: int):
    """Set up, then pick the largest tol whose backward error is within 10x of FD's."""
    P = problem(cpd)
    t0 = time.perf_counter()
    s = TunedAmg(*P["ops"], 0.0, -1.0)
    setup = time.perf_counter() - t0
    res = float("nan")
    for tol in TOLS:
        s.tol = tol
        res = backward_error(P["A"], s.solve(P["b"]), P["b"])
        if res <= 10.0 * P["res_fd"]:
            break
    return s, setup, res


def grid_info(P) -> dict:
    g = P["grid"]
    return {"nx": g.x.n, "ny": g.y.n, "n_cells": g.n_cells,
            "cells_per_diameter": P["cpd"], "gap_cells": SIZES[P["cpd"]],
            "residual_fd": P["res_fd"]}


def finish(benchmark, P, x, **extra):
    from threadpoolctl import threadpool_info

    benchmark.extra_info.update(grid_info(P))
    benchmark.extra_info["numba_threads"] = numba.get_num_threads()
    benchmark.extra_info["blas_threads"] = ", ".join(
        f"{i['filepath'].rsplit('/', 1)[-1]}: {i['num_threads']}"
        for i in threadpool_info() if i.get("user_api") == "blas")
    benchmark.extra_info["residual"] = backward_error(P["A"], x, P["b"])
    benchmark.extra_info["rel_diff_vs_fd"] = float(
        np.max(np.abs(x - P["x_fd"])) / np.max(np.abs(P["x_fd"])))
    benchmark.extra_info.update(extra)


@pytest.mark.parametrize("cpd", list(SIZES))
def test_bench_poisson_fd(benchmark, cpd):
    P = problem(cpd)
    benchmark.group = f"poisson-seed-grid-cpd{cpd}"
    fd, b = P["fd"], P["b"]
    x = benchmark.pedantic(fd.solve, args=(b,), rounds=30, iterations=1, warmup_rounds=2)
    finish(benchmark, P, x, solver="fast-diagonalization", setup_s=P["fd_setup_s"],
           threading_layer=numba.threading_layer())


def test_bench_poisson_fd_two_threads(benchmark):
    """Same solve with 2 BLAS + 2 numba threads (``core.set_threads(2)``; the core's default
    is one of each). On this 2-core machine, shared with other jobs, OpenBLAS's threads (the
    dense eigenvector products) and numba's OpenMP pool (the Thomas sweeps) compete."""
    import core

    P = problem(SEED)
    benchmark.group = f"poisson-seed-grid-cpd{SEED}"
    fd, b = P["fd"], P["b"]
    n0 = numba.get_num_threads()
    core.set_threads(2)
    try:
        x = benchmark.pedantic(fd.solve, args=(b,), rounds=30, iterations=1, warmup_rounds=2)
        finish(benchmark, P, x, solver="fast-diagonalization (2 threads)")
    finally:
        core.set_threads(n0)


@pytest.mark.parametrize("cpd", list(SIZES))
def test_bench_poisson_splu_prefactorized(benchmark, cpd):
    P = problem(cpd)
    s, fact = splu(cpd)
    benchmark.group = f"poisson-seed-grid-cpd{cpd}"
    x = benchmark.pedantic(s.solve, args=(P["b"],), rounds=20, iterations=1, warmup_rounds=1)
    finish(benchmark, P, x, solver="splu (pre-factorized)", factorization_s=fact)


@pytest.mark.parametrize("cpd", list(SIZES))
def test_bench_poisson_pyamg_tuned(benchmark, cpd):
    P = problem(cpd)
    s, setup, res = tuned_amg(cpd)
    benchmark.group = f"poisson-seed-grid-cpd{cpd}"
    x = benchmark.pedantic(s.solve, args=(P["b"],), rounds=2, iterations=1)
    finish(benchmark, P, x, solver=s.name, setup_s=setup, tol=s.tol,
           iterations=s.last_iterations, residual_at_chosen_tol=res,
           matches_fd_residual=bool(res <= 10.0 * P["res_fd"]))


def test_bench_poisson_pyamg_core(benchmark):
    """core.elliptic.PyamgSolver as it is, seed grid, one round (it stagnates: see above)."""
    P = problem(SEED)
    t0 = time.perf_counter()
    s = PyamgSolver(*P["ops"], 0.0, -1.0, tol=1e-12)
    setup = time.perf_counter() - t0
    benchmark.group = f"poisson-seed-grid-cpd{SEED}"
    x = benchmark.pedantic(s.solve, args=(P["b"],), rounds=1, iterations=1)
    finish(benchmark, P, x, solver="pyamg (core.elliptic.PyamgSolver)", setup_s=setup,
           tol=s.tol, iterations=s.last_iterations)
