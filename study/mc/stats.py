"""Study metrics with uncertainty: rates with Wilson intervals, the paired risk ratio, distribution summaries.

Definitions (``study.encounter.metrics`` holds the thresholds; every rate is over runs with status 'ok'):

    P(NMAC)         share of threatening encounters with an NMAC: closer than 500 ft (152.4 m) horizontally and
                    100 ft (30.48 m) vertically at the same time.
    risk ratio      P(NMAC | arm) / P(NMAC | unequipped), on the threatening encounters flown ok in both.
    LoWC rate       share of threatening encounters that lose well clear, the small-UAS well clear of
                    ASTM F3442/F3442M: 2000 ft (609.6 m) horizontally and 250 ft (76.2 m) vertically.
    false maneuver  share of non-threatening encounters in which the SAA manoeuvred at all.

Intervals. Every rate gets the Wilson score interval: unlike the Wald interval it stays inside [0, 1] and keeps
its coverage at 0 and n successes, which is where a good SAA lives. The risk ratio gets the score interval for the
ratio of two paired proportions (Tang, Tang & Chan 2003; Nam & Blackwelder 2002): both arms fly the same
encounters on the same seeds, so their NMACs are correlated, which the Katz log interval (two independent
binomials) ignores. The interval is every ratio theta that a score test of ``p_arm = theta p_ref`` does not reject,
the variance taken at the maximum-likelihood cell probabilities under that hypothesis (closed form,
``constrained_p21``). It stays proper where a bootstrap over encounters degenerates: when the arm and the
unequipped NMACs coincide encounter for encounter every resample gives the ratio 1, while the score interval is
``[k / (k + z^2), 1 + z^2 / k]``. Zero arm NMACs give ``[0, upper]``; zero unequipped NMACs give an undefined
ratio (NaN) and ``[k_arm / z^2, inf]``. docs/monte-carlo.md has the choice and its coverage check.

Weighted studies (an encounter set with importance weights, ``study.mc.encounter_study``): every rate is the
self-normalised weighted mean with ``w = weight * flux_weight_m_s``, the risk ratio the ratio of two such sums, on
the encounters flown ok in every arm; the intervals are percentiles of a bootstrap over encounters with one
resample of encounters shared by every arm and every metric (``weighted_paired_summary``: paired, and valid for
weighted data), and beside each rate its n, the Kish effective sample size ``(sum w)^2 / sum w^2`` and the failed
runs. When an arm's events equal the reference's encounter for encounter every resample gives 1: the note says so.
The reference arm of the ratios is choosable per metric, and a metric's rate may be taken over a mask of the
encounters (false manoeuvres over the non-threatening ones) inside the same resample; ``study.mc.encounter_set``,
``weighted_summary`` and ``study.mc.variant_eval`` all use this one implementation.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import brentq
from scipy.stats import norm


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


def constrained_p21(n11: int, n12: int, n21: int, n: int, theta: float) -> float:
    """Maximum-likelihood probability of the cell (arm no, unequipped yes) under ``p_arm = theta p_ref``: the
    feasible root of A x^2 + B x + C = 0 (Tang, Tang & Chan 2003, eq. 4)."""
    a = n * (1.0 + theta)
    b = (n11 + n21) * theta**2 - (n11 + n12 + 2 * n21)
    c = n21 * (1.0 - theta) * (n11 + n12 + n21) / n
    return max(0.0, (-b + math.sqrt(max(0.0, b * b - 4.0 * a * c))) / (2.0 * a))


def paired_score_statistic(n11: int, n12: int, n21: int, n: int, theta: float) -> float:
    """Score statistic of ``p_arm = theta p_ref`` for paired counts (n11 both, n12 arm only, n21 unequipped only);
    decreasing in theta, standard normal under the hypothesis for large n."""
    num = n11 + n12 - theta * (n11 + n21)
    var = n * ((1.0 + theta) * constrained_p21(n11, n12, n21, n, theta) + (n11 + n12 + n21) / n * (theta - 1.0))
    if var <= 0.0:
        return 0.0 if num == 0 else math.copysign(math.inf, num)
    return num / math.sqrt(var)


def paired_ratio_interval(n11: int, n12: int, n21: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Score interval of ``p_arm / p_ref`` from paired counts: ``{theta : |T(theta)| <= z}``."""
    z = float(norm.ppf(0.5 + confidence / 2.0))
    k_arm, k_ref = n11 + n12, n11 + n21

    def t(log_theta: float, target: float) -> float:
        return paired_score_statistic(n11, n12, n21, n, math.exp(log_theta)) - target

    lo_edge, hi_edge = math.log(1e-9), math.log(1e9)
    lo = 0.0 if k_arm == 0 else math.exp(brentq(t, lo_edge, hi_edge, args=(z,), xtol=1e-12))
    hi = math.inf if k_ref == 0 else math.exp(brentq(t, lo_edge, hi_edge, args=(-z,), xtol=1e-12))
    return lo, hi


