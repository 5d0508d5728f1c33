"""A designed axis on a two-mass plant: the law sees the motor encoder, the load may swing.

The plant is :class:`~smcid.identify._twomass_sim.TwoMassAxis` (docs/method.md §12.5: motor and
load coupled by a spring and a damper, the motor's friction curve exact in stick and slip),
advanced over each held sample by :func:`~smcid.identify._twomass_sim.advance_two_mass`. At
every sample t_n the controller reads the motor position, rounded to the encoder step when one
is given, and the backward difference of those readings as its velocity (the default
measurement of :mod:`smcid.smc_design.plant._axes_loop`); its command, saturated at
``u_limit``, is held over [t_n, t_n+1). The run logs both positions, so the load's error is
reported beside the motor's (docs/quiet_law.md "A flexible axis").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError, SimulationError
from smcid.identify._twomass_sim import DEFAULT_SUBSTEPS, TwoMassAxis, advance_two_mass
from smcid.smc_design.control._axis_baselines import make_axis_controller
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.evaluation._metrics import sign_changes_per_s, total_variation_rate
from smcid.smc_design.plant._simulate import Controller
from smcid.smc_design.plant._trajectory import Trajectory

# |q| beyond this (rad, m) means the loop has gone unstable
_MAX_POSITION = 1e4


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
    substeps: int = DEFAULT_SUBSTEPS,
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
    substeps : int
        Substeps of the plant per sample.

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
    t = np.arange(round((move.duration_s + hold_s) / ts) + 1) * ts
    ref = move.sample(t)
    law = make_axis_controller(controller, design) if isinstance(controller, str) else controller
    law.reset(1)
    phi, gamma, fric = plant.kernel(ts / substeps)
    x = np.array([ref.q[0, 0], 0.0, ref.q[0, 0], 0.0])
    qm, ql, u = np.empty(t.size), np.empty(t.size), np.empty(t.size)
    previous = None
    for n, tn in enumerate(t):
        reading = x[0] if encoder_step == 0 else encoder_step * np.round(x[0] / encoder_step)
        velocity = 0.0 if previous is None else (reading - previous) / ts
        previous = reading
        command = law(tn, *(np.array([[v]]) for v in (reading, velocity)),
                      *(np.array([[r[0, n]]]) for r in (ref.q, ref.dq, ref.ddq)))  # fmt: skip
        un = float(np.asarray(command).reshape(-1)[0])
        if u_limit is not None:
            un = min(max(un, -u_limit), u_limit)
        qm[n], ql[n], u[n] = x[0], x[2], un
        advance_two_mass(x, plant.k * un, phi, gamma, fric, substeps)
        if not (np.all(np.isfinite(x)) and abs(x[0]) < _MAX_POSITION):
            raise SimulationError(f"the two-mass loop diverged at t={tn:.4g} s")
    return TwoMassLoopRun(t, qm, ql, ref.q[0], u, ts, float(move.duration_s))
