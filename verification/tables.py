"""Citable tables: one table id, three formats (CSV for data, Markdown for the report, LaTeX
for papers). Ids are stable across report versions (e.g. ``T-TGV-1``) so that a paper can
cite "report v0.1.0, commit abc123, table T-TGV-1"."""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

_ID = re.compile(r"^T-[A-Z0-9]+(-[A-Z0-9]+)*$")


def _fmt(value: Any, float_format: str) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return float_format.format(value)
    return str(value)


def _tex_escape(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("_", r"\_"), ("%", r"\%"), ("&", r"\&"),
                 ("#", r"\#"), ("$", r"\$")):
        text = text.replace(a, b)
    return text


def write_table(
    folder: Path,
    table_id: str,
    title: str,
    columns: Sequence[str],
    rows: Sequence[Sequence[Any]],
    float_format: str = "{:.6g}",
) -> str:
    if not _ID.match(table_id):
        raise ValueError(f"table id {table_id!r} must look like 'T-ABC-1' (upper case, dashes)")
    for r in rows:
        if len(r) != len(columns):
            raise ValueError(f"table {table_id}: row {r!r} has {len(r)} cells, expected "
                             f"{len(columns)}")
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f"{table_id}.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([repr(c) if isinstance(c, float) else c for c in r])
    cells = [[_fmt(c, float_format) for c in r] for r in rows]
    md = [f"**{table_id}**: {title}", "", "| " + " | ".join(columns) + " |",
          "|" + "|".join("---" for _ in columns) + "|"]
    md += ["| " + " | ".join(r) + " |" for r in cells]
    (folder / f"{table_id}.md").write_text("\n".join(md) + "\n")
    tex = [r"\begin{table}[htb]", r"\centering",
           rf"\caption{{{_tex_escape(title)} ({table_id})}}", rf"\label{{tab:{table_id}}}",
           r"\begin{tabular}{" + "l" * len(columns) + "}", r"\hline",
           " & ".join(_tex_escape(c) for c in columns) + r" \\", r"\hline"]
    tex += [" & ".join(_tex_escape(c) for c in r) + r" \\" for r in cells]
    tex += [r"\hline", r"\end{tabular}", r"\end{table}"]
    (folder / f"{table_id}.tex").write_text("\n".join(tex) + "\n")
    return f"tables/{table_id}.md"


def read_table_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]
