"""Command line of the verification suite.

    python -m verification run    [--tier quick|full] [--cases ID,...] [--out DIR]
    python -m verification report [--tier quick|full] [--cases ID,...] [--fresh]
                                  [--reports-dir DIR] [--cache-dir .cache/verify]

    python -m verification sweep  SPEC.toml [--scheduler tcp://host:port] [--workers N]
                                  [--out DIR] [--fresh] [--cache-dir .cache/sweeps]
                                  [--no-workers-timeout 60]

``run`` writes results.json only. ``report`` builds the versioned report (see
verification/REPORT.md). Both exit non-zero if a case they ran failed; the report is
written anyway. ``sweep`` runs a user-defined sweep (verification/SWEEPS.md) and writes
DIR/sweep.json and DIR/sweep.csv; it exits 0 when every point has a physical result or a
stated failure, 4 when some point is no physical result (incomplete, interrupted: the
summary names them; as ``python -m core run`` exits 4 for an incomplete run), 1 if a run
raised (before 4), 2 for an invalid spec, scheduler address or output/cache folder
(before any run), 3 when a dask cluster had no worker for --no-workers-timeout seconds,
130 when interrupted.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections import Counter
from pathlib import Path

from verification.runner import run_cases

# the quick tier is the committed default report; a full-tier report lives beside it
DEFAULT_REPORTS = {"quick": "reports", "full": "reports/full"}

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
    rep.add_argument("--reports-dir", default=None,
                     help="where v<version>/ goes (default: reports/ for the quick tier, "
                          "reports/full/ for the full tier, so that neither overwrites the "
                          "other)")
    rep.add_argument("--cache-dir", default=".cache/verify", help="result cache (not in git)")
    rep.add_argument("--raw-dir", default="out/raw", help="large raw outputs (not in git)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")

    sw = sub.add_parser("sweep", help="run a sweep spec (verification/SWEEPS.md) and write "
                                      "sweep.json and sweep.csv")
    sw.add_argument("spec", help="sweep spec (TOML), e.g. scenes/sweeps/e-st-quick.toml")
    sw.add_argument("--scheduler", default=None,
                    help="dask scheduler address tcp://host:port (default: local processes)")
    sw.add_argument("--workers", type=int, default=None,
                    help="local worker processes (default: os.cpu_count())")
    sw.add_argument("--out", default=None, help="output folder (default: the spec's "
                                                "[output] dir, else out/sweeps/<name>)")
    sw.add_argument("--fresh", action="store_true", help="ignore cached results: run all")
    sw.add_argument("--cache-dir", default=None,
                    help="result cache (default: .cache/sweeps in the checkout, not in git)")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.add_argument("--no-workers-timeout", type=float, default=None, metavar="SECONDS",
                    help="with --scheduler: stop (exit 3) after this long without any "
                         "worker; 0: wait forever (default: 60)")
    args = ap.parse_args(argv)

    if args.command == "run":
        res = run_cases(args.tier, Path(args.out), _ids(args.cases), raw_dir=Path("out/raw"))
        return 0 if all(c["passed"] for c in res["cases"].values()) else 1
    if args.command == "report":
        from verification.report import build_report

        try:
            out = build_report(args.tier, ids=_ids(args.cases), fresh=args.fresh,
                               reports_dir=Path(args.reports_dir or DEFAULT_REPORTS[args.tier]),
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
    if args.command == "sweep":
        return _sweep(args)
    return 2


def _folder_error(spec, args: argparse.Namespace, cache_dir: Path) -> str | None:
    """The message for an output or cache folder that cannot be written (checked before
    any run: the runs would be lost, or fail at their first cache entry)."""
    from verification import sweep

    out = (f"--out {args.out}", "give another folder with --out") if args.out else \
        (f"[output] dir {spec.out_dir} (of {spec.source})",
         "set another [output] dir or give --out DIR")
    where = [(args.out or spec.out_dir, *out)]
    cache = f"--cache-dir {args.cache_dir}" if args.cache_dir else f"the cache {cache_dir}"
    where.append((cache_dir, cache, "give another folder with --cache-dir"))
    for path, name, fix in where:
        why = sweep.unwritable_folder(path)
        if why is not None:
            return f"error: {name}: {why}; {fix} (a folder that is missing is created)"
    return None


def _sweep(args: argparse.Namespace) -> int:
    from verification import sweep

    if args.workers is not None and args.workers < 1:
        print("error: --workers must be >= 1", file=sys.stderr)
        return 2
    timeout = sweep.NO_WORKERS_TIMEOUT if args.no_workers_timeout is None \
        else args.no_workers_timeout
    if not timeout >= 0:  # NaN too
        print(f"error: --no-workers-timeout {args.no_workers_timeout:g}: expected seconds "
              ">= 0 (0: wait for workers forever)", file=sys.stderr)
        return 2
    try:
        spec = sweep.load_spec(args.spec)
    except sweep.SweepSpecError as exc:
        print(exc, file=sys.stderr)
        return 2
    from verification.cache import SWEEP_CACHE_ROOT

    cache_dir = Path(args.cache_dir) if args.cache_dir else SWEEP_CACHE_ROOT
    message = _folder_error(spec, args, cache_dir)
    if message is not None:
        print(message, file=sys.stderr)
        return 2

    def terminate(signum, frame):  # SIGTERM like Ctrl-C: the local workers are stopped too
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        res, folder = sweep.run_spec(spec, scheduler=args.scheduler, workers=args.workers,
                                     out_dir=args.out, cache_dir=cache_dir, fresh=args.fresh,
                                     progress=not args.no_progress,
                                     no_workers_timeout=timeout or None)
    except sweep.NoWorkersError as exc:
        print(f"error: {exc} (--no-workers-timeout sets how long a sweep waits for a "
              "worker; 0: forever)", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("interrupted: every finished run is cached; run the same command again to "
              "resume", file=sys.stderr)
        return 130
    except ConnectionError as exc:  # --scheduler unreachable
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"sweep {spec.name}: {len(res)} points ({res.n_ran} ran, {res.n_cached} cached, "
          f"{res.n_failed} failed{_not_results_count(res)}) in {res.wall_time_s:.1f} s -> "
          f"{folder}/sweep.json, sweep.csv")
    for j, r in enumerate(res):
        if r.get("status") in sweep.NOT_RESULTS:
            print(f"  point #{j + 1} ({sweep._point_text(spec.points[j])}) {r['status']}"
                  + (f" ({r['message']})" if r.get("message") else "")
                  + f": {r.get('e_reason') or 'no physical result'}")
    for j, (r, inf) in enumerate(zip(res, res.info, strict=True)):
        if inf["origin"] == "failed":
            print(f"  point #{j + 1} failed: {r.get('error')}", file=sys.stderr)
    if res.n_failed:
        return 1
    return 4 if any(r.get("status") in sweep.NOT_RESULTS for r in res) else 0


def _not_results_count(res) -> str:
    """``"; 2 incomplete, 1 interrupted: not physical results"`` (empty when none): such a
    point has a record, cached or not, but no number a study may use."""
    from verification import sweep

    n = Counter(r.get("status") for r in res)
    parts = [f"{n[s]} {s}" for s in sweep.NOT_RESULTS if n[s]]
    return f"; {', '.join(parts)}: not physical results" if parts else ""


if __name__ == "__main__":
    raise SystemExit(main())
