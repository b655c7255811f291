"""Work-precision helpers: timing with repetitions, Pareto front, log-log slope, figure.

A work-precision diagram plots the error of an answer against what it cost (wall time here),
both on log axes, one curve per method or fidelity (Hairer & Wanner's "work-precision
diagrams"; the DiffEqBenchmarks convention). The helpers are pure functions of arrays, used by
``verification/cases/speed_vs_error.py`` and tested in ``tests/test_work_precision.py``.

Timing (:func:`time_call`). ``repeat`` repetitions of ``number`` calls each, after ``warmup``
discarded calls (JIT compilation, caches); the cost of one call is the **median** over the
repetitions of (repetition time / ``number``): on a shared, noisy machine the median ignores
the repetitions that another process slowed down, and the spread of the samples is kept so
that the report can say how noisy the machine was. ``budget_s`` stops the repetitions once
that much time was spent (at least one repetition always runs), so one call site serves both
a microsecond closed form (many repetitions) and a seconds-long solve (one or two).
:func:`autonumber` picks ``number`` so that one repetition lasts at least a target time
(``timeit.Timer.autorange``'s rule), which keeps the clock's resolution out of the
measurement of very cheap calls.

Pareto front (:func:`pareto_front`): the points that no other point dominates (cheaper or
equal AND at most as wrong, one of them strictly); among several methods these are the ones
worth using at some accuracy.

Slope (:func:`loglog_slope`): least-squares slope of ``log error`` against ``log cost`` over
the costliest ``last`` points (the asymptotic end of a ladder): ``-1`` means that ten times
the work buys ten times the accuracy. For a method of order ``p`` in ``h`` whose cost grows
as ``h^-q``, the slope is ``-p/q``.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Timing",
    "time_call",
    "autonumber",
    "pareto_front",
    "SlopeFit",
    "loglog_slope",
    "decreasing_with_cost",
    "Curve",
    "work_precision_figure",
]


# --------------------------------------------------------------------------- timing

@dataclass(frozen=True)
class Timing:
    """Cost of one call: ``median_s`` (wall) and ``cpu_median_s`` (process CPU time), the
    medians over the repetitions of (repetition time / ``number``). ``samples_s`` are the
    per-call wall times of each repetition; ``result`` the last call's return value."""

    median_s: float
    cpu_median_s: float
    samples_s: tuple[float, ...]
    cpu_samples_s: tuple[float, ...]
    number: int
    warmup: int
    result: Any = field(default=None, repr=False, compare=False)

    @property
    def repeats(self) -> int:
        return len(self.samples_s)

    @property
    def min_s(self) -> float:
        return min(self.samples_s)

    @property
    def max_s(self) -> float:
        return max(self.samples_s)

    @property
    def spread(self) -> float:
        """``(max - min) / median`` of the wall samples: 0 on a quiet machine."""
        return (self.max_s - self.min_s) / self.median_s if self.median_s > 0 else math.nan

    @property
    def calls(self) -> int:
        """Timed calls (not counting the warm-up)."""
        return self.repeats * self.number

    def describe(self) -> str:
        if self.repeats == 1 and self.number == 1:
            return "single run"
        calls = f"{self.number} calls each" if self.number > 1 else "1 call each"
        return f"median of {self.repeats} ({calls})"


def time_call(fn: Callable[[], Any], *, repeat: int = 5, number: int = 1, warmup: int = 0,
              budget_s: float | None = None,
              clock: Callable[[], float] = time.perf_counter,
              cpu_clock: Callable[[], float] = time.process_time) -> Timing:
    """Time ``fn()``: ``warmup`` untimed calls, then up to ``repeat`` repetitions of
    ``number`` calls; the median of the per-call times (module docstring).

    ``budget_s``: stop after the repetition in which the timed total reached it (at least
    one repetition runs). ``clock``/``cpu_clock`` are injectable for tests.
    """
    if repeat < 1 or number < 1 or warmup < 0:
        raise ValueError(f"need repeat >= 1, number >= 1, warmup >= 0 (got {repeat}, "
                         f"{number}, {warmup})")
    result = None
    for _ in range(warmup):
        result = fn()
    wall: list[float] = []
    cpu: list[float] = []
    spent = 0.0
    for _ in range(repeat):
        c0 = cpu_clock()
        t0 = clock()
        for _ in range(number):
            result = fn()
        t1 = clock()
        c1 = cpu_clock()
        wall.append((t1 - t0) / number)
        cpu.append((c1 - c0) / number)
        spent += t1 - t0
        if budget_s is not None and spent >= budget_s:
            break
    return Timing(float(statistics.median(wall)), float(statistics.median(cpu)), tuple(wall),
                  tuple(cpu), number, warmup, result)


def autonumber(fn: Callable[[], Any], target_s: float = 0.02, max_number: int = 10**6,
               clock: Callable[[], float] = time.perf_counter) -> int:
    """The smallest of 1, 2, 5, 10, 20, 50, ... calls that last at least ``target_s``
    together (the rule of ``timeit.Timer.autorange``), capped at ``max_number``."""
    i = 1
    while True:
        for k in (1, 2, 5):
            n = k * i
            t0 = clock()
            for _ in range(n):
                fn()
            if clock() - t0 >= target_s or n >= max_number:
                return min(n, max_number)
        i *= 10


# --------------------------------------------------------------------------- analysis

