"""The position controller of a closed-loop log, described once (docs/identification.md).

The consistent closed-loop estimator (:mod:`smcid.identify._idim_iv`) simulates the current
model in the same loop as the log, driven by the logged reference through this controller. One
discrete law covers the usual drives, evaluated at every sample n (Ts = 1/fs)::

    e[n] = r[n] - y[n]
    u[n] = sat( kp e[n] + ki Ts sum_{m <= n} e[m] + kd (w dr[n] - dy[n]) ),   delayed by d samples

with ``dy`` the controller's velocity estimate of the measured position y (``dr`` the same of
the reference r), ``w = 1`` for a derivative on the error and 0 for one on the measurement, and
``sat`` the drive's saturation to ``[u_min, u_max]``. The velocity estimates:

- ``difference``: ``(y[n] - y[n-1]) fs``;
- ``two-tap``: ``(y[n] - y[n-2]) fs / 2`` (the mean of the last two differences);
- ``lowpass``: the difference through a first-order low-pass at ``velocity_hz``,
  ``v[n] = a v[n-1] + (1 - a) (y[n] - y[n-1]) fs`` with ``a = exp(-2 pi velocity_hz / fs)``.

Before the log's first sample the signals are taken at their first value (no startup kick) and
the integral at 0; the integral is not clamped at saturation. A cascade of a proportional
position loop ``kp_pos`` (1/s) around a proportional velocity loop ``kv``,
``u = kv (kp_pos (r - y) - dy)``, is the same law with ``kp = kv kp_pos``, ``kd = kv`` and the
derivative on the measurement.

A controller is given as a small JSON file (schema ``smcid.controller/1``) or inline as
``pid:kp=...,kd=...`` / ``cascade:kp=...,kv=...`` (:func:`parse_controller`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.jsonio import Fields, read_document, read_json

SCHEMA = "smcid.controller/1"
#: The controller's velocity estimates (see the module notes).
VELOCITY_ESTIMATES = ("difference", "two-tap", "lowpass")
#: Where the derivative term acts: on the measurement only, or on the error.
DERIVATIVE_ON = ("measurement", "error")
#: The forms a controller can be written in.
FORMS = ("pid", "cascade")
#: Largest controller delay accepted, samples.
MAX_DELAY_SAMPLES = 100
#: Keys of each form (inline or in the JSON file), besides ``form``.
_COMMON = ("velocity", "velocity_hz", "derivative", "u_min", "u_max", "saturation", "delay_samples")
_FORM_KEYS = {
    "pid": ("kp", "ki", "kd", *_COMMON),
    "cascade": ("kp", "kv", *_COMMON),
}
#: Size of :meth:`Controller.kernel_vector`.
KERNEL_SIZE = 9


@dataclass(frozen=True)
class Controller:
    """A discrete PID position controller with a velocity estimate and a saturation.

    Attributes
    ----------
    kp : float
        Proportional gain, input unit per rad (per m on a linear axis).
    ki : float
        Integral gain, input unit per rad·s (m·s).
    kd : float
        Derivative gain, input unit per rad/s (m/s).
    derivative : str
        ``"measurement"`` (``-kd dy``) or ``"error"`` (``kd (dr - dy)``).
    velocity : str
        The velocity estimate, one of :data:`VELOCITY_ESTIMATES`.
    velocity_hz : float or None
        Corner of the ``"lowpass"`` estimate, Hz (None for the others).
    u_min, u_max : float
        Saturation of the output, input unit (infinite: none).
    delay_samples : int
        Samples between the measurement and the output that uses it (0: the same sample).
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    derivative: str = "measurement"
    velocity: str = "difference"
    velocity_hz: float | None = None
    u_min: float = -math.inf
    u_max: float = math.inf
    delay_samples: int = 0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise DataError(f"controller {name}={value!r} must be a finite number")
        if self.kp == 0.0 and self.ki == 0.0 and self.kd == 0.0:
            raise DataError("controller gains kp, ki and kd are all 0: no loop to simulate")
        if self.derivative not in DERIVATIVE_ON:
            raise DataError(
                f"controller derivative={self.derivative!r} must be one of "
                f"{', '.join(DERIVATIVE_ON)}"
            )
        if self.velocity not in VELOCITY_ESTIMATES:
            raise DataError(
                f"controller velocity={self.velocity!r} must be one of "
                f"{', '.join(VELOCITY_ESTIMATES)}"
            )
        if self.velocity == "lowpass":
            hz = self.velocity_hz
            if hz is None or not (math.isfinite(hz) and hz > 0):
                raise DataError(
                    f"controller velocity='lowpass' needs velocity_hz > 0 (Hz), got {hz!r}"
                )
        elif self.velocity_hz is not None:
            raise DataError(
                f"controller velocity_hz={self.velocity_hz!r} applies to velocity='lowpass' "
                f"only, not {self.velocity!r}"
            )
        if math.isnan(self.u_min) or math.isnan(self.u_max) or not self.u_min < self.u_max:
            raise DataError(
                f"controller saturation u_min={self.u_min!r} must be below u_max={self.u_max!r}"
            )
        if not 0 <= self.delay_samples <= MAX_DELAY_SAMPLES:
            raise DataError(
                f"controller delay_samples={self.delay_samples!r} must be in "
                f"[0, {MAX_DELAY_SAMPLES}]"
            )

    def check_rate(self, fs_hz: float) -> None:
        """DataError when the low-pass velocity estimate's corner is not below fs/2."""
        if self.velocity == "lowpass" and not self.velocity_hz < 0.5 * fs_hz:
            raise DataError(
                f"controller velocity_hz={self.velocity_hz:g} must be below fs/2 = "
                f"{0.5 * fs_hz:g} Hz"
            )

    def velocity_estimate(self, position: np.ndarray, fs_hz: float) -> np.ndarray:
        """The controller's velocity estimate of ``position`` (rad or m), rad/s or m/s."""
        y = np.asarray(position, dtype=float)
        first = np.diff(y, prepend=y[:1]) * fs_hz
        if self.velocity == "difference":
            return first
        if self.velocity == "two-tap":
            # (y[n] - y[n-2]) / 2 Ts, with y[-1] = y[-2] = y[0]
            return 0.5 * (first + np.concatenate([[0.0], first[:-1]]))
        from scipy import signal  # about 1 s to import: only for this estimate

        a = math.exp(-2.0 * math.pi * float(self.velocity_hz) / fs_hz)
        return signal.lfilter([1.0 - a], [1.0, -a], first)

    def output(self, reference: np.ndarray, position: np.ndarray, fs_hz: float) -> np.ndarray:
        """The controller's output u (input unit) for a measured ``position`` and ``reference``
        (rad or m, same length), as the loop would have computed it at every sample."""
        self.check_rate(fs_hz)
        r = np.asarray(reference, dtype=float)
        y = np.asarray(position, dtype=float)
        error = r - y
        u = self.kp * error
        if self.ki:
            u = u + self.ki * np.cumsum(error) / fs_hz
        if self.kd:
            derivative = -self.velocity_estimate(y, fs_hz)
            if self.derivative == "error":
                derivative = derivative + self.velocity_estimate(r, fs_hz)
            u = u + self.kd * derivative
        u = np.clip(u, self.u_min, self.u_max)
        d = self.delay_samples
        if d:
            # Before the first output the drive holds the first one.
            u = np.concatenate([np.full(min(d, u.size), u[0]), u[: u.size - d]])
        return u

    def kernel_vector(self, fs_hz: float) -> np.ndarray:
        """The law as one float vector for the compiled loop (:mod:`smcid.identify._loop_sim`):
        kp, ki Ts, kd, on-error flag, velocity kind (0, 1, 2), low-pass a, u_min, u_max, delay."""
        self.check_rate(fs_hz)
        a = 0.0
        if self.velocity == "lowpass":
            a = math.exp(-2.0 * math.pi * float(self.velocity_hz) / fs_hz)
        return np.array(
            [
                self.kp,
                self.ki / fs_hz,
                self.kd,
                1.0 if self.derivative == "error" else 0.0,
                float(VELOCITY_ESTIMATES.index(self.velocity)),
                a,
                self.u_min,
                self.u_max,
                float(self.delay_samples),
            ]
        )

    def to_dict(self) -> dict[str, Any]:
        """The controller as its JSON file holds it (the pid form; no saturation: null)."""
        return {
            "schema": SCHEMA,
            "form": "pid",
            "kp": self.kp,
            "ki": self.ki,
            "kd": self.kd,
            "derivative": self.derivative,
            "velocity": self.velocity,
            "velocity_hz": self.velocity_hz,
            "u_min": self.u_min if math.isfinite(self.u_min) else None,
            "u_max": self.u_max if math.isfinite(self.u_max) else None,
            "delay_samples": self.delay_samples,
        }


