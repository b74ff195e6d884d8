"""Exports of a flown encounter: Tacview ACMI read back by the independent parser pyacmi, KML read back as XML,
DAIDALUS .daa read back by a plain CSV reading, each against the encounter's log."""

import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pyacmi import Acmi

from study.encounter.engine import run_encounter
from study.encounter.exports import write_acmi, write_daa, write_kml
from study.encounter.exports.daa import FT_M, HEADER, KNOT_M_S, UNITS
from study.encounter.exports.geodetic import scenario_frame
from study.encounter.scenario import load_scenario

# WGS-84 meridian radius of curvature at the origin's latitude: an independent check of the geodetic conversion.
A_M, F = 6378137.0, 1.0 / 298.257223563
E2 = F * (2.0 - F)


def meridian_radius_m(lat_deg: float) -> float:
    s = math.sin(math.radians(lat_deg))
    return A_M * (1.0 - E2) / (1.0 - E2 * s * s) ** 1.5


@pytest.fixture(scope="module")
def head_on():
    """paper-1-head-on in JSBSim, SAA on (it avoids, then the NMAC) and off."""
    sc = load_scenario("paper-1-head-on")
    return run_encounter(sc, saa_enabled=True), run_encounter(sc, saa_enabled=False)


@pytest.fixture(scope="module")
def kinematic_off():
    """The same encounter in the kinematic reference, SAA off: two exactly straight lines at 20 m/s."""
    import dataclasses

    sc = dataclasses.replace(load_scenario("paper-1-head-on"), dynamics="kinematic")
    return run_encounter(sc, saa_enabled=False)


def test_acmi_parses_with_pyacmi_and_shows_both_aircraft_at_the_logged_positions(head_on, tmp_path):
    on, off = head_on
    path = write_acmi(on, tmp_path / "e.acmi", unequipped=off)
    acmi = Acmi()
    acmi.load_acmi(str(path))
    assert acmi.file_type == "text/acmi/tacview" and acmi.file_version == 2.1
    assert (acmi.reference_latitude, acmi.reference_longitude) == (47.0, 8.0)
    host, intruder, twin = (acmi.objects[i] for i in ("1", "2", "3"))
    assert (host.name, intruder.name) == ("host_uav", "host_uav") and "FixedWing" in host.tags
    assert host.call_sign() == "host (SAA on)" and intruder.call_sign() == "intruder"
    frame = scenario_frame(on.scenario)
    log = on.log
    assert len(acmi.timeframes) == len(log.t_s)
    for obj, ned, euler in (
        (host, log.host_position_ned_m, log.host_euler_rad),
        (intruder, log.intruder_position_ned_m, log.intruder_euler_rad),
    ):
        for k in range(0, len(log.t_s), 25):
            t = float(f"{log.t_s[k]:.3f}")
            back = frame.ned_from_geodetic(
                math.radians(obj.latitude(t)), math.radians(obj.longitude(t)), obj.altitude(t)
            )
            assert np.allclose(back, ned[k], atol=0.01)  # 1e-9 deg and 1 mm printed
            assert obj.roll(t) == pytest.approx(math.degrees(euler[k][0]), abs=1e-3)
            assert obj.pitch(t) == pytest.approx(math.degrees(euler[k][1]), abs=1e-3)
    # Independent of the code's geodesy: the intruder starts 960 m north of the host on the same meridian.
    dlat = intruder.latitude(0.0) - host.latitude(0.0)
    assert dlat == pytest.approx(math.degrees(960.0 / meridian_radius_m(47.0)), rel=1e-4)
    assert twin.call_sign() == "host (SAA off)"


