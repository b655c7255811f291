"""The report builder, on fake cases (never the real solver cases): results.json schema, the
diff between reports, the cache, atomic publication over an interrupted run, subset merge,
the self-contained HTML, the index and the command line."""

from __future__ import annotations

import base64
import dataclasses
import json
import re
from collections import Counter
from pathlib import Path

import pytest

import verification.report as report_mod
from verification.case import register
from verification.diff import diff_results

RUNS: Counter[str] = Counter()  # how many times each fake case body ran


def fake_conv(ctx):
    """Synthetic second-order errors, a table and a figure."""
    from verification.convergence import ConvergenceTable

    RUNS["fake-conv"] += 1
    t = ConvergenceTable()
    for n in ctx.params["n"]:
        t.add_level(1.0 / n, u=ctx.params.get("c", 3.0) / n**2, n=n)
    t.to_ctx(ctx, "T-FAKE-1", "fake errors")
    ctx.metric("max_error", t.errors["u"][-1])
    p = ctx.metric("observed_order", t.fitted("u").slope)
    ctx.metric("noise", ctx.params.get("noise", 1.0))
    ctx.check("observed_order", p, ">=", 1.9)
    ctx.figure("fake-conv", t.figure(title="fake"))
    ctx.note("Synthetic data: `e = c h^2`.")


def fake_threshold(ctx):
    """Passes or fails depending on a parameter: the verdict the diff must catch."""
    RUNS["fake-threshold"] += 1
    x = ctx.metric("x", ctx.params["x"])
    ctx.check("x_small", x, "<", 0.5)
    ctx.check_true("always", True, "a statement that holds")


def fake_boom(ctx):
    RUNS["fake-boom"] += 1
    raise KeyboardInterrupt  # an interrupted run: BaseException, not a recorded failure


@pytest.fixture
def fakes(case_registry, fake_home):
    """The fake cases, registered for one test (said to live in the tiny project)."""
    RUNS.clear()
    register("fake-conv", title="Fake convergence", reference="`e = C h^2` (synthetic)",
             params={"quick": {"n": [8, 16, 32]}, "full": {"n": [8, 16, 32, 64]}},
             headline="observed_order", tolerances={"noise": {"rel": 0.5}})(fake_conv)
    register("fake-threshold", title="Fake threshold", reference="none: a test double",
             params={"quick": {"x": 0.1}, "full": {"x": 0.1}})(fake_threshold)
    return {k: dataclasses.replace(case_registry[k], module=fake_home)
            for k in ("fake-conv", "fake-threshold")}


def with_params(case, **quick):
    return dataclasses.replace(case, params={"quick": {**case.params["quick"], **quick},
                                             "full": case.params["full"]})


def temp_leftovers(reports_dir: Path) -> list[str]:
    return [p.name for p in reports_dir.iterdir() if p.name.startswith(".")]


# ---------------------------------------------------------------------------------------
# schema


