"""The scenario schema: every field a scenario can set, its kind, its allowed values and its default, written once.

A scenario comes from a TOML file (``study.encounter.scenario.load_scenario``), from a study arm's dotted overrides
(``study.mc.flight``, checked by ``study.mc.arms``) or from the paper's reference set-up
(``study.encounter.reference``); all three go through ``study.encounter.scenario.build_scenario``, which reads the
tables below. Choices become enums here, at the boundary; nothing further in reads a choice as a string.

``[saa]`` and ``[sensor]`` hold the fields of ``SAAParams`` and ``SensorParams``, which check their own ranges
(``Param``); ``[saa]`` also holds three pipeline choices that are not SAA parameters (logic, roll_compensation,
range_oracle). ``logic`` names a shipped logic or a user's plug-in (``study.encounter.logics``), whose declared
parameters a scenario sets in ``[logic]`` (a study arm: ``logic.NAME``). The SAA frame rate has one owner,
``[sensor] frame_rate_hz`` (one SAA update per camera frame): ``saa_rate_hz`` follows it and may only be written
equal to it.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Any

from saa_core.params import AFTER_END, SAAParams
from study.checks import is_real, real_in
from study.encounter.intruder import Behaviour, PursuitLaw
from study.errors import SAAStudyError
from study.world.flight.autopilot import TurnMode
from study.world.flight.vehicle import FlightModel
from study.world.sensing.sensor_params import PRESETS, SensorParams


class ScenarioError(SAAStudyError, ValueError):
    """A scenario that cannot be flown; the message names the source, the field and what is allowed."""


class Logic(enum.StrEnum):
    """The shipped onboard avoidance logics (``[saa] logic``): the paper's method, the baselines and variants of
    ``saa_core.logic``; any other name is a plug-in (``study.encounter.logics``)."""

    ENVELOPE = "envelope"
    FIXED_TURN = "fixed_turn"
    CONSTANT_BEARING = "constant_bearing"
    # Variants that attack the method's measured failure causes (saa_core.variants, docs/method-variants.md).
    ENVELOPE_MEMORY = "envelope_memory"
    ENVELOPE_WAIT = "envelope_wait"
    ENVELOPE_HYSTERESIS = "envelope_hysteresis"
    ENVELOPE_HORIZONTAL = "envelope_horizontal"
    ENVELOPE_COMBINED = "envelope_combined"
    ENVELOPE_LOOMING = "envelope_looming"
    # The ceiling: knows the intruder's true position and velocity (saa_core.oracle), not a vision logic.
    ORACLE_TURN = "oracle_turn"


class Turbulence(enum.StrEnum):
    """JSBSim's MIL-F-8785C Dryden turbulence level (``[atmosphere] turbulence``)."""

    NONE = "none"
    LIGHT = "light"
    MODERATE = "moderate"


REQUIRED = object()  # default of a field that must be given


@dataclass(frozen=True)
class Number:
    """A finite real in ``[low, high]`` (an integer with ``integer``)."""

    low: float
    high: float
    default: Any = REQUIRED
    integer: bool = False

    @property
    def allowed(self) -> str:
        return f"{'an integer' if self.integer else 'a number'} in {self.low:g} .. {self.high:g}"

    def parse(self, where: str, name: str, value: Any) -> float:
        v = real_in(f"{where}: {name}", value, self.low, self.high, error=ScenarioError)
        if self.integer and v != int(v):
            raise ScenarioError(f"{where}: {name} must be an integer, got {value!r}")
        return v


@dataclass(frozen=True)
class Choice:
    """One member of a string enum; the file spells it by value."""

    enum: type[enum.StrEnum]
    default: Any = REQUIRED

    @property
    def allowed(self) -> str:
        return "one of " + ", ".join(self.enum)

    def parse(self, where: str, name: str, value: Any) -> enum.StrEnum:
        if not isinstance(value, str) or value not in tuple(self.enum):
            raise ScenarioError(f"{where}: {name} = {value!r} is not allowed; choose one of {', '.join(self.enum)}")
        return self.enum(value)


