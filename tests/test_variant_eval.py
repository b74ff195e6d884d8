"""The variant evaluation's metrics (study.mc.variant_eval) against hand-computed numbers."""

import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from saa_core.camera import PinholeCamera
from study.mc.encounter_set import load_study
from study.mc.variant_eval import arm_options, evaluate, markdown, run_quantities

ARMS = ("unequipped", "variant", "baseline: fixed turn")


def _results():
    # 5 encounters, weights 1..4 (flux 1) and a fifth whose variant run failed.
    nmac = {"unequipped": [1, 1, 0, 0, 0], "variant": [0, 1, 1, 0, 0], "baseline: fixed turn": [1, 1, 0, 0, 1]}
    man = {"unequipped": [0] * 5, "variant": [1, 1, 1, 1, 1], "baseline: fixed turn": [1, 0, 0, 0, 0]}
    rows = []
    for i in range(5):
        for arm in ARMS:
            rows.append(
                dict(
                    encounter=i,
                    arm=arm,
                    weight=[1.0, 2.0, 3.0, 4.0, 9.0][i],
                    flux_weight_m_s=1.0,
                    nmac=bool(nmac[arm][i]),
                    maneuvered=bool(man[arm][i]),
                    near_2x=[True, True, True, False, True][i],
                    lowc=[True, True, False, False, True][i],
                    failed=(i == 4 and arm == "variant"),
                    first_detect_s=[20.0, 30.0, 50.5, 55.0, 0.0][i],
                    first_in_view_s=0.0,
                    t_cpa_s=60.0,
                    max_cross_track_m=10.0 * (i + 1) if arm == "variant" else 0.0,
                    rms_cross_track_m=1.0,
                    time_off_path_s=2.0,
                )
            )
    return pd.DataFrame(rows)


def test_weighted_rates_ratios_induced_and_false_manoeuvres_by_hand():
    t = evaluate(_results(), replicates=500).set_index("arm")
    v, u = t.loc["variant"], t.loc["unequipped"]
    assert v["n"] == 4 and v["failed"] == 1 and t.loc["baseline: fixed turn", "failed"] == 0
    assert v["ess"] == pytest.approx(10.0**2 / 30.0)
    assert u["p_nmac"] == pytest.approx(3 / 10) and v["p_nmac"] == pytest.approx(5 / 10)
    assert v["rr"] == pytest.approx(5 / 3) and v["rr_fixed"] == pytest.approx(5 / 3)
    assert u["rr"] == u["rr_lo"] == u["rr_hi"] == 1.0  # paired: every resample gives exactly 1
    assert v["induced_count"] == 1 and v["p_induced"] == pytest.approx(3 / 10)
    assert u["induced_count"] == 0
    # Only encounter 3 was not a threat unequipped (never inside twice the NMAC cylinder): the variant manoeuvred
    # there; encounters 2 and 3 kept well clear.
    assert (v["false_man_k"], v["false_man_n"]) == (1, 1) and v["p_false_man"] == 1.0
    assert (v["false_man_wc_k"], v["false_man_wc_n"]) == (2, 2)
    assert t.loc["baseline: fixed turn", "false_man_k"] == 0
    assert v["max_cross_track_m"] == pytest.approx((10 + 40 + 90 + 160) / 10)
    assert v["rr_lo"] <= v["rr"] <= v["rr_hi"]


def test_the_seen_10s_subset_is_chosen_on_the_unequipped_flight():
    t = evaluate(_results(), subset="view_10s", replicates=200).set_index("arm")
    # Encounters 0 and 1 were first detected >= 10 s before the closest approach (20 s and 30 s against 60 s).
    assert t.loc["variant", "n"] == 2
    assert t.loc["variant", "p_nmac"] == pytest.approx(2 / 3) and t.loc["variant", "rr"] == pytest.approx(2 / 3)
    assert evaluate(_results(), subset="fov_10s", replicates=10)["n"].iloc[0] == 4
    assert "| variant | 2 (1.8) | 1 |" in markdown(t.reset_index())
    with pytest.raises(ValueError, match="subset must be"):
        evaluate(_results(), subset="some")


