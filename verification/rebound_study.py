"""Shared helpers of the rebound cases (``rebound-st-sweep``, ``eta-refinement``,
``grid-refinement-rebound``): scene construction, running through the cached sweep, the
critical-Stokes estimators, the seed's model curves, and the figures.

Scenes. Every DNS is a preset of ``scenes/`` with dotted overrides
(:meth:`core.scene.Scene.with_overrides`), so a scene's hash (the sweep cache key) depends only
on the physics and the grid asked for: the same point asked by two cases is run once.

* :func:`base_scene`: ``seed-rebound-quick.toml`` (quick tier: 15 cells per diameter, 10
  across ``eta R``, release from 30 R) or ``seed-rebound.toml`` (full tier: the seed's
  94 x 1500 grid, release from 90 R).
* :func:`st_scene`: a base with ``fluid.target_stokes``, ``contact.eta``, ``contact.alpha``;
  the viscosity is solved from the target (theory/drag.py); the St the DNS reached is measured
  and is the one used everywhere below.
* :func:`grid_scene`: a base with a fixed viscosity and grid keys only (grid studies).

Critical Stokes number. Estimators, each a pure function of arrays (tested on synthetic
data in ``tests/test_rebound_study.py``):

* :func:`bracket_stc`: the largest St that did not rebound and the smallest that did
  (the DNS threshold lies between). What counts as a rebound is :func:`counts_as_rebound`:
  ``e >= 0.05``. In the DNS the disc's weight pushes it through the film even below the
  threshold (the seed's model has no weight in the film), at a creeping speed of about
  ``0.45 eta^(3/2) V_t`` at the cut-off; at eta = 0.1 that is 1.4 % of V_t, above the
  solver's "settled" test (1 % of the peak speed), so those runs touch and bounce back at a
  few % of V_t. Such a contact is not the approach's rebound that St_c is about.
* :func:`fit_stc_rb`: least squares in ``St_c`` of ``y = max(0, 1 - St_c/St)`` over the
  points above the bracket, solved exactly (a quadratic per interval between sorted St;
  without the clip, ``St_c = sum((1 - y_i)/St_i) / sum(1/St_i^2)``). With ``y = e`` it is
  the fit of the seed's ``e_RB`` [e_RB]; with ``y = V_c/V_t`` the fit of [Vc_Vt].
* :func:`fit_asymptote`: ``y = A - S/St`` (two parameters): how far the high-St limit ``A``
  is from the models' 1.
* :func:`fit_power_law`: ``St_c = A eta^b`` by least squares in log-log.

Model curves (``theory.seed``): ``e_RB``, ``e_Iz``, the finite-start form of ``V_c/V_t``,
and the damped oscillator [Vr_Vc0] with the measured contact time,
``-V_r/V_c = exp(-lambda t_c / 2 m*)``, ``lambda = (6/sqrt 2) pi mu eta^(-3/2)``,
``m* = (rho_p + rho_f) pi R^2`` (``theory.dimensionless``). :func:`oscillator_vr_vc` and
:func:`spring_time` evaluate them at measured values, NaN where the run measured none.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from theory import dimensionless
from theory import seed as M
from verification.provenance import ROOT

SCENES = ROOT / "scenes"
BASE_FILES = {"quick": "seed-rebound-quick.toml", "full": "seed-rebound.toml"}
ST_C_SEED_ETA001 = float(M.critical_stokes(0.01))  # 18.86
ST_C_SEED_ETA01 = float(M.critical_stokes(0.1))  # 5.96


# --------------------------------------------------------------------------- scenes

def base_scene(tier_or_file: str, **overrides: Any):
    """The quick or full preset (or a file of ``scenes/``), with optional overrides."""
    from core.scene import load_scene

    name = BASE_FILES.get(tier_or_file, tier_or_file)
    scene = load_scene(SCENES / name)
    return scene.with_overrides(**overrides) if overrides else scene


def round_st(st: float) -> float:
    """Target Stokes numbers are kept to 4 significant digits: readable, and the same
    value (hence the same cached run) whichever case asks for it."""
    return float(f"{float(st):.4g}")


def st_scene(base, st: float, eta: float, alpha: float, **overrides: Any):
    """``base`` at target Stokes number ``st`` (4 significant digits), ``eta``, ``alpha``."""
    return base.with_overrides(**{"fluid.target_stokes": round_st(st),
                                  "contact.eta": float(eta), "contact.alpha": float(alpha),
                                  **overrides})


# the corrected rebound (issue 17): the [lubrication] defaults on a grid without the wall band
CORRECTION = {"model": "jeffrey-onishi", "activation_cells": 4.0, "unforced_wall_rows": 1,
              "film_inertia": True}


def corrected_scene(scene: Any, cells_per_diameter: float, unforced_wall_rows: int = 1,
                    neck_cells_per_radius: float = 0.0, contact_damping: str = "cutoff"):
    """``scene`` on the coarse grid of a corrected rebound: ``[grid] wall_band = false``
    (near-wall cells of the body band's size, ``2R/cpd``; with ``neck_cells_per_radius``,
    that many x cells per radius over the neck, ``[lubrication] neck_cells_per_radius``) and
    the sub-grid film correction (:data:`CORRECTION`, ``core/film.py``); fluid, body,
    release and contact unchanged; ``contact_damping``, the film's damping in contact
    (``[lubrication] contact_damping``)."""
    lub = {**CORRECTION, "unforced_wall_rows": int(unforced_wall_rows)}
    if neck_cells_per_radius:
        lub["neck_cells_per_radius"] = float(neck_cells_per_radius)
    if contact_damping != "cutoff":
        lub["contact_damping"] = str(contact_damping)
    return scene.with_overrides(**{
        "grid.wall_band": False, "grid.cells_per_diameter": float(cells_per_diameter),
        "lubrication": lub})


def fixed_viscosity(base, target_stokes: float) -> float:
    """The viscosity that ``base`` gets for ``target_stokes`` (computed once: a grid study
    then holds it fixed, so that only the grid changes between levels)."""
    return float(base.with_overrides(**{"fluid.target_stokes": float(target_stokes)}
                                     ).fluid_viscosity)


def grid_scene(base, viscosity: float, cells_per_diameter: float, gap_cells: int,
               x_gap_cells_per_radius: float, **overrides: Any):
    """``base`` with a fixed viscosity and the three resolution keys of the rebound grid."""
    return base.with_overrides(**{"fluid.viscosity": float(viscosity),
                                  "grid.cells_per_diameter": float(cells_per_diameter),
                                  "grid.gap_cells": int(gap_cells),
                                  "grid.x_gap_cells_per_radius": float(x_gap_cells_per_radius),
                                  **overrides})


def run_scenes(scenes: Sequence[Any], ctx: Any = None, desc: str = "rebound",
               workers: int | None = None) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Run scenes through :func:`verification.sweep.run_sweep` (process pool, cached by scene
    hash and solver code; resumes). Returns (results, info) in the order of ``scenes``;
    ``info[i]`` has ``origin`` (cached/ran/failed), ``wall_time_s`` and ``cpu_time_s``."""
    from verification import cache, sweep

    progress = bool(getattr(ctx, "progress", False))
    # the cache root is read at call time (a cost measurement may point it to a fresh folder)
    res = sweep.run_sweep(list(scenes), workers=workers, progress=progress, desc=desc,
                          cache_dir=cache.SWEEP_CACHE_ROOT)
    return list(res), list(res.info)


