"""Cost of one closed-loop encounter against bare JSBSim stepping of the same two aircraft, and where it goes.

    .venv/bin/python benchmarks/bench_encounter.py [--repeats 9] [--scenario paper-1-head-on]

Closed loop: ``study.encounter.engine.run_encounter`` on the scenario (SAA on, JSBSim), timed from the call to its
return: supervisor, sensor and path-follower set-up, load + reset + trim of both aircraft, the 10 Hz loop, log and
metrics. Bare: the same two aircraft built by ``engine.make_vehicle`` (a fresh model each, as the engine does;
reset and trimmed the same way, the rate autopilot engaged with zero rate commands and its airspeed hold), then
``fdm.run()`` in a plain Python loop for the same number of 120 Hz steps per aircraft. Not in bare: the load, reset
and trim, the intruder's line hold, ``advance``'s state samples and divergence checks, any command write.
Goal (issue #12): closed loop at most 2.0x bare (stretch 1.5x). ``bench_speed.py`` compares with the baseline tag.
Overhead, lightly timed: the advance-only loop (both aircraft through ``JSBSimAircraft.advance``, nothing else),
and one timer on ``advance`` inside the closed loop, split the overhead into advance's own Python, JSBSim's steps
running slower between the loop's Python (evicted caches; bare stepping with an L2-sized buffer touched between
frames shows the same) and the Python outside advance. Breakdown: encounters with timing wrappers on every phase,
patched on the classes (the engine builds new aircraft, sensor and supervisor objects every encounter), with
exclusive times: a phase does not include the wrapped phases it calls; the wrappers inflate small, frequent calls.
Then one encounter under cProfile for the top functions. Every time is CPU time of this thread
(``time.thread_time``): wall-clock on a shared machine swings several-fold. Printed: median (min, max) of
interleaved repeats.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import pstats
import statistics
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from unittest import mock

import numpy as np

from saa_core.supervisor import Supervisor
from study.encounter import engine
from study.encounter.scenario import load_scenario
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.autopilot import RateLineHold, SurfaceLineHold
from study.world.flight.state import AircraftState
from study.world.sensing.sensor import CameraSensor

GOAL_RATIO, STRETCH_RATIO = 2.0, 1.5  # issue #12; about 1.2 is the floor with no Python per frame
FLUSH_BYTES = 4 << 20  # the L2 size of the machine this was written on


def closed_loop_s(scenario) -> float:
    t0 = time.thread_time()
    engine.run_encounter(scenario, saa_enabled=True)
    return time.thread_time() - t0


def steps_per_aircraft(scenario) -> int:
    """JSBSim steps one aircraft takes in ``run_encounter``: (frames - 1) advances of one frame each."""
    dt = 1.0 / scenario.sensor.frame_rate_hz
    n_frames = int(scenario.duration_s / dt + 1e-9) + 1
    return (n_frames - 1) * round(dt * scenario.physics_rate_hz)


def both_vehicles(scenario) -> list[JSBSimAircraft]:
    """Two aircraft as the engine builds them (``engine.make_vehicle``: a fresh model each, reset and trimmed)."""
    return [engine.make_vehicle(scenario.host, scenario, "host"),
            engine.make_vehicle(scenario.intruder, scenario, "intruder")]  # fmt: skip


def bare_s(scenario, flush_bytes: int = 0) -> float:
    """Seconds of plain ``fdm.run()`` stepping of both aircraft, placed and trimmed as the engine does.

    ``flush_bytes`` > 0: alternate the aircraft frame by frame as the engine does, and touch a buffer of that size
    between frames (untimed), to show what evicted caches do to JSBSim's step time."""
    fdms = [v.fdm for v in both_vehicles(scenario)]
    n = steps_per_aircraft(scenario)
    if not flush_bytes:
        t0 = time.thread_time()
        for fdm in fdms:
            run = fdm.run
            for _ in range(n):
                run()
        return time.thread_time() - t0
    buf = np.zeros(flush_bytes // 8)
    per_frame = round(scenario.physics_rate_hz / scenario.sensor.frame_rate_hz)
    total = 0.0
    for _ in range(n // per_frame):
        buf += 1.0
        t0 = time.thread_time()
        for fdm in fdms:
            run = fdm.run
            for _ in range(per_frame):
                run()
        total += time.thread_time() - t0
    return total


def advance_only_s(scenario) -> float:
    """Both aircraft through ``JSBSimAircraft.advance`` one frame at a time, nothing else in the loop: the
    intruder holding its line as in the engine (in JSBSim's line guidance for host_uav, the 10 Hz Python surface
    loop for the c172p), the host with zero rate commands."""
    host, intruder = both_vehicles(scenario)
    engine.fly_straight(intruder, scenario.intruder)
    frames = steps_per_aircraft(scenario) // round(scenario.physics_rate_hz / scenario.sensor.frame_rate_hz)
    dt = 1.0 / scenario.sensor.frame_rate_hz
    t0 = time.thread_time()
    for _ in range(frames):
        host.advance(dt)
        intruder.advance(dt)
    return time.thread_time() - t0


def advance_in_loop_s(scenario) -> tuple[float, float]:
    """(total, time inside ``JSBSimAircraft.advance``) of one closed loop; one timer on advance (1200 calls)."""
    timer = PhaseTimer()
    with mock.patch.object(JSBSimAircraft, "advance", timer.wrap("advance", JSBSimAircraft.advance)):
        total = closed_loop_s(scenario)
    return total, timer.totals["advance"]


class PhaseTimer:
    """Exclusive wall time per phase: a wrapped call's time minus the wrapped calls it makes."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._stack: list[float] = []

    def wrap(self, phase: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            self._stack.append(0.0)
            t0 = time.thread_time()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.thread_time() - t0
                self.totals[phase] += elapsed - self._stack.pop()
                self.calls[phase] += 1
                if self._stack:
                    self._stack[-1] += elapsed

        return timed


PATH_PHASE = "host path follower in Python (return_waypoint; command)"  # the law itself runs in JSBSim
READ_PHASE = "state: JSBSim property reads (_read_sample)"
PHASES = (  # (label, owner, attribute); owner None = patched per object below
    ("sensor: CameraSensor.frame", CameraSensor, "frame"),
    ("sensor: undistort_to_bearing", engine, "undistort_to_bearing"),
    ("supervisor step (saa_core)", Supervisor, "step"),
    (PATH_PHASE, None, None),
    ("path following in JSBSim: switch + rates read (follow_path)", JSBSimAircraft, "follow_path"),
    ("intruder line hold in Python (c172p; host_uav's in JSBSim)", RateLineHold, "update"),
    ("intruder line hold in Python (c172p; host_uav's in JSBSim)", SurfaceLineHold, "update"),
    (READ_PHASE, None, None),
    ("state: AircraftState building (_state_from)", JSBSimAircraft, "_state_from"),
    ("state: own_state()", AircraftState, "own_state"),
    ("state: JSBSimAircraft.state() rest", JSBSimAircraft, "state"),
    ("divergence checks (_check)", JSBSimAircraft, "_check"),
    ("command writes (command_rates)", JSBSimAircraft, "command_rates"),
    ("recorder: add (full log)", engine._Recorder, "add"),
    ("recorder: alloc + finish", engine._Recorder, "__init__"),
    ("recorder: alloc + finish", engine._Recorder, "finish"),
    ("metrics (compute_metrics)", engine, "compute_metrics"),
    ("set-up: load + reset + trim (make_vehicle)", engine, "make_vehicle"),
    ("set-up: load + reset + trim (make_vehicle)", engine, "fly_straight"),
    ("set-up: Supervisor + CameraSensor", Supervisor, "__init__"),
    ("set-up: Supervisor + CameraSensor", CameraSensor, "__init__"),
    ("advance: fdm.run() steps + chunk loop", JSBSimAircraft, "advance"),
)
REST = "engine loop body + other set-up (run_encounter rest)"


@contextlib.contextmanager
def instrumented(timer: PhaseTimer, scenario) -> Iterator[None]:
    """Timing wrappers on every phase of ``run_encounter``; all removed on exit."""
    planned = engine.planned_path
    init = JSBSimAircraft.__init__

    def planned_path(init, saa):
        path = planned(init, saa)
        path.command = timer.wrap(PATH_PHASE, path.command)
        path.return_waypoint = timer.wrap(PATH_PHASE, path.return_waypoint)
        return path

    def aircraft_init(self, *args, **kwargs):  # the sample reader is a per-object closure: wrap it on each new one
        init(self, *args, **kwargs)
        self._read_sample = timer.wrap(READ_PHASE, self._read_sample)

    with contextlib.ExitStack() as stack:
        for label, owner, attribute in PHASES:
            if owner is not None:
                stack.enter_context(mock.patch.object(owner, attribute, timer.wrap(label, getattr(owner, attribute))))
        stack.enter_context(mock.patch.object(engine, "planned_path", planned_path))
        stack.enter_context(mock.patch.object(JSBSimAircraft, "__init__", aircraft_init))
        yield


def instrumented_s(scenario) -> tuple[float, dict[str, float], dict[str, int]]:
    """One encounter with every phase wrapped: (total, exclusive seconds per phase, calls per phase)."""
    timer = PhaseTimer()
    with instrumented(timer, scenario):
        run = timer.wrap(REST, engine.run_encounter)
        t0 = time.thread_time()
        run(scenario, saa_enabled=True)
        total = time.thread_time() - t0
    return total, dict(timer.totals), dict(timer.calls)


def profile_top(scenario, n: int) -> str:
    prof = cProfile.Profile()
    prof.enable()
    engine.run_encounter(scenario, saa_enabled=True)
    prof.disable()
    out = io.StringIO()
    stats = pstats.Stats(prof, stream=out)
    stats.sort_stats("tottime").print_stats(n)
    lines = out.getvalue().splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("ncalls"))
    total = next(line for line in lines if "function calls" in line).strip()
    return "\n".join(
        [
            f"  {total}",
            *(
                "  " + line.replace(str(engine.__file__).rsplit("/study/", 1)[0] + "/", "")
                for line in lines[start:]
                if line.strip()
            ),
        ]
    )


def spread(values: list[float], scale: float = 1.0, fmt: str = "7.1f") -> str:
    return (f"{statistics.median(values) * scale:{fmt}}  (min {min(values) * scale:.1f}, "
            f"max {max(values) * scale:.1f})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper-1-head-on")
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--profile-top", type=int, default=15)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    if scenario.dynamics != "jsbsim":
        raise SystemExit(f"{args.scenario} is not a JSBSim scenario")

    closed_loop_s(scenario)  # warm-up: imports, model files in the page cache, first-run effects
    bare_s(scenario)
    m: dict[str, list[float]] = defaultdict(list)
    phases: dict[str, list[float]] = defaultdict(list)
    calls: dict[str, int] = {}
    labels = sorted({p[0] for p in PHASES} | {REST})
    for _ in range(args.repeats):  # interleaved: every measurement sees the same share of the machine
        m["closed"].append(closed_loop_s(scenario))
        m["bare"].append(bare_s(scenario))
        total, adv = advance_in_loop_s(scenario)
        m["adv_total"].append(total)
        m["adv_in_loop"].append(adv)
        m["adv_only"].append(advance_only_s(scenario))
        m["bare_flush"].append(bare_s(scenario, flush_bytes=FLUSH_BYTES))
        total, totals, calls = instrumented_s(scenario)
        m["instrumented"].append(total)
        for label in labels:
            phases[label].append(totals.get(label, 0.0))
    med = {key: statistics.median(values) for key, values in m.items()}
    ratios = [c / b for c, b in zip(m["closed"], m["bare"], strict=True)]
    n_steps = steps_per_aircraft(scenario)

    print(
        f"{scenario.name}: {scenario.duration_s:.0f} s simulated, SAA on, {scenario.physics_rate_hz:.0f} Hz "
        f"JSBSim, {scenario.sensor.frame_rate_hz:.0f} Hz loop; thread CPU ms, median (min, max) of "
        f"{args.repeats} interleaved repeats"
    )
    print(f"  closed loop (run_encounter)                        {spread(m['closed'], 1e3)}")
    print(
        f"  bare JSBSim, 2 x {n_steps} fdm.run() steps            {spread(m['bare'], 1e3)}"
        f"   {med['bare'] / (2 * n_steps) * 1e6:.2f} us/step"
    )
    print(
        f"  ratio closed / bare (per repeat pair)              {statistics.median(ratios):7.2f}  "
        f"(min {min(ratios):.2f}, max {max(ratios):.2f})   goal <= {GOAL_RATIO}: "
        f"{'met' if statistics.median(ratios) <= GOAL_RATIO else 'MISSED'}, stretch <= {STRETCH_RATIO}: "
        f"{'met' if statistics.median(ratios) <= STRETCH_RATIO else 'MISSED'}"
    )
    print(
        f"  closed loop: simulated s per wall s                {scenario.duration_s / med['closed']:7.1f}  "
        f"(bare JSBSim {scenario.duration_s / med['bare']:.1f})"
    )

    adv_loop, adv_only, bare = med["adv_in_loop"], med["adv_only"], med["bare"]
    outside = med["adv_total"] - adv_loop
    print("\noverhead, from lightly timed runs (one timer on advance; ms per encounter, medians)")
    print(f"  bare JSBSim stepping                               {bare * 1e3:7.1f}")
    print(
        f"  + advance's own Python, warm caches                {(adv_only - bare) * 1e3:7.1f}   (advance-only "
        f"loop {adv_only * 1e3:.1f}: state sample + checks, intruder line hold, chunking)"
    )
    print(
        f"  + JSBSim slower inside the closed loop             {(adv_loop - adv_only) * 1e3:7.1f}   (advance in "
        f"the loop {spread(m['adv_in_loop'], 1e3).strip()})"
    )
    print(
        f"  + Python outside advance (SAA, sensor, log, ...)   {outside * 1e3:7.1f}   (closed loop with the "
        f"advance timer {med['adv_total'] * 1e3:.1f})"
    )
    print(
        f"  cache check: bare stepping frame by frame with {FLUSH_BYTES >> 20} MiB touched between frames "
        f"{spread(m['bare_flush'], 1e3).strip()} (+{(med['bare_flush'] - bare) * 1e3:.1f} vs bare)"
    )

    total_med = med["instrumented"]
    print(
        f"\nwhere the closed loop goes: exclusive ms per encounter, every phase timed (instrumented total "
        f"{total_med * 1e3:.1f} vs {med['closed'] * 1e3:.1f} plain: the wrappers inflate the small, frequent calls)"
    )
    for label, values in sorted(phases.items(), key=lambda kv: -statistics.median(kv[1])):
        share = 100 * statistics.median(values) / total_med
        print(f"  {label:<52} {spread(values, 1e3)}  {share:5.1f} %  {calls.get(label, 0):6d} calls")

    print(f"\ncProfile of one encounter, top {args.profile_top} by own time (profiling inflates Python-heavy code):")
    print(profile_top(scenario, args.profile_top))


if __name__ == "__main__":
    main()
