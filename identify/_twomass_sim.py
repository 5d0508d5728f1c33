"""Simulation of a two-mass axis: motor and load positions under a held drive force (ZOH).

The axis is the physical form of :mod:`smcid.identify._twomass` with the motor's friction a
general :class:`~smcid.identify.FrictionCurve` (its viscous slopes are B_motor)::

    J_motor qm'' + F(qm') + K (qm - ql) + c (qm' - ql') = k u
    J_load  ql'' + B_load ql' = K (qm - ql) + c (qm' - ql')

Integration (docs/method.md §12.5): each sample is split into ``substeps`` equal substeps. Over
a substep the linear part (inertias, spring, dampers, the viscous slope of the motion's
direction) is integrated exactly by its matrix exponential, with the rest of the motor's
friction, ``sign(qm') (Fc + (Fs - Fc) exp(-|qm'/vs|^delta))``, held at its value at the start
of the substep. A stuck motor (qm' = 0) stays exactly at rest, the load swinging on the spring,
while the drive force less the coupling force stays inside the friction's holding range; a
motor velocity that changes sign inside a substep ends it at rest when the force cannot break
it away. This is the stick-slip design of :mod:`smcid.identify._stickslip` (exact at rest, the
holding range tested on the net force) with the event located to within a substep instead of
exactly: friction's timing is off by O(Ts/substeps). Without friction the run is exact (ZOH) at
every substep, and so at the samples.

:func:`simulate_two_mass` runs a batch of seeds, open loop or under a PD position loop on the
motor encoder (quantized, with white noise), as a drive runs it; :func:`advance_two_mass`
moves one axis over one held sample, the step a user's sampled controller calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from scipy import linalg

from smcid._common.errors import DataError

from ._friction import FrictionCurve
from ._twomass import TwoMassParameters

#: Substeps per sample (friction's timing error is O(Ts / substeps)).
DEFAULT_SUBSTEPS = 20
# The friction vector's layout (see TwoMassAxis.kernel).
_FC_POS, _FC_NEG, _FS_POS, _FS_NEG, _OFFSET, _VS, _DELTA, _K, _C = range(9)


@dataclass(frozen=True)
class TwoMassAxis:
    """A two-mass axis with friction on the motor side (see the module notes).

    Attributes
    ----------
    J_motor, J_load : float
        Inertias, kg·m² (kg on a linear axis), > 0.
    stiffness : float
        Coupling stiffness K, N·m/rad (N/m), > 0.
    coupling_damping : float
        Coupling damping c, N·m·s/rad (N·s/m), >= 0.
    friction : FrictionCurve
        The motor's friction against its velocity (viscous slopes = B_motor, Coulomb, Stribeck,
        offset), N·m (N).
    B_load : float
        Viscous damping of the load, N·m·s/rad (N·s/m), >= 0.
    k : float
        Drive gain, force per input unit.
    """

    J_motor: float
    J_load: float
    stiffness: float
    coupling_damping: float
    friction: FrictionCurve
    B_load: float = 0.0
    k: float = 1.0

    def __post_init__(self) -> None:
        for name in ("J_motor", "J_load", "stiffness", "coupling_damping", "B_load"):
            value = getattr(self, name)
            positive = name in ("J_motor", "J_load", "stiffness")
            if not math.isfinite(value) or value < 0 or (positive and value == 0):
                rule = "> 0" if positive else ">= 0"
                raise DataError(f"two-mass {name}={value!r} must be a finite number {rule}")
        if not (math.isfinite(self.k) and self.k != 0.0):
            raise DataError(f"two-mass k={self.k!r} must be a finite nonzero number")

    @classmethod
    def from_modal(
        cls,
        *,
        J: float,
        f_ar_hz: float,
        f_r_hz: float,
        zeta: float,
        friction: FrictionCurve,
        k: float = 1.0,
    ) -> TwoMassAxis:
        """The axis of rigid inertia ``J`` (J_motor + J_load), anti-resonance ``f_ar_hz`` and
        resonance ``f_r_hz`` (Hz, f_r > f_ar), the coupling damping set for an anti-resonance
        damping ratio ``zeta``; no load damping.

        Without motor damping the resonance damping is ``zeta f_r / f_ar``; the motor's viscous
        slope moves both a little (:meth:`modal` gives the exact values).
        """
        if not 0.0 < f_ar_hz < f_r_hz:
            raise DataError(f"f_ar_hz={f_ar_hz!r} and f_r_hz={f_r_hz!r}: need 0 < f_ar < f_r")
        ratio = (f_r_hz / f_ar_hz) ** 2
        j_motor = J / ratio
        j_load = J - j_motor
        w_ar = 2.0 * math.pi * f_ar_hz
        stiffness = j_load * w_ar**2
        damping = 2.0 * zeta * math.sqrt(stiffness * j_load)
        return cls(j_motor, j_load, stiffness, damping, friction, 0.0, k)

    @property
    def B_motor(self) -> float:
        """The motor's mean viscous slope, N·m·s/rad (N·s/m)."""
        return 0.5 * (self.friction.Fv_pos + self.friction.Fv_neg)

    def modal(self) -> TwoMassParameters:
        """The modal form of the linear part (the motor's mean viscous slope as B_motor)."""
        return TwoMassParameters.from_physical(
            J_motor=self.J_motor,
            J_load=self.J_load,
            stiffness=self.stiffness,
            coupling_damping=self.coupling_damping,
            B_motor=self.B_motor,
            B_load=self.B_load,
            k=self.k,
        )

    def kernel(self, h_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The compiled step's arrays for substeps of ``h_s`` s.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, numpy.ndarray)
            ``phi`` (3, 4, 4): the state transition over h of the motor slipping forwards,
            backwards, and stuck; ``gamma`` (3, 4): the response to a unit constant force on
            the motor over h; ``fric`` (9,): Fc+, Fc-, Fs+, Fs-, offset, vs (0 without a
            Stribeck term), delta, K, c. The state is (qm, qm', ql, ql').
        """
        phi = np.zeros((3, 4, 4))
        gamma = np.zeros((3, 4))
        for mode, slope in enumerate((self.friction.Fv_pos, self.friction.Fv_neg, None)):
            a = self._state_matrix(slope)
            aug = np.zeros((5, 5))
            aug[:4, :4] = a
            aug[1, 4] = 0.0 if slope is None else 1.0 / self.J_motor
            e = linalg.expm(aug * h_s)
            phi[mode], gamma[mode] = e[:4, :4], e[:4, 4]
        f = self.friction
        fric = np.array(
            [
                f.Fc_pos, f.Fc_neg, f.static_pos, f.static_neg, f.offset,
                0.0 if f.vs is None else f.vs, f.delta, self.stiffness, self.coupling_damping,
            ],
            dtype=float,
        )  # fmt: skip
        return phi, gamma, fric

    def _state_matrix(self, slope: float | None) -> np.ndarray:
        """d(qm, qm', ql, ql')/dt; ``slope`` the motor's viscous slope, None when stuck."""
        jm, jl, kk, c = self.J_motor, self.J_load, self.stiffness, self.coupling_damping
        a = np.zeros((4, 4))
        if slope is not None:
            a[0, 1] = 1.0
            a[1] = [-kk / jm, -(slope + c) / jm, kk / jm, c / jm]
        a[2, 3] = 1.0
        a[3] = [kk / jl, c / jl, -kk / jl, -(self.B_load + c) / jl]
        return a


@numba.njit(cache=True)
def _substep(x, force, phi, gamma, fric):  # pragma: no cover (compiled)
    """One substep of the module notes, in place on the state x = (qm, qm', ql, ql')."""
    offset, kk, c = fric[_OFFSET], fric[_K], fric[_C]
    if x[1] == 0.0:
        net = force - offset - kk * (x[0] - x[2]) + c * x[3]
        if -fric[_FS_NEG] <= net <= fric[_FS_POS]:
            mode = 2
        else:
            mode = 0 if net > 0.0 else 1
    else:
        mode = 0 if x[1] > 0.0 else 1
    if mode == 2:
        q0, v0, q1, v1 = x[0], x[1], x[2], x[3]
        for i in range(4):
            x[i] = phi[2, i, 0] * q0 + phi[2, i, 1] * v0 + phi[2, i, 2] * q1 + phi[2, i, 3] * v1
        x[1] = 0.0
        return
    direction = 1.0 if mode == 0 else -1.0
    fc = fric[_FC_POS] if mode == 0 else fric[_FC_NEG]
    fs = fric[_FS_POS] if mode == 0 else fric[_FS_NEG]
    level = fc
    vs = fric[_VS]
    if vs > 0.0 and fs > fc:
        level = fc + (fs - fc) * math.exp(-(abs(x[1] / vs) ** fric[_DELTA]))
    w = force - offset - direction * level
    q0, v0, q1, v1 = x[0], x[1], x[2], x[3]
    for i in range(4):
        x[i] = (
            phi[mode, i, 0] * q0
            + phi[mode, i, 1] * v0
            + phi[mode, i, 2] * q1
            + phi[mode, i, 3] * v1
            + gamma[mode, i] * w
        )
    if x[1] * direction < 0.0:
        net = force - offset - kk * (x[0] - x[2]) + c * x[3]
        if -fric[_FS_NEG] <= net <= fric[_FS_POS]:
            x[1] = 0.0


@numba.njit(cache=True)
def advance_two_mass(x, force, phi, gamma, fric, substeps):  # pragma: no cover (compiled)
    """Advance the state ``x = (qm, qm', ql, ql')`` (rad, rad/s or m, m/s) in place over one
    sample of ``substeps`` substeps under the constant drive force ``force`` (N·m or N);
    ``phi``, ``gamma``, ``fric`` from :meth:`TwoMassAxis.kernel` for substeps of Ts/substeps."""
    for _ in range(substeps):
        _substep(x, force, phi, gamma, fric)


@numba.njit(cache=True)
def _run(u_test, q_ref, dq_ref, noise, x0, phi, gamma, fric, loop, k, substeps, fs, out):
    """The sampled loop of :func:`simulate_two_mass` for one seed."""  # pragma: no cover
    kp, kd, alpha, step, limit, closed = loop[0], loop[1], loop[2], loop[3], loop[4], loop[5]
    x = x0.copy()
    dq_f = 0.0
    m_prev = 0.0
    for i in range(u_test.size):
        for j in range(4):
            out[j, i] = x[j]
        m = x[0] + noise[i]
        if step > 0.0:
            m = step * math.floor(m / step + 0.5)
        out[4, i] = m
        if i == 0:
            m_prev = m
        u = u_test[i]
        if closed > 0.0:
            dq_f = alpha * dq_f + (1.0 - alpha) * (m - m_prev) * fs
            u += kp * (x0[0] + q_ref[i] - m) + kd * (dq_ref[i] - dq_f)
        m_prev = m
        u = min(max(u, -limit), limit)
        out[5, i] = u
        advance_two_mass(x, k * u, phi, gamma, fric, substeps)


@dataclass(frozen=True, eq=False)
class TwoMassRun:
    """Runs of :func:`simulate_two_mass`; every series has shape (n_seeds, n).

    Attributes
    ----------
    u : numpy.ndarray
        Drive input held from each sample to the next (loop output + test signal), input units.
    q_motor, v_motor, q_load, v_load : numpy.ndarray
        True motor and load positions (rad, m) and velocities (rad/s, m/s) at the samples.
    q_meas : numpy.ndarray
        Motor encoder reading (quantized, plus noise), rad (m).
    fs_hz : float
        Sampling rate, Hz.
    """

    u: np.ndarray
    q_motor: np.ndarray
    v_motor: np.ndarray
    q_load: np.ndarray
    v_load: np.ndarray
    q_meas: np.ndarray
    fs_hz: float

    @property
    def rest_share(self) -> np.ndarray:
        """Share of the samples at which the motor is at rest, per seed."""
        return np.mean(self.v_motor == 0.0, axis=-1)


def simulate_two_mass(
    axis: TwoMassAxis,
    u_test: Any,
    *,
    fs_hz: float = 1000.0,
    kp: float = 0.0,
    kd: float = 0.0,
    derivative_cutoff_hz: float | None = None,
    q_ref: Any = None,
    dq_ref: Any = None,
    encoder_step: float = 0.0,
    noise_std: float = 0.0,
    u_max: float = math.inf,
    q0: float = 0.0,
    seeds: Any = (0,),
    substeps: int = DEFAULT_SUBSTEPS,
) -> TwoMassRun:
    """Simulate ``axis`` driven by ``u_test`` (open loop), or under a PD loop on the motor.

    Parameters
    ----------
    axis : TwoMassAxis
        The plant.
    u_test : array_like
        Input added at the drive, held over each sample, input units, shape (n,).
    fs_hz : float
        Sampling rate, Hz.
    kp, kd : float
        PD gains, input units per rad (m) and per rad/s (m/s): with either > 0 the loop
        ``u = kp (q0 + q_ref - q_m) + kd (dq_ref - dq_f) + u_test`` closes on the encoder
        reading q_m, ``dq_f`` its backward difference through a first-order low-pass at
        ``derivative_cutoff_hz`` (none when None).
    q_ref, dq_ref : array_like, optional
        Reference relative to the start and its derivative, rad (m) and rad/s (m/s); 0.
    encoder_step : float
        Encoder resolution, rad (m); 0 for none.
    noise_std : float
        White measurement noise added before quantization, rad (m).
    u_max : float
        Drive saturation, input units.
    q0 : float
        Start position of both masses (at rest, the spring relaxed), rad (m).
    seeds : sequence of int
        One run per seed (the noise draws).
    substeps : int
        Substeps per sample.

    Returns
    -------
    TwoMassRun

    Raises
    ------
    DataError
        An option out of range or a series of the wrong length.
    """
    u = np.ascontiguousarray(u_test, dtype=float)
    if u.ndim != 1 or u.size == 0:
        raise DataError(f"u_test must be a non-empty 1-D series, got shape {u.shape}")
    n = u.size
    refs = []
    for name, values in (("q_ref", q_ref), ("dq_ref", dq_ref)):
        values = np.zeros(n) if values is None else np.ascontiguousarray(values, dtype=float)
        if values.shape != (n,):
            raise DataError(
                f"{name} has shape {values.shape}, u_test {u.shape}: give one per sample"
            )
        refs.append(values)
    for name, value in (("fs_hz", fs_hz), ("u_max", u_max)):
        if not value > 0:
            raise DataError(f"{name}={value!r} must be > 0")
    for name, value in (("kp", kp), ("kd", kd), ("encoder_step", encoder_step)):
        if not (math.isfinite(value) and value >= 0):
            raise DataError(f"{name}={value!r} must be a finite number >= 0")
    if not (math.isfinite(noise_std) and noise_std >= 0):
        raise DataError(f"noise_std={noise_std!r} must be a finite number >= 0")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise DataError(f"substeps={substeps!r} must be an integer >= 1")
    seeds = list(seeds)
    phi, gamma, fric = axis.kernel(1.0 / (fs_hz * substeps))
    alpha = 0.0
    if derivative_cutoff_hz is not None:
        alpha = math.exp(-2.0 * math.pi * derivative_cutoff_hz / fs_hz)
    closed = 1.0 if (kp > 0 or kd > 0) else 0.0
    loop = np.array([kp, kd, alpha, encoder_step, u_max, closed], dtype=float)
    x0 = np.array([q0, 0.0, q0, 0.0])
    out = np.empty((len(seeds), 6, n))
    for b, seed in enumerate(seeds):
        noise = noise_std * np.random.default_rng(seed).standard_normal(n)
        _run(
            u, refs[0], refs[1], noise, x0, phi, gamma, fric, loop, axis.k, substeps, fs_hz, out[b]
        )
    return TwoMassRun(
        u=out[:, 5], q_motor=out[:, 0], v_motor=out[:, 1], q_load=out[:, 2], v_load=out[:, 3],
        q_meas=out[:, 4], fs_hz=float(fs_hz),
    )  # fmt: skip
