"""The loop's distance to a flexible axis' resonance (docs/quiet_law.md "A flexible axis").

A two-mass axis (docs/method.md §12) follows its rigid model ``k/(s·(J·s + B))`` only well
below its anti-resonance ``f_ar``; a loop that reaches it excites the load's swing. The
drive-tuning rule keeps the loop below ``RESONANCE_SHARE = 1/2`` of ``f_ar``.

**The loop's bandwidth.** Inside the boundary layer the law is linear in ``s = c·e + ė``: its
slopes on s, the term in s included, add up to at most the layer's budget ``G = rho·G0``
(docs/method.md §9.10). On the rigid model the open loop from e is

    L(s) = k·G·(s + c) / (s·(J·s + B)),

whose magnitude falls monotonically with frequency, so it has one gain crossover ``ω_c``,
the positive root of ``J²ω⁴ + (B² − k²G²)·ω² − k²G²c² = 0``:

    ω_c² = (k²G² − B² + sqrt((k²G² − B²)² + 4·J²·k²G²·c²)) / (2·J²).

While the axis slides, the error obeys ``ė = −c·e``: a first-order loop of bandwidth c. The
loop's bandwidth is ``ω_loop = max(c, ω_c)``, at the lightest inertia of the design box and the
smallest B (the fastest corner). The load estimate (a slow integrator, docs/method.md §9.11) and
the velocity observer are not part of it.

**The load.** The model's ``f_ar`` was measured at its own rigid inertia J. A plant heavier than
that (its J range, the design box) carries the extra inertia on the load side of the spring (a
payload), so its anti-resonance ``sqrt(K/J_load)`` is lower: with ``J_load = J·(1 −
(f_ar/f_r)²)`` (docs/method.md §12.1), ``f_ar_min = f_ar·sqrt(J_load/(J_load + J_max − J))``
at the box's heaviest ``J_max`` (:func:`lowest_anti_resonance`). The rule takes that one.

**The rule.** ``ω_loop <= ω_max = 2π·RESONANCE_SHARE·f_ar_min``. Since ``|L(jω)|`` falls, that is
``c <= ω_max`` and ``|L(jω_max)| <= 1``, i.e. the layer's budget at most

    G_max(c) = ω·sqrt(J²ω² + B²) / (k·sqrt(ω² + c²)) at ω = ω_max,

which the design enforces through the layer's share ``rho <= G_max(c)/G0``. The term in s
shares that budget (``K <= ½·rho·G0``, docs/method.md §8.10), so a slope above ``B/J`` is clear
of the resonance only up to the largest c whose ``K`` still fits: :func:`largest_clear_slope`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from smcid._common.errors import DesignInfeasibleError
from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._existence import ROUNDING_GUARD

if TYPE_CHECKING:
    from smcid.identify._twomass import TwoMassFit
    from smcid.smc_design.design._gains import AxisGains, GainDesign
    from smcid.smc_design.design._options import DesignOptions

#: The loop's bandwidth stays below this share of the anti-resonance.
RESONANCE_SHARE = 0.5


@dataclass(frozen=True)
class ResonanceMargin:
    """The loop's bandwidth against a flexible axis' resonance (gains.json ``"resonance"``).

    Attributes
    ----------
    f_ar_hz, f_r_hz : float
        The model's anti-resonance and resonance, Hz.
    f_ar_min_hz : float
        The anti-resonance at the design box's heaviest inertia (:func:`lowest_anti_resonance`),
        Hz.
    share : float
        The share of ``f_ar_min_hz`` the loop's bandwidth must stay below.
    loop_bandwidth_hz : float
        The loop's bandwidth ``max(c, ω_c)/(2π)`` (module notes), Hz.
    zeta_ar, zeta_r : float or None
        The model's damping ratios of the anti-resonance and the resonance (what ``validate``
        builds the two-mass plant with); None in a file written without them.
    """

    f_ar_hz: float
    f_r_hz: float
    f_ar_min_hz: float
    share: float
    loop_bandwidth_hz: float
    zeta_ar: float | None = None
    zeta_r: float | None = None

    KEYS = ("f_ar_hz", "f_r_hz", "f_ar_min_hz", "share", "loop_bandwidth_hz")
    DAMPING_KEYS = ("zeta_ar", "zeta_r")

    @property
    def margin(self) -> float:
        """``1 − loop_bandwidth/(share·f_ar_min)``: >= 0 when the loop is clear of it."""
        return 1.0 - self.loop_bandwidth_hz / (self.share * self.f_ar_min_hz)

    def to_dict(self) -> dict[str, Any]:
        """The gains.json object: the attributes (the damping ratios when known) and
        ``margin``."""
        out: dict[str, Any] = {key: float(getattr(self, key)) for key in self.KEYS}
        out["margin"] = float(self.margin)
        for key in self.DAMPING_KEYS:
            if getattr(self, key) is not None:
                out[key] = float(getattr(self, key))
        return out


def loop_crossover(k: float, gain: float, c: float, J: float, B: float) -> float:
    """The gain crossover of ``L(s) = k·G·(s + c)/(s·(J·s + B))``, rad/s (module notes).

    Parameters
    ----------
    k : float
        Input gain, force per input unit.
    gain : float
        The law's gain G on s, input units per rad/s (m/s).
    c : float
        Switching-line slope, 1/s.
    J, B : float
        Inertia and viscous damping of the rigid model.

    Returns
    -------
    float
        ω_c, rad/s.
    """
    kg2 = (k * gain) ** 2
    d = kg2 - B * B
    return math.sqrt((d + math.sqrt(d * d + 4.0 * J * J * kg2 * c * c)) / (2.0 * J * J))


def gain_limit(k: float, c: float, J: float, B: float, omega: float) -> float:
    """The largest G with ``|L(jω)| <= 1`` at ``omega`` (rad/s): the crossover stays below it."""
    return omega * math.sqrt((J * omega) ** 2 + B * B) / (abs(k) * math.sqrt(omega**2 + c * c))


def lowest_anti_resonance(flexible: TwoMassFit, j_max: float) -> float:
    """The anti-resonance with the inertia raised to ``j_max`` on the load side, Hz (module
    notes); the model's own below its J."""
    p = flexible.parameters
    j_load = p.J * (1.0 - (p.f_ar_hz / p.f_r_hz) ** 2)
    return p.f_ar_hz * math.sqrt(j_load / (j_load + max(0.0, j_max - p.J)))


