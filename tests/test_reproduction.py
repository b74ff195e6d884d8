"""The reproduction study's geometry, criterion and one reading flown (study.encounter.reproduction)."""

import math

import numpy as np
import pytest

from study.encounter.engine import run_encounter
from study.encounter.reproduction import (
    PAPER,
    REFERENCE,
    Reading,
    closing_speed_m_s,
    collision_time_s,
    encounter,
    reproduces,
    table,
)


def test_head_on_closing_speed_and_collision_time_in_closed_form():
    assert closing_speed_m_s(180.0, 0.0, 30.0) == pytest.approx(40.0)
    # 90 deg: |(0, -20) - (20, 0)| = 20 sqrt(2).
    assert closing_speed_m_s(90.0, 0.0, 30.0) == pytest.approx(20.0 * math.sqrt(2.0))
    # Detected at 900 m, 2.6 s before the paper's 4.1 s trigger: 1.5 s + 900 m / 40 m/s.
    assert collision_time_s(180.0, 0.0, 900.0, 4.1) == pytest.approx(24.0)


@pytest.mark.parametrize("crossing", ["150deg+40m", "160deg+40m", "170deg"])
def test_crossing_geometry_puts_the_detection_range_at_the_planned_time(crossing):
    sc = encounter(Reading(detect_m=900.0, crossing=crossing), "crossing")
    host0 = np.asarray(sc.host.position_ned_m)
    intr0 = np.asarray(sc.intruder.position_ned_m)
    rel_v = sc.intruder.velocity_ned_m_s() - sc.host.velocity_ned_m_s()
    t_detect = PAPER["crossing"][1] - 2.6
    assert np.linalg.norm(intr0 + rel_v * t_detect - host0) == pytest.approx(900.0, abs=1e-6)
    # A collision course: the relative position is anti-parallel to the relative velocity.
    rel0 = intr0 - host0
    assert np.linalg.norm(np.cross(rel0, rel_v)) == pytest.approx(0.0, abs=1e-6 * np.linalg.norm(rel0))


def _row(scenario, sep, start, stop, n=1):
    return {
        "scenario": scenario,
        "min_separation_m": sep,
        "avoid_start_s": start,
        "avoid_stop_s": stop,
        "n_avoid_intervals": n,
    }


def test_the_reproduction_criterion_has_the_stated_bounds():
    assert reproduces(_row("head-on", 268.0 * 1.149, 4.1 + 0.49, 9.7 - 0.49))
    assert not reproduces(_row("head-on", 268.0 * 1.151, 4.1, 9.7))
    assert not reproduces(_row("head-on", 268.0, 4.61, 9.7))
    assert not reproduces(_row("crossing", 284.0, 7.9, 14.21))
    assert not reproduces(_row("crossing", 284.0, 7.9, 13.7, n=2))


def test_reference_reading_head_on_first_detection_and_trigger_at_the_paper_times():
    result = run_encounter(encounter(REFERENCE, "head-on"))
    log = result.log
    first = log.t_s[np.argmax(np.isfinite(log.detection_px[:, 0]))]
    assert first == pytest.approx(1.5, abs=1e-9)  # 960 m - 1.5 s * 40 m/s = 900 m
    assert result.metrics["avoid_start_s"] == pytest.approx(4.1, abs=1e-9)
    assert result.metrics["n_avoid_intervals"] == 1
    # The heading hold after the end is flown but is not an avoidance interval.
    after = log.saa_after_loss
    assert after.any() and not (after & ~log.saa_active).any()
    k = np.nonzero(after)[0]
    assert np.ptp(log.host_euler_rad[k[0] : k[-1] + 1, 2]) < 1e-9  # heading held exactly (kinematic)


def test_table_marks_only_readings_that_pass_both():
    rows = [
        {
            **REFERENCE.__dict__,
            "scenario": "head-on",
            "dynamics": "kinematic",
            **_row("head-on", 268.0, 4.1, 9.7),
            "nmac": False,
            "crossing": "150deg+40m",
        },
        {
            **REFERENCE.__dict__,
            "scenario": "crossing",
            "dynamics": "kinematic",
            **_row("crossing", 100.0, 7.9, 13.7),
            "nmac": True,
        },
    ]
    text = table(rows)
    assert "| no |" in text and "**yes**" not in text and "NMAC" in text


def test_range_figure_draws_each_reading_from_the_stored_file(tmp_path):
    from reports.reproduction_figure import load, ranges_figure

    path = tmp_path / "ranges.csv"
    head = "after_end,hold_s,waypoint_m,gains,tolerance,detect_m,crossing,alpha_s,rate_limit_rad_s,scenario,dynamics,"
    head += "initial_range_m,min_separation_m,nmac,avoid_start_s,avoid_stop_s,n_avoid_intervals,n_switches\n"
    body = "".join(
        f"{a},{h},300.0,per_second,0.0,{d},165deg+40m,1.0,0.35,head-on,kinematic,{x},{s},False,4.1,10.1,1,3\n"
        for a, h, d, x, s in [
            ("hold", 20.0, "900.0", 1000.0, 290.0),
            ("hold", 20.0, "900.0", 800.0, 245.0),
            ("path", 0.0, "inf", 800.0, 95.0),
        ]
    )
    path.write_text(head + body)
    series = load(path)
    assert len(series) == 2
    hold = next(v for k, v in series.items() if k.startswith("hold 20 s"))
    assert [p[0] for p in hold] == [800.0, 1000.0]  # sorted by range
    fig = ranges_figure(series)
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() in series]
    assert len(lines) == 2 and list(lines[0].get_ydata()) in ([245.0, 290.0], [95.0])
