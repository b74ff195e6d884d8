"""Cost of the camera models: the statistical detector against a whole encounter, and the image pipeline per frame.

    .venv/bin/python benchmarks/bench_sensor.py [--repeats 5] [--scenario paper-1-head-on] [--profile realistic]

Statistical: ``CameraSensor.frame`` replayed over the states an encounter flew (the scenario's sensor with the
profile), against ``run_encounter`` of that scenario (SAA on, JSBSim), both in thread CPU time
(``time.thread_time``: the machine is shared, wall time is not the code's cost). Goal: the sensor under 2 % of the
encounter. Image pipeline: rendering plus CMO-HMM per frame, full frame (1920 x 1080) and windowed (256 x 256).
Medians of interleaved repeats with their min-max.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from study.encounter import engine
from study.encounter.scenario import load_scenario
from study.world.flight.state import AircraftState
from study.world.sensing.imaging import scene
from study.world.sensing.imaging.detector import Detector
from study.world.sensing.sensor import CameraSensor

GOAL_FRACTION = 0.02


def _states(log) -> list[tuple[float, AircraftState, np.ndarray]]:
    zero = np.zeros(3)
    out = []
    for k, t in enumerate(log.t_s):
        roll, pitch, yaw = log.host_euler_rad[k]
        host = AircraftState(
            t_s=float(t),
            position_ned_m=log.host_position_ned_m[k],
            velocity_ned_m_s=zero,
            velocity_body_m_s=zero,
            roll_rad=float(roll),
            pitch_rad=float(pitch),
            yaw_rad=float(yaw),
            body_rates_rad_s=zero,
            airspeed_m_s=20.0,
            alpha_rad=0.0,
            beta_rad=0.0,
        )
        out.append((float(t), host, log.intruder_position_ned_m[k]))
    return out


def sensor_cpu_s(params, states, span_m) -> float:
    sensor = CameraSensor(params, np.random.default_rng(0))
    t0 = time.thread_time()
    for t, host, intruder in states:
        sensor.frame(t, host, intruder, span_m)
    return time.thread_time() - t0


def encounter_cpu_s(scenario) -> float:
    t0 = time.thread_time()
    engine.run_encounter(scenario, saa_enabled=True)
    return time.thread_time() - t0


def pipeline_ms(shape, n, background) -> float:
    rng = np.random.default_rng(1)
    sky = scene.sky(shape[1], shape[0], background, rng)
    det = Detector(shape)
    size = scene.target_size_px(scene.SMALL_UAV, 800.0, 672.2)
    t0 = time.thread_time()
    for _ in range(n):
        det.frame(scene.render(sky, (0, 0), (shape[1] / 2 + 0.3, shape[0] / 2 - 0.2), size, -0.3, rng))
    return (time.thread_time() - t0) / n * 1000.0


def _fmt(values, unit="", scale=1.0) -> str:
    v = [x * scale for x in values]
    return f"{statistics.median(v):.3f}{unit} ({min(v):.3f}-{max(v):.3f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scenario", default="paper-1-head-on")
    ap.add_argument("--profile", default="realistic")
    args = ap.parse_args()
    base = load_scenario(args.scenario)
    scenario = dataclasses.replace(base, sensor=dataclasses.replace(base.sensor, profile=args.profile))
    log = engine.run_encounter(scenario, saa_enabled=True).log
    states = _states(log)
    enc, sen = [], []
    for _ in range(args.repeats):
        enc.append(encounter_cpu_s(scenario))
        sen.append(sensor_cpu_s(scenario.sensor, states, scenario.intruder_span_m))
    fractions = [s / e for s, e in zip(sen, enc, strict=True)]
    print(f"scenario {args.scenario}, profile {args.profile}, {len(states)} frames, {args.repeats} repeats")
    print(f"encounter (thread CPU):          {_fmt(enc, ' s')}")
    print(f"statistical sensor (thread CPU): {_fmt(sen, ' ms', 1000.0)}  = {_fmt(sen, ' us/frame', 1e6 / len(states))}")
    print(f"sensor / encounter:              {_fmt(fractions, ' %', 100.0)}  goal < {100 * GOAL_FRACTION:.0f} %")
    for bg in ("blue_sky", "clutter"):
        full = [pipeline_ms((1080, 1920), 5, bg) for _ in range(max(1, args.repeats // 2))]
        win = [pipeline_ms((256, 256), 50, bg) for _ in range(args.repeats)]
        print(f"image pipeline, {bg:8s}: full frame {_fmt(full, ' ms')}, window 256 px {_fmt(win, ' ms')} per frame")


if __name__ == "__main__":
    main()