def test_results_json_schema_and_layout(fakes, report_dirs, build_quietly):
    out = build_quietly(fakes, report_dirs)
    folder = report_dirs["reports_dir"] / "v0.1.0"
    assert out.folder == folder
    for name in ("report.md", "report.html", "results.json", "provenance.json"):
        assert (folder / name).is_file(), name
    res = json.loads((folder / "results.json").read_text())
    assert res["tier"] == "quick" and res["version"] == "0.1.0"
    assert set(res["cases"]) == {"fake-conv", "fake-threshold"}
    for cid, rec in res["cases"].items():
        # the case-record keys of verification/CASES.md and their types
        assert isinstance(rec["title"], str) and rec["title"]
        assert isinstance(rec["reference"], str) and rec["reference"]
        assert rec["tier"] in ("quick", "full")
        assert isinstance(rec["passed"], bool)
        assert isinstance(rec["criteria"], dict) and rec["criteria"]
        assert all(isinstance(k, str) and isinstance(v, str) for k, v in rec["criteria"].items())
        assert isinstance(rec["metrics"], dict)
        assert all(isinstance(v, int | float) and not isinstance(v, bool)
                   for v in rec["metrics"].values())
        for key in ("tables", "figures"):
            assert isinstance(rec[key], list)
            for rel in rec[key]:
                assert isinstance(rel, str) and (folder / rel).is_file(), (cid, rel)
        assert isinstance(rec["wall_time_s"], int | float) and rec["wall_time_s"] >= 0
        # optional fields added by the builder
        assert rec["status"] == "ran" and len(rec["inputs_hash"]) == 20
        assert isinstance(rec["criteria_passed"], dict)
    conv = res["cases"]["fake-conv"]
    assert conv["passed"] is True and conv["headline"] == "observed_order"
    assert conv["metrics"]["observed_order"] == pytest.approx(2.0, rel=1e-12)
    assert sorted(conv["tables"]) == [f"tables/T-FAKE-1.{e}" for e in ("csv", "md", "tex")]
    assert conv["figures"] == ["figures/fake-conv.png"]
    assert res["cases"]["fake-threshold"]["headline"] == "x"  # default: first metric

    prov = json.loads((folder / "provenance.json").read_text())
    assert prov["version"] == "0.1.0" and prov["tier"] == "quick"
    assert set(prov["git"]) >= {"commit", "dirty"}  # None here: the test root has no git
    assert res["commit"] is None and "commit unknown (no git)" in (folder / "report.md").read_text()
    assert prov["dependencies"]["numpy"] and prov["dependencies"]["python"]
    assert prov["cpu"]["cores"] >= 1 and prov["cpu"]["model"]
    assert len(prov["core_version"]["sources_sha256"]) == 64
    for cid in fakes:
        c = prov["cases"][cid]
        assert c["inputs_hash"] == res["cases"][cid]["inputs_hash"]
        assert c["inputs"]["case_id"] == cid and c["inputs"]["tier"] == "quick"
        assert c["wall_time_s"] == res["cases"][cid]["wall_time_s"]


def test_report_shows_summary_sections_and_failed_criteria(fakes, report_dirs, build_quietly):
    cases = dict(fakes, **{"fake-threshold": with_params(fakes["fake-threshold"], x=0.9)})
    out = build_quietly(cases, report_dirs)
    assert out.exit_code == 1 and not out.passed
    md = (out.folder / "report.md").read_text()
    summary = md.index("## Summary")
    assert summary < md.index("## Changes since the previous report") < md.index("## Cases")
    assert "| [`fake-conv`](#case-fake-conv) | pass | `observed_order` = 2 |" in md
    assert "| [`fake-threshold`](#case-fake-threshold) | **FAIL** | `x` = 0.9 |" in md
    # the failed criterion is shown with FAIL, the passing one with pass
    assert "| `x_small` | x_small < 0.5 (measured 0.9) | **FAIL** |" in md
    assert "| `always` | a statement that holds | pass |" in md
    assert "**T-FAKE-1**: fake errors" in md  # table inlined
    assert "![fake-conv](figures/fake-conv.png)" in md
    assert "> `e = C h^2` (synthetic)" in md and "Synthetic data: `e = c h^2`." in md
    assert "No previous report to compare with" in md


# ---------------------------------------------------------------------------------------
# diff


def _doc(cases, tier="quick"):
    return {"version": "0.1.0", "tier": tier, "commit": "abc", "generated": "t", "cases": cases}


def _rec(passed, metrics, tolerances=None, criteria=None):
    crit = criteria or {"c": passed}
    return {"passed": passed, "metrics": metrics, "tolerances": tolerances or {},
            "criteria": {k: f"{k}: {'pass' if v else 'FAIL'}" for k, v in crit.items()},
            "criteria_passed": crit}


