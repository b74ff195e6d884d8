"""Calibrate the statistical detector on the image pipeline: fly synthetic approaches, fit, write a profile.

``calibrate`` runs, for every background, target-free sky through the windowed CMO-HMM detector and counts its false
tracks at a ladder of thresholds (``measure_false_alarms``), adds any further counts of the same measurement on other
seeds (``ExtraCounts``, from ``study.world.sensing.calibration.false_track_count``): the detector's threshold is the
lowest whose
measured rate's exact 95 % upper bound (or, by choice, the rate itself) is within the budget, and the profile
stores the measured rate with its exact Poisson interval and the frames
and full-frame hours behind it. Then, for every target class and background, head-on approaches
(``study.world.sensing.imaging.approach``) thresholded there and fitted
(``study.world.sensing.calibration.sensor_fit``), and pop-in runs for the
acquisition delay. ``profile_toml`` writes the result with its provenance.
"""

from __future__ import annotations

import datetime as dt
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from study.world.sensing.calibration.sensor_fit import (
    DetectionFit,
    FalseAlarmMeasurement,
    acquisition_frames,
    false_tracks,
    fit_detection,
    onset_counts,
)
from study.world.sensing.imaging import scene
from study.world.sensing.imaging.approach import FRAME_RATE_HZ, WINDOW_PX, FrameRecord, fly_approach, watch_sky
from study.world.sensing.imaging.cmo import STRUCTURING_ELEMENT_PX
from study.world.sensing.imaging.detector import Detector
from study.world.sensing.imaging.hmm import DEFAULT_DESIGN, Z_CLIP, HMMDesign
from study.world.sensing.sensor_profile import TARGET_SHAPES

FULL_FRAME_PX = 1920 * 1080
# Approach geometry per class: start and end range (m), closing speed (m/s). The end ranges keep the target's
# height (its smaller dimension, the one the 5 x 5 CMO element must not fit) under 4 px: inside the regime.
APPROACH = {"small_uav": (2000.0, 150.0, 50.0), "ga_single": (5000.0, 300.0, 100.0)}
# The faithful silhouettes (``scene.faithful_class``): the small UAV's R(0.5) is ~110 m on our camera, so its
# approaches end at 60 m, where its whole silhouette (0.34 m from the V tail's tips to the wing's top) is 3.8 px
# high at 1.49 mrad/px; the Cessna's cabin and cowling (1.2 m, its compact blob) are 2.7 px high at 300 m (its fin
# and gear legs reach 2.72 m but are 5-15 cm thick, under a third of a pixel: thinner than the element).
APPROACH_FAITHFUL = {"small_uav": (2000.0, 60.0, 50.0), "ga_single": (5000.0, 300.0, 100.0)}
# Thresholds at which false tracks are counted: up to the test statistic's ceiling (scores are clipped at Z_CLIP,
# so a locked filter's statistic cannot exceed log((1 - eps) a0) + 12 mu - mu^2 / 2 = 30.6).
TAU_LADDER = np.round(np.arange(4.0, 30.51, 0.25), 2)
SCENE_FRAMES = 100  # a fresh sky every 10 s of target-free frames (the view changes as the host flies on)
CHUNK_FRAMES = 20_000  # sky frames per chunk (a multiple of SCENE_FRAMES: no track crosses a chunk)


def count_settings() -> dict:
    """What a false-track count depends on besides its seed and the ladder: counts pool only if these agree."""
    return {
        "window_px": WINDOW_PX,
        "frame_rate_hz": float(FRAME_RATE_HZ),
        "scene_frames": SCENE_FRAMES,
        "cmo_element_px": STRUCTURING_ELEMENT_PX,
        "hmm_mu": DEFAULT_DESIGN.mu,
        "hmm_lambda": DEFAULT_DESIGN.lam,
        "hmm_eps": DEFAULT_DESIGN.eps,
        "z_clip": Z_CLIP,
        "visibility_m": scene.VISIBILITY_M,
    }


def exposure_h(frames: int) -> float:
    """Full-frame hours of ``frames`` window frames (false tracks scale with the area watched)."""
    return frames / FRAME_RATE_HZ * (WINDOW_PX * WINDOW_PX / FULL_FRAME_PX) / 3600.0


def approach_geometry(shape: str) -> dict:
    """Class name -> (start range m, end range m, closing speed m/s) of the approaches for ``shape``."""
    if shape not in TARGET_SHAPES:
        raise ValueError(f"target shape must be one of {', '.join(TARGET_SHAPES)}, got {shape!r}")
    return APPROACH_FAITHFUL if shape == "faithful" else APPROACH


