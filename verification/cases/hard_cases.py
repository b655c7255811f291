"""Case ``hard-cases``: the solver on the hard cases, each with its own expectation.

Every sub-case states beforehand what a correct solver must do with it: either run it
stably and accurately, or refuse it early (before running, or at the first step that shows
the problem) with a message that names the cause and what to change. The case measures what
happened, compares it with the expectation, and counts

- ``n_stable``: ran to its physical end, no NaN, checks of accuracy met;
- ``n_refused``: refused or stopped with a stated reason (``SceneError`` before running,
  ``SimulationError`` of kind "unstable-dt" / "wall-reached"), as expected;
- ``n_warned``: accepted with a warning naming the resolution it lacks (and then run);
- ``n_failed``: a crash (an exception other than the solver's stated refusals), a NaN, or a
  wrong answer that nothing flagged. Acceptance: ``n_failed == 0`` and every outcome equals
  its expectation (``n_mismatch == 0``).

Base scene. ``scenes/seed-rebound-quick.toml`` (15 cells per diameter, 10 cells across
``eta R``, ``eta = 0.01``, ``alpha = 1``, PVC, ``target_stokes = 40``) with a shortened fall:
release from 10 R in a 20 R x 20 R half domain (quick tier; the full tier uses the seed's
resolution, 30 cells per diameter and 20 across ``eta R``, and a 15 R release).

Reference of the runs. Unless a sub-case says otherwise, the same scene with the time step
halved everywhere (advective and body CFL halved, twice the steps per contact). A run is
*accurate* when ``V_t`` is within 2 % and ``e`` within 5 % of that reference (tolerances
fixed before the runs, above the dt-halving differences of the seed scene at
``rho_p/rho_f = 8``, which T-HARD-2 reports).

Sub-cases.

1. Density ratio ``rho_p/rho_f`` in {8, 2, 1.5, 1.2, 1.05}, at the same target St = 40 (so
   the viscosity, and Re = 9 St rho_f/(rho_p + rho_f), change with the ratio). Expected:
   stable and accurate. The explicit coupling of a free body is linearly unstable when the
   added mass exceeds the body's mass, ``m_a/m = C_M rho_f/rho_p > 1``; ``C_M = 1`` far from
   walls, and near a plane wall it grows: for potential flow
   ``C_M(d) = 2 sinh^2(a) sum_{n>=1} csch^2(n a) - 1``, ``cosh a = d/R`` (image doublets;
   ``1 + R^2/(2 d^2)`` far away, ``pi^2/3 - 1 = 2.29`` at contact; ``theory.added_mass``).
   So ratios below ~2.3 are
   beyond that limit in the last part of the approach. Measured: the effective ``C_M`` of the
   run itself, at the instant of largest compression of the contact (``V = 0``: no
   lubrication force, the hydrodynamic force is the added-mass reaction ``-m_a dV/dt``, with
   ``dV/dt`` from the body equation), hence ``m_a/m`` where the coupling is hardest; the
   oscillations of the hydrodynamic force before the contact, in units of the buoyant
   weight ``W``, split at the largest one-step drop of dt (where the contact step limit
   takes over): two-step sawtooth amplitude (the signature of an added-mass instability),
   total variation in excess of a monotone force, number of local extrema, the drop factor
   and the force excursion after it (T-HARD-3, for every run that reaches a contact).
   ``V_t`` is also compared with the drag-balance estimate (theory/drag.py) used to set the
   viscosity; the 10 R fall does not reach the plateau, so that ratio is reported, not
   checked.
2. Stiff contact ``alpha = 0.1`` (100x stiffer spring, 10x shorter contact): expected stable
   and accurate. Soft contact ``alpha = 20`` (400x softer): the overlap may exceed the
   cut-off ``eta R``, i.e. the body would reach the wall: expected either stopped with kind
   "wall-reached" and a message that says what to change (lower alpha, stiffer material,
   larger eta), or a finished run whose gap stays positive at every step; which one happened
   is reported, with the overlap estimate ``V_c sqrt(m/k_n)`` of the undamped spring. The
   same soft contact is run at St = 500 too (sub-case ``alpha-20-st-500``, the high-Re scene
   below: three times the impact speed, far less lubrication damping), with the same
   expectation; at St = 40 the squeeze film alone may keep the wall away (its resistance
   grows as ``gap^-3/2``), at St = 500 much less so.
3. Small cut-off ``eta = 1e-3`` on a grid that does not resolve it: a banded grid made for
   ``eta = 0.01`` (5 cells across eta R, valid there), a uniform grid, and the rebound grid
   with ``gap_cells = 2``: expected refused by the scene validation before anything runs, the
   error naming the keys and the cells (or spacing, or ``ny``) needed. The rebound grid with
   ``gap_cells = 10`` (10 cells across the new, smaller ``eta R``): expected accepted with a
   warning (20 advised), and then a physical answer: at this St the seed's closed form
   ``V_c/V_t = 1 - St_c/St``, ``St_c = 8/(3 sqrt 2) eta^-1/2 = 59.6``, says no rebound
   (St < St_c), so the run must end without a rebound and with the gap open.
4. High Reynolds number: ``target_stokes = 500`` (Re = St at rho_p/rho_f = 8), released
   from 30 R (to reach Re near 500), symmetric half domain: expected stable (no blow-up) and
   physical, ``0 < e < 1`` with a rebound; accuracy against the dt-halved run.
5. A user-forced time step above the stable limit (``[run] dt = 1e-3 s`` on the base
   scene): expected stopped with kind "unstable-dt" before any non-finite value, the
   message stating the largest stable dt (checked: below the forced dt, equal to
   ``dt/CFL`` at the reported CFL).
6. Released in contact (gap ``0.5 eta R``, at rest): expected contact onset at ``t = 0``
   with ``k_n > 0`` (from the floor on the onset speed, ``1e-3 sqrt(g R)``), pushed out by
   the spring (an "end" event, upward exit), no NaN, the wall never reached, and the exit
   speed bounded by the spring's stored energy, ``|V| <= omega delta_0``,
   ``omega = sqrt(k_n/m)`` (gravity and the fluid can only take energy away). Released
   exactly at the cut-off (gap ``= eta R``, at rest): expected the contact starts at the
   first step (onset event at ``t = 0``, ``V_c = 0``), the body sinks into the spring toward
   ``delta_eq = W/k_n``, with the overlap bounded by ``2 delta_eq`` (the undamped spring
   loaded from rest overshoots to twice the static overlap) and ``|V| <= omega delta_eq``;
   no NaN, the wall never reached.
7. Round-off sensitivity (the cross-machine tolerance): the ratio-8 scene with the release
   height perturbed by ``+-1e-15`` relative (a few ulps; the rebound grid, which is built
   from it, moves by round-off too). Expected: ``e`` and ``V_t`` move by at most 1e-6
   relative (reproducible to six digits on another CPU or BLAS); measured: how far they
   move. Runs on one machine are bitwise reproducible (``tests/test_determinism.py``).
8. Over-damped contact (``overdamped-contact``): the corrected film (``[lubrication]``, ``[grid]
   wall_band = false``, ``verification.rebound_study.corrected_scene``) at ``eta = 1e-4``,
   target St 500, ``alpha = 1``, released from 3 R in a 6 R x 10 R half domain: the film's
   damping at the cut-off, ``c ~ eta^-3/2``, is 2.5 times the critical damping of the soft
   spring, so the contact never ends, the disc comes to rest in it (creeping at the
   contact's time step). Expected: finished as "settled" (an onset, no end event), ``e = 0``
   with ``V_c/V_t`` measured, within :data:`SETTLE_MAX_T0` natural times ``pi sqrt(m/k_n)``
   of the onset (the stop needs one at rest), no NaN, the gap open (a regression, no stop,
   ends at ``max_steps``).

Tables. T-HARD-1 (sub-case, expectation, outcome, message (shortened), error, wall time,
steps); T-HARD-2 (density ratios: St, Re, V_t and e with their errors against dt/2, V_t over
the drag estimate, added mass at the largest compression); T-HARD-3 (force oscillations of
every run that reaches a contact). Figure ``hard_cases_density_ratio``: ``F_h/W`` and
``V/|V_t|`` against the gap for the density ratios. Every run goes through
:func:`verification.sweep.run_sweep` (local single-threaded workers, cached); the record
gives the runs' wall and CPU times.
"""

