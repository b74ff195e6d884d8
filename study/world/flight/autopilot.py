"""Python side of the autopilot: commands and mode switches of the in-JSBSim rate autopilot, and line holds.

The inner loops live in ``aircraft/host_uav/Systems/rate_autopilot.xml`` (60 Hz inside JSBSim's 120 Hz step,
see docs/autopilot.md);
Python writes commands at the SAA rate (10 Hz). The line holds fly intruders along a straight line: for a model
with the rate autopilot an outer loop producing rate commands; for the bundled c172p (no autopilot of its own,
used as it ships) a 10 Hz Python attitude/altitude/speed loop on its control surfaces.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from saa_core.conventions import clip, wrap_pi
from study.world.flight import properties as P
from study.world.flight.guidance import PathFollower, StraightPath
from study.world.flight.state import AircraftState


class TurnMode(enum.StrEnum):
    """How the rate autopilot turns; the value is the scenario-file spelling (``[autopilot] turn_mode``)."""

    SKID = "skid"  # the paper's assumption: wings level, yaw rate from rudder
    BANK = "bank"  # coordinated bank-to-turn: yaw-rate command -> bank angle atan(r V / g)


# The value of the autopilot's turn-mode switch (rate_autopilot.xml) for each mode.
TURN_MODE_SWITCH = {TurnMode.SKID: 0.0, TurnMode.BANK: 1.0}


class RateAutopilot:
    """Writes the autopilot's command and mode properties (SI values)."""

    def __init__(self, io: P.PropertyIO):
        self.io = io

    def disable(self) -> None:
        """Outputs pass through and integrators reset (used while JSBSim trims); commands zeroed so that a
        reset starts every PI from the same state."""
        self.io.write(P.AP_ENABLED, 0.0)
        self.command_rates(0.0, 0.0)

    def engage(self, turn_mode: TurnMode, airspeed_hold: bool, airspeed_m_s: float, trim) -> None:
        """Start from the trimmed controls (``trim``: a ``study.world.flight.aircraft.TrimPoint``)."""
        self.io.write(P.AP_THROTTLE_TRIM, trim.throttle_norm)
        self.io.write(P.AP_ELEVATOR_TRIM, trim.elevator_norm)
        self.io.write(P.AP_AILERON_TRIM, trim.aileron_norm)
        self.io.write(P.AP_RUDDER_TRIM, trim.rudder_norm)
        self.io.write(P.AP_AIRSPEED_CMD, airspeed_m_s)
        self.set_turn_mode(turn_mode)
        self.set_airspeed_hold(airspeed_hold)
        self.command_rates(0.0, 0.0)
        self.io.write(P.AP_ENABLED, 1.0)

    def command_rates(self, pitch_rate_rad_s: float, yaw_rate_rad_s: float) -> None:
        self.io.write(P.AP_PITCH_RATE_CMD, pitch_rate_rad_s)
        self.io.write(P.AP_YAW_RATE_CMD, yaw_rate_rad_s)

    def set_turn_mode(self, mode: TurnMode) -> None:
        self.io.write(P.AP_TURN_MODE, TURN_MODE_SWITCH[TurnMode(mode)])

    def set_airspeed_hold(self, enabled: bool, airspeed_m_s: float | None = None) -> None:
        if airspeed_m_s is not None:
            if not math.isfinite(airspeed_m_s):
                raise ValueError(f"non-finite airspeed command {airspeed_m_s}")
            self.io.write(P.AP_AIRSPEED_CMD, airspeed_m_s)
        self.io.write(P.AP_AIRSPEED_HOLD, 1.0 if enabled else 0.0)


@dataclass(frozen=True)
class Line:
    """A straight line through ``point_ned_m`` along ``heading_rad``, climbing at ``flight_path_rad``, flown at
    ``airspeed_m_s``; ``altitude_m`` is the line's altitude at ``point_ned_m``."""

    point_ned_m: np.ndarray
    heading_rad: float
    altitude_m: float
    airspeed_m_s: float
    flight_path_rad: float = 0.0

    def altitude_at_m(self, position_ned_m: np.ndarray) -> float:
        """The line's altitude abeam ``position_ned_m`` (along-track distance times the climb gradient)."""
        dn, de = self._offset(position_ned_m)
        along = dn * math.cos(self.heading_rad) + de * math.sin(self.heading_rad)
        return self.altitude_m + along * math.tan(self.flight_path_rad)

    def cross_track_m(self, position_ned_m: np.ndarray) -> float:
        """Signed distance right of the line (positive east of a northbound line)."""
        dn, de = self._offset(position_ned_m)
        return -dn * math.sin(self.heading_rad) + de * math.cos(self.heading_rad)

    def _offset(self, position_ned_m) -> tuple[float, float]:
        """Horizontal offset from the line's point, as floats (scalar math: cheaper than 2-element arrays)."""
        return (
            float(position_ned_m[0]) - float(self.point_ned_m[0]),
            float(position_ned_m[1]) - float(self.point_ned_m[1]),
        )

    def course_command_rad(self, position_ned_m: np.ndarray, capture_m: float = 150.0) -> float:
        """Vector-field course: along the line, turning in towards it (45 deg at ``capture_m`` off)."""
        return self.heading_rad - math.atan(self.cross_track_m(position_ned_m) / capture_m)


