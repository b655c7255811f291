"""Cost growth: fit ``time = C * size^p`` and tabulate it.

``fit_exponent(pairs)`` is the reusable piece: give it ``(size, time)`` pairs (cell count and
time per step here; near-wall resolution and wall time per rebound for the full runs) and it
returns the least-squares exponent of ``log time`` against ``log size``, its standard error
and the pairwise (local) exponents between consecutive sizes.

``step_growth(results)`` takes the step benchmarks of a pytest-benchmark run (those whose
``extra_info`` carries a ``growth_family``), fits the exponent of the time per step against
the cell count for the total and for its elliptic and non-elliptic parts, and
``write_growth`` writes the table as markdown and csv.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core import atomic


@dataclass(frozen=True)
class PowerFit:
    """``y = prefactor * x^exponent`` fitted in log-log space."""

    exponent: float
    prefactor: float
    stderr: float  # standard error of the exponent (nan with 2 points)
    r2: float
    n: int
    x: tuple[float, ...]
    y: tuple[float, ...]
    local: tuple[float, ...] = field(default=())  # exponents between consecutive points

    def predict(self, x):
        return self.prefactor * np.asarray(x, dtype=float) ** self.exponent

    def describe(self) -> str:
        err = "" if not math.isfinite(self.stderr) else f" +- {self.stderr:.2f}"
        return f"p = {self.exponent:.2f}{err} (n = {self.n}, R^2 = {self.r2:.4f})"


def fit_exponent(pairs: Iterable[tuple[float, float]]) -> PowerFit:
    """Least-squares fit of ``log y = log C + p log x`` over ``(x, y)`` pairs.

    Needs at least two distinct positive ``x`` and positive ``y``. Pairs are sorted by
    ``x``; ``local`` holds ``log(y_{i+1}/y_i) / log(x_{i+1}/x_i)``. Repeated ``x`` (several
    runs at one resolution) are allowed and simply enter the least squares.
    """
    pts = sorted((float(a), float(b)) for a, b in pairs)
    if len(pts) < 2:
        raise ValueError(f"need at least 2 (size, time) pairs (got {len(pts)})")
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    if np.any(~np.isfinite(x)) or np.any(~np.isfinite(y)) or np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("sizes and times must be finite and > 0")
    if np.unique(x).size < 2:
        raise ValueError("need at least 2 distinct sizes")
    lx, ly = np.log(x), np.log(y)
    A = np.column_stack([np.ones_like(lx), lx])
    coef, *_ = np.linalg.lstsq(A, ly, rcond=None)
    res = ly - A @ coef
    n = x.size
    sxx = float(np.sum((lx - lx.mean()) ** 2))
    stderr = math.sqrt(float(res @ res) / (n - 2) / sxx) if n > 2 else math.nan
    sst = float(np.sum((ly - ly.mean()) ** 2))
    r2 = 1.0 - float(res @ res) / sst if sst > 0 else 1.0
    local = tuple(float(np.log(y[i + 1] / y[i]) / np.log(x[i + 1] / x[i]))
                  for i in range(n - 1) if x[i + 1] != x[i])
    return PowerFit(float(coef[1]), float(np.exp(coef[0])), stderr, r2, n,
                    tuple(x.tolist()), tuple(y.tolist()), local)


# --------------------------------------------------------------------------- step growth

COLUMNS = ("family", "benchmark", "cells_per_diameter", "nx", "ny", "n_cells",
           "step_ms", "elliptic_ms", "rest_ms", "elliptic_share", "ibm_ms", "local_exponent")


@dataclass
class GrowthTable:
    rows: list[dict]
    fits: dict[str, dict[str, PowerFit]]  # family -> {"total", "elliptic", "rest"} -> fit
    stat: str = "median"

    def markdown(self) -> str:
        out = [f"Time per step ({self.stat} over rounds) against cell count; exponent p of "
               "time ~ n_cells^p, least squares in log-log space.", ""]
        hdr = ("| family | cells/D | nx x ny | n_cells | step (ms) | elliptic (ms) | "
               "rest (ms) | elliptic share | IBM hook (ms) | local p |")
        out += [hdr, "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
        for r in self.rows:
            lp = "" if r["local_exponent"] is None else f"{r['local_exponent']:.2f}"
            out.append(f"| {r['family']} | {r['cells_per_diameter']} | {r['nx']} x {r['ny']} | "
                       f"{r['n_cells']} | {r['step_ms']:.2f} | {r['elliptic_ms']:.2f} | "
                       f"{r['rest_ms']:.2f} | {r['elliptic_share']:.1%} | {r['ibm_ms']:.2f} "
                       f"| {lp} |")
        out += ["", "| family | part | exponent p | std. error | R^2 | points |",
                "|---|---|---:|---:|---:|---:|"]
        for fam, fits in self.fits.items():
            for part, f in fits.items():
                se = "-" if not math.isfinite(f.stderr) else f"{f.stderr:.2f}"
                out.append(f"| {fam} | {part} | {f.exponent:.2f} | {se} | {f.r2:.4f} | {f.n} |")
        return "\n".join(out)


def step_growth(results: dict, stat: str = "median") -> GrowthTable:
    """Growth table from ``tracking.load_results`` output (step benchmarks only)."""
    fams: dict[str, list] = {}
    for name, r in results.items():
        fam = r.extra_info.get("growth_family")
        if fam and "n_cells" in r.extra_info:
            fams.setdefault(fam, []).append((name, r))
    rows, fits = [], {}
    for fam in sorted(fams):
        items = sorted(fams[fam], key=lambda t: t[1].extra_info["n_cells"])
        fam_rows = []
        for name, r in items:
            e = r.extra_info
            step = r.stat(stat)
            # the breakdown: shares of the mean step (wall clock, sim.fluid.timings) applied
            # to this statistic of the benchmark's own clock
            ell = e.get("elliptic_share", math.nan) * step
            ibm = e.get("ibm_share", math.nan) * step
            fam_rows.append({"family": fam, "benchmark": name,
                             "cells_per_diameter": e.get("cells_per_diameter"),
                             "nx": e.get("nx"), "ny": e.get("ny"), "n_cells": e["n_cells"],
                             "step_ms": 1e3 * step, "elliptic_ms": 1e3 * ell,
                             "rest_ms": 1e3 * (step - ell), "elliptic_share": ell / step,
                             "ibm_ms": 1e3 * ibm, "local_exponent": None})
        if len({r["n_cells"] for r in fam_rows}) >= 2:
            f = {"total": fit_exponent((r["n_cells"], r["step_ms"]) for r in fam_rows)}
            if all(r["elliptic_ms"] > 0 for r in fam_rows):
                f["elliptic"] = fit_exponent((r["n_cells"], r["elliptic_ms"]) for r in fam_rows)
            if all(r["rest_ms"] > 0 for r in fam_rows):
                f["rest"] = fit_exponent((r["n_cells"], r["rest_ms"]) for r in fam_rows)
            for r, p in zip(fam_rows[1:], f["total"].local, strict=False):
                r["local_exponent"] = p
            fits[fam] = f
        rows += fam_rows
    return GrowthTable(rows, fits, stat)


def write_growth(table: GrowthTable, out_dir: str | Path, stem: str = "growth") -> list[Path]:
    """``<out_dir>/<stem>.md`` and ``<stem>.csv`` (rows) and ``<stem>_fits.csv``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    md = atomic.write_text(out / f"{stem}.md", table.markdown() + "\n")
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=COLUMNS)
    w.writeheader()
    for r in table.rows:
        w.writerow(r)
    rows_csv = atomic.write_text(out / f"{stem}.csv", buf.getvalue())
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(["family", "part", "exponent", "stderr", "prefactor", "r2", "n"])
    for fam, fits in table.fits.items():
        for part, p in fits.items():
            w.writerow([fam, part, p.exponent, p.stderr, p.prefactor, p.r2, p.n])
    fits_csv = atomic.write_text(out / f"{stem}_fits.csv", buf.getvalue())
    return [md, rows_csv, fits_csv]
