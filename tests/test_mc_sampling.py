"""Encounter sampling: straight-line geometry against the closed-form CPA, seeds alone vs in a batch."""

import math
from pathlib import Path

import numpy as np
import pytest

from study.encounter.metrics import WELL_CLEAR_HORIZONTAL_M
from study.mc.runner import fly_one
from study.mc.sampling import aircraft_init, is_non_threatening, sample_encounter, sample_encounters
from study.mc.source import StudySource
from study.mc.studyfile import StudyError, load_study, parse_study

ROOT = Path(__file__).resolve().parents[1]

BASE = """
[study]
seed = 7
encounters = 200
non_threatening_fraction = 0.2
[host]
aircraft = "host_uav"
position_ned_m = [100.0, -50.0, -150.0]
heading_rad = {dist = "uniform", low = -3.1, high = 3.1}
flight_path_rad = 0.02
airspeed_m_s = {dist = "uniform", low = 18.0, high = 22.0}
[encounter]
miss_horizontal_m = {dist = "uniform", low = -300.0, high = 300.0}
miss_vertical_m = {dist = "normal", mean = 0.0, std = 30.0}
time_to_cpa_s = {dist = "uniform", low = 10.0, high = 60.0}
DIRECTION
intruder_aircraft = {dist = "choice", values = ["host_uav", "c172p"], weights = [1, 1]}
intruder_airspeed_m_s = {dist = "uniform", low = 15.0, high = 55.0}
intruder_vertical_rate_m_s = {dist = "uniform", low = -3.0, high = 3.0}
[non_threatening]
miss_horizontal_m = {dist = "uniform", low = 700.0, high = 2000.0}
"""


def study(direction='relative_heading_rad = {dist = "uniform", low = -3.14, high = 3.14}', extra=""):
    return parse_study("test.toml", BASE.replace("DIRECTION", direction) + extra)


def closed_form_cpa(p_h0, v_h, p_i0, v_i):
    """Horizontal CPA of two straight lines: t* = -(r0 . w) / |w|^2 on the horizontal relative motion."""
    r0 = np.asarray(p_i0) - np.asarray(p_h0)
    w = np.asarray(v_i) - np.asarray(v_h)
    t = -(r0[:2] @ w[:2]) / (w[:2] @ w[:2])
    r = r0 + w * t
    return t, math.hypot(r[0], r[1]), -r[2]


@pytest.mark.parametrize(
    "direction",
    [
        'relative_heading_rad = {dist = "uniform", low = -3.14, high = 3.14}',
        'approach_bearing_rad = {dist = "uniform", low = -1.5, high = 1.5}',
    ],
)
def test_back_propagated_states_meet_the_sampled_miss_at_the_sampled_time(direction):
    s = study(direction)
    for rec in sample_encounters(s, 60):
        host, intr = aircraft_init(rec["host"]), aircraft_init(rec["intruder"])
        g = rec["geometry"]
        t, horiz, vert = closed_form_cpa(
            host.position_ned_m, host.velocity_ned_m_s(), intr.position_ned_m, intr.velocity_ned_m_s()
        )
        assert t == pytest.approx(g["time_to_cpa_s"], abs=1e-9)
        assert horiz == pytest.approx(abs(g["miss_horizontal_m"]), abs=1e-6)
        assert vert == pytest.approx(g["miss_vertical_m"], abs=1e-6)
        # flying forward to t_cpa on the straight lines gives the miss vector itself
        r = np.add(intr.position_ned_m, intr.velocity_ned_m_s() * t) - np.add(
            host.position_ned_m, host.velocity_ned_m_s() * t
        )
        assert np.linalg.norm(r) == pytest.approx(math.hypot(g["miss_horizontal_m"], g["miss_vertical_m"]), abs=1e-6)
        # the intruder's climb is its sampled vertical rate
        assert -intr.velocity_ned_m_s()[2] == pytest.approx(g["intruder_vertical_rate_m_s"], abs=1e-9)


def test_approach_bearing_is_the_direction_the_intruder_closes_from():
    s = study('approach_bearing_rad = {dist = "uniform", low = -1.5, high = 1.5}')
    for rec in sample_encounters(s, 40):
        host, intr = aircraft_init(rec["host"]), aircraft_init(rec["intruder"])
        w = intr.velocity_ned_m_s() - host.velocity_ned_m_s()
        bearing = math.atan2(-w[1], -w[0]) - host.heading_rad
        assert math.remainder(bearing - rec["geometry"]["approach_bearing_rad"], 2 * math.pi) == pytest.approx(
            0.0, abs=1e-9
        )


