"""Where a report's numbers come from: versions, commit, machine, and the inputs of each case.

The inputs hash of a case is what the cache is keyed by and what provenance.json records. It
covers everything that can change the case's numbers without a version bump:

- the case id, the tier and the tier's params;
- the source of the case's module;
- the "core version": the package version and a hash of every ``core/**/*.py`` source;
- the "tools version": a hash of the helper modules of ``verification/`` that cases import
  (``case.py``, ``convergence.py``, ``tables.py``, any new helper), excluding the
  report-building modules listed in :data:`PRESENTATION_MODULES`, so that editing the report
  layout does not invalidate every cached result;
- the scene files ``scenes/**/*.toml`` (cases may load the paper's presets).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import inspect
import json
import os
import platform
import subprocess
import sys
import tomllib
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

# verification/ modules that only run cases or present results: not inputs of any case.
PRESENTATION_MODULES = frozenset(
    {"__init__.py", "__main__.py", "runner.py", "report.py", "provenance.py", "cache.py",
     "diff.py", "html.py", "report_md.py"}
)

DEPENDENCIES = ("numpy", "scipy", "numba", "matplotlib", "pyvista", "vtk", "sympy", "pyamg",
                "markdown", "tqdm")


def now_iso() -> str:
    """UTC time stamp, seconds resolution, ISO 8601."""
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def package_version(root: Path = ROOT) -> str:
    """``[project].version`` of ``pyproject.toml``; the installed metadata as a fallback."""
    try:
        with open(root / "pyproject.toml", "rb") as fh:
            return str(tomllib.load(fh)["project"]["version"])
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        try:
            return metadata.version("ibm-rebound-suite")
        except metadata.PackageNotFoundError:
            return "0+unknown"


def _git(args: list[str], root: Path, strip: bool = True) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                             timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if strip else out.stdout


def git_info(root: Path = ROOT) -> dict[str, Any]:
    """Commit, short commit, branch and dirty flag; ``None`` fields when git is unavailable.

    Dirty means the working tree differs from the commit anywhere but in ``reports/``
    (which the report itself writes): modified, staged or untracked files all count,
    since an untracked core module changes the numbers as much as a modified one.
    ``changed`` lists the first paths that make it dirty.
    """
    commit = _git(["rev-parse", "HEAD"], root)
    if commit is None:
        return {"commit": None, "short": None, "branch": None, "dirty": None, "changed": []}
    # porcelain lines are "XY path": the leading blank of " M path" is part of the format
    status = _git(["status", "--porcelain"], root, strip=False)
    changed = [] if status is None else [
        line[3:] for line in status.splitlines() if line[3:] and
        not line[3:].strip('"').startswith("reports/")]
    return {
        "commit": commit,
        "short": commit[:10],
        "branch": _git(["rev-parse", "--abbrev-ref", "HEAD"], root),
        "dirty": None if status is None else bool(changed),
        "changed": changed[:50],
    }


def dependency_versions() -> dict[str, str | None]:
    """Installed versions (from package metadata, without importing the packages)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in DEPENDENCIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def cpu_info() -> dict[str, Any]:
    model = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "cpu model")):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {
        "model": model or platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "machine": platform.machine(),
        "system": f"{platform.system()} {platform.release()}",
    }


def _hash_files(files: list[Path], base: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(str(f.relative_to(base)).encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


@lru_cache(maxsize=8)
def _sources_hash(root: Path, pattern: str, folder: str, exclude: frozenset[str]) -> str:
    base = root / folder
    files = [p for p in base.glob(pattern) if p.is_file() and p.name not in exclude
             and "__pycache__" not in p.parts]
    return _hash_files(files, root)


def core_version(root: Path = ROOT) -> dict[str, str]:
    """Package version plus a hash of all ``core/**/*.py`` sources."""
    return {"version": package_version(root),
            "sources_sha256": _sources_hash(root, "**/*.py", "core", frozenset())}


def tools_hash(root: Path = ROOT) -> str:
    return _sources_hash(root, "*.py", "verification", PRESENTATION_MODULES)


def scenes_hash(root: Path = ROOT) -> str:
    return _sources_hash(root, "**/*.toml", "scenes", frozenset())


def clear_caches() -> None:
    """Forget memoized source hashes (for a long-lived process whose sources change)."""
    import linecache

    _sources_hash.cache_clear()
    linecache.checkcache()


def case_source(case: Any) -> str:
    """Source text of the module that defines the case (its run function as a fallback)."""
    mod = sys.modules.get(case.module)
    for obj in (mod, case.run):
        if obj is None:
            continue
        try:
            return inspect.getsource(obj)
        except (OSError, TypeError):
            continue
    return ""


def case_inputs(case: Any, tier: str, root: Path = ROOT) -> dict[str, Any]:
    """Everything the inputs hash covers, in a JSON-able form (hashes of sources)."""
    return {
        "case_id": case.id,
        "tier": tier,
        "params": case.params_for(tier),
        "case_source_sha256": hashlib.sha256(case_source(case).encode()).hexdigest(),
        "core": core_version(root),
        "tools_sha256": tools_hash(root),
        "scenes_sha256": scenes_hash(root),
    }


def inputs_hash(case: Any, tier: str, root: Path = ROOT) -> str:
    """Stable hash of :func:`case_inputs` (the cache key); 20 hex digits."""
    blob = json.dumps(case_inputs(case, tier, root), sort_keys=True, default=repr)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def collect(tier: str, root: Path = ROOT) -> dict[str, Any]:
    """Report-level provenance (the per-case part is added by the report builder)."""
    return {
        "package": "ibm-rebound-suite",
        "version": package_version(root),
        "generated": now_iso(),
        "tier": tier,
        "git": git_info(root),
        "core_version": core_version(root),
        "tools_sha256": tools_hash(root),
        "scenes_sha256": scenes_hash(root),
        "dependencies": dependency_versions(),
        "python": {"version": platform.python_version(),
                   "implementation": platform.python_implementation(),
                   "executable": sys.executable},
        "platform": platform.platform(),
        "cpu": cpu_info(),
        "command": [Path(sys.argv[0]).name, *sys.argv[1:]],
    }
