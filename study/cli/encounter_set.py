"""``saa encounter-set STUDY.toml --out results.csv``: the serial encounter-set runner (``study.mc.encounter_set``):
every MIT LL (or table) encounter flown once per arm, one CSV row per (encounter, arm), the weighted summary."""

from __future__ import annotations

from pathlib import Path

SET_SUFFIXES = (".csv", ".parquet")


def register(sub) -> None:
    p = sub.add_parser(
        "encounter-set",
        help="fly an encounter-set study serially into a results CSV (quick looks; saa mc is the study tool)",
        description="Fly every encounter of an encounter-set study (study/studies/uncor.toml) once per arm, one "
        "process, into a results CSV written whole every 10 encounters; or, given a results CSV, print its "
        "summary again.",
    )
    p.add_argument("study", help="a study file (.toml), or a results CSV to summarise again")
    p.add_argument("--out", default=None, help="results CSV (one row per encounter and arm)")
    p.add_argument("--n", type=int, default=None, help="encounters (default: the study file's n)")
    p.add_argument("--export", default=None, help="also write the encounter set (.csv / .parquet)")
    p.set_defaults(func=_run)


def fly_setup(args, command: str, load_study, extra_outputs: dict | None = None):
    """The checks every serial encounter-set command makes before its first flight: --out given, counts
    allowed, the study parsed, and its outputs planned against every file it reads (``study.outputs``)."""
    from study.mc.encounter_set import EncounterStudyError
    from study.outputs import plan_outputs

    if not args.out:
        raise EncounterStudyError(f"--out is required to fly a study ({command} {args.study} --out RESULTS.csv)")
    if args.n is not None and args.n < 1:
        raise EncounterStudyError(f"--n = {args.n}: allowed 1 or more")
    study = load_study(args.study)
    inputs = [args.study, *study.inputs().values()]
    return study, plan_outputs(inputs, {"--out": args.out, **(extra_outputs or {})})


def _run(args) -> int:
    from study.encounter.track_file import write_encounters
    from study.mc import encounter_set as es
    from study.mc.variant_eval import arm_options
    from study.outputs import OutputError, write_output

    if args.study.lower().endswith(".csv"):
        print(_table(es.summarise(es.read_results([args.study]))))
        return 0
    if args.export and Path(args.export).suffix.lower() not in SET_SUFFIXES:
        raise OutputError(f"{args.export}: --export must end in .csv or .parquet")
    study, outs = fly_setup(args, "saa encounter-set", es.load_study, {"--export": args.export})
    if any(arm_options(args.study).values()):
        raise es.EncounterStudyError(
            f"{args.study}: [[arm]] options are flown by saa variant-eval {args.study} --out RESULTS.csv"
        )
    encs = es.encounters_of(study, args.n)
    if outs["--export"]:
        write_output(outs["--export"], lambda tmp: write_encounters(encs, tmp), "encounter set")
    print(_table(es.summarise(es.fly(study, encs, outs["--out"]))))
    return 0


def _table(frame) -> str:
    return frame.to_string(index=False, float_format=lambda x: f"{x:.4g}")
