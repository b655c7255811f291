"""One time step against its own bound on this machine (``benchmarks/roofline.py``).

The step is the one of ``test_bench_step.py``'s mid-fall family (``scenes/seed-rebound.toml``,
the body at 90 R falling at its estimated terminal velocity) at 15, 30 and 60 cells per
diameter; 30 is the seed grid (94 x 1500 cells), also run with ``[run] viscous_solve =
"factorized"`` (``cpd30-factorized``: the viscous solves by approximate factorization, whose
bound has two products instead of six). Each benchmark warms the simulation up,
measures the bound (``roofline.step_bound``: the solves' dense products at their shapes
and the step's array passes at the copy bandwidth of a working set of the step's size),
times ``ROUNDS`` steps (CPU time, each part from the fluid's own timers), then measures the
bound again and keeps the smaller of the two measurements of each of its components (the
machine's best, so a burst of load during one of them cannot lower the ratio). The headline
``step_over_bound`` comes from ``BLOCKS`` paired blocks after that: in each, the bound and
then (after one untimed step: the bound's copy sweep evicts the step's arrays) the
fastest of ``STEPS_PER_BLOCK`` steps, seconds apart, so both sides see the same machine;
the median of the blocks' ratios. On the shared 2-core VM the previous statistic (the
fastest round over the fastest bound, measured a minute apart) moved 1.37-1.74 in four
runs in a row; the paired median 1.58-1.68 in three.

``extra_info``: the bound per part and in all (``bound_<part>_s``, ``bound_s``), the step's
median CPU time and its mean per part (``step_<part>_s``), their ratios
(``<part>_over_bound``, from the parts' mean CPU times), ``step_over_bound`` (the paired
blocks' median, ``block_ratios`` each block's; ``step_min_over_bound`` the fastest round
over the fastest bound, ``step_median_over_bound`` with the median round),
``solve_over_products`` (the three solves timed alone, repeated, over their six products
timed the same way: the solve's own overhead), ``step_solves_over_products`` (the same
solves inside the step, where their operands come from memory) and the bound's inputs
(product time, flop rate, bytes per part, seconds per byte).

``tracked_ratios`` holds the headline ratios: ``python -m benchmarks`` stores them in the
baseline and flags a ratio that grew by more than the threshold, like a time.
``ratio_targets`` holds the targets of issue 18 for the seed grid (``step_over_bound <=
1.5``, ``solve_over_products <= 1.3``): ``python -m benchmarks`` prints each as met or
MISSED (a missed target is reported, not a failed suite: the suite fails on a broken bound,
a step faster than its own bound, or a regression against the baseline). Ratios, not
seconds: both sides are measured in the same process minutes apart, so the machine's speed
cancels.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from benchmarks import roofline
from benchmarks.test_bench_step import build

SIZES = (15, 30, 60)
ROUNDS = {15: 40, 30: 30, 60: 8}
WARMUP = 5
BLOCKS = 7  # paired (bound, steps) blocks of the headline ratio
STEPS_PER_BLOCK = {15: 6, 30: 5, 60: 2}
TARGET_STEP, TARGET_SOLVES = 1.5, 1.3


def _min_bound(a: roofline.StepBound, b: roofline.StepBound) -> roofline.StepBound:
    """Per component, the smaller of two measurements."""
    parts = {k: min(a.parts[k], b.parts[k]) for k in roofline.PARTS}
    keep = a if a.products_s <= b.products_s else b
    return roofline.StepBound(parts=parts, products_s=keep.products_s,
                              pass_s_per_byte=min(a.pass_s_per_byte, b.pass_s_per_byte),
                              flop_rate=max(a.flop_rate, b.flop_rate),
                              traffic_bytes=a.traffic_bytes, box_flops=a.box_flops)


CASES = [(cpd, "exact") for cpd in SIZES] + [(30, "factorized")]


def _id(case) -> str:
    cpd, viscous = case
    return f"cpd{cpd}" + ("" if viscous == "exact" else f"-{viscous}")


@pytest.mark.parametrize("case", CASES, ids=_id)
def test_bench_roofline(benchmark, case):
    cpd, viscous = case
    sim = build(cpd, 90.0, v_over_vt=1.0, viscous_solve=viscous)
    for _ in range(WARMUP):
        sim.step()
    bound_before = roofline.step_bound(sim)
    T = sim.fluid.timings
    t0 = T.as_dict()
    cpu: list[float] = []

    def step():
        c0 = time.process_time()
        sim.step()
        cpu.append(time.process_time() - c0)

    benchmark.group = "roofline"
    benchmark.pedantic(step, rounds=ROUNDS[cpd], iterations=1, warmup_rounds=0)
    t1 = T.as_dict()
    bound = _min_bound(bound_before, roofline.step_bound(sim))
    n = t1["n_steps"] - t0["n_steps"]
    per = {k: (t1[k] - t0[k]) / n for k in roofline.PARTS if k != "body_and_driver"}
    mean_cpu, median_cpu, min_cpu = float(np.mean(cpu)), float(np.median(cpu)), min(cpu)
    per["body_and_driver"] = max(mean_cpu - sum(per.values()), 0.0)
    # the headline ratio from paired blocks: the bound, then the step, measured seconds
    # apart, BLOCKS times; the median of the blocks' ratios
    block_ratios = []
    for _ in range(BLOCKS):
        b = roofline.step_bound(sim, repeats=5)
        sim.step()  # the bound's copy sweep evicted the step's arrays: one untimed step
        fastest = math.inf
        for _ in range(STEPS_PER_BLOCK[cpd]):
            c0 = time.process_time()
            sim.step()
            fastest = min(fastest, time.process_time() - c0)
        block_ratios.append(fastest / b.total)
        bound = _min_bound(bound, b)
    step_over_bound = float(np.median(block_ratios))
    solve_over_products = roofline.solves_alone(sim) / bound.products_s
    step_solves_over_products = per["elliptic"] / bound.products_s
    g = sim.grid
    info = {
        "cells_per_diameter": cpd, "viscous_solve": viscous, "nx": g.x.n, "ny": g.y.n,
        "n_cells": g.n_cells,
        "timed_steps": n, "step_median_cpu_s": median_cpu, "step_mean_cpu_s": mean_cpu,
        "step_min_cpu_s": min_cpu, "step_median_over_bound": median_cpu / bound.total,
        "bound_s": bound.total, "products_s": bound.products_s,
        "flop_rate": bound.flop_rate, "pass_s_per_byte": bound.pass_s_per_byte,
        "box_flops": bound.box_flops,
        "step_over_bound": step_over_bound, "solve_over_products": solve_over_products,
        "step_solves_over_products": step_solves_over_products,
        "block_ratios": block_ratios, "step_min_over_bound": min_cpu / bound.total,
    }
    for k in roofline.PARTS:
        info[f"bound_{k}_s"] = bound.parts[k]
        info[f"step_{k}_s"] = per[k]
        info[f"{k}_over_bound"] = per[k] / bound.parts[k] if bound.parts[k] > 0 else None
        info[f"traffic_{k}_bytes"] = bound.traffic_bytes[k]
    # the in-step solves' ratio depends on what the caches hold (1.29-1.55 between runs):
    # reported, not tracked, or it would flag regressions that are only the neighbours' load
    info["tracked_ratios"] = {"step_over_bound": step_over_bound,
                              "solve_over_products": solve_over_products}
    if cpd == 30 and viscous == "exact":
        info["ratio_targets"] = {"step_over_bound": TARGET_STEP,
                                 "solve_over_products": TARGET_SOLVES}
    benchmark.extra_info.update(info)
    assert bound.total > 0 and np.isfinite(step_over_bound), info
    # the bound is a lower bound: a step (or a solve) faster than it means the bound is wrong
    assert step_over_bound >= 1.0 and solve_over_products >= 1.0, info
