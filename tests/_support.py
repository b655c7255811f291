"""Shared test fixtures: the quick seed scene, a much smaller one, bitwise series diff."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.scene import load_scene
from core.simulation import SERIES_KEYS

ROOT = Path(__file__).resolve().parents[1]
QUICK = load_scene(ROOT / "scenes" / "seed-rebound-quick.toml")
# the physics of the quick scene on a small grid: 8 cells per diameter, 5 across eta R, a
# 6R x 10R half domain, release from 3R (46 steps to t = 0.02 s)
SMALL = QUICK.with_overrides(**{
    "domain.x_max": 0.006, "domain.y_max": 0.01, "body.y": 0.003,
    "grid.cells_per_diameter": 8, "grid.gap_cells": 5, "grid.x_gap_cells_per_radius": 20,
    "run.t_end": 0.02})


def series_diff(a: dict, b: dict) -> dict[str, str]:
    """Columns that are not bitwise equal (NaN == NaN), with where they first differ."""
    out = {}
    for k in SERIES_KEYS:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.shape != y.shape:
            out[k] = f"lengths {x.size} vs {y.size}"
        elif not np.array_equal(x, y, equal_nan=True):
            i = int(np.argmax(~((x == y) | (np.isnan(x) & np.isnan(y)))))
            out[k] = f"first at row {i}: {x[i]!r} vs {y[i]!r}"
    return out
