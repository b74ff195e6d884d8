"""Encounter-set studies through saa mc / the Dask runner / the SQLite store: the study file, the records rebuilt
from the seed, weighted statistics, report, export and resume after a kill (a reduced form of uncor.toml)."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.mc.encounter_study import EncounterStudy
from study.mc.refly import metric_differences
from study.mc.runner import DEFAULT_FLIGHT, fly_batch
from study.mc.store import iter_runs, load_results, wait_for_rows
from study.mc.studyfile import StudyError, load_study, parse_study

ROOT = Path(__file__).resolve().parents[1]
UNCOR = ROOT / "study" / "studies" / "uncor.toml"
REDUCED_ARMS = ("unequipped", "bank + roll compensation")


def reduced_text(n: int = 3) -> str:
    """uncor.toml with n encounters closing at 20-25 s (short flights) and two of its arms."""
    data = tomllib.loads(UNCOR.read_text())
    enc = {**data["encounters"], "n": n, "tca_s": [20, 25], "after_tca_s": 10}
    lines = ["[encounters]"] + [f"{k} = {json.dumps(v)}" for k, v in enc.items()]
    lines += ["[host]"] + [f"{k} = {json.dumps(v)}" for k, v in data["host"].items()]
    for arm in data["arm"]:
        if arm["name"] in REDUCED_ARMS:
            lines += ["[[arm]]", f"name = {json.dumps(arm['name'])}"]
            if "saa" in arm:
                lines.append(f"saa = {json.dumps(arm['saa'])}")
            if arm.get("overrides"):
                lines.append(
                    "overrides = {" + ", ".join(f"{k} = {json.dumps(v)}" for k, v in arm["overrides"].items()) + "}"
                )
    return "\n".join(lines) + "\n"


# --- the study file ---------------------------------------------------------------------------------------------
def test_uncor_study_file_keeps_its_syntax_and_names_schema_options():
    s = load_study(UNCOR)
    assert isinstance(s, EncounterStudy) and s.n_encounters == 1000 and s.model == "fwse"
    arms = {a["name"]: a for a in s.arms}
    assert list(arms)[0] == "unequipped" and not arms["unequipped"]["saa_enabled"]
    o = arms["bank + roll compensation"]["overrides"]
    assert o["autopilot.turn_mode"] == "bank" and o["saa.roll_compensation"] is True
    assert arms["baseline: constant bearing"]["overrides"]["saa.logic"] == "constant_bearing"
    # the base scenario's camera in every arm, the unequipped one too (so 'never in view' is the same camera)
    assert all(a["overrides"]["sensor.profile"] == "realistic" for a in s.arms)


@pytest.mark.parametrize(
    ("arm", "match"),
    [
        ("overrides = {speed = 3}", r"'speed' is not an option"),
        ('overrides = {turn_mode = "roll"}', r"autopilot.turn_mode = 'roll' is not allowed; choose one of skid, bank"),
        ('overrides = {"intruder.behaviour" = "turning"}', r"intruder.behaviour: not allowed in an encounter-set"),
        ('overrides = {"sensor.frame_rate_hz" = 7.0}', r"frame_rate_hz"),
        ('overrides = {"saa.r0_rad" = -1.0}', r"saa.r0_rad"),
        ('saa = "no"', r"saa = 'no'; allowed true or false"),
    ],
)
def test_bad_arms_get_one_line_errors(arm, match):
    text = reduced_text() + f'[[arm]]\nname = "x"\n{arm}\n'
    with pytest.raises(StudyError, match=match) as err:
        parse_study("u.toml", text)
    assert "\n" not in str(err.value) and str(err.value).startswith("u.toml:")


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('source = "mitll-uncor"', 'source = "x"', r"\[encounters\] source = 'x'; allowed mitll-uncor, table"),
        ('model = "fwse"', 'model = "nope"', r"\[encounters\] model = 'nope'; allowed fwse"),
        ('airspace_class = "O"', 'airspace_class = "E"', r"airspace_class = 'E'; allowed B, C, D, O"),
        ("n = 3", "n = 0", r"\[encounters\] n = 0; allowed an integer 1-1000000"),
        ("tca_s = [20, 25]", "tca_s = [20, 2]", r"tca_s\[1\] = 2; allowed an integer 20-600"),
        ("airspeed_m_s = 20.0", "airspeed_m_s = 60.0", r"\[host\]"),
        ('name = "unequipped"\nsaa = false', 'name = "unequipped"', "the first arm must be the unequipped one"),
    ],
)
def test_bad_encounter_and_host_fields_get_one_line_errors(old, new, match):
    text = reduced_text()
    assert old in text
    with pytest.raises(StudyError, match=match) as err:
        parse_study("u.toml", text.replace(old, new))
    assert "\n" not in str(err.value)


def test_encounter_i_is_rebuilt_from_the_seed_alone():
    """Record i equals encounter i of pairing.sample_encounters (SeedSequence child i), whatever was built before."""
    from study.airspace.pairing import PairingDesign, sample_encounters
    from study.airspace.uncor import Conditioning, UncorrelatedModel

    s = parse_study("u.toml", reduced_text())
    design = PairingDesign(tca_s=(20, 25), after_tca_s=10, conditioning=Conditioning(airspace_class="O"))
    expected = sample_encounters(UncorrelatedModel("fwse"), design, s.seed, 3)
    r2 = s.record(2)
    assert s.record(0) == s.record(0) and s.record(2) == r2
    np.testing.assert_array_equal(np.asarray(r2["track"]["position_ned_m"]), expected[2].intruder.position_ned_m)
    assert r2["geometry"]["weight"] == expected[2].weight and r2["geometry"]["hmd_m"] == expected[2].hmd_m
    assert r2["flight_seed"] != s.record(1)["flight_seed"]
    assert json.loads(json.dumps(r2)) == r2  # what the store keeps is what a worker flies


# --- saa mc / export / report on a real LocalCluster ------------------------------------------------------------
def cli(*args) -> tuple[int, str, str]:
    """``saa ARGS`` in this process: (exit code, stdout, stderr)."""
    import contextlib
    import io

    from study.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The reduced study (3 encounters x 2 arms) in saa mc on a LocalCluster, killed with SIGKILL (study process
    and its worker) after two committed runs, then resumed with saa mc --resume on 2 workers."""
    d = tmp_path_factory.mktemp("enc")
    study = d / "reduced.toml"
    study.write_text(reduced_text())
    out = d / "r.sqlite"
    cmd = [
        sys.executable,
        "-m",
        "study.cli",
        "mc",
        str(study),
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-progress",
        "--flight",
        "tests.test_mc_flights:slow_fly",
    ]  # the real flight, 0.25 s slower: killed half way
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        seen = wait_for_rows(out, 2, timeout_s=90.0)
        assert seen >= 2 and proc.poll() is None, "the study committed nothing, or finished before the kill"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    time.sleep(0.2)
    stored = len(list(iter_runs(out)))
    assert 2 <= stored < 6
    code, stdout, stderr = cli("mc", study, "--out", out, "--workers", 2, "--no-progress", "--resume")
    assert code == 0, stderr
    assert f"{6 - stored} runs flown (0 failed), {stored} already stored, 6 in the study" in stdout
    return study, out, stdout


