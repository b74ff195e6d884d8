"""Python side of the straight-line guidance in JSBSim (``aircraft/host_uav/Systems/line_guidance.xml``).

The XML system runs ``study.world.flight.guidance.PathFollower.command`` on a ``StraightPath`` inside JSBSim, once per
0.1 s, and writes the rate autopilot's commands; this module writes the line, the frame and the follower's
parameters once, and switches the law on and off. A model without the system keeps the Python law.
"""

from __future__ import annotations

import math

from study.world.flight import properties as P
from study.world.flight.geodesy import LocalFrame
from study.world.flight.guidance import PathFollower, StraightPath

GUIDANCE_STEPS = 12  # the channel's execrate: every 12th JSBSim step after a reset, 10 Hz at 120 Hz


def has_line_guidance(fdm) -> bool:
    return P.has_all(fdm, P.GUIDANCE)


class LineGuidance:
    """Writes one straight line and a ``PathFollower``'s parameters to the model's ``guide/`` properties."""

    def __init__(self, io: P.PropertyIO, frame: LocalFrame) -> None:
        self.io = io
        for prop, value in zip(P.GUIDE_RNE, (c for row in frame.ned_from_ecef_rows for c in row), strict=True):
            io.write(prop, value)
        for prop, value in zip(P.GUIDE_ECEF0, frame.ecef0_xyz_m, strict=True):
            io.write(prop, value)
        self.enabled = False
        self.follower: PathFollower | None = None

    def fly(self, follower: PathFollower, t0_s: float, wind_ned_m_s=(0.0, 0.0, 0.0), enabled: bool = True) -> None:
        """Fly ``follower``'s straight path (from now on if ``enabled``); the path drifts with ``wind_ned_m_s``
        from ``t0_s`` (the JSBSim sim time of the encounter's t = 0)."""
        path = follower.path
        if not isinstance(path, StraightPath):
            raise ValueError(f"line guidance in JSBSim flies a StraightPath, got {type(path).__name__}")
        io = self.io
        direction = path.points_ned_m[1] - path.points_ned_m[0]
        for props, values in (
            (P.GUIDE_POINT, path.points_ned_m[0]),
            (P.GUIDE_DIR, direction),
            (P.GUIDE_WIND, wind_ned_m_s),
        ):
            for prop, value in zip(props, values, strict=True):
                if not math.isfinite(value):
                    raise ValueError(f"{prop.name}: non-finite value {value!r}")
                io.write(prop, float(value))
        io.write(P.GUIDE_T0, t0_s)
        io.write(P.GUIDE_LOOKAHEAD, follower.lookahead_s)
        io.write(P.GUIDE_MIN_LOOKAHEAD, follower.min_lookahead_m)
        io.write(P.GUIDE_COURSE_GAIN, follower.course_gain_1_s)
        io.write(P.GUIDE_FLIGHT_PATH_GAIN, follower.flight_path_gain_1_s)
        io.write(P.GUIDE_PITCH_LIMIT, follower.pitch_rate_limit_rad_s)
        io.write(P.GUIDE_YAW_LIMIT, follower.yaw_rate_limit_rad_s)
        self.follower = follower
        self.set_enabled(enabled)

    def set_enabled(self, enabled: bool, force: bool = False) -> None:
        if force or enabled != self.enabled:
            self.io.write(P.GUIDE_ENABLED, 1.0 if enabled else 0.0)
            self.enabled = enabled

    def rates(self) -> tuple[float, float]:
        """The law's latest ``(pitch_rate_rad_s, yaw_rate_rad_s)``."""
        return self.io.read(P.GUIDE_PITCH_RATE), self.io.read(P.GUIDE_YAW_RATE)
