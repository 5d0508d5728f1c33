"""Many validation cases in one simulated batch: several controllers and disturbances, each on
its own rows.

A sampled loop pays its per-sample cost (reading, drive, integration, checks) once per batch;
running every controller under every disturbance as rows of one batch instead of one batch per
pair divides that cost by the number of pairs. :class:`StackedController` and
:class:`StackedDisturbance` give each part the rows it owns and assemble the outputs; each
part sees arrays of its own rows only, so its state (a hierarchy latch, a load estimate, an
observer) is its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


class StackedController:
    """Controllers on disjoint rows of one batch: ``parts`` of (controller, row indices)."""

    def __init__(self, parts: Sequence[tuple[Any, np.ndarray]]) -> None:
        self.parts = [(controller, np.asarray(rows, dtype=int)) for controller, rows in parts]

    def reset(self, n_batch: int | None = None) -> None:
        """Reset every part for its own number of rows."""
        for controller, rows in self.parts:
            controller.reset(rows.size)

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        """Inputs (n_batch, n_axes), each part's on its rows."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        out = np.empty_like(q)
        for controller, rows in self.parts:
            out[rows] = controller(t_s, q[rows], dq[rows], qd, dqd, ddqd)
        return out


class StackedDisturbance:
    """Disturbances on disjoint rows of one batch: ``parts`` of (disturbance, row indices)."""

    def __init__(self, parts: Sequence[tuple[Any, np.ndarray]]) -> None:
        self.parts = [(disturbance, np.asarray(rows, dtype=int)) for disturbance, rows in parts]

    def __call__(self, t_s, q, dq, qd, dqd) -> np.ndarray:
        """F (n_batch, n_axes), each part's on its rows."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        out = np.empty_like(q)
        for disturbance, rows in self.parts:
            out[rows] = disturbance(t_s, q[rows], dq[rows], qd, dqd)
        return out
