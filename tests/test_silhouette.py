"""Faithful head-on silhouettes: rendered coverage against the analytic union (area, centroid), the default ellipse
classes unchanged, and the equivalent height that makes the statistical model's signal the frontal area."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from study.world.sensing.calibration.calibrate import range_for_signal
from study.world.sensing.imaging import scene, silhouette
from study.world.sensing.imaging.silhouette import Primitive

FLAT_DN = 170.0


def _signal(parts, px_per_m, uv, angle_rad=0.0, blur_sigma_px=0.0, shape=(400, 520)):
    """Coverage image (target signal / (|C| B)) of the silhouette on a flat sky, before noise."""
    flat = np.full(shape, FLAT_DN, np.float32)
    image = scene.render(
        flat,
        (0, 0),
        uv,
        (0.0, 0.0),
        -0.5,
        None,
        angle_rad=angle_rad,
        blur_sigma_px=blur_sigma_px,
        shape=(parts, px_per_m),
    )
    return (flat - image) / np.float32(0.5 * FLAT_DN)


def _centroid(signal):
    rows, cols = np.indices(signal.shape)
    total = signal.sum()
    return float((signal * (cols + 0.5)).sum() / total), float((signal * (rows + 0.5)).sum() / total)


def test_overlap_counts_once_against_closed_form():
    """A 2 x 1 m ellipse crossed by a 4 m x 0.3 m band through its centre: union = ellipse + band - the ellipse's
    slice |z| <= 0.15 (closed form a b [s sqrt(1 - s^2) + asin s] between s = -+0.15 / b), not the sum."""
    a, b, t = 1.0, 0.5, 0.3
    parts = (Primitive("ellipse", 2 * a, 2 * b, 0.0, 0.0), Primitive("rectangle", 4.0, t, 0.0, 0.0))
    s = 0.5 * t / b
    inside = 2.0 * a * b * (s * math.sqrt(1.0 - s * s) + math.asin(s))
    union = math.pi * a * b + 4.0 * t - inside
    px_per_m = 40.0
    total = _signal(parts, px_per_m, (200.3, 150.7), shape=(300, 400)).sum() / px_per_m**2
    assert total == pytest.approx(union, rel=0.005)
    assert silhouette.frontal_area_m2(parts) == pytest.approx(union, rel=1e-4)
    assert abs(total - (math.pi * a * b + 4.0 * t)) > 0.2  # the sum would be 0.24 m^2 more


@pytest.mark.parametrize("name,px_per_m", [("ga_single", 40.0), ("small_uav", 150.0)])
@pytest.mark.parametrize("angle_rad", [0.0, 0.3])
@pytest.mark.parametrize("blur_sigma_px", [0.0, scene.BLUR_SIGMA_PX])
def test_rendered_area_and_centroid_match_union(name, px_per_m, angle_rad, blur_sigma_px):
    """Resolved (the Cessna's wing 7 px thick, the UAV's 4 px): coverage sum within 1 % of the union's area,
    centroid within 0.1 px of the union's centroid carried through the same pose."""
    parts = scene.faithful_class(name).parts
    u, v = 260.4, 200.6
    sig = _signal(parts, px_per_m, (u, v), angle_rad, blur_sigma_px)
    poly = silhouette.frontal_polygon(parts)
    assert sig.sum() / px_per_m**2 == pytest.approx(poly.area, rel=0.01)
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    cx, cz = poly.centroid.x, poly.centroid.y
    expected = (u + px_per_m * (c * cx + s * cz), v + px_per_m * (s * cx - c * cz))
    got = _centroid(sig)
    assert math.hypot(got[0] - expected[0], got[1] - expected[1]) < 0.1


def test_frontal_areas_and_equivalent_height():
    """The docstring figures; the equivalent height is area / span, so the model's signal span x height x
    (fx / R)^2 |C(R)| is the frontal area in px^2 times the apparent contrast (range_for_signal inverts it)."""
    ga, uav = scene.faithful_class("ga_single"), scene.faithful_class("small_uav")
    assert ga.frontal_area_m2 == pytest.approx(3.894, abs=0.002)
    assert uav.frontal_area_m2 == pytest.approx(0.1179, abs=0.0002)
    assert scene.GA_SINGLE.frontal_area_m2 == pytest.approx(math.pi / 4 * 11.0 * 1.5)
    for cls in (ga, uav):
        assert cls.span_m * cls.height_m == pytest.approx(cls.frontal_area_m2, rel=1e-12)
        fx, r = 672.2, 800.0
        x = cls.frontal_area_m2 * (fx / r) ** 2 * abs(scene.apparent_contrast(cls.contrast, r))
        assert range_for_signal(cls, x, fx) == pytest.approx(r, rel=1e-9)
    with pytest.raises(ValueError, match="faithful class"):
        scene.faithful_class("airliner")
    with pytest.raises(ValueError, match="kind"):
        Primitive("triangle", 1.0, 1.0, 0.0, 0.0)


# sha256 (first 16 hex digits) of frames rendered by the pipeline before the faithful classes existed (commit
# 2ec4fcd): the default classes, both backgrounds, noise on, fixed seed.
DEFAULT_FRAMES = {
    ("small_uav", "blue_sky"): "613ce685482cc0f4",
    ("small_uav", "clutter"): "318396622f3c40c2",
    ("ga_single", "blue_sky"): "53f4e3983517e136",
    ("ga_single", "clutter"): "47e6445c3a3820a6",
}


@pytest.mark.parametrize("key", sorted(DEFAULT_FRAMES))
def test_default_classes_render_bit_identical(key):
    cls, bg = scene.TARGET_CLASSES[key[0]], key[1]
    rng = np.random.default_rng(21)
    sky = scene.sky(64, 48, bg, rng)
    size = scene.target_size_px(cls, 900.0, 672.2)
    assert scene.target_shape(cls, 900.0, 672.2) is None
    image = scene.render(sky, (0, 0), (30.3, 22.8), size, -0.4, rng, angle_rad=0.2)
    assert hashlib.sha256(image.tobytes()).hexdigest()[:16] == DEFAULT_FRAMES[key]
