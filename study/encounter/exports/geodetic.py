"""Both aircraft of an encounter log in geodetic coordinates: latitude, longitude (deg) and altitude MSL (m).

The log's positions are in the local NED frame of the scenario's geodetic origin (``[origin]``), the exact local
tangent plane of ``study.world.flight.geodesy`` in which JSBSim flies; the kinematic reference flies in the same
frame. Altitude MSL is the height above the WGS-84 ellipsoid, which is JSBSim's sea level (no geoid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from study.world.flight.geodesy import GeodeticOrigin, LocalFrame

ROLES = ("host", "intruder")


@dataclass(frozen=True)
class GeodeticTrack:
    """One aircraft's logged track: time (s), latitude and longitude (deg), altitude MSL (m), NED (m), attitude."""

    t_s: np.ndarray
    latitude_deg: np.ndarray
    longitude_deg: np.ndarray
    altitude_msl_m: np.ndarray
    position_ned_m: np.ndarray
    euler_rad: np.ndarray  # roll, pitch, yaw (3-2-1), rad


def scenario_frame(scenario) -> LocalFrame:
    """The local NED frame of a scenario's geodetic origin."""
    return LocalFrame(
        GeodeticOrigin(
            lat_rad=math.radians(scenario.origin_lat_deg),
            lon_rad=math.radians(scenario.origin_lon_deg),
            height_m=scenario.origin_height_m,
        )
    )


def _geodetic(frame: LocalFrame, ned_m: np.ndarray) -> np.ndarray:
    """(n, 3) NED -> (n, 3) latitude (deg), longitude (deg), height (m); NaN rows stay NaN."""
    out = np.full((len(ned_m), 3), np.nan)
    for k, p in enumerate(ned_m):
        if np.all(np.isfinite(p)):
            lat, lon, h = frame.geodetic_from_ned(p)
            out[k] = math.degrees(lat), math.degrees(lon), h
    return out


def geodetic_tracks(result) -> dict[str, GeodeticTrack]:
    """``{"host": ..., "intruder": ...}`` of an ``EncounterResult``."""
    log, frame = result.log, scenario_frame(result.scenario)
    t = np.asarray(log.t_s, dtype=float)
    tracks = {}
    for role in ROLES:
        ned = np.asarray(getattr(log, f"{role}_position_ned_m"), dtype=float).reshape(-1, 3)
        geo = _geodetic(frame, ned)
        euler = np.asarray(getattr(log, f"{role}_euler_rad"), dtype=float).reshape(-1, 3)
        tracks[role] = GeodeticTrack(t, geo[:, 0], geo[:, 1], geo[:, 2], ned, euler)
    return tracks


def geodetic_columns(result) -> dict[str, np.ndarray]:
    """The time series' geodetic columns: ``host_latitude_deg``, ``host_longitude_deg``, ``host_altitude_msl_m``
    and the same for the intruder."""
    cols = {}
    for role, track in geodetic_tracks(result).items():
        cols[f"{role}_latitude_deg"] = track.latitude_deg
        cols[f"{role}_longitude_deg"] = track.longitude_deg
        cols[f"{role}_altitude_msl_m"] = track.altitude_msl_m
    return cols


def ground_velocity_ned_m_s(t_s: np.ndarray, position_ned_m: np.ndarray) -> np.ndarray:
    """(n, 3) ground velocity from the logged positions: second-order central differences inside, one-sided at
    the ends (``numpy.gradient``); exact for straight, steady flight."""
    if len(t_s) < 2:
        return np.zeros((len(t_s), 3))
    return np.gradient(np.asarray(position_ned_m, dtype=float), np.asarray(t_s, dtype=float), axis=0)
