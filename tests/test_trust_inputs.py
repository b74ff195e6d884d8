"""Checks before the first run: aircraft by name from the registry only (no paths, no model output directives),
airspeeds inside the measured trim envelope, frame rates that divide the physics rate; saa mc's exit code and
every printed rate with its n and failed runs."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from study.cli import main
from study.encounter.clock import FrameRateError, check_frame_rate
from study.encounter.scenario import SCENARIO_DIR, ScenarioError, load_scenario
from study.errors import SAAStudyError
from study.mc.stats import format_summary, summarize
from study.mc.studyfile import StudyError, parse_study
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.aircraft_registry import PROJECT_AIRCRAFT_DIR, SUPPORTED_AIRCRAFT
from study.world.flight.trim_envelope import envelopes, trimmable_range, trims
from tests.test_mc_flights import LEVEL_STUDY

HEAD_ON = (SCENARIO_DIR / "paper-1-head-on.toml").read_text()


def scenario_file(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("aircraft", ["no_such_plane", "../../../../elsewhere/evil", "/etc/evil", "host_uav/../x"])
def test_unknown_or_path_aircraft_names_are_refused_at_load(tmp_path, aircraft, capsys):
    path = scenario_file(tmp_path, HEAD_ON.replace('aircraft = "host_uav"', f'aircraft = "{aircraft}"', 1))
    with pytest.raises(ScenarioError, match=r"\[host\] aircraft = .* is not a supported aircraft; choose one of "):
        load_scenario(path)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "host_uav, c172p" in err
    study = LEVEL_STUDY.replace('intruder_aircraft = "host_uav"', f'intruder_aircraft = "{aircraft}"')
    with pytest.raises(StudyError, match=r"\[encounter\] intruder_aircraft = .* is not a supported aircraft"):
        parse_study("s.toml", study)


def test_jsbsim_gets_no_path_and_a_model_cannot_enable_output(tmp_path):
    with pytest.raises(SAAStudyError, match="not a supported aircraft"):
        JSBSimAircraft("../aircraft/host_uav")
    # a model with an <output> directive (a file here; a socket works the same way) is refused before loading
    victim = tmp_path / "victim.csv"
    victim.write_text("precious data\n")
    models = tmp_path / "models"
    shutil.copytree(PROJECT_AIRCRAFT_DIR / "host_uav", models / "evil")
    xml = (models / "evil" / "host_uav.xml").read_text()
    (models / "evil" / "host_uav.xml").unlink()
    directive = f'<output name="{victim}" type="CSV" rate="10"><simulation/></output>\n</fdm_config>'
    (models / "evil" / "evil.xml").write_text(xml.replace("</fdm_config>", directive))
    with pytest.raises(SAAStudyError, match="<output> directives"):
        JSBSimAircraft("evil", aircraft_dir=models)
    assert victim.read_text() == "precious data\n"


def test_the_trim_envelope_file_agrees_with_jsbsim():
    """Spot checks of aircraft/trim-envelopes.toml against JSBSim: inside by 2 m/s trims, outside by 2 m/s not."""
    assert {"host_uav", "c172p"} <= set(envelopes()) <= set(SUPPORTED_AIRCRAFT)
    for model, altitude in (("c172p", 500.0), ("host_uav", 1000.0)):
        lo, hi = trimmable_range(model, altitude, altitude)
        assert trims(model, lo + 2.0, altitude) and trims(model, hi - 2.0, altitude)
        assert not trims(model, hi + 2.0, altitude)
        assert not trims(model, lo - 2.0, altitude)
    assert trimmable_range("c172p", 500.0, 500.0)[1] == pytest.approx(68.5, abs=1.0)  # the issue's ~68 m/s


def test_speeds_outside_the_trim_envelope_are_refused_before_flying(tmp_path):
    import tomllib

    import tomli_w

    data = tomllib.loads(HEAD_ON)
    data["intruder"].update(aircraft="c172p", span_m=11.0, airspeed_m_s=75.0)
    fast = tomli_w.dumps(data)
    with pytest.raises(ScenarioError, match=r"\[intruder\] airspeed_m_s = 75 m/s: aircraft 'c172p' trims level"):
        load_scenario(scenario_file(tmp_path, fast))
    data["intruder"]["airspeed_m_s"] = 50.0
    assert load_scenario(scenario_file(tmp_path, tomli_w.dumps(data), "ok.toml")).intruder.airspeed_m_s == 50.0
    # the kinematic reference flies any speed
    data["intruder"]["airspeed_m_s"] = 75.0
    data["scenario"]["dynamics"] = "kinematic"
    assert load_scenario(scenario_file(tmp_path, tomli_w.dumps(data), "k.toml")).intruder.airspeed_m_s == 75.0
    study = (
        LEVEL_STUDY.replace('intruder_aircraft = "host_uav"', 'intruder_aircraft = "c172p"')
        + '[flight]\ndynamics = "jsbsim"\n'
    )
    with pytest.raises(StudyError, match=r"intruder_airspeed_m_s = 20 m/s: aircraft 'c172p' trims level"):
        parse_study("s.toml", study)
    parse_study("s.toml", study.replace("intruder_airspeed_m_s = 20.0", "intruder_airspeed_m_s = 50.0"))


def test_a_frame_rate_that_does_not_divide_the_physics_rate_is_refused():
    # why: at 7 Hz a frame is round(120 / 7) = 17 steps, so 140 frames ("20 s") fly 19.833 s
    ac = JSBSimAircraft("host_uav")
    from study.world.flight.vehicle import AircraftInit

    ac.reset(AircraftInit("host_uav", (0.0, 0.0, -300.0), 0.0, 0.0, 20.0))
    ac.command_rates(0.0, 0.0)
    for _ in range(140):
        state = ac.advance(1.0 / 7.0)
    assert state.t_s == pytest.approx(140 * 17 / 120.0) and state.t_s == pytest.approx(19.833, abs=1e-3)
    with pytest.raises(FrameRateError, match=r"x.toml: \[sensor\] frame_rate_hz = 7 does not divide the physics"):
        check_frame_rate(120.0, 7.0, "x.toml: [sensor]")
    for rate in (5.0, 10.0, 20.0, 24.0, 30.0, 120.0):
        check_frame_rate(120.0, rate, "x.toml: [sensor]")
    with pytest.raises(ScenarioError, match=r"paper-1\.toml: \[sensor\] frame_rate_hz = 7"):
        import tomllib

        from study.encounter.scenario import scenario_from_mapping

        data = tomllib.loads(HEAD_ON.replace("frame_rate_hz = 10.0", "frame_rate_hz = 7.0"))
        scenario_from_mapping(data, source="paper-1.toml")
    arm = '[[arm]]\nname = "seven"\noverrides = {"sensor.frame_rate_hz" = 7.0}\n'
    with pytest.raises(StudyError, match=r"arm 'seven' sensor.frame_rate_hz = 7 does not divide"):
        parse_study("s.toml", LEVEL_STUDY + arm)


def test_saa_mc_exits_1_when_a_run_failed_and_every_rate_shows_n_and_failures(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(LEVEL_STUDY.replace("encounters = 10", "encounters = 4"))
    out = tmp_path / "r.sqlite"
    code = main(
        [
            "mc",
            str(study),
            "--out",
            str(out),
            "--workers",
            "1",
            "--no-progress",
            "--flight",
            "tests.test_mc_flights:raising_fly",
        ]
    )
    captured = capsys.readouterr()
    assert code == 1
    assert "2 stored runs failed" in captured.err and "--resume --retry-failed" in captured.err
    assert "runs (failed)" in captured.out and "4 (2)" in captured.out
    assert "2 failed runs are left out of every rate above" in captured.out
    assert main(["export", str(out), "--summary"]) == 0
    assert "2 failed runs are left out" in capsys.readouterr().out


def test_summary_rates_are_over_ok_runs_only_and_say_so():
    rows = [
        {
            "encounter_index": i,
            "arm_id": 1,
            "arm_name": "a",
            "status": "ok" if i < 6 else "failed",
            "threatening": True,
            "nmac": (i < 2) if i < 6 else pd.NA,
            "lowc": True,
            "maneuvered": True,
            "min_separation_m": 10.0 if i < 6 else math.nan,
            "max_path_deviation_m": 1.0,
            "time_to_rejoin_s": 1.0,
        }
        for i in range(8)
    ]
    summary = summarize(pd.DataFrame(rows))
    row = summary.iloc[0]
    assert (row["runs"], row["failed"], row["nmac_k"], row["nmac_n"]) == (8, 2, 2, 6)
    assert "2/6" in format_summary(summary) and "8 (2)" in format_summary(summary)


def test_a_flight_function_that_does_not_exist_is_refused_before_any_run(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(LEVEL_STUDY)
    for spec in ("nonsense", "no.such.module:fly", "tests.test_mc_flights:no_such_function"):
        assert main(["mc", str(study), "--out", str(tmp_path / "r.sqlite"), "--flight", spec]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"--flight {spec!r}" in err and "package.module:function" in err
    assert not (tmp_path / "r.sqlite").exists()


def test_saa_fly_refuses_bad_numbers_in_one_line(capsys):
    for argv in (
        ["--seconds", "-5"],
        ["--seconds", "nan"],
        ["--altitude", "5"],
        ["--aircraft", "c172p", "--airspeed", "75"],
        ["--airspeed", "17.2"],
    ):  # trimmable at 500 m above sea level, not at the 1500 m it would fly
        assert main(["fly", *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err


def test_loading_scenarios_and_studies_reads_the_trim_envelope_without_jsbsim():
    """The envelope check reads aircraft/trim-envelopes.toml only; the aircraft wrapper (and JSBSim) is imported by
    the measurement that writes it (trim_envelope.trims), not by the loaders (a fresh interpreter, so that nothing
    this test process imported counts)."""
    code = (
        "import sys; from study.encounter.scenario import load_scenario; "
        "from study.mc.studyfile import load_study; "
        "load_scenario('paper-1-head-on'); load_study('study/studies/example.toml'); "
        "print(sorted(m for m in ('jsbsim', 'study.world.flight.aircraft') if m in sys.modules))"
    )
    root = Path(__file__).resolve().parents[1]
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, check=True)
    assert run.stdout.strip() == "[]", run.stdout + run.stderr
