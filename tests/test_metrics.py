import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from study.encounter import metrics
from tests.conftest import HEAD_ON_SCENARIO


def _straight(t, p0, v):
    return p0[None, :] + t[:, None] * v[None, :]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-2000, 2000), min_size=3, max_size=3),
    st.lists(st.floats(-60, 60), min_size=3, max_size=3),
)
def test_closest_approach_matches_closed_form_cpa_of_straight_lines(p0, v):
    p0, v = np.array(p0), np.array(v)
    if np.linalg.norm(v) < 1e-3:
        return
    t = np.arange(0.0, 60.0, 0.1)
    approach = metrics.closest_approach(t, _straight(t, p0, v))
    t_cpa = float(np.clip(-(p0 @ v) / (v @ v), 0.0, t[-1]))
    p_cpa = p0 + t_cpa * v
    assert abs(approach.separation_m - np.linalg.norm(p_cpa)) < 1e-6 * (1 + np.linalg.norm(p0))
    if np.linalg.norm(p_cpa) > 1.0:  # time is only well defined away from a flat minimum
        assert abs(approach.t_s - t_cpa) < 1e-3 * (1 + t_cpa)
    assert abs(approach.horizontal_m - np.hypot(p_cpa[0], p_cpa[1])) < 1e-5 * (1 + np.linalg.norm(p0))


def test_closest_approach_between_samples_is_not_missed():
    # Head-on at 40 m/s closure, exact collision halfway between two 10 Hz samples.
    t = np.arange(0.0, 10.0, 0.1)
    rel = _straight(t, np.array([202.0, 0.0, 0.0]), np.array([-40.0, 0.0, 0.0]))
    approach = metrics.closest_approach(t, rel)
    assert approach.separation_m < 1e-9
    assert abs(approach.t_s - 202.0 / 40.0) < 1e-9
    raw = np.min(np.linalg.norm(rel, axis=1))
    assert raw > 1.9  # what plain sampling would report


def test_nmac_and_well_clear_cylinders():
    t = np.arange(0.0, 20.0, 0.1)
    # Passes 140 m to the side, 20 m below: inside NMAC (152.4 m, 30.48 m) at CPA.
    rel = _straight(t, np.array([400.0, 140.0, 20.0]), np.array([-40.0, 0.0, 0.0]))
    assert metrics.cylinder_violated(rel, metrics.NMAC_HORIZONTAL_M, metrics.NMAC_VERTICAL_M)
    # Same pass 35 m below: outside NMAC vertically, inside well clear.
    rel = _straight(t, np.array([400.0, 140.0, 35.0]), np.array([-40.0, 0.0, 0.0]))
    assert not metrics.cylinder_violated(rel, metrics.NMAC_HORIZONTAL_M, metrics.NMAC_VERTICAL_M)
    # Inside horizontally early (still 40 m above), inside vertically late (already 500 m away): never both at once.
    rel = _straight(t, np.array([100.0, 0.0, -40.0]), np.array([40.0, 0.0, 4.0]))
    assert np.any(np.hypot(rel[:, 0], rel[:, 1]) < metrics.NMAC_HORIZONTAL_M)
    assert np.any(np.abs(rel[:, 2]) < metrics.NMAC_VERTICAL_M)
    assert not metrics.cylinder_violated(rel, metrics.NMAC_HORIZONTAL_M, metrics.NMAC_VERTICAL_M)
    assert metrics.cylinder_violated(rel, metrics.WELL_CLEAR_HORIZONTAL_M, metrics.WELL_CLEAR_VERTICAL_M)


def _violated_resampling_every_interval(rel, horizontal_m, vertical_m):
    """The check re-sampling every interval (what cylinder_violated did before it skipped the far ones)."""
    frac = np.linspace(0.0, 1.0, 21)[:-1]
    p = (rel[:-1, None, :] + frac[None, :, None] * np.diff(rel, axis=0)[:, None, :]).reshape(-1, 3)
    p = np.vstack([p, rel[-1:]])
    return bool(np.any((np.hypot(p[:, 0], p[:, 1]) < horizontal_m) & (np.abs(p[:, 2]) < vertical_m)))


