"""Banded Cholesky factorization ``A = U^T U`` of a symmetric positive definite band matrix.

The immersed boundary's box systems (``core/ibm.py``) are band matrices of half-bandwidth
``kd`` 40-60 on the seed grid, refactorized every step because the body moves. LAPACK's
``dpbtrf`` (the reference, through scipy) reaches about 4 GFLOP/s there: for a band this
narrow its blocked path works on 32 x 32 blocks and its unblocked path makes two BLAS calls
per column, and either way the calls' overhead dominates. This kernel is the unblocked
right-looking algorithm (``dpbtf2``'s) with the rank-1 update of each column written as
contiguous loops that vectorize (2.5-3.5x faster than ``dpbtrf`` at ``kd = 41``, measured).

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
def _factor(a, n, kd, w):
    # a: abT flattened (row j at a[j * (kd + 1):]). Unsigned offsets in the inner loop:
    # numba cannot prove a signed index non-negative and adds the negative-index wraparound
    # to every access, which keeps the loop from vectorizing (2x slower, measured), as do
    # slices of abT made per column.
    kp = kd + 1
    for k in range(n):
        akk = a[k * kp + kd]
        if not akk > 0.0:  # also catches a NaN
            return k + 1
        d = np.sqrt(akk)
        a[k * kp + kd] = d
        r = 1.0 / d  # LAPACK scales by the reciprocal too
        m = min(kd, n - 1 - k)
        # row k of U (U[k, k + t] sits in row k + t of abT, column kd - t), kept contiguous
        for t in range(1, m + 1):
            idx = (k + t) * kp + kd - t
            x = a[idx] * r
            a[idx] = x
            w[t] = x
        # A[k+ti, k+tj] -= U[k, k+ti] U[k, k+tj] for 1 <= ti <= tj <= m: for each column
        # k + tj, the rows k+1 .. k+tj are contiguous in its row of abT
        for tj in range(1, m + 1):
            wj = w[tj]
            if wj == 0.0:  # as BLAS's dsyr: the box's solid rows are decoupled (all zero)
                continue
            base = np.uint64((k + tj) * kp + kd - tj)  # a[base + ti] is A[k + ti, k + tj]
            for ti in range(np.uint64(1), np.uint64(tj + 1)):
                a[base + ti] -= w[ti] * wj
    return 0


def factor(abT: np.ndarray) -> int:
    """Factorize in place (``abT``: C-contiguous float64, see the module docstring); return
    LAPACK's ``info``: 0, or ``k > 0`` if the leading minor of order ``k`` is not positive
    (the factorization stops there, as ``dpbtrf``'s does)."""
    if abT.ndim != 2 or abT.dtype != np.float64 or not abT.flags.c_contiguous:
        raise ValueError("abT must be a C-contiguous float64 array of shape (n, kd + 1)")
    n, kdp1 = abT.shape
    return int(_factor(abT.reshape(-1), n, kdp1 - 1, np.empty(kdp1)))


def factor_reference(abT: np.ndarray) -> tuple[np.ndarray, int]:
    """The reference: LAPACK's ``dpbtrf`` on the same matrix; returns ``(U in abT's layout,
    info)`` and leaves ``abT`` unchanged."""
    from scipy.linalg.lapack import dpbtrf

    ab = np.array(abT.T, order="F")
    chol, info = dpbtrf(ab, lower=0)
    return np.ascontiguousarray(chol.T), int(info)
