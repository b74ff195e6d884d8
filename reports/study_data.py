"""Monte Carlo results arranged for drawing: the arms and their overrides, swept parameters, outcome classes.

The numbers with uncertainty come from ``study.mc.stats.summarize``; this module only regroups the rows of
``study.mc.store.load_results`` (one per flown encounter and arm) for the plots.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import pandas as pd

OUTCOME_CLASSES = ("NMAC", "LoWC, no NMAC", "well clear", "failed")


@dataclass(frozen=True)
class Arm:
    arm_id: int
    name: str
    saa_enabled: bool
    overrides: dict


def arms_of(df: pd.DataFrame) -> list[Arm]:
    """The arms present in a results frame, by id, with their overrides (from ``overrides_json``)."""
    cols = ["arm_id", "arm_name", "saa_enabled", "overrides_json"]
    rows = df[cols].drop_duplicates("arm_id").sort_values("arm_id")
    return [
        Arm(int(r.arm_id), str(r.arm_name), bool(r.saa_enabled), json.loads(r.overrides_json or "{}"))
        for r in rows.itertuples(index=False)
    ]


@dataclass(frozen=True)
class Sweep:
    """One swept parameter: the arms that set it, their values, and the other overrides that tell series apart."""

    parameter: str
    arm_ids: tuple[int, ...]
    values: tuple
    series: tuple[str, ...]  # label of the arm's other overrides (same label = same series)


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def swept_parameters(arms: list[Arm]) -> list[Sweep]:
    """Parameters that take two or more values among the equipped arms that set them explicitly."""
    equipped = [a for a in arms if a.saa_enabled]
    names = sorted({k for a in equipped for k in a.overrides})
    sweeps = []
    for name in names:
        setting = [a for a in equipped if name in a.overrides]
        values = [a.overrides[name] for a in setting]
        if len({json.dumps(v) for v in values}) < 2:
            continue
        series = tuple(
            ", ".join(f"{k.split('.', 1)[-1]}={_fmt(v)}" for k, v in sorted(a.overrides.items()) if k != name)
            or "(no other overrides)"
            for a in setting
        )
        sweeps.append(Sweep(name, tuple(a.arm_id for a in setting), tuple(values), series))
    return sweeps


def outcome_class(df: pd.DataFrame) -> pd.Series:
    """Each run's class for the failure map: failed, NMAC, loss of well clear without NMAC, or well clear."""
    failed = df["status"] != "ok"
    nmac = df["nmac"].fillna(False).astype(bool)
    lowc = df["lowc"].fillna(False).astype(bool)
    out = pd.Series("well clear", index=df.index, dtype=object)
    out[lowc] = "LoWC, no NMAC"
    out[nmac] = "NMAC"
    out[failed] = "failed"
    return out


def first_detection(df: pd.DataFrame) -> pd.Series:
    """The stored ``first_detection_s`` of each run (NaN: never detected, a failed run, or an older store)."""
    return pd.Series(
        [
            json.loads(s).get("first_detection_s", float("nan")) if isinstance(s, str) else float("nan")
            for s in df["metrics_json"]
        ],
        index=df.index,
        dtype=float,
    )
