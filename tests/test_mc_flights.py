"""The flight adapter on the kinematic reference, and flight functions used by the other study tests."""

import math
import time

import numpy as np
import pytest

from study.errors import AircraftDiverged
from study.mc.flight import METRICS, fly, saa_params
from study.mc.sampling import sample_encounter
from study.mc.studyfile import parse_study

LEVEL_STUDY = """
[study]
seed = 11
encounters = 10
duration_after_cpa_s = 10.0
[host]
aircraft = "host_uav"
position_ned_m = [0.0, 0.0, -120.0]
heading_rad = 0.3
airspeed_m_s = 20.0
[encounter]
miss_horizontal_m = {dist = "uniform", low = -100.0, high = 100.0}
miss_vertical_m = {dist = "uniform", low = -20.0, high = 20.0}
time_to_cpa_s = {dist = "uniform", low = 12.0, high = 20.0}
relative_heading_rad = {dist = "uniform", low = 2.0, high = 4.0}
intruder_aircraft = "host_uav"
intruder_airspeed_m_s = 20.0
intruder_vertical_rate_m_s = 0.0
"""


# --- flight functions for the runner tests (importable by Dask workers as tests.test_mc_flights:...) ---------
def raising_fly(record, arm, seed):
    """Odd encounters 'diverge' in the equipped arms; the others return simple deterministic metrics."""
    i = record["encounter_index"]
    if i % 2 == 1 and arm["saa_enabled"]:
        raise AircraftDiverged("host", 12.5, f"test divergence in encounter {i}")
    return fake_fly(record, arm, seed)


def fake_fly(record, arm, seed):
    """Metrics computed from the record and the seed only: cheap, deterministic, different per run."""
    g = record["geometry"]
    sep = math.hypot(g["miss_horizontal_m"], g["miss_vertical_m"]) * (1.0 + 0.1 * arm["arm_id"])
    rng = np.random.default_rng(seed)
    return {
        "min_separation_m": sep,
        "t_min_s": g["time_to_cpa_s"],
        "horizontal_sep_m": abs(g["miss_horizontal_m"]),
        "vertical_sep_m": abs(g["miss_vertical_m"]),
        "nmac": sep < 40.0,
        "lowc": True,
        "maneuvered": bool(arm["saa_enabled"]),
        "avoid_start_s": math.nan,
        "avoid_stop_s": math.nan,
        "n_switches": int(rng.integers(0, 5)),
        "max_path_deviation_m": float(rng.uniform(0, 100)),
        "time_to_rejoin_s": math.nan,
        "outcome": "completed",
        "noise": float(rng.normal()),
    }


def slow_fly(record, arm, seed):
    """The real kinematic flight, slowed down so a test can kill the study half way."""
    time.sleep(0.25)
    return fly(record, arm, seed)


# --- tests -----------------------------------------------------------------------------------------------------
def test_unequipped_kinematic_flight_meets_the_sampled_cpa():
    s = parse_study("level.toml", LEVEL_STUDY)
    unequipped = s.arms[0]
    for i in range(3):
        rec = sample_encounter(s, i)
        g = rec["geometry"]
        out = fly(rec, unequipped, rec["flight_seed"])
        assert set(METRICS) <= set(out)
        # level straight lines: the 3-D CPA is the sampled one (closest_approach refines inside the 0.1 s frames)
        assert out["t_min_s"] == pytest.approx(g["time_to_cpa_s"], abs=1e-6)
        assert out["min_separation_m"] == pytest.approx(
            math.hypot(g["miss_horizontal_m"], g["miss_vertical_m"]), abs=1e-6
        )
        assert out["horizontal_sep_m"] == pytest.approx(abs(g["miss_horizontal_m"]), abs=1e-6)
        assert out["maneuvered"] is False and math.isnan(out["avoid_start_s"])
        assert out["max_path_deviation_m"] == pytest.approx(0.0, abs=1e-6)
        nmac = abs(g["miss_horizontal_m"]) < 152.4 and abs(g["miss_vertical_m"]) < 30.48
        assert out["nmac"] == nmac and out["outcome"] == ("nmac" if nmac else "completed")


def test_equipped_flight_manoeuvres_and_is_reproducible():
    s = parse_study("level.toml", LEVEL_STUDY)
    rec = sample_encounter(s, 0)
    a = fly(rec, s.arms[1], rec["flight_seed"])
    b = fly(rec, s.arms[1], rec["flight_seed"])
    assert a == pytest.approx(b, nan_ok=True) and repr(a) == repr(b)
    assert a["maneuvered"] is True and a["avoid_start_s"] < rec["geometry"]["time_to_cpa_s"]
    assert a["max_path_deviation_m"] > 1.0


def test_arm_overrides_reach_the_saa_parameters():
    p = saa_params({"overrides": {"saa.r0_rad": 0.05, "saa.lambda1_1_s": 0.3, "sensor.frame_rate_hz": 20.0}})
    assert (p.r0_rad, p.lambda1_1_s, p.saa_rate_hz) == (0.05, 0.3, 20.0)


def dying_fly(record, arm, seed):
    """Kills its own worker process the first time it flies encounter 1 / arm 1 (a crashed worker), then flies
    normally; the marker file (in the folder named by SAA_TEST_DIE_DIR) records that it died once."""
    import os
    from pathlib import Path

    marker = Path(os.environ["SAA_TEST_DIE_DIR"]) / "died-once"
    if record["encounter_index"] == 1 and arm["arm_id"] == 1 and not marker.exists():
        marker.write_text(str(os.getpid()))
        os._exit(17)  # no cleanup, no exception: the process is simply gone
    return fake_fly(record, arm, seed)
