"""Looming: time to contact and the predicted miss against the closed-form geometry of a constant-velocity
approach; the camera's size measurement; the looming variant's decisions (saa_core.looming, saa_core.variants)."""

import math

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.conventions import bearing_from_body_xyz
from saa_core.looming import LoomingEstimator, miss_in_sizes
from saa_core.params import SAAParams
from saa_core.supervisor import Mode
from saa_core.types import Bearing
from saa_core.variants import EnvelopeVariant
from study.world.flight.state import AircraftState
from study.world.sensing.sensor import CameraSensor, SensorParams, undistort_to_bearing
from tests.test_logic_template import DT, WAYPOINT, own

SPAN_M = 11.0  # a GA intruder


def approach(p0, v, t):
    """Relative position, range, closed-form tau = r / -r_dot and miss distance |r x v| / |v| at time t."""
    p = np.asarray(p0, float) + np.asarray(v, float) * t
    r = float(np.linalg.norm(p))
    r_dot = float(p @ np.asarray(v, float)) / r
    miss = float(np.linalg.norm(np.cross(p, v)) / np.linalg.norm(v))
    return p, r, r / -r_dot, miss


def feed(est, p0, v, t_end, noise_px=0.0, fx=672.0, rng=None):
    for k in range(int(round(t_end / DT)) + 1):
        t = k * DT
        _, r, _, _ = approach(p0, v, t)
        size_px = SPAN_M / r * fx + (noise_px * rng.standard_normal() if noise_px else 0.0)
        est.update(t, size_px / fx)
    return t


def test_head_on_tau_is_the_time_to_contact_exactly():
    est = LoomingEstimator(window_s=3.0, min_samples=10)
    t = feed(est, (2000.0, 0.0, 0.0), (-80.0, 0.0, 0.0), 8.0)
    assert est.tau_s == pytest.approx(2000.0 / 80.0 - t, rel=1e-9)  # 1/theta is linear in t: no lag
    assert est.size_rad == pytest.approx(SPAN_M / (2000.0 - 80.0 * t), rel=1e-9)


@pytest.mark.parametrize("miss_m", [150.0, 400.0])
def test_tau_and_miss_in_sizes_match_the_closed_form_off_axis(miss_m):
    # Intruder closing at 80 m/s on a line offset by miss_m: tau = r / -r_dot and miss / span from the geometry.
    p0, v = (2000.0, miss_m, -30.0), (-80.0, 0.0, 0.0)
    est = LoomingEstimator(window_s=3.0, min_samples=10)
    t = feed(est, p0, v, 10.0)
    p, r, tau, miss = approach(p0, v, t)
    assert est.tau_s == pytest.approx(tau, rel=0.01)  # r is nearly linear in t this far from the closest approach
    omega = float(np.linalg.norm(np.cross(p, v))) / r**2
    assert miss_in_sizes(est.tau_s, omega, est.size_rad) * SPAN_M == pytest.approx(miss, rel=0.02)


def test_receding_intruder_has_infinite_tau_and_unresolved_has_nan():
    est = LoomingEstimator()
    feed(est, (500.0, 0.0, 0.0), (60.0, 0.0, 0.0), 5.0)
    assert est.rate_1_s < 0.0 and est.tau_s == math.inf
    assert miss_in_sizes(est.tau_s, 0.01, est.size_rad) == math.inf
    fresh = LoomingEstimator()
    for k in range(40):
        fresh.update(k * DT, math.nan)  # never resolved
    assert math.isnan(fresh.tau_s) and math.isnan(miss_in_sizes(fresh.tau_s, 0.01, 1e-3))


def test_noisy_sizes_give_an_unbiased_tau_with_an_honest_standard_error():
    # 0.7 px size noise on a GA intruder at ~1 km (7.4 px): over 200 seeds the mean rate 1/tau is within 3
    # standard errors of the truth and the fit's own sigma matches the spread of the estimates within 30 %.
    p0, v = (1500.0, 0.0, 0.0), (-60.0, 0.0, 0.0)
    rates, sigmas = [], []
    for seed in range(200):
        est = LoomingEstimator(window_s=3.0, min_samples=10)
        t = feed(est, p0, v, 8.0, noise_px=0.7, rng=np.random.default_rng(seed))
        rates.append(est.rate_1_s)
        sigmas.append(est.rate_sigma_1_s)
    true_rate = 1.0 / (1500.0 / 60.0 - t)
    rates = np.array(rates)
    assert abs(rates.mean() - true_rate) < 3.0 * rates.std() / math.sqrt(rates.size)
    assert np.mean(sigmas) == pytest.approx(rates.std(), rel=0.3)


def _host_at_origin():
    v = np.array([20.0, 0.0, 0.0])
    return AircraftState(
        t_s=0.0,
        position_ned_m=np.zeros(3),
        velocity_ned_m_s=v,
        velocity_body_m_s=v,
        roll_rad=0.0,
        pitch_rad=0.0,
        yaw_rad=0.0,
        body_rates_rad_s=np.zeros(3),
        airspeed_m_s=20.0,
        alpha_rad=0.0,
        beta_rad=0.0,
    )


