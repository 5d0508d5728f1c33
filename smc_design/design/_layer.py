"""The boundary layer and the load estimate of the recommended law (docs/method.md §9.9-§9.11).

Outside ``|s| >= phi`` the law is Eq. 13-14 exactly; inside, every relay becomes a saturation
about its branch midpoint and the disturbance term is centred on a clamped estimate w of the
load, integrated from s while the axis is inside the layer. Per axis, from the Eq. 15 gains:

1. **Budget.** ``G0 = a/g`` is the gain on s that puts the sampled pole at 0 (the lightest
   inertia, both B ends); the layer's slopes, the term in s included, use at most ``rho·G0``,
   so the pole stays at ``>= (1 - rho)·a > 0`` and the input never alternates sign from one
   sample to the next.
2. **Width.** ``phi = (f_half + ff_half)/(rho·G0 - K)``: ``f_half = max(w_max - P, N - w_min)``
   is the largest distance from the estimate to a disturbance branch (P, N the outermost Eq. 14
   values), ``ff_half`` what the other saturations add at the recorded rates
   (``beta~·|dq_d| + gamma~·|ddq_d| + (alpha~ + M2~)·|e|``, ``x~`` the half-jump of a pair).
   Then ``G_f = f_half/phi`` makes ``clip(w - G_f·s, P, N)`` reach its branch at ``|s| = phi``.
3. **Clamp.** ``[w_min, w_max] = [F_min, F_max]/k``: the estimate stays a value F is proven to
   take.
4. **Integrator.** ``ki``: the largest value whose (s, w) poles have damping ``>= zeta`` at
   every corner of J in [J_eff, J_max], B in the box and the layer gain at rest and at its
   largest (:func:`~smcid.smc_design.design._sampled.integrator_gain`).
5. **Start value.** ``w0`` minimises the worst start transient over the start conditions the
   envelope records (every move's start pose and every payload), from the linearised loop
   (:func:`~smcid.smc_design.design._sampled.minimax_start`); the middle of the at-rest part when
   none are known.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from smcid._common.errors import DesignInfeasibleError
from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._gains import (
    AxisGains,
    BandRates,
    BoundaryLayer,
    Branches,
    LoadEstimate,
)


@dataclass(frozen=True)
class LayerSettings:
    """What the layer design takes besides the Eq. 15 gains.

    Attributes
    ----------
    j_eff : float
        The lightest inertia one sample of input moves (units of J).
    rates : BandRates
        The rates the layer is sized for.
    rho : float
        Share of the dead-beat gain the layer's slopes may use, in (0, 1).
    damping : float
        Smallest damping ratio of the (s, w) poles, in (0, 1].
    resolution : float
        The position measurement's step (an encoder count), rad (m); 0 for ideal.
    start_states : sequence of (float, float)
        (at-rest load in units of k·u, own-axis inertia) at every start condition.
    """

    j_eff: float
    rates: BandRates
    rho: float
    damping: float
    resolution: float = 0.0
    start_states: Sequence[tuple[float, float]] = ()


def half(pair: Branches) -> float:
    """Half the jump of a branch pair, ``(neg - pos)/2`` (>= 0 for a designed pair)."""
    return 0.5 * (pair.neg - pair.pos)


def middle(pair: Branches) -> float:
    """The midpoint of a branch pair, ``(pos + neg)/2``."""
    return 0.5 * (pair.pos + pair.neg)


def design_layer(axis: AxisGains, settings: LayerSettings) -> tuple[BoundaryLayer, LoadEstimate]:
    """Layer width and slope, integrator gain, clamp and start value of one axis.

    Parameters
    ----------
    axis : AxisGains
        The axis' Eq. 15 gains (with its term in s, ``s_gain``).
    settings : LayerSettings
        Inertia, rates and the layer's settings.

    Returns
    -------
    layer : BoundaryLayer
        The layer: width ``phi`` (rad/s or m/s), slope and ``rho``.
    estimate : LoadEstimate
        The at-rest load integrator: gain ``ki``, clamp ``[w_min, w_max]``, start value ``w0``
        and resolution.

    Raises
    ------
    DesignInfeasibleError
        The term in s leaves the layer no gain (``K >= rho·G0``).
    """
    k, ts_s = axis.k, axis.ts_s
    j_range, b_range = axis.J_design_range, axis.B_range
    g0 = sampled.deadbeat_gain(k, settings.j_eff, b_range, ts_s)
    budget = settings.rho * g0 - axis.s_gain
    if budget <= 0:
        raise DesignInfeasibleError(
            f"{axis.name}: the term in s K={axis.s_gain:.4g} leaves the boundary layer no gain: "
            f"K must stay below rho·G0={settings.rho * g0:.4g} (G0 = a/g at J_eff="
            f"{settings.j_eff:.4g}, ts={ts_s:g} s)"
        )
    w_min, w_max = axis.F_min / axis.k, axis.F_max / axis.k
    low = min(axis.M1L.pos, axis.M1S.pos)
    high = max(axis.M1L.neg, axis.M1S.neg)
    f_half = max(w_max - low, high - w_min)
    rates = settings.rates
    ff_half = half(axis.beta) * rates.dqd_max + half(axis.gamma) * rates.ddqd_max
    ff_half += (half(axis.alpha) + half(axis.M2)) * rates.e_max
    phi = (f_half + ff_half) / budget
    slope = f_half / phi
    ki = sampled.integrator_gain(
        k,
        (settings.j_eff, j_range[1]),
        b_range,
        ts_s,
        gains=(axis.s_gain + slope, settings.rho * g0),
        damping=settings.damping,
    )
    w0 = _start_value(axis, settings, slope, ki, (w_min, w_max))
    layer = BoundaryLayer(phi=float(phi), slope=float(slope), rho=float(settings.rho))
    estimate = LoadEstimate(
        ki=float(ki), w_min=float(w_min), w_max=float(w_max), w0=w0, resolution=settings.resolution
    )
    return layer, estimate


def _start_value(
    axis: AxisGains,
    settings: LayerSettings,
    slope: float,
    ki: float,
    clamp: tuple[float, float],
) -> float:
    """w0 (V): the minimax start over the recorded start conditions, inside the clamp."""

    def clamped(w: float) -> float:
        return float(min(max(w, clamp[0]), clamp[1]))

    if not settings.start_states:
        return clamped(0.5 * (axis.F_rest_min + axis.F_rest_max) / axis.k)
    b = axis.identified.B if axis.identified is not None else 0.5 * sum(axis.B_range)
    points = []
    for load, inertia in settings.start_states:
        peak = sampled.start_transient_peak(
            axis.k,
            inertia,
            b,
            axis.ts_s,
            c=axis.c,
            alpha=middle(axis.alpha),
            gain=axis.s_gain + slope,
            ki=ki,
        )
        points.append((clamped(load / axis.k), max(peak, math.ulp(1.0))))
    return clamped(sampled.minimax_start(points))
