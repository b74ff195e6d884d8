"""Detection range of the image pipeline when one physical number changes: resolution, target shape, sensor noise.

    python scripts/range_sensitivity.py CLASS BACKGROUND [--fx-px 835] [--height-m 0.54] [--noise-dn 1.7] \\
        [--shape faithful] [--start-m 5000] [--end-m 300] [--approaches 8] [--seed 5]

Flies the calibration's head-on approaches (``study.world.sensing.calibration.calibrate.approach_geometry``, started
farther and
ended later for a finer camera, so the far end is still undetected and the target's height stays under 4 px) at the
profile's threshold for the background, fits the statistical model's logistic to them and prints R(0.5) from the
fit and from 100 m / 50 m range bins, as the validation table of docs/sensor.md ("R(0.5) at 1.20 mrad/px", and the
GA shape and noise sensitivities below it). ``--noise-dn`` sets the noise at the sky level (read noise 1 DN plus
shot noise); the threshold is kept, as the CMO score is normalized to the frame's noise. ``--shape faithful`` draws
the class's head-on silhouette (``scene.faithful_class``); the fit's signal is then the frontal area in px^2 times
the contrast (the class's equivalent height is area / span). The faithful small UAV's approaches end at 60 m
(``calibration.APPROACH_FAITHFUL``, scaled as above), as its R(0.5) on our camera is under the ellipse's 150 m end
range. ``--scale-clouds``: the cloud texture's smoothing break (set in px for our camera) scaled with the focal
length: the same clouds in angle.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np

from study.world.sensing.calibration.calibrate import approach_geometry, fit_signal, range_for_signal
from study.world.sensing.calibration.sensor_fit import fit_detection
from study.world.sensing.imaging import scene
from study.world.sensing.imaging.approach import FrameRecord, fly_approach
from study.world.sensing.sensor_profile import load_profile


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("target", choices=sorted(scene.TARGET_CLASSES))
    parser.add_argument("background", choices=scene.BACKGROUNDS)
    parser.add_argument("--fx-px", type=float, default=None, help="focal length, px/rad (default: the profile's)")
    parser.add_argument("--height-m", type=float, default=None, help="the target ellipse's height")
    parser.add_argument("--noise-dn", type=float, default=None, help="noise at the sky level (DN)")
    parser.add_argument("--shape", choices=("ellipse", "faithful"), default="ellipse")
    parser.add_argument("--start-m", type=float, default=None, help="approach start range (default: scaled)")
    parser.add_argument("--end-m", type=float, default=None, help="approach end range (default: scaled)")
    parser.add_argument(
        "--scale-clouds",
        action="store_true",
        help="clutter: the clouds' smoothing break in px scaled with the focal length (same in angle)",
    )
    parser.add_argument("--approaches", type=int, default=8)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    prof = load_profile("realistic")
    fx = args.fx_px or prof.fx_px
    target = scene.faithful_class(args.target) if args.shape == "faithful" else scene.TARGET_CLASSES[args.target]
    if args.height_m and target.parts:
        parser.error("--height-m changes the ellipse; the faithful shape has its own")
    if args.height_m:
        target = dataclasses.replace(target, height_m=args.height_m)
    if args.noise_dn:
        scene.READ_DN, scene.GAIN_DN = 1.0, (args.noise_dn**2 - 1.0) / scene.SKY_DN
    if args.scale_clouds:
        _scale_clouds(fx / prof.fx_px)
    r0, r1, speed = approach_geometry(args.shape)[args.target]
    scale = max(1.0, fx / prof.fx_px)
    r0, r1 = r0 * (1.5 if scale > 1.0 or args.noise_dn else 1.0), r1 * scale
    r0, r1 = args.start_m or r0, args.end_m or r1
    if not r0 > r1 > 0.0:
        parser.error(f"--start-m must exceed --end-m > 0, got {r0} and {r1}")
    cpu = time.process_time()
    rng = np.random.default_rng(args.seed)
    rec = FrameRecord.concat(
        [fly_approach(target, args.background, r0, r1, speed, fx, rng) for _ in range(args.approaches)]
    )
    detected = rec.detected(prof.threshold[args.background])
    fit = fit_detection(fit_signal(rec, target), detected, rec.run)  # faithful: the frontal area in px^2 x |C|
    width = 50.0 if args.target == "small_uav" else 100.0
    index = np.floor(rec.range_m / width).astype(int)
    bins = [(i + 0.5) * width for i in np.unique(index) if detected[index == i].mean() >= 0.5]
    print(
        f"{target.name} / {args.background}, fx {fx:.1f} px/rad ({1000.0 / fx:.2f} mrad/px), "
        f"{target.span_m} x {target.height_m:.3f} m ({target.frontal_area_m2:.3f} m^2), {args.approaches} approaches "
        f"{r0:.0f}-{r1:.0f} m, seed {args.seed}: p50 {fit.p50:.3f} px^2, scale {fit.scale:.3f}; "
        f"R(0.5) fit {range_for_signal(target, fit.p50, fx):.0f} m, bins {max(bins, default=math.nan):.0f} m; "
        f"bins detected at the far end {detected[index == index.max()].mean():.2f}, near end "
        f"{detected[index == index.min()].mean():.2f}; {time.process_time() - cpu:.0f} s CPU"
    )


def _scale_clouds(factor: float) -> None:
    """The cloud spectrum's radiative-smoothing break (20 px at our 1.49 mrad/px) kept at the same angle on a camera
    ``factor`` times finer; the field's normalization follows the octaves' summed variance, so the cloud cover's
    fraction stays."""

    def power() -> float:
        wavelengths = 2 ** np.arange(
            round(math.log2(scene.CLOUD_SMALLEST_PX)), round(math.log2(scene.CLOUD_LARGEST_PX)) + 1
        )
        return float(sum(scene.cloud_octave_amplitude(float(w)) ** 2 for w in wavelengths))

    before = power()
    scene.CLOUD_SMOOTHING_PX *= factor
    scene.CLOUD_FIELD_STD *= math.sqrt(power() / before)


if __name__ == "__main__":
    main()
