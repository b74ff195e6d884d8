"""What every simulated aircraft offers the encounter engine, JSBSim-flown or the kinematic reference."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from study.world.flight.state import AircraftState


class FlightModel(enum.StrEnum):
    """What flies the aircraft of an encounter (``[scenario] dynamics``, a study's ``[flight] dynamics``)."""

    JSBSIM = "jsbsim"  # JSBSim 6-DOF with the rate autopilot in its XML systems
    KINEMATIC = "kinematic"  # the paper's reference: zero roll, body rates flown exactly, constant airspeed


@dataclass(frozen=True)
class AircraftInit:
    """Initial condition of one aircraft in the local NED frame (``saa_core.conventions``); calm air."""

    aircraft: str  # model name: a folder of aircraft/ ("host_uav", "c172p") or a JSBSim bundled model
    position_ned_m: tuple[float, float, float]
    heading_rad: float  # course over ground = heading in calm air, from north, positive east
    flight_path_rad: float  # climb angle, positive up
    airspeed_m_s: float

    def to_record(self) -> dict[str, Any]:
        """Plain JSON-serialisable form (a study's stored encounter record)."""
        return {
            "aircraft": self.aircraft,
            "position_ned_m": [float(x) for x in self.position_ned_m],
            "heading_rad": float(self.heading_rad),
            "flight_path_rad": float(self.flight_path_rad),
            "airspeed_m_s": float(self.airspeed_m_s),
        }

    @classmethod
    def from_record(cls, d: dict[str, Any]) -> AircraftInit:
        """The inverse of ``to_record``."""
        return cls(
            aircraft=d["aircraft"],
            position_ned_m=tuple(float(x) for x in d["position_ned_m"]),
            heading_rad=float(d["heading_rad"]),
            flight_path_rad=float(d["flight_path_rad"]),
            airspeed_m_s=float(d["airspeed_m_s"]),
        )

    def velocity_ned_m_s(self) -> np.ndarray:
        cg = np.cos(self.flight_path_rad)
        return self.airspeed_m_s * np.array(
            [cg * np.cos(self.heading_rad), cg * np.sin(self.heading_rad), -np.sin(self.flight_path_rad)]
        )


# Wing span of each model (what the camera's detection-size model sees), from aircraft/README.md.
WING_SPAN_M = {
    "host_uav": 2.8956,  # Aerosonde, Beard & McLain (2012), Appendix E
    "c172p": 11.0,  # Cessna 172P: 36 ft 1 in (JSBSim's c172p: wingspan 35.8 ft)
    "kinematic": 2.8956,  # the kinematic reference stands for a host-class UAV
}


def wing_span_m(aircraft: str) -> float:
    try:
        return WING_SPAN_M[aircraft]
    except KeyError:
        raise ValueError(f"aircraft {aircraft!r} has no known wing span; known: {', '.join(WING_SPAN_M)}") from None


class Vehicle(Protocol):
    """A flying aircraft that takes body-rate commands (held until the next call): what the encounter engine uses.

    ``time_s`` is the aircraft's clock, the one the engine reads (it keeps none of its own). ``hold_line`` flies the
    straight line the aircraft starts on until the next ``command_rates`` (the paper's straight intruder);
    ``follow_path`` flies one frame of the planned path's law (``follower`` on this frame's state in the air mass)
    and returns the rates flown: JSBSim's host_uav runs it in its XML systems, the others take it as a rate command.
    ``controls`` gives the control-surface positions for the log (empty for a model without surfaces)."""

    name: str

    @property
    def time_s(self) -> float: ...

    def state(self) -> AircraftState: ...

    def command_rates(self, pitch_rate_rad_s: float, yaw_rate_rad_s: float) -> None: ...

    def advance(self, duration_s: float) -> AircraftState: ...

    def hold_line(
        self,
        heading_rad: float,
        altitude_m: float,
        airspeed_m_s: float | None = None,
        through_ned_m: tuple[float, float, float] | None = None,
        flight_path_rad: float = 0.0,
    ) -> None: ...

    def follow_path(
        self, follower: Any, state_air: AircraftState, wind_ned_m_s=(0.0, 0.0, 0.0), frame_s: float = 0.1
    ) -> tuple[float, float]: ...  # follower: a study.world.flight.guidance.PathFollower

    def controls(self) -> dict[str, float]: ...
