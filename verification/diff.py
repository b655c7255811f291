"""Compare two results.json documents: what moved, what flipped, what came and went.

A metric "moved" when ``|new - old| > abs + rel * max(|old|, |new|)`` with the tolerances the
new record declares for it (``register(..., tolerances=...)``), default rel 1e-6 and abs
1e-12. NaN equals NaN; NaN against a number, or a metric that appears or disappears, is
reported too. Verdict changes are listed per case, with the criteria that flipped.

Timings (wall and CPU times, times per step, shares of the step time, load averages, how
many runs came from a cache: whatever measures the machine rather than the physics) are
compared the same way but kept apart, in ``ReportDiff.timings`` and a section of their own;
``ReportDiff.metrics`` and ``empty`` are about physics only, so a rerun on another machine
never reads as "results moved". A metric is a timing when its case declares it
(``ctx.timing``, ``register(..., timings=...)``: the record's ``timings``) or when its name
says so (:func:`is_timing`; the records of older reports declare nothing).
"""

from __future__ import annotations

import math
import re
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any

from verification.case import DEFAULT_TOLERANCE


@dataclass(frozen=True)
class MetricChange:
    case: str
    metric: str
    old: float | None  # None: the metric is new
    new: float | None  # None: the metric is gone
    rel: float
    abs: float

    @property
    def rel_change(self) -> float:
        if self.old is None or self.new is None:
            return math.nan
        if self.old == 0:
            return math.inf if self.new != 0 else 0.0
        return (self.new - self.old) / abs(self.old)


@dataclass(frozen=True)
class VerdictChange:
    case: str
    old: bool
    new: bool
    criteria: tuple[tuple[str, bool | None, bool | None], ...]  # (name, old, new)


@dataclass
class ReportDiff:
    previous: dict[str, Any] = field(default_factory=dict)  # version, commit, date, tier
    added: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)
    verdicts: list[VerdictChange] = field(default_factory=list)
    metrics: list[MetricChange] = field(default_factory=list)  # physics metrics only
    timings: list[MetricChange] = field(default_factory=list)
    tier_changed: bool = False

    @property
    def empty(self) -> bool:
        """No case came or went, no verdict changed, no physics metric moved (timings do
        not count)."""
        return not (self.added or self.removed or self.verdicts or self.metrics)


# The timing names of the cases: a token "cpu", "ms", "speedup", "second(s)", "per_time",
# "load_average", "cached" or "ran"; "wall" only as a clock ("wall_time", "wall_s",
# "wall_sum", or "wall_..._s"), since the wall is also the physical one (wall_reached,
# C_M_wall); the prefix "share_" (seed-rebound's shares of the step time). A bare "time" is
# physics (t_c, the contact time) and does not count.
_TIMING_NAME = re.compile(
    r"(^|_)(cpu|ms|speedup|seconds?|per_time|load_average|cached|ran)(_|$)"
    r"|(^|_)wall_(time|s|sum|mean|max)(_|$)|^wall_.*_s$|^share_",
    re.IGNORECASE)


def is_timing(name: str, declared: Collection[str] = ()) -> bool:
    """Whether metric ``name`` measures the machine (declared by its case, or by its name)."""
    return name in declared or _TIMING_NAME.search(name) is not None


def _num(x: Any) -> float | None:
    if isinstance(x, bool) or x is None:
        return None
    try:
        return float(x)
    except (TypeError, ValueError):
        return None


def moved(old: float, new: float, rel: float, abs_: float) -> bool:
    if math.isnan(old) or math.isnan(new):
        return math.isnan(old) != math.isnan(new)
    if math.isinf(old) or math.isinf(new):
        return old != new
    return abs(new - old) > abs_ + rel * max(abs(old), abs(new))


def _criteria_flags(rec: dict[str, Any]) -> dict[str, bool]:
    flags = rec.get("criteria_passed")
    if isinstance(flags, dict):
        return {k: bool(v) for k, v in flags.items()}
    # Older records: the verdict is the suffix of the criterion text.
    return {k: str(v).rstrip().endswith("pass") for k, v in rec.get("criteria", {}).items()}


