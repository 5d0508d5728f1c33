"""A periodic test signal logged without its signal.json (smcid.identify._periodic): found and
named with the option that passes it, before the inverse model's fallback; other inputs (noise,
a sine, steps, a closed loop's input) are not taken for one."""

import numpy as np
import pytest

from smcid.identify._estimate import identify_axis
from smcid.identify._periodic import periodic_input
from smcid.sigcomp._signals import oatsp

TSP = oatsp(4096, 1024, fs_hz=1000.0, amplitude=1.0, periods=4, warmup=1)


def test_a_tsp_log_without_its_sidecar_says_how_to_pass_it(sim):
    u = 0.2 * TSP.waveform() + 0.1
    log = sim.simulate_axis(u, J=0.02, B=0.2, quantum=1e-4, noise_rad=2e-5, seed=0)
    model = identify_axis(sim.axis_log(log.u, log.q, "position"))
    first = model.warnings[0]
    assert "repeats every 4096 samples" in first and "--excitation signal.json" in first
    assert "looks like one" in model.method_reason and model.method == "idim"


def test_a_tsp_through_a_drive_is_found(sim):
    """The recorded input of a TSP played through a noisy drive still repeats."""
    rng = np.random.default_rng(1)
    u = TSP.waveform() + 0.02 * rng.standard_normal(TSP.total_samples)
    found = periodic_input(u)
    assert found is not None and found.period == 4096 and found.periods == 5
    assert found.correlation > 0.99


@pytest.mark.parametrize(
    "make",
    [
        lambda sim, rng: sim.band_noise(20_000, 30.0, rng=rng),
        lambda sim, rng: np.sin(2 * np.pi * 3.0 * np.arange(20_000) / 1000.0),
        lambda sim, rng: np.where(np.arange(20_000) % 4000 < 2000, 1.0, 0.0),
        lambda sim, rng: sim.simulate_axis(
            np.zeros(20_000), J=0.02, B=0.2, pd_bandwidth_hz=20.0, quantum=1e-4,
            reference=np.cumsum(sim.band_noise(20_000, 2.0, rng=rng)) / 1000.0,
        ).u,
    ],
    ids=["noise", "sine", "square wave", "closed-loop input"],
)  # fmt: skip
def test_inputs_that_are_no_test_signal_are_left_alone(sim, make):
    assert periodic_input(make(sim, np.random.default_rng(2))) is None