def test_killed_then_resumed_store_has_every_run_once_with_its_geometry_and_weight(flown):
    study, out, _ = flown
    s = load_study(study)
    df = load_results(out)
    assert len(df) == 6 and not df.duplicated(["encounter_index", "arm_id"]).any()
    for _, r in df.iterrows():
        rec = s.record(int(r["encounter_index"]))
        g = rec["geometry"]
        assert r["status"] == "ok" and r["seed"] == rec["flight_seed"]
        assert r["weight"] == g["weight"] and r["flux_weight_m_s"] == g["flux_weight_m_s"]
        assert r["geometry.hmd_m"] == g["hmd_m"] and r["geometry.intruder_aircraft"] == g["intruder_aircraft"]
    conn = sqlite3.connect(out)
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    assert conn.execute("SELECT schema_version FROM study").fetchone()[0] == 3
    assert conn.execute("SELECT COUNT(*) FROM encounter_tracks").fetchone()[0] == 3
    assert conn.execute("SELECT COUNT(DISTINCT code_identity) FROM runs").fetchone()[0] == 1
    conn.close()
    from study.mc.store import ResultStore, StoreError

    with ResultStore(out), pytest.raises(StoreError, match="another saa mc is writing this results file"):
        ResultStore(out)  # one writer, as for a sampled study


