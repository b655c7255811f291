"""Volume-fraction immersed boundary for a disc (Bigot, Bonometti, Lacaze & Thual, Comput.
Fluids 2014; Izard, Bonometti & Lacaze, J. Fluid Mech. 2014).

Each velocity unknown gets the solid fraction ``phi`` of its own control volume, computed
exactly (closed-form area of a disc intersected with a rectangle), so the method needs no
Lagrangian markers and works unchanged on stretched grids; ``phi`` varies continuously as the
disc moves, which keeps the hydrodynamic force smooth in time.

Explicit form (``implicit=False``), after the predictor:

    f = phi (U_body - u*) / dt,      u* <- u* + dt f = (1 - phi) u* + phi U_body.

That form slips when the viscous predictor is implicit and ``nu dt / h^2`` is large (the
seed's gap cells reach 10^2-10^3): the implicit diffusion of the predictor does not see the
body. The default (``implicit=True``) therefore imposes the same volume-fraction blend on the
*implicit* predictor. With ``H = I - theta nu dt L`` the predictor's operator, each unknown
satisfies

    (1 - phi_i) (H du - r)_i + phi_i H_ii (du_i - (U_body - u^n)_i) = 0,

i.e. ``u*_i = (1 - phi_i) [its fluid row solved for u_i] + phi_i U_body``, which reduces to
the explicit blend as ``dt -> 0`` and is independent of ``dt`` at steady state. It is solved
as a correction ``e`` of the body-unaware predictor ``w`` (from the fast solver) in a box
around the body: ``[(1 - Phi) H + Phi diag(H)] e = Phi diag(H) (U_body - w)``, sparse LU.
``e`` decays like ``exp(-r / sqrt(theta nu dt))`` in the fluid, so the box extends
``margin`` screening lengths beyond the disc (``box_sensitivity`` tests the truncation).
The forcing is then ``dt f = H e``.

The force and torque of the fluid on the body are minus the integral of the forcing plus the
rate of change of the fluid momentum inside the body (Uhlmann 2005; Kempe & Frohlich 2012;
Breugem 2012)::

    F_h = -rho_f sum(f dV) + rho_f d/dt sum(phi u dV).

On a half domain cut by a symmetry plane through the disc's centre, the sums cover half the
body and are doubled (``mirror=True``); the x-force and the torque then vanish by symmetry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.boundaries import Boundaries
from core.grid import Grid


def _primitive(X: np.ndarray) -> np.ndarray:
    """``P(X) = int_0^X sqrt(1 - t^2) dt`` for the unit circle, X in [-1, 1]."""
    return 0.5 * (X * np.sqrt(np.maximum(1.0 - X * X, 0.0)) + np.arcsin(X))


def quadrant_area(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Area of the unit disc intersected with ``{X <= x, Y <= y}`` (exact)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    xc = np.clip(x, -1.0, 1.0)
    w = np.sqrt(np.maximum(1.0 - y * y, 0.0))
    m = np.clip(xc, -w, w)
    chord = _primitive(m) - _primitive(-w)  # int_{-w}^{m} sqrt(1 - X^2) dX
    upper = 2.0 * (_primitive(xc) - _primitive(-1.0)) - (chord - y * (m + w))
    lower = chord + y * (m + w)
    return np.where(y >= 0.0, upper, np.where(y <= -1.0, 0.0, lower))


def rectangle_fraction(x0, x1, y0, y1, xc: float, yc: float, radius: float) -> np.ndarray:
    """Fraction of each rectangle ``[x0,x1] x [y0,y1]`` covered by the disc (broadcasting)."""
    a = lambda x, y: quadrant_area((x - xc) / radius, (y - yc) / radius)  # noqa: E731
    area = a(x1, y1) - a(x0, y1) - a(x1, y0) + a(x0, y0)
    cell = (x1 - x0) * (y1 - y0) / radius**2
    return np.clip(area / cell, 0.0, 1.0)


@dataclass
class Fractions:
    """Solid fractions of the u and v unknowns inside a bounding box of the disc."""

    iu: slice
    ju: slice
    phi_u: np.ndarray
    iv: slice
    jv: slice
    phi_v: np.ndarray
    xc: float
    yc: float


class DiscIBM:
    def __init__(self, grid: Grid, boundaries: Boundaries, radius: float, rho_f: float,
                 mirror: bool = False, implicit: bool = True, margin: float = 8.0,
                 min_margin_cells: int = 3):
        self.grid, self.B = grid, boundaries
        self.radius, self.rho_f, self.mirror = float(radius), float(rho_f), mirror
        gx, gy = grid.x, grid.y
        xf, xcen = gx.padded_faces(), gx.padded_centres()
        yf, ycen = gy.padded_faces(), gy.padded_centres()
        su, sv = boundaries.u_slices(), boundaries.v_slices()
        # control-volume bounds of the unknowns (padded index ranges su, sv)
        self._u_x = (xcen[su[0].start - 1:su[0].stop - 1], xcen[su[0]])
        self._u_y = (yf[su[1]], yf[su[1].start + 1:su[1].stop + 1])
        self._v_x = (xf[sv[0]], xf[sv[0].start + 1:sv[0].stop + 1])
        self._v_y = (ycen[sv[1].start - 1:sv[1].stop - 1], ycen[sv[1]])
        self._u_pos = (xf[su[0]], ycen[su[1]])  # node positions
        self._v_pos = (xcen[sv[0]], yf[sv[1]])
        self.su, self.sv = su, sv
        self.factor = 2.0 if mirror else 1.0
        self._cache: Fractions | None = None
        self.implicit = implicit
        self.margin = float(margin)
        self.min_margin_cells = int(min_margin_cells)
        self._L1d = None  # sparse 1D operators of u and v, built on first use
        self.last_box_size = 0
        self._box_solvers: dict[str, _BoxSolver] = {}

    # --- geometry --------------------------------------------------------------------------
    @staticmethod
    def _range(lo_edges: np.ndarray, hi_edges: np.ndarray, a: float, b: float) -> slice:
        """Indices of the control volumes [lo, hi] that intersect (a, b)."""
        i0 = int(np.searchsorted(hi_edges, a, side="right"))
        i1 = int(np.searchsorted(lo_edges, b, side="left"))
        return slice(i0, max(i0, i1))

    def fractions(self, xc: float, yc: float) -> Fractions:
        c = self._cache
        if c is not None and c.xc == xc and c.yc == yc:
            return c
        R = self.radius
        iu = self._range(*self._u_x, xc - R, xc + R)
        ju = self._range(*self._u_y, yc - R, yc + R)
        iv = self._range(*self._v_x, xc - R, xc + R)
        jv = self._range(*self._v_y, yc - R, yc + R)
        phi_u = rectangle_fraction(self._u_x[0][iu, None], self._u_x[1][iu, None],
                                   self._u_y[0][None, ju], self._u_y[1][None, ju], xc, yc, R)
        phi_v = rectangle_fraction(self._v_x[0][iv, None], self._v_x[1][iv, None],
                                   self._v_y[0][None, jv], self._v_y[1][None, jv], xc, yc, R)
        self._cache = Fractions(iu, ju, phi_u, iv, jv, phi_v, xc, yc)
        return self._cache

    def _views(self, fr: Fractions, u: np.ndarray, v: np.ndarray):
        """Views of the unknowns inside the box, and the box's control volumes."""
        su, sv = self.su, self.sv
        uo, vo = su[0].start, sv[0].start
        ub = u[uo + fr.iu.start:uo + fr.iu.stop, su[1].start + fr.ju.start:
               su[1].start + fr.ju.stop]
        vb = v[vo + fr.iv.start:vo + fr.iv.stop, sv[1].start + fr.jv.start:
               sv[1].start + fr.jv.stop]
        dVu = np.outer(self._u_x[1][fr.iu] - self._u_x[0][fr.iu],
                       self._u_y[1][fr.ju] - self._u_y[0][fr.ju])
        dVv = np.outer(self._v_x[1][fr.iv] - self._v_x[0][fr.iv],
                       self._v_y[1][fr.jv] - self._v_y[0][fr.jv])
        return ub, vb, dVu, dVv

    def solid_volume(self, xc: float, yc: float) -> float:
        """Discrete solid area seen by the v unknowns (tends to pi R^2 / factor)."""
        fr = self.fractions(xc, yc)
        _, _, _, dVv = self._views(fr, np.zeros(self.grid.shape_u), np.zeros(self.grid.shape_v))
        return float(np.sum(fr.phi_v * dVv))

    # --- implicit forcing -----------------------------------------------------------------
    def _operators(self):
        """(lower, diag, upper) of the 1D operators ``L = W^-1 S`` of u and v."""
        if self._L1d is None:
            def tri(op):
                lower = np.concatenate([[0.0], op.off]) / op.w
                upper = np.concatenate([op.off, [0.0]]) / op.w
                return lower, op.diag / op.w, upper

            ux, uy = self.B.u_operators()
            vx, vy = self.B.v_operators()
            self._L1d = {"u": (tri(ux), tri(uy)), "v": (tri(vx), tri(vy))}
        return self._L1d

    def _implicit_component(self, comp: str, q: np.ndarray, xc: float, yc: float,
                            target, c: float, reach: float):
        """Correct the unknowns of ``q`` (u or v, padded) in place; return ``dt f`` on the
        box with the box's node positions and volumes."""
        bs = self._box_solvers.get(comp)
        (x0, x1), (y0, y1) = (self._u_x, self._u_y) if comp == "u" else (self._v_x, self._v_y)
        # the region the correction must cover, clipped to the unknowns' extent
        need = (max(xc - reach, x0[0]), min(xc + reach, x1[-1]),
                max(yc - reach, y0[0]), min(yc + reach, y1[-1]))
        if bs is None or not bs.covers(need):
            # a little slack, so that the box (and its LU) lives for many steps
            pad = 2.0 * self._cell_near(xc, yc)
            ib = self._range(x0, x1, need[0] - pad, need[1] + pad)
            jb = self._range(y0, y1, need[2] - pad, need[3] + pad)
            tx, ty = self._operators()[comp]
            bs = _BoxSolver(ib, jb, tx, ty, (x0, x1, y0, y1))
            self._box_solvers[comp] = bs
        ib, jb = bs.ib, bs.jb
        phi = rectangle_fraction(x0[ib, None], x1[ib, None], y0[None, jb], y1[None, jb],
                                 xc, yc, self.radius)
        s = self.su if comp == "u" else self.sv
        qb = q[s[0].start + ib.start:s[0].start + ib.stop,
               s[1].start + jb.start:s[1].start + jb.stop]
        pos = (self._u_pos if comp == "u" else self._v_pos)
        X, Y = pos[0][ib, None], pos[1][None, jb]
        tgt = np.broadcast_to(target(X, Y), qb.shape)
        e, dtf = bs.solve(phi, c, tgt - qb)
        qb += e
        self.last_box_size += qb.size
        return dtf, X, Y, bs.dV

    def restore_boxes(self, boxes: dict[str, tuple[int, int, int, int]]) -> None:
        """Recreate the persistent boxes (index ranges) saved in a checkpoint, so that a
        restarted run continues bit for bit."""
        self._box_solvers.clear()
        for comp, (i0, i1, j0, j1) in boxes.items():
            (x0, x1), (y0, y1) = (self._u_x, self._u_y) if comp == "u" else (self._v_x,
                                                                               self._v_y)
            tx, ty = self._operators()[comp]
            self._box_solvers[comp] = _BoxSolver(slice(i0, i1), slice(j0, j1), tx, ty,
                                                 (x0, x1, y0, y1))

    def _cell_near(self, xc: float, yc: float) -> float:
        gx, gy = self.grid.x, self.grid.y
        i = int(np.clip(np.searchsorted(gx.faces, xc) - 1, 0, gx.n - 1))
        j = int(np.clip(np.searchsorted(gy.faces, yc) - 1, 0, gy.n - 1))
        return float(max(gx.widths[i], gy.widths[j]))

    def _force_implicit(self, u, v, xc, yc, U, V, omega, dt, c):
        h = max(float(self.grid.x.widths.max()), float(self.grid.y.widths.max()))
        reach = self.radius + max(self.margin * np.sqrt(c), 0.0)
        # at least a few cells beyond the surface, wherever the body is
        hx = self.min_margin_cells * float(np.max(self.grid.x.widths[
            self._range(self.grid.x.faces[:-1], self.grid.x.faces[1:], xc - reach,
                        xc + reach)]))
        hy = self.min_margin_cells * float(np.max(self.grid.y.widths[
            self._range(self.grid.y.faces[:-1], self.grid.y.faces[1:], yc - reach,
                        yc + reach)]))
        reach = max(reach, self.radius + max(hx, hy)) if h > 0 else reach
        self.last_box_size = 0
        dfu, Xu, Yu, dVu = self._implicit_component(
            "u", u, xc, yc, lambda X, Y: U - omega * (Y - yc), c, reach)
        dfv, Xv, Yv, dVv = self._implicit_component(
            "v", v, xc, yc, lambda X, Y: V + omega * (X - xc), c, reach)
        s = -self.rho_f * self.factor / dt
        Fx = s * np.sum(dfu * dVu)
        Fy = s * np.sum(dfv * dVv)
        T = s * (np.sum((Xv - xc) * dfv * dVv) - np.sum((Yu - yc) * dfu * dVu))
        if self.mirror:
            Fx, T = 0.0, 0.0
        return np.array([Fx, Fy, T])

    # --- forcing and force -----------------------------------------------------------------
    def force(self, u: np.ndarray, v: np.ndarray, xc: float, yc: float,
              U: float, V: float, omega: float, dt: float, c: float = 0.0) -> np.ndarray:
        """Apply the forcing to ``u*, v*`` in place; return ``-rho_f sum(f dV)`` as
        ``(Fx, Fy, torque)`` for the whole body. ``c = theta nu dt`` is the implicit
        viscous coefficient of the predictor (used by the implicit forcing)."""
        if self.implicit and c > 0.0:
            return self._force_implicit(u, v, xc, yc, U, V, omega, dt, c)
        fr = self.fractions(xc, yc)
        ub, vb, dVu, dVv = self._views(fr, u, v)
        yu = self._u_pos[1][None, fr.ju]
        xv = self._v_pos[0][fr.iv, None]
        target_u = U - omega * (yu - yc)
        target_v = V + omega * (xv - xc)
        fu = fr.phi_u * (target_u - ub)  # = dt * f
        fv = fr.phi_v * (target_v - vb)
        ub += fu
        vb += fv
        s = -self.rho_f * self.factor / dt
        Fx = s * np.sum(fu * dVu)
        Fy = s * np.sum(fv * dVv)
        T = s * (np.sum((xv - xc) * fv * dVv) - np.sum((yu - yc) * fu * dVu))
        if self.mirror:
            Fx, T = 0.0, 0.0
        return np.array([Fx, Fy, T])

    def internal_momentum(self, u: np.ndarray, v: np.ndarray, xc: float, yc: float
                          ) -> np.ndarray:
        """``rho_f sum(phi u dV)`` (x, y) and the angular momentum about the centre."""
        fr = self.fractions(xc, yc)
        ub, vb, dVu, dVv = self._views(fr, u, v)
        xv = self._v_pos[0][fr.iv, None]
        yu = self._u_pos[1][None, fr.ju]
        s = self.rho_f * self.factor
        Px = s * np.sum(fr.phi_u * ub * dVu)
        Py = s * np.sum(fr.phi_v * vb * dVv)
        L = s * (np.sum((xv - xc) * fr.phi_v * vb * dVv)
                 - np.sum((yu - yc) * fr.phi_u * ub * dVu))
        if self.mirror:
            Px, L = 0.0, 0.0
        return np.array([Px, Py, L])


