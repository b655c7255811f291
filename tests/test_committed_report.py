"""The committed reports match the code (issue 14, item 6).

- ``reports/index.md`` and ``reports/full/index.md`` list exactly the version folders
  present (the index is what the builder would write now).
- The committed report of the package's current version (``reports/v<version>/``, quick
  tier, every registered case; ``reports/full/v<version>/`` when it exists, a subset
  allowed) has no case whose recorded inputs hash differs from the one the code gives now:
  a citable table always matches its commit. Reports of older versions are historical
  (tied to their own commit) and not checked.

The checker itself (:func:`verification.report.stale_report_problems`) is tested on reports
built from fake cases in tmp folders.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from verification import provenance as prov
from verification.case import register
from verification.report import build_report, index_text, stale_report_problems

ROOT = prov.ROOT


# ---------------------------------------------------------------------------------------
# the checker, on fake cases


def fake_small(ctx):
    ctx.metric("x", ctx.params["x"])
    ctx.check("x_small", ctx.params["x"], "<", 0.5)


@pytest.fixture
def fakes(case_registry, fake_home):
    """Two fake cases, registered for one test (said to live in the tiny project)."""
    for cid in ("fake-a", "fake-b"):
        register(cid, title=cid, reference="none: a test double",
                 params={"quick": {"x": 0.1}, "full": {"x": 0.2}})(fake_small)
    return {k: dataclasses.replace(case_registry[k], module=fake_home)
            for k in ("fake-a", "fake-b")}


def publish(cases, root, tier="quick"):
    """Build the report of ``cases`` in the project at ``root`` (its reports/ and cache/)."""
    out = build_report(tier, cases=cases, reports_dir=root / "reports", root=root,
                       cache_dir=root / "cache", progress=False, echo=None)
    return out.folder


def test_a_fresh_report_is_current(fakes, tiny_project):
    folder = publish(fakes, tiny_project)
    assert stale_report_problems(folder, "quick", fakes, tiny_project) == []


def test_changed_params_name_the_case_hashes_component_and_fix(fakes, tiny_project):
    folder = publish(fakes, tiny_project)
    old = prov.inputs_hash(fakes["fake-a"], "quick", tiny_project)
    changed = dict(fakes, **{"fake-a": dataclasses.replace(
        fakes["fake-a"], params={"quick": {"x": 0.3}, "full": {"x": 0.2}})})
    new = prov.inputs_hash(changed["fake-a"], "quick", tiny_project)
    assert stale_report_problems(folder, "quick", changed, tiny_project) == [
        f"reports/v0.1.0: case `fake-a` is stale: recorded inputs hash {old}, current {new} "
        "(changed: params (the tier's parameters)); fix: nox -s verify -- --cases fake-a"]


def test_changed_core_scenes_or_case_source_are_named(fakes, tiny_project):
    folder = publish(fakes, tiny_project)
    (tiny_project / "core" / "unused.py").write_text("NOBODY = 1\n")  # imported by no case
    assert stale_report_problems(folder, "quick", fakes, tiny_project) == []
    (tiny_project / "core" / "solver.py").write_text("ANSWER = 43\n")
    (tiny_project / "scenes" / "a.toml").write_text("[run]\n")
    problems = stale_report_problems(folder, "quick", fakes, tiny_project)
    assert [p.split("`")[1] for p in problems] == ["fake-a", "fake-b"]
    assert all("(changed: core/solver.py (edited), scenes (scenes/**/*.toml))" in p
               for p in problems)

    folder = publish(fakes, tiny_project)  # current again
    (tiny_project / "verification" / "cases" / "fake_home.py").write_text(
        "from core import solver\nfrom verification.cases import helper\n")
    (tiny_project / "verification" / "cases" / "helper.py").write_text("H = 1\n")
    problems = stale_report_problems(folder, "quick", fakes, tiny_project)
    assert all("(changed: verification/cases/fake_home.py (edited), "
               "verification/cases/helper.py (now imported))" in p for p in problems)

    folder = publish(fakes, tiny_project)  # current again
    moved = dict(fakes, **{"fake-b": dataclasses.replace(fakes["fake-b"], module="json")})
    (problem,) = stale_report_problems(folder, "quick", moved, tiny_project)
    assert problem.startswith("reports/v0.1.0: case `fake-b` is stale")
    assert ("(changed: <json> (now imported), core/__init__.py (no longer imported), "
            "core/solver.py (no longer imported), verification/__init__.py (no longer "
            "imported), verification/cases/__init__.py (no longer imported), "
            "verification/cases/fake_home.py (no longer imported), verification/cases/"
            "helper.py (no longer imported), case module (where the case is registered))"
            ) in problem


def test_inputs_recorded_in_the_older_format_are_named_once(fakes, tiny_project):
    import json

    folder = publish(fakes, tiny_project)
    prov_path = folder / "provenance.json"
    record = json.loads(prov_path.read_text())
    for case in record["cases"].values():  # what v0.3.0 recorded
        inputs = case["inputs"]
        inputs.pop("code"), inputs.pop("module"), inputs.pop("version")
        inputs.update(case_source_sha256="0" * 64, tools_sha256="0" * 64,
                      core={"version": "0.1.0", "sources_sha256": "0" * 64})
        case["inputs_hash"] = "0" * 20
    prov_path.write_text(json.dumps(record))
    results = json.loads((folder / "results.json").read_text())
    for case in results["cases"].values():
        case["inputs_hash"] = "0" * 20
    (folder / "results.json").write_text(json.dumps(results))
    problems = stale_report_problems(folder, "quick", fakes, tiny_project)
    assert len(problems) == 2 and all(
        "(changed: inputs recorded in an older format (before the keys followed the imports: "
        "case source, core sources, tools)); fix: nox -s verify -- --cases fake-" in p
        for p in problems)


def test_missing_and_unregistered_cases(fakes, tiny_project):
    folder = publish({"fake-a": fakes["fake-a"]}, tiny_project)
    # the quick report holds every registered case; a full report may hold a subset
    assert stale_report_problems(folder, "quick", fakes, tiny_project) == [
        "reports/v0.1.0: registered case `fake-b` is not in the report; "
        "fix: nox -s verify -- --cases fake-b"]
    assert stale_report_problems(folder, "quick", fakes, tiny_project, complete=False) == []
    assert stale_report_problems(folder, "quick", {}, tiny_project) == [
        "reports/v0.1.0: case `fake-a` is in the report but no longer registered; "
        "rebuild the report: nox -s verify"]
    assert stale_report_problems(tiny_project / "reports" / "v9", "quick", fakes, tiny_project) == [
        "reports/v9: no report there (no readable results.json); build it: nox -s verify"]


def test_full_tier_fix_names_the_tier(fakes, tiny_project):
    folder = publish(fakes, tiny_project, tier="full")
    (tiny_project / "core" / "solver.py").write_text("ANSWER = 43\n")
    problems = stale_report_problems(folder, "full", fakes, tiny_project, complete=False)
    assert problems and all(p.endswith(f"fix: nox -s verify -- --tier full --cases {c}")
                            for p, c in zip(problems, ["fake-a", "fake-b"], strict=True))
    assert stale_report_problems(folder, "quick", fakes, tiny_project) == [
        "reports/v0.1.0: a 'full' report where a 'quick' one belongs; rebuild it: "
        "nox -s verify"]


# ---------------------------------------------------------------------------------------
# the committed reports


@pytest.mark.parametrize("tier_dir", ["reports", "reports/full"])
def test_committed_index_lists_exactly_the_version_folders(tier_dir):
    folder = ROOT / tier_dir
    assert (folder / "index.md").read_text() == index_text(folder), (
        f"{tier_dir}/index.md does not list exactly the version folders of {tier_dir}/: "
        "the builder rewrites it with every report; commit it with the report")


def _current_reports() -> list[tuple[Path, str, bool]]:
    version = prov.package_version()
    out = [(ROOT / "reports" / f"v{version}", "quick", True)]
    full = ROOT / "reports" / "full" / f"v{version}"
    if full.is_dir():
        out.append((full, "full", False))
    return out


def test_committed_report_of_the_current_version_matches_the_code():
    from verification.case import discover

    registry = discover()
    problems = [p for folder, tier, complete in _current_reports()
                for p in stale_report_problems(folder, tier, registry, complete=complete)]
    assert not problems, ("the committed report no longer matches the code (rebuild the "
                          "cases named, from a clean checkout, and commit the report):\n"
                          + "\n".join(problems))
