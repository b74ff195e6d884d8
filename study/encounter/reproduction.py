"""The paper's two simulations as a study: every reading its text leaves open, flown on the kinematic reference.

A *reading* fixes what the paper does not say (``docs/paper-comparison.md`` lists why each matters):

    after_end      what the host flies once the SAA has ended (``saa_core.readings``): path | eq17 | hold | latched_off
    hold_s         how long "hold" holds the heading
    waypoint_m     the return waypoint P^d's distance ahead on the path (eqs. 15-17)
    gains          Table 1's lambda1, lambda2 per SAA update (0.15, 0.2 1/s) or per second (0.015, 0.02 1/s)
    tolerance      the AVOID -> RETURN band around the envelope boundary ("s reaches s*"), rad
    detect_m       the range of the first detection (inf: in view from the start). With a finite range the
                   scenario's initial range is solved so that the first detection falls 2.6 s (the envelope's
                   r0 -> r_th growth time) before the paper's trigger: 4.1 s head-on, 7.9 s crossing
    crossing       the crossing geometry (course difference, intruder height above the host)
    alpha_s, rate_limit_rad_s   the look-ahead of S (no value in Table 1) and the command saturation (none in the
                   paper, Remark 5)

A reading *reproduces* the paper when, in both scenarios, the minimum separation is within 15 % of 268 m / 284 m,
the avoidance starts and stops within 0.5 s of 4.1-9.7 s / 7.9-13.7 s, and there is one avoidance interval.

    python -m study.encounter.reproduction sweep  docs/data/reproduction-sweep.csv    # the grid (kinematic)
    python -m study.encounter.reproduction jsbsim docs/data/reproduction-sweep.csv docs/data/reproduction-jsbsim.csv
    python -m study.encounter.reproduction ranges docs/data/reproduction-ranges.csv   # separation vs initial range
    python -m study.encounter.reproduction table  docs/data/reproduction-sweep.csv   # markdown for the docs
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from saa_core.params import SAAParams
from study.encounter.engine import run_encounter
from study.encounter.reference import REFERENCE_SPEED_M_S, crossing_reference, head_on_reference, reference_scenario
from study.world.flight.autopilot import TurnMode
from study.world.flight.vehicle import FlightModel

PAPER = {"head-on": (268.0, 4.1, 9.7), "crossing": (284.0, 7.9, 13.7)}  # separation m, avoidance start, stop s
SEPARATION_TOLERANCE = 0.15
TIMING_TOLERANCE_S = 0.5
TRIGGER_DELAY_S = 2.6  # first detection to trigger: r0 + k eps0 > r_th first at k = 26 frames (Table 1, 10 Hz)
SHIPPED_HEAD_ON_RANGE_M = 1500.0  # study/scenarios/paper-1-head-on.toml
SHIPPED_CROSSING_T_S = 80.0  # study/scenarios/paper-2-crossing.toml
GAINS = {"per_update": (0.15, 0.2), "per_second": (0.015, 0.02)}
CROSSINGS = {
    "150deg+40m": (150.0, 40.0),
    "160deg+40m": (160.0, 40.0),
    "170deg": (170.0, 0.0),
    "160deg+20m": (160.0, 20.0),
    "165deg+40m": (165.0, 40.0),
}


@dataclass(frozen=True)
class Reading:
    after_end: str = "path"
    hold_s: float = 0.0
    waypoint_m: float = 300.0
    gains: str = "per_update"
    tolerance: float = 0.02
    detect_m: float = math.inf
    crossing: str = "150deg+40m"
    alpha_s: float = 1.0
    rate_limit_rad_s: float = 0.35

    def params(self) -> SAAParams:
        lam1, lam2 = GAINS[self.gains]
        return SAAParams(
            after_end=self.after_end,
            hold_s=self.hold_s,
            return_waypoint_m=self.waypoint_m,
            lambda1_1_s=lam1,
            lambda2_1_s=lam2,
            return_tolerance_rad=self.tolerance,
            alpha_s=self.alpha_s,
            pitch_rate_limit_rad_s=self.rate_limit_rad_s,
            yaw_rate_limit_rad_s=self.rate_limit_rad_s,
        )

    @property
    def label(self) -> str:
        after = f"hold {self.hold_s:g} s" if self.after_end == "hold" else self.after_end
        detect = "in view" if math.isinf(self.detect_m) else f"{self.detect_m:g} m"
        return (
            f"{after}, P^d {self.waypoint_m:g} m, gains {self.gains}, tol {self.tolerance:g}, detect {detect}, "
            f"{self.crossing}, alpha {self.alpha_s:g} s, limit {self.rate_limit_rad_s:g} rad/s"
        )


def closing_speed_m_s(crossing_deg: float, height_m: float, t_collision_s: float) -> float:
    """|v_intruder - v_host| for a straight collision course (the intruder descends ``height_m`` in the time)."""
    v = REFERENCE_SPEED_M_S
    gamma = math.asin(height_m / (v * t_collision_s))
    c = math.radians(crossing_deg)
    vi_n, vi_e = v * math.cos(gamma) * math.cos(c), -v * math.cos(gamma) * math.sin(c)  # from the right
    return math.sqrt((vi_n - v) ** 2 + vi_e**2 + (v * math.sin(gamma)) ** 2)


def collision_time_s(crossing_deg: float, height_m: float, detect_m: float, paper_trigger_s: float) -> float:
    """The collision time that puts the first detection (at ``detect_m``) ``TRIGGER_DELAY_S`` before the trigger."""
    t_detect = paper_trigger_s - TRIGGER_DELAY_S
    t = t_detect + detect_m / (2.0 * REFERENCE_SPEED_M_S)
    for _ in range(50):  # fixed point: the closing speed depends weakly on t through the descent angle
        t = t_detect + detect_m / closing_speed_m_s(crossing_deg, height_m, t)
    return t


def encounter(reading: Reading, scenario: str, dynamics: str = "kinematic", head_on_range_m: float | None = None):
    """The kinematic-reference (ideal camera) scenario of ``scenario`` ("head-on" or "crossing") under ``reading``."""
    v = REFERENCE_SPEED_M_S
    if scenario == "head-on":
        if head_on_range_m is None:
            head_on_range_m = (
                SHIPPED_HEAD_ON_RANGE_M
                if math.isinf(reading.detect_m)
                else reading.detect_m + 2 * v * (PAPER["head-on"][1] - TRIGGER_DELAY_S)
            )
        host, intruder = head_on_reference(head_on_range_m)
        t_cpa = head_on_range_m / (2 * v)
    else:
        angle, height = CROSSINGS[reading.crossing]
        t_cpa = (
            SHIPPED_CROSSING_T_S
            if math.isinf(reading.detect_m)
            else collision_time_s(angle, height, reading.detect_m, PAPER["crossing"][1])
        )
        host, intruder = crossing_reference(t_cpa, math.radians(angle), -math.asin(height / (v * t_cpa)))
    sc = reference_scenario(
        host, intruder, reading.params(), duration_s=t_cpa + 30.0, max_detection_range_m=reading.detect_m
    )
    if dynamics == "jsbsim":  # the 6-DOF host_uav, zero-roll (skid) turns
        sc = dataclasses.replace(
            sc,
            dynamics=FlightModel.JSBSIM,
            physics_rate_hz=120.0,
            turn_mode=TurnMode.SKID,
            host=dataclasses.replace(sc.host, aircraft="host_uav"),
            intruder=dataclasses.replace(sc.intruder, aircraft="host_uav"),
        )
    return sc


FIELDS = ("min_separation_m", "nmac", "avoid_start_s", "avoid_stop_s", "n_avoid_intervals", "n_switches")


def fly(job) -> dict:
    reading, scenario, dynamics, head_on_range_m = job
    result = run_encounter(encounter(reading, scenario, dynamics, head_on_range_m))
    row = {
        **dataclasses.asdict(reading),
        "scenario": scenario,
        "dynamics": dynamics,
        "initial_range_m": head_on_range_m if head_on_range_m is not None else "",
    }
    row |= {k: result.metrics[k] for k in FIELDS}
    return row


def grid() -> list[Reading]:
    afters = [("path", 0.0), ("eq17", 0.0), ("hold", 10.0), ("hold", 15.0), ("hold", 20.0), ("latched_off", 0.0)]
    out = []
    for (after, hold), wp, gains, tol, detect in itertools.product(
        afters, (300.0, 3000.0), tuple(GAINS), (0.02, 0.0), (math.inf, 900.0)
    ):
        crossings = ("150deg+40m",) if math.isinf(detect) else ("150deg+40m", "160deg+40m", "170deg")
        out += [Reading(after, hold, wp, gains, tol, detect, c) for c in crossings]
    return out


def sensitivity(base: Reading) -> list[Reading]:
    """One-at-a-time variations of a reading: detection range, alpha, rate limit, hold time."""
    out = [dataclasses.replace(base, detect_m=d) for d in (700.0, 800.0, 1000.0, 1100.0)]
    out += [dataclasses.replace(base, crossing=c) for c in CROSSINGS if c != base.crossing]
    out += [dataclasses.replace(base, alpha_s=a) for a in (0.0, 2.0)]
    out += [dataclasses.replace(base, rate_limit_rad_s=5.0)]
    if base.after_end == "hold":
        out += [dataclasses.replace(base, hold_s=h) for h in (12.5, 30.0)]
    return out


def run_jobs(jobs, workers: int = 2) -> list[dict]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(fly, jobs, chunksize=4))


def write_csv(path: Path, rows: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def read_csv(path: Path) -> list[dict]:
    with Path(path).open() as fh:
        rows = list(csv.DictReader(fh))
    numeric = (
        "hold_s",
        "waypoint_m",
        "tolerance",
        "detect_m",
        "alpha_s",
        "rate_limit_rad_s",
        "min_separation_m",
        "avoid_start_s",
        "avoid_stop_s",
    )
    for r in rows:
        for k in numeric:
            r[k] = float(r[k])
        r["n_avoid_intervals"] = int(r["n_avoid_intervals"])
        r["n_switches"] = int(r["n_switches"])
        r["nmac"] = r["nmac"] == "True"
    return rows


def reading_of(row: dict) -> Reading:
    return Reading(**{f.name: row[f.name] for f in dataclasses.fields(Reading)})


def reproduces(row: dict) -> bool:
    sep, start, stop = PAPER[row["scenario"]]
    return (
        abs(row["min_separation_m"] - sep) <= SEPARATION_TOLERANCE * sep
        and abs(row["avoid_start_s"] - start) <= TIMING_TOLERANCE_S
        and abs(row["avoid_stop_s"] - stop) <= TIMING_TOLERANCE_S
        and row["n_avoid_intervals"] == 1
    )


def pairs(rows: list[dict]) -> list[tuple[Reading, dict, dict]]:
    """(reading, head-on row, crossing row) for every reading flown in both scenarios."""
    by = {(reading_of(r), r["scenario"], r["dynamics"]): r for r in rows}
    out = []
    for (reading, scenario, dynamics), row in by.items():
        if scenario == "crossing":
            head = by.get((dataclasses.replace(reading, crossing="150deg+40m"), "head-on", dynamics))
            if head is not None:
                out.append((reading, head, row))
    return out


def _cell(row: dict) -> str:
    mark = "" if not row["nmac"] else " NMAC"
    return (
        f"{row['min_separation_m']:.1f}{mark}, {row['avoid_start_s']:.1f}-{row['avoid_stop_s']:.1f} s, "
        f"{row['n_avoid_intervals']}"
    )


def table(rows: list[dict], only_passing: bool = False, limit: int | None = None) -> str:
    lines = ["| reading | head-on: sep (m), avoidance, intervals | crossing | both reproduce |", "|---|---|---|---|"]
    found = sorted(pairs(rows), key=lambda p: (not (reproduces(p[1]) and reproduces(p[2])), p[0].label))
    n = 0
    for reading, head, cross in found:
        ok = reproduces(head) and reproduces(cross)
        if only_passing and not ok:
            continue
        lines.append(f"| {reading.label} | {_cell(head)} | {_cell(cross)} | {'**yes**' if ok else 'no'} |")
        n += 1
        if limit is not None and n >= limit:
            break
    return "\n".join(lines)


def summary(rows: list[dict]) -> str:
    """How many readings reproduce each scenario and both, by post-end behaviour."""
    lines = [
        "| after the SAA ends | readings | head-on reproduced | crossing reproduced | both |",
        "|---|---|---|---|---|",
    ]
    found = pairs(rows)
    keys = sorted({(r.after_end, r.hold_s) for r, _, _ in found})
    for after, hold in keys:
        sel = [(h, c) for r, h, c in found if (r.after_end, r.hold_s) == (after, hold)]
        name = f"hold {hold:g} s" if after == "hold" else after
        lines.append(
            f"| {name} | {len(sel)} | {sum(reproduces(h) for h, _ in sel)} | "
            f"{sum(reproduces(c) for _, c in sel)} | {sum(reproduces(h) and reproduces(c) for h, c in sel)} |"
        )
    return "\n".join(lines)


# The reading the shipped paper scenarios fly (docs/paper-comparison.md says why it is the most defensible).
REFERENCE = Reading(
    after_end="hold",
    hold_s=20.0,
    waypoint_m=300.0,
    gains="per_second",
    tolerance=0.0,
    detect_m=900.0,
    crossing="165deg+40m",
)
SHIPPED = Reading()
RANGES_M = tuple(float(r) for r in range(600, 3001, 100))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m study.encounter.reproduction", description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("sweep", "sensitivity", "jsbsim", "ranges", "table"))
    parser.add_argument("paths", nargs="+", type=Path, help="results file(s): output (sweep/ranges), input (table)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    if args.command == "sweep":
        jobs = [(r, s, "kinematic", None) for r in grid() for s in ("head-on", "crossing")]
        jobs = [j for j in jobs if j[1] == "crossing" or j[0].crossing == "150deg+40m"]
        write_csv(args.paths[0], run_jobs(jobs, args.workers))
    elif args.command == "sensitivity":
        jobs = [(r, s, "kinematic", None) for r in sensitivity(REFERENCE) for s in ("head-on", "crossing")]
        write_csv(args.paths[0], run_jobs(jobs, args.workers))
    elif args.command == "jsbsim":  # the readings that reproduce both scenarios kinematically, in JSBSim skid
        finalists = [r for r, h, c in pairs(read_csv(args.paths[0])) if reproduces(h) and reproduces(c)]
        jobs = [(r, s, "jsbsim", None) for r in finalists for s in ("head-on", "crossing")]
        jobs = [
            (dataclasses.replace(r, crossing="150deg+40m") if s == "head-on" else r, s, d, x) for r, s, d, x in jobs
        ]
        jobs = list(dict.fromkeys(jobs))
        write_csv(args.paths[1], run_jobs(jobs, args.workers))
    elif args.command == "ranges":
        readings = (SHIPPED, REFERENCE, dataclasses.replace(REFERENCE, detect_m=math.inf))
        jobs = [(r, "head-on", "kinematic", x) for r in readings for x in RANGES_M]
        write_csv(args.paths[0], run_jobs(jobs, args.workers))
    else:
        rows = [row for p in args.paths for row in read_csv(p)]
        print(summary(rows))
        print()
        print(table(rows, only_passing=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
