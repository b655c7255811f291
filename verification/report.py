"""Build the versioned verification report ``reports/v<version>/``.

    python -m verification report [--tier quick|full] [--cases ID,...] [--fresh]

For each selected case: reuse the cached record when the case's inputs hash is unchanged
and its files match their recorded hashes (:mod:`verification.cache`), otherwise run it.
Cases not selected by ``--cases`` are kept from the existing report of the same version
(same tier) when their files match the hashes that report recorded (``files_sha256``), or
taken from the cache, so the report stays complete; a damaged one is never copied as it is.
Each record carries the commit it was computed at (``computed_commit``). Everything is
written into a temporary sibling folder and swapped in atomically: an interrupted run never
leaves a half-written report. Then the tier folder's ``index.md`` is regenerated from the
version folders (also after a failed build). :func:`stale_report_problems` says whether a
published report still matches the code (the gate of ``tests/test_committed_report.py``).

Layout of the folder (``verification/REPORT.md``): ``report.md``, ``report.html`` (self-contained),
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

from core.atomic import fsync_folder, write_bytes, write_text
from verification import provenance as prov
from verification.cache import (
    CacheEntry,
    CaseCache,
    changed_code,
    file_problems,
    listed_files,
    sha256_file,
)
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
    return older_version_results(reports_dir, version)


def older_version_results(reports_dir: Path, version: str) -> dict[str, Any] | None:
    """The newest version older than ``version``'s results (None if there is none)."""
    folders = version_folders(reports_dir)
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
    for rel in listed_files(rec):
        if rel in claimed and claimed[rel] != owner:
            warnings.append(f"`{rel}` is written by both `{claimed[rel]}` and `{owner}`; "
                            f"the report shows `{owner}`'s")
        claimed[rel] = owner
        s = src / rel
        if not s.is_file():
            warnings.append(f"`{rel}` is listed by the case but was not found")
            continue
        write_bytes(dst / rel, s.read_bytes())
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
           STATUS_CACHED: f"cached, computed {rec.get('computed_at')}",
           STATUS_KEPT: f"kept, computed {rec.get('computed_at')}"}[rec["status"]]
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
    published = reports_dir / f"v{version}"
    tmp = reports_dir / f".v{version}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        builder = _Builder(tmp, tier, registry, selected, CaseCache(cache_dir), fresh,
                           published, Path(raw_dir) if raw_dir else None, progress, echo, root)
        # a re-run compares with this version's previous build and, for the reader of the
        # published report, with the previous version too (what the version changed)
        rerun = version in version_folders(reports_dir)
        older = older_version_results(reports_dir, version) if rerun else None
        outcome = builder.build(previous_results(reports_dir, version), version, t_start,
                                older)
        _publish(tmp, published, reports_dir, version)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        # also after a failure: a report published by a run killed before its index
        # was written must not stay missing from it
        if version_folders(reports_dir):
            write_index(reports_dir)
    outcome.folder = published
    return outcome


