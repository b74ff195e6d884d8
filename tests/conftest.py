"""Shared test builders: the host's measured own state, and the scenario file most scenario tests start from.

Import them as ``from tests.conftest import own_state, HEAD_ON_SCENARIO``; ``write_toml`` is a fixture.
"""

from __future__ import annotations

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
