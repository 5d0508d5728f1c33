"""``fleet.json`` (schema ``smcid.fleet/1``): what identification needs, per robot model.

A fleet has robots of a few models; robots of one model write the same log layout and have the
same drives. The file says, per model, how a log is read (time column and unit, input unit,
output unit or encoder resolution, one input/output column pair and drive gain per axis) and
how it is identified (method, friction, IDIM cut-off, zero-velocity threshold and input
timing), and which
model each robot is::

    {"schema": "smcid.fleet/1",
     "models": {"scara-s4": {
         "time_col": "time_s", "input_unit": "V",
         "output_unit": "counts", "counts_per_unit": 41721.5, "counts_unit": "rad",
         "method": "idim", "friction": true, "cutoff_hz": null, "input_timing": "held",
         "axes": [{"name": "axis1", "input_col": "axis1_u", "output_col": "axis1_y",
                   "gain": 10.0}, ...]}},
     "robots": {"r000": "scara-s4"},
     "default_model": "scara-s4"}

An axis may carry its own ``output_unit``, ``counts_per_unit`` and ``counts_unit`` where the
model's axes differ (a SCARA's vertical axis on a linear scale: ``{"name": "axis3", ...,
"counts_per_unit": 2000, "counts_unit": "mm"}``); each key the axis leaves out is the model's
(the counts keys only for an axis in counts).

``robots`` maps robot names (the manifest's ``robot`` column) to models; ``default_model``,
when given, is the model of every robot not listed. Routine closed-loop logs are identified by
inverse-model least squares (``method`` ``"idim"``, the default; ``"auto"`` picks IDIM too, as
fleet logs carry no known test signal).

:func:`read_model_log` is the one place where the fleet reads a log, so the formats and options
:func:`smcid.identify._logs.read_log` reads serve the fleet as well.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError
from smcid._common.jsonio import (
    NONNEGATIVE,
    NONZERO,
    POSITIVE,
    Bound,
    Fields,
    read_document,
    read_json,
    save_json,
)
from smcid.identify._idim import INPUT_TIMINGS
from smcid.identify._logs import (
    COUNTS_UNITS,
    INPUT_UNITS,
    OUTPUT_UNITS,
    TIME_UNITS,
    AxisColumns,
    AxisLog,
    OutputScale,
    check_shared_outputs,
    read_log,
)

SCHEMA = "smcid.fleet/1"
#: Methods a fleet log can be identified with: fleet logs are routine moves, not test signals.
FLEET_METHODS = ("idim", "auto")
_JITTER = Bound(lambda v: 0 < v < 0.5, "in (0, 0.5)")
_TOP_KEYS = ("schema", "models", "robots", "default_model")
_MODEL_KEYS = (
    "time_col",
    "time_unit",
    "input_unit",
    "output_unit",
    "counts_per_unit",
    "counts_unit",
    "jitter_tol",
    "method",
    "friction",
    "cutoff_hz",
    "zero_velocity",
    "input_timing",
    "axes",
)
_AXIS_KEYS = ("name", "input_col", "output_col", "gain")
#: An axis' own output unit, where the model's axes differ (a SCARA's linear axis): each key
#: missing from the axis is the model's (the counts keys only for an axis in counts).
_AXIS_OUTPUT_KEYS = ("output_unit", "counts_per_unit", "counts_unit")


def _known_keys(fields: Fields, keys: tuple[str, ...]) -> None:
    """DataError for a key the schema does not have (a misspelt option must not be ignored)."""
    unknown = [key for key in fields.data if key not in keys]
    if unknown:
        raise DataError(
            f"{fields.where}: unknown key(s) {', '.join(map(repr, unknown))}; "
            f"valid: {', '.join(keys)}"
        )


@dataclass(frozen=True)
class AxisConfig:
    """One axis of a robot model: its columns and drive gain.

    Attributes
    ----------
    name : str
        Axis name in the results (e.g. ``"axis1"``).
    input_col, output_col : str
        Columns of the drive input u and the measured output.
    gain : float or None
        Drive gain k, force per input unit (N·m/V, N/A, ...); None for per-unit-input parameters.
    output : smcid.identify._logs.OutputScale or None
        The axis' own output unit; None for the model's.
    """

    name: str
    input_col: str
    output_col: str
    gain: float | None = None
    output: OutputScale | None = None


@dataclass(frozen=True)
class ModelConfig:
    """How the logs of one robot model are read and identified.

    Attributes
    ----------
    name : str
        Model name (key of ``models``).
    axes : tuple of AxisConfig
    time_col : str
        Time column; ``time_unit`` is ``"s"``, ``"ms"`` or ``"us"``.
    time_unit : str
    input_unit : str
        Unit label of the inputs: V, A, N*m or N.
    output : smcid.identify._logs.OutputScale
        Unit of the output columns (or encoder counts and their resolution).
    jitter_tol : float
        Largest accepted time-step deviation, as a fraction of the step.
    method : str
        ``"idim"`` or ``"auto"``.
    friction : bool
        Fit Coulomb friction and offset.
    cutoff_hz : float or None
        IDIM low-pass cut-off, Hz (None: chosen from each log's data).
    zero_velocity : float or None
        IDIM zero-velocity exclusion threshold, rad/s or m/s (None: 5 % of the RMS velocity).
    input_timing : str
        IDIM force at sample n: ``"held"`` (the mean of u[n-1] and u[n], a drive that holds
        its input) or ``"sample"`` (u[n]), as ``smcid identify --input-timing``.
    """

    name: str
    axes: tuple[AxisConfig, ...]
    time_col: str = "time_s"
    time_unit: str = "s"
    input_unit: str = "V"
    output: OutputScale = field(default_factory=OutputScale)
    jitter_tol: float = 0.05
    method: str = "idim"
    friction: bool = True
    cutoff_hz: float | None = None
    zero_velocity: float | None = None
    input_timing: str = "held"

    def identify_options(self, axis: AxisConfig) -> dict[str, Any]:
        """Keyword arguments of :func:`smcid.identify._estimate.identify_axis` for ``axis``."""
        return {
            "method": self.method,
            "gain": axis.gain,
            "friction": self.friction,
            "cutoff_hz": self.cutoff_hz,
            "zero_velocity": self.zero_velocity,
            "input_timing": self.input_timing,
        }

    def to_dict(self) -> dict[str, Any]:
        """The model's entry of fleet.json."""
        return {
            "time_col": self.time_col,
            "time_unit": self.time_unit,
            "input_unit": self.input_unit,
            "output_unit": self.output.unit,
            "counts_per_unit": self.output.counts_per_unit,
            "counts_unit": self.output.counts_unit,
            "jitter_tol": self.jitter_tol,
            "method": self.method,
            "friction": self.friction,
            "cutoff_hz": self.cutoff_hz,
            "zero_velocity": self.zero_velocity,
            "input_timing": self.input_timing,
            "axes": [_axis_dict(a) for a in self.axes],
        }


def _axis_dict(axis: AxisConfig) -> dict[str, Any]:
    entry = {
        "name": axis.name,
        "input_col": axis.input_col,
        "output_col": axis.output_col,
        "gain": axis.gain,
    }
    if axis.output is not None:
        entry |= {
            "output_unit": axis.output.unit,
            "counts_per_unit": axis.output.counts_per_unit,
            "counts_unit": axis.output.counts_unit,
        }
    return entry


@dataclass(frozen=True)
class FleetConfig:
    """The models of a fleet and which robot is which.

    Attributes
    ----------
    models : dict
        Model name -> :class:`ModelConfig`.
    robots : dict
        Robot name -> model name.
    default_model : str or None
        Model of the robots not in ``robots``.
    source : str
        The file it was read from (for messages).
    """

    models: dict[str, ModelConfig]
    robots: dict[str, str] = field(default_factory=dict)
    default_model: str | None = None
    source: str = "fleet.json"

    def model_of(self, robot: str) -> ModelConfig:
        """The model of ``robot``; DataError naming the robot when it has none."""
        name = self.robots.get(robot, self.default_model)
        if name is None:
            raise DataError(
                f"{self.source}: robot {robot!r} has no model (not in robots, and no default_model)"
            )
        return self.models[name]

    def to_dict(self) -> dict[str, Any]:
        """The fleet.json document."""
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "models": {name: model.to_dict() for name, model in self.models.items()},
            "robots": dict(self.robots),
        }
        if self.default_model is not None:
            out["default_model"] = self.default_model
        return out


