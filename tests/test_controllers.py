"""The servo laws checked against 3-D geometry (not against saa_core.kinematics) and closed-form convergence."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saa_core.controllers import avoidance_omega, return_bearing, returning_omega, saturate
from saa_core.conventions import bearing_from_body, line_of_sight_body
from saa_core.params import SAAParams

V_B = np.array([20.0, 0.0, 0.0])
# Limits high enough that the unsaturated law is what is tested.
FREE = SAAParams(pitch_rate_limit_rad_s=100.0, yaw_rate_limit_rad_s=100.0)


def avoidance_rates_unsaturated(e, de_dt_hat, v_b, p: SAAParams) -> np.ndarray:
    """eq. 10 with the paper's range d_min."""
    return np.array(avoidance_omega(e, de_dt_hat, v_b, p.lambda1_1_s, p.d_min_m))


def avoidance_rates(e, de_dt_hat, v_b, p: SAAParams):
    return saturate(*avoidance_rates_unsaturated(e, de_dt_hat, v_b, p), p)


def returning_rates(q_d, d_c_m, v_b, p: SAAParams):
    return saturate(*returning_omega(q_d, d_c_m, v_b, p.lambda2_1_s), p)


def _bearing_after(p_b: np.ndarray, v_b: np.ndarray, omega_qr: np.ndarray, dt: float) -> np.ndarray:
    """Bearing of a static point after the body translates by v dt and rotates by (0, q, r) dt (exact rotation)."""
    w = np.array([0.0, *omega_qr])
    angle = np.linalg.norm(w) * dt
    if angle > 0.0:
        k = w / np.linalg.norm(w)
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rot = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx  # body attitude change
    else:
        rot = np.eye(3)
    return np.array(bearing_from_body(rot.T @ (p_b - v_b * dt)))


@settings(max_examples=60, deadline=None)
@given(
    az=st.floats(-0.9, 0.9),
    el=st.floats(-0.5, 0.5),
    dedt_az=st.floats(-0.05, 0.05),
    dedt_el=st.floats(-0.05, 0.05),
)
def test_avoidance_law_gives_minus_lambda_e_for_a_point_at_d_min(az, el, dedt_az, dedt_el):
    # A static point at the feature's bearing and range d_min; the intruder term is added to the geometry as the
    # "unexplained" bearing motion, so the closed loop must be e_dot = -lambda1 e exactly (eq. 11 with r = 0).
    e = np.array([az, el])
    de_dt = np.array([dedt_az, dedt_el])
    omega = avoidance_rates_unsaturated(e, de_dt, V_B, FREE)
    p_b = FREE.d_min_m * line_of_sight_body(az, el)
    dt = 1e-5
    e_dot = (_bearing_after(p_b, V_B, omega, dt) - e) / dt + de_dt
    np.testing.assert_allclose(e_dot, -FREE.lambda1_1_s * e, atol=1e-4)


def _geometric_rate(e: np.ndarray, omega: np.ndarray, d_m: float) -> np.ndarray:
    """Bearing rate of a static point at bearing e and range d, from 3-D geometry (finite difference)."""
    h = 1e-6
    return (_bearing_after(d_m * line_of_sight_body(*e), V_B, omega, h) - e) / h


def test_closed_loop_error_decays_as_exp_minus_lambda_t():
    # Eq. 6 with d = d_min (the range the law assumes, eq. 13) and a constant intruder drift that the estimate
    # knows exactly: the sampled law (10 Hz, rates held) must give e(t) = e0 exp(-lambda1 t).
    p = FREE
    drift = np.array([0.01, -0.005])
    e = np.array([-0.3, 0.1])
    e0 = e.copy()
    dt_fine = 0.002
    worst = 0.0
    for k in range(100):  # 10 s of SAA updates
        omega = avoidance_rates_unsaturated(e, drift, V_B, p)
        for j in range(50):
            e = e + dt_fine * (_geometric_rate(e, omega, p.d_min_m) + drift)
            t = k * p.dt_s + (j + 1) * dt_fine
            worst = max(worst, float(np.max(np.abs(e - e0 * math.exp(-p.lambda1_1_s * t)))))
    # The zero-order hold lags the continuous law by half an update: |error| ~ lambda dt / 2 * |e| < 3e-3.
    assert worst < 3e-3
    np.testing.assert_allclose(e, e0 * math.exp(-p.lambda1_1_s * 10.0), atol=2e-3)


def test_unestimated_drift_leaves_the_residue_over_lambda():
    # Eq. 11 with de/dt_hat = 0 while the intruder drifts at rho: e settles at rho / lambda1 (the paper's remark).
    p = FREE
    rho = np.array([0.003, -0.0015])
    e = np.array([-0.2, 0.05])
    for _ in range(600):  # 60 s = 9 time constants
        omega = avoidance_rates_unsaturated(e, np.zeros(2), V_B, p)
        for _ in range(20):
            e = e + 0.005 * (_geometric_rate(e, omega, p.d_min_m) + rho)
    np.testing.assert_allclose(e, rho / p.lambda1_1_s, atol=5e-4)


