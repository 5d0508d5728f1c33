"""The velocity observer of the recommended law on a quantized position (docs/method.md §9.15).

An encoder of step ``δ`` read by differencing gives the velocity in multiples of ``δ/Ts``; an
axis creeping to rest below one count per sample reads a pulse train, which the layer's slope
turns into input pulses. The law instead estimates position, velocity and the force the model
leaves out from the readings and its own input, with the identified model discretised under
the held input (per sample, ``d`` the missing force over k, input units)::

    q⁻ = q + tp·v + ei·(u - d),   v⁻ = a·v + g·(u - d),   d⁻ = d
    ν = y - q⁻,   q = q⁻ + lq·ν,  v = v⁻ + lv·ν,  d = d⁻ + ld·ν

(``a = exp(-B·Ts/J)``, ``g = (k/B)(1 - a)``, ``tp = (J/B)(1 - a)``, ``ei = (k/B)(Ts - tp)``),
the correction gains placing the three poles of the posterior error at ``exp(-ω·Ts)``.

**Its error bound** (:func:`s_error_bound`): the error of the estimated ``s = c·e + ė`` is a
linear response to the force the model misses and to the reading's rounding; with the force
inside ``[F_min, F_max]`` and the rounding within ``±δ/2`` it stays below
``ℓ1_F·(F_max - F_min)/2 + ℓ1_ν·δ/2`` (ℓ1: the sums of the absolute impulse responses), once
the start transient of the estimate has passed. The law claims the discrete condition outside
its band widened by that bound (outside it the estimate has the sign of the true s).

**The bandwidth** (:func:`design_observer`): the ``ω`` that minimises that bound (a faster
observer follows the force better and passes more rounding), lowered until one count, the
step of the reading as the axis crosses a count boundary on its way to rest, moves the force
by at most ``COUNT_FRICTION_SHARE`` of the axis' Coulomb friction: that kick is absorbed by
friction, so the axis stops instead of rebounding across the boundary. The loop of the plant,
the observer and the layer at rest must stay stable at every corner of the J/B box
(:func:`loop_radius`); the bandwidth is raised back towards the optimum until it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DesignInfeasibleError

#: One count may move the force by at most this share of the Coulomb friction (module notes).
COUNT_FRICTION_SHARE = 0.5
#: Bandwidths searched, as multiples of 1/Ts (log-spaced).
_OMEGA_TS = np.geomspace(0.01, 2.0, 80)
#: Samples of the impulse responses summed for the ℓ1 norms, in settling times of the poles.
_L1_SETTLING_TIMES = 40
#: Inertias log-spaced over the design box at which the loop's stability is checked.
_INERTIA_CORNERS = 9


@dataclass(frozen=True)
class VelocityObserver:
    """The observer's model, gains and error bound (module notes; gains.json
    ``velocity_observer``).

    Attributes
    ----------
    bandwidth_hz : float
        ``ω/(2π)`` of the triple pole ``exp(-ω·Ts)``, Hz.
    J, B : float
        The model it runs on: the geometric middle of the design box' J, the identified B.
    tp, ei, a, g : float
        The held-sample coefficients (module notes): s, s²/kg·N... in the axis' units
        (``tp`` in s, ``ei`` in rad (m) per V, ``a`` dimensionless, ``g`` rad/s per V).
    lq, lv, ld : float
        Correction gains: dimensionless, 1/s, V per rad (m).
    u_limit : float or None
        The drive limit the observer clips its input to (input units); None: none.
    s_error : float
        Bound of the estimated s' error (module notes), rad/s (m/s).
    """

    bandwidth_hz: float
    J: float
    B: float
    tp: float
    ei: float
    a: float
    g: float
    lq: float
    lv: float
    ld: float
    u_limit: float | None
    s_error: float

    KEYS = ("bandwidth_hz", "J", "B", "tp", "ei", "a", "g", "lq", "lv", "ld", "s_error")

    def to_dict(self) -> dict[str, Any]:
        """The gains.json object (``u_limit`` null without a limit)."""
        out: dict[str, Any] = {key: float(getattr(self, key)) for key in self.KEYS}
        out["u_limit"] = None if self.u_limit is None else float(self.u_limit)
        return out


def observer_matrices(
    k: float, J: float, B: float, ts_s: float, omega: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, b, L)``: the held-sample model on (q, v, d) (input units for d), its input column
    and the correction gains putting the posterior error's poles ``(I - L·C)·A`` at
    ``exp(-omega·Ts)`` (Ackermann's formula on the pair (A, C·A)); omega in rad/s."""
    a = math.exp(-B * ts_s / J)
    g = (k / B) * (1.0 - a)
    tp = (J / B) * (1.0 - a)
    ei = (k / B) * (ts_s - tp)
    A = np.array([[1.0, tp, -ei], [0.0, a, -g], [0.0, 0.0, 1.0]])
    b = np.array([ei, g, 0.0])
    c_row = np.array([1.0, 0.0, 0.0]) @ A
    pole = math.exp(-omega * ts_s)
    shifted = A - pole * np.eye(3)
    observability = np.vstack([c_row, c_row @ A, c_row @ A @ A])
    L = shifted @ shifted @ shifted @ np.linalg.solve(observability, np.array([0.0, 0.0, 1.0]))
    return A, b, L


