"""fit_percent of the sigcomp path scores the model, not differentiated encoder noise."""

import dataclasses

import numpy as np
import pytest

import smcid.identify._tsp as tsp_module
from smcid.identify._tsp import identify_tsp
from smcid.sigcomp._signals import oatsp

J, B, FS = 0.01, 0.1, 1000.0


def _position_log(sim, signal, *, noise_rad, quantum_rad, seed):
    u = signal.waveform()
    q = sim.zoh_position(u, J=J, B=B)
    rng = np.random.default_rng(seed)
    q = np.round(q / quantum_rad) * quantum_rad + noise_rad * rng.standard_normal(q.size)
    return sim.axis_log(u, q, "position")


@pytest.fixture(scope="module")
def noisy_biased_log(sim):
    """A velocity-biased TSP logged as quantized, noisy position (like an encoder)."""
    signal = oatsp(4096, 1024, fs_hz=FS, amplitude=0.5, bias=2.0, periods=4, warmup=1)
    # Differentiated at 1 kHz, this noise is larger than the TSP's velocity swing.
    return signal, _position_log(sim, signal, noise_rad=2e-3, quantum_rad=1e-3, seed=3)


def test_good_model_on_noisy_encoder_log_scores_high(noisy_biased_log):
    signal, log = noisy_biased_log
    result = identify_tsp(log, signal, friction=False)
    assert result.J == pytest.approx(J, rel=0.05)
    assert result.fit_kind == "simulation"
    assert result.fit_percent > 90.0


@pytest.mark.parametrize(("field", "scale", "at_most"), [("B", 1.3, 85.0), ("B", 0.7, 85.0)])
def test_wrong_model_scores_lower(noisy_biased_log, monkeypatch, field, scale, at_most):
    signal, log = noisy_biased_log
    score = tsp_module._simulation_fit

    def with_wrong_parameter(u, response, lin, **kwargs):
        scaled = {field: getattr(lin, field) * scale}
        wrong = dataclasses.replace(lin, parameters=dataclasses.replace(lin.parameters, **scaled))
        return score(u, response, wrong, **kwargs)

    monkeypatch.setattr(tsp_module, "_simulation_fit", with_wrong_parameter)
    assert identify_tsp(log, signal, friction=False).fit_percent < at_most