class LineHold(Protocol):
    def update(self, state: AircraftState) -> None: ...


class RateLineHold:
    """Outer loop for a model with the rate autopilot: ``study.world.flight.guidance`` path following -> rate
    commands."""

    def __init__(self, autopilot: RateAutopilot, line: Line):
        self.autopilot = autopilot
        self.line = line
        point = np.array([line.point_ned_m[0], line.point_ned_m[1], -line.altitude_m])
        self.follower = PathFollower(StraightPath(point, line.heading_rad, line.flight_path_rad))
        autopilot.set_airspeed_hold(True, line.airspeed_m_s)

    def update(self, state: AircraftState) -> None:
        self.autopilot.command_rates(*self.follower.command(state))


class SurfaceLineHold:
    """10 Hz Python line hold on the control surfaces, for the bundled c172p (no autopilot of its own).

    Course -> bank (P), bank -> aileron (PD); altitude -> pitch (PI), pitch -> elevator (PD); airspeed -> throttle (PI).
    Gains are for the c172p at 50-60 m/s; JSBSim signs: + elevator = nose down, + aileron = roll right (measured).
    """

    K_BANK_PER_RAD = 2.0
    MAX_BANK_RAD = math.radians(20.0)
    K_AIL_PHI, K_AIL_P = 0.5, 0.1
    K_PITCH_PER_M, KI_PITCH_PER_M_S = 0.004, 0.0004
    MAX_DPITCH_RAD = math.radians(6.0)
    K_ELEV_THETA, K_ELEV_Q = 1.5, 0.5
    K_THR_PER_M_S, KI_THR_PER_M = 0.05, 0.01
    DT_S = 0.1

    def __init__(self, io: P.PropertyIO, trim: Any, line: Line):
        """``io``: the aircraft's property access; ``trim``: its ``study.world.flight.aircraft.TrimPoint`` (or None)."""
        self.io = io
        self.line = line
        self.pitch_trim_rad = trim.pitch_rad if trim else 0.0
        self.throttle_trim = trim.throttle_norm if trim else 0.6
        self.aileron_trim = trim.aileron_norm if trim else 0.0  # c172p's FCS adds pitch trim itself, not roll
        self.alt_int_m_s = 0.0
        self.speed_int_m = 0.0
        # the line's trigonometry, once (Line.course_command_rad and altitude_at_m compute the same per call)
        self._cos_h, self._sin_h = math.cos(line.heading_rad), math.sin(line.heading_rad)
        self._tan_fpa = math.tan(line.flight_path_rad)

    def update(self, state: AircraftState) -> None:
        io, line = self.io, self.line
        v = state.velocity_ned_m_s
        course = math.atan2(float(v[1]), float(v[0]))
        # Line.course_command_rad(position, capture_m=500) and Line.altitude_at_m on one offset (the same arithmetic)
        pos = state.position_ned_m
        dn, de = float(pos[0]) - float(line.point_ned_m[0]), float(pos[1]) - float(line.point_ned_m[1])
        cross_m = -dn * self._sin_h + de * self._cos_h
        course_err = wrap_pi(line.heading_rad - math.atan(cross_m / 500.0) - course)
        phi_c = clip(self.K_BANK_PER_RAD * course_err, -self.MAX_BANK_RAD, self.MAX_BANK_RAD)
        p, q = float(state.body_rates_rad_s[0]), float(state.body_rates_rad_s[1])
        aileron = self.aileron_trim + self.K_AIL_PHI * (phi_c - state.roll_rad) - self.K_AIL_P * p
        alt_err = line.altitude_m + (dn * self._cos_h + de * self._sin_h) * self._tan_fpa - state.altitude_m
        self.alt_int_m_s = clip(self.alt_int_m_s + alt_err * self.DT_S, -500.0, 500.0)
        dtheta = clip(
            self.K_PITCH_PER_M * alt_err + self.KI_PITCH_PER_M_S * self.alt_int_m_s,
            -self.MAX_DPITCH_RAD,
            self.MAX_DPITCH_RAD,
        )
        elevator = -(self.K_ELEV_THETA * (self.pitch_trim_rad + dtheta - state.pitch_rad) - self.K_ELEV_Q * q)
        speed_err = line.airspeed_m_s - state.airspeed_m_s
        self.speed_int_m = clip(self.speed_int_m + speed_err * self.DT_S, -30.0, 30.0)
        throttle = self.throttle_trim + self.K_THR_PER_M_S * speed_err + self.KI_THR_PER_M * self.speed_int_m
        io.write(P.AILERON_CMD, clip(aileron, -1.0, 1.0))
        io.write(P.ELEVATOR_CMD, clip(elevator, -1.0, 1.0))
        io.write(P.THROTTLE_CMD, clip(throttle, 0.0, 1.0))


def make_line_hold(autopilot: RateAutopilot | None, io: P.PropertyIO, trim: Any, line: Line) -> LineHold:
    """Rate-autopilot outer loop if the model has the autopilot, else the c172p surface loop (``trim``: the
    aircraft's ``TrimPoint`` or None)."""
    if autopilot is not None:
        return RateLineHold(autopilot, line)
    return SurfaceLineHold(io, trim, line)
