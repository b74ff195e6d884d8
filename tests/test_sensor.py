"""Camera sensor: geometry against the conventions page, lens distortion against the hand-written Brown model,
noise/detection/false-alarm/dropout statistics against binomial and chi tolerances, latency, parameter checks."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from saa_core.conventions import bearing_from_body, line_of_sight_body, rotation_body_from_ned
from study.world.flight.state import AircraftState
from study.world.sensing.lens import UNDISTORT_CRITERIA, Lens, fold_radius
from study.world.sensing.sensor import CameraSensor, PixelDetection, SensorParams, undistort_to_bearing

W, H = 1920, 1080
FX = (W / 2) / math.tan(math.radians(55.0))  # independent of saa_core.camera
FY = (H / 2) / math.tan(math.radians(35.0))
# A perfect detector: no noise, every visible target detected.
EXACT = SensorParams(pixel_noise_px=0.0, detection_p50_px=0.0, detection_scale_px=0.0)


def host_state(roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0, position_ned_m=(0.0, 0.0, -300.0)) -> AircraftState:
    zero = np.zeros(3)
    return AircraftState(
        t_s=0.0,
        position_ned_m=np.array(position_ned_m, dtype=float),
        velocity_ned_m_s=zero,
        velocity_body_m_s=zero,
        roll_rad=roll_rad,
        pitch_rad=pitch_rad,
        yaw_rad=yaw_rad,
        body_rates_rad_s=zero,
        airspeed_m_s=20.0,
        alpha_rad=0.0,
        beta_rad=0.0,
    )


def target_at(host: AircraftState, azimuth_rad: float, elevation_rad: float, range_m: float) -> np.ndarray:
    """NED position of a point at this body-frame bearing and range from the host."""
    R_bn = rotation_body_from_ned(host.roll_rad, host.pitch_rad, host.yaw_rad)
    return host.position_ned_m + R_bn.T @ (range_m * line_of_sight_body(azimuth_rad, elevation_rad))


def body_of(host: AircraftState, p_int: np.ndarray) -> np.ndarray:
    return rotation_body_from_ned(host.roll_rad, host.pitch_rad, host.yaw_rad) @ (p_int - host.position_ned_m)


def sensor(params: SensorParams = EXACT, seed: int = 0) -> CameraSensor:
    return CameraSensor(params, np.random.default_rng(seed))


# --- geometry, no distortion -------------------------------------------------------------------------------------

angle = st.floats(-math.pi, math.pi)


@settings(max_examples=300, deadline=None)
@given(
    roll=st.floats(-1.2, 1.2),
    pitch=st.floats(-0.8, 0.8),
    yaw=angle,
    rel=st.tuples(st.floats(-2000, 2000), st.floats(-2000, 2000), st.floats(-2000, 2000)),
)
def test_noiseless_pixel_and_bearing_match_geometry(roll, pitch, yaw, rel):
    host = host_state(roll, pitch, yaw, position_ned_m=(100.0, -50.0, -300.0))
    p_int = host.position_ned_m + np.array(rel)
    p_b = body_of(host, p_int)
    assume(np.linalg.norm(p_b) > 1.0)
    det = sensor().frame(0.0, host, p_int, 10.0)
    if p_b[0] <= 1e-6 * np.linalg.norm(p_b):
        assert det is None  # behind or beside the camera
        return
    # Independent pixel: the conventions page's u = cx + fx y/x, v = cy + fy z/x; visible iff inside the image.
    u, v = W / 2 + FX * p_b[1] / p_b[0], H / 2 + FY * p_b[2] / p_b[0]
    assume(min(abs(u), abs(u - W), abs(v), abs(v - H)) > 1e-6)  # not on an edge, where rounding decides
    if not (0 <= u <= W and 0 <= v <= H):
        assert det is None
        return
    assert det is not None and not det.is_false_alarm
    assert (det.u_px, det.v_px) == pytest.approx((u, v), abs=1e-7)
    b = undistort_to_bearing(det, EXACT)
    az, el = bearing_from_body(p_b)
    assert abs(b.azimuth_rad - az) < 1e-9 and abs(b.elevation_rad - el) < 1e-9
    assert b.t_s == 0.0


@settings(max_examples=300, deadline=None)
@given(
    roll=st.floats(-1.2, 1.2),
    pitch=st.floats(-0.8, 0.8),
    yaw=angle,
    y_over_x=st.floats(-1.42, 1.42),  # the image spans tan(55 deg) = 1.428
    z_over_x=st.floats(-0.69, 0.69),  # and tan(35 deg) = 0.700
    range_m=st.floats(5.0, 5000.0),
)
def test_in_view_bearing_round_trip_is_exact(roll, pitch, yaw, y_over_x, z_over_x, range_m):
    # Targets placed inside the image rectangle are always seen (perfect detector), and the bearing is exact.
    host = host_state(roll, pitch, yaw)
    ray_b = np.array([1.0, y_over_x, z_over_x])
    az, el = bearing_from_body(ray_b)
    p_int = target_at(host, az, el, range_m)
    det = sensor().frame(0.0, host, p_int, 10.0)
    b = undistort_to_bearing(det, EXACT)
    true_az, true_el = bearing_from_body(body_of(host, p_int))
    assert abs(b.azimuth_rad - true_az) < 1e-9 and abs(b.elevation_rad - true_el) < 1e-9


def test_roll_rotates_the_image_about_its_centre():
    # Level host: a target at azimuth 0, elevation +10 deg sits straight above the image centre.
    t10 = math.tan(math.radians(10.0))
    level = host_state(yaw_rad=0.7)
    p_int = target_at(level, 0.0, math.radians(10.0), 800.0)
    det = sensor().frame(0.0, level, p_int, 10.0)
    assert (det.u_px, det.v_px) == pytest.approx((W / 2, H / 2 - FY * t10), abs=1e-9)
    # Roll right wing down by 30 deg, same target: the camera turns clockwise, so in normalized image coordinates
    # the point (0, -t10) turns counter-clockwise by 30 deg: (-t10 sin 30, -t10 cos 30) -> it moves LEFT and down.
    for roll_deg, sign in ((30.0, -1.0), (-30.0, +1.0)):
        rolled = host_state(roll_rad=math.radians(roll_deg), yaw_rad=0.7)
        det = sensor().frame(0.0, rolled, p_int, 10.0)
        expect_u = W / 2 + sign * FX * t10 * math.sin(math.radians(30.0))  # 59.27 px from the centre
        expect_v = H / 2 - FY * t10 * math.cos(math.radians(30.0))
        assert (det.u_px, det.v_px) == pytest.approx((expect_u, expect_v), abs=1e-9)
    assert FX * t10 * 0.5 == pytest.approx(59.27, abs=0.01)


def test_pitch_moves_the_image_vertically():
    # Nose up 10 deg: a target on the horizon straight ahead appears 10 deg below the optical axis.
    level = host_state()
    p_int = target_at(level, 0.0, 0.0, 500.0)
    det = sensor().frame(0.0, host_state(pitch_rad=math.radians(10.0)), p_int, 10.0)
    assert (det.u_px, det.v_px) == pytest.approx((W / 2, H / 2 + FY * math.tan(math.radians(10.0))), abs=1e-9)


def test_out_of_view_is_never_detected():
    host = host_state(yaw_rad=0.3)
    for az, el in ((math.pi, 0.0), (math.radians(60.0), 0.0), (0.0, math.radians(40.0)), (0.0, -math.radians(36.0))):
        p_int = target_at(host, az, el, 100.0)
        s = sensor(seed=3)
        assert all(s.frame(0.1 * k, host, p_int, 50.0) is None for k in range(200))


# --- lens distortion -----------------------------------------------------------------------------------------------

ACTION = SensorParams.wide_angle_action_camera(pixel_noise_px=0.0, detection_p50_px=0.0, detection_scale_px=0.0)


def brown_pixel(p_b, fx, fy, k1, k2, p1, p2, k3):
    """OpenCV's distortion model written out by hand, on the optical frame (x right = y_b, y down = z_b)."""
    x, y = p_b[1] / p_b[0], p_b[2] / p_b[0]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return W / 2 + fx * xd, H / 2 + fy * yd


