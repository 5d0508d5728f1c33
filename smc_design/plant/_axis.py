"""One robot axis with exact stick-slip friction, in a sampled position loop.

The plant (rad, or m on a linear axis)::

    J q'' + B q' + f + offset = k u

with the friction force ``f``:

* slip (q' != 0): ``f = sign(q') (Fc + (Fs - Fc) exp(-(q'/vs)^2))`` with a Stribeck velocity
  ``vs``, or ``f = Fc sign(q')`` without one (the force drops from the breakaway level Fs to the
  Coulomb level Fc as soon as the axis moves);
* stick (q' = 0): the axis stays exactly at rest while the applied force ``|k u - offset|``
  does not exceed the breakaway level Fs; ``f`` then balances it.

Integration is event-accurate, not a smoothed sign: the drive holds u over each sample (ZOH) and
the motion is advanced by the project's one stick-slip kernel (:mod:`smcid.identify._stickslip`:
closed-form slip between events, exact zero crossings and stick tests, RK4 substeps with
bisection under a Stribeck velocity). The simulated velocity is exactly 0 while stuck.

The loop: at every sample t_n = n Ts the encoder reads the position (quantized to its step, plus
white noise); a PD position loop (or any user loop) computes its output from that reading, the
test signal is added, the sum is saturated and held over [t_n, t_n+1). The log holds what a drive
records: time, the total drive input u, the measured position.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from smcid._common.errors import DataError
from smcid.identify._friction import FrictionCurve
from smcid.identify._stickslip import KERNEL_SIZE, advance, kernel_vector
from smcid.smc_design.plant._ranges import TravelReport, require_inside, travel_report

#: Index of k in a plant vector (after the stick-slip kernel's coefficients).
_K = KERNEL_SIZE


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise DataError(f"{name}={value!r} must be a finite number > 0")
    return value


def _nonnegative(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value >= 0.0):
        raise DataError(f"{name}={value!r} must be a finite number >= 0")
    return value


@dataclass(frozen=True)
class AxisPlant:
    """``J q'' + B q' + f(q') + offset = k u`` with stick-slip friction (see the module notes).

    Attributes
    ----------
    J : float
        Inertia, kg·m² (kg on a linear axis), > 0.
    B : float
        Viscous damping, N·m·s/rad (N·s/m), > 0.
    k : float
        Drive gain, N·m (N) per input unit, > 0.
    Fc : float
        Coulomb (kinetic) friction level, N·m (N), >= 0.
    Fs : float or None
        Breakaway (static) level, >= Fc; None means Fc (no stiction).
    stribeck_velocity : float or None
        Velocity scale vs of the Stribeck drop from Fs to Fc, rad/s (m/s); None for an
        immediate drop.
    offset : float
        Constant force (gravity, a spring preload at the working point), N·m (N).
    joint_range : (float, float) or None
        Position limits, rad (m); runs report their travel against them.
    linear : bool
        A linear axis (m) rather than a revolute one (rad).
    """

    J: float
    B: float
    k: float = 1.0
    Fc: float = 0.0
    Fs: float | None = None
    stribeck_velocity: float | None = None
    offset: float = 0.0
    joint_range: tuple[float, float] | None = None
    linear: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "J", _positive("J", self.J))
        set_(self, "B", _positive("B", self.B))
        set_(self, "k", _positive("k", self.k))
        set_(self, "Fc", _nonnegative("Fc", self.Fc))
        fs = self.Fc if self.Fs is None else _nonnegative("Fs", self.Fs)
        if fs < self.Fc:
            raise DataError(f"Fs={fs!r} must be >= Fc={self.Fc!r} (breakaway above sliding)")
        set_(self, "Fs", fs)
        if self.stribeck_velocity is not None:
            set_(self, "stribeck_velocity", _positive("stribeck_velocity", self.stribeck_velocity))
        offset = float(self.offset)
        if not math.isfinite(offset):
            raise DataError(f"offset={offset!r} must be finite")
        set_(self, "offset", offset)
        if self.joint_range is not None:
            low, high = (float(v) for v in self.joint_range)
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise DataError(f"joint_range={self.joint_range!r} must be finite with low < high")
            set_(self, "joint_range", (low, high))

    @property
    def tau_s(self) -> float:
        """Mechanical time constant J/B, s."""
        return self.J / self.B

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict of every attribute."""
        return {
            "J": self.J,
            "B": self.B,
            "k": self.k,
            "Fc": self.Fc,
            "Fs": self.Fs,
            "stribeck_velocity": self.stribeck_velocity,
            "offset": self.offset,
            "joint_range": None if self.joint_range is None else list(self.joint_range),
            "linear": self.linear,
        }


