"""Each stress option of docs/stress-options.md has an effect, in the expected direction, on a short fixed encounter.

Kinematic flights are checked against closed forms; JSBSim flights against the kinematic expectation with a
tolerance for the 6-DOF response. Every flight is short (<= 25 s) to keep the file quick.
"""

import copy
import math

import numpy as np
import pytest

from saa_core.conventions import bearing_from_body, rotation_body_from_ned
from study.encounter.engine import compute_metrics, run_encounter
from study.encounter.scenario import ScenarioError, scenario_from_mapping
from study.mc.arms import parse_arms
from study.mc.studyfile import StudyError, parse_study

BASE = {
    "scenario": {"name": "stress", "dynamics": "kinematic", "duration_s": 10.0, "seed": 3},
    "host": {
        "aircraft": "host_uav",
        "north_m": 0.0,
        "east_m": 0.0,
        "altitude_m": 300.0,
        "heading_deg": 0.0,
        "flight_path_deg": 0.0,
        "airspeed_m_s": 20.0,
    },
    "intruder": {
        "aircraft": "host_uav",
        "north_m": 3000.0,
        "east_m": 2000.0,
        "altitude_m": 300.0,
        "heading_deg": 180.0,
        "flight_path_deg": 0.0,
        "airspeed_m_s": 20.0,
        "span_m": 2.9,
    },
    "saa": {"enabled": False},
    "sensor": {"pixel_noise_px": 0.0, "detection_p50_px": 0.0, "detection_scale_px": 0.0},
}


def make(**tables):
    """BASE with some tables updated: ``make(intruder={"behaviour": "turning"}, scenario={"duration_s": 5})``."""
    data = copy.deepcopy(BASE)
    for name, values in tables.items():
        data.setdefault(name, {}).update(values)
    return scenario_from_mapping(data, source="<test>")


def head_on(dynamics="kinematic", duration_s=25.0, **tables):
    """Head-on, 1000 m apart, SAA on: the intruder comes down the host's line (avoidance starts at ~2.6 s)."""
    merged = {
        "scenario": {"dynamics": dynamics, "duration_s": duration_s},
        "saa": {"enabled": True},
        "intruder": {"north_m": 1000.0, "east_m": 0.0},
    }
    for name, values in tables.items():
        merged[name] = {**merged.get(name, {}), **values}
    return make(**merged)


def _unwrap_heading(log):
    return np.unwrap(log.intruder_euler_rad[:, 2])


# --- 1. intruder behaviours ---------------------------------------------------------------------------------------


def test_turning_intruder_heading_changes_by_rate_times_time_kinematic():
    sc = make(intruder={"behaviour": "turning", "turn_rate_deg_s": -6.0, "maneuver_start_s": 2.0})
    log = run_encounter(sc).log
    heading = _unwrap_heading(log)
    expected = math.pi + math.radians(-6.0) * np.clip(log.t_s - 2.0, 0.0, None)
    np.testing.assert_allclose(heading, expected, atol=1e-6)


def test_turning_intruder_jsbsim_follows_the_commanded_rate():
    sc = make(
        scenario={"dynamics": "jsbsim", "duration_s": 10.0},
        intruder={"behaviour": "turning", "turn_rate_deg_s": 5.0, "maneuver_start_s": 1.0},
    )
    log = run_encounter(sc).log
    course = np.unwrap(
        np.arctan2(np.gradient(log.intruder_position_ned_m[:, 1]), np.gradient(log.intruder_position_ned_m[:, 0]))
    )
    turned_deg = math.degrees(course[-5] - course[15])  # t = 1.5 .. 9.5 s
    assert turned_deg == pytest.approx(5.0 * 8.0, abs=4.0)


def test_climbing_intruder_altitude_follows_the_first_order_closed_form():
    rate, start, k = 2.0, 3.0, 0.5  # FLIGHT_PATH_GAIN_1_S: gamma -> gamma_d with time constant 1/k
    sc = make(
        intruder={"behaviour": "climbing", "vertical_rate_m_s": rate, "maneuver_start_s": start},
        scenario={"duration_s": 15.0},
    )
    log = run_encounter(sc).log
    tau = np.clip(log.t_s - start, 0.0, None)
    climb = -(log.intruder_position_ned_m[:, 2] - log.intruder_position_ned_m[0, 2])
    expected = rate * (tau - (1.0 - np.exp(-k * tau)) / k)  # small angles: h_dot = V gamma
    np.testing.assert_allclose(climb, expected, atol=0.02 * rate * 12.0 + 0.2)
    assert climb[-1] > 0.8 * rate * (15.0 - start - 1.0 / k)


