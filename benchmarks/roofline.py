"""The bound of one time step on this machine: what the step's work costs at least.

A step (``core.simulation.Simulation.step``) does two kinds of work whose best speed this
machine can measure directly:

- **dense products**: each fast-diagonalization solve (``core.elliptic``) is two matrix
  products, ``(n x m) (m x m)`` forward and ``(m x m) (m x n)`` backward (``m`` the modes of
  the diagonalized direction, ``n`` the other direction's unknowns); three solves a step
  (two viscous Helmholtz problems and the pressure Poisson problem; one, the pressure's,
  when the viscous solves are factorized). Their bound is the
  time of those products at their shapes, on contiguous operands in the same process
  (the minimum over repetitions: the machine's best, with the core's one BLAS thread);
- **memory traffic**: every other part streams whole arrays. Its bound is the number of
  array passes (one read or one write of one array) the part needs, at the machine's
  copy bandwidth measured on a working set the size of the step's own (its arrays do not
  all fit in the caches together: the copy cycles through that many bytes, so the rate is
  the one the step can get, not an L1 rate).

The passes per part, each array counted once per part for reading and once for writing
(a part that reads an array twice, or writes an intermediate it could have kept in
registers, is charged one pass: the bound is what a perfectly fused part would need):

=====================  =========================================================================
part                   arrays (R: read, W: written)
=====================  =========================================================================
``explicit``           R u, v, p, N_u^(n-1), N_v^(n-1); W N_u, N_v, rhs_u, rhs_v (the exact
                       viscous solves add du to u themselves); with the factorized ones also
                       R du, dv and W u, v
``elliptic``           the six products, plus per solve the tridiagonal sweeps: R and W the
                       mode coefficients, R the factor ``1/d'``; the two viscous solves' last
                       products R u and v (they add du to them: BLAS's ``beta = 1``); with
                       ``[run] viscous_solve = "factorized"`` (``core/factorized.py``) a
                       viscous solve has no product: R the right-hand side, R and W the x
                       sweep's result, R and W the solution (its factors are one line each:
                       nothing)
``projection_other``   R u, v, p, phi, D u*/dt; W D u*/dt, u, v, p
``hook`` (IBM)         on its box (per component): R and W the velocity, R the solid
                       fractions and target, W the correction and forcing; the band matrix
                       R and W twice (assembly, factorization); the banded Cholesky's
                       ``n kd^2`` flops at the products' flop rate
``body_and_driver``    R u, v, p (the CFL rate and the finite check)
=====================  =========================================================================

The fractions' exact areas (a few transcendental functions per cell near the disc) and the
body's and contact's O(1) work are charged nothing: the bound is a lower bound, and the
ratio ``step / bound`` can only overstate how close the step is. See
``test_bench_roofline.py`` for how the step is timed against it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

PARTS = ("elliptic", "explicit", "hook", "projection_other", "body_and_driver")


def best_cpu_time(fn: Callable[[], object], repeats: int = 15) -> float:
    """The smallest CPU time of ``repeats`` calls (after one warm-up call), in seconds."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return float(best)


def product_time(n: int, m: int, repeats: int = 15) -> tuple[float, float]:
    """CPU time of the forward ``(n x m)(m x m)`` and backward ``(m x m)(m x n)`` products."""
    rng = np.random.default_rng(0)
    a, q = rng.standard_normal((n, m)), rng.standard_normal((m, m))
    out_f, at, out_b = np.empty((n, m)), np.ascontiguousarray(a.T), np.empty((m, n))
    fwd = best_cpu_time(lambda: np.matmul(a, q, out=out_f), repeats)
    bwd = best_cpu_time(lambda: np.matmul(q, at, out=out_b), repeats)
    return fwd, bwd