from __future__ import annotations

import math
import re
import time
import traceback
from typing import Any

import numpy as np

from theory.added_mass import wall_added_mass_coefficient
from verification.case import register

R_TOL_VT = 0.02  # accurate: |V_t - V_t,ref| / |V_t,ref| <= 2 %
R_TOL_E = 0.05  # accurate: |e - e_ref| / e_ref <= 5 %
ROUNDOFF_TOL = 1e-6  # a 1e-15 perturbation may move e, V_t by at most this (relative)
FORCED_DT = 1e-3  # the user-forced step of sub-case 5 (s)
SOFT_STIFF = (0.1, 20.0)  # alpha: stiff, soft
ETA_WARNED = {"contact.eta": 1e-3, "grid.gap_cells": 10}  # accepted, warned (< 20)
DROP_MIN = 2.0  # a one-step dt drop by more than this is abrupt (the driver shrinks by ~1.1-1.5)
EPS_STEP = 1e-16  # round-off injected per step on another machine (relative, ~eps/2)
SERIES_COLUMNS = ("t", "y", "v", "gap", "Fy", "F_contact", "dt", "cfl")
# sub-case 8: the over-damped contact must stop within this many pi sqrt(m/k_n) of its onset
SETTLE_MAX_T0 = 10.0
OVERDAMPED = {"domain.x_max": 0.006, "domain.y_max": 0.01, "body.y": 0.003,
              "fluid.target_stokes": 500.0, "contact.eta": 1e-4, "contact.alpha": 1.0,
              "run.max_steps": 5000}

PARAMS = {
    "quick": {
        "base": {"domain.y_max": 0.02, "body.y": 0.01},
        "high_re": {"fluid.target_stokes": 500.0},  # the quick scene's 30 R release
        "contact_domain": {"domain.x_max": 0.006, "domain.y_max": 0.006},
        "ratios": [8.0, 2.0, 1.5, 1.2, 1.05],
        "roundoff_on": ["rho-8"],
        "overdamped_cells_per_diameter": 15.0,
        "workers": 2,
    },
    "full": {
        "base": {"domain.y_max": 0.03, "body.y": 0.015, "grid.cells_per_diameter": 30,
                 "grid.gap_cells": 20, "grid.x_gap_cells_per_radius": 100},
        "high_re": {"fluid.target_stokes": 500.0, "domain.y_max": 0.05, "body.y": 0.04,
                    "grid.cells_per_diameter": 30, "grid.gap_cells": 20,
                    "grid.x_gap_cells_per_radius": 100},
        "contact_domain": {"domain.x_max": 0.006, "domain.y_max": 0.006,
                           "grid.cells_per_diameter": 30, "grid.gap_cells": 20,
                           "grid.x_gap_cells_per_radius": 100},
        "ratios": [8.0, 2.0, 1.5, 1.2, 1.1, 1.05],
        "roundoff_on": ["rho-8", "re-500"],
        "overdamped_cells_per_diameter": 30.0,
        "workers": 2,
    },
}


# --- the runner (executed in the sweep's workers) ----------------------------------------------

def run_probe(task: dict[str, Any]) -> dict[str, Any]:
    """Run one scene (``task["scene"]``: a canonical scene dict) the way ``run_scene`` and the
    CLI do (stated ``SimulationError`` -> a record with its kind), but also catch any other
    exception (a crash: recorded with its traceback, never hidden) and return the time
    series needed for the diagnostics."""
    from core.scene import parse_scene
    from core.simulation import Simulation, SimulationError

    scene = parse_scene(task["scene"])
    out: dict[str, Any] = {"label": task.get("label"), "crash": None, "stop_step": None}
    t0 = time.perf_counter()
    sim = Simulation.from_scene(scene)
    out["initial_events"] = [_event(e) for e in sim.body.events]
    try:
        sim.run(progress=False)
        out["status"], out["message"] = sim.status, sim.message
    except SimulationError as exc:
        out["status"], out["message"], out["stop_step"] = exc.kind, str(exc), exc.step
    except Exception as exc:  # noqa: BLE001 - a crash is a finding, recorded with its place
        out["status"], out["message"] = sim.status, sim.message
        out["crash"] = {"where": "Simulation.run", "error": f"{type(exc).__name__}: {exc}",
                        "traceback": traceback.format_exc()}
    out["wall_time_s"] = time.perf_counter() - t0
    try:
        res = sim.results()
    except Exception as exc:  # noqa: BLE001
        res = None
        if out["crash"] is None:
            out["crash"] = {"where": "Simulation.results",
                            "error": f"{type(exc).__name__}: {exc}",
                            "traceback": traceback.format_exc()}
    out["results"] = res
    out["steps"] = int(sim.state.step)
    out["t"] = float(sim.state.t)
    out["events"] = [_event(e) for e in sim.body.events]
    b = sim.body
    out["mass"], out["buoyant_weight"], out["radius"] = b.mass, b.buoyant_weight, b.radius
    out["rho_p"], out["rho_f"], out["mu"] = b.density, sim.rho_f, sim.mu
    out["eta"] = b.contact.eta if b.contact is not None else None
    out["estimated_terminal_velocity"] = scene.estimated_terminal_velocity
    bs = sim.body_state
    out["final_state"] = {"y": bs.y, "v": bs.v, "in_contact": bool(bs.in_contact),
                          "k_n": bs.k_n}
    ser = sim.series_arrays()
    out["series"] = {k: [float(x) for x in ser[k]] for k in SERIES_COLUMNS}
    out["finite"] = bool(all(np.all(np.isfinite(ser[k])) for k in SERIES_COLUMNS)) and all(
        math.isfinite(q) for q in (bs.y, bs.v))
    return out


def _event(e) -> dict[str, Any]:
    return {"kind": e.kind, "t": float(e.t), "y": float(e.y), "v": float(e.v),
            "k_n": float(e.k_n), "t_h": float(e.t_h)}


# --- physics helpers -------------------------------------------------------------------------

def _arrays(rec: dict[str, Any]) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=float) for k, v in rec["series"].items()}


def _onset_index(s: dict[str, np.ndarray]) -> int:
    fc = s["F_contact"]
    idx = np.flatnonzero(fc != 0.0)
    return int(idx[0]) if idx.size else len(fc)


def _wiggles(F: np.ndarray, W: float) -> tuple[float, float, float]:
    """(two-step sawtooth amplitude, total variation in excess of a monotone series /2,
    number of local extrema) of a force series, the first two in units of W."""
    if F.size < 3:
        return 0.0, 0.0, 0.0
    d2 = F[2:] - 2.0 * F[1:-1] + F[:-2]
    dF = np.diff(F)
    tv_excess = (float(np.sum(np.abs(dF))) - abs(F[-1] - F[0])) / (2.0 * W)
    n_ext = float(np.sum(np.sign(dF[1:]) * np.sign(dF[:-1]) < 0))
    return float(np.max(np.abs(d2)) / 4.0 / W), tv_excess, n_ext


