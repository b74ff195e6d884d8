"""The bearing tracker on synthetic tracks with known truth (closed-form relative motion, exact bearings)."""

import math

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from saa_core.camera import PinholeCamera
from saa_core.conventions import bearing_from_body, line_of_sight_body, rotation_body_from_ned
from saa_core.estimator import BearingEstimator
from saa_core.params import SAAParams
from saa_core.types import Bearing, OwnState
from tests.conftest import own_state as shared_own_state

V_HOST = 20.0
DT = 0.1


def host_pose(t: float, yaw_rate: float, t_turn: float):
    """Host flying level at V_HOST, north, then turning at ``yaw_rate`` from ``t_turn``: closed-form arc."""
    if t <= t_turn or yaw_rate == 0.0:
        return np.array([V_HOST * t, 0.0, 0.0]), 0.0
    psi = yaw_rate * (t - t_turn)
    n0 = V_HOST * t_turn
    rad = V_HOST / yaw_rate
    return np.array([n0 + rad * math.sin(psi), rad * (1.0 - math.cos(psi)), 0.0]), psi


def intruder_position(t: float) -> np.ndarray:
    # Straight line from ahead-right, slightly above, crossing towards the left.
    return np.array([800.0, 300.0, -40.0]) + t * np.array([-15.0, -20.0, 1.0])


def true_bearing(t: float, yaw_rate: float = 0.0, t_turn: float = 1e9) -> np.ndarray:
    pos, yaw = host_pose(t, yaw_rate, t_turn)
    return np.array(bearing_from_body(rotation_body_from_ned(0.0, 0.0, yaw) @ (intruder_position(t) - pos)))


def own_state(t: float, yaw_rate: float = 0.0, t_turn: float = 1e9) -> OwnState:
    pos, yaw = host_pose(t, yaw_rate, t_turn)
    r = yaw_rate if t > t_turn else 0.0
    return shared_own_state(t, pos, (V_HOST, 0.0, 0.0), 0.0, 0.0, yaw, (0.0, 0.0, r))


def true_rates(t: float, d_min: float, yaw_rate: float = 0.0, t_turn: float = 1e9):
    """(q_dot, de/dt) by central differences of the exact geometry; de/dt subtracts the bearing rate a static
    point at the same bearing and range d_min would have under the host's own translation and rotation."""
    h = 1e-4
    q_dot = (true_bearing(t + h, yaw_rate, t_turn) - true_bearing(t - h, yaw_rate, t_turn)) / (2 * h)
    q = true_bearing(t, yaw_rate, t_turn)
    r = yaw_rate if t > t_turn else 0.0
    p_b = d_min * line_of_sight_body(*q)

    # Static point over +-h: body translates by V h along x and rotates by r h about z.
    def seen(dt):
        c, s = math.cos(r * dt), math.sin(r * dt)
        rz = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # R_b(t+dt) b(t)
        return np.array(bearing_from_body(rz @ (p_b - np.array([V_HOST * dt, 0.0, 0.0]))))

    own_part = (seen(h) - seen(-h)) / (2 * h)
    return q_dot, q_dot - own_part


def steady_state_sigmas(params: SAAParams) -> tuple[float, float]:
    """Posterior (bearing, rate) standard deviations of a 1-D constant-velocity Kalman filter in steady state."""
    f = np.array([[1.0, DT], [0.0, 1.0]])
    h = np.array([[1.0, 0.0]])
    q = params.bearing_accel_sigma_rad_s2**2 * np.array([[DT**4 / 4, DT**3 / 2], [DT**3 / 2, DT**2]])
    r = np.array([[params.bearing_sigma_rad**2]])
    prior = solve_discrete_are(f.T, h.T, q, r)
    gain = prior @ h.T / (h @ prior @ h.T + r)
    post = (np.eye(2) - gain @ h) @ prior
    return float(np.sqrt(post[0, 0])), float(np.sqrt(post[1, 1]))


def run(estimator, t_end, noise_rad, rng, yaw_rate=0.0, t_turn=1e9, skip=()):
    out = []
    for k in range(int(round(t_end / DT)) + 1):
        t = k * DT
        q = true_bearing(t, yaw_rate, t_turn) + rng.normal(0.0, noise_rad, 2)
        bearing = None if k in skip else Bearing(t, float(q[0]), float(q[1]))
        out.append((t, estimator.step(t, bearing, own_state(t, yaw_rate, t_turn))))
    return out


def test_straight_line_track_converges_to_analytic_rates():
    params = SAAParams()
    est = BearingEstimator(params)
    out = run(est, 15.0, params.bearing_sigma_rad, np.random.default_rng(1))
    errs_qdot, errs_dedt, errs_q = [], [], []
    for t, e in out:
        if t < 5.0:
            continue
        q_dot, de_dt = true_rates(t, params.d_min_m)
        errs_q.append(np.abs(e.q - true_bearing(t)))
        errs_qdot.append(np.abs(e.q_dot - q_dot))
        errs_dedt.append(np.abs(e.de_dt - de_dt))
    # Bounds from the steady-state posterior of the per-axis constant-velocity filter, solved independently
    # with scipy's Riccati solver: 4 sigma for maxima over ~200 samples, 1 sigma for the RMS.
    sigma_q, sigma_rate = steady_state_sigmas(params)
    assert np.max(errs_q) < 4 * sigma_q
    assert np.sqrt(np.mean(np.square(errs_qdot))) < sigma_rate
    assert np.max(errs_qdot) < 4 * sigma_rate
    assert np.max(errs_dedt) < 4 * sigma_rate
    q_dot_end, _ = true_rates(15.0, params.d_min_m)
    assert np.linalg.norm(q_dot_end) > 0.05  # the test is not trivially about zero rates


