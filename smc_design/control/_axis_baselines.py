"""PD and computed torque for independent axes, tuned from the identified model.

The baselines of a validation on a described plant
(:mod:`smcid.smc_design.evaluation._axis_validation`)
know what the sliding-mode design knows: each axis' identified J, B and k (from the gains), and
nothing about its disturbance F. Both place the model's error dynamics at the same bandwidth,
``BANDWIDTH_SHARE`` of the sampling rate (1/50: 20 Hz at 1 kHz), a usual rule that keeps a
sampled loop well inside its stability limit:

* ``pd``: ``u = -kp e - kd ė`` with ``J s² + (B + k kd) s + k kp`` at ω, ζ = ``PD_DAMPING``;
* ``ct``: ``u = (J (q̈_d - kv ė - kp e) + B q̇)/k`` (computed torque on the model, not told
  about F), critically damped at ω.

Arrays: (n_axes,) or (n_batch, n_axes), axes last; e = q - q_d in rad (m), u in input units.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.control._smc import SlidingModeController
from smcid.smc_design.design._gains import AxisGains, GainDesign
from smcid.smc_design.plant._simulate import Controller

#: Closed-loop bandwidth of both baselines as a share of the sampling rate.
BANDWIDTH_SHARE = 1.0 / 50.0
#: Damping ratio of the PD loop on the model.
PD_DAMPING = 0.7
#: Every controller a validation on a described plant accepts.
AXIS_CONTROLLER_NAMES = ("smc", "smc-deadzone", "smc-plain", "pd", "ct")


def model_values(axis: AxisGains) -> tuple[float, float, float]:
    """(J, B, k) the baselines are tuned on: the identified values the gains carry, else the
    middle of their J/B box."""
    if axis.identified is not None:
        return axis.identified.J, axis.identified.B, axis.k
    (j_lo, j_hi), (b_lo, b_hi) = axis.J_range, axis.B_range
    if not all(math.isfinite(v) for v in (j_lo, j_hi, b_lo, b_hi)):
        raise DataError(f"{axis.name}: the gains carry neither identified J, B nor their box")
    return 0.5 * (j_lo + j_hi), 0.5 * (b_lo + b_hi), axis.k


class ModelPD:
    """Independent PD ``u = -kp (q - q_d) - kd (q' - q_d')`` per axis.

    Parameters
    ----------
    kp, kd : array_like (n_axes,)
        Input units per rad (m) and per rad/s (m/s), >= 0.
    """

    name = "pd"

    def __init__(self, kp: Any, kd: Any) -> None:
        self.kp, self.kd = np.array(kp, dtype=float), np.array(kd, dtype=float)
        if not (np.all(self.kp >= 0) and np.all(self.kd >= 0)):
            raise DataError(f"kp={self.kp.tolist()}, kd={self.kd.tolist()} must be >= 0")

    @classmethod
    def for_gains(cls, gains: GainDesign) -> ModelPD:
        """Each axis' model loop at ``BANDWIDTH_SHARE / ts_s``, damping ``PD_DAMPING``."""
        kp, kd = [], []
        for axis in gains.axes:
            J, B, k = model_values(axis)
            omega = 2.0 * math.pi * BANDWIDTH_SHARE / axis.ts_s
            kp.append(J * omega**2 / k)
            kd.append(max(2.0 * PD_DAMPING * omega * J - B, 0.0) / k)
        return cls(kp, kd)

    def reset(self, n_batch: int | None = None) -> None:
        """PD has no internal state."""

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        """Inputs, shape of ``q``."""
        return -self.kp * (np.asarray(q) - qd) - self.kd * (np.asarray(dq) - dqd)


class ModelComputedTorque:
    """Computed torque on the model, ``u = (J (q̈_d - kv ė - kp e) + B q')/k`` per axis.

    Parameters
    ----------
    J, B, k : array_like (n_axes,)
        The model of each axis (its units).
    omega_rad_s : array_like (n_axes,)
        Error-dynamics bandwidth, rad/s (critically damped: kp = ω², kv = 2ω).
    """

    name = "ct"

    def __init__(self, J: Any, B: Any, k: Any, omega_rad_s: Any) -> None:
        self.J, self.B, self.k = (np.array(x, dtype=float) for x in (J, B, k))
        omega = np.array(omega_rad_s, dtype=float)
        self.kp, self.kv = omega**2, 2.0 * omega

    @classmethod
    def for_gains(cls, gains: GainDesign) -> ModelComputedTorque:
        """Each axis' model, error dynamics at ``BANDWIDTH_SHARE / ts_s``."""
        values = np.array([model_values(a) for a in gains.axes])
        omega = [2.0 * math.pi * BANDWIDTH_SHARE / a.ts_s for a in gains.axes]
        return cls(values[:, 0], values[:, 1], values[:, 2], omega)

    def reset(self, n_batch: int | None = None) -> None:
        """Computed torque has no internal state."""

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        """Inputs, shape of ``q``."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        acceleration = ddqd - self.kv * (dq - dqd) - self.kp * (q - qd)
        return (self.J * acceleration + self.B * dq) / self.k


def make_axis_controller(name: str, gains: GainDesign) -> Controller:
    """A fresh controller ``name`` (one of :data:`AXIS_CONTROLLER_NAMES`) for ``gains``' axes.

    Parameters
    ----------
    name : str
        ``"smc"``, ``"smc-deadzone"``, ``"smc-plain"`` (sliding mode), ``"pd"`` or ``"ct"``
        (computed torque), the last two from the gains' model values.
    gains : GainDesign
        The designed gains of the axes.

    Returns
    -------
    Controller
        A new controller, not shared with any other call.

    Raises
    ------
    DataError
        Unknown name (the valid names are listed).
    """
    if name not in AXIS_CONTROLLER_NAMES:
        raise DataError(f"controller={name!r} must be one of {', '.join(AXIS_CONTROLLER_NAMES)}")
    if name == "pd":
        return ModelPD.for_gains(gains)
    if name == "ct":
        return ModelComputedTorque.for_gains(gains)
    return SlidingModeController(gains, variant=name)
