"""The signal-compression path on simulated TSP logs with known truth (smcid.identify._tsp,
.fit)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid.identify._estimate import identify_axis
from smcid.identify._fit import zoh_response
from smcid.identify._tsp import identify_tsp, match_signal
from smcid.sigcomp._signals import oatsp

J, B, FS = 0.01, 0.1, 1000.0


@pytest.fixture(scope="module")
def tsp():
    return oatsp(4096, 1024, fs_hz=FS, amplitude=1.0, periods=4, warmup=1)


@pytest.fixture(scope="module")
def biased_tsp():
    return oatsp(4096, 1024, fs_hz=FS, amplitude=1.0, bias=2.0, periods=4, warmup=1)


def test_zoh_response_is_the_dft_of_the_exact_impulse_response(sim):
    n = 512
    impulse = np.zeros(20 * n)
    impulse[0] = 1.0
    for kind, y in (
        ("velocity", sim.zoh_velocity(impulse, J=J, B=B)),
        ("position-difference", np.diff(sim.zoh_position(impulse, J=J, B=B), prepend=0.0) * FS),
    ):
        circular = y.reshape(20, n).sum(axis=0)
        f = np.fft.rfftfreq(n, 1 / FS)
        expected = zoh_response(f, J=J, B=B, fs_hz=FS, kind=kind)
        np.testing.assert_allclose(np.fft.rfft(circular), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("kind", ["velocity", "position"])
def test_noise_free_tsp_log_gives_exact_parameters(sim, tsp, kind):
    u = tsp.waveform()
    y = (sim.zoh_velocity if kind == "velocity" else sim.zoh_position)(u, J=J, B=B)
    model = identify_axis(sim.axis_log(u, y, kind), excitation=tsp, friction=False)
    assert model.method == "sigcomp"
    assert model.J == pytest.approx(J, rel=5e-4)
    assert model.B == pytest.approx(B, rel=5e-4)
    assert abs(model.delay_s) < 1e-6
    assert model.fit_percent > 99.9


def test_delay_is_fitted(sim, tsp):
    u = tsp.waveform()
    v = sim.zoh_velocity(u, J=J, B=B)
    delayed = np.concatenate([np.zeros(2), v[:-2]])
    result = identify_tsp(sim.axis_log(u, delayed, "velocity"), tsp, friction=False)
    assert result.delay_s == pytest.approx(2e-3, abs=1e-6)
    assert result.J == pytest.approx(J, rel=5e-4)


def test_signal_is_found_after_idle_samples(sim, tsp):
    u = np.concatenate([np.zeros(777), tsp.waveform(), np.zeros(100)])
    v = sim.zoh_velocity(u, J=J, B=B)
    result = identify_tsp(sim.axis_log(u, v, "velocity"), tsp, friction=False)
    assert result.match.start == 777
    assert result.J == pytest.approx(J, rel=5e-4)


def test_filtered_drive_input_uses_measured_input_mode(sim, tsp):
    """A current loop (here 150 Hz first order) makes the applied input differ from the TSP."""
    ideal = tsp.waveform()
    applied = signal.lfilter(*signal.butter(1, 150.0, fs=FS), ideal)
    v = sim.zoh_velocity(applied, J=J, B=B)
    result = identify_tsp(sim.axis_log(applied, v, "velocity"), tsp, friction=False)
    assert result.compression.mode == "measured-input"
    assert result.J == pytest.approx(J, rel=2e-3)
    assert result.B == pytest.approx(B, rel=2e-3)


def _noisy_fits(sim, tsp, seeds, snr_db=20.0):
    """The whole sigcomp path on many seeds of a 20 dB SNR velocity log (noise drawn at once)."""
    u = tsp.waveform()
    v = sim.zoh_velocity(u, J=J, B=B)
    sigma = np.std(v[tsp.n_samples :]) / 10 ** (snr_db / 20)
    rng = np.random.default_rng(20261214)
    noisy = v + sigma * rng.standard_normal((seeds, v.size))
    fits = [identify_tsp(sim.axis_log(u, y, "velocity"), tsp, friction=False) for y in noisy]
    # Noise law (docs/method.md §3): std(J)/J ~ std(B)/B ~ 2 sqrt(Ts/tau) sigma_h / h1,
    # sigma_h = sigma/sqrt(E_x P)
    sigma_h = sigma / math.sqrt(tsp.energy_per_period * tsp.periods)
    bound = 2 * math.sqrt((1 / FS) / (J / B)) * sigma_h / ((1 / FS) / J)
    return fits, bound


def test_20db_errors_follow_the_noise_law(sim, tsp):
    fits, bound = _noisy_fits(sim, tsp, 20)
    for key in ("J", "B"):
        truth = {"J": J, "B": B}[key]
        errors = np.array([abs(getattr(f, key) - truth) / truth for f in fits])
        assert np.median(errors) <= 0.01
        assert np.median(errors) <= 1.5 * bound


def test_95_percent_intervals_cover_the_truth(sim, tsp):
    fits, _ = _noisy_fits(sim, tsp, 100)
    for key in ("J", "B"):
        truth = {"J": J, "B": B}[key]
        inside = [abs(getattr(f, key) - truth) <= 1.96 * getattr(f, f"{key}_stderr") for f in fits]
        assert 0.90 <= np.mean(inside) <= 0.98


@pytest.fixture(scope="module")
def friction_logs(sim, tsp, biased_tsp):
    out = {}
    for name, sig in (("biased", biased_tsp), ("zero_mean", tsp)):
        fc = 0.15 * float(np.max(np.abs(sig.period)))  # 15 % of the peak drive
        axis = sim.FrictionAxis(J=J, B=B, Fc=fc, offset=0.0)
        q, v = axis.run(sig.waveform())
        out[name] = (sig, q, v, fc)
    return out


def test_velocity_bias_makes_coulomb_friction_harmless(sim, friction_logs):
    sig, _, v, fc = friction_logs["biased"]
    model = identify_axis(sim.axis_log(sig.waveform(), v, "velocity"), excitation=sig)
    assert model.method == "sigcomp"
    assert model.J == pytest.approx(J, rel=0.01)
    assert model.B == pytest.approx(B, rel=0.01)
    assert model.Fc == pytest.approx(fc, rel=0.01)
    assert not any("reverses" in w for w in model.warnings)


@pytest.mark.parametrize("kind", ["velocity", "position"])
def test_zero_mean_excitation_warns_and_joint_fit_recovers(sim, friction_logs, kind):
    sig, q, v, fc = friction_logs["zero_mean"]
    model = identify_axis(
        sim.axis_log(sig.waveform(), v if kind == "velocity" else q, kind), excitation=sig
    )
    assert any("velocity reverses" in w for w in model.warnings)
    linear_b = model.diagnostics["compression_fit"]["B"]
    assert linear_b > 1.5 * B  # friction acting as extra damping
    assert model.J == pytest.approx(J, rel=0.05)
    assert model.B == pytest.approx(B, rel=0.05)
    assert model.Fc == pytest.approx(fc, rel=0.05)
    assert "joint time-domain fit" in model.method_reason


def test_short_log_is_insufficient(sim, tsp):
    u = tsp.waveform()[:10000]
    with pytest.raises(InsufficientExcitationError, match="excitation needs"):
        identify_tsp(sim.axis_log(u, sim.zoh_velocity(u, J=J, B=B), "velocity"), tsp)


def test_auto_falls_back_to_idim_when_the_log_is_too_short(sim, tsp):
    u = tsp.waveform()[:10000]
    model = identify_axis(
        sim.axis_log(u, sim.zoh_velocity(u, J=J, B=B), "velocity"), excitation=tsp, friction=False
    )
    assert model.method == "idim"
    assert "unusable" in model.method_reason


def test_sampling_rate_mismatch_is_an_error(sim, tsp):
    u = tsp.waveform()
    log = dataclasses.replace(
        sim.axis_log(u, sim.zoh_velocity(u, J=J, B=B), "velocity"), fs_hz=500.0
    )
    with pytest.raises(DataError, match="log sampled at 500 Hz but the excitation at fs_hz=1000"):
        identify_tsp(log, tsp)


def test_unrelated_input_is_not_matched(tsp):
    rng = np.random.default_rng(1)
    match = match_signal(rng.standard_normal(tsp.total_samples), tsp)
    assert match.correlation < 0.2
