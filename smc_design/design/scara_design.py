"""The gain design on the built-in SCARA robot: what ``smcid design`` runs.

The identified model's axes are matched to the plant's by name, the disturbance envelope is
computed along a trajectory over a payload range, and every axis is designed with the robot's
voltage limit as its actuator limit. A design of some axes (the paper's experiment drives
axes 1 and 2 only) holds the others at the trajectory's start: their reference is at rest,
and the envelope of the designed axes holds what the held ones exert on them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from identify.model import AxisModel, IdentifiedModel, parameter_units
from identify.parameters import ParameterEstimate
from smc_design.design.envelope import DisturbanceEnvelope, disturbance_envelope
from smc_design.design.gains import GainDesign
from smc_design.design.synthesis import DesignOptions, design_gains
from smc_design.plant.params import AXIS_NAMES, ScaraParams, load_scara_params
from smc_design.plant.scara import ScaraModel
from smc_design.plant.trajectory import hold_axes, load_trajectory
from smcid_common.errors import DataError

#: The paper's Table 2 switching-line slopes (1/s), axes 1-4.
PAPER_SLOPES = (15.0, 15.0, 12.0, 20.0)


@dataclass(frozen=True, eq=False)
class ScaraDesign:
    """A gain design on the built-in SCARA plant with the envelope it was made from."""

    design: GainDesign
    envelope: DisturbanceEnvelope


def design_for_scara(
    model: IdentifiedModel,
    *,
    trajectory: str = "paper-sim",
    slopes: float | Sequence[float] | None = None,
    payload_max_kg: float = 8.0,
    margin: float = 0.1,
    params: ScaraParams | None = None,
    axes: Sequence[str] | None = None,
) -> ScaraDesign:
    """Envelope + gains for the SCARA plant, on every axis or on some with the others held.

    Parameters
    ----------
    model : IdentifiedModel
        Identified axes of the SCARA. Axes named ``axis1`` .. ``axis4`` (the plant's names)
        are matched by name, in any order; a model of four other names is taken in file order,
        with a warning in the design. A model of fewer axes, all named like the plant's, designs
        those axes with the others held.
    trajectory : str
        ``"paper-sim"``, ``"paper-exp"`` or a trajectory CSV path.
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
        held at the trajectory's start and left out of the design. Default: the model's axes.

    Raises
    ------
    DataError
        A bad payload, margin, trajectory, model or axis selection (names the value).
    DesignInfeasibleError
        An inequality cannot hold on some axis.
    """
    params = load_scara_params() if params is None else params
    if not np.isfinite(payload_max_kg) or payload_max_kg < 0:
        raise DataError(f"payload_max_kg={payload_max_kg} must be a finite number >= 0")
    options = DesignOptions(margin=margin)
    model, order_warnings = _in_plant_order(model)
    full = _with_reference_axes(model, params, load_trajectory(trajectory, params).start)
    active = _designed_axes(model, full, axes)
    held = [i for i, name in enumerate(full.names) if name not in active]
    traj = hold_axes(load_trajectory(trajectory, params), held)
    envelope = disturbance_envelope(params, full, traj, payload_range_kg=(0.0, payload_max_kg))
    envelope = _restricted(envelope, active)
    designed = replace(model, axes=tuple(full.axis(name) for name in active))
    if slopes is None:
        slopes = [PAPER_SLOPES[full.names.index(name)] for name in active]
    limits = [
        replace(options, u_limit_v=float(params.voltage_limit_v[full.names.index(name)]))
        for name in active
    ]
    design = design_gains(designed, envelope, slopes=slopes, options=limits)
    if order_warnings:
        design = replace(design, warnings=(*order_warnings, *design.warnings))
    return ScaraDesign(design=design, envelope=envelope)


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