def test_diff_reports_moved_metric_changed_verdict_added_removed():
    old = _doc({"a": _rec(True, {"m": 1.0, "same": 2.0, "tol": 1.0, "gone": 3.0}),
                "b": _rec(True, {"x": 0.1}), "old-case": _rec(True, {})})
    new = _doc({"a": _rec(True, {"m": 1.0 + 1e-3, "same": 2.0 * (1 + 1e-9), "tol": 1.05,
                                 "fresh": 1.0}, tolerances={"tol": {"rel": 0.1, "abs": 0}}),
                "b": _rec(False, {"x": 0.9}, criteria={"x_small": False}),
                "new-case": _rec(True, {})})
    d = diff_results(old, new)
    assert d.added == ["new-case"] and d.removed == ["old-case"]
    moved = {(m.case, m.metric): m for m in d.metrics}
    assert set(moved) == {("a", "m"), ("a", "fresh"), ("a", "gone"), ("b", "x")}
    assert moved[("a", "m")].rel_change == pytest.approx(1e-3)
    assert moved[("a", "fresh")].old is None and moved[("a", "gone")].new is None
    assert [(v.case, v.old, v.new) for v in d.verdicts] == [("b", True, False)]
    assert ("x_small", None, False) in d.verdicts[0].criteria
    assert diff_results(new, new).empty
    nan = float("nan")
    assert diff_results(_doc({"a": _rec(True, {"m": nan})}),
                        _doc({"a": _rec(True, {"m": nan})})).empty
    assert not diff_results(_doc({"a": _rec(True, {"m": nan})}),
                            _doc({"a": _rec(True, {"m": 1.0})})).empty


def test_diff_between_two_built_reports(fakes, report_dirs, build_quietly):
    build_quietly(fakes, report_dirs)
    cases = {"fake-conv": with_params(fakes["fake-conv"], c=4.0, noise=1.2),
             "fake-threshold": with_params(fakes["fake-threshold"], x=0.9)}
    out = build_quietly(cases, report_dirs)
    d = out.diff
    assert {(m.case, m.metric) for m in d.metrics} == {("fake-conv", "max_error"),
                                                       ("fake-threshold", "x")}
    assert [(v.case, v.old, v.new) for v in d.verdicts] == [("fake-threshold", True, False)]
    md = (out.folder / "report.md").read_text()
    section = md[md.index("## Changes since"):md.index("## Cases")]
    assert "| `fake-threshold` | pass | **FAIL** | `x_small` pass → **FAIL** |" in section
    assert "| `fake-conv` | `max_error` | 0.0029296875 | 0.00390625 | +0.333 |" in section
    assert "`noise`" not in section  # 1.0 -> 1.2 is within its declared rel 0.5
    assert "| `fake-threshold` | `x` | 0.1 | 0.9 |" in section


# ---------------------------------------------------------------------------------------
# cache


def test_cache_hit_miss_and_fresh(fakes, report_dirs, build_quietly):
    first = build_quietly(fakes, report_dirs)
    assert RUNS == {"fake-conv": 1, "fake-threshold": 1}
    assert sorted(first.ran) == ["fake-conv", "fake-threshold"] and first.cached == []
    h = first.results["cases"]["fake-conv"]["inputs_hash"]
    assert (report_dirs["cache_dir"] / h / "record.json").is_file()
    assert (report_dirs["cache_dir"] / h / "figures" / "fake-conv.png").is_file()

    second = build_quietly(fakes, report_dirs)  # nothing changed: both from the cache
    assert RUNS == {"fake-conv": 1, "fake-threshold": 1}
    assert sorted(second.cached) == ["fake-conv", "fake-threshold"]
    rec = second.results["cases"]["fake-conv"]
    assert rec["status"] == "cached"
    assert rec["computed_at"] == first.results["cases"]["fake-conv"]["computed_at"]
    assert rec["metrics"] == first.results["cases"]["fake-conv"]["metrics"]
    assert (second.folder / "figures" / "fake-conv.png").is_file()
    assert (second.folder / "tables" / "T-FAKE-1.tex").is_file()
    md = (second.folder / "report.md").read_text()
    assert f"cached (computed {rec['computed_at']})" in md

    # editing one case's inputs runs that case only
    cases = dict(fakes, **{"fake-threshold": with_params(fakes["fake-threshold"], x=0.2)})
    third = build_quietly(cases, report_dirs)
    assert RUNS == {"fake-conv": 1, "fake-threshold": 2}
    assert third.ran == ["fake-threshold"] and third.cached == ["fake-conv"]

    fresh = build_quietly(cases, report_dirs, fresh=True)
    assert RUNS == {"fake-conv": 2, "fake-threshold": 3}
    assert sorted(fresh.ran) == ["fake-conv", "fake-threshold"]

    # a change in the core they import is a change of every case's inputs
    (report_dirs["root"] / "core" / "solver.py").write_text("ANSWER = 43\n")
    again = build_quietly(cases, report_dirs)
    assert RUNS == {"fake-conv": 3, "fake-threshold": 4} and again.cached == []


