"""``saa export results.sqlite --csv out.csv --parquet out.parquet``: one row per flown encounter and arm.

With ``--timeseries RUN_ID ...`` or ``--timeseries-worst N`` the chosen runs are re-flown from their stored seeds
and the files hold their time series instead: one row per logged frame (``study.mc.refly.timeseries``).
"""

from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser("export", help="export a Monte Carlo results file (or re-flown time series) to CSV / Parquet",
                       description="Write one row per flown (encounter, arm) of a results file written by saa mc; "
                                   "or, with --timeseries / --timeseries-worst, re-fly the chosen runs from their "
                                   "seeds and write one row per frame of each.")
    p.add_argument("results", help="results file (SQLite) written by saa mc")
    p.add_argument("--csv", default=None, help="write a CSV file")
    p.add_argument("--parquet", default=None, help="write a Parquet file")
    p.add_argument("--summary", action="store_true", help="print the per-arm rates with confidence intervals")
    p.add_argument("--timeseries", type=int, nargs="+", default=None, metavar="RUN_ID",
                   help="re-fly these runs (run_id column of the export) and write their time series")
    p.add_argument("--timeseries-worst", type=int, default=None, metavar="N",
                   help="re-fly the N equipped runs with the smallest minimum separation and write their time series")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from study.mc.stats import format_summary, summarize
    from study.mc.store import export, load_results

    if not (args.csv or args.parquet or args.summary):
        print("saa export: give --csv, --parquet and/or --summary", file=sys.stderr)
        return 2
    series = args.timeseries is not None or args.timeseries_worst is not None
    if series and not (args.csv or args.parquet):
        print("saa export: --timeseries / --timeseries-worst need --csv and/or --parquet", file=sys.stderr)
        return 2
    if args.timeseries_worst is not None and args.timeseries_worst < 1:
        print(f"saa export: --timeseries-worst = {args.timeseries_worst}: allowed 1 or more (the N equipped runs "
              "with the smallest minimum separation)", file=sys.stderr)
        return 2
    from study.mc.store import StoreError, require_runs, stored_identities, write_frame
    from study.outputs import check_output

    try:
        require_runs(args.results)
        for target, flag in ((args.csv, "--csv"), (args.parquet, "--parquet")):
            if target:
                check_output(target, [args.results], flag)
        if series:
            df = _timeseries(args)
            write_frame(df, args.csv, args.parquet, inputs=[args.results])
            what = "frames"
        else:
            df = export(args.results, csv=args.csv, parquet=args.parquet)
            what = "runs"
    except (FileNotFoundError, KeyError, StoreError) as exc:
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


def _timeseries(args):
    import pandas as pd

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
