"""Incompressible Navier-Stokes (or Stokes) by a fractional-step projection.

One step from ``t`` to ``t + dt`` (kinematic pressure ``p`` = pressure / density):

1. predictor, in delta form ``du = u* - u^n``::

       (I - theta nu dt L0) du = dt [ -AB2(N) - G p^(n-1/2) + nu L u^n + f^(n+1/2) ]

   Adams-Bashforth 2 for the advection ``N`` (variable-step coefficients, Euler on the
   first step), Crank-Nicolson (``theta = 1/2``; ``theta = 1``, backward Euler, damps every
   mode and is used to march Stokes problems to a steady state) for viscosity (``L0``: the
   Laplacian with homogeneous data; the wall data enters through ``L u^n``). Solved by fast
   diagonalization (``viscous_solve="exact"``), or with the operator replaced by its
   approximate factorization ``(I - theta nu dt Lx)(I - theta nu dt Ly)``
   (``viscous_solve="factorized"``, Kim & Moin 1985, ``core/factorized.py``): two O(N)
   tridiagonal sweeps instead of two dense transforms, the splitting error ``(theta nu
   dt)^2 Lx Ly du`` being O(dt^3) a step since ``du = O(dt)``.
2. an optional hook (the immersed boundary) modifies ``u*`` in place;
3. projection: ``L phi = D u* / dt``, ``u^(n+1) = u* - dt G phi`` and the rotational
   pressure update ``p^(n+1/2) = p^(n-1/2) + phi - theta nu D u*`` (Brown, Cortez & Minion,
   J. Comput. Phys. 2001; ``theta nu`` in general), which keeps the pressure free of the
   splitting's boundary layer.

A Stokes solver (``advection=False``) skips step 1's advection entirely.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from core import fused
from core import operators as ops
from core.boundaries import Boundaries
from core.elliptic import FastDiagonalization
from core.factorized import ApproximateFactorization
from core.grid import Grid

Forcing = Callable[[float], tuple[np.ndarray, np.ndarray]]
Hook = Callable[[np.ndarray, np.ndarray, float, float], None]
# the predictor's Helmholtz solvers, by ``viscous_solve``
VISCOUS_SOLVERS = {"exact": FastDiagonalization, "factorized": ApproximateFactorization}


@dataclass
class FluidState:
    """Padded velocity and (kinematic) pressure, and the AB2 history."""

    u: np.ndarray
    v: np.ndarray
    p: np.ndarray
    t: float = 0.0
    step: int = 0
    adv_u: np.ndarray | None = None  # advection at the previous step (AB2)
    adv_v: np.ndarray | None = None
    dt_prev: float | None = None

    @staticmethod
    def zeros(grid: Grid) -> FluidState:
        return FluidState(np.zeros(grid.shape_u), np.zeros(grid.shape_v), np.zeros(grid.shape_p))

    def copy(self) -> FluidState:
        c = lambda a: None if a is None else a.copy()  # noqa: E731
        return FluidState(self.u.copy(), self.v.copy(), self.p.copy(), self.t, self.step,
                          c(self.adv_u), c(self.adv_v), self.dt_prev)

    def arrays(self) -> dict[str, np.ndarray]:
        d = {"u": self.u, "v": self.v, "p": self.p,
             "t": np.array(self.t), "step": np.array(self.step)}
        if self.adv_u is not None:
            d.update(adv_u=self.adv_u, adv_v=self.adv_v, dt_prev=np.array(self.dt_prev))
        return d

    @staticmethod
    def from_arrays(d) -> FluidState:
        has = "adv_u" in d
        return FluidState(np.array(d["u"]), np.array(d["v"]), np.array(d["p"]),
                          float(d["t"]), int(d["step"]),
                          np.array(d["adv_u"]) if has else None,
                          np.array(d["adv_v"]) if has else None,
                          float(d["dt_prev"]) if has else None)


@dataclass
class StepTimings:
    """CPU time spent per part of the step (seconds, accumulated).

    ``elliptic``: the three elliptic solves (two viscous, one pressure; the exact viscous
    solves add ``du`` to ``u`` in their last product);
    ``explicit``: the predictor's right-hand side, advection included (one fused kernel per
    component), and the update (factorized solves only) and boundary fills around the
    predictor solve; ``hook``:
    the immersed boundary; ``projection_other``: divergence, correction, pressure update
    and fills."""

    elliptic: float = 0.0
    explicit: float = 0.0
    hook: float = 0.0
    projection_other: float = 0.0
    n_solves: int = 0
    n_steps: int = 0
    extra: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, float]:
        d = {k: getattr(self, k) for k in ("elliptic", "explicit", "hook",
                                           "projection_other", "n_solves", "n_steps")}
        d.update(self.extra)
        return d


class FluidSolver:
    def __init__(self, grid: Grid, nu: float, boundaries: Boundaries | None = None,
                 advection: bool = True, forcing: Forcing | None = None,
                 timed: bool = False, theta: float = 0.5, viscous_solve: str = "exact"):
        if not (nu > 0 and np.isfinite(nu)):
            raise ValueError(f"kinematic viscosity must be finite and > 0 (got {nu})")
        self.grid = grid
        self.nu = float(nu)
        self.B = boundaries or Boundaries(grid)
        self.advection = advection
        self.forcing = forcing
        if not 0.5 <= theta <= 1.0:
            raise ValueError(f"theta must be in [0.5, 1] (got {theta})")
        self.theta = float(theta)  # 0.5: Crank-Nicolson; 1: backward Euler (steady marching)
        if viscous_solve not in VISCOUS_SOLVERS:
            raise ValueError(f"viscous_solve must be one of {', '.join(VISCOUS_SOLVERS)} "
                             f"(got {viscous_solve!r})")
        self.viscous_solve = viscous_solve
        self.geom = grid.geometry()
        self.su, self.sv, self.sp = self.B.u_slices(), self.B.v_slices(), self.B.p_slices()
        self._dt_helmholtz: float | None = None
        # the three solves run one after the other: one intermediate buffer serves them all
        ops3 = (self.B.u_operators(), self.B.v_operators(), self.B.p_operators())
        scratch = np.empty(max(ox.m * oy.m for ox, oy in ops3))
        helmholtz = VISCOUS_SOLVERS[viscous_solve]
        self.helm_u = helmholtz(*ops3[0], 1.0, 0.0, scratch=scratch)
        self.helm_v = helmholtz(*ops3[1], 1.0, 0.0, scratch=scratch)
        self.poisson = FastDiagonalization(*ops3[2], 0.0, -1.0, scratch=scratch)
        self.timings = StepTimings() if timed else None
        # scratch of one step: the predictor's right-hand sides, then (once the viscous
        # solves have read them) the projection's D u*/dt and phi in the same memory: the
        # step's arrays take 12.6 MB on the seed grid instead of 17.2 (on the 2-core AMD
        # EPYC VM the copy bandwidth halves beyond about 16 MB; the step itself got 0-2 %
        # faster, within the machine's noise)
        self._rhs = fused.PredictorRHS(self.geom)
        self._rhs_u, self._rhs_v = np.zeros(grid.shape_u), np.zeros(grid.shape_v)
        n_p = int(np.prod(grid.shape_p))
        self._div = self._rhs_u.reshape(-1)[:n_p].reshape(grid.shape_p)
        self._phi = self._rhs_v.reshape(-1)[:n_p].reshape(grid.shape_p)
        shape = lambda s: (s[0].stop - s[0].start, s[1].stop - s[1].start)  # noqa: E731
        # the exact solvers add du to u themselves; the factorized ones need du's buffers
        self._solve_add = hasattr(self.helm_u, "solve_add")
        self._du, self._dv = ((None, None) if self._solve_add else
                              (np.empty(shape(self.su)), np.empty(shape(self.sv))))

    # --- pieces ----------------------------------------------------------------------------
    def _advection_buffers(self, s: FluidState) -> tuple[np.ndarray, np.ndarray]:
        """Arrays for this step's advection: the state's own history arrays, overwritten in
        place (the kernels read ``N^(n-1)`` at a point before they write ``N^n`` there; a
        fresh pair each step cost their page faults and zeroing, about 0.3 ms of a 10 ms
        step on the seed grid, and a second pair 2.3 MB of the step's working set). So
        after a step ``s.adv_u`` holds the new advection: a caller that wants the old one
        keeps a copy (``FluidState.copy``, as the converged coupling does). Zero arrays on
        the first step (the kernels write interiors only: the ghosts stay zero)."""
        if s.adv_u is None or s.adv_u.shape != s.u.shape or s.adv_v.shape != s.v.shape:
            return np.zeros(s.u.shape), np.zeros(s.v.shape)
        return s.adv_u, s.adv_v


    def _set_dt(self, dt: float) -> None:
        if dt != self._dt_helmholtz:
            c = self.theta * self.nu * dt
            self.helm_u.set_coefficients(1.0, c)
            self.helm_v.set_coefficients(1.0, c)
            self._dt_helmholtz = dt

    def fill(self, s: FluidState) -> None:
        self.B.fill_u(s.u)
        self.B.fill_v(s.v)
        self.B.fill_p(s.p)

    def divergence(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        g = self.geom
        return ops.divergence(u, v, g["dxc"], g["dyc"])

    def advection_terms(self, u, v):
        g = self.geom
        a = (g["dxc"], g["dxf"], g["dyc"], g["dyf"])
        return ops.advection_u(u, v, *a), ops.advection_v(u, v, *a)

    def max_cfl(self, s: FluidState, dt: float) -> float:
        """Advective Courant number ``max(|u| dt/dx + |v| dt/dy)`` over cells."""
        return dt * ops.max_cfl_rate(s.u, s.v, self.geom["dxc"], self.geom["dyc"])

    # --- one step --------------------------------------------------------------------------
    def step(self, s: FluidState, dt: float, hook: Hook | None = None) -> FluidState:
        """Advance ``s`` in place by ``dt``; ``hook(u*, v*, t_new, dt)`` may force u*."""
        import time

        # CPU time: on a shared machine wall time mostly measures the other jobs
        clock = time.process_time
        T = self.timings
        g = self.geom
        su, sv, sp = self.su, self.sv, self.sp
        t0 = clock()
        self._set_dt(dt)
        self.fill(s)
        # predictor right-hand side, advection (AB2) included: one fused pass per component
        advect = self.advection
        if not advect:
            ca = cb = 0.0
        elif s.adv_u is None:
            ca, cb = 1.0, 0.0  # Euler on the first step
        else:
            w = dt / s.dt_prev
            ca, cb = 1.0 + 0.5 * w, 0.5 * w
        # the new advection (kept for the next step's AB2); without advection the kernel
        # never writes it, and any array of the shape stands in
        adv_u, adv_v = self._advection_buffers(s) if advect else (self._rhs_u, self._rhs_v)
        rhs_u, rhs_v = self._rhs_u, self._rhs_v
        self._rhs.u(s.u, s.v, s.p, s.adv_u, self.nu, ca, cb, dt, advect, adv_u, rhs_u)
        self._rhs.v(s.u, s.v, s.p, s.adv_v, self.nu, ca, cb, dt, advect, adv_v, rhs_v)
        if advect:
            s.adv_u, s.adv_v = adv_u, adv_v
        t1 = clock()
        if self.forcing is not None:
            fu, fv = self.forcing(s.t + 0.5 * dt)
            rhs_u += dt * fu
            rhs_v += dt * fv
        t3 = clock()  # the elliptic timers hold the solves alone
        if self._solve_add:  # u* = u^n + du, the add inside the solve's last product
            self.helm_u.solve_add(rhs_u[su], s.u[su])
            self.helm_v.solve_add(rhs_v[sv], s.v[sv])
            t4 = clock()
        else:
            du = self.helm_u.solve(rhs_u[su], out=self._du)
            dv = self.helm_v.solve(rhs_v[sv], out=self._dv)
            t4 = clock()
            s.u[su] += du
            s.v[sv] += dv
        self.B.fill_u(s.u)
        self.B.fill_v(s.v)
        t4a = clock()
        if hook is not None:
            hook(s.u, s.v, s.t + dt, dt)
            self.B.fill_u(s.u)
            self.B.fill_v(s.v)
        t5 = clock()
        div_dt = fused.divergence_scaled(s.u, s.v, g["dxc"], g["dyc"], 1.0 / dt, self._div)
        phi = self._phi
        t6 = clock()
        self.poisson.solve(div_dt[sp], out=phi[sp])
        t7 = clock()
        self.B.fill_p(phi)
        # p += phi - theta nu D u*  (= theta nu dt (D u* / dt))
        fused.project(s.u, s.v, s.p, phi, div_dt, dt, self.theta * self.nu * dt, g["dxf"],
                      g["dyf"], su, sv, sp)
        self.B.fill_u(s.u)
        self.B.fill_v(s.v)
        self.B.fill_p(s.p)
        s.t += dt
        s.step += 1
        s.dt_prev = dt
        if T is not None:
            t8 = clock()
            T.explicit += (t1 - t0) + (t3 - t1) + (t4a - t4)
            T.elliptic += (t4 - t3) + (t7 - t6)
            T.hook += t5 - t4a
            T.projection_other += (t6 - t5) + (t8 - t7)
            T.n_solves += 3
            T.n_steps += 1
        return s
