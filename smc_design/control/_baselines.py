"""The two baseline controllers: joint PD and computed torque.

Every controller maps the measured state and the reference at a sample to command voltages::

    u = controller(t_s, q, dq, qd, dqd, ddqd)

with arrays of shape (4,) for one robot or (n_batch, 4) for a batch (axes on the last axis here,
because the batch is the leading axis). Units: q rad / m, dq rad/s / m/s, ddq rad/s² / m/s²,
u V. Errors follow the design convention e = q − q_d.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.plant._scara import ScaraModel


def _gain_vector(value: object, name: str) -> np.ndarray:
    arr = np.array(np.broadcast_to(np.asarray(value, dtype=float), (4,)))
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise DataError(f"{name}={arr.tolist()} must be 4 finite values >= 0")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class PDGains:
    """Joint PD gains u = −kp e − kd ė.

    Attributes
    ----------
    kp : array (4,)
        V/rad (axis 3: V/m).
    kd : array (4,)
        V·s/rad (axis 3: V·s/m).
    note : str
        Where the numbers come from.
    """

    kp: np.ndarray
    kd: np.ndarray
    note: str = ""

    def to_dict(self) -> dict[str, object]:
        """JSON-safe dict."""
        return {"kp": self.kp.tolist(), "kd": self.kd.tolist(), "note": self.note}


def paper_pd_gains(ts_s: float = 1e-3) -> PDGains:
    """The paper's experiment PD gains for axes 1–2 (§4) plus chosen gains for axes 3–4.

    The paper gives Kp1 = 2, Kd1 = 0.25, Kp2 = 2, Kd2 = 0.375 without units. They are read in a
    DSP's units: e in degrees and ė as the per-sample difference of degrees, so kp = Kp·180/π
    V/rad and kd = Kd·(180/π)·Ts V·s/rad. In plain V/rad they would give a position loop far
    below 1 rad/s on this plant (nowhere near the reported 5 mm error); with ė in deg/s the
    derivative loop of axis 2 (k·kd·Ts/J ≈ 2.4) would be unstable at 1 kHz. Axes 3–4 get
    proportional gains placing their closed loops near ζ = 0.8 (ω ≈ 95 and 140 rad/s); the
    plant's own back-EMF damping makes a derivative term unnecessary there.

    Parameters
    ----------
    ts_s : float
        Sample period the per-sample derivative refers to, s (default 1 ms, the paper's).

    Returns
    -------
    PDGains
        ``kp`` (V/rad, V/m on axis 3) and ``kd`` (V·s/rad, V·s/m) of the four axes, with a note
        of where they come from.
    """
    per_deg = 180.0 / math.pi
    kp = np.array([2.0 * per_deg, 2.0 * per_deg, 200.0, 20.0])
    kd = np.array([0.25 * per_deg * ts_s, 0.375 * per_deg * ts_s, 0.0, 0.0])
    return PDGains(
        _gain_vector(kp, "kp"),
        _gain_vector(kd, "kd"),
        "axes 1-2: paper §4 Kp=2, Kd=0.25/0.375 in V/deg and V/(deg per 1 ms sample); "
        "axes 3-4: chosen (V/m, V/rad)",
    )


class PDController:
    """Independent joint PD: u = −kp (q − qd) − kd (dq − dqd), V.

    Parameters
    ----------
    kp : array_like (4,) or scalar
        Proportional gains, V/rad (axis 3: V/m).
    kd : array_like (4,) or scalar
        Derivative gains, V·s/rad (axis 3: V·s/m).
    """

    name = "pd"

    def __init__(self, kp: object, kd: object) -> None:
        self.kp = _gain_vector(kp, "kp")
        self.kd = _gain_vector(kd, "kd")

    @classmethod
    def from_gains(cls, gains: PDGains) -> PDController:
        """A PD controller with the gains of a :class:`PDGains`."""
        return cls(gains.kp, gains.kd)

    def reset(self, n_batch: int | None = None) -> None:
        """PD has no internal state."""

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        """Command voltages, V (shape of ``q``)."""
        return -self.kp * (np.asarray(q) - qd) - self.kd * (np.asarray(dq) - dqd)


class ComputedTorqueController:
    """Computed torque on a nominal model: u = input_for(q, dq, ddqd − kv ė − kp e).

    Parameters
    ----------
    nominal : ScaraModel
        The model the controller believes in (e.g. without the payload it really carries).
    kp : array_like (4,) or scalar
        Position gains, 1/s² (ω² of the error dynamics).
    kv : array_like (4,) or scalar
        Velocity gains, 1/s (2 ζ ω).
    """

    name = "ct"

    def __init__(self, nominal: ScaraModel, *, kp: object, kv: object) -> None:
        self.nominal = nominal
        self.kp = _gain_vector(kp, "kp")
        self.kv = _gain_vector(kv, "kv")

    @classmethod
    def critically_damped(
        cls, nominal: ScaraModel, bandwidth_rad_s: float = 40.0
    ) -> ComputedTorqueController:
        """Error dynamics e'' + 2ω e' + ω² e = 0 on every axis; ω in rad/s."""
        if not np.isfinite(bandwidth_rad_s) or bandwidth_rad_s <= 0.0:
            raise DataError(f"bandwidth_rad_s={bandwidth_rad_s} must be > 0")
        return cls(nominal, kp=bandwidth_rad_s**2, kv=2.0 * bandwidth_rad_s)

    def reset(self, n_batch: int | None = None) -> None:
        """Computed torque has no internal state."""

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        """Command voltages, V (shape of ``q``)."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        ddq_cmd = ddqd - self.kv * (dq - dqd) - self.kp * (q - qd)
        # the model works with time/batch on the last axis; the protocol puts axes last
        return self.nominal.input_for(q.T, dq.T, np.asarray(ddq_cmd).T).T
