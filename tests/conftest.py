"""Shared test builders: the host's measured own state, the scenario file most scenario tests start from, and the
one definition of "bit-identical" (values, metrics, logs, whole flights) for every test that claims it.

Import them as ``from tests.conftest import own_state, HEAD_ON_SCENARIO, assert_same_flight``; ``write_toml`` is a
fixture.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from saa_core.types import OwnState


def own_state(
    t_s: float = 0.0,
    position_ned_m=(0.0, 0.0, 0.0),
    velocity_body_m_s=(20.0, 0.0, 0.0),
    roll_rad: float = 0.0,
    pitch_rad: float = 0.0,
    yaw_rad: float = 0.0,
    body_rates_rad_s=(0.0, 0.0, 0.0),
) -> OwnState:
    """The host's own state as ``saa_core`` receives it (defaults: at the origin, 20 m/s forward, level, still)."""
    return OwnState(
        t_s=t_s,
        position_ned_m=np.array(position_ned_m, dtype=float),
        velocity_body_m_s=np.array(velocity_body_m_s, dtype=float),
        roll_rad=roll_rad,
        pitch_rad=pitch_rad,
        yaw_rad=yaw_rad,
        body_rates_rad_s=np.array(body_rates_rad_s, dtype=float),
    )


# A minimal valid scenario file: head-on at 300 m, 1000 m apart at 20 m/s each (collision at 25 s), kinematic.
HEAD_ON_SCENARIO = """
[scenario]
name = "t"
duration_s = 30.0
dynamics = "kinematic"

[host]
aircraft = "host_uav"
north_m = 0.0
east_m = 0.0
altitude_m = 300.0
heading_deg = 0.0
flight_path_deg = 0.0
airspeed_m_s = 20.0

[intruder]
aircraft = "host_uav"
north_m = 1000.0
east_m = 0.0
altitude_m = 300.0
heading_deg = 180.0
flight_path_deg = 0.0
airspeed_m_s = 20.0
span_m = 2.9
"""


@pytest.fixture
def write_toml(tmp_path: Path):
    """``write_toml(text, name="case.toml")`` writes a file under the test's temporary directory, returns its path."""

    def write(text: str, name: str = "case.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


# --- bit identity ---------------------------------------------------------------------------------------------------
def same_bits(a, b) -> bool:
    """Bit-identical: floats by their IEEE bits (``float.hex``; -0.0 is not 0.0, NaN equals NaN), numeric arrays by
    dtype, shape and bytes, object arrays, mappings and sequences element by element, anything else by type and ==."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape):
            return False
        if a.dtype == object:  # text signals: the bytes would be pointers
            return all(same_bits(x, y) for x, y in zip(a.ravel().tolist(), b.ravel().tolist(), strict=True))
        return a.tobytes() == b.tobytes()
    if isinstance(a, float) and isinstance(b, float):
        return type(a) is type(b) and (a.hex() == b.hex() or (math.isnan(a) and math.isnan(b)))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(same_bits(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(same_bits(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def moved_values(a: Mapping, b: Mapping) -> list[str]:
    """The keys of ``a`` or ``b`` whose values are not bit-identical (a key missing on one side counts)."""
    return sorted(k for k in a.keys() | b.keys() if k not in a or k not in b or not same_bits(a[k], b[k]))


def log_signals(log) -> dict:
    """Every field of an encounter log (``study.encounter.log.EncounterLog``) by name."""
    return {f.name: getattr(log, f.name) for f in dataclasses.fields(log)}


def assert_same_flight(a, b, what: str = "flight") -> None:
    """Two ``EncounterResult`` s flew bit-identically: every log signal, every metric and the outcome."""
    moved = moved_values(log_signals(a.log), log_signals(b.log))
    moved += [f"metrics.{k}" for k in moved_values(a.metrics.as_dict(), b.metrics.as_dict())]
    assert a.outcome is b.outcome and not moved, f"{what}: not bit-identical: {moved or 'outcome'}"