def controller_from_dict(data: Any, *, source: str = "controller") -> Controller:
    """A :class:`Controller` from a parsed ``smcid.controller/1`` document.

    Raises
    ------
    DataError
        Wrong schema, an unknown form or key, or a value out of range (named with ``source``).
    """
    doc = read_document(data, schema=SCHEMA, source=source)
    form = doc.string("form", choices=FORMS, default="pid")
    values = {key: value for key, value in doc.data.items() if key not in ("schema", "form")}
    return _build(form, values, doc)


def load_controller(path: str | Path) -> Controller:
    """Read a controller JSON file (schema ``smcid.controller/1``).

    Raises
    ------
    DataError
        Unreadable, or not a valid controller (the message names the file and key).
    """
    return controller_from_dict(read_json(path), source=str(path))


def parse_controller(text: str) -> Controller:
    """A controller from a JSON file's path or an inline description.

    Inline: ``FORM:key=value,key=value`` with FORM ``pid`` (keys ``kp``, ``ki``, ``kd``) or
    ``cascade`` (``kp`` of the position loop, 1/s, and ``kv`` of the velocity loop); both
    take ``velocity`` (one of :data:`VELOCITY_ESTIMATES`), ``velocity_hz``, ``derivative``,
    ``u_min``, ``u_max`` or ``saturation`` (``u`` within +/- it) and ``delay_samples``.
    Example: ``cascade:kp=160.18,kv=243.45,velocity=two-tap,saturation=10``.

    Parameters
    ----------
    text : str
        A path to a controller JSON file, or the inline description above.

    Returns
    -------
    Controller
        The controller: its form, gains, velocity estimate, saturation and delay.

    Raises
    ------
    DataError
        A malformed description, an unknown key, or a value out of range.
    """
    form, sep, rest = text.partition(":")
    if not sep or form.strip() not in FORMS:
        if Path(text).suffix.lower() == ".json" or Path(text).is_file():
            return load_controller(text)
        raise DataError(
            f"controller {text!r} must be a JSON file or FORM:key=value,... with FORM one of "
            f"{', '.join(FORMS)} (e.g. pid:kp=400,kd=12,velocity=difference)"
        )
    values: dict[str, Any] = {}
    for item in filter(None, (part.strip() for part in rest.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise DataError(f"controller item {item!r} must be key=value")
        if key in values:
            raise DataError(f"controller key {key!r} given twice")
        value = value.strip()
        if key in ("velocity", "derivative"):
            values[key] = value
            continue
        try:
            values[key] = int(value) if key == "delay_samples" else float(value)
        except ValueError:
            raise DataError(f"controller {key}={value!r} must be a number") from None
    return _build(form.strip(), values, Fields(values, f"controller {text!r}"))


def _build(form: str, values: dict[str, Any], fields: Fields) -> Controller:
    """The controller of ``form`` from its key/value pairs (``fields`` reads them with checks)."""
    unknown = sorted(set(values) - set(_FORM_KEYS[form]))
    if unknown:
        raise DataError(
            f"{fields.where}: unknown key(s) {', '.join(unknown)} for form {form!r}; known: "
            f"{', '.join(_FORM_KEYS[form])}"
        )
    if "saturation" in values and ("u_min" in values or "u_max" in values):
        raise DataError(f"{fields.where}: give saturation or u_min/u_max, not both")
    limit = fields.number("saturation", default=None, nullable=True)
    if limit is not None and not limit > 0:
        raise fields.fail("saturation", limit, "> 0 (u within +/- saturation)")
    u_min = fields.number("u_min", default=None, nullable=True)
    u_max = fields.number("u_max", default=None, nullable=True)
    common = {
        "derivative": fields.string("derivative", choices=DERIVATIVE_ON, default="measurement"),
        "velocity": fields.string("velocity", choices=VELOCITY_ESTIMATES, default="difference"),
        "velocity_hz": fields.number("velocity_hz", default=None, nullable=True),
        "u_min": -limit if limit is not None else -math.inf if u_min is None else u_min,
        "u_max": limit if limit is not None else math.inf if u_max is None else u_max,
        "delay_samples": fields.integer("delay_samples", default=0),
    }
    if form == "cascade":
        fields.missing("kp", "kv")
        kp, kv = fields.number("kp"), fields.number("kv")
        if common["derivative"] != "measurement":
            raise DataError(
                f"{fields.where}: a cascade's velocity loop acts on the measurement "
                f"(derivative='measurement'), not {common['derivative']!r}"
            )
        return Controller(kp=kv * kp, kd=kv, **common)
    return Controller(
        kp=fields.number("kp", default=0.0),
        ki=fields.number("ki", default=0.0),
        kd=fields.number("kd", default=0.0),
        **common,
    )
