"""The gain design for a plant described by its limits (``smcid design --plant plant.json``;
docs/method.md §8.11).

Each axis the plant names (and the model holds) gets an :class:`AxisEnvelope` built from its
description (:mod:`smcid.smc_design.plant._description`) and is designed by
:func:`~smcid.smc_design.design._synthesis.design_gains` with the same Eq. 15 rules, margins, dead
zones and sampled-data band as the built-in robot; the hierarchy follows the plant's axis
order. From the description:

* ``[F_min, F_max]`` is the envelope itself: the plant states the disturbance the switching
  term must dominate, so no J/B widening is added (that belongs to an envelope *estimated* with
  the identified J and B, see :mod:`smcid.smc_design.design._disturbance_log`);
* ``qd_max`` and ``qdd_max`` become the desired-rate series of the envelope: every combination
  of ``{-qd_max, 0, qd_max}`` and ``{-qdd_max, 0, qdd_max}``, so the band (largest ``|dq_d|``,
  ``|ddq_d|``) and the actuator check (Eq. 13 at e = 0 over every branch) see the worst case;
* ``u_max`` is the actuator limit; ``F_rest``, ``J_range`` and ``dF_dq_max`` the at-rest part,
  the inertia over the load range and the position sensitivity (absent: the whole range, the
  identified box alone, 0).

Each axis gets the recommended law as the built-in robot does (``design_gains``): the boundary
layer sized at the plant's rates, the load estimate clamped to ``[F_min, F_max]/k`` and started
at the middle of the at-rest part (a plant records no start poses), and the term in s when
``s_gain`` asks for it (docs/method.md §8.10, §9.9-§9.11).

Without a slope, an axis with an ideal measurement gets ``c = DEFAULT_SLOPE_SHARE · B_min/J_max``
over its design box, half of Eq. 15's bound ``c < B/J`` (docs/method.md §8.3). An axis read by a
quantized encoder gets its slope from that measurement instead (:func:`encoder_slope`,
docs/quiet_law.md "The default slope with an encoder"): the velocity observer's bandwidth over
``OBSERVER_SLOPE_RATIO``, with the term in s that slope needs (``s_gain`` left at its default),
the half-B/J slope as its floor. The observer's bandwidth depends on the slope it serves, so the
two are designed in turn until the slope settles (the bandwidth lies on a grid: two or three
rounds).

**The real sensor and drive** (docs/method.md §9.14). The axis' ``measurement`` sets the law's
encoder step (the count flicker near rest of §9.13, as ``--encoder-counts`` does on the built-in
robot), and the lag of the measurement and of the actuator (delays, the velocity filter's and
the current loop's time constants) limits the layer's share of the dead-beat gain to
:func:`~smcid.smc_design.plant._instruments.lag_rho_limit` (real sampled poles with that lag).

**The friction curve** (docs/method.md §8.5). The identified curve
(:meth:`~smcid.identify._model.AxisModel.friction_curve`) less the model's viscous term, over the
velocities ``[-qd_max, qd_max]`` with stiction at rest, is part of F; a range that does not
hold it is widened to it, with a warning. gains.json records the curve, the measurement, the
actuator and the axis' position unit, so the validation and the C export use the same ones.

The built-in robot can be described the same way
(:func:`~smcid.smc_design.design._scara_design.scara_plant_description`, what ``smcid plant
scara`` writes), so a design through its plant.json meets the built-in path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._friction import FrictionCurve
from smcid.identify._model import AxisModel, IdentifiedModel
from smcid.identify._twomass import TwoMassFit
from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._envelope import AxisEnvelope, DisturbanceEnvelope
from smcid.smc_design.design._gains import AxisGains, GainDesign
from smcid.smc_design.design._resonance import clear_options, clear_slopes, with_resonance
from smcid.smc_design.design._synthesis import S_GAIN_SHARE, DesignOptions, design_gains
from smcid.smc_design.plant._description import PlantAxis, PlantDescription, check_plant_axis_units
from smcid.smc_design.plant._instruments import lag_rho_limit

#: The default slope as a share of Eq. 15's bound B_min/J_max.
DEFAULT_SLOPE_SHARE = 0.5
#: With a quantized measurement the default slope is the velocity observer's bandwidth (rad/s)
#: over this factor: the estimate settles several times faster than the sliding line it serves
#: (docs/quiet_law.md; 5 measured too steep, 8 meets the targets on every tested encoder).
OBSERVER_SLOPE_RATIO = 8.0
#: Rounds of slope and observer before the encoder slope must have settled.
MAX_SLOPE_PASSES = 6
#: Relative change of the encoder slope between rounds at which it has settled.
SLOPE_TOLERANCE = 1e-3
#: Desired velocity / acceleration factors of the corner series (times qd_max, qdd_max).
_CORNERS = np.array([(v, a) for v in (0.0, 1.0, -1.0) for a in (0.0, 1.0, -1.0)])


@dataclass(frozen=True, eq=False)
class PlantDesign:
    """A gain design for a described plant, with the envelopes and the plant axes designed.

    ``plant`` holds the designed axes only, in hierarchy order; ``warnings`` repeats the
    design's (axes of the model the plant does not name come first).

    Attributes
    ----------
    design : GainDesign
        The gains of the designed axes.
    envelope : DisturbanceEnvelope
        The envelope they were designed over.
    plant : PlantDescription
        The designed axes of the plant.
    """

    design: GainDesign
    envelope: DisturbanceEnvelope
    plant: PlantDescription

    @property
    def warnings(self) -> tuple[str, ...]:
        """The design's warnings."""
        return self.design.warnings


