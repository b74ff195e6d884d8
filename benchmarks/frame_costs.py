"""Where one closed-loop encounter's CPU goes, per 0.1 s frame (docs/speed.md, "Per-frame cost").

    .venv/bin/python benchmarks/frame_costs.py [--full] [--scenario paper-1-head-on] [--runs 7]

Thread-CPU timers wrap the top-level parts of a frame (never nested: a timer inside another would bill its own cost
to the outer part); each part is corrected by the timer's own cost, calibrated on an empty call. "frame loop, rest"
is what no timer covers. The JSBSim stepping is the bare stepping of the same two aircraft (placed and trimmed as the
engine does, then only ``fdm.run()``), measured in the same process right after each encounter; "advance - bare"
is the Python around the steps (state sampling, divergence check, states) plus whatever the closed loop costs the
steps themselves (caches). Prints min and median over the runs, in us per frame; a run's set-up counts per frame too.
The timers add a few per cent: the ratio printed is a little above ``bench_speed.py``'s.
"""

from __future__ import annotations

import argparse
import collections
import statistics
import time

from study.encounter import engine
from study.encounter.scenario import load_scenario
from study.world.flight import aircraft, guidance
from study.world.sensing import sensor

_clock = time.thread_time_ns
_spent: collections.Counter = collections.Counter()
_calls: collections.Counter = collections.Counter()

PARTS = (  # (object, method, part)
    (engine._Flight, "__init__", "set-up (load, trim, objects)"),
    (aircraft.JSBSimAircraft, "advance", "advance, both aircraft"),
    (sensor.CameraSensor, "frame", "camera sensor"),
    (sensor.CameraSensor, "to_bearing", "camera sensor"),
    (engine._Onboard, "step", "SAA (_Onboard.step)"),
    (guidance.PathFollower, "return_waypoint", "path: return waypoint, follow_path, command"),
    (aircraft.JSBSimAircraft, "follow_path", "path: return waypoint, follow_path, command"),
    (aircraft.JSBSimAircraft, "command_rates", "path: return waypoint, follow_path, command"),
    (engine._MetricsRecorder, "add", "recorder"),
    (engine._Recorder, "add", "recorder"),
    (engine._MetricsRecorder, "add_stress", "recorder"),
    (engine._Recorder, "add_stress", "recorder"),
    (engine._MetricsRecorder, "finish", "log finish + metrics"),
    (engine, "compute_metrics", "log finish + metrics"),
)


def _timed(owner, name: str, part: str) -> None:
    inner = getattr(owner, name)

    def timed(*args, **kwargs):
        t0 = _clock()
        try:
            return inner(*args, **kwargs)
        finally:
            _spent[part] += _clock() - t0
            _calls[part] += 1

    setattr(owner, name, timed)


def _calibrate() -> tuple[float, float]:
    """ns one timed call adds to its own part, and to the run's total."""
    probe = type("Probe", (), {"f": staticmethod(lambda: None)})
    _timed(probe, "f", "_calibration")
    n = 50_000
    t0 = _clock()
    for _ in range(n):
        probe.f()
    outer = (_clock() - t0) / n
    inner = _spent.pop("_calibration") / n
    _calls.pop("_calibration")
    return inner, outer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-1-head-on")
    ap.add_argument("--full", action="store_true", help="the full log (default: metrics-only, a Monte Carlo run)")
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    for owner, name, part in PARTS:
        _timed(owner, name, part)
    inner, outer = _calibrate()
    sc = load_scenario(args.scenario)
    dt = 1.0 / sc.sensor.frame_rate_hz
    frames = int(sc.duration_s / dt + 1e-9) + 1
    steps = (frames - 1) * round(dt * sc.physics_rate_hz)
    metrics_only = not args.full
    engine.run_encounter(sc, saa_enabled=True, metrics_only=metrics_only)  # imports, caches
    runs, bares = [], []
    for _ in range(args.runs):
        _spent.clear()
        _calls.clear()
        t0 = _clock()
        engine.run_encounter(sc, saa_enabled=True, metrics_only=metrics_only)
        total = _clock() - t0 - outer * sum(_calls.values())
        parts = {part: _spent[part] - inner * _calls[part] for part in _spent}
        parts["frame loop, rest"] = total - sum(parts.values())
        parts["TOTAL"] = total
        runs.append(parts)
        fdms = [engine.make_vehicle(sc.host, sc, "host").fdm, engine.make_vehicle(sc.intruder, sc, "intruder").fdm]
        t0 = _clock()
        for fdm in fdms:
            run = fdm.run
            for _ in range(steps):
                run()
        bares.append(_clock() - t0)

    def us(ns: float) -> float:
        return ns / 1e3 / frames

    print(
        f"{sc.name}, {'full' if args.full else 'metrics-only'} log, SAA on, {frames} frames, {args.runs} runs; "
        "us per frame, min / median"
    )
    order = [part for _, _, part in PARTS]
    order = list(dict.fromkeys(order[:2] + ["JSBSim steps (bare)"] + order[2:] + ["frame loop, rest", "TOTAL"]))
    for part in order:
        values = bares if part == "JSBSim steps (bare)" else [r.get(part, 0) for r in runs]
        print(f"  {part:46s} {us(min(values)):7.1f} {us(statistics.median(values)):7.1f}")
    advance = [r["advance, both aircraft"] for r in runs]
    print(
        f"  {'advance - bare':46s} {us(min(advance) - min(bares)):7.1f} "
        f"{us(statistics.median(advance) - statistics.median(bares)):7.1f}"
    )
    ratio = statistics.median(r["TOTAL"] / b for r, b in zip(runs, bares, strict=True))
    print(f"  TOTAL / bare: {min(r['TOTAL'] for r in runs) / min(bares):.2f} (minima), {ratio:.2f} (median)")


if __name__ == "__main__":
    main()