def paired_risk_ratio(event_arm, event_ref, confidence: float = 0.95) -> RiskRatio:
    """Risk ratio ``sum(event_arm) / sum(event_ref)`` of paired outcomes (same encounters), with the paired score
    interval (``paired_ratio_interval``)."""
    a = np.asarray(event_arm, dtype=bool)
    r = np.asarray(event_ref, dtype=bool)
    if a.shape != r.shape or a.ndim != 1:
        raise ValueError("event_arm and event_ref must be 1-D and of the same length (paired by encounter)")
    n = int(a.size)
    k_arm, k_ref = int(a.sum()), int(r.sum())
    if n == 0:
        return RiskRatio(math.nan, math.nan, math.nan, 0, 0, 0, "no paired encounters")
    n11 = int(np.sum(a & r))
    lo, hi = paired_ratio_interval(n11, k_arm - n11, k_ref - n11, n, confidence)
    if k_ref == 0:
        note = "no unequipped NMAC: ratio undefined" + ("" if k_arm else ", interval [0, inf]")
        return RiskRatio(math.nan, lo, hi, k_arm, k_ref, n, note)
    return RiskRatio(k_arm / k_ref, lo, hi, k_arm, k_ref, n, "no arm NMAC: one-sided [0, upper]" if k_arm == 0 else "")


def _rate(flags: pd.Series, confidence: float) -> dict[str, float]:
    f = flags.dropna().astype(bool)
    k, n = int(f.sum()), int(f.size)
    lo, hi = wilson_interval(k, n, confidence)
    return {"k": k, "n": n, "rate": k / n if n else math.nan, "lo": lo, "hi": hi}


def _distribution(values: pd.Series) -> dict[str, float]:
    v = values.dropna().astype(float).to_numpy()
    if v.size == 0:
        return {
            "n": 0,
            "mean": math.nan,
            "p05": math.nan,
            "p50": math.nan,
            "p95": math.nan,
            "min": math.nan,
            "max": math.nan,
        }
    p05, p50, p95 = np.quantile(v, [0.05, 0.5, 0.95])
    return {
        "n": int(v.size),
        "mean": float(v.mean()),
        "p05": float(p05),
        "p50": float(p50),
        "p95": float(p95),
        "min": float(v.min()),
        "max": float(v.max()),
    }


