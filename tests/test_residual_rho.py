"""The residual rho of the avoidance loop (e_dot = -lambda1 e + rho) against the exact geometry.

With an exact estimate of the unexplained bearing rate, the estimator's de/dt cancels the (1/d - 1/d_min) L_v v
error of eq. 13 but evaluates L_v at the intruder's bearing q, while eq. 10's C_v evaluates it at the feature
q_n. In the horizontal plane (q_n = q - r sign(q) on the azimuth axis) the loop then leaves

    rho = (L_v(q) - L_v(q_n)) v / d_min + (L_w(q) - L_w(q_n)) omega,

which does not depend on the true range d. Checked by finite differences of the exact bearing of a moving
intruder seen from a host that flies the commanded rates, with the envelope growing eps0 per update.
"""

import math

import numpy as np
import pytest

from saa_core.controllers import avoidance_omega
from saa_core.conventions import bearing_from_body, rotation_body_from_ned
from saa_core.kinematics import interaction_matrices
from saa_core.params import SAAParams

P = SAAParams()
V = 20.0
H = 1e-4


def bearing(t, yaw_rate, intruder0, intruder_v):
    """Exact azimuth of the intruder at time t, host starting at the origin heading north, turning at yaw_rate."""
    yaw = yaw_rate * t
    if yaw_rate == 0.0:
        host = np.array([V * t, 0.0, 0.0])
    else:
        host = np.array([V * math.sin(yaw) / yaw_rate, V * (1.0 - math.cos(yaw)) / yaw_rate, 0.0])
    p_b = rotation_body_from_ned(0.0, 0.0, yaw) @ (intruder0 + intruder_v * t - host)
    return bearing_from_body(p_b)[0]


def residual(d_m, az_rad, radius_rad, intruder_speed_m_s):
    intruder0 = d_m * np.array([math.cos(az_rad), math.sin(az_rad), 0.0])
    intruder_v = intruder_speed_m_s * np.array([-1.0, 0.3, 0.0])
    side = math.copysign(1.0, az_rad)
    growth_rad_s = P.eps0_rad * P.saa_rate_hz

    def feature(t, yaw_rate):
        return bearing(t, yaw_rate, intruder0, intruder_v) - (radius_rad + growth_rad_s * t) * side

    # Exact "estimate": the bearing rate not caused by own rotation, then the supervisor's de/dt (growth fed forward).
    u = (bearing(H, 0.0, intruder0, intruder_v) - bearing(-H, 0.0, intruder0, intruder_v)) / (2 * H)
    q = np.array([az_rad, 0.0])
    e = np.array([feature(0.0, 0.0), 0.0])
    v_b = np.array([V, 0.0, 0.0])
    l_v_q, l_w_q = interaction_matrices(*q)
    de_dt_hat = np.array([u, 0.0]) - l_v_q @ v_b / P.d_min_m + (e - q) * growth_rad_s / radius_rad
    omega = np.array(avoidance_omega(e, de_dt_hat, v_b, P.lambda1_1_s, P.d_min_m))
    assert abs(omega[0]) < 1e-12  # in-plane: yaw only
    e_dot = (feature(H, omega[1]) - feature(-H, omega[1])) / (2 * H)
    measured = e_dot + P.lambda1_1_s * e[0]
    l_v_n, l_w_n = interaction_matrices(*e)
    predicted = ((l_v_q - l_v_n) @ v_b / P.d_min_m + (l_w_q - l_w_n) @ omega)[0]
    return measured, predicted


@pytest.mark.parametrize("d_m", [300.0, 800.0, 1500.0])
@pytest.mark.parametrize("az_rad, radius_rad", [(0.02, 0.4), (-0.05, 0.5), (0.1, 0.7)])
@pytest.mark.parametrize("intruder_speed_m_s", [0.0, 20.0])
def test_residual_matches_the_closed_form(d_m, az_rad, radius_rad, intruder_speed_m_s):
    measured, predicted = residual(d_m, az_rad, radius_rad, intruder_speed_m_s)
    assert measured == pytest.approx(predicted, abs=1e-6)


def test_residual_is_as_large_as_the_gain_term_and_independent_of_range():
    # Head-on geometry at the trigger: |e| ~ r, so lambda1 |e| = 0.06 rad/s; rho = V (sin q - sin q_n) / d_min.
    values = [residual(d, 0.02, 0.4, 20.0)[0] for d in (300.0, 800.0, 1500.0)]
    assert np.ptp(values) < 1e-6
    closed = V * (math.sin(0.02) - math.sin(0.02 - 0.4)) / P.d_min_m
    assert values[0] == pytest.approx(closed, abs=1e-6)
    assert abs(values[0]) > P.lambda1_1_s * 0.38 * 0.8
