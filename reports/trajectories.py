"""Trajectory figures (paper Figures 5 and 8): 3-D, plan view (east right, north up), profile (north vs altitude).

Each builder takes the SAA-on result and optionally the SAA-off result of the same encounter, and returns the
``Figure``. Lines carry a ``gid`` (``host_on``, ``host_off``, ``intruder``, ``planned``) so tests can find them.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import MaxNLocator

from reports import style
from reports.logdata import east_north_altitude, planned_path_ned_m, position_at


def _title(result, what: str) -> str:
    name = getattr(result.scenario, "name", "encounter")
    return f"{name}: {what}"


def _cpa_points(result) -> tuple[np.ndarray, np.ndarray] | None:
    t_min = result.metrics.get("t_min_s", math.nan)
    if not isinstance(t_min, float | int) or not math.isfinite(t_min):
        return None
    log = result.log
    host = position_at(log.t_s, log.host_position_ned_m, t_min)
    return host, position_at(log.t_s, log.intruder_position_ned_m, t_min)


def _avoid_points(result) -> list[tuple[str, np.ndarray]]:
    """Host positions where avoidance started and stopped (from the metrics)."""
    out = []
    for key, label in (("avoid_start_s", "avoidance start"), ("avoid_stop_s", "avoidance stop")):
        t = result.metrics.get(key, math.nan)
        if isinstance(t, float | int) and math.isfinite(t):
            out.append((label, position_at(result.log.t_s, result.log.host_position_ned_m, float(t))))
    return out


@style.styled
def trajectory_3d_figure(result_on, result_off=None):
    """Host (SAA on / off), intruder and planned path in 3-D: east, north, altitude."""
    fig = style.new_figure(_title(result_on, "trajectories (3-D)"))
    ax = fig.add_subplot(projection="3d")
    log = result_on.log
    plan = planned_path_ned_m(log)
    pe, pn, pa = east_north_altitude(plan)
    ax.plot(pe, pn, pa, "--", color=style.PLANNED, lw=1.0, label="planned path", gid="planned")
    if result_off is not None:
        e, n, a = east_north_altitude(result_off.log.host_position_ned_m)
        ax.plot(e, n, a, "--", color=style.HOST_OFF, label=host_label(result_off), gid="host_off")
    e, n, a = east_north_altitude(log.host_position_ned_m)
    ax.plot(e, n, a, color=style.HOST_ON, lw=2.0, label=host_label(result_on), gid="host_on", zorder=4)
    ie, inn, ia = east_north_altitude(log.intruder_position_ned_m)
    ax.plot(ie, inn, ia, color=style.INTRUDER, lw=2.0, label="intruder", gid="intruder")
    ax.scatter(
        [e[0], ie[0]],
        [n[0], inn[0]],
        [a[0], ia[0]],
        color=[style.HOST_ON, style.INTRUDER],
        marker="o",
        s=25,
        label="start",
    )
    cpa = _cpa_points(result_on)
    if cpa is not None:
        h, i = cpa
        ax.plot(
            [h[1], i[1]],
            [h[0], i[0]],
            [-h[2], -i[2]],
            ":",
            color="k",
            lw=1.0,
            label=f"closest approach {result_on.metrics['min_separation_m']:.0f} m",
        )
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_zlabel("altitude (m)")
    tracks = [(e, n, a), (ie, inn, ia)]
    if result_off is not None:
        tracks.append(east_north_altitude(result_off.log.host_position_ned_m))
    equal_scale_3d(ax, *(np.concatenate(axis) for axis in zip(*tracks, strict=True)))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.view_init(elev=25, azim=-60)
    ax.legend(loc="upper left")
    return fig


def equal_scale_3d(ax, east_m, north_m, altitude_m, min_fraction: float = 0.15) -> None:
    """One metre is as long on every axis: each axis spans its data (at least ``min_fraction`` of the largest
    span, centred, so that a flat flight keeps a readable box) and the box's sides are those spans."""
    values = [np.asarray(v, dtype=float) for v in (east_m, north_m, altitude_m)]
    spans = [float(np.nanmax(v) - np.nanmin(v)) for v in values]
    floor = max(max(spans), 1.0) * min_fraction
    ranges = [max(s, floor) for s in spans]
    for setter, v, r in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), values, ranges, strict=True):
        centre = 0.5 * (np.nanmin(v) + np.nanmax(v))
        setter(centre - r / 2, centre + r / 2)
    ax.set_box_aspect(ranges)


