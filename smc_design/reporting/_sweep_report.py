"""A sweep's folder (``smcid sweep -o DIR``): sweep.json, the trade-off figure and a report.

The report (``sweep.html`` and its Markdown twin ``sweep.md``) holds the table of every point
(value, tracking error and chattering per swept axis, the end-effector error on the robot, the
replay warnings) and the figure of error against chattering
(:func:`~smcid.smc_design.reporting._plant_plots.plot_sweep_tradeoff`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from smcid._common.atomic import write_bytes_atomic, write_text_atomic
from smcid._common.figures import figure_bytes
from smcid._common.jsonio import dumps_json
from smcid.smc_design.reporting._document import (
    BulletList,
    Document,
    Heading,
    Image,
    Paragraph,
    Table,
    render_html,
    render_markdown,
)
from smcid.smc_design.reporting._formatting import fmt
from smcid.smc_design.reporting._plant_plots import plot_sweep_tradeoff
from smcid.smc_design.reporting._style import REPORT_DPI

SWEEP_FILE = "sweep.json"
FIGURE_FILE = "tradeoff.png"
TITLE = "smcid sweep: the dead zone's chattering against tracking error"


def write_sweep_dir(result: Any, out_dir: str | Path) -> list[str]:
    """Write sweep.json, tradeoff.png, sweep.html and sweep.md into ``out_dir``.

    Parameters
    ----------
    result : SweepResult
        From :func:`smcid.smc_design.sweep`: its axes' kinds (``linear``) set the error
        units, their ``input_units`` the drive's (V when it has none).
    out_dir : path
        Folder, created if missing.

    Returns
    -------
    list of str
        The names of the files written.
    """
    out = Path(out_dir)
    linear = result.linear or (False,) * len(result.axes)
    png = figure_bytes(plot_sweep_tradeoff(result, linear).figure, dpi=REPORT_DPI)
    document = sweep_document(result, linear, png, input_units=result.input_units or None)
    markdown = render_markdown(document, {"tradeoff": FIGURE_FILE})
    write_bytes_atomic(out / FIGURE_FILE, png)
    write_bytes_atomic(out / "sweep.md", markdown.encode("utf-8"))
    write_bytes_atomic(out / "sweep.html", render_html(document).encode("utf-8"))
    write_text_atomic(out / SWEEP_FILE, dumps_json(result.to_dict()))
    return [SWEEP_FILE, FIGURE_FILE, "sweep.html", "sweep.md"]


def sweep_document(
    result: Any, linear: Sequence[bool], png: bytes, *, input_units: Sequence[str] | None = None
) -> Document:
    """The report's blocks: what was swept, the table, the figure, the replay warnings."""
    units = ["mm" if flag else "mrad" for flag in linear]
    per_axis = " / ".join(f"{n} ({u})" for n, u in zip(result.axes, units, strict=True))
    drives = sorted(set(input_units or ["V"]))
    # One unit for all swept axes, else each axis' in the order of the columns.
    drive = drives[0] if len(drives) == 1 else " / ".join(input_units or ())
    unit_of = drive if result.param == "M1d" else "Eq. 16 distance"
    value = "× the design's" if result.relative else unit_of
    rate = f"{drive}/s" if len(drives) == 1 else f"{drive}, per s"
    headers = [
        f"{result.param} ({value})",
        f"RMS error, {per_axis}",
        f"max error, {per_axis}",
        f"input TV at rest ({rate})",
        "sign changes /s",
    ]
    if result.runs_on == "scara":
        headers.append("end-effector max error (mm)")
    headers.append("replay warnings")
    rows = []
    for p in result.points:
        row = [
            fmt(p.value),
            " / ".join(fmt(1e3 * v, 3) for v in p.rms_error),
            " / ".join(fmt(1e3 * v, 3) for v in p.max_error),
            " / ".join(fmt(v, 3) for v in p.tv_rate),
            " / ".join(fmt(v, 3) for v in p.sign_changes_per_s),
        ]
        if result.runs_on == "scara":
            row.append(fmt(p.ee_max_error_mm, 3))
        row.append(str(len(p.warnings)))
        rows.append(tuple(row))
    where = "the built-in robot" if result.runs_on == "scara" else "the described plant"
    blocks: list[Any] = [
        Heading(TITLE, 1),
        Paragraph(
            f"{result.param} set to each value on {', '.join(result.axes)}, every variant "
            f"validated on {where} with the discrete dead-zone law ({result.controller}). Per "
            "point the largest value over the runs: RMS and max tracking error, and the input's "
            "total variation and sign changes over the rest after the moves. A smaller M1d "
            "(or a wider zone) chatters less and lets a load inside the zone move the axis "
            "further (the paper's Tables 5-6, Figs. 16-17)."
        ),
        Table(tuple(headers), tuple(rows)),
        Image("tradeoff", "tracking error against chattering, one marker per value", png),
    ]
    warned = [(p.value, w) for p in result.points for w in p.warnings]
    if warned:
        blocks += [
            Heading("Replayed against the designer's choice", 2),
            Paragraph(
                "These variants were run on purpose although the designer would not choose them:"
            ),
            BulletList(tuple(f"{result.param} = {v:g}: {w}" for v, w in warned)),
        ]
    return Document(TITLE, tuple(blocks))
