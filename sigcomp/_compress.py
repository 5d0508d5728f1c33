"""Aoshima's signal-compression method: periodic response -> circular impulse response.

Sample-alignment convention (the whole of smcid uses it): the input ``u[n]`` is held constant over
``[n/fs, (n+1)/fs)`` (zero-order hold) and the response ``y[n]`` is sampled at ``t = n/fs``.
Sample n of the impulse response is the response at lag n:
``y[n] = sum_l h[l] u[n - l]`` (indices mod N in steady state). A strictly proper plant therefore
has ``h[0]`` equal only to its circular alias; e.g. the velocity of ``k/(J s + B)`` gives
``h[n] = (k/B)(1 - a) a^(n-1) / (1 - a^N)`` for 1 <= n < N and ``h[0] = (k/B)(1 - a) a^(N-1) /
(1 - a^N)``, with ``a = exp(-B/(J fs))``.

FFTs are unnormalized forward, ``1/N`` inverse (numpy's default); only bins 0..N/2 are kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from smcid._common.errors import DataError
from smcid.sigcomp._averaging import (
    UNDEFINED_SCATTER,
    average_periods,
    check_reduced_finite,
    period_matrix,
)
from smcid.sigcomp._signals import ExcitationSignal
from smcid.sigcomp._sweep import SweepCompressionResult, compress_sweep

__all__ = [
    "MODES",
    "NOISE_MODELS",
    "CompressionResult",
    "SweepCompressionResult",
    "compress",
    "compress_sweep",
]

MODES = ("ideal", "measured-input")
NOISE_MODELS = ("white", "per-bin")


def _floats(values: np.ndarray | None) -> list[float] | None:
    return None if values is None else [float(v) for v in values]


@dataclass(frozen=True)
class CompressionResult:
    """Circular impulse response and frequency response recovered by signal compression.

    Attributes
    ----------
    impulse_response : numpy.ndarray
        Circular IR, shape (N,); sample n is the response at lag n (see the module notes), in
        response units per input unit per sample. It sums ``h[n + pN]`` over p (periodic
        measurement aliases the tail); without a bias and with no measured DC input the DC bin
        is unknown, so the IR is then the one with zero mean.
    impulse_response_std : numpy.ndarray or None
        Standard deviation of each IR sample from the period-to-period scatter, shape (N,); the
        circular deconvolution spreads the noise evenly, so every sample has the same value.
        None with a single period.
    frequency_hz : numpy.ndarray
        Bin frequencies ``k fs / N`` in Hz for k = 0..N/2.
    frequency_response : numpy.ndarray
        Complex response ``G[k]`` per bin (the DFT of ``impulse_response``); at bins with no input
        energy it is the regularized value (0 where the input has none at all).
    frequency_response_std : numpy.ndarray or None
        ``sqrt(E|G_hat - G|^2)`` per bin from the scatter; None with a single period.
    coherence : numpy.ndarray or None
        Ordinary coherence per bin (0..1) from the per-period spectra; None with a single period.
    mask : numpy.ndarray
        True where the bin is usable: enough input energy and coherence >= the threshold.
    noise_std : float or None
        RMS standard deviation of the IR samples (the honest noise level); None with one period.
    periods : int
        Number of averaged periods.
    fs_hz : float
        Sample rate in Hz.
    mode : str
        ``"ideal"`` (inverse filter of the known signal) or ``"measured-input"``.
    noise_model : str
        ``"white"`` (noise variance from the time-domain scatter, assumed white) or ``"per-bin"``.
    notes : tuple of str
        Caveats worth showing a user (unknown DC bin, undefined scatter, masked bins).
    """

    impulse_response: np.ndarray
    impulse_response_std: np.ndarray | None
    frequency_hz: np.ndarray
    frequency_response: np.ndarray
    frequency_response_std: np.ndarray | None
    coherence: np.ndarray | None
    mask: np.ndarray
    noise_std: float | None
    periods: int
    fs_hz: float
    mode: str
    noise_model: str
    notes: tuple[str, ...] = ()

    @property
    def n_samples(self) -> int:
        """Samples per period N."""
        return int(self.impulse_response.shape[-1])

    @property
    def masked_frequencies_hz(self) -> np.ndarray:
        """Frequencies in Hz of the bins flagged unusable."""
        return self.frequency_hz[~self.mask]

    def frd(self, masked: bool = False) -> control.FrequencyResponseData:
        """The frequency response as a python-control FRD object (omega in rad/s).

        Parameters
        ----------
        masked : bool
            False (default): only usable bins, and never the 0 Hz bin; True: every bin but 0 Hz.
        """
        keep = np.ones_like(self.mask) if masked else self.mask.copy()
        keep[0] = False
        omega = 2.0 * np.pi * self.frequency_hz[keep]
        return control.FrequencyResponseData(self.frequency_response[keep], omega)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: scalars, per-bin lists (real and imaginary parts apart) and the IR."""
        return {
            "mode": self.mode,
            "noise_model": self.noise_model,
            "n_samples": self.n_samples,
            "fs_hz": self.fs_hz,
            "periods": self.periods,
            "noise_std": self.noise_std,
            "n_masked_bins": int(np.count_nonzero(~self.mask)),
            "notes": list(self.notes),
            "frequency_hz": _floats(self.frequency_hz),
            "frequency_response_re": _floats(self.frequency_response.real),
            "frequency_response_im": _floats(self.frequency_response.imag),
            "frequency_response_std": _floats(self.frequency_response_std),
            "coherence": _floats(self.coherence),
            "mask": [bool(v) for v in self.mask],
            "impulse_response": _floats(self.impulse_response),
            "impulse_response_std": _floats(self.impulse_response_std),
        }


