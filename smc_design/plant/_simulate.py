"""Fixed-step closed-loop simulation of the SCARA robot: RK4 plant, sampled controller (ZOH).

At every sample t_k = k·Ts the controller sees the measured state and the reference and returns
command voltages; they are saturated and held over [t_k, t_k + Ts), during which the plant is
integrated by ``substeps`` classical RK4 steps. Because the input only jumps on step boundaries,
the integrand is smooth on every step and RK4 keeps its fourth order.

Measurement: without quantization the controller sees the true q and q'. With ``quantization``
(encoder step, rad / m per axis) it sees q rounded to the step and, as a real drive would, the
backward difference of those quantized positions as q' (the true q' at the first sample).

Joint ranges: every result carries the robot's position limits; ``travel()`` reports each
joint's extremes against them, and ``strict_range`` refuses a run that leaves them.

The plant (every robot of a batch at once) is integrated by a small compiled kernel (numba);
its right-hand side is the same model as
:meth:`smcid.smc_design.plant._scara.ScaraModel.forward_dynamics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypedDict, Unpack, runtime_checkable

import numba
import numpy as np

from smcid._common.errors import DataError, SimulationError
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.plant._ranges import TravelReport, require_inside, travel_report
from smcid.smc_design.plant._scara import (
    VEC_BV,
    VEC_FC,
    VEC_JR,
    VEC_K,
    VEC_M34,
    VEC_SIZE,
    VEC_VEPS,
    ScaraModel,
)
from smcid.smc_design.plant._trajectory import Trajectory


@runtime_checkable
class Controller(Protocol):
    """What the simulator calls: reset before a run, then once per sample."""

    def reset(self, n_batch: int | None = None) -> None:
        """Clear internal state before a run of one robot (None) or ``n_batch`` robots."""

    def __call__(
        self,
        t_s: float,
        q: np.ndarray,
        dq: np.ndarray,
        qd: np.ndarray,
        dqd: np.ndarray,
        ddqd: np.ndarray,
    ) -> np.ndarray:
        """Command voltages u (V), same shape as ``q``."""


DEFAULT_SUBSTEPS = 4
# |q| or |q'| beyond these (rad, m, rad/s, m/s) means the loop has gone unstable
_MAX_POSITION = 1e3
_MAX_VELOCITY = 1e4


@dataclass(frozen=True, eq=False)
class _Series:
    """What a run records: the sampled series, the reference and the settings it ran with."""

    t_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    qd: np.ndarray
    dqd: np.ndarray
    ddqd: np.ndarray
    payload_kg: Any
    ts_s: float
    substeps: int
    u_limit_v: np.ndarray
    trajectory: str
    joint_range: np.ndarray | None = None

    @property
    def error(self) -> np.ndarray:
        """Tracking error e = q − q_d, rad / m, shaped like ``q``."""
        return self.q - self.qd

    def travel(self) -> TravelReport:
        """Each joint's extremes (over every robot of a batch) against its range: a run a real
        robot could not do leaves it."""
        if self.joint_range is None:
            raise DataError("the run has no joint_range to report the travel against")
        positions = np.moveaxis(self.q, -2, 0).reshape(self.q.shape[-2], -1)
        return travel_report(positions, self.joint_range, AXIS_NAMES)


@dataclass(frozen=True, eq=False)
class SimulationResult(_Series):
    """One closed-loop run; every series is (4, n) with time on the last axis.

    Attributes
    ----------
    t_s : (n,) sample times, s.
    q, dq : true joint positions (rad / m) and velocities (rad/s / m/s) at the samples.
    u : command voltages held from each sample to the next (after saturation), V.
    qd, dqd, ddqd : reference at the samples.
    payload_kg : payload the plant carried, kg (float).
    ts_s : sample period, s.  substeps : RK4 steps per sample.
    u_limit_v : (4,) saturation used, V.
    trajectory : name of the reference.
    joint_range : (4, 2) the robot's position limits, rad / m (see :meth:`travel`).
    """

    def to_dict(self) -> dict[str, object]:
        """JSON-safe summary (no series): settings and per-axis max ``|e|`` (rad / m)."""
        return {
            "trajectory": self.trajectory,
            "payload_kg": self.payload_kg,
            "ts_s": self.ts_s,
            "substeps": self.substeps,
            "n_samples": int(self.t_s.size),
            "u_limit_v": self.u_limit_v.tolist(),
            "max_abs_error": np.max(np.abs(self.error), axis=-1).tolist(),
        }


@dataclass(frozen=True, eq=False)
class BatchSimulationResult(_Series):
    """Runs of many robots on one reference: series (n_batch, 4, n); reference (4, n).

    ``payload_kg`` is an array (n_batch,); the other attributes as :class:`SimulationResult`.

    Attributes
    ----------
    t_s : numpy.ndarray
        (n,) sample times, s.
    q, dq, u : numpy.ndarray
        (n_batch, 4, n) joint positions (rad / m), velocities (rad/s / m/s) and held command
        voltages (V).
    qd, dqd, ddqd : numpy.ndarray
        (4, n) reference at the samples.
    payload_kg : numpy.ndarray
        (n_batch,) payload of each robot, kg.
    ts_s, substeps, u_limit_v, trajectory, joint_range
        As :class:`SimulationResult`.
    """

    @property
    def n_batch(self) -> int:
        """Number of robots."""
        return int(self.q.shape[0])

    def run(self, index: int) -> SimulationResult:
        """The run of robot ``index`` as a :class:`SimulationResult`."""
        return SimulationResult(
            t_s=self.t_s,
            q=self.q[index],
            dq=self.dq[index],
            u=self.u[index],
            qd=self.qd,
            dqd=self.dqd,
            ddqd=self.ddqd,
            payload_kg=float(self.payload_kg[index]),
            ts_s=self.ts_s,
            substeps=self.substeps,
            u_limit_v=self.u_limit_v,
            trajectory=self.trajectory,
            joint_range=self.joint_range,
        )


_VEC_INV_J3 = VEC_SIZE  # extra kernel entry: 1 / (m34 + n3² J_m3)


def _kernel_vector(models: Sequence[ScaraModel]) -> np.ndarray:
    """(n_batch, VEC_SIZE + 1) kernel coefficients: each model's dynamics_vector with the
    smoothing velocities replaced by their reciprocals, plus 1 / (axis-3 total inertia)."""
    base = np.stack([m.dynamics_vector() for m in models])
    vec = np.empty((base.shape[0], VEC_SIZE + 1))
    vec[:, :VEC_SIZE] = base
    vec[:, VEC_VEPS : VEC_VEPS + 4] = 1.0 / base[:, VEC_VEPS : VEC_VEPS + 4]
    vec[:, _VEC_INV_J3] = 1.0 / (base[:, VEC_M34] + base[:, VEC_JR + 2])
    return vec


@numba.njit(cache=True, inline="always")
def _tanh(x):
    """math.tanh, skipped where it is exactly ±1 in float64 (``|x|`` > 19.1): most of the time."""
    if x > 20.0:
        return 1.0
    if x < -20.0:
        return -1.0
    return math.tanh(x)


@numba.njit(cache=True, inline="always")
def _sincos_shifted(q, s0, c0, delta):
    """(sin, cos) of q + delta from s0 = sin q, c0 = cos q.

    RK4's stages shift θ2 by at most h·``|θ2'|`` (~1e-3 rad), so the angle-addition formula with
    Taylor series of sin δ, cos δ (error < 1e-21 for ``|δ|`` < 0.05) replaces six of every eight
    trigonometric calls; larger shifts (a diverging run) fall back to math.sin/cos.
    """
    if abs(delta) >= 0.05:
        return math.sin(q + delta), math.cos(q + delta)
    d2 = delta * delta
    sd = delta * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))))
    cd = 1.0 - d2 / 2.0 * (
        1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0)))
    )
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd


@numba.njit(cache=True, inline="always")
def _accel(v, s2, c2, d1, d2, d3, d4, u1, u2, u3, u4):
    """Joint accelerations of the plant (see ScaraModel.forward_dynamics) for one robot.

    ``v`` is the robot's :func:`_kernel_vector` (divisions replaced by stored reciprocals);
    s2, c2 are sin θ2 and cos θ2.
    """
    a1, a2, b, i4, m34, g = v[0], v[1], v[2], v[3], v[4], v[5]
    h = b * s2
    f1 = v[VEC_K] * u1 - v[VEC_BV] * d1 - v[VEC_FC] * _tanh(d1 * v[VEC_VEPS])
    f1 += h * (2.0 * d1 * d2 + d2 * d2)
    f2 = v[VEC_K + 1] * u2 - v[VEC_BV + 1] * d2 - v[VEC_FC + 1] * _tanh(d2 * v[VEC_VEPS + 1])
    f2 -= h * d1 * d1
    f3 = v[VEC_K + 2] * u3 - v[VEC_BV + 2] * d3 - v[VEC_FC + 2] * _tanh(d3 * v[VEC_VEPS + 2])
    f3 += g * m34
    f4 = v[VEC_K + 3] * u4 - v[VEC_BV + 3] * d4 - v[VEC_FC + 3] * _tanh(d4 * v[VEC_VEPS + 3])
    # symmetric 3x3 block of axes 1, 2, 4 solved by its adjugate; axis 3 is decoupled
    m11 = a1 + 2.0 * b * c2 + v[VEC_JR]
    m12 = a2 + b * c2
    m22 = a2 + v[VEC_JR + 1]
    m13 = -i4
    m23 = -i4
    m33 = i4 + v[VEC_JR + 3]
    c11 = m22 * m33 - m23 * m23
    c12 = m13 * m23 - m12 * m33
    c13 = m12 * m23 - m13 * m22
    c22 = m11 * m33 - m13 * m13
    c23 = m12 * m13 - m11 * m23
    c33 = m11 * m22 - m12 * m12
    inv_det = 1.0 / (m11 * c11 + m12 * c12 + m13 * c13)
    dd1 = (c11 * f1 + c12 * f2 + c13 * f4) * inv_det
    dd2 = (c12 * f1 + c22 * f2 + c23 * f4) * inv_det
    dd4 = (c13 * f1 + c23 * f2 + c33 * f4) * inv_det
    dd3 = f3 * v[_VEC_INV_J3]
    return dd1, dd2, dd3, dd4


@numba.njit(cache=True, inline="always")
def _stage(v, p2, s0, c0, f, dp2, w1, w2, w3, w4, a1, a2, a3, a4, u1, u2, u3, u4):
    """One RK4 stage: the velocities w + f·a and the accelerations there (8 values).

    θ2 is the step's start value advanced by ``f·dp2`` (``dp2`` the previous stage's θ2 rate);
    s0, c0 are sin and cos of the start value.
    """
    k1, k2, k3, k4 = w1 + f * a1, w2 + f * a2, w3 + f * a3, w4 + f * a4
    sin2, cos2 = _sincos_shifted(p2, s0, c0, f * dp2)
    b1, b2, b3, b4 = _accel(v, sin2, cos2, k1, k2, k3, k4, u1, u2, u3, u4)
    return k1, k2, k3, k4, b1, b2, b3, b4


@numba.njit(cache=True, inline="always")
def _advance_robot(x, u, vec, h, nsub, status, r):
    """Integrate robot r's state x[r] in place over nsub RK4 steps of h s; flag divergence."""
    v = vec[r]
    u1, u2, u3, u4 = u[r, 0], u[r, 1], u[r, 2], u[r, 3]
    p1, p2, p3, p4 = x[r, 0], x[r, 1], x[r, 2], x[r, 3]
    w1, w2, w3, w4 = x[r, 4], x[r, 5], x[r, 6], x[r, 7]
    hh = 0.5 * h
    for _ in range(nsub):
        s0, c0 = math.sin(p2), math.cos(p2)
        a1, a2, a3, a4 = _accel(v, s0, c0, w1, w2, w3, w4, u1, u2, u3, u4)
        v21, v22, v23, v24, b1, b2, b3, b4 = _stage(
            v, p2, s0, c0, hh, w2, w1, w2, w3, w4, a1, a2, a3, a4, u1, u2, u3, u4
        )
        v31, v32, v33, v34, c1, c2, c3, c4 = _stage(
            v, p2, s0, c0, hh, v22, w1, w2, w3, w4, b1, b2, b3, b4, u1, u2, u3, u4
        )
        v41, v42, v43, v44, d1, d2, d3, d4 = _stage(
            v, p2, s0, c0, h, v32, w1, w2, w3, w4, c1, c2, c3, c4, u1, u2, u3, u4
        )
        s6 = h / 6.0
        p1 += s6 * (w1 + 2.0 * v21 + 2.0 * v31 + v41)
        p2 += s6 * (w2 + 2.0 * v22 + 2.0 * v32 + v42)
        p3 += s6 * (w3 + 2.0 * v23 + 2.0 * v33 + v43)
        p4 += s6 * (w4 + 2.0 * v24 + 2.0 * v34 + v44)
        w1 += s6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        w2 += s6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
        w3 += s6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
        w4 += s6 * (a4 + 2.0 * b4 + 2.0 * c4 + d4)
    x[r, 0], x[r, 1], x[r, 2], x[r, 3] = p1, p2, p3, p4
    x[r, 4], x[r, 5], x[r, 6], x[r, 7] = w1, w2, w3, w4
    p_max = max(abs(p1), abs(p2), abs(p3), abs(p4))
    w_max = max(abs(w1), abs(w2), abs(w3), abs(w4))
    # written as "not (ok)" so that NaN, which fails every comparison, counts as diverged
    if not (p_max < _MAX_POSITION and w_max < _MAX_VELOCITY):
        status[r] = 1


