"""Batched symmetric tridiagonal factorization and solve (Thomas algorithm, no pivoting).

The ``m`` independent systems (one per eigenmode of the diagonalized direction) run along
axis 0 and are stacked along axis 1: system ``k`` has the diagonal ``d[:, k]`` and shares
the off-diagonal ``e[:]`` (``e[j]`` couples unknowns ``j`` and ``j+1``). The systems are
symmetric and diagonally dominant (Helmholtz) or weakly dominant (Poisson), for which Thomas
without pivoting is backward stable.

Why this layout: each sweep is a recurrence along axis 0, so a system's unknowns cannot be
computed in parallel; with the systems side by side in memory (axis 1 contiguous) the inner
loop runs across independent systems and vectorizes, where one system per row would be a
chain of dependent operations (the sweep was latency-bound, 6x slower, on the seed grid).

Factorization is stored as ``inv[j, k] = 1 / d'_jk`` alone: the back substitution's
``e_j / d'_jk`` is recomputed from it (one product, the same rounding as storing it), which
halves the factors' memory traffic. A system ``k`` whose ``inv[0, k]`` is 0 has its first
unknown pinned to zero (used for the Neumann null mode). ``solve`` can scale the right-hand
side's rows by ``w[j]`` on the fly (the fast-diagonalization solve's control-volume widths).
Numba kernels and their plain-numpy references share that contract.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def factor_numpy(d: np.ndarray, e: np.ndarray, pin_first: np.ndarray | None = None):
    """Reference factorization, vectorized over the batch (columns of ``d``)."""
    n, m = d.shape
    inv = np.empty((n, m))
    dp = d[0].copy()
    if pin_first is not None:
        dp = np.where(pin_first, 1.0, dp)
    inv[0] = 1.0 / dp
    if pin_first is not None:
        inv[0] = np.where(pin_first, 0.0, inv[0])
    for j in range(1, n):
        cp = e[j - 1] * inv[j - 1]
        inv[j] = 1.0 / (d[j] - e[j - 1] * cp)
    return inv


def solve_numpy(inv: np.ndarray, e: np.ndarray, r: np.ndarray,
                w: np.ndarray | None = None) -> np.ndarray:
    """Reference solve of the factored systems for right-hand sides ``w[:, None] * r``."""
    n, m = r.shape
    rs = r if w is None else w[:, None] * r
    y = np.empty_like(r)
    y[0] = rs[0] * inv[0]
    for j in range(1, n):
        y[j] = (rs[j] - e[j - 1] * y[j - 1]) * inv[j]
    for j in range(n - 2, -1, -1):
        y[j] -= (e[j] * inv[j]) * y[j + 1]
    return y


@njit(cache=True)
def _factor_numba(d, e, pin_first, inv):
    n, m = d.shape
    for k in range(m):
        inv[0, k] = 0.0 if pin_first[k] else 1.0 / d[0, k]
    for j in range(1, n):
        ejm = e[j - 1]
        for k in range(m):
            inv[j, k] = 1.0 / (d[j, k] - ejm * (ejm * inv[j - 1, k]))


@njit(cache=True)
def _solve_numba(inv, e, r, w, out):
    n, m = r.shape
    w0 = w[0]
    for k in range(m):
        out[0, k] = r[0, k] * w0 * inv[0, k]
    for j in range(1, n):
        ej, wj = e[j - 1], w[j]
        for k in range(m):
            out[j, k] = (r[j, k] * wj - ej * out[j - 1, k]) * inv[j, k]
    for j in range(n - 2, -1, -1):
        ej = e[j]
        for k in range(m):
            out[j, k] -= (ej * inv[j, k]) * out[j + 1, k]


@njit(cache=True)
def _factor_separable_numba(w, s, diag, c, e, pin_first, inv):
    # _factor_numba of d[j, k] = w[j] s[k] - c diag[j], d formed on the fly (the same
    # operations as numpy's w[:, None] * s[None, :] - c * diag[:, None])
    n, m = inv.shape
    for k in range(m):
        inv[0, k] = 0.0 if pin_first[k] else 1.0 / (w[0] * s[k] - c * diag[0])
    for j in range(1, n):
        ejm = e[j - 1]
        wj, cd = w[j], c * diag[j]
        for k in range(m):
            inv[j, k] = 1.0 / ((wj * s[k] - cd) - ejm * (ejm * inv[j - 1, k]))


def factor_separable(w: np.ndarray, s: np.ndarray, diag: np.ndarray, c: float,
                     e: np.ndarray, pin_first: np.ndarray | None = None,
                     out: np.ndarray | None = None) -> np.ndarray:
    """``factor`` of the diagonals ``d = w[:, None] * s[None, :] - c * diag[:, None]`` (the
    fast-diagonalization solve's modes: ``s = a - c lam``) without forming ``d``, into
    ``out`` if given (shape ``(w.size, s.size)``): a change of the time step refactors the
    viscous solves with no temporary (their page faults cost more than the sweep). Bitwise
    ``factor(d, e, pin_first)``."""
    w, s, diag = (np.ascontiguousarray(x, dtype=float) for x in (w, s, diag))
    n, m = w.size, s.size
    pin = np.zeros(m, dtype=np.bool_) if pin_first is None else np.asarray(pin_first, np.bool_)
    if out is None or out.shape != (n, m) or not out.flags.c_contiguous:
        out = np.empty((n, m))
    _factor_separable_numba(w, s, diag, float(c), _padded(e, n), pin, out)
    return out


def _padded(e: np.ndarray, n: int) -> np.ndarray:
    e = np.ascontiguousarray(e, dtype=float)
    if e.size < max(n - 1, 1):
        e = np.concatenate([e, np.zeros(max(n - 1, 1) - e.size)])
    return e


def factor(d: np.ndarray, e: np.ndarray, pin_first: np.ndarray | None = None):
    d = np.ascontiguousarray(d, dtype=float)
    n, m = d.shape
    pin = np.zeros(m, dtype=np.bool_) if pin_first is None else np.asarray(pin_first, np.bool_)
    inv = np.empty((n, m))
    _factor_numba(d, _padded(e, n), pin, inv)
    return inv


def solve(inv: np.ndarray, e: np.ndarray, r: np.ndarray, out: np.ndarray | None = None,
          w: np.ndarray | None = None) -> np.ndarray:
    """Solve for the right-hand sides ``r`` (rows scaled by ``w`` if given) into ``out``.

    ``r`` may be ``out`` (the sweep reads each entry before it overwrites it)."""
    r = np.ascontiguousarray(r)
    n = r.shape[0]
    if out is None:
        out = np.empty_like(r)
    ww = np.ones(n) if w is None else np.ascontiguousarray(w, dtype=float)
    _solve_numba(inv, _padded(e, n), r, ww, out)
    return out
