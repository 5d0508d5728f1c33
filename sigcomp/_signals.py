"""Periodic test signals for the signal-compression method: OATSP and synchronized log sweep.

An :class:`ExcitationSignal` describes one signal completely (every parameter, nothing random), so
the file ``signal.json`` written beside a measurement lets :func:`smcid.sigcomp._compress.compress`
rebuild the exact ideal inverse filter.

FFT normalization (used throughout sigcomp): the forward DFT is unnormalized,
``X[k] = sum_n x[n] exp(-2j*pi*k*n/N)``, and the inverse carries the ``1/N`` (numpy's default).
"""

from __future__ import annotations

import io
import math
import numbers
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.jsonio import dumps_json, read_document, read_json

SIGNAL_SCHEMA = "smcid.signal/1"
SIGNAL_KINDS = ("oatsp", "log")
DIRECTIONS = ("up", "down")
#: Longest waveform (warm-up plus measured periods) a signal may describe: 2^27 samples, 1 GiB.
MAX_TOTAL_SAMPLES = 2**27
#: Sampling rates a signal may have, Hz (the range a log is read at, :mod:`smcid.identify._logs`).
FS_RANGE_HZ = (1e-3, 1e7)
#: Largest |amplitude| or |bias|, in input units (V, A, N·m or N): far beyond any drive.
MAX_LEVEL = 1e9
#: Largest |bias| / amplitude: beyond it the sweep drowns in the float resolution of the bias
#: (1e17 + 1 == 1e17), and the waveform is constant, or nearly so, in the CSV.
MAX_BIAS_RATIO = 1e6

_PARAMETER_KEYS = (
    "kind",
    "n_samples",
    "fs_hz",
    "amplitude",
    "bias",
    "periods",
    "warmup",
    "stretch",
    "direction",
    "f_start_hz",
    "f_stop_hz",
    "seed",
)
#: The keys a signal description must hold (the others have defaults).
_REQUIRED_KEYS = ("kind", "n_samples", "fs_hz", "amplitude", "bias", "periods", "warmup")


