"""Study metrics with uncertainty: rates with Wilson intervals, the paired risk ratio, distribution summaries.

Definitions (``study.encounter.metrics`` holds the thresholds; every rate is over runs with status 'ok'):

    P(NMAC)         share of threatening encounters with an NMAC: closer than 500 ft (152.4 m) horizontally and
                    100 ft (30.48 m) vertically at the same time.
    risk ratio      P(NMAC | arm) / P(NMAC | unequipped), on the threatening encounters flown ok in both.
    LoWC rate       share of threatening encounters that lose well clear, the small-UAS well clear of
                    ASTM F3442/F3442M: 2000 ft (609.6 m) horizontally and 250 ft (76.2 m) vertically.
    false maneuver  share of non-threatening encounters in which the SAA manoeuvred at all.

Intervals. Every rate gets the Wilson score interval: unlike the Wald interval it stays inside [0, 1] and keeps
its coverage at 0 and n successes, which is where a good SAA lives. The risk ratio gets a paired bootstrap over
encounters: both arms fly the same encounters on the same seeds, so their NMAC counts are correlated and the Katz
log interval (two independent binomials) would be too wide, and it has no answer for zero counts. Resampling
encounters only changes the counts of the four (arm, unequipped) NMAC cells, so the bootstrap draws those counts
from a multinomial: exactly the resampling of encounters, in O(n_boot) whatever the study size. Zero counts:
no unequipped NMAC -> the ratio is undefined (NaN, with a note); no arm NMAC -> the ratio is 0 and the interval
is [0, upper], the upper bound being the arm's Wilson upper limit over the unequipped P(NMAC) (one-sided, noted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.stats import norm

BOOTSTRAP_DRAWS = 10_000
BOOTSTRAP_SEED = 20_240_611


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n``; ``(0, 1)`` when ``n == 0``."""
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return 0.0, 1.0
    z = float(norm.ppf(0.5 + confidence / 2.0))
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class RiskRatio:
    ratio: float
    lo: float
    hi: float
    k_arm: int
    k_ref: int
    n: int
    note: str = ""


def paired_risk_ratio(event_arm, event_ref, confidence: float = 0.95, n_boot: int = BOOTSTRAP_DRAWS,
                      seed: int = BOOTSTRAP_SEED) -> RiskRatio:
    """Risk ratio ``sum(event_arm) / sum(event_ref)`` of paired outcomes (same encounters), paired bootstrap CI."""
    a = np.asarray(event_arm, dtype=bool)
    r = np.asarray(event_ref, dtype=bool)
    if a.shape != r.shape or a.ndim != 1:
        raise ValueError("event_arm and event_ref must be 1-D and of the same length (paired by encounter)")
    n = int(a.size)
    k_arm, k_ref = int(a.sum()), int(r.sum())
    if k_ref == 0:
        return RiskRatio(math.nan, math.nan, math.nan, k_arm, k_ref, n, "no unequipped NMAC: ratio undefined")
    ratio = k_arm / k_ref
    if k_arm == 0:
        upper = wilson_interval(0, n, confidence)[1] / (k_ref / n)
        return RiskRatio(0.0, 0.0, upper, k_arm, k_ref, n, "no arm NMAC: [0, Wilson upper / P_ref]")
    # Cells: both, arm only, unequipped only, neither.
    both = int(np.sum(a & r))
    cells = np.array([both, k_arm - both, k_ref - both, n - k_arm - k_ref + both], dtype=float) / n
    rng = np.random.default_rng(seed)
    draws = rng.multinomial(n, cells, size=n_boot)
    num = draws[:, 0] + draws[:, 1]
    den = draws[:, 0] + draws[:, 2]
    valid = den > 0
    ratios = num[valid] / den[valid]
    tail = (1.0 - confidence) / 2.0
    lo, hi = (float(x) for x in np.quantile(ratios, [tail, 1.0 - tail]))
    note = ""
    dropped = 1.0 - valid.mean()
    if dropped > 0:
        note = f"{dropped:.1%} of resamples had no unequipped NMAC"
        if dropped > tail:
            hi, note = math.inf, note + ": upper limit unbounded"
    return RiskRatio(ratio, lo, hi, k_arm, k_ref, n, note)


