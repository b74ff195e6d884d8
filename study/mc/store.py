"""The results store: one SQLite file per study, written one transaction per finished run.

Schema (``docs/monte-carlo.md``):

    study  one row: the study file's text and canonical JSON, study seed, software version, created time
    arms   arm_id, name, saa_enabled, overrides_json
    runs   one row per (encounter_index, arm_id), UNIQUE; seed, inputs_json (the encounter record), the main
           metrics as columns, every metric in metrics_json, status 'ok'/'failed', error text, version, wall time;
           an encounter set's importance weight and flux weight (NULL for a sampled study)
    encounter_tracks  an encounter set's intruder track, once per encounter (the record's ``track``)

Crash safety. WAL journal with ``synchronous = NORMAL``: a commit is appended to the write-ahead log before
``COMMIT`` returns, so a process killed with SIGKILL keeps every committed run and the file is never corrupt
(SQLite's WAL recovery replays or drops the log tail atomically). What NORMAL gives up against FULL is durability
of the last commits across an *operating-system* crash or power cut: those may roll back (never corrupt). Here a
lost run is simply flown again by ``--resume`` from its seed, so the fsync per run that FULL costs buys nothing.

One self-contained file. The writer checkpoints the WAL into the main file and truncates it every
``CHECKPOINT_EVERY_S`` seconds and on close, so a store with no writer running is the ``.sqlite`` file alone
(after a SIGKILL, all but the runs since the last checkpoint are in it; the ``-wal`` beside it holds the rest).

One writer. ``ResultStore`` takes an exclusive ``flock`` on the file before it creates or opens it; a second writer
(a second ``--resume``, or two processes creating the same store) gets ``StoreError`` at once. Readers take no lock
and may read while a study runs. A store in a folder that cannot be written (read-only media) is read without
creating any file beside it (SQLite's ``immutable`` mode).

Code and input identity. Every run records ``study.identity.code_identity()``, and the store records the digest of
every file the study reads (``study.identity.input_digests``: base scenario, encounter table, model file, sensor
profiles) in ``inputs``; ``initialise`` refuses to resume a store whose runs came from other code, or whose inputs
have changed since, naming what differed, unless ``allow_other_code`` (``--allow-changed-inputs``).

Only its own files. A new store is marked with ``APPLICATION_ID`` (``PRAGMA application_id``); an existing SQLite
database that is not a results file (another application id, or tables of its own) is refused before anything is
written to it.
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import sqlite3
import time
import urllib.parse
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from study.encounter.metrics import METRIC_COLUMNS  # main metrics kept as columns (name -> SQL type)
from study.identity import changed_inputs, code_identity, input_digests, package_version
from study.mc.run_record import RunRecord
from study.outputs import plan_outputs, write_output

SCHEMA_VERSION = 3  # 2: runs.code_identity; 3: runs.weight, runs.flux_weight_m_s, table encounter_tracks
# Columns added after schema 1, given to an older store when a writer opens it (readers cope without them).
ADDED_RUN_COLUMNS = {"code_identity": "TEXT", "weight": "REAL", "flux_weight_m_s": "REAL"}
CHECKPOINT_EVERY_S = 60.0
SQLITE_HEADER = b"SQLite format 3\x00"
APPLICATION_ID = 0x53414131  # "SAA1": a results file of saa mc (PRAGMA application_id)

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS study (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    name TEXT NOT NULL,
    source_path TEXT NOT NULL,
    study_toml TEXT NOT NULL,
    study_json TEXT NOT NULL,
    study_seed INTEGER NOT NULL,
    software_version TEXT NOT NULL,
    schema_version INTEGER NOT NULL,
    created_utc TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS arms (
    arm_id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    saa_enabled INTEGER NOT NULL,
    overrides_json TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    run_id INTEGER PRIMARY KEY,
    encounter_index INTEGER NOT NULL,
    arm_id INTEGER NOT NULL REFERENCES arms(arm_id),
    seed INTEGER NOT NULL,
    threatening INTEGER NOT NULL,
    inputs_json TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error TEXT,
    {", ".join(f"{name} {kind}" for name, kind in METRIC_COLUMNS.items())},
    metrics_json TEXT,
    software_version TEXT NOT NULL,
    code_identity TEXT,
    weight REAL,
    flux_weight_m_s REAL,
    wall_time_s REAL,
    worker TEXT,
    finished_utc TEXT NOT NULL,
    UNIQUE (encounter_index, arm_id)
);
CREATE TABLE IF NOT EXISTS encounter_tracks (
    encounter_index INTEGER PRIMARY KEY,
    track_json TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS inputs (
    label TEXT PRIMARY KEY,
    path TEXT NOT NULL,
    sha256 TEXT NOT NULL
);
"""
OWN_TABLES = frozenset({"study", "arms", "runs", "encounter_tracks", "inputs"})