def test_climbing_intruder_jsbsim_reaches_the_vertical_rate():
    sc = make(
        scenario={"dynamics": "jsbsim", "duration_s": 14.0},
        intruder={"behaviour": "climbing", "vertical_rate_m_s": -2.0, "maneuver_start_s": 1.0},
    )
    log = run_encounter(sc).log
    h = -log.intruder_position_ned_m[:, 2]
    late_rate = (h[-1] - h[-31]) / 3.0  # last 3 s
    assert late_rate == pytest.approx(-2.0, abs=0.3)


@pytest.mark.parametrize("law", ["pure", "lead"])
def test_pursuit_intruder_closes_faster_than_straight(law):
    # A crossing that passes far ahead of the host when flown straight; the pursuer steers at the host from 1 s.
    tables = dict(scenario={"duration_s": 20.0}, intruder={"north_m": 1500.0, "east_m": 1500.0, "heading_deg": 300.0})
    straight = run_encounter(make(**tables)).log
    tables["intruder"] = {**tables["intruder"], "behaviour": "pursuit", "pursuit_law": law, "maneuver_start_s": 1.0}
    pursuit = run_encounter(make(**tables)).log

    def rng(log):
        return np.linalg.norm(log.intruder_position_ned_m - log.host_position_ned_m, axis=1)

    closing_straight = rng(straight)[0] - rng(straight)[-1]
    closing_pursuit = rng(pursuit)[0] - rng(pursuit)[-1]
    assert closing_pursuit > closing_straight + 50.0  # > 2.5 m/s faster on average
    assert np.all(np.abs(pursuit.intruder_command_rad_s[10:, 1]) <= 0.35 + 1e-12)  # saturated


# --- 2. atmosphere ------------------------------------------------------------------------------------------------


def test_wind_drifts_lone_aircraft_by_wind_times_time_kinematic():
    calm = run_encounter(make()).log
    windy = run_encounter(make(atmosphere={"wind_north_m_s": 3.0, "wind_east_m_s": -4.0})).log
    drift = np.array([3.0, -4.0, 0.0]) * windy.t_s[:, None]
    np.testing.assert_allclose(windy.intruder_position_ned_m - calm.intruder_position_ned_m, drift, atol=1e-6)
    np.testing.assert_allclose(windy.host_position_ned_m - calm.host_position_ned_m, drift, atol=1e-3)


def test_wind_drifts_lone_aircraft_jsbsim_and_keeps_airspeed():
    tables = dict(scenario={"dynamics": "jsbsim", "duration_s": 10.0})
    calm = run_encounter(make(**tables)).log
    windy = run_encounter(make(**tables, atmosphere={"wind_east_m_s": 5.0})).log
    drift = np.array([0.0, 5.0, 0.0]) * windy.t_s[:, None]
    np.testing.assert_allclose(windy.intruder_position_ned_m - calm.intruder_position_ned_m, drift, atol=2.0)
    np.testing.assert_allclose(windy.host_position_ned_m - calm.host_position_ned_m, drift, atol=2.0)
    np.testing.assert_allclose(windy.host_airspeed_m_s, 20.0, atol=0.2)


def test_turbulence_grows_with_level_and_is_reproducible():
    def flight(level, seed=3):
        sc = make(scenario={"dynamics": "jsbsim", "duration_s": 8.0, "seed": seed}, atmosphere={"turbulence": level})
        return run_encounter(sc).log

    def spread(log):
        return float(np.std(log.host_rates_rad_s[:, 0]) + np.std(log.host_euler_rad[:, 1]))

    none, light, moderate = flight("none"), flight("light"), flight("moderate")
    assert spread(none) < spread(light) < spread(moderate)
    again = flight("moderate")
    np.testing.assert_array_equal(again.host_rates_rad_s, moderate.host_rates_rad_s)
    other = flight("moderate", seed=4)
    assert not np.array_equal(other.host_rates_rad_s, moderate.host_rates_rad_s)


