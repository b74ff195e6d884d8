"""The results store's guarantees (docs/monte-carlo.md): one self-contained file, one writer, read-only media,
the code identity of every run, and one-line errors for unusable files."""

import dataclasses
import multiprocessing
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from study.cli import main
from study.identity import code_identity
from study.mc import store as store_mod
from study.mc.runner import fly_one
from study.mc.store import ResultStore, StoreError, load_results, stored_identities
from study.mc.studyfile import parse_study
from tests.test_mc_flights import LEVEL_STUDY

ROOT = Path(__file__).resolve().parents[1]
FAKE = "tests.test_mc_flights:fake_fly"


def make_study(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(LEVEL_STUDY)
    return path, parse_study(str(path), LEVEL_STUDY)


def fill(out, study, n=4, close=True):
    """A store holding the first ``n`` encounters of ``study`` (unequipped and equipped), flown without Dask."""
    st = ResultStore(out)
    st.initialise(study, resume=False)
    for i in range(n):
        for arm in study.arms:
            st.write_run(fly_one(study, i, arm, FAKE))
    if close:
        st.close()
    return st


def test_the_sqlite_file_alone_holds_every_run_while_a_writer_is_still_open(tmp_path, monkeypatch):
    # a writer killed without closing: what is in the .sqlite file (what users copy) is what was checkpointed
    monkeypatch.setattr(store_mod, "CHECKPOINT_EVERY_S", 0.0)
    _, study = make_study(tmp_path)
    st = fill(tmp_path / "r.sqlite", study, n=3, close=False)
    copy = tmp_path / "copy" / "r.sqlite"
    copy.parent.mkdir()
    shutil.copyfile(tmp_path / "r.sqlite", copy)  # the -wal is not copied
    assert len(load_results(copy)) == 6
    st.close()
    wal = tmp_path / "r.sqlite-wal"
    assert not wal.exists() or wal.stat().st_size == 0  # truncated on close


def test_a_second_writer_gets_one_clear_error(tmp_path):
    _, study = make_study(tmp_path)
    out = tmp_path / "r.sqlite"
    first = fill(out, study, n=1, close=False)
    with pytest.raises(StoreError, match="another saa mc is writing"):
        ResultStore(out)
    first.close()
    ResultStore(out).close()  # free again once the first has closed


def _create(args):
    out, text, barrier = args
    barrier.wait()
    try:
        st = ResultStore(out)
        st.initialise(parse_study("s.toml", text), resume=False)
        st.close()
        return "ok"
    except StoreError as exc:
        return "StoreError: " + str(exc)
    except Exception as exc:  # anything else is the race this test is about
        return f"{type(exc).__name__}: {exc}"


def test_two_processes_creating_one_store_race_safely(tmp_path):
    ctx = multiprocessing.get_context("fork")
    for trial in range(8):
        out = tmp_path / f"r{trial}.sqlite"
        with ctx.Manager() as manager:
            barrier = manager.Barrier(2)
            with ctx.Pool(2) as pool:
                results = pool.map(_create, [(out, LEVEL_STUDY, barrier)] * 2)
        assert sorted(r.split(":")[0] for r in results) == ["StoreError", "ok"], results
        assert ResultStore(out).stored_study() is not None


def test_every_run_records_the_code_identity_and_resume_refuses_other_code(tmp_path, capsys):
    path, study = make_study(tmp_path)
    out = tmp_path / "r.sqlite"
    fill(out, study, n=2)
    assert stored_identities(out) == [code_identity()]
    ident = code_identity()
    assert " src " in ident and " jsbsim " in ident and " numpy " in ident
    conn = sqlite3.connect(out)
    conn.execute(
        "UPDATE runs SET code_identity = 'saa-envelope 0.0.9 src 000000000000 jsbsim 1.0 numpy 1.0' "
        "WHERE encounter_index = 0"
    )
    conn.commit()
    conn.close()
    st = ResultStore(out)
    with pytest.raises(StoreError, match="other code.*--allow-other-code"):
        st.initialise(study, resume=True)
    st.initialise(study, resume=True, allow_other_code=True)
    st.close()
    assert main(["mc", str(path), "--out", str(out), "--resume", "--no-progress", "--flight", FAKE]) == 2
    assert "--allow-other-code" in capsys.readouterr().err
    assert len(stored_identities(out)) == 2
    assert main(["export", str(out), "--summary"]) == 0
    assert "holds runs of 2 codes" in capsys.readouterr().err


def _without_write_permission(cmd):
    """Run ``cmd`` unable to write where the file modes forbid it, also when the tests run as root."""
    if os.geteuid() == 0:
        cmd = ["setpriv", "--bounding-set=-dac_override,-dac_read_search", "--", *cmd]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)