def host_label(result) -> str:
    return f"host, SAA {'on' if getattr(result, 'saa_enabled', True) else 'off'}"


def _plan(p):
    """NED (N, 3) -> (east, north): the plan view's axes."""
    p = np.atleast_2d(p)
    return p[:, 1], p[:, 0]


def _side(p):
    """NED (N, 3) -> (north, altitude up): the profile's axes."""
    p = np.atleast_2d(p)
    return p[:, 0], -p[:, 2]


def _draw_tracks(ax, result_on, result_off, project, legend_size, cpa_label: bool) -> None:
    """Planned path, host (SAA on and off), intruder, starts, avoidance markers and the closest approach, each
    projected by ``project`` (NED -> plot axes)."""
    log = result_on.log
    ax.plot(*project(planned_path_ned_m(log)), "--", color=style.PLANNED, lw=1.0, label="planned path", gid="planned")
    if result_off is not None:
        ax.plot(
            *project(result_off.log.host_position_ned_m),
            "--",
            color=style.HOST_OFF,
            label=host_label(result_off),
            gid="host_off",
        )
    host, intruder = project(log.host_position_ned_m), project(log.intruder_position_ned_m)
    ax.plot(*host, color=style.HOST_ON, lw=2.0, label=host_label(result_on), gid="host_on", zorder=4)
    ax.plot(*intruder, color=style.INTRUDER, lw=2.0, label="intruder", gid="intruder")
    ax.plot([host[0][0]], [host[1][0]], "o", color=style.HOST_ON, label="start")
    ax.plot([intruder[0][0]], [intruder[1][0]], "o", color=style.INTRUDER)
    for label, p in _avoid_points(result_on):
        marker = ">" if label.endswith("start") else "s"
        ax.plot(*project(p), marker, color="k", ms=6, mfc="none", label=label)
    cpa = _cpa_points(result_on)
    if cpa is not None:
        (hx, hy), (ix, iy) = project(cpa[0]), project(cpa[1])
        label = f"closest approach {result_on.metrics['min_separation_m']:.0f} m" if cpa_label else "closest approach"
        ax.plot([hx[0], ix[0]], [hy[0], iy[0]], ":", color="k", lw=1.0, label=label)


def draw_plan_view(ax, result_on, result_off=None, legend_size=None) -> None:
    """XY projection into ``ax``: east on the horizontal axis, north on the vertical axis, equal scale."""
    _draw_tracks(ax, result_on, result_off, _plan, legend_size, cpa_label=True)
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=legend_size)


@style.styled
def plan_view_figure(result_on, result_off=None):
    """XY projection: east on the horizontal axis, north on the vertical axis, equal scale."""
    fig = style.new_figure(_title(result_on, "plan view (XY projection)"))
    draw_plan_view(fig.add_subplot(), result_on, result_off)
    return fig


def draw_profile(ax, result_on, result_off=None, min_altitude_span_m: float = 40.0, legend_size=None) -> None:
    """XZ projection into ``ax``: north on the horizontal axis, altitude (up) on the vertical axis."""
    _draw_tracks(ax, result_on, result_off, _side, legend_size, cpa_label=False)
    lo, hi = ax.get_ylim()
    if hi - lo < min_altitude_span_m:
        mid = 0.5 * (hi + lo)
        ax.set_ylim(mid - min_altitude_span_m / 2, mid + min_altitude_span_m / 2)
    ax.set_xlabel("north (m)")
    ax.set_ylabel("altitude (m, up)")
    ax.legend(loc="best", fontsize=legend_size)


@style.styled
def profile_figure(result_on, result_off=None, min_altitude_span_m: float = 40.0):
    """XZ projection: north on the horizontal axis, altitude (up) on the vertical axis, altitude exaggerated."""
    fig = style.new_figure(_title(result_on, "vertical profile (XZ projection)"))
    draw_profile(fig.add_subplot(), result_on, result_off, min_altitude_span_m)
    return fig
