"""Measurement worker of ``bench_speed.py``: run in one source tree (PYTHONPATH), answer requests on stdin.

One JSON request per line in, one ``@@``-prefixed JSON answer per line out (anything else on stdout -- JSBSim's
chatter -- is ignored by the caller). Every time is CPU time: ``time.thread_time`` of this thread for the flight
measurements, ``time.process_time`` of this process (all its threads: the client's event loop, and the scheduler
of a local cluster) for the study machinery. Uses only APIs that exist in the tagged baseline too, so the same file
measures both trees.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

_CACHE: dict = {}


def _scenario(name: str):
    from study.encounter.scenario import load_scenario

    if name not in _CACHE:
        _CACHE[name] = load_scenario(name)
    return _CACHE[name]


def closed(scenario: str, metrics_only: bool = False) -> dict:
    """One closed-loop encounter, SAA on: ``run_encounter`` from call to return; ``metrics_only``: with the Monte
    Carlo's metrics-only log, where the tree has it (``supported`` says whether it had)."""
    import inspect

    from study.encounter.engine import run_encounter

    sc = _scenario(scenario)
    supported = "metrics_only" in inspect.signature(run_encounter).parameters
    kwargs = {"metrics_only": True} if metrics_only and supported else {}
    t0 = time.thread_time()
    result = run_encounter(sc, saa_enabled=True, **kwargs)
    cpu = time.thread_time() - t0
    return {
        "cpu_s": cpu,
        "min_separation_m": float(result.metrics["min_separation_m"]),
        "supported": supported or not metrics_only,
    }


def bare(scenario: str) -> dict:
    """The same two aircraft, loaded, placed and trimmed as the engine does, then only ``fdm.run()`` for the
    encounter's number of physics steps each (set-up untimed)."""
    from study.encounter import engine

    sc = _scenario(scenario)
    dt = 1.0 / sc.sensor.frame_rate_hz
    n_frames = int(sc.duration_s / dt + 1e-9) + 1
    n = (n_frames - 1) * round(dt * sc.physics_rate_hz)
    fdms = [engine.make_vehicle(sc.host, sc, "host").fdm, engine.make_vehicle(sc.intruder, sc, "intruder").fdm]
    t0 = time.thread_time()
    for fdm in fdms:
        run = fdm.run
        for _ in range(n):
            run()
    return {"cpu_s": time.thread_time() - t0, "steps": 2 * n}


def _study(path: str):
    from study.mc.studyfile import load_study

    if path not in _CACHE:
        _CACHE[path] = load_study(path)
    return _CACHE[path]


def study_runs(path: str, indices: list[int]) -> dict:
    """Fly the study's runs (every arm of each encounter index) with its own flight function; CPU per run."""
    from study.mc.flight import fly
    from study.mc.sampling import sample_encounter

    study = _study(path)
    out = []
    for index in indices:
        record = sample_encounter(study, index)
        for arm in study.arms:
            t0 = time.thread_time()
            try:
                m = fly(record, arm, int(record["flight_seed"]))
                tag = f"{m['outcome']}:{bool(m['nmac'])}:{bool(m['lowc'])}:{m['n_switches']}"
            except Exception as exc:  # a diverged flight is a run too (stored as failed by the runner)
                tag = f"failed:{type(exc).__name__}"
            out.append({"index": index, "arm": int(arm["arm_id"]), "cpu_s": time.thread_time() - t0, "tag": tag})
    return {"runs": out}


def _rss_mib() -> float:
    import psutil

    return psutil.Process().memory_info().rss / 2**20


def machinery(path: str, n_runs: int, worker_processes: int, threads: int, flight: str) -> dict:
    """A study of ``n_runs`` runs with a no-op flight function on a local cluster of ``worker_processes`` x
    ``threads`` worker threads; CPU of this (the main) process per run, and the RSS growth of each worker."""
    import psutil
    from distributed import Client, LocalCluster

    from study.mc import runner
    from study.mc.runner import run_study

    def cluster():  # the runner's own local cluster (its Dask settings) where it has one
        if hasattr(runner, "local_cluster"):
            return runner.local_cluster(worker_processes, threads)
        return LocalCluster(
            n_workers=worker_processes,
            threads_per_worker=threads,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
            silence_logs=40,
        )

    study = _study(path)
    n_enc = -(-n_runs // len(study.arms))
    study = dataclasses.replace(study, n_encounters=max(study.n_encounters, n_enc))
    with cluster() as c, Client(c) as client, tempfile.TemporaryDirectory() as d:
        run_study(study, Path(d) / "warm.sqlite", client=client, max_encounters=threads, progress=False, flight=flight)
        rss0 = client.run(lambda: psutil.Process().memory_info().rss)
        main0 = _rss_mib()
        t0, w0 = time.process_time(), time.perf_counter()
        run = run_study(
            study, Path(d) / "bench.sqlite", client=client, max_encounters=n_enc, progress=False, flight=flight
        )
        cpu, wall = time.process_time() - t0, time.perf_counter() - w0
        rss1 = client.run(lambda: psutil.Process().memory_info().rss)
    growth = [(rss1[k] - rss0[k]) / 2**20 for k in rss0 if k in rss1]
    return {
        "runs": run.flown,
        "cpu_s": cpu,
        "wall_s": wall,
        "worker_rss_growth_mib": growth,
        "main_rss_growth_mib": _rss_mib() - main0,
    }


HANDLERS = {"closed": closed, "bare": bare, "study_runs": study_runs, "machinery": machinery}


def main() -> None:
    for line in sys.stdin:
        request = json.loads(line)
        answer = HANDLERS[request.pop("what")](**request)
        sys.stdout.write("@@" + json.dumps(answer) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