# Waking worker threads costs more than integrating a few robots (and stalls on a busy machine),
# so small batches run serially. Two functions rather than one jitted twice, so that the serial
# and the parallel build never share an on-disk cache entry (numba names them by function).
@numba.njit(cache=True)
def _advance_serial(x, u, vec, h, nsub, status):
    """Integrate every robot of x (n_batch, 8) in place; status[r] = 1 where robot r diverged."""
    for r in range(x.shape[0]):
        _advance_robot(x, u, vec, h, nsub, status, r)


@numba.njit(cache=True, parallel=True)
def _advance_parallel(x, u, vec, h, nsub, status):
    """:func:`_advance_serial` with the robots spread over threads."""
    for r in numba.prange(x.shape[0]):
        _advance_robot(x, u, vec, h, nsub, status, r)


_PARALLEL_MIN_BATCH = 64


def encoder_quantization(model: ScaraModel, counts_per_motor_rev: int = 8192) -> np.ndarray:
    """Joint-side encoder step (rad / m) of a motor encoder with ``counts_per_motor_rev`` counts.

    Parameters
    ----------
    model : ScaraModel
        The robot (its ``params.gear_ratio``: motor rad per joint rad, per m on axis 3).
    counts_per_motor_rev : int
        Encoder counts per motor revolution (>= 1).

    Returns
    -------
    numpy.ndarray
        Shape (4,): the joint-side step of each axis, rad (m on axis 3).
    """
    if counts_per_motor_rev < 1:
        raise DataError(f"counts_per_motor_rev={counts_per_motor_rev} must be >= 1")
    return 2.0 * np.pi / (counts_per_motor_rev * model.params.gear_ratio)


