"""The step's bound (``benchmarks/roofline.py``): its bookkeeping, checked on a small grid.

The bound is only as good as its accounting: the array passes per part must be the ones its
docstring's table lists (counted from the arrays' real sizes), views of one buffer must count
once in the working set, and the measured rates must be those of this machine (a flop rate
and a bandwidth within physical limits, and the dense products of the solves at least the
flops they do at that rate)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks import roofline
from core.scene import load_scene
from core.simulation import Simulation

SCENES = Path(__file__).resolve().parent.parent / "scenes"


@pytest.fixture(scope="module")
def sim():
    sc = load_scene(SCENES / "seed-rebound.toml").with_overrides(**{
        "grid.cells_per_diameter": 10, "grid.gap_cells": 4, "body.y": 0.003,
        "body.velocity": [0.0, -0.01]})
    s = Simulation.from_scene(sc)
    for _ in range(3):
        s.step()
    return s


def test_views_of_one_buffer_count_once():
    a = np.zeros(1000)
    assert roofline._nbytes(a, a[:500].reshape(10, 50), None) == 8000
    assert roofline._nbytes(a, np.zeros(10)) == 8080


def test_traffic_per_part_is_the_table(sim):
    b = roofline.step_bound(sim, repeats=3)
    s, fl = sim.state, sim.fluid
    u, v, p = s.u.nbytes, s.v.nbytes, s.p.nbytes
    assert fl._solve_add  # the exact solvers add du to u in their last product
    assert b.traffic_bytes["explicit"] == 4 * u + 4 * v + p
    assert b.traffic_bytes["projection_other"] == 2 * u + 2 * v + 5 * p
    assert b.traffic_bytes["body_and_driver"] == u + v + p
    n_m = [so._inv.size for so in (fl.helm_u, fl.helm_v, fl.poisson)]
    assert b.traffic_bytes["elliptic"] == 3 * 8 * sum(n_m) + u + v
    box_bytes, box_flops = roofline.ibm_work(sim)
    assert b.traffic_bytes["hook"] == box_bytes > 0 and b.box_flops == box_flops > 0
    # every part costs something, and the parts add up
    assert all(b.parts[k] > 0 for k in roofline.PARTS)
    assert b.total == pytest.approx(sum(b.parts.values()))
    assert b.parts["elliptic"] > b.products_s


def test_measured_rates_are_physical(sim):
    b = roofline.step_bound(sim, repeats=3)
    assert 1e8 < b.flop_rate < 1e12  # one core: 0.1 to 1000 GFLOP/s
    assert 1e9 < 1.0 / b.pass_s_per_byte < 1e12  # 1 GB/s to 1 TB/s
    # a solve does its two products and more
    assert roofline.solves_alone(sim, repeats=3) > 0.5 * b.products_s