def test_weighted_summary_is_the_weighted_mean(flown):
    from study.mc.stats import effective_sample_size, summarize

    _, out, stdout = flown
    df = load_results(out)
    summary = summarize(df).set_index("arm_id")
    ref = df[df["arm_id"] == 0].sort_values("encounter_index")
    w = (ref["weight"] * ref["flux_weight_m_s"]).to_numpy()
    for arm_id in (0, 1):
        y = df[df["arm_id"] == arm_id].sort_values("encounter_index")["nmac"].astype(float).to_numpy()
        assert summary.loc[arm_id, "nmac_rate"] == pytest.approx(np.sum(w * y) / np.sum(w))
        assert summary.loc[arm_id, "nmac_lo"] <= summary.loc[arm_id, "nmac_rate"] <= summary.loc[arm_id, "nmac_hi"]
    assert summary.loc[1, "ess"] == pytest.approx(effective_sample_size(w)) and summary.loc[1, "n"] == 3
    assert "ESS" in stdout and "paired bootstrap" in stdout


def test_report_of_an_encounter_set_store_reflies_the_stored_tracks_exactly(flown, tmp_path):
    _, out, _ = flown
    pdf = tmp_path / "r.pdf"
    code, stdout, stderr = cli("report", out, "-o", pdf, "--worst", 1, "--png-dir", tmp_path / "png")
    assert code == 0, stderr
    assert pdf.stat().st_size > 10_000 and "1 worst runs re-flown" in stdout
    pages = sorted(p.name for p in (tmp_path / "png").iterdir())
    assert pages == [
        "01_summary.png",
        "02_risk_ratios.png",
        "03_geometry.png",
        "04_separation_cdf.png",
        "05_worst_1.png",
    ]
    assert "does not reproduce" not in stderr  # the stored track flies the stored metrics bit for bit


def test_exported_encounter_set_flies_back_with_identical_metrics(flown, tmp_path):
    """saa export --encounters writes the flown set (track-file format); a source = "table" study with the same seed
    flies encounter 0 again (records shipped with the runner's task) to the same metrics, bit for bit."""
    study, out, _ = flown
    exported = tmp_path / "set.parquet"
    code, stdout, stderr = cli("export", out, "--encounters", exported)
    assert code == 0 and "3 encounters" in stdout, stderr
    from study.encounter.track_file import read_encounters

    ids = [i for i, _ in read_encounters(exported, with_ids=True)]
    assert ids == [0, 1, 2]
    text = study.read_text().replace('source = "mitll-uncor"', f'source = "table"\ntable = "{exported.name}"')
    table_study = tmp_path / "table.toml"
    table_study.write_text(text)
    s = load_study(table_study)
    assert s.ships_records and s.n_encounters == 3 and s.for_tasks().table_records is None
    # what a Dask task of the runner does with the records shipped to it
    runs = fly_batch(s.for_tasks(), [(0, arm) for arm in s.arms], DEFAULT_FLIGHT, {0: s.record(0)})
    stored = {r["arm_id"]: r for r in iter_runs(out) if r["encounter_index"] == 0}
    assert [r.status for r in runs] == ["ok", "ok"]
    for r in runs:
        assert r.seed == stored[r.arm_id]["seed"]
        kept = json.loads(stored[r.arm_id]["metrics_json"])
        assert set(kept) == set(r.metrics) and metric_differences(kept, r.metrics) == {}
    code, _, stderr = cli("export", out, "--encounters", tmp_path / "set.txt")
    assert code == 2 and "must end in .csv or .parquet" in stderr


