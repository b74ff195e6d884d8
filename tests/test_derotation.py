"""Roll de-rotation against exact geometry: NED points and Euler attitudes, not the module's own rotation matrix."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saa_core.conventions import bearing_from_body, line_of_sight_body, rotation_body_from_ned
from saa_core.derotation import derotate_roll
from saa_core.kinematics import interaction_matrices
from saa_core.types import Bearing, OwnState
from tests.conftest import own_state

angle = st.floats(-math.pi, math.pi)
roll_angle = st.floats(-1.2, 1.2)
pitch_angle = st.floats(-0.6, 0.6)
component = st.floats(-1.0, 1.0)


def _own(roll, pitch, yaw, v_b=(20.0, 0.5, -1.0), w_b=(0.1, 0.05, 0.2)) -> OwnState:
    return own_state(1.5, (10.0, -20.0, -100.0), v_b, roll, pitch, yaw, w_b)


def _skew_inv(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def _rodrigues(w: np.ndarray, dt: float) -> np.ndarray:
    """R_b(t+dt) b(t) for a body turning at constant body rates w (passive: components at t -> at t+dt)."""
    ang = float(np.linalg.norm(w)) * dt
    if ang == 0.0:
        return np.eye(3)
    k = w / np.linalg.norm(w)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return (np.eye(3) + math.sin(ang) * kx + (1 - math.cos(ang)) * kx @ kx).T


def _euler_from_r_bn(r_bn: np.ndarray) -> tuple[float, float, float]:
    """3-2-1 angles from R_bn (row 0 = [cp cy, cp sy, -sp], column 2 = [-sp, sr cp, cr cp])."""
    return (
        math.atan2(r_bn[1, 2], r_bn[2, 2]),
        math.asin(-r_bn[0, 2]),
        math.atan2(r_bn[0, 1], r_bn[0, 0]),
    )


@settings(max_examples=200, deadline=None)
@given(roll=roll_angle, pitch=pitch_angle, yaw=angle, dn=component, de=component, dd=component)
def test_derotated_bearing_is_the_bearing_seen_by_a_wings_level_host(roll, pitch, yaw, dn, de, dd):
    # An intruder at an arbitrary NED offset, seen by the banked host and by a host with the same pitch/yaw, no roll.
    p_n = np.array([300.0 + 200.0 * dn, 200.0 * de, 150.0 * dd])
    banked = bearing_from_body(rotation_body_from_ned(roll, pitch, yaw) @ p_n)
    level = bearing_from_body(rotation_body_from_ned(0.0, pitch, yaw) @ p_n)
    b_l, _ = derotate_roll(Bearing(1.5, *banked), _own(roll, pitch, yaw))
    assert b_l.t_s == 1.5
    assert abs(math.remainder(b_l.azimuth_rad - level[0], 2 * math.pi)) < 1e-12
    assert abs(b_l.elevation_rad - level[1]) < 1e-12


@settings(max_examples=200, deadline=None)
@given(roll=roll_angle, pitch=pitch_angle, yaw=angle, vn=component, ve=component, vd=component)
def test_derotated_velocity_is_the_level_attitude_applied_to_the_ned_velocity(roll, pitch, yaw, vn, ve, vd):
    v_n = np.array([20.0 * vn, 20.0 * ve, 5.0 * vd])
    own = _own(roll, pitch, yaw, v_b=rotation_body_from_ned(roll, pitch, yaw) @ v_n)
    _, own_l = derotate_roll(None, own)
    np.testing.assert_allclose(own_l.velocity_body_m_s, rotation_body_from_ned(0.0, pitch, yaw) @ v_n, atol=1e-12)
    assert own_l.roll_rad == 0.0 and own_l.pitch_rad == pitch and own_l.yaw_rad == yaw
    assert own_l.t_s == own.t_s and np.array_equal(own_l.position_ned_m, own.position_ned_m)


@settings(max_examples=100, deadline=None)
@given(roll=roll_angle, pitch=pitch_angle, yaw=angle, p=component, q=component, r=component)
def test_derotated_rates_are_the_angular_velocity_of_the_level_frame(roll, pitch, yaw, p, q, r):
    # Propagate the body attitude with body rates w_b (exact rotation), rebuild the zero-roll attitude from the
    # Euler angles at t +- h, and read the level frame's angular velocity off dR_ln/dt = -[w_l]x R_ln.
    w_b = 0.5 * np.array([p, q, r])
    r_bn = rotation_body_from_ned(roll, pitch, yaw)
    h = 1e-6

    def r_ln(dt):
        _, pitch_t, yaw_t = _euler_from_r_bn(_rodrigues(w_b, dt) @ r_bn)
        return rotation_body_from_ned(0.0, pitch_t, yaw_t)

    r_dot = (r_ln(h) - r_ln(-h)) / (2 * h)
    w_level = _skew_inv(-r_dot @ r_ln(0.0).T)
    _, own_l = derotate_roll(None, _own(roll, pitch, yaw, w_b=w_b))
    np.testing.assert_allclose(own_l.body_rates_rad_s, w_level, atol=1e-7)


@settings(max_examples=100, deadline=None)
@given(roll=roll_angle, yaw=angle, az=st.floats(-0.8, 0.8), el=st.floats(-0.4, 0.4), q=component, r=component)
def test_level_bearing_motion_is_explained_by_the_level_rates(roll, yaw, az, el, q, r):
    # Wings-level pitch 0 so the level frame has no roll rate (p_l = 0): the level-frame bearing of a static point,
    # finite-differenced through the banked, rotating body, must move as L_v v_l / d + L_w [q_l, r_l].
    w_b = np.array([0.3, 0.4 * q, 0.4 * r])
    v_n = np.array([18.0, 4.0, -1.0])
    r_bn = rotation_body_from_ned(roll, 0.0, yaw)
    d = 250.0
    p_n = d * (rotation_body_from_ned(0.0, 0.0, yaw).T @ line_of_sight_body(az, el))  # level bearing (az, el)
    h = 1e-5

    def level_bearing(dt):
        r_bn_t = _rodrigues(w_b, dt) @ r_bn
        b, _ = derotate_roll(
            Bearing(dt, *bearing_from_body(r_bn_t @ (p_n - v_n * dt))), _own(*_euler_from_r_bn(r_bn_t), w_b=w_b)
        )
        return np.array([b.azimuth_rad, b.elevation_rad])

    q_dot = (level_bearing(h) - level_bearing(-h)) / (2 * h)
    _, own_l = derotate_roll(None, _own(roll, 0.0, yaw, v_b=r_bn @ v_n, w_b=w_b))
    assert own_l.body_rates_rad_s[0] == pytest.approx(0.0, abs=1e-15)
    l_v, l_w = interaction_matrices(az, el)
    predicted = l_v @ own_l.velocity_body_m_s / d + l_w @ own_l.body_rates_rad_s[1:]
    np.testing.assert_allclose(q_dot, predicted, atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(roll=roll_angle, pitch=pitch_angle, az=st.floats(-1.0, 1.0), el=st.floats(-0.6, 0.6))
def test_round_trip_rotating_back_by_roll_restores_the_body_bearing(roll, pitch, az, el):
    own = _own(roll, pitch, 0.3)
    b_l, own_l = derotate_roll(Bearing(0.0, az, el), own)
    # Back to the body: R_bl = R_bn R_nl, built from the Euler angles, not from the module's R_lb.
    r_bl = rotation_body_from_ned(roll, pitch, 0.3) @ rotation_body_from_ned(0.0, pitch, 0.3).T
    az_b, el_b = bearing_from_body(r_bl @ line_of_sight_body(b_l.azimuth_rad, b_l.elevation_rad))
    assert abs(az_b - az) < 1e-12 and abs(el_b - el) < 1e-12
    np.testing.assert_allclose(r_bl @ own_l.velocity_body_m_s, own.velocity_body_m_s, atol=1e-12)
    # De-rotating a wings-level state changes nothing.
    b_ll, own_ll = derotate_roll(b_l, own_l)
    assert abs(b_ll.azimuth_rad - b_l.azimuth_rad) < 1e-15 and abs(b_ll.elevation_rad - b_l.elevation_rad) < 1e-15
    np.testing.assert_array_equal(own_ll.velocity_body_m_s, own_l.velocity_body_m_s)


def test_zero_roll_is_the_identity():
    own = _own(0.0, 0.1, 0.2, w_b=(0.0, 0.05, 0.2))
    b_l, own_l = derotate_roll(Bearing(0.0, 0.3, -0.1), own)
    assert (b_l.azimuth_rad, b_l.elevation_rad) == pytest.approx((0.3, -0.1), abs=1e-15)
    np.testing.assert_array_equal(own_l.velocity_body_m_s, own.velocity_body_m_s)
    # p_l = -r tan(pitch): the level frame's own x rate when yawing pitched up, whatever the body's p was.
    np.testing.assert_allclose(own_l.body_rates_rad_s, [-0.2 * math.tan(0.1), 0.05, 0.2], atol=1e-15)


def test_banked_turn_rates_become_a_pure_yaw_rate():
    # Coordinated level turn: bank 30 deg, turn rate psi_dot. Body rates q = psi_dot sin(roll), r = psi_dot cos(roll).
    roll, psi_dot = math.radians(30.0), 0.3
    own = _own(roll, 0.0, 0.0, w_b=(0.0, psi_dot * math.sin(roll), psi_dot * math.cos(roll)))
    _, own_l = derotate_roll(None, own)
    np.testing.assert_allclose(own_l.body_rates_rad_s, [0.0, 0.0, psi_dot], atol=1e-15)


@pytest.mark.parametrize(
    "field, bearing, own",
    [
        ("bearing.azimuth_rad", Bearing(0.0, math.nan, 0.0), _own(0.2, 0.0, 0.0)),
        ("bearing.elevation_rad", Bearing(0.0, 0.0, math.inf), _own(0.2, 0.0, 0.0)),
        ("own.roll_rad", Bearing(0.0, 0.0, 0.0), _own(math.nan, 0.0, 0.0)),
        ("own.pitch_rad", Bearing(0.0, 0.0, 0.0), _own(0.1, math.nan, 0.0)),
        ("own.velocity_body_m_s", None, _own(0.1, 0.0, 0.0, v_b=(math.nan, 0.0, 0.0))),
        ("own.body_rates_rad_s", None, _own(0.1, 0.0, 0.0, w_b=(0.0, math.nan, 0.0))),
    ],
)
def test_non_finite_inputs_raise_naming_the_field(field, bearing, own):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        derotate_roll(bearing, own)
