"""Re-flying stored runs from their seeds (study.mc.refly), ``saa report`` and the time-series export.

Two tiny studies go through the real runner (one LocalCluster of 2 processes for the module): JSBSim 6-DOF
(3 encounters x unequipped, skid, bank) and the kinematic reference (same geometry, one equipped arm).
"""

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.cli import main
from study.encounter import metrics
from study.mc.refly import metric_differences, refly, refly_worst
from study.mc.runner import run_study
from study.mc.sampling import sample_encounter
from study.mc.store import iter_runs, load_results, refly_spec
from study.mc.studyfile import parse_study

ROOT = Path(__file__).resolve().parents[1]
FRAME_RATE_HZ = 10.0  # SensorParams default: one logged frame per camera frame

TINY = """
[study]
name = "tiny"
seed = 7
encounters = 3
duration_after_cpa_s = 3.0
[host]
aircraft = "host_uav"
position_ned_m = [0.0, 0.0, -120.0]
heading_rad = 0.0
airspeed_m_s = {dist = "uniform", low = 19.0, high = 21.0}
[encounter]
miss_horizontal_m = {dist = "uniform", low = -40.0, high = 40.0}
miss_vertical_m = {dist = "uniform", low = -10.0, high = 10.0}
time_to_cpa_s = {dist = "uniform", low = 9.0, high = 11.0}
relative_heading_rad = {dist = "uniform", low = 2.8, high = 3.5}
intruder_aircraft = "host_uav"
intruder_airspeed_m_s = {dist = "uniform", low = 19.0, high = 21.0}
intruder_vertical_rate_m_s = 0.0
[flight]
dynamics = "DYNAMICS"
"""
JSBSIM_ARMS = """
[sweep]
mode = "grid"
[sweep.parameters]
"autopilot.turn_mode" = ["skid", "bank"]
"""
KINEMATIC_ARMS = """
[[arm]]
name = "paper"
overrides = {}
"""


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    from distributed import Client, LocalCluster

    tmp = tmp_path_factory.mktemp("refly")
    out = {}
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        for dynamics, arms in (("jsbsim", JSBSIM_ARMS), ("kinematic", KINEMATIC_ARMS)):
            path = tmp / f"{dynamics}.toml"
            path.write_text(TINY.replace("DYNAMICS", dynamics) + arms)
            results = tmp / f"{dynamics}.sqlite"
            res = run_study(path, results, client=client, progress=False)
            n_arms = 3 if dynamics == "jsbsim" else 2
            assert (res.total, res.ok, res.failed) == (3 * n_arms, 3 * n_arms, 0)
            out[dynamics] = results
    return out


def _frames(record) -> int:
    return int(math.floor(record["duration_s"] * FRAME_RATE_HZ + 1e-9)) + 1


def test_kinematic_refly_reproduces_every_stored_metric_exactly(stores):
    path = stores["kinematic"]
    for row in iter_runs(path):
        again = refly(path, row["run_id"])
        assert again.extra["metric_differences"] == {}, row["run_id"]
        assert again.metrics["min_separation_m"] == row["min_separation_m"]  # the column, not only the JSON
        assert again.extra["run_id"] == row["run_id"] and again.extra["encounter_index"] == row["encounter_index"]


def test_jsbsim_refly_reproduces_every_stored_metric_exactly(stores):
    path = stores["jsbsim"]
    # every run, in this process's order (not the workers'): a run must not depend on what was flown before it
    for row in reversed(iter_runs(path)):
        again = refly(path, row["run_id"])
        assert metric_differences(refly_spec(path, row["run_id"])["metrics"], again.metrics) == {}, row["run_id"]
        assert again.metrics["min_separation_m"] == row["min_separation_m"]


def test_refly_worst_pairs_the_equipped_runs_with_their_unequipped_twins(stores):
    path = stores["jsbsim"]
    df = load_results(path)
    equipped = df[df.saa_enabled].sort_values(["min_separation_m", "run_id"])
    pairs = refly_worst(path, 2)
    assert [on.extra["run_id"] for on, _ in pairs] == equipped.run_id.tolist()[:2]
    for on, off in pairs:
        twin = df[(df.encounter_index == on.extra["encounter_index"]) & (df.arm_id == 0)]
        assert off.extra["run_id"] == int(twin.run_id.iloc[0]) and off.extra["arm"] == "unequipped"
        assert on.saa_enabled and not off.saa_enabled
        assert on.extra["arm"] == df.set_index("run_id").loc[on.extra["run_id"], "arm_name"]


