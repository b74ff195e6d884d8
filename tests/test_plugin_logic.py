"""Plug-in avoidance logics: the worked example (examples/saa-example-logic) installed into a temporary folder and
flown through ``saa mc`` beside the shipped logics; a logic that raises is a failed run with its message; bad
input (a missing entry point, a class that is not a logic, a parameter its schema refuses) is one line, exit 2,
before the first flight."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from study.encounter.scenario import ScenarioError, load_scenario
from study.mc.store import load_results
from study.mc.studyfile import StudyError, parse_study

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "saa-example-logic"

# Two head-on encounters in the kinematic reference model with the near-ideal detector (a UAV seen at ~3.9 km), so
# that every equipped arm sees the intruder long before the closest approach: 2 x 5 arms, about 10 s of flight.
STUDY = """
[study]
name = "plugin"
seed = 7
encounters = 2
duration_after_cpa_s = 5.0

[host]
aircraft = "host_uav"
position_ned_m = [0.0, 0.0, -120.0]
heading_rad = 0.0
flight_path_rad = 0.0
airspeed_m_s = 20.0

[encounter]
miss_horizontal_m = 0.0
miss_vertical_m = 0.0
time_to_cpa_s = 25.0
approach_bearing_rad = 0.0
intruder_aircraft = "host_uav"
intruder_airspeed_m_s = 20.0
intruder_vertical_rate_m_s = 0.0

[flight]
dynamics = "kinematic"

[sensor]
profile = ""
detection_p50_px = 0.5
detection_scale_px = 0.1

[[arm]]
name = "envelope"

[[arm]]
name = "fixed turn"
overrides = {"saa.logic" = "fixed_turn"}

[[arm]]
name = "plug-in"
overrides = {"saa.logic" = "turn_away", "logic.turn_rate_rad_s" = 0.2}

