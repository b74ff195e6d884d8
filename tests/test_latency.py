"""Latency compensation: a late detection is rotated into the current body frame exactly (rotation only)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saa_core.conventions import bearing_from_body, rotation_body_from_ned
from saa_core.latency import AttitudeHistory
from saa_core.types import Bearing
from tests.conftest import own_state

angle = st.floats(-0.6, 0.6)


def _own(t_s, roll, pitch, yaw):
    return own_state(t_s, roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw)


@settings(max_examples=200, deadline=None)
@given(angle, angle, angle, angle, angle, angle, st.floats(-1.0, 1.0), st.floats(-0.5, 0.5))
def test_late_bearing_equals_the_bearing_of_the_same_direction_from_today(r0, p0, y0, r1, p1, y1, az_n, el_n):
    """A fixed NED direction seen at capture (attitude 0) and now (attitude 1): the rotated stale bearing is the
    bearing seen now, to 1e-12."""
    ce = math.cos(el_n)
    los_n = np.array([ce * math.cos(az_n), ce * math.sin(az_n), -math.sin(el_n)])
    then = rotation_body_from_ned(r0, p0, y0) @ los_n
    now = rotation_body_from_ned(r1, p1, y1) @ los_n
    history = AttitudeHistory()
    history.push(_own(0.0, r0, p0, y0))
    history.push(_own(0.1, 0.0, 0.0, 0.0))  # frames in between do not matter
    late = Bearing(0.0, *bearing_from_body(then))
    out = history.to_now(late, _own(0.2, r1, p1, y1))
    assert out.t_s == 0.2
    assert (out.azimuth_rad, out.elevation_rad) == pytest.approx(bearing_from_body(now), abs=1e-12)


def test_current_missing_and_too_old_bearings_pass_unchanged():
    history = AttitudeHistory(horizon_s=0.5)
    for k in range(11):
        history.push(_own(0.1 * k, 0.0, 0.0, 0.05 * k))
    current = Bearing(1.1, 0.1, 0.0)
    assert history.to_now(current, _own(1.1, 0.0, 0.0, 0.55)) is current
    assert history.to_now(None, _own(1.2, 0.0, 0.0, 0.6)) is None
    ancient = Bearing(0.1, 0.1, 0.0)  # older than the 0.5 s horizon: cannot be rotated
    assert history.to_now(ancient, _own(1.3, 0.0, 0.0, 0.65)) is ancient


def test_a_yaw_turn_shifts_a_late_head_on_bearing_by_the_turn():
    """Host yawing right at 0.3 rad/s, detection 0.2 s late: the target appears 0.06 rad further left now."""
    history = AttitudeHistory()
    history.push(_own(1.0, 0.0, 0.0, 0.0))
    out = history.to_now(Bearing(1.0, 0.0, 0.0), _own(1.2, 0.0, 0.0, 0.06))
    assert out.azimuth_rad == pytest.approx(-0.06, abs=1e-12) and out.elevation_rad == pytest.approx(0.0, abs=1e-12)


def test_bad_horizon_is_rejected():
    with pytest.raises(ValueError, match="horizon_s"):
        AttitudeHistory(horizon_s=0.0)
