"""The input-timing check (smcid.identify._timing): a log fitted with the wrong convention
(held input fitted as sampled, or the reverse: a half-sample shift the delay check's floor
lets through) fails when the move matters, names the convention the data support, and raises
no alarm on the right one. Misses and false alarms measured on simulated logs with a known
truth (Coulomb friction, open loop with reversals and a PD loop, quantized and noisy).

The held truth is the simulator's (u held over each sample at 1 kHz); the sampled truth is a
continuous force: the axis (and, closed, its loop) simulated at 20 kHz and logged at 1 kHz,
u[n] the force at t_n.
"""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify._estimate import identify_axis
from smcid.identify._quality import quality_failures
from smcid.identify._tolerance import Tolerance

J, FC = 0.5, 1.0
UP = 20  # the sampled truth's simulation rate, per logged sample
OTHER = {"held": "sample", "sample": "held"}


def _log(sim, truth, closed, seed, *, B=20.0, n=12000, **defect):
    """A log of ``n`` samples at 1 kHz whose input follows the ``truth`` convention
    (``defect``: more options of the simulator, e.g. stiction or a delay)."""
    rng = np.random.default_rng(seed)
    up, fs = (1, 1000.0) if truth == "held" else (UP, 1000.0 * UP)
    m = n * up
    options = dict(J=J, B=B, Fc=FC, seed=seed, fs_hz=fs, substeps=20 // up, **defect)
    late = options.pop("late", 0)
    if closed:
        slow = sim.band_noise(n, 2.0, rms=0.5, rng=rng)
        reference = np.interp(np.arange(m) / up, np.arange(n), slow)
        # A loop as fast as the log is sampled: the held loop's encoder (1e-4 rad steps and
        # noise); the continuous loop's encoder finer (1e-5 rad steps, 5e-6 rad noise), as the
        # aliased noise of a loop faster than the log would otherwise hide the input's timing.
        fine = truth == "sample"
        run = sim.simulate_axis(
            np.zeros(m), quantum=1e-5 if fine else 1e-4, noise_rad=5e-6 if fine else 1e-4,
            pd_bandwidth_hz=15.0, reference=reference, **options,
        )  # fmt: skip
    else:
        t = np.arange(m) / up
        u = sim.band_noise(m, 20.0, rms=10.0, fs_hz=fs, rng=rng) + 5 * np.tanh(5 * np.sin(t / 800))
        run = sim.simulate_axis(u, quantum=1e-4, noise_rad=1e-4, **options)
    u = run.u[::up]
    if late:
        u = np.r_[np.full(late, u[0]), u[:-late]]
    return sim.axis_log(u, run.q[::up], "position")


def _outcomes(sim, truth, closed, seeds, **defect):
    """Per seed: (used, timing check, failures naming the timing) for both conventions."""
    out = []
    for seed in seeds:
        log = _log(sim, truth, closed, seed, **defect)
        for used in ("held", "sample"):
            model = identify_axis(log, method="idim", input_timing=used)
            failures = [f for f in quality_failures(model) if "--input-timing" in f]
            out.append((used, model.diagnostics["timing_check"], failures))
    return out


def _rates(outcomes, truth):
    """False alarms (the right convention failed), misses (a material wrong one passed) and
    the wrong-convention cases that were material."""
    alarms = [c for used, c, f in outcomes if used == truth and (c["failed"] or f)]
    wrong = [(c, f) for used, c, f in outcomes if used != truth]
    material = [(c, f) for c, f in wrong if c["material"]]
    misses = [c for c, f in material if not (c["failed"] and f and c["supported"] == truth)]
    return alarms, misses, len(material), len(wrong)


@pytest.mark.parametrize("truth", ["held", "sample"])
@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_a_wrong_input_timing_fails_and_names_the_supported_one(sim, truth, closed):
    """One seed per case: the wrong convention fails naming the right one (its remedy in the
    quality failure and the warning), the right one passes and is reported as supported."""
    log = _log(sim, truth, closed, 100)
    right = identify_axis(log, method="idim", input_timing=truth)
    wrong = identify_axis(log, method="idim", input_timing=OTHER[truth])
    assert right.diagnostics["timing_check"]["supported"] == truth
    assert not right.diagnostics["timing_check"]["failed"]
    assert not [f for f in quality_failures(right) if "--input-timing" in f]
    check = wrong.diagnostics["timing_check"]
    assert check["failed"] and check["supported"] == truth and check["z"] > check["sigmas"]
    assert abs(check["delay_samples"]) == pytest.approx(0.5, abs=0.25)
    [failure] = [f for f in quality_failures(wrong) if "--input-timing" in f]
    assert f"supports --input-timing {truth}, not {OTHER[truth]}" in failure
    assert any(f"give --input-timing {truth}" in w for w in wrong.warnings)
    # one remedy: the half sample is not also reported as a delay
    assert not wrong.diagnostics["delay_check"]["failed"]
    # the move the check reports is the one between the two fits
    move = wrong.diagnostics["timing_check"]["moves"]["J"]
    assert right.J / wrong.J - 1 == pytest.approx(move, abs=0.005)


def test_an_immaterial_timing_move_does_not_fail(sim):
    """A 2 % move of J between the conventions within a 5 % tolerance: the supported
    convention is reported, nothing fails."""
    log = _log(sim, "held", False, 101)
    loose = Tolerance(*[0.05] * 4)
    model = identify_axis(log, method="idim", input_timing="sample", tolerance=loose)
    check = model.diagnostics["timing_check"]
    assert check["supported"] == "held" and not check["material"] and not check["failed"]
    assert not [f for f in quality_failures(model) if "--input-timing" in f]


def test_the_cli_exits_3_on_a_wrong_timing_and_passes_with_the_supported_one(sim, tmp_path):
    log = _log(sim, "held", False, 102)
    path = tmp_path / "axis.csv"
    t = np.arange(log.n_samples) / log.fs_hz
    np.savetxt(path, np.column_stack([t, log.u, log.y]), delimiter=",",
               header="time_s,u,q", comments="", fmt="%.17g")  # fmt: skip
    options = ["identify", str(path), "--input-col", "u", "--output-col", "q", "--method", "idim"]
    wrong = CliRunner().invoke(main, [*options, "--input-timing", "sample"])
    assert wrong.exit_code == 3 and "give --input-timing held" in wrong.stderr
    right = CliRunner().invoke(main, [*options, "--input-timing", "held"])
    assert "--input-timing" not in right.stderr.split("Error:")[-1]
    assert json.loads(right.stdout)["axes"][0]["diagnostics"]["timing_check"]["supported"] == "held"


@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_a_delay_stays_the_delay_checks(sim, closed):
    """A 2-sample transport delay, or the input logged 2 samples late, on a held log: the
    delay check names it, the timing check does not claim it (with either convention)."""
    for log in (
        _log(sim, "held", closed, 103, delay_samples=2),
        _log(sim, "held", closed, 104, late=2),
    ):
        for used in ("held", "sample"):
            model = identify_axis(log, method="idim", input_timing=used)
            assert model.diagnostics["delay_check"]["failed"], used
            assert not model.diagnostics["timing_check"]["failed"], used
            assert not [f for f in quality_failures(model) if "--input-timing" in f]


@pytest.mark.slow
@pytest.mark.parametrize("truth", ["held", "sample"])
@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_misses_and_false_alarms_over_20_seeds(sim, truth, closed):
    """20 seeds per case, both conventions fitted on each log; the wrong one moved J by about
    2 % (B Ts / 2), material in 20 of 20 logs of every case. Measured: no false alarm and no
    miss in any case (0 of 20 each). z of the right convention (of the wrong one): held open
    -28.6 to -35.8 (+7.6 to +8.5), sampled open -20.7 to -32.4 (+6.9 to +8.0), held closed
    -7.3 to -10.3 (+6.3 to +7.9), sampled closed -3.5 to -9.2 (+3.2 to +7.3: the closest to
    the threshold 3, the loop's noise in the logged input)."""
    outcomes = _outcomes(sim, truth, closed, range(20))
    alarms, misses, material, wrong = _rates(outcomes, truth)
    assert material == wrong
    assert alarms == []
    assert len(misses) <= 1, misses


@pytest.mark.slow
@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_stiction_raises_no_timing_alarm_over_20_seeds(sim, closed):
    """Stribeck friction (static level 2x Coulomb, vs 0.05 rad/s) on held logs, 20 seeds: a
    friction the model lacks must not pass for a timing. Measured: no false alarm in 40 (z of
    the right convention -15.0 to -20.4 open, -7.3 to -10.5 closed), and the wrong convention
    still failed in 40 of 40."""
    outcomes = _outcomes(sim, "held", closed, range(20), Fs=2.0, vs=0.05)
    alarms, misses, material, wrong = _rates(outcomes, "held")
    assert material == wrong
    assert alarms == []
    assert len(misses) <= 1, misses
