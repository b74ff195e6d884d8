"""Coverage of the paired 95 % risk-ratio interval when a study stops at ``--until-halfwidth`` (docs/monte-carlo.md).

Draws paired Bernoulli outcomes with a known risk ratio, one encounter batch at a time, applies the stopping rule of
``saa mc --until-halfwidth`` (``study.mc.until.relative_halfwidth`` of ``study.mc.stats.paired_risk_ratio``, the
unweighted study's interval) and counts how often the interval at stopping holds the true ratio; beside it the
coverage of the same interval at a fixed n (the replications' median stopping n), where nothing was chosen.

    python benchmarks/until_halfwidth_coverage.py [--replications 1000] [--seed 1]

The model: the unequipped arm has an NMAC with probability ``p_ref``; the equipped arm keeps an unequipped NMAC
with probability ``keep`` and adds one where unequipped had none with probability ``extra`` (paired, correlated
outcomes like the flown ones), so the true ratio is ``keep + extra (1 - p_ref) / p_ref``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from study.mc.stats import paired_risk_ratio
from study.mc.until import relative_halfwidth

# (p_ref, keep, extra, H, batch, cap): a headline-like ratio near 0.5 at the 10 % and a looser 20 %, and a
# rare unequipped NMAC (few events per batch: the rule looks at small counts)
SCENARIOS = (
    (0.2, 0.4, 0.02, 0.2, 100, 5000),
    (0.2, 0.4, 0.02, 0.1, 100, 10000),
    (0.05, 0.3, 0.005, 0.2, 100, 20000),
)


def outcomes(rng: np.random.Generator, n: int, p_ref: float, keep: float, extra: float):
    """``n`` paired (arm, unequipped) NMAC flags."""
    ref = rng.uniform(size=n) < p_ref
    u = rng.uniform(size=n)
    return np.where(ref, u < keep, u < extra), ref


def stop(arm, ref, h: float, batch: int):
    """(n at stopping, interval) of the ``--until-halfwidth`` rule on one replication (the cap: all of it)."""
    for n in range(batch, arm.size + batch, batch):
        n = min(n, arm.size)
        rr = paired_risk_ratio(arm[:n], ref[:n])
        if relative_halfwidth(rr.ratio, rr.lo, rr.hi) <= h:
            break
    return n, rr


def scenario(rng: np.random.Generator, reps: int, p_ref, keep, extra, h, batch, cap) -> str:
    true = keep + extra * (1.0 - p_ref) / p_ref
    draws = [outcomes(rng, cap, p_ref, keep, extra) for _ in range(reps)]
    stops = [stop(arm, ref, h, batch) for arm, ref in draws]
    n_stop = np.array([n for n, _ in stops])
    covered = np.mean([rr.lo <= true <= rr.hi for _, rr in stops])
    at_cap = np.mean(n_stop >= cap)
    n_fixed = int(np.median(n_stop))
    fixed = [paired_risk_ratio(arm[:n_fixed], ref[:n_fixed]) for arm, ref in draws]
    covered_fixed = np.mean([rr.lo <= true <= rr.hi for rr in fixed])
    bias = np.mean([rr.ratio for _, rr in stops]) / true - 1.0  # the rule divides by the estimate: a low one goes on
    se = np.sqrt(0.95 * 0.05 / reps)
    return (
        f"p_ref {p_ref}, true ratio {true:.3f}, H {h:.0%}, batch {batch}, cap {cap}: stopped at n median {n_fixed} "
        f"(p05 {np.percentile(n_stop, 5):.0f}, p95 {np.percentile(n_stop, 95):.0f}; at the cap {at_cap:.1%}); "
        f"coverage at stopping {covered:.3f}, at fixed n={n_fixed} {covered_fixed:.3f} (+-{se:.3f} s.e.); mean "
        f"ratio at stopping {bias:+.1%} off the true one, "
        f"{reps} replications"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replications", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    for s in SCENARIOS:
        t0 = time.process_time()
        print(scenario(rng, args.replications, *s), f"({time.process_time() - t0:.0f} CPU-s)", flush=True)


if __name__ == "__main__":
    main()
