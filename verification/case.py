"""What a verification case is: a registered function that runs itself and returns a record.

Each case lives in one file of ``verification/cases/`` (:func:`discover` imports them all)
whose docstring states the problem, the reference (formula and original source) and the
check (criteria and thresholds); ``verification/CASES.md`` is the matrix of all of them.
The file registers one function, named ``run`` in every case, with :func:`register` (id,
title, reference, the parameters of each tier, headline, tolerances). ``run`` receives a
:class:`CaseContext` and uses it to write tables and figures and to check acceptance
criteria. Whatever the case measured goes into ``ctx.metrics``; every check goes into
``ctx.criteria``; the record's verdict is the conjunction of its checks. A measure of the
machine rather than of the physics (a wall or CPU time, a time per step) is recorded with
``ctx.timing`` (or named in ``register(..., timings=...)``): the report's diff lists
timings apart and never counts them as moved results. Costs and machine figures belong in
the record (metrics, notes), not in a case's docstring.

    @register("poisson-exact", title="...", reference="...",
              params={"quick": {...}, "full": {...}})
    def run(ctx):
        ...
        ctx.metric("max_rel_residual", r)
        ctx.check("max_rel_residual", r, "<=", 1e-10)

:func:`run_case` (used by ``python -m verification run`` and by the report builder) sets up
what every case runs in, so that no case does it itself: matplotlib's Agg canvas (figures
go to files, never to a screen) and, when the tier's parameters have ``numba_threads``, the
number of threads of the numba kernels (restored afterwards; results do not depend on it).
"""

from __future__ import annotations

import importlib
import math
import operator
import pkgutil
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from core.atomic import atomic_path
from verification.tables import write_table

TIERS = ("quick", "full")

_OPS: dict[str, Callable[[float, float], bool]] = {
    "<=": operator.le,
    "<": operator.lt,
    ">=": operator.ge,
    ">": operator.gt,
}


@dataclass
class Case:
    id: str
    title: str
    reference: str
    run: Callable[[CaseContext], None]
    params: dict[str, dict[str, Any]]
    module: str
    headline: str | None = None  # metric shown in the report's summary (default: first)
    tolerances: dict[str, dict[str, float]] = field(default_factory=dict)
    timings: tuple[str, ...] = ()  # metrics that measure the machine, not the physics

    def params_for(self, tier: str) -> dict[str, Any]:
        if tier not in TIERS:
            raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
        return dict(self.params.get(tier, {}))


@dataclass
class CaseContext:
    """Handed to a case's ``run``; collects what the case measured and decided."""

    case_id: str
    tier: str
    out_dir: Path  # the report folder being written (tables/ and figures/ inside)
    params: dict[str, Any]
    raw_dir: Path | None = None  # ignored by git: VTK fields, large arrays
    progress: bool = True
    metrics: dict[str, float] = field(default_factory=dict)
    criteria: dict[str, str] = field(default_factory=dict)
    passed_flags: dict[str, bool] = field(default_factory=dict)
    timing_names: list[str] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def metric(self, name: str, value: float) -> float:
        value = float(value)
        self.metrics[name] = value
        return value

    def timing(self, name: str, value: float) -> float:
        """Record a metric that measures the machine (a wall or CPU time, a time per step):
        the report's diff shows it among the timings, never as a moved result."""
        if name not in self.timing_names:
            self.timing_names.append(name)
        return self.metric(name, value)

    def check(self, name: str, value: float, op: str, threshold: float) -> bool:
        """Record an acceptance criterion ``value op threshold``; NaN always fails."""
        value = float(value)
        ok = (not math.isnan(value)) and _OPS[op](value, threshold)
        self.criteria[name] = (
            f"{name} {op} {threshold:g} (measured {value:.6g}): {'pass' if ok else 'FAIL'}"
        )
        self.passed_flags[name] = bool(ok)
        return ok

    def check_true(self, name: str, ok: bool, description: str) -> bool:
        """Record a criterion that is a statement, e.g. 'errors fall with refinement'."""
        self.criteria[name] = f"{description}: {'pass' if ok else 'FAIL'}"
        self.passed_flags[name] = bool(ok)
        return bool(ok)

    def note(self, text: str) -> None:
        """A sentence for the report: what a deviation means, why a choice was made."""
        self.notes.append(text)

    def table(
        self,
        table_id: str,
        title: str,
        columns: Sequence[str],
        rows: Sequence[Sequence[Any]],
        *,
        float_format: str = "{:.6g}",
    ) -> str:
        """Write ``tables/<table_id>.{csv,md,tex}`` and remember it; returns the md path."""
        rel = write_table(self.out_dir / "tables", table_id, title, columns, rows, float_format)
        paths = [f"tables/{table_id}.{ext}" for ext in ("csv", "md", "tex")]
        for p in paths:
            if p not in self.tables:
                self.tables.append(p)
        return rel

    def figure(self, name: str, fig: Any) -> str:
        """Save a matplotlib figure as ``figures/<name>.png`` and close it."""
        import matplotlib.pyplot as plt

        path = self.out_dir / "figures" / f"{name}.png"
        try:
            with atomic_path(path, ".png") as tmp:
                fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
        finally:
            plt.close(fig)
        rel = f"figures/{name}.png"
        if rel not in self.figures:
            self.figures.append(rel)
        return rel

    def add_figure_file(self, rel: str) -> None:
        """Register a figure the case wrote itself (e.g. a pyvista snapshot)."""
        if rel not in self.figures:
            self.figures.append(rel)

    @property
    def passed(self) -> bool:
        return bool(self.passed_flags) and all(self.passed_flags.values())


