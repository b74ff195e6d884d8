"""Pinhole camera on the body x axis: bearings (azimuth, elevation) <-> pixels (u, v).

Follows ``saa_core.conventions``: origin at the top-left corner, ``u`` right, ``v`` down, principal point at the
image centre, ``u = cx + fx * y_b / x_b`` and ``v = cy + fy * z_b / x_b``. With the unit line of sight
``[cos(el) cos(az), cos(el) sin(az), -sin(el)]`` this gives ``u = cx + fx tan(az)`` and
``v = cy - fy tan(el) / cos(az)``, valid only in front of the camera (``x_b > 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _finite_array(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _floats(a, b) -> bool:
    """True when both values are floats (Python or numpy scalars): the per-frame case, done with ``math``."""
    return isinstance(a, float) and isinstance(b, float)


def _finite_floats(names: tuple[str, str], a: float, b: float) -> None:
    if math.isfinite(a + b):  # a NaN or inf in either survives the sum
        return
    for name, value in zip(names, (a, b), strict=True):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")


def _scalar_or_array(arr: np.ndarray):
    """Return a Python scalar for 0-d results so scalar callers get scalars back."""
    return arr.item() if arr.ndim == 0 else arr


@dataclass(frozen=True)
class PinholeCamera:
    """Ideal (undistorted) pinhole camera whose optical axis is the body x axis."""

    width_px: int = 1920
    height_px: int = 1080
    hfov_rad: float = math.radians(110.0)
    vfov_rad: float = math.radians(70.0)

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        for name in ("hfov_rad", "vfov_rad"):
            value = getattr(self, name)
            # tan(fov / 2) must be positive and finite, so the field of view is in (0, pi).
            if not (math.isfinite(value) and 0.0 < value < math.pi):
                raise ValueError(f"{name} must be in (0, pi), got {value!r}")
        # Derived once (not fields: equality, hashing and replace() still see only the four above).
        object.__setattr__(self, "_fx", (self.width_px / 2.0) / math.tan(self.hfov_rad / 2.0))
        object.__setattr__(self, "_fy", (self.height_px / 2.0) / math.tan(self.vfov_rad / 2.0))

    @property
    def fx_px(self) -> float:
        return self._fx

    @property
    def fy_px(self) -> float:
        return self._fy

    @property
    def cx_px(self) -> float:
        return self.width_px / 2.0

    @property
    def cy_px(self) -> float:
        return self.height_px / 2.0

    def camera_matrix(self) -> np.ndarray:
        """OpenCV intrinsic matrix K; it acts on optical-frame coordinates ``[y_b, z_b, x_b]`` (right, down, fwd)."""
        return np.array(
            [
                [self.fx_px, 0.0, self.cx_px],
                [0.0, self.fy_px, self.cy_px],
                [0.0, 0.0, 1.0],
            ]
        )

    def bearing_to_pixel(self, azimuth_rad, elevation_rad):
        """Pixel ``(u_px, v_px)`` of a bearing; raises ValueError for bearings not in front of the camera."""
        if _floats(azimuth_rad, elevation_rad):
            _finite_floats(("azimuth_rad", "elevation_rad"), azimuth_rad, elevation_rad)
            cos_az = math.cos(azimuth_rad)
            if math.cos(elevation_rad) * cos_az <= 0.0:
                raise ValueError("azimuth_rad/elevation_rad: bearing is not in front of the camera (x_b <= 0)")
            return (
                self.width_px / 2.0 + self._fx * math.tan(azimuth_rad),
                self.height_px / 2.0 - self._fy * math.tan(elevation_rad) / cos_az,
            )
        az = _finite_array("azimuth_rad", azimuth_rad)
        el = _finite_array("elevation_rad", elevation_rad)
        forward = np.cos(el) * np.cos(az)  # x_b of the unit line of sight
        if np.any(forward <= 0.0):
            raise ValueError("azimuth_rad/elevation_rad: bearing is not in front of the camera (x_b <= 0)")
        u = self.cx_px + self.fx_px * np.tan(az)
        v = self.cy_px - self.fy_px * np.tan(el) / np.cos(az)
        return _scalar_or_array(u), _scalar_or_array(v)

    def pixel_of_body_xyz(self, x_b: float, y_b: float, z_b: float) -> tuple[float, float] | None:
        """Pixel ``(u_px, v_px)`` of a body-frame point, ``u = cx + fx y_b / x_b``, ``v = cy + fy z_b / x_b``
        (floats, not checked); None behind or beside the camera (``x_b <= 0``). Inside the image only if
        ``contains_pixel``."""
        if x_b <= 0.0:
            return None
        return self.width_px / 2.0 + self._fx * y_b / x_b, self.height_px / 2.0 + self._fy * z_b / x_b

    def pixel_to_bearing(self, u_px, v_px):
        """Bearing ``(azimuth_rad, elevation_rad)`` of the ray through pixel ``(u_px, v_px)``."""
        if _floats(u_px, v_px):
            _finite_floats(("u_px", "v_px"), u_px, v_px)
            y_over_x = (u_px - self.width_px / 2.0) / self._fx
            z_over_x = (v_px - self.height_px / 2.0) / self._fy
            return math.atan(y_over_x), math.atan2(-z_over_x, math.hypot(1.0, y_over_x))
        u = _finite_array("u_px", u_px)
        v = _finite_array("v_px", v_px)
        # Ray direction in body axes, scaled so x_b = 1.
        y_over_x = (u - self.cx_px) / self.fx_px
        z_over_x = (v - self.cy_px) / self.fy_px
        az = np.arctan(y_over_x)
        el = np.arctan2(-z_over_x, np.hypot(1.0, y_over_x))
        return _scalar_or_array(az), _scalar_or_array(el)

    def contains_pixel(self, u_px, v_px):
        """True where the pixel lies inside the closed image rectangle ``[0, W] x [0, H]``."""
        if _floats(u_px, v_px):
            _finite_floats(("u_px", "v_px"), u_px, v_px)
            return 0.0 <= u_px <= self.width_px and 0.0 <= v_px <= self.height_px
        u = _finite_array("u_px", u_px)
        v = _finite_array("v_px", v_px)
        inside = (u >= 0.0) & (u <= self.width_px) & (v >= 0.0) & (v <= self.height_px)
        return _scalar_or_array(inside)

    def in_view(self, azimuth_rad, elevation_rad):
        """True where the bearing is in the field of view: in front of the camera and inside the image."""
        if _floats(azimuth_rad, elevation_rad):
            _finite_floats(("azimuth_rad", "elevation_rad"), azimuth_rad, elevation_rad)
            cos_az = math.cos(azimuth_rad)
            if not math.cos(elevation_rad) * cos_az > 0.0:
                return False
            u = self.width_px / 2.0 + self._fx * math.tan(azimuth_rad)
            v = self.height_px / 2.0 - self._fy * math.tan(elevation_rad) / cos_az
            return 0.0 <= u <= self.width_px and 0.0 <= v <= self.height_px
        az = _finite_array("azimuth_rad", azimuth_rad)
        el = _finite_array("elevation_rad", elevation_rad)
        forward = np.cos(el) * np.cos(az) > 0.0
        # Evaluate the projection only in front; behind, substitute the centre bearing and mask it out.
        az_f = np.where(forward, az, 0.0)
        el_f = np.where(forward, el, 0.0)
        u = self.cx_px + self.fx_px * np.tan(az_f)
        v = self.cy_px - self.fy_px * np.tan(el_f) / np.cos(az_f)
        inside = forward & (u >= 0.0) & (u <= self.width_px) & (v >= 0.0) & (v <= self.height_px)
        return _scalar_or_array(inside)
