"""Time-history figures: separation (paper Figures 6 and 9) and controller outputs (Figures 7 and 10).

The separation figure marks the minimum at the metrics' refined closest approach (``min_separation_m`` at
``t_min_s``), the line with gid ``min_marker``. The controller figure shows commanded vs achieved body rates,
the avoidance intervals shaded and the supervisor mode as a strip.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.patches import Patch

from reports import style
from reports.logdata import horizontal_vertical_separation_m, mode_runs, separation_m
from study.encounter import metrics as m


def _finite(x) -> bool:
    return isinstance(x, float | int) and not isinstance(x, bool) and math.isfinite(x)


AVOIDING_LABEL = "SAA avoiding (the table's avoidance start-stop)"
AFTER_LOSS_LABEL = "SAA flying on after the intruder is lost (not counted as avoidance)"


def shade_avoidance(ax, log, label: bool = True) -> None:
    """Shade the intervals during which the SAA flew its own commands: its avoidance as the metrics count it (the
    report table's avoidance start and stop), and, lighter and hatched, a manoeuvre after the SAA ended
    (``saa_core.readings``, e.g. the reference reading's heading hold), which the metrics leave out."""
    active = np.asarray(log.saa_active, dtype=bool)
    after = np.zeros_like(active) if log.saa_after_loss is None else np.asarray(log.saa_after_loss, dtype=bool)
    shades = ((active & ~after, 0.45, None, AVOIDING_LABEL), (active & after, 0.2, "//", AFTER_LOSS_LABEL))
    for mask, alpha, hatch, text in shades:
        for j, (start, stop) in enumerate(m.avoidance_intervals(log.t_s, mask)):
            tag = text if (label and j == 0) else None
            ax.axvspan(start, stop, color=style.AVOID_SHADE, alpha=alpha, hatch=hatch, lw=0, label=tag)


def _on_off(result) -> str:
    return "SAA on" if getattr(result, "saa_enabled", True) else "SAA off"


def draw_separation(top, result_on, result_off=None, legend_size=None) -> None:
    """3-D and horizontal separation with the horizontal limits and the marked minimum (gid ``min_marker``)."""
    log = result_on.log
    shade_avoidance(top, log)
    if result_off is not None:
        top.plot(
            result_off.log.t_s,
            separation_m(result_off.log),
            "--",
            color=style.HOST_OFF,
            label=f"3-D separation, {_on_off(result_off)}",
            gid="separation_off",
        )
    horiz, _ = horizontal_vertical_separation_m(log)
    top.plot(
        log.t_s,
        separation_m(log),
        color=style.HOST_ON,
        lw=2.0,
        label=f"3-D separation, {_on_off(result_on)}",
        gid="separation_on",
    )
    top.plot(log.t_s, horiz, ":", color=style.HOST_ON, lw=1.0, label=f"horizontal separation, {_on_off(result_on)}")
    _limit(top, m.NMAC_HORIZONTAL_M, style.NMAC_COLOUR, "NMAC horizontal", "500 ft", 0)
    _limit(top, m.WELL_CLEAR_HORIZONTAL_M, style.WELL_CLEAR_COLOUR, "well-clear horizontal", "2000 ft", 0)
    d_min, t_min = result_on.metrics.get("min_separation_m"), result_on.metrics.get("t_min_s")
    if _finite(d_min) and _finite(t_min):
        top.plot(
            [t_min], [d_min], "v", color="k", ms=8, gid="min_marker", label=f"minimum {d_min:.1f} m at {t_min:.1f} s"
        )
        top.annotate(f"{d_min:.1f} m", (t_min, d_min), textcoords="offset points", xytext=(8, 8), fontsize=8)
    if result_off is not None:
        d_off, t_off = result_off.metrics.get("min_separation_m"), result_off.metrics.get("t_min_s")
        if _finite(d_off) and _finite(t_off):
            top.plot(
                [t_off],
                [d_off],
                "v",
                color=style.HOST_OFF,
                ms=7,
                mfc="none",
                gid="min_marker_off",
                label=f"minimum {_on_off(result_off)} {d_off:.1f} m",
            )
    top.set_ylim(bottom=0.0)
    top.set_ylabel("separation (m)")
    top.set_xlabel("time (s)")
    top.legend(loc="upper right", fontsize=legend_size)


def _limit(ax, value_m: float, colour, what: str, feet: str, digits: int) -> None:
    """A separation limit (NMAC, well clear) as a dash-dot line across the axes, labelled in m and ft."""
    ax.axhline(value_m, color=colour, lw=1.0, ls="-.", label=f"{what} limit ({value_m:.{digits}f} m = {feet})")


def draw_vertical_separation(ax, result_on, result_off=None) -> None:
    log = result_on.log
    shade_avoidance(ax, log, label=False)
    _, vert = horizontal_vertical_separation_m(log)
    if result_off is not None:
        _, vert_off = horizontal_vertical_separation_m(result_off.log)
        ax.plot(result_off.log.t_s, vert_off, "--", color=style.HOST_OFF, label=_on_off(result_off))
    ax.plot(log.t_s, vert, color=style.HOST_ON, lw=1.6, label=_on_off(result_on))
    _limit(ax, m.NMAC_VERTICAL_M, style.NMAC_COLOUR, "NMAC vertical", "100 ft", 1)
    _limit(ax, m.WELL_CLEAR_VERTICAL_M, style.WELL_CLEAR_COLOUR, "well-clear vertical", "250 ft", 1)
    ax.set_ylim(-2.0, max(1.3 * m.WELL_CLEAR_VERTICAL_M, 1.1 * float(np.nanmax(vert, initial=0.0))))
    ax.set_ylabel("vertical separation (m)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper right", ncols=2)


@style.styled
def separation_figure(result_on, result_off=None):
    """Top: 3-D and horizontal separation with the horizontal limits. Bottom: vertical separation and limits."""
    fig = style.new_figure(f"{getattr(result_on.scenario, 'name', 'encounter')}: separation")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    draw_separation(top, result_on, result_off)
    top.set_xlabel("")
    draw_vertical_separation(bottom, result_on, result_off)
    style.footnote(fig, "NMAC / loss of well clear: horizontal AND vertical limits violated at the same time.")
    return fig


def draw_mode_strip(ax, log) -> None:
    """Supervisor mode as coloured bars along time, with a legend of the modes that occur."""
    seen: dict[str, str] = {}
    for mode, start, stop in mode_runs(log.t_s, list(log.mode)):
        colour = style.mode_colour(mode)
        ax.broken_barh([(start, stop - start)], (0, 1), facecolors=colour, edgecolor="none")
        seen.setdefault(mode, colour)
    ax.set_yticks([])
    ax.set_ylim(0, 1)
    ax.set_ylabel("mode", rotation=0, ha="right", va="center")
    ax.grid(False)
    handles = [Patch(facecolor=c, label=name) for name, c in seen.items()]
    ax.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.9), ncols=max(len(handles), 1), frameon=False
    )


