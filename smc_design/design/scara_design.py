"""The gain design on the built-in SCARA robot: what ``smcid design`` runs.

The identified model's axes are matched to the plant's by name, the disturbance envelope is
computed along one or several moves over a payload range, and every axis is designed with the
robot's voltage limit as its actuator limit. Coulomb friction is then taken with either sign
wherever the closed loop may reverse the velocity (docs/method.md §8.5): that speed depends on
the band the design leaves, so envelope and design are repeated until the speed the envelope
was widened for covers the one the design needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from identify.model import IdentifiedModel
from smc_design.design.envelope import (
    DisturbanceEnvelope,
    disturbance_envelope,
    with_friction_reversal,
)
from smc_design.design.gains import GainDesign
from smc_design.design.options import DesignOptions
from smc_design.design.synthesis import design_gains
from smc_design.plant.params import AXIS_NAMES, ScaraParams, load_scara_params
from smc_design.plant.scara import ScaraModel
from smc_design.plant.simulate import encoder_quantization
from smc_design.plant.trajectory import load_trajectory
from smcid_common.errors import DataError, DesignInfeasibleError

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
    """A gain design on the built-in SCARA plant with the envelope it was made from."""

    design: GainDesign
    envelope: DisturbanceEnvelope


def design_for_scara(
    model: IdentifiedModel,
    *,
    trajectory: str | Sequence[str] = "paper-sim",
    slopes: float | Sequence[float] = PAPER_SLOPES,
    payload_max_kg: float = 8.0,
    margin: float = 0.1,
    params: ScaraParams | None = None,
    s_gain: float | str = 0.0,
    rate_headroom: float = 1.0,
    rate_limits: Sequence[tuple[float, float]] | None = None,
    encoder_counts: int | None = None,
) -> ScaraDesign:
    """Envelope + gains for the SCARA plant.

    Parameters
    ----------
    model : IdentifiedModel
        One identified axis per SCARA axis. Axes named ``axis1`` .. ``axis4`` (the plant's
        names) are matched by name, in any order; other names are taken in file order, with a
        warning in the design.
    trajectory : str or sequence of str
        ``"paper-sim"``, ``"paper-exp"`` or a trajectory CSV path; several are covered
        together.
    slopes : float or sequence of float
        Switching-line slopes, 1/s (default: the paper's Table 2).
    payload_max_kg : float
        Payload range is [0, payload_max_kg], kg.
    margin : float
        Required relative margin of every inequality.
    params : ScaraParams, optional
        Robot parameters (default: the project's parameter file); its voltage limit is the
        actuator limit of the design.
    s_gain : float or "auto"
        K of the term in s (V per rad/s), or "auto" (docs/method.md §8.10).
    rate_headroom : float
        The sampled band and the layer cover the moves run up to this many times faster
        (speed × h, acceleration × h²), in [1, MAX_RATE_HEADROOM].
    rate_limits : sequence of (float, float), optional
        Per axis (|dq_d| max, |ddq_d| max) in rad/s, rad/s² (m/s, m/s²) the band must also
        cover, e.g. the drive's limits.
    encoder_counts : int, optional
        Counts per motor revolution of the position encoders the law will read (velocity by
        differencing); the law then ignores the count flicker near rest (docs/method.md
        §9.13), in [1, MAX_ENCODER_COUNTS]. None: an ideal measurement.

    Raises
    ------
    DataError
        A bad payload, margin, trajectory, rate setting or model (names the value).
    DesignInfeasibleError
        An inequality cannot hold on some axis.
    """
    params = load_scara_params() if params is None else params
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
    base = disturbance_envelope(params, model, moves, payload_range_kg=(0.0, payload_max_kg))
    options = _axis_options(params, base, margin, s_gain, rate_headroom, rate_limits)
    if encoder_counts is not None:
        steps = encoder_quantization(ScaraModel(params), int(encoder_counts))
        options = [
            replace(o, measurement_step=float(v)) for o, v in zip(options, steps, strict=True)
        ]
    design, envelope = _with_reversal(params, model, base, slopes, options)
    if order_warnings:
        design = replace(design, warnings=(*order_warnings, *design.warnings))
    return ScaraDesign(design=design, envelope=envelope)


def _axis_options(
    params: ScaraParams,
    envelope: DisturbanceEnvelope,
    margin: float,
    s_gain: float | str,
    headroom: float,
    rate_limits: Sequence[tuple[float, float]] | None,
) -> list[DesignOptions]:
    """One DesignOptions per axis: the voltage limit, the term in s and the rates to cover."""
    n = len(envelope.axes)
    limits = [(0.0, 0.0)] * n if rate_limits is None else [tuple(r) for r in rate_limits]
    if len(limits) != n or any(len(r) != 2 for r in limits):
        raise DataError(f"rate_limits={rate_limits} must hold one (qd_max, qdd_max) per axis ({n})")
    options = []
    for ax, u_limit, (qd_limit, qdd_limit) in zip(
        envelope.axes, params.voltage_limit_v, limits, strict=True
    ):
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
    base: DisturbanceEnvelope,
    slopes: float | Sequence[float],
    options: list[DesignOptions],
) -> tuple[GainDesign, DisturbanceEnvelope]:
    """Design, widen for friction reversal at the design's speed, repeat until it settles.

    The reversal speed of an axis is what the closed loop may add to dq_d: the band the law
    claims plus ``c·e_max`` (the hierarchy threshold), rad/s (m/s).
    """
    k_true = ScaraModel(params).input_gain
    coulomb = [
        float(fc) * ax.k / float(k)
        for fc, ax, k in zip(params.coulomb_friction, model.axes, k_true, strict=True)
    ]
    veps = [float(v) for v in params.coulomb_smoothing_velocity]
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
    """The model's axes in plant order: by name when they carry the plant's axis names."""
    names = list(model.names)
    if names == list(AXIS_NAMES):
        return model, []
    if sorted(names) == sorted(AXIS_NAMES):
        return replace(model, axes=tuple(model.axis(name) for name in AXIS_NAMES)), []
    return model, [
        f"model axes {', '.join(names)} are not named {', '.join(AXIS_NAMES)}: they are "
        f"taken as the plant's axes in file order"
    ]
