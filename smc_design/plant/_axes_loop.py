"""Independent axes under one sampled controller, with an external disturbance F(t).

Each axis a of each run b is an :class:`~smcid.smc_design.plant._axis.AxisPlant`::

    J q'' + B q' + f(q') + offset + F(t) = k u

(``f`` its exact stick-slip friction, none when Fc = 0), integrated event-accurately by
:func:`~smcid.smc_design.plant._axis.advance_axes` over each held sample. At every sample t_n the
loop measures each axis through its :class:`~smcid.smc_design.plant._instruments.Measurement`
(q quantized to the encoder step when one is given, q' then the backward difference of the
readings, as :mod:`smcid.smc_design.plant._simulate` does, through the velocity filter, both
delayed), asks the disturbance for F at t_n (it may look at the true state: a worst case that
pushes against the law) and the controller for u, saturates u at ``u_limit``, and passes it
through the axis' :class:`~smcid.smc_design.plant._instruments.Actuator` (rounded to its
resolution, delayed, through the current loop's first-order lag, whose mean over the sample is
the force held over [t_n, t_n+1)). A batch holds many runs (Monte-Carlo draws of J, B and of F)
under one controller call per sample. ``u`` is logged as the law commands it (after
saturation), the force as applied.

An axis may instead be a flexible one, a :class:`~smcid.identify._twomass_sim.TwoMassAxis`
(docs/method.md §12.5: motor and load on a spring, the motor's friction exact in stick and slip),
advanced over each held sample by :func:`~smcid.identify._twomass_sim.advance_two_mass`. Its
``q``, ``dq`` are the motor's (what the encoder reads and the law sees); the load's position is
logged as ``q_load`` (the motor's own position on a rigid axis). The drive force and F(t) act
on the motor side.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from smcid._common.errors import DataError, SimulationError
from smcid.identify._twomass_sim import DEFAULT_SUBSTEPS, TwoMassAxis, advance_two_mass
from smcid.smc_design.plant._axis import AxisPlant, advance_axes, plant_vectors
from smcid.smc_design.plant._instruments import Actuator, Measurement
from smcid.smc_design.plant._simulate import Controller
from smcid.smc_design.plant._trajectory import Trajectory

#: ``disturbance(t_s, q, dq, qd, dqd) -> F``: arrays (n_batch, n_axes) of the true state and the
#: reference at a sample; F in each axis' force units, held over the sample.
Disturbance = Callable[[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]

# |q| or |q'| beyond these (rad, m, rad/s, m/s) means the loop has gone unstable
_MAX_POSITION = 1e4
_MAX_VELOCITY = 1e5


@dataclass(frozen=True, eq=False)
class AxesRun:
    """Runs of independent axes: series (n_batch, n_axes, n), reference (n_axes, n).

    Attributes
    ----------
    t_s : (n,) sample times, s.
    q, dq : true positions (rad, m) and velocities (rad/s, m/s) at the samples.
    u : inputs held from each sample to the next (after saturation), input units.
    F : the external disturbance held over each sample, force units.
    qd, dqd, ddqd : the reference at the samples.
    ts_s : sample period, s.  names : axis names.  trajectory : the reference's name.
    q_load : the load's true positions (the motor's on a rigid axis); None when no axis is
        flexible.
    """

    t_s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    F: np.ndarray
    qd: np.ndarray
    dqd: np.ndarray
    ddqd: np.ndarray
    ts_s: float
    names: tuple[str, ...]
    trajectory: str
    q_load: np.ndarray | None = None

    @property
    def n_batch(self) -> int:
        """Number of runs."""
        return int(self.q.shape[0])

    @property
    def error(self) -> np.ndarray:
        """Tracking error e = q - q_d, shaped like ``q``."""
        return self.q - self.qd

    def run(self, index: int) -> AxesRun:
        """Run ``index`` alone: series (n_axes, n) (what the metrics and plots take)."""
        return AxesRun(
            t_s=self.t_s,
            q=self.q[index],
            dq=self.dq[index],
            u=self.u[index],
            F=self.F[index],
            qd=self.qd,
            dqd=self.dqd,
            ddqd=self.ddqd,
            ts_s=self.ts_s,
            names=self.names,
            trajectory=self.trajectory,
            q_load=None if self.q_load is None else self.q_load[index],
        )


def simulate_axes(
    plants: Sequence[Sequence[AxisPlant | TwoMassAxis]],
    controller: Controller,
    trajectory: Trajectory,
    *,
    names: Sequence[str],
    disturbance: Disturbance | None = None,
    ts_s: float = 1e-3,
    t_end_s: float | None = None,
    u_limit: Sequence[float | None] | None = None,
    quantization: Sequence[float | None] | None = None,
    measurements: Sequence[Measurement] | None = None,
    actuators: Sequence[Actuator] | None = None,
) -> AxesRun:
    """Simulate ``plants[b][a]`` (run b, axis a) tracking ``trajectory`` under ``controller``.

    Parameters
    ----------
    plants : sequence of sequence of AxisPlant or TwoMassAxis
        One row of axes per run, every row in the order of ``names`` (a two-mass axis: module
        notes).
    controller : Controller
        Called once per sample with arrays (n_batch, n_axes); returns inputs of that shape.
    trajectory : Trajectory
        Reference with one row per axis; sampled at the sample times. Every run starts on it,
        at rest if it does.
    names : sequence of str
        Axis names.
    disturbance : callable, optional
        F(t) per run and axis (see :data:`Disturbance`); none (0) by default.
    ts_s : float
        Sample period, s.
    t_end_s : float, optional
        Simulated time, s (default: the trajectory's duration + 0.5 s).
    u_limit : sequence of float or None, optional
        Input saturation per axis, input units (None: none).
    quantization : sequence of float or None, optional
        Encoder step per axis, rad or m (None: the true state is measured); the same as
        ``measurements`` of those steps alone (give one of the two).
    measurements, actuators : sequence, optional
        Per axis, the :class:`~smcid.smc_design.plant._instruments.Measurement` the controller
        reads and the :class:`~smcid.smc_design.plant._instruments.Actuator` its command goes
        through (default: ideal).

    Returns
    -------
    AxesRun
        Time (s), series of shape (n_batch, n_axes, n) (``q``, ``dq``, ``u``, ``F``, and
        ``q_load`` when an axis is flexible) and the reference (n_axes, n) (``qd``, ``dqd``,
        ``ddqd``), with the sample period and axis names.

    Raises
    ------
    DataError
        Bad options or shapes.
    SimulationError
        A run diverged, or the controller or the disturbance returned non-finite values (names
        the time, run and axis).
    """
    rows = [list(row) for row in plants]
    n_axes = len(names)
    if not rows or any(len(row) != n_axes for row in rows):
        raise DataError(f"plants must be one row of {n_axes} axes ({', '.join(names)}) per run")
    if not (math.isfinite(ts_s) and ts_s > 0):
        raise DataError(f"ts_s={ts_s} must be a finite number > 0")
    t_end = trajectory.duration_s + 0.5 if t_end_s is None else float(t_end_s)
    if not (math.isfinite(t_end) and t_end >= ts_s):
        raise DataError(f"t_end_s={t_end_s} must be >= ts_s={ts_s}")
    t = np.arange(round(t_end / ts_s) + 1) * ts_s
    ref = trajectory.sample(t)
    if ref.q.shape[0] != n_axes:
        raise DataError(f"the trajectory has {ref.q.shape[0]} axes, the plant {n_axes}")
    steps = _per_axis(quantization, n_axes, "quantization")
    if measurements is None:
        measurements = [Measurement(encoder_step=float(step)) for step in steps]
    elif quantization is not None:
        raise DataError("give quantization or measurements, not both")
    actuators = [Actuator()] * n_axes if actuators is None else list(actuators)
    if len(measurements) != n_axes or len(actuators) != n_axes:
        raise DataError(f"measurements and actuators need one entry per axis ({n_axes})")
    loop = _Loop(
        k=np.array([[p.k for p in row] for row in rows]),
        offset=np.array([[getattr(p, "offset", 0.0) for p in row] for row in rows]),
        vectors=plant_vectors([[_rigid(p) for p in row] for row in rows]),
        limit=_per_axis(u_limit, n_axes, "u_limit"),
        sensing=_Sensing.of(measurements, actuators, float(ts_s)),
        ts_s=float(ts_s),
        flexible=_Flexible.of(rows, float(ts_s)),
    )
    logs = loop.run(controller, disturbance, t, ref)
    return AxesRun(
        t_s=t,
        **{key: np.transpose(value, (1, 2, 0)) for key, value in logs.items()},
        qd=ref.q,
        dqd=ref.dq,
        ddqd=ref.ddq,
        ts_s=float(ts_s),
        names=tuple(names),
        trajectory=trajectory.name,
    )


def _rigid(plant: AxisPlant | TwoMassAxis) -> AxisPlant:
    """The axis itself, or a two-mass axis' frictionless rigid stand-in (its state is then
    overwritten by :class:`_Flexible`)."""
    if isinstance(plant, TwoMassAxis):
        return AxisPlant(plant.J_motor + plant.J_load, plant.B_motor + plant.B_load, k=plant.k)
    return plant


@dataclass(frozen=True, eq=False)
class _Flexible:
    """The two-mass axes of a batch: their (run, axis) cells, states (qm, qm', ql, ql') and
    compiled step arrays."""

    cells: np.ndarray
    states: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    fric: np.ndarray

    @classmethod
    def of(cls, rows: list[list[Any]], ts_s: float) -> _Flexible | None:
        """The two-mass axes of ``rows`` (None without one), for samples of ``ts_s`` s."""
        cells = [(b, a) for b, row in enumerate(rows) for a, p in enumerate(row)
                 if isinstance(p, TwoMassAxis)]  # fmt: skip
        if not cells:
            return None
        kernels = [rows[b][a].kernel(ts_s / DEFAULT_SUBSTEPS) for b, a in cells]
        return cls(
            cells=np.array(cells, dtype=int),
            states=np.zeros((len(cells), 4)),
            phi=np.array([k[0] for k in kernels]),
            gamma=np.array([k[1] for k in kernels]),
            fric=np.array([k[2] for k in kernels]),
        )

    def start(self, q: np.ndarray, v: np.ndarray) -> None:
        """Both masses where the rigid state starts, the spring relaxed."""
        b, a = self.cells.T
        self.states[:] = np.stack([q[b, a], v[b, a], q[b, a], v[b, a]], axis=1)

    def advance(self, q: np.ndarray, v: np.ndarray, force: np.ndarray) -> None:
        """One sample under ``force`` (on the motor); the motor's state written into q, v."""
        b, a = self.cells.T
        _advance_cells(self.states, np.ascontiguousarray(force[b, a]), self.phi, self.gamma,
                       self.fric, DEFAULT_SUBSTEPS)  # fmt: skip
        q[b, a], v[b, a] = self.states[:, 0], self.states[:, 1]

    def load(self, q: np.ndarray) -> np.ndarray:
        """The load positions: the motor's ``q`` with each two-mass cell's load."""
        out = np.array(q)
        b, a = self.cells.T
        out[b, a] = self.states[:, 2]
        return out


