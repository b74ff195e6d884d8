"""Designed encounters: flown unequipped (kinematically, the intruder on its 1 s track), they meet as designed; the
importance weights make weighted estimates match closed-form nominal probabilities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.airspace.pairing import (
    MissDistances,
    PairingDesign,
    PiecewiseUniform,
    relative_speed,
    sample_encounters,
)
from study.airspace.uncor import FT_M, UncorrelatedModel
from study.encounter.metrics import NMAC_HORIZONTAL_M, NMAC_VERTICAL_M, closest_approach

FLY_DT_S = 0.1


@pytest.fixture(scope="module")
def encounters():
    return sample_encounters(UncorrelatedModel("fwse"), PairingDesign(), seed=2024, n=300)


def fly(enc):
    """Unequipped kinematic flight: host on its straight line, intruder along its track (linear between the 1 s
    samples), at 10 Hz; the relative track (intruder - host)."""
    tr = enc.intruder
    t = np.arange(0.0, tr.t_s[-1] + 1e-9, FLY_DT_S)
    intr = np.column_stack([np.interp(t, tr.t_s, tr.position_ned_m[:, i]) for i in range(3)])
    return t, intr - enc.host_position_ned_m(t)


def test_designed_miss_distances_reproduced(encounters):
    straight = 0
    for enc in encounters:
        t, rel = fly(enc)
        k = int(round(enc.tca_s / FLY_DT_S))
        assert math.hypot(rel[k, 0], rel[k, 1]) == pytest.approx(abs(enc.hmd_m), abs=1.0)
        assert -rel[k, 2] == pytest.approx(enc.vmd_m, abs=1.0)
        # t_ca is where the horizontal relative motion is closest: the straight segment after it starts at its
        # closest point (relative position perpendicular to relative velocity)
        seg = slice(k, k + int(round(1.0 / FLY_DT_S)) + 1)
        flat = rel[seg] * np.array([1.0, 1.0, 0.0])
        ca = closest_approach(t[seg], flat)
        assert ca.t_s == pytest.approx(enc.tca_s, abs=1e-6)
        assert ca.horizontal_m == pytest.approx(abs(enc.hmd_m), abs=1.0)
        # where the intruder flies straight and steady around t_ca, the whole flight's horizontal closest approach
        # is the designed one
        tr = enc.intruder
        j = int(enc.tca_s)
        win = slice(j - 10, j + 10)
        if np.all(tr.turn_rate_rad_s[win] == 0) and np.all(tr.acceleration_m_s2[win] == 0) and abs(enc.hmd_m) > 5:
            straight += 1
            near = slice(k - int(10 / FLY_DT_S), k + int(10 / FLY_DT_S))
            ca = closest_approach(t[near], rel[near] * np.array([1.0, 1.0, 0.0]))
            assert ca.horizontal_m == pytest.approx(abs(enc.hmd_m), abs=1.0)
            assert ca.t_s == pytest.approx(enc.tca_s, abs=0.5)
    assert straight > 30


def test_weighted_nmac_estimate_matches_the_nominal(encounters):
    """P(designed NMAC) under the nominal is (500/2000) (100/300) = 1/12; the proposal puts ~half the encounters
    there. The weighted estimate from the flown geometry falls in its 99.9 % interval; the unweighted one does not."""
    miss = PairingDesign().miss
    p_true = miss.nominal_probability(NMAC_HORIZONTAL_M, NMAC_VERTICAL_M)
    assert p_true == pytest.approx(1.0 / 12.0)
    w = np.array([e.weight for e in encounters])
    y = []
    for enc in encounters:
        _, rel = fly(enc)
        k = int(round(enc.tca_s / FLY_DT_S))
        y.append(math.hypot(rel[k, 0], rel[k, 1]) < NMAC_HORIZONTAL_M and abs(rel[k, 2]) < NMAC_VERTICAL_M)
    y = np.array(y, float)
    est = np.mean(w * y)  # weights are exact density ratios: the plain IS mean is unbiased
    se = np.std(w * y, ddof=1) / math.sqrt(len(y))
    assert abs(est - p_true) < 3.29 * se
    assert y.mean() > 0.3  # the proposal does concentrate encounters at NMAC
    assert abs(y.mean() - p_true) > 10 * se
    assert np.mean(w) == pytest.approx(1.0, abs=4 * np.std(w) / math.sqrt(len(w)))


def test_weight_is_the_density_ratio():
    miss = MissDistances()
    rng = np.random.default_rng(0)
    for _ in range(50):
        h, v, w = miss.sample(rng)
        inner_h = abs(h) < 500 * FT_M
        inner_v = abs(v) < 100 * FT_M
        # nominal density 1/(4000 ft) x 1/(600 ft); proposal mass 5/14 per inner bin (500 ft, 100 ft wide)
        prop_h = (5 / 14) / 500 if inner_h else (1 / 14) / (500 if abs(h) < 1000 * FT_M else 1000)
        prop_v = (5 / 14) / 100 if inner_v else (1 / 14) / 100
        assert w == pytest.approx((1 / 4000) * (1 / 600) / (prop_h * prop_v), rel=1e-9)


def test_closed_form_probabilities_by_weighted_sampling():
    """A band of the nominal away from NMAC, estimated by 20000 proposal draws, in its interval."""
    miss = MissDistances()
    rng = np.random.default_rng(1)
    draws = np.array([miss.sample(rng) for _ in range(20000)])
    h, v, w = draws.T
    band = (np.abs(h) > 1200 * FT_M) & (np.abs(h) < 1700 * FT_M) & (v > 150 * FT_M)
    p = miss.hmd_nominal.probability(1200 * FT_M, 1700 * FT_M) * 2 * miss.vmd_nominal.probability(150 * FT_M, 1e9)
    assert p == pytest.approx((1000 / 4000) * (150 / 600))
    est, se = np.mean(w * band), np.std(w * band, ddof=1) / math.sqrt(len(w))
    assert abs(est - p) < 3.29 * se


def test_relative_heading_density_follows_relative_speed(encounters):
    """psi drawn proportional to |v_rel|: head-on (|psi| > 90 deg) encounters more frequent than their share."""
    psi = np.array([e.relative_heading_rad for e in encounters])
    assert np.all(np.abs(psi) <= math.pi)
    head_on = np.mean(np.abs(psi) > math.pi / 2)
    assert head_on > 0.55
    # the flux weight is the heading-mean relative speed: between |v_int - v_host| and v_int + v_host
    for e in encounters[:20]:
        v = math.sqrt(e.intruder.airspeed_m_s[int(e.tca_s)] ** 2 - e.intruder.vertical_rate_m_s[int(e.tca_s)] ** 2)
        assert abs(v - 20.0) <= e.flux_weight_m_s <= v + 20.0 + abs(e.intruder.vertical_rate_m_s[int(e.tca_s)])
    assert relative_speed(20.0, 50.0, 0.0, math.pi) == pytest.approx(70.0)


def test_same_seed_same_encounters():
    model = UncorrelatedModel("fwse")
    a = sample_encounters(model, PairingDesign(), seed=5, n=3)
    b = sample_encounters(model, PairingDesign(), seed=5, n=3)
    for x, y in zip(a, b, strict=True):
        assert (x.hmd_m, x.vmd_m, x.weight, x.tca_s) == (y.hmd_m, y.vmd_m, y.weight, y.tca_s)
        np.testing.assert_array_equal(x.intruder.position_ned_m, y.intruder.position_ned_m)


def test_bad_distribution_refused():
    with pytest.raises(ValueError, match="increasing edges"):
        PiecewiseUniform((0.0, 0.0), (1.0,))
    with pytest.raises(ValueError, match="proposal must cover"):
        MissDistances(hmd_proposal=PiecewiseUniform((0.0, 100.0), (1.0,)))
