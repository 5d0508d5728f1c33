"""The disturbance envelope from a measured log (``smcid design --disturbance-log LOG.csv``;
docs/method.md §8.11).

A closed-loop log of the axis doing its work (drive input u and position q) holds the
disturbance of Eq. 6 in it: with the identified model ``J q'' + B q' + F = k u``,

    F(t) = k·u(t) - J·q''(t) - B·q'(t)

is everything the model leaves out (friction, load, gravity, coupling). q'' and q' are not
differentiated a second way here: they are IDIM's filtered columns
(:func:`smcid.identify._idim.filtered_columns`: the zero-phase low-pass, central differences and the
parallel filter, with k·u through the same parallel filter), so F is the inverse model's
residual with friction and offset left in, at IDIM's rows.

The bounds the design uses, per axis:

1. **nominal**: ``[min F, max F]`` at the identified J, B;
2. **J/B uncertainty**: F is linear in (J, B), so over the ±``sigma`` box it moves by
   ``sigma·(σ_J·|q''| + σ_B·|q'|)`` per row; the range of ``F ∓ that`` is the box range;
3. **margin**: ``margin`` times the box range's span on both sides (10 % by default, as the
   built-in envelope's tracking-error allowance: a judgement, not a bound).

**Plausibility.** F is what the drive works against besides the modelled inertia and damping,
so it stays of the order of the drive's own force: a range more than :data:`MAX_FORCE_RATIO`
times the largest force the log shows the drive applying (``k·|u|``) means that the log does not
fit the model (input and output swapped, another axis' log, a velocity read as a position, a
wrong unit), and is refused rather than designed for.

The log also gives the rates the design must cover (the largest ``|q'|`` and ``|q''|`` of the rows)
and, for a position log, the range the axis travelled. Nothing tells where the axis rests, so
the at-rest part is the whole range (:mod:`smcid.smc_design.plant._description`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._idim import filtered_columns
from smcid.identify._logs import AxisLog
from smcid.identify._model import AxisModel, IdentifiedModel
from smcid.smc_design.plant._description import PlantAxis, PlantDescription

#: Default margin on both sides, as a share of the widened range's span.
DEFAULT_MARGIN = 0.1
#: Largest |F| accepted, as a multiple of the largest drive force the log shows (k |u|): the
#: disturbances of the built-in SCARA's work logs stay below 1.5 times it.
MAX_FORCE_RATIO = 3.0


@dataclass(frozen=True, eq=False)
class DisturbanceEstimate:
    """F(t) of one axis estimated from a log, and the bounds taken from it.

    Attributes
    ----------
    name : str
        Axis name.
    linear : bool
        A linear axis (m) or a rotary one (rad).
    t_s : numpy.ndarray
        Row times from the log's start, s.
    F : numpy.ndarray
        F at the rows at the identified J, B (units of k·u).
    F_low, F_high : numpy.ndarray
        F at the rows over the J/B box (low and high end).
    F_min_nominal, F_max_nominal : float
        Range of ``F``.
    widening : (float, float)
        How far the J/B box moved the range down and up (>= 0 each).
    margin : float
        The margin as a share of the box range's span.
    F_min, F_max : float
        The bounds: the box range widened by the margin.
    qd_max, qdd_max : float
        Largest ``|q'|`` (rad/s, m/s) and ``|q''|`` (rad/s², m/s²) at the rows.
    position_range : (float, float) or None
        Smallest and largest position of a position log (rad, m).
    sigma : float
        Half-width of the J/B box in standard errors.
    cutoff_hz : float
        Butterworth cut-off of the filtered columns, Hz.
    force_unit : str or None
        Unit of F (the model's force unit).
    """

    name: str
    linear: bool
    t_s: np.ndarray = field(repr=False)
    F: np.ndarray = field(repr=False)
    F_low: np.ndarray = field(repr=False)
    F_high: np.ndarray = field(repr=False)
    F_min_nominal: float
    F_max_nominal: float
    widening: tuple[float, float]
    margin: float
    F_min: float
    F_max: float
    qd_max: float
    qdd_max: float
    position_range: tuple[float, float] | None
    sigma: float
    cutoff_hz: float
    force_unit: str | None

    def plant_axis(self) -> PlantAxis:
        """The plant description of this axis: the bounds, the rates and the travelled range."""
        return PlantAxis(
            name=self.name,
            linear=self.linear,
            F_min=self.F_min,
            F_max=self.F_max,
            qd_max=self.qd_max,
            qdd_max=self.qdd_max,
            range=self.position_range,
            force_unit=self.force_unit,
        )

    def to_dict(self) -> dict[str, Any]:
        """Summary figures (no series), JSON-safe."""
        return {
            "name": self.name,
            "F_min_nominal": float(self.F_min_nominal),
            "F_max_nominal": float(self.F_max_nominal),
            "uncertainty_widening": [float(v) for v in self.widening],
            "margin": float(self.margin),
            "F_min": float(self.F_min),
            "F_max": float(self.F_max),
            "qd_max": float(self.qd_max),
            "qdd_max": float(self.qdd_max),
            "position_range": None
            if self.position_range is None
            else [float(v) for v in self.position_range],
            "sigma": float(self.sigma),
            "cutoff_hz": float(self.cutoff_hz),
            "n_rows": int(self.F.size),
            "force_unit": self.force_unit,
        }


def estimate_disturbance(
    log: AxisLog,
    axis: AxisModel,
    *,
    sigma: float = 3.0,
    margin: float = DEFAULT_MARGIN,
    cutoff_hz: float | None = None,
) -> DisturbanceEstimate:
    """F(t) of ``log`` with the model ``axis``, and its bounds (module notes).

    Parameters
    ----------
    log : AxisLog
        A log of the axis doing its work: drive input u (the model's input unit) and position
        (rad, m) or velocity.
    axis : AxisModel
        The identified axis: k, J, B and their standard errors (None counts as 0).
    sigma : float
        Half-width of the J/B box in standard errors (the design's).
    margin : float
        Margin on both sides as a share of the box range's span (>= 0).
    cutoff_hz : float, optional
        Butterworth cut-off on the output, Hz (default IDIM's, fs/10); at least 5x the
        closed-loop bandwidth.

    Returns
    -------
    DisturbanceEstimate
        F(t) of the log (units of k·u) with its nominal bounds, the widening for the J/B box and
        the margin, the resulting ``F_min``, ``F_max``, and the log's rates (``qd_max``,
        ``qdd_max``) and position range.

    Raises
    ------
    DataError
        Bad options, a log whose axis kind differs from the model's, or a log too short.
    """
    for key, value in (("sigma", sigma), ("margin", margin)):
        if not (np.isfinite(value) and value >= 0):
            raise DataError(f"{key}={value} must be a finite number >= 0")
    _check_kind(log, axis)
    columns = filtered_columns(log, k=axis.k, cutoff_hz=cutoff_hz, input_timing=axis.input_timing)
    acc, vel = columns.acceleration, columns.velocity
    F = columns.force - axis.J * acc - axis.B * vel
    _check_plausible(axis, F, columns.force, acc, vel)
    spread = sigma * ((axis.J_stderr or 0.0) * np.abs(acc) + (axis.B_stderr or 0.0) * np.abs(vel))
    low, high = F - spread, F + spread
    box_lo, box_hi = float(low.min()), float(high.max())
    allowance = margin * (box_hi - box_lo)
    position = None
    if log.output_kind == "position":
        position = (float(np.min(log.y)), float(np.max(log.y)))
        if position[1] <= position[0]:
            position = None
    return DisturbanceEstimate(
        name=axis.name,
        linear=log.linear,
        t_s=columns.t_s,
        F=F,
        F_low=low,
        F_high=high,
        F_min_nominal=float(F.min()),
        F_max_nominal=float(F.max()),
        widening=(float(F.min()) - box_lo, box_hi - float(F.max())),
        margin=float(margin),
        F_min=box_lo - allowance,
        F_max=box_hi + allowance,
        qd_max=_positive_peak(vel, "velocity", axis.name),
        qdd_max=_positive_peak(acc, "acceleration", axis.name),
        position_range=position,
        sigma=float(sigma),
        cutoff_hz=columns.cutoff_hz,
        force_unit=axis.units.get("Fc") or None,
    )


def disturbance_plant(
    logs: Sequence[AxisLog],
    model: IdentifiedModel,
    *,
    sigma: float = 3.0,
    margin: float = DEFAULT_MARGIN,
    cutoff_hz: float | None = None,
    source: str = "the log",
) -> tuple[PlantDescription, tuple[DisturbanceEstimate, ...]]:
    """The plant description of every logged axis (matched to the model by name).

    Parameters
    ----------
    logs : sequence of AxisLog
        Logs of the axes doing their work (see :func:`estimate_disturbance`).
    model : IdentifiedModel
        The identified model; it needs an axis of each log's name.
    sigma : float
        Half-width of the J/B box in standard errors.
    margin : float
        Margin on both sides of each bound, as a share of its span (>= 0).
    cutoff_hz : float, optional
        Butterworth cut-off on the output, Hz (default IDIM's, fs/10).
    source : str
        Name of the logs in messages.

    Returns
    -------
    plant : PlantDescription
        One plant axis per log, in the order of ``logs``: the F bounds of the log (widened
        for the model's J/B box and the margin), its largest rates and the range it
        travelled.
    estimates : tuple of DisturbanceEstimate
        The estimated F(t) of each axis with the bounds taken from it.

    Raises
    ------
    DataError
        A logged axis the model does not have (names it and the model's axes).
    """
    estimates = []
    for log in logs:
        if log.name not in model.names:
            raise DataError(
                f"{source}: axis {log.name!r} is not in the model (model axes: "
                f"{', '.join(model.names)}); name the log's axes with --axis"
            )
        estimates.append(
            estimate_disturbance(
                log, model.axis(log.name), sigma=sigma, margin=margin, cutoff_hz=cutoff_hz
            )
        )
    plant = PlantDescription(tuple(e.plant_axis() for e in estimates))
    return plant, tuple(estimates)


def _check_plausible(
    axis: AxisModel, F: np.ndarray, force: np.ndarray, acc: np.ndarray, vel: np.ndarray
) -> None:
    """DataError when F reaches beyond :data:`MAX_FORCE_RATIO` times the drive's largest
    logged force (module notes), naming the figures and the likely causes."""
    drive = float(np.max(np.abs(force)))
    peak = float(np.max(np.abs(F)))
    if peak <= MAX_FORCE_RATIO * drive:
        return
    inertial = float(np.max(np.abs(axis.J * acc + axis.B * vel)))
    unit = axis.units.get("Fc") or "force units"
    raise DataError(
        f"axis {axis.name!r}: the disturbance F = k u - J q'' - B q' reaches {peak:.4g} {unit}, "
        f"{peak / drive if drive > 0 else float('inf'):.3g} times the largest drive force the "
        f"log shows (k |u| = {drive:.4g}; the model's J q'' + B q' reaches {inertial:.4g}): the "
        f"log does not fit the model (input and output swapped, another axis' log, a velocity "
        f"read as a position, or a wrong unit?)"
    )


def _check_kind(log: AxisLog, axis: AxisModel) -> None:
    """DataError when the log's axis is linear and the model's rotary, or the other way."""
    b_unit = axis.units.get("B", "")
    model_length = b_unit.rsplit("/", 1)[-1] if "/" in b_unit else None
    log_length = "m" if log.linear else "rad"
    if model_length in ("m", "rad") and model_length != log_length:
        raise DataError(
            f"axis {axis.name!r}: the log is in {log_length} but the model's B is "
            f"{b_unit!r} (per {model_length}); give the log's --output-unit"
        )


def _positive_peak(values: np.ndarray, what: str, name: str) -> float:
    peak = float(np.max(np.abs(values)))
    if not peak > 0:
        raise DataError(f"axis {name!r}: the log's {what} is 0 throughout; log the axis moving")
    return peak
