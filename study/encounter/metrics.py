"""Encounter metrics from logged trajectories: separation, NMAC, well clear, avoidance timing, path deviation.

Trajectories are logged at the SAA rate. Between two samples both aircraft are taken to fly straight at constant
velocity, so the closest approach inside each interval is found in closed form instead of being missed by the
sampling (at 40 m/s closure and 10 Hz the raw samples are 4 m apart).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FT_M = 0.3048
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
    if p.shape[0] > 1:
        frac = np.linspace(0.0, 1.0, 21)[:-1]
        p = (p[:-1, None, :] + frac[None, :, None] * np.diff(p, axis=0)[:, None, :]).reshape(-1, 3)
        p = np.vstack([p, np.asarray(rel_position_m, dtype=float)[-1:]])
    horiz = np.hypot(p[:, 0], p[:, 1])
    vert = np.abs(p[:, 2])
    return bool(np.any((horiz < horizontal_m) & (vert < vertical_m)))


def avoidance_intervals(t_s: np.ndarray, active: np.ndarray) -> list[tuple[float, float]]:
    """[start, stop) intervals during which the SAA flew its own commands (AVOID or RETURN)."""
    t = np.asarray(t_s, dtype=float)
    a = np.asarray(active, dtype=bool)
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
    return sum(1 for a, b in zip(modes, modes[1:], strict=False) if (a, b) in pairs)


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
