"""One door (issue 23, items 1 and 4): every user-facing command is a ``saa`` sub-command with one output discipline
(never over an input or another output, whole, inside its folder) and one error discipline (one line naming file and
field, exit 2; Ctrl-C exit 130 from start-up), and bounded resources (workers capped, a failed write names the file
and leaves nothing behind)."""

import os
import sqlite3
import subprocess
import sys
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from study.cli import main
from study.cli.mc import cores
from study.encounter.track_file import write_encounters
from study.mc.encounter_study import parse_encounter_study
from study.mc.runner import fly_one
from study.mc.store import ResultStore
from tests.test_encounter_study import reduced_text
from tests.test_trust_outputs import one_line_error

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "study" / "studies"
FAKE = "tests.test_mc_flights:fake_fly"
ENV = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")


def encounter_store(tmp_path, n=2) -> Path:
    """An encounter-set store (3 encounters of the reduced uncor study x 2 arms), flown with the fake flight."""
    study_path = tmp_path / "reduced.toml"
    study_path.write_text(reduced_text(n))
    study = parse_encounter_study(str(study_path), study_path.read_text())
    out = tmp_path / "enc.sqlite"
    with ResultStore(out) as st:
        st.initialise(study, resume=False)
        for i in range(n):
            st.write_runs([fly_one(study, i, arm, FAKE) for arm in study.arms])
    return out


def table_study(tmp_path, table_name="set.csv", n=2) -> Path:
    """A serial encounter-set study over a table ``set.csv`` of ``n`` MIT LL encounters beside it."""
    import numpy as np

    from study.airspace.pairing import PairingDesign, pair
    from study.airspace.uncor import Conditioning, UncorrelatedModel

    model, design = UncorrelatedModel("fwse"), PairingDesign(conditioning=Conditioning(airspace_class="O"))
    encs = [pair(model, design, np.random.default_rng(c)) for c in np.random.SeedSequence(1).spawn(n)]
    write_encounters(encs, tmp_path / table_name)
    text = (STUDIES / "uncor.toml").read_text()
    text = text.replace('source = "mitll-uncor"', f'source = "table"\ntable = "{table_name}"')
    text = "\n".join(line for line in text.splitlines() if not line.startswith(("model", "airspace_class")))
    path = tmp_path / "T.toml"
    path.write_text(text + "\n")
    return path


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# --- one door: the serial runners are saa sub-commands with the output discipline --------------------------------
def test_the_serial_runners_are_saa_sub_commands_that_never_write_over_their_inputs(tmp_path, capsys):
    study = table_study(tmp_path)
    before = snapshot(tmp_path)
    for argv, needle in (
        (["encounter-set", study, "--out", tmp_path / "set.csv"], "--out is the input"),  # the table
        (["encounter-set", study, "--out", study], "--out is the input"),
        (["encounter-set", study, "--out", tmp_path / "a.csv", "--export", tmp_path / "a.csv"], "same file"),
        (["encounter-set", study, "--out", tmp_path / "a.csv", "--export", tmp_path / "set.csv"], "is the input"),
        (["variant-eval", STUDIES / "variant-eval-tune.toml", "--out", STUDIES / "variant-eval-tune.toml"], "input"),
        (["variant-eval", study, "--out", tmp_path / "." / "set.csv"], "--out is the input"),
    ):
        assert main([str(a) for a in argv]) == 2
        one_line_error(capsys, needle)
    assert snapshot(tmp_path) == before
    # the old module entry points are the same commands
    run = subprocess.run(
        [sys.executable, "-m", "study.mc.encounter_set", str(study), "--out", str(tmp_path / "set.csv")],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
    )
    assert run.returncode == 2 and run.stderr.startswith("saa encounter-set: ") and "--out is the input" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and snapshot(tmp_path) == before


