"""Read-outs of an ``EncounterLog`` arranged for drawing: plot axes, planned path, envelope snapshots.

Nothing here flies or filters: every value is a logged array re-arranged (NED -> east/north/altitude), an
interpolation of logged samples at a logged metric's time, or an ``EnvelopeShape`` rebuilt from the logged
centre, radius, bearing rate and semi-axes so its boundary can be drawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from saa_core.camera import PinholeCamera
from saa_core.envelope import EnvelopeShape

DEFAULT_HFOV_RAD = math.radians(110.0)
DEFAULT_VFOV_RAD = math.radians(70.0)


def east_north_altitude(position_ned_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plot axes from NED positions: east (m), north (m), altitude = -z (m)."""
    p = np.asarray(position_ned_m, dtype=float)
    return p[:, 1], p[:, 0], -p[:, 2]


def position_at(t_s: np.ndarray, position_ned_m: np.ndarray, t_query_s: float) -> np.ndarray:
    """NED position linearly interpolated between the logged samples at ``t_query_s``."""
    p = np.asarray(position_ned_m, dtype=float)
    return np.array([np.interp(t_query_s, t_s, p[:, i]) for i in range(3)])


def planned_path_ned_m(log, margin_m: float = 50.0) -> np.ndarray:
    """(2, 3) end points of the planned straight path, spanning the host's along-track extent."""
    d = np.asarray(log.path_direction_ned, dtype=float)
    d = d / np.linalg.norm(d)
    origin = np.asarray(log.path_origin_ned_m, dtype=float)
    along = (np.asarray(log.host_position_ned_m, dtype=float) - origin) @ d
    along = along[np.isfinite(along)]
    lo, hi = (float(along.min()), float(along.max())) if along.size else (0.0, 1.0)
    return np.stack([origin + (lo - margin_m) * d, origin + (hi + margin_m) * d])


def separation_m(log) -> np.ndarray:
    """3-D distance between the aircraft at each logged frame."""
    rel = np.asarray(log.intruder_position_ned_m, dtype=float) - np.asarray(log.host_position_ned_m, dtype=float)
    return np.linalg.norm(rel, axis=1)


def horizontal_vertical_separation_m(log) -> tuple[np.ndarray, np.ndarray]:
    rel = np.asarray(log.intruder_position_ned_m, dtype=float) - np.asarray(log.host_position_ned_m, dtype=float)
    return np.hypot(rel[:, 0], rel[:, 1]), np.abs(rel[:, 2])


def mode_runs(t_s: np.ndarray, modes: list[str]) -> list[tuple[str, float, float]]:
    """Contiguous runs of one mode as (mode, start, stop); the last run ends one frame after the last sample."""
    t = np.asarray(t_s, dtype=float)
    if t.size == 0:
        return []
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.1
    runs = []
    start = 0
    for k in range(1, len(modes) + 1):
        if k == len(modes) or modes[k] != modes[start]:
            stop = float(t[k]) if k < len(t) else float(t[-1]) + dt
            runs.append((modes[start], float(t[start]), stop))
            start = k
    return runs


def envelope_valid(log) -> np.ndarray:
    """Frames where an envelope was logged (finite centre and a positive radius)."""
    centre = np.asarray(log.envelope_centre_rad, dtype=float)
    radius = np.asarray(log.envelope_radius_rad, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.all(np.isfinite(centre), axis=1) & np.isfinite(radius) & (radius > 0)


def envelope_shape_at(log, k: int) -> EnvelopeShape:
    """The envelope of frame ``k`` rebuilt from its logged centre, radius, bearing rate and semi-major axis.

    The look-ahead ``alpha`` is recovered from the logged ``a = r (1 + alpha |q_dot|)`` so the drawn shape has
    exactly the logged semi-axes.
    """
    centre = np.asarray(log.envelope_centre_rad[k], dtype=float)
    radius = float(log.envelope_radius_rad[k])
    q_dot = np.nan_to_num(np.asarray(log.envelope_q_dot_rad_s[k], dtype=float))
    a = float(log.envelope_a_rad[k])
    ellipse = bool(log.envelope_ellipse[k])
    speed = float(np.hypot(*q_dot))
    alpha = 0.0
    if ellipse and speed > 0.0 and math.isfinite(a):
        alpha = max(a / radius - 1.0, 0.0) / speed
    return EnvelopeShape(centre_rad=centre, radius_rad=radius, q_dot_rad_s=q_dot, alpha_s=alpha, ellipse_active=ellipse)


@dataclass(frozen=True)
class Snapshot:
    index: int
    t_s: float
    label: str  # why this frame: first detection, avoidance start, during avoidance, ...


def envelope_snapshots(log, n: int = 5) -> list[Snapshot]:
    """Frames to draw like the paper's Figure 16: first detection, avoidance start, then frames during avoidance.

    Without an avoidance manoeuvre the frames are spread over the time an envelope existed.
    """
    valid = np.nonzero(envelope_valid(log))[0]
    if valid.size == 0:
        return []
    t = np.asarray(log.t_s, dtype=float)
    chosen: dict[int, str] = {int(valid[0]): "first detection"}
    active = np.nonzero(np.asarray(log.saa_active, dtype=bool) & envelope_valid(log))[0]
    if active.size:
        chosen.setdefault(int(active[0]), "avoidance start")
        rest = active[active > active[0]]
        if rest.size:
            picks = np.unique(rest[np.linspace(0, rest.size - 1, max(n - len(chosen), 1)).round().astype(int)])
            for k in picks:
                chosen.setdefault(int(k), "during avoidance")
    else:
        picks = np.unique(valid[np.linspace(0, valid.size - 1, n).round().astype(int)])
        for k in picks:
            chosen.setdefault(int(k), "tracking")
    keys = sorted(chosen)[:n]
    return [Snapshot(index=k, t_s=float(t[k]), label=chosen[k]) for k in keys]


def fov_outline_rad(scenario, n: int = 60) -> np.ndarray:
    """(M, 2) azimuth/elevation of the image border: the camera's field of view in the bearing plane.

    The border of a pinhole image is not a rectangle in azimuth/elevation: the left/right edges are lines of
    constant azimuth (+-hfov/2) but the top/bottom edges curve down towards the corners.
    """
    sensor = getattr(scenario, "sensor", None)
    hfov = float(getattr(sensor, "hfov_rad", DEFAULT_HFOV_RAD))
    vfov = float(getattr(sensor, "vfov_rad", DEFAULT_VFOV_RAD))
    cam = PinholeCamera(width_px=2.0, height_px=2.0, hfov_rad=hfov, vfov_rad=vfov)
    s = np.linspace(0.0, 2.0, n)
    u = np.concatenate([s, np.full(n, 2.0), s[::-1], np.zeros(n)])
    v = np.concatenate([np.zeros(n), s, np.full(n, 2.0), s[::-1]])
    az, el = cam.pixel_to_bearing(u, v)
    return np.stack([az, el], axis=1)


def fov_half_angles_rad(scenario) -> tuple[float, float]:
    sensor = getattr(scenario, "sensor", None)
    return (
        float(getattr(sensor, "hfov_rad", DEFAULT_HFOV_RAD)) / 2.0,
        float(getattr(sensor, "vfov_rad", DEFAULT_VFOV_RAD)) / 2.0,
    )
