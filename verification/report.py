"""Build the versioned verification report ``reports/v<version>/``.

    python -m verification report [--tier quick|full] [--cases ID,...] [--fresh]

For each selected case: reuse the cached record when the case's inputs hash is unchanged
(:mod:`verification.cache`), otherwise run it. Cases not selected by ``--cases`` are kept
from the existing report of the same version (same tier), or taken from the cache, so the
report stays complete. Everything is written into a temporary sibling folder and swapped in
atomically: an interrupted run never leaves a half-written report. Then
``reports/index.md`` is regenerated from the version folders.

Layout of the folder (VERIFICATION.md): ``report.md``, ``report.html`` (self-contained),
``results.json``, ``provenance.json``, ``tables/<id>.{csv,md,tex}``, ``figures/*.png``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from verification import provenance as prov
from verification.cache import ResultCache
from verification.case import TIERS, Case, discover, run_case
from verification.diff import ReportDiff, diff_results
from verification.html import markdown_to_html
from verification.report_md import render_index, render_report

STATUS_RAN, STATUS_CACHED, STATUS_KEPT = "ran", "cached", "kept"


@dataclass
class ReportOutcome:
    folder: Path
    results: dict[str, Any]
    provenance: dict[str, Any]
    diff: ReportDiff
    selected: list[str]
    ran: list[str] = field(default_factory=list)
    cached: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Every case selected for this run passed (kept cases do not decide the exit code)."""
        cases = self.results["cases"]
        return all(cases[c]["passed"] for c in self.selected)

    @property
    def exit_code(self) -> int:
        return 0 if self.passed else 1


# ---------------------------------------------------------------------------------------
# helpers


def _jsonable(x: Any) -> Any:
    """``json.dumps`` default: numpy scalars and arrays, paths, anything else as repr."""
    if hasattr(x, "tolist"):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, set | frozenset):
        return sorted(x, key=repr)
    return repr(x)


def dump_json(obj: Any) -> str:
    return json.dumps(obj, indent=2, sort_keys=True, default=_jsonable) + "\n"


def _version_key(v: str) -> tuple:
    try:
        from packaging.version import Version

        return (0, Version(v))
    except Exception:  # noqa: BLE001 - packaging missing or an odd version string
        parts = re.findall(r"\d+", v)
        return (1, tuple(int(p) for p in parts), v)


def version_folders(reports_dir: Path) -> dict[str, Path]:
    """Published ``v<version>`` folders that hold a results.json."""
    out = {}
    if reports_dir.is_dir():
        for p in reports_dir.iterdir():
            if p.is_dir() and p.name.startswith("v") and (p / "results.json").is_file():
                out[p.name[1:]] = p
    return out


