"""A fixed calibration workload: the machine's speed, measured in the same run as the suites.

Three components, each a fixed amount of work of the kind the solver does, timed with the
same thread settings as the suites (``import core`` applies them: one BLAS and one numba
thread unless ``IBM_SUITE_THREADS`` says otherwise):

- ``matmul``: a 480 x 480 float64 matrix product (BLAS, compute bound; the fast
  diagonalization's eigenvector products);
- ``numba``: 40 sweeps of a compiled 5-point stencil over a 400 x 400 array (the
  ``core.operators`` kernels; compiled once with ``cache=True``, compilation not timed);
- ``numpy``: 4 passes of sliced vector arithmetic on 1.5 x 10^5 doubles (memory bound,
  interpreter overhead: the glue code between the kernels).

One repetition runs the three in turn (about 6 ms in all). ``calibrate`` returns the
per-repetition times of each component; the calibration time of a block of repetitions is
the median of the per-repetition totals, or for ``stat="min"`` the sum over components of
their fastest repetition (``block_value``).

Clock: CPU time of the process by default (``TIMERS["cpu"]``, ``time.process_time``), the
same clock ``python -m benchmarks`` gives pytest-benchmark. On the shared 2-core machine,
another job does not slow a computation down uniformly, it preempts it for scheduler slices
(about 12 ms here), and wall time counts those slices. Measured with a load average of 6.5,
five blocks of 15 repetitions: wall-time block medians 28-35 ms (almost every repetition
preempted once or more), wall-time minima 6.4-6.9 ms, CPU-time medians 6.4-6.6 ms, CPU-time
minima 6.3-6.4 ms. CPU time is the work the computation itself did, which is what a
regression changes; it is not immune to load (shared caches and memory bandwidth, a busy
hyperthread sibling), but it is immune to preemption. The core is single-threaded by
default; for a multithreaded run CPU time is the total over threads (its CPU cost).
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from numba import njit

import core  # noqa: F401  (applies the core's thread settings, as in the suites)

MATMUL_N = 480
STENCIL_N = 400
STENCIL_SWEEPS = 40
VECTOR_N = 150_000
VECTOR_PASSES = 4


@njit(cache=True)
def _stencil_sweeps(a, out, sweeps):
    n, m = a.shape
    for _ in range(sweeps):
        for i in range(1, n - 1):
            for j in range(1, m - 1):
                out[i, j] = 0.25 * (a[i - 1, j] + a[i + 1, j] + a[i, j - 1] + a[i, j + 1]) \
                    - a[i, j]
        a, out = out, a
    return a[n // 2, m // 2]


def _inputs():
    rng = np.random.default_rng(12345)
    return {
        "A": rng.standard_normal((MATMUL_N, MATMUL_N)),
        "B": rng.standard_normal((MATMUL_N, MATMUL_N)),
        "s": rng.standard_normal((STENCIL_N, STENCIL_N)),
        "s_out": np.zeros((STENCIL_N, STENCIL_N)),
        "x": rng.standard_normal(VECTOR_N),
        "y": np.zeros(VECTOR_N),
    }


def _matmul(d):
    return float((d["A"] @ d["B"])[0, 0])


def _numba(d):
    return float(_stencil_sweeps(d["s"], d["s_out"], STENCIL_SWEEPS))


def _numpy(d):
    x, y = d["x"], d["y"]
    for _ in range(VECTOR_PASSES):
        y[1:-1] = 0.5 * (x[2:] + x[:-2]) - x[1:-1]
        y *= 0.5
    return float(y[1])


COMPONENTS = {"matmul": _matmul, "numba": _numba, "numpy": _numpy}


TIMERS = {"cpu": time.process_time, "wall": time.perf_counter}
TIMER_NAMES = {"cpu": "time.process_time", "wall": "time.perf_counter"}


def calibrate(repeats: int = 15, timer: str = "cpu") -> dict:
    """Time ``repeats`` repetitions of the workload (after one untimed warm-up repetition)
    with the clock ``TIMERS[timer]``.

    Returns ``{"total": [s, ...], "matmul": [...], "numba": [...], "numpy": [...]}``:
    seconds per repetition, in order.
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1 (got {repeats})")
    d = _inputs()
    for f in COMPONENTS.values():  # warm-up: numba load/compile, page faults, caches
        f(d)
    out: dict[str, list[float]] = {k: [] for k in ("total", *COMPONENTS)}
    clock = TIMERS[timer]
    for _ in range(repeats):
        tot = 0.0
        for name, f in COMPONENTS.items():
            t0 = clock()
            f(d)
            dt = clock() - t0
            out[name].append(dt)
            tot += dt
        out["total"].append(tot)
    return out


def block_value(block: dict, stat: str = "min") -> float:
    """The calibration time of a block for a statistic: ``min`` is the sum of each
    component's fastest repetition (the machine's speed with no other job in the way);
    ``median`` / ``mean`` are those of the per-repetition totals."""
    if stat == "min":
        return sum(min(block[k]) for k in COMPONENTS)
    if stat == "median":
        return statistics.median(block["total"])
    if stat == "mean":
        return statistics.fmean(block["total"])
    raise ValueError(f"statistic {stat!r}: allowed min, median, mean")


def pooled(blocks: list[dict]) -> dict:
    """The repetitions of several blocks as one block."""
    return {k: [t for b in blocks for t in b[k]] for k in ("total", *COMPONENTS)}


def summarize(blocks: list[dict], stat: str = "min") -> dict:
    """Calibration summary of one or more blocks (e.g. before, between and after the suites).

    ``seconds``: the ``stat`` of all repetitions of all blocks pooled (``block_value``: the
    normalization unit); ``blocks``: the value of each block; ``drift``: last block / first
    block and ``spread``: largest / smallest block (both 1 when the machine's speed did not
    change during the run); ``components``: each component's ``stat`` over the pool;
    ``median_s`` and ``min_s``: the pooled value for the other statistics.
    """
    if not blocks:
        raise ValueError("no calibration block")
    pool = pooled(blocks)
    per = [block_value(b, stat) for b in blocks]
    agg = {"min": min, "median": statistics.median, "mean": statistics.fmean}[stat]
    return {"stat": stat, "seconds": block_value(pool, stat), "blocks": per,
            "drift": per[-1] / per[0], "spread": max(per) / min(per),
            "components": {k: agg(pool[k]) for k in COMPONENTS},
            "min_s": block_value(pool, "min"), "median_s": block_value(pool, "median"),
            "repeats": [len(b["total"]) for b in blocks]}
