"""Tacview ACMI 2.1 text (https://www.tacview.net/documentation/acmi/): both aircraft, the SAA's avoidance, events.

Objects: ``1`` the host (with the SAA as flown), ``2`` the intruder, ``3`` the host of the unequipped twin run when
one is given; each an ``Air+FixedWing`` with its aircraft model as ``Name`` and its role as ``CallSign``, at every
logged frame ``T = longitude | latitude | altitude MSL (m) | roll | pitch | yaw (deg)``, longitude and latitude
relative to the scenario's origin (``ReferenceLongitude``, ``ReferenceLatitude``). While the SAA avoids, a marker
object (``Navaid+Static+Waypoint``, "SAA avoiding") rides with the host, one per avoidance; the first detection,
the track, each avoidance's start and end and the closest approach are ``Bookmark`` events.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from study.encounter.exports.events import avoidance_intervals, encounter_events
from study.encounter.exports.geodetic import GeodeticTrack, geodetic_tracks
from study.outputs import atomic_path

# The simulation has no date; Tacview needs one. A fixed epoch keeps the files reproducible.
REFERENCE_TIME = "2026-01-01T00:00:00Z"
HOST, INTRUDER, UNEQUIPPED_HOST = "1", "2", "3"
MARKER_BASE = 0xA0  # object ids a0, a1, ...: one marker per avoidance


def _text(s: str) -> str:
    return s.replace(",", "\\,")  # a comma ends a property in ACMI


def _t(track: GeodeticTrack, k: int, ref_lon: float, ref_lat: float, attitude: bool = True) -> str:
    lon, lat = track.longitude_deg[k] - ref_lon, track.latitude_deg[k] - ref_lat
    where = f"{lon:.9f}|{lat:.9f}|{track.altitude_msl_m[k]:.3f}"
    if not attitude:
        return where
    roll, pitch, yaw = (math.degrees(a) for a in track.euler_rad[k])
    return f"{where}|{roll:.3f}|{pitch:.3f}|{round(yaw, 3) % 360.0:.3f}"


def acmi_text(result, unequipped=None) -> str:
    """The ACMI text of an ``EncounterResult`` (and the host of its unequipped twin, if given)."""
    sc = result.scenario
    ref_lon, ref_lat = sc.origin_lon_deg, sc.origin_lat_deg
    tracks = geodetic_tracks(result)
    objects = [(HOST, tracks["host"], sc.host.aircraft, "host (SAA on)" if result.saa_enabled else "host", "Blue")]
    objects.append((INTRUDER, tracks["intruder"], sc.intruder.aircraft, "intruder", "Red"))
    if unequipped is not None:
        objects.append(
            (UNEQUIPPED_HOST, geodetic_tracks(unequipped)["host"], sc.host.aircraft, "host (SAA off)", "Grey")
        )
    lines = [
        "FileType=text/acmi/tacview",
        "FileVersion=2.1",
        f"0,ReferenceTime={REFERENCE_TIME}",
        f"0,ReferenceLongitude={ref_lon:.9f},ReferenceLatitude={ref_lat:.9f}",
        f"0,Title={_text(sc.name)},DataSource=saa-envelope,Author=saa-envelope",
        f"0,Comments={_text(f'{sc.dynamics} dynamics; outcome {result.outcome.value}')}",
    ]
    markers = {a: (f"{MARKER_BASE + j:x}", b) for j, (a, b) in enumerate(avoidance_intervals(result.log))}
    open_marker: tuple[str, int] | None = None
    events = iter(encounter_events(result))
    pending = next(events, None)
    host = tracks["host"]
    for k, t in enumerate(host.t_s):
        lines.append(f"#{t:.3f}")
        for oid, track, model, role, color in objects:
            if k >= len(track.t_s) or not np.isfinite(track.latitude_deg[k]):
                continue
            first = f",Type=Air+FixedWing,Name={_text(model)},CallSign={_text(role)},Color={color}" if k == 0 else ""
            lines.append(f"{oid},T={_t(track, k, ref_lon, ref_lat)}{first}")
        if k in markers:
            open_marker = markers[k]
            lines.append(f"{open_marker[0]},Type=Navaid+Static+Waypoint,Name=SAA avoiding,Color=Orange")
        if open_marker is not None:
            lines.append(f"{open_marker[0]},T={_t(host, k, ref_lon, ref_lat, attitude=False)}")
            if k == open_marker[1]:
                lines.append(f"-{open_marker[0]}")
                open_marker = None
        while pending is not None and pending.t_s <= t + 1e-9:
            lines.append(f"0,Event=Bookmark|{HOST}|{_text(pending.text)}")
            pending = next(events, None)
    return "\n".join(lines) + "\n"


def write_acmi(result, path: str | Path, unequipped=None) -> Path:
    """Write ``acmi_text`` to ``path`` (whole or not at all)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(acmi_text(result, unequipped), encoding="utf-8")
    return path
