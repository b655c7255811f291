"""A step whose predictor sees the pressure the step ends with (``[run] pressure_coupling =
"converged"``).

Why. The fractional step (``core.fluid``) uses the previous step's pressure in its
predictor, and the immersed boundary (``core.ibm``) blends the body's velocity into the
predicted field before the projection. Near a wall, what keeps the body impermeable is the
pressure that the incremental projection has built up inside the disc and at its rim: each
step the forcing and the projection undo part of each other, like alternating projections,
and the pressure there moves only part of the way to its equilibrium (about 6 % a step on a
disc 2 cells from the wall, whatever the time step; a non-incremental projection, which
forgets it, leaves the disc leaking ten times the squeeze flow). A body at rest reaches the
equilibrium after many steps (``core.steady`` jumps to it by GMRES); a moving one carries
a lag of a number of steps, not of a time: its film force is the force at rest some 7-10
steps earlier, so it converges only like ``body_cfl^0.5-0.7`` (scenes/README.md,
"pressure_coupling").

What. With the geometry of the step fixed (the body's predicted position and velocity), one
step from ``u^n`` is an affine map of the pressure ``q`` its predictor uses: ``q -> p_out(q)``
(the momentum, forcing and projection are all linear in it). The converged step is its fixed
point ``q = p_out(q)``, found by GMRES on ``(I - A) q = b`` with ``A q = p_out(q) - p_out(0)``,
each product one step of the very same solver from the same ``u^n`` (the construction of
``core.steady``, applied to one step's pressure instead of the whole state). The start is
the previous pressure (GMRES's first product is the ordinary step), and nothing else is
kept between steps, so a restarted run continues bit for bit. The returned state is one
last step with the converged pressure, so the immersed boundary's force (the hook's)
belongs to it.

Cost: one fluid step per GMRES iteration (25 on average at ``rtol = 1e-4`` on a disc
approaching the wall on 15 cells per diameter); meant for coarse grids.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse.linalg as spla

from core.fluid import FluidSolver, FluidState

RESTART = 40  # GMRES cycle length (the products of a step's pressure converge well within)
MAX_PRODUCTS = 400  # at most this many steps a step (then the step goes on, unconverged)


def _restore(target: FluidState, source: FluidState) -> None:
    target.u[...] = source.u
    target.v[...] = source.v
    target.p[...] = source.p
    target.t, target.step, target.dt_prev = source.t, source.step, source.dt_prev
    target.adv_u = None if source.adv_u is None else source.adv_u.copy()
    target.adv_v = None if source.adv_v is None else source.adv_v.copy()


def converged_step(fluid: FluidSolver, s: FluidState, dt: float,
                   hook: Callable | None, rtol: float = 1e-4) -> dict:
    """Advance ``s`` in place by ``dt`` with the predictor's pressure converged to the
    step's own (see the module docstring); returns ``{"products", "converged",
    "relative_residual"}`` (``products``: fluid steps taken, the last one included)."""
    start = s.copy()
    work = start.copy()
    sp = fluid.sp
    shape = s.p[sp].shape

    def p_out(q: np.ndarray) -> np.ndarray:
        _restore(work, start)
        work.p[sp] = q.reshape(shape)
        fluid.fill(work)
        fluid.step(work, dt, hook)
        return work.p[sp].ravel().copy()

    b = p_out(np.zeros(start.p[sp].size))
    count = [1]

    def matvec(q):
        count[0] += 1
        return q - (p_out(q) - b)

    n = b.size
    A = spla.LinearOperator((n, n), matvec=matvec, dtype=float)
    res: list[float] = []
    q, info = spla.gmres(A, b, x0=start.p[sp].ravel().copy(), rtol=rtol, atol=0.0,
                         restart=RESTART, maxiter=-(-MAX_PRODUCTS // RESTART),
                         callback=res.append, callback_type="pr_norm")
    # the state (and the hook's force) of one step with the converged pressure
    _restore(s, start)
    s.p[sp] = q.reshape(shape)
    fluid.fill(s)
    fluid.step(s, dt, hook)
    return {"products": count[0] + 1, "converged": info == 0,
            "relative_residual": float(res[-1]) if res else 0.0}