def test_head_on_sign_convention():
    """Host north, intruder south, positive miss puts the intruder on the host's right (east) at CPA."""
    text = BASE.replace("DIRECTION", "relative_heading_rad = 3.141592653589793")
    text = text.replace('heading_rad = {dist = "uniform", low = -3.1, high = 3.1}', "heading_rad = 0.0")
    text = text.replace(
        'miss_horizontal_m = {dist = "uniform", low = -300.0, high = 300.0}', "miss_horizontal_m = 50.0"
    )
    rec = sample_encounter(parse_study("t.toml", text), 0)
    host, intr = aircraft_init(rec["host"]), aircraft_init(rec["intruder"])
    t = rec["geometry"]["time_to_cpa_s"]
    r = np.add(intr.position_ned_m, intr.velocity_ned_m_s() * t) - np.add(
        host.position_ned_m, host.velocity_ned_m_s() * t
    )
    assert r[1] == pytest.approx(50.0, abs=1e-6) and r[0] == pytest.approx(0.0, abs=1e-6)


def test_encounter_alone_equals_encounter_in_a_batch():
    s = study()
    batch = sample_encounters(s, 30)
    for i in (0, 7, 29):
        assert sample_encounter(s, i) == batch[i]
    # and a batch that starts elsewhere gives the same encounters
    assert sample_encounters(s, 5, start=25) == batch[25:30]
    # the child seed sequence is SeedSequence(seed).spawn(n)[i]
    spawned = np.random.SeedSequence(7).spawn(30)[29]
    geometry_ss, flight_ss = spawned.spawn(2)
    assert batch[29]["flight_seed"] == int(flight_ss.generate_state(1, np.uint32)[0])


def test_encounters_differ_and_seeds_differ():
    recs = sample_encounters(study(), 50)
    assert len({r["flight_seed"] for r in recs}) == 50
    assert len({r["geometry"]["miss_horizontal_m"] for r in recs}) == 50


def test_non_threatening_share_is_exact_and_misses_widely():
    recs = sample_encounters(study(), 200)
    flagged = [r for r in recs if not r["threatening"]]
    assert len(flagged) == 40  # 20 % of 200, by index
    assert all(abs(r["geometry"]["miss_horizontal_m"]) >= 700.0 for r in flagged)
    assert all(abs(r["geometry"]["miss_horizontal_m"]) <= 300.0 for r in recs if r["threatening"])
    assert [i for i in range(10) if is_non_threatening(i, 0.2)] == [4, 9]


def test_non_threatening_inside_well_clear_is_refused():
    text = BASE.replace("DIRECTION", "relative_heading_rad = 3.0").replace(
        "low = 700.0, high = 2000.0", f"low = 100.0, high = {WELL_CLEAR_HORIZONTAL_M + 10}"
    )
    with pytest.raises(StudyError, match=r"test.toml: \[non_threatening\]"):
        parse_study("test.toml", text)


def test_unknown_fields_and_bad_toml_name_the_file():
    with pytest.raises(StudyError, match=r"t.toml: \[encounter\]: unknown field\(s\) \['miss_lateral_m'\]"):
        parse_study("t.toml", BASE.replace("DIRECTION", "relative_heading_rad = 3.0\nmiss_lateral_m = 1.0"))
    with pytest.raises(StudyError, match="t.toml: not valid TOML"):
        parse_study("t.toml", BASE.replace("DIRECTION", "relative_heading_rad = 3.0\nmiss_vertical_m = 1.0"))


@pytest.mark.parametrize(
    "line, field",
    [
        ('time_to_cpa_s = {dist = "uniform", low = 10.0, high = 6000.0}', "time_to_cpa_s"),
        ('time_to_cpa_s = {dist = "gamma", k = 2.0}', "time_to_cpa_s"),
        ('time_to_cpa_s = {dist = "uniform", low = 30.0, high = 10.0}', "time_to_cpa_s"),
    ],
)
def test_bad_distributions_name_the_file_and_field(line, field):
    text = BASE.replace("DIRECTION", "relative_heading_rad = 3.0").replace(
        'time_to_cpa_s = {dist = "uniform", low = 10.0, high = 60.0}', line
    )
    with pytest.raises(StudyError, match=rf"t.toml: \[encounter\] {field}"):
        parse_study("t.toml", text)


def test_both_direction_fields_are_refused():
    with pytest.raises(StudyError, match="exactly one of relative_heading_rad and approach_bearing_rad"):
        study("relative_heading_rad = 3.0\napproach_bearing_rad = 0.0")


def test_both_study_kinds_are_study_sources_that_the_runner_asks_alike():
    """A sampled study and an encounter set answer the runner's questions the same way (``StudySource``): encounter
    ``i`` is the one its own builder makes, a task's copy of the study builds the same one, and a run keeps it."""
    studies = ROOT / "study" / "studies"
    sampled, encounter_set = load_study(studies / "example.toml"), load_study(studies / "uncor.toml")
    assert sampled.record(2) == sample_encounter(sampled, 2) and not sampled.ships_records
    assert not encounter_set.ships_records  # the MIT LL model: every worker rebuilds encounter i from the seed
    for study in (sampled, encounter_set):
        assert isinstance(study, StudySource)
        assert study.for_tasks().record(2) == study.record(2)
        run = fly_one(study, 2, study.arms[1], "tests.test_mc_flights:fake_fly")
        assert run.ok and run.record == study.record(2) and run.seed == study.record(2)["flight_seed"]
