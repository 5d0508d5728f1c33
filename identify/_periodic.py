"""Does a logged input look like a periodic test signal played without its description?

A TSP or a periodic sweep from ``smcid excite`` repeats exactly every period and spreads its
energy over a wide band; signal compression needs its ``signal.json`` (the ideal signal and
where it starts). A log of one whose sidecar is missing would otherwise go to the inverse model
without a word, and the compression's advantages (a known test signal, period averaging) would
be lost silently. :func:`periodic_input` finds the period from the input's normalised
autocorrelation (:data:`MIN_CORRELATION`, at least :data:`MIN_PERIODS` periods in the log) and
checks the band (:data:`MIN_BAND_SHARE` of the bins below fs/4 within 20 dB of the strongest):
a sine or a square wave repeats too, but is no test signal for compression.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._filterbank import fast_length

#: Normalised autocorrelation at the period above which the input repeats.
MIN_CORRELATION = 0.95
#: Whole periods the log must hold.
MIN_PERIODS = 2
#: Shortest period looked for, samples.
MIN_PERIOD = 64
#: Share of one period's bins below fs/4 within 20 dB of the strongest, for a broadband signal.
MIN_BAND_SHARE = 0.2
#: The test reads at most this many samples (from the log's start).
MAX_SAMPLES = 1 << 18


@dataclass(frozen=True)
class PeriodicInput:
    """A periodic, broadband input: its period and how exactly it repeats.

    Attributes
    ----------
    period : int
        Samples per period.
    correlation : float
        Normalised autocorrelation of the input at the period (1: exact repetition).
    periods : int
        Whole periods in the part of the log read.
    """

    period: int
    correlation: float
    periods: int

    def warning(self, fs_hz: float) -> str:
        """What the log looks like and how to give its description."""
        return (
            f"the input repeats every {self.period} samples ({self.period / fs_hz:.6g} s; "
            f"correlation {self.correlation:.3f} over {self.periods} periods) over a wide "
            f"band: it looks like a periodic test signal (a TSP or sweep from smcid excite) "
            f"logged without its signal.json; give it with --excitation signal.json for the "
            f"signal compression; the inverse model (IDIM) is used instead"
        )


def periodic_input(u: np.ndarray) -> PeriodicInput | None:
    """The period of ``u`` if it repeats (and is broadband), else None."""
    x = np.asarray(u[:MAX_SAMPLES], dtype=float)
    n = x.size
    if n < MIN_PERIODS * MIN_PERIOD:
        return None
    peak = float(np.max(np.abs(x)))
    if not peak > 0:
        return None
    # Scaled first: values near the float range must not overflow (checked later).
    x = x / peak
    x = x - x.mean()
    energy = np.cumsum(x**2)
    if energy[-1] <= 0.0:
        return None
    n_fft = fast_length(2 * n)
    spectrum = np.fft.rfft(x, n_fft)
    products = np.fft.irfft(np.abs(spectrum) ** 2, n_fft)[: n // MIN_PERIODS + 1]
    lags = np.arange(MIN_PERIOD, products.size)
    if lags.size == 0:
        return None
    # sum x[i] x[i + L] over the overlap, normalised by the energies of both parts
    head = energy[n - 1 - lags]
    tail = energy[-1] - energy[lags - 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        correlation = products[lags] / np.sqrt(head * tail)
    correlation = np.nan_to_num(correlation)
    best = int(np.argmax(correlation))
    value = float(correlation[best])
    if value < MIN_CORRELATION:
        return None
    period = int(lags[best])
    # The shortest lag repeating as well: a signal of period N also repeats at 2N.
    close = np.flatnonzero(correlation >= value - 0.01)
    period = int(lags[close[0]])
    if not _broadband(x[:period]):
        return None
    return PeriodicInput(
        period=period, correlation=float(correlation[close[0]]), periods=n // period
    )


def _broadband(period: np.ndarray) -> bool:
    """At least :data:`MIN_BAND_SHARE` of the bins below fs/4 within 20 dB of the strongest."""
    power = np.abs(np.fft.rfft(period)) ** 2
    band = power[1 : max(2, power.size // 2)]
    if band.size < 8 or band.max() <= 0.0:
        return False
    return float(np.mean(band >= 0.01 * band.max())) >= MIN_BAND_SHARE
