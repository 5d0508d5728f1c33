"""Compression of a synchronized log-sweep response: linear IR apart from the harmonic IRs.

For Novák's synchronized sweep ``x(t) = A sin(phi(t))`` the k-th harmonic ``sin(k phi(t))`` is the
sweep itself advanced by ``L ln k``. Deconvolving the response by the sweep therefore gives, on one
circular time axis, the linear IR at lag 0 and the IR of harmonic k at lag ``-L ln k`` (wrapped to
the end of the period). Windowing them apart separates the linear part from the distortion.
Sample alignment and FFT normalization as in :mod:`smcid.sigcomp._compress`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from smcid._common.errors import DataError
from smcid.sigcomp._averaging import average_periods, period_matrix
from smcid.sigcomp._signals import ExcitationSignal

# Band-limited pulses ring before they arrive as much as after: each window opens this share
# of the smallest gap between arrivals ahead of its predicted arrival.
_PRE_ARRIVAL_SHARE = 0.4
# Octaves over which the inverse filter fades in above f_start and out below f_stop; narrower
# tapers make pulses ring longer than the gap between harmonics (measured: 0.5 octave -> 15 %
# error near f_start, 1 octave -> 0.3 %).
_TAPER_OCTAVES = 1.0


def _floats(values: np.ndarray) -> list[float]:
    return [float(v) for v in values]


@dataclass(frozen=True)
class SweepCompressionResult:
    """Linear and harmonic impulse/frequency responses from a synchronized log sweep.

    Attributes
    ----------
    impulse_response : numpy.ndarray
        The whole circular deconvolution, shape (N,): linear IR at lag 0, harmonic k at
        lag ``-harmonic_delays_s[k-1] * fs`` (mod N).
    harmonic_impulse_responses : numpy.ndarray
        Shape (n_harmonics, N): row k-1 is ``impulse_response`` inside the window of harmonic k
        and zero elsewhere (row 0 is the linear IR), on the same circular lag axis.
    harmonic_delays_s : numpy.ndarray
        Predicted pre-arrival time ``L ln k`` in s of harmonic k = 1..n_harmonics.
    windows : numpy.ndarray
        Shape (n_harmonics, 2): first and one-past-last lag (samples, the first possibly
        negative = wrapped) of each window.
    frequency_hz : numpy.ndarray
        Bin frequencies in Hz for k = 0..N/2.
    harmonic_frequency_responses : numpy.ndarray
        Shape (n_harmonics, N/2+1), complex: spectrum of each windowed IR with its predicted
        delay removed, as a function of the *output* frequency. For a polynomial Hammerstein
        system it is the branch filter times the power-reduction coefficient of that harmonic.
    harmonic_masks : numpy.ndarray
        Shape (n_harmonics, N/2+1): True where harmonic k is identified: inside the flat part of
        the inverse filter (one octave in from f_start and from f_stop) and above k times its
        lower edge.
    response_noise_std : float or None
        Pooled noise std of the averaged response period (response units, not IR units); None
        with one period.
    periods : int
    fs_hz : float
    """

    impulse_response: np.ndarray
    harmonic_impulse_responses: np.ndarray
    harmonic_delays_s: np.ndarray
    windows: np.ndarray
    frequency_hz: np.ndarray
    harmonic_frequency_responses: np.ndarray
    harmonic_masks: np.ndarray
    response_noise_std: float | None
    periods: int
    fs_hz: float

    @property
    def linear_impulse_response(self) -> np.ndarray:
        """The linear (first-harmonic) IR, shape (N,), windowed apart from the harmonics."""
        return self.harmonic_impulse_responses[0]

    @property
    def linear_frequency_response(self) -> np.ndarray:
        """The linear frequency response on ``frequency_hz`` (valid where ``harmonic_masks[0]``)."""
        return self.harmonic_frequency_responses[0]

    def frd(self, order: int = 1, masked: bool = False) -> control.FrequencyResponseData:
        """Frequency response of harmonic ``order`` (1 = linear) as a python-control FRD.

        Omega in rad/s; only the identified bins unless ``masked`` (0 Hz is always left out).
        """
        if not 1 <= order <= self.harmonic_masks.shape[0]:
            raise DataError(f"order={order} must be in 1..{self.harmonic_masks.shape[0]}")
        keep = np.ones(self.frequency_hz.shape, bool) if masked else self.harmonic_masks[order - 1]
        keep = keep.copy()
        keep[0] = False
        response = self.harmonic_frequency_responses[order - 1][keep]
        return control.FrequencyResponseData(response, 2.0 * np.pi * self.frequency_hz[keep])

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: delays, windows and per-harmonic responses (real/imag apart)."""
        return {
            "n_samples": int(self.impulse_response.shape[-1]),
            "fs_hz": self.fs_hz,
            "periods": self.periods,
            "response_noise_std": self.response_noise_std,
            "harmonic_delays_s": _floats(self.harmonic_delays_s),
            "windows": [[int(a), int(b)] for a, b in self.windows],
            "frequency_hz": _floats(self.frequency_hz),
            "harmonics": [
                {
                    "order": order + 1,
                    "frequency_response_re": _floats(h.real),
                    "frequency_response_im": _floats(h.imag),
                    "mask": [bool(v) for v in mask],
                    "impulse_response": _floats(ir),
                }
                for order, (h, mask, ir) in enumerate(
                    zip(
                        self.harmonic_frequency_responses,
                        self.harmonic_masks,
                        self.harmonic_impulse_responses,
                        strict=True,
                    )
                )
            ],
        }


