"""The extended false-track count: exposure as the profile states it, resuming without re-counting, chunks that are
the calibration's own measurement on their seeds, and pooling with the profile's own count (closed-form bound at 0)."""

from __future__ import annotations

import json
import math

import pytest

from study.world.sensing.calibration import false_track_count as ftc
from study.world.sensing.calibration.calibrate import measure_false_alarms
from study.world.sensing.sensor_profile import load_profile


def test_exposure_matches_the_profile_measurement():
    m = load_profile("realistic").false_tracks_measured["blue_sky"]
    assert ftc.exposure_h(m.frames) == pytest.approx(m.exposure_h, rel=1e-7)
    # 2.2 full-frame hours, the exposure at which 0 onsets bound the rate by 1.7 per hour, are 2.5 M window frames
    assert ftc.exposure_h(2_505_000) == pytest.approx(2.2, rel=1e-3)


def test_chunks_resume_and_are_the_calibration_measurement(tmp_path, monkeypatch):
    monkeypatch.setattr(ftc, "CHUNK_FRAMES", 200)  # two skies of 100 frames: a fraction of a second
    out = tmp_path / "ft.jsonl"
    rows = ftc.run("blue_sky", 400, out, seed=3, progress=lambda m: None)
    assert [r["chunk"] for r in rows] == [0, 1]
    text = out.read_text()
    assert [r["chunk"] for r in ftc.run("blue_sky", 400, out, seed=3, progress=lambda m: None)] == [0, 1]
    assert out.read_text() == text  # nothing re-counted
    assert len(ftc.run("blue_sky", 600, out, seed=3, progress=lambda m: None)) == 3
    again, _ = measure_false_alarms("blue_sky", 200, ftc.chunk_seed(3, "blue_sky", 1))
    assert json.loads(out.read_text().splitlines()[1])["onsets"] == [int(k) for k in again.onsets]
    assert sum(json.loads(line)["onsets"][0] for line in out.read_text().splitlines()) > 0  # tau 4: noise onsets


def test_pooled_adds_the_profile_count_and_bounds_zero_in_closed_form(tmp_path):
    rows = [json.loads(_chunk(k)) for k in range(3)]
    rows[1]["onsets"][0] = 7  # an onset at the lowest rung only
    path = tmp_path / "ft.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    prof = load_profile("realistic")
    own, seeds = ftc.profile_own(prof)
    m = own["blue_sky"].pooled(ftc.load_extra([path], seeds)["blue_sky"].measurement)
    assert m.frames == 360_000 and m.exposure_h == pytest.approx(ftc.exposure_h(360_000))
    rate, k, lo, hi = m.rate(8.75)  # the profile's own count is 0 there
    assert k == 0 and lo == 0.0 and hi == pytest.approx(-math.log(0.025) / m.exposure_h, rel=1e-9)
    assert m.rate(4.0)[1] == prof.false_tracks_measured["blue_sky"].own()[1][0] + 7  # the own count, not the pooled


def _chunk(k: int) -> str:
    return json.dumps(
        {
            "background": "blue_sky",
            "seed": 11,
            "chunk": k,
            "frames": 20_000,
            "taus": ftc.TAU_LADDER.tolist(),
            "onsets": [0] * len(ftc.TAU_LADDER),
            "settings": ftc.count_settings(),
        }
    )


def test_a_corrupt_counts_file_is_one_line(tmp_path, capsys):
    out = tmp_path / "ft.jsonl"
    out.write_text('{"background": "blue_sky", "seed": 11, "chunk": 0}\nnot json\n')
    assert ftc.main(["--background", "blue_sky", "--frames", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{out}:1" in err and "Traceback" not in err