def test_distorted_pixel_matches_hand_written_brown_model_with_tangential_terms():
    params = replace(EXACT, distortion_enabled=True, k1=-0.1, k2=0.01, p1=0.002, p2=-0.003, k3=0.0005)
    host = host_state(roll_rad=0.2, pitch_rad=0.1, yaw_rad=-1.0)
    s = sensor(params)
    rng = np.random.default_rng(5)
    for az, el in rng.uniform([-0.8, -0.5], [0.8, 0.5], size=(200, 2)):
        p_int = target_at(host, az, el, 400.0)
        p_b = body_of(host, p_int)
        u, v = brown_pixel(p_b, FX, FY, -0.1, 0.01, 0.002, -0.003, 0.0005)
        det = s.frame(0.0, host, p_int, 10.0)
        if 0 <= u <= W and 0 <= v <= H:
            assert (det.u_px, det.v_px) == pytest.approx((u, v), abs=1e-6)
            b = undistort_to_bearing(det, params)
            assert (b.azimuth_rad, b.elevation_rad) == pytest.approx((az, el), abs=1e-9)
        else:
            assert det is None


def test_action_camera_preset_images_110_by_70_deg_on_its_axes():
    cam = ACTION.camera()
    assert math.degrees(ACTION.hfov_rad) == pytest.approx(88.45, abs=0.01)  # K's pinhole field
    assert math.degrees(ACTION.vfov_rad) == pytest.approx(63.77, abs=0.01)
    lens = Lens(cam, ACTION.dist_coeffs())
    host = host_state()
    for az_deg, el_deg, edge in ((55.0, 0.0, (W, H / 2)), (-55.0, 0.0, (0.0, H / 2)), (0.0, 35.0, (W / 2, 0.0))):
        p_b = body_of(host, target_at(host, math.radians(az_deg), math.radians(el_deg), 1.0))
        assert lens.project(p_b) == pytest.approx(edge, abs=1e-6)
    # Centre unmoved; strong barrel distortion elsewhere. The ray imaged at the top-left corner (0, 0) has its ideal
    # pinhole pixel at (-484.6, -272.6): 556.0 px away, at azimuth -55.7 deg, elevation +27.8 deg.
    assert lens.undistort(W / 2, H / 2) == pytest.approx((W / 2, H / 2), abs=1e-9)
    u0, v0 = lens.undistort(0.0, 0.0)
    assert (u0, v0) == pytest.approx((-484.6, -272.6), abs=0.1)
    assert math.hypot(u0, v0) == pytest.approx(556.0, abs=0.1)
    az0, el0 = cam.pixel_to_bearing(u0, v0)
    assert (math.degrees(az0), math.degrees(el0)) == pytest.approx((-55.67, 27.83), abs=0.01)
    # Mid-edge: the ray at azimuth 55 deg is imaged at u = W; its ideal pixel is 448.7 px further out.
    u_ideal, _ = cam.bearing_to_pixel(math.radians(55.0), 0.0)
    assert u_ideal - W == pytest.approx(448.7, abs=0.1)


