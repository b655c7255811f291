"""Batched symmetric tridiagonal factorization and solve (Thomas algorithm, no pivoting).

Each of ``m`` independent systems (one per eigenmode of the diagonalized direction) has its
own diagonal ``d[k, :]`` and shares the off-diagonal ``e[:]`` (``e[j]`` couples unknowns
``j`` and ``j+1``). The systems are symmetric and diagonally dominant (Helmholtz) or weakly
dominant (Poisson), for which Thomas without pivoting is backward stable.

Factorization is stored as ``inv[k, j] = 1 / d'_kj`` and ``cp[k, j] = e_j / d'_kj``. A row
``k`` whose ``inv[k, 0]`` is 0 has its first unknown pinned to zero (used for the Neumann
null mode). Numba kernels and their plain-numpy references share that contract.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


def factor_numpy(d: np.ndarray, e: np.ndarray, pin_first: np.ndarray | None = None):
    """Reference factorization, vectorized over the batch (rows of ``d``)."""
    m, n = d.shape
    inv = np.empty((m, n))
    cp = np.zeros((m, n))
    dp = d[:, 0].copy()
    if pin_first is not None:
        dp = np.where(pin_first, 1.0, dp)
    inv[:, 0] = 1.0 / dp
    if n > 1:
        cp[:, 0] = e[0] * inv[:, 0]
    if pin_first is not None:
        inv[:, 0] = np.where(pin_first, 0.0, inv[:, 0])
        cp[:, 0] = np.where(pin_first, 0.0, cp[:, 0])
    for j in range(1, n):
        dp = d[:, j] - e[j - 1] * cp[:, j - 1]
        inv[:, j] = 1.0 / dp
        if j < n - 1:
            cp[:, j] = e[j] * inv[:, j]
    return inv, cp


def solve_numpy(inv: np.ndarray, cp: np.ndarray, e: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Reference solve of the factored systems for right-hand sides ``r`` (same shape)."""
    m, n = r.shape
    y = np.empty_like(r)
    y[:, 0] = r[:, 0] * inv[:, 0]
    for j in range(1, n):
        y[:, j] = (r[:, j] - e[j - 1] * y[:, j - 1]) * inv[:, j]
    for j in range(n - 2, -1, -1):
        y[:, j] -= cp[:, j] * y[:, j + 1]
    return y


@njit(cache=True, parallel=True)
def _factor_numba(d, e, pin_first, inv, cp):
    m, n = d.shape
    for k in prange(m):
        dp = 1.0 if pin_first[k] else d[k, 0]
        inv[k, 0] = 1.0 / dp
        cp[k, 0] = e[0] * inv[k, 0] if n > 1 else 0.0
        if pin_first[k]:
            inv[k, 0] = 0.0
            cp[k, 0] = 0.0
        for j in range(1, n):
            dp = d[k, j] - e[j - 1] * cp[k, j - 1]
            inv[k, j] = 1.0 / dp
            cp[k, j] = e[j] * inv[k, j] if j < n - 1 else 0.0


@njit(cache=True, parallel=True)
def _solve_numba(inv, cp, e, r, out):
    m, n = r.shape
    for k in prange(m):
        prev = r[k, 0] * inv[k, 0]
        out[k, 0] = prev
        for j in range(1, n):
            prev = (r[k, j] - e[j - 1] * prev) * inv[k, j]
            out[k, j] = prev
        for j in range(n - 2, -1, -1):
            out[k, j] -= cp[k, j] * out[k, j + 1]


def factor(d: np.ndarray, e: np.ndarray, pin_first: np.ndarray | None = None):
    d = np.ascontiguousarray(d, dtype=float)
    e = np.ascontiguousarray(e, dtype=float)
    m, n = d.shape
    if e.size < max(n - 1, 1):
        e = np.concatenate([e, np.zeros(max(n - 1, 1) - e.size)])
    pin = np.zeros(m, dtype=np.bool_) if pin_first is None else np.asarray(pin_first, np.bool_)
    inv = np.empty((m, n))
    cp = np.empty((m, n))
    _factor_numba(d, e, pin, inv, cp)
    return inv, cp


def solve(inv: np.ndarray, cp: np.ndarray, e: np.ndarray, r: np.ndarray,
          out: np.ndarray | None = None) -> np.ndarray:
    r = np.ascontiguousarray(r)
    if out is None:
        out = np.empty_like(r)
    _solve_numba(inv, cp, e, r, out)
    return out
