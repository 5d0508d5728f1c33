"""The identified axis model and its file format, ``model.json`` (schema ``smcid.model/1``).

Each axis obeys ``J*q'' + B*q' + Fc*sign(q') + offset = k*u`` (docs/method.md §1). With a
known drive gain ``k`` the parameters are physical (kg·m², N·m·s/rad, N·m for a rotary axis;
kg, N·s/m, N for a linear one); with ``k = 1`` they are "per unit input" (e.g. V·s²/rad).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.jsonio import (
    NONNEGATIVE,
    Bound,
    Fields,
    read_axes,
    read_document,
    read_json,
    save_json,
)

from ._friction import FrictionCurve
from ._logs import INPUT_UNITS
from ._parameters import STDERR, ParameterEstimate, ParameterView, finite_or_none
from ._twomass import TwoMassFit, flexible_units, two_mass_from_fields

if TYPE_CHECKING:
    import control

SCHEMA = "smcid.model/1"

#: The keys every axis of model.json carries, in file order.
AXIS_KEYS = (
    "name",
    "method",
    "k",
    "J",
    "J_stderr",
    "B",
    "B_stderr",
    "Fc",
    "Fc_stderr",
    "offset",
    "offset_stderr",
    "delay_s",
    "fit_percent",
    "fs_hz",
    "n_samples",
    "units",
    "warnings",
)
#: Optional per-axis keys that this package writes and reads back.
OPTIONAL_AXIS_KEYS = (
    "input_timing",
    "input_unit",
    "estimator",
    "flexible",
    "method_reason",
    "diagnostics",
    "friction",
)
#: The inverse model's estimators (an ``"idim"`` axis): least squares, or instrumental
#: variables for a closed-loop log (:mod:`smcid.identify._idim_iv`). Files without the key
#: hold least squares or the compression; ``output-error`` an IDIM estimate refined by output
#: error (:mod:`smcid.identify._refinement`).
ESTIMATORS = ("ls", "iv", "output-error")
#: ``friction.family`` of a model.json axis (files without ``friction`` are "coulomb").
FRICTION_FAMILIES = ("coulomb", "asymmetric", "stribeck", "none")
#: How the model relates the force at sample n to the recorded input u: "held" (u[n] held over
#: [t_n, t_n+1), force (u[n-1] + u[n]) / 2 at t_n) or "sample" (force k u[n] at t_n). Files
#: without the key are "held", the convention of every model written before it existed.
INPUT_TIMINGS = ("held", "sample")
#: How the parameters were obtained; "reference" marks values from elsewhere (a datasheet, a
#: simulation's truth) given to ``smcid bode --reference``.
METHODS = ("sigcomp", "idim", "reference")
UNIT_KEYS = ("J", "B", "Fc", "offset")
#: Drive gains k accepted (force units per input unit, in size), as ``identify --gain``.
GAIN_RANGE = (1e-9, 1e9)
#: Sampling rates a model may record, Hz (the range a log is read at).
FS_RANGE_HZ = (1e-3, 1e7)
_GAIN = Bound(
    lambda v: GAIN_RANGE[0] <= abs(v) <= GAIN_RANGE[1],
    f"nonzero and between {GAIN_RANGE[0]:g} and {GAIN_RANGE[1]:g} in size",
)
_RATE = Bound(
    lambda v: FS_RANGE_HZ[0] <= v <= FS_RANGE_HZ[1],
    f"> 0, in [{FS_RANGE_HZ[0]:g}, {FS_RANGE_HZ[1]:g}] Hz",
)


def default_input_unit(k: float, units: dict[str, str]) -> str:
    """The input unit of a model.json axis written without ``"input_unit"``.

    Per unit input (``k == 1``) the force unit is the input's, so ``units["Fc"]`` names it
    when it is one of :data:`~smcid.identify._logs.INPUT_UNITS`; otherwise ``"V"``, what every
    model written before the key existed meant.
    """
    unit = units.get("Fc")
    return unit if k == 1.0 and unit in INPUT_UNITS else "V"


def parameter_units(*, linear: bool, input_unit: str, physical: bool) -> dict[str, str]:
    """Units of J, B, Fc and offset for an axis.

    Parameters
    ----------
    linear : bool
        True for a prismatic axis (position in m), False for a rotary one (rad).
    input_unit : str
        Unit of the recorded input u (e.g. ``"V"``, ``"A"``, ``"N*m"``, ``"N"``).
    physical : bool
        True when the drive gain k is known (parameters in force units), False for
        parameters per unit input (k = 1).
    """
    length = "m" if linear else "rad"
    if physical:
        force = "N" if linear else "N*m"
        mass = "kg" if linear else "kg*m^2"
        return {"J": mass, "B": f"{force}*s/{length}", "Fc": force, "offset": force}
    return {
        "J": f"{input_unit}*s^2/{length}",
        "B": f"{input_unit}*s/{length}",
        "Fc": input_unit,
        "offset": input_unit,
    }


@dataclass(frozen=True)
class AxisModel(ParameterView):
    """Identified parameters of one axis: ``J q'' + B q' + Fc sign(q') + offset = k u``.

    The parameters are one :class:`~smcid.identify._parameters.ParameterEstimate`, the type the
    estimators return; ``axis.J``, ``axis.B_stderr``, ... read it (see
    :class:`~smcid.identify._parameters.ParameterView`).

    Attributes
    ----------
    name : str
        Axis name (e.g. ``"axis1"``).
    method : str
        ``"sigcomp"`` or ``"idim"`` (identified), or ``"reference"`` (known from elsewhere).
    k : float
        Drive gain from u to force (N·m/V, N/V, ...); 1.0 for parameters per unit input.
    parameters : ParameterEstimate
        J (kg·m² or kg), B (N·m·s/rad or N·s/m), Fc and offset (N·m or N; 0 when not fitted),
        per unit input when k = 1, with their one-sigma standard errors (None only where
        undefined).
    delay_s : float
        Pure delay between input and output, s.
    fit_percent : float or None
        NRMSE fit of the model on the log, %: ``100 (1 - |y - ŷ| / |y - mean(y)|)``.
    fs_hz : float
        Sampling rate of the log, Hz.
    n_samples : int
        Number of log samples used.
    units : dict
        Units of J, B, Fc and offset (strings).
    warnings : tuple of str
        Human-readable warnings raised during identification.
    method_reason : str or None
        Why this method was chosen (``--method auto``).
    input_timing : str
        ``"held"`` or ``"sample"`` (see :data:`INPUT_TIMINGS`); whatever predicts from the model
        (compare, Bode) uses the same convention.
    diagnostics : dict or None
        JSON-safe method-specific figures (condition number, residual norm, ...).
    input_unit : str
        Unit of the drive input u the model is driven by (one of
        :data:`~smcid.identify._logs.INPUT_UNITS`): the unit of the controller output a design
        from this model commands.
    estimator : str or None
        For an ``"idim"`` axis, ``"ls"`` (least squares) or ``"iv"`` (instrumental variables,
        consistent in closed loop); None otherwise.
    flexible : TwoMassFit or None
        The two-mass model of the axis when it is not rigid (model.json's ``flexible`` block,
        docs/method.md §12); J and B above are then its rigid J and B, so a consumer of the
        rigid model keeps working. None for a rigid axis (and every file without the block).
    friction : dict or None
        model.json ``friction``: the friction family fitted (``"family"``), its parameters with
        standard errors (``"parameters"``), the curve (``"curve"``, a
        :meth:`~smcid.identify.FrictionCurve.to_dict`) and, when the family was chosen from
        the data, the candidates' scores (``"selection"``); None for a model written before
        the families existed, which is the Coulomb model ``B q' + Fc sign(q') + offset``.
    """

    name: str
    method: str
    k: float
    parameters: ParameterEstimate
    delay_s: float
    fit_percent: float | None
    fs_hz: float
    n_samples: int
    units: dict[str, str] = field(default_factory=dict, hash=False)
    warnings: tuple[str, ...] = ()
    method_reason: str | None = None
    diagnostics: dict[str, Any] | None = field(default=None, hash=False, compare=False)
    input_timing: str = "held"
    input_unit: str = "V"
    estimator: str | None = None
    flexible: TwoMassFit | None = field(default=None, hash=False, compare=False)
    friction: dict[str, Any] | None = field(default=None, hash=False, compare=False)

    @property
    def friction_family(self) -> str:
        """The friction family of the model: ``friction.family``, "coulomb" when absent."""
        return str((self.friction or {}).get("family", "coulomb"))

    def model_error(self, name: str) -> float:
        """The choice-dependent spread of parameter ``name`` (its unit): the IDIM sensitivity
        check's model-error term (``diagnostics.sensitivity.model_error``,
        :mod:`smcid.identify._sensitivity`); 0 where no such check ran."""
        sensitivity = (self.diagnostics or {}).get("sensitivity") or {}
        value = (sensitivity.get("model_error") or {}).get(name)
        return 0.0 if value is None else float(value)

    def total_stderr(self, name: str) -> float | None:
        """``sqrt(stderr² + model_error²)`` of parameter ``name`` (its unit): the statistical
        standard error and the spread of the estimator's own choices together, the one-sigma
        width every use of the interval should take; None where the stderr is undefined."""
        error = self.parameters.stderr(name)
        return None if error is None else math.hypot(error, self.model_error(name))

    def friction_curve(self) -> FrictionCurve:
        """The axis' friction force as a function of its velocity (the model's units).

        The fitted family's curve (``friction.curve``); for a model without it (written
        before the friction families, or a Coulomb fit) the model ``B q' + Fc sign(q') +
        offset``. A DataError when Fc < 0 (a lumped constant of a one-direction log, not a
        friction level) or B < 0.
        """
        curve = (self.friction or {}).get("curve")
        if curve is not None:
            try:
                return FrictionCurve.from_dict(curve)
            except (TypeError, ValueError) as exc:
                raise DataError(f"axis {self.name!r}: friction.curve: {exc}") from None
        for name in ("B", "Fc"):
            value = getattr(self, name)
            if value < 0:
                raise DataError(
                    f"axis {self.name!r}: {name}={value:g} < 0 is not a friction curve's term"
                )
        return FrictionCurve.coulomb(B=self.B, Fc=self.Fc, offset=self.offset)

    def transfer_function(self) -> control.TransferFunction:
        """Velocity response ``k / (J s + B)`` from u to q' (no delay), s in rad/s."""
        import control  # about 1 s to import: only when a python-control object is wanted

        return control.tf([self.k], [self.J, self.B])

    def position_transfer_function(self) -> control.TransferFunction:
        """Position response ``k / (s (J s + B))`` from u to q (no delay)."""
        import control

        return control.tf([self.k], [self.J, self.B, 0.0])

    def frequency_response(self, frequency_hz: np.ndarray) -> np.ndarray:
        """Complex velocity response ``k e^{-s delay} / (J s + B)`` at ``frequency_hz`` (Hz)."""
        s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
        return self.k * np.exp(-s * self.delay_s) / (self.J * s + self.B)

    def to_dict(self) -> dict[str, Any]:
        """The model.json axis entry (required keys in file order, then the optional extras)."""
        out: dict[str, Any] = {
            "name": self.name,
            "method": self.method,
            "k": float(self.k),
            **self.parameters.to_dict(),
            "delay_s": float(self.delay_s),
            "fit_percent": finite_or_none(self.fit_percent),
            "fs_hz": float(self.fs_hz),
            "n_samples": int(self.n_samples),
            "units": {key: str(self.units[key]) for key in UNIT_KEYS if key in self.units},
            "warnings": [str(w) for w in self.warnings],
            "input_timing": str(self.input_timing),
            "input_unit": str(self.input_unit),
        }
        if self.estimator is not None:
            out["estimator"] = str(self.estimator)
        if self.flexible is not None:
            out["flexible"] = {**self.flexible.to_dict(), "units": flexible_units(self.units)}
        if self.method_reason is not None:
            out["method_reason"] = str(self.method_reason)
        if self.diagnostics is not None:
            out["diagnostics"] = _json_safe(self.diagnostics)
        if self.friction is not None:
            out["friction"] = _json_safe(self.friction)
        return out