def test_undistortion_converges_over_the_whole_image():
    lens = Lens(ACTION.camera(), ACTION.dist_coeffs())
    # Measured: 1.0e-10 px on a 193 x 109 grid over [0, W] x [0, H], corners included.
    assert lens.undistortion_residual_px(193, 109) < 1e-9
    # Why the criteria matter: OpenCV's default (5 fixed iterations) is up to 8.2 px off (ideal pixels; 3.2 px
    # reprojected) near the left and right edges, e.g. at (40, 540).
    edge = np.array([[[40.0, 540.0]]])
    default = cv2.undistortPoints(edge, lens.K, lens.dist, P=lens.K).reshape(2)
    tuned = cv2.undistortPoints(edge, lens.K, lens.dist, P=lens.K, criteria=UNDISTORT_CRITERIA).reshape(2)
    assert np.hypot(*(default - tuned)) == pytest.approx(8.17, abs=0.01)


def test_distortion_on_bearing_matches_truth_for_random_geometry():
    rng = np.random.default_rng(8)
    s = sensor(ACTION)
    n_seen = 0
    worst = 0.0
    for roll, pitch, yaw, az, el in rng.uniform([-1, -0.5, -3, -1.2, -0.9], [1, 0.5, 3, 1.2, 0.9], size=(400, 5)):
        host = host_state(roll, pitch, yaw)
        p_int = target_at(host, az, el, rng.uniform(50.0, 3000.0))
        det = s.frame(0.0, host, p_int, 10.0)
        if det is None:
            continue
        n_seen += 1
        b = undistort_to_bearing(det, ACTION)
        worst = max(worst, abs(b.azimuth_rad - az), abs(b.elevation_rad - el))
    assert n_seen > 100
    assert worst < 1e-9  # measured ~1e-13 rad


