"""``python -m verification run [--tier quick|full] [--cases ID,...] [--out DIR]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from verification.runner import run_cases


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verification")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run cases and write results.json")
    r.add_argument("--tier", default="quick", choices=["quick", "full"])
    r.add_argument("--cases", default="", help="comma-separated case ids (default: all)")
    r.add_argument("--out", default="out/verify", help="output folder")
    args = ap.parse_args(argv)
    if args.command == "run":
        ids = [c for c in args.cases.split(",") if c]
        res = run_cases(args.tier, Path(args.out), ids or None, raw_dir=Path("out/raw"))
        return 0 if all(c["passed"] for c in res["cases"].values()) else 1
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
