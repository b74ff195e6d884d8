"""The SAA state machine on scripted bearing sequences whose transition frames follow from eq. 1 in closed form."""

import math

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.params import SAAParams
from saa_core.readings import EnvelopeReading
from saa_core.supervisor import Mode, Supervisor
from saa_core.types import Bearing, OwnState

WAYPOINT = np.array([5000.0, 0.0, -100.0])
P = SAAParams()


def own(t: float, yaw_rate: float = 0.0) -> OwnState:
    return OwnState(
        t, np.array([20.0 * t, 0.0, -100.0]), np.array([20.0, 0.0, 0.0]), 0.0, 0.0, 0.0, np.array([0.0, 0.0, yaw_rate])
    )


def first_frame_with_radius_at_least(radius_rad: float) -> int:
    """Frame index k (detection at k = 0) at which r_k = r0 + k eps0 first reaches ``radius_rad`` (eq. 1)."""
    return math.ceil(round((radius_rad - P.r0_rad) / P.eps0_rad, 9))


def assert_command_is_sane(cmd) -> None:
    assert math.isfinite(cmd.pitch_rate_rad_s) and math.isfinite(cmd.yaw_rate_rad_s)
    assert abs(cmd.pitch_rate_rad_s) <= P.pitch_rate_limit_rad_s and abs(cmd.yaw_rate_rad_s) <= P.yaw_rate_limit_rad_s
    if not cmd.active:
        assert cmd.pitch_rate_rad_s == 0.0 and cmd.yaw_rate_rad_s == 0.0
    assert cmd.active == (cmd.mode in (Mode.AVOID, Mode.RETURN))


def test_idle_without_detections():
    sup = Supervisor(P, PinholeCamera())
    for k in range(5):
        cmd = sup.step(0.1 * k, None, own(0.1 * k), WAYPOINT)
        assert cmd.mode is Mode.IDLE and not cmd.active
        assert math.isnan(cmd.radius_rad) and np.all(np.isnan(cmd.q))
        assert_command_is_sane(cmd)


def test_head_on_waits_for_r_above_r_th_then_avoids():
    # Intruder dead ahead: [0, 0] is in L from the first frame, so only r > r_th gates the avoidance.
    # r_k = 0.1 + 0.01 k > 0.35 first at k = 26 (k = 25 gives r = r_th exactly, not above).
    sup = Supervisor(P, PinholeCamera())
    modes = []
    for k in range(30):
        cmd = sup.step(0.1 * k, Bearing(0.1 * k, 0.0, 0.0), own(0.1 * k), WAYPOINT)
        assert_command_is_sane(cmd)
        assert cmd.radius_rad == pytest.approx(P.r0_rad + k * P.eps0_rad)
        modes.append(cmd.mode)
    assert modes[:26] == [Mode.MONITOR] * 26
    assert modes[26] is Mode.AVOID
    assert cmd.forward_in_envelope and cmd.yaw_rate_rad_s != 0.0


def test_off_axis_intruder_triggers_when_the_envelope_reaches_the_nose():
    # Constant bearing 0.505 rad right, 0.0 up: the circle reaches [0, 0] when r >= 0.505, i.e. k = 41 (r = 0.51).
    sup = Supervisor(P, PinholeCamera())
    k_expected = first_frame_with_radius_at_least(0.505)
    assert k_expected == 41
    for k in range(k_expected + 1):
        cmd = sup.step(0.1 * k, Bearing(0.1 * k, 0.505, 0.0), own(0.1 * k), WAYPOINT)
        assert cmd.mode is (Mode.MONITOR if k < k_expected else Mode.AVOID), k
    # The nearest boundary point lies across the nose from the intruder: avoid by turning left (r < 0).
    assert cmd.e[0] < 0.0 and cmd.yaw_rate_rad_s < 0.0
    # Only 0.005 rad deep, inside the return tolerance: the next frame already hands over to RETURN.
    cmd = sup.step(0.1 * (k_expected + 1), Bearing(0.1 * (k_expected + 1), 0.505, 0.0), own(4.2), WAYPOINT)
    assert cmd.mode is Mode.RETURN and cmd.active


def test_avoid_return_avoid_switching_follows_the_boundary():
    # After the head-on trigger (k = 26), the host turns left at 0.3 rad/s, so the bearing moves right at
    # 0.3 rad/s while r grows at 0.1 rad/s: the nose leaves L when 0.3 t' > r0 + eps0 (26 + 10 t') - tol,
    # then the turn stops and the growing envelope swallows the nose again -> AVOID (Remark 4).
    sup = Supervisor(P, PinholeCamera())
    k_trigger, rate = 26, 0.3
    az, t = 0.0, 0.0
    history = []
    for k in range(80):
        t = 0.1 * k
        turning = k_trigger < k <= k_trigger + 25
        if turning:
            az += rate * 0.1
        cmd = sup.step(t, Bearing(t, az, 0.0), own(t, -rate if turning else 0.0), WAYPOINT)
        assert_command_is_sane(cmd)
        history.append((k, cmd.mode, az, cmd.radius_rad))
    modes = [m for _, m, _, _ in history]
    k_return = modes.index(Mode.RETURN)
    # Closed form: depth = r - az = 0.36 + 0.01 (k - 26) - 0.03 (k - 26) <= tol  ->  k - 26 >= (0.36 - 0.02) / 0.02
    k_expected = k_trigger + math.ceil((P.r0_rad + k_trigger * P.eps0_rad - P.return_tolerance_rad) / 0.02 - 1e-9)
    assert abs(k_return - k_expected) <= 2  # the filter's lag on the onset of the turn
    k_back = modes.index(Mode.AVOID, k_return)
    # With az frozen at 0.75 after k = 51, r passes az + tol = 0.77 at k = 67.
    assert modes[k_back - 1] is Mode.RETURN and k_back > k_trigger + 25
    assert abs(k_back - first_frame_with_radius_at_least(0.75 + P.return_tolerance_rad)) <= 1


