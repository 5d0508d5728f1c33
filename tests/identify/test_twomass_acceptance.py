"""Acceptance of the two-mass identification (docs/identification.md, flexible axes):
synthetic two-mass axes over f_ar 15-80 Hz, f_r 1.3-3 f_ar, damping 0.02-0.2, encoder noise
30 dB below the motion the test signal makes, quantized; and rigid axes, which ``auto`` must
keep rigid without flagging them. Monte Carlo over seeds: slow."""

import math

import numpy as np
import pytest

from smcid.identify._estimate import identify_axis
from smcid.identify._friction import FrictionCurve
from smcid.identify._quality import quality_failures
from smcid.identify._twomass_sim import TwoMassAxis
from smcid.sigcomp._protocol import off_grid_speed, reciprocating
from smcid.sigcomp._signals import oatsp

FS = 1000.0
SEEDS = range(20)
#: The closed-loop coverage is a rate over seeds: 20 seeds of 4 correlated parameters gave 100 %
#: and 88 % on two halves of these 40 (the issue's count), so all 40 are run.
CLOSED_LOOP_SEEDS = range(40)
PAIR = ("f_ar_hz", "f_r_hz", "zeta_ar", "zeta_r")


def _draw(seed):
    """A two-mass axis of rigid J 0.02, B 0.1, Coulomb 0.2 and a random pair."""
    rng = np.random.default_rng(1000 + seed)
    f_ar = float(np.exp(rng.uniform(np.log(15.0), np.log(80.0))))
    ratio, zeta = float(rng.uniform(1.3, 3.0)), float(rng.uniform(0.02, 0.2))
    friction = FrictionCurve.coulomb(B=0.1, Fc=0.2)
    return TwoMassAxis.from_modal(
        J=0.02, f_ar_hz=f_ar, f_r_hz=ratio * f_ar, zeta=zeta, friction=friction
    )


def _tsp_case(flex, seed):
    sig = oatsp(4096, 1024, fs_hz=FS, amplitude=1.0, bias=2.0, periods=4, warmup=1)
    axis = _draw(seed)
    logs, _ = flex.tsp_logs(axis, sig, snr_db=30.0, seeds=[seed])
    return axis, logs[0], sig


def _protocol_case(flex, seed):
    protocol = reciprocating(1.0, off_grid_speed(0.25, 1e-5, FS), n_samples=1024,
                             amplitude=0.3, periods=24)  # fmt: skip
    wn = 2 * math.pi * 5.0  # a 5 Hz PD loop on the motor encoder
    axis = _draw(seed)
    logs, _, _ = flex.protocol_logs(
        axis, protocol, kp=0.02 * wn**2, kd=2 * 0.7 * wn * 0.02 - 0.1, snr_db=30.0, seeds=[seed]
    )
    return axis, logs[0], protocol


def _outcomes(flex, case, seeds=SEEDS):
    """Per seed: the relative errors and the errors in standard errors of the pair."""
    out = []
    for seed in seeds:
        axis, log, excitation = case(flex, seed)
        try:
            model = identify_axis(log, excitation=excitation)
        except Exception as exc:  # an error exit is a miss, counted below
            out.append({"seed": seed, "error": str(exc)})
            continue
        truth = axis.modal()
        row = {"seed": seed, "failures": quality_failures(model, min_fit_percent=50.0)}
        if model.flexible is not None:
            fit = model.flexible
            err = {n: getattr(fit.parameters, n) - getattr(truth, n) for n in PAIR}
            row["relative"] = {n: abs(err[n] / getattr(truth, n)) for n in PAIR}
            row["z"] = {n: err[n] / fit.stderr[n] for n in PAIR}
        out.append(row)
    return out


def _assert_accurate(rows, *, passing):
    fitted = [r for r in rows if "relative" in r and not r["failures"]]
    assert len(fitted) >= passing, [r for r in rows if r not in fitted]
    for r in fitted:
        rel = r["relative"]
        assert rel["f_ar_hz"] < 0.02 and rel["f_r_hz"] < 0.02, r
        assert rel["zeta_ar"] < 0.2 and rel["zeta_r"] < 0.2, r
    return fitted


@pytest.mark.slow
def test_tsp_logs_of_two_mass_axes(flex):
    """Measured over 40 seeds: all fitted two-mass and passing, f_ar and f_r within 0.15 %,
    damping within 0.4 %, the 95 % intervals of the pair covering the truth in 94 %."""
    fitted = _assert_accurate(_outcomes(flex, _tsp_case), passing=len(SEEDS))
    z = np.array([[r["z"][n] for n in PAIR] for r in fitted])
    coverage = float(np.mean(np.abs(z) <= 1.96))
    assert 0.90 <= coverage <= 0.98, coverage


@pytest.fixture(scope="module")
def protocol_rows(flex):
    return _outcomes(flex, _protocol_case, CLOSED_LOOP_SEEDS)


@pytest.mark.slow
def test_closed_loop_logs_of_two_mass_axes_are_accurate_or_flagged(protocol_rows):
    """Measured over 40 seeds: 38 fitted two-mass and passing with f_ar and f_r within 0.04 %
    and damping within 0.12 %; two, the protocol's amplitude too large for their axes (every
    period's speed within 5 % of zero), refused with the protocol's own error."""
    _assert_accurate(protocol_rows, passing=len(CLOSED_LOOP_SEEDS) - 2)
    for r in protocol_rows:
        if "error" in r:
            assert "lower the amplitude" in r["error"], r


@pytest.mark.slow
def test_closed_loop_two_mass_intervals_cover_the_truth(protocol_rows):
    """Measured over 40 seeds: 94 % (143 of 152). It was 82 %: periods whose speed fell to
    ~0 at the samples (the motor stopping between them, Coulomb friction holding it) biased
    f_ar, f_r and the damping by 2-10 standard errors the strokes' scatter could not show;
    periods that come within 5 % of zero speed are now dropped. Over 5 noise draws of the first
    20 axes: 94 % (one stroke direction left: 90 %; both: 97.5 %)."""
    z = np.array([[r["z"][n] for n in PAIR] for r in protocol_rows if "z" in r])
    coverage = float(np.mean(np.abs(z) <= 1.96))
    assert 0.90 <= coverage <= 0.98, coverage


@pytest.mark.slow
def test_rigid_axes_stay_rigid_and_pass(sim, flex):
    """Rigid axes (J 0.005-0.5, B/J 1-20 /s, Coulomb 0.1) under the velocity-biased TSP at
    30 dB, quantized: measured over 40 seeds, auto kept every one rigid with no failure."""
    rigid = flagged = 0
    for seed in SEEDS:
        rng = np.random.default_rng(2000 + seed)
        J = float(np.exp(rng.uniform(np.log(0.005), np.log(0.5))))
        B = J * float(np.exp(rng.uniform(0.0, np.log(20.0))))
        sig = oatsp(4096, 1024, fs_hz=FS, amplitude=1.0, bias=1.5, periods=4, warmup=1)
        u = sig.waveform()
        clean = sim.simulate_axis(u, J=J, B=B, Fc=0.1)
        sigma = flex.difference_noise(clean.q_true[sig.n_samples :], 30.0)
        run = sim.simulate_axis(u, J=J, B=B, Fc=0.1, noise_rad=sigma, quantum=sigma, seed=seed)
        model = identify_axis(sim.axis_log(run.u, run.q, "position"), excitation=sig)
        rigid += model.flexible is None
        flagged += bool(quality_failures(model, min_fit_percent=50.0))
    assert rigid >= 0.95 * len(SEEDS) and flagged <= 0.05 * len(SEEDS), (rigid, flagged)
