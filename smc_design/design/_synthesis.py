"""Switching gains from the existence condition (Eq. 15), one axis at a time, on any plant.

An axis' design starts from its identified J, B (with standard errors) and k, its disturbance
envelope (:class:`~smcid.smc_design.design._envelope.AxisEnvelope`) and the :class:`DesignOptions`.
The rules, each step a function below:

* **Box** (docs/method.md §8.4): J and B over the identified value ± ``sigma`` standard errors;
  the inequalities hold over the hull of that box and the plant's own-axis inertia along the
  trajectory over the payloads.
* **Term in s** (§8.10): ``u_s = -K·s`` adds ``k·K`` to the damping of Eq. 15's s² term, so the
  slope must satisfy ``c < (B + k·K)/J`` over the box. ``s_gain=0`` keeps ``c < B/J`` (infeasible
  otherwise); ``"auto"`` takes the smallest K that gives the row the required margin (0 when
  c < B/J already has it); a number is checked. K is capped at half the boundary layer's gain
  budget, ``0.5·rho·G0`` (§9.10).
* **Linear gains and Eq. 14** (§8.6, §8.7): every gain sits ``margin`` beyond its worst-case
  bound of :mod:`smcid.smc_design.design._existence`; phi_f's slack is measured against
  ``max(|F_min|, |F_max|)/k``. ``phi_f = M1 + M2·|e|``: M1L (``s·e > 0``, the convergence
  direction) with ``convergence_margin`` (3× margin), M1S with the margin, ``M2 =
  (1 + margin)·max|dF/dq|/k`` opposite to s.
* **Rates and the sampled-data band** (§9.1, §9.12): the largest ``|dq_d|`` and ``|ddq_d|`` of the
  design moves, or the rate limits of the options where larger; one sample of switching at
  those rates moves s by ``k·Δu·Ts/J_eff`` (J_eff the lightest inertia the axis shows,
  coupling included).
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
* **Boundary layer and load estimate** (§9.9-§9.11, :mod:`smcid.smc_design.design._layer`): the
  recommended law's layer width, slope, integrator gain, clamp and start value. The gains.json
  object ``continuous_dead_zone`` then describes the layer (ML = DL = 0, DH = phi/sqrt(c²+1),
  MH = the slope's reach, center = w0), so a reader that knows only Fig. 18 runs a continuous
  law that still meets Eq. 15 outside the layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from smcid._common.errors import DataError, DesignInfeasibleError
from smcid.identify._model import IdentifiedModel
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._envelope import AxisEnvelope, DisturbanceEnvelope
from smcid.smc_design.design._existence import ROUNDING_GUARD, above, below, term_bounds
from smcid.smc_design.design._gains import (
    AxisGains,
    BandRates,
    Branches,
    ContinuousDeadZone,
    GainDesign,
)
from smcid.smc_design.design._layer import LayerSettings, design_layer, middle
from smcid.smc_design.design._observer import design_observer
from smcid.smc_design.design._options import DesignOptions
from smcid.smc_design.design._zones import (
    RelayCoupling,
    dead_zone_warnings,
    dead_zones,
    outside,
    relay_couplings,
    rest_relays,
)

#: The defaults of :func:`design_axis_gains` and :func:`design_gains`.
_DEFAULT_OPTIONS = DesignOptions()
_NO_COUPLING = RelayCoupling()
#: The term in s may use at most this share of the boundary layer's gain budget rho·G0.
S_GAIN_SHARE = 0.5


def design_axis_gains(
    identified: ParameterEstimate,
    k: float,
    envelope: AxisEnvelope,
    *,
    c: float,
    options: DesignOptions = _DEFAULT_OPTIONS,
    coupling: RelayCoupling = _NO_COUPLING,
    moves: tuple[str, ...] = (),
    input_unit: str = "V",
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
        Switching-line slope, 1/s; must satisfy ``c < (B + k·K)/J`` over the box.
    options : DesignOptions
        Margins, box width, sampling period, ramp gain, allowed error, actuator limit, the
        term in s, the layer's settings and rate limits.
    coupling : RelayCoupling
        What the other axes' relays excite on this axis (0 for a single axis).
    moves : tuple of str
        Names of the design moves, recorded with the rates.
    input_unit : str
        Unit of the drive input u (the model's ``input_unit``); "V" in the units here stands
        for it, and the gains record it.

    Returns
    -------
    AxisGains
        The gains, with any design warnings in ``warnings``.

    Raises
    ------
    DesignInfeasibleError
        ``c >= (B + k·K)/J`` somewhere in the box, a term in s beyond its sampled-data limit,
        or the input needed exceeds ``u_limit_v``.
    DataError
        Non-physical inputs (k <= 0, a box reaching J <= 0 or B <= 0, an inverted envelope).
    """
    name = envelope.name
    _check_axis(name, identified, k, c, envelope)
    box = _Box.of(name, identified, envelope.J_true_range, options.sigma)
    j_eff = _effective_inertia(k, box, envelope)
    s_gain = _s_gain(name, c, k, box, j_eff, options)
    linear = _linear_gains(c, k, box, options.margin)
    switching = _switching_constants(k, envelope, options)
    dqd_max, ddqd_max = _move_rates(envelope, options)
    band = k * _jump(linear, switching, dqd_max, ddqd_max) * options.ts_s / j_eff
    zones = dead_zones(k, c, envelope, switching.M1S, j_eff, box.B, options, coupling)
    eps, kp = _hierarchy(c, k, zones.D, band, box.B)
    _check_actuator(name, linear, switching.M1L, envelope, k, options.u_limit_v, input_unit)
    rates = BandRates(dqd_max, ddqd_max, e_max=eps / c, trajectories=moves)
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
        sampled_band=float(band),
        ts_s=float(options.ts_s),
        identified=ParameterEstimate(
            J=float(identified.J),
            B=float(identified.B),
            J_stderr=_float_or_none(identified.J_stderr),
            B_stderr=_float_or_none(identified.B_stderr),
        ),
        s_gain=float(s_gain),
        band_rates=rates,
        input_unit=input_unit,
    )
    gains = _with_layer(gains, j_eff, rates, envelope, options)
    margins: dict[str, float | None] = {"required": float(options.margin)}
    margins |= {f"{row.term}_{row.branch}": row.margin for row in gains.inequalities()}
    margins |= gains.rest_margins()
    warnings = (
        *_box_warnings(name, identified, c, k, s_gain, box, options.margin),
        *dead_zone_warnings(name, zones.D * math.sqrt(c * c + 1.0) / c, options),
    )
    return replace(gains, margins=margins, warnings=warnings)


