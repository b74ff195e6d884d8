"""The one home of angle wraps (saa_core.conventions): range and congruence, over any angle."""

import math

from hypothesis import given
from hypothesis import strategies as st

from saa_core.conventions import remainder_pi, wrap_pi

ANGLES = st.floats(-1e4, 1e4, allow_nan=False)


@given(ANGLES)
def test_wrap_pi_is_the_same_direction_in_minus_pi_to_pi(a):
    w = wrap_pi(a)
    assert -math.pi <= w < math.pi
    assert abs(math.sin(w) - math.sin(a)) < 1e-9 and abs(math.cos(w) - math.cos(a)) < 1e-9


@given(ANGLES)
def test_remainder_pi_is_the_same_direction_in_the_half_open_interval_above(a):
    w = remainder_pi(a)
    assert -math.pi < w <= math.pi
    assert abs(math.sin(w) - math.sin(a)) < 1e-9 and abs(math.cos(w) - math.cos(a)) < 1e-9


def test_the_two_wraps_differ_only_at_the_cut():
    assert wrap_pi(math.pi) == -math.pi and remainder_pi(math.pi) == math.pi
    assert wrap_pi(0.5) == remainder_pi(0.5) == 0.5
