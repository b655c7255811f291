"""Derived results: V_t, V_c, the approach velocities at given gaps, e, St; and e only
where the run measured it (``e_reason`` for every status of the vocabulary), V_t only where
the body reached a plateau or decelerated."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.diagnostics import derived_results, velocity_at_gap


def test_velocity_at_gap_interpolates_linearly_in_the_gap():
    gap = np.array([3.0, 2.0, 1.0, 0.5])
    v = np.array([-1.0, -0.9, -0.7, -0.6])
    assert velocity_at_gap(gap, v, 1.5) == -0.8
    assert velocity_at_gap(gap, v, 1.0) == -0.7
    assert math.isnan(velocity_at_gap(gap, v, 0.1))  # never reached


@given(st.floats(0.01, 0.99), st.floats(0.1, 10.0))
def test_velocity_at_gap_is_exact_for_a_velocity_linear_in_the_gap(level, slope):
    gap = np.linspace(1.0, 0.0, 37)
    v = -1.0 + slope * (1.0 - gap)
    assert math.isclose(velocity_at_gap(gap, v, level), -1.0 + slope * (1.0 - level),
                        rel_tol=1e-12, abs_tol=1e-12)


def test_approach_velocities_are_taken_before_contact_onset():
    # uniform deceleration toward the wall, contact at t = 1, rebound at t = 1.1
    t = np.linspace(0.0, 1.2, 1201)
    R = 1.0
    v = np.where(t < 1.0, -1.0 + 0.5 * t, 0.4)
    gap = np.where(t < 1.0, 2.0 - (t - 0.25 * t**2) * (2.0 - 0.01) / 0.75, 0.01)
    events = [SimpleNamespace(kind="onset", t=1.0, v=-0.5, k_n=1.0, t_h=1.0),
              SimpleNamespace(kind="end", t=1.1, v=0.4)]
    out = derived_results({"t": t, "v": v, "gap": gap}, events, radius=R, rho_p=8.0,
                          rho_f=1.0, mu=0.1)
    # the gap reaches R where t - t^2/4 = 0.75/1.99, i.e. before the onset
    t1 = 2.0 - 2.0 * math.sqrt(1.0 - 0.75 / 1.99)
    assert math.isclose(out["V_gap_1R"], -1.0 + 0.5 * t1, abs_tol=1e-5)
    assert out["V_gap_0p1R"] > out["V_gap_1R"]  # slower nearer the wall
    assert out["V_t"] == -1.0 and out["e"] == 0.4


# --- e only when the run measured it ----------------------------------------------------------

def _fall(n: int = 200, decelerate: bool = True):
    """A body speeding up to -1 m/s, then (``decelerate``) slowing down near the wall."""
    t = np.linspace(0.0, 1.0, n)
    v = -np.minimum(3.0 * t, 1.0)
    if decelerate:
        v = np.where(t > 0.8, -1.0 + 4.0 * (t - 0.8), v)
    gap = 2.0 - np.cumsum(-v) / n
    return {"t": t, "v": v, "gap": gap}


ONSET = SimpleNamespace(kind="onset", t=0.9, v=-0.5, k_n=1.0, t_h=1.0)
END = SimpleNamespace(kind="end", t=0.95, v=0.3, k_n=1.0, t_h=0.0)


@pytest.mark.parametrize("status, message, events, e, reason", [
    ("finished", "rebound", [ONSET, END], 0.3, "measured: e = -V_r/V_t"),
    ("finished", "t_end", [ONSET, END], 0.3, "measured: e = -V_r/V_t"),
    ("finished", "settled", [], 0.0, "settled without contact: no rebound (e = 0)"),
    ("finished", "settled", [ONSET], 0.0, "settled in contact, the body never left the wall: "
                                          "no rebound (e = 0)"),
    ("finished", "t_end", [], None, "no contact before the run stopped (finished: t_end at "
                                    "t = 1 s)"),
    ("incomplete", "t_end", [], None, "no contact before the run stopped (incomplete: t_end "
                                      "at t = 1 s)"),
    ("incomplete", "max_steps", [ONSET], None, "in contact when the run stopped (incomplete: "
                                               "max_steps at t = 1 s)"),
    ("incomplete", "wall_time_limit", [ONSET, END], None,
     "the contact ended but the run stopped before its stop condition (incomplete: "
     "wall_time_limit at t = 1 s)"),
    ("interrupted", "interrupted by the user", [], None, "interrupted before contact"),
    ("interrupted", "terminated (SIGTERM)", [ONSET], None, "interrupted in contact"),
    ("blow-up", "non-finite velocity", [ONSET, END], None, "the run failed (blow-up)"),
])
def test_e_is_a_number_only_when_the_run_measured_it(status, message, events, e, reason):
    out = derived_results(_fall(), events, radius=1.0, rho_p=8.0, rho_f=1.0, mu=0.1,
                          status=status, message=message)
    assert out["V_t"] == -1.0 and out["e_reason"] == reason
    if e is None:
        assert math.isnan(out["e"])
        assert math.isnan(out.get("minus_Vr_over_Vc", math.nan))
    else:
        assert out["e"] == e
    if message == "settled" and events:  # at rest in contact: -V_r/V_c = 0, no t_c
        assert out["minus_Vr_over_Vc"] == 0.0 and not out["rebounded"]
        assert math.isnan(out["t_c"]) and math.isnan(out["tc_Vt_over_D"])
    # V_c / V_t: measured at the onset (a settling in contact too), 0 for a settling without
    # contact, NaN without contact otherwise
    vcvt = out["Vc_over_Vt"]
    if events:
        assert vcvt == 0.5
    elif message == "settled":
        assert vcvt == 0.0
    else:
        assert math.isnan(vcvt)


def test_a_body_still_accelerating_at_the_stop_has_no_terminal_velocity():
    ser = _fall(decelerate=False)
    ser["v"] = -np.sqrt(ser["t"])  # faster at every sample: no plateau, no deceleration
    out = derived_results(ser, [], radius=1.0, rho_p=8.0, rho_f=1.0, mu=0.1,
                          status="incomplete", message="t_end")
    assert math.isnan(out["V_t"]) and math.isnan(out["St"]) and math.isnan(out["Re"])
    assert out["V_t_reason"].startswith("still accelerating when the run stopped")
    # the same fall with a plateau of 2 D/V_t: a terminal velocity
    t = np.linspace(0.0, 10.0, 1001)
    v = -np.minimum(t, 1.0) - 1e-4 * t  # within 1 % of its last value from t = 1 on
    out = derived_results({"t": t, "v": v, "gap": 100.0 - t}, [], radius=1.0, rho_p=8.0,
                          rho_f=1.0, mu=0.1, status="finished", message="t_end")
    assert out["V_t"] == v[-1] and out["plateau"]
    assert out["V_t_reason"] == "measured: the plateau velocity"


def test_without_a_contact_model_there_is_no_e():
    out = derived_results(_fall(), [], radius=1.0, rho_p=8.0, rho_f=1.0, mu=0.1,
                          status="finished", message="t_end", has_contact=False)
    assert math.isnan(out["e"]) and math.isnan(out["Vc_over_Vt"])
    assert out["e_reason"] == "no contact model: there is no rebound to measure"