# cost metrics measure the machine and the cache, not the solver: the report's diff lists
# them only when they move a lot (a count of runs made now depends on what was cached)
COST_TOLERANCES = {"runs_n_ran": {"rel": 1e9, "abs": 1e9},
                   **{f"runs_{k}": {"rel": 3.0, "abs": 1.0}
                      for k in ("wall_sum", "cpu_sum", "cpu_mean", "cpu_max")}}


# --------------------------------------------------------------------------- records

@dataclass(frozen=True)
class Run:
    """One DNS point, flattened for tables, estimators and figures."""

    eta: float
    alpha: float
    target_st: float
    status: str
    message: str
    St: float
    Re: float
    V_t: float  # signed (< 0: toward the wall)
    Vc_over_Vt: float
    minus_Vr_over_Vc: float
    e: float
    t_c: float
    tc_Vt_over_D: float
    min_gap_over_R: float
    contact: bool
    rebounded: bool
    mu: float
    k_n: float
    steps: int
    cells: int
    wall_time_s: float
    cpu_time_s: float
    origin: str
    mstar: float = math.nan  # (rho_p + rho_f) pi R^2 of the scene
    V_gap_1R: float = math.nan  # velocity where the gap first closes to R (signed)
    V_gap_0p1R: float = math.nan  # ... and to 0.1 R: the start of the thin film
    plateau: bool = False  # V_t is a plateau (else the seed's "maximum velocity before the
    # cylinder starts to decelerate": core.diagnostics)

    @property
    def ok(self) -> bool:
        """A physical point: the run met its stop condition with a rebound (e measured) or a
        settling, without contact or at rest in contact (e = 0). Not a failure, and not a
        run that a limit or a signal cut short ("incomplete", "interrupted"; "running": no
        result at all): its e is unknown (NaN), never a "no rebound". A "finished" run at
        ``t_end`` (a scene with ``stop = "t_end"``) is none either: it has no e, and no
        study uses one."""
        return self.status == "finished" and self.message in ("rebound", "settled") and \
            math.isfinite(self.St)

    @property
    def status_text(self) -> str:
        """The status column of the tables: the stop condition of a finished run, the
        limit of an incomplete one ("incomplete (t_end)"), else the status."""
        if self.status == "finished":
            return self.message
        if self.status == "incomplete" and self.message:
            return f"incomplete ({self.message})"
        return self.status


