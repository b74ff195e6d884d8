"""The camera's per-frame fast forms (docs/speed.md, step 13) against the code they replace, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saa_core.conventions import rotation_body_from_ned
from saa_core.types import Bearing
from study.world.flight.state import AircraftState
from study.world.sensing.detector_model import ProfileDetector
from study.world.sensing.sensor import CameraSensor, PixelDetection, SensorParams, _detection, undistort_to_bearing
from study.world.sensing.sensor_profile import load_profile


def _state(rng: np.random.Generator) -> AircraftState:
    zero = np.zeros(3)
    return AircraftState(
        t_s=0.0,
        position_ned_m=rng.normal(0.0, 300.0, 3),
        velocity_ned_m_s=zero,
        velocity_body_m_s=zero,
        roll_rad=float(rng.uniform(-1.0, 1.0)),
        pitch_rad=float(rng.uniform(-0.5, 0.5)),
        yaw_rad=float(rng.uniform(-math.pi, math.pi)),
        body_rates_rad_s=zero,
        airspeed_m_s=20.0,
        alpha_rad=0.0,
        beta_rad=0.0,
    )


def _pixel_reference(sensor: CameraSensor, host: AircraftState, target: np.ndarray):
    """The imaged pixel from the rotation matrix and the camera matrix ``K`` (numpy), pinhole lens."""
    p_b = rotation_body_from_ned(host.roll_rad, host.pitch_rad, host.yaw_rad) @ (target - host.position_ned_m)
    range_m = float(np.linalg.norm(p_b))
    if p_b[0] <= 0.0:
        return None, range_m
    uvw = sensor.lens.camera.camera_matrix() @ p_b[[1, 2, 0]]
    u, v = (float(c) for c in uvw[:2] / uvw[2])
    return ((u, v) if 0.0 <= u <= sensor.params.width_px and 0.0 <= v <= sensor.params.height_px else None), range_m


def test_imaged_pixel_is_the_camera_matrix_projection_of_the_rotated_target():
    rng = np.random.default_rng(3)
    sensor = CameraSensor(SensorParams(), np.random.default_rng(0))
    seen = 0
    for _ in range(3000):
        host = _state(rng)
        target = host.position_ned_m + rng.normal(0.0, 500.0, 3)
        (got, got_range), (want, want_range) = sensor.imaged_pixel(host, target), _pixel_reference(sensor, host, target)
        assert got_range == pytest.approx(want_range, rel=1e-12)
        if want is None or got is None:  # a pixel within 1e-9 px of the image edge may fall either side
            edge = got or want
            assert edge is None or min(edge[0], edge[1], 1920.0 - edge[0], 1080.0 - edge[1]) < 1e-6
        else:
            assert got == pytest.approx(want, abs=1e-8)
        seen += got is not None
    assert seen > 100  # the in-view branch ran too


def test_detection_record_and_bearing_equal_the_dataclass_forms():
    # private: the sensor's record builder, which a frame calls on every detection; here against the public type
    assert _detection(1.5, 10.0, 20.0, False, 3.0) == PixelDetection(1.5, 10.0, 20.0, False, 3.0)
    assert repr(_detection(0.1, 1.0, 2.0, True, math.nan)) == repr(PixelDetection(0.1, 1.0, 2.0, True))
    params = SensorParams()
    sensor = CameraSensor(params, np.random.default_rng(0))
    det = PixelDetection(2.0, 1234.5, 321.25, False, 7.0)
    got = sensor.to_bearing(det)
    assert type(got) is Bearing and got == undistort_to_bearing(det, params)
    assert got == Bearing(2.0, *sensor.lens.camera.pixel_to_bearing(1234.5, 321.25), 7.0 / params.angular_fx_px)


def test_size_noise_blocks_are_the_single_draws():
    rng = np.random.default_rng(11)
    sensor = CameraSensor(SensorParams(), rng)
    reference = np.random.default_rng(np.random.default_rng(11).bit_generator.seed_seq.spawn(1)[0])  # the same child
    # 1300 draws cross two block boundaries. The private draw, because a frame uses one draw whether or not a size
    # is reported: through frames the stream could only be seen where sizes are resolved.
    assert [sensor._size_draw() for _ in range(1300)] == [float(reference.standard_normal()) for _ in range(1300)]


def test_profile_step_is_bit_identical_to_the_profile_methods():
    """The inlined signal and probability equal SensorProfile.signal / probability bit for bit, and the chain draws
    on them: detected iff the uniform is below the persistence-mixed probability, reported after the acquisition
    frames (the false-track and burst parts are unchanged; their rates are tested in test_sensor_profile)."""
    profile = load_profile("realistic")
    fast = ProfileDetector(profile, "blue_sky", 0.1, 1920.0, 1080.0, 1000.0)
    rng = np.random.default_rng(5)
    probabilities_hit = 0
    for k in range(4000):
        draws, normals = rng.random(8).tolist(), rng.standard_normal(4).tolist()
        span_m = (2.9, 11.0)[(k // 500) % 2]
        range_m = float(rng.uniform(50.0, 6000.0))
        visible = bool(draws[1] < 0.9)
        cls = profile.class_for_span(span_m)
        p = profile.probability(cls, "blue_sky", profile.signal(cls, span_m, range_m, 1000.0))
        probabilities_hit += 0.05 < p < 0.95
        before, seen = fast.detected, fast.frames_in_view
        p_now = p + fast.rho * (1.0 - p) if before else p * (1.0 - fast.rho)
        reported, _, _ = fast.step(draws, normals, visible, span_m, range_m)
        if visible:
            assert fast.p_last == p
            assert fast.detected == (draws[0] < p_now) and fast.frames_in_view == seen + 1
        else:
            assert not fast.detected and fast.frames_in_view == 0
        assert reported == (fast.detected and fast.frames_in_view > fast.acquisition_frames)
    assert probabilities_hit > 100