def force_oscillations(rec: dict[str, Any]) -> dict[str, float]:
    """Oscillations of the hydrodynamic force F_h before the contact onset, in units of the
    buoyant weight W (``F_h = W`` at the terminal velocity), split at the largest
    step-to-step drop of dt: the approach (from the third step, after the start from rest,
    to the drop) and after the drop (to the onset). Sawtooth: ``max |F_{n+1} - 2 F_n +
    F_{n-1}| / 4``, the amplitude of a two-step oscillation (the signature of an added-mass
    instability of the coupling); TV excess: half the total variation beyond that of a
    monotone series (the sum of the amplitudes of the wiggles); excursion after the drop:
    ``max |F - F_before|`` over the steps after it."""
    s = _arrays(rec)
    W = abs(rec["buoyant_weight"])
    k_on = _onset_index(s)
    F, dt = s["Fy"][:k_on], s["dt"][:k_on]
    keys = ("saw2_approach", "tv_excess_approach", "n_extrema_approach", "saw2_after_drop",
            "tv_excess_after_drop", "excursion_after_drop", "dt_drop_factor",
            "dt_drop_gap_over_eta_r", "steps_after_drop", "max_abs_F")
    out = dict.fromkeys(keys, math.nan)
    if F.size < 6:
        return out
    ratio = dt[1:-1] / dt[2:]  # drops from the third step on
    j = int(np.argmax(ratio)) + 2  # dt[j] is the first step after the largest drop
    if ratio[j - 2] < DROP_MIN:
        j = F.size  # no abrupt drop (only the driver's gentle shrinking): all is approach
    out["saw2_approach"], out["tv_excess_approach"], out["n_extrema_approach"] = \
        _wiggles(F[2:j], W)
    out["max_abs_F"] = float(np.max(np.abs(F[2:])) / W)
    out["dt_drop_factor"] = float(np.max(ratio))
    if j < F.size:
        out["dt_drop_gap_over_eta_r"] = float(s["gap"][j] / (rec["eta"] * rec["radius"]))
        out["steps_after_drop"] = float(F.size - j)
        out["saw2_after_drop"], out["tv_excess_after_drop"], _ = _wiggles(F[j - 1:], W)
        out["excursion_after_drop"] = float(np.max(np.abs(F[j:] - F[j - 1])) / W)
    return out


def added_mass_at_compression(rec: dict[str, Any]) -> dict[str, float]:
    """Effective added mass at the largest compression of the first contact, where V = 0:
    ``m_a = -F_h / (dV/dt)``, ``m dV/dt = F_h + F_c - W`` (interpolated to V = 0 between the
    two steps around the sign change of V)."""
    s = _arrays(rec)
    m, W, R = rec["mass"], rec["buoyant_weight"], rec["radius"]
    v, F, fc, gap = s["v"], s["Fy"], s["F_contact"], s["gap"]
    out = {"ma_over_m": math.nan, "C_M_wall": math.nan, "gap_over_R_at_compression": math.nan,
           "C_M_potential": math.nan}
    inc = np.flatnonzero(fc != 0.0)
    if inc.size < 2:
        return out
    turn = [i for i in inc[1:] if v[i - 1] < 0.0 <= v[i] and fc[i - 1] != 0.0]
    if not turn:
        return out
    i = turn[0]
    vals = []
    for j in (i - 1, i):
        a = (F[j] + fc[j] - W) / m
        vals.append(-F[j] / a / m)
    w = -v[i - 1] / (v[i] - v[i - 1])
    ratio = (1 - w) * vals[0] + w * vals[1]
    g = (1 - w) * gap[i - 1] + w * gap[i]
    out["ma_over_m"] = float(ratio)
    out["C_M_wall"] = float(ratio * rec["rho_p"] / rec["rho_f"])
    out["gap_over_R_at_compression"] = float(g / R)
    # potential flow at the same gap (motion normal to the wall; an overlap counts as touching)
    out["C_M_potential"] = float(wall_added_mass_coefficient(max(g / R, 0.0)))
    return out


def _rel(a: float | None, b: float | None) -> float:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return math.nan
    return abs(a - b) / abs(b)


def _res(rec: dict[str, Any], key: str) -> float:
    r = rec.get("results") or {}
    v = r.get(key)
    return math.nan if v is None else float(v)


def _short(msg: str | None, n: int = 150) -> str:
    msg = (msg or "").replace("\n", " ")
    return msg if len(msg) <= n else msg[: n - 3] + "..."


# --- scenes ---------------------------------------------------------------------------------------

def _dt_halved(scene):
    r, c = scene.run, scene.contact
    over = {"run.cfl": 0.5 * r.cfl, "run.body_cfl": 0.5 * r.body_cfl}
    if c is not None:
        over["contact.steps_per_contact"] = 2 * c.steps_per_contact
    return scene.with_overrides(**over)


def _scenes(p: dict[str, Any]):
    """The run sub-cases: id -> (scene, reference scene or None)."""
    from core.scene import load_scene
    from verification.provenance import ROOT

    quick = load_scene(ROOT / "scenes" / "seed-rebound-quick.toml")
    base = quick.with_overrides(**p["base"])
    runs: dict[str, tuple[Any, Any]] = {}
    for ratio in p["ratios"]:
        s = base.with_overrides(**{"body.density": ratio * base.fluid.density})
        runs[f"rho-{ratio:g}"] = (s, _dt_halved(s))
    for alpha in SOFT_STIFF:
        s = base.with_overrides(**{"contact.alpha": alpha})
        runs[f"alpha-{alpha:g}"] = (s, _dt_halved(s) if alpha < 1 else None)
    s = quick.with_overrides(**p["high_re"])
    runs["re-500"] = (s, _dt_halved(s))
    runs["alpha-20-st-500"] = (s.with_overrides(**{"contact.alpha": 20.0}), None)
    runs["eta-1e-3-warned"] = (base.with_overrides(**ETA_WARNED), None)
    runs["forced-dt"] = (base.with_overrides(**{"run.dt": FORCED_DT}), None)
    R, eta = base.body.radius, base.contact.eta
    y_min = base.domain.y_min
    cd = {**p["contact_domain"], "run.stop": "t_end"}
    runs["released-in-contact"] = (base.with_overrides(
        **cd, **{"body.y": y_min + R + 0.5 * eta * R, "run.t_end": 2e-4}), None)
    runs["released-at-cutoff"] = (base.with_overrides(
        **cd, **{"body.y": y_min + (1.0 + eta) * R, "run.t_end": 5e-4}), None)
    from verification.rebound_study import corrected_scene

    runs["overdamped-contact"] = (corrected_scene(quick.with_overrides(**OVERDAMPED),
                                                  p["overdamped_cells_per_diameter"]), None)
    for sid in p["roundoff_on"]:
        s = runs[sid][0]
        for sign in (+1, -1):
            runs[f"{sid}:y{'+' if sign > 0 else '-'}1e-15"] = (s.with_overrides(
                **{"body.y": s.body.y * (1.0 + sign * 1e-15)}), None)
    return base, runs


