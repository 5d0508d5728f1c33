"""The fleet report: one self-contained HTML file (figures embedded as base64 PNG).

It shows the fleet overview (a heat map of robots x axes coloured by the largest standardized
drift of the axis's parameters, alarms marked), small multiples of the flagged series (the
estimates relative to their baseline with the +-3 sigma band, the onset and the alarm, and the
CUSUM statistics with their decision interval h) and the alarms table. Plot functions draw on
a given axes (``ax=None`` makes a figure) and return it; nothing touches pyplot's state.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from datetime import datetime
from typing import Any

import numpy as np

from smcid._common.figures import figure_bytes

from . import _cusum as detector
from ._drift import RELATIVE, DriftReport, Series

#: Flagged series drawn at most (the alarms table lists them all).
MAX_PANELS = 24
PANEL_COLUMNS = 3
#: Top of the heat map's colour scale, standard deviations.
HEATMAP_MAX = 10.0
_CSS = (
    "body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
    "table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}"
    "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}"
    "th{background:#eee}td:nth-child(-n+4),th:nth-child(-n+4){text-align:left}"
    "img{max-width:100%}"
)


def _figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def plot_drift_heatmap(report: DriftReport, *, ax: Any = None) -> Any:
    """Robots (columns) x axes (rows), coloured by the largest ``|standardized drift|``.

    Alarmed axes carry a cross. Returns the axes.
    """
    robots, axes = report.robots(), report.axes()
    if ax is None:
        ax = _figure(max(6.0, 0.09 * len(robots) + 2.0), 1.0 + 0.45 * len(axes)).add_subplot()
    drift = report.largest_drift()
    grid = np.array([[drift.get((r, a), (0.0, ""))[0] for r in robots] for a in axes])
    # Past 10 sigma every drift is an alarm: a fixed scale keeps the moderate ones visible.
    image = ax.imshow(grid, aspect="auto", cmap="magma_r", vmin=0.0, vmax=HEATMAP_MAX)
    alarmed = {(a.robot, a.axis) for a in report.alarms}
    marks = [(robots.index(r), axes.index(a)) for r, a in alarmed]
    if marks:
        x, y = zip(*marks, strict=True)
        ax.plot(x, y, "x", color="tab:cyan", markersize=7, mew=2, label="alarm")
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    ax.set_yticks(range(len(axes)), axes)
    step = max(1, len(robots) // 25)
    ax.set_xticks(range(0, len(robots), step), robots[::step], rotation=90, fontsize=7)
    ax.set_xlabel("robot")
    ax.figure.colorbar(image, ax=ax, label="|mean z| of the last logs", shrink=0.9, extend="max")
    ax.set_title("Largest standardized drift per robot and axis")
    return ax


def _relative(series: Series) -> tuple[np.ndarray, np.ndarray, str]:
    """Estimates and 3-sigma half-widths about the baseline, in % when relative."""
    if series.parameter in RELATIVE and series.baseline:
        scale = 100.0 / abs(series.baseline)
        return (series.values - series.baseline) * scale, 3 * series.sigma * scale, "% of baseline"
    return series.values - series.baseline, 3 * series.sigma, series.unit


def plot_series(series: Series, *, ax: Any = None, cusum_ax: Any = None) -> tuple[Any, Any]:
    """One flagged series: estimates about the baseline with +-3 sigma, and its CUSUM.

    Returns the two axes (the CUSUM's is None when ``cusum_ax`` is None and ``ax`` was given).
    """
    if ax is None:
        figure = _figure(4.0, 3.2)
        ax, cusum_ax = figure.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    times = np.array([datetime.fromisoformat(t) for t in series.recorded_at])
    delta, band, unit = _relative(series)
    ax.fill_between(times, -band, band, color="0.85", label="±3σ")
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.plot(times, delta, ".", ms=3, color="tab:blue")
    n0 = len(series.values) - series.z.size
    ax.axvspan(times[0], times[n0 - 1], color="tab:green", alpha=0.08, label="baseline")
    result = series.result
    if result.alarm is not None:
        ax.axvline(times[n0 + result.onset], color="tab:orange", ls="--", lw=1, label="onset")
        ax.axvline(times[n0 + result.alarm], color="tab:red", lw=1, label="alarm")
    ax.set_title(f"{series.robot} {series.axis} {series.parameter}", fontsize=9)
    ax.set_ylabel(unit, fontsize=8)
    ax.tick_params(labelsize=7)
    if cusum_ax is not None:
        cusum_ax.plot(times[n0:], result.upper, color="tab:red", lw=1, label="S+")
        cusum_ax.plot(times[n0:], -result.lower, color="tab:blue", lw=1, label="−S−")
        for level in (detector.H, -detector.H):
            cusum_ax.axhline(level, color="0.3", ls=":", lw=1)
        # Past its limit the statistic only grows: the view stops at 3 h.
        cusum_ax.set_ylim(-3 * detector.H, 3 * detector.H)
        cusum_ax.set_ylabel("CUSUM", fontsize=8)
        cusum_ax.tick_params(labelsize=7)
        cusum_ax.tick_params(axis="x", rotation=45)
    return ax, cusum_ax


def _flagged(report: DriftReport) -> list[Series]:
    keys = [(a.robot, a.axis, a.parameter) for a in report.alarms]
    by_key = {(s.robot, s.axis, s.parameter): s for s in report.series}
    return [by_key[k] for k in keys[:MAX_PANELS]]


def small_multiples(series: Sequence[Series]) -> Any:
    """A figure of :func:`plot_series` panels, :data:`PANEL_COLUMNS` to a row."""
    rows = -(-len(series) // PANEL_COLUMNS)
    figure = _figure(4.0 * PANEL_COLUMNS, 3.4 * rows)
    grid = figure.add_gridspec(2 * rows, PANEL_COLUMNS, height_ratios=[2, 1] * rows)
    for i, s in enumerate(series):
        row, column = divmod(i, PANEL_COLUMNS)
        ax = figure.add_subplot(grid[2 * row, column])
        cusum_ax = figure.add_subplot(grid[2 * row + 1, column], sharex=ax)
        ax.tick_params(labelbottom=False)
        plot_series(s, ax=ax, cusum_ax=cusum_ax)
    figure.axes[0].legend(fontsize=6, loc="upper left")
    return figure


def _png(figure: Any) -> str:
    data = base64.b64encode(figure_bytes(figure, fmt="png", dpi=100)).decode("ascii")
    return f'<img alt="" src="data:image/png;base64,{data}">'


def _number(value: float | None, digits: int = 4) -> str:
    return "" if value is None else f"{value:.{digits}g}"


def _alarms_table(report: DriftReport) -> str:
    head = (
        "<tr><th>robot</th><th>axis</th><th>parameter</th><th>direction</th><th>onset</th>"
        "<th>alarm</th><th>baseline</th><th>size</th><th>size %</th><th>unit</th></tr>"
    )
    rows = "".join(
        "<tr>"
        + "".join(
            f"<td>{html.escape(str(v))}</td>"
            for v in (
                a.robot,
                a.axis,
                a.parameter,
                a.direction,
                a.onset[:16],
                a.alarm_at[:16],
                _number(a.baseline),
                _number(a.size, 3),
                _number(a.size_percent, 3),
                a.unit,
            )
        )
        + "</tr>"
        for a in report.alarms
    )
    return f"<table>{head}{rows}</table>" if report.alarms else "<p>No alarms.</p>"


def fleet_report_html(report: DriftReport, *, title: str = "Fleet drift") -> str:
    """The whole report as one HTML page.

    Parameters
    ----------
    report : DriftReport
        The drift analysis (:func:`analyse_drift`).
    title : str
        The page's title and heading.

    Returns
    -------
    str
        A self-contained HTML page: the detector's settings, the fleet heat map and the small
        multiples of flagged series as embedded PNG images, and the alarms table.
    """
    doc = report.to_dict()
    det = doc["detector"]
    flagged = _flagged(report)
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>",
        f"<p>{len(report.robots())} robots, {doc['series']['monitored']} monitored series "
        f"({doc['series']['baseline_only']} still in their baseline), {len(report.alarms)} "
        f"alarm(s). Baseline: median of the first {report.baseline_logs} logs of each series. "
        f"Detector: two-sided CUSUM on z = (x − baseline) / σ, σ² = stderr² + fleet scatter², "
        f"k = {det['k']}, h = {det['h']}, z clipped at ±{det['z_clip']}; false-alarm "
        f"probability {det['false_alarm_probability_per_series']:.1e} per series over "
        f"{det['over_monitored_logs']} monitored logs.</p>",
        "<h2>Fleet overview</h2>",
        _png(plot_drift_heatmap(report).figure),
        "<h2>Alarms</h2>",
        _alarms_table(report),
    ]
    if flagged:
        parts += ["<h2>Flagged series</h2>", _png(small_multiples(flagged))]
        if len(report.alarms) > len(flagged):
            parts.append(f"<p>First {len(flagged)} of {len(report.alarms)} flagged series.</p>")
    parts.append("</body></html>\n")
    return "\n".join(parts)