class StoreError(RuntimeError):
    """The results file cannot be used: another study, other code, another writer, not a results file."""


def software_version() -> str:
    return package_version()


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _check_is_store(path: Path) -> None:
    """Refuse a file that is not an SQLite database (empty files are fine: SQLite makes them a new database)."""
    with open(path, "rb") as fh:
        head = fh.read(len(SQLITE_HEADER))
    if head and head != SQLITE_HEADER:
        raise StoreError(
            f"{path}: not a results file (not SQLite); give the .sqlite written by saa mc, or a new file name"
        )


def _check_is_ours(path: Path) -> None:
    """Refuse an SQLite database of another application before anything is written to it: another application id,
    or tables that are not a results file's (an empty database, or one of an older saa mc, is fine)."""
    if not path.is_file() or path.stat().st_size == 0:
        return
    uri = f"file:{urllib.parse.quote(str(path.resolve()))}?mode=ro"
    try:
        conn = sqlite3.connect(uri, uri=True, timeout=60.0)
        try:
            app_id = int(conn.execute("PRAGMA application_id").fetchone()[0])
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        raise StoreError(
            f"{path}: not a usable results file ({exc}); give the .sqlite written by saa mc, or a new file name"
        ) from None
    tables = {t for t in tables if not t.startswith("sqlite_")}
    foreign = sorted(tables - OWN_TABLES)
    if app_id not in (0, APPLICATION_ID) or foreign or (tables and not {"study", "arms", "runs"} <= tables):
        what = f"application id {app_id:#x}" if app_id not in (0, APPLICATION_ID) else f"tables {sorted(tables)}"
        raise StoreError(
            f"{path}: an SQLite database of another application ({what}), not a results file of saa mc; "
            "it is left as it is: choose a new --out file"
        )


