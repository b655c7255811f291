"""Citable tables: one table id, three formats (CSV for data, Markdown for the report, LaTeX
for papers). Ids are stable across report versions (e.g. ``T-TGV-1``) so that a paper can
cite "report v0.1.0, commit abc123, table T-TGV-1".

A missing value (``None``, or NaN: e.g. ``e = null`` for a run that never reached contact)
is an empty CSV cell and an explicit "n/a" in Markdown and LaTeX, never "None" or "nan".
numpy scalars are written as the Python numbers they hold. The three files are formatted
in memory first and each written atomically, so a failure leaves the previous ones.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from core.atomic import write_text

_ID = re.compile(r"^T-[A-Z0-9]+(-[A-Z0-9]+)*$")
MISSING = "n/a"


def _plain(value: Any) -> Any:
    """numpy scalars as Python values (``np.float64(1.5)`` -> ``1.5``)."""
    return value.item() if isinstance(value, np.generic) else value


def _is_missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _fmt(value: Any, float_format: str) -> str:
    value = _plain(value)
    if _is_missing(value):
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return float_format.format(value)
    return str(value)


def _csv_cell(value: Any) -> Any:
    value = _plain(value)
    if _is_missing(value):
        return ""
    return repr(value) if isinstance(value, float) else value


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
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(columns)
    for r in rows:
        w.writerow([_csv_cell(c) for c in r])
    cells = [[_fmt(c, float_format) for c in r] for r in rows]
    md = [f"**{table_id}**: {title}", "", "| " + " | ".join(columns) + " |",
          "|" + "|".join("---" for _ in columns) + "|"]
    md += ["| " + " | ".join(r) + " |" for r in cells]
    tex = [r"\begin{table}[htb]", r"\centering",
           rf"\caption{{{_tex_escape(title)} ({table_id})}}", rf"\label{{tab:{table_id}}}",
           r"\begin{tabular}{" + "l" * len(columns) + "}", r"\hline",
           " & ".join(_tex_escape(c) for c in columns) + r" \\", r"\hline"]
    tex += [" & ".join(_tex_escape(c) for c in r) + r" \\" for r in cells]
    tex += [r"\hline", r"\end{tabular}", r"\end{table}"]
    write_text(folder / f"{table_id}.csv", buf.getvalue())
    write_text(folder / f"{table_id}.md", "\n".join(md) + "\n")
    write_text(folder / f"{table_id}.tex", "\n".join(tex) + "\n")
    return f"tables/{table_id}.md"


def read_table_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]
