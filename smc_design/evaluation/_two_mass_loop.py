"""A designed axis on a two-mass plant: the law sees the motor encoder, the load may swing.

The plant is :class:`~smcid.identify._twomass_sim.TwoMassAxis` (docs/method.md §12.5: motor and
load coupled by a spring and a damper, the motor's friction curve exact in stick and slip), run
by the axes loop (:func:`~smcid.smc_design.plant._axes_loop.simulate_axes`, the simulator of
``validate --plant``). At every sample t_n the controller reads the motor position, rounded to
the encoder step when one is given, and the backward difference of those readings as its
velocity (the true motor velocity without an encoder); its command, saturated at ``u_limit``,
is held over [t_n, t_n+1). The run logs both positions, so the load's error is reported beside
the motor's (docs/quiet_law.md "A flexible axis").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._twomass_sim import TwoMassAxis
from smcid.smc_design.control._axis_baselines import make_axis_controller
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.evaluation._metrics import sign_changes_per_s, total_variation_rate
from smcid.smc_design.plant._axes_loop import simulate_axes
from smcid.smc_design.plant._simulate import Controller
from smcid.smc_design.plant._trajectory import Trajectory


@dataclass(frozen=True, eq=False)
class TwoMassLoopRun:
    """One closed-loop run on a two-mass plant; every series has shape (n,).

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample times, s.
    qm, ql : numpy.ndarray
        True motor and load positions at the samples, rad (m).
    qd : numpy.ndarray
        The reference at the samples.
    u : numpy.ndarray
        The commands held from each sample to the next (after saturation), input units.
    ts_s : float
        Sample period, s.
    hold_from_s : float
        Where the move ends and the hold at rest begins, s.
    """

    t_s: np.ndarray
    qm: np.ndarray
    ql: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    ts_s: float
    hold_from_s: float

    @property
    def _hold(self) -> slice:
        return slice(int(np.searchsorted(self.t_s, self.hold_from_s)), None)

    def error_rms(self, side: str = "motor", *, hold: bool = False) -> float:
        """RMS of ``q − q_d`` of the ``"motor"`` or the ``"load"``, over the run or the hold."""
        q = {"motor": self.qm, "load": self.ql}[side]
        window = self._hold if hold else slice(None)
        return float(np.sqrt(np.mean((q[window] - self.qd[window]) ** 2)))

    def swing_rms(self) -> float:
        """RMS over the hold of the load's deflection from the motor about its mean, rad (m):
        the load's oscillation on the spring."""
        deflection = (self.ql - self.qm)[self._hold]
        return float(np.sqrt(np.mean((deflection - deflection.mean()) ** 2)))

    def sign_changes_per_s(self) -> float:
        """Sign changes of the command per second over the hold (docs/method.md §10.3)."""
        return float(sign_changes_per_s(self.u[self._hold], self.ts_s)[0])

    def tv_rate(self) -> float:
        """Total variation rate of the command over the hold, input units per s."""
        return float(total_variation_rate(self.u[self._hold], self.ts_s)[0])


def simulate_two_mass_loop(
    design: GainDesign,
    plant: TwoMassAxis,
    move: Trajectory,
    *,
    controller: str | Controller = "smc",
    encoder_step: float = 0.0,
    u_limit: float | None = None,
    hold_s: float = 1.0,
    ts_s: float | None = None,
) -> TwoMassLoopRun:
    """Run the one-axis ``design``'s ``controller`` on ``plant`` along ``move`` (module notes).

    Parameters
    ----------
    design : GainDesign
        Gains of one axis.
    plant : TwoMassAxis
        The true two-mass axis (its ``k`` the drive gain).
    move : Trajectory
        A one-axis reference, starting at rest; the run starts on it.
    controller : str or Controller
        A controller name of :func:`~smcid.smc_design.control._axis_baselines.make_axis_controller`
        (a fresh one for ``design``), or a controller.
    encoder_step : float
        The motor encoder's step, rad (m); 0 for the true motor position.
    u_limit : float or None
        Input saturation, input units.
    hold_s : float
        Time at rest after the move, s (> 0).
    ts_s : float or None
        Sample period, s (default: the design's).

    Returns
    -------
    TwoMassLoopRun
        Positions, reference and commands at the samples.

    Raises
    ------
    DataError
        Not one axis, or an option out of range.
    SimulationError
        The loop diverged (names the time).
    """
    if len(design.axes) != 1 or np.size(move.start) != 1:
        raise DataError("a two-mass run takes a design and a move of one axis")
    if not (encoder_step >= 0 and math.isfinite(encoder_step)):
        raise DataError(f"encoder_step={encoder_step} must be a finite number >= 0")
    if not (hold_s > 0 and math.isfinite(hold_s)):
        raise DataError(f"hold_s={hold_s} must be a finite number > 0")
    ts = design.axes[0].ts_s if ts_s is None else float(ts_s)
    law = make_axis_controller(controller, design) if isinstance(controller, str) else controller
    run = simulate_axes(
        [[plant]],
        law,
        move,
        names=design.names,
        ts_s=ts,
        t_end_s=move.duration_s + hold_s,
        u_limit=[u_limit],
        quantization=[encoder_step or None],
    ).run(0)
    assert run.q_load is not None  # a two-mass axis logs its load
    return TwoMassLoopRun(
        run.t_s, run.q[0], run.q_load[0], run.qd[0], run.u[0], ts, float(move.duration_s)
    )
