"""A test that finds the doors itself (issue 23, item 5).

It walks the ``saa`` parser for every sub-command (a new one, or a new option that can name a file, fails
``test_every_door_is_known`` until it is classified here) and the source for every module that reads a file (a new
reader fails ``test_every_reader_is_a_fuzzed_format``), then fuzzes each:

* every output flag of every command over every input of that command, through path tricks (the same name,
  ``./``, ``sub/..``, a hard link, a symbolic link), over every other output flag, onto a folder, under a file;
* every number option with the values people mistype (-1, 0, nan, inf, 1e400);
* every file format the project reads, field by field / column by column (deleted, wrong type, NaN, inf, out of
  range, unknown) and as a whole (empty, truncated, binary, a folder).

A probe counts as a traceback (an exception other than the format's own error, or ``Traceback`` on stderr), a
silent wrong result (a refusal that should have happened did not: the command went on to its work, or a damaged
file loaded), or data lost (any input's bytes changed, or a file appeared or vanished). Nothing is flown: the
functions that fly or write reports are replaced by a stub that records that the command got that far. The counts
are printed (``pytest tests/test_fuzz_doors.py -n 0 -s``, ``FUZZ`` lines); the ``slow`` variant runs every path
trick and every mutant of every shipped file (``-m slow``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import re
import shutil
import sqlite3
import tomllib
from pathlib import Path

import pandas as pd
import pytest
import tomli_w

from study.cli import build_parser, main
from tests.test_fuzz_inputs import _MISSING, leaves, mutated
from tests.test_mc_flights import LEVEL_STUDY
from tests.test_trust_doors import encounter_store, table_study

ROOT = Path(__file__).resolve().parents[1]

# --- the doors --------------------------------------------------------------------------------------------------
# Per leaf command: the options (or positionals) that name an input file, an output file, an output folder; and
# the string options that name no file (so that every option that could take a path is classified).
DOORS = {
    "demo": {"in": ["--scenario"], "out": [], "outdir": ["--out"], "names": []},
    "fly": {"in": [], "out": [], "outdir": [], "names": []},
    "run": {
        "in": ["scenario"],
        "out": ["--report", "--acmi", "--kml", "--daa", "--daa-equipped"],
        "outdir": [],
        "names": [],
    },
    "mc": {"in": ["study"], "out": ["--out"], "outdir": [], "names": ["--scheduler", "--flight", "--halfwidth-arms"]},
    "encounter-set": {"in": ["study"], "out": ["--out", "--export"], "outdir": [], "names": []},
    "variant-eval": {"in": ["study"], "out": ["--out"], "outdir": [], "names": []},
    "report": {"in": ["results"], "out": ["-o"], "outdir": ["--png-dir"], "names": ["--arm"]},
    "export": {
        "in": ["results"],
        "out": ["--csv", "--parquet", "--encounters", "--acmi", "--kml", "--daa", "--daa-equipped"],
        "outdir": [],
        "names": [],
    },
    "sensor calibrate": {
        "in": ["--false-track-counts"],
        "out": ["--out", "--records"],
        "outdir": [],
        "names": ["--name"],
    },
    "sensor false-tracks": {"in": ["--counts"], "out": [], "outdir": [], "names": ["--profile"]},
    "sensor show": {"in": [], "out": [], "outdir": [], "names": ["name"]},
    "sensor compare": {"in": ["--scenario"], "out": ["--json"], "outdir": [], "names": ["--profile"]},
}
# Where each command starts its work (flights, calibration, report drawing): replaced by WORK in the fuzz.
WORK = (
    "study.encounter.engine.run_encounter",
    "study.mc.runner._client",  # run_study opens (and checks) the store first, then starts the cluster
    "study.mc.encounter_set.fly",
    "study.mc.encounter_set.encounters_of",
    "study.mc.variant_eval.fly",
    "study.mc.refly.refly_worst",
    "study.mc.refly.refly",
    "reports.study_report.write_study_report",
    "reports.stress_report.write_stress_report",
    "study.world.sensing.calibration.calibrate.calibrate",
    "study.encounter.sensor_compare.compare",
)


class ReachedWork(BaseException):  # noqa: N818 (not an error: the command got past its checks)
    """Raised by the stubs of ``WORK``: a BaseException, so that no ``except Exception`` of the command hides it."""


def leaf_commands(parser=None, prefix=()):
    """``(name, parser)`` of every leaf sub-command of ``saa`` (``sensor calibrate``, not ``sensor``)."""
    parser = parser or build_parser()
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield " ".join(prefix), parser
        return
    for action in subs:
        for name, sub in action.choices.items():
            yield from leaf_commands(sub, (*prefix, name))


def flag(action) -> str:
    return action.option_strings[0] if action.option_strings else action.dest


def path_like(action) -> bool:
    """An option that could be given a file name: a stored value without a numeric type or a fixed choice."""
    return (
        isinstance(action, argparse._StoreAction)
        and action.choices is None
        and action.type not in (int, float)
        and not isinstance(action, argparse._HelpAction)
    )


def counter():
    return {"probes": 0, "tracebacks": 0, "silent wrong results": 0, "data lost": 0}


def report(name, counts, problems):
    print(f"FUZZ {name}: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    assert counts["probes"] > 0
    assert not problems, f"{len(problems)} problems of {counts['probes']} probes:\n" + "\n".join(problems[:30])
    assert counts["tracebacks"] == counts["silent wrong results"] == counts["data lost"] == 0


def test_every_door_is_known():
    """Every sub-command is fuzzed below, and every option of it that could name a file is classified."""
    found = dict(leaf_commands())
    assert set(found) == set(DOORS), "classify the new sub-command in DOORS: " + str(set(found) ^ set(DOORS))
    for name, parser in found.items():
        known = {f for kind in DOORS[name].values() for f in kind}
        for action in parser._actions:
            if path_like(action):
                assert flag(action) in known, f"saa {name} {flag(action)}: an input, an output, or a name?"
        assert known <= {flag(a) for a in parser._actions}, f"saa {name}: DOORS names options it does not have"


# --- the world the probes run in ---------------------------------------------------------------------------------
def counts_line(**change) -> str:
    from study.world.sensing.calibration import false_track_count as ftc
    from study.world.sensing.calibration.false_track_count import TAU_LADDER

    row = {
        "background": "blue_sky",
        "seed": 11,
        "chunk": 0,
        "frames": 20_000,
        "taus": TAU_LADDER.tolist(),
        "onsets": [0] * len(TAU_LADDER),
        "settings": ftc.count_settings(),
        **change,
    }
    return json.dumps(row)


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """One valid input of every kind, and the valid command line of every sub-command over them."""
    d = tmp_path_factory.mktemp("world")
    (d / "scenario.toml").write_text((ROOT / "study" / "scenarios" / "paper-1-head-on.toml").read_text())
    (d / "study.toml").write_text(LEVEL_STUDY)
    table_study(d)  # T.toml over set.csv
    encounter_store(d)  # enc.sqlite (+ reduced.toml)
    (d / "counts.jsonl").write_text(counts_line() + "\n")
    (d / "out").mkdir()
    inputs = {
        "--scenario": d / "scenario.toml",
        "scenario": d / "scenario.toml",
        "study": {"mc": d / "study.toml", "encounter-set": d / "T.toml", "variant-eval": d / "T.toml"},
        "results": d / "enc.sqlite",
        "--false-track-counts": d / "counts.jsonl",
        "--counts": d / "counts.jsonl",
    }
    base = {
        "demo": ["--scenario", inputs["--scenario"]],
        "fly": ["--seconds", "1"],
        "run": [inputs["scenario"]],
        "mc": [d / "study.toml", "--out", d / "out" / "r.sqlite", "--no-progress"],
        "encounter-set": [d / "T.toml", "--out", d / "out" / "r.csv"],
        "variant-eval": [d / "T.toml", "--out", d / "out" / "v.csv"],
        "report": [inputs["results"], "-o", d / "out" / "r.pdf"],
        "export": [inputs["results"]],
        "sensor calibrate": [
            "--name",
            "fuzzed",
            "--out",
            d / "out" / "p.toml",
            "--false-track-counts",
            d / "counts.jsonl",
        ],
        "sensor false-tracks": ["--counts", d / "counts.jsonl"],
        "sensor show": ["realistic"],
        "sensor compare": ["--scenario", inputs["--scenario"]],
    }
    return d, inputs, base


def input_of(inputs, command, name):
    value = inputs[name]
    return value[command] if isinstance(value, dict) else value


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every regular file's bytes (a symbolic link is a name of another file, not data)."""
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.is_symlink()
    }


