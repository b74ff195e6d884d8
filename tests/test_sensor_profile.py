"""The statistical detector of a sensor profile: Markov stationary rate and correlation, false-track rate and
duration against their parameters, acquisition, and the calibration fit recovering known parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.world.sensing.calibration.sensor_fit import false_tracks, fit_detection
from study.world.sensing.detector_model import ProfileDetector
from study.world.sensing.sensor_profile import parse_profile

FX = 960.0 / math.tan(math.radians(55.0))


def make_profile(
    rho=0.8, acquisition=0, per_hour=0.0, duration_s=1.0, speed=5.0, p50=0.3, scale=0.3, burst_hz=0.0, burst_s=0.5
):
    table = {"p50": p50, "scale": scale}
    data = {
        "profile": {
            "name": "test",
            "fx_px": FX,
            "visibility_m": 20000.0,
            "markov_persistence": rho,
            "acquisition_frames": acquisition,
            "false_track_mean_duration_s": duration_s,
            "false_track_speed_px_s": speed,
            "dropout_burst_rate_hz": burst_hz,
            "dropout_burst_mean_s": burst_s,
        },
        "false_tracks_per_hour": {"blue_sky": per_hour, "clutter": per_hour},
        "class": {
            "small_uav": {"span_m": 2.9, "height_m": 0.35, "contrast": -0.35, "blue_sky": table, "clutter": table}
        },
    }
    return parse_profile(data, "test.toml")


def run_model(model, n, rng, range_m, visible=True):
    """Per-frame (target reported, false pixel or None, burst) for n frames at a fixed range."""
    out = []
    for _ in range(n):
        out.append(model.step(rng.random(8), rng.standard_normal(4), visible, 2.9, range_m))
    return out


def range_for_probability(profile, p):
    cls = profile.classes[0]
    return profile.range_at(cls, "blue_sky", p, FX)


def test_markov_stationary_rate_and_persistence():
    rho, p = 0.8, 0.3
    prof = make_profile(rho=rho)
    model = ProfileDetector(prof, "blue_sky", 0.1, 1920.0, 1080.0, FX)
    r = range_for_probability(prof, p)
    cls = prof.classes[0]
    assert prof.probability(cls, "blue_sky", prof.signal(cls, 2.9, r, FX)) == pytest.approx(p, abs=1e-6)
    d = np.array([o[0] for o in run_model(model, 100_000, np.random.default_rng(1), r)], float)
    n_eff = len(d) * (1 - rho) / (1 + rho)
    assert abs(d.mean() - p) < 4.0 * math.sqrt(p * (1 - p) / n_eff)
    lag1 = np.corrcoef(d[:-1], d[1:])[0, 1]
    assert lag1 == pytest.approx(rho, abs=0.02)
    # An independent-draw detector (rho = 0) would fail the persistence check: its lag-1 correlation is ~0.
    prof0 = make_profile(rho=0.0)
    d0 = np.array(
        [
            o[0]
            for o in run_model(
                ProfileDetector(prof0, "blue_sky", 0.1, 1920.0, 1080.0, FX), 50_000, np.random.default_rng(2), r
            )
        ],
        float,
    )
    assert abs(np.corrcoef(d0[:-1], d0[1:])[0, 1]) < 0.03


def test_false_track_rate_duration_and_motion_match_parameters():
    per_hour, duration_s, speed = 360.0, 1.0, 8.0
    prof = make_profile(per_hour=per_hour, duration_s=duration_s, speed=speed)
    model = ProfileDetector(prof, "clutter", 0.1, 1920.0, 1080.0, FX)
    out = run_model(model, 100_000, np.random.default_rng(3), 1e6, visible=False)
    alive = np.array([o[1] is not None for o in out])
    u = np.array([o[1][0] if o[1] else np.nan for o in out])
    v = np.array([o[1][1] if o[1] else np.nan for o in out])
    onsets = np.sum(alive[1:] & ~alive[:-1])
    free_h = np.sum(~alive[:-1]) * 0.1 / 3600.0  # onsets can only happen while no false track is alive
    expected = per_hour * free_h
    assert abs(onsets - expected) < 4.0 * math.sqrt(expected)
    fit = false_tracks(alive, u, v, np.zeros(len(alive), int), 0.1)
    # Exponential duration of mean 1 s sampled at 10 Hz: a track alive k frames has P = q (1-q)^(k-1), mean 1/q.
    q = 1.0 - math.exp(-0.1 / duration_s)
    assert fit.mean_duration_s == pytest.approx(0.1 / q, rel=0.06)
    assert fit.speed_px_s == pytest.approx(speed, rel=0.12)  # tracks that leave the image end early: a few %


def test_acquisition_suppresses_first_frames_in_view():
    prof = make_profile(rho=0.0, acquisition=4)
    model = ProfileDetector(prof, "blue_sky", 0.1, 1920.0, 1080.0, FX)
    rng = np.random.default_rng(4)
    close = 50.0  # p = 1 to double precision
    for _ in range(3):
        reported = [o[0] for o in run_model(model, 10, rng, close)]
        assert reported == [False] * 4 + [True] * 6
        run_model(model, 1, rng, close, visible=False)  # leaves the view: acquisition starts again


def test_dropout_bursts_match_rate_and_length():
    prof = make_profile(burst_hz=0.2, burst_s=0.5)
    model = ProfileDetector(prof, "blue_sky", 0.1, 1920.0, 1080.0, FX)
    burst = np.array([o[2] for o in run_model(model, 100_000, np.random.default_rng(5), 1e6, visible=False)])
    starts = np.sum(burst[1:] & ~burst[:-1])
    q_start, q_end = 1 - math.exp(-0.02), 1 - math.exp(-0.2)
    assert burst.mean() == pytest.approx(q_start / (q_start + q_end), rel=0.08)  # two-state chain stationary
    assert starts / np.sum(~burst) == pytest.approx(q_start, rel=0.08)


def test_calibration_fit_recovers_known_parameters():
    """Data generated by the statistical model over approaches (the signal sweeping through the logistic)."""
    p50, scale, rho = 0.3, 0.35, 0.7
    prof = make_profile(rho=rho, p50=p50, scale=scale)
    cls = prof.classes[0]
    rng = np.random.default_rng(6)
    xs, ds, runs = [], [], []
    far, near = range_for_probability(prof, 0.02), range_for_probability(prof, 0.995)
    for run in range(60):
        model = ProfileDetector(prof, "blue_sky", 0.1, 1920.0, 1080.0, FX)
        for r in np.linspace(far, near, 400):
            xs.append(prof.signal(cls, 2.9, r, FX))
            ds.append(model.step(rng.random(8), rng.standard_normal(4), True, 2.9, r)[0])
            runs.append(run)
    fit = fit_detection(np.array(xs), np.array(ds), np.array(runs))
    assert fit.p50 == pytest.approx(p50, rel=0.04)
    assert fit.scale == pytest.approx(scale, rel=0.08)
    assert fit.rho == pytest.approx(rho, abs=0.03)


# --- the profile inside CameraSensor, the lens-preset fix, the image pipeline in the loop -------------------------

from dataclasses import replace  # noqa: E402

from study.world.flight.state import AircraftState  # noqa: E402
from study.world.sensing.camera_choice import make_sensor  # noqa: E402
from study.world.sensing.sensor import CameraSensor, SensorParams  # noqa: E402
from study.world.sensing.sensor_profile import load_profile  # noqa: E402


def _host() -> AircraftState:
    zero = np.zeros(3)
    return AircraftState(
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


def test_wide_angle_preset_detects_by_angular_size():
    """Same resolution, same imaged field: the barrel-lens preset's K has a 47 % longer focal length, but detection
    uses the imaged field's pinhole, 960 / tan(55 deg) px per rad, as the pinhole camera does."""
    wide, pin = SensorParams.wide_angle_action_camera(), SensorParams()
    fx_visible = 960.0 / math.tan(math.radians(55.0))
    assert wide.camera().fx_px / fx_visible == pytest.approx(1.4674, abs=1e-3)
    assert wide.angular_fx_px == pytest.approx(fx_visible, rel=1e-9)
    assert pin.angular_fx_px == pytest.approx(fx_visible, rel=1e-12)
    # The logistic detector then gives the same probability at the same range with either lens.
    host, target = _host(), np.array([1000.0, 0.0, -300.0])
    rates = []
    for params in (
        replace(pin, detection_p50_px=2.0, detection_scale_px=0.3),
        replace(wide, detection_p50_px=2.0, detection_scale_px=0.3),
    ):
        sensor = CameraSensor(replace(params, pixel_noise_px=0.0), np.random.default_rng(9))
        rates.append(np.mean([sensor.capture(0.1 * k, host, target, 2.9) is not None for k in range(4000)]))
    assert rates[0] == rates[1]  # same draws (common random numbers), same probabilities