def test_path_deviation_and_view_times_of_one_flight():
    # The host bows out to 100 m east of its north-bound path and back: max 100 m, RMS 100/sqrt(2) m, and more
    # than 15 m off for the share of the time with sin > 0.15.
    n, duration = 20001, 100.0
    t = np.linspace(0.0, duration, n)
    east = 100.0 * np.sin(math.pi * t / duration)
    host = np.column_stack([20.0 * t, east, np.full(n, -300.0)])
    az = np.where(t >= 30.0, 0.1, 2.5)  # in front of the camera from 30 s on
    detection = np.full((n, 2), np.nan)
    detection[t >= 42.0] = (960.0, 540.0)
    false = np.zeros(n, bool)
    false[(t >= 35.0) & (t < 42.0)] = True  # false alarms do not count as a detection
    detection[false] = (10.0, 10.0)
    log = SimpleNamespace(
        t_s=t,
        intruder_position_ned_m=host + (0.0, 400.0, -40.0),
        true_bearing_rad=np.column_stack([az, np.zeros(n)]),
        detection_px=detection,
        detection_false=false,
        host_position_ned_m=host,
        path_origin_ned_m=np.array([0, 0, -300.0]),
        path_direction_ned=np.array([1.0, 0.0, 0.0]),
        wind_ned_m_s=np.zeros(3),
        path_waypoints_ned_m=None,
    )
    res = SimpleNamespace(log=log, metrics=SimpleNamespace(t_min_s=55.0, n_switches=3, avoid_start_s=44.0))
    q = run_quantities(res, PinholeCamera())
    assert q["first_in_view_s"] == pytest.approx(30.0, abs=0.01)
    assert q["first_detect_s"] == pytest.approx(42.0, abs=0.01)
    assert q["max_cross_track_m"] == pytest.approx(100.0, abs=1e-3)
    assert q["rms_cross_track_m"] == pytest.approx(100.0 / math.sqrt(2.0), rel=1e-3)
    assert q["time_off_path_s"] == pytest.approx(duration * (1.0 - 2.0 * math.asin(0.15) / math.pi), abs=0.02)
    assert not q["near_2x"]  # 400 m beside it: outside 1000 ft
    log.intruder_position_ned_m = host + (0.0, 250.0, -40.0)  # inside 1000 ft and 200 ft at once
    assert run_quantities(res, PinholeCamera())["near_2x"]


def test_the_shipped_study_files_load_with_their_options():
    for name in ("variant-eval-tune", "variant-eval"):
        path = f"study/studies/{name}.toml"
        study = load_study(path)
        assert study.arms[0].name == "unequipped" and not study.arms[0].saa
        assert any(a.name.startswith("variant: looming") for a in study.arms)
        assert all(isinstance(v, dict) for v in arm_options(path).values())
    assert load_study("study/studies/variant-eval.toml").seed != load_study("study/studies/variant-eval-tune.toml").seed


def _reduced(n_encounters, arm_names=None):
    import dataclasses

    from study.mc.variant_eval import fly

    path = "study/studies/variant-eval.toml"
    study = load_study(path)
    if arm_names is not None:
        study = dataclasses.replace(study, arms=tuple(a for a in study.arms if a.name in arm_names))
    return study, fly(study, arm_options(path), 0, n_encounters, None, log=open("/dev/null", "w"))  # noqa: SIM115


def test_reduced_evaluation_flies_the_report_set():
    """The report study's first encounter, unequipped, the paper's skid arm and the looming variant: every run
    completes, the unequipped closest approach is the designed one within the GA intruder's tracking error, and
    the table is built from it."""
    from study.encounter.metrics import closest_approach
    from study.mc.encounter_set import encounter_scenario, encounters_of

    arms = ("unequipped", "paper (reference reading, skid)", "variant: looming")
    study, res = _reduced(1, arms)
    assert list(res["arm"]) == list(arms) and not res["failed"].any(), res.to_dict("records")
    enc = encounters_of(study, 1)[0]
    _, track = encounter_scenario(study.base, enc, 0)
    t = np.arange(0.0, track.t_s[-1], 0.1)
    rel = np.array([track.position(x) for x in t]) - enc.host_position_ned_m(t)
    unequipped = res.iloc[0]
    assert unequipped["min_separation_m"] == pytest.approx(closest_approach(t, rel).separation_m, abs=60.0)
    assert unequipped["max_cross_track_m"] < 1.0 and unequipped["time_off_path_s"] == 0.0  # it flies its path
    table = evaluate(res, replicates=50).set_index("arm")
    assert table.loc["unequipped", "rr"] == 1.0 and table.loc["variant: looming", "n"] == 1


@pytest.mark.slow
def test_long_evaluation_of_the_report_set():
    """Ten encounters, every arm: no failed run, and each arm's ratio lies inside its own interval."""
    _, res = _reduced(10)
    assert not res["failed"].any()
    for subset in ("all", "view_10s"):
        t = evaluate(res, subset=subset, replicates=500)
        ok = t["rr"].notna()
        assert ((t.loc[ok, "rr_lo"] <= t.loc[ok, "rr"] + 1e-12) & (t.loc[ok, "rr"] <= t.loc[ok, "rr_hi"] + 1e-12)).all()
