"""The sensor and the actuator between a control law and one axis (plant.json ``measurement``
and ``actuator``; docs/method.md §9.13-§9.14).

A law never sees the axis itself: it reads an encoder and commands a drive. Per axis,

* :class:`Measurement`: the position is read in steps of ``encoder_step`` (rad or m; 0 for an
  ideal reading), the velocity by the backward difference of the readings, optionally through a
  first-order low-pass at ``velocity_filter_hz``, and both arrive ``delay_samples`` samples late;
* :class:`Actuator`: the command is rounded to ``resolution`` (input units; a DAC step or a
  current-command LSB), reaches the axis ``delay_samples`` samples late and through a first-order
  current loop of bandwidth ``bandwidth_hz`` (none when None). Saturation is the axis' ``u_max``.

Both are frozen dataclasses with ``to_dict()``; :func:`read_measurement` and :func:`read_actuator`
read their plant.json objects strictly (unknown keys and wrong types are one-line errors naming
the key).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from smcid._common.errors import DataError
from smcid._common.jsonio import NONNEGATIVE, POSITIVE, Bound, Fields

#: Largest delay a description may state, samples (beyond it no sliding-mode law is meaningful).
MAX_DELAY_SAMPLES = 10
_DELAY = Bound(lambda v: 0 <= v <= MAX_DELAY_SAMPLES, f"in [0, {MAX_DELAY_SAMPLES}]")
MEASUREMENT_KEYS = (
    "comment",
    "encoder_step",
    "counts_per_unit",
    "velocity_filter_hz",
    "delay_samples",
)
ACTUATOR_KEYS = ("comment", "resolution", "bandwidth_hz", "delay_samples")


def known_keys(fields: Fields, keys: tuple[str, ...]) -> None:
    """DataError naming every key of ``fields`` that is not in ``keys`` (a misspelt limit must
    not be ignored), and listing the valid ones; a ``comment`` (for the reader, ignored) must
    be a string."""
    unknown = [key for key in fields.data if key not in keys]
    if unknown:
        raise DataError(
            f"{fields.where}: unknown key(s) {', '.join(map(repr, unknown))}; "
            f"valid: {', '.join(keys)}"
        )
    if "comment" in fields.data:
        comment = fields.data["comment"]
        fields.require(isinstance(comment, str), "comment", comment, "a string")


def _check(name: str, value: float, ok: bool, rule: str) -> None:
    if not ok:
        raise DataError(f"{name}={value!r} must be {rule}")


@dataclass(frozen=True)
class Measurement:
    """How a law reads one axis (module notes).

    Attributes
    ----------
    encoder_step : float
        Position resolution, rad (m), >= 0; 0 for an ideal reading.
    velocity_filter_hz : float or None
        Cut-off of a first-order low-pass on the differenced velocity, Hz; None: none.
    delay_samples : int
        Samples between the reading and its use by the law, in [0, MAX_DELAY_SAMPLES].
    """

    encoder_step: float = 0.0
    velocity_filter_hz: float | None = None
    delay_samples: int = 0

    def __post_init__(self) -> None:
        step = float(self.encoder_step)
        _check("encoder_step", step, math.isfinite(step) and step >= 0, "finite and >= 0")
        cutoff = self.velocity_filter_hz
        if cutoff is not None:
            ok = math.isfinite(cutoff) and cutoff > 0
            _check("velocity_filter_hz", cutoff, ok, "finite and > 0")
        delay = self.delay_samples
        ok = not isinstance(delay, bool) and isinstance(delay, int) and _DELAY.test(delay)
        _check("delay_samples", delay, ok, f"an integer {_DELAY.rule}")
        object.__setattr__(self, "encoder_step", step)

    @property
    def ideal(self) -> bool:
        """True when the law reads the true state."""
        return self.encoder_step == 0 and self.velocity_filter_hz is None and not self.delay_samples

    def lag_samples(self, ts_s: float) -> float:
        """The reading's lag in samples: the delay plus the filter's time constant / Ts."""
        lag = float(self.delay_samples)
        if self.velocity_filter_hz is not None:
            lag += 1.0 / (2.0 * math.pi * self.velocity_filter_hz * ts_s)
        return lag

    def to_dict(self) -> dict[str, Any]:
        """The plant.json ``measurement`` object (the filter only when there is one)."""
        out: dict[str, Any] = {"encoder_step": self.encoder_step}
        if self.velocity_filter_hz is not None:
            out["velocity_filter_hz"] = float(self.velocity_filter_hz)
        out["delay_samples"] = int(self.delay_samples)
        return out


@dataclass(frozen=True)
class Actuator:
    """How a law's command reaches one axis (module notes).

    Attributes
    ----------
    resolution : float
        Command step, input units, >= 0; 0 for a continuous command.
    bandwidth_hz : float or None
        Bandwidth of the drive's current (torque) loop as a first-order lag, Hz; None: instant.
    delay_samples : int
        Samples between the command and the drive applying it, in [0, MAX_DELAY_SAMPLES].
    """

    resolution: float = 0.0
    bandwidth_hz: float | None = None
    delay_samples: int = 0

    def __post_init__(self) -> None:
        step = float(self.resolution)
        _check("resolution", step, math.isfinite(step) and step >= 0, "finite and >= 0")
        if self.bandwidth_hz is not None:
            ok = math.isfinite(self.bandwidth_hz) and self.bandwidth_hz > 0
            _check("bandwidth_hz", self.bandwidth_hz, ok, "finite and > 0")
        delay = self.delay_samples
        ok = not isinstance(delay, bool) and isinstance(delay, int) and _DELAY.test(delay)
        _check("delay_samples", delay, ok, f"an integer {_DELAY.rule}")
        object.__setattr__(self, "resolution", step)

    @property
    def ideal(self) -> bool:
        """True when the command is applied at once and exactly."""
        return self.resolution == 0 and self.bandwidth_hz is None and not self.delay_samples

    def lag_samples(self, ts_s: float) -> float:
        """The command's lag in samples: the delay plus the current loop's time constant / Ts."""
        lag = float(self.delay_samples)
        if self.bandwidth_hz is not None:
            lag += 1.0 / (2.0 * math.pi * self.bandwidth_hz * ts_s)
        return lag

    def to_dict(self) -> dict[str, Any]:
        """The plant.json ``actuator`` object (the bandwidth only when there is one)."""
        out: dict[str, Any] = {"resolution": self.resolution}
        if self.bandwidth_hz is not None:
            out["bandwidth_hz"] = float(self.bandwidth_hz)
        out["delay_samples"] = int(self.delay_samples)
        return out


def read_measurement(entry: Fields) -> Measurement:
    """The optional ``measurement`` object of a plant axis (absent: ideal; a null filter: none).

    ``encoder_step`` (rad or m) or ``counts_per_unit`` (counts per rad or per m), not both.
    """
    sub = entry.obj("measurement", default=None)
    if sub is None:
        return Measurement()
    known_keys(sub, MEASUREMENT_KEYS)
    if "encoder_step" in sub and "counts_per_unit" in sub:
        raise DataError(f"{sub.where}: give encoder_step or counts_per_unit, not both")
    step = sub.number("encoder_step", NONNEGATIVE, default=0.0)
    counts = sub.number("counts_per_unit", POSITIVE, default=None)
    if counts is not None:
        step = 1.0 / counts
    return Measurement(
        encoder_step=step,
        velocity_filter_hz=sub.number("velocity_filter_hz", POSITIVE, default=None, nullable=True),
        delay_samples=sub.integer("delay_samples", _DELAY, default=0),
    )


def read_actuator(entry: Fields) -> Actuator:
    """The optional ``actuator`` object of a plant axis (absent: ideal; a null bandwidth: none)."""
    sub = entry.obj("actuator", default=None)
    if sub is None:
        return Actuator()
    known_keys(sub, ACTUATOR_KEYS)
    return Actuator(
        resolution=sub.number("resolution", NONNEGATIVE, default=0.0),
        bandwidth_hz=sub.number("bandwidth_hz", POSITIVE, default=None, nullable=True),
        delay_samples=sub.integer("delay_samples", _DELAY, default=0),
    )


def lag_rho_limit(lag_samples: float) -> float:
    """The largest share of the dead-beat gain that keeps a loop with ``lag_samples`` of lag
    free of oscillation (real poles).

    ``z^d (z - 1) + a = 0`` has a real double root at ``z = d/(d + 1)`` for
    ``a = d^d / (d + 1)^(d + 1)`` (1 at d = 0, 1/4 at d = 1); a first-order lag of time constant
    τ counts as ``d = τ/Ts`` (its low-frequency phase), an approximation the validation checks.
    """
    d = float(lag_samples)
    if d <= 0:
        return 1.0
    return d**d / (d + 1.0) ** (d + 1.0)
