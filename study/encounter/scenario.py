"""Encounter scenarios as TOML files: loading, validation with file/field/range errors, and overrides.

A scenario names two aircraft initial states, the SAA parameters, the camera sensor and the autopilot mode. The
``[saa]`` and ``[sensor]`` tables are passed to ``SAAParams.from_mapping`` and ``SensorParams.from_mapping``, which
validate their own fields; every error is re-raised as ``ScenarioError`` carrying the file and the table.

Stress options (``docs/stress-options.md``): the intruder's behaviour and its parameters (``[intruder]``), the
atmosphere (``[atmosphere]``: steady wind, turbulence), and three onboard-pipeline choices read from ``[saa]`` but
not SAA parameters (``logic``, ``roll_compensation``, ``range_oracle``). ``check_flyable`` rejects what the chosen
flight model cannot fly; the loader and the engine both call it.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from saa_core.params import SAAParams
from study.encounter.intruder import BEHAVIOURS, PURSUIT_LAWS, IntruderManeuver
from study.errors import SAAStudyError
from study.world.sensor import SensorParams
from study.world.vehicle import AircraftInit

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
DYNAMICS = ("jsbsim", "kinematic")
TURN_MODES = ("skid", "bank")
INTRUDER_BEHAVIOURS = BEHAVIOURS
TURBULENCE = ("none", "light", "moderate")
LOGICS = ("envelope", "fixed_turn", "constant_bearing")
RATE_AUTOPILOT_MODELS = ("host_uav",)  # JSBSim models with the rate autopilot (the c172p holds lines only)


class ScenarioError(SAAStudyError, ValueError):
    """A scenario file that cannot be flown; the message names the file, the field and what is allowed."""


@dataclass(frozen=True)
class Range:
    low: float
    high: float

    def check(self, where: str, name: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{where}: {name} must be a number, got {value!r}")
        v = float(value)
        if not (math.isfinite(v) and self.low <= v <= self.high):
            allowed = f"{self.low:g} <= {name} <= {self.high:g}"
            raise ScenarioError(f"{where}: {name} = {value!r} is out of range; allowed {allowed}")
        return v


@dataclass(frozen=True)
class Atmosphere:
    """Steady wind (the air mass's velocity, NED, m/s: ``wind_ned_m_s[0] > 0`` blows towards north) and turbulence."""

    wind_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence: str = "none"  # "none" | "light" | "moderate" (JSBSim's MIL-F-8785C Dryden model)

    @property
    def windy(self) -> bool:
        return any(w != 0.0 for w in self.wind_ned_m_s)

    @property
    def calm(self) -> bool:
        return not self.windy and self.turbulence == "none"


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    duration_s: float
    dynamics: str
    physics_rate_hz: float
    seed: int
    origin_lat_deg: float
    origin_lon_deg: float
    origin_height_m: float
    host: AircraftInit
    intruder: AircraftInit
    intruder_span_m: float
    intruder_behaviour: str
    saa_enabled: bool
    saa: SAAParams
    sensor: SensorParams
    turn_mode: str
    airspeed_hold: bool
    rejoin_tolerance_m: float = 10.0  # "back on the planned path" when within this distance of it
    notes: dict[str, str] = field(default_factory=dict)
    # Stress options (docs/stress-options.md); the defaults are the paper's assumptions.
    intruder_maneuver: IntruderManeuver = field(default_factory=IntruderManeuver)
    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    logic: str = "envelope"  # saa_core.logic.make_logic name; "envelope" is the paper's method
    roll_compensation: bool = False  # de-rotate detections and own state into a level-wings frame
    range_oracle: bool = False  # hand the SAA the true range instead of d_min (an upper bound of range knowledge)

    def with_saa(self, enabled: bool) -> Scenario:
        return dataclasses.replace(self, saa_enabled=enabled)


_SCENARIO_FIELDS = {
    "duration_s": Range(1.0, 3600.0),
    "physics_rate_hz": Range(30.0, 1000.0),
    "seed": Range(0, 2**32 - 1),
}
_ORIGIN_FIELDS = {
    "latitude_deg": Range(-85.0, 85.0),
    "longitude_deg": Range(-180.0, 180.0),
    "height_m": Range(-400.0, 8000.0),
}
_AIRCRAFT_FIELDS = {
    "north_m": Range(-1e5, 1e5),
    "east_m": Range(-1e5, 1e5),
    "altitude_m": Range(30.0, 6000.0),
    "heading_deg": Range(-360.0, 360.0),
    "flight_path_deg": Range(-20.0, 20.0),
    "airspeed_m_s": Range(10.0, 80.0),
}
# Stress-option ranges (SI, or the unit in the name); shared with the study arms (study.mc.arms).
MANEUVER_FIELDS = {
    "turn_rate_deg_s": Range(-30.0, 30.0),
    "vertical_rate_m_s": Range(-10.0, 10.0),
    "maneuver_start_s": Range(0.0, 3600.0),
    "max_turn_rate_deg_s": Range(1.0, 45.0),
}
ATMOSPHERE_FIELDS = {
    "wind_north_m_s": Range(-20.0, 20.0),
    "wind_east_m_s": Range(-20.0, 20.0),
    "wind_down_m_s": Range(-5.0, 5.0),
}
_SECTIONS = ("scenario", "origin", "host", "intruder", "saa", "sensor", "autopilot", "atmosphere")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file. Raises ``ScenarioError`` naming the file, field and allowed range."""
    path = Path(path)
    if not path.exists() and (SCENARIO_DIR / path).exists():
        path = SCENARIO_DIR / path
    if not path.exists() and (SCENARIO_DIR / f"{path}.toml").exists():
        path = SCENARIO_DIR / f"{path}.toml"
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError as exc:
        raise ScenarioError(f"{path}: no such scenario file") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    return scenario_from_mapping(data, source=str(path))


def scenario_from_mapping(data: dict[str, Any], source: str = "<mapping>") -> Scenario:
    _reject_unknown(source, "", data, _SECTIONS)
    sc = _table(data, "scenario", source)
    _reject_unknown(source, "[scenario]", sc, ("name", "description", "dynamics", *_SCENARIO_FIELDS))
    where = f"{source}: [scenario]"
    name = _string(where, "name", sc.get("name", Path(source).stem))
    dynamics = _choice(where, "dynamics", sc.get("dynamics", "jsbsim"), DYNAMICS)
    duration_s = _SCENARIO_FIELDS["duration_s"].check(where, "duration_s", _required(where, sc, "duration_s"))
    rate = _SCENARIO_FIELDS["physics_rate_hz"].check(where, "physics_rate_hz", sc.get("physics_rate_hz", 120.0))
    seed = _SCENARIO_FIELDS["seed"].check(where, "seed", sc.get("seed", 0))
    if seed != int(seed):
        raise ScenarioError(f"{where}: seed must be an integer, got {sc.get('seed')!r}")

    origin = data.get("origin", {})
    _reject_unknown(source, "[origin]", origin, tuple(_ORIGIN_FIELDS))
    ow = f"{source}: [origin]"
    lat = _ORIGIN_FIELDS["latitude_deg"].check(ow, "latitude_deg", origin.get("latitude_deg", 47.0))
    lon = _ORIGIN_FIELDS["longitude_deg"].check(ow, "longitude_deg", origin.get("longitude_deg", 8.0))
    height = _ORIGIN_FIELDS["height_m"].check(ow, "height_m", origin.get("height_m", 0.0))

    host = _aircraft(source, "host", _table(data, "host", source), extra=())
    intr_table = _table(data, "intruder", source)
    intruder = _aircraft(
        source, "intruder", intr_table, extra=("span_m", "behaviour", "pursuit_law", *MANEUVER_FIELDS)
    )
    iw = f"{source}: [intruder]"
    span_m = Range(0.1, 60.0).check(iw, "span_m", _required(iw, intr_table, "span_m"))
    behaviour = _choice(iw, "behaviour", intr_table.get("behaviour", "straight"), INTRUDER_BEHAVIOURS)
    maneuver = maneuver_from_mapping(iw, intr_table)
    atmosphere = atmosphere_from_mapping(source, data.get("atmosphere", {}))

    saa_table = dict(data.get("saa", {}))
    if not isinstance(data.get("saa", {}), dict):
        raise ScenarioError(f"{source}: [saa] must be a table")
    saa_enabled = saa_table.pop("enabled", True)
    if not isinstance(saa_enabled, bool):
        raise ScenarioError(f"{source}: [saa] enabled must be true or false, got {saa_enabled!r}")
    sw = f"{source}: [saa]"
    logic = _choice(sw, "logic", saa_table.pop("logic", "envelope"), LOGICS)
    roll_compensation = _bool(sw, "roll_compensation", saa_table.pop("roll_compensation", False))
    range_oracle = _bool(sw, "range_oracle", saa_table.pop("range_oracle", False))
    sensor = _delegate(source, "sensor", SensorParams.from_mapping, data.get("sensor", {}))
    # The SAA steps once per camera frame, so its rate is the frame rate unless the file insists otherwise.
    saa_table.setdefault("saa_rate_hz", sensor.frame_rate_hz)
    if saa_table["saa_rate_hz"] != sensor.frame_rate_hz:
        raise ScenarioError(
            f"{source}: [saa] saa_rate_hz = {saa_table['saa_rate_hz']!r} must equal [sensor] frame_rate_hz = "
            f"{sensor.frame_rate_hz!r} (one SAA update per camera frame)"
        )
    saa = _delegate(source, "saa", SAAParams.from_mapping, saa_table)

    ap = data.get("autopilot", {})
    _reject_unknown(source, "[autopilot]", ap, ("turn_mode", "airspeed_hold"))
    aw = f"{source}: [autopilot]"
    turn_mode = _choice(aw, "turn_mode", ap.get("turn_mode", "skid"), TURN_MODES)
    airspeed_hold = ap.get("airspeed_hold", True)
    if not isinstance(airspeed_hold, bool):
        raise ScenarioError(f"{aw}: airspeed_hold must be true or false, got {airspeed_hold!r}")

    scenario = Scenario(
        name=name, source=source, duration_s=duration_s, dynamics=dynamics, physics_rate_hz=rate, seed=int(seed),
        origin_lat_deg=lat, origin_lon_deg=lon, origin_height_m=height, host=host, intruder=intruder,
        intruder_span_m=span_m, intruder_behaviour=behaviour, saa_enabled=saa_enabled, saa=saa, sensor=sensor,
        turn_mode=turn_mode, airspeed_hold=airspeed_hold,
        notes={"description": str(sc.get("description", ""))},
        intruder_maneuver=maneuver, atmosphere=atmosphere, logic=logic, roll_compensation=roll_compensation,
        range_oracle=range_oracle,
    )
    check_flyable(scenario)
    return scenario


def maneuver_from_mapping(where: str, table: dict[str, Any]) -> IntruderManeuver:
    """The behaviour parameters of an ``[intruder]`` table (other keys are ignored here); degrees become radians."""
    values = {k: r.check(where, k, table[k]) for k, r in MANEUVER_FIELDS.items() if k in table}
    law = _choice(where, "pursuit_law", table.get("pursuit_law", "pure"), PURSUIT_LAWS)
    return IntruderManeuver(
        turn_rate_rad_s=math.radians(values.get("turn_rate_deg_s", 0.0)),
        vertical_rate_m_s=values.get("vertical_rate_m_s", 0.0),
        maneuver_start_s=values.get("maneuver_start_s", 0.0),
        pursuit_law=law,
        max_turn_rate_rad_s=math.radians(values.get("max_turn_rate_deg_s", math.degrees(0.35))),
    )


def atmosphere_from_mapping(source: str, table: Any) -> Atmosphere:
    """An ``[atmosphere]`` table: ``wind_north_m_s``, ``wind_east_m_s``, ``wind_down_m_s``, ``turbulence``."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: [atmosphere] must be a table")
    _reject_unknown(source, "[atmosphere]", table, (*ATMOSPHERE_FIELDS, "turbulence"))
    where = f"{source}: [atmosphere]"
    wind = tuple(ATMOSPHERE_FIELDS[k].check(where, k, table.get(k, 0.0)) for k in ATMOSPHERE_FIELDS)
    turbulence = _choice(where, "turbulence", table.get("turbulence", "none"), TURBULENCE)
    return Atmosphere(wind_ned_m_s=wind, turbulence=turbulence)


