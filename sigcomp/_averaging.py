"""Synchronous (period) averaging of a response to a periodic excitation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError

UNDEFINED_SCATTER = "periods=1: the period-to-period scatter needs at least 2 measured periods"


def first_nonfinite_index(x: np.ndarray) -> int | None:
    """Index of the first NaN or infinite sample of a 1-D array, or None if all are finite."""
    bad = np.flatnonzero(~np.isfinite(x))
    return int(bad[0]) if bad.size else None


def raise_if_nonfinite(name: str, x: np.ndarray, offset: int = 0) -> None:
    """Raise DataError naming the first NaN/inf sample of ``x`` (index counted from ``offset``)."""
    index = first_nonfinite_index(x)
    if index is not None:
        raise DataError(f"{name}[{index + offset}]={float(x[index])!r} is not finite")


@dataclass(frozen=True)
class PeriodAverage:
    """The mean period of a periodic response and its period-to-period scatter.

    Attributes
    ----------
    mean : numpy.ndarray
        Mean over the measured periods, shape (N,), in the response's units.
    std_of_mean : numpy.ndarray or None
        Per-sample standard deviation of ``mean`` estimated from the scatter between periods
        (sample std over periods divided by sqrt(P)), shape (N,). None when ``periods == 1``
        (see ``scatter_note``) or when only the pooled ``noise_std`` was asked for.
    periods : int
        Number of periods averaged, P.
    warmup : int
        Number of leading periods discarded.
    period_rms_deviation : numpy.ndarray or None
        Shape (P,): RMS deviation of each period from ``mean``; a trend (e.g. the first much larger)
        reveals an unfinished transient or drift. Zero when ``periods == 1``; None when the caller
        did not ask for it.
    noise_std : float or None
        RMS over the period of the standard deviation of ``mean`` (the pooled noise of the mean);
        None when ``periods == 1``.
    scatter_note : str or None
        Why the scatter is undefined, or None when it is defined.
    """

    mean: np.ndarray
    std_of_mean: np.ndarray | None
    periods: int
    warmup: int
    period_rms_deviation: np.ndarray | None
    noise_std: float | None
    scatter_note: str | None = None

    @property
    def n_samples(self) -> int:
        """Samples per period N."""
        return int(self.mean.shape[-1])

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary (the mean itself is left out; it is an array of N samples)."""
        return {
            "n_samples": self.n_samples,
            "periods": self.periods,
            "warmup": self.warmup,
            "noise_std": self.noise_std,
            "period_rms_deviation": None
            if self.period_rms_deviation is None
            else [float(v) for v in self.period_rms_deviation],
            "scatter_note": self.scatter_note,
        }


def period_matrix(
    x: Any, n_samples: int, *, periods: int, warmup: int, name: str = "response"
) -> np.ndarray:
    """The measured periods of ``x`` as a read-only (P, N) view, after validating lengths.

    Samples beyond ``(warmup + periods) * n_samples`` are ignored. The warm-up samples are
    checked for NaN/inf here; the measured ones are checked by whoever reduces them (a NaN
    anywhere makes a sum non-finite, so no extra pass over the data is needed).

    Raises
    ------
    DataError
        ``x`` not 1-D, too short (names both lengths), or NaN/inf in the warm-up (names the index).
    """
    if n_samples < 1 or periods < 1 or warmup < 0:
        raise DataError(
            f"n_samples={n_samples}, periods={periods}, warmup={warmup}: need n_samples >= 1, "
            "periods >= 1, warmup >= 0"
        )
    array = np.asarray(x, dtype=float)
    if array.ndim != 1:
        raise DataError(f"{name} must be 1-D (time on the only axis), got shape {array.shape}")
    needed = (warmup + periods) * n_samples
    if array.shape[0] < needed:
        raise DataError(
            f"{name} has {array.shape[0]} samples but (warmup + periods) * n_samples = "
            f"({warmup} + {periods}) * {n_samples} = {needed} are needed"
        )
    raise_if_nonfinite(name, array[: warmup * n_samples])
    view = array[warmup * n_samples : needed].reshape(periods, n_samples).view()
    view.flags.writeable = False
    return view


def check_reduced_finite(name: str, reduced: np.ndarray, matrix: np.ndarray, offset: int) -> None:
    """After a reduction over ``matrix`` came out non-finite, name the offending sample."""
    if np.all(np.isfinite(reduced)):
        return
    raise_if_nonfinite(name, matrix.reshape(-1), offset)
    raise DataError(f"{name}: values too large to average (overflow to inf)")


# The one-pass variance (sum of squares minus P * mean^2) loses digits when the scatter is
# tiny next to the signal; below this ratio the exact two-pass formula is used instead.
_ONE_PASS_MIN_RATIO = 1e-8


