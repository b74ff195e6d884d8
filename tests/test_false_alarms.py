"""False tracks measured, not set: the exact Poisson interval against the Poisson distribution, the threshold rule
for a budget, the profile's stored measurement consistent with itself, and a re-measurement of the image pipeline on
fresh target-free frames against the profile's stored rates (reduced here; the full measurement is @slow)."""

from __future__ import annotations

import math
import shlex

import numpy as np
import pytest
from scipy.stats import binomtest, poisson
from scipy.stats import t as t_dist

from study.world.sensing.calibration.calibrate import FULL_FRAME_PX, SCENE_FRAMES, measure_false_alarms
from study.world.sensing.calibration.sensor_fit import FalseAlarmMeasurement, onset_counts, poisson_interval
from study.world.sensing.imaging.approach import WINDOW_PX, watch_sky
from study.world.sensing.sensor_profile import BACKGROUNDS, load_profile


@pytest.mark.parametrize("count", [0, 1, 4, 30])
def test_poisson_interval_is_exact(count):
    """Garwood's interval: the upper bound is the rate at which P(X <= k) = 2.5 %, the lower the rate at which
    P(X >= k) = 2.5 %; for k = 0 the upper bound is -ln(0.025) / E in closed form."""
    exposure = 0.4
    lo, hi = poisson_interval(count, exposure)
    assert poisson.cdf(count, hi * exposure) == pytest.approx(0.025, abs=1e-9)
    if count == 0:
        assert lo == 0.0
        assert hi == pytest.approx(-math.log(0.025) / exposure, rel=1e-9)
    else:
        assert poisson.sf(count - 1, lo * exposure) == pytest.approx(0.025, abs=1e-9)
    assert lo <= count / exposure <= hi


def test_threshold_is_the_lowest_from_which_every_measured_rate_is_within_budget():
    taus = np.array([4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0])
    m = FalseAlarmMeasurement(100_000, 2.0, taus, np.array([500, 40, 6, 3, 1, 0, 0]))
    assert m.threshold_for(1.7) == 7.0  # 3 in 2 h = 1.5 per hour
    assert m.threshold_for(0.2) == 9.0
    # Not the first rung within budget: a long track that splits into two onsets higher up pushes it past.
    split = FalseAlarmMeasurement(100_000, 2.0, taus, np.array([500, 40, 6, 3, 4, 0, 0]))
    assert split.threshold_for(1.7) == 9.0
    assert split.rate(8.0)[:2] == (2.0, 4)
    with pytest.raises(ValueError, match="no threshold up to 10 keeps false tracks within 0.1 per hour"):
        FalseAlarmMeasurement(1000, 1.0, taus, np.array([9, 9, 9, 9, 9, 9, 1])).threshold_for(0.1)


def test_profile_stores_a_consistent_measurement():
    prof = load_profile("realistic")
    for bg in BACKGROUNDS:
        m = prof.false_tracks_measured[bg]
        assert m.exposure_h == pytest.approx(m.frames * 0.1 * 256 * 256 / (1920 * 1080) / 3600, rel=1e-4)
        assert prof.false_tracks_per_hour[bg] == pytest.approx(m.onsets / m.exposure_h, abs=1e-4)
        lo, hi = poisson_interval(m.onsets, m.exposure_h)
        assert (m.low_per_hour, m.high_per_hour) == (pytest.approx(lo, abs=1e-4), pytest.approx(hi, abs=1e-4))
        # The operating threshold is the rule's on the stored ladder: within budget from it on, not just below.
        rebuilt = FalseAlarmMeasurement(m.frames, m.exposure_h, np.array(m.ladder_tau), np.array(m.ladder_onsets))
        assert rebuilt.threshold_for(prof.false_track_budget_per_hour, prof.false_track_rule) == pytest.approx(
            prof.threshold[bg]
        )
        assert rebuilt.rate(prof.threshold[bg])[1] == m.onsets