def test_sensor_params_profile_errors_name_the_field():
    with pytest.raises(ValueError, match="profile: sensor profile 'no-such' not found"):
        SensorParams(profile="no-such")
    with pytest.raises(ValueError, match="background must be one of blue_sky, clutter"):
        SensorParams(background="fog")
    with pytest.raises(ValueError, match="pipeline must be one of"):
        SensorParams(pipeline="magic")
    with pytest.raises(ValueError, match="false_alarm_rate_per_frame must be 0 with a profile"):
        SensorParams(profile="realistic", false_alarm_rate_per_frame=0.01)
    with pytest.raises(ValueError, match="p50 must be a number"):
        bad = {
            "span_m": 2.0,
            "height_m": 0.3,
            "contrast": -0.3,
            "blue_sky": {"p50": -1.0, "scale": 0.1},
            "clutter": {"p50": 1.0, "scale": 0.1},
        }
        parse_profile({**_table(), "class": {"x": bad}}, "bad.toml")


def _table():
    return {
        "profile": {
            "fx_px": FX,
            "visibility_m": 2e4,
            "markov_persistence": 0.5,
            "acquisition_frames": 0,
            "false_track_mean_duration_s": 1.0,
            "false_track_speed_px_s": 1.0,
        },
        "false_tracks_per_hour": {"blue_sky": 0.0, "clutter": 0.0},
    }


