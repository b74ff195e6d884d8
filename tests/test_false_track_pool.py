"""Further false-track counts pooled into a calibration: pooling chunk ladders is counting their frames together
(a real run split in two), a file whose background, settings or ladder is not the calibration's or a chunk counted
twice is a one-line error, the threshold rule on a pooled ladder (closed form), and the profile's record of it."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from study.world.sensing.calibration import false_track_count as ftc
from study.world.sensing.calibration.calibrate import (
    SCENE_FRAMES,
    TAU_LADDER,
    Calibration,
    ExtraCounts,
    exposure_h,
    measure_false_alarms,
    profile_toml,
    sky_seeds,
)
from study.world.sensing.calibration.sensor_fit import DetectionFit, FalseAlarmMeasurement, onset_counts
from study.world.sensing.imaging.approach import WINDOW_PX, watch_sky
from study.world.sensing.sensor_profile import BACKGROUNDS, parse_profile


def _two_chunks(tmp_path, monkeypatch, bg="clutter", seed=5):
    monkeypatch.setattr(ftc, "CHUNK_FRAMES", 2 * SCENE_FRAMES)  # two skies per chunk: a fraction of a second
    out = tmp_path / f"ft-{bg}.jsonl"
    ftc.run(bg, 4 * SCENE_FRAMES, out, seed=seed, progress=lambda m: None)
    return out


def test_pooled_chunks_are_their_frames_counted_together(tmp_path, monkeypatch):
    """The two chunks of a file, pooled, against one onset count over the concatenation of the same frames
    (each chunk's sky re-flown from its seed); and a measurement split in two on one stream against it whole."""
    bg = "clutter"
    out = _two_chunks(tmp_path, monkeypatch, bg)
    x = ftc.load_extra([out])[bg]
    assert (x.chunks, x.files, x.measurement.frames) == (2, (str(out),), 4 * SCENE_FRAMES)
    assert x.measurement.exposure_h == pytest.approx(exposure_h(4 * SCENE_FRAMES), rel=1e-12)
    skies = [
        watch_sky(
            bg,
            2 * SCENE_FRAMES,
            (WINDOW_PX, WINDOW_PX),
            np.random.default_rng(ftc.chunk_seed(5, bg, k)),
            scene_frames=SCENE_FRAMES,
        )
        for k in range(2)
    ]
    runs = np.concatenate([s.run + 2 * k for k, s in enumerate(skies)])  # a sky's run never crosses into the next
    together = onset_counts(np.concatenate([s.statistic for s in skies]), runs, TAU_LADDER)
    np.testing.assert_array_equal(x.measurement.onsets, together)
    assert together[0] > together[-1] and together[0] > 0  # the ladder is not all zeros: the check can fail
    whole, _ = measure_false_alarms(bg, 4 * SCENE_FRAMES, np.random.default_rng(9))
    rng = np.random.default_rng(9)
    halves = [measure_false_alarms(bg, 2 * SCENE_FRAMES, rng)[0] for _ in range(2)]
    pooled = halves[0].pooled(halves[1])
    assert (pooled.frames, pooled.exposure_h) == (whole.frames, pytest.approx(whole.exposure_h, rel=1e-12))
    np.testing.assert_array_equal(pooled.onsets, whole.onsets)


def _row(**change):
    row = {
        "background": "blue_sky",
        "seed": 11,
        "chunk": 0,
        "frames": 20_000,
        "taus": TAU_LADDER.tolist(),
        "onsets": [0] * len(TAU_LADDER),
        "settings": ftc.count_settings(),
    }
    for key, value in change.items():
        if key.startswith("settings."):
            row["settings"] = {**row["settings"], key.split(".", 1)[1]: value}
        else:
            row[key] = value
    return json.dumps(row)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"settings.window_px": 128}, "settings.window_px is 128, the calibration's is 256"),
        ({"settings.hmm_lambda": 0.9}, "settings.hmm_lambda is 0.9"),
        ({"taus": TAU_LADDER[:-1].tolist()}, "taus must be the calibration's ladder (4 to 30.5 step 0.25"),
        ({"taus": (TAU_LADDER + 0.1).tolist()}, "taus must be the calibration's ladder"),
        ({"background": "fog"}, "background 'fog' must be one of blue_sky, clutter"),
        ({"settings": None}, "settings missing"),
    ],
)
def test_a_mismatching_file_is_rejected_in_one_line(tmp_path, capsys, change, field):
    from study.cli import main

    bad = tmp_path / "bad.jsonl"
    bad.write_text(_row() + "\n" + _row(chunk=1, **change) + "\n")
    with pytest.raises(ValueError, match=f"^{bad}:2: "):
        ftc.load_extra([bad])
    assert main(["sensor", "false-tracks", "--counts", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{bad}:2: " in err and field in err and "Traceback" not in err


def test_a_chunk_counted_twice_is_rejected(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    a.write_text(_row() + "\n" + _row(chunk=1) + "\n")
    b.write_text(_row(chunk=1) + "\n")
    assert ftc.load_extra([a])["blue_sky"].chunks == 2
    with pytest.raises(ValueError, match=f"^{b}:1: chunk 1 of seed 11 \\(blue_sky\\) is already counted in {a}:2$"):
        ftc.load_extra([a, b])
    with pytest.raises(ValueError, match="already counted"):
        ftc.load_extra([a, a])
    # The calibration's own skies are streams too: a chunk on the same stream would count the same sky twice.
    own = {"blue_sky": ftc.chunk_seed(11, "blue_sky", 0)}
    with pytest.raises(ValueError, match=f"^{a}:1: .* already counted in the calibration's own blue_sky sky$"):
        ftc.load_extra([a], own)
    ids = {ftc.stream_id(s) for s in sky_seeds(1).values()}  # the real ones are distinct from the tool's chunks
    assert len(ids) == len(BACKGROUNDS)
    assert not ids & {ftc.stream_id(ftc.chunk_seed(1, bg, k)) for bg in BACKGROUNDS for k in range(200)}


def test_threshold_rule_on_a_pooled_ladder_in_closed_form():
    """Own count: 1 onset at 8.25 and 8.5 in 0.263 h (3.8 / h) puts the threshold at 8.75. Pooled with 4 more at
    8.25 and 3 more at 8.5 in 3.02 h: 5 / 3.283 h = 1.52 <= 1.7 at 8.25, 12 / 3.283 = 3.65 > 1.7 at 8.0, so 8.25."""

    def ladder(counts: dict) -> np.ndarray:
        return np.array([counts.get(float(t), 0) if t > 7.9 else 1000 for t in TAU_LADDER])

    own = FalseAlarmMeasurement(300_000, exposure_h(300_000), TAU_LADDER, ladder({8.0: 3, 8.25: 1, 8.5: 1}))
    extra = FalseAlarmMeasurement(3_440_000, exposure_h(3_440_000), TAU_LADDER, ladder({8.0: 9, 8.25: 4, 8.5: 3}))
    pooled = own.pooled(extra)
    hours = exposure_h(3_740_000)
    assert pooled.exposure_h == pytest.approx(hours, rel=1e-12)
    assert hours == pytest.approx(3.74e6 * 0.1 * 256**2 / (1920 * 1080) / 3600, rel=1e-12)
    assert own.threshold_for(1.7) == 8.75 and extra.threshold_for(1.7) == 8.25
    assert pooled.threshold_for(1.7) == 8.25
    assert pooled.rate(8.25)[:2] == (pytest.approx(5 / hours), 5)
    # A split track higher up (2 onsets at 9.0 in the extra count, 0.61 / h) does not move it: within budget.
    bump = own.pooled(
        FalseAlarmMeasurement(3_440_000, extra.exposure_h, TAU_LADDER, ladder({8.0: 9, 8.25: 4, 8.5: 3, 9.0: 2}))
    )
    assert bump.threshold_for(1.7) == 8.25 and bump.threshold_for(0.5) == 9.25
    with pytest.raises(ValueError, match="ladders differ"):
        own.pooled(FalseAlarmMeasurement(1, 1.0, TAU_LADDER[1:], np.zeros(len(TAU_LADDER) - 1, int)))


def test_profile_records_the_pooled_count_and_its_sources(tmp_path):
    """profile_toml of a pooled calibration reads back: the pooled numbers where the model reads them, the files,
    chunks and frames pooled, and the own count apart (so further files pool with it, not with themselves)."""
    own = FalseAlarmMeasurement(300_000, exposure_h(300_000), TAU_LADDER, np.where(TAU_LADDER < 8.3, 7, 1))
    extra = ExtraCounts(
        FalseAlarmMeasurement(3_440_000, exposure_h(3_440_000), TAU_LADDER, np.where(TAU_LADDER < 8.3, 50, 0)),
        ("docs/data/a.jsonl",),
        172,
    )
    cal = Calibration(fx_px=1000.0, budget_per_hour=1.7, acquisition=3)
    for bg in BACKGROUNDS:
        cal.own_false_alarms[bg], cal.extra[bg] = own, extra
        cal.false_alarms[bg] = own.pooled(extra.measurement)
        cal.tau[bg] = cal.false_alarms[bg].threshold_for(1.7)
        cal.false_fit[bg] = None
        for cname in ("small_uav", "ga_single"):
            cal.detection[cname, bg] = DetectionFit(0.5, 0.3, 0.9, 100)
    path = str(tmp_path / "p.toml")
    prof = parse_profile(tomllib.loads(profile_toml(cal, "p", "saa sensor calibrate --name p --seed 1", "t")), path)
    m = prof.false_tracks_measured["blue_sky"]
    hours = exposure_h(3_740_000)
    assert prof.threshold["blue_sky"] == 8.5 and m.onsets == 1 and m.frames == 3_740_000
    assert prof.false_tracks_per_hour["blue_sky"] == pytest.approx(1 / hours, abs=1e-4)
    assert (m.pooled_files, m.pooled_chunks, m.pooled_frames) == (("docs/data/a.jsonl",), 172, 3_440_000)
    assert m.own() == (300_000, tuple(own.onsets.tolist()))
    ftc_own, seeds = ftc.profile_own(prof)
    assert ftc_own["clutter"].frames == 300_000 and set(seeds) == set(BACKGROUNDS)


def test_false_tracks_command_on_the_stored_counts(capsys):
    """``saa sensor false-tracks`` on docs/data against the rule worked by hand on the raw JSON lines plus the
    profile's own ladder: the lowest rung from which on every onset count / exposure is within the budget."""
    from pathlib import Path

    from study.cli import main
    from study.world.sensing.sensor_profile import load_profile

    data = Path(__file__).resolve().parents[1] / "docs" / "data"
    prof = load_profile("realistic")
    files = [data / f"false-tracks-{bg}.jsonl" for bg in BACKGROUNDS]
    assert main(["sensor", "false-tracks", "--counts", *map(str, files)]) == 0
    out = capsys.readouterr().out
    for bg, path in zip(BACKGROUNDS, files, strict=True):
        rows = [json.loads(line) for line in path.read_text().splitlines()]
        frames, own = prof.false_tracks_measured[bg].own()
        frames += sum(r["frames"] for r in rows)
        counts = [c + sum(r["onsets"][i] for r in rows) for i, c in enumerate(own)]
        hours = frames * 0.1 * 256**2 / (1920 * 1080) / 3600
        budget = prof.false_track_budget_per_hour
        rate = _upper_95 if prof.false_track_rule == "upper" else (lambda c, h: c / h)
        first = max(i for i, c in enumerate(counts) if rate(c, hours) > budget) + 1
        tau = prof.false_tracks_measured[bg].ladder_tau[first]
        assert (
            f"threshold {tau:.2f} (budget 1.7/h, {prof.false_track_rule} rule): {counts[first]} false tracks, "
            f"{counts[first] / hours:.2f} per hour"
        ) in out


def _upper_95(count: int, hours: float) -> float:
    """The exact 95 % upper bound of a Poisson rate by its definition, P(X <= count; lambda) = 0.025, solved
    directly (not through the chi-square quantile the code uses)."""
    from scipy.optimize import brentq
    from scipy.stats import poisson

    return brentq(lambda lam: poisson.cdf(count, lam) - 0.025, 1e-9, 10.0 * count + 50.0, xtol=1e-12) / hours


def test_upper_rule_demonstrates_the_budget():
    """The upper rule keeps the 95 % upper bound within the budget: with no false track that is -ln(0.025) / E, so
    3 h demonstrate 1.7 / h (1.23) with zero counted but not with one (1.86), 2 h cannot at all (1.84); the point
    rule takes the count over the exposure."""
    taus = np.array([8.0, 8.25, 8.5, 8.75])
    three = FalseAlarmMeasurement(1, 3.0, taus, np.array([9, 4, 1, 0]))
    assert -np.log(0.025) / 3.0 <= 1.7 < _upper_95(1, 3.0)
    assert three.threshold_for(1.7, "upper") == 8.75
    assert three.threshold_for(1.7, "point") == 8.25  # 4 / 3 h = 1.33
    assert three.threshold_for(1.9, "upper") == 8.5  # 1.86 <= 1.9
    with pytest.raises(ValueError, match=r"needs at least 2\.17 full-frame h"):
        FalseAlarmMeasurement(1, 2.0, taus, np.array([9, 4, 1, 0])).threshold_for(1.7, "upper")
    with pytest.raises(ValueError, match="allowed upper, point"):
        three.threshold_for(1.7, "mean")


def test_profile_keeps_its_rule_and_rejects_an_unknown_one(tmp_path):
    cal = Calibration(fx_px=1000.0, budget_per_hour=1.7, acquisition=3, rule="upper")
    m = FalseAlarmMeasurement(3_740_000, exposure_h(3_740_000), TAU_LADDER, np.where(TAU_LADDER < 8.7, 7, 0))
    for bg in BACKGROUNDS:
        cal.false_alarms[bg], cal.false_fit[bg] = m, None
        cal.tau[bg] = m.threshold_for(1.7, cal.rule)
        for cname in ("small_uav", "ga_single"):
            cal.detection[cname, bg] = DetectionFit(0.5, 0.3, 0.9, 100)
    text = profile_toml(cal, "p", "saa sensor calibrate --name p --seed 1", "t")
    prof = parse_profile(tomllib.loads(text), "p.toml")
    assert prof.false_track_rule == "upper" and prof.threshold["clutter"] == 8.75
    with pytest.raises(ValueError, match=r"p.toml: profile.false_track_rule = 'mean'; allowed upper, point"):
        parse_profile(tomllib.loads(text.replace('false_track_rule = "upper"', 'false_track_rule = "mean"')), "p.toml")