[[arm]]
name = "broken plug-in"
overrides = {"saa.logic" = "broken_logic:FailsLater"}
"""

BROKEN = '''
from saa_example_logic import TurnAwayLogic


class FailsLater(TurnAwayLogic):
    """The example, until it has seen the intruder for a while; then a bug."""

    def step(self, t_s, bearing, own, waypoint_ned_m, range_m=None):
        if t_s > 3.0:
            raise ZeroDivisionError("user bug at t = 3 s")
        return super().step(t_s, bearing, own, waypoint_ned_m, range_m)


class NotALogic:
    interface_version = 1
    parameters = ()
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory):
    """The example installed with pip into a temporary folder (not the shared venv), plus a module of broken
    logics; the folder goes on PYTHONPATH of the ``saa`` subprocess, where the entry point is found."""
    target = tmp_path_factory.mktemp("plugins")
    source = shutil.copytree(EXAMPLE, tmp_path_factory.mktemp("build") / EXAMPLE.name)  # its build files go there
    # No build isolation: the venv's setuptools and wheel build it, with no download.
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation"]
        + ["--target", str(target), str(source)],
        check=True,
        capture_output=True,
        cwd=source,
    )
    assert list(target.glob("saa_example_logic-1.0.0.dist-info/entry_points.txt"))
    (target / "broken_logic.py").write_text(BROKEN)
    return target


def saa(plugin_path, *args, cwd):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin_path), str(ROOT)]), "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "study.cli", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


@pytest.fixture(scope="module")
def flown(plugin_path, tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    (folder / "plugin.toml").write_text(STUDY)
    run = saa(plugin_path, "mc", "plugin.toml", "--out", "plugin.sqlite", "--workers", "1", "--no-progress", cwd=folder)
    # The study completes; the broken plug-in's two runs are stored as failed, which saa mc reports with exit 1.
    assert run.returncode == 1 and "2 stored runs failed" in run.stderr, run.stderr
    return load_results(folder / "plugin.sqlite")


def test_the_installed_example_flies_through_saa_mc_beside_the_shipped_logics(flown):
    by_arm = {arm: rows for arm, rows in flown.groupby("arm_name")}
    assert set(by_arm) == {"unequipped", "envelope", "fixed turn", "plug-in", "broken plug-in"}
    for arm in ("unequipped", "envelope", "fixed turn", "plug-in"):
        assert list(by_arm[arm]["status"]) == ["ok", "ok"], arm
    plugin, unequipped = by_arm["plug-in"], by_arm["unequipped"]
    # A head-on collision course (miss 0 m): unequipped, the two aircraft meet (kinematic straight lines, exact).
    assert unequipped["min_separation_m"].max() < 1.0
    # The plug-in turned (at its [logic] rate, 0.2 rad/s) and opened the miss well beyond the unequipped one.
    assert plugin["maneuvered"].all()
    assert (plugin["min_separation_m"] > 50.0).all()
    assert plugin["overrides_json"].str.contains('"logic.turn_rate_rad_s": 0.2').all()


def test_a_failing_user_logic_is_a_failed_run_with_its_message_not_a_crashed_study(flown):
    broken = flown[flown["arm_name"] == "broken plug-in"]
    assert list(broken["status"]) == ["failed", "failed"]
    message = "LogicFailed: logic .broken_logic:FailsLater. failed at t = 3.10 s: ZeroDivisionError: user bug"
    assert broken["error"].str.contains(message).all()


BAD = [
    ('"saa.logic" = "no_such_logic"', "'no_such_logic' is neither a shipped logic"),
    ('"saa.logic" = "broken_logic:NotALogic"', "NotALogic has no step"),
    ('"saa.logic" = "turn_away", "logic.turn_rate_rad_s" = 5.0', "turn_rate_rad_s = 5.0 is not allowed"),
    ('"saa.logic" = "broken_logic:Missing"', "module 'broken_logic' has no 'Missing'"),
    ('"saa.logic" = "no_module:X"', "cannot import 'no_module'"),
    ('"saa.logic" = "turn_away", "logic.turn_rate" = 0.2', "TurnAwayLogic has no parameter turn_rate"),
    ('"saa.logic" = "turn_away", "logic.persist_frames" = 2.5', "persist_frames = 2.5 is not allowed"),
    ('"logic.turn_rate_rad_s" = 0.2', "the shipped logic 'envelope' takes no [logic] parameters"),
]


def bad_study(override: str) -> str:
    return STUDY.split("[[arm]]")[0] + f'[[arm]]\nname = "bad"\noverrides = {{{override}}}\n'


@pytest.mark.parametrize("override, words", BAD[:3], ids=["no entry point", "not a logic", "refused parameter"])
def test_bad_logic_input_is_one_line_exit_2_before_the_first_flight(plugin_path, tmp_path, override, words):
    (tmp_path / "bad.toml").write_text(bad_study(override))
    run = saa(plugin_path, "mc", "bad.toml", "--out", "bad.sqlite", "--workers", "1", "--no-progress", cwd=tmp_path)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "bad.toml" in lines[0], run.stderr
    assert not (tmp_path / "bad.sqlite").exists()  # refused before any flight: no store was even created


@pytest.mark.parametrize("override, words", BAD)
def test_every_bad_logic_input_is_refused_when_the_study_is_read(plugin_path, monkeypatch, override, words):
    monkeypatch.syspath_prepend(str(plugin_path))  # where importlib.metadata finds the entry point too
    with pytest.raises(StudyError) as err:
        parse_study("bad.toml", bad_study(override))
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_scenario_names_a_plugin_by_import_path_with_its_parameters(write_toml, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE))
    base = (ROOT / "study" / "scenarios" / "paper-1-head-on.toml").read_text()
    text = base.replace("[saa]", '[saa]\nlogic = "saa_example_logic:TurnAwayLogic"', 1)
    sc = load_scenario(write_toml(text + "\n[logic]\nturn_rate_rad_s = 0.25\n"))
    assert sc.logic.name == "saa_example_logic:TurnAwayLogic" and sc.logic.cls.__name__ == "TurnAwayLogic"
    assert sc.logic_options == {"turn_rate_rad_s": 0.25, "clear_azimuth_rad": 0.6, "persist_frames": 5}
    with pytest.raises(ScenarioError, match=r"case.toml: \[logic\] clear_azimuth_rad = 3.0 is not allowed"):
        load_scenario(write_toml(text + "\n[logic]\nclear_azimuth_rad = 3.0\n"))


def test_saa_run_with_a_failing_user_logic_ends_in_one_line_naming_it(plugin_path, tmp_path):
    base = (ROOT / "study" / "scenarios" / "paper-1-head-on.toml").read_text()
    (tmp_path / "broken.toml").write_text(base.replace("[saa]", '[saa]\nlogic = "broken_logic:FailsLater"', 1))
    run = saa(plugin_path, "run", "broken.toml", "--dynamics", "kinematic", "--no-baseline", cwd=tmp_path)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        "saa run: logic 'broken_logic:FailsLater' failed at t = 3.10 s: ZeroDivisionError: user bug at t = 3 s"
    ]