def _as_int(name: str, value: Any) -> int:
    """Return ``value`` as an int, accepting integral floats; raise DataError otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise DataError(f"{name}={value!r} must be an integer")
    if isinstance(value, numbers.Integral):
        return int(value)
    if not math.isfinite(value) or not float(value).is_integer():
        raise DataError(f"{name}={float(value)!r} must be an integer")
    return int(value)


def _as_float(name: str, value: Any) -> float:
    """Return ``value`` as a finite float; raise DataError otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise DataError(f"{name}={value!r} must be a finite number")
    value = float(value)
    if not math.isfinite(value):
        raise DataError(f"{name}={value!r} must be a finite number")
    return value


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class ExcitationSignal:
    """A periodic excitation: one period of ``n_samples`` repeated ``warmup + periods`` times.

    Build it with :func:`oatsp` or :func:`log_sweep` (they validate every parameter); the
    constructor validates again, so :meth:`from_dict` on a hand-edited file is safe.

    Attributes
    ----------
    kind : str
        ``"oatsp"`` (optimized aoshima time-stretched pulse) or ``"log"`` (synchronized swept sine).
    n_samples : int
        Samples per period N (even).
    fs_hz : float
        Sample rate in Hz.
    amplitude : float
        Peak absolute value of the zero-mean part of one period, in input units (e.g. V).
    bias : float
        DC level added to every sample, in input units (the velocity-biased protocol).
    periods : int
        Number of measured (averaged) periods P.
    warmup : int
        Number of warm-up periods played first and discarded (lets transients decay).
    stretch : int or None
        OATSP stretch m in samples (1 <= m < N/2); None for a log sweep.
    direction : str
        ``"up"`` (frequency rising with time) or ``"down"``; a log sweep is always ``"up"``.
    f_start_hz, f_stop_hz : float or None
        Log-sweep start and stop frequencies in Hz; None for an OATSP.
    seed : int or None
        Recorded for provenance only: every signal here is deterministic.
    """

    kind: str
    n_samples: int
    fs_hz: float
    amplitude: float
    bias: float
    periods: int
    warmup: int
    stretch: int | None = None
    direction: str = "up"
    f_start_hz: float | None = None
    f_stop_hz: float | None = None
    seed: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in SIGNAL_KINDS:
            raise DataError(f"kind={self.kind!r} must be one of {', '.join(SIGNAL_KINDS)}")
        set_ = object.__setattr__
        n = _as_int("n_samples", self.n_samples)
        if n < 4 or n % 2:
            raise DataError(f"n_samples={n} must be an even integer >= 4")
        set_(self, "n_samples", n)
        fs = _as_float("fs_hz", self.fs_hz)
        if fs <= 0:
            raise DataError(f"fs_hz={fs!r} must be > 0")
        low, high = FS_RANGE_HZ
        if not low <= fs <= high:
            raise DataError(f"fs_hz={fs!r} must be in [{low:g}, {high:g}] Hz")
        set_(self, "fs_hz", fs)
        amplitude = _as_float("amplitude", self.amplitude)
        if amplitude <= 0:
            raise DataError(f"amplitude={amplitude!r} must be > 0")
        set_(self, "amplitude", amplitude)
        set_(self, "bias", _as_float("bias", self.bias))
        self._check_levels()
        periods = _as_int("periods", self.periods)
        if periods < 1:
            raise DataError(f"periods={periods} must be >= 1")
        set_(self, "periods", periods)
        warmup = _as_int("warmup", self.warmup)
        if warmup < 0:
            raise DataError(f"warmup={warmup} must be >= 0")
        set_(self, "warmup", warmup)
        if (warmup + periods) * n > MAX_TOTAL_SAMPLES:
            raise DataError(
                f"n_samples={n} with warmup={warmup} and periods={periods} makes "
                f"{(warmup + periods) * n} samples, more than the limit of {MAX_TOTAL_SAMPLES} "
                "(2^27, a 1 GiB waveform)"
            )
        if self.seed is not None:
            set_(self, "seed", _as_int("seed", self.seed))
        if self.kind == "oatsp":
            self._validate_oatsp()
        else:
            self._validate_log()

    def _check_levels(self) -> None:
        """Amplitude and bias within :data:`MAX_LEVEL`; the bias at most :data:`MAX_BIAS_RATIO`
        times the amplitude, so the waveform still varies."""
        for name in ("amplitude", "bias"):
            value = getattr(self, name)
            if abs(value) > MAX_LEVEL:
                raise DataError(f"{name}={value!r} must be at most {MAX_LEVEL:g} in size")
        if abs(self.bias) > MAX_BIAS_RATIO * self.amplitude:
            raise DataError(
                f"bias={self.bias!r} must be at most {MAX_BIAS_RATIO:g} times "
                f"amplitude={self.amplitude!r}: the sweep would vanish in the float resolution "
                f"of the bias (a constant signal)"
            )

    def _validate_oatsp(self) -> None:
        if self.direction not in DIRECTIONS:
            raise DataError(f"direction={self.direction!r} must be one of {', '.join(DIRECTIONS)}")
        if self.stretch is None:
            raise DataError("stretch=None: an OATSP needs an integer stretch")
        m = _as_int("stretch", self.stretch)
        if m < 1:
            raise DataError(f"stretch={m} must be >= 1")
        if m >= self.n_samples // 2:
            raise DataError(f"stretch={m} must be < n_samples/2 = {self.n_samples // 2}")
        object.__setattr__(self, "stretch", m)
        if self.f_start_hz is not None or self.f_stop_hz is not None:
            raise DataError("f_start_hz/f_stop_hz apply to kind='log' only, not to kind='oatsp'")

    def _validate_log(self) -> None:
        if self.stretch is not None:
            raise DataError(f"stretch={self.stretch!r} applies to kind='oatsp' only")
        if self.direction != "up":
            raise DataError(f"direction={self.direction!r}: a log sweep supports only 'up'")
        nyquist = self.fs_hz / 2
        for name in ("f_start_hz", "f_stop_hz"):
            value = getattr(self, name)
            if value is None:
                raise DataError(f"{name}=None: a log sweep needs {name}")
            value = _as_float(name, value)
            if not 0 < value < nyquist:
                raise DataError(f"{name}={value!r} must be in (0, fs/2) = (0, {nyquist!r}) Hz")
            object.__setattr__(self, name, value)
        if self.f_stop_hz <= self.f_start_hz:
            raise DataError(
                f"f_stop_hz={self.f_stop_hz!r} must be > f_start_hz={self.f_start_hz!r}"
            )
        if self.sweep_rate_s * self.f_start_hz < 1:
            needed = self.fs_hz * math.log(self.f_stop_hz / self.f_start_hz) / self.f_start_hz
            raise DataError(
                f"n_samples={self.n_samples} is too short for a synchronized sweep from "
                f"f_start_hz={self.f_start_hz!r}: it needs n_samples >= {math.ceil(needed)}"
            )

    # ---- derived quantities -------------------------------------------------------------
    @property
    def total_samples(self) -> int:
        """Length of :meth:`waveform`: ``(warmup + periods) * n_samples``."""
        return (self.warmup + self.periods) * self.n_samples

    @property
    def period_s(self) -> float:
        """Duration of one period in s."""
        return self.n_samples / self.fs_hz

    @property
    def sweep_rate_s(self) -> float | None:
        """Log sweep: the rate L in s of ``f(t) = f_start * exp(t/L)``, with ``f_start * L``
        an integer (Novák's synchronization) and the sweep fitting in one period; else None."""
        if self.kind != "log":
            return None
        octaves = math.log(self.f_stop_hz / self.f_start_hz)
        cycles = math.floor(self.f_start_hz * self.period_s / octaves)
        return cycles / self.f_start_hz

    @property
    def sweep_duration_s(self) -> float | None:
        """Log sweep: time in s from f_start to f_stop (the rest of the period is silent)."""
        if self.kind != "log":
            return None
        return self.sweep_rate_s * math.log(self.f_stop_hz / self.f_start_hz)

    def harmonic_delay_s(self, order: int) -> float:
        """Log sweep: how far in s the IR of harmonic ``order`` arrives before the linear IR."""
        if self.kind != "log":
            raise DataError(f"harmonic_delay_s applies to kind='log' only, not {self.kind!r}")
        order = _as_int("order", order)
        if order < 1:
            raise DataError(f"order={order} must be >= 1")
        return self.sweep_rate_s * math.log(order)

    @cached_property
    def _zero_mean_period(self) -> np.ndarray:
        if self.kind == "oatsp":
            return _frozen(np.fft.irfft(self._oatsp_half_spectrum, n=self.n_samples))
        return _frozen(self._log_period())

    @cached_property
    def _oatsp_half_spectrum(self) -> np.ndarray:
        """Bins 0..N/2 of the OATSP period's DFT, scaled to the requested peak amplitude."""
        n, m = self.n_samples, self.stretch
        k = np.arange(n // 2 + 1)
        # k*k*m stays an exact integer, and reducing it mod N^2/2 keeps the phase argument small.
        phase = -np.pi * 4.0 * ((k * k * m) % (n * n // 2)) / float(n * n)
        if self.direction == "down":
            phase = -phase
        # Centre the sweep (group delays 0..2m, or 0..-2m going down) in the period.
        shift = n // 2 - m if self.direction == "up" else n // 2 + m
        phase = phase - 2.0 * np.pi * ((k * shift) % n) / n
        half = np.exp(1j * phase)
        half[0] = 0.0
        half[-1] = half[-1].real
        unit = np.fft.irfft(half, n=n)
        return half * (self.amplitude / np.max(np.abs(unit)))

    def _log_period(self) -> np.ndarray:
        t = np.arange(self.n_samples) / self.fs_hz
        rate = self.sweep_rate_s
        phase = 2.0 * np.pi * self.f_start_hz * rate * np.expm1(t / rate)
        sweep = self.amplitude * np.sin(phase)
        sweep[t >= self.sweep_duration_s] = 0.0
        return sweep

    @property
    def period(self) -> np.ndarray:
        """One period of the input, bias included, shape (N,), in input units (read-only)."""
        if self.bias == 0.0:
            return self._zero_mean_period
        return _frozen(self._zero_mean_period + self.bias)

    @cached_property
    def spectrum(self) -> np.ndarray:
        """Unnormalized DFT of one period without the bias, shape (N,), complex (read-only).

        For an OATSP ``|spectrum[k]| = c`` for every k != 0 and ``spectrum[0] = 0``; it is built
        analytically, so it is exact to rounding.
        """
        if self.kind == "oatsp":
            half = self._oatsp_half_spectrum
            full = np.concatenate([half, np.conj(half[-2:0:-1])])
        else:
            full = np.fft.fft(self._zero_mean_period)
        return _frozen(full)

    @cached_property
    def half_spectrum(self) -> np.ndarray:
        """Bins 0..N/2 of the DFT of one full period, bias included (``[0] += N*bias``)."""
        if self.kind == "oatsp":
            half = self._oatsp_half_spectrum.copy()
        else:
            half = np.fft.rfft(self._zero_mean_period)
        half[0] += self.n_samples * self.bias
        return _frozen(half)

    @cached_property
    def half_power(self) -> np.ndarray:
        """``|half_spectrum|^2``, bins 0..N/2 (read-only)."""
        half = self.half_spectrum
        return _frozen(half.real * half.real + half.imag * half.imag)

    @cached_property
    def frequency_hz(self) -> np.ndarray:
        """Bin frequencies ``k fs / N`` in Hz for k = 0..N/2 (read-only)."""
        return _frozen(np.arange(self.n_samples // 2 + 1) * (self.fs_hz / self.n_samples))

    @cached_property
    def _min_positive_power(self) -> float:
        power = self.half_power
        return float(np.min(power, where=power > 0, initial=np.inf))

    @cached_property
    def _exact_inverse(self) -> tuple[np.ndarray, np.ndarray]:
        return self._floored_inverse(0.0)

    def _floored_inverse(self, floor: float) -> tuple[np.ndarray, np.ndarray]:
        power = self.half_power
        inverse = np.zeros_like(self.half_spectrum)
        np.divide(self.half_spectrum.conj(), np.maximum(power, floor), out=inverse, where=power > 0)
        return _frozen(inverse), _frozen(inverse.real * inverse.real + inverse.imag * inverse.imag)

    def _inverse(self, regularization: float) -> tuple[np.ndarray, np.ndarray]:
        floor = regularization * self.half_power[1:].max()
        if floor <= self._min_positive_power:
            return self._exact_inverse
        return self._floored_inverse(floor)

    def inverse_half_spectrum(self, regularization: float = 0.0) -> np.ndarray:
        """Bins 0..N/2 of the compression filter ``1/H``: ``conj(H) / max(|H|^2, eps max|H|^2)``.

        ``H`` is :attr:`half_spectrum` (bias included), ``eps = regularization`` and the max runs
        over the bins above 0 Hz (a bias must not floor the sweep); bins where ``H = 0`` get 0.
        The filter is exact wherever ``|H|^2 >= eps max|H|^2`` (every bin for an OATSP).
        Read-only.
        """
        return self._inverse(regularization)[0]

    def inverse_half_power(self, regularization: float = 0.0) -> np.ndarray:
        """``|inverse_half_spectrum(regularization)|^2`` (read-only)."""
        return self._inverse(regularization)[1]

    @property
    def energy_per_period(self) -> float:
        """Energy E_x of one zero-mean period, sum of u^2 over the period, in input units^2."""
        return float(np.dot(self._zero_mean_period, self._zero_mean_period))

    def waveform(self) -> np.ndarray:
        """The whole input to play: warm-up periods then measured periods, bias included.

        Returns
        -------
        numpy.ndarray
            Shape ``((warmup + periods) * n_samples,)``, in input units; ``u[n]`` is held over
            ``[n/fs, (n+1)/fs)``.
        """
        return np.tile(self.period, self.warmup + self.periods)

    def time_s(self) -> np.ndarray:
        """Sample times ``n / fs_hz`` in s matching :meth:`waveform`."""
        return np.arange(self.total_samples) / self.fs_hz

    # ---- serialization ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-safe description: every parameter plus a few derived, read-only figures."""
        out: dict[str, Any] = {"schema": SIGNAL_SCHEMA}
        for key in _PARAMETER_KEYS:
            out[key] = getattr(self, key)
        out["total_samples"] = self.total_samples
        out["period_s"] = self.period_s
        out["energy_per_period"] = self.energy_per_period
        out["sweep_rate_s"] = self.sweep_rate_s
        return out

    @classmethod
    def from_dict(cls, d: Any, *, source: str = "signal description") -> ExcitationSignal:
        """Rebuild a signal from :meth:`to_dict` output (derived keys are ignored).

        Parameters
        ----------
        d : dict
            Parsed signal.json.
        source : str
            Name used in error messages (the file path).

        Raises
        ------
        DataError
            Wrong schema, a missing key, or any parameter out of range; the message starts
            with ``source``.
        """
        if isinstance(d, dict) and "schema" not in d:
            d = {"schema": SIGNAL_SCHEMA, **d}  # a hand-written description may leave it out
        doc = read_document(d, schema=SIGNAL_SCHEMA, source=source)
        doc.missing(*_REQUIRED_KEYS)
        try:
            # The constructor checks every value: the same rules for a file as for a caller.
            return cls(**{key: doc.data[key] for key in _PARAMETER_KEYS if key in doc})
        except DataError as exc:
            raise DataError(f"{source}: {exc}") from None


def oatsp(
    n_samples: int = 4096,
    stretch: int | None = None,
    *,
    fs_hz: float = 1000.0,
    amplitude: float = 1.0,
    bias: float = 0.0,
    periods: int = 4,
    warmup: int = 1,
    direction: str = "up",
    seed: int | None = None,
) -> ExcitationSignal:
    """Optimized Aoshima time-stretched pulse (OATSP), repeated for synchronous averaging.

    ``H(k) = exp(-j 4 m pi k^2 / N^2)`` for 0 < k <= N/2, ``H(N-k) = conj(H(k))``, ``H(0) = 0``,
    then circularly shifted so the sweep is contiguous and centred in the period.

    Parameters
    ----------
    n_samples : int
        Samples per period N, even.
    stretch : int, optional
        Stretch m in samples, ``1 <= m < N/2``; the sweep lasts about 2m samples.
        Default ``n_samples // 4``.
    fs_hz : float
        Sample rate in Hz.
    amplitude : float
        Peak ``|u|`` of the zero-mean part, in input units (e.g. V).
    bias : float
        DC level added to every sample, in input units.
    periods, warmup : int
        Measured periods P >= 1 and warm-up periods >= 0.
    direction : {"up", "down"}
        Frequency rising ("up") or falling ("down") with time.
    seed : int, optional
        Recorded only; the signal is deterministic.

    Returns
    -------
    ExcitationSignal

    Raises
    ------
    DataError
        Any parameter out of range; the message names it and echoes its value.

    Examples
    --------
    >>> sig = oatsp(1024, 256)
    >>> bool(abs(abs(sig.spectrum[1:]) - abs(sig.spectrum[1])).max() < 1e-12)
    True
    """
    if stretch is None:
        stretch = _as_int("n_samples", n_samples) // 4
    return ExcitationSignal(
        kind="oatsp",
        n_samples=n_samples,
        fs_hz=fs_hz,
        amplitude=amplitude,
        bias=bias,
        periods=periods,
        warmup=warmup,
        stretch=stretch,
        direction=direction,
        seed=seed,
    )


def log_sweep(
    n_samples: int = 4096,
    *,
    f_start_hz: float,
    f_stop_hz: float,
    fs_hz: float = 1000.0,
    amplitude: float = 1.0,
    bias: float = 0.0,
    periods: int = 4,
    warmup: int = 1,
    seed: int | None = None,
) -> ExcitationSignal:
    """Novák's synchronized exponential swept sine, framed in periods of ``n_samples``.

    ``u(t) = A sin(2 pi f_start L (exp(t/L) - 1))`` with ``f_start * L`` an integer, so the IR of
    harmonic k arrives exactly ``L ln k`` before the linear IR; the sweep ends at f_stop and the
    rest of the period is zero.

    Parameters
    ----------
    n_samples : int
        Samples per period N, even; must hold the synchronized sweep
        (``N >= fs * ln(f_stop/f_start) / f_start``).
    f_start_hz, f_stop_hz : float
        Start and stop frequencies in Hz, ``0 < f_start < f_stop < fs/2``.
    fs_hz : float
        Sample rate in Hz.
    amplitude : float
        Peak ``|u|`` of the sweep, in input units.
    bias : float
        DC level added to every sample, in input units.
    periods, warmup : int
        Measured periods P >= 1 and warm-up periods >= 0.
    seed : int, optional
        Recorded only; the signal is deterministic.

    Returns
    -------
    ExcitationSignal

    Raises
    ------
    DataError
        Any parameter out of range; the message names it and echoes its value.

    References
    ----------
    A. Novák, L. Simon, F. Kadlec, P. Lotton, "Nonlinear system identification using exponential
    swept-sine signal", IEEE Trans. Instrum. Meas. 59(8), 2010.
    """
    return ExcitationSignal(
        kind="log",
        n_samples=n_samples,
        fs_hz=fs_hz,
        amplitude=amplitude,
        bias=bias,
        periods=periods,
        warmup=warmup,
        f_start_hz=f_start_hz,
        f_stop_hz=f_stop_hz,
        seed=seed,
    )


def signal_to_json(sig: ExcitationSignal) -> str:
    """The text of ``signal.json`` for a test signal.

    Parameters
    ----------
    sig : ExcitationSignal
        The signal to describe.

    Returns
    -------
    str
        JSON with every parameter of ``sig`` (stable key order, 2-space indent);
        :func:`load_signal` reads it back.

    Examples
    --------
    >>> import json
    >>> from smcid import sigcomp
    >>> sig = sigcomp.oatsp(256, periods=2)
    >>> text = sigcomp.signal_to_json(sig)
    >>> sigcomp.ExcitationSignal.from_dict(json.loads(text)) == sig
    True
    """
    return dumps_json(sig.to_dict())


def load_signal(path: str | Path) -> ExcitationSignal:
    """Read a ``signal.json`` sidecar written by ``smcid excite``.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    ExcitationSignal
        The signal it describes (the same waveform, bit for bit).

    Raises
    ------
    DataError
        The file is not JSON or does not describe a valid signal (message names the file).
    OSError
        The file cannot be read.
    """
    path = Path(path)
    return ExcitationSignal.from_dict(read_json(path), source=str(path))


def signal_to_csv(sig: ExcitationSignal) -> str:
    """The text of ``signal.csv`` for a test signal.

    Parameters
    ----------
    sig : ExcitationSignal
        The signal to write.

    Returns
    -------
    str
        Columns ``time_s,u`` (s, input units), warm-up periods first, full precision.
    """
    table = np.column_stack([sig.time_s(), sig.waveform()])
    buffer = io.StringIO()
    np.savetxt(buffer, table, fmt="%.17g", delimiter=",", header="time_s,u", comments="")
    return buffer.getvalue()