def pass_time_per_byte(working_set_bytes: int, array_bytes: int, repeats: int = 7) -> float:
    """Seconds per byte of one array pass (a read or a write) at the machine's copy
    bandwidth over a working set of ``working_set_bytes`` (arrays of ``array_bytes``)."""
    n = max(1, array_bytes // 8)
    k = max(2, int(np.ceil(working_set_bytes / array_bytes)))
    arrays = [np.full(n, float(i)) for i in range(k)]
    cycles = 3

    def sweep():
        for _ in range(cycles):
            for i in range(k):
                np.copyto(arrays[(i + 1) % k], arrays[i])

    t = best_cpu_time(sweep, repeats)
    return t / (cycles * k * 2 * n * 8)  # each copy: one read and one write pass


def _nbytes(*arrays) -> int:
    """Bytes of the distinct buffers among ``arrays`` (views of one buffer count once)."""
    seen: dict[int, int] = {}
    for a in arrays:
        if a is None:
            continue
        base = a
        while base.base is not None:
            base = base.base
        seen[id(base)] = base.nbytes
    return int(sum(seen.values()))


def working_set_bytes(sim) -> int:
    """The bytes of the grid-sized arrays a step touches (state, scratch, solvers)."""
    fl, s = sim.fluid, sim.state
    arrays = [s.u, s.v, s.p, s.adv_u, s.adv_v,  # AB2's history, overwritten in place
              fl._rhs_u, fl._rhs_v, fl._du, fl._dv, fl._div, fl._phi]
    for so in (fl.helm_u, fl.helm_v, fl.poisson):
        arrays += [getattr(so, "_inv", None), getattr(so, "_workspace", None),
                   getattr(so, "_tmp", None)]
    return _nbytes(*arrays)


@dataclass
class StepBound:
    """Seconds per part, and what they were made of."""

    parts: dict[str, float]
    products_s: float  # the six dense products alone
    pass_s_per_byte: float
    flop_rate: float  # the products' flop rate (flop/s)
    traffic_bytes: dict[str, int] = field(default_factory=dict)
    box_flops: float = 0.0

    @property
    def total(self) -> float:
        return float(sum(self.parts.values()))


def _solver_shape(so) -> tuple[int, int]:
    """(n, m): the tridiagonal direction's unknowns and the modes."""
    return int(so._inv.shape[0]), int(so._inv.shape[1])


def ibm_work(sim) -> tuple[int, float]:
    """(bytes, flops) of one step of the implicit forcing on its boxes (see the table)."""
    nbytes, flops = 0, 0.0
    for bs in sim.ibm._box_solvers.values():
        n = int(np.prod(bs.shape))
        kd = min(min(bs.shape), n - 1)
        nbytes += 6 * n * 8 + 4 * (kd + 1) * n * 8
        flops += n * kd * kd + 4.0 * n * kd  # dpbtrf + dpbtrs
    return nbytes, flops


def step_bound(sim, repeats: int = 15) -> StepBound:
    """The bound of one step of ``sim`` (a warmed-up ``Simulation`` with a fluid)."""
    fl, s = sim.fluid, sim.state
    products, flops = 0.0, 0.0
    sweep_bytes = 0
    for so in (fl.helm_u, fl.helm_v, fl.poisson):
        if not hasattr(so, "_inv"):  # approximate factorization: sweeps only
            sweep_bytes += 5 * so.op_x.m * so.op_y.m * 8
            continue
        n, m = _solver_shape(so)
        f, b = product_time(n, m, repeats)
        products += f + b
        flops += 2 * (2.0 * n * m * m)
        sweep_bytes += 3 * n * m * 8
    flop_rate = flops / products
    per_byte = pass_time_per_byte(working_set_bytes(sim), s.u.nbytes)
    u, v, p = s.u.nbytes, s.v.nbytes, s.p.nbytes
    if fl._solve_add:
        # reads u, v, p, N^(n-1) (u and v); writes N, rhs (u and v each); the exact
        # viscous solves add du to u in their last product, which reads u and v once more
        explicit, sweep_bytes = (2 * u + 2 * v + p) + (2 * u + 2 * v), sweep_bytes + u + v
    else:
        # reads u, v, p, N^(n-1) (u and v), du, dv; writes N, rhs, u (u and v each)
        explicit = (3 * u + 3 * v + p) + (3 * u + 3 * v)
    traffic = {
        "explicit": explicit,
        "elliptic": sweep_bytes,
        # reads u, v, p, phi, D u*/dt; writes D u*/dt, u, v, p
        "projection_other": (u + v + 3 * p) + (u + v + 2 * p),
        "body_and_driver": u + v + p,
    }
    box_bytes, box_flops = ibm_work(sim)
    traffic["hook"] = box_bytes
    parts = {k: traffic[k] * per_byte for k in PARTS}
    parts["elliptic"] += products
    parts["hook"] += box_flops / flop_rate
    return StepBound(parts=parts, products_s=products, pass_s_per_byte=per_byte,
                     flop_rate=flop_rate, traffic_bytes=traffic, box_flops=box_flops)


def solves_alone(sim, repeats: int = 15) -> float:
    """CPU time of the step's three fast-diagonalization solves, each timed alone (repeated
    on its own right-hand side, so its operands stay in cache, as its products are timed):
    the solve's own cost against its products, without the step's cache misses."""
    fl = sim.fluid
    total = 0.0
    rng = np.random.default_rng(1)
    for so in (fl.helm_u, fl.helm_v, fl.poisson):
        if not hasattr(so, "_inv"):
            continue  # a factorized viscous solve has no products to compare with
        b = rng.standard_normal((so.op_x.m, so.op_y.m))
        out = np.empty_like(b)
        total += best_cpu_time(lambda so=so, b=b, out=out: so.solve(b, out=out), repeats)
    return total

