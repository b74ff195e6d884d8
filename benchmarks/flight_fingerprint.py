"""Fingerprints of flights, to show a speed step left every flight bit-identical (docs/speed.md).

    .venv/bin/python benchmarks/flight_fingerprint.py dump before.json [--example 12] [--stress 10]
    ... change the code ...
    .venv/bin/python benchmarks/flight_fingerprint.py dump after.json
    .venv/bin/python benchmarks/flight_fingerprint.py compare before.json after.json

A dump flies the regression cases (``study.encounter.regression.CASES``, SAA on and off) and encounters 0..N-1 of
the example and stress studies under every arm, each with the full log and again metrics-only, and stores per run a
hash of every logged array (bytes, dtype and shape: bit-exact) and the repr of every metric. ``compare`` lists every
run whose log or metrics moved.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys

import numpy as np


def _hash(value) -> str | dict:
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value).tobytes() + f"{value.dtype}{value.shape}".encode()
        return hashlib.sha256(data).hexdigest()[:16]
    if isinstance(value, dict):
        return {k: _hash(v) for k, v in sorted(value.items())}
    return hashlib.sha256(repr(value).encode()).hexdigest()[:16]


def _fingerprint(result, lean) -> dict:
    metrics = {k: repr(v) for k, v in result.metrics.as_dict().items()}
    return {
        "log": {f.name: _hash(getattr(result.log, f.name)) for f in dataclasses.fields(result.log)},
        "metrics": metrics,
        "metrics_only_equal": metrics == {k: repr(v) for k, v in lean.metrics.as_dict().items()},
        "outcome": result.outcome.value,
    }


def dump(path: str, n_example: int, n_stress: int) -> None:
    from study.encounter import regression
    from study.encounter.engine import run_encounter
    from study.encounter.scenario import load_scenario
    from study.mc import flight
    from study.mc.sampling import sample_encounter
    from study.mc.studyfile import load_study

    out = {}
    for case in regression.CASES:
        name, dynamics, turn_mode = case
        sc = load_scenario(name)
        if dynamics == regression.IDEAL:
            sensor = dataclasses.replace(
                sc.sensor, pixel_noise_px=0.0, detection_p50_px=0.0, detection_scale_px=0.0, profile=""
            )
            sc, dynamics = dataclasses.replace(sc, sensor=sensor), "kinematic"
        elif dynamics == regression.NEAR_IDEAL:
            sensor = dataclasses.replace(sc.sensor, profile="", detection_p50_px=0.5, detection_scale_px=0.1)
            sc, dynamics = dataclasses.replace(sc, sensor=sensor), "jsbsim"
        sc = dataclasses.replace(sc, dynamics=dynamics, turn_mode=turn_mode)
        for on in (True, False):
            out[f"regression/{'/'.join(case)}/saa-{on}"] = _fingerprint(
                run_encounter(sc, saa_enabled=on), run_encounter(sc, saa_enabled=on, metrics_only=True)
            )
    for study_path, n in (("study/studies/example.toml", n_example), ("study/studies/stress.toml", n_stress)):
        study = load_study(study_path)
        for i in range(n):
            record = sample_encounter(study, i)
            seed = int(record["flight_seed"])
            for arm in study.arms:
                out[f"{study_path}/{i}/{arm['arm_id']}"] = _fingerprint(
                    flight.run(record, arm, seed), flight.run(record, arm, seed, metrics_only=True)
                )
    with open(path, "w") as fh:
        json.dump(out, fh, indent=0, sort_keys=True)
    unequal = sum(not v["metrics_only_equal"] for v in out.values())
    print(f"{len(out)} runs fingerprinted; metrics-only log's metrics differ from the full log's in {unequal}")


def compare(before_path: str, after_path: str) -> int:
    with open(before_path) as fh:
        before = json.load(fh)
    with open(after_path) as fh:
        after = json.load(fh)
    if before.keys() != after.keys():
        print("the two dumps fly different runs")
        return 2
    moved = 0
    for key, a in before.items():
        b = after[key]
        diffs = [f"log.{s}" for s in a["log"] if a["log"][s] != b["log"][s]]
        diffs += [
            f"{s}: {a['metrics'][s]} -> {b['metrics'][s]}" for s in a["metrics"] if a["metrics"][s] != b["metrics"][s]
        ]
        if diffs or a["outcome"] != b["outcome"]:
            moved += 1
            print(f"{key}: {a['outcome']} -> {b['outcome']}; " + "; ".join(diffs[:8]))
    print(f"{len(before)} runs compared, {moved} moved")
    return 1 if moved else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("dump")
    d.add_argument("out")
    d.add_argument("--example", type=int, default=12, help="example-study encounters (every arm)")
    d.add_argument("--stress", type=int, default=10, help="stress-study encounters (every arm)")
    c = sub.add_parser("compare")
    c.add_argument("before")
    c.add_argument("after")
    args = ap.parse_args()
    if args.command == "dump":
        dump(args.out, args.example, args.stress)
        return 0
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
