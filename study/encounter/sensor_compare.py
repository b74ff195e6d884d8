"""Image-level against statistical camera on the same encounters: detection range and NMAC outcome.

``compare`` samples head-on-sector encounters (same-class small-UAV intruder; the stress study's geometry ranges:
closest approach 40-55 s ahead, miss within +-80 m horizontally and +-15 m vertically, relative heading within
+-40 deg of head-on, intruder 18-24 m/s), and flies each twice on the same seed: with the profile's statistical
detector, and with the image pipeline in the loop (``SensorParams.pipeline = "image"``). Per encounter: range at the
first delivered true detection, minimum separation, NMAC.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from study.encounter.engine import run_encounter
from study.encounter.scenario import Scenario
from study.world.flight.vehicle import AircraftInit


@dataclass(frozen=True)
class Pair:
    seed: int
    detection_range_m: dict  # pipeline -> range at the first true detection (nan: never)
    min_separation_m: dict
    nmac: dict
    cpu_s: dict


def sample_encounter(base: Scenario, rng: np.random.Generator) -> Scenario:
    t_cpa = rng.uniform(40.0, 55.0)
    miss_h, miss_v = rng.uniform(-80.0, 80.0), rng.uniform(-15.0, 15.0)
    rel_heading = math.pi + rng.uniform(-math.radians(40.0), math.radians(40.0))
    speed = rng.uniform(18.0, 24.0)
    host = base.host
    host_at_cpa = np.asarray(host.position_ned_m) + host.velocity_ned_m_s() * t_cpa
    heading = host.heading_rad + rel_heading
    velocity = speed * np.array([math.cos(heading), math.sin(heading), 0.0])
    lateral = np.array([-math.sin(heading), math.cos(heading), 0.0])
    start = host_at_cpa + miss_h * lateral + np.array([0.0, 0.0, -miss_v]) - velocity * t_cpa
    intruder = AircraftInit(base.intruder.aircraft, tuple(float(x) for x in start), float(heading), 0.0, float(speed))
    return dataclasses.replace(base, intruder=intruder, duration_s=float(t_cpa + 15.0))


def first_detection_range_m(result) -> float:
    log = result.log
    hit = np.flatnonzero(np.isfinite(log.detection_px[:, 0]) & ~log.detection_false)
    if not hit.size:
        return math.nan
    k = hit[0]
    return float(np.linalg.norm(log.intruder_position_ned_m[k] - log.host_position_ned_m[k]))


def compare(base: Scenario, n: int, seed: int, progress=lambda message, pair: None) -> list[Pair]:
    """``progress(message, pair)`` after each encounter (statistical then image-level flight)."""
    rng = np.random.default_rng(seed)
    pairs = []
    for i in range(n):
        scenario = sample_encounter(base, rng)
        run_seed = seed * 1000 + i
        det, sep, nmac, cpu = {}, {}, {}, {}
        for pipeline in ("statistical", "image"):
            sc = dataclasses.replace(scenario, sensor=dataclasses.replace(scenario.sensor, pipeline=pipeline))
            t0 = time.thread_time()
            result = run_encounter(sc, saa_enabled=True, seed=run_seed)
            cpu[pipeline] = time.thread_time() - t0
            det[pipeline] = first_detection_range_m(result)
            sep[pipeline] = float(result.metrics["min_separation_m"])
            nmac[pipeline] = bool(result.metrics["nmac"])
        pairs.append(Pair(run_seed, det, sep, nmac, cpu))
        progress(
            f"{i + 1}/{n}: detection {det['statistical']:.0f} / {det['image']:.0f} m, "
            f"separation {sep['statistical']:.0f} / {sep['image']:.0f} m, "
            f"NMAC {nmac['statistical']} / {nmac['image']}",
            pairs[-1],
        )
    return pairs


def summary(pairs: list[Pair]) -> str:
    lines = [f"{len(pairs)} encounters, statistical vs image pipeline (same geometry and seed)"]
    for pipeline in ("statistical", "image"):
        d = np.array([p.detection_range_m[pipeline] for p in pairs])
        s = np.array([p.min_separation_m[pipeline] for p in pairs])
        nm = sum(p.nmac[pipeline] for p in pairs)
        c = np.array([p.cpu_s[pipeline] for p in pairs])
        lines.append(
            f"{pipeline:>12}: detected {np.isfinite(d).sum()}/{len(d)}, first-detection range median "
            f"{np.nanmedian(d):.0f} m (quartiles {np.nanpercentile(d, 25):.0f}-{np.nanpercentile(d, 75):.0f}), "
            f"min separation median {np.median(s):.0f} m, NMAC {nm}, CPU {np.mean(c):.1f} s/encounter"
        )
    agree = sum(p.nmac["statistical"] == p.nmac["image"] for p in pairs)
    lines.append(f"NMAC outcome agrees on {agree}/{len(pairs)} encounters")
    return "\n".join(lines)
