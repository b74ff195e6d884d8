"""Path following while the SAA is inactive: the pre-defined trajectory T(t) as a line or a waypoint polyline.

Law: carrot chasing. The carrot is the point of the path a look-ahead distance ``L`` beyond the host's
projection on it; the host steers its velocity vector towards it, course and flight-path angle separately:

    yaw rate   r = k_chi * wrap(chi_d - chi) * cos(pitch)    (zero roll: yaw_dot = r / cos(pitch))
    pitch rate q = k_gamma * (gamma_d - gamma)

with ``chi``, ``gamma`` the course and flight-path angle of the inertial velocity (so sideslip and angle of
attack of a 6-DOF model do not bias the track). On a straight line, ``chi_d - chi_path = -atan(y / L)``
(``y`` the cross-track error), so for small errors ``y'' + k y' + k (V / L) y = 0``: with ``L = V * lookahead_s``
this is critically damped at ``k = 4 / lookahead_s`` -- the defaults (8 s, 0.5 1/s) sit there.

Return waypoint. The SAA's RETURN law (eq. 17) points the nose at a point ``P^d`` of T(t). We hand it the point
``return_lookahead_m`` ahead of the host's projection: aiming at the foot of the perpendicular would make the
host cross the path at right angles and overshoot; aiming far ahead rejoins at a shallow angle. 300 m is 15 s of
flight at 20 m/s, about twice the path-following look-ahead, so RETURN rejoins more gently than the path law and
the hand-over to path following at DONE is smooth.
"""

from __future__ import annotations

import math

import numpy as np

from saa_core.conventions import wrap_pi
from saa_core.types import floats
from study.world.flight.state import AircraftState


