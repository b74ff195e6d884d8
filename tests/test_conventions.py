"""Frames of saa_core.conventions: the rotation into body axes against elementary rotations and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saa_core.conventions import bearing_from_body_xyz, body_xyz
from saa_core.types import OwnState

ANGLE = st.floats(-math.pi, math.pi)


def _own(position, roll, pitch, yaw) -> OwnState:
    zero = np.zeros(3)
    return OwnState(0.0, np.asarray(position, float), zero, roll, pitch, yaw, zero)


def _elementary_r_bn(roll, pitch, yaw) -> np.ndarray:
    """R_bn = R_x(roll) R_y(pitch) R_z(yaw), each a passive rotation of the axes (3-2-1 sequence)."""
    c, s = math.cos, math.sin
    r_x = np.array([[1, 0, 0], [0, c(roll), s(roll)], [0, -s(roll), c(roll)]])
    r_y = np.array([[c(pitch), 0, -s(pitch)], [0, 1, 0], [s(pitch), 0, c(pitch)]])
    r_z = np.array([[c(yaw), s(yaw), 0], [-s(yaw), c(yaw), 0], [0, 0, 1]])
    return r_x @ r_y @ r_z


@settings(max_examples=200, deadline=None)
@given(ANGLE, st.floats(-1.5, 1.5), ANGLE)
def test_body_xyz_is_the_elementary_rotation_of_the_relative_position(roll, pitch, yaw):
    host, target = np.array([10.0, -20.0, -300.0]), np.array([900.0, 150.0, -250.0])
    expected = _elementary_r_bn(roll, pitch, yaw) @ (target - host)
    np.testing.assert_allclose(body_xyz(_own(host, roll, pitch, yaw), target), expected, rtol=0, atol=1e-9)


def test_body_xyz_closed_forms():
    # Heading east, a target 50 m east: straight ahead.
    assert body_xyz(_own((100.0, 0.0, 0.0), 0.0, 0.0, math.pi / 2), (100.0, 50.0, 0.0)) == pytest.approx(
        (50.0, 0.0, 0.0), abs=1e-12
    )
    # Heading north, rolled right wing down by 90 deg: a target 30 m east lies along body z (down) negated, i.e. above.
    x, y, z = body_xyz(_own((0.0, 0.0, 0.0), math.pi / 2, 0.0, 0.0), (0.0, 30.0, 0.0))
    assert (x, y, z) == pytest.approx((0.0, 0.0, -30.0), abs=1e-12)
    assert bearing_from_body_xyz(x, y, z)[1] == pytest.approx(math.pi / 2)
    # Nose up 30 deg, a target 100 m ahead on the level: below the nose by 30 deg.
    x, y, z = body_xyz(_own((0.0, 0.0, 0.0), 0.0, math.radians(30.0), 0.0), (100.0, 0.0, 0.0))
    assert bearing_from_body_xyz(x, y, z) == pytest.approx((0.0, -math.radians(30.0)), abs=1e-12)