def _coherence(mean_power: np.ndarray, var_of_mean: np.ndarray | float, periods: int) -> np.ndarray:
    """Ordinary coherence ``|mean Y|^2 / mean |Y_p|^2`` written with the variance of the mean.

    Bins with neither signal nor noise get 0.
    """
    total = mean_power + (periods - 1) * var_of_mean
    if np.ndim(var_of_mean) == 0 and var_of_mean > 0:
        return np.divide(mean_power, total, out=total)
    out = np.zeros_like(total)
    np.divide(mean_power, total, out=out, where=total > 0)
    return out


def _ir_std(var_g: np.ndarray, n: int) -> float:
    """RMS std of the IR from per-bin variances of G over bins 0..N/2 (bins independent)."""
    full_sum = var_g[0] + var_g[-1] + 2.0 * np.sum(var_g[1:-1])
    return float(np.sqrt(full_sum) / n)


def _power(z: np.ndarray) -> np.ndarray:
    return z.real * z.real + z.imag * z.imag


def _scatter_of_mean(spectra: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """Per-bin variance of the mean of P spectra, from their scatter (P >= 2)."""
    periods = spectra.shape[0]
    return _power(spectra - mean).sum(axis=0) / (periods * (periods - 1))


@dataclass(frozen=True)
class _Estimate:
    """Per-bin estimate before masking: G, its variance, coherence and the input power."""

    g: np.ndarray
    var_g: np.ndarray | None
    coherence: np.ndarray | None
    input_power: np.ndarray


def _ideal_estimate(
    y_matrix: np.ndarray, signal: ExcitationSignal, *, regularization: float, noise_model: str
) -> _Estimate:
    """Deconvolve the mean period by the known spectrum of the played period."""
    n, periods = signal.n_samples, signal.periods
    power = signal.half_power
    inverse = signal.inverse_half_spectrum(regularization)
    if noise_model == "white":
        average = average_periods(y_matrix, warmup=signal.warmup, name="response", detail=False)
        y_mean = np.fft.rfft(average.mean)
        # White noise has the same variance n * sigma^2 in every bin: keep it a scalar.
        var_y = None if periods == 1 else n * average.noise_std**2
    else:
        y_spectra = np.fft.rfft(y_matrix, axis=-1)
        y_mean = y_spectra.mean(axis=0)
        check_reduced_finite("response", y_mean, y_matrix, signal.warmup * n)
        var_y = None if periods == 1 else _scatter_of_mean(y_spectra, y_mean)
    if var_y is None:
        return _Estimate(g=y_mean * inverse, var_g=None, coherence=None, input_power=power)
    return _Estimate(
        g=y_mean * inverse,
        var_g=var_y * signal.inverse_half_power(regularization),
        coherence=_coherence(_power(y_mean), var_y, periods),
        input_power=power,
    )


def _measured_estimate(
    y_matrix: np.ndarray, u_matrix: np.ndarray, *, regularization: float, offset: int
) -> _Estimate:
    """Deconvolve the mean output period by the mean measured input period, regularized."""
    periods = y_matrix.shape[0]
    u_spectra = np.fft.rfft(u_matrix, axis=-1)
    y_spectra = np.fft.rfft(y_matrix, axis=-1)
    u_mean = u_spectra.mean(axis=0)
    y_mean = y_spectra.mean(axis=0)
    check_reduced_finite("measured_input", u_mean, u_matrix, offset)
    check_reduced_finite("response", y_mean, y_matrix, offset)
    power = _power(u_mean)
    reference = power[1:].max()
    if reference == 0.0:
        raise DataError("measured_input is constant over the measured periods (no excitation)")
    denominator = power + regularization * reference
    g = y_mean * u_mean.conj() / denominator
    if periods == 1:
        return _Estimate(g=g, var_g=None, coherence=None, input_power=power)
    # First order in the noise: G_hat - G = (mean(Y) - G mean(U)) / mean(U).
    var_residual = _scatter_of_mean(y_spectra - g * u_spectra, np.zeros_like(g))
    cross = (y_spectra * u_spectra.conj()).sum(axis=0)
    product = _power(u_spectra).sum(axis=0) * _power(y_spectra).sum(axis=0)
    coherence = np.zeros_like(product)
    np.divide(_power(cross), product, out=coherence, where=product > 0)
    return _Estimate(
        g=g,
        var_g=var_residual * power / denominator**2,
        coherence=coherence,
        input_power=power,
    )


def compress(
    response: Any,
    signal: ExcitationSignal,
    *,
    measured_input: Any = None,
    regularization: float = 1e-6,
    coherence_min: float = 0.9,
    energy_floor_db: float = -40.0,
    noise_model: str | None = None,
) -> CompressionResult:
    """Compress a periodic response into the circular impulse and frequency response.

    Parameters
    ----------
    response : array_like
        Measured output, shape (n,) with ``n >= (warmup + periods) * n_samples`` of ``signal``
        (extra trailing samples are ignored), in any unit; sampled at ``t = m / fs``.
    signal : ExcitationSignal
        The excitation that was played (warm-up periods first).
    measured_input : array_like, optional
        The input actually applied, same length as ``response``, in input units. Given, the
        response is deconvolved by its measured spectrum (measured-input mode); otherwise by the
        ideal inverse filter of ``signal`` (ideal mode).
    regularization : float
        Relative regularization ε: bins are divided by ``max(|U|^2, ε max|U|^2)`` in ideal mode
        (so the inverse is exact wherever the signal has energy) and by ``|U|^2 + ε max|U|^2`` in
        measured-input mode; ``max`` is over the bins above 0 Hz (the bias is not excitation).
    coherence_min : float
        Bins with coherence below this are masked (only when there are >= 2 periods).
    energy_floor_db : float
        Bins whose input power is more than this many dB below the strongest non-DC bin are
        masked.
    noise_model : {"white", "per-bin"}, optional
        How to estimate the noise. ``"white"`` (ideal-mode default) estimates one variance from
        the difference between the mean of the even and of the odd periods and assumes the noise
        white and stationary: one pass over the data, no FFT per period. ``"per-bin"`` (the only
        choice in measured-input mode) uses the spectrum of every period, so coloured noise gets
        the right per-bin variance.

    Returns
    -------
    CompressionResult

    Raises
    ------
    DataError
        Response or input too short, lengths differing, NaN/inf in either (names the index), or
        an option out of range.

    Notes
    -----
    Ideal mode: ``G = FFT(mean period) / H`` with H the DFT of one played period (for an OATSP
    ``1/H = conj(H)/c^2``, the centring shift included). The DC bin of H is ``N * bias``, so a
    biased signal identifies G(0) as well; a zero-mean one cannot, and G(0) is then 0 and masked.
    Measured-input mode: ``G = mean(Y) conj(mean(U)) / (|mean(U)|^2 + ε)``; its variance comes
    from the per-period residuals ``Y_p - G U_p`` to first order.
    """
    mode, noise_model = _mode(
        signal,
        measured_input,
        noise_model,
        regularization=regularization,
        coherence_min=coherence_min,
        energy_floor_db=energy_floor_db,
    )
    n, periods, warmup = signal.n_samples, signal.periods, signal.warmup
    y_matrix = period_matrix(response, n, periods=periods, warmup=warmup, name="response")
    notes: list[str] = []
    if periods == 1:
        notes.append(UNDEFINED_SCATTER)
    if mode == "ideal":
        est = _ideal_estimate(
            y_matrix, signal, regularization=regularization, noise_model=noise_model
        )
        if est.input_power[0] == 0.0:
            notes.append("DC bin unknown: the signal is zero-mean (add a bias to identify G(0))")
    else:
        u_matrix = _input_matrix(measured_input, response, signal)
        est = _measured_estimate(
            y_matrix, u_matrix, regularization=regularization, offset=warmup * n
        )
    mask = _usable_bins(est, energy_floor_db=energy_floor_db, coherence_min=coherence_min)
    n_masked = int(np.count_nonzero(~mask))
    if n_masked:
        notes.append(f"{n_masked} of {mask.size} bins masked (input energy or coherence too low)")
    return _result(est, mask, signal, mode=mode, noise_model=noise_model, notes=tuple(notes))


def _result(
    est: _Estimate,
    mask: np.ndarray,
    signal: ExcitationSignal,
    *,
    mode: str,
    noise_model: str,
    notes: tuple[str, ...],
) -> CompressionResult:
    """The impulse response, the frequency response and their noise from the estimate."""
    n = signal.n_samples
    noise_std = None if est.var_g is None else _ir_std(est.var_g, n)
    return CompressionResult(
        impulse_response=np.fft.irfft(est.g, n=n),
        impulse_response_std=None if noise_std is None else np.full(n, noise_std),
        frequency_hz=signal.frequency_hz,
        frequency_response=est.g,
        frequency_response_std=None if est.var_g is None else np.sqrt(est.var_g),
        coherence=est.coherence,
        mask=mask,
        noise_std=noise_std,
        periods=signal.periods,
        fs_hz=signal.fs_hz,
        mode=mode,
        noise_model=noise_model,
        notes=notes,
    )


def _mode(
    signal: Any,
    measured_input: Any,
    noise_model: str | None,
    *,
    regularization: float,
    coherence_min: float,
    energy_floor_db: float,
) -> tuple[str, str]:
    """Check the options of :func:`compress`; its mode and noise model."""
    if not isinstance(signal, ExcitationSignal):
        raise DataError(f"signal must be an ExcitationSignal, got {type(signal).__name__}")
    if not np.isfinite(regularization) or regularization < 0:
        raise DataError(f"regularization={regularization!r} must be finite and >= 0")
    if not 0.0 <= coherence_min <= 1.0:
        raise DataError(f"coherence_min={coherence_min!r} must be in [0, 1]")
    if not np.isfinite(energy_floor_db) or energy_floor_db > 0:
        raise DataError(f"energy_floor_db={energy_floor_db!r} must be finite and <= 0 dB")
    mode = "ideal" if measured_input is None else "measured-input"
    if noise_model is None:
        noise_model = "white" if mode == "ideal" else "per-bin"
    if noise_model not in NOISE_MODELS:
        raise DataError(f"noise_model={noise_model!r} must be one of {', '.join(NOISE_MODELS)}")
    if mode == "measured-input" and noise_model != "per-bin":
        raise DataError(f"noise_model={noise_model!r}: measured-input mode supports only 'per-bin'")
    return mode, noise_model


def _input_matrix(measured_input: Any, response: Any, signal: ExcitationSignal) -> np.ndarray:
    """The measured input's periods (as :func:`period_matrix`); it must match the response."""
    u_shape = np.shape(measured_input)
    if u_shape != np.shape(response):
        raise DataError(
            f"measured_input has shape {u_shape} but response has shape "
            f"{np.shape(response)}; they must match"
        )
    return period_matrix(
        measured_input,
        signal.n_samples,
        periods=signal.periods,
        warmup=signal.warmup,
        name="measured_input",
    )


def _usable_bins(est: _Estimate, *, energy_floor_db: float, coherence_min: float) -> np.ndarray:
    """Bins with input energy above the floor and enough coherence (when it is known)."""
    # Relative to the strongest non-DC bin: a large bias must not push the sweep below the floor.
    reference = est.input_power[1:].max()
    mask = est.input_power > 10.0 ** (energy_floor_db / 10.0) * reference
    if est.coherence is not None:
        mask &= est.coherence >= coherence_min
    return mask
