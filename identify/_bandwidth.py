"""The IDIM cut-off from the data: the band where the output stands above its noise floor.

The inverse model differentiates the output, so its noise is amplified by ``(2 pi f)^2`` (q'')
or ``2 pi f`` (q' from a velocity log) and enters the regressor, where it biases J (and B)
towards zero (errors in variables: the bias is about minus the noise-to-signal power ratio of
the acceleration column). The cut-off is therefore chosen so that, in the band the least
squares use (below the parallel filter, about half the cut-off; docs/method.md §6.10), the
differentiated noise carries at most :data:`NOISE_TO_SIGNAL` of the power of the
differentiated signal:

1. the spectrum of the differenced output (second difference of a position, first of a
   velocity) is estimated by Welch averages on at most :data:`MAX_SEGMENTS` segments spread
   over the log (the differencing whitens the steep spectrum of a position, so a Hann window
   does not leak);
2. the noise floor is the larger of the quantization floor ``step^2 / 12`` (when the output
   sits on a grid of one step, as an encoder's does) and the floor seen at the top of the
   spectrum (its lower quartile over the upper fifth of the band, which contains signal
   when the input excites it: the floor is then overestimated and the cut-off conservative);
3. the highest cut-off of a geometric ladder (at most :data:`MAX_CUTOFF_SHARE` of fs) whose
   band keeps the noise-to-signal ratio below the limit is chosen; the excited band of the
   input, where 99.9 % of its differenced power lies, bounds it from above;
4. a short log bounds it from below: the filters' edges must leave rows to fit
   (``lowest_hz``, :func:`smcid.identify._idim.lowest_cutoff_hz`).

The result is a starting point, not a proof: :mod:`smcid.identify._sensitivity` refits around it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Largest cut-off, as a share of the sampling rate: the central differences and the held
#: mean err by about (2 pi f Ts)^2 / 12 at a frequency f of the band (0.13 % at fs/50).
MAX_CUTOFF_SHARE = 0.04
#: Smallest cut-off, as a share of the sampling rate.
MIN_CUTOFF_SHARE = 0.005
#: Cut-offs tried, from the largest down, each this factor below the previous one.
LADDER_STEP = 2.0**0.25
#: Largest accepted noise-to-signal power ratio of the differentiated output in the band used.
NOISE_TO_SIGNAL = 2e-3
#: Share of the input's (differenced) power that defines its excited band.
INPUT_POWER_SHARE = 0.999
#: Band the least squares use, as a share of the cut-off (the parallel filter's corner).
BAND_SHARE = 0.5
SEGMENT_SAMPLES = 1024
MAX_SEGMENTS = 64
#: Share of the band at its top where the noise floor is read.
FLOOR_BAND_SHARE = 0.2


@dataclass(frozen=True)
class CutoffChoice:
    """The cut-off chosen for a log, and the figures it was chosen from.

    Attributes
    ----------
    cutoff_hz : float
        Butterworth cut-off on the output, Hz.
    noise_floor : float
        One-sided PSD of the output noise, (rad or m)²/Hz ((rad/s or m/s)²/Hz for velocity).
    quantization_step : float or None
        Step of the grid the output sits on (rad, m, rad/s, m/s), None when it does not.
    floor_source : str
        ``"quantization"`` or ``"spectrum"``: which estimate set the floor.
    input_band_hz : float
        Frequency below which 99.9 % of the differenced input's power lies, Hz.
    noise_to_signal : float
        Noise-to-signal power ratio of the differentiated output in the band at the cut-off.
    limited_by : str
        ``"noise"``, ``"input band"``, ``"maximum"`` (MAX_CUTOFF_SHARE of fs) or
        ``"log length"`` (raised to the lowest cut-off the log's length allows).
    """

    cutoff_hz: float
    noise_floor: float
    quantization_step: float | None
    floor_source: str
    input_band_hz: float
    noise_to_signal: float
    limited_by: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics``."""
        return {
            "cutoff_hz": self.cutoff_hz,
            "noise_floor": self.noise_floor,
            "quantization_step": self.quantization_step,
            "floor_source": self.floor_source,
            "input_band_hz": self.input_band_hz,
            "noise_to_signal": self.noise_to_signal,
            "limited_by": self.limited_by,
        }


def quantization_step(y: np.ndarray, *, max_samples: int = 50_000) -> float | None:
    """The grid step of ``y`` when (nearly) every sample-to-sample change is a whole multiple
    of the smallest nonzero change, else None.

    Parameters
    ----------
    y : numpy.ndarray
        The recorded output (any unit); a strided subsample of ``max_samples`` is examined.
    """
    stride = max(1, (y.size - 1) // max_samples)
    steps = np.abs(np.diff(y[::stride][: max_samples + 1]))
    steps = steps[steps > 0]
    if steps.size < 16:
        return None
    step = float(steps.min())
    scale = float(np.max(np.abs(y[::stride])))
    # A change smaller than float rounding of the values is no grid step.
    if step <= 64 * np.finfo(float).eps * max(scale, step):
        return None
    ratio = steps / step
    on_grid = np.abs(ratio - np.round(ratio)) <= 1e-3 * np.maximum(ratio, 1.0)
    return step if np.count_nonzero(on_grid) >= 0.99 * steps.size else None


def _welch(x: np.ndarray, fs_hz: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD of ``x``: back-to-back segments of ``nperseg`` samples (the rest
    dropped), each with its mean removed and a periodic Hann window, periodograms averaged.

    The same estimate as ``scipy.signal.welch(x, fs, nperseg=nperseg, noverlap=0,
    detrend="constant")``, in numpy: importing scipy.signal would cost every identification
    more time than the estimate itself.
    """
    count = x.size // nperseg
    segments = x[: count * nperseg].reshape(count, nperseg)
    segments = segments - segments.mean(axis=1, keepdims=True)
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    power = np.abs(np.fft.rfft(segments * window, axis=1)) ** 2
    psd = power.mean(axis=0) / (fs_hz * float(np.sum(window**2)))
    # One-sided: every bin but 0 Hz (and Nyquist for an even length) counts twice.
    psd[1 : None if nperseg % 2 else -1] *= 2.0
    return np.fft.rfftfreq(nperseg, 1.0 / fs_hz), psd


def _difference_spectrum(x: np.ndarray, order: int, fs_hz: float) -> tuple[np.ndarray, ...]:
    """Welch PSD of the ``order``-th difference of x (times fs^order) on spread segments, and
    ``|D(f)|^2`` of that difference (so that a white x of PSD N gives ``N |D|^2``)."""
    n = SEGMENT_SAMPLES
    if x.size - order <= 2 * n:
        segments = np.diff(x, n=order) * fs_hz**order
        nperseg = max(16, 2 ** int(math.log2(max(segments.size // 4, 16))))
    else:
        # Only the segments are differenced: a long log is not copied.
        count = min(MAX_SEGMENTS, (x.size - order) // n)
        starts = np.linspace(0, x.size - order - n, count).astype(np.int64)
        segments = np.concatenate([np.diff(x[s : s + n + order], n=order) for s in starts])
        segments *= fs_hz**order
        nperseg = n
    f, p = _welch(segments, fs_hz, min(nperseg, segments.size))
    omega = 2 * np.pi * f / fs_hz
    gain = ((2 - 2 * np.cos(omega)) if order == 2 else (2 - 2 * np.cos(omega)) ** 0.5) * fs_hz
    gain = gain * fs_hz ** (order - 1)
    return f, p, gain**2


def choose_cutoff(
    y: np.ndarray, u: np.ndarray, *, fs_hz: float, output_kind: str, lowest_hz: float = 0.0
) -> CutoffChoice:
    """The IDIM cut-off for an output ``y`` (position or velocity) and input ``u``.

    Parameters
    ----------
    y : numpy.ndarray
        Output in SI units (rad, m, rad/s or m/s).
    u : numpy.ndarray
        Input (any unit).
    fs_hz : float
        Sampling rate, Hz.
    output_kind : str
        ``"position"`` or ``"velocity"``.
    lowest_hz : float
        Lowest cut-off the log allows, Hz: a lower one is raised to it (``"log length"``).

    Returns
    -------
    CutoffChoice
        The cut-off chosen (Hz) with the figures it was chosen from: the output's noise floor
        and its source, the quantization step, the input's band (Hz), the noise-to-signal
        ratio, and what limited the cut-off.
    """
    # Values near the float range overflow here; the estimator's range check reports them.
    with np.errstate(all="ignore"):
        return _choose_cutoff(y, u, fs_hz, output_kind, lowest_hz)


def _choose_cutoff(
    y: np.ndarray, u: np.ndarray, fs_hz: float, output_kind: str, lowest_hz: float
) -> CutoffChoice:
    order = 2 if output_kind == "position" else 1
    f, p, gain2 = _difference_spectrum(y, order, fs_hz)
    step = quantization_step(y)
    quantization_floor = 0.0 if step is None else 2.0 * step**2 / 12.0 / fs_hz
    top = f >= (0.5 - 0.5 * FLOOR_BAND_SHARE) * fs_hz
    ratio = p[top] / np.maximum(gain2[top], 1e-300)
    spectral_floor = float(np.quantile(ratio, 0.25)) if ratio.size else 0.0
    floor = max(quantization_floor, spectral_floor)
    source = "quantization" if quantization_floor >= spectral_floor and step else "spectrum"
    fu, pu, _ = _difference_spectrum(u, 1, fs_hz)
    cumulative = np.cumsum(pu)
    input_band = float(
        fu[min(np.searchsorted(cumulative, INPUT_POWER_SHARE * cumulative[-1]), fu.size - 1)]
    )
    noise = floor * gain2
    signal_power = np.maximum(p - noise, 0.0)
    cutoff = MAX_CUTOFF_SHARE * fs_hz
    limited_by = "maximum"
    if input_band < cutoff:
        cutoff, limited_by = max(input_band, MIN_CUTOFF_SHARE * fs_hz), "input band"
    share = math.inf
    while True:
        band = (f > 0) & (f <= BAND_SHARE * cutoff)
        total = float(np.sum(signal_power[band]))
        share = float(np.sum(noise[band])) / total if total > 0 else math.inf
        if share <= NOISE_TO_SIGNAL or cutoff / LADDER_STEP < MIN_CUTOFF_SHARE * fs_hz:
            break
        cutoff /= LADDER_STEP
        limited_by = "noise"
    cutoff = float(f"{cutoff:.4g}")
    if cutoff < lowest_hz:
        cutoff, limited_by = lowest_hz, "log length"
    return CutoffChoice(
        cutoff_hz=cutoff,
        noise_floor=floor,
        quantization_step=step,
        floor_source=source,
        input_band_hz=input_band,
        noise_to_signal=share,
        limited_by=limited_by,
    )
