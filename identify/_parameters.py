"""The estimated parameters of one axis, ``J q'' + B q' + Fc sign(q') + offset = k u``.

One type for every place that carries them: the estimators return it, a model.json axis holds
it, a gain design records the values it started from, and the demo scores it against the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from smcid._common.errors import DataError
from smcid._common.jsonio import Bound, Fields

#: The parameter names, in file order; each has a ``<name>_stderr`` beside it.
PARAMETER_NAMES = ("J", "B", "Fc", "offset")
#: Largest size of a parameter or standard error read from a file (in its own unit): far
#: beyond any axis, and small enough that the design's products stay in the float range.
MAX_PARAMETER = 1e12
#: A standard error read from a file: null (undefined) or a finite number >= 0.
STDERR = Bound(lambda v: 0 <= v <= MAX_PARAMETER, f">= 0 or null (and at most {MAX_PARAMETER:g})")
#: J and B of a real axis; a model with J <= 0 or B <= 0 never reaches a design.
PHYSICAL = Bound(
    lambda v: v > 0,
    "> 0 (not physical: the input and output of the identified log had opposite signs, "
    "or --output-kind or the sign of --gain was wrong)",
)
#: Fc and offset: any sign, bounded in size.
BOUNDED = Bound(lambda v: abs(v) <= MAX_PARAMETER, f"at most {MAX_PARAMETER:g} in size")


@dataclass(frozen=True)
class ParameterEstimate:
    """J, B, Fc and offset of one axis with their one-sigma standard errors.

    Attributes
    ----------
    J : float
        Inertia, kg·m² (kg on a linear axis); per unit input when k = 1.
    B : float
        Viscous damping, N·m·s/rad (N·s/m).
    Fc, offset : float
        Coulomb friction level and constant force, N·m (N); 0 when not fitted.
    J_stderr, B_stderr, Fc_stderr, offset_stderr : float or None
        One-sigma standard errors in the unit of their parameter; None where undefined (not
        fitted, or unknown).
    """

    J: float
    B: float
    Fc: float = 0.0
    offset: float = 0.0
    J_stderr: float | None = None
    B_stderr: float | None = None
    Fc_stderr: float | None = None
    offset_stderr: float | None = None

    @property
    def tau_s(self) -> float:
        """Mechanical time constant J/B, s."""
        return self.J / self.B

    def stderr(self, name: str) -> float | None:
        """The standard error of parameter ``name`` (one of :data:`PARAMETER_NAMES`)."""
        return getattr(self, f"{name}_stderr")

    def relative_stderr(self, name: str) -> float | None:
        """``stderr / |value|`` of parameter ``name``; None when either is unknown or zero."""
        value, error = getattr(self, name), self.stderr(name)
        if error is None or value == 0:
            return None
        return error / abs(value)

    def check_finite(self, axis: str) -> None:
        """DataError unless every value and every known standard error is finite.

        A model file holds finite numbers or null only, so an estimate that left the float
        range must fail here rather than turn into a null.
        """
        for name in PARAMETER_NAMES:
            value = getattr(self, name)
            if not math.isfinite(value):
                raise DataError(f"axis {axis!r}: the estimate {name}={value} is not finite")
        for name in PARAMETER_NAMES:
            error = self.stderr(name)
            if error is not None and not math.isfinite(error):
                raise DataError(
                    f"axis {axis!r}: the standard error {name}_stderr={error} is not finite"
                )

    def to_dict(self) -> dict[str, float | None]:
        """``{"J", "J_stderr", "B", "B_stderr", "Fc", "Fc_stderr", "offset", "offset_stderr"}``."""
        out: dict[str, float | None] = {}
        for name in PARAMETER_NAMES:
            out[name] = float(getattr(self, name))
            out[f"{name}_stderr"] = finite_or_none(self.stderr(name))
        return out

    @classmethod
    def from_fields(cls, fields: Fields, *, names: tuple[str, ...] = PARAMETER_NAMES) -> Any:
        """Read the parameters ``names`` (and their stderrs) from a JSON object.

        J and B must be > 0 (:data:`PHYSICAL`); standard errors >= 0 or null. Parameters not
        in ``names`` take their defaults (Fc = offset = 0, stderr None). An absent
        ``<name>_stderr`` is null.
        """
        values: dict[str, Any] = {}
        for name in names:
            value = fields.number(name, PHYSICAL if name in ("J", "B") else None)
            fields.require(BOUNDED.test(value), name, value, BOUNDED.rule)
            values[name] = value
            values[f"{name}_stderr"] = fields.number(
                f"{name}_stderr", STDERR, default=None, nullable=True
            )
        return cls(**values)


def _parameter(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.parameters, name), doc=doc)


class ParameterView:
    """Read-only attributes ``J``, ``B``, ``Fc``, ``offset`` (and stderrs) of ``self.parameters``.

    A class that carries a :class:`ParameterEstimate` in its field ``parameters`` (an axis
    model, an estimator's result) mixes this in so that readers write ``axis.J``. The values
    live once, in the estimate: a copy of its fields would be a second type for the same
    concept, and every new parameter would have to be added to each copy.
    """

    parameters: ParameterEstimate

    J = _parameter("J", "Inertia, kg·m² (kg); per unit input when k = 1.")
    B = _parameter("B", "Viscous damping, N·m·s/rad (N·s/m).")
    Fc = _parameter("Fc", "Coulomb friction level, N·m (N); 0 when not fitted.")
    offset = _parameter("offset", "Constant force, N·m (N); 0 when not fitted.")
    J_stderr = _parameter("J_stderr", "Standard error of J, or None.")
    B_stderr = _parameter("B_stderr", "Standard error of B, or None.")
    Fc_stderr = _parameter("Fc_stderr", "Standard error of Fc, or None.")
    offset_stderr = _parameter("offset_stderr", "Standard error of offset, or None.")

    @property
    def tau_s(self) -> float:
        """Mechanical time constant J/B, s."""
        return self.parameters.tau_s


def finite_or_none(value: float | None) -> float | None:
    """``float(value)``, or None for None and for a non-finite value (JSON has no NaN)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None
