"""A study over an encounter set (MIT LL uncorrelated model, or an encounter table), run by the same Dask runner
and SQLite store as the sampled studies (``study.mc.runner``, ``study.mc.store``).

Study file (``study/studies/uncor.toml``; format in docs/monte-carlo.md):

    [encounters]  source ("mitll-uncor" | "table"), model, airspace_class, n, seed, table, tca_s, after_tca_s
    [host]        scenario (base scenario: host aircraft, SAA, sensor, autopilot), airspeed_m_s, altitude_m
    [[arm]]       name, saa (false: unequipped; the first arm), overrides = {turn_mode = "bank", ...}

An override is any option a sampled study's arm may set (``study.mc.arms``, the scenario schema), written dotted
(``"saa.logic"``) or by its bare name when only one group has it (``turn_mode``, ``logic``, ``profile``). The base
scenario's option tables apply to every arm (the unequipped one included, so every arm sees through the same camera),
the arm's overrides on top.

Encounter ``i``: the pairing draws from ``SeedSequence(entropy=seed, spawn_key=(i,))`` (so the set is that of
``study.airspace.pairing.sample_encounters``) and the flight seed from spawn key ``(i, 1)``. A worker rebuilds
encounter ``i`` from the study alone (the model file loads once per process): 2.2 ms against 1.1 s for a flight, a
3.7 kB task instead of 12.3 kB with the track, and the main process stays light
(``benchmarks/bench_encounter_tasks.py``).
A table source is read once by the main process and its records travel with the tasks (a remote worker may not
see the file). The record a run returns carries the flown track, which the store keeps once per encounter.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from study.airspace.model_file import ModelFileError
from study.airspace.pairing import Encounter, PairingDesign, pair
from study.airspace.uncor import (
    AIRSPACE_CLASSES,
    MODELS,
    Conditioning,
    Track,
    UncorrelatedModel,
    check_model,
    model_path,
)
from study.checks import one_line
from study.encounter.clock import FrameRateError, check_frame_rate
from study.encounter.scenario import load_scenario
from study.encounter.track_file import read_encounters
from study.errors import SAAStudyError
from study.mc.arms import ALIASES, PARAMETERS, _check_saa_combination, check_override
from study.mc.inputs import study_inputs
from study.mc.source import StudyError, read_study_text
from study.mc.store import encounter_records
from study.world.flight.trim_envelope import TrimEnvelopeError, check_trimmable
from study.world.flight.vehicle import AircraftInit

SOURCES = ("mitll-uncor", "table")
TOP_LEVEL = ("encounters", "host", "arm")
ENCOUNTER_FIELDS = ("source", "model", "airspace_class", "n", "seed", "table", "tca_s", "after_tca_s")
HOST_FIELDS = ("scenario", "airspeed_m_s", "altitude_m")
ARM_FIELDS = ("name", "saa", "overrides")
BASE_OPTION_TABLES = ("saa", "sensor", "autopilot", "atmosphere")  # of the base scenario; its intruder is the track
REFUSED_GROUPS = {"intruder": "the intruder flies its encounter track"}
WIND = ("atmosphere.wind_north_m_s", "atmosphere.wind_east_m_s", "atmosphere.wind_down_m_s")
TRACK_KEYS = (
    "t_s",
    "position_ned_m",
    "airspeed_m_s",
    "heading_rad",
    "vertical_rate_m_s",
    "turn_rate_rad_s",
    "acceleration_m_s2",
)
FLIGHT_SEED_KEY = 1


def is_encounter_study(data: dict[str, Any]) -> bool:
    """A parsed study TOML that names an encounter source (``[encounters]``) rather than sampling laws."""
    return isinstance(data.get("encounters"), dict)


@dataclass(frozen=True)
class EncounterStudy:
    """A parsed encounter-set study (a ``study.mc.source.StudySource``); picklable (the runner ships it to Dask
    workers)."""

    source: str
    text: str
    data: dict[str, Any]
    name: str
    seed: int
    n_encounters: int
    arms: list[dict[str, Any]]
    encounter_source: str  # "mitll-uncor" | "table"
    model: str
    airspace_class: str | None
    tca_s: tuple[int, int]
    after_tca_s: int
    host_aircraft: str
    host_speed_m_s: float
    host_altitude_m: float
    flight: dict[str, Any]  # dynamics, physics_rate_hz, origin, rejoin_tolerance_m of the base scenario
    table: str | None = None
    table_records: tuple[dict[str, Any], ...] | None = field(default=None, compare=False, repr=False)

    def canonical_json(self) -> str:
        """What must match for ``--resume``: the parsed file except the encounter count."""
        data = json.loads(json.dumps(self.data, default=str))
        data.get("encounters", {}).pop("n", None)
        return json.dumps(data, sort_keys=True, separators=(",", ":"))

    @property
    def ships_records(self) -> bool:
        return self.table_records is not None

    def inputs(self) -> dict[str, Path]:
        """The files this study reads besides its own (``study.mc.inputs``), by label."""
        return study_inputs(self)

    def for_tasks(self) -> EncounterStudy:
        """The study as a task carries it: without the table (its records travel with the tasks instead)."""
        return dataclasses.replace(self, table_records=None) if self.ships_records else self

    def record(self, index: int) -> dict[str, Any]:
        """Encounter ``index`` as a JSON-serialisable record (the form ``study.mc.flight.fly`` flies)."""
        if self.encounter_source == "table":
            if self.table_records is None:
                raise StudyError(f"{self.source}: encounter {index}: the table's records were not shipped")
            return self.table_records[index]

        design = PairingDesign(
            host_speed_m_s=self.host_speed_m_s,
            host_altitude_m=self.host_altitude_m,
            tca_s=self.tca_s,
            after_tca_s=self.after_tca_s,
            conditioning=Conditioning(airspace_class=self.airspace_class),
        )
        ss = np.random.SeedSequence(entropy=self.seed, spawn_key=(index,))
        enc = pair(_model(self.model), design, np.random.default_rng(ss))
        return encounter_record(self, enc, index)


@functools.lru_cache(maxsize=4)
def _model(name: str):
    return UncorrelatedModel(name)


def flight_seed(study_seed: int, index: int) -> int:
    ss = np.random.SeedSequence(entropy=study_seed, spawn_key=(index, FLIGHT_SEED_KEY))
    return int(ss.generate_state(1, np.uint32)[0])


def encounter_record(study: EncounterStudy, enc, index: int, seed_key: int | None = None) -> dict[str, Any]:
    """The record of one designed encounter (``study.airspace.pairing.Encounter``): the host on the design's line,
    the intruder started on its track with the GA model of its speed class (``study.world.flight.track_follower``).
    ``seed_key``: the index the flight seed is drawn for (default ``index``; a table's ``encounter_id``)."""
    # lazy: loading a study imports no JSBSim (track_follower flies it; ~60 ms of import; test_trust_inputs.py)
    from study.world.flight.track_follower import ENVELOPE_MARGIN_M_S, GA_ENVELOPES, TimedTrack, select_model

    tr = enc.intruder
    model = select_model(float(tr.airspeed_m_s.min()), float(tr.airspeed_m_s.max()))
    lo, hi = GA_ENVELOPES[model]
    start = TimedTrack(tr.t_s, tr.position_ned_m).initial_condition(model)
    intruder = AircraftInit(
        model,
        start.position_ned_m,
        start.heading_rad,
        0.0,
        float(np.clip(start.airspeed_m_s, lo + ENVELOPE_MARGIN_M_S, hi - ENVELOPE_MARGIN_M_S)),
    )
    host = AircraftInit(
        study.host_aircraft, (0.0, 0.0, -float(enc.host_altitude_m)), 0.0, 0.0, float(enc.host_speed_m_s)
    )
    geometry = {
        "tca_s": float(enc.tca_s),
        "hmd_m": float(enc.hmd_m),
        "vmd_m": float(enc.vmd_m),
        "relative_heading_rad": float(enc.relative_heading_rad),
        "weight": float(enc.weight),
        "flux_weight_m_s": float(enc.flux_weight_m_s),
        "host_speed_m_s": float(enc.host_speed_m_s),
        "host_altitude_m": float(enc.host_altitude_m),
        "intruder_aircraft": model,
        # the names the sampled studies' reports read
        "time_to_cpa_s": float(enc.tca_s),
        "miss_horizontal_m": float(enc.hmd_m),
        "miss_vertical_m": float(enc.vmd_m),
        "host_airspeed_m_s": float(enc.host_speed_m_s),
    }
    return {
        "encounter_index": int(index),
        "threatening": True,
        "flight_seed": flight_seed(study.seed, index if seed_key is None else seed_key),
        "duration_s": float(tr.t_s[-1]),
        "flight": dict(study.flight),
        "geometry": geometry,
        "host": host.to_record(),
        "intruder": intruder.to_record(),
        "intruder_span_m": INTRUDER_SPAN_M[model],
        "track": track_record(tr),
    }


INTRUDER_SPAN_M = {"J3Cub": 10.7, "c172p": 11.0, "c182": 11.0, "t6texan2": 10.2}  # published wing spans


def track_record(track) -> dict[str, list]:
    """A ``study.airspace.uncor.Track`` as plain lists (JSON floats round-trip exactly)."""
    return {k: np.asarray(getattr(track, k), float).tolist() for k in TRACK_KEYS}


def track_of(record: dict[str, Any]):
    """The ``Track`` of a record's ``track``."""
    t = record["track"]
    return Track(**{k: np.asarray(t[k], float) for k in TRACK_KEYS})


def stored_encounters(path) -> list[tuple[int, Any]]:
    """``(encounter_index, Encounter)`` of every encounter of an encounter-set store that has its track stored
    (``study.mc.store``), in index order: the flown set, for ``study.encounter.track_file.write_encounters``."""
    return [(i, encounter_of(rec)) for i, rec in encounter_records(path).items()]


def encounter_of(record: dict[str, Any]):
    """The ``study.airspace.pairing.Encounter`` a record was built from (what an encounter-set file holds)."""
    g = record["geometry"]
    return Encounter(
        tca_s=g["tca_s"],
        hmd_m=g["hmd_m"],
        vmd_m=g["vmd_m"],
        relative_heading_rad=g["relative_heading_rad"],
        weight=g["weight"],
        flux_weight_m_s=g["flux_weight_m_s"],
        host_speed_m_s=g["host_speed_m_s"],
        host_altitude_m=g["host_altitude_m"],
        intruder=track_of(record),
    )


# --- parsing --------------------------------------------------------------------------------------------------------
def _where(source: str, table: str, key: str | None = None) -> str:
    return f"{source}: [{table}]" + (f" {key}" if key else "")


def _keys(source: str, table: str, got: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(got, dict):
        raise StudyError(f"{_where(source, table)} must be a table (fields {', '.join(allowed)})")
    unknown = sorted(set(got) - set(allowed))
    if unknown:
        raise StudyError(f"{_where(source, table)}: unknown field(s) {unknown}; allowed {list(allowed)}")
    return got


def _int(source: str, table: str, key: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise StudyError(f"{_where(source, table, key)} = {value!r}; allowed an integer {low}-{high}")
    return int(value)


def _real(source: str, table: str, key: str, value: Any, low: float, high: float) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or not low <= value <= high
    ):
        raise StudyError(f"{_where(source, table, key)} = {value!r}; allowed a number {low:g} .. {high:g}")
    return float(value)


def _bare_names() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for name in (*PARAMETERS, *ALIASES):
        out.setdefault(name.split(".", 1)[1], []).append(name)
    return out


def dotted(where: str, name: str) -> str:
    """An override's dotted name: as written, or the one group whose field has this bare name."""
    if "." in name:
        return name
    found = _bare_names().get(name, [])
    if len(found) == 1:
        return found[0]
    if found:
        raise StudyError(f"{where} {name!r} is in several groups; write one of {', '.join(sorted(found))}")
    raise StudyError(
        f"{where} {name!r} is not an option; allowed a scenario option such as turn_mode, "
        "roll_compensation, logic, profile or any group.field of docs/monte-carlo.md"
    )


def _check(where: str, name: str, value: Any) -> Any:
    group = name.split(".", 1)[0]
    if group in REFUSED_GROUPS:
        raise StudyError(f"{where} {name}: not allowed in an encounter-set study ({REFUSED_GROUPS[group]})")
    if name in WIND and value != 0:
        raise StudyError(f"{where} {name} = {value!r}: allowed 0 (the GA intruders hold their track in calm air)")
    try:
        return check_override(f"{where} {name}", name, value)
    except ValueError as exc:
        raise StudyError(str(exc)) from None


def _flatten(prefix: str, table: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(_flatten(name, value))
        else:
            out[name] = value
    return out


def _base_options(source: str, scenario_path: str) -> dict[str, Any]:
    """The option tables of the base scenario file as dotted overrides (``saa.enabled`` and ``saa_rate_hz`` are the
    arms' and the camera's)."""
    data = tomllib.loads(Path(scenario_path).read_text())
    flat = {}
    for table in BASE_OPTION_TABLES:
        flat.update(_flatten(table, data.get(table, {})))
    flat.pop("saa.enabled", None)
    flat.pop("saa.saa_rate_hz", None)
    where = f"{source}: [host] scenario {scenario_path}"
    return {k: _check(where, k, v) for k, v in flat.items()}


def _arms(source: str, raw: Any, base: dict[str, Any], physics_rate_hz: float) -> list[dict[str, Any]]:
    if not isinstance(raw, list) or not raw:
        raise StudyError(
            f"{source}: [[arm]]: give the arms as [[arm]] tables, the first the unequipped one (saa = false)"
        )
    arms, seen = [], set()
    for k, arm in enumerate(raw):
        where = f"{source}: [[arm]] #{k + 1}"
        _keys(source, f"[arm] #{k + 1}", arm, ARM_FIELDS)
        name = arm.get("name")
        if not isinstance(name, str) or not name:
            raise StudyError(f"{where} name: every arm needs a non-empty name")
        if name in seen:
            raise StudyError(f"{where} name = {name!r} is used twice")
        seen.add(name)
        saa = arm.get("saa", True)
        if not isinstance(saa, bool):
            raise StudyError(f"{where} saa = {saa!r}; allowed true or false")
        raw_over = arm.get("overrides", {})
        if not isinstance(raw_over, dict):
            raise StudyError(f'{where} overrides: must be a table, e.g. {{turn_mode = "bank"}}')
        overrides = dict(base)
        for key, value in _flatten("", raw_over).items():
            full = dotted(f"{where} overrides", key)
            overrides[_alias(full)] = _check(f"{where} overrides", full, value)
        try:
            _check_saa_combination(f"{where} overrides", overrides)
            rate = overrides.get("sensor.frame_rate_hz")
            if rate is not None:
                check_frame_rate(physics_rate_hz, float(rate), f"{where} overrides", "sensor.frame_rate_hz")
        except (ValueError, FrameRateError) as exc:
            raise StudyError(str(exc)) from None
        arms.append({"arm_id": k, "name": name, "saa_enabled": saa, "overrides": overrides})
    if arms[0]["saa_enabled"]:
        raise StudyError(f"{source}: [[arm]] #1: the first arm must be the unequipped one (saa = false)")
    return arms


def _alias(name: str) -> str:
    return ALIASES.get(name, name)


def parse_encounter_study(source: str, text: str, data: dict[str, Any] | None = None) -> EncounterStudy:
    """Parse and validate an encounter-set study; every error is one ``StudyError`` line naming file and field."""
    if data is None:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise StudyError(f"{source}: not valid TOML: {exc}") from None
    _keys(source, "<top level>", data, TOP_LEVEL)
    enc = _keys(source, "encounters", data.get("encounters", {}), ENCOUNTER_FIELDS)
    host = _keys(source, "host", data.get("host", {}), HOST_FIELDS)
    design = _design_fields(source, enc)
    base, speed, alt = _host_fields(source, host)
    options = _base_options(source, base.source)
    flight = {
        "dynamics": "jsbsim",
        "physics_rate_hz": float(base.physics_rate_hz),
        "origin": [base.origin_lat_deg, base.origin_lon_deg, base.origin_height_m],
        "rejoin_tolerance_m": float(base.rejoin_tolerance_m),
    }
    arms = _arms(source, data.get("arm"), options, base.physics_rate_hz)
    study = EncounterStudy(
        source=source,
        text=text,
        data=data,
        name=Path(source).stem,
        arms=arms,
        host_aircraft=base.host.aircraft,
        host_speed_m_s=speed,
        host_altitude_m=alt,
        flight=flight,
        **design,
    )
    if study.encounter_source == "table":
        if not isinstance(enc.get("table"), str):
            raise StudyError(
                f'{_where(source, "encounters", "table")}: source = "table" needs the encounter-set '
                "file (.csv or .parquet, docs/encounter-model.md)"
            )
        table = str(Path(source).parent / enc["table"])
        records = _table_records(study, table)
        n = min(study.n_encounters, len(records))
        study = dataclasses.replace(study, table=table, table_records=records, n_encounters=n)
    elif "table" in enc:
        raise StudyError(f'{_where(source, "encounters", "table")}: only with source = "table"')
    return study


def _design_fields(source: str, enc: dict[str, Any]) -> dict[str, Any]:
    """The ``EncounterStudy`` fields of the ``[encounters]`` table: source, count, seed and pairing design."""
    kind = enc.get("source", "mitll-uncor")
    if kind not in SOURCES:
        raise StudyError(f"{_where(source, 'encounters', 'source')} = {kind!r}; allowed {', '.join(SOURCES)}")
    n = _int(source, "encounters", "n", enc.get("n", 100), 1, 1_000_000)
    seed = _int(source, "encounters", "seed", enc.get("seed", 1), 0, 2**63 - 1)
    model = enc.get("model", "fwse")
    try:
        if not isinstance(model, str) or not model_path(model).is_file():
            raise ModelFileError("no such file")
        check_model(model)  # parsed now: a file that is not a model is refused here, not on every worker
    except ModelFileError as exc:
        raise StudyError(
            f"{_where(source, 'encounters', 'model')} = {model!r}; allowed {', '.join(MODELS)} or the path of an "
            f"MIT LL uncorrelated model file ({one_line(exc)})"
        ) from None
    cls = enc.get("airspace_class")
    if cls is not None and cls not in AIRSPACE_CLASSES:
        raise StudyError(
            f"{_where(source, 'encounters', 'airspace_class')} = {cls!r}; allowed {', '.join(AIRSPACE_CLASSES)}"
        )
    tca = enc.get("tca_s", [50, 70])
    if not isinstance(tca, list) or len(tca) != 2:
        raise StudyError(f"{_where(source, 'encounters', 'tca_s')} = {tca!r}; allowed [first, last] whole seconds")
    lo = _int(source, "encounters", "tca_s[0]", tca[0], 5, 600)
    hi = _int(source, "encounters", "tca_s[1]", tca[1], lo, 600)
    after = _int(source, "encounters", "after_tca_s", enc.get("after_tca_s", 30), 1, 600)
    return {
        "seed": seed,
        "n_encounters": n,
        "encounter_source": kind,
        "model": model,
        "airspace_class": cls,
        "tca_s": (lo, hi),
        "after_tca_s": after,
    }


def _host_fields(source: str, host: dict[str, Any]):
    """The ``[host]`` table: its base scenario, airspeed and altitude (checked to trim)."""
    scenario_name = host.get("scenario", "paper-1-head-on")
    if not isinstance(scenario_name, str) or not scenario_name:
        raise StudyError(
            f"{_where(source, 'host', 'scenario')} = {scenario_name!r}; allowed a scenario name of "
            'study/scenarios (e.g. "paper-1-head-on") or a scenario file path'
        )
    try:
        base = load_scenario(scenario_name)
    except SAAStudyError as exc:
        raise StudyError(f"{_where(source, 'host', 'scenario')}: {exc}") from None
    speed = _real(source, "host", "airspeed_m_s", host.get("airspeed_m_s", 20.0), 1.0, 150.0)
    alt = _real(source, "host", "altitude_m", host.get("altitude_m", 300.0), 30.0, 6000.0)
    try:
        check_trimmable(base.host.aircraft, (speed, speed), (alt, alt), _where(source, "host"))
    except TrimEnvelopeError as exc:
        raise StudyError(str(exc)) from None
    return base, speed, alt


def _table_records(study: EncounterStudy, table: str) -> tuple[dict[str, Any], ...]:
    pairs = read_encounters(table, with_ids=True)
    if not pairs:
        raise StudyError(f"{table}: no encounter in the file")
    for k, (_, e) in enumerate(pairs):
        if abs(e.host_speed_m_s - study.host_speed_m_s) > 1e-9 or abs(e.host_altitude_m - study.host_altitude_m) > 1e-9:
            raise StudyError(
                f"{table}: encounter {k}: host_speed_m_s {e.host_speed_m_s:g} / host_altitude_m "
                f"{e.host_altitude_m:g} differ from {study.source} [host] ({study.host_speed_m_s:g} / "
                f"{study.host_altitude_m:g}); allowed the study's host"
            )
    # flight seeds by encounter_id: an exported set flown back with the study's seed flies the same seeds
    records = []
    for k, (key, e) in enumerate(pairs):
        rec = encounter_record(study, e, k, seed_key=key)
        rec["geometry"]["table_encounter_id"] = key
        records.append(rec)
    return tuple(records)


def load_encounter_study(path: str | Path) -> EncounterStudy:
    return parse_encounter_study(str(path), read_study_text(path))