def test_acmi_marks_the_avoidance_and_the_events(head_on, tmp_path):
    on, off = head_on
    text = write_acmi(on, tmp_path / "e.acmi").read_text()
    active = np.asarray(on.log.saa_active, dtype=bool)
    t_start = on.log.t_s[int(np.argmax(active))]
    assert f"#{t_start:.3f}\n" in text
    block = text.split(f"#{t_start:.3f}\n")[1].split("#")[0]
    assert "a0,Type=Navaid+Static+Waypoint,Name=SAA avoiding" in block and "Event=Bookmark|1|SAA avoids" in block
    assert text.count("-a0\n") == 1  # the marker is removed when the avoidance ends
    assert "first detection of the intruder at" in text
    assert f"closest approach {on.metrics.get('min_separation_m'):.1f} m (nmac)" in text


def test_kml_has_both_tracks_and_the_closest_approach(head_on, tmp_path):
    on, off = head_on
    root = ET.parse(write_kml(on, tmp_path / "e.kml", unequipped=off)).getroot()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    marks = {p.find("k:name", ns).text: p for p in root.iter("{http://www.opengis.net/kml/2.2}Placemark")}
    assert {"host track", "intruder track", "host track (SAA off)", "host at CPA", "intruder at CPA"} <= set(marks)
    coords = marks["intruder track"].find(".//k:coordinates", ns).text.split()
    assert len(coords) == len(on.log.t_s)
    lon, lat, alt = (float(x) for x in coords[0].split(","))
    back = scenario_frame(on.scenario).ned_from_geodetic(math.radians(lat), math.radians(lon), alt)
    assert np.allclose(back, on.log.intruder_position_ned_m[0], atol=1e-6)
    d = on.metrics.get("min_separation_m")
    assert any(name.startswith(f"separation {d:.1f} m") for name in marks)
    # The two CPA placemarks are the minimum separation apart (within one frame's closing, 40 m/s x 0.1 s).
    ends = [
        tuple(float(x) for x in marks[f"{r} at CPA"].find(".//k:coordinates", ns).text.split(","))
        for r in ("host", "intruder")
    ]
    frame = scenario_frame(on.scenario)
    a, b = (frame.ned_from_geodetic(math.radians(p[1]), math.radians(p[0]), p[2]) for p in ends)
    assert abs(np.linalg.norm(a - b) - d) < 4.0


def read_daa(path):
    lines = path.read_text().splitlines()
    rows = [[c.strip() for c in line.split(",")] for line in lines[2:]]
    return lines[0], lines[1], rows


@pytest.mark.parametrize("which", ["jsbsim SAA on", "kinematic SAA off"])
def test_daa_round_trip_positions_ground_and_vertical_speeds(head_on, kinematic_off, tmp_path, which):
    result = head_on[0] if which == "jsbsim SAA on" else kinematic_off
    header, units, rows = read_daa(write_daa(result, tmp_path / "e.daa"))
    assert (header, units) == (HEADER, UNITS)
    log = result.log
    n = len(log.t_s)
    assert len(rows) == 2 * n and [r[0] for r in rows[:2]] == (
        ["host_saa", "intruder"] if result.saa_enabled else ["host", "intruder"]
    )
    frame = scenario_frame(result.scenario)
    values = np.array([[float(x) for x in r[1:]] for r in rows]).reshape(n, 2, 7)  # lat lon alt trk gs vs time
    for j, ned in enumerate((log.host_position_ned_m, log.intruder_position_ned_m)):
        lat, lon, alt_ft, trk, gs, vs, t = values[:, j].T
        assert np.allclose(t, log.t_s, atol=5e-4)
        back = np.array(
            [
                frame.ned_from_geodetic(math.radians(a), math.radians(b), c * FT_M)
                for a, b, c in zip(lat, lon, alt_ft, strict=True)
            ]
        )
        assert np.allclose(back, ned, atol=5e-3)  # positions to 5 mm
        if which == "kinematic SAA off":  # exactly straight and level at 20 m/s: gs 38.877 kt, vs 0, tracks 0 / 180
            assert np.allclose(gs, 20.0 / KNOT_M_S, atol=1e-3)
            assert np.allclose(vs, 0.0, atol=1e-2)
            assert np.allclose(trk, 0.0 if j == 0 else 180.0, atol=1e-3)
        else:  # against the log's own differences over 1 s (10 frames): gs to 0.05 kt, vs to 5 fpm on the steady start
            d = (ned[10] - ned[0]) / (log.t_s[10] - log.t_s[0])
            assert gs[5] == pytest.approx(math.hypot(d[0], d[1]) / KNOT_M_S, abs=0.05)
            assert vs[5] == pytest.approx(-d[2] / (FT_M / 60.0), abs=5.0)


