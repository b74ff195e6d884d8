"""The one definition of bit-identical (``tests.conftest.same_bits``), on values whose bits are known."""

import math

import numpy as np

from tests.conftest import moved_values, same_bits


def test_floats_are_compared_by_their_bits():
    assert same_bits(0.1 + 0.2, 0.30000000000000004) and not same_bits(0.1 + 0.2, 0.3)
    assert not same_bits(0.0, -0.0)  # equal by ==, not by bits
    assert same_bits(math.nan, float("nan")) and not same_bits(math.nan, 0.0)
    assert not same_bits(1.0, 1) and not same_bits(np.float64(1.0), 1.0)  # the type is part of the value


def test_arrays_by_dtype_shape_and_bytes_and_text_by_element():
    a = np.array([1.0, math.nan, -0.0])
    assert same_bits(a, a.copy())
    assert not same_bits(a, np.array([1.0, math.nan, 0.0]))
    assert not same_bits(a, a.astype(np.float32)) and not same_bits(a, a.reshape(3, 1))
    modes = np.array(["IDLE", "AVOID"], dtype=object)
    assert same_bits(modes, np.array(["IDLE", "AVOID"], dtype=object))
    assert not same_bits(modes, np.array(["IDLE", "RETURN"], dtype=object))


def test_moved_values_names_every_key_that_differs_or_is_missing():
    a = {"x": 1.0, "y": [1, 2], "z": math.nan}
    assert moved_values(a, dict(a)) == []
    assert moved_values(a, {"x": 1.0, "y": [1, 3], "w": 0}) == ["w", "y", "z"]
