"""Page 1 of an encounter report: the metrics (SAA on vs off) and the scenario's key inputs, as tables."""

from __future__ import annotations

import math
import textwrap

from reports import style
from study.encounter.metrics import REPORT_ROWS

# (metric key, row label, kind): kind picks the formatting ("m", "s", "deg", "m/s", "bool", "int", "str"); from the
# metadata of study.encounter.metrics.Metrics.
METRIC_ROWS = REPORT_ROWS


def format_value(value, kind: str) -> str:
    """Table text for one metric value; NaN / missing -> an em dash."""
    if value is None:
        return "\u2014"
    if kind == "str":
        return str(value)
    if kind == "bool":
        return "yes" if bool(value) else "no"
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(x):
        return "\u2014"
    if kind == "int":
        return f"{int(round(x))}"
    if kind == "deg":
        return f"{math.degrees(x):.1f}"
    if kind == "s":
        return f"{x:.2f}"
    return f"{x:.1f}"


def metric_table_rows(result_on, result_off=None) -> tuple[list[str], list[list[str]]]:
    """Column headers and rows of the metrics table."""
    header = ["metric", "SAA on"] + (["SAA off"] if result_off is not None else [])
    rows = []
    for key, label, kind in METRIC_ROWS:
        row = [label, format_value(result_on.metrics.get(key), kind)]
        if result_off is not None:
            row.append(format_value(result_off.metrics.get(key), kind))
        rows.append(row)
    return header, rows


def _aircraft_text(init) -> str:
    n, e, d = init.position_ned_m
    return (
        f"{init.aircraft}: N {n:.0f} m, E {e:.0f} m, altitude {-d:.0f} m;\n"
        f"heading {math.degrees(init.heading_rad):.0f} deg, climb {math.degrees(init.flight_path_rad):.1f} deg, "
        f"airspeed {init.airspeed_m_s:.1f} m/s"
    )


def scenario_rows(scenario) -> list[list[str]]:
    """The key inputs of a scenario as (field, value) rows; fields it lacks are skipped. Values may hold newlines."""
    rows: list[list[str]] = []

    def add(label, getter):
        try:
            rows.append([label, getter()])
        except (AttributeError, TypeError, ValueError):
            pass

    saa, sensor = getattr(scenario, "saa", None), getattr(scenario, "sensor", None)
    add("name", lambda: str(scenario.name))
    add("description", lambda: textwrap.fill(scenario.notes.get("description", "") or "\u2014", 80))
    add("dynamics / turn", lambda: f"{scenario.dynamics} / {scenario.turn_mode}")
    add("duration, seed", lambda: f"{scenario.duration_s:.0f} s, seed {scenario.seed}")
    add("host", lambda: _aircraft_text(scenario.host))
    add("intruder", lambda: _aircraft_text(scenario.intruder) + f", span {scenario.intruder_span_m:.1f} m")
    add(
        "camera",
        lambda: (
            f"{sensor.width_px} x {sensor.height_px} px, {math.degrees(sensor.hfov_rad):.0f} x "
            f"{math.degrees(sensor.vfov_rad):.0f} deg, {sensor.frame_rate_hz:g} Hz"
        ),
    )
    add(
        "envelope",
        lambda: (
            f"r0 {saa.r0_rad:.3f} rad, r_th {saa.r_th_rad:.3f} rad, eps0 {saa.eps0_rad:.3f} rad/update"
            f",\neps1 {saa.eps1_rad_s:.2f} rad/s, alpha {saa.alpha_s:.2f} s"
        ),
    )
    add(
        "servoing",
        lambda: (
            f"lambda1 {saa.lambda1_1_s:.3f} 1/s, lambda2 {saa.lambda2_1_s:.3f} 1/s, "
            f"d_min {saa.d_min_m:.0f} m,\nrate limits {math.degrees(saa.pitch_rate_limit_rad_s):.0f}"
            f" / {math.degrees(saa.yaw_rate_limit_rad_s):.0f} deg/s (pitch / yaw)"
        ),
    )
    return rows


@style.styled
def summary_figure(result_on, result_off=None):
    """Metrics table (left) and scenario inputs (right); error messages of a failed run underneath."""
    name = getattr(result_on.scenario, "name", "encounter")
    fig = style.new_figure(f"{name}: encounter summary")
    left, right = fig.subplots(1, 2, width_ratios=(1.0, 1.35))
    for ax in (left, right):
        ax.axis("off")
    header, rows = metric_table_rows(result_on, result_off)
    t = left.table(
        cellText=rows,
        colLabels=header,
        loc="upper center",
        cellLoc="center",
        colWidths=[0.56] + [0.22] * (len(header) - 1),
    )
    t.scale(1.0, 1.35)
    style.style_table(t)
    for r in range(1, len(rows) + 1):
        t[r, 0].set_text_props(ha="left")
    left.set_title("metrics", loc="left")
    srows = scenario_rows(result_on.scenario)
    if srows:
        st = right.table(
            cellText=srows, colLabels=["input", "value"], loc="upper center", cellLoc="left", colWidths=[0.2, 0.8]
        )
        style.style_table(st)
        base = st[0, 0].get_height()
        for r, row in enumerate(srows, start=1):
            lines = max(cell.count("\n") + 1 for cell in row)
            for c in range(2):
                st[r, c].set_height(base * (0.55 + 0.75 * lines))
        st[0, 0].set_height(base * 1.3)
        st[0, 1].set_height(base * 1.3)
    right.set_title("scenario", loc="left")
    notes = []
    for label, res in (("SAA on", result_on), ("SAA off", result_off)):
        if res is not None and getattr(res, "error", ""):
            notes.append(f"{label}: {res.error}")
        if res is not None and getattr(res, "wall_time_s", 0.0):
            notes.append(f"{label}: wall time {res.wall_time_s:.2f} s")
    if notes:
        right.text(0.0, 0.02, "\n".join(notes), transform=right.transAxes, fontsize=8, va="bottom", color="0.3")
    return fig