def _finite_pairs(cost: Sequence[float], error: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    c = np.asarray(cost, dtype=float).ravel()
    e = np.asarray(error, dtype=float).ravel()
    if c.shape != e.shape:
        raise ValueError(f"cost and error differ in length ({c.size} vs {e.size})")
    return c, e


def pareto_front(cost: Sequence[float], error: Sequence[float]) -> np.ndarray:
    """Indices of the non-dominated points (minimize both cost and error), by increasing cost.

    Point ``j`` dominates ``i`` when ``cost_j <= cost_i`` and ``error_j <= error_i`` with at
    least one strict inequality; equal points do not dominate each other (both are kept).
    Points with a NaN or infinite coordinate are never on the front.
    """
    c, e = _finite_pairs(cost, error)
    ok = np.isfinite(c) & np.isfinite(e)
    idx = np.flatnonzero(ok)
    front = []
    for i in idx:
        dominated = np.any((c[idx] <= c[i]) & (e[idx] <= e[i])
                           & ((c[idx] < c[i]) | (e[idx] < e[i])))
        if not dominated:
            front.append(int(i))
    return np.array(sorted(front, key=lambda k: (c[k], e[k])), dtype=int)


@dataclass(frozen=True)
class SlopeFit:
    """``log10 error = slope log10 cost + intercept`` over ``n`` points (``r_squared`` in
    log-log space; NaN when fewer than two usable points)."""

    slope: float
    intercept: float
    r_squared: float
    n: int

    def predict(self, cost: float | np.ndarray) -> float | np.ndarray:
        return 10.0 ** (self.intercept + self.slope * np.log10(np.asarray(cost, dtype=float)))


def loglog_slope(cost: Sequence[float], error: Sequence[float], last: int | None = None
                 ) -> SlopeFit:
    """Least-squares slope of ``log error`` against ``log cost`` over the ``last`` costliest
    points with positive finite values (all of them if ``last`` is None)."""
    c, e = _finite_pairs(cost, error)
    ok = np.isfinite(c) & np.isfinite(e) & (c > 0) & (e > 0)
    c, e = c[ok], e[ok]
    order = np.argsort(c)
    if last is not None:
        if last < 2:
            raise ValueError("a slope needs at least two points")
        order = order[-last:]
    x, y = np.log10(c[order]), np.log10(e[order])
    n = int(x.size)
    nan = math.nan
    if n < 2 or np.ptp(x) == 0.0:
        return SlopeFit(nan, nan, nan, n)
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid**2)) / ss_tot if ss_tot > 0 else 1.0
    return SlopeFit(float(slope), float(intercept), r2, n)


def decreasing_with_cost(cost: Sequence[float], error: Sequence[float]) -> bool:
    """True if, ordered by cost, the errors strictly decrease (and all are finite)."""
    c, e = _finite_pairs(cost, error)
    if c.size == 0 or not (np.all(np.isfinite(c)) and np.all(np.isfinite(e))):
        return False
    es = e[np.argsort(c, kind="stable")]
    return bool(np.all(np.diff(es) < 0))


# --------------------------------------------------------------------------- figure

@dataclass
class Curve:
    """One method/fidelity in a work-precision figure. ``line``: joined markers (a ladder of
    grids); otherwise isolated markers (one point per method). ``labels``: text per point."""

    label: str
    cost: Sequence[float]
    error: Sequence[float]
    line: bool = True
    marker: str = "o"
    labels: Sequence[str] | None = None
    style: Mapping[str, Any] = field(default_factory=dict)


def work_precision_figure(curves: Sequence[Curve], *, title: str = "",
                          xlabel: str = "wall time per answer (s)",
                          ylabel: str = "error", front: bool = True, ax: Any = None,
                          slope_last: int | None = 3, slope_of: Sequence[str] = (),
                          legend: Mapping[str, Any] | None = None):
    """Log-log error against cost, one curve per method; the Pareto front of all points as a
    thick grey line behind (``front``: only meaningful when the curves answer the same
    question); the fitted slope appended to the legend of the curves named in ``slope_of``
    (over their ``slope_last`` costliest points); ``legend``: keywords of ``ax.legend``.
    A curve whose label starts with ``_`` is left out of the legend. Returns the figure."""
    import matplotlib.pyplot as plt  # the case runner selected the Agg backend

    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
    else:
        fig = ax.figure
    all_c, all_e = [], []
    for cv in curves:
        c, e = _finite_pairs(cv.cost, cv.error)
        ok = np.isfinite(c) & np.isfinite(e) & (c > 0) & (e > 0)
        label = cv.label
        if cv.label in slope_of:
            fit = loglog_slope(c, e, last=slope_last)
            if math.isfinite(fit.slope):
                label = f"{label} (slope {fit.slope:.2f})"
        kw = {"marker": cv.marker, "label": label, **dict(cv.style)}
        if not cv.line:
            kw["linestyle"] = "none"
        order = np.argsort(c[ok])
        ax.plot(c[ok][order], e[ok][order], **kw)
        if cv.labels is not None:
            for ci, ei, t, g in zip(c, e, cv.labels, ok, strict=True):
                if g and t:
                    ax.annotate(t, (ci, ei), textcoords="offset points", xytext=(4, 4),
                                fontsize=7)
        all_c.extend(c[ok])
        all_e.extend(e[ok])
    if front and all_c:
        idx = pareto_front(all_c, all_e)
        if idx.size > 1:
            fc, fe = np.asarray(all_c)[idx], np.asarray(all_e)[idx]
            ax.step(fc, fe, where="post", color="0.6", lw=6, alpha=0.35, zorder=0,
                    label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(**{"fontsize": 7, **dict(legend or {})})
    return fig