# --- 3. constant-speed assumption ---------------------------------------------------------------------------------


def test_throttle_fixed_at_trim_lets_airspeed_drop_in_a_pitch_up_avoidance():
    # The intruder comes head-on 60 m below: the host pulls up (positive pitch-rate commands).
    tables = dict(intruder={"north_m": 1000.0, "east_m": 0.0, "altitude_m": 240.0})
    held = run_encounter(head_on("jsbsim", 20.0, **tables))
    free = run_encounter(head_on("jsbsim", 20.0, **tables, autopilot={"airspeed_hold": False}))
    assert np.max(free.log.saa_command_rad_s[:, 0]) > 0.1  # it did pitch up
    assert free.metrics["airspeed_excursion_m_s"] > held.metrics["airspeed_excursion_m_s"] + 0.5


# --- 4. onboard pipeline ------------------------------------------------------------------------------------------


def test_roll_compensation_hands_the_saa_the_zero_roll_bearings():
    tables = dict(autopilot={"turn_mode": "bank"}, intruder={"north_m": 1000.0, "east_m": 30.0})
    on = run_encounter(head_on("jsbsim", 12.0, saa={"roll_compensation": True}, **tables)).log
    off = run_encounter(head_on("jsbsim", 12.0, **tables)).log
    for log, compensated in ((on, True), (off, False)):
        rel = log.intruder_position_ned_m - log.host_position_ned_m
        level = np.array(
            [
                bearing_from_body(rotation_body_from_ned(0.0, th, ps) @ r)
                for (_, th, ps), r in zip(log.host_euler_rad, rel, strict=True)
            ]
        )
        banked = np.abs(log.host_euler_rad[:, 0]) > math.radians(5.0)
        seen = ~np.isnan(log.saa_bearing_rad[:, 0]) & banked
        assert seen.sum() > 10
        err = np.abs(log.saa_bearing_rad[seen] - level[seen]).max()
        assert (err < 1e-6) if compensated else (err > 1e-2)


def test_range_oracle_hands_the_true_range_and_changes_de_dt():
    base = run_encounter(head_on(duration_s=6.0)).log
    oracle = run_encounter(head_on(duration_s=6.0, saa={"range_oracle": True})).log
    true_range = np.linalg.norm(oracle.intruder_position_ned_m - oracle.host_position_ned_m, axis=1)
    np.testing.assert_allclose(oracle.oracle_range_m, true_range)
    assert np.all(np.isnan(base.oracle_range_m))
    both = ~np.isnan(base.de_dt_hat_rad_s[:, 0]) & ~np.isnan(oracle.de_dt_hat_rad_s[:, 0])
    assert both.sum() > 10
    assert not np.allclose(base.de_dt_hat_rad_s[both], oracle.de_dt_hat_rad_s[both])


def test_fixed_turn_logic_turns_away_from_an_intruder_on_the_right():
    log = run_encounter(
        head_on(duration_s=8.0, saa={"logic": "fixed_turn"}, intruder={"north_m": 1000.0, "east_m": 30.0})
    ).log
    active = log.saa_active
    assert active.any()
    np.testing.assert_allclose(log.saa_command_rad_s[active, 1], -0.35)  # intruder right -> turn left at the limit


# --- 5. assumption-violation metrics ------------------------------------------------------------------------------


def test_rate_tracking_error_matches_an_independent_recomputation():
    result = run_encounter(head_on("jsbsim", 12.0, autopilot={"turn_mode": "bank"}))
    log = result.log
    errs = []
    for k in range(len(log.t_s) - 1):
        if log.saa_active[k]:
            dq = log.command_rad_s[k, 0] - log.host_rates_rad_s[k + 1, 1]
            dr = log.command_rad_s[k, 1] - log.host_rates_rad_s[k + 1, 2]
            errs.append((dq, dr))
    errs = np.array(errs)
    assert len(errs) > 10
    m = result.metrics
    assert m["rate_error_rms_rad_s"] == pytest.approx(math.sqrt(np.mean(np.sum(errs**2, axis=1))), rel=1e-12)
    assert m["rate_error_max_rad_s"] == pytest.approx(np.max(np.hypot(errs[:, 0], errs[:, 1])), rel=1e-12)
    assert m["pitch_rate_error_rms_rad_s"] == pytest.approx(math.sqrt(np.mean(errs[:, 0] ** 2)), rel=1e-12)
    assert m["max_roll_rad"] == pytest.approx(np.max(np.abs(log.host_euler_rad[:, 0])))
    assert m["max_roll_rad"] > math.radians(3.0)  # bank mode violates zero roll, and the metric says so
    assert compute_metrics(log)["rate_error_rms_rad_s"] == m["rate_error_rms_rad_s"]


