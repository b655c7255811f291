"""The projection stepper: divergence-free to round-off after every step, energy behaviour
of a (nearly) inviscid flow, Stokes mode really skips advection, the Taylor-Green decay rate
on a coarse grid matches its derived discrete value, and the periodic and symmetry-box
Taylor-Green runs are the same discrete solution."""

from __future__ import annotations

import numpy as np
import pytest

from core.boundaries import Boundaries
from core.fluid import FluidSolver, FluidState
from core.grid import Axis, Grid
from verification.taylor_green import TaylorGreen, periodic_box, run, symmetry_box

EPS = np.finfo(float).eps


def mapped(n, bcs, beta):
    s = np.linspace(0.0, 1.0, n + 1)
    f = s + beta * np.sin(2 * np.pi * s) / (2 * np.pi)
    f[0], f[-1] = 0.0, 1.0
    return Axis(f, *bcs)


def stream_state(grid, psi_fn) -> FluidState:
    xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
    psi = psi_fn(xf[:, None], yf[None, :])
    u = (psi[:, 1:] - psi[:, :-1]) / grid.y.padded_widths()[None, :]
    v = -(psi[1:, :] - psi[:-1, :]) / grid.x.padded_widths()[:, None]
    return FluidState(u, v, np.zeros(grid.shape_p))


def rel_div(solver, s) -> float:
    """``max |D u| min(dx, dy) / max|u|``: divergence per cell in units of velocity/cell."""
    g = solver.grid
    d = np.abs(solver.divergence(s.u, s.v)[solver.sp])
    h = np.minimum(g.x.widths[:, None], g.y.widths[None, :])
    return float(np.max(d * h) / max(np.abs(s.u).max(), np.abs(s.v).max()))


def kinetic_energy(solver, s) -> float:
    g = solver.geom
    su, sv = solver.su, solver.sv
    Vu = g["dxf"][su[0], None] * g["dyc"][None, su[1]]
    Vv = g["dxc"][sv[0], None] * g["dyf"][None, sv[1]]
    return 0.5 * float(np.sum(s.u[su] ** 2 * Vu) + np.sum(s.v[sv] ** 2 * Vv))


def box_psi(x, y):
    return np.sin(np.pi * x) ** 2 * np.sin(np.pi * y) ** 2 * (1 + np.sin(3 * x + 2 * y))


def periodic_psi(x, y):
    return 0.2 * (np.sin(2 * np.pi * x) * np.sin(2 * np.pi * y)
                  + 0.5 * np.cos(4 * np.pi * x + 1) * np.sin(2 * np.pi * y + 0.3))


# --- divergence ------------------------------------------------------------------------------


def channel_psi(x, y):
    return np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2


@pytest.mark.parametrize("bcs,lid,psi", [
    ((("symmetry", "wall"), ("wall", "wall")), 1.0, box_psi),
    ((("periodic", "periodic"), ("wall", "symmetry")), 0.0, channel_psi),
    ((("periodic", "periodic"), ("periodic", "periodic")), 0.0, periodic_psi)])
@pytest.mark.parametrize("advection", [True, False])
def test_divergence_after_each_step_is_round_off(bcs, lid, psi, advection):
    grid = Grid(mapped(24, bcs[0], 0.4), mapped(20, bcs[1], -0.4))
    B = Boundaries(grid, wall_velocity={"top": lid} if lid else {})
    # a localized body force with divergence and curl (an immersed-boundary-like push)
    xc, yf = grid.x.padded_centres(), grid.y.padded_faces()
    blob = np.exp(-((xc[:, None] - 0.3) ** 2 + (yf[None, :] - 0.5) ** 2) / 0.01)
    fu, fv = np.zeros(grid.shape_u), -20.0 * blob
    solver = FluidSolver(grid, 0.01, B, advection=advection, forcing=lambda t: (fu, fv))
    s = stream_state(grid, psi)
    solver.fill(s)
    assert rel_div(solver, s) <= 1e-14  # the initial field is discretely solenoidal
    for _ in range(3):
        solver.step(s, 2e-3)
        assert rel_div(solver, s) <= 1e-12


# --- energy ----------------------------------------------------------------------------------


@pytest.mark.parametrize("bcs,psi", [((("symmetry", "wall"), ("wall", "wall")), box_psi),
                                     ((("periodic", "periodic"), ("periodic", "periodic")),
                                      periodic_psi)])
def test_inviscid_energy_does_not_grow_beyond_the_time_error(bcs, psi):
    """nu = 1e-12. Space: advection is energy-neutral (test_operators). Time: the first step
    (Euler for advection) can add at most ``dt^2 |N(u0)|^2 / 2`` (the projection only
    removes energy); AB2 afterwards is not energy-stable, so the growth is a time error that
    must vanish as dt -> 0 (observed order >= 1.5 in the drift) and stay below that
    first-step bound over the run."""
    drifts = []
    for dt in (2e-3, 1e-3):
        grid = Grid(mapped(24, bcs[0], 0.4), mapped(20, bcs[1], -0.4))
        solver = FluidSolver(grid, 1e-12, Boundaries(grid))
        s = stream_state(grid, psi)
        solver.fill(s)
        e0 = kinetic_energy(solver, s)
        nu_, nv_ = solver.advection_terms(s.u, s.v)
        g = solver.geom
        su, sv = solver.su, solver.sv
        n2 = (np.sum(nu_[su] ** 2 * g["dxf"][su[0], None] * g["dyc"][None, su[1]])
              + np.sum(nv_[sv] ** 2 * g["dxc"][sv[0], None] * g["dyf"][None, sv[1]]))
        first_bound = 0.5 * dt**2 * n2
        solver.step(s, dt)
        e1 = kinetic_energy(solver, s)
        assert e1 - e0 <= first_bound * (1 + 1e-10) + 1e2 * EPS * e0
        emax = e1
        for _ in range(int(round(0.4 / dt)) - 1):
            solver.step(s, dt)
            emax = max(emax, kinetic_energy(solver, s))
        assert emax - e0 <= first_bound
        assert solver.max_cfl(s, dt) < 0.5
        drifts.append(max(emax - e0, 0.0) / e0)
    assert drifts[1] <= drifts[0] / 2**1.5


