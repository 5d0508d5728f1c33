"""The identified friction curve against the friction a log shows, binned by velocity.

The friction a log shows is what the inertia leaves of the drive force, ``k u - J q''``, on
IDIM's filtered rows (the model's cut-off and input timing,
:func:`smcid.identify._idim.filtered_columns`), averaged in bins of velocity with the standard
error of each bin's mean. The curve is :meth:`~smcid.identify.AxisModel.friction_curve` with a
one-sigma band propagated from the standard errors of its parameters (treated as independent:
the band is indicative).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError

from ._idim import filtered_columns
from ._logs import AxisLog
from ._model import AxisModel

#: Velocity bins of the log's friction.
BINS = 40
#: Fewest rows a bin needs to be drawn.
MIN_BIN_ROWS = 5


@dataclass(frozen=True)
class BinnedFriction:
    """A log's friction force in velocity bins.

    Attributes
    ----------
    velocity : numpy.ndarray
        Mean velocity of each bin, rad/s (m/s).
    force : numpy.ndarray
        Mean of ``k u - J q''`` in each bin, the model's force unit.
    stderr : numpy.ndarray
        Standard error of each bin's mean (same unit).
    count : numpy.ndarray
        Rows in each bin.
    """

    velocity: np.ndarray
    force: np.ndarray
    stderr: np.ndarray
    count: np.ndarray


@dataclass(frozen=True)
class FrictionPlot:
    """Handle of :func:`plot_friction`: the figure, its axes and what was drawn."""

    figure: Any
    ax: Any
    curve: Any
    band: Any
    data: Any | None


def binned_friction(model: AxisModel, log: AxisLog, *, bins: int = BINS) -> BinnedFriction:
    """``k u - J q''`` of ``log`` on IDIM's rows (the model's cut-off and input timing), in
    ``bins`` velocity bins of equal counts; bins with fewer than MIN_BIN_ROWS rows are left out.

    Raises
    ------
    DataError
        A log too short for the filters.
    """
    cutoff = (model.diagnostics or {}).get("cutoff_hz")
    columns = filtered_columns(log, k=model.k, cutoff_hz=cutoff, input_timing=model.input_timing)
    friction = columns.force - model.J * columns.acceleration
    order = np.argsort(columns.velocity, kind="stable")
    groups = [g for g in np.array_split(order, max(1, bins)) if g.size >= MIN_BIN_ROWS]
    if not groups:
        raise DataError(f"axis {log.name!r}: too few rows to bin the friction by velocity")
    velocity = np.array([columns.velocity[g].mean() for g in groups])
    force = np.array([friction[g].mean() for g in groups])
    stderr = np.array([friction[g].std(ddof=1) / np.sqrt(g.size) for g in groups])
    count = np.array([g.size for g in groups])
    return BinnedFriction(velocity, force, stderr, count)


def curve_band(model: AxisModel, velocity: np.ndarray) -> np.ndarray:
    """One-sigma half-width of the friction curve at ``velocity`` (rad/s, m/s), from the
    standard errors of its parameters taken as independent (the model's force unit)."""
    v = np.asarray(velocity, dtype=float)
    params = (model.friction or {}).get("parameters") or {}
    family = model.friction_family

    def err(name: str) -> float:
        value = params.get(f"{name}_stderr")
        if value is None and family == "coulomb":
            value = model.parameters.stderr(name)
        return 0.0 if value is None else float(value)

    if family in ("coulomb", "none"):
        variance = (v * err("B")) ** 2 + (err("Fc") ** 2 + err("offset") ** 2) * (v != 0)
        return np.sqrt(variance)
    pos, neg = v > 0, v < 0
    variance = np.where(pos, (v * err("Fv_pos")) ** 2 + err("Fc_pos") ** 2, 0.0)
    variance += np.where(neg, (v * err("Fv_neg")) ** 2 + err("Fc_neg") ** 2, 0.0)
    if family == "stribeck":
        curve = model.friction_curve()
        shape = np.exp(-(np.abs(v / curve.vs) ** curve.delta))
        for side, mask in (("pos", pos), ("neg", neg)):
            rise = err(f"Fs_{side}") ** 2 + err(f"Fc_{side}") ** 2
            variance += np.where(mask, shape**2 * rise, 0.0)
    return np.sqrt(variance)


def plot_friction(
    axis_model: AxisModel, log: AxisLog | None = None, *, ax: Any = None
) -> FrictionPlot:
    """Draw the axis' friction curve with its one-sigma band and, given a log, the friction
    the log shows binned by velocity (means with their standard errors).

    Parameters
    ----------
    axis_model : AxisModel
        The identified axis (its :meth:`~smcid.identify.AxisModel.friction_curve`).
    log : AxisLog, optional
        A log of the axis (the identification's or a fresh one).
    ax : matplotlib.axes.Axes, optional
        Where to draw (a new figure when None).

    Returns
    -------
    FrictionPlot
        The figure, the axes, the curve's line, the band and the data's error bars (None
        without a log).
    """
    from matplotlib.figure import Figure

    if ax is None:
        figure = Figure(figsize=(6.5, 4.0), layout="constrained")
        ax = figure.subplots()
    else:
        figure = ax.figure
    binned = None if log is None else binned_friction(axis_model, log)
    curve = axis_model.friction_curve()
    if binned is not None:
        reach = float(np.max(np.abs(binned.velocity)))
    else:
        reach = 1.0 if curve.vs is None else 10.0 * curve.vs
    v = np.concatenate(
        [np.linspace(-reach, -reach * 1e-3, 200), np.linspace(reach * 1e-3, reach, 200)]
    )
    force = curve.force(v)
    half = curve_band(axis_model, v)
    band = ax.fill_between(v, force - half, force + half, color="C0", alpha=0.25, lw=0,
                           label="±1σ")  # fmt: skip
    (line,) = ax.plot(v, force, color="C0", lw=1.2, label=f"{axis_model.friction_family} model")
    data = None
    if binned is not None:
        data = ax.errorbar(
            binned.velocity, binned.force, yerr=binned.stderr, fmt="o", ms=3, color="C1",
            lw=0.8, label="log: k·u − J q'' by velocity",
        )  # fmt: skip
    # The length unit ends the viscous term's unit (N*s/m, V*s/rad, ...).
    length = axis_model.units.get("B", "").rpartition("/")[2]
    force_unit = axis_model.units.get("Fc", "")
    ax.set_xlabel(f"velocity [{length}/s]" if length else "velocity")
    ax.set_ylabel(f"friction force [{force_unit}]" if force_unit else "friction force")
    ax.set_title(f"{axis_model.name}: friction curve", fontsize="medium")
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.axvline(0.0, color="0.6", lw=0.5)
    ax.legend(loc="upper left", fontsize="small")
    return FrictionPlot(figure=figure, ax=ax, curve=line, band=band, data=data)
