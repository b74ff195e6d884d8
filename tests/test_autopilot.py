"""The in-JSBSim rate autopilot on host_uav: step responses, turn modes, airspeed hold, saturation, line holds.

Step metrics from the logged 120 Hz response: settling time = last time outside a +-10 % band around the
command, measured from the step; overshoot = (peak - command) / command.

Default speed 20 m/s (the paper's); ``test_rate_steps_across_the_speed_range`` flies 17-30 m/s (the stress study's
host speeds) with the gains scheduled on dynamic pressure inside JSBSim.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.autopilot import Line, TurnMode
from study.world.flight.geodesy import GeodeticOrigin
from study.world.flight.vehicle import AircraftInit

V_M_S = 20.0  # the paper's host speed
ALT_M = 500.0
G_M_S2 = 9.80665
STEP_RAD_S = 0.1
STALL_ALPHA_RAD = math.radians(13.9)  # host_uav.xml lift table
ALPHA_LIMIT_RAD = 0.209  # the autopilot's envelope protection: alpha below 12 deg
# Performance bounds of the rate loops, the SAA's control input: a rate step is within +-10 % of the command
# within 0.3 s (3 periods of the 10 Hz SAA command) and overshoots by under 10 %; in skid mode the wings stay
# level within 2 deg (the paper's zero-roll assumption).
RATE_SETTLE_S, RATE_OVERSHOOT, SKID_ROLL_RAD = 0.3, 0.1, math.radians(2.0)
# The stress study's host speeds, flown where that study flies (origin at sea level, 120 m up): at 1500 m the host
# cannot trim below ~17.7 m/s (elevator-limited minimum trim speed 16.5 m/s at 100 m, aircraft/README.md).
LOW_ORIGIN = GeodeticOrigin(height_m=0.0, terrain_height_m=0.0)
LOW_ALT_M = 120.0


@pytest.fixture(scope="module")
def host() -> JSBSimAircraft:
    return JSBSimAircraft("host_uav")


@pytest.fixture(scope="module")
def low_host() -> JSBSimAircraft:
    return JSBSimAircraft("host_uav", origin=LOW_ORIGIN, name="host-low")


def init(model: str = "host_uav", airspeed_m_s: float = V_M_S, **kw) -> AircraftInit:
    args = dict(position_ned_m=(0.0, 0.0, -ALT_M), heading_rad=0.0, flight_path_rad=0.0)
    args.update(kw)
    return AircraftInit(model, airspeed_m_s=airspeed_m_s, **args)


def step_run(
    ac, mode: TurnMode, q_c: float, r_c: float, on_s: float, total_s: float, start: AircraftInit | None = None
):
    """Trim at ``start`` (default ``init()``), fly 1 s, hold the step for ``on_s``, then zero; 120 Hz states from the
    step on."""
    dt = 1 / 120
    ac.reset(start or init(), turn_mode=mode)
    ac.advance(1.0)
    ac.command_rates(q_c, r_c)
    states = []
    for k in range(round(total_s / dt)):
        if k == round(on_s / dt):
            ac.command_rates(0.0, 0.0)
        states.append(ac.advance(dt))
    t = np.array([s.t_s for s in states]) - 1.0
    return t, states


def settling_and_overshoot(t, y, command, until_s):
    w = t < until_s
    outside = np.nonzero(np.abs(y[w] - command) > 0.1 * abs(command))[0]
    settle = float(t[w][outside[-1]]) if len(outside) else 0.0
    return settle, float((np.max(y[w] * np.sign(command)) - abs(command)) / abs(command))


def test_skid_yaw_rate_step_is_tracked_wings_level(host):
    t, states = step_run(host, TurnMode.SKID, 0.0, STEP_RAD_S, on_s=3.0, total_s=8.0)
    r = np.array([s.body_rates_rad_s[2] for s in states])
    settle, overshoot = settling_and_overshoot(t, r, STEP_RAD_S, until_s=3.0)
    assert settle < RATE_SETTLE_S and overshoot < RATE_OVERSHOOT
    assert max(abs(s.roll_rad) for s in states) < SKID_ROLL_RAD
    assert max(abs(s.airspeed_m_s - V_M_S) for s in states) < 1.0


def test_bank_mode_turns_coordinated_at_the_commanded_rate(host):
    t, states = step_run(host, TurnMode.BANK, 0.0, STEP_RAD_S, on_s=12.0, total_s=12.0)
    psi = np.unwrap([s.yaw_rad for s in states])
    psi_dot = np.gradient(psi, t)
    settle, overshoot = settling_and_overshoot(t, psi_dot, STEP_RAD_S, until_s=12.0)
    assert settle < 3.0 and overshoot < 0.2
    steady = t > 6.0
    roll = np.array([s.roll_rad for s in states])[steady]
    # a level coordinated turn: tan(phi) = V psi_dot / g, the bank the command asks for
    assert np.allclose(roll, math.atan(STEP_RAD_S * V_M_S / G_M_S2), atol=math.radians(1.0))
    assert max(abs(s.beta_rad) for s in states) < math.radians(1.0)
    assert max(abs(s.altitude_m - ALT_M) for s in states) < 3.0
    assert max(abs(s.airspeed_m_s - V_M_S) for s in states) < 1.0


@pytest.mark.parametrize("mode", [TurnMode.SKID, TurnMode.BANK])
def test_pitch_rate_step_is_tracked_and_becomes_an_attitude_change(host, mode):
    on_s = 1.5
    t, states = step_run(host, mode, STEP_RAD_S, 0.0, on_s=on_s, total_s=10.0)
    q = np.array([s.body_rates_rad_s[1] for s in states])
    settle, overshoot = settling_and_overshoot(t, q, STEP_RAD_S, until_s=on_s)
    assert settle < RATE_SETTLE_S and overshoot < RATE_OVERSHOOT
    # the PI integrates the rate error, so the pitch attitude ends up moved by the integral of the command
    assert states[-1].pitch_rad - host.trim.pitch_rad == pytest.approx(STEP_RAD_S * on_s, abs=0.01)
    assert max(abs(s.roll_rad) for s in states) < math.radians(2.0)
    assert max(abs(s.airspeed_m_s - V_M_S) for s in states) < 1.0


def test_airspeed_hold_off_keeps_throttle_at_trim_and_lets_speed_trade(host):
    host.reset(init(), airspeed_hold=False)
    host.command_rates(STEP_RAD_S, 0.0)
    host.advance(1.5)
    host.command_rates(0.0, 0.0)
    states = [host.advance(0.1) for _ in range(100)]
    assert min(s.airspeed_m_s for s in states) < V_M_S - 1.0  # the climb costs speed without the hold


@pytest.mark.parametrize(("mode", "q_c", "r_c"), [(TurnMode.SKID, 2.0, 0.0), (TurnMode.SKID, -2.0, 0.0),
                                                   (TurnMode.SKID, 0.0, 2.0), (TurnMode.BANK, 2.0, -2.0)])  # fmt: skip
def test_out_of_envelope_command_saturates_instead_of_diverging(host, mode, q_c, r_c):
    host.reset(init(position_ned_m=(0.0, 0.0, -600.0)), turn_mode=mode)
    host.command_rates(q_c, r_c)
    states = [host.advance(0.1) for _ in range(200)]  # 20 s; AircraftDiverged would fail the test
    assert max(abs(s.pitch_rad) for s in states) < math.radians(21.0)
    assert max(s.alpha_rad for s in states) < STALL_ALPHA_RAD
    assert max(abs(s.body_rates_rad_s[1]) for s in states) < 0.6
    assert max(abs(s.roll_rad) for s in states) < math.radians(42.0 if mode == TurnMode.BANK else 6.0)
    assert max(abs(s.beta_rad) for s in states) < math.radians(16.0)


@pytest.mark.parametrize(("model", "airspeed", "xt_m", "alt_m", "speed_m_s"),
                         [("host_uav", 20.0, 0.5, 0.5, 0.2), ("c172p", 50.0, 2.0, 1.5, 0.3)])  # fmt: skip
def test_intruder_captures_and_holds_its_line(model, airspeed, xt_m, alt_m, speed_m_s):
    """Start 30 m beside, 20 m below and 10 deg off a line; 60 s to capture, then hold it for 30 s."""
    heading = math.radians(120)
    ac = JSBSimAircraft(model, name=f"intruder-{model}")
    ac.reset(init(model, airspeed, position_ned_m=(1000.0, -500.0, -ALT_M + 20.0), heading_rad=heading + 0.17))
    through = (1000.0, -440.0, -ALT_M)
    ac.hold_line(heading, ALT_M, airspeed, through_ned_m=through)
    line = Line(np.array(through), heading, ALT_M, airspeed)
    assert abs(line.cross_track_m(ac.state().position_ned_m)) > 25.0
    states = [ac.advance(0.1) for _ in range(900)][600:]
    assert max(abs(line.cross_track_m(s.position_ned_m)) for s in states) < xt_m
    assert max(abs(s.altitude_m - ALT_M) for s in states) < alt_m
    assert max(abs(s.airspeed_m_s - airspeed) for s in states) < speed_m_s
    # and it flies along the line at the speed it holds (calm air: ground speed = airspeed)
    d = states[-1].position_ned_m - states[0].position_ned_m
    assert math.atan2(d[1], d[0]) == pytest.approx(heading, abs=0.01)
    assert np.linalg.norm(d) == pytest.approx(airspeed * 29.9, rel=0.01)


@pytest.mark.parametrize(("airspeed", "q_c"), [(17.0, -STEP_RAD_S), (20.0, STEP_RAD_S), (20.0, -STEP_RAD_S),
                                               (30.0, STEP_RAD_S), (30.0, -STEP_RAD_S)])  # fmt: skip
def test_pitch_rate_steps_across_the_speed_range(low_host, airspeed, q_c):
    """The gain schedule keeps the pitch-rate step within the same bounds from 17 to 30 m/s (a 0.1 rad/s pull-up
    at 17 m/s is beyond the elevator: see the next test)."""
    on_s = 1.5
    start = init(airspeed_m_s=airspeed, position_ned_m=(0.0, 0.0, -LOW_ALT_M))
    t, states = step_run(low_host, TurnMode.SKID, q_c, 0.0, on_s=on_s, total_s=6.0, start=start)
    q = np.array([s.body_rates_rad_s[1] for s in states])
    settle, overshoot = settling_and_overshoot(t, q, q_c, until_s=on_s)
    assert settle < RATE_SETTLE_S and overshoot < RATE_OVERSHOOT
    assert states[-1].pitch_rad - low_host.trim.pitch_rad == pytest.approx(q_c * on_s, abs=0.01)
    assert max(abs(s.roll_rad) for s in states) < SKID_ROLL_RAD
    if q_c > 0:  # the 8.6 deg dive is steeper than the idle glide at <= 20 m/s: with the throttle at 0 it gains speed
        assert max(abs(s.airspeed_m_s - airspeed) for s in states) < 1.0


@pytest.mark.parametrize("airspeed", [17.0, 20.0, 30.0])
def test_skid_yaw_rate_steps_across_the_speed_range(low_host, airspeed):
    start = init(airspeed_m_s=airspeed, position_ned_m=(0.0, 0.0, -LOW_ALT_M))
    t, states = step_run(low_host, TurnMode.SKID, 0.0, STEP_RAD_S, on_s=3.0, total_s=6.0, start=start)
    r = np.array([s.body_rates_rad_s[2] for s in states])
    settle, overshoot = settling_and_overshoot(t, r, STEP_RAD_S, until_s=3.0)
    assert settle < RATE_SETTLE_S and overshoot < RATE_OVERSHOOT
    assert max(abs(s.roll_rad) for s in states) < SKID_ROLL_RAD
    assert max(abs(s.airspeed_m_s - airspeed) for s in states) < 1.0


def test_pull_up_beyond_the_elevator_at_17_m_s_saturates_without_windup(low_host):
    """At 17 m/s the trim already takes ~89 % of the nose-up elevator, so a sustained 0.1 rad/s pull-up (1.17 g) is
    beyond the airframe: the elevator reaches its stop, alpha stays under the envelope limit, and because the
    integrator stops at the elevator's stop the pitch rate is back near zero soon after the command is."""
    on_s = 1.5
    start = init(airspeed_m_s=17.0, position_ned_m=(0.0, 0.0, -LOW_ALT_M))
    low_host.reset(start)
    low_host.advance(1.0)
    low_host.command_rates(STEP_RAD_S, 0.0)
    states, elevator = [], []
    for _ in range(round(on_s * 120)):
        states.append(low_host.advance(1 / 120))
        elevator.append(low_host.controls()["elevator_rad"])
    assert min(elevator) <= -math.radians(30.0) + 1e-6  # at the stop (nose up)
    assert max(s.alpha_rad for s in states) < ALPHA_LIMIT_RAD
    low_host.command_rates(0.0, 0.0)
    after = [low_host.advance(1 / 120) for _ in range(round(3.0 * 120))]
    assert max(abs(s.body_rates_rad_s[1]) for s in after[round(0.3 * 120) :]) < 0.1 * STEP_RAD_S