def restore(folder: Path, files: dict[str, bytes]) -> None:
    for p in sorted(folder.rglob("*"), reverse=True):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            continue
        if p.is_file() and rel not in files:
            p.unlink()
        elif p.is_dir() and not any(k.startswith(rel + "/") for k in files) and rel != "out":
            shutil.rmtree(p)
    for rel, data in files.items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_bytes(data)


@pytest.fixture
def stubbed(monkeypatch):
    """The command's work replaced by ``ReachedWork``."""
    import importlib

    def stop(*args, **kwargs):
        raise ReachedWork

    for target in WORK:
        module, name = target.rsplit(".", 1)
        monkeypatch.setattr(importlib.import_module(module), name, stop)


def probe(argv, folder: Path, expect_refusal: bool, counts, problems, label: str) -> None:
    """Run ``saa argv`` in this process and classify what happened (the module docstring)."""
    counts["probes"] += 1
    before = snapshot(folder)
    err, out = io.StringIO(), io.StringIO()
    code, escaped = None, None
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse: a usage error is exit 2 with its one usage line
            code = exc.code
        except ReachedWork:
            code = "work"
        except Exception as exc:  # noqa: BLE001 (a traceback for the user)
            escaped = exc
    text = err.getvalue().strip()
    if escaped is not None or "Traceback" in text:
        counts["tracebacks"] += 1
        problems.append(f"{label}: traceback {type(escaped).__name__ if escaped else ''}: {escaped or text[-300:]}")
    elif expect_refusal and (code in (0, "work") or code is None):
        counts["silent wrong results"] += 1
        problems.append(f"{label}: not refused (exit {code})")
    elif code == 2 and (not text or len(text.splitlines()) > 1 and not text.startswith("usage:")):
        counts["tracebacks"] += 1  # a refusal the user cannot read as one line counts as a traceback
        problems.append(f"{label}: refusal not one line: {text[:300]!r}")
    after = snapshot(folder)
    changed = {k for k in before if after.get(k) != before[k]} | (set(after) - set(before))
    expected = set() if expect_refusal else {k for k in after if k.startswith("out/")}
    if (changed - expected) or (set(before) - set(after)):
        counts["data lost"] += 1
        problems.append(f"{label}: files changed {sorted((changed - expected) | (set(before) - set(after)))}")
    restore(folder, before)