def friction_range(curve: FrictionCurve, B: float, v_max: float) -> tuple[float, float]:
    """Smallest and largest friction force beyond the model's viscous ``B·v`` and its constant
    offset over velocities in ``[-v_max, v_max]``, rest with its whole holding range included
    (force units; the offset is a load, which the plant's F range states)."""
    v = np.linspace(-v_max, v_max, 401)
    if curve.vs is not None:  # resolve the Stribeck dip however wide the range
        fine = curve.vs * np.geomspace(1e-3, 10.0, 201)
        v = np.concatenate([v, fine[fine <= v_max], -fine[fine <= v_max]])
    v = v[v != 0.0]
    values = np.concatenate([curve.force(v) - B * v, np.asarray(curve.holding_range())])
    values = values - curve.offset
    return float(values.min()), float(values.max())


def load_range(f_range: tuple[float, float], friction: tuple[float, float]) -> tuple[float, float]:
    """The part of an F range that is not friction: ``[F_min - f_lo, F_max - f_hi]``, or its
    middle alone when the range is narrower than the friction (force units)."""
    low, high = f_range[0] - friction[0], f_range[1] - friction[1]
    if low > high:
        low = high = 0.5 * (low + high)
    return low, high


def plant_envelope(axis: PlantAxis, friction: tuple[float, float] | None = None) -> AxisEnvelope:
    """The :class:`AxisEnvelope` of one described axis (module notes; units of the plant); an F
    range narrower than ``friction`` (:func:`friction_range`) is widened to hold it.

    Parameters
    ----------
    axis : PlantAxis
        One described axis: F bounds (units of k·u), rate limits ``qd_max`` (rad/s, m/s) and
        ``qdd_max`` (rad/s², m/s²), ``F_rest``, ``dF_dq_max`` and the J range.
    friction : (float, float), optional
        Smallest and largest friction force of the axis' model (:func:`friction_range`), force
        units; an F range narrower than it is widened to hold it.

    Returns
    -------
    AxisEnvelope
        The envelope from the axis' F bounds at the corners of its velocity and acceleration
        limits.
    """
    dqd = axis.qd_max * _CORNERS[:, 0]
    ddqd = axis.qdd_max * _CORNERS[:, 1]
    f_min, f_max = axis.F_min, axis.F_max
    if friction is not None:
        low, high = load_range((f_min, f_max), friction)
        f_min, f_max = min(f_min, low + friction[0]), max(f_max, high + friction[1])
    return AxisEnvelope.from_bounds(
        axis.name,
        f_min,
        f_max,
        dqd=dqd,
        ddqd=ddqd,
        F_rest=axis.F_rest,
        dF_de_max=axis.dF_dq_max,
        J_true_range=axis.J_range,
    )


