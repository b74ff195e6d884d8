"""The kinematic reference aircraft (a point mass, as the paper validated on) (its reference scenarios:
``study.encounter.reference``).

The encounter itself is flown by ``study.encounter.engine`` like any other; only the flight model differs.

``KinematicAircraft`` flies at constant airspeed along its body x axis with zero roll, zero angle of attack and
sideslip, in calm air. Commanded pitch and yaw body rates are applied exactly: with zero roll the 3-2-1 Euler
rates are ``pitch_dot = q`` and ``yaw_dot = r / cos(pitch)``, and the body roll rate that keeps roll at zero is
``p = -r tan(pitch)``. Integration: classical RK4 on (position, pitch, yaw) with a fixed step of at most
``max_step_s`` (0.01 s); with straight flight (both rates zero) it is exact, and on a turn at 0.35 rad/s the
RK4 error per step is ~(0.0035 rad)^5 -- far below a millimetre.

Steady wind (``wind_ned_m_s``, the air mass's velocity): the aircraft flies the same way through the air mass and
the wind adds to its ground velocity (position rate = air velocity + wind); the reported inertial velocity, in NED
and in body axes, includes it. Turbulence is not modelled (``study.encounter.scenario`` rejects it for this model).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from saa_core.conventions import rotation_body_from_ned, wrap_pi
from study.world.flight.state import AircraftState
from study.world.flight.vehicle import AircraftInit


def _derivative(x: np.ndarray, airspeed_m_s: float, q: float, r: float, wind=None) -> np.ndarray:
    pitch, yaw = x[3], x[4]
    cp = math.cos(pitch)
    d = np.array(
        [
            airspeed_m_s * cp * math.cos(yaw),
            airspeed_m_s * cp * math.sin(yaw),
            -airspeed_m_s * math.sin(pitch),
            q,
            r / cp,
        ]
    )
    if wind is not None:
        d[:3] += wind
    return d


class KinematicAircraft:
    """Point-mass aircraft implementing ``study.world.flight.vehicle.Vehicle``."""

    def __init__(self, init: AircraftInit, name: str, max_step_s: float = 0.01, wind_ned_m_s=(0.0, 0.0, 0.0)) -> None:
        if not (math.isfinite(init.airspeed_m_s) and init.airspeed_m_s > 0.0):
            raise ValueError(f"init.airspeed_m_s must be positive, got {init.airspeed_m_s!r}")
        if not abs(init.flight_path_rad) < math.radians(80.0):
            raise ValueError(f"init.flight_path_rad must lie within +-80 deg, got {init.flight_path_rad!r}")
        if not (math.isfinite(max_step_s) and max_step_s > 0.0):
            raise ValueError(f"max_step_s must be positive, got {max_step_s!r}")
        pos = np.asarray(init.position_ned_m, dtype=float)
        if pos.shape != (3,) or not np.isfinite(pos).all() or not math.isfinite(init.heading_rad):
            raise ValueError("init.position_ned_m and init.heading_rad must be finite")
        wind = np.asarray(wind_ned_m_s, dtype=float)
        if wind.shape != (3,) or not np.isfinite(wind).all():
            raise ValueError(f"wind_ned_m_s must be a finite (3,) NED vector in m/s, got {wind_ned_m_s!r}")
        self.name = name
        self.wind_ned_m_s = wind if np.any(wind != 0.0) else None  # None: calm air, the exact calm-air path
        self.airspeed_m_s = float(init.airspeed_m_s)
        self.max_step_s = float(max_step_s)
        # With zero alpha and beta the pitch is the flight-path angle and the heading the course.
        self._x = np.array([*pos, init.flight_path_rad, init.heading_rad], dtype=float)
        self._clock = Fraction(0)  # seconds flown, exact: 400 frames of 0.1 s read 40.0
        self._q = 0.0
        self._r = 0.0

    def command_rates(self, pitch_rate_rad_s: float, yaw_rate_rad_s: float) -> None:
        for field, value in (("pitch_rate_rad_s", pitch_rate_rad_s), ("yaw_rate_rad_s", yaw_rate_rad_s)):
            if not math.isfinite(value):
                raise ValueError(f"{field} must be finite, got {value!r}")
        self._q = float(pitch_rate_rad_s)
        self._r = float(yaw_rate_rad_s)

    def advance(self, duration_s: float) -> AircraftState:
        if not (math.isfinite(duration_s) and duration_s >= 0.0):
            raise ValueError(f"duration_s must be non-negative, got {duration_s!r}")
        n = max(1, math.ceil(duration_s / self.max_step_s - 1e-9))
        h = duration_s / n
        x, v, q, r, w = self._x, self.airspeed_m_s, self._q, self._r, self.wind_ned_m_s
        for _ in range(n if duration_s > 0.0 else 0):
            k1 = _derivative(x, v, q, r, w)
            k2 = _derivative(x + 0.5 * h * k1, v, q, r, w)
            k3 = _derivative(x + 0.5 * h * k2, v, q, r, w)
            k4 = _derivative(x + h * k3, v, q, r, w)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if abs(x[3]) >= math.radians(85.0):
            raise ValueError(f"{self.name}: pitch reached {math.degrees(x[3]):.1f} deg; zero-roll kinematics break")
        x[4] = wrap_pi(x[4])
        self._x = x
        self._clock += Fraction(duration_s)
        return self.state()

    @property
    def time_s(self) -> float:
        """Seconds flown since the start: the exact sum of the durations advanced."""
        return float(self._clock)

    def hold_line(self, **_line) -> None:
        """Hold the line the aircraft is on: with zero rates it flies exactly straight (the kinematic intruder)."""
        self.command_rates(0.0, 0.0)

    def follow_path(
        self, follower, state_air: AircraftState, wind_ned_m_s=(0.0, 0.0, 0.0), frame_s: float = 0.1
    ) -> tuple[float, float]:
        """One frame of path following: the law's rates, flown exactly (``Vehicle.follow_path``)."""
        rates = follower.command(state_air)
        self.command_rates(*rates)
        return rates

    def controls(self) -> dict[str, float]:
        """No control surfaces: the rates are flown exactly."""
        return {}

    def state(self) -> AircraftState:
        pitch, yaw = float(self._x[3]), float(self._x[4])
        v = self.airspeed_m_s
        cp = math.cos(pitch)
        velocity_ned = v * np.array([cp * math.cos(yaw), cp * math.sin(yaw), -math.sin(pitch)])
        velocity_body = np.array([v, 0.0, 0.0])
        if self.wind_ned_m_s is not None:
            velocity_ned = velocity_ned + self.wind_ned_m_s
            velocity_body = velocity_body + rotation_body_from_ned(0.0, pitch, yaw) @ self.wind_ned_m_s
        return AircraftState(
            t_s=self.time_s,
            position_ned_m=self._x[:3].copy(),
            velocity_ned_m_s=velocity_ned,
            velocity_body_m_s=velocity_body,
            roll_rad=0.0,
            pitch_rad=pitch,
            yaw_rad=yaw,
            body_rates_rad_s=np.array([-self._r * math.tan(pitch), self._q, self._r]),
            airspeed_m_s=v,
            alpha_rad=0.0,
            beta_rad=0.0,
        )