def tricks(target: Path, folder: Path, full: bool):
    """Other names of ``target``: as given, ``./``, ``sub/..``, a hard link, a symbolic link."""
    yield "same", target
    yield "dot", Path(str(target.parent) + "/./" + target.name)
    if full:
        yield "updown", target.parent / "out" / ".." / target.name
        link = folder / f"hard-{target.name}"
        if not link.exists():
            os.link(target, link)
        yield "hard link", link
        sym = folder / f"sym-{target.name}"
        sym.unlink(missing_ok=True)
        sym.symlink_to(target)
        yield "symlink", sym


def output_probes(command, world, full):
    """(label, argv, expect_refusal) for every output flag of ``command`` over every input and other output."""
    d, inputs, base = world
    door = DOORS[command]
    argv0 = [*command.split(), *base[command]]
    outs = door["out"] + door["outdir"]
    for out_flag in outs:
        for in_flag in door["in"]:
            for how, path in tricks(input_of(inputs, command, in_flag), d, full):
                yield f"{command} {out_flag} over {in_flag} ({how})", with_flag(argv0, out_flag, path), True
        for other in outs:
            if other != out_flag and not (out_flag in door["outdir"] and other in door["outdir"]):
                same = d / "out" / ("same.csv" if out_flag not in door["outdir"] else "samedir")
                argv = with_flag(with_flag(argv0, out_flag, same), other, same)
                yield f"{command} {out_flag} and {other} one path", argv, True
        if out_flag in door["out"]:
            yield f"{command} {out_flag} a folder", with_flag(argv0, out_flag, d / "out"), True
            yield f"{command} {out_flag} under a file", with_flag(argv0, out_flag, d / "study.toml" / "x.csv"), True
        else:
            yield f"{command} {out_flag} a file", with_flag(argv0, out_flag, d / "study.toml"), True


