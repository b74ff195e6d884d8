"""Arms: explicit, grid and sampled sweeps; validation names the file and the field."""

import pytest

from study.mc.arms import parse_arms


def arms(**data):
    return parse_arms("study.toml", data, 5)


def test_unequipped_is_always_first_and_default_arm_exists():
    a = arms()
    assert [x["name"] for x in a] == ["unequipped", "equipped"]
    assert a[0]["saa_enabled"] is False and a[1]["saa_enabled"] is True and a[1]["overrides"] == {}


def test_grid_is_the_cartesian_product_with_base_overrides():
    a = arms(
        saa={"d_min_m": 120.0},
        sweep={"mode": "grid", "parameters": {"saa.r0_rad": [0.05, 0.1, 0.2], "autopilot.turn_mode": ["skid", "bank"]}},
    )
    assert len(a) == 1 + 6 and [x["arm_id"] for x in a] == list(range(7))
    combos = {(x["overrides"]["saa.r0_rad"], x["overrides"]["autopilot.turn_mode"]) for x in a[1:]}
    assert combos == {(r, m) for r in (0.05, 0.1, 0.2) for m in ("skid", "bank")}
    assert all(x["overrides"]["saa.d_min_m"] == 120.0 for x in a[1:])


def test_sampled_sweep_is_seeded_and_within_the_law():
    sweep = {"mode": "sample", "n_arms": 5, "parameters": {"saa.lambda1": {"dist": "uniform", "low": 0.1, "high": 0.3}}}
    a, b = arms(sweep=sweep), arms(sweep=sweep)
    assert a == b and len(a) == 6
    values = [x["overrides"]["saa.lambda1_1_s"] for x in a[1:]]
    assert all(0.1 <= v <= 0.3 for v in values) and len(set(values)) == 5
    assert parse_arms("study.toml", {"sweep": sweep}, 6) != a


@pytest.mark.parametrize(
    "data, match",
    [
        (
            {"sweep": {"parameters": {"saa.r00_rad": [0.1]}}},
            r"study.toml: \[sweep\] parameters.*unknown parameter "
            r"'saa.r00_rad'",
        ),
        (
            {"arm": [{"name": "x", "overrides": {"sensor.pixel_noise_px": -1.0}}]},
            r"study.toml: \[\[arm\]\] #1 overrides sensor.pixel_noise_px.*\[0, 1000\]",
        ),
        ({"autopilot": {"turn_mode": "roll"}}, r"study.toml: \[autopilot\] autopilot.turn_mode.*skid"),
        ({"arm": [{"name": "x", "overrides": {"saa.r0_rad": 0.5}}]}, r"study.toml: arm 'x'.*r_th_rad"),
        ({"arm": [{"name": "unequipped"}]}, "used twice"),
        ({"sweep": {"mode": "sample", "parameters": {"saa.r0_rad": 0.1}}}, r"n_arms"),
    ],
)
def test_bad_arms_raise_value_error_naming_file_and_field(data, match):
    with pytest.raises(ValueError, match=match):
        arms(**data)


RECORD = {
    "encounter_index": 0,
    "duration_s": 6.0,
    "flight": {"dynamics": "kinematic"},
    "host": {
        "aircraft": "kinematic",
        "position_ned_m": [0.0, 0.0, -100.0],
        "heading_rad": 0.0,
        "flight_path_rad": 0.0,
        "airspeed_m_s": 20.0,
    },
    "intruder": {
        "aircraft": "kinematic",
        "position_ned_m": [600.0, 0.0, -100.0],
        "heading_rad": 3.14159,
        "flight_path_rad": 0.0,
        "airspeed_m_s": 20.0,
    },
}


def test_the_saa_rate_has_one_owner_the_frame_rate():
    """``saa.saa_rate_hz = 5`` is refused in one line naming the owner (it used to be accepted and fly 10 Hz);
    ``sensor.frame_rate_hz = 5`` flies the SAA at 5 Hz: one frame, one supervisor step, every 0.2 s."""
    from study.encounter.engine import run_encounter
    from study.mc.flight import encounter_scenario

    for table in ({"arm": [{"name": "slow", "overrides": {"saa.saa_rate_hz": 5.0}}]}, {"saa": {"saa_rate_hz": 5.0}}):
        with pytest.raises(ValueError, match=r"study.toml: .*saa.saa_rate_hz.*set sensor.frame_rate_hz") as info:
            arms(**table)
        assert "\n" not in str(info.value)
    slow = arms(arm=[{"name": "slow", "overrides": {"sensor.frame_rate_hz": 5.0}}])[1]
    scenario = encounter_scenario(RECORD, slow, seed=3)
    assert scenario.saa.saa_rate_hz == 5.0 and scenario.saa.dt_s == 0.2
    log = run_encounter(scenario).log
    assert log.t_s.size == 31 and log.t_s[-1] == pytest.approx(6.0)
    assert abs(float(log.t_s[1] - log.t_s[0]) - 0.2) < 1e-12