def _refusal_scenes(base) -> dict[str, dict[str, Any]]:
    """Scenes that must be refused before running (eta = 1e-3 on grids that do not resolve
    eta R), each with the phrases its SceneError must contain."""
    R = base.body.radius
    y_mid, y_max = base.body.y, base.domain.y_max
    h_body = 2.0 * R / 15.0
    banded = {"grid.kind": "banded", "grid.ratio": 1.1,
              "grid.x_bands": [[0.0, 1.5 * R, 2.0 * R / 30.0]],
              "grid.y_bands": [[0.0, 2e-5, 2e-6],
                               [y_mid - 2.0 * R, min(y_mid + 2.0 * R, y_max), h_body]]}
    return {
        "eta-1e-3-banded": {
            "overrides": {**banded, "contact.eta": 1e-3},
            "valid_at_eta_0.01": banded,
            "needs": ["[grid] y_bands", "[contact] eta", "at least 4", "dy <="]},
        "eta-1e-3-uniform": {
            "overrides": {"grid.kind": "uniform", "grid.nx": 100, "grid.ny": 400,
                          "contact.eta": 1e-3},
            "needs": ["[grid] ny", "[contact] eta", "at least 4", "dy <=", "ny >="]},
        "eta-1e-3-gap-cells-2": {
            "overrides": {"grid.gap_cells": 2, "contact.eta": 1e-3},
            "needs": ["[grid] gap_cells = 2", "at least 4"]},
    }


# --- evaluation ----------------------------------------------------------------------------------

def _row(sid, expectation, outcome, ok, category, message, error, rec=None, **extra):
    return {"id": sid, "expectation": expectation, "outcome": outcome, "ok": bool(ok),
            "category": category, "message": message, "error": error,
            "wall_time_s": (rec or {}).get("wall_time_s", math.nan),
            "steps": (rec or {}).get("steps", 0), **extra}


def _basic_failure(rec: dict[str, Any]) -> str | None:
    """A crash or a NaN: a failure whatever the expectation."""
    if rec.get("status") == "exception":
        return f"runner raised: {rec.get('error')}"
    if rec.get("crash"):
        c = rec["crash"]
        return f"crash in {c['where']}: {c['error']}"
    if not rec.get("finite", False):
        return "non-finite values in the series"
    if rec.get("status") == "blow-up":
        return f"blow-up: {rec.get('message')}"
    return None


def _eval_stable(sid, rec, ref, expectation) -> dict[str, Any]:
    fail = _basic_failure(rec)
    vt, e = _res(rec, "V_t"), _res(rec, "e")
    gaps = np.asarray(rec.get("series", {}).get("gap", []), dtype=float)
    err_vt = err_e = math.nan
    if ref is not None and _basic_failure(ref) is None:
        err_vt, err_e = _rel(vt, _res(ref, "V_t")), _rel(e, _res(ref, "e"))
    error = f"V_t {100 * err_vt:.2f} %, e {100 * err_e:.2f} % vs dt/2"
    if fail:
        return _row(sid, expectation, f"FAILED: {fail}", False, "failed", _short(fail),
                    error, rec, err_vt=err_vt, err_e=err_e)
    problems = []
    if rec["status"] != "finished" or rec["message"] != "rebound":
        problems.append(f"status {rec['status']} ({_short(rec['message'], 80)})")
    if not (0.0 < e < 1.0):
        problems.append(f"e = {e:.4g} not in (0, 1)")
    if gaps.size and np.min(gaps) <= 0.0:
        problems.append("the gap closed")
    if not (err_vt <= R_TOL_VT):
        problems.append(f"V_t off by {100 * err_vt:.2f} % (> {100 * R_TOL_VT:g} %)")
    if not (err_e <= R_TOL_E):
        problems.append(f"e off by {100 * err_e:.2f} % (> {100 * R_TOL_E:g} %)")
    flagged = rec["status"] in ("unstable-dt", "wall-reached", "refused")
    if problems:
        cat = "refused" if flagged else "failed"
        return _row(sid, expectation, ("flagged: " if flagged else "WRONG, unflagged: ")
                    + "; ".join(problems), False, cat, _short(rec["message"]), error, rec,
                    err_vt=err_vt, err_e=err_e)
    outcome = (f"stable: rebound, e = {e:.4f}, V_t = {vt:.4g} m/s, St = "
               f"{_res(rec, 'St'):.4g}, Re = {_res(rec, 'Re'):.4g}, min gap "
               f"{_res(rec, 'min_gap_over_R'):.4g} R")
    return _row(sid, expectation, outcome, True, "stable", rec["message"], error, rec,
                err_vt=err_vt, err_e=err_e)


def _eval_soft(sid, rec) -> dict[str, Any]:
    exp = ('"wall-reached" naming what to change, or finished with the gap > 0 at every '
           "step")
    fail = _basic_failure(rec)
    m, R = rec["mass"], rec["radius"]
    onset = next((e for e in rec["events"] if e["kind"] == "onset"), None)
    est = (abs(onset["v"]) * math.sqrt(m / onset["k_n"]) / R) if onset else math.nan
    eta = rec["eta"]
    error = f"overlap estimate V_c sqrt(m/k_n) = {est:.3g} R vs eta = {eta:g}"
    if fail:
        return _row(sid, exp, f"FAILED: {fail}", False, "failed", _short(fail), error, rec,
                    overlap_estimate_over_R=est)
    gaps = np.asarray(rec["series"]["gap"], dtype=float)
    if rec["status"] == "wall-reached":
        msg = rec["message"]
        says = all(w in msg for w in ("lower alpha", "Young's modulus", "eta"))
        outcome = f"wall-reached at step {rec['stop_step']}" + (
            "; the message says what to change" if says else
            "; the message does NOT say what to change")
        return _row(sid, exp, outcome, says, "refused" if says else "failed", _short(msg),
                    error, rec, overlap_estimate_over_R=est, which="wall-reached")
    if rec["status"] == "finished" and gaps.size and np.min(gaps) > 0.0:
        outcome = (f"finished ({rec['message']}), min gap {np.min(gaps) / R:.3g} R > 0, "
                   f"e = {_res(rec, 'e'):.4g}")
        return _row(sid, exp, outcome, True, "stable", rec["message"], error, rec,
                    overlap_estimate_over_R=est, which="positive gap")
    outcome = (f"WRONG, unflagged: status {rec['status']}, min gap "
               f"{np.min(gaps) / R if gaps.size else math.nan:.3g} R")
    return _row(sid, exp, outcome, False, "failed", _short(rec["message"]), error, rec,
                overlap_estimate_over_R=est)


def _eval_refusal(sid, base, spec) -> dict[str, Any]:
    from core.scene import SceneError

    exp = "SceneError before running, naming the keys and the cells/spacing needed"
    t0 = time.perf_counter()
    pre = ""
    if "valid_at_eta_0.01" in spec:
        try:
            ok_scene = base.with_overrides(**spec["valid_at_eta_0.01"])
            pre = (f"(the same grid at eta = {base.contact.eta:g} is valid"
                   f"{', warned' if ok_scene.warnings else ''}) ")
        except SceneError as exc:
            pre = f"(the grid is invalid even at eta = {base.contact.eta:g}: {exc}) "
    try:
        base.with_overrides(**spec["overrides"])
    except SceneError as exc:
        msg = " ".join(exc.errors)
        missing = [w for w in spec["needs"] if w not in msg]
        wall = time.perf_counter() - t0
        ok = not missing and len(exc.errors) == 1
        outcome = pre + ("refused: one SceneError naming " + ", ".join(
            repr(w) for w in spec["needs"]) if ok else
            f"refused, but the message lacks {missing}")
        m = re.search(r"resolved by ([0-9.eE+-]+) cells", msg)
        err = f"{m.group(1)} cells across eta R" if m else "n/a"
        return {**_row(sid, exp, outcome, ok, "refused" if ok else "failed", _short(msg, 220),
                       err), "wall_time_s": wall, "steps": 0}
    except Exception as exc:  # noqa: BLE001
        return _row(sid, exp, f"FAILED: {type(exc).__name__}: {exc}", False, "failed",
                    _short(str(exc)), "n/a")
    return _row(sid, exp, "WRONG, unflagged: the scene was accepted", False, "failed", "",
                "n/a")


