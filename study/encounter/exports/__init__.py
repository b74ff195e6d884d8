"""Exports of one flown encounter in the formats the field's viewers and tools read, from its log record.

    ``acmi``  Tacview ACMI 2.1 text: both aircraft (position, attitude, type, name), a marker while the SAA
              avoids, the detection and avoidance events (``write_acmi``);
    ``kml``   Google Earth: both tracks, the closest approach (``write_kml``, with simplekml);
    ``daa``   NASA DAIDALUS traffic file: ``NAME lat lon alt trk gs vs time`` (``write_daa``);
    ``geodetic``  latitude, longitude and altitude MSL of both aircraft, also the time series' columns.

Every writer takes an ``EncounterResult`` (``study.encounter.engine``) and a path, and writes the file whole
(``study.outputs.atomic_path``); the caller checks the path first (``study.outputs.check_output``).
"""

from pathlib import Path

from study.encounter.exports.acmi import write_acmi
from study.encounter.exports.daa import write_daa
from study.encounter.exports.geodetic import geodetic_columns, geodetic_tracks
from study.encounter.exports.kml import write_kml

__all__ = ["geodetic_columns", "geodetic_tracks", "write_acmi", "write_daa", "write_exports", "write_kml"]


def write_exports(equipped, unequipped, *, acmi=None, kml=None, daa=None, daa_equipped=None) -> list[Path]:
    """Write the files asked for from an encounter flown with the SAA (``equipped``) and without
    (``unequipped``); either may be None. ACMI and KML show the equipped flight with the unequipped host beside it
    (or the unequipped flight alone); ``daa`` is the unequipped flight, ``daa_equipped`` the equipped one."""
    main = equipped if equipped is not None else unequipped
    twin = unequipped if equipped is not None else None
    written = []
    if acmi:
        written.append(write_acmi(main, acmi, unequipped=twin))
    if kml:
        written.append(write_kml(main, kml, unequipped=twin))
    for path, result, what in ((daa, unequipped, "unequipped"), (daa_equipped, equipped, "equipped")):
        if path and result is None:
            raise ValueError(f"{path}: no {what} flight of this encounter to write as .daa")
        if path:
            written.append(write_daa(result, path))
    return written
