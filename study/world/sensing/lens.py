"""Lens distortion of the camera sensor: OpenCV's radial/tangential (Brown-Conrady) model on the pinhole camera.

The ideal camera is ``saa_core.camera.PinholeCamera``; its intrinsic matrix ``K`` acts on optical-frame coordinates
``[y_b, z_b, x_b]`` (right, down, forward). With distortion the normalized ideal point ``(x, y) = (y_b, z_b) / x_b``
moves to ``(x_d, y_d)`` by OpenCV's model with ``distCoeffs = (k1, k2, p1, p2, k3)`` and the pixel is
``K @ [x_d, y_d, 1]``. Forward: ``cv2.projectPoints``; inverse: ``cv2.undistortPoints`` with ``P = K`` (result in
ideal pixels) and enough iterations to converge: OpenCV's default of 5 fixed iterations is up to 8 px off (3.2 px
reprojected) near the left and right edges of the wide-angle preset; see ``UNDISTORT_CRITERIA``.

The polynomial model is only meaningful where the radial mapping ``r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6)`` is
increasing: beyond its first maximum ("fold") points far off axis would map back into the image. ``fold_radius``
finds that radius; the sensor treats rays beyond it as not imaged, and ``check_distortion`` rejects coefficient sets
whose fold lies inside the image or whose undistortion does not converge there.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from saa_core.camera import PinholeCamera

# Iterate cv2.undistortPoints to a reprojection error of 1e-10 px, at most 100 iterations. For the wide-angle preset
# the result is within 1e-10 px (reprojected) everywhere in the image, corners included (measured on a 193 x 109 grid;
# about 30 iterations are needed at the worst points; tests/test_sensor.py).
UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10)

# Largest reprojection error (px) accepted when checking that undistortion converges over the image.
UNDISTORT_CHECK_TOL_PX = 1e-6

_ZERO3 = np.zeros(3)


def fold_radius(k1: float, k2: float, k3: float) -> float:
    """Smallest normalized ideal radius where ``d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)]`` vanishes (inf if never)."""
    # d/dr = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 with s = r^2; find its smallest positive real root in s.
    coeffs = np.array([7.0 * k3, 5.0 * k2, 3.0 * k1, 1.0])
    nonzero = np.flatnonzero(coeffs)
    roots = np.roots(coeffs[nonzero[0] :]) if nonzero[0] < 3 else np.array([])
    real = roots[np.abs(roots.imag) <= 1e-12 * np.maximum(1.0, np.abs(roots.real))].real
    positive = real[real > 0.0]
    return math.sqrt(float(positive.min())) if positive.size else math.inf


def radial_map(r: float, k1: float, k2: float, k3: float) -> float:
    """Distorted normalized radius of an ideal normalized radius (radial part of the model only)."""
    s = r * r
    return r * (1.0 + s * (k1 + s * (k2 + s * k3)))


class Lens:
    """The camera's optics: ideal pinhole ``K`` plus optional OpenCV distortion; all arrays precomputed once."""

    def __init__(self, camera: PinholeCamera, dist_coeffs: tuple[float, float, float, float, float] | None) -> None:
        self.camera = camera
        self.K = camera.camera_matrix()
        self.enabled = dist_coeffs is not None
        self.dist = np.array(dist_coeffs if dist_coeffs is not None else (0.0,) * 5, dtype=float)
        k1, k2, _, _, k3 = self.dist
        self.fold_radius = fold_radius(k1, k2, k3) if self.enabled else math.inf
        self._obj = np.zeros((1, 3))  # reused buffer for one object point
        self._px = np.zeros((1, 1, 2))  # reused buffer for one pixel

    def project(self, p_b: np.ndarray) -> tuple[float, float] | None:
        """Pixel ``(u_px, v_px)`` of a body-frame point as imaged (distorted if enabled); None if not imaged.

        Not imaged: behind or beside the camera (``x_b <= 0``) or, with distortion, beyond the fold radius. The caller
        checks whether the pixel lies inside the image.
        """
        x_b, y_b, z_b = float(p_b[0]), float(p_b[1]), float(p_b[2])
        if x_b <= 0.0:
            return None
        if not self.enabled:
            u, v = self.camera.bearing_to_pixel(math.atan2(y_b, x_b), math.atan2(-z_b, math.hypot(x_b, y_b)))
            return float(u), float(v)
        if math.hypot(y_b, z_b) >= self.fold_radius * x_b:
            return None
        self._obj[0, 0], self._obj[0, 1], self._obj[0, 2] = y_b, z_b, x_b
        pixels, _ = cv2.projectPoints(self._obj, _ZERO3, _ZERO3, self.K, self.dist)
        return float(pixels[0, 0, 0]), float(pixels[0, 0, 1])

    def undistort(self, u_px: float, v_px: float) -> tuple[float, float]:
        """Ideal (pinhole) pixel of an imaged pixel; the identity when distortion is off."""
        if not self.enabled:
            return float(u_px), float(v_px)
        self._px[0, 0, 0], self._px[0, 0, 1] = u_px, v_px
        ideal = cv2.undistortPoints(self._px, self.K, self.dist, P=self.K, criteria=UNDISTORT_CRITERIA)
        return float(ideal[0, 0, 0]), float(ideal[0, 0, 1])

    def undistort_many(self, pixels: np.ndarray) -> np.ndarray:
        """Vectorized ``undistort`` for an (N, 2) array of pixels."""
        pts = np.ascontiguousarray(pixels, dtype=float).reshape(-1, 1, 2)
        if not self.enabled:
            return pts.reshape(-1, 2).copy()
        return cv2.undistortPoints(pts, self.K, self.dist, P=self.K, criteria=UNDISTORT_CRITERIA).reshape(-1, 2)

    def distort_ideal_many(self, ideal_pixels: np.ndarray) -> np.ndarray:
        """Imaged pixels of (N, 2) ideal pixels (inverse of ``undistort_many``)."""
        ideal = np.asarray(ideal_pixels, dtype=float).reshape(-1, 2)
        if not self.enabled:
            return ideal.copy()
        normalized = (ideal - self.K[:2, 2]) / np.diag(self.K)[:2]
        obj = np.column_stack([normalized, np.ones(len(normalized))])
        pixels, _ = cv2.projectPoints(obj, _ZERO3, _ZERO3, self.K, self.dist)
        return pixels.reshape(-1, 2)

    def undistortion_residual_px(self, n_u: int = 49, n_v: int = 28) -> float:
        """Largest reprojection error (px) of ``undistort`` over an ``n_u x n_v`` grid spanning the whole image."""
        uu, vv = np.meshgrid(np.linspace(0.0, self.camera.width_px, n_u), np.linspace(0.0, self.camera.height_px, n_v))
        pixels = np.column_stack([uu.ravel(), vv.ravel()])
        back = self.distort_ideal_many(self.undistort_many(pixels))
        return float(np.max(np.hypot(*(back - pixels).T)))