def test_tier_is_part_of_the_inputs_hash(fakes, report_dirs, build_quietly):
    q = build_quietly(fakes, report_dirs)
    f = build_quietly(fakes, report_dirs, tier="full")
    assert RUNS == {"fake-conv": 2, "fake-threshold": 2}
    assert q.results["cases"]["fake-conv"]["inputs_hash"] != \
        f.results["cases"]["fake-conv"]["inputs_hash"]
    assert f.diff.tier_changed


def test_cases_that_raise_are_reported_failed_and_not_cached(fakes, report_dirs, build_quietly):
    def broken(ctx):
        RUNS["broken"] += 1
        raise RuntimeError("solver diverged")

    cases = dict(fakes, broken=dataclasses.replace(fakes["fake-threshold"], id="broken",
                                                    run=broken))
    out = build_quietly(cases, report_dirs)
    rec = out.results["cases"]["broken"]
    assert rec["passed"] is False and "solver diverged" in rec["error"]
    md = (out.folder / "report.md").read_text()
    assert "RuntimeError: solver diverged" in md and "```text" in md
    build_quietly(cases, report_dirs)
    assert RUNS["broken"] == 2 and RUNS["fake-threshold"] == 1


# ---------------------------------------------------------------------------------------
# subset merge


def test_subset_run_merges_the_other_cases(fakes, report_dirs, build_quietly):
    build_quietly(fakes, report_dirs)
    cases = dict(fakes, **{"fake-threshold": with_params(fakes["fake-threshold"], x=0.3)})
    out = build_quietly(cases, report_dirs, ids=["fake-threshold"])
    assert out.selected == ["fake-threshold"] and out.ran == ["fake-threshold"]
    assert out.kept == ["fake-conv"] and RUNS["fake-conv"] == 1
    res = out.results["cases"]
    assert set(res) == {"fake-conv", "fake-threshold"}
    assert res["fake-conv"]["status"] == "kept" and res["fake-conv"]["stale"] is False
    assert res["fake-threshold"]["status"] == "ran"
    assert (out.folder / "figures" / "fake-conv.png").is_file()  # copied from the old report
    assert (out.folder / "tables" / "T-FAKE-1.csv").is_file()
    md = (out.folder / "report.md").read_text()
    assert "kept from the previous run" in md and "ran now" in md
    with pytest.raises(ValueError, match="unknown case"):
        build_quietly(cases, report_dirs, ids=["nope"])


# ---------------------------------------------------------------------------------------
# atomic publication


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_interrupted_case_run_leaves_previous_report_intact(fakes, report_dirs, build_quietly):
    build_quietly(fakes, report_dirs)
    published = report_dirs["reports_dir"] / "v0.1.0"
    before = _snapshot(published)
    cases = dict(fakes, **{"fake-threshold": dataclasses.replace(
        with_params(fakes["fake-threshold"], x=0.4), run=fake_boom)})
    with pytest.raises(KeyboardInterrupt):
        build_quietly(cases, report_dirs)
    assert RUNS["fake-boom"] == 1
    assert _snapshot(published) == before
    assert temp_leftovers(report_dirs["reports_dir"]) == []