def _l1_norms(A: np.ndarray, b: np.ndarray, L: np.ndarray, c: float, omega: float, ts_s: float):
    """ℓ1 norms of the estimated s' error per unit force over k (V) and per unit rounding."""
    posterior = (np.eye(3) - np.outer(L, [1.0, 0.0, 0.0])) @ A
    n = int(_L1_SETTLING_TIMES / max(omega * ts_s, 1e-6)) + 10
    out = np.array([0.0, 0.0])
    x = np.column_stack([(np.eye(3) - np.outer(L, [1.0, 0.0, 0.0])) @ b, -L])
    for _ in range(n):
        out += np.abs(c * x[0] + x[1])
        x = posterior @ x
    return out


def s_error_bound(
    k: float,
    J: float,
    B: float,
    ts_s: float,
    omega: float,
    *,
    c: float,
    f_span: float,
    step: float,
) -> float:
    """Bound of the estimated s' error (module notes), rad/s (m/s).

    Parameters
    ----------
    k, J, B, ts_s : float
        The model (force per input unit, kg·m² or kg, N·m·s/rad or N·s/m) and the period, s.
    omega : float
        The observer's bandwidth, rad/s.
    c : float
        The switching-line slope, 1/s.
    f_span : float
        ``F_max - F_min``, force units.
    step : float
        The encoder step, rad (m).
    """
    A, b, L = observer_matrices(k, J, B, ts_s, omega)
    per_force, per_rounding = _l1_norms(A, b, L, c, omega, ts_s)
    return float(per_force * 0.5 * f_span / k + per_rounding * 0.5 * step)