def _with_layer(
    gains: AxisGains,
    j_eff: float,
    rates: BandRates,
    envelope: AxisEnvelope,
    options: DesignOptions,
) -> AxisGains:
    """The gains with the boundary layer and load estimate, and the zone object describing it."""
    settings = LayerSettings(
        j_eff=j_eff,
        rates=rates,
        rho=options.layer_rho,
        damping=options.estimate_damping,
        resolution=options.measurement_step,
        start_states=envelope.start_states,
    )
    layer, estimate = design_layer(gains, settings)
    observer = None
    if options.velocity_observer and options.measurement_step > 0:
        observer = design_observer(
            name=gains.name,
            k=gains.k,
            j_range=gains.J_design_range,
            b_range=gains.B_range,
            B=gains.identified.B if gains.identified is not None else middle(gains.B_range),
            ts_s=gains.ts_s,
            c=gains.c,
            gain=layer.slope + gains.s_gain,
            alpha=middle(gains.alpha),
            ki=estimate.ki,
            f_span=gains.F_max - gains.F_min,
            step=options.measurement_step,
            friction=options.holding_friction,
            u_limit=options.u_limit_v,
            max_hz=options.observer_max_hz,
        )
    zone = ContinuousDeadZone(
        MH=layer.slope * layer.phi,
        ML=0.0,
        DH=layer.phi / math.sqrt(gains.c * gains.c + 1.0),
        DL=0.0,
        center=estimate.w0,
    )
    return replace(
        gains,
        boundary_layer=layer,
        load_estimate=estimate,
        continuous_dead_zone=zone,
        velocity_observer=observer,
    )


def _effective_inertia(k: float, box: _Box, envelope: AxisEnvelope) -> float:
    """The inertia one sample of input really moves (docs/method.md §9.1), units of J."""
    j_eff = box.J[0]
    if envelope.input_response_max:
        # Coupling through M(q) makes an axis react faster than its own J suggests.
        j_eff = min(j_eff, k / envelope.input_response_max)
    return j_eff


