"""Finite-volume stencils on the padded MAC arrays (see ``grid.py`` for the layout).

Every stencil exists twice: a numba kernel (``cache=True``, used by the solver) and a
plain-numpy reference (``*_numpy``) that the tests compare it to. Ghost values must have
been filled (``boundaries.py``); results are written on the whole padded interior (boundary
faces included; the caller uses only the unknowns).

Advection is the symmetry-preserving form of Verstappen & Veldman (J. Comput. Phys. 187,
2003): the mass flux through a face of a velocity control volume is the average of the two
pressure-cell face fluxes it straddles, and the transported velocity is the plain average of
its two neighbours. The convective operator is then skew-symmetric in the volume-weighted
inner product on any stretched grid, so advection neither creates nor destroys kinetic
energy (a test checks it to round-off).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# ----------------------------------------------------------------------------- numpy refs


def divergence_numpy(u, v, dxc, dyc):
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    d = np.zeros((nx + 2, ny + 2))
    d[1:-1, 1:-1] = (u[2:nx + 2, 1:-1] - u[1:nx + 1, 1:-1]) / dxc[1:-1, None] + (
        v[1:-1, 2:ny + 2] - v[1:-1, 1:ny + 1]) / dyc[None, 1:-1]
    return d


def gradient_x_numpy(p, dxf):
    nx, ny = p.shape[0] - 2, p.shape[1] - 2
    g = np.zeros((nx + 3, ny + 2))
    g[1:nx + 2, 1:-1] = (p[1:nx + 2, 1:-1] - p[0:nx + 1, 1:-1]) / dxf[1:nx + 2, None]
    return g


def gradient_y_numpy(p, dyf):
    nx, ny = p.shape[0] - 2, p.shape[1] - 2
    g = np.zeros((nx + 2, ny + 3))
    g[1:-1, 1:ny + 2] = (p[1:-1, 1:ny + 2] - p[1:-1, 0:ny + 1]) / dyf[None, 1:ny + 2]
    return g


def laplacian_u_numpy(u, dxc, dxf, dyc, dyf):
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    out = np.zeros_like(u)
    c = u[1:nx + 2, 1:-1]
    fx_e = (u[2:nx + 3, 1:-1] - c) / dxc[1:nx + 2, None]
    fx_w = (c - u[0:nx + 1, 1:-1]) / dxc[0:nx + 1, None]
    fy_n = (u[1:nx + 2, 2:] - c) / dyf[None, 2:ny + 2]
    fy_s = (c - u[1:nx + 2, :-2]) / dyf[None, 1:ny + 1]
    out[1:nx + 2, 1:-1] = (fx_e - fx_w) / dxf[1:nx + 2, None] + (fy_n - fy_s) / dyc[None, 1:-1]
    return out


def laplacian_v_numpy(v, dxc, dxf, dyc, dyf):
    nx, ny = v.shape[0] - 2, v.shape[1] - 3
    out = np.zeros_like(v)
    c = v[1:-1, 1:ny + 2]
    fx_e = (v[2:, 1:ny + 2] - c) / dxf[2:nx + 2, None]
    fx_w = (c - v[:-2, 1:ny + 2]) / dxf[1:nx + 1, None]
    fy_n = (v[1:-1, 2:ny + 3] - c) / dyc[None, 1:ny + 2]
    fy_s = (c - v[1:-1, 0:ny + 1]) / dyc[None, 0:ny + 1]
    out[1:-1, 1:ny + 2] = (fx_e - fx_w) / dxc[1:-1, None] + (fy_n - fy_s) / dyf[None, 1:ny + 2]
    return out


def advection_u_numpy(u, v, dxc, dxf, dyc, dyf):
    """Convective term of the u equation, ``div(u u)`` per unit volume, at x-faces."""
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    out = np.zeros_like(u)
    I = slice(1, nx + 2)
    Im, Ip = slice(0, nx + 1), slice(2, nx + 3)
    J, Jm, Jp = slice(1, ny + 1), slice(0, ny), slice(2, ny + 2)
    c = u[I, J]
    dy = dyc[None, J]
    fe = 0.5 * (c + u[Ip, J]) * dy
    fw = 0.5 * (u[Im, J] + c) * dy
    dxl, dxr = dxc[Im, None], dxc[I, None]
    fn = 0.5 * (v[Im, Jp] * dxl + v[I, Jp] * dxr)
    fs = 0.5 * (v[Im, J] * dxl + v[I, J] * dxr)
    flux = (fe * 0.5 * (c + u[Ip, J]) - fw * 0.5 * (u[Im, J] + c)
            + fn * 0.5 * (c + u[I, Jp]) - fs * 0.5 * (u[I, Jm] + c))
    out[I, J] = flux / (dxf[I, None] * dy)
    return out


def advection_v_numpy(u, v, dxc, dxf, dyc, dyf):
    """Convective term of the v equation at y-faces."""
    nx, ny = v.shape[0] - 2, v.shape[1] - 3
    out = np.zeros_like(v)
    I, Im, Ip = slice(1, nx + 1), slice(0, nx), slice(2, nx + 2)
    J = slice(1, ny + 2)
    Jm, Jp = slice(0, ny + 1), slice(2, ny + 3)
    c = v[I, J]
    dx = dxc[I, None]
    fn = 0.5 * (c + v[I, Jp]) * dx
    fs = 0.5 * (v[I, Jm] + c) * dx
    dyb, dyt = dyc[None, Jm], dyc[None, J]
    fe = 0.5 * (u[Ip, Jm] * dyb + u[Ip, J] * dyt)
    fw = 0.5 * (u[I, Jm] * dyb + u[I, J] * dyt)
    flux = (fn * 0.5 * (c + v[I, Jp]) - fs * 0.5 * (v[I, Jm] + c)
            + fe * 0.5 * (c + v[Ip, J]) - fw * 0.5 * (v[Im, J] + c))
    out[I, J] = flux / (dx * dyf[None, J])
    return out


# ----------------------------------------------------------------------------- numba


@njit(cache=True, parallel=True)
def _divergence(u, v, dxc, dyc, out):
    nx, ny = out.shape[0] - 2, out.shape[1] - 2
    for i in prange(1, nx + 1):
        for j in range(1, ny + 1):
            out[i, j] = (u[i + 1, j] - u[i, j]) / dxc[i] + (v[i, j + 1] - v[i, j]) / dyc[j]


@njit(cache=True, parallel=True)
def _gradient_x(p, dxf, out):
    nx, ny = p.shape[0] - 2, p.shape[1] - 2
    for i in prange(1, nx + 2):
        for j in range(1, ny + 1):
            out[i, j] = (p[i, j] - p[i - 1, j]) / dxf[i]


@njit(cache=True, parallel=True)
def _gradient_y(p, dyf, out):
    nx, ny = p.shape[0] - 2, p.shape[1] - 2
    for i in prange(1, nx + 1):
        for j in range(1, ny + 2):
            out[i, j] = (p[i, j] - p[i, j - 1]) / dyf[j]


@njit(cache=True, parallel=True)
def _laplacian_u(u, rdxc, rdxf, rdyc, rdyf, out):
    # reciprocal spacings: a division costs several multiplications
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    for i in prange(1, nx + 2):
        for j in range(1, ny + 1):
            c = u[i, j]
            fx = (u[i + 1, j] - c) * rdxc[i] - (c - u[i - 1, j]) * rdxc[i - 1]
            fy = (u[i, j + 1] - c) * rdyf[j + 1] - (c - u[i, j - 1]) * rdyf[j]
            out[i, j] = fx * rdxf[i] + fy * rdyc[j]


@njit(cache=True, parallel=True)
def _laplacian_v(v, rdxc, rdxf, rdyc, rdyf, out):
    nx, ny = v.shape[0] - 2, v.shape[1] - 3
    for i in prange(1, nx + 1):
        for j in range(1, ny + 2):
            c = v[i, j]
            fx = (v[i + 1, j] - c) * rdxf[i + 1] - (c - v[i - 1, j]) * rdxf[i]
            fy = (v[i, j + 1] - c) * rdyc[j] - (c - v[i, j - 1]) * rdyc[j - 1]
            out[i, j] = fx * rdxc[i] + fy * rdyf[j]


@njit(cache=True)
def _max_cfl_rate(u, v, rdxc, rdyc):
    # the rates are >= 0, and non-negative doubles order like their bit patterns as int64:
    # an integer max vectorizes where a floating-point one (with its NaN rules) does not
    # (2x faster on the seed grid); a NaN rate (bits above +inf) propagates
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    row = np.empty(max(ny, 1))
    bits = row.view(np.int64)
    m = np.int64(0)
    for i in range(1, nx + 1):
        for j in range(1, ny + 1):
            row[j - 1] = 0.5 * (abs(u[i, j] + u[i + 1, j]) * rdxc[i]
                                + abs(v[i, j] + v[i, j + 1]) * rdyc[j])
        for j in range(ny):
            m = max(m, bits[j])
    out = np.empty(1, np.int64)
    out[0] = m
    return out.view(np.float64)[0]


@njit(cache=True, parallel=True)
def _advection_u(u, v, dxc, dxf, dyc, dyf, out):
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    for i in prange(1, nx + 2):
        dxl = dxc[i - 1]
        dxr = dxc[i]
        for j in range(1, ny + 1):
            c = u[i, j]
            dy = dyc[j]
            ue = 0.5 * (c + u[i + 1, j])
            uw = 0.5 * (u[i - 1, j] + c)
            fn = 0.5 * (v[i - 1, j + 1] * dxl + v[i, j + 1] * dxr)
            fs = 0.5 * (v[i - 1, j] * dxl + v[i, j] * dxr)
            flux = (ue * ue - uw * uw) * dy + fn * 0.5 * (c + u[i, j + 1]) \
                - fs * 0.5 * (u[i, j - 1] + c)
            out[i, j] = flux / (dxf[i] * dy)


@njit(cache=True, parallel=True)
def _advection_v(u, v, dxc, dxf, dyc, dyf, out):
    nx, ny = v.shape[0] - 2, v.shape[1] - 3
    for i in prange(1, nx + 1):
        dx = dxc[i]
        for j in range(1, ny + 2):
            c = v[i, j]
            vn = 0.5 * (c + v[i, j + 1])
            vs = 0.5 * (v[i, j - 1] + c)
            dyb = dyc[j - 1]
            dyt = dyc[j]
            fe = 0.5 * (u[i + 1, j - 1] * dyb + u[i + 1, j] * dyt)
            fw = 0.5 * (u[i, j - 1] * dyb + u[i, j] * dyt)
            flux = (vn * vn - vs * vs) * dx + fe * 0.5 * (c + v[i + 1, j]) \
                - fw * 0.5 * (v[i - 1, j] + c)
            out[i, j] = flux / (dx * dyf[j])


def divergence(u, v, dxc, dyc, out=None):
    if out is None:
        out = np.zeros((u.shape[0] - 1, v.shape[1] - 1))
    _divergence(u, v, dxc, dyc, out)
    return out


def gradient_x(p, dxf, out=None):
    if out is None:
        out = np.zeros((p.shape[0] + 1, p.shape[1]))
    _gradient_x(p, dxf, out)
    return out


def gradient_y(p, dyf, out=None):
    if out is None:
        out = np.zeros((p.shape[0], p.shape[1] + 1))
    _gradient_y(p, dyf, out)
    return out


def laplacian_u(u, dxc, dxf, dyc, dyf, out=None):
    if out is None:
        out = np.zeros_like(u)
    _laplacian_u(u, 1.0 / dxc, 1.0 / dxf, 1.0 / dyc, 1.0 / dyf, out)
    return out


def laplacian_v(v, dxc, dxf, dyc, dyf, out=None):
    if out is None:
        out = np.zeros_like(v)
    _laplacian_v(v, 1.0 / dxc, 1.0 / dxf, 1.0 / dyc, 1.0 / dyf, out)
    return out


def max_cfl_rate_numpy(u, v, dxc, dyc):
    """``max over cells of |u_c|/dx + |v_c|/dy`` (cell-centred speeds); times dt: the CFL."""
    nx, ny = u.shape[0] - 3, u.shape[1] - 2
    uc = 0.5 * np.abs(u[1:nx + 1, 1:ny + 1] + u[2:nx + 2, 1:ny + 1])
    vc = 0.5 * np.abs(v[1:nx + 1, 1:ny + 1] + v[1:nx + 1, 2:ny + 2])
    return float(np.max(uc / dxc[1:-1, None] + vc / dyc[None, 1:-1]))


def max_cfl_rate(u, v, dxc, dyc) -> float:
    return float(_max_cfl_rate(u, v, 1.0 / dxc, 1.0 / dyc))


def advection_u(u, v, dxc, dxf, dyc, dyf, out=None):
    if out is None:
        out = np.zeros_like(u)
    _advection_u(u, v, dxc, dxf, dyc, dyf, out)
    return out


def advection_v(u, v, dxc, dxf, dyc, dyf, out=None):
    if out is None:
        out = np.zeros_like(v)
    _advection_v(u, v, dxc, dxf, dyc, dyf, out)
    return out
