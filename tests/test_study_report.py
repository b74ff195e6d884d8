"""The Monte Carlo study report: pages written, and drawn numbers equal to ``study.mc.stats.summarize``.

The results file is a real store (``study.mc.store.ResultStore``) filled with ``study.mc.runner.fly_one`` in this
process, with a stand-in flight function (``fake_fly``: metrics from the sampled CPA geometry, equipped arms
gaining separation with ``d_min_m``) so the test stays fast and its outcomes are known.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from reports.study_data import arms_of, swept_parameters
from reports.study_figures import arm_rates_figure, sensitivity_figure, separation_cdf_figure
from reports.study_report import write_study_report
from study.encounter import metrics as m
from study.mc.runner import fly_one
from study.mc.stats import summarize
from study.mc.store import ResultStore, load_results
from study.mc.studyfile import parse_study
from tests.test_reports import head_on_result

STUDY_TOML = """
[study]
name = "report-test"
seed = 11
encounters = 40
duration_after_cpa_s = 10.0
non_threatening_fraction = 0.25

[host]
aircraft = "host_uav"
position_ned_m = [0.0, 0.0, -120.0]
heading_rad = 0.0
flight_path_rad = 0.0
airspeed_m_s = 20.0

[encounter]
miss_horizontal_m = {dist = "uniform", low = -250.0, high = 250.0}
miss_vertical_m = {dist = "uniform", low = -40.0, high = 40.0}
time_to_cpa_s = 30.0
approach_bearing_rad = {dist = "uniform", low = -1.0, high = 1.0}
intruder_aircraft = "host_uav"
intruder_vertical_rate_m_s = 0.0
intruder_airspeed_m_s = 20.0

[non_threatening]
miss_horizontal_m = {dist = "uniform", low = 700.0, high = 900.0}

[flight]
dynamics = "kinematic"

[sweep]
mode = "grid"
[sweep.parameters]
"saa.d_min_m" = [100.0, 200.0, 400.0]
"""


def fake_fly(record, arm, seed):
    """Stand-in flight: the designed miss, widened by equipped arms (by d_min_m / 4 metres)."""
    g = record["geometry"]
    gain = arm["overrides"].get("saa.d_min_m", 150.0) / 4.0 if arm["saa_enabled"] else 0.0
    horizontal = abs(g["miss_horizontal_m"]) + gain
    vertical = abs(g["miss_vertical_m"])
    maneuvered = bool(arm["saa_enabled"]) and abs(g["miss_horizontal_m"]) < 750.0
    nmac = horizontal < m.NMAC_HORIZONTAL_M and vertical < m.NMAC_VERTICAL_M
    return {
        "min_separation_m": math.hypot(horizontal, vertical),
        "t_min_s": g["time_to_cpa_s"],
        "horizontal_sep_m": horizontal,
        "vertical_sep_m": vertical,
        "nmac": nmac,
        "lowc": horizontal < m.WELL_CLEAR_HORIZONTAL_M and vertical < m.WELL_CLEAR_VERTICAL_M,
        "maneuvered": maneuvered,
        "avoid_start_s": 10.0 if maneuvered else math.nan,
        "avoid_stop_s": 20.0 if maneuvered else math.nan,
        "n_switches": 1 if maneuvered else 0,
        "max_path_deviation_m": gain,
        "time_to_rejoin_s": 5.0 if maneuvered else math.nan,
        "outcome": "nmac" if nmac else "completed",
    }


@pytest.fixture(scope="module")
def results_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("study") / "results.sqlite"
    study = parse_study("report-test.toml", STUDY_TOML)
    with ResultStore(path) as store:
        store.initialise(study, resume=False)
        for index in range(study.n_encounters):
            for arm in study.arms:
                store.write_run(fly_one(study, index, arm, flight="tests.test_study_report:fake_fly"))
    return path


@pytest.fixture(scope="module")
def frames(results_path):
    df = load_results(results_path)
    return df, summarize(df)


def _pages(path) -> int:
    return len(re.findall(rb"/Type\s*/Page(?!s)", path.read_bytes()))


def _line(fig, gid):
    lines = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]
    assert len(lines) == 1, f"expected one line with gid {gid!r}, found {len(lines)}"
    return lines[0]


def test_the_sweep_is_found(frames):
    df, _ = frames
    sweeps = swept_parameters(arms_of(df))
    assert [s.parameter for s in sweeps] == ["saa.d_min_m"]
    assert sorted(sweeps[0].values) == [100.0, 200.0, 400.0]


def test_study_report_pages_and_pngs(results_path, tmp_path):
    reflown = [(head_on_result(True), head_on_result(False))]
    paths = write_study_report(results_path, tmp_path / "study.pdf", reflown, png_dir=tmp_path / "png")
    # summary, CDF, rates per arm, one sensitivity page, one failure map page (4 arms), one worst encounter
    assert _pages(paths[0]) == 6
    assert len(paths) == 7
    for png in paths[1:]:
        assert png.stat().st_size > 20_000, png


def test_study_report_without_reflown(results_path, tmp_path):
    paths = write_study_report(results_path, tmp_path / "plain.pdf", None)
    assert paths == [tmp_path / "plain.pdf"] and _pages(paths[0]) == 5


def test_risk_ratio_points_are_the_summary(frames):
    df, summary = frames
    fig = arm_rates_figure(summary)
    for _, row in summary[summary["arm_id"] != 0].iterrows():
        if math.isfinite(row["risk_ratio"]):
            x, _ = _line(fig, f"risk_ratio_arm{int(row['arm_id'])}").get_data()
            assert x[0] == pytest.approx(row["risk_ratio"])
        x, _ = _line(fig, f"nmac_arm{int(row['arm_id'])}").get_data()
        assert x[0] == pytest.approx(row["nmac_rate"])


def test_cdf_steps_through_every_threatening_run(frames):
    df, _ = frames
    fig = separation_cdf_figure(df)
    ok = df[(df["status"] == "ok") & df["threatening"].astype(bool)]
    for arm_id, runs in ok.groupby("arm_id"):
        x, y = _line(fig, f"cdf_arm{arm_id}").get_data()
        np.testing.assert_allclose(x[1:], np.sort(runs["min_separation_m"].to_numpy()))
        assert y[-1] == pytest.approx(1.0)


def test_sensitivity_points_follow_the_swept_value(frames):
    df, summary = frames
    sweep = swept_parameters(arms_of(df))[0]
    fig = sensitivity_figure(summary, sweep)
    x, y = _line(fig, "sens_min_separation_m_0").get_data()
    np.testing.assert_array_equal(x, [100.0, 200.0, 400.0])
    by_arm = summary.set_index("arm_id")
    order = sorted(zip(sweep.values, sweep.arm_ids, strict=True))
    expected = [by_arm.loc[a, "min_separation_m_p50"] for _, a in order]
    np.testing.assert_allclose(y, expected)
    assert np.all(np.diff(y) > 0)  # the fake flight widens the miss with d_min_m
