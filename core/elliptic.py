"""Exact separable solvers for ``(a I - c L) x = b`` on the tensor MAC grid.

``L = Lx (x) I + I (x) Ly`` is the 5-point Laplacian of one staggered variable (pressure at
cell centres, or one velocity component). Each 1D operator has the form ``L1 = W^-1 S``: a
symmetric tridiagonal ``S`` (plus two corner entries when periodic) and a diagonal weight
``W`` (the control-volume widths). Hence ``L1`` is diagonalized by the eigenvectors of the
symmetric ``W^-1/2 S W^-1/2`` (fast diagonalization, Lynch, Rice & Thomas 1964):

    L1 = Q diag(lam) Q^-1,   Q = W^-1/2 E,   Q^-1 = E^T W^1/2.

Transforming along one direction leaves one tridiagonal system per eigenmode along the
other, solved by the batched Thomas algorithm. Poisson (``a = 0``) with Neumann or
periodic boundaries in both directions is singular: the right-hand side is projected on the
range and the solution has zero (area-weighted) mean.

``SpluSolver`` and ``PyamgSolver`` solve the same assembled system and serve as baselines.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from core import tridiagonal
from core.blas import gemm_add
from core.grid import Axis

# boundary condition of the *variable* on one side of a 1D operator
DIRICHLET, NEUMANN, PERIODIC = "dirichlet", "neumann", "periodic"


@dataclass(frozen=True)
class Operator1D:
    """``L1 = W^-1 S`` on the unknowns of one staggered variable along one axis."""

    diag: np.ndarray  # S_jj
    off: np.ndarray  # S_{j,j+1}
    corner: float  # S_{0,m-1} = S_{m-1,0} (periodic only, else 0)
    w: np.ndarray  # control-volume widths
    singular: bool  # S has the constant null vector (no Dirichlet anywhere)

    @property
    def m(self) -> int:
        return self.w.size

    @property
    def periodic(self) -> bool:
        return self.corner != 0.0

    def dense_S(self) -> np.ndarray:
        S = np.diag(self.diag) + np.diag(self.off, 1) + np.diag(self.off, -1)
        if self.periodic:
            S[0, -1] += self.corner
            S[-1, 0] += self.corner
        return S

    def sparse_L(self) -> sp.csr_matrix:
        S = sp.diags([self.off, self.diag, self.off], [-1, 0, 1], shape=(self.m, self.m),
                     format="lil")
        if self.periodic:
            S[0, self.m - 1] += self.corner
            S[self.m - 1, 0] += self.corner
        return (sp.diags(1.0 / self.w) @ S.tocsr()).tocsr()


def _assemble(cond: np.ndarray, w: np.ndarray, diag_extra: np.ndarray, corner: float,
              singular: bool) -> Operator1D:
    """S from edge conductances ``cond[j]`` between unknowns j and j+1."""
    m = w.size
    diag = -diag_extra.copy()
    diag[:-1] -= cond
    diag[1:] -= cond
    if corner:
        diag[0] -= corner
        diag[-1] -= corner
    return Operator1D(diag=diag, off=cond.copy(), corner=corner, w=w.copy(),
                      singular=singular and m > 0)


def centre_operator(axis: Axis, lo: str, hi: str) -> Operator1D:
    """Second derivative of a cell-centred variable; ``lo``/``hi`` in DIRICHLET/NEUMANN.

    Dirichlet data sits on the boundary face (half a cell from the first centre), the form
    produced by the ghost value ``2 g - q_0`` used in the explicit stencils.
    """
    w = axis.widths
    c = axis.centres
    extra = np.zeros(w.size)
    if axis.periodic:
        corner = 1.0 / (0.5 * (w[0] + w[-1]))
        return _assemble(1.0 / np.diff(c), w, extra, corner, True)
    if lo == DIRICHLET:
        extra[0] += 2.0 / w[0]
    if hi == DIRICHLET:
        extra[-1] += 2.0 / w[-1]
    return _assemble(1.0 / np.diff(c), w, extra, 0.0, lo == NEUMANN and hi == NEUMANN)


def face_operator(axis: Axis) -> Operator1D:
    """Second derivative of a face-located (normal) variable.

    Non-periodic: the unknowns are the interior faces 1..n-1, the boundary faces carry
    Dirichlet data. Periodic: faces 0..n-1 (face n is face 0).
    """
    w = axis.widths
    c = axis.centres
    if axis.periodic:
        h = np.concatenate([[0.5 * (w[0] + w[-1])], np.diff(c)])
        return _assemble(1.0 / w[:-1], h, np.zeros(w.size), 1.0 / w[-1], True)
    h = np.diff(c)  # faces 1..n-1
    extra = np.zeros(h.size)
    extra[0] += 1.0 / w[0]
    extra[-1] += 1.0 / w[-1]
    return _assemble(1.0 / w[1:-1], h, extra, 0.0, False)


# --- eigen-decomposition of a 1D operator -------------------------------------------------

@dataclass(frozen=True)
class Eigen1D:
    lam: np.ndarray
    E: np.ndarray  # orthonormal eigenvectors of W^-1/2 S W^-1/2
    sqrt_w: np.ndarray
    null_index: int  # index of the exact zero eigenvalue, or -1

    @staticmethod
    def of(op: Operator1D) -> Eigen1D:
        s = np.sqrt(op.w)
        A = op.dense_S() / np.outer(s, s)
        lam, E = sla.eigh(A)
        null = -1
        if op.singular:
            null = int(np.argmin(np.abs(lam)))
            lam = lam.copy()
            lam[null] = 0.0
            # the null vector is exactly W^1/2 * const: use it, not its round-off image
            v = s / np.linalg.norm(s)
            E = E.copy()
            E[:, null] = v if np.dot(E[:, null], v) >= 0 else -v
        return Eigen1D(lam=lam, E=np.ascontiguousarray(E), sqrt_w=s, null_index=null)

    @cached_property
    def Q(self) -> np.ndarray:
        """``Q = W^-1/2 E``: mode coefficients to values (``L1 = Q diag(lam) Q^-1``)."""
        return np.ascontiguousarray(self.E / self.sqrt_w[:, None])

    @cached_property
    def Q_inv_T(self) -> np.ndarray:
        """``(Q^-1)^T = W^1/2 E``: the scalings folded into the transform's matrix, so a
        transform is one matrix product and no pass over the field."""
        return np.ascontiguousarray(self.sqrt_w[:, None] * self.E)

    def forward(self, b: np.ndarray) -> np.ndarray:
        """Coefficients along axis 0: ``Q^-1 b``."""
        return self.E.T @ (self.sqrt_w[:, None] * b)

    def backward(self, bh: np.ndarray) -> np.ndarray:
        return (self.E @ bh) / self.sqrt_w[:, None]


class EllipticSolver:
    """Common interface: ``solve(b)`` for ``b`` of shape ``(mx, my)``."""

    name = "base"

    def __init__(self, op_x: Operator1D, op_y: Operator1D, a: float, c: float):
        self.op_x, self.op_y = op_x, op_y
        self.a, self.c = float(a), float(c)
        self.singular = self.a == 0.0 and op_x.singular and op_y.singular
        wx, wy = op_x.w, op_y.w
        self.area = np.outer(wx, wy)

    def matrix(self) -> sp.csr_matrix:
        """The assembled operator ``a I - c (Lx (x) I + I (x) Ly)`` (unknowns C-ordered)."""
        mx, my = self.op_x.m, self.op_y.m
        L = sp.kron(self.op_x.sparse_L(), sp.identity(my)) + sp.kron(
            sp.identity(mx), self.op_y.sparse_L())
        return (self.a * sp.identity(mx * my) - self.c * L).tocsr()

    def project(self, b: np.ndarray) -> np.ndarray:
        """Remove the part of ``b`` outside the range of a singular operator."""
        if not self.singular:
            return b
        return b - np.sum(self.area * b) / np.sum(self.area)

    def gauge(self, x: np.ndarray) -> np.ndarray:
        if not self.singular:
            return x
        return x - np.sum(self.area * x) / np.sum(self.area)

    def solve(self, b: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError


class FastDiagonalization(EllipticSolver):
    """Direct solver: dense eigenvectors in one direction, tridiagonal solves in the other.

    The diagonalized direction is the periodic one if exactly one is periodic, both if both
    are (then no tridiagonal solve remains), else the one with fewer unknowns.
    Coefficients ``a, c`` can be changed cheaply (``set_coefficients``): only the O(N)
    tridiagonal factorization is redone, the eigen-decomposition is kept.
    """

    name = "fast-diagonalization"

    def __init__(self, op_x: Operator1D, op_y: Operator1D, a: float, c: float,
                 eig_x: Eigen1D | None = None, eig_y: Eigen1D | None = None,
                 scratch: np.ndarray | None = None):
        super().__init__(op_x, op_y, a, c)
        # the solve's one intermediate; solvers that never run at the same time may share
        # one buffer (1D, at least op_x.m * op_y.m long): a smaller working set for the step
        self._scratch = scratch
        if op_x.periodic and op_y.periodic:
            self.mode = "both"
        elif op_y.periodic:
            self.mode = "y"
        elif op_x.periodic:
            self.mode = "x"
        else:
            self.mode = "x" if op_x.m <= op_y.m else "y"
        self.eig_x = eig_x if eig_x is not None else (
            Eigen1D.of(op_x) if self.mode in ("x", "both") else None)
        self.eig_y = eig_y if eig_y is not None else (
            Eigen1D.of(op_y) if self.mode in ("y", "both") else None)
        self._workspace: np.ndarray | None = None  # the solve's mode coefficients
        self.set_coefficients(a, c)

    def set_coefficients(self, a: float, c: float) -> None:
        self.a, self.c = float(a), float(c)
        self.singular = self.a == 0.0 and self.op_x.singular and self.op_y.singular
        if self.mode == "both":
            lam = self.eig_x.lam[:, None] + self.eig_y.lam[None, :]
            denom = self.a - self.c * lam
            if self.singular:
                denom[self.eig_x.null_index, self.eig_y.null_index] = np.inf
            self._inv_denom = 1.0 / denom
            return
        eig, tri = (self.eig_x, self.op_y) if self.mode == "x" else (self.eig_y, self.op_x)
        # mode k: ((a - c lam_k) W - c S) xh_k = W bh_k, the modes side by side (axis 1),
        # factorized into the previous factor's memory (a time-step change refactors)
        self._e = np.ascontiguousarray(-self.c * tri.off) if tri.m > 1 else np.zeros(1)
        pin = np.zeros(eig.lam.size, dtype=bool)
        if self.singular:
            pin[eig.null_index] = True
        self._inv = tridiagonal.factor_separable(tri.w, self.a - self.c * eig.lam, tri.diag,
                                                 self.c, self._e, pin,
                                                 out=getattr(self, "_inv", None))
        self._tri_w = tri.w
        self._null = eig.null_index if self.singular else -1

    def solve(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``x`` with ``(a I - c L) x = b``; into ``out`` (shape of ``b``) if given.

        Three passes: the forward transform (one matrix product, ``W^1/2`` folded into it),
        the tridiagonal sweeps (the widths ``W`` applied on the fly) and the backward
        transform (one product, ``W^-1/2`` folded in), written straight into ``out``. The
        mode coefficients are kept with the tridiagonal direction first, so the sweeps run
        across the modes (see core/tridiagonal.py). ``b`` and ``out`` may be strided views
        (a padded array's interior): the products read and write them in place. The
        intermediate lives in a buffer kept by the solver (fresh arrays of this size cost
        page faults: 900-1400 per step on the seed grid, 0.9-1.4 ms of system time)."""
        if self.mode == "both":
            bh = self.eig_y.forward(self.eig_x.forward(b).T).T
            xh = bh * self._inv_denom
            x = self.eig_y.backward(self.eig_x.backward(xh).T).T
            if out is None:
                return x
            out[...] = x
            return out
        if out is None:
            out = np.empty(b.shape)
        eig = self.eig_x if self.mode == "x" else self.eig_y
        xh = self._coefficients(b, eig)
        if self.mode == "x":
            np.matmul(eig.Q, xh.T, out=out)  # x = Q xh
        else:
            np.matmul(xh, eig.Q.T, out=out)  # x = xh Q^T
        return out

    def _coefficients(self, b: np.ndarray, eig: Eigen1D) -> np.ndarray:
        """The solution's mode coefficients ``xh`` (tridiagonal direction first), in the
        solver's buffer: the forward transform and the tridiagonal sweeps."""
        # coefficients, tridiagonal direction first: mode x: (Q^-1 b)^T = b^T Q^-T;
        # mode y: b Q^-T
        bh = self._work((b.shape[1], b.shape[0]) if self.mode == "x" else b.shape)
        np.matmul(b.T if self.mode == "x" else b, eig.Q_inv_T, out=bh)
        if self._null >= 0:
            col = bh[:, self._null]
            col -= np.dot(self._tri_w, col) / self._tri_w.sum()  # compatibility
        xh = tridiagonal.solve(self._inv, self._e, bh, out=bh, w=self._tri_w)
        if self._null >= 0:
            col = xh[:, self._null]
            col -= np.dot(self._tri_w, col) / self._tri_w.sum()  # zero-mean gauge
        return xh

    def solve_add(self, b: np.ndarray, target: np.ndarray) -> np.ndarray:
        """``target += x`` with ``(a I - c L) x = b`` (``target`` may be a strided view, e.g.
        the padded velocity's interior): the backward transform's product is added where it
        lands (``core.blas.gemm_add``, BLAS's ``beta = 1``): what ``target += solve(b)``
        gives (bitwise while the modes fit in one of BLAS's inner blocks, as on the seed
        grid; else to rounding), without its temporary and its pass over ``target``."""
        if self.mode == "both":
            target += self.solve(b)
            return target
        eig = self.eig_x if self.mode == "x" else self.eig_y
        xh = self._coefficients(b, eig)
        if self.mode == "x":
            gemm_add(eig.Q, xh.T, target)  # target += Q xh
        else:
            gemm_add(xh, eig.Q.T, target)  # target += xh Q^T
        return target

    def _work(self, shape):
        w = self._workspace
        if w is None or w.shape != shape:
            size = shape[0] * shape[1]
            if self._scratch is not None and self._scratch.size >= size:
                w = self._scratch[:size].reshape(shape)
            else:
                w = np.empty(shape)
            self._workspace = w
        return w


