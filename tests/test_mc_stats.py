"""Rates and intervals against independent computations."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest

from study.mc.stats import paired_risk_ratio, summarize, wilson_interval


def wilson_textbook(k, n, z=1.959963984540054):
    """Wilson (1927): roots in p of (k/n - p)^2 = z^2 p (1 - p) / n, solved as a quadratic."""
    phat = k / n
    a = 1 + z * z / n
    b = -(2 * phat + z * z / n)
    c = phat * phat
    disc = math.sqrt(b * b - 4 * a * c)
    return (-b - disc) / (2 * a), (-b + disc) / (2 * a)


@pytest.mark.parametrize("k, n", [(0, 10), (5, 10), (10, 10), (1, 1000), (37, 120)])
def test_wilson_matches_the_quadratic_and_scipy(k, n):
    lo, hi = wilson_interval(k, n)
    tlo, thi = wilson_textbook(k, n)
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert lo == pytest.approx(tlo, abs=1e-12) and hi == pytest.approx(thi, abs=1e-12)
    assert lo == pytest.approx(ci.low, abs=1e-12) and hi == pytest.approx(ci.high, abs=1e-12)


def test_wilson_known_values():
    # z = 1.96: 0/10 -> [0, 0.2775]; 5/10 -> [0.2366, 0.7634]; 10/10 -> [0.7225, 1]
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def test_paired_interval_on_a_known_ratio():
    """Arm NMACs are a quarter of the unequipped ones (a subset): RR = 0.25. Conditional on the unequipped NMAC
    encounters the ratio is a binomial proportion, so its standard error is sqrt(p (1 - p) / k_ref)."""
    n, k_ref, k_arm = 4000, 1000, 250
    ref = np.zeros(n, bool)
    ref[:k_ref] = True
    arm = np.zeros(n, bool)
    arm[:k_arm] = True
    rr = paired_risk_ratio(arm, ref)
    assert rr.ratio == 0.25 and (rr.k_arm, rr.k_ref, rr.n) == (250, 1000, 4000)
    se = math.sqrt(0.25 * 0.75 / k_ref)
    assert rr.lo == pytest.approx(0.25 - 1.96 * se, abs=0.15 * 1.96 * se)
    assert rr.hi == pytest.approx(0.25 + 1.96 * se, abs=0.15 * 1.96 * se)
    # independent arms (no pairing) would need the wider Katz interval; the pairing narrows it
    katz_half = 1.96 * math.sqrt(1 / k_arm - 1 / n + 1 / k_ref - 1 / n)
    assert math.log(rr.hi / rr.lo) < 2 * katz_half


def test_risk_ratio_zero_counts():
    ref = np.array([True] * 20 + [False] * 80)
    none = np.zeros(100, bool)
    rr = paired_risk_ratio(none, ref)
    assert rr.ratio == 0.0 and rr.lo == 0.0 and 0.0 < rr.hi < 0.25
    undefined = paired_risk_ratio(ref, none)
    assert math.isnan(undefined.ratio) and "undefined" in undefined.note and undefined.hi == math.inf
    # no unequipped NMAC: T(theta) = sqrt(k_arm / theta), so the lower limit is k_arm / z^2 exactly
    assert undefined.lo == pytest.approx(20 / 1.959964**2, rel=1e-6)


def test_coincident_nmacs_give_a_proper_interval_not_1_1():
    """Arm and unequipped NMACs in the same 5 encounters: the score statistic reduces to sqrt(k (1 - theta) /
    theta) below 1 and -sqrt(k (theta - 1)) above, so the interval is [k / (k + z^2), 1 + z^2 / k]."""
    events = np.array([True] * 5 + [False] * 95)
    rr = paired_risk_ratio(events, events)
    z2 = 1.959964**2
    assert rr.ratio == 1.0
    assert (rr.lo, rr.hi) == pytest.approx((5 / (5 + z2), 1 + z2 / 5), rel=1e-6)


def test_constrained_mle_matches_a_numerical_maximisation():
    """The closed-form p21 under p_arm = theta p_ref equals a brute-force constrained maximum likelihood."""
    from scipy.optimize import minimize_scalar

    from study.mc.stats import constrained_p21

    for (n11, n12, n21, n22), theta in (
        ((1, 1, 7, 12), 0.4),
        ((30, 5, 12, 953), 0.8),
        ((3, 9, 2, 86), 2.5),
        ((0, 0, 6, 94), 0.2),
    ):
        n = n11 + n12 + n21 + n22

        def nll(p21, n11=n11, n12=n12, n21=n21, n=n, theta=theta):
            # p11 and p12 follow from the constraint, with p22 at its unconstrained MLE n22 / n
            s = (n11 + n12 + n21) / n
            p11 = (s - (1 + theta) * p21) / theta
            p12 = s - p11 - p21
            cells = np.array([p11, p12, p21])
            if (cells < 0).any():
                return 1e300
            with np.errstate(divide="ignore"):
                return -float(sum(k * np.log(p) for k, p in zip((n11, n12, n21), cells, strict=True) if k))

        s = (n11 + n12 + n21) / n
        lo, hi = max(0.0, s * (1 - theta)), s / (1 + theta)
        best = minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        assert constrained_p21(n11, n12, n21, n, theta) == pytest.approx(best.x, abs=1e-6)


@pytest.mark.parametrize(
    "cells, n, most",
    [
        ((0.10, 0.05, 0.20, 0.65), 200, 0.97),
        ((0.05, 0.002, 0.01, 0.938), 100, 1.0),
        ((0.02, 0.01, 0.03, 0.94), 400, 0.97),
    ],
)
def test_paired_interval_coverage_by_simulation(cells, n, most):
    """Coverage of the 95 % interval over 2000 simulated studies, for ratios 0.5, 0.87 (rare discordant pairs:
    about half the samples have none, where the paired bootstrap said [1, 1] and missed; the score interval is
    conservative there) and 0.6. Binomial SE of the coverage 0.5 %."""
    from study.mc.stats import paired_ratio_interval

    rng = np.random.default_rng(7)
    p11, p12, p21, _ = cells
    theta = (p11 + p12) / (p11 + p21)
    covered = total = 0
    for n11, n12, n21, _n22 in rng.multinomial(n, cells, size=2000):
        if n11 + n21 == 0:  # ratio undefined in that sample; the interval [k/z^2, inf] is not a two-sided one
            continue
        lo, hi = paired_ratio_interval(int(n11), int(n12), int(n21), n)
        covered += lo <= theta <= hi
        total += 1
    assert 0.93 <= covered / total <= most


def test_summarize_counts_rates_per_arm():
    rows = []
    for i in range(10):
        threatening = i < 8
        for arm in (0, 1):
            nmac = threatening and (i < 4 if arm == 0 else i < 1)
            rows.append(
                {
                    "encounter_index": i,
                    "arm_id": arm,
                    "arm_name": ["unequipped", "x"][arm],
                    "status": "ok",
                    "threatening": threatening,
                    "nmac": nmac,
                    "lowc": nmac or i == 5,
                    "maneuvered": arm == 1 and i in (3, 8),
                    "min_separation_m": float(i),
                    "max_path_deviation_m": 0.0,
                    "time_to_rejoin_s": math.nan,
                }
            )
    s = summarize(pd.DataFrame(rows)).set_index("arm")
    assert (s.loc["unequipped", "nmac_k"], s.loc["unequipped", "nmac_n"]) == (4, 8)
    assert s.loc["x", "risk_ratio"] == 0.25
    assert (s.loc["x", "false_maneuver_k"], s.loc["x", "false_maneuver_n"]) == (1, 2)
    assert s.loc["x", "lowc_k"] == 2
    assert (s.loc["x", "nmac_lo"], s.loc["x", "nmac_hi"]) == pytest.approx(wilson_interval(1, 8))
    assert s.loc["x", "min_separation_m_p50"] == 3.5


def _weighted_table():
    # 6 encounters, 3 arms; weights 1..6. Column 2 is a second reference (a baseline).
    w = np.arange(1.0, 7.0)
    y = np.array([[1, 0, 1], [1, 1, 1], [0, 1, 0], [0, 0, 1], [1, 0, 0], [0, 1, 1]], float)
    mask = np.array([1, 0, 1, 1, 0, 1], float)
    return w, y, mask


def test_weighted_summary_against_a_chosen_reference_and_under_a_mask_by_hand():
    from study.mc.stats import weighted_paired_summary

    w, y, mask = _weighted_table()
    s = weighted_paired_summary({"a": y, "b": y}, w, seed=3, replicates=400, reference={"b": 2}, masks={"b": mask})
    a, b = s["a"], s["b"]
    # Unmasked, against column 0: sum(w y_arm) / sum(w) and sum(w y_arm) / sum(w y_0).
    assert [r["rate"] for r in a] == pytest.approx([8 / 21, 11 / 21, 13 / 21])
    assert [r["ratio"] for r in a] == pytest.approx([1.0, 11 / 8, 13 / 8])
    # Masked (encounters 0, 2, 3, 5: weight 14), against column 2.
    assert [r["rate"] for r in b] == pytest.approx([1 / 14, 9 / 14, 11 / 14])
    assert [r["ratio"] for r in b] == pytest.approx([1 / 11, 9 / 11, 1.0])
    assert [r["count"] for r in b] == [1, 2, 3] and [r["count"] for r in a] == [3, 3, 4]
    assert b[2]["ratio_lo"] == b[2]["ratio_hi"] == 1.0  # the reference against itself, in every resample
    for r in a + b:
        assert r["lo"] <= r["rate"] <= r["hi"] and r["ratio_lo"] <= r["ratio"] <= r["ratio_hi"]
    with pytest.raises(ValueError, match="masks for metrics not in events"):
        weighted_paired_summary({"a": y}, w, masks={"c": mask})
    with pytest.raises(ValueError, match="reference column 3"):
        weighted_paired_summary({"a": y}, w, reference=3)
    with pytest.raises(ValueError, match="one value per encounter"):
        weighted_paired_summary({"a": y}, w, masks={"a": mask[:4]})


def test_weighted_ratio_interval_is_paired():
    """An arm that differs from the reference on one encounter of 40 events: the paired interval is a few per cent
    wide; resampling the two arms independently would give about [0.6, 1.5]."""
    from study.mc.stats import weighted_paired_summary

    ref = np.zeros(200)
    ref[:40] = 1.0
    arm = ref.copy()
    arm[0] = 0.0
    r = weighted_paired_summary({"nmac": np.column_stack([ref, arm])}, np.ones(200), seed=5)["nmac"][1]
    assert r["ratio"] == pytest.approx(39 / 40)
    assert 0.9 <= r["ratio_lo"] < 39 / 40 and r["ratio_hi"] == 1.0


def test_weighted_masked_rate_and_ratio_coverage_by_simulation():
    """300 simulated weighted studies (weights 1 or 4; P(event) 0.3 at weight 1 and 0.1 at 4 for the reference
    column 1, half that for arm 0; a mask on 40 % of the encounters): the 95 % intervals of the masked rate
    (truth (0.15 + 0.2) / 2.5 = 0.14) and of the ratio against column 1 (truth 0.5) cover in 89-99 % of the studies
    (binomial SE 1.3 %). A denominator that ignored the mask would put the rate near 0.4 x 0.14 and never cover."""
    from study.mc.stats import weighted_paired_summary

    rng = np.random.default_rng(11)
    n, sims = 150, 300
    cover_rate = cover_ratio = 0
    for k in range(sims):
        heavy = rng.random(n) < 0.5
        w = np.where(heavy, 4.0, 1.0)
        p_ref = np.where(heavy, 0.1, 0.3)
        u = rng.random(n)
        ref, arm = (u < p_ref).astype(float), (u < 0.5 * p_ref).astype(float)  # paired: the arm's events are nested
        mask = rng.random(n) < 0.4
        s = weighted_paired_summary(
            {"r": np.column_stack([arm, ref]), "m": np.column_stack([ref])},
            w,
            seed=k,
            replicates=400,
            reference={"r": 1},
            masks={"m": mask},
        )
        cover_rate += s["m"][0]["lo"] <= 0.14 <= s["m"][0]["hi"]
        cover_ratio += s["r"][0]["ratio_lo"] <= 0.5 <= s["r"][0]["ratio_hi"]
    assert 0.89 <= cover_rate / sims <= 0.99
    assert 0.89 <= cover_ratio / sims <= 0.99
