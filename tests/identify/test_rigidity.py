"""The compression fit's adequacy check and the rigid-or-two-mass choice
(smcid.identify._rigidity, through identify_axis), on simulated axes with a known truth."""

import math
import re

import numpy as np
import pytest

from smcid._common.errors import InsufficientExcitationError
from smcid.identify._bode import bode_plots
from smcid.identify._estimate import identify_axis
from smcid.identify._friction import FrictionCurve
from smcid.identify._model import IdentifiedModel
from smcid.identify._quality import quality_failures
from smcid.identify._rigidity import CHI2_FAR
from smcid.identify._twomass_sim import TwoMassAxis
from smcid.sigcomp._protocol import off_grid_speed, reciprocating
from smcid.sigcomp._signals import oatsp

FS = 1000.0


def _tsp(bias=2.0):
    return oatsp(4096, 1024, fs_hz=FS, amplitude=1.0, bias=bias, periods=4, warmup=1)


def _two_mass(f_ar, f_r, zeta, *, Fc=0.0):
    friction = FrictionCurve.coulomb(B=0.1, Fc=Fc)
    return TwoMassAxis.from_modal(J=0.02, f_ar_hz=f_ar, f_r_hz=f_r, zeta=zeta, friction=friction)


def _rigid_log(sim, flex, seed, *, snr_db=30.0, J=0.02, B=0.1, Fc=0.1, lag_hz=None):
    """A rigid axis with Coulomb friction under the velocity-biased TSP, its encoder noise
    ``snr_db`` below the position's first difference and quantized at that noise's std."""
    sig = _tsp(bias=1.5)
    u = sig.waveform()
    clean = sim.simulate_axis(u, J=J, B=B, Fc=Fc, lag_hz=lag_hz)
    sigma = flex.difference_noise(clean.q_true[sig.warmup * sig.n_samples :], snr_db)
    run = sim.simulate_axis(
        u, J=J, B=B, Fc=Fc, lag_hz=lag_hz, noise_rad=sigma, quantum=sigma, seed=seed
    )
    return sim.axis_log(run.u, run.q, "position"), sig


@pytest.fixture(scope="module")
def example(flex):
    """docs/identification.md's example: rigid J 0.02, f_ar 30 Hz, f_r 60 Hz, damping 0.05,
    the velocity-biased TSP, 40 dB."""
    axis = _two_mass(30.0, 60.0, 0.05)
    sig = _tsp()
    logs, _ = flex.tsp_logs(axis, sig, snr_db=40.0, seeds=[1])
    return axis, sig, logs[0]


def test_a_rigid_fit_of_a_two_mass_axis_fails_naming_the_resonance(example):
    _, sig, log = example
    axis = identify_axis(log, excitation=sig, model="rigid")
    assert axis.flexible is None
    failures = quality_failures(axis, min_fit_percent=50.0)
    assert len(failures) == 1
    found = re.search(r"misses a resonance at ([\d.]+) Hz with an anti-resonance at ([\d.]+) Hz",
                      failures[0])  # fmt: skip
    assert found, failures[0]
    assert float(found.group(1)) == pytest.approx(60.0, rel=0.02)
    assert float(found.group(2)) == pytest.approx(30.0, rel=0.02)
    rigidity = axis.diagnostics["rigidity"]
    assert rigidity["rigid_chi2_reduced"] > 100 * CHI2_FAR
    assert rigidity["delay_s"] < -0.25 / FS  # acausal, beyond the stated quarter sample
    assert "reduced chi-square" in failures[0] and "acausal" in failures[0]
    assert rigidity["two_mass_fit"]["f_r_hz"] == pytest.approx(60.0, rel=0.02)


def test_auto_fits_the_two_mass_model_with_intervals_that_hold_the_truth(example):
    truth_axis, sig, log = example
    axis = identify_axis(log, excitation=sig)
    assert quality_failures(axis, min_fit_percent=50.0) == []
    fit = axis.flexible
    assert fit is not None and axis.diagnostics["rigidity"]["model"] == "two-mass"
    truth = truth_axis.modal()
    for name in ("f_ar_hz", "f_r_hz", "zeta_ar", "zeta_r", "J", "B"):
        value, sigma = getattr(fit.parameters, name), fit.stderr[name]
        assert sigma > 0
        assert abs(value - getattr(truth, name)) <= 4 * sigma, name
    assert fit.parameters.f_ar_hz == pytest.approx(30.0, rel=0.02)
    assert axis.J == fit.parameters.J and axis.B == fit.parameters.B
    assert fit.chi2_reduced == pytest.approx(1.0, abs=0.3)


def test_a_pair_low_in_the_band_still_gets_a_rigid_start_and_a_two_mass_fit(flex):
    """f_ar 17 Hz, f_r 50 Hz: the rigid fit's equation-error start, over the lowest 80 Hz,
    once found a negative time constant there and stopped; it now retries lower."""
    axis = _two_mass(17.2, 49.6, 0.07)
    sig = _tsp()
    logs, _ = flex.tsp_logs(axis, sig, snr_db=30.0, seeds=[5])
    model = identify_axis(logs[0], excitation=sig)
    assert model.flexible is not None
    assert model.flexible.parameters.f_ar_hz == pytest.approx(axis.modal().f_ar_hz, rel=0.02)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_rigid_axis_passes_and_auto_keeps_it_rigid(sim, flex, seed):
    log, sig = _rigid_log(sim, flex, seed)
    for model in ("auto", "rigid"):
        axis = identify_axis(log, excitation=sig, model=model)
        assert axis.flexible is None and axis.diagnostics["rigidity"]["model"] == "rigid"
        assert quality_failures(axis, min_fit_percent=50.0) == []
        assert axis.J == pytest.approx(0.02, rel=0.01)


