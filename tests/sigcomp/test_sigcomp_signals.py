"""OATSP and log-sweep construction, validation and serialization."""

import json
import re

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.sigcomp._signals import (
    ExcitationSignal,
    load_signal,
    log_sweep,
    oatsp,
    signal_to_json,
)


@pytest.mark.parametrize("direction", ["up", "down"])
def test_oatsp_spectrum_is_flat_and_matches_the_period(direction):
    sig = oatsp(1024, 200, direction=direction, amplitude=2.5)
    assert np.abs(np.abs(sig.spectrum[1:]) - np.abs(sig.spectrum[1])).max() < 1e-12
    assert sig.spectrum[0] == 0
    assert np.abs(np.fft.fft(sig.period) - sig.spectrum).max() < 1e-12
    assert np.isclose(np.abs(sig.period).max(), 2.5, rtol=0, atol=1e-12)
    assert abs(sig.period.mean()) < 1e-15


def test_oatsp_group_delay_is_4mk_over_n_centred_in_the_period():
    n, m = 2048, 512
    sig = oatsp(n, m)
    # Per-bin phase steps exceed pi, so read the delay modulo N from each step.
    step = np.mod(-np.diff(np.angle(sig.spectrum[1 : n // 2])), 2 * np.pi)
    delay = step / (2 * np.pi / n)
    k = np.arange(1, n // 2 - 1) + 0.5
    assert np.allclose(delay, 4 * m * k / n + n // 2 - m, atol=1e-9)


def test_oatsp_up_and_down_are_time_reversed_images():
    up = oatsp(512, 100).period
    down = oatsp(512, 100, direction="down").period
    assert np.allclose(down, np.roll(up[::-1], 1), atol=1e-12)


def test_oatsp_energy_equals_parseval_and_sweep_is_contiguous():
    sig = oatsp(4096, 1024)
    assert np.isclose(sig.energy_per_period, np.sum(np.abs(sig.spectrum) ** 2) / 4096)
    # The sweep (group delays N/2 - m .. N/2 + m) leaves the period ends nearly silent.
    envelope = np.abs(sig.period)
    assert envelope[:900].max() < 0.1 * envelope.max()
    assert envelope[3200:].max() < 0.1 * envelope.max()
    block_rms = np.sqrt(np.mean(sig.period[1088:3008].reshape(-1, 64) ** 2, axis=1))
    assert block_rms.min() > 0.5


def test_bias_shifts_every_sample_and_only_the_dc_bin():
    plain = oatsp(256, 64)
    biased = oatsp(256, 64, bias=0.7)
    assert np.allclose(biased.period - plain.period, 0.7, atol=1e-15)
    assert np.array_equal(biased.spectrum, plain.spectrum)
    assert np.isclose(biased.half_spectrum[0], 256 * 0.7)
    assert np.array_equal(biased.half_spectrum[1:], plain.half_spectrum[1:])


def test_waveform_is_warmup_then_measured_periods_with_matching_times():
    sig = oatsp(128, 32, periods=3, warmup=2, fs_hz=500.0)
    u = sig.waveform()
    assert u.shape == (5 * 128,)
    assert np.array_equal(u.reshape(5, 128), np.tile(sig.period, (5, 1)))
    t = sig.time_s()
    assert t.shape == u.shape and t[1] == 1 / 500.0 and t[-1] == (5 * 128 - 1) / 500.0


def test_signal_arrays_are_read_only():
    sig = oatsp(64, 16)
    with pytest.raises(ValueError):
        sig.period[0] = 1.0
    with pytest.raises(ValueError):
        sig.spectrum[0] = 1.0


def test_log_sweep_is_synchronized_and_its_frequency_rises_exponentially():
    sig = log_sweep(8192, f_start_hz=5.0, f_stop_hz=200.0, fs_hz=1000.0)
    rate = sig.sweep_rate_s
    assert float(sig.f_start_hz * rate).is_integer()
    assert sig.sweep_duration_s <= sig.period_s
    assert np.isclose(sig.harmonic_delay_s(2), rate * np.log(2))
    # Instantaneous frequency from the analytic phase f(t) = f_start exp(t / L).
    t = np.arange(8192) / 1000.0
    phase = 2 * np.pi * 5.0 * rate * np.expm1(t / rate)
    active = t < sig.sweep_duration_s
    assert np.allclose(sig.period[active], np.sin(phase[active]), atol=1e-12)
    assert np.all(sig.period[~active] == 0)


def test_round_trip_through_dict_and_json(tmp_path):
    for sig in (
        oatsp(512, 100, bias=0.2, periods=3, warmup=0, direction="down", seed=7),
        log_sweep(4096, f_start_hz=2.0, f_stop_hz=100.0, amplitude=0.5, seed=None),
    ):
        assert ExcitationSignal.from_dict(sig.to_dict()) == sig
        path = tmp_path / "signal.json"
        path.write_text(signal_to_json(sig))
        loaded = load_signal(path)
        assert loaded == sig and loaded.seed == sig.seed
        assert json.loads(path.read_text())["schema"] == "smcid.signal/1"
        assert np.array_equal(loaded.waveform(), sig.waveform())


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_samples": 1023}, "n_samples=1023"),
        ({"stretch": 10.5}, "stretch=10.5 must be an integer"),
        ({"stretch": 512}, "stretch=512 must be < n_samples/2 = 512"),
        ({"stretch": 0}, "stretch=0 must be >= 1"),
        ({"fs_hz": 0.0}, "fs_hz=0.0 must be > 0"),
        ({"fs_hz": -5}, "fs_hz=-5.0 must be > 0"),
        ({"periods": 0}, "periods=0 must be >= 1"),
        ({"warmup": -1}, "warmup=-1 must be >= 0"),
        ({"amplitude": 0}, "amplitude=0.0 must be > 0"),
        ({"periods": 2**17}, "n_samples=1024 with warmup=1 and periods=131072 makes"),
        ({"amplitude": float("nan")}, "amplitude=nan must be a finite number"),
        ({"direction": "sideways"}, "direction='sideways' must be one of up, down"),
    ],
)
def test_oatsp_rejects_bad_parameters_naming_them(kwargs, message):
    args = {"n_samples": 1024, "stretch": 100} | kwargs
    with pytest.raises(DataError, match="^" + re.escape(message)):
        oatsp(**args)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"f_start_hz": 0.0}, "f_start_hz=0.0 must be in (0, fs/2) = (0, 500.0) Hz"),
        ({"f_stop_hz": 500.0}, "f_stop_hz=500.0 must be in (0, fs/2) = (0, 500.0) Hz"),
        ({"f_stop_hz": 1.0}, "f_stop_hz=1.0 must be > f_start_hz=2.0"),
        ({"n_samples": 1000}, "n_samples=1000 is too short"),
    ],
)
def test_log_sweep_rejects_bad_parameters_naming_them(kwargs, message):
    args = {"n_samples": 4096, "f_start_hz": 2.0, "f_stop_hz": 100.0} | kwargs
    with pytest.raises(DataError) as info:
        log_sweep(**args)
    assert str(info.value).startswith(message)