def test_crash_in_writer_leaves_previous_report_intact(fakes, report_dirs, build_quietly,
                                                       monkeypatch, tmp_path):
    build_quietly(fakes, report_dirs)
    published = report_dirs["reports_dir"] / "v0.1.0"
    before = _snapshot(published)

    def crash(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(report_mod, "markdown_to_html", crash)
    cases = dict(fakes, **{"fake-threshold": with_params(fakes["fake-threshold"], x=0.9)})
    with pytest.raises(OSError, match="disk full"):
        build_quietly(cases, report_dirs)
    assert _snapshot(published) == before
    assert temp_leftovers(report_dirs["reports_dir"]) == []
    # a first report that crashes publishes nothing at all
    with pytest.raises(OSError):
        build_quietly(cases, {**report_dirs, "reports_dir": tmp_path / "r2"})
    assert [p.name for p in (tmp_path / "r2").iterdir()] == []


def test_kill_between_the_two_renames_is_recovered(fakes, report_dirs, build_quietly):
    build_quietly(fakes, report_dirs)
    reports = report_dirs["reports_dir"]
    # the state a kill between "rename old away" and "rename new in" leaves behind
    dead_pid = 2**31 - 2  # above any pid_max (at most 2^22 on Linux)
    (reports / "v0.1.0").rename(reports / f".v0.1.0.old-{dead_pid}")
    (reports / f".v0.1.0.tmp-{dead_pid}").mkdir()
    before = _snapshot(reports / f".v0.1.0.old-{dead_pid}")
    out = build_quietly(fakes, report_dirs, ids=["fake-threshold"])
    assert temp_leftovers(reports) == []
    assert out.kept == ["fake-conv"]  # the restored report was merged from
    assert _snapshot(out.folder)["figures/fake-conv.png"] == before["figures/fake-conv.png"]


# ---------------------------------------------------------------------------------------
# html, index, versions, command line


def test_html_is_self_contained(fakes, report_dirs, build_quietly):
    out = build_quietly(fakes, report_dirs)
    text = (out.folder / "report.html").read_text()
    assert "<style>" in text
    assert not re.search(r"<(link|script)\b", text, re.IGNORECASE)
    assert not re.search(r'\b(src|href)\s*=\s*["\']?(https?:)?//', text, re.IGNORECASE)
    srcs = re.findall(r'<img\b[^>]*\bsrc="([^"]+)"', text)
    assert len(srcs) == 1
    for src in srcs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<table>" in text and "T-FAKE-1" in text


def test_a_rerun_reports_what_the_version_changed_and_what_the_rerun_moved(
        fakes, report_dirs, build_quietly):
    """v0.1.0 flips fake-threshold against v0.0.9; re-running v0.1.0 unchanged must still
    show that flip (against v0.0.9, first) and, after it, that the re-run moved nothing."""
    build_quietly(fakes, report_dirs, version="0.0.9")
    cases = dict(fakes, **{"fake-threshold": with_params(fakes["fake-threshold"], x=0.9)})
    build_quietly(cases, report_dirs, version="0.1.0")
    out = build_quietly(cases, report_dirs, version="0.1.0")
    assert out.diff.previous["version"] == "0.1.0" and out.diff.empty  # the re-run's own
    md = (out.folder / "report.md").read_text()
    section = md[md.index("## Changes since the previous report"):md.index("## Cases")]
    older, rerun = section.split("### Against the previous build of this version")
    assert "Compared with the report v0.0.9" in older
    assert "| `fake-threshold` | pass | **FAIL** |" in older
    assert "Compared with the report v0.1.0" in rerun
    assert "no metric moved beyond its tolerance" in rerun
    # a first build of a version has one comparison only
    first = (report_dirs["reports_dir"] / "v0.0.9" / "report.md").read_text()
    assert "### Against the previous build" not in first


def test_index_lists_versions_and_diff_uses_previous_version(fakes, report_dirs, build_quietly):
    build_quietly(fakes, report_dirs, version="0.0.9")
    cases = dict(fakes, **{"fake-threshold": with_params(fakes["fake-threshold"], x=0.9)})
    out = build_quietly(cases, report_dirs, version="0.1.0")
    assert out.diff.previous["version"] == "0.0.9"
    assert [v.case for v in out.diff.verdicts] == ["fake-threshold"]
    index = (report_dirs["reports_dir"] / "index.md").read_text()
    rows = [line for line in index.splitlines() if re.match(r"\| v\d", line)]
    assert [r.split("|")[1].strip() for r in rows] == ["v0.1.0", "v0.0.9"]
    assert "1 passed / 2 cases" in rows[0] and "2 passed / 2 cases" in rows[1]
    assert "| quick |" in rows[0] and "[html](v0.1.0/report.html)" in rows[0]


def test_command_line_report_and_run(fakes, report_dirs, monkeypatch, tmp_path, capsys):
    from verification.__main__ import main

    monkeypatch.setattr(report_mod, "discover", lambda: dict(fakes))
    args = ["report", "--reports-dir", str(report_dirs["reports_dir"]), "--cache-dir",
            str(report_dirs["cache_dir"]), "--raw-dir", str(tmp_path / "raw"), "--no-progress"]
    assert main(args) == 0
    assert "PASS  fake-conv" in capsys.readouterr().out
    assert main([*args, "--cases", "nope"]) == 2
    monkeypatch.setattr(report_mod, "discover", lambda: {
        **fakes, "fake-threshold": with_params(fakes["fake-threshold"], x=0.9)})
    assert main([*args, "--cases", "fake-threshold"]) == 1  # failed, report still written
    from verification.provenance import package_version  # the CLI uses the real one

    res = json.loads((report_dirs["reports_dir"] / f"v{package_version()}" / "results.json")
                     .read_text())
    assert res["cases"]["fake-threshold"]["passed"] is False
    assert res["cases"]["fake-conv"]["status"] == "kept"

    import verification.runner as runner_mod

    monkeypatch.setattr(runner_mod, "discover", lambda: dict(fakes))
    assert main(["run", "--out", str(tmp_path / "run"), "--cases", "fake-conv"]) == 0
    run_res = json.loads((tmp_path / "run" / "results.json").read_text())
    assert run_res["cases"]["fake-conv"]["passed"] is True


def test_provenance_of_the_real_repository():
    import tomllib

    from verification import provenance as prov

    with open(prov.ROOT / "pyproject.toml", "rb") as fh:
        assert prov.package_version() == tomllib.load(fh)["project"]["version"]
    g = prov.git_info()
    assert g["commit"] is None or re.fullmatch(r"[0-9a-f]{40}", g["commit"])
    assert g["dirty"] in (None, True, False)
    assert prov.git_info(Path("/"))["commit"] is None  # no git there: tolerated
    assert prov.cpu_info()["cores"] >= 1
    assert prov.dependency_versions()["numpy"]


def test_git_info_names_the_changed_paths_exactly(git, tmp_path):
    from verification.provenance import git_info

    git(tmp_path, "init", "-q")
    for name in ("README.md", "b.py"):
        (tmp_path / name).write_text("x\n")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-qm", "init")
    (tmp_path / "README.md").write_text("y\n")  # " M README.md": leading blank in porcelain
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "r.md").write_text("report\n")  # reports/ never makes it dirty
    info = git_info(tmp_path)
    assert info["dirty"] is True and info["changed"] == ["README.md"]
