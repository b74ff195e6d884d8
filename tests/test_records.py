"""The per-frame records built without their dataclass __init__ (saa_core.types.frozen_record) equal the ones built
with it, stay frozen, and a command with a field Command does not have is refused as before."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.params import SAAParams
from saa_core.supervisor import Command, IntruderTrack, Mode
from saa_core.types import Bearing, OwnState, floats, frozen_record, replaced
from study.world.flight.state import AircraftState


def _values(cls):
    rng = np.random.default_rng(3)
    out = {}
    for f in dataclasses.fields(cls):
        if f.type in ("float", float):
            out[f.name] = float(rng.normal())
        elif f.type in ("int", float):
            out[f.name] = int(rng.integers(0, 9))
        elif f.type in ("bool", bool):
            out[f.name] = bool(rng.integers(0, 2))
        elif f.type in ("Mode",):
            out[f.name] = Mode.AVOID
        else:
            out[f.name] = rng.normal(size=3)
    return out


@pytest.mark.parametrize("cls", [AircraftState, OwnState, Bearing, Command])
def test_frozen_record_equals_the_init_built_record_and_stays_frozen(cls):
    values = _values(cls)
    fast, slow = frozen_record(cls, values), cls(**values)
    assert repr(fast) == repr(slow)
    assert all(np.array_equal(getattr(fast, n), getattr(slow, n)) for n in values)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.t_s = 0.0


def test_own_state_of_an_aircraft_state_carries_every_field():
    st = frozen_record(AircraftState, _values(AircraftState))
    own = st.own_state()
    for f in dataclasses.fields(OwnState):
        assert getattr(own, f.name) is getattr(st, f.name)


def test_an_inactive_command_has_every_field_and_an_unknown_one_is_refused():
    track = IntruderTrack(SAAParams(), PinholeCamera())
    nan2 = np.full(2, np.nan)
    expected = Command(
        t_s=1.0,
        mode=Mode.IDLE,
        active=False,
        pitch_rate_rad_s=0.0,
        yaw_rate_rad_s=0.0,
        saturated=False,
        radius_rad=np.nan,
        a_rad=np.nan,
        b_rad=np.nan,
        ellipse_active=False,
        q=nan2,
        q_dot=nan2,
        q_n=nan2,
        e=nan2,
        de_dt_hat=nan2,
        q_d=nan2,
        forward_in_envelope=False,
        consecutive_misses=0,
        n_dropped=0,
        n_gated=0,
    )
    assert repr(track.command(1.0, Mode.IDLE)) == repr(expected)
    with pytest.raises(TypeError, match="no field"):
        track.command(1.0, Mode.IDLE, telemetry={"radius": 0.3})  # a typo of radius_rad: Command refused it too


def test_replaced_equals_dataclasses_replace_and_leaves_the_record_alone():
    values = _values(Command)
    cmd = frozen_record(Command, values)
    changes = dict(mode=Mode.RETURN, active=True, pitch_rate_rad_s=0.25, returning_after_loss=True)
    fast, slow = replaced(cmd, **changes), dataclasses.replace(cmd, **changes)
    assert repr(fast) == repr(slow)
    assert type(fast) is Command and fast.pitch_rate_rad_s == 0.25
    assert repr(cmd) == repr(frozen_record(Command, values))  # the original is unchanged
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.active = False


@pytest.mark.parametrize(
    "value",
    [
        np.array([0.1, -2.5e-300, 7.0]),  # the per-frame case: a float64 vector, read as a list
        np.array([1, 2, 3]),  # integers become floats
        np.array([0.1, 0.2, 0.3], dtype=np.float32),
        np.arange(6.0)[::2],  # a strided view
        (0.1, np.float64(0.2), 3),
        [np.nan, np.inf, -0.0],
    ],
)
def test_floats_gives_the_python_floats_of_each_entry_bit_for_bit(value):
    out = floats(value)
    expected = [float(x) for x in value]
    assert all(type(x) is float for x in out)
    assert [x.hex() for x in out] == [x.hex() for x in expected]  # hex: bit-exact, NaN and -0.0 included