def diff_results(old: dict[str, Any] | None, new: dict[str, Any]) -> ReportDiff:
    """Differences from results document ``old`` to ``new`` (``{"cases": {...}, ...}``)."""
    d = ReportDiff()
    if not old:
        return d
    d.previous = {k: old.get(k) for k in ("version", "commit", "generated", "tier")}
    d.tier_changed = old.get("tier") != new.get("tier")
    oc, nc = old.get("cases", {}), new.get("cases", {})
    d.added = sorted(set(nc) - set(oc))
    d.removed = sorted(set(oc) - set(nc))
    for cid in sorted(set(oc) & set(nc)):
        o, n = oc[cid], nc[cid]
        if bool(o.get("passed")) != bool(n.get("passed")):
            fo, fn = _criteria_flags(o), _criteria_flags(n)
            flips = tuple((k, fo.get(k), fn.get(k)) for k in sorted(set(fo) | set(fn))
                          if fo.get(k) != fn.get(k))
            d.verdicts.append(VerdictChange(cid, bool(o.get("passed")),
                                            bool(n.get("passed")), flips))
        tols = n.get("tolerances") or {}
        declared = {*o.get("timings", []), *n.get("timings", [])}
        om, nm = o.get("metrics", {}), n.get("metrics", {})
        for name in list(nm) + [k for k in om if k not in nm]:
            tol = {**DEFAULT_TOLERANCE, **tols.get(name, {})}
            a, b = _num(om.get(name)), _num(nm.get(name))
            if a is None and b is None:
                continue
            if a is None or b is None or moved(a, b, tol["rel"], tol["abs"]):
                change = MetricChange(cid, name, a, b, tol["rel"], tol["abs"])
                (d.timings if is_timing(name, declared) else d.metrics).append(change)
    return d


def _g(x: float | None) -> str:
    return "—" if x is None else f"{x:.8g}"


def to_markdown(d: ReportDiff, had_previous: bool) -> str:
    """The "changes since the previous report" section body."""
    if not had_previous:
        return "No previous report to compare with: this is the first one.\n"
    p = d.previous
    commit = (p.get("commit") or "unknown")[:10]
    lines = [f"Compared with the report v{p.get('version')} (commit `{commit}`, "
             f"{p.get('generated')}, tier {p.get('tier')}).", ""]
    if d.tier_changed:
        lines += ["**The previous report used another tier**: metrics are expected to move.",
                  ""]
    if d.empty:
        lines.append("No case added or removed, no verdict changed, no metric moved beyond "
                     "its tolerance.")
        return "\n".join(lines + _timings_section(d.timings)) + "\n"
    if d.added:
        lines.append("Cases added: " + ", ".join(f"`{c}`" for c in d.added) + ".")
    if d.removed:
        lines.append("Cases removed: " + ", ".join(f"`{c}`" for c in d.removed) + ".")
    if d.added or d.removed:
        lines.append("")
    if d.verdicts:
        lines += ["Verdicts changed:", "", "| case | before | after | criteria that flipped |",
                  "|---|---|---|---|"]
        for v in d.verdicts:
            flips = "; ".join(
                f"`{k}` {_pf(a)} → {_pf(b)}" for k, a, b in v.criteria) or "—"
            lines.append(f"| `{v.case}` | {_pf(v.old)} | {_pf(v.new)} | {flips} |")
        lines.append("")
    if d.metrics:
        lines += ["Metrics that moved beyond their tolerance:", ""] + _change_table(d.metrics)
    else:
        lines.append("No metric moved beyond its tolerance.")
    return "\n".join(lines + _timings_section(d.timings)) + "\n"


def _change_table(changes: list[MetricChange]) -> list[str]:
    lines = ["| case | metric | before | after | relative change | tolerance (rel, abs) |",
             "|---|---|---|---|---|---|"]
    for m in changes:
        rc = m.rel_change
        rcs = "new" if m.old is None else "gone" if m.new is None else f"{rc:+.3g}"
        lines.append(f"| `{m.case}` | `{m.metric}` | {_g(m.old)} | {_g(m.new)} | {rcs} | "
                     f"{m.rel:g}, {m.abs:g} |")
    return lines


def _timings_section(timings: list[MetricChange]) -> list[str]:
    if not timings:
        return []
    return ["", "Timings (they measure the machine and the cache, not the physics; never "
                "counted as moved results) that changed beyond their tolerance:", "",
            *_change_table(timings)]


def _pf(x: bool | None) -> str:
    return "—" if x is None else ("pass" if x else "**FAIL**")