def test_from_dict_rejects_wrong_schema_and_missing_keys():
    d = oatsp(64, 16).to_dict()
    with pytest.raises(DataError, match=r"schema='smcid\.other/1' must be 'smcid\.signal/1'"):
        ExcitationSignal.from_dict(d | {"schema": "smcid.other/1"})
    del d["fs_hz"], d["bias"]
    with pytest.raises(DataError, match=r"^sig\.json is missing key\(s\) fs_hz, bias$"):
        ExcitationSignal.from_dict(d, source="sig.json")
    with pytest.raises(DataError, match=r"^signal description: kind='pink' must be one of oatsp"):
        ExcitationSignal.from_dict(oatsp(64, 16).to_dict() | {"kind": "pink"})
    with pytest.raises(DataError, match="top level must be an object, got list"):
        ExcitationSignal.from_dict([1, 2])


def test_from_dict_takes_a_description_without_schema_or_derived_keys():
    sig = oatsp(64, 16, bias=0.5)
    parameters = {key: value for key, value in sig.to_dict().items() if key != "schema"}
    for derived in ("total_samples", "period_s", "energy_per_period", "sweep_rate_s"):
        del parameters[derived]
    assert ExcitationSignal.from_dict(parameters) == sig


def test_load_signal_names_the_file_on_bad_content(tmp_path):
    path = tmp_path / "signal.json"
    path.write_text("{not json")
    with pytest.raises(DataError, match=r"signal\.json: not valid JSON"):
        load_signal(path)
    path.write_text(json.dumps(oatsp(64, 16).to_dict() | {"stretch": 40}))
    with pytest.raises(DataError, match=r"signal.json: stretch=40 must be < n_samples/2 = 32"):
        load_signal(path)


@pytest.mark.parametrize("stretch", [64, 256, 1024, 1536])
def test_oatsp_energy_grows_like_the_stretch_at_fixed_peak(stretch):
    # A chirp of peak A lasting 2m samples carries about A^2 m: the SNR gain over one impulse.
    sig = oatsp(4096, stretch, amplitude=3.0)
    assert 0.9 < sig.energy_per_period / (9.0 * stretch) <= 1.0
