"""The stress report: where the paper's method holds, degrades and breaks, drawn from a stress study's results.

Pages, in order:
    verdicts            per arm: P(NMAC), risk ratio against its unequipped world, paired ratio against the paper's
                        reference arm, median miss distance, and the verdict (``study.mc.stress``); the thresholds
                        found along each numeric dimension
    dimension_<d>       per stress dimension: risk ratio with its interval against the swept value, and the
                        miss-distance distribution per value (the reference arm and the unequipped arm beside it)
    host_speed          the reference arm's P(NMAC), equipped and unequipped, in bins of the sampled host speed
    violations          how far each assumption was violated (max roll, airspeed excursion, sideslip, rate-tracking
                        error, medians per arm) against what it cost (median minimum separation)
    worst_<arm>         the worst encounter of each equipped arm, re-flown by the caller

All statistics come from ``study.mc.stats`` and ``study.mc.stress``; this module only draws.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from reports import style
from reports.pages import write_pages
from reports.study_report import study_info
from reports.worst_page import worst_encounter_figure
from study.mc.stats import wilson_interval
from study.mc.store import load_results
from study.mc.stress import REFERENCE, stored_axes, thresholds, verdict_table, verdicts

VERDICT_COLOURS = {"holds": "#2e8b57", "degrades": "#e67e22", "breaks": "#c0392b", "n/a": "#8c8c8c"}
VIOLATIONS = (
    ("max_roll_rad", "max |roll| (deg)", math.degrees(1.0)),
    ("airspeed_excursion_m_s", "airspeed excursion (m/s)", 1.0),
    ("max_sideslip_rad", "max |sideslip| (deg)", math.degrees(1.0)),
    ("rate_error_rms_rad_s", "rate-tracking error RMS (deg/s)", math.degrees(1.0)),
)


def _fmt_ci(value, lo, hi) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.2f} [{lo:.2f}, {hi:.2f}]"


@style.styled
def verdict_figure(table: pd.DataFrame, thresholds: dict[str, str], info: dict):
    fig = style.new_figure(f"Stress study {info.get('name', '')}: where the method holds and where it breaks")
    ax_table, ax_text = fig.subplots(2, 1, height_ratios=[4, 1])
    ax_table.axis("off")
    ax_text.axis("off")
    header = ["arm", "P(NMAC)", "risk ratio vs unequipped", "ratio vs paper (paired)", "miss p50 (m)", "verdict"]
    rows, colours = [], []
    for _, r in table.iterrows():
        rows.append(
            [
                r.arm,
                _fmt_ci(r.p_nmac, r.p_nmac_lo, r.p_nmac_hi),
                _fmt_ci(r.rr_unequipped, r.rr_unequipped_lo, r.rr_unequipped_hi),
                _fmt_ci(r.rr_reference, r.rr_reference_lo, r.rr_reference_hi),
                f"{r.min_sep_p50_m:.0f}",
                r.verdict,
            ]
        )
        colours.append(["white"] * 5 + [VERDICT_COLOURS.get(r.verdict, "white")])
    tab = ax_table.table(
        cellText=rows,
        colLabels=header,
        cellColours=colours,
        loc="upper center",
        colWidths=[0.34, 0.14, 0.17, 0.17, 0.08, 0.08],
    )
    tab.auto_set_font_size(False)
    tab.set_fontsize(6.5 if len(rows) > 25 else 7.5)
    tab.scale(1.0, 0.92 if len(rows) > 25 else 1.15)
    lines = ["Thresholds along the numeric dimensions (from the paper's value outwards):"]
    lines += [f"  {d}: {t}" for d, t in sorted(thresholds.items())]
    lines.append(
        "Verdicts (95 % intervals, threatening encounters): breaks = risk ratio interval reaches 1; degrades "
        "= significantly worse than the paper arm; holds = otherwise; n/a = no unequipped NMAC in that world."
    )
    ax_text.text(0.0, 1.0, "\n".join(lines), va="top", ha="left", fontsize=7.5, family="monospace", wrap=True)
    return fig


@style.styled
def dimension_figure(dimension: str, table: pd.DataFrame, df: pd.DataFrame, reference_arm: str):
    fig = style.new_figure(f"Stress dimension: {dimension}")
    ax_rr, ax_sep = fig.subplots(1, 2)
    rows = table[(table.dimension == dimension) | (table.arm == reference_arm)]
    rows = rows.assign(
        order=[(-math.inf if a == reference_arm else v) for a, v in zip(rows.arm, rows.value_number, strict=True)]
    )
    rows = rows.sort_values(["order", "value"], na_position="last")
    labels = [("paper (reference)" if a == reference_arm else v) for a, v in zip(rows.arm, rows.value, strict=True)]
    y = np.arange(len(rows))
    for k, (_, r) in enumerate(rows.iterrows()):
        colour = VERDICT_COLOURS.get(r.verdict, "k")
        if not math.isnan(r.rr_unequipped):
            hi = min(r.rr_unequipped_hi, 3.0)
            ax_rr.errorbar(
                r.rr_unequipped,
                k,
                xerr=[[r.rr_unequipped - r.rr_unequipped_lo], [hi - r.rr_unequipped]],
                fmt="o",
                color=colour,
                capsize=3,
                gid=f"rr_{r.arm_id}",
            )
        ax_rr.text(3.02, k, r.verdict, va="center", fontsize=7, color=colour)
    ax_rr.axvline(1.0, color="0.3", ls="--", lw=1)
    ax_rr.set_yticks(y, labels)
    ax_rr.set_xlim(0.0, 3.3)
    ax_rr.invert_yaxis()
    ax_rr.set_xlabel("risk ratio P(NMAC | arm) / P(NMAC | unequipped), 95 % interval")
    ax_rr.set_title("risk ratio (1 = no benefit)")
    threat = df[(df.status == "ok") & df.threatening.astype(bool)]
    data = [threat[threat.arm_id == i].min_separation_m.dropna().to_numpy() for i in rows.arm_id]
    unequipped = threat[threat.arm_id == 0].min_separation_m.dropna().to_numpy()
    ax_sep.boxplot([unequipped, *data], orientation="horizontal", tick_labels=["unequipped", *labels], showfliers=False)
    ax_sep.axvline(152.4, color=style.NMAC_COLOUR, ls=":", lw=1, label="NMAC horizontal 500 ft")
    ax_sep.invert_yaxis()
    ax_sep.set_xlabel("minimum 3-D separation (m), threatening encounters")
    ax_sep.set_title("miss distance")
    ax_sep.legend(loc="lower right")
    return fig


@style.styled
def host_speed_figure(df: pd.DataFrame, reference_id: int, bins_m_s=(17.0, 20.0, 23.0, 26.0, 30.0)):
    fig = style.new_figure("Host speed (sampled 17-30 m/s): P(NMAC) of the paper arm by speed bin")
    ax = fig.subplots()
    threat = df[(df.status == "ok") & df.threatening.astype(bool)]
    speed = threat["geometry.host_airspeed_m_s"].astype(float)
    centres = [(a + b) / 2 for a, b in zip(bins_m_s, bins_m_s[1:], strict=False)]
    for arm_id, label, colour, dx in (
        (0, "unequipped", style.HOST_OFF, -0.3),
        (reference_id, "paper", style.HOST_ON, 0.3),
    ):
        rates, los, his = [], [], []
        for a, b in zip(bins_m_s, bins_m_s[1:], strict=False):
            sel = threat[(threat.arm_id == arm_id) & (speed >= a) & (speed < b if b < bins_m_s[-1] else speed <= b)]
            k, n = int(sel.nmac.astype(bool).sum()), len(sel)
            lo, hi = wilson_interval(k, n)
            rate = k / n if n else math.nan
            rates.append(rate), los.append(rate - lo if n else 0), his.append(hi - rate if n else 0)
        ax.errorbar(
            np.array(centres) + dx,
            rates,
            yerr=[los, his],
            fmt="o-",
            color=colour,
            capsize=3,
            label=label,
            gid=f"speed_{label}",
        )
    ax.set_xticks(centres, [f"{a:g}-{b:g}" for a, b in zip(bins_m_s, bins_m_s[1:], strict=False)])
    ax.set_xlabel("host airspeed bin (m/s)")
    ax.set_ylabel("P(NMAC), Wilson 95 % interval")
    ax.set_ylim(0, 1.05)
    ax.legend()
    return fig


def _metric(df: pd.DataFrame, key: str) -> pd.Series:
    if key in df.columns:
        return df[key].astype(float)
    return df["metrics_json"].map(lambda s: json.loads(s).get(key, math.nan) if isinstance(s, str) else math.nan)


@style.styled
def violations_figure(df: pd.DataFrame, table: pd.DataFrame):
    fig = style.new_figure("Assumption violations (medians per arm, threatening encounters) and their cost")
    axes = fig.subplots(2, 2).ravel()
    threat = df[(df.status == "ok") & df.threatening.astype(bool)]
    for ax, (key, label, scale) in zip(axes, VIOLATIONS, strict=True):
        values = _metric(threat, key) * scale
        for _, r in table.iterrows():
            sel = threat.arm_id == r.arm_id
            x = float(np.nanmedian(values[sel])) if sel.any() else math.nan
            ax.scatter(x, r.min_sep_p50_m, color=VERDICT_COLOURS.get(r.verdict, "k"), s=18, gid=f"v_{key}_{r.arm_id}")
            ax.annotate(
                r.arm.split(":")[0] if ":" in r.arm else r.arm,
                (x, r.min_sep_p50_m),
                fontsize=5.5,
                xytext=(2, 2),
                textcoords="offset points",
            )
        ax.set_xlabel(label)
        ax.set_ylabel("median miss distance (m)")
    return fig


def stress_figures(
    df: pd.DataFrame, table: pd.DataFrame, thresholds: dict[str, str], info: dict, reflown: Sequence = ()
) -> list:
    reference = table[table.arm == REFERENCE]
    reference_id = int(reference.arm_id.iloc[0]) if not reference.empty else 1
    figures = [("verdicts", verdict_figure(table, thresholds, info))]
    for dimension in dict.fromkeys(table.dimension):
        if dimension != REFERENCE:
            figures.append((f"dimension_{dimension}", dimension_figure(dimension, table, df, REFERENCE)))
    figures.append(("host_speed", host_speed_figure(df, reference_id)))
    figures.append(("violations", violations_figure(df, table)))
    for k, (result, baseline) in enumerate(reflown, start=1):
        figures.append((f"worst_{k}", worst_encounter_figure(result, baseline, rank=k)))
    return figures


def write_stress_report(results_sqlite_path, pdf_path, reflown: Sequence = (), png_dir=None) -> list[Path]:
    """Write the stress report; ``reflown`` is the worst encounter of each arm as (result, unequipped) pairs."""
    df = load_results(results_sqlite_path)
    items = verdicts(df, stored_axes(results_sqlite_path))
    table = verdict_table(items)
    info = study_info(results_sqlite_path)
    figures = stress_figures(df, table, thresholds(items), info, reflown)
    return write_pages(figures, pdf_path, png_dir, title=f"SAA stress report: {info.get('name', '')}")
