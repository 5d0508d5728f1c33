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

Without a slope, each axis gets ``c = DEFAULT_SLOPE_SHARE · B_min/J_max`` over its design box,
half of Eq. 15's bound ``c < B/J`` (docs/method.md §8.3).

The built-in robot can be described the same way (:func:`scara_plant_description`, what
``smcid plant scara`` writes), so a design through its plant.json meets the built-in path.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._model import AxisModel, IdentifiedModel
from smcid.smc_design.design._envelope import AxisEnvelope, DisturbanceEnvelope
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.design._scara_design import design_for_scara
from smcid.smc_design.design._synthesis import DesignOptions, design_gains
from smcid.smc_design.plant._description import PlantAxis, PlantDescription, check_plant_axis_units
from smcid.smc_design.plant._params import AXIS_NAMES, ScaraParams, load_scara_params

#: The default slope as a share of Eq. 15's bound B_min/J_max.
DEFAULT_SLOPE_SHARE = 0.5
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


def plant_envelope(axis: PlantAxis) -> AxisEnvelope:
    """The :class:`AxisEnvelope` of one described axis (module notes; units of the plant).

    Parameters
    ----------
    axis : PlantAxis
        One described axis: F bounds (units of k·u), rate limits ``qd_max`` (rad/s, m/s) and
        ``qdd_max`` (rad/s², m/s²), ``F_rest``, ``dF_dq_max`` and the J range.

    Returns
    -------
    AxisEnvelope
        The envelope from the axis' F bounds at the corners of its velocity and acceleration
        limits.
    """
    dqd = axis.qd_max * _CORNERS[:, 0]
    ddqd = axis.qdd_max * _CORNERS[:, 1]
    return AxisEnvelope.from_bounds(
        axis.name,
        axis.F_min,
        axis.F_max,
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
    s_gain: float | str = 0.0,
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
    s_gain : float or "auto"
        K of the term in s (V per rad/s or m/s), or "auto" (docs/method.md §8.10).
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
        An inequality cannot hold on some axis.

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
    envelopes = tuple(plant_envelope(p) for _, p in pairs)
    designed = IdentifiedModel(tuple(m for m, _ in pairs))
    if slopes is None:
        slopes = [default_slope(m, p, sigma) for m, p in pairs]
    options = [
        DesignOptions(margin=margin, sigma=sigma, ts_s=ts_s, u_limit_v=p.u_max, s_gain=s_gain)
        for _, p in pairs
    ]
    envelope = DisturbanceEnvelope(
        axes=envelopes,
        t_s=np.empty(0),
        payloads_kg=(),
        trajectory_name=source,
        sigma=float(sigma),
        error_allowance=0.0,
    )
    design = design_gains(designed, envelope, slopes=slopes, options=options)
    if warnings:
        design = replace(design, warnings=(*warnings, *design.warnings))
    return PlantDesign(design, envelope, PlantDescription(tuple(p for _, p in pairs)))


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


def default_slope(axis: AxisModel, plant_axis: PlantAxis, sigma: float) -> float:
    """``DEFAULT_SLOPE_SHARE · B_min / J_max`` over the ±sigma box and the plant's J range, 1/s."""
    j_err = sigma * (axis.J_stderr or 0.0)
    b_err = sigma * (axis.B_stderr or 0.0)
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


def scara_plant_description(
    model: IdentifiedModel,
    *,
    trajectory: str = "paper-sim",
    payload_max_kg: float = 8.0,
    params: ScaraParams | None = None,
) -> PlantDescription:
    """The built-in robot as a plant description, from its disturbance envelope.

    Per axis, the envelope of :func:`~smcid.smc_design.design._scara_design.design_for_scara` along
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
        As :func:`~smcid.smc_design.design._scara_design.design_for_scara`.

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