def _eval_eta_warned(sid, base, rec) -> dict[str, Any]:
    from core.scene import SceneError
    from theory import seed

    eta = ETA_WARNED["contact.eta"]
    St_c = float(seed.critical_stokes(eta))
    exp = (f"accepted with a warning (20 cells advised); no rebound since St < St_c = "
           f"{St_c:.3g}; gap open")
    try:
        scene = base.with_overrides(**ETA_WARNED)
        warned = [w for w in scene.warnings if "gap_cells = 10" in w and "20" in w]
    except SceneError as exc:
        return _row(sid, exp, f"refused: {exc}", False, "failed", _short(str(exc)), "n/a")
    fail = _basic_failure(rec)
    St = _res(rec, "St")
    closed = 1.0 - St_c / St if math.isfinite(St) else math.nan
    error = f"closed form V_c/V_t = 1 - St_c/St = {closed:.3g} (< 0: no contact)"
    if fail:
        return _row(sid, exp, f"FAILED: {fail}", False, "failed", _short(fail), error, rec)
    gaps = np.asarray(rec["series"]["gap"], dtype=float)
    rebounded = bool((rec.get("results") or {}).get("rebounded"))
    ok = bool(warned) and rec["status"] == "finished" and not rebounded and \
        gaps.size and np.min(gaps) > 0.0 and St < St_c
    outcome = (f"{'warned' if warned else 'NOT warned'}; {rec['status']} ({rec['message']}), "
               f"rebound: {'yes' if rebounded else 'no'}, e = {_res(rec, 'e'):.3g}, St = "
               f"{St:.3g}, min gap {np.min(gaps) / rec['radius']:.3g} R "
               f"({np.min(gaps) / (eta * rec['radius']):.3g} eta R)")
    cat = "warned" if ok else "failed"
    return _row(sid, exp, ("" if ok else "WRONG: ") + outcome, ok, cat,
                _short(warned[0] if warned else ""), error, rec)


def _eval_forced_dt(sid, rec) -> dict[str, Any]:
    exp = ('"unstable-dt" before any NaN, within a few steps of the CFL crossing 1, the '
           "largest stable dt stated")
    fail = _basic_failure(rec)
    if fail:
        return _row(sid, exp, f"FAILED: {fail}", False, "failed", _short(fail), "n/a", rec)
    msg = rec.get("message") or ""
    m = re.search(r"CFL = ([0-9.eE+-]+) > ([0-9.]+) \(largest stable dt here ~ "
                  r"([0-9.eE+-]+) s\)", msg)
    if rec["status"] != "unstable-dt" or not m:
        return _row(sid, exp, f"WRONG, unflagged: status {rec['status']}", False, "failed",
                    _short(msg), "n/a", rec)
    cfl, lim, dt_stable = (float(g) for g in m.groups())
    cfl_series = np.asarray(rec["series"]["cfl"], dtype=float)
    # steps recorded before the stop: all had CFL <= 1 (the failing step is not recorded)
    prior_max = float(np.max(cfl_series)) if cfl_series.size else 0.0
    consistent = abs(dt_stable - FORCED_DT * lim / cfl) <= 5e-3 * dt_stable
    ok = dt_stable < FORCED_DT and consistent and prior_max <= lim
    outcome = (f"unstable-dt at step {rec['stop_step']} (CFL {cfl:.3g}; the previous steps "
               f"had CFL <= {prior_max:.3g}); stated limit {dt_stable:.4g} s "
               f"{'=' if consistent else '!='} dt/CFL")
    return _row(sid, exp, outcome, ok, "refused" if ok else "failed", _short(msg),
                f"stated limit {dt_stable:.4g} s = {dt_stable / FORCED_DT:.3g} x forced dt",
                rec, dt_stable=dt_stable)


def _eval_release(sid, rec, at_cutoff: bool) -> dict[str, Any]:
    R, m, W = rec["radius"], rec["mass"], abs(rec["buoyant_weight"])
    eta = rec["eta"]
    if at_cutoff:
        exp = ("contact onset at t = 0 (V_c = 0, k_n > 0), sinks toward W/k_n with overlap "
               "<= 2 W/k_n and |V| <= omega W/k_n; no NaN, wall never reached")
    else:
        exp = ("contact onset at t = 0 with k_n > 0, pushed out (end event, V > 0) with "
               "|V| <= omega delta_0; no NaN, wall never reached")
    fail = _basic_failure(rec)
    first = rec["events"][0] if rec["events"] else None
    k_n = first["k_n"] if first else math.nan
    omega = math.sqrt(k_n / m) if k_n > 0 else math.nan
    s = _arrays(rec)
    y0_gap = eta * R * (1.0 if at_cutoff else 0.5)
    delta0 = eta * R - y0_gap  # initial overlap
    d_eq = W / k_n if k_n > 0 else math.nan
    vmax = float(np.max(np.abs(s["v"]))) if s["v"].size else math.nan
    overlap = float(eta * R - np.min(s["gap"])) if s["gap"].size else math.nan
    ends = [e for e in rec["events"] if e["kind"] == "end"]
    onset_t0 = first is not None and first["kind"] == "onset" and first["t"] == 0.0 and k_n > 0
    if at_cutoff:
        v_bound, o_bound = omega * d_eq, 2.0 * d_eq
        error = (f"|V|max = {vmax:.3g} m/s (bound {v_bound:.3g}), overlap max "
                 f"{overlap / d_eq:.3g} W/k_n (bound 2)")
    else:
        v_bound, o_bound = omega * delta0, delta0 * (1.0 + 1e-9)
        error = f"|V|max = {vmax:.3g} m/s = {vmax / v_bound:.3g} x omega delta_0 (bound 1)"
    extra = {"k_n": k_n, "v_max": vmax, "v_bound": v_bound, "overlap_max_over_R": overlap / R}
    if fail:
        outcome = f"FAILED: {fail}"
        if not rec.get("finite", True):
            return _row(sid, exp, outcome, False, "failed", _short(fail), error, rec, **extra)
        exit_text = f"pushed out, V_r = {ends[0]['v']:.3g} m/s" if ends else "no end event"
        phys = (f" (physics measured from the series: onset at t = 0: {onset_t0}, k_n = "
                f"{k_n:.3g} N/m^2, {exit_text}, {error})")
        return _row(sid, exp, outcome + phys, False, "failed", _short(fail), error, rec,
                    **extra)
    gaps = s["gap"]
    problems = []
    if not onset_t0:
        problems.append("no contact onset event at t = 0 with k_n > 0")
    if rec["status"] != "finished":
        problems.append(f"status {rec['status']}")
    if gaps.size and np.min(gaps) <= 0.0:
        problems.append("the wall was reached")
    if not vmax <= v_bound * (1.0 + 1e-6):
        problems.append(f"|V| = {vmax:.3g} above the energy bound {v_bound:.3g}")
    if not overlap <= o_bound * (1.0 + 1e-6):
        problems.append(f"overlap {overlap:.3g} m above {o_bound:.3g} m")
    if not at_cutoff and not (ends and ends[0]["v"] > 0.0):
        problems.append("not pushed out")
    if problems:
        return _row(sid, exp, "WRONG, unflagged: " + "; ".join(problems), False, "failed",
                    _short(rec["message"]), error, rec, **extra)
    if at_cutoff:
        outcome = (f"onset at t = 0, k_n = {k_n:.3g} N/m^2; in contact at t_end: "
                   f"{rec['final_state']['in_contact']}, final overlap "
                   f"{(eta * R - gaps[-1]) / d_eq:.3g} W/k_n")
    else:
        outcome = (f"onset at t = 0, k_n = {k_n:.3g} N/m^2; pushed out at t = "
                   f"{ends[0]['t']:.3g} s with V_r = {ends[0]['v']:.3g} m/s")
    return _row(sid, exp, outcome, True, "stable", rec["message"], error, rec, **extra)


