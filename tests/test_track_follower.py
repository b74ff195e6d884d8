"""The JSBSim GA intruder flying a time-stamped track: the reference in closed form, the model choice by trim
envelope, the envelopes themselves, and the tracking error on a track that turns, climbs and slows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.errors import SAAStudyError
from study.world.aircraft import JSBSimAircraft
from study.world.geodesy import GeodeticOrigin
from study.world.track_follower import GA_ENVELOPES, TimedTrack, fly_track, select_model
from study.world.vehicle import AircraftInit

SEA_LEVEL = GeodeticOrigin(lat_rad=math.radians(47.0), lon_rad=math.radians(8.0), height_m=0.0, terrain_height_m=0.0)


def manoeuvring_track(speed0_m_s: float = 50.0, altitude_m: float = 300.0) -> TimedTrack:
    """0-20 s straight, 20-40 s right turn at 3 deg/s, 40-60 s climb at 3 m/s, 60-90 s slow down by 8 m/s."""
    t = np.arange(91.0)
    turn = np.where((t >= 20) & (t < 40), math.radians(3.0), 0.0)
    climb = np.where((t >= 40) & (t < 60), 3.0, 0.0)
    accel = np.where(t >= 60, -8.0 / 30.0, 0.0)
    speed = speed0_m_s + np.concatenate([[0.0], np.cumsum(accel[:-1])])
    heading = np.concatenate([[0.0], np.cumsum(turn[:-1])])
    horiz = np.sqrt(speed**2 - climb**2)
    pos = np.zeros((t.size, 3))
    pos[0, 2] = -altitude_m
    for k in range(t.size - 1):
        pos[k + 1] = pos[k] + [horiz[k] * math.cos(heading[k]), horiz[k] * math.sin(heading[k]), -climb[k]]
    return TimedTrack(t, pos)


def test_reference_in_closed_form():
    tr = TimedTrack(np.array([0.0, 1.0, 2.0]), np.array([[0.0, 0, -100], [10.0, 0, -100], [20.0, 10.0, -101]]))
    np.testing.assert_allclose(tr.position(0.5), [5.0, 0.0, -100.0])
    np.testing.assert_allclose(tr.position(1.5), [15.0, 5.0, -100.5])
    np.testing.assert_allclose(tr.position(3.0), [30.0, 20.0, -102.0])  # straight on past the end
    np.testing.assert_allclose(tr.velocity(1.2), [10.0, 10.0, -1.0])
    assert tr.course_rate_rad_s(0.3) == pytest.approx(math.pi / 4)
    init = tr.initial_condition("c172p")
    assert init.heading_rad == 0.0 and init.airspeed_m_s == pytest.approx(10.0)
    with pytest.raises(ValueError, match="increasing times"):
        TimedTrack(np.array([0.0, 0.0]), np.zeros((2, 3)))


def test_model_chosen_by_speed_class():
    assert select_model(26.0, 34.0) == "J3Cub"
    assert select_model(31.0, 55.0) == "c172p"
    assert select_model(60.0, 105.0) == "t6texan2"
    assert select_model(80.0, 140.0) == "t6texan2"  # beyond every envelope: the one covering most
    assert select_model(20.0, 30.0) == "J3Cub"


@pytest.mark.parametrize("model", list(GA_ENVELOPES))
def test_trim_envelopes(model):
    """Each model trims (controls inside their range) at both ends of its tabulated envelope and not 5 m/s past
    the fast end (300 m over sea-level ground, the studies' origin)."""
    ac = JSBSimAircraft(model, origin=SEA_LEVEL)
    lo, hi = GA_ENVELOPES[model]

    def trims(v):
        try:
            ac.reset(AircraftInit(model, (0.0, 0.0, -300.0), 0.0, 0.0, v))
        except SAAStudyError:
            return False
        t = ac.trim
        return 0.0 <= t.throttle_norm <= 1.0 and abs(t.elevator_norm) <= 1.0 and abs(t.pitch_trim_norm) <= 1.0

    assert trims(lo) and trims(hi)
    assert not trims(hi + 5.0)


def test_c172p_flies_a_manoeuvring_track():
    track = manoeuvring_track()
    t, p, model = fly_track(track, "c172p", aircraft=JSBSimAircraft("c172p", origin=SEA_LEVEL))
    ref = np.array([track.position(x) for x in t])
    err = p - ref
    keep = t >= 10.0
    horiz = np.hypot(err[keep, 0], err[keep, 1])
    vert = np.abs(err[keep, 2])
    assert np.sqrt(np.mean(horiz**2)) < 15.0
    assert horiz.max() < 35.0
    assert np.sqrt(np.mean(vert**2)) < 3.0
    assert vert.max() < 8.0
    # it did turn, climb and slow: heading change 60 deg, altitude +60 m, end speed ~42 m/s
    v_end = (p[-1] - p[-11]) / (t[-1] - t[-11])
    assert math.degrees(math.atan2(v_end[1], v_end[0])) == pytest.approx(60.0, abs=5.0)
    assert -p[-1, 2] - 300.0 == pytest.approx(60.0, abs=8.0)
    assert np.linalg.norm(v_end) == pytest.approx(42.0, abs=3.0)