def as_float(x: Any) -> float:
    """A number of a record as a float: None (the vocabulary's "not measured", e.g. the e
    of a run without contact) and anything else that is no number become NaN."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v


def make_run(scene: Any, res: Mapping[str, Any], info: Mapping[str, Any]) -> Run:
    c = scene.contact
    fl = scene.fluid
    numbers = {k: as_float(res.get(k)) for k in (
        "St", "Re", "V_t", "Vc_over_Vt", "minus_Vr_over_Vc", "e", "t_c", "tc_Vt_over_D",
        "min_gap_over_R", "mu", "k_n", "V_gap_1R", "V_gap_0p1R")}
    return Run(
        eta=float(c.eta), alpha=float(c.alpha),
        target_st=as_float(fl.target_stokes) if fl.target_stokes is not None else math.nan,
        status=str(res.get("status", "?")), message=str(res.get("message", ""))[:200],
        contact=bool(res.get("contact", False)), rebounded=bool(res.get("rebounded", False)),
        steps=int(res.get("steps") or 0), cells=int((res.get("grid") or {}).get("n_cells") or 0),
        wall_time_s=as_float(info.get("wall_time_s")), cpu_time_s=as_float(info.get("cpu_time_s")),
        origin=str(info.get("origin", "?")),
        mstar=float(dimensionless.added_mass_per_length(scene.body.density,
                                                        scene.fluid.density,
                                                        scene.body.radius)),
        plateau=bool(res.get("plateau", False)), **numbers)


def runs_of(scenes: Sequence[Any], ctx: Any = None, desc: str = "rebound") -> list[Run]:
    results, info = run_scenes(scenes, ctx, desc)
    return [make_run(s, r, i) for s, r, i in zip(scenes, results, info, strict=True)]


RUN_COLUMNS = ["eta", "alpha", "target St", "St", "Re", "V_t (m/s)", "V_c/V_t", "-V_r/V_c",
               "e", "t_c V_t/D", "min gap/R", "rebounded", "status", "steps", "cells",
               "wall time (s)", "CPU time (s)", "origin"]


def run_row(r: Run) -> list[Any]:
    return [r.eta, r.alpha, r.target_st, r.St, r.Re, r.V_t, r.Vc_over_Vt, r.minus_Vr_over_Vc,
            r.e, r.tc_Vt_over_D, r.min_gap_over_R, r.rebounded, r.status_text, r.steps, r.cells,
            r.wall_time_s, r.cpu_time_s, r.origin]


# --------------------------------------------------------------------------- estimators

@dataclass(frozen=True)
class Bracket:
    """``lo``: the largest St without rebound, ``hi``: the smallest St with one (NaN when
    the runs do not reach that side). ``consistent``: no rebound above a no-rebound point's
    St ... i.e. every no-rebound St is below every rebound St."""

    lo: float
    hi: float
    consistent: bool

    @property
    def closed(self) -> bool:
        return math.isfinite(self.lo) and math.isfinite(self.hi)

    @property
    def mid(self) -> float:
        """Geometric mean of the ends (NaN unless closed)."""
        return math.sqrt(self.lo * self.hi) if self.closed else math.nan


def bracket_stc(St: Iterable[float], rebounded: Iterable[bool]) -> Bracket:
    """Bracket the rebound threshold from (St, rebounded) pairs."""
    St = np.asarray(list(St), dtype=float)
    rb = np.asarray(list(rebounded), dtype=bool)
    if St.shape != rb.shape:
        raise ValueError("St and rebounded must have the same length")
    good = np.isfinite(St)
    St, rb = St[good], rb[good]
    lo = float(St[~rb].max()) if np.any(~rb) else math.nan
    hi = float(St[rb].min()) if np.any(rb) else math.nan
    consistent = not (math.isfinite(lo) and math.isfinite(hi) and lo >= hi)
    return Bracket(lo, hi, consistent)


@dataclass(frozen=True)
class RBFit:
    """Least-squares ``St_c`` of ``y = max(0, 1 - St_c/St)``; ``n``: points above the fitted
    St_c (the ones the line passes through), ``rms``: residual RMS over every point,
    ``stderr``: standard error of St_c from the residuals of the ``n`` points (NaN for
    n < 2)."""

    st_c: float
    rms: float
    n: int
    stderr: float


def fit_stc_rb(St: Iterable[float], y: Iterable[float], clip: bool = True) -> RBFit:
    """Least squares in St_c of ``y = 1 - St_c/St`` (the seed's [e_RB] or [Vc_Vt]).

    ``clip`` (default): the model is ``max(0, 1 - St_c/St)``, as the seed's (no contact
    below St_c), so a point below St_c costs ``y^2`` instead of pulling the line to
    negative values. The sum of squares is then a quadratic in St_c on each interval between
    two sorted St values; its minimum is found exactly (closed form per interval, the best
    interval kept). Without ``clip`` it is ``sum((1 - y_i)/St_i) / sum(1/St_i^2)``.
    Points with non-finite St or y, or St <= 0, are ignored; NaN with ``n = 0`` when
    nothing is left."""
    St = np.asarray(list(St), dtype=float)
    y = np.asarray(list(y), dtype=float)
    if St.shape != y.shape:
        raise ValueError("St and y must have the same length")
    m = np.isfinite(St) & np.isfinite(y) & (St > 0)
    St, y = St[m], y[m]
    if St.size == 0:
        return RBFit(math.nan, math.nan, 0, math.nan)
    order = np.argsort(St)
    St, y = St[order], y[order]
    x = 1.0 / St

    def sse(s: float) -> float:
        model = 1.0 - s * x
        if clip:
            model = np.maximum(model, 0.0)
        return float(np.sum((y - model) ** 2))

    if not clip:
        best = float(np.sum((1.0 - y) * x) / np.sum(x * x))
    else:
        edges = np.concatenate([[0.0], St])
        best, best_sse = math.nan, math.inf
        for k in range(St.size):  # St_c in [edges[k], edges[k+1]): points k.. are active
            a = slice(k, None)
            s = float(np.sum((1.0 - y[a]) * x[a]) / np.sum(x[a] ** 2))
            s = min(max(s, edges[k]), edges[k + 1])
            v = sse(s)
            if v < best_sse:
                best, best_sse = s, v
    active = St > best if clip else np.ones(St.size, dtype=bool)
    n = int(np.count_nonzero(active))
    res_all = y - (np.maximum(1.0 - best * x, 0.0) if clip else 1.0 - best * x)
    rms = float(np.sqrt(np.mean(res_all**2)))
    res = res_all[active]
    xa = x[active]
    stderr = float(np.sqrt(np.sum(res**2) / (n - 1) / np.sum(xa * xa))) if n > 1 else math.nan
    return RBFit(float(best), rms, n, stderr)


@dataclass(frozen=True)
class AsymptoteFit:
    """``y = A - S/St`` by linear least squares: ``A`` is the high-St limit (1 in the
    seed's models), ``S`` the critical Stokes number of that two-parameter line."""

    A: float
    S: float
    n: int


def fit_asymptote(St: Iterable[float], y: Iterable[float]) -> AsymptoteFit:
    St = np.asarray(list(St), dtype=float)
    y = np.asarray(list(y), dtype=float)
    m = np.isfinite(St) & np.isfinite(y) & (St > 0)
    if np.count_nonzero(m) < 2 or np.ptp(St[m]) == 0:
        return AsymptoteFit(math.nan, math.nan, int(np.count_nonzero(m)))
    X = np.column_stack([np.ones(np.count_nonzero(m)), -1.0 / St[m]])
    (A, S), *_ = np.linalg.lstsq(X, y[m], rcond=None)
    return AsymptoteFit(float(A), float(S), int(np.count_nonzero(m)))


@dataclass(frozen=True)
class PowerFit:
    """``y = A x^b`` fitted in log-log: prefactor ``A``, exponent ``b``, their standard
    errors (NaN with two points), and R^2."""

    A: float
    b: float
    stderr_b: float
    stderr_logA: float
    r_squared: float
    n: int

    def __call__(self, x):
        return self.A * np.asarray(x, dtype=float) ** self.b


def fit_power_law(x: Iterable[float], y: Iterable[float]) -> PowerFit:
    """Least squares of ``log y = log A + b log x`` over the finite positive pairs."""
    x = np.asarray(list(x), dtype=float)
    y = np.asarray(list(y), dtype=float)
    m = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    lx, ly = np.log(x[m]), np.log(y[m])
    n = int(lx.size)
    if n < 2 or np.ptp(lx) == 0:
        return PowerFit(math.nan, math.nan, math.nan, math.nan, math.nan, n)
    X = np.column_stack([np.ones(n), lx])
    coef, *_ = np.linalg.lstsq(X, ly, rcond=None)
    res = ly - X @ coef
    ss_tot = float(np.sum((ly - ly.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss_tot if ss_tot > 0 else 1.0
    if n > 2:
        cov = np.linalg.inv(X.T @ X) * float(np.sum(res**2)) / (n - 2)
        se_a, se_b = float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1]))
    else:
        se_a = se_b = math.nan
    return PowerFit(float(math.exp(coef[0])), float(coef[1]), se_b, se_a, r2, n)


E_MIN_REBOUND = 0.05  # a rebound slower than this fraction of V_t counts as none (bracket)


def counts_as_rebound(r: Run, e_min: float = E_MIN_REBOUND) -> bool:
    """For the bracket: a rebound with ``e >= e_min``. The disc's weight drives it into
    contact even when the lubrication would stop it (the film's creeping speed at the
    cut-off is about ``0.45 eta^(3/2) V_t``, 1.4 % of V_t at eta = 0.1), and the
    under-damped spring then returns it at about that speed: such a contact is below the
    seed's threshold (V_c -> 0), not a rebound of the approach."""
    return r.rebounded and math.isfinite(r.e) and r.e >= e_min


@dataclass(frozen=True)
class StcEstimate:
    """Every St_c estimate of one eta from its rigid (alpha <= alpha_max) runs."""

    eta: float
    bracket: Bracket
    e_fit: RBFit
    vc_fit: RBFit
    model: float  # the seed's 8/(3 sqrt 2) eta^-1/2
    finite_gap_threshold: float  # the ODE's threshold St_c (1 - sqrt(eta)) (start at R)
    e_asym: AsymptoteFit  # e = A - S/St over the rebounds at St >= 2 St_c (model)
    vc_asym: AsymptoteFit

    @property
    def best(self) -> float:
        """The headline estimate: the e_RB fit (the brief's "refined" estimate)."""
        return self.e_fit.st_c


def estimate_stc(runs: Sequence[Run], eta: float, alpha_max: float = 1.0,
                 st_max: float | None = None, e_min: float = E_MIN_REBOUND) -> StcEstimate:
    """St_c of ``eta`` from the finished runs with ``alpha <= alpha_max``: bracket from
    :func:`counts_as_rebound`, the clipped e_RB and V_c/V_t fits over the rebounds above
    the bracket's lower end (and below ``st_max`` when given), and the two-parameter lines
    ``A - S/St`` over the rebounds at St >= 2 St_c (model)."""
    rig = [r for r in runs if r.ok and math.isclose(r.eta, eta) and r.alpha <= alpha_max]
    br = bracket_stc([r.St for r in rig], [counts_as_rebound(r, e_min) for r in rig])
    above = [r for r in rig if r.rebounded and (not math.isfinite(br.lo) or r.St > br.lo)
             and (st_max is None or r.St <= st_max)]
    e_fit = fit_stc_rb([r.St for r in above], [r.e for r in above])
    vc_fit = fit_stc_rb([r.St for r in above], [r.Vc_over_Vt for r in above])
    model = float(M.critical_stokes(eta))
    high = [r for r in above if r.St >= 2.0 * model]
    return StcEstimate(eta, br, e_fit, vc_fit, model, model * (1.0 - math.sqrt(eta)),
                       fit_asymptote([r.St for r in high], [r.e for r in high]),
                       fit_asymptote([r.St for r in high], [r.Vc_over_Vt for r in high]))


def monotone_violation(x: Sequence[float], y: Sequence[float]) -> float:
    """Largest drop of ``y`` along increasing ``x`` (0 for a non-decreasing sequence):
    ``max_{i<j} (y_i - y_j)`` over the points sorted by x."""
    pts = sorted((a, b) for a, b in zip(x, y, strict=True)
                 if math.isfinite(a) and math.isfinite(b))
    worst, run_max = 0.0, -math.inf
    for _, b in pts:
        if run_max > b:
            worst = max(worst, run_max - b)
        run_max = max(run_max, b)
    return worst


# --------------------------------------------------------------------------- models

def oscillator_vr_vc(mu: float, eta: float, t_c: float, mstar: float) -> float:
    """The seed's [Vr_Vc0] with the measured contact time: ``exp(-lambda t_c/(2 m*))``."""
    if not (math.isfinite(mu) and math.isfinite(t_c) and mu > 0 and t_c >= 0):
        return math.nan
    lam = M.lubrication_coefficient(mu, eta)
    return -float(M.vr_over_vc(lam, t_c, mstar))


def spring_time(k_n: float, mstar: float) -> float:
    """``tau = pi sqrt(m*/k_n)`` (the seed's estimate of the contact time in Fig. 8b)."""
    if not (math.isfinite(k_n) and k_n > 0):
        return math.nan
    return float(M.contact_time(mstar, k_n))


# --------------------------------------------------------------------------- figures

ALPHA_MARKERS = {0.5: "*", 1.0: "+", 4.0: "^", 7.0: "v", 10.0: "s"}
ALPHA_COLORS = {0.5: "tab:purple", 1.0: "tab:blue", 4.0: "tab:green", 7.0: "tab:orange",
                10.0: "tab:red"}
ETA_COLORS = {0.01: "tab:blue", 0.1: "tab:red"}


def alpha_marker(alpha: float) -> str:
    return ALPHA_MARKERS.get(float(alpha), "o")


def alpha_color(alpha: float) -> str:
    return ALPHA_COLORS.get(float(alpha), "k")


def st_grid(lo: float, hi: float, n: int = 300) -> np.ndarray:
    return np.geomspace(lo, hi, n)


def plot_series(ax: Any, runs: Sequence[Run], xattr: str, yattr: str, *, label: str,
                color: str, marker: str, x_scale: float = 1.0, **kw: Any) -> None:
    pts = sorted((getattr(r, xattr) / x_scale, getattr(r, yattr)) for r in runs
                 if r.ok and math.isfinite(getattr(r, xattr)) and math.isfinite(getattr(r, yattr)))
    if not pts:
        return
    xs, ys = zip(*pts, strict=True)
    mfc = "none" if marker in ("^", "v", "s", "o") else color
    ax.plot(xs, ys, marker=marker, ls=kw.pop("ls", ":"), color=color, mfc=mfc, label=label,
            ms=kw.pop("ms", 7), **kw)


def runs_table_sorted(runs: Sequence[Run]) -> list[Run]:
    return sorted(runs, key=lambda r: (r.eta, r.alpha, r.target_st if math.isfinite(
        r.target_st) else r.St))


def rel_dev(value: float, reference: float) -> float:
    return abs(value - reference) / abs(reference) if math.isfinite(value) else math.nan


def output_path(ctx: Any, name: str) -> Path:
    return Path(ctx.out_dir) / name


# --------------------------------------------------------------------------- curves

def curve_targets(curve: Mapping[str, Any]) -> list[float]:
    """Target Stokes numbers of a curve ``{"eta", "alpha", "ratios"}``: ``ratios`` are
    St/St_c with the seed's St_c = 8/(3 sqrt 2) eta^-1/2 (rounded to 4 digits)."""
    st_c = float(M.critical_stokes(curve["eta"]))
    return [round_st(r * st_c) for r in curve["ratios"]]


def run_curves(base: Any, curves: Sequence[Mapping[str, Any]], ctx: Any = None, *,
               bracket_etas: Sequence[float] = (), extra_rounds: int = 2,
               low_factor: float = 0.6, high_factor: float = 1.6,
               desc: str = "rebound") -> list[Run]:
    """Run every point of ``curves`` on ``base`` (one cached sweep), then, for each eta of
    ``bracket_etas`` whose rigid (alpha <= 1) runs do not bracket the rebound threshold,
    add an alpha = 1 run at ``low_factor`` times its lowest target (every run rebounded,
    :func:`counts_as_rebound`) or ``high_factor`` times its highest (none did), for up to
    ``extra_rounds`` rounds. Returns every run, the added ones last."""
    scenes = [st_scene(base, st, c["eta"], c["alpha"]) for c in curves
              for st in curve_targets(c)]
    runs = runs_of(scenes, ctx, desc)
    for _ in range(extra_rounds):
        more = []
        for eta in bracket_etas:
            rig = [r for r in runs if r.ok and math.isclose(r.eta, eta) and r.alpha <= 1.0]
            if not rig:
                continue
            reb = [counts_as_rebound(r) for r in rig]
            if all(reb):
                more.append(st_scene(base, min(r.target_st for r in rig) * low_factor, eta, 1.0))
            elif not any(reb):
                more.append(st_scene(base, max(r.target_st for r in rig) * high_factor, eta,
                                     1.0))
        if not more:
            break
        runs += runs_of(more, ctx, desc + " (bracket)")
    return runs


def cost_summary(runs: Sequence[Run]) -> dict[str, float]:
    """Wall and CPU time of the runs that ran or were cached (their recorded cost)."""
    wall = [r.wall_time_s for r in runs if math.isfinite(r.wall_time_s)]
    cpu = [r.cpu_time_s for r in runs if math.isfinite(r.cpu_time_s)]
    return {"n": len(runs), "n_ran": sum(r.origin == "ran" for r in runs),
            "wall_sum": float(np.sum(wall)) if wall else math.nan,
            "wall_mean": float(np.mean(wall)) if wall else math.nan,
            "cpu_sum": float(np.sum(cpu)) if cpu else math.nan,
            "cpu_mean": float(np.mean(cpu)) if cpu else math.nan,
            "cpu_max": float(np.max(cpu)) if cpu else math.nan}


# --------------------------------------------------------------------------- grid study

# (cells_per_diameter, gap_cells, x_gap_cells_per_radius) per level, coarsest first
GRID_STUDY = {
    "quick": {"base": "quick", "overrides": {"body.y": 0.015, "domain.y_max": 0.025},
              "target_stokes": 57.0,
              "levels": [(7.5, 5, 25.0), (15.0, 10, 50.0), (30.0, 20, 100.0)]},
    "full": {"base": "full", "overrides": {}, "target_stokes": 57.0,
             "levels": [(15.0, 10, 50.0), (30.0, 20, 100.0), (60.0, 40, 200.0)]},
}
GRID_QUANTITIES = ("V_t", "V_c", "V_r", "e", "t_c", "Vc_over_Vt", "minus_Vr_over_Vc",
                   "stc_point")


@dataclass
class GridStudy:
    """Three levels of one physical scene (fixed viscosity), coarsest first."""

    levels: list[tuple[float, int, float]]
    scenes: list[Any]
    results: list[dict[str, Any]]
    info: list[dict[str, Any]]
    mu: float
    h: list[float]  # wall-normal spacing eta R / gap_cells per level
    values: dict[str, list[float]]  # quantity -> per level (coarsest first)
    gci: dict[str, Any]  # quantity -> verification.convergence.GCIResult (or None)

    @property
    def finest(self) -> dict[str, Any]:
        return self.results[-1]


def grid_values(res: Mapping[str, Any]) -> dict[str, float]:
    """The grid-study quantities of one run: speeds as magnitudes, and the one-point
    St_c = St (1 - e) (the e_RB inversion at this run's St)."""
    v = {k: abs(as_float(res.get(k))) for k in ("V_t", "V_c", "V_r")}
    for k in ("e", "t_c", "Vc_over_Vt", "minus_Vr_over_Vc", "St"):
        v[k] = as_float(res.get(k))
    v["stc_point"] = v["St"] * (1.0 - v["e"])
    return v


def level_uncertainty(values: Sequence[float], h: Sequence[float], level: int
                      ) -> tuple[float, str]:
    """Absolute numerical uncertainty of ``values[level]`` from three levels (coarsest first,
    spacings ``h``, refinement ratio constant or not): for the middle level (``level = 1``)
    Celik's GCI_23 band ``GCI_23 |phi_2|``; for the coarsest (``level = 0``) ``Fs |phi_3 -
    phi_ext21|`` with the finer two's Richardson value; either only when the levels converge
    monotonically, else (and for NaN) the spread of the three levels. Returns (value, how)."""
    from verification.convergence import gci

    if level not in (0, 1):
        raise ValueError(f"level must be 0 (coarsest) or 1 (middle); got {level!r}")
    v = [float(x) for x in values]
    if not all(math.isfinite(x) for x in v):
        return math.nan, "spread"
    res = gci(v[::-1], h=list(h)[::-1])
    if res.convergence != "monotonic":
        return float(np.ptp(v)), "spread"
    if level == 1:
        return res.gci_coarse * abs(v[1]), "GCI"
    return res.safety_factor * abs(v[0] - res.phi_ext21), "Richardson"


def grid_study(p: Mapping[str, Any], ctx: Any = None) -> GridStudy:
    from verification.convergence import gci

    base = base_scene(p["base"], **p.get("overrides", {}))
    mu = fixed_viscosity(base, p["target_stokes"])
    levels = [tuple(lv) for lv in p["levels"]]
    scenes = [grid_scene(base, mu, *lv) for lv in levels]
    results, info = run_scenes(scenes, ctx, desc="grid levels")
    h = [s.contact.eta * s.body.radius / s.grid.gap_cells for s in scenes]
    per = [grid_values(r) for r in results]
    values = {q: [d[q] for d in per] for q in (*GRID_QUANTITIES, "St")}
    out: dict[str, Any] = {}
    for q in GRID_QUANTITIES:
        phi = values[q][::-1]  # finest first
        out[q] = gci(phi, h=h[::-1]) if all(math.isfinite(x) for x in phi) else None
    return GridStudy(levels, scenes, results, info, mu, h, values, out)


def plain_log_ticks(ax: Any, axes: str = "x") -> None:
    """Plain numbers on log axes (10, 20, 50, ... rather than overlapping 2x10^1 labels)."""
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    for name in axes:
        axis = ax.xaxis if name == "x" else ax.yaxis
        fmt = ScalarFormatter()
        fmt.set_scientific(False)
        axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(fmt)
        axis.set_minor_formatter(NullFormatter())
