"""Pages of a weighted encounter-set study (MIT LL encounters, ``study.mc.encounter_study``), drawn from the stored
runs (``store.load_results``) and ``study.mc.stats.summarize`` (its weighted form): nothing is flown or estimated
here.

    weighted_summary   per arm: n, effective sample size, failed runs, weighted P(NMAC) and P(LoWC), the risk
                       ratios against the unequipped arm, each with its paired-bootstrap interval, never in view
    risk_ratios        the NMAC and LoWC risk ratios with their intervals
    geometry           the designed HMD / VMD (marker area ~ weight, colour = unequipped outcome), the weights,
                       the intruder models, how many intruders the camera never saw
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.patches import Rectangle

from reports import style
from reports.study_data import first_detection, outcome_class
from reports.study_figures import OUTCOME_STYLE, arm_colours
from study.encounter import metrics as m


def _ci(r, key: str, lo: str, hi: str) -> str:
    v = r[key]
    if not math.isfinite(v):
        return "undefined"
    top = "inf" if math.isinf(r[hi]) else f"{r[hi]:.3f}"
    return f"{v:.3f}  [{r[lo]:.3f}, {top}]"


def weighted_rows(summary: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    header = [
        "arm",
        "n",
        "ESS",
        "failed",
        "P(NMAC)\n[95% CI] (count)",
        "risk ratio\nvs unequipped",
        "P(LoWC)\n[95% CI] (count)",
        "LoWC risk ratio",
        "never\nin view",
    ]
    rows = []
    for _, r in summary.iterrows():
        ref = int(r["arm_id"]) == 0
        rows.append(
            [
                str(r["arm"]),
                str(int(r["n"])),
                f"{r['ess']:.1f}",
                str(int(r["failed"])),
                f"{_ci(r, 'nmac_rate', 'nmac_lo', 'nmac_hi')} ({int(r['nmac_k'])})",
                "1 (reference)" if ref else _ci(r, "risk_ratio", "risk_ratio_lo", "risk_ratio_hi"),
                f"{_ci(r, 'lowc_rate', 'lowc_lo', 'lowc_hi')} ({int(r['lowc_k'])})",
                "1 (reference)" if ref else _ci(r, "lowc_risk_ratio", "lowc_risk_ratio_lo", "lowc_risk_ratio_hi"),
                str(int(r["never_in_view"])),
            ]
        )
    return header, rows


@style.styled
def weighted_summary_figure(summary: pd.DataFrame, info: dict | None = None, confidence: float = 0.95):
    info = info or {}
    fig = style.new_figure(f"encounter-set study {info.get('name', '')}: weighted rates per arm".replace("  ", " "))
    ax = fig.add_subplot()
    ax.axis("off")
    header, rows = weighted_rows(summary)
    table = ax.table(
        cellText=rows,
        colLabels=header,
        loc="upper center",
        cellLoc="center",
        colWidths=[0.17, 0.05, 0.06, 0.05, 0.17, 0.15, 0.17, 0.15, 0.06],
    )
    style.style_table(table, fontsize=7.5, row_scale=1.5, header_scale=1.6)
    lines = [", ".join(f"{k}: {v}" for k, v in info.items() if k != "name")] if info else []
    lines.append(
        "Rates weighted by importance weight x flux weight (self-normalised) over the n encounters flown ok "
        f"in every arm; ESS: Kish effective sample size. Intervals {confidence:.0%}: bootstrap over "
        "encounters with one resample shared by every arm (paired). Never in view: the camera never "
        "detected the intruder."
    )
    lines += [
        f"{r['arm']}: {r['risk_ratio_note']}"
        for _, r in summary.iterrows()
        if int(r["arm_id"]) != 0 and isinstance(r.get("risk_ratio_note"), str) and r["risk_ratio_note"]
    ]
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=7.5, va="bottom", color="0.25", wrap=True)
    return fig


@style.styled
def risk_ratio_figure(summary: pd.DataFrame, confidence: float = 0.95):
    """NMAC and LoWC risk ratios per equipped arm with their paired weighted-bootstrap intervals."""
    fig = style.new_figure(f"weighted risk ratios vs unequipped, {confidence:.0%} paired bootstrap intervals")
    axes = fig.subplots(1, 2, sharey=True)
    equipped = summary[summary["arm_id"] != 0]
    colours = arm_colours(summary["arm_id"])
    names = list(equipped["arm"])
    for ax, (key, title) in zip(
        axes, (("risk_ratio", "P(NMAC) ratio"), ("lowc_risk_ratio", "P(LoWC) ratio")), strict=True
    ):
        top = 1.0
        for y, (_, r) in enumerate(equipped.iterrows()):
            v, lo, hi = float(r[key]), float(r[f"{key}_lo"]), float(r[f"{key}_hi"])
            if not math.isfinite(v):
                continue
            hi_err = hi - v if math.isfinite(hi) else 0.0
            bars = ax.errorbar(
                [v],
                [y],
                xerr=[[max(v - lo, 0.0)], [max(hi_err, 0.0)]],
                fmt="o",
                capsize=3,
                ms=5,
                color=colours[int(r["arm_id"])],
            )
            bars.lines[0].set_gid(f"{key}_arm{int(r['arm_id'])}")
            top = max(top, hi if math.isfinite(hi) else v)
        ax.axvline(1.0, color="0.4", ls="--", lw=1.0, label="no benefit (1)")
        ax.set_xlim(0.0, 1.1 * top)
        ax.set_title(title)
        ax.set_xlabel("ratio to the unequipped arm")
        ax.legend(loc="lower right")
    axes[0].set_yticks(range(len(names)), names)
    axes[0].set_ylim(len(names) - 0.5, -0.5)
    return fig


def encounter_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per encounter from its unequipped run: designed geometry, weights, model, outcome, first seen."""
    ref = df[df["arm_id"] == 0].copy()
    ref["outcome_class"] = outcome_class(ref)
    ref["w"] = ref["weight"] * ref["flux_weight_m_s"].fillna(1.0)
    return ref


