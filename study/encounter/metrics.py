"""Encounter metrics from logged trajectories: separation, NMAC, well clear, avoidance timing, path deviation.

``Metrics`` is the one record of an encounter's results. Its fields say, in their metadata, how each is stored
(an SQL column of the study store, or only in its JSON) and how the encounter report shows it; the store's
columns, the CSV/Parquet export and the report rows are generated from it. ``compute_metrics`` fills it from an
``EncounterLog``.

Trajectories are logged at the SAA rate. Between two samples both aircraft are taken to fly straight at constant
velocity, so the closest approach inside each interval is found in closed form instead of being missed by the
sampling (at 40 m/s closure and 10 Hz the raw samples are 4 m apart).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from study.encounter.log import EncounterLog
from study.units import FT_M
from study.world.flight.guidance import WaypointPath

NMAC_HORIZONTAL_M = 500 * FT_M  # near mid-air collision: closer than 500 ft horizontally ...
NMAC_VERTICAL_M = 100 * FT_M  # ... and 100 ft vertically at the same time
WELL_CLEAR_HORIZONTAL_M = 2000 * FT_M  # small-UAS well clear (ASTM F3442/F3442M): 2000 ft horizontally ...
WELL_CLEAR_VERTICAL_M = 250 * FT_M  # ... and 250 ft vertically


@dataclass(frozen=True)
class ClosestApproach:
    t_s: float
    separation_m: float
    horizontal_m: float
    vertical_m: float


def closest_approach(t_s: np.ndarray, rel_position_m: np.ndarray) -> ClosestApproach:
    """Minimum 3-D separation of a relative track, refined inside each sampling interval.

    ``rel_position_m`` is (N, 3) intruder minus host, NED. Each interval [t_k, t_k+1] is treated as straight-line
    relative motion, whose closest point has the closed form s* = -(p_k . dp) / |dp|^2.
    """
    t = np.asarray(t_s, dtype=float)
    p = np.asarray(rel_position_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] != t.shape[0] or t.shape[0] < 1:
        raise ValueError("rel_position_m must be (N, 3) with N = len(t_s) >= 1")
    if p.shape[0] == 1:
        return _approach_at(float(t[0]), p[0])
    p0, dp = p[:-1], np.diff(p, axis=0)
    dd = np.einsum("ij,ij->i", dp, dp)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(dd > 0, -np.einsum("ij,ij->i", p0, dp) / dd, 0.0)
    s = np.clip(s, 0.0, 1.0)
    closest = p0 + s[:, None] * dp
    dist = np.linalg.norm(closest, axis=1)
    k = int(np.argmin(dist))
    t_min = float(t[k] + s[k] * (t[k + 1] - t[k]))
    return _approach_at(t_min, closest[k])


def _approach_at(t_s: float, rel_m: np.ndarray) -> ClosestApproach:
    return ClosestApproach(
        t_s=t_s,
        separation_m=float(np.linalg.norm(rel_m)),
        horizontal_m=float(np.hypot(rel_m[0], rel_m[1])),
        vertical_m=float(abs(rel_m[2])),
    )


def cylinder_violated(rel_position_m: np.ndarray, horizontal_m: float, vertical_m: float) -> bool:
    """True if the relative track ever enters the cylinder (both limits at the same time).

    Checked on the samples and on a fine re-sampling of each interval (straight-line relative motion), so a
    fast pass between two samples is not missed.
    """
    p = np.asarray(rel_position_m, dtype=float)
    if _inside(p, horizontal_m, vertical_m) and np.isfinite(p).all():
        # A sample inside is a point of the re-sampling below too (the start of its interval, which can reach the
        # cylinder, plus zero times the finite step; or the last sample): the same answer without re-sampling.
        return True
    if p.shape[0] > 1:
        frac = np.linspace(0.0, 1.0, 21)[:-1]
        start, step = p[:-1], np.diff(p, axis=0)
        # Only the intervals that can reach the cylinder are re-sampled (the same points, so the same answer): every
        # point of an interval lies within the interval's length of its start, horizontally and vertically; the
        # margin covers the rounding of the re-sampled points (~1e-12 m), many times over.
        margin_m = 1e-3
        near = (np.hypot(start[:, 0], start[:, 1]) - np.hypot(step[:, 0], step[:, 1]) < horizontal_m + margin_m) & (
            np.abs(start[:, 2]) - np.abs(step[:, 2]) < vertical_m + margin_m
        )
        start, step = start[near], step[near]
        p = (start[:, None, :] + frac[None, :, None] * step[:, None, :]).reshape(-1, 3)
        p = np.vstack([p, np.asarray(rel_position_m, dtype=float)[-1:]])
    return _inside(p, horizontal_m, vertical_m)


def _inside(p: np.ndarray, horizontal_m: float, vertical_m: float) -> bool:
    """Whether any of the points ``p`` (N, 3) lies inside the cylinder."""
    return bool(np.any((np.hypot(p[:, 0], p[:, 1]) < horizontal_m) & (np.abs(p[:, 2]) < vertical_m)))


def avoidance_intervals(t_s: np.ndarray, active: np.ndarray) -> list[tuple[float, float]]:
    """[start, stop) intervals during which the SAA flew its own commands (AVOID or RETURN)."""
    t = np.asarray(t_s, dtype=float).tolist()  # Python floats and bools: the same values, indexed cheaply
    a = np.asarray(active, dtype=bool).tolist()
    intervals = []
    start = None
    for k in range(len(t)):
        if a[k] and start is None:
            start = t[k]
        elif not a[k] and start is not None:
            intervals.append((float(start), float(t[k])))
            start = None
    if start is not None:
        intervals.append((float(start), float(t[-1])))
    return intervals


def count_mode_switches(modes: list[str]) -> int:
    """Number of direct changes between AVOID and RETURN from one frame to the next (Remark 4's switching),
    counted both ways; the end of one envelope and the start of the next is not a switch."""
    pairs = {("AVOID", "RETURN"), ("RETURN", "AVOID")}
    return sum(map(pairs.__contains__, zip(modes, modes[1:], strict=False)))


def path_deviation_m(position_ned_m: np.ndarray, path_origin_ned_m: np.ndarray, path_dir_ned: np.ndarray) -> np.ndarray:
    """Distance of each position from the planned straight path (a line through origin along dir)."""
    d = np.asarray(path_dir_ned, dtype=float)
    d = d / np.linalg.norm(d)
    rel = np.asarray(position_ned_m, dtype=float) - np.asarray(path_origin_ned_m, dtype=float)
    along = rel @ d
    return np.linalg.norm(rel - along[:, None] * d[None, :], axis=1)


def time_to_rejoin_s(t_s: np.ndarray, deviation_m: np.ndarray, after_s: float, tolerance_m: float) -> float:
    """Seconds from ``after_s`` until the path deviation is back under ``tolerance_m`` for good; NaN if never."""
    t = np.asarray(t_s, dtype=float)
    dev = np.asarray(deviation_m, dtype=float)
    later = t >= after_s
    if not np.any(later):
        return float("nan")
    outside = np.nonzero(later & (dev > tolerance_m))[0]
    if outside.size == 0:
        return 0.0
    last_out = outside[-1]
    if last_out == len(t) - 1:
        return float("nan")
    return float(t[last_out + 1] - after_s)


def planned_path_deviation_m(log: EncounterLog) -> np.ndarray:
    """The host's distance from its planned path at every frame. In wind the planned path drifts with the air
    mass (``study.encounter.engine``), so the deviation is measured in the air-mass frame."""
    host = log.host_position_ned_m
    if np.any(log.wind_ned_m_s != 0.0):
        host = host - log.t_s[:, None] * log.wind_ned_m_s
    if log.path_waypoints_ned_m is not None:  # a waypoint host: distance from its polyline
        route = WaypointPath(log.path_waypoints_ned_m)
        return np.array([route.cross_track_m(p) for p in host])
    return path_deviation_m(host, log.path_origin_ned_m, log.path_direction_ned)


# --- the metrics record -----------------------------------------------------------------------------------------


def _metric(sql: str | None = None, label: str | None = None, kind: str = "", default: Any = math.nan):
    """A ``Metrics`` field: ``sql`` its column type in the study store (None: in metrics_json only); ``label`` and
    ``kind`` its row of the encounter report (kind picks the formatting: "m", "s", "deg", "m/s", "bool", "int",
    "str"; no label: not in the report)."""
    return field(default=default, metadata={"sql": sql, "label": label, "kind": kind})


@dataclass
class Metrics:
    """What one encounter measured; SI units, NaN when a quantity does not apply (e.g. no avoidance)."""

    min_separation_m: float = _metric("REAL", "minimum separation (m)", "m")
    t_min_s: float = _metric("REAL", "time of minimum separation (s)", "s")
    horizontal_sep_m: float = _metric("REAL", "horizontal separation at minimum (m)", "m")
    vertical_sep_m: float = _metric("REAL", "vertical separation at minimum (m)", "m")
    nmac: bool = _metric("INTEGER", "NMAC (500 ft / 100 ft)", "bool", False)
    lowc: bool = _metric("INTEGER", "loss of well clear (2000 ft / 250 ft)", "bool", False)
    maneuvered: bool = _metric("INTEGER", "manoeuvred", "bool", False)
    avoid_start_s: float = _metric("REAL", "avoidance start (s)", "s")
    avoid_stop_s: float = _metric("REAL", "avoidance stop (s)", "s")
    n_avoid_intervals: int = _metric(None, "avoidance intervals", "int", 0)
    n_switches: int = _metric("INTEGER", "AVOID <-> RETURN switches", "int", 0)
    max_path_deviation_m: float = _metric("REAL", "max path deviation (m)", "m")
    time_to_rejoin_s: float = _metric("REAL", "time to rejoin path after avoidance (s)", "s")
    outcome: str = _metric("TEXT", "outcome", "str", "completed")  # study.encounter.engine.Outcome value
    # the camera's first true detection of the intruder (NaN: never in view, or beyond detection range)
    first_detection_s: float = _metric(None, "first detection of the intruder (s)", "s")
    # assumption-violation metrics: how far the flight departed from the paper's model
    max_roll_rad: float = _metric(None, "max |roll| (deg)", "deg")
    max_sideslip_rad: float = _metric(None, "max |sideslip| (deg)", "deg")
    airspeed_excursion_m_s: float = _metric(None, "max airspeed excursion (m/s)", "m/s")
    flown_s: float = _metric(None, "time flown (s)", "s", 0.0)
    rate_error_rms_rad_s: float = _metric()
    rate_error_max_rad_s: float = _metric()
    pitch_rate_error_rms_rad_s: float = _metric()
    yaw_rate_error_rms_rad_s: float = _metric()

    # Read like the plain dict it replaces (reports and stored JSON use the names).
    def __getitem__(self, name: str) -> Any:
        if name not in METRIC_NAMES:
            raise KeyError(name)
        return getattr(self, name)

    def __setitem__(self, name: str, value: Any) -> None:
        if name not in METRIC_NAMES:
            raise KeyError(f"{name!r} is not a metric; metrics: {', '.join(METRIC_NAMES)}")
        setattr(self, name, value)

    def get(self, name: str, default: Any = None) -> Any:
        return getattr(self, name) if name in METRIC_NAMES else default

    def keys(self) -> tuple[str, ...]:
        return METRIC_NAMES

    def items(self):
        return ((name, getattr(self, name)) for name in METRIC_NAMES)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.items())


METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Metrics))
# The study store's metric columns (name -> SQL type) and the encounter report's rows (name, label, kind), the
# outcome first.
METRIC_COLUMNS: dict[str, str] = {f.name: f.metadata["sql"] for f in dataclasses.fields(Metrics) if f.metadata["sql"]}
REPORT_ROWS: tuple[tuple[str, str, str], ...] = tuple(
    sorted(
        ((f.name, f.metadata["label"], f.metadata["kind"]) for f in dataclasses.fields(Metrics) if f.metadata["label"]),
        key=lambda row: row[0] != "outcome",
    )
)


def compute_metrics(log: EncounterLog, rejoin_tolerance_m: float = 10.0) -> Metrics:
    """Every metric of one logged encounter (the outcome is the engine's: "completed" unless it says otherwise)."""
    rel = log.intruder_position_ned_m - log.host_position_ned_m
    cpa = closest_approach(log.t_s, rel)
    # A manoeuvre after the SAA ended (saa_core.readings: heading hold, eq. 17 continued) is not an avoidance.
    avoiding = log.saa_active if log.saa_after_loss is None else log.saa_active & ~log.saa_after_loss
    intervals = avoidance_intervals(log.t_s, avoiding)
    deviation = planned_path_deviation_m(log)
    avoid_stop = intervals[-1][1] if intervals else math.nan
    return Metrics(
        min_separation_m=cpa.separation_m,
        t_min_s=cpa.t_s,
        horizontal_sep_m=cpa.horizontal_m,
        vertical_sep_m=cpa.vertical_m,
        nmac=cylinder_violated(rel, NMAC_HORIZONTAL_M, NMAC_VERTICAL_M),
        lowc=cylinder_violated(rel, WELL_CLEAR_HORIZONTAL_M, WELL_CLEAR_VERTICAL_M),
        maneuvered=bool(intervals),
        avoid_start_s=intervals[0][0] if intervals else math.nan,
        avoid_stop_s=avoid_stop,
        n_avoid_intervals=len(intervals),
        n_switches=count_mode_switches(log.mode),
        max_path_deviation_m=float(np.max(deviation)) if deviation.size else math.nan,
        time_to_rejoin_s=(
            time_to_rejoin_s(log.t_s, deviation, avoid_stop, rejoin_tolerance_m) if intervals else math.nan
        ),
        max_roll_rad=float(np.max(np.abs(log.host_euler_rad[:, 0]))),
        max_sideslip_rad=float(np.max(np.abs(log.host_beta_rad))),
        airspeed_excursion_m_s=float(np.max(np.abs(log.host_airspeed_m_s - log.host_airspeed_m_s[0]))),
        flown_s=float(log.t_s[-1]) if log.t_s.size else 0.0,
        first_detection_s=first_detection_s(log),
        **rate_tracking_error(log),
    )


def first_detection_s(log: EncounterLog) -> float:
    """Time of the camera's first detection of the intruder itself (a false alarm does not count); NaN if none."""
    seen = np.isfinite(log.detection_px[:, 0]) & ~np.asarray(log.detection_false, dtype=bool)
    return float(log.t_s[np.argmax(seen)]) if seen.any() else math.nan


def rate_tracking_error(log: EncounterLog) -> dict[str, float]:
    """How well the host flew the SAA's rate commands (the paper assumes exactly): for every frame k with the SAA
    active, the command held over the frame minus the body rate reached at its end, ``command[k] - [q, r][k + 1]``.
    RMS and maximum over those frames, per axis and of the error vector's norm (rad/s); NaN without avoidance.
    In bank mode the yaw command is a turn rate, not body r (docs/autopilot.md), so the yaw error there includes
    the bank geometry, by design: it measures the departure from the paper's zero-roll rate model."""
    names = ("rate_error_rms_rad_s", "rate_error_max_rad_s", "pitch_rate_error_rms_rad_s",
             "yaw_rate_error_rms_rad_s")  # fmt: skip
    active = np.asarray(log.saa_active[:-1], dtype=bool)
    if not active.any():
        return dict.fromkeys(names, math.nan)
    err = log.command_rad_s[:-1][active] - log.host_rates_rad_s[1:, 1:3][active]
    norm = np.hypot(err[:, 0], err[:, 1])
    return {
        "rate_error_rms_rad_s": float(np.sqrt(np.mean(norm**2))),
        "rate_error_max_rad_s": float(np.max(norm)),
        "pitch_rate_error_rms_rad_s": float(np.sqrt(np.mean(err[:, 0] ** 2))),
        "yaw_rate_error_rms_rad_s": float(np.sqrt(np.mean(err[:, 1] ** 2))),
    }