@style.styled
def rates_figure(result):
    """Commanded vs achieved yaw rate (r) and pitch rate (q), avoidance shaded, supervisor mode as a strip."""
    fig = style.new_figure(
        f"{getattr(result.scenario, 'name', 'encounter')}: controller outputs "
        f"(SAA {'on' if result.saa_enabled else 'off'})"
    )
    yaw, pitch, strip = fig.subplots(3, 1, sharex=True, height_ratios=(1.0, 1.0, 0.18))
    log = result.log
    cmd = np.asarray(log.command_rad_s, dtype=float)  # (pitch, yaw)
    rates = np.asarray(log.host_rates_rad_s, dtype=float)  # (p, q, r)
    for ax, name, k_cmd, k_rate in ((yaw, "yaw rate r", 1, 2), (pitch, "pitch rate q", 0, 1)):
        shade_avoidance(ax, log)
        ax.plot(
            log.t_s,
            style.deg(cmd[:, k_cmd]),
            color=style.COMMAND,
            lw=1.6,
            label="commanded (flown)",
            gid=f"{name.split()[0]}_command",
        )
        ax.plot(
            log.t_s,
            style.deg(rates[:, k_rate]),
            color=style.ACHIEVED,
            lw=1.2,
            label="achieved (body rate)",
            gid=f"{name.split()[0]}_achieved",
        )
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylabel(f"{name} (deg/s)")
        ax.legend(loc="upper right")
    start, stop = result.metrics.get("avoid_start_s"), result.metrics.get("avoid_stop_s")
    if _finite(start) and _finite(stop):
        yaw.set_title(f"avoidance from {start:.1f} s to {stop:.1f} s", fontsize=9)
    draw_mode_strip(strip, log)
    strip.set_xlabel("time (s)")
    return fig
