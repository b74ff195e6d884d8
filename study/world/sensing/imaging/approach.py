"""Synthetic approaches for calibration: an intruder closing head-on, imaged and detected frame by frame.

``fly_approach`` renders a window of ``WINDOW_PX`` square around the target (the region a windowed detector watches;
the target starts at a random place inside it, drifting slowly as a near-collision-course target does) and runs the
CMO-HMM detector on it; ``watch_sky`` runs the detector on target-free frames to count false tracks. Both return
per-frame arrays, the same ``FrameRecord`` the statistical model's calibration
(``study.world.sensing.calibration.sensor_fit``) reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from study.world.sensing.imaging import scene
from study.world.sensing.imaging.detector import Detector
from study.world.sensing.imaging.hmm import DEFAULT_DESIGN, HMMDesign

WINDOW_PX = 256
GATE_PX = 3.0  # a report within this distance (or half the target's span) of the true pixel is the target
FRAME_RATE_HZ = 10.0


@dataclass
class FrameRecord:
    """Per-frame arrays of one or more runs (all the same length); detections at any threshold ``tau``."""

    range_m: np.ndarray  # inf for target-free frames
    size_px: np.ndarray  # projected span (px)
    contrast: np.ndarray  # apparent contrast |C(R)|
    statistic: np.ndarray  # the detector's test statistic (+inf / -inf: reported / not, for the statistical model)
    on_target: np.ndarray  # the detector's peak is the target (within the gate)
    peak_u_px: np.ndarray  # the detector's peak pixel
    peak_v_px: np.ndarray
    run: np.ndarray  # index of the run (approach) the frame belongs to

    def detected(self, tau: float) -> np.ndarray:
        return (self.statistic >= tau) & self.on_target

    def false(self, tau: float) -> np.ndarray:
        return (self.statistic >= tau) & ~self.on_target

    @staticmethod
    def concat(records: list[FrameRecord]) -> FrameRecord:
        for i, r in enumerate(records):
            r.run = np.full(len(r.range_m), i)
        return FrameRecord(*(np.concatenate([getattr(r, f) for r in records]) for f in FrameRecord.__annotations__))


def fly_approach(
    target: scene.TargetClass,
    background: str,
    start_range_m: float,
    end_range_m: float,
    closing_m_s: float,
    fx_px: float,
    rng: np.random.Generator,
    design: HMMDesign = DEFAULT_DESIGN,
    visibility_m: float = scene.VISIBILITY_M,
    window_px: int = WINDOW_PX,
) -> FrameRecord:
    sky = scene.sky(window_px, window_px, background, rng)
    detector = Detector((window_px, window_px), design)
    n = int((start_range_m - end_range_m) / closing_m_s * FRAME_RATE_HZ) + 1
    rng_m = start_range_m - closing_m_s * np.arange(n) / FRAME_RATE_HZ
    margin = 20.0
    u0, v0 = rng.uniform(margin, window_px - margin, 2)
    du, dv = rng.normal(0.0, 0.05, 2)  # px per frame
    out = _empty(n)
    for k, r in enumerate(rng_m):
        u = float(np.clip(u0 + du * k, margin, window_px - margin))
        v = float(np.clip(v0 + dv * k, margin, window_px - margin))
        size = scene.target_size_px(target, r, fx_px)
        c = scene.apparent_contrast(target.contrast, r, visibility_m)
        image = scene.render(sky, (0, 0), (u, v), size, c, rng, shape=scene.target_shape(target, r, fx_px))
        detector.frame(image)
        out.range_m[k], out.size_px[k], out.contrast[k] = r, size[0], abs(c)
        _score(out, k, detector, (u, v), max(GATE_PX, 0.5 * size[0]))
    return out


def watch_sky(
    background: str,
    n_frames: int,
    shape: tuple[int, int],
    rng: np.random.Generator,
    design: HMMDesign = DEFAULT_DESIGN,
    scene_frames: int = 300,
) -> FrameRecord:
    """Target-free frames of ``shape``; a fresh sky every ``scene_frames`` (the view changes as the host flies on)."""
    out = _empty(n_frames)
    detector = Detector(shape, design)
    sky = None
    for k in range(n_frames):
        if k % scene_frames == 0:
            sky = scene.blur(scene.sky(shape[1], shape[0], background, rng))  # the PSF once per (static) sky
            detector.reset()
        detector.frame(scene.render(sky, (0, 0), None, (0.0, 0.0), 0.0, rng, background_blurred=True))
        out.range_m[k] = math.inf
        out.run[k] = k // scene_frames
        _score(out, k, detector, None)
    return out


def _empty(n: int) -> FrameRecord:
    return FrameRecord(
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.full(n, -np.inf),
        np.zeros(n, bool),
        np.full(n, np.nan),
        np.full(n, np.nan),
        np.zeros(n, int),
    )


def _score(
    out: FrameRecord, k: int, detector: Detector, truth: tuple[float, float] | None, gate_px: float = GATE_PX
) -> None:
    peak = detector.last
    out.statistic[k] = peak.statistic
    out.peak_u_px[k], out.peak_v_px[k] = peak.u_px, peak.v_px
    out.on_target[k] = truth is not None and math.hypot(peak.u_px - truth[0], peak.v_px - truth[1]) <= gate_px