def summarize(df: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """One row per arm from ``store.load_results``: rates with intervals, risk ratio, distribution summaries.
    A weighted store (an encounter set) gets ``weighted_summary`` instead."""
    if is_weighted(df):
        return weighted_summary(df, confidence)
    ok = df[df["status"] == "ok"]
    threat = ok[ok["threatening"].astype(bool)]
    ref = threat[threat["arm_id"] == 0].set_index("encounter_index")["nmac"]
    rows = []
    for (arm_id, name), runs in df.groupby(["arm_id", "arm_name"], sort=True):
        a_ok = ok[ok["arm_id"] == arm_id]
        a_thr = threat[threat["arm_id"] == arm_id]
        a_safe = a_ok[~a_ok["threatening"].astype(bool)]
        row: dict[str, object] = {
            "arm_id": int(arm_id),
            "arm": name,
            "runs": len(runs),
            "failed": int((runs["status"] == "failed").sum()),
            "threatening": len(a_thr),
            "non_threatening": len(a_safe),
        }
        for label, flags in (
            ("nmac", a_thr["nmac"]),
            ("lowc", a_thr["lowc"]),
            ("false_maneuver", a_safe["maneuvered"]),
            ("maneuver", a_thr["maneuvered"]),
        ):
            for key, value in _rate(flags, confidence).items():
                row[f"{label}_{key}"] = value
        paired = a_thr.set_index("encounter_index")["nmac"]
        common = paired.index.intersection(ref.index)
        rr = paired_risk_ratio(
            paired.loc[common].astype(bool).to_numpy(), ref.loc[common].astype(bool).to_numpy(), confidence
        )
        row.update(
            risk_ratio=rr.ratio,
            risk_ratio_lo=rr.lo,
            risk_ratio_hi=rr.hi,
            risk_ratio_note=rr.note,
            weighted=False,
            n=len(a_thr),
            ess=float(len(a_thr)),
        )
        row["never_in_view"], row["never_in_view_share"] = _never_in_view(a_thr)
        for metric in ("min_separation_m", "max_path_deviation_m", "time_to_rejoin_s"):
            for key, value in _distribution(a_thr[metric]).items():
                row[f"{metric}_{key}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


BOOTSTRAP_REPLICATES = 2000
_CHUNK = 250  # replicates per block (memory: block x encounters floats)


def effective_sample_size(w) -> float:
    """Kish's effective sample size of weights ``w``: ``(sum w)^2 / sum w^2`` (n for equal weights)."""
    w = np.asarray(w, dtype=float)
    s2 = float(np.sum(w * w))
    return float(np.sum(w) ** 2 / s2) if s2 > 0 else 0.0


def weighted_paired_summary(
    events: dict[str, np.ndarray],
    w,
    seed: int = 0,
    replicates: int = BOOTSTRAP_REPLICATES,
    confidence: float = 0.95,
    reference: int | dict[str, int] = 0,
    masks: dict[str, np.ndarray] | None = None,
) -> dict[str, list]:
    """Weighted rates and risk ratios of paired arms with bootstrap intervals over encounters.

    ``events[name]`` is an (encounters, arms) 0/1 array; ``w`` the encounters' weights. ``reference`` is the column
    the ratios of every metric are taken against (default 0, unequipped), or per name (a dict; names left out use
    column 0), e.g. the same events once against unequipped and once against a baseline. ``masks[name]``, an
    (encounters,) 0/1 array, restricts that metric's rate to the masked encounters, ``sum(w m y) / sum(w m)`` (a
    false-manoeuvre rate over the non-threatening encounters); the resample stays the one of every other metric.
    A subset of the study (say, the encounters seen early) is a selection of the rows before the call.

    One multinomial resample of the encounters (the same for every arm and every metric) per replicate; a resample
    with no weight under a mask, or no reference event, gives no value (0/0, left out of the percentiles; a
    positive count over 0 is kept as inf). Returns per name one dict per arm: ``rate, lo, hi, count, ratio,
    ratio_lo, ratio_hi, note``; ``rate`` is NaN when the mask selects no weight.
    """
    w, ys, refs, m = _paired_inputs(events, w, reference, masks or {})
    wm = {name: w * v for name, v in m.items()}
    wy = {name: wm[name][:, None] * y for name, y in ys.items()}
    sums, totals = _bootstrap_sums(wy, wm, w.size, seed, replicates)
    q = [50.0 * (1.0 - confidence), 50.0 * (1.0 + confidence)]
    return {
        name: _paired_rows(y, m[name], wy[name], float(wm[name].sum()), sums[name], totals[name], refs[name], q)
        for name, y in ys.items()
    }


def _paired_inputs(events: dict[str, np.ndarray], w, reference: int | dict[str, int], masks: dict[str, np.ndarray]):
    """The checked inputs of ``weighted_paired_summary``: weights, events, reference column and mask per name."""
    w = np.asarray(w, dtype=float)
    n = w.size
    if n == 0 or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError("weighted rates need at least one encounter and finite weights >= 0, not all 0")
    if set(masks) - set(events):
        raise ValueError(f"masks for metrics not in events: {sorted(set(masks) - set(events))}")
    refs = {name: int(reference.get(name, 0) if isinstance(reference, dict) else reference) for name in events}
    ys = {name: np.asarray(y, dtype=float) for name, y in events.items()}
    for name, y in ys.items():
        if y.ndim != 2 or y.shape[0] != n or not 0 <= refs[name] < y.shape[1]:
            raise ValueError(
                f"events[{name!r}] must be (encounters={n}, arms) with the reference column "
                f"{refs[name]} among its arms, got shape {y.shape}"
            )
    m = {name: np.asarray(masks[name], dtype=float) if name in masks else np.ones(n) for name in events}
    for name, v in m.items():
        if v.shape != (n,):
            raise ValueError(f"masks[{name!r}] must have one value per encounter ({n}), got shape {v.shape}")
    return w, ys, refs, m


def _bootstrap_sums(wy: dict[str, np.ndarray], wm: dict[str, np.ndarray], n: int, seed: int, replicates: int):
    """Per name, the (replicates, arms) weighted event sums and the (replicates,) weight totals of one multinomial
    resample of the ``n`` encounters per replicate, the same resample for every name."""
    rng = np.random.default_rng(seed)
    sums: dict[str, list] = {name: [] for name in wy}
    totals: dict[str, list] = {name: [] for name in wy}
    for start in range(0, replicates, _CHUNK):
        counts = rng.multinomial(n, np.full(n, 1.0 / n), size=min(_CHUNK, replicates - start)).astype(float)
        for name, v in wy.items():
            sums[name].append(counts @ v)
            totals[name].append(counts @ wm[name])
    return (
        {name: np.concatenate(x) for name, x in sums.items()},
        {name: np.concatenate(x) for name, x in totals.items()},
    )


def _percentiles(x: np.ndarray, q: list[float]) -> tuple[float, float]:
    x = x[~np.isnan(x)]
    if not x.size:
        return math.nan, math.nan
    with np.errstate(invalid="ignore"):
        p = np.percentile(x, q)
    return tuple(math.inf if math.isnan(v) else float(v) for v in p)  # NaN here: inf - inf between two infs


def _paired_rows(y, mask, wy, denom: float, boot, total, r: int, q: list[float]) -> list[dict]:
    """One metric's row per arm of ``weighted_paired_summary`` from its bootstrap sums ``boot`` and ``total``."""
    point = wy.sum(axis=0)
    rows = []
    for a in range(y.shape[1]):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio_boot = boot[:, a] / boot[:, r]
            rate_boot = boot[:, a] / total
        note = ""
        if point[r] <= 0:
            note = "no reference event: ratio undefined"
        elif a != r and np.array_equal(y[:, a], y[:, r]):
            note = "same events as the reference in every encounter: the bootstrap interval is [1, 1]"
        r_lo, r_hi = _percentiles(ratio_boot, q)
        lo, hi = _percentiles(rate_boot, q)
        rows.append(
            {
                "rate": float(point[a] / denom) if denom > 0 else math.nan,
                "lo": lo,
                "hi": hi,
                "count": int(np.sum(y[:, a] * mask)),
                "ratio": float(point[a] / point[r]) if point[r] > 0 else math.nan,
                "ratio_lo": r_lo,
                "ratio_hi": r_hi,
                "note": note,
            }
        )
    return rows


def is_weighted(df: pd.DataFrame) -> bool:
    """A store's runs carry importance weights (an encounter-set study)."""
    return "weight" in df.columns and bool(pd.to_numeric(df["weight"], errors="coerce").notna().any())


def _first_detection(df: pd.DataFrame) -> pd.Series:
    """``first_detection_s`` of every run from its metrics JSON (NaN: never detected, or not recorded)."""
    if "metrics_json" not in df.columns:
        return pd.Series(math.nan, index=df.index)
    return pd.Series(
        [
            json.loads(s).get("first_detection_s", math.nan) if isinstance(s, str) else math.nan
            for s in df["metrics_json"]
        ],
        index=df.index,
        dtype=float,
    )


def _never_in_view(runs: pd.DataFrame) -> tuple[int, float]:
    seen = _first_detection(runs)
    if seen.empty:
        return 0, math.nan
    never = int(seen.isna().sum())
    return never, never / len(seen)


# A weighted summary's statistics when no encounter was flown ok in every arm.
_NO_PAIRED_STATS = {
    "rate": math.nan,
    "lo": math.nan,
    "hi": math.nan,
    "count": 0,
    "ratio": math.nan,
    "ratio_lo": math.nan,
    "ratio_hi": math.nan,
    "note": "no encounter flown ok in every arm",
}


def weighted_summary(
    df: pd.DataFrame, confidence: float = 0.95, seed: int = 0, replicates: int = BOOTSTRAP_REPLICATES
) -> pd.DataFrame:
    """``summarize`` for a weighted store: weighted P(NMAC), P(LoWC) and risk ratios (NMAC and LoWC) with the
    paired weighted bootstrap, on the encounters flown ok in every arm; n, ESS and failed runs per arm."""
    arms = df[["arm_id", "arm_name"]].drop_duplicates().sort_values("arm_id")
    arm_ids = arms["arm_id"].tolist()
    ok = df[df["status"] == "ok"]
    complete = ok.groupby("encounter_index")["arm_id"].nunique()
    encs = complete.index[complete == len(arm_ids)]
    used = ok[ok["encounter_index"].isin(encs)]
    first = used[used["arm_id"] == arm_ids[0]].set_index("encounter_index").loc[encs]
    w = (first["weight"] * first["flux_weight_m_s"].fillna(1.0)).to_numpy(float)
    events = {
        k: used.pivot(index="encounter_index", columns="arm_id", values=k).loc[encs, arm_ids].astype(float).to_numpy()
        for k in ("nmac", "lowc")
    }
    stats = weighted_paired_summary(events, w, seed, replicates, confidence) if len(encs) else None
    ess = effective_sample_size(w) if len(encs) else 0.0
    rows = []
    for a, (arm_id, name) in enumerate(zip(arms["arm_id"], arms["arm_name"], strict=True)):
        runs = df[df["arm_id"] == arm_id]
        a_used = used[used["arm_id"] == arm_id]
        never, never_share = _never_in_view(a_used)
        row: dict[str, object] = {
            "arm_id": int(arm_id),
            "arm": name,
            "runs": len(runs),
            "failed": int((runs["status"] == "failed").sum()),
            "threatening": len(a_used),
            "non_threatening": 0,
            "weighted": True,
            "n": int(len(encs)),
            "ess": ess,
            "never_in_view": never,
            "never_in_view_share": never_share,
        }
        for k in ("nmac", "lowc"):
            row.update(_weighted_columns(k, stats[k][a] if stats else _NO_PAIRED_STATS, int(len(encs))))
        for label, flags in (("false_maneuver", a_used["maneuvered"].iloc[:0]), ("maneuver", a_used["maneuvered"])):
            for key, value in _rate(flags, confidence).items():
                row[f"{label}_{key}"] = value
        for metric in ("min_separation_m", "max_path_deviation_m", "time_to_rejoin_s"):
            for key, value in _distribution(a_used[metric]).items():
                row[f"{metric}_{key}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def _weighted_columns(k: str, s: dict, n: int) -> dict[str, object]:
    """The summary columns of event ``k`` (nmac, lowc) from its ``weighted_paired_summary`` row ``s``."""
    prefix = "risk_ratio" if k == "nmac" else "lowc_risk_ratio"
    return {
        f"{k}_k": s["count"],
        f"{k}_n": n,
        f"{k}_rate": s["rate"],
        f"{k}_lo": s["lo"],
        f"{k}_hi": s["hi"],
        prefix: s["ratio"],
        f"{prefix}_lo": s["ratio_lo"],
        f"{prefix}_hi": s["ratio_hi"],
        f"{prefix}_note": s["note"],
    }


def format_weighted_summary(summary: pd.DataFrame) -> str:
    """The plain-text table of ``weighted_summary``: weighted rates and risk ratios with their intervals, beside
    the arm's n, effective sample size and failed runs."""
    lines = [
        f"{'arm':<28} {'n':>5} {'ESS':>7} {'failed':>6}  {'P(NMAC) [95% CI] (count)':<30} "
        f"{'risk ratio [95% CI]':<22} {'P(LoWC) [95% CI]':<22} {'LoWC ratio [95% CI]':<22} {'not seen':>8}"
    ]

    def ci(r, a, b, c):
        return f"{r[a]:.3f} [{r[b]:.3f}, {r[c]:.3f}]" if math.isfinite(r[a]) else "undefined"

    for _, r in summary.iterrows():
        ref = r["arm_id"] == 0
        nmac = f"{ci(r, 'nmac_rate', 'nmac_lo', 'nmac_hi')} ({r['nmac_k']})"
        rr = "(reference)" if ref else ci(r, "risk_ratio", "risk_ratio_lo", "risk_ratio_hi")
        lrr = "(reference)" if ref else ci(r, "lowc_risk_ratio", "lowc_risk_ratio_lo", "lowc_risk_ratio_hi")
        lines.append(
            f"{str(r['arm'])[:28]:<28} {r['n']:>5} {r['ess']:>7.1f} {r['failed']:>6}  {nmac:<30} {rr:<22} "
            f"{ci(r, 'lowc_rate', 'lowc_lo', 'lowc_hi'):<22} {lrr:<22} {r['never_in_view']:>8}"
        )
    lines.append(
        "weighted by importance x flux weight; 95 % intervals: paired bootstrap over encounters (one resample "
        "shared by all arms); n: encounters flown ok in every arm; not seen: intruder never detected"
    )
    failed = int(summary["failed"].sum()) if len(summary) else 0
    if failed:
        lines.append(
            f"{failed} failed runs: their encounters are left out of every arm (their reasons: the error "
            "column of saa export --csv)"
        )
    notes = [
        f"{r['arm']}: {r['risk_ratio_note']}"
        for _, r in summary.iterrows()
        if r["arm_id"] != 0 and r["risk_ratio_note"]
    ]
    lines += notes
    return "\n".join(lines)


def format_summary(summary: pd.DataFrame) -> str:
    """A plain-text table of the main numbers of ``summarize``: every rate as k/n with its interval, beside the
    arm's runs and how many of them failed (left out of every rate). A weighted summary is printed by
    ``format_weighted_summary``."""
    if len(summary) and "weighted" in summary.columns and bool(summary["weighted"].iloc[0]):
        return format_weighted_summary(summary)
    lines = [
        f"{'arm':<28} {'runs (failed)':>14} {'P(NMAC) [95% CI]':<26} {'risk ratio [95% CI]':<24} "
        f"{'LoWC rate [95% CI]':<26} {'false man. [95% CI]':<26} {'min sep p50 m':>13}"
    ]

    def rate(r, key):
        return f"{r[f'{key}_k']}/{r[f'{key}_n']} [{r[f'{key}_lo']:.3f}, {r[f'{key}_hi']:.3f}]"

    for _, r in summary.iterrows():
        if r["arm_id"] == 0:
            rr = "(reference)"
        elif math.isnan(r["risk_ratio"]):
            rr = "undefined"
        else:
            rr = f"{r['risk_ratio']:.3f} [{r['risk_ratio_lo']:.3f}, {r['risk_ratio_hi']:.3f}]"
        runs = f"{r['runs']} ({r['failed']})"
        lines.append(
            f"{str(r['arm'])[:28]:<28} {runs:>14} {rate(r, 'nmac'):<26} {rr:<24} {rate(r, 'lowc'):<26} "
            f"{rate(r, 'false_maneuver'):<26} {r['min_separation_m_p50']:>13.1f}"
        )
    failed = int(summary["failed"].sum()) if len(summary) else 0
    if failed:
        lines.append(
            f"{failed} failed runs are left out of every rate above (their reasons: the error column of "
            "saa export --csv)"
        )
    return "\n".join(lines)