def test_sensor_reports_the_angular_size_with_its_noise_and_no_size_below_two_pixels():
    params = SensorParams(pixel_noise_px=0.5, size_noise_px=0.7, detection_p50_px=0.1, detection_scale_px=0.0)
    sensor = CameraSensor(params, np.random.default_rng(3))
    host = _host_at_origin()
    fx = params.angular_fx_px
    sizes = []
    for k in range(2000):
        det = sensor.frame(k * 0.1, host, np.array([1000.0, 0.0, 0.0]), SPAN_M)
        sizes.append(det.size_px)
        b = undistort_to_bearing(det, params)
        assert b.size_rad == pytest.approx(det.size_px / fx)
    sizes = np.array(sizes)
    assert sizes.mean() == pytest.approx(SPAN_M / 1000.0 * fx, abs=4 * 0.7 / math.sqrt(2000))
    assert sizes.std() == pytest.approx(0.7, rel=0.08)
    far = SPAN_M / (1.9 / fx)  # 1.9 px: detected, not resolved
    det = sensor.frame(300.0, host, np.array([far, 0.0, 0.0]), SPAN_M)
    assert det is not None and math.isnan(det.size_px)


def test_size_noise_leaves_the_detection_stream_unchanged():
    # The size draws come from their own stream: pixels are identical with and without size noise.
    a = CameraSensor(SensorParams(size_noise_px=0.0), np.random.default_rng(9))
    b = CameraSensor(SensorParams(size_noise_px=2.0), np.random.default_rng(9))
    host = _host_at_origin()
    for k in range(200):
        pos = np.array([1500.0 - 5.0 * k, 40.0, -10.0])
        da, db = a.frame(k * 0.1, host, pos, SPAN_M), b.frame(k * 0.1, host, pos, SPAN_M)
        assert (da is None) == (db is None)
        if da is not None:
            assert (da.u_px, da.v_px) == (db.u_px, db.v_px)


def _fly_variant(logic, p0, v_int, t_end, host_v=20.0):
    """Host flying straight north at host_v, intruder on p0 + v_int t (NED, level); sizes exact."""
    cmds = []
    for k in range(int(round(t_end / DT))):
        t = k * DT
        rel = np.asarray(p0, float) + (np.asarray(v_int, float) - (host_v, 0.0, 0.0)) * t
        az, el = bearing_from_body_xyz(*rel)
        size = SPAN_M / float(np.linalg.norm(rel))
        cmds.append(logic.step(t, Bearing(t, az, el, size), own(t), WAYPOINT))
    return cmds


def test_looming_variant_triggers_early_on_a_collision_and_not_on_a_clear_miss():
    params, camera = SAAParams(), PinholeCamera()
    # Collision course, 60 m/s closing from 1200 m: the looming trigger acts once tau < 20 s, long before the
    # envelope's radius reaches r_th; a turn away (left, the intruder drifts right) at the full yaw rate.
    hit = _fly_variant(
        EnvelopeVariant(params, camera, memory=True, wait=True, looming=True),
        (1200.0, 0.5, 0.0),
        (-40.0, 0.0, 0.0),
        4.0,
    )
    first = next(k for k, c in enumerate(hit) if c.mode is Mode.AVOID)
    assert first * DT < 2.0  # window of 1.5 s needed; the plain envelope needs (r_th - r0) / eps0 updates
    plain = _fly_variant(
        EnvelopeVariant(params, camera, memory=True, wait=True), (1200.0, 0.5, 0.0), (-40.0, 0.0, 0.0), 4.0
    )
    assert all(c.mode is not Mode.AVOID for c in plain[: first + 1])
    assert hit[first].yaw_rate_rad_s == pytest.approx(-params.yaw_rate_limit_rad_s)  # drifts right: turn left


def test_a_predicted_clear_miss_vetoes_the_envelope_trigger():
    # 3000 m ahead, passing 700 m abeam (64 intruder sizes > 40): the envelope alone grows over the nose and
    # triggers; with looming the measured miss keeps the host on its path.
    params, camera = SAAParams(), PinholeCamera()
    geometry = ((3000.0, 700.0, 0.0), (-60.0, 0.0, 0.0), 30.0)
    plain = _fly_variant(EnvelopeVariant(params, camera, memory=True, wait=True), *geometry)
    assert any(c.mode is Mode.AVOID for c in plain)
    loom = _fly_variant(EnvelopeVariant(params, camera, memory=True, wait=True, looming=True), *geometry)
    assert not any(c.mode is Mode.AVOID for c in loom)
    resolved = [c.miss_sizes for c in loom if math.isfinite(c.miss_sizes)]
    assert np.median(resolved) * SPAN_M == pytest.approx(700.0, rel=0.05)
