"""The simulated forward camera: true geometry in, at most one intruder pixel per frame out; see ``docs/sensor.md``.

Per frame (called at the camera frame times, ``SensorParams.frame_rate_hz``):

1. Relative position in body axes ``p_b = R_bn (p_int - p_host)`` with the host's full attitude (roll and pitch move
   the image), the camera at the body origin looking along ``x_b``.
2. Imaged pixel: the ideal pinhole pixel, through the lens distortion when enabled (``study.world.sensing.lens``). The
target is
   visible if it is in front, not beyond the lens fold radius, and its imaged pixel is inside ``[0, W] x [0, H]``.
3. Detection: a visible target within ``max_detection_range_m`` is detected with probability
   ``1 / (1 + exp(-(s - p50) / scale))`` of its apparent size ``s = span / range * fx`` (px).
4. A false detection, with probability ``false_alarm_rate_per_frame``, uniformly placed in the image.
5. The one-target detector reports one pixel: if both a true and a false detection exist, the false one with
   probability ``false_alarm_override_probability``, else the true one.
6. Frame dropout (``dropout_probability``): nothing is reported.
7. Gaussian pixel noise on a true detection (sigma ``pixel_noise_px`` per axis), clipped to the image rectangle.
   Its angular size: the apparent size ``s`` (px) plus Gaussian noise (sigma ``size_noise_px``), reported only where
   ``s >= size_min_px`` (the camera resolves the blob); NaN otherwise and for false alarms. Its noise comes from a
   stream of its own (spawned from the run's seed), so the fixed block of step "Randomness" is unchanged.
8. Latency: a detection captured at ``t`` is delivered at the first frame at or after ``t + latency_s``; it keeps its
   capture time. If several are due at once (irregular calls), the newest is delivered and older ones dropped.

With a sensor profile (``SensorParams.profile``) steps 3-4 are the profile's statistical detector instead
(``study.world.sensing.detector_model``: Markov persistence, acquisition, false tracks, dropout bursts) and draw their
own
fixed block; without one the detector is the pixel-size logistic above. Apparent size uses
``SensorParams.angular_fx_px`` (the imaged field's pinhole), so a lens preset does not change detection range.

Randomness: every frame draws the same fixed block of numbers from the ``numpy.random.Generator`` passed in, whatever
happens in it, so runs that differ only in, say, the noise level see the same detections and false alarms (common
random numbers) and a seed reproduces a run exactly.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from saa_core.conventions import body_xyz
from saa_core.types import Bearing, frozen_record
from study.world.flight.state import AircraftState
from study.world.sensing.detector_model import ProfileDetector
from study.world.sensing.lens import Lens
from study.world.sensing.sensor_params import SensorParams
from study.world.sensing.sensor_profile import load_profile

__all__ = [
    "CameraSensor",
    "PixelDetection",
    "SensorParams",
    "apparent_size_px",
    "detection_probability",
    "undistort_to_bearing",
]

# Tolerance on frame times when deciding whether a delayed detection is due (float sums of 0.1 s steps).
_TIME_TOL_S = 1e-9


@dataclass(frozen=True)
class PixelDetection:
    """One reported intruder pixel, as imaged (distorted if the lens distorts)."""

    t_s: float  # capture time
    u_px: float
    v_px: float
    is_false_alarm: bool = False  # ground truth, for logging only: the onboard side never reads it
    size_px: float = math.nan  # measured angular extent (px of angular_fx_px); NaN where not resolved


def _detection(t_s: float, u_px: float, v_px: float, is_false_alarm: bool, size_px: float) -> PixelDetection:
    """``PixelDetection(t_s, u_px, v_px, is_false_alarm, size_px)`` without the frozen ``__init__`` (every frame)."""
    return frozen_record(
        PixelDetection, {"t_s": t_s, "u_px": u_px, "v_px": v_px, "is_false_alarm": is_false_alarm, "size_px": size_px}
    )


# Draws of the size-noise stream taken at once: ``standard_normal(n)`` yields the same numbers, in the same order, as
# n single draws (test), at a fraction of the cost of one call per frame.
_SIZE_BLOCK = 512


def apparent_size_px(span_m: float, range_m: float, fx_px: float) -> float:
    """Apparent size (px) of a target of span ``span_m`` seen broadside at ``range_m`` (small-angle pinhole)."""
    return span_m / range_m * fx_px


def detection_probability(size_px: float, p50_px: float, scale_px: float) -> float:
    """Logistic detection probability of a target of apparent size ``size_px``; ``scale_px = 0`` is a step."""
    if scale_px == 0.0:
        return 1.0 if size_px >= p50_px else 0.0
    z = (size_px - p50_px) / scale_px
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    ez = math.exp(z)
    return ez / (1.0 + ez)


def _lens_of(params: SensorParams) -> Lens:
    return Lens(params.camera(), params.dist_coeffs() if params.distortion_enabled else None)


@lru_cache(maxsize=32)
def _cached_lens(params: SensorParams) -> Lens:
    return _lens_of(params)


def undistort_to_bearing(detection: PixelDetection, params: SensorParams) -> Bearing:
    """What the onboard pipeline measures: undistort the pixel (``cv2.undistortPoints``, ``P = K``), then the
    pinhole pixel-to-bearing conversion. The camera matrix and coefficients are built once per ``params``."""
    lens = _cached_lens(params)
    u_px, v_px = lens.undistort(detection.u_px, detection.v_px)
    azimuth_rad, elevation_rad = lens.camera.pixel_to_bearing(u_px, v_px)
    return Bearing(
        t_s=detection.t_s,
        azimuth_rad=float(azimuth_rad),
        elevation_rad=float(elevation_rad),
        size_rad=detection.size_px / params.angular_fx_px,
    )


class CameraSensor:
    """The forward camera and its one-target detector; ``frame`` once per camera frame."""

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self.params = params
        self._rng = rng
        seed_seq = getattr(rng.bit_generator, "seed_seq", None)  # a separate stream: spawning does not advance rng
        self._size_rng = np.random.default_rng(seed_seq.spawn(1)[0] if seed_seq is not None else 0)
        self._size_noise: list[float] = []  # drawn ahead from _size_rng, used from the end (reversed block)
        self._lens = _lens_of(params)
        self._camera = self._lens.camera
        self._angular_fx_px = params.angular_fx_px
        self._width_px = float(params.width_px)
        self._height_px = float(params.height_px)
        self._pending: deque[PixelDetection] = deque()
        self._last_t_s = -math.inf
        self._model = None
        if params.profile:
            self._model = ProfileDetector(
                load_profile(params.profile),
                params.background,
                params.frame_period_s,
                self._width_px,
                self._height_px,
                self._angular_fx_px,
            )

    @property
    def lens(self) -> Lens:
        return self._lens

    def to_bearing(self, detection: PixelDetection) -> Bearing:
        """``undistort_to_bearing(detection, self.params)`` with this sensor's own lens and angular focal length
        (the same numbers; no per-detection lookup or camera construction)."""
        if self._lens.enabled:
            u_px, v_px = self._lens.undistort(detection.u_px, detection.v_px)
        else:  # the identity
            u_px, v_px = float(detection.u_px), float(detection.v_px)
        azimuth_rad, elevation_rad = self._camera.pixel_to_bearing(u_px, v_px)
        return frozen_record(
            Bearing,
            {
                "t_s": detection.t_s,
                "azimuth_rad": float(azimuth_rad),
                "elevation_rad": float(elevation_rad),
                "size_rad": detection.size_px / self._angular_fx_px,
            },
        )

    def imaged_pixel(
        self, host: AircraftState, intruder_position_ned_m: np.ndarray
    ) -> tuple[tuple[float, float] | None, float]:
        """Noiseless imaged pixel of the intruder (None if not visible) and its range (m). Scalar float code: it runs
        every frame of every Monte Carlo encounter."""
        x_b, y_b, z_b = body_xyz(host, intruder_position_ned_m)
        range_m = math.sqrt(x_b * x_b + y_b * y_b + z_b * z_b)
        if self._lens.enabled:
            pixel = self._lens.project((x_b, y_b, z_b))
        else:
            pixel = self._camera.pixel_of_body_xyz(x_b, y_b, z_b)
        if pixel is None:  # not imaged: behind the camera, or beyond the lens's fold
            return None, range_m
        u_px, v_px = pixel
        if not (0.0 <= u_px <= self._width_px and 0.0 <= v_px <= self._height_px):
            return None, range_m
        return (u_px, v_px), range_m

    def capture(
        self, t_s: float, host: AircraftState, intruder_position_ned_m: np.ndarray, intruder_span_m: float
    ) -> PixelDetection | None:
        """What the detector reports for the frame captured at ``t_s`` (before latency)."""
        if self._model is not None:
            return self._capture_profile(t_s, host, intruder_position_ned_m, intruder_span_m)
        p = self.params
        # detect, dropout, false alarm, override, false-alarm u, false-alarm v; as Python floats (the same values:
        # indexing and comparing them costs a fraction of numpy scalars')
        draws = self._rng.random(6).tolist()
        noise = self._rng.standard_normal(2).tolist()

        pixel, range_m = self.imaged_pixel(host, intruder_position_ned_m)
        true_detected = False
        if pixel is not None and range_m <= p.max_detection_range_m:
            size_px = apparent_size_px(intruder_span_m, range_m, self._angular_fx_px)
            true_detected = draws[0] < detection_probability(size_px, p.detection_p50_px, p.detection_scale_px)
        false_alarm = draws[2] < p.false_alarm_rate_per_frame

        if draws[1] < p.dropout_probability:
            return None
        false_px = (float(draws[4]) * self._width_px, float(draws[5]) * self._height_px) if false_alarm else None
        return self._report(t_s, draws, noise, pixel, true_detected, false_px, intruder_span_m, range_m)

    def _capture_profile(
        self, t_s: float, host: AircraftState, intruder_position_ned_m: np.ndarray, intruder_span_m: float
    ) -> PixelDetection | None:
        p = self.params
        model = self._model
        draws = self._rng.random(model.N_UNIFORM).tolist()
        normals = self._rng.standard_normal(model.N_NORMAL).tolist()
        pixel, range_m = self.imaged_pixel(host, intruder_position_ned_m)
        visible = pixel is not None and range_m <= p.max_detection_range_m
        true_reported, false_px, burst = model.step(draws, normals, visible, intruder_span_m, range_m)
        if burst or draws[1] < p.dropout_probability:
            return None
        return self._report(t_s, draws, normals, pixel, true_reported, false_px, intruder_span_m, range_m)

    def _size_draw(self) -> float:
        """The size-noise stream's next number: ``float(self._size_rng.standard_normal())``, drawn in blocks."""
        block = self._size_noise
        if not block:
            block.extend(reversed(self._size_rng.standard_normal(_SIZE_BLOCK).tolist()))
        return block.pop()

    def _report(
        self,
        t_s: float,
        draws,
        noise,
        pixel,
        true_detected: bool,
        false_px,
        span_m: float = math.nan,
        range_m: float = math.nan,
    ) -> PixelDetection | None:
        """The frame's one report: a false alarm where there is one and it wins (no true detection, or the
        override draw ``draws[3]``), else the true target with pixel noise, clamped to the image, else nothing."""
        p = self.params
        size_noise = self._size_draw()  # one draw every frame: common random numbers
        if false_px is not None and (not true_detected or draws[3] < p.false_alarm_override_probability):
            return _detection(t_s, false_px[0], false_px[1], True, math.nan)
        if not true_detected:
            return None
        u_px = min(max(pixel[0] + p.pixel_noise_px * float(noise[0]), 0.0), self._width_px)
        v_px = min(max(pixel[1] + p.pixel_noise_px * float(noise[1]), 0.0), self._height_px)
        size_px = apparent_size_px(span_m, range_m, self._angular_fx_px) if range_m > 0.0 else math.nan
        measured = max(size_px + p.size_noise_px * size_noise, 0.0) if size_px >= p.size_min_px else math.nan
        return _detection(t_s, u_px, v_px, False, measured)

    def frame(
        self, t_s: float, host: AircraftState, intruder_position_ned_m: np.ndarray, intruder_span_m: float
    ) -> PixelDetection | None:
        """Capture the frame at ``t_s`` and return the detection delivered at ``t_s`` (captured ``latency_s`` earlier).

        ``t_s`` must not decrease between calls. Returns None when nothing is delivered.
        """
        if t_s < self._last_t_s:
            raise ValueError(f"t_s must not decrease: {t_s!r} after {self._last_t_s!r}")
        self._last_t_s = t_s
        captured = self.capture(t_s, host, intruder_position_ned_m, intruder_span_m)
        latency_s = self.params.latency_s
        if latency_s == 0.0:
            return captured
        if captured is not None:
            self._pending.append(captured)
        delivered = None
        while self._pending and self._pending[0].t_s + latency_s <= t_s + _TIME_TOL_S:
            delivered = self._pending.popleft()
        return delivered
