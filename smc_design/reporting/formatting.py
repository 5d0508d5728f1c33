"""Numbers and units as the report prints them.

Every physical number in the report carries its unit, either in its column header or in a
unit column. Axis 3 of the SCARA is prismatic, so its lengths are m where the others' are
rad; :func:`gain_units` gives both.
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


def gain_units(index: int, *, linear: bool | None = None) -> dict[str, str]:
    """Units of every designed quantity of axis ``index`` (0-based) with the input in V.

    Keys: ``c``, ``alpha``, ``beta``, ``gamma``, ``M1`` (M1L, M1S, M1d, MH, ML and the
    centre), ``M2``, ``kp``, ``s`` (ε, the sampled band and Eq. 16's distances D, DH, DL,
    which the design measures in units of s), ``e``, ``F``. ``linear`` says whether the
    axis is linear (a described plant's); by default the SCARA's axis 3 is.
    """
    if linear is None:
        linear = index == LINEAR_AXIS_INDEX
    length = "m" if linear else "rad"
    return {
        "c": "1/s",
        "alpha": f"V/{length}",
        "beta": f"V·s/{length}",
        "gamma": f"V·s²/{length}",
        "M1": "V",
        "M2": f"V/{length}",
        "kp": f"V/{length}",
        "s": f"{length}/s",
        "e": length,
        "F": "N" if linear else "N·m",
    }


def error_unit(index: int) -> tuple[str, float]:
    """The unit the report shows a tracking error of axis ``index`` in, and the factor to it."""
    return ("mm", 1e3) if index == LINEAR_AXIS_INDEX else ("mrad", 1e3)
