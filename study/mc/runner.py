"""Running a study: every (encounter, arm) as one Dask task, results stored as they finish.

One code path for both modes: locally a ``distributed.LocalCluster`` (processes, one thread each, on 127.0.0.1);
with ``scheduler="tcp://host:port"`` the same tasks go to that cluster (its workers must have this package
installed). A task samples its encounter from the study seed and the index (``study.mc.sampling``), so it needs
nothing but the parsed study; it flies the encounter for one arm with the encounter's flight seed and returns a
plain dict. An exception from the flight function is caught in the task and comes back as a failed run with its
text; a worker that dies is retried by Dask (``retries``) and, if it keeps dying, stored as failed.

At most ``window`` tasks are in flight (twice the worker threads), so a killed study loses at most those, and a
study of a million encounters does not build a million futures.
"""

from __future__ import annotations

import importlib
import os
import socket
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from study.mc.sampling import sample_encounter
from study.mc.store import ResultStore, software_version
from study.mc.studyfile import Study, load_study

DEFAULT_FLIGHT = "study.mc.flight:fly"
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


def fly_one(study: Study, index: int, arm: dict[str, Any], flight: str = DEFAULT_FLIGHT) -> dict[str, Any]:
    """Sample encounter ``index``, fly it for ``arm``; never raises for a flight that fails (status 'failed')."""
    record = sample_encounter(study, index)
    seed = int(record["flight_seed"])
    started = time.perf_counter()
    metrics: dict[str, Any] = {}
    status, error = "ok", ""
    try:
        metrics = dict(resolve_flight(flight)(record, arm, seed))
    except Exception as exc:  # any failure of one flight is a result, not the end of the study
        status = "failed"
        error = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}"
    return {
        "encounter_index": index,
        "arm_id": int(arm["arm_id"]),
        "seed": seed,
        "record": record,
        "status": status,
        "error": error,
        "metrics": metrics,
        "wall_time_s": time.perf_counter() - started,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "software_version": software_version(),
    }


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


def _pending(study: Study, n_encounters: int, done: set[tuple[int, int]]) -> Iterator[tuple[int, dict]]:
    for index in range(n_encounters):
        for arm in study.arms:
            if (index, arm["arm_id"]) not in done:
                yield index, arm


def _client(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=":0", silence_logs=40)
    return Client(cluster), cluster


def run_study(
    study: Study | str | Path,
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
) -> StudyRun:
    """Fly every (encounter, arm) of ``study`` not yet in ``out``; see the module docstring.

    ``client`` (an existing ``distributed.Client``) takes precedence over ``scheduler`` and ``workers``.
    """
    from tqdm import tqdm

    if not isinstance(study, Study):
        study = load_study(study)
    n_enc = study.n_encounters if max_encounters is None else min(int(max_encounters), study.n_encounters)
    if n_enc < 1:
        raise ValueError(f"--encounters must be >= 1, got {max_encounters}")
    started = time.perf_counter()
    store = ResultStore(out)
    own_client = own_cluster = None
    try:
        todo, total, skipped = _open(store, study, n_enc, resume, retry_failed)
        bar = tqdm(total=total, initial=skipped, unit="run", disable=not progress, dynamic_ncols=True,
                   desc=study.name, smoothing=0.1)
        ok = failed = 0
        if skipped < total:
            if client is None:
                own_client, own_cluster = _client(scheduler, workers)
                client = own_client
            ok, failed = _fly_pending(client, study, todo, store, bar, flight, retries, workers)
        bar.close()
        return StudyRun(Path(out), total, skipped, ok, failed, time.perf_counter() - started)
    finally:
        store.close()
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _open(store: ResultStore, study: Study, n_enc: int, resume: bool,
          retry_failed: bool) -> tuple[Iterator[tuple[int, dict]], int, int]:
    """Record (or check) the study in its store; the runs still to fly, the total and those already stored."""
    store.initialise(study, resume=resume)
    if retry_failed:
        store.delete_failed()
    done = store.done_keys()
    total = n_enc * len(study.arms)
    skipped = sum(1 for (i, _a) in done if i < n_enc)
    return _pending(study, n_enc, done), total, skipped


def _fly_pending(client, study: Study, todo: Iterator[tuple[int, dict]], store: ResultStore, bar, flight: str,
                 retries: int, workers: int | None) -> tuple[int, int]:
    """Fly ``todo`` on ``client`` with at most ``window`` tasks in flight, storing each run as it finishes;
    ``(ok, failed)``."""
    from distributed import as_completed

    threads = sum(client.nthreads().values()) or (workers or 1)
    window = max(4, 2 * threads)
    token = uuid.uuid4().hex[:8]
    submitted: dict[Any, tuple[int, dict]] = {}

    def submit_next():
        item = next(todo, None)
        if item is None:
            return None
        index, arm = item
        fut = client.submit(fly_one, study, index, arm, flight, key=f"saa-mc-{token}-{index}-{arm['arm_id']}",
                            pure=False, retries=retries)
        submitted[fut.key] = item
        return fut

    initial = [f for f in (submit_next() for _ in range(window)) if f is not None]
    ok = failed = 0
    ac = as_completed(initial)
    for fut in ac:
        index, arm = submitted.pop(fut.key)
        try:
            run = fut.result()
        except Exception as exc:  # the task itself failed: worker died too often, or sampling raised
            run = _failed_run(study, index, arm, exc)
        fut.release()
        store.write_run(run)
        if run["status"] == "ok":
            ok += 1
        else:
            failed += 1
        bar.update(1)
        if failed:
            bar.set_postfix(failed=failed, refresh=False)
        nxt = submit_next()
        if nxt is not None:
            ac.add(nxt)
    return ok, failed


def _failed_run(study: Study, index: int, arm: dict[str, Any], exc: BaseException) -> dict[str, Any]:
    try:
        record = sample_encounter(study, index)
    except Exception as sampling_exc:  # the study cannot even build this encounter
        record = {"encounter_index": index, "threatening": True, "flight_seed": 0, "sampling_error": str(sampling_exc)}
    return {
        "encounter_index": index,
        "arm_id": int(arm["arm_id"]),
        "seed": int(record.get("flight_seed", 0)),
        "record": record,
        "status": "failed",
        "error": f"task failed: {type(exc).__name__}: {exc}",
        "metrics": {},
        "wall_time_s": None,
        "worker": None,
        "software_version": software_version(),
    }
