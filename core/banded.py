"""Banded Cholesky factorization ``A = U^T U`` of a symmetric positive definite band matrix.

The immersed boundary's box systems (``core/ibm.py``) are band matrices of half-bandwidth
``kd`` 40-60 on the seed grid, refactorized every step because the body moves. LAPACK's
``dpbtrf`` (the reference, through scipy) reaches about 4 GFLOP/s there: for a band this
narrow its blocked path works on 32 x 32 blocks and its unblocked path makes two BLAS calls
per column, and either way the calls' overhead dominates. This kernel is the unblocked
right-looking algorithm (``dpbtf2``'s), two columns at a time, with the rank-2 update of
the trailing block written as contiguous loops that vectorize, and the update skipped for a
column whose row of ``U`` is zero (as BLAS's ``dsyr`` does: the boxes' solid unknowns are
decoupled). On the seed grid's boxes it takes 0.55-0.75 of ``dpbtrf``'s time (measured in
one process, AMD EPYC: 0.29 against 0.38 ms for the mid-fall box, 2 296 unknowns at
``kd = 41``; 2.1-2.7 against 3.7-3.8 ms for the near-wall box, 7 672 unknowns at ``kd =
56``).

Storage: ``abT`` of shape ``(n, kd + 1)``, C-ordered, the transpose of LAPACK's upper band
array: ``abT[j, kd + i - j] = A[i, j]`` for ``max(0, j - kd) <= i <= j``. Row ``j`` of
``abT`` is column ``j`` of the upper triangle, so ``abT.T`` *is* LAPACK's (Fortran-ordered)
``ab``, and the factor can be handed to ``dpbtrs`` without a copy. The factorization
overwrites ``abT`` with ``U`` in the same layout. The result equals ``dpbtrf``'s up to
rounding (the operations are the same, their order within a column's update is not):
``tests/test_banded.py`` compares the two.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _pivot(a, k, kd, m, w):
    """Column k's pivot: ``U[k, k] = sqrt(A[k, k])`` and row k of U, ``U[k, k + t] = A[k,
    k + t] / U[k, k]`` for t = 1..m, stored in place and copied to ``w[t]`` (contiguous).
    False if the pivot is not positive (or NaN)."""
    kp = kd + 1
    akk = a[k * kp + kd]
    if not akk > 0.0:
        return False
    d = np.sqrt(akk)
    a[k * kp + kd] = d
    r = 1.0 / d  # LAPACK scales by the reciprocal too
    for t in range(1, m + 1):  # U[k, k + t] sits in row k + t of abT, column kd - t
        idx = (k + t) * kp + kd - t
        x = a[idx] * r
        a[idx] = x
        w[t] = x
    return True


@njit(cache=True)
def _factor(a, n, kd, w1, w2):
    # a: abT flattened (row j at a[j * (kd + 1):]). Two columns per pass (k, k + 1): their
    # rank-2 update of the trailing block reads and writes it once instead of twice.
    # Unsigned offsets in the inner loop: numba cannot prove a signed index non-negative
    # and adds the negative-index wraparound to every access, which keeps the loop from
    # vectorizing (2x slower, measured), as do slices of abT made per column.
    kp = kd + 1
    for k in range(0, n, 2):
        m1 = min(kd, n - 1 - k)
        for t in range(1, kd + 2):
            w1[t] = 0.0  # U[k, k + t] beyond the band (t = kd + 1) is zero
        if not _pivot(a, k, kd, m1, w1):
            return k + 1
        if k + 1 == n:
            return 0
        k1 = k + 1
        # row k + 1 needs column k's update before its own pivot: A[k1, k + t] -= U[k, k1]
        # U[k, k + t], t = 1..m1 (A[k1, k + t] in row k + t of abT, column kd - t + 1)
        w11 = w1[1]
        if w11 != 0.0:
            for t in range(1, m1 + 1):
                a[(k + t) * kp + kd - t + 1] -= w11 * w1[t]
        m2 = min(kd, n - 1 - k1)
        if not _pivot(a, k1, kd, m2, w2):
            return k1 + 1
        # A[i, j] -= U[k, i] U[k, j] + U[k1, i] U[k1, j] for k1 < i <= j <= k1 + m2: for
        # column j = k1 + tj, the rows i = k1 + ti (1 <= ti <= tj) are contiguous in its
        # row of abT; U[k, k1 + t] = w1[t + 1], U[k1, k1 + t] = w2[t]
        for tj in range(1, m2 + 1):
            c1 = w1[tj + 1]
            c2 = w2[tj]
            if c1 == 0.0 and c2 == 0.0:  # as BLAS's dsyr: solid rows are decoupled
                continue
            base = np.uint64((k1 + tj) * kp + kd - tj)  # a[base + ti] is A[k1 + ti, k1 + tj]
            for ti in range(np.uint64(1), np.uint64(tj + 1)):
                a[base + ti] -= w1[ti + 1] * c1 + w2[ti] * c2
    return 0


def factor(abT: np.ndarray) -> int:
    """Factorize in place (``abT``: C-contiguous float64, see the module docstring); return
    LAPACK's ``info``: 0, or ``k > 0`` if the leading minor of order ``k`` is not positive
    (the factorization stops there, as ``dpbtrf``'s does)."""
    if abT.ndim != 2 or abT.dtype != np.float64 or not abT.flags.c_contiguous:
        raise ValueError("abT must be a C-contiguous float64 array of shape (n, kd + 1)")
    n, kdp1 = abT.shape
    return int(_factor(abT.reshape(-1), n, kdp1 - 1, np.zeros(kdp1 + 1), np.zeros(kdp1 + 1)))


def factor_reference(abT: np.ndarray) -> tuple[np.ndarray, int]:
    """The reference: LAPACK's ``dpbtrf`` on the same matrix; returns ``(U in abT's layout,
    info)`` and leaves ``abT`` unchanged."""
    from scipy.linalg.lapack import dpbtrf

    ab = np.array(abT.T, order="F")
    chol, info = dpbtrf(ab, lower=0)
    return np.ascontiguousarray(chol.T), int(info)