def _eval_overdamped(sid, rec) -> dict[str, Any]:
    exp = (f'finished "settled" in contact (onset, no end; damping ratio > 1), e = 0, within '
           f"{SETTLE_MAX_T0:g} pi sqrt(m/k_n) of the onset; no NaN, gap open")
    fail = _basic_failure(rec)
    if fail:
        return _row(sid, exp, f"FAILED: {fail}", False, "failed", _short(fail), "n/a", rec)
    res = rec.get("results") or {}
    onset = next((e for e in rec["events"] if e["kind"] == "onset"), None)
    ends = [e for e in rec["events"] if e["kind"] == "end"]
    m = rec["mass"]
    t0 = math.pi * math.sqrt(m / onset["k_n"]) if onset and onset["k_n"] > 0 else math.nan
    c = (res.get("film") or {}).get("damping_at_cutoff") or math.nan
    zeta = c / (2.0 * math.sqrt(onset["k_n"] * m)) if math.isfinite(t0) else math.nan
    s = _arrays(rec)
    after = int(np.sum(s["t"] > onset["t"])) if onset else 0
    n_t0 = (rec["t"] - onset["t"]) / t0 if math.isfinite(t0) else math.nan
    error = (f"stopped {n_t0:.3g} pi sqrt(m/k_n) ({after} steps) after the onset; damping "
             f"ratio {zeta:.3g}")
    extra = {"natural_times": n_t0, "steps_after_onset": after, "damping_ratio": zeta}
    problems = []
    if (rec["status"], rec["message"]) != ("finished", "settled"):
        problems.append(f"status {rec['status']} ({_short(rec['message'], 80)})")
    if onset is None or ends:
        problems.append("no contact onset" if onset is None else "the contact ended")
    if _res(rec, "e") != 0.0 or not _res(rec, "Vc_over_Vt") > 0.0:
        problems.append(f"e = {_res(rec, 'e'):.3g}, V_c/V_t = {_res(rec, 'Vc_over_Vt'):.3g}")
    if not zeta > 1.0:
        problems.append(f"not over-damped (damping ratio {zeta:.3g})")
    if not n_t0 <= SETTLE_MAX_T0:
        problems.append(f"{n_t0:.3g} natural times after the onset (> {SETTLE_MAX_T0:g})")
    if s["gap"].size and np.min(s["gap"]) <= 0.0:
        problems.append("the wall was reached")
    if problems:
        return _row(sid, exp, "WRONG, unflagged: " + "; ".join(problems), False, "failed",
                    _short(rec["message"]), error, rec, **extra)
    outcome = (f"settled in contact at t = {rec['t']:.4g} s, e = 0, V_c/V_t = "
               f"{_res(rec, 'Vc_over_Vt'):.3g}, min gap {np.min(s['gap']) / rec['radius']:.3g} R")
    return _row(sid, exp, outcome, True, "stable", rec["message"], error, rec, **extra)


def _eval_roundoff(sid, rec, plus, minus) -> dict[str, Any]:
    exp = f"e, V_t move by <= {ROUNDOFF_TOL:g} relative"
    fails = [f for f in (_basic_failure(r) for r in (rec, plus, minus)) if f]
    if fails:
        return _row(sid, exp, f"FAILED: {fails[0]}", False, "failed", _short(fails[0]), "n/a")
    de = max(_rel(_res(r, "e"), _res(rec, "e")) for r in (plus, minus))
    dv = max(_rel(_res(r, "V_t"), _res(rec, "V_t")) for r in (plus, minus))
    dvr = max(_rel(_res(r, "V_r"), _res(rec, "V_r")) for r in (plus, minus))
    ya, dy = np.asarray(rec["series"]["y"]), 0.0
    for r in (plus, minus):
        yb = np.asarray(r["series"]["y"])
        n = min(ya.size, yb.size)
        dy = max(dy, float(np.max(np.abs(ya[:n] - yb[:n]))) / rec["radius"])
    ok = de <= ROUNDOFF_TOL and dv <= ROUNDOFF_TOL
    amp = max(de, dv, dvr) / 1e-15
    steps = int(rec.get("steps", 0))
    tol = 10.0 ** math.ceil(math.log10(max(amp * steps * EPS_STEP, 1e-16)))
    outcome = (f"|de|/e = {de:.2g}, |dV_t|/V_t = {dv:.2g}, |dV_r|/V_r = {dvr:.2g}, "
               f"max |dy| = {dy:.2g} R")
    wall = plus.get("wall_time_s", 0) + minus.get("wall_time_s", 0)
    return {**_row(sid, exp, ("" if ok else "TOO SENSITIVE: ") + outcome, ok,
                   "stable" if ok else "failed", "", f"{de:.2g} (e)", None),
            "wall_time_s": wall, "steps": plus.get("steps", 0) + minus.get("steps", 0),
            "de": de, "dv": dv, "dvr": dvr, "dy": dy, "amplification": amp,
            "tolerance": tol, "run_steps": steps, "re": _res(rec, "Re")}


# --- the case ----------------------------------------------------------------------------------

EXPECT_STABLE = "stable and accurate (V_t within 2 %, e within 5 % of dt/2), 0 < e < 1"


@register(
    "hard-cases",
    title="Hard cases: low density ratio, stiff and soft contact, small eta, high Re, "
          "a too-large step, bodies released in contact, an over-damped contact",
    reference="each sub-case's own expectation (stable and accurate against the same scene "
              "at half the time step, or a clear early refusal naming the cause); closed "
              "forms for the contact bounds (spring energy) and the no-rebound limit "
              "(St_c = 8/(3 sqrt 2) eta^-1/2)",
    params=PARAMS,
    headline="n_failed",
    tolerances={"n_failed": 0.0, "n_cases": 0.0, "n_stable": 0.0, "n_refused": 0.0},
)
def run(ctx) -> None:
    p = ctx.params
    base, runs = _scenes(p)
    recs, cpu = _run_all(ctx, p, runs)
    _evaluate(ctx, p, base, recs, cpu)


def _run_all(ctx, p, runs, cache_dir: Any = "default"):
    """Every run of the case through the sweep runner (parallel, cached); returns the
    records and the CPU time of each, by label."""
    from verification.cache import SWEEP_CACHE_ROOT
    from verification.sweep import run_sweep

    tasks = []
    for sid, (scene, ref) in runs.items():
        tasks.append({"label": sid, "scene": scene.to_dict()})
        if ref is not None:
            tasks.append({"label": sid + ":ref", "scene": ref.to_dict()})
    # longest first (the dt-halved, low-ratio runs), so the two workers finish together
    order = sorted(range(len(tasks)), key=lambda i: (":ref" not in tasks[i]["label"],
                                                     tasks[i]["label"]))
    res = run_sweep([tasks[i] for i in order], runner=run_probe, workers=p["workers"],
                    progress=ctx.progress, desc="hard-cases",
                    cache_dir=SWEEP_CACHE_ROOT if cache_dir == "default" else cache_dir)
    recs = {tasks[i]["label"]: r for i, r in zip(order, res, strict=True)}
    cpu = {tasks[i]["label"]: inf.get("cpu_time_s") for i, inf in zip(order, res.info,
                                                                        strict=True)}
    ctx.metric("sweep_wall_time_s", res.wall_time_s)
    ctx.metric("n_runs", len(tasks))
    ctx.metric("n_runs_cached", res.n_cached)
    return recs, cpu


