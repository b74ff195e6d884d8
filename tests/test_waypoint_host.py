"""A host that flies a waypoint path ([host] waypoints_ned_m): segment switching where the carrot passes the corner,
the cross-track error after the corner settling as the critically damped carrot law does, the path-deviation metric
measured from the polyline, and the in-JSBSim line guidance flying each segment."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from study.encounter.engine import run_encounter
from study.encounter.scenario import ScenarioError, scenario_from_mapping
from study.world.flight.guidance import RouteFollower, WaypointPath
from tests.conftest import HEAD_ON_SCENARIO

CORNER_N_M = 500.0
WAYPOINTS = [[CORNER_N_M, 0.0, -300.0], [CORNER_N_M, 1500.0, -300.0]]  # north 500 m, then east 1500 m
LOOKAHEAD_M = 20.0 * 8.0  # PathFollower: V * lookahead_s (8 s) at 20 m/s


def scenario(dynamics="kinematic", turn_mode=None, waypoints=WAYPOINTS):
    d = tomllib.loads(HEAD_ON_SCENARIO)
    d["scenario"].update(duration_s=75.0, dynamics=dynamics)
    d["intruder"].update(north_m=-5000.0, east_m=-5000.0, heading_deg=225.0)  # far away, flying away
    d["host"]["waypoints_ned_m"] = waypoints
    d["saa"] = {"enabled": False}
    if turn_mode:
        d["autopilot"] = {"turn_mode": turn_mode}
    return scenario_from_mapping(d, "wp.toml")


def first_turn(log, threshold_rad_s: float = 1e-9) -> int:
    """The first frame the host is commanded to yaw (JSBSim: more than the path law's small trims)."""
    return int(np.flatnonzero(np.abs(log.command_rad_s[:, 1]) > threshold_rad_s)[0])


def polyline_distance_m(p: np.ndarray) -> np.ndarray:
    """Closed form for this L-shaped path: the distance to the north leg (east = 0 up to the corner, extended back)
    or to the east leg (north = CORNER_N_M from the corner on, extended beyond its end), whichever is nearer."""
    north, east, down = p[:, 0], p[:, 1], p[:, 2] + 300.0
    to_north_leg = np.hypot(east, np.maximum(north - CORNER_N_M, 0.0))
    to_east_leg = np.hypot(north - CORNER_N_M, np.minimum(east, 0.0))
    return np.hypot(np.minimum(to_north_leg, to_east_leg), down)


def test_kinematic_host_switches_where_the_carrot_passes_the_corner_and_settles():
    res = run_encounter(scenario())
    log = res.log
    k = first_turn(log)
    # flying straight north until the along-track distance to the corner is the look-ahead L: north = 1000 - L
    assert np.all(log.host_position_ned_m[:k, 1] == 0.0)
    assert CORNER_N_M - LOOKAHEAD_M <= log.host_position_ned_m[k, 0] < CORNER_N_M - LOOKAHEAD_M + 20.0 * 0.1
    # after the switch the cross-track error from the east leg decays without crossing it (critically damped
    # carrot law, docs/autopilot.md): the linear mode from L is L (1 + t/4) exp(-t/4) = 0.08 m at 40 s
    t, north = log.t_s, log.host_position_ned_m[:, 0]
    after = t >= t[k]
    assert np.max(north[after] - CORNER_N_M) < 0.01
    settled = t >= t[k] + 40.0
    assert np.max(np.abs(north[settled] - CORNER_N_M)) < 0.5
    assert log.host_position_ned_m[-1, 1] > 900.0  # it went east
    # the stored deviation metric is measured from the polyline (the closed form above), not the first leg
    assert res.metrics.max_path_deviation_m == pytest.approx(
        np.max(polyline_distance_m(log.host_position_ned_m)), abs=1e-9
    )


def test_route_follower_switches_by_along_track_distance_only():
    route = RouteFollower(WaypointPath([[0.0, 0.0, -300.0], *WAYPOINTS]))
    assert route.switch_distance_m(20.0) == LOOKAHEAD_M and route.switch_distance_m(2.0) == 50.0
    assert route.to_go_m([200.0, 30.0, -300.0]) == pytest.approx(300.0)  # sideways offset does not count
    assert route.to_go_m([200.0, 0.0, -300.0], k=1) == pytest.approx(1500.0)


def test_jsbsim_host_flies_each_segment_with_the_line_guidance():
    res = run_encounter(scenario("jsbsim", "bank"))
    log = res.log
    k = first_turn(log, 0.05)
    assert CORNER_N_M - LOOKAHEAD_M <= log.host_position_ned_m[k, 0] < CORNER_N_M - LOOKAHEAD_M + 2.5
    settled = log.t_s >= log.t_s[k] + 50.0
    assert np.max(np.abs(log.host_position_ned_m[settled, 0] - CORNER_N_M)) < 1.0
    assert np.max(np.abs(log.host_position_ned_m[settled, 2] + 300.0)) < 2.0


@pytest.mark.parametrize(
    ("waypoints", "match"),
    [
        ([[0.0, 0.0, -300.0]], r"waypoints_ned_m\[0\] = \[0.0, 0.0, -300.0\] is within 1 m of the point before it"),
        ([[500.0, 0.0, -300.0], [500.0, 0.5, -300.0]], r"waypoints_ned_m\[1\] .* within 1 m of the point before it"),
        ([[100.0, 0.0]], r"waypoints_ned_m\[0\] = \[100.0, 0.0\]; allowed \[north_m, east_m, down_m\]"),
        ([[100.0, 0.0, -10.0]], r"waypoints_ned_m\[0\] down_m = -10.0 is out of range; allowed -6000 .. -30"),
        ([[100.0, 0.0, math.nan]], r"waypoints_ned_m\[0\] down_m = nan is out of range; allowed -100000 .. 100000"),
        ([[100.0, 1e6, -300.0]], r"waypoints_ned_m\[0\] east_m = 1000000.0 is out of range; allowed -100000 .. 100000"),
        ([[100.0, True, -300.0]], r"waypoints_ned_m\[0\] east_m must be a number"),
        ("north", "waypoints_ned_m must be a list of"),
    ],
)
def test_bad_waypoints_get_one_line_errors(waypoints, match):
    with pytest.raises(ScenarioError, match=match) as err:
        scenario(waypoints=waypoints)
    assert "\n" not in str(err.value) and str(err.value).startswith("wp.toml: [host]: waypoints_ned_m")


def test_a_misspelt_waypoints_field_is_refused_naming_the_schema_field():
    d = tomllib.loads(HEAD_ON_SCENARIO)
    d["host"]["waypoint_ned_m"] = WAYPOINTS
    with pytest.raises(
        ScenarioError,
        match=r"^wp.toml: \[host\]: unknown field\(s\) waypoint_ned_m; allowed: .*"
        r"airspeed_m_s, waypoints_ned_m$",
    ):
        scenario_from_mapping(d, "wp.toml")
