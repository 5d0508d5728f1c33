"""The dead zone's trade-off between chattering and tracking error (``smcid sweep``).

The paper's Tables 5-6 and Figs. 16-17: inside the dead zone (Eq. 16) the switching constant
drops from M1 to M1d; a smaller M1d chatters less and, where a load acts inside the zone, lets
the error grow. :func:`sweep` sets one dead-zone parameter of a design to each of a list of
values, validates every variant with the discrete dead-zone law (``smc-deadzone``, the law
M1d and D belong to) and tabulates tracking error against chattering:

* ``M1d``: the value is M1d's half-width about the zone's centre (the middle of the at-rest
  load), ``M1d = centre ∓ value`` (V), on every swept axis, as the paper gives one M1d;
* ``D``: the value is the zone's width in Eq. 16's distance.

With ``relative`` each value is a multiple of the design's own (M1d's half-width, D). A
variant the designer would not choose is still run, for replay, but never silently: an M1d
below the at-rest load's bound violates Eq. 15 at rest (margin below the required), a D below
the design's no longer holds the zone relay's one-sample excursion; each is a warning of the
point (:func:`replay_warnings`).

On the built-in robot the runs are :func:`~smcid.smc_design.evaluation._validation.validate`'s
(every payload and trajectory given); on a described plant
:func:`~smcid.smc_design.evaluation._axis_validation.validate_plant`'s (both disturbances). The
tracking error of a point is each swept axis' largest RMS and max error over its runs, the
chattering its largest input TV rate and sign-change rate at rest; the end-effector error (the
robot only) the largest over the runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import AxisGains, Branches, GainDesign
from smcid.smc_design.evaluation._axis_validation import validate_plant
from smcid.smc_design.evaluation._validation import DEFAULT_PAYLOADS_KG, validate
from smcid.smc_design.plant._description import PlantDescription
from smcid.smc_design.plant._params import AXIS_NAMES, POSITION_UNITS

SWEEP_PARAMS = ("M1d", "D")
#: The law the dead zone's parameters belong to.
SWEEP_CONTROLLER = "smc-deadzone"
SCHEMA = "smcid.sweep/1"


@dataclass(frozen=True)
class SweepPoint:
    """One value of the swept parameter and what the law did with it.

    Per-axis tuples are over the swept axes, in the gains' order: errors in rad (m), TV rate in
    input units per s, sign changes per s; the end-effector error in mm (None on a plant).
    """

    value: float
    warnings: tuple[str, ...]
    rms_error: tuple[float, ...]
    max_error: tuple[float, ...]
    tv_rate: tuple[float, ...]
    sign_changes_per_s: tuple[float, ...]
    ee_max_error_mm: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (keys as the attributes)."""
        return {
            "value": float(self.value),
            "warnings": list(self.warnings),
            "rms_error": list(self.rms_error),
            "max_error": list(self.max_error),
            "tv_rate": list(self.tv_rate),
            "sign_changes_per_s": list(self.sign_changes_per_s),
            "ee_max_error_mm": self.ee_max_error_mm,
        }


@dataclass(frozen=True)
class SweepResult:
    """Every point of a sweep, with what was swept and where it ran.

    ``to_dict()`` is sweep.json (schema ``smcid.sweep/1``).

    Attributes
    ----------
    param : str
        ``"M1d"`` or ``"D"``.
    relative : bool
        The values are multiples of the design's own.
    axes : tuple of str
        The axes swept.
    controller : str
        The law run.
    runs_on : str
        ``"scara"`` (the built-in robot) or ``"plant"`` (a described plant).
    points : tuple of SweepPoint
        One point per value.
    linear : tuple of bool
        Per swept axis: linear (errors in m) or rotary (rad), for the report's units.
    input_units : tuple of str
        Per swept axis: the unit of its drive input u (gains.json's ``input_unit``).
    """

    param: str
    relative: bool
    axes: tuple[str, ...]
    controller: str
    runs_on: str
    points: tuple[SweepPoint, ...]
    linear: tuple[bool, ...] = ()
    input_units: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """sweep.json: ``{"schema", "param", "relative", "axes", "controller", "runs_on",
        "points"}``."""
        return {
            "schema": SCHEMA,
            "param": self.param,
            "relative": self.relative,
            "axes": list(self.axes),
            "controller": self.controller,
            "runs_on": self.runs_on,
            "points": [p.to_dict() for p in self.points],
        }