class SimulationOptions(TypedDict, total=False):
    """Keyword options of :func:`simulate` and :func:`simulate_batch` (all optional).

    Attributes
    ----------
    ts_s : float
        Controller sample period, s (default 1 ms).
    substeps : int
        RK4 steps per sample (default 4: 0.25 ms).
    t_end_s : float or None
        Simulated time, s (default: the trajectory's duration + 0.5 s to settle).
    q0, dq0 : array (4,) or (n_batch, 4), or None
        Initial state, rad / m and rad/s / m/s (default: the reference at t = 0).
    quantization : float, array (4,) or None
        Encoder step, rad / m (see the module notes); None for ideal measurement.
    u_limit_v : float, array (4,) or None
        Command saturation, V (default: the first robot's ``voltage_limit_v``; ``np.inf`` for
        none).
    """

    ts_s: float
    substeps: int
    t_end_s: float | None
    q0: np.ndarray | None
    dq0: np.ndarray | None
    quantization: float | np.ndarray | None
    u_limit_v: float | np.ndarray | None


def simulate(
    model: ScaraModel,
    controller: Controller,
    trajectory: Trajectory,
    *,
    strict_range: bool = False,
    **options: Unpack[SimulationOptions],
) -> SimulationResult:
    """Simulate one robot tracking ``trajectory`` under ``controller``.

    Parameters
    ----------
    model : ScaraModel
        The "true" plant (its payload included).
    controller : Controller
        Called once per sample with arrays of shape (4,).
    trajectory : Trajectory
        Reference; sampled at the sample times.
    strict_range : bool
        Refuse a run that leaves the joint ranges (SimulationError); otherwise
        :meth:`SimulationResult.travel` reports it.
    **options
        ``ts_s``, ``substeps``, ``t_end_s``, ``q0``, ``dq0``, ``quantization``, ``u_limit_v``:
        see :class:`SimulationOptions`.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        The state or the controller's output became non-finite or diverged (names the time),
        or ``strict_range`` and a joint left its range (names the joint and its extremes).
    DataError
        Bad options (non-positive ts_s, substeps < 1, wrong shapes).
    """
    run = _run([model], controller, trajectory, single=True, **options).run(0)
    if strict_range:
        require_inside(run.travel(), f"the {trajectory.name} run")
    return run