def _load_json(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def previous_results(reports_dir: Path, version: str) -> dict[str, Any] | None:
    """The same version's results (a re-run), else the newest older version's."""
    folders = version_folders(reports_dir)
    if version in folders:
        return _load_json(folders[version] / "results.json")
    try:
        older = [v for v in folders if _version_key(v) < _version_key(version)]
    except TypeError:  # incomparable version schemes: compare as strings
        older = [v for v in folders if v < version]
    if not older:
        return None
    try:
        newest = max(older, key=_version_key)
    except TypeError:
        newest = max(older)
    return _load_json(folders[newest] / "results.json")


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return False  # a leftover of this process, not a build in progress
    try:
        os.kill(pid, 0)  # signal 0: existence check only
    except (ProcessLookupError, OverflowError):
        return False
    except PermissionError:
        return True
    return True


_TEMP = re.compile(r"^\.v(?P<version>.+)\.(?P<kind>tmp|old)-(?P<pid>\d+)$")


def recover(reports_dir: Path) -> list[str]:
    """Clean up after a killed build: drop dead temp folders, restore a report that was
    renamed away when the process died between the two renames of the swap."""
    actions = []
    if not reports_dir.is_dir():
        return actions
    for p in sorted(reports_dir.iterdir()):
        m = _TEMP.match(p.name)
        if not m or not p.is_dir() or _pid_alive(int(m["pid"])):
            continue
        published = reports_dir / f"v{m['version']}"
        if m["kind"] == "old" and not published.exists():
            os.rename(p, published)
            actions.append(f"restored {published.name} from {p.name}")
        else:
            shutil.rmtree(p, ignore_errors=True)
            actions.append(f"removed stale {p.name}")
    return actions


def _copy_files(rec: dict[str, Any], src: Path, dst: Path, owner: str,
                claimed: dict[str, str]) -> list[str]:
    """Copy a record's tables and figures; return warnings (missing files, clashes)."""
    warnings = []
    for rel in (*rec.get("tables", []), *rec.get("figures", [])):
        if rel in claimed and claimed[rel] != owner:
            warnings.append(f"`{rel}` is written by both `{claimed[rel]}` and `{owner}`; "
                            f"the report shows `{owner}`'s")
        claimed[rel] = owner
        s = src / rel
        if not s.is_file():
            warnings.append(f"`{rel}` is listed by the case but was not found")
            continue
        d = dst / rel
        d.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(s, d)
    return warnings


def _as_case_dict(cases: Mapping[str, Case] | Iterable[Case] | None) -> dict[str, Case]:
    if cases is None:
        return discover()
    if isinstance(cases, Mapping):
        return dict(cases)
    return {c.id: c for c in cases}


def _verdict_line(cid: str, rec: dict[str, Any]) -> str:
    verdict = "PASS" if rec["passed"] else "FAIL"
    h = rec.get("headline")
    head = ""
    if h and h in rec.get("metrics", {}):
        head = f"  {h}={rec['metrics'][h]:.4g}"
    how = {STATUS_RAN: f"{rec.get('wall_time_s', 0):.1f} s",
           STATUS_CACHED: f"cached, computed {rec.get('computed_at')}"}[rec["status"]]
    failed = [k for k, ok in rec.get("criteria_passed", {}).items() if not ok]
    tail = f"  failed: {', '.join(failed)}" if failed else ""
    return f"{verdict}  {cid}{head}  ({how}){tail}"


# ---------------------------------------------------------------------------------------
# the builder


def build_report(
    tier: str = "quick",
    *,
    cases: Mapping[str, Case] | Iterable[Case] | None = None,
    ids: list[str] | None = None,
    fresh: bool = False,
    reports_dir: Path | str = "reports",
    cache_dir: Path | str = ".cache/verify",
    raw_dir: Path | str | None = None,
    progress: bool = True,
    echo: Callable[[str], None] | None = print,
    version: str | None = None,
    root: Path = prov.ROOT,
) -> ReportOutcome:
    """Run (or reuse) the cases of ``tier`` and publish ``<reports_dir>/v<version>/``.

    ``cases`` defaults to every registered case (:func:`discover`); tests pass their own.
    ``ids`` selects a subset; the other cases are merged from the existing report.
    """
    if tier not in TIERS:
        raise ValueError(f"tier must be one of {TIERS}, got {tier!r}")
    t_start = time.perf_counter()
    prov.clear_caches()
    registry = _as_case_dict(cases)
    unknown = [i for i in (ids or []) if i not in registry]
    if unknown:
        raise ValueError(f"unknown case id(s) {', '.join(unknown)}; registered: "
                         f"{', '.join(sorted(registry)) or 'none'}")
    selected = list(ids) if ids else sorted(registry)
    if not registry and echo:
        echo("warning: no verification case is registered; the report will be empty")
    version = version or prov.package_version(root)
    reports_dir = Path(reports_dir)
    reports_dir.mkdir(parents=True, exist_ok=True)
    for action in recover(reports_dir):
        if echo:
            echo(f"note: {action}")
    cache = ResultCache(cache_dir)
    published = reports_dir / f"v{version}"
    existing = _load_json(published / "results.json")
    previous = previous_results(reports_dir, version)
    hashes = {cid: prov.inputs_hash(c, tier, root) for cid, c in registry.items()}

    tmp = reports_dir / f".v{version}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        outcome = _build_into(tmp, tier, registry, selected, hashes, cache, fresh, existing,
                              published, previous, version, raw_dir, progress, echo, root,
                              t_start)
        _publish(tmp, published, reports_dir, version)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    outcome.folder = published
    write_index(reports_dir)
    return outcome


