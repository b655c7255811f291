"""core/banded.py: the banded Cholesky kernel against LAPACK's dpbtrf (its reference).

Problem: ``A = U^T U`` for a symmetric positive definite band matrix in the transposed
LAPACK layout. Reference: ``scipy.linalg.lapack.dpbtrf``. Checks: the factor equals
LAPACK's to rounding, ``U^T U`` reproduces ``A``, the factor solves with ``dpbtrs``, and a
matrix that is not positive definite stops at the same leading minor as LAPACK's.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg.lapack import dpbtrs

from core import banded


def _dense(abT: np.ndarray) -> np.ndarray:
    n, kdp1 = abT.shape
    kd = kdp1 - 1
    A = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - kd), j + 1):
            A[i, j] = A[j, i] = abT[j, kd + i - j]
    return A


def _spd_band(rng, n: int, kd: int, spread: float) -> np.ndarray:
    """A random SPD band matrix (abT layout): a random band plus a diagonal that makes it
    dominant, the diagonal's scale varying over ``10**spread`` (as the box systems' do)."""
    abT = rng.standard_normal((n, kd + 1))
    for j in range(min(kd, n)):
        abT[j, :kd - j] = 0.0  # outside the matrix
    scale = 10.0 ** rng.uniform(0.0, spread, n)
    abT[:, kd] = 2.0 * (kd + 1) + scale
    return abT


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 90), st.integers(0, 45), st.floats(0.0, 9.0), st.integers(0, 2**31))
def test_factor_matches_lapack(n, kd, spread, seed):
    kd = min(kd, n - 1)
    rng = np.random.default_rng(seed)
    abT = _spd_band(rng, n, kd, spread)
    ref, info_ref = banded.factor_reference(abT)
    U = abT.copy()
    info = banded.factor(U)
    assert info == info_ref == 0
    # each entry of U to the rounding of its column's update (kd + 1 terms)
    tol = 8 * (kd + 1) * np.finfo(float).eps
    assert np.all(np.abs(U - ref) <= tol * np.sqrt(np.abs(abT[:, kd]))[:, None] + 1e-300)
    # U^T U = A, and the factor solves with LAPACK's dpbtrs as it is
    Ud = np.triu(_dense(U))
    A = _dense(abT)
    assert np.abs(Ud.T @ Ud - A).max() <= tol * np.abs(A).max()
    b = rng.standard_normal(n)
    x, info_s = dpbtrs(np.asarray(U.T, order="F"), b, lower=0)
    assert info_s == 0
    assert np.abs(A @ x - b).max() <= tol * (np.abs(A).max() * np.abs(x).max() + 1.0)


@pytest.mark.parametrize("bad_at", [0, 5, 29])
def test_not_positive_definite_stops_where_lapack_does(bad_at):
    rng = np.random.default_rng(bad_at)
    abT = _spd_band(rng, 30, 6, 1.0)
    abT[bad_at, 6] = -1.0  # a negative pivot at bad_at (the earlier ones are untouched)
    _, info_ref = banded.factor_reference(abT)
    U = abT.copy()
    assert banded.factor(U) == info_ref == bad_at + 1
    abT[bad_at, 6] = np.nan
    assert banded.factor(abT.copy()) == bad_at + 1  # a NaN is not positive either


def test_layout_errors_are_refused():
    with pytest.raises(ValueError, match="C-contiguous float64"):
        banded.factor(np.zeros((5, 3), order="F")[:, :2])
    with pytest.raises(ValueError, match="C-contiguous float64"):
        banded.factor(np.zeros((5, 3), dtype=np.float32))
