"""The Monte Carlo study report: a multi-page PDF drawn from a results file (and re-flown worst encounters).

Pages, in order:
    summary             per arm: P(NMAC), risk ratio, LoWC rate, non-threatening manoeuvre rate, each with its
                        95% interval (``study.mc.stats.summarize``), and the minimum-separation spread
    separation_cdf      empirical CDF of the minimum separation per arm (threatening encounters)
    arm_rates           the four rates per arm as points with interval error bars
    sensitivity_<p>     one page per swept parameter: the rates and the separation against its value
    failure_map_<k>     outcome (NMAC / LoWC / clear / failed) over approach bearing and closing speed, per arm
    worst_<k>           one page per re-flown worst encounter (plan view, profile, separation, envelope)

A weighted store (an encounter set, ``study.mc.encounter_study``) gets its own pages instead
(``reports.encounter_set_figures``: weighted table with n / ESS / failed, risk ratios, geometry), then the
separation CDF and the worst encounters.

The store (``study.mc.store.load_results``) and the statistics (``study.mc.stats.summarize``) are the Monte
Carlo helpers' own; this module only draws. Re-flying the worst encounters is the caller's job: take the specs of
``study.mc.store.worst_runs(path, n)``, fly each (and its unequipped twin), and pass the results in ``reflown``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from reports import style  # noqa: F401  (selects the Agg backend before anything draws)
from reports.encounter_set_figures import geometry_figure, risk_ratio_figure, weighted_summary_figure
from reports.pages import write_pages
from reports.study_figures import (
    arm_rates_figure,
    failure_map_figures,
    sensitivity_figures,
    separation_cdf_figure,
    study_summary_figure,
)
from reports.worst_page import worst_encounter_figure
from study.mc.stats import summarize
from study.mc.store import load_results, read_study, stored_identities


def _pairs(reflown) -> list[tuple[object, object | None]]:
    out = []
    for item in reflown or ():
        if isinstance(item, tuple | list):
            result, baseline = (item[0], item[1] if len(item) > 1 else None)
        else:
            result, baseline = item, None
        out.append((result, baseline))
    return out


def study_info(results_sqlite_path) -> dict:
    """Name, seed and version of the stored study, if the file has them (empty dict otherwise); the code
    identities of its runs when there is more than one (``study.identity``)."""
    try:
        stored = read_study(results_sqlite_path) or {}
        identities = stored_identities(results_sqlite_path)
    except Exception:  # a results file without the study table still gets its report
        return {}
    keys = (
        ("name", "name"),
        ("study_seed", "study seed"),
        ("software_version", "software"),
        ("created_utc", "created"),
    )
    info = {label: stored[k] for k, label in keys if k in stored}
    if len(identities) > 1:
        info.update({f"code {k}": ident for k, ident in enumerate(identities, start=1)})
    return info


def study_figures(
    df: pd.DataFrame, summary: pd.DataFrame, reflown=None, info: dict | None = None, confidence: float = 0.95
) -> list[tuple[str, Figure]]:
    """All pages of the study report as ``(name, figure)``, from the results frame and its summary.

    ``confidence`` only labels the intervals: it must be the one ``summary`` was computed with.
    """
    if len(summary) and "weighted" in summary.columns and bool(summary["weighted"].iloc[0]):
        return encounter_set_figures(df, summary, reflown, info, confidence)
    figures: list[tuple[str, Figure]] = [
        ("summary", study_summary_figure(summary, info, confidence=confidence)),
        ("separation_cdf", separation_cdf_figure(df)),
        ("arm_rates", arm_rates_figure(summary, confidence)),
    ]
    figures += sensitivity_figures(summary, df, confidence)
    figures += failure_map_figures(df)
    for k, (result, baseline) in enumerate(_pairs(reflown), start=1):
        figures.append((f"worst_{k}", worst_encounter_figure(result, baseline, rank=k)))
    return figures


def encounter_set_figures(
    df: pd.DataFrame, summary: pd.DataFrame, reflown=None, info: dict | None = None, confidence: float = 0.95
) -> list[tuple[str, Figure]]:
    """The pages of a weighted encounter-set study (``reports.encounter_set_figures``), then the separation CDF and
    the re-flown worst encounters."""
    figures: list[tuple[str, Figure]] = [
        ("summary", weighted_summary_figure(summary, info, confidence)),
        ("risk_ratios", risk_ratio_figure(summary, confidence)),
        ("geometry", geometry_figure(df)),
        ("separation_cdf", separation_cdf_figure(df)),
    ]
    for k, (result, baseline) in enumerate(_pairs(reflown), start=1):
        figures.append((f"worst_{k}", worst_encounter_figure(result, baseline, rank=k)))
    return figures


def write_study_report(
    results_sqlite_path,
    pdf_path,
    reflown: Sequence | None = None,
    png_dir=None,
    confidence: float = 0.95,
) -> list[Path]:
    """Write the study report for a results file; returns the written paths (the PDF first, then any PNGs).

    ``reflown``: worst encounters re-flown by the caller, as ``(result, unequipped_result_or_None)`` pairs (or
    bare results), worst first. ``confidence`` is passed to ``study.mc.stats.summarize``.
    """
    df = load_results(results_sqlite_path)
    summary = summarize(df, confidence=confidence)
    info = study_info(results_sqlite_path)
    figures = study_figures(df, summary, reflown, info, confidence)
    title = f"SAA Monte Carlo study report: {info.get('name', Path(results_sqlite_path).stem)}"
    return write_pages(figures, pdf_path, png_dir, title=title)