# --- the command line: saa demo, saa run, saa export --run --------------------------------------------------------

TINY_STUDY = """
[study]
name = "tiny"
seed = 3
encounters = 1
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
time_to_cpa_s = 20.0
approach_bearing_rad = 0.3
intruder_aircraft = "host_uav"
intruder_airspeed_m_s = 20.0
intruder_vertical_rate_m_s = 0.0

[flight]
dynamics = "kinematic"

[sensor]
profile = ""
detection_p50_px = 0.5
detection_scale_px = 0.1
"""


def test_the_demo_writes_an_acmi_and_a_kml_and_says_why_the_equipped_run_ends_so(tmp_path, capsys):
    from study.cli import main

    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    acmi = Acmi()
    acmi.load_acmi(str(tmp_path / "paper-1-head-on.acmi"))
    assert {"1", "2", "3"} <= set(acmi.objects)
    ET.parse(tmp_path / "paper-1-head-on.kml")
    # The calibrated detector sees the UAV at ~400 m (docs/sensor.md): 10 s before the CPA at up to 40 m/s closing
    # (20 + 20 m/s head-on; less once the host turns).
    line = next(x for x in out.splitlines() if x.startswith("SAA on ends in"))
    assert line.startswith("SAA on ends in an NMAC") and "first saw the intruder at 408 m" in line
    assert 30 <= int(re.search(r"at (\d+) m/s closing", line).group(1)) <= 40


def test_saa_export_run_refly_writes_acmi_kml_daa_and_time_series_carry_latitude(tmp_path, capsys):
    from study.cli import main
    from study.mc.refly import refly, timeseries
    from study.mc.runner import run_study
    from study.mc.store import iter_runs

    (tmp_path / "tiny.toml").write_text(TINY_STUDY)
    store = tmp_path / "tiny.sqlite"
    assert run_study(tmp_path / "tiny.toml", store, workers=1, progress=False).ok == 2
    equipped = next(r["run_id"] for r in iter_runs(store) if r["arm_id"] == 1)
    files = {flag: tmp_path / f"e.{flag}" for flag in ("acmi", "kml", "daa")}
    argv = ["export", str(store), "--run", str(equipped)] + [x for f, p in files.items() for x in (f"--{f}", str(p))]
    assert main(argv) == 0
    acmi = Acmi()
    acmi.load_acmi(str(files["acmi"]))
    assert acmi.objects["1"].call_sign() == "host (SAA on)" and acmi.objects["3"].call_sign() == "host (SAA off)"
    header, units, rows = read_daa(files["daa"])
    assert rows[0][0] == "host"  # the unequipped twin of the encounter
    # Bad use: the viewer files need --run; one line, exit 2.
    assert main(["export", str(store), "--acmi", str(tmp_path / "x.acmi")]) == 2
    assert "go with --run RUN_ID" in capsys.readouterr().err
    # The time series' geodetic columns: north 0 is the origin's latitude, 1 m north is 1 / M of a radian.
    df = timeseries(refly(store, equipped))
    dlat = np.radians(df["host_latitude_deg"] - 47.0) * meridian_radius_m(47.0)
    assert np.allclose(dlat, df["host_north_m"], atol=0.05 + 1e-5 * np.abs(df["host_north_m"]))
    assert np.allclose(df["host_altitude_msl_m"], -df["host_down_m"], atol=0.05)
    assert {"intruder_latitude_deg", "intruder_longitude_deg", "intruder_altitude_msl_m"} <= set(df.columns)