def design_for_plant(
    model: IdentifiedModel,
    plant: PlantDescription,
    *,
    axes: Sequence[str] | None = None,
    slopes: float | Sequence[float] | None = None,
    margin: float = 0.1,
    sigma: float = 3.0,
    ts_s: float = 1e-3,
    s_gain: float | str | None = None,
    source: str = "plant.json",
) -> PlantDesign:
    """Design every model axis the plant names (or the ``axes`` chosen), in the plant's order.

    Parameters
    ----------
    model : IdentifiedModel
        Identified J, B, k (and standard errors) per axis, matched to the plant by name.
    plant : PlantDescription
        The plant's limits (forces in the model's force units).
    axes : sequence of str, optional
        Design only these axes (each in the plant and the model).
    slopes : float or sequence of float, optional
        Switching-line slope c, 1/s: one for all axes or one per designed axis (default: see
        the module notes).
    margin : float
        Required relative margin of every inequality.
    sigma : float
        Half-width of the J/B box in standard errors.
    ts_s : float
        Controller sampling period, s.
    s_gain : float or "auto", optional
        K of the term in s (V per rad/s or m/s), or "auto" (docs/method.md §8.10). None (the
        default): "auto" on an axis whose default slope its encoder sets, 0 elsewhere; a value
        given keeps an encoder axis' default slope at half of B_min/J_max, with a warning.
    source : str
        The plant's file name for messages.

    Returns
    -------
    PlantDesign
        The gains (``design``), the envelope they were designed over and the plant axes
        designed, in the plant's order.

    Raises
    ------
    DataError
        An axis missing from the model or the plant, units that disagree, bad options.
    DesignInfeasibleError
        An inequality cannot hold, or a slope is too steep for a flexible axis' resonance.

    Examples
    --------
    A linear axis of 5.5 kg and 60 N·s/m (±3σ: 5.2..5.8 kg, 57..63 N·s/m), 20 N/V, on the
    plant of docs/commands.md; the default slope is half of B_min/J_max, J_max the plant's
    J range widened by the box's half-width: 0.5 · 57 / (7.0 + 0.3) ≈ 3.904 1/s.

    >>> import json, pathlib, tempfile
    >>> from smcid.identify import load_model
    >>> from smcid.smc_design import design_for_plant, plant_from_dict
    >>> axis = {"name": "slide", "method": "reference", "k": 20.0, "J": 5.5, "J_stderr": 0.1,
    ...         "B": 60.0, "B_stderr": 1.0, "Fc": 3.0, "Fc_stderr": None, "offset": 0.0,
    ...         "offset_stderr": None, "delay_s": 0.0, "fit_percent": None, "fs_hz": 1000.0,
    ...         "n_samples": 0, "units": {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"},
    ...         "warnings": []}
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "model.json"
    >>> _ = path.write_text(json.dumps({"schema": "smcid.model/1", "axes": [axis]}))
    >>> plant = plant_from_dict({"schema": "smcid.plant/1", "axes": [
    ...     {"name": "slide", "linear": True, "F_min": -9.0, "F_max": 9.0, "qd_max": 0.4,
    ...      "qdd_max": 2.0, "u_max": 10.0, "range": [0.0, 0.5], "force_unit": "N",
    ...      "J_range": [4.0, 7.0]}]})
    >>> result = design_for_plant(load_model(path), plant)
    >>> gains = result.design.axes[0]
    >>> gains.name, round(gains.c, 3), result.design.warnings
    ('slide', 3.904, ())
    >>> all(r.margin >= result.design.margin for r in gains.inequalities() if r.margin is not None)
    True
    """
    pairs, warnings = _matched_axes(model, plant, axes, source)
    warnings.extend(filter(None, (_load_range_warning(m, p, sigma, source) for m, p in pairs)))
    curves = [m.friction_curve() for m, _ in pairs]
    frictions = [friction_range(c, m.B, p.qd_max) for c, (m, p) in zip(curves, pairs, strict=True)]
    warnings.extend(
        filter(
            None,
            (_friction_warning(p, f, source) for (_, p), f in zip(pairs, frictions, strict=True)),
        )
    )
    envelopes = tuple(plant_envelope(p, f) for (_, p), f in zip(pairs, frictions, strict=True))
    designed = IdentifiedModel(tuple(m for m, _ in pairs))
    slopes_given = slopes is not None
    slopes, sized, axis_s_gains = _slope_plan(pairs, slopes, s_gain, sigma, warnings)
    options = [
        _options(p, margin, sigma, ts_s, g, min(c.Fc_pos, c.Fc_neg))
        for (_, p), c, g in zip(pairs, curves, axis_s_gains, strict=True)
    ]
    envelope = DisturbanceEnvelope(
        axes=envelopes,
        t_s=np.empty(0),
        payloads_kg=(),
        trajectory_name=source,
        sigma=float(sigma),
        error_allowance=0.0,
    )
    flexible = [m.flexible for m, _ in pairs]
    design = _designed(
        designed, envelope, slopes, options, flexible, axis_s_gains, sized, given=slopes_given
    )
    recorded = tuple(
        replace(
            axis,
            position_unit=p.length_unit,
            friction=curve,
            measurement=p.measurement,
            actuator=p.actuator,
        )
        for axis, (_, p), curve in zip(design.axes, pairs, curves, strict=True)
    )
    design = replace(design, axes=recorded, warnings=(*warnings, *design.warnings))
    return PlantDesign(design, envelope, PlantDescription(tuple(p for _, p in pairs)))