def _s_gain(
    name: str, c: float, k: float, box: _Box, j_eff: float, options: DesignOptions
) -> float:
    """K of the term in s (docs/method.md §8.10), checked against Eq. 15 and its limit."""
    (b_min, _), (_, j_max) = box.B, box.J
    margin = options.margin
    limit = S_GAIN_SHARE * options.layer_rho * sampled.deadbeat_gain(k, j_eff, box.B, options.ts_s)
    where = (
        f"(worst case B_min={b_min:.6g}, J_max={j_max:.6g} over the ±{options.sigma:g}σ box "
        "and the payload range)"
    )
    if options.s_gain == "auto":
        needed = (c * j_max / (1.0 - margin) * ROUNDING_GUARD - b_min) / k
        if needed <= 0:
            return 0.0
        if needed > limit:
            c_max = (1.0 - margin) * (b_min + k * limit) / j_max
            raise DesignInfeasibleError(
                f"{name}: c={c:g} needs a term in s K={needed:.4g} (c < (B + k K)/J with the "
                f"{margin:g} margin {where}), above its sampled-data limit {limit:.4g} = "
                f"{S_GAIN_SHARE:g}·rho·G0 (J_eff={j_eff:.4g}, ts={options.ts_s:g} s); the "
                f"largest slope it allows is c={c_max:.4g}"
            )
        return float(needed)
    s_gain = float(options.s_gain)
    bound = (b_min + k * s_gain) / j_max
    if c >= bound:
        if s_gain == 0:
            raise DesignInfeasibleError(
                f"{name}: c < B/J fails: c={c:g} >= B/J={bound:.6g} {where}; a term in s "
                f"(s_gain='auto') would need K={(c * j_max / (1.0 - margin) - b_min) / k:.4g}"
            )
        raise DesignInfeasibleError(
            f"{name}: c < (B + k K)/J fails: c={c:g} >= {bound:.6g} with K={s_gain:g} {where}"
        )
    if s_gain > limit:
        raise DesignInfeasibleError(
            f"{name}: s_gain K={s_gain:g} exceeds its sampled-data limit {limit:.4g} = "
            f"{S_GAIN_SHARE:g}·rho·G0 (J_eff={j_eff:.4g}, ts={options.ts_s:g} s)"
        )
    return s_gain


def _move_rates(envelope: AxisEnvelope, options: DesignOptions) -> tuple[float, float]:
    """Largest ``|dq_d|`` and ``|ddq_d|`` the band covers: the moves', raised to the rate limits."""
    dqd_max = max(_abs_max(np.asarray(envelope.dqd)), options.qd_max or 0.0)
    ddqd_max = max(_abs_max(np.asarray(envelope.ddqd)), options.qdd_max or 0.0)
    return float(dqd_max), float(ddqd_max)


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
    name: str,
    identified: ParameterEstimate,
    c: float,
    k: float,
    s_gain: float,
    box: _Box,
    margin: float,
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
    bound = (box.B[0] + k * s_gain) / box.J[1]
    if c > (1.0 - margin) * bound:
        text = "B/J" if s_gain == 0 else "(B + k K)/J"
        warnings.append(f"{name}: c={c:g} is within {margin:.0%} of {text}={bound:.6g}")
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
        M1L=outside(low, high, options.m1l_margin, f_ref),
        M1S=outside(low, high, options.margin, f_ref),
        M2=Branches(pos=0.0 - m2, neg=m2),
    )


def _jump(
    linear: _LinearGains, switching: _SwitchingConstants, dqd_max: float, ddqd_max: float
) -> float:
    """The largest jump of u (V) across s = 0 at the given rates (rad/s, rad/s²)."""
    m1l, m1s, beta, gamma = switching.M1L, switching.M1S, linear.beta, linear.gamma
    jump = max(abs(m1l.pos - m1s.neg), abs(m1s.pos - m1l.neg))
    reference = abs(beta.pos - beta.neg) * dqd_max
    reference += abs(gamma.pos - gamma.neg) * ddqd_max
    return jump + reference