def with_flag(argv, name, value):
    """``argv`` with option ``name`` set to ``value`` (replaced if present; a positional is replaced in place)."""
    argv = list(argv)
    if not name.startswith("-"):
        return argv  # positionals are the inputs, set in base
    if name in argv:
        argv[argv.index(name) + 1] = value
        return argv
    return [*argv, name, value]


def number_probes(command, world):
    d, _, base = world
    parser = dict(leaf_commands())[command]
    for action in parser._actions:
        if isinstance(action, argparse._StoreAction) and action.type in (int, float) and action.option_strings:
            for value in ("-1", "0", "nan", "inf", "1e400"):
                argv = with_flag([*command.split(), *base[command]], flag(action), value)
                yield f"{command} {flag(action)} {value}", argv


@pytest.mark.parametrize("command", sorted(DOORS))
def test_no_output_can_destroy_an_input_or_another_output(command, world, stubbed):
    """Every output flag of every command over every input (five names for it), over every other output, onto a
    folder and under a file: refused in one line, nothing changed; every number option's mistypes: refused in
    one line or accepted, never a traceback."""
    run_probes(command, world, full=command in ("export", "encounter-set", "report"))


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(DOORS))
def test_no_output_can_destroy_an_input_every_trick(command, world, stubbed):
    run_probes(command, world, full=True)


PATH_NAMES = ("../../etc/passwd", "/etc/passwd", "realistic/../faithful")


def name_probes(command, world):
    """A name option given a path: a profile, an arm, a profile to write are names of a registry, never paths."""
    d, _, base = world
    for name in DOORS[command]["names"]:
        if name in ("--scheduler", "--flight"):  # an address; code the user names to run
            continue
        for value in PATH_NAMES:
            if command == "sensor show":  # its name is the positional
                argv = ["sensor", "show", value]
            else:
                argv = with_flag([*command.split(), *base[command]], name, value)
            yield f"{command} {name} {value}", argv


def run_probes(command, world, full):
    d = world[0]
    counts, problems = counter(), []
    for label, argv, refuse in output_probes(command, world, full):
        probe(argv, d, refuse, counts, problems, label)
    for label, argv in name_probes(command, world):
        probe(argv, d, True, counts, problems, label)
    for label, argv in number_probes(command, world):
        probe(argv, d, False, counts, problems, label)
    if not DOORS[command]["out"] and not DOORS[command]["outdir"]:
        probe([*command.split(), "--no-such-option"], d, True, counts, problems, f"{command} unknown option")
    report(command, counts, problems)


# --- the file formats --------------------------------------------------------------------------------------------
# Every module that reads a file, and the format that test_every_file_format_is_fuzzed feeds it; or why not.
READERS = {
    "study/airspace/model_file.py": "model file",
    "study/encounter/track_file.py": "encounter table, MIT LL trajectory",
    "study/encounter/scenario.py": "scenario (tests/test_fuzz_inputs.py)",
    "study/world/sensing/sensor_profile.py": "sensor profile",
    "study/world/sensing/calibration/false_track_count.py": "false-track counts",
    "study/mc/studyfile.py": "study (tests/test_fuzz_inputs.py)",
    "study/mc/encounter_study.py": "study (tests/test_fuzz_inputs.py); its base scenario, once load_scenario passed it",
    "study/mc/encounter_set.py": "serial study, results CSV",
    "study/mc/variant_eval.py": "serial study (the arms' options, once load_study passed the file)",
    "study/mc/store.py": "results store",
    "study/mc/source.py": "study (tests/test_fuzz_inputs.py): the text every study kind is parsed from",
}
NOT_USER_INPUT = {
    "study/outputs.py": "the kernel's /proc/self/status (the umask)",
    "study/identity.py": "hashes bytes, parses nothing",
    "study/encounter/regression.py": "the separation gold file tests/data (maintainer tool, regenerates it)",
    "study/encounter/reproduction.py": "its own CSV (maintainer tool python -m study.encounter.reproduction)",
    "study/world/flight/model_copies.py": "JSBSim's bundled aircraft XML (aircraft by registry name only)",
    "study/world/flight/trim_envelope.py": "aircraft/trim-envelopes.toml (shipped, in the code identity)",
    "study/cli/sensor.py": "reads back the profile it is about to write",
    "study/mc/variants.py": "its own CSV (maintainer tool python -m study.mc.variants)",
    "study/mc/stress.py": "the study TOML a results store holds (the store is fuzzed; saa mc wrote the TOML)",
    "reports/reproduction_figure.py": "study.encounter.reproduction's CSV (maintainer tool)",
}
READING = re.compile(
    r"read_text\(|read_bytes\(|read_csv\(|read_parquet\(|tomllib\.loads?\(|sqlite3\.connect\(|np\.load\(|\.open\(\)"
)


