"""Track / encounter-set files round-trip; MIT LL trajectory CSV imports into the local frame with the right scale."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from study.airspace.pairing import PairingDesign, sample_encounters
from study.airspace.uncor import FT_M, KT_M_S, UncorrelatedModel
from study.encounter.track_file import (
    ENCOUNTER_COLUMNS,
    TrackFileError,
    read_encounters,
    read_mitll_trajectory,
    read_tracks,
    write_encounters,
)

WGS84_A_M, WGS84_E2 = 6378137.0, 6.69437999014e-3


@pytest.fixture(scope="module")
def encounters():
    return sample_encounters(UncorrelatedModel("fwse"), PairingDesign(), seed=9, n=4)


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_encounter_set_round_trip(tmp_path, encounters, ext):
    path = write_encounters(encounters, tmp_path / f"set.{ext}")
    back = read_encounters(path)
    assert len(back) == len(encounters)
    tol = 1e-5 if ext == "csv" else 0.0
    for a, b in zip(encounters, back, strict=True):
        for name in ENCOUNTER_COLUMNS:
            assert getattr(b, name) == pytest.approx(getattr(a, name), abs=tol)
        np.testing.assert_allclose(b.intruder.position_ned_m, a.intruder.position_ned_m, atol=tol)
        np.testing.assert_allclose(b.intruder.turn_rate_rad_s, a.intruder.turn_rate_rad_s, atol=tol)
    tracks = read_tracks(path)
    assert sorted(tracks) == list(range(len(encounters)))


def test_minimal_track_file_derives_rates(tmp_path):
    """Only the five required columns: speed, heading and rates come from the positions."""
    t = np.arange(5.0)
    df = pd.DataFrame(
        {"encounter_id": 3, "time_s": t, "north_m": 30.0 * t, "east_m": 40.0 * t, "altitude_m": 100.0 + 2.0 * t}
    )
    df.to_csv(tmp_path / "min.csv", index=False)
    tr = read_tracks(tmp_path / "min.csv")[3]
    np.testing.assert_allclose(tr.airspeed_m_s, math.sqrt(50.0**2 + 2.0**2))
    np.testing.assert_allclose(tr.heading_rad, math.atan2(40.0, 30.0))
    np.testing.assert_allclose(tr.vertical_rate_m_s, 2.0)


def test_bad_files_named(tmp_path):
    pd.DataFrame({"encounter_id": [0, 0], "time_s": [0.0, 1.0], "north_m": [0.0, 1.0]}).to_csv(
        tmp_path / "a.csv", index=False
    )
    with pytest.raises(TrackFileError, match=r"a.csv: missing column\(s\) east_m, altitude_m"):
        read_tracks(tmp_path / "a.csv")
    pd.DataFrame(
        {
            "encounter_id": [0, 0],
            "time_s": [0.0, 0.0],
            "north_m": [0.0, 1.0],
            "east_m": [0.0, 0.0],
            "altitude_m": [1.0, 1.0],
        }
    ).to_csv(tmp_path / "b.csv", index=False)
    with pytest.raises(TrackFileError, match="b.csv: column time_s: need >= 2 samples per track, strictly"):
        read_tracks(tmp_path / "b.csv")
    with pytest.raises(TrackFileError, match="unknown extension '.txt'"):
        read_tracks(tmp_path / "c.txt")


def test_mitll_trajectory_import(tmp_path):
    """A northbound 200 kt track written the way MIT LL's files are (lat/lon deg, alt ft, speed kt, dh ft/min):
    latitude steps from the WGS-84 meridional radius; the importer must give 1 s steps equal to the speed column,
    and the altitude in metres."""
    lat0 = 42.0
    speed_kt, dh_fpm = 200.0, 600.0
    v = speed_kt * KT_M_S
    phi = math.radians(lat0)
    m_radius = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * math.sin(phi) ** 2) ** 1.5
    n = 30
    t = np.arange(n, dtype=float)
    horiz = math.sqrt(v**2 - (dh_fpm * FT_M / 60) ** 2)
    lat = lat0 + np.degrees(horiz * t / m_radius)
    df = pd.DataFrame(
        {
            "ID": 7,
            "Time": t,
            "lat": lat,
            "lon": -71.0,
            "alt_AGL_ft": 2000.0 + dh_fpm / 60 * t,
            "speed_kts": speed_kt,
            "heading_deg": 0.0,
            "dh_fpm": dh_fpm,
        }
    )
    df.to_csv(tmp_path / "7.csv", index=False)
    tr = read_mitll_trajectory(tmp_path / "7.csv")[7]
    step = np.diff(tr.position_ned_m, axis=0)
    np.testing.assert_allclose(step[:, 0], horiz, rtol=2e-4)  # the meridional radius changes over 1.6 km
    np.testing.assert_allclose(step[:, 1], 0.0, atol=0.05)
    np.testing.assert_allclose(tr.altitude_m, (2000.0 + dh_fpm / 60 * t) * FT_M, atol=1e-9)
    np.testing.assert_allclose(tr.airspeed_m_s, v)
    np.testing.assert_allclose(tr.vertical_rate_m_s, dh_fpm * FT_M / 60)
    df.drop(columns=["dh_fpm"]).to_csv(tmp_path / "8.csv", index=False)
    with pytest.raises(TrackFileError, match=r"8.csv: no column for vertical_rate_fpm \(accepted: dh_fpm"):
        read_mitll_trajectory(tmp_path / "8.csv")