def test_report_cli_writes_one_page_per_figure(stores, tmp_path):
    path = stores["jsbsim"]
    pdf, png = tmp_path / "study.pdf", tmp_path / "png"
    worst = 2
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "study.cli",
            "report",
            str(path),
            "-o",
            str(pdf),
            "--worst",
            str(worst),
            "--png-dir",
            str(png),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    # summary, separation CDF, arm rates, one sensitivity page (turn_mode), one failure map, the worst runs
    expected = 3 + 1 + 1 + worst
    pages = len(re.findall(rb"/Type\s*/Page\b(?!s)", pdf.read_bytes()))
    assert pages == expected
    names = sorted(p.name for p in png.glob("*.png"))
    assert len(names) == expected
    assert names[3] == "04_sensitivity_autopilot.turn_mode.png" and names[-1] == f"{expected:02d}_worst_{worst}.png"


def _exported(path, run_id, tmp_path) -> pd.DataFrame:
    csv = tmp_path / f"ts{run_id}.csv"
    assert main(["export", str(path), "--timeseries", str(run_id), "--csv", str(csv)]) == 0
    return pd.read_csv(csv)


def _check_series(ts, record, run_id):
    assert len(ts) == _frames(record)
    assert (ts.run_id == run_id).all()
    t = ts.t_s.to_numpy()
    assert np.allclose(np.diff(t), 1.0 / FRAME_RATE_HZ, atol=1e-12) and t[0] == 0.0
    host = ts[["host_north_m", "host_east_m", "host_down_m"]].to_numpy()
    intruder = ts[["intruder_north_m", "intruder_east_m", "intruder_down_m"]].to_numpy()
    rel = intruder - host
    assert np.array_equal(ts.separation_m.to_numpy(), np.linalg.norm(rel, axis=1))
    return t, rel


def test_kinematic_timeseries_export_gives_the_stored_min_separation(stores, tmp_path):
    path = stores["kinematic"]
    df = load_results(path)
    row = df[df.saa_enabled & df.maneuvered.astype(bool)].iloc[0]  # an equipped run that manoeuvred
    spec = refly_spec(path, int(row.run_id))
    ts = _exported(path, int(row.run_id), tmp_path)
    t, rel = _check_series(ts, spec["record"], int(row.run_id))
    cpa = metrics.closest_approach(t, rel)
    assert cpa.separation_m == row.min_separation_m and cpa.t_s == row.t_min_s  # CSV floats round-trip exactly
    # the frame samples bound the refined minimum: no lower, and higher by at most half a frame of closing motion
    closing_m = np.linalg.norm(np.diff(rel, axis=0), axis=1).max()
    sampled = ts.separation_m.min()
    assert row.min_separation_m <= sampled <= math.hypot(row.min_separation_m, closing_m / 2.0) + 1e-9
    assert ts.saa_active.any() and set(ts["mode"]) >= {"AVOID"}


def test_jsbsim_timeseries_export_one_row_per_frame(stores, tmp_path):
    path = stores["jsbsim"]
    s = parse_study("tiny.toml", TINY.replace("DYNAMICS", "jsbsim") + JSBSIM_ARMS)
    row = load_results(path).query("arm_name == 'turn_mode=bank'").iloc[0]
    ts = _exported(path, int(row.run_id), tmp_path)
    record = sample_encounter(s, int(row.encounter_index))
    t, rel = _check_series(ts, record, int(row.run_id))
    cpa = metrics.closest_approach(t, rel)
    closing_m = np.linalg.norm(np.diff(rel, axis=0), axis=1).max()
    assert cpa.separation_m <= ts.separation_m.min() <= math.hypot(cpa.separation_m, closing_m / 2.0) + 1e-9
    assert (cpa.separation_m, cpa.t_s) == (row.min_separation_m, row.t_min_s)  # re-flown from the seed: exact
    assert {"surface_elevator_rad", "surface_aileron_rad", "host_roll_rad", "mode"} <= set(ts.columns)


def test_metric_differences_is_exact_and_only_over_stored_metrics():
    stored = {"min_separation_m": 12.5, "t_min_s": math.nan, "nmac": True, "n_switches": 2}
    assert metric_differences(stored, {**stored, "added_later_m": 1.0}) == {}
    flown = {**stored, "min_separation_m": math.nextafter(12.5, 13.0), "nmac": 1}
    assert metric_differences(stored, flown) == {
        "min_separation_m": (12.5, math.nextafter(12.5, 13.0)),
        "nmac": (True, 1),
    }
    assert metric_differences(stored, {k: v for k, v in stored.items() if k != "n_switches"}) == {
        "n_switches": (2, "<missing>")
    }
