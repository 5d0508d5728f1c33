"""Figures of a design on a described plant: validation runs, the measured disturbance, sweeps.

Every function draws data computed elsewhere, takes ``ax=None`` (one matplotlib Axes, or a
sequence of them for multi-panel plots), never opens a window, never touches rcParams, and
returns a :class:`~smcid.smc_design.reporting._plots.PlotHandle`. The validation figures are
drawn by the same panel functions as the built-in SCARA's (:mod:`._plots`: symmetric-log
errors, a chattering law drawn as its band beneath the others, the phase plane), laid out as a
row per axis and a column per disturbance; axis names and units come from the plant (rad or m
per axis; errors drawn in mrad or mm).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from smcid.smc_design.reporting._formatting import axis_gain_units, pretty_unit
from smcid.smc_design.reporting._plots import (
    PlotHandle,
    plot_control_input,
    plot_envelope_series,
    plot_phase_plane,
    plot_tracking_errors,
)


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


#: The order the laws are drawn in: the switching ones first, so the quiet law stays visible.
_DRAW_ORDER = ("smc-plain", "smc-deadzone", "pd", "ct", "smc")


def _grid(n_rows: int, n_cols: int, *, width: float, height: float, shared: bool) -> np.ndarray:
    """A figure of ``n_rows`` x ``n_cols`` panels with fixed margins (no layout engine: its
    passes cost more than drawing the lines); ``shared``: one time axis per column."""
    figure = Figure(figsize=(width * n_cols, height * n_rows + 1.0))
    panels = figure.subplots(n_rows, n_cols, squeeze=False, sharex="col" if shared else False)
    top = 1.0 - 0.75 / (height * n_rows + 1.0)
    bottom = 0.5 / (height * n_rows + 1.0)
    figure.subplots_adjust(left=0.09 / n_cols**0.5, right=0.98, top=top, bottom=bottom,
                           hspace=0.12 if shared else 0.35, wspace=0.28)  # fmt: skip
    return panels


def plant_validation_figures(report: Any, gains: Any) -> dict[str, PlotHandle]:
    """The standard figures of a validation on a described plant, keyed by a file-name stem.

    One figure each, a row per axis, at the full load (100 % of the load range):
    ``tracking_errors`` and ``control_input`` with a column per disturbance (the switching
    laws drawn first so the quiet one stays on top), ``chattering`` (the last 0.1 s of the
    hold under the steady load, where the chattering targets are judged; sliding-mode laws),
    ``disturbance`` (F(t) of every disturbance) and ``phase_plane`` (each axis under the
    worst case and the first sliding-mode law present).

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
    rows = range(len(names))
    units = [axis_gain_units(i, a, linear=linear[i]) for i, a in enumerate(gains.axes)]
    u_units, f_units = [u["u"] for u in units], [u["F"] for u in units]
    groups: dict[str, dict[str, Any]] = {}
    for run, sim in zip(report.runs, report.simulations, strict=True):
        if run.load_share in (None, 1.0):  # the figures show the heaviest load
            groups.setdefault(run.disturbance, {})[run.controller] = sim
    groups = {k: {n: sims[n] for n in sorted(sims, key=_draw_rank)} for k, sims in groups.items()}
    smc = {k: {n: s for n, s in sims.items() if n in SLIDING} for k, sims in groups.items()}
    smc = {k: sims for k, sims in smc.items() if sims}
    f_min, f_max = [a.F_min for a in gains.axes], [a.F_max for a in gains.axes]

    def errors(kind: str, column: tuple[Axes, ...]) -> PlotHandle:
        return plot_tracking_errors(groups[kind], axis_indices=rows, names=names, linear=linear,
                                    legend=False, ax=column)  # fmt: skip

    def inputs(kind: str, column: tuple[Axes, ...]) -> PlotHandle:
        return plot_control_input(groups[kind], axis_indices=rows, units=u_units, names=names,
                                  legend=False, ax=column)  # fmt: skip

    def chattering(kind: str, column: tuple[Axes, ...]) -> PlotHandle:
        t_end = float(np.asarray(report.simulations[0].t_s)[-1])
        return plot_control_input(smc[kind], axis_indices=rows, window_s=(t_end - 0.1, t_end),
                                  units=u_units, names=names, legend=False, ax=column)  # fmt: skip

    def disturbance(_: str, column: tuple[Axes, ...]) -> PlotHandle:
        runs = {kind: next(iter(sims.values())) for kind, sims in groups.items()}
        t_s = np.asarray(next(iter(runs.values())).t_s)
        series = {kind: np.asarray(run.F) for kind, run in runs.items()}
        return plot_envelope_series(t_s, series, f_min, f_max, units=f_units, names=names,
                                    legend=False, ax=column)  # fmt: skip

    def phase(kind: str, column: tuple[Axes, ...]) -> PlotHandle:
        return _phase_planes(smc[kind], gains, names, linear, column)

    plan = {
        "tracking_errors": (errors, list(groups)),
        "control_input": (inputs, list(groups)),
        "disturbance": (disturbance, ["all"]),
    }
    if smc:
        plan["chattering"] = (chattering, ["steady-load"] if "steady-load" in smc else list(smc))
        plan["phase_plane"] = (phase, ["worst-case"] if "worst-case" in smc else list(smc)[:1])
    title = f"{report.trajectory.name}, full load"
    return {
        stem: _figure(stem, draw, kinds, len(names), title) for stem, (draw, kinds) in plan.items()
    }


