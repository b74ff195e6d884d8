"""Outputs never replace inputs, are written whole or not at all, stay under the output folder, and bad command
lines get one line (file, field, what is allowed) with nothing written."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from study.cli import main
from study.mc.runner import fly_one
from study.mc.store import ResultStore, wait_for_rows
from study.mc.studyfile import parse_study
from study.outputs import safe_name
from tests.test_mc_flights import LEVEL_STUDY
from tests.test_trust_store import _without_write_permission

ROOT = Path(__file__).resolve().parents[1]
FAKE = "tests.test_mc_flights:fake_fly"
ARMS = '\n[[arm]]\nname = "a"\noverrides = {"saa.r0_rad" = 0.08}\n'
HEAD_ON = ROOT / "study" / "scenarios" / "paper-1-head-on.toml"


@pytest.fixture
def results(tmp_path):
    """A small store: 3 encounters x (unequipped, arm a), flown without Dask."""
    path = tmp_path / "s.toml"
    path.write_text(LEVEL_STUDY + ARMS)
    study = parse_study(str(path), path.read_text())
    out = tmp_path / "r.sqlite"
    st = ResultStore(out)
    st.initialise(study, resume=False)
    for i in range(3):
        for arm in study.arms:
            st.write_run(fly_one(study, i, arm, FAKE))
    st.close()
    return out


def one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    return err


def test_outputs_never_replace_inputs(tmp_path, results, capsys):
    store_bytes = results.read_bytes()
    for argv in (
        ["export", str(results), "--csv", str(results)],
        ["export", str(results), "--parquet", str(tmp_path / "." / "r.sqlite")],
        ["report", str(results), "-o", str(results), "--worst", "0"],
    ):
        assert main(argv) == 2
        one_line_error(capsys, "would destroy the input")
        assert results.read_bytes() == store_bytes
    scenario = tmp_path / "s1.toml"
    scenario.write_text(HEAD_ON.read_text())
    assert main(["run", str(scenario), "--report", str(scenario)]) == 2
    one_line_error(capsys, "would destroy the input")
    assert scenario.read_text() == HEAD_ON.read_text()
    study = tmp_path / "s.toml"
    text = study.read_text()
    assert main(["mc", str(study), "--out", str(study), "--no-progress"]) == 2
    one_line_error(capsys, "would destroy the input")
    assert study.read_text() == text
    os.link(results, tmp_path / "hard.sqlite")  # another name of the same file is the same input
    assert main(["export", str(results), "--csv", str(tmp_path / "hard.sqlite")]) == 2
    one_line_error(capsys, "would destroy the input")


def test_bad_output_places_get_one_line(tmp_path, results, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    assert main(["export", str(results), "--csv", str(folder)]) == 2
    one_line_error(capsys, "is a folder")
    assert main(["report", str(results), "-o", str(folder), "--worst", "0"]) == 2
    one_line_error(capsys, "is a folder")
    assert main(["mc", str(tmp_path / "s.toml"), "--out", str(folder), "--no-progress"]) == 2
    one_line_error(capsys, "is a folder")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["export", str(results), "--csv", str(blocker / "sub" / "x.csv")]) == 2
    one_line_error(capsys, "cannot create the folder")
    # a missing folder is created
    assert main(["export", str(results), "--csv", str(tmp_path / "new" / "x.csv")]) == 0
    assert len(pd.read_csv(tmp_path / "new" / "x.csv")) == 6
    capsys.readouterr()
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    try:
        runs = [
            _without_write_permission([sys.executable, "-m", "study.cli", *argv])
            for argv in (
                ["export", str(results), "--csv", str(ro / "x.csv")],
                ["report", str(results), "-o", str(ro / "x.pdf"), "--worst", "0"],
                ["mc", str(tmp_path / "s.toml"), "--out", str(ro / "r.sqlite"), "--no-progress"],
            )
        ]
    finally:
        os.chmod(ro, 0o755)
    for run in runs:
        assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
        assert "not writable" in run.stderr
    assert list(ro.iterdir()) == []


def test_an_export_that_fails_half_way_leaves_the_old_file_and_no_temporary(tmp_path, results, monkeypatch):
    target = tmp_path / "x.csv"
    target.write_text("the previous export\n")

    def half_then_fail(self, path, **kwargs):
        Path(path).write_text("run_id,half a row")
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(pd.DataFrame, "to_csv", half_then_fail)
    assert main(["export", str(results), "--csv", str(target)]) == 2
    assert target.read_text() == "the previous export\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.sqlite", "s.toml", "x.csv"]


def test_exports_get_the_mode_of_any_new_file_under_the_umask(tmp_path, results):
    old = os.umask(0o027)
    try:
        assert main(["export", str(results), "--csv", str(tmp_path / "x.csv")]) == 0
        (tmp_path / "plain").write_text("")
    finally:
        os.umask(old)
    assert (tmp_path / "x.csv").stat().st_mode & 0o777 == (tmp_path / "plain").stat().st_mode & 0o777 == 0o640


def test_bad_numbers_and_names_on_the_command_line_are_refused(tmp_path, results, capsys):
    assert main(["export", str(results), "--timeseries-worst", "-5", "--csv", str(tmp_path / "t.csv")]) == 2
    one_line_error(capsys, "--timeseries-worst = -5", "allowed 1 or more")
    assert main(["report", str(results), "-o", str(tmp_path / "x.pdf"), "--arm", "typo"]) == 2
    one_line_error(capsys, "--arm 'typo'", "choose one of a")
    assert main(["mc", str(tmp_path / "s.toml"), "--out", str(tmp_path / "n.sqlite"), "--encounters", "0"]) == 2
    one_line_error(capsys, "--encounters = 0")
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "x.pdf").exists()
    assert not (tmp_path / "n.sqlite").exists()


def test_names_used_in_paths_stay_inside_the_output_folder(tmp_path, capsys):
    assert safe_name("../../x") == "x" and safe_name("/etc/passwd") == "etc_passwd" and safe_name("..") == "output"
    scenario = tmp_path / "evil.toml"
    text = HEAD_ON.read_text().replace('name = "paper-1-head-on"', 'name = "../../escaped"')
    scenario.write_text(
        text.replace('dynamics = "jsbsim"', 'dynamics = "kinematic"').replace("duration_s = 60.0", "duration_s = 5.0")
    )
    out = tmp_path / "deep" / "a" / "out"
    assert main(["demo", "--scenario", str(scenario), "--out", str(out)]) == 0
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert "deep/a/out/escaped.pdf" in written
    assert all(w.startswith("deep/a/out/") for w in written if w != "evil.toml"), written


def test_ctrl_c_stops_saa_mc_cleanly_and_prints_the_resume_command(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(LEVEL_STUDY.replace("encounters = 10", "encounters = 40"))
    out = tmp_path / "r.sqlite"
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.Popen(
        [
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
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert wait_for_rows(out, 2, timeout_s=60.0) >= 2
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert re.search(r"continue with: saa mc \S+s\.toml --out \S+r\.sqlite --resume", err), err
    time.sleep(0.1)
    wal = Path(str(out) + "-wal")
    assert not wal.exists() or wal.stat().st_size == 0  # closed cleanly: the .sqlite holds every run