def _band_taper(frequency_hz: np.ndarray, f_start_hz: float, f_stop_hz: float) -> np.ndarray:
    """Weight of the inverse filter: 1 inside the band, raised-cosine (in log f) to 0 at its ends.

    A brick-wall band limit would make every pulse ring for ~1/f_start, far into the windows of
    the others; the taper keeps the pulses compact. Each taper spans _TAPER_OCTAVES octaves (at
    most a third of the band).
    """
    octaves = min(_TAPER_OCTAVES, np.log2(f_stop_hz / f_start_hz) / 3.0)
    lo, hi = f_start_hz * 2.0**octaves, f_stop_hz / 2.0**octaves
    weight = np.zeros_like(frequency_hz)
    with np.errstate(divide="ignore"):
        log_f = np.log2(frequency_hz)
    rising = (frequency_hz > f_start_hz) & (frequency_hz < lo)
    weight[rising] = 0.5 - 0.5 * np.cos(np.pi * (log_f[rising] - np.log2(f_start_hz)) / octaves)
    falling = (frequency_hz > hi) & (frequency_hz < f_stop_hz)
    weight[falling] = 0.5 - 0.5 * np.cos(np.pi * (np.log2(f_stop_hz) - log_f[falling]) / octaves)
    weight[(frequency_hz >= lo) & (frequency_hz <= hi)] = 1.0
    return weight


def _windows(delays: np.ndarray, n: int, n_harmonics: int) -> np.ndarray:
    """Lag windows [start, stop) of harmonics 1..M on the circular axis (see module notes)."""
    gaps = np.diff(delays)
    pre = max(1, math.floor(_PRE_ARRIVAL_SHARE * gaps.min())) if n_harmonics > 1 else 1
    arrivals = -delays  # fractional lags, harmonic k at -L ln k * fs
    starts = np.floor(arrivals).astype(int) - pre
    stops = np.empty_like(starts)
    stops[1:] = starts[:-1]
    stops[0] = n + starts[-1]
    return np.column_stack([starts, stops])