def _slope_plan(
    pairs: Sequence[tuple[AxisModel, PlantAxis]],
    slopes: float | Sequence[float] | None,
    s_gain: float | str | None,
    sigma: float,
    warnings: list[str],
) -> tuple[float | Sequence[float], list[bool], list[float | str]]:
    """The slopes to start from (the defaults when none are given), which axes take their
    slope from their encoder (module notes) and each axis' term in s; a warning appended for
    an encoder axis a given term in s keeps at the half-B/J default."""
    sized = [slopes is None and p.measurement.encoder_step > 0 for _, p in pairs]
    fixed_k = s_gain is not None and s_gain != "auto"
    if slopes is None:
        slopes = [default_slope(m, p, sigma) for m, p in pairs]
        warnings.extend(
            _fixed_s_gain_warning(p, c, s_gain)
            for (_, p), c, quantized in zip(pairs, slopes, sized, strict=True)
            if quantized and fixed_k
        )
    sized = [q and not fixed_k for q in sized]
    given = 0.0 if s_gain is None else s_gain
    s_gains: list[float | str] = ["auto" if q else given for q in sized]
    return slopes, sized, s_gains


def _designed(
    model: IdentifiedModel,
    envelope: DisturbanceEnvelope,
    slopes: Sequence[float] | float,
    options: Sequence[DesignOptions],
    flexible: Sequence[TwoMassFit | None],
    s_gains: Sequence[float | str],
    sized: Sequence[bool],
    *,
    given: bool,
) -> GainDesign:
    """The gains at ``slopes``; a flexible axis' loop kept clear of its resonance (a
    ``given`` slope too steep for it refused), then each ``sized`` axis' slope from its
    encoder (:func:`_with_encoder_slopes`), the resonance's margin recorded."""
    design = design_gains(model, envelope, slopes=slopes, options=list(options))
    tops: list[float] = [math.inf] * len(options)
    if any(f is not None for f in flexible):
        tops = clear_slopes(
            design, flexible, options, s_gains, given=given, s_gain_share=S_GAIN_SHARE
        )
        slopes = [min(a.c, top) for a, top in zip(design.axes, tops, strict=True)]
        clear = clear_options(design.axes, slopes, options, flexible)
        design = design_gains(model, envelope, slopes=slopes, options=clear)
    if any(sized):
        design = _with_encoder_slopes(design, model, envelope, options, sized, flexible, tops)
    return with_resonance(design, flexible, options)


def _options(
    axis: PlantAxis,
    margin: float,
    sigma: float,
    ts_s: float,
    s_gain: float | str,
    friction: float,
) -> DesignOptions:
    """The design settings of one described axis: its drive limit, its encoder step (read
    through a velocity observer, whose count rule takes the Coulomb level ``friction``), and
    the layer's share of the dead-beat gain within what the sensor's and drive's lag allow."""
    lag = axis.measurement.lag_samples(ts_s) + axis.actuator.lag_samples(ts_s)
    rho = DesignOptions().layer_rho
    return DesignOptions(
        margin=margin,
        sigma=sigma,
        ts_s=ts_s,
        u_limit_v=axis.u_max,
        s_gain=s_gain,
        measurement_step=axis.measurement.encoder_step,
        velocity_observer=True,
        holding_friction=max(float(friction), 0.0),
        layer_rho=rho * lag_rho_limit(lag),
    )