def _hierarchy(
    c: float, k: float, dead_zone: float, band: float, b_range: tuple[float, float]
) -> tuple[float, float]:
    """``eps`` on ``|s|`` (rad/s or m/s) and the P gain before sliding (V/rad or V/m).

    eps sits above the dead zone and the sampled band so that a sliding axis counts as
    sliding; ``kp = c·B_min/(2k)`` puts the P loop's pole near ``-c/2``, slower than the
    sliding line, so an axis does not reach before those above it.
    """
    eps = 1.5 * max(dead_zone * math.sqrt(c * c + 1.0), band)
    return float(eps), float(0.5 * c * b_range[0] / k)


def _check_actuator(
    name: str,
    linear: _LinearGains,
    m1: Branches,
    envelope: AxisEnvelope,
    k: float,
    u_limit_v: float | None,
    unit: str,
) -> None:
    """DesignInfeasibleError when Eq. 13 on the trajectory (e = 0) needs more than the limit."""
    if u_limit_v is None:
        return
    needed = _input_needed(linear, m1, np.asarray(envelope.dqd), np.asarray(envelope.ddqd))
    if needed > u_limit_v:
        raise DesignInfeasibleError(
            f"{name}: the switching input needs |u|={needed:.4g} {unit} along the trajectory "
            f"> u_limit={u_limit_v:g} {unit} (phi_f < F_min/k={envelope.F_min / k:.4g}, "
            f"phi_f > F_max/k={envelope.F_max / k:.4g})"
        )


def _input_needed(linear: _LinearGains, m1: Branches, dqd: np.ndarray, ddqd: np.ndarray) -> float:
    """Largest ``|u|`` of Eq. 13 on the trajectory (e = 0) over every branch combination."""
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
    options: DesignOptions | Sequence[DesignOptions] = _DEFAULT_OPTIONS,
) -> GainDesign:
    """Design the switching gains of every axis of ``model`` over a disturbance envelope.

    The inner relays of the other axes (their ML, or half their M1d jump in the discrete
    zone) shake each axis through the coupled input response, so every DL (and D) is widened
    by what they excite (:class:`RelayCoupling`); both levels follow from each axis' at-rest
    load and options alone, so they are known before any axis is designed.

    Parameters
    ----------
    model : IdentifiedModel
        Identified J, B, k (and standard errors) per axis.
    envelope : DisturbanceEnvelope
        From :func:`smcid.smc_design.design._envelope.disturbance_envelope`; must hold every model
        axis.
    slopes : float or sequence of float
        Switching-line slope c per axis (1/s), or one value for all.
    options : DesignOptions or sequence of DesignOptions
        One for every axis, or one per axis (e.g. per-axis actuator limits); all must require
        the same margin, the design's one.

    Returns
    -------
    GainDesign
        The gains of every axis in hierarchy order (first axis highest), the margin required,
        and the design's warnings.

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
    for ax, opts in zip(model.axes, per_axis, strict=True):
        _check_total_box(ax, opts.sigma)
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

    levels = [rest_relays(model.axes[i].k, envelopes[i], per_axis[i]) for i in range(n)]
    couplings = relay_couplings(envelopes, levels, per_axis)
    axes = tuple(
        design_axis_gains(
            identified[i],
            model.axes[i].k,
            envelopes[i],
            c=c_values[i],
            options=per_axis[i],
            coupling=couplings[i],
            moves=envelope.move_names,
            input_unit=model.axes[i].input_unit,
        )
        for i in range(n)
    )
    warnings = widened + tuple(w for ax in axes for w in ax.warnings)
    return GainDesign(axes=axes, margin=float(per_axis[0].margin), warnings=warnings)


def _check_total_box(ax: Any, sigma: float) -> None:
    """DataError when J or B ± sigma total standard errors reaches 0 because of the
    identification's model error: the message names the statistical and the model-error
    parts apart (the box's own check names the statistical one alone)."""
    for key in ("J", "B"):
        value, total, error = getattr(ax, key), ax.total_stderr(key), ax.parameters.stderr(key)
        model_error = ax.model_error(key)
        if total is None or model_error <= 0 or value - sigma * total > 0:
            continue
        raise DataError(
            f"{ax.name}: {key}={value:.6g} ± {sigma:g}·total_stderr={sigma * total:.4g} "
            f"reaches {key} <= 0: the statistical standard error is {error:.3g} and the "
            f"identification's model error (diagnostics.sensitivity) {model_error:.3g}; the "
            "identification is too uncertain to design on"
        )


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