@numba.njit(cache=True)
def _advance_cells(states, forces, phi, gamma, fric, substeps):  # pragma: no cover (compiled)
    for i in range(states.shape[0]):
        advance_two_mass(states[i], forces[i], phi[i], gamma[i], fric[i], substeps)


def _per_axis(values: Sequence[float | None] | None, n_axes: int, name: str) -> np.ndarray:
    """Per-axis limits (None: +inf) or encoder steps (None: 0, none), each given one > 0."""
    values = [None] * n_axes if values is None else list(values)
    if len(values) != n_axes:
        raise DataError(f"{name} has {len(values)} values; give one per axis ({n_axes})")
    for value in values:
        if value is not None and not (value > 0 and (math.isfinite(value) or name == "u_limit")):
            raise DataError(f"{name}={values} must be > 0 per axis (or None)")
    absent = math.inf if name == "u_limit" else 0.0
    return np.array([absent if v is None else float(v) for v in values])


@dataclass(frozen=True, eq=False)
class _Sensing:
    """The per-axis measurement and actuator coefficients of the loop (arrays over the axes)."""

    step: np.ndarray
    velocity_alpha: np.ndarray
    measurement_delay: int
    resolution: np.ndarray
    lag_decay: np.ndarray
    lag_mean: np.ndarray
    actuator_delay: int
    measured_delays: np.ndarray
    actuated_delays: np.ndarray

    @classmethod
    def of(cls, measurements: Sequence[Measurement], actuators: Sequence[Actuator], ts_s: float):
        """Filter and lag coefficients at the sampling period ``ts_s`` (s)."""

        def decay(hz: float | None) -> float:
            return 0.0 if hz is None else math.exp(-2.0 * math.pi * hz * ts_s)

        alpha = np.array([decay(m.velocity_filter_hz) for m in measurements])
        lag = np.array([decay(a.bandwidth_hz) for a in actuators])
        # the mean of y(t) = u + (y0 - u) exp(-t/tau) over one sample is u + (y0 - u)*mean
        tau = np.array([0.0 if a.bandwidth_hz is None else 1 / (2 * math.pi * a.bandwidth_hz)
                        for a in actuators])  # fmt: skip
        mean = np.where(tau > 0, tau / ts_s * (1.0 - lag), 0.0)
        m_delays = np.array([m.delay_samples for m in measurements], dtype=int)
        a_delays = np.array([a.delay_samples for a in actuators], dtype=int)
        return cls(
            step=np.array([m.encoder_step for m in measurements]),
            velocity_alpha=alpha,
            measurement_delay=int(m_delays.max(initial=0)),
            resolution=np.array([a.resolution for a in actuators]),
            lag_decay=lag,
            lag_mean=mean,
            actuator_delay=int(a_delays.max(initial=0)),
            measured_delays=m_delays,
            actuated_delays=a_delays,
        )