def test_the_serial_runners_refuse_bad_studies_and_results_in_one_line(tmp_path, capsys):
    """What gave KeyErrors on main: a table source without its table, an unnamed arm, a CSV of other columns, a
    negative count."""
    ok = (STUDIES / "uncor.toml").read_text()
    cases = {
        "no table": (ok.replace('source = "mitll-uncor"', 'source = "table"'), "[encounters] table"),
        "unnamed arm": (ok.replace('name = "unequipped"\n', ""), "[[arm]] #1 name = None"),
        "arm not a table": ("arm = 3\n" + ok.split("[[arm]]")[0], "[[arm]] must be a list"),
        "model not a model": (ok.replace('model = "fwse"', 'model = "/etc/passwd"'), "model = '/etc/passwd'"),
    }
    for name, (text, needle) in cases.items():
        (tmp_path / "s.toml").write_text(text)
        assert main(["encounter-set", str(tmp_path / "s.toml"), "--out", str(tmp_path / "r.csv")]) == 2, name
        one_line_error(capsys, str(tmp_path / "s.toml"), needle)
    pd.DataFrame({"a": [1], "b": [2]}).to_csv(tmp_path / "wrong.csv", index=False)
    for command in ("encounter-set", "variant-eval"):
        assert main([command, str(tmp_path / "wrong.csv")]) == 2
        one_line_error(capsys, "wrong.csv", "missing column(s)")
    assert main(["encounter-set", str(STUDIES / "uncor.toml"), "--out", str(tmp_path / "r.csv"), "--n", "-3"]) == 2
    one_line_error(capsys, "--n = -3")
    assert main(["variant-eval", str(STUDIES / "variant-eval.toml"), "--out", str(tmp_path / "r.csv"), "--start", "-1"])
    one_line_error(capsys, "--start = -1")
    # arm options are the variant evaluation's: saa encounter-set and saa mc name the command that flies them
    tune = STUDIES / "variant-eval-tune.toml"
    assert main(["encounter-set", str(tune), "--out", str(tmp_path / "r.csv")]) == 2
    one_line_error(capsys, "saa variant-eval")
    assert main(["mc", str(tune), "--out", str(tmp_path / "r.sqlite"), "--no-progress"]) == 2
    one_line_error(capsys, "options", f"saa variant-eval {tune}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml", "wrong.csv"]


def test_export_outputs_never_replace_each_other(tmp_path, capsys):
    store = encounter_store(tmp_path)
    for a, b in (("--encounters", "--parquet"), ("--encounters", "--csv"), ("--csv", "--parquet")):
        same = tmp_path / ("x.parquet" if "--csv" not in (a, b) else "x.csv")
        assert main(["export", str(store), a, str(same), b, str(same)]) == 2
        one_line_error(capsys, "name the same file")
        assert not same.exists()
    assert (
        main(
            [
                "export",
                str(store),
                "--encounters",
                str(tmp_path / "e.parquet"),
                "--parquet",
                str(tmp_path / "p.parquet"),
            ]
        )
        == 0
    )
    assert len(pd.read_parquet(tmp_path / "p.parquet")) == 4 and pd.read_parquet(tmp_path / "e.parquet").shape[0] > 10