def test_surface_line_hold_commands_equal_the_line_geometry_law():
    """SurfaceLineHold works on one horizontal offset with the line's trigonometry cached; every command equals the
    law written with Line.course_command_rad and Line.altitude_at_m, bit for bit."""
    from saa_core.conventions import clip, wrap_pi
    from study.world.flight import properties as P
    from study.world.flight.aircraft import TrimPoint
    from study.world.flight.autopilot import SurfaceLineHold
    from study.world.flight.state import AircraftState

    class Recorder:
        def __init__(self):
            self.written = {}

        def write(self, prop, value):
            self.written[prop] = value

    trim = TrimPoint(0.05, 0.04, 0.55, -0.1, 0.0, 0.01, 0.0, 50.0)
    line = Line(np.array([120.0, -40.0, -300.0]), 0.6, 300.0, 52.0, 0.03)
    io = Recorder()
    hold = SurfaceLineHold(io, trim, line)
    rng = np.random.default_rng(11)
    alt_int = speed_int = 0.0
    h = SurfaceLineHold
    for _ in range(200):
        pos = rng.uniform([-800.0, -800.0, -360.0], [800.0, 800.0, -240.0])
        vel = rng.uniform([-50.0, -50.0, -3.0], [50.0, 50.0, 3.0])
        rates = rng.uniform(-0.3, 0.3, 3)
        roll, pitch, speed = rng.uniform(-0.4, 0.4), rng.uniform(-0.2, 0.2), rng.uniform(40.0, 60.0)
        s = AircraftState(0.0, pos, vel, vel, roll, pitch, 0.0, rates, speed, 0.0, 0.0)
        hold.update(s)
        course_err = wrap_pi(line.course_command_rad(pos, capture_m=500.0) - math.atan2(vel[1], vel[0]))
        phi_c = clip(h.K_BANK_PER_RAD * course_err, -h.MAX_BANK_RAD, h.MAX_BANK_RAD)
        aileron = trim.aileron_norm + h.K_AIL_PHI * (phi_c - roll) - h.K_AIL_P * rates[0]
        alt_err = line.altitude_at_m(pos) - s.altitude_m
        alt_int = clip(alt_int + alt_err * h.DT_S, -500.0, 500.0)
        dtheta = clip(h.K_PITCH_PER_M * alt_err + h.KI_PITCH_PER_M_S * alt_int, -h.MAX_DPITCH_RAD, h.MAX_DPITCH_RAD)
        elevator = -(h.K_ELEV_THETA * (trim.pitch_rad + dtheta - pitch) - h.K_ELEV_Q * rates[1])
        speed_int = clip(speed_int + (line.airspeed_m_s - speed) * h.DT_S, -30.0, 30.0)
        throttle = trim.throttle_norm + h.K_THR_PER_M_S * (line.airspeed_m_s - speed) + h.KI_THR_PER_M * speed_int
        assert io.written[P.AILERON_CMD] == clip(aileron, -1.0, 1.0)
        assert io.written[P.ELEVATOR_CMD] == clip(elevator, -1.0, 1.0)
        assert io.written[P.THROTTLE_CMD] == clip(throttle, 0.0, 1.0)
