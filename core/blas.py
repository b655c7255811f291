"""``C += A @ B`` by BLAS's ``dgemm`` with ``beta = 1``, for strided views.

numpy's ``matmul`` computes ``A @ B`` into ``C`` (``beta = 0``): adding a product to an
existing array takes a temporary and one more pass over it. The predictor's update ``u +=
du`` (``du`` the viscous solve's back-transform) is such a pass, twice a step, over the
padded velocity's interior, a strided view. ``dgemm`` takes the leading dimensions and
``beta``, so the product is added where it lands. It is scipy's own BLAS (the one numpy and
scipy call, with the same threads), reached through ``scipy.linalg.cython_blas``.

``gemm_add(A, B, C)`` handles any 2D float64 operands whose last or first stride is one
element (row-major views, their transposes); anything else (or a degenerate shape) goes
through numpy, ``C += A @ B``. ``tests/test_blas.py`` compares it with numpy's
``C + A @ B``: bitwise on the solver's shapes (the kernel adds its finished product to
``C``, as numpy's ``u += du`` does), to rounding in general.
"""

from __future__ import annotations

import ctypes
from functools import cache

import numpy as np

_ITEM = 8  # float64


@cache
def _dgemm():
    from scipy.linalg import cython_blas

    capsule = cython_blas.__pyx_capi__["dgemm"]
    get_name = ctypes.pythonapi.PyCapsule_GetName
    get_name.restype = ctypes.c_char_p
    get_name.argtypes = [ctypes.py_object]
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype = ctypes.c_void_p
    get_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
    address = get_pointer(capsule, get_name(capsule))
    p_int, p_dbl, p_chr = (ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double),
                           ctypes.c_char_p)
    proto = ctypes.CFUNCTYPE(None, p_chr, p_chr, p_int, p_int, p_int, p_dbl, ctypes.c_void_p,
                             p_int, ctypes.c_void_p, p_int, p_dbl, ctypes.c_void_p, p_int)
    return proto(address)


def _as_column_major_operand(X: np.ndarray):
    """``(trans, ld)`` that make BLAS read the column-major ``X^T`` from ``X``'s memory, or
    None. A row-major ``X`` (unit last stride) *is* ``X^T`` in column-major order; a
    column-major one (unit first stride, e.g. a transposed row-major array) is ``X``."""
    r, c = X.shape
    s0, s1 = X.strides
    if s1 == _ITEM and s0 % _ITEM == 0 and s0 // _ITEM >= max(c, 1):
        return b"N", s0 // _ITEM
    if s0 == _ITEM and s1 % _ITEM == 0 and s1 // _ITEM >= max(r, 1):
        return b"T", s1 // _ITEM
    return None


def gemm_add(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``C += A @ B`` in place (``C`` may be a strided view); returns ``C``."""
    (M, K), (K2, N) = A.shape, B.shape
    if K2 != K or C.shape != (M, N):
        raise ValueError(f"gemm_add: shapes {A.shape} @ {B.shape} into {C.shape}")
    ok = all(X.dtype == np.float64 and X.ndim == 2 for X in (A, B, C)) and min(M, N, K) > 0
    opA = _as_column_major_operand(A) if ok else None
    opB = _as_column_major_operand(B) if ok else None
    sc0, sc1 = C.strides
    c_ok = ok and sc1 == _ITEM and sc0 % _ITEM == 0 and sc0 // _ITEM >= N
    if opA is None or opB is None or not c_ok or not C.flags.writeable:
        C += A @ B
        return C
    # row-major C (M x N) is column-major C^T (N x M): C^T += B^T A^T
    (ta, lda), (tb, ldb) = opB, opA
    i = ctypes.c_int
    one = ctypes.c_double(1.0)
    _dgemm()(ta, tb, ctypes.byref(i(N)), ctypes.byref(i(M)), ctypes.byref(i(K)),
             ctypes.byref(one), B.ctypes.data, ctypes.byref(i(lda)), A.ctypes.data,
             ctypes.byref(i(ldb)), ctypes.byref(one), C.ctypes.data,
             ctypes.byref(i(sc0 // _ITEM)))
    return C
