"""compress_sweep(): linear response of a polynomial Hammerstein system and its harmonics."""

import json

import numpy as np
import pytest
from scipy.signal import lfilter

from smcid._common.errors import DataError
from smcid.sigcomp._signals import log_sweep, oatsp
from smcid.sigcomp._sweep import compress_sweep

FS_HZ = 1000.0
FILTER_B, FILTER_A = [0.2, 0.3], [1.0, -0.5]


def filter_bins(frequency_hz):
    z_inv = np.exp(-2j * np.pi * frequency_hz / FS_HZ)
    return (FILTER_B[0] + FILTER_B[1] * z_inv) / (1 + FILTER_A[1] * z_inv)


@pytest.fixture(scope="module", params=[(8192, 5.0, 150.0), (16384, 2.0, 100.0)])
def hammerstein(request):
    n, f_start, f_stop = request.param
    amplitude = 0.9
    sig = log_sweep(
        n, f_start_hz=f_start, f_stop_hz=f_stop, fs_hz=FS_HZ, amplitude=amplitude, periods=2
    )
    x = sig.waveform()
    y = lfilter(FILTER_B, FILTER_A, x + 0.1 * x**2 + 0.05 * x**3)
    return sig, amplitude, compress_sweep(y, sig, n_harmonics=3)


def test_linear_response_is_within_one_percent(hammerstein):
    sig, amplitude, result = hammerstein
    # sin^3 = (3 sin - sin 3phi)/4 puts 3/4 of the cubic term into the linear response.
    truth = (1 + 0.05 * 0.75 * amplitude**2) * filter_bins(result.frequency_hz)
    mask = result.harmonic_masks[0]
    assert mask.sum() > 0.3 * mask.size * sig.f_stop_hz / (FS_HZ / 2)
    error = np.abs(result.linear_frequency_response[mask] / truth[mask] - 1)
    assert error.max() <= 0.01


def test_harmonic_responses_match_the_power_reduction_formulas(hammerstein):
    # x^2 = A^2 (1 - cos 2phi)/2 and -cos = sin(. - pi/2): H2 = -j 0.1 A/2 F;
    # x^3 = A^3 (3 sin phi - sin 3phi)/4: H3 = -0.05 A^2/4 F (per unit input amplitude).
    _, amplitude, result = hammerstein
    f = result.frequency_hz
    predicted = {
        2: -1j * 0.05 * amplitude * filter_bins(f),
        3: -0.0125 * amplitude**2 * filter_bins(f),
    }
    for order, truth in predicted.items():
        mask = result.harmonic_masks[order - 1]
        assert mask.any()
        error = np.abs(result.harmonic_frequency_responses[order - 1][mask] / truth[mask] - 1)
        # A one-sample error in the predicted arrival would rotate the phase by up to 50 degrees.
        assert error.max() <= 0.05


def test_harmonic_irs_peak_at_their_predicted_pre_arrival_times(hammerstein):
    sig, _, result = hammerstein
    n = sig.n_samples
    linear_peak = int(np.argmax(np.abs(result.linear_impulse_response)))
    third = result.harmonic_impulse_responses[2]
    arrival = n - sig.harmonic_delay_s(3) * FS_HZ
    assert abs(int(np.argmax(np.abs(third))) - (arrival + linear_peak)) <= 2
    assert np.allclose(result.harmonic_delays_s, [0.0, *(sig.harmonic_delay_s(k) for k in (2, 3))])


def test_a_linear_system_has_no_harmonics():
    sig = log_sweep(8192, f_start_hz=5.0, f_stop_hz=150.0, fs_hz=FS_HZ, periods=1, warmup=1)
    result = compress_sweep(lfilter(FILTER_B, FILTER_A, sig.waveform()), sig, n_harmonics=3)
    energy = np.sum(result.harmonic_impulse_responses**2, axis=1)
    assert np.all(energy[1:] < 1e-6 * energy[0])
    mask = result.harmonic_masks[0]
    truth = filter_bins(result.frequency_hz)
    assert np.abs(result.linear_frequency_response[mask] / truth[mask] - 1).max() <= 0.005
    assert result.response_noise_std is None


def test_frd_and_to_dict(hammerstein):
    _, _, result = hammerstein
    frd = result.frd(order=2)
    assert len(frd.omega) == result.harmonic_masks[1].sum()
    d = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert [h["order"] for h in d["harmonics"]] == [1, 2, 3]
    with pytest.raises(DataError, match=r"order=4 must be in 1\.\.3"):
        result.frd(order=4)


def test_errors_name_the_problem():
    sweep = log_sweep(4096, f_start_hz=2.0, f_stop_hz=100.0, periods=1, warmup=0)
    with pytest.raises(DataError, match="signal kind='oatsp': compress_sweep needs a log sweep"):
        compress_sweep(np.zeros(8192), oatsp(4096))
    with pytest.raises(DataError, match="n_harmonics=0 must be an integer >= 1"):
        compress_sweep(sweep.waveform(), sweep, n_harmonics=0)
    with pytest.raises(DataError, match="n_harmonics=40: harmonic 40 arrives"):
        compress_sweep(sweep.waveform(), sweep, n_harmonics=40)
    with pytest.raises(DataError, match="response has 4095 samples"):
        compress_sweep(sweep.waveform()[:-1], sweep)
