"""Result integrity of the report builder (issue 14), on fake cases in tmp folders: damaged
cache entries and damaged kept cases are recomputed, never published; every case records
the commit it was computed at and the header says when they differ; the index always
follows the published folders; the diff keeps timings apart from physics; tables show
missing values as such; writers are atomic."""

from __future__ import annotations

import json
import math
import shutil
from collections import Counter
from pathlib import Path

import pytest

from verification import diff as diff_mod
from verification.case import register
from verification.diff import diff_results, to_markdown
from verification.tables import write_table

RUNS: Counter[str] = Counter()


def fake_plot(ctx):
    """A table with a missing value and a figure: the files the cache must check."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    RUNS["fake-plot"] += 1
    x = ctx.params["x"]
    ctx.table("T-PLOT-1", "fake rows", ["St", "e"], [[1.0, x], [2.0, None]])
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, x])
    ctx.figure("fake-plot", fig)
    ctx.metric("x", x)
    ctx.check("x_small", x, "<", 0.5)


def fake_plain(ctx):
    RUNS["fake-plain"] += 1
    ctx.metric("y", ctx.params["y"])
    ctx.check_true("holds", True, "a statement that holds")


@pytest.fixture
def fakes(case_registry):
    """The fake cases, registered for one test (they live in this module)."""
    RUNS.clear()
    register("fake-plot", title="Fake plot", reference="none: a test double",
             params={"quick": {"x": 0.1}, "full": {"x": 0.1}})(fake_plot)
    register("fake-plain", title="Fake plain", reference="none: a test double",
             params={"quick": {"y": 1.0}, "full": {"y": 1.0}})(fake_plain)
    return {k: case_registry[k] for k in ("fake-plot", "fake-plain")}


def damage(folder: Path) -> None:
    """Truncate the PNG and empty the CSV, as in the issue's reproduction."""
    png = folder / "figures" / "fake-plot.png"
    png.write_bytes(png.read_bytes()[:100])
    (folder / "tables" / "T-PLOT-1.csv").write_text("")


def published_files(folder: Path) -> dict[str, bytes]:
    return {rel: (folder / rel).read_bytes()
            for rel in ("figures/fake-plot.png", "tables/T-PLOT-1.csv")}


# ---------------------------------------------------------------------------------------
# 1. content hashes of cached and kept files


def test_damaged_cache_entry_is_recomputed_not_published(fakes, report_dirs, build_quietly):
    first = build_quietly(fakes, report_dirs)
    good = published_files(first.folder)
    key = first.results["cases"]["fake-plot"]["inputs_hash"]
    damage(report_dirs["cache_dir"] / key)
    said: list[str] = []
    second = build_quietly(fakes, report_dirs, echo=said.append)
    assert RUNS["fake-plot"] == 2 and RUNS["fake-plain"] == 1
    assert second.ran == ["fake-plot"] and second.cached == ["fake-plain"]
    assert ("cache entry for fake-plot is damaged (tables/T-PLOT-1.csv: hash mismatch; "
            "figures/fake-plot.png: hash mismatch): recomputing") in said
    assert published_files(second.folder) == good
    # the recomputed result repaired the cache entry
    third = build_quietly(fakes, report_dirs)
    assert sorted(third.cached) == ["fake-plain", "fake-plot"] and RUNS["fake-plot"] == 2
    meta = json.loads((report_dirs["cache_dir"] / key / "meta.json").read_text())
    assert set(meta["files"]) == {"figures/fake-plot.png", "tables/T-PLOT-1.csv",
                                  "tables/T-PLOT-1.md", "tables/T-PLOT-1.tex"}
    assert all(len(h) == 64 for h in meta["files"].values())


