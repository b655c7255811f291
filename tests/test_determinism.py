"""Determinism: the same scene gives the same time series, bit for bit, on one machine.

Scene: the quick seed scene cut down (8 cells per diameter, 5 across eta R, a 6R x 8R half
domain, release from 3R, stop after the rebound): a few hundred steps through every phase
(start from rest, approach, the contact with its onset and end events located inside the
steps, rebound). Checked:

- two runs in one process: every column of the series and every derived result identical
  (the wall-clock entries excepted);
- two runs of the command line in two fresh subprocesses (``python -m core run``): their
  ``series.csv`` files are byte-identical and equal, value for value, to the in-process run
  (``%.17g`` round-trips a double exactly);
- a perturbation of the initial state by 1e-15 relative (the release height; the rebound grid
  built from it moves by round-off too) does change the series, so the comparison above is
  sensitive, and the change stays at round-off level.

Across machines. Bitwise equality holds for one machine, one build of numpy/scipy/numba and
one thread count: another CPU or BLAS (other vectorization, fused multiply-adds, summation
order) makes round-off differences, which the flow then amplifies. Measured by perturbing
the release height by +-1e-15 relative (a few ulps):

- ``hard-cases`` case, sub-case ``roundoff-rho-8`` (the quick grid, rho_p/rho_f = 8,
  St = 40, 712 steps): ``e`` moves by 1.0e-13 relative, ``V_r`` by 9.9e-14, ``V_t`` by
  7e-16, the position by at most 1.6e-14 R (amplification ~100);
- this test's cut-down scene (396 steps, a coarser film, more sensitive): ``e`` by 1.0e-12,
  ``V_c`` by 1.3e-13, ``V_t`` by 9e-16, the position by 3.5e-15 R (amplification ~1000).

These flows are not chaotic (measured at Re = 29 and on this scene; the full tier of the
case also measures Re = 500): round-off grows by two or three decades, not exponentially.
Another machine injects round-off (~1e-16 relative) at every step; with the measured
amplification over a few hundred to a thousand steps that is at most a few 1e-11 relative.
The tolerance to state when comparing results across machines is 1e-10 relative in ``e``,
``V_t``, ``V_c``, ``V_r`` (the case computes amplification x steps x 1e-16 rounded up to a
power of ten: 1e-11 for its scene; this scene gives 1e-10), far below the discretization
error (halving the time step moves ``e`` by 0.2-2.4 % in the case): compare with that
tolerance, never bitwise. The perturbation test below asserts the same 1e-10.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.simulation import SERIES_KEYS, Simulation

ROOT = Path(__file__).resolve().parents[1]
# the quick scene cut down (see the module docstring)
CUT_DOWN = {
    "name": "determinism", "domain.x_max": 0.006, "domain.y_max": 0.008, "body.y": 0.003,
    "grid.cells_per_diameter": 8, "grid.gap_cells": 5, "grid.x_gap_cells_per_radius": 20,
    "run.t_end": 0.1, "run.after_rebound": 0.5}
TIMING = {"wall_time_s", "timings", "cli_wall_time_s"}


def _run(scene):
    sim = Simulation.from_scene(scene)
    res = sim.run(progress=False)
    return res, sim.series_arrays()


def _physics(res: dict) -> dict:
    return {k: v for k, v in res.items() if k not in TIMING}


@pytest.fixture(scope="module")
def scene(quick_scene):
    return quick_scene.with_overrides(**CUT_DOWN)


@pytest.fixture(scope="module")
def first(scene):
    return _run(scene)


def test_the_scene_goes_through_every_phase(first):
    res, ser = first
    assert res["status"] == "finished" and res["message"] == "rebound"
    assert [e["kind"] for e in res["events"]] == ["onset", "end"]
    assert 100 <= res["steps"] <= 1500 and ser["t"].size == res["steps"]


def test_two_runs_in_one_process_are_bitwise_identical(scene, first, series_diff):
    res_a, ser_a = first
    res_b, ser_b = _run(scene)
    assert series_diff(ser_a, ser_b) == {}
    assert _physics(res_a) == _physics(res_b)


def _read_series(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == SERIES_KEYS
    data = np.array([[float(x) for x in r] for r in rows[1:]], dtype=float)
    return {k: data[:, i] for i, k in enumerate(SERIES_KEYS)}


def test_two_subprocesses_give_the_in_process_series_bit_for_bit(scene, first, series_diff,
                                                                  subprocess_env, tmp_path):
    res_a, ser_a = first
    scene_file = tmp_path / "determinism.toml"
    scene_file.write_text(scene.to_toml())
    subprocess_env.pop("IBM_SUITE_THREADS", None)  # the core's default, one thread, as here
    outs = [tmp_path / f"run{i}" for i in (1, 2)]
    procs = [subprocess.Popen([sys.executable, "-m", "core", "run", str(scene_file), "--out",
                               str(o), "--no-progress"], cwd=ROOT, env=subprocess_env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for o in outs]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    texts = [(o / "series.csv").read_bytes() for o in outs]
    assert texts[0] == texts[1]
    ser_sub = _read_series(outs[0] / "series.csv")
    assert series_diff(ser_a, ser_sub) == {}
    res_sub = [json.loads((o / "results.json").read_text()) for o in outs]
    assert _physics(res_sub[0]) == _physics(res_sub[1])
    for k in ("V_t", "V_c", "V_r", "e", "t_c", "steps"):
        assert res_sub[0][k] == res_a[k], k


def test_a_1e_15_perturbation_changes_the_series_at_round_off_level(scene, first):
    res_a, ser_a = first
    R = scene.body.radius
    res_p, ser_p = _run(scene.with_overrides(**{"body.y": scene.body.y * (1.0 + 1e-15)}))
    n = min(ser_a["t"].size, ser_p["t"].size)
    dy = np.max(np.abs(ser_a["y"][:n] - ser_p["y"][:n])) / R
    assert dy > 0.0  # the comparisons above would see a round-off difference
    assert dy < 1e-12, dy  # measured 3.5e-15 R
    for k in ("V_t", "V_c", "V_r", "e"):  # measured <= 1.0e-12
        assert abs(res_p[k] - res_a[k]) <= 1e-10 * abs(res_a[k]), (k, res_p[k], res_a[k])
