"""Fixtures shared by the test modules (pytest loads this file before any module of tests/).

Nothing here, and nothing in a test module, runs at import time: a scene, a tiny project, a
registry snapshot is made when the first test that asks for it runs. Session-scoped where it
costs something and cannot be changed (scenes are frozen dataclasses), function-scoped where
a test changes it (folders, the case registry).

- Scenes: ``quick_scene`` (scenes/seed-rebound-quick.toml) and ``small_scene`` (its physics
  on a small grid, for the cheap runs).
- Runs: ``series_diff`` (which columns of two time series differ, bit for bit) and
  ``subprocess_env`` (the environment of a ``python -m core`` child).
- The report builder on fake cases: ``case_registry`` (the global registry, restored after the
  test), ``tiny_project`` (a project root whose inputs hashes do not follow the real tree),
  ``fake_home`` (the module of the tiny project a fake case says it lives in),
  ``report_dirs``, ``build_quietly`` and ``git``.

Hypothesis strategies and settings that several modules use are in ``tests/strategies.py``: a
``@given`` decorator needs them when its module is imported, where no fixture exists. The
modules import it by name (``from strategies import grids``): pytest puts tests/ on sys.path
when it loads this file (its default "prepend" import mode; tests/ is not a package, so that
the project's packages, which the cache keys follow, stay core, theory, verification and
benchmarks).
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
QUICK_SCENE_FILE = ROOT / "scenes" / "seed-rebound-quick.toml"
# the physics of the quick scene on a small grid: 8 cells per diameter, 5 across eta R, a
# 6R x 10R half domain, release from 3R (2720 cells, 46 steps to t = 0.02 s)
SMALL_OVERRIDES = {
    "domain.x_max": 0.006, "domain.y_max": 0.01, "body.y": 0.003,
    "grid.cells_per_diameter": 8, "grid.gap_cells": 5, "grid.x_gap_cells_per_radius": 20,
    "run.t_end": 0.02}
# the tiny project's module that imports its core (see ``tiny_project``)
FAKE_HOME = "verification.cases.fake_home"


# --- scenes ------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def quick_scene():
    """The quick seed scene (St = 40, eta = 0.01, a coarse rebound grid)."""
    from core.scene import load_scene

    return load_scene(QUICK_SCENE_FILE)


@pytest.fixture(scope="session")
def small_scene(quick_scene):
    """The quick scene's physics on a small grid (stop = "rebound", t_end = 0.02 s: no
    contact yet)."""
    return quick_scene.with_overrides(**SMALL_OVERRIDES)


# --- runs --------------------------------------------------------------------------------------

def _series_diff(a: dict, b: dict) -> dict[str, str]:
    """Columns that are not bitwise equal (NaN == NaN), with where they first differ."""
    from core.simulation import SERIES_KEYS

    out = {}
    for k in SERIES_KEYS:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.shape != y.shape:
            out[k] = f"lengths {x.size} vs {y.size}"
        elif not np.array_equal(x, y, equal_nan=True):
            i = int(np.argmax(~((x == y) | (np.isnan(x) & np.isnan(y)))))
            out[k] = f"first at row {i}: {x[i]!r} vs {y[i]!r}"
    return out


@pytest.fixture(scope="session")
def series_diff() -> Callable[[dict, dict], dict[str, str]]:
    """``series_diff(a, b)``: the columns of two time series (``SERIES_KEYS``) that are not
    bitwise equal, each with the row where they first differ; ``{}`` when identical."""
    return _series_diff


@pytest.fixture
def subprocess_env() -> dict[str, str]:
    """The environment of a ``python -m core ...`` child: this checkout first on PYTHONPATH,
    so the child runs the code under test, not an installed copy. A fresh dict per test."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


# --- the report builder on fake cases ----------------------------------------------------------

@pytest.fixture
def case_registry():
    """The global case registry, for a test to register its fake cases in; restored (fakes
    removed, real cases back) after the test."""
    from verification import case as case_mod

    saved = dict(case_mod._REGISTRY)
    yield case_mod._REGISTRY
    case_mod._REGISTRY.clear()
    case_mod._REGISTRY.update(saved)


@pytest.fixture
def tiny_project(tmp_path) -> Path:
    """A tiny project root: pyproject.toml (version 0.1.0), the packages core (``solver.py``,
    and ``unused.py`` that nothing imports), verification and verification.cases (the fake
    cases' module ``fake_home.py``, which imports the core's solver) and an empty scenes/.
    The inputs hashes of fake cases follow this core, not the real one, which others edit
    concurrently."""
    root = tmp_path / "project"
    (root / "core").mkdir(parents=True)
    (root / "verification" / "cases").mkdir(parents=True)
    (root / "scenes").mkdir()
    (root / "pyproject.toml").write_text('[project]\nname = "x"\nversion = "0.1.0"\n')
    for package in ("core", "verification", "verification/cases"):
        (root / package / "__init__.py").write_text("")
    (root / "core" / "solver.py").write_text("ANSWER = 42\n")
    (root / "core" / "unused.py").write_text("NOBODY = 0\n")
    (root / "verification" / "cases" / "fake_home.py").write_text("from core import solver\n")
    return root


@pytest.fixture
def fake_home() -> str:
    """The module (of ``tiny_project``) a fake case says it lives in: its inputs then follow
    that project's core as a real case's follow the real one."""
    return FAKE_HOME


@pytest.fixture
def report_dirs(tmp_path, tiny_project) -> dict[str, Path]:
    """``build_report``'s folders: reports and cache under tmp_path, ``tiny_project`` as the
    root."""
    return {"reports_dir": tmp_path / "reports", "cache_dir": tmp_path / "cache",
            "root": tiny_project}


def _build_quietly(cases, dirs, **kw):
    from verification.report import build_report

    kw.setdefault("progress", False)
    kw.setdefault("echo", None)
    return build_report(kw.pop("tier", "quick"), cases=cases, **dirs, **kw)


@pytest.fixture(scope="session")
def build_quietly():
    """``build_quietly(cases, dirs, tier="quick", **kw)``: ``build_report`` into ``dirs``
    (like ``report_dirs``) with no progress bar and no echo unless given."""
    return _build_quietly


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
                          cwd=root, check=True, capture_output=True, text=True).stdout.strip()


@pytest.fixture(scope="session")
def git() -> Callable[..., str]:
    """``git(root, *args)``: run git in ``root`` (a committer identity given) and return its
    stripped stdout; raises on a non-zero exit."""
    return _git
