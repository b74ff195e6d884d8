"""A Monte Carlo study file (TOML): loading and validation, with errors that name the file and the field.

Tables (``docs/monte-carlo.md`` has the full format; ``study/studies/example.toml`` is a commented example):

    [study]           name, seed, encounters, duration_after_cpa_s, non_threatening_fraction
    [host]            aircraft, position_ned_m, heading_rad, flight_path_rad, airspeed_m_s
    [encounter]       geometry at the closest point of approach (CPA), each field a constant or a distribution
    [non_threatening] replacements of [encounter] fields for the flagged non-threatening fraction
    [flight]          dynamics, rejoin_tolerance_m
    [saa] [sensor] [autopilot] [intruder] [atmosphere]   base overrides applied to every equipped arm (the
                      stress options of docs/stress-options.md among them)
    [[arm]] / [sweep] the equipped arms (``study.mc.arms``)
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from study.checks import integer_in, real_in
from study.encounter.clock import check_frame_rate
from study.encounter.flyable import problem
from study.encounter.metrics import WELL_CLEAR_HORIZONTAL_M, WELL_CLEAR_VERTICAL_M
from study.mc.arms import parse_arms
from study.mc.distributions import Distribution, DistributionError, parse_distribution
from study.mc.encounter_study import EncounterStudy, is_encounter_study, parse_encounter_study
from study.mc.inputs import study_inputs
from study.mc.sampling import sample_encounter
from study.mc.source import StudyError, read_study_text
from study.world.flight.aircraft_registry import check_aircraft
from study.world.flight.trim_envelope import check_trimmable
from study.world.flight.vehicle import FlightModel

ENCOUNTER_FIELDS = (
    "miss_horizontal_m",
    "miss_vertical_m",
    "time_to_cpa_s",
    "relative_heading_rad",
    "approach_bearing_rad",
    "intruder_aircraft",
    "intruder_airspeed_m_s",
    "intruder_vertical_rate_m_s",
)
HOST_FIELDS = ("aircraft", "position_ned_m", "heading_rad", "flight_path_rad", "airspeed_m_s")
STUDY_FIELDS = ("name", "seed", "encounters", "duration_after_cpa_s", "non_threatening_fraction")
FLIGHT_FIELDS = ("dynamics", "rejoin_tolerance_m")
TOP_LEVEL = (
    "study",
    "host",
    "encounter",
    "non_threatening",
    "flight",
    "saa",
    "sensor",
    "autopilot",
    "intruder",
    "atmosphere",
    "logic",  # a plug-in logic's parameters (study.encounter.logics)
    "arm",
    "sweep",
)


@dataclass(frozen=True)
class Study:
    """A parsed sampled study (a ``study.mc.source.StudySource``); picklable, so it can be shipped to Dask workers
    as is."""

    source: str  # file path as given (for messages)
    text: str  # the TOML text as read
    data: dict[str, Any]  # the parsed TOML
    name: str
    seed: int
    n_encounters: int
    duration_after_cpa_s: float
    non_threatening_fraction: float
    host: dict[str, Any]  # field -> Distribution (position_ned_m -> list of three)
    encounter: dict[str, Any]  # field -> Distribution, or for intruder_airspeed_m_s maybe {aircraft: Distribution}
    non_threatening: dict[str, Any]
    dynamics: FlightModel = FlightModel.KINEMATIC
    rejoin_tolerance_m: float = 10.0
    arms: list[dict[str, Any]] = field(default_factory=list)

    def canonical_json(self) -> str:
        """What must match for ``--resume``: the parsed content except the encounter count (comments don't count)."""
        data = json.loads(json.dumps(self.data, default=str))
        data.get("study", {}).pop("encounters", None)
        return json.dumps(data, sort_keys=True, separators=(",", ":"))

    def record(self, index: int) -> dict[str, Any]:
        """Encounter ``index``, drawn from the study's laws (``study.mc.sampling``)."""
        return sample_encounter(self, index)

    @property
    def ships_records(self) -> bool:
        return False  # every worker draws its encounters from the study alone

    def inputs(self) -> dict[str, Path]:
        """The files this study reads besides its own (``study.mc.inputs``), by label."""
        return study_inputs(self)

    def for_tasks(self) -> Study:
        return self


def _where(source: str, table: str, key: str | None = None) -> str:
    return f"{source}: [{table}]" + (f" {key}" if key else "")


def _check_keys(source: str, table: str, got: dict, allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(got) - set(allowed))
    if unknown:
        raise StudyError(f"{_where(source, table)}: unknown field(s) {unknown}; allowed {list(allowed)}")


def _number(source: str, table: str, key: str, value: Any, low: float, high: float, integer: bool = False) -> float:
    check = integer_in if integer else real_in
    return check(_where(source, table, key), value, low, high, error=StudyError)


def _dist(source: str, table: str, key: str, spec: Any) -> Distribution:
    try:
        return parse_distribution(_where(source, table, key), spec)
    except DistributionError as exc:
        raise StudyError(str(exc)) from None


def _numeric_dist(source: str, table: str, key: str, spec: Any, low: float, high: float) -> Distribution:
    d = _dist(source, table, key, spec)
    try:
        lo, hi = d.bounds()
    except DistributionError:
        raise StudyError(f"{_where(source, table, key)} must be numeric, got {spec!r}") from None
    if lo < low or hi > high:
        raise StudyError(
            f"{_where(source, table, key)}: values may reach [{lo:g}, {hi:g}], outside the allowed {low:g} .. {high:g}"
        )
    return d


def _aircraft_dist(source: str, table: str, key: str, spec: Any) -> Distribution:
    d = _dist(source, table, key, spec)
    values = d.support()
    if values is None or not all(isinstance(v, str) and v for v in values):
        raise StudyError(f"{_where(source, table, key)} must be an aircraft name or a choice of names, got {spec!r}")
    return d


# Allowed ranges of the encounter fields (SI); chosen wide, to catch unit slips (feet, degrees, knots) and typos.
_RANGES = {
    "miss_horizontal_m": (-20_000.0, 20_000.0),
    "miss_vertical_m": (-3_000.0, 3_000.0),
    "time_to_cpa_s": (1.0, 600.0),
    "relative_heading_rad": (-2 * math.pi, 2 * math.pi),
    "approach_bearing_rad": (-2 * math.pi, 2 * math.pi),
    "intruder_airspeed_m_s": (1.0, 150.0),
    "intruder_vertical_rate_m_s": (-30.0, 30.0),
}


def _parse_encounter(source: str, table: str, raw: dict, required: bool) -> dict[str, Any]:
    _check_keys(source, table, raw, ENCOUNTER_FIELDS)
    out: dict[str, Any] = {}
    for key, spec in raw.items():
        if key == "intruder_aircraft":
            out[key] = _aircraft_dist(source, table, key, spec)
        elif key == "intruder_airspeed_m_s" and isinstance(spec, dict) and "dist" not in spec:
            # one law per intruder aircraft type: {host_uav = {...}, c172p = {...}}
            out[key] = {
                name: _numeric_dist(source, table, f"{key}.{name}", s, *_RANGES[key]) for name, s in spec.items()
            }
        else:
            out[key] = _numeric_dist(source, table, key, spec, *_RANGES[key])
    if required:
        if ("relative_heading_rad" in out) == ("approach_bearing_rad" in out):
            raise StudyError(
                f"{_where(source, table)}: give exactly one of relative_heading_rad and approach_bearing_rad"
            )
        missing = [
            k for k in ENCOUNTER_FIELDS if k not in out and k not in ("relative_heading_rad", "approach_bearing_rad")
        ]
        if missing:
            raise StudyError(f"{_where(source, table)}: missing field(s) {missing}")
    return out


def _check_per_type_speeds(source: str, encounter: dict[str, Any]) -> None:
    speeds = encounter["intruder_airspeed_m_s"]
    if isinstance(speeds, dict):
        names = encounter["intruder_aircraft"].support()
        missing = sorted(set(names) - set(speeds))
        if missing:
            raise StudyError(
                f"{_where(source, 'encounter', 'intruder_airspeed_m_s')}: no airspeed law for "
                f"intruder aircraft {missing}"
            )


def _parse_host(source: str, raw: dict) -> dict[str, Any]:
    _check_keys(source, "host", raw, HOST_FIELDS)
    missing = [k for k in HOST_FIELDS if k not in raw and k != "flight_path_rad"]
    if missing:
        raise StudyError(f"{_where(source, 'host')}: missing field(s) {missing}")
    pos = raw["position_ned_m"]
    if not isinstance(pos, list) or len(pos) != 3:
        raise StudyError(f"{_where(source, 'host', 'position_ned_m')} must be a list [north, east, down] in metres")
    return {
        "aircraft": _aircraft_dist(source, "host", "aircraft", raw["aircraft"]),
        "position_ned_m": [
            _numeric_dist(source, "host", f"position_ned_m[{k}]", p, -1e5, 1e5) for k, p in enumerate(pos)
        ],
        "heading_rad": _numeric_dist(source, "host", "heading_rad", raw["heading_rad"], -2 * math.pi, 2 * math.pi),
        "flight_path_rad": _numeric_dist(source, "host", "flight_path_rad", raw.get("flight_path_rad", 0.0), -0.5, 0.5),
        "airspeed_m_s": _numeric_dist(source, "host", "airspeed_m_s", raw["airspeed_m_s"], 1.0, 150.0),
    }


def _check_non_threatening(source: str, nt: dict[str, Any], encounter: dict[str, Any]) -> None:
    """By construction a non-threatening encounter must pass outside the well-clear cylinder on straight lines."""
    h = nt.get("miss_horizontal_m", encounter["miss_horizontal_m"])
    v = nt.get("miss_vertical_m", encounter["miss_vertical_m"])
    h_lo, h_hi = h.bounds()
    v_lo, v_hi = v.bounds()
    h_clear = h_lo >= WELL_CLEAR_HORIZONTAL_M or h_hi <= -WELL_CLEAR_HORIZONTAL_M
    v_clear = v_lo >= WELL_CLEAR_VERTICAL_M or v_hi <= -WELL_CLEAR_VERTICAL_M
    if not (h_clear or v_clear):
        raise StudyError(
            f"{_where(source, 'non_threatening')}: miss distances may fall inside the well-clear cylinder "
            f"({WELL_CLEAR_HORIZONTAL_M:.1f} m horizontal, {WELL_CLEAR_VERTICAL_M:.1f} m vertical); make "
            "|miss_horizontal_m| or |miss_vertical_m| always larger (one sign per law)"
        )


def parse_study(source: str, text: str) -> Study | EncounterStudy:
    """Parse and validate the TOML text of a study; ``source`` names it in error messages. A study with an
    ``[encounters]`` table is an encounter set and comes back as ``study.mc.encounter_study.EncounterStudy``
    (both are ``study.mc.source.StudySource``)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{source}: not valid TOML: {exc}") from None
    if is_encounter_study(data):  # an encounter set (MIT LL model or a table) instead of sampling laws
        return parse_encounter_study(source, text, data)
    _check_keys(source, "<top level>", data, TOP_LEVEL)
    if not isinstance(data.get("study"), dict):
        raise StudyError(
            f"{source}: missing table [study] (a sampled study) or [encounters] (an encounter set, docs/monte-carlo.md)"
        )
    for table in ("host", "encounter"):
        if not isinstance(data.get(table), dict):
            raise StudyError(f"{source}: missing table [{table}]")
    name, seed, n, after, frac = _parse_study_table(source, data["study"])

    host = _parse_host(source, data["host"])
    encounter = _parse_encounter(source, "encounter", data["encounter"], required=True)
    _check_per_type_speeds(source, encounter)
    nt_raw = data.get("non_threatening", {})
    if not isinstance(nt_raw, dict):
        raise StudyError(f"{_where(source, 'non_threatening')} must be a table")
    non_threatening = _parse_encounter(source, "non_threatening", nt_raw, required=False)
    if frac > 0.0:
        _check_non_threatening(source, non_threatening, encounter)

    dynamics, rejoin = _parse_flight(source, data.get("flight", {}))

    try:
        arms = parse_arms(source, data, seed)
    except StudyError:
        raise
    except ValueError as exc:
        raise StudyError(str(exc)) from None
    _check_flyable_arms(source, dynamics, arms, encounter, non_threatening)
    _check_aircraft_and_rates(source, host, encounter, non_threatening, arms, dynamics)
    return Study(
        source=source,
        text=text,
        data=data,
        name=name,
        seed=seed,
        n_encounters=n,
        duration_after_cpa_s=after,
        non_threatening_fraction=frac,
        host=host,
        encounter=encounter,
        non_threatening=non_threatening,
        dynamics=dynamics,
        rejoin_tolerance_m=rejoin,
        arms=arms,
    )


def _parse_study_table(source: str, st: dict[str, Any]) -> tuple[str, int, int, float, float]:
    """``[study]``: name, seed, encounter count, duration after the CPA, non-threatening fraction."""
    _check_keys(source, "study", st, STUDY_FIELDS)
    for key in ("seed", "encounters"):
        if key not in st:
            raise StudyError(f"{_where(source, 'study')}: missing field {key!r}")
    seed = int(_number(source, "study", "seed", st["seed"], 0, 2**63 - 1, integer=True))
    n = int(_number(source, "study", "encounters", st["encounters"], 1, 10_000_000, integer=True))
    after = float(_number(source, "study", "duration_after_cpa_s", st.get("duration_after_cpa_s", 20.0), 0.0, 600.0))
    frac = float(
        _number(source, "study", "non_threatening_fraction", st.get("non_threatening_fraction", 0.0), 0.0, 1.0)
    )
    name = st.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise StudyError(f"{_where(source, 'study', 'name')} must be a string")
    return name, seed, n, after, frac


def _parse_flight(source: str, fl: Any) -> tuple[FlightModel, float]:
    """``[flight]``: the flight model and the rejoin tolerance."""
    if not isinstance(fl, dict):
        raise StudyError(f"{_where(source, 'flight')} must be a table, got {fl!r}")
    _check_keys(source, "flight", fl, FLIGHT_FIELDS)
    dynamics = fl.get("dynamics", FlightModel.KINEMATIC.value)  # a study's default: the paper's reference model
    if dynamics not in tuple(FlightModel):
        allowed = [m.value for m in FlightModel]
        raise StudyError(f"{_where(source, 'flight', 'dynamics')} = {dynamics!r}; allowed {allowed}")
    rejoin = float(_number(source, "flight", "rejoin_tolerance_m", fl.get("rejoin_tolerance_m", 10.0), 0.01, 1e4))
    return FlightModel(dynamics), rejoin


def _check_flyable_arms(
    source: str,
    dynamics: FlightModel,
    arms: list[dict[str, Any]],
    encounter: dict[str, Any],
    non_threatening: dict[str, Any],
) -> None:
    """Every arm, with every intruder model it may be sampled with, under the rules its flights will be built with
    (``study.encounter.flyable``; ``study.encounter.scenario.check_flyable`` applies the same to each scenario)."""
    intruders: set[str] = set()
    for table in (encounter, non_threatening):
        law = table.get("intruder_aircraft")
        if law is not None:
            intruders |= set(law.support() or ())
    kinematic = dynamics is FlightModel.KINEMATIC  # whose rules do not depend on the intruder
    for arm in arms:
        for aircraft in [None] if kinematic else sorted(intruders):
            bad = problem(dynamics, aircraft, arm["overrides"])
            if bad:
                raise StudyError(f"{source}: arm {arm['name']!r}: {bad}")


PHYSICS_RATE_HZ = 120.0  # what study.mc.flight flies every encounter at


def _check_aircraft_and_rates(
    source: str,
    host: dict[str, Any],
    encounter: dict[str, Any],
    non_threatening: dict[str, Any],
    arms: list[dict[str, Any]],
    dynamics: str,
) -> None:
    """Before the first run: every aircraft name is a supported one, every airspeed it may be sampled at trims
    (JSBSim; ``study.world.flight.trim_envelope``, at the altitudes its start may take) and every frame rate (base
    ``[sensor]`` and each arm's) divides the physics rate (``study.encounter.clock``)."""
    try:
        hosts = [check_aircraft(a, f"{_where(source, 'host', 'aircraft')}") for a in host["aircraft"].support()]
        intruders: set[str] = set()
        for table, laws in (("encounter", encounter), ("non_threatening", non_threatening)):
            if "intruder_aircraft" in laws:
                intruders |= {
                    check_aircraft(a, _where(source, table, "intruder_aircraft"))
                    for a in laws["intruder_aircraft"].support()
                }
        for arm in arms:
            rate = arm["overrides"].get("sensor.frame_rate_hz")
            if rate is not None:
                check_frame_rate(PHYSICS_RATE_HZ, float(rate), f"{source}: arm {arm['name']!r}", "sensor.frame_rate_hz")
        if dynamics != "jsbsim":
            return
        z_lo, z_hi = host["position_ned_m"][2].bounds()
        host_alt = (-z_hi, -z_lo)
        for name in hosts:
            check_trimmable(name, host["airspeed_m_s"].bounds(), host_alt, _where(source, "host"))
        # the intruder starts miss_vertical_m away from the host's CPA altitude, less its climb until the CPA
        spread = 0.0
        for laws in (encounter, non_threatening):
            mv = laws.get("miss_vertical_m", encounter["miss_vertical_m"]).bounds()
            vz = laws.get("intruder_vertical_rate_m_s", encounter["intruder_vertical_rate_m_s"]).bounds()
            t = laws.get("time_to_cpa_s", encounter["time_to_cpa_s"]).bounds()[1]
            spread = max(spread, max(abs(x) for x in mv) + max(abs(x) for x in vz) * t)
        intruder_alt = (max(0.0, host_alt[0] - spread), host_alt[1] + spread)
        for name in sorted(intruders):
            speeds = encounter["intruder_airspeed_m_s"]
            law = speeds[name] if isinstance(speeds, dict) else speeds
            check_trimmable(name, law.bounds(), intruder_alt, _where(source, "encounter"), "intruder_airspeed_m_s")
    except ValueError as exc:
        raise StudyError(str(exc)) from None


def load_study(path: str | Path) -> Study | EncounterStudy:
    return parse_study(str(path), read_study_text(path))