class _Delay:
    """A per-axis delay line of (n_batch, n_axes) arrays: ``push(x)`` returns x of ``delays``
    samples ago per axis; before the line has filled, the first value pushed (a reading: the
    axis was there) or zero (``zero_first``: a command not yet arrived)."""

    def __init__(self, delays: np.ndarray, longest: int, *, zero_first: bool = False):
        self.delays, self.history = delays, []
        self.longest, self.zero_first = longest, zero_first

    def push(self, value: np.ndarray) -> np.ndarray:
        if self.longest == 0:
            return value
        if not self.history:
            first = np.zeros_like(value) if self.zero_first else np.array(value)
            self.history = [first] * self.longest
        self.history.append(np.array(value))
        if len(self.history) > self.longest + 1:
            self.history.pop(0)
        out = np.empty_like(value)
        for axis, delay in enumerate(self.delays):
            index = max(len(self.history) - 1 - int(delay), 0)
            out[:, axis] = self.history[index][:, axis]
        return out


@dataclass(frozen=True, eq=False)
class _Loop:
    """The sampled loop: measure, disturbance, control, saturate, actuate, hold, integrate."""

    k: np.ndarray
    offset: np.ndarray
    vectors: np.ndarray
    limit: np.ndarray
    sensing: _Sensing
    ts_s: float
    flexible: _Flexible | None = None

    def run(
        self, controller: Controller, disturbance: Disturbance | None, t: np.ndarray, ref: Any
    ) -> dict[str, np.ndarray]:
        """Sample-major logs (n, n_batch, n_axes) of q, dq, u, F (and q_load with a two-mass
        axis)."""
        nb, na = self.k.shape
        n = t.size
        flexible = self.flexible
        keys = ("q", "dq", "u", "F") + (() if flexible is None else ("q_load",))
        logs = {key: np.empty((n, nb, na)) for key in keys}
        qd, dqd, ddqd = (np.ascontiguousarray(a.T) for a in (ref.q, ref.dq, ref.ddq))
        q = np.array(np.broadcast_to(qd[0], (nb, na)))
        v = np.array(np.broadcast_to(dqd[0], (nb, na)))
        controller.reset(nb)
        read = _Reader(self.sensing, self.ts_s, v)
        drive = _Drive(self.sensing, nb, na)
        if flexible is not None:
            flexible.start(q, v)
        for i in range(n):
            logs["q"][i], logs["dq"][i] = q, v
            if flexible is not None:
                logs["q_load"][i] = flexible.load(q)
            q_meas, dq_meas = read(q, v)
            F = (
                np.zeros((nb, na))
                if disturbance is None
                else disturbance(t[i], q, v, qd[i], dqd[i])
            )
            F = np.asarray(F, dtype=float).reshape(nb, na)
            u = np.asarray(controller(t[i], q_meas, dq_meas, qd[i], dqd[i], ddqd[i]), dtype=float)
            u = np.clip(u.reshape(nb, na), -self.limit, self.limit)
            _check_finite(u, "the controller's input", t[i])
            _check_finite(F, "the disturbance", t[i])
            logs["u"][i], logs["F"][i] = u, F
            if i + 1 < n:
                applied = drive(u)
                force = self.k * applied - self.offset - F
                advance_axes(q, v, force, self.vectors, self.ts_s)
                if flexible is not None:
                    flexible.advance(q, v, force)
                _check_bounded(q, v, t[i + 1])
        return logs