class SpluSolver(EllipticSolver):
    """Baseline: sparse LU (SuperLU) of the assembled operator, factorized once."""

    name = "splu"

    def __init__(self, op_x: Operator1D, op_y: Operator1D, a: float, c: float):
        super().__init__(op_x, op_y, a, c)
        import scipy.sparse.linalg as spla

        A = self.matrix().tolil()
        if self.singular:  # pin unknown 0; the gauge is restored after the solve
            A[0, :] = 0.0
            A[0, 0] = 1.0
        self._lu = spla.splu(A.tocsc())

    def solve(self, b: np.ndarray) -> np.ndarray:
        rhs = self.project(b).ravel().copy()
        if self.singular:
            rhs[0] = 0.0
        x = self._lu.solve(rhs).reshape(b.shape)
        return self.gauge(x)


class PyamgSolver(EllipticSolver):
    """Baseline: smoothed-aggregation AMG as a preconditioner of CG, to a given residual.

    Works on the symmetrized system ``Omega A`` (SPD up to sign), which is what AMG needs.
    """

    name = "pyamg"

    def __init__(self, op_x: Operator1D, op_y: Operator1D, a: float, c: float,
                 tol: float = 1e-10, maxiter: int = 500, strength_theta: float = 0.25):
        super().__init__(op_x, op_y, a, c)
        import pyamg

        area = self.area.ravel()
        self._area = area
        A = sp.diags(area) @ self.matrix()
        # a I - c L is SPD when a > 0 (c >= 0) or a = 0, c > 0; a = 0, c < 0 (the pressure
        # Poisson problem, c = -1) is negative definite: CG needs it negated
        self._sign = -1.0 if self.a == 0.0 and self.c < 0.0 else 1.0
        self._A = (self._sign * A).tocsr()
        self._A = 0.5 * (self._A + self._A.T)
        # the default strength threshold (0) stagnates or breaks CG on the seed grid, whose
        # couplings span ten decades; 0.25 converges (measured)
        self._ml = pyamg.smoothed_aggregation_solver(
            self._A, symmetry="symmetric", strength=("symmetric", {"theta": strength_theta}))
        self.tol, self.maxiter = tol, maxiter
        self.last_iterations = 0
        self.converged = True

    def solve(self, b: np.ndarray) -> np.ndarray:
        rhs = self._sign * self._area * self.project(b).ravel()
        res: list[float] = []
        x = self._ml.solve(rhs, tol=self.tol, accel="cg", maxiter=self.maxiter, residuals=res)
        self.last_iterations = len(res)
        self.converged = bool(res) and res[-1] <= self.tol * max(res[0], 1e-300)
        if not self.converged:
            import warnings

            warnings.warn(f"pyamg did not reach tol={self.tol:g} in {self.maxiter} iterations "
                          f"(relative residual {res[-1] / max(res[0], 1e-300):.2e})",
                          RuntimeWarning, stacklevel=2)
        return self.gauge(x.reshape(b.shape))


def backward_error(A: sp.csr_matrix, x: np.ndarray, b: np.ndarray) -> float:
    """Normwise backward error ``||Ax-b||_inf / (||A||_inf ||x||_inf + ||b||_inf)``."""
    xf, bf = x.ravel(), b.ravel()
    r = A @ xf - bf
    normA = abs(A).sum(axis=1).max()
    return float(np.max(np.abs(r)) / (normA * np.max(np.abs(xf)) + np.max(np.abs(bf))))
