"""Sampled-data facts of one axis under a held input (docs/method.md §9.3, §9.4, §9.10, §9.11).

Over one controller period ``Ts`` with the input held, the velocity of ``J q'' + B q' = k u``
obeys ``v[n+1] = a·v[n] + g·u[n]`` with ``a = exp(-B·Ts/J)`` and ``g = (k/B)(1 - a)`` (the
ZOH-exact response of docs/method.md §4.1). Near the switching line ``s`` moves like the
velocity (the ``c·e`` part changes one order slower), so every sampled-data rule of the design
follows from ``a`` and ``g``:

* a relay ±M about the load cycles with amplitude ``g·M/(1 + a)`` (§9.3);
* a gain ``G`` on ``s`` gives the pole ``a - g·G``: stable below ``(1 + a)/g`` (§9.4) and free
  of per-sample sign alternation below the dead-beat gain ``a/g`` (§9.10);
* with a load estimate integrating ``s`` (``w[n+1] = w[n] - ki·Ts·s[n]``) the pair (s, w) has
  the characteristic polynomial ``z² - (1 + p)z + p + g·ki·Ts`` with ``p = a - g·G`` (§9.11).

Every worst case is taken over the corners of the design box the caller passes.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Sequence

import numpy as np

#: Largest integrator gain the bisection of :func:`integrator_gain` looks at (V per s-unit per s).
_KI_CEILING = 1e9
#: Bisection steps of :func:`integrator_gain` (relative resolution 2^-60).
_BISECTION_STEPS = 60
#: Log-spaced inertias between the box ends at which the integrator poles are checked.
_INERTIA_CORNERS = 9
#: Samples of the linearised start transient (:func:`start_transient_peak`), in settling times.
_TRANSIENT_SETTLING_TIMES = 12


def held_response(k: float, J: float, B: float, ts_s: float) -> tuple[float, float]:
    """``(a, g)``: pole and input gain of the velocity over one held sample.

    Parameters
    ----------
    k : float
        Input gain (force units per V).
    J, B : float
        Inertia (kg·m² or kg) and damping (N·m·s/rad or N·s/m), both > 0.
    ts_s : float
        Controller period, s.

    Returns
    -------
    (float, float)
        ``a = exp(-B·Ts/J)`` (dimensionless) and ``g = (k/B)(1 - a)`` (rad/s per V).
    """
    a = math.exp(-B * ts_s / J)
    return a, (k / B) * (1.0 - a)


def relay_amplitude(k: float, j_eff: float, b_range: Sequence[float], ts_s: float) -> float:
    """Amplitude of ``|s|`` per volt of a sampled relay ±M about the load (docs/method.md §9.3).

    ``s[n+1] = a·s[n] - g·M·sign(s[n])`` settles into the cycle ±A with ``A = g·M/(1 + a)``
    (about ``k·M·Ts/(2J)``). Worst case over the B values given.
    """
    amplitudes = []
    for b in b_range:
        a, g = held_response(k, j_eff, b, ts_s)
        amplitudes.append(g / (1.0 + a))
    return max(amplitudes)


def stable_gain_limit(k: float, j_eff: float, b_range: Sequence[float], ts_s: float) -> float:
    """Largest gain on s (V per rad/s) whose sampled loop is stable over the B values (§9.4).

    The loop ``s[n+1] = (a - G·g)·s[n]`` is stable for ``G < (1 + a)/g``.
    """
    limits = []
    for b in b_range:
        a, g = held_response(k, j_eff, b, ts_s)
        limits.append((1.0 + a) / g)
    return min(limits)


def deadbeat_gain(k: float, j_eff: float, b_range: Sequence[float], ts_s: float) -> float:
    """The gain on s that puts the sampled pole ``a - G·g`` at 0, smallest over the B values.

    Below it the pole is positive and the loop never alternates sign from sample to sample
    (docs/method.md §9.10); V per rad/s (m/s).
    """
    return min(a / g for a, g in (held_response(k, j_eff, b, ts_s) for b in b_range))


def integrator_poles(
    k: float, J: float, B: float, ts_s: float, *, gain: float, ki: float
) -> np.ndarray:
    """The two poles of (s, w) inside the layer: ``s⁺ = (a - g·G)s + g·w``, ``w⁺ = w - ki·Ts·s``.

    Parameters
    ----------
    k, J, B, ts_s : float
        As :func:`held_response`.
    gain : float
        Total gain G on s inside the layer, V per rad/s (m/s).
    ki : float
        Integrator gain, V per (rad/s) per s.
    """
    a, g = held_response(k, J, B, ts_s)
    p = a - g * gain
    # z² - (1 + p)·z + (p + g·ki·Ts) = 0, solved in closed form
    root = cmath.sqrt((1.0 + p) ** 2 - 4.0 * (p + g * ki * ts_s))
    return np.array([0.5 * (1.0 + p + root), 0.5 * (1.0 + p - root)])


def damping_ratio(z: complex, ts_s: float) -> float:
    """Damping ratio of a discrete pole ``z``: 1 for a real positive pole, else of ``log(z)/Ts``."""
    z = complex(z)
    if abs(z.imag) < 1e-12 and z.real > 0.0:
        return 1.0
    if z == 0:
        return 1.0
    lam = np.log(z) / ts_s
    return float(-lam.real / abs(lam))


def integrator_gain(
    k: float,
    j_range: tuple[float, float],
    b_range: tuple[float, float],
    ts_s: float,
    *,
    gains: tuple[float, float],
    damping: float,
) -> float:
    """The largest ki whose (s, w) poles are stable with damping >= ``damping`` at every corner.

    Corners: inertias log-spaced over ``j_range`` (incl. both ends), both ends of ``b_range``
    and both ends of ``gains`` (the layer's gain on s at rest and its largest value during a
    move, V per rad/s). Found by bisection (docs/method.md §9.11).

    Returns
    -------
    float
        V per (rad/s) per s (m/s on a linear axis).
    """
    corners = [
        (J, B, G)
        for J in np.geomspace(j_range[0], j_range[1], _INERTIA_CORNERS)
        for B in b_range
        for G in gains
    ]

    def acceptable(ki: float) -> bool:
        for J, B, G in corners:
            for z in integrator_poles(k, J, B, ts_s, gain=G, ki=ki):
                if abs(z) >= 1.0 or damping_ratio(z, ts_s) < damping:
                    return False
        return True

    low, high = 0.0, 1.0
    while acceptable(high):
        low, high = high, 2.0 * high
        if high > _KI_CEILING:
            return low
    for _ in range(_BISECTION_STEPS):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if acceptable(middle) else (low, middle)
    return low


def start_transient_peak(
    k: float,
    J: float,
    B: float,
    ts_s: float,
    *,
    c: float,
    alpha: float,
    gain: float,
    ki: float,
) -> float:
    """Peak ``|e|`` (rad or m) per volt of start error of the load estimate, linearised at rest.

    Inside the layer at rest (``dq_d = ddq_d = 0``, no clamp active) the law is
    ``u - w_true = alpha·e + (w - w_true) - gain·s`` and the estimate integrates ``s``; the
    plant ``J q'' + B q' = k (u - w_true)`` is discretised exactly under the held input. The
    run starts on the line (e = de = 0) with ``w - w_true = 1 V`` and lasts
    :data:`_TRANSIENT_SETTLING_TIMES` times the slower of the loop's time scales. Over one held
    sample ``v⁺ = a·v + g·u`` and ``e⁺ = e + (J/B)(1 - a)·v + (k/B)(Ts - (J/B)(1 - a))·u``.

    Parameters
    ----------
    k, J, B, ts_s : float
        As :func:`held_response`.
    c : float
        Switching-line slope, 1/s.
    alpha : float
        The mid-branch gain on e inside the layer, V/rad (V/m).
    gain : float
        Gain on s at rest inside the layer (slope of the clamp plus the term in s), V per rad/s.
    ki : float
        Integrator gain, V per (rad/s) per s.
    """
    a, g = held_response(k, J, B, ts_s)
    tau_part = (J / B) * (1.0 - a)
    e_input = (k / B) * (ts_s - tau_part)
    poles = integrator_poles(k, J, B, ts_s, gain=gain, ki=ki)
    slowest = max(abs(z) for z in poles)
    settle = 1.0 / max(1.0 - slowest, 1e-6)
    n = int(min(max(_TRANSIENT_SETTLING_TIMES * settle, 100), 200_000))
    e = v = 0.0
    w = 1.0
    peak = 0.0
    for _ in range(n):
        s = c * e + v
        u = alpha * e + w - gain * s
        e, v = e + tau_part * v + e_input * u, a * v + g * u
        w -= ki * ts_s * s
        peak = max(peak, abs(e))
    return peak


def minimax_start(points: Sequence[tuple[float, float]]) -> float:
    """The start value w0 minimising ``max_m σ_m·|w_m - w0|`` over ``(w_m, σ_m)`` pairs.

    ``w_m`` is the load (V) of one start condition and ``σ_m`` (> 0) its peak error per volt of
    start error (:func:`start_transient_peak`). The weighted 1-centre on a line is exact: the
    optimum is the crossing ``(σ_i w_i + σ_j w_j)/(σ_i + σ_j)`` of the pair that maximises
    ``σ_i σ_j |w_j - w_i|/(σ_i + σ_j)``; a single load (or loads all equal) is its own optimum.
    """
    best, value = points[0][0], -1.0
    for i, (wi, si) in enumerate(points):
        for wj, sj in points[i + 1 :]:
            cost = si * sj * abs(wj - wi) / (si + sj)
            if cost > value:
                best, value = (si * wi + sj * wj) / (si + sj), cost
    return float(best)
