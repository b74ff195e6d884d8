"""The escape bound of scripts/variant_nmac_causes.py against the closed form of a turn away from a head-on."""

import importlib.util
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "variant_nmac_causes", Path(__file__).resolve().parents[1] / "scripts" / "variant_nmac_causes.py"
)
causes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(causes)


def _head_on(range_m=2000.0, v=20.0):
    t = np.arange(0.0, 120.0, 0.5)
    track = SimpleNamespace(
        t_s=t, position_ned_m=np.column_stack([range_m - v * t, np.zeros_like(t), np.full_like(t, -300.0)])
    )
    return SimpleNamespace(intruder=track, host_speed_m_s=v, host_altitude_m=300.0)


def test_a_right_angle_turn_from_a_head_on_gives_the_closed_form_miss():
    # Host north at 20 m/s, intruder south at 20 m/s on the same line from 2000 m. A 90 deg turn to the east that
    # ends at t_e leaves the host at x_e = 20 (t0 + roll-in) + R, y = R + 20 (t - t_e); the intruder's x is
    # 2000 - 20 t. The distance is smallest where their x gap equals y, where it is (2000 - 20 t0' - 20 t_e) / sqrt 2
    # with t0' = t0 + roll-in (the x gap plus y is constant).
    omega, t0 = 0.343, 10.0
    start = t0 + causes.ROLL_IN_S
    t_e = start + (math.pi / 2) / omega
    expected = (2000.0 - 20.0 * start - 20.0 * t_e) / math.sqrt(2.0)
    nmac, sep, in_view = causes.escape(_head_on(), t0, 90.0, omega)
    assert not nmac and sep == pytest.approx(expected, abs=2.0)
    assert not in_view  # the intruder ends the turn abeam, outside the 55 deg half-field
    nmac, sep, in_view = causes.escape(_head_on(), t0, 30.0, omega)
    assert not nmac and in_view  # a 30 deg turn keeps the far intruder inside the image
    nmac, sep, _ = causes.escape(_head_on(), math.inf, 0.0, omega)
    assert nmac and sep == pytest.approx(0.0, abs=1.0)  # no escape: the collision


def test_a_late_start_cannot_avoid_and_an_early_one_can():
    # Closing at 40 m/s from 2000 m (collision at 50 s): 2 s before it no turn builds 152 m, 20 s before a turn does.
    assert causes.avoidable(_head_on(), 48.0, 0.343)[0] is False
    assert causes.avoidable(_head_on(), 30.0, 0.343)[0] is True
