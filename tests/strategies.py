"""Hypothesis strategies and settings that several test modules use, and the helpers that read
what they draw. A ``@given`` decorator needs its strategies when its module is imported, so
these cannot be fixtures (those are in ``tests/conftest.py``); building a strategy draws
nothing, so importing this module does no work. Test modules import it by name (pytest puts
tests/ on sys.path when it loads tests/conftest.py).

- ``FAST``: the settings of the property tests that parse or build something per example.
- ``FINITE``: keyword arguments of ``st.floats`` for finite values only.
- ``grids()``: random stretched tensor grids with every boundary-condition mix (and the
  generator that drew them, for random fields on them); ``random_axis``, ``AXIS_BCS``;
  ``geom`` (a grid's spacings, as the stencils take them) and ``solenoidal`` (a discretely
  divergence-free field on a grid).
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from core.boundaries import Boundaries
from core.grid import Axis, Grid

FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
FINITE = dict(allow_nan=False, allow_infinity=False)

AXIS_BCS = [("wall", "wall"), ("symmetry", "wall"), ("wall", "symmetry"),
            ("symmetry", "symmetry"), ("periodic", "periodic")]


def random_axis(rng, n, bcs, sigma):
    """``n`` cells, log-widths i.i.d. normal with std ``sigma`` (neighbour ratios up to
    ``exp(4 sigma)`` and more), random origin and length."""
    w = np.exp(rng.normal(0.0, sigma, n))
    f = np.concatenate([[0.0], np.cumsum(w)])
    return Axis(rng.uniform(-1, 1) + 10 ** rng.uniform(-1, 1) * f / f[-1], *bcs)


@st.composite
def grids(draw, max_n=20):
    """(grid, rng): a random stretched grid, 3 to ``max_n`` cells a side, and the generator
    that drew it."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    bx, by = draw(st.sampled_from(AXIS_BCS)), draw(st.sampled_from(AXIS_BCS))
    # periodic stencils reach two faces across the seam: at least 3 cells
    nx, ny = draw(st.integers(3, max_n)), draw(st.integers(3, max_n))
    sigma = draw(st.floats(0.0, 1.0))
    return Grid(random_axis(rng, nx, bx, sigma), random_axis(rng, ny, by, sigma)), rng


def geom(grid):
    """The spacings ``dxc, dxf, dyc, dyf`` of ``grid``, in the stencils' order."""
    g = grid.geometry()
    return g["dxc"], g["dxf"], g["dyc"], g["dyf"]


def solenoidal(grid, rng):
    """Padded (u, v) from a random nodal stream function (zero on non-periodic sides),
    ghosts filled: discretely divergence-free by construction."""
    nx, ny = grid.shape
    psi = rng.standard_normal((nx + 3, ny + 3))  # corners, padded like faces x faces
    if grid.x.periodic:
        psi[nx + 1] = psi[1]
        psi[0], psi[nx + 2] = psi[nx], psi[2]
    else:
        psi[1], psi[nx + 1] = 0.0, 0.0
    if grid.y.periodic:
        psi[:, ny + 1] = psi[:, 1]
        psi[:, 0], psi[:, ny + 2] = psi[:, ny], psi[:, 2]
    else:
        psi[:, 1], psi[:, ny + 1] = 0.0, 0.0
    u = (psi[:, 1:] - psi[:, :-1]) / grid.y.padded_widths()[None, :]
    v = -(psi[1:, :] - psi[:-1, :]) / grid.x.padded_widths()[:, None]
    B = Boundaries(grid)
    return B.fill_u(u), B.fill_v(v)
