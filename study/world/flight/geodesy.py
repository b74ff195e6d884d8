"""WGS-84 geodesy for the local NED frame: geodetic <-> ECEF, and the origin's exact local tangent plane."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# WGS-84, the ellipsoid of JSBSim's default planet
_A_M = 6378137.0
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)


@dataclass(frozen=True)
class GeodeticOrigin:
    """Origin of the local NED frame: geodetic latitude, longitude, height above the WGS-84 ellipsoid."""

    lat_rad: float = math.radians(47.0)
    lon_rad: float = math.radians(8.0)
    height_m: float = 1000.0
    terrain_height_m: float = 0.0  # flat terrain below the whole frame (ground-contact check)


def ecef_from_geodetic(lat_rad: float, lon_rad: float, h_m: float) -> np.ndarray:
    n = _A_M / math.sqrt(1.0 - _E2 * math.sin(lat_rad) ** 2)
    return np.array(
        [
            (n + h_m) * math.cos(lat_rad) * math.cos(lon_rad),
            (n + h_m) * math.cos(lat_rad) * math.sin(lon_rad),
            (n * (1.0 - _E2) + h_m) * math.sin(lat_rad),
        ]
    )


def geodetic_from_ecef(ecef_m: np.ndarray) -> tuple[float, float, float]:
    """(lat, lon, h) by fixed-point iteration on latitude; sub-millimetre after a few iterations near the surface."""
    x, y, z = (float(c) for c in ecef_m)
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - _E2))
    h = 0.0
    for _ in range(6):
        n = _A_M / math.sqrt(1.0 - _E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1.0 - _E2 * n / (n + h)))
    return lat, lon, h


def rotation_ned_from_ecef(lat_rad: float, lon_rad: float) -> np.ndarray:
    sl, cl = math.sin(lat_rad), math.cos(lat_rad)
    so, co = math.sin(lon_rad), math.cos(lon_rad)
    return np.array([[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])


class LocalFrame:
    """The origin's local tangent plane (NED)."""

    def __init__(self, origin: GeodeticOrigin):
        self.origin = origin
        self._ecef0 = ecef_from_geodetic(origin.lat_rad, origin.lon_rad, origin.height_m)
        self._R_ne = rotation_ned_from_ecef(origin.lat_rad, origin.lon_rad)
        # the same as floats: the per-sample conversion and the in-JSBSim line guidance's frame
        self.ecef0_xyz_m: tuple[float, float, float] = tuple(float(c) for c in self._ecef0)
        self.ned_from_ecef_rows: tuple[tuple[float, float, float], ...] = tuple(
            tuple(float(c) for c in row) for row in self._R_ne
        )

    def ned_from_ecef(self, ecef_m: np.ndarray) -> np.ndarray:
        return self._R_ne @ (np.asarray(ecef_m, dtype=float) - self._ecef0)

    def ned_tuple_from_ecef(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
        """``ned_from_ecef`` in plain floats (the per-sample path; several times faster than numpy for 3-vectors)."""
        x0, y0, z0 = self.ecef0_xyz_m
        dx, dy, dz = x_m - x0, y_m - y0, z_m - z0
        (a, b, c), (d, e, f), (g, h, i) = self.ned_from_ecef_rows
        return a * dx + b * dy + c * dz, d * dx + e * dy + f * dz, g * dx + h * dy + i * dz

    def geodetic_from_ned(self, ned_m) -> tuple[float, float, float]:
        return geodetic_from_ecef(self._ecef0 + self._R_ne.T @ np.asarray(ned_m, dtype=float))

    def ned_from_geodetic(self, lat_rad: float, lon_rad: float, h_m: float) -> np.ndarray:
        return self.ned_from_ecef(ecef_from_geodetic(lat_rad, lon_rad, h_m))
