"""A user's plant, described by its limits: ``plant.json`` (schema ``smcid.plant/1``).

The gain design needs, per axis, what Eq. 6 leaves out and what the axis must do: the range
``[F_min, F_max]`` of the disturbance F (load, friction, gravity, coupling: everything but
``J q'' + B q'``) that the switching term must dominate, and the largest desired velocity and
acceleration the design must cover (docs/method.md §8.5). A plant file gives them directly,
in the identified model's force units (N·m or N for a physical model, the input unit for a
model per unit input), so any machine can be designed, not only the built-in robot::

    {"schema": "smcid.plant/1",
     "axes": [{"name": "x", "linear": true, "F_min": -12.0, "F_max": 30.0,
               "qd_max": 0.5, "qdd_max": 4.0, "u_max": 10.0, "range": [0.0, 0.8]}]}

Per axis: ``name``; ``linear`` (true for m, false for rad); ``F_min <= F_max``; ``qd_max``,
``qdd_max`` > 0 (rad/s, rad/s² or m/s, m/s²); optional ``u_max`` > 0 (the drive limit, input
units) and ``range`` ``[lo, hi]`` with lo < hi (rad or m). Optional keys this package also
reads and writes:

* ``force_unit``: the unit of F_min/F_max (e.g. ``"N*m"``, ``"N"``, ``"V"``), checked against
  the model's force unit;
* ``F_rest``: ``[lo, hi]`` inside ``[F_min, F_max]``, the part of F acting while the axis holds
  still (gravity, a constant load), on which the dead zones are centred (default: the whole
  range, since nothing is known about where the axis rests);
* ``J_range``: ``[lo, hi]`` > 0, the inertia the axis shows over its load range, in the
  model's inertia units; the design covers it together with the identified J's box;
* ``dF_dq_max`` >= 0: the largest growth of F with the axis' own position (a spring, gravity on
  an arm), covered by the gain M2;
* ``measurement`` and ``actuator``: the encoder, velocity filter and delays the law reads the
  axis through, and the command's resolution, current-loop bandwidth and delay
  (:mod:`smcid.smc_design.plant._instruments`; absent: ideal). The design sizes the layer for
  them and the validation simulates with them.

Every message names the file, the axis and the key, and echoes the value; a key the schema does
not have (a misspelt ``"u_mx"``) is an error, not ignored, and so is a ``null`` where a number
belongs (delete an optional key instead). A ``"comment"`` string may stand at the top, in an axis
and in its measurement and actuator (``smcid plant init`` writes them).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError
from smcid._common.jsonio import (
    NONNEGATIVE,
    POSITIVE,
    Fields,
    finite_float,
    read_axes,
    read_document,
    read_json,
    save_json,
    short_repr,
)
from smcid.smc_design.plant._instruments import (
    Actuator,
    Measurement,
    known_keys,
    read_actuator,
    read_measurement,
)

SCHEMA = "smcid.plant/1"
#: The keys of the contract, in file order (``u_max`` and ``range`` optional).
REQUIRED_KEYS = ("name", "linear", "F_min", "F_max", "qd_max", "qdd_max")
#: Every key an axis entry may hold.
AXIS_KEYS = (
    *REQUIRED_KEYS,
    "comment",
    "u_max",
    "range",
    "force_unit",
    "F_rest",
    "J_range",
    "dF_dq_max",
    "measurement",
    "actuator",
)


@dataclass(frozen=True)
class PlantAxis:
    """One axis of a plant description (units as the module notes).

    Attributes
    ----------
    name : str
        Axis name, as in model.json.
    linear : bool
        True for a linear axis (m), False for a rotary one (rad).
    F_min, F_max : float
        Disturbance range the switching term must dominate, model force units (N·m, N or
        input units per unit-input models).
    qd_max, qdd_max : float
        Largest desired velocity (rad/s, m/s) and acceleration (rad/s², m/s²), > 0.
    u_max : float or None
        Drive limit, input units (V); None: no limit checked.
    range : (float, float) or None
        Position limits (rad, m).
    force_unit : str or None
        Unit of the forces, checked against the model's.
    F_rest : (float, float) or None
        The at-rest part of F (model force units); None: the whole range.
    J_range : (float, float) or None
        Inertia over the load range (model inertia units); None: the identified box alone.
    dF_dq_max : float
        Largest ``|dF/dq|`` (force units per rad or m).
    measurement : Measurement
        The encoder, velocity filter and delay the law reads the axis through.
    actuator : Actuator
        The command's resolution, current-loop bandwidth and delay.
    """

    name: str
    linear: bool
    F_min: float
    F_max: float
    qd_max: float
    qdd_max: float
    u_max: float | None = None
    range: tuple[float, float] | None = None
    force_unit: str | None = None
    F_rest: tuple[float, float] | None = None
    J_range: tuple[float, float] | None = None
    dF_dq_max: float = 0.0
    measurement: Measurement = field(default_factory=Measurement)
    actuator: Actuator = field(default_factory=Actuator)

    def __post_init__(self) -> None:
        # The same rules as the reader, for descriptions built in Python.
        _read_axis(Fields(self.to_dict(), f"plant axis {self.name!r}"))

    @property
    def length_unit(self) -> str:
        """``"m"`` for a linear axis, ``"rad"`` for a rotary one."""
        return "m" if self.linear else "rad"

    def to_dict(self) -> dict[str, Any]:
        """The plant.json axis entry: contract keys in order, then the optional ones given."""
        out: dict[str, Any] = {
            "name": self.name,
            "linear": bool(self.linear),
            "F_min": float(self.F_min),
            "F_max": float(self.F_max),
            "qd_max": float(self.qd_max),
            "qdd_max": float(self.qdd_max),
        }
        if self.u_max is not None:
            out["u_max"] = float(self.u_max)
        for key in ("range", "F_rest", "J_range"):
            value = getattr(self, key)
            if value is not None:
                out[key] = [float(v) for v in value]
        if self.force_unit is not None:
            out["force_unit"] = self.force_unit
        if self.dF_dq_max:
            out["dF_dq_max"] = float(self.dF_dq_max)
        if not self.measurement.ideal:
            out["measurement"] = self.measurement.to_dict()
        if not self.actuator.ideal:
            out["actuator"] = self.actuator.to_dict()
        return out


@dataclass(frozen=True)
class PlantDescription:
    """Every axis of a plant, in hierarchy order (the first axis highest); ``to_dict()`` is
    plant.json.

    Attributes
    ----------
    axes : tuple of PlantAxis
        The axes, in hierarchy order.
    """

    axes: tuple[PlantAxis, ...]

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names in file order."""
        return tuple(a.name for a in self.axes)

    def axis(self, name: str) -> PlantAxis:
        """The axis called ``name``; DataError listing the known names otherwise."""
        for ax in self.axes:
            if ax.name == name:
                return ax
        raise DataError(f"axis={name!r} not in the plant; known axes: {', '.join(self.names)}")

    def to_dict(self) -> dict[str, Any]:
        """plant.json: ``{"schema": "smcid.plant/1", "axes": [...]}``."""
        return {"schema": SCHEMA, "axes": [a.to_dict() for a in self.axes]}


