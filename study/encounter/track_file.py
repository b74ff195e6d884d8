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


# The schema of every column (SI; ``None``: no bound): an encounter table is refused, one line naming the file, the
# column and the first bad row, for anything else. Ranges are wide (to catch unit slips and damage, not to judge).
MAX_SPEED_M_S = 350.0  # between two samples: beyond any GA aircraft (a jump in a track is a damaged file)
MAX_CLIMB_M_S = 100.0
SCHEMA = {
    "encounter_id": (0, 2**53),
    "time_s": (0.0, 1e6),
    "north_m": (-1e7, 1e7),
    "east_m": (-1e7, 1e7),
    "altitude_m": (-500.0, 30_000.0),
    "airspeed_m_s": (0.0, MAX_SPEED_M_S),
    "heading_rad": (-1e4, 1e4),  # unwrapped along a turning track
    "vertical_rate_m_s": (-MAX_CLIMB_M_S, MAX_CLIMB_M_S),
    "turn_rate_rad_s": (-2.0, 2.0),
    "tca_s": (0.0, 1e6),
    "hmd_m": (-1e6, 1e6),  # signed: > 0 intruder to the right of the relative velocity
    "vmd_m": (-30_000.0, 30_000.0),
    "relative_heading_rad": (-2 * math.pi, 2 * math.pi),
    "weight": (0.0, math.inf),  # > 0: an importance weight of zero or less is no encounter
    "flux_weight_m_s": (0.0, math.inf),
    "host_speed_m_s": (1.0, 150.0),
    "host_altitude_m": (0.0, 30_000.0),
}
POSITIVE = ("weight", "flux_weight_m_s")
GEOMETRY_TOLERANCE_M = 1.0  # the design's miss distances against the track at tca_s (a CSV keeps 1e-6 m)


def _bad(path: Path, col: str, df: pd.DataFrame, good: np.ndarray, allowed: str) -> TrackFileError:
    row = int(np.flatnonzero(~good)[0])
    value = df[col].iloc[row]
    value = value.item() if hasattr(value, "item") else value  # 0.5, not np.float64(0.5)
    return TrackFileError(f"{path}: column {col}, row {row + 2}: {value!r}; allowed {allowed}")


def _check_columns(path: Path, df: pd.DataFrame, needed) -> None:
    """Every needed and every present optional column: a number, finite, inside ``SCHEMA``; ids integers."""
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise TrackFileError(f"{path}: missing column(s) {', '.join(missing)} (needed: {', '.join(needed)})")
    if df.empty:
        raise TrackFileError(f"{path}: no rows (a header only)")
    for c in (*needed, *(c for c in OPTIONAL_TRACK_COLUMNS if c in df.columns)):
        x = pd.to_numeric(df[c], errors="coerce").to_numpy(float)
        lo, hi = SCHEMA[c]
        good = np.isfinite(x) & (x > lo if c in POSITIVE else x >= lo) & (x <= hi)
        if c == "encounter_id":
            good &= x == np.round(x)
        if not good.all():
            kind = "an integer" if c == "encounter_id" else "a finite number"
            raise _bad(path, c, df, good, f"{kind} {'>' if c in POSITIVE else '>='} {lo:g} and <= {hi:g}")


def _check_order(path: Path, key, t: np.ndarray) -> None:
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise TrackFileError(
            f"{path}: column time_s: need >= 2 samples per track, strictly increasing in file order (encounter {key})"
        )


def _track_from(path: Path, g: pd.DataFrame, key=0) -> Track:
    t = g["time_s"].to_numpy(float)
    _check_order(path, key, t)
    pos = np.column_stack([g["north_m"], g["east_m"], -g["altitude_m"]]).astype(float)
    step = np.diff(pos, axis=0) / np.diff(t)[:, None]
    speed = np.linalg.norm(step, axis=1)
    if np.any(speed > MAX_SPEED_M_S) or np.any(np.abs(step[:, 2]) > MAX_CLIMB_M_S):
        k = int(np.flatnonzero((speed > MAX_SPEED_M_S) | (np.abs(step[:, 2]) > MAX_CLIMB_M_S))[0])
        raise TrackFileError(
            f"{path}: encounter {key}, time_s {t[k]:g} -> {t[k + 1]:g}: a jump of {speed[k]:.0f} m/s "
            f"({-step[k, 2]:.0f} m/s vertically); allowed <= {MAX_SPEED_M_S:g} m/s, <= {MAX_CLIMB_M_S:g} m/s climb"
        )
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


def _groups(df: pd.DataFrame):
    """``(id, rows)`` per encounter in id order; every row of one id must be together (a second run of an id
    would be another encounter merged into the first)."""
    ids = df["encounter_id"].to_numpy(float)
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    if len(starts) != len(np.unique(ids)):
        return None
    return [(int(k), g) for k, g in df.groupby(ids.astype(np.int64), sort=True)]


def read_tracks(path: str | Path) -> dict[int, Track]:
    path = Path(path)
    df = _read_table(path)
    _check_columns(path, df, TRACK_COLUMNS)
    groups = _groups(df)
    if groups is None:
        raise TrackFileError(f"{path}: column encounter_id: the rows of one encounter must be together")
    return {k: _track_from(path, g, k) for k, g in groups}


