"""The single-encounter report: the paper's figures for one run, SAA on, with the SAA-off run for comparison.

Pages (``ENCOUNTER_PAGES``): summary table, 3-D trajectories, plan view (XY), vertical profile (XZ), separation,
controller outputs, envelope evolution in the azimuth/elevation plane. Everything is drawn from the stored
``EncounterResult`` objects; nothing is flown here.

From the command line the lead's ``saa run SCENARIO --report out.pdf`` flies the encounter(s) and then calls
``add_report_arguments`` / ``report_from_args`` (or ``write_encounter_report`` directly).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from matplotlib.figure import Figure

from reports import style  # noqa: F401  (selects the Agg backend before anything draws)
from reports.envelope_plane import envelope_figure
from reports.pages import write_pages
from reports.summary import summary_figure
from reports.timeseries import rates_figure, separation_figure
from reports.trajectories import plan_view_figure, profile_figure, trajectory_3d_figure

if TYPE_CHECKING:  # drawing needs only the result's arrays; no import of the engine at run time
    from study.encounter.engine import EncounterResult

ENCOUNTER_PAGES = (
    "summary",
    "trajectories_3d",
    "plan_view_xy",
    "profile_xz",
    "separation",
    "controller_outputs",
    "envelope_evolution",
)


def encounter_figures(
    result_on: EncounterResult, result_off: EncounterResult | None = None
) -> list[tuple[str, Figure]]:
    """All figures of the report, in page order, as ``(name, figure)``; names are ``ENCOUNTER_PAGES``."""
    return [
        ("summary", summary_figure(result_on, result_off)),
        ("trajectories_3d", trajectory_3d_figure(result_on, result_off)),
        ("plan_view_xy", plan_view_figure(result_on, result_off)),
        ("profile_xz", profile_figure(result_on, result_off)),
        ("separation", separation_figure(result_on, result_off)),
        ("controller_outputs", rates_figure(result_on)),
        ("envelope_evolution", envelope_figure(result_on)),
    ]


def write_encounter_report(
    result_on: EncounterResult, result_off: EncounterResult | None, pdf_path, png_dir=None
) -> list[Path]:
    """Write the multi-page PDF and, if ``png_dir`` is given, one PNG per page (``NN_<page>.png``).

    ``result_on`` is the run drawn in full (normally SAA on); ``result_off`` the same encounter flown without SAA,
    drawn for comparison (or None). Returns the written paths, the PDF first. Parent folders are created.
    """
    figures = encounter_figures(result_on, result_off)
    title = f"SAA encounter report: {getattr(result_on.scenario, 'name', 'encounter')}"
    return write_pages(figures, pdf_path, png_dir, title=title)


def add_report_arguments(parser) -> None:
    """Add ``--report PDF`` and ``--png-dir DIR`` to an argparse (sub-)parser."""
    parser.add_argument(
        "--report", metavar="PDF", default=None, help="write the encounter report (SAA on vs off) to this PDF"
    )
    parser.add_argument(
        "--png-dir", metavar="DIR", default=None, help="also write one PNG per report page into this folder"
    )


def report_from_args(args, result_on, result_off=None, echo=print) -> list[Path]:
    """Write the report if ``args.report`` is set (after ``add_report_arguments``); prints what it wrote."""
    pdf = getattr(args, "report", None)
    if not pdf:
        return []
    paths = write_encounter_report(result_on, result_off, pdf, getattr(args, "png_dir", None))
    if echo is not None:
        echo(f"report: {paths[0]} ({len(ENCOUNTER_PAGES)} pages)")
        if len(paths) > 1:
            echo(f"figures: {len(paths) - 1} PNG files in {paths[1].parent}")
    return paths