def simulate_batch(
    models: Sequence[ScaraModel],
    controller: Controller,
    trajectory: Trajectory,
    **options: Unpack[SimulationOptions],
) -> BatchSimulationResult:
    """Simulate many robots (e.g. payloads, perturbed parameters) on one reference at once.

    Same options as :func:`simulate`; the controller is called once per sample with arrays of
    shape (n_batch, 4) and must return voltages of that shape. ``q0``/``dq0`` may be (4,) or
    (n_batch, 4). The voltage limit defaults to the first model's.

    Parameters
    ----------
    models : sequence of ScaraModel
        The robots, one per run.
    controller : Controller
        Called with arrays of shape (n_batch, 4); returns voltages, V, of that shape.
    trajectory : Trajectory
        The reference, the same for every robot.
    **options
        :class:`SimulationOptions` (``ts_s``, ``substeps``, ``t_end_s``, ``q0``, ``dq0``,
        ``quantization``, ``u_limit_v``).

    Returns
    -------
    BatchSimulationResult
        Series of shape (n_batch, 4, n).
    """
    return _run(models, controller, trajectory, single=False, **options)


def _run(
    models: Sequence[ScaraModel],
    controller: Controller,
    trajectory: Trajectory,
    *,
    single: bool,
    ts_s: float = 1e-3,
    substeps: int = DEFAULT_SUBSTEPS,
    t_end_s: float | None = None,
    q0: np.ndarray | None = None,
    dq0: np.ndarray | None = None,
    quantization: float | np.ndarray | None = None,
    u_limit_v: float | np.ndarray | None = None,
) -> BatchSimulationResult:
    """Validate the options, run the sampled loop and collect the result."""
    models = list(models)
    if not models:
        raise DataError("models is empty; give at least one ScaraModel")
    nb = len(models)
    ts_s, substeps, n = _check_timing(ts_s, substeps, t_end_s, trajectory)
    t = np.arange(n) * ts_s
    ref = trajectory.sample(t)
    loop = _SampledLoop(
        ts_s=ts_s,
        substeps=substeps,
        u_limit_v=_vector_option(
            models[0].params.voltage_limit_v if u_limit_v is None else u_limit_v, "u_limit_v"
        ),
        quantization=None if quantization is None else _vector_option(quantization, "quantization"),
        single=single,
    )
    x0 = np.empty((nb, 8))
    x0[:, :4] = _initial(q0, ref.q[:, 0], nb, "q0")
    x0[:, 4:] = _initial(dq0, ref.dq[:, 0], nb, "dq0")
    x_log, u_log = loop.run(controller, x0, _kernel_vector(models), t, ref)
    return BatchSimulationResult(
        t_s=t,
        q=_time_last(x_log[:, :, :4]),
        dq=_time_last(x_log[:, :, 4:]),
        u=_time_last(u_log),
        qd=ref.q,
        dqd=ref.dq,
        ddqd=ref.ddq,
        payload_kg=np.array([m.payload_kg for m in models]),
        ts_s=ts_s,
        substeps=substeps,
        u_limit_v=loop.u_limit_v,
        trajectory=trajectory.name,
        joint_range=models[0].params.joint_range,
    )


