"""Two baseline avoidance rules from the paper's related work, behind the same template as the envelope method.

Both keep the envelope method's sensing and bookkeeping, so that only the decision differs: the same
``BearingEstimator`` track with the same loss rule (``supervisor.IntruderTrack``), the same ``Command`` and
``Mode``, the same rate limits, and the same hand-over to the path follower when the intruder leaves the view.
Neither has an envelope (those telemetry fields are NaN) nor a RETURN mode, and neither uses ``range_m`` (it is
validated and ignored: both rules are range-free by design). Pitch rate is always 0: both turn in yaw only.

Persistence. A track must have existed for ``persist_s`` before a rule may act. The default,
``(r_th - r0) / eps0 / rate = 2.5 s`` with Table 1, is the time the envelope needs to grow from r0 to r_th, so
the earliest possible trigger is comparable with the envelope method's (which fires on the first frame with
``r > r_th``, 2.6 s for a head-on intruder).

``FixedTurnRule`` -- the simplest possible reaction
    MONITOR until the track is ``persist_s`` old, then AVOID: a yaw rate at the yaw limit, away from the
    intruder's azimuth at that frame (intruder right -> turn left; left or dead ahead -> turn right, the rule of
    the air), latched for the rest of the track. DONE when the intruder leaves the view.

``ConstantBearingRule`` -- our simple reading of [24] (constant relative angle)
    The classical rule: a constant bearing with closing range is a collision course. The bearing rate that counts
    is the line-of-sight rate, ``u = q_dot - L_w(q) [q, r]``, the bearing motion not caused by the host's own
    rotation (the estimator's ``q_dot`` minus the gyro part). Once the track is ``persist_s`` old and
    ``|u| < bearing_rate_threshold_rad_s`` -> AVOID: push the intruder to ``target_azimuth_rad`` (40 deg) off
    the nose on the side it is on (dead ahead counts as left, so the host turns right) with
    ``r = gain_1_s (az - az_target)``, saturated (the bearing obeys ``az_dot = -r + u_az``). The side is latched
    at the trigger. Release (back to MONITOR, path following) when ``|u| > release_rate_rad_s``: the bearing
    now drifts, so the intruder will pass. DONE when it leaves the view. This is also where [24]'s weakness,
    quoted by the paper, shows: an intruder that is drifting fast never triggers, and one that keeps a constant
    bearing at 40 deg is "avoided" only in the sense that the rule holds it there.
"""

from __future__ import annotations

import math

from saa_core.camera import PinholeCamera
from saa_core.controllers import saturate
from saa_core.estimator import BearingEstimate
from saa_core.kinematics import line_of_sight_rate
from saa_core.params import SAAParams
from saa_core.supervisor import Decision, Mode, StepInputs, TrackingLogic
from saa_core.types import Bearing, OwnState, floats

_TIME_SLACK_S = 1e-9  # k * 0.1 s sums are not exact; 25 frames must count as 2.5 s


def envelope_trigger_time_s(params: SAAParams) -> float:
    """Time the envelope needs to grow from r0 to r_th (eq. 1): ``(r_th - r0) / eps0 / rate``; inf if eps0 = 0."""
    if params.eps0_rad == 0.0:
        return math.inf
    return (params.r_th_rad - params.r0_rad) / params.eps0_rad / params.saa_rate_hz


def _non_negative(name: str, value) -> float:
    x = float(value)
    if not (math.isfinite(x) and x >= 0.0):
        raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    return x


