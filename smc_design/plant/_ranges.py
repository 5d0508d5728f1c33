"""Joint ranges: the travel of a run against the position limits of each joint.

A real joint has a mechanical range (a SCARA shoulder about ±130–150°, a quill of a few hundred
mm); an experiment or a validation run that leaves it could not be run on the robot. Every
simulated run therefore reports the extremes of each joint against its range
(:class:`TravelReport`), and :func:`require_inside` refuses one that leaves it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError, SimulationError


@dataclass(frozen=True)
class AxisTravel:
    """The extremes one joint reached in a run, and its range (rad, or m on a linear axis).

    Attributes
    ----------
    name : str
        Axis name.
    low, high : float
        Smallest and largest position of the run.
    range_low, range_high : float
        The joint's position limits.
    """

    name: str
    low: float
    high: float
    range_low: float
    range_high: float

    @property
    def inside(self) -> bool:
        """The run stayed within the limits (both included)."""
        return self.range_low <= self.low and self.high <= self.range_high

    @property
    def margin(self) -> float:
        """Smallest distance from the run's extremes to the limits; negative when outside."""
        return min(self.low - self.range_low, self.range_high - self.high)

    @property
    def travel(self) -> float:
        """``high - low``: the span the run used."""
        return self.high - self.low

    @property
    def range_span(self) -> float:
        """``range_high - range_low``: the span the joint allows."""
        return self.range_high - self.range_low

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: the extremes, the range, the margin and whether it stayed inside."""
        return {
            "name": self.name,
            "min": self.low,
            "max": self.high,
            "range": [self.range_low, self.range_high],
            "margin": self.margin,
            "inside": self.inside,
        }

    def describe(self) -> str:
        """One line: ``axis1 [-0.1, 1.9] of [-2.5, 2.5]``."""
        return (
            f"{self.name} [{self.low:.4g}, {self.high:.4g}] of "
            f"[{self.range_low:.4g}, {self.range_high:.4g}]"
        )


@dataclass(frozen=True)
class TravelReport:
    """The travel of every joint of a run against its range.

    Attributes
    ----------
    axes : tuple of AxisTravel
        Each joint's extremes and range.
    """

    axes: tuple[AxisTravel, ...]

    @property
    def inside(self) -> bool:
        """Every joint stayed within its range."""
        return all(axis.inside for axis in self.axes)

    def outside(self) -> tuple[AxisTravel, ...]:
        """The joints that left their range."""
        return tuple(axis for axis in self.axes if not axis.inside)

    def axis(self, name: str) -> AxisTravel:
        """The travel of joint ``name``."""
        for axis in self.axes:
            if axis.name == name:
                return axis
        raise DataError(f"axis {name!r} not in the travel report ({[a.name for a in self.axes]})")

    def to_dict(self) -> dict[str, Any]:
        """``{"inside": bool, "axes": [AxisTravel.to_dict(), ...]}``."""
        return {"inside": self.inside, "axes": [axis.to_dict() for axis in self.axes]}


def check_ranges(ranges: Any, n_axes: int, *, name: str = "joint_range") -> np.ndarray:
    """Validate position limits: an (n_axes, 2) array of finite ``[low, high]`` with low < high.

    Raises
    ------
    DataError
        Wrong shape, a non-finite value, or a limit pair not increasing (names the row).
    """
    try:
        arr = np.array(ranges, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name}={ranges!r} must be {n_axes} pairs [low, high]") from exc
    if arr.shape != (n_axes, 2) or not np.all(np.isfinite(arr)):
        raise DataError(f"{name}={ranges!r} must be {n_axes} pairs [low, high] of finite numbers")
    for row, (low, high) in enumerate(arr):
        if not low < high:
            raise DataError(f"{name}[{row}]=[{float(low)!r}, {float(high)!r}] must have low < high")
    arr.setflags(write=False)
    return arr


def travel_report(q: Any, ranges: Any, names: Sequence[str]) -> TravelReport:
    """The extremes of positions ``q`` (n_axes, n), time on the last axis, against ``ranges``.

    Parameters
    ----------
    q : array_like
        Joint positions, rad (m on a linear axis), shape (n_axes, n) or (n,) for one axis.
    ranges : array_like
        Limits, shape (n_axes, 2), same units.
    names : sequence of str
        Axis names, one per row.

    Returns
    -------
    TravelReport
        Per axis (:class:`AxisTravel`), the lowest and highest position of the run (rad, m)
        with the joint's limits; ``inside`` tells whether every joint stayed in its range.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    limits = check_ranges(ranges, len(names))
    if q.shape[0] != len(names) or q.shape[-1] == 0:
        raise DataError(f"positions of shape {q.shape} do not match {len(names)} axes")
    low, high = q.min(axis=-1), q.max(axis=-1)
    return TravelReport(
        tuple(
            AxisTravel(name, float(low[i]), float(high[i]), float(lim[0]), float(lim[1]))
            for i, (name, lim) in enumerate(zip(names, limits, strict=True))
        )
    )


def require_inside(report: TravelReport, what: str = "the run") -> None:
    """Raise SimulationError naming every joint that left its range (a run no robot could do)."""
    outside = report.outside()
    if outside:
        raise SimulationError(
            f"{what} leaves the joint range: " + "; ".join(a.describe() for a in outside)
        )
