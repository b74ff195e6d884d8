"""NASA DAIDALUS traffic files (``.daa``): the encounter as DAIDALUS's file walker reads it.

The format of DAIDALUS's own scenarios (github.com/nasa/daidalus, ``Scenarios/*.daa``): a header line of column
names, a line of their units, then one comma-separated row per aircraft per time, the ownship first at each time:

    NAME lat lon alt trk gs vs time
    [none] [deg] [deg] [ft] [deg] [knot] [fpm] [s]
    host, 47.000000000, 8.000000000, 984.252, 0.000, 38.877, 0.000, 0.000

``alt`` is the altitude MSL, ``trk`` the ground track (deg clockwise from true north, 0-360), ``gs`` the ground
speed, ``vs`` the vertical speed (up +); the velocities are the logged positions' central differences
(``geodetic.ground_velocity_ned_m_s``). Every logged frame is a time of the file.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from study.encounter.exports.geodetic import geodetic_tracks, ground_velocity_ned_m_s
from study.outputs import atomic_path

HEADER = "NAME lat lon alt trk gs vs time"
UNITS = "[none] [deg] [deg] [ft] [deg] [knot] [fpm] [s]"
FT_M = 0.3048  # international foot
KNOT_M_S = 1852.0 / 3600.0
FPM_M_S = FT_M / 60.0


def daa_rows(result, names=("host", "intruder")) -> list[str]:
    """The data rows of an ``EncounterResult``: the host (ownship) then the intruder at every frame."""
    tracks = geodetic_tracks(result)
    columns = []
    for role, name in zip(("host", "intruder"), names, strict=True):
        tr = tracks[role]
        v = ground_velocity_ned_m_s(tr.t_s, tr.position_ned_m)
        trk = np.degrees(np.arctan2(v[:, 1], v[:, 0])) % 360.0
        gs, vs = np.hypot(v[:, 0], v[:, 1]) / KNOT_M_S, -v[:, 2] / FPM_M_S
        columns.append((name, tr, trk, gs, vs))
    rows = []
    for k, t in enumerate(tracks["host"].t_s):
        for name, tr, trk, gs, vs in columns:
            if not math.isfinite(tr.latitude_deg[k]):
                continue
            rows.append(
                f"{name}, {tr.latitude_deg[k]:.9f}, {tr.longitude_deg[k]:.9f}, {tr.altitude_msl_m[k] / FT_M:.3f}, "
                f"{trk[k]:.3f}, {gs[k]:.4f}, {vs[k]:.3f}, {t:.3f}"
            )
    return rows


def write_daa(result, path: str | Path) -> Path:
    """Write the ``.daa`` file of an ``EncounterResult`` to ``path`` (whole or not at all)."""
    path = Path(path)
    names = ("host" if not result.saa_enabled else "host_saa", "intruder")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join([HEADER, UNITS, *daa_rows(result, names)]) + "\n", encoding="utf-8")
    return path
