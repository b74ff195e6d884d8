"""Studies over MIT LL encounter sets: every encounter flown once per arm, weighted rates with paired intervals.

A serial runner with CSV output, kept for quick looks; the study tool's path is ``saa mc study/studies/uncor.toml
--out uncor.sqlite`` (``study.mc.encounter_study``: the Dask runner, the SQLite store, resume, any schema option in
an arm, the same encounters from the same seed). Its statistics are ``study.mc.stats.weighted_paired_summary``.

    saa encounter-set study/studies/uncor.toml --out uncor.csv [--n 200] [--export set.parquet]
    saa encounter-set uncor.csv          # the summary table of (partial) results again

(``python -m study.mc.encounter_set`` is the same command.)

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

import dataclasses
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from study.airspace.model_file import ModelFileError
from study.airspace.pairing import Encounter, PairingDesign, pair
from study.airspace.uncor import AIRSPACE_CLASSES, MODELS, Conditioning, UncorrelatedModel, check_model
from study.checks import integer_in, is_finite_real, one_line, real_in
from study.encounter import schema
from study.encounter.engine import run_encounter
from study.encounter.scenario import Scenario, load_scenario
from study.encounter.track_file import read_encounters
from study.errors import SAAStudyError
from study.mc.inputs import study_inputs
from study.mc.stats import BOOTSTRAP_REPLICATES, effective_sample_size, weighted_paired_summary
from study.outputs import write_output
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

    def inputs(self) -> dict[str, Path]:
        """The files this study reads besides its own (``study.mc.inputs``), by label."""
        return study_inputs(self)


SCENARIO_CHECKS = {  # the overrides that are fields of the scenario, with their schema (the camera's: SensorParams)
    "turn_mode": schema.AUTOPILOT["turn_mode"],
    "roll_compensation": schema.PIPELINE["roll_compensation"],
    "logic": schema.PIPELINE["logic"],
}
TOP_LEVEL = ("encounters", "host", "arm")
ENCOUNTERS_KEYS = ("source", "model", "airspace_class", "n", "seed", "table")
HOST_KEYS = ("scenario", "airspeed_m_s", "altitude_m")
ARM_KEYS = ("name", "saa", "overrides", "options")  # options: the logic's (study.mc.variant_eval)


def _table(path: Path, name: str, value, allowed: tuple[str, ...]) -> dict:
    label = name if name.startswith("[") else f"[{name}]"
    if not isinstance(value, dict):
        raise EncounterStudyError(f"{path}: {label} must be a table (fields {', '.join(allowed)})")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise EncounterStudyError(f"{path}: {label} unknown field(s) {unknown}; allowed {', '.join(allowed)}")
    return value


def _read(path: Path) -> dict:
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise EncounterStudyError(f"{path}: cannot read ({exc})") from None
    return _table(path, "<top level>", doc, TOP_LEVEL)


def _arm(path: Path, k: int, a, base: Scenario, seen: set) -> Arm:
    a = _table(path, f"[[arm]] #{k + 1}", a, ARM_KEYS)
    name, saa, overrides = a.get("name"), a.get("saa", True), a.get("overrides", {})
    where = f"{path}: [[arm]] #{k + 1}"
    if not isinstance(name, str) or not name or name in seen:
        raise EncounterStudyError(f"{where} name = {name!r}: every arm needs its own non-empty name")
    if not isinstance(saa, bool):
        raise EncounterStudyError(f"{where} {name!r} saa = {saa!r}; allowed true or false")
    for key, value in (("overrides", overrides), ("options", a.get("options", {}))):
        if not isinstance(value, dict):
            raise EncounterStudyError(f"{where} {name!r} {key} must be a table, got {value!r}")
    bad = [k for k in overrides if k not in ARM_FIELDS]
    if bad:
        raise EncounterStudyError(f"{path}: [[arm]] {name!r}: override {bad[0]!r}; allowed {', '.join(ARM_FIELDS)}")
    arm = Arm(name, saa, tuple(sorted(overrides.items())))
    try:
        for key, value in overrides.items():  # the scenario's own fields: dataclasses.replace checks nothing
            if key in SCENARIO_CHECKS:
                SCENARIO_CHECKS[key].parse(f"{path}: [[arm]] {name!r} overrides", key, value)
        flown = arm.apply(base)  # before the first flight: a bad value (e.g. an unknown sensor profile) fails here
        _check_options(f"{path}: [[arm]] {name!r} options", a.get("options", {}), flown)
    except EncounterStudyError:
        raise
    except (ValueError, TypeError, SAAStudyError) as exc:
        raise EncounterStudyError(f"{path}: [[arm]] {name!r}: {exc}") from None
    seen.add(name)
    return arm


def _check_options(where: str, options: dict, scenario: Scenario) -> None:
    """An arm's logic options (``study.mc.variant_eval``): plain finite values, taken by the logic's constructor."""
    from study.encounter.engine import make_logic

    for key, value in options.items():
        if not (isinstance(value, bool | str) or is_finite_real(value)):
            raise EncounterStudyError(f"{where} {key} = {value!r}; allowed a finite number, true/false or a name")
    if options:
        make_logic(scenario, scenario.sensor.camera(), options)  # its constructor's checks, now


def _real(path: Path, where: str, value, low: float, high: float) -> float:
    return real_in(f"{path}: {where}", value, low, high, error=EncounterStudyError)


def load_study(path: str | Path) -> EncounterStudy:
    """Parse and validate a study file; every refusal is one ``EncounterStudyError`` line naming file and field."""
    path = Path(path)
    doc = _read(path)
    enc = _table(path, "encounters", doc.get("encounters", {}), ENCOUNTERS_KEYS)
    host = _table(path, "host", doc.get("host", {}), HOST_KEYS)
    source = enc.get("source", "mitll-uncor")
    if source not in ("mitll-uncor", "table"):
        raise EncounterStudyError(f'{path}: [encounters] source = {source!r}; allowed "mitll-uncor", "table"')
    n = enc.get("n", 100)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10**6:
        raise EncounterStudyError(f"{path}: [encounters] n = {n!r}; allowed an integer 1-1000000")
    seed = integer_in(f"{path}: [encounters] seed", enc.get("seed", 1), 0, 2**63 - 1, error=EncounterStudyError)
    scenario = host.get("scenario", "paper-1-head-on")
    if not isinstance(scenario, str) or not scenario:
        raise EncounterStudyError(f"{path}: [host] scenario = {scenario!r}; allowed a scenario name or file")
    try:
        base = load_scenario(scenario)
    except SAAStudyError as exc:
        raise EncounterStudyError(f"{path}: [host] scenario: {exc}") from None
    design = PairingDesign(
        host_speed_m_s=_real(path, "[host] airspeed_m_s", host.get("airspeed_m_s", 20.0), 1.0, 150.0),
        host_altitude_m=_real(path, "[host] altitude_m", host.get("altitude_m", 300.0), 30.0, 6000.0),
    )
    arms_raw, seen = doc.get("arm", []), set()
    if not isinstance(arms_raw, list):
        raise EncounterStudyError(f"{path}: [[arm]] must be a list of tables, the first unequipped (saa = false)")
    arms = [_arm(path, k, a, base, seen) for k, a in enumerate(arms_raw)]
    if not arms or arms[0].saa:
        raise EncounterStudyError(f"{path}: the first [[arm]] must be the unequipped one (saa = false)")
    model, cls = enc.get("model", "fwse"), enc.get("airspace_class")
    if cls is not None and cls not in AIRSPACE_CLASSES:
        raise EncounterStudyError(f"{path}: [encounters] airspace_class = {cls!r}; allowed {AIRSPACE_CLASSES}")
    table = _source_file(path, source, enc)
    return EncounterStudy(
        path, base, tuple(arms), source, str(model), Conditioning(airspace_class=cls), n, seed, design, table
    )


def _source_file(path: Path, source: str, enc: dict) -> Path | None:
    """The encounter table (read now: a bad one is refused before the first flight), or the model checked."""
    if source == "table":
        if not isinstance(enc.get("table"), str) or not enc["table"]:
            raise EncounterStudyError(f'{path}: [encounters] table: source = "table" needs the encounter-set file')
        table = path.parent / enc["table"]
        read_encounters(table)
        return table
    if "table" in enc:
        raise EncounterStudyError(f'{path}: [encounters] table: only with source = "table"')
    model = enc.get("model", "fwse")
    try:
        if not isinstance(model, str) or not model:
            raise ModelFileError("not a name or path")
        check_model(model)
    except ModelFileError as exc:
        raise EncounterStudyError(
            f"{path}: [encounters] model = {model!r}: {one_line(exc)}; allowed {', '.join(MODELS)} or a model file"
        ) from None
    return None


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


def result_row(res) -> dict:
    """The result columns of one flown run (``RESULT_COLUMNS`` after the encounter's own)."""
    m = res.metrics
    return {
        "outcome": str(m.outcome),
        "failed": res.failure is not None,
        "nmac": bool(m.nmac),
        "lowc": bool(m.lowc),
        "min_separation_m": m.min_separation_m,
        "horizontal_sep_m": m.horizontal_sep_m,
        "vertical_sep_m": m.vertical_sep_m,
        "in_view": bool(np.any(np.isfinite(res.log.detection_px[:, 0]))),
        "maneuvered": bool(m.maneuvered),
        "wall_s": res.wall_time_s,
    }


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
                row.update(result_row(res))
            except SAAStudyError as exc:
                row.update(outcome="error", failed=True, error=str(exc)[:200])
            rows.append(row)
        if out is not None and (i % 10 == 9 or i == len(encounters) - 1):
            frame = pd.DataFrame(rows)  # whole or not at all (study.outputs)
            write_output(out, lambda tmp, frame=frame: frame.to_csv(tmp, index=False), "results CSV")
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


RESULT_COLUMNS = {  # what the summary reads from a results CSV: column -> kind
    "encounter": "integer",
    "arm": "text",
    "failed": "flag",
    "nmac": "flag",
    "lowc": "flag",
    "in_view": "flag",
    "weight": "weight",
    "flux_weight_m_s": "weight",
}


def read_results(paths: list[str | Path], columns: dict[str, str] = RESULT_COLUMNS) -> pd.DataFrame:
    """Results CSVs of ``fly`` (one or more, concatenated) checked column by column; one line naming the file and
    the column for anything the summary could not read (``flag``: true/false; failed runs may lack metrics)."""
    frames = []
    for path in paths:
        try:
            df = pd.read_csv(path)
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise EncounterStudyError(f"{path}: cannot read the results CSV ({one_line(exc)})") from None
        missing = [c for c in columns if c not in df.columns]
        if missing or df.empty:
            raise EncounterStudyError(
                f"{path}: not a results CSV of this runner (missing column(s) {missing or 'none'}, {len(df)} rows)"
            )
        ok = ~df["failed"].astype(str).str.lower().isin(("true", "1", "1.0"))
        for col, kind in columns.items():
            _check_column(path, df, col, kind, ok)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _check_column(path, df: pd.DataFrame, col: str, kind: str, ok: pd.Series) -> None:
    values = df[col] if kind in ("integer", "text", "weight") or col == "failed" else df.loc[ok, col]
    if kind == "flag":
        good = values.astype(str).str.lower().isin(("true", "false", "1", "0", "1.0", "0.0"))
    elif kind == "text":
        good = values.notna()
    else:
        x = pd.to_numeric(values, errors="coerce")
        good = np.isfinite(x) & ((x == np.round(x)) & (x >= 0) if kind == "integer" else x > 0)
    if not bool(np.all(good)):
        row = int(np.flatnonzero(~np.asarray(good))[0])
        raise EncounterStudyError(f"{path}: column {col}: {values.iloc[row]!r} is not a valid {kind}")


if __name__ == "__main__":  # the old entry point: the same as ``saa encounter-set`` (study/cli/encounter_set.py)
    from study.cli import main

    sys.exit(main(["encounter-set", *sys.argv[1:]]))