def test_fold_radius_closed_form():
    assert fold_radius(-0.5, 0.0, 0.0) == pytest.approx(math.sqrt(2.0 / 3.0), rel=1e-12)  # 1 - 1.5 r^2 = 0
    assert fold_radius(0.0, 0.0, 0.0) == math.inf
    assert fold_radius(ACTION.k1, ACTION.k2, ACTION.k3) == math.inf  # 1 - 0.75 s + 0.23 s^2 has no real root


def test_folding_distortion_is_rejected():
    # k1 = -0.5 alone: r (1 - 0.5 r^2) peaks at r = 0.816 (distorted radius 0.544), inside the image (corner 1.59).
    with pytest.raises(ValueError, match="k1"):
        SensorParams(distortion_enabled=True, k1=-0.5)
    # The same coefficients are accepted (and ignored) while distortion is off.
    SensorParams(distortion_enabled=False, k1=-0.5)


# --- noise and reproducibility -------------------------------------------------------------------------------------


def test_pixel_noise_std_matches_sigma():
    sigma = 1.5
    n = 4000
    params = SensorParams(pixel_noise_px=sigma, detection_p50_px=0.0, detection_scale_px=0.0)
    host = host_state(yaw_rad=1.0)
    p_int = target_at(host, 0.1, -0.05, 600.0)
    true_u = W / 2 + FX * math.tan(0.1)
    true_v = H / 2 + FY * math.tan(0.05) / math.cos(0.1)
    s = sensor(params, seed=42)
    dets = [s.frame(0.1 * k, host, p_int, 10.0) for k in range(n)]
    err = np.array([(d.u_px - true_u, d.v_px - true_v) for d in dets])
    # Sample std of n normals has standard error sigma / sqrt(2 n) = 0.017 px; mean: sigma / sqrt(n) = 0.024 px.
    np.testing.assert_allclose(err.std(axis=0, ddof=1), sigma, atol=4 * sigma / math.sqrt(2 * n))
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=4 * sigma / math.sqrt(n))
    assert abs(np.corrcoef(err.T)[0, 1]) < 4 / math.sqrt(n)


def run(params: SensorParams, seed: int, n: int = 200):
    host = host_state()
    s = sensor(params, seed)
    out = []
    for k in range(n):
        p_int = target_at(host, 0.3 * math.sin(0.05 * k), 0.1, 2000.0 - 5.0 * k)
        out.append(s.frame(k / 10, host, p_int, 3.0))
    return out


def test_same_seed_same_sequence_different_seed_different():
    params = SensorParams(false_alarm_rate_per_frame=0.1, dropout_probability=0.1)
    a, b, c = run(params, 7), run(params, 7), run(params, 8)
    assert a == b
    assert a != c


def test_common_random_numbers_across_noise_levels():
    # Same seed, different noise: the same frames hold detections (the draws per frame do not depend on outcomes).
    quiet = run(SensorParams(pixel_noise_px=0.5, false_alarm_rate_per_frame=0.1), 3)
    loud = run(SensorParams(pixel_noise_px=3.0, false_alarm_rate_per_frame=0.1), 3)
    assert [d is None for d in quiet] == [d is None for d in loud]
    assert [d.is_false_alarm for d in quiet if d] == [d.is_false_alarm for d in loud if d]


# --- detection probability, false alarms, dropouts -----------------------------------------------------------------


