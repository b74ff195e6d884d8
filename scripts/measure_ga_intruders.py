"""Measure the GA intruder models: level-flight trim envelope and track-following error on MIT LL tracks.

    python scripts/measure_ga_intruders.py [tracks_per_model] [seed] [model,model,...]

Prints the tables of aircraft/README.md ("GA intruders") and the GA_ENVELOPES of study/world/flight/track_follower.py.
Envelope: JSBSimAircraft.reset (full trim) at 300 m above sea-level ground (ISA) on a 2.5 m/s grid; a speed
counts if the trim succeeds with throttle, elevator and pitch trim inside their ranges. Tracking: 90 s tracks of
the fwse model (host layer, 984 ft), drawn until the model's selection span (envelope minus the selection
margins) holds them; errors after the first 10 s (capture).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from study.airspace.uncor import Conditioning, UncorrelatedModel
from study.errors import SAAStudyError
from study.world.flight.aircraft import JSBSimAircraft
from study.world.flight.track_follower import BOTTOM_MARGIN_M_S, GA_ENVELOPES, TOP_MARGIN_M_S, TimedTrack, fly_track
from study.world.flight.track_follower import SEA_LEVEL as ORIGIN

# the studies' origin (study/scenarios/*.toml): 47 N 8 E, sea-level ground
from study.world.flight.vehicle import AircraftInit


def envelope(model: str, altitude_m: float = 300.0) -> tuple[float, float]:
    ac = JSBSimAircraft(model, origin=ORIGIN)
    ok = []
    for v in np.arange(15.0, 140.01, 2.5):
        try:
            ac.reset(AircraftInit(model, (0.0, 0.0, -altitude_m), 0.0, 0.0, float(v)))
        except SAAStudyError:
            continue
        t = ac.trim
        if 0.0 <= t.throttle_norm <= 1.0 and abs(t.elevator_norm) <= 1.0 and abs(t.pitch_trim_norm) <= 1.0:
            ok.append(float(v))
    return (min(ok), max(ok)) if ok else (math.nan, math.nan)


def tracking(model: str, n: int, seed: int) -> dict[str, float]:
    uncor = UncorrelatedModel("fwse")
    rng = np.random.default_rng(seed)
    eh, ev, walls, turns, climbs, failed = [], [], [], [], [], []
    ac = JSBSimAircraft(model, origin=ORIGIN)
    got = tries = 0
    while got < n and tries < 5000:
        tries += 1
        tr = uncor.sample_track(rng, 90, Conditioning(altitude_ft=984.0))
        lo, hi = GA_ENVELOPES[model]
        if not (lo + BOTTOM_MARGIN_M_S <= tr.airspeed_m_s.min() and tr.airspeed_m_s.max() <= hi - TOP_MARGIN_M_S):
            continue
        track = TimedTrack(tr.t_s, tr.position_ned_m)
        t0 = time.perf_counter()
        try:
            t, p, _ = fly_track(track, model, aircraft=ac)
        except SAAStudyError as exc:
            failed.append(str(exc))
            got += 1
            continue
        walls.append(time.perf_counter() - t0)
        ref = np.array([track.position(x) for x in t])
        keep = t >= 10.0
        eh.append(np.hypot(*(p - ref)[keep, :2].T))
        ev.append(np.abs(p - ref)[keep, 2])
        turns.append(np.degrees(np.abs(tr.turn_rate_rad_s).max()))
        climbs.append(np.abs(tr.vertical_rate_m_s).max())
        got += 1
    h, v = np.concatenate(eh), np.concatenate(ev)
    return dict(
        n=got,
        failed=len(failed),
        h_rms=float(np.sqrt(np.mean(h**2))),
        h_p95=float(np.percentile(h, 95)),
        h_max=float(h.max()),
        v_rms=float(np.sqrt(np.mean(v**2))),
        v_p95=float(np.percentile(v, 95)),
        v_max=float(v.max()),
        turn_max=float(max(turns)),
        climb_max=float(max(climbs)),
        wall_s=float(np.mean(walls)),
    )


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    print(
        "| model | trim envelope, 300 m (m/s) | tracks | horizontal error rms / p95 / max (m) "
        "| vertical error rms / p95 / max (m) | diverged | max turn (deg/s) / climb (m/s) on the tracks "
        "| wall per 90 s flight |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    models = sys.argv[3].split(",") if len(sys.argv) > 3 else list(GA_ENVELOPES)
    for model in models:
        lo, hi = envelope(model)
        r = tracking(model, n, seed)
        print(
            f"| {model} | {lo:.1f} - {hi:.1f} | {r['n']} | {r['h_rms']:.1f} / {r['h_p95']:.1f} / {r['h_max']:.1f} "
            f"| {r['v_rms']:.1f} / {r['v_p95']:.1f} / {r['v_max']:.1f} | {r['failed']} "
            f"| {r['turn_max']:.1f} / {r['climb_max']:.1f} "
            f"| {r['wall_s']:.1f} s |",
            flush=True,
        )


if __name__ == "__main__":
    main()
