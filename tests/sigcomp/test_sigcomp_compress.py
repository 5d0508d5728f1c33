"""compress(): analytic truth (delta, delay, exact ZOH first-order plant), the noise law, and the
measured-input mode under a distorting drive."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import lfilter

from smcid._common.errors import DataError
from smcid.sigcomp._compress import compress
from smcid.sigcomp._signals import oatsp

FS_HZ = 1000.0


def zoh_first_order(u, *, k, J, B, fs_hz=FS_HZ):
    """Exact sampled velocity of k/(J s + B) driven by u held over each sample (y[0] = 0)."""
    a = np.exp(-B / (J * fs_hz))
    b = (k / B) * (1 - a)
    return lfilter([0.0, b], [1.0, -a], u), a, b


def circular_first_order_ir(n, a, b):
    """sum_p h[n + pN] for h[0] = 0, h[n] = b a^(n-1): b a^((n-1) mod N) / (1 - a^N)."""
    lag = np.arange(n)
    h = b * a ** ((lag - 1) % n) / (1 - a**n)
    return h


def first_order_bins(n, a, b):
    """The plant's discrete transfer function b z^-1 / (1 - a z^-1) at the DFT bins 0..N/2."""
    z_inv = np.exp(-2j * np.pi * np.arange(n // 2 + 1) / n)
    return b * z_inv / (1 - a * z_inv)


def delta(n, lag=0):
    d = np.zeros(n)
    d[lag] = 1.0
    return d


@pytest.mark.parametrize("direction", ["up", "down"])
def test_compressing_the_tsp_itself_gives_a_delta(direction):
    sig = oatsp(1024, 300, bias=0.25, direction=direction)
    result = compress(sig.waveform(), sig)
    assert np.abs(result.impulse_response - delta(1024)).max() <= 1e-12
    assert np.abs(np.abs(result.frequency_response) - 1).max() <= 1e-12
    assert result.mask.all()


def test_zero_mean_tsp_gives_a_delta_without_its_unknown_dc_bin():
    sig = oatsp(1024, 256)
    result = compress(sig.waveform(), sig)
    assert np.abs(result.impulse_response - (delta(1024) - 1 / 1024)).max() <= 1e-12
    assert np.abs(np.abs(result.frequency_response[1:]) - 1).max() <= 1e-12
    assert not result.mask[0] and result.mask[1:].all()
    assert any("DC bin unknown" in note for note in result.notes)


@pytest.mark.parametrize("lag", [1, 17, 700])
def test_an_integer_delay_is_recovered_exactly(lag):
    sig = oatsp(1024, 256, bias=1.0)
    result = compress(np.roll(sig.waveform(), lag), sig)
    assert np.abs(result.impulse_response - delta(1024, lag)).max() <= 1e-12


@pytest.mark.parametrize("bias", [0.0, 0.8])
def test_first_order_plant_gives_the_exact_circular_response(bias):
    # tau = 150 samples against N = 512: strong aliasing, a^N = 0.033.
    n, k, J, B = 512, 2.0, 0.3, 2.0
    sig = oatsp(n, 128, bias=bias, periods=4, warmup=10)
    y, a, b = zoh_first_order(sig.waveform(), k=k, J=J, B=B)
    expected = circular_first_order_ir(n, a, b)
    if bias == 0.0:
        expected = expected - (k / B) / n  # the unknown DC bin comes out as zero
    result = compress(y, sig)
    assert a**n > 0.03
    assert np.abs(result.impulse_response - expected).max() <= 1e-10
    if bias:
        assert np.abs(result.frequency_response - first_order_bins(n, a, b)).max() <= 1e-10


def test_ir_follows_the_circular_convention_y_at_n_over_fs_u_held():
    n, k, J, B = 256, 1.0, 0.01, 1.0  # tau = 10 samples: no aliasing worth speaking of
    sig = oatsp(n, 64, bias=0.5, warmup=20)
    y, a, b = zoh_first_order(sig.waveform(), k=k, J=J, B=B)
    ir = compress(y, sig).impulse_response
    assert abs(ir[0]) < 1e-10
    assert ir[1] == pytest.approx(b, rel=1e-9)
    assert ir[2] == pytest.approx(b * a, rel=1e-9)


@pytest.mark.parametrize("periods", [1, 4, 16])
def test_ir_noise_follows_sigma_over_sqrt_energy_times_periods(periods):
    rng = np.random.default_rng(100 + periods)
    n, sigma = 4096, 0.05
    sig = oatsp(n, 1024, amplitude=0.5, periods=periods, warmup=1, bias=0.1)
    y = sig.waveform() + rng.normal(0.0, sigma, sig.total_samples)
    law = sigma / np.sqrt(sig.energy_per_period * periods)
    for noise_model in ("white", "per-bin"):
        result = compress(y, sig, noise_model=noise_model)
        error = result.impulse_response - delta(n)
        assert np.std(error) == pytest.approx(law, rel=0.1)
        if periods == 1:
            assert result.noise_std is None and result.impulse_response_std is None
        else:
            assert result.noise_std == pytest.approx(law, rel=0.1)


def test_frd_holds_only_the_usable_bins_in_rad_per_s():
    sig = oatsp(256, 64)
    result = compress(sig.waveform(), sig)
    frd = result.frd()
    assert isinstance(frd, control.FrequencyResponseData)
    assert np.allclose(frd.omega, 2 * np.pi * result.frequency_hz[1:])
    assert len(result.frd(masked=True).omega) == 128
    assert result.masked_frequencies_hz.tolist() == [0.0]


def test_to_dict_is_json_safe():
    import json

    sig = oatsp(64, 16, periods=2)
    d = compress(sig.waveform(), sig).to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["mode"] == "ideal" and len(d["impulse_response"]) == 64


# ---- measured-input mode -------------------------------------------------------------------


@pytest.fixture(scope="module")
def plant():
    return {"k": 1.5, "J": 0.02, "B": 0.5}  # tau = 40 ms = 40 samples


def relative_error(result, a, b):
    truth = first_order_bins(result.n_samples, a, b)
    return np.abs(result.frequency_response - truth) / np.abs(truth)


def assert_error_within_reported_std(result, a, b):
    truth = first_order_bins(result.n_samples, a, b)
    error = np.abs(result.frequency_response - truth)[1:]
    assert np.all(error <= 5 * result.frequency_response_std[1:])


def test_measured_input_undoes_a_clipping_drive(plant):
    rng = np.random.default_rng(7)
    n = 1024
    sig = oatsp(n, 256, amplitude=2.0, bias=0.5, periods=8, warmup=2)
    commanded = sig.waveform()
    applied = np.clip(commanded, 0.5 - 0.8 * 2.0, 0.5 + 0.8 * 2.0)
    y, a, b = zoh_first_order(applied, **plant)
    y = y + rng.normal(0.0, 1e-4 * np.abs(y).max(), y.shape)
    measured = compress(y, sig, measured_input=applied)
    ideal = compress(y, sig)
    assert measured.mode == "measured-input"
    assert relative_error(measured, a, b)[measured.mask].max() <= 0.01
    assert_error_within_reported_std(measured, a, b)
    assert measured.mask.sum() > 0.9 * measured.mask.size
    assert relative_error(ideal, a, b)[1:].max() > 0.1


def test_measured_input_undoes_a_current_loop_and_masks_starved_bins(plant):
    rng = np.random.default_rng(8)
    n = 1024
    sig = oatsp(n, 256, periods=8, warmup=2)
    # First-order current loop, 15 Hz bandwidth: the plant sees the lagged, attenuated current.
    c = np.exp(-2 * np.pi * 15.0 / FS_HZ)
    current = lfilter([1 - c], [1, -c], sig.waveform())
    y, a, b = zoh_first_order(current, **plant)
    y = y + rng.normal(0.0, 1e-5 * np.abs(y).max(), y.shape)
    measured_current = current + rng.normal(0.0, 1e-5, current.shape)
    result = compress(y, sig, measured_input=measured_current, energy_floor_db=-25.0)
    ideal = compress(y, sig)
    err = relative_error(result, a, b)
    assert err[result.mask].max() <= 0.01
    assert_error_within_reported_std(result, a, b)
    assert relative_error(ideal, a, b)[1:].max() > 0.5
    # Bins where the loop starves the plant of input are flagged, DC (no bias) included.
    power = np.abs(np.fft.rfft(current[2 * n : 3 * n])) ** 2
    starved = power < 10 ** (-25 / 10) * power.max()
    assert starved[1:].any()
    assert not result.mask[starved].any()
    assert not result.mask[0]
    assert any("masked" in note for note in result.notes)


def test_measured_input_with_the_ideal_input_equals_ideal_mode(plant):
    sig = oatsp(512, 128, bias=0.3, periods=3, warmup=3)
    y, _, _ = zoh_first_order(sig.waveform(), **plant)
    ideal = compress(y, sig)
    measured = compress(y, sig, measured_input=sig.waveform(), regularization=0.0)
    assert np.abs(measured.impulse_response - ideal.impulse_response).max() <= 1e-12
    assert np.all(measured.coherence > 1 - 1e-12)


def test_low_coherence_bins_are_masked():
    rng = np.random.default_rng(9)
    sig = oatsp(512, 128, periods=8)
    y = sig.waveform() + rng.normal(0.0, 5.0, sig.total_samples)
    result = compress(y, sig, coherence_min=0.9)
    assert result.coherence is not None
    assert np.array_equal(result.mask[1:], result.coherence[1:] >= 0.9)
    assert (~result.mask).sum() > 10


# ---- errors ------------------------------------------------------------------------------


def test_errors_name_the_lengths_and_the_index():
    sig = oatsp(64, 16, periods=2, warmup=1)
    u = sig.waveform()
    with pytest.raises(DataError, match=r"response has 191 samples but .* = 192 are needed"):
        compress(u[:-1], sig)
    with pytest.raises(DataError, match=r"measured_input has shape \(191,\) but .*\(192,\)"):
        compress(u, sig, measured_input=u[:-1])
    bad = u.copy()
    bad[100] = np.nan
    with pytest.raises(DataError, match=r"response\[100\]=nan is not finite"):
        compress(bad, sig)
    with pytest.raises(DataError, match=r"measured_input\[100\]=nan is not finite"):
        compress(u, sig, measured_input=bad)
    bad[100] = 0.0
    bad[5] = np.inf
    with pytest.raises(DataError, match=r"response\[5\]=inf is not finite"):
        compress(bad, sig)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"regularization": -1.0}, "regularization=-1.0"),
        ({"coherence_min": 1.5}, "coherence_min=1.5 must be in [0, 1]"),
        ({"energy_floor_db": 3.0}, "energy_floor_db=3.0"),
        ({"noise_model": "pink"}, "noise_model='pink' must be one of white, per-bin"),
    ],
)
def test_bad_options_are_named(kwargs, message):
    sig = oatsp(64, 16)
    with pytest.raises(DataError) as info:
        compress(sig.waveform(), sig, **kwargs)
    assert str(info.value).startswith(message)