def check_flyable(scenario: Scenario) -> None:
    """Raise ``ScenarioError`` (naming the source, the field and what is allowed) for a stress option the chosen
    flight model cannot fly: the kinematic reference has no turbulence and no throttle (constant airspeed); the
    c172p (no rate autopilot, a ground-line hold only) flies only the straight behaviour in steady air."""
    src = scenario.source
    if scenario.dynamics == "kinematic":
        if scenario.atmosphere.turbulence != "none":
            raise ScenarioError(
                f"{src}: [atmosphere] turbulence = {scenario.atmosphere.turbulence!r} is not modelled by the "
                'kinematic reference; allowed "none" (or [scenario] dynamics = "jsbsim")'
            )
        if not scenario.airspeed_hold:
            raise ScenarioError(
                f"{src}: [autopilot] airspeed_hold = false needs a throttle; the kinematic reference flies at "
                'constant airspeed; allowed true (or [scenario] dynamics = "jsbsim")'
            )
        return
    if scenario.intruder.aircraft not in RATE_AUTOPILOT_MODELS:
        if scenario.intruder_behaviour != "straight":
            raise ScenarioError(
                f"{src}: [intruder] behaviour = {scenario.intruder_behaviour!r} needs a rate autopilot, which "
                f"intruder aircraft {scenario.intruder.aircraft!r} lacks; allowed \"straight\" (or aircraft one of "
                f"{', '.join(RATE_AUTOPILOT_MODELS)})"
            )
        if scenario.atmosphere.windy:
            raise ScenarioError(
                f"{src}: [atmosphere] wind_*_m_s = {scenario.atmosphere.wind_ned_m_s} needs an intruder that follows "
                f"its line in the air mass; intruder aircraft {scenario.intruder.aircraft!r} holds a ground line; "
                f"allowed 0 (or aircraft one of {', '.join(RATE_AUTOPILOT_MODELS)})"
            )