# --- Stokes mode -----------------------------------------------------------------------------


def test_stokes_mode_skips_advection(monkeypatch):
    from core import fused

    grid = Grid(mapped(16, ("symmetry", "wall"), 0.3), mapped(12, ("wall", "wall"), -0.3))
    calls = []

    def go(advection, poison):
        solver = FluidSolver(grid, 0.05, Boundaries(grid, {"top": 1.0}), advection=advection)
        if poison:  # the fused predictor kernels must be asked for no advection
            for name in ("_predictor_rhs_u", "_predictor_rhs_v"):
                kernel = getattr(fused, name)

                def checked(*args, _kernel=kernel):
                    calls.append(args[8])  # the advect flag
                    if args[8]:
                        raise AssertionError("advection evaluated in Stokes mode")
                    return _kernel(*args)
                monkeypatch.setattr(fused, name, checked)
        s = stream_state(grid, box_psi)
        solver.fill(s)
        for _ in range(5):
            solver.step(s, 5e-3)
        return s

    a, b = go(False, False), go(False, True)
    assert calls == [False] * 10  # both components, five steps
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_array_equal(a.p, b.p)
    assert a.adv_u is None and a.adv_v is None
    # control: with advection the answer differs (the flow is nonlinear enough to matter)
    monkeypatch.undo()
    c = go(True, False)
    assert np.max(np.abs(c.u - a.u)) > 1e-3 * np.max(np.abs(a.u))


def test_rejects_bad_viscosity():
    grid = Grid(mapped(4, ("wall", "wall"), 0.0), mapped(4, ("wall", "wall"), 0.0))
    for nu in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError):
            FluidSolver(grid, nu)


# --- Taylor-Green ------------------------------------------------------------------------------


def test_taylor_green_decay_rate_on_a_coarse_grid():
    """16 x 16 periodic uniform grid. The sampled vortex is an exact eigenmode of the discrete
    Laplacian, ``lam_h = -(8/h^2) sin^2(h/2)``, and its advection is a discrete gradient that
    the pressure absorbs, so the velocity decays at the discrete rate
    ``sigma_h = -nu lam_h``, distorted by Crank-Nicolson to
    ``-ln((1 - sigma_h dt/2)/(1 + sigma_h dt/2)) / dt = sigma_h (1 + (sigma_h dt)^2/12 + ...)``.
    ``sigma_h / (2 nu) - 1 = -h^2/12 + h^4/360 - ...``: the 1.3 % deficit against the exact
    rate ``2 nu`` is the spatial error, the match with ``sigma_h`` is to round-off."""
    nu, n, dt, T = 0.1, 16, 0.01, 1.0
    tg = TaylorGreen(nu=nu)
    grid = periodic_box(n)
    solver, s = run(tg, grid, dt, T)
    s0 = tg.state(grid, 0.0, dt, solver.B)
    rate = -np.log(kinetic_energy(solver, s) / kinetic_energy(solver, s0)) / (2 * T)
    h = 2 * np.pi / n
    sigma_h = nu * (8 / h**2) * np.sin(h / 2) ** 2
    x = sigma_h * dt / 2
    predicted = -np.log((1 - x) / (1 + x)) / dt
    assert abs(rate - predicted) <= 1e-10 * predicted
    assert abs(rate / (2 * nu) - 1 + h**2 / 12) <= h**4 / 360 * 1.01 + 1e-6


def test_periodic_and_symmetry_box_taylor_green_agree():
    """The symmetry box [pi/2, 3pi/2]^2 with m cells is a sub-box of the periodic 2m grid
    whose sides are exact (discrete) symmetry lines: both runs give the same velocities to
    round-off, and pressures equal up to a constant."""
    tg = TaylorGreen(nu=0.1)
    n = 32
    m, i0 = n // 2, n // 4
    _, sp_ = run(tg, periodic_box(n), 0.01, 0.3)
    _, ss = run(tg, symmetry_box(m), 0.01, 0.3)
    up, us = sp_.u[i0 + 1:i0 + m + 2, i0 + 1:i0 + m + 1], ss.u[1:m + 2, 1:m + 1]
    vp, vs = sp_.v[i0 + 1:i0 + m + 1, i0 + 1:i0 + m + 2], ss.v[1:m + 1, 1:m + 2]
    pp, ps = sp_.p[i0 + 1:i0 + m + 1, i0 + 1:i0 + m + 1], ss.p[1:m + 1, 1:m + 1]
    scale = np.max(np.abs(us))
    assert np.max(np.abs(up - us)) <= 1e2 * EPS * scale
    assert np.max(np.abs(vp - vs)) <= 1e2 * EPS * scale
    assert np.max(np.abs((pp - pp.mean()) - (ps - ps.mean()))) <= 1e3 * EPS * np.abs(ps).max()
