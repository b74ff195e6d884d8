"""Stress-study analysis: arms grouped by stress dimension, each compared with the paper's reference arm.

Every stressed arm of a stress study names its ``dimension`` and ``value`` (``[[arm]] dimension = "range"``,
``value = 50.0``: a number where the dimension has an axis, else a word); its name reads ``"dimension: label"``
(``"range: d_min 50 m"``) for the tables, and is not parsed. The arm named ``REFERENCE``
("paper") flies the paper's assumptions (envelope logic, skid turns, airspeed hold, d_min 150 m, the study's
camera, a straight intruder, calm air). Every arm flies the same encounters on the same seeds, so each arm is
compared with the reference *paired*, by the same paired score interval as the risk ratio (``study.mc.stats``).

An arm that changes the world rather than the aircraft's equipment (the intruder's behaviour, the atmosphere)
has an unequipped twin flown in the same world, named ``"<arm> | unequipped"`` (``saa_enabled = false``); its
risk ratio is taken against that twin, and it is compared with the reference by risk ratio (intervals) instead
of paired, since the encounters themselves differ.

Verdict of an arm (threatening encounters, 95 % intervals):

    breaks    no benefit left: the risk ratio against the unequipped arm has an interval reaching 1
    degrades  still better than unequipped, but significantly worse than the reference: the paired ratio
              P(NMAC | arm) / P(NMAC | reference) has its lower limit above 1 (when the reference has no NMAC
              at all, the arm's Wilson interval of P(NMAC) lies above the reference's)
    holds     otherwise: no worse than the reference within the study's resolution
    n/a       the unequipped arm of that world has no NMAC at all (the stress removed the conflicts)

The reference arm itself is rated by its risk ratio against the unequipped arm ("holds" if its interval stays
below 1, else "breaks").
"""

from __future__ import annotations

import argparse
import math
import sqlite3
import sys
import tomllib
from dataclasses import dataclass

import pandas as pd

from study.errors import SAAStudyError
from study.mc.arms import parse_arms
from study.mc.stats import RiskRatio, paired_risk_ratio, summarize
from study.mc.store import StoreError, load_results, read_study

REFERENCE = "paper"
# The reference arm's value along each numeric dimension (the study's camera and Table 1), so that thresholds and
# plots start from where the paper stands.
REFERENCE_VALUES = {
    "range": 150.0,
    "pixel noise": 0.5,
    "frame rate": 10.0,
    "latency": 0.0,
    "dropouts": 0.0,
    "false alarms": 0.0,
    "detection range": math.inf,
    "latency (uncompensated)": 0.0,
}


@dataclass(frozen=True)
class ArmVerdict:
    arm_id: int
    arm: str
    dimension: str
    value: str
    value_number: float  # the arm's value on its dimension's axis, for plotting against it (NaN: a kind, no axis)
    p_nmac: float
    p_nmac_lo: float
    p_nmac_hi: float
    rr_unequipped: float
    rr_unequipped_lo: float
    rr_unequipped_hi: float
    rr_reference: float
    rr_reference_lo: float
    rr_reference_hi: float
    min_sep_p50_m: float
    verdict: str


@dataclass(frozen=True)
class Axis:
    """Where an arm sits in a stress study: the assumption it breaks and how far (a number, or a word)."""

    dimension: str
    value: float | str

    @property
    def number(self) -> float:
        return self.value if isinstance(self.value, float) else math.nan


def axes_of(arms: list[dict]) -> dict[str, Axis]:
    """Arm name -> ``Axis`` for every arm of a parsed study (``Study.arms``) that gives its dimension and value."""
    return {a["name"]: Axis(a["dimension"], a["value"]) for a in arms if "dimension" in a}


def stored_axes(results_path) -> dict[str, Axis]:
    """The ``Axis`` of every arm of the study stored in a results file (from the study file's text kept there).
    Only its arms are parsed (``study.mc.arms.parse_arms``, as ``parse_study`` parses them): the file was checked
    when it was flown, and a report flies nothing (checking it again would trim JSBSim)."""
    stored = read_study(results_path)
    if stored is None:
        return {}
    return axes_of(parse_arms(stored["source_path"], tomllib.loads(stored["study_toml"]), int(stored["study_seed"])))


def _paired_nmac(threat: pd.DataFrame, arm_id: int) -> pd.Series:
    return threat[threat["arm_id"] == arm_id].set_index("encounter_index")["nmac"].astype(bool)


TWIN = " | unequipped"


