"""A plant.json template a user fills in (``smcid plant init --axes slide:linear,arm:rotary``).

Every key of the schema appears with a ``comment`` beside it saying what it is and in which
unit; what only the user knows (the load's range, the rates, the drive limit, the travel, the
encoder) is ``null``, so that an unfilled template is refused naming the key, never designed
with a guess. From an identified model the axis' kind, force unit and inertia are filled in, and
F starts as the identified friction's holding range (stiction at rest, the constant offset),
to which the user adds the process load.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from smcid._common.errors import DataError
from smcid.smc_design.plant._description import SCHEMA

#: The kinds ``--axes name:kind`` takes.
AXIS_KINDS = ("linear", "rotary")


def parse_axes(text: str) -> list[tuple[str, bool]]:
    """``"slide:linear,arm:rotary"`` as ``[("slide", True), ("arm", False)]``.

    Raises
    ------
    DataError
        An entry without ``name:kind``, an unknown kind or a repeated name (names the entry).
    """
    axes: list[tuple[str, bool]] = []
    for entry in (part.strip() for part in text.split(",")):
        name, _, kind = entry.partition(":")
        if not name or kind not in AXIS_KINDS:
            raise DataError(
                f"axes entry {entry!r} must be name:kind with kind one of {', '.join(AXIS_KINDS)}"
            )
        if name in (n for n, _ in axes):
            raise DataError(f"axes: {name!r} is given twice")
        axes.append((name, kind == "linear"))
    return axes


def plant_template(axes: Sequence[tuple[str, bool]], model: Any = None) -> dict[str, Any]:
    """The template document: ``axes`` as (name, linear), filled from ``model`` where it has the
    axis (an :class:`~smcid.identify._model.IdentifiedModel`; its kind then wins)."""
    out: dict[str, Any] = {
        "schema": SCHEMA,
        "comment": "Fill in every null (see README 'Your own machine'); forces in the model's "
        "units, positions in m (linear) or rad (rotary). smcid design --plant refuses a null "
        "or a misspelt key by name.",
        "axes": [_axis(name, linear, model) for name, linear in axes],
    }
    return out


def _axis(name: str, linear: bool, model: Any) -> dict[str, Any]:
    identified = None
    if model is not None and name in model.names:
        identified = model.axis(name)
        linear = str(identified.units.get("B", "")).endswith("/m")
    length = "m" if linear else "rad"
    force = "N" if linear else "N*m"
    entry: dict[str, Any] = {
        "name": name,
        "comment": f"{'linear' if linear else 'rotary'} axis: positions in {length}",
        "linear": linear,
        "F_min": None,
        "F_max": None,
        "qd_max": None,
        "qdd_max": None,
        "u_max": None,
        "range": None,
        "force_unit": force,
        "J_range": None,
        "measurement": {
            "comment": f"encoder_step in {length} (or counts_per_unit per {length}); "
            "velocity_filter_hz of the drive's velocity filter or null; delay_samples of the "
            "reading",
            "encoder_step": None,
            "velocity_filter_hz": None,
            "delay_samples": 0,
        },
        "actuator": {
            "comment": "resolution of the command (input units, 0 for none); bandwidth_hz of "
            "the current loop or null; delay_samples of the command",
            "resolution": 0.0,
            "bandwidth_hz": None,
            "delay_samples": 0,
        },
    }
    if identified is not None:
        force = identified.units.get("Fc") or force
        entry["force_unit"] = force
        low, high = identified.friction_curve().holding_range()
        entry["F_min"], entry["F_max"] = float(low), float(high)
        entry["J_range"] = [float(identified.J), float(identified.J)]
        entry["comment"] += (
            f"; from model axis {name!r}: F is its friction's holding range (add the process "
            f"load, {force}), J_range its identified J (widen it to the load range)"
        )
    return entry
