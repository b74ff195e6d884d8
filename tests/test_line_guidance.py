"""The straight-line guidance in JSBSim (aircraft/host_uav/Systems/line_guidance.xml) against the Python law."""

import math

import numpy as np
import pytest

from study.encounter.intruder import air_mass_state
from study.world.flight import properties as P
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.geodesy import GeodeticOrigin
from study.world.flight.guidance import PathFollower, StraightPath
from study.world.flight.vehicle import AircraftInit

ORIGIN = GeodeticOrigin(lat_rad=math.radians(47.0), lon_rad=math.radians(8.0), height_m=0.0, terrain_height_m=0.0)
INIT = AircraftInit("host_uav", (0.0, 0.0, -500.0), 0.0, 0.0, 20.0)


def _host(wind=(0.0, 0.0, 0.0)) -> JSBSimAircraft:
    ac = JSBSimAircraft("host_uav", origin=ORIGIN, name="host")
    ac.reset(INIT, wind_ned_m_s=wind)
    return ac


@pytest.mark.parametrize("wind", [(0.0, 0.0, 0.0), (3.0, -2.0, 0.0)])
def test_xml_law_equals_python_law_on_the_same_states(wind):
    # A line 80 m to the right, 20 m up, 17 deg off the heading, climbing: the yaw command saturates at first, the
    # pitch command does not; the wind moves the air-mass position and velocity the law sees.
    ac = _host(wind)
    assert ac.guidance is not None
    follower = PathFollower(StraightPath((0.0, 80.0, -520.0), 0.3, 0.02))
    w = np.asarray(wind)
    state = ac.state()
    flown, python = [], []
    for k in range(300):
        state_air = air_mass_state(state, w, k * 0.1)
        flown.append(ac.follow_path(follower, state_air, wind, 0.1))
        python.append(follower.command(state_air))
        state = ac.advance(0.1)
    flown, python = np.array(flown), np.array(python)
    assert np.max(np.abs(flown[:, 1])) == pytest.approx(0.35)  # the saturated stretch is in the comparison
    assert np.max(np.abs(flown - python)) < 1e-12
    # and it does fly the line: within 5 m of it after 30 s (from 80 m off)
    assert abs(follower.cross_track_m(air_mass_state(state, w, 30.0).position_ned_m)) < 5.0


def test_xml_line_hold_flies_the_python_line_hold_trajectory():
    def fly(xml: bool) -> np.ndarray:
        ac = _host()
        if not xml:
            ac.guidance = None  # the 10 Hz Python RateLineHold
        ac.hold_line(heading_rad=0.2, altitude_m=510.0, airspeed_m_s=21.0, through_ned_m=(0.0, 40.0, -510.0))
        return np.array([ac.advance(0.1).position_ned_m for _ in range(200)])

    xml, python = fly(True), fly(False)
    assert np.max(np.abs(xml - python)) < 1e-6  # 20 s of flight, metres
    assert np.ptp(xml[:, 1]) > 30.0  # it manoeuvred onto the line


def test_saa_command_switches_the_xml_law_off_and_back_on():
    ac = _host()
    follower = PathFollower(StraightPath((0.0, 80.0, -500.0), 0.0))
    state = ac.state()
    ac.follow_path(follower, state)
    ac.advance(0.1)
    ac.command_rates(0.1, -0.2)  # the SAA takes over: JSBSim must not overwrite these
    assert ac.advance(0.1) is not None
    assert (ac.io.read(P.AP_PITCH_RATE_CMD), ac.io.read(P.AP_YAW_RATE_CMD)) == (0.1, -0.2)
    state = ac.advance(0.1)
    assert ac.follow_path(follower, state) == follower.command(state)  # back on: this frame computed in Python
