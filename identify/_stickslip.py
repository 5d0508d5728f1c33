"""Exact stick-slip motion of one axis under a force held over each sample (ZOH).

The axis (rad, or m on a linear axis)::

    J q'' + F(q') = f

with the applied force ``f`` constant over each sample and the general friction curve ``F`` of
:class:`~smcid.identify.FrictionCurve` (docs/method.md §1)::

    F(v) = offset + Fv± v + sign(v) (Fc± + (Fs± - Fc±) exp(-|v / vs|^delta)),   v != 0

At rest the axis stays exactly at rest while ``f`` is inside the holding range
``[offset - Fs-, offset + Fs+]``; friction then balances it. Outside it breaks away towards the
side it was pushed.

Integration is event-accurate, not a smoothed sign. Where a direction has no Stribeck rise
(``vs`` absent, or ``Fs = Fc`` there) the slip motion is in closed form: an exponential towards
the steady velocity ``(f - offset - d Fc) / Fv``, or a constant acceleration when ``Fv = 0``;
the instant the velocity reaches zero is solved exactly, the stick condition is tested there and
the motion goes on (stuck, or breaking away either way) for the rest of the sample. With a
Stribeck rise the slip is integrated by RK4 substeps (:data:`STRIBECK_SUBSTEPS` a sample) with
the friction direction held, and a zero crossing is located by bisection on the RK4 step. Either
way the velocity is exactly 0 while stuck.

The coefficients travel as one float vector (:func:`kernel_vector`) so that the compiled loops
take many axes, or many parameter draws, at once: :func:`advance` moves one axis over one held
sample (the step a closed loop calls), :func:`simulate_held` runs a whole input sequence (open
loop) and :func:`simulate_held_batch` a batch of them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._friction import FrictionCurve

#: RK4 substeps per sample where the friction has a Stribeck rise.
STRIBECK_SUBSTEPS = 10
#: Bisection steps locating a zero crossing inside an RK4 substep (2^-50 of the substep).
_BISECTION_STEPS = 50
#: Stick and slip events a held sample can hold: a stop and one breakaway, with room to spare.
_MAX_EVENTS = 6
#: Length of :func:`kernel_vector`'s array.
KERNEL_SIZE = 10
# The vector's layout.
_J, _FC_POS, _FC_NEG, _FV_POS, _FV_NEG, _OFFSET, _FS_POS, _FS_NEG, _VS, _DELTA = range(KERNEL_SIZE)


def kernel_vector(J: float, curve: FrictionCurve) -> np.ndarray:
    """The kernel's coefficients of an axis of inertia ``J`` and friction ``curve``.

    Parameters
    ----------
    J : float
        Inertia, kg·m² (kg on a linear axis), > 0.
    curve : FrictionCurve
        Friction force against velocity, in the force unit of ``f``.

    Returns
    -------
    numpy.ndarray
        Shape (:data:`KERNEL_SIZE`,): J, Fc+, Fc-, Fv+, Fv-, offset, Fs+, Fs-, vs (0 without a
        Stribeck term), delta.

    Raises
    ------
    ValueError
        ``J`` is not a finite number > 0.
    """
    J = float(J)
    if not (math.isfinite(J) and J > 0.0):
        raise ValueError(f"J={J!r} must be a finite number > 0")
    return np.array(
        [
            J,
            curve.Fc_pos,
            curve.Fc_neg,
            curve.Fv_pos,
            curve.Fv_neg,
            curve.offset,
            curve.static_pos,
            curve.static_neg,
            0.0 if curve.vs is None else curve.vs,
            curve.delta,
        ],
        dtype=float,
    )


@numba.njit(cache=True, inline="always")
def _closed_form(q, v, force, direction, J, fc, fv, offset, h):
    """Slip over at most h s with the friction direction held and no Stribeck rise.

    Returns ``(q, v, used, stopped)``: the state after ``used`` s; ``stopped`` when the velocity
    reached exactly zero at that instant (then ``used <= h``).
    """
    drive = force - offset - direction * fc
    if fv > 0.0:
        tau = J / fv
        vss = drive / fv
        if vss * direction < 0.0:
            # v(t) = vss + (v - vss) exp(-t/tau) reaches 0 at t = tau log(1 - v/vss)
            t_stop = tau * math.log1p(-v / vss)
            if t_stop < h:
                # exp(-t_stop/tau) = -vss / (v - vss): the position in closed form
                return q + vss * t_stop + tau * v, 0.0, t_stop, True
        e = math.exp(-h / tau)
        return q + vss * h + (v - vss) * tau * (1.0 - e), vss + (v - vss) * e, h, False
    accel = drive / J
    if accel * direction < 0.0:
        t_stop = -v / accel
        if t_stop < h:
            return q + 0.5 * v * t_stop, 0.0, t_stop, True
    return q + v * h + 0.5 * accel * h * h, v + accel * h, h, False


@numba.njit(cache=True, inline="always")
def _stribeck_accel(v, force, direction, J, fc, fv, fs, offset, vs, delta):
    x = abs(v / vs)
    if delta == 2.0:
        shape = math.exp(-x * x)
    elif delta == 1.0:
        shape = math.exp(-x)
    else:
        shape = math.exp(-(x**delta))
    return (force - offset - fv * v - direction * (fc + (fs - fc) * shape)) / J


@numba.njit(cache=True)
def _rk4(q, v, force, direction, J, fc, fv, fs, offset, vs, delta, h):
    """One RK4 step of the slip dynamics with the friction direction held."""
    a1 = _stribeck_accel(v, force, direction, J, fc, fv, fs, offset, vs, delta)
    v2 = v + 0.5 * h * a1
    a2 = _stribeck_accel(v2, force, direction, J, fc, fv, fs, offset, vs, delta)
    v3 = v + 0.5 * h * a2
    a3 = _stribeck_accel(v3, force, direction, J, fc, fv, fs, offset, vs, delta)
    v4 = v + h * a3
    a4 = _stribeck_accel(v4, force, direction, J, fc, fv, fs, offset, vs, delta)
    q_new = q + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
    v_new = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_new, v_new


@numba.njit(cache=True)
def _stribeck_slip(q, v, force, direction, J, fc, fv, fs, offset, vs, delta, h, sub):
    """Slip over at most h s by RK4 substeps of ``sub`` s; ``(q, v, used, stopped)`` as
    :func:`_closed_form`."""
    t = 0.0
    while t < h * (1.0 - 1e-12):
        dt = min(sub, h - t)
        q_new, v_new = _rk4(q, v, force, direction, J, fc, fv, fs, offset, vs, delta, dt)
        if v_new * direction > 0.0:
            q, v = q_new, v_new
            t += dt
            continue
        lo, hi = 0.0, dt
        for _ in range(_BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            _, v_mid = _rk4(q, v, force, direction, J, fc, fv, fs, offset, vs, delta, mid)
            if v_mid * direction > 0.0:
                lo = mid
            else:
                hi = mid
        q, _ = _rk4(q, v, force, direction, J, fc, fv, fs, offset, vs, delta, hi)
        return q, 0.0, t + hi, True
    return q, v, h, False


@numba.njit(cache=True)
def advance(q, v, force, vec, h):
    """Advance one axis over h s under the constant applied force ``force``.

    Parameters
    ----------
    q, v : float
        Position (rad, m) and velocity (rad/s, m/s) at the start.
    force : float
        Applied force over the interval (drive force minus any external load), the unit of the
        friction levels.
    vec : numpy.ndarray
        :func:`kernel_vector` (only its first :data:`KERNEL_SIZE` entries are read).
    h : float
        Duration, s (one sample of a ZOH loop).

    Returns
    -------
    (float, float)
        Position and velocity after h s; the velocity is exactly 0 while stuck.
    """
    J = vec[_J]
    offset, vs, delta = vec[_OFFSET], vec[_VS], vec[_DELTA]
    sub = h / STRIBECK_SUBSTEPS
    remaining = h
    for _ in range(_MAX_EVENTS):
        if v == 0.0:
            if offset - vec[_FS_NEG] <= force <= offset + vec[_FS_POS]:
                return q, 0.0
            direction = 1.0 if force > offset else -1.0
        else:
            direction = 1.0 if v > 0.0 else -1.0
        if direction > 0.0:
            fc, fv, fs = vec[_FC_POS], vec[_FV_POS], vec[_FS_POS]
        else:
            fc, fv, fs = vec[_FC_NEG], vec[_FV_NEG], vec[_FS_NEG]
        if vs > 0.0 and fs > fc:
            q, v, used, stopped = _stribeck_slip(
                q, v, force, direction, J, fc, fv, fs, offset, vs, delta, remaining, sub
            )
        else:
            q, v, used, stopped = _closed_form(q, v, force, direction, J, fc, fv, offset, remaining)
        if not stopped:
            return q, v
        remaining -= used
        if remaining <= 0.0:
            return q, 0.0
    return q, v


@numba.njit(cache=True)
def _held_loop(force, vec, ts, q0, v0, out_q, out_v):
    q, v = q0, v0
    for i in range(force.size):
        out_q[i] = q
        out_v[i] = v
        q, v = advance(q, v, force[i], vec, ts)


@numba.njit(cache=True)
def _held_batch_loop(force, vecs, ts, q0, v0, out_q, out_v):
    for b in range(force.shape[0]):
        _held_loop(force[b], vecs[b], ts, q0[b], v0[b], out_q[b], out_v[b])


def simulate_held(
    force: np.ndarray, vec: np.ndarray, *, ts_s: float, q0: float = 0.0, v0: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity at the samples of an axis driven by a held force sequence.

    Parameters
    ----------
    force : numpy.ndarray
        Applied force held over each sample, shape (n,), the unit of the friction levels.
    vec : numpy.ndarray
        :func:`kernel_vector`.
    ts_s : float
        Sample time, s.
    q0, v0 : float
        State at sample 0, rad and rad/s (m, m/s).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``q[i]``, ``v[i]``: the state at sample i, before ``force[i]`` acts (so ``q[0] = q0``).
    """
    f = np.ascontiguousarray(force, dtype=float)
    q = np.empty(f.size)
    v = np.empty(f.size)
    _held_loop(f, np.ascontiguousarray(vec, dtype=float), float(ts_s), float(q0), float(v0), q, v)
    return q, v


def simulate_held_batch(
    force: np.ndarray, vecs: np.ndarray, *, ts_s: float, q0: object = 0.0, v0: object = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`simulate_held` for a batch: ``force`` (n_batch, n), ``vecs`` (n_batch,
    :data:`KERNEL_SIZE`) or one vector for all, ``q0``, ``v0`` scalars or (n_batch,).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Positions and velocities, shape (n_batch, n).
    """
    f = np.ascontiguousarray(np.atleast_2d(force), dtype=float)
    nb = f.shape[0]
    vv = np.ascontiguousarray(np.broadcast_to(vecs, (nb, np.shape(vecs)[-1])), dtype=float)
    starts = np.ascontiguousarray(np.broadcast_to(np.asarray(q0, dtype=float), (nb,)))
    speeds = np.ascontiguousarray(np.broadcast_to(np.asarray(v0, dtype=float), (nb,)))
    q = np.empty_like(f)
    v = np.empty_like(f)
    _held_batch_loop(f, vv, float(ts_s), starts, speeds, q, v)
    return q, v