@dataclass(frozen=True)
class PositionLoop:
    """A PD position loop: ``u = kp (q_ref - q_m) + kd (dq_ref - dq_f)``, in input units.

    ``q_m`` is the encoder reading, ``dq_f`` its backward difference through a first-order
    low-pass at ``derivative_cutoff_hz`` (none when None), as drives filter it.

    Attributes
    ----------
    kp : float
        Input units per rad (per m), >= 0.
    kd : float
        Input units per rad/s (per m/s), >= 0.
    derivative_cutoff_hz : float or None
        Cut-off of the derivative filter, Hz.
    """

    kp: float
    kd: float
    derivative_cutoff_hz: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", _nonnegative("kp", self.kp))
        object.__setattr__(self, "kd", _nonnegative("kd", self.kd))
        if self.derivative_cutoff_hz is not None:
            cutoff = _positive("derivative_cutoff_hz", self.derivative_cutoff_hz)
            object.__setattr__(self, "derivative_cutoff_hz", cutoff)

    @classmethod
    def for_bandwidth(
        cls,
        plant: AxisPlant,
        bandwidth_hz: float,
        *,
        damping: float = 0.7,
        derivative_cutoff_hz: float | None = None,
    ) -> PositionLoop:
        """PD gains placing ``J s² + (B + k kd) s + k kp`` at ω = 2π·bandwidth, ζ = damping."""
        omega = 2.0 * math.pi * _positive("bandwidth_hz", bandwidth_hz)
        kd = max(2.0 * damping * omega * plant.J - plant.B, 0.0) / plant.k
        return cls(plant.J * omega**2 / plant.k, kd, derivative_cutoff_hz)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {"kp": self.kp, "kd": self.kd, "derivative_cutoff_hz": self.derivative_cutoff_hz}


#: A user loop: ``loop(t_s, q_measured, q_ref) -> u`` (input units), called once per sample.
UserLoop = Callable[[float, float, float], float]


@dataclass(frozen=True, eq=False)
class AxisRun:
    """One simulated run; every series has shape (n,) (or (n_batch, n) for a batch).

    Attributes
    ----------
    t_s : sample times, s.
    u : total drive input held from each sample to the next (loop + test signal), input units.
    q, v : true position (rad, m) and velocity (rad/s, m/s) at the samples.
    q_meas : encoder reading (quantized, plus noise), rad (m).
    q_ref : the loop's reference relative to the start position, rad (m) (None in open loop).
    plant : the simulated axis.  seeds : the noise seeds.
    encoder_step, noise_std : measurement settings, rad (m).
    """

    t_s: np.ndarray
    u: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_meas: np.ndarray
    q_ref: np.ndarray | None
    plant: AxisPlant
    seeds: tuple[int, ...]
    encoder_step: float
    noise_std: float
    loop: PositionLoop | None = field(default=None)

    @property
    def n_batch(self) -> int | None:
        """Number of runs of a batch, or None for one run."""
        return None if self.q.ndim == 1 else int(self.q.shape[0])

    def run(self, index: int) -> AxisRun:
        """Run ``index`` of a batch as a single run."""
        if self.n_batch is None:
            raise DataError("run(index) applies to a batch; this is a single run")
        return AxisRun(
            t_s=self.t_s,
            u=self.u[index],
            q=self.q[index],
            v=self.v[index],
            q_meas=self.q_meas[index],
            q_ref=self.q_ref,
            plant=self.plant,
            seeds=(self.seeds[index],),
            encoder_step=self.encoder_step,
            noise_std=self.noise_std,
            loop=self.loop,
        )

    @property
    def rest_share(self) -> np.ndarray | float:
        """Share of the samples at which the axis is stuck (velocity exactly 0)."""
        share = np.mean(self.v == 0.0, axis=-1)
        return float(share) if np.ndim(share) == 0 else share

    def travel(self, name: str = "axis") -> TravelReport:
        """The run's extremes (over the batch) against the plant's joint range.

        Raises
        ------
        DataError
            The plant has no joint range.
        """
        if self.plant.joint_range is None:
            raise DataError("the plant has no joint_range to report the travel against")
        q = np.asarray(self.q).reshape(1, -1)
        return travel_report(q, [self.plant.joint_range], [name])

    def log_columns(self) -> dict[str, np.ndarray]:
        """What a drive logs, for one run: ``time_s``, ``u`` and the measured ``q``."""
        if self.n_batch is not None:
            raise DataError("log_columns() applies to a single run; use run(index) first")
        return {"time_s": self.t_s, "u": self.u, "q": self.q_meas}


@numba.njit(cache=True)
def _measure(q, step, noise):
    if step > 0.0:
        q = step * math.floor(q / step + 0.5)
    return q + noise