def test_forcing_two_mass_on_a_rigid_axis_fails_saying_the_data_do_not_support_it(sim, flex):
    log, sig = _rigid_log(sim, flex, 0, snr_db=40.0)
    axis = identify_axis(log, excitation=sig, model="two-mass")
    failures = quality_failures(axis, min_fit_percent=50.0)
    assert any("--model two-mass: the pair is not supported by the data" in f for f in failures)


def test_an_unmodelled_lag_fails_the_rigid_fit_naming_the_likely_causes(sim, flex):
    """A first-order lag at 60 Hz between u and the force (a slow current loop)."""
    log, sig = _rigid_log(sim, flex, 1, snr_db=40.0, lag_hz=60.0)
    axis = identify_axis(log, excitation=sig)
    failures = quality_failures(axis, min_fit_percent=50.0)
    assert len(failures) == 1
    assert "the rigid model does not explain the compressed response" in failures[0]
    assert "likely an unmodelled dynamic" in failures[0]
    with pytest.raises(InsufficientExcitationError, match=r"--model two-mass: no two-mass model"):
        identify_axis(log, excitation=sig, model="two-mass")


def test_the_bode_plot_draws_the_data_band_the_rigid_and_the_two_mass_fit(example):
    _, sig, log = example
    for model, chosen, other in (("auto", "two-mass fit", "rigid fit"),
                                 ("rigid", "rigid fit", "two-mass fit (not chosen)")):  # fmt: skip
        axis = identify_axis(log, excitation=sig, model=model)
        (plot,) = bode_plots((log,), IdentifiedModel(axes=(axis,)), excitation=sig)
        assert {"measured", "band", "model", "alternative"} <= set(plot.lines)
        assert plot.lines["model"][0].get_label().startswith(chosen)
        assert plot.lines["alternative"][0].get_label().startswith(other)
        # The chosen fit runs through the data: the two-mass one within the band, the rigid
        # one not near the resonance.
        f, mag = plot.lines["model"][0].get_data()
        near = (f > 55) & (f < 65)
        data_f, data_mag = plot.lines["measured"][0].get_data()
        at = np.interp(data_f, f, mag)
        miss = np.max(np.abs((at - data_mag)[(data_f > 55) & (data_f < 65)]))
        assert (miss < 1.0) == (model == "auto"), miss
        assert near.any()
        plot.figure.clf()


def _protocol_logs(flex, axis, seed, *, snr_db=30.0):
    """The reciprocating protocol under a 5 Hz PD loop on the motor encoder."""
    protocol = reciprocating(1.0, off_grid_speed(0.25, 1e-5, FS), n_samples=1024,
                             amplitude=0.3, periods=24)  # fmt: skip
    wn = 2 * math.pi * 5.0
    logs, _, _ = flex.protocol_logs(
        axis, protocol, kp=0.02 * wn**2, kd=2 * 0.7 * wn * 0.02 - 0.1, snr_db=snr_db, seeds=[seed]
    )
    return logs[0], protocol


def test_a_closed_loop_log_with_noisy_low_bins_gets_a_start_and_a_named_verdict(flex, monkeypatch):
    """f_ar 61 Hz, f_r 164 Hz behind a stiff loop: the unweighted start over the lowest bins
    found a negative gain (and blamed the wiring); the weighted retry starts the fit, whose
    verdict then names what is wrong with the log (its fit). The motor nearly stops in every
    period of this log (its sampled speed within 2 % of zero), so identify refuses it naming
    the remedy; with every period that kept its sign let through (the rule before the 5 %
    margin), the fit starts and its verdict still does not blame the wiring."""
    from smcid.identify import _closed_loop

    axis = _two_mass(60.873, 164.297, 0.028855, Fc=0.2)
    log, protocol = _protocol_logs(flex, axis, 29)
    with pytest.raises(InsufficientExcitationError, match=r"clear of zero .* lower the amplitude"):
        identify_axis(log, excitation=protocol)
    monkeypatch.setattr(_closed_loop, "MIN_SPEED_SHARE", 0.0)
    model = identify_axis(log, excitation=protocol)
    failures = quality_failures(model, min_fit_percent=50.0)
    assert failures and not any("opposite signs" in f for f in failures)


def test_the_period_excite_chooses_resolves_a_light_pair(flex):
    """f_ar 15 Hz, f_r 25 Hz, damping 0.02: a half-power width of 0.6 Hz. A 1024-sample
    period (bins 0.98 Hz apart) still fits the pair, with zeta_ar a few per cent off; the
    period chosen for it (8192, 0.12 Hz) reads it to within 0.1 %."""
    from smcid.sigcomp._resolution import resolving_length

    axis = _two_mass(15.0, 25.0, 0.02, Fc=0.2)
    truth = axis.modal()
    chosen = resolving_length(15.0, fs_hz=FS, damping=0.02).n_samples
    assert chosen == 8192
    errors = {}
    for n in (1024, chosen):
        sig = oatsp(n, n // 4, fs_hz=FS, amplitude=1.0, bias=2.0, periods=4, warmup=1)
        logs, _ = flex.tsp_logs(axis, sig, snr_db=30.0, seeds=[2])
        fit = identify_axis(logs[0], excitation=sig).flexible
        errors[n] = abs(fit.parameters.zeta_ar / truth.zeta_ar - 1)
    assert errors[chosen] < 0.001 < 0.01 < errors[1024] < 0.2, errors
