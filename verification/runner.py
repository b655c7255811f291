"""Run registered cases of a tier and write ``results.json`` (schema: verification/CASES.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from core.atomic import write_json
from verification.case import TIERS, Case, discover, run_case


def select_cases(cases: dict[str, Case], ids: list[str] | None) -> list[Case]:
    if not ids:
        return [cases[k] for k in sorted(cases)]
    unknown = [i for i in ids if i not in cases]
    if unknown:
        raise SystemExit(
            f"unknown case id(s) {', '.join(unknown)}; registered: {', '.join(sorted(cases))}"
        )
    return [cases[i] for i in ids]


def run_cases(tier: str, out_dir: Path, ids: list[str] | None = None,
              raw_dir: Path | None = None) -> dict[str, Any]:
    if tier not in TIERS:
        raise SystemExit(f"--tier must be one of {', '.join(TIERS)}, got {tier!r}")
    cases = select_cases(discover(), ids)
    out_dir.mkdir(parents=True, exist_ok=True)
    records: dict[str, Any] = {}
    for i, case in enumerate(cases, 1):
        print(f"[{i}/{len(cases)}] {case.id} ({tier}) ...", flush=True)
        rec = run_case(case, tier, out_dir, raw_dir=raw_dir)
        verdict = "PASS" if rec["passed"] else "FAIL"
        print(f"    {verdict} in {rec['wall_time_s']:.1f} s", flush=True)
        for c in rec["criteria"].values():
            print(f"      {c}", flush=True)
        records[case.id] = rec
    results = {"tier": tier, "cases": records}
    write_json(out_dir / "results.json", results)
    return results
