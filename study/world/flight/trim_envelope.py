"""The airspeeds each supported aircraft can be trimmed at in level flight, measured once with JSBSim and kept in
``aircraft/trim-envelopes.toml`` beside the models; the scenario and study loaders refuse speeds outside it.

Regenerate (after a model change) with ``python -m study.world.flight.trim_envelope --update``. The measurement: at
every
altitude of ``ALTITUDES_M``, place the aircraft, trim it (JSBSim's full trim, as ``JSBSimAircraft.reset``) and fly
``HOLD_S`` seconds holding the line, over a speed grid whose edges are refined to ``FINE_M_S``. The minimum speed
rises with altitude (a true airspeed), so an aircraft's allowed range is taken from the measured rows around its
altitude (their intersection).
"""

from __future__ import annotations

import argparse
import functools
import math
import tomllib

from study.errors import SAAStudyError
from study.world.flight.aircraft_registry import PROJECT_AIRCRAFT_DIR, SUPPORTED_AIRCRAFT, check_aircraft
from study.world.flight.geodesy import GeodeticOrigin
from study.world.flight.vehicle import AircraftInit

ENVELOPE_FILE = PROJECT_AIRCRAFT_DIR / "trim-envelopes.toml"
ALTITUDES_M = (30.0, 500.0, 1000.0, 2000.0, 3000.0, 4500.0, 6000.0)
COARSE_M_S = 2.5  # first pass over 5 .. 100 m/s
FINE_M_S = 0.5  # then each edge to this step
HOLD_S = 5.0


class TrimEnvelopeError(ValueError):
    """An airspeed the chosen aircraft cannot be trimmed at."""


def trims(model: str, airspeed_m_s: float, altitude_m: float) -> bool:
    """Whether ``model`` trims level at this speed and altitude and then holds its line for ``HOLD_S``."""
    # lazy: the loaders read this module's table without JSBSim (~35-100 ms of import; test_trust_inputs.py)
    from study.world.flight.aircraft import JSBSimAircraft

    origin = GeodeticOrigin(math.radians(47.0), math.radians(8.0), 0.0, 0.0)  # the loaders' default origin
    try:
        ac = JSBSimAircraft(model, origin=origin)  # a fresh model per point, as the engine flies
        ac.reset(AircraftInit(model, (0.0, 0.0, -altitude_m), 0.0, 0.0, airspeed_m_s))
        ac.hold_line(0.0, altitude_m, airspeed_m_s)
        ac.advance(HOLD_S)
    except (SAAStudyError, RuntimeError):
        return False
    return True


def measure(model: str, altitude_m: float) -> tuple[float, float]:
    """The trimmable speed interval at one altitude: the longest run of successes on the coarse grid, each edge
    then refined on the fine grid (``FINE_M_S``), so the envelope is exact to that step."""
    grid = [5.0 + COARSE_M_S * k for k in range(int(95.0 / COARSE_M_S) + 1)]
    ok = [trims(model, v, altitude_m) for v in grid]
    best, start = (0, 0), None
    for k, flag in enumerate([*ok, False]):
        if flag and start is None:
            start = k
        if not flag and start is not None:
            best, start = max(best, (k - start, start)), None
    if best[0] == 0:
        return math.nan, math.nan  # not trimmable at this altitude (the c172p's engine high up, for one)
    lo, hi = grid[best[1]], grid[best[1] + best[0] - 1]
    while lo - FINE_M_S >= 5.0 and trims(model, lo - FINE_M_S, altitude_m):
        lo -= FINE_M_S
    while trims(model, hi + FINE_M_S, altitude_m):
        hi += FINE_M_S
    return lo, hi


@functools.cache
def envelopes() -> dict[str, dict[str, tuple[float, ...]]]:
    """``{model: {"altitudes_m": (...), "min_airspeed_m_s": (...), "max_airspeed_m_s": (...)}}`` from the file."""
    data = tomllib.loads(ENVELOPE_FILE.read_text())
    return {name: {k: tuple(float(x) for x in v) for k, v in table.items()} for name, table in data["models"].items()}


