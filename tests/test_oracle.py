"""The oracle ceiling (saa_core.oracle): its CPA against closed-form geometry, its side, its gates, its telemetry
against finite differences, the engine handing truth to it alone, and a JSBSim head-on it resolves."""

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from saa_core.camera import PinholeCamera
from saa_core.conventions import bearing_from_body_xyz, body_xyz
from saa_core.oracle import WELL_CLEAR_M, OracleTurnRule, horizontal_cpa, true_bearing_and_rate
from saa_core.params import SAAParams
from saa_core.supervisor import Mode
from saa_core.types import TrueTraffic
from study.encounter.engine import Outcome, _Onboard, run_encounter
from study.encounter.logics import GuardedLogic
from study.encounter.metrics import NMAC_HORIZONTAL_M
from study.encounter.scenario import SCENARIO_DIR, load_scenario, scenario_from_mapping
from study.encounter.schema import Logic
from tests.conftest import own_state

P = SAAParams()
WAYPOINT = (5000.0, 0.0, -100.0)


def host(yaw_rad: float = 0.0, yaw_rate: float = 0.0, roll_rad: float = 0.0):
    return own_state(0.0, (0.0, 0.0, -100.0), (20.0, 0.0, 0.0), roll_rad, 0.0, yaw_rad, (0.0, 0.0, yaw_rate))


def brute_force_cpa(p, v):
    """Time and horizontal miss of the closest approach by sampling the straight lines every millisecond."""
    t = np.arange(0.0, 200.0, 1e-3)
    d = np.hypot(p[0] + v[0] * t, p[1] + v[1] * t)
    k = int(np.argmin(d))
    return t[k], d[k]


@pytest.mark.parametrize("offset_m", [-30.0, 0.0, 12.5, 100.0])
def test_head_on_cpa_is_the_closed_form(offset_m):
    # Host north at 20 m/s, intruder 1200 m ahead flying south at 25 m/s, offset east: CPA at D / 45 s, miss = offset.
    t_cpa, (m_n, m_e) = horizontal_cpa((1200.0, offset_m, -7.0), (-45.0, 0.0, 3.0))
    assert t_cpa == pytest.approx(1200.0 / 45.0, abs=1e-12)
    assert (m_n, m_e) == pytest.approx((0.0, offset_m), abs=1e-9)


def test_crossing_cpa_matches_a_brute_force_search():
    p, v = (900.0, -700.0, 0.0), (-18.0, 22.0, 0.0)
    t_cpa, miss = horizontal_cpa(p, v)
    t_ref, d_ref = brute_force_cpa(p, v)
    assert t_cpa == pytest.approx(t_ref, abs=1e-3)
    assert math.hypot(*miss) == pytest.approx(d_ref, abs=0.05)
    assert horizontal_cpa((100.0, 50.0, 0.0), (0.0, 0.0, -5.0)) == (0.0, (100.0, 50.0))  # no horizontal motion


@pytest.mark.parametrize(("offset_m", "sign"), [(50.0, -1.0), (-50.0, 1.0), (0.0, 1.0)])
def test_turns_to_the_side_that_grows_the_miss(offset_m, sign):
    # Intruder passing on the right (offset east, host heading north) -> turn left; on the left or dead on -> right.
    logic = OracleTurnRule(P, PinholeCamera())
    truth = TrueTraffic((800.0, offset_m, 0.0), (-40.0, 0.0, 0.0))
    cmd = logic.step(0.0, None, host(), WAYPOINT, truth=truth)
    assert cmd.mode is Mode.AVOID and cmd.active
    assert cmd.yaw_rate_rad_s == sign * P.yaw_rate_limit_rad_s and cmd.pitch_rate_rad_s == 0.0
    # Independently: the host's velocity (20 m/s north) rotated 5 deg that way, the predicted miss grows.
    turned = math.radians(5.0) * sign
    v_host = (20.0 * math.cos(turned), 20.0 * math.sin(turned))
    v_rel = (-20.0 - v_host[0], 0.0 - v_host[1], 0.0)
    assert math.hypot(*horizontal_cpa(truth.relative_position_ned_m, v_rel)[1]) > abs(offset_m) + 10.0


def test_the_side_is_relative_to_the_heading_and_kept_for_the_encounter():
    logic = OracleTurnRule(P, PinholeCamera())
    # Host heading east (yaw 90 deg): an intruder ahead, offset north, passes on its left -> turn right.
    east = TrueTraffic((40.0, 800.0, 0.0), (0.0, -40.0, 0.0))
    assert logic.step(0.0, None, host(math.pi / 2), WAYPOINT, truth=east).yaw_rate_rad_s > 0.0
    # The miss vector flips to the other side: the turn keeps its side (decided once per encounter).
    flipped = TrueTraffic((-40.0, 800.0, 0.0), (0.0, -40.0, 0.0))
    assert logic.step(0.1, None, host(math.pi / 2), WAYPOINT, truth=flipped).yaw_rate_rad_s > 0.0


@pytest.mark.parametrize(
    ("truth", "why"),
    [
        (TrueTraffic((2000.0, 0.0, 0.0), (-40.0, 0.0, 0.0)), "CPA in 50 s, beyond the 40-s horizon"),
        (TrueTraffic((-400.0, 0.0, 0.0), (-40.0, 0.0, 0.0)), "CPA in the past (diverging)"),
        (TrueTraffic((800.0, WELL_CLEAR_M + 1.0, 0.0), (-40.0, 0.0, 0.0)), "miss just outside the well-clear"),
        (TrueTraffic((800.0, 20.0, 0.0), (0.0, 0.0, 0.0)), "no relative motion"),
    ],
)
def test_no_threat_is_monitor_and_inactive(truth, why):
    cmd = OracleTurnRule(P, PinholeCamera()).step(0.0, None, host(), WAYPOINT, truth=truth)
    assert cmd.mode is Mode.MONITOR and not cmd.active and cmd.yaw_rate_rad_s == 0.0, why