def _lock(path: Path) -> int:
    """Open (creating) ``path`` and take an exclusive, non-blocking flock; the fd holds the lock until closed."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except IsADirectoryError:
        raise StoreError(f"{path}: is a folder; --out must be a results file such as {path}/results.sqlite") from None
    except FileNotFoundError:
        raise StoreError(f"{path}: folder {path.parent} does not exist; create it or choose another --out") from None
    except PermissionError:
        raise StoreError(f"{path}: cannot write here (read-only file or folder); choose another --out") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise StoreError(
            f"{path}: another saa mc is writing this results file; wait for it to finish, or choose another --out"
        ) from None
    return fd


def connect(path: str | Path) -> sqlite3.Connection:
    """Open (creating) a results file in WAL mode with the schema in place (no lock: ``ResultStore`` takes it)."""
    conn = sqlite3.connect(str(path), timeout=60.0, isolation_level=None)  # autocommit; explicit BEGIN
    try:
        conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        conn.execute("PRAGMA journal_mode = WAL")
        conn.execute("PRAGMA synchronous = NORMAL")
        conn.execute("PRAGMA foreign_keys = ON")
        conn.executescript(_SCHEMA)
        columns = {r[1] for r in conn.execute("PRAGMA table_info(runs)")}
        for name, kind in ADDED_RUN_COLUMNS.items():  # an older store: its runs have none of these (NULL)
            if name not in columns:
                conn.execute(f"ALTER TABLE runs ADD COLUMN {name} {kind}")
    except sqlite3.DatabaseError as exc:
        conn.close()
        raise StoreError(
            f"{path}: not a usable results file ({exc}); give the .sqlite written by saa mc, or a new file name"
        ) from None
    return conn


def _json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, allow_nan=True, default=_jsonable)


def _jsonable(x: Any) -> Any:
    if hasattr(x, "item"):  # numpy scalars
        return x.item()
    if hasattr(x, "tolist"):
        return x.tolist()
    if hasattr(x, "value"):  # enums
        return x.value
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


_RUN_COLUMNS = (
    "encounter_index",
    "arm_id",
    "seed",
    "threatening",
    "inputs_json",
    "status",
    "error",
    "metrics_json",
    "software_version",
    "code_identity",
    "wall_time_s",
    "worker",
    "finished_utc",
    "weight",
    "flux_weight_m_s",
    *METRIC_COLUMNS,
)
_INSERT_RUN = f"INSERT INTO runs ({', '.join(_RUN_COLUMNS)}) VALUES ({', '.join('?' for _ in _RUN_COLUMNS)})"


class ResultStore:
    """The results file of one study."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.exists() and self.path.is_file():
            _check_is_store(self.path)
        self._lock_fd = _lock(self.path)
        sidecars = [Path(f"{self.path}{s}") for s in ("-wal", "-shm", "-journal")]
        had = {p for p in sidecars if p.exists()}
        try:
            _check_is_ours(self.path)  # under the lock: nobody else creates it meanwhile
            self.conn = connect(self.path)
        except BaseException:
            os.close(self._lock_fd)
            for p in set(sidecars) - had:  # a refused file is left as it was: no -wal or -shm beside it
                p.unlink(missing_ok=True)
            raise
        self._last_checkpoint = time.monotonic()

    def checkpoint(self) -> None:
        """Copy the WAL into the main file and truncate it: the ``.sqlite`` alone then holds every run."""
        self.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        self._last_checkpoint = time.monotonic()

    def close(self) -> None:
        try:
            self.checkpoint()
        finally:
            self.conn.close()
            os.close(self._lock_fd)

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- study and arms -------------------------------------------------------------------------------------
    def stored_study(self) -> dict[str, Any] | None:
        cur = self.conn.execute(
            "SELECT name, source_path, study_toml, study_json, study_seed, software_version, "
            "created_utc FROM study WHERE id = 1"
        )
        row = cur.fetchone()
        if row is None:
            return None
        keys = ("name", "source_path", "study_toml", "study_json", "study_seed", "software_version", "created_utc")
        return dict(zip(keys, row, strict=True))

    def identities(self) -> list[str]:
        """The distinct code identities of the stored runs (schema-1 runs: their software version)."""
        rows = self.conn.execute(
            "SELECT DISTINCT COALESCE(code_identity, 'saa-envelope ' || software_version || "
            "' (no source hash)') FROM runs ORDER BY 1"
        )
        return [r[0] for r in rows]

    def initialise(self, study, resume: bool, allow_other_code: bool = False) -> None:
        """Record the study and its arms, or check them against what is stored.

        A fresh file takes the study. A file holding this same study needs ``resume``; one holding a different
        study (content, not comments) is refused either way, and so is one whose runs came from other code
        (``study.identity``) unless ``allow_other_code``.
        """
        stored = self.stored_study()
        if stored is not None:
            if stored["study_json"] != study.canonical_json():
                raise StoreError(
                    f"{self.path} holds the results of another study (stored from {stored['source_path']}, "
                    f"created {stored['created_utc']}); {study.source} differs from it. Use a new --out file, "
                    "or restore the study file."
                )
            if not resume:
                raise StoreError(
                    f"{self.path} already holds runs of this study; pass --resume to continue it, "
                    "or choose a new --out file"
                )
            stored_arms = {
                r[0]: (r[1], bool(r[2]), r[3])
                for r in self.conn.execute("SELECT arm_id, name, saa_enabled, overrides_json FROM arms")
            }
            wanted = {a["arm_id"]: (a["name"], a["saa_enabled"], _json(a["overrides"])) for a in study.arms}
            if stored_arms != wanted:
                raise StoreError(f"{self.path}: the stored arms differ from those of {study.source}")
            self._check_inputs(study, allow_other_code)
            return
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.execute(
                "INSERT INTO study (id, name, source_path, study_toml, study_json, study_seed, software_version, "
                "schema_version, created_utc) VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    study.name,
                    str(study.source),
                    study.text,
                    study.canonical_json(),
                    study.seed,
                    software_version(),
                    SCHEMA_VERSION,
                    _now(),
                ),
            )
            self.conn.executemany(
                "INSERT INTO arms (arm_id, name, saa_enabled, overrides_json) VALUES (?, ?, ?, ?)",
                [(a["arm_id"], a["name"], int(a["saa_enabled"]), _json(a["overrides"])) for a in study.arms],
            )
            self._record_inputs(input_digests(study.inputs()))
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

    def stored_inputs(self) -> dict[str, tuple[str, str]]:
        """The recorded ``study.identity.input_digests`` of the study's inputs."""
        return {r[0]: (r[1], r[2]) for r in self.conn.execute("SELECT label, path, sha256 FROM inputs")}

    def _record_inputs(self, digests: dict[str, tuple[str, str]]) -> None:
        self.conn.execute("DELETE FROM inputs")
        self.conn.executemany(
            "INSERT INTO inputs (label, path, sha256) VALUES (?, ?, ?)", [(k, p, h) for k, (p, h) in digests.items()]
        )

    def _check_inputs(self, study, allow_changed: bool) -> None:
        """On resume: the runs must come from this code, and the files the study reads must hold the bytes they held
        when the store was created (a store of an older saa mc recorded none: it counts as changed)."""
        other = [i for i in self.identities() if i != code_identity()]
        if other and not allow_changed:
            raise StoreError(
                f"{self.path}: its runs were made by other code ({'; '.join(other)}), this is "
                f"{code_identity()}; resuming would mix them: use a new --out, or pass --allow-other-code"
            )
        now, stored = input_digests(study.inputs()), self.stored_inputs()
        changed = changed_inputs(stored, now) if stored or not now else ["its inputs were not recorded (older store)"]
        if changed and not allow_changed:
            raise StoreError(
                f"{self.path}: the inputs of {study.source} differ from those its runs were flown with: "
                f"{'; '.join(changed)}; resuming would mix them: use a new --out, restore the files, or pass "
                "--allow-changed-inputs"
            )
        if changed:  # accepted: the store now records what the next runs read
            self.conn.execute("BEGIN IMMEDIATE")
            try:
                self._record_inputs(now)
                self.conn.execute("COMMIT")
            except BaseException:
                self.conn.execute("ROLLBACK")
                raise

    def arms(self) -> list[dict[str, Any]]:
        rows = self.conn.execute("SELECT arm_id, name, saa_enabled, overrides_json FROM arms ORDER BY arm_id")
        return [{"arm_id": r[0], "name": r[1], "saa_enabled": bool(r[2]), "overrides": json.loads(r[3])} for r in rows]

    # -- runs ------------------------------------------------------------------------------------------------
    def done_keys(self) -> set[tuple[int, int]]:
        return {(r[0], r[1]) for r in self.conn.execute("SELECT encounter_index, arm_id FROM runs")}

    def delete_failed(self) -> int:
        cur = self.conn.execute("DELETE FROM runs WHERE status = 'failed'")
        return cur.rowcount

    def write_run(self, run: RunRecord) -> None:
        """Store one finished run (``runner.fly_one``) in its own transaction."""
        self.write_runs([run])

    def write_runs(self, runs: list[RunRecord]) -> None:
        """Store the finished runs of one task in one transaction (all or none): the main process pays one commit
        per task, and the inputs of an encounter flown by several arms are serialised once. An encounter-set
        record's track goes to ``encounter_tracks`` (once per encounter), its importance weight and flux weight to
        their columns."""
        if not runs:
            return
        inputs: dict[int, str] = {}  # id(record) -> JSON; the runs of one task share their encounter's record
        tracks: dict[int, str] = {}  # encounter index -> track JSON
        identity, version, finished = code_identity(), software_version(), _now()
        rows = []
        for run in runs:
            metrics = run.metrics or {}
            record = run.record
            if id(record) not in inputs:
                if "track" in record:
                    tracks.setdefault(int(run.encounter_index), _json(record["track"]))
                inputs[id(record)] = _json({k: v for k, v in record.items() if k != "track"})
            geometry = record.get("geometry") or {}
            values = [
                int(run.encounter_index),
                int(run.arm_id),
                int(run.seed),
                int(bool(record["threatening"])),
                inputs[id(record)],
                run.status,
                run.error or None,
                _json(metrics) if metrics else None,
                run.software_version or version,
                run.code_identity or identity,
                run.wall_time_s,
                run.worker,
                finished,
                _column_value(geometry.get("weight"), "REAL"),
                _column_value(geometry.get("flux_weight_m_s"), "REAL"),
            ]
            values.extend(_column_value(metrics.get(name), kind) for name, kind in METRIC_COLUMNS.items())
            rows.append(values)
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.executemany(_INSERT_RUN, rows)
            if tracks:
                self.conn.executemany(
                    "INSERT OR IGNORE INTO encounter_tracks (encounter_index, track_json) VALUES (?, ?)",
                    list(tracks.items()),
                )
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        if time.monotonic() - self._last_checkpoint > CHECKPOINT_EVERY_S:
            self.checkpoint()

    def count_runs(self) -> int:
        return int(self.conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])