def compress_sweep(
    response: Any,
    signal: ExcitationSignal,
    *,
    n_harmonics: int = 3,
) -> SweepCompressionResult:
    """Deconvolve a periodic log-sweep response and window the linear and harmonic IRs apart.

    Parameters
    ----------
    response : array_like
        Measured output, shape (n,) with ``n >= (warmup + periods) * n_samples``, any unit,
        sampled at ``t = m / fs``. Not modified.
    signal : ExcitationSignal
        The log sweep that was played (``kind == "log"``).
    n_harmonics : int
        Number of orders to separate, 1 = linear only.

    Returns
    -------
    SweepCompressionResult

    Raises
    ------
    DataError
        ``signal`` not a log sweep, ``n_harmonics`` < 1 or too many for the period (the harmonic
        windows would overlap the linear IR or be under 4 samples wide), response too short or
        with NaN/inf.

    Notes
    -----
    The inverse filter is the exact ``1/X`` of the played period, faded to zero (raised cosine in
    log f, one octave) towards f_start and f_stop so the pulses stay compact; in its flat part
    the linear circular IR is exact. Harmonic k is identified for output frequencies from k times
    the flat part's lower edge (below, the sweep never drove it) to its upper edge. Windows open
    0.4 of the smallest arrival gap before each predicted arrival. A bias only moves the 0 Hz bin,
    which is never identified here.
    """
    delays_s = _harmonic_delays_s(signal, n_harmonics)
    n = signal.n_samples
    matrix = period_matrix(response, n, periods=signal.periods, warmup=signal.warmup)
    average = average_periods(matrix, warmup=signal.warmup, name="response", detail=False)
    full, band = _deconvolved(average.mean, signal)
    delays = delays_s * signal.fs_hz
    windows = _windows(delays, n, n_harmonics)
    separated = _windowed(full, windows)
    shift = np.exp(-2j * np.pi * np.outer(delays, np.arange(n // 2 + 1)) / n)
    frequency_hz = signal.frequency_hz
    # Harmonic k is driven only from k * f_start on; keep the same taper margin above it.
    first_flat_hz = frequency_hz[band][0] if band.any() else np.inf
    masks = np.array(
        [band & (frequency_hz >= order * first_flat_hz) for order in range(1, n_harmonics + 1)]
    )
    return SweepCompressionResult(
        impulse_response=full,
        harmonic_impulse_responses=separated,
        harmonic_delays_s=delays_s,
        windows=windows,
        frequency_hz=frequency_hz,
        harmonic_frequency_responses=np.fft.rfft(separated, axis=-1) * shift,
        harmonic_masks=masks,
        response_noise_std=average.noise_std,
        periods=signal.periods,
        fs_hz=signal.fs_hz,
    )


def _harmonic_delays_s(signal: Any, n_harmonics: Any) -> np.ndarray:
    """Pre-arrival times ``L ln k`` (s) of harmonics k = 1..n_harmonics, checked to be apart
    from each other and within half the period."""
    if not isinstance(signal, ExcitationSignal) or signal.kind != "log":
        kind = getattr(signal, "kind", type(signal).__name__)
        raise DataError(f"signal kind={kind!r}: compress_sweep needs a log sweep (kind='log')")
    if isinstance(n_harmonics, bool) or not isinstance(n_harmonics, int) or n_harmonics < 1:
        raise DataError(f"n_harmonics={n_harmonics!r} must be an integer >= 1")
    n, fs = signal.n_samples, signal.fs_hz
    delays_s = np.array([signal.harmonic_delay_s(k) for k in range(1, n_harmonics + 1)])
    delays = delays_s * fs
    if n_harmonics > 1 and np.diff(delays).min() < 4:
        raise DataError(
            f"n_harmonics={n_harmonics}: harmonics {n_harmonics - 1} and {n_harmonics} arrive "
            f"{np.diff(delays).min():.1f} samples apart (< 4); use fewer or a slower sweep"
        )
    if delays[-1] > n / 2:
        raise DataError(
            f"n_harmonics={n_harmonics}: harmonic {n_harmonics} arrives {delays_s[-1]:.4g} s "
            f"early, more than half the period ({n / fs / 2:.4g} s); use fewer or a longer period"
        )
    return delays_s


def _deconvolved(
    mean_period: np.ndarray, signal: ExcitationSignal
) -> tuple[np.ndarray, np.ndarray]:
    """The circular deconvolution of the mean period by the sweep, through the tapered
    inverse filter, and the bins where that filter is exact (its flat part)."""
    weight = _band_taper(signal.frequency_hz, signal.f_start_hz, signal.f_stop_hz)
    sweep_half = signal.half_spectrum
    inverse = np.zeros_like(sweep_half)
    inverse[weight > 0] = weight[weight > 0] / sweep_half[weight > 0]
    full = np.fft.irfft(np.fft.rfft(mean_period) * inverse, n=signal.n_samples)
    return full, weight == 1.0


def _windowed(full: np.ndarray, windows: np.ndarray) -> np.ndarray:
    """One row per harmonic: ``full`` inside its lag window, zero elsewhere."""
    n = full.size
    lags = np.arange(n)
    separated = np.zeros((len(windows), n))
    for order, (start, stop) in enumerate(windows):
        inside = ((lags - start) % n) < (stop - start)
        separated[order, inside] = full[inside]
    return separated
