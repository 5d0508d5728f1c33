"""The reciprocating protocol: a test signal played while the axis strokes back and forth.

A joint with a limited range cannot run the velocity-biased protocol (one direction for the whole
measurement), and one with stiction cannot be identified while it sticks. Here the user's own
position loop tracks a reference ``q_ref`` that strokes back and forth inside ``[0, stroke]``
(relative to where the axis starts) at a constant speed, and the test signal (an OATSP) is added
to the drive input of that loop. Its periods are placed inside the constant-velocity parts of the
strokes so that the velocity keeps one sign within every analysed period: Coulomb friction and any
offset are then constant forces per stroke direction, and the linear response can be measured
free of them.

Timeline (all strokes alike, the odd ones mirrored). Stroke j starts at ``j * stroke_s`` with
``stroke_s = stroke/speed + ramp_s``: the speed rises from 0 to V over ``ramp_s`` along a half
cosine (covering ``V ramp_s / 2``), stays at V, and falls back to 0 over the last ``ramp_s``;
even strokes go from 0 to ``stroke``, odd ones back. Inside the constant-velocity part each
stroke holds one *window* of the test signal: a cyclic prefix of ``settle_s`` (the last samples
of a period, so that the loop's transients after the ramp decay while the signal is already
periodic), then ``periods_per_stroke`` whole periods of N samples, the analysed ones. Outside the
windows the test signal is 0.

Sizing (docs/protocol.md has a worked example):

* ``stroke`` S: inside the joint's range with room for the tracking error and the test signal's
  swing; the larger, the more periods per stroke.
* ``speed`` V: the constant-velocity part lasts ``S/V - ramp_s`` and must hold ``settle_s`` plus
  at least one period ``N/fs``; V well above the friction's Stribeck velocity, so that the
  friction force is its sliding level.
* amplitude A: the test signal's velocity swing must stay below V, with margin. The swing is
  at most ``A * max|T(f)|``, T the closed loop's response from the drive input to the velocity;
  for a PD loop ``u = kp e + kd de/dt`` on ``k/(s (J s + B))``, ``max|T| = k/(B + k kd) <
  1/kd``, so ``A <= V kd / 2`` keeps the swing below V/2 whatever J, B and k
  (:func:`amplitude_for_speed`). ``smcid identify`` measures the swing on the log, drops any
  period in which the velocity reversed, and says how much the amplitude could change.
* encoder: a speed that advances a whole number of encoder counts per sample makes the
  quantization error a function of the test signal's response (a bias on B):
  :func:`off_grid_speed` moves it to a fractional count.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.jsonio import NONNEGATIVE, POSITIVE, Bound, Fields, dumps_json, read_json

from ._signals import MAX_TOTAL_SAMPLES, ExcitationSignal, load_signal

PROTOCOL_SCHEMA = "smcid.protocol/1"
PROTOCOLS = ("tsp", "reciprocating")
POSITION_UNITS = ("rad", "m")
#: Default duration of each speed ramp, s.
DEFAULT_RAMP_S = 0.25
#: Default cyclic prefix of each window, s: at least 5 of the closed loop's slowest time constants.
DEFAULT_SETTLE_S = 0.5
#: Share of the speed the test signal's velocity swing is sized to (see amplitude_for_speed).
SWING_SHARE = 0.5
#: Fractional encoder counts per sample :func:`off_grid_speed` moves a speed to.
COUNT_FRACTION = 0.381966
#: Fewest strokes :func:`reciprocating` plans: identification estimates the noise from the
#: scatter between strokes, and its error bars need about this many to be reliable.
MIN_STROKES = 8
#: Analysed periods :func:`reciprocating` plans by default: the low end of the 16-24 that
#: docs/protocol.md recommends, over MIN_STROKES strokes at 2 per stroke when they fit.
DEFAULT_PROTOCOL_PERIODS = 16


@dataclass(frozen=True)
class Window:
    """One stroke's window of the test signal (sample indices from the start of the protocol).

    Attributes
    ----------
    stroke : int
        Stroke index j (0-based).
    direction : int
        +1 (q_ref rising, even strokes) or -1.
    prefix_start : int
        First sample of the cyclic prefix.
    start : int
        First sample of the first analysed period.
    periods : int
        Analysed periods of N samples from ``start``.
    """

    stroke: int
    direction: int
    prefix_start: int
    start: int
    periods: int

    def period_start(self, index: int, n_samples: int) -> int:
        """First sample of analysed period ``index`` (0-based) of this window."""
        return self.start + index * n_samples

    def to_dict(self) -> dict[str, int]:
        """JSON-safe dict."""
        return {
            "stroke": self.stroke,
            "direction": self.direction,
            "prefix_start": self.prefix_start,
            "start": self.start,
            "periods": self.periods,
        }


def _finite(name: str, value: Any, *, positive: bool = True) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise DataError(f"{name}={value!r} must be a finite number") from None
    if not math.isfinite(number) or (number <= 0 if positive else number < 0):
        raise DataError(f"{name}={value!r} must be a finite number {'> 0' if positive else '>= 0'}")
    return number


@dataclass(frozen=True)
class ReciprocatingProtocol:
    """Strokes back and forth at constant speed with the test signal inside each stroke.

    Build it with :func:`reciprocating` (it sizes the strokes); the constructor validates, so
    :meth:`from_dict` on a hand-edited file is safe. See the module notes for the timeline.

    Attributes
    ----------
    signal : ExcitationSignal
        The test signal of one window: an OATSP or log sweep without bias or warm-up whose
        ``periods`` is the number of analysed periods per stroke.
    stroke : float
        Stroke length S, rad (m on a linear axis), > 0; q_ref stays in [0, S].
    speed : float
        Constant speed V of the strokes, rad/s (m/s), > 0.
    ramp_s : float
        Duration of each speed ramp (0 to V, V to 0), s, > 0.
    settle_s : float
        Cyclic prefix before each window's analysed periods, s, >= 0.
    strokes : int
        Number of strokes, even (as many up as down; the reference ends where it started).
    position_unit : str
        ``"rad"`` or ``"m"``.
    encoder_step : float or None
        The encoder's resolution, rad (m), when known: stroke j then starts
        ``encoder_step * frac(0.382 j)`` higher (:attr:`stroke_offsets`), so that the strokes
        meet the encoder's counts at different phases and its quantization error varies from
        stroke to stroke like noise instead of repeating in every stroke.
    start : float
        Where the strokes begin, rad (m): q_ref moves within ``[start, start + S]``, so that a
        slide whose loop holds it at the end of its travel can stroke inside its range (0: from
        where the axis is, as before the key existed).
    """

    signal: ExcitationSignal
    stroke: float
    speed: float
    ramp_s: float
    settle_s: float
    strokes: int
    position_unit: str = "rad"
    encoder_step: float | None = None
    start: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.signal, ExcitationSignal):
            raise DataError(f"signal must be an ExcitationSignal, got {type(self.signal).__name__}")
        if self.signal.bias != 0.0 or self.signal.warmup != 0:
            raise DataError(
                f"signal bias={self.signal.bias!r}, warmup={self.signal.warmup!r}: the "
                "reciprocating protocol's loop sets the mean force and each window settles in "
                "its cyclic prefix, so both must be 0"
            )
        set_ = object.__setattr__
        set_(self, "stroke", _finite("stroke", self.stroke))
        set_(self, "speed", _finite("speed", self.speed))
        set_(self, "ramp_s", _finite("ramp_s", self.ramp_s))
        set_(self, "settle_s", _finite("settle_s", self.settle_s, positive=False))
        if isinstance(self.strokes, bool) or int(self.strokes) != self.strokes:
            raise DataError(f"strokes={self.strokes!r} must be an integer")
        strokes = int(self.strokes)
        if strokes < 2 or strokes % 2:
            raise DataError(f"strokes={strokes} must be an even number >= 2 (up and down alike)")
        set_(self, "strokes", strokes)
        start = float(self.start)
        if not math.isfinite(start):
            raise DataError(f"start={self.start!r} must be a finite number")
        set_(self, "start", start)
        if self.encoder_step is not None:
            set_(self, "encoder_step", _finite("encoder_step", self.encoder_step))
            if self.encoder_step >= self.stroke:
                raise DataError(
                    f"encoder_step={self.encoder_step!r} must be smaller than the "
                    f"stroke={self.stroke!r} {self.position_unit}"
                )
        if self.position_unit not in POSITION_UNITS:
            raise DataError(
                f"position_unit={self.position_unit!r} must be one of {', '.join(POSITION_UNITS)}"
            )
        self._check_length()
        room = self.periods_that_fit
        if self.signal.periods > room:
            cruise = self.needed_cruise_s(self.signal.periods)
            raise DataError(
                f"a stroke of {self.stroke:g} {self.position_unit} at {self.speed:g} "
                f"{self.position_unit}/s (constant speed for stroke/speed - ramp_s = "
                f"{self.cruise_s:.4g} s) cannot hold settle_s = {self.settle_s:g} s and "
                f"{self.signal.periods} period(s) of {self.signal.period_s:g} s: lengthen the "
                f"stroke to >= {self.speed * (cruise + self.ramp_s):.4g}, lower the speed to "
                f"<= {self.stroke / (cruise + self.ramp_s):.4g}, or shorten the period"
            )

    def _check_length(self) -> None:
        """The whole protocol, and each settling prefix, within MAX_TOTAL_SAMPLES samples."""
        samples = self.strokes * (self.stroke / self.speed + self.ramp_s) * self.fs_hz
        if not samples <= MAX_TOTAL_SAMPLES:
            raise DataError(
                f"{self.strokes} strokes of {self.stroke:g} {self.position_unit} at "
                f"{self.speed:g} {self.position_unit}/s make {samples:.3g} samples at "
                f"{self.fs_hz:g} Hz, more than the limit of {MAX_TOTAL_SAMPLES} (2^27): shorten "
                f"the stroke or raise the speed"
            )
        if not self.settle_s * self.fs_hz <= MAX_TOTAL_SAMPLES:
            raise DataError(
                f"settle_s={self.settle_s:g} s makes a prefix of more than {MAX_TOTAL_SAMPLES} "
                f"samples at {self.fs_hz:g} Hz"
            )

    # ---- geometry ---------------------------------------------------------------------------
    @property
    def fs_hz(self) -> float:
        """Sample rate, Hz."""
        return self.signal.fs_hz

    @property
    def n_samples(self) -> int:
        """Samples per period N."""
        return self.signal.n_samples

    @property
    def periods_per_stroke(self) -> int:
        """Analysed periods in each stroke."""
        return self.signal.periods

    @property
    def periods(self) -> int:
        """Analysed periods in the whole protocol (all strokes)."""
        return self.periods_per_stroke * self.strokes

    @property
    def stroke_s(self) -> float:
        """Duration of one stroke, s: ``stroke/speed + ramp_s``."""
        return self.stroke / self.speed + self.ramp_s

    @property
    def cruise_s(self) -> float:
        """Duration of the constant-velocity part of a stroke, s: ``stroke/speed - ramp_s``."""
        return self.stroke / self.speed - self.ramp_s

    @property
    def prefix_samples(self) -> int:
        """Length of each window's cyclic prefix, samples: ``ceil(settle_s fs)``."""
        return math.ceil(self.settle_s * self.fs_hz - 1e-9)

    def needed_cruise_s(self, periods: int) -> float:
        """Constant-velocity time a stroke needs for ``periods`` periods, s (sample rounding in)."""
        return (self.prefix_samples + periods * self.n_samples + 2) / self.fs_hz

    @property
    def periods_that_fit(self) -> int:
        """The most whole periods a stroke's constant-velocity part can hold."""
        spare = self.cruise_s * self.fs_hz - self.prefix_samples - 2
        return max(math.floor(spare / self.n_samples + 1e-12), 0)

    @property
    def total_samples(self) -> int:
        """Samples of the whole protocol (the reference ends at rest at 0)."""
        return math.ceil(self.strokes * self.stroke_s * self.fs_hz - 1e-9) + 1

    @property
    def duration_s(self) -> float:
        """Duration of the protocol, s (``total_samples / fs``)."""
        return self.total_samples / self.fs_hz

    @property
    def peak_acceleration(self) -> float:
        """Largest reference acceleration, rad/s² (m/s²): ``pi V / (2 ramp_s)``."""
        return math.pi * self.speed / (2.0 * self.ramp_s)

    @cached_property
    def windows(self) -> tuple[Window, ...]:
        """The window of every stroke, in time order."""
        out = []
        for j in range(self.strokes):
            cruise_start = j * self.stroke_s + self.ramp_s
            prefix_start = math.ceil(cruise_start * self.fs_hz - 1e-9)
            out.append(
                Window(
                    stroke=j,
                    direction=1 if j % 2 == 0 else -1,
                    prefix_start=prefix_start,
                    start=prefix_start + self.prefix_samples,
                    periods=self.periods_per_stroke,
                )
            )
        return tuple(out)

    # ---- series -----------------------------------------------------------------------------
    def time_s(self) -> np.ndarray:
        """Sample times ``n / fs`` in s."""
        return np.arange(self.total_samples) / self.fs_hz

    @cached_property
    def stroke_offsets(self) -> np.ndarray:
        """Where each stroke's reference starts above the plain one, rad (m): 0 without an
        encoder step, else ``encoder_step * frac(0.382 j)`` for stroke j."""
        if self.encoder_step is None:
            return np.zeros(self.strokes)
        return self.encoder_step * np.mod(np.arange(self.strokes) * COUNT_FRACTION, 1.0)

    def reference(self, t_s: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """The position reference and its velocity at ``t_s`` (default: the sample times).

        Returns
        -------
        (q_ref, dq_ref) : numpy.ndarray
            Position in [start, start + stroke] (rad or m), plus the strokes' sub-count
            offsets, and velocity (rad/s or m/s).
        """
        t = self.time_s() if t_s is None else np.asarray(t_s, dtype=float)
        t_total = self.strokes * self.stroke_s
        tc = np.clip(t, 0.0, t_total)
        j = np.minimum(np.floor(tc / self.stroke_s), self.strokes - 1)
        local = tc - j * self.stroke_s
        distance, speed = self._stroke_profile(local)
        up = j % 2 == 0
        offset, offset_rate = self._offset(j.astype(int), local)
        q = self.start + np.where(up, distance, self.stroke - distance) + offset
        dq = np.where(up, speed, -speed) + offset_rate
        dq = np.where((t < 0.0) | (t > t_total), 0.0, dq)
        return q, dq

    def _offset(self, j: np.ndarray, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The stroke offset and its rate: constant in a stroke, blended by a half cosine over
        the turnaround between two strokes (the last ramp of one, the first of the next)."""
        offsets = self.stroke_offsets
        ramp, duration = self.ramp_s, self.stroke_s
        last = self.strokes - 1
        ending = (local > duration - ramp) & (j < last)
        starting = (local < ramp) & (j > 0)
        a = np.where(starting, offsets[np.maximum(j - 1, 0)], offsets[j])
        b = np.where(ending, offsets[np.minimum(j + 1, last)], offsets[j])
        x = np.where(ending, (local - duration + ramp) / (2.0 * ramp), 0.0)
        x = np.where(starting, (local + ramp) / (2.0 * ramp), x)
        blend = 0.5 * (1.0 - np.cos(np.pi * x))
        rate = np.pi / (4.0 * ramp) * np.sin(np.pi * x)
        moving = ending | starting
        return a + (b - a) * blend, np.where(moving, (b - a) * rate, 0.0)

    def _stroke_profile(self, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance covered and speed at time ``local`` (s) into a stroke."""
        v, ramp, duration = self.speed, self.ramp_s, self.stroke_s

        def ramp_up(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            phase = np.pi * t / ramp
            return 0.5 * v * (t - ramp / np.pi * np.sin(phase)), 0.5 * v * (1.0 - np.cos(phase))

        up_d, up_v = ramp_up(np.clip(local, 0.0, ramp))
        down_d, down_v = ramp_up(np.clip(duration - local, 0.0, ramp))
        cruise_d = 0.5 * v * ramp + v * (local - ramp)
        distance = np.where(
            local < ramp, up_d, np.where(local > duration - ramp, self.stroke - down_d, cruise_d)
        )
        speed = np.where(local < ramp, up_v, np.where(local > duration - ramp, down_v, v))
        return distance, speed

    def window_waveform(self) -> np.ndarray:
        """The test signal of one window: the cyclic prefix then the analysed periods."""
        period = self.signal.period
        n = self.n_samples
        prefix = period[np.arange(-self.prefix_samples, 0) % n]
        return np.concatenate([prefix, np.tile(period, self.periods_per_stroke)])

    def waveform(self) -> np.ndarray:
        """The test signal over the whole protocol (0 outside the windows), input units."""
        u = np.zeros(self.total_samples)
        window = self.window_waveform()
        for w in self.windows:
            u[w.prefix_start : w.prefix_start + window.size] = window
        return u

    def in_window(self) -> np.ndarray:
        """Boolean mask of the samples inside a window (prefix included)."""
        mask = np.zeros(self.total_samples, dtype=bool)
        length = self.prefix_samples + self.periods_per_stroke * self.n_samples
        for w in self.windows:
            mask[w.prefix_start : w.prefix_start + length] = True
        return mask

    # ---- files ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """``signal.json`` of the protocol: every parameter, the windows and derived figures."""
        return {
            "schema": PROTOCOL_SCHEMA,
            "protocol": "reciprocating",
            "signal": self.signal.to_dict(),
            "stroke": self.stroke,
            "speed": self.speed,
            "ramp_s": self.ramp_s,
            "settle_s": self.settle_s,
            "strokes": self.strokes,
            "position_unit": self.position_unit,
            "encoder_step": self.encoder_step,
            "columns": ["time_s", "u", "q_ref"],
            "start": self.start,
            "q_ref_range": [
                self.start,
                self.start + self.stroke + float(self.stroke_offsets.max()),
            ],
            "stroke_offsets": [float(v) for v in self.stroke_offsets],
            "stroke_s": self.stroke_s,
            "cruise_s": self.cruise_s,
            "peak_acceleration": self.peak_acceleration,
            "periods_per_stroke": self.periods_per_stroke,
            "periods": self.periods,
            "prefix_samples": self.prefix_samples,
            "total_samples": self.total_samples,
            "duration_s": self.duration_s,
            "windows": [w.to_dict() for w in self.windows],
        }

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "signal.json") -> ReciprocatingProtocol:
        """Rebuild a protocol from :meth:`to_dict` output (derived keys are recomputed).

        Raises
        ------
        DataError
            Wrong schema or protocol, a missing or malformed key (the message names it).
        """
        if not isinstance(data, dict):
            raise DataError(f"{source}: top level must be an object, got {type(data).__name__}")
        doc = Fields(data, source)
        doc.require(data.get("schema") == PROTOCOL_SCHEMA, "schema", data.get("schema"),
                    repr(PROTOCOL_SCHEMA))  # fmt: skip
        doc.string("protocol", choices=("reciprocating",))
        signal_fields = doc.obj("signal")
        try:
            signal = ExcitationSignal.from_dict(signal_fields.data)
        except DataError as exc:
            raise DataError(f"{signal_fields.where}: {exc}") from None
        try:
            return cls(
                signal=signal,
                stroke=doc.number("stroke", POSITIVE),
                speed=doc.number("speed", POSITIVE),
                ramp_s=doc.number("ramp_s", POSITIVE),
                settle_s=doc.number("settle_s", NONNEGATIVE),
                strokes=doc.integer("strokes", Bound(lambda v: v >= 2, ">= 2")),
                position_unit=doc.string("position_unit", choices=POSITION_UNITS),
                encoder_step=doc.number("encoder_step", POSITIVE, default=None, nullable=True),
                start=doc.number("start", default=0.0),
            )
        except DataError as exc:
            text = str(exc)
            raise DataError(text if text.startswith(source) else f"{source}: {text}") from None


def reciprocating(
    stroke: float,
    speed: float,
    *,
    n_samples: int = 1024,
    stretch: int | None = None,
    fs_hz: float = 1000.0,
    amplitude: float = 1.0,
    periods: int = DEFAULT_PROTOCOL_PERIODS,
    ramp_s: float = DEFAULT_RAMP_S,
    settle_s: float = DEFAULT_SETTLE_S,
    direction: str = "up",
    position_unit: str = "rad",
    encoder_step: float | None = None,
    seed: int | None = None,
    start: float = 0.0,
) -> ReciprocatingProtocol:
    """A reciprocating protocol with as many OATSP periods per stroke as fit.

    Parameters
    ----------
    stroke : float
        Stroke S, rad (m): q_ref moves within [0, S] from where the axis starts.
    speed : float
        Constant speed V of the strokes, rad/s (m/s).
    n_samples, stretch : int
        OATSP period N and stretch m (default N/4), samples.
    fs_hz : float
        Sample rate, Hz.
    amplitude : float
        Peak ``|u|`` of the test signal, input units (see :func:`amplitude_for_speed`).
    periods : int
        Analysed periods wanted in total, over at least :data:`MIN_STROKES` strokes (an even
        number, as many as needed with as many periods per stroke as fit); default
        :data:`DEFAULT_PROTOCOL_PERIODS` (16).
    ramp_s : float
        Duration of each speed ramp, s.
    settle_s : float
        Cyclic prefix of each window, s (at least 5 of the loop's slowest time constants).
    direction : {"up", "down"}
        OATSP sweep direction.
    position_unit : {"rad", "m"}
        Unit of S and V.
    encoder_step : float, optional
        Encoder resolution, rad (m): the speed is moved to a fractional count per sample
        (:func:`off_grid_speed`) and the strokes start at sub-count offsets
        (:attr:`ReciprocatingProtocol.stroke_offsets`), so that quantization acts as noise.
    seed : int, optional
        Recorded only.
    start : float
        Where the strokes begin, rad (m): q_ref stays in ``[start, start + stroke]``.

    Returns
    -------
    ReciprocatingProtocol
        The position reference, the test signal and where each analysed period lies; its
        ``signal.json`` (:func:`protocol_to_json`) lets ``identify`` find the periods in a log.

    Raises
    ------
    DataError
        A parameter out of range, or not even one period fits in a stroke (the message says
        how long the stroke must be).

    Examples
    --------
    >>> from smcid import sigcomp
    >>> protocol = sigcomp.reciprocating(0.3, 0.2, n_samples=512, periods=16, amplitude=0.1)
    >>> protocol.strokes, protocol.periods_per_stroke, protocol.periods
    (16, 1, 16)
    """
    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise DataError(f"periods={periods!r} must be an integer >= 1")
    if encoder_step is not None:
        step, length = _finite("encoder_step", encoder_step), _finite("stroke", stroke)
        if step >= length:
            raise DataError(f"encoder_step={step!r} must be smaller than the stroke={length!r}")
        speed = off_grid_speed(speed, encoder_step, fs_hz)
    probe = ExcitationSignal(
        kind="oatsp", n_samples=n_samples, fs_hz=fs_hz, amplitude=amplitude, bias=0.0,
        periods=1, warmup=0, stretch=n_samples // 4 if stretch is None else stretch,
        direction=direction, seed=seed,
    )  # fmt: skip
    # A trial protocol with one period tells how many fit; it raises when not even one does.
    trial = ReciprocatingProtocol(probe, stroke, speed, ramp_s, settle_s, 2, position_unit)
    per_stroke = min(trial.periods_that_fit, int(periods))
    strokes = max(MIN_STROKES, 2 * math.ceil(int(periods) / (2 * per_stroke)))
    per_stroke = math.ceil(int(periods) / strokes)
    signal = ExcitationSignal(**{**_signal_kwargs(probe), "periods": per_stroke})
    return ReciprocatingProtocol(
        signal, stroke, speed, ramp_s, settle_s, strokes, position_unit, encoder_step, start
    )


def _signal_kwargs(signal: ExcitationSignal) -> dict[str, Any]:
    keys = ("kind", "n_samples", "fs_hz", "amplitude", "bias", "periods", "warmup", "stretch",
            "direction", "f_start_hz", "f_stop_hz", "seed")  # fmt: skip
    return {key: getattr(signal, key) for key in keys}


def amplitude_for_speed(
    speed: float, peak_velocity_gain: float, *, share: float = SWING_SHARE
) -> float:
    """Largest test-signal amplitude keeping the velocity swing below ``share * speed``.

    Parameters
    ----------
    speed : float
        Stroke speed V, rad/s (m/s).
    peak_velocity_gain : float
        Peak over frequency of the closed loop's response from the drive input to the
        velocity, (rad/s) per input unit; for a PD loop at most ``1/kd``
        (:func:`pd_peak_velocity_gain`).
    share : float
        Share of V the swing may take, in (0, 1).

    Returns
    -------
    float
        ``share * speed / peak_velocity_gain``, input units.
    """
    speed = _finite("speed", speed)
    gain = _finite("peak_velocity_gain", peak_velocity_gain)
    if not 0.0 < share < 1.0:
        raise DataError(f"share={share!r} must be in (0, 1)")
    return share * speed / gain


def pd_peak_velocity_gain(kd: float, *, k: float = 1.0, B: float = 0.0) -> float:
    """Peak of ``|V/R| = |k s / (J s² + (B + k kd) s + k kp)|``: ``k / (B + k kd)``.

    The drive-input-to-velocity response of a PD loop ``u = kp e + kd de/dt + r`` around
    ``k/(s (J s + B))``, at ``omega = sqrt(k kp / J)``; with B unknown, B = 0 gives the bound
    ``1/kd``. Units: kd in input units per (rad/s), k in N·m (N) per input unit, B in N·m·s/rad.
    """
    kd = _finite("kd", kd, positive=False)
    k = _finite("k", k)
    B = _finite("B", B, positive=False)
    if B + k * kd <= 0.0:
        raise DataError("B + k kd must be > 0: without damping the swing is unbounded")
    return k / (B + k * kd)


def off_grid_speed(speed: float, encoder_step: float, fs_hz: float) -> float:
    """``speed`` moved, by at most half a count per sample, to a golden fraction of a count.

    At a speed that advances a whole number of encoder counts per sample (or a simple
    fraction), the quantization error repeats with the test signal's response and becomes a
    function of it, which biases B; a fractional count far from simple fractions (the golden
    ratio's) spreads it like noise.

    Parameters
    ----------
    speed : float
        Planned speed, rad/s (m/s), > 0.
    encoder_step : float
        Encoder resolution, rad (m), > 0.
    fs_hz : float
        Sample rate, Hz.
    """
    speed = _finite("speed", speed)
    step = _finite("encoder_step", encoder_step)
    per_count = step * _finite("fs_hz", fs_hz)
    counts = speed / per_count
    whole = math.floor(counts)
    # 0.382 and 0.618 are the golden fractions; the nearest positive one moves by <= 0.5 count
    options = [whole + f for f in (COUNT_FRACTION, 1.0 - COUNT_FRACTION, COUNT_FRACTION - 1.0)]
    options.append(whole + 1.0 + COUNT_FRACTION)
    best = min((c for c in options if c > 0.0), key=lambda c: abs(c - counts))
    return best * per_count


def protocol_to_json(protocol: ReciprocatingProtocol) -> str:
    """The text of ``signal.json`` for ``protocol``.

    Parameters
    ----------
    protocol : ReciprocatingProtocol
        The protocol to describe (its strokes, ramps, dwells and embedded test signal).

    Returns
    -------
    str
        JSON text (schema ``smcid.protocol/1``), which :func:`load_excitation` reads back.
    """
    return dumps_json(protocol.to_dict())


def protocol_to_csv(protocol: ReciprocatingProtocol) -> str:
    """The text of ``signal.csv``: columns ``time_s,u,q_ref`` at full precision.

    Parameters
    ----------
    protocol : ReciprocatingProtocol
        The protocol to tabulate.

    Returns
    -------
    str
        CSV text with a header: time (s), the test signal added at the drive (its input
        unit) and the position reference (rad or m), one row per sample.
    """
    q_ref, _ = protocol.reference()
    table = np.column_stack([protocol.time_s(), protocol.waveform(), q_ref])
    buffer = io.StringIO()
    np.savetxt(buffer, table, fmt="%.17g", delimiter=",", header="time_s,u,q_ref", comments="")
    return buffer.getvalue()


def load_excitation(path: str | Path) -> ExcitationSignal | ReciprocatingProtocol:
    """Read a ``signal.json``: a plain test signal or a reciprocating protocol (by its schema).

    Parameters
    ----------
    path : str or Path
        The file (``excite`` writes it beside ``signal.csv``).

    Returns
    -------
    ExcitationSignal or ReciprocatingProtocol
        What the file describes.

    Raises
    ------
    DataError
        Not JSON, or not a valid signal or protocol (the message names the file).
    """
    path = Path(path)
    data = read_json(path)
    if isinstance(data, dict) and data.get("schema") == PROTOCOL_SCHEMA:
        return ReciprocatingProtocol.from_dict(data, source=str(path))
    return load_signal(path)