def detection_rate(params: SensorParams, range_m: float, span_m: float, n: int, seed: int = 1) -> float:
    host = host_state(yaw_rad=-0.4)
    p_int = target_at(host, 0.2, 0.05, range_m)
    s = sensor(params, seed)
    return sum(s.frame(0.1 * k, host, p_int, span_m) is not None for k in range(n)) / n


def binomial_tol(p: float, n: int) -> float:
    return 4.0 * math.sqrt(p * (1.0 - p) / n) + 1e-12


def test_detection_rate_follows_logistic_in_apparent_size():
    params = SensorParams(pixel_noise_px=0.0, detection_p50_px=4.0, detection_scale_px=1.0)
    span_m = 10.0
    n = 3000
    for range_m in (300.0, 1680.5, 2240.0, 3000.0):
        size_px = span_m / range_m * FX  # 22.4, 4.0, 3.0, 2.24 px
        p = 1.0 / (1.0 + math.exp(-(size_px - 4.0) / 1.0))
        assert detection_rate(params, range_m, span_m, n) == pytest.approx(p, abs=binomial_tol(p, n))
    near, far = detection_rate(params, 500.0, span_m, n), detection_rate(params, 3000.0, span_m, n)
    assert near > 0.99 and far < 0.25


def test_max_detection_range():
    params = replace(EXACT, max_detection_range_m=1000.0)
    assert detection_rate(params, 999.0, 10.0, 50) == 1.0
    assert detection_rate(params, 1001.0, 10.0, 50) == 0.0


def test_false_alarm_rate_without_target():
    x, n = 0.2, 5000
    params = SensorParams(false_alarm_rate_per_frame=x)
    host = host_state()
    behind = target_at(host, math.pi, 0.0, 100.0)
    s = sensor(params, seed=11)
    dets = [s.frame(0.1 * k, host, behind, 10.0) for k in range(n)]
    hits = [d for d in dets if d is not None]
    assert len(hits) / n == pytest.approx(x, abs=binomial_tol(x, n))
    assert all(d.is_false_alarm for d in hits)
    uv = np.array([(d.u_px, d.v_px) for d in hits])
    assert uv.min() >= 0 and uv[:, 0].max() <= W and uv[:, 1].max() <= H
    # Uniform in the image: mean at the centre within 4 standard errors (W / sqrt(12 m)).
    m = len(hits)
    np.testing.assert_allclose(uv.mean(axis=0), (W / 2, H / 2), atol=4 * W / math.sqrt(12 * m))


@pytest.mark.parametrize("override", [0.0, 0.5, 1.0])
def test_one_target_rule_when_true_and_false_coexist(override):
    x, n = 0.3, 4000
    params = SensorParams(pixel_noise_px=0.0, detection_p50_px=0.0, detection_scale_px=0.0,
                          false_alarm_rate_per_frame=x, false_alarm_override_probability=override)  # fmt: skip
    host = host_state()
    s = sensor(params, seed=2)
    dets = [s.frame(0.1 * k, host, target_at(host, 0.1, 0.1, 500.0), 10.0) for k in range(n)]
    assert all(d is not None for d in dets)  # the true target is always detected, so one pixel per frame
    p_false = x * override
    frac = sum(d.is_false_alarm for d in dets) / n
    assert frac == pytest.approx(p_false, abs=binomial_tol(p_false, n))


def test_dropout_fraction():
    q, n = 0.25, 4000
    params = replace(EXACT, dropout_probability=q)
    assert 1.0 - detection_rate(params, 500.0, 10.0, n) == pytest.approx(q, abs=binomial_tol(q, n))


# --- latency -------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("latency_s, delay_frames", [(0.3, 3), (0.25, 3), (0.1, 1)])
def test_latency_delivers_earlier_captures(latency_s, delay_frames):
    base = SensorParams(pixel_noise_px=1.0, false_alarm_rate_per_frame=0.05)
    late = SensorParams(pixel_noise_px=1.0, false_alarm_rate_per_frame=0.05, latency_s=latency_s)
    now, delayed = run(base, 4), run(late, 4)
    assert all(d is None for d in delayed[:delay_frames])
    # The delayed stream is the immediate one shifted by whole frames, capture times kept.
    assert delayed[delay_frames:] == now[: len(now) - delay_frames]
    for k, d in enumerate(delayed):
        if d is not None:
            assert d.t_s == pytest.approx(k / 10 - delay_frames / 10, abs=1e-12)
            assert k / 10 - d.t_s >= latency_s - 1e-9