def test_saa_mc_refuses_an_sqlite_database_of_another_application(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text((ROOT / "tests" / "test_mc_flights.py").read_text().split('LEVEL_STUDY = """')[1].split('"""')[0])
    for name, sql in (
        ("app.db", "CREATE TABLE runs (id INTEGER, who TEXT); INSERT INTO runs VALUES (1, 'precious');"),
        ("notes.db", "CREATE TABLE notes (t TEXT); INSERT INTO notes VALUES ('precious');"),
        (
            "other-id.db",
            "PRAGMA application_id = 42; CREATE TABLE study (x); CREATE TABLE arms (x); CREATE TABLE runs (x);",
        ),
    ):
        db = tmp_path / name
        conn = sqlite3.connect(db)
        conn.executescript(sql)
        conn.commit()
        conn.close()
        before = db.read_bytes()
        assert main(["mc", str(study), "--out", str(db), "--no-progress", "--flight", FAKE]) == 2
        one_line_error(capsys, str(db), "another application", "new --out")
        assert db.read_bytes() == before, name  # no table added, no WAL switch, no ALTER
        assert not Path(f"{db}-wal").exists()


# --- Ctrl-C and bounded workers ----------------------------------------------------------------------------------
# Runs ``saa ARGS`` as the console script does (sys.argv[0] "saa"), sending itself a real SIGINT (os.kill) the
# moment the named module starts importing: a deterministic point of start-up, whatever the machine's load.
INTERRUPTED_AT = """import os, signal, sys
class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == {module!r}:
            sys.meta_path.remove(self)
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, Interrupt())
sys.argv = ["saa", *sys.argv[1:]]
from study.cli import main
sys.exit(main())
"""


@pytest.mark.parametrize(
    "module", ["argparse", "study.checks", "study.mc.store", "pandas", "study.mc.studyfile", "study.mc.runner"]
)
def test_ctrl_c_at_any_moment_of_start_up_exits_130_without_a_traceback(tmp_path, module):
    """A real SIGINT while ``saa`` imports and parses (from its first instruction to the first flight): exit 130,
    one line, no traceback (on main: a KeyboardInterrupt traceback while importing)."""
    study = tmp_path / "s.toml"
    study.write_text((STUDIES / "example.toml").read_text())
    script = tmp_path / "saa_interrupted.py"
    script.write_text(INTERRUPTED_AT.format(module=module))
    cmd = [sys.executable, str(script), "mc", str(study), "--out", str(tmp_path / "r.sqlite"), "--no-progress"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=120)
    assert run.returncode == 130, (run.returncode, run.stderr)
    assert "Traceback" not in run.stderr and "KeyboardInterrupt" not in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "interrupted" in run.stderr, run.stderr
    assert not (tmp_path / "r.sqlite").exists()


def test_local_workers_are_capped_at_the_cores_unless_a_scheduler_is_given(tmp_path, capsys):
    # private: the flag check alone, because a scheduler address accepted by main() would start a cluster
    from study.cli import build_parser
    from study.cli.mc import _check_numbers

    study = STUDIES / "example.toml"
    n = cores()
    assert 1 <= n <= (os.cpu_count() or 1)
    assert main(["mc", str(study), "--out", str(tmp_path / "r.sqlite"), "--workers", str(n + 1)]) == 2
    one_line_error(capsys, f"--workers = {n + 1}: allowed 1..{n}", "--scheduler")
    assert main(["mc", str(study), "--out", str(tmp_path / "r.sqlite"), "--workers", "1000"]) == 2
    capsys.readouterr()
    assert not (tmp_path / "r.sqlite").exists()

    argv = ["mc", str(study), "--out", str(tmp_path / "r.sqlite"), "--workers", "1000", "--scheduler", "tcp://x:1"]
    assert _check_numbers(build_parser().parse_args(argv)) is None  # a cluster's workers are the scheduler's to count
    assert main(["sensor", "calibrate", "--name", "x", "--workers", "3", "--out", str(tmp_path / "x.toml")]) == 2
    one_line_error(capsys, "--workers = 3")


# --- refusals before any work --------------------------------------------------------------------------------------
def test_report_stress_on_a_store_that_is_not_a_stress_study_is_refused_before_re_flying(tmp_path, capsys, monkeypatch):
    import study.mc.refly as refly

    def no_refly(*args, **kwargs):
        raise AssertionError("re-flown before the store was checked")

    monkeypatch.setattr(refly, "refly_worst", no_refly)
    store = encounter_store(tmp_path)
    assert main(["report", str(store), "-o", str(tmp_path / "x.pdf"), "--stress"]) == 2
    one_line_error(capsys, str(store), "not the results of a stress study", "stress.toml")
    assert not (tmp_path / "x.pdf").exists()


def test_calibrating_a_profile_that_exists_needs_replace(tmp_path, capsys, monkeypatch):
    from study.cli import sensor as cli_sensor
    from study.world.sensing.sensor_profile import PROFILE_DIR

    shipped = (PROFILE_DIR / "realistic.toml").read_bytes()
    calls = []
    monkeypatch.setattr("study.world.sensing.calibration.calibrate.calibrate", lambda *a, **k: calls.append(a))
    assert main(["sensor", "calibrate", "--name", "realistic"]) == 2
    one_line_error(capsys, "realistic.toml", "the profile exists", "--replace")
    assert (PROFILE_DIR / "realistic.toml").read_bytes() == shipped and not calls
    # private: the output planning alone, because main() would go on to a 19-min calibration once it passes
    args = cli_sensor_args(name="realistic", replace=True)
    assert cli_sensor._calibration_outputs(args, PROFILE_DIR) == (PROFILE_DIR / "realistic.toml", None)
    args = cli_sensor_args(name="new", out=str(PROFILE_DIR / "faithful.toml"))
    assert "pass --replace" in cli_sensor._calibration_outputs(args, PROFILE_DIR)[1]
    args = cli_sensor_args(name="new", out=str(tmp_path / "p.toml"), records=str(tmp_path / "p.toml"))
    assert "--records must end in .npz" in cli_sensor._calibration_outputs(args, PROFILE_DIR)[1]


def cli_sensor_args(name, replace=False, out=None, records=None, counts=()):
    class Args:
        pass

    args = Args()
    args.name, args.replace, args.out, args.records, args.false_track_counts = name, replace, out, records, list(counts)
    return args


# --- failed writes -------------------------------------------------------------------------------------------------
LIMITED = """import resource, sys
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
from study.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_a_report_that_cannot_be_written_names_the_file_and_leaves_nothing(tmp_path):
    """The file system refuses the write (file size limit: what a full disk does to the writer): one line naming
    the PDF, exit 2, no PDF and no temporary file (on main: a zlib traceback)."""
    store = encounter_store(tmp_path)
    before = snapshot(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    script = tmp_path / "limited.py"
    script.write_text(LIMITED.format(limit=40_000))
    run = subprocess.run(
        [sys.executable, str(script), "report", str(store), "-o", str(out / "x.pdf"), "--worst", "0"],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=300,
    )
    assert run.returncode == 2, run.stderr
    err = run.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and f"{out / 'x.pdf'}: cannot write" in err, err
    assert list(out.iterdir()) == []
    assert {k: v for k, v in snapshot(tmp_path).items() if k != "limited.py"} == before


def test_an_export_that_fails_names_the_output_not_its_temporary(tmp_path, monkeypatch, capsys):
    store = encounter_store(tmp_path)

    def disk_full(self, path, **kwargs):
        Path(path).write_text("half")
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(pd.DataFrame, "to_parquet", disk_full)
    assert main(["export", str(store), "--parquet", str(tmp_path / "x.parquet")]) == 2
    err = one_line_error(capsys, f"{tmp_path / 'x.parquet'}: cannot write", "No space left on device")
    assert ".tmp" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["enc.sqlite", "reduced.toml"]


def test_every_sub_command_module_is_registered_and_the_old_modules_are_aliases():
    from study.cli import COMMANDS, build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) == {c.replace("_", "-") for c in COMMANDS}
    cli_modules = {p.stem for p in (ROOT / "study" / "cli").glob("*.py")} - {"__init__", "__main__"}
    assert cli_modules == set(COMMANDS)
    for module in ("encounter_set", "variant_eval"):
        text = (ROOT / "study" / "mc" / f"{module}.py").read_text()
        assert "argparse" not in text and f'main(["{module.replace("_", "-")}"' in text
    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"] == {"saa": "study.cli:main"}
