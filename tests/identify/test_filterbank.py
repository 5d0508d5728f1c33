"""The FFT filter bank and the sign-column filter against scipy and their definitions."""

import numpy as np
import pytest
from scipy import signal


@pytest.mark.parametrize("nd", [1, 2, 5, 8, 13])
def test_filter_bank_equals_filtfilt_then_decimating_fir(nd):
    """The FFT filter bank reproduces scipy's sosfiltfilt + decimated FIR away from the ends.

    Odd and even decimations fold the spectrum differently (the middle alias); nd = 1 takes
    the full-length inverse FFT.
    """
    from smcid.identify._filterbank import (
        FilterBank,
        butterworth_power,
        butterworth_tail,
        lowpass_taps,
    )

    rng = np.random.default_rng(9)
    fs, cutoff = 1000.0, 80.0
    x = np.cumsum(rng.standard_normal(50_000))  # a drifting, position-like signal
    taps = lowpass_taps(101, 30.0 / fs)
    np.testing.assert_allclose(taps, signal.firwin(101, 30.0, fs=fs), rtol=0, atol=1e-15)
    kernel = np.convolve(taps, [1.0, -2.0, 1.0])
    bank = FilterBank.for_filters(nd, overlap=kernel.size // 2 + butterworth_tail(cutoff / fs))
    assert bank.step % nd == 0 and bank.step > 0
    smoothing = butterworth_power(bank.n_fft, cutoff / fs)
    fine, coarse = bank.filter(
        x, [(smoothing, 1), (smoothing * bank.fir_response(kernel), nd)], odd_extension=True
    )
    smooth = signal.sosfiltfilt(signal.butter(4, cutoff, fs=fs, output="sos"), x)
    full = np.convolve(smooth, kernel)[kernel.size // 2 :][: x.size]
    inner = slice(500, x.size - 500)
    scale = np.max(np.abs(x))
    assert np.max(np.abs(fine - smooth)[inner]) < 1e-10 * scale
    assert fine.size == x.size and coarse.size == -(-x.size // nd)
    decimated = full[::nd][inner.start // nd : inner.stop // nd]
    assert np.max(np.abs(coarse[inner.start // nd : inner.stop // nd] - decimated)) < 1e-10 * scale


def test_sign_column_filter_equals_the_fft_filter_bank():
    """The change-based FIR of a sign signal matches the FFT bank's decimated output."""
    from smcid.identify._filterbank import FilterBank, lowpass_taps, piecewise_constant_fir

    rng = np.random.default_rng(14)
    taps = lowpass_taps(121, 0.05)
    for nd, run in [(8, 40), (5, 300), (1, 7), (13, 2000)]:
        n = 60_000
        smooth = np.convolve(rng.standard_normal(n), np.ones(run), "same")
        values = np.sign(smooth)
        values[rng.integers(0, n, 20)] = 0.0  # the sign of an exact zero
        bank = FilterBank.for_filters(nd, overlap=taps.size)
        expected = bank.filter(values, [(bank.fir_response(taps), nd)])[0]
        rows = np.arange(-(-taps.size // nd), (n - taps.size) // nd)
        rows = rows[rng.random(rows.size) < 0.6]
        got = piecewise_constant_fir(values, taps, rows, nd)
        np.testing.assert_allclose(got, expected[rows], rtol=0, atol=1e-13)
    with pytest.raises(ValueError, match="beyond the signal"):
        piecewise_constant_fir(values, taps, np.array([0]), 8)


def test_extension_beyond_the_ends_is_numpys_odd_reflection_or_zeros():
    from smcid.identify._filterbank import _extended

    rng = np.random.default_rng(12)
    for _ in range(500):
        n = int(rng.integers(2, 60))
        x = rng.standard_normal(n)
        start, stop = int(rng.integers(-(n - 1), n)), int(rng.integers(n, 2 * n))
        before, after = max(-start, 0), max(stop - n, 0)
        odd = np.pad(x, (before, after), mode="reflect", reflect_type="odd")
        zero = np.pad(x, (before, after))
        window = slice(start + before, stop + before)
        np.testing.assert_array_equal(_extended(x, start, stop, True), odd[window])
        np.testing.assert_array_equal(_extended(x, start, stop, False), zero[window])


def test_butterworth_power_is_the_squared_digital_response():
    from smcid.identify._filterbank import butterworth_power

    n_fft, cutoff = 4096, 0.07
    omega = 2 * np.pi * np.arange(n_fft // 2 + 1) / n_fft
    _, h = signal.sosfreqz(signal.butter(4, 2 * cutoff, output="sos"), worN=omega)
    np.testing.assert_allclose(butterworth_power(n_fft, cutoff), np.abs(h) ** 2, atol=1e-13)


def test_a_stride_other_than_1_or_nd_is_refused():
    from smcid.identify._filterbank import FilterBank

    bank = FilterBank.for_filters(8, overlap=100)
    with pytest.raises(ValueError, match="strides must be 1 or nd=8"):
        bank.filter(np.zeros(1000), [(1.0, 4)])


def test_fast_length_is_scipys_next_fast_len_for_real_transforms():
    from scipy.fft import next_fast_len

    from smcid.identify._filterbank import fast_length

    rng = np.random.default_rng(0)
    sizes = [*range(1, 5000), *rng.integers(5000, 10**9, 500).tolist()]
    assert [fast_length(n) for n in sizes] == [next_fast_len(n, real=True) for n in sizes]
