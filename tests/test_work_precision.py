"""Work-precision helpers (verification/work_precision.py): Pareto front, log-log slope,
timing by the median of repetitions. Fast: synthetic data and fake clocks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verification.work_precision import (
    Curve,
    autonumber,
    decreasing_with_cost,
    loglog_slope,
    pareto_front,
    time_call,
    work_precision_figure,
)

# --------------------------------------------------------------------------- Pareto front

def test_pareto_front_simple():
    cost = [1.0, 2.0, 3.0, 4.0, 2.5, 0.5]
    err = [1e-1, 1e-2, 5e-2, 1e-3, 1e-2, 2.0]
    # (2.5, 1e-2) is dominated by (2.0, 1e-2) (cheaper, equal error); (3, 5e-2) by (2, 1e-2)
    assert pareto_front(cost, err).tolist() == [5, 0, 1, 3]


def test_pareto_front_matches_brute_force_and_is_sorted():
    rng = np.random.default_rng(3)
    for _ in range(50):
        n = int(rng.integers(1, 30))
        c = rng.lognormal(size=n)
        e = rng.lognormal(size=n)
        if n > 3:  # ties on one coordinate
            c[1] = c[0]
            e[3] = e[2]
        front = pareto_front(c, e)
        expect = [i for i in range(n) if not any(
            c[j] <= c[i] and e[j] <= e[i] and (c[j] < c[i] or e[j] < e[i]) for j in range(n))]
        assert sorted(front.tolist()) == expect
        assert np.all(np.diff(c[front]) >= 0)
        # along the front, more cost buys strictly less error (or the same point again)
        assert np.all(np.diff(e[front]) <= 0)


def test_pareto_front_equal_points_and_nan():
    assert pareto_front([1.0, 1.0, 2.0], [1.0, 1.0, 0.5]).tolist() == [0, 1, 2]
    assert pareto_front([1.0, np.nan, 0.1], [1.0, 1e-9, np.inf]).tolist() == [0]
    assert pareto_front([], []).tolist() == []
    with pytest.raises(ValueError):
        pareto_front([1.0, 2.0], [1.0])


# --------------------------------------------------------------------------- slope

def test_loglog_slope_exact_power_law():
    cost = np.geomspace(1e-3, 10.0, 6)
    err = 3.0 * cost**-0.75
    fit = loglog_slope(cost, err)
    assert fit.slope == pytest.approx(-0.75, abs=1e-12)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    assert fit.predict(1.0) == pytest.approx(3.0, rel=1e-12)
    assert fit.n == 6


def test_loglog_slope_uses_costliest_points_in_any_order():
    # a pre-asymptotic (flat) start, then slope -1 over the three costliest points
    cost = np.array([1e2, 1e-2, 1e1, 1e-1, 1.0])
    err = np.where(cost < 0.5, 1.0, 1.0 / cost)
    assert loglog_slope(cost, err, last=3).slope == pytest.approx(-1.0, abs=1e-12)
    assert loglog_slope(cost, err).slope > -1.0  # all five: flattened by the start


def test_loglog_slope_noisy_synthetic():
    rng = np.random.default_rng(0)
    cost = np.geomspace(1e-2, 1e2, 40)
    err = cost ** (-2.0 / 3.0) * np.exp(rng.normal(0.0, 0.05, cost.size))
    fit = loglog_slope(cost, err)
    assert fit.slope == pytest.approx(-2.0 / 3.0, abs=0.03)
    assert 0.95 < fit.r_squared < 1.0


def test_loglog_slope_degenerate():
    assert math.isnan(loglog_slope([1.0], [1.0]).slope)
    assert math.isnan(loglog_slope([1.0, 1.0], [1.0, 2.0]).slope)  # no spread in cost
    assert math.isnan(loglog_slope([1.0, 2.0], [0.0, -1.0]).slope)  # no positive error
    with pytest.raises(ValueError):
        loglog_slope([1.0, 2.0, 3.0], [3.0, 2.0, 1.0], last=1)


def test_decreasing_with_cost():
    assert decreasing_with_cost([3.0, 1.0, 2.0], [0.1, 1.0, 0.5])
    assert not decreasing_with_cost([1.0, 2.0, 3.0], [1.0, 0.5, 0.5])  # stalls
    assert not decreasing_with_cost([1.0, 2.0], [1.0, np.nan])
    assert not decreasing_with_cost([], [])


# --------------------------------------------------------------------------- timing

class FakeClock:
    """Each call to ``fn`` advances the clock by the next duration of a list."""

    def __init__(self, durations):
        self.t = 0.0
        self.durations = list(durations)
        self.calls = 0

    def __call__(self):
        return self.t

    def fn(self):
        self.t += self.durations[self.calls]
        self.calls += 1
        return self.calls


def test_time_call_is_the_median_of_repetitions():
    # warm-up 100 s (discarded), then five repetitions with one slow outlier
    clk = FakeClock([100.0, 1.0, 1.2, 50.0, 0.9, 1.1])
    t = time_call(clk.fn, repeat=5, warmup=1, clock=clk, cpu_clock=clk)
    assert clk.calls == 6
    assert t.samples_s == pytest.approx((1.0, 1.2, 50.0, 0.9, 1.1))
    assert t.median_s == pytest.approx(1.1)
    assert t.cpu_median_s == pytest.approx(1.1)
    assert t.repeats == 5 and t.calls == 5 and t.warmup == 1
    assert t.result == 6  # the last call's value
    assert t.spread == pytest.approx((50.0 - 0.9) / 1.1)
    assert t.describe() == "median of 5 (1 call each)"


def test_time_call_per_call_time_with_number():
    clk = FakeClock([0.1] * 6 + [0.4] * 3 + [0.2] * 3)  # repetitions of 3 calls
    t = time_call(clk.fn, repeat=4, number=3, clock=clk, cpu_clock=clk)
    assert t.samples_s == pytest.approx((0.1, 0.1, 0.4, 0.2))
    assert t.median_s == pytest.approx(0.15)  # median of an even count: mean of the middle two
    assert t.calls == 12


def test_time_call_budget_stops_early_but_runs_once():
    clk = FakeClock([2.0, 2.0, 2.0, 2.0])
    t = time_call(clk.fn, repeat=4, budget_s=3.0, clock=clk, cpu_clock=clk)
    assert t.repeats == 2 and clk.calls == 2
    clk = FakeClock([10.0])
    t = time_call(clk.fn, repeat=4, budget_s=1.0, clock=clk, cpu_clock=clk)
    assert t.repeats == 1 and t.median_s == 10.0
    assert t.describe() == "single run"


def test_time_call_real_clock_and_arguments():
    t = time_call(lambda: sum(range(1000)), repeat=3, number=10)
    assert t.result == 499500
    assert t.repeats == 3 and t.median_s > 0 and t.min_s <= t.median_s <= t.max_s
    with pytest.raises(ValueError):
        time_call(lambda: None, repeat=0)


def test_autonumber_reaches_target():
    clk = FakeClock([0.001] * 10_000)
    n = autonumber(clk.fn, target_s=0.02, clock=clk)
    assert n == 20  # 1, 2, 5, 10 calls last < 0.02 s; 20 calls last 0.02 s


# --------------------------------------------------------------------------- figure

def test_work_precision_figure_draws_curves_and_front():
    import matplotlib

    matplotlib.use("Agg")
    curves = [Curve("a", [1.0, 2.0, 4.0], [1.0, 0.25, 0.0625]),
              Curve("b", [0.5], [2.0], line=False, marker="s", labels=["b0"])]
    fig = work_precision_figure(curves, title="t", slope_of=["a"])
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert any(lab.startswith("a (slope -2.00") for lab in labels)
    assert "Pareto front" in labels
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_rebound_growth_fits_the_exponent_of_a_power_law(tmp_path):
    # CPU = 0.1 n^2.5 and steps = 100 n: the fit returns those exponents exactly
    from verification.case import CaseContext
    from verification.cases.speed_vs_error import rebound_growth

    ctx = CaseContext(case_id="x", tier="quick", out_dir=tmp_path, params={})
    levels = [{"gap": n, "cells": 1000 * n**2, "steps": 100 * n, "cpu": 0.1 * n**2.5,
               "wall": 0.2 * n**2.5} for n in (5, 7, 10, 14)]
    rebound_growth(ctx, levels)
    assert ctx.metrics["rebound_cpu_exponent_gap_cells"] == pytest.approx(2.5, rel=1e-12)
    assert ctx.metrics["rebound_cpu_exponent_cells"] == pytest.approx(1.25, rel=1e-12)
    assert ctx.metrics["rebound_steps_exponent_gap_cells"] == pytest.approx(1.0, rel=1e-12)
    assert "| fit |" in (tmp_path / "tables" / "T-SVE-4.md").read_text()


def test_film_frontier_against_a_known_ladder(tmp_path):
    """Resolved ladder |e - e_ref| = 0.1, 0.01 at CPU 1, 10 s (the finest, at 100 s, is
    e_ref); corrected levels at 0.0316 for 0.5 s (on the frontier, and beating the
    resolved 1 s level: the resolved film needs 10^0.5 = 3.16 s for that error, 6.32 times
    more) and at 0.2 for 2 s (beaten by the resolved 1 s level, and outside its error
    range)."""
    from verification.case import CaseContext
    from verification.cases.speed_vs_error import film_frontier

    ctx = CaseContext(case_id="x", tier="quick", out_dir=tmp_path, params={})
    e_ref = 0.5
    ok = [{"cpd": c, "gap": g, "cells": 100 * c, "steps": 10, "cpu": cpu, "e": e_ref + d}
          for c, g, cpu, d in ((10, 5, 1.0, 0.1), (20, 10, 10.0, -0.01), (40, 20, 100.0, 0.0))]
    cor = [{"cpd": c, "cells": 50 * c, "steps": 10, "cpu": cpu, "e": e_ref + d}
           for c, cpu, d in ((15, 0.5, 10 ** -1.5), (30, 2.0, -0.2))]
    film_frontier(ctx, ok, cor)
    m = ctx.metrics
    assert m["film_frontier_points"] == 2  # corrected 0.5 s and resolved 10 s
    assert m["film_frontier_corrected_points"] == 1
    # in work (cells x steps): corrected 15 (7500 x 10) is the cheapest and beats resolved 10
    assert m["film_frontier_work_corrected_points"] == 1
    # the CPU frontier follows the clock: the report's diff lists it with the timings
    assert {"film_frontier_points", "film_frontier_corrected_points"} <= set(ctx.timing_names)
    assert "film_frontier_work_corrected_points" not in ctx.timing_names
    assert m["corrected_best_abs_error"] == pytest.approx(10 ** -1.5, rel=1e-12)
    assert m["corrected_best_cpu_ratio_at_error"] == pytest.approx(10 ** 0.5 / 0.5, rel=1e-9)
    assert m["corrected_max_cpu_ratio_at_error"] == pytest.approx(10 ** 0.5 / 0.5, rel=1e-9)
    text = (tmp_path / "tables" / "T-SVE-5.md").read_text()
    assert "corrected" in text and "resolved (reference)" in text
    assert (tmp_path / "figures" / "speed_vs_error_film.png").exists()
    assert "validated_best_abs_error" not in m  # no validated ladder given


def test_film_frontier_takes_the_validated_ladder_as_its_own_kind(tmp_path):
    """A validated level (neck band + gap damping) at 0.001 for 3 s beats the resolved 10 s
    level (0.01): it joins the frontier, its metrics are its own, and the default corrected
    ladder's are unchanged by it."""
    from verification.case import CaseContext
    from verification.cases.speed_vs_error import film_frontier

    ctx = CaseContext(case_id="x", tier="quick", out_dir=tmp_path, params={})
    e_ref = 0.5
    ok = [{"cpd": c, "gap": g, "cells": 100 * c, "steps": 10, "cpu": cpu, "e": e_ref + d}
          for c, g, cpu, d in ((10, 5, 1.0, 0.1), (20, 10, 10.0, -0.01), (40, 20, 100.0, 0.0))]
    cor = [{"kind": "corrected", "cpd": 15, "cells": 750, "steps": 10, "cpu": 0.5,
            "e": e_ref + 10 ** -1.5},
           {"kind": "validated", "cpd": 15, "cells": 900, "steps": 12, "cpu": 3.0,
            "e": e_ref - 0.001}]
    film_frontier(ctx, ok, cor)
    m = ctx.metrics
    assert m["corrected_best_abs_error"] == pytest.approx(10 ** -1.5, rel=1e-12)
    assert m["validated_best_abs_error"] == pytest.approx(0.001, rel=1e-9)
    assert m["validated_max_abs_error"] == pytest.approx(0.001, rel=1e-9)
    # frontier in CPU: corrected 0.5 s, validated 3 s (the resolved 10 s is beaten)
    assert m["film_frontier_points"] == 2
    assert m["film_frontier_validated_points"] == 1 and m["film_frontier_corrected_points"] == 1
    assert m["film_frontier_work_validated_points"] == 1
    assert math.isnan(m["validated_best_cpu_ratio_at_error"])  # below the ladder's errors
    assert "neck band + gap damping" in (tmp_path / "tables" / "T-SVE-5.md").read_text()
    assert not any("does not approach" in n for n in ctx.notes)  # one level: no trend


def test_film_frontier_says_when_a_corrected_ladder_moves_away_from_the_reference(tmp_path):
    from verification.case import CaseContext
    from verification.cases.speed_vs_error import film_frontier

    ctx = CaseContext(case_id="x", tier="quick", out_dir=tmp_path, params={})
    ok = [{"cpd": c, "gap": g, "cells": 100 * c, "steps": 10, "cpu": cpu, "e": 0.5 + d}
          for c, g, cpu, d in ((10, 5, 1.0, 0.01), (20, 10, 10.0, 0.004), (40, 20, 100.0, 0.0))]
    cor = [{"kind": "validated", "cpd": c, "cells": 90 * c, "steps": 12, "cpu": 0.1 * c,
            "e": 0.5 - d} for c, d in ((10, 0.005), (20, 0.01), (30, 0.015))]
    film_frontier(ctx, ok, cor)
    said = [n for n in ctx.notes if "does not approach" in n]
    assert len(said) == 1 and "neck band and the gap damping" in said[0]
    assert "0.005 on the coarsest, 0.015 on the finest" in said[0] and "0.004" in said[0]