def load_fleet_config(path: str | Path) -> FleetConfig:
    """Read and validate ``fleet.json``.

    Parameters
    ----------
    path : str or pathlib.Path
        The fleet.json file (schema ``smcid.fleet/1``).

    Returns
    -------
    FleetConfig
        The robot models by name, the robots mapped to them, the ``default_model`` (or None)
        and the file's name.

    Raises
    ------
    DataError
        A missing file, invalid JSON, or any key out of place, in one line naming the file,
        model, axis and key and echoing the value; a robot mapped to a model that is not
        defined (an unknown robot model).
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"fleet config {path}: no such file")
    doc = read_document(read_json(path), schema=SCHEMA, source=str(path))
    _known_keys(doc, _TOP_KEYS)
    models_field = doc.obj("models")
    if not models_field.data:
        raise DataError(f"{path}: models must define at least one robot model")
    models = {
        name: _read_model(name, Fields(entry, f"{path}: model {name!r}"))
        for name, entry in models_field.data.items()
    }
    robots_field = doc.obj("robots", default=None)
    robots: dict[str, str] = {}
    for robot, model in ({} if robots_field is None else robots_field.data).items():
        if not isinstance(model, str) or model not in models:
            raise DataError(
                f"{path}: robot {robot!r} has unknown robot model {model!r}; "
                f"models defined: {', '.join(models)}"
            )
        robots[robot] = model
    default = doc.string("default_model", default=None, nullable=True)
    if default is not None and default not in models:
        raise DataError(
            f"{path}: default_model={default!r} is an unknown robot model; "
            f"models defined: {', '.join(models)}"
        )
    return FleetConfig(models=models, robots=robots, default_model=default, source=str(path))


def save_fleet_config(config: FleetConfig, path: str | os.PathLike[str]) -> None:
    """Write ``config`` as fleet.json (schema ``smcid.fleet/1``), atomically.

    Parameters
    ----------
    config : FleetConfig
        The robot models, the robots mapped to them and the default model.
    path : str or os.PathLike
        The file; ``"-"`` writes to standard output. :func:`load_fleet_config` reads it back.
    """
    save_json(config.to_dict(), path)


def _read_model(name: str, fields: Fields) -> ModelConfig:
    _known_keys(fields, _MODEL_KEYS)
    output_unit = fields.string("output_unit", choices=tuple(OUTPUT_UNITS), default="rad")
    counts_per_unit = fields.number("counts_per_unit", POSITIVE, default=None, nullable=True)
    output = OutputScale(
        unit=output_unit,
        counts_per_unit=counts_per_unit,
        counts_unit=fields.string("counts_unit", choices=COUNTS_UNITS, default="rad"),
    )
    entries = fields.items("axes")
    axes = []
    for index, entry in enumerate(entries):
        axis = Fields(entry, f"{fields.where}: axes[{index}]")
        _known_keys(axis, _AXIS_KEYS + _AXIS_OUTPUT_KEYS)
        axes.append(
            AxisConfig(
                name=axis.string("name"),
                input_col=axis.string("input_col"),
                output_col=axis.string("output_col"),
                gain=axis.number("gain", NONZERO, default=None, nullable=True),
                output=_axis_output(axis, output),
            )
        )
    if any(a.output is None for a in axes):
        _check_output(fields.where, output)
    names = [a.name for a in axes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise DataError(f"{fields.where}: duplicate axis name(s) {', '.join(duplicates)}")
    try:
        check_shared_outputs([AxisColumns(a.name, a.input_col, a.output_col) for a in axes])
    except DataError as exc:
        raise DataError(f"{fields.where}: {exc}") from None
    friction = fields.data.get("friction", True)
    fields.require(isinstance(friction, bool), "friction", friction, "true or false")
    return ModelConfig(
        name=name,
        axes=tuple(axes),
        time_col=fields.string("time_col", default="time_s"),
        time_unit=fields.string("time_unit", choices=tuple(TIME_UNITS), default="s"),
        input_unit=fields.string("input_unit", choices=INPUT_UNITS, default="V"),
        output=output,
        jitter_tol=fields.number("jitter_tol", _JITTER, default=0.05),
        method=fields.string("method", choices=FLEET_METHODS, default="idim"),
        friction=friction,
        cutoff_hz=fields.number("cutoff_hz", POSITIVE, default=None, nullable=True),
        zero_velocity=fields.number("zero_velocity", NONNEGATIVE, default=None, nullable=True),
        input_timing=fields.string("input_timing", choices=INPUT_TIMINGS, default="held"),
    )


def _axis_output(axis: Fields, model: OutputScale) -> OutputScale | None:
    """The axis' own :class:`OutputScale` when it has one of :data:`_AXIS_OUTPUT_KEYS`."""
    if not any(key in axis.data for key in _AXIS_OUTPUT_KEYS):
        return None
    unit = axis.string("output_unit", choices=tuple(OUTPUT_UNITS), default=model.unit)
    inherit = unit == "counts" and model.unit == "counts"
    output = OutputScale(
        unit=unit,
        counts_per_unit=axis.number(
            "counts_per_unit",
            POSITIVE,
            default=model.counts_per_unit if inherit else None,
            nullable=True,
        ),
        counts_unit=axis.string(
            "counts_unit", choices=COUNTS_UNITS, default=model.counts_unit if inherit else "rad"
        ),
    )
    _check_output(axis.where, output)
    return output


def _check_output(where: str, output: OutputScale) -> None:
    try:
        output.factor_kind_linear()
    except DataError as exc:
        raise DataError(f"{where}: {exc}") from None


def read_model_log(
    path: str | Path, model: ModelConfig, axes: Sequence[AxisConfig] | None = None
) -> tuple[AxisLog, ...]:
    """Read one log of a robot of ``model``: its axes (all by default), validated, in SI units.

    The fleet's only call of :func:`smcid.identify._logs.read_log`.

    Parameters
    ----------
    path : str or pathlib.Path
        The log file (a format :func:`smcid.identify._logs.read_log` reads).
    model : ModelConfig
        The robot model: time column and unit, output kind, input unit, jitter tolerance and
        axes' columns.
    axes : sequence of AxisConfig, optional
        The axes to read (default every axis of ``model``).

    Returns
    -------
    tuple of AxisLog
        One validated log per axis, in the order of ``axes``, in SI units.
    """
    return read_log(
        path,
        [AxisColumns(a.name, a.input_col, a.output_col, a.output) for a in axes or model.axes],
        time_col=model.time_col,
        time_unit=model.time_unit,
        output=model.output,
        input_unit=model.input_unit,
        jitter_tol=model.jitter_tol,
    )