def check_distortion(camera: PinholeCamera, dist_coeffs: tuple[float, float, float, float, float]) -> str | None:
    """Why this distortion is unusable on this camera's image, or None if it is fine.

    Unusable: the radial mapping folds inside the image (its largest distorted radius is below the radius of the
    farthest image corner), or undistortion does not converge over the image.
    """
    k1, k2, _, _, k3 = dist_coeffs
    r_fold = fold_radius(k1, k2, k3)
    corner_r = math.hypot(camera.cx_px / camera.fx_px, camera.cy_px / camera.fy_px)
    if math.isfinite(r_fold) and radial_map(r_fold, k1, k2, k3) <= corner_r:
        return (
            f"the radial mapping folds back at normalized radius {r_fold:.3f} (distorted radius "
            f"{radial_map(r_fold, k1, k2, k3):.3f}), inside the image (corner radius {corner_r:.3f})"
        )
    residual_px = Lens(camera, dist_coeffs).undistortion_residual_px()
    if not residual_px <= UNDISTORT_CHECK_TOL_PX:
        return f"undistortion does not converge in the image (residual {residual_px:.3g} px)"
    return None


def pinhole_fov_for_visible_fov(
    visible_hfov_rad: float, visible_vfov_rad: float, k1: float, k2: float, k3: float
) -> tuple[float, float]:
    """Pinhole (``K``) fields of view that make the *distorted* image span the given fields on its axes.

    A ray at half-angle ``a`` on the horizontal axis has normalized ideal radius ``tan(a)``; it lands on the image edge
    when its distorted radius equals ``(W / 2) / fx = tan(hfov_K / 2)``. Likewise vertically.
    """
    half_h = math.atan(radial_map(math.tan(visible_hfov_rad / 2.0), k1, k2, k3))
    half_v = math.atan(radial_map(math.tan(visible_vfov_rad / 2.0), k1, k2, k3))
    return 2.0 * half_h, 2.0 * half_v