def test_rate_tracking_error_is_nan_without_avoidance():
    m = run_encounter(make()).metrics
    assert math.isnan(m["rate_error_rms_rad_s"]) and math.isnan(m["rate_error_max_rad_s"])


# --- 6. the same options as study arm overrides -------------------------------------------------------------------


def arms(**data):
    return parse_arms("study.toml", data, 5)


def test_stress_overrides_are_accepted_and_reach_the_scenario():
    from study.mc.flight import encounter_scenario, saa_params

    overrides = {
        "saa.logic": "constant_bearing",
        "saa.roll_compensation": True,
        "saa.range_oracle": True,
        "autopilot.airspeed_hold": False,
        "intruder.behaviour": "climbing",
        "intruder.vertical_rate_m_s": 2.0,
        "intruder.maneuver_start_s": 5,
        "atmosphere.wind_east_m_s": -3,
        "atmosphere.turbulence": "light",
        "sensor.dropout_probability": 0.1,
        "sensor.distortion_enabled": True,
        "sensor.preset": "pinhole",
        "sensor.latency_s": 0.1,
        "sensor.frame_rate_hz": 20.0,
        "sensor.max_detection_range_m": 900.0,
        "sensor.false_alarm_rate_per_frame": 0.01,
        "sensor.pixel_noise_px": 2.0,
    }
    out = arms(arm=[{"name": "stress", "overrides": overrides}])
    arm = out[1]
    assert arm["overrides"]["saa.roll_compensation"] is True  # booleans stay booleans
    assert saa_params(arm).saa_rate_hz == 20.0
    record = {
        "encounter_index": 0,
        "duration_s": 10.0,
        "flight": {"dynamics": "jsbsim"},
        "host": {
            "aircraft": "host_uav",
            "position_ned_m": [0.0, 0.0, -300.0],
            "heading_rad": 0.0,
            "flight_path_rad": 0.0,
            "airspeed_m_s": 20.0,
        },
        "intruder": {
            "aircraft": "host_uav",
            "position_ned_m": [1000.0, 0.0, -300.0],
            "heading_rad": 3.14,
            "flight_path_rad": 0.0,
            "airspeed_m_s": 20.0,
        },
    }
    sc = encounter_scenario(record, arm, seed=1)
    assert (sc.logic, sc.roll_compensation, sc.range_oracle, sc.airspeed_hold) == (
        "constant_bearing",
        True,
        True,
        False,
    )
    assert sc.intruder_behaviour == "climbing" and sc.intruder_maneuver.vertical_rate_m_s == 2.0
    assert sc.atmosphere.wind_ned_m_s == (0.0, -3.0, 0.0) and sc.atmosphere.turbulence == "light"
    assert sc.sensor.dropout_probability == 0.1 and sc.sensor.latency_s == 0.1


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"saa.logic": "magic"}, "saa.logic.*constant_bearing"),
        ({"intruder.behaviour": "zigzag"}, "intruder.behaviour.*pursuit"),
        ({"intruder.turn_rate_deg_s": 99.0}, "intruder.turn_rate_deg_s.*-30 .. 30"),
        ({"atmosphere.wind_north_m_s": 40.0}, "atmosphere.wind_north_m_s.*-20 .. 20"),
        ({"atmosphere.turbulence": "severe"}, "atmosphere.turbulence.*moderate"),
        ({"autopilot.airspeed_hold": 1}, "airspeed_hold.*true or false"),
        ({"sensor.dropout_probability": 2.0}, r"sensor.dropout_probability.*\[0, 1\]"),
        ({"sensor.width_px": 0}, "width_px"),
    ],
)
def test_bad_stress_overrides_name_the_field_and_what_is_allowed(overrides, match):
    with pytest.raises(ValueError, match=match):
        arms(arm=[{"name": "bad", "overrides": overrides}])


