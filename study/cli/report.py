"""``saa report results.sqlite -o study.pdf``: the Monte Carlo study report, with the worst runs re-flown."""

from __future__ import annotations

import sys
from pathlib import Path

from study.mc.store import StoreError, require_runs, stored_arms, stored_identities
from study.outputs import OutputError, plan_outputs, write_report


def register(sub) -> None:
    p = sub.add_parser(
        "report",
        help="write the PDF report of a Monte Carlo results file",
        description="Summary, separation CDF, rates per arm, sensitivity to swept parameters and outcome maps from "
        "a results file written by saa mc; the worst N equipped runs (smallest minimum separation) are "
        "re-flown from their stored seeds, with the unequipped run of the same encounter, and drawn "
        "one page each. A re-flown run whose metrics differ from the stored ones is named in a warning.",
    )
    p.add_argument("results", help="results file (SQLite) written by saa mc")
    p.add_argument("-o", "--out", required=True, type=Path, help="PDF file to write")
    p.add_argument("--worst", type=int, default=3, metavar="N", help="re-fly and draw the N worst runs (default 3)")
    p.add_argument("--arm", default=None, help="take the worst runs of this arm only (default: any equipped arm)")
    p.add_argument("--png-dir", type=Path, default=None, help="also write one PNG per page here")
    p.add_argument(
        "--stress",
        action="store_true",
        help="a stress study (study/studies/stress.toml): write the stress report instead, with the "
        "holds/degrades/breaks table and the worst encounter of every arm (--worst is per arm)",
    )
    p.set_defaults(func=_run)


def _run(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: matplotlib ~1-3 s; engine ~1.7 s)
    from reports.study_report import write_study_report
    from study.mc.refly import mismatch_warning, refly_worst

    if args.worst < 0:
        print("saa report: --worst must be >= 0", file=sys.stderr)
        return 2

    try:
        require_runs(args.results)
        plan_outputs([args.results], {"-o PDF": args.out, "--png-dir": args.png_dir}, folders=["--png-dir"])
        if args.stress:
            _check_stress(args.results)
    except (FileNotFoundError, StoreError, OutputError) as exc:
        print(f"saa report: {exc}", file=sys.stderr)
        return 2
    if args.arm is not None:
        equipped = [a["name"] for a in stored_arms(args.results) if a["saa_enabled"]]
        if args.arm not in equipped:
            print(
                f"saa report: --arm {args.arm!r} is not an equipped arm of {args.results}; choose one of "
                f"{', '.join(equipped)}",
                file=sys.stderr,
            )
            return 2
    identities = stored_identities(args.results)
    if len(identities) > 1:
        print(f"{args.results} holds runs of {len(identities)} codes: " + "; ".join(identities))
    if args.stress:
        return _stress(args)
    pairs = refly_worst(args.results, args.worst, arm=args.arm, progress=_progress("re-flying")) if args.worst else []
    for on, off in pairs:
        for result in (on, off):
            warning = mismatch_warning(result) if result is not None else None
            if warning:
                print(warning, file=sys.stderr)
    paths = write_report(
        lambda pdf, png: write_study_report(args.results, pdf, reflown=pairs, png_dir=png), args.out, args.png_dir
    )
    pngs = f", {len(paths) - 1} PNGs in {args.png_dir}" if args.png_dir else ""
    print(f"{args.out}: study report, {len(pairs)} worst runs re-flown{pngs}")
    return 0


def _stress(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: matplotlib ~1-3 s; engine ~1.7 s)
    from reports.stress_report import write_stress_report
    from study.mc.refly import mismatch_warning, refly_worst

    arms = [a["name"] for a in stored_arms(args.results) if a["saa_enabled"]]
    pairs = []
    for name in _progress("re-flying the worst run of each arm")(arms) if args.worst else arms:
        for on, off in refly_worst(args.results, min(args.worst, 1), arm=name) if args.worst else []:
            warning = mismatch_warning(on)
            if warning:
                print(warning, file=sys.stderr)
            pairs.append((on, off))
    paths = write_report(
        lambda pdf, png: write_stress_report(args.results, pdf, reflown=pairs, png_dir=png), args.out, args.png_dir
    )
    print(f"{args.out}: stress report ({len(paths) - 1} PNGs), worst encounter of {len(pairs)} arms re-flown")
    return 0


def _progress(what: str):
    """A progress bar on stderr for the re-flights (a worst run takes seconds, with its unequipped twin)."""
    from tqdm import tqdm

    return lambda items: tqdm(items, desc=what, unit="run", file=sys.stderr, leave=False)


def _check_stress(results) -> None:
    """Before any re-flight: the store holds a stress study (its verdicts can be computed), else one line."""
    from study.mc.store import StoreError, load_results, read_study
    from study.mc.stress import axes_of, verdicts
    from study.mc.studyfile import parse_study

    stored = read_study(results)
    try:
        arms = parse_study(stored["source_path"], stored["study_toml"]).arms if stored else []
        verdicts(load_results(results), axes_of(arms))
    except (ValueError, KeyError) as exc:
        raise StoreError(
            f"{results}: not the results of a stress study ({str(exc).strip()}); --stress needs a store of "
            "study/studies/stress.toml, or drop --stress for the study report"
        ) from None
