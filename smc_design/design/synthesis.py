"""Switching gains from the existence condition (Eq. 15), one axis at a time, on any plant.

An axis' design starts from its identified J, B (with standard errors) and k, its disturbance
envelope (:class:`~smc_design.design.envelope.AxisEnvelope`) and the :class:`DesignOptions`.
The rules, each step a function below:

* **Box** (docs/method.md §8.4): J and B over the identified value ± ``sigma`` standard errors;
  the inequalities hold over the hull of that box and the plant's own-axis inertia along the
  trajectory over the payloads. ``c >= B/J`` anywhere in it is infeasible.
* **Linear gains and Eq. 14** (§8.6, §8.7): every gain sits ``margin`` beyond its worst-case
  bound of :mod:`smc_design.design.existence`; phi_f's slack is measured against
  ``max(|F_min|, |F_max|)/k``. ``phi_f = M1 + M2·|e|``: M1L (``s·e > 0``, the convergence
  direction) with ``convergence_margin`` (3× margin), M1S with the margin, ``M2 =
  (1 + margin)·max|dF/dq|/k`` opposite to s.
* **Sampled-data band** (§9.1): one sample of switching moves s by ``k·Δu·Ts/J_eff`` (J_eff the
  lightest inertia the axis shows, coupling included).
* **Dead zones** (§9.3-§9.7), centred on the envelope's at-rest part: M1d holds the at-rest
  load with the full margin, and the zone's width D holds the zone relay's own one-sample
  excursion (at least DH). The continuous dead zone's ML holds it with the smaller
  ``inner_margin``, DL holds ML's sampled limit cycle and the motion the other axes' relays
  excite, and from DL to DH the magnitude rises to MH (an Eq. 15 row) with a slope of
  ``layer_gain`` times the largest sampled-data stable gain.
* **Hierarchy** (§9.8): ``eps = 1.5·max(D·sqrt(c² + 1), band)``; before sliding,
  ``kp = c·B_min/(2k)`` puts the P loop's pole near ``-c/2``.
* **Actuator** (§8.8): the input along the trajectory (worst branch, e = 0) above ``u_limit_v`` is
  infeasible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from identify.model import IdentifiedModel
from identify.parameters import ParameterEstimate
from smc_design.design.envelope import AxisEnvelope, DisturbanceEnvelope
from smc_design.design.existence import ROUNDING_GUARD, above, below, term_bounds
from smc_design.design.gains import AxisGains, Branches, ContinuousDeadZone, GainDesign
from smcid_common.errors import DataError, DesignInfeasibleError

#: DL (and D) are this many times the relay excursion they must hold, so the cycle stays inside.
RELAY_CONTAINMENT = 1.25


@dataclass(frozen=True)
class DesignOptions:
    """The settings of the design rules of one axis (or of every axis).

    Attributes
    ----------
    margin : float
        Required relative margin of every inequality (> 0; ≥ 0.1 is the project's rule).
    convergence_margin : float or None
        Margin of M1L, the convergence-direction constant (>= margin); None: ``3 * margin``.
    inner_margin : float or None
        Slack of the continuous dead zone's ML over the at-rest half-range, relative to the
        largest at-rest |F| (in [0, margin]); None: ``margin / 2``.
    sigma : float
        Half-width of the J/B uncertainty box in standard errors (>= 0).
    ts_s : float
        Controller sampling period, s.
    layer_gain : float
        Slope of the continuous dead zone's ramp as a fraction of the largest sampled-data
        stable gain, in (0, 1]; sets DH - DL.
    allowable_error : float or None
        Acceptable steady error, rad (m); a warning when the dead zone allows more
        (``D·sqrt(c²+1)/c``).
    u_limit_v : float or None
        Actuator limit, V; the input needed along the trajectory must stay below it.

    Raises
    ------
    DataError
        A setting out of its range (names it and echoes the value).
    """

    margin: float = 0.1
    convergence_margin: float | None = None
    inner_margin: float | None = None
    sigma: float = 3.0
    ts_s: float = 1e-3
    layer_gain: float = 0.7
    allowable_error: float | None = None
    u_limit_v: float | None = None

    def __post_init__(self) -> None:
        for key in ("margin", "sigma", "ts_s", "layer_gain"):
            if not math.isfinite(getattr(self, key)):
                raise DataError(f"{key}={getattr(self, key)} must be finite")
        checks = (
            ("margin", self.margin > 0, "> 0"),
            ("sigma", self.sigma >= 0, ">= 0"),
            ("ts_s", self.ts_s > 0, "> 0"),
            ("layer_gain", 0 < self.layer_gain <= 1, "in (0, 1]"),
            ("inner_margin", 0.0 <= self.ml_margin <= self.margin, f"in [0, margin={self.margin}]"),
            ("convergence_margin", self.m1l_margin >= self.margin, f">= margin={self.margin}"),
        )
        for key, ok, rule in checks:
            if not ok:
                value = getattr(self, key)
                raise DataError(f"{key}={value} must be {rule}")

    @property
    def m1l_margin(self) -> float:
        """The margin of M1L: ``convergence_margin``, by default 3 × ``margin``."""
        return 3.0 * self.margin if self.convergence_margin is None else self.convergence_margin

    @property
    def ml_margin(self) -> float:
        """The inner slack of ML: ``inner_margin``, by default ``margin / 2``."""
        return 0.5 * self.margin if self.inner_margin is None else self.inner_margin


@dataclass(frozen=True)
class RelayCoupling:
    """The amplitude of s (rad/s or m/s) that the other axes' relays excite through M(q).

    ``inner``: from their continuous dead zones' inner relays (magnitude ML); DL holds it.
    ``zone``: from their discrete dead zones' relays (half their M1d jump); D holds it.
    """

    inner: float = 0.0
    zone: float = 0.0


def design_axis_gains(
    identified: ParameterEstimate,
    k: float,
    envelope: AxisEnvelope,
    *,
    c: float,
    options: DesignOptions = DesignOptions(),
    coupling: RelayCoupling = RelayCoupling(),
) -> AxisGains:
    """Design the gains of one axis from Eq. 15 (the module docstring lists the rules).

    Parameters
    ----------
    identified : ParameterEstimate
        Identified J (kg·m² or kg, per unit input when k = 1) and B (N·m·s/rad or N·s/m) with
        their one-sigma standard errors (None: unknown, designed as exact with a warning).
    k : float
        Input gain (force units per V).
    envelope : AxisEnvelope
        The axis' disturbance envelope (units of k·u), its at-rest part, the desired velocity
        and acceleration along the trajectory, dF/de, the plant's inertia range and input
        response. Its name names the axis.
    c : float
        Switching-line slope, 1/s; must satisfy ``c < B/J`` over the box.
    options : DesignOptions
        Margins, box width, sampling period, ramp gain, allowed error, actuator limit.
    coupling : RelayCoupling
        What the other axes' relays excite on this axis (0 for a single axis).

    Returns
    -------
    AxisGains
        The gains, with any design warnings in ``warnings``.

    Raises
    ------
    DesignInfeasibleError
        ``c >= B/J`` somewhere in the box, or the input needed exceeds ``u_limit_v``.
    DataError
        Non-physical inputs (k <= 0, a box reaching J <= 0 or B <= 0, an inverted envelope).
    """
    name = envelope.name
    _check_axis(name, identified, k, c, envelope)
    box = _Box.of(name, identified, envelope.J_true_range, options.sigma)
    box.check_slope(name, c, options.sigma)
    linear = _linear_gains(c, k, box, options.margin)
    switching = _switching_constants(k, envelope, options)
    sampled = _SampledData.of(k, box, linear, switching, envelope, options.ts_s)
    zones = _dead_zones(k, c, envelope, switching.M1S, sampled.j_eff, box.B, options, coupling)
    eps, kp = _hierarchy(c, k, zones.D, sampled.band, box.B)
    _check_actuator(name, linear, switching.M1L, envelope, k, options.u_limit_v)
    gains = AxisGains(
        name=name,
        c=float(c),
        k=float(k),
        alpha=linear.alpha,
        beta=linear.beta,
        gamma=linear.gamma,
        M1L=switching.M1L,
        M1S=switching.M1S,
        M2=switching.M2,
        M1d=zones.M1d,
        dead_zone_D=float(zones.D),
        continuous_dead_zone=zones.continuous,
        eps=eps,
        kp_before_sliding=kp,
        F_min=float(envelope.F_min),
        F_max=float(envelope.F_max),
        F_rest_min=float(envelope.F_rest_min),
        F_rest_max=float(envelope.F_rest_max),
        J_range=box.J_identified,
        B_range=box.B,
        J_design_range=box.J,
        sampled_band=float(sampled.band),
        ts_s=float(options.ts_s),
        identified=ParameterEstimate(
            J=float(identified.J),
            B=float(identified.B),
            J_stderr=_float_or_none(identified.J_stderr),
            B_stderr=_float_or_none(identified.B_stderr),
        ),
    )
    margins: dict[str, float | None] = {"required": float(options.margin)}
    margins |= {f"{row.term}_{row.branch}": row.margin for row in gains.inequalities()}
    margins |= gains.rest_margins()
    warnings = (
        *_box_warnings(name, identified, c, box, options.margin),
        *_dead_zone_warnings(name, zones.D * math.sqrt(c * c + 1.0) / c, options),
    )
    return replace(gains, margins=margins, warnings=warnings)


def _check_axis(
    name: str, identified: ParameterEstimate, k: float, c: float, envelope: AxisEnvelope
) -> None:
    """DataError for non-finite or non-physical inputs (names the axis, key and value)."""
    values = {
        "J": identified.J,
        "B": identified.B,
        "k": k,
        "c": c,
        "F_min": envelope.F_min,
        "F_max": envelope.F_max,
    }
    for key, value in values.items():
        if not math.isfinite(value):
            raise DataError(f"{name}: {key}={value} must be finite")
    checks = (
        ("J", identified.J > 0, "> 0"),
        ("B", identified.B > 0, "> 0"),
        ("k", k > 0, "> 0"),
        ("c", c > 0, "> 0"),
        ("F_max", envelope.F_max >= envelope.F_min, f">= F_min={envelope.F_min}"),
    )
    for key, ok, rule in checks:
        if not ok:
            raise DataError(f"{name}: {key}={values[key]} must be {rule}")
    low, high = envelope.F_rest_min, envelope.F_rest_max
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise DataError(f"{name}: F_rest=({low}, {high}) must be finite with min <= max")


@dataclass(frozen=True)
class _Box:
    """The ranges (min, max) the design holds over: J of the identification alone, J, B."""

    J_identified: tuple[float, float]
    J: tuple[float, float]
    B: tuple[float, float]

    @classmethod
    def of(
        cls,
        name: str,
        identified: ParameterEstimate,
        J_true_range: tuple[float, float] | None,
        sigma: float,
    ) -> _Box:
        J, B = identified.J, identified.B
        return cls(
            J_identified=_span(name, "J", J, identified.J_stderr, sigma),
            J=_span(name, "J", J, identified.J_stderr, sigma, J_true_range),
            B=_span(name, "B", B, identified.B_stderr, sigma),
        )

    def check_slope(self, name: str, c: float, sigma: float) -> None:
        """DesignInfeasibleError unless ``c < B/J`` holds over the whole box."""
        (b_min, _), (_, j_max) = self.B, self.J
        if c >= b_min / j_max:
            raise DesignInfeasibleError(
                f"{name}: c < B/J fails: c={c:g} >= B/J={b_min / j_max:.6g} "
                f"(worst case B_min={b_min:.6g}, J_max={j_max:.6g} over the ±{sigma:g}σ box "
                "and the payload range)"
            )


def _span(
    name: str,
    key: str,
    value: float,
    stderr: float | None,
    sigma: float,
    known: tuple[float, float] | None = None,
) -> tuple[float, float]:
    """(low, high) of a parameter: ±sigma standard errors about the value and the known range."""
    half = sigma * (0.0 if stderr is None else float(stderr))
    if value - half <= 0:
        raise DataError(
            f"{name}: {key}={value:.6g} ± {sigma:g}·{key}_stderr={stderr} reaches {key} <= 0; "
            "the identification is too uncertain to design on"
        )
    low, high = value, value
    if known is not None:
        low, high = min(low, float(known[0])), max(high, float(known[1]))
    if low - half <= 0:
        raise DataError(f"{name}: {key} range {known} ± {sigma:g}σ reaches {key} <= 0")
    return float(low - half), float(high + half)


def _box_warnings(
    name: str, identified: ParameterEstimate, c: float, box: _Box, margin: float
) -> tuple[str, ...]:
    """Unknown standard errors, and a slope within ``margin`` of its bound."""
    warnings = [
        f"{name}: {key}_stderr is unknown: the design treats {key}={value:.6g} as exact"
        for key, value, stderr in (
            ("J", identified.J, identified.J_stderr),
            ("B", identified.B, identified.B_stderr),
        )
        if stderr is None
    ]
    bound = box.B[0] / box.J[1]
    if c > (1.0 - margin) * bound:
        warnings.append(f"{name}: c={c:g} is within {margin:.0%} of B/J={bound:.6g}")
    return tuple(warnings)


@dataclass(frozen=True)
class _LinearGains:
    alpha: Branches
    beta: Branches
    gamma: Branches


def _linear_gains(c: float, k: float, box: _Box, margin: float) -> _LinearGains:
    """phi_alpha, phi_beta, phi_gamma placed ``margin`` beyond their worst-case bounds."""
    bound = term_bounds(c, k, box.J, box.B)

    def placed(pair: tuple[float, float]) -> Branches:
        return Branches(pos=below(pair[0], margin), neg=above(pair[1], margin))

    return _LinearGains(placed(bound.alpha), placed(bound.beta), placed(bound.gamma))


@dataclass(frozen=True)
class _SwitchingConstants:
    M1L: Branches
    M1S: Branches
    M2: Branches


def _switching_constants(
    k: float, envelope: AxisEnvelope, options: DesignOptions
) -> _SwitchingConstants:
    """Eq. 14's M1L, M1S (phi_f beyond F_min/k, F_max/k) and M2 (the growth of F with e)."""
    # The slack is measured against the larger envelope end so that an end close to zero
    # (a bound of ~0) still gets a real safety distance.
    f_ref = max(abs(envelope.F_min), abs(envelope.F_max)) / k
    low, high = envelope.F_min / k, envelope.F_max / k
    m2 = (1.0 + options.margin) * abs(envelope.dF_de_max) / k
    return _SwitchingConstants(
        M1L=_outside(low, high, options.m1l_margin, f_ref),
        M1S=_outside(low, high, options.margin, f_ref),
        M2=Branches(pos=0.0 - m2, neg=m2),
    )


def _outside(low: float, high: float, margin: float, reference: float) -> Branches:
    """A switching pair below ``low`` and above ``high`` by ``margin`` of ``reference``."""
    slack = margin * ROUNDING_GUARD * reference
    return Branches(pos=low - slack, neg=high + slack)


@dataclass(frozen=True)
class _SampledData:
    """The inertia one sample of switching moves (units of J) and the band of |s| it leaves."""

    j_eff: float
    band: float

    @classmethod
    def of(
        cls,
        k: float,
        box: _Box,
        linear: _LinearGains,
        switching: _SwitchingConstants,
        envelope: AxisEnvelope,
        ts_s: float,
    ) -> _SampledData:
        j_eff = box.J[0]
        if envelope.input_response_max:
            # Coupling through M(q) makes an axis react faster than its own J suggests.
            j_eff = min(j_eff, k / envelope.input_response_max)
        return cls(j_eff=j_eff, band=k * _jump(linear, switching, envelope) * ts_s / j_eff)


def _jump(linear: _LinearGains, switching: _SwitchingConstants, envelope: AxisEnvelope) -> float:
    """The largest jump of u (V) across s = 0 along the trajectory."""
    m1l, m1s, beta, gamma = switching.M1L, switching.M1S, linear.beta, linear.gamma
    jump = max(abs(m1l.pos - m1s.neg), abs(m1s.pos - m1l.neg))
    reference = abs(beta.pos - beta.neg) * _abs_max(envelope.dqd)
    reference += abs(gamma.pos - gamma.neg) * _abs_max(envelope.ddqd)
    return jump + reference


@dataclass(frozen=True)
class _DeadZones:
    M1d: Branches
    continuous: ContinuousDeadZone
    D: float


def _dead_zones(
    k: float,
    c: float,
    envelope: AxisEnvelope,
    m1s: Branches,
    j_eff: float,
    b_range: tuple[float, float],
    options: DesignOptions,
    coupling: RelayCoupling,
) -> _DeadZones:
    """M1d, the continuous dead zone and the zone width D (docs/method.md §9.6, §9.7).

    Both zones are centred on the at-rest load. M1d holds it with the full margin (phi_f's
    slack rule); ML with the inner slack, because beyond DL the ramp rises to MH, which keeps
    the full margin, and a load nearer ML's branch switches less. DL holds ML's own sampled
    limit cycle; between DL and DH the magnitude acts as a proportional gain on s, kept at
    ``layer_gain`` of the sampled-data stability limit. D holds one sample of the zone relay.
    """
    rest_lo, rest_hi = envelope.F_rest_min, envelope.F_rest_max
    center = 0.5 * (rest_lo + rest_hi) / k
    rest_half = 0.5 * (rest_hi - rest_lo) / k
    rest_ref = max(abs(rest_lo), abs(rest_hi)) / k
    m1d = _outside(rest_lo / k, rest_hi / k, options.margin, rest_ref)
    ml = rest_half + options.ml_margin * rest_ref
    mh = max(center - m1s.pos, m1s.neg - center, ml)
    norm = math.sqrt(c * c + 1.0)
    own_relay = _relay_amplitude(k, j_eff, b_range, options.ts_s) * ml
    dl = RELAY_CONTAINMENT * (own_relay + coupling.inner) / norm
    gain = options.layer_gain * _layer_gain_limit(k, j_eff, b_range, options.ts_s)
    dh = dl + (mh - ml) / (gain * norm)
    zone_excursion = k * (m1d.neg - m1d.pos) * options.ts_s / j_eff
    width = max(dh, RELAY_CONTAINMENT * (zone_excursion + coupling.zone) / norm)
    return _DeadZones(
        M1d=m1d, continuous=ContinuousDeadZone(MH=mh, ML=ml, DH=dh, DL=dl, center=center), D=width
    )


def _hierarchy(
    c: float, k: float, dead_zone: float, band: float, b_range: tuple[float, float]
) -> tuple[float, float]:
    """``eps`` on |s| (rad/s or m/s) and the P gain before sliding (V/rad or V/m).

    eps sits above the dead zone and the sampled band so that a sliding axis counts as
    sliding; ``kp = c·B_min/(2k)`` puts the P loop's pole near ``-c/2``, slower than the
    sliding line, so an axis does not reach before those above it.
    """
    eps = 1.5 * max(dead_zone * math.sqrt(c * c + 1.0), band)
    return float(eps), float(0.5 * c * b_range[0] / k)


def _dead_zone_warnings(name: str, steady_error: float, options: DesignOptions) -> tuple[str, ...]:
    """A warning when the dead zone allows a steady error above ``allowable_error``."""
    allowed = options.allowable_error
    if allowed is None or steady_error <= allowed:
        return ()
    return (
        f"{name}: the dead zone allows a steady error up to {steady_error:.3g} "
        f"> allowable_error={allowed:g} (sampled-data limit at ts={options.ts_s:g} s)",
    )


def _relay_amplitude(k: float, j_eff: float, b_range: tuple[float, float], ts_s: float) -> float:
    """Amplitude of |s| per volt of a sampled relay ±M about the load (docs/method.md §9.3).

    With a held input the velocity, and so s, obeys ``s[n+1] = a·s[n] - g·M·sign(s[n])`` with
    ``a = exp(-B·Ts/J)`` and ``g = (k/B)(1 - a)``; the cycle ``±A`` has ``A = g·M/(1 + a)``
    (about ``k·M·Ts/(2J)``). Worst case over the B range.
    """
    amplitudes = []
    for b in b_range:
        a = math.exp(-b * ts_s / j_eff)
        amplitudes.append(k * (1.0 - a) / (b * (1.0 + a)))
    return max(amplitudes)


def _layer_gain_limit(k: float, j_eff: float, b_range: tuple[float, float], ts_s: float) -> float:
    """Largest gain on s (V per rad/s) whose sampled loop is stable over the box (§9.4).

    Over one held sample the axis' velocity (and so s) responds to a step of u by
    ``(k/B)(1 - a)`` with ``a = exp(-B·Ts/J)``; the loop ``s[n+1] = (a - G·(k/B)(1 - a))·s[n]``
    is stable for ``G < (1 + a)·B / (k·(1 - a))``.
    """
    limits = []
    for b in b_range:
        a = math.exp(-b * ts_s / j_eff)
        limits.append((1.0 + a) * b / (k * (1.0 - a)))
    return min(limits)


def _check_actuator(
    name: str,
    linear: _LinearGains,
    m1: Branches,
    envelope: AxisEnvelope,
    k: float,
    u_limit_v: float | None,
) -> None:
    """DesignInfeasibleError when Eq. 13 on the trajectory (e = 0) needs more than the limit."""
    if u_limit_v is None:
        return
    needed = _input_needed(linear, m1, np.asarray(envelope.dqd), np.asarray(envelope.ddqd))
    if needed > u_limit_v:
        raise DesignInfeasibleError(
            f"{name}: the switching input needs |u|={needed:.4g} V along the trajectory "
            f"> u_limit={u_limit_v:g} V (phi_f < F_min/k={envelope.F_min / k:.4g}, "
            f"phi_f > F_max/k={envelope.F_max / k:.4g})"
        )


def _input_needed(linear: _LinearGains, m1: Branches, dqd: np.ndarray, ddqd: np.ndarray) -> float:
    """Largest |u| of Eq. 13 on the trajectory (e = 0) over every branch combination."""
    if dqd.size == 0:
        return max(abs(m1.pos), abs(m1.neg))
    worst = 0.0
    for f in (m1.pos, m1.neg):
        for b in (linear.beta.pos, linear.beta.neg):
            for g in (linear.gamma.pos, linear.gamma.neg):
                worst = max(worst, float(np.max(np.abs(f + b * dqd + g * ddqd))))
    return worst


def design_gains(
    model: IdentifiedModel,
    envelope: DisturbanceEnvelope,
    *,
    slopes: float | Sequence[float],
    options: DesignOptions | Sequence[DesignOptions] = DesignOptions(),
) -> GainDesign:
    """Design the switching gains of every axis of ``model`` over a disturbance envelope.

    Two passes: the inner relays of the other axes (their ML, or half their M1d jump in the
    discrete zone) shake each axis through the coupled input response, so the second pass
    widens every DL (and D) by what the first pass' relays excite (:class:`RelayCoupling`).

    Parameters
    ----------
    model : IdentifiedModel
        Identified J, B, k (and standard errors) per axis.
    envelope : DisturbanceEnvelope
        From :func:`smc_design.design.envelope.disturbance_envelope`; must hold every model axis.
    slopes : float or sequence of float
        Switching-line slope c per axis (1/s), or one value for all.
    options : DesignOptions or sequence of DesignOptions
        One for every axis, or one per axis (e.g. per-axis actuator limits); all must require
        the same margin, the design's one.

    Raises
    ------
    DesignInfeasibleError
        An inequality cannot hold on some axis (the message names it and the numbers).
    DataError
        Wrong number of slopes or options, an axis missing from the envelope, bad options.
    """
    n = len(model.axes)
    c_values = _per_axis("slopes", slopes, n)
    per_axis = _per_axis_options(options, n)
    envelopes = [envelope.axis(ax.name) for ax in model.axes]
    # The J/B box takes the total standard error: the statistical one and the spread of the
    # identification's own choices (AxisModel.total_stderr).
    identified = [
        replace(ax.parameters, J_stderr=ax.total_stderr("J"), B_stderr=ax.total_stderr("B"))
        for ax in model.axes
    ]
    widened = tuple(
        f"{ax.name}: the J/B box uses the total standard errors (statistical and the "
        f"identification's model error): J {ax.total_stderr('J'):.3g}, B "
        f"{ax.total_stderr('B'):.3g} (statistical {ax.J_stderr:.3g}, {ax.B_stderr:.3g})"
        for ax in model.axes
        if ax.J_stderr is not None
        and ax.B_stderr is not None
        and (ax.model_error("J") > 0 or ax.model_error("B") > 0)
    )

    def one_axis(i: int, coupling: RelayCoupling) -> AxisGains:
        return design_axis_gains(
            identified[i],
            model.axes[i].k,
            envelopes[i],
            c=c_values[i],
            options=per_axis[i],
            coupling=coupling,
        )

    first = [one_axis(i, RelayCoupling()) for i in range(n)]
    couplings = _relay_couplings(envelopes, first, per_axis)
    axes = tuple(one_axis(i, couplings[i]) for i in range(n))
    warnings = widened + tuple(w for ax in axes for w in ax.warnings)
    return GainDesign(axes=axes, margin=float(per_axis[0].margin), warnings=warnings)


def _relay_couplings(
    envelopes: Sequence[AxisEnvelope],
    first: Sequence[AxisGains],
    options: Sequence[DesignOptions],
) -> list[RelayCoupling]:
    """What every axis' relays of the first pass excite on each other axis (half a sample)."""
    n = len(first)
    inner = [a.continuous_dead_zone.ML for a in first]
    zone = [0.5 * (a.M1d.neg - a.M1d.pos) for a in first]
    couplings = []
    for i, env in enumerate(envelopes):
        row = env.input_coupling
        if row is None or len(row) != n:
            couplings.append(RelayCoupling())
            continue
        ts_s = options[i].ts_s
        excited = [
            0.5 * ts_s * sum(row[j] * level[j] for j in range(n) if j != i)
            for level in (inner, zone)
        ]
        couplings.append(RelayCoupling(*excited))
    return couplings


def _per_axis_options(
    options: DesignOptions | Sequence[DesignOptions], n: int
) -> list[DesignOptions]:
    if isinstance(options, DesignOptions):
        return [options] * n
    values = list(options)
    if len(values) == 1:
        values = values * n
    if len(values) != n:
        raise DataError(f"options has {len(values)} entries; give 1 or one per axis ({n})")
    margins = sorted({o.margin for o in values})
    if len(margins) > 1:
        raise DataError(f"options require margins {margins}; a design has one required margin")
    return values


def _per_axis(key: str, value: Any, n: int) -> list[Any]:
    if np.isscalar(value):
        return [float(value)] * n
    values = [float(v) for v in value]
    if len(values) == 1:
        return values * n
    if len(values) != n:
        raise DataError(f"{key} has {len(values)} values; give 1 or one per axis ({n})")
    return values


def _abs_max(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else 0.0


def _float_or_none(value: float | None) -> float | None:
    return None if value is None else float(value)