@pytest.mark.slow
def test_the_full_uncor_study(tmp_path):
    """The shipped study in full (1000 encounters x 6 arms, about an hour on 2 cores), then its report."""
    from study.mc.stats import summarize

    out = tmp_path / "uncor.sqlite"
    code, stdout, stderr = cli("mc", UNCOR, "--out", out, "--no-progress")
    assert code == 0, stderr
    summary = summarize(load_results(out))
    runs = load_results(out)
    failed_encounters = runs.loc[runs["status"] == "failed", "encounter_index"].nunique()
    # a diverged aircraft (the host dived into the ground) is a counted failure, its encounter left out of every arm
    assert (summary["n"] == 1000 - failed_encounters).all() and failed_encounters < 20
    assert (summary["nmac_lo"] <= summary["nmac_rate"]).all() and (summary["nmac_rate"] <= summary["nmac_hi"]).all()
    code, _, stderr = cli("report", out, "-o", tmp_path / "uncor.pdf")
    assert code == 0, stderr


def test_a_failed_run_leaves_its_encounter_out_of_every_arm_and_is_counted(flown):
    from study.mc.stats import summarize

    _, out, _ = flown
    df = load_results(out)
    hit = (df["encounter_index"] == 1) & (df["arm_id"] == 1)
    df.loc[hit, "status"] = "failed"
    df.loc[hit, "nmac"] = pd.NA
    s = summarize(df).set_index("arm_id")
    assert list(s["n"]) == [2, 2] and list(s["failed"]) == [0, 1]
    kept = df[df["encounter_index"] != 1]
    ref = kept[kept["arm_id"] == 0].sort_values("encounter_index")
    w = (ref["weight"] * ref["flux_weight_m_s"]).to_numpy()
    assert s.loc[0, "nmac_rate"] == pytest.approx(np.sum(w * ref["nmac"].astype(float).to_numpy()) / np.sum(w))


def test_a_schema_2_store_reads_unweighted_and_gets_the_columns_when_resumed(flown, tmp_path):
    import shutil

    from study.mc.stats import summarize
    from study.mc.store import ResultStore

    _, out, _ = flown
    old = tmp_path / "old.sqlite"
    shutil.copy(out, old)
    conn = sqlite3.connect(old)
    for col in ("weight", "flux_weight_m_s"):
        conn.execute(f"ALTER TABLE runs DROP COLUMN {col}")
    conn.execute("DROP TABLE encounter_tracks")
    conn.execute("UPDATE study SET schema_version = 2")
    conn.commit()
    conn.close()
    df = load_results(old)
    assert len(df) == 6 and df["weight"].isna().all()
    s = summarize(df)
    assert not s["weighted"].any() and list(s["nmac_n"]) == [3, 3]  # the unweighted (Wilson / score) summary
    code, _, stderr = cli("export", old, "--encounters", tmp_path / "set.parquet")
    assert code == 2 and "not an encounter-set store (no stored tracks)" in stderr
    assert not (tmp_path / "set.parquet").exists()
    with ResultStore(old):  # a writer opening it adds the schema-3 columns, empty for the old runs
        pass
    conn = sqlite3.connect(old)
    cols = {r[1] for r in conn.execute("PRAGMA table_info(runs)")}
    conn.close()
    assert {"weight", "flux_weight_m_s"} <= cols and load_results(old)["weight"].isna().all()


def test_report_pages_draw_the_stored_numbers(flown):
    from reports.encounter_set_figures import geometry_figure, risk_ratio_figure, weighted_rows
    from study.mc.stats import summarize

    _, out, _ = flown
    df = load_results(out)
    summary = summarize(df)
    fig = risk_ratio_figure(summary)
    line = next(a for ax in fig.axes for a in ax.get_lines() if a.get_gid() == "risk_ratio_arm1")
    assert line.get_xdata()[0] == summary.loc[1, "risk_ratio"]
    fig = geometry_figure(df)
    points = [c for ax in fig.axes for c in ax.collections if str(c.get_gid()).startswith("geometry_")]
    xy = np.vstack([c.get_offsets() for c in points])
    ref = df[df["arm_id"] == 0]
    assert sorted(xy[:, 0]) == sorted(ref["geometry.hmd_m"]) and sorted(xy[:, 1]) == sorted(ref["geometry.vmd_m"])
    bars = next(c for ax in fig.axes for c in ax.containers if c.get_label() and ax.get_title().startswith("intruder"))
    assert sum(b.get_height() for b in bars) == 3
    _, rows = weighted_rows(summary)
    assert rows[1][1] == "3" and rows[1][3] == "0" and rows[1][2] == f"{summary.loc[1, 'ess']:.1f}"
