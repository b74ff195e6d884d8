"""Latency compensation: a detection captured at ``t_c`` but delivered at ``t`` is re-expressed in today's body frame.

A detector's output arrives late (exposure, readout, image processing). The bearing it carries was measured in the
body frame of the capture time; while the host turns, that frame has rotated, so the stale bearing is wrong by the
rotation since capture (at 0.3 rad/s and 0.2 s latency, 0.06 rad -- thirty times the bearing noise, enough for the
estimator's gate to reject every detection during an avoidance turn). The onboard computer knows its attitude at
every frame, so it rotates the line of sight: body(capture) -> NED -> body(now), ``R_bn(t) R_bn(t_c)^T``.

What is not compensated: the translation of host and intruder during the latency (a bearing change of about
closing speed x latency / range, 0.008 rad for 40 m/s x 0.2 s at 1 km), which the estimator's rate model absorbs.
The history covers ``horizon_s``; a detection older than that cannot be rotated and is passed on unchanged.
"""

from __future__ import annotations

from collections import deque

from saa_core.conventions import (
    bearing_from_body_xyz,
    body_from_ned_rows,
    line_of_sight_xyz,
    rotate,
    rotate_transposed,
)
from saa_core.types import Bearing, OwnState

_TIME_MATCH_S = 1e-6  # capture times are frame times: match them to the stored attitude exactly


class AttitudeHistory:
    """The host's recent attitudes, and the rotation of late detections into the current body frame."""

    def __init__(self, horizon_s: float = 2.0) -> None:
        if not horizon_s > 0.0:
            raise ValueError(f"horizon_s must be positive, got {horizon_s!r}")
        self.horizon_s = float(horizon_s)
        self._frames: deque[tuple[float, float, float, float]] = deque()  # (t_s, roll, pitch, yaw)

    def push(self, own: OwnState) -> None:
        """Record this frame's attitude (the rotation is built only if a late detection needs it)."""
        self._frames.append((own.t_s, own.roll_rad, own.pitch_rad, own.yaw_rad))
        while self._frames and self._frames[0][0] < own.t_s - self.horizon_s - _TIME_MATCH_S:
            self._frames.popleft()

    def _at(self, t_s: float) -> tuple[float, float, float] | None:
        """Euler angles stored for ``t_s``, or None."""
        for t, roll, pitch, yaw in reversed(self._frames):
            if abs(t - t_s) <= _TIME_MATCH_S:
                return roll, pitch, yaw
            if t < t_s:
                break
        return None

    def to_now(self, bearing: Bearing | None, own: OwnState) -> Bearing | None:
        """Push ``own`` and return ``bearing`` as seen from the current body frame (unchanged if it is current,
        missing, or older than the history)."""
        self.push(own)
        if bearing is None or bearing.t_s >= own.t_s - _TIME_MATCH_S:
            return bearing
        then = self._at(bearing.t_s)
        if then is None:
            return bearing
        los_n = rotate_transposed(
            body_from_ned_rows(*then), *line_of_sight_xyz(bearing.azimuth_rad, bearing.elevation_rad)
        )
        los_now = rotate(body_from_ned_rows(own.roll_rad, own.pitch_rad, own.yaw_rad), *los_n)
        azimuth, elevation = bearing_from_body_xyz(*los_now)
        return Bearing(t_s=own.t_s, azimuth_rad=azimuth, elevation_rad=elevation, size_rad=bearing.size_rad)

    def clear(self) -> None:
        self._frames.clear()
