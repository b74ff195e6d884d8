"""Every registered avoidance logic (and the worked plug-in example, examples/saa-example-logic) against the
template of saa_core.logic, and the baselines' behaviour."""

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from saa_core.baselines import ConstantBearingRule, FixedTurnRule, envelope_trigger_time_s
from saa_core.camera import PinholeCamera
from saa_core.conventions import bearing_from_body, rotation_body_from_ned
from saa_core.logic import LOGIC_NAMES, AvoidanceLogic, make_logic
from saa_core.oracle import OracleTurnRule
from saa_core.params import SAAParams
from saa_core.supervisor import Command, Mode, Supervisor
from saa_core.types import Bearing, OwnState, TrueTraffic
from tests.conftest import own_state

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "saa-example-logic"))
from saa_example_logic import TurnAwayLogic  # noqa: E402  (the example is not installed in the test venv)

# The shipped logics by name, and the example plug-in by its class (make_logic takes either).
ALL_LOGICS = pytest.mark.parametrize("name", [*LOGIC_NAMES, TurnAwayLogic], ids=[*LOGIC_NAMES, "plugin:TurnAwayLogic"])
# The rules that keep a camera track (all but the oracle ceiling, which is handed the truth and never loses it).
CAMERA_NAMES = [n for n in LOGIC_NAMES if not getattr(make_logic(n, SAAParams(), PinholeCamera()), "needs_truth", 0)]
CAMERA_LOGICS = pytest.mark.parametrize(
    "name", [*CAMERA_NAMES, TurnAwayLogic], ids=[*CAMERA_NAMES, "plugin:TurnAwayLogic"]
)

P = SAAParams()
CAMERA = PinholeCamera()
WAYPOINT = np.array([5000.0, 0.0, -100.0])
DT = P.dt_s
V = 20.0


def own(t: float, yaw_rate: float = 0.0, yaw: float = 0.0, pitch: float = 0.0) -> OwnState:
    return own_state(t, (V * t, 0.0, -100.0), (V, 0.0, 0.0), 0.0, pitch, yaw, (0.0, 0.0, yaw_rate))


# A logic that needs truth (the oracle) is told of an intruder: clear of the well-clear, or head-on 50 m off.
CLEAR = TrueTraffic((2000.0, 1500.0, 0.0), (-40.0, 0.0, 0.0))  # CPA in 50 s, beyond the 40-s horizon
HEAD_ON = TrueTraffic((800.0, 50.0, 0.0), (-40.0, 0.0, 0.0))  # CPA in 20 s, 50 m to the right


def truth_for(logic, threat: bool) -> dict:
    """The ``truth`` keyword for a logic that declares it needs it; nothing for every other logic."""
    return {"truth": HEAD_ON if threat else CLEAR} if getattr(logic, "needs_truth", False) else {}


def fly_track(logic, azimuths, elevation=0.0, yaw_rate=0.0):
    """Feed one bearing per frame (None entries = no detection); returns the commands."""
    out = []
    for k, az in enumerate(azimuths):
        t = k * DT
        b = None if az is None else Bearing(t, float(az), elevation)
        out.append(logic.step(t, b, own(t, yaw_rate), WAYPOINT, **truth_for(logic, True)))
    return out


def assert_meets_template(cmd: Command, t: float) -> None:
    assert isinstance(cmd, Command) and cmd.t_s == t
    for field in dataclasses.fields(Command):
        assert hasattr(cmd, field.name)
    assert isinstance(cmd.mode, Mode)
    assert math.isfinite(cmd.pitch_rate_rad_s) and math.isfinite(cmd.yaw_rate_rad_s)
    assert abs(cmd.pitch_rate_rad_s) <= P.pitch_rate_limit_rad_s
    assert abs(cmd.yaw_rate_rad_s) <= P.yaw_rate_limit_rad_s
    assert cmd.active == (cmd.mode in (Mode.AVOID, Mode.RETURN))
    if not cmd.active:
        assert cmd.pitch_rate_rad_s == 0.0 and cmd.yaw_rate_rad_s == 0.0 and not cmd.saturated
    for vec in (cmd.q, cmd.q_dot, cmd.q_n, cmd.e, cmd.de_dt_hat, cmd.q_d):
        assert np.shape(vec) == (2,)
    if cmd.returning_after_loss:  # a manoeuvre after the SAA ended (saa_core.readings): no track need exist
        assert cmd.mode is Mode.RETURN and cmd.active
    elif cmd.mode is Mode.IDLE:
        assert np.all(np.isnan(cmd.q)) and np.all(np.isnan(cmd.q_dot))
    else:
        assert np.all(np.isfinite(cmd.q)) and np.all(np.isfinite(cmd.q_dot))
    assert cmd.consecutive_misses >= 0 and cmd.n_dropped >= 0 and cmd.n_gated >= 0


