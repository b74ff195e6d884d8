"""Google Earth KML (with simplekml): both tracks at their altitudes MSL, the closest approach, the avoidance.

Folders: the host's track (blue; the part flown while the SAA avoided drawn again in orange), the intruder's
track (red), the unequipped twin's host track (grey) when given, and the closest approach: a placemark at each
aircraft's position at the time of minimum separation and the line between them, named with the distance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import simplekml

from study.encounter.exports.events import avoidance_intervals
from study.encounter.exports.geodetic import GeodeticTrack, geodetic_tracks
from study.outputs import atomic_path

COLORS = {"host": simplekml.Color.blue, "intruder": simplekml.Color.red, "off": simplekml.Color.gray}


def _coords(track: GeodeticTrack, first: int = 0, last: int | None = None) -> list[tuple[float, float, float]]:
    sl = slice(first, None if last is None else last + 1)
    lon, lat, alt = track.longitude_deg[sl], track.latitude_deg[sl], track.altitude_msl_m[sl]
    keep = np.isfinite(lon) & np.isfinite(lat) & np.isfinite(alt)
    return [(float(x), float(y), float(z)) for x, y, z in zip(lon[keep], lat[keep], alt[keep], strict=True)]


def _line(folder, name: str, coords, color: str, width: float = 3.0):
    line = folder.newlinestring(name=name, coords=coords, altitudemode=simplekml.AltitudeMode.absolute)
    line.style.linestyle.color, line.style.linestyle.width = color, width
    return line


def _closest_approach(doc, result, tracks: dict[str, GeodeticTrack]) -> None:
    t_min, d_min = result.metrics.get("t_min_s"), result.metrics.get("min_separation_m")
    if t_min is None or not np.isfinite(t_min):
        return
    k = int(np.argmin(np.abs(tracks["host"].t_s - t_min)))
    folder = doc.newfolder(name=f"closest approach {d_min:.1f} m at {t_min:.1f} s")
    ends = []
    for role, track in tracks.items():
        (point,) = _coords(track, k, k)
        ends.append(point)
        mark = folder.newpoint(name=f"{role} at CPA", coords=[point], altitudemode=simplekml.AltitudeMode.absolute)
        mark.description = f"t = {track.t_s[k]:.1f} s; minimum separation {d_min:.1f} m ({result.outcome.value})"
    _line(folder, f"separation {d_min:.1f} m", ends, simplekml.Color.yellow, 2.0)


def kml_document(result, unequipped=None) -> simplekml.Kml:
    """The KML of an ``EncounterResult`` (and the host track of its unequipped twin, if given)."""
    tracks = geodetic_tracks(result)
    kml = simplekml.Kml(name=result.scenario.name)
    for role, track in tracks.items():
        folder = kml.newfolder(name=f"{role} ({getattr(result.scenario, role).aircraft})")
        _line(folder, f"{role} track", _coords(track), COLORS[role])
        if role == "host":
            for j, (a, b) in enumerate(avoidance_intervals(result.log)):
                name = f"SAA avoiding {track.t_s[a]:.1f}-{track.t_s[b]:.1f} s"
                _line(
                    folder, name if j == 0 else f"{name} (#{j + 1})", _coords(track, a, b), simplekml.Color.orange, 5.0
                )
    if unequipped is not None:
        folder = kml.newfolder(name="host, SAA off")
        _line(folder, "host track (SAA off)", _coords(geodetic_tracks(unequipped)["host"]), COLORS["off"])
    _closest_approach(kml, result, tracks)
    return kml


def write_kml(result, path: str | Path, unequipped=None) -> Path:
    """Write ``kml_document`` to ``path`` (whole or not at all)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(kml_document(result, unequipped).kml(), encoding="utf-8")
    return path