def _corner(gains: AxisGains) -> tuple[float, float, float, float]:
    """(J_min, J_max, B_min, G0) of the design: the fastest corner and the dead-beat gain."""
    (j_min, j_max), b_min = gains.J_design_range, gains.B_range[0]
    g0 = sampled.deadbeat_gain(gains.k, j_min, gains.B_range, gains.ts_s)
    return j_min, j_max, b_min, g0


def loop_bandwidth(gains: AxisGains) -> float:
    """``max(c, ω_c)`` of a layered design, rad/s, with G its budget ``rho·G0`` (module notes)."""
    j_min, _, b_min, g0 = _corner(gains)
    rho = gains.boundary_layer.rho if gains.boundary_layer is not None else 0.0
    return max(gains.c, loop_crossover(gains.k, rho * g0, gains.c, j_min, b_min))


def clear_rho(gains: AxisGains, c: float, f_ar_hz: float, share: float = RESONANCE_SHARE) -> float:
    """The largest layer share ``rho`` whose budget keeps the crossover of slope ``c`` below
    ``share·f_ar`` (``G_max(c)/G0``, a hair below for rounding)."""
    j_min, _, b_min, g0 = _corner(gains)
    omega = 2.0 * math.pi * share * f_ar_hz
    return gain_limit(gains.k, c, j_min, b_min, omega) / g0 / ROUNDING_GUARD


def largest_clear_slope(
    gains: AxisGains,
    f_ar_hz: float,
    *,
    rho: float,
    margin: float,
    s_gain: float | str,
    s_gain_share: float,
    share: float = RESONANCE_SHARE,
) -> float:
    """The steepest slope whose loop stays below ``share·f_ar`` with the term in s it needs.

    ``c <= ω_max``, and the K the slope needs (``s_gain="auto"``: the smallest K of
    docs/method.md §8.10; a number: that K, with ``c < (B_min + k·K)/J_max``) fits half the
    layer's budget at ``min(rho, clear_rho(c))``. The conditions only tighten as c grows, so
    the largest c is found by bisection; 0 when none holds (a given K too large for the budget).

    Parameters
    ----------
    gains : AxisGains
        A design of the axis (its box, k, ts).
    f_ar_hz : float
        The anti-resonance, Hz.
    rho : float
        The layer's share without the resonance (the sensor's and drive's lag included).
    margin : float
        The design's relative margin.
    s_gain : float or "auto"
        The term in s asked for.
    s_gain_share : float
        The share of the layer's budget the term in s may use (docs/method.md §8.10).
    share : float
        The share of ``f_ar`` the loop stays below.

    Returns
    -------
    float
        The slope, 1/s.
    """
    _, j_max, b_min, g0 = _corner(gains)
    k = gains.k

    def needed(c: float) -> float:
        if s_gain == "auto":
            return max(0.0, (c * j_max / (1.0 - margin) * ROUNDING_GUARD - b_min) / k)
        return float(s_gain)

    def fits(c: float) -> bool:
        if s_gain != "auto" and c * j_max >= b_min + k * float(s_gain):
            return False
        budget = min(rho, clear_rho(gains, c, f_ar_hz, share)) * g0
        return needed(c) <= s_gain_share * budget

    omega = 2.0 * math.pi * share * f_ar_hz
    return _largest(fits, omega)


def _largest(fits: Callable[[float], bool], top: float) -> float:
    """The largest x in (0, top] with ``fits(x)`` for a condition that only fails as x grows."""
    if fits(top):
        return top
    low, high = 0.0, top
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if fits(mid) else (low, mid)
    return low