def test_a_finished_store_on_read_only_media_can_be_exported_and_nothing_is_written_there(tmp_path):
    _, study = make_study(tmp_path)
    media = tmp_path / "media"
    media.mkdir()
    fill(media / "r.sqlite", study, n=3)
    before = sorted(p.name for p in media.iterdir())
    os.chmod(media / "r.sqlite", 0o444)
    os.chmod(media, 0o555)
    try:
        done = _without_write_permission(
            [
                sys.executable,
                "-m",
                "study.cli",
                "export",
                str(media / "r.sqlite"),
                "--csv",
                str(tmp_path / "r.csv"),
                "--summary",
            ]
        )
        refused = _without_write_permission(
            [sys.executable, "-m", "study.cli", "export", str(media / "r.sqlite"), "--csv", str(media / "r.csv")]
        )
    finally:
        os.chmod(media, 0o755)
    assert done.returncode == 0, done.stderr
    assert "r.csv: 6 runs" in done.stdout
    assert sorted(p.name for p in media.iterdir()) == before
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1
    assert "not writable" in refused.stderr and "Traceback" not in refused.stderr


@pytest.mark.parametrize("damage", ["garbage", "truncated", "text", "empty_schema"])
def test_unusable_results_files_give_one_line(tmp_path, capsys, damage):
    path, study = make_study(tmp_path)
    out = tmp_path / "r.sqlite"
    if damage == "garbage":
        out.write_bytes(os.urandom(8192))
    elif damage == "truncated":
        fill(out, study, n=10)
        data = out.read_bytes()
        out.write_bytes(data[:100] + os.urandom(len(data) - 100))  # header kept, pages destroyed
    elif damage == "text":
        out.write_text(LEVEL_STUDY)
    else:
        st = ResultStore(out)
        st.initialise(study, resume=False)
        st.close()
    for argv in (
        ["report", str(out), "-o", str(tmp_path / "x.pdf"), "--worst", "0"],
        ["export", str(out), "--csv", str(tmp_path / "x.csv")],
        ["export", str(out), "--summary"],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(out) in err, err
        if damage == "empty_schema":
            assert "no runs stored yet" in err and "--resume" in err
    assert not (tmp_path / "x.pdf").exists() and not (tmp_path / "x.csv").exists()
    # saa mc will not take a non-store file as its store either
    if damage in ("garbage", "text"):
        assert main(["mc", str(path), "--out", str(out), "--no-progress"]) == 2
        assert "not a results file" in capsys.readouterr().err


def test_a_batch_of_runs_is_stored_as_the_single_runs_would_be_and_all_or_none(tmp_path):
    _, study = make_study(tmp_path)
    runs = [fly_one(study, i, arm, FAKE) for i in range(3) for arm in study.arms]
    runs[1] = dataclasses.replace(runs[1], record=runs[0].record)  # a task's runs share their encounter's record
    one, batch = ResultStore(tmp_path / "one.sqlite"), ResultStore(tmp_path / "batch.sqlite")
    for st in (one, batch):
        st.initialise(study, resume=False)
    for run in runs:
        one.write_run(run)
    batch.write_runs(runs)
    one.close()
    batch.close()
    a, b = load_results(tmp_path / "one.sqlite"), load_results(tmp_path / "batch.sqlite")
    cols = [c for c in a.columns if c not in ("finished_utc", "run_id")]
    pd.testing.assert_frame_equal(a[cols], b[cols])
    # a run that cannot be stored (its key is taken) rolls the whole batch back
    st = ResultStore(tmp_path / "batch.sqlite")
    with pytest.raises(sqlite3.IntegrityError):
        st.write_runs([fly_one(study, 5, study.arms[0], FAKE), runs[0]])
    assert st.count_runs() == len(runs)
    st.close()