@dataclass(frozen=True)
class Flag:
    default: Any = REQUIRED
    allowed: str = "true or false"

    def parse(self, where: str, name: str, value: Any) -> bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: {name} must be true or false, got {value!r}")
        return value


@dataclass(frozen=True)
class Text:
    default: Any = REQUIRED
    allowed: str = "a non-empty string"
    may_be_empty: bool = False

    def parse(self, where: str, name: str, value: Any) -> str:
        if self.may_be_empty:
            return str(value)
        if not isinstance(value, str) or not value:
            raise ScenarioError(f"{where}: {name} must be a non-empty string, got {value!r}")
        return value


@dataclass(frozen=True)
class LogicName:
    """``[saa] logic``: a shipped ``Logic``, an entry point of group ``saa.logics`` or ``package.module:Class``."""

    default: Any = REQUIRED
    allowed: str = "one of " + ", ".join(Logic) + ", an entry point of group saa.logics, or package.module:Class"

    def parse(self, where: str, name: str, value: Any):
        from study.encounter.logics import resolve_logic  # a plug-in is imported only when one is named

        return resolve_logic(f"{where}: {name}", value)


@dataclass(frozen=True)
class LogicOption:
    """One ``[logic]`` parameter: a plain value here; the logic's own declared schema checks it when the
    scenario is built (``study.encounter.logics.logic_options``)."""

    default: Any = REQUIRED
    allowed: str = "a parameter the logic declares (true/false, a number or a string)"

    def parse(self, where: str, name: str, value: Any) -> Any:
        if not isinstance(value, bool | int | float | str):
            raise ScenarioError(f"{where}: {name} = {value!r} is not allowed; it must be {self.allowed}")
        return value


@dataclass(frozen=True)
class Param:
    """A field of a parameter class (``SAAParams``, ``SensorParams``): the type is checked here, the range by the
    class, built with this one field changed (cross-field rules wait until the whole table is built)."""

    cls: type
    field: str
    kind: str  # "bool" | "int" | "real" | "text" | "choice"
    choices: tuple[str, ...] = ()

    @property
    def allowed(self) -> str:
        return {"bool": "true or false", "int": "an integer", "real": "a number", "text": "a string"}.get(
            self.kind, "one of " + ", ".join(self.choices)
        )

    def parse(self, where: str, name: str, value: Any) -> Any:
        ok = {
            "bool": isinstance(value, bool),
            "int": isinstance(value, int) and not isinstance(value, bool),
            "real": is_real(value),
            "text": isinstance(value, str),
            "choice": value in self.choices,
        }[self.kind]
        if not ok:
            raise ScenarioError(f"{where}: {name} = {value!r} is not allowed; it must be {self.allowed}")
        try:
            _build_params(self.cls, {self.field: value})
        except (TypeError, ValueError) as exc:
            if str(exc).startswith(self.field):  # this field's own range (not a rule linking it to another)
                raise ScenarioError(f"{where}: {name} = {value!r} is not allowed: {exc}") from None
        if self.kind == "real":
            return float(value)
        return value


@dataclass(frozen=True)
class Points:
    """A list of [north_m, east_m, down_m] points (m, local NED), each coordinate a ``Number`` of ``coordinate``
    and each ``down_m`` also one of ``down``; ``default`` (none) when the list is empty."""

    coordinate: Number
    down: Number
    default: Any = ()

    @property
    def allowed(self) -> str:
        return (
            f"a list of [north_m, east_m, down_m] points, each in {self.coordinate.low:g} .. "
            f"{self.coordinate.high:g}, down_m in {self.down.low:g} .. {self.down.high:g}"
        )

    def parse(self, where: str, name: str, value: Any) -> tuple[tuple[float, float, float], ...]:
        if value is None:
            return ()
        if not isinstance(value, list | tuple):
            raise ScenarioError(f"{where}: {name} must be {self.allowed}, got {value!r}")
        points = []
        for k, p in enumerate(value):
            if not (isinstance(p, list | tuple) and len(p) == 3):
                raise ScenarioError(f"{where}: {name}[{k}] = {p!r}; allowed [north_m, east_m, down_m]")
            point = tuple(
                self.coordinate.parse(where, f"{name}[{k}] {axis}", x)
                for axis, x in zip(("north_m", "east_m", "down_m"), p, strict=True)
            )
            self.down.parse(where, f"{name}[{k}] down_m", point[2])
            points.append(point)
        return tuple(points)


