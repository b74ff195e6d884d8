"""Parameters of the simulated camera sensor, validated on construction; see ``docs/sensor.md``.

SI units, units in names. ``from_mapping`` reads a TOML ``[sensor]`` table: the field names below, plus
``hfov_deg`` / ``vfov_deg`` (converted once, here) and ``preset = "pinhole" | "wide_angle_action_camera"``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import Any

from saa_core.camera import PinholeCamera
from study.checks import is_real
from study.world.sensing.lens import check_distortion, fold_radius, pinhole_fov_for_visible_fov, radial_map
from study.world.sensing.sensor_profile import BACKGROUNDS, load_profile

# Wide-angle action-camera lens profile (OpenCV k1, k2; p1 = p2 = k3 = 0), fitted to a GoPro HERO4 Black in its
# "Wide" mode: a user-reported OpenCV/Matlab calibration of that camera (1280 x 720, fx = 582.2 px, fy = 582.5 px;
# stackoverflow question 40023288) gives a pinhole-equivalent field of 95.4 x 63.4 deg, while GoPro specifies the
# imaged field as 118.2 x 69.5 deg. Requiring the radial model to map the specified edge rays onto the calibrated
# image edges (two equations in k1, k2) gives k1 = -0.2499, k2 = 0.0456. The mapping is increasing for all radii
# (no fold). An approximation: the real lens needs more terms, but it has the right size of barrel distortion.
ACTION_CAMERA_K1 = -0.25
ACTION_CAMERA_K2 = 0.046
# The imaged field of the preset: the paper's GoPro-type 110 x 70 deg (on the image axes).
ACTION_CAMERA_VISIBLE_HFOV_RAD = math.radians(110.0)
ACTION_CAMERA_VISIBLE_VFOV_RAD = math.radians(70.0)

PRESETS = ("pinhole", "wide_angle_action_camera")
PIPELINES = ("statistical", "image")
_DEGREE_KEYS = {"hfov_deg": "hfov_rad", "vfov_deg": "vfov_rad"}


def _check(name: str, value: Any, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is a number in the interval (inf allowed only as a bound)."""
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    allowed = f"{lb}{lo:g}, {hi:g}{rb}"
    if not is_real(value) or math.isnan(value):
        raise ValueError(f"{name} must be a number in {allowed}, got {value!r}")
    below = value <= lo if lo_open else value < lo
    above = value >= hi if hi_open else value > hi
    if below or above:
        raise ValueError(f"{name} must be in {allowed}, got {value!r}")


