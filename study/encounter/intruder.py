"""Intruder behaviours beyond the paper's straight-flying intruder: rate commands for an intruder with a rate loop.

Behaviours (``[intruder] behaviour`` of a scenario; ``docs/stress-options.md``):

    straight  the paper's intruder: hold the line it starts on (its own line hold; nothing here in calm air)
    turning   from ``maneuver_start_s``: a constant turn, course rate ``turn_rate_rad_s`` (> 0 turns right):
              the rate fed forward plus course feedback on ``course(start) + rate * (t - start)``, so the track
              turns at the rate (a skidding 6-DOF intruder's track lags its nose); flight-path angle held
    climbing  from ``maneuver_start_s``: climb (> 0) or descend at ``vertical_rate_m_s``, course held on the line
    pursuit   from ``maneuver_start_s``: a collision-seeking (blunder) intruder steering its velocity at the host,
              ``pursuit_law`` "pure" (at the host's current position) or "lead" (at the constant-velocity
              intercept point; pure pursuit when there is none), course and flight-path rates saturated

Trigger: every manoeuvre starts ``maneuver_start_s`` after the start of the encounter -- a host-independent trigger,
so that every arm of a study (SAA on or off, any sensor) meets the same intruder. Before it, and for "straight" in
wind, the intruder follows its initial line with ``study.world.flight.guidance.PathFollower``, the law of its own line
hold.

Frames: the guidance works on states in the air-mass frame (position minus wind * t, velocity minus wind, see
``air_mass_state``), so a steady wind carries the whole manoeuvre along, as it carries the host's planned path.

Commands: ``(pitch_rate_rad_s, yaw_rate_rad_s)`` for ``Vehicle.command_rates``. With zero roll the course rate is
``r / cos(pitch)``, so "turning" commands ``r = turn_rate cos(pitch)`` (skid); in bank mode the rate autopilot
reads the yaw command as the turn rate itself (docs/autopilot.md), so it gets ``turn_rate``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass

import numpy as np

from saa_core.conventions import wrap_pi
from study.checks import is_finite_real
from study.world.flight.guidance import PathFollower, StraightPath
from study.world.flight.state import AircraftState
from study.world.flight.vehicle import AircraftInit


class Behaviour(enum.StrEnum):
    """The intruder's behaviour (``[intruder] behaviour``); see the module docstring."""

    STRAIGHT = "straight"
    TURNING = "turning"
    CLIMBING = "climbing"
    PURSUIT = "pursuit"


class PursuitLaw(enum.StrEnum):
    PURE = "pure"  # steer at the host's current position
    LEAD = "lead"  # steer at the constant-velocity intercept point


COURSE_GAIN_1_S = 1.0  # pursuit: course rate per rad of course error (then saturated)
FLIGHT_PATH_GAIN_1_S = 0.5  # flight-path rate per rad of flight-path error, as the path follower's
MAX_FLIGHT_PATH_RAD = math.radians(15.0)  # steepest climb or dive a pursuit or climb asks for