def replay_warnings(design: GainDesign, reference: GainDesign | None = None) -> list[str]:
    """What in ``design`` the designer would not choose, one line each.

    Every Eq. 15 inequality and M1d's at-rest rows must keep the design's required margin;
    against a ``reference`` design (the one a sweep started from) a dead zone D narrower than
    its own no longer holds the zone relay's excursion.

    Parameters
    ----------
    design : GainDesign
        The gains to be run.
    reference : GainDesign, optional
        The design ``design`` was derived from (a sweep's start), whose dead zones D it is
        checked against.

    Returns
    -------
    list of str
        One line per margin below the design's required one and per narrowed dead zone;
        empty when the designer would choose these gains.
    """
    found = []
    for axis in design.axes:
        margins: dict[str, float | None] = {
            f"{row.term}_{row.branch}": row.margin for row in axis.inequalities()
        }
        margins |= axis.rest_margins()
        for key, margin in margins.items():
            if margin is not None and margin < design.margin * (1.0 - 1e-9):
                found.append(
                    f"{axis.name}: {key} has margin {margin:.3g} < the required "
                    f"{design.margin:g} (Eq. 15{' at rest' if key.startswith('M1d') else ''})"
                )
        if reference is not None:
            designed = reference.axis(axis.name).dead_zone_D
            if axis.dead_zone_D < designed * (1.0 - 1e-9):
                found.append(
                    f"{axis.name}: dead_zone_D={axis.dead_zone_D:.4g} < the design's "
                    f"{designed:.4g}, which holds the zone relay's one-sample excursion"
                )
    return found


def with_value(
    design: GainDesign, param: str, value: float, *, axes: Sequence[str], relative: bool
) -> GainDesign:
    """``design`` with ``param`` set to ``value`` on ``axes`` (module notes for the meaning)."""

    def changed(axis: AxisGains) -> AxisGains:
        if axis.name not in axes:
            return axis
        if param == "D":
            width = value * axis.dead_zone_D if relative else value
            return dataclasses.replace(axis, dead_zone_D=float(width))
        # The discrete zone's centre (with a boundary layer the Fig. 18 object is centred on
        # the load estimate's start value instead).
        center = 0.5 * (axis.F_rest_min + axis.F_rest_max) / axis.k
        half = value * 0.5 * (axis.M1d.neg - axis.M1d.pos) if relative else value
        return dataclasses.replace(axis, M1d=Branches(center - half, center + half))

    return dataclasses.replace(design, axes=tuple(changed(a) for a in design.axes))


def sweep(
    design: GainDesign,
    param: str,
    values: Sequence[float],
    *,
    axes: Sequence[str] | None = None,
    relative: bool = False,
    plant: PlantDescription | None = None,
    trajectories: Sequence[Any] = ("paper-sim",),
    payloads_kg: Sequence[float] = DEFAULT_PAYLOADS_KG,
    params: Any = None,
    source: str = "plant.json",
) -> SweepResult:
    """Validate ``design`` with ``param`` at each of ``values`` (module notes).

    Parameters
    ----------
    design : GainDesign
        The design swept (the other gains stay as they are).
    param : {"M1d", "D"}
        The dead-zone parameter.
    values : sequence of float
        Its values (>= 0): V for M1d, Eq. 16's distance for D, or multiples with ``relative``.
    axes : sequence of str, optional
        The axes swept (default: every axis of the design).
    relative : bool
        Values are multiples of the design's own.
    plant : PlantDescription, optional
        Validate on the described plant instead of the built-in robot.
    trajectories, payloads_kg, params
        The robot's runs (as :func:`~smcid.smc_design.evaluation._validation.validate`).
    source : str
        The plant's file name for messages.

    Returns
    -------
    SweepResult
        The parameter swept, whether relative, the axes swept, the controller run, where it ran
        (the robot or the plant) and one point per value.

    Raises
    ------
    DataError
        An unknown parameter or axis, a value < 0 or not finite, no values, an M1d beyond the
        drive limit (the plant's ``u_max``, the robot's voltage limit).
    """
    if param not in SWEEP_PARAMS:
        raise DataError(f"param={param!r} must be one of {', '.join(SWEEP_PARAMS)}")
    values = [float(v) for v in values]
    if not values:
        raise DataError("values is empty; give the values to sweep")
    for value in values:
        if not (math.isfinite(value) and value >= 0):
            raise DataError(f"value={value} of {param} must be a finite number >= 0")
    swept = design.names if axes is None else tuple(axes)
    for name in swept:
        if name not in design.names:
            raise DataError(f"axes: {name!r} is not in the gains ({', '.join(design.names)})")
    # a run's rows: the gains' axes, or the robot's four for gains of some of its axes
    on_robot = plant is None and len(design.axes) != len(AXIS_NAMES)
    rows = [(AXIS_NAMES if on_robot else design.names).index(n) for n in swept]
    limits = _drive_limits(design, plant, params, swept)
    variants = [with_value(design, param, v, axes=swept, relative=relative) for v in values]
    for value, variant in zip(values, variants, strict=True):
        _check_drive_limit(variant, param, value, limits)  # every value, before any run
    points = []
    for value, variant in zip(values, variants, strict=True):
        warnings = tuple(replay_warnings(variant, reference=design))
        runs = _runs(variant, plant, trajectories, payloads_kg, params, source)
        points.append(_point(value, warnings, runs, rows))
    where = "plant" if plant is not None else "scara"
    return SweepResult(
        param,
        relative,
        swept,
        SWEEP_CONTROLLER,
        where,
        tuple(points),
        linear=_linear_axes(plant, swept),
        input_units=tuple(design.axis(n).input_unit for n in swept),
    )


