"""Markdown of the report and of ``reports/index.md``.

Case texts (``reference``, notes) are Markdown written by the case authors: formulas belong
in backticks. Criteria are shown all of them, each with pass/FAIL; a failed criterion is
never omitted.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from verification.diff import ReportDiff, to_markdown


def _cell(text: Any) -> str:
    """Text safe inside a Markdown table cell."""
    return str(text).replace("|", r"\|").replace("\n", " ")


def _pf(ok: bool) -> str:
    return "pass" if ok else "**FAIL**"


def _num(x: Any) -> str:
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int | float):
        return f"{x:.6g}"
    return str(x)


def criteria_rows(rec: dict[str, Any]) -> list[tuple[str, str, bool]]:
    """(name, condition, passed) for every criterion, in the order the case checked them."""
    flags = rec.get("criteria_passed") or {}
    rows = []
    for name, text in rec.get("criteria", {}).items():
        text = str(text)
        cond, _, verdict = text.rpartition(": ")
        if not cond:
            cond, verdict = text, ""
        ok = bool(flags[name]) if name in flags else verdict.strip() == "pass"
        rows.append((name, cond, ok))
    return rows


def headline(rec: dict[str, Any]) -> str:
    name = rec.get("headline")
    if not name:
        return "—"
    if name in rec.get("metrics", {}):
        return f"`{name}` = {_num(rec['metrics'][name])}"
    return f"`{name}` not measured"


def status_text(rec: dict[str, Any]) -> str:
    s = rec.get("status")
    if s == "ran":
        return "ran now"
    if s == "cached":
        return f"cached (computed {rec.get('computed_at')})"
    if s == "kept":
        txt = f"kept from the previous run (computed {rec.get('computed_at')})"
        return txt + ", **stale: inputs changed since**" if rec.get("stale") else txt
    return str(s or "—")


def _anchor(cid: str) -> str:
    return "case-" + "".join(ch if ch.isalnum() or ch == "-" else "-" for ch in cid)


def _git_line(p: dict[str, Any]) -> str:
    g = p.get("git", {})
    if not g.get("commit"):
        return "commit unknown (no git)"
    dirty = " (**dirty**: uncommitted changes)" if g.get("dirty") else ""
    return f"commit `{g['short']}`{dirty}"


def _short(commit: str | None, dirty: bool | None) -> str:
    return f"`{(commit or 'unknown')[:10]}`" + (" (dirty)" if dirty else "")


def _commit_lines(results: dict[str, Any]) -> list[str]:
    """When a case was computed at another commit than the report was built at (cached or
    kept from an earlier build), the header lists every case with its commit."""
    built = (results.get("commit"), results.get("dirty"))
    cases = results["cases"]
    at = {cid: (r.get("computed_commit"), r.get("computed_dirty")) for cid, r in cases.items()}
    if all(c == built for c in at.values()):
        return []
    out = ["> **Cases computed at different commits** (the commit above is the one the report "
           "was built at; cite a case's table with its own commit):", ">"]
    out += [f"> - `{cid}` → {_short(*c)}" for cid, c in at.items()]
    return out + [""]


def _case_section(cid: str, rec: dict[str, Any], warnings: list[str], folder: Path,
                  tier: str) -> list[str]:
    out = [f'<a id="{_anchor(cid)}"></a>', "", f"### `{cid}`: {rec.get('title', '')}", ""]
    verdict = "pass" if rec.get("passed") else "**FAIL**"
    out += [f"Verdict: {verdict} · {status_text(rec)} · wall time "
            f"{rec.get('wall_time_s', float('nan')):.2f} s · inputs hash "
            f"`{rec.get('inputs_hash', '—')}`", ""]
    ref = str(rec.get("reference", "")).strip() or "(no reference stated)"
    out += ["**Reference.**", ""] + [f"> {line}" if line else ">" for line in ref.splitlines()]
    out.append("")
    params = rec.get("params")
    if params:
        out += [f"Parameters ({tier}): `{json.dumps(params, sort_keys=True, default=repr)}`",
                ""]
    notes = [str(n) for n in rec.get("notes", [])]
    plain = [n for n in notes if not n.startswith("Traceback")]
    if plain:
        out += ["**Notes.**", ""] + [f"- {n.strip()}" for n in plain] + [""]
    for n in notes:
        if n.startswith("Traceback"):
            out += ["```text", n.rstrip(), "```", ""]
    for w in warnings:
        out += [f"> **Warning:** {w}", ""]

    out += ["#### Criteria", "", "| criterion | condition | result |", "|---|---|---|"]
    # Conditions are generated text, not Markdown: keep a '*' in a name from emphasizing.
    out += [f"| `{_cell(n)}` | {_cell(c).replace('*', chr(92) + '*')} | {_pf(ok)} |"
            for n, c, ok in criteria_rows(rec)]
    out.append("")
    metrics = rec.get("metrics", {})
    if metrics:
        out += ["#### Metrics", "", "| metric | value |", "|---|---|"]
        out += [f"| `{_cell(k)}` | {_num(v)} |" for k, v in metrics.items()]
        out.append("")
    mds = [t for t in rec.get("tables", []) if t.endswith(".md")]
    if mds:
        out += ["#### Tables", ""]
        for t in mds:
            path = folder / t
            stem = t[: -len(".md")]
            if path.is_file():
                out += [path.read_text().rstrip(), ""]
            else:
                out += [f"*{t} not available*", ""]
            out += [f"Files: [csv]({stem}.csv) · [md]({stem}.md) · [tex]({stem}.tex)", ""]
    figs = rec.get("figures", [])
    if figs:
        out += ["#### Figures", ""]
        for f in figs:
            out += [f"![{Path(f).stem}]({f})", "", f"*{f}*", ""]
    return out


def render_report(results: dict[str, Any], provenance: dict[str, Any], diff: ReportDiff,
                  had_previous: bool, warnings: dict[str, list[str]], folder: Path,
                  older_diff: ReportDiff | None = None) -> str:
    """The report's markdown. ``diff`` is against the previous build (this version's own,
    for a re-run); ``older_diff``, given for a re-run when an older version exists, against
    that version: the section then shows it first, and the re-run's own diff after it."""
    cases = results["cases"]
    n_pass = sum(1 for r in cases.values() if r.get("passed"))
    v, tier = results["version"], results["tier"]
    out = [f"# Verification report v{v}", "",
           f"Tier **{tier}** · {_git_line(provenance)} · generated {results['generated']} · "
           f"**{n_pass} passed / {len(cases)} cases**", ""]
    out += _commit_lines(results)
    missing = provenance.get("not_in_report") or []
    if missing:
        out += ["> **Not in this report** (never run at this tier, no cached result): "
                + ", ".join(f"`{c}`" for c in missing), ""]

    out += ["## Summary", "", "| case | verdict | headline metric | wall time (s) | result |",
            "|---|---|---|---|---|"]
    for cid, r in cases.items():
        out.append(f"| [`{cid}`](#{_anchor(cid)}) | {_pf(bool(r.get('passed')))} | "
                   f"{headline(r)} | {r.get('wall_time_s', float('nan')):.2f} | "
                   f"{status_text(r)} |")
    out.append("")
    out += ["## Changes since the previous report", ""]
    if older_diff is not None:
        out += [to_markdown(older_diff, True).rstrip(), "",
                "### Against the previous build of this version", ""]
    out += [to_markdown(diff, had_previous).rstrip(), ""]
    out += ["## Cases", ""]
    for cid, r in cases.items():
        out += _case_section(cid, r, warnings.get(cid, []), folder, tier)
    out += _provenance_section(provenance, results)
    return "\n".join(out).rstrip() + "\n"