def _column_value(value: Any, kind: str) -> Any:
    if value is None:
        return None
    if hasattr(value, "item"):
        value = value.item()
    if hasattr(value, "value") and not isinstance(value, int | float | str):
        value = value.value
    if kind == "INTEGER":
        return int(bool(value)) if isinstance(value, bool) else int(value)
    if kind == "REAL":
        x = float(value)
        return None if math.isnan(x) else x
    return str(value)


# -- reading ----------------------------------------------------------------------------------------------------
def _read_only(path: str | Path) -> sqlite3.Connection:
    """A connection for reading a results file, checked to be one.

    In a writable folder a plain connection (after a crash the first reader must be able to recover the WAL). In
    a read-only folder (a finished store on read-only media) SQLite could create neither its ``-shm`` nor recover
    a WAL, so the file is opened ``immutable``: nothing is written, and a store closed cleanly is complete.
    Raises ``FileNotFoundError`` (no such file) or ``StoreError`` (not a results file, or no runs table).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such results file; give the .sqlite written by saa mc")
    if path.is_dir():
        raise StoreError(f"{path}: is a folder, not a results file; give the .sqlite written by saa mc")
    _check_is_store(path)
    if os.access(path.parent, os.W_OK) and os.access(path, os.W_OK):
        conn = sqlite3.connect(str(path), timeout=60.0)
    else:
        uri = f"file:{urllib.parse.quote(str(path.resolve()))}?immutable=1"
        conn = sqlite3.connect(uri, uri=True, timeout=60.0)
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.DatabaseError as exc:
        conn.close()
        raise StoreError(f"{path}: corrupted or not a results file ({exc}); re-run saa mc into a new --out") from None
    if not {"study", "arms", "runs"} <= tables:
        conn.close()
        raise StoreError(
            f"{path}: not a results file written by saa mc (no runs table); give the .sqlite written by saa mc"
        )
    return conn


def require_runs(path: str | Path) -> int:
    """The number of stored runs; ``StoreError`` naming what to do if there are none."""
    conn = _read_only(path)
    try:
        n = int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        study = conn.execute("SELECT source_path FROM study").fetchone()
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{path}: corrupted results file ({exc}); re-run saa mc into a new --out") from None
    finally:
        conn.close()
    if n == 0:
        again = f"saa mc {study[0]} --out {path} --resume" if study else "saa mc STUDY.toml --out NEW.sqlite"
        raise StoreError(f"{path}: no runs stored yet; fly them first: {again}")
    return n


def _fetch_read_only(path: str | Path, sql: str) -> list[tuple]:
    """All rows of one query on a results file opened read-only (``_read_only``), the connection closed after."""
    conn = _read_only(path)
    try:
        return conn.execute(sql).fetchall()
    finally:
        conn.close()


def read_study(path: str | Path) -> dict[str, Any] | None:
    """The study row of a results file (read-only), as ``ResultStore.stored_study``."""
    rows = _fetch_read_only(
        path,
        "SELECT name, source_path, study_toml, study_json, study_seed, software_version, "
        "created_utc FROM study WHERE id = 1",
    )
    row = rows[0] if rows else None
    keys = ("name", "source_path", "study_toml", "study_json", "study_seed", "software_version", "created_utc")
    return None if row is None else dict(zip(keys, row, strict=True))


def failed_runs(path: str | Path) -> int:
    """How many stored runs failed (read-only)."""
    return int(_fetch_read_only(path, "SELECT COUNT(*) FROM runs WHERE status = 'failed'")[0][0])


def stored_arms(path: str | Path) -> list[dict[str, Any]]:
    """The arms of a results file (read-only), as ``ResultStore.arms``."""
    rows = _fetch_read_only(path, "SELECT arm_id, name, saa_enabled, overrides_json FROM arms ORDER BY arm_id")
    return [{"arm_id": r[0], "name": r[1], "saa_enabled": bool(r[2]), "overrides": json.loads(r[3])} for r in rows]


def stored_identities(path: str | Path) -> list[str]:
    """The distinct code identities of the runs of a results file (read-only)."""
    rows = _fetch_read_only(
        path,
        "SELECT DISTINCT COALESCE(code_identity, 'saa-envelope ' || software_version || "
        "' (no source hash)') FROM runs ORDER BY 1",
    )
    return [r[0] for r in rows]


def load_results(path: str | Path) -> pd.DataFrame:
    """One row per flown (encounter, arm): run columns, the arm's name and overrides, and the sampled geometry.

    Integer flags (nmac, lowc, maneuvered, threatening, saa_enabled) come back as pandas nullable booleans
    (failed runs have no metrics); missing reals are NaN.
    """
    conn = _read_only(path)
    try:
        df = pd.read_sql_query(
            "SELECT r.*, a.name AS arm_name, a.saa_enabled, a.overrides_json FROM runs r "
            "JOIN arms a USING (arm_id) ORDER BY r.encounter_index, r.arm_id",
            conn,
        )
    except (sqlite3.DatabaseError, pd.errors.DatabaseError) as exc:
        raise StoreError(f"{path}: corrupted results file ({exc}); re-run saa mc into a new --out") from None
    finally:
        conn.close()
    for col in ADDED_RUN_COLUMNS:  # a store older than schema 3 read as it is
        if col not in df.columns:
            df[col] = None
    for col in ("weight", "flux_weight_m_s"):
        df[col] = df[col].astype(float)
    for col in ("nmac", "lowc", "maneuvered", "threatening", "saa_enabled"):
        df[col] = df[col].astype("Int64").astype("boolean")
    for col in ("n_switches",):
        df[col] = df[col].astype("Int64")
    for col, kind in METRIC_COLUMNS.items():
        if kind == "REAL":
            df[col] = df[col].astype(float)
    geometry = pd.json_normalize([json.loads(s).get("geometry", {}) for s in df["inputs_json"]]).add_prefix("geometry.")
    geometry.index = df.index
    return pd.concat([df, geometry], axis=1)


def refly_spec(path: str | Path, run_id: int) -> dict[str, Any]:
    """What is needed to fly a stored run again, and what it gave: ``{"run_id", "encounter_index", "record", "arm",
    "seed", "status", "error", "metrics"}`` (``metrics``: the stored metrics_json, empty for a failed run).

    ``study.mc.flight.fly(spec["record"], spec["arm"], spec["seed"])`` reproduces the stored metrics.
    """
    conn = _read_only(path)
    try:
        row = conn.execute(
            "SELECT r.run_id, r.inputs_json, r.seed, a.arm_id, a.name, a.saa_enabled, a.overrides_json, "
            "r.encounter_index, r.status, r.error, r.metrics_json "
            "FROM runs r JOIN arms a USING (arm_id) WHERE r.run_id = ?",
            (int(run_id),),
        ).fetchone()
    finally:
        conn.close()
    if row is None:
        raise KeyError(f"{path}: no run with run_id {run_id}")
    arm = {"arm_id": row[3], "name": row[4], "saa_enabled": bool(row[5]), "overrides": json.loads(row[6])}
    record = json.loads(row[1])
    track = encounter_tracks(path, [int(row[7])]).get(int(row[7]))
    if track is not None:  # an encounter set: the intruder's track, stored once per encounter
        record["track"] = track
    return {
        "run_id": row[0],
        "encounter_index": int(row[7]),
        "record": record,
        "arm": arm,
        "seed": int(row[2]),
        "status": row[8],
        "error": row[9] or "",
        "metrics": json.loads(row[10]) if row[10] else {},
    }


def encounter_tracks(path: str | Path, indices: Iterable[int] | None = None) -> dict[int, dict[str, Any]]:
    """The stored intruder tracks of an encounter-set store by encounter index (all, or those of ``indices``);
    empty for a sampled study or a store older than schema 3."""
    conn = _read_only(path)
    try:
        if "encounter_tracks" not in {
            r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        }:
            return {}
        if indices is None:
            rows = conn.execute("SELECT encounter_index, track_json FROM encounter_tracks ORDER BY 1").fetchall()
        else:
            rows = [
                r
                for i in indices
                for r in conn.execute(
                    "SELECT encounter_index, track_json FROM encounter_tracks WHERE encounter_index = ?", (int(i),)
                )
            ]
    finally:
        conn.close()
    return {int(i): json.loads(t) for i, t in rows}


def encounter_records(path: str | Path) -> dict[int, dict[str, Any]]:
    """The encounter record (with its track) of every encounter of an encounter-set store whose track is stored,
    by encounter index; empty for a sampled study."""
    tracks = encounter_tracks(path)
    if not tracks:
        return {}
    rows = _fetch_read_only(
        path,
        "SELECT encounter_index, inputs_json FROM runs WHERE run_id IN (SELECT MIN(run_id) "
        "FROM runs GROUP BY encounter_index) ORDER BY encounter_index",
    )
    out = {}
    for index, inputs in rows:
        if int(index) in tracks:
            out[int(index)] = {**json.loads(inputs), "track": tracks[int(index)]}
    return out


def worst_runs(
    path: str | Path, n: int = 10, arm: str | None = None, saa_enabled: bool | None = None
) -> list[dict[str, Any]]:
    """Re-fly specs of the ``n`` successful runs with the smallest minimum separation (optionally of one arm, or
    only equipped / only unequipped arms with ``saa_enabled``)."""
    conn = _read_only(path)
    try:
        sql = (
            "SELECT r.run_id FROM runs r JOIN arms a USING (arm_id) WHERE r.status = 'ok' "
            "AND r.min_separation_m IS NOT NULL"
        )
        args: list[Any] = []
        if arm is not None:
            sql += " AND a.name = ?"
            args.append(arm)
        if saa_enabled is not None:
            sql += " AND a.saa_enabled = ?"
            args.append(int(bool(saa_enabled)))
        sql += " ORDER BY r.min_separation_m ASC, r.run_id ASC LIMIT ?"
        args.append(int(n))
        ids = [r[0] for r in conn.execute(sql, args)]
    finally:
        conn.close()
    return [refly_spec(path, i) for i in ids]


def run_id_of(path: str | Path, encounter_index: int, arm_id: int) -> int | None:
    """The run id of (encounter, arm), or None if that run is not stored."""
    conn = _read_only(path)
    try:
        row = conn.execute(
            "SELECT run_id FROM runs WHERE encounter_index = ? AND arm_id = ?", (int(encounter_index), int(arm_id))
        ).fetchone()
    finally:
        conn.close()
    return None if row is None else int(row[0])


def export(path: str | Path, csv: str | Path | None = None, parquet: str | Path | None = None) -> pd.DataFrame:
    """Write ``load_results(path)`` to CSV and/or Parquet (each whole or not at all, never over ``path``)."""
    df = load_results(path)
    write_frame(df, csv, parquet, inputs=(path,))
    return df


def write_frame(
    df: pd.DataFrame,
    csv: str | Path | None = None,
    parquet: str | Path | None = None,
    inputs: Iterable[str | Path] = (),
) -> None:
    """Write ``df`` to CSV and/or Parquet, each through a temporary file renamed into place; refuses (before
    writing anything) an output that is one of ``inputs`` or the other output."""
    outs = plan_outputs(inputs, {"--csv": csv, "--parquet": parquet})
    if outs["--csv"] is not None:
        write_output(outs["--csv"], lambda tmp: df.to_csv(tmp, index=False), "--csv export")
    if outs["--parquet"] is not None:
        write_output(outs["--parquet"], lambda tmp: df.to_parquet(tmp, index=False), "--parquet export")


def wait_for_rows(path: str | Path, n: int, timeout_s: float) -> int:
    """Poll until ``n`` runs are committed (tests and tools); returns the count seen."""
    deadline = time.monotonic() + timeout_s
    count = 0
    while time.monotonic() < deadline:
        try:
            if not Path(path).exists():
                raise sqlite3.OperationalError("not yet created")
            conn = sqlite3.connect(str(path), timeout=5.0)
            try:
                count = int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
            finally:
                conn.close()
        except sqlite3.Error:
            count = 0
        if count >= n:
            return count
        time.sleep(0.05)
    return count


def iter_runs(path: str | Path) -> Iterable[dict[str, Any]]:
    """Every stored run as a dict of its columns (no pandas), ordered by (encounter_index, arm_id)."""
    conn = _read_only(path)
    try:
        cur = conn.execute("SELECT * FROM runs ORDER BY encounter_index, arm_id")
        names = [d[0] for d in cur.description]
        rows = [dict(zip(names, r, strict=True)) for r in cur]
    finally:
        conn.close()
    return rows
