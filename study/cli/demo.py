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

    scenario = load_scenario(args.scenario)
    on, off = run_encounter(scenario, saa_enabled=True), run_encounter(scenario, saa_enabled=False)
    print(format_summary(scenario, on, off))
    pdf = args.out / f"{scenario.name}.pdf"
    paths = write_encounter_report(on, off, pdf, png_dir=args.out / scenario.name)
    print(f"report: {pdf} ({len(paths) - 1} PNG pages in {args.out / scenario.name})")
    return 0
