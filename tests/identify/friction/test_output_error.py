"""The output-error refinement (multiple shooting) on closed-loop logs simulated independently
of smcid's kernels (tests/identify/friction/conftest.py): it recovers the axis where the IDIM
fit is biased, and its block cross-validation takes it only when it predicts better."""

import dataclasses
import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify import IdentifiedModel, identify_axis, load_model, quality_failures
from smcid.identify._output_error import MIN_GAIN, refine_output_error
from smcid.identify._refinement import refine_doubtful

COULOMB = ("J", "Fv_pos", "Fc_pos", "offset")


def _errors(fit, truth):
    """Relative errors of the refined and the starting values against the truth."""
    true = np.array([truth[n] for n in COULOMB])
    return (np.array(fit.values) - true) / np.abs(true), (np.array(fit.start) - true) / true


@pytest.fixture(scope="module")
def disturbed(friction_sim):
    """10 dB of force disturbance fed back by the loop: IDIM-LS's J is biased low."""
    run = friction_sim.friction_log(
        friction_sim.truths["coulomb"], seconds=8.0, snr_db=10.0, seed=0
    )
    log = friction_sim.as_log(run)
    return log, identify_axis(log, gain=1.0, friction="coulomb"), run.truth


def test_recovers_the_inertia_where_the_inverse_model_is_biased(disturbed):
    log, model, truth = disturbed
    fit = refine_output_error(log, model)
    refined, start = _errors(fit, truth)
    assert abs(start[0]) > 0.05  # the IDIM bias this test is about
    assert abs(refined[0]) < 0.03 and abs(refined[0]) < abs(start[0]) / 3
    assert np.all(np.abs(refined[1:3]) < 0.05), refined
    # Its standard errors are cluster-robust: J's covers its error within 3 sigma.
    assert abs(fit.values[0] - truth["J"]) < 3 * fit.stderr[0]


@pytest.fixture(scope="module")
def clean(friction_sim):
    run = friction_sim.friction_log(friction_sim.truths["coulomb"], seconds=8.0, seed=1)
    log = friction_sim.as_log(run)
    return log, identify_axis(log, gain=1.0, friction="coulomb"), run.truth


def test_not_taken_when_the_start_already_predicts_as_well(clean):
    log, model, truth = clean
    fit = refine_output_error(log, model)
    _, start = _errors(fit, truth)
    assert np.all(np.abs(start[:3]) < 0.01)  # the IDIM start is right
    assert not fit.taken and "not taken" in fit.reason
    assert fit.apply(model).parameters == model.parameters
    assert fit.apply(model).diagnostics["output_error"]["taken"] is False


def test_taken_when_the_start_misses_the_friction_balance(clean):
    log, model, truth = clean
    off = dataclasses.replace(
        model,
        parameters=dataclasses.replace(model.parameters, B=0.9 * model.B, Fc=1.1 * model.Fc),
        friction=None,
    )
    fit = refine_output_error(log, off)
    refined, _ = _errors(fit, truth)
    assert fit.taken, fit.reason
    assert fit.cv_gain >= MIN_GAIN and fit.cv_t > fit.cv_critical_t
    assert np.all(np.abs(refined[:3]) < 0.02), refined
    applied = fit.apply(off)
    assert applied.B == pytest.approx(fit.values[1])
    assert applied.friction["parameters"]["Fc"] == pytest.approx(fit.values[2])
    assert applied.diagnostics["output_error"]["reason"].startswith("predicts")


def test_error_messages(clean):
    log, model, _ = clean
    with pytest.raises(DataError, match="simulates the position; this log's output is a"):
        refine_output_error(dataclasses.replace(log, output_kind="velocity"), model)
    stribeck = dataclasses.replace(model, friction={"family": "stribeck"})
    with pytest.raises(DataError, match="fits the families none, coulomb, asymmetric"):
        refine_output_error(log, stribeck)
    with pytest.raises(DataError, match=r"window_s=-1\.0 must be a finite number > 0"):
        refine_output_error(log, model, window_s=-1.0)
    with pytest.raises(DataError, match="the output-error refinement needs 12 of at least 10"):
        refine_output_error(log, model, window_s=2.0)


def _doubtful(model):
    """``model`` with the IDIM sensitivity check failed for the rows near zero velocity."""
    sensitivity = {"failed": True, "causes": ["zero_velocity"], "failures": []}
    return dataclasses.replace(
        model, diagnostics={**(model.diagnostics or {}), "sensitivity": sensitivity}
    )


def test_identify_carries_the_refinement_it_takes(clean, tmp_path):
    log, model, truth = clean
    off = dataclasses.replace(
        model,
        parameters=dataclasses.replace(model.parameters, B=0.9 * model.B, Fc=1.1 * model.Fc),
        friction=None,
    )
    refined = refine_doubtful(log, _doubtful(off))
    assert refined.estimator == "output-error"
    assert refined.B == pytest.approx(truth["Fv_pos"], rel=0.02)
    sensitivity = refined.diagnostics["sensitivity"]
    assert sensitivity["failed"] is False and sensitivity["start_failed"] is True
    assert not [f for f in quality_failures(refined) if "sensitivity" in f]
    assert any("output-error refinement" in w for w in refined.warnings)
    path = tmp_path / "model.json"
    path.write_text(json.dumps(IdentifiedModel(axes=(refined,)).to_dict()))
    loaded = load_model(path).axes[0]
    assert loaded.estimator == "output-error" and loaded.diagnostics["output_error"]["taken"]


def test_identify_keeps_the_start_the_refinement_does_not_beat(clean):
    log, model, _ = clean
    kept = refine_doubtful(log, _doubtful(model))
    assert kept.parameters == model.parameters and kept.estimator == model.estimator
    assert kept.diagnostics["sensitivity"]["failed"] is True
    assert kept.diagnostics["output_error"]["taken"] is False
    assert any(w.startswith("output-error refinement not taken") for w in kept.warnings)


def test_identify_refines_only_a_doubtful_position_estimate(clean):
    log, model, _ = clean
    assert refine_doubtful(log, model) is model  # its sensitivity check passed
    doubtful = _doubtful(model)
    velocity = dataclasses.replace(log, output_kind="velocity")
    assert refine_doubtful(velocity, doubtful) is doubtful
    stuck = {**doubtful.diagnostics, "rest_check": {"failed": True}}
    assert (
        refine_doubtful(log, dataclasses.replace(doubtful, diagnostics=stuck)).diagnostics is stuck
    )
    short = dataclasses.replace(log, u=log.u[:120], y=log.y[:120])
    record = refine_doubtful(short, doubtful).diagnostics["output_error"]
    assert record["taken"] is False and record["reason"].startswith("not tried: axis")


def test_the_refined_families_are_the_fitted_ones():
    from smcid.identify._output_error import PARAMETERS
    from smcid.identify._refinement import FAMILIES

    assert tuple(PARAMETERS) == FAMILIES