@settings(max_examples=25, deadline=None)
@given(
    log2_n=st.integers(min_value=3, max_value=11),
    stretch_share=st.floats(min_value=0.0, max_value=1.0),
    lag_share=st.floats(min_value=0.0, max_value=1.0),
    bias=st.sampled_from([0.0, -0.4, 1.3]),
    direction=st.sampled_from(["up", "down"]),
)
def test_any_delayed_oatsp_compresses_to_a_shifted_delta(
    log2_n, stretch_share, lag_share, bias, direction
):
    n = 2**log2_n
    stretch = 1 + int(stretch_share * (n // 2 - 2))
    lag = int(lag_share * (n - 1))
    sig = oatsp(n, stretch, bias=bias, direction=direction, periods=2, warmup=1)
    expected = delta(n, lag) - (1 / n if bias == 0.0 else 0.0)
    ir = compress(np.roll(sig.waveform(), lag), sig).impulse_response
    assert np.abs(ir - expected).max() <= 1e-12


def test_compress_leaves_the_callers_arrays_alone():
    sig = oatsp(128, 32, periods=2)
    y = np.roll(sig.waveform(), 3)
    u = sig.waveform()
    y_before, u_before = y.copy(), u.copy()
    compress(y, sig)
    compress(y, sig, measured_input=u)
    assert np.array_equal(y, y_before) and np.array_equal(u, u_before)
    assert y.flags.writeable and u.flags.writeable


def test_per_bin_noise_model_tracks_coloured_noise():
    rng = np.random.default_rng(11)
    n, periods = 1024, 16
    sig = oatsp(n, 256, periods=periods, warmup=0, bias=0.2)
    noise = lfilter([0.1], [1.0, -0.9], rng.normal(0.0, 1.0, sig.total_samples))
    result = compress(sig.waveform() + noise, sig, noise_model="per-bin")
    error2 = np.abs(result.frequency_response - 1.0) ** 2
    var = result.frequency_response_std**2
    quarter = (n // 2 + 1) // 4
    for bins in (slice(1, quarter), slice(-quarter, None)):
        assert np.mean(error2[bins]) / np.mean(var[bins]) == pytest.approx(1.0, abs=0.3)
    # The low bins are far noisier than the high ones, and the estimate says so.
    assert np.mean(var[1:quarter]) > 20 * np.mean(var[-quarter:])


def test_a_bias_far_above_the_sweep_neither_floors_nor_masks_it():
    # DC power (N * bias)^2 is 10^11 times the sweep's bins here; both must stay exact.
    sig = oatsp(1024, 4, amplitude=0.1, bias=50.0, periods=2)
    ideal = compress(sig.waveform(), sig)
    measured = compress(sig.waveform(), sig, measured_input=sig.waveform(), regularization=0.0)
    for result in (ideal, measured):
        assert np.abs(result.impulse_response - delta(1024)).max() <= 1e-12
        assert result.mask.all()
