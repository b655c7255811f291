"""Steady states of linear (Stokes) problems with a frozen geometry.

With no advection and a body that does not move, one fractional step is an affine map of
the state, ``x -> A x + b`` (velocity unknowns and pressure). Its fixed point is the steady
discrete solution, reached by plain stepping at the slow rate of the pressure-correction
iteration; GMRES on ``(I - A) x = b`` reaches it in far fewer steps, each matrix-vector
product being one step of the very same solver.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse.linalg as spla

from core.fluid import FluidSolver, FluidState


def _pack(fs: FluidSolver, s: FluidState) -> np.ndarray:
    return np.concatenate([s.u[fs.su].ravel(), s.v[fs.sv].ravel(), s.p[fs.sp].ravel()])


def _unpack(fs: FluidSolver, x: np.ndarray, s: FluidState) -> FluidState:
    nu_ = s.u[fs.su].size
    nv_ = s.v[fs.sv].size
    s.u[fs.su] = x[:nu_].reshape(s.u[fs.su].shape)
    s.v[fs.sv] = x[nu_:nu_ + nv_].reshape(s.v[fs.sv].shape)
    s.p[fs.sp] = x[nu_ + nv_:].reshape(s.p[fs.sp].shape)
    fs.fill(s)
    return s


def steady_stokes(fs: FluidSolver, dt: float, hook: Callable | None = None,
                  state: FluidState | None = None, rtol: float = 1e-9,
                  maxiter: int = 4000, restart: int = 1000) -> tuple[FluidState, dict]:
    """Fixed point of ``fs.step(., dt, hook)`` (Stokes solver, frozen geometry).

    At most ``maxiter`` GMRES iterations in all (cycles of ``restart``: restarting early
    costs several times more iterations here, 1528 at 300 against 345 unrestarted for the
    Jeffrey-Onishi problem at d/a = 1.1; memory is ``restart`` state vectors). The returned
    info says whether ``rtol`` was reached (``converged``) and how far it got.
    """
    if fs.advection:
        raise ValueError("steady_stokes needs a Stokes solver (advection=False)")
    s = state.copy() if state is not None else FluidState.zeros(fs.grid)
    work = FluidState.zeros(fs.grid)

    def step(x: np.ndarray) -> np.ndarray:
        _unpack(fs, x, work)
        work.t, work.step, work.adv_u, work.adv_v, work.dt_prev = 0.0, 0, None, None, None
        fs.step(work, dt, hook)
        return _pack(fs, work)

    x0 = _pack(fs, s)
    b = step(np.zeros_like(x0))
    n = x0.size
    count = {"steps": 1}

    def matvec(x):
        count["steps"] += 1
        return x - (step(x) - b)

    A = spla.LinearOperator((n, n), matvec=matvec, dtype=float)
    res: list[float] = []
    restart = max(1, min(restart, maxiter))
    cycles = -(-maxiter // restart)  # scipy's maxiter counts restart cycles
    x, info = spla.gmres(A, b, x0=x0, rtol=rtol, atol=0.0, restart=restart,
                         maxiter=cycles, callback=res.append, callback_type="pr_norm")
    _unpack(fs, x, s)
    # one plain step from the fixed point leaves the hook's outputs (forces) consistent
    final = step(x)
    change = float(np.max(np.abs(final - x)) / max(np.max(np.abs(x)), 1e-300))
    _unpack(fs, final, s)
    return s, {"gmres_info": int(info), "converged": info == 0,
               "steps": count["steps"] + 1, "iterations": len(res),
               "relative_residual": float(res[-1]) if res else 0.0,
               "fixed_point_change": change}