def _linear_axes(plant: PlantDescription | None, axes: Sequence[str]) -> tuple[bool, ...]:
    """Per axis: linear (m) or rotary (rad), from the plant or the built-in robot's axes."""
    if plant is not None:
        return tuple(plant.axis(n).linear for n in axes)
    return tuple(n in AXIS_NAMES and POSITION_UNITS[AXIS_NAMES.index(n)] == "m" for n in axes)


def _drive_limits(
    design: GainDesign, plant: PlantDescription | None, params: Any, axes: Sequence[str]
) -> dict[str, float]:
    """The drive limit |u| of each swept axis that has one, in the gains' input unit: the
    plant's ``u_max``, or the built-in robot's voltage limit."""
    if plant is not None:
        described = {a.name: a.u_max for a in plant.axes}
        return {n: float(described[n]) for n in axes if described.get(n) is not None}
    from smcid.smc_design.plant._params import load_scara_params

    robot = load_scara_params() if params is None else params
    return {n: float(robot.voltage_limit_v[AXIS_NAMES.index(n)]) for n in axes if n in AXIS_NAMES}


def _check_drive_limit(
    variant: GainDesign, param: str, value: float, limits: dict[str, float]
) -> None:
    """DataError when a swept M1d lies beyond the drive's limit: the drive cannot apply it, so
    the point would validate a law that is not the one run (it saturates)."""
    if param != "M1d":
        return
    for axis in variant.axes:
        limit = limits.get(axis.name)
        reach = max(abs(axis.M1d.pos), abs(axis.M1d.neg))
        if limit is not None and not reach <= limit:
            raise DataError(
                f"value={value:g} of M1d puts axis {axis.name}'s M1d at "
                f"[{axis.M1d.pos:.4g}, {axis.M1d.neg:.4g}], beyond its drive limit "
                f"|u| <= {limit:g}: the drive cannot apply it; sweep values whose M1d stays "
                f"inside the limit"
            )


def _runs(
    design: GainDesign,
    plant: PlantDescription | None,
    trajectories: Sequence[Any],
    payloads_kg: Sequence[float],
    params: Any,
    source: str,
) -> list[Any]:
    if plant is not None:
        report = validate_plant(design, plant, controllers=[SWEEP_CONTROLLER], source=source)
        return list(report.runs)
    report = validate(
        design,
        payloads_kg=payloads_kg,
        controllers=[SWEEP_CONTROLLER],
        trajectories=trajectories,
        params=params,
    )
    return list(report.runs)


def _point(
    value: float, warnings: tuple[str, ...], runs: Sequence[Any], rows: list[int]
) -> SweepPoint:
    """The largest of each metric over the runs, on the swept axes' ``rows``."""

    def worst(key: str) -> tuple[float, ...]:
        return tuple(max(float(getattr(r.metrics, key)[i]) for r in runs) for i in rows)

    ee = [r.metrics.ee_max_error_mm for r in runs if r.metrics.ee_max_error_mm is not None]
    return SweepPoint(
        value=value,
        warnings=warnings,
        rms_error=worst("rms_error"),
        max_error=worst("max_error"),
        tv_rate=worst("tv_rate"),
        sign_changes_per_s=worst("sign_changes_per_s"),
        ee_max_error_mm=max(ee) if ee else None,
    )