def test_avoidance_turns_towards_q_n_away_from_intruder():
    # q_n to the left and below (intruder right and above): yaw left (r < 0), pitch down (q < 0).
    cmd = avoidance_rates(np.array([-0.2, -0.1]), np.zeros(2), V_B, SAAParams())
    assert cmd.yaw_rate_rad_s < 0.0 and cmd.pitch_rate_rad_s < 0.0


def test_rates_saturate_at_the_configured_limits():
    p = SAAParams(pitch_rate_limit_rad_s=0.1, yaw_rate_limit_rad_s=0.2)
    cmd = avoidance_rates(np.array([-1.0, 1.0]), np.array([-1.0, 1.0]), V_B, p)
    assert cmd.saturated
    assert abs(cmd.yaw_rate_rad_s) == pytest.approx(0.2) and abs(cmd.pitch_rate_rad_s) == pytest.approx(0.1)


@pytest.mark.parametrize(
    ("pitch", "yaw", "expected"),
    [
        (0.05, -0.1, (0.05, -0.1, False)),
        (0.3, 0.0, (0.2, 0.0, True)),  # the pitch limit
        (-0.01, -1.0, (-0.01, -0.35, True)),  # the yaw limit
        (-0.2, 0.35, (-0.2, 0.35, False)),  # at the limits exactly: not saturated
    ],
)
def test_saturate_clips_each_axis_to_its_limit(pitch, yaw, expected):
    p = SAAParams(pitch_rate_limit_rad_s=0.2, yaw_rate_limit_rad_s=0.35)
    cmd = saturate(pitch, yaw, p)
    assert tuple(cmd) == expected and (cmd.pitch_rate_rad_s, cmd.yaw_rate_rad_s, cmd.saturated) == expected


def test_coincident_waypoint_has_no_return_bearing():
    with pytest.raises(ValueError, match="coincides"):
        return_bearing((10.0, 0.0, -5.0), (10.0, 0.0, -5.0), 0.0, 0.0, 0.0)


def test_return_bearing_matches_body_geometry():
    # Host at the origin heading east (yaw 90 deg), pitched up 10 deg; waypoint 100 m north and 50 m up.
    # By hand: the right wing points south, so north is y_b = -100; the nose (east, tilted up 10 deg) sees the
    # height: x_b = 50 sin 10; body z (down, tilted towards east) gives z_b = -50 cos 10.
    pitch = math.radians(10.0)
    *q_d, d_c = return_bearing(np.array([100.0, 0.0, -50.0]), np.zeros(3), 0.0, pitch, math.pi / 2)
    x_b, y_b, z_b = 50.0 * math.sin(pitch), -100.0, -50.0 * math.cos(pitch)
    assert d_c == pytest.approx(math.hypot(100.0, 50.0))
    assert q_d[0] == pytest.approx(math.atan2(y_b, x_b), abs=1e-12)
    assert q_d[1] == pytest.approx(math.atan2(-z_b, math.hypot(x_b, y_b)), abs=1e-12)
    assert q_d[1] > 0.0  # above the host: elevation positive up (eq. 16 read literally in z-down would flip it)
    # Level: straight to the left and atan2(50, 100) up.
    *q_d, _ = return_bearing(np.array([100.0, 0.0, -50.0]), np.zeros(3), 0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(q_d, [-math.pi / 2, math.atan2(50.0, 100.0)], atol=1e-12)


def test_returning_law_gives_minus_lambda2_q_d_for_the_waypoint():
    q_d = np.array([0.4, -0.15])
    d_c = 300.0
    cmd = returning_rates(q_d, d_c, V_B, FREE)
    omega = np.array([cmd.pitch_rate_rad_s, cmd.yaw_rate_rad_s])
    p_b = d_c * line_of_sight_body(*q_d)
    dt = 1e-5
    q_dot = (_bearing_after(p_b, V_B, omega, dt) - q_d) / dt
    np.testing.assert_allclose(q_dot, -FREE.lambda2_1_s * q_d, atol=1e-4)


def test_waypoint_behind_gives_a_finite_saturated_turn_towards_it():
    *q_d, d_c = return_bearing(np.array([-100.0, -10.0, 0.0]), np.zeros(3), 0.0, 0.0, 0.0)
    cmd = returning_rates(q_d, d_c, V_B, SAAParams())
    assert math.isfinite(cmd.yaw_rate_rad_s) and cmd.yaw_rate_rad_s == pytest.approx(-0.35)