def _pooled_noise_std(matrix: np.ndarray) -> tuple[np.ndarray, float]:
    """Mean of the periods and the pooled std of that mean from one pass over the data.

    The even and the odd periods are summed apart; for a periodic signal their mean difference
    is pure noise with variance ``sigma^2 (1/P_even + 1/P_odd)``, estimated with N degrees of
    freedom, and it is formed without the cancellation of a one-pass variance.
    """
    periods, n_samples = matrix.shape
    even_sum = matrix[0::2].sum(axis=0)
    odd_sum = matrix[1::2].sum(axis=0)
    n_even, n_odd = (periods + 1) // 2, periods // 2
    mean = even_sum + odd_sum
    if n_even == n_odd:
        difference = np.subtract(even_sum, odd_sum, out=even_sum)
        difference *= 1.0 / n_even
    else:
        difference = np.multiply(even_sum, 1.0 / n_even, out=even_sum)
        difference -= np.multiply(odd_sum, 1.0 / n_odd, out=odd_sum)
    mean *= 1.0 / periods
    sum_sq = np.einsum("i,i->", difference, difference)
    sigma2 = sum_sq / (n_samples * (1.0 / n_even + 1.0 / n_odd))
    return mean, float(np.sqrt(sigma2 / periods))


def average_periods(
    matrix: np.ndarray, *, warmup: int, name: str = "response", detail: bool = True
) -> PeriodAverage:
    """Average a (P, N) matrix of periods (see :func:`synchronous_average`).

    ``detail=False`` computes only the mean and the pooled ``noise_std`` (``std_of_mean`` and
    ``period_rms_deviation`` are None) in one pass over the data, for callers that need no
    more. No BLAS call is used: a multithreaded BLAS on a loaded machine has 50x slower
    outliers than numpy's own loops.
    """
    periods, n_samples = matrix.shape
    if periods == 1 or detail:
        mean = matrix.sum(axis=0) / periods
    else:
        mean, noise_std = _pooled_noise_std(matrix)
    check_reduced_finite(name, mean, matrix, warmup * n_samples)
    if periods == 1:
        return PeriodAverage(
            mean=mean,
            std_of_mean=None,
            periods=1,
            warmup=warmup,
            period_rms_deviation=np.zeros(1) if detail else None,
            noise_std=None,
            scatter_note=UNDEFINED_SCATTER,
        )
    if not detail:
        return PeriodAverage(
            mean=mean,
            std_of_mean=None,
            periods=periods,
            warmup=warmup,
            period_rms_deviation=None,
            noise_std=noise_std,
        )
    sample_ss = np.einsum("ij,ij->j", matrix, matrix)
    period_ss = np.einsum("ij,ij->i", matrix, matrix)
    sample_dev = sample_ss - periods * mean * mean
    period_dev = period_ss - 2.0 * np.einsum("ij,j->i", matrix, mean) + np.sum(mean * mean)
    precise = np.all(sample_dev >= _ONE_PASS_MIN_RATIO * sample_ss) and np.all(
        period_dev >= _ONE_PASS_MIN_RATIO * period_ss
    )
    if not precise:
        deviation = matrix - mean
        sample_dev = np.einsum("ij,ij->j", deviation, deviation)
        period_dev = np.einsum("ij,ij->i", deviation, deviation)
    variance_of_mean = sample_dev / ((periods - 1) * periods)
    return PeriodAverage(
        mean=mean,
        std_of_mean=np.sqrt(variance_of_mean),
        periods=periods,
        warmup=warmup,
        period_rms_deviation=np.sqrt(period_dev / n_samples),
        noise_std=float(np.sqrt(np.mean(variance_of_mean))),
    )


def synchronous_average(x: Any, n_samples: int, *, periods: int, warmup: int) -> PeriodAverage:
    """Average the steady periods of a response to a periodic excitation.

    Parameters
    ----------
    x : array_like
        Response, shape (n,), any unit; sample n taken at ``t = n / fs``. Samples past
        ``(warmup + periods) * n_samples`` are ignored. Not modified.
    n_samples : int
        Samples per period N.
    periods : int
        Number of periods to average, P >= 1.
    warmup : int
        Number of leading periods to discard, >= 0.

    Returns
    -------
    PeriodAverage

    Raises
    ------
    DataError
        ``x`` too short (names both lengths), not 1-D, or with NaN/inf (names the first index).

    Notes
    -----
    With P = 1 there is no scatter: ``std_of_mean`` is None and ``scatter_note`` says why.
    """
    matrix = period_matrix(x, n_samples, periods=periods, warmup=warmup)
    return average_periods(matrix, warmup=warmup)