def trimmable_range(model: str, altitude_lo_m: float, altitude_hi_m: float) -> tuple[float, float]:
    """The airspeeds ``model`` trims at everywhere in [altitude_lo, altitude_hi]: the intersection of the measured
    rows from the one at or below ``altitude_lo`` to the one at or above ``altitude_hi``."""
    env = envelopes()[model]
    alts = env["altitudes_m"]
    first = max([k for k, a in enumerate(alts) if a <= altitude_lo_m], default=0)
    last = min([k for k, a in enumerate(alts) if a >= altitude_hi_m], default=len(alts) - 1)
    rows = range(first, max(first, last) + 1)
    lows, highs = [env["min_airspeed_m_s"][k] for k in rows], [env["max_airspeed_m_s"][k] for k in rows]
    if any(math.isnan(x) for x in lows + highs):
        return math.nan, math.nan
    return max(lows), min(highs)


def check_trimmable(
    model: str,
    speeds_m_s: tuple[float, float],
    altitudes_m: tuple[float, float],
    where: str,
    field: str = "airspeed_m_s",
) -> None:
    """Raise ``TrimEnvelopeError`` (one line naming ``where``, the speeds and the allowed range) if any airspeed
    in ``speeds_m_s`` (low, high) is outside ``model``'s trim envelope at the altitudes (low, high)."""
    check_aircraft(model, f"{where} aircraft")
    if model not in envelopes():  # a supported model not yet measured (--update measures every one)
        return
    lo, hi = trimmable_range(model, *altitudes_m)
    low, high = speeds_m_s
    alt = f"{altitudes_m[0]:g}" if altitudes_m[0] == altitudes_m[1] else f"{altitudes_m[0]:g} .. {altitudes_m[1]:g}"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise TrimEnvelopeError(
            f"{where} altitude {alt} m: aircraft {model!r} trims level at no airspeed there "
            "(aircraft/trim-envelopes.toml); choose a lower altitude or another aircraft"
        )
    if not (math.isfinite(low) and math.isfinite(high)) or low < lo or high > hi:
        span = f"{low:g}" if low == high else f"{low:g} .. {high:g}"
        raise TrimEnvelopeError(
            f"{where} {field} = {span} m/s: aircraft {model!r} trims level at {alt} m only at {lo:g} .. "
            f"{hi:g} m/s (aircraft/trim-envelopes.toml); choose a speed in that range or another aircraft"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help=f"measure and rewrite {ENVELOPE_FILE.name}")
    args = parser.parse_args(argv)
    lines = [
        "# Level-flight trim envelope of every supported aircraft (study.world.flight.aircraft_registry), measured",
        "# with JSBSim by `python -m study.world.flight.trim_envelope --update`: at each altitude (above the loaders'",
        "# default origin, 47 N 8 E at sea level) an airspeed counts as trimmable if JSBSimAircraft.reset trims it",
        f"# (full trim) and the aircraft then holds its line for {HOLD_S:g} s; grid {COARSE_M_S:g} m/s over 5-100 m/s,",
        f"# edges refined to {FINE_M_S:g} m/s.",
        "# The scenario and study loaders refuse airspeeds outside the rows around the aircraft's altitude;",
        "# nan: trims at no airspeed at that altitude.",
        "",
    ]
    for name in SUPPORTED_AIRCRAFT:
        rows = [measure(name, h) for h in ALTITUDES_M]
        lines += [
            f"[models.{name}]",
            f"altitudes_m = {list(ALTITUDES_M)}",
            f"min_airspeed_m_s = {[lo for lo, _ in rows]}",
            f"max_airspeed_m_s = {[hi for _, hi in rows]}",
            "",
        ]
        print("\n".join(lines[-5:]), flush=True)
    if args.update:
        ENVELOPE_FILE.write_text("\n".join(lines))
        print(f"wrote {ENVELOPE_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