def resonance_error(
    axis: AxisGains, flexible: TwoMassFit, c_max: float, share: float = RESONANCE_SHARE
) -> DesignInfeasibleError:
    """The one-line refusal of the slope of ``axis`` whose loop would reach the resonance."""
    p = flexible.parameters
    low = lowest_anti_resonance(flexible, axis.J_design_range[1])
    shown = _round_down(c_max)  # the slope named must itself be feasible
    advice = f"give --slope {shown:.4g} or less" if shown > 0 else "lower the term in s"
    return DesignInfeasibleError(
        f"axis {axis.name!r}: c={axis.c:g} 1/s puts the loop above {share:g} of the "
        f"anti-resonance f_ar={low:.4g} Hz at J={axis.J_design_range[1]:.4g} (model: f_ar="
        f"{p.f_ar_hz:.4g} Hz at J={p.J:.4g}, f_r={p.f_r_hz:.4g} Hz; loop bandwidth limit "
        f"{share * low:.4g} Hz): the largest feasible slope is c={shown:.4g} 1/s ({advice})"
    )


def _round_down(x: float, digits: int = 4) -> float:
    """``x`` rounded down to ``digits`` significant digits (0 for x <= 0)."""
    if not x > 0:
        return 0.0
    unit = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.floor(x / unit) * unit


def clear_slopes(
    design: GainDesign,
    flexible: Sequence[TwoMassFit | None],
    options: Sequence[DesignOptions],
    s_gains: Sequence[float | str],
    *,
    given: bool,
    s_gain_share: float,
) -> list[float]:
    """The steepest slope each flexible axis' loop allows (inf for a rigid axis); a ``given``
    slope above it is refused, naming the resonance (docs/quiet_law.md "A flexible axis")."""
    tops = []
    for axis, fit, option, s_gain in zip(design.axes, flexible, options, s_gains, strict=True):
        if fit is None:
            tops.append(math.inf)
            continue
        top = largest_clear_slope(
            axis,
            lowest_anti_resonance(fit, axis.J_design_range[1]),
            rho=option.layer_rho,
            margin=option.margin,
            s_gain=s_gain,
            s_gain_share=s_gain_share,
        )
        if given and axis.c > top:
            raise resonance_error(axis, fit, top)
        tops.append(top)
    return tops


def clear_options(
    axes: Sequence[AxisGains],
    slopes: Sequence[float],
    options: Sequence[DesignOptions],
    flexible: Sequence[TwoMassFit | None],
) -> list[DesignOptions]:
    """Each flexible axis' options with the layer's share at most :func:`clear_rho` of its
    slope: the loop's crossover below half of the anti-resonance; its velocity observer's
    bandwidth held below that too (an observer above it rings the law at rest, module notes)."""
    out = []
    for a, c, o, fit in zip(axes, slopes, options, flexible, strict=True):
        if fit is not None:
            low = lowest_anti_resonance(fit, a.J_design_range[1])
            o = replace(o, layer_rho=min(o.layer_rho, clear_rho(a, c, low)),
                        observer_max_hz=RESONANCE_SHARE * low)  # fmt: skip
        out.append(o)
    return out


def with_resonance(
    design: GainDesign, flexible: Sequence[TwoMassFit | None], options: Sequence[DesignOptions]
) -> GainDesign:
    """The design with each flexible axis' :class:`ResonanceMargin` and a warning where the
    resonance reduced the layer's share (a loop still above it is an error, never a result)."""
    axes, warnings = [], []
    for axis, fit, option in zip(design.axes, flexible, options, strict=True):
        if fit is None:
            axes.append(axis)
            continue
        p = fit.parameters
        low = lowest_anti_resonance(fit, axis.J_design_range[1])
        margin = ResonanceMargin(
            f_ar_hz=p.f_ar_hz,
            f_r_hz=p.f_r_hz,
            f_ar_min_hz=low,
            share=RESONANCE_SHARE,
            loop_bandwidth_hz=loop_bandwidth(axis) / (2.0 * math.pi),
            zeta_ar=p.zeta_ar,
            zeta_r=p.zeta_r,
        )
        if margin.margin < -1e-6:
            raise DesignInfeasibleError(
                f"axis {axis.name!r}: the designed loop's bandwidth "
                f"{margin.loop_bandwidth_hz:.4g} Hz lies above {RESONANCE_SHARE:g} of the "
                f"anti-resonance f_ar={low:.4g} Hz at J={axis.J_design_range[1]:.4g} "
                f"(resonance f_r={p.f_r_hz:.4g} Hz)"
            )
        rho = axis.boundary_layer.rho if axis.boundary_layer is not None else option.layer_rho
        if rho < option.layer_rho:
            warnings.append(
                f"axis {axis.name!r}: the loop is kept below {RESONANCE_SHARE:g} of the "
                f"anti-resonance f_ar={low:.4g} Hz at J={axis.J_design_range[1]:.4g}: the "
                f"boundary layer's share of the "
                f"dead-beat gain is {rho:.3g} instead of {option.layer_rho:.3g} (loop "
                f"bandwidth {margin.loop_bandwidth_hz:.3g} Hz, slope c={axis.c:.4g} 1/s)"
            )
        axes.append(replace(axis, resonance=margin))
    return replace(design, axes=tuple(axes), warnings=(*design.warnings, *warnings))
