"""Figures of a Monte Carlo study, drawn from ``store.load_results`` rows and the ``stats.summarize`` table.

Every rate and interval shown is a column of ``study.mc.stats.summarize`` (Wilson intervals for rates, the paired
score interval for the risk ratio); nothing statistical is recomputed here.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.lines import Line2D

from reports import style
from reports.study_data import OUTCOME_CLASSES, arms_of, outcome_class, swept_parameters
from study.encounter import metrics as m

OUTCOME_STYLE = {  # class -> (marker, colour)
    "NMAC": ("X", style.NMAC_COLOUR),
    "LoWC, no NMAC": ("^", style.WELL_CLEAR_COLOUR),
    "well clear": ("o", "#2e8b57"),
    "failed": ("s", "k"),
}


def confidence_note(confidence: float) -> str:
    return f"error bars: {confidence:.0%} intervals (Wilson for rates, paired score for the risk ratio)"


def arm_colours(arm_ids) -> dict[int, tuple]:
    """A stable colour per arm: unequipped grey, the others from tab10 / tab20."""
    ids = sorted(int(a) for a in arm_ids)
    cmap = colormaps["tab10" if len(ids) <= 10 else "tab20"]
    out = {}
    for j, arm_id in enumerate(i for i in ids if i != 0):
        out[arm_id] = cmap(j % cmap.N)
    out[0] = (0.45, 0.45, 0.45, 1.0)
    return out


def _rate_text(row, key: str) -> str:
    k, n = int(row[f"{key}_k"]), int(row[f"{key}_n"])
    if n == 0:
        return "\u2014 (0 runs)"
    return f"{k}/{n} = {row[f'{key}_rate']:.3f}  [{row[f'{key}_lo']:.3f}, {row[f'{key}_hi']:.3f}]"


def _ratio_text(row) -> str:
    if int(row["arm_id"]) == 0:
        return "1 (reference)"
    ratio, lo, hi = row["risk_ratio"], row["risk_ratio_lo"], row["risk_ratio_hi"]
    if not math.isfinite(ratio):
        return "undefined"
    hi_txt = "inf" if math.isinf(hi) else f"{hi:.3f}"
    return f"{ratio:.3f}  [{lo:.3f}, {hi_txt}]"


def summary_rows(summary: pd.DataFrame) -> tuple[list[str], list[list[str]], list[str]]:
    """Header, rows and footnotes (risk-ratio notes) of the study summary table."""
    header = [
        "arm",
        "runs\n(failed)",
        "P(NMAC)\nthreatening",
        "risk ratio\nvs unequipped",
        "LoWC rate\nthreatening",
        "manoeuvre rate\nnon-threatening",
        "min separation (m)\nmedian [p05, p95]",
    ]
    rows, notes = [], []
    for _, r in summary.iterrows():
        sep = (
            f"{r['min_separation_m_p50']:.0f} [{r['min_separation_m_p05']:.0f}, {r['min_separation_m_p95']:.0f}]"
            if r["min_separation_m_n"]
            else "\u2014"
        )
        ratio = _ratio_text(r)
        if isinstance(r.get("risk_ratio_note"), str) and r["risk_ratio_note"] and int(r["arm_id"]) != 0:
            notes.append(f"[{len(notes) + 1}] {r['arm']}: {r['risk_ratio_note']}")
            ratio += f" [{len(notes)}]"
        rows.append(
            [
                str(r["arm"]),
                f"{int(r['runs'])} ({int(r['failed'])})",
                _rate_text(r, "nmac"),
                ratio,
                _rate_text(r, "lowc"),
                _rate_text(r, "false_maneuver"),
                sep,
            ]
        )
    return header, rows, notes


@style.styled
def study_summary_figure(
    summary: pd.DataFrame, study_info: dict | None = None, max_rows: int = 24, confidence: float = 0.95
):
    """The per-arm table with intervals; study name, seed and software underneath."""
    info = study_info or {}
    name = info.get("name", "")
    fig = style.new_figure(f"Monte Carlo study {name}: summary" if name else "Monte Carlo study: summary")
    ax = fig.add_subplot()
    ax.axis("off")
    header, rows, notes = summary_rows(summary)
    shown = rows[:max_rows]
    table = ax.table(
        cellText=shown,
        colLabels=header,
        loc="upper center",
        cellLoc="center",
        colWidths=[0.16, 0.07, 0.16, 0.15, 0.16, 0.16, 0.12],
    )
    style.style_table(table, fontsize=7.5, row_scale=1.5, header_scale=1.6)
    lines = []
    if info:
        lines.append(", ".join(f"{k}: {v}" for k, v in info.items() if k != "name"))
    lines.append(
        "P(NMAC), LoWC: over threatening encounters flown ok; manoeuvre rate: over non-threatening "
        f"encounters (any SAA manoeuvre = a false manoeuvre). Intervals {confidence:.0%}: Wilson for rates, "
        "paired score interval (Tang et al. 2003) for the risk ratio."
    )
    if len(rows) > max_rows:
        lines.append(f"({len(rows) - max_rows} more arms not shown in this table; see the plots)")
    lines += notes
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=7.5, va="bottom", color="0.25", wrap=True)
    return fig


def _ecdf(values) -> tuple[np.ndarray, np.ndarray]:
    v = np.sort(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    return v, np.arange(1, v.size + 1) / max(v.size, 1)


@style.styled
def separation_cdf_figure(df: pd.DataFrame, threatening_only: bool = True):
    """Empirical CDF of the minimum separation per arm, with the NMAC and well-clear horizontal limits."""
    fig = style.new_figure("minimum separation: empirical CDF per arm")
    ax = fig.add_subplot()
    ok = df[df["status"] == "ok"]
    if threatening_only:
        ok = ok[ok["threatening"].fillna(False).astype(bool)]
    colours = arm_colours(df["arm_id"].unique())
    for arm in arms_of(df):
        x, y = _ecdf(ok.loc[ok["arm_id"] == arm.arm_id, "min_separation_m"])
        if x.size == 0:
            continue
        ls = "--" if not arm.saa_enabled else "-"
        ax.step(
            np.concatenate([[0.0], x]),
            np.concatenate([[0.0], y]),
            where="post",
            ls=ls,
            lw=1.6,
            color=colours[arm.arm_id],
            label=f"{arm.name} (n = {x.size})",
            gid=f"cdf_arm{arm.arm_id}",
        )
    ax.axvline(m.NMAC_HORIZONTAL_M, color=style.NMAC_COLOUR, ls="-.", lw=1.0, label="500 ft (NMAC horizontal)")
    ax.axvline(
        m.WELL_CLEAR_HORIZONTAL_M,
        color=style.WELL_CLEAR_COLOUR,
        ls="-.",
        lw=1.0,
        label="2000 ft (well-clear horizontal)",
    )
    ax.set_xlim(left=0.0)
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel("minimum 3-D separation (m)")
    ax.set_ylabel("fraction of encounters at or below" + (" (threatening)" if threatening_only else ""))
    ax.legend(loc="lower right", ncols=2 if len(colours) > 8 else 1)
    return fig


def _errorbar_h(ax, y, value, lo, hi, colour, gid=None):
    lo_err = np.maximum(value - lo, 0.0)
    hi_err = np.maximum(hi - value, 0.0) if math.isfinite(hi) else 0.0
    bars = ax.errorbar([value], [y], xerr=[[lo_err], [hi_err]], fmt="o", color=colour, capsize=3, ms=5)
    bars.lines[0].set_gid(gid)  # the data line only (caps and bars are separate artists)
    if not math.isfinite(hi):
        ax.annotate(
            "upper limit unbounded", (value, y), textcoords="offset points", xytext=(6, 4), fontsize=7, color=colour
        )


@style.styled
def arm_rates_figure(summary: pd.DataFrame, confidence: float = 0.95):
    """Per arm: risk ratio, P(NMAC), LoWC rate and non-threatening manoeuvre rate, each with its interval."""
    fig = style.new_figure(f"rates per arm with {confidence:.0%} intervals")
    axes = fig.subplots(2, 2, sharey=True).ravel()
    colours = arm_colours(summary["arm_id"])
    names = list(summary["arm"])
    panels = (
        ("risk_ratio", "risk ratio vs unequipped (paired)"),
        ("nmac", "P(NMAC), threatening"),
        ("lowc", "loss-of-well-clear rate, threatening"),
        ("false_maneuver", "manoeuvre rate, non-threatening"),
    )
    for ax, (key, title) in zip(axes, panels, strict=True):
        for y, (_, r) in enumerate(summary.iterrows()):
            colour = colours[int(r["arm_id"])]
            if key == "risk_ratio":
                if int(r["arm_id"]) == 0 or not math.isfinite(r["risk_ratio"]):
                    continue
                _errorbar_h(
                    ax,
                    y,
                    r["risk_ratio"],
                    r["risk_ratio_lo"],
                    r["risk_ratio_hi"],
                    colour,
                    gid=f"risk_ratio_arm{int(r['arm_id'])}",
                )
            elif int(r[f"{key}_n"]) > 0:
                _errorbar_h(
                    ax, y, r[f"{key}_rate"], r[f"{key}_lo"], r[f"{key}_hi"], colour, gid=f"{key}_arm{int(r['arm_id'])}"
                )
        if key == "risk_ratio":
            ax.axvline(1.0, color="0.4", ls="--", lw=1.0, label="no benefit (1)")
            his = summary.loc[summary["arm_id"] != 0, "risk_ratio_hi"].astype(float)
            his = his[np.isfinite(his)]
            ax.set_xlim(0.0, 1.1 * max(1.0, float(his.max()) if len(his) else 1.0))
            ax.legend(loc="lower right")
        else:
            ax.set_xlim(-0.02, 1.02)
            ref = summary[summary["arm_id"] == 0]
            if len(ref) and int(ref.iloc[0][f"{key}_n"]) > 0:
                ax.axvline(float(ref.iloc[0][f"{key}_rate"]), color="0.45", ls=":", lw=1.0, label="unequipped")
                ax.legend(loc="lower right")
        ax.set_title(title)
    for ax in axes:
        ax.set_yticks(range(len(names)), names)
        ax.set_ylim(len(names) - 0.5, -0.5)
    style.footnote(fig, confidence_note(confidence))
    return fig


SENSITIVITY_PANELS = (
    ("nmac", "P(NMAC), threatening"),
    ("risk_ratio", "risk ratio vs unequipped"),
    ("false_maneuver", "manoeuvre rate, non-threatening"),
    ("min_separation_m", "minimum separation (m), threatening: median [p05, p95]"),
)


def _panel_values(row, key):
    if key == "risk_ratio":
        return row["risk_ratio"], row["risk_ratio_lo"], row["risk_ratio_hi"]
    if key == "min_separation_m":
        return row["min_separation_m_p50"], row["min_separation_m_p05"], row["min_separation_m_p95"]
    if int(row[f"{key}_n"]) == 0:
        return math.nan, math.nan, math.nan
    return row[f"{key}_rate"], row[f"{key}_lo"], row[f"{key}_hi"]


@style.styled
def sensitivity_figure(summary: pd.DataFrame, sweep, confidence: float = 0.95):
    """Metrics against one swept parameter's value; one series per combination of the other overrides."""
    fig = style.new_figure(f"sensitivity to {sweep.parameter}")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    by_arm = summary.set_index("arm_id")
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in sweep.values)
    categories = sorted({str(v) for v in sweep.values})
    xs = [float(v) if numeric else categories.index(str(v)) for v in sweep.values]
    series = sorted(set(sweep.series))
    cmap = colormaps["tab10"]
    ref = by_arm.loc[0] if 0 in by_arm.index else None
    for ax, (key, title) in zip(axes, SENSITIVITY_PANELS, strict=True):
        for j, label in enumerate(series):
            pts = sorted(
                (x, arm_id) for x, arm_id, s in zip(xs, sweep.arm_ids, sweep.series, strict=True) if s == label
            )
            vals = np.array([_panel_values(by_arm.loc[a], key) for _, a in pts], dtype=float)
            x = np.array([p[0] for p in pts])
            mid, lo, hi = vals[:, 0], vals[:, 1], vals[:, 2]
            hi_plot = np.where(np.isfinite(hi), hi, mid)
            err = np.vstack([np.maximum(mid - lo, 0), np.maximum(hi_plot - mid, 0)])
            bars = ax.errorbar(
                x,
                mid,
                yerr=np.nan_to_num(err),
                fmt="-o",
                color=cmap(j % 10),
                capsize=3,
                ms=4,
                label=label if len(series) > 1 else None,
            )
            bars.lines[0].set_gid(f"sens_{key}_{j}")
        if ref is not None and key != "risk_ratio":
            v = _panel_values(ref, key)[0]
            if math.isfinite(v):
                ax.axhline(v, color="0.45", ls=":", lw=1.0, label="unequipped")
        if key == "risk_ratio":
            ax.axhline(1.0, color="0.45", ls="--", lw=1.0, label="no benefit (1)")
            ax.set_ylim(bottom=0.0)
        elif key != "min_separation_m":
            ax.set_ylim(-0.02, 1.02)
        ax.set_title(title)
        ax.legend(loc="best", fontsize=7)
    for ax in axes[2:]:
        ax.set_xlabel(sweep.parameter)
        if not numeric:
            ax.set_xticks(range(len(categories)), categories)
    style.footnote(fig, confidence_note(confidence) + "; arms that set the parameter explicitly")
    return fig