class _BoxSolver:
    """The implicit forcing problem on a fixed box of unknowns.

    ``M e = Phi diag(H) r`` with ``M = (1 - Phi) H + Phi diag(H)``, ``H = I - c K`` and ``K``
    the box's 5-point Laplacian (homogeneous data outside the box). ``M`` has the diagonal
    of ``H`` and the off-diagonals of ``H`` scaled by ``1 - phi`` of their row. Ordered with
    the shorter box dimension inside, it is a band matrix of half-bandwidth
    ``min(nbx, nby)``: assembled directly from the 1D stencils and factorized by LAPACK's
    banded LU (``dgbtrf``, partial pivoting), or, past ``BANDED_MAX`` (where dgbtrf slows
    down sharply: 1.1 s against 24 ms for sparse LU at bandwidth 69, measured), by SuperLU
    with a minimum-degree ordering. The factorization is reused while ``phi`` and ``c`` are
    unchanged (steady solves).
    """

    BANDED_MAX = 48  # half-bandwidth up to which LAPACK's banded LU beats sparse LU here

    def __init__(self, ib: slice, jb: slice, tri_x, tri_y, bounds):
        self.ib, self.jb = ib, jb
        nbx, nby = ib.stop - ib.start, jb.stop - jb.start
        self.shape = (nbx, nby)
        self.inner_y = nby <= nbx  # inner (fast) index of the ordering
        def cut(t, s):  # the box's own operator: no coupling to nodes outside it
            lower, diag, upper = (a[s].copy() for a in t)
            lower[0] = upper[-1] = 0.0
            return lower, diag, upper

        self.tx, self.ty = cut(tri_x, ib), cut(tri_y, jb)  # (lower, diag, upper) each
        x0, x1, y0, y1 = bounds
        self.dV = np.outer(x1[ib] - x0[ib], y1[jb] - y0[jb])
        self.box = (x0[ib.start], x1[ib.stop - 1], y0[jb.start], y1[jb.stop - 1])
        self.Kdiag = self.tx[1][:, None] + self.ty[1][None, :]
        self._lu = None
        self._lu_key = None
        self.n_factorizations = 0

    def covers(self, need) -> bool:
        x0, x1, y0, y1 = self.box
        return need[0] >= x0 and need[1] <= x1 and need[2] >= y0 and need[3] <= y1

    def apply_K(self, e: np.ndarray) -> np.ndarray:
        """``K e`` on the box (zero outside), e of shape (nbx, nby)."""
        (lx, dx_, ux), (ly, dy_, uy) = self.tx, self.ty
        Ke = (dx_[:, None] + dy_[None, :]) * e
        Ke[1:, :] += lx[1:, None] * e[:-1, :]
        Ke[:-1, :] += ux[:-1, None] * e[1:, :]
        Ke[:, 1:] += ly[None, 1:] * e[:, :-1]
        Ke[:, :-1] += uy[None, :-1] * e[:, 1:]
        return Ke

    def _factor(self, phi: np.ndarray, c: float):
        from scipy.linalg.lapack import dgbtrf

        (lx, _, ux), (ly, _, uy) = self.tx, self.ty
        w = 1.0 - phi  # (nbx, nby): off-diagonal scaling of each row
        diag = 1.0 - c * self.Kdiag
        # neighbours of row (i, j): x-1, x+1, y-1, y+1 coefficients of M
        cxm = -c * w * lx[:, None]
        cxp = -c * w * ux[:, None]
        cym = -c * w * ly[None, :]
        cyp = -c * w * uy[None, :]
        if self.inner_y:
            nb, order = self.shape[1], (diag, cym, cyp, cxm, cxp)
        else:  # transpose: x is the inner index
            nb = self.shape[0]
            order = tuple(a.T for a in (diag, cxm, cxp, cym, cyp))
        d, im, ip, om, op = (np.ascontiguousarray(a).ravel() for a in order)
        n = d.size
        kl = ku = nb
        if nb > self.BANDED_MAX:
            ab = None
        else:
            ab = np.zeros((2 * kl + ku + 1, n), order="F")
        base = kl + ku  # A[i, j] is stored at ab[base + i - j, j]
        if ab is not None:
            ab[base, :] = d
            ab[base - 1, 1:] = ip[:-1]  # A[j-1, j]: row j-1's inner +1 neighbour
            ab[base + 1, :-1] = im[1:]  # A[j+1, j]: row j+1's inner -1 neighbour
            ab[base - nb, nb:] = op[:-nb]  # A[j-nb, j]: outer +1
            ab[base + nb, :-nb] = om[nb:]  # A[j+nb, j]: outer -1
        if nb > self.BANDED_MAX:
            # LAPACK's banded LU slows down sharply past this bandwidth: sparse LU instead
            import scipy.sparse as sp
            import scipy.sparse.linalg as spla

            M = sp.diags([im[1:], ip[:-1], om[nb:], op[:-nb], d], [-1, 1, -nb, nb, 0],
                         format="csc")
            self.n_factorizations += 1
            return ("sparse", spla.splu(M, permc_spec="MMD_AT_PLUS_A"))
        lu, piv, info = dgbtrf(ab, kl, ku, overwrite_ab=True)
        if info != 0:
            raise np.linalg.LinAlgError(f"implicit forcing matrix is singular (info={info})")
        self.n_factorizations += 1
        return ("banded", (lu, piv, kl, ku))

    def solve(self, phi: np.ndarray, c: float, diff: np.ndarray):
        from scipy.linalg.lapack import dgbtrs

        key = (c, phi.tobytes())
        if self._lu is None or key != self._lu_key:
            self._lu = self._factor(phi, c)
            self._lu_key = key
        kind, fac = self._lu
        hd = 1.0 - c * self.Kdiag
        rhs = phi * hd * diff
        b = np.ascontiguousarray(rhs if self.inner_y else rhs.T)
        if kind == "banded":
            lu, piv, kl, ku = fac
            x, info = dgbtrs(lu, kl, ku, b.ravel(), piv)
        else:
            x = fac.solve(b.ravel())
        e = x.reshape(b.shape)
        if not self.inner_y:
            e = e.T
        e = np.ascontiguousarray(e)
        dtf = e - c * self.apply_K(e)
        return e, dtf
