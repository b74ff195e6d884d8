"""What each flight model can fly, written once: the options it cannot represent and the value it needs instead.

A rule names a scenario option (``group.field``, as ``study.encounter.schema.option_names`` and a study arm's
overrides spell it) and the one value the flight model flies. ``problem`` checks a set of option values: a built
scenario's (``study.encounter.scenario.check_flyable``, called by the builder and the engine) or a study arm's
overrides before the first run (``study.mc.studyfile``), so both refuse an arm with the same message.

- The kinematic reference (a point mass: zero roll, rates flown exactly, constant airspeed) has no turbulence, no
  throttle and no bank.
- In JSBSim an intruder without the rate autopilot (the c172p: a ground-line hold only) flies only the straight
  behaviour, and only in steady calm air (its hold follows a line over the ground, not in the air mass).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from study.encounter.intruder import Behaviour
from study.encounter.schema import Turbulence
from study.world.flight.autopilot import TurnMode
from study.world.flight.vehicle import FlightModel

RATE_AUTOPILOT_MODELS = ("host_uav",)  # JSBSim models with the rate autopilot (the c172p holds lines only)
WIND_OPTIONS = ("atmosphere.wind_north_m_s", "atmosphere.wind_east_m_s", "atmosphere.wind_down_m_s")


@dataclass(frozen=True)
class Rule:
    option: str  # "group.field"
    needs: Any  # the only value the flight model flies (the option's default)
    why: str  # what the other values need, and what lacks it; {aircraft}: the intruder's model


# where each fix is written: a scenario file's table, then a study file's
_TO_JSBSIM = 'or [scenario] / [flight] dynamics = "jsbsim"'
KINEMATIC = (
    Rule("atmosphere.turbulence", Turbulence.NONE, "is not modelled by the kinematic reference"),
    Rule("autopilot.airspeed_hold", True, "needs a throttle; the kinematic reference flies at constant airspeed"),
    Rule("autopilot.turn_mode", TurnMode.SKID, "needs a bank angle; the kinematic reference flies at zero roll"),
)
LINE_HOLD_INTRUDER = (
    Rule(
        "intruder.behaviour", Behaviour.STRAIGHT, "needs a rate autopilot, which intruder aircraft {aircraft!r} lacks"
    ),
    *(
        Rule(
            name,
            0.0,
            "needs an intruder with the rate autopilot, which follows its line in the air mass; intruder "
            "aircraft {aircraft!r} holds a ground line",
        )
        for name in WIND_OPTIONS
    ),
)


def problem(dynamics: FlightModel, intruder_aircraft: str | None, options: Mapping[str, Any]) -> str | None:
    """The first rule ``options`` (``group.field`` -> value; a missing option has its default, which every flight
    model flies) break under ``dynamics`` with this intruder model (JSBSim only; None for the kinematic reference),
    as one message naming the option, the value and what is allowed; None if it can be flown."""
    if FlightModel(dynamics) is FlightModel.KINEMATIC:
        rules, fix = KINEMATIC, _TO_JSBSIM
    elif intruder_aircraft not in RATE_AUTOPILOT_MODELS:
        rules, fix = (
            LINE_HOLD_INTRUDER,
            (f"or [intruder] aircraft / [encounter] intruder_aircraft one of {', '.join(RATE_AUTOPILOT_MODELS)}"),
        )
    else:
        return None
    for rule in rules:
        value = options.get(rule.option, rule.needs)
        if value != rule.needs:
            why = rule.why.format(aircraft=intruder_aircraft)
            return f"{rule.option} = {_shown(value)} {why}; allowed {_shown(rule.needs)} ({fix})"
    return None


def _shown(value: Any) -> str:
    """A value as a file writes it (TOML)."""
    if isinstance(value, enum.Enum):
        value = value.value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, int | float):
        return f"{value:g}"
    return repr(value)
