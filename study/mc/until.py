"""Fly a study in batches of encounters until the named arms' risk ratios are known well enough
(``saa mc STUDY --out X --until-halfwidth H``; docs/monte-carlo.md).

After each batch (every arm of each encounter, as ``run_study`` flies them) the store's runs of the encounters so
far get the study's own summary (``stats.summarize``: the paired score interval, or for a weighted study the paired
weighted bootstrap), and the flying stops once every named arm's NMAC risk ratio has a relative half-width
``(hi - lo) / 2 / ratio <= H``, or at the study's encounter count. A ratio of 0 (no arm NMAC yet) or an undefined one
(no unequipped NMAC) has an infinite relative half-width: its interval says nothing relative to the estimate, so
the flying goes on. Each batch is a ``run_study`` up to ``k x batch`` encounters, resumed after the first (the
later batches share one client), so an interrupted study continues with ``--resume``: the batches already stored
fly nothing and are judged again on the same rows (the same decision: the statistics are deterministic).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

from study.mc import runner
from study.mc.runner import StudyRun
from study.mc.source import StudySource
from study.mc.stats import summarize
from study.mc.store import load_results

DEFAULT_BATCH = 100  # encounters per batch


def relative_halfwidth(ratio: float, lo: float, hi: float) -> float:
    """``(hi - lo) / 2 / ratio``; inf when the ratio is 0, undefined or the interval unbounded."""
    if not (math.isfinite(ratio) and ratio > 0 and math.isfinite(lo) and math.isfinite(hi)):
        return math.inf
    return (hi - lo) / 2.0 / ratio


@dataclass(frozen=True)
class ArmWidth:
    """One named arm's NMAC risk ratio against unequipped after a batch."""

    arm: str
    ratio: float
    lo: float
    hi: float

    @property
    def relative_halfwidth(self) -> float:
        return relative_halfwidth(self.ratio, self.lo, self.hi)


@dataclass(frozen=True)
class Batch:
    """The headline after the runs of the first ``encounters`` encounters."""

    encounters: int
    n: int  # encounters in the ratios (fewest over the named arms)
    ess: float
    failed: int
    arms: tuple[ArmWidth, ...]

    def narrow(self, halfwidth: float) -> bool:
        return all(a.relative_halfwidth <= halfwidth for a in self.arms)


@dataclass
class UntilRun:
    """What ``run_until`` did: the summed ``StudyRun``, each batch's headline and why it stopped."""

    run: StudyRun
    batches: list[Batch] = field(default_factory=list)
    reason: str = ""


def check_numbers(halfwidth: float, batch: int) -> str | None:
    """The refused number of ``run_until``, as its one-line message (None: both fine)."""
    if not (math.isfinite(halfwidth) and 0.0 < halfwidth < 1.0):
        return f"--until-halfwidth = {halfwidth}: allowed a relative half-width in (0, 1), e.g. 0.1"
    if batch < 1:
        return f"--batch = {batch}: allowed 1 or more encounters"
    return None


def check_arms(study: StudySource, arms: list[str] | None) -> str | None:
    """The refused arm name of ``run_until`` (one not among the study's equipped arms), as its one-line message."""
    names = [a["name"] for a in study.arms if a["arm_id"] != 0]
    unknown = [a for a in arms or [] if a not in names]
    if unknown:
        return f"--halfwidth-arms {unknown[0]!r}: not an equipped arm of {study.source}; allowed: {', '.join(names)}"
    if not names:
        return f"--until-halfwidth: {study.source} has no equipped arm to compare with unequipped"
    return None


def headline(out: str | Path, encounters: int, arms: list[str]) -> Batch:
    """The named arms' NMAC risk ratios on the stored runs of encounters ``0 .. encounters - 1``."""
    df = load_results(out)
    summary = summarize(df[df["encounter_index"] < encounters].reset_index(drop=True))
    rows = summary.set_index("arm")
    widths = tuple(
        ArmWidth(
            a, float(rows.at[a, "risk_ratio"]), float(rows.at[a, "risk_ratio_lo"]), float(rows.at[a, "risk_ratio_hi"])
        )
        for a in arms
    )
    fewest = min(arms, key=lambda a: rows.at[a, "n"])
    return Batch(
        encounters, int(rows.at[fewest, "n"]), float(rows.at[fewest, "ess"]), int(summary["failed"].sum()), widths
    )