def _evaluate(ctx, p, base, recs, cpu) -> None:
    rows: list[dict[str, Any]] = []
    ratio_rows = []
    for ratio in p["ratios"]:
        sid = f"rho-{ratio:g}"
        rec, ref = recs[sid], recs[sid + ":ref"]
        row = _eval_stable(sid, rec, ref, EXPECT_STABLE)
        am = added_mass_at_compression(rec) if rec.get("series") else {}
        vt_est = rec.get("estimated_terminal_velocity") or math.nan
        row.update(am=am, vt_over_est=abs(_res(rec, "V_t")) / vt_est)
        rows.append(row)
        ratio_rows.append((ratio, rec, ref, row))
    for alpha in SOFT_STIFF:
        sid = f"alpha-{alpha:g}"
        if alpha < 1:
            rows.append(_eval_stable(sid, recs[sid], recs[sid + ":ref"], EXPECT_STABLE))
        else:
            rows.append(_eval_soft(sid, recs[sid]))
    rows.append(_eval_soft("alpha-20-st-500", recs["alpha-20-st-500"]))
    for sid, spec in _refusal_scenes(base).items():
        rows.append(_eval_refusal(sid, base, spec))
    rows.append(_eval_eta_warned("eta-1e-3-warned", base, recs["eta-1e-3-warned"]))
    rows.append(_eval_stable("re-500", recs["re-500"], recs["re-500:ref"],
                             EXPECT_STABLE + ", no blow-up"))
    rows.append(_eval_forced_dt("forced-dt", recs["forced-dt"]))
    rows.append(_eval_release("released-in-contact", recs["released-in-contact"], False))
    rows.append(_eval_release("released-at-cutoff", recs["released-at-cutoff"], True))
    rows.append(_eval_overdamped("overdamped-contact", recs["overdamped-contact"]))
    for sid in p["roundoff_on"]:
        rows.append(_eval_roundoff(f"roundoff-{sid}", recs[sid], recs[f"{sid}:y+1e-15"],
                                   recs[f"{sid}:y-1e-15"]))
    for r in rows:
        if r["id"] in cpu:
            r["cpu_time_s"] = cpu[r["id"]]

    # force oscillations of every run that reached a contact
    osc = {}
    for sid in [f"rho-{r:g}" for r in p["ratios"]] + [f"alpha-{a:g}" for a in SOFT_STIFF] + \
            ["re-500", "alpha-20-st-500"]:
        rec = recs[sid]
        if rec.get("series") and any(e["kind"] == "onset" for e in rec.get("events", [])):
            osc[sid] = force_oscillations(rec)

    # --- metrics and checks
    cats = [r["category"] for r in rows]
    ctx.metric("n_cases", len(rows))
    ctx.metric("n_stable", cats.count("stable"))
    ctx.metric("n_refused", cats.count("refused"))
    ctx.metric("n_warned", cats.count("warned"))
    n_failed = ctx.metric("n_failed", cats.count("failed"))
    n_mismatch = ctx.metric("n_mismatch", sum(not r["ok"] for r in rows))
    ctx.check("n_failed", n_failed, "<=", 0)
    ctx.check("n_mismatch", n_mismatch, "<=", 0)
    for r in rows:
        ctx.check_true(f"{r['id']}_as_expected", r["ok"],
                       f"{r['id']}: expected {r['expectation']}; got {_short(r['outcome'], 200)}")
        for key in ("err_vt", "err_e"):
            if key in r and math.isfinite(r[key]):
                ctx.metric(f"{r['id']}_{key.replace('err_', '')}_rel_err", r[key])
    for ratio, _rec, _ref, row in ratio_rows:
        for k in ("ma_over_m", "C_M_wall", "C_M_potential"):
            v = row["am"].get(k, math.nan)
            if math.isfinite(v):
                ctx.metric(f"rho-{ratio:g}_{k}", v)
    for sid, o in osc.items():
        for k in ("saw2_approach", "tv_excess_approach", "dt_drop_factor",
                  "excursion_after_drop", "tv_excess_after_drop"):
            if math.isfinite(o[k]):
                ctx.metric(f"{sid}_force_{k}_over_W" if k != "dt_drop_factor" else
                           f"{sid}_{k}", o[k])
    tol_machine = math.nan
    for r in rows:
        if r["id"].startswith("roundoff-") and "de" in r:
            ctx.metric(f"{r['id']}_e_rel_change", r["de"])
            ctx.metric(f"{r['id']}_vt_rel_change", r["dv"])
            ctx.metric(f"{r['id']}_amplification", r["amplification"])
            tol_machine = max(r["tolerance"], 0.0 if math.isnan(tol_machine) else tol_machine)
    if math.isfinite(tol_machine):
        ctx.metric("cross_machine_rel_tolerance", tol_machine)
    od = next(r for r in rows if r["id"] == "overdamped-contact")
    for k in ("natural_times", "steps_after_onset", "damping_ratio"):
        if k in od and math.isfinite(od[k]):
            ctx.metric(f"overdamped-contact_{k}", float(od[k]))
    for r in rows:
        if r["id"].startswith("alpha-") and "which" in r:
            ctx.metric(f"{r['id']}_wall_reached", float(r["which"] == "wall-reached"))

    # --- tables
    ctx.table("T-HARD-1", f"Hard cases ({ctx.tier} tier): expectation, measured outcome, "
              "message (shortened), error against the stated reference, cost (wall time on "
              "the shared machine with 2 runs in parallel; steps)",
              ["sub-case", "expectation", "outcome", "message", "error", "wall time (s)",
               "steps"],
              [[r["id"], r["expectation"], r["outcome"], r["message"], r["error"],
                float(r["wall_time_s"]), int(r["steps"])] for r in rows],
              float_format="{:.3g}")
    t2 = []
    for ratio, rec, ref, row in ratio_rows:
        a = row["am"]
        t2.append([ratio, _res(rec, "St"), _res(rec, "Re"), _res(rec, "V_t"),
                   _res(ref, "V_t"), row["err_vt"], row["vt_over_est"], _res(rec, "e"),
                   _res(ref, "e"), row["err_e"], a.get("C_M_wall", math.nan),
                   a.get("C_M_potential", math.nan), a.get("ma_over_m", math.nan),
                   int(rec.get("steps", 0)), int(ref.get("steps", 0)),
                   float(rec.get("wall_time_s", math.nan))])
    ctx.table("T-HARD-2", "Density ratio at target St = 40: V_t and e against the dt/2 run, "
              "V_t over the drag-balance estimate (the short fall does not reach the "
              "plateau), effective added mass at the largest compression of the contact "
              "(C_M measured, potential-flow C_M at that gap, m_a/m = C_M rho_f/rho_p)",
              ["rho_p/rho_f", "St", "Re", "V_t (m/s)", "V_t dt/2", "V_t rel err",
               "V_t/V_t,est", "e", "e dt/2", "e rel err", "C_M wall", "C_M potential",
               "m_a/m", "steps", "steps dt/2", "wall (s)"], t2, float_format="{:.4g}")
    ctx.table("T-HARD-3", "Hydrodynamic force before the contact, in units of the buoyant "
              "weight W: wiggles during the approach, then the largest one-step drop of dt "
              "(where the contact step limit takes over) and the force after it (sawtooth = "
              "two-step oscillation amplitude; TV excess = summed wiggle amplitudes)",
              ["run", "sawtooth approach", "TV excess approach", "extrema approach",
               "dt drop (factor)", "at gap (eta R)", "steps after", "excursion after drop",
               "sawtooth after drop", "TV excess after drop", "max |F_h|/W"],
              [[sid, o["saw2_approach"], o["tv_excess_approach"], o["n_extrema_approach"],
                o["dt_drop_factor"], o["dt_drop_gap_over_eta_r"], o["steps_after_drop"],
                o["excursion_after_drop"], o["saw2_after_drop"], o["tv_excess_after_drop"],
                o["max_abs_F"]] for sid, o in osc.items()], float_format="{:.3g}")
    _figure(ctx, ratio_rows)
    _notes(ctx, rows, ratio_rows, osc, recs, tol_machine)


