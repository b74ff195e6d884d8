"""The variants study's table (``study/studies/variants.toml``): every arm against unequipped and fixed turn.

    python -m study.mc.variants RESULTS.sqlite      (or the per-run CSV, docs/data/variants-study.csv)

Per arm, on the threatening encounters: P(NMAC) (Wilson interval), the risk ratio against unequipped and the
paired risk ratio against the fixed-turn baseline (paired bootstrap, ``study.mc.stats``), the induced-NMAC rate
(an NMAC the unequipped host did not have on the same encounter), the median path deviation and AVOID/RETURN
switch count; on the non-threatening encounters the false-manoeuvre rate.
"""

from __future__ import annotations

import argparse
import sqlite3
import sys

import pandas as pd

from study.errors import SAAStudyError
from study.mc.stats import paired_risk_ratio, summarize
from study.mc.store import StoreError, load_results

FIXED_TURN = "baseline: fixed turn"


def _interval(ratio: float, lo: float, hi: float) -> str:
    return "n/a" if pd.isna(ratio) else f"{ratio:.2f} [{lo:.2f}, {hi:.2f}]"


def table(df: pd.DataFrame) -> str:
    summary = summarize(df)
    ok = df[df["status"] == "ok"]
    threat = ok[ok["threatening"].astype(bool)]
    nmac = threat.pivot_table(index="encounter_index", columns="arm_name", values="nmac", aggfunc="first")
    nmac = nmac.astype(bool)
    switches = threat.groupby("arm_name")["n_switches"].median()
    head = (
        "| arm | P(NMAC) | RR vs unequipped | paired RR vs fixed turn | induced NMAC | false manoeuvre |"
        " path deviation p50 (m) | switches p50 |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    unequipped = nmac["unequipped"]
    for _, row in summary.iterrows():
        arm = row["arm"]
        a = nmac[arm]
        vs_fixed = "-"
        if arm != FIXED_TURN and FIXED_TURN in nmac:
            rr = paired_risk_ratio(a.to_numpy(), nmac[FIXED_TURN].to_numpy())
            vs_fixed = _interval(rr.ratio, rr.lo, rr.hi)
        induced = int((a & ~unequipped).sum())
        lines.append(
            f"| {arm} | {row['nmac_k']}/{row['nmac_n']} [{row['nmac_lo']:.2f}, {row['nmac_hi']:.2f}] | "
            f"{_interval(row['risk_ratio'], row['risk_ratio_lo'], row['risk_ratio_hi'])} | {vs_fixed} | "
            f"{induced}/{len(a)} | {row['false_maneuver_k']}/{row['false_maneuver_n']} | "
            f"{row['max_path_deviation_m_p50']:.0f} | {switches.get(arm, float('nan')):.0f} |"
        )
    return "\n".join(lines)


def load_runs(path: str) -> pd.DataFrame:
    """A study's runs from its SQLite store, or from the per-run CSV kept in ``docs/data`` (same columns)."""
    if not str(path).endswith(".csv"):
        return load_results(path)
    df = pd.read_csv(path)
    for col in ("nmac", "lowc", "maneuvered", "threatening"):
        df[col] = df[col].astype("boolean")
    return df


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m study.mc.variants", description="the variants study's table")
    parser.add_argument("results", help="results file (.sqlite) of a variants study, or its per-run CSV")
    args = parser.parse_args(argv)
    try:  # a missing or unusable store is one line, as in the saa command
        print(table(load_runs(args.results)))
    except (SAAStudyError, StoreError, OSError, sqlite3.Error) as exc:
        print(f"{parser.prog}: {(str(exc).strip().splitlines() or [type(exc).__name__])[0]}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