def test_every_reader_is_a_fuzzed_format():
    found = {
        p.relative_to(ROOT).as_posix()
        for folder in ("study", "reports", "saa_core")
        for p in (ROOT / folder).rglob("*.py")
        if READING.search(p.read_text())
    }
    assert found == set(READERS) | set(NOT_USER_INPUT), "a new reader: fuzz its format here, or say why not"
    shipped = {
        "study/scenarios/*.toml": "scenario",
        "study/studies/*.toml": "study",
        "study/world/sensing/profiles/*.toml": "sensor profile",
        "study/airspace/models/*.txt": "model file",
    }
    for pattern, fmt in shipped.items():
        assert list(ROOT.glob(pattern)), pattern
        assert any(fmt in v for v in READERS.values()), fmt


def one_line_naming(exc, path) -> bool:
    message = str(exc).strip()
    return "\n" not in message and str(path) in message


def fuzz_loader(name, path, write, load, refused, mutants, counts, problems, must_refuse):
    """Write each mutant to ``path``, load it; classify (the module docstring)."""
    folder = path.parent
    for label, mutant in mutants:
        counts["probes"] += 1
        for stale in folder.iterdir():
            if stale != path and stale.name.startswith("."):
                stale.unlink()
        try:
            write(mutant)
        except (TypeError, ValueError, OverflowError):  # not expressible in the format: no user can write it
            counts["probes"] -= 1
            continue
        before = sorted(p.name for p in folder.iterdir())
        try:
            load(path)
            if must_refuse(label):
                counts["silent wrong results"] += 1
                problems.append(f"{name} {label}: loaded")
        except refused as exc:
            if not one_line_naming(exc, path):
                counts["tracebacks"] += 1
                problems.append(f"{name} {label}: refusal not one line naming the file: {exc!r}")
        except Exception as exc:  # noqa: BLE001
            counts["tracebacks"] += 1
            problems.append(f"{name} {label}: {type(exc).__name__}: {exc}")
        if sorted(p.name for p in folder.iterdir()) != before:
            counts["data lost"] += 1
            problems.append(f"{name} {label}: files appeared or vanished")


DAMAGE = ("NaN", "inf", "wrong type", "negative", "huge")


