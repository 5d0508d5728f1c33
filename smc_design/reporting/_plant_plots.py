"""Figures of a design on a described plant: validation runs, the measured disturbance, sweeps.

Every function draws data computed elsewhere, takes ``ax=None`` (one matplotlib Axes, or a
sequence of them for multi-panel plots), never opens a window, never touches rcParams, and
returns a :class:`~smcid.smc_design.reporting._plots.PlotHandle`. Axis names and units come from the
plant (rad or m per axis; errors drawn in mrad or mm).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from smcid.smc_design.reporting._formatting import axis_gain_units, pretty_unit
from smcid.smc_design.reporting._plots import PlotHandle, plot_phase_plane

_COLORS = {"smc": "C0", "smc-deadzone": "C1", "smc-plain": "C2", "pd": "C3", "ct": "C4"}


def _panels(ax: Axes | Sequence[Axes] | None, n: int, *, width: float = 7.0) -> tuple[Axes, ...]:
    if ax is None:
        figure = Figure(figsize=(width, 1.8 * n + 0.8), layout="constrained")
        return tuple(figure.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    panels = (ax,) if isinstance(ax, Axes) else tuple(ax)
    if len(panels) != n:
        raise ValueError(f"ax must be one Axes per panel: {n} expected, got {len(panels)}")
    return panels


def _handle(panels: tuple[Axes, ...], lines: list[Any]) -> PlotHandle:
    figure = panels[0].get_figure()
    assert isinstance(figure, Figure)
    return PlotHandle(figure, panels, tuple(lines))


def plot_axis_errors(
    results: Mapping[str, Any],
    names: Sequence[str],
    linear: Sequence[bool],
    *,
    ax: Axes | Sequence[Axes] | None = None,
) -> PlotHandle:
    """Tracking error e = q - q_d of every axis against time, one line per run.

    Parameters
    ----------
    results : mapping of label -> run
        ``t_s`` (s), ``q`` and ``qd`` of shape (n_axes, n) in rad or m.
    names, linear : sequence
        Axis names, and whether each is linear (drawn in mm) or rotary (mrad).
    ax : Axes or sequence of Axes, optional
        One per axis; a new figure if None.
    """
    panels = _panels(ax, len(names))
    lines: list[Any] = []
    for i, (panel, name, is_linear) in enumerate(zip(panels, names, linear, strict=True)):
        for label, run in results.items():
            e = 1e3 * (np.asarray(run.q)[i] - np.asarray(run.qd)[i])
            lines += panel.plot(run.t_s, e, lw=0.9, label=label, color=_COLORS.get(label))
        panel.set_ylabel(f"e {name} ({'mm' if is_linear else 'mrad'})")
        panel.grid(True, alpha=0.3)
    panels[0].legend(loc="upper right", fontsize="small", ncols=min(len(results), 5))
    panels[-1].set_xlabel("time (s)")
    return _handle(panels, lines)


def plot_axis_inputs(
    results: Mapping[str, Any],
    names: Sequence[str],
    *,
    window_s: tuple[float, float] | None = None,
    units: Sequence[str] | None = None,
    ax: Axes | Sequence[Axes] | None = None,
) -> PlotHandle:
    """Input u(t) of every axis (held over each sample), one line per run, optionally a zoom.

    Parameters
    ----------
    results : mapping of label -> run
        ``t_s`` (s), ``u`` of shape (n_axes, n) in input units.
    names : sequence of str
        Axis names.
    window_s : (float, float), optional
        Time window to draw, s (a zoom to show chattering).
    units : sequence of str, optional
        Each axis' input unit for its label (e.g. ``"A"``); no unit if None.
    ax : Axes or sequence of Axes, optional
        One per axis; a new figure if None.
    """
    panels = _panels(ax, len(names))
    lines: list[Any] = []
    for i, (panel, name) in enumerate(zip(panels, names, strict=True)):
        for label, run in results.items():
            t = np.asarray(run.t_s)
            keep = slice(None) if window_s is None else (t >= window_s[0]) & (t <= window_s[1])
            u = np.asarray(run.u)[i][keep]
            lines += panel.step(t[keep], u, where="post", lw=0.8, label=label,
                                color=_COLORS.get(label))  # fmt: skip
        panel.set_ylabel(f"u {name}" if units is None else f"u {name} ({units[i]})")
        panel.grid(True, alpha=0.3)
    panels[0].legend(loc="upper right", fontsize="small", ncols=min(len(results), 5))
    panels[-1].set_xlabel("time (s)")
    return _handle(panels, lines)


def plot_axis_disturbance(
    run: Any,
    names: Sequence[str],
    f_min: Sequence[float],
    f_max: Sequence[float],
    *,
    units: Sequence[str] | None = None,
    ax: Axes | Sequence[Axes] | None = None,
) -> PlotHandle:
    """The disturbance F(t) a run was driven by, with each axis' design bounds.

    Parameters
    ----------
    run : run
        ``t_s`` (s) and ``F`` of shape (n_axes, n) in force units.
    names : sequence of str
        Axis names.
    f_min, f_max : sequence of float
        Each axis' bounds, force units.
    units : sequence of str, optional
        Each axis' force unit for its label (e.g. ``"N·m"``); no unit if None.
    ax : Axes or sequence of Axes, optional
        One per axis; a new figure if None.
    """
    panels = _panels(ax, len(names))
    lines: list[Any] = []
    for i, panel in enumerate(panels):
        lines += panel.step(run.t_s, np.asarray(run.F)[i], where="post", lw=0.8, label="F(t)")
        for bound, label, style in ((f_min[i], "F_min", "--"), (f_max[i], "F_max", ":")):
            lines.append(panel.axhline(bound, color="k", ls=style, lw=0.9, label=label))
        panel.set_ylabel(f"F {names[i]}" if units is None else f"F {names[i]} ({units[i]})")
        panel.grid(True, alpha=0.3)
    panels[0].legend(loc="upper right", fontsize="small", ncols=3)
    panels[-1].set_xlabel("time (s)")
    return _handle(panels, lines)


def plant_validation_figures(report: Any, gains: Any) -> dict[str, PlotHandle]:
    """The standard figures of a validation on a described plant, keyed by a file-name stem.

    Per disturbance: ``tracking_errors_*``, ``control_input_*``, ``chattering_*`` (the last
    0.1 s of the hold, sliding-mode laws), ``disturbance_*`` (F(t) of the first run) and
    ``phase_plane_*`` (each axis under the first sliding-mode law present).

    Parameters
    ----------
    report : PlantValidationReport
        Runs and their simulations.
    gains : GainDesign
        Slopes, ε and dead zones per axis.

    Returns
    -------
    dict of str to PlotHandle
        The drawn figures by file-name stem.
    """
    names = [a.name for a in report.plant.axes]
    linear = [a.linear for a in report.plant.axes]
    units = [axis_gain_units(i, a, linear=linear[i]) for i, a in enumerate(gains.axes)]
    u_units, f_units = [u["u"] for u in units], [u["F"] for u in units]
    groups: dict[str, dict[str, Any]] = {}
    for run, sim in zip(report.runs, report.simulations, strict=True):
        groups.setdefault(run.disturbance, {})[run.controller] = sim
    figures: dict[str, PlotHandle] = {}
    for kind, sims in groups.items():
        title = f"{report.trajectory.name}, disturbance {kind}"
        first = next(iter(sims.values()))
        drawn = {
            "tracking_errors": plot_axis_errors(sims, names, linear),
            "control_input": plot_axis_inputs(sims, names, units=u_units),
            "disturbance": plot_axis_disturbance(
                first,
                names,
                [a.F_min for a in gains.axes],
                [a.F_max for a in gains.axes],
                units=f_units,
            ),
        }
        smc = {n: sims[n] for n in ("smc-plain", "smc-deadzone", "smc") if n in sims}
        if smc:
            t_end = float(np.asarray(first.t_s)[-1])
            window = (t_end - 0.1, t_end)
            drawn["chattering"] = plot_axis_inputs(smc, names, window_s=window, units=u_units)
            drawn["phase_plane"] = _phase_planes(smc, gains, names, linear)
        for stem, handle in drawn.items():
            handle.figure.suptitle(f"{stem.replace('_', ' ')}: {title}")
            figures[f"{stem}_{kind}"] = handle
    return figures


def _phase_planes(
    smc: Mapping[str, Any], gains: Any, names: Sequence[str], linear: Sequence[bool]
) -> PlotHandle:
    name = next(n for n in ("smc", "smc-deadzone", "smc-plain") if n in smc)
    columns = min(len(names), 2)
    rows = -(-len(names) // columns)
    figure = Figure(figsize=(4.5 * columns, 3.5 * rows), layout="constrained")
    panels = tuple(figure.subplots(rows, columns, squeeze=False).ravel()[: len(names)])
    lines: list[Any] = []
    for i, (panel, axis) in enumerate(zip(panels, gains.axes, strict=True)):
        handle = plot_phase_plane(
            smc[name], c=axis.c, axis_index=i, eps=axis.eps, dead_zone_d=axis.dead_zone_D,
            label=name, linear=linear[i], ax=panel,
        )  # fmt: skip
        # The ticks read in mm or mrad (plot_phase_plane scales them), so the labels do too.
        unit = "mm" if linear[i] else "mrad"
        panel.set_xlabel(f"e {names[i]} ({unit})")
        panel.set_ylabel(f"de/dt {names[i]} ({unit}/s)")
        lines += handle.lines
    return PlotHandle(figure, panels, tuple(lines))


def plot_disturbance_histogram(
    estimate: Any, *, bins: int = 60, unit: str | None = None, ax: Axes | None = None
) -> PlotHandle:
    """Histogram of the F(t) measured on a log, with the range and the design bounds.

    Parameters
    ----------
    estimate : DisturbanceEstimate
        F at the log's rows, its range at the identified J, B and over the J/B box, and the
        bounds ``F_min``, ``F_max`` (force units).
    bins : int
        Histogram bins over the bounds.
    unit : str, optional
        Force unit for the label (default: the estimate's).
    ax : Axes, optional
        A new figure if None.

    Returns
    -------
    PlotHandle
        ``lines``: the nominal range's two lines, then the bounds' two.
    """
    (panel,) = _panels(ax, 1, width=6.0)
    edges = np.linspace(estimate.F_min, estimate.F_max, bins + 1)
    panel.hist(np.asarray(estimate.F), bins=edges, color="C0", alpha=0.8, label="F(t)")
    low = estimate.F_min_nominal - estimate.widening[0]
    high = estimate.F_max_nominal + estimate.widening[1]
    panel.axvspan(low, high, color="C1", alpha=0.15, label="range over the J/B box")
    lines = []
    for value, style, label in (
        (estimate.F_min_nominal, "-", "measured range"),
        (estimate.F_max_nominal, "-", None),
        (estimate.F_min, "--", f"bounds (J/B box + {100 * estimate.margin:g} %)"),
        (estimate.F_max, "--", None),
    ):
        lines.append(panel.axvline(value, color="k", ls=style, lw=1.0, label=label))
    unit = pretty_unit(unit or estimate.force_unit) or "force units"
    panel.set_xlabel(f"F {estimate.name} ({unit})")
    panel.set_ylabel("rows of the log")
    panel.grid(True, alpha=0.3)
    panel.legend(loc="upper right", fontsize="small")
    return _handle((panel,), lines)


def plot_sweep_tradeoff(
    result: Any, linear: Sequence[bool], *, ax: Sequence[Axes] | None = None
) -> PlotHandle:
    """Tracking error against chattering over a sweep: one line per swept axis, one marker per
    value (annotated), TV rate in the left panel and sign changes per second in the right.

    Parameters
    ----------
    result : SweepResult
        The points (errors in rad or m, TV rate, sign changes per s, per swept axis).
    linear : sequence of bool
        Per swept axis: linear (error drawn in mm) or rotary (mrad).
    ax : sequence of two Axes, optional
        A new figure if None.

    Returns
    -------
    PlotHandle
        The figure, its axes and the lines drawn (in drawing order).
    """
    if ax is None:
        figure = Figure(figsize=(10.0, 4.2), layout="constrained")
        panels = tuple(figure.subplots(1, 2))
    else:
        panels = tuple(ax)
        if len(panels) != 2:
            raise ValueError(f"ax must be two Axes, got {len(panels)}")
    lines: list[Any] = []
    for i, name in enumerate(result.axes):
        error = [1e3 * p.rms_error[i] for p in result.points]
        unit = "mm" if linear[i] else "mrad"
        for panel, key in zip(panels, ("tv_rate", "sign_changes_per_s"), strict=True):
            chatter = [getattr(p, key)[i] for p in result.points]
            lines += panel.plot(chatter, error, "o-", label=f"{name} ({unit})")
            for x, y, p in zip(chatter, error, result.points, strict=True):
                panel.annotate(f"{p.value:g}", (x, y), textcoords="offset points", xytext=(4, 4),
                               fontsize="small")  # fmt: skip
    what = f"{result.param}{' (× design)' if result.relative else ''}"
    panels[0].set_xlabel("input TV rate at rest (input units/s)")
    panels[1].set_xlabel("sign changes of u per second at rest")
    for panel in panels:
        panel.set_ylabel("largest RMS tracking error")
        panel.grid(True, alpha=0.3)
        panel.legend(loc="best", fontsize="small", title=f"labels: {what}")
    return _handle(panels, lines)