def _design(path: Path, key: int, g: pd.DataFrame, track: Track) -> dict[str, float]:
    """The encounter's design columns: one value per encounter, and its miss distances those of the track."""
    design = {}
    for name in ENCOUNTER_COLUMNS:
        values = g[name].to_numpy(float)
        if np.any(values != values[0]):
            raise TrackFileError(f"{path}: column {name}, encounter {key}: differs between its rows (one value each)")
        design[name] = float(values[0])
    t, p = track.t_s, track.position_ned_m
    if not t[0] <= design["tca_s"] <= t[-1]:
        raise TrackFileError(
            f"{path}: column tca_s, encounter {key}: {design['tca_s']:g} s is outside its track ({t[0]:g}-{t[-1]:g} s)"
        )
    at = np.array([np.interp(design["tca_s"], t, p[:, j]) for j in range(3)])
    d = at - np.array([design["host_speed_m_s"] * design["tca_s"], 0.0, -design["host_altitude_m"]])
    for name, stated, actual in (
        ("hmd_m", abs(design["hmd_m"]), math.hypot(d[0], d[1])),
        ("vmd_m", design["vmd_m"], -d[2]),
    ):
        if abs(stated - actual) > GEOMETRY_TOLERANCE_M + 1e-6 * abs(actual):
            raise TrackFileError(
                f"{path}: column {name}, encounter {key}: {design[name]:g} m, but its track and the host pass "
                f"{actual:.1f} m apart at tca_s {design['tca_s']:g} s; allowed the track's geometry"
            )
    return design


def read_encounters(path: str | Path, with_ids: bool = False) -> list[Encounter] | list[tuple[int, Encounter]]:
    """The encounters of an encounter-set file in ``encounter_id`` order (with ``with_ids``: ``(id, encounter)``);
    every column checked against ``SCHEMA``, the design against its track."""
    path = Path(path)
    df = _read_table(path)
    _check_columns(path, df, TRACK_COLUMNS + ENCOUNTER_COLUMNS)
    groups = _groups(df)
    if groups is None:
        raise TrackFileError(f"{path}: column encounter_id: the rows of one encounter must be together")
    out = []
    for key, g in groups:
        track = _track_from(path, g, key)
        enc = Encounter(**_design(path, key, g, track), intruder=track)
        out.append((key, enc) if with_ids else enc)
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


MITLL_RANGES = {  # the importer's schema, in the file's units (wide: unit slips and damage, not judgement)
    "time_s": (0.0, 1e6),
    "lat_deg": (-90.0, 90.0),
    "lon_deg": (-180.0, 360.0),
    "altitude_ft": (-1_000.0, 100_000.0),
    "speed_kt": (0.0, MAX_SPEED_M_S / KT_M_S),
    "vertical_rate_fpm": (-MAX_CLIMB_M_S / FPM_M_S, MAX_CLIMB_M_S / FPM_M_S),
    "heading_deg": (-720.0, 720.0),
    "id": (0, 2**53),
}


def _mitll_columns(path: Path, df: pd.DataFrame) -> dict[str, str]:
    """Our name -> the file's column, every value checked against ``MITLL_RANGES``."""
    lower = {str(c).lower(): c for c in df.columns}
    cols = {}
    for ours, names in MITLL_ALIASES.items():
        found = next((lower[n] for n in names if n in lower), None)
        if found is None:
            raise TrackFileError(f"{path}: no column for {ours} (accepted: {', '.join(names)})")
        cols[ours] = found
    cols.update({name: lower[name] for name in ("heading_deg", "id") if name in lower})
    if df.empty:
        raise TrackFileError(f"{path}: no rows (a header only)")
    for ours, found in cols.items():
        x = pd.to_numeric(df[found], errors="coerce").to_numpy(float)
        lo, hi = MITLL_RANGES[ours]
        good = np.isfinite(x) & (x >= lo) & (x <= hi) & ((x == np.round(x)) if ours == "id" else True)
        if not good.all():
            kind = "an integer" if ours == "id" else "a finite number"
            raise _bad(path, found, df, good, f"{kind} in [{lo:g}, {hi:g}]")
    return cols


def read_mitll_trajectory(path: str | Path, origin: GeodeticOrigin | None = None) -> dict[int, Track]:
    """MIT LL trajectory CSV (time s, lat/lon deg, altitude ft, speed kt, vertical rate ft/min; optional ID and
    heading_deg) -> tracks in the local NED frame of ``origin`` (default: the first sample's lat/lon). Every value
    is checked (``MITLL_RANGES``), times must increase in file order and no step may exceed ``MAX_SPEED_M_S``."""
    path = Path(path)
    df = _read_table(path)
    cols = _mitll_columns(path, df)
    ids = pd.to_numeric(df[cols["id"]]) if "id" in cols else pd.Series(0, index=df.index)
    if origin is None:
        origin = GeodeticOrigin(
            lat_rad=math.radians(float(df[cols["lat_deg"]].iloc[0])),
            lon_rad=math.radians(float(df[cols["lon_deg"]].iloc[0])),
            height_m=0.0,
        )
    frame = LocalFrame(origin)
    groups = _groups(df.assign(encounter_id=ids.to_numpy(float)))
    if groups is None:
        raise TrackFileError(f"{path}: column {cols.get('id', 'ID')}: the rows of one aircraft must be together")
    tracks = {}
    for key, g in groups:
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
        if "heading_deg" in cols:
            table["heading_rad"] = np.radians(g[cols["heading_deg"]].to_numpy(float))
        tracks[key] = _track_from(path, table, key)
    return tracks