def test_cache_entry_with_a_missing_file_or_no_hashes_is_a_miss(fakes, report_dirs, build_quietly):
    from verification.cache import CaseCache

    first = build_quietly(fakes, report_dirs)
    key = first.results["cases"]["fake-plot"]["inputs_hash"]
    cache = CaseCache(report_dirs["cache_dir"])
    (report_dirs["cache_dir"] / key / "tables" / "T-PLOT-1.tex").unlink()
    entry, problem = cache.lookup(key)
    assert entry is None and problem == "tables/T-PLOT-1.tex: missing"
    build_quietly(fakes, report_dirs)
    assert RUNS["fake-plot"] == 2
    # an entry written before content hashes existed cannot be trusted either
    meta_path = report_dirs["cache_dir"] / key / "meta.json"
    meta = json.loads(meta_path.read_text())
    del meta["files"]
    meta_path.write_text(json.dumps(meta))
    entry, problem = cache.lookup(key)
    assert entry is None and problem == "no content hashes recorded (an older cache entry)"
    assert cache.lookup("0" * 20) == (None, None)  # a plain miss is not damage


def test_damaged_kept_case_is_taken_from_the_cache_or_recomputed(fakes, report_dirs, build_quietly):
    first = build_quietly(fakes, report_dirs)
    good = published_files(first.folder)
    damage(first.folder)  # the published report, not the cache
    said: list[str] = []
    out = build_quietly(fakes, report_dirs, ids=["fake-plain"], echo=said.append)
    assert out.kept == [] and out.cached == ["fake-plain", "fake-plot"]
    assert ("published fake-plot is damaged (tables/T-PLOT-1.csv: hash mismatch; "
            "figures/fake-plot.png: hash mismatch): taking it from the cache") in said
    assert published_files(out.folder) == good

    # damaged report and no cache: the case runs again
    damage(out.folder)
    shutil.rmtree(report_dirs["cache_dir"])
    said.clear()
    out = build_quietly(fakes, report_dirs, ids=["fake-plain"], echo=said.append)
    assert "fake-plot" in out.ran and out.results["cases"]["fake-plot"]["status"] == "ran"
    assert RUNS["fake-plot"] == 2
    assert any(s.startswith("published fake-plot is damaged") and s.endswith("recomputing")
               for s in said)
    assert published_files(out.folder) == good

    # an intact kept case is kept
    out = build_quietly(fakes, report_dirs, ids=["fake-plain"])
    assert out.kept == ["fake-plot"] and RUNS["fake-plot"] == 2


# ---------------------------------------------------------------------------------------
# 2. per-case commit


def test_each_case_records_the_commit_it_was_computed_at(fakes, report_dirs, build_quietly, git):
    root = report_dirs["root"]
    git(root, "init", "-q")
    git(root, "add", ".")
    git(root, "commit", "-qm", "one")
    first_commit = git(root, "rev-parse", "HEAD")
    first = build_quietly(fakes, report_dirs)
    for rec in first.results["cases"].values():
        assert rec["computed_commit"] == first_commit and rec["computed_dirty"] is False
    md = (first.folder / "report.md").read_text()
    assert "computed at different commits" not in md

    (root / "README.md").write_text("not an input of any case\n")
    git(root, "add", ".")
    git(root, "commit", "-qm", "two")
    second_commit = git(root, "rev-parse", "HEAD")
    out = build_quietly(fakes, report_dirs, ids=["fake-plain"], fresh=True)  # fake-plot kept
    cases = out.results["cases"]
    assert cases["fake-plain"]["computed_commit"] == second_commit
    assert cases["fake-plot"]["status"] == "kept"
    assert cases["fake-plot"]["computed_commit"] == first_commit
    prov = json.loads((out.folder / "provenance.json").read_text())
    assert prov["cases"]["fake-plot"]["computed_commit"] == first_commit
    assert prov["cases"]["fake-plot"]["inputs_hash"] == cases["fake-plot"]["inputs_hash"]
    md = (out.folder / "report.md").read_text()
    header = md[:md.index("## Summary")]
    assert f"commit `{second_commit[:10]}`" in header
    assert "**Cases computed at different commits**" in header
    assert f"- `fake-plain` → `{second_commit[:10]}`" in header
    assert f"- `fake-plot` → `{first_commit[:10]}`" in header

    # a cached case carries the commit of its computation (kept in the cache meta)
    (report_dirs["reports_dir"] / "v0.1.0").rename(report_dirs["reports_dir"] / "elsewhere")
    out = build_quietly(fakes, report_dirs)
    assert out.cached == ["fake-plain", "fake-plot"]
    assert out.results["cases"]["fake-plot"]["computed_commit"] == first_commit
    assert out.results["cases"]["fake-plain"]["computed_commit"] == second_commit