def _friction_warning(axis: PlantAxis, friction: tuple[float, float], source: str) -> str | None:
    """A warning when the described F range does not hold the identified friction."""
    if axis.F_max - axis.F_min >= friction[1] - friction[0]:
        return None
    return (
        f"axis {axis.name!r}: {source}'s F range [{axis.F_min:.6g}, {axis.F_max:.6g}] is "
        f"narrower than the identified friction [{friction[0]:.6g}, {friction[1]:.6g}] "
        f"(stiction at rest, |q'| up to qd_max) it must hold; the design widens it: check "
        f"F_min/F_max"
    )


def _load_range_warning(
    axis: AxisModel, plant_axis: PlantAxis, sigma: float, source: str
) -> str | None:
    """A warning when the identified J (± sigma standard errors) misses the plant's J range.

    The design covers the hull of both, so it is not unsafe; but an axis identified at a load
    outside the range the user gave means either range or identification is not what the
    user thinks (a J range in other units, the wrong payload mounted during the test).
    """
    if plant_axis.J_range is None:
        return None
    lo, hi = plant_axis.J_range
    # The interval the design's box takes: with the identification's model error, if any.
    spread = sigma * (axis.total_stderr("J") or 0.0)
    if axis.J + spread >= lo and axis.J - spread <= hi:
        return None
    return (
        f"axis {axis.name!r}: the identified J={axis.J:.6g} (± {sigma:g} standard errors: "
        f"± {spread:.3g}) lies outside {source}'s J_range [{lo:.6g}, {hi:.6g}]; the design "
        f"covers both, but check the range (in the model's units, {axis.units.get('J', '?')}) "
        f"and the load the axis was identified at"
    )


def encoder_slope(gains: AxisGains, floor: float, margin: float) -> float:
    """The default slope of an axis read by a quantized encoder, from its design at some slope,
    1/s.

    ``ω/OBSERVER_SLOPE_RATIO`` (ω the velocity observer's bandwidth, rad/s) bounded below by
    ``floor`` (the half-B/J slope) and above by ``DEFAULT_SLOPE_SHARE`` of the largest slope the
    term in s can serve (``c < (B_min + k·K_max)/J_max`` with ``K_max = S_GAIN_SHARE·rho·G0``,
    docs/method.md §8.10). The reason (docs/quiet_law.md): near rest the axis creeps along the
    sliding line ``ė = -c·e``, crossing a count every ``δ/(c·|e|)`` seconds; a line as slow as
    half of ``B/J`` is still creeping through the hold, which the reading turns into sign
    changes. The steepest line the estimate can serve ends the creep soonest; the estimate
    must stay several times faster than the line it feeds.

    Parameters
    ----------
    gains : AxisGains
        The axis designed with a quantized measurement (it has a ``velocity_observer``).
    floor : float
        The smallest slope, 1/s.
    margin : float
        The design's relative margin.

    Returns
    -------
    float
        The slope, 1/s.
    """
    observer = gains.velocity_observer
    if observer is None:
        return floor
    (b_min, _), (j_min, j_max) = gains.B_range, gains.J_design_range
    rho = gains.boundary_layer.rho if gains.boundary_layer is not None else 0.8
    g0 = sampled.deadbeat_gain(gains.k, j_min, gains.B_range, gains.ts_s)
    k_max = S_GAIN_SHARE * rho * g0
    ceiling = DEFAULT_SLOPE_SHARE * (1.0 - margin) * (b_min + gains.k * k_max) / j_max
    omega = 2.0 * np.pi * observer.bandwidth_hz
    return float(max(floor, min(omega / OBSERVER_SLOPE_RATIO, ceiling)))


