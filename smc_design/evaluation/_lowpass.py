"""The zero-phase 2nd-order Butterworth low-pass and the periodic Hann window of the chattering
metrics (docs/method.md §10.3), in numpy and one compiled recursion.

They are what ``scipy.signal.butter(2, f, fs=fs, output="sos")``, ``sosfiltfilt`` (odd
padding, steady-state initial conditions) and ``get_window("hann", n)`` compute, to rounding;
scipy.signal itself takes longer to import than a validation of a small plant takes to run.

The section (bilinear transform with the cut-off prewarped, ``K = tan(π·f/fs)``)::

    b = (K², 2K², K²)/N,   a = (1, 2(K² - 1)/N, (1 - √2·K + K²)/N),   N = 1 + √2·K + K²
"""

from __future__ import annotations

import math

import numba
import numpy as np


def butter2(cutoff_hz: float, fs_hz: float) -> np.ndarray:
    """``[b0, b1, b2, a1, a2]`` of the 2nd-order Butterworth low-pass (module notes)."""
    K = math.tan(math.pi * cutoff_hz / fs_hz)
    norm = 1.0 + math.sqrt(2.0) * K + K * K
    b0 = K * K / norm
    return np.array(
        [b0, 2.0 * b0, b0, 2.0 * (K * K - 1.0) / norm, (1.0 - math.sqrt(2.0) * K + K * K) / norm]
    )


def _steady_state(section: np.ndarray) -> np.ndarray:
    """The transposed direct-form state of a unit step at rest (``lfilter_zi``)."""
    b0, b1, b2, a1, a2 = section
    system = np.array([[1.0 + a1, -1.0], [a2, 1.0]])
    return np.linalg.solve(system, np.array([b1 - a1 * b0, b2 - a2 * b0]))


@numba.njit(cache=True)
def _biquad(x, section, z0, z1):  # pragma: no cover - compiled
    b0, b1, b2, a1, a2 = section[0], section[1], section[2], section[3], section[4]
    y = np.empty_like(x)
    for n in range(x.size):
        y[n] = b0 * x[n] + z0
        z0 = b1 * x[n] - a1 * y[n] + z1
        z1 = b2 * x[n] - a2 * y[n]
    return y


def zero_phase_lowpass(x: np.ndarray, cutoff_hz: float, fs_hz: float, padlen: int) -> np.ndarray:
    """``x`` (rows, time last) through the section forwards and backwards, padded at both ends
    by ``padlen`` samples of its odd extension, each pass started in the steady state of its
    first sample (scipy's ``sosfiltfilt``)."""
    section = butter2(cutoff_hz, fs_hz)
    zi = _steady_state(section)
    x = np.atleast_2d(np.asarray(x, dtype=float))
    out = np.empty_like(x)
    for row, xi in enumerate(x):
        if padlen > 0:
            left = 2.0 * xi[0] - xi[padlen:0:-1]
            right = 2.0 * xi[-1] - xi[-2 : -(padlen + 2) : -1]
            xi = np.concatenate([left, xi, right])
        y = _biquad(xi, section, zi[0] * xi[0], zi[1] * xi[0])
        y = _biquad(y[::-1].copy(), section, zi[0] * y[-1], zi[1] * y[-1])[::-1]
        out[row] = y[padlen : y.size - padlen]
    return out


def hann_periodic(n: int) -> np.ndarray:
    """The periodic Hann window of ``n`` samples, ``0.5 - 0.5·cos(2π·k/n)``."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)