def _build_into(tmp: Path, tier: str, registry: dict[str, Case], selected: list[str],
                hashes: dict[str, str], cache: ResultCache, fresh: bool,
                existing: dict[str, Any] | None, published: Path,
                previous: dict[str, Any] | None, version: str, raw_dir: Any, progress: bool,
                echo: Callable[[str], None] | None, root: Path,
                t_start: float) -> ReportOutcome:
    staging = tmp / ".staging"
    records: dict[str, dict[str, Any]] = {}
    warnings: dict[str, list[str]] = {}
    claimed: dict[str, str] = {}
    outcome = ReportOutcome(tmp, {}, {}, ReportDiff(), selected)

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(selected), unit="case", desc="verify", leave=True)
    say = (bar.write if bar is not None else echo) if echo else None
    try:
        for cid in selected:
            case, key = registry[cid], hashes[cid]
            if bar is not None:
                bar.set_description(cid)
            entry = None if fresh else cache.get(key)
            if entry is not None:
                rec = dict(entry.record, status=STATUS_CACHED,
                           computed_at=entry.meta.get("computed_at"), inputs_hash=key)
                src = entry.folder
                outcome.cached.append(cid)
            else:
                stage = staging / cid
                rec = run_case(case, tier, stage, raw_dir=Path(raw_dir) if raw_dir else None,
                               progress=progress)
                rec.update(status=STATUS_RAN, computed_at=prov.now_iso(), inputs_hash=key)
                # A case that raised is not cached: the cause may be transient (a missing
                # optional package, a killed worker); an honest FAIL is cached like a pass.
                if rec.get("error") is None:
                    meta = {"case": cid, "tier": tier, "computed_at": rec["computed_at"],
                            "inputs": prov.case_inputs(case, tier, root)}
                    cache.put(key, {k: v for k, v in rec.items() if k != "status"}, meta,
                              stage)
                src = stage
                outcome.ran.append(cid)
            warnings[cid] = _copy_files(rec, src, tmp, cid, claimed)
            records[cid] = rec
            if say:
                say(_verdict_line(cid, rec))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()

    # Merge: cases not selected now come from the existing report (same tier) or the cache.
    for cid in sorted(set(registry) - set(selected)):
        old = (existing or {}).get("cases", {}).get(cid)
        if old is not None and existing.get("tier") == tier:
            rec = dict(old, status=STATUS_KEPT, stale=old.get("inputs_hash") != hashes[cid])
            warnings[cid] = _copy_files(rec, published, tmp, cid, claimed)
            outcome.kept.append(cid)
        elif (entry := cache.get(hashes[cid])) is not None:
            rec = dict(entry.record, status=STATUS_CACHED,
                       computed_at=entry.meta.get("computed_at"), inputs_hash=hashes[cid])
            warnings[cid] = _copy_files(rec, entry.folder, tmp, cid, claimed)
            outcome.cached.append(cid)
        else:
            outcome.missing.append(cid)
            continue
        records[cid] = rec
    shutil.rmtree(staging, ignore_errors=True)

    base = prov.collect(tier, root)
    ordered = {cid: records[cid] for cid in sorted(records)}
    results = {
        "version": version,
        "tier": tier,
        "generated": base["generated"],
        "commit": base["git"]["commit"],
        "dirty": base["git"]["dirty"],
        "cases": ordered,
    }
    base["cases"] = {
        cid: {"inputs_hash": r.get("inputs_hash"), "status": r["status"],
              "computed_at": r.get("computed_at"), "wall_time_s": r.get("wall_time_s"),
              "inputs": prov.case_inputs(registry[cid], tier, root)}
        for cid, r in ordered.items()
    }
    base["selected"] = selected
    base["not_in_report"] = outcome.missing
    base["report_wall_time_s"] = round(time.perf_counter() - t_start, 3)
    diff = diff_results(previous, results)
    outcome.results, outcome.provenance, outcome.diff = results, base, diff

    (tmp / "results.json").write_text(dump_json(results))
    (tmp / "provenance.json").write_text(dump_json(base))
    md = render_report(results, base, diff, previous is not None, warnings, tmp)
    (tmp / "report.md").write_text(md)
    title = f"Verification report v{version} ({tier})"
    (tmp / "report.html").write_text(markdown_to_html(md, tmp, title))
    return outcome


def _publish(tmp: Path, published: Path, reports_dir: Path, version: str) -> None:
    """Swap the finished folder in: two renames, the old report deleted only afterwards."""
    if published.exists():
        old = reports_dir / f".v{version}.old-{os.getpid()}"
        if old.exists():
            shutil.rmtree(old)
        os.rename(published, old)
        os.rename(tmp, published)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, published)


def write_index(reports_dir: Path) -> Path:
    """Regenerate ``reports/index.md`` from every published version folder (atomically)."""
    entries = []
    for v, folder in version_folders(reports_dir).items():
        res = _load_json(folder / "results.json") or {}
        entries.append((v, res))
    try:
        entries.sort(key=lambda e: _version_key(e[0]), reverse=True)
    except TypeError:
        entries.sort(key=lambda e: e[0], reverse=True)
    path = reports_dir / "index.md"
    tmp = reports_dir / f".index.md.tmp-{os.getpid()}"
    tmp.write_text(render_index(entries))
    os.replace(tmp, path)
    return path
