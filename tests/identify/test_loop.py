"""Open or closed loop from the log alone (smcid.identify._loop): no false alarm on open-loop
logs (noise, a velocity-biased TSP, torque steps from rest with stiction), no miss on tracking
loops, the real benchmark's loop found; the margins are measured, not assumed."""

import os
from pathlib import Path

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._loop import CLOSED_SHARE, feedback_share, loop_evidence
from smcid.sigcomp._signals import oatsp

SEEDS = 10
N = 20_000
J, B = 0.02, 0.2
TSP = oatsp(4096, 1024, fs_hz=1000.0, amplitude=1.0, periods=4, warmup=1)
EMPS = Path(os.environ.get("SMCID_EMPS_DIR", "/work/shared/benchmarks/emps"))


def _trapezoid(n, rng, speeds=(0.5, 1.0, 2.0), ramp=50):
    """Velocity levels of random size and sign held 0.3-0.8 s, joined by ramps (rad)."""
    v, level = [], 0.0
    while len(v) < n:
        new = rng.choice(speeds) * rng.choice([-1.0, 1.0])
        v += list(np.linspace(level, new, ramp + 1)[1:]) + [new] * int(rng.uniform(300, 800))
        level = new
    v = np.array(v[:n]) * np.minimum(np.arange(n) / 500.0, 1.0)
    return np.concatenate([[0.0], np.cumsum(v[:-1])]) / 1000.0


OPEN = {
    "band noise, Coulomb friction": lambda sim, rng, seed: sim.simulate_axis(
        sim.band_noise(N, 30.0, rms=1.0, rng=rng), J=J, B=B, Fc=0.3, quantum=1e-4,
        noise_rad=3e-5, seed=seed,
    ),
    "velocity-biased TSP": lambda sim, rng, seed: sim.simulate_axis(
        0.2 * TSP.waveform() + 0.1, J=J, B=B, quantum=1e-4, noise_rad=2e-5, seed=seed
    ),
    "torque step from rest": lambda sim, rng, seed: sim.simulate_axis(
        np.where(np.arange(N) > 2000, rng.choice([-1.0, 1.0]) * rng.uniform(0.6, 1.2), 0.0),
        J=J, B=B, Fc=0.3, Fs=0.4, vs=0.02, offset=0.05, quantum=1e-4, noise_rad=2e-5,
        seed=seed,
    ),
}  # fmt: skip
CLOSED = {
    "PD tracking, drive noise": lambda sim, rng, seed: sim.simulate_axis(
        np.zeros(N), J=J, B=B, Fc=0.3, pd_bandwidth_hz=25.0, reference=_trapezoid(N, rng),
        quantum=1e-4, noise_rad=3e-5, drive_noise=0.05, seed=seed,
    ),
    "PD tracking, encoder only": lambda sim, rng, seed: sim.simulate_axis(
        np.zeros(N), J=J, B=B, Fc=0.3, pd_bandwidth_hz=25.0, reference=_trapezoid(N, rng),
        quantum=1e-4, seed=seed,
    ),
}  # fmt: skip


@pytest.fixture(scope="module")
def shares(sim):
    out = {}
    for name, make in {**OPEN, **CLOSED}.items():
        out[name] = []
        for seed in range(SEEDS):
            log = make(sim, np.random.default_rng(seed), seed)
            out[name].append(feedback_share(log.u, log.q))
    return out


@pytest.mark.parametrize("case", list(OPEN))
def test_open_loop_logs_are_not_called_closed(shares, case):
    """No false alarm in 10 seeds, and the margin below the threshold is at least 10x."""
    assert max(shares[case]) < 0.1 * CLOSED_SHARE, shares[case]


@pytest.mark.parametrize("case", list(CLOSED))
def test_tracking_loops_are_found(shares, case):
    """No miss in 10 seeds, at least 10x above the threshold."""
    assert min(shares[case]) > 10 * CLOSED_SHARE, shares[case]


def test_the_benchmark_log_is_a_closed_loop():
    from scipy.io import loadmat

    data = loadmat(EMPS / "DATA_EMPS.mat")
    assert feedback_share(data["vir"].ravel(), data["qm"].ravel()) > 10 * CLOSED_SHARE


def test_the_loop_given_or_implied_is_not_tested(sim):
    log = sim.axis_log(np.arange(100.0), np.arange(100.0) ** 2, "position")
    given = loop_evidence(log, "open")
    assert (given.loop, given.source, given.feedback_share) == ("open", "given", None)
    implied = loop_evidence(log, reference_given=True)
    assert (implied.loop, implied.source) == ("closed", "reference")
    assert "reference" in implied.reason()


def test_bad_loop_options_are_errors(sim):
    log = sim.axis_log(np.arange(100.0), np.arange(100.0), "position")
    with pytest.raises(DataError, match="loop='half' must be one of auto, open, closed"):
        loop_evidence(log, "half")
    with pytest.raises(DataError, match="loop='open' contradicts the reference"):
        loop_evidence(log, "open", reference_given=True)
