"""A law on some axes of the robot while a PD holds the others (the paper's §4 experiment).

The experiment drove axes 1 and 2 under sliding-mode control and held axes 3 and 4. A design
of some axes (gains naming a subset of ``axis1`` .. ``axis4``) runs on the robot through
:class:`HeldAxesController`: the designed axes get the law, the others
:func:`~smcid.smc_design.control._baselines.paper_pd_gains` about their reference (the trajectory
holds them at its start, :func:`smcid.smc_design.plant._trajectory.hold_axes`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from smcid.smc_design.control._baselines import PDController, paper_pd_gains
from smcid.smc_design.plant._simulate import Controller


class HeldAxesController:
    """``law`` on the robot axes ``active`` (indices), a PD hold on the rest.

    Parameters
    ----------
    law : Controller
        Works on arrays of ``len(active)`` axes (last dimension).
    active : sequence of int
        The robot axes the law drives, in the law's axis order.
    hold : PDController, optional
        The hold of the other axes (default: the paper's PD gains).

    Notes
    -----
    Implements the controller protocol on the robot's 4 axes: arrays of shape (4,) or
    (n_batch, 4), u in V.
    """

    def __init__(
        self, law: Controller, active: Sequence[int], hold: PDController | None = None
    ) -> None:
        self.law = law
        self.active = np.array(active, dtype=int)
        self.hold = PDController.from_gains(paper_pd_gains()) if hold is None else hold

    def reset(self, n_batch: int | None = None) -> None:
        """Reset the law and the hold."""
        self.law.reset(n_batch)
        self.hold.reset(n_batch)

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        """Inputs, V: the hold's on every axis, the law's on the active ones."""
        u = np.array(self.hold(t_s, q, dq, qd, dqd, ddqd), dtype=float)
        picked = [np.asarray(x)[..., self.active] for x in (q, dq, qd, dqd, ddqd)]
        u[..., self.active] = self.law(t_s, *picked)
        return u