def test_own_turn_is_explained_by_the_gyro_without_lag():
    # Host starts a 0.3 rad/s turn at t = 6 s: the bearing rate jumps by -0.3 rad/s in azimuth within a frame.
    params = SAAParams()
    est = BearingEstimator(params)
    yaw_rate, t_turn = 0.3, 6.0
    out = run(est, 9.0, params.bearing_sigma_rad, np.random.default_rng(2), yaw_rate, t_turn)
    _, sigma_rate = steady_state_sigmas(params)
    for t, e in out:
        if t_turn + 0.05 < t:
            q_dot, de_dt = true_rates(t, params.d_min_m, yaw_rate, t_turn)
            # Same bound as without the turn: the gyro input removes the step, so no lag error is added.
            assert np.max(np.abs(e.q_dot - q_dot)) < 4 * sigma_rate, t
            assert np.max(np.abs(e.de_dt - de_dt)) < 4 * sigma_rate, t
    assert est.n_gated == 0  # the turn must not look like outliers


def test_missed_frames_are_predicted_and_counted():
    params = SAAParams()
    est = BearingEstimator(params)
    skip = set(range(60, 65))  # 0.5 s without detections
    out = run(est, 8.0, params.bearing_sigma_rad, np.random.default_rng(3), skip=skip)
    for k, (t, e) in enumerate(out):
        if k in skip:
            assert not e.updated and e.consecutive_misses == k - 59
            # Converged rate (error of a few mrad/s) over <= 0.5 s plus the filtered position: < 3 sigma.
            assert np.max(np.abs(e.q - true_bearing(t))) < 3 * params.bearing_sigma_rad
        assert np.all(np.isfinite(e.q)) and np.all(np.isfinite(e.de_dt))
    assert out[65][1].updated and out[65][1].consecutive_misses == 0


def test_nan_and_out_of_view_inputs_are_dropped_not_propagated():
    params = SAAParams()
    est = BearingEstimator(params, in_view=PinholeCamera().in_view)
    own = own_state(0.0)
    assert est.step(0.0, None, own) is None  # nothing yet
    assert est.step(0.0, Bearing(0.0, math.nan, 0.0), own) is None  # a NaN cannot start a track
    assert est.n_dropped == 1
    est.step(0.1, Bearing(0.1, 0.1, 0.02), own_state(0.1))
    e = est.step(0.2, Bearing(0.2, math.nan, math.nan), own_state(0.2))
    assert e.n_dropped == 2 and not e.updated and np.all(np.isfinite(e.q_dot))
    e = est.step(0.3, Bearing(0.3, math.radians(70.0), 0.0), own_state(0.3))  # beyond the 55 deg half-FOV
    assert e.n_dropped == 3 and not e.updated and e.consecutive_misses == 2


def test_false_detection_far_from_prediction_is_gated():
    params = SAAParams()
    est = BearingEstimator(params)
    rng = np.random.default_rng(4)
    run(est, 5.0, params.bearing_sigma_rad, rng)
    t = 5.1
    q = true_bearing(t)
    e = est.step(t, Bearing(t, float(q[0]) - 0.3, float(q[1]) + 0.1), own_state(t))  # a bird, a glint
    assert e.n_gated == 1 and not e.updated
    assert np.max(np.abs(e.q - q)) < 0.003
    # A detection at the true bearing is accepted on the next frame.
    t = 5.2
    q = true_bearing(t)
    e = est.step(t, Bearing(t, float(q[0]), float(q[1])), own_state(t))
    assert e.updated and e.consecutive_misses == 0


def test_time_going_backwards_is_rejected():
    est = BearingEstimator(SAAParams())
    est.step(1.0, Bearing(1.0, 0.0, 0.0), own_state(1.0))
    with pytest.raises(ValueError, match="t_s"):
        est.step(0.9, None, own_state(0.9))


def test_filterpy_update_gives_the_same_numbers_for_a_column_measurement():
    """The estimator hands ``filterpy.kalman.update`` its measurement as a (2, 1) column instead of a (2,) vector;
    filterpy's own (2,) form is the reference."""
    from filterpy.kalman import update

    h = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    p_ = SAAParams()
    rng = np.random.default_rng(23)
    r = np.eye(2) * p_.bearing_sigma_rad**2
    for _ in range(500):
        a = rng.normal(0.0, 1e-2, (4, 4))
        p = a @ a.T + np.diag(rng.uniform(1e-8, 1e-4, 4))  # a covariance: symmetric positive definite
        x = rng.normal(0.0, 0.3, 4)
        z0, z1 = (x[:2] + rng.normal(0.0, 0.01, 2)).tolist()
        x_col, p_col = update(x, p, np.array([[z0], [z1]]), r, h)
        x_vec, p_vec = update(x, p, np.array([z0, z1]), r, h)
        assert x_col.shape == (4,) and x_col.tobytes() == x_vec.tobytes() and p_col.tobytes() == p_vec.tobytes()


def test_estimate_fields_and_arrays_agree():
    est = BearingEstimator(SAAParams(), in_view=PinholeCamera().in_view)
    e = est.step(0.0, Bearing(0.0, 0.1, -0.05), shared_own_state(0.0))
    assert (e.azimuth_rad, e.elevation_rad) == (0.1, -0.05) and e.updated and e.consecutive_misses == 0
    assert e.q.tolist() == [e.azimuth_rad, e.elevation_rad]
    assert e.q_dot.tolist() == [e.azimuth_rate_rad_s, e.elevation_rate_rad_s]
    assert e.de_dt.tolist() == [e.de_dt_azimuth_rad_s, e.de_dt_elevation_rad_s]
