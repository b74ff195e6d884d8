"""Schemas for every file format (issue 23, item 3): encounter tables, MIT LL trajectories, model files, sensor
profiles; each refusal one line naming the file and the column or field, before the first flight."""

import math
import shutil
import tomllib

import numpy as np
import pandas as pd
import pytest

from study.encounter.scenario import SCENARIO_DIR, ScenarioError, load_scenario
from study.encounter.track_file import TrackFileError, read_encounters, read_mitll_trajectory, read_tracks
from study.errors import SAAStudyError
from study.mc.studyfile import StudyError, load_study
from study.world.sensing.sensor_profile import PROFILE_DIR, SensorProfileError, load_profile, parse_profile
from tests.test_trust_doors import table_study

ROOT = SCENARIO_DIR.parents[1]


def refused(call, *needles, error=TrackFileError):
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    assert "\n" not in message.strip(), message
    for needle in needles:
        assert needle in message, message
    return message


@pytest.fixture
def table(tmp_path):
    """A valid two-encounter table (set.csv) and the saa mc study over it."""
    table_study(tmp_path)
    study = tmp_path / "mc.toml"
    study.write_text(
        '[encounters]\nsource = "table"\ntable = "set.csv"\nn = 2\n[host]\nairspeed_m_s = 20.0\n'
        '[[arm]]\nname = "u"\nsaa = false\n[[arm]]\nname = "e"\n'
    )
    return tmp_path / "set.csv", study


def damaged(path, change):
    df = pd.read_csv(path)
    change(df)
    df.to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    ("column", "value", "needle"),
    [
        ("airspeed_m_s", math.nan, "column airspeed_m_s"),  # on main: the intruder flown as another type
        ("airspeed_m_s", math.inf, "column airspeed_m_s"),
        ("airspeed_m_s", -30.0, "column airspeed_m_s"),
        ("vertical_rate_m_s", math.nan, "column vertical_rate_m_s"),
        ("turn_rate_rad_s", -math.inf, "column turn_rate_rad_s"),
        ("heading_rad", math.nan, "column heading_rad"),
        ("weight", -1.0, "column weight"),  # on main: accepted at load, failed after every flight
        ("weight", 0.0, "column weight"),
        ("flux_weight_m_s", 0.0, "column flux_weight_m_s"),
        ("tca_s", -100.0, "column tca_s"),  # on main: stored
        ("hmd_m", -5.0, "column hmd_m"),  # on main: stored, though the track passes elsewhere
        ("vmd_m", 500.0, "column vmd_m"),
        ("encounter_id", 0.5, "column encounter_id"),
        ("host_speed_m_s", 1e308, "column host_speed_m_s"),
    ],
)
def test_an_encounter_table_with_a_bad_value_is_refused_at_load(table, column, value, needle):
    path, study = table

    def change(df):
        rows = df.index[df["encounter_id"] == 0]
        df[column] = df[column].astype(float)
        df.loc[rows, column] = value

    damaged(path, change)
    refused(lambda: read_encounters(path), str(path), needle)
    refused(lambda: load_study(study), str(path), needle, error=SAAStudyError)  # saa mc: before the first flight


def test_float_ids_shuffled_rows_and_split_encounters_are_refused(table):
    path, _ = table
    original = pd.read_csv(path)

    def ids(df):  # 0 -> 1.2 and 1 -> 1.7: int() makes them one encounter flown with one seed (on main)
        df["encounter_id"] = df["encounter_id"].map({0: 1.2, 1: 1.7})

    refused(lambda: read_encounters(damaged(path, ids)), "column encounter_id")
    first, second = original[original["encounter_id"] == 0], original[original["encounter_id"] == 1]
    pd.concat([first.sample(frac=1.0, random_state=3), second]).to_csv(path, index=False)  # main: re-sorted
    refused(lambda: read_encounters(path), "column time_s", "strictly increasing in file order")
    split = pd.concat([first.iloc[:5], original[original["encounter_id"] == 1], first.iloc[5:]])
    split.to_csv(path, index=False)
    refused(lambda: read_encounters(path), "rows of one encounter must be together")
    original.iloc[:0].to_csv(path, index=False)
    refused(lambda: read_encounters(path), "no rows")
    moved = original.copy()
    moved.loc[moved.index[3], "north_m"] += 5_000.0  # 5 km in one second
    moved.to_csv(path, index=False)
    refused(lambda: read_tracks(path), "a jump of")
    varied = original.copy()
    varied.loc[varied.index[2], "weight"] *= 1.5
    varied.to_csv(path, index=False)
    refused(lambda: read_encounters(path), "column weight, encounter 0: differs between its rows")
    original.to_csv(path, index=False)
    assert [k for k, _ in read_encounters(path, with_ids=True)] == [0, 1]