def target_for(class_name: str, shape: str) -> scene.TargetClass:
    """The class the approaches draw: the single ellipse, or its faithful silhouette (same span and contrast, the
    equivalent height area / span)."""
    approach_geometry(shape)
    return scene.faithful_class(class_name) if shape == "faithful" else scene.TARGET_CLASSES[class_name]


def fit_signal(rec: FrameRecord, target: scene.TargetClass) -> np.ndarray:
    """The model's signal per frame (px^2 x |C|): span x height in px^2, the ellipse's bounding product or, for a
    faithful class (height = area / span), its frontal area; times the apparent contrast."""
    return rec.size_px**2 * (target.height_m / target.span_m) * rec.contrast


def sky_seeds(seed: int) -> dict:
    """The seed of each background's target-free sky in ``calibrate(seed=...)``."""
    return dict(zip(scene.BACKGROUNDS, np.random.SeedSequence(seed).spawn(len(scene.BACKGROUNDS)), strict=True))


@dataclass(frozen=True)
class ExtraCounts:
    """Further counts of one background's false tracks (other seeds), pooled with the calibration's own."""

    measurement: FalseAlarmMeasurement
    files: tuple[str, ...]
    chunks: int


@dataclass
class Calibration:
    fx_px: float
    budget_per_hour: float
    rule: str = "upper"  # which rate the threshold keeps within the budget (sensor_profile.FALSE_TRACK_RULES)
    shape: str = "ellipse"  # how the approaches drew the target (sensor_profile.TARGET_SHAPES)
    tau: dict = field(default_factory=dict)  # background -> threshold
    false_alarms: dict = field(default_factory=dict)  # background -> FalseAlarmMeasurement
    false_fit: dict = field(default_factory=dict)  # background -> FalseTrackFit (duration, motion)
    own_false_alarms: dict = field(default_factory=dict)  # background -> the calibration's own count (if pooled)
    extra: dict = field(default_factory=dict)  # background -> ExtraCounts pooled into false_alarms
    detection: dict = field(default_factory=dict)  # (class, background) -> DetectionFit
    acquisition: int = 0
    acquisition_range_m: float = math.nan
    n_frames: int = 0
    records: dict = field(default_factory=dict)  # (class, background) -> FrameRecord of the approaches


def measure_false_alarms(background: str, n_frames: int, seed, taus: np.ndarray = TAU_LADDER):
    """Target-free 256 px windows through the CMO-HMM detector: onsets counted at ``taus``, as rates per full frame
    and hour (false tracks scale with the area watched). Returns (FalseAlarmMeasurement, the highest-threshold
    FalseTrackFit with at least 5 tracks, for their duration and motion)."""
    rng = np.random.default_rng(seed)
    area = WINDOW_PX * WINDOW_PX / FULL_FRAME_PX
    period = 1.0 / FRAME_RATE_HZ
    onsets = np.zeros(len(taus), int)
    fits = {}
    done = 0
    while done < n_frames:
        n = min(CHUNK_FRAMES, n_frames - done)
        sky = watch_sky(background, n, (WINDOW_PX, WINDOW_PX), rng, scene_frames=SCENE_FRAMES)
        onsets += onset_counts(sky.statistic, sky.run, taus)
        for t in taus:  # false-track shapes at every rung, pooled over chunks
            fit = false_tracks(sky.false(t), sky.peak_u_px, sky.peak_v_px, sky.run, period, area)
            fits.setdefault(float(t), []).append(fit)
        done += n
    measurement = FalseAlarmMeasurement(n_frames, exposure_h(n_frames), np.asarray(taus), onsets)
    shape = None
    for t in sorted(fits, reverse=True):
        tracks = sum(f.n_tracks for f in fits[t])
        if tracks >= 5:
            w = [f.n_tracks for f in fits[t]]
            shape = (
                float(np.average([f.mean_duration_s if f.n_tracks else 0.0 for f in fits[t]], weights=w)),
                float(np.sqrt(np.average([f.speed_px_s**2 for f in fits[t]], weights=w))),
                t,
                tracks,
            )
            break
    return measurement, shape


