"""The conventions every verification case follows (issue 15, item 6) and the self-contained
docs they cite (item 8): one registered name, the process set-up done once by the case
runner, no citation of files that are not in the repository, and verification/CASES.md
listing every case with reference values that agree with the code."""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

from verification import case as case_mod

ROOT = Path(__file__).resolve().parents[1]
CASES_DIR = ROOT / "verification" / "cases"
CASES_MD = ROOT / "verification" / "CASES.md"


def _case_files():
    return sorted(p for p in CASES_DIR.glob("*.py") if not p.name.startswith("_"))


def test_every_case_registers_a_function_named_run():
    cases = case_mod.discover()
    names = {cid: c.run.__name__ for cid, c in cases.items()}
    assert len(names) == len(_case_files())
    assert {cid: n for cid, n in names.items() if n != "run"} == {}


@pytest.mark.parametrize("path", _case_files(), ids=lambda p: p.stem)
def test_no_case_sets_up_the_backend_or_threads_itself(path):
    """matplotlib.use and the numba thread count belong to run_case."""
    calls = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name in ("use", "numba_threads", "set_num_threads", "set_threads",
                        "threadpool_limits"):
                calls.append(f"line {node.lineno}: {ast.unparse(f)}")
    assert calls == []


def _env_case(seen, raise_=False):
    def run(ctx):
        import matplotlib
        import numba

        seen["backend"] = matplotlib.get_backend().lower()
        seen["threads"] = numba.get_num_threads()
        ctx.check_true("ran", True, "ran")
        if raise_:
            raise RuntimeError("boom")

    return case_mod.Case(id="fake-env", title="fake", reference="none: a test double",
                         run=run, params={"quick": {"numba_threads": 2}, "full": {}},
                         module=__name__)


@pytest.mark.parametrize("raise_", [False, True])
def test_run_case_sets_agg_and_the_tiers_numba_threads_then_restores(tmp_path, raise_):
    import matplotlib
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has a single thread here: nothing to tell apart")
    matplotlib.use("svg")  # whatever the process had, a case draws on Agg
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        seen: dict = {}
        rec = case_mod.run_case(_env_case(seen, raise_), "quick", tmp_path)
        assert seen == {"backend": "agg", "threads": 2}
        assert numba.get_num_threads() == 1  # restored, also after a raise
        assert rec["passed"] is (not raise_)
        thread_notes = [n for n in rec["notes"] if n.startswith("numba kernels ran on 2")]
        assert len(thread_notes) == (0 if raise_ else 1)
    finally:
        numba.set_num_threads(before)
        matplotlib.use("Agg")


def test_run_case_leaves_the_threads_alone_without_the_parameter(tmp_path):
    import numba

    seen: dict = {}
    c = _env_case(seen)
    c.params = {"quick": {}, "full": {}}
    before = numba.get_num_threads()
    rec = case_mod.run_case(c, "quick", tmp_path)
    assert seen["threads"] == before and numba.get_num_threads() == before
    assert not any(n.startswith("numba kernels") for n in rec["notes"])


def test_nothing_cites_the_plan_files_that_are_not_in_the_repository():
    out = subprocess.run(
        ["git", "grep", "-n", "-I", "-E", r"VERIFICATION\.md|DESIGN\.md", "--", "*.py",
         "*.md", ":!reports", ":!tests/test_case_conventions.py"],
        cwd=ROOT, capture_output=True, text=True)
    if out.returncode not in (0, 1):
        pytest.skip(f"git grep unavailable: {out.stderr.strip()}")
    assert out.stdout == ""


def test_cases_md_lists_every_case_and_is_linked():
    text = CASES_MD.read_text()
    rows = re.findall(r"^\| `([a-z0-9-]+)` \|", text, flags=re.M)
    assert sorted(rows) == sorted(case_mod.discover())
    for doc in ("README.md", "verification/REPORT.md"):
        assert "verification/CASES.md" in (ROOT / doc).read_text(), doc


def _half_unit(text):
    return 0.5 * 10.0 ** -len(text.split(".")[1]) if "." in text else 0.5


def test_cases_md_jeffrey_onishi_table_agrees_with_theory():
    from theory import lubrication as L

    text = CASES_MD.read_text()
    rows = re.findall(r"^\| ([0-9.]+) \| ([0-9.]+) \| ([0-9.]+) \|$", text, flags=re.M)
    assert [r[0] for r in rows] == ["1.01", "1.1", "1.5", "2", "5"]
    for d, exact, leading in rows:
        assert L.jeffrey_onishi(float(d)) == pytest.approx(float(exact),
                                                           abs=_half_unit(exact))
        assert L.leading_order_force_coefficient(float(d) - 1.0) == pytest.approx(
            float(leading), abs=_half_unit(leading))


def test_cases_md_faxen_and_gci_values_agree_with_the_code():
    from theory.drag import faxen_lambda
    from verification.convergence import gci

    text = " ".join(CASES_MD.read_text().split())
    lam = re.findall(r"`lambda\(([0-9.]+)\) = ([0-9.]+)`", text)
    assert len(lam) == 4
    for k, value in lam:
        assert faxen_lambda(float(k)) == pytest.approx(float(value), abs=_half_unit(value))
    g = gci((0.97050, 0.96854, 0.96178), r=2)
    for printed, value in (("p = 1.7862", g.p), ("extrapolated value 0.971300", g.phi_ext21),
                           ("`GCI_12 = 0.1031 %`", 100 * g.gci_fine),
                           ("`GCI_23 = 0.3562 %`", 100 * g.gci_coarse),
                           ("asymptotic ratio 1.0020", g.asymptotic_ratio)):
        assert printed in text, printed
        number = re.findall(r"[0-9]+\.[0-9]+", printed)[0]
        assert value == pytest.approx(float(number), abs=_half_unit(number)), printed
