"""Studies over MIT LL encounter sets: the study file, the weighted paired statistics, and a reduced flight."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.encounter.metrics import closest_approach
from study.mc.encounter_set import (
    EncounterStudyError,
    encounter_scenario,
    encounters_of,
    fly,
    load_study,
    summarise,
)

ROOT = Path(__file__).resolve().parent.parent
UNCOR = ROOT / "study" / "studies" / "uncor.toml"


def test_shipped_study_loads():
    s = load_study(UNCOR)
    assert [a.name for a in s.arms][:2] == ["unequipped", "skid"]
    assert not s.arms[0].saa and all(a.saa for a in s.arms[1:])
    assert len(s.arms) == 6 and s.model == "fwse" and s.conditioning.airspace_class == "O"


def test_an_arm_can_fly_another_sensor_profile():
    """variant-eval-faithful.toml: every arm's camera is the faithful profile without the base's 900 m cap, the rest
    of the scenario the base's."""
    study = load_study(ROOT / "study" / "studies" / "variant-eval-faithful.toml")
    for arm in study.arms:
        flown = arm.apply(study.base)
        assert flown.sensor.profile == "faithful" and study.base.sensor.profile == "realistic"
        assert flown.sensor.max_detection_range_m == math.inf and study.base.sensor.max_detection_range_m == 900.0
        assert dataclasses.replace(flown.sensor, profile="realistic", max_detection_range_m=900.0) == study.base.sensor


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('[encounters]\nsource = "x"\n', 'source = \'x\'; allowed "mitll-uncor", "table"'),
        ('[encounters]\nn = 0\n[[arm]]\nname = "u"\nsaa = false\n', r"n = 0; allowed an integer 1-1000000"),
        ('[[arm]]\nname = "skid"\n', "the first \\[\\[arm\\]\\] must be the unequipped one"),
        ('[[arm]]\nname = "u"\nsaa = false\noverrides = {speed = 3}\n', "override 'speed'; allowed turn_mode"),
        ('[[arm]]\nname = "u"\nsaa = false\noverrides = {profile = "nope"}\n', r"\[\[arm\]\] 'u': profile: .*nope"),
    ],
)
def test_bad_study_files(tmp_path, text, match):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(EncounterStudyError, match=match):
        load_study(p)


def synthetic(n=400, seed=0):
    """Two arms on n encounters with known weights; equipped halves the NMACs of the unequipped arm."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.2, 3.0, n)
    flux = rng.uniform(30.0, 90.0, n)
    y0 = rng.random(n) < 0.4
    y1 = y0 & (rng.random(n) < 0.5)
    rows = []
    for i in range(n):
        for arm, y in (("unequipped", y0[i]), ("skid", y1[i])):
            rows.append(
                dict(
                    encounter=i,
                    arm=arm,
                    weight=w[i],
                    flux_weight_m_s=flux[i],
                    failed=False,
                    nmac=bool(y),
                    lowc=True,
                    in_view=bool(i % 4),
                )
            )
    return pd.DataFrame(rows), w * flux, y0, y1


def test_weighted_paired_statistics():
    df, w, y0, y1 = synthetic()
    s = summarise(df, seed=1).set_index("arm")
    assert s.loc["unequipped", "p_nmac"] == pytest.approx(np.sum(w * y0) / np.sum(w))
    assert s.loc["skid", "rr_nmac"] == pytest.approx(np.sum(w * y1) / np.sum(w * y0))
    assert s.loc["skid", "ess"] == pytest.approx(np.sum(w) ** 2 / np.sum(w**2))
    assert s.loc["skid", "n"] == 400 and s.loc["skid", "never_in_view"] == pytest.approx(0.25)
    lo, hi = s.loc["skid", "rr_nmac_lo"], s.loc["skid", "rr_nmac_hi"]
    assert lo < s.loc["skid", "rr_nmac"] < hi and hi - lo < 0.3
    assert s.loc["unequipped", "rr_nmac"] == 1.0 and s.loc["skid", "p_lowc"] == 1.0


def test_paired_interval_covers_the_truth():
    """Over 40 synthetic studies the 95 % paired bootstrap interval of the risk ratio covers the true 0.5 about 95 %
    of the time (a bound a wrong, unpaired or unweighted interval fails: those are far too wide or off)."""
    cover = 0
    for k in range(40):
        df, *_ = synthetic(n=300, seed=100 + k)
        s = summarise(df, seed=k, replicates=500).set_index("arm")
        cover += s.loc["skid", "rr_nmac_lo"] <= 0.5 <= s.loc["skid", "rr_nmac_hi"]
    assert 33 <= cover <= 40


def test_failed_runs_leave_the_encounter_out_of_every_arm():
    df, *_ = synthetic(n=50)
    df.loc[(df["encounter"] == 3) & (df["arm"] == "skid"), "failed"] = True
    s = summarise(df).set_index("arm")
    assert s.loc["skid", "n"] == 49 and s.loc["unequipped", "n"] == 49
    assert s.loc["skid", "failed"] == 1 and s.loc["unequipped", "failed"] == 0


def test_reduced_study_flies():
    """One MIT LL encounter, unequipped, through the engine with the JSBSim GA intruder on its track: the flown
    closest approach is the designed one within the tracking error (aircraft/README.md)."""
    study = load_study(UNCOR)
    study = type(study)(**{**study.__dict__, "arms": study.arms[:1]})
    enc = encounters_of(study, 1)
    res = fly(study, enc, log=open("/dev/null", "w"))  # noqa: SIM115
    assert not res["failed"].any(), res.to_dict("records")
    scenario, track = encounter_scenario(study.base, enc[0], 0)
    t = np.arange(0.0, track.t_s[-1], 0.1)
    rel = np.array([track.position(x) for x in t]) - enc[0].host_position_ned_m(t)
    designed = closest_approach(t, rel)
    assert res.loc[0, "min_separation_m"] == pytest.approx(designed.separation_m, abs=60.0)
    assert math.isfinite(res.loc[0, "horizontal_sep_m"]) and res.loc[0, "intruder_model"] == scenario.intruder.aircraft
