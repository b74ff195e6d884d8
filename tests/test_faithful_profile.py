"""A profile calibrated on the faithful head-on silhouettes (``saa sensor calibrate --shape faithful``): a tiny
calibration reads back with its shape and the silhouettes' span and equivalent height, a bad shape is refused in
one line, the fit's signal is the frontal area x fx^2 / R^2 x |C(R)| in closed form, and the image pipeline in the
loop draws the silhouette the profile was fitted on."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from study.cli import main
from study.world.sensing import sensor_profile
from study.world.sensing.calibration import calibrate as calibration
from study.world.sensing.imaging import scene, silhouette
from study.world.sensing.imaging.approach import fly_approach
from study.world.sensing.sensor_profile import parse_profile

FX = 672.2  # px/rad: the paper camera (1920 px over 110 deg)
AREA_M2 = {"small_uav": 0.118, "ga_single": 3.894}  # the silhouettes' frontal areas (silhouette.py docstring)


@pytest.fixture(scope="module")
def tiny_profile(tmp_path_factory):
    """A faithful calibration on one approach per class and background, shortened (the transition kept: small UAV
    R(0.5) ~110 m, GA ~1 km against blue sky), 500 sky frames: 'point', as so small an exposure cannot demonstrate
    the budget."""
    out = tmp_path_factory.mktemp("faithful") / "faithful_tiny.toml"
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(calibration.APPROACH_FAITHFUL, "small_uav", (400.0, 60.0, 50.0))
        mp.setitem(calibration.APPROACH_FAITHFUL, "ga_single", (2000.0, 300.0, 100.0))
        code = main(
            [
                "sensor",
                "calibrate",
                "--name",
                "faithful_tiny",
                "--shape",
                "faithful",
                "--approaches",
                "1",
                "--sky-frames",
                "500",
                "--false-track-rule",
                "point",
                "--seed",
                "3",
                "--out",
                str(out),
            ]
        )
    assert code == 0
    return out


def test_faithful_calibration_reads_back_with_its_shape_and_silhouettes(tiny_profile):
    text = tiny_profile.read_text()
    prof = parse_profile(tomllib.loads(text), str(tiny_profile))
    assert prof.shape == "faithful"
    assert "--shape faithful" in prof.regenerate and "--false-track-rule point" in prof.regenerate
    for cname, parts in (("small_uav", silhouette.SMALL_UAV_PARTS), ("ga_single", silhouette.GA_SINGLE_PARTS)):
        cls = next(c for c in prof.classes if c.name == cname)  # the base names: class_for_span unchanged
        assert cls.span_m == scene.TARGET_CLASSES[cname].span_m
        assert cls.span_m * cls.height_m == pytest.approx(AREA_M2[cname], abs=5e-4)
        assert cls.height_m == pytest.approx(silhouette.frontal_area_m2(parts) / cls.span_m, rel=1e-12)
    assert prof.class_for_span(2.9).name == "small_uav" and prof.class_for_span(11.0).name == "ga_single"
    # The faithful UAV is 30 x less area than the Cessna: it is seen much nearer (R(0.5) ~110 m vs ~1 km).
    uav, ga = prof.class_for_span(2.9), prof.class_for_span(11.0)
    assert 40.0 < prof.range_at(uav, "blue_sky", 0.5) < 300.0
    assert 3.0 * prof.range_at(uav, "blue_sky", 0.5) < prof.range_at(ga, "blue_sky", 0.5) < 2500.0
    # An old profile (no shape) is an ellipse profile; an unknown shape is one line naming the field.
    assert parse_profile(tomllib.loads(text.replace('shape = "faithful"', "")), "p.toml").shape == "ellipse"
    with pytest.raises(ValueError, match=r"^p.toml: profile.shape = 'round'; allowed ellipse, faithful$"):
        parse_profile(tomllib.loads(text.replace('shape = "faithful"', 'shape = "round"')), "p.toml")


def test_bad_shape_is_refused(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sensor", "calibrate", "--name", "x", "--shape", "round"])
    assert exc.value.code == 2
    assert "argument --shape: invalid choice: 'round'" in capsys.readouterr().err.strip().splitlines()[-1]
    with pytest.raises(ValueError, match="target shape must be one of ellipse, faithful, got 'round'"):
        calibration.approach_geometry("round")


@pytest.mark.parametrize("cname", ["small_uav", "ga_single"])
def test_fit_signal_is_the_frontal_area_in_closed_form(cname):
    """frontal area (shapely's union, independent of the renderer) x fx^2 / R^2 x |C0| exp(-3.912 R / V), on the
    frames of a real approach; and the profile reader's signal with the written equivalent height is the same."""
    target = calibration.target_for(cname, "faithful")
    r0, r1 = (300.0, 250.0) if cname == "small_uav" else (1500.0, 1200.0)
    rec = fly_approach(target, "blue_sky", r0, r1, 50.0, FX, np.random.default_rng(4))
    area = silhouette.frontal_area_m2(target.parts)
    expected = area * FX**2 / rec.range_m**2 * abs(target.contrast) * np.exp(-3.912 * rec.range_m / 20_000.0)
    np.testing.assert_allclose(calibration.fit_signal(rec, target), expected, rtol=1e-9)
    cls = sensor_profile.ClassModel(cname, target.span_m, target.height_m, target.contrast, {}, {})
    prof = sensor_profile.SensorProfile(cname, FX, 20_000.0, 0.5, 0, {}, 1.0, 0.0, 0.0, 0.5, (cls,), "p", {})
    for r, x in zip(rec.range_m, expected, strict=True):
        assert prof.signal(cls, target.span_m, r, FX) == pytest.approx(x, rel=1e-12)


def test_image_pipeline_in_the_loop_draws_the_profiles_silhouette(tiny_profile, monkeypatch):
    """With a faithful profile the in-the-loop camera renders the Cessna's silhouette at fx / R px per m; with an
    ellipse profile (realistic) it renders the ellipse."""
    from study.world.flight.state import AircraftState
    from study.world.sensing.camera_choice import make_sensor
    from study.world.sensing.sensor import SensorParams

    zero = np.zeros(3)
    host = AircraftState(
        t_s=0.0,
        position_ned_m=np.array([0.0, 0.0, -300.0]),
        velocity_ned_m_s=zero,
        velocity_body_m_s=zero,
        roll_rad=0.0,
        pitch_rad=0.0,
        yaw_rad=0.0,
        body_rates_rad_s=zero,
        airspeed_m_s=20.0,
        alpha_rad=0.0,
        beta_rad=0.0,
    )
    drawn = []
    render = scene.render
    monkeypatch.setattr(scene, "render", lambda *a, **k: (drawn.append(k.get("shape")), render(*a, **k))[1])
    target = np.array([800.0, 15.0, -305.0])
    try:
        for name, where in (("faithful_tiny", tiny_profile.parent), ("realistic", sensor_profile.PROFILE_DIR)):
            monkeypatch.setattr(sensor_profile, "PROFILE_DIR", where)
            sensor_profile.load_profile.cache_clear()
            params = SensorParams(profile=name, pipeline="image", pixel_noise_px=0.0)
            sensor = make_sensor(params, np.random.default_rng(12))
            _, range_m = sensor.imaged_pixel(host, target)
            drawn.clear()
            sensor.capture(0.0, host, target, 11.0)  # frame 0: a full-frame search
            assert len(drawn) == 1
            if name == "faithful_tiny":
                parts, px_per_m = drawn[0]
                assert parts == silhouette.GA_SINGLE_PARTS
                assert px_per_m == pytest.approx(params.angular_fx_px / range_m, rel=1e-12)
                assert 800.0 < range_m < 801.0
            else:
                assert drawn[0] is None
    finally:
        sensor_profile.load_profile.cache_clear()