class _Builder:
    """One build: where each case's record comes from (ran, cached, kept) and the files
    that go with it, checked against their recorded hashes before they are reused."""

    def __init__(self, tmp: Path, tier: str, registry: dict[str, Case], selected: list[str],
                 cache: CaseCache, fresh: bool, published: Path, raw_dir: Path | None,
                 progress: bool, echo: Callable[[str], None] | None, root: Path) -> None:
        self.tmp, self.tier, self.registry, self.selected = tmp, tier, registry, selected
        self.cache, self.fresh, self.published = cache, fresh, published
        self.raw_dir, self.progress, self.echo, self.root = raw_dir, progress, echo, root
        self.say = echo
        self.hashes = {cid: prov.inputs_hash(c, tier, root) for cid, c in registry.items()}
        self.git = prov.git_info(root)
        self.existing = _load_json(published / "results.json")
        self.existing_prov = _load_json(published / "provenance.json") or {}
        self.staging = tmp / ".staging"
        self.records: dict[str, dict[str, Any]] = {}
        self.inputs: dict[str, Any] = {}  # the inputs each record was computed from
        self.warnings: dict[str, list[str]] = {}
        self.claimed: dict[str, str] = {}
        self.outcome = ReportOutcome(tmp, {}, {}, ReportDiff(), selected)

    # -- where a record comes from

    def _cached(self, cid: str, entry: CacheEntry) -> None:
        git = entry.meta.get("git") or {}
        rec = dict(entry.record, status=STATUS_CACHED, computed_at=entry.meta.get("computed_at"),
                   inputs_hash=entry.key, computed_commit=git.get("commit"),
                   computed_dirty=git.get("dirty"))
        self.inputs[cid] = entry.meta.get("inputs")
        self._take(cid, rec, entry.folder)
        self.outcome.cached.append(cid)

    def _run(self, cid: str) -> None:
        case, key = self.registry[cid], self.hashes[cid]
        stage = self.staging / cid
        rec = run_case(case, self.tier, stage, raw_dir=self.raw_dir, progress=self.progress)
        rec.update(status=STATUS_RAN, computed_at=prov.now_iso(), inputs_hash=key,
                   computed_commit=self.git["commit"], computed_dirty=self.git["dirty"])
        inputs = prov.case_inputs(case, self.tier, self.root)
        # A case that raised is not cached: the cause may be transient (a missing
        # optional package, a killed worker); an honest FAIL is cached like a pass.
        if rec.get("error") is None:
            meta = {"case": cid, "tier": self.tier, "computed_at": rec["computed_at"],
                    "inputs_hash": key, "inputs": inputs,
                    "git": {"commit": self.git["commit"], "dirty": self.git["dirty"]}}
            self.cache.put(key, {k: v for k, v in rec.items() if k != "status"}, meta, stage)
        self.inputs[cid] = inputs
        self._take(cid, rec, stage)
        self.outcome.ran.append(cid)

    def _kept(self, cid: str, old: dict[str, Any]) -> None:
        rec = dict(old, status=STATUS_KEPT, stale=old.get("inputs_hash") != self.hashes[cid])
        self.inputs[cid] = (self.existing_prov.get("cases", {}).get(cid) or {}).get("inputs")
        self._take(cid, rec, self.published)
        self.outcome.kept.append(cid)

    def _take(self, cid: str, rec: dict[str, Any], src: Path) -> None:
        self.warnings[cid] = _copy_files(rec, src, self.tmp, cid, self.claimed)
        self.records[cid] = rec

    def _from_cache(self, cid: str, damaged: str | None = None, fresh: bool = False) -> bool:
        """Take ``cid`` from the cache if it holds an intact entry (unless ``fresh``); say
        so when the cache or (``damaged``: what was wrong) the published case was not."""
        entry, problem = (None, None) if fresh else self.cache.lookup(self.hashes[cid])
        if entry is not None:
            if damaged and self.say:
                self.say(f"{damaged}: taking it from the cache")
            self._cached(cid, entry)
            return True
        if self.say:
            if problem:
                self.say(f"cache entry for {cid} is damaged ({problem}): recomputing")
            elif damaged:
                self.say(f"{damaged}: recomputing")
        return False

    # -- the build

    def build(self, previous: dict[str, Any] | None, version: str,
              t_start: float, older: dict[str, Any] | None = None) -> ReportOutcome:
        self._selected_cases()
        self._merge_the_others()
        shutil.rmtree(self.staging, ignore_errors=True)
        return self._write(previous, version, t_start, older)

    def _selected_cases(self) -> None:
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=len(self.selected), unit="case", desc="verify", leave=True)
            if self.echo:
                self.say = bar.write
        try:
            for cid in self.selected:
                if bar is not None:
                    bar.set_description(cid)
                if not self._from_cache(cid, fresh=self.fresh):
                    self._run(cid)
                if self.say:
                    self.say(_verdict_line(cid, self.records[cid]))
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
            self.say = self.echo

    def _merge_the_others(self) -> None:
        """Cases not selected now: kept from the existing report (same tier) when their
        files are intact, else from the cache, else recomputed if the report had them."""
        existing = self.existing if (self.existing or {}).get("tier") == self.tier else None
        for cid in sorted(set(self.registry) - set(self.selected)):
            old = (existing or {}).get("cases", {}).get(cid)
            if old is None:
                if not self._from_cache(cid):
                    self.outcome.missing.append(cid)
                continue
            hashes = old.get("files_sha256")
            problems = file_problems(self.published, listed_files(old), hashes)
            if not problems:
                self._kept(cid, old)
                continue
            why = (f"published {cid} is damaged ({'; '.join(problems)})" if hashes is not None
                   else f"published {cid} has no recorded content hashes (an older report)")
            if not self._from_cache(cid, why):
                self._run(cid)
                if self.say:
                    self.say(_verdict_line(cid, self.records[cid]))

    def _write(self, previous: dict[str, Any] | None, version: str,
               t_start: float, older: dict[str, Any] | None = None) -> ReportOutcome:
        tmp, outcome = self.tmp, self.outcome
        # the hashes of what is published: what the next build checks a kept case against
        for rec in self.records.values():
            rec["files_sha256"] = {rel: sha256_file(tmp / rel) for rel in listed_files(rec)
                                   if (tmp / rel).is_file()}
        base = prov.collect(self.tier, self.root)
        ordered = {cid: self.records[cid] for cid in sorted(self.records)}
        results = {
            "version": version,
            "tier": self.tier,
            "generated": base["generated"],
            "commit": base["git"]["commit"],
            "dirty": base["git"]["dirty"],
            "cases": ordered,
        }
        base["cases"] = {
            cid: {"inputs_hash": r.get("inputs_hash"), "status": r["status"],
                  "computed_at": r.get("computed_at"),
                  "computed_commit": r.get("computed_commit"),
                  "computed_dirty": r.get("computed_dirty"),
                  "wall_time_s": r.get("wall_time_s"), "inputs": self.inputs.get(cid)}
            for cid, r in ordered.items()
        }
        base["selected"] = self.selected
        base["not_in_report"] = outcome.missing
        base["report_wall_time_s"] = round(time.perf_counter() - t_start, 3)
        diff = diff_results(previous, results)
        outcome.results, outcome.provenance, outcome.diff = results, base, diff

        write_text(tmp / "results.json", dump_json(results))
        write_text(tmp / "provenance.json", dump_json(base))
        older_diff = diff_results(older, results) if older is not None else None
        md = render_report(results, base, diff, previous is not None, self.warnings, tmp,
                           older_diff)
        write_text(tmp / "report.md", md)
        title = f"Verification report v{version} ({self.tier})"
        write_text(tmp / "report.html", markdown_to_html(md, tmp, title))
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
    fsync_folder(reports_dir)  # the swap itself survives a crash


