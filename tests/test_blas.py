"""core/blas.py: ``C += A @ B`` by BLAS's dgemm (beta = 1) into strided views.

Problem: add a matrix product to a strided view in place. Reference: numpy's
``C + A @ B``. Checks: every operand layout (row-major, transposed, a padded array's
interior) to rounding, the solver's layout bitwise (the kernel adds its finished product,
as ``u += du`` does), unsupported layouts through numpy, and shape errors refused.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.blas import gemm_add


def _layout(rng, shape, kind):
    """An array of ``shape`` stored row-major, transposed (column-major), or as the interior
    of a padded array (strided rows)."""
    if kind == "row":
        return rng.standard_normal(shape)
    if kind == "col":
        return np.asfortranarray(rng.standard_normal(shape))
    big = rng.standard_normal((shape[0] + 3, shape[1] + 2))
    return big[1:1 + shape[0], 2:2 + shape[1]]


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.integers(1, 40),
       st.sampled_from(["row", "col", "pad"]), st.sampled_from(["row", "col", "pad"]),
       st.sampled_from(["row", "pad"]), st.integers(0, 2**31))
def test_gemm_add_matches_numpy(m, k, n, la, lb, lc, seed):
    rng = np.random.default_rng(seed)
    A, B, C = _layout(rng, (m, k), la), _layout(rng, (k, n), lb), _layout(rng, (m, n), lc)
    ref = C + A @ B
    out = gemm_add(A, B, C)
    assert out is C
    tol = 4 * k * np.finfo(float).eps * (np.abs(A) @ np.abs(B) + np.abs(C))
    assert np.all(np.abs(C - ref) <= tol)


def test_the_solvers_layout_is_bitwise():
    """The viscous solve's backward product on the seed grid's shapes: ``u[interior] += Q
    xh^T``, into the padded velocity (93 modes, 1500 lines)."""
    rng = np.random.default_rng(3)
    u = rng.standard_normal((96, 1502))
    C = u[2:95, 1:1501]
    Q, xh = rng.standard_normal((93, 93)), rng.standard_normal((1500, 93))
    ref = C + Q @ xh.T
    gemm_add(Q, xh.T, C)
    assert np.array_equal(C, ref)


def test_ghosts_untouched_and_fallbacks():
    rng = np.random.default_rng(4)
    u = rng.standard_normal((12, 9))
    before = u.copy()
    C = u[1:11, 1:8]
    A, B = rng.standard_normal((10, 5)), rng.standard_normal((5, 7))
    gemm_add(A, B, C)
    assert np.array_equal(u[0], before[0]) and np.array_equal(u[:, 0], before[:, 0])
    assert np.array_equal(u[11], before[11]) and np.array_equal(u[:, 8], before[:, 8])
    # a layout BLAS cannot take (every other column) goes through numpy
    D = rng.standard_normal((10, 14))[:, ::2]
    ref = D + A @ B
    gemm_add(A, B, D)
    assert np.allclose(D, ref, rtol=1e-14, atol=1e-14)
    with pytest.raises(ValueError, match="shapes"):
        gemm_add(A, B, rng.standard_normal((10, 6)))