def verdicts(df: pd.DataFrame, axes: dict[str, Axis], confidence: float = 0.95) -> list[ArmVerdict]:
    """One verdict per equipped arm of a stress study's results (``study.mc.store.load_results``); ``axes``: each
    stressed arm's dimension and value (``stored_axes``, ``axes_of``); an arm without one is its own dimension."""
    summary = summarize(df, confidence=confidence).set_index("arm_id")
    names = summary["arm"].to_dict()
    by_name = {n: i for i, n in names.items()}
    equipped = df.groupby("arm_id")["saa_enabled"].first().astype(bool).to_dict()
    ref_ids = [i for i, n in names.items() if n == REFERENCE]
    if not ref_ids:
        raise ValueError(f"a stress study needs an arm named {REFERENCE!r} (the paper's assumptions)")
    ref_id = ref_ids[0]
    ok = df[df["status"] == "ok"]
    threat = ok[ok["threatening"].astype(bool)]
    ref_events = _paired_nmac(threat, ref_id)
    out = []
    for arm_id, row in summary.iterrows():
        if not equipped.get(arm_id, False):
            continue
        events = _paired_nmac(threat, arm_id)
        twin = by_name.get(f"{row['arm']}{TWIN}")
        if twin is None:  # same world as the reference: paired against it
            rr = row["risk_ratio"], row["risk_ratio_lo"], row["risk_ratio_hi"]
            common = events.index.intersection(ref_events.index)
            vs_ref = paired_risk_ratio(events.loc[common].to_numpy(), ref_events.loc[common].to_numpy(), confidence)
            if math.isnan(vs_ref.ratio):
                worse = row["nmac_lo"] > summary.loc[ref_id, "nmac_hi"]
            else:
                worse = vs_ref.lo > 1.0
        else:  # a changed world: risk ratio against its own unequipped twin
            base = _paired_nmac(threat, twin)
            common = events.index.intersection(base.index)
            own = paired_risk_ratio(events.loc[common].to_numpy(), base.loc[common].to_numpy(), confidence)
            rr = own.ratio, own.lo, own.hi
            vs_ref = RiskRatio(math.nan, math.nan, math.nan, own.k_arm, own.k_ref, own.n, "different world")
            worse = own.lo > summary.loc[ref_id, "risk_ratio_hi"]
        out.append(_arm_verdict(int(arm_id), row, axes, rr, vs_ref, _verdict(rr, worse and arm_id != ref_id)))
    return out


def _verdict(rr: tuple[float, float, float], worse: bool) -> str:
    """breaks: the risk ratio against unequipped may reach 1; degrades: worse than the paper's assumptions."""
    if math.isnan(rr[0]):
        return "n/a"
    if not rr[2] < 1.0:
        return "breaks"
    return "degrades" if worse else "holds"


def _arm_verdict(arm_id: int, row: pd.Series, axes: dict[str, Axis], rr, vs_ref: RiskRatio, verdict: str):
    name = str(row["arm"])
    axis = axes.get(name, Axis(name, name))
    return ArmVerdict(
        arm_id=arm_id,
        arm=name,
        dimension=axis.dimension,
        value=name.removeprefix(f"{axis.dimension}: "),
        value_number=axis.number,
        p_nmac=row["nmac_rate"],
        p_nmac_lo=row["nmac_lo"],
        p_nmac_hi=row["nmac_hi"],
        rr_unequipped=rr[0],
        rr_unequipped_lo=rr[1],
        rr_unequipped_hi=rr[2],
        rr_reference=vs_ref.ratio,
        rr_reference_lo=vs_ref.lo,
        rr_reference_hi=vs_ref.hi,
        min_sep_p50_m=row["min_separation_m_p50"],
        verdict=verdict,
    )


def verdict_table(items: list[ArmVerdict]) -> pd.DataFrame:
    return pd.DataFrame([v.__dict__ for v in items])


def thresholds(items: list[ArmVerdict]) -> dict[str, str]:
    """Per dimension, where the verdict changes along the swept value (numeric dimensions only), starting from the
    reference arm's value (``REFERENCE_VALUES``)."""
    out = {}
    table = verdict_table(items)
    ref = table[table["arm"] == REFERENCE]
    for dimension, group in table.groupby("dimension"):
        if dimension not in REFERENCE_VALUES:  # values of different kinds (behaviours, conditions): no axis
            continue
        if not ref.empty:
            start = ref.iloc[0].copy()
            value = REFERENCE_VALUES[dimension]
            label = "unlimited" if math.isinf(value) else f"{value:g}"
            start["value"], start["value_number"] = f"{label} (paper)", value
            group = pd.concat([group, start.to_frame().T])
        numeric = group.dropna(subset=["value_number"]).sort_values("value_number")
        if len(numeric) < 2:
            continue
        changes = [
            f"{a.verdict} at {a.value} -> {b.verdict} at {b.value}"
            for (_, a), (_, b) in zip(numeric.iterrows(), numeric.iloc[1:].iterrows(), strict=False)
            if a.verdict != b.verdict
        ]
        out[dimension] = "; ".join(changes) if changes else f"{numeric.iloc[0].verdict} over the whole range"
    return out


def markdown_table(items: list[ArmVerdict]) -> str:
    """The verdict table as markdown (docs/stress-study.md is written from it)."""

    def ci(v, lo, hi, digits=3):
        return "-" if math.isnan(v) else f"{v:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"

    lines = [
        "| arm | P(NMAC) [95 % CI] | risk ratio [95 % CI] | vs paper (paired) | miss p50 | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for v in items:
        lines.append(
            f"| {v.arm} | {ci(v.p_nmac, v.p_nmac_lo, v.p_nmac_hi)} "
            f"| {ci(v.rr_unequipped, v.rr_unequipped_lo, v.rr_unequipped_hi)} "
            f"| {ci(v.rr_reference, v.rr_reference_lo, v.rr_reference_hi, 2)} | {v.min_sep_p50_m:.0f} m | {v.verdict} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m study.mc.stress", description="stress-study verdicts")
    parser.add_argument("results", help="results file of study/studies/stress.toml")
    args = parser.parse_args(argv)
    try:  # a missing or unusable store is one line, as in the saa command
        items = verdicts(load_results(args.results), stored_axes(args.results))
    except (SAAStudyError, StoreError, OSError, sqlite3.Error) as exc:
        print(f"{parser.prog}: {(str(exc).strip().splitlines() or [type(exc).__name__])[0]}", file=sys.stderr)
        return 2
    print(markdown_table(items))
    print()
    for dimension, text in sorted(thresholds(items).items()):
        print(f"- {dimension}: {text}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