def test_regenerate_line_is_a_repo_relative_command():
    """The provenance names every option that determines the profile and no output path (#11: it held a /tmp
    --records file); it parses with the CLI's own parser and regenerates itself."""
    import argparse

    from study.cli.sensor import regenerate_command, register

    text = open(load_profile("realistic").path).read()
    command = next(ln for ln in text.splitlines() if ln.startswith("regenerate = ")).split("=", 1)[1].strip()[1:-1]
    assert "/tmp" not in command and "--records" not in command and "--out" not in command
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    argv = shlex.split(command)
    assert argv[:3] == ["saa", "sensor", "calibrate"]
    args = parser.parse_args(argv[1:])
    assert (args.name, args.seed) == ("realistic", 1)
    assert regenerate_command(args) == command
    with_outputs = parser.parse_args([*argv[1:], "--out", "/tmp/x.toml", "--records", "/tmp/r.npz", "--workers", "2"])
    assert regenerate_command(with_outputs) == command


def _remeasure(bg: str, frames: int, seed: int):
    prof = load_profile("realistic")
    stored = prof.false_tracks_measured[bg]
    new, _ = measure_false_alarms(bg, frames, seed, taus=np.array(stored.ladder_tau))
    return prof, stored, new


@pytest.mark.parametrize("bg", BACKGROUNDS)
def test_remeasured_false_track_rate_covers_the_profile(bg):
    """Reduced: 30 fresh skies of 100 target-free frames (a new seed). At the profile's ladder rung where they
    should count about 40 onsets, the 99 % interval of the mean onsets per sky (Student t over the skies: clutter's
    onsets cluster by sky, a Poisson interval would be too narrow there) covers the stored rate, and it excludes the
    stored rate of the nearest lower rung with 2.5 times that rate: a pipeline or a profile that changed fails."""
    stored = load_profile("realistic").false_tracks_measured[bg]
    skies, per_sky = 30, SCENE_FRAMES
    record = watch_sky(bg, skies * per_sky, (WINDOW_PX, WINDOW_PX), np.random.default_rng(2026), scene_frames=per_sky)
    sky_h = per_sky * 0.1 * WINDOW_PX**2 / FULL_FRAME_PX / 3600.0  # full-frame hours per sky
    rates = {t: c / stored.exposure_h for t, c in zip(stored.ladder_tau, stored.ladder_onsets, strict=True)}
    rung = min((t for t in rates if rates[t] * sky_h * skies <= 40.0), key=lambda t: 40.0 - rates[t] * sky_h * skies)
    counts = np.array(
        [
            onset_counts(record.statistic[record.run == i], record.run[record.run == i], np.array([rung]))[0]
            for i in range(skies)
        ],
        float,
    )
    half = t_dist.ppf(0.995, skies - 1) * counts.std(ddof=1) / math.sqrt(skies)
    lo, hi = (counts.mean() - half) / sky_h, (counts.mean() + half) / sky_h
    assert lo <= rates[rung] <= hi, f"{bg} tau {rung}: stored {rates[rung]:.0f}/h, new [{lo:.0f}, {hi:.0f}]"
    lower = max(t for t in rates if t < rung and rates[t] >= 2.5 * rates[rung])
    assert not lo <= rates[lower] <= hi


@pytest.mark.slow
@pytest.mark.parametrize("bg", BACKGROUNDS)
def test_full_remeasurement_at_the_operating_threshold(bg):
    """The profile's own measurement again on a new seed (about 10 min CPU per background): at the operating
    threshold the own count and the new one agree (exact conditional binomial test of two Poisson counts over
    equal exposures, 5 %), and when the stored count is not 0 the new 95 % interval covers the stored rate (a stored
    0 is the boundary of every interval from a count above 0: the binomial test is the check there)."""
    frames, own = load_profile("realistic").false_tracks_measured[bg].own()  # the calibration's own, not pooled
    prof, stored, new = _remeasure(bg, frames, seed=2027)
    _, k, lo, hi = new.rate(prof.threshold[bg])
    mine = own[int(np.argmin(np.abs(np.array(stored.ladder_tau) - prof.threshold[bg])))]
    if k + mine:
        assert binomtest(mine, k + mine, 0.5).pvalue >= 0.05
    if stored.onsets:
        assert lo <= prof.false_tracks_per_hour[bg] <= hi