@style.styled
def geometry_figure(df: pd.DataFrame):
    """Designed miss distances with weight and outcome; weights; intruder models; intruders never in view (the
    stored ``first_detection_s`` of the unequipped run)."""
    fig = style.new_figure("encounter set: designed geometry, weights, intruder models")
    (ax_mv, ax_w), (ax_model, ax_text) = fig.subplots(2, 2)
    enc = encounter_table(df)
    first_seen = first_detection(enc)
    area = 8.0 + 60.0 * enc["w"] / max(float(enc["w"].max()), 1e-12)
    for cls, (marker, colour) in OUTCOME_STYLE.items():
        sel = enc["outcome_class"] == cls
        if sel.any():
            ax_mv.scatter(
                enc.loc[sel, "geometry.hmd_m"],
                enc.loc[sel, "geometry.vmd_m"],
                s=area[sel],
                marker=marker,
                color=colour,
                alpha=0.7,
                label=f"{cls} ({int(sel.sum())})",
                gid=f"geometry_{cls}",
            )
    ax_mv.add_patch(_box(m.NMAC_HORIZONTAL_M, m.NMAC_VERTICAL_M, style.NMAC_COLOUR))
    ax_mv.set_xlabel("designed HMD (m, signed)")
    ax_mv.set_ylabel("designed VMD (m, + intruder above)")
    ax_mv.set_title("unequipped outcome; marker area ~ weight; box: NMAC")
    ax_mv.legend(loc="upper right", fontsize=7)

    ax_w.scatter(
        np.hypot(enc["geometry.hmd_m"], 5.0 * enc["geometry.vmd_m"]), enc["weight"], s=10, color="0.3", gid="weights"
    )
    ax_w.set_xlabel("hypot(HMD, 5 VMD) (m)")
    ax_w.set_ylabel("importance weight")
    ax_w.set_title(
        f"importance weights (mean {enc['weight'].mean():.2f}; flux weight "
        f"{enc['flux_weight_m_s'].min():.0f}-{enc['flux_weight_m_s'].max():.0f} m/s)"
    )

    counts = enc["geometry.intruder_aircraft"].value_counts().sort_index()
    ax_model.bar(counts.index.astype(str), counts.to_numpy(), color="#1f5fa8", gid="intruder_models")
    for x, c in enumerate(counts.to_numpy()):
        ax_model.annotate(str(int(c)), (x, c), ha="center", va="bottom", fontsize=8)
    ax_model.set_ylabel("encounters")
    ax_model.set_title("intruder model (by the track's speed class)")

    ax_text.axis("off")
    never = int(first_seen.isna().sum())
    designed_nmac = (enc["geometry.hmd_m"].abs() < m.NMAC_HORIZONTAL_M) & (
        enc["geometry.vmd_m"].abs() < m.NMAC_VERTICAL_M
    )
    lines = [
        f"encounters: {len(enc)}",
        f"intruders never detected by the camera (unequipped run): {never} ({never / max(len(enc), 1):.0%})",
        f"first detection, median: {np.nanmedian(first_seen):.1f} s" if never < len(enc) else "",
        f"designed t_ca: {enc['geometry.tca_s'].min():.0f}-{enc['geometry.tca_s'].max():.0f} s",
        f"designed NMACs (|HMD| < 500 ft, |VMD| < 100 ft): {int(designed_nmac.sum())}",
        f"Kish effective sample size: {enc['w'].sum() ** 2 / float((enc['w'] ** 2).sum()):.1f}",
    ]
    ax_text.text(0.0, 1.0, "\n".join(line for line in lines if line), va="top", fontsize=10)
    return fig


def _box(half_w: float, half_h: float, colour):
    return Rectangle((-half_w, -half_h), 2 * half_w, 2 * half_h, fill=False, ec=colour, lw=1.2, ls="--")