def loop_radius(
    k: float,
    model: tuple[float, float],
    plant: tuple[float, float],
    ts_s: float,
    omega: float,
    *,
    c: float,
    gain: float,
    alpha: float,
    ki: float,
) -> float:
    """Spectral radius of the plant (J, B of ``plant``), the observer on ``model`` and the
    layer law at rest: ``u = w + alpha·q̂ - gain·(c·q̂ + v̂)``, ``w⁺ = w - ki·Ts·(c·q̂ + v̂)``
    (the reference and the load at 0; the estimate's clamp and the relays inactive)."""
    A, b, L = observer_matrices(k, *model, ts_s, omega)
    Ap, bp, _ = observer_matrices(k, *plant, ts_s, omega)
    Ap, bp = Ap[:2, :2], bp[:2]
    law = np.array([alpha - gain * c, -gain, 0.0])  # u = law·x̂ + w
    # state: plant (q, v), estimate (q̂, v̂, d̂), w; u_n = law·x̂_n + w_n
    M = np.zeros((6, 6))
    M[:2, :2] = Ap
    M[:2, 2:5] = np.outer(bp, law)
    M[:2, 5] = bp
    predicted = A + np.outer(b, law)  # x⁻ = A x̂ + b u
    correction = np.eye(3) - np.outer(L, [1.0, 0.0, 0.0])
    M[2:5, 2:5] = correction @ predicted
    M[2:5, 5] = correction @ b
    # + L·(C x_{n+1}) = L·(row 0 of the plant's step)
    M[2:5, :2] += np.outer(L, Ap[0])
    M[2:5, 2:5] += np.outer(L, bp[0] * law)
    M[2:5, 5] += L * bp[0]
    M[5, 2:5] = -ki * ts_s * np.array([c, 1.0, 0.0])
    M[5, 5] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def design_observer(
    *,
    name: str,
    k: float,
    j_range: tuple[float, float],
    b_range: tuple[float, float],
    B: float,
    ts_s: float,
    c: float,
    gain: float,
    alpha: float,
    ki: float,
    f_span: float,
    step: float,
    friction: float,
    u_limit: float | None,
    max_hz: float | None = None,
) -> VelocityObserver:
    """The observer of one axis (module notes).

    Parameters
    ----------
    name : str
        Axis name, for messages.
    k : float
        Input gain, force per input unit.
    j_range, b_range : (float, float)
        The design box of J and B (units of the axis).
    B : float
        The identified B the observer runs on.
    ts_s : float
        Controller period, s.
    c, gain, alpha, ki : float
        The layer law at rest: slope (1/s), total gain on s (its slope plus the term in s,
        V per rad/s), the mid-branch gain on e (V/rad) and the integrator gain.
    f_span : float
        ``F_max - F_min`` of the envelope, force units.
    step : float
        Encoder step, rad (m), > 0.
    friction : float
        The axis' smallest Coulomb level, force units (0: the count rule does not apply).
    u_limit : float or None
        Drive limit, input units.
    max_hz : float or None
        The bandwidth at most this, Hz (a flexible axis' resonance rule); None: no cap.

    Raises
    ------
    DesignInfeasibleError
        No bandwidth keeps the loop at rest stable over the box.
    """
    J = math.sqrt(j_range[0] * j_range[1])
    omegas = _OMEGA_TS / ts_s
    bounds = [s_error_bound(k, J, B, ts_s, w, c=c, f_span=f_span, step=step) for w in omegas]
    best = int(np.argmin(bounds))
    if max_hz is not None:
        best = min(best, max(0, int(np.searchsorted(omegas, 2.0 * math.pi * max_hz, "right")) - 1))
    chosen = best
    if friction > 0:
        while chosen > 0 and _count_force(k, J, B, ts_s, omegas[chosen], c, gain, step) > (
            COUNT_FRICTION_SHARE * friction
        ):
            chosen -= 1
    corners = [(j, b) for j in np.geomspace(*j_range, _INERTIA_CORNERS) for b in b_range]

    def stable(index: int) -> bool:
        return all(
            loop_radius(k, (J, B), corner, ts_s, omegas[index], c=c, gain=gain, alpha=alpha, ki=ki)
            < 1.0
            for corner in corners
        )

    while not stable(chosen):
        if chosen >= best:
            raise DesignInfeasibleError(
                f"{name}: no velocity observer keeps the layer's loop at rest stable over the "
                f"J/B box with the encoder step {step:.6g} (tried up to "
                f"{omegas[best] / (2 * math.pi):.4g} Hz): lower the slope or the drive's gain"
            )
        chosen += 1
    omega = float(omegas[chosen])
    A, _, L = observer_matrices(k, J, B, ts_s, omega)
    return VelocityObserver(
        bandwidth_hz=omega / (2.0 * math.pi),
        J=J,
        B=B,
        tp=float(A[0, 1]),
        ei=float(-A[0, 2]),
        a=float(A[1, 1]),
        g=float(-A[1, 2]),
        lq=float(L[0]),
        lv=float(L[1]),
        ld=float(L[2]),
        u_limit=None if u_limit is None else float(u_limit),
        s_error=float(bounds[chosen]),
    )


def _count_force(
    k: float, J: float, B: float, ts_s: float, omega: float, c: float, gain: float, step: float
) -> float:
    """The force one count of the reading moves through the layer's slope (force units)."""
    _, _, L = observer_matrices(k, J, B, ts_s, omega)
    return float(k * gain * abs(c * L[0] + L[1]) * step)