def load_plant(path: str | Path) -> PlantDescription:
    """Read and validate a plant.json file.

    Parameters
    ----------
    path : str or pathlib.Path
        The plant.json file.

    Returns
    -------
    PlantDescription
        Every axis of the plant, in file order (hierarchy order, first axis highest).

    Raises
    ------
    DataError
        Unreadable JSON, wrong schema, a missing key or a value out of range (the message names
        the file, the axis and the key, and echoes the value).
    OSError
        The file cannot be opened.
    """
    path = Path(path)
    return plant_from_dict(read_json(path), source=str(path))


def save_plant(plant: PlantDescription, path: str | os.PathLike[str]) -> None:
    """Write ``plant`` as plant.json (schema ``smcid.plant/1``), atomically.

    Parameters
    ----------
    plant : PlantDescription
        The described axes.
    path : str or os.PathLike
        The file; ``"-"`` writes to standard output. :func:`load_plant` reads it back.
    """
    save_json(plant.to_dict(), path)


def plant_from_dict(data: Any, *, source: str = "plant") -> PlantDescription:
    """Build a :class:`PlantDescription` from parsed plant.json (``source`` names it in errors).

    Parameters
    ----------
    data : dict
        Parsed plant.json (schema ``smcid.plant/1``).
    source : str
        Name used in error messages (the file path).

    Returns
    -------
    PlantDescription
        Every axis of the plant, in the order given.

    Examples
    --------
    >>> from smcid.smc_design import plant_from_dict
    >>> plant = plant_from_dict({"schema": "smcid.plant/1", "axes": [
    ...     {"name": "slide", "linear": True, "F_min": -9.0, "F_max": 9.0, "qd_max": 0.4,
    ...      "qdd_max": 2.0, "u_max": 10.0, "range": [0.0, 0.5], "force_unit": "N"}]})
    >>> [(a.name, a.F_min, a.F_max) for a in plant.axes]
    [('slide', -9.0, 9.0)]
    """
    doc = read_document(data, schema=SCHEMA, source=source)
    known_keys(doc, ("schema", "comment", "axes"))
    return PlantDescription(axes=read_axes(doc, _axis))