_REGISTRY: dict[str, Case] = {}

DEFAULT_TOLERANCE = {"rel": 1e-6, "abs": 1e-12}


def normalize_tolerances(tolerances: dict[str, Any]) -> dict[str, dict[str, float]]:
    """``{metric: rel | (rel, abs) | {"rel", "abs"}}`` -> ``{metric: {"rel", "abs"}}``."""
    out: dict[str, dict[str, float]] = {}
    for name, tol in tolerances.items():
        if isinstance(tol, int | float):
            t = {"rel": float(tol), "abs": DEFAULT_TOLERANCE["abs"]}
        elif isinstance(tol, dict):
            unknown = set(tol) - {"rel", "abs"}
            if unknown:
                raise ValueError(f"tolerance of {name!r}: unknown keys {sorted(unknown)}")
            t = {**DEFAULT_TOLERANCE, **{k: float(v) for k, v in tol.items()}}
        else:
            rel, abs_ = tol
            t = {"rel": float(rel), "abs": float(abs_)}
        if t["rel"] < 0 or t["abs"] < 0:
            raise ValueError(f"tolerance of {name!r} must be non-negative, got {t}")
        out[name] = t
    return out


def register(
    case_id: str,
    *,
    title: str,
    reference: str,
    params: dict[str, dict[str, Any]] | None = None,
    headline: str | None = None,
    tolerances: dict[str, Any] | None = None,
    timings: Sequence[str] = (),
) -> Callable[[Callable[[CaseContext], None]], Callable[[CaseContext], None]]:
    """Register a case.

    ``headline`` names the metric shown in the report's summary table (default: the first
    metric the case records). ``tolerances`` maps a metric name to how far it may move
    between two reports before the report's diff lists it: a relative tolerance (float), a
    ``(rel, abs)`` pair or ``{"rel": ..., "abs": ...}``; the default is rel 1e-6, abs 1e-12.
    ``timings`` names metrics that measure the machine (as ``ctx.timing`` does); the diff
    also recognizes the usual timing names by themselves (:func:`verification.diff.is_timing`).
    """
    tols = normalize_tolerances(tolerances or {})

    def deco(fn: Callable[[CaseContext], None]) -> Callable[[CaseContext], None]:
        if case_id in _REGISTRY and _REGISTRY[case_id].module != fn.__module__:
            raise ValueError(f"case id {case_id!r} registered twice")
        _REGISTRY[case_id] = Case(
            id=case_id,
            title=title,
            reference=reference,
            run=fn,
            params=params or {"quick": {}, "full": {}},
            module=fn.__module__,
            headline=headline,
            tolerances=tols,
            timings=tuple(timings),
        )
        return fn

    return deco


def discover() -> dict[str, Case]:
    """Import every module of ``verification.cases`` so that each registers itself."""
    import verification.cases as pkg

    for info in pkgutil.iter_modules(pkg.__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"verification.cases.{info.name}")
    return dict(_REGISTRY)


@contextmanager
def case_environment(params: dict[str, Any]) -> Iterator[None]:
    """What every case runs in: the Agg backend, and ``params["numba_threads"]`` threads for
    the numba kernels when the case's tier sets it (``core.numba_threads``: the previous
    count is restored after the case, also when it raises)."""
    import matplotlib

    from core import numba_threads

    matplotlib.use("Agg")
    with numba_threads(params.get("numba_threads")):
        yield


def run_case(
    case: Case,
    tier: str,
    out_dir: Path,
    raw_dir: Path | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run one case in :func:`case_environment` and return its ``results.json`` record (the
    schema of ``verification/CASES.md``).

    A case that raises is recorded as failed with the error as its criterion, so one broken
    case never hides the others.
    """
    ctx = CaseContext(
        case_id=case.id,
        tier=tier,
        out_dir=Path(out_dir),
        params=case.params_for(tier),
        raw_dir=raw_dir,
        progress=progress,
    )
    t0 = time.perf_counter()
    error = None
    try:
        with case_environment(ctx.params):
            case.run(ctx)
        threads = ctx.params.get("numba_threads")
        if threads is not None:
            ctx.note(f"numba kernels ran on {threads} thread(s) (the tier's numba_threads, "
                     "set by the case runner; the results do not depend on it, the "
                     "benchmarks measure the speed).")
    except Exception as exc:  # noqa: BLE001 - recorded, not swallowed
        import traceback

        error = f"{type(exc).__name__}: {exc}"
        ctx.criteria["ran_to_completion"] = f"case raised {error}: FAIL"
        ctx.passed_flags["ran_to_completion"] = False
        ctx.notes.append("Traceback:\n" + traceback.format_exc())
    wall = time.perf_counter() - t0
    if not ctx.passed_flags:
        ctx.criteria["has_criteria"] = "the case recorded no acceptance criterion: FAIL"
        ctx.passed_flags["has_criteria"] = False
    # A declared headline that was never measured stays declared: the report shows it missing.
    headline = case.headline or next(iter(ctx.metrics), None)
    return {
        "title": case.title,
        "reference": case.reference,
        "tier": tier,
        "passed": ctx.passed,
        "criteria": ctx.criteria,
        "metrics": ctx.metrics,
        "tables": ctx.tables,
        "figures": ctx.figures,
        "wall_time_s": round(wall, 3),
        "notes": ctx.notes,
        "params": ctx.params,
        "error": error,
        # optional fields (CASES.md: the record schema's extensions)
        "criteria_passed": dict(ctx.passed_flags),
        "headline": headline,
        "tolerances": case.tolerances,
        "timings": sorted({*case.timings, *ctx.timing_names}),
    }