def format_batch(b: Batch, halfwidth: float) -> str:
    """One line per batch: n, ESS, failed runs and each named arm's ratio, interval and relative half-width."""
    arms = "; ".join(f"{a.arm} {a.ratio:.3f} [{a.lo:.3f}, {a.hi:.3f}] +-{a.relative_halfwidth:.1%}" for a in b.arms)
    mark = "<=" if b.narrow(halfwidth) else "> "
    return f"{b.encounters} encounters: n {b.n}, ESS {b.ess:.1f}, failed {b.failed}; {arms} ({mark} {halfwidth:.1%})"


def _targets(n_cap: int, batch: int) -> list[int]:
    return [min(n_cap, k) for k in range(batch, n_cap + batch, batch)]


def run_until(
    study: StudySource,
    out: str | Path,
    *,
    halfwidth: float,
    arms: list[str] | None = None,
    batch: int = DEFAULT_BATCH,
    max_encounters: int | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    on_batch: Callable[[Batch], None] | None = None,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    **run_kwargs,
) -> UntilRun:
    """Fly ``study`` into ``out`` in batches of ``batch`` encounters until every arm of ``arms`` (default: every
    equipped arm) has a relative half-width <= ``halfwidth``, or up to ``max_encounters`` (default: the study's
    count). ``run_kwargs`` go to ``run_study``; ``on_batch`` gets each batch's headline; ``retry_failed`` deletes the
    stored failed runs once, before the first batch, so that each is flown again in its batch."""
    problem = check_numbers(halfwidth, batch) or check_arms(study, arms)
    if problem:
        raise ValueError(problem)
    names = list(arms) if arms else [a["name"] for a in study.arms if a["arm_id"] != 0]
    n_cap = study.n_encounters if max_encounters is None else min(int(max_encounters), study.n_encounters)
    own: list = []  # (client, cluster) of the batches after the first, opened once they come

    def connect(first: bool):
        # the first batch is a plain run_study: the store is checked before any cluster starts
        if client is not None or first:
            return client
        if not own:
            own.append(runner._client(scheduler, workers))  # through the module: the door fuzz stubs it there
        return own[0][0]

    run_kwargs.update(scheduler=scheduler, workers=workers)
    try:
        return _batches(
            study, out, halfwidth, names, _targets(n_cap, batch), (resume, retry_failed), on_batch, connect, run_kwargs
        )
    finally:
        for own_client, own_cluster in own:
            own_client.close()
            if own_cluster is not None:
                own_cluster.close()


def _batches(study, out, halfwidth, names, targets, again, on_batch, connect, run_kwargs) -> UntilRun:
    """The batches of ``run_until`` (``again``: its resume and retry_failed)."""
    until = None
    for i, n_target in enumerate(targets):
        first = i == 0
        run = runner.run_study(
            study,
            out,
            max_encounters=n_target,
            resume=again[0] or not first,
            retry_failed=again[1] and first,
            client=connect(first),
            **run_kwargs,
        )
        until = UntilRun(run) if until is None else UntilRun(_summed(until.run, run), until.batches)
        b = headline(out, n_target, names)
        until.batches.append(b)
        if on_batch is not None:
            on_batch(b)
        if b.narrow(halfwidth):
            until.reason = f"every named arm's relative half-width <= {halfwidth:.1%} after {n_target} encounters"
            return until
    until.reason = (
        f"the encounter cap ({targets[-1]}) is reached before every named arm's relative half-width "
        f"was <= {halfwidth:.1%}"
    )
    return until


def _summed(a: StudyRun, b: StudyRun) -> StudyRun:
    """Two consecutive batches' ``StudyRun`` as one: the last's total, both flights, and as stored before the
    rest of the total (each run is flown at most once)."""
    ok, failed = a.ok + b.ok, a.failed + b.failed
    return replace(b, skipped=b.total - ok - failed, ok=ok, failed=failed, elapsed_s=a.elapsed_s + b.elapsed_s)
