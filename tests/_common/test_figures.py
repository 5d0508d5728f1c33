"""Figures render to PNG and SVG bytes without pyplot."""

import pytest
from matplotlib.figure import Figure

from smcid._common.figures import figure_bytes


def test_figure_renders_to_png_and_svg():
    figure = Figure(figsize=(2, 1))
    figure.add_subplot().plot([0, 1], [1, 0])
    assert figure_bytes(figure).startswith(b"\x89PNG\r\n\x1a\n")
    assert b"<svg" in figure_bytes(figure, fmt="svg")[:400]


def test_unknown_format_is_refused():
    with pytest.raises(ValueError, match="fmt='pdf' must be one of png, svg"):
        figure_bytes(Figure(), fmt="pdf")