def test_time_must_not_go_backwards():
    s = sensor()
    host = host_state()
    s.frame(1.0, host, target_at(host, 0, 0, 100), 1.0)
    with pytest.raises(ValueError, match="t_s"):
        s.frame(0.9, host, target_at(host, 0, 0, 100), 1.0)


# --- parameters ----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value",
    [
        ("width_px", 0),
        ("width_px", 1920.5),
        ("height_px", -1),
        ("hfov_rad", 0.0),
        ("vfov_rad", math.pi),
        ("frame_rate_hz", 0.0),
        ("frame_rate_hz", math.nan),
        ("pixel_noise_px", -0.1),
        ("latency_s", -0.01),
        ("latency_s", math.inf),
        ("detection_p50_px", -1.0),
        ("detection_scale_px", -1.0),
        ("max_detection_range_m", 0.0),
        ("false_alarm_rate_per_frame", 1.5),
        ("false_alarm_override_probability", -0.5),
        ("dropout_probability", 2.0),
        ("distortion_enabled", 1),
        ("k2", math.inf),
        ("pixel_noise_px", True),
        ("latency_s", "0.1"),
    ],
)
def test_bad_parameter_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SensorParams(**{field: value})


def test_from_mapping():
    p = SensorParams.from_mapping({"hfov_deg": 100, "vfov_deg": 60.0, "pixel_noise_px": 2, "latency_s": 0.2})
    assert p.hfov_rad == pytest.approx(math.radians(100.0)) and p.vfov_rad == pytest.approx(math.radians(60.0))
    assert p.pixel_noise_px == 2 and p.latency_s == 0.2 and p.frame_rate_hz == 10.0
    assert SensorParams.from_mapping({}) == SensorParams()
    action = SensorParams.from_mapping({"preset": "wide_angle_action_camera", "pixel_noise_px": 0.0})
    assert action == replace(ACTION, detection_p50_px=2.0, detection_scale_px=0.5)
    with pytest.raises(ValueError, match="frame_rate, pixel_noise"):
        SensorParams.from_mapping({"pixel_noise": 1.0, "frame_rate": 10.0})
    with pytest.raises(ValueError, match="hfov_deg"):
        SensorParams.from_mapping({"hfov_deg": 100.0, "hfov_rad": 1.7})
    with pytest.raises(ValueError, match="hfov_deg"):
        SensorParams.from_mapping({"hfov_deg": 200.0})
    with pytest.raises(ValueError, match="preset"):
        SensorParams.from_mapping({"preset": "fisheye"})
    with pytest.raises(ValueError, match="hfov_rad"):
        SensorParams.from_mapping({"preset": "wide_angle_action_camera", "hfov_deg": 90.0})


def test_pixel_detection_is_frozen():
    d = PixelDetection(0.0, 1.0, 2.0)
    with pytest.raises(AttributeError):
        d.u_px = 3.0  # type: ignore[misc]


@pytest.mark.parametrize("distorted", [False, True])
def test_the_sensors_own_bearing_equals_undistort_to_bearing(distorted):
    params = (
        replace(EXACT, distortion_enabled=True, k1=-0.1, k2=0.01, p1=0.002, p2=-0.003, k3=0.0005)
        if distorted
        else EXACT
    )
    sensor = CameraSensor(params, np.random.default_rng(3))
    rng = np.random.default_rng(4)
    for _ in range(50):
        det = PixelDetection(
            1.5,
            float(rng.uniform(0, params.width_px)),
            float(rng.uniform(0, params.height_px)),
            False,
            float(rng.uniform(1.0, 9.0)),
        )
        assert sensor.to_bearing(det) == undistort_to_bearing(det, params)  # every field, bit for bit
    assert sensor.to_bearing(det).size_rad == pytest.approx(det.size_px / params.angular_fx_px, rel=1e-15)