def index_text(reports_dir: Path) -> str:
    """``index.md`` of a tier folder: every published version folder, newest first."""
    entries = []
    for v, folder in version_folders(reports_dir).items():
        res = _load_json(folder / "results.json") or {}
        entries.append((v, res))
    try:
        entries.sort(key=lambda e: _version_key(e[0]), reverse=True)
    except TypeError:
        entries.sort(key=lambda e: e[0], reverse=True)
    return render_index(entries)


def write_index(reports_dir: Path) -> Path:
    """Regenerate ``<reports_dir>/index.md`` from every published version folder
    (atomically)."""
    return write_text(reports_dir / "index.md", index_text(reports_dir))

# ---------------------------------------------------------------------------------------
# staleness: does a published report still match the code?

# what each part of provenance.case_inputs is, for a reader told that it changed
_INPUT_PARTS = {
    "case_id": "case id",
    "tier": "tier",
    "params": "params (the tier's parameters)",
    "version": "package version",
    "module": "case module (where the case is registered)",
    "scenes_sha256": "scenes (scenes/**/*.toml)",
}
_MAX_FILES_NAMED = 8  # changed code files a staleness message names, the rest are counted


def _jsonish(value: Any) -> Any:
    """In JSON terms (tuples are lists), so recorded and current inputs compare alike."""
    return json.loads(json.dumps(value, sort_keys=True, default=repr))


