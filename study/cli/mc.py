"""``saa mc STUDY.toml --out results.sqlite``: run a Monte Carlo study (``study.mc``; ``docs/monte-carlo.md``)."""

from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser(
        "mc", help="run a Monte Carlo study into a SQLite results file",
        description="Fly every sampled encounter for every arm of STUDY (and unequipped), on local processes "
                    "(default) or a Dask cluster (--scheduler). Results are committed one run at a time; "
                    "--resume continues an interrupted study.",
    )
    p.add_argument("study", help="study file (TOML), e.g. study/studies/example.toml")
    p.add_argument("--out", required=True, help="results file (SQLite), created if missing")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--encounters", type=int, default=None, help="fly only the first N encounters of the study")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler instead of local processes")
    p.add_argument("--resume", action="store_true", help="continue a study: skip the runs already stored")
    p.add_argument("--retry-failed", action="store_true", help="with --resume: fly the failed runs again")
    p.add_argument("--retries", type=int, default=2, help="Dask retries of a run whose worker died (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--flight", default=None, metavar="MODULE:FUNCTION",
                   help="flight function fly(record, arm, seed) -> metrics (default study.mc.flight:fly)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from study.mc.runner import DEFAULT_FLIGHT, run_study
    from study.mc.stats import format_summary, summarize
    from study.mc.store import StoreError, load_results
    from study.mc.studyfile import load_study

    if args.workers is not None and args.workers < 1:
        print("saa mc: --workers must be >= 1", file=sys.stderr)
        return 2
    if args.retry_failed and not args.resume:
        print("saa mc: --retry-failed needs --resume", file=sys.stderr)
        return 2
    try:
        study = load_study(args.study)
        result = run_study(
            study, args.out, workers=args.workers, scheduler=args.scheduler, max_encounters=args.encounters,
            resume=args.resume, retry_failed=args.retry_failed, progress=not args.no_progress,
            flight=args.flight or DEFAULT_FLIGHT, retries=args.retries,
        )
    except (ValueError, StoreError) as exc:
        print(f"saa mc: {exc}", file=sys.stderr)
        return 2
    print(f"{result.out}: {result.flown} runs flown ({result.failed} failed), {result.skipped} already stored, "
          f"{result.total} in the study, {result.elapsed_s:.1f} s")
    try:
        print(format_summary(summarize(load_results(result.out))))
    except Exception as exc:  # the summary is a courtesy; the results are stored
        print(f"(no summary: {exc})", file=sys.stderr)
    return 0
