"""Synchronous averaging: the mean, the scatter and the errors."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.sigcomp._averaging import synchronous_average


def test_mean_and_scatter_match_direct_formulas():
    rng = np.random.default_rng(1)
    n, periods, warmup = 64, 5, 2
    x = rng.normal(3.0, 0.5, (warmup + periods + 1) * n)
    original = x.copy()
    avg = synchronous_average(x, n, periods=periods, warmup=warmup)
    block = x[warmup * n : (warmup + periods) * n].reshape(periods, n)
    assert np.allclose(avg.mean, block.mean(axis=0), rtol=0, atol=1e-14)
    assert np.allclose(avg.std_of_mean, block.std(axis=0, ddof=1) / np.sqrt(periods), atol=1e-13)
    rms = np.sqrt(np.mean((block - block.mean(axis=0)) ** 2, axis=1))
    assert np.allclose(avg.period_rms_deviation, rms, atol=1e-13)
    assert avg.periods == periods and avg.warmup == warmup and avg.scatter_note is None
    assert np.array_equal(x, original)


def test_tiny_scatter_on_a_large_signal_is_measured_exactly():
    # 1e-9 noise on a signal of 1e3: a one-pass variance would be pure rounding error.
    rng = np.random.default_rng(2)
    n, periods = 128, 8
    period = 1e3 * np.sin(np.arange(n))
    x = np.tile(period, periods) + rng.normal(0.0, 1e-9, n * periods)
    avg = synchronous_average(x, n, periods=periods, warmup=0)
    block = x.reshape(periods, n)
    expected = block.std(axis=0, ddof=1) / np.sqrt(periods)
    assert np.allclose(avg.std_of_mean, expected, rtol=1e-6)


def test_noise_of_the_mean_follows_sigma_over_sqrt_p():
    rng = np.random.default_rng(3)
    n, periods, sigma = 4096, 16, 0.2
    x = np.tile(np.cos(np.arange(n)), periods) + rng.normal(0.0, sigma, n * periods)
    avg = synchronous_average(x, n, periods=periods, warmup=0)
    assert avg.noise_std == pytest.approx(sigma / np.sqrt(periods), rel=0.03)


def test_single_period_says_why_the_scatter_is_undefined():
    avg = synchronous_average(np.arange(10.0), 10, periods=1, warmup=0)
    assert avg.std_of_mean is None and avg.noise_std is None
    assert "periods=1" in avg.scatter_note and "at least 2 measured periods" in avg.scatter_note
    assert avg.to_dict()["scatter_note"] == avg.scatter_note
    assert np.array_equal(avg.mean, np.arange(10.0)) and avg.period_rms_deviation.tolist() == [0]


def test_short_response_names_both_lengths():
    with pytest.raises(DataError, match=r"response has 99 samples but .* = \(1 \+ 4\) \* 20 = 100"):
        synchronous_average(np.zeros(99), 20, periods=4, warmup=1)


@pytest.mark.parametrize("index", [3, 25, 39])
def test_nan_or_inf_names_the_first_index(index):
    x = np.zeros(40)
    x[index] = np.nan
    x[index + 1 :] = np.inf
    with pytest.raises(DataError, match=rf"response\[{index}\]=nan is not finite"):
        synchronous_average(x, 10, periods=3, warmup=1)


def test_bad_shape_and_counts_are_rejected():
    with pytest.raises(DataError, match=r"must be 1-D .* shape \(2, 5\)"):
        synchronous_average(np.zeros((2, 5)), 5, periods=1, warmup=0)
    with pytest.raises(DataError, match="periods=0"):
        synchronous_average(np.zeros(10), 5, periods=0, warmup=0)
