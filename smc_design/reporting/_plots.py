"""Validation and report plots: tracking error, control input, s–e phase plane, F envelope.

Every function draws data that were computed elsewhere (a ``SimulationResult``, a
``DisturbanceEnvelope``, a ``GainDesign``), takes ``ax=None`` (one matplotlib Axes, or a
sequence of them for multi-panel plots), never opens a window (no pyplot state), never
touches rcParams, and returns a :class:`PlotHandle`. The caller saves and closes the figure.

What each figure is built to show (colours and sizes in :mod:`smcid.smc_design.reporting._style`):

* tracking errors: a symmetric log scale, so a 30 mrad PD error and a 0.3 mrad SMC error
  are both readable (linear inside the grey band around 0);
* control input: a switching law that chatters is drawn beneath the others, thin and
  transparent, and a zoom column beside each panel shows a few milliseconds of every law;
* phase plane: e in mrad (mm), so tick labels stay short; each panel's legend lists only the
  lines it shows and names the ones off scale;
* every legend sits outside the panels, off the data.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator

from smcid.smc_design.evaluation._metrics import end_effector_error_m
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.reporting._formatting import pretty_unit
from smcid.smc_design.reporting._style import (
    OKABE_ITO,
    controller_style,
    legend_below,
    new_figure,
    payload_colors,
)

AXIS_LABELS = ("axis1", "axis2", "axis3", "axis4")
_ERROR_UNITS = ("mrad", "mrad", "mm", "mrad")
_ERROR_SCALE = 1e3  # rad -> mrad, m -> mm
#: Height of one stacked panel, inches.
_PANEL_HEIGHT_IN = 1.9
#: A law whose input total variation exceeds this multiple of the median law's chatters.
_CHATTER_FACTOR = 10.0
#: Bins of a chattering law's min–max band across a whole run.
_BAND_BINS = 300
#: Moving-average window of a chattering law's mean line, s.
_AVERAGE_S = 0.025
#: The phase plane zooms out to show a boundary line up to this multiple of the state's spread.
_SHOW_LINES_WITHIN = 3.0
#: Width of the control-input zoom column, s.
ZOOM_S = 0.02


@dataclass(frozen=True)
class PlotHandle:
    """What a plot function drew: the figure, its axes and the lines (in drawing order).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure drawn on.
    axes : tuple of matplotlib.axes.Axes
        Its axes.
    lines : tuple of matplotlib.lines.Line2D
        The lines, in drawing order.
    """

    figure: Figure
    axes: tuple[Axes, ...]
    lines: tuple[Line2D, ...]


def _axes(ax: Axes | Sequence[Axes] | None, n: int, *, sharex: bool = True) -> tuple[Axes, ...]:
    """Return ``n`` axes: the given ones, or a new figure of ``n`` stacked panels."""
    if ax is None:
        figure = new_figure(_PANEL_HEIGHT_IN * n + 0.9)
        return tuple(figure.subplots(n, 1, sharex=sharex, squeeze=False)[:, 0])
    axes = (ax,) if isinstance(ax, Axes) else tuple(ax)
    if len(axes) != n:
        raise ValueError(f"ax must be one Axes per panel: {n} expected, got {len(axes)}")
    return axes


def _figure(axes: Sequence[Axes]) -> Figure:
    figure = axes[0].get_figure()
    assert isinstance(figure, Figure)
    return figure


def _error_unit(i: int, linear: Sequence[bool] | None) -> str:
    """The unit errors of axis ``i`` are drawn in: mm on a linear axis, mrad on a rotary one
    (``linear`` per axis; None: the SCARA's layout, where axis 3 alone is linear)."""
    return _ERROR_UNITS[i] if linear is None else ("mm" if linear[i] else "mrad")


def _label(symbol: str, i: int, names: Sequence[str] | None) -> str:
    """``e1`` for axis 0 of the SCARA (``names`` None), ``e slide`` for an axis named slide."""
    return f"{symbol}{i + 1}" if names is None else f"{symbol} {names[i]}"


def _symlog_errors(panel: Axes, lows: Sequence[float], highs: Sequence[float]) -> None:
    """Symmetric log y scale over the decades the errors span (ticks per decade, or every other).

    The linear part reaches to the decade below the smallest peak (but spans no more than
    three decades below the largest), so every run's trace is off the linear band.
    """
    peaks = [max(-lo, hi) for lo, hi in zip(lows, highs, strict=True)]
    positive = [p for p in peaks if p > 0.0 and np.isfinite(p)]
    if not positive:
        return
    top = max(positive)
    high_data = max(highs)
    low = max(min(positive), 1e-3 * top)
    linthresh = 10.0 ** np.floor(np.log10(low))
    panel.set_yscale("symlog", linthresh=linthresh, linscale=0.6)
    k_low, k_high = round(float(np.log10(linthresh))), int(np.ceil(np.log10(top)))
    step = 1 if k_high - k_low <= 3 else 2
    decades = [10.0**k for k in range(k_high, k_low - 1, -step)]
    panel.yaxis.set_major_locator(FixedLocator(sorted([-d for d in decades] + [0.0, *decades])))
    panel.yaxis.set_minor_locator(FixedLocator([]))
    panel.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    low_data = min(lows) if lows else 0.0
    panel.set_ylim(min(1.3 * low_data, -linthresh), max(1.3 * high_data, linthresh))
    panel.axhspan(-linthresh, linthresh, color="0.92", lw=0, zorder=0)


def plot_tracking_errors(
    results: Mapping[str, Any],
    *,
    axis_indices: Sequence[int] = (0, 1, 2, 3),
    names: Sequence[str] | None = None,
    linear: Sequence[bool] | None = None,
    legend: bool = True,
    ax: Axes | Sequence[Axes] | None = None,
) -> PlotHandle:
    """Joint tracking error e = q − q_d against time, one panel per axis, one line per run.

    The y scale is symmetric-logarithmic (linear inside the grey band around zero), so runs
    whose errors differ by orders of magnitude are all readable.

    Parameters
    ----------
    results : mapping of label -> SimulationResult
        Runs to overlay (``t_s`` in s, ``q`` and ``qd`` in rad or m); a label that names a
        controller gets that controller's colour.
    axis_indices : sequence of int
        Which axes to draw (0-based).
    names, linear : sequence, optional
        Every axis' name and whether it is linear (drawn in mm) or rotary (mrad), indexed like
        the runs' axes; None: the SCARA's (``e1`` ... ``e4``, axis 3 linear).
    legend : bool
        Whether to draw the legend below the panels (a caller placing its own passes False).
    ax : Axes or sequence of Axes, optional
        One per drawn axis; a new figure if None.

    Returns
    -------
    PlotHandle
        Errors are drawn in mrad on a rotary axis, mm on a linear one.
    """
    axes = _axes(ax, len(axis_indices))
    lines = []
    for panel, i in zip(axes, axis_indices, strict=True):
        lows, highs = [], []
        for label, result in results.items():
            e = (np.asarray(result.q)[i] - np.asarray(result.qd)[i]) * _ERROR_SCALE
            lows.append(float(np.min(e)))
            highs.append(float(np.max(e)))
            style = controller_style(label)
            lines.extend(
                panel.plot(
                    result.t_s, e, label=label, lw=1.1, color=style.color, ls=style.linestyle
                )
            )
        _symlog_errors(panel, lows, highs)
        panel.set_ylabel(f"{_label('e', i, names)} ({_error_unit(i, linear)})")
        panel.grid(True, alpha=0.3)
    if legend:
        legend_below(_figure(axes), axes)
    axes[-1].set_xlabel("time (s)")
    return PlotHandle(_figure(axes), axes, tuple(lines))


def plot_end_effector_error(
    results: Mapping[str, Any], params: Any, *, ax: Axes | None = None
) -> PlotHandle:
    """End-effector position error ``|p(q) − p(q_d)|`` in mm against time (log scale), per run.

    Parameters
    ----------
    results : mapping of label -> SimulationResult
        Runs to overlay.
    params : ScaraParams
        Robot parameters for the forward kinematics.
    ax : Axes, optional
        A new figure if None.

    Returns
    -------
    PlotHandle
        The figure, its axes and the lines drawn (in drawing order).
    """
    if ax is None:
        panel = new_figure(3.2).subplots()
    else:
        (panel,) = _axes(ax, 1)
    lines = []
    errors = {
        label: 1e3 * end_effector_error_m(params, result.q, result.qd)
        for label, result in results.items()
    }
    peaks = [float(np.max(e)) for e in errors.values()]
    # Below a hundredth of the smallest run's peak there is nothing to read (the start at 0).
    floor = max(min(peaks) / 100.0, 1e-9) if peaks else 1e-9
    for label, result in results.items():
        style = controller_style(label)
        lines.extend(
            panel.semilogy(
                result.t_s,
                np.maximum(errors[label], floor),
                label=label,
                lw=1.1,
                color=style.color,
                ls=style.linestyle,
            )
        )
    panel.set_ylim(floor, 2.0 * max(peaks, default=1.0))
    panel.set_xlabel("time (s)")
    panel.set_ylabel("end-effector error (mm)")
    panel.grid(True, which="both", alpha=0.3)
    legend_below(_figure((panel,)), (panel,))
    return PlotHandle(_figure((panel,)), (panel,), tuple(lines))


def _total_variation_rate(t: np.ndarray, u: np.ndarray) -> float:
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    return float(np.sum(np.abs(np.diff(u)))) / span if span > 0.0 else 0.0


def _chattering(series: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> set[str]:
    """Labels whose input varies more than ``_CHATTER_FACTOR`` times the smoothest run's."""
    if len(series) < 2:
        return set()
    rates = {label: _total_variation_rate(t, u) for label, (t, u) in series.items()}
    smoothest = min(rates.values())
    return {label for label, rate in rates.items() if rate > _CHATTER_FACTOR * smoothest}


def _draw_inputs(
    panel: Axes,
    series: Mapping[str, tuple[np.ndarray, np.ndarray]],
    chattering: set[str],
) -> list[Line2D]:
    """Step lines of u in the caller's order; chattering laws beneath the others.

    A chattering law (in ``chattering``) over a long series is drawn as its min–max band
    over short bins (it switches every sample or two: as a line it would paint the band
    solid and hide every other trace) with its moving average as a thin line; over a short
    series as a thin transparent line.
    """
    drawn = {}
    for label in [k for k in series if k in chattering] + [
        k for k in series if k not in chattering
    ]:
        t, u = series[label]
        style = controller_style(label)
        if label in chattering and t.size > _BAND_BINS * 4:
            starts = np.linspace(0, t.size, _BAND_BINS, endpoint=False).astype(int)
            panel.fill_between(
                t[starts],
                np.minimum.reduceat(u, starts),
                np.maximum.reduceat(u, starts),
                step="post",
                color=style.color,
                alpha=0.3,
                lw=0,
                zorder=1,
                label=f"{label} (min–max band)",
            )
            width = max(1, round(_AVERAGE_S / float(np.median(np.diff(t)))))
            mean = np.convolve(u, np.ones(width) / width, mode="same")
            (line,) = panel.plot(t, mean, color=style.color, lw=0.7, zorder=1)
        else:
            thin = label in chattering
            (line,) = panel.step(
                t,
                u,
                where="post",
                label=label,
                color=style.color,
                ls="-" if thin else style.linestyle,
                lw=0.6 if thin else 1.1,
                alpha=0.6 if thin else 1.0,
                zorder=1 if thin else 2,
            )
        drawn[label] = line
    return [drawn[label] for label in series]


def plot_control_input(
    results: Mapping[str, Any],
    *,
    axis_indices: Sequence[int] = (0, 1, 2, 3),
    window_s: tuple[float, float] | None = None,
    zoom_s: float | None = None,
    units: Sequence[str] | None = None,
    names: Sequence[str] | None = None,
    legend: bool = True,
    ax: Axes | Sequence[Axes] | None = None,
) -> PlotHandle:
    """Control input u(t), one panel per axis, one line per run (optionally a time zoom).

    A run whose input chatters (total variation over ``_CHATTER_FACTOR`` times the smoothest
    run's) is drawn beneath the others, so it does not hide them: as its min–max band over
    short bins and its 25 ms moving average, or over a short window as a thin transparent
    line.

    Parameters
    ----------
    results : mapping of label -> SimulationResult
        Runs to overlay (``u`` in each axis' input unit).
    axis_indices : sequence of int
        Which axes to draw (0-based).
    window_s : (float, float), optional
        Time window in s to draw (a zoom to show chattering); the whole run if None.
    zoom_s : float, optional
        With a new figure: a column beside each panel showing ``zoom_s`` seconds (s) of every
        run around the largest input of the smooth runs, marked grey in the main panel.
    units : sequence of str, optional
        The input unit of every axis (indexed like the runs' ``u``, e.g. ``"A"``), for the
        labels; V on every axis if None.
    names : sequence of str, optional
        Every axis' name (indexed like the runs' ``u``) for the labels; ``u1`` ... if None.
    legend : bool
        Whether to draw the legend below the panels (a caller placing its own passes False).
    ax : Axes or sequence of Axes, optional
        One per drawn axis; a new figure if None (``zoom_s`` applies only then).

    Returns
    -------
    PlotHandle
        The figure, its axes and the lines drawn (in drawing order).
    """
    zoom_axes: tuple[Axes, ...] = ()
    if ax is None and zoom_s:
        figure = new_figure(_PANEL_HEIGHT_IN * len(axis_indices) + 0.9)
        grid = figure.subplots(len(axis_indices), 2, squeeze=False, width_ratios=(3.2, 1.0))
        for panel in grid[1:, 0]:
            panel.sharex(grid[0, 0])
        axes, zoom_axes = tuple(grid[:, 0]), tuple(grid[:, 1])
    else:
        axes = _axes(ax, len(axis_indices))
    lines: list[Line2D] = []
    for row, (panel, i) in enumerate(zip(axes, axis_indices, strict=True)):
        series = {}
        for label, result in results.items():
            t = np.asarray(result.t_s)
            keep = np.ones(t.size, dtype=bool)
            if window_s is not None:
                keep = (t >= window_s[0]) & (t <= window_s[1])
            series[label] = (t[keep], np.asarray(result.u)[i][keep])
        chattering = _chattering(series)
        lines.extend(_draw_inputs(panel, series, chattering))
        panel.set_ylabel(f"{_label('u', i, names)} ({'V' if units is None else units[i]})")
        panel.grid(True, alpha=0.3)
        if zoom_axes:
            _zoom(panel, zoom_axes[row], series, chattering, float(zoom_s or 0.0))
    if zoom_axes:
        zoom_axes[0].set_title(f"zoom: {1e3 * float(zoom_s or 0.0):g} ms", fontsize="medium")
        zoom_axes[-1].set_xlabel("time (s)")
    if legend:
        legend_below(_figure(axes), axes)
    axes[-1].set_xlabel("time (s)")
    return PlotHandle(_figure(axes), (*axes, *zoom_axes), tuple(lines))


def _zoom(
    panel: Axes,
    zoom: Axes,
    series: Mapping[str, tuple[np.ndarray, np.ndarray]],
    chattering: set[str],
    width_s: float,
) -> None:
    """Draw ``width_s`` of every run around the smooth runs' largest ``|u|`` into ``zoom``."""
    smooth = [label for label in series if label not in chattering] or list(series)
    label = max(smooth, key=lambda k: float(np.max(np.abs(series[k][1]))))
    t, u = series[label]
    centre = float(t[int(np.argmax(np.abs(u)))])
    start = min(max(centre - width_s / 2, float(t[0])), float(t[-1]) - width_s)
    window = {}
    for name, (tt, uu) in series.items():
        keep = (tt >= start) & (tt <= start + width_s)
        window[name] = (tt[keep], uu[keep])
    _draw_inputs(zoom, window, set())
    panel.axvspan(start, start + width_s, color="0.8", alpha=0.6, lw=0, zorder=0)
    zoom.set_xlim(start, start + width_s)
    zoom.xaxis.set_major_locator(MaxNLocator(nbins=2))
    zoom.yaxis.set_major_locator(MaxNLocator(nbins=4))
    zoom.grid(True, alpha=0.3)


def _line_in_view(offset: float, slope: float, xlim: tuple[float, float], ylim) -> bool:
    """Whether y = slope·x + offset crosses the box xlim × ylim."""
    ys = [slope * x + offset for x in xlim]
    return max(ys) >= ylim[0] and min(ys) <= ylim[1]


def plot_phase_plane(
    result: Any,
    *,
    c: float,
    axis_index: int,
    eps: float | None = None,
    dead_zone_d: float | None = None,
    label: str | None = None,
    linear: bool | None = None,
    name: str | None = None,
    ax: Axes | None = None,
) -> PlotHandle:
    """Error phase plane (e, de/dt) with the switching line and the dead-zone lines (Fig. 2, 13).

    The data stay in SI units; the ticks read in mrad and mrad/s (mm, mm/s on a linear axis). The
    view zooms out to a boundary line (``|s|`` = ε, the dead zone) within three times the
    state's spread; the legend lists only the lines inside the view and names the others as
    off scale.

    Parameters
    ----------
    result : SimulationResult
        The run (``q``, ``qd`` in rad or m, ``dq``, ``dqd`` in rad/s or m/s).
    c : float
        Slope of the switching line s = c·e + de/dt = 0, in 1/s.
    axis_index : int
        Which axis (0-based).
    eps : float, optional
        Hierarchy threshold, rad/s (m/s): draws the lines ``|s|`` = ε (Fig. 2's c–c and d–d).
    dead_zone_d : float, optional
        Dead-zone half-width D of Eq. 16 (distance to the switching line): draws the lines
        ``|c·e + de/dt|`` / sqrt(c² + 1) = D (Fig. 2's a–a and b–b).
    label : str, optional
        Legend label of the state trajectory (a controller name gets its colour).
    linear : bool, optional
        Whether the axis moves in m (labelled mm) rather than rad (mrad); default: the SCARA's
        layout, where only axis 3 (``axis_index`` 2) is linear.
    name : str, optional
        The axis' name for the labels (``e slide``); ``e1`` ... (the index) if None.
    ax : Axes, optional
        A new figure if None.

    Returns
    -------
    PlotHandle
        The figure, its axes and the lines drawn (in drawing order).
    """
    if ax is None:
        panel = new_figure(4.2).subplots()
    else:
        (panel,) = _axes(ax, 1)
    i = axis_index
    e = np.asarray(result.q)[i] - np.asarray(result.qd)[i]
    de = np.asarray(result.dq)[i] - np.asarray(result.dqd)[i]
    color = controller_style(label).color if label else OKABE_ITO["blue"]
    lines = list(panel.plot(e, de, lw=0.7, color=color, label=label or "state"))
    half = max(float(np.max(np.abs(e))), 1e-12) * 1.1
    spread = max(float(np.max(np.abs(de))), c * half) * 1.1
    dead_offset = None if dead_zone_d is None else dead_zone_d * np.hypot(c, 1.0)
    # A boundary line close outside the state's spread is worth the zoom-out that shows it.
    for offset in (dead_offset, eps):
        if offset is not None and offset + c * half <= _SHOW_LINES_WITHIN * spread:
            spread = max(spread, 1.05 * (offset + c * half))
    xlim, ylim = (-half, half), (-spread, spread)
    unit = "mm" if (i == 2 if linear is None else linear) else "mrad"
    x_label, y_label = (
        (f"e{i + 1} ({unit})", f"de{i + 1}/dt ({unit}/s)")
        if name is None
        else (f"e {name} ({unit})", f"de/dt {name} ({unit}/s)")
    )
    e_line = np.array(xlim)
    lines.extend(panel.plot(e_line, -c * e_line, color="k", lw=1.0, label="s = 0"))
    off_scale = []
    for value, name, style, color in (
        (eps, "|s| = ε", ":", "k"),
        (
            None if dead_zone_d is None else dead_zone_d * np.hypot(c, 1.0),
            "dead zone D",
            "--",
            None,
        ),
    ):
        if value is None:
            continue
        visible = any(_line_in_view(sign * value, -c, xlim, ylim) for sign in (1.0, -1.0))
        if not visible:
            off_scale.append(f"{name} at |s| = {1e3 * value:.3g} {unit}/s")
        for sign in (1.0, -1.0):
            lines.extend(
                panel.plot(
                    e_line,
                    -c * e_line + sign * value,
                    style,
                    color=color or OKABE_ITO["vermillion"],
                    lw=0.9,
                    label=name if sign > 0 and visible else None,
                )
            )
    panel.set_xlim(*xlim)
    panel.set_ylim(*ylim)
    for axis in (panel.xaxis, panel.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, symmetric=True))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{1e3 * v:.3g}"))
    panel.set_xlabel(x_label)
    panel.set_ylabel(y_label)
    panel.grid(True, alpha=0.3)
    panel.legend(
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncols=3,
        fontsize="small",
        frameon=False,
        title=f"off scale: {'; '.join(off_scale)}" if off_scale else None,
        title_fontsize="small",
    )
    return PlotHandle(_figure((panel,)), (panel,), tuple(lines))


def plot_envelope_series(
    t_s: np.ndarray,
    series: Mapping[float, np.ndarray],
    f_min: Sequence[float],
    f_max: Sequence[float],
    *,
    units: Sequence[str] = ("N·m", "N·m", "N", "N·m"),
    names: Sequence[str] | None = None,
    legend: bool = True,
    ax: Axes | Sequence[Axes] | None = None,
) -> PlotHandle:
    """Disturbance F(t) of Eq. 6 per payload (or per kind) with the bounds [F_min, F_max].

    Parameters
    ----------
    t_s : numpy.ndarray, shape (n_t,)
        Time in s.
    series : mapping of payload in kg (or a label) -> numpy.ndarray, shape (n_axes, n_t)
        F(t) along the trajectory for each payload, in N·m (N for the linear axis); a string
        key is its own legend label (a kind of disturbance), a number reads ``<kg> kg``.
    f_min, f_max : sequence of float, length n_axes
        Design bounds per axis (after widening), same units.
    units : sequence of str
        Axis-label units per axis.
    names : sequence of str, optional
        Every axis' name for the labels; ``F1`` ... if None.
    legend : bool
        Whether to draw the legend below the panels (a caller placing its own passes False).
    ax : sequence of Axes, optional
        One per axis; a new figure if None.

    Returns
    -------
    PlotHandle
        The figure, its axes and the lines drawn (in drawing order).
    """
    n_axes = len(f_min)
    axes = _axes(ax, n_axes)
    colors = payload_colors(list(series))
    lines = []
    for i, panel in enumerate(axes):
        for color, (key, f) in zip(colors, series.items(), strict=True):
            label = key if isinstance(key, str) else f"{key:g} kg"
            lines.extend(panel.plot(t_s, np.asarray(f)[i], lw=1.1, color=color, label=label))
        for bound, bound_name, style in ((f_min[i], "F_min", "--"), (f_max[i], "F_max", ":")):
            lines.append(panel.axhline(bound, color="k", ls=style, lw=1.0, label=bound_name))
        panel.set_ylabel(f"{_label('F', i, names)} ({units[i]})")
        panel.yaxis.set_major_locator(MaxNLocator(nbins=5))
        panel.grid(True, alpha=0.3)
    if legend:
        legend_below(_figure(axes), axes, ncols=len(series) + 2)
    axes[-1].set_xlabel("time (s)")
    return PlotHandle(_figure(axes), axes, tuple(lines))


def _payload_tag(payload_kg: float) -> str:
    return f"{payload_kg:g}".replace(".", "p") + "kg"


def validation_figure_makers(
    report: Any, gains: Any, params: Any
) -> dict[str, Callable[[], PlotHandle]]:
    """The standard figures of a validation as functions that draw them, by file-name stem.

    Drawing one figure at a time keeps one figure in memory, and lets a caller report
    progress. See :func:`validation_figures` for what the figures are.

    Parameters
    ----------
    report : ValidationReport
        The validation (its runs and simulations).
    gains : GainDesign
        The designed gains (input units, phase-plane slopes).
    params : ScaraParams
        Robot geometry for the end-effector error.

    Returns
    -------
    dict of str to callable
        By file-name stem (``tracking_errors_<tag>``, ``ee_error_<tag>``, ``control_input_<tag>``
        and, where an SMC variant ran, ``chattering_<tag>`` and ``phase_plane_<tag>``), a
        function of no argument that draws the figure and returns its :class:`PlotHandle`.
    """
    groups: dict[tuple[str, float], dict[str, Any]] = {}
    for run, sim in zip(report.runs, report.simulations, strict=True):
        groups.setdefault((run.trajectory, run.payload_kg), {})[run.controller] = sim
    makers: dict[str, Callable[[], PlotHandle]] = {}
    tags: set[str] = set()
    units = input_units(gains, AXIS_NAMES)
    for (trajectory, payload_kg), sims in groups.items():
        tag = _unique(f"{_slug(trajectory)}_{_payload_tag(payload_kg)}", tags)
        title = f"{trajectory}, payload {payload_kg:g} kg"
        makers[f"tracking_errors_{tag}"] = _titled(
            lambda s=sims: plot_tracking_errors(s), f"tracking errors: {title}"
        )
        makers[f"ee_error_{tag}"] = _titled(
            lambda s=sims: plot_end_effector_error(s, params), f"end-effector error: {title}"
        )
        makers[f"control_input_{tag}"] = _titled(
            lambda s=sims: plot_control_input(s, zoom_s=ZOOM_S, units=units),
            f"control input: {title}",
        )
        smc_sims = {
            name: sims[name] for name in ("smc-plain", "smc-deadzone", "smc") if name in sims
        }
        if not smc_sims:
            continue
        t_end = float(np.asarray(next(iter(smc_sims.values())).t_s)[-1])
        makers[f"chattering_{tag}"] = _titled(
            lambda s=smc_sims, t=t_end: plot_control_input(s, window_s=(t - 0.1, t), units=units),
            f"chattering at rest (last 0.1 s): {title}",
        )
        name = next(n for n in ("smc", "smc-deadzone", "smc-plain") if n in smc_sims)
        makers[f"phase_plane_{tag}"] = lambda s=smc_sims[name], n=name, t=title: _phase_planes(
            s, gains, n, t
        )
    return makers


def input_units(gains: Any, names: Sequence[str]) -> list[str]:
    """The input unit of each axis in ``names`` as a label writes it (``"N*m"`` -> ``"N·m"``):
    the designed axis' ``input_unit``, V for an axis the design does not hold (held axes of
    the built-in SCARA, whose drives are in V)."""
    designed = {axis.name: getattr(axis, "input_unit", "V") for axis in gains.axes}
    return [pretty_unit(designed.get(name, "V")) for name in names]


def validation_figures(report: Any, gains: Any, params: Any) -> dict[str, PlotHandle]:
    """The standard figures of a validation, keyed by a file-name stem.

    Per trajectory and payload: ``tracking_errors_*`` (joint errors, every controller),
    ``ee_error_*`` (end-effector error), ``control_input_*`` (u(t) with a zoom column),
    ``chattering_*`` (u(t) zoomed into the last 0.1 s of the hold for the SMC variants
    present) and ``phase_plane_*`` (s–e plane of each axis for the first SMC variant
    present, with the switching line, ``|s|`` = ε and the dead zone).

    Parameters
    ----------
    report : ValidationReport
        Runs and their simulations.
    gains : GainDesign
        For the switching-line slope, ε and dead-zone width D per axis.
    params : ScaraParams
        Robot geometry (end-effector error).

    Returns
    -------
    dict of str -> PlotHandle
        In a stable order; the caller saves and closes the figures.
    """
    return {stem: make() for stem, make in validation_figure_makers(report, gains, params).items()}


def _titled(make: Callable[[], PlotHandle], title: str) -> Callable[[], PlotHandle]:
    def draw() -> PlotHandle:
        handle = make()
        handle.figure.suptitle(title)
        return handle

    return draw


def _phase_planes(sim: Any, gains: Any, name: str, title: str) -> PlotHandle:
    figure = new_figure(8.4)
    axes = figure.subplots(2, 2).ravel()
    lines: list[Line2D] = []
    for i, (panel, axis_gains) in enumerate(zip(axes, gains.axes, strict=False)):
        handle = plot_phase_plane(
            sim,
            c=axis_gains.c,
            axis_index=i,
            eps=axis_gains.eps,
            dead_zone_d=axis_gains.dead_zone_D,
            label=name,
            ax=panel,
        )
        lines.extend(handle.lines)
    figure.suptitle(f"phase plane ({name}): {title}")
    return PlotHandle(figure, tuple(axes), tuple(lines))


def _unique(tag: str, used: set[str]) -> str:
    """``tag``, or ``tag_2``, ``tag_3``, ... if taken: two moves whose files share a name
    (``a/move.csv``, ``b/move.csv``) must not write their figures over each other."""
    candidate, n = tag, 1
    while candidate in used:
        n += 1
        candidate = f"{tag}_{n}"
    used.add(candidate)
    return candidate


def _slug(text: str) -> str:
    stem = str(text).replace("\\", "/").rsplit("/", 1)[-1].rsplit(".", 1)[0]
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in stem)
