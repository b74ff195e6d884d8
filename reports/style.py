"""Look of every report figure: headless backend, page size, colours, and the few unit conversions for axes.

Figures are built as ``matplotlib.figure.Figure`` objects (no pyplot state), so a report can draw many pages
without leaking figure managers and tests can inspect the returned figures.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # headless; must precede any pyplot import anywhere in reports/

from matplotlib.figure import Figure  # noqa: E402

PAGE_SIZE_IN = (11.69, 8.27)  # A4 landscape
PNG_DPI = 130

HOST_ON = "#1f5fa8"  # host, SAA on
HOST_OFF = "#8c8c8c"  # host, SAA off (comparison)
INTRUDER = "#c0392b"
PLANNED = "#2e8b57"
COMMAND = "#e67e22"
ACHIEVED = "#1f5fa8"
AVOID_SHADE = "#f5d76e"
NMAC_COLOUR = "#c0392b"
WELL_CLEAR_COLOUR = "#e67e22"

# Supervisor modes, in the order a strip shows them; unknown names get a grey.
MODE_COLOURS = {
    "OFF": "#d9d9d9",
    "IDLE": "#eeeeee",
    "CRUISE": "#eeeeee",
    "MONITOR": "#a6cee3",
    "TRACK": "#a6cee3",
    "AVOID": "#e31a1c",
    "RETURN": "#33a02c",
    "LOST": "#6a3d9a",
    "DONE": "#7f7f7f",
}
UNKNOWN_MODE_COLOUR = "#b15928"

RC = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.4,
}


def new_figure(title: str | None = None, size_in: tuple[float, float] = PAGE_SIZE_IN) -> Figure:
    """A blank page-sized figure with the report's look and an optional suptitle."""
    with matplotlib.rc_context(RC):
        fig = Figure(figsize=size_in, layout="constrained")
    if title:
        fig.suptitle(title, fontsize=12, fontweight="bold")
    return fig


def style_table(
    table, fontsize: float = 8, header_rows: int = 1, row_scale: float = 1.0, header_scale: float = 1.0
) -> None:
    """The house look of a matplotlib table: grey rules, a bold blue-grey header (made taller by header_scale)."""
    table.auto_set_font_size(False)
    table.set_fontsize(fontsize)
    table.scale(1.0, row_scale)
    for (row, _col), cell in table.get_celld().items():
        cell.set_edgecolor("0.75")
        if row < header_rows:
            cell.set_facecolor("#dfe7f2")
            cell.set_text_props(fontweight="bold")
            cell.set_height(cell.get_height() * header_scale)


def footnote(fig: Figure, text: str) -> None:
    """A small grey note under the axes; as a supxlabel, so the constrained layout leaves room for it."""
    fig.supxlabel(text, fontsize=7, color="0.35", x=0.01, ha="left")


def styled(func):
    """Run a figure builder under the report's rcParams (they apply when artists are created)."""

    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(RC):
            return func(*args, **kwargs)

    wrapper.__name__ = func.__name__
    wrapper.__doc__ = func.__doc__
    wrapper.__wrapped__ = func
    return wrapper


def deg(rad):
    """Radians -> degrees for axes (arrays or floats)."""
    return rad * (180.0 / math.pi)


def mode_colour(mode: str) -> str:
    return MODE_COLOURS.get(mode.upper(), UNKNOWN_MODE_COLOUR)
