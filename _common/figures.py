"""Rendering matplotlib figures to file formats, without pyplot and without global state."""

from __future__ import annotations

import io
from typing import Any

#: Formats a figure can be written in, by file suffix.
FIGURE_FORMATS = ("png", "svg")


def figure_bytes(figure: Any, *, fmt: str = "png", dpi: int = 100) -> bytes:
    """Render a matplotlib figure to PNG or SVG bytes through the figure's own canvas.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    fmt : {"png", "svg"}
    dpi : int
        Resolution of a PNG, dots per inch.
    """
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"fmt={fmt!r} must be one of {', '.join(FIGURE_FORMATS)}")
    buffer = io.BytesIO()
    figure.savefig(buffer, format=fmt, dpi=dpi)
    return buffer.getvalue()
