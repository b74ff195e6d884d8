"""The range oracle: the true range instead of d_min in C_v (eq. 9) and in de/dt, checked against 3-D geometry."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saa_core.camera import PinholeCamera
from saa_core.controllers import avoidance_omega, design_range_m
from saa_core.conventions import bearing_from_body, line_of_sight_body, rotation_body_from_ned
from saa_core.estimator import BearingEstimator
from saa_core.params import SAAParams
from saa_core.supervisor import Mode, Supervisor
from saa_core.types import Bearing, OwnState
from tests.conftest import own_state

V = 20.0
V_B = np.array([V, 0.0, 0.0])
FREE = SAAParams(pitch_rate_limit_rad_s=100.0, yaw_rate_limit_rad_s=100.0)
WAYPOINT = np.array([5000.0, 0.0, 0.0])


def _bearing_after(p_b: np.ndarray, omega_qr: np.ndarray, dt: float) -> np.ndarray:
    """Bearing of a static point after the body translates by V_B dt and rotates by (0, q, r) dt (exact)."""
    w = np.array([0.0, *omega_qr])
    angle = float(np.linalg.norm(w)) * dt
    rot = np.eye(3)
    if angle > 0.0:
        k = w / np.linalg.norm(w)
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rot = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    return np.array(bearing_from_body(rot.T @ (p_b - V_B * dt)))


def _own(t, pos=(0.0, 0.0, 0.0), pitch=0.0, yaw=0.0, rates=(0.0, 0.0)) -> OwnState:
    return own_state(t, pos, V_B, 0.0, pitch, yaw, (0.0, *rates))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 0.0, -5.0, True, "300"])
def test_bad_range_raises_naming_range_m(bad):
    with pytest.raises(ValueError, match="range_m"):
        design_range_m(FREE, bad)
    with pytest.raises(ValueError, match="range_m"):
        BearingEstimator(FREE).step(0.0, Bearing(0.0, 0.0, 0.0), _own(0.0), range_m=bad)
    sup = Supervisor(FREE, PinholeCamera())
    with pytest.raises(ValueError, match="range_m"):
        sup.step(0.0, Bearing(0.0, 0.0, 0.0), _own(0.0), WAYPOINT, range_m=bad)
    assert sup.mode is Mode.IDLE  # rejected before any state changed


def test_range_equal_to_d_min_is_bit_identical_to_none():
    a, b = Supervisor(SAAParams(), PinholeCamera()), Supervisor(SAAParams(), PinholeCamera())
    for k in range(40):
        t = 0.1 * k
        bearing = Bearing(t, 0.02 - 0.001 * k, 0.01)
        ca = a.step(t, bearing, _own(t), WAYPOINT)
        cb = b.step(t, bearing, _own(t), WAYPOINT, range_m=SAAParams().d_min_m)
        assert (ca.mode, ca.pitch_rate_rad_s, ca.yaw_rate_rad_s) == (cb.mode, cb.pitch_rate_rad_s, cb.yaw_rate_rad_s)
        np.testing.assert_array_equal(ca.de_dt_hat, cb.de_dt_hat)
    assert ca.mode is Mode.AVOID and ca.active


@settings(max_examples=60, deadline=None)
@given(az=st.floats(-0.9, 0.9), el=st.floats(-0.5, 0.5), d=st.floats(60.0, 2000.0))
def test_law_with_the_true_range_gives_minus_lambda_e_for_a_point_at_that_range(az, el, d):
    e = np.array([az, el])
    p_b = d * line_of_sight_body(az, el)
    h = 1e-5
    omega = np.array(avoidance_omega(e, np.zeros(2), V_B, FREE.lambda1_1_s, design_range_m(FREE, d)))
    e_dot = (_bearing_after(p_b, omega, h) - e) / h
    np.testing.assert_allclose(e_dot, -FREE.lambda1_1_s * e, atol=1e-4)
    # With d_min instead (and no de/dt estimate) the residue is eq. 13's (1/d - 1/d_min) L_v v, here from geometry:
    # the bearing rate a pure translation gives at range d minus the one it gives at d_min.
    omega_paper = np.array(avoidance_omega(e, np.zeros(2), V_B, FREE.lambda1_1_s, design_range_m(FREE, None)))
    e_dot_paper = (_bearing_after(p_b, omega_paper, h) - e) / h
    translation = lambda r: (_bearing_after(r * line_of_sight_body(az, el), np.zeros(2), h) - e) / h  # noqa: E731
    rho = translation(d) - translation(FREE.d_min_m)
    np.testing.assert_allclose(e_dot_paper, -FREE.lambda1_1_s * e + rho, atol=2e-4)


def test_estimator_de_dt_vanishes_for_a_static_point_given_its_range():
    # Host flies north at 20 m/s past a static point; exact bearings. de/dt (eq. 12's estimate) is the bearing
    # motion not explained by own motion at the assumed range: 0 with the true range, the eq. 13 error with d_min.
    target = np.array([700.0, 120.0, -40.0])
    params = SAAParams()
    oracle, paper = BearingEstimator(params), BearingEstimator(params)
    h = 1e-4
    for k in range(151):
        t = 0.1 * k
        pos = np.array([V * t, 0.0, 0.0])
        q = np.array(bearing_from_body(target - pos))
        d = float(np.linalg.norm(target - pos))
        bearing = Bearing(t, float(q[0]), float(q[1]))
        est_o = oracle.step(t, bearing, _own(t, pos), range_m=d)
        est_p = paper.step(t, bearing, _own(t, pos))
        if t >= 5.0:
            q_dot = (np.array(bearing_from_body(target - pos - V_B * h)) - q) / h
            q_dot_at_d_min = (_bearing_after(params.d_min_m * line_of_sight_body(*q), np.zeros(2), h) - q) / h
            assert np.max(np.abs(est_o.de_dt)) < 2e-3, t
            np.testing.assert_allclose(est_p.de_dt, q_dot - q_dot_at_d_min, atol=2e-3)
    assert np.linalg.norm(est_p.de_dt) > 0.02  # the d_min estimate is far from 0: the test is not trivial


def _fly_head_on(oracle: bool, target=(600.0, 0.0, 0.0), t_end_s=12.0):
    """Closed loop through the Supervisor: static point ahead, host at V with the commanded (q, r), exact bearings.

    Returns the first AVOID stretch as (t, e, q, de_dt_hat, radius, range) rows.
    """
    params = SAAParams()
    target = np.asarray(target, dtype=float)
    sup = Supervisor(params, PinholeCamera())
    pos, pitch, yaw, rates = np.zeros(3), 0.0, 0.0, (0.0, 0.0)
    rows, fine = [], 50
    for k in range(int(round(t_end_s / params.dt_s))):
        t = k * params.dt_s
        p_b = rotation_body_from_ned(0.0, pitch, yaw) @ (target - pos)
        d = float(np.linalg.norm(p_b))
        cmd = sup.step(
            t,
            Bearing(t, *bearing_from_body(p_b)),
            _own(t, pos, pitch, yaw, rates),
            WAYPOINT,
            range_m=d if oracle else None,
        )
        if cmd.mode is Mode.AVOID:
            rows.append((t, cmd.e.copy(), cmd.q.copy(), cmd.de_dt_hat.copy(), cmd.radius_rad, d))
        elif rows:
            break
        rates = (cmd.pitch_rate_rad_s, cmd.yaw_rate_rad_s) if cmd.active else (0.0, 0.0)
        for _ in range(fine):  # exact zero-roll kinematics: pitch_dot = q, yaw_dot = r / cos(pitch)
            h = params.dt_s / fine
            pitch += rates[0] * h
            yaw += rates[1] / math.cos(pitch) * h
            pos = pos + h * V * line_of_sight_body(0.0, 0.0) @ rotation_body_from_ned(0.0, pitch, yaw)
    return params, rows


def test_closed_loop_follows_exp_minus_lambda_t_more_closely_with_the_true_range():
    deviations = {}
    for oracle in (True, False):
        params, rows = _fly_head_on(oracle)
        t0, e0 = rows[0][0], rows[0][1]
        assert t0 == pytest.approx(2.6) and abs(e0[0]) == pytest.approx(0.36)
        deviations[oracle] = max(
            float(np.max(np.abs(e - e0 * math.exp(-params.lambda1_1_s * (t - t0))))) for t, e, *_ in rows
        )
        if oracle:
            for t, e, q, de_dt_hat, radius, _ in rows[5:]:
                # de/dt_hat = estimator de/dt + envelope growth (q_n - q) eps0 rate / r: the estimator part is ~0.
                growth = (e - q) * params.eps0_rad * params.saa_rate_hz / radius
                assert np.max(np.abs(de_dt_hat - growth)) < 2e-3, t
    # Measured: 0.121 rad with the true range, 0.193 rad with d_min = 150 m (|e0| = 0.36 rad).
    assert deviations[True] < 0.7 * deviations[False]
    assert deviations[True] < 0.13


def test_what_remains_with_the_true_range_is_c_v_taken_at_q_n_instead_of_at_the_intruder():
    # Head-on in the horizontal plane, a static point at azimuth c and range d: planar geometry gives
    # c_dot = V sin(c) / d - r. q_n = c - radius rides with c, but C_v (eq. 9) treats it as a static point at q_n,
    # which would move at V sin(e) / d. So with the true range and an exact estimate, over one held frame k,
    # mean(e_dot) + lambda1 e_k = mean(V sin(c) / d) - V sin(e_k) / d_k: the paper's structure, not the range.
    params, rows = _fly_head_on(True)
    worst = 0.0
    for (t0, e0, q0, _, _, d0), (t1, e1, q1, _, _, d1) in zip(rows[5:-1], rows[6:], strict=True):
        e_dot = (e1[0] - e0[0]) / (t1 - t0)
        predicted = V * math.sin((q0[0] + q1[0]) / 2) / ((d0 + d1) / 2) - V * math.sin(e0[0]) / d0
        assert abs(predicted) > 0.015  # the structural residue is what the comparison is about
        worst = max(worst, abs(e_dot + params.lambda1_1_s * e0[0] - predicted))
    # Measured 1.6e-3 rad/s: the estimator's lag on u while the turn rate changes (residue itself 0.015-0.035).
    assert worst < 2e-3
