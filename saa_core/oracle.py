"""An oracle ceiling: a horizontal turn decided from the intruder's true relative position and velocity.

Not a vision logic: it is the cooperative-surveillance upper bound (an ADS-B-like exact track, no sensing error, no
detection range, no field of view), flown through the same autopilot and the same rate limits as every other rule,
so a result can say how much is lost to sensing and how much to the logic (docs/method-variants.md).

What it knows. ``truth``, a ``types.TrueTraffic`` (intruder minus host, NED, inertial), which the engine hands only to
a logic whose class declares ``needs_truth = True``; the camera's bearing and ``range_m`` are checked and ignored.

What it does, every frame. Both aircraft extrapolated in straight lines, the horizontal closest approach is at
``t_cpa = -(p . v) / |v|^2`` with the miss vector ``m = p + v t_cpa`` (``horizontal_cpa``; N, E components only).
A threat is ``0 < t_cpa <= horizon_s`` and ``|m| < well_clear_m`` (the F3442 well-clear 2000 ft by default). On a
threat -> AVOID: yaw at ``params.yaw_rate_limit_rad_s``, pitch rate 0 (the rate autopilot holds the attitude, so the
altitude). Otherwise MONITOR: inactive, so the path follower flies back to the path, as after a fixed turn.
IDLE while no truth is given. The rule never loses the intruder, so it never reports DONE.

The side. Turning right rotates the host's velocity to its right, which moves the relative miss vector by
``-right * dv * t_cpa``: the miss grows when ``m`` points to the host's left (``m . right < 0``). The side is decided
on the first threat frame of the encounter (left when ``m . right > 0``, else right: dead on -> right, the rule of
the air) and kept for the encounter (one instance per encounter), so the turn cannot chatter between sides.
"""

from __future__ import annotations

import math

import numpy as np

from saa_core.camera import PinholeCamera
from saa_core.controllers import saturate
from saa_core.conventions import body_from_ned_rows, rotate
from saa_core.params import SAAParams
from saa_core.supervisor import Command, IntruderTrack, Mode, validate_step_inputs
from saa_core.types import Bearing, OwnState, TrueTraffic, floats

WELL_CLEAR_M = 609.6  # ASTM F3442 horizontal well-clear, 2000 ft
HORIZON_S = 40.0


def horizontal_cpa(relative_position_ned_m, relative_velocity_ned_m_s) -> tuple[float, tuple[float, float]]:
    """``(t_cpa_s, (m_n, m_e))``: time of the horizontal closest approach of two straight lines and the relative
    position then (m). Without relative horizontal motion the separation never changes: ``t_cpa = 0``."""
    p_n, p_e = floats(relative_position_ned_m)[:2]
    v_n, v_e = floats(relative_velocity_ned_m_s)[:2]
    speed2 = v_n * v_n + v_e * v_e
    t_cpa = 0.0 if speed2 == 0.0 else -(p_n * v_n + p_e * v_e) / speed2
    return t_cpa, (p_n + v_n * t_cpa, p_e + v_e * t_cpa)


def true_bearing_and_rate(truth: TrueTraffic, own: OwnState) -> tuple[tuple[float, float], tuple[float, float]]:
    """The intruder's true body-frame bearing (azimuth, elevation) and its rate (rad, rad/s): the telemetry the
    camera rules take from their estimator. ``d/dt (R p) = R v - w x (R p)`` with the body rates ``w``."""
    rows = body_from_ned_rows(own.roll_rad, own.pitch_rad, own.yaw_rad)
    x, y, z = rotate(rows, *truth.relative_position_ned_m)
    vx, vy, vz = rotate(rows, *truth.relative_velocity_ned_m_s)
    wp, wq, wr = floats(own.body_rates_rad_s)
    vx, vy, vz = vx - (wq * z - wr * y), vy - (wr * x - wp * z), vz - (wp * y - wq * x)
    rho2 = max(x * x + y * y, 1e-18)  # straight above or below: the azimuth's rate is undefined, not infinite
    rho = math.sqrt(rho2)
    az_rate = (x * vy - y * vx) / rho2
    el_rate = (-vz * rho + z * (x * vx + y * vy) / rho) / (rho2 + z * z)
    return (math.atan2(y, x), math.atan2(-z, rho)), (az_rate, el_rate)


def _checked_truth(truth) -> TrueTraffic:
    values = [floats(v) for v in truth] if isinstance(truth, TrueTraffic) else []
    if len(values) != 2 or any(len(v) != 3 or not math.isfinite(sum(v)) for v in values):
        raise ValueError(f"truth must be a TrueTraffic of two finite (3,) vectors, got {truth!r}")
    return TrueTraffic(*values)


class OracleTurnRule:
    """Turn away at the yaw limit while the true straight-line CPA is inside the well-clear; module docstring."""

    needs_truth = True  # the engine hands ``truth`` to this logic only

    def __init__(
        self,
        params: SAAParams,
        camera: PinholeCamera,
        well_clear_m: float = WELL_CLEAR_M,
        horizon_s: float = HORIZON_S,
    ) -> None:
        for name, value in (("well_clear_m", well_clear_m), ("horizon_s", horizon_s)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and positive, got {value!r}")
        self.params = params
        self.well_clear_m = float(well_clear_m)
        self.horizon_s = float(horizon_s)
        self._commands = IntruderTrack(params, camera)  # never updated: only its Command defaults are used
        self._turn_sign = 0.0  # +1 right, -1 left; 0 until the first threat

    def threat(self, truth: TrueTraffic) -> tuple[bool, tuple[float, float]]:
        """Whether the predicted horizontal miss is inside the well-clear within the horizon, and the miss vector."""
        t_cpa, miss = horizontal_cpa(*truth)
        inside = 0.0 < t_cpa <= self.horizon_s and math.hypot(*miss) < self.well_clear_m
        return inside, miss

    def step(
        self,
        t_s: float,
        bearing: Bearing | None,
        own: OwnState,
        waypoint_ned_m,
        range_m: float | None = None,
        truth: TrueTraffic | None = None,
    ) -> Command:
        validate_step_inputs(t_s, waypoint_ned_m, range_m, self.params)
        if truth is None:
            return self._commands.command(t_s, Mode.IDLE)
        truth = _checked_truth(truth)
        q, q_dot = true_bearing_and_rate(truth, own)
        telemetry = {"q": np.array(q), "q_dot": np.array(q_dot)}
        inside, (m_n, m_e) = self.threat(truth)
        if not inside:
            return self._commands.command(t_s, Mode.MONITOR, telemetry=telemetry)
        if self._turn_sign == 0.0:
            right_n, right_e = -math.sin(own.yaw_rad), math.cos(own.yaw_rad)
            self._turn_sign = -1.0 if m_n * right_n + m_e * right_e > 0.0 else 1.0
        rates = saturate(0.0, self._turn_sign * self.params.yaw_rate_limit_rad_s, self.params)
        return self._commands.command(t_s, Mode.AVOID, rates, telemetry)
