import math

import numpy as np
import pytest

from study.world.flight.guidance import PathFollower, StraightPath, WaypointPath
from study.world.flight.kinematic import KinematicAircraft
from study.world.flight.vehicle import AircraftInit

NORTH = StraightPath((0.0, 0.0, -100.0), course_rad=0.0)


def fly(follower: PathFollower, init: AircraftInit, duration_s: float, dt: float = 0.1):
    ac = KinematicAircraft(init, "host")
    t, xt, pos = [], [], []
    for k in range(int(round(duration_s / dt)) + 1):
        s = ac.state()
        t.append(k * dt)
        xt.append(follower.cross_track_m(s.position_ned_m))
        pos.append(s.position_ned_m)
        ac.command_rates(*follower.command(s))
        ac.advance(dt)
    return np.array(t), np.array(xt), np.array(pos)


def test_on_path_and_aligned_gives_zero_rates():
    state = KinematicAircraft(AircraftInit("k", (50.0, 0.0, -100.0), 0.0, 0.0, 20.0), "h").state()
    assert PathFollower(NORTH).command(state) == pytest.approx((0.0, 0.0), abs=1e-12)


def test_offsets_produce_corrective_rates_of_the_right_sign():
    # 30 m right of the path (east) and 20 m low: turn left (r < 0), pitch up (q > 0).
    state = KinematicAircraft(AircraftInit("k", (0.0, 30.0, -80.0), 0.0, 0.0, 20.0), "h").state()
    q, r = PathFollower(NORTH).command(state)
    assert r < 0.0 and q > 0.0


def test_small_offset_recovers_like_the_critically_damped_linear_model():
    # y'' + k y' + (k / T) y = 0 with k = 0.5 1/s, T = 8 s is critically damped with a double root -k/2:
    # from rest at y0, y(t) = y0 (1 + k t / 2) exp(-k t / 2).
    follower = PathFollower(NORTH)
    y0 = 10.0
    t, xt, _ = fly(follower, AircraftInit("k", (0.0, y0, -100.0), 0.0, 0.0, 20.0), 40.0)
    k = follower.course_gain_1_s
    expected = y0 * (1 + k * t / 2) * np.exp(-k * t / 2)
    # The law's heading loop acts on the sampled state at 10 Hz and on atan(y / L): allow 0.5 m (5 % of y0).
    assert np.max(np.abs(xt - expected)) < 0.5
    assert xt[-1] < 0.05


def test_large_offset_is_rejoined_with_saturated_rates():
    follower = PathFollower(NORTH)
    t, xt, _ = fly(follower, AircraftInit("k", (0.0, 300.0, -150.0), math.radians(60.0), 0.0, 20.0), 120.0)
    assert xt[-1] < 1.0
    assert np.all(np.isfinite(xt))


def test_return_waypoint_is_ahead_on_the_path():
    follower = PathFollower(NORTH, return_lookahead_m=300.0)
    np.testing.assert_allclose(follower.return_waypoint(np.array([120.0, 40.0, -90.0])), [420.0, 0.0, -100.0])


def test_waypoint_polyline_is_followed_round_the_corner():
    path = WaypointPath([(0.0, 0.0, -100.0), (600.0, 0.0, -100.0), (600.0, 600.0, -120.0)])
    follower = PathFollower(path)
    _, xt, pos = fly(follower, AircraftInit("k", (0.0, 0.0, -100.0), 0.0, 0.0, 20.0), 60.0)
    # 1200 m of path at 20 m/s: after 60 s the host is on the second leg, heading east, near the path.
    assert pos[-1][1] > 400.0 and abs(pos[-1][0] - 600.0) < 5.0
    assert xt[-1] < 2.0
    # The corner is cut by at most the look-ahead geometry (L = 160 m, a 90 deg turn): ~ L (1 - 1/sqrt 2) ~ 47 m.
    assert np.max(xt) < 60.0


def test_bad_inputs_raise_naming_the_field():
    with pytest.raises(ValueError, match="lookahead_s"):
        PathFollower(NORTH, lookahead_s=0.0)
    with pytest.raises(ValueError, match="points_ned_m"):
        WaypointPath([(0.0, 0.0, 0.0)])
    with pytest.raises(ValueError, match="position_ned_m"):
        NORTH.project([np.nan, 0.0, 0.0])


def test_along_m_is_the_projections_arc_length():
    rng = np.random.default_rng(5)
    line = StraightPath((10.0, -5.0, -100.0), 0.7, 0.05)
    polyline = WaypointPath(np.array([[0.0, 0.0, -100.0], [300.0, 0.0, -100.0], [300.0, 400.0, -120.0]]))
    for path in (line, polyline):
        for p in rng.uniform(-500.0, 500.0, size=(40, 3)):
            assert path.along_m(p) == path.project(p)[0]
    assert line.along_m(
        (
            10.0 + math.cos(0.7) * math.cos(0.05) * 50.0,
            -5.0 + math.sin(0.7) * math.cos(0.05) * 50.0,
            -100.0 - math.sin(0.05) * 50.0,
        )
    ) == pytest.approx(50.0, abs=1e-9)
