"""Rebuild or ship? What a Dask task of an encounter-set study (``study.mc.encounter_study``) costs either way.

    .venv/bin/python benchmarks/bench_encounter_tasks.py [--n 100]

Rebuild: the worker pairs encounter i from the study seed (``EncounterStudy.record``; the model file loads once per
process). Ship: the main process builds the record and the task carries it (pickled by Dask: dumps in the main
process, loads on the worker). Both against one flight of the same encounter (``study.mc.flight.fly``, unequipped).
CPU time of this thread (``time.thread_time``); bytes of the pickled task arguments.
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import time
from pathlib import Path

from study.mc.flight import fly
from study.mc.studyfile import load_study

UNCOR = Path(__file__).resolve().parents[1] / "study" / "studies" / "uncor.toml"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    args = ap.parse_args()
    study = load_study(UNCOR)
    t0 = time.thread_time()
    study.record(0)
    first = time.thread_time() - t0
    rebuild, ship, sizes = [], [], []
    for i in range(args.n):
        t0 = time.thread_time()
        record = study.record(i)
        rebuild.append(time.thread_time() - t0)
        t0 = time.thread_time()
        blob = pickle.dumps((study, [(i, study.arms[0])], "study.mc.flight:fly", {i: record}))
        pickle.loads(blob)
        ship.append(time.thread_time() - t0)
        sizes.append(len(blob))
    light = len(pickle.dumps((study, [(0, study.arms[0])], "study.mc.flight:fly", None)))
    record = study.record(0)
    t0 = time.thread_time()
    fly(record, study.arms[0], record["flight_seed"])
    flight = time.thread_time() - t0
    med = statistics.median
    print(f"first record (loads the model file)     {first * 1e3:8.1f} ms")
    print(f"rebuild one record on the worker        {med(rebuild) * 1e3:8.2f} ms, task {light / 1e3:.1f} kB")
    print(f"ship one record (pickle dumps + loads)  {med(ship) * 1e3:8.2f} ms, task {med(sizes) / 1e3:.1f} kB")
    print(f"fly the encounter once (unequipped)     {flight * 1e3:8.1f} ms")
    print(
        f"rebuild / flight = {med(rebuild) / flight:.2%}; ship / flight = {med(ship) / flight:.2%}; "
        f"task size ship / rebuild = {med(sizes) / light:.1f}x"
    )


if __name__ == "__main__":
    main()
