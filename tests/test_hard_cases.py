"""The refusal paths of the hard cases, as fast tests (no long DNS; the physics of the hard
cases is in ``verification/cases/hard_cases.py``).

- A small cut-off ``eta = 1e-3`` on a grid that does not resolve ``eta R``: one SceneError
  before anything is built, naming the keys and the cells (spacing, ``ny``) needed.
- A forced ``[run] dt`` above the advective limit: stopped with kind "unstable-dt" at the
  first step whose CFL exceeds 1 (before any NaN), the message stating the largest stable
  dt, which equals ``dt / CFL``.
- A body released in contact (gap < eta R) starts its contact at ``t = 0`` with ``k_n > 0``;
  a body released exactly at the cut-off starts it at the first step, also at ``t = 0``.
  Pushed out by the spring, the derived results must not crash (``-V_r/V_c`` is undefined
  for ``V_c = 0``: NaN).
- An over-damped contact (the hard case ``overdamped-contact``, its quick-tier scene): it
  ends "settled" in contact, as its evaluation expects, a few natural times after the onset.
- The wall check fires (kind "wall-reached", the message naming what to change) as soon as
  the surface of the body touches or crosses the wall, and not while the gap is positive.
- Bad scene files (hypothesis: wrong types, missing keys and tables, unknown keys, zero or
  negative physical values, NaN and inf, grids beyond memory) given to the command line
  ``python -m core run BAD.toml --out DIR`` (in-process, ``core.__main__.main``): exit code 2,
  one "invalid scene" message naming the key, no traceback, and DIR not created.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core import __main__ as cli
from core.scene import SceneError, dump_toml
from core.simulation import Simulation, SimulationError

# --- small eta on a grid that does not resolve it ------------------------------------------------

@pytest.fixture(scope="module")
def banded_for_eta_0_01(quick_scene) -> dict:
    """5 cells across eta R = 1e-5 m: valid (warned) at eta = 0.01."""
    R = quick_scene.body.radius
    return {"grid.kind": "banded", "grid.ratio": 1.1,
            "grid.x_bands": [[0.0, 1.5 * R, 2.0 * R / 30.0]],
            "grid.y_bands": [[0.0, 2e-5, 2e-6], [0.028, 0.032, 2.0 * R / 15.0]]}


def test_the_banded_grid_is_valid_at_eta_0_01_and_refused_at_1e_3_naming_the_cells(
        quick_scene, banded_for_eta_0_01):
    R = quick_scene.body.radius
    ok = quick_scene.with_overrides(**banded_for_eta_0_01)
    assert any("only 5 cells across eta R" in w for w in ok.warnings)
    with pytest.raises(SceneError) as info:
        quick_scene.with_overrides(**banded_for_eta_0_01, **{"contact.eta": 1e-3})
    errs = info.value.errors
    assert len(errs) == 1, errs
    msg = errs[0]
    assert msg.startswith("[grid] y_bands / [contact] eta:")
    assert "eta R = 1e-06 m is resolved by 0.5 cells" in msg
    # the spacing needed for 4 cells across eta R = 1e-6 m
    m = re.search(r"at least (\d+) are needed \(dy <= ([0-9.eE+-]+) m\)", msg)
    assert m, msg
    n_min, dy = int(m.group(1)), float(m.group(2))
    assert n_min == 4 and dy == pytest.approx(1e-3 * R / 4, rel=1e-6)
    assert 'kind = "rebound" with gap_cells >= 20' in msg


def test_a_uniform_grid_at_eta_1e_3_is_refused_with_the_ny_needed(quick_scene):
    R = quick_scene.body.radius
    with pytest.raises(SceneError) as info:
        quick_scene.with_overrides(**{"grid.kind": "uniform", "grid.nx": 100, "grid.ny": 400,
                                      "contact.eta": 1e-3})
    msg = " ".join(info.value.errors)
    m = re.search(r"ny >= ([0-9_]+)\)", msg)
    assert m, msg
    height = quick_scene.domain.y_max - quick_scene.domain.y_min
    assert int(m.group(1).replace("_", "")) == math.ceil(4 * height / (1e-3 * R))
    assert "[grid] ny / [contact] eta" in msg


def test_too_few_gap_cells_are_refused_and_few_are_warned(quick_scene):
    with pytest.raises(SceneError, match=r"gap_cells = 2: .* at least 4 cells"):
        quick_scene.with_overrides(**{"contact.eta": 1e-3, "grid.gap_cells": 2})
    s = quick_scene.with_overrides(**{"contact.eta": 1e-3, "grid.gap_cells": 10})
    assert any("gap_cells = 10: fewer than 20 cells across eta R" in w for w in s.warnings)


def test_an_under_resolved_scene_file_exits_2_naming_the_cells(quick_scene, banded_for_eta_0_01,
                                                               tmp_path):
    bad = quick_scene.with_overrides(**banded_for_eta_0_01).to_dict()
    bad["contact"]["eta"] = 1e-3
    path = tmp_path / "bad.toml"
    path.write_text(dump_toml(bad))
    code, err, out = _cli_run(path, tmp_path / "out")
    assert code == cli.EXIT_SCENE
    assert "at least 4 are needed (dy <= 2.5e-07 m)" in err and "Traceback" not in err
    assert not out.exists()


# --- a forced dt above the stable limit ------------------------------------------------------

@pytest.mark.parametrize("dt", [0.01, 2e-3])
def test_forced_dt_is_stopped_at_the_first_step_above_the_limit(small_scene, dt):
    sim = Simulation.from_scene(small_scene.with_overrides(**{"run.dt": dt}))
    with pytest.raises(SimulationError) as info:
        sim.run(progress=False)
    exc = info.value
    assert exc.kind == "unstable-dt" and sim.status == "unstable-dt"
    assert exc.step <= 10  # a few steps: the body needs a few steps to reach CFL 1 at 2e-3
    cfl_before = np.asarray(sim.series["cfl"])
    assert cfl_before.size == exc.step - 1 and np.all(cfl_before <= 1.0)  # the first crossing
    assert np.all(np.isfinite(sim.state.u)) and np.all(np.isfinite(sim.state.v))  # no NaN yet
    msg = str(exc)
    m = re.search(r"CFL = ([0-9.eE+-]+) > 1\.0 \(largest stable dt here ~ ([0-9.eE+-]+) s\)",
                  msg)
    assert m, msg
    cfl, dt_stable = float(m.group(1)), float(m.group(2))
    assert cfl > 1.0
    assert dt_stable < dt and dt_stable == pytest.approx(dt / cfl, rel=5e-3)
    assert "remove [run] dt or lower it" in msg
    res = sim.results()
    assert res["status"] == "unstable-dt" and "largest stable dt" in res["message"]


# --- bodies released in contact ----------------------------------------------------------------

@pytest.fixture(scope="module")
def in_contact(small_scene):
    """Released with a gap of half the cut-off: in contact at t = 0."""
    R, eta = small_scene.body.radius, small_scene.contact.eta
    return small_scene.with_overrides(**{"body.y": R + 0.5 * eta * R, "run.stop": "t_end",
                                         "run.t_end": 1e-4})


@pytest.fixture(scope="module")
def at_cutoff(small_scene):
    """Released exactly at the cut-off gap eta R."""
    R, eta = small_scene.body.radius, small_scene.contact.eta
    return small_scene.with_overrides(**{"body.y": (1.0 + eta) * R, "run.stop": "t_end",
                                         "run.t_end": 1e-5})


def test_a_body_released_in_contact_starts_its_contact_at_t0(in_contact):
    R = in_contact.body.radius
    assert any("released in contact" in w for w in in_contact.warnings)
    sim = Simulation.from_scene(in_contact)
    (ev,) = sim.body.events
    assert ev.kind == "onset" and ev.t == 0.0 and ev.v == 0.0
    assert ev.k_n > 0.0 and sim.body_state.in_contact and sim.body_state.k_n == ev.k_n
    # k_n from the floor on the onset speed (T_H diverges at V_c = 0)
    c = sim.body.contact
    k, _, t_h = c.stiffness_and_damping(sim.body.mass, R, c.min_onset_speed)
    assert ev.k_n == pytest.approx(k, rel=1e-12) and ev.t_h == pytest.approx(t_h, rel=1e-12)
    for _ in range(3):  # the spring pushes the body up from rest
        sim.step()
    assert sim.body_state.v > 0.0 and sim.body_state.y > in_contact.body.y
    assert np.all(np.isfinite(sim.state.u)) and sim.body_state.in_contact


def test_a_body_released_at_the_cutoff_starts_its_contact_at_the_first_step(at_cutoff):
    sim = Simulation.from_scene(at_cutoff)
    R = at_cutoff.body.radius
    assert sim.body.contact.gap(at_cutoff.body.y, R) == 0.0 and not sim.body.events
    sim.step()
    (ev,) = sim.body.events
    assert ev.kind == "onset" and ev.t == 0.0 and ev.v == 0.0 and ev.k_n > 0.0
    assert sim.body_state.in_contact and sim.body_state.v < 0.0  # sinking into the spring


def test_a_body_pushed_out_of_a_contact_it_started_in_has_derived_results(in_contact):
    sim = Simulation.from_scene(in_contact)
    res = sim.run(progress=False)  # the end event comes after ~3e-5 s
    assert [e.kind for e in sim.body.events] == ["onset", "end"]
    assert res["V_c"] == 0.0 and res["V_r"] > 0.0
    assert res["minus_Vr_over_Vc"] is None or math.isnan(res["minus_Vr_over_Vc"])


# --- an over-damped contact ---------------------------------------------------------------------

def test_the_over_damped_hard_case_settles_in_contact_as_expected():
    """Sub-case ``overdamped-contact`` of the quick tier, run as the case runs it (its
    scene, ``run_probe``, its evaluation): "settled" in contact, e = 0, within
    SETTLE_MAX_T0 natural times of the onset (about 4 here); the same record cut short
    by its max_steps (the solver without the stop) is a failure."""
    from verification.cases import hard_cases as HC

    _, runs = HC._scenes(HC.PARAMS["quick"])
    scene, ref = runs["overdamped-contact"]
    assert ref is None and scene.lubrication is not None
    rec = HC.run_probe({"label": "overdamped-contact", "scene": scene.to_dict()})
    row = HC._eval_overdamped("overdamped-contact", rec)
    assert row["ok"] and row["category"] == "stable", row["outcome"]
    assert row["damping_ratio"] > 2.0 and 1.0 <= row["natural_times"] <= 6.0
    assert rec["results"]["e"] == 0.0 and rec["results"]["Vc_over_Vt"] > 0.0
    stuck = {**rec, "status": "incomplete", "message": "max_steps"}
    assert not HC._eval_overdamped("overdamped-contact", stuck)["ok"]


# --- the wall check ------------------------------------------------------------------------------

@pytest.mark.parametrize("depth", [0.0, 1e-9, 0.3])
def test_the_wall_check_fires_when_the_surface_reaches_the_wall(small_scene, depth):
    R = small_scene.body.radius
    sim = Simulation.from_scene(small_scene)
    wall = sim.body.contact.wall_y
    sim.body_state = replace(sim.body_state, y=wall + R * (1.0 - depth), v=-0.1)
    with pytest.raises(SimulationError) as info:
        sim._check(1e-6)
    exc = info.value
    assert exc.kind == "wall-reached"
    msg = str(exc)
    assert f"gap {-depth * R:.3g} m" in msg or depth == 0.0
    for what in ("the contact is too soft (alpha = 1)", "lower alpha",
                 "raise the Young's modulus", "raise eta", "eta R = 1e-05 m"):
        assert what in msg, msg


@pytest.mark.parametrize("gap_over_eta_r", [1e-6, 0.5, 1.0, 2.0])
def test_the_wall_check_is_silent_while_the_gap_is_open(small_scene, gap_over_eta_r):
    R, eta = small_scene.body.radius, small_scene.contact.eta
    sim = Simulation.from_scene(small_scene)
    wall = sim.body.contact.wall_y
    sim.body_state = replace(sim.body_state, y=wall + R + gap_over_eta_r * eta * R)
    sim._check(1e-6)  # in (or above) the contact zone, not at the wall: no error


# --- bad scene files through the command line ----------------------------------------------------

POSITIVE = [("fluid", "density"), ("fluid", "target_stokes"), ("body", "radius"),
            ("body", "density"), ("contact", "youngs_modulus"), ("contact", "eta"),
            ("contact", "alpha"), ("run", "t_end"), ("run", "cfl"), ("grid", "ratio")]
FLOATS = POSITIVE + [("domain", "x_max"), ("domain", "y_max"), ("body", "y"),
                     ("fluid", "gravity"), ("run", "body_cfl")]
REQUIRED = [("domain", "x_min"), ("domain", "y_max"), ("body", "radius"),
            ("body", "density"), ("body", "y"), ("contact", "eta"),
            ("contact", "youngs_modulus"), ("run", "t_end"), ("fluid", "density")]
WRONG_TYPE = st.sampled_from(["0.5", "fast", True, [1.0, 2.0], []])
HUGE = [{"cells_per_diameter": 400, "gap_cells": 400, "x_gap_cells_per_radius": 2000},
        {"kind": "uniform", "nx": 20000, "ny": 20000}]


@st.composite
def bad_scenes(draw, scene):
    """(``scene``'s dict with one defect, fragments the error message must contain)."""
    d = scene.to_dict()
    kind = draw(st.sampled_from(["type", "missing", "missing-table", "unknown", "nonpositive",
                                 "nonfinite", "huge"]))
    if kind == "type":
        t, k = draw(st.sampled_from(FLOATS))
        d[t][k] = draw(WRONG_TYPE)
        return d, [f"[{t}] {k} = "]
    if kind == "missing":
        t, k = draw(st.sampled_from(REQUIRED))
        del d[t][k]
        return d, [f"[{t}] {k}: required key missing"]
    if kind == "missing-table":
        t = draw(st.sampled_from(["domain", "grid", "fluid", "body", "run"]))
        del d[t]
        return d, [f"[{t}]: required table missing"]
    if kind == "unknown":
        t = draw(st.sampled_from(["domain", "grid", "fluid", "body", "contact", "run",
                                  "output"]))
        word = draw(st.sampled_from(["viscosty", "colour", "nx_cells", "rho", "dt_min"]))
        d[t][word] = 1.0
        return d, [f"[{t}] {word}: unknown key"]
    if kind == "nonpositive":
        t, k = draw(st.sampled_from(POSITIVE))
        d[t][k] = draw(st.sampled_from([0.0, -1.0, -1e-3]))
        return d, [f"[{t}] {k} = "]
    if kind == "nonfinite":
        t, k = draw(st.sampled_from(FLOATS))
        d[t][k] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        return d, [f"[{t}] {k} = ", "NaN and inf are not allowed"]
    d["grid"].update(draw(st.sampled_from(HUGE)))
    if d["grid"].get("kind") == "uniform":
        for k in ("cells_per_diameter", "gap_cells", "x_gap_cells_per_radius", "ratio"):
            d["grid"].pop(k, None)
    return d, ["[grid] max_cells = 4_000_000: the grid has", "coarsen it"]


def _cli_run(path: Path, out: Path) -> tuple[int, str, Path]:
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        code = cli.main(["run", str(path), "--out", str(out), "--no-progress"])
    return code, err.getvalue(), out


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_bad_scene_files_exit_2_with_one_clear_message_and_no_output(quick_scene, data):
    d, fragments = data.draw(bad_scenes(quick_scene), label="case")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "BAD.toml"
        path.write_text(dump_toml(d))
        code, err, out = _cli_run(path, Path(tmp) / "DIR")
        assert code == cli.EXIT_SCENE, err
        assert "Traceback" not in err
        head = err.splitlines()[0]
        assert head.startswith(f"{path}: invalid scene (1 error):"), err
        for f in fragments:
            assert f in err, (f, err)
        assert not out.exists()  # nothing written, not even the folder