def _aircraft(source: str, section: str, table: dict[str, Any], extra: tuple[str, ...]) -> AircraftInit:
    where = f"{source}: [{section}]"
    _reject_unknown(source, f"[{section}]", table, ("aircraft", *_AIRCRAFT_FIELDS, *extra))
    values = {k: r.check(where, k, _required(where, table, k)) for k, r in _AIRCRAFT_FIELDS.items()}
    return AircraftInit(
        aircraft=_string(where, "aircraft", _required(where, table, "aircraft")),
        position_ned_m=(values["north_m"], values["east_m"], -values["altitude_m"]),
        heading_rad=math.radians(values["heading_deg"]),
        flight_path_rad=math.radians(values["flight_path_deg"]),
        airspeed_m_s=values["airspeed_m_s"],
    )


def _delegate(source: str, section: str, build, table: dict[str, Any]):
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: [{section}] must be a table")
    try:
        return build(table)
    except ValueError as exc:
        raise ScenarioError(f"{source}: [{section}] {exc}") from exc


def _table(data: dict[str, Any], name: str, source: str) -> dict[str, Any]:
    table = data.get(name)
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: missing table [{name}]")
    return table


def _required(where: str, table: dict[str, Any], key: str) -> Any:
    if key not in table:
        raise ScenarioError(f"{where}: missing field {key}")
    return table[key]


def _reject_unknown(source: str, where: str, table: dict[str, Any], allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        place = f"{source}: {where}".rstrip(": ")
        raise ScenarioError(f"{place}: unknown field(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")


def _string(where: str, name: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{where}: {name} must be a non-empty string, got {value!r}")
    return value


def _bool(where: str, name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(f"{where}: {name} must be true or false, got {value!r}")
    return value


def _choice(where: str, name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ScenarioError(f"{where}: {name} = {value!r} is not allowed; choose one of {', '.join(allowed)}")
    return value
