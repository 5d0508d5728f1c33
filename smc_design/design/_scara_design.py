"""The gain design on the built-in SCARA robot: what ``smcid design`` runs.

The identified model's axes are matched to the plant's by name, the disturbance envelope is
computed along one or several moves over a payload range, and every axis is designed with the
robot's voltage limit as its actuator limit. A design of some axes (the paper's experiment
drives axes 1 and 2 only) holds the others at each move's start: their reference is at rest,
and the envelope of the designed axes holds what the held ones exert on them. Coulomb friction
is then taken with either sign wherever the closed loop may reverse the velocity
(docs/method.md §8.5): that speed depends on the band the design leaves, so envelope and design
are repeated until the speed the envelope was widened for covers the one the design needs.

:func:`scara_plant_description` writes the robot as a plant description (``smcid plant
scara``), so a design through its plant.json meets this path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from smcid._common.errors import DataError, DesignInfeasibleError
from smcid.identify._model import AxisModel, IdentifiedModel, parameter_units
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design._envelope import (
    DisturbanceEnvelope,
    disturbance_envelope,
    with_friction_reversal,
)
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.design._options import DesignOptions
from smcid.smc_design.design._resonance import clear_options, clear_slopes, with_resonance
from smcid.smc_design.design._synthesis import S_GAIN_SHARE, design_gains
from smcid.smc_design.plant._description import PlantAxis, PlantDescription
from smcid.smc_design.plant._params import AXIS_NAMES, ScaraParams, load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import encoder_quantization
from smcid.smc_design.plant._trajectory import hold_axes, load_trajectory

#: The paper's Table 2 switching-line slopes (1/s), axes 1-4.
PAPER_SLOPES = (15.0, 15.0, 12.0, 20.0)
#: Largest ``rate_headroom``: a move 1000 times faster than the design move (10^6 times the
#: acceleration) is beyond any drive; above it the rates overflow before they mean anything.
MAX_RATE_HEADROOM = 1000.0
#: Largest ``encoder_counts`` per motor revolution (32-bit, the finest encoders made).
MAX_ENCODER_COUNTS = 2**32
#: Rounds of envelope and design before the friction-reversal speed must have settled.
MAX_REVERSAL_PASSES = 6


@dataclass(frozen=True, eq=False)
class ScaraDesign:
    """A gain design on the built-in SCARA plant with the envelope it was made from.

    Attributes
    ----------
    design : GainDesign
        The gains of the designed axes.
    envelope : DisturbanceEnvelope
        The envelope they were designed over.
    """

    design: GainDesign
    envelope: DisturbanceEnvelope


def design_for_scara(
    model: IdentifiedModel,
    *,
    trajectory: str | Sequence[str] = "paper-sim",
    slopes: float | Sequence[float] | None = None,
    payload_max_kg: float = 8.0,
    margin: float = 0.1,
    params: ScaraParams | None = None,
    axes: Sequence[str] | None = None,
    s_gain: float | str | None = 0.0,
    rate_headroom: float = 1.0,
    rate_limits: Sequence[tuple[float, float]] | None = None,
    encoder_counts: int | None = None,
) -> ScaraDesign:
    """Envelope + gains for the SCARA plant, on every axis or on some with the others held.

    Parameters
    ----------
    model : IdentifiedModel
        Identified axes of the SCARA. Axes named ``axis1`` .. ``axis4`` (the plant's names)
        are matched by name, in any order; a model of four other names is taken in file order,
        with a warning in the design. A model of fewer axes, all named like the plant's, designs
        those axes with the others held.
    trajectory : str or sequence of str
        ``"paper-sim"``, ``"paper-exp"`` or a trajectory CSV path; several are covered
        together.
    slopes : float or sequence of float, optional
        Switching-line slopes, 1/s: one for all, or one per designed axis (default: the paper's
        Table 2 value of each designed axis).
    payload_max_kg : float
        Payload range is [0, payload_max_kg], kg.
    margin : float
        Required relative margin of every inequality.
    params : ScaraParams, optional
        Robot parameters (default: the project's parameter file); its voltage limit is the
        actuator limit of the design.
    axes : sequence of str, optional
        The axes to design (the paper's experiment: ``("axis1", "axis2")``); the others are
        held at each move's start and left out of the design. Default: the model's axes.
    s_gain : float or "auto" or None
        K of the term in s (V per rad/s), or "auto" (docs/method.md §8.10); None is 0.
    rate_headroom : float
        The sampled band and the layer cover the moves run up to this many times faster
        (speed × h, acceleration × h²), in [1, MAX_RATE_HEADROOM].
    rate_limits : sequence of (float, float), optional
        Per designed axis (``|dq_d|`` max, ``|ddq_d|`` max) in rad/s, rad/s² (m/s, m/s²) the band
        must also cover, e.g. the drive's limits.
    encoder_counts : int, optional
        Counts per motor revolution of the position encoders the law will read (velocity by
        differencing); the law then ignores the count flicker near rest (docs/method.md
        §9.13), in [1, MAX_ENCODER_COUNTS]. None: an ideal measurement.

    Returns
    -------
    ScaraDesign
        The gains of the designed axes (``design``) and the disturbance envelope they were
        designed over.

    Raises
    ------
    DataError
        A bad payload, margin, trajectory, rate setting, model or axis selection (names the
        value).
    DesignInfeasibleError
        An inequality cannot hold on some axis, or a given slope puts the loop of an axis with
        a flexible model above half of its anti-resonance (docs/quiet_law.md).
    """
    params = load_scara_params() if params is None else params
    s_gain = 0.0 if s_gain is None else s_gain
    if not np.isfinite(payload_max_kg) or payload_max_kg < 0:
        raise DataError(f"payload_max_kg={payload_max_kg} must be a finite number >= 0")
    if not (math.isfinite(rate_headroom) and 1.0 <= rate_headroom <= MAX_RATE_HEADROOM):
        raise DataError(f"rate_headroom={rate_headroom} must be in [1, {MAX_RATE_HEADROOM:g}]")
    if encoder_counts is not None and not 1 <= encoder_counts <= MAX_ENCODER_COUNTS:
        raise DataError(f"encoder_counts={encoder_counts} must be in [1, {MAX_ENCODER_COUNTS}]")
    model, order_warnings = _in_plant_order(model)
    names = (trajectory,) if isinstance(trajectory, str) else tuple(trajectory)
    moves = [load_trajectory(name, params) for name in names]
    loaded = [move.name for move in moves]
    repeated = sorted({n for n in loaded if loaded.count(n) > 1})
    if repeated:
        raise DataError(f"trajectory {repeated[0]!r} is given twice; give each move once")
    full = _with_reference_axes(model, params, moves[0].start)
    active = _designed_axes(model, full, axes)
    index = [full.names.index(name) for name in active]
    held = [i for i in range(len(full.names)) if i not in index]
    moves = [hold_axes(move, held) for move in moves]
    base = disturbance_envelope(params, full, moves, payload_range_kg=(0.0, payload_max_kg))
    base = _restricted(base, active)
    designed = replace(model, axes=tuple(full.axis(name) for name in active))
    slopes_given = slopes is not None
    if slopes is None:
        slopes = [PAPER_SLOPES[i] for i in index]
    options = _axis_options(params, base, index, margin, s_gain, rate_headroom, rate_limits)
    if encoder_counts is not None:
        steps = encoder_quantization(ScaraModel(params), int(encoder_counts))
        options = [
            replace(o, measurement_step=float(steps[i]))
            for o, i in zip(options, index, strict=True)
        ]
    design, envelope = _with_reversal(params, designed, index, base, slopes, options)
    flexible = [a.flexible for a in designed.axes]
    if any(f is not None for f in flexible):
        # A flexible axis' loop stays below half of its anti-resonance (docs/quiet_law.md).
        s_gains = [o.s_gain for o in options]
        tops = clear_slopes(
            design, flexible, options, s_gains, given=slopes_given, s_gain_share=S_GAIN_SHARE
        )
        slopes = [min(a.c, top) for a, top in zip(design.axes, tops, strict=True)]
        clear = clear_options(design.axes, slopes, options, flexible)
        design, envelope = _with_reversal(params, designed, index, base, slopes, clear)
    design = with_resonance(design, flexible, options)
    if order_warnings:
        design = replace(design, warnings=(*order_warnings, *design.warnings))
    return ScaraDesign(design=design, envelope=envelope)


def _axis_options(
    params: ScaraParams,
    envelope: DisturbanceEnvelope,
    index: Sequence[int],
    margin: float,
    s_gain: float | str,
    headroom: float,
    rate_limits: Sequence[tuple[float, float]] | None,
) -> list[DesignOptions]:
    """One DesignOptions per designed axis (robot axis ``index``): the voltage limit, the term
    in s and the rates to cover."""
    n = len(envelope.axes)
    limits = [(0.0, 0.0)] * n if rate_limits is None else [tuple(r) for r in rate_limits]
    if len(limits) != n or any(len(r) != 2 for r in limits):
        raise DataError(f"rate_limits={rate_limits} must hold one (qd_max, qdd_max) per axis ({n})")
    options = []
    u_limits = [params.voltage_limit_v[i] for i in index]
    for ax, u_limit, (qd_limit, qdd_limit) in zip(envelope.axes, u_limits, limits, strict=True):
        qd_max = max(headroom * float(np.max(np.abs(ax.dqd))), float(qd_limit))
        qdd_max = max(headroom**2 * float(np.max(np.abs(ax.ddqd))), float(qdd_limit))
        options.append(
            DesignOptions(
                margin=margin,
                u_limit_v=float(u_limit),
                s_gain=s_gain,
                qd_max=qd_max,
                qdd_max=qdd_max,
            )
        )
    return options


def _with_reversal(
    params: ScaraParams,
    model: IdentifiedModel,
    index: Sequence[int],
    base: DisturbanceEnvelope,
    slopes: float | Sequence[float],
    options: list[DesignOptions],
) -> tuple[GainDesign, DisturbanceEnvelope]:
    """Design, widen for friction reversal at the design's speed, repeat until it settles.

    The reversal speed of an axis is what the closed loop may add to dq_d: the band the law
    claims plus ``c·e_max`` (the hierarchy threshold), rad/s (m/s). ``model`` holds the designed
    axes, robot axes ``index``.
    """
    k_true = ScaraModel(params).input_gain
    coulomb = [
        float(params.coulomb_friction[i]) * ax.k / float(k_true[i])
        for i, ax in zip(index, model.axes, strict=True)
    ]
    veps = [float(params.coulomb_smoothing_velocity[i]) for i in index]
    speeds = np.zeros(len(base.axes))
    envelope = base
    for _ in range(MAX_REVERSAL_PASSES):
        design = design_gains(model, envelope, slopes=slopes, options=options)
        needed = np.array([a.existence_band + a.eps for a in design.axes])
        if np.all(needed <= speeds):
            return design, envelope
        speeds = np.maximum(speeds, needed)
        envelope = with_friction_reversal(
            base, coulomb=coulomb, smoothing_velocity=veps, reversal_speed=speeds
        )
    raise DesignInfeasibleError(
        f"the friction-reversal speed did not settle in {MAX_REVERSAL_PASSES} rounds of "
        f"envelope and design (last {', '.join(f'{v:.4g}' for v in speeds)})"
    )


def _in_plant_order(model: IdentifiedModel) -> tuple[IdentifiedModel, list[str]]:
    """The model's axes in plant order: by name when they carry the plant's axis names.

    Four axes of other names are taken as the plant's in file order, with a warning.
    """
    names = list(model.names)
    if all(name in AXIS_NAMES for name in names):
        return replace(model, axes=tuple(model.axis(n) for n in AXIS_NAMES if n in names)), []
    if len(names) != len(AXIS_NAMES):
        raise DataError(
            f"model axes {', '.join(names)} are not the built-in robot's axes "
            f"({', '.join(AXIS_NAMES)}); name them so, or describe your own machine with "
            "--plant plant.json"
        )
    return model, [
        f"model axes {', '.join(names)} are not named {', '.join(AXIS_NAMES)}: they are "
        f"taken as the plant's axes in file order"
    ]


def _with_reference_axes(
    model: IdentifiedModel, params: ScaraParams, pose: np.ndarray
) -> IdentifiedModel:
    """All four robot axes in plant order: the model's, and the robot's own values at ``pose``
    for every axis the model lacks.

    The envelope is computed on the whole robot; a held axis' own row of it is not designed,
    so its values only have to be sane.
    """
    if len(model.axes) == len(AXIS_NAMES):
        return model
    axes = []
    for index, truth in enumerate(ScaraModel(params).axis_models(pose)):
        if truth.name in model.names:
            axes.append(model.axis(truth.name))
            continue
        axes.append(
            AxisModel(
                name=truth.name,
                method="reference",
                k=truth.k,
                parameters=ParameterEstimate(J=truth.J, B=truth.B, J_stderr=0.0, B_stderr=0.0),
                delay_s=0.0,
                fit_percent=None,
                fs_hz=1000.0,
                n_samples=0,
                units=parameter_units(linear=index == 2, input_unit="V", physical=True),
                input_unit="V",
            )
        )
    return IdentifiedModel(tuple(axes))


def _designed_axes(
    model: IdentifiedModel, full: IdentifiedModel, axes: Sequence[str] | None
) -> tuple[str, ...]:
    """The axes to design, in plant order: ``axes`` (each in the model) or the model's."""
    if axes is None:
        return model.names
    chosen = [str(a) for a in axes]
    if not chosen or len(set(chosen)) != len(chosen):
        raise DataError(f"axes={','.join(chosen)} must list one or more axes, each once")
    for name in chosen:
        if name not in model.names:
            raise DataError(f"axes: {name!r} is not in the model ({', '.join(model.names)})")
    return tuple(n for n in full.names if n in chosen)


def _restricted(envelope: DisturbanceEnvelope, names: Sequence[str]) -> DisturbanceEnvelope:
    """The envelope of the axes ``names`` alone, their coupling rows cut to those axes."""
    index = [envelope.names.index(n) for n in names]

    def cut(axis: Any) -> Any:
        row = axis.input_coupling
        return replace(axis, input_coupling=None if row is None else tuple(row[i] for i in index))

    return replace(envelope, axes=tuple(cut(envelope.axis(n)) for n in names))


def scara_plant_description(
    model: IdentifiedModel,
    *,
    trajectory: str = "paper-sim",
    payload_max_kg: float = 8.0,
    params: ScaraParams | None = None,
) -> PlantDescription:
    """The built-in robot as a plant description, from its disturbance envelope.

    Per axis, the envelope of :func:`design_for_scara` along
    ``trajectory`` over the payloads [0, ``payload_max_kg``] kg gives ``F_min``, ``F_max``, the
    at-rest part, the inertia range and dF/dq; the trajectory's largest ``|dq_d|``, ``|ddq_d|`` give
    ``qd_max``, ``qdd_max``; the voltage limit ``u_max``, the joint range ``range``; the model's
    Fc unit ``force_unit``.

    Parameters
    ----------
    model : IdentifiedModel
        Four axes of the robot (the envelope is in its force units and widened by its J/B
        uncertainty, so a design with this model through the description meets the built-in
        path).
    trajectory, payload_max_kg, params
        As :func:`design_for_scara`.

    Returns
    -------
    PlantDescription
        The four axes of the robot, in hierarchy order.
    """
    params = load_scara_params() if params is None else params
    if len(model.axes) != len(AXIS_NAMES):
        raise DataError(
            f"the model has {len(model.axes)} axes; describing the robot needs all "
            f"{len(AXIS_NAMES)} ({', '.join(AXIS_NAMES)})"
        )
    result = design_for_scara(
        model, trajectory=trajectory, payload_max_kg=payload_max_kg, params=params
    )
    axes = []
    for index, env in enumerate(result.envelope.axes):
        axes.append(
            PlantAxis(
                name=env.name,
                linear=index == AXIS_NAMES.index("axis3"),
                F_min=env.F_min,
                F_max=env.F_max,
                qd_max=float(np.max(np.abs(env.dqd))),
                qdd_max=float(np.max(np.abs(env.ddqd))),
                u_max=float(params.voltage_limit_v[index]),
                range=(float(params.joint_range[index][0]), float(params.joint_range[index][1])),
                force_unit=model.axis(env.name).units.get("Fc") or None,
                F_rest=(env.F_rest_min, env.F_rest_max),
                J_range=env.J_true_range,
                dF_dq_max=env.dF_de_max,
            )
        )
    return PlantDescription(tuple(axes))