# ---------------------------------------------------------------------------------------
# 3. the index follows the published folders


def test_index_is_regenerated_even_when_the_build_fails(fakes, report_dirs, build_quietly,
                                                        monkeypatch):
    import verification.report as report_mod

    build_quietly(fakes, report_dirs, version="0.0.9")
    build_quietly(fakes, report_dirs, version="0.1.0")
    index = report_dirs["reports_dir"] / "index.md"
    index.write_text("# an index that lost v0.1.0\n")  # published, index not written

    def crash(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(report_mod, "markdown_to_html", crash)
    with pytest.raises(OSError):
        build_quietly(fakes, report_dirs, version="0.1.1")
    text = index.read_text()
    assert "| v0.1.0 |" in text and "| v0.0.9 |" in text and "v0.1.1" not in text


def test_full_tier_folder_gets_its_own_index(fakes, report_dirs, build_quietly):
    full = report_dirs["reports_dir"] / "full"
    build_quietly(fakes, {**report_dirs, "reports_dir": full}, tier="full")
    assert "| v0.1.0 |" in (full / "index.md").read_text()
    assert "| full |" in (full / "index.md").read_text()


# ---------------------------------------------------------------------------------------
# 5. timings apart from physics in the diff


def _doc(metrics, tolerances=None):
    return {"version": "0.1.0", "tier": "quick", "commit": "abc", "generated": "t",
            "cases": {"a": {"passed": True, "metrics": metrics,
                            "tolerances": tolerances or {}, "criteria": {}}}}


def test_timing_names():
    timings = ["wall_time_s_level1", "cpu_time_s_level2", "sweep_wall_time_s",
               "seed_fd_solve_ms", "time_per_step_ms", "wall_time_run_s", "cpu_time_run_s",
               "share_fd_solves", "share_ibm", "runs_cpu_sum", "runs_wall_sum", "runs_n_ran",
               "n_runs_cached", "load_average_start", "jo_best_error_per_second",
               "tgv_order_per_time_cfl", "tgv_order_per_cpu_time", "tgv_speedup_cfl_at_finest",
               "rebound_cpu_exponent_cells", "wall_dns_level1_s", "cpu_e_RB_s",
               "jo_best_wall_s_d1p5", "cost_wall_mean", "cost_wall_max"]
    physics = ["e", "t_c", "t_c_dns_fine", "rel_error_contact_time", "steps_level1",
               "onset_time_error_over_tau", "max_abs_diff_time_vs_zeta_integration",
               "added_mass_share_at_max_st", "rebound_steps_exponent_gap_cells", "runs_n",
               "dt_sensitivity", "cross_machine_rel_tolerance", "st_c_eta001", "n_stable",
               "alpha-20_wall_reached", "rho-2_C_M_wall", "dry_max_rel_error_wall_coordinates"]
    assert [n for n in timings if not diff_mod.is_timing(n)] == []
    assert [n for n in physics if diff_mod.is_timing(n)] == []


def test_diff_keeps_timings_out_of_the_moved_metrics():
    old = _doc({"e": 0.5, "wall_time_run_s": 5.09, "time_per_step_ms": 3.48, "gone_ms": 1.0})
    new = _doc({"e": 0.5, "wall_time_run_s": 5.12, "time_per_step_ms": 3.51, "cpu_new_s": 2.0})
    d = diff_results(old, new)
    assert d.metrics == [] and d.empty
    assert [(m.metric, m.old, m.new) for m in d.timings] == [
        ("wall_time_run_s", 5.09, 5.12), ("time_per_step_ms", 3.48, 3.51),
        ("cpu_new_s", None, 2.0), ("gone_ms", 1.0, None)]
    md = to_markdown(d, True)
    assert "no metric moved beyond its tolerance" in md
    head, timing_part = md.split("Timings (they measure the machine", 1)
    assert "wall_time_run_s" not in head
    assert "| `a` | `wall_time_run_s` | 5.09 | 5.12 | +0.00589 |" in timing_part

    moved = diff_results(old, _doc({**new["cases"]["a"]["metrics"], "e": 0.6}))
    assert [m.metric for m in moved.metrics] == ["e"] and len(moved.timings) == 4
    md = to_markdown(moved, True)
    assert md.index("| `a` | `e` |") < md.index("Timings (")
    # a timing the case itself declares counts as one, whatever its name
    declared = _doc({"e": 0.5, "x": 2.0})
    declared["cases"]["a"]["timings"] = ["x"]
    d = diff_results(_doc({"e": 0.5, "x": 1.0}), declared)
    assert d.metrics == [] and [m.metric for m in d.timings] == ["x"]


def test_case_declares_timings_through_the_context(tmp_path):
    from verification.case import Case, run_case

    def body(ctx):
        ctx.timing("solve_phase", 0.25)
        ctx.metric("e", 0.5)
        ctx.check("e", 0.5, ">", 0)

    case = Case("c", "t", "r", body, {"quick": {}}, __name__, timings=("declared_x",))
    rec = run_case(case, "quick", tmp_path)
    assert rec["metrics"] == {"solve_phase": 0.25, "e": 0.5}
    assert rec["timings"] == ["declared_x", "solve_phase"]


# ---------------------------------------------------------------------------------------
# 6. missing values in tables


def test_tables_show_missing_values_explicitly(tmp_path):
    import numpy as np

    write_table(tmp_path, "T-NA-1", "missing values", ["St", "e", "ok"],
                [[np.float64(1.5), None, np.bool_(True)], [2.0, math.nan, False],
                 [np.float32(3.0), np.float64("nan"), True]])
    csv_text = (tmp_path / "T-NA-1.csv").read_text()
    assert csv_text.splitlines() == ["St,e,ok", "1.5,,True", "2.0,,False", "3.0,,True"]
    md = (tmp_path / "T-NA-1.md").read_text()
    assert "| 1.5 | n/a | yes |" in md and "| 2 | n/a | no |" in md and "| 3 | n/a | yes |" in md
    assert "nan" not in md and "None" not in md
    tex = (tmp_path / "T-NA-1.tex").read_text()
    assert r"1.5 & n/a & yes \\" in tex and "nan" not in tex and "None" not in tex


# ---------------------------------------------------------------------------------------
# 7. atomic writers


def test_a_table_write_that_fails_leaves_the_previous_files(tmp_path):
    write_table(tmp_path, "T-AT-1", "first", ["a"], [[1.0]])
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    class Unprintable:
        def __str__(self):
            raise RuntimeError("cannot format")

    with pytest.raises(RuntimeError):
        write_table(tmp_path, "T-AT-1", "second", ["a"], [[Unprintable()]])
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_runner_writes_results_atomically(fakes, tmp_path, monkeypatch):
    import verification.runner as runner_mod

    monkeypatch.setattr(runner_mod, "discover", lambda: dict(fakes))
    written: list[Path] = []
    real = runner_mod.write_json

    def spy(path, obj, **kw):
        written.append(Path(path))
        return real(path, obj, **kw)

    monkeypatch.setattr(runner_mod, "write_json", spy)
    runner_mod.run_cases("quick", tmp_path / "run", ["fake-plain"])
    assert written == [tmp_path / "run" / "results.json"]
    res = json.loads((tmp_path / "run" / "results.json").read_text())
    assert res["cases"]["fake-plain"]["passed"] is True


def test_case_record_files_are_what_the_report_publishes(fakes, report_dirs, build_quietly):
    """The recorded hashes are those of the published files (what a reader checks)."""
    import hashlib

    out = build_quietly(fakes, report_dirs)
    for cid, rec in out.results["cases"].items():
        for rel, h in rec.get("files_sha256", {}).items():
            assert hashlib.sha256((out.folder / rel).read_bytes()).hexdigest() == h, (cid, rel)
    assert out.results["cases"]["fake-plot"]["files_sha256"]
