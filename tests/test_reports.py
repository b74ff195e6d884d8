"""The single-encounter report: pages written, and the drawn data equal to the logged data and metrics.

The fixture is a hand-made straight-line head-on encounter (no flight): the host flies north at 20 m/s, the
intruder south at 20 m/s on the same line and altitude; with SAA on the host side-steps 200 m east between
8 s and 48 s. Bearings, envelope and rates are derived from that geometry so the figures have realistic content.
The report is also drawn from a real flown run (kinematic dynamics).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from reports.encounter_report import ENCOUNTER_PAGES, encounter_figures, write_encounter_report
from reports.envelope_plane import envelope_figure
from reports.logdata import envelope_shape_at, envelope_snapshots
from reports.timeseries import separation_figure
from reports.trajectories import plan_view_figure
from saa_core.conventions import bearing_from_body, rotation_body_from_ned
from saa_core.params import SAAParams
from study.encounter.engine import EncounterLog, EncounterResult, Outcome, compute_metrics, run_encounter
from study.encounter.scenario import scenario_from_mapping
from study.world.flight.vehicle import AircraftInit

DT_S = 0.1
DURATION_S = 55.0
SPEED_M_S = 20.0
SIDESTEP_M = 200.0


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _scenario(saa_on: bool):
    host = AircraftInit("host_uav", (0.0, 0.0, -120.0), 0.0, 0.0, SPEED_M_S)
    intruder = AircraftInit("intruder_uav", (1400.0, 0.0, -120.0), math.pi, 0.0, SPEED_M_S)
    sensor = SimpleNamespace(
        width_px=1920, height_px=1080, hfov_rad=math.radians(110), vfov_rad=math.radians(70), frame_rate_hz=10.0
    )
    return SimpleNamespace(
        name="fixture_head_on",
        notes={"description": "hand-made straight-line head-on"},
        dynamics="fixture",
        turn_mode="skid",
        duration_s=DURATION_S,
        seed=7,
        host=host,
        intruder=intruder,
        intruder_span_m=2.0,
        sensor=sensor,
        saa=SAAParams(),
        saa_enabled=saa_on,
    )


def head_on_result(saa_on: bool = True) -> EncounterResult:
    t = np.arange(0.0, DURATION_S + 1e-9, DT_S)
    n = t.size
    lateral = SIDESTEP_M * (_smoothstep((t - 8.0) / 18.0) - _smoothstep((t - 36.0) / 12.0)) if saa_on else 0 * t
    host = np.stack([SPEED_M_S * t, lateral, np.full(n, -120.0)], axis=1)
    intruder = np.stack([1400.0 - SPEED_M_S * t, np.zeros(n), np.full(n, -120.0)], axis=1)
    yaw = np.arctan2(np.gradient(lateral, t), SPEED_M_S)
    yaw_rate = np.gradient(yaw, t)
    euler = np.stack([np.zeros(n), np.zeros(n), yaw], axis=1)
    bearing = np.array(
        [bearing_from_body(rotation_body_from_ned(0.0, 0.0, yaw[k]) @ (intruder[k] - host[k])) for k in range(n)]
    )
    detected = (t >= 2.0) & (np.abs(bearing[:, 0]) < math.radians(55.0)) & (intruder[:, 0] > host[:, 0])
    modes = np.where(detected, "MONITOR", "IDLE").astype(object)
    active = saa_on & (t >= 8.0) & (t < 48.0)
    modes[active & (t < 36.0)] = "AVOID"
    modes[active & (t >= 36.0)] = "RETURN"
    nan2 = np.full((n, 2), np.nan)
    centre, q_dot, radius, a_rad = nan2.copy(), nan2.copy(), np.full(n, np.nan), np.full(n, np.nan)
    ellipse, qn = np.zeros(n, bool), nan2.copy()
    if saa_on:
        params = SAAParams()
        rate = np.gradient(bearing, t, axis=0)
        k0 = int(np.argmax(detected))
        for k in np.nonzero(detected)[0]:
            centre[k], q_dot[k] = bearing[k], rate[k]
            radius[k] = params.r0_rad + params.eps0_rad * (k - k0)
            ellipse[k] = bool(np.hypot(*rate[k]) > params.eps1_rad_s)
            speed = float(np.hypot(*rate[k]))
            a_rad[k] = radius[k] * (1.0 + params.alpha_s * speed) if ellipse[k] else radius[k]
            log_k = SimpleNamespace(
                envelope_centre_rad=centre,
                envelope_radius_rad=radius,
                envelope_q_dot_rad_s=q_dot,
                envelope_a_rad=a_rad,
                envelope_ellipse=ellipse,
            )
            qn[k] = envelope_shape_at(log_k, k).locate().nearest_rad
    else:
        modes[:] = "OFF"
    command = np.stack([np.zeros(n), yaw_rate], axis=1)
    achieved = np.concatenate([[0.0], yaw_rate[:-1]])  # one frame of lag
    rates = np.stack([np.zeros(n), np.zeros(n), achieved], axis=1)
    log = EncounterLog(
        t_s=t,
        host_position_ned_m=host,
        intruder_position_ned_m=intruder,
        host_euler_rad=euler,
        host_rates_rad_s=rates,
        host_airspeed_m_s=np.full(n, SPEED_M_S),
        host_alpha_rad=np.zeros(n),
        host_beta_rad=np.zeros(n),
        intruder_euler_rad=np.tile([0.0, 0.0, math.pi], (n, 1)),
        true_bearing_rad=bearing,
        detection_px=nan2.copy(),
        detection_false=np.zeros(n, bool),
        mode=[str(m_) for m_ in modes],
        saa_active=active,
        command_rad_s=command,
        saa_command_rad_s=np.where(active[:, None], command, 0.0),
        envelope_centre_rad=centre,
        envelope_q_dot_rad_s=q_dot,
        envelope_radius_rad=radius,
        envelope_a_rad=a_rad,
        envelope_b_rad=radius.copy(),
        envelope_ellipse=ellipse,
        forward_in_envelope=active.copy(),
        nearest_point_rad=qn,
        de_dt_hat_rad_s=nan2.copy(),
        surfaces={},
        path_origin_ned_m=np.array([0.0, 0.0, -120.0]),
        path_direction_ned=np.array([1.0, 0.0, 0.0]),
    )
    m = compute_metrics(log)
    outcome = Outcome.NMAC if m["nmac"] else Outcome.COMPLETED
    m["outcome"] = outcome.value
    return EncounterResult(scenario=_scenario(saa_on), saa_enabled=saa_on, outcome=outcome, log=log, metrics=m)


@pytest.fixture(scope="module")
def head_on():
    return head_on_result(True), head_on_result(False)


def _pdf_page_count(path: Path) -> int:
    return len(re.findall(rb"/Type\s*/Page(?!s)", path.read_bytes()))


def _line(fig, gid):
    lines = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]
    assert len(lines) == 1, f"expected one line with gid {gid!r}, found {len(lines)}"
    return lines[0]


def test_fixture_is_a_head_on_that_saa_resolves(head_on):
    on, off = head_on
    assert off.metrics["nmac"] and off.metrics["min_separation_m"] < 1.0
    assert not on.metrics["nmac"] and on.metrics["min_separation_m"] > 60.0


def test_report_writes_pdf_pages_and_pngs(head_on, tmp_path):
    on, off = head_on
    paths = write_encounter_report(on, off, tmp_path / "report.pdf", png_dir=tmp_path / "png")
    pdf, pngs = paths[0], paths[1:]
    assert pdf.exists() and _pdf_page_count(pdf) == len(ENCOUNTER_PAGES)
    assert len(pngs) == len(ENCOUNTER_PAGES)
    for png in pngs:
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, png


def test_report_without_baseline_and_without_pngs(head_on, tmp_path):
    on, _ = head_on
    paths = write_encounter_report(on, None, tmp_path / "on_only.pdf")
    assert paths == [tmp_path / "on_only.pdf"]
    assert _pdf_page_count(paths[0]) == len(ENCOUNTER_PAGES)


def test_separation_minimum_marker_is_the_metric(head_on):
    on, off = head_on
    fig = separation_figure(on, off)
    x, y = _line(fig, "min_marker").get_data()
    assert y[0] == pytest.approx(on.metrics["min_separation_m"], abs=1e-9)
    assert x[0] == pytest.approx(on.metrics["t_min_s"], abs=1e-9)
    sx, sy = _line(fig, "separation_on").get_data()
    assert np.min(sy) >= on.metrics["min_separation_m"] - 1e-9  # the refined minimum is at or below the samples


def test_plan_view_host_line_is_logged_east_north(head_on):
    on, off = head_on
    fig = plan_view_figure(on, off)
    x, y = _line(fig, "host_on").get_data()
    np.testing.assert_array_equal(x, on.log.host_position_ned_m[:, 1])
    np.testing.assert_array_equal(y, on.log.host_position_ned_m[:, 0])
    x_off, _ = _line(fig, "host_off").get_data()
    np.testing.assert_array_equal(x_off, off.log.host_position_ned_m[:, 1])


def test_envelope_snapshots_follow_the_paper(head_on):
    on, _ = head_on
    snaps = envelope_snapshots(on.log, 5)
    assert len(snaps) == 5
    assert snaps[0].label == "first detection" and snaps[1].label == "avoidance start"
    assert snaps[1].t_s == pytest.approx(on.metrics["avoid_start_s"])
    fig = envelope_figure(on)
    q_x, q_y = _line(fig, "q_track").get_data()
    np.testing.assert_allclose(q_x, np.degrees(on.log.envelope_centre_rad[:, 0]), equal_nan=True)
    fx, fy = _line(fig, "forward").get_data()
    assert (fx[0], fy[0]) == (0.0, 0.0)
    # L2, at avoidance start, contains the forward direction (that is what triggered the manoeuvre).
    shape = envelope_shape_at(on.log, snaps[1].index)
    assert shape.contains((0.0, 0.0))
    assert shape.semi_major_rad == pytest.approx(on.log.envelope_a_rad[snaps[1].index])


def test_figure_names_match_pages(head_on):
    on, off = head_on
    names = [name for name, _ in encounter_figures(on, off)]
    assert tuple(names) == ENCOUNTER_PAGES


KINEMATIC_HEAD_ON = {
    "scenario": {"name": "report_kinematic_head_on", "dynamics": "kinematic", "duration_s": 50.0, "seed": 3},
    "host": {
        "aircraft": "host_uav",
        "north_m": 0.0,
        "east_m": 0.0,
        "altitude_m": 150.0,
        "heading_deg": 0.0,
        "flight_path_deg": 0.0,
        "airspeed_m_s": 20.0,
    },
    "intruder": {
        "aircraft": "host_uav",
        "north_m": 1400.0,
        "east_m": 0.0,
        "altitude_m": 150.0,
        "heading_deg": 180.0,
        "flight_path_deg": 0.0,
        "airspeed_m_s": 20.0,
        "span_m": 2.0,
    },
}


def _kinematic_scenario():
    return scenario_from_mapping(KINEMATIC_HEAD_ON, source="tests/test_reports.py")


def test_report_from_a_flown_kinematic_encounter(tmp_path):
    scenario = _kinematic_scenario()
    on, off = run_encounter(scenario, saa_enabled=True), run_encounter(scenario, saa_enabled=False)
    paths = write_encounter_report(on, off, tmp_path / "flown.pdf", png_dir=tmp_path / "png")
    assert _pdf_page_count(paths[0]) == len(ENCOUNTER_PAGES)
    fig = separation_figure(on, off)
    assert _line(fig, "min_marker").get_data()[1][0] == pytest.approx(on.metrics["min_separation_m"])


def test_cli_helper_writes_only_when_asked(head_on, tmp_path):
    import argparse

    from reports.encounter_report import add_report_arguments, report_from_args

    parser = argparse.ArgumentParser()
    add_report_arguments(parser)
    on, off = head_on
    assert report_from_args(parser.parse_args([]), on, off, echo=None) == []
    said = []
    paths = report_from_args(parser.parse_args(["--report", str(tmp_path / "cli.pdf")]), on, off, echo=said.append)
    assert paths == [tmp_path / "cli.pdf"] and _pdf_page_count(paths[0]) == len(ENCOUNTER_PAGES)
    assert "cli.pdf" in said[0]
