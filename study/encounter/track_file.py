"""Track and encounter-set files (CSV or Parquet by extension; format in docs/encounter-model.md), and an importer
for MIT LL's trajectory CSV.

One long table, one row per track sample; SI units in every column name. Track columns (``TRACK_COLUMNS``):
``encounter_id, time_s, north_m, east_m, altitude_m`` (local NED origin, altitude up above flat ground) plus the
optional ``airspeed_m_s, heading_rad, vertical_rate_m_s, turn_rate_rad_s``. An encounter set adds, repeated on each
row of its intruder track, the design columns of ``ENCOUNTER_COLUMNS`` (host at the origin flying north).
"""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd

from study.airspace.pairing import Encounter
from study.airspace.uncor import Track
from study.errors import SAAStudyError
from study.units import FPM_M_S, FT_M, KT_M_S
from study.world.flight.geodesy import GeodeticOrigin, LocalFrame

TRACK_COLUMNS = ("encounter_id", "time_s", "north_m", "east_m", "altitude_m")
OPTIONAL_TRACK_COLUMNS = ("airspeed_m_s", "heading_rad", "vertical_rate_m_s", "turn_rate_rad_s")
ENCOUNTER_COLUMNS = tuple(f.name for f in fields(Encounter) if f.name != "intruder")


class TrackFileError(SAAStudyError):
    """A track file that cannot be read as documented (names the file and the column)."""


def _read_table(path: Path) -> pd.DataFrame:
    try:
        if path.suffix.lower() == ".parquet":
            return pd.read_parquet(path)
        if path.suffix.lower() == ".csv":
            return pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise TrackFileError(f"{path}: cannot read ({exc})") from None
    raise TrackFileError(f"{path}: unknown extension {path.suffix!r} (allowed: .csv, .parquet)")


def _write_table(df: pd.DataFrame, path: Path) -> None:
    if path.suffix.lower() == ".parquet":
        df.to_parquet(path, index=False)
    elif path.suffix.lower() == ".csv":
        df.to_csv(path, index=False, float_format="%.6f")
    else:
        raise TrackFileError(f"{path}: unknown extension {path.suffix!r} (allowed: .csv, .parquet)")


def track_frame(track: Track, encounter_id: int = 0) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "encounter_id": encounter_id,
            "time_s": track.t_s,
            "north_m": track.position_ned_m[:, 0],
            "east_m": track.position_ned_m[:, 1],
            "altitude_m": -track.position_ned_m[:, 2],
            "airspeed_m_s": track.airspeed_m_s,
            "heading_rad": track.heading_rad,
            "vertical_rate_m_s": track.vertical_rate_m_s,
            "turn_rate_rad_s": track.turn_rate_rad_s,
        }
    )


def write_encounters(encounters: list[Encounter], path: str | Path, ids: list[int] | None = None) -> Path:
    """One file: every encounter's design columns on each row of its intruder track; ``ids`` the encounters'
    ``encounter_id`` (default 0, 1, 2, ...)."""
    path = Path(path)
    ids = list(range(len(encounters))) if ids is None else [int(i) for i in ids]
    frames = []
    for i, enc in zip(ids, encounters, strict=True):
        df = track_frame(enc.intruder, i)
        for name in ENCOUNTER_COLUMNS:
            df[name] = getattr(enc, name)
        frames.append(df)
    _write_table(pd.concat(frames, ignore_index=True), path)
    return path


def _check_columns(path: Path, df: pd.DataFrame, needed) -> None:
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise TrackFileError(f"{path}: missing column(s) {', '.join(missing)} (needed: {', '.join(needed)})")
    for c in needed:
        if not np.all(np.isfinite(pd.to_numeric(df[c], errors="coerce"))):
            raise TrackFileError(f"{path}: column {c}: every value must be a finite number")


def _track_from(path: Path, g: pd.DataFrame) -> Track:
    g = g.sort_values("time_s")
    t = g["time_s"].to_numpy(float)
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise TrackFileError(f"{path}: column time_s: need >= 2 samples per track, strictly increasing")
    pos = np.column_stack([g["north_m"], g["east_m"], -g["altitude_m"]]).astype(float)
    step = np.diff(pos, axis=0) / np.diff(t)[:, None]
    step = np.vstack([step, step[-1:]])

    def col(name, default):
        return g[name].to_numpy(float) if name in g.columns else default

    heading = col("heading_rad", np.arctan2(step[:, 1], step[:, 0]))
    return Track(
        t_s=t,
        position_ned_m=pos,
        airspeed_m_s=col("airspeed_m_s", np.linalg.norm(step, axis=1)),
        heading_rad=heading,
        vertical_rate_m_s=col("vertical_rate_m_s", -step[:, 2]),
        turn_rate_rad_s=col("turn_rate_rad_s", np.append(np.diff(np.unwrap(heading)) / np.diff(t), 0.0)),
        acceleration_m_s2=np.zeros_like(t),
    )


