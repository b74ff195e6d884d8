"""What happened when in an encounter log, for the viewers' timelines: detection, track, avoidance, closest approach."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from study.encounter.metrics import first_detection_s

NO_TRACK = ("OFF", "IDLE", "DONE")


@dataclass(frozen=True)
class Event:
    t_s: float
    kind: str  # "detection" | "track" | "avoid" | "lost" | "cpa"
    text: str


def avoidance_intervals(log) -> list[tuple[int, int]]:
    """``[(first, last), ...]`` frame indices of each stretch in which the SAA flew its own rates."""
    active = np.asarray(log.saa_active, dtype=bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[False], active, [False]]).astype(int)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def encounter_events(result) -> list[Event]:
    """The events of an ``EncounterResult`` in time order."""
    log = result.log
    t = np.asarray(log.t_s, dtype=float)
    events = []
    t_seen = first_detection_s(log)
    if math.isfinite(t_seen):
        k = int(np.argmin(np.abs(t - t_seen)))
        rng = float(np.linalg.norm(np.subtract(log.intruder_position_ned_m[k], log.host_position_ned_m[k])))
        events.append(Event(float(t[k]), "detection", f"first detection of the intruder at {rng:.0f} m"))
    modes = list(log.mode)  # saa_core.supervisor.Mode names; "OFF" with the SAA off
    for k in range(1, len(modes)):
        if modes[k - 1] in NO_TRACK and modes[k] not in NO_TRACK:
            events.append(Event(float(t[k]), "track", "intruder tracked"))
        if modes[k] == "DONE":
            events.append(Event(float(t[k]), "lost", "intruder lost (track ended)"))
    for a, b in avoidance_intervals(log):
        events.append(Event(float(t[a]), "avoid", "SAA avoids"))
        events.append(Event(float(t[b]), "avoid", "SAA avoidance ends"))
    t_min, d_min = result.metrics.get("t_min_s"), result.metrics.get("min_separation_m")
    if t_min is not None and d_min is not None and math.isfinite(t_min):
        events.append(Event(float(t_min), "cpa", f"closest approach {d_min:.1f} m ({result.outcome.value})"))
    return sorted(events, key=lambda e: e.t_s)