def _build_params(cls: type, table: dict[str, Any]):
    return SAAParams.from_mapping(table) if cls is SAAParams else SensorParams.from_mapping(table)


def _param_fields(cls: type) -> dict[str, Param]:
    kinds = {"bool": "bool", "int": "int", "str": "text"}  # e.g. SensorParams.profile
    return {f.name: Param(cls, f.name, kinds.get(str(f.type), "real")) for f in dataclasses.fields(cls)}


# --- the tables of a scenario -------------------------------------------------------------------------------------

SCENARIO = {
    "name": Text(default=None),  # None: the file's stem
    "description": Text(default="", may_be_empty=True),
    "dynamics": Choice(FlightModel, FlightModel.JSBSIM),
    "duration_s": Number(1.0, 3600.0),
    "physics_rate_hz": Number(30.0, 1000.0, 120.0),
    "seed": Number(0, 2**32 - 1, 0, integer=True),
}
ORIGIN = {
    "latitude_deg": Number(-85.0, 85.0, 47.0),
    "longitude_deg": Number(-180.0, 180.0, 8.0),
    "height_m": Number(-400.0, 8000.0, 0.0),
}
AIRCRAFT = {
    "aircraft": Text(),
    "north_m": Number(-1e5, 1e5),
    "east_m": Number(-1e5, 1e5),
    "altitude_m": Number(30.0, 6000.0),
    "heading_deg": Number(-360.0, 360.0),
    "flight_path_deg": Number(-20.0, 20.0),
    "airspeed_m_s": Number(10.0, 80.0),
}
# The host's planned path (study.world.flight.guidance.RouteFollower): the waypoints after its start, at an altitude it
# may start at; () is the straight line it starts on. Consecutive points (the start first) are checked by ``route``.
HOST = {
    **AIRCRAFT,
    "waypoints_ned_m": Points(AIRCRAFT["north_m"], Number(-AIRCRAFT["altitude_m"].high, -AIRCRAFT["altitude_m"].low)),
}
MIN_LEG_M = 1.0  # consecutive route points closer than this have no direction to fly
# The intruder's behaviour and its parameters (study.encounter.intruder); degrees become radians in the builder.
INTRUDER = {
    "span_m": Number(0.1, 60.0, None),  # None: the wing span of the intruder's aircraft model
    "behaviour": Choice(Behaviour, Behaviour.STRAIGHT),
    "pursuit_law": Choice(PursuitLaw, PursuitLaw.PURE),
    "turn_rate_deg_s": Number(-30.0, 30.0, 0.0),
    "vertical_rate_m_s": Number(-10.0, 10.0, 0.0),
    "maneuver_start_s": Number(0.0, 3600.0, 0.0),
    "max_turn_rate_deg_s": Number(1.0, 45.0, math.degrees(0.35)),
}
ATMOSPHERE = {
    "wind_north_m_s": Number(-20.0, 20.0, 0.0),
    "wind_east_m_s": Number(-20.0, 20.0, 0.0),
    "wind_down_m_s": Number(-5.0, 5.0, 0.0),
    "turbulence": Choice(Turbulence, Turbulence.NONE),
}
AUTOPILOT = {
    "turn_mode": Choice(TurnMode, TurnMode.SKID),
    "airspeed_hold": Flag(True),
}
# [saa]: the onboard pipeline's choices, then every SAAParams field.
PIPELINE = {
    "logic": LogicName(Logic.ENVELOPE),
    "roll_compensation": Flag(False),  # de-rotate detections and own state into a level-wings frame
    "range_oracle": Flag(False),  # hand the SAA the true range instead of d_min (an upper bound of range knowledge)
}
SAA = {
    "enabled": Flag(True),
    **PIPELINE,
    **_param_fields(SAAParams),
    "after_end": Param(SAAParams, "after_end", "choice", AFTER_END),
}  # saa_core.readings
SENSOR = {
    **_param_fields(SensorParams),
    "hfov_deg": Param(SensorParams, "hfov_deg", "real"),
    "vfov_deg": Param(SensorParams, "vfov_deg", "real"),
    "preset": Param(SensorParams, "preset", "choice", PRESETS),
}
TABLES = {
    "scenario": SCENARIO,
    "origin": ORIGIN,
    "host": HOST,
    "intruder": {**AIRCRAFT, **INTRUDER},
    "saa": SAA,
    "sensor": SENSOR,
    "autopilot": AUTOPILOT,
    "atmosphere": ATMOSPHERE,
    "logic": {},  # a plug-in's declared parameters (any name; checked by the logic's schema)
}
LOGIC_OPTION = LogicOption()
# What a study arm may override (``group.field``): the options of a scenario, not where its aircraft start, not
# the SAA switch (an arm's saa_enabled) and not saa_rate_hz, which follows sensor.frame_rate_hz.
OPTION_GROUPS = {
    "saa": {k: v for k, v in SAA.items() if k not in ("enabled", "saa_rate_hz")},
    "sensor": SENSOR,
    "autopilot": AUTOPILOT,
    "intruder": INTRUDER,
    "atmosphere": ATMOSPHERE,
    "logic": {},  # logic.NAME: any parameter the arm's logic declares
}
NOT_OVERRIDABLE = {
    "intruder.span_m": "the intruder's span is its aircraft model's",
    "saa.saa_rate_hz": "the SAA steps once per camera frame: set sensor.frame_rate_hz instead",
    "saa.enabled": "use the arm's saa_enabled",
}


