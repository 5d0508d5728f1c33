"""Input delays: searched both ways (an acausal input named), and checked when not searched,
with misses and false alarms measured on simulated logs. Each test fails on the commit before
the change (negative delays were not searched, and nothing checked for a delay)."""

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.identify._estimate import identify_axis
from smcid.identify._quality import quality_failures

J, B, FC = 0.5, 10.0, 1.0


def _log(sim, seed, *, closed, delay=0, late=0, n=20000):
    """An axis with Coulomb friction, quantized and noisy, in open loop (a band-limited input
    with reversals) or under a PD loop; ``delay`` samples between u and the force, or the input
    logged ``late`` samples late (the output leads it)."""
    rng = np.random.default_rng(seed)
    if closed:
        run = sim.simulate_axis(
            np.zeros(n), J=J, B=B, Fc=FC, quantum=1e-4, noise_rad=1e-4, delay_samples=delay,
            pd_bandwidth_hz=15.0, reference=sim.band_noise(n, 2.0, rms=0.5, rng=rng), seed=seed,
        )  # fmt: skip
    else:
        u = sim.band_noise(n, 20.0, rms=10.0, rng=rng) + 5 * np.sign(np.sin(np.arange(n) / 800))
        run = sim.simulate_axis(
            u, J=J, B=B, Fc=FC, quantum=1e-4, noise_rad=1e-4, delay_samples=delay, seed=seed
        )
    u = run.u if not late else np.r_[np.full(late, run.u[0]), run.u[:-late]]
    return sim.axis_log(u, run.q, "position"), run


def _delay_failures(model):
    return [f for f in quality_failures(model) if "delay" in f or "leading" in f]


@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_a_transport_delay_fails_the_check_and_names_the_remedy(sim, closed):
    """Before: a 5-sample delay gave J several % off with exit 0 and no hint."""
    log, _ = _log(sim, 1, closed=closed, delay=5)
    model = identify_axis(log, method="idim")
    check = model.diagnostics["delay_check"]
    assert check["failed"] and check["delay_samples"] == pytest.approx(5, abs=0.6)
    [failure] = _delay_failures(model)
    assert "an input delay of 4." in failure or "an input delay of 5." in failure
    assert "--max-delay-samples 5" in failure
    fitted = identify_axis(log, method="idim", max_delay_samples=8)
    assert fitted.delay_s == pytest.approx(5e-3) and fitted.J == pytest.approx(J, rel=5e-3)
    assert "delay_check" not in fitted.diagnostics


@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_an_input_logged_late_is_named_acausal_and_searched_both_ways(sim, closed):
    """Before: J -10 % or more, and --max-delay-samples did not help (only d >= 0 searched)."""
    log, _ = _log(sim, 2, closed=closed, late=5)
    model = identify_axis(log, method="idim")
    [failure] = _delay_failures(model)
    assert "the output leading the input (acausal) of 5." in failure
    assert any("acausal: the input is logged late" in w for w in model.warnings)
    fitted = identify_axis(log, method="idim", max_delay_samples=10)
    assert fitted.delay_s == pytest.approx(-5e-3) and fitted.J == pytest.approx(J, rel=5e-3)
    assert any("the best input delay is -5 samples" in w for w in fitted.warnings)
    assert not _delay_failures(fitted)


def test_clean_logs_raise_no_delay_alarm(sim):
    """No false alarm: open and closed loop, friction, quantization and noise, 6 seeds each."""
    alarms = []
    for closed in (False, True):
        for seed in range(6):
            log, _ = _log(sim, 10 + seed, closed=closed, n=12000)
            model = identify_axis(log, method="idim")
            if model.diagnostics["delay_check"]["failed"]:
                alarms.append((closed, seed, model.diagnostics["delay_check"]))
    assert alarms == []


def test_the_cli_exits_3_on_a_delay_and_fits_it_when_asked(sim, tmp_path):
    log, run = _log(sim, 3, closed=False, delay=5)
    path = tmp_path / "delayed.csv"
    np.savetxt(path, np.column_stack([run.time_s, log.u, log.y]), delimiter=",",
               header="time_s,u,q", comments="", fmt="%.17g")  # fmt: skip
    options = ["identify", str(path), "--input-col", "u", "--output-col", "q"]
    result = CliRunner().invoke(main, options)
    assert result.exit_code == 3 and "--max-delay-samples 5" in result.stderr
    fitted = CliRunner().invoke(main, [*options, "--max-delay-samples", "6"])
    assert "input delay" not in fitted.stderr.split("Error:")[-1]