class _TrackRule(TrackingLogic):
    """The frame of ``supervisor.TrackingLogic``; persistence, then ``_rule`` decides. ``waypoint_ned_m`` and
    ``range_m`` are checked, unused."""

    def __init__(self, params: SAAParams, camera: PinholeCamera, persist_s: float | None) -> None:
        super().__init__(params, camera)
        self.persist_s = envelope_trigger_time_s(params) if persist_s is None else _non_negative("persist_s", persist_s)
        self._t_first_s = math.nan  # when the current track started

    def _observe(self, t_s: float, est: BearingEstimate, bearing: Bearing | None, own: OwnState) -> bool:
        if math.isnan(self._t_first_s):
            self._t_first_s = t_s
        return False

    def _forget(self) -> None:
        self._t_first_s = math.nan
        self._reset_decision()

    def _reset_decision(self) -> None:
        """Forget per-track decisions (called when a track ends)."""

    def _rule(self, t_s: float, est: BearingEstimate, own: OwnState) -> tuple[Mode, float]:
        """``(mode, yaw_rate_rad_s)`` for a persisted track; the rate is ignored unless mode is AVOID."""
        raise NotImplementedError

    def _decide(self, t_s: float, est: BearingEstimate, own: OwnState, inputs: StepInputs) -> Decision:
        telemetry = {"q": est.q, "q_dot": est.q_dot}
        if t_s - self._t_first_s < self.persist_s - _TIME_SLACK_S:
            return Decision(Mode.MONITOR, None, telemetry)
        mode, yaw_rate = self._rule(t_s, est, own)
        return Decision(mode, saturate(0.0, yaw_rate, self.params) if mode is Mode.AVOID else None, telemetry)


class FixedTurnRule(_TrackRule):
    """Turn away at the yaw limit once the intruder has persisted ``persist_s``; see the module docstring."""

    def __init__(self, params: SAAParams, camera: PinholeCamera, persist_s: float | None = None) -> None:
        super().__init__(params, camera, persist_s)
        self._turn_sign = 0.0

    def _reset_decision(self) -> None:
        self._turn_sign = 0.0

    def _rule(self, t_s: float, est: BearingEstimate, own: OwnState) -> tuple[Mode, float]:
        if self._turn_sign == 0.0:
            self._turn_sign = -1.0 if est.azimuth_rad > 0.0 else 1.0  # away from it; dead ahead -> right
        return Mode.AVOID, self._turn_sign * self.params.yaw_rate_limit_rad_s


class ConstantBearingRule(_TrackRule):
    """Our simple reading of [24]: a near-constant bearing triggers a turn that holds the intruder 40 deg off."""

    def __init__(
        self,
        params: SAAParams,
        camera: PinholeCamera,
        persist_s: float | None = None,
        bearing_rate_threshold_rad_s: float = 0.02,
        release_rate_rad_s: float = 0.04,
        target_azimuth_rad: float = math.radians(40.0),
        gain_1_s: float = 1.0,
    ) -> None:
        super().__init__(params, camera, persist_s)
        self.bearing_rate_threshold_rad_s = _non_negative("bearing_rate_threshold_rad_s", bearing_rate_threshold_rad_s)
        self.release_rate_rad_s = _non_negative("release_rate_rad_s", release_rate_rad_s)
        if self.release_rate_rad_s < self.bearing_rate_threshold_rad_s:
            raise ValueError(f"release_rate_rad_s must be >= bearing_rate_threshold_rad_s, got {release_rate_rad_s!r}")
        self.target_azimuth_rad = _non_negative("target_azimuth_rad", target_azimuth_rad)
        if not self.target_azimuth_rad < math.pi / 2:
            raise ValueError(f"target_azimuth_rad must be below pi/2, got {target_azimuth_rad!r}")
        self.gain_1_s = _non_negative("gain_1_s", gain_1_s)
        self._side = 0.0  # +1 intruder held to the right, -1 to the left; 0 = not avoiding

    def _reset_decision(self) -> None:
        self._side = 0.0

    def _rule(self, t_s: float, est: BearingEstimate, own: OwnState) -> tuple[Mode, float]:
        _, q_rate, r_rate = floats(own.body_rates_rad_s)
        u = math.hypot(
            *line_of_sight_rate(
                est.azimuth_rad, est.elevation_rad, est.azimuth_rate_rad_s, est.elevation_rate_rad_s, q_rate, r_rate
            )
        )
        if self._side == 0.0 and u < self.bearing_rate_threshold_rad_s:
            self._side = 1.0 if est.azimuth_rad > 0.0 else -1.0  # dead ahead -> push it left, i.e. turn right
        elif self._side != 0.0 and u > self.release_rate_rad_s:
            self._side = 0.0
        if self._side == 0.0:
            return Mode.MONITOR, 0.0
        return Mode.AVOID, self.gain_1_s * (est.azimuth_rad - self._side * self.target_azimuth_rad)
