"""Running a study: every (encounter, arm) as one Dask task, results stored as they finish.

One code path for both modes: locally a ``distributed.LocalCluster`` (processes, one thread each, on 127.0.0.1);
with ``scheduler="tcp://host:port"`` the same tasks go to that cluster (its workers must have this package
installed). A task samples its encounter from the study seed and the index (``study.mc.sampling``), so it needs
nothing but the parsed study; it flies the encounter for one arm with the encounter's flight seed and returns a
``RunRecord``. An exception from the flight function is caught in the task and comes back as a failed run with its
text; a worker that dies is retried by Dask (``retries``) and, if it keeps dying, stored as failed.

Several runs go in one task (``batch``, by default up to 16, fewer for a small study so that every worker gets
work): the scheduler, the transfer and this process then pay once per batch, not once per run, which keeps the
main process near 1 ms of CPU per run for a cluster of dozens of workers (``benchmarks/bench_speed.py``). A
batch flies exactly the runs one task per run would: results do not depend on ``batch``. At most ``window``
tasks are in flight (twice the worker threads), so a killed study loses at most ``window x batch`` runs, and a
study of a million encounters does not build a million futures. The workers' statistical profiler is off on the
clusters this module starts (its history grows with every task and is of no use here).
"""

from __future__ import annotations

import importlib
import itertools
import os
import socket
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dask
from distributed import Client, LocalCluster, as_completed
from tqdm import tqdm

from study.identity import code_identity
from study.mc.run_record import RunRecord
from study.mc.source import StudySource
from study.mc.store import ResultStore, software_version
from study.mc.studyfile import load_study

DEFAULT_FLIGHT = "study.mc.flight:fly"
MAX_BATCH = 16
TASKS_PER_THREAD = 2  # at least this many tasks per worker thread: load balance at the end of a study
# Dask settings of the clusters this module starts: no statistical profiler (its history grows per task).
CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False}
_FLIGHT_CACHE: dict[str, Callable] = {}


def resolve_flight(spec: str) -> Callable[[dict, dict, int], dict]:
    """``"package.module:function"`` -> the function (cached per process)."""
    fn = _FLIGHT_CACHE.get(spec)
    if fn is None:
        module, sep, name = spec.partition(":")
        if not sep or not module or not name:
            raise ValueError(f"flight function must be written 'package.module:function', got {spec!r}")
        fn = getattr(importlib.import_module(module), name)
        _FLIGHT_CACHE[spec] = fn
    return fn


def fly_one(
    study: StudySource, index: int, arm: dict[str, Any], flight: str = DEFAULT_FLIGHT, record: dict | None = None
) -> RunRecord:
    """Build encounter ``index`` (unless its ``record`` is given), fly it for ``arm``; never raises for a flight
    that fails (status 'failed')."""
    if record is None:
        record = study.record(index)
    seed = int(record["flight_seed"])
    started = time.perf_counter()
    metrics: dict[str, Any] = {}
    status, error = "ok", ""
    try:
        metrics = dict(resolve_flight(flight)(record, arm, seed))
    except Exception as exc:  # any failure of one flight is a result, not the end of the study
        status = "failed"
        error = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}"
    return RunRecord(
        encounter_index=index,
        arm_id=int(arm["arm_id"]),
        seed=seed,
        record=record,
        status=status,
        error=error,
        metrics=metrics,
        wall_time_s=time.perf_counter() - started,
        worker=f"{socket.gethostname()}:{os.getpid()}",
        software_version=software_version(),
        code_identity=code_identity(),
    )


def fly_batch(
    study: StudySource,
    items: list[tuple[int, dict[str, Any]]],
    flight: str = DEFAULT_FLIGHT,
    records: dict[int, dict] | None = None,
) -> list[RunRecord]:
    """``fly_one`` for each ``(index, arm)`` of one task, each encounter sampled once (or taken from ``records``,
    which the main process ships for an encounter table)."""
    records = dict(records or {})
    runs = []
    for index, arm in items:
        if index not in records:
            records[index] = study.record(index)
        runs.append(fly_one(study, index, arm, flight, record=records[index]))
    return runs