@numba.njit(cache=True)
def _run_pd(q0, u_test, q_ref, dq_ref, noise, plant_vec, loop_vec, ts, out_q, out_v, out_u, out_m):
    """The sampled PD loop for every run of a batch; outputs (n_batch, n) written in place."""
    k, offset, step, u_limit = (
        plant_vec[_K],
        plant_vec[_K + 1],
        plant_vec[_K + 2],
        plant_vec[_K + 3],
    )
    kp, kd, alpha, closed = loop_vec[0], loop_vec[1], loop_vec[2], loop_vec[3]
    n_batch, n = noise.shape
    for b in range(n_batch):
        q, v = q0[b], 0.0
        m_prev, dq_f = 0.0, 0.0
        for i in range(n):
            out_q[b, i] = q
            out_v[b, i] = v
            m = _measure(q, step, noise[b, i])
            out_m[b, i] = m
            dq_raw = 0.0 if i == 0 else (m - m_prev) / ts
            dq_f = alpha * dq_f + (1.0 - alpha) * dq_raw
            m_prev = m
            u = u_test[i]
            if closed > 0.0:
                u += kp * (q0[b] + q_ref[i] - m) + kd * (dq_ref[i] - dq_f)
            u = min(max(u, -u_limit), u_limit)
            out_u[b, i] = u
            q, v = advance(q, v, k * u - offset, plant_vec, ts)


def _plant_vector(plant: AxisPlant, encoder_step: float, u_limit: float) -> np.ndarray:
    """The stick-slip kernel's coefficients (offset 0: the loops subtract it from the applied
    force), then k, offset, encoder step and input limit."""
    curve = FrictionCurve(
        Fc_pos=plant.Fc,
        Fc_neg=plant.Fc,
        Fv_pos=plant.B,
        Fv_neg=plant.B,
        Fs_pos=plant.Fs,
        Fs_neg=plant.Fs,
        vs=plant.stribeck_velocity,
        delta=2.0,
    )
    extras = [plant.k, plant.offset, encoder_step, u_limit]
    return np.concatenate([kernel_vector(plant.J, curve), extras])


