"""Results store and runner: round trip, failed runs, resume, study mismatch, export, re-fly."""

import json
import math
import sqlite3

import pandas as pd
import pytest

from study.cli import main
from study.mc.runner import run_study
from study.mc.sampling import sample_encounter
from study.mc.store import StoreError, load_results, refly_spec, worst_runs
from study.mc.studyfile import parse_study
from tests.test_mc_flights import LEVEL_STUDY, fake_fly

ARMS = """
[[arm]]
name = "a"
overrides = {"saa.r0_rad" = 0.08}
[[arm]]
name = "b"
overrides = {"saa.r0_rad" = 0.12}
"""


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def write_study(tmp_path, text=LEVEL_STUDY + ARMS, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_round_trip_and_failed_runs_are_stored_with_their_reason(tmp_path, client):
    path = write_study(tmp_path)
    out = tmp_path / "r.sqlite"
    res = run_study(path, out, client=client, progress=False, flight="tests.test_mc_flights:raising_fly")
    assert (res.total, res.ok, res.failed) == (30, 20, 10)  # odd encounters fail in the 2 equipped arms
    df = load_results(out)
    assert len(df) == 30 and not df.duplicated(["encounter_index", "arm_id"]).any()
    failed = df[df.status == "failed"]
    assert set(failed.encounter_index) == {1, 3, 5, 7, 9} and set(failed.arm_id) == {1, 2}
    assert all("AircraftDiverged" in e and "test divergence in encounter" in e for e in failed.error)
    assert failed.min_separation_m.isna().all()
    # stored values equal the flight function called directly on the re-sampled encounter
    s = parse_study(str(path), path.read_text())
    for _, row in df[df.status == "ok"].iterrows():
        rec = sample_encounter(s, int(row.encounter_index))
        expect = fake_fly(rec, s.arms[int(row.arm_id)], rec["flight_seed"])
        assert row.seed == rec["flight_seed"]
        assert row.min_separation_m == expect["min_separation_m"]  # bit for bit
        assert bool(row.nmac) == expect["nmac"] and row.n_switches == expect["n_switches"]
        assert json.loads(row.metrics_json)["noise"] == expect["noise"]
        assert json.loads(row.inputs_json) == rec
    # schema: WAL, unique key, study row
    conn = sqlite3.connect(out)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    study_row = conn.execute("SELECT study_toml, study_seed FROM study").fetchone()
    assert study_row == (path.read_text(), 11)
    with pytest.raises(sqlite3.IntegrityError):
        conn.execute(
            "INSERT INTO runs (encounter_index, arm_id, seed, threatening, inputs_json, status, "
            "software_version, finished_utc) VALUES (0, 0, 1, 1, '{}', 'ok', 'x', 'now')"
        )
    conn.close()


def test_resume_skips_stored_runs_and_retry_failed_reflies(tmp_path, client):
    path = write_study(tmp_path)
    out = tmp_path / "r.sqlite"
    first = run_study(
        path, out, client=client, progress=False, max_encounters=4, flight="tests.test_mc_flights:raising_fly"
    )
    assert (first.total, first.flown) == (12, 12)
    with pytest.raises(StoreError, match="--resume"):
        run_study(path, out, client=client, progress=False, flight="tests.test_mc_flights:raising_fly")
    second = run_study(
        path, out, client=client, progress=False, resume=True, flight="tests.test_mc_flights:raising_fly"
    )
    assert (second.skipped, second.flown, second.total) == (12, 18, 30)
    before = load_results(out).set_index(["encounter_index", "arm_id"])
    third = run_study(
        path,
        out,
        client=client,
        progress=False,
        resume=True,
        retry_failed=True,
        flight="tests.test_mc_flights:fake_fly",
    )
    assert (third.skipped, third.ok, third.failed) == (20, 10, 0)
    after = load_results(out).set_index(["encounter_index", "arm_id"])
    assert (after.status == "ok").all() and len(after) == 30
    kept = before[before.status == "ok"].index
    pd.testing.assert_series_equal(after.loc[kept, "finished_utc"], before.loc[kept, "finished_utc"])


def test_a_changed_study_is_refused(tmp_path, client):
    path = write_study(tmp_path)
    out = tmp_path / "r.sqlite"
    run_study(path, out, client=client, progress=False, max_encounters=1, flight="tests.test_mc_flights:fake_fly")
    # a comment or a larger encounter count is the same study ...
    path.write_text("# a comment\n" + LEVEL_STUDY.replace("encounters = 10", "encounters = 12") + ARMS)
    assert (
        run_study(
            path,
            out,
            client=client,
            progress=False,
            resume=True,
            max_encounters=2,
            flight="tests.test_mc_flights:fake_fly",
        ).flown
        == 3
    )
    # ... another seed is not
    path.write_text(LEVEL_STUDY.replace("seed = 11", "seed = 12") + ARMS)
    with pytest.raises(StoreError, match=r"holds the results of another study.*s\.toml differs"):
        run_study(path, out, client=client, progress=False, resume=True, flight="tests.test_mc_flights:fake_fly")
    assert main(["mc", str(path), "--out", str(out), "--resume", "--no-progress"]) == 2


def test_export_csv_parquet_and_refly(tmp_path, client):
    path = write_study(tmp_path)
    out = tmp_path / "r.sqlite"
    run_study(path, out, client=client, progress=False, flight="tests.test_mc_flights:fake_fly")
    csv, pq = tmp_path / "o.csv", tmp_path / "o.parquet"
    assert main(["export", str(out), "--csv", str(csv), "--parquet", str(pq)]) == 0
    df = load_results(out)
    from_csv, from_pq = pd.read_csv(csv), pd.read_parquet(pq)
    assert len(from_csv) == len(from_pq) == len(df) == 30
    assert from_pq["min_separation_m"].tolist() == df["min_separation_m"].tolist()
    assert from_csv["geometry.miss_horizontal_m"].tolist() == pytest.approx(df["geometry.miss_horizontal_m"].tolist())
    worst = worst_runs(out, 3)
    seps = sorted(df.min_separation_m)[:3]
    s = parse_study(str(path), path.read_text())
    for spec, sep in zip(worst, seps, strict=True):
        again = fake_fly(spec["record"], spec["arm"], spec["seed"])
        assert again["min_separation_m"] == sep
        assert spec["arm"] == s.arms[spec["arm"]["arm_id"]]
    one = refly_spec(out, int(df.run_id.iloc[4]))
    assert one["record"] == sample_encounter(s, int(df.encounter_index.iloc[4]))
    with pytest.raises(KeyError):
        refly_spec(out, 10_000)
    assert not math.isnan(df.max_path_deviation_m.iloc[0])
