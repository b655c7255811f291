"""Manufactured solutions for the incompressible Navier-Stokes equations (MOOSE ``mms`` style).

Give a stream function ``psi(x, y, t)`` and a (kinematic) pressure ``p(x, y, t)`` as sympy
expressions; the velocity ``u = d psi/dy``, ``v = -d psi/dx`` is divergence-free by
construction, and the body force that makes ``(u, v, p)`` an exact solution is derived
symbolically::

    f = du/dt + (u . grad) u + grad p - nu lap u          (advection=True)
    f = du/dt + grad p - nu lap u                          (advection=False, Stokes)

with ``nu`` kept as a symbol. Every field is turned into a numpy function of
``(x, y, t, nu)`` by ``sympy.lambdify``; ``forcing(grid, nu)`` returns the callable
``forcing(t) -> (fu, fv)`` of padded arrays that ``core.fluid.FluidSolver`` expects
(``fu`` at x-faces, ``fv`` at y-faces, ghost entries included; the solver only uses the
unknowns).

    x, y, t = sympy.symbols("x y t")
    ms = from_stream_function(x * (1 - x**2)**2 * y**2 * (1 - y)**2 * sympy.cos(t),
                              sympy.cos(sympy.pi * x) * y, symbols=(x, y, t))
    u, v, p = ms.fields(grid, t=0.3)
    solver = FluidSolver(grid, nu, forcing=ms.forcing(grid, nu))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from core.grid import Grid

__all__ = ["ManufacturedSolution", "from_stream_function", "from_velocity"]


def _lambdify(expr: sp.Expr, args: tuple[sp.Symbol, ...]):
    f = sp.lambdify(args, expr, modules="numpy")

    def g(x, y, t, nu=0.0):
        x, y = np.asarray(x, float), np.asarray(y, float)
        shape = np.broadcast(x, y).shape
        return np.broadcast_to(np.asarray(f(x, y, t, nu), dtype=float), shape).copy()

    g.__doc__ = f"numpy function of (x, y, t, nu): {sp.sstr(expr)}"
    return g


@dataclass(frozen=True)
class ManufacturedSolution:
    """Symbolic fields and their numpy versions; all numpy functions take (x, y, t, nu)."""

    symbols: tuple[sp.Symbol, sp.Symbol, sp.Symbol, sp.Symbol]  # x, y, t, nu
    u_expr: sp.Expr
    v_expr: sp.Expr
    p_expr: sp.Expr
    fu_expr: sp.Expr
    fv_expr: sp.Expr
    advection: bool
    psi_expr: sp.Expr | None = None

    # numpy callables -----------------------------------------------------------------------
    def __post_init__(self) -> None:
        args = self.symbols
        for name in ("u", "v", "p", "fu", "fv"):
            object.__setattr__(self, f"_{name}", _lambdify(getattr(self, f"{name}_expr"), args))

    def u(self, x, y, t, nu=0.0) -> np.ndarray:
        return self._u(x, y, t, nu)

    def v(self, x, y, t, nu=0.0) -> np.ndarray:
        return self._v(x, y, t, nu)

    def p(self, x, y, t, nu=0.0) -> np.ndarray:
        return self._p(x, y, t, nu)

    def fu(self, x, y, t, nu) -> np.ndarray:
        return self._fu(x, y, t, nu)

    def fv(self, x, y, t, nu) -> np.ndarray:
        return self._fv(x, y, t, nu)

    # symbolic checks ---------------------------------------------------------------------
    def divergence(self) -> sp.Expr:
        """``du/dx + dv/dy``, simplified (zero for a stream-function solution)."""
        x, y = self.symbols[:2]
        return sp.simplify(sp.diff(self.u_expr, x) + sp.diff(self.v_expr, y))

    def residual(self) -> tuple[sp.Expr, sp.Expr]:
        """Momentum residual with the derived forcing (both zero by construction)."""
        fu, fv = _momentum(self.u_expr, self.v_expr, self.p_expr, self.symbols, self.advection)
        return sp.simplify(fu - self.fu_expr), sp.simplify(fv - self.fv_expr)

    # sampled on a padded MAC grid ------------------------------------------------------------
    def fields(self, grid: Grid, t: float, t_p: float | None = None, nu: float = 0.0):
        """Padded ``(u, v, p)`` at the staggered locations; ``p`` at ``t_p`` (default ``t``)."""
        xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
        xc, yc = grid.x.padded_centres(), grid.y.padded_centres()
        u = self.u(xf[:, None], yc[None, :], t, nu)
        v = self.v(xc[:, None], yf[None, :], t, nu)
        p = self.p(xc[:, None], yc[None, :], t if t_p is None else t_p, nu)
        return u, v, p

    def discrete_velocity(self, grid: Grid, t: float, nu: float = 0.0):
        """Padded ``(u, v)`` from ``psi`` at the cell corners (``u = (psi_N - psi_S)/dy``,
        ``v = -(psi_E - psi_W)/dx``): discretely divergence-free to round-off on any grid,
        face averages of the exact velocity (``O(h^2)`` from the point values)."""
        if self.psi_expr is None:
            raise ValueError("no stream function: build with from_stream_function")
        psi = _lambdify(self.psi_expr, self.symbols)
        xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
        q = psi(xf[:, None], yf[None, :], t, nu)
        u = (q[:, 1:] - q[:, :-1]) / grid.y.padded_widths()[None, :]
        v = -(q[1:, :] - q[:-1, :]) / grid.x.padded_widths()[:, None]
        return u, v

    def forcing(self, grid: Grid, nu: float):
        """``forcing(t) -> (fu, fv)``, padded arrays at the u and v locations."""
        xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
        xc, yc = grid.x.padded_centres(), grid.y.padded_centres()
        Xu, Yu = xf[:, None], yc[None, :]
        Xv, Yv = xc[:, None], yf[None, :]

        def f(t: float) -> tuple[np.ndarray, np.ndarray]:
            return self.fu(Xu, Yu, t, nu), self.fv(Xv, Yv, t, nu)

        return f

    def describe(self) -> dict[str, Any]:
        return {
            "psi": None if self.psi_expr is None else sp.sstr(self.psi_expr),
            "u": sp.sstr(self.u_expr),
            "v": sp.sstr(self.v_expr),
            "p": sp.sstr(self.p_expr),
            "advection": self.advection,
        }


def _momentum(u, v, p, symbols, advection):
    x, y, t, nu = symbols
    lap = lambda q: sp.diff(q, x, 2) + sp.diff(q, y, 2)  # noqa: E731
    fu = sp.diff(u, t) + sp.diff(p, x) - nu * lap(u)
    fv = sp.diff(v, t) + sp.diff(p, y) - nu * lap(v)
    if advection:
        fu += u * sp.diff(u, x) + v * sp.diff(u, y)
        fv += u * sp.diff(v, x) + v * sp.diff(v, y)
    return fu, fv


def _symbols(symbols):
    if symbols is None:
        x, y, t = sp.symbols("x y t", real=True)
    else:
        x, y, t = symbols
    return x, y, t, sp.Symbol("nu", positive=True)


def from_velocity(u: sp.Expr, v: sp.Expr, p: sp.Expr, symbols=None, advection: bool = True,
                  psi: sp.Expr | None = None) -> ManufacturedSolution:
    """Manufactured solution from a velocity and a pressure (``symbols = (x, y, t)``).

    The velocity should be divergence-free (check with ``.divergence()``); the forcing is
    that of the momentum equations only.
    """
    syms = _symbols(symbols)
    u, v, p = (sp.sympify(e) for e in (u, v, p))
    fu, fv = _momentum(u, v, p, syms, advection)
    return ManufacturedSolution(syms, u, v, p, fu, fv, advection, psi)


def from_stream_function(psi: sp.Expr, p: sp.Expr, symbols=None,
                         advection: bool = True) -> ManufacturedSolution:
    """Manufactured solution from a stream function (``u = psi_y``, ``v = -psi_x``)."""
    x, y, t, _ = _symbols(symbols)
    psi = sp.sympify(psi)
    u = sp.diff(psi, y)
    v = -sp.diff(psi, x)
    return from_velocity(u, v, p, (x, y, t), advection, psi)