def _figure(stem: str, draw: Any, kinds: Sequence[str], n_axes: int, title: str) -> PlotHandle:
    """One figure: a row per axis, a column per disturbance, each column drawn by ``draw``."""
    phase = stem == "phase_plane"
    grid = _grid(n_axes, len(kinds), width=4.6 if phase else 5.0,
                 height=3.0 if phase else 1.9, shared=not phase)  # fmt: skip
    figure = grid[0, 0].get_figure()
    lines: list[Any] = []
    for col, kind in enumerate(kinds):
        column = tuple(grid[:, col])
        lines += draw(kind, column).lines
        if not col and not phase:  # the first column's legend names the laws
            column[0].legend(loc="upper right", fontsize="small", ncols=3)
        if kind != "all":
            # a figure text, not set_title: a title's placement measures every tick label
            box = column[0].get_position()
            figure.text(0.5 * (box.x0 + box.x1), box.y1 + 0.01, f"disturbance {kind}",
                        ha="center", va="bottom", fontsize="medium")  # fmt: skip
    for panel in grid.ravel():
        # few ticks: matplotlib builds every tick of a panel as artists, most of a figure's cost
        panel.xaxis.set_major_locator(MaxNLocator(5))
        if panel.get_yscale() == "linear":  # the errors' symmetric-log ticks stay per decade
            panel.yaxis.set_major_locator(MaxNLocator(4))
    figure.suptitle(f"{stem.replace('_', ' ')}: {title}")
    return PlotHandle(figure, tuple(grid.T.ravel()), tuple(lines))


#: The sliding-mode laws, in the order the phase plane picks the one it draws.
SLIDING = ("smc", "smc-deadzone", "smc-plain")


def _draw_rank(name: str) -> int:
    return _DRAW_ORDER.index(name) if name in _DRAW_ORDER else len(_DRAW_ORDER)


def _phase_planes(
    smc: Mapping[str, Any],
    gains: Any,
    names: Sequence[str],
    linear: Sequence[bool],
    panels: Sequence[Axes],
) -> PlotHandle:
    """Each axis' phase plane under the first sliding-mode law present, one panel per axis."""
    name = next(n for n in SLIDING if n in smc)
    lines: list[Any] = []
    for i, (panel, axis) in enumerate(zip(panels, gains.axes, strict=True)):
        handle = plot_phase_plane(
            smc[name], c=axis.c, axis_index=i, eps=axis.eps, dead_zone_d=axis.dead_zone_D,
            label=name, linear=linear[i], name=names[i], ax=panel,
        )  # fmt: skip
        lines += handle.lines
    return PlotHandle(panels[0].get_figure(), tuple(panels), tuple(lines))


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
