"""The JSBSim GA intruder flying a time-stamped track: the reference in closed form, the model choice by trim
envelope, the envelopes themselves, and the tracking error on a track that turns, climbs and slows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.errors import SAAStudyError
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.geodesy import GeodeticOrigin
from study.world.flight.track_follower import GA_ENVELOPES, TimedTrack, fly_track, select_model
from study.world.flight.vehicle import AircraftInit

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


def _array_law(f, state) -> tuple[float, float, float]:
    """The track follower's law in its former 2-3 element array form (the reference the scalar code replaces);
    advances ``f``'s integrators exactly as ``update`` does. Returns (aileron, elevator, throttle)."""
    from study.world.flight.track_follower import ENVELOPE_MARGIN_M_S, G_M_S2

    t, trk = state.t_s + f.t0_s, f.track
    p, v = np.asarray(state.position_ned_m, float), np.asarray(state.velocity_ned_m_s, float)
    p_ref, v_ref = trk.position(t), trk.velocity(t)
    err = p_ref[:2] - p[:2]
    along_dir = v_ref[:2] / max(float(np.linalg.norm(v_ref[:2])), 1e-6)
    cross_dir = np.array([-along_dir[1], along_dir[0]])
    along, cross = float(err @ along_dir), float(err @ cross_dir)
    f.cross_int_m_s = float(np.clip(f.cross_int_m_s + cross * f.DT_S, -f.MAX_CROSS_INT_M_S, f.MAX_CROSS_INT_M_S))
    corr = (f.K_ALONG_1_S * along) * along_dir + (f.K_CROSS_1_S * cross + f.KI_CROSS_1_S2 * f.cross_int_m_s) * cross_dir
    n = float(np.linalg.norm(corr))
    if n > f.MAX_CORRECTION_M_S:
        corr *= f.MAX_CORRECTION_M_S / n
    v_des = v_ref[:2] + corr
    speed = max(state.airspeed_m_s, 1.0)
    course_err = math.remainder(math.atan2(v_des[1], v_des[0]) - math.atan2(v[1], v[0]), 2 * math.pi)
    phi_c = float(
        np.clip(
            math.atan(speed * trk.course_rate_rad_s(t) / G_M_S2) + f.K_BANK_PER_RAD * course_err,
            -f.MAX_BANK_RAD,
            f.MAX_BANK_RAD,
        )
    )
    pr, q, _ = state.body_rates_rad_s
    aileron = f.aileron_trim + f.K_AIL_PHI * (phi_c - state.roll_rad) - f.K_AIL_P * pr
    climb_cmd = -v_ref[2] + f.K_ALT_1_S * (-p_ref[2] + p[2])
    gamma_c = float(
        np.clip(math.asin(float(np.clip(climb_cmd / speed, -1.0, 1.0))), -f.MAX_CLIMB_ANGLE_RAD, f.MAX_CLIMB_ANGLE_RAD)
    )
    gamma = math.atan2(-v[2], math.hypot(v[0], v[1]))
    f.gamma_int_rad_s = float(np.clip(f.gamma_int_rad_s + (gamma_c - gamma) * f.DT_S, -0.5, 0.5))
    theta_err = gamma_c - gamma + f.KI_GAMMA_1_S * f.gamma_int_rad_s
    lo, hi = f.envelope
    if state.airspeed_m_s < lo:
        theta_err = min(theta_err, -f.K_SLOW_RAD_PER_M_S * (lo - state.airspeed_m_s))
    if state.alpha_rad > f.ALPHA_LIMIT_RAD:
        theta_err = min(theta_err, -(state.alpha_rad - f.ALPHA_LIMIT_RAD))
    elevator = f.elevator_trim - (f.K_ELEV_THETA * theta_err - f.K_ELEV_Q * q)
    speed_cmd = float(
        np.clip(
            math.hypot(v_des[0], v_des[1]) / max(math.cos(gamma_c), 0.5),
            lo + ENVELOPE_MARGIN_M_S,
            hi - ENVELOPE_MARGIN_M_S,
        )
    )
    speed_err = speed_cmd - state.airspeed_m_s
    throttle = f.throttle_trim + f.K_THR_PER_M_S * speed_err + f.KI_THR_PER_M * f.speed_int_m
    if 0.0 < throttle < 1.0 or (throttle >= 1.0) != (speed_err > 0.0):
        f.speed_int_m = float(np.clip(f.speed_int_m + speed_err * f.DT_S, -60.0, 60.0))
    return (float(np.clip(aileron, -1, 1)), float(np.clip(elevator, -1, 1)), float(np.clip(throttle, 0, 1)))


def test_scalar_track_law_matches_the_array_law_along_a_flight():
    """Every 10 Hz command of a flown manoeuvring track (turn, climb, slow-down, the integrators and the stall and
    envelope limits exercised by the flight) equals the former array formulation to 1e-12 (only the 2-D norms'
    last bits differ: numpy's dot against math.sqrt)."""
    from study.world.flight import properties as P
    from study.world.flight.track_follower import TrackFollower

    track = manoeuvring_track()
    ac = JSBSimAircraft("c172p", origin=SEA_LEVEL)
    state = ac.reset(AircraftInit("c172p", tuple(track.position_ned_m[0]), 0.0, 0.0, 50.0))
    scalar, array = TrackFollower(ac, track), TrackFollower(ac, track)
    worst = 0.0
    for k in range(900):
        expected = _array_law(array, state)
        scalar.update(state)  # writes the commands flown
        got = tuple(ac.io.read(p) for p in (P.AILERON_CMD, P.ELEVATOR_CMD, P.THROTTLE_CMD))
        worst = max(worst, max(abs(a - b) for a, b in zip(got, expected, strict=True)))
        for name in ("cross_int_m_s", "gamma_int_rad_s", "speed_int_m"):
            assert getattr(scalar, name) == pytest.approx(getattr(array, name), rel=1e-12, abs=1e-12), (k, name)
        state = ac.advance(0.1) if k < 899 else state
    assert worst < 1e-12
