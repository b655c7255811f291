"""Taylor-Green vortex: exact fields sampled on a padded MAC grid, and the grids it runs on.

Exact solution of the 2D incompressible Navier-Stokes equations (Taylor & Green 1937), with
kinematic pressure (density 1)::

    u = -cos(kx) sin(ky) F(t),   v = sin(kx) cos(ky) F(t),   F(t) = exp(-2 nu k^2 t)
    p = -(1/4) (cos 2kx + cos 2ky) F(t)^2

The lines ``kx = pi/2 + n pi`` and ``ky = pi/2 + n pi`` are exact symmetry planes (zero
normal velocity, zero normal derivative of the tangential velocity), so the same solution
runs on the periodic box ``[0, 2pi/k]^2`` and on the symmetry box ``[pi/2k, 3pi/2k]^2``.

The fields are sampled at the staggered locations of the padded storage of ``core.grid``
(``u`` at x-faces x y-centres, ``v`` at x-centres x y-faces, ``p`` at centres); ghost values
are left to ``Boundaries.fill_*``. Errors are measured on the unknowns only
(``Boundaries.u_slices()`` etc.), so the boundary faces that carry data do not count.

Shared by ``verification/cases/taylor_green_space.py``, ``taylor_green_time.py``, the tests
and the benchmarks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.boundaries import Boundaries
from core.fluid import FluidSolver, FluidState
from core.grid import Axis, Grid

__all__ = [
    "TaylorGreen",
    "mapped_axis",
    "periodic_box",
    "pressure_error",
    "symmetry_box",
    "run",
    "velocity_error",
]


@dataclass(frozen=True)
class TaylorGreen:
    """The exact vortex with wavenumber ``k`` and kinematic viscosity ``nu``."""

    nu: float
    k: float = 1.0

    def decay(self, t: float) -> float:
        """Velocity amplitude ``F(t) = exp(-2 nu k^2 t)``."""
        return float(np.exp(-2.0 * self.nu * self.k**2 * t))

    def u(self, x, y, t):
        return -np.cos(self.k * x) * np.sin(self.k * y) * self.decay(t)

    def v(self, x, y, t):
        return np.sin(self.k * x) * np.cos(self.k * y) * self.decay(t)

    def p(self, x, y, t):
        return -0.25 * (np.cos(2 * self.k * x) + np.cos(2 * self.k * y)) * self.decay(t) ** 2

    def psi(self, x, y, t):
        """Stream function, ``u = d psi/dy``, ``v = -d psi/dx``."""
        return np.cos(self.k * x) * np.cos(self.k * y) * self.decay(t) / self.k

    # --- sampled on a padded grid ---------------------------------------------------------
    def fields(self, grid: Grid, t: float, t_p: float | None = None):
        """Padded ``(u, v, p)``; ``p`` at time ``t_p`` (default ``t``)."""
        xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
        xc, yc = grid.x.padded_centres(), grid.y.padded_centres()
        u = self.u(xf[:, None], yc[None, :], t)
        v = self.v(xc[:, None], yf[None, :], t)
        p = self.p(xc[:, None], yc[None, :], t if t_p is None else t_p)
        return u, v, p

    def discrete_velocity(self, grid: Grid, t: float):
        """Padded ``(u, v)`` from the stream function sampled at the cell corners:
        ``u = (psi_N - psi_S) / dy``, ``v = -(psi_E - psi_W) / dx``.

        Discretely divergence-free to round-off on any grid (the point samples of
        ``fields`` are not on a stretched grid: their discrete divergence is ``O(h^2)``).
        Each value is the face average of the exact velocity, ``O(h^2)`` from the point
        value.
        """
        xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
        psi = self.psi(xf[:, None], yf[None, :], t)
        u = (psi[:, 1:] - psi[:, :-1]) / grid.y.padded_widths()[None, :]
        v = -(psi[1:, :] - psi[:-1, :]) / grid.x.padded_widths()[:, None]
        return u, v

    def state(self, grid: Grid, t: float, dt: float, boundaries: Boundaries,
              init: str = "stream") -> FluidState:
        """Initial state at ``t`` for a step ``dt``.

        The stepper's pressure lives at ``t - dt/2`` (it is ``p^(n-1/2)``), so it is set to
        the exact ``p(t - dt/2)``. ``init="stream"`` (default) takes the discretely
        divergence-free velocity of ``discrete_velocity``; ``init="point"`` the point
        samples, whose ``O(h^2)`` discrete divergence on a stretched grid the first
        projection removes, but which leaves an ``O(dt h^2)`` error through the AB2 history
        of the advection term (first order in ``dt`` at a fixed grid; see the
        ``taylor-green-time`` case).
        """
        u, v, p = self.fields(grid, t, t - 0.5 * dt)
        if init == "stream":
            u, v = self.discrete_velocity(grid, t)
        elif init != "point":
            raise ValueError(f"init must be 'stream' or 'point' (got {init!r})")
        s = FluidState(u, v, p, t=t)
        boundaries.fill_u(s.u)
        boundaries.fill_v(s.v)
        boundaries.fill_p(s.p)
        return s


# --- grids ------------------------------------------------------------------------------


def mapped_axis(lo: float, hi: float, n: int, beta: float = 0.0, bc_lo: str = "wall",
                bc_hi: str = "wall") -> Axis:
    """``n`` cells with faces at ``x(s) = lo + L (s + beta sin(2 pi s) / (2 pi))``.

    A smooth mapping of the uniform ``s`` grid: the width varies as ``1 + beta cos(2 pi s)``,
    so the largest/smallest width is ``(1+beta)/(1-beta)`` across the axis while the ratio
    of neighbouring widths tends to 1 as ``O(1/n)`` (second order is preserved). The mapping
    is periodic-smooth, so it is valid for a periodic axis too. Needs ``|beta| < 1``.
    """
    if not abs(beta) < 1.0:
        raise ValueError(f"mapping parameter |beta| must be < 1 (got {beta})")
    s = np.linspace(0.0, 1.0, n + 1)
    f = lo + (hi - lo) * (s + beta * np.sin(2.0 * np.pi * s) / (2.0 * np.pi))
    f[0], f[-1] = lo, hi
    return Axis(f, bc_lo, bc_hi)


def periodic_box(n: int, k: float = 1.0, beta: float = 0.0) -> Grid:
    """``n x n`` cells on the periodic box ``[0, 2 pi / k]^2`` (mapped if ``beta != 0``)."""
    L = 2.0 * np.pi / k
    ax = mapped_axis(0.0, L, n, beta, "periodic", "periodic")
    ay = mapped_axis(0.0, L, n, -beta, "periodic", "periodic")
    return Grid(ax, ay)


def symmetry_box(n: int, k: float = 1.0, beta: float = 0.0) -> Grid:
    """``n x n`` cells on ``[pi/2k, 3 pi/2k]^2`` with symmetry planes on all four sides.

    With ``beta != 0`` the x axis uses the mapping with ``beta`` and the y axis with
    ``-beta`` (fine cells at opposite places in the two directions).
    """
    lo, hi = 0.5 * np.pi / k, 1.5 * np.pi / k
    ax = mapped_axis(lo, hi, n, beta, "symmetry", "symmetry")
    ay = mapped_axis(lo, hi, n, -beta, "symmetry", "symmetry")
    return Grid(ax, ay)


# --- running and measuring ----------------------------------------------------------------


def velocity_error(tg: TaylorGreen, solver: FluidSolver, s: FluidState) -> float:
    """Max norm of the velocity error on the unknowns, both components."""
    u, v, _ = tg.fields(solver.grid, s.t)
    su, sv = solver.su, solver.sv
    return float(max(np.max(np.abs(s.u[su] - u[su])), np.max(np.abs(s.v[sv] - v[sv]))))


def pressure_error(tg: TaylorGreen, solver: FluidSolver, s: FluidState) -> float:
    """Max norm of the pressure error at ``t - dt/2`` after removing the area-weighted means."""
    _, _, p = tg.fields(solver.grid, s.t, s.t - 0.5 * s.dt_prev)
    A = solver.grid.cell_areas()
    e = s.p[solver.sp] - p[solver.sp]
    e = e - np.sum(A * e) / np.sum(A)
    return float(np.max(np.abs(e)))


def run(tg: TaylorGreen, grid: Grid, dt: float, t_end: float, advection: bool = True,
        solver: FluidSolver | None = None, init: str = "stream"
        ) -> tuple[FluidSolver, FluidState]:
    """Integrate from the exact state at ``t = 0`` to ``t_end`` (``t_end/dt`` steps,
    which must be an integer to within 1e-9)."""
    nsteps = int(round(t_end / dt))
    if abs(nsteps * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError(f"t_end={t_end} is not a multiple of dt={dt}")
    if solver is None:
        solver = FluidSolver(grid, tg.nu, Boundaries(grid), advection=advection)
    s = tg.state(grid, 0.0, dt, solver.B, init)
    for _ in range(nsteps):
        solver.step(s, dt)
    return solver, s