def calibrate(
    fx_px: float,
    approaches: int,
    sky_frames: int,
    seed: int,
    budget_per_hour: float = 1.7,
    progress=lambda message: None,
    workers: int = 1,
    extra: dict | None = None,
    rule: str = "upper",
    shape: str = "ellipse",
) -> Calibration:
    """``extra``: background -> ExtraCounts added to the own count before the threshold is chosen; ``rule``: the
    rate kept within the budget (``FalseAlarmMeasurement.threshold_for``); ``shape``: the target drawn in the
    approaches and the acquisition runs (the false-track count has no target: its thresholds do not depend on it)."""
    extra = extra or {}
    geometry = approach_geometry(shape)
    seeds = np.random.SeedSequence(seed).spawn(len(scene.BACKGROUNDS) + 1)
    cal = Calibration(fx_px=fx_px, budget_per_hour=budget_per_hour, rule=rule, shape=shape)
    jobs = [(bg, sky_frames, s) for bg, s in zip(scene.BACKGROUNDS, seeds, strict=False)]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(measure_false_alarms, *zip(*jobs, strict=True)))
    else:
        results = [measure_false_alarms(*job) for job in jobs]
    for bg, (measurement, track_shape) in zip(scene.BACKGROUNDS, results, strict=True):
        if bg in extra:
            cal.own_false_alarms[bg], cal.extra[bg] = measurement, extra[bg]
            measurement = measurement.pooled(extra[bg].measurement)
        cal.false_alarms[bg] = measurement
        cal.false_fit[bg] = track_shape  # track shapes from the own frames (the extra counts keep only onsets)
        cal.tau[bg] = measurement.threshold_for(budget_per_hour, rule)
        cal.n_frames += sky_frames
        rate, k, lo, hi = measurement.rate(cal.tau[bg])
        pooled = f", {extra[bg].measurement.frames} pooled from {extra[bg].chunks} chunks" if bg in extra else ""
        progress(
            f"{bg}: threshold {cal.tau[bg]:.2f}: {k} false tracks in {measurement.exposure_h:.3f} full-frame "
            f"hours ({measurement.frames} window frames{pooled}): {rate:.2f} per hour [{lo:.2f}, {hi:.2f}]"
        )
    rng = np.random.default_rng(seeds[-1])
    for cname, (r0, r1, speed) in geometry.items():
        target = target_for(cname, shape)
        for bg in scene.BACKGROUNDS:
            rec = FrameRecord.concat([fly_approach(target, bg, r0, r1, speed, fx_px, rng) for _ in range(approaches)])
            cal.n_frames += len(rec.range_m)
            cal.records[cname, bg] = rec
            cal.detection[cname, bg] = fit_detection(fit_signal(rec, target), rec.detected(cal.tau[bg]), rec.run)
            f = cal.detection[cname, bg]
            progress(f"{cname} / {bg}: p50 {f.p50:.4f} px^2, scale {f.scale:.3f}, rho {f.rho:.3f}")
    cal.acquisition = _acquisition(fx_px, cal, rng)
    progress(f"acquisition: {cal.acquisition} frames")
    return cal


def _acquisition(fx_px: float, cal: Calibration, rng: np.random.Generator, runs: int = 20) -> int:
    """A GA target popping into a blue-sky window at the range where it is detected with 0.95 (per the fit): frames
    before the first report."""
    target, bg = target_for(scene.GA_SINGLE.name, cal.shape), "blue_sky"
    fit = cal.detection[scene.GA_SINGLE.name, bg]
    x95 = fit.p50 * math.exp(fit.scale * math.log(19.0))
    range_m = range_for_signal(target, x95, fx_px)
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
            d = det.frame(
                scene.render(sky, (0, 0), (u, v), size, c, rng, shape=scene.target_shape(target, range_m, fx_px))
            )
            if d is not None and math.hypot(d.u_px - u, d.v_px - v) <= 3.0:
                first.append(k)
                break
        else:
            first.append(100)
    return acquisition_frames(np.array(first))


def range_for_signal(target: scene.TargetClass, x: float, fx_px: float) -> float:
    """Range (m) where the signal (pixel area x apparent contrast) falls to ``x``; bisection in log range."""
    lo, hi = 10.0, 50_000.0
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        size = target.span_m / mid * fx_px
        signal = size * size * target.height_m / target.span_m * abs(scene.apparent_contrast(target.contrast, mid))
        lo, hi = (mid, hi) if signal > x else (lo, mid)
    return lo


_RULE_NOTE = {"point": "measured rate", "upper": "measured rate's 95 % upper bound"}


