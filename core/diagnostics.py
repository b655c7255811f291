"""Derived results of a settling-and-rebound run, with the seed's definitions.

- ``V_t``: the terminal velocity: the plateau when one is reached, else "the maximum
  (negative) velocity before the cylinder starts to decelerate" (seed) - both are the most
  negative velocity before contact onset (or before the end, without contact).
- ``V_c``, ``V_r``: velocities at contact onset and end (events located inside a step).
- ``e = -V_r / V_t``; ``t_c``: contact duration; ``Re = rho_f D |V_t| / mu``,
  ``St = rho* D |V_t| / (9 mu)`` with ``rho* = rho_p + C_M rho_f`` (``C_M = 1``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

# a plateau: the velocity stays within this fraction of V_t over PLATEAU_SPAN D/V_t
PLATEAU_TOL = 0.01
PLATEAU_SPAN = 2.0


def derived_results(series: dict[str, np.ndarray], events: list, *, radius: float,
                    rho_p: float, rho_f: float, mu: float, C_M: float = 1.0) -> dict[str, Any]:
    t, v = series["t"], series["v"]
    onset = next((e for e in events if e.kind == "onset"), None)
    end = next((e for e in events if e.kind == "end"), None)
    before = t < onset.t if onset is not None else np.ones_like(t, dtype=bool)
    out: dict[str, Any] = {}
    if not np.any(before) or np.min(v[before]) >= 0.0:
        out["V_t"] = math.nan
    else:
        k = int(np.argmin(np.where(before, v, np.inf)))
        vt = float(v[k])
        out["V_t"] = vt
        D = 2.0 * radius
        span = PLATEAU_SPAN * D / abs(vt)
        near = before & (np.abs(v - vt) <= PLATEAU_TOL * abs(vt))
        out["plateau"] = bool(np.any(near) and (t[near].max() - t[near].min()) >= span)
        out["Re"] = rho_f * D * abs(vt) / mu
        out["St"] = (rho_p + C_M * rho_f) * D * abs(vt) / (9.0 * mu)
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
    else:
        out["Vc_over_Vt"] = out["V_c"] / vt if math.isfinite(vt) else math.nan
        out["e"] = -out["V_r"] / vt if (end is not None and math.isfinite(vt)) else math.nan
        out["minus_Vr_over_Vc"] = (-out["V_r"] / out["V_c"] if end is not None
                                   and out["V_c"] != 0.0 else math.nan)  # released at rest
        out["tc_Vt_over_D"] = (out["t_c"] * abs(vt) / (2.0 * radius)
                               if end is not None and math.isfinite(vt) else math.nan)
    gap = series["gap"]
    out["min_gap"] = float(np.min(gap)) if gap.size else math.nan
    out["min_gap_over_R"] = out["min_gap"] / radius
    return out
