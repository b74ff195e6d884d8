"""Studies over MIT LL encounter sets: every encounter flown once per arm, weighted rates with paired intervals.

A serial runner with CSV output, kept for quick looks; the study tool's path is ``saa mc study/studies/uncor.toml
--out uncor.sqlite`` (``study.mc.encounter_study``: the Dask runner, the SQLite store, resume, any schema option in
an arm, the same encounters from the same seed). Its statistics are ``study.mc.stats.weighted_paired_summary``.

    python -m study.mc.encounter_set study/studies/uncor.toml --out uncor.csv [--n 200] [--export set.parquet]
    python -m study.mc.encounter_set uncor.csv          # the summary table of (partial) results again

A study file (TOML) names the encounter source and the arms:

    [encounters]
    source = "mitll-uncor"           # or "table": an encounter-set file of study.encounter.track_file
    model = "fwse"                   # packaged short name or a path (mitll-uncor)
    airspace_class = "O"             # optional conditioning (B, C, D, O); the host's layer is always used
    n = 200
    seed = 1
    # table = "set.parquet"          # source = "table"
    [host]
    scenario = "paper-1-head-on"     # base scenario: host aircraft, SAA, sensor (host speed/altitude from the design)
    airspeed_m_s = 20.0
    altitude_m = 300.0
    [[arm]]
    name = "unequipped"
    saa = false
    [[arm]]
    name = "skid"
    overrides = {turn_mode = "skid"}  # turn_mode, roll_compensation, logic; the camera's profile, max_detection_range_m

Every arm of an encounter flies the same intruder track (``TrackFollower`` on the GA model of its speed class) from
the same seed. Results: one CSV row per (encounter, arm) with the geometry, weight and metrics; ``summarise`` gives
weighted P(NMAC), P(LoWC) and risk ratios against the unequipped arm with bootstrap intervals over encounters (one
resample of encounter indices shared by all arms: paired, and valid for weighted data), n, the effective sample size
and the failed runs beside every rate. Failed runs (an aircraft diverged) are left out of the rates of every arm of
that encounter, and counted.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from study.airspace.pairing import Encounter, PairingDesign, pair
from study.airspace.uncor import Conditioning, UncorrelatedModel
from study.encounter.engine import run_encounter
from study.encounter.scenario import Scenario, load_scenario
from study.encounter.track_file import read_encounters, write_encounters
from study.errors import SAAStudyError
from study.mc.stats import BOOTSTRAP_REPLICATES, effective_sample_size, weighted_paired_summary
from study.outputs import atomic_path, check_output
from study.world.flight.track_follower import ENVELOPE_MARGIN_M_S, GA_ENVELOPES, TimedTrack, select_model
from study.world.flight.vehicle import AircraftInit

INTRUDER_SPAN_M = {"J3Cub": 10.7, "c172p": 11.0, "c182": 11.0, "t6texan2": 10.2}  # published wing spans
ARM_FIELDS = ("turn_mode", "roll_compensation", "logic", "profile", "max_detection_range_m")
SENSOR_FIELDS = ("profile", "max_detection_range_m")  # the camera's (SensorParams fields, validated there)


class EncounterStudyError(SAAStudyError):
    pass


@dataclass(frozen=True)
class Arm:
    name: str
    saa: bool = True
    overrides: tuple[tuple[str, object], ...] = ()

    def apply(self, scenario: Scenario) -> Scenario:
        fields = dict(self.overrides)
        camera = {k: fields.pop(k) for k in SENSOR_FIELDS if k in fields}
        if camera:
            fields["sensor"] = dataclasses.replace(scenario.sensor, **camera)
        return dataclasses.replace(scenario, saa_enabled=self.saa, **fields)


@dataclass(frozen=True)
class EncounterStudy:
    path: Path
    base: Scenario
    arms: tuple[Arm, ...]
    source: str
    model: str
    conditioning: Conditioning
    n: int
    seed: int
    design: PairingDesign
    table: Path | None = None


def load_study(path: str | Path) -> EncounterStudy:
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise EncounterStudyError(f"{path}: cannot read ({exc})") from None
    enc, host = doc.get("encounters", {}), doc.get("host", {})
    source = enc.get("source", "mitll-uncor")
    if source not in ("mitll-uncor", "table"):
        raise EncounterStudyError(f'{path}: [encounters] source = {source!r}; allowed "mitll-uncor", "table"')
    n = enc.get("n", 100)
    if not isinstance(n, int) or not 1 <= n <= 10**6:
        raise EncounterStudyError(f"{path}: [encounters] n = {n!r}; allowed an integer 1-1000000")
    base = load_scenario(host.get("scenario", "paper-1-head-on"))
    design = PairingDesign(
        host_speed_m_s=float(host.get("airspeed_m_s", 20.0)), host_altitude_m=float(host.get("altitude_m", 300.0))
    )
    arms = []
    for a in doc.get("arm", []):
        bad = [k for k in a.get("overrides", {}) if k not in ARM_FIELDS]
        if bad:
            raise EncounterStudyError(
                f"{path}: [[arm]] {a.get('name')!r}: override {bad[0]!r}; allowed {', '.join(ARM_FIELDS)}"
            )
        arm = Arm(str(a["name"]), bool(a.get("saa", True)), tuple(sorted(a.get("overrides", {}).items())))
        try:
            arm.apply(base)  # before the first flight: a bad value (e.g. an unknown sensor profile) fails here
        except (ValueError, TypeError) as exc:
            raise EncounterStudyError(f"{path}: [[arm]] {arm.name!r}: {exc}") from None
        arms.append(arm)
    if not arms or arms[0].saa:
        raise EncounterStudyError(f"{path}: the first [[arm]] must be the unequipped one (saa = false)")
    table = path.parent / enc["table"] if source == "table" else None
    return EncounterStudy(
        path,
        base,
        tuple(arms),
        source,
        str(enc.get("model", "fwse")),
        Conditioning(airspace_class=enc.get("airspace_class")),
        n,
        int(enc.get("seed", 1)),
        design,
        table,
    )


def encounters_of(study: EncounterStudy, n: int | None = None) -> list[Encounter]:
    n = study.n if n is None else n
    if study.source == "table":
        return read_encounters(study.table)[:n]
    model = UncorrelatedModel(study.model)
    design = dataclasses.replace(study.design, conditioning=study.conditioning)
    children = np.random.SeedSequence(study.seed).spawn(n)
    return [pair(model, design, np.random.default_rng(c)) for c in children]


def encounter_scenario(base: Scenario, enc: Encounter, index: int) -> tuple[Scenario, TimedTrack]:
    """The base scenario with the host on the design's line and the intruder on its track's GA model."""
    track = TimedTrack(enc.intruder.t_s, enc.intruder.position_ned_m)
    model = select_model(float(enc.intruder.airspeed_m_s.min()), float(enc.intruder.airspeed_m_s.max()))
    lo, hi = GA_ENVELOPES[model]
    start = track.initial_condition(model)
    intruder = AircraftInit(
        model,
        start.position_ned_m,
        start.heading_rad,
        0.0,
        float(np.clip(start.airspeed_m_s, lo + ENVELOPE_MARGIN_M_S, hi - ENVELOPE_MARGIN_M_S)),
    )
    host = AircraftInit(base.host.aircraft, (0.0, 0.0, -enc.host_altitude_m), 0.0, 0.0, enc.host_speed_m_s)
    scenario = dataclasses.replace(
        base,
        name=f"mitll-{index}",
        host=host,
        intruder=intruder,
        intruder_behaviour="straight",
        intruder_span_m=INTRUDER_SPAN_M[model],
        duration_s=float(track.t_s[-1]),
        seed=base.seed + index,
    )
    return scenario, track


def fly(study: EncounterStudy, encounters: list[Encounter], out: Path | None = None, log=sys.stderr) -> pd.DataFrame:
    rows = []
    t_start = time.perf_counter()
    for i, enc in enumerate(encounters):
        scenario, track = encounter_scenario(study.base, enc, i)
        for arm in study.arms:
            row = {
                "encounter": i,
                "arm": arm.name,
                "intruder_model": scenario.intruder.aircraft,
                **{
                    k: getattr(enc, k)
                    for k in ("tca_s", "hmd_m", "vmd_m", "relative_heading_rad", "weight", "flux_weight_m_s")
                },
            }
            try:
                res = run_encounter(arm.apply(scenario), intruder_track=track)
                m = res.metrics
                row.update(
                    outcome=str(m.outcome),
                    failed=res.failure is not None,
                    nmac=bool(m.nmac),
                    lowc=bool(m.lowc),
                    min_separation_m=m.min_separation_m,
                    horizontal_sep_m=m.horizontal_sep_m,
                    vertical_sep_m=m.vertical_sep_m,
                    in_view=bool(np.any(np.isfinite(res.log.detection_px[:, 0]))),
                    maneuvered=bool(m.maneuvered),
                    wall_s=res.wall_time_s,
                )
            except SAAStudyError as exc:
                row.update(outcome="error", failed=True, error=str(exc)[:200])
            rows.append(row)
        if out is not None and (i % 10 == 9 or i == len(encounters) - 1):
            with atomic_path(out) as tmp:  # whole or not at all (study.outputs)
                pd.DataFrame(rows).to_csv(tmp, index=False)
        print(f"{i + 1}/{len(encounters)} encounters, {time.perf_counter() - t_start:.0f} s", file=log, flush=True)
    return pd.DataFrame(rows)


def summarise(results: pd.DataFrame, seed: int = 0, replicates: int = BOOTSTRAP_REPLICATES) -> pd.DataFrame:
    """Per arm: n, failed, effective sample size, weighted P(NMAC) and P(LoWC) with 95 % paired-bootstrap
    intervals, the risk ratios against the first (unequipped) arm, and the share of intruders never in view
    (``study.mc.stats.weighted_paired_summary``, the one implementation, on this runner's CSV rows)."""
    arms = list(dict.fromkeys(results["arm"]))
    failed_enc = set(results.loc[results["failed"].astype(bool), "encounter"])
    ok = results[~results["encounter"].isin(failed_enc)]
    encs = np.array(sorted(set(ok["encounter"])))
    if encs.size == 0:
        raise EncounterStudyError("no encounter ran in every arm")
    piv = {k: ok.pivot(index="encounter", columns="arm", values=k).loc[encs, arms] for k in ("nmac", "lowc", "in_view")}
    first = ok[ok["arm"] == arms[0]].set_index("encounter").loc[encs]
    w = (first["weight"] * first["flux_weight_m_s"]).to_numpy(float)
    stats = weighted_paired_summary({k: piv[k].astype(float).to_numpy() for k in ("nmac", "lowc")}, w, seed, replicates)
    out = []
    for a, arm in enumerate(arms):
        row = {
            "arm": arm,
            "n": int(encs.size),
            "failed": int(results.loc[(results["arm"] == arm), "failed"].sum()),
            "ess": effective_sample_size(w),
        }
        for k in ("nmac", "lowc"):
            s = stats[k][a]
            row.update(
                {
                    f"p_{k}": s["rate"],
                    f"p_{k}_lo": s["lo"],
                    f"p_{k}_hi": s["hi"],
                    f"count_{k}": s["count"],
                    f"rr_{k}": s["ratio"],
                    f"rr_{k}_lo": s["ratio_lo"],
                    f"rr_{k}_hi": s["ratio_hi"],
                }
            )
        row["never_in_view"] = float(1.0 - piv["in_view"][arm].astype(float).mean())
        out.append(row)
    return pd.DataFrame(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m study.mc.encounter_set", description=__doc__.split("\n")[0])
    ap.add_argument("study", help="a study file (.toml), or a results CSV to summarise again")
    ap.add_argument("--out", help="results CSV (one row per encounter and arm)")
    ap.add_argument("--n", type=int, default=None, help="encounters (default: the study file's n)")
    ap.add_argument("--export", default=None, help="also write the encounter set (.csv / .parquet)")
    args = ap.parse_args(argv)
    try:
        if args.study.endswith(".csv"):
            try:
                results = pd.read_csv(args.study)
            except OSError as exc:
                raise EncounterStudyError(f"{args.study}: cannot read ({exc.strerror})") from None
            print(summarise(results).to_string(index=False, float_format=lambda x: f"{x:.4g}"))
            return 0
        if not args.out:
            raise EncounterStudyError("--out is required to fly a study")
        study = load_study(args.study)
        encs = encounters_of(study, args.n)
        check_output(args.out, [args.study], "--out results CSV")
        if args.export:
            check_output(args.export, [args.study, args.out], "--export")
            with atomic_path(args.export) as tmp:
                write_encounters(encs, tmp)
        results = fly(study, encs, Path(args.out))
        print(summarise(results).to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    except SAAStudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
