"""``saa run SCENARIO``: fly one scenario with the SAA on and off, print the metrics, optionally write a report."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from study.identity import scenario_inputs
from study.outputs import OutputError, plan_outputs, write_report


def register(sub) -> None:
    p = sub.add_parser("run", help="fly one scenario (SAA on and off) and report it")
    p.add_argument("scenario", help="scenario file, or the name of a shipped one (study/scenarios/*.toml)")
    p.add_argument("--report", type=Path, help="write a PDF report here (PNGs beside it)")
    p.add_argument("--dynamics", choices=("jsbsim", "kinematic"), help="override the scenario's flight model")
    p.add_argument("--turn-mode", choices=("skid", "bank"), help="override the autopilot's turn mode")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--no-baseline", action="store_true", help="do not fly the unequipped (SAA off) comparison")
    p.add_argument("--acmi", type=Path, help="write a Tacview ACMI file (SAA on, the SAA-off host beside it)")
    p.add_argument("--kml", type=Path, help="write a KML file for Google Earth: both tracks, the closest approach")
    p.add_argument("--daa", type=Path, help="write the SAA-off flight as a DAIDALUS .daa traffic file")
    p.add_argument("--daa-equipped", type=Path, help="write the SAA-on flight as a DAIDALUS .daa traffic file")
    p.set_defaults(func=_run)


def _run(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: engine ~2 s; scenario ~0.1 s)
    from study.encounter.engine import run_encounter
    from study.encounter.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
        png = args.report.with_suffix("") if args.report else None
        viewers = {f"--{f.replace('_', '-')}": getattr(args, f) for f in ("acmi", "kml", "daa", "daa_equipped")}
        outputs = {"--report PDF": args.report, "PNG folder of --report": png, **viewers}
        plan_outputs(scenario_inputs(scenario), outputs, folders=["PNG folder of --report"])
        if args.daa and args.no_baseline:
            raise ScenarioError("--daa writes the SAA-off flight, which --no-baseline does not fly")
    except (ScenarioError, OutputError) as exc:
        print(f"saa run: {exc}", file=sys.stderr)
        return 2
    changes = {}
    if args.dynamics:
        changes["dynamics"] = args.dynamics
    if args.turn_mode:
        changes["turn_mode"] = args.turn_mode
    if changes:
        scenario = dataclasses.replace(scenario, **changes)
    on = run_encounter(scenario, saa_enabled=True, seed=args.seed)
    off = None if args.no_baseline else run_encounter(scenario, saa_enabled=False, seed=args.seed)
    print(format_summary(scenario, on, off))
    if args.report:
        # lazy, off `saa --help` (import cost, -X importtime: matplotlib ~1-3 s)
        from reports.encounter_report import write_encounter_report

        paths = write_report(
            lambda pdf, png: write_encounter_report(on, off, pdf, png_dir=png), args.report, args.report.with_suffix("")
        )
        print(f"report: {args.report} ({len(paths)} files)")
    _viewer_files(args, on, off)
    return 0


def _viewer_files(args, on, off) -> None:
    from study.encounter.exports import write_exports

    files = dict(acmi=args.acmi, kml=args.kml, daa=args.daa, daa_equipped=args.daa_equipped)
    for path in write_exports(on, off, **files):
        print(f"{path}: written")


def format_summary(scenario, on, off) -> str:
    """The metrics table of the encounter report's first page (``reports.summary``), as plain text."""
    # lazy, off `saa --help` (import cost, -X importtime: matplotlib ~1-3 s)
    from reports.summary import METRIC_ROWS, format_value

    head = (
        f"{scenario.name}: dynamics {scenario.dynamics}, turn mode {scenario.turn_mode}, "
        f"{scenario.duration_s:g} s, seed {scenario.seed}"
    )
    lines = [head, f"  {'metric':40s} {'SAA on':>12s} {'SAA off':>12s}"]
    for key, label, kind in METRIC_ROWS:
        cells = [format_value(r.metrics.get(key), kind) if r is not None else "-" for r in (on, off)]
        lines.append(f"  {label:40s} {cells[0]:>12s} {cells[1]:>12s}")
    for r in (on, off):
        if r is not None and r.error:
            lines.append(f"  {'SAA on' if r.saa_enabled else 'SAA off'}: {r.error}")
    return "\n".join(lines)