def _axis(entry: Fields) -> PlantAxis:
    return PlantAxis(**_read_axis(entry))


def _read_axis(entry: Fields) -> dict[str, Any]:
    """The validated values of one axis entry, by :class:`PlantAxis` field."""
    known_keys(entry, AXIS_KEYS)
    entry.missing(*REQUIRED_KEYS)
    linear = entry.data["linear"]
    entry.require(isinstance(linear, bool), "linear", linear, "true or false")
    f_min, f_max = entry.number("F_min"), entry.number("F_max")
    entry.require(f_max >= f_min, "F_max", f_max, f">= F_min={f_min}")
    rest = _pair(entry, "F_rest", ordered="<=")
    if rest is not None:
        inside = f_min <= rest[0] and rest[1] <= f_max
        entry.require(inside, "F_rest", list(rest), f"inside [F_min, F_max] = [{f_min}, {f_max}]")
    j_range = _pair(entry, "J_range", ordered="<=")
    if j_range is not None:
        entry.require(j_range[0] > 0, "J_range", list(j_range), "> 0 at both ends")
    span = _pair(entry, "range", ordered="<")
    measurement = _instrument(entry, read_measurement)
    if span is not None and measurement.encoder_step > 0:
        # an encoder coarser than a tenth of the travel cannot hold a position inside it
        step = measurement.encoder_step
        fine = step <= 0.1 * (span[1] - span[0])
        entry.require(fine, "measurement", entry.data["measurement"],
                      f"an encoder step <= a tenth of the range {list(span)}")  # fmt: skip
    return {
        "name": entry.string("name"),
        "linear": linear,
        "F_min": f_min,
        "F_max": f_max,
        "qd_max": entry.number("qd_max", POSITIVE),
        "qdd_max": entry.number("qdd_max", POSITIVE),
        "u_max": entry.number("u_max", POSITIVE, default=None),
        "range": span,
        "force_unit": entry.string("force_unit", default=None),
        "F_rest": rest,
        "J_range": j_range,
        "dF_dq_max": entry.number("dF_dq_max", NONNEGATIVE, default=0.0),
        "measurement": measurement,
        "actuator": _instrument(entry, read_actuator),
    }


def _instrument(entry: Fields, read: Any) -> Any:
    """``read(entry)``, its value errors named by the file, the axis and the object."""
    try:
        return read(entry)
    except DataError as exc:
        message = str(exc)
        if message.startswith(entry.where):
            raise
        key = "measurement" if read is read_measurement else "actuator"
        raise DataError(f"{entry.where}: {key}: {message}") from None


def _pair(entry: Fields, key: str, *, ordered: str) -> tuple[float, float] | None:
    """An optional ``[lo, hi]`` of two finite numbers with ``lo < hi`` or ``lo <= hi``."""
    if key not in entry:
        return None
    value = entry.data[key]
    numbers = [finite_float(v) for v in value] if isinstance(value, list) else []
    if len(numbers) != 2 or None in numbers:
        raise entry.fail(key, value, "[lo, hi]: two finite numbers")
    low, high = numbers
    ok = low < high if ordered == "<" else low <= high
    entry.require(ok, key, value, f"[lo, hi] with lo {ordered} hi")
    return float(low), float(high)


def check_plant_axis_units(axis: PlantAxis, units: dict[str, str], *, where: str) -> None:
    """DataError when the plant axis and the model axis' ``units`` disagree.

    A linear plant axis needs a model whose B is per m (``.../m``), a rotary one per rad; a
    plant ``force_unit`` must be the model's force unit (its Fc unit). Units the model does not
    state are not checked.
    """
    b_unit = units.get("B")
    if b_unit:
        model_length = b_unit.rsplit("/", 1)[-1]
        if model_length in ("m", "rad") and model_length != axis.length_unit:
            kind = "linear" if axis.linear else "rotary"
            raise DataError(
                f"{where}: linear={short_repr(axis.linear)} ({kind}, per {axis.length_unit}) "
                f"does not match the model's B unit {b_unit!r} (per {model_length})"
            )
    force = units.get("Fc") or units.get("offset")
    if axis.force_unit is not None and force and axis.force_unit != force:
        raise DataError(
            f"{where}: force_unit={axis.force_unit!r} does not match the model's force unit "
            f"{force!r}; give F_min/F_max in the model's units"
        )
