"""Derived results of a settling-and-rebound run, with the seed's definitions.

- ``V_t``: the terminal velocity: the plateau when one is reached, else "the maximum
  (negative) velocity before the cylinder starts to decelerate" (seed) - both are the most
  negative velocity before contact onset (or before the end, without contact).
- ``V_c``, ``V_r``: velocities at contact onset and end (events located inside a step).
- ``V_gap_1R``, ``V_gap_0p1R``: the velocity where the gap first closes to ``R`` and to
  ``0.1 R`` before contact onset (linear in the gap between samples; nan if never reached):
  they split the approach's loss into an outer part and a thin-film part, which the
  lubrication theory predicts on its own.
- ``e = -V_r / V_t``; ``t_c``: contact duration; ``Re = rho_f D |V_t| / mu``,
  ``St = rho* D |V_t| / (9 mu)`` with ``rho* = rho_p + C_M rho_f`` (``C_M = 1``), from
  :mod:`theory.dimensionless` (the closed forms' definitions, the same bits).

What a number means depends on why the run stopped (``status``, ``message``; the vocabulary
of ``scenes/README.md``, "Results of a run"), so a run that did not measure ``e`` never shows
one:

- ``e`` (with ``minus_Vr_over_Vc`` and ``tc_Vt_over_D``) is a number only when the run
  measured it: a finished run whose contact ended (``e = -V_r/V_t``), or a finished run that
  settled without contact (``e = 0``: the seed's "no rebound") or at rest in a contact that
  never ended (``"settled"`` with an onset, over-damped: ``e = 0``, ``-V_r/V_c = 0``, no
  ``t_c``). Anything else (no contact yet, still in contact, a limit or an interrupt before
  the stop condition, a failure) gives NaN (``null`` in ``results.json``). ``e_reason`` says
  which.
- ``Vc_over_Vt`` is a number with a contact onset (a run settled in contact too), 0 for a
  run settled without contact, NaN otherwise.
- ``V_t`` (and ``Re``, ``St``) is NaN without contact when the fastest sample is the last one
  and there is no plateau: the body was still accelerating, it has no terminal velocity
  yet. ``V_t_reason`` says how ``V_t`` was taken.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from theory.dimensionless import reynolds_number, stokes_number

# a plateau: the velocity stays within this fraction of V_t over PLATEAU_SPAN D/V_t
PLATEAU_TOL = 0.01
PLATEAU_SPAN = 2.0
# gaps (in R) at which the approach velocity is recorded
APPROACH_GAPS = {"V_gap_1R": 1.0, "V_gap_0p1R": 0.1}
# e_reason of a measured e starts with one of these (every other reason means e = NaN)
MEASURED = ("measured", "settled")
FAILURES = ("blow-up", "unstable-dt", "wall-reached", "refused", "not-converged")


def velocity_at_gap(gap: np.ndarray, v: np.ndarray, level: float) -> float:
    """The velocity where ``gap`` first falls to ``level``, linear between samples."""
    below = np.flatnonzero(gap <= level)
    if below.size == 0:
        return math.nan
    k = int(below[0])
    if k == 0:
        return float(v[0])
    g0, g1 = gap[k - 1], gap[k]
    w = (g0 - level) / (g0 - g1) if g0 != g1 else 1.0
    return float(v[k - 1] + w * (v[k] - v[k - 1]))


def derived_results(series: dict[str, np.ndarray], events: list, *, radius: float,
                    rho_p: float, rho_f: float, mu: float, C_M: float = 1.0,
                    status: str = "finished", message: str = "",
                    has_contact: bool = True) -> dict[str, Any]:
    """The derived results of a free body's run; ``status``, ``message``: why the run
    stopped (see the module docstring: they decide whether ``e`` was measured)."""
    t, v = series["t"], series["v"]
    onset = next((e for e in events if e.kind == "onset"), None)
    end = next((e for e in events if e.kind == "end"), None)
    before = t < onset.t if onset is not None else np.ones_like(t, dtype=bool)
    out: dict[str, Any] = {}
    if not np.any(before) or np.min(v[before]) >= 0.0:
        out["V_t"] = math.nan
        out["V_t_reason"] = "the body never moved toward the wall before the stop"
    else:
        k = int(np.argmin(np.where(before, v, np.inf)))
        vt = float(v[k])
        out["V_t"] = vt
        D = 2.0 * radius
        span = PLATEAU_SPAN * D / abs(vt)
        near = before & (np.abs(v - vt) <= PLATEAU_TOL * abs(vt))
        out["plateau"] = bool(np.any(near) and (t[near].max() - t[near].min()) >= span)
        out["Re"] = float(reynolds_number(rho_f, D, abs(vt), mu))
        out["St"] = float(stokes_number(rho_p, rho_f, D, abs(vt), mu, C_M))
        measured, out["V_t_reason"] = _terminal_velocity_reason(
            out["plateau"], onset is not None, k == int(np.flatnonzero(before)[-1]))
        if not measured:
            out["V_t"] = out["Re"] = out["St"] = math.nan
    out["contact"] = onset is not None
    out["rebounded"] = end is not None and end.v > 0.0
    out["V_c"] = float(onset.v) if onset is not None else math.nan
    out["V_r"] = float(end.v) if end is not None else math.nan
    out["t_onset"] = float(onset.t) if onset is not None else math.nan
    out["t_c"] = float(end.t - onset.t) if (onset is not None and end is not None) else math.nan
    out["k_n"] = float(onset.k_n) if onset is not None else math.nan
    out["T_H"] = float(onset.t_h) if onset is not None else math.nan
    vt = out["V_t"]
    if onset is None:
        out["e"] = 0.0 if math.isfinite(vt) else math.nan  # no contact: no rebound
        out["Vc_over_Vt"] = 0.0 if math.isfinite(vt) else math.nan
    elif end is None and status == "finished" and message == "settled":
        # at rest in a contact that never ended (over-damped): no rebound, e = 0 and
        # -V_r/V_c = 0 (as the ODE model's); V_c/V_t measured; no contact time (endless)
        out["Vc_over_Vt"] = out["V_c"] / vt if math.isfinite(vt) else math.nan
        out["e"] = out["minus_Vr_over_Vc"] = 0.0
        out["tc_Vt_over_D"] = math.nan
    else:
        out["Vc_over_Vt"] = out["V_c"] / vt if math.isfinite(vt) else math.nan
        out["e"] = -out["V_r"] / vt if (end is not None and math.isfinite(vt)) else math.nan
        out["minus_Vr_over_Vc"] = (-out["V_r"] / out["V_c"] if end is not None
                                   and out["V_c"] != 0.0 else math.nan)  # released at rest
        out["tc_Vt_over_D"] = (out["t_c"] * abs(vt) / (2.0 * radius)
                               if end is not None and math.isfinite(vt) else math.nan)
    t_stop = float(t[-1]) if t.size else 0.0
    out["e_reason"] = _e_reason(status, message, onset is not None, end is not None,
                                has_contact, math.isfinite(vt), t_stop)
    if not out["e_reason"].startswith(MEASURED):
        # not measured: no number, however the formulas above came out
        out["e"] = math.nan
        for key in ("minus_Vr_over_Vc", "tc_Vt_over_D"):
            if key in out:
                out[key] = math.nan
        if onset is None:
            out["Vc_over_Vt"] = math.nan
    gap = series["gap"]
    for key, level in APPROACH_GAPS.items():
        out[key] = velocity_at_gap(gap[before], v[before], level * radius)
    out["min_gap"] = float(np.min(gap)) if gap.size else math.nan
    out["min_gap_over_R"] = out["min_gap"] / radius
    return out


def _terminal_velocity_reason(plateau: bool, contact: bool, fastest_is_last: bool
                              ) -> tuple[bool, str]:
    """Whether ``V_t`` was measured, and how (or why not)."""
    if plateau:
        return True, "measured: the plateau velocity"
    if contact:
        return True, "measured: the peak speed before the contact onset"
    if fastest_is_last:
        return False, ("still accelerating when the run stopped (the fastest sample is the "
                       "last one, no plateau): no terminal velocity")
    return True, "measured: the peak speed before the body decelerated"


def _e_reason(status: str, message: str, onset: bool, end: bool, has_contact: bool,
              vt_known: bool, t_stop: float) -> str:
    """Why ``e`` is what it is; starts with one of :data:`MEASURED` when it is a number."""
    if not has_contact:
        return "no contact model: there is no rebound to measure"
    stop = f"{status}: {message} at t = {t_stop:.4g} s" if message else status
    if status == "finished" and message == "settled":
        where = "in contact" if onset else "without contact"
        if not vt_known:
            return f"settled {where}, but no terminal velocity was measured"
        if onset:
            return "settled in contact, the body never left the wall: no rebound (e = 0)"
        return "settled without contact: no rebound (e = 0)"
    if status == "finished" and end:
        if not vt_known:
            return "no terminal velocity before the contact (V_t unknown)"
        return "measured: e = -V_r/V_t"
    if status in FAILURES:
        return f"the run failed ({status})"
    if status == "running":
        return "the run has not stopped yet"
    if status == "interrupted":
        where = ("after the contact, before the stop condition" if end
                 else "in contact" if onset else "before contact")
        return f"interrupted {where}"
    if not onset:
        return f"no contact before the run stopped ({stop})"
    if not end:
        return f"in contact when the run stopped ({stop})"
    return f"the contact ended but the run stopped before its stop condition ({stop})"
