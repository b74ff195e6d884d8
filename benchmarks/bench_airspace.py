"""Cost of sampling one MIT LL encounter against the cost of flying one encounter.

    .venv/bin/python benchmarks/bench_airspace.py [--n 200] [--repeats 5]

Sampling: ``study.airspace.pairing.pair`` on the low-altitude fwse model with the default design (intruder track of
t_ca + 30 s, 80-100 s; re-draws included), per encounter. Flight: ``study.encounter.engine.run_encounter`` on the
paper's head-on scenario (SAA on, JSBSim, 60 s), the closed loop a study runs per encounter, and ``fly_track`` of a
sampled intruder track by its GA model alone (the JSBSim intruder's part of a flight). Goal (issue #10): sampling
under 5 % of a flight. CPU time of this thread (``time.thread_time``); median (min, max) of repeats.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from study.airspace.pairing import PairingDesign, pair
from study.airspace.uncor import UncorrelatedModel
from study.encounter import engine
from study.encounter.scenario import load_scenario
from study.world.flight.track_follower import TimedTrack, fly_track

GOAL_FRACTION = 0.05


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    t0 = time.thread_time()
    model = UncorrelatedModel("fwse")
    load_s = time.thread_time() - t0
    design = PairingDesign()
    sample, flight, follow = [], [], []
    scenario = load_scenario("paper-1-head-on")
    for r in range(args.repeats):
        rng = np.random.default_rng(r)
        t0 = time.thread_time()
        encs = [pair(model, design, rng) for _ in range(args.n)]
        sample.append((time.thread_time() - t0) / args.n)
        t0 = time.thread_time()
        engine.run_encounter(scenario, saa_enabled=True)
        flight.append(time.thread_time() - t0)
        tr = encs[0].intruder
        t0 = time.thread_time()
        fly_track(TimedTrack(tr.t_s, tr.position_ned_m))
        follow.append((time.thread_time() - t0) / (tr.t_s[-1] / scenario.duration_s))

    def fmt(xs):
        return f"{statistics.median(xs) * 1e3:8.1f} ms ({min(xs) * 1e3:.1f}, {max(xs) * 1e3:.1f})"

    print(f"model load (once per worker)        {load_s * 1e3:8.1f} ms")
    print(f"sample one encounter                {fmt(sample)}")
    print(f"fly one encounter (head-on, 60 s)   {fmt(flight)}")
    print(f"GA intruder on its track, per 60 s  {fmt(follow)}")
    frac = statistics.median(sample) / statistics.median(flight)
    verdict = "meets" if frac < GOAL_FRACTION else "misses"
    print(f"sampling / flight = {frac:.2%} ({verdict} the {GOAL_FRACTION:.0%} goal)")


if __name__ == "__main__":
    main()
