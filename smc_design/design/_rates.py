"""A move against the rates a design's sampled-data band was computed for (docs/method.md §9.12).

The band of ``|s|`` that one sample of switching leaves, and the boundary layer's width, grow
with ``|dq_d|``, ``|ddq_d|`` and ``|e|`` (the feed-forward relays' jumps and the saturations'
slopes scale with them). A design records the largest values it was sized for
(:class:`BandRates`, gains.json ``"band_rates"``); a move that exceeds any of them on any axis
runs the gains outside what their discrete existence condition was shown for.
:func:`rate_exceedances` finds those, with a message naming the axis, the rate, the value and
the limit; :func:`trajectory_exceedances` those of the built-in robot's moves, named or read
from a CSV file.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import GainDesign

#: Relative slack of the comparison: a move read from a file is differentiated numerically, so
#: its rates differ from the same move's exact ones by a fraction of a percent.
TOLERANCE = 0.01
#: (gains.json key, symbol, unit suffix of the axis' position unit) of every recorded rate.
RATES = (("dqd_max", "|dq_d|", "/s"), ("ddqd_max", "|ddq_d|", "/s^2"), ("e_max", "|e|", ""))


@dataclass(frozen=True)
class RateExceedance:
    """One rate of one axis above the value the band was computed for.

    Attributes
    ----------
    axis : str
        Axis name.
    rate : str
        ``"dqd_max"``, ``"ddqd_max"`` or ``"e_max"``.
    value, limit : float
        The move's (or the run's) value and the recorded one, in ``unit``.
    source : str
        The trajectory (or run) the value comes from.
    unit : str
        Unit of value and limit ("" when the axis' unit is not known).
    """

    axis: str
    rate: str
    value: float
    limit: float
    source: str
    unit: str = ""

    @property
    def message(self) -> str:
        """One line naming the axis, the rate, the value, the limit and the factor."""
        symbol = dict((key, sym) for key, sym, _ in RATES)[self.rate]
        unit = f" {self.unit}" if self.unit else ""
        factor = self.value / self.limit if self.limit > 0 else float("inf")
        return (
            f"{self.axis}: {symbol} reaches {self.value:.4g}{unit} on {self.source}, above the "
            f"{self.limit:.4g}{unit} the sampled-data band was computed for ({factor:.2f}x)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict with the message."""
        return {
            "axis": self.axis,
            "rate": self.rate,
            "value": float(self.value),
            "limit": float(self.limit),
            "source": self.source,
            "message": self.message,
        }


def trajectory_rates(
    trajectory: Any, n_axes: int | None, *, ts_s: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """Largest ``|dq_d|`` and ``|ddq_d|`` per axis of a move, sampled every ``ts_s`` s over its
    duration.

    The grid is the one the disturbance envelope samples a move on, so a design move replayed
    on its own gains meets its record exactly. ``n_axes``: the axes the move must have (None:
    any).
    """
    t = np.arange(0.0, float(trajectory.duration_s) + 0.5 * ts_s, ts_s)
    sample = trajectory.sample(t)
    dq, ddq = np.asarray(sample.dq, dtype=float), np.asarray(sample.ddq, dtype=float)
    if n_axes is not None and dq.shape[0] != n_axes:
        raise DataError(f"the trajectory has {dq.shape[0]} axes; the gains have {n_axes}")
    return np.max(np.abs(dq), axis=-1), np.max(np.abs(ddq), axis=-1)


def rate_exceedances(
    gains: GainDesign,
    trajectory: Any,
    *,
    position_units: Sequence[str] = (),
    max_error: Sequence[float] | None = None,
    source: str | None = None,
    rows: Sequence[int] | None = None,
) -> tuple[RateExceedance, ...]:
    """Every recorded rate that ``trajectory`` (or a run's ``max_error``) exceeds, per axis.

    Parameters
    ----------
    gains : GainDesign
        The design; axes without recorded rates (older files) are not checked.
    trajectory : Trajectory or None
        The move to replay; None checks ``max_error`` alone.
    position_units : sequence of str
        Position unit per axis ("rad", "m") for the messages; empty for none.
    max_error : sequence of float, optional
        Largest ``|e|`` per axis of a closed-loop run (rad or m), checked against ``e_max``.
    source : str, optional
        What the values come from, for the messages (default: the trajectory's name).
    rows : sequence of int, optional
        Per gains axis, its row of the move, of ``max_error`` and of ``position_units`` (gains
        of some axes of a robot); default one row per gains axis, in order.

    Returns
    -------
    tuple of RateExceedance
        In axis order, speed before acceleration before error.
    """
    n = len(gains.axes)
    index = list(range(n)) if rows is None else [int(r) for r in rows]
    if len(index) != n:
        raise DataError(f"rows={index} must name one row per gains axis ({n})")
    values: dict[str, np.ndarray] = {}
    if trajectory is not None:
        values["dqd_max"], values["ddqd_max"] = trajectory_rates(
            trajectory, n if rows is None else None, ts_s=min(a.ts_s for a in gains.axes)
        )
    if max_error is not None:
        values["e_max"] = np.asarray(max_error, dtype=float)
    name = source or str(getattr(trajectory, "name", "the move"))
    units = list(position_units) or [""] * (max(index) + 1)
    found = []
    for i, axis in zip(index, gains.axes, strict=True):
        recorded = axis.band_rates
        if recorded is None:
            continue
        for key, _, suffix in RATES:
            if key not in values:
                continue
            value, limit = float(values[key][i]), float(getattr(recorded, key))
            if value > limit * (1.0 + TOLERANCE):
                unit = f"{units[i]}{suffix}" if units[i] else ""
                found.append(RateExceedance(axis.name, key, value, limit, name, unit))
    return tuple(found)


def trajectory_exceedances(
    gains: GainDesign, trajectories: Sequence[str], *, params: Any = None
) -> tuple[RateExceedance, ...]:
    """Every recorded rate that the built-in robot's moves exceed (:func:`rate_exceedances`).

    Parameters
    ----------
    gains : GainDesign
        The design replayed.
    trajectories : sequence of str
        ``paper-sim``, ``paper-exp`` or CSV files (``time_s,q1..q4``), each loaded on the robot.
    params : ScaraParams, optional
        The robot (default: :func:`~smcid.smc_design.plant.load_scara_params`).

    Returns
    -------
    tuple of RateExceedance
        Move by move, in axis order; the messages carry the robot's position units (axis 3 in
        m, the others in rad) when the gains are of its four axes.
    """
    if not trajectories:
        return ()
    from smcid.smc_design.plant._params import POSITION_UNITS, load_scara_params
    from smcid.smc_design.plant._trajectory import load_trajectory

    robot = load_scara_params() if params is None else params
    moves = [load_trajectory(name, robot) for name in trajectories]
    units = POSITION_UNITS if len(gains.axes) == len(POSITION_UNITS) else ()
    return tuple(f for move in moves for f in rate_exceedances(gains, move, position_units=units))
