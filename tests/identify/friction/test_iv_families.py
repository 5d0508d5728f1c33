"""IDIM-IV with the friction families (smcid.identify._idim_iv): the asymmetric family fitted by
instrumental variables in closed loop, chosen by the default selection, recorded in model.json's
``friction`` block; the Stribeck family, which the IV does not fit, falls back to least squares
and says so (warning, method_reason, diagnostics.iv_fallback, estimator "ls"). Logs from the
friction tests' own integrator (conftest.py), its PD loop described as a Controller."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy import signal

from smcid._common.errors import DataError
from smcid.identify._controller import Controller
from smcid.identify._estimate import identify_axis
from smcid.identify._idim_iv import identify_idim_iv
from smcid.identify._model import IdentifiedModel, load_model
from smcid.identify._quality import quality_failures

BANDWIDTH_HZ = 8.0


def _reference(seed, seconds=40.0, fs_hz=1000.0):
    """The reference friction_log draws for ``seed`` (its first draws, same filter)."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs_hz)
    sos = signal.butter(2, 0.6, fs=fs_hz, output="sos")
    ref = signal.sosfiltfilt(sos, rng.standard_normal(n + 4000))[2000:-2000]
    return ref / np.std(ref)


def _law(J):
    """The integrator's PD law (zeta 0.7, derivative through a 200 Hz first-order low-pass)."""
    wn = 2.0 * math.pi * BANDWIDTH_HZ
    return Controller(kp=J * wn**2, kd=2 * 0.7 * wn * J, velocity="lowpass", velocity_hz=200.0)


def _loop_log(friction_sim, family, seed):
    truth = friction_sim.truths[family]
    run = friction_sim.friction_log(truth, seed=seed, quantum=1e-4, noise=3e-5, snr_db=20.0)
    log = dataclasses.replace(friction_sim.as_log(run), reference=_reference(seed))
    assert np.allclose(log.u[:2000], run.u[:2000])  # the reference is the loop's own
    return log, truth


@pytest.mark.parametrize("seed", [0, 1])
def test_the_default_fits_the_asymmetric_family_by_iv_in_closed_loop(friction_sim, seed, tmp_path):
    """Auto picks the asymmetric family; the IV fits it: J within 1 %, the slopes within 2 %,
    the levels within 2 % (measured: J -0.5 %, +0.1 %; IDIM-LS -1.2 %, -0.5 %), exit 0, and
    model.json carries the family's IV parameters and curve."""
    log, truth = _loop_log(friction_sim, "asymmetric", seed)
    model = identify_axis(log, controller=_law(truth["J"]))
    assert (model.estimator, model.friction_family) == ("iv", "asymmetric")
    assert not quality_failures(model)
    assert abs(model.J / truth["J"] - 1) < 0.01
    parameters = model.friction["parameters"]
    for name in ("Fv_pos", "Fv_neg", "Fc_pos", "Fc_neg"):
        assert parameters[name] == pytest.approx(truth[name], rel=0.02), name
        assert parameters[f"{name}_stderr"] > 0
    assert model.friction["selection"]["chosen"] == "asymmetric"
    curve = model.friction_curve()
    assert curve.Fv_neg - curve.Fv_pos == pytest.approx(0.15, abs=0.02)
    assert curve.Fc_pos + curve.offset == pytest.approx(parameters["Fc_pos"], rel=1e-9)
    path = tmp_path / "model.json"
    path.write_text(json.dumps(IdentifiedModel(axes=(model,)).to_dict()))
    again = load_model(path).axes[0]
    assert again.estimator == "iv" and again.friction_family == "asymmetric"


def test_asymmetric_iv_is_closer_to_the_truth_than_least_squares(friction_sim):
    """The asymmetric IV's J against IDIM-LS's with the same family, on the same log: the loop's
    bias is the least squares' (measured on seed 0: IV -0.5 %, LS -1.2 %)."""
    log, truth = _loop_log(friction_sim, "asymmetric", 0)
    fit = identify_idim_iv(log, log.reference, controller=_law(truth["J"]), friction="asymmetric")
    assert fit.family.family == "asymmetric" and "dB" in fit.family.names
    assert abs(fit.J / truth["J"] - 1) < abs(fit.ls.J / truth["J"] - 1)
    assert fit.family.parameters()["Fv_neg"][0] == pytest.approx(truth["Fv_neg"], rel=0.02)


def test_the_stribeck_family_falls_back_to_least_squares_and_says_so(friction_sim):
    """--friction stribeck on a closed loop with its reference: IDIM-LS, estimator "ls", the
    reason in method_reason, a warning and diagnostics.iv_fallback, and the loop's bias warned."""
    log, truth = _loop_log(friction_sim, "stribeck", 0)
    model = identify_axis(log, controller=_law(truth["J"]), friction="stribeck")
    assert (model.estimator, model.friction_family) == ("ls", "stribeck")
    assert "no instrumental-variable fit" in model.diagnostics["iv_fallback"]
    assert "no instrumental-variable fit" in model.method_reason
    (note,) = [w for w in model.warnings if "give --friction coulomb or asymmetric" in w]
    assert "stribeck" in note
    assert any("loop bias" in w for w in model.warnings)


def test_the_iv_refuses_a_family_it_does_not_fit(friction_sim):
    log, _ = _loop_log(friction_sim, "coulomb", 0)
    with pytest.raises(DataError, match="fits the friction families none, coulomb, asymmetric"):
        identify_idim_iv(log, log.reference, friction="stribeck")
    with pytest.raises(DataError, match="friction='dahl' must be one of"):
        identify_idim_iv(log, log.reference, friction="dahl")