def option_names() -> list[str]:
    """Every ``group.field`` a study arm may override."""
    return [
        f"{group}.{name}"
        for group, spec in OPTION_GROUPS.items()
        for name in spec
        if f"{group}.{name}" not in NOT_OVERRIDABLE
    ] + ["logic.NAME"]


def check_option(where: str, name: str, value: Any) -> Any:
    """One dotted option (``"saa.r0_rad"``) checked against the schema; raises ``ScenarioError`` naming ``where``."""
    if name in NOT_OVERRIDABLE:
        raise ScenarioError(f"{where}: {name} cannot be set by a study arm; {NOT_OVERRIDABLE[name]}")
    group, _, key = name.partition(".")
    if group == "logic" and key.isidentifier():
        return LOGIC_OPTION.parse(where, name, value)
    spec = OPTION_GROUPS.get(group, {}).get(key)
    if spec is None:
        raise ScenarioError(f"{where}: unknown parameter {name!r}; allowed: {', '.join(option_names())}")
    return spec.parse(where, name, value)


def read(where: str, table: dict[str, Any], spec: dict[str, Any], names=None) -> dict[str, Any]:
    """The fields ``names`` (default all) of ``spec`` read from ``table``, parsed, with their defaults; a missing
    required field is an error naming it. ``Param`` fields are left to their class."""
    out: dict[str, Any] = {}
    for name in spec if names is None else names:
        field = spec[name]
        if isinstance(field, Param):
            continue
        if name in table:
            out[name] = field.parse(where, name, table[name])
        elif field.default is REQUIRED:
            raise ScenarioError(f"{where}: missing field {name}")
        else:
            out[name] = field.default
    return out


def route(where: str, start_ned_m, value: Any) -> tuple[tuple[float, float, float], ...]:
    """``[host] waypoints_ned_m`` read against ``HOST``, each point at least ``MIN_LEG_M`` from the one before it
    (the host's start ``start_ned_m`` first)."""
    points = HOST["waypoints_ned_m"].parse(where, "waypoints_ned_m", value)
    previous = tuple(start_ned_m)
    for k, point in enumerate(points):
        if math.dist(point, previous) < MIN_LEG_M:
            raise ScenarioError(
                f"{where}: waypoints_ned_m[{k}] = {list(point)!r} is within {MIN_LEG_M:g} m of the "
                "point before it (the host start first); allowed distinct consecutive points"
            )
        previous = point
    return points


def reject_unknown(where: str, table: dict[str, Any], allowed) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