def read_tracks(path: str | Path) -> dict[int, Track]:
    path = Path(path)
    df = _read_table(path)
    _check_columns(path, df, TRACK_COLUMNS)
    return {int(k): _track_from(path, g) for k, g in df.groupby("encounter_id")}


def read_encounters(path: str | Path, with_ids: bool = False) -> list[Encounter] | list[tuple[int, Encounter]]:
    """The encounters of an encounter-set file in ``encounter_id`` order (with ``with_ids``: ``(id, encounter)``)."""
    path = Path(path)
    df = _read_table(path)
    _check_columns(path, df, TRACK_COLUMNS + ENCOUNTER_COLUMNS)
    out = []
    for key, g in df.groupby("encounter_id", sort=True):
        design = {name: float(g[name].iloc[0]) for name in ENCOUNTER_COLUMNS}
        enc = Encounter(**design, intruder=_track_from(path, g))
        out.append((int(key), enc) if with_ids else enc)
    return out


# --- MIT LL trajectory CSV ---
MITLL_ALIASES = {  # our name: accepted MIT LL headers (case-insensitive), in preference order
    "time_s": ("time", "time_s", "t_s"),
    "lat_deg": ("lat", "lat_deg", "latitude_deg"),
    "lon_deg": ("lon", "lon_deg", "longitude_deg"),
    "altitude_ft": ("alt_agl_ft", "alt_ft", "altitude_ft", "alt_msl_ft"),
    "speed_kt": ("speed_kts", "speed_kt", "speed_ktas"),
    "vertical_rate_fpm": ("dh_fpm", "vertical_rate_fpm", "dh_ft_min"),
}


def read_mitll_trajectory(path: str | Path, origin: GeodeticOrigin | None = None) -> dict[int, Track]:
    """MIT LL trajectory CSV (time s, lat/lon deg, altitude ft, speed kt, vertical rate ft/min; optional ID and
    heading_deg) -> tracks in the local NED frame of ``origin`` (default: the first sample's lat/lon)."""
    path = Path(path)
    df = _read_table(path)
    lower = {c.lower(): c for c in df.columns}
    cols = {}
    for ours, names in MITLL_ALIASES.items():
        found = next((lower[n] for n in names if n in lower), None)
        if found is None:
            raise TrackFileError(f"{path}: no column for {ours} (accepted: {', '.join(names)})")
        cols[ours] = found
        if not np.all(np.isfinite(pd.to_numeric(df[found], errors="coerce"))):
            raise TrackFileError(f"{path}: column {found}: every value must be a finite number")
    ids = df[lower["id"]] if "id" in lower else pd.Series(0, index=df.index)
    if origin is None:
        origin = GeodeticOrigin(
            lat_rad=math.radians(float(df[cols["lat_deg"]].iloc[0])),
            lon_rad=math.radians(float(df[cols["lon_deg"]].iloc[0])),
            height_m=0.0,
        )
    frame = LocalFrame(origin)
    tracks = {}
    for key, g in df.groupby(ids):
        g = g.sort_values(cols["time_s"])
        ne = np.array(
            [
                frame.ned_from_geodetic(math.radians(la), math.radians(lo), origin.height_m)[:2]
                for la, lo in zip(g[cols["lat_deg"]], g[cols["lon_deg"]], strict=True)
            ]
        )
        table = pd.DataFrame(
            {
                "time_s": g[cols["time_s"]].to_numpy(float),
                "north_m": ne[:, 0],
                "east_m": ne[:, 1],
                "altitude_m": g[cols["altitude_ft"]].to_numpy(float) * FT_M,
                "airspeed_m_s": g[cols["speed_kt"]].to_numpy(float) * KT_M_S,
                "vertical_rate_m_s": g[cols["vertical_rate_fpm"]].to_numpy(float) * FPM_M_S,
            }
        )
        if "heading_deg" in lower:
            table["heading_rad"] = np.radians(g[lower["heading_deg"]].to_numpy(float))
        tracks[int(key)] = _track_from(path, table)
    return tracks