def sensitivity_figures(summary: pd.DataFrame, df: pd.DataFrame, confidence: float = 0.95) -> list:
    return [
        (f"sensitivity_{s.parameter}", sensitivity_figure(summary, s, confidence))
        for s in swept_parameters(arms_of(df))
    ]


FAILURE_X = ("geometry.approach_bearing_rad", "approach bearing (deg, + right)")
FAILURE_Y = ("geometry.horizontal_closing_speed_m_s", "horizontal closing speed (m/s)")


@style.styled
def failure_map_figure(df: pd.DataFrame, arms, page_label: str = ""):
    """Outcome of every run over the encounter geometry, one panel per arm (hollow = non-threatening)."""
    fig = style.new_figure(f"outcomes over the encounter geometry {page_label}".strip())
    n = len(arms)
    cols = 1 if n == 1 else 2 if n <= 4 else 3
    rows = math.ceil(n / cols)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel())
    classes = outcome_class(df)
    x_all = style.deg(df[FAILURE_X[0]].astype(float))
    y_all = df[FAILURE_Y[0]].astype(float)
    threat = df["threatening"].fillna(False).astype(bool)
    for ax, arm in zip(axes, arms, strict=False):
        sel = df["arm_id"] == arm.arm_id
        counts = []
        for cls in OUTCOME_CLASSES:
            marker, colour = OUTCOME_STYLE[cls]
            counts.append(f"{cls} {int((sel & (classes == cls)).sum())}")
            for is_threat in (True, False):
                pick = sel & (classes == cls) & (threat == is_threat)
                if pick.any():
                    ax.scatter(
                        x_all[pick],
                        y_all[pick],
                        marker=marker,
                        s=28 if cls == "NMAC" else 20,
                        facecolors=colour if is_threat else "none",
                        edgecolors=colour,
                        linewidths=1.0,
                        gid=f"failure_{arm.arm_id}_{cls}_{'t' if is_threat else 'n'}",
                    )
        ax.set_title(f"{arm.name}\n{', '.join(counts)}", fontsize=8)
    handles = [
        Line2D([], [], ls="none", marker=OUTCOME_STYLE[c][0], color=OUTCOME_STYLE[c][1], label=c)
        for c in OUTCOME_CLASSES
    ]
    handles.append(Line2D([], [], ls="none", marker="o", mfc="none", color="0.3", label="hollow: non-threatening"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    for ax in axes[n:]:
        ax.set_visible(False)
    for ax in axes[:n]:
        if ax.get_subplotspec().is_last_row() or ax is axes[n - 1]:
            ax.set_xlabel(FAILURE_X[1])
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel(FAILURE_Y[1])
    style.footnote(
        fig,
        "approach bearing: direction the intruder closes from, relative to the host's heading. "
        "Filled: threatening encounters; hollow: non-threatening (wide miss by design). "
        "NMAC = 500 ft / 100 ft, LoWC = 2000 ft / 250 ft at the same time.",
    )
    return fig


def failure_map_figures(df: pd.DataFrame, per_page: int = 6) -> list:
    if FAILURE_X[0] not in df or FAILURE_Y[0] not in df:
        return []
    arms = arms_of(df)
    pages = [arms[i : i + per_page] for i in range(0, len(arms), per_page)]
    out = []
    for k, group in enumerate(pages, start=1):
        label = f"({k}/{len(pages)})" if len(pages) > 1 else ""
        out.append((f"failure_map_{k}", failure_map_figure(df, group, label)))
    return out