def profile_toml(cal: Calibration, name: str, command: str, description: str) -> str:
    """The profile file text (``study.world.sensing.sensor_profile`` reads it)."""
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%MZ")
    shapes = [s for s in cal.false_fit.values() if s is not None]
    duration = float(np.mean([s[0] for s in shapes])) if shapes else 1.0
    speed = float(np.mean([s[1] for s in shapes])) if shapes else 0.0
    shape_note = "; ".join(f"{bg} {s[3]} tracks at {s[2]:g}" for bg, s in cal.false_fit.items() if s is not None)
    lines = [
        f"# Sensor profile {name!r}: the statistical detector fitted to the image pipeline",
        "# (study/world/sensing/imaging).",
        "# Generated; do not edit by hand. Regenerate with the command below (from the repository root).",
        "# Reader: study/world/sensing/sensor_profile.py.",
        "",
        "[profile]",
        f'name = "{name}"',
        f'description = "{description}"',
        f'regenerate = "{command}"',
        f'generated_utc = "{now}"',
        f'source = "CMO 5x5 + HMM bank (mu 3, lambda 0.8), {WINDOW_PX} px windows, {cal.n_frames} frames"',
        f"fx_px = {cal.fx_px:.4f}                 # the resolution it was fitted at (px per rad on the axis)",
        f"visibility_m = {scene.VISIBILITY_M:.1f}         # haze of the calibration (Koschmieder)",
        f"markov_persistence = {_mean_rho(cal):.4f}    # lag-1 correlation of the detection indicator (all fits)",
        f"acquisition_frames = {cal.acquisition}          # frames before the temporal filter's first report",
        f"false_track_mean_duration_s = {duration:.3f}   # {shape_note}",
        f"false_track_speed_px_s = {speed:.3f}",
        "dropout_burst_rate_hz = 0.0        # the synthetic pipeline loses no frames; a link would",
        "dropout_burst_mean_s = 0.5",
        f"false_track_budget_per_hour = {cal.budget_per_hour:g}   # the thresholds keep the "
        f"{_RULE_NOTE[cal.rule]} within it",
        f'false_track_rule = "{cal.rule}"',
        f'shape = "{cal.shape}"                 # the target drawn: one ellipse, or the faithful head-on silhouette',
        "",
        "[persistence]                      # the Markov persistence per background (the fits of both classes)",
        *(f"{bg} = {_mean_rho(cal, bg):.4f}" for bg in scene.BACKGROUNDS),
        "",
        "[threshold]                        # the test statistic's threshold per background (operating point)",
        *(f"{bg} = {t:.2f}" for bg, t in cal.tau.items()),
        "",
        "[false_tracks_per_hour]             # full frame, measured at the threshold (counted onsets / exposure)",
        *(f"{bg} = {m.rate(cal.tau[bg])[0]:.4f}" for bg, m in cal.false_alarms.items()),
        *_measured_sections(cal),
        *_class_sections(cal),
    ]
    return "\n".join(lines) + "\n"


def _measured_sections(cal: Calibration) -> list[str]:
    """The profile's ``[false_tracks_measured.<background>]`` tables: the counts behind each false-track rate."""
    lines = []
    for bg, m in cal.false_alarms.items():
        rate, k, lo, hi = m.rate(cal.tau[bg])
        ladder, counts = m.taus.tolist(), m.onsets.tolist()
        lines += [
            "",
            f"[false_tracks_measured.{bg}]   # target-free {WINDOW_PX} px windows; exact Poisson 95 % interval",
            f"frames = {m.frames}",
            f"exposure_h = {m.exposure_h:.8f}   # full-frame hours: frames x 0.1 s x window / full-frame area",
            f"onsets = {k}",
            f"low_per_hour = {lo:.4f}",
            f"high_per_hour = {hi:.4f}",
            f"ladder_tau = [{', '.join(f'{t:g}' for t in ladder)}]",
            f"ladder_onsets = [{', '.join(str(c) for c in counts)}]",
        ]
        if bg in cal.extra:  # the pooled counts' provenance, and the own count apart (to pool other files with)
            x, own = cal.extra[bg], cal.own_false_alarms[bg]
            lines += [
                f"pooled_files = [{', '.join(json.dumps(p) for p in x.files)}]  # false_track_count",
                f"pooled_chunks = {x.chunks}",
                f"pooled_frames = {x.measurement.frames}",
                f"own_frames = {own.frames}   # the calibration's own count (--sky-frames)",
                f"own_ladder_onsets = [{', '.join(str(c) for c in own.onsets.tolist())}]",
            ]
    return lines


def _class_sections(cal: Calibration) -> list[str]:
    """The profile's ``[class.<name>]`` tables: each target class's geometry and detection fit per background."""
    lines = []
    for cname in approach_geometry(cal.shape):
        target = target_for(cname, cal.shape)
        height = (
            f"height_m = {target.height_m!r}   # equivalent height: frontal area {target.frontal_area_m2:.4f} "
            "m^2 / span"
            if target.parts
            else f"height_m = {target.height_m}"
        )
        lines += ["", f"[class.{cname}]", f"span_m = {target.span_m}", height, f"contrast = {target.contrast}"]
        for bg in scene.BACKGROUNDS:
            f = cal.detection[cname, bg]
            fitted = f"{{p50 = {f.p50:.5f}, scale = {f.scale:.5f}}}"
            lines.append(f"{bg} = {fitted}   # rho {f.rho:.3f}, {f.n_frames} frames")
    return lines


def _mean_rho(cal: Calibration, background: str | None = None) -> float:
    fits: list[DetectionFit] = [f for (_, bg), f in cal.detection.items() if background in (None, bg)]
    return float(np.average([f.rho for f in fits], weights=[f.n_frames for f in fits]))
