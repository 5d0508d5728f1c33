"""The axis simulated with a smoothed friction sign: the cost the output-error fit descends.

The exact stick-slip simulation (:mod:`smcid.identify._stickslip`) makes the position error a
piecewise-smooth function of the parameters: every stop and breakaway moves in time with them,
and a gradient method stalls on the kinks, far from the best fit (a homotopy is the usual cure,
Allgower & Georg, *Numerical Continuation Methods*, 1990). The output-error fit of
:mod:`smcid.identify._output_error` descends this smoothed model instead::

    J q'' + offset + Fv± q' + Fc± tanh(q' / eps) = f

with ``eps`` a small fraction of the log's speeds (:data:`SMOOTH_SPEED_FRACTION`), integrated by
the trapezoidal rule (A-stable, second order; the implicit step solved by Newton iterations)
on substeps short enough for the tanh's slope; its result is then scored with the exact
stick-slip simulation. At rest the smoothed axis creeps at a speed of order ``eps``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: The smoothing speed eps as a fraction of the log's RMS speed.
SMOOTH_SPEED_FRACTION = 1e-2
#: Most substeps a sample (the tanh's slope sets them: h Fc / (J eps) <= 1).
MAX_SUBSTEPS = 50
#: Newton iterations of each implicit trapezoidal step.
_NEWTON = 4


@numba.njit(cache=True)
def _friction(v, fc_pos, fc_neg, fv_pos, fv_neg, offset, eps):  # pragma: no cover (compiled)
    s = math.tanh(v / eps)
    slope = (1.0 - s * s) / eps
    if v >= 0.0:
        return offset + fv_pos * v + fc_pos * s, fv_pos + fc_pos * slope
    return offset + fv_neg * v + fc_neg * s, fv_neg + fc_neg * slope


@numba.njit(cache=True)
def _batch(force, vec, eps, ts, sub, q0, v0, out):  # pragma: no cover (compiled)
    J, fc_pos, fc_neg, fv_pos, fv_neg, offset = vec[0], vec[1], vec[2], vec[3], vec[4], vec[5]
    h = ts / sub
    for b in range(force.shape[0]):
        q, v = q0[b], v0[b]
        for i in range(force.shape[1]):
            out[b, i] = q
            f = force[b, i]
            for _ in range(sub):
                f0, _d = _friction(v, fc_pos, fc_neg, fv_pos, fv_neg, offset, eps)
                x = v
                for _k in range(_NEWTON):
                    f1, d1 = _friction(x, fc_pos, fc_neg, fv_pos, fv_neg, offset, eps)
                    g = J * (x - v) - 0.5 * h * (2.0 * f - f0 - f1)
                    x -= g / (J + 0.5 * h * d1)
                q += 0.5 * h * (v + x)
                v = x


def smoothing_speed(y: np.ndarray, fs_hz: float) -> float:
    """The smoothing speed eps of a position record: :data:`SMOOTH_SPEED_FRACTION` of its RMS
    speed (rad/s or m/s, > 0)."""
    speed = float(np.sqrt(np.mean(np.diff(np.asarray(y, dtype=float)) ** 2))) * fs_hz
    return max(SMOOTH_SPEED_FRACTION * speed, 1e-300)


def substeps(vec: np.ndarray, eps: float, ts_s: float) -> int:
    """Substeps a sample for the kernel vector ``vec`` (J first, then Fc+, Fc-)."""
    stiffness = ts_s * max(abs(vec[1]), abs(vec[2])) / (vec[0] * eps)
    return int(min(max(math.ceil(stiffness), 1), MAX_SUBSTEPS))


def simulate_smooth_batch(
    force: np.ndarray, vec: np.ndarray, *, eps: float, ts_s: float, sub: int,
    q0: np.ndarray, v0: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Positions of a batch of windows, shape of ``force`` (n_batch, n): ``q[b, i]`` before
    ``force[b, i]`` acts, from ``q0[b]``, ``v0[b]``.

    Parameters
    ----------
    force : numpy.ndarray
        Held force of each window and sample, the unit of the friction levels.
    vec : numpy.ndarray
        :func:`smcid.identify._stickslip.kernel_vector` (its Stribeck entries are not used).
    eps : float
        Smoothing speed, rad/s or m/s (> 0).
    ts_s : float
        Sample time, s.
    sub : int
        Substeps a sample (:func:`substeps`).
    q0, v0 : numpy.ndarray
        Initial positions and velocities, shape (n_batch,).

    Returns
    -------
    numpy.ndarray
        Positions, shape (n_batch, n).
    """
    f = np.ascontiguousarray(np.atleast_2d(force), dtype=float)
    out = np.empty_like(f)
    _batch(
        f, np.ascontiguousarray(vec, dtype=float), float(eps), float(ts_s), int(sub),
        np.ascontiguousarray(q0, dtype=float), np.ascontiguousarray(v0, dtype=float), out,
    )  # fmt: skip
    return out
