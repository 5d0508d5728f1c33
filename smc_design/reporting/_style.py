"""The look shared by every report figure: size, colours per controller, legends off the data.

Colours are the Okabe–Ito palette (Okabe & Ito, "Color Universal Design", 2008), which stays
distinguishable under the common colour-vision deficiencies; each controller also has its own
line style, so the figures read in grey too. A controller has the same colour and style in
every figure. Figures are as wide as the report's text column, so the report shows them at
their native size and 10 pt text stays 10 pt.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

#: Width of the report's text column, px; figures are drawn at this width.
REPORT_WIDTH_PX = 960
#: Resolution the report renders figures at, dots per inch.
REPORT_DPI = 100
#: Figure width, inches (REPORT_WIDTH_PX at REPORT_DPI).
FIGURE_WIDTH_IN = REPORT_WIDTH_PX / REPORT_DPI

OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}


@dataclass(frozen=True)
class LineStyle:
    """Colour and dash pattern of one controller's lines."""

    color: str
    linestyle: str


CONTROLLER_STYLES = {
    "smc": LineStyle(OKABE_ITO["blue"], "-"),
    "smc-deadzone": LineStyle(OKABE_ITO["bluish_green"], "-"),
    "smc-plain": LineStyle(OKABE_ITO["orange"], "-"),
    "pd": LineStyle(OKABE_ITO["vermillion"], "--"),
    "ct": LineStyle(OKABE_ITO["reddish_purple"], "-."),
}
_OTHER = LineStyle(OKABE_ITO["black"], ":")


def controller_style(name: str) -> LineStyle:
    """The style of controller ``name`` (black dotted for a name without one)."""
    return CONTROLLER_STYLES.get(name, _OTHER)


def payload_colors(payloads_kg: Sequence[float]) -> list[str]:
    """One colour per payload from light to heavy (viridis: ordered and colour-blind safe)."""
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    n = len(payloads_kg)
    positions = np.linspace(0.0, 0.85, n) if n > 1 else np.array([0.0])
    return [cmap(float(p)) for p in positions]


def new_figure(height_in: float) -> Figure:
    """A report-width figure (constrained layout), not registered with pyplot."""
    return Figure(figsize=(FIGURE_WIDTH_IN, height_in), layout="constrained")


def legend_below(figure: Figure, axes: Sequence[Axes], *, ncols: int | None = None) -> None:
    """One legend for the whole figure, below the panels, so it never covers data.

    Below rather than above: the figure's title sits above, and constrained layout does not
    stack a title and a legend there.

    Entries are taken once per label from every panel, in drawing order; nothing is drawn when
    no line carries a label.
    """
    handles, labels = [], []
    for panel in axes:
        for handle, label in zip(*panel.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    if not labels:
        return
    figure.legend(
        handles,
        labels,
        loc="outside lower center",
        ncols=ncols or min(len(labels), 5),
        fontsize="small",
        frameon=False,
    )