def changed_files(old: Mapping[str, str], new: Mapping[str, str]) -> list[str]:
    """The code files whose hash differs (:func:`verification.cache.changed_code`), each
    with how: ``core/x.py (edited)``, ``(now imported)``, ``(no longer imported)``."""
    def how(path: str) -> str:
        return "now imported" if path not in old else \
            "no longer imported" if path not in new else "edited"

    return [f"{path} ({how(path)})" for path in changed_code(old, new)]


def changed_inputs(recorded: dict[str, Any] | None, current: dict[str, Any]) -> list[str]:
    """Which components of the case inputs differ (readable names): each code file that
    changed (:func:`changed_files`), then the other parts."""
    if not isinstance(recorded, dict):
        return ["unknown (provenance.json records no inputs for it)"]
    if not isinstance(recorded.get("code"), dict):
        return ["inputs recorded in an older format (before the keys followed the imports: "
                "case source, core sources, tools)"]
    old, new = _jsonish(recorded), _jsonish(current)
    files = changed_files(old["code"], new.get("code", {}))
    if len(files) > _MAX_FILES_NAMED:
        files = [*files[:_MAX_FILES_NAMED],
                 f"{len(files) - _MAX_FILES_NAMED} more code file(s)"]
    keys = [k for k in new if k not in old] + list(old)
    parts = [_INPUT_PARTS.get(k, k) for k in dict.fromkeys(keys)
             if k != "code" and old.get(k) != new.get(k)]
    return files + parts


def stale_report_problems(folder: Path, tier: str, registry: Mapping[str, Case],
                          root: Path = prov.ROOT, *, complete: bool = True) -> list[str]:
    """Why the published report in ``folder`` no longer matches the code at ``root``: a
    case whose recorded inputs hash differs from :func:`provenance.inputs_hash` now (with
    what changed and the command that rebuilds it), a case that is no longer registered,
    and, when ``complete`` (the quick tier: the report holds every case), a registered case
    the report lacks. Empty when the report is current."""
    prov.clear_caches()
    name = folder.relative_to(root) if folder.is_relative_to(root) else folder
    tier_flag = "--tier full " if tier == "full" else ""
    rebuild = "nox -s verify" + (" -- --tier full" if tier == "full" else "")
    results = _load_json(folder / "results.json")
    if results is None:
        return [f"{name}: no report there (no readable results.json); build it: {rebuild}"]
    if results.get("tier") != tier:
        return [f"{name}: a {results.get('tier')!r} report where a {tier!r} one belongs; "
                f"rebuild it: {rebuild}"]
    recorded_inputs = (_load_json(folder / "provenance.json") or {}).get("cases", {})
    cases = results.get("cases", {})
    problems = []
    for cid in sorted(cases):
        fix = f"nox -s verify -- {tier_flag}--cases {cid}"
        if cid not in registry:
            problems.append(f"{name}: case `{cid}` is in the report but no longer registered; "
                            f"rebuild the report: {rebuild}")
            continue
        current = prov.inputs_hash(registry[cid], tier, root)
        recorded = cases[cid].get("inputs_hash")
        if recorded != current:
            what = changed_inputs((recorded_inputs.get(cid) or {}).get("inputs"),
                                  prov.case_inputs(registry[cid], tier, root))
            problems.append(f"{name}: case `{cid}` is stale: recorded inputs hash {recorded}, "
                            f"current {current} (changed: {', '.join(what) or 'unknown'}); "
                            f"fix: {fix}")
    if complete:
        problems += [f"{name}: registered case `{cid}` is not in the report; fix: "
                     f"nox -s verify -- {tier_flag}--cases {cid}"
                     for cid in sorted(set(registry) - set(cases))]
    return problems