def batch_size(total: int, threads: int) -> int:
    """Runs per task: up to ``MAX_BATCH``, and at least ``TASKS_PER_THREAD`` tasks per worker thread (load balance
    at the end). Two, not more: the scheduler's and this process's cost is per task (~1 ms CPU each)."""
    return max(1, min(MAX_BATCH, total // (TASKS_PER_THREAD * max(1, threads))))


def local_cluster(n_workers: int, threads_per_worker: int = 1):
    """The local ``distributed.LocalCluster`` of a study (processes on 127.0.0.1, ``CLUSTER_CONFIG``)."""
    with dask.config.set(CLUSTER_CONFIG):
        return LocalCluster(
            n_workers=n_workers,
            threads_per_worker=threads_per_worker,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
            silence_logs=40,
        )


@dataclass
class StudyRun:
    """What ``run_study`` did."""

    out: Path
    total: int  # (encounter, arm) pairs in the study (after --encounters)
    skipped: int  # already stored (resume)
    ok: int
    failed: int
    elapsed_s: float

    @property
    def flown(self) -> int:
        return self.ok + self.failed


def _pending(study: StudySource, n_encounters: int, done: set[tuple[int, int]]) -> Iterator[tuple[int, dict]]:
    for index in range(n_encounters):
        for arm in study.arms:
            if (index, arm["arm_id"]) not in done:
                yield index, arm


def _client(scheduler: str | None, workers: int | None):
    if scheduler:
        return Client(scheduler), None
    cluster = local_cluster(workers or os.cpu_count() or 1)
    return Client(cluster), cluster


def run_study(
    study: StudySource | str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    max_encounters: int | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    flight: str = DEFAULT_FLIGHT,
    retries: int = 2,
    client=None,
    batch: int | None = None,
    allow_other_code: bool = False,
) -> StudyRun:
    """Fly every (encounter, arm) of ``study`` not yet in ``out``; see the module docstring.

    ``client`` (an existing ``distributed.Client``) takes precedence over ``scheduler`` and ``workers``;
    ``batch``: runs per Dask task (default ``batch_size``); ``allow_other_code``: resume a store whose runs came
    from other code (``study.identity``).
    """
    if isinstance(study, str | Path):
        study = load_study(study)
    n_enc = study.n_encounters if max_encounters is None else min(int(max_encounters), study.n_encounters)
    if n_enc < 1:
        raise ValueError(f"--encounters must be >= 1, got {max_encounters}")
    if batch is not None and int(batch) < 1:
        raise ValueError(f"batch must be >= 1, got {batch}")
    started = time.perf_counter()
    store = ResultStore(out)
    own_client = own_cluster = None
    try:
        todo, total, skipped = _open(store, study, n_enc, resume, retry_failed, allow_other_code)
        bar = tqdm(
            total=total,
            initial=skipped,
            unit="run",
            disable=not progress,
            dynamic_ncols=True,
            desc=study.name,
            smoothing=0.1,
        )
        ok = failed = 0
        if skipped < total:
            if client is None:
                own_client, own_cluster = _client(scheduler, workers)
                client = own_client
            ok, failed = _fly_pending(client, study, todo, store, bar, flight, retries, workers, batch, total - skipped)
        bar.close()
        return StudyRun(Path(out), total, skipped, ok, failed, time.perf_counter() - started)
    finally:
        store.close()
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _open(
    store: ResultStore, study: StudySource, n_enc: int, resume: bool, retry_failed: bool, allow_other_code: bool = False
) -> tuple[Iterator[tuple[int, dict]], int, int]:
    """Record (or check) the study in its store; the runs still to fly, the total and those already stored."""
    store.initialise(study, resume=resume, allow_other_code=allow_other_code)
    if retry_failed:
        store.delete_failed()
    done = store.done_keys()
    total = n_enc * len(study.arms)
    skipped = sum(1 for (i, _a) in done if i < n_enc)
    return _pending(study, n_enc, done), total, skipped


def _fly_pending(
    client,
    study: StudySource,
    todo: Iterator[tuple[int, dict]],
    store: ResultStore,
    bar,
    flight: str,
    retries: int,
    workers: int | None,
    batch: int | None,
    n_todo: int,
) -> tuple[int, int]:
    """Fly ``todo`` on ``client`` in tasks of ``batch`` runs with at most ``window`` tasks in flight, storing each
    run as its task finishes; ``(ok, failed)``."""
    threads = sum(client.nthreads().values()) or (workers or 1)
    window = max(4, 2 * threads)
    per_task = batch_size(n_todo, threads) if batch is None else int(batch)
    token = uuid.uuid4().hex[:8]
    submitted: dict[Any, list[tuple[int, dict]]] = {}
    ships = study.ships_records  # an encounter table: records travel with their tasks
    task_study = study.for_tasks()

    def submit_next():
        items = list(itertools.islice(todo, per_task))
        if not items:
            return None
        records = {i: study.record(i) for i, _ in items} if ships else None
        index, arm = items[0]
        key = f"saa-mc-{token}-{index}-{arm['arm_id']}"
        fut = client.submit(fly_batch, task_study, items, flight, records, key=key, pure=False, retries=retries)
        submitted[fut.key] = items
        return fut

    initial = [f for f in (submit_next() for _ in range(window)) if f is not None]
    ok = failed = 0
    ac = as_completed(initial)
    for fut in ac:
        items = submitted.pop(fut.key)
        try:
            runs = fut.result()
        except Exception as exc:  # the task itself failed: worker died too often, or sampling raised
            runs = [_failed_run(study, index, arm, exc) for index, arm in items]
        fut.release()
        store.write_runs(runs)  # one transaction per task
        n_ok = sum(run.ok for run in runs)
        ok, failed = ok + n_ok, failed + len(runs) - n_ok
        bar.update(len(runs))
        if failed:
            bar.set_postfix(failed=failed, refresh=False)
        nxt = submit_next()
        if nxt is not None:
            ac.add(nxt)
    return ok, failed


def _failed_run(study: StudySource, index: int, arm: dict[str, Any], exc: BaseException) -> RunRecord:
    try:
        record = study.record(index)
    except Exception as sampling_exc:  # the study cannot even build this encounter
        record = {"encounter_index": index, "threatening": True, "flight_seed": 0, "sampling_error": str(sampling_exc)}
    return RunRecord(
        encounter_index=index,
        arm_id=int(arm["arm_id"]),
        seed=int(record.get("flight_seed", 0)),
        record=record,
        status="failed",
        error=f"task failed: {type(exc).__name__}: {exc}",
        metrics={},
        wall_time_s=None,
        worker=None,
        software_version=software_version(),
        code_identity=code_identity(),
    )
