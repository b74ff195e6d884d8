"""Separation regression cases: fly each shipped scenario, compare with the reviewed gold values.

The gold values live in one data file, ``tests/data/separation_gold.toml``, with their tolerances. They are
regenerated (then reviewed, and committed) with::

    python -m study.encounter.regression --update

and checked by ``tests/test_regression_separation.py``, which prints a table of what moved on failure.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from study.encounter.engine import run_encounter
from study.encounter.scenario import load_scenario

GOLD_PATH = Path(__file__).resolve().parents[2] / "tests" / "data" / "separation_gold.toml"
PINNED = ("min_separation_m", "avoid_start_s", "avoid_stop_s")
DEFAULT_TOLERANCE = {"min_separation_m": 5.0, "avoid_start_s": 0.25, "avoid_stop_s": 0.5}

# (scenario, model, turn mode): every shipped scenario in the paper's kinematic reference (with an ideal camera, as
# the paper, and with the scenario's camera) and in JSBSim with both turn modes, and in JSBSim skid with the former
# near-ideal detector (p50 0.5 px / scale 0.1, every frame) in place of the calibrated one -- docs/paper-comparison.md.
IDEAL = "kinematic-ideal-camera"
NEAR_IDEAL = "jsbsim-near-ideal-detector"
CASES = tuple(
    (scenario, dynamics, turn_mode)
    for scenario in ("paper-1-head-on", "paper-2-crossing", "crossing-90-known-failure")
    for dynamics, turn_mode in (
        (IDEAL, "skid"),
        ("kinematic", "skid"),
        ("jsbsim", "skid"),
        ("jsbsim", "bank"),
        (NEAR_IDEAL, "skid"),
    )
)


@dataclass(frozen=True)
class Measured:
    on: dict
    off: dict


def case_id(case: tuple[str, str, str]) -> str:
    return "/".join(case)


def measure(case: tuple[str, str, str]) -> Measured:
    name, dynamics, turn_mode = case
    scenario = load_scenario(name)
    if dynamics == IDEAL:  # no noise, every target in view detected (the pixel-size detector, not the profile's)
        ideal = dataclasses.replace(
            scenario.sensor, pixel_noise_px=0.0, detection_p50_px=0.0, detection_scale_px=0.0, profile=""
        )
        scenario = dataclasses.replace(scenario, sensor=ideal)
        dynamics = "kinematic"
    elif dynamics == NEAR_IDEAL:
        near_ideal = dataclasses.replace(scenario.sensor, profile="", detection_p50_px=0.5, detection_scale_px=0.1)
        scenario = dataclasses.replace(scenario, sensor=near_ideal)
        dynamics = "jsbsim"
    scenario = dataclasses.replace(scenario, dynamics=dynamics, turn_mode=turn_mode)
    on, off = run_encounter(scenario, saa_enabled=True), run_encounter(scenario, saa_enabled=False)
    return Measured(on.metrics, off.metrics)


def load_gold(path: Path = GOLD_PATH) -> dict[str, dict]:
    data = tomllib.loads(path.read_text())
    return {entry["case"]: entry for entry in data.get("case", [])}


def compare(gold: dict, measured: Measured) -> list[tuple[str, object, object, str]]:
    """Rows (quantity, gold, measured, allowed) for everything that moved beyond its tolerance."""
    rows = []
    for key in PINNED:
        want, got = gold[key], measured.on[key]
        tol = gold.get(f"{key}_tol", DEFAULT_TOLERANCE[key])
        both_nan = isinstance(want, float) and math.isnan(want) and math.isnan(got)
        if not both_nan and not abs(got - want) <= tol:
            rows.append((key, want, got, f"+-{tol:g}"))
    for key, got in (("saa_on_nmac", measured.on["nmac"]), ("saa_off_nmac", measured.off["nmac"])):
        if bool(gold[key]) != bool(got):
            rows.append((key, gold[key], got, "exact"))
    return rows


def format_rows(case: str, rows) -> str:
    lines = [f"{case}: moved from the reviewed gold values ({GOLD_PATH.name})"]
    lines += [f"  {k:18s} gold {w!s:>10s}  now {g!s:>10s}  allowed {a}" for k, w, g, a in rows]
    lines.append(
        "  (if the change is intended: python -m study.encounter.regression --update, review the diff, commit)"
    )
    return "\n".join(lines)


def write_gold(path: Path = GOLD_PATH) -> None:
    old = load_gold(path) if path.exists() else {}
    out = [
        "# Reviewed separation regression values: SAA on (pinned with tolerances) and the NMAC facts on and off.",
        "# Regenerate with `python -m study.encounter.regression --update`, review the diff, commit. A case with",
        "# saa_on_nmac = true is a known failure of the method, pinned so that it stays visible.",
        "",
    ]
    for case in CASES:
        cid = case_id(case)
        m = measure(case)
        out.append("[[case]]")
        out.append(f'case = "{cid}"')
        for key in PINNED:
            value = m.on[key]
            out.append(f"{key} = {'nan' if math.isnan(value) else round(value, 2)}")
            tol = old.get(cid, {}).get(f"{key}_tol", DEFAULT_TOLERANCE[key])
            out.append(f"{key}_tol = {tol}")
        out.append(f"saa_on_nmac = {str(bool(m.on['nmac'])).lower()}")
        out.append(f"saa_off_nmac = {str(bool(m.off['nmac'])).lower()}")
        out.append(f"saa_off_min_separation_m = {round(m.off['min_separation_m'], 2)}  # for the record")
        out.append("")
        print(f"{cid:45s} on {m.on['min_separation_m']:7.1f} m  off {m.off['min_separation_m']:6.1f} m")
    path.write_text("\n".join(out))


PAPER = {  # the paper's reported results (kinematic model): minimum separation, avoidance start and stop
    "paper-1-head-on": (268.0, 4.1, 9.7),
    "paper-2-crossing": (284.0, 7.9, 13.7),
}


def comparison_table() -> str:
    """Markdown table for docs/paper-comparison.md: the paper beside our three flight models, measured now."""
    head = "| scenario | model | min separation (m) | NMAC | avoidance start-stop (s) | intervals | switches |"
    lines = [head, "|---|---|---|---|---|---|---|"]
    for name in ("paper-1-head-on", "paper-2-crossing", "crossing-90-known-failure"):
        if name in PAPER:
            sep, start, stop = PAPER[name]
            lines.append(f"| {name} | paper (kinematic) | ~{sep:.0f} | no | {start}-{stop} | 1 | - |")
        for case in (c for c in CASES if c[0] == name):
            m = measure(case)
            on = m.on
            lines.append(
                f"| {name} | {case[1]} {case[2]} | {on['min_separation_m']:.1f} (off {m.off['min_separation_m']:.1f})"
                f" | {'yes' if on['nmac'] else 'no'} | {on['avoid_start_s']:.1f}-{on['avoid_stop_s']:.1f}"
                f" | {on['n_avoid_intervals']} | {on['n_switches']} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m study.encounter.regression", description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help=f"re-measure and rewrite {GOLD_PATH}")
    parser.add_argument("--table", action="store_true", help="print the comparison table with the paper (markdown)")
    args = parser.parse_args(argv)
    if args.table:
        print(comparison_table())
        return 0
    if args.update:
        write_gold()
        return 0
    gold = load_gold()
    failed = 0
    for case in CASES:
        rows = compare(gold[case_id(case)], measure(case))
        if rows:
            failed += 1
            print(format_rows(case_id(case), rows))
    print(f"{len(CASES) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
