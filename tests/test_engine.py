"""The closed-loop engine: reproducibility, logging, outcomes, and the typed end of a diverged aircraft."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from study.encounter.engine import Outcome, run_encounter
from study.encounter.scenario import load_scenario
from study.world.flight.vehicle import AircraftInit
from tests.conftest import assert_same_flight, moved_values


@pytest.fixture(scope="module")
def head_on():
    # The former near-ideal detector (p50 0.5 px), which sees the intruder from the first frame: these tests are
    # about the engine. With the scenario's calibrated detector the head-on is an NMAC (separation_gold.toml).
    scenario = load_scenario("paper-1-head-on")
    near_ideal = dataclasses.replace(scenario.sensor, profile="", detection_p50_px=0.5, detection_scale_px=0.1)
    return dataclasses.replace(scenario, sensor=near_ideal, duration_s=20.0)


def test_same_seed_same_flight_in_one_process(head_on):
    a, b = run_encounter(head_on), run_encounter(head_on)
    assert_same_flight(a, b)


def test_another_seed_changes_only_the_noise(head_on):
    a, b = run_encounter(head_on, seed=1), run_encounter(head_on, seed=2)
    assert not np.array_equal(a.log.detection_px, b.log.detection_px)
    # Same initial state: the first frame's true geometry is identical.
    np.testing.assert_array_equal(a.log.true_bearing_rad[0], b.log.true_bearing_rad[0])


def test_log_is_one_row_per_frame_and_consistent_with_the_metrics(head_on):
    r = run_encounter(head_on)
    n = int(head_on.duration_s * head_on.sensor.frame_rate_hz) + 1
    assert r.log.t_s.shape == (n,) and len(r.log.mode) == n
    assert r.log.host_position_ned_m.shape == (n, 3)
    raw_min = np.min(np.linalg.norm(r.log.intruder_position_ned_m - r.log.host_position_ned_m, axis=1))
    assert r.metrics["min_separation_m"] <= raw_min + 1e-9  # refined inside frames, never above the samples
    assert set(r.log.surfaces) == {"elevator_rad", "aileron_rad", "rudder_rad", "throttle_norm"}
    # SAA commands are flown exactly when the supervisor is active; otherwise the path follower's.
    active = r.log.saa_active
    np.testing.assert_array_equal(r.log.command_rad_s[active], r.log.saa_command_rad_s[active])
    assert np.all(np.isfinite(r.log.command_rad_s))


def test_unequipped_is_a_collision_and_equipped_is_not(head_on):
    full = dataclasses.replace(head_on, duration_s=45.0)
    assert run_encounter(full, saa_enabled=False).outcome is Outcome.NMAC
    on = run_encounter(full, saa_enabled=True)
    assert on.outcome is Outcome.COMPLETED and on.metrics["maneuvered"]


def test_ground_contact_ends_the_encounter_as_diverged_with_a_typed_error(head_on):
    # Planned path descending at 10 deg from 60 m: the path follower flies the host into the ground.
    host = AircraftInit("host_uav", (0.0, 0.0, -60.0), 0.0, -0.1745, 20.0)
    sc = dataclasses.replace(head_on, host=host, duration_s=30.0)
    r = run_encounter(sc, saa_enabled=False)
    assert r.outcome is Outcome.DIVERGED and r.metrics["outcome"] == "diverged"
    assert r.failure is not None and r.failure.aircraft_name == "host" and 0.0 < r.failure.t_s < 30.0
    assert "host" in r.error
    assert r.log.t_s[-1] <= r.failure.t_s + 0.1  # the log stops at the divergence


@pytest.mark.parametrize(
    "study, arms",
    [
        ("example.toml", None),  # every arm: skid and bank, the calibrated and the near-ideal detector
        (
            "stress.toml",
            ("turn: bank + roll compensation", "range: oracle (true range)", "atmosphere: crosswind 8 m/s"),
        ),
    ],
)
def test_metrics_only_recorder_gives_the_metrics_of_the_full_log(study, arms):
    """The Monte Carlo's metrics-only log: every metric identical (bit for bit) to the full log's, on encounters
    with and without an avoidance, both intruder models and the stress options that change the logged signals."""
    from study.mc.flight import encounter_scenario
    from study.mc.sampling import sample_encounter
    from study.mc.studyfile import load_study

    st = load_study(Path(__file__).resolve().parents[1] / "study" / "studies" / study)
    chosen = [a for a in st.arms if arms is None or a["name"] in arms]
    assert len(chosen) == (len(st.arms) if arms is None else len(arms))
    models, manoeuvred = set(), set()
    for index in (0, 1) if arms is None else (0,):  # a c172p and a host_uav conflict
        record = sample_encounter(st, index)
        for arm in chosen if index == 0 else chosen[:2]:
            sc = encounter_scenario(record, arm, int(record["flight_seed"]))
            sc = dataclasses.replace(sc, duration_s=min(sc.duration_s, 32.0))  # the avoidance, a shorter return
            full = run_encounter(sc, seed=int(record["flight_seed"]))
            lean = run_encounter(sc, seed=int(record["flight_seed"]), metrics_only=True)
            assert lean.outcome is full.outcome
            moved = moved_values(full.metrics.as_dict(), lean.metrics.as_dict())
            assert not moved, f"{study} encounter {index} arm {arm['name']}: {moved}"
            models.add(sc.intruder.aircraft)
            manoeuvred.add(bool(full.metrics.maneuvered))
    assert manoeuvred == {True, False} or arms is not None
    assert arms is not None or models == {"host_uav", "c172p"}
