"""Calibrate the statistical detector on the image pipeline: fly synthetic approaches, fit, write a profile.

``calibrate`` runs, for every target class and background: ``approaches`` head-on approaches through the windowed
CMO-HMM detector (``study.world.imaging.approach``), target-free sky (false tracks), and pop-in runs (acquisition).
The detector's threshold is set per background for the false-track budget ``false_tracks_per_hour_goal`` (false
tracks are too rare at the operating point to count in affordable time, so their rate is extrapolated from the
onset counts at a ladder of lower thresholds), then the detection records are thresholded there and fitted
(``study.world.sensor_fit``). ``profile_toml`` writes the result with its provenance.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass, field

import numpy as np

from study.world.imaging import scene
from study.world.imaging.approach import FRAME_RATE_HZ, WINDOW_PX, FrameRecord, fly_approach, watch_sky
from study.world.imaging.detector import Detector
from study.world.imaging.hmm import HMMDesign
from study.world.sensor_fit import DetectionFit, acquisition_frames, extrapolated_onsets, false_tracks, fit_detection

FULL_FRAME_PX = 1920 * 1080
# Approach geometry per class: start and end range (m), closing speed (m/s). The end ranges keep the target's
# height (its smaller dimension, the one the 5 x 5 CMO element must not fit) under 4 px: inside the regime.
APPROACH = {"small_uav": (2000.0, 150.0, 50.0), "ga_single": (5000.0, 300.0, 100.0)}
TAU_LADDER = np.arange(4.0, 10.01, 0.5)


@dataclass
class Calibration:
    fx_px: float
    goal_per_hour: float
    tau: dict = field(default_factory=dict)  # background -> threshold
    false_rate: dict = field(default_factory=dict)  # background -> extrapolated false tracks per hour at tau
    false_fit: dict = field(default_factory=dict)  # background -> FalseTrackFit at the duration-measuring threshold
    detection: dict = field(default_factory=dict)  # (class, background) -> DetectionFit
    acquisition: int = 0
    acquisition_range_m: float = math.nan
    n_frames: int = 0
    records: dict = field(default_factory=dict)  # (class, background) -> FrameRecord of the approaches


def calibrate(fx_px: float, approaches: int, sky_frames: int, seed: int, goal_per_hour: float = 1.0,
              progress=lambda message: None) -> Calibration:
    rng = np.random.default_rng(seed)
    cal = Calibration(fx_px=fx_px, goal_per_hour=goal_per_hour)
    area = WINDOW_PX * WINDOW_PX / FULL_FRAME_PX
    period = 1.0 / FRAME_RATE_HZ
    for bg in scene.BACKGROUNDS:
        sky = watch_sky(bg, sky_frames, (WINDOW_PX, WINDOW_PX), rng, scene_frames=100)
        sky.run = np.arange(sky_frames) // 100
        cal.n_frames += sky_frames
        per_frame_goal = goal_per_hour * period / 3600.0 * area  # onsets per window-frame
        rate0, slope, _ = extrapolated_onsets(sky.statistic, sky.run, TAU_LADDER, 0.0)  # tail: rate0 exp(slope tau)
        cal.tau[bg] = math.log(per_frame_goal / rate0) / slope
        onsets, _, _ = extrapolated_onsets(sky.statistic, sky.run, TAU_LADDER, cal.tau[bg])
        cal.false_rate[bg] = onsets / period * 3600.0 / area
        # Duration and motion of false tracks at the highest ladder threshold with at least 5 of them.
        for t in TAU_LADDER[::-1]:
            fit = false_tracks(sky.false(t), sky.peak_u_px, sky.peak_v_px, sky.run, period, area)
            if fit.n_tracks >= 5:
                cal.false_fit[bg] = fit
                break
        progress(f"{bg}: threshold {cal.tau[bg]:.2f} for {goal_per_hour:g} false tracks per hour")
    for cname, (r0, r1, speed) in APPROACH.items():
        target = scene.TARGET_CLASSES[cname]
        for bg in scene.BACKGROUNDS:
            rec = FrameRecord.concat([
                fly_approach(target, bg, r0, r1, speed, fx_px, rng) for _ in range(approaches)
            ])
            cal.n_frames += len(rec.range_m)
            cal.records[cname, bg] = rec
            area = rec.size_px**2 * (target.height_m / target.span_m)  # px^2, the signal the model uses
            cal.detection[cname, bg] = fit_detection(area * rec.contrast, rec.detected(cal.tau[bg]), rec.run)
            f = cal.detection[cname, bg]
            progress(f"{cname} / {bg}: p50 {f.p50:.4f} px^2, scale {f.scale:.3f}, rho {f.rho:.3f}")
    cal.acquisition = _acquisition(fx_px, cal, rng)
    progress(f"acquisition: {cal.acquisition} frames")
    return cal


def _acquisition(fx_px: float, cal: Calibration, rng: np.random.Generator, runs: int = 20) -> int:
    """A GA target popping into a blue-sky window at the range where it is detected with 0.95 (per the fit): frames
    before the first report."""
    target, bg = scene.GA_SINGLE, "blue_sky"
    fit = cal.detection[target.name, bg]
    x95 = fit.p50 * math.exp(fit.scale * math.log(19.0))
    range_m = _range_for_signal(target, x95, fx_px)
    cal.acquisition_range_m = range_m
    design = HMMDesign(tau=cal.tau[bg])
    first = []
    for _ in range(runs):
        sky = scene.sky(WINDOW_PX, WINDOW_PX, bg, rng)
        det = Detector((WINDOW_PX, WINDOW_PX), design)
        u, v = rng.uniform(40.0, WINDOW_PX - 40.0, 2)
        size = scene.target_size_px(target, range_m, fx_px)
        c = scene.apparent_contrast(target.contrast, range_m)
        for k in range(100):
            d = det.frame(scene.render(sky, (0, 0), (u, v), size, c, rng))
            if d is not None and math.hypot(d.u_px - u, d.v_px - v) <= 3.0:
                first.append(k)
                break
        else:
            first.append(100)
    return acquisition_frames(np.array(first))


def _range_for_signal(target: scene.TargetClass, x: float, fx_px: float) -> float:
    lo, hi = 10.0, 50_000.0
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        size = target.span_m / mid * fx_px
        signal = size * size * target.height_m / target.span_m * abs(scene.apparent_contrast(target.contrast, mid))
        lo, hi = (mid, hi) if signal > x else (lo, mid)
    return lo


def profile_toml(cal: Calibration, name: str, command: str, description: str) -> str:
    """The profile file text (``study.world.sensor_profile`` reads it)."""
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%MZ")
    bf = cal.false_fit
    duration = float(np.mean([f.mean_duration_s for f in bf.values()])) if bf else 1.0
    speed = float(np.mean([f.speed_px_s for f in bf.values()])) if bf else 0.0
    lines = [
        f"# Sensor profile {name!r}: the statistical detector fitted to the image pipeline (study/world/imaging).",
        "# Generated; do not edit by hand. Regenerate with the command below. Reader: study/world/sensor_profile.py.",
        "",
        "[profile]",
        f'name = "{name}"',
        f'description = "{description}"',
        f'regenerate = "{command}"',
        f'generated_utc = "{now}"',
        f'source = "CMO 5x5 + HMM bank (mu 3, lambda 0.8), {WINDOW_PX} px windows, {cal.n_frames} frames"',
        f"fx_px = {cal.fx_px:.4f}                 # the resolution it was fitted at (px per rad on the axis)",
        f"visibility_m = {scene.VISIBILITY_M:.1f}         # haze of the calibration (Koschmieder)",
        f"markov_persistence = {_mean_rho(cal):.4f}    # lag-1 correlation of the detection indicator",
        f"acquisition_frames = {cal.acquisition}          # frames before the temporal filter's first report",
        f"false_track_mean_duration_s = {duration:.3f}",
        f"false_track_speed_px_s = {speed:.3f}",
        "dropout_burst_rate_hz = 0.0        # the synthetic pipeline loses no frames; a link would",
        "dropout_burst_mean_s = 0.5",
        "",
        "[threshold]                        # the test statistic's threshold per background (operating point)",
        *(f"{bg} = {t:.3f}" for bg, t in cal.tau.items()),
        "",
        f"[false_tracks_per_hour]             # full frame, extrapolated at the threshold (goal {cal.goal_per_hour:g})",
        *(f"{bg} = {r:.4f}" for bg, r in cal.false_rate.items()),
    ]
    for cname in APPROACH:
        target = scene.TARGET_CLASSES[cname]
        lines += ["", f"[class.{cname}]", f"span_m = {target.span_m}", f"height_m = {target.height_m}",
                  f"contrast = {target.contrast}"]
        for bg in scene.BACKGROUNDS:
            f = cal.detection[cname, bg]
            fitted = f"{{p50 = {f.p50:.5f}, scale = {f.scale:.5f}}}"
            lines.append(f"{bg} = {fitted}   # rho {f.rho:.3f}, {f.n_frames} frames")
    return "\n".join(lines) + "\n"


def _mean_rho(cal: Calibration) -> float:
    fits: list[DetectionFit] = list(cal.detection.values())
    return float(np.average([f.rho for f in fits], weights=[f.n_frames for f in fits]))