STUDY = """
[study]
seed = 1
encounters = 2
[host]
aircraft = "host_uav"
position_ned_m = [0.0, 0.0, -300.0]
heading_rad = 0.0
airspeed_m_s = 20.0
[encounter]
miss_horizontal_m = 0.0
miss_vertical_m = 0.0
time_to_cpa_s = 30.0
relative_heading_rad = 3.14
intruder_aircraft = "%s"
intruder_airspeed_m_s = %s
intruder_vertical_rate_m_s = 0.0
[flight]
dynamics = "%s"
"""


UNFLYABLE = [
    ("host_uav", 20.0, "kinematic", ("autopilot.airspeed_hold", False), "airspeed_hold = false needs a throttle"),
    ("host_uav", 20.0, "kinematic", ("atmosphere.turbulence", "light"), 'turbulence = "light" is not modelled'),
    ("host_uav", 20.0, "kinematic", ("autopilot.turn_mode", "bank"), 'turn_mode = "bank" needs a bank angle'),
    ("c172p", 50.0, "jsbsim", ("intruder.behaviour", "pursuit"), '"pursuit" needs a rate autopilot.*c172p'),
    ("c172p", 50.0, "jsbsim", ("atmosphere.wind_east_m_s", 4.0), "wind_east_m_s = 4 needs .*rate autopilot.*c172p"),
]


def _arm_text(option, value):
    shown = {True: "true", False: "false"}.get(value, f'"{value}"' if isinstance(value, str) else value)
    return f'[[arm]]\nname = "x"\noverrides = {{ "{option}" = {shown} }}\n'


@pytest.mark.parametrize("aircraft, speed, dynamics, override, match", UNFLYABLE)
def test_study_file_refuses_what_its_flight_model_cannot_fly(aircraft, speed, dynamics, override, match):
    with pytest.raises(StudyError, match="^study.toml: arm 'x': .*" + match):
        parse_study("study.toml", STUDY % (aircraft, speed, dynamics) + _arm_text(*override))


@pytest.mark.parametrize("aircraft, speed, dynamics, override, match", UNFLYABLE)
def test_an_unflyable_arm_gets_one_message_from_the_study_file_and_from_its_flight(
    aircraft, speed, dynamics, override, match
):
    """The study file's check and the builder of the arm's flights (study.mc.flight -> build_scenario ->
    check_flyable) apply the same rules (study.encounter.flyable): the same message, each with its own prefix."""
    from study.mc.flight import encounter_scenario
    from study.mc.sampling import sample_encounter

    with pytest.raises(StudyError) as refused:
        parse_study("study.toml", STUDY % (aircraft, speed, dynamics) + _arm_text(*override))
    record = sample_encounter(parse_study("study.toml", STUDY % (aircraft, speed, dynamics)), 0)
    arm = {"arm_id": 1, "name": "x", "saa_enabled": True, "overrides": dict([override])}
    with pytest.raises(ScenarioError, match="^arm 'x': .*" + match) as built:
        encounter_scenario(record, arm, seed=0)
    assert str(refused.value) == f"study.toml: {built.value}"
    # and the same option at its default flies in both
    arm["overrides"] = {}
    assert encounter_scenario(record, arm, seed=0).dynamics == dynamics


def test_study_file_accepts_stress_tables_as_base_overrides():
    text = STUDY % ("host_uav", 20.0, "jsbsim")
    text += '[atmosphere]\nturbulence = "moderate"\n[intruder]\nbehaviour = "turning"\n'
    study = parse_study("study.toml", text)
    assert study.arms[1]["overrides"]["atmosphere.turbulence"] == "moderate"
    assert study.arms[1]["overrides"]["intruder.behaviour"] == "turning"
    # the unequipped reference flies in the same world (risk ratios compare like with like), without SAA settings
    assert study.arms[0]["overrides"] == {"atmosphere.turbulence": "moderate", "intruder.behaviour": "turning"}


