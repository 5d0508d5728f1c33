"""Acceptance of the default closed-loop estimator on logs simulated independently of smcid
(the tests' fine-step integrator, conftest.py): a PD loop tracking a reference of velocity
levels, a 1e-4 rad encoder with noise, white drive noise, stiction and Stribeck friction, an
offset; 20 seeds of 2 minutes at 1 kHz. With the reference and the controller given, the
default (IDIM-IV) puts J and B within 1 % and within 2 of their total standard errors, and its
95 % intervals cover the truth, where IDIM-LS's defaults are biased (measured with the friction
families and the narrower zero-velocity exclusion: the IV J 19, B 19 of 20, intervals 19, 19;
IDIM-LS J 7 of 20, intervals 5)."""

import dataclasses
import math

import numpy as np
import pytest

from smcid.identify._controller import Controller
from smcid.identify._estimate import identify_axis
from smcid.identify._quality import quality_failures

SEEDS = 20
N = 120_000
J, B, FC, FS, VS, OFFSET = 0.02, 0.2, 0.3, 0.4, 0.02, -0.05
BANDWIDTH_HZ = 25.0
WN = 2 * math.pi * BANDWIDTH_HZ
# The integrator's PD law (zeta 0.7, derivative through a 200 Hz first-order low-pass).
LAW = Controller(kp=J * WN**2, kd=2 * 0.7 * WN * J - B, velocity="lowpass", velocity_hz=200.0)


def reference(rng):
    """Velocity levels of +/-0.5, 1 or 2 rad/s held 0.3-0.8 s, joined by 20 ms ramps."""
    v, level = [], 0.0
    while len(v) < N:
        new = rng.choice([0.5, 1.0, 2.0]) * rng.choice([-1.0, 1.0])
        v += list(np.linspace(level, new, 21)[1:]) + [new] * int(rng.uniform(300, 800))
        level = new
    v = np.array(v[:N]) * np.minimum(np.arange(N) / 500.0, 1.0)
    return np.concatenate([[0.0], np.cumsum(v[:-1])]) / 1000.0


@pytest.fixture(scope="module")
def outcomes(sim):
    rows = {"iv": [], "ls": []}
    for seed in range(SEEDS):
        rng = np.random.default_rng(seed)
        ref = reference(rng)
        log = sim.simulate_axis(
            np.zeros(N), J=J, B=B, Fc=FC, Fs=FS, vs=VS, offset=OFFSET,
            pd_bandwidth_hz=BANDWIDTH_HZ, reference=ref, quantum=1e-4, noise_rad=3e-5,
            drive_noise=0.15, seed=seed,
        )  # fmt: skip
        axis_log = dataclasses.replace(sim.axis_log(log.u, log.q, "position"), reference=ref)
        for key, options in (("iv", {"controller": LAW}), ("ls", {"estimator": "ls"})):
            model = identify_axis(axis_log, **options)
            row = {"failed": bool(quality_failures(model)), "estimator": model.estimator}
            for name, truth in (("J", J), ("B", B)):
                row[name] = getattr(model, name) / truth - 1
                row[f"{name}_z"] = (getattr(model, name) - truth) / model.total_stderr(name)
            rows[key].append(row)
    return rows


def _count(rows, test):
    return sum(1 for row in rows if test(row))


def _good(name):
    return lambda row: abs(row[name]) <= 0.01 and abs(row[f"{name}_z"]) <= 2.0


@pytest.mark.slow
def test_the_default_is_the_iv_and_within_one_percent_and_two_sigma(outcomes):
    """Measured: J 19, B 19 of 20 (both together 18; 2-sigma bounds give an exact estimator
    18.2 of 20 on average)."""
    iv = outcomes["iv"]
    assert {row["estimator"] for row in iv} == {"iv"}
    assert _count(iv, _good("J")) >= 18
    assert _count(iv, _good("B")) >= 18
    assert not any(row["failed"] for row in iv)


@pytest.mark.slow
def test_the_iv_intervals_cover_the_truth(outcomes):
    """The 95 % intervals (1.96 total sigma) hold the truth in 17-20 of 20 (measured 19, 19)."""
    for name in ("J", "B"):
        covered = _count(outcomes["iv"], lambda row, n=name: abs(row[f"{n}_z"]) <= 1.96)
        assert 17 <= covered <= 20, name


@pytest.mark.slow
def test_least_squares_defaults_are_biased_on_the_same_logs(outcomes):
    """IDIM-LS's J is high by many standard errors of the 20-seed mean (+0.51 %, measured) and
    within 1 % and 2 sigma in fewer seeds than the IV's (7 against 19); the IV's mean error is
    less than half of it (+0.21 %, measured: the rows beside the axis' brief sticks at
    reversals, which the zero-velocity exclusion keeps, move both estimators alike, as on a
    noise-free loop, tests/identify/test_idim_iv.py; with the exclusion widened by the filter's
    support it was -0.06 %)."""
    ls = np.array([row["J"] for row in outcomes["ls"]])
    iv = np.array([row["J"] for row in outcomes["iv"]])
    assert ls.mean() > 3 * ls.std() / math.sqrt(SEEDS)
    assert abs(iv.mean()) < 0.5 * abs(ls.mean())
    assert _count(outcomes["ls"], _good("J")) < _count(outcomes["iv"], _good("J"))