def _series(value: Any, n: int, name: str, default: float = 0.0) -> np.ndarray:
    if value is None:
        return np.full(n, default)
    arr = np.array(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise DataError(f"{name} must be {n} finite samples, got shape {arr.shape}")
    return arr


def simulate_axis_batch(
    plant: AxisPlant,
    u_test: Any,
    *,
    fs_hz: float = 1000.0,
    loop: PositionLoop | UserLoop | None = None,
    q_ref: Any = None,
    dq_ref: Any = None,
    q0: float = 0.0,
    encoder_step: float = 0.0,
    noise_std: float = 0.0,
    seeds: Sequence[int] = (0,),
    u_limit: float = math.inf,
    strict_range: bool = False,
) -> AxisRun:
    """Simulate the axis once per seed (the seeds draw the encoder noise); series (n_batch, n).

    Parameters
    ----------
    plant : AxisPlant
        The simulated axis.
    u_test : array_like
        Test signal added to the loop's output, input units, shape (n,); the whole drive input
        in open loop (``loop=None``).
    fs_hz : float
        Sample rate of the loop and the log, Hz.
    loop : PositionLoop or callable, optional
        The position loop: a :class:`PositionLoop` (compiled) or ``loop(t_s, q_meas, q_ref)``
        returning input units (called once per sample; a callable may have a ``reset()``).
    q_ref, dq_ref : array_like, optional
        Reference position relative to ``q0`` (rad, m; the loop tracks ``q0 + q_ref``; default
        0, a hold) and velocity (rad/s, m/s; default 0) at the samples.
    q0 : float or array_like
        Start position, rad (m), one for all runs or one per seed; the axis starts at rest.
    encoder_step : float
        Encoder resolution, rad (m); 0 for none.
    noise_std : float
        Std of white noise added to the encoder reading, rad (m).
    seeds : sequence of int
        One run per seed.
    u_limit : float
        Saturation of the drive input, input units.
    strict_range : bool
        Raise SimulationError when a run leaves the plant's joint range (otherwise
        :meth:`AxisRun.travel` reports it).

    Returns
    -------
    AxisRun

    Raises
    ------
    DataError
        Bad options or series.
    SimulationError
        ``strict_range`` and a run left the joint range.
    """
    fs_hz = _positive("fs_hz", fs_hz)
    u = np.array(u_test, dtype=float)
    if u.ndim != 1 or u.size < 2 or not np.all(np.isfinite(u)):
        raise DataError(f"u_test must be a 1-D series of >= 2 finite samples, got {u.shape}")
    n = u.size
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise DataError("seeds is empty; give at least one")
    starts = np.array(np.broadcast_to(np.asarray(q0, dtype=float), (len(seeds),)))
    if not np.all(np.isfinite(starts)):
        raise DataError(f"q0={q0!r} must be finite")
    ref = _series(q_ref, n, "q_ref")
    dref = _series(dq_ref, n, "dq_ref")
    step = _nonnegative("encoder_step", encoder_step)
    sigma = _nonnegative("noise_std", noise_std)
    limit = float(u_limit)
    if not limit > 0.0:
        raise DataError(f"u_limit={u_limit!r} must be > 0")
    noise = np.stack([sigma * np.random.default_rng(s).standard_normal(n) for s in seeds])
    plant_vec = _plant_vector(plant, step, limit)
    out = {key: np.empty((len(seeds), n)) for key in ("q", "v", "u", "m")}
    ts = 1.0 / fs_hz
    if loop is None or isinstance(loop, PositionLoop):
        _run_pd(starts, u, ref, dref, noise, plant_vec, _loop_vector(loop, fs_hz), ts,
                out["q"], out["v"], out["u"], out["m"])  # fmt: skip
    else:
        for b in range(len(seeds)):
            _run_user_loop(loop, float(starts[b]), u, ref, noise[b], plant_vec, ts, out, b)
    run = AxisRun(
        t_s=np.arange(n) * ts,
        u=out["u"],
        q=out["q"],
        v=out["v"],
        q_meas=out["m"],
        q_ref=None if loop is None else ref,
        plant=plant,
        seeds=seeds,
        encoder_step=step,
        noise_std=sigma,
        loop=loop if isinstance(loop, PositionLoop) else None,
    )
    if strict_range and plant.joint_range is not None:
        require_inside(run.travel(), "the simulated run")
    return run


def simulate_axis(plant: AxisPlant, u_test: Any, *, seed: int = 0, **options: Any) -> AxisRun:
    """One run of :func:`simulate_axis_batch` (same options); series of shape (n,).

    Parameters
    ----------
    plant : AxisPlant
        The simulated axis.
    u_test : array_like
        Test signal added to the loop's output, input units, shape (n,).
    seed : int
        Seed of the encoder noise.
    **options
        Keyword options of :func:`simulate_axis_batch` (``fs_hz``, ``loop``, ``q_ref``,
        ``q0``, ``encoder_step``, ...), except ``seeds``.

    Returns
    -------
    AxisRun
        The run; series of shape (n,).
    """
    return simulate_axis_batch(plant, u_test, seeds=(seed,), **options).run(0)


def _loop_vector(loop: PositionLoop | None, fs_hz: float) -> np.ndarray:
    if loop is None:
        return np.zeros(4)
    cutoff = loop.derivative_cutoff_hz
    alpha = 0.0 if cutoff is None else math.exp(-2.0 * math.pi * cutoff / fs_hz)
    return np.array([loop.kp, loop.kd, alpha, 1.0])


def _run_user_loop(
    loop: UserLoop,
    q0: float,
    u_test: np.ndarray,
    q_ref: np.ndarray,
    noise: np.ndarray,
    plant_vec: np.ndarray,
    ts: float,
    out: dict[str, np.ndarray],
    b: int,
) -> None:
    """The sampled loop with a Python user loop (one call per sample)."""
    reset = getattr(loop, "reset", None)
    if callable(reset):
        reset()
    k, offset, step, limit = plant_vec[_K], plant_vec[_K + 1], plant_vec[_K + 2], plant_vec[_K + 3]
    q, v = q0, 0.0
    for i in range(u_test.size):
        out["q"][b, i], out["v"][b, i] = q, v
        m = _measure(q, step, noise[i])
        out["m"][b, i] = m
        u = float(loop(i * ts, m, q0 + float(q_ref[i]))) + float(u_test[i])
        if not math.isfinite(u):
            raise DataError(f"the user loop returned u={u!r} at sample {i}")
        u = min(max(u, -limit), limit)
        out["u"][b, i] = u
        q, v = advance(q, v, k * u - offset, plant_vec, ts)


# ---- many independent axes at once (a controller over several axes, Monte-Carlo batches) ------
def plant_vectors(plants: Sequence[Sequence[AxisPlant]]) -> np.ndarray:
    """The coefficients of ``plants[b][a]`` (run b, axis a), shape (n_batch, n_axes, 14)."""
    return np.array([[_plant_vector(p, 0.0, math.inf) for p in row] for row in plants])


@numba.njit(cache=True)
def advance_axes(q, v, force, plant_vecs, h):
    """Advance every axis of every run over h s under its constant applied force, in place.

    ``q``, ``v``, ``force`` (the applied force ``k u - offset`` minus any external load) have
    shape (n_batch, n_axes); ``plant_vecs`` is :func:`plant_vectors`' array. Stick and slip
    events are exact, as in :func:`simulate_axis_batch`.
    """
    for b in range(q.shape[0]):
        for a in range(q.shape[1]):
            q[b, a], v[b, a] = advance(q[b, a], v[b, a], force[b, a], plant_vecs[b, a], h)