@dataclass(frozen=True)
class IntruderManeuver:
    """Parameters of the non-straight behaviours, SI (the TOML keys in degrees are converted once, in the loader)."""

    turn_rate_rad_s: float = 0.0  # "turning": course rate, > 0 to the right
    vertical_rate_m_s: float = 0.0  # "climbing": > 0 up
    maneuver_start_s: float = 0.0  # every behaviour: when the manoeuvre starts
    pursuit_law: PursuitLaw = PursuitLaw.PURE  # "pursuit" only
    max_turn_rate_rad_s: float = 0.35  # saturation of every course and flight-path rate command (~20 deg/s)

    def __post_init__(self) -> None:
        for name in ("turn_rate_rad_s", "vertical_rate_m_s", "maneuver_start_s", "max_turn_rate_rad_s"):
            value = getattr(self, name)
            if not is_finite_real(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        if self.maneuver_start_s < 0.0:
            raise ValueError(f"maneuver_start_s must be >= 0, got {self.maneuver_start_s!r}")
        if self.max_turn_rate_rad_s <= 0.0:
            raise ValueError(f"max_turn_rate_rad_s must be > 0, got {self.max_turn_rate_rad_s!r}")
        if self.pursuit_law not in tuple(PursuitLaw):
            raise ValueError(f"pursuit_law must be one of {', '.join(PursuitLaw)}, got {self.pursuit_law!r}")
        object.__setattr__(self, "pursuit_law", PursuitLaw(self.pursuit_law))

    def replace(self, **changes) -> IntruderManeuver:
        return dataclasses.replace(self, **changes)


def air_mass_state(state: AircraftState, wind_ned_m_s: np.ndarray, t_s: float) -> AircraftState:
    """``state`` seen in the frame moving with a steady wind, coincident with the ground frame at ``t_s = 0``."""
    return dataclasses.replace(
        state,
        position_ned_m=np.asarray(state.position_ned_m) - wind_ned_m_s * t_s,
        velocity_ned_m_s=np.asarray(state.velocity_ned_m_s) - wind_ned_m_s,
    )


def intercept_direction(relative_ned_m: np.ndarray, target_velocity_ned_m_s: np.ndarray, speed_m_s: float):
    """Direction to fly at ``speed_m_s`` to meet a constant-velocity target at ``relative_ned_m`` (lead pursuit);
    the line of sight when no intercept exists."""
    r, v = np.asarray(relative_ned_m, float), np.asarray(target_velocity_ned_m_s, float)
    # |r + v t| = s t  ->  (v.v - s^2) t^2 + 2 (r.v) t + r.r = 0, smallest positive root
    a, b, c = float(v @ v - speed_m_s**2), 2.0 * float(r @ v), float(r @ r)
    roots = [-c / b] if abs(a) < 1e-9 and b != 0.0 else []
    if abs(a) >= 1e-9:
        disc = b * b - 4.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            roots = [(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)]
    times = [t for t in roots if t > 0.0]
    return r + v * min(times) if times else r


class IntruderGuidance:
    """Rate commands of one intruder behaviour; ``command`` once per frame, with both states in the air-mass frame."""

    def __init__(self, behaviour: Behaviour, maneuver: IntruderManeuver, init: AircraftInit, bank_turns: bool = False):
        if behaviour not in tuple(Behaviour):
            raise ValueError(f"behaviour must be one of {', '.join(Behaviour)}, got {behaviour!r}")
        self.behaviour = Behaviour(behaviour)
        self.maneuver = maneuver
        self.bank_turns = bank_turns
        self.initial_flight_path_rad = init.flight_path_rad
        limit = maneuver.max_turn_rate_rad_s
        self.line = PathFollower(
            StraightPath(init.position_ned_m, init.heading_rad, init.flight_path_rad),
            pitch_rate_limit_rad_s=limit,
            yaw_rate_limit_rad_s=limit,
        )
        self.started_s: float | None = None  # when the manoeuvre started (None: still on the line)
        self.start_course_rad: float | None = None  # "turning": the course when the turn started

    def command(self, t_s: float, intruder: AircraftState, host: AircraftState) -> tuple[float, float]:
        m = self.maneuver
        if self.behaviour is Behaviour.STRAIGHT or t_s < m.maneuver_start_s - 1e-9:
            return self.line.command(intruder)
        if self.started_s is None:
            self.started_s = t_s
        v = np.asarray(intruder.velocity_ned_m_s, float)
        speed = float(np.linalg.norm(v))
        chi, gamma = math.atan2(v[1], v[0]), math.atan2(-v[2], math.hypot(v[0], v[1]))
        if self.behaviour is Behaviour.TURNING:
            if self.start_course_rad is None:
                self.start_course_rad = chi
            # feed-forward of the turn rate plus feedback on the course, so that the track (not only the nose)
            # turns at the commanded rate: a skidding 6-DOF intruder's velocity lags its heading
            course_ref = self.start_course_rad + m.turn_rate_rad_s * (t_s - self.started_s)
            turn = m.turn_rate_rad_s + COURSE_GAIN_1_S * wrap_pi(course_ref - chi)
            pitch = FLIGHT_PATH_GAIN_1_S * (self.initial_flight_path_rad - gamma)
            yaw = turn if self.bank_turns else turn * math.cos(intruder.pitch_rad)
        elif self.behaviour is Behaviour.CLIMBING:
            gamma_d = math.asin(float(np.clip(m.vertical_rate_m_s / max(speed, 1e-6), -1.0, 1.0)))
            gamma_d = float(np.clip(gamma_d, -MAX_FLIGHT_PATH_RAD, MAX_FLIGHT_PATH_RAD))
            pitch = FLIGHT_PATH_GAIN_1_S * (gamma_d - gamma)
            yaw = self.line.command(intruder)[1]
        else:  # pursuit
            rel = np.asarray(host.position_ned_m, float) - np.asarray(intruder.position_ned_m, float)
            aim = rel if m.pursuit_law is PursuitLaw.PURE else intercept_direction(rel, host.velocity_ned_m_s, speed)
            chi_d = math.atan2(aim[1], aim[0])
            gamma_d = float(
                np.clip(math.atan2(-aim[2], math.hypot(aim[0], aim[1])), -MAX_FLIGHT_PATH_RAD, MAX_FLIGHT_PATH_RAD)
            )
            pitch = FLIGHT_PATH_GAIN_1_S * (gamma_d - gamma)
            yaw = COURSE_GAIN_1_S * wrap_pi(chi_d - chi) * math.cos(intruder.pitch_rad)
        lim = m.max_turn_rate_rad_s
        if self.behaviour is not Behaviour.TURNING:  # a commanded turn is flown as asked; the steering laws saturate
            yaw = float(np.clip(yaw, -lim, lim))
        return float(np.clip(pitch, -lim, lim)), float(yaw)
