"""One model from per-axis models identified from separate logs (``smcid merge``).

Each axis of a robot is often excited and logged on its own while the others are held, so each
log gives a model.json with one axis. A gain design needs them in one file. The axes are taken
in the order given; two axes of the same name, or axes whose parameters are in different force
units (physical parameters beside parameters per unit input, or per volt beside per ampere),
cannot be merged: a design would mix them silently.
"""

from __future__ import annotations

from collections.abc import Sequence

from smcid._common.errors import DataError

from ._model import IdentifiedModel

#: Force units of physical parameters (a known drive gain k): rotary and linear axes.
PHYSICAL_FORCE_UNITS = ("N*m", "N")


def force_basis(units: dict[str, str]) -> str:
    """What an axis' parameters are in: ``"physical"`` or ``"per <input unit>"``.

    A rotary axis in N·m and a linear one in N are both physical (a SCARA mixes them); per
    unit input, the force unit is the input's (V, A, ...).
    """
    unit = units.get("Fc", "")
    return "physical" if unit in PHYSICAL_FORCE_UNITS else f"per {unit or '?'}"


def merge_models(models: Sequence[tuple[str, IdentifiedModel]]) -> IdentifiedModel:
    """The axes of several models, in order, as one model.

    Parameters
    ----------
    models : sequence of (source, IdentifiedModel)
        Each model with the name used in messages (its file path).

    Returns
    -------
    IdentifiedModel
        The axes of every model, in the order given.

    Raises
    ------
    DataError
        No model, a duplicate axis name (both sources named), or mixed force units.
    """
    if not models:
        raise DataError("merge needs at least one model")
    seen: dict[str, str] = {}
    bases: dict[str, str] = {}
    axes = []
    for source, model in models:
        for axis in model.axes:
            if axis.name in seen:
                raise DataError(
                    f"axis {axis.name!r} is in both {seen[axis.name]} and {source}; "
                    f"rename one (identify --axis NAME) or leave one file out"
                )
            seen[axis.name] = source
            bases.setdefault(force_basis(axis.units), f"{axis.name!r} ({source})")
            axes.append(axis)
    if len(bases) > 1:
        listed = "; ".join(f"{basis}: axis {where}" for basis, where in bases.items())
        raise DataError(
            f"the axes' parameters are in different force units ({listed}); identify every "
            f"axis with its drive gain (--gain) or every axis without, with one input unit"
        )
    return IdentifiedModel(axes=tuple(axes))
