"""Numbers and units as the report prints them.

Every physical number in the report carries its unit, either in its column header or in a
unit column. Axis 3 of the SCARA is prismatic, so its lengths are m where the others' are
rad, and each axis' input (the controller output u) is in its drive's unit (V, A, N·m, N);
:func:`gain_units` gives them.
"""

from __future__ import annotations

import math
from typing import Any

#: Index of the SCARA's prismatic axis (positions in m, forces in N).
LINEAR_AXIS_INDEX = 2


def fmt(value: Any, digits: int = 4) -> str:
    """``value`` with ``digits`` significant digits; "–" for None or a non-finite number.

    Values from 10**(digits - 1) up to a million are rounded to an integer rather than
    written with an exponent (1021, not 1.02e+03).
    """
    if value is None:
        return "–"
    value = float(value)
    if not math.isfinite(value):
        return "–"
    if 10.0 ** (digits - 1) <= abs(value) < 1e6:
        return f"{value:.0f}"
    return f"{value:.{digits}g}"


def percent(fraction: Any, digits: int = 3) -> str:
    """A fraction as a percentage (no % sign: the header says it)."""
    return "–" if fraction is None else fmt(100.0 * float(fraction), digits)


def interval(value: float, stderr: float | None, *, z: float = 1.96) -> str:
    """``value ± z·stderr`` (a 95 % interval by default); the bare value without a stderr."""
    if stderr is None:
        return fmt(value)
    return f"{fmt(value)} ± {fmt(z * stderr, 2)}"


def pretty_unit(unit: str | None) -> str:
    """A model.json unit for reading: ``kg*m^2`` -> ``kg·m²``, ``N*m*s/rad`` -> ``N·m·s/rad``."""
    return (unit or "").replace("*", "·").replace("^2", "²").replace("^3", "³")


def ratio(numerator: float, denominator: float) -> float:
    """numerator / denominator, or inf (0 / 0 gives 1: equal)."""
    if denominator != 0.0:
        return numerator / denominator
    return 1.0 if numerator == 0.0 else math.inf


def times(value: float) -> str:
    """A ratio as ``13×``, ``8.0×`` or ``0.50×``."""
    if not math.isfinite(value):
        return "∞×"
    if value >= 10:
        return f"{value:.0f}×"
    return f"{value:.1f}×" if value >= 1 else f"{value:.2f}×"


def gain_units(
    index: int,
    *,
    linear: bool | None = None,
    input_unit: str = "V",
    per_unit_input: bool = False,
) -> dict[str, str]:
    """Units of every designed quantity of axis ``index`` (0-based) with the input in
    ``input_unit`` (the drive's: V, A, N*m or N; model.json's and gains.json's
    ``input_unit``).

    Keys: ``c``, ``alpha``, ``beta``, ``gamma``, ``M1`` (M1L, M1S, M1d, MH, ML and the
    centre), ``M2``, ``kp``, ``s`` (ε, the sampled band and Eq. 16's distances D, DH, DL,
    which the design measures in units of s), ``e``, ``u`` (the controller output), ``F``
    (the disturbance: units of k·u, the input's when ``per_unit_input``, else N or N·m).
    ``linear`` says whether the axis is linear (a described plant's); by default the
    SCARA's axis 3 is.
    """
    if linear is None:
        linear = index == LINEAR_AXIS_INDEX
    length = "m" if linear else "rad"
    u = pretty_unit(input_unit)
    return {
        "c": "1/s",
        "alpha": f"{u}/{length}",
        "beta": f"{u}·s/{length}",
        "gamma": f"{u}·s²/{length}",
        "M1": u,
        "M2": f"{u}/{length}",
        "kp": f"{u}/{length}",
        "s": f"{length}/s",
        "e": length,
        "u": u,
        "F": u if per_unit_input else ("N" if linear else "N·m"),
    }


def axis_gain_units(index: int, axis: Any, *, linear: bool | None = None) -> dict[str, str]:
    """:func:`gain_units` of a designed axis (an ``AxisGains``): its ``input_unit``, and
    per unit input when ``k == 1`` (its forces then in the input's unit)."""
    return gain_units(
        index,
        linear=linear,
        input_unit=getattr(axis, "input_unit", "V"),
        per_unit_input=float(axis.k) == 1.0,
    )


def error_unit(index: int) -> tuple[str, float]:
    """The unit the report shows a tracking error of axis ``index`` in, and the factor to it."""
    return ("mm", 1e3) if index == LINEAR_AXIS_INDEX else ("mrad", 1e3)