def toml_mutants(doc, limit=None):
    """Field by field: deleted, wrong type, NaN, -1e308 / 1e308, an unknown key beside it."""
    paths = list(leaves(doc))
    step = max(1, len(paths) // limit) if limit else 1
    for path in paths[::step]:
        target = doc
        for key in path:
            target = target[key]
        label = ".".join(map(str, path))
        yield f"delete {label}", mutated(doc, path, _MISSING)
        wrong = 1 if isinstance(target, str) else "not a number"
        for tag, value in (("wrong type", wrong), ("NaN", math.nan), ("huge", 1e308), ("negative", -1e308)):
            yield f"{tag} {label}", mutated(doc, path, value)
        if isinstance(target, dict):
            yield f"unknown key in {label}", mutated(doc, (*path, "zz_unknown"), 1.0)


def whole_file_mutants(text: str):
    yield "empty", ""
    yield "truncated", text[: len(text) // 2]
    yield "binary", bytes(range(256)).decode("latin-1") * 8


def write_text(path):
    return lambda text: path.write_text(text, encoding="latin-1" if isinstance(text, str) else None)


def numeric_damage(label: str) -> bool:
    return label.split()[0] in ("NaN", "wrong", "unknown")


@pytest.mark.slow
def test_sensor_profiles_every_field(tmp_path, monkeypatch):
    sensor_profiles(tmp_path, monkeypatch, limit=None)


def test_sensor_profiles_field_by_field(tmp_path, monkeypatch):
    sensor_profiles(tmp_path, monkeypatch, limit=60)


def sensor_profiles(tmp_path, monkeypatch, limit):
    import study.world.sensing.sensor_profile as sp
    from study.world.sensing.sensor_profile import PROFILE_DIR, SensorProfileError

    monkeypatch.setattr(sp, "PROFILE_DIR", tmp_path)
    counts, problems = counter(), []
    for shipped in sorted(PROFILE_DIR.glob("*.toml")):
        path = tmp_path / shipped.name
        doc = tomllib.loads(shipped.read_text())

        def load(p):
            sp.load_profile.cache_clear()
            return sp.load_profile(p.stem)  # the registry's reader, over a folder holding the mutant

        mutants = [(label, tomli_w.dumps(m)) for label, m in toml_mutants(doc, limit=limit)]
        mutants += [(label, t) for label, t in whole_file_mutants(shipped.read_text())]
        fuzz_loader(
            "profile",
            path,
            write_text(path),
            load,
            SensorProfileError,
            mutants,
            counts,
            problems,
            numeric_damage,
        )
    sp.load_profile.cache_clear()
    report("sensor profiles", counts, problems)


def test_serial_studies_field_by_field(tmp_path):
    serial_studies(tmp_path, files=2, arms=3)


@pytest.mark.slow
def test_serial_studies_every_file_every_arm(tmp_path):
    serial_studies(tmp_path, files=None, arms=None)


def serial_studies(tmp_path, files, arms):
    from study.mc.encounter_set import EncounterStudyError, load_study

    counts, problems = counter(), []
    for shipped in sorted((ROOT / "study" / "studies").glob("variant-eval*.toml"))[:files]:
        path = tmp_path / shipped.name
        doc = tomllib.loads(shipped.read_text())
        doc["arm"] = doc["arm"][:arms]
        mutants = [(label, tomli_w.dumps(m)) for label, m in toml_mutants(doc)]
        mutants += list(whole_file_mutants(shipped.read_text()))
        fuzz_loader(
            "serial study",
            path,
            write_text(path),
            load_study,
            EncounterStudyError,
            mutants,
            counts,
            problems,
            lambda label: label.split()[0] == "NaN",
        )
    report("serial studies", counts, problems)


COLUMN_DAMAGE = {
    "NaN": math.nan,
    "inf": math.inf,
    "wrong type": "x",
    "negative": -1e9,
    "huge": 1e308,
}


def table_mutants(df: pd.DataFrame):
    for col in df.columns:
        yield f"delete {col}", df.drop(columns=col)
        for tag, value in COLUMN_DAMAGE.items():
            m = df.copy()
            m[col] = m[col].astype(object)
            m.loc[m.index[1], col] = value
            yield f"{tag} {col}", m
    yield "shuffled", df.iloc[[0, 2, 1, *range(3, len(df))]]
    yield "header only", df.iloc[:0]
    yield "float ids", df.assign(encounter_id=df["encounter_id"] + 0.5)


def tag_col(label: str) -> tuple[str, str]:
    """``("wrong type", "weight")`` of the label ``"wrong type weight"``."""
    for tag in ("wrong type", *COLUMN_DAMAGE, "delete"):
        if label.startswith(tag + " "):
            return tag, label[len(tag) + 1 :]
    return label, ""


def signed(label: str) -> bool:
    """Damage that may be valid data: a negative signed quantity, a deleted optional column."""
    tag, col = tag_col(label)
    optional = ("airspeed_m_s", "heading_rad", "vertical_rate_m_s", "turn_rate_rad_s")
    return (tag == "negative" and col in ("hmd_m", "heading_rad")) or (tag == "delete" and col in optional)


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_encounter_tables_column_by_column(tmp_path, ext):
    from study.encounter.track_file import TrackFileError, read_encounters, write_encounters

    table_study(tmp_path, n=2)
    df = pd.read_csv(tmp_path / "set.csv")
    path = tmp_path / f"set.{ext}"
    (tmp_path / "set.csv").unlink()
    (tmp_path / "T.toml").unlink()

    def write(m):
        if ext == "csv":
            m.to_csv(path, index=False)
        else:
            m.to_parquet(path, index=False)

    counts, problems = counter(), []
    fuzz_loader(
        f"encounter table .{ext}",
        path,
        write,
        read_encounters,
        TrackFileError,
        list(table_mutants(df)),
        counts,
        problems,
        lambda label: not signed(label),
    )
    assert write_encounters  # the writer's output is the valid base (table_study)
    report(f"encounter tables .{ext}", counts, problems)


def test_mitll_trajectories_column_by_column(tmp_path):
    from study.encounter.track_file import TrackFileError, read_mitll_trajectory
    from tests.test_trust_schemas import mitll_frame

    df = mitll_frame()
    path = tmp_path / "track.csv"
    counts, problems = counter(), []
    mutants = [(label, m) for label, m in table_mutants(df.rename(columns={"ID": "encounter_id"}))]
    mutants = [(label.replace("encounter_id", "ID"), m.rename(columns={"encounter_id": "ID"})) for label, m in mutants]

    def optional(label):
        tag, col = tag_col(label)
        return (tag == "delete" and col in ("ID", "heading_deg")) or (tag == "negative" and col in ("dh_fpm",))

    fuzz_loader(
        "MIT LL trajectory",
        path,
        lambda m: m.to_csv(path, index=False),
        read_mitll_trajectory,
        TrackFileError,
        mutants,
        counts,
        problems,
        lambda label: not optional(label),
    )
    report("MIT LL trajectories", counts, problems)


def test_model_files_section_by_section(tmp_path):
    from study.airspace.model_file import SECTIONS, ModelFileError
    from study.airspace.uncor import check_model

    packaged = (ROOT / "study" / "airspace" / "models" / "uncor_1200only_fwse_v1p2.txt").read_text()
    lines = packaged.splitlines()
    heads = [k for k, line in enumerate(lines) if line.startswith("#")]
    mutants = []
    for k, section in zip(heads, SECTIONS, strict=True):
        end = next((h for h in heads if h > k), len(lines))
        mutants.append((f"delete {section}", "\n".join(lines[:k] + lines[end:])))
        if section.startswith("labels"):
            continue
        first = lines[k + 1].split()
        for tag, value in (("NaN", "nan"), ("wrong type", "x"), ("negative", "-1"), ("huge", "1e400")):
            changed = " ".join([value, *first[1:]])
            mutants.append((f"{tag} {section}", "\n".join(lines[: k + 1] + [changed] + lines[k + 2 :])))
    mutants += list(whole_file_mutants(packaged))
    counts, problems = counter(), []
    path = tmp_path / "model.txt"

    def damaged(label):  # a count may be any number >= 0; 1e400 parses as inf, refused
        return not (label.startswith("huge") and "N_" not in label and "boundaries" not in label)

    fuzz_loader(
        "model file",
        path,
        write_text(path),
        lambda p: check_model(str(p)),
        ModelFileError,
        mutants,
        counts,
        problems,
        lambda label: damaged(label) and not label.startswith("negative boundaries"),
    )
    report("model files", counts, problems)


def test_results_stores_whole_and_foreign(tmp_path, stubbed):
    """Damaged and foreign results files, for every command that reads a store: one line, the file untouched."""
    good = encounter_store(tmp_path)
    data = good.read_bytes()
    d = tmp_path / "probe"
    d.mkdir()
    (d / "out").mkdir()
    study = d / "s.toml"
    study.write_text(LEVEL_STUDY)
    store = d / "r.sqlite"

    def make(kind):
        store.unlink(missing_ok=True)
        if kind == "garbage":
            store.write_bytes(os.urandom(4096))
        elif kind == "truncated":
            store.write_bytes(data[: len(data) // 3])
        elif kind == "header only":
            store.write_bytes(data[:100])
        elif kind == "text":
            store.write_text(LEVEL_STUDY)
        elif kind == "empty":
            store.write_bytes(b"")
        else:
            conn = sqlite3.connect(store)
            conn.executescript(
                {
                    "foreign runs": "CREATE TABLE runs (x); INSERT INTO runs VALUES (1);",
                    "foreign app": "PRAGMA application_id = 7; CREATE TABLE t (x);",
                    "no tables": "PRAGMA user_version = 1;",
                }[kind]
            )
            conn.close()

    commands = (
        ["report", store, "-o", d / "out" / "r.pdf"],
        ["export", store, "--csv", d / "out" / "r.csv"],
        ["export", store, "--summary"],
        ["mc", study, "--out", store, "--no-progress"],
    )
    counts, problems = counter(), []
    for kind in ("garbage", "truncated", "header only", "text", "empty", "foreign runs", "foreign app", "no tables"):
        for argv in commands:
            make(kind)
            reader = argv[0] != "mc"
            fresh_mc = kind in ("empty", "no tables") and not reader  # a new store may start in an empty file
            if fresh_mc:
                continue
            probe(argv, d, True, counts, problems, f"{kind} store: saa {argv[0]}")
    report("results stores", counts, problems)


def test_results_csvs_column_by_column(tmp_path):
    from study.mc.encounter_set import EncounterStudyError, read_results

    results = pd.DataFrame(
        {
            "encounter": [0, 0, 1, 1],
            "arm": ["u", "e", "u", "e"],
            "failed": [False] * 4,
            "nmac": [True, False, False, False],
            "lowc": [True, True, False, False],
            "in_view": [True, True, True, True],
            "weight": [1.0] * 4,
            "flux_weight_m_s": [30.0] * 4,
        }
    )
    counts, problems = counter(), []
    path = tmp_path / "r.csv"
    mutants = [(label, m) for label, m in table_mutants(results.rename(columns={"encounter": "encounter_id"}))]
    mutants = [
        (label.replace("encounter_id", "encounter"), m.rename(columns={"encounter_id": "encounter"}))
        for label, m in mutants
    ]
    mutants = [(label, m) for label, m in mutants if label not in ("shuffled", "float ids")]

    def harmless(label):
        tag, col = tag_col(label)
        if col == "arm":  # any value is a name (CSV reads it back as text), but none at all is not
            return tag not in ("NaN", "delete")
        return tag == "huge" and col in ("weight", "flux_weight_m_s", "encounter")

    fuzz_loader(
        "results CSV",
        path,
        lambda m: m.to_csv(path, index=False),
        lambda p: read_results([p]),
        EncounterStudyError,
        mutants,
        counts,
        problems,
        lambda label: not harmless(label),
    )
    report("results CSVs", counts, problems)


def test_false_track_counts_key_by_key(tmp_path):
    from study.world.sensing.calibration.false_track_count import load_extra

    counts, problems = counter(), []
    row = json.loads(counts_line())
    jsonl = tmp_path / "counts.jsonl"
    line_mutants = [("not JSON", "{"), ("a list", "[1, 2]"), ("empty", "")]
    for key in row:
        line_mutants.append((f"delete {key}", json.dumps({k: v for k, v in row.items() if k != key})))
        for tag, value in (("wrong type", "x"), ("NaN", math.nan), ("negative", -1), ("huge", 1e308)):
            line_mutants.append((f"{tag} {key}", json.dumps({**row, key: value})))

    def allowed(label):  # the seed and chunk name a random stream: any integer is one
        return label in ("negative seed", "negative chunk", "huge seed", "huge chunk")

    fuzz_loader(
        "false-track counts",
        jsonl,
        lambda text: jsonl.write_text(text + "\n"),
        lambda p: load_extra([p]),
        ValueError,
        line_mutants,
        counts,
        problems,
        lambda label: not allowed(label),
    )
    report("false-track counts", counts, problems)
