"""The MIT LL uncorrelated model: file layout, sampled frequencies against the counts, track limits, seeds.

The layout is proved from the data itself: the initial network is fully connected, so each variable's counts summed
over its values must equal the joint counts of the variables before it (exactly, under the right layout), and the
dynamic network's parent-configuration totals must follow the initial joint (the same flight seconds). Sampled
frequencies are then checked with chi-square tests whose bound a transposed or shifted layout fails.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from study.airspace.model_file import ModelFileError, read_model
from study.airspace.network import NetworkSampler
from study.airspace.uncor import (
    FT_M,
    MAX_CLIMB_FRACTION,
    MODELS,
    Conditioning,
    TrackSamplingError,
    UncorrelatedModel,
    model_path,
)

P_OK = 1e-4  # a correct sampler passes (fixed seeds); the wrong layouts below give p < 1e-12


@pytest.fixture(scope="module")
def fwse() -> UncorrelatedModel:
    return UncorrelatedModel("fwse")


def chi2_p(observed: np.ndarray, expected_prob: np.ndarray, min_expected: float = 5.0) -> float:
    """Chi-square goodness of fit; cells with small expectation pooled into one."""
    obs = np.asarray(observed, float).ravel()
    exp = np.asarray(expected_prob, float).ravel()
    exp = exp / exp.sum() * obs.sum()
    big = exp >= min_expected
    o = np.append(obs[big], obs[~big].sum())
    e = np.append(exp[big], exp[~big].sum())
    if e[-1] == 0:
        o, e = o[:-1], e[:-1]
    return float(stats.chisquare(o, e).pvalue)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_initial_counts_are_consistent_joints(name):
    m = read_model(model_path(name))
    c = m.initial.counts
    for i in range(1, len(c)):
        # column j of N_i (parents' configuration, first parent fastest) sums to the count of that configuration,
        # which is N_{i-1} read as (parents of i-1, then i-1) with the first variable fastest
        assert np.array_equal(c[i].sum(axis=0), c[i - 1].T.ravel(order="F")), i
    # the transposed (row-major) reading of the same numbers breaks the identity
    wrong = [np.array_equal(c[i].sum(axis=0), c[i - 1].ravel(order="F")) for i in range(2, len(c))]
    assert not any(wrong)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_transition_totals_follow_the_initial_joint(name):
    m = read_model(model_path(name))
    r = tuple(m.initial.cardinality)
    joint = m.initial.counts[-1].T.ravel(order="F").reshape(r, order="F")  # the full joint, G fastest
    for _, k in m.temporal_map:
        parents = m.transition.parents[k]
        marginal = joint.sum(axis=tuple(a for a in range(len(r)) if a not in parents))
        totals = m.transition.counts[k].sum(axis=0)
        assert np.corrcoef(totals, marginal.ravel(order="F"))[0, 1] > 0.9999
        assert abs(np.corrcoef(totals, marginal.ravel(order="C"))[0, 1]) < 0.1  # last parent fastest: wrong
        assert totals.sum() == pytest.approx(joint.sum(), rel=0.01)


def test_sizes_checked_against_the_graph(tmp_path):
    src = model_path("fwse").read_text().splitlines()
    k = src.index("# N_transition") + 1
    src[k] = src[k].rsplit(" ", 2)[0]  # drop a count
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(src))
    with pytest.raises(ModelFileError, match=r"bad.txt: section N_transition: 74479 counts.* need 74480"):
        read_model(bad)
    src2 = model_path("fwse").read_text().replace("# boundaries", "# bounds")
    bad.write_text(src2)
    with pytest.raises(ModelFileError, match="bad.txt: sections"):
        read_model(bad)


def test_initial_network_frequencies_given_airspace_class(fwse):
    """(L, v) given A = 'O', G marginalised through its posterior: a two-level parent chain through the counts."""
    rng = np.random.default_rng(7)
    n = 20000
    iA, iL, iv = fwse.iA, fwse.iL, fwse.iv
    ev = fwse.evidence(Conditioning(airspace_class="O"))
    obs = np.zeros((4, 8))
    for _ in range(n):
        s = fwse.initial.sample(rng, ev)
        assert s[iA] == 3
        obs[s[iL], s[iv]] += 1
    # expected from the probability tables, by hand: sum_G P(G) P(A=O|G) P(L|G,A) P(v|G,A,L)
    t = fwse.initial.tables
    exp = np.zeros((4, 8))
    for g in range(5):
        pg = t[0][0, g] * t[1][g, 3]
        for layer in range(4):
            pl = t[2][g + 5 * 3, layer]
            exp[layer] += pg * pl * t[3][g + 5 * 3 + 20 * layer]
    assert chi2_p(obs, exp) > P_OK
    # the same samples against the tables of a transposed count layout fail
    c = fwse.file.initial.counts
    wrong = [(x.ravel(order="F").reshape(x.shape, order="C")).T + 1 for x in c[:4]]
    wrong = [w / w.sum(axis=1, keepdims=True) for w in wrong]
    exp_w = np.zeros((4, 8))
    for g in range(5):
        pg = wrong[0][0, g] * wrong[1][g, 3]
        for layer in range(4):
            exp_w[layer] += pg * wrong[2][g + 15, layer] * wrong[3][g + 15 + 20 * layer]
    assert chi2_p(obs, exp_w) < 1e-12


def test_vertical_rate_given_five_parents(fwse):
    """h-dot given (G, A, L, v, v-dot) for the most frequent parent configurations of 20000 initial draws."""
    rng = np.random.default_rng(11)
    net = fwse.file.initial
    i = fwse.idh
    draws = np.array([fwse.initial.sample(rng) for _ in range(20000)])
    configs = np.array([net.config_index(i, s) for s in draws])
    top = np.argsort(np.bincount(configs))[::-1][:3]
    for j in top:
        obs = np.bincount(draws[configs == j, i], minlength=7)
        assert chi2_p(obs, fwse.initial.tables[i][j]) > P_OK
        shifted = fwse.initial.tables[i][j + 1]  # the neighbouring configuration: an off-by-one index
        assert chi2_p(obs, shifted) < 1e-12


@pytest.mark.parametrize("k", [7, 8, 9])
def test_dynamic_network_frequencies(fwse, k):
    """v-dot, h-dot, psi-dot at t+1 from fixed states at t: 20000 draws each against the transition counts."""
    sampler = fwse.transition
    net = fwse.file.transition
    rng = np.random.default_rng(k)
    state = np.zeros(10, dtype=int)
    state[:7] = (0, 3, 1, 3, 2, 3, 3)  # G1, class O, 500-1200 ft, 90-120 kt, level unaccelerated straight
    for variant in ((6, 2), (5, 5), (4, 1)):  # a turn, a climb, a deceleration at t
        s = state.copy()
        s[variant[0]] = variant[1]
        j = net.config_index(k, s)
        obs = np.bincount([sampler.draw(k, s, rng) for _ in range(20000)], minlength=net.cardinality[k])
        assert chi2_p(obs, sampler.tables[k][j]) > P_OK
        j_rev, stride = 0, 1  # the same parents enumerated last-first: a wrong layout
        for p in reversed(net.parents[k]):
            j_rev += int(s[p]) * stride
            stride *= int(net.cardinality[p])
        assert j_rev != j
        assert chi2_p(obs, sampler.tables[k][j_rev]) < 1e-6


def test_resampling_within_bins_at_the_file_rate(fwse):
    """Seconds where psi-dot's value changes while its bin stays, out of the seconds its bin stays, ~ the rate
    (outside the zero bin, where a re-draw gives zero again)."""
    rng = np.random.default_rng(3)
    stay = redraw = 0
    for _ in range(300):
        tr = fwse.sample_track(rng, 120)
        rate = tr.turn_rate_rad_s
        nonzero = (rate[1:] != 0) & (rate[:-1] != 0) & (np.sign(rate[1:]) == np.sign(rate[:-1]))
        edges = np.deg2rad(fwse.file.boundaries[fwse.idpsi])
        b = np.searchsorted(edges, rate, side="right")
        same_bin = nonzero & (b[1:] == b[:-1])
        stay += int(same_bin.sum())
        redraw += int((same_bin & (rate[1:] != rate[:-1])).sum())
    p = fwse.file.resample_rates[fwse.idpsi]
    assert stay > 2000
    assert stats.binomtest(redraw, stay, p).pvalue > P_OK


def test_tracks_within_limits(fwse):
    rng = np.random.default_rng(5)
    lo, hi = fwse.altitude_scope_ft
    for _ in range(100):
        tr = fwse.sample_track(rng, 90)
        alt_ft = tr.altitude_m / FT_M
        assert lo <= alt_ft.min() and alt_ft.max() <= hi
        bins = np.array(tr.initial_bins) - 1
        v_lo, v_hi = fwse.speed_limits_m_s(bins)
        assert np.all((tr.airspeed_m_s >= v_lo - 1e-9) & (tr.airspeed_m_s <= v_hi + 1e-9))
        assert np.all(np.abs(tr.vertical_rate_m_s) <= MAX_CLIMB_FRACTION * tr.airspeed_m_s + 1e-9)
        assert np.all(np.abs(tr.turn_rate_rad_s) <= np.deg2rad(8.0) + 1e-12)
        assert np.all(np.abs(tr.acceleration_m_s2) <= 2.0 * 1852 / 3600 + 1e-9)
        # integration: each 1 s step moves by the horizontal speed along the heading, and climbs by h-dot
        step = np.diff(tr.position_ned_m, axis=0)
        horiz = np.sqrt(tr.airspeed_m_s[:-1] ** 2 - tr.vertical_rate_m_s[:-1] ** 2)
        np.testing.assert_allclose(np.hypot(step[:, 0], step[:, 1]), horiz, rtol=1e-12)
        np.testing.assert_allclose(-step[:, 2], tr.vertical_rate_m_s[:-1], atol=1e-12)
        np.testing.assert_allclose(np.diff(tr.heading_rad), tr.turn_rate_rad_s[:-1], atol=1e-12)


def test_values_inside_bins_and_zero_bins(fwse):
    rng = np.random.default_rng(9)
    for var in (fwse.iv, fwse.idv, fwse.idh, fwse.idpsi):
        edges = fwse.file.boundaries[var]
        unit = {fwse.iv: 1852 / 3600, fwse.idv: 1852 / 3600, fwse.idh: FT_M / 60, fwse.idpsi: np.pi / 180}[var]
        for b in range(len(edges) - 1):
            x = np.array([fwse.value(var, b, rng) for _ in range(200)]) / unit
            if edges[b] < 0 < edges[b + 1]:
                assert np.all(x == 0.0)
            else:
                assert edges[b] <= x.min() and x.max() <= edges[b + 1]
                assert x.max() - x.min() > 0.9 * (edges[b + 1] - edges[b])  # spread over the whole bin


def test_same_seed_same_tracks(fwse):
    def tracks(seed):
        rng = np.random.default_rng(seed)
        return [fwse.sample_track(rng, 60, Conditioning(altitude_ft=984.0)) for _ in range(5)]

    a, b, c = tracks(42), tracks(42), tracks(43)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.position_ned_m, y.position_ned_m)
        np.testing.assert_array_equal(x.turn_rate_rad_s, y.turn_rate_rad_s)
    assert not np.array_equal(a[0].position_ned_m, c[0].position_ned_m)


def test_conditioning(fwse):
    rng = np.random.default_rng(2)
    tr = fwse.sample_track(rng, 30, Conditioning(airspace_class="D", altitude_ft=984.0))
    assert tr.initial_bins[1] == 3 and tr.initial_bins[2] == 2
    assert tr.altitude_m[0] == pytest.approx(984.0 * FT_M)
    assert fwse.layer_of(50.0) == 1 and fwse.layer_of(4999.0) == 4 and fwse.layer_of(1200.0) == 3
    with pytest.raises(TrackSamplingError, match="airspace_class 'E' not one of B, C, D, O"):
        fwse.evidence(Conditioning(airspace_class="E"))
    with pytest.raises(TrackSamplingError, match="altitude 6000 ft outside the model's scope 50-5000 ft"):
        fwse.evidence(Conditioning(altitude_ft=6000.0))


def test_evidence_posterior_over_an_unobserved_parent(fwse):
    """With A given, G follows P(G | A) = P(G) P(A | G) / sum (not its prior): G1 vs the rest."""
    rng = np.random.default_rng(4)
    ev = fwse.evidence(Conditioning(airspace_class="C"))
    g = np.bincount([fwse.initial.sample(rng, ev)[0] for _ in range(4000)], minlength=5)
    t = fwse.initial.tables
    post = t[0][0] * t[1][:, 1]
    assert chi2_p(g, post) > P_OK
    assert chi2_p(g, t[0][0]) < 1e-12


def test_network_order_is_topological():
    m = read_model(model_path("fwse"))
    order = NetworkSampler(m.transition).order
    for i in range(len(order)):
        assert all(order.index(p) < order.index(order[i]) for p in m.transition.parents[order[i]])