def _provenance_section(p: dict[str, Any], results: dict[str, Any]) -> list[str]:
    g, cpu, deps = p.get("git", {}), p.get("cpu", {}), p.get("dependencies", {})
    core = p.get("core_version", {})
    out = ["## Provenance", "",
           f"- package `{p.get('package')}` version **{p.get('version')}**, tier "
           f"**{p.get('tier')}**",
           f"- git: {_git_line(p)}, branch `{g.get('branch')}`, full commit `{g.get('commit')}`",
           f"- core version: {core.get('version')} + sources sha256 "
           f"`{str(core.get('sources_sha256'))[:16]}`; verification tools sha256 "
           f"`{str(p.get('tools_sha256'))[:16]}`",
           f"- Python {p.get('python', {}).get('version')} "
           f"({p.get('python', {}).get('implementation')}), {p.get('platform')}",
           "- " + ", ".join(f"{k} {v}" for k, v in deps.items() if v and k != "python"),
           f"- CPU: {cpu.get('model')}, {cpu.get('cores')} cores "
           f"({cpu.get('usable_cores')} usable)",
           f"- report built in {p.get('report_wall_time_s')} s; the full record is "
           "`provenance.json`", "",
           "| case | inputs hash | result | computed at | commit | wall time (s) |",
           "|---|---|---|---|---|---|"]
    for cid, c in p.get("cases", {}).items():
        out.append(f"| `{cid}` | `{c.get('inputs_hash')}` | {c.get('status')} | "
                   f"{c.get('computed_at')} | "
                   f"{_short(c.get('computed_commit'), c.get('computed_dirty'))} | "
                   f"{c.get('wall_time_s')} |")
    commit = (g.get("short") or "unknown")
    out += ["", "## How to cite", "",
            f"Cite a table by report version, commit and table id, e.g. \"verification "
            f"report v{results['version']}, commit {commit}, table T-…\". The CSV of each "
            "table is the data; the `.tex` file is ready for a paper."]
    if _commit_lines(results):
        out[-1] += (" A case computed at another commit (listed in the header) is cited with "
                    "its own commit.")
    return out + [""]


def render_index(entries: list[tuple[str, dict[str, Any]]]) -> str:
    out = ["# Verification reports", "",
           "Every published version of the verification report (`nox -s verify`). "
           "Cite a table as: report version, commit, table id.", "",
           "| version | date | commit | tier | summary | report |", "|---|---|---|---|---|---|"]
    for v, res in entries:
        cases = res.get("cases", {})
        n_pass = sum(1 for r in cases.values() if r.get("passed"))
        commit = (res.get("commit") or "unknown")[:10]
        if res.get("dirty"):
            commit += " (dirty)"
        out.append(f"| v{v} | {res.get('generated', '—')} | `{commit}` | {res.get('tier', '—')} "
                   f"| {n_pass} passed / {len(cases)} cases | [md](v{v}/report.md) · "
                   f"[html](v{v}/report.html) |")
    return "\n".join(out) + "\n"
