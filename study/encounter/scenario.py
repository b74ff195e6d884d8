"""Encounter scenarios: the ``Scenario`` record, its one builder, and the TOML loader.

A scenario names two aircraft initial states, the SAA parameters, the camera sensor, the autopilot mode and the
stress options (``docs/stress-options.md``): the intruder's behaviour (``[intruder]``), the atmosphere (steady
wind, turbulence) and three onboard-pipeline choices read from ``[saa]`` (``logic``, ``roll_compensation``,
``range_oracle``); ``logic`` may name a user's plug-in, whose declared parameters ``[logic]`` sets
(``study.encounter.logics``). Every field, its allowed values and its default are in ``study.encounter.schema``.

``build_scenario`` is the one way to make a ``Scenario``: the loader (a TOML file), the Monte Carlo
(``study.mc.flight``, a study arm) and the paper's reference set-up (``study.encounter.reference``) all call it.
``check_flyable`` rejects what the chosen flight model cannot fly (the rules of ``study.encounter.flyable``, which
a study file's arms are checked against too); the builder and the engine both call it.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from saa_core.params import SAAParams
from study.encounter import flyable, logics, schema
from study.encounter.clock import FrameRateError, check_frame_rate
from study.encounter.intruder import Behaviour, IntruderManeuver
from study.encounter.schema import Logic, ScenarioError, Turbulence
from study.world.flight.aircraft_registry import UnknownAircraft, check_aircraft
from study.world.flight.autopilot import TurnMode
from study.world.flight.trim_envelope import TrimEnvelopeError, check_trimmable
from study.world.flight.vehicle import AircraftInit, FlightModel, wing_span_m
from study.world.sensing.sensor import SensorParams

__all__ = [
    "Atmosphere",
    "Scenario",
    "ScenarioError",
    "build_scenario",
    "check_flyable",
    "load_scenario",
    "scenario_from_mapping",
]

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
OPTION_GROUPS = ("saa", "sensor", "autopilot", "intruder", "atmosphere", "logic")


@dataclass(frozen=True)
class Atmosphere:
    """Steady wind (the air mass's velocity, NED, m/s: ``wind_ned_m_s[0] > 0`` blows towards north) and turbulence."""

    wind_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence: Turbulence = Turbulence.NONE  # JSBSim's MIL-F-8785C Dryden model

    def __post_init__(self) -> None:
        object.__setattr__(self, "turbulence", Turbulence(self.turbulence))

    @property
    def windy(self) -> bool:
        return any(w != 0.0 for w in self.wind_ned_m_s)

    @property
    def calm(self) -> bool:
        return not self.windy and self.turbulence is Turbulence.NONE


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    duration_s: float
    dynamics: FlightModel
    physics_rate_hz: float
    seed: int
    origin_lat_deg: float
    origin_lon_deg: float
    origin_height_m: float
    host: AircraftInit
    intruder: AircraftInit
    intruder_span_m: float
    intruder_behaviour: Behaviour
    saa_enabled: bool
    saa: SAAParams
    sensor: SensorParams
    turn_mode: TurnMode
    airspeed_hold: bool
    rejoin_tolerance_m: float = 10.0  # "back on the planned path" when within this distance of it
    notes: dict[str, str] = field(default_factory=dict)
    # Stress options (docs/stress-options.md); the defaults are the paper's assumptions.
    intruder_maneuver: IntruderManeuver = field(default_factory=IntruderManeuver)
    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    logic: Logic | logics.PluginLogic = Logic.ENVELOPE  # "envelope" is the paper's method; or a user's plug-in
    logic_options: dict[str, Any] = field(default_factory=dict)  # a plug-in's parameters, checked by its schema
    roll_compensation: bool = False  # de-rotate detections and own state into a level-wings frame
    range_oracle: bool = False  # hand the SAA the true range instead of d_min (an upper bound of range knowledge)
    # the host's planned path through these NED waypoints (m) after its start, segment by segment; () = the
    # straight line it starts on
    host_waypoints_ned_m: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        # Choices are enums from here on, whoever built the record.
        for name, kind in (
            ("dynamics", FlightModel),
            ("intruder_behaviour", Behaviour),
            ("turn_mode", TurnMode),
        ):
            object.__setattr__(self, name, kind(getattr(self, name)))
        object.__setattr__(self, "logic", logics.resolve_logic(f"{self.source}: [saa]: logic", self.logic))
        # One owner of the SAA rate: the camera's frame rate (one supervisor step per frame).
        if self.saa.saa_rate_hz != self.sensor.frame_rate_hz:
            raise ScenarioError(
                f"{self.source}: [saa] saa_rate_hz = {self.saa.saa_rate_hz!r} must equal [sensor] frame_rate_hz = "
                f"{self.sensor.frame_rate_hz!r} (one SAA update per camera frame)"
            )

    def with_saa(self, enabled: bool) -> Scenario:
        return dataclasses.replace(self, saa_enabled=enabled)


def _option_tables(source: str, options: Mapping[str, Mapping[str, Any]]) -> dict[str, dict]:
    """Every option table of ``OPTION_GROUPS``, checked (a missing one empty); an unknown table is refused."""
    unknown = sorted(set(options) - set(OPTION_GROUPS))
    if unknown:
        raise ScenarioError(f"{source}: unknown option table(s) {', '.join(unknown)}")
    return {group: _option_table(source, group, options.get(group, {})) for group in OPTION_GROUPS}


def build_scenario(
    source: str,
    *,
    name: str,
    host: AircraftInit,
    intruder: AircraftInit,
    duration_s: float,
    options: Mapping[str, Mapping[str, Any]],
    dynamics: FlightModel = FlightModel.JSBSIM,
    physics_rate_hz: float = 120.0,
    seed: int = 0,
    origin: tuple[float, float, float] = (47.0, 8.0, 0.0),
    rejoin_tolerance_m: float = 10.0,
    description: str = "",
    host_waypoints_ned_m=(),
) -> Scenario:
    """The one builder of a ``Scenario``. ``options`` holds the option tables of ``study.encounter.schema`` as a
    file writes them (``{"saa": {...}, "sensor": {...}, "autopilot": {...}, "intruder": {...}, "atmosphere":
    {...}}``, any of them missing); they are checked against the schema, their choices become enums, and every
    error is a ``ScenarioError`` naming ``source``, the table and the field. ``origin``: latitude (deg), longitude
    (deg), height (m)."""
    tables = _option_tables(source, options)
    behaviour, maneuver, span_m = _intruder_options(source, tables["intruder"], intruder)
    pipeline, saa, sensor = _onboard_options(source, tables["saa"], tables["sensor"])
    logic_options = logics.logic_options(source, pipeline["logic"], tables["logic"])
    autopilot = _read_table(source, "autopilot", tables["autopilot"], schema.AUTOPILOT)
    scenario = Scenario(
        name=name,
        source=source,
        duration_s=float(duration_s),
        dynamics=dynamics,
        physics_rate_hz=physics_rate_hz,
        seed=int(seed),
        origin_lat_deg=origin[0],
        origin_lon_deg=origin[1],
        origin_height_m=origin[2],
        host=host,
        intruder=intruder,
        intruder_span_m=span_m,
        intruder_behaviour=behaviour,
        saa_enabled=pipeline["enabled"],
        saa=saa,
        sensor=sensor,
        turn_mode=autopilot["turn_mode"],
        airspeed_hold=autopilot["airspeed_hold"],
        rejoin_tolerance_m=rejoin_tolerance_m,
        notes={"description": description},
        intruder_maneuver=maneuver,
        atmosphere=_atmosphere(source, tables["atmosphere"]),
        logic=pipeline["logic"],
        logic_options=logic_options,
        roll_compensation=pipeline["roll_compensation"],
        range_oracle=pipeline["range_oracle"],
        host_waypoints_ned_m=schema.route(f"{source}: [host]", host.position_ned_m, host_waypoints_ned_m),
    )
    check_flyable(scenario)
    check_clock_and_trim(scenario)
    return scenario


def check_clock_and_trim(scenario: Scenario) -> None:
    """Raise ``ScenarioError`` for a frame rate that does not divide the physics rate (``study.encounter.clock``)
    and, in JSBSim, for an aircraft started at an airspeed outside its trim envelope
    (``study.world.flight.trim_envelope``)."""
    src = scenario.source
    try:
        check_frame_rate(scenario.physics_rate_hz, scenario.sensor.frame_rate_hz, f"{src}: [sensor]")
        if scenario.dynamics is FlightModel.JSBSIM:  # the kinematic reference flies any speed
            for section, init in (("host", scenario.host), ("intruder", scenario.intruder)):
                altitude_m = -init.position_ned_m[2]
                check_trimmable(init.aircraft, (init.airspeed_m_s,) * 2, (altitude_m,) * 2, f"{src}: [{section}]")
    except (FrameRateError, TrimEnvelopeError) as exc:
        raise ScenarioError(str(exc)) from None


def _read_table(source: str, group: str, table: dict[str, Any], spec: dict[str, Any]) -> dict[str, Any]:
    where = f"{source}: [{group}]"
    schema.reject_unknown(where, table, tuple(spec))
    return schema.read(where, table, spec)


def _intruder_options(source: str, table: dict[str, Any], intruder: AircraftInit):
    """The intruder's behaviour, its manoeuvre parameters (degrees become radians) and its span."""
    values = _read_table(source, "intruder", table, schema.INTRUDER)
    maneuver = IntruderManeuver(
        turn_rate_rad_s=math.radians(values["turn_rate_deg_s"]),
        vertical_rate_m_s=values["vertical_rate_m_s"],
        maneuver_start_s=values["maneuver_start_s"],
        pursuit_law=values["pursuit_law"],
        max_turn_rate_rad_s=math.radians(values["max_turn_rate_deg_s"]),
    )
    span_m = values["span_m"] if values["span_m"] is not None else wing_span_m(intruder.aircraft)
    return values["behaviour"], maneuver, span_m


def _atmosphere(source: str, table: dict[str, Any]) -> Atmosphere:
    air = _read_table(source, "atmosphere", table, schema.ATMOSPHERE)
    wind = (air["wind_north_m_s"], air["wind_east_m_s"], air["wind_down_m_s"])
    return Atmosphere(wind_ned_m_s=wind, turbulence=air["turbulence"])


def _onboard_options(source: str, saa_table: dict[str, Any], sensor_table: dict[str, Any]):
    """The pipeline choices of [saa], the SAA parameters and the camera. The SAA rate follows the frame rate (one
    update per camera frame); a file may write it only equal (``Scenario`` refuses anything else)."""
    saa_table = dict(saa_table)
    pipeline = schema.read(f"{source}: [saa]", saa_table, schema.SAA, ("enabled", *schema.PIPELINE))
    for key in ("enabled", *schema.PIPELINE):
        saa_table.pop(key, None)
    sensor = _delegate(source, "sensor", SensorParams.from_mapping, sensor_table)
    saa_table.setdefault("saa_rate_hz", sensor.frame_rate_hz)
    return pipeline, _delegate(source, "saa", SAAParams.from_mapping, saa_table), sensor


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
    """A scenario from the parsed TOML of a scenario file (``study/scenarios/``)."""
    schema.reject_unknown(source, data, tuple(schema.TABLES))
    sc = _table(data, "scenario", source)
    where = f"{source}: [scenario]"
    schema.reject_unknown(where, sc, tuple(schema.SCENARIO))
    head = schema.read(where, sc, schema.SCENARIO)
    origin_table = _option_table(source, "origin", data.get("origin", {}))
    schema.reject_unknown(f"{source}: [origin]", origin_table, tuple(schema.ORIGIN))
    origin = schema.read(f"{source}: [origin]", origin_table, schema.ORIGIN)
    host_table = _table(data, "host", source)
    host = _aircraft(source, "host", host_table, schema.TABLES["host"])
    intr_table = _table(data, "intruder", source)
    intruder = _aircraft(source, "intruder", intr_table, schema.TABLES["intruder"])
    if "span_m" not in intr_table:  # a file names the span it flies (the builder's default is for studies)
        raise ScenarioError(f"{source}: [intruder]: missing field span_m")
    options = {group: data.get(group, {}) for group in OPTION_GROUPS}
    options["intruder"] = {k: v for k, v in intr_table.items() if k in schema.INTRUDER}
    return build_scenario(
        source,
        name=head["name"] or Path(source).stem,
        host=host,
        intruder=intruder,
        duration_s=head["duration_s"],
        options=options,
        dynamics=head["dynamics"],
        physics_rate_hz=head["physics_rate_hz"],
        seed=int(head["seed"]),
        origin=(origin["latitude_deg"], origin["longitude_deg"], origin["height_m"]),
        description=str(sc.get("description", "")),
        host_waypoints_ned_m=host_table.get("waypoints_ned_m", ()),
    )


def check_flyable(scenario: Scenario) -> None:
    """Raise ``ScenarioError`` (naming the source, the option and what is allowed) for an option the chosen flight
    model cannot fly (the rules of ``study.encounter.flyable``: the kinematic reference has no turbulence, throttle
    or bank; an intruder without the rate autopilot flies straight in calm air only)."""
    wind = scenario.atmosphere.wind_ned_m_s
    options = {
        "atmosphere.turbulence": scenario.atmosphere.turbulence,
        "autopilot.airspeed_hold": scenario.airspeed_hold,
        "autopilot.turn_mode": scenario.turn_mode,
        "intruder.behaviour": scenario.intruder_behaviour,
        **dict(zip(flyable.WIND_OPTIONS, wind, strict=True)),
    }
    problem = flyable.problem(scenario.dynamics, scenario.intruder.aircraft, options)
    if problem:
        raise ScenarioError(f"{scenario.source}: {problem}")


def _aircraft(source: str, section: str, table: dict[str, Any], spec: dict[str, Any]) -> AircraftInit:
    """The aircraft fields of a [host] or [intruder] table (``spec``: all the fields that table may hold)."""
    where = f"{source}: [{section}]"
    schema.reject_unknown(where, table, tuple(spec))
    values = schema.read(where, table, schema.AIRCRAFT)
    try:
        aircraft = check_aircraft(values["aircraft"], f"{where} aircraft")
    except UnknownAircraft as exc:
        raise ScenarioError(str(exc)) from None
    return AircraftInit(
        aircraft=aircraft,
        position_ned_m=(values["north_m"], values["east_m"], -values["altitude_m"]),
        heading_rad=math.radians(values["heading_deg"]),
        flight_path_rad=math.radians(values["flight_path_deg"]),
        airspeed_m_s=values["airspeed_m_s"],
    )


def _option_table(source: str, group: str, table: Any) -> dict[str, Any]:
    if not isinstance(table, Mapping):
        raise ScenarioError(f"{source}: [{group}] must be a table")
    return dict(table)


def _delegate(source: str, section: str, build, table: dict[str, Any]):
    try:
        return build(table)
    except ValueError as exc:
        raise ScenarioError(f"{source}: [{section}] {exc}") from exc


def _table(data: dict[str, Any], name: str, source: str) -> dict[str, Any]:
    table = data.get(name)
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: missing table [{name}]")
    return table
