"""Options given once for every axis or once per axis, and each axis' output scale.

A multi-axis log is read with one option value for every axis or one per axis, in the order of
the column pairs (docs/commands.md, "Per-axis logs and gains"). Encoder options (counts per
unit, the unit counted) apply to the axes whose output is in counts only, in their order.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from smcid._common.errors import DataError

from ._logs import AxisColumns, OutputScale


def per_axis(option: str, values: Sequence[Any], n_axes: int, which: str = "") -> list[Any]:
    """An option's value for each axis: given once (every axis), once per axis, or not at all.

    Parameters
    ----------
    option : str
        The option's name, for the message (``"--gain"``).
    values : sequence
        The values given (empty: not given).
    n_axes : int
        The number of axes the values are for.
    which : str
        Qualifies the axes counted in the message (``" in counts"``).

    Returns
    -------
    list
        ``n_axes`` values (None for each when none was given).

    Raises
    ------
    DataError
        Neither one value nor one per axis.
    """
    if not values:
        return [None] * n_axes
    if len(values) == 1:
        return [values[0]] * n_axes
    if len(values) != n_axes:
        axes = "axis" if n_axes == 1 else "axes"
        raise DataError(
            f"{option} given {len(values)} times for {n_axes} {axes}{which}: give it once (all of "
            f"them) or once per axis, in the order of the column pairs"
        )
    return list(values)


def output_scales(
    specs: Sequence[AxisColumns],
    units: Sequence[str],
    counts_per_unit: Sequence[float] = (),
    counts_units: Sequence[str] = (),
    *,
    output_kind: str | None = None,
) -> tuple[OutputScale | None, tuple[AxisColumns, ...]]:
    """The output scale of a log's axes: one for all, or each axis its own.

    Parameters
    ----------
    specs : sequence of AxisColumns
        The axes' columns.
    units : sequence of str
        ``--output-unit``: once or once per axis (``rad``, ``deg``, ``m``, ``mm``, ``counts``,
        ...); empty: ``rad``, or ``rad/s`` for a velocity output.
    counts_per_unit : sequence of float
        Encoder counts per unit: once, or once per axis in counts.
    counts_units : sequence of str
        The unit counted (default ``rad``): once, or once per axis in counts.
    output_kind : {"position", "velocity"}, optional
        What the output columns measure (None: detected from the log), for the default unit.

    Returns
    -------
    output : OutputScale or None
        The one scale of every axis, or None when each axis carries its own.
    specs : tuple of AxisColumns
        The axes, each with its own scale (``AxisColumns.output``) when ``output`` is None.

    Raises
    ------
    DataError
        An option given neither once nor once per axis (or per axis in counts).
    """
    units = tuple(units) or (("rad/s" if output_kind == "velocity" else "rad"),)
    counts_units = tuple(counts_units) or ("rad",)
    if len(units) == len(counts_units) == 1 and len(counts_per_unit) <= 1:
        cpu = counts_per_unit[0] if counts_per_unit else None
        return OutputScale(units[0], cpu, counts_units[0]), tuple(specs)
    unit_of = per_axis("--output-unit", units, len(specs))
    counted = [i for i, unit in enumerate(unit_of) if unit == "counts"]
    if not counted:  # the counts options then make each axis' error, as for one axis
        counted = list(range(len(specs)))
    which = " in counts" if len(counted) < len(specs) else ""
    cpu_of = dict(
        zip(counted, per_axis("--counts-per-unit", counts_per_unit, len(counted), which),
            strict=True)
    )  # fmt: skip
    counted_unit_of = dict(
        zip(counted, per_axis("--counts-unit", counts_units, len(counted), which), strict=True)
    )
    scaled = tuple(
        dataclasses.replace(
            spec, output=OutputScale(unit, cpu_of.get(i), counted_unit_of.get(i) or "rad")
        )
        for i, (spec, unit) in enumerate(zip(specs, unit_of, strict=True))
    )
    return None, scaled