@dataclass(frozen=True, eq=False)
class _SampledLoop:
    """The sampled closed loop: measure, call the controller, saturate, hold, integrate.

    ``single`` hands the controller (4,) arrays instead of (1, 4).
    """

    ts_s: float
    substeps: int
    u_limit_v: np.ndarray
    quantization: np.ndarray | None
    single: bool

    def run(
        self, controller: Controller, x: np.ndarray, vec: np.ndarray, t: np.ndarray, ref: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """State (n, n_batch, 8) and held input (n, n_batch, 4) logs; ``x`` is integrated."""
        nb, n = x.shape[0], t.size
        # logged sample-major: contiguous writes per sample (time-last writes thrash the cache)
        x_log = np.empty((n, nb, 8))
        u_log = np.empty((n, nb, 4))
        qd_all, dqd_all, ddqd_all = (np.ascontiguousarray(a.T) for a in (ref.q, ref.dq, ref.ddq))
        controller.reset(None if self.single else nb)
        h = self.ts_s / self.substeps
        advance = _advance_parallel if nb >= _PARALLEL_MIN_BATCH else _advance_serial
        status = np.zeros(nb, dtype=np.uint8)
        q_prev: np.ndarray | None = None
        for k in range(n):
            x_log[k] = x
            q_meas, dq_meas, q_prev = self._measure(x, q_prev)
            if self.single:
                u = controller(t[k], q_meas[0], dq_meas[0], qd_all[k], dqd_all[k], ddqd_all[k])
            else:
                u = controller(t[k], q_meas, dq_meas, qd_all[k], dqd_all[k], ddqd_all[k])
            u = np.clip(np.asarray(u, dtype=float).reshape(nb, 4), -self.u_limit_v, self.u_limit_v)
            if not np.all(np.isfinite(u)):
                raise SimulationError(f"controller returned non-finite voltages at t={t[k]:.4f} s")
            u_log[k] = u
            if k + 1 < n:
                advance(x, u, vec, h, self.substeps, status)
                if status.any():
                    _raise_diverged(x, t[k + 1])
        return x_log, u_log

    def _measure(
        self, x: np.ndarray, q_prev: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """What the controller sees (q, q'), and the quantized q to difference next sample."""
        if self.quantization is None:
            return x[:, :4].copy(), x[:, 4:].copy(), None
        q = np.round(x[:, :4] / self.quantization) * self.quantization
        dq = x[:, 4:].copy() if q_prev is None else (q - q_prev) / self.ts_s
        return q, dq, q


def _time_last(log: np.ndarray) -> np.ndarray:
    """(n, n_batch, 4) sample-major log -> (n_batch, 4, n) view (a copy would cost more than
    the whole simulation for large batches)."""
    return np.transpose(log, (1, 2, 0))


def _check_timing(
    ts_s: float, substeps: int, t_end_s: float | None, trajectory: Trajectory
) -> tuple[float, int, int]:
    """Validated (ts_s, substeps, number of samples incl. t = 0)."""
    ts_s = float(ts_s)
    if not np.isfinite(ts_s) or ts_s <= 0.0:
        raise DataError(f"ts_s={ts_s} must be a finite number > 0")
    if int(substeps) != substeps or substeps < 1:
        raise DataError(f"substeps={substeps} must be an integer >= 1")
    t_end = trajectory.duration_s + 0.5 if t_end_s is None else float(t_end_s)
    if not np.isfinite(t_end) or t_end < ts_s:
        raise DataError(f"t_end_s={t_end_s} must be >= ts_s={ts_s}")
    return ts_s, int(substeps), round(t_end / ts_s) + 1


def _initial(value: np.ndarray | None, default: np.ndarray, nb: int, name: str) -> np.ndarray:
    arr = np.asarray(default if value is None else value, dtype=float)
    if arr.shape not in ((4,), (nb, 4)) or not np.all(np.isfinite(arr)):
        raise DataError(f"{name} shape {arr.shape} must be (4,) or ({nb}, 4), finite")
    return np.broadcast_to(arr, (nb, 4))


def _vector_option(value: float | np.ndarray, name: str) -> np.ndarray:
    arr = np.array(np.broadcast_to(np.asarray(value, dtype=float), (4,)))
    if np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise DataError(f"{name}={arr.tolist()} must be 4 values > 0")
    return arr


def _raise_diverged(x: np.ndarray, t_s: float) -> None:
    """Raise SimulationError naming the time, the first robot and axis that diverged."""
    limits = np.r_[[_MAX_POSITION] * 4, [_MAX_VELOCITY] * 4]
    bad = ~(np.abs(x) < limits)
    robot, idx = np.argwhere(bad)[0]
    kind = "q" if idx < 4 else "dq"
    raise SimulationError(
        f"simulation diverged at t={t_s:.4f} s: robot {robot} axis{idx % 4 + 1} "
        f"{kind}={x[robot, idx]:.3g}"
    )
