"""``saa demo``: the README's main job -- the paper's scenario 1 flown in JSBSim, SAA on vs off, with its report."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("demo", help="the paper's head-on scenario in JSBSim, SAA on vs off, PDF report")
    p.add_argument("--out", type=Path, default=Path("out"), help="folder for the PDF and PNG report (default: out)")
    p.add_argument("--scenario", default="paper-1-head-on", help="scenario to fly (default: paper-1-head-on)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from reports.encounter_report import write_encounter_report
    from study.cli.run import format_summary
    from study.encounter.engine import run_encounter
    from study.encounter.scenario import load_scenario
    from study.identity import scenario_inputs
    from study.outputs import plan_outputs, safe_name, write_report

    scenario = load_scenario(args.scenario)
    name = safe_name(scenario.name, default="scenario")  # a name like "../../x" stays inside --out
    pdf, png_dir = args.out / f"{name}.pdf", args.out / name
    plan_outputs(
        scenario_inputs(scenario),
        {"--out folder": args.out, "report PDF": pdf, "PNG folder": png_dir},
        folder=args.out,
        folders=["--out folder", "PNG folder"],
    )
    on, off = run_encounter(scenario, saa_enabled=True), run_encounter(scenario, saa_enabled=False)
    print(format_summary(scenario, on, off))
    paths = write_report(lambda p, d: write_encounter_report(on, off, p, png_dir=d), pdf, png_dir)
    print(f"report: {pdf} ({len(paths) - 1} PNG pages in {png_dir})")
    return 0
