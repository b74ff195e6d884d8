"""``saa variant-eval STUDY.toml --out eval.csv``: the method variants judged on MIT LL weighted encounters
(``study.mc.variant_eval``; protocol and results in docs/method-variants.md)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "variant-eval",
        help="fly a variant-evaluation study into a results CSV and print its tables",
        description="Fly every encounter of a variant-evaluation study (study/studies/variant-eval.toml: an "
        "encounter-set study whose arms may carry the logic's options) once per arm into a results CSV, "
        "then print the tables (all encounters, in view 10 s, in the field of view 10 s); or, given results "
        "CSVs, print the tables again.",
    )
    p.add_argument("study", nargs="+", help="a study file (.toml), or results CSVs to tabulate again")
    p.add_argument("--out", default=None, help="results CSV (one row per encounter and arm)")
    p.add_argument("--n", type=int, default=None, help="encounters (default: the study file's n)")
    p.add_argument("--start", type=int, default=0, help="first encounter index (to split a study across jobs)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from study.cli.encounter_set import fly_setup
    from study.mc import variant_eval as ve
    from study.mc.encounter_set import EncounterStudyError, load_study

    if all(p.lower().endswith(".csv") for p in args.study):
        results = ve.read_results(args.study)
    else:
        if len(args.study) > 1:
            raise EncounterStudyError(f"one study file, or results CSVs; got {args.study}")
        if args.start < 0:
            raise EncounterStudyError(f"--start = {args.start}: allowed 0 or more")
        args.study = args.study[0]
        study, outs = fly_setup(args, "saa variant-eval", load_study)
        n = study.n if args.n is None else args.n
        results = ve.fly(study, ve.arm_options(args.study), args.start, n, outs["--out"])
    for subset in ("all", "view_10s", "fov_10s"):
        print(f"\n{subset}:\n" + ve.markdown(ve.evaluate(results, subset)))
    return 0
