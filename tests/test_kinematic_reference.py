"""Kinematic aircraft against closed-form motion, and the two reference encounters with the SAA off and on.

The encounters are flown by ``study.encounter.engine`` with the kinematic flight model and an ideal camera, the paper's
validation set-up.
"""

import math

import numpy as np
import pytest

from saa_core.conventions import bearing_from_body
from saa_core.params import SAAParams
from study.encounter import metrics
from study.encounter.engine import run_encounter
from study.encounter.metrics import NMAC_HORIZONTAL_M
from study.encounter.reference import crossing_reference, head_on_reference, reference_scenario
from study.world.flight.kinematic import KinematicAircraft
from study.world.flight.vehicle import AircraftInit

P = SAAParams()


def cpa_of_straight_lines(a: AircraftInit, b: AircraftInit) -> tuple[float, float]:
    """(t*, separation) of two constant-velocity tracks: t* = -(p . v) / |v|^2 on the relative motion."""
    p = np.subtract(b.position_ned_m, a.position_ned_m)
    v = b.velocity_ned_m_s() - a.velocity_ned_m_s()
    t = max(0.0, -float(p @ v) / float(v @ v))
    return t, float(np.linalg.norm(p + v * t))


def _fly(reference, saa_enabled=True):
    host, intruder = reference()
    result = run_encounter(reference_scenario(host, intruder, P, duration_s=80.0), saa_enabled=saa_enabled)
    log = result.log
    deviation = metrics.path_deviation_m(log.host_position_ned_m, log.path_origin_ned_m, log.path_direction_ned)
    return result, log, deviation, metrics.avoidance_intervals(log.t_s, log.saa_active)


def test_constant_yaw_rate_flies_the_closed_form_circle():
    ac = KinematicAircraft(AircraftInit("k", (0.0, 0.0, -100.0), 0.0, 0.0, 20.0), "h")
    ac.command_rates(0.0, 0.2)
    s = ac.advance(math.pi / 0.2)  # half a turn of radius V / r = 100 m
    np.testing.assert_allclose(s.position_ned_m, [0.0, 200.0, -100.0], atol=1e-6)
    assert abs(abs(s.yaw_rad) - math.pi) < 1e-9


def test_pitch_rate_flies_a_vertical_arc_and_yaw_rate_scales_with_cos_pitch():
    ac = KinematicAircraft(AircraftInit("k", (0.0, 0.0, -100.0), 0.0, 0.0, 20.0), "h")
    ac.command_rates(0.1, 0.0)
    s = ac.advance(5.0)  # 0.5 rad of pitch on a 200 m radius loop
    np.testing.assert_allclose(
        s.position_ned_m, [200 * math.sin(0.5), 0.0, -100.0 - 200 * (1 - math.cos(0.5))], atol=1e-6
    )
    ac.command_rates(0.0, 0.1)
    s2 = ac.advance(1.0)
    assert s2.yaw_rad == pytest.approx(0.1 / math.cos(0.5), rel=1e-9)  # yaw_dot = r / cos(pitch)
    assert s2.body_rates_rad_s[0] == pytest.approx(-0.1 * math.tan(0.5))  # p that holds zero roll


@pytest.mark.parametrize("reference", [head_on_reference, crossing_reference])
def test_saa_off_collides_as_the_closed_form_says(reference):
    host, intruder = reference()
    t_star, sep_star = cpa_of_straight_lines(host, intruder)
    assert sep_star < 1e-6  # the references are exact collision courses
    off, log, deviation, _ = _fly(reference, saa_enabled=False)
    assert off.metrics["min_separation_m"] < 1.0
    assert off.metrics["t_min_s"] == pytest.approx(t_star, abs=P.dt_s)
    assert not log.saa_active.any() and np.max(deviation) < 1e-6


def test_head_on_saa_avoids_and_returns():
    on, log, deviation, intervals = _fly(head_on_reference)
    # No avoidance before r > r_th: r_k = 0.1 + 0.01 k exceeds 0.35 first at k = 26 frames = 2.6 s.
    assert on.metrics["avoid_start_s"] == pytest.approx(2.6, abs=1e-9)
    first = int(np.argmax(log.saa_active))
    assert log.envelope_radius_rad[first] > P.r_th_rad and log.forward_in_envelope[first]
    assert not log.saa_active[log.t_s < 2.6 - 1e-9].any()
    # A manoeuvre. In the first avoidance only yaw acts (same altitude, circular envelope, symmetric). Later
    # cycles start while the host turns, so |q_dot| > eps1 adds the half-ellipse, whose nearest boundary point to
    # a nose near its axis lies off the axis: those cycles pitch as well.
    start, stop = intervals[0]
    in_first = (log.t_s >= start) & (log.t_s < stop)
    assert np.max(np.abs(log.command_rad_s[in_first, 1])) > 0.15
    assert np.max(np.abs(log.command_rad_s[in_first, 0])) < 1e-9
    assert np.max(deviation) > 100.0
    # Return: back on the path once the intruder has passed (cross-track under 1 m for the last 10 s).
    assert np.all(deviation[log.t_s > 70.0] < 1.0)
    # Separation: SAA off gives 0 m (closed form); with the SAA the host is > 100 m from the intruder.
    assert on.metrics["min_separation_m"] > 100.0
    assert on.metrics["avoid_stop_s"] < on.metrics["t_min_s"] + 5.0


def test_crossing_saa_uses_yaw_and_pitch_but_the_fov_limits_it():
    on, log, deviation, intervals = _fly(crossing_reference)
    host, intruder = crossing_reference()
    # Constant-bearing collision course: q0 from the initial geometry; the circle reaches the nose at the first
    # k with 0.1 + 0.01 k >= |q0|; r_th is already exceeded then.
    q0 = np.array(bearing_from_body(np.subtract(intruder.position_ned_m, host.position_ned_m)))
    k = math.ceil((np.linalg.norm(q0) - P.r0_rad) / P.eps0_rad)
    assert on.metrics["avoid_start_s"] == pytest.approx(k * P.dt_s, abs=1e-9)
    # The intruder is to the right and above: turn left (r < 0) and pitch down (q < 0) while avoiding.
    avoid = np.array([m == "AVOID" for m in log.mode])
    assert np.mean(log.saa_command_rad_s[avoid, 1]) < -0.1
    assert np.mean(log.saa_command_rad_s[avoid, 0]) < -0.002
    assert np.all(deviation[log.t_s > 70.0] < 1.0)
    off, *_ = _fly(crossing_reference, saa_enabled=False)
    assert on.metrics["min_separation_m"] > off.metrics["min_separation_m"] + 3.0
    # Known limitation, kept visible: at 90 deg the intruder sits at a 45 deg bearing, 10 deg inside the 55 deg
    # half-FOV, so each avoidance ends (intruder out of view -> DONE) after ~2 s, path following turns back, the
    # intruder is re-detected with a fresh r0 envelope, and the cycle repeats: the host never gets clear.
    assert len(intervals) >= 3
    assert all(stop - start < 3.0 for start, stop in intervals)
    assert on.metrics["min_separation_m"] < NMAC_HORIZONTAL_M
