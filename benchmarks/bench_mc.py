"""Monte Carlo machinery benchmark: throughput on 1 and 2 local workers, and the machinery's overhead.

    .venv/bin/python benchmarks/bench_mc.py [--encounters 8] [--study study/studies/example.toml]

Goals: speed-up >= 1.8x from 1 to 2 workers; machinery (sampling, store, scheduling) < 5 % of the flight time.
Workers are started and warmed (modules imported) before the clock starts, so the numbers are steady-state
throughput, not cluster start-up. Overhead is the 1-worker wall time against the same flights called directly
in this process, and is split into its measured parts: sampling and storing (timed alone) and the rest
(scheduling, transfer, as_completed).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from study.mc.flight import fly
from study.mc.runner import run_study
from study.mc.sampling import sample_encounter
from study.mc.store import ResultStore, iter_runs
from study.mc.studyfile import load_study

ROOT = Path(__file__).resolve().parents[1]


def timed_run(study, n_enc: int, workers: int, tmp: Path) -> tuple[float, float]:
    """Wall time of the study, and the sum of the flight times measured inside the tasks."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
            silence_logs=40,
        ) as cluster,
        Client(cluster) as client,
    ):
        warm = tmp / f"warm{workers}.sqlite"  # imports kinematic/saa_core on every worker
        run_study(study, warm, client=client, max_encounters=workers, progress=False)
        out = tmp / f"bench{workers}.sqlite"
        t0 = time.perf_counter()
        run_study(study, out, client=client, max_encounters=n_enc, progress=False)
        wall = time.perf_counter() - t0
    in_task = sum(r["wall_time_s"] for r in iter_runs(out))
    return wall, in_task


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=str(ROOT / "study" / "studies" / "example.toml"))
    ap.add_argument("--encounters", type=int, default=8)
    args = ap.parse_args()
    study = load_study(args.study)
    n_enc, n_arms = args.encounters, len(study.arms)
    runs = n_enc * n_arms

    # the flights alone, in this process
    records = [sample_encounter(study, i) for i in range(n_enc)]
    fly(records[0], study.arms[0], records[0]["flight_seed"])  # imports
    t0 = time.perf_counter()
    results = [(r, a, fly(r, a, r["flight_seed"])) for r in records for a in study.arms]
    flight_s = time.perf_counter() - t0

    # the machinery's parts, timed alone
    t0 = time.perf_counter()
    for _ in range(n_arms):  # a task samples its encounter once per arm
        for i in range(n_enc):
            sample_encounter(study, i)
    sampling_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        store = ResultStore(Path(d) / "s.sqlite")
        store.initialise(study, resume=False)
        t0 = time.perf_counter()
        for r, a, m in results:
            store.write_run(
                {
                    "encounter_index": r["encounter_index"],
                    "arm_id": a["arm_id"],
                    "seed": r["flight_seed"],
                    "record": r,
                    "status": "ok",
                    "metrics": m,
                    "wall_time_s": 0.0,
                }
            )
        store_s = time.perf_counter() - t0
        store.close()

    with tempfile.TemporaryDirectory() as d:
        t1, fly1 = timed_run(study, n_enc, 1, Path(d))
        t2, fly2 = timed_run(study, n_enc, 2, Path(d))

    overhead = (t1 - flight_s) / flight_s
    # the same, against the flight times measured inside the worker (same machine load as the study itself)
    overhead_task1 = (t1 - fly1) / fly1
    overhead_task2 = (2 * t2 - fly2) / fly2
    print(f"study {args.study}: {n_enc} encounters x {n_arms} arms = {runs} runs")
    print(f"flights alone (this process): {flight_s:.2f} s, {1e3 * flight_s / runs:.1f} ms/run")
    print(f"1 worker : {t1:.2f} s  {n_enc / t1:.2f} encounters/s  {runs / t1:.2f} runs/s")
    print(f"2 workers: {t2:.2f} s  {n_enc / t2:.2f} encounters/s  {runs / t2:.2f} runs/s")
    print(f"speed-up 1 -> 2 workers: {t1 / t2:.2f}x (goal >= 1.8x)")
    print(f"machinery overhead on 1 worker: {100 * overhead:+.1f} % of the flight time (goal < 5 %)")
    print(
        f"machinery overhead against the in-task flight times: 1 worker {100 * overhead_task1:+.1f} %, "
        f"2 workers {100 * overhead_task2:+.1f} % (worker-seconds not spent flying)"
    )
    print(
        f"  sampling {1e3 * sampling_s / runs:.2f} ms/run ({100 * sampling_s / flight_s:.2f} %), "
        f"store {1e3 * store_s / runs:.2f} ms/run ({100 * store_s / flight_s:.2f} %), "
        f"scheduling and the rest {1e3 * (t1 - flight_s - sampling_s - store_s) / runs:.2f} ms/run"
    )


if __name__ == "__main__":
    main()
