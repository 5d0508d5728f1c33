"""What a validation on a described plant runs: reference moves and disturbance sequences.

**Moves** (:func:`plant_moves`): every axis goes out and back on quintic rest-to-rest moves
whose peak velocity and acceleration are the plant's ``qd_max`` and ``qdd_max`` (a quintic over
a distance D in T s peaks at ``1.875 D/T`` and ``5.7735 D/T²``), so the design's rates are
reached in both directions. With a ``range`` the stroke stays inside its middle
``STROKE_SHARE`` (the move is then slower than the rates allow, and said so in its
description); without one it starts at 0.

**Disturbances** F(t) inside each axis' ``[F_min, F_max]``, held over each sample:

* ``worst-case`` (:class:`WorstCaseDisturbance`): F at the end that pushes against the law,
  ``F_min`` while ``s > 0`` and ``F_max`` while ``s <= 0`` (Eq. 15's ``s·(k·phi_f - F)`` is
  closest to zero there), switching with s: the largest margin loss the envelope allows;
* ``random-walk`` (:func:`random_walk_disturbance`): a seeded Gaussian walk folded into the
  range (it reflects at both ends), crossing the range in about ``WALK_CROSSING_S``;
* ``steady-load`` (:func:`steady_load_disturbance`): one constant F per run (a payload, a
  process force, gravity), at a given share of the range: what an axis holds at rest. The
  chattering targets are judged under it: the worst case switches with s itself and the walk
  has content far above the 10 Hz the sign-change count keeps, so an input that rejects either
  moves that fast whatever the law (docs/method.md §10.3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.plant._description import PlantDescription
from smcid.smc_design.plant._trajectory import Trajectory, TrajectorySample, quintic_profile

DISTURBANCES = ("worst-case", "random-walk", "steady-load")
#: A quintic over D in T s peaks at these multiples of D/T (velocity) and D/T² (acceleration).
QUINTIC_PEAK_VELOCITY = 1.875
QUINTIC_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
#: Share of the range a stroke may use (the rest is left on both sides).
STROKE_SHARE = 0.8
#: Rest before the first move and between the two strokes, s.
DWELL_S = (0.1, 0.2)
#: A random walk crosses the range in about this time, s.
WALK_CROSSING_S = 0.1


@dataclass(frozen=True)
class Stroke:
    """One axis' out-and-back move: start (rad, m), distance D and duration T of each stroke."""

    start: float
    distance: float
    duration_s: float

    @property
    def total_s(self) -> float:
        """Dwell, out, dwell, back, s."""
        return DWELL_S[0] + 2.0 * self.duration_s + DWELL_S[1]


def stroke_for(qd_max: float, qdd_max: float, span: float | None) -> Stroke:
    """The stroke reaching ``qd_max`` and ``qdd_max`` (rad/s, rad/s²), inside ``span``.

    The stroke that reaches both peaks lasts ``T = (5.7735/1.875)·qd_max/qdd_max`` over
    ``D = qd_max·T/1.875``; a longer one than ``STROKE_SHARE·span`` is cut to it, with T the
    longer of the two limits' times (rad or m; s).
    """
    duration = QUINTIC_PEAK_ACCELERATION / QUINTIC_PEAK_VELOCITY * qd_max / qdd_max
    distance = qd_max * duration / QUINTIC_PEAK_VELOCITY
    if span is not None and distance > STROKE_SHARE * span:
        distance = STROKE_SHARE * span
        duration = max(
            QUINTIC_PEAK_VELOCITY * distance / qd_max,
            math.sqrt(QUINTIC_PEAK_ACCELERATION * distance / qdd_max),
        )
    return Stroke(0.0, distance, duration)


def plant_moves(plant: PlantDescription) -> Trajectory:
    """Out-and-back moves on every axis at the plant's rates, inside its ranges (module notes).

    Returns
    -------
    Trajectory
        One row per plant axis (in the plant's order), named ``"plant-moves"``.
    """
    strokes = []
    for axis in plant.axes:
        span = None if axis.range is None else axis.range[1] - axis.range[0]
        stroke = stroke_for(axis.qd_max, axis.qdd_max, span)
        start = 0.0 if axis.range is None else axis.range[0] + 0.5 * (1 - STROKE_SHARE) * span
        strokes.append(Stroke(start, stroke.distance, stroke.duration_s))
    duration = max(s.total_s for s in strokes)

    def sampler(t: np.ndarray) -> TrajectorySample:
        rows = [_out_and_back(stroke, t) for stroke in strokes]
        return TrajectorySample(*(np.array([r[i] for r in rows]) for i in range(3)))

    reached = [
        f"{a.name} {s.distance:.3g} {a.length_unit} in {s.duration_s:.3g} s"
        for a, s in zip(plant.axes, strokes, strict=True)
    ]
    description = f"out and back at the plant's rates: {'; '.join(reached)}"
    return Trajectory("plant-moves", duration, description, sampler)


