"""Execution: local processes vs a real distributed.LocalCluster bit for bit; SIGKILL mid-study and resume."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from study.mc.runner import MAX_BATCH, batch_size, run_study
from study.mc.store import iter_runs, wait_for_rows

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "study" / "studies" / "example.toml"
N_ENCOUNTERS = 3  # x 4 arms (unequipped, near-ideal-detector, skid, bank) = 12 real flights

COMPARED = (
    "encounter_index",
    "arm_id",
    "seed",
    "threatening",
    "inputs_json",
    "status",
    "error",
    "min_separation_m",
    "t_min_s",
    "horizontal_sep_m",
    "vertical_sep_m",
    "nmac",
    "lowc",
    "maneuvered",
    "avoid_start_s",
    "avoid_stop_s",
    "n_switches",
    "max_path_deviation_m",
    "time_to_rejoin_s",
    "outcome",
    "metrics_json",
)


def content(path):
    """Everything of the runs that must be reproducible (not run ids, wall times, workers or clock times)."""
    return {(r["encounter_index"], r["arm_id"]): tuple(r[k] for k in COMPARED) for r in iter_runs(path)}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run in local mode (its own LocalCluster of 2 processes), one run per task."""
    out = tmp_path_factory.mktemp("ref") / "ref.sqlite"
    res = run_study(EXAMPLE, out, workers=2, max_encounters=N_ENCOUNTERS, progress=False, batch=1)
    assert (res.total, res.ok, res.failed) == (12, 12, 0)
    return content(out)


def test_distributed_cluster_matches_local_run_bit_for_bit(reference, tmp_path):
    from distributed import LocalCluster

    out = tmp_path / "dist.sqlite"
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        res = run_study(EXAMPLE, out, scheduler=cluster.scheduler_address, max_encounters=N_ENCOUNTERS, progress=False)
    assert res.ok == 12
    got = content(out)
    assert got == reference
    # and the runs are real: the equipped arms manoeuvred on threatening encounters, unequipped never
    rows = list(iter_runs(out))
    assert all(r["maneuvered"] == 0 for r in rows if r["arm_id"] == 0)
    assert any(r["maneuvered"] == 1 for r in rows if r["arm_id"] > 0 and r["threatening"])


def test_several_runs_per_task_match_one_run_per_task_bit_for_bit(reference, tmp_path):
    assert batch_size(12, 2) == 3  # the default here; the reference flew one run per task
    out = tmp_path / "batched.sqlite"
    res = run_study(EXAMPLE, out, workers=2, max_encounters=N_ENCOUNTERS, progress=False, batch=5)  # 5 + 5 + 2
    assert (res.total, res.ok, res.failed) == (12, 12, 0)
    assert content(out) == reference


def test_batch_size_keeps_two_tasks_per_worker_thread_and_a_ceiling():
    assert batch_size(600, 2) == MAX_BATCH  # the example study on 2 cores: 38 tasks
    assert batch_size(1200, 64) == 9  # 134 tasks, 2.1 per thread
    assert batch_size(100_000, 64) == MAX_BATCH
    assert batch_size(3, 64) == 1


def test_sigkill_mid_study_then_resume_loses_and_duplicates_nothing(reference, tmp_path):
    out = tmp_path / "killed.sqlite"
    cmd = [
        sys.executable,
        "-m",
        "study.cli",
        "mc",
        str(EXAMPLE),
        "--out",
        str(out),
        "--workers",
        "2",
        "--encounters",
        str(N_ENCOUNTERS),
        "--no-progress",
        "--flight",
        "tests.test_mc_flights:slow_fly",
    ]
    # own session, so the kill reaches the study process and its worker processes (as a killed batch job would)
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        seen = wait_for_rows(out, 3, timeout_s=60.0)
        assert seen >= 3, "the study committed nothing within 60 s"
        assert proc.poll() is None, "the study finished before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    time.sleep(0.2)
    conn = sqlite3.connect(out)
    assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    stored = conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    conn.close()
    assert 3 <= stored < 12
    partial = content(out)
    assert all(reference[k] == v for k, v in partial.items())  # what was committed is complete and right

    resumed = subprocess.run([*cmd[:-2], "--resume"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{12 - stored} runs flown" in resumed.stdout and f"{stored} already stored" in resumed.stdout
    conn = sqlite3.connect(out)
    keys = conn.execute("SELECT encounter_index, arm_id, COUNT(*) FROM runs GROUP BY 1, 2").fetchall()
    conn.close()
    assert len(keys) == 12 and all(n == 1 for *_k, n in keys)
    assert content(out) == reference


def test_a_worker_that_dies_is_retried_and_nothing_is_lost(tmp_path, monkeypatch):
    monkeypatch.setenv("SAA_TEST_DIE_DIR", str(tmp_path))  # inherited by the worker processes
    out = tmp_path / "dying.sqlite"
    res = run_study(EXAMPLE, out, workers=2, max_encounters=3, progress=False, flight="tests.test_mc_flights:dying_fly")
    assert (tmp_path / "died-once").exists()  # a worker really died
    assert (res.total, res.ok, res.failed) == (12, 12, 0)  # 3 encounters x 4 arms
    rows = {(r["encounter_index"], r["arm_id"]): r for r in iter_runs(out)}
    assert len(rows) == 12 and rows[(1, 1)]["status"] == "ok"