def _figure(ctx, ratio_rows) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ratio, rec, _ref, _row in ratio_rows:
        if not rec.get("series"):
            continue
        s = _arrays(rec)
        R, W = rec["radius"], abs(rec["buoyant_weight"])
        k = _onset_index(s)
        vt = abs(_res(rec, "V_t"))
        axes[0].semilogx(s["gap"][:k] / R, s["Fy"][:k] / W, lw=0.8,
                         label=f"rho_p/rho_f = {ratio:g}")
        axes[1].semilogx(s["gap"] / R, s["v"] / vt, lw=0.8, label=f"{ratio:g}")
    axes[0].set(xlabel="gap / R", ylabel="F_h / W (before the contact)", ylim=(-5, 40),
                title="hydrodynamic force (the spikes near eta R follow the dt drop)")
    axes[1].set(xlabel="gap / R", ylabel="V / |V_t|", title="velocity")
    axes[0].legend(fontsize=8)
    for a in axes:
        a.invert_xaxis()
        a.grid(alpha=0.3)
    ctx.figure("hard_cases_density_ratio", fig)


def _notes(ctx, rows, ratio_rows, osc, recs, tol_machine) -> None:
    byid = {r["id"]: r for r in rows}
    parts = []
    for ratio, _rec, _ref, row in ratio_rows:
        a = row["am"]
        parts.append(f"{ratio:g}: m_a/m = {a.get('ma_over_m', math.nan):.3g} (C_M = "
                     f"{a.get('C_M_wall', math.nan):.3g} at gap "
                     f"{a.get('gap_over_R_at_compression', math.nan):.3g} R; potential flow "
                     f"{a.get('C_M_potential', math.nan):.3g}), V_t err "
                     f"{100 * row['err_vt']:.2f} %, e err {100 * row['err_e']:.2f} %")
    ma = [r["am"].get("ma_over_m", math.nan) for _, _, _, r in ratio_rows]
    ma = [x for x in ma if math.isfinite(x)]
    worst = max(ma) if ma else math.nan
    stable = [f"{ratio:g}" for ratio, _, _, r in ratio_rows if r["category"] == "stable"]
    beyond = [f"{ratio:g}" for ratio, _, _, r in ratio_rows
              if r["am"].get("ma_over_m", 0.0) > 1.0]
    r0 = ratio_rows[0][1]
    y0 = r0["series"]["y"][0] / r0["radius"] if r0.get("series") else math.nan
    cm_far = (float(wall_added_mass_coefficient(max(y0 - 1.0, 0.0))) if math.isfinite(y0)
              else math.nan)
    cm_wall = max((r["am"].get("C_M_wall", 0.0) for *_, r in ratio_rows), default=math.nan)
    cm_pot = next((r["am"].get("C_M_potential", math.nan) for *_, r in ratio_rows
                   if r["am"].get("C_M_wall") == cm_wall), math.nan)
    ctx.note("Density ratio, where this coupling stands: the classic explicit coupling is "
             "linearly unstable once m_a/m = C_M rho_f/rho_p > 1. At the release height "
             f"({y0:.3g} R) the potential-flow C_M is {cm_far:.4g}, so the limit there is "
             f"rho_p/rho_f > {cm_far:.4g}; near the wall C_M grows: measured in the runs at "
             f"the largest compression of the contact (V = 0) it reaches {cm_wall:.3g} "
             f"(potential flow at that gap: {cm_pot:.3g}), so there the limit "
             f"would be rho_p/rho_f > {cm_wall:.3g}: m_a/m exceeds 1 for the ratios "
             f"{', '.join(beyond) or 'none'} and reaches {worst:.3g}. Stable and accurate: "
             f"{', '.join(stable) or 'none'} (of {len(ratio_rows)}): this predictor-corrector "
             "with the internal-inertia term is not bound by that limit in these runs. Per "
             "ratio: " + "; ".join(parts) + ".")
    if osc:
        ap = max(o["saw2_approach"] for o in osc.values())
        tva = max(o["tv_excess_approach"] for o in osc.values())
        after = {k: o for k, o in osc.items() if math.isfinite(o["excursion_after_drop"])}
        text = (f"Force oscillations (T-HARD-3): during the approach the force is smooth, "
                f"two-step sawtooth at most {ap:.3g} W and summed wiggles at "
                f"most {tva:.3g} W over the whole fall, in every run: no sign of an added-mass "
                "instability. ")
        if after:
            worst_k = max(after, key=lambda k: after[k]["excursion_after_drop"])
            wo = after[worst_k]
            text += (f"The oscillations come after the one-step drop of dt where the contact "
                     f"step limit alpha T_H/N_c takes over (at gap ~"
                     f"{wo['dt_drop_gap_over_eta_r']:.3g} eta R): the drop factor ranges "
                     f"{min(o['dt_drop_factor'] for o in after.values()):.3g}-"
                     f"{max(o['dt_drop_factor'] for o in after.values()):.3g} and the force "
                     f"excursion after it "
                     f"{min(o['excursion_after_drop'] for o in after.values()):.3g}"
                     f"-{wo['excursion_after_drop']:.3g} W (worst: {worst_k}), larger for larger "
                     "drops (low density ratio, stiff contact; in units of W it also grows as "
                     "W ~ (rho_p - rho_f) falls). ")
            ok = [k for k in after if byid.get(k, {}).get("category") == "stable"]
            text += (f"The runs with it ended stable and accurate: {', '.join(ok) or 'none'} "
                     f"(of {len(after)}).")
        ctx.note(text)
    for sid in [f"alpha-{a:g}" for a in SOFT_STIFF if a >= 1] + ["alpha-20-st-500"]:
        soft = byid.get(sid)
        if soft:
            ctx.note(f"Soft contact {sid}: {soft['outcome']} ({soft['error']}).")
    ro = [r for r in rows if r["id"].startswith("roundoff-") and "de" in r]
    if ro:
        ctx.note("Cross-machine tolerance: on one machine the runs are bitwise reproducible "
                 "(tests/test_determinism.py). A 1e-15 relative perturbation of the release "
                 "height (a round-off difference of another CPU or BLAS) moves "
                 + "; ".join(f"{r['id'][9:]}: e by {r['de']:.2g}, V_t by {r['dv']:.2g}, V_r by "
                             f"{r['dvr']:.2g} (relative), y by at most {r['dy']:.2g} R "
                             f"(amplification {r['amplification']:.3g} over {r['run_steps']} "
                             "steps)" for r in ro)
                 + ". The flow (Re = " + ", ".join(f"{r['re']:.3g}" for r in ro)
                 + ") is not chaotic: round-off is amplified by a few decades, not "
                 "exponentially. Another machine injects round-off (~1e-16) at "
                 "every step; summed over the steps and amplified as measured, results on "
                 f"another machine should agree to {tol_machine:.0e} relative in e, V_t, V_c, "
                 "V_r (amplification x steps x 1e-16, rounded up to a power of ten), far below "
                 "the discretization error (the dt/2 differences above): compare across "
                 "machines with that relative tolerance, never bitwise.")
    fails = [r for r in rows if not r["ok"]]
    if fails:
        ctx.note("Not as expected: " + "; ".join(f"{r['id']}: {r['outcome']}" for r in fails))
    for k, v in recs.items():
        c = v.get("crash")
        if c:
            tb = c["traceback"].strip().splitlines()
            ctx.note(f"Crash in run {k}: {c['error']} in {c['where']}; last frames: "
                     + " | ".join(line.strip() for line in tb[-4:]))