def test_intruder_leaving_the_view_ends_in_done_then_idle():
    # Bearing sweeps right at 0.2 rad/s from 0.6 rad; the half-FOV is 55 deg = 0.96 rad: last detection at
    # az <= 0.96, then the prediction leaves the view on the next frame.
    cam = PinholeCamera()
    sup = Supervisor(P, cam)
    modes = []
    for k in range(30):
        t = 0.1 * k
        az = 0.6 + 0.2 * t
        bearing = Bearing(t, az, 0.0) if cam.in_view(az, 0.0) else None
        cmd = sup.step(t, bearing, own(t, -0.2), WAYPOINT)
        assert_command_is_sane(cmd)
        modes.append(cmd.mode)
    k_last_seen = max(k for k in range(30) if cam.in_view(0.6 + 0.02 * k, 0.0))
    assert modes[k_last_seen + 1] is Mode.DONE
    assert modes[k_last_seen + 2] is Mode.IDLE


def test_too_many_missed_frames_count_as_lost():
    sup = Supervisor(P, PinholeCamera())
    for k in range(10):
        sup.step(0.1 * k, Bearing(0.1 * k, 0.1, 0.0), own(0.1 * k), WAYPOINT)
    modes = [sup.step(0.1 * k, None, own(0.1 * k), WAYPOINT).mode for k in range(10, 10 + P.max_missed_frames + 2)]
    assert modes[: P.max_missed_frames] == [Mode.MONITOR] * P.max_missed_frames
    assert modes[P.max_missed_frames] is Mode.DONE  # the (max + 1)-th consecutive miss
    assert modes[P.max_missed_frames + 1] is Mode.IDLE


def test_nan_detection_during_avoidance_never_reaches_the_command():
    sup = Supervisor(P, PinholeCamera())
    for k in range(28):
        cmd = sup.step(0.1 * k, Bearing(0.1 * k, 0.0, 0.0), own(0.1 * k), WAYPOINT)
    assert cmd.mode is Mode.AVOID
    cmd = sup.step(2.8, Bearing(2.8, math.nan, math.nan), own(2.8), WAYPOINT)
    assert cmd.mode is Mode.AVOID and cmd.n_dropped == 1
    assert_command_is_sane(cmd)
    cmd = sup.step(2.9, Bearing(2.9, 0.5, -0.2), own(2.9), WAYPOINT)  # a false detection far off the track
    assert cmd.n_gated == 1 and cmd.mode is Mode.AVOID
    assert_command_is_sane(cmd)


def test_bad_waypoint_is_rejected_by_name():
    sup = Supervisor(P, PinholeCamera())
    with pytest.raises(ValueError, match="waypoint_ned_m"):
        sup.step(0.0, None, own(0.0), np.array([np.nan, 0.0, 0.0]))


def test_bad_own_state_and_range_raise_before_the_state_changes():
    waypoint = np.array([500.0, 0.0, -100.0])
    for start_track in (False, True):
        for field in ("velocity_body_m_s", "body_rates_rad_s"):
            sup = EnvelopeReading(P, PinholeCamera())
            if start_track:
                sup.step(0.0, Bearing(0.0, 0.01, 0.0), own(0.0), waypoint)
            broken = own(0.1)
            vector = getattr(broken, field).copy()
            vector[1] = math.nan
            broken = OwnState(**{**broken.__dict__, field: vector})
            with pytest.raises(ValueError, match="body_rates_rad_s and own.velocity_body_m_s must be finite"):
                sup.step(0.1, None, broken, waypoint)
    with pytest.raises(ValueError, match="range_m"):
        EnvelopeReading(P, PinholeCamera()).step(0.0, None, own(0.0), waypoint, range_m=True)
    sup = Supervisor(P, PinholeCamera())
    sup.step(1.0, Bearing(1.0, 0.01, 0.0), own(1.0), waypoint)
    with pytest.raises(ValueError, match="t_s must not go backwards"):
        sup.step(0.9, None, own(0.9), waypoint)


@pytest.mark.parametrize("compensate", [True, False])
def test_head_on_aim_point_and_growth_compensation_in_closed_form(compensate):
    # A still intruder dead ahead: q = q_dot = 0, so q_n is the circle's point at azimuth -r (the local axes are
    # the bearing plane's when q_dot = 0), and the estimator's de/dt is 0 (L_v(0) v = 0 for v = [V, 0, 0]). The
    # growth compensation is then (q_n - q) eps0 rate / r = [-eps0 rate, 0] (module docstring).
    p = SAAParams(compensate_envelope_growth=compensate)
    sup = Supervisor(p, PinholeCamera())
    for k in range(27):
        cmd = sup.step(0.1 * k, Bearing(0.1 * k, 0.0, 0.0), own(0.1 * k), WAYPOINT)
    assert cmd.mode is Mode.AVOID
    r = p.r0_rad + 26 * p.eps0_rad
    np.testing.assert_allclose(cmd.q_n, [-r, 0.0], atol=1e-12)
    np.testing.assert_array_equal(cmd.e, cmd.q_n)
    expected = [-p.eps0_rad * p.saa_rate_hz, 0.0] if compensate else [0.0, 0.0]
    np.testing.assert_allclose(cmd.de_dt_hat, expected, atol=1e-9)
    assert np.isnan(cmd.q_d).all() and cmd.forward_in_envelope