def test_parameters_move_the_gates():
    truth = TrueTraffic((2000.0, 0.0, 0.0), (-40.0, 0.0, 0.0))  # CPA in 50 s, miss 0
    assert OracleTurnRule(P, PinholeCamera(), horizon_s=60.0).step(0.0, None, host(), WAYPOINT, truth=truth).active
    near = TrueTraffic((800.0, 300.0, 0.0), (-40.0, 0.0, 0.0))
    assert (
        not OracleTurnRule(P, PinholeCamera(), well_clear_m=250.0).step(0.0, None, host(), WAYPOINT, truth=near).active
    )
    with pytest.raises(ValueError, match="horizon_s"):
        OracleTurnRule(P, PinholeCamera(), horizon_s=0.0)


def test_without_truth_it_idles_and_bad_truth_is_refused():
    logic = OracleTurnRule(P, PinholeCamera())
    cmd = logic.step(0.0, None, host(), WAYPOINT)
    assert cmd.mode is Mode.IDLE and not cmd.active and np.all(np.isnan(cmd.q))
    with pytest.raises(ValueError, match="truth"):
        logic.step(0.0, None, host(), WAYPOINT, truth=TrueTraffic((800.0, math.nan, 0.0), (-40.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="truth"):
        logic.step(0.0, None, host(), WAYPOINT, truth=((800.0, 0.0, 0.0), (-40.0, 0.0, 0.0)))


def test_true_bearing_rate_matches_a_finite_difference():
    # Host rolled and pitched, its heading turning at psi_dot; intruder crossing and climbing. The body rates of a
    # pure Euler yaw rate: p = -psi_dot sin(theta), q = psi_dot sin(phi) cos(theta), r = psi_dot cos(phi) cos(theta).
    p, v, phi, theta, psi, psi_dot, dt = (
        np.array([600.0, -250.0, -30.0]),
        np.array([-30.0, 15.0, -2.0]),
        0.3,
        0.1,
        0.4,
        0.2,
        1e-4,
    )
    rates = (
        -psi_dot * math.sin(theta),
        psi_dot * math.sin(phi) * math.cos(theta),
        psi_dot * math.cos(phi) * math.cos(theta),
    )

    def at(t):
        return own_state(t, (0.0, 0.0, -100.0), (20.0, 0.0, 0.0), phi, theta, psi + psi_dot * t, rates)

    def bearing(t):  # the camera geometry's bearing of the straight-line intruder at t
        o = at(t)
        return bearing_from_body_xyz(*body_xyz(o, o.position_ned_m + p + v * t))

    q, q_dot = true_bearing_and_rate(TrueTraffic(tuple(p), tuple(v)), at(0.0))
    assert q == pytest.approx(bearing(0.0), abs=1e-12)
    fd = (np.array(bearing(dt)) - np.array(bearing(-dt))) / (2 * dt)
    assert q_dot == pytest.approx(tuple(fd), rel=1e-5, abs=1e-9)


def test_the_engine_hands_truth_to_the_oracle_alone():
    scenario = load_scenario("paper-1-head-on")
    assert not _Onboard(scenario, P.dt_s).needs_truth  # the envelope's call is unchanged
    assert _Onboard(dataclasses.replace(scenario, logic=Logic.ORACLE_TURN), P.dt_s).needs_truth
    seen = []

    class Plugin:
        needs_truth = True

        def step(self, t_s, bearing, own, waypoint_ned_m, range_m=None, truth=None):
            seen.append(truth)

    GuardedLogic("plugin", Plugin()).step(0.0, None, host(), WAYPOINT, truth="t")
    assert seen == ["t"] and GuardedLogic("plugin", Plugin()).needs_truth


def test_a_scenario_file_names_it():
    data = tomllib.loads((SCENARIO_DIR / "paper-1-head-on.toml").read_text())
    data.setdefault("saa", {})["logic"] = "oracle_turn"
    assert scenario_from_mapping(data).logic is Logic.ORACLE_TURN


def test_jsbsim_head_on_the_oracle_keeps_clear_where_unequipped_collides():
    scenario = dataclasses.replace(load_scenario("paper-1-head-on"), logic=Logic.ORACLE_TURN)
    assert scenario.dynamics == "jsbsim"
    off = run_encounter(scenario, saa_enabled=False)
    on = run_encounter(scenario, saa_enabled=True)
    # Measured: unequipped 0.02 m (NMAC), oracle 408 m. The oracle turns at the yaw limit from the first frame of a
    # ~960-m head-on, so it clears the NMAC cylinder by a wide margin.
    assert off.outcome is Outcome.NMAC and off.metrics["min_separation_m"] < 10.0
    assert on.outcome is Outcome.COMPLETED and not on.metrics["nmac"]
    assert on.metrics["min_separation_m"] > 2.0 * NMAC_HORIZONTAL_M
    log = on.log
    assert log.saa_active.any() and not log.saa_active[-1]  # it avoided, then handed back to the path follower
    climb = np.ptp(log.host_position_ned_m[log.saa_active, 2])
    assert climb < 15.0  # pitch rate 0: the altitude holds through the turn (a banked turn sinks a little)
