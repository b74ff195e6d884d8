"""Scenario files: shipped ones load; malformed ones name the file, the field and the allowed range."""

import math
from pathlib import Path

import pytest

from study.encounter.scenario import SCENARIO_DIR, ScenarioError, load_scenario
from tests.conftest import HEAD_ON_SCENARIO

GOOD = HEAD_ON_SCENARIO  # the shared minimal scenario (tests/conftest.py)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def test_minimal_scenario_loads_in_si(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    assert sc.host.position_ned_m == (0.0, 0.0, -300.0)
    assert sc.intruder.heading_rad == pytest.approx(math.pi)
    assert sc.saa_enabled and sc.turn_mode == "skid"


@pytest.mark.parametrize(
    "old, new, words",
    [
        ("airspeed_m_s = 20.0\n\n[intruder]", "airspeed_m_s = -3.0\n\n[intruder]", ["[host]", "airspeed_m_s", "10"]),
        ('dynamics = "kinematic"', 'dynamics = "rocket"', ["[scenario]", "dynamics", "jsbsim"]),
        ("span_m = 2.9", "span_m = 2.9\nwingspan = 3", ["[intruder]", "wingspan"]),
        ("span_m = 2.9", "", ["[intruder]", "span_m", "missing"]),
        ("duration_s = 30.0", "duration_s = nan", ["duration_s", "3600"]),
    ],
)
def test_bad_field_is_named_with_its_file_and_range(tmp_path, old, new, words):
    path = _write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message


def test_bad_saa_parameter_names_the_table(tmp_path):
    path = _write(tmp_path, GOOD + "\n[saa]\nr0_rad = -1.0\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(path) in str(info.value) and "[saa]" in str(info.value) and "r0_rad" in str(info.value)


def test_not_toml_is_a_clear_error(tmp_path):
    path = _write(tmp_path, "[scenario\nname=")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)


@pytest.mark.parametrize("path", sorted(SCENARIO_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_scenarios_load(path):
    sc = load_scenario(path)
    assert sc.duration_s > 0


@pytest.mark.parametrize("name", ["paper-1-head-on", "paper-2-crossing", "crossing-90-known-failure"])
def test_scenario_geometry_is_an_exact_collision_course(name):
    """Flown straight, host and intruder meet: closed-form CPA of two constant-velocity lines is ~0 m."""
    import numpy as np

    sc = load_scenario(name)
    p = np.subtract(sc.intruder.position_ned_m, sc.host.position_ned_m)
    v = sc.intruder.velocity_ned_m_s() - sc.host.velocity_ned_m_s()
    t_cpa = -float(p @ v) / float(v @ v)
    assert 0.0 < t_cpa < sc.duration_s
    assert np.linalg.norm(p + v * t_cpa) < 0.5


# --- stress options (docs/stress-options.md) ------------------------------------------------------------------------


def test_stress_options_default_to_the_papers_assumptions(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    assert sc.intruder_behaviour == "straight" and sc.atmosphere.calm
    assert (sc.logic, sc.roll_compensation, sc.range_oracle) == ("envelope", False, False)


def test_stress_options_load_in_si(tmp_path):
    text = GOOD.replace(
        "span_m = 2.9", 'span_m = 2.9\nbehaviour = "turning"\nturn_rate_deg_s = -6.0\nmaneuver_start_s = 4.0'
    )
    text += "\n[atmosphere]\nwind_north_m_s = 3.0\nwind_east_m_s = -2.0\n"
    text += '\n[saa]\nlogic = "fixed_turn"\nroll_compensation = true\nrange_oracle = true\nd_min_m = 120.0\n'
    sc = load_scenario(_write(tmp_path, text))
    assert sc.intruder_behaviour == "turning"
    assert sc.intruder_maneuver.turn_rate_rad_s == pytest.approx(math.radians(-6.0))
    assert sc.intruder_maneuver.maneuver_start_s == 4.0
    assert sc.atmosphere.wind_ned_m_s == (3.0, -2.0, 0.0) and sc.atmosphere.turbulence == "none"
    assert (sc.logic, sc.roll_compensation, sc.range_oracle) == ("fixed_turn", True, True)
    assert sc.saa.d_min_m == 120.0  # the pipeline keys are popped, the rest still reaches SAAParams


@pytest.mark.parametrize(
    "extra, words",
    [
        ('[intruder]\nbehaviour = "zigzag"', ["[intruder]", "behaviour", "turning", "pursuit"]),
        ('[intruder]\nbehaviour = "turning"\nturn_rate_deg_s = 90.0', ["[intruder]", "turn_rate_deg_s", "30"]),
        ('[intruder]\npursuit_law = "psychic"', ["[intruder]", "pursuit_law", "lead"]),
        ("[atmosphere]\nwind_east_m_s = 50.0", ["[atmosphere]", "wind_east_m_s", "20"]),
        ('[atmosphere]\nturbulence = "severe"', ["[atmosphere]", "turbulence", "moderate"]),
        ("[atmosphere]\ngusts = 1", ["[atmosphere]", "gusts", "wind_north_m_s"]),
        ('[atmosphere]\nturbulence = "light"', ["atmosphere.turbulence", "kinematic", '"none"']),
        ('[saa]\nlogic = "magic"', ["[saa]", "logic", "fixed_turn", "constant_bearing"]),
        ('[saa]\nrange_oracle = "yes"', ["[saa]", "range_oracle", "true or false"]),
        ("[autopilot]\nairspeed_hold = false", ["autopilot.airspeed_hold", "kinematic", "allowed true"]),
        ('[autopilot]\nturn_mode = "bank"', ["autopilot.turn_mode", "zero roll", '"skid"']),
    ],
)
def test_bad_stress_option_names_file_field_and_allowed(tmp_path, extra, words):
    table, _, body = extra.partition("\n")
    text = GOOD
    if table == "[intruder]":  # extend the existing table
        text = GOOD.replace("span_m = 2.9", "span_m = 2.9\n" + body)
    else:
        text = GOOD + "\n" + extra + "\n"
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, text))
    message = str(info.value)
    assert "case.toml" in message
    for word in words:
        assert word in message


@pytest.mark.parametrize("extra", ['behaviour = "pursuit"', None])
def test_c172p_intruder_flies_only_straight_in_steady_air(tmp_path, extra):
    text = (
        GOOD.replace('dynamics = "kinematic"', 'dynamics = "jsbsim"')
        .replace(
            "north_m = 1000.0\neast_m = 0.0\naltitude_m = 300.0\nheading_deg = 180.0\nflight_path_deg = 0.0\n"
            "airspeed_m_s = 20.0",
            "north_m = 1000.0\neast_m = 0.0\naltitude_m = 300.0\nheading_deg = 180.0\n"
            "flight_path_deg = 0.0\nairspeed_m_s = 50.0",
        )
        .replace('aircraft = "host_uav"\nnorth_m = 1000.0', 'aircraft = "c172p"\nnorth_m = 1000.0')
    )
    if extra:
        text = text.replace("span_m = 2.9", "span_m = 2.9\n" + extra)
        field = "behaviour"
    else:
        text += "\n[atmosphere]\nwind_north_m_s = 5.0\n"
        field = "wind"
    with pytest.raises(ScenarioError, match=f"case.toml.*{field}.*c172p"):
        load_scenario(_write(tmp_path, text))
