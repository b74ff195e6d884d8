"""``saa export results.sqlite --csv out.csv --parquet out.parquet``: one row per flown encounter and arm.

With ``--timeseries RUN_ID ...`` or ``--timeseries-worst N`` the chosen runs are re-flown from their stored seeds
and the files hold their time series instead: one row per logged frame (``study.mc.refly.timeseries``).

With ``--run RUN_ID`` and ``--acmi`` / ``--kml`` / ``--daa`` / ``--daa-equipped`` the run is re-flown (with the
unequipped run of its encounter) and written for Tacview, Google Earth and DAIDALUS (``study.encounter.exports``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from study.mc.store import StoreError, export, load_results, require_runs, stored_identities, write_frame
from study.outputs import check_output, plan_outputs, write_output


def register(sub) -> None:
    p = sub.add_parser(
        "export",
        help="export a Monte Carlo results file (or re-flown time series) to CSV / Parquet",
        description="Write one row per flown (encounter, arm) of a results file written by saa mc; "
        "or, with --timeseries / --timeseries-worst, re-fly the chosen runs from their "
        "seeds and write one row per frame of each.",
    )
    p.add_argument("results", help="results file (SQLite) written by saa mc")
    p.add_argument("--csv", default=None, help="write a CSV file")
    p.add_argument("--parquet", default=None, help="write a Parquet file")
    p.add_argument("--summary", action="store_true", help="print the per-arm rates with confidence intervals")
    p.add_argument(
        "--encounters",
        default=None,
        metavar="SET.parquet",
        help="an encounter-set study: write the flown encounters (track-file format, .csv or .parquet; "
        'docs/encounter-model.md), which a study with source = "table" flies again',
    )
    p.add_argument(
        "--timeseries",
        type=int,
        nargs="+",
        default=None,
        metavar="RUN_ID",
        help="re-fly these runs (run_id column of the export) and write their time series",
    )
    p.add_argument(
        "--timeseries-worst",
        type=int,
        default=None,
        metavar="N",
        help="re-fly the N equipped runs with the smallest minimum separation and write their time series",
    )
    p.add_argument("--run", type=int, default=None, metavar="RUN_ID", help="re-fly this run for the files below")
    p.add_argument("--acmi", default=None, help="with --run: a Tacview ACMI file (the unequipped host beside it)")
    p.add_argument("--kml", default=None, help="with --run: a KML file for Google Earth (tracks, closest approach)")
    p.add_argument("--daa", default=None, help="with --run: the encounter's unequipped flight as a DAIDALUS .daa")
    p.add_argument("--daa-equipped", default=None, help="with --run: the run's equipped flight as a DAIDALUS .daa")
    p.set_defaults(func=_run)


VIEWER_FLAGS = ("acmi", "kml", "daa", "daa_equipped")


def _run(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: scipy.stats ~1.5 s)
    from study.mc.stats import format_summary, summarize

    viewers = [f for f in VIEWER_FLAGS if getattr(args, f)]
    if viewers or args.run is not None:
        return _viewer_files(args, viewers)
    if not (args.csv or args.parquet or args.summary or args.encounters):
        print("saa export: give --csv, --parquet, --encounters and/or --summary", file=sys.stderr)
        return 2
    series = args.timeseries is not None or args.timeseries_worst is not None
    if series and not (args.csv or args.parquet):
        print("saa export: --timeseries / --timeseries-worst need --csv and/or --parquet", file=sys.stderr)
        return 2
    if args.timeseries_worst is not None and args.timeseries_worst < 1:
        print(
            f"saa export: --timeseries-worst = {args.timeseries_worst}: allowed 1 or more (the N equipped runs "
            "with the smallest minimum separation)",
            file=sys.stderr,
        )
        return 2

    try:
        require_runs(args.results)
        plan_outputs([args.results], {"--csv": args.csv, "--parquet": args.parquet, "--encounters": args.encounters})
        if args.encounters:
            n = _encounters(args.results, args.encounters)
            print(f"{args.encounters}: {n} encounters")
            if not (args.csv or args.parquet or args.summary):
                return 0
        if series:
            df = _timeseries(args)
            write_frame(df, args.csv, args.parquet, inputs=[args.results])
            what = "frames"
        else:
            df = export(args.results, csv=args.csv, parquet=args.parquet)
            what = "runs"
    except (FileNotFoundError, KeyError, StoreError, ValueError) as exc:
        print(f"saa export: {str(exc).strip(chr(34) + chr(39))}", file=sys.stderr)
        return 2
    identities = stored_identities(args.results)
    if len(identities) > 1:
        print(f"{args.results} holds runs of {len(identities)} codes: " + "; ".join(identities), file=sys.stderr)
    for target in (args.csv, args.parquet):
        if target:
            print(f"{target}: {len(df)} {what}")
    if args.summary:
        print(format_summary(summarize(df if not series else load_results(args.results))))
    return 0


def _encounters(results: str, target: str) -> int:
    """Write the flown encounter set of an encounter-set store (ids = encounter indices), whole or not at all."""
    # lazy, off `saa --help` (import cost, -X importtime: track file ~30 ms; encounter model ~0.2 s)
    from study.encounter.track_file import write_encounters
    from study.mc.encounter_study import stored_encounters

    if Path(target).suffix.lower() not in (".csv", ".parquet"):
        raise StoreError(f"{target}: --encounters must end in .csv or .parquet")
    pairs = stored_encounters(results)
    if not pairs:
        raise StoreError(
            f"{results}: not an encounter-set store (no stored tracks); --encounters needs a study "
            "with [encounters], e.g. study/studies/uncor.toml"
        )
    write_output(target, lambda tmp: write_encounters([e for _, e in pairs], tmp, ids=[i for i, _ in pairs]), "set")
    return len(pairs)


def _timeseries(args):
    # lazy, off `saa --help` (import cost, -X importtime: engine ~1.7 s)
    from study.mc.refly import mismatch_warning, refly, refly_worst, timeseries

    results = []
    if args.timeseries_worst is not None:
        results += [on for on, _off in refly_worst(args.results, args.timeseries_worst, baseline=False)]
    for run_id in args.timeseries or ():
        results.append(refly(args.results, run_id))
    for result in results:
        warning = mismatch_warning(result)
        if warning:
            print(warning, file=sys.stderr)
    return pd.concat([timeseries(r) for r in results], ignore_index=True) if results else pd.DataFrame()


def _viewer_files(args, viewers: list[str]) -> int:
    """``--run ID`` with ``--acmi`` / ``--kml`` / ``--daa`` / ``--daa-equipped``: the run re-flown from its seed,
    with the unequipped run of the same encounter when stored, written for the field's viewers."""
    from study.encounter.exports import write_exports
    from study.mc import store
    from study.mc.refly import mismatch_warning, refly

    if args.run is None or not viewers or args.csv or args.parquet or args.timeseries or args.timeseries_worst:
        print("saa export: --acmi / --kml / --daa / --daa-equipped go with --run RUN_ID (and alone)", file=sys.stderr)
        return 2
    try:
        store.require_runs(args.results)
        for flag in viewers:
            check_output(getattr(args, flag), [args.results], f"--{flag.replace('_', '-')}")
        result = refly(args.results, args.run)
        twin = None
        if result.saa_enabled:
            twin_id = store.run_id_of(args.results, result.extra["encounter_index"], 0)
            twin = refly(args.results, twin_id) if twin_id is not None else None
        on, off = (result, twin) if result.saa_enabled else (None, result)
        for r in (on, off):
            warning = mismatch_warning(r) if r is not None else None
            if warning:
                print(warning, file=sys.stderr)
        written = write_exports(on, off, **{f: getattr(args, f) for f in VIEWER_FLAGS})
    except (FileNotFoundError, KeyError, store.StoreError, ValueError) as exc:
        print(f"saa export: {str(exc).strip(chr(34) + chr(39))}", file=sys.stderr)
        return 2
    for path in written:
        print(f"{path}: run {args.run} (encounter {result.extra['encounter_index']}, arm {result.extra['arm']!r})")
    return 0
