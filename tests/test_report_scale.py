"""The encounter report's 3-D trajectories are to scale (one metre as long on every axis), and its time series
tell the avoidance the table counts apart from the SAA flying on after the intruder is lost."""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest

from reports.timeseries import AFTER_LOSS_LABEL, AVOIDING_LABEL, separation_figure
from reports.trajectories import trajectory_3d_figure
from study.encounter.engine import run_encounter
from study.encounter.scenario import load_scenario


@pytest.fixture(scope="module")
def head_on():
    sc = dataclasses.replace(load_scenario("paper-1-head-on"), dynamics="kinematic")
    return run_encounter(sc, saa_enabled=True), run_encounter(sc, saa_enabled=False)


def test_the_3d_trajectory_figure_has_equal_scale_on_every_axis(head_on):
    on, off = head_on
    fig = trajectory_3d_figure(on, off)
    ax = fig.axes[0]
    ranges = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
    box = np.asarray(ax.get_box_aspect(), dtype=float)
    metres_per_unit = ranges / box
    assert np.allclose(metres_per_unit, metres_per_unit[0], rtol=1e-9)
    # The kinematic head-on is flown level: its altitude changes by metres against ~1 km of track, and the axis
    # shows that (15 % of the largest span, a padded range) instead of stretching it to the box.
    altitude = -np.asarray(on.log.host_position_ned_m)[:, 2]
    assert np.ptp(altitude) < 0.05 * ranges.max() and ranges[2] == pytest.approx(0.15 * ranges.max())
    plt.close(fig)


def test_the_shading_tells_the_counted_avoidance_from_the_flight_after_the_loss(head_on):
    on, off = head_on
    log = on.log
    assert log.saa_after_loss is not None and log.saa_after_loss.any()  # the reference reading's heading hold
    fig = separation_figure(on, off)
    labels = {t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()}
    assert {AVOIDING_LABEL, AFTER_LOSS_LABEL} <= labels
    # The solid shading ends at the table's avoidance stop.
    spans = [p for p in fig.axes[0].patches if p.get_label() == AVOIDING_LABEL or p.get_alpha() == 0.45]
    right = max(p.get_x() + p.get_width() for p in spans)
    assert right == pytest.approx(on.metrics["avoid_stop_s"])
    plt.close(fig)