class _Reader:
    """What the controller reads at each sample: encoder, differenced velocity, filter, delay."""

    def __init__(self, sensing: _Sensing, ts_s: float, v0: np.ndarray):
        self.sensing, self.ts_s = sensing, ts_s
        self.encoder = sensing.step > 0
        self.unit = np.where(self.encoder, sensing.step, 1.0)
        self.filtered = bool(np.any(sensing.velocity_alpha > 0))
        self.previous: np.ndarray | None = None
        self.velocity = np.array(v0)
        self.delays = tuple(
            _Delay(sensing.measured_delays, sensing.measurement_delay) for _ in range(2)
        )

    def __call__(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q_meas, dq_meas = q, v
        if np.any(self.encoder):
            q_meas = np.where(self.encoder, np.round(q / self.unit) * self.unit, q)
            if self.previous is not None:
                dq_meas = np.where(self.encoder, (q_meas - self.previous) / self.ts_s, v)
            self.previous = q_meas
        if self.filtered:
            alpha = self.sensing.velocity_alpha
            self.velocity = alpha * self.velocity + (1.0 - alpha) * dq_meas
            dq_meas = self.velocity
        if self.sensing.measurement_delay:
            q_meas, dq_meas = self.delays[0].push(q_meas), self.delays[1].push(dq_meas)
        return q_meas, dq_meas


class _Drive:
    """The force a command becomes: resolution, delay, the current loop's mean over a sample."""

    def __init__(self, sensing: _Sensing, nb: int, na: int):
        self.sensing = sensing
        self.quantized = sensing.resolution > 0
        self.unit = np.where(self.quantized, sensing.resolution, 1.0)
        self.lagged = bool(np.any(sensing.lag_decay > 0))
        self.state = np.zeros((nb, na))
        self.delay = _Delay(sensing.actuated_delays, sensing.actuator_delay, zero_first=True)

    def __call__(self, u: np.ndarray) -> np.ndarray:
        if np.any(self.quantized):
            u = np.where(self.quantized, np.round(u / self.unit) * self.unit, u)
        u = self.delay.push(u)
        if not self.lagged:
            return u
        mean = u + (self.state - u) * self.sensing.lag_mean
        self.state = u + (self.state - u) * self.sensing.lag_decay
        return mean


def _check_bounded(q: np.ndarray, v: np.ndarray, t_s: float) -> None:
    """SimulationError naming the time, run and axis where the state left the plausible range."""
    # written as "not (ok)" so that NaN, which fails every comparison, counts as diverged
    bad = ~((np.abs(q) < _MAX_POSITION) & (np.abs(v) < _MAX_VELOCITY))
    if np.any(bad):
        run, axis = np.argwhere(bad)[0]
        raise SimulationError(
            f"simulation diverged at t={t_s:.4f} s: run {run} axis {axis} "
            f"q={q[run, axis]:.3g}, dq={v[run, axis]:.3g}"
        )


def _check_finite(values: np.ndarray, what: str, t_s: float) -> None:
    if not np.all(np.isfinite(values)):
        run, axis = np.argwhere(~np.isfinite(values))[0]
        raise SimulationError(f"{what} is not finite at t={t_s:.4f} s (run {run}, axis {axis})")