def test_latency_compensation_keeps_late_detections_in_the_track():
    """0.2 s latency during the avoidance turn: uncompensated, the stale bearings fail the estimator's gate and
    the track is lost (fresh envelopes, NMAC); compensated, the encounter flies as with no latency."""
    import dataclasses as dc

    from saa_core.params import SAAParams
    from study.encounter.engine import run_encounter as fly
    from study.encounter.scenario import load_scenario as load

    # The head-on under the library's default reading (path after the end, per-update gains): its turns are fast
    # enough (0.3 rad/s) for 0.2 s of latency to matter; the shipped reference reading turns ten times slower.
    sc = load("paper-1-head-on")
    intruder = dc.replace(sc.intruder, position_ned_m=(1500.0, *sc.intruder.position_ned_m[1:]))
    sensor = dc.replace(sc.sensor, max_detection_range_m=math.inf)
    sc = dc.replace(sc, duration_s=45.0, intruder=intruder, sensor=sensor, saa=SAAParams(d_min_m=150.0))
    late = dc.replace(sc, sensor=dc.replace(sc.sensor, latency_s=0.2))
    stale = dc.replace(late, saa=dc.replace(late.saa, compensate_latency=False))
    base, on, off = fly(sc), fly(late), fly(stale)
    assert abs(on.metrics["min_separation_m"] - base.metrics["min_separation_m"]) < 20.0
    assert off.metrics["min_separation_m"] < 0.25 * on.metrics["min_separation_m"]
    assert off.log.mode.count("DONE") > on.log.mode.count("DONE")


def test_study_manoeuvre_can_be_timed_from_each_encounters_closest_approach():
    from pathlib import Path

    from study.mc.flight import encounter_scenario
    from study.mc.sampling import sample_encounter
    from study.mc.studyfile import parse_study

    text = (Path(__file__).resolve().parent.parent / "study" / "studies" / "stress.toml").read_text()
    study = parse_study("stress.toml", text)
    arm = next(a for a in study.arms if a["name"].startswith("intruder: turning") and a["saa_enabled"])
    for i in range(3):
        rec = sample_encounter(study, i)
        sc = encounter_scenario(rec, arm, rec["flight_seed"])
        assert sc.intruder_behaviour == "turning"
        assert sc.intruder_maneuver.maneuver_start_s == pytest.approx(rec["geometry"]["time_to_cpa_s"] - 10.0)


def test_late_detections_are_derotated_with_the_roll_at_capture():
    """Bank mode, roll compensation and 0.2 s latency: the bearing handed to the SAA at frame k is the level-frame
    bearing of frame k - 2, when it was captured (de-rotated with the roll of then, not of now)."""
    tables = dict(
        autopilot={"turn_mode": "bank"}, intruder={"north_m": 1000.0, "east_m": 30.0}, sensor={"latency_s": 0.2}
    )
    log = run_encounter(head_on("jsbsim", 12.0, saa={"roll_compensation": True}, **tables)).log
    rel = log.intruder_position_ned_m - log.host_position_ned_m
    level = np.array(
        [
            bearing_from_body(rotation_body_from_ned(0.0, th, ps) @ r)
            for (_, th, ps), r in zip(log.host_euler_rad, rel, strict=True)
        ]
    )
    roll_changing = np.abs(np.diff(log.host_euler_rad[:, 0], prepend=0.0)) > math.radians(0.5)
    seen = ~np.isnan(log.saa_bearing_rad[:, 0])
    seen[:2] = False
    rows = np.nonzero(seen & roll_changing)[0]
    assert rows.size > 5
    np.testing.assert_allclose(log.saa_bearing_rad[rows], level[rows - 2], atol=1e-6)


def test_level_frame_view_is_the_body_cameras_view():
    """A level-frame bearing is in view exactly when the body bearing it came from is in the image."""
    from saa_core.camera import PinholeCamera
    from saa_core.derotation import LevelFrameView, derotate_roll
    from saa_core.types import Bearing, OwnState

    camera, rng = PinholeCamera(), np.random.default_rng(3)
    view = LevelFrameView(camera)
    agree = 0
    for _ in range(2000):
        roll = rng.uniform(-0.7, 0.7)
        az, el = rng.uniform(-1.2, 1.2), rng.uniform(-0.9, 0.9)
        own = OwnState(0.0, np.zeros(3), np.array([20.0, 0, 0]), roll, 0.05, 0.0, np.zeros(3))
        level, _ = derotate_roll(Bearing(0.0, az, el), own)
        view.roll_rad = roll
        assert view.in_view(level.azimuth_rad, level.elevation_rad) == camera.in_view(az, el)
        agree += camera.in_view(az, el)
    assert 300 < agree < 1700  # both inside and outside cases were exercised