def _point(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be a finite (3,) NED position in m, got {value!r}")
    return arr


def _positive(name: str, value) -> float:
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return x


class WaypointPath:
    """Polyline through NED waypoints (m); flown from the first to the last, extended straight beyond the last."""

    def __init__(self, points_ned_m) -> None:
        pts = np.asarray(points_ned_m, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2 or not np.isfinite(pts).all():
            raise ValueError("points_ned_m must be a finite (N >= 2, 3) array of NED positions in m")
        seg = np.diff(pts, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        if np.any(lengths <= 0.0):
            raise ValueError("points_ned_m must not repeat consecutive waypoints")
        self.points_ned_m = pts
        self._dirs = seg / lengths[:, None]
        self._lengths = lengths
        self._s0 = np.concatenate([[0.0], np.cumsum(lengths)])  # arc length at each waypoint

    def project(self, position_ned_m) -> tuple[float, np.ndarray]:
        """Arc length of the nearest path point and that point. The last segment extends beyond its end."""
        p = _point("position_ned_m", position_ned_m)
        best = (math.inf, 0.0, self.points_ned_m[0])
        n = len(self._lengths)
        for k in range(n):
            along = float((p - self.points_ned_m[k]) @ self._dirs[k])
            upper = math.inf if k == n - 1 else self._lengths[k]
            lower = -math.inf if k == 0 else 0.0
            along = min(max(along, lower), upper)
            foot = self.points_ned_m[k] + along * self._dirs[k]
            dist = float(np.linalg.norm(p - foot))
            if dist < best[0]:
                best = (dist, self._s0[k] + along, foot)
        return best[1], best[2]

    def along_m(self, position_ned_m) -> float:
        """Arc length of the nearest path point (``project``'s first value)."""
        return self.project(position_ned_m)[0]

    def point_at(self, s_m: float) -> np.ndarray:
        """Path point at arc length ``s_m`` (straight extensions before the first and after the last waypoint)."""
        k = int(np.clip(np.searchsorted(self._s0, s_m, side="right") - 1, 0, len(self._lengths) - 1))
        return self.points_ned_m[k] + (s_m - self._s0[k]) * self._dirs[k]

    def cross_track_m(self, position_ned_m) -> float:
        """3-D distance from the path."""
        _, foot = self.project(position_ned_m)
        return float(np.linalg.norm(_point("position_ned_m", position_ned_m) - foot))


class StraightPath(WaypointPath):
    """Infinite straight line through ``point_ned_m`` along course ``course_rad``, climbing at ``flight_path_rad``."""

    def __init__(self, point_ned_m, course_rad: float, flight_path_rad: float = 0.0) -> None:
        p = _point("point_ned_m", point_ned_m)
        for name, v in (("course_rad", course_rad), ("flight_path_rad", flight_path_rad)):
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        if abs(flight_path_rad) >= math.pi / 2:
            raise ValueError(f"flight_path_rad must lie in (-pi/2, pi/2), got {flight_path_rad!r}")
        cg = math.cos(flight_path_rad)
        direction = np.array([cg * math.cos(course_rad), cg * math.sin(course_rad), -math.sin(flight_path_rad)])
        self.course_rad = float(course_rad)
        self.flight_path_rad = float(flight_path_rad)
        super().__init__(np.vstack([p, p + direction]))
        # the line as floats: the per-frame projection in scalar math (cheaper than 3-element arrays)
        self._p0 = tuple(float(x) for x in p)
        self._d = tuple(float(x) for x in self._dirs[0])

    def project(self, position_ned_m) -> tuple[float, np.ndarray]:
        s = self._along(position_ned_m)
        return s, self.point_at(s)

    def along_m(self, position_ned_m) -> float:
        return self._along(position_ned_m)

    def _along(self, position_ned_m) -> float:
        (x0, y0, z0), (dx, dy, dz) = self._p0, self._d
        try:
            x, y, z = floats(position_ned_m)
        except (TypeError, ValueError):
            x = y = z = math.nan
        if not math.isfinite(x + y + z):
            _point("position_ned_m", position_ned_m)  # the same one-line error as a polyline's
        return (x - x0) * dx + (y - y0) * dy + (z - z0) * dz

    def point_at(self, s_m: float) -> np.ndarray:
        (x0, y0, z0), (dx, dy, dz) = self._p0, self._d
        return np.array((x0 + s_m * dx, y0 + s_m * dy, z0 + s_m * dz))


class PathFollower:
    """Rate commands that keep an ``AircraftState`` on a path; saturated like the SAA's commands."""

    def __init__(
        self,
        path: WaypointPath,
        lookahead_s: float = 8.0,
        min_lookahead_m: float = 50.0,
        course_gain_1_s: float = 0.5,
        flight_path_gain_1_s: float = 0.5,
        return_lookahead_m: float = 300.0,
        pitch_rate_limit_rad_s: float = 0.35,
        yaw_rate_limit_rad_s: float = 0.35,
    ) -> None:
        if not isinstance(path, WaypointPath):
            raise ValueError(f"path must be a WaypointPath or StraightPath, got {type(path).__name__}")
        self.path = path
        self.lookahead_s = _positive("lookahead_s", lookahead_s)
        self.min_lookahead_m = _positive("min_lookahead_m", min_lookahead_m)
        self.course_gain_1_s = _positive("course_gain_1_s", course_gain_1_s)
        self.flight_path_gain_1_s = _positive("flight_path_gain_1_s", flight_path_gain_1_s)
        self.return_lookahead_m = _positive("return_lookahead_m", return_lookahead_m)
        self.pitch_rate_limit_rad_s = _positive("pitch_rate_limit_rad_s", pitch_rate_limit_rad_s)
        self.yaw_rate_limit_rad_s = _positive("yaw_rate_limit_rad_s", yaw_rate_limit_rad_s)

    def carrot(self, position_ned_m, lookahead_m: float) -> np.ndarray:
        return self.path.point_at(self.path.along_m(position_ned_m) + lookahead_m)

    def return_waypoint(self, position_ned_m) -> np.ndarray:
        """P^d for the SAA's RETURN law: the path point ``return_lookahead_m`` ahead of the host's projection."""
        return self.carrot(position_ned_m, self.return_lookahead_m)

    def cross_track_m(self, position_ned_m) -> float:
        return self.path.cross_track_m(position_ned_m)

    def command(self, state: AircraftState) -> tuple[float, float]:
        """``(pitch_rate_rad_s, yaw_rate_rad_s)`` towards the carrot."""
        v = np.asarray(state.velocity_ned_m_s, dtype=float)
        if v.shape != (3,) or not np.isfinite(v).all():
            raise ValueError(f"state.velocity_ned_m_s must be a finite (3,) vector, got {state.velocity_ned_m_s!r}")
        ground = math.hypot(v[0], v[1])
        speed = float(np.linalg.norm(v))
        if speed <= 0.0:
            raise ValueError("state.velocity_ned_m_s is zero; course and flight path are undefined")
        lookahead_m = max(self.min_lookahead_m, speed * self.lookahead_s)
        to_carrot = self.carrot(state.position_ned_m, lookahead_m) - np.asarray(state.position_ned_m, dtype=float)
        chi_d = math.atan2(to_carrot[1], to_carrot[0])
        gamma_d = math.atan2(-to_carrot[2], math.hypot(to_carrot[0], to_carrot[1]))
        chi = math.atan2(v[1], v[0])
        gamma = math.atan2(-v[2], ground)
        yaw_rate = self.course_gain_1_s * wrap_pi(chi_d - chi) * math.cos(state.pitch_rad)
        pitch_rate = self.flight_path_gain_1_s * (gamma_d - gamma)
        return (
            float(np.clip(pitch_rate, -self.pitch_rate_limit_rad_s, self.pitch_rate_limit_rad_s)),
            float(np.clip(yaw_rate, -self.yaw_rate_limit_rad_s, self.yaw_rate_limit_rad_s)),
        )


class RouteFollower:
    """A waypoint path flown segment by segment: each segment is a ``StraightPath`` flown by its own
    ``PathFollower`` (so the in-JSBSim line guidance, which flies straight lines, flies it too).

    Segment switching: from segment k to k + 1 once the host's along-track distance to waypoint k + 1 is at most
    the follower's look-ahead distance ``L = max(min_lookahead_m, V * lookahead_s)``, i.e. when the carrot of
    segment k would pass the waypoint (what the carrot on the polyline does); never back. The SAA's return waypoint
    is taken on the whole polyline (``return_lookahead_m`` ahead of the projection, round the corners).
    """

    def __init__(self, path: WaypointPath, **follower_options) -> None:
        if not isinstance(path, WaypointPath) or isinstance(path, StraightPath):
            raise ValueError("RouteFollower needs a WaypointPath of two or more waypoints")
        self.path = path
        pts = path.points_ned_m
        self.segments = []
        for k in range(len(pts) - 1):
            d = pts[k + 1] - pts[k]
            line = StraightPath(pts[k], math.atan2(d[1], d[0]), math.atan2(-d[2], math.hypot(d[0], d[1])))
            self.segments.append(PathFollower(line, **follower_options))
        self.polyline = PathFollower(path, **follower_options)
        self.return_lookahead_m = self.polyline.return_lookahead_m
        self.index = 0
        self.switch_times_s: list[float] = []  # when each switch happened (for the log and the tests)

    def switch_distance_m(self, speed_m_s: float) -> float:
        first = self.segments[0]
        return max(first.min_lookahead_m, speed_m_s * first.lookahead_s)

    def to_go_m(self, position_ned_m, k: int | None = None) -> float:
        """Along-track distance from the host's projection on segment k (default the active one) to its end."""
        k = self.index if k is None else k
        p = _point("position_ned_m", position_ned_m)
        start, end = self.path.points_ned_m[k], self.path.points_ned_m[k + 1]
        d = (end - start) / np.linalg.norm(end - start)
        return float((end - p) @ d)

    def active(self, state: AircraftState) -> PathFollower:
        """The follower of the segment to fly now (switching as the class docstring says)."""
        speed = float(np.linalg.norm(np.asarray(state.velocity_ned_m_s, dtype=float)))
        while self.index < len(self.segments) - 1 and self.to_go_m(state.position_ned_m) <= self.switch_distance_m(
            speed
        ):
            self.index += 1
            self.switch_times_s.append(float(state.t_s))
        return self.segments[self.index]

    def command(self, state: AircraftState) -> tuple[float, float]:
        return self.active(state).command(state)

    def return_waypoint(self, position_ned_m) -> np.ndarray:
        return self.polyline.return_waypoint(position_ned_m)

    def cross_track_m(self, position_ned_m) -> float:
        return self.path.cross_track_m(position_ned_m)
