"""poisson-exact: the separable direct solver is exact on stretched grids, every BC mix.

Problem. ``(a I - c L) x = b`` on the unknowns of one staggered variable (pressure at
centres, ``u`` at x-faces, ``v`` at y-faces) of a tensor MAC grid, ``L`` its 5-point
Laplacian with the boundary conditions of ``core.boundaries`` (wall, symmetry, periodic,
chosen per side). Two problems per operator: Poisson (``a = 0, c = -1``, i.e. ``L x = b``,
the projection's problem; singular for the pressure and for fully periodic velocity
operators) and Helmholtz (``a = 1, c > 0``, the viscous predictor's). Grids: the seed's
grid (``seed_grid()``, 94 x 1500 cells, widths from 5e-4 to 1.7, operator entries spanning
about ten decades) and random stretched grids (random sizes, random widths: a random walk in
log-width, and, on some, independent widths with ratios up to 10), for each of the 25
per-axis BC mixes.

Reference. Discrete manufactured solution: ``x_true`` random (zero area-weighted mean when
the operator is singular, so that ``b = A x_true`` is compatible), ``A`` from
``solver.matrix()``; the same system solved by ``scipy.sparse.linalg.splu``
(``SpluSolver``) as cross-check.

Checks.

- ``max_rel_residual``: the normwise backward error
  ``||A x - b||_inf / (||A||_inf ||x||_inf + ||b||_inf)`` of the fast-diagonalization
  solution, <= 1e-10 on every grid and BC mix (also on the seed grid).
- ``max_rel_error_vs_splu = ||x_fd - x_splu||_inf / ||x_splu||_inf`` is a *forward* error
  and is only as small as the conditioning allows. Since ``x_fd - x_splu = G (r_fd - r_splu)``
  (``G`` the solver's inverse, restricted to zero-mean solutions when singular, ``r`` the
  residuals), it obeys the a-posteriori bound of LAPACK's ``xGERFS`` (FERR)::

      rel_err <= || |G| (|r_fd| + |r_splu| + gamma_k (|A||x_fd| + |A||x_splu| + 2|b|)) ||_inf
                 / ||x_splu||_inf

  where the ``gamma_k`` term covers the rounding of the computed residuals
  (``gamma_k = k eps / (1 - k eps)``, ``k`` = nonzeros per row + 1). ``|| |G| v ||_inf`` is
  estimated with Higham's block 1-norm estimator (``scipy.sparse.linalg.onenormest``, t=4) on
  ``(G diag(v))^T = diag(v) W G W^-1`` (``A = W^-1 S``, ``S`` symmetric, ``W`` the cell
  areas) for systems above 1200 unknowns (the seed grid); the estimate is a lower bound
  (Higham & Tisseur, SIAM J. Matrix Anal. Appl. 21, 2000). Up to 1200 unknowns ``|G|`` is
  computed exactly from a dense (bordered, when singular) inverse. Check:
  ``rel_err / bound <= 1`` for every system (the bound is tight where the residuals
  dominate, loose where the rounding term does). The normwise
  ``kappa_inf = ||A||_inf ||G||_inf`` and Skeel's
  ``cond(A, x) = || |G||A||x| ||_inf / ||x||_inf`` are tabulated with ``error / (cond eps)``
  (on the seed grid's singular Poisson problem ``kappa_inf`` pairs the wall cells' 1/h^2
  rows with the domain-sized inverse and overstates the error; ``cond(A, x)`` is the
  relevant one, the record's notes give both); FD is also compared with ``x_true`` (splu
  pins one unknown to fix the null space, FD removes the mean).
- Divergence after a projection on the seed grid, relative to the local cell size:
  ``rel_div = max_ij |(D u)_ij| min(dx_i, dy_j) / max(||u||_inf, ||v||_inf)`` (the
  divergence in units of velocity per cell size; ``eps`` is the round-off floor for
  velocities stored to ``eps``), after one and three steps of ``FluidSolver`` from a
  discretely solenoidal vortex near the wall, with and without a localized (disc) body force
  that makes ``u*`` strongly non-solenoidal: <= 1e-12. A stress test (a smooth
  non-solenoidal field of O(1) divergence and potential ``dt phi`` of O(10) projected in one
  go) is reported, not checked: its floor is set by the rounding of ``dt phi`` itself,
  ``eps |dt phi| (2/dx^2 + 2/dy^2) min(dx, dy) / U``, reported next to it.

Tables: T-POIS-1 (every system: grid, BCs, operator, problem, unknowns, residuals, error vs
splu, bound, kappa, times), T-POIS-2 (summary per operator and problem), T-POIS-3
(divergence after projection on the seed grid). Figure: forward error against ``kappa eps``
and the a-posteriori bound.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse.linalg as spla

from core import operators as ops
from core.boundaries import Boundaries
from core.elliptic import FastDiagonalization, SpluSolver, backward_error
from core.fluid import FluidSolver, FluidState
from core.grid import Axis, Grid, seed_grid
from verification.case import register

EPS = float(np.finfo(float).eps)

AXIS_BCS = (
    ("wall", "wall"),
    ("symmetry", "wall"),
    ("wall", "symmetry"),
    ("symmetry", "symmetry"),
    ("periodic", "periodic"),
)

PARAMS = {
    "quick": {"numba_threads": 1, "random_grids_per_mix": 1, "n_range": [6, 40],
              "seed_helmholtz_c": [1e-3], "rng_seed": 20240611, "timing_repeats": 3},
    "full": {"numba_threads": 1, "random_grids_per_mix": 4, "n_range": [4, 90],
             "seed_helmholtz_c": [1e-6, 1e-3, 1.0], "rng_seed": 20240611, "timing_repeats": 7},
}


# --- grids ------------------------------------------------------------------------------------


def random_axis(rng: np.random.Generator, n: int, bcs: tuple[str, str], kind: str) -> Axis:
    """``n`` cells of random widths on ``[x0, x0 + L]`` (random origin and length).

    ``kind="walk"``: log-widths a random walk (neighbour ratio ~ exp(N(0, s)), s in
    [0.05, 0.4]), like a stretched grid. ``kind="iid"``: independent widths in [0.1, 1] (ratio
    up to 10 between neighbours).
    """
    if kind == "walk":
        w = np.exp(np.cumsum(rng.normal(0.0, rng.uniform(0.05, 0.4), n)))
    else:
        w = rng.uniform(0.1, 1.0, n)
    length = 10.0 ** rng.uniform(-1.0, 1.0)
    f = np.concatenate([[0.0], np.cumsum(w)])
    f = rng.uniform(-1.0, 1.0) + length * f / f[-1]
    return Axis(f, *bcs)


def random_grid(rng: np.random.Generator, bx, by, n_range, kind: str) -> Grid:
    lo, hi = n_range
    return Grid(random_axis(rng, int(rng.integers(lo, hi + 1)), bx, kind),
                random_axis(rng, int(rng.integers(lo, hi + 1)), by, kind))


# --- one system ---------------------------------------------------------------------------------


def inverse_norm_inf(fd: FastDiagonalization, scale: np.ndarray | None = None) -> float:
    """Estimate ``||G diag(scale)||_inf`` for the solver's (generalized) inverse ``G``.

    With ``scale = None`` this is ``||G||_inf``; with ``scale = v >= 0`` it is
    ``|| |G| v ||_inf`` (row sums of ``|G_ij| v_j``), the quantity of LAPACK's forward error
    bound (``xGERFS``' FERR). ``||M||_inf = ||M^T||_1`` and ``G^T = W G W^-1`` because
    ``A = W^-1 S`` with ``S`` symmetric (``W`` the control-volume areas), so Higham's block
    1-norm estimator gets both products from solves.
    """
    mx, my = fd.op_x.m, fd.op_y.m
    w = fd.area.ravel()
    d = np.ones(mx * my) if scale is None else np.asarray(scale, float).ravel()

    def g(y: np.ndarray) -> np.ndarray:
        return fd.solve(np.asarray(y, float).reshape(mx, my)).ravel()

    def m_t(y: np.ndarray) -> np.ndarray:  # (G D)^T y = D W G (W^-1 y)
        return d * w * g(np.asarray(y, float).ravel() / w)

    def m(y: np.ndarray) -> np.ndarray:  # (G D) y
        return g(d * np.asarray(y, float).ravel())

    n = mx * my
    if n <= 4:
        M = np.array([m(e) for e in np.eye(n)]).T
        return float(np.max(np.abs(M).sum(axis=1)))
    op = spla.LinearOperator((n, n), matvec=m_t, rmatvec=m, dtype=float)
    # Higham's estimator draws its start vectors from numpy's global generator: a fixed seed
    # (the caller's generator state put back afterwards) makes the estimate, a published
    # metric, the same at every run
    state = np.random.get_state()  # noqa: NPY002 (scipy draws from it)
    np.random.seed(20261217)  # noqa: NPY002
    try:
        return float(spla.onenormest(op, t=4))
    finally:
        np.random.set_state(state)  # noqa: NPY002


DENSE_MAX = 1200  # systems up to this size get |G| exactly (dense), larger ones an estimate


def dense_inverse(fd: FastDiagonalization) -> np.ndarray:
    """``G`` from a dense (bordered, when singular) system, independent of FD: for a singular
    operator ``G b`` is the zero-mean solution of ``A x = P b``, ``P`` the area-weighted
    projection on the range ``{w . b = 0}`` (the solver's contract)."""
    A = fd.matrix().toarray()
    n = A.shape[0]
    if not fd.singular:
        return np.linalg.inv(A)
    w = fd.area.ravel()
    K = np.zeros((n + 1, n + 1))
    K[:n, :n], K[:n, n], K[n, :n] = A, 1.0, w
    return np.linalg.solve(K, np.vstack([np.eye(n), np.zeros((1, n))]))[:n]


def _timed(fn, repeats: int) -> tuple[object, float]:
    best, out = np.inf, None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def check_system(op_x, op_y, a: float, c: float, rng: np.random.Generator,
                 repeats: int = 1) -> dict:
    t0 = time.perf_counter()
    fd = FastDiagonalization(op_x, op_y, a, c)
    t_setup = time.perf_counter() - t0
    A = fd.matrix()
    x_true = fd.gauge(rng.standard_normal((op_x.m, op_y.m)))
    b = (A @ x_true.ravel()).reshape(x_true.shape)
    x_fd, t_fd = _timed(lambda: fd.solve(b), repeats)
    t0 = time.perf_counter()
    sl = SpluSolver(op_x, op_y, a, c)
    t_fact = time.perf_counter() - t0
    x_sl, t_sl = _timed(lambda: sl.solve(b), repeats)
    res_fd = backward_error(A, x_fd, b)
    res_sl = backward_error(A, x_sl, b)
    nx_sl = float(np.max(np.abs(x_sl)))
    err = float(np.max(np.abs(x_fd - x_sl)) / nx_sl)
    err_true = float(np.max(np.abs(x_fd - x_true)) / np.max(np.abs(x_true)))
    normA = float(abs(A).sum(axis=1).max())
    n = op_x.m * op_y.m
    if n <= DENSE_MAX:
        absG = np.abs(dense_inverse(fd))

        def norm_g(v=None):
            return float(np.max(absG.sum(axis=1) if v is None else absG @ v))
    else:
        def norm_g(v=None):
            return inverse_norm_inf(fd, v)
    kappa = normA * norm_g()
    # LAPACK-style a-posteriori bound (FERR): |x_fd - x_splu| <= |G| (|r_fd| + |r_splu| + rho)
    absA = abs(A)
    k = int(np.diff(A.indptr).max()) + 1
    gamma = k * EPS / (1.0 - k * EPS)
    bf = b.ravel()
    r_fd = np.abs(A @ x_fd.ravel() - bf)
    r_sl = np.abs(A @ x_sl.ravel() - bf)
    rho = gamma * (absA @ np.abs(x_fd.ravel()) + absA @ np.abs(x_sl.ravel()) + 2 * np.abs(bf))
    bound = norm_g(r_fd + r_sl + rho) / nx_sl
    # Skeel's componentwise condition number cond(A, x) = || |G| |A| |x| || / ||x||
    skeel = norm_g(absA @ np.abs(x_sl.ravel())) / nx_sl
    return {
        "n": op_x.m * op_y.m, "mode": fd.mode, "singular": fd.singular,
        "residual_fd": res_fd, "residual_splu": res_sl, "err_vs_splu": err,
        "err_vs_true": err_true, "bound": bound, "kappa": kappa, "skeel": skeel,
        "norms": "exact" if n <= DENSE_MAX else "estimated",
        "t_setup_fd": t_setup, "t_solve_fd": t_fd, "t_fact_splu": t_fact, "t_solve_splu": t_sl,
    }


def _bc_label(grid: Grid) -> str:
    return f"x {grid.x.lo}/{grid.x.hi}, y {grid.y.lo}/{grid.y.hi}"


def operators_of(B: Boundaries) -> dict:
    return {"p": B.p_operators(), "u": B.u_operators(), "v": B.v_operators()}


# --- divergence after a projection on the seed grid -----------------------------------------------


def relative_divergence(solver: FluidSolver, u: np.ndarray, v: np.ndarray) -> float:
    g = solver.grid
    d = np.abs(solver.divergence(u, v)[solver.sp])
    h = np.minimum(g.x.widths[:, None], g.y.widths[None, :])
    return float(np.max(d * h) / max(np.max(np.abs(u)), np.max(np.abs(v))))


def divergence_study(grid: Grid) -> list[dict]:
    """Steps of the fluid solver on the seed grid, and the one-shot stress projection."""
    B = Boundaries(grid)
    rows = []
    xf, yf = grid.x.padded_faces(), grid.y.padded_faces()
    X, Y = xf[:, None], yf[None, :]
    # vortex near the wall from a nodal stream function: discretely solenoidal, psi = 0 on
    # every boundary (x = 0: u = 0; y = 0: psi ~ y^2; far walls: exp(-400) = 0)
    psi = X * Y**2 * np.exp(-(X**2 + (Y - 2.0) ** 2))
    u0 = (psi[:, 1:] - psi[:, :-1]) / grid.y.padded_widths()[None, :]
    v0 = -(psi[1:, :] - psi[:-1, :]) / grid.x.padded_widths()[:, None]
    xc = grid.x.padded_centres()
    disc = ((xc[:, None] ** 2 + (yf[None, :] - 1.5) ** 2) < 1.0).astype(float)
    fu0, fv0 = np.zeros(grid.shape_u), -10.0 * disc
    dt = 1e-3
    for label, forcing in (("vortex, no forcing", None),
                           ("vortex + disc body force", lambda t: (fu0, fv0))):
        solver = FluidSolver(grid, 0.01, B, forcing=forcing)
        s = FluidState(u0.copy(), v0.copy(), np.zeros(grid.shape_p))
        solver.fill(s)
        for k in range(1, 4):
            solver.step(s, dt)
            if k in (1, 3):
                rows.append({"field": label, "what": f"after step {k} (dt={dt:g})",
                             "rel_div": relative_divergence(solver, s.u, s.v),
                             "max_abs_div": float(np.max(np.abs(
                                 solver.divergence(s.u, s.v)[solver.sp]))),
                             "floor": float("nan"), "checked": True})
    # stress test: one projection of a smooth non-solenoidal field
    solver = FluidSolver(grid, 0.01, B)
    xc_, yc_ = grid.x.padded_centres(), grid.y.padded_centres()
    u = np.sin(xf[:, None] / 7.0) * np.cos(yc_[None, :] / 13.0) + 0.3
    v = np.cos(xc_[:, None] / 5.0) * np.sin(yf[None, :] / 11.0)
    B.fill_u(u)
    B.fill_v(v)
    geo = grid.geometry()
    div0 = solver.divergence(u, v)
    phi = np.zeros(grid.shape_p)
    phi[solver.sp] = solver.poisson.solve(div0[solver.sp] / dt)
    B.fill_p(phi)
    u[solver.su] -= dt * ops.gradient_x(phi, geo["dxf"])[solver.su]
    v[solver.sv] -= dt * ops.gradient_y(phi, geo["dyf"])[solver.sv]
    B.fill_u(u)
    B.fill_v(v)
    dx, dy = grid.x.widths[:, None], grid.y.widths[None, :]
    U = max(np.max(np.abs(u)), np.max(np.abs(v)))
    floor = (EPS * dt * np.max(np.abs(phi))
             * np.max((2 / dx**2 + 2 / dy**2) * np.minimum(dx, dy)) / U)
    rows.append({"field": "stress: smooth, O(1) divergence", "what": "one projection",
                 "rel_div": relative_divergence(solver, u, v),
                 "max_abs_div": float(np.max(np.abs(solver.divergence(u, v)[solver.sp]))),
                 "floor": float(floor), "checked": False,
                 "max_abs_div_before": float(np.max(np.abs(div0[solver.sp]))),
                 "max_dt_phi": float(dt * np.max(np.abs(phi)))})
    return rows


# --- the case ---------------------------------------------------------------------------


@register(
    "poisson-exact",
    title="Separable direct solver is exact on stretched grids, every BC mix",
    reference="discrete manufactured solution b = A x_true, A from solver.matrix(); "
              "scipy.sparse.linalg.splu cross-check; forward error bounded by ||A^-1|| times "
              "the residuals (Higham, Accuracy and Stability of Numerical Algorithms, 2002, ch. 7)",
    params=PARAMS,
    headline="max_rel_residual",
    tolerances={"max_rel_residual": (10.0, 1e-13), "max_rel_error_vs_splu": (10.0, 1e-12),
                "max_rel_div_after_step": (10.0, 1e-15)},
)
def run(ctx):
    P = ctx.params
    rng = np.random.default_rng(P["rng_seed"])
    records: list[dict] = []

    # seed grid: the case that matters
    grid = seed_grid()
    B = Boundaries(grid)
    problems = [("Poisson", 0.0, -1.0)] + [("Helmholtz", 1.0, c) for c in P["seed_helmholtz_c"]]
    for var, (ox, oy) in operators_of(B).items():
        for pname, a, c in problems:
            r = check_system(ox, oy, a, c, rng, P["timing_repeats"])
            r.update(grid=f"seed {grid.x.n}x{grid.y.n}", bcs=_bc_label(grid), op=var,
                     problem=pname if a == 0 else f"{pname} c={c:g}", family="seed")
            records.append(r)

    # random stretched grids, every per-axis BC mix
    for bx in AXIS_BCS:
        for by in AXIS_BCS:
            for k in range(P["random_grids_per_mix"]):
                kind = "iid" if k % 2 == 1 else "walk"
                g = random_grid(rng, bx, by, P["n_range"], kind)
                Bg = Boundaries(g)
                c = float(10.0 ** rng.uniform(-4.0, 0.0))
                for var, (ox, oy) in operators_of(Bg).items():
                    for pname, a, cc in (("Poisson", 0.0, -1.0), ("Helmholtz", 1.0, c)):
                        r = check_system(ox, oy, a, cc, rng)
                        r.update(grid=f"random-{kind} {g.x.n}x{g.y.n} (ratio "
                                      f"{max(g.x.max_ratio, g.y.max_ratio):.2f})",
                                 bcs=_bc_label(g), op=var,
                                 problem=pname if a == 0 else f"{pname} c={cc:.3g}",
                                 family="random")
                        records.append(r)

    cols = ["grid", "BCs", "operator", "problem", "unknowns", "singular", "residual FD",
            "residual splu", "rel error vs splu", "a-posteriori bound", "|G| exact/est.",
            "kappa_inf",
            "kappa eps", "cond(A,x) (Skeel)", "cond(A,x) eps", "rel error vs x_true",
            "FD setup [ms]", "FD solve [ms]",
            "splu factor [ms]", "splu solve [ms]"]
    rows = [[r["grid"], r["bcs"], r["op"], r["problem"], r["n"], r["singular"],
             r["residual_fd"], r["residual_splu"], r["err_vs_splu"], r["bound"], r["norms"],
             r["kappa"],
             r["kappa"] * EPS, r["skeel"], r["skeel"] * EPS, r["err_vs_true"],
             1e3 * r["t_setup_fd"], 1e3 * r["t_solve_fd"],
             1e3 * r["t_fact_splu"], 1e3 * r["t_solve_splu"]] for r in records]
    ctx.table("T-POIS-1", "Fast diagonalization on the seed grid and on random stretched "
              "grids: backward error, forward error against splu and its bound", cols, rows,
              float_format="{:.3g}")

    # summary
    summ = []
    for fam in ("seed", "random"):
        for var in ("p", "u", "v"):
            for pb in ("Poisson", "Helmholtz"):
                sel = [r for r in records if r["family"] == fam and r["op"] == var
                       and r["problem"].startswith(pb)]
                if not sel:
                    continue
                summ.append([fam, var, pb, len(sel), max(r["residual_fd"] for r in sel),
                             max(r["err_vs_splu"] for r in sel),
                             max(r["err_vs_splu"] / r["bound"] for r in sel),
                             max(r["kappa"] for r in sel), max(r["skeel"] for r in sel),
                             max(r["err_vs_splu"] / (r["skeel"] * EPS) for r in sel)])
    ctx.table("T-POIS-2", "Summary per grid family, operator and problem (maxima)",
              ["grid family", "operator", "problem", "systems", "max residual FD",
               "max rel error vs splu", "max error/bound", "max kappa_inf",
               "max cond(A,x)", "max error/(cond(A,x) eps)"], summ,
              float_format="{:.3g}")

    max_res = max(r["residual_fd"] for r in records)
    max_res_seed = max(r["residual_fd"] for r in records if r["family"] == "seed")
    max_err = max(r["err_vs_splu"] for r in records)
    max_ratio = max(r["err_vs_splu"] / r["bound"] for r in records)
    seed_p = next(r for r in records if r["family"] == "seed" and r["op"] == "p"
                  and r["problem"] == "Poisson")
    ctx.metric("max_rel_residual", max_res)
    ctx.metric("max_rel_residual_seed", max_res_seed)
    ctx.metric("max_rel_error_vs_splu", max_err)
    ctx.metric("max_error_over_bound", max_ratio)
    ctx.metric("seed_poisson_kappa_inf", seed_p["kappa"])
    ctx.metric("seed_poisson_rel_error_vs_splu", seed_p["err_vs_splu"])
    ctx.metric("seed_poisson_error_over_kappa_eps",
               seed_p["err_vs_splu"] / (seed_p["kappa"] * EPS))
    ctx.metric("seed_poisson_skeel_cond", seed_p["skeel"])
    ctx.metric("max_error_over_skeel_eps",
               max(r["err_vs_splu"] / (r["skeel"] * EPS) for r in records))
    well = [r for r in records if r["kappa"] * EPS <= 1e-12]
    ctx.metric("max_rel_error_vs_splu_kappa_eps_le_1e-12",
               max(r["err_vs_splu"] for r in well) if well else float("nan"))
    ctx.metric("n_systems", len(records))
    ctx.metric("seed_fd_solve_ms", 1e3 * seed_p["t_solve_fd"])
    ctx.metric("seed_splu_solve_ms", 1e3 * seed_p["t_solve_splu"])
    ctx.check("max_rel_residual", max_res, "<=", 1e-10)
    ctx.check("max_rel_residual_seed", max_res_seed, "<=", 1e-10)
    ctx.check("max_error_over_bound", max_ratio, "<=", 1.0)

    # divergence after projection
    drows = divergence_study(grid)
    ctx.table("T-POIS-3", "Seed grid: relative divergence max|Du| min(dx,dy) / max|u| after a "
              "projection", ["field", "when", "rel_div", "max |Du|", "round-off floor",
                             "checked"],
              [[d["field"], d["what"], d["rel_div"], d["max_abs_div"], d["floor"],
                d["checked"]] for d in drows], float_format="{:.3g}")
    checked = [d["rel_div"] for d in drows if d["checked"]]
    stress = next(d for d in drows if not d["checked"])
    ctx.metric("max_rel_div_after_step", max(checked))
    ctx.metric("stress_rel_div", stress["rel_div"])
    ctx.metric("stress_rel_div_floor", stress["floor"])
    ctx.check("max_rel_div_after_step", max(checked), "<=", 1e-12)
    ctx.note(
        f"Stress projection (smooth field with max|Du*| = {stress['max_abs_div_before']:.3g}, "
        f"max|dt phi| = {stress['max_dt_phi']:.3g}): rel_div = {stress['rel_div']:.3g}, against "
        f"a round-off floor eps |dt phi| max(2/dx^2+2/dy^2) min(dx,dy) / U = "
        f"{stress['floor']:.3g}. The floor comes from storing the potential to eps: its "
        "gradient over the 5e-4 wall cells carries eps |phi| / h, whatever the solver. In the "
        "fluid solver the projection is incremental (phi is a pressure increment), so phi is "
        "small and the divergence after a step is at eps (the checked rows).")
    ctx.note(
        f"Forward error: on the seed grid's singular Poisson problem the normwise kappa_inf = "
        f"{seed_p['kappa']:.3g} (kappa eps = {seed_p['kappa'] * EPS:.3g}) is pessimistic: it "
        "pairs the 1/h^2 = 4e6 rows of the wall cells with the O(L^2) inverse of the 100R "
        f"domain. Skeel's cond(A, x) = {seed_p['skeel']:.3g} (cond eps = "
        f"{seed_p['skeel'] * EPS:.3g}) is the relevant one for this x; FD and splu agree to "
        f"{seed_p['err_vs_splu']:.3g}, i.e. {seed_p['err_vs_splu'] / (seed_p['skeel'] * EPS):.3g}"
        f" cond(A,x) eps, within the a-posteriori bound {seed_p['bound']:.3g}. The bounds use "
        "an estimate of || |A^-1| v || (Higham's estimator: a lower bound, usually exact).")

    # figure: forward error against kappa eps, and the bound
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for fam, mk in (("random", "o"), ("seed", "s")):
        sel = [r for r in records if r["family"] == fam]
        ke = np.array([r["skeel"] * EPS for r in sel])
        ax.loglog(ke, [max(r["err_vs_splu"], 1e-18) for r in sel], mk, ms=4, alpha=0.7,
                  label=f"{fam}: ||x_fd - x_splu|| / ||x_splu||")
        ax.loglog(ke, [r["bound"] for r in sel], "x", ms=4, alpha=0.5,
                  label=f"{fam}: a-posteriori bound")
    ke_all = np.array([r["skeel"] * EPS for r in records])
    xs = np.array([ke_all.min(), ke_all.max()])
    ax.loglog(xs, xs, "k--", lw=1, label="cond(A,x) eps")
    ax.set_xlabel("Skeel cond(A, x) eps")
    ax.set_ylabel("relative forward error")
    ax.set_title("poisson-exact: FD vs splu")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    ctx.figure("poisson_exact_forward_error", fig)
