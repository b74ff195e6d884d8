"""Image-level pipeline: rendered centroid against the projected pixel, CMO against its closed form and its
threshold, the HMM bank's acquisition delay against its design recursion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.world.sensing.imaging import scene
from study.world.sensing.imaging.cmo import cmo, detect_cmo
from study.world.sensing.imaging.hmm import HMMDesign, HMMFilterBank


def _centroid(signal: np.ndarray) -> tuple[float, float]:
    rows, cols = np.indices(signal.shape)
    total = signal.sum()
    return float((signal * (cols + 0.5)).sum() / total), float((signal * (rows + 0.5)).sum() / total)


@pytest.mark.parametrize("range_m", [300.0, 900.0, 2500.0])
@pytest.mark.parametrize("angle_rad", [0.0, 0.4])
def test_rendered_centroid_matches_projection(range_m, angle_rad):
    rng = np.random.default_rng(11)
    fx = 960.0 / math.tan(math.radians(55.0))
    size = scene.target_size_px(scene.GA_SINGLE, range_m, fx)
    sky = scene.sky(96, 80, "blue_sky", rng)
    for _ in range(5):
        u, v = rng.uniform(30.0, 60.0, 2)
        image = scene.render(sky, (0, 0), (u, v), size, -0.5, None, angle_rad=angle_rad)
        background = scene.blur(sky.copy())
        cu, cv = _centroid(background - image)  # the target's (blurred) signal
        assert math.hypot(cu - u, cv - v) < 0.1


def test_rendered_signal_is_contrast_times_area():
    """Area coverage keeps a sub-pixel target's integrated signal: C * B * pi/4 * w * h (flat sky, before noise)."""
    flat = np.full((40, 40), 170.0, np.float32)
    w, h = 1.3, 0.4
    image = scene.render(flat, (0, 0), (20.2, 19.7), (w, h), -0.4, None)
    assert (flat - image).sum() == pytest.approx(0.4 * 170.0 * math.pi / 4 * w * h, rel=0.02)


def test_cmo_closed_form_on_point_and_on_large_blob():
    """A one-pixel dark target of contrast C on a flat sky B: closing restores B, opening keeps B (1 + C), so
    CMO = -C B at the target; a blob wider than the 5 x 5 element survives both and gives 0 at its centre."""
    B, C = 170.0, -0.3
    image = np.full((31, 31), B, np.float32)
    image[15, 15] = B * (1 + C)
    out = cmo(image)
    assert out[15, 15] == pytest.approx(-C * B, rel=1e-6)
    assert np.abs(np.delete(out.ravel(), 15 * 31 + 15)).max() == pytest.approx(0.0, abs=1e-4)
    blob = np.full((31, 31), B, np.float32)
    blob[12:19, 12:19] = B * (1 + C)
    assert cmo(blob)[15, 15] == pytest.approx(0.0, abs=1e-4)


def test_cmo_detects_known_contrast_and_misses_below_threshold():
    rng = np.random.default_rng(5)
    sky = np.full((64, 64), scene.SKY_DN, np.float32)
    threshold = 10.0  # above the noise's largest score on 64 x 64 px (about 7)
    size = (2.0, 2.0)
    hits, misses = 0, 0
    for _ in range(40):
        u, v = rng.uniform(10.0, 54.0, 2)
        strong = scene.render(sky, (0, 0), (u, v), size, -0.5, rng)  # blurred peak 39 DN, score ~ 22
        weak = scene.render(sky, (0, 0), (u, v), size, -0.05, rng)  # ten times fainter: score ~ 2, below 10
        pixel, _ = detect_cmo(strong, threshold)
        hits += pixel is not None and math.hypot(pixel[0] - u, pixel[1] - v) < 1.5
        pixel, _ = detect_cmo(weak, threshold)
        misses += pixel is None or math.hypot(pixel[0] - u, pixel[1] - v) >= 1.5
    assert hits == 40
    assert misses == 40


@pytest.mark.parametrize("score,tau", [(8.0, 4.0), (8.0, 8.0), (6.0, 4.0), (10.0, 15.0)])
def test_hmm_acquisition_delay_matches_design(score, tau):
    design = HMMDesign(tau=tau)
    shape = (48, 64)
    bank = HMMFilterBank(shape, design)
    frame = np.zeros(shape, np.float32)
    frame[20, 30] = score
    expected = design.acquisition_frames(score, shape[0] * shape[1])
    assert expected > 1
    declared = None
    for k in range(1, 200):
        statistic, best = bank.update(frame)
        if statistic >= tau:
            declared = k
            assert bank.peak(best) == (30, 20)
            break
    assert declared == expected


def test_hmm_silent_frames_do_not_declare():
    design = HMMDesign(tau=2.0)
    bank = HMMFilterBank((32, 32), design)
    for _ in range(50):
        statistic, _ = bank.update(np.zeros((32, 32), np.float32))
    assert statistic < 0.0  # no target: each frame's likelihood ratio is below one


def test_cloud_field_has_the_spectrum_of_cloud_radiance():
    """Above the radiative smoothing scale the clutter's radially integrated power spectrum falls as f^-5/3
    (Cahalan and Snider 1989): log-log slope of the 2-D spectrum + 1 (the ring's circumference) over 60-300 px.
    The first version's octave amplitudes (wavelength^0.85) gave -2.8 here. Below the scale each octave's amplitude
    falls in proportion to the wavelength (f^-3), continuous at the break."""
    amp = scene.cloud_octave_amplitude
    assert amp(512.0) / amp(256.0) == pytest.approx(2.0 ** (1.0 / 3.0))
    assert amp(8.0) / amp(4.0) == pytest.approx(2.0)
    s = scene.CLOUD_SMOOTHING_PX
    assert amp(s * (1 - 1e-9)) == pytest.approx(amp(s), rel=1e-6)
    rng = np.random.default_rng(3)
    n = 1024
    window = np.outer(np.hanning(n), np.hanning(n))
    power = np.zeros((n, n))
    for _ in range(4):
        f = scene.cloud_field(n, n, rng).astype(np.float64)
        power += np.abs(np.fft.fft2((f - f.mean()) * window)) ** 2
    k = np.hypot(np.fft.fftfreq(n)[:, None], np.fft.fftfreq(n)[None, :])
    band = (k > 1.0 / 300.0) & (k < 1.0 / 60.0)
    slope_1d = np.polyfit(np.log(k[band]), np.log(power[band]), 1)[0] + 1.0
    assert slope_1d == pytest.approx(-5.0 / 3.0, abs=0.35)