def mitll_frame(n=6, **columns):
    t = np.arange(float(n))
    frame = {
        "ID": 7,
        "time": t,
        "lat": 42.0 + 1e-4 * t,
        "lon": -71.0 + 0.0 * t,
        "alt_ft": 1500.0 + 0.0 * t,
        "speed_kts": 21.6 + 0.0 * t,
        "dh_fpm": 0.0 * t,
        "heading_deg": 0.0 * t,
    }
    frame.update(columns)
    return pd.DataFrame(frame)


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda df: df.assign(ID="seven"), "column ID"),  # on main: a traceback
        (lambda df: df.iloc[:0], "no rows"),  # on main: a traceback
        (lambda df: df.assign(lat=200.0), "column lat"),  # on main: accepted
        (lambda df: df.assign(lon=np.r_[-71.0, -71.0, -71.0, -18.0, -18.0, -18.0]), "a jump of"),  # 4,745 km in 1 s
        (lambda df: df.assign(alt_ft=1e300), "column alt_ft"),
        (lambda df: df.assign(heading_deg=np.r_[0.0, math.nan, 0, 0, 0, 0]), "column heading_deg"),
        (lambda df: df.assign(ID=np.r_[7.0, 7.0, math.nan, 7.0, 7.0, 7.0]), "column ID"),  # on main: row dropped
        (lambda df: df.iloc[[0, 2, 1, 3, 4, 5]], "strictly increasing in file order"),  # on main: re-sorted
        (lambda df: df.assign(speed_kts="fast"), "column speed_kts"),
        (lambda df: df.drop(columns="dh_fpm"), "no column for vertical_rate_fpm"),
    ],
)
def test_a_bad_mitll_trajectory_is_refused_in_one_line(tmp_path, change, needle):
    path = tmp_path / "track.csv"
    mitll_frame().to_csv(path, index=False)
    assert list(read_mitll_trajectory(path)) == [7]
    change(mitll_frame()).to_csv(path, index=False)
    refused(lambda: read_mitll_trajectory(path), str(path), needle)


@pytest.mark.parametrize("content", ["/etc/passwd", "binary", "truncated", "folder"])
def test_a_model_file_that_does_not_parse_is_refused_when_the_study_loads(tmp_path, content):
    """On main ``model = "/etc/passwd"`` passed the loader and every run failed with a worker traceback."""
    model = tmp_path / "model.txt"
    packaged = (ROOT / "study" / "airspace" / "models" / "uncor_1200only_fwse_v1p2.txt").read_text()
    if content == "/etc/passwd":
        model = "/etc/passwd"
    elif content == "binary":
        model.write_bytes(bytes(range(256)) * 64)
    elif content == "truncated":
        model.write_text(packaged[: len(packaged) // 2])
    else:
        model = tmp_path
    study = tmp_path / "s.toml"
    study.write_text((ROOT / "study" / "studies" / "uncor.toml").read_text().replace('"fwse"', f'"{model}"'))
    refused(lambda: load_study(study), str(study), "[encounters] model", error=StudyError)


@pytest.mark.parametrize("name", ["../../x", "/etc/passwd", "realistic/../faithful", "no_such_profile", ".hidden"])
def test_a_sensor_profile_is_a_name_of_the_registry_never_a_path(tmp_path, name):
    (tmp_path / "x.toml").write_text((PROFILE_DIR / "realistic.toml").read_text())  # a TOML reachable by a path
    refused(lambda: load_profile(name), "not found in", "known: faithful, realistic", error=SensorProfileError)
    scenario = tmp_path / "s.toml"
    text = (SCENARIO_DIR / "paper-1-head-on.toml").read_text()
    scenario.write_text(text.replace('profile = "realistic"', f'profile = "{name}"'))
    assert f'profile = "{name}"' in scenario.read_text()
    refused(lambda: load_scenario(scenario), str(scenario), "not found in", error=ScenarioError)


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("class",), 3),
        (("class", "ga_single"), "wide"),
        (("class", "ga_single", "blue_sky"), 0.5),
        (("profile",), []),
        (("profile", "name"), 3),
        (("profile", "shape"), ["ellipse"]),
        (("profile", "fx_px"), "1000"),
        (("threshold",), 2.0),
        (("false_tracks_measured", "blue_sky"), 1),
        (("persistence",), "high"),
    ],
)
def test_a_profile_field_of_the_wrong_type_is_one_line_also_through_a_scenario(tmp_path, monkeypatch, path, value):
    """On main a profile field of the wrong type was an AttributeError traceback through a scenario."""
    import study.world.sensing.sensor_profile as sp

    data = tomllib.loads((PROFILE_DIR / "realistic.toml").read_text())
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = value
    refused(lambda: parse_profile(data, "p.toml"), "p.toml", path[-1], error=SensorProfileError)
    profiles = tmp_path / "profiles"
    shutil.copytree(PROFILE_DIR, profiles)
    import tomli_w

    (profiles / "realistic.toml").write_text(tomli_w.dumps(data))
    monkeypatch.setattr(sp, "PROFILE_DIR", profiles)
    sp.load_profile.cache_clear()
    try:
        refused(lambda: load_scenario("paper-1-head-on"), "paper-1-head-on.toml", str(profiles), error=ScenarioError)
    finally:
        sp.load_profile.cache_clear()
