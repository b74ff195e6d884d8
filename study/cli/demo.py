"""``saa demo``: the README's main job -- the paper's scenario 1 flown in JSBSim, SAA on vs off, with its report,
a Tacview ACMI file and a Google Earth KML file of the encounter, and one line on why the equipped run ends as it
does."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from study.cli.run import format_summary
from study.identity import scenario_inputs
from study.outputs import plan_outputs, safe_name, write_report


def register(sub) -> None:
    p = sub.add_parser("demo", help="the paper's head-on scenario in JSBSim, SAA on vs off, PDF report")
    p.add_argument("--out", type=Path, default=Path("out"), help="folder for the PDF and PNG report (default: out)")
    p.add_argument("--scenario", default="paper-1-head-on", help="scenario to fly (default: paper-1-head-on)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    # lazy, off `saa --help` (import cost, -X importtime: matplotlib ~1-3 s; engine ~2 s; scenario ~0.1 s)
    from reports.encounter_report import write_encounter_report
    from study.encounter.engine import run_encounter
    from study.encounter.exports import write_exports
    from study.encounter.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    name = safe_name(scenario.name, default="scenario")  # a name like "../../x" stays inside --out
    pdf, png_dir = args.out / f"{name}.pdf", args.out / name
    acmi, kml = args.out / f"{name}.acmi", args.out / f"{name}.kml"
    plan_outputs(
        scenario_inputs(scenario),
        {"--out folder": args.out, "report PDF": pdf, "PNG folder": png_dir, "ACMI file": acmi, "KML file": kml},
        folder=args.out,
        folders=["--out folder", "PNG folder"],
    )
    on, off = run_encounter(scenario, saa_enabled=True), run_encounter(scenario, saa_enabled=False)
    print(format_summary(scenario, on, off))
    print(why(on))
    paths = write_report(lambda p, d: write_encounter_report(on, off, p, png_dir=d), pdf, png_dir)
    print(f"report: {pdf} ({len(paths) - 1} PNG pages in {png_dir})")
    write_exports(on, off, acmi=acmi, kml=kml)
    print(f"viewers: {acmi} (Tacview), {kml} (Google Earth)")
    return 0


def why(on) -> str:
    """One line: how the equipped run ended and why, from its log (first detection, start of the avoidance)."""
    m = on.metrics
    d, t_cpa = m.get("min_separation_m"), m.get("t_min_s")
    end = {"nmac": "an NMAC", "completed": "no NMAC", "diverged": "a diverged aircraft"}[on.outcome.value]
    head = f"SAA on ends in {end} ({d:.0f} m at {t_cpa:.1f} s)"
    t_seen = m.get("first_detection_s")
    if t_seen is None or not math.isfinite(t_seen):
        return f"{head}: the camera never detected the intruder."
    k = int(np.argmin(np.abs(np.asarray(on.log.t_s) - t_seen)))
    seen_m = math.dist(on.log.host_position_ned_m[k], on.log.intruder_position_ned_m[k])
    closing_m_s = (seen_m - d) / (t_cpa - t_seen) if t_cpa > t_seen else math.nan
    seen = (
        f"the camera first saw the intruder at {seen_m:.0f} m, {t_cpa - t_seen:.1f} s before the closest approach "
        f"at {closing_m_s:.0f} m/s closing"
    )
    t_avoid = m.get("avoid_start_s")
    if t_avoid is None or not math.isfinite(t_avoid):
        return f"{head}: {seen}, and the SAA never manoeuvred."
    return f"{head}: {seen}, and the SAA turned away only {t_cpa - t_avoid:.1f} s before it."
