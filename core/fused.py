"""Fused kernels of one fluid step: each does in one pass over the grid what a sequence of
``operators.py`` stencils and numpy expressions does in several (every pass over the seed
grid's 141 000 cells costs about as much as a 5-point stencil, and a step made of separate
passes spent more time in them than in its three elliptic solves).

- ``predictor_rhs_u`` / ``predictor_rhs_v``: the predictor's right-hand side
  ``dt [nu L q - G p - (ca N(q) - cb N_prev)]`` (Adams-Bashforth 2 with coefficients
  ``ca, cb``), storing the new advection ``N(q)`` for the next step's AB2 (over ``N_prev``
  itself if the caller passes the same array: each entry is read before it is written);
- ``divergence_scaled``: ``D u* / dt``, the Poisson right-hand side, in one pass;
- ``project``: the projection's correction ``u -= dt G phi`` on the unknowns and the
  rotational pressure update ``p += phi - theta nu D u*``;
- ``all_finite``: whether u, v and p are all finite (the step's blow-up check).

Each has a ``*_numpy`` reference built from the ``operators.py`` references, which the
tests compare it to. Ghost values must have been filled, as for ``operators.py``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from core import operators as ops

# ----------------------------------------------------------------------------- numpy refs


def predictor_rhs_u_numpy(u, v, p, adv_prev, nu, ca, cb, dt, advect, dxc, dxf, dyc, dyf):
    """(rhs, N(u)) on the padded u array (rows 1..nx+1, columns 1..ny)."""
    r = nu * ops.laplacian_u_numpy(u, dxc, dxf, dyc, dyf) - ops.gradient_x_numpy(p, dxf)
    n = np.zeros_like(u)
    if advect:
        n = ops.advection_u_numpy(u, v, dxc, dxf, dyc, dyf)
        r -= ca * n - cb * adv_prev
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    out = np.zeros_like(u)
    out[1:nx + 2, 1:ny + 1] = dt * r[1:nx + 2, 1:ny + 1]
    return out, n


def predictor_rhs_v_numpy(u, v, p, adv_prev, nu, ca, cb, dt, advect, dxc, dxf, dyc, dyf):
    r = nu * ops.laplacian_v_numpy(v, dxc, dxf, dyc, dyf) - ops.gradient_y_numpy(p, dyf)
    n = np.zeros_like(v)
    if advect:
        n = ops.advection_v_numpy(u, v, dxc, dxf, dyc, dyf)
        r -= ca * n - cb * adv_prev
    nx, ny = v.shape[0] - 2, v.shape[1] - 3
    out = np.zeros_like(v)
    out[1:nx + 1, 1:ny + 2] = dt * r[1:nx + 1, 1:ny + 2]
    return out, n


def divergence_scaled_numpy(u, v, dxc, dyc, scale):
    return scale * ops.divergence_numpy(u, v, dxc, dyc)


def project_numpy(u, v, p, phi, div, dt, thnu, dxf, dyf, su, sv, sp):
    """In place, like ``project``."""
    u[su] -= dt * ops.gradient_x_numpy(phi, dxf)[su]
    v[sv] -= dt * ops.gradient_y_numpy(phi, dyf)[sv]
    p[sp] += phi[sp] - thnu * div[sp]


def all_finite_numpy(u, v, p) -> bool:
    return bool(np.isfinite(u).all() and np.isfinite(v).all() and np.isfinite(p).all())


# ----------------------------------------------------------------------------- numba


# The predictor kernels are compute-bound (about 30 operations a point against 6 array
# passes): LLVM may fuse multiply-adds and reassociate their sums (21 % faster, measured on
# the seed grid; the results move by rounding, 2e-16 of the largest term). No "nnan" or
# "ninf": a NaN or inf must still propagate to the blow-up check.
PREDICTOR_FASTMATH = {"contract", "reassoc"}


@njit(cache=True, fastmath=PREDICTOR_FASTMATH)
def _predictor_rhs_u(u, v, p, adv, nu, ca, cb, dt, advect, dxc, dxf, dyc, dyf,
                     rdxc, rdxf, rdyc, rdyf, out):
    # reciprocal spacings, and the advection branch outside the loops: the inner loop
    # vectorizes (a division or a branch in it costs 2-3x, measured). AB2's history ``adv``
    # is one array read and written in place: passed as two arguments that alias, LLVM's
    # run-time overlap check fails and the loop runs scalar (2x slower, measured)
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    if not advect:
        for i in range(1, nx + 2):
            for j in range(1, ny + 1):
                c = u[i, j]
                fx = (u[i + 1, j] - c) * rdxc[i] - (c - u[i - 1, j]) * rdxc[i - 1]
                fy = (u[i, j + 1] - c) * rdyf[j + 1] - (c - u[i, j - 1]) * rdyf[j]
                out[i, j] = dt * (nu * (fx * rdxf[i] + fy * rdyc[j])
                                  - (p[i, j] - p[i - 1, j]) * rdxf[i])
        return
    for i in range(1, nx + 2):
        hl = 0.5 * dxc[i - 1]
        hr = 0.5 * dxc[i]
        rxf = rdxf[i]
        for j in range(1, ny + 1):
            c = u[i, j]
            fx = (u[i + 1, j] - c) * rdxc[i] - (c - u[i - 1, j]) * rdxc[i - 1]
            fy = (u[i, j + 1] - c) * rdyf[j + 1] - (c - u[i, j - 1]) * rdyf[j]
            r = nu * (fx * rxf + fy * rdyc[j]) - (p[i, j] - p[i - 1, j]) * rxf
            ue = 0.5 * (c + u[i + 1, j])
            uw = 0.5 * (u[i - 1, j] + c)
            fn = v[i - 1, j + 1] * hl + v[i, j + 1] * hr
            fs = v[i - 1, j] * hl + v[i, j] * hr
            a = (ue * ue - uw * uw) * rxf + (fn * 0.5 * (c + u[i, j + 1])
                                             - fs * 0.5 * (u[i, j - 1] + c)) * (rxf * rdyc[j])
            prev = adv[i, j]  # N^(n-1), then N^n in its place
            adv[i, j] = a
            out[i, j] = dt * (r - (ca * a - cb * prev))


@njit(cache=True, fastmath=PREDICTOR_FASTMATH)
def _predictor_rhs_v(u, v, p, adv, nu, ca, cb, dt, advect, dxc, dxf, dyc, dyf,
                     rdxc, rdxf, rdyc, rdyf, out):
    nx, ny = v.shape[0] - 2, v.shape[1] - 3
    if not advect:
        for i in range(1, nx + 1):
            for j in range(1, ny + 2):
                c = v[i, j]
                fx = (v[i + 1, j] - c) * rdxf[i + 1] - (c - v[i - 1, j]) * rdxf[i]
                fy = (v[i, j + 1] - c) * rdyc[j] - (c - v[i, j - 1]) * rdyc[j - 1]
                out[i, j] = dt * (nu * (fx * rdxc[i] + fy * rdyf[j])
                                  - (p[i, j] - p[i, j - 1]) * rdyf[j])
        return
    for i in range(1, nx + 1):
        rxc = rdxc[i]
        for j in range(1, ny + 2):
            c = v[i, j]
            fx = (v[i + 1, j] - c) * rdxf[i + 1] - (c - v[i - 1, j]) * rdxf[i]
            fy = (v[i, j + 1] - c) * rdyc[j] - (c - v[i, j - 1]) * rdyc[j - 1]
            r = nu * (fx * rxc + fy * rdyf[j]) - (p[i, j] - p[i, j - 1]) * rdyf[j]
            vn = 0.5 * (c + v[i, j + 1])
            vs = 0.5 * (v[i, j - 1] + c)
            hb = 0.5 * dyc[j - 1]
            ht = 0.5 * dyc[j]
            fe = u[i + 1, j - 1] * hb + u[i + 1, j] * ht
            fw = u[i, j - 1] * hb + u[i, j] * ht
            a = (vn * vn - vs * vs) * rdyf[j] + (fe * 0.5 * (c + v[i + 1, j])
                                                 - fw * 0.5 * (v[i - 1, j] + c)) * (
                rxc * rdyf[j])
            prev = adv[i, j]  # N^(n-1), then N^n in its place
            adv[i, j] = a
            out[i, j] = dt * (r - (ca * a - cb * prev))


@njit(cache=True)
def _divergence_scaled(u, v, rdxc, rdyc, scale, out):
    nx, ny = out.shape[0] - 2, out.shape[1] - 2
    for i in range(1, nx + 1):
        for j in range(1, ny + 1):
            out[i, j] = scale * ((u[i + 1, j] - u[i, j]) * rdxc[i]
                                 + (v[i, j + 1] - v[i, j]) * rdyc[j])


@njit(cache=True)
def _project(u, v, p, phi, div, dt, thnu, rdxf, rdyf, bu, bv, bp):
    # row views and inner loops from 0: with an inner index whose sign numba cannot prove
    # (a range from bu[2]) every access carries the negative-index wraparound and the loop
    # does not vectorize (2-3x slower, measured)
    j0, n = bu[2], bu[3] - bu[2]
    for i in range(bu[0], bu[1]):
        ur, pr, pm, s = u[i, j0:j0 + n], phi[i, j0:j0 + n], phi[i - 1, j0:j0 + n], rdxf[i]
        for j in range(n):
            ur[j] -= dt * ((pr[j] - pm[j]) * s)
    j0, n = bv[2], bv[3] - bv[2]
    for i in range(bv[0], bv[1]):
        vr, pr, pm, r = (v[i, j0:j0 + n], phi[i, j0:j0 + n], phi[i, j0 - 1:j0 - 1 + n],
                         rdyf[j0:j0 + n])
        for j in range(n):
            vr[j] -= dt * ((pr[j] - pm[j]) * r[j])
    j0, n = bp[2], bp[3] - bp[2]
    for i in range(bp[0], bp[1]):
        qr, pr, dr = p[i, j0:j0 + n], phi[i, j0:j0 + n], div[i, j0:j0 + n]
        for j in range(n):
            qr[j] += pr[j] - thnu * dr[j]


@njit(cache=True)
def _finite(a):
    # x - x is 0 for a finite x and nan for inf or nan; a boolean AND (associative, unlike a
    # floating-point sum) lets the loop vectorize: 13 us on the seed grid instead of 80
    ok = True
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            ok &= (a[i, j] - a[i, j]) == 0.0
    return ok


# ----------------------------------------------------------------------------- wrappers


class PredictorRHS:
    """The reciprocal spacings of one grid, kept between calls."""

    def __init__(self, geom: dict[str, np.ndarray]):
        self.a = tuple(np.ascontiguousarray(geom[k]) for k in ("dxc", "dxf", "dyc", "dyf"))
        self.r = tuple(1.0 / x for x in self.a)

    def u(self, u, v, p, adv_prev, nu, ca, cb, dt, advect, adv_out, out):
        """The u right-hand side into ``out`` and ``N(u)`` into ``adv_out``, from AB2's
        ``adv_prev`` (None on the first step, ``cb = 0``; ``adv_prev`` may be ``adv_out``:
        the history overwritten in place, the fluid step's case)."""
        _predictor_rhs_u(u, v, p, self._history(adv_prev, adv_out, advect), nu, ca, cb, dt,
                         advect, *self.a, *self.r, out)
        return out

    def v(self, u, v, p, adv_prev, nu, ca, cb, dt, advect, adv_out, out):
        """As :meth:`u`, for v."""
        _predictor_rhs_v(u, v, p, self._history(adv_prev, adv_out, advect), nu, ca, cb, dt,
                         advect, *self.a, *self.r, out)
        return out

    @staticmethod
    def _history(adv_prev, adv_out, advect):
        # the kernels update the history in place, on the interior (rows and columns 1..-2
        # of either component); the ghosts of adv_out are left as they are
        if advect and adv_prev is not None and adv_prev is not adv_out:
            adv_out[1:-1, 1:-1] = adv_prev[1:-1, 1:-1]
        elif advect and adv_prev is None:
            adv_out[1:-1, 1:-1] = 0.0  # first step: cb = 0, any finite history does
        return adv_out


def _bounds(s: tuple[slice, slice]) -> np.ndarray:
    return np.array([s[0].start, s[0].stop, s[1].start, s[1].stop], dtype=np.int64)


def divergence_scaled(u, v, dxc, dyc, scale: float, out: np.ndarray) -> np.ndarray:
    """``scale * D(u, v)`` on the padded cell-centred ``out`` (interior written): the
    projection's right-hand side ``D u* / dt`` in the pass that computes ``D u*``."""
    _divergence_scaled(u, v, 1.0 / dxc, 1.0 / dyc, float(scale), out)
    return out


def project(u, v, p, phi, div, dt, thnu, dxf, dyf, su, sv, sp) -> None:
    """``u -= dt Gx phi`` on the u unknowns ``su``, ``v -= dt Gy phi`` on ``sv``, and
    ``p += phi - thnu div`` on ``sp``, in place."""
    _project(u, v, p, phi, div, float(dt), float(thnu), 1.0 / dxf, 1.0 / dyf, _bounds(su),
             _bounds(sv), _bounds(sp))


def all_finite(u, v, p) -> bool:
    return bool(_finite(u) and _finite(v) and _finite(p))


def finite(a) -> bool:
    """Whether every entry of the 2D ``a`` is finite (``all_finite`` for one array)."""
    return bool(_finite(a))