def _with_encoder_slopes(
    design: GainDesign,
    model: IdentifiedModel,
    envelope: DisturbanceEnvelope,
    options: Sequence[DesignOptions],
    sized: Sequence[bool],
    flexible: Sequence[TwoMassFit | None],
    tops: Sequence[float],
) -> GainDesign:
    """The design again with each ``sized`` axis' slope from its encoder
    (:func:`encoder_slope`, at most ``tops``: the resonance's), slope and observer in turn
    until the slopes settle; a flexible axis' layer kept clear of its resonance at each slope."""
    floors = [a.c for a in design.axes]

    def next_slopes(d: GainDesign) -> list[float]:
        return [
            min(encoder_slope(a, f, o.margin), top) if q else a.c
            for a, f, o, q, top in zip(d.axes, floors, options, sized, tops, strict=True)
        ]

    def run(slopes: list[float]) -> GainDesign:
        clear = clear_options(design.axes, slopes, options, flexible)
        return design_gains(model, envelope, slopes=slopes, options=clear)

    slopes = next_slopes(design)
    for _ in range(MAX_SLOPE_PASSES):
        design = run(slopes)
        settled = next_slopes(design)
        # Exact on a rigid axis (the bandwidth's grid); a flexible axis' layer share follows
        # its slope continuously, so its slope settles geometrically.
        pairs = zip(settled, slopes, strict=True)
        if all(math.isclose(a, b, rel_tol=SLOPE_TOLERANCE) for a, b in pairs):
            return design
        slopes = settled
    # A bandwidth alternating between two grid points: the smaller slope of the two.
    return run([min(a.c, s) for a, s in zip(design.axes, slopes, strict=True)])


def _fixed_s_gain_warning(axis: PlantAxis, c: float, s_gain: float | str) -> str:
    """A warning when a given term in s keeps an encoder axis at the half-B/J default slope."""
    return (
        f"axis {axis.name!r}: with s_gain={s_gain} given, the default slope stays at half of "
        f"B_min/J_max (c={c:.4g} 1/s); with its encoder (step {axis.measurement.encoder_step:g}) "
        f"the axis may creep count by count at rest (docs/quiet_law.md): leave --s-gain at its "
        f"default or give --slope"
    )


def default_slope(axis: AxisModel, plant_axis: PlantAxis, sigma: float) -> float:
    """``DEFAULT_SLOPE_SHARE · B_min / J_max`` over the ±sigma box and the plant's J range, 1/s.

    The box is the design's: the total standard errors (the statistical ones and the
    identification's model error, :meth:`~smcid.identify._model.AxisModel.total_stderr`)."""
    j_err = sigma * (axis.total_stderr("J") or 0.0)
    b_err = sigma * (axis.total_stderr("B") or 0.0)
    j_max = axis.J + j_err
    if plant_axis.J_range is not None:
        j_max = max(j_max, plant_axis.J_range[1] + j_err)
    b_min = axis.B - b_err
    if not (b_min > 0 and j_max > 0):
        raise DataError(
            f"{axis.name}: B={axis.B:.6g} ± {sigma:g}·B_stderr reaches B <= 0; the identification "
            "is too uncertain to choose a slope (give --slope)"
        )
    return DEFAULT_SLOPE_SHARE * b_min / j_max


def _matched_axes(
    model: IdentifiedModel, plant: PlantDescription, axes: Sequence[str] | None, source: str
) -> tuple[list[tuple[AxisModel, PlantAxis]], list[str]]:
    """(model axis, plant axis) pairs in plant order, and warnings for model axes left out."""
    if axes is not None:
        chosen = [str(a) for a in axes]
        if not chosen or len(set(chosen)) != len(chosen):
            raise DataError(f"axes={','.join(chosen)} must list one or more axes, each once")
        for name in chosen:
            if name not in plant.names:
                raise DataError(
                    f"{source}: axis {name!r} is missing (plant axes: {', '.join(plant.names)})"
                )
            if name not in model.names:
                raise DataError(
                    f"the model has no axis {name!r} (model axes: {', '.join(model.names)})"
                )
        names = [n for n in plant.names if n in chosen]
    else:
        names = [n for n in plant.names if n in model.names]
        if not names:
            raise DataError(
                f"{source} names none of the model's axes (model: {', '.join(model.names)}; "
                f"plant: {', '.join(plant.names)})"
            )
    warnings = [
        f"model axis {name!r} is not designed: {source} does not describe it"
        for name in model.names
        if name not in plant.names
    ]
    pairs = []
    for name in names:
        axis = plant.axis(name)
        check_plant_axis_units(axis, model.axis(name).units, where=f"{source}: axis {name!r}")
        pairs.append((model.axis(name), axis))
    return pairs, warnings