def _out_and_back(stroke: Stroke, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out_start = DWELL_S[0]
    back_start = out_start + stroke.duration_s + DWELL_S[1]
    s1, v1, a1 = quintic_profile(t - out_start, stroke.duration_s)
    s2, v2, a2 = quintic_profile(t - back_start, stroke.duration_s)
    d = stroke.distance
    return stroke.start + d * (s1 - s2), d * (v1 - v2), d * (a1 - a2)


class WorstCaseDisturbance:
    """F at the end of ``[F_min, F_max]`` that pushes against the law: F_min if s > 0, else F_max.

    Parameters
    ----------
    f_min, f_max : sequence of float (n_axes,)
        Each axis' range (force units).
    slopes : sequence of float (n_axes,)
        The switching-line slopes c (1/s) that define s = c·e + ė.
    """

    name = "worst-case"

    def __init__(self, f_min: Sequence[float], f_max: Sequence[float], slopes: Sequence[float]):
        self.f_min, self.f_max = np.asarray(f_min, float), np.asarray(f_max, float)
        self.c = np.asarray(slopes, float)

    def __call__(self, t_s, q, dq, qd, dqd) -> np.ndarray:
        """F (n_batch, n_axes) at the true state."""
        s = self.c * (np.asarray(q) - qd) + (np.asarray(dq) - dqd)
        return np.where(s > 0, self.f_min, self.f_max)


class SequenceDisturbance:
    """A precomputed F, ``values[b, a, n]`` at sample n (``t_s = n·ts_s``)."""

    def __init__(self, values: np.ndarray, ts_s: float, name: str):
        self.values, self.ts_s, self.name = np.asarray(values, float), float(ts_s), name

    def __call__(self, t_s, q, dq, qd, dqd) -> np.ndarray:
        """F (n_batch, n_axes) at sample ``round(t_s / ts_s)``."""
        index = min(round(t_s / self.ts_s), self.values.shape[-1] - 1)
        return self.values[:, :, index]


def tiled(disturbance: Any, times: int) -> Any:
    """``disturbance`` for ``times`` copies of its runs, one after the other (a precomputed
    sequence is repeated; one that looks only at the state serves any number of runs)."""
    if isinstance(disturbance, SequenceDisturbance):
        values = np.tile(disturbance.values, (int(times), 1, 1))
        return SequenceDisturbance(values, disturbance.ts_s, disturbance.name)
    return disturbance


def random_walk_disturbance(
    f_min: Sequence[float],
    f_max: Sequence[float],
    *,
    n_samples: int,
    ts_s: float,
    seeds: Sequence[int],
) -> SequenceDisturbance:
    """Seeded random walks folded into each axis' range, one run per seed (module notes).

    Returns
    -------
    SequenceDisturbance
        Values of shape (len(seeds), n_axes, n_samples); a range of zero width gives its value.
    """
    low, high = np.asarray(f_min, float), np.asarray(f_max, float)
    if low.shape != high.shape or np.any(high < low):
        raise DataError(f"f_min={low.tolist()} and f_max={high.tolist()} must pair up, min <= max")
    span = (high - low)[:, None]
    step = span * math.sqrt(ts_s / WALK_CROSSING_S)
    walks = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        start = rng.uniform(0.0, 1.0, low.size)[:, None] * span
        path = start + np.cumsum(step * rng.standard_normal((low.size, n_samples)), axis=1)
        walks.append(low[:, None] + _fold(path, span))
    return SequenceDisturbance(np.array(walks), ts_s, "random-walk")


def steady_load_disturbance(
    f_min: Sequence[float], f_max: Sequence[float], shares: Sequence[float], *, ts_s: float
) -> SequenceDisturbance:
    """A constant F per run: ``f_min + share·(f_max - f_min)`` on every axis, one run per share.

    Returns
    -------
    SequenceDisturbance
        Values of shape (len(shares), n_axes, 1).
    """
    low, high = np.asarray(f_min, float), np.asarray(f_max, float)
    share = np.asarray(shares, float)
    if share.ndim != 1 or np.any((share < 0) | (share > 1)):
        raise DataError(f"shares={share.tolist()} must be shares in [0, 1], one per run")
    values = low[None, :] + share[:, None] * (high - low)[None, :]
    return SequenceDisturbance(values[:, :, None], ts_s, "steady-load")


def _fold(x: np.ndarray, span: np.ndarray) -> np.ndarray:
    """``x`` reflected into [0, span] (a triangle wave of period 2·span); 0 where span is 0."""
    period = np.where(span > 0, 2.0 * span, 1.0)
    folded = span - np.abs(np.mod(x, period) - span)
    return np.where(span > 0, folded, 0.0)
