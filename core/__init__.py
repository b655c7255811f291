"""The solver under test: MAC grid, elliptic solvers, fluid stepper, immersed boundary, rigid
body, contact, scenes, simulation driver and diagnostics. The seed's reduced-order models
and the reference formulas are in ``theory`` (its docstring says which of them the solver
uses, and why).

Threads: the core runs single-threaded by default (BLAS and numba kernels). On a shared
2-core machine, multithreaded BLAS on these small, skinny products is slower than one thread
(measured: a seed-grid Poisson solve took 86 ms with 2 BLAS + 2 numba threads next to other
jobs, 6.8 ms with one of each), and sweeps already run one process per core. Set
``IBM_SUITE_THREADS=n`` to change it (read once, at import).
"""

import os as _os
from contextlib import contextmanager as _contextmanager


def set_threads(n: int) -> None:
    """Use ``n`` threads for BLAS and the numba kernels."""
    import numba
    import scipy.linalg  # noqa: F401  scipy bundles its own OpenBLAS: load it before limiting
    import scipy.sparse.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    n = max(1, int(n))
    threadpool_limits(n)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


@_contextmanager
def numba_threads(n: int | None):
    """Run numba's parallel kernels on ``n`` threads (None: leave as is), restored after.

    Results are bitwise identical for any ``n`` (the kernels parallelize over independent
    rows); only speed changes.
    """
    import numba

    old = numba.get_num_threads()
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)


set_threads(int(_os.environ.get("IBM_SUITE_THREADS", "1")))