def test_camera_sensor_with_profile_detects_at_the_profile_probability():
    prof = load_profile("realistic")
    cls = prof.class_for_span(2.9)
    params = SensorParams(profile="realistic", pixel_noise_px=0.0)
    r = prof.range_at(cls, "blue_sky", 0.5, params.angular_fx_px)
    sensor = CameraSensor(params, np.random.default_rng(10))
    host, target = _host(), np.array([r, 0.0, -300.0])
    reports = [sensor.capture(0.1 * k, host, target, 2.9) for k in range(20_000)]
    true = np.array([d is not None and not d.is_false_alarm for d in reports], float)
    rho = prof.markov_persistence
    n_eff = len(true) * (1 - rho) / (1 + rho)
    assert abs(true.mean() - 0.5) < 4.0 * math.sqrt(0.25 / n_eff) + prof.acquisition_frames / len(true)


def test_image_pipeline_in_the_loop_detects_a_near_target():
    """A GA aircraft dead ahead at 800 m against blue sky: the full-frame search acquires it, the window tracks it,
    reports are on the imaged pixel, none false."""
    params = SensorParams(profile="realistic", pipeline="image", pixel_noise_px=0.0)
    sensor = make_sensor(params, np.random.default_rng(12))
    host, target = _host(), np.array([800.0, 15.0, -305.0])
    pixel, _ = sensor.imaged_pixel(host, target)
    reports = [sensor.capture(0.1 * k, host, target, 11.0) for k in range(80)]
    got = [d for d in reports if d is not None]
    assert len(got) >= 20
    assert not any(d.is_false_alarm for d in got)
    assert all(math.hypot(d.u_px - pixel[0], d.v_px - pixel[1]) < 1.5 for d in got)
    assert sensor.window_frames > 0 and sensor.full_frames >= 1


def test_cli_sensor_bad_input_is_one_line_error(capsys):
    from study.cli import main

    assert main(["sensor", "calibrate", "--name", "x", "--approaches", "0"]) == 2
    assert capsys.readouterr().err.strip() == "saa sensor calibrate: --approaches must be >= 1, got 0"
    assert main(["sensor", "show", "no-such"]) == 2
    assert capsys.readouterr().err.startswith("saa sensor show: sensor profile 'no-such' not found")
    assert main(["sensor", "show", "realistic"]) == 0
    table = capsys.readouterr().out
    prof = load_profile("realistic")
    r50 = prof.range_at(prof.class_for_span(2.9), "blue_sky", 0.5)
    assert f"small_uav   blue_sky   {r50:>10.0f}" in table
