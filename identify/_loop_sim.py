"""A model of one axis simulated in its position loop, driven by the logged reference.

At every sample n the controller (:class:`~smcid.identify._controller.Controller`) reads the
simulated position ``q[n]`` and the reference ``r[n]`` and commands ``u[n]``, which the drive
holds over ``[t_n, t_n+1)`` (ZOH) while the axis ``J q'' + F(q') = k u`` moves under its friction
curve ``F`` (exact stick-slip, :func:`smcid.identify._stickslip.advance`). The simulated
position is noise-free, so everything computed from it is independent of the log's
measurement noise and drive disturbances: that is what makes it an instrument
(:mod:`smcid.identify._idim_iv`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from smcid._common.errors import SimulationError

from ._controller import Controller
from ._friction import FrictionCurve
from ._stickslip import advance, kernel_vector

#: The simulation is stopped as diverged when |q - r| exceeds this many times the reference's
#: peak-to-peak range plus its peak (a loop that runs away, not one that tracks loosely).
DIVERGED_RANGES = 1e3


@dataclass(frozen=True)
class LoopRun:
    """A closed-loop simulation.

    Attributes
    ----------
    position : numpy.ndarray
        Simulated position at the samples, rad (m).
    input : numpy.ndarray
        The controller's output at the samples, the drive's input unit.
    """

    position: np.ndarray
    input: np.ndarray


@numba.njit(cache=True, inline="always")
def _law(state, r, y, law, fs):  # pragma: no cover (compiled)
    """The controller's output for reference ``r`` and measurement ``y`` at one sample,
    before the delay; ``state`` (integral, y[n-1], y[n-2], r[n-1], r[n-2], low-passed dy,
    low-passed dr) is updated."""
    kp, ki_ts, kd, on_error, kind, a, u_min, u_max = law[:8]
    e = r - y
    state[0] += e
    if kind == 0.0:
        dy, dr = (y - state[1]) * fs, (r - state[3]) * fs
    elif kind == 1.0:
        dy, dr = 0.5 * (y - state[2]) * fs, 0.5 * (r - state[4]) * fs
    else:
        state[5] = a * state[5] + (1.0 - a) * (y - state[1]) * fs
        state[6] = a * state[6] + (1.0 - a) * (r - state[3]) * fs
        dy, dr = state[5], state[6]
    state[2], state[1] = state[1], y
    state[4], state[3] = state[3], r
    u = kp * e + ki_ts * state[0] + kd * (on_error * dr - dy)
    return min(max(u, u_min), u_max)


@numba.njit(cache=True)
def _start(y0, r0):  # pragma: no cover (compiled)
    """The law's state before the first sample: the signals at their first value."""
    state = np.zeros(7)
    state[1] = state[2] = y0
    state[3] = state[4] = r0
    return state


@numba.njit(cache=True)
def _loop(reference, law, vec, k, ts, q0, v0, limit, out_q, out_u):  # pragma: no cover
    """The sample loop (compiled); returns how many samples ran before any divergence."""
    d = int(law[8])
    fs = 1.0 / ts
    ring = np.zeros(d + 1)
    state = _start(q0, reference[0])
    q, v = q0, v0
    first = 0.0
    for i in range(reference.size):
        y = q
        out_q[i] = y
        if not abs(y - reference[i]) <= limit:
            return i
        u = _law(state, reference[i], y, law, fs)
        if i == 0:
            first = u
        ring[i % (d + 1)] = u
        u = ring[(i - d) % (d + 1)] if i >= d else first
        out_u[i] = u
        q, v = advance(q, v, k * u, vec, ts)
    return reference.size


@numba.njit(cache=True)
def _replay(reference, position, law, ts, out_u):  # pragma: no cover (compiled)
    """The law's output for a logged position (no simulation)."""
    d = int(law[8])
    fs = 1.0 / ts
    state = _start(position[0], reference[0])
    first = 0.0
    for i in range(reference.size):
        u = _law(state, reference[i], position[i], law, fs)
        if i == 0:
            first = u
        out_u[i] = u
    if d:
        out_u[d:] = out_u[: out_u.size - d].copy()
        out_u[:d] = first


def replay_law(
    controller: Controller, reference: np.ndarray, position: np.ndarray, *, fs_hz: float
) -> np.ndarray:
    """The controller's output for a logged ``position`` and ``reference`` (rad or m), as the
    compiled loop computes it: :meth:`Controller.output` in one pass, no temporaries."""
    r = np.ascontiguousarray(reference, dtype=float)
    y = np.ascontiguousarray(position, dtype=float)
    u = np.empty(r.size)
    _replay(r, y, controller.kernel_vector(fs_hz), 1.0 / fs_hz, u)
    return u


def simulate_loop(
    J: float,
    curve: FrictionCurve,
    controller: Controller,
    reference: np.ndarray,
    *,
    k: float = 1.0,
    fs_hz: float,
    q0: float | None = None,
    v0: float = 0.0,
) -> LoopRun:
    """Simulate ``J q'' + F(q') = k u`` under ``controller`` tracking ``reference``.

    Parameters
    ----------
    J : float
        Inertia, kg·m² (kg), per unit input when k = 1; > 0.
    curve : FrictionCurve
        Friction F(q') in the units of k·u.
    controller : Controller
        The position loop, its gains in input units per rad (m).
    reference : numpy.ndarray
        Position reference at the samples, rad (m).
    k : float
        Drive gain from u to force.
    fs_hz : float
        Sampling rate, Hz.
    q0, v0 : float
        State at the first sample, rad and rad/s (m, m/s); q0 defaults to the first reference.

    Returns
    -------
    LoopRun
        Position and controller output at the samples.

    Raises
    ------
    SimulationError
        The loop runs away (the model is unstable under this controller): names the time.
    """
    r = np.ascontiguousarray(reference, dtype=float)
    start = float(r[0]) if q0 is None else float(q0)
    vec = kernel_vector(J, curve)
    law = controller.kernel_vector(fs_hz)
    span = float(np.ptp(r)) + float(np.max(np.abs(r)))
    limit = DIVERGED_RANGES * max(span, abs(start), 1e-12)
    q = np.empty(r.size)
    u = np.empty(r.size)
    ran = _loop(r, law, vec, float(k), 1.0 / fs_hz, start, float(v0), limit, q, u)
    if ran < r.size or not (np.all(np.isfinite(q)) and np.all(np.isfinite(u))):
        at = min(ran, r.size - 1)
        raise SimulationError(
            f"the model (J={J:.4g}, B={curve.Fv_pos:.4g}) in the described loop runs away at "
            f"t = {at / fs_hz:.6g} s from the log's start: the controller's gains, sign or "
            f"units do not describe this loop"
        )
    return LoopRun(position=q, input=u)


def tracking_rms(reference: np.ndarray, position: np.ndarray) -> float:
    """RMS of ``reference - position`` (rad or m)."""
    error = np.asarray(reference, dtype=float) - np.asarray(position, dtype=float)
    return math.sqrt(float(np.mean(error**2))) if error.size else 0.0