@settings(max_examples=100, deadline=None)
@given(
    st.floats(100.0, 600.0),
    st.floats(-0.05, 0.05),
    st.floats(-40.0, 40.0),
    st.floats(0.0, 2 * np.pi),
    st.floats(60.0, 120.0),
    st.floats(-3.0, 3.0),
    st.floats(0.0, 0.099),
)
def test_cylinder_check_skipping_far_intervals_equals_resampling_every_interval(
    miss_m, graze_m, dz_m, angle, speed, vz, t0
):
    # straight passes sampled at 10 Hz from an offset start; one cylinder is grazed (radius = miss + graze_m): the
    # chord inside it is shorter than a sampling interval, so only the re-sampling between samples can find it
    t = t0 + np.arange(0.0, 30.0, 0.1)
    c, s = np.cos(angle), np.sin(angle)
    cpa = np.array([-s * miss_m, c * miss_m, dz_m])
    rel = cpa[None, :] + (t - 15.0)[:, None] * np.array([c * speed, s * speed, vz])[None, :]
    for h_m, v_m in (
        (metrics.NMAC_HORIZONTAL_M, metrics.NMAC_VERTICAL_M),
        (metrics.WELL_CLEAR_HORIZONTAL_M, metrics.WELL_CLEAR_VERTICAL_M),
        (miss_m + graze_m, abs(dz_m) + 50.0),
        (miss_m + graze_m, abs(dz_m) + 1e-3),
    ):
        assert metrics.cylinder_violated(rel, h_m, v_m) == _violated_resampling_every_interval(rel, h_m, v_m)


def test_avoidance_intervals_and_switches():
    t = np.arange(10) * 0.5
    active = np.array([0, 0, 1, 1, 0, 0, 1, 1, 1, 0], dtype=bool)
    assert metrics.avoidance_intervals(t, active) == [(1.0, 2.0), (3.0, 4.5)]
    modes = ["MONITOR", "AVOID", "RETURN", "AVOID", "RETURN", "DONE"]
    assert metrics.count_mode_switches(modes) == 3
    # a new envelope after DONE starts in AVOID: not a switch from the previous envelope's RETURN
    modes = ["MONITOR", "AVOID", "RETURN", "DONE", "IDLE", "MONITOR", "AVOID", "DONE"]
    assert metrics.count_mode_switches(modes) == 1


def test_path_deviation_and_rejoin():
    t = np.arange(0.0, 30.0, 1.0)
    north = 20.0 * t
    east = np.where((t > 5) & (t < 15), 50.0 * np.sin(np.pi * (t - 5) / 10), 0.0)
    pos = np.stack([north, east, np.full_like(t, -300.0)], axis=1)
    dev = metrics.path_deviation_m(pos, np.array([0.0, 0.0, -300.0]), np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(dev, np.abs(east), atol=1e-9)
    # deviation is above 5 m until t = 15 (sin > 0.1 for t - 5 in (0.32, 9.68)); back for good at t = 15
    assert metrics.time_to_rejoin_s(t, dev, after_s=10.0, tolerance_m=5.0) == 5.0


CROSSWIND = HEAD_ON_SCENARIO + "\n[atmosphere]\nwind_east_m_s = 4.0\n"


def test_timeseries_path_deviation_is_the_stored_metric_in_wind():
    """In a 4 m/s crosswind the planned path drifts with the air mass: the exported deviation is measured from the
    drifting line (as the stored metric is), not from the ground line, which the host leaves by 4 m/s * t."""
    import tomllib

    from study.encounter.engine import run_encounter
    from study.encounter.scenario import scenario_from_mapping
    from study.mc.refly import timeseries

    result = run_encounter(scenario_from_mapping(tomllib.loads(CROSSWIND), source="crosswind"))
    log, ts = result.log, timeseries(result)
    # independent: the line runs north through the start; off it = east drift-corrected and height change
    expected = np.hypot(log.host_position_ned_m[:, 1] - 4.0 * log.t_s, log.host_position_ned_m[:, 2] + 300.0)
    np.testing.assert_allclose(ts["path_deviation_m"], expected, atol=1e-9)
    assert ts["path_deviation_m"].max() == result.metrics["max_path_deviation_m"]
    assert result.metrics["maneuvered"] and result.metrics["max_path_deviation_m"] > 5.0
