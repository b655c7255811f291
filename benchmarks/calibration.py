"""A fixed calibration workload: the machine's speed, measured in the same run as the suites.

Three components, each a fixed amount of work of the kind the solver does, timed with the
same thread settings as the suites (``import core`` applies them: one BLAS and one numba
thread unless ``IBM_SUITE_THREADS`` says otherwise):

- ``matmul``: a 480 x 480 float64 matrix product (BLAS, compute bound; the fast
  diagonalization's eigenvector products);
- ``numba``: 40 sweeps of a compiled 5-point stencil over a 400 x 400 array (the
  ``core.operators`` kernels; compiled once with ``cache=True``, compilation not timed);
- ``numpy``: 4 passes of sliced vector arithmetic on 5 x 10^5 doubles (memory bound,
  interpreter overhead: the glue code between the kernels).

One repetition runs the three in turn; its time is the sum of the three. ``calibrate``
returns the per-repetition times, and the calibration time of a block of repetitions is
their median (robust to a repetition preempted by another job). Each component is a few
milliseconds to tens of milliseconds, so a block of 7 repetitions costs well under a second.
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
VECTOR_N = 500_000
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


def calibrate(repeats: int = 7) -> dict:
    """Time ``repeats`` repetitions of the workload (after one untimed warm-up repetition).

    Returns ``{"total": [s, ...], "matmul": [...], "numba": [...], "numpy": [...]}``:
    seconds per repetition, in order.
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1 (got {repeats})")
    d = _inputs()
    for f in COMPONENTS.values():  # warm-up: numba load/compile, page faults, caches
        f(d)
    out: dict[str, list[float]] = {k: [] for k in ("total", *COMPONENTS)}
    clock = time.perf_counter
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


def summarize(blocks: list[dict]) -> dict:
    """Calibration summary of one or more blocks (e.g. before and after the suites).

    ``seconds``: median of all repetitions of all blocks (the normalization unit);
    ``blocks``: median of each block; ``drift``: last block / first block (1 when the
    machine's speed did not change during the run); per-component medians.
    """
    if not blocks:
        raise ValueError("no calibration block")
    pooled = [t for b in blocks for t in b["total"]]
    med = [statistics.median(b["total"]) for b in blocks]
    comps = {k: statistics.median([t for b in blocks for t in b[k]]) for k in COMPONENTS}
    return {"seconds": statistics.median(pooled), "blocks": med,
            "drift": med[-1] / med[0], "components": comps,
            "repeats": [len(b["total"]) for b in blocks]}
