"""``saa mc STUDY.toml --out results.sqlite``: run a Monte Carlo study (``study.mc``; ``docs/monte-carlo.md``)."""

from __future__ import annotations

import os
import sys

from study.mc.store import StoreError, failed_runs, load_results
from study.outputs import plan_outputs


def register(sub) -> None:
    p = sub.add_parser(
        "mc",
        help="run a Monte Carlo study into a SQLite results file",
        description="Fly every sampled encounter for every arm of STUDY (and unequipped), on local processes "
        "(default) or a Dask cluster (--scheduler). Results are committed one run at a time; "
        "--resume continues an interrupted study.",
    )
    p.add_argument("study", help="study file (TOML), e.g. study/studies/example.toml")
    p.add_argument("--out", required=True, help="results file (SQLite), created if missing")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default and at most: the cores)")
    p.add_argument("--encounters", type=int, default=None, help="fly only the first N encounters of the study")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on this Dask distributed scheduler instead of local processes",
    )
    p.add_argument("--resume", action="store_true", help="continue a study: skip the runs already stored")
    p.add_argument("--retry-failed", action="store_true", help="with --resume: fly the failed runs again")
    p.add_argument("--retries", type=int, default=2, help="Dask retries of a run whose worker died (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--allow-other-code",
        "--allow-changed-inputs",
        dest="allow_other_code",
        action="store_true",
        help="with --resume: continue a store whose runs came from other code, or whose inputs (base scenario, "
        "encounter table, model file, sensor profiles) have changed since (mixes their results)",
    )
    p.add_argument(
        "--flight",
        default=None,
        metavar="MODULE:FUNCTION",
        help="flight function fly(record, arm, seed) -> metrics (default study.mc.flight:fly)",
    )
    p.add_argument(
        "--until-halfwidth",
        type=float,
        default=None,
        metavar="H",
        help="fly encounters in batches until every named arm's NMAC risk ratio has a 95 %% interval of relative "
        "half-width <= H (e.g. 0.1), or up to the study's encounter count (--encounters); docs/monte-carlo.md",
    )
    p.add_argument(
        "--halfwidth-arms",
        nargs="+",
        default=None,
        metavar="NAME",
        help="with --until-halfwidth: the arms whose intervals must be narrow (default: every equipped arm)",
    )
    p.add_argument(
        "--batch",
        type=int,
        default=None,
        metavar="N",
        help="with --until-halfwidth: encounters per batch (default 100)",
    )
    p.set_defaults(func=_run)


def cores() -> int:
    """The cores this process may run on: the cap of local workers (``--workers``) without ``--scheduler``."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _check_numbers(args) -> str | None:
    """The first refused number of the command line, as its one-line message (None: all fine)."""
    limit = None if args.scheduler else cores()
    if args.workers is not None and not (1 <= args.workers <= (limit or args.workers)):
        more = f"..{limit} (the cores of this machine; a cluster: --scheduler)" if limit else " or more"
        return f"--workers = {args.workers}: allowed 1{more}"
    if args.encounters is not None and args.encounters < 1:
        return f"--encounters = {args.encounters}: allowed 1 or more"
    if args.retries < 0:
        return f"--retries = {args.retries}: allowed 0 or more"
    if args.retry_failed and not args.resume:
        return "--retry-failed needs --resume"
    return _check_until(args)


def _check_until(args) -> str | None:
    """The refused ``--until-halfwidth`` numbers (the arm names are checked once the study is read)."""
    if args.until_halfwidth is None:
        given = [f for f, v in (("--halfwidth-arms", args.halfwidth_arms), ("--batch", args.batch)) if v is not None]
        return f"{given[0]} needs --until-halfwidth" if given else None
    from study.mc.until import DEFAULT_BATCH, check_numbers

    return check_numbers(args.until_halfwidth, DEFAULT_BATCH if args.batch is None else args.batch)


def _check_flight(spec: str | None, default: str, resolve) -> str | None:
    """The flight function resolved here, not as a failed run on every worker."""
    try:
        resolve(spec or default)
    except (ImportError, AttributeError, ValueError) as exc:
        return f"--flight {spec!r}: {exc}; allowed: package.module:function, e.g. {default}"
    return None


def _run(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: distributed ~0.9 s; scipy.stats ~1.5 s; studyfile ~0.2 s)
    from study.mc.runner import DEFAULT_FLIGHT, resolve_flight
    from study.mc.stats import format_summary, summarize
    from study.mc.studyfile import load_study

    problem = _check_numbers(args) or _check_flight(args.flight, DEFAULT_FLIGHT, resolve_flight)
    if problem:
        print(f"saa mc: {problem}", file=sys.stderr)
        return 2
    resume_cmd = f"saa mc {args.study} --out {args.out} --resume"
    try:
        study = _load(args.study, load_study)
        plan_outputs([args.study, *study.inputs().values()], {"--out results file": args.out})
        result = _fly(args, study)
    except (ValueError, StoreError) as exc:
        print(f"saa mc: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"saa mc: interrupted; the finished runs are stored in {args.out}; continue with: {resume_cmd}",
            file=sys.stderr,
        )
        return 130
    print(
        f"{result.out}: {result.flown} runs flown ({result.failed} failed), {result.skipped} already stored, "
        f"{result.total} in the study, {result.elapsed_s:.1f} s"
    )
    try:
        print(format_summary(summarize(load_results(result.out))))
    except Exception as exc:  # the summary is a courtesy; the results are stored
        print(f"(no summary: {exc})", file=sys.stderr)
    failed = failed_runs(result.out)
    if failed:
        print(
            f"saa mc: {failed} stored runs failed (their reason is in the error column: saa export {args.out} "
            f"--csv runs.csv); fly them again with: {resume_cmd} --retry-failed",
            file=sys.stderr,
        )
        return 1
    return 0


def _fly(args, study):
    """Fly the study (all of it, or in batches until its intervals are narrow); the ``StudyRun``."""
    from study.mc.runner import DEFAULT_FLIGHT, run_study

    common = dict(
        workers=args.workers,
        scheduler=args.scheduler,
        max_encounters=args.encounters,
        resume=args.resume,
        progress=not args.no_progress,
        flight=args.flight or DEFAULT_FLIGHT,
        retries=args.retries,
        allow_other_code=args.allow_other_code,
    )
    if args.until_halfwidth is None:
        return run_study(study, args.out, retry_failed=args.retry_failed, **common)
    from study.mc.until import DEFAULT_BATCH, check_arms, format_batch, run_until

    h = args.until_halfwidth
    problem = check_arms(study, args.halfwidth_arms)
    if problem:
        raise ValueError(problem)
    until = run_until(
        study,
        args.out,
        halfwidth=h,
        arms=args.halfwidth_arms,
        batch=args.batch or DEFAULT_BATCH,
        retry_failed=args.retry_failed,
        on_batch=lambda b: print(format_batch(b, h), flush=True),
        **common,
    )
    print(f"stopped: {until.reason}")
    return until.run


def _load(path: str, load_study):
    """The parsed study; a variant-evaluation study (arms with ``options``) gets the command that flies it."""
    from study.mc.studyfile import StudyError

    try:
        return load_study(path)
    except StudyError as exc:
        if "'options'" in str(exc) and "[arm]" in str(exc):
            raise StudyError(
                f"{exc}; arm options belong to a variant evaluation: fly it with saa variant-eval {path} "
                "--out RESULTS.csv"
            ) from None
        raise