def test_registry_names_and_types():
    assert LOGIC_NAMES[:3] == ("envelope", "fixed_turn", "constant_bearing")
    assert set(LOGIC_NAMES[3:]) == {
        "oracle_turn",
        "envelope_memory",
        "envelope_wait",
        "envelope_hysteresis",
        "envelope_horizontal",
        "envelope_combined",
        "envelope_looming",
    }
    assert isinstance(make_logic("envelope", P, CAMERA), Supervisor)
    assert isinstance(make_logic("fixed_turn", P, CAMERA), FixedTurnRule)
    assert isinstance(make_logic("constant_bearing", P, CAMERA), ConstantBearingRule)
    assert isinstance(make_logic("oracle_turn", P, CAMERA), OracleTurnRule)
    with pytest.raises(ValueError, match="known: envelope, fixed_turn, constant_bearing, envelope_memory"):
        make_logic("potential_field", P, CAMERA)


@ALL_LOGICS
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_logic_meets_the_template_on_hostile_inputs(name, seed):
    # A noisy, drifting track with NaN, None, out-of-view and gated detections, the host turning and pitching.
    rng = np.random.default_rng(seed)
    logic = make_logic(name, P, CAMERA)
    assert isinstance(logic, AvoidanceLogic)
    n_nan = 0
    modes = set()
    for k in range(400):
        t = k * DT
        phase = (k // 60) % 4
        az = 0.05 * math.sin(0.05 * k) + (0.0 if phase < 2 else 0.3 - 0.01 * (k % 60))
        roll = rng.random()
        if roll < 0.1:
            b = None
        elif roll < 0.2:
            b = Bearing(t, math.nan, rng.choice([0.0, math.nan]))
            n_nan += 1
        elif roll < 0.23:
            b = Bearing(t, math.radians(80.0), 0.0)  # out of view
        elif roll < 0.26:
            b = Bearing(t, az + 0.4, 0.2)  # a glint far from the track
        else:
            b = Bearing(t, az + rng.normal(0.0, P.bearing_sigma_rad), 0.02 + rng.normal(0.0, P.bearing_sigma_rad))
        # Random gyro rates (inconsistent with the bearings) only in the second half: the first half must trigger.
        host = own(t, yaw_rate=rng.uniform(-0.3, 0.3) if k >= 200 else 0.0, yaw=0.1 * k * DT, pitch=0.05)
        cmd = logic.step(t, b, host, WAYPOINT, **truth_for(logic, k >= 100))
        assert_meets_template(cmd, t)
        modes.add(cmd.mode)
    if not getattr(logic, "needs_truth", False):  # the oracle ignores the camera: it drops nothing
        assert cmd.n_dropped >= n_nan  # NaN detections were counted, not propagated
    assert Mode.AVOID in modes and Mode.MONITOR in modes  # the test exercised the active path


@CAMERA_LOGICS
def test_nan_during_avoidance_is_never_a_nan_command(name):
    logic = make_logic(name, P, CAMERA)
    cmds = fly_track(logic, [0.0] * 30)
    assert cmds[-1].mode is Mode.AVOID
    t = 30 * DT
    cmd = logic.step(t, Bearing(t, math.nan, math.nan), own(t), WAYPOINT)
    assert_meets_template(cmd, t)
    assert cmd.active and cmd.n_dropped == 1


@ALL_LOGICS
@pytest.mark.parametrize("bad", [math.nan, 0.0, -1.0])
def test_every_logic_rejects_a_bad_range_and_bad_time(name, bad):
    logic = make_logic(name, P, CAMERA)
    with pytest.raises(ValueError, match="range_m"):
        logic.step(0.0, Bearing(0.0, 0.0, 0.0), own(0.0), WAYPOINT, range_m=bad)
    with pytest.raises(ValueError, match="t_s"):
        logic.step(math.nan, None, own(0.0), WAYPOINT)
    with pytest.raises(ValueError, match="waypoint_ned_m"):
        logic.step(0.0, None, own(0.0), [0.0, math.nan, 0.0])
    cmd = logic.step(0.0, Bearing(0.0, 0.0, 0.0), own(0.0), WAYPOINT, range_m=500.0, **truth_for(logic, False))
    assert cmd.mode is Mode.MONITOR


@CAMERA_LOGICS
def test_every_logic_ends_in_done_when_the_intruder_is_lost_then_idles(name):
    logic = make_logic(name, P, CAMERA)
    # A rule with threat memory (saa_core.variants) keeps a track longer; it says how long.
    missed = getattr(logic, "max_missed_frames", P.max_missed_frames)
    cmds = fly_track(logic, [0.0] * 30 + [None] * (missed + 2))
    modes = [c.mode for c in cmds]
    k_done = 30 + missed  # the (max_missed_frames + 1)-th miss
    assert modes[k_done] is Mode.DONE and not cmds[k_done].active
    assert modes[k_done + 1] is Mode.IDLE


# --- FixedTurnRule -------------------------------------------------------------------------------------------


def test_default_persistence_is_the_envelope_growth_time():
    # (r_th - r0) / eps0 / rate with Table 1: (0.35 - 0.1) / 0.01 / 10 Hz.
    assert envelope_trigger_time_s(P) == pytest.approx(2.5)
    assert FixedTurnRule(P, CAMERA).persist_s == pytest.approx(2.5)
    assert ConstantBearingRule(P, CAMERA).persist_s == pytest.approx(2.5)


@pytest.mark.parametrize(
    "azimuth_rad, expected_sign",
    [(0.0, 1.0), (-0.3, 1.0), (0.3, -1.0)],
    ids=["head-on turns right", "left turns right", "right turns left"],
)
def test_fixed_turn_turns_away_at_the_yaw_limit_after_persist_s(azimuth_rad, expected_sign):
    cmds = fly_track(FixedTurnRule(P, CAMERA), [azimuth_rad] * 40)
    k_trigger = 25  # t = 2.5 s = persist_s
    assert [c.mode for c in cmds[:k_trigger]] == [Mode.MONITOR] * k_trigger
    for c in cmds[k_trigger:]:
        assert c.mode is Mode.AVOID and c.active
        assert c.yaw_rate_rad_s == expected_sign * P.yaw_rate_limit_rad_s and c.pitch_rate_rad_s == 0.0
    assert math.isnan(cmds[-1].radius_rad) and np.all(np.isnan(cmds[-1].q_n))  # no envelope


def test_fixed_turn_keeps_its_direction_while_the_intruder_swings_across():
    # A dead-ahead intruder with noise: the filtered azimuth at the trigger is a few mrad either side of zero. The
    # host's response moves the bearing by -r dt per frame (closed loop); the latched direction must not flip.
    for seed in range(6):
        rule = FixedTurnRule(P, CAMERA)
        rng = np.random.default_rng(seed)
        az, r, rates = 0.0, 0.0, []
        for k in range(45):
            t = k * DT
            cmd = rule.step(t, Bearing(t, az + rng.normal(0.0, P.bearing_sigma_rad), 0.0), own(t, yaw_rate=r), WAYPOINT)
            r = cmd.yaw_rate_rad_s
            az -= r * DT
            if cmd.active:
                rates.append(r)
        assert len(rates) == 20 and len(set(rates)) == 1 and abs(rates[0]) == P.yaw_rate_limit_rad_s


def test_fixed_turn_hands_over_when_the_intruder_leaves_the_view():
    # The host turns right at 0.35 rad/s from 2.5 s; the bearing of a distant dead-ahead intruder moves left and
    # leaves the 55 deg half-FOV when 0.35 (t - 2.5) > 0.96, i.e. after t = 5.24 s.
    rule = FixedTurnRule(P, CAMERA)
    half_fov = CAMERA.hfov_rad / 2
    cmds = []
    for k in range(70):
        t = k * DT
        az = -P.yaw_rate_limit_rad_s * max(0.0, t - 2.5)
        b = Bearing(t, az, 0.0) if abs(az) < half_fov else None
        cmds.append(rule.step(t, b, own(t, yaw_rate=cmds[-1].yaw_rate_rad_s if cmds else 0.0), WAYPOINT))
    modes = [c.mode for c in cmds]
    k_done = modes.index(Mode.DONE)
    t_exit = 2.5 + half_fov / P.yaw_rate_limit_rad_s
    # Without a detection, the predicted bearing leaves the view on the first frame after the exit.
    assert k_done * DT == pytest.approx(math.ceil(t_exit / DT) * DT, abs=DT + 1e-9)
    assert all(m is Mode.AVOID for m in modes[25:k_done])
    assert modes[k_done + 1] is Mode.IDLE and not cmds[k_done + 1].active


# --- ConstantBearingRule -------------------------------------------------------------------------------------


def _collision_course_bearings(miss_m: float, t_end_s: float = 6.0):
    """Bearings from 3-D geometry: host north at 20 m/s, intruder on a straight line from the right, aimed at the
    point the host reaches at t = 30 s, shifted north by ``miss_m`` (0 = collision, constant bearing)."""
    meet = np.array([V * 30.0, 0.0, -100.0]) + np.array([miss_m, 0.0, 0.0])
    start = np.array([V * 30.0, 600.0, -100.0])
    vel = (meet - start) / 30.0
    out = []
    for k in range(int(round(t_end_s / DT)) + 1):
        t = k * DT
        rel = start + vel * t - np.array([V * t, 0.0, -100.0])
        out.append(bearing_from_body(rotation_body_from_ned(0.0, 0.0, 0.0) @ rel))
    return out


def test_a_constant_bearing_collision_course_triggers_and_turns_to_put_it_at_40_deg():
    bearings = _collision_course_bearings(0.0)
    assert max(abs(b[0] - bearings[0][0]) for b in bearings) < 1e-12  # geometry: exactly constant, 45 deg right
    rule = ConstantBearingRule(P, CAMERA)
    cmds = [rule.step(k * DT, Bearing(k * DT, *b), own(k * DT), WAYPOINT) for k, b in enumerate(bearings)]
    assert [c.mode for c in cmds[:25]] == [Mode.MONITOR] * 25
    c = cmds[25]
    assert c.mode is Mode.AVOID and c.active
    # r = gain (az - 40 deg) with az = 45 deg: a left turn of 1.0 * 5 deg = 0.0873 rad/s, pushing it further right.
    assert c.yaw_rate_rad_s == pytest.approx(math.radians(45.0) - math.radians(40.0), abs=5e-3)


def test_a_fast_drifting_track_does_not_trigger():
    # Aimed 1200 m ahead of the host: the geometry's line-of-sight rate over the first 6 s is 0.032-0.033 rad/s,
    # above the 0.02 rad/s threshold (a 300 m offset gives 0.008-0.011 rad/s at these 600-850 m ranges and would
    # trigger: the threshold is a miss of about rate * d^2 / closing speed, so it tightens as the range closes).
    bearings = _collision_course_bearings(1200.0)
    rates = [abs(b1[0] - b0[0]) / DT for b0, b1 in zip(bearings[:-1], bearings[1:], strict=True)]
    assert min(rates) > 0.02
    rule = ConstantBearingRule(P, CAMERA)
    cmds = [rule.step(k * DT, Bearing(k * DT, *b), own(k * DT), WAYPOINT) for k, b in enumerate(bearings)]
    assert all(c.mode is Mode.MONITOR and not c.active for c in cmds)


def test_own_rotation_is_not_mistaken_for_bearing_drift():
    # The host yaws at 0.2 rad/s; a far intruder whose line of sight is fixed in space drifts at -0.2 rad/s in the
    # image. The rule subtracts the gyro part, so this is still a constant bearing and triggers.
    rule = ConstantBearingRule(P, CAMERA)
    cmds = fly_track(rule, [0.3 - 0.2 * k * DT for k in range(30)], yaw_rate=0.2)
    assert cmds[25].mode is Mode.AVOID
    # az = 0.3 - 0.2 * 2.5 = -0.2 (left): held 40 deg left, r = 1.0 (-0.2 + 0.698) = 0.498 -> saturated right.
    assert cmds[25].yaw_rate_rad_s == P.yaw_rate_limit_rad_s and cmds[25].saturated


def test_constant_bearing_releases_when_the_bearing_starts_to_drift():
    # Constant at 0.1 rad (trigger at 2.5 s), then from 3 s the bearing accelerates at 0.05 rad/s^2 (smoothly, as
    # a real encounter would; a rate step would be gated as an outlier): |u| passes the 0.04 rad/s release rate
    # at t = 3.8 s, and the rule hands over to path following within the filter's lag.
    rule = ConstantBearingRule(P, CAMERA)
    rng = np.random.default_rng(7)
    azimuths = [
        0.1 + 0.5 * 0.05 * max(0.0, k * DT - 3.0) ** 2 + rng.normal(0.0, P.bearing_sigma_rad) for k in range(60)
    ]
    cmds = fly_track(rule, azimuths)
    # r = 1.0 (0.1 - 0.698) = -0.598 rad/s: a left turn, saturated at the yaw limit.
    assert cmds[25].mode is Mode.AVOID and cmds[25].yaw_rate_rad_s == -P.yaw_rate_limit_rad_s and cmds[25].saturated
    assert all(c.mode is Mode.AVOID for c in cmds[25:38])
    k_release = next(k for k in range(25, 60) if cmds[k].mode is not Mode.AVOID)
    assert cmds[k_release].mode is Mode.MONITOR and not cmds[k_release].active
    assert cmds[k_release].yaw_rate_rad_s == 0.0
    assert abs(cmds[k_release].q_dot[0]) > rule.release_rate_rad_s
    assert 3.8 <= k_release * DT <= 4.6
    assert all(c.mode is Mode.MONITOR for c in cmds[k_release:])  # drifting ever faster: no re-trigger