@dataclass(frozen=True)
class SensorParams:
    """Camera sensor: image, rate, pixel noise, latency, detector and lens. Defaults are the paper's camera."""

    # Image and pinhole camera (paper: GoPro-type, 110 x 70 deg; 1920 x 1080 assumed). hfov/vfov define K.
    width_px: int = 1920
    height_px: int = 1080
    hfov_rad: float = math.radians(110.0)
    vfov_rad: float = math.radians(70.0)
    # Frame (= SAA update) rate, paper: 10 Hz.
    frame_rate_hz: float = 10.0
    # Gaussian pixel noise, standard deviation per axis (u and v independent).
    pixel_noise_px: float = 1.0
    # A detection captured at t is delivered to the onboard side at t + latency_s.
    latency_s: float = 0.0
    # Detector: P(detect) = 1 / (1 + exp(-(s - p50) / scale)), s = span / range * fx (apparent size, px);
    # scale 0 is the step "detected iff s >= p50". Beyond max_detection_range_m the target is never detected.
    detection_p50_px: float = 2.0
    detection_scale_px: float = 0.5
    max_detection_range_m: float = math.inf
    # Probability that a frame holds one false detection (uniform in the image); at most one per frame.
    false_alarm_rate_per_frame: float = 0.0
    # When a frame holds both a true and a false detection, the one-target detector reports the false one with this
    # probability (0.5: no preference, it reports whichever responds more strongly, equally likely either).
    false_alarm_override_probability: float = 0.5
    # Probability that a whole frame is lost (nothing is reported, not even a false alarm).
    dropout_probability: float = 0.0
    # Angular-size measurement of a true detection (the blob's extent, px of angular_fx_px): Gaussian error of
    # size_noise_px (sub-pixel edge fits on a blurred blob: about the centroid noise times sqrt 2); below
    # size_min_px the blob is a point and no size is reported (NaN). False alarms report no size.
    size_noise_px: float = 0.7
    size_min_px: float = 2.0
    # Lens distortion (OpenCV radial/tangential coefficients, normalized image coordinates); off by default.
    distortion_enabled: bool = False
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0
    # Sensor profile (study/world/sensing/profiles/<profile>.toml, written by `saa sensor calibrate`): when set,
    # detection follows
    # the profile's statistical detector (detection_p50_px, detection_scale_px and false_alarm_rate_per_frame are
    # not used); background selects its per-background numbers. "" is the pixel-size logistic above.
    profile: str = ""
    background: str = "blue_sky"
    # "statistical": the fast detector model (Monte Carlo); "image": render and detect every frame (in the loop).
    pipeline: str = "statistical"

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 100_000):
                raise ValueError(f"{name} must be an integer in [1, 100000], got {value!r}")
        _check("hfov_rad", self.hfov_rad, 0.0, math.pi, lo_open=True, hi_open=True)
        _check("vfov_rad", self.vfov_rad, 0.0, math.pi, lo_open=True, hi_open=True)
        _check("frame_rate_hz", self.frame_rate_hz, 0.0, 1000.0, lo_open=True)
        _check("pixel_noise_px", self.pixel_noise_px, 0.0, 1000.0)
        _check("latency_s", self.latency_s, 0.0, 60.0)
        _check("detection_p50_px", self.detection_p50_px, 0.0, 1.0e6)
        _check("detection_scale_px", self.detection_scale_px, 0.0, 1.0e6)
        _check("max_detection_range_m", self.max_detection_range_m, 0.0, math.inf, lo_open=True)
        _check("false_alarm_rate_per_frame", self.false_alarm_rate_per_frame, 0.0, 1.0)
        _check("false_alarm_override_probability", self.false_alarm_override_probability, 0.0, 1.0)
        _check("dropout_probability", self.dropout_probability, 0.0, 1.0)
        _check("size_noise_px", self.size_noise_px, 0.0, 100.0)
        _check("size_min_px", self.size_min_px, 0.0, 1000.0)
        if not isinstance(self.distortion_enabled, bool):
            raise ValueError(f"distortion_enabled must be true or false, got {self.distortion_enabled!r}")
        for name in ("k1", "k2", "p1", "p2", "k3"):
            _check(name, getattr(self, name), -100.0, 100.0)
        if self.background not in BACKGROUNDS:
            raise ValueError(f"background must be one of {', '.join(BACKGROUNDS)}, got {self.background!r}")
        if self.pipeline not in PIPELINES:
            raise ValueError(f"pipeline must be one of {', '.join(PIPELINES)}, got {self.pipeline!r}")
        if not isinstance(self.profile, str):
            raise ValueError(f"profile must be a profile name (string), got {self.profile!r}")
        if self.profile:
            try:
                load_profile(self.profile)
            except ValueError as exc:
                raise ValueError(f"profile: {exc}") from None
            if self.false_alarm_rate_per_frame > 0.0:
                raise ValueError("false_alarm_rate_per_frame must be 0 with a profile (its false tracks replace it)")
        if self.distortion_enabled:
            problem = _distortion_problem(self.camera(), self.dist_coeffs())
            if problem is not None:
                raise ValueError(f"k1, k2, p1, p2, k3 (distortion coefficients): {problem}")

    @property
    def frame_period_s(self) -> float:
        return 1.0 / self.frame_rate_hz

    def camera(self) -> PinholeCamera:
        """The ideal pinhole camera (``K``) of this sensor."""
        return PinholeCamera(
            width_px=self.width_px, height_px=self.height_px, hfov_rad=self.hfov_rad, vfov_rad=self.vfov_rad
        )

    @property
    def angular_fx_px(self) -> float:
        """Pixels per radian that detection uses: the focal length of the pinhole camera spanning the *imaged*
        horizontal field with this resolution. Equal to ``fx`` without distortion; with a barrel lens it is the
        visible field's pinhole, not ``K``'s longer focal length, so a lens preset that keeps the field and the
        resolution keeps the detection range (detection depends on angular size; only resolution changes it)."""
        fx = self.camera().fx_px
        if not self.distortion_enabled:
            return fx
        return (self.width_px / 2.0) / _ideal_radius(self.width_px / 2.0 / fx, self.k1, self.k2, self.k3)

    def dist_coeffs(self) -> tuple[float, float, float, float, float]:
        """OpenCV ``distCoeffs`` order ``(k1, k2, p1, p2, k3)``."""
        return (float(self.k1), float(self.k2), float(self.p1), float(self.p2), float(self.k3))

    @classmethod
    def wide_angle_action_camera(cls, **overrides: Any) -> SensorParams:
        """GoPro-type wide-angle camera: strong barrel distortion, imaged field 110 x 70 deg on the image axes.

        ``K``'s (pinhole) fields are set so the distorted image spans the visible field: about 88.4 x 63.8 deg.
        Other fields keep their defaults unless overridden; ``hfov_rad``/``vfov_rad`` may not be overridden.
        """
        for name in ("hfov_rad", "vfov_rad"):
            if name in overrides:
                raise ValueError(f"{name} is set by the wide_angle_action_camera preset and cannot be overridden")
        hfov_rad, vfov_rad = pinhole_fov_for_visible_fov(
            ACTION_CAMERA_VISIBLE_HFOV_RAD, ACTION_CAMERA_VISIBLE_VFOV_RAD, ACTION_CAMERA_K1, ACTION_CAMERA_K2, 0.0
        )
        values: dict[str, Any] = {
            "distortion_enabled": True,
            "k1": ACTION_CAMERA_K1,
            "k2": ACTION_CAMERA_K2,
            "p1": 0.0,
            "p2": 0.0,
            "k3": 0.0,
            "hfov_rad": hfov_rad,
            "vfov_rad": vfov_rad,
        }
        values.update(overrides)
        return cls(**values)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> SensorParams:
        """Build from a TOML-style table; unknown keys raise ValueError naming them."""
        known = {f.name for f in fields(cls)}
        allowed = known | set(_DEGREE_KEYS) | {"preset"}
        unknown = sorted(set(mapping) - allowed)
        if unknown:
            raise ValueError(f"unknown sensor key(s): {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}")
        values = {k: v for k, v in mapping.items() if k in known}
        for deg_key, rad_key in _DEGREE_KEYS.items():
            if deg_key in mapping:
                if rad_key in mapping:
                    raise ValueError(f"give either {deg_key} or {rad_key}, not both")
                value = mapping[deg_key]
                _check(deg_key, value, 0.0, 180.0, lo_open=True, hi_open=True)
                values[rad_key] = math.radians(value)
        preset = mapping.get("preset", "pinhole")
        if preset == "pinhole":
            return cls(**values)
        if preset == "wide_angle_action_camera":
            return cls.wide_angle_action_camera(**values)
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {preset!r}")


@lru_cache(maxsize=32)
def _ideal_radius(distorted: float, k1: float, k2: float, k3: float) -> float:
    """Normalized ideal radius that the radial model maps to ``distorted`` (bisection; increasing below the fold)."""
    lo, hi = 0.0, min(fold_radius(k1, k2, k3), 10.0)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radial_map(mid, k1, k2, k3) < distorted else (lo, mid)
    return 0.5 * (lo + hi)


@lru_cache(maxsize=32)
def _distortion_problem(camera: PinholeCamera, dist_coeffs: tuple[float, float, float, float, float]) -> str | None:
    # Cached: Monte Carlo studies build the same parameters for every encounter.
    return check_distortion(camera, dist_coeffs)