def _rate(flags: pd.Series, confidence: float) -> dict[str, float]:
    f = flags.dropna().astype(bool)
    k, n = int(f.sum()), int(f.size)
    lo, hi = wilson_interval(k, n, confidence)
    return {"k": k, "n": n, "rate": k / n if n else math.nan, "lo": lo, "hi": hi}


def _distribution(values: pd.Series) -> dict[str, float]:
    v = values.dropna().astype(float).to_numpy()
    if v.size == 0:
        return {"n": 0, "mean": math.nan, "p05": math.nan, "p50": math.nan, "p95": math.nan, "min": math.nan,
                "max": math.nan}
    p05, p50, p95 = np.quantile(v, [0.05, 0.5, 0.95])
    return {"n": int(v.size), "mean": float(v.mean()), "p05": float(p05), "p50": float(p50), "p95": float(p95),
            "min": float(v.min()), "max": float(v.max())}


def summarize(df: pd.DataFrame, confidence: float = 0.95, n_boot: int = BOOTSTRAP_DRAWS,
              seed: int = BOOTSTRAP_SEED) -> pd.DataFrame:
    """One row per arm from ``store.load_results``: rates with intervals, risk ratio, distribution summaries."""
    ok = df[df["status"] == "ok"]
    threat = ok[ok["threatening"].astype(bool)]
    ref = threat[threat["arm_id"] == 0].set_index("encounter_index")["nmac"]
    rows = []
    for (arm_id, name), runs in df.groupby(["arm_id", "arm_name"], sort=True):
        a_ok = ok[ok["arm_id"] == arm_id]
        a_thr = threat[threat["arm_id"] == arm_id]
        a_safe = a_ok[~a_ok["threatening"].astype(bool)]
        row: dict[str, object] = {"arm_id": int(arm_id), "arm": name, "runs": len(runs),
                                  "failed": int((runs["status"] == "failed").sum()),
                                  "threatening": len(a_thr), "non_threatening": len(a_safe)}
        for label, flags in (("nmac", a_thr["nmac"]), ("lowc", a_thr["lowc"]),
                             ("false_maneuver", a_safe["maneuvered"]), ("maneuver", a_thr["maneuvered"])):
            for key, value in _rate(flags, confidence).items():
                row[f"{label}_{key}"] = value
        paired = a_thr.set_index("encounter_index")["nmac"]
        common = paired.index.intersection(ref.index)
        rr = paired_risk_ratio(paired.loc[common].astype(bool).to_numpy(), ref.loc[common].astype(bool).to_numpy(),
                               confidence, n_boot, seed)
        row.update(risk_ratio=rr.ratio, risk_ratio_lo=rr.lo, risk_ratio_hi=rr.hi, risk_ratio_note=rr.note)
        for metric in ("min_separation_m", "max_path_deviation_m", "time_to_rejoin_s"):
            for key, value in _distribution(a_thr[metric]).items():
                row[f"{metric}_{key}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def format_summary(summary: pd.DataFrame) -> str:
    """A plain-text table of the main numbers of ``summarize``."""
    lines = [f"{'arm':<28} {'P(NMAC) [95% CI]':<26} {'risk ratio [95% CI]':<24} {'LoWC rate [95% CI]':<26} "
             f"{'false man. [95% CI]':<26} {'min sep p50 m':>13}"]

    def rate(r, key):
        return f"{r[f'{key}_k']}/{r[f'{key}_n']} [{r[f'{key}_lo']:.3f}, {r[f'{key}_hi']:.3f}]"

    for _, r in summary.iterrows():
        if r["arm_id"] == 0:
            rr = "(reference)"
        elif math.isnan(r["risk_ratio"]):
            rr = "undefined"
        else:
            rr = f"{r['risk_ratio']:.3f} [{r['risk_ratio_lo']:.3f}, {r['risk_ratio_hi']:.3f}]"
        lines.append(f"{str(r['arm'])[:28]:<28} {rate(r, 'nmac'):<26} {rr:<24} {rate(r, 'lowc'):<26} "
                     f"{rate(r, 'false_maneuver'):<26} {r['min_separation_m_p50']:>13.1f}")
    return "\n".join(lines)