@dataclass(frozen=True)
class IdentifiedModel:
    """All identified axes of one robot; ``to_dict()`` is model.json.

    Attributes
    ----------
    axes : tuple of AxisModel
        The identified axes, in file order (names unique); :meth:`axis` finds one by name.
    """

    axes: tuple[AxisModel, ...]

    def axis(self, name: str) -> AxisModel:
        """The axis called ``name``; DataError listing the known names otherwise."""
        for ax in self.axes:
            if ax.name == name:
                return ax
        known = ", ".join(a.name for a in self.axes)
        raise DataError(f"axis={name!r} not in the model; known axes: {known}")

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names in file order."""
        return tuple(a.name for a in self.axes)

    def to_dict(self) -> dict[str, Any]:
        """model.json: ``{"schema": "smcid.model/1", "axes": [...]}``."""
        return {"schema": SCHEMA, "axes": [a.to_dict() for a in self.axes]}


def load_model(path: str | Path) -> IdentifiedModel:
    """Read and validate a model.json file.

    Parameters
    ----------
    path : str or pathlib.Path
        The model.json file (schema ``smcid.model/1``).

    Returns
    -------
    IdentifiedModel
        Its axes, in file order; an optional key an older file lacks takes its default
        (``input_timing`` ``"held"``).

    Raises
    ------
    DataError
        Unreadable JSON, wrong schema, a missing key, or a non-finite / non-positive J, B or k;
        the message names the file, axis, key and value.
    OSError
        The file cannot be opened.

    Examples
    --------
    >>> import json, pathlib, tempfile
    >>> from smcid.identify import load_model
    >>> axis = {"name": "x", "method": "reference", "k": 1.0, "J": 0.02, "J_stderr": None,
    ...         "B": 0.1, "B_stderr": None, "Fc": 0.3, "Fc_stderr": None, "offset": 0.0,
    ...         "offset_stderr": None, "delay_s": 0.0, "fit_percent": None, "fs_hz": 1000.0,
    ...         "n_samples": 0, "units": {}, "warnings": []}
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "model.json"
    >>> _ = path.write_text(json.dumps({"schema": "smcid.model/1", "axes": [axis]}))
    >>> model = load_model(path)
    >>> [a.name for a in model.axes], model.axis("x").J, model.axis("x").input_timing
    (['x'], 0.02, 'held')
    """
    path = Path(path)
    return model_from_dict(read_json(path), source=str(path))


def save_model(model: IdentifiedModel, path: str | os.PathLike[str]) -> None:
    """Write ``model`` as model.json (schema ``smcid.model/1``), atomically.

    Parameters
    ----------
    model : IdentifiedModel
        The identified axes.
    path : str or os.PathLike
        The file; ``"-"`` writes to standard output. :func:`load_model` reads it back.
    """
    save_json(model.to_dict(), path)


def model_from_dict(data: Any, *, source: str = "model") -> IdentifiedModel:
    """Build an :class:`IdentifiedModel` from a parsed model.json, validating it.

    Parameters
    ----------
    data : dict
        Parsed model.json.
    source : str
        Name used in error messages (the file path).
    """
    doc = read_document(data, schema=SCHEMA, source=source)
    return IdentifiedModel(axes=read_axes(doc, _axis_from_fields))


def _axis_from_fields(fields: Fields) -> AxisModel:
    """One model.json axis; every key of :data:`AXIS_KEYS` must be present (null or not)."""
    fields.missing(*AXIS_KEYS)
    units = fields.data["units"]
    fields.require(
        isinstance(units, dict) and all(isinstance(v, str) for v in units.values()),
        "units",
        units,
        "an object of strings",
    )
    diagnostics = _optional(fields, "diagnostics", dict, "an object or null")
    _check_model_error(fields, diagnostics)
    friction = _optional(fields, "friction", dict, "an object or null")
    _check_friction(fields, friction)
    k = fields.number("k", _GAIN)
    return AxisModel(
        name=fields.string("name"),
        method=fields.string("method", choices=METHODS),
        k=k,
        parameters=ParameterEstimate.from_fields(fields),
        delay_s=fields.number("delay_s"),
        fit_percent=fields.number("fit_percent", nullable=True),
        fs_hz=fields.number("fs_hz", _RATE),
        n_samples=fields.integer("n_samples", NONNEGATIVE),
        units=dict(units),
        warnings=fields.strings("warnings"),
        method_reason=_optional(fields, "method_reason", str, "a string or null"),
        diagnostics=diagnostics,
        input_timing=fields.string("input_timing", choices=INPUT_TIMINGS, default="held"),
        input_unit=fields.string(
            "input_unit", choices=INPUT_UNITS, default=default_input_unit(k, units)
        ),
        estimator=fields.string("estimator", choices=ESTIMATORS, default=None, nullable=True),
        friction=friction,
        flexible=_flexible(fields, k),
    )


def _check_friction(fields: Fields, friction: dict[str, Any] | None) -> None:
    """``friction`` of a model.json axis: a known family, and a curve that is one."""
    if friction is None:
        return
    family = friction.get("family")
    families = ", ".join(FRICTION_FAMILIES)
    fields.require(family in FRICTION_FAMILIES, "friction.family", family, f"one of {families}")
    curve = friction.get("curve")
    good = curve is None or isinstance(curve, dict)
    fields.require(good, "friction.curve", curve, "an object or null")
    if curve is not None:
        try:
            FrictionCurve.from_dict(curve)
        except (TypeError, ValueError) as exc:
            fields.require(False, "friction.curve", curve, str(exc))


def _flexible(fields: Fields, k: float) -> TwoMassFit | None:
    """The optional ``flexible`` block (absent or null: a rigid axis)."""
    if fields.data.get("flexible") is None:
        return None
    return two_mass_from_fields(fields.obj("flexible"), k=k)


def _check_model_error(fields: Fields, diagnostics: dict[str, Any] | None) -> None:
    """``diagnostics.sensitivity.model_error`` widens the intervals a design uses
    (:meth:`AxisModel.total_stderr`): each must be null or a number like a standard error."""
    sensitivity = (diagnostics or {}).get("sensitivity")
    if sensitivity is None:
        return
    key = "diagnostics.sensitivity"
    fields.require(isinstance(sensitivity, dict), key, sensitivity, "an object or null")
    errors = sensitivity.get("model_error")
    key += ".model_error"
    fields.require(errors is None or isinstance(errors, dict), key, errors, "an object or null")
    for name, value in (errors or {}).items():
        good = value is None or (
            isinstance(value, int | float) and not isinstance(value, bool) and STDERR.test(value)
        )
        fields.require(good, f"{key}.{name}", value, STDERR.rule)


def _optional(fields: Fields, key: str, kind: type, rule: str) -> Any:
    """The value of an optional key that is absent, null or of type ``kind``."""
    value = fields.data.get(key)
    fields.require(value is None or isinstance(value, kind), key, value, rule)
    return value


def _json_safe(obj: Any) -> Any:
    """Plain floats/ints/str/lists/dicts; non-finite floats become None."""
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return finite_or_none(float(obj))
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)
