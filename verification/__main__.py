"""Command line of the verification suite.

    python -m verification run    [--tier quick|full] [--cases ID,...] [--out DIR]
    python -m verification report [--tier quick|full] [--cases ID,...] [--fresh]
                                  [--reports-dir reports] [--cache-dir .cache/verify]

``run`` writes results.json only. ``report`` builds the versioned report (see
verification/REPORT.md). Both exit non-zero if a case they ran failed; the report is
written anyway.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from verification.runner import run_cases


def _ids(text: str) -> list[str] | None:
    ids = [c.strip() for c in text.split(",") if c.strip()]
    return ids or None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verification")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run cases and write results.json")
    r.add_argument("--tier", default="quick", choices=["quick", "full"])
    r.add_argument("--cases", default="", help="comma-separated case ids (default: all)")
    r.add_argument("--out", default="out/verify", help="output folder")

    rep = sub.add_parser("report", help="run cases (or reuse cached results) and build "
                                        "reports/v<version>/")
    rep.add_argument("--tier", default="quick", choices=["quick", "full"])
    rep.add_argument("--cases", default="",
                     help="comma-separated case ids (default: all); the others are kept "
                          "from the existing report of this version")
    rep.add_argument("--fresh", action="store_true", help="ignore the cache: run every case")
    rep.add_argument("--reports-dir", default="reports", help="where v<version>/ goes")
    rep.add_argument("--cache-dir", default=".cache/verify", help="result cache (not in git)")
    rep.add_argument("--raw-dir", default="out/raw", help="large raw outputs (not in git)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)

    if args.command == "run":
        res = run_cases(args.tier, Path(args.out), _ids(args.cases), raw_dir=Path("out/raw"))
        return 0 if all(c["passed"] for c in res["cases"].values()) else 1
    if args.command == "report":
        from verification.report import build_report

        try:
            out = build_report(args.tier, ids=_ids(args.cases), fresh=args.fresh,
                               reports_dir=Path(args.reports_dir),
                               cache_dir=Path(args.cache_dir), raw_dir=Path(args.raw_dir),
                               progress=not args.no_progress)
        except ValueError as exc:  # unknown case id, bad tier: a usage error
            print(f"error: {exc}", file=sys.stderr)
            return 2
        cases = out.results["cases"]
        n_pass = sum(1 for c in out.selected if cases[c]["passed"])
        print(f"report: {out.folder / 'report.md'} (and report.html); "
              f"{n_pass} passed / {len(out.selected)} cases this run "
              f"({len(out.ran)} ran, {len(out.cached)} cached, {len(out.kept)} kept)")
        if out.diff.metrics or out.diff.verdicts:
            print(f"changes since the previous report: {len(out.diff.metrics)} metric(s) "
                  f"moved, {len(out.diff.verdicts)} verdict(s) changed")
        if out.missing:
            print("not in this report (not run at this tier): " + ", ".join(out.missing))
        return out.exit_code
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
